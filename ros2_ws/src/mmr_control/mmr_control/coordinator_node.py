# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Node ``coordinator``: owns the object — trajectory, object-level VDC, contact references.

Loads the scenario, waits until every robot is up (its controller subscribes to its contact
reference and the backend publishes its state), then runs the trajectory: every control
period, from ``/object/state`` and the robots' contact wrenches (``/mmr<i>/ee_wrench``, or with the
scenario's ``wrench_source: observer`` the controllers' ``/mmr<i>/ee_wrench_estimate``,
docs/observer.md), the object level of the law
(from :data:`mmr_control.laws.REGISTRY`; for ``vdc``
:class:`mmr_control.object_control.ObjectController`) gives each robot its required contact
twist and wrench, published on ``/mmr<i>/contact_reference``; the desired object motion and the
internal-force reference go on ``/object/reference``.

Phases on ``/coordinator/status``: ``waiting`` (for the robots) → ``running`` → ``finished``
(the scenario's duration has elapsed; the final pose is held) or ``stopped`` (the ``~/stop``
service: the desired pose freezes where it is). ``~/start`` starts a run that was started with
``auto_start: false``. Triggering as the controller's (``lockstep`` on matching stamps, or a
``timer``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import rclpy
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from std_srvs.srv import Trigger

from mmr_control.grasp import Grasp
from mmr_control.inbox import PeriodInbox
from mmr_control.laws import make_object_policy
from mmr_control.object_control import internal_force_reference, nominal_object_params
from mmr_control.scenario import Scenario, ScenarioError
from mmr_msgs.msg import ContactReference, CoordinatorStatus, ObjectReference, ObjectState
from mmr_ros import qos
from mmr_ros.conversions import (
    array_to_accel,
    array_to_twist,
    array_to_wrench,
    pose_to_se3,
    se3_to_pose,
    set_stamp_ns,
    stamp_ns,
    twist_to_array,
    wrench_to_array,
)
from mmr_ros.node_main import spin_node

TRIGGERS = ('lockstep', 'timer')


def _rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    return pin.rpy.rpyToMatrix(roll, pitch, yaw)


