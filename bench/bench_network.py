# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Benchmark: the graph across five hosts of the network test bed, with delay, jitter and loss.

Run after ``source scripts/env.sh``, as root (network namespaces)::

    python bench/bench_network.py                     # the table of docs/network.md
    python bench/bench_network.py --duration 4 --rows 0/0/0 2/1/1
    python bench/bench_network.py --realtime          # the same rows in real time

Each row ``DELAY/JITTER/LOSS`` (one-way delay and its ± jitter [ms], frame loss [%]) builds a
fresh :class:`mmr_bringup.netbed.NetBed` of five hosts (operator: ``mmr run``, recorder, state
publisher; backend: sim; coordinator; one per robot controller), measures the round trip
between a robot host and the backend (UDP echo, 100 of them), then runs ``mmr run SCENARIO
--duration D --no-record --hosts LAYOUT`` on the operator host and prints how it ended, the
object position RMS with the samples it is over (those after the 2 s settling, up to where the
run was stopped: that end differs from run to run, and so does the RMS, while the series are
bit-identical, tests/test_network_system.py), the commands the sim missed, the real-time
factor, the wall time and what the backend sent. Asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from mmr_bringup.netbed import FIVE_HOST_PLACES, FIVE_HOSTS, NetBed, available

HOSTS, PLACE = FIVE_HOSTS, FIVE_HOST_PLACES
DEFAULT_ROWS = ['0/0/0', '1/0/0', '5/0/0', '1/1/0', '0/0/1', '0/0/5', '2/1/1', '300/0/0']


def _row(text: str) -> tuple[float, float, float]:
    try:
        d, j, loss = (float(v) for v in text.split('/'))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f'{text!r}: expected DELAY/JITTER/LOSS, e.g. 2/1/1'
        ) from None
    return d, j, loss


def run_row(scenario, duration, realtime, delay, jitter, loss, tmp: Path) -> dict:
    bed = NetBed(HOSTS, delay_ms=delay, jitter_ms=jitter, loss=loss / 100.0)
    out = tmp / f'run_{delay:g}_{jitter:g}_{loss:g}_{"rt" if realtime else "ls"}'
    with bed:
        rtt = bed.ping('robot1', 'backend', count=100, timeout=0.5) or []
        layout = tmp / 'layout.yaml'
        layout.write_text(yaml.safe_dump(bed.layout(PLACE, 'ops')))
        cmd = [*bed.prefix('ops'), 'mmr', 'run', scenario, '--duration', f'{duration:g}']
        cmd += ['--no-record', '--hosts', str(layout), '--out', str(out)]
        if realtime:
            cmd.append('--realtime')
        env = dict(os.environ, ROS_DOMAIN_ID=str(random.randint(200, 232)))
        t0 = time.monotonic()
        r = subprocess.run(cmd, env=env, capture_output=True, text=True)
        wall = time.monotonic() - t0
        sent = {h: bed.port_bytes(h) for h in HOSTS}
    m = json.loads((out / 'metrics.json').read_text()) if (out / 'metrics.json').exists() else {}
    return {
        'rc': r.returncode,
        'rtt': rtt,
        'metrics': m,
        'wall': wall,
        'sent': sent,
        'tail': (r.stdout + r.stderr)[-1500:],
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('scenario', nargs='?', default='ch4_sim')
    ap.add_argument('--duration', type=float, default=4.0)
    ap.add_argument('--rows', type=_row, nargs='+', default=[_row(r) for r in DEFAULT_ROWS])
    ap.add_argument('--realtime', action='store_true')
    args = ap.parse_args()
    why = available()
    if why is not None:
        print(f'bench_network: {why}', file=sys.stderr)
        return 2
    mode = 'real time' if args.realtime else 'lockstep'
    print(
        f'{args.scenario}, {args.duration:g} s, {mode}, five hosts (operator, backend, '
        f'coordinator, robot1, robot2) on the test bed; load {os.getloadavg()[0]:.2f} at the '
        f'start; {time.strftime("%Y-%m-%d %H:%M")}',
        flush=True,
    )
    print(
        '| delay / jitter / loss | round trip p50 / p99 [ms] (back) | ended | position RMS [mm] '
        '(samples) | sim missed | RTF | wall [s] | MB sent by the backend |'
    )
    print('|---|---|---|---|---|---|---|---|')
    with tempfile.TemporaryDirectory(prefix='bench_network_') as tmp:
        for d, j, loss in args.rows:
            res = run_row(args.scenario, args.duration, args.realtime, d, j, loss, Path(tmp))
            m = res['metrics']
            rtt = sorted(res['rtt'])
            p99 = rtt[min(len(rtt) - 1, int(0.99 * (len(rtt) - 1) + 0.5))] if rtt else float('nan')
            p50 = statistics.median(rtt) if rtt else float('nan')
            rms = m.get('position_rms_m')
            ended = 'complete' if m.get('complete') else f'FAILED: {m.get("failure") or res["rc"]}'
            print(
                f'| {d:g} ms / ±{j:g} ms / {loss:g} % | {p50:.2f} / {p99:.2f} ({len(rtt)}/100) '
                f'| {ended} | {"n/a" if rms is None else f"{rms * 1e3:.4f}"} ({m.get("samples")}) '
                f'| {m.get("missed_commands_sim")} '
                f'| {m.get("real_time_factor") or float("nan"):.3f} '
                f'| {res["wall"]:.0f} | {res["sent"]["backend"] / 1e6:.1f} |',
                flush=True,
            )
            if not m:
                print(res['tail'], file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
