# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Device layers against the emulators over real ptys: dynamixel-sdk ↔ emulated MX-64T bus,
BaseLink ↔ emulated XBee + ATmega boards. Wire bytes are parsed here, independently."""

import math
import time

import numpy as np
import pytest

from mmr_hw import mx64
from mmr_hw.base_link import BaseLink
from mmr_hw.dynamixel_bus import START_TRIES, DynamixelBus, check_sdk_version
from mmr_hw.emulators.base_board import GEAR, BaseRadio
from mmr_hw.emulators.mx64_bus import HOST_LATENCY_MS, MX64Bus, Servo
from mmr_hw.emulators.pty_device import PtyDevice
from mmr_hw.errors import ConfigError, DynamixelCommError, TransportError
from mmr_hw.transport import open_port

IDS = [1, 2, 3, 4, 5]


def packets(raw: bytes) -> list[bytes]:
    """Split protocol-1.0 packets FF FF id len … chk out of a tap, checking every checksum."""
    out, i = [], 0
    while (i := raw.find(b'\xff\xff', i)) >= 0 and i + 4 <= len(raw):
        n = raw[i + 3]
        pkt = raw[i : i + 4 + n]
        assert pkt[-1] == (~sum(pkt[2:-1]) & 0xFF), pkt.hex()  # e-manual checksum
        out.append(pkt)
        i += 4 + n
    return out


@pytest.fixture
def arm():
    emu = MX64Bus(IDS)
    with PtyDevice(emu) as dev:
        bus = DynamixelBus(
            dev.port,
            1_000_000,
            IDS,
            [1, -1, 1, 1, 1],
            [math.pi] * 5,
            mx64.TORQUE_PER_AMP,
            [5.0] * 5,
            HOST_LATENCY_MS,
        )
        bus.open()
        yield bus, emu, dev
        bus.close()


def test_sdk_version_is_supported():
    assert check_sdk_version().startswith('3.7.')


def test_enable_write_read_disable_on_the_wire(arm):
    bus, emu, dev = arm
    bus.enable_torque_mode()
    assert bus.write_torques(np.array([1.0, 1.0, 0.0, 0.0, 9.0])) == 1  # 9 N.m clamped to 5
    time.sleep(0.05)
    st = bus.read_state()
    rx, tx = dev.taps()
    pk = packets(rx)
    # Enable per servo: WRITE(3) of Goal Torque 0, then 70 = 1, then 24 = 1.
    writes = [(p[2], p[5], p[6:-1]) for p in pk if p[4] == 0x03]
    assert (1, 71, b'\x00\x00') in writes and (1, 70, b'\x01') in writes
    assert (5, 24, b'\x01') in writes
    sync = [p for p in pk if p[4] == 0x83][-1]
    # 1 N.m / 1.4634 N.m/A / 4.5 mA = 151.8 -> 152 = 0x98; joint 2 reversed: 152 | 0x400 = 0x498;
    # 5 N.m -> 759.3 -> 759 = 0x2F7.
    assert sync[2:7] == bytes([0xFE, 4 + 5 * 3, 0x83, 71, 2])
    assert sync[7:-1] == bytes([1, 0x98, 0x00, 2, 0x98, 0x04, 3, 0, 0, 4, 0, 0, 5, 0xF7, 0x02])
    # Status packets: 5 answers of 34 bytes each to the bulk read.
    status = [p for p in packets(tx) if p[3] == 36]
    assert [p[2] for p in status[-5:]] == IDS
    # Units and signs: joint 1 and 2 both moved positive under +1 N.m.
    assert st.position[0] > 0.0 and st.position[1] > 0.0
    # Positions equal the ticks in the status packets on the wire (36-37 = params 0-1).
    ticks = [p[5] | (p[6] << 8) for p in status[-5:]]
    expect = [
        mx64.ticks_to_rad(t, d, math.pi) for t, d in zip(ticks, [1, -1, 1, 1, 1], strict=True)
    ]
    np.testing.assert_allclose(st.position, expect, atol=1e-12)
    assert st.voltage[0] == pytest.approx(12.0) and st.temperature[0] == 40
    assert bus.disable() == []
    for s in emu.servos.values():
        assert s.table[24] == 0 and s.table[70] == 0


def test_error_bits_and_lost_status(arm):
    bus, emu, dev = arm
    emu.set_error(3, mx64.ERR_OVERLOAD)
    st = bus.read_state()
    assert st.error.tolist() == [0, 0, mx64.ERR_OVERLOAD, 0, 0]
    emu.drop_next(1)
    with pytest.raises(DynamixelCommError, match='servo 1'):
        bus.read_state()
    emu.corrupt_next(1)
    with pytest.raises(DynamixelCommError):
        bus.read_state()
    time.sleep(0.05)
    bus.read_state()  # the bus recovers on the next cycle
    assert bus.comm_errors == 2


def test_waiting_for_a_status_packet_does_not_spin_the_cpu(arm):
    """A lost status packet makes the bulk read wait its whole packet timeout (about 100 ms
    here). The SDK's read loop with a non-blocking port spun the bus thread's core for all of
    it (measured: CPU time about equal to the wall time); the port's reads now block."""
    bus, emu, dev = arm
    bus.read_state()
    emu.drop_next(1)
    wall, cpu = time.monotonic(), time.thread_time()
    with pytest.raises(DynamixelCommError, match='servo 1'):
        bus.read_state()
    wall, cpu = time.monotonic() - wall, time.thread_time() - cpu
    assert wall > 0.05  # it did wait for the packet timeout
    assert cpu < 0.3 * wall, f'{cpu * 1000:.1f} ms of CPU in {wall * 1000:.1f} ms of waiting'


