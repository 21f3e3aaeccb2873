# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Run every benchmark and write their figures to one page, ``docs/benchmarks.md`` (``make bench``).

Run after ``source scripts/env.sh``::

    python bench/run_all.py                  # every benchmark, the page rewritten
    python bench/run_all.py --out /tmp/b.md  # somewhere else

Each benchmark runs as its own process, one after the other (they measure time: never two at
once), and its output goes into the page verbatim beside its goal and the bare limit it is
compared with; the header names the machine, its load at the start, the commit and the date.
A benchmark that fails gets its error in the page, the others still run, and the exit code is 1.
``bench/bench_laws.py`` (whole runs of every law, many minutes) is not part of it.
"""

import argparse
import datetime
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: (title, command after ``python``, what it measures, goal and limit).
BENCHMARKS = [
    (
        'VDC evaluation per robot',
        ['bench/bench_vdc.py'],
        'One VDC evaluation (4.18)-(4.24) of one robot: the numpy reference, the compiled core '
        'the laws call, and pin.rnea on the same model in the same process.',
        'compiled core ≤ 25 µs per robot and ≤ 15 × pin.rnea (the bare limit).',
    ),
    (
        'Controller period per robot',
        ['bench/bench_controller.py'],
        'What the controller node does with one period\'s messages, without DDS: inputs to '
        'arrays, the law step, message packing, the force-observer sample.',
        '≤ 250 µs per robot at the lab rate (200 Hz: 5 ms period).',
    ),
    (
        'One message hop through rclpy',
        ['bench/bench_executor.py'],
        'A JointState round trip between two processes over DDS, the answering side on rclpy\'s '
        'SingleThreadedExecutor and on mmr\'s LeanExecutor: the unit a lockstep period is made of.',
        'no goal of its own; it bounds the lockstep graph (about 26 such hops per period with '
        'two robots).',
    ),
    (
        'Lockstep sim node',
        ['bench/bench_sim.py', '2', '4', '8'],
        'The sim node in lockstep against a commander process, N = 2, 4, 8 robots, beside bare '
        'stepSimulation of the same world in one process (the limit).',
        '≥ 70 % of bare physics\' real-time factor at N = 2, 4, 8; ≥ 1× real time at N = 8.',
    ),
    (
        'Lab twin',
        ['bench/bench_twin.py'],
        'One physics step of ch4_exp_lab\'s world with the twin\'s devices (board PI loops, servo '
        'tables, motors) against bare stepSimulation, at 1 kHz and 500 Hz; then the twin in '
        'wall-clock time, idle and with a busy process per core, and its lag.',
        'keeps the wall clock within its 0.1 s limit beside the graph (mmr run --twin fails '
        'the run otherwise).',
    ),
    (
        'Whole lockstep graph, recording on (make demo)',
        ['bench/bench_graph.py'],
        'ch4_sim (two robots, 200 Hz) through `mmr run`, recording every topic: CPU per period '
        'of each node and the graph\'s real-time factor.',
        '≥ 1× real time on this 2-core machine.',
    ),
    (
        'Whole lockstep graph, --no-record',
        ['bench/bench_graph.py', '--no-record'],
        'The same with the recorder on the metrics topics only (what the suite runs).',
        '≥ 1× real time.',
    ),
    (
        'Real time against the sim (the mode the robots run in)',
        [
            'bench/bench_realtime.py',
            *('ch4_exp', 'ch4_exp_lab', 'ch4_sim', 'ch4_sim_3robots'),
            *('--duration', '30'),
        ],
        '`mmr run --realtime` at the scenario\'s rate, quiet and with a busy process per core: '
        'how the run ended, the sim\'s and a controller\'s period jitter and the state → '
        'command latency seen by a raw probe, missed commands, each node\'s CPU, and what one '
        'period costs in lockstep (the floor: that CPU over the cores).',
        'p99 period jitter ≤ 0.5 ms, deadline misses < 0.1 %, no command missed, state → '
        'command p99 ≤ 2 ms, tracking RMS ≤ 1.5 × lockstep; where the floor exceeds the '
        'period, the run fails at once and says so.',
    ),
    (
        'Hardware links',
        ['bench/bench_hw.py'],
        'One Dynamixel bus cycle against the emulated MX-64T bus on a pty, and the Zigbee base '
        'link budget for N robots.',
        'the bus cycle well inside the 5 ms lab period; the base link within about 35 kb/s.',
    ),
    (
        'Safety times of the hw node, both cores busy',
        ['bench/bench_safety.py'],
        'One hw node over the emulators with a busy loop per core beside it: commands stop to '
        'Goal Torque 0 (watchdog), /estop to torque off, SIGKILL of the node to torque off '
        '(the guardian); docs/safety.md.',
        'each within a few control periods of its bound (watchdog 0.1 s; e-stop and guardian '
        'as soon as the process runs).',
    ),
]


def _cpu_model() -> str:
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or '?'


def _commit() -> str:
    r = subprocess.run(
        ['git', 'describe', '--always', '--dirty'], cwd=ROOT, capture_output=True, text=True
    )
    return r.stdout.strip() or '?'


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--out', type=Path, default=ROOT / 'docs' / 'benchmarks.md')
    args = ap.parse_args()
    mem = os.sysconf('SC_PAGE_SIZE') * os.sysconf('SC_PHYS_PAGES') / 2**30
    head = [
        '# Benchmarks',
        '',
        'Written by `make bench` (`python bench/run_all.py`); every figure below is what the '
        'benchmark printed, on this machine, in this run. No test asserts a time: these are the '
        'figures to compare with the goals.',
        '',
        f'- date: {datetime.datetime.now().isoformat(timespec="minutes")}',
        f'- machine: {_cpu_model()}, {os.cpu_count()} cores, {mem:.0f} GiB, '
        f'{platform.system()} {platform.release()}, Python {platform.python_version()}',
        f'- load average at the start: {os.getloadavg()[0]:.2f}',
        f'- commit: {_commit()}',
        '',
    ]
    body: list[str] = []
    failed = []
    for i, (title, cmd, what, goal) in enumerate(BENCHMARKS, 1):
        print(
            f'[{i}/{len(BENCHMARKS)}] {title}: python {" ".join(cmd)}', file=sys.stderr, flush=True
        )
        t0 = time.monotonic()
        try:
            r = subprocess.run(
                [sys.executable, *cmd], cwd=ROOT, capture_output=True, text=True, timeout=1800
            )
            output, rc = r.stdout + (r.stderr if r.returncode else ''), r.returncode
            # PyBullet's connect banner, printed by every process that opens a world.
            output = '\n'.join(x for x in output.splitlines() if x != 'argv[0]=')
        except subprocess.TimeoutExpired as e:
            output, rc = f'{e.stdout or ""}\ntimed out after 1800 s', -1
        took = time.monotonic() - t0
        print(f'      {took:.0f} s, exit {rc}', file=sys.stderr, flush=True)
        if rc != 0:
            failed.append(title)
        body += [
            f'## {title}',
            '',
            what,
            '',
            f'**Goal:** {goal}',
            '',
            f'`python {" ".join(cmd)}` ({took:.0f} s{"" if rc == 0 else f", FAILED: exit {rc}"}):',
            '',
            '```',
            output.rstrip(),
            '```',
            '',
        ]
    args.out.write_text('\n'.join(head + body))
    print(f'wrote {args.out}', file=sys.stderr)
    if failed:
        print(f'failed: {", ".join(failed)}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
