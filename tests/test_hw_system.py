# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""``mmr run ch4_exp --backend hw``: the unchanged coordinator and controllers against the hw
node, which drives emulated hardware on pseudo-terminals.

Rig: one host XBee (one pty) with both robots' ATmega boards behind it (docs/hw_protocol.md:
all robots share one channel), one MX-64T bus (one pty) per robot, each arm starting at the
configuration that grasps the object at the trajectory start (so robot 1's forward kinematics
must put the object there). The emulated arms carry no object: tracking is not the point.
"""

import contextlib
import json
import math
import statistics
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from graph_run import mmr_run, start, timeout_mark
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from mmr_bringup.graph import placements
from mmr_control.scenario import Scenario
from mmr_hw import dxl_protocol as dp
from mmr_hw import mx64
from mmr_hw.budget import budget
from mmr_hw.emulators.base_board import BaseRadio
from mmr_hw.emulators.mx64_bus import MX64Bus
from mmr_hw.emulators.pty_device import PtyDevice
from mmr_ros.qos import STATUS

# One run of the graph, limited by its progress (graph_run); pytest-timeout a backstop.
pytestmark = [pytest.mark.system, timeout_mark(runs=1)]

SCENARIO = 'ros2_ws/src/mmr_bringup/scenarios/ch4_exp.yaml'
ADDRS = {'mmr1': 0x0013A20040000001, 'mmr2': 0x0013A20040000002}
IDS = [1, 2, 3, 4]
BASE_RATE = 20.0  # [Hz] per robot, the documented default
DURATION = 3.0  # [s] of trajectory


def _start_arms(scenario: Scenario) -> dict[str, np.ndarray]:
    """Arm angles [rad] grasping the object at the start, per robot: the run's one start
    placement (mmr_control.placement, as the sim and the hw node get it)."""
    return {p.name: np.array(p.q_arm) for p in placements(scenario)}


class Probe(Node):
    def __init__(self, context) -> None:
        super().__init__('hw_system_probe', context=context)
        self.diag: list[DiagnosticArray] = []
        self.create_subscription(DiagnosticArray, '/diagnostics', self.diag.append, STATUS)


def _first_object_state(bag):
    """The first /object/state of the run's bag. mmr run starts the trajectory only once the
    recorder listens, so this one precedes any motion (this test's own probe may discover the
    hw node later than that on a busy machine: seen in CI)."""
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == '/object/state']
        for conn, _, raw in reader.messages(connections=conns):
            return reader.deserialize(raw, conn.msgtype)
    raise AssertionError('no /object/state in the bag')


def _values(arr: DiagnosticArray, name: str) -> dict[str, str]:
    st = next(s for s in arr.status if s.name == name)
    return {kv.key: kv.value for kv in st.values}


def _goal_torque_writes(bus: MX64Bus) -> tuple[int, int]:
    """SYNC_WRITEs of Goal Torque (71, 2 bytes) the emulated bus received, and how many carried a
    non-zero torque (parsed from the emulator's instruction log)."""
    n = nonzero = 0
    for ins in list(bus.instructions):
        if ins.inst != dp.SYNC_WRITE:
            continue
        addr, length, items = dp.parse_sync_write(ins.params)
        if addr == mx64.GOAL_TORQUE[0] and length == 2:
            n += 1
            if any(int.from_bytes(d, 'little') & mx64.MAGNITUDE_MAX for d in items.values()):
                nonzero += 1
    return n, nonzero


def _check_odom_frames(bag, robots: list[str]) -> None:
    from rosbags.highlevel import AnyReader

    static, parents = set(), {}
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic in ('/tf', '/tf_static')]
        for conn, _, raw in reader.messages(connections=conns):
            for t in reader.deserialize(raw, conn.msgtype).transforms:
                if conn.topic == '/tf_static':
                    tr, ro = t.transform.translation, t.transform.rotation
                    identity = (tr.x, tr.y, tr.z, ro.x, ro.y, ro.z, ro.w) == (0, 0, 0, 0, 0, 0, 1)
                    static.add((t.header.frame_id, t.child_frame_id, identity))
                else:
                    parents[t.child_frame_id] = t.header.frame_id
    for r in robots:
        assert ('world', f'{r}/odom', True) in static, static
        assert parents.get(f'{r}/base_link') == f'{r}/odom', parents