def test_unplugged_port_raises_transport_error(arm):
    bus, emu, dev = arm
    dev.unplug()
    with pytest.raises((TransportError, DynamixelCommError)):
        for _ in range(3):
            bus.write_torques(np.zeros(5))
            bus.read_state()


def test_the_packet_timeout_follows_the_latency():
    """The SDK's formula, with the port's latency: byte time × length + 2 × latency + 2 ms."""
    from mmr_hw.transport import SDK_LATENCY_MS, UrlPortHandler

    for latency in (SDK_LATENCY_MS, 1.0, HOST_LATENCY_MS):
        port = UrlPortHandler('loop://', latency)
        port.tx_time_per_byte = 0.01  # 1 Mbaud, 10 bits a byte [ms]
        port.setPacketTimeout(40)
        assert port.packet_timeout == pytest.approx(0.4 + 2.0 * latency + 2.0)
    with pytest.raises(ConfigError, match='dynamixel_latency=0'):
        DynamixelBus('loop://', 1_000_000, [1], [1], [0.0], 1.46, [1.0], 0.0)


def test_bad_parameters_are_named():
    with pytest.raises(ConfigError, match='servo_directions'):
        DynamixelBus('loop://', 1_000_000, [1, 2], [1, 0], [0.0, 0.0], 1.46, [1.0, 1.0])
    with pytest.raises(ConfigError, match='arm_torque_limits'):
        DynamixelBus('loop://', 1_000_000, [1], [1], [0.0], 1.46, [100.0])
    with pytest.raises(TransportError, match='/nonexistent'):
        open_port('/nonexistent/tty', 115200)


@pytest.mark.parametrize('escaped', [False, True])
def test_base_link_pi_loop_and_board_watchdog(escaped):
    addr = 0x0013A20040000002
    radio = BaseRadio([addr, 0x0013A20040000003], escaped)
    with PtyDevice(radio) as dev:
        port = open_port(dev.port, 115200)
        link = BaseLink(port, addr, escaped)
        link.send_config(0, 200, 0.05, 0.5, 20.0)
        tel = []
        acks = []
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            link.send_wheels(5.0, -2.0, enable=True)
            time.sleep(0.02)
            for m in link.poll():
                (tel if hasattr(m, 'enc_right') else acks).append(m)
        board = radio.boards[addr]
        assert acks and acks[0].status == 0 and board.watchdog_ms == 200
        # PI loop reached the setpoints (emulator truth) and counts follow: 400 counts/rev, 30:1.
        assert board.right.omega_m / GEAR == pytest.approx(5.0, rel=0.05)
        assert board.left.omega_m / GEAR == pytest.approx(-2.0, rel=0.05)
        assert tel[-1].enc_right > 0 > tel[-1].enc_left
        assert tel[-1].cmd_seq == board.cmd_seq and tel[-1].faults == 0
        rate = tel[-1].enc_right / (board.right.theta_m * 400 / (2 * math.pi))
        assert rate == pytest.approx(1.0, abs=0.1)
        assert radio.boards[0x0013A20040000003].commands == []  # the other board heard nothing
        time.sleep(0.4)  # > 200 ms board watchdog
        link.send_heartbeat(0)  # a heartbeat alone does not re-enable the motors
        time.sleep(0.05)
        assert not board.enabled and board.right.speed_sp == 0.0
        port.close()


def test_enable_retries_a_lost_status_packet_and_gives_up_on_a_dead_servo(arm):
    bus, emu, dev = arm
    n = START_TRIES
    emu.drop_next(n - 1)  # all answers but the last lost: the first write is tried n times
    bus.enable_torque_mode()
    assert bus.comm_errors == n - 1
    writes = [(p[2], p[5]) for p in packets(dev.taps()[0]) if p[4] == 0x03]
    assert writes[:n] == [(1, 71)] * n and writes[n] == (1, 70)
    emu.drop_next(n)  # n in a row: a dead bus, not noise
    with pytest.raises(DynamixelCommError, match='no status packet'):
        bus.enable_torque_mode()


