# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Benchmark: the whole graph in real time (``mmr run --realtime``, the mode the robots run in).

Run after ``source scripts/env.sh``::

    python bench/bench_realtime.py                         # ch4_exp (N = 2), ch4_sim_3robots
    python bench/bench_realtime.py ch4_exp --duration 60 --busy 2
    python bench/bench_realtime.py ch4_exp --control-period 0.01 0.02   # slower rates too

For each scenario (and each ``--control-period``, written into a copy of the scenario), one
``mmr run SCENARIO --realtime --duration D --no-record`` on its own ROS domain with loopback
discovery, quiet or with ``--busy K`` processes spinning on the cores. Meanwhile a probe in this
process reads ``/<first robot>/joint_states`` (the sim's period) and ``/<first
robot>/effort_command`` (its controller's) as raw bytes, no deserialisation, and notes each
sample's wall arrival time and header stamp (the probe's threads in the control loop's real-time
class, SCHED_RR ``mmr_bringup.graph.RT_PRIORITY``, while the run lasts: at normal priority its
own wake-ups behind the loop were what it measured); every node process's CPU time is sampled
at each progress report. Printed per run:

- how it ended (complete, or the reason ``mmr run`` gave and the sim time),
- the period of the sim and of the controller as seen by the probe: p50/p99/max of the absolute
  difference between consecutive arrivals and the control period [ms],
- state→command latency: arrival of the command answering a state (same stamp) minus the
  arrival of that state, p50/p99 [ms] (two DDS hops and the controller's period),
- commands the sim missed (share of robot-periods), the controllers' deadline misses,
- tracking RMS (when the run completed; beside the same scenario in lockstep, run after it),
- CPU per control period of each node and their sum: the floor (sum over the cores) against
  the period, i.e. whether this machine can hold this rate at all.

Asserts nothing. The probe's own CPU is printed too (it adds to the load it measures).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import struct
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_graph import PROGRESS, _children, _cpu_s, _node_name  # noqa: E402

from mmr_bringup.graph import RT_PRIORITY  # noqa: E402

DEFAULT_SCENARIOS = ['ch4_exp', 'ch4_sim_3robots']


class Probe:
    """Arrival wall times and stamps of one robot's joint_states and effort_command."""

    def __init__(self, domain_id: int, robot: str) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from sensor_msgs.msg import JointState

        from mmr_msgs.msg import JointEffortCommand
        from mmr_ros import qos

        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = Node('bench_realtime_probe', context=self.ctx, enable_rosout=False)
        self.states: list[tuple[float, int]] = []
        self.commands: list[tuple[float, int]] = []
        for kind, topic, qp, out in (
            (JointState, f'/{robot}/joint_states', qos.STATE, self.states),
            (JointEffortCommand, f'/{robot}/effort_command', qos.CONTROL, self.commands),
        ):
            self.node.create_subscription(
                kind,
                topic,
                lambda b, out=out: out.append((time.monotonic(), _stamp(b))),
                qp,
                raw=True,
            )
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.cpu = 0.0
        self.priority = 'normal priority'  # what scheduling() got
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        t0 = time.thread_time()
        while self.ctx.ok():
            try:
                self.ex.spin_once(timeout_sec=0.05)
            except Exception:  # shut down while spinning
                break
        self.cpu = time.thread_time() - t0

    def scheduling(self, priority: int) -> str:
        """Every thread of this process (the probe's spin thread and Fast DDS's) in SCHED_RR at
        ``priority`` as the run's control loop (mmr_bringup.graph.RT_PRIORITY), 0: back to normal.
        Called after ``mmr run`` was started, so that it does not inherit the class; its jitter
        figures are then the loop's, not a normal process's wake-up beside it. What it got."""
        policy = os.SCHED_RR if priority else os.SCHED_OTHER
        try:
            for tid in os.listdir('/proc/self/task'):
                os.sched_setscheduler(int(tid), policy, os.sched_param(priority))
        except OSError as exc:
            return f'normal priority ({exc.strerror})'
        return f'SCHED_RR {priority}' if priority else 'normal priority'

    def close(self) -> None:
        self.scheduling(0)
        self.ctx.try_shutdown()
        self.thread.join(5)
        self.node.destroy_node()


def _stamp(buf: bytes) -> int:
    """The header stamp [ns] of a CDR-serialised message that starts with std_msgs/Header."""
    sec, nsec = struct.unpack_from('<iI', buf, 4)
    return sec * 1_000_000_000 + nsec


def _pct(values: list[float], q: float) -> float:
    if not values:
        return float('nan')
    s = sorted(values)
    return s[min(len(s) - 1, int(q * (len(s) - 1) + 0.5))]


def _jitter(arrivals: list[tuple[float, int]], period: float) -> list[float]:
    """|consecutive new-stamp arrival gap - period| [ms] (a re-published stamp is skipped)."""
    seen, t = set(), []
    for wall, stamp in arrivals:
        if stamp not in seen:
            seen.add(stamp)
            t.append(wall)
    return [abs(b - a - period) * 1e3 for a, b in zip(t, t[1:], strict=False)]


def _latency(states, commands) -> list[float]:
    first_state: dict[int, float] = {}
    for wall, stamp in states:
        first_state.setdefault(stamp, wall)
    out, seen = [], set()
    for wall, stamp in commands:
        if stamp in first_state and stamp not in seen:
            seen.add(stamp)
            out.append((wall - first_state[stamp]) * 1e3)
    return out


def _scenario_file(scenario: str, control_period: float | None, tmp: Path) -> str:
    """The scenario, or a copy of it with every law's control period set to ``control_period``."""
    if control_period is None:
        return scenario
    from mmr_bringup.graph import scenario_path

    d = yaml.safe_load(Path(scenario_path(scenario)).read_text())
    d['control_period'] = control_period
    d['name'] = f'{d["name"]}_{control_period * 1e3:g}ms'
    path = tmp / f'{d["name"]}.yaml'
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return str(path)


def _mmr_run(target: str, duration: float, realtime: bool, out: Path, env: dict, robot: str):
    """One mmr run. Returns (exit code, metrics, params, CPU samples, node names, probe, tail):
    CPU samples are (wall time, sim time of the last progress report, {pid: CPU s}) every
    0.25 s of wall time."""
    cmd = ['mmr', 'run', target, '--duration', f'{duration:g}', '--no-record', '--out', str(out)]
    if realtime:
        cmd.insert(3, '--realtime')
    probe = Probe(int(env['ROS_DOMAIN_ID']), robot) if realtime else None
    proc = subprocess.Popen(
        cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    if probe is not None:
        probe.priority = probe.scheduling(RT_PRIORITY)
    samples: list[tuple[float, float, dict[int, float]]] = []
    names: dict[int, str] = {}
    tail: list[str] = []
    sim_t = [0.0]

    def sample() -> None:
        while proc.poll() is None:
            pids = _children(proc.pid)
            for p in pids:
                try:  # read again each time: a child just forked still shows mmr run's name
                    names[p] = _node_name(p)
                except (IndexError, OSError):  # the process is ending: an empty command line
                    pass
            cpu = {p: c for p in pids if (c := _cpu_s(p)) is not None}
            samples.append((time.monotonic(), sim_t[0], cpu))
            time.sleep(0.25)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    try:
        for line in proc.stdout:
            tail.append(line)
            del tail[:-60]
            m = PROGRESS.search(line)
            if m:
                sim_t[0] = float(m.group(1))
        rc = proc.wait()
    finally:
        if proc.poll() is None:
            proc.kill()
        if probe is not None:
            probe.close()
        sampler.join(2)
    read = lambda name, load: load((out / name).read_text()) if (out / name).exists() else {}  # noqa: E731
    metrics = read('metrics.json', json.loads)
    params = read('params.yaml', yaml.safe_load)
    return rc, metrics, params, samples, names, probe, tail


def _cpu_lines(samples, names, since: float, period: float | None) -> tuple[list[str], float]:
    """Per node CPU between the first sample at wall time >= ``since`` (with every node up) and
    the last: per control period of sim time (``period`` given: lockstep, sim time from the
    progress reports) or as a share of a core (real time). Returns the lines and the sum."""
    n = max((len(c) for _, _, c in samples), default=0)
    window = [s for s in samples if s[0] >= since and len(s[2]) == n and n]
    if period is not None:
        window = [s for s in window if s[1] > 0.0]
    if len(window) < 2:
        return ['    (too few CPU samples for a figure)'], float('nan')
    (w0, t0, c0), (w1, t1, c1) = window[0], window[-1]
    per = (t1 - t0) / period if period is not None else w1 - w0
    if per <= 0:
        return ['    (no sim time advanced between the CPU samples)'], float('nan')
    lines, total = [], 0.0
    for pid in sorted(set(c0) & set(c1), key=lambda p: names.get(p, '?')):
        v = (c1[pid] - c0[pid]) / per
        total += v
        if period is not None:
            lines.append(f'    {names.get(pid, "?"):<22} {v * 1e3:8.2f} ms CPU per period')
        else:
            lines.append(f'    {names.get(pid, "?"):<22} {v:8.0%} of a core')
    if period is not None:
        lines.append(f'    {"sum":<22} {total * 1e3:8.2f} ms CPU per {period * 1e3:g} ms period')
    else:
        lines.append(f'    {"sum":<22} {total:8.0%} of a core ({os.cpu_count()} cores)')
    return lines, total


def bench(scenario: str, control_period, duration: float, busy: int) -> None:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    env['ROS_DOMAIN_ID'] = env.get('ROS_DOMAIN_ID') or str(random.randint(200, 232))
    from mmr_bringup.graph import scenario_path
    from mmr_control.scenario import Scenario

    with tempfile.TemporaryDirectory(prefix='bench_realtime_') as tmp:
        tmp = Path(tmp)
        target = _scenario_file(scenario, control_period, tmp)
        sc = Scenario.load(scenario_path(target) if target == scenario else Path(target))
        robot = sc.robots[0].name
        load = os.getloadavg()[0]
        spinners = [
            subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(busy)
        ]
        try:
            t_start = time.monotonic()
            rc, metrics, params, samples, names, probe, tail = _mmr_run(
                target, duration, True, tmp / 'rt', env, robot
            )
            wall = time.monotonic() - t_start
        finally:
            for s in spinners:
                s.kill()
                s.wait()
        sim = params.get('/sim', {}).get('ros__parameters', {})
        period = float(sim.get('control_period', 0.005))
        print(
            f'\n== {sc.name}: {len(sc.robots)} robots, --realtime, {period * 1e3:g} ms period, '
            f'--duration {duration:g}; {busy} busy processes; load {load:.2f} at the start; '
            f'ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}; {wall:.0f} s wall',
            flush=True,
        )
        failure = metrics.get('failure')
        if not metrics:
            print(f'  ended: exit {rc}, no metrics.json:\n' + ''.join(tail[-15:]))
            return
        if failure:
            print(
                f'  ended: FAILED after {metrics.get("duration_s", 0):.2f} s, exit {rc}: {failure}'
            )
        else:
            print(f'  ended: complete, exit {rc}, {metrics.get("duration_s", 0):.2f} s of sim time')
        # The running phase: from the first command on (the controllers command once the
        # coordinator started the trajectory; before it the world is held).
        t_cmd = probe.commands[0][0] if probe.commands else float('inf')
        s_cmd = probe.commands[0][1] if probe.commands else 0
        states = [a for a in probe.states if a[1] >= s_cmd]
        js, cj = _jitter(states, period), _jitter(probe.commands, period)
        lat = _latency(states, probe.commands)
        for what, v in (('sim period jitter', js), ('controller period jitter', cj)):
            print(
                f'  {what:<26} p50 {_pct(v, 0.5):6.2f}  p99 {_pct(v, 0.99):6.2f}  max '
                f'{max(v, default=float("nan")):6.2f} ms  ({len(v)} periods of {robot})'
            )
        print(
            f'  {"state -> command latency":<26} p50 {_pct(lat, 0.5):6.2f}  p99 '
            f'{_pct(lat, 0.99):6.2f} ms  ({len(lat)} of {len(states)} states answered)'
        )
        print(
            f'  the sim missed {metrics.get("missed_commands_sim")} commands (all robots, the '
            f'held start included); controllers\' deadline misses '
            f'{metrics.get("deadline_misses")}; real-time factor '
            f'{metrics.get("real_time_factor") or float("nan"):.3f}'
        )
        rms = metrics.get('position_rms_m')
        print(
            f'  probe CPU (raw takes in this process, {probe.priority}): '
            f'{probe.cpu / max(wall, 1e-9):.0%} of a core'
        )
        # From 2 s before the first command (the held start, every node up) to the end: the
        # CPU times tick in 10 ms, too coarse for the running phase alone when it is short.
        print('  CPU of each node from 2 s before the first command to the end (share of a core):')
        print('\n'.join(_cpu_lines(samples, names, t_cmd - 2.0, None)[0]))
        # The demand: the same graph in lockstep, which waits for every node (no node starved).
        ls_duration = duration if rms is not None and not failure else min(duration, 6.0)
        env2 = dict(env, ROS_DOMAIN_ID=str((int(env['ROS_DOMAIN_ID']) - 199) % 33 + 200))
        _, m2, _, s2, n2, _, _ = _mmr_run(target, ls_duration, False, tmp / 'ls', env2, robot)
        lines, total = _cpu_lines(s2, n2, 0.0, period)
        ls_end = f'FAILED: {m2["failure"]}' if m2.get('failure') else 'complete'
        print(
            f'  the same graph in lockstep, --duration {ls_duration:g} ({ls_end}); what one '
            'period costs:'
        )
        print('\n'.join(lines))
        if total == total:
            floor = total / os.cpu_count()
            verdict = 'can' if floor < period else 'CANNOT'
            print(
                f'  floor: {floor * 1e3:.2f} ms of wall per period on {os.cpu_count()} cores '
                f'against the {period * 1e3:g} ms period: this machine {verdict} hold this rate'
            )
        ls = m2.get('position_rms_m')
        if rms is not None and not failure and ls:
            print(
                f'  tracking: position RMS {rms * 1e3:.3f} mm real time, {ls * 1e3:.3f} mm '
                f'lockstep: ratio {rms / ls:.2f} (goal <= 1.5)'
            )
        sys.stdout.flush()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('scenarios', nargs='*', default=DEFAULT_SCENARIOS)
    ap.add_argument('--duration', type=float, default=60.0, help='sim time of each run [s]')
    ap.add_argument(
        '--busy',
        type=int,
        nargs='*',
        default=[0, 2],
        help='busy processes beside the graph, one run each (default: 0 and 2)',
    )
    ap.add_argument(
        '--control-period',
        type=float,
        nargs='*',
        default=[None],
        help='control periods to run at [s] (default: the scenario\'s)',
    )
    args = ap.parse_args()
    print(
        f'real time: the lab rate against the sim, {os.cpu_count()} cores, '
        f'{time.strftime("%Y-%m-%d %H:%M")}; goals: p99 period jitter <= 0.5 ms, deadline misses '
        '< 0.1 %, state -> command p99 <= 2 ms, tracking RMS <= 1.5 x lockstep',
        flush=True,
    )
    for scenario in args.scenarios:
        for cp in args.control_period:
            for busy in args.busy:
                bench(scenario, cp, args.duration, busy)


if __name__ == '__main__':
    main()
