# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The pure hardware core (mmr_hw.hw_core) against the emulated MX-64T buses and base boards on
pseudo-terminals, without rclpy: start-up writes, read/write, the watchdog driven by explicit
time, odometry against the emulator's wheel angles, the team fault and the shutdown order."""

import math
import subprocess
import sys
import time

import numpy as np
import pytest

from mmr_hw import dxl_protocol as dp
from mmr_hw import mx64
from mmr_hw.emulators.base_board import GEAR, BaseRadio
from mmr_hw.emulators.mx64_bus import HOST_LATENCY_MS, MX64Bus
from mmr_hw.emulators.pty_device import PtyDevice
from mmr_hw.hw_config import resolve
from mmr_hw.hw_core import HardwareCore

ADDRS = {'mmr1': 0x0013A20040000001, 'mmr2': 0x0013A20040000002}
IDS = [1, 2, 3, 4]
DIRS = [1, -1, 1, 1]
JOINTS = ['wheel_right_joint', 'wheel_left_joint', 'joint_1', 'joint_2', 'joint_3', 'joint_4']
TAU = [0.2, 0.2, 0.3, 0.3, 0.0, 0.0]  # [N.m]
RATE = 100.0  # [Hz] control rate of these tests
POSE0 = [1.0, 2.0, 0.5]  # [m, m, rad] initial_pose of mmr1


class Rig:
    """Emulated devices of ``names`` (one host radio for every board, a bus per robot) and a
    core over them, configured and activated."""

    def __init__(self, names: list[str], **params) -> None:
        self.radio = BaseRadio([ADDRS[n] for n in names], escaped=True)
        self.buses = {n: MX64Bus(IDS) for n in names}
        self.base_dev = PtyDevice(self.radio).start()
        self.dxl_devs = {n: PtyDevice(b).start() for n, b in self.buses.items()}
        explicit = {
            'robots': names,
            'params': 'mob_ets',
            'control_rate': RATE,
            'base_port': self.base_dev.port,
            'xbee_api_mode': 2,
            'servo_ids': IDS,
            'servo_directions': DIRS,
            'board_watchdog': 0.3,
            'mmr1.initial_pose': POSE0,
            'dynamixel_latency': HOST_LATENCY_MS,  # the emulators answer from this process
            **params,
        }
        for n in names:
            explicit[f'{n}.dynamixel_port'] = self.dxl_devs[n].port
            explicit[f'{n}.base_address'] = f'{ADDRS[n]:#x}'
        self.cfg = resolve(explicit)
        self.log: list[tuple[str, str]] = []
        self.beats = 0  # the core's heartbeat calls (the hw node's guardian heartbeat)
        self.core = HardwareCore(
            self.cfg, log=lambda level, msg: self.log.append((level, msg)), beat=self._beat
        )
        now = time.monotonic()
        self.core.configure(now)
        self.core.activate(now)

    def _beat(self) -> None:
        self.beats += 1

    def board(self, name: str):
        return self.radio.boards[ADDRS[name]]

    def cycles(self, seconds: float, effort=None) -> list:
        """Write/read at RATE for ``seconds`` (wall time: the emulators run in real time),
        commanding ``effort`` to every robot each cycle when given."""
        states = []
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            now = time.monotonic()
            if effort is not None:
                for i in range(len(self.core.robot_names)):
                    assert self.core.set_command(i, JOINTS, effort, now)
            self.core.write(now)
            states.append(self.core.read(time.monotonic()))
            time.sleep(1.0 / RATE)
        return states

    def close(self) -> None:
        self.core.deactivate()
        self.core.close()
        self.base_dev.close()
        for d in self.dxl_devs.values():
            d.close()


@pytest.fixture
def one():
    # The watchdog alone (it resumes on a fresh command); the team stop has its own test.
    rig = Rig(['mmr1'], team_stop_timeout=0.0)
    yield rig
    rig.close()


@pytest.fixture
def two():
    rig = Rig(['mmr1', 'mmr2'], max_comm_errors=40)
    yield rig
    rig.close()


