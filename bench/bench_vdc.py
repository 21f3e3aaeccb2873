# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Benchmark: one VDC evaluation per robot against pin.rnea on the same model.

Run after ``source scripts/env.sh``::

    python bench/bench_vdc.py

One evaluation = forward pass (V, V_r, V̇_r of the platform, both wheels and every link), all
13-parameter regressors (platform, wheels, links), F* = Y θ̂ + K (V_r - V), backward pass with
the grasp wrench, actuator regressors, joint torques (4.18)-(4.24). Prints medians, asserts
nothing (the goal is ≤ 100 µs per robot for a 4-joint arm + platform).
"""

import statistics
import time

import numpy as np
import pinocchio as pin

from mmr_control.model import MMRModel
from mmr_control.vdc import MMRVDC


def _median_us(fn, runs: int = 3000, repeat: int = 7) -> float:
    for _ in range(200):
        fn()
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(runs):
            fn()
        samples.append((time.perf_counter() - t0) / runs * 1e6)
    return statistics.median(samples)


def main() -> None:
    for params in ('thesis_sim', 'mob_ets'):
        mm = MMRModel.from_parameter_set(params)
        vdc = MMRVDC.from_model(mm)
        rng = np.random.default_rng(0)
        q, qd, qdr, qddr = rng.normal(size=(4, 6))
        theta = vdc.true_theta()
        K = np.full((7, 6), 10.0)
        theta_a = np.abs(rng.normal(size=(6, 4)))
        K_a = np.full(6, 5.0)
        F_e = rng.normal(size=6)

        def one_vdc(
            q=q, qd=qd, qdr=qdr, qddr=qddr, theta=theta, K=K, ta=theta_a, K_a=K_a, F_e=F_e, vdc=vdc
        ):
            vdc.evaluate(q, qd, qdr, qddr, theta, K, ta, K_a, grasp_wrench=F_e)

        data = mm.model.createData()
        pq = mm.configuration(rng.normal(size=3), q)
        S = mm.velocity_map(pq)
        v, a = S @ qd, S @ qddr

        def one_rnea(pq=pq, v=v, a=a, mm=mm, data=data):
            pin.rnea(mm.model, data, pq, v, a)

        def one_rnea_reduced(pq=pq, v=v, a=a, mm=mm, data=data, S=S):
            S.T @ pin.rnea(mm.model, data, pq, v, a)

        t_vdc = _median_us(one_vdc)
        t_rnea = _median_us(one_rnea)
        t_red = _median_us(one_rnea_reduced)
        print(
            f'{params:>10}: VDC {t_vdc:7.1f} us | pin.rnea {t_rnea:5.2f} us | '
            f'S^T rnea {t_red:5.2f} us | VDC / rnea = {t_vdc / t_rnea:6.1f} '
            f'(platform + 2 wheels + {mm.model.nv - 5}-joint arm, median of 7 x 3000)'
        )


if __name__ == '__main__':
    main()