class CoordinatorNode(Node):
    """The object level of the coordinated law (module docstring)."""

    def __init__(self) -> None:
        super().__init__('coordinator')
        for name, default, desc in (
            ('scenario_file', '', 'scenario YAML the graph runs'),
            ('trigger', 'lockstep', f'when the object level runs: {" | ".join(TRIGGERS)}'),
            ('auto_start', True, 'start the trajectory as soon as every robot is up'),
            ('status_period', 0.1, 'wall time between /coordinator/status messages [s]'),
        ):
            self.declare_parameter(name, default, ParameterDescriptor(description=desc))
        path = self.get_parameter('scenario_file').value
        if not path:
            raise ValueError('parameter scenario_file: required (the scenario YAML to run)')
        try:
            sc = Scenario.load(path)
        except ScenarioError as e:
            raise ValueError(f'parameter scenario_file: {e}') from None
        self.scenario = sc
        self.trigger = self.get_parameter('trigger').value
        if self.trigger not in TRIGGERS:
            raise ValueError(f'parameter trigger: {self.trigger!r} is not one of {TRIGGERS}')
        status_period = self.get_parameter('status_period').value
        if not status_period > 0.0:
            raise ValueError(f'parameter status_period: {status_period} must be positive')
        self.period = sc.control_period
        self.period_ns = int(round(self.period * 1e9))
        self.robots = sc.robot_names
        placements = [pin.SE3(_rpy(*r.grasp[3:]), np.array(r.grasp[:3])) for r in sc.robots]
        grasp = Grasp([(p.rotation, p.translation) for p in placements])
        # F_int^d is the published reference even when the law does not control it
        # (internal_force.enabled: false, Fig. 5.13a).
        self.F_int_d = internal_force_reference(grasp, sc.internal_force.get('lambda_d'))
        # The law's object level from the registry (docs/laws.md).
        self.core = make_object_policy(
            sc.law,
            placements,
            nominal_object_params(sc.params),
            sc.gains,
            self.F_int_d,
            internal_force_control=sc.internal_force.get('enabled', True),
        )
        self.trajectory = sc.trajectory()
        self.phase = 'waiting'
        self.errors: list[str] = []
        self.t_start_ns: int | None = None
        self._frozen_t: float | None = None
        self._auto = bool(self.get_parameter('auto_start').value)
        self._started = self._auto
        self._inbox = PeriodInbox(['state', *(('wrench', r) for r in self.robots)], self.period_ns)
        self._last_elapsed = 0.0
        self._pub_obj = self.create_publisher(ObjectReference, '/object/reference', qos.COMMAND)
        self._pub_ref = {
            r: self.create_publisher(ContactReference, f'/{r}/contact_reference', qos.COMMAND)
            for r in self.robots
        }
        self._pub_status = self.create_publisher(
            CoordinatorStatus, '/coordinator/status', qos.STATUS
        )
        self.create_subscription(ObjectState, '/object/state', self._on_state, qos.STATE)
        # The contact wrenches: measured by the backend, or the controllers' force observers.
        wrench_topic = 'ee_wrench_estimate' if sc.wrench_source == 'observer' else 'ee_wrench'
        for r in self.robots:
            self.create_subscription(
                WrenchStamped,
                f'/{r}/{wrench_topic}',
                lambda m, r=r: self._on_wrench(r, m),
                qos.STATE,
            )
        self.create_service(Trigger, '~/start', self._srv_start)
        self.create_service(Trigger, '~/stop', self._srv_stop)
        if self.trigger == 'timer':
            self.create_timer(self.period, self._on_timer)
        self._status_timer = self.create_timer(
            status_period, self._publish_status, clock=rclpy.clock.Clock()
        )
        self.get_logger().info(
            f'scenario {sc.name}: {len(self.robots)} robots, law {sc.law}, '
            f'{sc.duration:g} s, trigger {self.trigger}, contact wrenches from /<robot>/'
            f'{wrench_topic}'
        )

    # -- robots up? -------------------------------------------------------------------------------
    def robots_seen(self) -> list[str]:
        """Robots whose controller listens and whose backend publishes."""
        return [
            r
            for r in self.robots
            if self.count_subscribers(f'/{r}/contact_reference') > 0
            and self.count_publishers(f'/{r}/joint_states') > 0
        ]

    # -- services ---------------------------------------------------------------------------------
    def _srv_start(self, _req, res):
        if self.phase in ('finished', 'error'):
            res.success, res.message = False, f'cannot start: phase is {self.phase}'
        elif self.phase == 'stopped':
            res.success, res.message = False, 'stopped runs do not resume; start a new run'
        else:
            self._started = True
            res.success, res.message = True, 'starting'
        return res

    def _srv_stop(self, _req, res):
        if self.phase == 'running':
            self.phase = 'stopped'
            self._frozen_t = self._last_elapsed
            res.success, res.message = True, f'stopped at t = {self._frozen_t:.3f} s'
        else:
            res.success, res.message = False, f'not running (phase {self.phase})'
        return res

    # -- inputs -----------------------------------------------------------------------------------
    def _on_state(self, m: ObjectState) -> None:
        self._take('state', m)

    def _on_wrench(self, robot: str, m: WrenchStamped) -> None:
        self._take(('wrench', robot), m)

    def _take(self, name, m) -> None:
        self._inbox.take(name, stamp_ns(m.header), m, self.trigger == 'lockstep', self._act)

    def _on_timer(self) -> None:
        self._inbox.tick('state', lambda m: stamp_ns(m.header), self._act)

    def _act(self, k: int, ns: int, got: dict) -> bool:
        # False while waiting for the robots: the period is offered again.
        return self._step(k, ns, got['state'], [got[('wrench', r)] for r in self.robots])

    # -- one period -------------------------------------------------------------------------------
    def _step(self, k: int, ns: int, state: ObjectState, wrenches: list[WrenchStamped]) -> bool:
        """Publish the references of period k; False while waiting for the robots."""
        if self.phase == 'waiting':
            seen = self.robots_seen()
            if len(seen) < len(self.robots) or not self._started:
                return False
            self.phase = 'running'
            self.t_start_ns = ns
            self.get_logger().info(f'every robot is up: running from t = {ns * 1e-9:.3f} s')
        t = (ns - self.t_start_ns) * 1e-9
        if self.phase == 'stopped':
            t = self._frozen_t
        elif t >= self.scenario.duration and self.phase == 'running':
            self.phase = 'finished'
        self._last_elapsed = t
        desired = self.trajectory.sample(t)
        M = pose_to_se3(state.pose)
        V_o = twist_to_array(state.twist)
        Fc = np.array([wrench_to_array(w.wrench) for w in wrenches])
        refs = self.core.step(desired, M.translation, M.rotation, V_o, Fc, self.period)
        obj = ObjectReference()
        set_stamp_ns(obj.header, ns)
        obj.header.frame_id = 'world'
        obj.step = k
        se3_to_pose(pin.SE3(desired.rotation, desired.position), obj.pose)
        array_to_twist(desired.twist, obj.twist)
        array_to_accel(desired.twist_dot, obj.accel)
        obj.internal_force_desired = [float(x) for x in self.F_int_d]
        self._pub_obj.publish(obj)
        for i, r in enumerate(self.robots):
            m = ContactReference()
            set_stamp_ns(m.header, ns)
            m.header.frame_id = f'{r}/grasp'
            m.step = k
            se3_to_pose(refs.pose_desired[i], m.pose_desired)
            array_to_twist(refs.twist_desired[i], m.twist_desired)
            array_to_accel(refs.twist_desired_dot[i], m.twist_desired_dot)
            array_to_twist(refs.twist_required[i], m.twist_required)
            array_to_accel(refs.twist_required_dot[i], m.twist_required_dot)
            array_to_wrench(refs.wrench_required[i], m.wrench_required)
            self._pub_ref[r].publish(m)
        return True

    def _publish_status(self) -> None:
        m = CoordinatorStatus()
        m.header.stamp = self.get_clock().now().to_msg()
        m.phase = self.phase
        m.scenario = self.scenario.name
        m.robots_expected = list(self.robots)
        m.robots_seen = self.robots_seen()
        m.elapsed = float(self._last_elapsed)
        m.duration = float(self.scenario.duration)
        m.errors = list(self.errors)
        self._pub_status.publish(m)


def main(args=None) -> None:
    spin_node(CoordinatorNode, 'coordinator', args)


if __name__ == '__main__':
    main()