def wait_until(pred, timeout: float = 2.0) -> bool:
    """Poll ``pred`` (the emulator threads apply what the core sent a little later)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.005)
    return pred()


@pytest.mark.system
def test_core_and_diagnostics_import_no_rclpy():
    code = (
        'import sys, mmr_hw.hw_core, mmr_hw.diagnostics, mmr_hw.hw_config; '
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rcl_interfaces')); "
        'assert not bad, bad'
    )
    subprocess.run([sys.executable, '-c', code], check=True)


def test_activate_enables_torque_mode_and_configures_the_board(one):
    for s in one.buses['mmr1'].servos.values():  # docs/hw.md §Safety, start-up
        assert s.table[70] == 1 and s.table[24] == 1 and s.word(71) == 0
    assert wait_until(lambda: one.board('mmr1').watchdog_ms == 300)  # board_watchdog 0.3 s


def test_read_write_follow_the_emulated_motion(one):
    states = one.cycles(1.0, TAU)
    # 20 Hz telemetry: at least 10 odometry samples; on a loaded machine keep cycling (up to
    # 10 s more) until they have arrived, rather than failing on the wall clock.
    end = time.monotonic() + 10.0
    while sum(len(st.robots[0].odometry) for st in states) < 10 and time.monotonic() < end:
        states += one.cycles(0.2, TAU)
    assert sum(len(st.robots[0].odometry) for st in states) >= 10

    # Arm: joint angle = direction * (servo angle - pi) (joint_offsets default pi). The servos
    # keep moving in real time and the emulator's answer trails its motion by up to one bus
    # cycle, so a read lies between the bus positions two cycles before it and just after it
    # (whatever the machine's load).
    def joint_angles():
        return np.array(DIRS) * (one.buses['mmr1'].positions() - math.pi)

    before = joint_angles()
    for _ in range(2):
        now = time.monotonic()
        assert one.core.set_command(0, JOINTS, TAU, now)
        one.core.write(now)
        s = one.core.read(time.monotonic()).robots[0]
    after = joint_angles()
    assert s.fresh and s.name == 'mmr1' and list(s.joint_names) == JOINTS
    assert s.q.shape == s.qd.shape == s.effort.shape == (6,)
    lo, hi = np.minimum(before, after), np.maximum(before, after)
    tick = 2 * math.pi / 4096  # one position tick of the MX-64
    assert np.all(s.q[2:] >= lo - tick) and np.all(s.q[2:] <= hi + tick), (before, s.q, after)
    assert s.q[2] > 0.05 and s.q[3] > 0.05 and s.qd[2] > 0.0
    # Measured effort k_t * Current(68) ~ the command (Goal Torque quantised to 6.6 mN.m); the
    # wheel effort is the commanded torque, clamped to wheel_torque_limit (2 N.m: unchanged).
    np.testing.assert_allclose(s.effort[2:4], TAU[2:4], atol=0.01)
    np.testing.assert_array_equal(s.effort[:2], TAU[:2])
    # Wheels: enabled setpoints went to the board and it turns forward.
    board = one.board('mmr1')
    assert board.enabled and board.right.speed_sp > 0.0 and board.left.speed_sp > 0.0
    assert not s.stopped and s.fault == '' and states[-1].object is None  # no grasps given


@pytest.mark.system
def test_the_wheels_track_the_laws_required_rates(one):
    """wheel_command velocity (the default): a command that carries the law's required rates
    sends the wheel rates as the boards' setpoints (clamped to wheel_max_speed), whatever the
    torque; without rates, the torque goes through the admittance, once said in the log."""
    board, core = one.board('mmr1'), one.core
    rates = [1.5, -25.0, 0.1, 0.2, 0.0, 0.0]  # [rad/s]; -25 is over wheel_max_speed (20)
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        now = time.monotonic()
        assert core.set_command(0, JOINTS, TAU, now, rates)
        core.write(now)
        core.read(time.monotonic())
        time.sleep(1.0 / RATE)
    assert wait_until(lambda: board.commands and board.commands[-1].speed_right == 1.5)
    assert board.commands[-1].speed_left == -20.0
    assert not [m for _, m in one.log if 'no required rates' in m]
    # In another joint order: the rates follow their names.
    now = time.monotonic()
    assert core.set_command(0, JOINTS[::-1], TAU[::-1], now, rates[::-1])
    np.testing.assert_array_equal(core.robots[0].wheel_rate, [1.5, -25.0])
    # Rates of the wrong length or not finite: refused, nothing changes.
    n = core.status(time.monotonic()).robots[0].rejected_commands
    assert not core.set_command(0, JOINTS, TAU, now, rates[:2])
    assert not core.set_command(0, JOINTS, TAU, now, [math.nan] + rates[1:])
    assert core.status(time.monotonic()).robots[0].rejected_commands == n + 2
    # No rates (a law without them): the admittance integrates the torque, and the log says so.
    one.cycles(0.3, TAU)
    assert wait_until(lambda: 0.0 < board.commands[-1].speed_right < 1.5)
    assert [m for _, m in one.log if 'no required rates' in m]


def test_clamps_on_the_wire(one):
    lim = one.cfg.robots[0]['arm_torque_limits'][0]
    one.cycles(0.1, [5.0, -5.0, 9.0, 0.0, 0.0, 0.0])
    s = one.core.read(time.monotonic()).robots[0]
    # Goal Torque of servo 1 = the clamp (5 N.m / 1.4634 N.m/A / 4.5 mA = 759 units, mx64).
    goal = mx64.torque_to_goal(lim, 1, one.cfg.robots[0]['servo_torque_per_amp'])
    assert one.buses['mmr1'].servos[1].word(71) == goal
    np.testing.assert_array_equal(s.effort[:2], [2.0, -2.0])  # wheel_torque_limit default 2
    assert one.core.status(time.monotonic()).robots[0].clamped_commands >= 1


def test_watchdog_with_explicit_time(one):
    core, bus, board = one.core, one.buses['mmr1'], one.board('mmr1')
    t0 = time.monotonic()
    assert core.set_command(0, JOINTS, TAU, t0)
    timeout = one.cfg.robots[0]['watchdog_timeout']  # 0.1 s default
    core.write(t0 + timeout - 1e-6)  # just within the timeout: still fresh
    st = core.read(t0 + timeout - 1e-6).robots[0]
    assert not st.stopped and bus.servos[1].word(71) & mx64.MAGNITUDE_MAX > 0
    core.write(t0 + timeout + 0.01)  # older than the timeout: zero torque, one trip
    st = core.read(t0 + timeout + 0.01).robots[0]
    assert st.stopped and core.status(t0).robots[0].watchdog_trips == 1
    assert all(bus.servos[i].word(71) & mx64.MAGNITUDE_MAX == 0 for i in IDS)
    np.testing.assert_array_equal(st.effort[:2], [0.0, 0.0])
    assert ('warn', 'mmr1 watchdog: no fresh effort command, torques zeroed') in one.log
    core.write(t0 + 1.0)  # a wheel period later: wheels disabled
    assert wait_until(lambda: board.commands and board.commands[-1].enable is False)
    assert board.right.speed_sp == 0.0
    core.write(t0 + 1.1)  # staying stopped is no new trip
    assert core.status(t0).robots[0].watchdog_trips == 1
    # A fresh command resumes, through write's efforts argument too.
    core.write(t0 + 2.0, efforts=[TAU])
    core.read(t0 + 2.0)
    assert bus.servos[1].word(71) & mx64.MAGNITUDE_MAX > 0
    assert wait_until(lambda: board.commands[-1].enable is True)


def test_the_command_round_trip_is_measured_from_its_send_to_its_telemetry(one):
    """A wheel command's round trip (diagnostics ``command_rtt_*``): from the ``now`` of the
    write that sent it to the ``now`` of the read that got the first telemetry naming it."""
    core, board = one.core, one.board('mmr1')
    t0 = time.monotonic() + 0.1  # past the first base period since activate
    n = len(board.commands)
    for k, rtt in enumerate((0.025, 0.040, 0.030)):
        t = t0 + k * 0.1  # one base period (20 Hz) and more apart: one wheel command each
        assert core.set_command(0, JOINTS, TAU, t)
        core.write(t)
        assert wait_until(lambda n=n + k + 1: len(board.commands) >= n)
        got = 0
        end = time.monotonic() + 5.0
        while not got and time.monotonic() < end:  # the emulator answers a little later
            got = len(core.read(t + rtt).robots[0].odometry)
            time.sleep(0.002)
        assert got == 1
    st = core.status(t0 + 1.0).robots[0]
    assert st.command_rtts == 3
    # The quantiles are the upper edges of 0.1 ms bins (LatencyHistogram): the sample itself
    # up to one bin over. (t + 0.030) - t in floating point is 0.030 give or take 1e-15, so its
    # bin is 300 or 299 with the time of day: CI saw 0.0301 against an abs=1e-4 bound.
    assert 0.030 - 1e-9 <= st.command_rtt_p50 <= 0.0301 + 1e-9
    assert 0.040 - 1e-9 <= st.command_rtt_p99 <= 0.0401 + 1e-9


def test_rejected_commands_change_nothing(one):
    core, now = one.core, time.monotonic()
    assert not core.set_command(0, JOINTS[:5], TAU[:5], now)
    assert not core.set_command(0, JOINTS, [math.nan] + TAU[1:], now)
    assert not core.set_command(0, ['x'] + JOINTS[1:], TAU, now)
    core.write(now)
    assert core.read(now).robots[0].stopped  # still no accepted command
    assert core.status(now).robots[0].rejected_commands == 3
    # Any joint order is accepted and mapped by name.
    assert core.set_command(0, JOINTS[::-1], TAU[::-1], now)
    core.write(now)
    assert core.read(now).robots[0].effort[0] == TAU[0]


def test_odometry_against_the_emulated_wheels(one):
    one.cycles(1.0, TAU)  # forward, both wheels the same torque
    one.cycles(1.0)  # watchdog: wheels disabled, the motors brake to rest (0.08 s)
    states = one.cycles(0.3)
    s = states[-1].robots[0]
    board = one.board('mmr1')
    r, d = one.cfg.robots[0]['wheel_radius'], one.cfg.robots[0]['wheel_separation']
    # Emulator truth: wheel angles theta_m / 30; encoder counts floor them (12 000 per wheel
    # revolution: 400 counts/motor rev x 30), hence the tolerance of one count.
    th_r, th_l = board.right.theta_m / GEAR, board.left.theta_m / GEAR
    count = 2 * math.pi / 12000
    np.testing.assert_allclose(s.q[:2], [th_r, th_l], atol=1.5 * count)
    assert th_r > 1.0  # it did move (> 1 rad of wheel)
    # Exact arc from POSE0 (one constant-curvature arc: the wheels ran the same profile).
    ds, dyaw = r * (th_r + th_l) / 2, r * (th_r - th_l) / d
    chord = ds * (math.sin(dyaw / 2) / (dyaw / 2) if abs(dyaw) > 1e-9 else 1.0)
    mid = POSE0[2] + dyaw / 2
    expect = [POSE0[0] + chord * math.cos(mid), POSE0[1] + chord * math.sin(mid), POSE0[2] + dyaw]
    np.testing.assert_allclose(s.base_pose, expect, atol=r * 2 * count + 1e-4)
    np.testing.assert_allclose(s.base_twist, [0.0, 0.0], atol=1e-3)  # at rest
    # Each telemetry is one sample, the last one the robot's pose.
    samples = [o for st in states for o in st.robots[0].odometry]
    assert samples and np.allclose(samples[-1].pose, s.base_pose)


def test_the_odometry_is_carried_from_its_encoder_sample_to_the_present(one):
    """Telemetry with explicit times: a platform driving straight at a constant speed, its
    board's clock 1000 s behind the host's, 12 ms on the way up and 18-28 ms on the way back
    and in the host's buffer: the pose at the read is the truth at the read, not at the encoder
    sample 18-28 ms earlier."""
    from mmr_hw import payload as pl

    r = one.core.robots[0]
    offset, up = 1000.0, 0.012  # [s] host = board + offset; the command's way up
    omega = 2.5  # [rad/s] both wheels
    rad_per_count = 2 * math.pi / (400 * GEAR)
    v = omega * r.p['wheel_radius']
    u = np.array([math.cos(POSE0[2]), math.sin(POSE0[2])])
    r.odom.x, r.odom.y, r.odom.yaw = POSE0  # the Rig's start-up telemetry moved nothing
    r.odom._last, r.last_board_ms, r.sample_time = None, None, None
    for f in r.filters:
        f.x = None
    t0 = None
    for k in range(60):  # 3 s at 20 Hz
        sent = offset + 0.05 * k
        board_ms = round((sent + up - offset) * 1000)  # stamped on arrival
        t0 = board_ms / 1000 if t0 is None else t0
        counts = round(omega * (board_ms / 1000 - t0) / rad_per_count)
        read = sent + up + 0.018 + 0.01 * (k % 2)  # down, then 0 or 10 ms in the host's buffer
        r.sent = {k: sent}
        r._on_telemetry(pl.Telemetry(k, k, board_ms, counts, counts, 12000, 0, 0, 0), read)
    truth = np.array(POSE0[:2]) + v * (read - (offset + t0)) * u
    carried = r.base_pose(read)
    sample = np.array([r.odom.x, r.odom.y])
    # The board's clock on the host's (the core counts board time from its first telemetry,
    # t0): within the bound the round trips give (±15 ms here: 12 ms up and at least 18 ms
    # down are not known apart), to the board's 1 ms stamps.
    est, half = r.clock.offset()
    clock_error = abs(est - (offset + t0))
    assert clock_error <= half + 1e-3 and half < 0.02, (est, half)
    # The sample is 28 ms old; the carried pose is off by the clock's error only.
    assert np.linalg.norm(sample - truth) > v * 0.027
    err = np.linalg.norm(carried[:2] - truth)
    assert err < v * (clock_error + 1e-3) + 1e-4, (carried, truth, clock_error)
    assert err < 0.2 * np.linalg.norm(sample - truth)
    assert carried[2] == pytest.approx(POSE0[2], abs=1e-9)
    # Never carried beyond odometry_prediction_max (a silent radio: the last sample's pose).
    late = r.base_pose(read + 5.0)
    assert np.linalg.norm(late[:2] - sample) == pytest.approx(
        v * r.p['odometry_prediction_max'], rel=1e-3
    )


def test_team_fault_stops_every_robot(two):
    core = two.core
    two.cycles(0.5, TAU)
    two.buses['mmr2'].set_error(3, mx64.ERR_OVERLOAD)
    states = two.cycles(0.3, TAU)
    last = states[-1]
    assert last.fault.startswith('ServoShutdown: servo 3 (joint_3): overload')
    assert [r.fresh for r in last.robots] == [False, False] and last.object is None
    assert last.robots[1].fault == last.fault
    assert last.robots[0].fault == f'team stop: mmr2: {last.fault}'
    for name, bus in two.buses.items():  # every servo of every robot torque off, mode off
        for s in bus.servos.values():
            assert s.table[24] == 0 and s.table[70] == 0 and s.word(71) == 0, name
    for name in ('mmr1', 'mmr2'):
        assert wait_until(lambda n=name: two.board(n).commands[-1].enable is False)
    # Latched: no command is sent any more, only the safe stop again every SAFE_STOP_REPEAT_S
    # (a bus that missed it gets it when it is back): torque-off broadcasts, disabled wheels.
    n_bus = len(two.buses['mmr1'].instructions)
    n_board = len(two.board('mmr1').commands)
    two.cycles(0.35, TAU)
    time.sleep(0.05)
    again = two.buses['mmr1'].instructions[n_bus:]
    assert 2 <= len(again) // len(mx64.TORQUE_OFF) <= 5, len(again)  # 0.35 s at 0.1 s
    off = {addr for _, (addr, _) in mx64.TORQUE_OFF}
    for ins in again:
        assert ins.dxl_id == dp.BROADCAST_ID and ins.inst == dp.WRITE, ins
        assert ins.params[0] in off and not any(ins.params[1:]), ins
    assert all(c.enable is False for c in two.board('mmr1').commands[n_board:])
    assert core.status(time.monotonic()).fault_robot == 'mmr2'


@pytest.mark.system
def test_a_board_under_its_undervoltage_limit_stops_the_team(two):
    two.cycles(0.3, TAU)
    assert not two.core.fault
    two.board('mmr2').supply_mv = 10400  # the emulated board's limit: 10500 mV
    states = two.cycles(0.3, TAU)
    last = states[-1]
    assert last.fault == 'BoardUndervoltage: mmr2 base board: undervoltage, supply 10400 mV'
    assert last.robots[0].fault == f'team stop: mmr2: {last.fault}'
    for name, bus in two.buses.items():
        assert all(s.table[24] == 0 for s in bus.servos.values()), name
    for name in ('mmr1', 'mmr2'):
        assert wait_until(lambda n=name: two.board(n).commands[-1].enable is False)


def _command_mmr1_only(core, until: float) -> tuple[float, float] | None:
    """Bus cycles at RATE with only mmr1 commanded, until ``until`` (monotonic) or a latched
    fault; returns the time of the write that latched it and of the write before (None: no
    fault). How many cycles fit in a time is the machine's (a benchmark figure); that the fault
    comes at the first write past the limit is the core's."""
    before = -math.inf
    while time.monotonic() < until:
        now = time.monotonic()
        assert core.set_command(0, JOINTS, TAU, now)
        core.write(now)
        if core.fault:
            return now, before
        before = now
        core.read(time.monotonic())
        time.sleep(1.0 / RATE)
    return None


