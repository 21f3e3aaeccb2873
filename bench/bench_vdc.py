# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Benchmark: one VDC evaluation per robot — the numpy reference, the compiled core, pin.rnea.

Run after ``source scripts/env.sh``::

    python bench/bench_vdc.py            # median of 7 x 3000 calls each
    python bench/bench_vdc.py --quick    # 5 x 500 (a few seconds)

One evaluation = forward pass (V, V_r, V̇_r of the platform, both wheels and every link), all
13-parameter regressors (platform, wheels, links), F* = Y θ̂ + K (V_r - V), backward pass with
the grasp wrench, actuator regressors, joint torques (4.18)-(4.24): ``MMRVDC.evaluate`` (the
reference, :mod:`mmr_control.vdc`) and ``FastMMRVDC.evaluate`` (what the laws call,
:mod:`mmr_control.vdc_fast`). ``pin.rnea`` (and ``Sᵀ rnea``, the reduced dynamics) run on the
same model in the same process, so the ratios hold on a busy machine too. Prints medians and
the goals (compiled core ≤ 25 µs per robot and ≤ 15 × pin.rnea); asserts nothing. Wall time
(``time.perf_counter``): on a loaded machine every figure grows, the ratios much less.
"""

import argparse
import os
import statistics
import time

import numpy as np
import pinocchio as pin

from mmr_control.model import MMRModel
from mmr_control.vdc import MMRVDC
from mmr_control.vdc_fast import FastMMRVDC

GOAL_US = 25.0
GOAL_RATIO = 15.0


def _median_us(fn, runs: int, repeat: int) -> float:
    for _ in range(min(200, runs)):
        fn()
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(runs):
            fn()
        samples.append((time.perf_counter() - t0) / runs * 1e6)
    return statistics.median(samples)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--quick', action='store_true', help='5 x 500 calls instead of 7 x 3000')
    args = ap.parse_args()
    runs, repeat = (500, 5) if args.quick else (3000, 7)
    print(
        f'one VDC evaluation per robot (platform + 2 wheels + 4-joint arm), median of '
        f'{repeat} x {runs} calls; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores'
    )
    print(
        f'{"params":>10} | {"reference":>9} | {"compiled":>8} | {"pin.rnea":>8} | '
        f'{"S^T rnea":>8} | {"ref/rnea":>8} | {"fast/rnea":>9} | goal (<= {GOAL_US:.0f} us, '
        f'<= {GOAL_RATIO:.0f} x rnea)'
    )
    for params in ('thesis_sim', 'mob_ets'):
        mm = MMRModel.from_parameter_set(params)
        ref = MMRVDC.from_model(mm)
        fast = FastMMRVDC.from_model(mm)
        rng = np.random.default_rng(0)
        q, qd, qdr, qddr = rng.normal(size=(4, 6))
        theta = ref.true_theta()
        K = np.full((7, 6), 10.0)
        theta_a = np.abs(rng.normal(size=(6, 4)))
        K_a = np.full(6, 5.0)
        F_e = rng.normal(size=6)
        R0 = pin.rpy.rpyToMatrix(0.0, 0.0, 0.3)

        def one(vdc, args=(q, qd, qdr, qddr, theta, K, theta_a, K_a, F_e, R0)):
            return lambda: vdc.evaluate(*args)

        data = mm.model.createData()
        pq = mm.configuration(rng.normal(size=3), q)
        S = mm.velocity_map(pq)
        v, a = S @ qd, S @ qddr

        def one_rnea(pq=pq, v=v, a=a, mm=mm, data=data):
            pin.rnea(mm.model, data, pq, v, a)

        def one_rnea_reduced(pq=pq, v=v, a=a, mm=mm, data=data, S=S):
            S.T @ pin.rnea(mm.model, data, pq, v, a)

        t_ref = _median_us(one(ref), runs, repeat)
        t_fast = _median_us(one(fast), runs, repeat)
        t_rnea = _median_us(one_rnea, runs, repeat)
        t_red = _median_us(one_rnea_reduced, runs, repeat)
        ok = t_fast <= GOAL_US and t_fast / t_rnea <= GOAL_RATIO
        print(
            f'{params:>10} | {t_ref:6.1f} us | {t_fast:5.2f} us | {t_rnea:5.2f} us | '
            f'{t_red:5.2f} us | {t_ref / t_rnea:8.1f} | {t_fast / t_rnea:9.2f} | '
            f'{"met" if ok else "MISSED"}'
        )


if __name__ == '__main__':
    main()
