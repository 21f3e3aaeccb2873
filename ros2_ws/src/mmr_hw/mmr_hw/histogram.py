# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Run-long quantiles of a latency in fixed memory (the hw node's bus cycle, command round
trips): a histogram of fixed-width bins, cheap to add to at 200 Hz for hours, read once a
diagnostics period."""

from __future__ import annotations

import math

import numpy as np


class LatencyHistogram:
    """Samples [s] in bins of ``bin_s`` up to ``top_s`` (beyond it: the last bin).

    :meth:`quantile` gives the upper edge of the bin holding the quantile, never more than the
    largest sample: an overestimate by at most one bin (0.1 ms by default), never an under.
    """

    def __init__(self, bin_s: float = 1e-4, top_s: float = 2.0) -> None:
        if not (bin_s > 0 and top_s > bin_s):
            raise ValueError(f'histogram: need 0 < bin_s < top_s, got {bin_s}, {top_s}')
        self.bin = bin_s
        self.counts = np.zeros(int(math.ceil(top_s / bin_s)) + 1, dtype=np.int64)
        self.n = 0
        self.max = math.nan

    def add(self, x: float) -> None:
        """One sample [s]; a negative or non-finite one is not a latency and is ignored."""
        if not (x >= 0.0 and math.isfinite(x)):
            return
        self.counts[min(int(x / self.bin), len(self.counts) - 1)] += 1
        self.n += 1
        self.max = x if self.n == 1 else max(self.max, x)

    def quantile(self, q: float) -> float:
        """The ``q`` quantile (0..1) [s]; NaN without samples."""
        if self.n == 0:
            return math.nan
        k = int(np.searchsorted(np.cumsum(self.counts), max(1, math.ceil(q * self.n))))
        if k == len(self.counts) - 1:  # the open top bin: only the largest sample bounds it
            return self.max
        return min((k + 1) * self.bin, self.max)
