# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The real-time probe of ``bench_realtime.py`` as a program of its own, to run where the sim
runs (``bench_network.py --realtime`` starts it in the backend's namespace)::

    python bench/loop_probe.py mmr1 --period 0.015 --out probe.json [--priority 5]

Reads ``/<robot>/joint_states`` and ``/<robot>/effort_command`` (raw, no deserialisation) on the
environment's ROS domain until SIGTERM/SIGINT, then writes ``probe.json``: the sim's and the
controller's period jitter and the state→command latency [ms] as this host sees them (here: the
state leaving the sim's host, the command arriving at it), p50/p99/max and counts. With
``--priority P`` its threads are in SCHED_RR P, the control loop's class (bench_realtime.py).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_realtime import Probe, _jitter, _latency, _pct  # noqa: E402


def summary(values: list[float]) -> dict:
    return {
        'n': len(values),
        'p50': _pct(values, 0.5),
        'p99': _pct(values, 0.99),
        'max': max(values) if values else float('nan'),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('robot')
    ap.add_argument('--period', type=float, required=True, help='the control period [s]')
    ap.add_argument('--out', type=Path, required=True)
    ap.add_argument('--priority', type=int, default=0)
    args = ap.parse_args(argv)
    import os

    done = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: done.set())
    probe = Probe(int(os.environ.get('ROS_DOMAIN_ID', '0')), args.robot)
    got = probe.scheduling(args.priority) if args.priority else 'normal priority'
    print(f'loop_probe: {args.robot}, {got}', file=sys.stderr, flush=True)
    done.wait()
    probe.close()
    states, commands = list(probe.states), list(probe.commands)
    result = {
        'robot': args.robot,
        'scheduling': got,
        'sim_period_jitter_ms': summary(_jitter(states, args.period)),
        'controller_period_jitter_ms': summary(_jitter(commands, args.period)),
        'state_to_command_ms': summary(_latency(states, commands)),
        'probe_cpu_s': probe.cpu,
        # (arrival [s, monotonic], stamp [ns]) of every sample, for a closer look.
        'states': states,
        'commands': commands,
    }
    args.out.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
