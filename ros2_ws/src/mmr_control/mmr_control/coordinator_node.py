# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Node ``coordinator``: owns the object — trajectory, object-level VDC, contact references.

Parameters (``coordinator_params.yaml``, docs/parameters.md): the law and its ``gains.<name>``,
the robots and their grasps, the trajectory, the internal-force reference, the timing. It waits
until every robot is up (its controller subscribes to its contact reference and the backend
publishes its state), then runs the trajectory: every control period, from ``/object/state``
and the robots' contact wrenches (``/mmr<i>/ee_wrench``, or with ``wrench_source: observer``
the controllers' ``/mmr<i>/ee_wrench_estimate``, docs/observer.md), the object level of the law
(from :data:`mmr_control.laws.REGISTRY`) gives each robot its required contact twist and
wrench, published on ``/mmr<i>/contact_reference``; the desired object motion and the
internal-force reference go on ``/object/reference``. The tunable gains and
``internal_force.lambda_d`` may be set while it runs.

Phases on ``/coordinator/status``: ``waiting`` (for the robots) → ``running`` → ``finished``
(the scenario's duration has elapsed; the final pose is held) or ``stopped`` (the ``~/stop``
service: the desired pose freezes where it is). ``~/start`` starts a run that was started with
``auto_start: false``. Triggering as the controller's (``lockstep`` on matching stamps, or a
``timer``). The divergence guard (mmr_control.divergence, ``divergence.*``): the object
beyond its bounds from the desired pose → phase ``error`` and the emergency stop (/estop).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from mmr_control.divergence import DivergenceGuard, pose_errors
from mmr_control.grasp import Grasp
from mmr_control.inbox import PeriodInbox
from mmr_control.laws import make_object_policy
from mmr_control.node_config import VALIDATORS, gain_specs, gains_of, node_spec
from mmr_control.object_control import internal_force_reference, nominal_object_params
from mmr_control.trajectory import trajectory_from_config
from mmr_msgs.msg import ContactReference, CoordinatorStatus, ObjectReference, ObjectState
from mmr_ros import estop, qos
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
from mmr_ros.params import declare, on_change


