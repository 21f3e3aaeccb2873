# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The hw node's diagnostics (mmr_hw.diagnostics) on plain data: core snapshots written by hand,
no devices, no rclpy."""

import dataclasses
import math

import pytest

from mmr_hw import mx64
from mmr_hw import payload as pl
from mmr_hw.base_link import LinkStats
from mmr_hw.budget import RADIO_THROUGHPUT, budget
from mmr_hw.diagnostics import (
    ERROR,
    OK,
    WARN,
    diagnostics,
    format_value,
    link_figures,
    link_lines,
)
from mmr_hw.hw_config import resolve
from mmr_hw.hw_core import HostStatus, HwStatus, ObjectStatus, RobotStatus
from mmr_hw.xbee import DeframerStats

CFG = resolve(
    {
        'robots': ['mmr1', 'mmr2'],
        'params': 'mob_ets',
        'control_rate': 200.0,
        'base_port': '/dev/xbee',
        'mmr1.dynamixel_port': '/dev/dxl1',
        'mmr2.dynamixel_port': '/dev/dxl2',
        'mmr2.base_address': '0x0013A20040000002',
    }
)


def robot(k: int, **changes) -> RobotStatus:
    r = RobotStatus(
        name=CFG.robots[k].name,
        config=CFG.robots[k].values,
        fault='',
        stopped=False,
        watchdog_trips=0,
        rejected_commands=0,
        clamped_commands=0,
        comm_errors=0,
        bus_tx_bytes=0,
        bus_rx_bytes=0,
        servo_errors=(0, 0, 0, 0),
        servo_temperature=(40.0,) * 4,
        servo_voltage=(12.0,) * 4,
        link=LinkStats(),
        deframer=DeframerStats(),
        frame_errors=0,
        host_boards=2,
        telemetry_age=0.01,
        board_faults=0,
        supply_voltage=12.0,
        speed_setpoint=(0.0, 0.0),
        command_rtt_p50=0.02,
        command_rtt_p99=0.035,
        command_rtts=10,
    )
    return dataclasses.replace(r, **changes)


def snapshot(t: float, robots, tx: int = 0, rx: int = 0, **changes) -> HwStatus:
    s = HwStatus(
        time=t,
        start_time=0.0,
        robots=tuple(robots),
        hosts=(HostStatus('/dev/xbee', 115_200, 2, tx, rx),),
        control_rate=200.0,
        cycles=0,
        overruns=0,
        cycle_times=(),
        cycle_time_p99=0.005,
        fault='',
        fault_robot='',
        object=None,
    )
    return dataclasses.replace(s, **changes)


def by_name(statuses) -> dict:
    return {s.name: s for s in statuses}


def test_every_status_in_order_and_all_ok():
    out = diagnostics(snapshot(1.0, [robot(0), robot(1)]))
    assert [s.name for s in out] == [
        'mmr1/base_link',
        'mmr1/arm',
        'mmr1/command',
        'mmr1/ee_wrench',
        'mmr2/base_link',
        'mmr2/arm',
        'mmr2/command',
        'mmr2/ee_wrench',
        'hw/base_radio',
        'hw/bus_cycle',
    ]
    assert [s.level for s in out if not s.name.endswith('ee_wrench')] == [OK] * 8
    wrench = by_name(out)['mmr1/ee_wrench']  # never measured: always flagged
    assert wrench.level == WARN and wrench.values == {'measured': False}
    assert out[0].hardware_id == 'mmr1' and out[-1].hardware_id == 'hw'


def test_rates_over_the_window_between_two_snapshots():
    a = snapshot(10.0, [robot(0), robot(1)], tx=1000, rx=0, cycles=100)
    link = LinkStats(payload_tx=400, payload_rx=600)  # +1000 B of RF payload in 2 s
    b = snapshot(
        12.0,
        [robot(0, link=link, bus_tx_bytes=3000, bus_rx_bytes=1000), robot(1)],
        tx=1000 + 2304,  # 1152 B/s host -> radio
        rx=576,
        cycles=500,
        cycle_times=(0.002, 0.004),
        overruns=3,
    )
    d = by_name(diagnostics(b, a))
    base = d['mmr1/base_link'].values
    assert base['air_bits_per_s'] == pytest.approx(8 * 1000 / 2.0)
    assert base['air_utilisation_estimate'] == pytest.approx(4000 / RADIO_THROUGHPUT)
    assert base['serial_tx_bytes_per_s'] == pytest.approx(1152.0)
    # 115200 baud, 10 bits per byte: 11 520 B/s; the worse direction counts.
    assert base['serial_utilisation'] == pytest.approx(1152.0 / 11520.0)
    arm = d['mmr1/arm'].values
    assert arm['bus_bytes_per_s'] == pytest.approx(2000.0)
    assert arm['bus_utilisation'] == pytest.approx(2000.0 * 10 / 1_000_000)
    radio = d['hw/base_radio'].values
    assert radio['air_bits_per_s'] == pytest.approx(4000.0)  # mmr2 sent nothing
    assert radio['air_utilisation_budget'] == pytest.approx(budget(2, 20.0).air_share)
    cyc = d['hw/bus_cycle'].values
    assert cyc['cycles_per_s'] == pytest.approx(200.0)
    assert cyc['cycle_time_mean_ms'] == pytest.approx(3.0)
    assert cyc['cycle_time_max_ms'] == pytest.approx(4.0) and cyc['overruns'] == 3
    assert cyc['cycle_time_p99_run_ms'] == pytest.approx(5.0)  # since configure, not the window
    assert base['command_rtt_p50_ms'] == pytest.approx(20.0)
    assert base['command_rtt_p99_ms'] == pytest.approx(35.0) and base['command_rtts'] == 10
    # Without a previous snapshot: since start_time, from zero.
    first = by_name(diagnostics(b))['hw/bus_cycle'].values
    assert first['cycles_per_s'] == pytest.approx(500 / 12.0)
    assert math.isnan(by_name(diagnostics(a))['hw/bus_cycle'].values['cycle_time_mean_ms'])


def _on_the_wire(status: HwStatus) -> dict[str, dict[str, str]]:
    """What ``mmr run``'s watcher keeps of /diagnostics: each status's values as strings."""
    return {s.name: {k: format_value(v) for k, v in s.values.items()} for s in diagnostics(status)}


def test_the_link_figures_of_a_run_read_back_from_the_statuses_on_the_wire():
    status = snapshot(
        10.0,
        [
            robot(0, link=LinkStats(payload_tx=4000, payload_rx=6000, telemetry=100)),
            robot(1, command_rtt_p50=0.019, comm_errors=3, frame_errors=8),
        ],
        control_rate=66.0,
        cycles=660,
        overruns=2,
        cycle_time_p99=0.0052,
    )
    link = link_figures(_on_the_wire(status), ['mmr1', 'mmr2'])
    assert link['bus_cycle_time_p99_s'] == pytest.approx(0.0052)
    assert (link['bus_cycles'], link['bus_overruns']) == (660, 2)
    assert link['control_rate_hz'] == pytest.approx(66.0)
    # mmr1's RF payload (10 kB in 10 s) over the 35 kb/s channel, and the budget of 2 robots.
    assert link['air_utilisation'] == pytest.approx(8 * 10_000 / 10.0 / RADIO_THROUGHPUT, rel=1e-5)
    assert link['air_utilisation_budget'] == pytest.approx(budget(2, 20.0).air_share, rel=1e-5)
    m1, m2 = link['robots']['mmr1'], link['robots']['mmr2']
    assert m1['command_rtt_p50_s'] == pytest.approx(0.020)
    assert m1['command_rtt_p99_s'] == pytest.approx(0.035)
    assert (m1['command_rtts'], m1['telemetry'], m1['frame_errors']) == (10, 100, 0)
    assert m2['command_rtt_p50_s'] == pytest.approx(0.019)
    assert (m2['frame_errors'], m2['arm_comm_errors']) == (8, 3)
    lines = link_lines(link)
    assert '5.20 ms of the 15.2 ms period' in lines and '20.0/35.0 ms (10)' in lines, lines


def test_no_statuses_no_link_figures():
    assert link_figures({}, ['mmr1']) is None
    assert 'no diagnostics' in link_lines(None)
    # A status without a figure gives NaN / None, not an error.
    link = link_figures({'hw/bus_cycle': {'cycles': 'x'}}, ['mmr1'])
    assert link['bus_cycles'] is None and math.isnan(link['bus_cycle_time_p99_s'])
    assert link['robots']['mmr1']['command_rtts'] is None


def test_team_fault_is_an_error_everywhere():
    why = 'ServoShutdown: servo 3 (joint_3): overload'
    out = by_name(
        diagnostics(
            snapshot(
                1.0,
                [
                    robot(0, fault=f'team stop: mmr2: {why}', stopped=True),
                    robot(1, fault=why, servo_errors=(0, 0, mx64.ERR_OVERLOAD, 0)),
                ],
                fault=why,
                fault_robot='mmr2',
            )
        )
    )
    for name in ('base_link', 'arm', 'command'):
        assert out[f'mmr2/{name}'].level == ERROR and out[f'mmr2/{name}'].message == why
        assert out[f'mmr1/{name}'].message == f'team stop: mmr2: {why}'
    assert out['mmr2/arm'].values['servo_3_error'] == 'overload'
    assert out['mmr2/command'].values['fault'] == why
    assert out['hw/base_radio'].level == ERROR and out['hw/base_radio'].message == f'mmr2: {why}'
    assert out['hw/bus_cycle'].level == ERROR


@pytest.mark.parametrize(
    ('changes', 'part', 'level', 'message'),
    [
        ({'telemetry_age': 0.2}, 'base_link', WARN, 'no telemetry for 0.20 s'),  # > 3 / 20 Hz
        ({'telemetry_age': 0.1}, 'base_link', OK, 'ok'),
        ({'board_faults': pl.FAULT_UNDERVOLTAGE}, 'base_link', WARN, 'undervoltage'),
        # The board's own watchdog fault is expected while the host holds the robot stopped.
        ({'board_faults': pl.FAULT_WATCHDOG, 'stopped': True}, 'base_link', OK, 'ok'),
        ({'board_faults': pl.FAULT_WATCHDOG}, 'base_link', WARN, 'board_watchdog'),
        ({'servo_errors': (0, mx64.ERR_INPUT_VOLTAGE, 0, 0)}, 'arm', WARN, 'servo error bits set'),
        ({'stopped': True}, 'command', WARN, 'stopped: no fresh command'),
        ({}, 'command', OK, 'commands fresh'),
    ],
)
def test_levels_and_messages(changes, part, level, message):
    s = by_name(diagnostics(snapshot(1.0, [robot(0, **changes), robot(1)])))[f'mmr1/{part}']
    assert (s.level, s.message) == (level, message)


def test_values_before_the_first_reads_and_the_object_state():
    r = robot(0, servo_temperature=None, servo_voltage=None, supply_voltage=math.nan)
    obj = ObjectStatus('mmr1', (0.0, -0.3, 0.0, 0.0, 0.0, 1.5), {'mmr2': 0.012})
    out = by_name(diagnostics(snapshot(1.0, [r, robot(1)], object=obj)))
    arm = out['mmr1/arm'].values
    assert math.isnan(arm['servo_1_temperature_C']) and arm['servo_4_error'] == 'none'
    assert out['mmr1/base_link'].values['board_faults'] == 'none'
    o = out['hw/object_state']
    assert o.values['source'] == 'mmr1 forward kinematics'
    assert o.values['mmr2_position_disagreement_m'] == 0.012
    assert o.values['grasp'] == '[0.0, -0.3, 0.0, 0.0, 0.0, 1.5]'


def test_radio_over_budget_warns():
    link = LinkStats(payload_tx=4000, payload_rx=0)  # 32 kbit/s over 1 s: > 70 % of 35 kbit/s
    out = by_name(diagnostics(snapshot(1.0, [robot(0, link=link), robot(1)])))
    assert out['hw/base_radio'].level == WARN
    assert out['hw/base_radio'].message == 'radio link over budget'


def test_format_value():
    assert format_value(1 / 3) == '0.333333' and format_value(7) == '7'
    assert format_value(True) == 'True' and format_value(math.inf) == 'inf'
