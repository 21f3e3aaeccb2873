# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The hw node's diagnostics as plain data (pure: no rclpy, no ROS messages).

:func:`diagnostics` turns two snapshots of :meth:`mmr_hw.hw_core.HardwareCore.status` (this one
and the previous one, for the rates over the window between them) into :class:`Status` records
(level, name, message, hardware id, key/values); the node only copies them into a
``diagnostic_msgs/DiagnosticArray``. Statuses (docs/hw.md §Diagnostics): per robot
``<robot>/base_link``, ``<robot>/arm``, ``<robot>/command``, ``<robot>/ee_wrench``, then
``hw/base_radio``, ``hw/bus_cycle`` and, with the object state on, ``hw/object_state``.
:func:`link_figures` reads the link figures of a run back from their values as they arrive
(strings): ``mmr run``'s ``metrics.json`` ``hw_link``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from mmr_hw import mx64
from mmr_hw import payload as pl
from mmr_hw.budget import BITS_PER_BYTE, RADIO_THROUGHPUT, budget
from mmr_hw.hw_core import HwStatus, RobotStatus

__all__ = [
    'AIR_SHARE_FULL',
    'ERROR',
    'OK',
    'WARN',
    'Status',
    'diagnostics',
    'format_value',
    'link_figures',
    'link_lines',
]

#: Levels, the values of diagnostic_msgs/DiagnosticStatus.
OK, WARN, ERROR = 0, 1, 2
#: Air share above which the radio is treated as full (docs/hw_protocol.md §Budget).
AIR_SHARE_FULL = 0.7


@dataclass(frozen=True)
class Status:
    """One diagnostic status: ``level`` (OK, WARN, ERROR), ``name`` (``<robot>/<part>`` or
    ``hw/<part>``), ``message``, ``hardware_id`` (the part before ``/``) and ``values``
    (key -> value; floats, ints, bools, strings)."""

    level: int
    name: str
    message: str
    values: dict[str, Any] = field(default_factory=dict)

    @property
    def hardware_id(self) -> str:
        return self.name.split('/')[0]


def format_value(v: Any) -> str:
    """A value as the string of a diagnostic key/value: floats with 6 significant digits."""
    return f'{v:.6g}' if isinstance(v, float) else str(v)


def _span(now: float, prev: float) -> float:
    return max(now - prev, 1e-6)


def _robot(r: RobotStatus, p0: RobotStatus | None, t0: float, now: float, ports: dict):
    """This robot's four statuses and its RF payload rate [bit/s]."""
    p = r.config
    span = _span(now, t0)
    ptx0, prx0 = (p0.link.payload_tx, p0.link.payload_rx) if p0 else (0, 0)
    btx0, brx0 = (p0.bus_tx_bytes, p0.bus_rx_bytes) if p0 else (0, 0)
    air_bps = 8.0 * ((r.link.payload_tx - ptx0) + (r.link.payload_rx - prx0)) / span
    bus_bps = (r.bus_tx_bytes - btx0 + r.bus_rx_bytes - brx0) / span
    tx_bps, rx_bps, util = ports[p['base_port']]
    d, faults, fault, age = r.deframer, r.board_faults, r.fault, r.telemetry_age
    fault_names = ', '.join(n for b, n in pl.FAULT_NAMES.items() if faults & b)
    level, msg = OK, 'ok'
    if fault:
        level, msg = ERROR, fault
    elif age > 3.0 / p['base_rate']:
        level, msg = WARN, f'no telemetry for {age:.2f} s'
    elif faults & ~pl.FAULT_WATCHDOG or (faults & pl.FAULT_WATCHDOG and not r.stopped):
        level, msg = WARN, fault_names
    base = Status(
        level,
        f'{r.name}/base_link',
        msg,
        {
            'serial_port': p['base_port'],
            'serial_port_boards': r.host_boards,
            'serial_tx_bytes_per_s': tx_bps,
            'serial_rx_bytes_per_s': rx_bps,
            'serial_utilisation': util,
            'air_bits_per_s': air_bps,
            'air_utilisation_estimate': air_bps / RADIO_THROUGHPUT,
            'frames_tx': r.link.frames_tx,
            'frames_ok': d.frames,
            'frame_errors': r.frame_errors,
            'bad_checksum': d.bad_checksum,
            'truncated': d.truncated,
            'unknown_type': d.unknown_type,
            'bad_length': d.bad_length,
            'payload_errors': r.link.payload_crc_errors,
            'unknown_payloads': r.link.unknown_payloads,
            'foreign_frames': r.link.foreign_frames,
            'discarded_bytes': d.discarded_bytes,
            'telemetry': r.link.telemetry,
            'telemetry_age_s': age,
            'board_faults': fault_names or 'none',
            'supply_voltage_V': r.supply_voltage,
            'speed_setpoint_right_rad_s': r.speed_setpoint[0],
            'speed_setpoint_left_rad_s': r.speed_setpoint[1],
            'command_rtt_p50_ms': 1e3 * r.command_rtt_p50,
            'command_rtt_p99_ms': 1e3 * r.command_rtt_p99,
            'command_rtts': r.command_rtts,
        },
    )
    errs = list(r.servo_errors)
    level, msg = OK, 'ok'
    if fault:
        level, msg = ERROR, fault
    elif any(errs):
        level, msg = WARN, 'servo error bits set'
    kv: dict[str, Any] = {
        'port': p['dynamixel_port'],
        'comm_errors': r.comm_errors,
        'clamped_commands': r.clamped_commands,
        'bus_tx_bytes': r.bus_tx_bytes,
        'bus_rx_bytes': r.bus_rx_bytes,
        'bus_bytes_per_s': bus_bps,
        'bus_utilisation': bus_bps * BITS_PER_BYTE / p['dynamixel_baud'],
    }
    for k, sid in enumerate(p['servo_ids']):
        kv[f'servo_{sid}_error'] = ', '.join(mx64.error_names(errs[k])) or 'none'
        temp, volt = r.servo_temperature, r.servo_voltage
        kv[f'servo_{sid}_temperature_C'] = temp[k] if temp is not None else math.nan
        kv[f'servo_{sid}_voltage_V'] = volt[k] if volt is not None else math.nan
    arm = Status(level, f'{r.name}/arm', msg, kv)
    command = Status(
        ERROR if fault else (WARN if r.stopped else OK),
        f'{r.name}/command',
        fault or ('stopped: no fresh command' if r.stopped else 'commands fresh'),
        {
            'watchdog_timeout_s': p['watchdog_timeout'],
            'watchdog_trips': r.watchdog_trips,
            'rejected_commands': r.rejected_commands,
            'stopped': r.stopped,
            'fault': fault or 'none',
        },
    )
    wrench = Status(
        WARN,
        f'{r.name}/ee_wrench',
        'not measured: zeros published (no force observer yet)',
        {'measured': False},
    )
    return [base, arm, command, wrench], air_bps


