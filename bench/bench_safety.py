# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Benchmark: the hw node's and the sim's safety times, with both cores busy (docs/safety.md).

Run after ``source scripts/env.sh``::

    python bench/bench_safety.py              # 5 repetitions of each, 2 busy loops beside
    python bench/bench_safety.py --idle       # without the busy loops
    python bench/bench_safety.py --runs 10
    python bench/bench_safety.py --only sim   # only the sim rows (or --only hw)
    python bench/bench_safety.py --domain-id 181   # ROS domain (default: 200 + pid % 30)

hw rows:

One hw node (one robot) against the emulated base board and MX-64T bus on ptys, as in
``tests/test_hw_node.py``, with as many busy-looping processes as the machine has cores. Timed
from this process's view of the emulated devices (the emulators run here, on the same loaded
cores):

* **watchdog**: commands stop → Goal Torque 0 on every servo (``watchdog_timeout`` 0.1 s);
* **e-stop**: ``/estop`` published → Torque Enable 0 on every servo (a fresh node each run: it
  latches);
* **SIGKILL**: the node killed → Torque Enable 0 on every servo (the guardian; a fresh node);
* **SIGSTOP**: the node frozen → Torque Enable 0 on every servo (the guardian's heartbeat watch
  kills it after ``FREEZE_TIMEOUT``; a fresh node), and how often the guardian took a running
  node for frozen (false freezes, from the nodes' logs of the other rigs).

sim rows: the sim node (``python -m mmr_sim.sim_node``, the default world: 2 robots and the
object, ``thesis_sim``) from a params file in **real-time** mode (not lockstep), a fresh process
each run, ``team_stop_misses`` 0 (off, so the hold below is timed alone), and a fake controller
here publishing non-zero torques on every ``/mmr<i>/effort_command`` at the control rate (200 Hz).
Timed in wall time, at this process's reception of ``/mmr1/joint_states``:

* **sim command timeout**: the fake commands stop → the first joint state whose ``effort`` is all
  zero (the real-time hold, ``command_timeout`` 0.5 s), from the last command published;
* **sim e-stop**: ``/estop`` published (``mmr_ros.estop.QOS``, commands going on) → the first
  joint state whose ``effort`` is all zero (after the timeout row, on the same process: it
  latches);

each also as a stamp lag: the sim time of that zero-effort state minus that of the last state
received before the command stopped or the e-stop was published. And the sim's late periods
(``/sim/status.late_periods``: periods started more than one control period late), summed.

Prints median and max of each, and the machine's load; asserts nothing.
"""

import argparse
import math
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool

from mmr_hw import mx64
from mmr_hw.emulators.base_board import BaseRadio
from mmr_hw.emulators.mx64_bus import MX64Bus
from mmr_hw.emulators.pty_device import PtyDevice
from mmr_hw.guardian import FREEZE_TIMEOUT
from mmr_msgs.msg import JointEffortCommand, SimStatus
from mmr_ros import estop
from mmr_ros.qos import COMMAND, STATE, STATUS

ADDR = 0x0013A20040000001
IDS = [1, 2, 3, 4]
JOINTS = ['wheel_right_joint', 'wheel_left_joint', 'joint_1', 'joint_2', 'joint_3', 'joint_4']
TAU = [0.2, 0.2, 0.3, 0.3, 0.0, 0.0]
WATCHDOG = 0.1  # [s] the node's watchdog_timeout here (the default)


def _start(cmd: list[str], env: dict, log: Path):
    """A node process with its output in ``log``: (process, open log file)."""
    fh = open(log, 'w')  # noqa: SIM115 (closed by _stop)
    return subprocess.Popen(cmd, env=env, stdout=fh, stderr=subprocess.STDOUT), fh


def _stop(proc: subprocess.Popen, log) -> None:
    """SIGINT a node (SIGKILL after 10 s) and close its log file."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
    log.close()


class Rig:
    """One hw node over fresh emulators, and a node here that commands it."""

    def __init__(self, domain: int, tmp: Path) -> None:
        self.radio, self.bus = BaseRadio([ADDR], escaped=True), MX64Bus(IDS)
        self.base_dev = PtyDevice(self.radio).start()
        self.dxl_dev = PtyDevice(self.bus).start()
        params = {
            'robots': ['mmr1'],
            'params': 'mob_ets',
            'control_rate': 100.0,
            'grasps': [0.0, -0.3, 0.0, 0.0, 0.0, math.pi / 2],
            'mmr1': {'initial_pose': [0.5, -0.2, 0.0]},
        }
        path = tmp / f'params-{time.monotonic_ns()}.yaml'
        path.write_text(yaml.safe_dump({'/hw': {'ros__parameters': params}}))
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        sets = {
            'dynamixel_port': self.dxl_dev.port,
            'base_port': self.base_dev.port,
            'base_address': f"'{ADDR:#x}'",
            'xbee_api_mode': 2,
            'servo_ids': IDS,
            'servo_directions': [1, -1, 1, 1],
            'base_rate': 20.0,
            'watchdog_timeout': WATCHDOG,
            # The watchdog is timed alone, then the e-stop on the same node: the team stop
            # (0.5 s of silence latches a team fault) would come between them.
            'team_stop_timeout': 0.0,
            'max_comm_errors': 40,
        }
        cmd = [sys.executable, '-m', 'mmr_hw.hw_node', '--ros-args', '--params-file', str(path)]
        for k, v in sets.items():
            cmd += ['-p', f'{k}:={v}']
        self.log = tmp / f'hw-{time.monotonic_ns()}.log'
        self.proc, self._fh = _start(cmd, env, self.log)
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = Node('bench_safety', context=self.ctx)
        self.js = 0
        self.node.create_subscription(JointState, '/mmr1/joint_states', self._on_js, STATE)
        self.pub = self.node.create_publisher(JointEffortCommand, '/mmr1/effort_command', COMMAND)
        self.estop = self.node.create_publisher(Bool, '/estop', 10)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        end = time.monotonic() + 60
        while self.js < 5:
            if time.monotonic() > end or self.proc.poll() is not None:
                raise RuntimeError(f'the hw node did not come up:\n{self.log.read_text()}')
            self.ex.spin_once(timeout_sec=0.05)

    def _on_js(self, _m) -> None:
        self.js += 1

    def command(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.pub.publish(JointEffortCommand(name=JOINTS, effort=TAU))
            self.ex.spin_once(timeout_sec=0.01)

    def until(self, cond, timeout: float = 10.0, spin: bool = True) -> float:
        """Seconds until ``cond()`` (polled every 1 ms), or NaN."""
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if cond():
                return time.monotonic() - t0
            if spin:
                self.ex.spin_once(timeout_sec=0.001)
            else:
                time.sleep(0.001)
        return float('nan')

    def estop_matched(self) -> bool:
        return self.estop.get_subscription_count() > 0

    def goal_torque_zero(self) -> bool:
        return all(self.bus.servos[i].word(71) & mx64.MAGNITUDE_MAX == 0 for i in IDS)

    def torque_disabled(self) -> bool:
        return all(self.bus.servos[i].table[24] == 0 for i in IDS)

    def close(self) -> None:
        _stop(self.proc, self._fh)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)
        time.sleep(0.3)  # the guardian writes torque off once the node is gone
        self.base_dev.close()
        self.dxl_dev.close()


SIM_ROBOTS = 2  # the sim's default world
SIM_PERIOD = 0.005  # [s] the sim's control period (the default), the fake controller's too
SIM_HOLD = 0.5  # [s] the sim's command_timeout here (the default)
SIM_TAU = [0.5, 0.5, 1.0, 1.0, 0.5, 0.2]  # [N.m] non-zero on every joint, within the limits


class SimRig:
    """One real-time sim node, and a fake controller here that commands every robot."""

    def __init__(self, domain: int, tmp: Path) -> None:
        params = {
            'mode': 'realtime',
            'robots': SIM_ROBOTS,
            'control_period': SIM_PERIOD,
            'command_timeout': SIM_HOLD,
            'team_stop_misses': 0,
        }
        path = tmp / f'sim-params-{time.monotonic_ns()}.yaml'
        path.write_text(yaml.safe_dump({'/sim': {'ros__parameters': params}}))
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        cmd = [sys.executable, '-m', 'mmr_sim.sim_node', '--ros-args', '--params-file', str(path)]
        self.log = tmp / f'sim-{time.monotonic_ns()}.log'
        self.proc, self._fh = _start(cmd, env, self.log)
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = Node('bench_safety_sim', context=self.ctx)
        #: /mmr1/joint_states as (wall time received, stamp [ns], effort all zero).
        self.js: list[tuple[float, int, bool]] = []
        self.status: SimStatus | None = None
        self.node.create_subscription(JointState, '/mmr1/joint_states', self._on_js, STATE)
        self.node.create_subscription(SimStatus, '/sim/status', self._on_status, STATUS)
        self.pubs = [
            self.node.create_publisher(JointEffortCommand, f'/mmr{i + 1}/effort_command', COMMAND)
            for i in range(SIM_ROBOTS)
        ]
        self.estop = self.node.create_publisher(Bool, estop.TOPIC, estop.QOS)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        end = time.monotonic() + 60
        while len(self.js) < 5 or self.estop.get_subscription_count() == 0:
            if time.monotonic() > end or self.proc.poll() is not None:
                raise RuntimeError(f'the sim node did not come up:\n{self.log.read_text()}')
            self.ex.spin_once(timeout_sec=0.05)

    def _on_js(self, m: JointState) -> None:
        zero = len(m.effort) > 0 and all(e == 0.0 for e in m.effort)
        stamp = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
        self.js.append((time.monotonic(), stamp, zero))

    def _on_status(self, m: SimStatus) -> None:
        self.status = m

    def command(self, seconds: float, until_zero_after: float | None = None) -> float:
        """Publish SIM_TAU to every robot every control period (on a wall-clock schedule) for
        ``seconds``, or, with ``until_zero_after``, until a zero-effort joint state received
        after that time (at most ``seconds``). Returns the wall time of the last publish."""
        t_end = time.monotonic() + seconds
        t_next = last = time.monotonic()
        while (now := time.monotonic()) < t_end:
            if until_zero_after is not None and self.first_zero(until_zero_after) is not None:
                break
            if now >= t_next:
                for pub in self.pubs:
                    pub.publish(JointEffortCommand(name=JOINTS, effort=SIM_TAU))
                last = time.monotonic()
                t_next += SIM_PERIOD
                if t_next < last:  # fell behind: no burst to catch up
                    t_next = last + SIM_PERIOD
            self.ex.spin_once(timeout_sec=max(0.0, min(t_next, t_end) - time.monotonic()))
        return last

    def first_zero(self, after: float) -> tuple[float, int] | None:
        """(wall time, stamp) of the first zero-effort joint state received after ``after``."""
        for t, stamp, zero in self.js:
            if t > after and zero:
                return t, stamp
        return None

    def measure(self, t0: float, timeout: float = 10.0, command: bool = False):
        """(wall [s], stamp lag [s]) from ``t0`` to the first zero-effort joint state received
        after it (NaN, NaN if none within ``timeout``), commanding meanwhile if ``command``."""
        before = [stamp for t, stamp, _ in self.js if t <= t0]
        if command:
            self.command(timeout, until_zero_after=t0)
        end = t0 + timeout
        while (hit := self.first_zero(t0)) is None and time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.001)
        if hit is None or not before:
            return float('nan'), float('nan')
        return hit[0] - t0, (hit[1] - before[-1]) * 1e-9

    def commanded(self, since: float) -> bool:
        """A joint state received after ``since`` carried the commanded (non-zero) torques."""
        return any(t > since and not zero for t, _, zero in self.js)

    def close(self) -> str:
        """Stop the node; returns 'late periods/periods' from its last /sim/status."""
        st = self.status
        late = f'{st.late_periods}/{st.step}' if st is not None else '?'
        _stop(self.proc, self._fh)
        self.ex.shutdown(timeout_sec=0.5)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)
        return late


