# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The watcher inside ``mmr run``: supervision of a run over its low-rate status topics.

It follows the phase, the scenario time, the robots heard from and the errors on
``/coordinator/status``, the sim's progress and real-time factor on ``/sim/status``, and backend
faults on ``/diagnostics`` (the hw node's statuses), all at about 10 Hz; it tells when the graph
is ready and starts the trajectory (``/coordinator/start``). It subscribes to no high-rate topic
(commands, wrenches, object states): the metrics come from the bag once the graph has stopped
(:func:`mmr_bringup.report_data.run_metrics`).

A formation run (thesis Ch. 3) has no coordinator: the virtual leader plays its part, with the
same status message on ``/leader/status`` (phase, its time since the start, ``finished`` after
the scenario's duration) and ``/leader/start``; the followers are the robots, seen once their
commands have a publisher.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.node import Node
from std_srvs.srv import Trigger

from mmr_control.formation_config import FormationScenario
from mmr_control.scenario import Scenario
from mmr_msgs.msg import CoordinatorStatus, SimStatus
from mmr_ros import qos

__all__ = ['RECORDER_NODE', 'RunMonitor']

#: Node name of the recorder (mmr_bringup.graph.node_specs); the bag holds the metrics.
RECORDER_NODE = 'recorder'


class RunMonitor(Node):
    """Subscribes to a run's status topics and keeps what supervising the run needs."""

    def __init__(self, scenario: Scenario | FormationScenario) -> None:
        super().__init__('mmr_run_monitor')
        self.scenario = scenario
        self.formation = isinstance(scenario, FormationScenario)
        self.robots = tuple(scenario.follower_names if self.formation else scenario.robot_names)
        #: The node that plays the coordinator's part: its status topic and start service.
        self.head = '/leader' if self.formation else '/coordinator'
        self.phase = 'waiting'
        self.coordinator_errors: list[str] = []
        #: Scenario time since the start of the trajectory, from /coordinator/status [s].
        self.elapsed = 0.0
        self.robots_seen: list[str] = []
        self.sim_status: SimStatus | None = None
        self._ready_since: float | None = None
        #: Wall time (monotonic) at which the coordinator's scenario time last advanced or its
        #: phase changed, to tell a stalled run [s]; None before the first status.
        self.last_progress_wall: float | None = None
        self._last_elapsed = float('-inf')
        #: First ERROR status a backend reported on /diagnostics, as "name: message".
        self.backend_error: str | None = None
        #: The last values of each /diagnostics status, by its name (the hw node's link figures:
        #: :func:`mmr_hw.diagnostics.link_figures`).
        self.diagnostics: dict[str, dict[str, str]] = {}
        self._start_client = self.create_client(Trigger, f'{self.head}/start')
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, qos.STATUS)
        self.create_subscription(SimStatus, '/sim/status', self._on_sim, qos.STATUS)
        self.create_subscription(
            CoordinatorStatus, f'{self.head}/status', self._on_coord, qos.STATUS
        )

    # -- start ------------------------------------------------------------------------------------
    def _recorded(self, topic: str) -> bool:
        return any(
            i.node_name == RECORDER_NODE for i in self.get_subscriptions_info_by_topic(topic)
        )

    def graph_ready(self) -> bool:
        """Every robot is up, the recorder listens to every topic the metrics are computed from
        (:func:`mmr_bringup.report_data.metric_topics`), and every controller and the backend
        to the topics they are driven by."""
        from mmr_bringup.report_data import metric_topics

        if self.formation:
            return self._formation_ready()
        if sorted(self.robots_seen) != sorted(self.robots):
            return False
        # /sim/status has no publisher on the hw backend; every other metrics topic must.
        metrics = [t for t in metric_topics(self.robots) if t != '/sim/status']
        if any(self.count_publishers(t) == 0 for t in metrics):
            return False
        # The recorder subscribes to what it discovers: the run starts once it listens to every
        # metrics topic (and to /sim/status where that has a publisher).
        if not all(self._recorded(t) for t in metrics + self._published('/sim/status')):
            return False
        # Each controller listens to its contact reference and the backend to its commands:
        # the period-0 reference is published once, and a controller that discovers the
        # coordinator only after it never answers that period (seen on a machine at load 10).
        for r in self.robots:
            if not (
                self._listened(f'/{r}/contact_reference') and self._listened(f'/{r}/effort_command')
            ):
                return False
        return self._settled()

    def _formation_ready(self) -> bool:
        """Formation: every follower commands its robot and hears the leader, the sim hears
        the commands, and the recorder listens to every topic the metrics are computed from
        (:func:`mmr_bringup.formation_report.formation_metric_topics`)."""
        from mmr_bringup.formation_report import formation_metric_topics

        self.robots_seen = [
            r for r in self.robots if self.count_publishers(f'/{r}/effort_command') > 0
        ]
        if self.count_publishers('/leader/odom') == 0 or len(self.robots_seen) < len(self.robots):
            return False
        metrics = formation_metric_topics(self.robots)
        driven = ['/leader/status', *(f'/{r}/joint_states' for r in self.robots)]
        if any(self.count_publishers(t) == 0 for t in metrics + driven):
            return False
        if not all(self._recorded(t) for t in metrics):
            return False
        # Every follower hears the leader; the sim hears each follower's commands.
        leader = self.get_subscriptions_info_by_topic('/leader/odom')
        if sum(i.node_name != RECORDER_NODE for i in leader) < len(self.robots):
            return False
        if not all(self._listened(f'/{r}/effort_command') for r in self.robots):
            return False
        return self._settled()

    def _published(self, topic: str) -> list[str]:
        return [topic] if self.count_publishers(topic) else []

    def _listened(self, topic: str) -> bool:
        """Whether a node other than the recorder subscribes to ``topic``."""
        return any(
            i.node_name != RECORDER_NODE for i in self.get_subscriptions_info_by_topic(topic)
        )

    def _settled(self) -> bool:
        # Endpoint matching follows graph discovery closely; leave it a moment.
        if self._ready_since is None:
            self._ready_since = time.monotonic()
        return time.monotonic() - self._ready_since > 0.5

    def request_start(self):
        """Call the coordinator's (formation: the leader's) ``~/start``; returns the future of
        the response."""
        return self._start_client.call_async(Trigger.Request())

    # -- callbacks --------------------------------------------------------------------------------
    def _on_diag(self, m: DiagnosticArray) -> None:
        for st in m.status:
            self.diagnostics[st.name] = {kv.key: kv.value for kv in st.values}
        if self.backend_error is None:
            for st in m.status:
                if st.level == DiagnosticStatus.ERROR:
                    self.backend_error = f'{st.name}: {st.message}'
                    break

    def _on_coord(self, m: CoordinatorStatus) -> None:
        # Progress: the scenario time advanced, or the phase changed (running starts at 0).
        if m.elapsed > self._last_elapsed or m.phase != self.phase:
            self.last_progress_wall = time.monotonic()
        self._last_elapsed = max(self._last_elapsed, m.elapsed)
        self.phase = m.phase
        self.elapsed = m.elapsed
        if not self.formation:  # the leader does not hear the followers
            self.robots_seen = list(m.robots_seen)
        if m.errors:
            self.coordinator_errors = list(m.errors)

    def _on_sim(self, m: SimStatus) -> None:
        self.sim_status = m