@pytest.mark.system
def test_a_robot_whose_controller_starts_late_has_the_start_allowance(two):
    # mmr1 commanded from the start, mmr2's controller only 1 s later (discovery on a busy
    # machine; CI saw 0.5 s): not a team stop (TEAM_START_S), and once mmr2 has commanded the
    # usual team_stop_timeout holds for it. A robot never commanded stops the team after
    # TEAM_START_S.
    from mmr_hw.hw_core import TEAM_START_S

    core = two.core
    assert _command_mmr1_only(core, time.monotonic() + 1.0) is None, core.fault
    two.cycles(0.3, TAU)  # both commanded now
    assert not core.fault, core.fault
    assert TEAM_START_S > 1.0


@pytest.mark.system
def test_a_robot_never_commanded_stops_the_team_after_the_start_allowance(two):
    from mmr_hw.hw_core import TEAM_START_S

    core = two.core
    t0 = time.monotonic()
    fault = _command_mmr1_only(core, t0 + TEAM_START_S + 3.0)
    assert fault is not None, 'no team stop'
    t_fault, t_before = fault
    # The first write past the allowance latches it. It counts from the team's first command,
    # mmr1's in the helper's first cycle, just after t0.
    assert t_before - t0 <= TEAM_START_S + 0.1
    assert TEAM_START_S < t_fault - t0
    assert core.status(time.monotonic()).fault_robot == 'mmr2'