@contextlib.contextmanager
def _rig(tmp_path):
    """The emulated hardware of ch4_exp on pseudo-terminals and its hw config file:
    yields ``(scenario, hw_yaml, radio, buses)``; the devices are closed on the way out."""
    scenario = Scenario.load(SCENARIO)
    assert list(scenario.robot_names) == ['mmr1', 'mmr2']
    arms = _start_arms(scenario)
    radio = BaseRadio(list(ADDRS.values()), escaped=True)
    # Servo angle = offset + direction * joint angle (docs/hw.md): offset pi, direction +1.
    buses = {rn: MX64Bus(IDS, q0=[math.pi + q for q in arms[rn]]) for rn in ADDRS}
    base_dev = PtyDevice(radio).start()
    dxl_devs = {rn: PtyDevice(bus).start() for rn, bus in buses.items()}
    try:
        cfg = {
            'base_port': base_dev.port,  # both boards behind one host radio
            'xbee_api_mode': 2,
            'base_rate': BASE_RATE,
            'diagnostics_rate': 2.0,
            'servo_ids': IDS,
            # The emulators are threads of this (busy, shared-core) process: tolerate 200 ms of
            # a silent bus (40 cycles) before the latched fault, instead of 5 cycles on the lab.
            'max_comm_errors': 40,
            'robots': {
                'mmr1': {
                    'dynamixel_port': dxl_devs['mmr1'].port,
                    'base_address': '0x0013A20040000001',
                },
                # An unquoted hex address reads as a YAML int: accepted too.
                'mmr2': {'dynamixel_port': dxl_devs['mmr2'].port, 'base_address': ADDRS['mmr2']},
            },
        }
        hw_yaml = tmp_path / 'hw.yaml'
        hw_yaml.write_text(yaml.safe_dump(cfg))
        # The emulated arms carry no object, so /object/state (robot 1's forward kinematics)
        # leaves the trajectory within 0.4 s (0.42 m, measured): the divergence guard is opened
        # for this rig (4 rad: no rotation angle exceeds pi). The emulators are no physics twin.
        opened = yaml.safe_load(Path(SCENARIO).read_text())
        opened['divergence'] = {'position': 1000.0, 'orientation': 4.0}
        scenario_yaml = tmp_path / 'ch4_exp.yaml'
        scenario_yaml.write_text(yaml.safe_dump(opened))
        yield scenario, hw_yaml, radio, buses, scenario_yaml
    finally:
        base_dev.close()
        for d in dxl_devs.values():
            d.close()


def test_mmr_run_ch4_exp_on_the_hw_backend(tmp_path, ros_env, ros_domain_id):
    with _rig(tmp_path) as rig:
        _run_ch4_exp(tmp_path, ros_env, ros_domain_id, *rig)


