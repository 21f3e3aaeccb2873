# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""MX-64T (protocol 1.0) control table subset and unit conversions (pure).

Source: ROBOTIS e-manual, MX-64T/R/AT/AR (protocol 1.0, firmware with torque control mode):
addresses, sizes and units below. Values on the bus are little-endian.

Direction conventions (bit 10): Present Speed, Present Load and Goal Torque use 0–1023 for CCW
and 1024–2047 for CW (magnitude in bits 0–9, bit 10 = CW). Here CCW is the positive servo
direction; a per-joint ``direction`` (±1) maps servo CCW to the joint's positive sense.

Current to torque: MX-64 datasheet at 12 V: stall torque 6.0 N·m, stall current 4.1 A.
Assuming torque proportional to current through the origin (no-load current and friction
neglected), k_t = 6.0 / 4.1 = 1.46 N·m/A at the output shaft. This is an assumption, not a
calibration: it is the parameter ``servo_torque_per_amp`` of the hw node.
"""

import math

# Control table (address, size [bytes]).
MODEL_NUMBER = (0, 2)
ID = (3, 1)
RETURN_DELAY_TIME = (5, 1)
TORQUE_ENABLE = (24, 1)
GOAL_POSITION = (30, 2)
PRESENT_POSITION = (36, 2)
PRESENT_SPEED = (38, 2)
PRESENT_LOAD = (40, 2)
PRESENT_VOLTAGE = (42, 1)
PRESENT_TEMPERATURE = (43, 1)
CURRENT = (68, 2)
TORQUE_CONTROL_MODE_ENABLE = (70, 1)
GOAL_TORQUE = (71, 2)
#: Torque off, in this order, each written 0: (name, (address, size)). Goal Torque 0 first (in
#: torque mode: no torque from here on), then Torque Enable off, and only then the torque
#: control mode off: with Torque Enable still 1, leaving torque mode puts the servo in
#: position mode, which drives to its Goal Position at up to stall torque (the old order,
#: mode off before Torque Enable off, had that window). Torque Enable off once more, in case
#: leaving the mode turned it on again.
TORQUE_OFF = (
    ('Goal Torque', GOAL_TORQUE),
    ('Torque Enable', TORQUE_ENABLE),
    ('Torque Control Mode Enable', TORQUE_CONTROL_MODE_ENABLE),
    ('Torque Enable', TORQUE_ENABLE),
)
CONTROL_TABLE_SIZE = 74

MODEL_NUMBER_MX64 = 310  # MX-64 model number (e-manual)

#: The block the bulk read fetches per servo: Present Position (36) .. Current (68–69).
STATE_BLOCK = (36, 34)

# Status packet error bits (protocol 1.0).
ERR_INPUT_VOLTAGE = 0x01
ERR_ANGLE_LIMIT = 0x02
ERR_OVERHEATING = 0x04
ERR_RANGE = 0x08
ERR_CHECKSUM = 0x10
ERR_OVERLOAD = 0x20
ERR_INSTRUCTION = 0x40
ERROR_BITS = {
    ERR_INPUT_VOLTAGE: 'input_voltage',
    ERR_ANGLE_LIMIT: 'angle_limit',
    ERR_OVERHEATING: 'overheating',
    ERR_RANGE: 'range',
    ERR_CHECKSUM: 'checksum',
    ERR_OVERLOAD: 'overload',
    ERR_INSTRUCTION: 'instruction',
}
#: Errors after which the servo's alarm shutdown turns its torque off (MX-64 default
#: Alarm Shutdown = 0x24: overheating and overload).
SHUTDOWN_ERRORS = ERR_OVERHEATING | ERR_OVERLOAD

TICKS_PER_REV = 4096  # Present/Goal Position [ticks/rev]
SPEED_UNIT_RPM = 0.114  # Present Speed [rpm/unit]
SPEED_UNIT = SPEED_UNIT_RPM * 2.0 * math.pi / 60.0  # [rad/s per unit]
CURRENT_UNIT = 0.0045  # Current (68) and Goal Torque (71) [A/unit]
CURRENT_ZERO = 2048  # Current (68) reading at 0 A
LOAD_UNIT = 0.001  # Present Load [fraction of max torque per unit] (0.1 %)
VOLTAGE_UNIT = 0.1  # Present Voltage [V/unit]
MAGNITUDE_MAX = 1023  # bits 0–9
CW_BIT = 0x400  # bit 10
STALL_TORQUE = 6.0  # [N·m] at 12 V, datasheet
STALL_CURRENT = 4.1  # [A] at 12 V, datasheet
TORQUE_PER_AMP = STALL_TORQUE / STALL_CURRENT  # [N·m/A], see module docstring


def ticks_to_rad(ticks: int, direction: int, zero_rad: float) -> float:
    """Joint angle [rad] from Present Position [ticks]: direction·(ticks·2π/4096 − zero_rad)."""
    return direction * (ticks * 2.0 * math.pi / TICKS_PER_REV - zero_rad)


def rad_to_ticks(q: float, direction: int, zero_rad: float) -> int:
    """Inverse of :func:`ticks_to_rad`, rounded, clamped to 0..4095 [ticks]."""
    t = round((direction * q + zero_rad) * TICKS_PER_REV / (2.0 * math.pi))
    return min(max(t, 0), TICKS_PER_REV - 1)


def signed_from_bit10(value: int) -> int:
    """A bit-10 direction value (0–2047) to a signed magnitude: CCW +, CW − [units]."""
    mag = value & MAGNITUDE_MAX
    return -mag if value & CW_BIT else mag


def bit10_from_signed(units: int) -> int:
    """Signed magnitude (CCW +) to the bit-10 encoding, magnitude clamped to 1023."""
    mag = min(abs(int(units)), MAGNITUDE_MAX)
    return (mag | CW_BIT) if units < 0 else mag


def speed_to_rad_s(value: int, direction: int) -> float:
    """Joint velocity [rad/s] from Present Speed (bit-10 encoded, 0.114 rpm/unit)."""
    return direction * signed_from_bit10(value) * SPEED_UNIT


def current_to_amp(value: int) -> float:
    """Current (68) [A] = 4.5 mA · (value − 2048) (e-manual). Sign: CCW torque positive."""
    return CURRENT_UNIT * (value - CURRENT_ZERO)


def torque_to_goal(tau: float, direction: int, torque_per_amp: float) -> int:
    """Goal Torque (71) encoding for a joint torque [N·m]: current = τ/k_t, 4.5 mA/unit."""
    units = round(direction * tau / torque_per_amp / CURRENT_UNIT)
    return bit10_from_signed(units)


def goal_to_torque(value: int, direction: int, torque_per_amp: float) -> float:
    """Joint torque [N·m] a Goal Torque value asks for (inverse of :func:`torque_to_goal`)."""
    return direction * signed_from_bit10(value) * CURRENT_UNIT * torque_per_amp


def max_torque(torque_per_amp: float) -> float:
    """The largest torque Goal Torque can express [N·m] (1023 · 4.5 mA · k_t)."""
    return MAGNITUDE_MAX * CURRENT_UNIT * torque_per_amp


def error_names(error: int) -> list[str]:
    """Names of the set error bits of a status packet."""
    return [name for bit, name in ERROR_BITS.items() if error & bit]
