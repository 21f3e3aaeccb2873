# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The watcher inside ``mmr run``: follows a run over DDS and computes its metrics.

It listens like any other node (it cannot tell sim from hardware either): desired object pose
from ``/object/reference``, actual from ``/object/state``, contact wrenches from
``/mmr<i>/ee_wrench`` (the internal force is computed here from them, by (4.8), independently of
the coordinator), deadline misses from ``/mmr<i>/controller_state``, grasp error and real-time
factor from ``/sim/status``, and the phase from ``/coordinator/status``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from std_srvs.srv import Trigger

from mmr_bringup.metrics import control_chatter, tracking_metrics
from mmr_control.grasp import Grasp
from mmr_control.scenario import Scenario
from mmr_msgs.msg import (
    ControllerState,
    CoordinatorStatus,
    JointEffortCommand,
    ObjectReference,
    ObjectState,
    SimStatus,
)
from mmr_ros import qos

__all__ = ['RunMonitor', 'quat_to_rot']


def quat_to_rot(x: float, y: float, z: float, w: float) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion (x, y, z, w)."""
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _stamp_ns(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def _rpy_to_rot(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


@dataclass
class _Series:
    ref: dict = field(default_factory=dict)  # stamp -> (p (3,), R (3,3), F_int^d)
    state: dict = field(default_factory=dict)  # stamp -> (p, R)
    wrench: dict = field(default_factory=dict)  # stamp -> {robot: (6,)}
    effort: dict = field(default_factory=dict)  # robot -> {stamp: τ (n,)}


class RunMonitor(Node):
    """Subscribes to a run's topics and keeps what the metrics need."""

    def __init__(self, scenario: Scenario, recording: bool = False) -> None:
        super().__init__('mmr_run_monitor')
        self.recording = recording
        self.scenario = scenario
        self.robots = scenario.robot_names
        self.grasp = Grasp(
            [(_rpy_to_rot(*r.grasp[3:]), np.array(r.grasp[:3])) for r in scenario.robots]
        )
        self.series = _Series()
        self.phase = 'waiting'
        self.coordinator_errors: list[str] = []
        self.elapsed = 0.0
        self.robots_seen: list[str] = []
        self.sim_status: SimStatus | None = None
        self.deadline_misses = {r: 0 for r in self.robots}
        self.controller_seen: set[str] = set()
        self._first_sim: tuple[float, float] | None = None  # (sim t, wall t)
        self._last_sim: tuple[float, float] | None = None
        self._ready_since: float | None = None
        #: Wall time (monotonic) of the newest object state, to tell a stalled run [s].
        self.last_state_wall: float | None = None
        self._last_state_ns = -1
        #: First ERROR status a backend reported on /diagnostics, as "name: message".
        self.backend_error: str | None = None
        self._start_client = self.create_client(Trigger, '/coordinator/start')
        self.create_subscription(ObjectReference, '/object/reference', self._on_ref, qos.COMMAND)
        self.create_subscription(ObjectState, '/object/state', self._on_state, qos.STATE)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, qos.STATUS)
        self.create_subscription(SimStatus, '/sim/status', self._on_sim, qos.STATUS)
        self.create_subscription(
            CoordinatorStatus, '/coordinator/status', self._on_coord, qos.STATUS
        )
        for r in self.robots:
            self.create_subscription(
                WrenchStamped, f'/{r}/ee_wrench', lambda m, r=r: self._on_wrench(r, m), qos.STATE
            )
            self.create_subscription(
                JointEffortCommand,
                f'/{r}/effort_command',
                lambda m, r=r: self._on_effort(r, m),
                qos.COMMAND,
            )
            self.create_subscription(
                ControllerState,
                f'/{r}/controller_state',
                lambda m, r=r: self._on_ctrl(r, m),
                qos.CONTROLLER_STATE,
            )

    # -- start ------------------------------------------------------------------------------------
    def graph_ready(self) -> bool:
        """Every robot is up, this watcher is matched with every publisher it listens to, and
        every controller and the backend with the topics they are driven by."""
        if sorted(self.robots_seen) != sorted(self.robots):
            return False
        topics = ['/object/reference', '/object/state']
        for r in self.robots:
            topics += [f'/{r}/ee_wrench', f'/{r}/controller_state', f'/{r}/effort_command']
        if any(self.count_publishers(t) == 0 for t in topics):
            return False
        # The recorder subscribes to what it discovers; it is there when it listens to the
        # object topics beside this watcher (and the coordinator, for the state).
        if self.recording and (
            self.count_subscribers('/object/reference') < 2
            or self.count_subscribers('/object/state') < 3
        ):
            return False
        # Each controller listens to its contact reference and the backend to its commands
        # (beside this watcher): the period-0 reference is published once, and a controller
        # that discovers the coordinator only after it never answers that period (seen on a
        # machine at load 10).
        rec = int(self.recording)
        for r in self.robots:
            if (
                self.count_subscribers(f'/{r}/contact_reference') < 1 + rec
                or self.count_subscribers(f'/{r}/effort_command') < 2 + rec
            ):
                return False
        if self._ready_since is None:
            self._ready_since = time.monotonic()
        # Endpoint matching follows graph discovery closely; leave it a moment.
        return time.monotonic() - self._ready_since > 0.5

    def request_start(self):
        """Call the coordinator's ``~/start``; returns the future of the response."""
        return self._start_client.call_async(Trigger.Request())

    # -- callbacks --------------------------------------------------------------------------------
    def _on_ref(self, m: ObjectReference) -> None:
        p = m.pose.position
        o = m.pose.orientation
        self.series.ref[_stamp_ns(m.header)] = (
            np.array([p.x, p.y, p.z]),
            quat_to_rot(o.x, o.y, o.z, o.w),
            np.array(m.internal_force_desired, dtype=float),
        )

    def _on_diag(self, m: DiagnosticArray) -> None:
        if self.backend_error is None:
            for st in m.status:
                if st.level == DiagnosticStatus.ERROR:
                    self.backend_error = f'{st.name}: {st.message}'
                    break

    def _on_state(self, m: ObjectState) -> None:
        p = m.pose.position
        o = m.pose.orientation
        ns = _stamp_ns(m.header)
        if ns > self._last_state_ns:
            self._last_state_ns = ns
            self.last_state_wall = time.monotonic()
        self.series.state[ns] = (
            np.array([p.x, p.y, p.z]),
            quat_to_rot(o.x, o.y, o.z, o.w),
        )

    def _on_wrench(self, robot: str, m: WrenchStamped) -> None:
        f, t = m.wrench.force, m.wrench.torque
        self.series.wrench.setdefault(_stamp_ns(m.header), {})[robot] = np.array(
            [f.x, f.y, f.z, t.x, t.y, t.z]
        )

    def _on_effort(self, robot: str, m: JointEffortCommand) -> None:
        self.series.effort.setdefault(robot, {})[_stamp_ns(m.header)] = np.array(m.effort)

    def _on_ctrl(self, robot: str, m: ControllerState) -> None:
        self.controller_seen.add(robot)
        self.deadline_misses[robot] = int(m.deadline_misses)

    def _on_coord(self, m: CoordinatorStatus) -> None:
        self.phase = m.phase
        self.elapsed = m.elapsed
        self.robots_seen = list(m.robots_seen)
        if m.errors:
            self.coordinator_errors = list(m.errors)

    def _on_sim(self, m: SimStatus) -> None:
        self.sim_status = m
        now = (m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, time.monotonic())
        if self._first_sim is None:
            self._first_sim = now
        self._last_sim = now

    # -- results ----------------------------------------------------------------------------------
    def real_time_factor(self) -> float:
        """Sim time advanced over wall time, over the whole run [-]."""
        if self._first_sim is None or self._last_sim is None:
            return float('nan')
        dt_sim = self._last_sim[0] - self._first_sim[0]
        dt_wall = self._last_sim[1] - self._first_sim[1]
        return dt_sim / dt_wall if dt_wall > 0 else float('nan')

    def metrics(self, t0_ns: int | None = None, settle: float = 2.0) -> dict:
        """The metrics of the run so far (metrics.json)."""
        stamps = sorted(set(self.series.ref) & set(self.series.state))
        if not stamps:
            raise RuntimeError(
                'no object reference and object state with matching time stamps were received'
            )
        t0 = stamps[0] if t0_ns is None else t0_ns
        t = np.array([(s - t0) * 1e-9 for s in stamps])
        ref = [self.series.ref[s] for s in stamps]
        st = [self.series.state[s] for s in stamps]
        fint_err = []
        for s, r in zip(stamps, ref, strict=True):
            w = self.series.wrench.get(s, {})
            if len(w) == len(self.robots):
                measured = self.grasp.internal_force(np.concatenate([w[n] for n in self.robots]))
                desired = r[2] if r[2].size == measured.size else np.zeros_like(measured)
                fint_err.append(desired - measured)
            else:
                fint_err.append(np.full(6 * (len(self.robots) - 1), np.nan))
        fint = np.array(fint_err)
        ok = ~np.isnan(fint).any(axis=1)
        out = tracking_metrics(
            t,
            np.array([r[0] for r in ref]),
            np.array([x[0] for x in st]),
            np.array([r[1] for r in ref]),
            np.array([x[1] for x in st]),
            settle=settle,
        )
        keep = ok & (t >= settle)
        if np.any(keep):
            # Force rows of each internal wrench pair: the squeeze the robots apply [N].
            forces = (
                fint[keep].reshape(int(keep.sum()), -1, 6)[:, :, :3].reshape(int(keep.sum()), -1)
            )
            out['internal_force_rms_n'] = float(np.sqrt(np.mean(np.sum(forces**2, axis=1))))
        out['control_chatter_nm'] = control_chatter(
            {
                r: (
                    np.array([(k - t0) * 1e-9 for k in e]),
                    np.array([v for v in e.values()]),
                )
                for r, e in self.series.effort.items()
                if e and len({v.size for v in e.values()}) == 1
            },
            settle=settle,
        )
        s = self.sim_status
        out['grasp_error_max_m'] = float(s.grasp_error_max) if s is not None else float('nan')
        sim_misses = int(sum(s.missed_commands)) if s is not None else 0
        out['deadline_misses'] = int(sum(self.deadline_misses.values())) + sim_misses
        out['deadline_misses_controllers'] = dict(self.deadline_misses)
        out['missed_commands_sim'] = sim_misses
        out['real_time_factor'] = self.real_time_factor()
        out['duration_s'] = float(t[-1]) if t.size else 0.0
        out['messages'] = {
            'object_reference': len(self.series.ref),
            'object_state': len(self.series.state),
            'matched': len(stamps),
            'first_s': stamps[0] * 1e-9,
            'last_s': stamps[-1] * 1e-9,
        }
        return out