def _sim_run(domain: int, tmp: Path, times: dict[str, list[float]]) -> str:
    """One fresh sim process: the command timeout, then the e-stop. Returns its late periods
    (of its periods)."""
    rig = SimRig(domain, tmp)
    try:
        t = time.monotonic()
        rig.command(0.5)
        if not rig.commanded(t):
            raise RuntimeError(f'the sim never applied the commands:\n{rig.log.read_text()}')
        t_last = rig.command(0.5)  # then silence: the hold, then zero torque
        wall, lag = rig.measure(t_last)
        times['sim_timeout'].append(wall)
        times['sim_timeout_stamp'].append(lag)
        t = time.monotonic()
        rig.command(0.5)  # commanded again (the hold does not latch)
        if not rig.commanded(t):
            raise RuntimeError(f'the sim did not apply commands again:\n{rig.log.read_text()}')
        t0 = time.monotonic()
        rig.estop.publish(Bool(data=True))
        wall, lag = rig.measure(t0, command=True)  # the controller goes on commanding
        times['sim_estop'].append(wall)
        times['sim_estop_stamp'].append(lag)
    finally:
        late = rig.close()
    return late


def _fmt(xs: list[float]) -> str:
    ok = [x for x in xs if not math.isnan(x)]
    miss = len(xs) - len(ok)
    if not ok:
        return 'never'
    s = f'median {statistics.median(ok) * 1e3:6.1f} ms, max {max(ok) * 1e3:6.1f} ms'
    return s + (f' ({miss} of {len(xs)} never)' if miss else '')


