# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Benchmark: the whole lockstep graph of a scenario, with the CPU of each node per period.

Run after ``source scripts/env.sh``::

    python bench/bench_graph.py                      # ch4_sim, 6 s of sim time, recording on
    python bench/bench_graph.py --no-record          # the recorder takes the metrics topics only
    python bench/bench_graph.py ch4_sim_3robots --duration 4
    python bench/bench_graph.py --no-record --repeat 3   # three runs, then min/median/max

Runs ``mmr run SCENARIO --duration D --out DIR`` (lockstep, its own ROS domain, loopback
discovery) and samples every node process's CPU time (``/proc/<pid>/stat``: user + system) each
time ``mmr run`` reports progress, with the sim time it reports. Between the first and the last
report of the running phase (start-up excluded) it prints, per node, CPU milliseconds per
control period and share of a core, their sum (the CPU one period of the graph costs: on two
cores the wall time per period cannot be below half of it), and the graph's real-time factor
(from metrics.json: sim time over wall time of the whole trajectory). Asserts nothing; on a
loaded machine the figures grow. On this 2-core machine the same code gives real-time factors
some 25 % apart from run to run: compare two versions with ``--repeat`` (the summary's median
and range), not with one run each.
"""

import argparse
import os
import random
import re
import statistics
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

TICK = os.sysconf('SC_CLK_TCK')
PROGRESS = re.compile(r'\[ *running\] t = *([0-9.]+)')


def _cpu_s(pid: int) -> float | None:
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / TICK  # utime, stime


def _node_name(pid: int) -> str:
    try:
        args = Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0')
    except OSError:
        return '?'
    args = [a.decode() for a in args if a]
    node = next((a.split(':=')[1] for a in args if a.startswith('__node:=')), Path(args[1]).name)
    ns = next((a.split(':=')[1] for a in args if a.startswith('__ns:=')), '/')
    return f'{ns.rstrip("/")}/{node}'.lstrip('/')


def _children(pid: int) -> list[int]:
    out = []
    for task in Path(f'/proc/{pid}/task').glob('*'):
        try:
            out += [int(c) for c in (task / 'children').read_text().split()]
        except OSError:
            pass
    return out


def run_once(scenario: str, duration: float, no_record: bool) -> tuple[dict[str, float], float]:
    """One ``mmr run``: prints its table; returns (CPU per period [ms] per node, the RTF)."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', str(random.randint(200, 232)))
    with tempfile.TemporaryDirectory(prefix='bench_graph_') as tmp:
        out = Path(tmp) / 'run'
        cmd = ['mmr', 'run', scenario, '--duration', f'{duration:g}']
        if no_record:
            cmd.append('--no-record')
        cmd += ['--out', str(out)]
        print(
            f'{" ".join(cmd[:-2])} (ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}, load '
            f'{os.getloadavg()[0]:.2f}, {os.cpu_count()} cores)',
            flush=True,
        )
        proc = subprocess.Popen(
            cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )
        samples: list[tuple[float, dict[int, float]]] = []
        names: dict[int, str] = {}
        tail: list[str] = []

        def read() -> None:
            for line in proc.stdout:
                tail.append(line)
                m = PROGRESS.search(line)
                if m:
                    pids = _children(proc.pid)
                    for p in pids:
                        names.setdefault(p, _node_name(p))
                    cpu = {p: c for p in pids if (c := _cpu_s(p)) is not None}
                    samples.append((float(m.group(1)), cpu))

        reader = threading.Thread(target=read, daemon=True)
        reader.start()
        rc = proc.wait()
        reader.join(10)
        if rc != 0 or len(samples) < 2:
            sys.exit(
                f'bench_graph: mmr run exited {rc} with {len(samples)} progress reports:\n'
                + ''.join(tail[-20:])
            )
        import json

        import yaml

        metrics = json.loads((out / 'metrics.json').read_text())
        params = yaml.safe_load((out / 'params.yaml').read_text())
        period = float(params['/sim']['ros__parameters']['control_period'])
    (t0, c0), (t1, c1) = samples[0], samples[-1]
    periods = (t1 - t0) / period
    wall = (t1 - t0) / metrics['real_time_factor']
    print(f'{periods:.0f} periods of {period * 1e3:g} ms between sim time {t0:.2f} and {t1:.2f} s')
    print(f'{"node":<22} {"CPU per period [ms]":>20} {"share of a core":>16}')
    per_node: dict[str, float] = {}
    for pid in sorted(set(c0) & set(c1), key=lambda p: names[p]):
        ms = (c1[pid] - c0[pid]) / periods * 1e3
        per_node[names[pid]] = ms
        print(f'{names[pid]:<22} {ms:>20.2f} {(c1[pid] - c0[pid]) / wall:>15.0%}')
    total = sum(per_node.values())
    print(f'{"sum":<22} {total:>20.2f}')
    rtf = metrics['real_time_factor']
    print(
        f'real-time factor {rtf:.3f}x: {period / rtf * 1e3:.1f} ms wall per period '
        f'(floor on {os.cpu_count()} cores: {total / os.cpu_count():.1f} ms; goal: 1x, '
        f'{period * 1e3:g} ms)',
        flush=True,
    )
    return per_node, rtf


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('scenario', nargs='?', default='ch4_sim')
    ap.add_argument('--duration', type=float, default=6.0)
    ap.add_argument('--no-record', action='store_true')
    ap.add_argument('--repeat', type=int, default=1, help='runs, one after the other')
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error(f'--repeat must be >= 1, got {args.repeat}')
    runs = []
    for i in range(args.repeat):
        if args.repeat > 1:
            print(f'--- run {i + 1} of {args.repeat}', flush=True)
        runs.append(run_once(args.scenario, args.duration, args.no_record))
    if args.repeat == 1:
        return

    def spread(values: list[float], fmt: str) -> str:
        lo, med, hi = min(values), statistics.median(values), max(values)
        return f'{med:{fmt}} ({lo:{fmt}}-{hi:{fmt}})'

    print(f'--- {args.repeat} runs: median (min-max)')
    for name in sorted(set.intersection(*(set(n) for n, _ in runs))):
        print(f'{name:<22} {spread([n[name] for n, _ in runs], ".2f"):>24} ms per period')
    print(f'{"sum":<22} {spread([sum(n.values()) for n, _ in runs], ".2f"):>24} ms per period')
    print(f'{"real-time factor":<22} {spread([r for _, r in runs], ".3f"):>24} x')


if __name__ == '__main__':
    main()
