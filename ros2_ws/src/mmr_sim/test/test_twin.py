# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The lab twin (mmr_sim.twin): the emulated devices on real PyBullet physics, spoken to in
their own byte protocols (Dynamixel 1.0 instruction packets, XBee API frames with our payloads),
and once through the real Dynamixel SDK over the twin's pseudo-terminal."""

import math
import threading
import time

import numpy as np
import pytest

from mmr_description import ACTUATED_JOINTS
from mmr_hw import dxl_protocol as dp
from mmr_hw import mx64, xbee
from mmr_hw import payload as pl
from mmr_hw.emulators.base_board import COUNTS_PER_MOTOR_REV
from mmr_sim.config import WorldConfig
from mmr_sim.twin import Twin, TwinRunner, lab_config_file, load_hw
from mmr_sim.world import SimWorld

Q_ARM = (0.3, -0.6, 1.1, 0.4)
IDS = (1, 2, 3, 4)


def _world(robots: int = 1) -> WorldConfig:
    """Mob_ETS robots side by side, no object (the mapping is per robot)."""
    d = {
        'params': 'mob_ets',
        'robots': [
            {'name': f'mmr{k + 1}', 'base': [0.0, 1.5 * k, 0.0], 'q_arm': list(Q_ARM)}
            for k in range(robots)
        ],
    }
    return WorldConfig.from_dict(d)


def _twin(robots: int = 1) -> Twin:
    world = _world(robots)
    _, hw = load_hw(lab_config_file(), world, 0.005)
    return Twin(world, hw)


def _write(dxl_id: int, addr: int, data: bytes) -> bytes:
    return dp.instruction_packet(dxl_id, dp.WRITE, bytes((addr,)) + data)


def _torque_mode(twin: Twin, k: int, goal: dict[int, float]) -> None:
    """Torque mode on robot ``k``'s servos with Goal Torque ``goal`` [N·m] per id (0 elsewhere),
    as the hw node writes it."""
    bus = twin.buses[k]
    for i in IDS:
        g = mx64.torque_to_goal(goal.get(i, 0.0), 1, mx64.TORQUE_PER_AMP)
        bus.on_bytes(_write(i, mx64.GOAL_TORQUE[0], g.to_bytes(2, 'little')), 0.0)
        bus.on_bytes(_write(i, mx64.TORQUE_CONTROL_MODE_ENABLE[0], b'\x01'), 0.0)
        bus.on_bytes(_write(i, mx64.TORQUE_ENABLE[0], b'\x01'), 0.0)


def _read(twin: Twin, k: int, dxl_id: int, addr: int, length: int) -> bytes:
    out = twin.buses[k].on_bytes(dp.instruction_packet(dxl_id, dp.READ, bytes((addr, length))), 0.0)
    assert out[:2] == b'\xff\xff' and out[2] == dxl_id and out[4] == 0, out
    return out[5 : 5 + length]


def test_the_physics_is_held_until_every_arm_is_commanded():
    twin = _twin(2)
    try:
        q0 = [q.copy() for q in twin._q]
        for _ in range(50):
            twin.step(0.0)
        assert twin.released_at is None and twin.physics_steps == 0
        _torque_mode(twin, 0, {4: 0.2})
        _torque_mode(twin, 1, {})  # torque mode, but nothing asked: still held
        for _ in range(50):
            twin.step(0.0)
        assert twin.released_at is None
        np.testing.assert_array_equal(twin._q[0], q0[0])
        _torque_mode(twin, 1, {4: -0.2})
        twin.step(0.0)
        assert twin.released_at is not None and twin.physics_steps == 1
    finally:
        twin.close()


def test_servo_torques_drive_the_physics_as_a_direct_torque_command_would():
    """The twin adds only the wire: robot 0 driven through Goal Torque equals the same world
    driven with the same joint torques through SimWorld.physics_step, step for step."""
    goal = {1: 0.3, 2: -1.2, 3: 0.8, 4: 0.25}
    twin = _twin()
    ref = SimWorld(_world())
    try:
        _torque_mode(twin, 0, goal)
        tau_arm = [
            mx64.goal_to_torque(
                mx64.torque_to_goal(goal[i], 1, mx64.TORQUE_PER_AMP), 1, mx64.TORQUE_PER_AMP
            )
            for i in IDS
        ]
        acts = ref.desc.actuators
        qd = np.zeros(6)
        for _ in range(300):
            twin.step(0.0)
            # the disabled board brakes its wheels (duty 0): the motor's back-EMF
            wheels = [acts[j].drive(0.0, qd[n]) for n, j in enumerate(ACTUATED_JOINTS[:2])]
            ((q, qd),) = ref.physics_step([np.array(wheels + tau_arm)])
        np.testing.assert_allclose(twin._q[0], q, rtol=0, atol=1e-12)
        assert np.max(np.abs(q[2:] - np.array(Q_ARM))) > 0.05  # it did move
    finally:
        twin.close()
        ref.close()


