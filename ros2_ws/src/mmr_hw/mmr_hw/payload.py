# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The base-link payload codec (pure): mmr messages carried in XBee RF data.

Every payload is ``type (u8) | body | crc (u16)``, little-endian (the ATmega32's avr-gcc byte
order), the CRC-16/CCITT-FALSE over ``type | body``. Layouts, units and known vectors are in
docs/hw_protocol.md; the tests use the same vectors.

Speeds are wheel (gearbox output) speeds in mrad/s, positive = the wheel turns so that the
platform moves forward (after the board's per-wheel wiring sign, which the board applies).
"""

import struct
from dataclasses import dataclass

from mmr_hw.crc import crc16_ccitt_false
from mmr_hw.errors import PayloadError, UnknownFrameError

# Message types [-].
WHEEL_COMMAND = 0x01
TELEMETRY = 0x02
HEARTBEAT = 0x03
CONFIG = 0x04
ACK = 0x05

# WheelCommand.flags bits.
FLAG_ENABLE = 0x01

# Telemetry.faults bits.
FAULT_WATCHDOG = 0x01  # no command/heartbeat within the board's watchdog: motors stopped
FAULT_UNDERVOLTAGE = 0x02  # supply below the board's threshold
FAULT_OVERCURRENT_RIGHT = 0x04
FAULT_OVERCURRENT_LEFT = 0x08
FAULT_BAD_PAYLOAD = 0x10  # the board dropped a payload with a bad CRC since the last telemetry

# Ack.status values.
ACK_OK = 0
ACK_BAD_VALUE = 1

FAULT_NAMES = {
    FAULT_WATCHDOG: 'board_watchdog',
    FAULT_UNDERVOLTAGE: 'undervoltage',
    FAULT_OVERCURRENT_RIGHT: 'overcurrent_right',
    FAULT_OVERCURRENT_LEFT: 'overcurrent_left',
    FAULT_BAD_PAYLOAD: 'board_saw_bad_payload',
}


@dataclass(frozen=True)
class WheelCommand:
    """Host → board: wheel speed setpoints of the board's PI loop."""

    seq: int  # [-] u16, wraps
    enable: bool  # False: motors off (PWM 0), PI integrators reset
    speed_right: float  # [rad/s] wheel speed setpoint, resolution 1 mrad/s
    speed_left: float  # [rad/s]


@dataclass(frozen=True)
class Telemetry:
    """Board → host: encoder counts and board state."""

    seq: int  # [-] u16, the board's own counter
    cmd_seq: int  # [-] u16, seq of the last wheel command applied
    board_time_ms: int  # [ms] u32, board clock
    enc_right: int  # [counts] i32, quadrature counts of the right motor encoder, wraps
    enc_left: int  # [counts] i32
    supply_mv: int  # [mV] u16
    duty_right: int  # [1/127 of full PWM] i8, signed
    duty_left: int  # [1/127 of full PWM] i8
    faults: int  # [-] u8, FAULT_* bits


@dataclass(frozen=True)
class Heartbeat:
    """Host → board: keeps the board watchdog alive, carries host time."""

    seq: int  # [-] u16
    host_time_ms: int  # [ms] u32


@dataclass(frozen=True)
class Config:
    """Host → board: loop and link settings; the board answers with an Ack."""

    seq: int  # [-] u16
    telemetry_period_ms: int  # [ms] u16, 0 = telemetry only in answer to wheel commands
    watchdog_ms: int  # [ms] u16, board stops the motors when no command/heartbeat this long
    kp: float  # [duty/(rad/s)] PI proportional gain, resolution 1e-3
    ki: float  # [duty/rad] PI integral gain, resolution 1e-3
    max_speed: float  # [rad/s] setpoint clamp, resolution 1 mrad/s


@dataclass(frozen=True)
class Ack:
    """Board → host: answer to a Config."""

    seq: int  # [-] u16
    acked_type: int  # [-] u8, type of the acknowledged payload
    acked_seq: int  # [-] u16
    status: int  # [-] u8, ACK_OK or ACK_BAD_VALUE


Message = WheelCommand | Telemetry | Heartbeat | Config | Ack

_BODY = {
    WHEEL_COMMAND: struct.Struct('<HBhh'),
    TELEMETRY: struct.Struct('<HHIiiHbbB'),
    HEARTBEAT: struct.Struct('<HI'),
    CONFIG: struct.Struct('<HHHHHH'),
    ACK: struct.Struct('<HBHB'),
}
_TYPE_OF = {
    WheelCommand: WHEEL_COMMAND,
    Telemetry: TELEMETRY,
    Heartbeat: HEARTBEAT,
    Config: CONFIG,
    Ack: ACK,
}
_CRC = struct.Struct('<H')

#: Encoded size of each payload type [bytes] (type + body + CRC).
SIZE = {t: 1 + s.size + 2 for t, s in _BODY.items()}


def _milli(value: float, name: str, lo: int, hi: int) -> int:
    v = round(value * 1000.0)
    if not lo <= v <= hi:
        raise PayloadError(f'{name}={value} out of range [{lo / 1000}, {hi / 1000}]')
    return v


def encode(msg: Message) -> bytes:
    """Encode one message to its payload bytes (type | body | CRC-16/CCITT-FALSE, LE)."""
    try:
        mtype = _TYPE_OF[type(msg)]
    except KeyError:
        raise UnknownFrameError(f'cannot encode {type(msg).__name__}') from None
    if isinstance(msg, WheelCommand):
        fields = (
            msg.seq & 0xFFFF,
            FLAG_ENABLE if msg.enable else 0,
            _milli(msg.speed_right, 'speed_right', -32767, 32767),
            _milli(msg.speed_left, 'speed_left', -32767, 32767),
        )
    elif isinstance(msg, Telemetry):
        fields = (
            msg.seq & 0xFFFF,
            msg.cmd_seq & 0xFFFF,
            msg.board_time_ms & 0xFFFFFFFF,
            msg.enc_right,
            msg.enc_left,
            msg.supply_mv,
            msg.duty_right,
            msg.duty_left,
            msg.faults,
        )
    elif isinstance(msg, Heartbeat):
        fields = (msg.seq & 0xFFFF, msg.host_time_ms & 0xFFFFFFFF)
    elif isinstance(msg, Config):
        fields = (
            msg.seq & 0xFFFF,
            msg.telemetry_period_ms,
            msg.watchdog_ms,
            _milli(msg.kp, 'kp', 0, 65535),
            _milli(msg.ki, 'ki', 0, 65535),
            _milli(msg.max_speed, 'max_speed', 0, 65535),
        )
    else:
        fields = (msg.seq & 0xFFFF, msg.acked_type, msg.acked_seq & 0xFFFF, msg.status)
    try:
        raw = bytes([mtype]) + _BODY[mtype].pack(*fields)
    except struct.error as exc:
        raise PayloadError(f'{type(msg).__name__}: {exc}') from exc
    return raw + _CRC.pack(crc16_ccitt_false(raw))


def decode(data: bytes) -> Message:
    """Decode payload bytes; raises PayloadError (length, CRC) or UnknownFrameError (type)."""
    if len(data) < 3:
        raise PayloadError(f'payload of {len(data)} bytes is shorter than type + CRC')
    mtype = data[0]
    body = _BODY.get(mtype)
    if body is None:
        raise UnknownFrameError(f'unknown payload type 0x{mtype:02X}')
    if len(data) != SIZE[mtype]:
        raise PayloadError(f'payload type 0x{mtype:02X}: {len(data)} bytes, expected {SIZE[mtype]}')
    (crc,) = _CRC.unpack_from(data, len(data) - 2)
    if crc != crc16_ccitt_false(data[:-2]):
        raise PayloadError(
            f'payload type 0x{mtype:02X}: CRC mismatch (got 0x{crc:04X}, '
            f'computed 0x{crc16_ccitt_false(data[:-2]):04X})'
        )
    f = body.unpack_from(data, 1)
    if mtype == WHEEL_COMMAND:
        return WheelCommand(f[0], bool(f[1] & FLAG_ENABLE), f[2] / 1000.0, f[3] / 1000.0)
    if mtype == TELEMETRY:
        return Telemetry(*f)
    if mtype == HEARTBEAT:
        return Heartbeat(*f)
    if mtype == CONFIG:
        return Config(f[0], f[1], f[2], f[3] / 1000.0, f[4] / 1000.0, f[5] / 1000.0)
    return Ack(*f)
