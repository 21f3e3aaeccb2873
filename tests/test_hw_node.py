# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The hw node as a separate process against the emulated base board and MX-64T bus on ptys.

The node gets the run's parameters as bringup gives them (a params file, ``/hw:
ros__parameters:`` with robots, params, control_rate, grasps and ``<robot>.initial_pose``).
One node run for the module (the machine has 2 cores); the tests run in file order: refused
configurations (no devices), the object state at rest, motion, bytes on the wire, link budget,
garbage, watchdog, servo overload (which latches a fault).
"""

import itertools
import math
import os
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from graph_run import draw_domain
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState

from mmr_control.model import MMRModel
from mmr_description import parameters
from mmr_hw import mx64, xbee
from mmr_hw.budget import budget
from mmr_hw.emulators.base_board import GEAR, BaseRadio
from mmr_hw.emulators.mx64_bus import HOST_LATENCY_MS, MX64Bus
from mmr_hw.emulators.pty_device import PtyDevice
from mmr_hw.object_fk import ObjectFK
from mmr_msgs.msg import JointEffortCommand, ObjectState
from mmr_ros.qos import COMMAND, STATE, STATUS

# The hw node as a process, and a DDS participant here.
pytestmark = pytest.mark.system

ADDR = 0x0013A20040000001
IDS = [1, 2, 3, 4]
DIRS = [1, -1, 1, 1]
PARAMS = 'mob_ets'  # the run's parameter set: the wheel geometry comes from mmr_description
R = parameters(PARAMS)['wheel']['radius']  # [m]
POSE0 = [0.5, -0.2, 0.0]  # [m, m, rad] mmr1.initial_pose, as the run's placement gives it
GRASP = [0.0, -0.3, 0.0, 0.0, 0.0, math.pi / 2]  # ^oT_1c x y z [m] roll pitch yaw [rad]
JOINTS = ['wheel_right_joint', 'wheel_left_joint', 'joint_1', 'joint_2', 'joint_3', 'joint_4']
BASE_RATE = 20.0
CONTROL_RATE = 100.0  # the hw node's bus cycle here [Hz]
TAU = [0.2, 0.2, 0.3, 0.3, 0.0, 0.0]  # [N.m] command used for the motion tests


class Probe(Node):
    def __init__(self, context) -> None:
        super().__init__('hw_probe', context=context)
        self.js: list[JointState] = []
        self.odom: list[Odometry] = []
        self.diag: list[DiagnosticArray] = []
        self.obj: list[ObjectState] = []
        self.create_subscription(JointState, '/mmr1/joint_states', self.js.append, STATE)
        self.create_subscription(ObjectState, '/object/state', self.obj.append, STATE)
        self.create_subscription(Odometry, '/mmr1/odom', self.odom.append, STATE)
        self.create_subscription(DiagnosticArray, '/diagnostics', self.diag.append, STATUS)
        self.pub = self.create_publisher(JointEffortCommand, '/mmr1/effort_command', COMMAND)
        self.ex = SingleThreadedExecutor(context=context)
        self.ex.add_node(self)

    def run(self, seconds: float, effort=None) -> None:
        """Spin for ``seconds``, publishing ``effort`` at 50 Hz when given."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if effort is not None:
                m = JointEffortCommand()
                m.name = JOINTS
                m.effort = [float(e) for e in effort]
                self.pub.publish(m)
            self.ex.spin_once(timeout_sec=0.02)

    def wait_for(self, pred, timeout: float, effort=None) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if pred():
                return True
            self.run(0.05, effort)
        return pred()


def _secs(m) -> float:
    """A message's header stamp [s]."""
    return m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec


def diag(arr: DiagnosticArray, name: str) -> DiagnosticStatus:
    return next(s for s in arr.status if s.name == name)


def value(status: DiagnosticStatus, key: str) -> str:
    return next(kv.value for kv in status.values if kv.key == key)


