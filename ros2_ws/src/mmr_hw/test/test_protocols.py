# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Known-vector tests of the pure protocol layers: CRC, payload codec, XBee framing, deframer,
MX-64 units. The hex vectors are the examples of docs/hw_protocol.md."""

import binascii
import random

import pytest

from mmr_hw import mx64, xbee
from mmr_hw import payload as pl
from mmr_hw.crc import crc16_ccitt_false
from mmr_hw.errors import FrameError, PayloadError, UnknownFrameError

ADDR = 0x0013A20040A1B2C3


@pytest.mark.parametrize(
    'data, crc',
    [
        (b'123456789', 0x29B1),  # CRC catalogue check value of CRC-16/CCITT-FALSE
        (b'', 0xFFFF),  # init value, nothing processed
        (b'A', 0xB915),  # binascii.crc_hqx(b'A', 0xFFFF), stdlib
    ],
)
def test_crc_known_vectors(data, crc):
    assert crc16_ccitt_false(data) == crc


# (message, payload hex) — docs/hw_protocol.md §Examples. Field bytes from the layout tables;
# CRC bytes cross-checked with the standard library's binascii.crc_hqx(data, 0xFFFF) (the same
# polynomial 0x1021, MSB first), an implementation independent of mmr_hw.crc.
VECTORS = [
    (pl.WheelCommand(1, True, 1.5, -1.5), '01 01 00 01 dc 05 24 fa 6b ec'),
    (
        pl.Telemetry(7, 1, 123456, 1000, -1000, 12000, 40, -40, 0),
        '02 07 00 01 00 40 e2 01 00 e8 03 00 00 18 fc ff ff e0 2e 28 d8 00 9e c1',
    ),
    (pl.Heartbeat(2, 1000), '03 02 00 e8 03 00 00 75 fa'),
    (pl.Config(3, 0, 250, 0.05, 0.5, 20.0), '04 03 00 00 00 fa 00 32 00 f4 01 20 4e 63 9d'),
    (pl.Ack(9, pl.CONFIG, 3, pl.ACK_OK), '05 09 00 04 03 00 00 2a 53'),
]


@pytest.mark.parametrize('msg, hexstr', VECTORS)
def test_payload_known_vectors(msg, hexstr):
    raw = bytes.fromhex(hexstr)
    assert pl.encode(msg) == raw
    assert pl.decode(raw) == msg
    assert len(raw) == pl.SIZE[raw[0]]
    # The CRC is CRC-16/CCITT-FALSE over type|body, little-endian (docs).
    assert int.from_bytes(raw[-2:], 'little') == binascii.crc_hqx(raw[:-2], 0xFFFF)


def test_payload_rejects_damage():
    raw = bytearray(pl.encode(pl.WheelCommand(1, True, 1.5, -1.5)))
    raw[4] ^= 0x01
    with pytest.raises(PayloadError, match='CRC'):
        pl.decode(bytes(raw))
    with pytest.raises(PayloadError, match='expected'):
        pl.decode(bytes(raw[:-1]))
    with pytest.raises(UnknownFrameError):
        pl.decode(b'\x77\x00\x00')
    with pytest.raises(PayloadError, match='speed_right'):
        pl.encode(pl.WheelCommand(1, True, 40.0, 0.0))  # > 32.767 rad/s


# Transmit Request of the WheelCommand vector to ADDR, frame id 0 (docs §Examples).
TX_API1 = '7e 00 18 10 00 00 13 a2 00 40 a1 b2 c3 ff fe 00 00 01 01 00 01 dc 05 24 fa 6b ec 8e'


def test_transmit_request_known_vector():
    frame = xbee.transmit_request(0, ADDR, bytes.fromhex(VECTORS[0][1]), escaped=False)
    assert frame == bytes.fromhex(TX_API1)
    # XBee checksum: 0xFF - (sum of frame data & 0xFF) (Digi API frame spec).
    assert (sum(frame[3:]) & 0xFF) == 0xFF
    esc = xbee.transmit_request(0, ADDR, bytes.fromhex(VECTORS[0][1]), escaped=True)
    # 0x13 in the address is escaped as 7D 33 in API mode 2.
    assert esc[:8] == bytes.fromhex('7e 00 18 10 00 00 7d 33')
    assert xbee.unescape(esc) == frame
    assert len(esc) == xbee.escaped_length(frame)
    with pytest.raises(FrameError):
        xbee.transmit_request(0, ADDR, bytes(85), escaped=False)  # > 84-byte payload


@pytest.mark.parametrize('escaped', [False, True])
def test_deframer_resyncs_and_counts(escaped):
    tel = pl.encode(VECTORS[1][0])
    good = xbee.receive_packet(ADDR, 0x1234, tel, escaped)
    bad_sum = bytearray(good)
    bad_sum[-1] ^= 0x01
    unknown = bytes.fromhex('7e 00 02 95 00 6a')  # valid checksum, unhandled type 0x95
    stream = b'\x00\x11junk' + good + good[:9] + good + bytes(bad_sum) + unknown + good
    d = xbee.Deframer(escaped)
    out = []
    for k in range(0, len(stream), 7):  # arbitrary chunking
        out += d.feed(stream[k : k + 7])
    assert len(out) == 3
    assert all(bytes(p.rf_data) == tel for p in out)
    assert xbee.addr64_int(out[0].x64bit_source_addr) == ADDR
    assert d.stats.truncated == 1
    assert d.stats.bad_checksum == 1
    assert d.stats.unknown_type == 1
    assert d.stats.frames == 3


@pytest.mark.parametrize('escaped', [False, True])
def test_deframer_never_raises_on_garbage(escaped):
    rng = random.Random(1)
    d = xbee.Deframer(escaped)
    good = xbee.receive_packet(ADDR, 0x1234, pl.encode(VECTORS[1][0]), escaped)
    for _ in range(200):
        d.feed(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 64))))
    # After garbage, one start byte clears any half frame; then good frames decode again.
    got = d.feed(b'\x7e\x00\x05' + bytes(8) + good + good)
    assert len(got) >= 1


def test_mx64_units():
    # e-manual: 2048 ticks = 180 deg; bit 10 = CW for speed/load/goal torque.
    assert mx64.ticks_to_rad(2048, 1, 3.141592653589793) == pytest.approx(0.0)
    assert mx64.ticks_to_rad(3072, -1, 3.141592653589793) == pytest.approx(-3.141592653589793 / 2)
    assert mx64.rad_to_ticks(3.141592653589793 / 2, -1, 3.141592653589793) == 1024
    assert mx64.signed_from_bit10(1024 + 100) == -100
    assert mx64.bit10_from_signed(-100) == 1124 and mx64.bit10_from_signed(5000) == 1023
    # 100 units of 0.114 rpm = 11.4 rpm = 1.1938 rad/s.
    assert mx64.speed_to_rad_s(100, 1) == pytest.approx(11.4 * 2 * 3.141592653589793 / 60)
    assert mx64.current_to_amp(2048 + 200) == pytest.approx(0.9)  # 4.5 mA * 200
    # 1 N.m at k_t = 6.0/4.1: 0.6833 A = 151.8 units -> 152, CW when the joint is reversed.
    assert mx64.torque_to_goal(1.0, 1, mx64.TORQUE_PER_AMP) == 152
    assert mx64.torque_to_goal(1.0, -1, mx64.TORQUE_PER_AMP) == 152 | 0x400
    assert mx64.goal_to_torque(152, 1, mx64.TORQUE_PER_AMP) == pytest.approx(1.0, abs=0.004)
    assert mx64.error_names(0x24) == ['overheating', 'overload']
