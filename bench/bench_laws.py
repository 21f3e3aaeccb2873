# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Every control law on one scenario through the real graph (``mmr run``, lockstep, the
scenario's 30 % mismatch): one metrics table, printed as markdown. Prints, asserts nothing.

Run after ``source scripts/env.sh``::

    python bench/bench_laws.py                         # ch4_sim, every registered law
    python bench/bench_laws.py ch7_sim --duration 10   # another scenario, shorter
    python bench/bench_laws.py ch4_sim --laws vdc backstepping --out runs/laws

Each run is ``mmr run SCENARIO --law LAW --no-record --out OUT/LAW`` in its own ROS domain
(loopback discovery); a law that fails (a run that diverges ends with exit code 1) gets a row
saying so. Ctrl-C stops the current run's graph and prints the rows so far.
"""

import argparse
import json
import math
import os
import random
import subprocess
import sys
import time
from pathlib import Path

from mmr_control.laws import REGISTRY

COLUMNS = (
    ('position RMS [mm]', 'position_rms_m', 1000.0),
    ('position max [mm]', 'position_max_m', 1000.0),
    ('orientation RMS [mrad]', 'orientation_rms_rad', 1000.0),
    ('internal-force RMS [N]', 'internal_force_rms_n', 1.0),
    ('chatter [N·m/step]', 'control_chatter_nm', 1.0),
    ('grasp error max [mm]', 'grasp_error_max_m', 1000.0),
)


def _cell(value, scale: float) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return 'n/a'
    return f'{value * scale:.4g}'


def run_law(scenario: str, law: str, out: Path, duration: float | None) -> tuple[dict, str, float]:
    """One ``mmr run``; returns (metrics or {}, status, wall seconds)."""
    env = dict(
        os.environ,
        ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
        ROS_DOMAIN_ID=str(random.randint(1, 100)),
        PYTHONUNBUFFERED='1',
    )
    cmd = [sys.executable, '-m', 'mmr_bringup.cli', 'run', scenario, '--law', law]
    cmd += ['--no-record', '--out', str(out)]
    if duration is not None:
        cmd += ['--duration', str(duration)]
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _, err = proc.communicate()
    except KeyboardInterrupt:
        proc.send_signal(2)  # mmr run stops its whole graph on SIGINT
        proc.communicate(timeout=60)
        raise
    wall = time.monotonic() - t0
    path = out / 'metrics.json'
    metrics = json.loads(path.read_text()) if path.exists() else {}
    if proc.returncode == 0:
        return metrics, 'ok', wall
    last = err.strip().splitlines()[-1] if err.strip() else f'exit code {proc.returncode}'
    return metrics, f'failed: {last[:120]}', wall


def table(scenario: str, rows: list[tuple[str, dict, str, float]]) -> str:
    head = ['law', *(c[0] for c in COLUMNS), 'sim time [s]', 'wall [s]', 'result']
    lines = [f'{scenario}, metrics after 2 s:', '', '| ' + ' | '.join(head) + ' |']
    lines.append('|' + '---|' * len(head))
    for law, m, status, wall in rows:
        cells = [_cell(m.get(key), scale) for _, key, scale in COLUMNS]
        cells += [_cell(m.get('duration_s'), 1.0), f'{wall:.0f}', status]
        lines.append('| ' + ' | '.join([law, *cells]) + ' |')
    return '\n'.join(lines)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('scenario', nargs='?', default='ch4_sim')
    p.add_argument('--laws', nargs='+', default=list(REGISTRY), choices=list(REGISTRY))
    p.add_argument('--duration', type=float, help="run length [s] (default: the scenario's)")
    p.add_argument('--out', default=None, help='folder of the runs (default: runs/laws-<time>)')
    a = p.parse_args()
    out = Path(a.out or f'runs/laws-{time.strftime("%Y%m%d-%H%M%S")}')
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    try:
        for k, law in enumerate(a.laws):
            print(f'[{k + 1}/{len(a.laws)}] mmr run {a.scenario} --law {law} ...', flush=True)
            m, status, wall = run_law(a.scenario, law, out / law, a.duration)
            rows.append((law, m, status, wall))
            rms = _cell(m.get('position_rms_m'), 1000.0)
            print(f'      {status}, position RMS {rms} mm, {wall:.0f} s wall', flush=True)
    except KeyboardInterrupt:
        print('interrupted: the rows so far', file=sys.stderr)
    print()
    print(table(a.scenario, rows))
    print(f'\nruns in {out}/<law>/ (metrics.json, scenario.yaml, logs/)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
