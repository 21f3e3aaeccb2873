# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
import math

import numpy as np
import pytest

from mmr_hw.histogram import LatencyHistogram


def test_quantiles_match_numpy_to_one_bin_and_never_below():
    rng = np.random.default_rng(3)
    x = rng.gamma(2.0, 0.004, 20_000)  # cycle-time-like, a long tail
    h = LatencyHistogram(bin_s=1e-4)
    for v in x:
        h.add(float(v))
    for q in (0.5, 0.9, 0.99, 0.999):
        exact = float(np.quantile(x, q, method='inverted_cdf'))
        assert exact <= h.quantile(q) <= exact + 1e-4, q
    assert h.quantile(1.0) == h.max == x.max()
    assert h.n == x.size


def test_samples_beyond_the_top_and_bad_samples():
    h = LatencyHistogram(bin_s=0.01, top_s=0.1)
    assert math.isnan(h.quantile(0.5))
    for v in (0.005, 5.0, -1.0, math.nan, math.inf):
        h.add(v)
    assert h.n == 2  # the negative and non-finite ones are no latencies
    assert h.quantile(0.5) == pytest.approx(0.01)
    assert h.quantile(0.99) == 5.0  # the top bin: bounded by the largest sample
    with pytest.raises(ValueError, match='bin_s'):
        LatencyHistogram(bin_s=0.2, top_s=0.1)