def _run_ch4_exp(tmp_path, ros_env, ros_domain_id, scenario, hw_yaml, radio, buses, path):
    out = tmp_path / 'run'

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=ros_domain_id)
    probe = Probe(ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(probe)
    spinner = threading.Thread(target=ex.spin, daemon=True)
    spinner.start()
    try:
        t0 = time.monotonic()
        # Stopped with Ctrl-C if it stalls (graph_run): mmr run then stops its whole graph.
        proc = mmr_run(
            ['run', str(path), '--backend', 'hw']
            + ['--hw-config', str(hw_yaml), '--duration', str(DURATION)]
            + ['--out', str(out)],
            ros_env,
        )
        wall = time.monotonic() - t0
    finally:
        ex.shutdown()
        spinner.join(timeout=5)
        probe.destroy_node()
        rclpy.shutdown(context=ctx)
    logs = '\n'.join(f'--- {p.name}\n{p.read_text()[-3000:]}' for p in (out / 'logs').glob('*'))
    assert proc.returncode == 0, f'{proc.stdout}\n{proc.stderr}\n{logs}'
    metrics = json.loads((out / 'metrics.json').read_text())
    # Every node (hw, coordinator, both controllers, the state publisher, the recorder) exited
    # cleanly.
    assert metrics['complete'] is True
    codes = metrics['exit_codes']
    assert len(codes) == 6 and set(codes.values()) == {0}, codes
    # The controllers ran on the hardware inputs: their controller_state reached the watcher
    # (deadline misses are counted per controller), and reference/state pairs were matched.
    assert sorted(metrics['deadline_misses_controllers']) == ['mmr1', 'mmr2']
    assert isinstance(metrics['deadline_misses'], int)
    assert metrics['messages']['matched'] > 0
    assert metrics['duration_s'] > 0.5 * DURATION

    # The arms were driven: Goal Torque sync writes on both buses, non-zero ones among them (the
    # controllers' torques; the watchdog alone writes zeros). How many is the bus cycle's rate,
    # a benchmark's figure (bench_hw): 200 Hz over > 3 s on a quiet machine, 103 writes with two
    # other graphs running beside (CI18). Here only that the arms were driven, and the count.
    for rn, bus in buses.items():
        n, nonzero = _goal_torque_writes(bus)
        print(f'{rn}: {n} Goal Torque writes, {nonzero} non-zero, in {wall:.1f} s of wall time')
        assert n > 50, f'{rn}: {n} Goal Torque writes'
        assert nonzero > 20, f'{rn}: {nonzero} non-zero Goal Torque writes of {n}'
    # Both platforms got enabled wheel commands through the shared radio.
    for rn, addr in ADDRS.items():
        cmds = radio.boards[addr].commands
        assert any(c.enable for c in cmds), f'{rn}: no enabled WheelCommand'

    # /object/state from robot 1's forward kinematics: at the start the arms hold the start
    # configuration, so it is the trajectory's start pose (servo ticks: 2 pi / 4096 rad).
    first = _first_object_state(out / 'bag')
    assert first.source == 'forward_kinematics' and first.header.frame_id == 'world'
    start = scenario.object_start_pose()
    p = first.pose.position
    np.testing.assert_allclose([p.x, p.y, p.z], start[:3], atol=5e-3)
    q = first.pose.orientation
    yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
    assert abs(math.remainder(yaw - start[5], 2 * math.pi)) < 0.01

    # REP 105 on the hardware: the platforms hang on their odom frames, fixed to world.
    _check_odom_frames(out / 'bag', list(ADDRS))

    # Link utilisation in /diagnostics, against the documented budget (docs/hw_protocol.md:
    # N = 2 at 20 Hz, 31 % air, 14 % UART unescaped, 27 % all escaped). Each message gives the
    # rates over the window since the one before; the median over the full windows (not the
    # first, not the last, which the shutdown may cut). One window alone can carry the frames a
    # late read on the loaded machine moved out of the window before (CI: one at 1.107 of the
    # budget); the median cannot.
    radios = [a for a in probe.diag if any(s.name == 'hw/base_radio' for s in a.status)]
    assert len(radios) >= 4, f'{len(radios)} diagnostics in {wall:.1f} s'
    windows = [_values(a, 'hw/base_radio') for a in radios[1:-1]]
    v = windows[-1]
    plan = budget(2, BASE_RATE)
    air = statistics.median(float(w['air_utilisation_estimate']) for w in windows)
    serial = statistics.median(float(w['serial_utilisation_max']) for w in windows)
    assert float(v['air_utilisation_budget']) == pytest.approx(plan.air_share, rel=1e-4)
    assert int(v['robots']) == 2 and int(v['host_radios']) == 1
    # Timers jitter and the shared cores are busy: within 0.7..1.1 of the budget's figures.
    assert 0.7 * plan.air_share <= air <= 1.1 * plan.air_share, v
    assert 0.7 * plan.serial_share <= serial <= 1.1 * plan.serial_share_escaped_worst, v
    cyc = _values(radios[-2], 'hw/bus_cycle')
    print(
        f'\nhw system run: wall {wall:.1f} s; air {100 * air:.1f} % median of '
        f'{[round(100 * float(w["air_utilisation_estimate"]), 1) for w in windows]} (budget '
        f'{100 * plan.air_share:.1f} %), UART {100 * serial:.1f} % (budget '
        f'{100 * plan.serial_share:.1f} %, escaped worst '
        f'{100 * plan.serial_share_escaped_worst:.1f} %); bus cycles {cyc["cycles_per_s"]}/s '
        f'of {cyc["control_rate_Hz"]} Hz, cycle '
        f'{cyc["cycle_time_mean_ms"]} ms mean / {cyc["cycle_time_max_ms"]} ms max, overruns '
        f'{cyc["overruns"]}; arm bus mmr1 '
        f'{_values(radios[-2], "mmr1/arm")["bus_utilisation"]}; deadline misses '
        f'{metrics["deadline_misses_controllers"]}; goal-torque writes '
        f'{ {rn: _goal_torque_writes(b) for rn, b in buses.items()} }'
    )


def test_an_emergency_stop_ends_a_hw_run_with_every_servo_off(tmp_path, ros_env, ros_domain_id):
    """``mmr run --backend hw`` end to end: an operator's /estop while the trajectory runs.
    Every servo loses its torque and both platforms are disabled (the hw node's team safe
    stop), and the run ends with ESTOP_EXIT_CODE naming it (docs/safety.md)."""
    from std_msgs.msg import Bool

    from mmr_bringup.cli import ESTOP_EXIT_CODE
    from mmr_msgs.msg import CoordinatorStatus

    out = tmp_path / 'run'
    with _rig(tmp_path) as (_, hw_yaml, radio, buses, path):
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=ros_domain_id)
        node = Node('operator', context=ctx)
        phase = []
        node.create_subscription(
            CoordinatorStatus, '/coordinator/status', lambda m: phase.append(m.phase), STATUS
        )
        pub = node.create_publisher(Bool, '/estop', 10)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        run = start(
            ['run', str(path), '--backend', 'hw', '--hw-config', str(hw_yaml)]
            + ['--duration', '60', '--no-record', '--out', str(out)],
            ros_env,
        )

        def servos_on() -> bool:
            return any(bus.servos[i].table[24] for bus in buses.values() for i in IDS)

        try:
            t_end = time.monotonic() + 300
            while 'running' not in phase and time.monotonic() < t_end:
                assert run.proc.poll() is None, run.wait().output
                ex.spin_once(timeout_sec=0.1)
            assert 'running' in phase, phase
            t_run = time.monotonic() + 1.0  # 1 s of the trajectory, torque on
            while time.monotonic() < t_run:
                ex.spin_once(timeout_sec=0.01)
            assert servos_on()
            t0 = time.monotonic()
            took = None
            while run.proc.poll() is None and time.monotonic() < t_end:
                pub.publish(Bool(data=True))
                ex.spin_once(timeout_sec=0.005)
                if took is None and not servos_on():
                    took = time.monotonic() - t0
            result = run.wait()
        finally:
            run.kill()
            ex.shutdown()
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
        assert took is not None, 'the servos kept their torque'
        print(f'\nmmr run --backend hw: /estop to every servo torque off {took * 1e3:.0f} ms')
        for rn, bus in buses.items():
            for i in IDS:
                assert bus.servos[i].table[24] == 0 and bus.servos[i].word(71) == 0, (rn, i)
        for rn, addr in ADDRS.items():
            assert radio.boards[addr].commands[-1].enable is False, rn
    assert result.returncode == ESTOP_EXIT_CODE, result.output
    assert 'emergency stop' in result.stderr and 'every node stopped' in result.stderr
    assert result.metrics['complete'] is False and 'emergency stop' in result.metrics['failure']