def test_the_control_table_reads_back_the_physics():
    twin = _twin()
    try:
        _torque_mode(twin, 0, {2: -1.5, 4: 0.3})
        for _ in range(200):
            twin.step(0.0)
        q, qd = twin._q[0], twin._qd[0]
        applied = twin.world.robots[0].tau
        for n, i in enumerate(IDS):
            pos = int.from_bytes(_read(twin, 0, i, *mx64.PRESENT_POSITION), 'little')
            assert mx64.ticks_to_rad(pos, 1, math.pi) == pytest.approx(q[2 + n], abs=2e-3)
            spd = int.from_bytes(_read(twin, 0, i, *mx64.PRESENT_SPEED), 'little')
            assert mx64.speed_to_rad_s(spd, 1) == pytest.approx(qd[2 + n], abs=0.012)
            cur = int.from_bytes(_read(twin, 0, i, *mx64.CURRENT), 'little')
            assert mx64.current_to_amp(cur) * mx64.TORQUE_PER_AMP == pytest.approx(
                applied[2 + n], abs=0.01
            )
        assert abs(qd[3]) > 0.1  # joint 2 moving: the speed check compared something
    finally:
        twin.close()


def _send(twin: Twin, k: int, msg, now: float) -> list:
    """``msg`` to robot ``k``'s board; the payloads it answered at once (no radio link)."""
    addr = twin.boards[k].address
    out = twin.radio.on_bytes(xbee.transmit_request(0, addr, pl.encode(msg), escaped=True), now)
    return [pl.decode(bytes(p.rf_data)) for p in xbee.Deframer(True).feed(out)]