def _until_driven(probe, board, bus) -> None:
    """Commands until the fresh node drives the robot: the board's wheels enabled and every
    servo's torque on (0.5 s of them was not enough once on a loaded CI: the node's command
    subscription matched late)."""
    driven = lambda: board.enabled and all(s.table[24] == 1 for s in bus.servos.values())  # noqa: E731
    assert probe.wait_for(driven, 10.0, TAU), (
        board.enabled,
        [s.table[24] for s in bus.servos.values()],
    )
    probe.run(0.2, TAU)


def all_torque_off(bus) -> bool:
    """Every emulated servo with Torque Enable 0, torque mode 0 and Goal Torque 0."""
    return all(
        s.table[24] == 0 and s.table[70] == 0 and s.word(71) == 0 for s in bus.servos.values()
    )


def wait_for_error(probe, text: str, timeout: float, effort=None) -> None:
    """Until the latest /diagnostics holds an ERROR whose message contains ``text``; the
    statuses seen are the assertion's message."""

    def reported():
        return probe.diag and any(
            st.level == DiagnosticStatus.ERROR and text in st.message
            for st in probe.diag[-1].status
        )

    assert probe.wait_for(reported, timeout, effort), [
        (st.name, st.level, st.message) for st in (probe.diag[-1].status if probe.diag else [])
    ]


def _env(domain: int) -> dict:
    return dict(
        os.environ,
        ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
        ROS_DOMAIN_ID=str(domain),
        PYTHONUNBUFFERED='1',
    )


#: Domains of this module's rigs that are up: a fresh rig beside the module's must not share one
#: (CI30: both probes on one domain, two publishers on /mmr1/effort_command, authority refused).
_IN_USE: set[int] = set()


def _domain() -> int:
    return draw_domain({int(os.environ['ROS_DOMAIN_ID']), *_IN_USE})  # not the session's