def _domain_id(text: str) -> int:
    n = int(text)
    if not 0 <= n <= 232:
        raise argparse.ArgumentTypeError(f'{n} is not a ROS domain id (0..232)')
    return n


def _hw_runs(args, domain: int, tmp: Path, times: dict, logs: list[str]) -> None:
    for run in range(args.runs):
        rig = Rig(domain, tmp)  # watchdog, then e-stop (latches)
        try:
            rig.command(0.5)
            times['watchdog'].append(rig.until(rig.goal_torque_zero))
            rig.command(0.5)
            if math.isnan(rig.until(rig.estop_matched)):
                raise RuntimeError('the hw node never subscribed to /estop')
            rig.estop.publish(Bool(data=True))
            times['estop'].append(rig.until(rig.torque_disabled))
        finally:
            rig.close()
        logs.append(rig.log.read_text())
        rig = Rig(domain, tmp)  # SIGKILL: the guardian
        try:
            rig.command(0.5)
            rig.proc.send_signal(signal.SIGKILL)
            times['sigkill'].append(rig.until(rig.torque_disabled, spin=False))
        finally:
            rig.close()
        logs.append(rig.log.read_text())
        rig = Rig(domain, tmp)  # SIGSTOP: the guardian's heartbeat watch
        try:
            rig.command(0.5)
            rig.proc.send_signal(signal.SIGSTOP)
            times['sigstop'].append(rig.until(rig.torque_disabled, spin=False))
        finally:
            rig.close()
        print(f'  hw run {run + 1}/{args.runs} done', file=sys.stderr, flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--runs', type=int, default=5)
    ap.add_argument('--idle', action='store_true', help='no busy loops beside')
    ap.add_argument('--only', choices=['sim', 'hw'], help='only the sim rows, or only the hw rows')
    ap.add_argument('--domain-id', type=_domain_id, help='ROS domain id (default: 200 + pid %% 30)')
    args = ap.parse_args()
    domain = 200 + os.getpid() % 30 if args.domain_id is None else args.domain_id
    cores = os.cpu_count() or 1
    busy = []
    if not args.idle:
        busy = [subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(cores)]
    rows = ['watchdog', 'estop', 'sigkill', 'sigstop']
    rows += ['sim_timeout', 'sim_timeout_stamp', 'sim_estop', 'sim_estop_stamp']
    times: dict[str, list[float]] = {k: [] for k in rows}
    logs: list[str] = []  # of the hw rigs not stopped on purpose
    late: list[str] = []  # of each sim process
    try:
        time.sleep(1.0)
        load = os.getloadavg()[0]
        with tempfile.TemporaryDirectory(prefix='bench-safety-') as tmp:
            if args.only != 'sim':
                _hw_runs(args, domain, Path(tmp), times, logs)
            if args.only != 'hw':
                for run in range(args.runs):
                    late.append(_sim_run(domain, Path(tmp), times))
                    print(f'  sim run {run + 1}/{args.runs} done', file=sys.stderr, flush=True)
        load_end = os.getloadavg()[0]
    finally:
        for p in busy:
            p.kill()
    what = 'idle' if args.idle else f'{cores} busy loops on {cores} cores'
    if args.only != 'sim':
        print(f'hw node safety times over the emulators, {what}, load {load:.2f}, {args.runs} runs')
        print(
            f'  watchdog (commands stop -> Goal Torque 0; timeout {WATCHDOG:g} s): '
            f'{_fmt(times["watchdog"])}'
        )
        print(f'  e-stop (/estop -> Torque Enable 0):                   {_fmt(times["estop"])}')
        print(f'  SIGKILL of the node -> Torque Enable 0 (guardian):    {_fmt(times["sigkill"])}')
        print(
            f'  SIGSTOP of the node -> Torque Enable 0 (guardian, heartbeat {FREEZE_TIMEOUT:g} s): '
            f'{_fmt(times["sigstop"])}'
        )
        frozen = sum(log.count(' frozen (no heartbeat') for log in logs)
        print(f'  false freezes (the guardian killed a node that was not stopped): {frozen}')
    if args.only != 'hw':
        print(
            f'sim node (real time, {SIM_ROBOTS} robots, control period {SIM_PERIOD * 1e3:g} ms) '
            f'safety times, wall, at /mmr1/joint_states, {what}, load {load:.2f}, {args.runs} runs'
        )
        print(
            f'  command timeout (commands stop -> zero effort; hold {SIM_HOLD:g} s): '
            f'{_fmt(times["sim_timeout"])}'
        )
        print(
            f'    its stamp lag (sim time):                            '
            f'{_fmt(times["sim_timeout_stamp"])}'
        )
        print(
            f'  e-stop (/estop -> zero effort, commands going on):     {_fmt(times["sim_estop"])}'
        )
        print(
            f'    its stamp lag (sim time):                            '
            f'{_fmt(times["sim_estop_stamp"])}'
        )
        print(
            '  late periods of the sim (> 1 control period late) / its periods, per run: '
            + ', '.join(late)
        )
    print(f'  load at the end: {load_end:.2f}')


if __name__ == '__main__':
    main()