def test_the_board_pi_drives_the_simulated_wheels_and_counts_their_encoders():
    twin = _twin()
    try:
        _torque_mode(twin, 0, {1: 0.0, 4: 0.01})  # released; the arm barely loaded
        x0 = twin.world.state().robots[0].base_position.copy()
        tel = []
        for step in range(2000):
            t = step * 1e-3
            if step % 50 == 0:  # the hw node's 20 Hz; the board answers each with telemetry
                tel += _send(twin, 0, pl.WheelCommand(step // 50, True, 3.0, 3.0), t)
            twin.step(t)
        qd = twin._qd[0]
        assert qd[0] == pytest.approx(3.0, rel=0.05) and qd[1] == pytest.approx(3.0, rel=0.05)
        s = twin.world.state().robots[0]
        moved = s.base_position - x0
        assert np.linalg.norm(moved[:2]) > 0.1  # it drove (forward: +x at heading 0)
        assert moved[0] > 0.1
        # A last command: its telemetry counts the encoders of now.
        (last,) = _send(twin, 0, pl.WheelCommand(99, True, 3.0, 3.0), t)
        assert isinstance(last, pl.Telemetry) and len(tel) == 40
        for enc, q in ((last.enc_right, twin._q[0][0]), (last.enc_left, twin._q[0][1])):
            assert enc == math.floor(COUNTS_PER_MOTOR_REV * 30.0 * q / (2 * math.pi))
        assert last.enc_right > 10 * COUNTS_PER_MOTOR_REV  # 2 s at up to 3 rad/s: it counted
    finally:
        twin.close()


def test_the_board_watchdog_stops_the_wheels_when_the_radio_goes_silent():
    twin = _twin()
    try:
        _torque_mode(twin, 0, {4: 0.01})
        for step in range(1000):
            if step % 50 == 0:
                _send(twin, 0, pl.WheelCommand(step, True, 3.0, 3.0), step * 1e-3)
            twin.step(step * 1e-3)
        assert twin._qd[0][0] > 2.5
        board = twin.boards[0]
        silent_from = 950  # the last command
        stopped_at = None
        for step in range(1000, 2500):
            twin.step(step * 1e-3)
            if stopped_at is None and not board.enabled:
                stopped_at = step
        # The board's own watchdog (250 ms) disables the bridge; the motor then brakes.
        assert stopped_at is not None and stopped_at - silent_from == pytest.approx(250, abs=2)
        assert board.faults() & pl.FAULT_WATCHDOG
        assert abs(twin._qd[0][0]) < 0.1 and abs(twin._qd[0][1]) < 0.1
    finally:
        twin.close()


def test_an_overloaded_servo_turns_its_torque_off_at_once():
    twin = _twin()
    try:
        _torque_mode(twin, 0, {2: -1.5, 4: 0.3})
        twin.step(0.0)
        assert twin.efforts()[0, 3] == pytest.approx(-1.5, abs=0.01)
        twin.buses[0].set_error(2, mx64.ERR_OVERLOAD)
        tau = twin.efforts()[0]
        assert tau[3] == 0.0 and tau[5] == pytest.approx(0.3, abs=0.01)
    finally:
        twin.close()


def test_a_hardware_config_that_does_not_fit_the_world_is_refused():
    world = WorldConfig.from_dict(
        {'params': 'mob_ets', 'robots': [{'name': 'mmr7', 'base': [0, 0, 0], 'q_arm': list(Q_ARM)}]}
    )
    with pytest.raises(Exception, match='mmr7'):
        load_hw(lab_config_file(), world, 0.005)
    bare = WorldConfig.from_dict(
        {'robots': [{'name': 'mmr1', 'base': [0, 0, 0], 'q_arm': [0.0, 0.6, -1.4, 0.8]}]}
    )
    _, hw = load_hw(lab_config_file(), _world(), 0.005)
    with pytest.raises(ValueError, match='no wheel actuators'):
        Twin(bare, hw)


def test_the_sdk_talks_to_the_twin_over_its_pseudo_terminal():
    """The real Dynamixel SDK (mmr_hw.dynamixel_bus) on the twin's port: torque mode, a torque,
    and a state read that is the physics'."""
    from mmr_hw.dynamixel_bus import DynamixelBus

    twin = _twin()
    runner = TwinRunner(twin)
    stop = threading.Event()
    thread = threading.Thread(target=runner.run, args=(stop.is_set,), daemon=True)
    thread.start()
    bus = DynamixelBus(
        runner.dxl_ptys[0].port,
        1_000_000,
        list(IDS),
        [1] * 4,
        [math.pi] * 4,
        mx64.TORQUE_PER_AMP,
        [5.0] * 4,
        latency_ms=50.0,
    )
    try:
        bus.open()
        bus.enable_torque_mode()
        bus.write_torques(np.array([0.0, -1.5, 0.0, 0.3]))
        time.sleep(0.3)
        before = twin._q[0][2:].copy()  # the runner thread steps on: the read falls between
        state = bus.read_state()
        after = twin._q[0][2:].copy()
        assert twin.released_at is not None
        tick = 2 * math.pi / mx64.TICKS_PER_REV
        lo, hi = np.minimum(before, after) - tick, np.maximum(before, after) + tick
        assert np.all((lo <= state.position) & (state.position <= hi)), (before, state, after)
        assert abs(state.position[1] - Q_ARM[1]) > 0.01  # joint 2 moved under its torque
    finally:
        stop.set()
        thread.join(5.0)
        bus.close()
        runner.close()
        twin.close()


@pytest.mark.parametrize(
    ('spec', 'message'),
    [
        ('radio_silent@1', 'expected one of'),
        ('brownout@1:2', 'expected one of'),
        ('radio_silent@x:2', 'not a number'),
        ('radio_silent@-1:2', '>= 0 s'),
        ('radio_silent@1:0', 'outside'),
        ('supply@1:70000', 'outside'),
        ('corrupt@1:0', 'outside'),
        ('servo_overload@1:mmr1', 'expected one of'),
    ],
)
def test_bad_fault_specs_are_refused(spec, message):
    from mmr_sim.twin import Fault

    with pytest.raises(ValueError, match=message):
        Fault.parse(spec)
    ok = Fault.parse('servo_overload@0.5:mmr2:3')
    assert (ok.kind, ok.at, ok.args) == ('servo_overload', 0.5, ('mmr2', '3'))


@pytest.mark.parametrize('priority', ['-1', '100'])
def test_a_real_time_priority_out_of_range_is_refused(priority, capsys):
    from mmr_sim.twin import main

    with pytest.raises(SystemExit) as exc:
        main(
            ['--world', 'w.yaml', '--control-period', '0.015', '--hw-config-out', 'h.yaml']
            + ['--rt-priority', priority]
        )
    assert exc.value.code == 2
    assert f'--rt-priority {priority}: 0 (none) or 1..99' in capsys.readouterr().err