@pytest.mark.system
def test_a_silent_robot_stops_the_team(two):
    # mmr2's controller falls silent: its watchdog zeroes mmr2 alone after 0.1 s, and after
    # team_stop_timeout the whole team stops (mmr1 would otherwise push the object alone).
    core = two.core
    two.cycles(0.3, TAU)
    limit = two.cfg.robots[1]['team_stop_timeout']
    assert limit == 0.5  # the default
    t_last = core.robots[1].cmd_time  # mmr2's last accepted command
    fault = _command_mmr1_only(core, t_last + 3.0)  # mmr1 still commanded
    assert fault is not None, 'no team stop'
    t_fault, t_before = fault
    # The first write past the limit latches it (CI20 took 0.53 s there, a loaded machine's
    # slow cycles, not a late fault).
    assert t_before - t_last <= limit < t_fault - t_last
    status = core.status(time.monotonic())
    assert status.fault_robot == 'mmr2'
    # The silence it names is the latching write's (0.678 s in CI52: a loaded machine's cycle).
    silence = f'{t_fault - t_last:.3f}'
    assert core.fault == f'team stop: no effort command for {silence} s (team_stop_timeout 0.5 s)'
    for name, bus in two.buses.items():  # every servo of every robot torque off
        assert wait_until(lambda b=bus: all(x.table[24] == 0 for x in b.servos.values())), name
    for name in ('mmr1', 'mmr2'):
        assert wait_until(lambda n=name: two.board(n).commands[-1].enable is False)
    # Latched: a fresh command of mmr2 does not bring the team back.
    assert core.set_command(1, JOINTS, TAU, time.monotonic())
    core.write(time.monotonic())
    assert core.read(time.monotonic()).robots[0].fresh is False


