# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Benchmark: the graph across five hosts of the network test bed, with delay, jitter and loss.

Run after ``source scripts/env.sh``, as root (network namespaces)::

    python bench/bench_network.py                     # the table of docs/network.md
    python bench/bench_network.py --duration 4 --rows 0/0/0 2/1/1
    python bench/bench_network.py --realtime          # real time: ch4_exp_lab, 10 s

Each row ``DELAY/JITTER/LOSS`` (one-way delay and its ± jitter [ms], frame loss [%]) builds a
fresh :class:`mmr_bringup.netbed.NetBed` of five hosts (operator: ``mmr run``, recorder, state
publisher; backend: sim; coordinator; one per robot controller), measures the round trip
between a robot host and the backend (UDP echo, 100 of them), then runs ``mmr run SCENARIO
--duration D --no-record --hosts LAYOUT`` on the operator host and prints how it ended, the
object position RMS with the samples it is over (those after the 2 s settling, up to where the
run was stopped: that end differs from run to run, and so does the RMS, while the series are
bit-identical, tests/test_network_system.py), the commands the sim missed, the real-time
factor, the wall time and what the backend sent. Asserts nothing.

In real time (``--realtime``; default scenario ``ch4_exp_lab``, the thesis's 15 ms lab rate: the
design's 200 Hz does not hold in real time on a 2-core machine even on one host) the control
loop runs in SCHED_RR (``mmr run``'s default) and the user-space switch one priority above it
(a normal process beside the loop, the network too, runs only in its idle time); a probe on the
backend's host (``loop_probe.py``, in the loop's class) measures the state -> command latency as
the sim's host sees it (the state leaving it, the answering command arriving: two network hops
and the controller's period) and the sim's period jitter; the first row is the same run on one
host, and each row prints the controllers' own deadline misses and each robot's periods
without a fresh command since the start (``metrics.json`` ``since_start``: from the real-time
rule's grace on).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from mmr_bringup.graph import RT_PRIORITY
from mmr_bringup.netbed import FIVE_HOST_PLACES, FIVE_HOSTS, NetBed, available

HOSTS, PLACE = FIVE_HOSTS, FIVE_HOST_PLACES
DEFAULT_ROWS = ['0/0/0', '1/0/0', '5/0/0', '1/1/0', '0/0/1', '0/0/5', '2/1/1', '300/0/0']
#: Issue 18's rows in real time, and where it stops being safe.
REALTIME_ROWS = ['0/0/0', '1/0/0', '5/0/0', '1/1/0', '0/0/1', '0/0/5', '2/0/1', '2/1/1', '20/0/0']
HERE = Path(__file__).resolve().parent


def _row(text: str) -> tuple[float, float, float]:
    try:
        d, j, loss = (float(v) for v in text.split('/'))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f'{text!r}: expected DELAY/JITTER/LOSS, e.g. 2/1/1'
        ) from None
    return d, j, loss


def _control_period(scenario: str) -> float:
    from mmr_bringup.graph import scenario_path
    from mmr_bringup.scenarios import load_scenario

    return float(load_scenario(scenario_path(scenario)).control_period)


def run_row(scenario, duration, realtime, delay, jitter, loss, tmp: Path, one_host=False) -> dict:
    """One row: a fresh bed (none for ``one_host``), the round trip, the run; in real time a
    probe (loop_probe.py) on the backend's host, in the loop's class, beside the sim."""
    tag = 'one' if one_host else f'{delay:g}_{jitter:g}_{loss:g}'
    tmp = Path(tempfile.mkdtemp(prefix=f'{tag}_', dir=tmp))  # a row given twice: two runs
    out = tmp / f'run_{"rt" if realtime else "ls"}'
    domain = str(random.randint(200, 232))
    bed = None
    if not one_host:
        bed = NetBed(
            HOSTS, delay_ms=delay, jitter_ms=jitter, loss=loss / 100.0,
            rt_priority=RT_PRIORITY + 1 if realtime else 0,
        )  # fmt: skip
    with bed or contextlib.nullcontext():
        rtt = (bed.ping("robot1", "backend", count=100, timeout=0.5) or []) if bed else []
        cmd = ['mmr', 'run', scenario, '--duration', f'{duration:g}', '--no-record']
        cmd += ['--out', str(out)]
        env = dict(os.environ, ROS_DOMAIN_ID=domain)
        if bed is not None:
            layout = tmp / 'layout.yaml'
            spec = bed.layout(PLACE, 'ops')
            layout.write_text(yaml.safe_dump(spec))
            cmd = [*bed.prefix('ops'), *cmd, '--hosts', str(layout)]
            env.update(spec.get('env', {}))
        probe = None
        if realtime:
            cmd.append('--realtime')
            where = bed.prefix('backend') if bed is not None else []
            probe_out = tmp / f'probe_{tag}.json'
            probe = subprocess.Popen(
                [*where, sys.executable, str(HERE / 'loop_probe.py'), 'mmr1']
                + ['--period', f'{_control_period(scenario)!r}', '--out', str(probe_out)]
                + ['--priority', str(RT_PRIORITY)],
                env=env, stderr=subprocess.PIPE, text=True,
            )  # fmt: skip
        t0 = time.monotonic()
        r = subprocess.run(cmd, env=env, capture_output=True, text=True)
        wall = time.monotonic() - t0
        probed = {}
        if probe is not None:
            probe.send_signal(signal.SIGTERM)
            try:
                probe.wait(timeout=30)
            except subprocess.TimeoutExpired:
                probe.kill()
            if probe_out.exists():
                probed = json.loads(probe_out.read_text())
        sent = {h: bed.port_bytes(h) for h in HOSTS} if bed else {}
    m = json.loads((out / 'metrics.json').read_text()) if (out / 'metrics.json').exists() else {}
    return {
        'rc': r.returncode,
        'rtt': rtt,
        'metrics': m,
        'wall': wall,
        'sent': sent,
        'probe': probed,
        'tail': (r.stdout + r.stderr)[-1500:],
    }


def _ended(m: dict, rc: int) -> str:
    return 'complete' if m.get('complete') else f'FAILED: {m.get("failure") or rc}'


def _rms(m: dict) -> str:
    rms = m.get('position_rms_m')
    return f'{"n/a" if rms is None else f"{rms * 1e3:.4f}"} ({m.get("samples")})'


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('scenario', nargs='?', default=None, help='ch4_sim (lockstep), ch4_exp_lab')
    ap.add_argument('--duration', type=float, default=None, help='4 s lockstep, 10 s real time')
    ap.add_argument('--rows', type=_row, nargs='+', default=None)
    ap.add_argument('--realtime', action='store_true')
    args = ap.parse_args()
    why = available()
    if why is not None:
        print(f'bench_network: {why}', file=sys.stderr)
        return 2
    scenario = args.scenario or ('ch4_exp_lab' if args.realtime else 'ch4_sim')
    duration = args.duration or (10.0 if args.realtime else 4.0)
    rows = args.rows or [_row(r) for r in (REALTIME_ROWS if args.realtime else DEFAULT_ROWS)]
    mode = 'real time' if args.realtime else 'lockstep'
    print(
        f'{scenario}, {duration:g} s, {mode}, five hosts (operator, backend, '
        f'coordinator, robot1, robot2) on the test bed; load {os.getloadavg()[0]:.2f} at the '
        f'start; {time.strftime("%Y-%m-%d %H:%M")}',
        flush=True,
    )
    if args.realtime:
        print(
            f'real time: the loop in SCHED_RR {RT_PRIORITY}, the user-space switch at '
            f'{RT_PRIORITY + 1}; state -> command and the sim period jitter seen on the '
            'backend host (bench/loop_probe.py, mmr1); first row: the same run on one host'
        )
        print(
            '| delay / jitter / loss | round trip p50 / p99 [ms] (back) | ended | position RMS '
            '[mm] (samples) | state -> command p50 / p99 [ms] (n) | sim period jitter p99 [ms] | '
            'controllers\' deadline misses | periods without a fresh command since the start '
            '(mmr1, mmr2) | RTF |'
        )
        print('|---|---|---|---|---|---|---|---|---|')
    else:
        print(
            '| delay / jitter / loss | round trip p50 / p99 [ms] (back) | ended | position RMS '
            '[mm] (samples) | sim missed | RTF | wall [s] | MB sent by the backend |'
        )
        print('|---|---|---|---|---|---|---|---|')
    todo = [(None, True)] if args.realtime else []
    todo += [(row, False) for row in rows]
    with tempfile.TemporaryDirectory(prefix='bench_network_') as tmp:
        for row, one in todo:
            d, j, loss = row or (0.0, 0.0, 0.0)
            res = run_row(scenario, duration, args.realtime, d, j, loss, Path(tmp), one)
            m = res['metrics']
            rtt = sorted(res['rtt'])
            p99 = rtt[min(len(rtt) - 1, int(0.99 * (len(rtt) - 1) + 0.5))] if rtt else float('nan')
            p50 = statistics.median(rtt) if rtt else float('nan')
            label = 'one host' if one else f'{d:g} ms / ±{j:g} ms / {loss:g} %'
            trip = 'n/a' if one else f'{p50:.2f} / {p99:.2f} ({len(rtt)}/100)'
            rtf = m.get('real_time_factor') or float('nan')
            if args.realtime:
                pr = res['probe']
                lat = pr.get('state_to_command_ms', {})
                jit = pr.get('sim_period_jitter_ms', {})
                ctl = m.get('deadline_misses_controllers') or {}
                since = m.get('since_start') or {}
                missed = ', '.join(map(str, (since.get('missed_commands') or {}).values()))
                print(
                    f'| {label} | {trip} | {_ended(m, res["rc"])} | {_rms(m)} '
                    f'| {lat.get("p50", float("nan")):.2f} / {lat.get("p99", float("nan")):.2f} '
                    f'({lat.get("n", 0)}) | {jit.get("p99", float("nan")):.2f} '
                    f'| {", ".join(map(str, ctl.values()))} '
                    f'| {missed or "n/a"} of {since.get("periods", "n/a")} | {rtf:.3f} |',
                    flush=True,
                )
            else:
                print(
                    f'| {label} | {trip} | {_ended(m, res["rc"])} | {_rms(m)} '
                    f'| {m.get("missed_commands_sim")} | {rtf:.3f} '
                    f'| {res["wall"]:.0f} | {res["sent"]["backend"] / 1e6:.1f} |',
                    flush=True,
                )
            if not m:
                print(res['tail'], file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