def diagnostics(status: HwStatus, previous: HwStatus | None = None) -> list[Status]:
    """Every diagnostic status of the node from a core snapshot (module docstring).

    Parameters
    ----------
    status : HwStatus
        ``HardwareCore.status(now)``.
    previous : HwStatus, optional
        The previous snapshot: rates [B/s, bit/s, cycles/s] are over the window between the
        two; None: since the core's ``start_time`` (counters from zero).

    Returns
    -------
    list of Status
        Per robot (in the core's order) base_link, arm, command, ee_wrench; then hw/base_radio,
        hw/bus_cycle and, when the core has one, hw/object_state.
    """
    now = status.time
    t0 = previous.time if previous is not None else status.start_time
    span = _span(now, t0)
    prev_hosts = {h.port: h for h in previous.hosts} if previous is not None else {}
    ports = {}
    for h in status.hosts:
        h0 = prev_hosts.get(h.port)
        tx = (h.bytes_tx - (h0.bytes_tx if h0 else 0)) / span
        rx = (h.bytes_rx - (h0.bytes_rx if h0 else 0)) / span
        ports[h.port] = (tx, rx, max(tx, rx) / (h.baud / BITS_PER_BYTE))
    prev_robots = {r.name: r for r in previous.robots} if previous is not None else {}
    out: list[Status] = []
    air = 0.0
    for r in status.robots:
        sts, bps = _robot(r, prev_robots.get(r.name), t0, now, ports)
        out += sts
        air += bps
    rate = max(r.config['base_rate'] for r in status.robots)
    plan = budget(len(status.robots), rate)
    share = air / RADIO_THROUGHPUT
    serial = max(v[2] for v in ports.values())
    level, msg = OK, 'ok'
    if status.fault:
        level, msg = ERROR, f'{status.fault_robot}: {status.fault}'
    elif share > AIR_SHARE_FULL or serial > 1.0:
        level, msg = WARN, 'radio link over budget'
    out.append(
        Status(
            level,
            'hw/base_radio',
            msg,
            {
                'robots': len(status.robots),
                'host_radios': len(status.hosts),
                'base_rate_Hz': rate,
                'air_bits_per_s': air,
                'air_utilisation_estimate': share,
                'air_utilisation_budget': plan.air_share,
                'air_utilisation_full': AIR_SHARE_FULL,
                'serial_utilisation_max': serial,
                'serial_utilisation_budget': plan.serial_share,
                'serial_utilisation_budget_escaped_worst': plan.serial_share_escaped_worst,
            },
        )
    )
    times = status.cycle_times
    n0 = previous.cycles if previous is not None else 0
    out.append(
        Status(
            ERROR if status.fault else OK,
            'hw/bus_cycle',
            status.fault or 'ok',
            {
                'control_rate_Hz': status.control_rate,
                'cycles_per_s': (status.cycles - n0) / span,
                'cycles': status.cycles,
                'cycle_time_mean_ms': 1e3 * sum(times) / len(times) if times else math.nan,
                'cycle_time_max_ms': 1e3 * max(times) if times else math.nan,
                'cycle_time_p99_run_ms': 1e3 * status.cycle_time_p99,
                'overruns': status.overruns,
            },
        )
    )
    obj = status.object
    if obj is not None:
        kv: dict[str, Any] = {
            'source': f'{obj.source} forward kinematics',
            'grasp': str(list(obj.grasp)),
        }
        for name, gap in obj.disagreement.items():
            kv[f'{name}_position_disagreement_m'] = gap
        out.append(
            Status(
                OK,
                'hw/object_state',
                'robot 1 forward kinematics; disagreement = odometry/calibration drift',
                kv,
            )
        )
    return out


