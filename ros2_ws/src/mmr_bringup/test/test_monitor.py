# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The watcher inside ``mmr run`` supervises only: it listens to the low-rate status topics (no
command, wrench or state), tells a stall from the coordinator's scenario time, and reports the
first backend fault."""

import itertools

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from mmr_bringup import monitor as monitor_module
from mmr_bringup.graph import scenario_path
from mmr_bringup.monitor import RunMonitor
from mmr_control.scenario import Scenario
from mmr_msgs.msg import CoordinatorStatus

# The monitor is a node: an rclpy context here.
pytestmark = pytest.mark.system


@pytest.fixture
def monitor(monkeypatch):
    # A fake wall clock that ticks on every reading, so "progress was seen" is a changed value.
    ticks = itertools.count(1)
    monkeypatch.setattr(monitor_module.time, 'monotonic', lambda: float(next(ticks)))
    rclpy.init()
    node = RunMonitor(Scenario.load(scenario_path('ch4_sim')))
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def test_subscribes_to_the_status_topics_only(monitor):
    topics = {s.topic_name for s in monitor.subscriptions}
    assert topics == {'/coordinator/status', '/sim/status', '/diagnostics'}


def _status(phase: str, elapsed: float) -> CoordinatorStatus:
    return CoordinatorStatus(phase=phase, elapsed=elapsed, robots_seen=['mmr1', 'mmr2'])


def test_progress_is_the_scenario_time_advancing_or_a_new_phase(monitor):
    assert monitor.last_progress_wall is None
    monitor._on_coord(_status('waiting', 0.0))
    first = monitor.last_progress_wall
    assert first is not None and monitor.robots_seen == ['mmr1', 'mmr2']
    monitor._on_coord(_status('waiting', 0.0))
    assert monitor.last_progress_wall == first  # nothing moved
    monitor._on_coord(_status('running', 0.0))
    running = monitor.last_progress_wall
    assert running != first  # running starts at t = 0: the phase change counts
    monitor._on_coord(_status('running', 0.0))
    assert monitor.last_progress_wall == running  # a stall: the same scenario time again
    monitor._on_coord(_status('running', 0.1))
    assert monitor.last_progress_wall != running
    assert monitor.phase == 'running' and monitor.elapsed == 0.1


def test_first_backend_error_is_kept(monitor):
    ok = DiagnosticStatus(level=DiagnosticStatus.OK, name='mmr1/base_link', message='ok')
    bad = DiagnosticStatus(level=DiagnosticStatus.ERROR, name='mmr2/arm', message='bus lost')
    later = DiagnosticStatus(level=DiagnosticStatus.ERROR, name='mmr1/arm', message='later')
    monitor._on_diag(DiagnosticArray(status=[ok]))
    assert monitor.backend_error is None
    monitor._on_diag(DiagnosticArray(status=[ok, bad]))
    monitor._on_diag(DiagnosticArray(status=[later]))
    assert monitor.backend_error == 'mmr2/arm: bus lost'
