# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""metrics.json ``hw_link``: the hw node's own diagnostics (mmr_hw.diagnostics, as they go on
/diagnostics: strings) read back into the run's link figures (mmr_bringup.metrics.hw_link)."""

import math

import pytest

from mmr_bringup.metrics import hw_link, hw_link_lines
from mmr_hw.base_link import LinkStats
from mmr_hw.diagnostics import diagnostics, format_value
from mmr_hw.hw_config import resolve
from mmr_hw.hw_core import HostStatus, HwStatus, RobotStatus
from mmr_hw.xbee import DeframerStats

CFG = resolve(
    {
        'robots': ['mmr1', 'mmr2'],
        'params': 'mob_ets',
        'control_rate': 66.0,
        'base_port': '/dev/xbee',
        'mmr1.dynamixel_port': '/dev/dxl1',
        'mmr2.dynamixel_port': '/dev/dxl2',
        'mmr2.base_address': '0x0013A20040000002',
    }
)


def _robot(k: int, rtt50: float, rtt99: float, errors: int) -> RobotStatus:
    return RobotStatus(
        name=CFG.robots[k].name,
        config=CFG.robots[k].values,
        fault='',
        stopped=False,
        watchdog_trips=0,
        rejected_commands=0,
        clamped_commands=0,
        comm_errors=3 * k,
        bus_tx_bytes=0,
        bus_rx_bytes=0,
        servo_errors=(0, 0, 0, 0),
        servo_temperature=(40.0,) * 4,
        servo_voltage=(12.0,) * 4,
        link=LinkStats(payload_tx=4000, payload_rx=6000, telemetry=100 + k),
        deframer=DeframerStats(),
        frame_errors=errors,
        host_boards=2,
        telemetry_age=0.01,
        board_faults=0,
        supply_voltage=12.0,
        speed_setpoint=(0.0, 0.0),
        command_rtt_p50=rtt50,
        command_rtt_p99=rtt99,
        command_rtts=90 + k,
    )


def _on_the_wire(status: HwStatus) -> dict[str, dict[str, str]]:
    """What the run's watcher keeps of /diagnostics: each status's values as strings."""
    return {s.name: {k: format_value(v) for k, v in s.values.items()} for s in diagnostics(status)}


def test_the_link_figures_of_a_hw_run_come_from_the_hw_nodes_diagnostics():
    status = HwStatus(
        time=10.0,
        start_time=0.0,
        robots=(_robot(0, 0.021, 0.0345, 8), _robot(1, 0.019, 0.030, 0)),
        hosts=(HostStatus('/dev/xbee', 115_200, 2, 10_000, 8_000),),
        control_rate=66.0,
        cycles=660,
        overruns=2,
        cycle_times=(0.003, 0.004),
        cycle_time_p99=0.0052,
        fault='',
        fault_robot='',
        object=None,
    )
    link = hw_link(_on_the_wire(status), ['mmr1', 'mmr2'])
    assert link['bus_cycle_time_p99_s'] == pytest.approx(0.0052)
    assert (link['bus_cycles'], link['bus_overruns']) == (660, 2)
    assert link['control_rate_hz'] == pytest.approx(66.0)
    # Both robots' RF payload (20 kB in 10 s) over the 35 kb/s channel.
    assert link['air_utilisation'] == pytest.approx(8 * 20_000 / 10.0 / 35_000, rel=1e-5)
    assert 0.0 < link['air_utilisation_budget'] < 1.0
    m1, m2 = link['robots']['mmr1'], link['robots']['mmr2']
    assert m1['command_rtt_p50_s'] == pytest.approx(0.021)
    assert m1['command_rtt_p99_s'] == pytest.approx(0.0345)
    assert (m1['command_rtts'], m1['telemetry'], m1['frame_errors']) == (90, 100, 8)
    assert (m2['command_rtts'], m2['arm_comm_errors']) == (91, 3)
    lines = hw_link_lines(link)
    assert '5.20 ms of the 15.2 ms period' in lines and '21.0/34.5 ms (90)' in lines, lines


def test_no_diagnostics_no_link_figures():
    assert hw_link({}, ['mmr1']) is None
    assert 'no diagnostics' in hw_link_lines(None)
    # A status without a figure gives NaN / None, not an error.
    link = hw_link({'hw/bus_cycle': {'cycles': 'x'}}, ['mmr1'])
    assert link['bus_cycles'] is None and math.isnan(link['bus_cycle_time_p99_s'])
    assert link['robots']['mmr1']['command_rtts'] is None