class CoordinatorNode(Node):
    """The object level of the coordinated law (module docstring)."""

    def __init__(self) -> None:
        super().__init__('coordinator')
        p = declare(self, node_spec('coordinator'), VALIDATORS)
        self.law_name = p['law']
        self.gain_specs = gain_specs(self.law_name)
        gains = gains_of(declare(self, self.gain_specs, VALIDATORS))
        self.scenario_name = p['scenario_name']
        self.duration = p['duration']
        self.trigger = p['trigger']
        self.period = p['control_period']
        self.period_ns = int(round(self.period * 1e9))
        self.robots = tuple(p['robots'])
        g = p['grasps']
        if len(g) != 6 * len(self.robots):
            raise ValueError(
                f'parameter grasps: {len(g)} numbers for {len(self.robots)} robots '
                f'(expected 6 per robot)'
            )
        placements = [
            pin.SE3(pin.rpy.rpyToMatrix(*g[6 * i + 3 : 6 * i + 6]), np.array(g[6 * i : 6 * i + 3]))
            for i in range(len(self.robots))
        ]
        self.grasp = Grasp([(m.rotation, m.translation) for m in placements])
        # F_int^d is the published reference even when the law does not control it
        # (internal_force.enabled: false, Fig. 5.13a).
        self.F_int_d = self._internal_force(p['internal_force.lambda_d'])
        self._force_control = p['internal_force.enabled']
        # The law's object level from the registry (docs/laws.md).
        self.core = make_object_policy(
            self.law_name,
            placements,
            nominal_object_params(p['params']),
            gains,
            self.F_int_d,
            internal_force_control=self._force_control,
        )
        traj = {k.split('.', 1)[1]: v for k, v in p.items() if k.startswith('trajectory.')}
        try:
            self.trajectory = trajectory_from_config(
                {k: v for k, v in traj.items() if v is not None}
            )
        except (ValueError, TypeError) as e:
            raise ValueError(f'parameters trajectory.*: {e}') from None
        self.guard = DivergenceGuard(
            p['divergence.position'], p['divergence.orientation'], p['divergence.periods']
        )
        wrench_source = p['wrench_source']
        status_period = p['status_period']
        tunable = {
            **self.gain_specs,
            **{n: s for n, s in node_spec('coordinator').items() if not s.read_only},
        }
        on_change(self, tunable, self._on_set, VALIDATORS)
        self.phase = 'waiting'
        self.errors: list[str] = []
        self.t_start_ns: int | None = None
        self._frozen_t: float | None = None
        self._auto = bool(self.get_parameter('auto_start').value)
        self._shutdown_when_finished = bool(p['shutdown_when_finished'])
        self._finished_reports = 0
        self._started = self._auto
        self._inbox = PeriodInbox(['state', *(('wrench', r) for r in self.robots)], self.period_ns)
        self._last_elapsed = 0.0
        self._pub_obj = self.create_publisher(ObjectReference, '/object/reference', qos.COMMAND)
        self._pub_ref = {
            r: self.create_publisher(ContactReference, f'/{r}/contact_reference', qos.CONTROL)
            for r in self.robots
        }
        self._pub_status = self.create_publisher(
            CoordinatorStatus, '/coordinator/status', qos.STATUS
        )
        # The divergence guard's way to the robots' safe state: the emergency stop every
        # backend honours (mmr_ros.estop).
        self._pub_estop = self.create_publisher(Bool, estop.TOPIC, estop.QOS)
        # The messages of a period, built once and refilled every period (building a
        # ContactReference costs 125 µs here; publish serialises at once, so reuse is safe).
        self._msg_obj = ObjectReference()
        self._msg_obj.header.frame_id = 'world'
        self._msg_ref = {r: ContactReference() for r in self.robots}
        for r, m in self._msg_ref.items():
            m.header.frame_id = f'{r}/grasp'
        self.create_subscription(ObjectState, '/object/state', self._on_state, qos.STATE)
        # The contact wrenches: measured by the backend, or the controllers' force observers.
        wrench_topic = 'ee_wrench_estimate' if wrench_source == 'observer' else 'ee_wrench'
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
            f'scenario {self.scenario_name or "(unnamed)"}: {len(self.robots)} robots, law '
            f'{self.law_name}, {self.duration:g} s, trigger {self.trigger}, contact wrenches '
            f'from /<robot>/{wrench_topic}'
        )

    def _internal_force(self, lambda_d: list[float]) -> np.ndarray:
        """F_int^d of (5.8)/(7.10) from λ_Id: 3 numbers or 6(N-1); ValueError naming the size."""
        n = len(self.robots)
        if lambda_d and len(lambda_d) not in (3, 6 * (n - 1)):
            raise ValueError(
                f'parameter internal_force.lambda_d: expected 3 or 6(N-1) = {6 * (n - 1)} '
                f'numbers, got {len(lambda_d)}'
            )
        return internal_force_reference(self.grasp, list(lambda_d) or None)

    def _on_set(self, changes: dict) -> str | None:
        """``ros2 param set`` of gains or of the internal-force reference."""
        try:
            if 'internal_force.lambda_d' in changes:
                F = self._internal_force(changes['internal_force.lambda_d'])
                if self._force_control:
                    self.core.set_internal_force_desired(F)
                self.F_int_d = F
            gains = gains_of(changes)
            if gains:
                self.core.set_gains(gains)
        except ValueError as e:
            return str(e)
        return None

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
        ns = stamp_ns(m.header)
        if self.trigger == 'lockstep' and name == 'state' and self._inbox.answered_last(ns):
            # A re-published object state (the sim waits for a command): a contact reference
            # of that period may have been lost (best effort, mmr_ros.qos). The same ones again.
            for r in self.robots:
                self._pub_ref[r].publish(self._msg_ref[r])
            return
        self._inbox.take(name, ns, m, self.trigger == 'lockstep', self._act)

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
        elif t >= self.duration and self.phase == 'running':
            self.phase = 'finished'
            self.get_logger().info(f'trajectory finished at t = {t:.3f} s (holding its end)')
        self._last_elapsed = t
        desired = self.trajectory.sample(t)
        M = pose_to_se3(state.pose)
        if self.phase in ('running', 'finished', 'stopped'):
            self._guard(t, desired, M)
        V_o = twist_to_array(state.twist)
        Fc = np.array([wrench_to_array(w.wrench) for w in wrenches])
        refs = self.core.step(desired, M.translation, M.rotation, V_o, Fc, self.period)
        obj = self._msg_obj
        set_stamp_ns(obj.header, ns)
        obj.step = k
        se3_to_pose(pin.SE3(desired.rotation, desired.position), obj.pose)
        array_to_twist(desired.twist, obj.twist)
        array_to_accel(desired.twist_dot, obj.accel)
        obj.internal_force_desired = [float(x) for x in self.F_int_d]
        self._pub_obj.publish(obj)
        for i, r in enumerate(self.robots):
            m = self._msg_ref[r]
            set_stamp_ns(m.header, ns)
            m.step = k
            se3_to_pose(refs.pose_desired[i], m.pose_desired)
            array_to_twist(refs.twist_desired[i], m.twist_desired)
            array_to_accel(refs.twist_desired_dot[i], m.twist_desired_dot)
            array_to_twist(refs.twist_required[i], m.twist_required)
            array_to_accel(refs.twist_required_dot[i], m.twist_required_dot)
            array_to_wrench(refs.wrench_required[i], m.wrench_required)
            self._pub_ref[r].publish(m)
        return True

    def _guard(self, t: float, desired, M: pin.SE3) -> None:
        """The divergence guard (mmr_control.divergence): once tripped, phase ``error``, the
        emergency stop sent, and the status said at once."""
        e_p, e_R = pose_errors(desired.position, desired.rotation, M.translation, M.rotation)
        reason = self.guard.check(t, e_p, e_R)
        if reason is None:
            return
        self.phase = 'error'
        self.errors.append(reason)
        self.get_logger().error(f'{reason}: emergency stop')
        self._publish_status()  # before the stop, so that mmr run names the divergence
        self._pub_estop.publish(Bool(data=True))

    def _publish_status(self) -> None:
        m = CoordinatorStatus()
        m.header.stamp = self.get_clock().now().to_msg()
        m.phase = self.phase
        m.scenario = self.scenario_name
        m.robots_expected = list(self.robots)
        m.robots_seen = self.robots_seen()
        m.elapsed = float(self._last_elapsed)
        m.duration = float(self.duration)
        m.errors = list(self.errors)
        self._pub_status.publish(m)
        if self.phase == 'finished' and self._shutdown_when_finished:
            # Said three times (reliable, but a late subscriber may miss one), then the node
            # ends: spin returns, spin_node destroys it, exit code 0.
            self._finished_reports += 1
            if self._finished_reports >= 3:
                self.get_logger().info(
                    'the trajectory is over: shutting down (shutdown_when_finished)'
                )
                self.context.try_shutdown()


def main(args=None) -> None:
    spin_node(CoordinatorNode, 'coordinator', args)


if __name__ == '__main__':
    main()
