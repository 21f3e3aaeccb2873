# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The sim node as a separate OS process over real DDS (loopback, own domain), in lockstep.

A minimal commander in this process answers each /mmr<i>/joint_states (step k = stamp /
control_period) with a JointEffortCommand of step k whose torques depend on k only.
"""

import math
import signal
import subprocess
import sys
import threading
import time

import pytest
import rclpy
from graph_run import stop_process
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState

from mmr_msgs.msg import JointEffortCommand, SimStatus
from mmr_ros import qos

# The sim node as a process, and a DDS participant here.
pytestmark = pytest.mark.system

JOINTS = ['wheel_right_joint', 'wheel_left_joint', 'joint_1', 'joint_2', 'joint_3', 'joint_4']
T = 0.005  # control period [s] (node default)


def start_sim(env: dict, *params: str) -> subprocess.Popen:
    args = [sys.executable, '-m', 'mmr_sim.sim_node', '--ros-args']
    for p in params:
        args += ['-p', p]
    return subprocess.Popen(
        args, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def efforts(k: int, i: int) -> list[float]:
    """A torque sequence that depends on the step only (wheels and arm) [N.m]."""
    return [20.0 * math.sin(0.05 * k + i), 20.0 * math.cos(0.05 * k), 5.0, 30.0, 10.0, 2.0]


class Commander:
    """Answers robot states with commands in its own context and domain (background thread)."""

    def __init__(self, domain_id: int, n: int, answer=None, last_step: int = 10**9) -> None:
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = Node('commander', context=self.ctx)
        self.answer = answer or (lambda i, k: (JOINTS, efforts(k, i)))
        self.last_step = last_step
        self.states: list[dict[int, tuple]] = [{} for _ in range(n)]
        self.status: SimStatus | None = None
        self.pubs = [
            self.node.create_publisher(
                JointEffortCommand, f'/mmr{i + 1}/effort_command', qos.CONTROL
            )
            for i in range(n)
        ]
        for i in range(n):
            self.node.create_subscription(
                JointState,
                f'/mmr{i + 1}/joint_states',
                lambda m, i=i: self._on_state(i, m),
                qos.STATE,
            )
        self.node.create_subscription(SimStatus, '/sim/status', self._on_status, qos.STATUS)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while self.ctx.ok():
            try:
                self.ex.spin_once(timeout_sec=0.05)
            except Exception:  # context shut down while spinning
                return

    def _on_state(self, i: int, m: JointState) -> None:
        k = round((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9) / T)
        if k in self.states[i]:
            return  # a re-published state: already answered
        self.states[i][k] = (tuple(m.position), tuple(m.velocity), tuple(m.effort))
        if k > self.last_step:
            return
        ans = self.answer(i, k)
        if ans is None:
            return
        names, eff = ans
        cmd = JointEffortCommand(step=k, name=list(names), effort=list(eff))
        self.pubs[i].publish(cmd)

    def _on_status(self, m: SimStatus) -> None:
        self.status = m

    def wait(self, cond, timeout: float) -> bool:
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            if cond():
                return True
            time.sleep(0.02)
        return False

    def close(self) -> None:
        self.ex.shutdown(timeout_sec=0.5)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)
        self.thread.join(timeout=2.0)


def _run_sequence(ros_env: dict, domain: int, k_last: int) -> list[dict[int, tuple]]:
    cmd = Commander(domain, 2, last_step=k_last)
    proc = start_sim(ros_env, 'command_timeout:=2.0', 'startup_timeout:=20.0')
    try:
        ok = cmd.wait(lambda: all(k_last in s for s in cmd.states), 60.0)
        rc, err = stop_process(proc, 10.0, 'sim')
    finally:
        cmd.close()
    assert ok, f'lockstep did not reach step {k_last}:\n{err}'
    assert rc == 0, err
    assert cmd.status is not None
    return [{k: v for k, v in s.items() if k <= k_last} for s in cmd.states]


def test_lockstep_same_commands_same_states(ros_env, ros_domain_id):
    """Two lockstep runs answered with the same command sequence publish identical states.

    Truth: determinism of the lockstep contract (DESIGN.md "Time"): the same inputs per step
    give bit-identical joint states; every step 0..k_last must be present in both runs.
    """
    k_last = 120  # 0.6 s of sim time
    a = _run_sequence(ros_env, ros_domain_id, k_last)
    b = _run_sequence(ros_env, ros_domain_id, k_last)
    for i in range(2):
        assert sorted(a[i]) == list(range(k_last + 1))
        assert a[i] == b[i]
    # The torques moved the robots (so the comparison is not between two resting worlds).
    assert abs(a[0][k_last][0][0] - a[0][0][0][0]) > 1e-3


def test_missed_commands_counted_and_clean_sigint(ros_env, ros_domain_id):
    """Robot 2 stops answering after step 20: the sim keeps stepping, counts its misses; SIGINT
    then ends the node with exit code 0 and no traceback."""
    cmd = Commander(
        ros_domain_id,
        2,
        answer=lambda i, k: None if (i == 1 and k > 20) else (JOINTS, efforts(k, i)),
    )
    proc = start_sim(ros_env, 'command_timeout:=0.02', 'startup_timeout:=20.0')
    try:
        ok = cmd.wait(lambda: cmd.status is not None and cmd.status.step > 80, 60.0)
        st = cmd.status
        t0 = time.monotonic()
        rc, err = stop_process(proc, 10.0, 'sim')
        dt = time.monotonic() - t0
    finally:
        cmd.close()
    assert ok, err
    # Robot 2 missed every step after 20 (each step after 20 up to the status step, within the
    # one step in flight); robot 1 answered them (it may miss a few at start-up only).
    assert st.missed_commands[1] >= st.step - 21 - 1
    assert st.missed_commands[0] <= 21
    assert rc == 0, err
    assert dt < 5.0
    assert 'Traceback' not in err, err


def test_bad_commands_rejected_and_counted(ros_env, ros_domain_id):
    """NaN, wrong length and unknown joint names are rejected and counted in /sim/status."""

    def answer(i: int, k: int):
        if k % 3 == 0 and i == 0:
            return JOINTS, [float('nan')] + [0.0] * 5
        if k % 3 == 1 and i == 0:
            return JOINTS[:5], [0.0] * 5
        if k % 3 == 2 and i == 0:
            return [*JOINTS[:5], 'joint_7'], [0.0] * 6
        return JOINTS, [0.0] * 6

    cmd = Commander(ros_domain_id, 2, answer=answer)
    proc = start_sim(ros_env, 'command_timeout:=2.0', 'startup_timeout:=20.0')
    try:
        ok = cmd.wait(lambda: cmd.status is not None and cmd.status.step > 30, 60.0)
        st = cmd.status
        rc, err = stop_process(proc, 10.0, 'sim')
    finally:
        cmd.close()
    assert ok, err
    # Every answered step of robot 1 was bad; robot 2 sent only good commands.
    assert st.rejected_commands[0] >= st.step - st.missed_commands[0] - 1
    assert st.rejected_commands[0] > 20
    assert st.rejected_commands[1] == 0
    assert rc == 0, err


@pytest.mark.parametrize(
    ('param', 'name'),
    [
        ('mode:=fast', 'mode'),
        ('physics_rate_hz:=-1000.0', 'physics_rate_hz'),
        ('robots:=0', 'robots'),
        ('params:=nope', 'params'),
    ],
)
def test_bad_parameter_exits_nonzero_naming_it(ros_env, param, name):
    proc = start_sim(ros_env, param)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0
    lines = [ln for ln in err.splitlines() if ln.startswith('sim:')]
    assert len(lines) == 1 and f'parameter {name}' in lines[0], err
    assert 'Traceback' not in err, err


def test_realtime_sim_serves_commands_again_after_falling_behind(ros_env, ros_domain_id):
    """Real time: the sim process is frozen (SIGSTOP) for 1 s, far behind its schedule. The
    late period is counted on /sim/status and the schedule restarts, so the commands of the
    periods after it are applied again (before the fix, a sim that had fallen behind never
    spun its executor again: every later period a miss)."""
    cmd = Commander(ros_domain_id, 2)
    proc = start_sim(ros_env, 'mode:=realtime', 'command_timeout:=0.05')
    try:
        ok = cmd.wait(lambda: cmd.status is not None and cmd.status.step > 200, 60.0)
        assert ok, 'the real-time sim did not reach step 200'
        before = cmd.status
        proc.send_signal(signal.SIGSTOP)
        time.sleep(1.0)
        proc.send_signal(signal.SIGCONT)
        ok = cmd.wait(lambda: cmd.status.step > before.step + 250, 60.0)
        assert ok, 'the sim did not step again after SIGCONT'
        resumed = cmd.status
        ok = cmd.wait(lambda: cmd.status.step > resumed.step + 400, 60.0)
        assert ok, 'the sim stopped stepping'
        after = cmd.status
        rc, err = stop_process(proc, 10.0, 'sim')
    finally:
        cmd.close()
    assert rc == 0, err
    assert after.late_periods >= before.late_periods + 1  # the frozen second, counted
    steps = after.step - resumed.step
    for i in range(2):
        missed = after.missed_commands[i] - resumed.missed_commands[i]
        assert missed < steps // 2, (i, missed, steps)


@pytest.mark.parametrize('team', [(0, 1), (0,)])
def test_realtime_world_is_held_until_the_team_commands(ros_env, ros_domain_id, team):
    """Real time: until every robot has commanded, the clock runs and the physics does not
    (before, the arms sagged at zero torque while the graph came up: ch4_exp --realtime
    started its trajectory from a fallen team and diverged at t = 0.010 s). Every state before
    the first command is the start state, bit for bit, at a growing stamp; with the whole
    ``team`` commanding the world moves at once; with mmr1 alone it moves after TEAM_START_S."""
    from mmr_sim.sim_node import TEAM_START_S

    go: list[float] = []
    answer = lambda i, k: (JOINTS, [0.0] * 6) if go and i in team else None  # noqa: E731
    cmd = Commander(ros_domain_id, 2, answer=answer)
    proc = start_sim(ros_env, 'mode:=realtime')
    try:
        assert cmd.wait(lambda: all(len(s) > 100 for s in cmd.states), 60.0), 'no states'
        held = [dict(s) for s in cmd.states]
        go.append(time.monotonic())
        moved = lambda: any(  # noqa: E731
            st[0] != held[i][min(held[i])][0]
            for i in range(2)
            for st in list(cmd.states[i].values())
        )
        assert cmd.wait(moved, 30.0), 'the world never moved'
        after = time.monotonic() - go[0]
        rc, err = stop_process(proc, 10.0, 'sim')
    finally:
        cmd.close()
    assert rc == 0, err
    for i in range(2):
        first = held[i][min(held[i])]
        assert max(held[i]) - min(held[i]) >= 100  # the clock ran
        assert all(st == first for st in held[i].values()), i  # the world did not
    print(f'\nteam {team}: the world moved {after:.2f} s after the first command')
    if team == (0, 1):
        assert after < 0.5 * TEAM_START_S, after
    else:
        assert 0.9 * TEAM_START_S < after < 3 * TEAM_START_S, after


def test_realtime_clock_tick_comes_after_its_states(ros_env, ros_domain_id):
    """Real time: a node on sim time whose timer fires on a /clock tick (a controller or the
    coordinator, ``trigger: timer``) finds that tick's states already taken: the sim publishes
    /clock after the period's states. Before (/clock first), the probe's timer ran on the state
    of the period before in 57 and 66 of 150 ticks (two runs), and ch4_sim's controllers at a
    20 ms period sent 9-27 % of their commands on the same state as the command before (two
    commands on one state, then a state skipped)."""
    from rclpy.parameter import Parameter

    from mmr_ros.executor import LeanExecutor

    period = 0.02
    cmd = Commander(ros_domain_id, 2, answer=lambda i, k: (JOINTS, [0.0] * 6))
    ctx = Context()
    rclpy.init(context=ctx, domain_id=ros_domain_id)
    node = Node('probe', context=ctx, parameter_overrides=[Parameter('use_sim_time', value=True)])
    newest = [0, 0]  # stamp of each robot's newest joint state [ns]
    ticks: list[tuple[int, int, int]] = []  # (node clock, newest mmr1, newest mmr2) [ns]

    def on_state(i: int, m: JointState) -> None:
        newest[i] = max(newest[i], m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)

    for i in range(2):
        node.create_subscription(
            JointState, f'/mmr{i + 1}/joint_states', lambda m, i=i: on_state(i, m), qos.STATE
        )
    node.create_timer(period, lambda: ticks.append((node.get_clock().now().nanoseconds, *newest)))
    ex = LeanExecutor(context=ctx)
    ex.add_node(node)
    proc = start_sim(ros_env, 'mode:=realtime', f'control_period:={period}')
    try:
        t_end = time.monotonic() + 120.0
        # Ticks after the first states arrived, until 150 of them (3 s of the sim's clock).
        while time.monotonic() < t_end and sum(1 for t in ticks if min(t[1:]) > 0) < 150:
            ex.spin_once(timeout_sec=0.1)
        rc, err = stop_process(proc, 10.0, 'sim')
    finally:
        ex.shutdown(timeout_sec=0.5)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        cmd.close()
    assert rc == 0, err
    seen = [t for t in ticks if min(t[1:]) > 0]
    assert len(seen) >= 150, f'only {len(seen)} timer ticks with states in 120 s'
    stale = [t for t in seen if min(t[1:]) < t[0]]
    # A state newer than the tick is this probe late, not the sim: the next period's states
    # were taken before the timer ran on the tick before (CI, a full suite: in 1 of 150).
    ahead = [t for t in seen if max(t[1:]) > t[0]]
    print(
        f'\n{len(stale)} of {len(seen)} ticks found an older state than the clock, '
        f'{len(ahead)} a newer one'
    )
    # Each tick is one period of the sim's clock (the clock is the states' stamp).
    assert all(t[0] % int(period * 1e9) == 0 for t in seen), seen[:5]
    exact = [t for t in seen if t[0] == t[1] == t[2]]
    assert len(exact) >= len(seen) - len(seen) // 10, (stale[:5], ahead[:5])
    # With /clock first it was 38-44 % of the ticks. Now 0 of 150 alone and 0 of 150 beside a
    # real-time run whose loop is SCHED_RR, but the full suite on its two workers once gave 2 of
    # 150 (CI, 2026-12-24): this normal-priority probe took one topic late behind the other.
    assert len(stale) <= len(seen) // 20, stale[:5]


@pytest.mark.parametrize('late', [1.0, None])
def test_realtime_team_stop_gives_a_late_robot_its_start(ros_env, ros_domain_id, late):
    """Real time, team stop on (100 periods, 0.5 s): mmr2's commands start ``late`` s after
    mmr1's. A robot that has not commanded yet has TEAM_START_S (2 s) from the team's first
    command, so a start 1 s late is no team stop, and the team stop still comes at 0.5 s once
    it falls silent; a robot that never commands stops the team after the 2 s."""
    from mmr_sim.sim_node import TEAM_START_S

    t0: list[float] = []
    silent_at: list[float] = []

    def answer(i, k):
        now = time.monotonic()
        if i == 0:
            t0[:] = t0 or [now]
            return JOINTS, [0.0] * 6
        if late is None or not t0 or now < t0[0] + late or silent_at:
            return None
        return JOINTS, [0.0] * 6

    cmd = Commander(ros_domain_id, 2, answer=answer)
    proc = start_sim(ros_env, 'mode:=realtime', 'team_stop_misses:=100')
    try:
        stopped = lambda: cmd.status is not None and cmd.status.stopped != ''  # noqa: E731
        if late is None:
            assert cmd.wait(stopped, 60.0), 'no team stop'
            after = time.monotonic() - t0[0]
        else:
            assert cmd.wait(lambda: t0 and time.monotonic() > t0[0] + late + 1.5, 60.0)
            assert not stopped(), cmd.status.stopped  # the late start was no team stop
            assert cmd.status.missed_commands[1] > 0  # it did start late
            silent_at.append(time.monotonic())
            assert cmd.wait(stopped, 60.0), 'no team stop after mmr2 fell silent'
            after = time.monotonic() - silent_at[0]
        reason = cmd.status.stopped
        rc, err = stop_process(proc, 10.0, 'sim')
    finally:
        cmd.close()
    assert rc == 0, err
    assert reason.startswith('team stop: mmr2 sent no command for'), reason
    what = 'never commanding' if late is None else 'silent'
    print(f'\nmmr2 {what}: team stop after {after:.2f} s')
    if late is None:
        assert after > 0.9 * TEAM_START_S, after  # not at 0.5 s: it had its start allowance
    else:
        assert reason.endswith('for 100 control periods in a row'), reason


@pytest.mark.parametrize('rogue', ['second publisher', 'future step'])
def test_a_second_command_source_stops_every_robot(ros_env, ros_domain_id, rogue):
    """Command authority (docs/safety.md): before, a second publisher that pre-published
    commands for steps not yet reached had 251 of 251 lockstep steps applied (the sim keeps the
    first command per step). Now a second publisher on a command topic, or a command for a step
    the sim has not reached, is a fault: every robot at zero torque from then on, latched, and
    /sim/status.stopped says why."""
    cmd = Commander(ros_domain_id, 2)
    proc = start_sim(ros_env, 'command_timeout:=0.5', 'startup_timeout:=20.0')
    ctx = Context()
    rclpy.init(context=ctx, domain_id=ros_domain_id)
    node = Node('rogue', context=ctx)
    try:
        assert cmd.wait(lambda: cmd.status is not None and cmd.status.step > 40, 60.0)
        assert cmd.status.stopped == ''
        if rogue == 'second publisher':
            node.create_publisher(JointEffortCommand, '/mmr1/effort_command', qos.CONTROL)
        else:  # through the one publisher there is (the count cannot see it)
            pub = cmd.pubs[0]
            k = cmd.status.step + 1000
            t_end = time.monotonic() + 20
            while not (cmd.status and cmd.status.stopped) and time.monotonic() < t_end:
                pub.publish(JointEffortCommand(step=k, name=JOINTS, effort=[50.0] * 6))
                time.sleep(0.05)
        assert cmd.wait(lambda: bool(cmd.status.stopped), 30.0)
        why = cmd.status.stopped
        stopped_at = cmd.status.step
        assert cmd.wait(lambda: cmd.status.step > stopped_at + 20, 30.0)  # it steps on...
        later = [e for k, (_, _, e) in cmd.states[0].items() if k > stopped_at]
        assert later and all(max(map(abs, e)) == 0.0 for e in later)  # ...at zero torque
        rc, err = stop_process(proc, 10.0, 'sim')
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        cmd.close()
        if proc.poll() is None:
            proc.kill()
    assert why.startswith('command authority: /mmr1/effort_command ')
    if rogue == 'second publisher':
        assert 'has 2 publishers' in why
    else:
        assert 'carried step' in why
    assert rc == 0, err


def test_mmr_estop_stops_the_sim_and_says_when_nobody_listens(ros_env, ros_domain_id):
    """``mmr estop`` (no ros2cli here): /estop data: true to the sim; every robot then at zero
    torque. With no backend in the domain it says so and exits 1."""
    cmd = Commander(ros_domain_id, 2)
    proc = start_sim(ros_env, 'command_timeout:=0.5', 'startup_timeout:=20.0')
    mmr = [sys.executable, '-m', 'mmr_bringup.cli', 'estop', '--domain-id', str(ros_domain_id)]
    try:
        assert cmd.wait(lambda: cmd.status is not None and cmd.status.step > 20, 60.0)
        r = subprocess.run(mmr, env=ros_env, capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr
        assert 'mmr estop: /estop data: true sent to 1 subscriber(s)' in r.stdout
        assert cmd.wait(lambda: bool(cmd.status.stopped), 30.0)
        assert cmd.status.stopped == 'emergency stop: /estop (data: true)'
        rc, err = stop_process(proc, 10.0, 'sim')
    finally:
        cmd.close()
        if proc.poll() is None:
            proc.kill()
    assert rc == 0, err
    r = subprocess.run(
        [*mmr, '--timeout', '1'], env=ros_env, capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 1
    assert 'no backend listens on /estop' in r.stderr and 'nothing stopped' in r.stderr
