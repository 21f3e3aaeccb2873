# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Benchmark of the lab twin (mmr_sim.twin): what one physics step of ch4_exp_lab's world costs
with its devices (board PI loops, servo tables, motors), against bare ``stepSimulation`` of the
same world, at 1 kHz and 500 Hz; then the twin stepping in wall-clock time for a few seconds,
alone and with a busy process per core, and its lag behind the wall clock.

Prints figures, asserts nothing. Run after ``source scripts/env.sh``:

    python bench/bench_twin.py
"""

import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WALL = 4.0  # [s] of wall-clock stepping per case


def _world(physics_rate: float):
    from mmr_bringup.graph import placements, sim_world
    from mmr_control.scenario import Scenario
    from mmr_sim.config import WorldConfig

    sc = Scenario.load(ROOT / 'ros2_ws/src/mmr_bringup/scenarios/ch4_exp_lab.yaml')
    dt = 1.0 / physics_rate
    return WorldConfig.from_world_file(sim_world(sc, placements(sc)), dt, dt), sc.control_period


def _twin(physics_rate: float):
    from mmr_hw.emulators.radio_link import RadioLink
    from mmr_sim.twin import Twin, lab_config_file, load_hw

    world, period = _world(physics_rate)
    _, hw = load_hw(lab_config_file(), world, period)
    twin = Twin(world, hw, RadioLink())
    twin.released_at = time.time()  # step the physics without a host
    return twin


def _step_cost(physics_rate: float, n: int = 1000) -> tuple[float, float]:
    twin = _twin(physics_rate)
    try:
        t = time.perf_counter()
        for _ in range(n):
            twin.step(time.monotonic())
        step = (time.perf_counter() - t) / n
        t = time.perf_counter()
        twin.world.step_physics_only(n)
        bare = (time.perf_counter() - t) / n
    finally:
        twin.close()
    return step, bare


def _wall_clock(physics_rate: float) -> tuple[float, float, int]:
    from mmr_sim.twin import TwinRunner

    twin = _twin(physics_rate)
    runner = TwinRunner(twin)
    try:
        t0 = time.monotonic()
        runner.run(lambda: time.monotonic() - t0 > WALL)
        s = runner.summary()
    finally:
        runner.close()
        twin.close()
    return s['lag_max_s'], s['lag_p99_s'], s['physics_steps']


def main() -> None:
    print(
        'lab twin, ch4_exp_lab world (2 Mob_ETS robots, object), devices on the physics, '
        f'{WALL:g} s of wall clock per case, 2 cores'
    )
    print('  rate    case          step [ms]  bare [ms]  wall-clock: steps  lag p99 / max [ms]')
    for busy in (False, True):
        hogs = []
        if busy:
            hogs = [subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(2)]
        try:
            for rate in (1000.0, 500.0):
                step, bare = _step_cost(rate)
                lag_max, lag_p99, steps = _wall_clock(rate)
                case = '2 busy cores' if busy else 'idle'
                print(
                    f'  {rate:4.0f} Hz  {case:12s}  {step * 1e3:9.3f}  {bare * 1e3:9.3f}  '
                    f'{steps:17d}  {lag_p99 * 1e3:7.1f} / {lag_max * 1e3:.1f}'
                    f'  (due {int(WALL * rate)})'
                )
        finally:
            for h in hogs:
                h.kill()
                h.wait()
    print(
        '  The twin asks for SCHED_RR only in its own process (mmr twin / mmr run --twin); here '
        'it runs at the normal priority: the busy rows are its worst case.'
    )


if __name__ == '__main__':
    main()