@pytest.mark.parametrize(
    ('params', 'hw_yaml', 'message'),
    [
        # The run's parameter set and control rate are required with robots (no default).
        ({'robots': ['mmr1'], 'params': PARAMS}, None, 'parameter control_rate: required'),
        # A hardware file written for another geometry than the run's parameter set: refused.
        (
            {'robots': ['mmr1'], 'params': PARAMS, 'control_rate': 100.0},
            {'wheel_radius': 0.1},
            'parameter mmr1.wheel_radius=0.1 (config_file',
        ),
    ],
)
def test_refused_run_configuration_is_one_line_and_exit_2(tmp_path, params, hw_yaml, message):
    if hw_yaml is not None:
        (tmp_path / 'hw.yaml').write_text(yaml.safe_dump(hw_yaml))
        params = dict(params, config_file=str(tmp_path / 'hw.yaml'))
    (tmp_path / 'params.yaml').write_text(yaml.safe_dump({'/hw': {'ros__parameters': params}}))
    cmd = [sys.executable, '-m', 'mmr_hw.hw_node', '--ros-args', '--params-file']
    proc = subprocess.run(
        [*cmd, str(tmp_path / 'params.yaml')],
        env=_env(_domain()),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert lines[-1].startswith('hw: ConfigError: ') and message in lines[-1], proc.stderr


def _rig(tmp_path_factory, radio_timeout: float = 0.5):
    """The hw node of one robot over the emulators, with a probe node (a generator)."""
    radio, bus = BaseRadio([ADDR], escaped=True), MX64Bus(IDS)
    base_dev, dxl_dev = PtyDevice(radio).start(), PtyDevice(bus).start()
    domain = _domain()
    _IN_USE.add(domain)
    env = _env(domain)
    tmp = tmp_path_factory.mktemp('hw')
    log = tmp / 'hw.log'
    # What the run's bringup writes for the hw node (docs/hw.md §Configuration).
    run = {
        'robots': ['mmr1'],
        'params': PARAMS,
        'control_rate': CONTROL_RATE,
        'grasps': GRASP,
        # The watchdog alone (these tests resume after it); the team stop: test_hw_core.py.
        'mmr1': {'initial_pose': POSE0, 'team_stop_timeout': 0.0},
    }
    (tmp / 'params.yaml').write_text(yaml.safe_dump({'/hw': {'ros__parameters': run}}))
    cmd = [
        sys.executable,
        '-m',
        'mmr_hw.hw_node',
        '--ros-args',
        '--params-file',
        str(tmp / 'params.yaml'),
        '-p',
        f'dynamixel_port:={dxl_dev.port}',
        # The emulated servos answer from threads of this process: the host's latency, not the
        # SDK's 16 ms (CI25: a start-up write unanswered three times on the loaded machine).
        '-p',
        f'dynamixel_latency:={HOST_LATENCY_MS}',
        '-p',
        f'base_port:={base_dev.port}',
        '-p',
        f"base_address:='{ADDR:#x}'",
        '-p',
        'xbee_api_mode:=2',
        '-p',
        f'servo_ids:={IDS}',
        '-p',
        f'servo_directions:={DIRS}',
        '-p',
        f'base_rate:={BASE_RATE}',
        '-p',
        'diagnostics_rate:=2.0',
        '-p',
        'watchdog_timeout:=0.1',
        # The emulators are threads of this process on a busy shared-core machine: tolerate
        # 0.4 s of a silent bus (40 cycles) before the latched fault, not 5 cycles as on the lab.
        '-p',
        'max_comm_errors:=40',
        '-p',
        f'radio_timeout:={radio_timeout}',
    ]
    # The probe's participant first: making one holds this process's GIL for a while on a busy
    # machine, and the emulated servos, threads of this process, must answer the node's
    # start-up writes (CI26: servo 4 unanswered three times while the probe was being made).
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    probe = Probe(ctx)
    fh = open(log, 'w')  # noqa: SIM115 (closed in teardown)
    proc = subprocess.Popen(cmd, env=env, stdout=fh, stderr=subprocess.STDOUT)
    ok = probe.wait_for(lambda: len(probe.js) > 5, 30.0)
    assert ok, f'no joint_states from the hw node; log:\n{log.read_text()}'
    probe.wait_for(lambda: len(probe.diag) > 0 and len(probe.obj) > 0, 10.0)
    yield {
        'radio': radio,
        'bus': bus,
        'base': base_dev,
        'dxl': dxl_dev,
        'proc': proc,
        'probe': probe,
        'log': log,
    }
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
    fh.close()
    # The executor lets go of the node before it is destroyed (CI28: a segfault in
    # destroy_node with the node still in its executor).
    probe.ex.remove_node(probe)
    probe.ex.shutdown(timeout_sec=1.0)
    probe.destroy_node()
    rclpy.shutdown(context=ctx)
    _IN_USE.discard(domain)
    base_dev.close()
    dxl_dev.close()


@pytest.fixture(scope='module')
def rig(tmp_path_factory):
    # Shared by the module: one latched fault fails every later test. The emulated radio answers
    # from threads of this process, and with both cores busy it fell silent for 0.5 s (CI41:
    # "radio silent ... 0.501 s" latched, four tests failed after it): 2 s here; the radio's own
    # timeout is tested on a fresh rig at the default 0.5 s.
    yield from _rig(tmp_path_factory, radio_timeout=2.0)


@pytest.fixture
def fresh_rig(tmp_path_factory):
    """A rig of its own, for a test that latches a fault."""
    yield from _rig(tmp_path_factory)


def test_object_state_at_rest_is_robot_1_forward_kinematics(rig):
    """Before any command the arm rests at tick 2048 (joint zero) and the platform where
    initial_pose put it: /object/state is the object_fk of exactly that (object_fk itself is
    tested against pinocchio and the grasp solver in test_object_fk.py)."""
    probe = rig['probe']
    assert probe.obj, 'no /object/state'
    first = probe.obj[0]
    assert first.source == 'forward_kinematics' and first.header.frame_id == 'world'
    est = ObjectFK(MMRModel.from_parameter_set(PARAMS), GRASP).estimate(
        POSE0, np.zeros(6), np.zeros(6)
    )
    p = first.pose.position
    np.testing.assert_allclose([p.x, p.y, p.z], est.position, atol=1e-9)
    q = first.pose.orientation
    np.testing.assert_allclose([q.x, q.y, q.z, q.w], est.quaternion_xyzw, atol=1e-9)
    od = probe.odom[0]
    assert [od.pose.pose.position.x, od.pose.pose.position.y] == POSE0[:2]
    s = diag(probe.diag[-1], 'hw/object_state')
    assert value(s, 'source') == 'mmr1 forward kinematics'


def test_joint_states_and_odom_follow_the_emulated_motion(rig):
    probe, bus, radio = rig['probe'], rig['bus'], rig['radio']
    probe.run(1.5, TAU)
    js = probe.js[-1]
    assert list(js.name) == JOINTS  # docs/topics.md order
    # Arm: joint angle = direction * (servo angle - pi) (joint_offsets default pi, mx64 docstring)
    servo_q = bus.positions()
    expect = np.array(DIRS) * (servo_q - math.pi)
    np.testing.assert_allclose(js.position[2:], expect, atol=0.05)  # 10 ms of motion + 1 tick
    # Positive torque moves every driven joint positive, whatever its servo direction.
    assert js.position[2] > 0.05 and js.position[3] > 0.05
    assert servo_q[1] < math.pi  # joint_2 is reversed: its servo turned CW
    assert js.velocity[2] > 0.0 and js.velocity[3] > 0.0
    # Measured effort: k_t * Current(68); the emulator's current loop is ideal, so ~ the command
    # (Goal Torque quantised to 4.5 mA * 1.4634 N.m/A = 6.6 mN.m).
    np.testing.assert_allclose(js.effort[2:4], TAU[2:4], atol=0.01)
    # Wheels forward: odometry x grows, y stays ~0, twist v ~ r * wheel speed of the emulator.
    board = radio.boards[ADDR]
    od = probe.odom[-1]
    assert od.header.frame_id == 'mmr1/odom' and od.child_frame_id == 'mmr1/base_link'  # REP 105
    assert od.pose.pose.position.x > POSE0[0] + 0.01
    assert abs(od.pose.pose.position.y - POSE0[1]) < 0.01
    wheel_speed = board.right.omega_m / GEAR  # [rad/s], emulator truth
    assert wheel_speed > 0.1
    # Filtered (30 rad/s bandwidth) while accelerating: within 30 % of r * w.
    assert od.twist.twist.linear.x == pytest.approx(R * wheel_speed, rel=0.3)
    assert js.velocity[0] == pytest.approx(wheel_speed, rel=0.3)
    # Wheel position from counts: 400 counts/motor rev * 30 (emulator constants); the last
    # telemetry is at most two base periods (2 / 20 Hz) old.
    lag = 2.0 / BASE_RATE * wheel_speed
    assert board.right.theta_m / GEAR - lag - 0.01 <= js.position[0] <= board.right.theta_m / GEAR


def test_odometry_keeps_the_base_rate_through_lost_telemetry(rig):
    """Telemetry the radio loses does not silence /odom (a controller stops commanding after
    0.1 s of a silent input): once a sample is a base period late, the hw node publishes the
    latest estimate again (docs/topics.md). Before, 0.3 s of lost telemetry was 0.3 s without
    odometry."""
    probe, radio = rig['probe'], rig['radio']
    probe.run(0.5, TAU)
    n, drops = len(probe.odom), radio.faulted['drop']
    radio.drop_next(6)  # the next 6 telemetries: 0.3 s at 20 Hz (under the 0.5 s radio timeout)
    probe.run(1.0, TAU)
    assert radio.faulted['drop'] - drops == 6
    # From the last one before the drops on (the gap may open at once).
    stamps = [_secs(m) for m in probe.odom[n - 1 :]]
    assert len(stamps) > 10, stamps
    # No gap of 0.1 s of the node's own progress: its control periods between two odometry
    # messages, counted by its joint states (stamped alike, one per period). Not in seconds of
    # the wall, where a busy CI once gave a 0.25 s gap (whose cause was not recorded).
    js = np.array([_secs(m) for m in probe.js])
    periods = [np.count_nonzero((js > a) & (js < b)) for a, b in itertools.pairwise(stamps)]
    assert max(periods) < 0.1 * CONTROL_RATE, (max(periods), np.diff(stamps).max())
    # Not every control period either: about the base rate (the held estimates fill the gap).
    assert len(stamps) < 2 * BASE_RATE * 1.2, len(stamps)
    assert rig['proc'].poll() is None, rig['log'].read_text()


def test_goal_torques_on_the_wire(rig):
    """Parse the Dynamixel pty tap here, without the SDK or the emulator's parser."""
    rig['probe'].run(0.3, TAU)
    rx, _ = rig['dxl'].taps()
    pkts, i = [], 0
    while True:
        i = rx.find(b'\xff\xff\xfe', i)
        if i < 0 or i + 4 > len(rx):
            break
        n = rx[i + 3]
        pkt = rx[i : i + 4 + n]
        if len(pkt) == 4 + n and pkt[4] == 0x83:  # SYNC_WRITE
            pkts.append(pkt)
        i += 1
    assert pkts, 'no SYNC_WRITE on the wire'
    pkt = pkts[-1]
    # checksum = ~(id + len + inst + params) & 0xFF (protocol 1.0 e-manual)
    assert pkt[-1] == (~sum(pkt[2:-1]) & 0xFF)
    assert pkt[5] == 71 and pkt[6] == 2  # Goal Torque, 2 bytes
    items = {pkt[7 + 3 * k]: pkt[8 + 3 * k] | (pkt[9 + 3 * k] << 8) for k in range(4)}
    # 0.3 N.m / 1.4634 N.m/A / 4.5 mA = 45.6 -> 46 units; joint_2 reversed -> CW bit 10 set.
    assert items == {1: 46, 2: 46 | 0x400, 3: 0, 4: 0}
    # Bulk read of the state block 36..69 for every id: 0x92, 0x00, then (34, id, 36) triplets.
    j = rx.rfind(b'\xff\xff\xfe\x0f\x92\x00')
    assert j >= 0
    assert rx[j + 6 : j + 18] == bytes([34, 1, 36, 34, 2, 36, 34, 3, 36, 34, 4, 36])


def test_base_link_bytes_within_budget(rig):
    probe, dev = rig['probe'], rig['base']
    rx0, tx0 = (len(b) for b in dev.taps())
    t0 = time.monotonic()
    probe.run(2.0, TAU)
    rx1, tx1 = (len(b) for b in dev.taps())
    span = time.monotonic() - t0
    b = budget(1, BASE_RATE)  # docs/hw_protocol.md table, 1 robot at 20 Hz
    host_to_radio = (rx1 - rx0) / span
    radio_to_host = (tx1 - tx0) / span
    # Escaping only adds bytes, and timers jitter: measured ≤ the worst case, ≥ 0.8 of nominal.
    assert 0.8 * b.serial_tx_Bps <= host_to_radio <= b.serial_share_escaped_worst * 11520
    assert 0.8 * b.serial_rx_Bps <= radio_to_host <= b.serial_share_escaped_worst * 11520


def test_garbage_frames_are_counted_and_dropped(rig):
    probe, radio, proc = rig['probe'], rig['radio'], rig['proc']
    n_diag = len(probe.diag)
    probe.wait_for(lambda: len(probe.diag) > n_diag, 3.0, TAU)
    before = int(value(diag(probe.diag[-1], 'mmr1/base_link'), 'frame_errors'))
    rng = np.random.default_rng(7)
    radio.inject(rng.integers(0, 256, 2000, dtype=np.uint8).tobytes())  # noise
    faulted_before = dict(radio.faulted)  # the rig is the module's: counts from before
    radio.corrupt_next(2)  # XBee checksum broken
    radio.corrupt_payload_next(2)  # payload CRC broken
    radio.truncate_next(2)
    # A well-formed frame of an unknown type (0x95 node identification) and an unknown payload.
    radio.inject(b'\x7e\x00\x02\x95\x00\x6a')
    radio.inject(xbee.receive_packet(ADDR, 0x1000, b'\x77\x00\x00', True))
    tel_before = int(value(diag(probe.diag[-1], 'mmr1/base_link'), 'telemetry'))
    probe.run(2.0, TAU)
    assert proc.poll() is None, rig['log'].read_text()
    s = diag(probe.diag[-1], 'mmr1/base_link')
    after = int(value(s, 'frame_errors'))
    # 6 damaged frames + the unknown frame + the unknown payload, at least (noise adds more).
    assert after - before >= 8
    assert int(value(s, 'unknown_payloads')) >= 1 and int(value(s, 'unknown_type')) >= 1
    assert int(value(s, 'payload_errors')) >= 2
    # Telemetry keeps flowing (20 Hz, 2 s, 6 lost).
    assert int(value(s, 'telemetry')) - tel_before > 20, s
    faulted = {k: v - faulted_before[k] for k, v in radio.faulted.items()}
    assert faulted == {'drop': 0, 'corrupt': 2, 'corrupt_payload': 2, 'truncate': 2}


def test_watchdog_stops_motors(rig):
    probe, radio, bus = rig['probe'], rig['radio'], rig['bus']
    board = radio.boards[ADDR]
    # Commands at 50 Hz until the board drives (a wait that follows progress: on the loaded
    # machine a gap of the probe's publishing beyond the 0.1 s watchdog trips it on the way).
    assert probe.wait_for(lambda: board.enabled and board.right.speed_sp > 0.0, 5.0, TAU)
    probe.run(0.6)  # no commands: 0.1 s watchdog
    assert board.commands[-1].enable is False
    assert board.right.speed_sp == 0.0 and board.left.speed_sp == 0.0
    for i in IDS:  # Goal Torque 0 on every servo (written by the sync write)
        assert bus.servos[i].word(71) & mx64.MAGNITUDE_MAX == 0
    s = diag(probe.diag[-1], 'mmr1/command')
    assert int(value(s, 'watchdog_trips')) >= 1
    # Fresh commands resume (CI29: 0.5 s of them was not enough once on the loaded machine).
    assert probe.wait_for(lambda: board.commands[-1].enable is True, 5.0, TAU)


def test_servo_overload_faults_and_disables_the_arm(rig):
    probe, bus, radio = rig['probe'], rig['bus'], rig['radio']
    bus.set_error(3, mx64.ERR_OVERLOAD)

    def arm_error():
        return probe.diag and diag(probe.diag[-1], 'mmr1/arm').level == DiagnosticStatus.ERROR

    assert probe.wait_for(arm_error, 5.0, TAU)
    s = diag(probe.diag[-1], 'mmr1/arm')
    assert 'overload' in s.message and value(s, 'servo_3_error') == 'overload'
    for i in IDS:  # docs/hw.md §Safety: every servo torque off, torque mode off
        assert bus.servos[i].table[24] == 0 and bus.servos[i].table[70] == 0
        assert bus.servos[i].word(71) == 0
    assert radio.boards[ADDR].commands[-1].enable is False
    assert rig['proc'].poll() is None


def test_emergency_stop_is_the_latched_team_safe_stop(fresh_rig):
    """/estop (mmr_ros.estop): wheels disabled, every servo torque off, latched: commands that
    keep coming do not bring the torque back; the diagnostics say why (docs/safety.md)."""
    from std_msgs.msg import Bool

    probe, bus, radio = fresh_rig['probe'], fresh_rig['bus'], fresh_rig['radio']
    board = radio.boards[ADDR]
    _until_driven(probe, board, bus)
    pub = probe.create_publisher(Bool, '/estop', 10)
    t0 = time.monotonic()

    def torque_off():
        pub.publish(Bool(data=True))
        return all(bus.servos[i].table[24] == 0 for i in IDS)

    assert probe.wait_for(torque_off, 10.0, TAU)
    print(f'e-stop to every servo torque off: {time.monotonic() - t0:.3f} s (commands flowing)')
    probe.run(1.0, TAU)  # commands keep coming: it stays off
    for i in IDS:
        assert bus.servos[i].table[24] == 0 and bus.servos[i].table[70] == 0
        assert bus.servos[i].word(71) == 0
    assert board.commands[-1].enable is False

    wait_for_error(probe, 'emergency stop', 5.0)
    assert fresh_rig['proc'].poll() is None  # still up, reporting


def test_a_pulled_arm_cable_stops_the_team_and_torque_goes_off_once_plugged_back(fresh_rig):
    """The bus cable pulled while the hw node lives: nothing reaches the servos, so nobody can
    switch them off (they keep their last Goal Torque until their power is cut: a limit of the
    hardware, docs/safety.md). The node latches the team fault after ``max_comm_errors``
    silent reads (wheels disabled). Before, it then sent nothing more, and a cable plugged back
    found the servos still at their torque; now the safe stop is repeated while the fault is
    latched, so torque goes off as soon as the bus is back."""
    probe, bus, radio = fresh_rig['probe'], fresh_rig['bus'], fresh_rig['radio']
    probe.run(0.5, TAU)
    assert all(bus.servos[i].table[24] == 1 for i in IDS)
    assert any(bus.servos[i].word(71) & mx64.MAGNITUDE_MAX for i in IDS)  # torque applied
    bus.pull_cable()

    wait_for_error(probe, 'DynamixelCommError', 10.0, TAU)  # the latched fault
    board = radio.boards[ADDR]
    assert board.commands[-1].enable is False  # the platform stopped
    # Unreachable: the servos still hold their torque (what only a power cut ends).
    assert all(bus.servos[i].table[24] == 1 for i in IDS)
    t0 = time.monotonic()
    bus.plug_cable()

    ok = probe.wait_for(lambda: all_torque_off(bus), 5.0, TAU)
    assert ok, 'plugged back, the servos kept their torque'
    print(f'cable plugged back to every servo torque off: {(time.monotonic() - t0) * 1e3:.0f} ms')
    probe.run(0.5, TAU)  # commands keep coming: the fault stays latched, torque stays off
    assert all_torque_off(bus) and fresh_rig['proc'].poll() is None


def test_radio_loss_stops_the_team_and_the_link_coming_back_re_enables_nothing(fresh_rig):
    """The radio link lost (out of range) for 1 s: before, it was a warning, and the boards
    re-enabled their motors the moment the link was back, on the host's stale setpoints. Now
    no telemetry for ``radio_timeout`` (0.5 s) latches the team fault: every servo torque off;
    the board has stopped by its own watchdog, and once the link is back it hears only
    disabled wheel commands (the repeated safe stop)."""
    probe, bus, radio = fresh_rig['probe'], fresh_rig['bus'], fresh_rig['radio']
    board = radio.boards[ADDR]
    _until_driven(probe, board, bus)
    radio.out_of_range()
    t0 = time.monotonic()

    wait_for_error(probe, 'radio silent', 10.0, TAU)
    print(f'radio lost to the reported team fault: {time.monotonic() - t0:.3f} s')
    assert all(bus.servos[i].table[24] == 0 for i in IDS)  # the arm: torque off
    assert not board.enabled  # the board's own watchdog
    n = len(board.commands)
    radio.out_of_range(False)
    probe.run(1.0, TAU)  # the link is back, the controller still commands
    assert len(board.commands) > n, 'no frame reached the board after the link came back'
    assert all(c.enable is False for c in board.commands[n:])
    assert not board.enabled and all(bus.servos[i].table[24] == 0 for i in IDS)


def test_servos_lose_torque_when_the_hw_node_is_killed(fresh_rig):
    """SIGKILL of the hw node mid-run: before, every MX-64T kept Torque Enable = 1 and its last
    Goal Torque for as long as it was watched (protocol 1.0 has no bus watchdog). The guardian
    (mmr_hw.guardian) it started broadcasts torque off once it is gone."""
    import signal

    probe, bus = fresh_rig['probe'], fresh_rig['bus']
    probe.run(0.5, TAU)
    assert all(bus.servos[i].table[24] == 1 for i in IDS)
    assert any(bus.servos[i].word(71) & mx64.MAGNITUDE_MAX for i in IDS)  # torque applied
    t0 = time.monotonic()
    fresh_rig['proc'].send_signal(signal.SIGKILL)
    fresh_rig['proc'].wait(timeout=10)

    end = time.monotonic() + 10.0
    while not all_torque_off(bus) and time.monotonic() < end:
        time.sleep(0.005)
    took = time.monotonic() - t0
    assert all_torque_off(bus), 'the servos kept their torque after the hw node was killed'
    print(f'SIGKILL to every servo torque off: {took * 1e3:.0f} ms')
    end = time.monotonic() + 10.0
    log = ''
    while 'guardian: hw node' not in log and time.monotonic() < end:
        time.sleep(0.05)
        log = fresh_rig['log'].read_text()
    assert 'torque off broadcast on 1 of 1 Dynamixel buses' in log, log[-2000:]


def test_a_frozen_hw_node_is_killed_and_its_servos_lose_torque(fresh_rig):
    """SIGSTOP of the hw node mid-run (a frozen process: before, the servos kept their torque,
    and the guardian only acted on the node's death). Its heartbeat stops, so the guardian
    SIGKILLs it (it must never write to the bus again) and broadcasts torque off."""
    import signal

    from mmr_hw.guardian import FREEZE_TIMEOUT

    probe, bus, proc = fresh_rig['probe'], fresh_rig['bus'], fresh_rig['proc']
    probe.run(0.5, TAU)
    assert any(bus.servos[i].word(71) & mx64.MAGNITUDE_MAX for i in IDS)  # torque applied
    t0 = time.monotonic()
    proc.send_signal(signal.SIGSTOP)
    assert proc.wait(timeout=30) == -signal.SIGKILL  # the guardian killed it

    def torque_off():
        return all(bus.servos[i].table[24] == 0 and bus.servos[i].word(71) == 0 for i in IDS)

    end = time.monotonic() + 10.0
    while not torque_off() and time.monotonic() < end:
        time.sleep(0.005)
    took = time.monotonic() - t0
    assert torque_off(), 'the servos kept their torque after the hw node froze'
    assert took >= FREEZE_TIMEOUT - 0.05  # it waited for the heartbeat, no sooner
    print(f'SIGSTOP to every servo torque off: {took * 1e3:.0f} ms')
    end = time.monotonic() + 10.0
    log = ''
    while 'guardian: hw node' not in log and time.monotonic() < end:
        time.sleep(0.05)
        log = fresh_rig['log'].read_text()
    # Its state read before the kill: stopped (T), where SIGSTOP left it.
    assert 'frozen (no heartbeat for ' in log and '; state T' in log, log
    assert '): killed: torque off broadcast on 1 of 1' in log, log


def test_a_second_command_publisher_is_a_team_fault(fresh_rig):
    """Command authority: before, a rogue publisher at 100 Hz drove both arms at 2 N·m and the
    wheels to their clamp. Now a second publisher on a command topic latches the team safe stop
    naming it."""
    probe, bus, radio = fresh_rig['probe'], fresh_rig['bus'], fresh_rig['radio']
    _until_driven(probe, radio.boards[ADDR], bus)
    rogue = probe.create_publisher(JointEffortCommand, '/mmr1/effort_command', COMMAND)

    def faulted():
        return probe.diag and any(
            st.level == DiagnosticStatus.ERROR and 'command authority' in st.message
            for st in probe.diag[-1].status
        )

    assert probe.wait_for(faulted, 15.0, TAU)
    for i in IDS:
        assert bus.servos[i].table[24] == 0 and bus.servos[i].word(71) == 0
    assert radio.boards[ADDR].commands[-1].enable is False
    probe.destroy_publisher(rogue)
    probe.run(0.5, TAU)  # latched: the rogue gone, commands flowing, still off
    assert all(bus.servos[i].table[24] == 0 for i in IDS)