def test_nobody_commanding_is_no_team_stop(two):
    # Start-up: the robots wait for the trajectory; silence before the first command is fine.
    now = time.monotonic()
    for dt in (0.0, 1.0, 5.0):
        two.core.write(now + dt)
    assert not two.core.fault


def test_a_team_fault_beats_the_heartbeat_through_every_torque_off_write(two):
    # Each unanswered write of the verified torque off waits the SDK's packet timeout; the
    # guardian must not take that for a frozen node (CI36: killed 501 ms into the sequence).
    two.cycles(0.3, TAU)
    before = two.beats
    marks = {n: len(b.instructions) for n, b in two.buses.items()}
    two.core.team_fault('mmr1', 'a test fault')
    writes = [  # the verified writes, servo by servo (a retried one counted each time)
        i
        for n, b in two.buses.items()
        for i in b.instructions[marks[n] :]
        if i.inst == dp.WRITE and i.dxl_id != dp.BROADCAST_ID
    ]
    assert len(writes) >= 2 * len(IDS) * len(mx64.TORQUE_OFF)  # every servo of both robots
    assert two.beats - before == len(writes)


def test_deactivate_order_wheels_then_servos(two):
    two.cycles(0.3, TAU)
    calls = []
    for r in two.core.robots:  # spy on the device calls, keep them working
        send, disable = r.base.send_wheels, r.arm.disable
        r.base.send_wheels = lambda *a, n=r.name, f=send, **k: (
            calls.append((n, 'wheels', k['enable'])),
            f(*a, **k),
        )[1]
        r.arm.disable = lambda *a, n=r.name, f=disable: (calls.append((n, 'arm')), f(*a))[1]
    marks = {n: len(b.instructions) for n, b in two.buses.items()}
    assert two.core.deactivate() == []
    assert calls == [
        ('mmr1', 'wheels', False),
        ('mmr1', 'arm'),
        ('mmr2', 'wheels', False),
        ('mmr2', 'arm'),
    ]
    # Per bus: the sequence broadcast (every servo at once, no answer awaited), then per servo
    # with its answer checked: Goal Torque 0, torque enable 0, mode 0, torque enable 0. A write
    # whose status packet was lost is written again (STOP_TRIES; seen on a loaded machine in
    # CI18): a repeat of the same write is the same step of the sequence.
    for n, bus in two.buses.items():
        writes = []
        for i in bus.instructions[marks[n] :]:
            w = (i.dxl_id, i.params[0], bytes(i.params[1:]))
            if i.inst == dp.WRITE and (not writes or writes[-1] != w):
                writes.append(w)
        expect = []
        for sid in (dp.BROADCAST_ID, *IDS):
            expect += [(sid, addr, bytes(size)) for _, (addr, size) in mx64.TORQUE_OFF]
        assert writes == expect, n


def test_object_state_from_robot_1(tmp_path):
    # The grasps of two robots facing each other across a 0.6 m object; robot 1's forward
    # kinematics is the object's state (mmr_hw.object_fk, tested against pinocchio there).
    grasps = [0.0, -0.3, 0.0, 0.0, 0.0, math.pi / 2, 0.0, 0.3, 0.0, 0.0, 0.0, -math.pi / 2]
    rig = Rig(['mmr1', 'mmr2'], grasps=grasps, max_comm_errors=40)
    try:
        from mmr_control.model import MMRModel
        from mmr_hw.object_fk import ObjectFK

        st = rig.cycles(0.2)[-1]
        lead = st.robots[0]
        assert lead.fresh and st.object is not None
        ref = ObjectFK(MMRModel.from_parameter_set('mob_ets'), grasps[:6])
        est = ref.estimate(lead.base_pose, lead.q, lead.qd)
        np.testing.assert_allclose(st.object.position, est.position, atol=1e-12)
        obj = rig.core.status(time.monotonic()).object
        assert obj.source == 'mmr1' and obj.grasp == tuple(grasps[:6])
        assert set(obj.disagreement) == {'mmr2'} and obj.disagreement['mmr2'] >= 0.0
    finally:
        rig.close()