def test_disable_retries_a_lost_status_packet_and_reports_a_dead_servo(arm):
    bus, emu, dev = arm
    bus.enable_torque_mode()
    start = len([p for p in packets(dev.taps()[0]) if p[4] == 0x03])
    emu.drop_next(2)  # the first two answers lost: the first torque-off write is tried 3 times
    assert bus.disable() == []
    writes = [(p[2], p[5]) for p in packets(dev.taps()[0]) if p[4] == 0x03][start:]
    assert writes[:3] == [(1, 71)] * 3 and writes[3] == (1, mx64.TORQUE_OFF[1][1][0])
    assert all(emu.servos[i].word(24) == 0 for i in emu.servos)  # every servo torque-off
    emu.drop_next(3)  # three in a row: reported, and the other servos are still tried
    failures = bus.disable()
    assert len(failures) == 1 and failures[0].startswith('servo 1 addr 71')
    writes = [(p[2], p[5]) for p in packets(dev.taps()[0]) if p[4] == 0x03]
    assert writes[-1] == (max(emu.servos), 24)


def test_disable_calls_progress_before_every_write_so_a_slow_stop_keeps_beating(arm):
    """Every unanswered torque-off write waits the SDK's packet timeout: with eight answers
    lost the sequence outlasts the guardian's freeze timeout, yet ``progress`` (the hw node's
    heartbeat) is called before every write, never more than one packet timeout apart."""
    from mmr_hw.guardian import FREEZE_TIMEOUT

    bus, emu, dev = arm
    bus.enable_torque_mode()
    start = len([p for p in packets(dev.taps()[0]) if p[4] == 0x03])
    beats: list[float] = []
    emu.drop_next(8)
    t0 = time.monotonic()
    failures = bus.disable(lambda: beats.append(time.monotonic()))
    t1 = time.monotonic()
    writes = [p for p in packets(dev.taps()[0]) if p[4] == 0x03][start:]
    assert len(beats) == len(writes)  # one beat per write on the wire, retries included
    # Each lost answer is one write more, but the last of a write given up after STOP_TRIES.
    assert len(writes) == len(IDS) * len(mx64.TORQUE_OFF) + 8 - len(failures)
    assert t1 - t0 > FREEZE_TIMEOUT, t1 - t0  # the whole sequence: longer than the guardian
    gaps = np.diff([t0, *beats, t1])
    print(
        f'\ntorque off with 8 answers lost: {t1 - t0:.2f} s, beats at most {gaps.max():.3f} s apart'
    )
    assert gaps.max() < 0.5 * FREEZE_TIMEOUT, gaps.max()
    assert all(emu.servos[i].word(24) == 0 for i in emu.servos)


def test_open_retries_a_lost_status_packet_and_names_a_silent_servo(arm):
    bus, emu, dev = arm
    bus.close()
    n = START_TRIES
    emu.drop_next(n - 1)  # all answers to the model-number read but the last lost: tried again
    bus.open()
    assert bus.comm_errors == n - 1
    bus.close()
    emu.drop_next(n)  # n in a row: that servo is not there
    with pytest.raises(DynamixelCommError, match='no status packet'):
        bus.open()


def test_the_torque_off_sequence_has_no_moment_of_torque():
    """Written one register at a time to a servo in torque mode, whose Goal Position is far
    from where it is: after Goal Torque 0 no write leaves it producing torque. The old order
    (mode off before Torque Enable off) left it in position mode with torque on: stall torque
    toward the old Goal Position, until the next write (the emulator's servo model)."""
    servo = Servo(1, 0.02, 0.5, 0.02, q0=math.pi)
    servo.write(mx64.GOAL_POSITION[0], (0).to_bytes(2, 'little'))  # far from tick 2048
    for addr, value in ((mx64.TORQUE_CONTROL_MODE_ENABLE[0], 1), (mx64.TORQUE_ENABLE[0], 1)):
        servo.write(addr, bytes([value]))
    servo.write(mx64.GOAL_TORQUE[0], (300).to_bytes(2, 'little'))
    assert servo.torque() != 0.0  # torque mode, driving
    for k, (what, (addr, size)) in enumerate(mx64.TORQUE_OFF):
        servo.write(addr, bytes(size))
        assert servo.torque() == 0.0, f'torque after writing {what} (step {k + 1})'
    assert servo.table[24] == 0 and servo.table[70] == 0 and servo.word(71) == 0