# -- reading them back: the link figures of a run -------------------------------------------
def _num(values: Mapping[str, str], key: str) -> float:
    try:
        return float(values[key])
    except (KeyError, ValueError):
        return math.nan


def _count(values: Mapping[str, str], key: str) -> int | None:
    v = _num(values, key)
    return int(v) if math.isfinite(v) else None


def link_figures(values: Mapping[str, Mapping[str, str]], robots) -> dict[str, Any] | None:
    """The link figures of a hw run (``metrics.json`` ``hw_link``) from the last values of this
    module's statuses as they arrive on ``/diagnostics`` (strings, by status name: what
    ``mmr run``'s watcher keeps); None without them.

    The bus cycle's p99 and each robot's command round trip are over the whole run (the node
    keeps them since its start); the air share is that of the last diagnostics window, with its
    budget (docs/hw_protocol.md). Times in seconds."""
    cyc, radio = values.get('hw/bus_cycle'), values.get('hw/base_radio')
    if cyc is None:
        return None
    out: dict[str, Any] = {
        'control_rate_hz': _num(cyc, 'control_rate_Hz'),
        'bus_cycles': _count(cyc, 'cycles'),
        'bus_cycle_time_p99_s': 1e-3 * _num(cyc, 'cycle_time_p99_run_ms'),
        'bus_overruns': _count(cyc, 'overruns'),
        'air_utilisation': _num(radio or {}, 'air_utilisation_estimate'),
        'air_utilisation_budget': _num(radio or {}, 'air_utilisation_budget'),
        'robots': {},
    }
    for r in robots:
        base = values.get(f'{r}/base_link', {})
        arm = values.get(f'{r}/arm', {})
        out['robots'][r] = {
            'command_rtt_p50_s': 1e-3 * _num(base, 'command_rtt_p50_ms'),
            'command_rtt_p99_s': 1e-3 * _num(base, 'command_rtt_p99_ms'),
            'command_rtts': _count(base, 'command_rtts'),
            'telemetry': _count(base, 'telemetry'),
            'frame_errors': _count(base, 'frame_errors'),
            'arm_comm_errors': _count(arm, 'comm_errors'),
        }
    return out


def link_lines(link: Mapping[str, Any] | None) -> str:
    """``hw_link`` for the end of ``mmr run``."""
    if not link:
        return '  hw link: no diagnostics from the hw node'
    period = 1.0 / link['control_rate_hz'] if link['control_rate_hz'] else math.nan
    out = [
        f'  hw bus cycle p99        {link["bus_cycle_time_p99_s"] * 1e3:.2f} ms of the '
        f'{period * 1e3:.1f} ms period, {link["bus_overruns"]} overruns in '
        f'{link["bus_cycles"]} cycles',
        f'  hw radio air share      {link["air_utilisation"] * 100:.1f} % (budget '
        f'{link["air_utilisation_budget"] * 100:.1f} %; the last window)',
    ]
    for r, v in link['robots'].items():
        out.append(
            f'  hw {r:<20} command round trip p50/p99 {v["command_rtt_p50_s"] * 1e3:.1f}/'
            f'{v["command_rtt_p99_s"] * 1e3:.1f} ms ({v["command_rtts"]}), frame errors '
            f'{v["frame_errors"]}, arm comm errors {v["arm_comm_errors"]}'
        )
    return '\n'.join(out)
