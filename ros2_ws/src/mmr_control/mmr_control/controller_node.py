# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Node ``controller``: one robot's law, in its namespace ``/mmr<i>``.

Inputs: ``joint_states``, ``odom`` (the backend), ``contact_reference`` (the coordinator) and
``ee_wrench`` (for the recorded wrench error). Output: ``effort_command`` every control period
and ``controller_state``; and, on every new joint state, ``ee_wrench_estimate``: the force
observer's estimate of the wrench the hand exerts on the object (Alcocer et al. 2003,
:mod:`mmr_control.force_observer`, docs/observer.md), from the joint state and odometry alone
(stamped like them), so the coordinator can pair it with period k before this node's law runs on
period k. In lockstep the observer takes the joint state and odometry of the same stamp; with a
timer each new joint state with the newest odometry.

Triggering (parameter ``trigger``):
* ``lockstep`` (the sim's lockstep mode, default): the law runs once per control period k, as
  soon as the joint state, odometry and contact reference stamped t_k = k·period have all
  arrived; the command carries ``step = k``. Deterministic, and as fast as the graph allows.
* ``timer``: a timer every ``control_period`` (in sim time under ``use_sim_time``, else wall
  time) runs the law on the latest inputs, as on the lab robots.

Parameters (``controller_params.yaml`` and the law's ``gains.<name>``, docs/parameters.md); the
gains the law declares tunable may be set while it runs, from the next control period on.
"""

from __future__ import annotations

import time

import numpy as np
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import JointState

from mmr_control.force_observer import ForceObserver, observer_model
from mmr_control.inbox import PeriodInbox
from mmr_control.input_check import (
    ClockWatch,
    joint_state_fault,
    output_fault,
    period_fault,
    stalest,
)
from mmr_control.laws import make_robot_controller
from mmr_control.laws.base import RobotReference, RobotState
from mmr_control.model import MMRModel
from mmr_control.node_config import VALIDATORS, gain_specs, gains_of, node_spec
from mmr_description import ACTUATED_JOINTS, LINKS
from mmr_msgs.msg import ContactReference, ControllerLayout, ControllerState, JointEffortCommand
from mmr_ros import qos
from mmr_ros.conversions import (
    array_to_wrench,
    float64_sequence,
    joint_arrays,
    pose_to_se3,
    set_stamp_ns,
    stamp_ns,
    twist_to_array,
    wrench_to_array,
    yaw_of_quaternion,
)
from mmr_ros.node_main import NodeFault, spin_node
from mmr_ros.params import declare, on_change

#: theta_names is sent with every this many controller_state messages (and the first).
_NAMES_EVERY = 200
#: Periods in a row with rejected inputs after which the controller stops (NodeFault) [-]; until
#: then it holds its last command (docs/safety.md).
INPUT_FAULT_PERIODS = 5
#: Timer mode: inputs stamped more than this ahead of the node's clock are rejected [ns] (at
#: least 4 control periods).
MAX_AHEAD_NS = 50_000_000
#: Timer mode: an input silent this long (wall time since it last arrived) stops the commands
#: (the backend's watchdog then acts) [s] ...
INPUT_TIMEOUT = 0.1
#: ... and this long stops the controller (NodeFault) [s].
INPUT_FAULT_TIMEOUT = 1.0
_JOINT_NAMES = list(ACTUATED_JOINTS)
_INDEX = {n: i for i, n in enumerate(ACTUATED_JOINTS)}
_INPUTS = ('joint_states', 'odom', 'contact_reference')


class ControllerNode(Node):
    """Runs one robot's control law (module docstring)."""

    def __init__(self) -> None:
        super().__init__('controller')
        p = declare(self, node_spec('controller'), VALIDATORS)
        self.robot = p['robot'] or self.get_namespace().strip('/')
        self.law_name = p['law']
        self.gain_specs = gain_specs(self.law_name)
        gains = gains_of(declare(self, self.gain_specs, VALIDATORS))
        self.trigger = p['trigger']
        self.wrench_source = p['wrench_source']
        self.period = p['control_period']
        self.period_ns = int(round(self.period * 1e9))
        self.law = make_robot_controller(
            self.law_name, MMRModel.from_parameter_set(p['params']), gains
        )
        on_change(self, self.gain_specs, self._set_gains, VALIDATORS)
        self._index = _INDEX
        self._inbox = PeriodInbox(_INPUTS, self.period_ns)
        self._wrench: WrenchStamped | None = None
        # The force observer runs on every new joint state (its applied efforts are the torque
        # held over the period before it; the last command if the backend gives no efforts).
        self.observer = ForceObserver(
            observer_model(p['params'], p['observer.model'], _truth(p), self.robot),
            p['observer.bandwidth'],
        )
        self._obs_inbox = PeriodInbox(('joint_states', 'odom'), self.period_ns)
        self._odom: Odometry | None = None
        self._obs_ns: int | None = None
        self._estimate: WrenchStamped | None = None
        self._last_tau = np.zeros(len(ACTUATED_JOINTS))
        self.deadline_misses = 0
        self.rejected_inputs = 0  # inputs refused by mmr_control.input_check [-]
        self._rejected_in_row = 0  # control periods in a row run on a held command [-]
        self._max_ahead_ns = max(MAX_AHEAD_NS, 4 * self.period_ns)
        # A clock that has not moved for 2 periods is this node's own lateness (ClockWatch).
        self._clock_watch = ClockWatch(2.0 * self.period)
        self._arrived: dict[str, float] = {}  # input -> time.monotonic() it last arrived
        self._held_for: str | None = None  # timer mode: the silent input commands wait for
        self._steps = 0
        self._pub_cmd = self.create_publisher(JointEffortCommand, 'effort_command', qos.CONTROL)
        self._cmd_msg = JointEffortCommand()  # filled and published every period
        self._state_msg = ControllerState()
        self._estimate_msg = WrenchStamped()  # the latest estimate (self._estimate once set)
        self._pub_state = self.create_publisher(
            ControllerState, 'controller_state', qos.CONTROLLER_STATE
        )
        self._pub_estimate = self.create_publisher(WrenchStamped, 'ee_wrench_estimate', qos.STATE)
        # The names of controller_state's arrays, once and latched (they never change in a run).
        layout = ControllerLayout(
            law=self.law_name,
            signal_names=list(self.law.signal_names),
            theta_names=list(self.law.theta_names()),
        )
        layout.header.stamp = self.get_clock().now().to_msg()
        self._pub_layout = self.create_publisher(ControllerLayout, 'controller_layout', qos.LATCHED)
        self._pub_layout.publish(layout)
        # ee_wrench before the others: the executor serves ready subscriptions in creation order,
        # and the backend publishes period k's wrench before the object state the coordinator
        # answers with contact reference k, so the wrench of period k is as a rule taken before
        # the law runs on k. The recorded wrench error (the newest wrench, not paired by stamp)
        # then differs between two lockstep runs of ch4_sim 3 s in 1 of 1212 periods; created
        # after contact_reference, in 80 of 1208 (the period before's wrench).
        self.create_subscription(WrenchStamped, 'ee_wrench', self._on_wrench, qos.STATE)
        self.create_subscription(JointState, 'joint_states', self._on_js, qos.STATE)
        self.create_subscription(Odometry, 'odom', self._on_odom, qos.STATE)
        self.create_subscription(ContactReference, 'contact_reference', self._on_ref, qos.CONTROL)
        if self.trigger == 'timer':
            self.create_timer(self.period, self._on_timer)
        self.get_logger().info(
            f'{self.robot}: law {self.law_name}, {p["params"]}, period {self.period} s, '
            f'trigger {self.trigger}'
        )

    def _set_gains(self, changes: dict) -> str | None:
        """``ros2 param set`` of gains: applied from the next control period on."""
        try:
            self.law.set_gains(gains_of(changes))
        except ValueError as e:
            return str(e)
        return None

    # -- inputs -----------------------------------------------------------------------------------
    def _on_js(self, m: JointState) -> None:
        if self._ahead('joint_states', m):
            return
        self._observer_input('joint_states', m)
        self._take('joint_states', m)

    def _on_odom(self, m: Odometry) -> None:
        if self._ahead('odom', m):
            return
        self._observer_input('odom', m)
        self._take('odom', m)

    def _on_ref(self, m: ContactReference) -> None:
        if self._ahead('contact_reference', m):
            return
        self._take('contact_reference', m)

    def _ahead(self, name: str, m) -> bool:
        """Timer mode: an input stamped ahead of this node's clock is rejected (counted)."""
        if self.trigger == 'lockstep':
            return False  # the stamps are the periods: a future one waits for its period
        now = self.get_clock().now().nanoseconds
        if now == 0:
            return False  # sim time not received yet: nothing to compare with
        fault = self._clock_watch.fault(
            stamp_ns(m.header), now, self._max_ahead_ns, time.monotonic()
        )
        if fault is not None:
            self._reject(f'{name} {fault}')
            return True
        return False

    def _reject(self, reason: str) -> None:
        """Count a refused input and say why (once a second at most)."""
        self.rejected_inputs += 1
        self.get_logger().warning(
            f'{self.robot}: input rejected ({self.rejected_inputs} so far): {reason}',
            throttle_duration_sec=1.0,
        )

    def _on_wrench(self, m: WrenchStamped) -> None:
        self._wrench = m

    def _observer_input(self, name: str, m) -> None:
        """Feed the force observer; a re-published state of a period re-publishes its estimate."""
        ns = stamp_ns(m.header)
        if self._obs_ns is not None and ns <= self._obs_ns:
            if name == 'joint_states' and ns == self._obs_ns and self._estimate is not None:
                self._pub_estimate.publish(self._estimate)
            return
        if self.trigger == 'lockstep':
            got = self._obs_inbox.put(name, ns, m)
            if got is not None:
                self._obs_inbox.done(ns)
                self._observe(ns, got['joint_states'], got['odom'])
        elif name == 'odom':
            self._odom = m
        elif self._odom is not None:
            self._observe(ns, m, self._odom)

    def _observe(self, ns: int, js: JointState, odom: Odometry) -> None:
        """One force-observer sample: η = (v, ω) of the odometry and the arm rates; skipped on
        non-finite inputs (the observer's state would stay non-finite)."""
        tw = odom.twist.twist
        if joint_state_fault(js.name, js.position, js.velocity, _JOINT_NAMES) or not (
            np.isfinite(js.position).all()
            and np.isfinite(js.velocity).all()
            and np.isfinite((tw.linear.x, tw.angular.z)).all()
        ):
            return  # counted by the control period that reads the same inputs
        dt = self.period if self._obs_ns is None else (ns - self._obs_ns) * 1e-9
        m = observer_sample(
            self.observer, js, odom, self._last_tau, dt, ns, self.robot, self._estimate_msg
        )
        self._obs_ns = ns
        self._estimate = m
        self._pub_estimate.publish(m)

    def _take(self, name: str, m) -> None:
        self._arrived[name] = time.monotonic()
        ns = stamp_ns(m.header)
        if self.trigger == 'lockstep' and name == 'joint_states' and self._inbox.answered_last(ns):
            # The sim re-publishes a state while a command of its period is missing: ours may
            # have been lost on the way (best effort, mmr_ros.qos). The same message again.
            self._pub_cmd.publish(self._cmd_msg)
            return
        self._inbox.take(name, ns, m, self.trigger == 'lockstep', self._act)

    def _on_timer(self) -> None:
        if len(self._arrived) == len(_INPUTS) and self._silent():
            return
        self._inbox.tick('joint_states', lambda m: stamp_ns(m.header), self._act)

    def _silent(self) -> bool:
        """Timer mode: no command while an input is silent beyond INPUT_TIMEOUT (the stale one
        is not acted on), a fault beyond INPUT_FAULT_TIMEOUT. Lockstep needs none of this: a
        period is answered only once all its inputs are there."""
        name, silent = stalest(self._arrived, time.monotonic())
        if silent > INPUT_FAULT_TIMEOUT:
            raise NodeFault(
                f'{self.robot}: {name} silent for {silent:.2f} s (limit {INPUT_FAULT_TIMEOUT:g} '
                f's); no more commands from this controller'
            )
        if silent > INPUT_TIMEOUT:
            if self._held_for != name:
                self._held_for = name
                self.get_logger().warning(
                    f'{self.robot}: {name} silent for {silent:.2f} s: no commands until it is '
                    f'back (stop at {INPUT_FAULT_TIMEOUT:g} s)'
                )
            return True
        self._held_for = None
        return False

    def _act(self, k: int, ns: int, got: dict) -> bool:
        self._control(k, ns, got['joint_states'], got['odom'], got['contact_reference'])
        return True

    # -- the law ----------------------------------------------------------------------------------
    def _control(self, k: int, ns: int, js: JointState, odom: Odometry, ref_msg) -> None:
        t0 = time.perf_counter()
        state, ref = period_inputs(js, odom, ref_msg)
        fault = joint_state_fault(js.name, js.position, js.velocity, _JOINT_NAMES) or period_fault(
            state, ref
        )
        if fault is not None:
            # The law does not see it (its adapted estimates would be lost): the last command
            # is held for this period; persisting, the controller stops.
            self._reject(fault)
            self._rejected_in_row += 1
            if self._rejected_in_row >= INPUT_FAULT_PERIODS:
                raise NodeFault(
                    f'{self.robot}: inputs rejected for {self._rejected_in_row} control periods '
                    f'in a row (last: {fault}); no more commands from this controller'
                )
            tau = self._last_tau
        else:
            self._rejected_in_row = 0
            tau = self.law.step(state, ref, self.period)
            fault = output_fault(tau, self.law.theta_hat())
            if fault is not None:
                raise NodeFault(f'{self.robot}: step {k}: {fault}; no command sent')
            self._last_tau = np.asarray(tau, dtype=float).copy()
        # The required joint rates (4.18) of the laws that have them (VDC, Lyapunov VDC,
        # sliding mode): what a speed-controlled joint tracks (the lab's wheels, docs/hw.md);
        # on a held period the last ones, like the torques.
        qd_r = getattr(self.law, 'qd_r', None)
        if qd_r is not None and not np.all(np.isfinite(qd_r)):
            raise NodeFault(f'{self.robot}: step {k}: non-finite required rates; no command sent')
        self._pub_cmd.publish(effort_command(k, ns, tau, self._cmd_msg, qd_r))
        compute = time.perf_counter() - t0
        if compute > self.period:
            self.deadline_misses += 1
        self._publish_state(k, ns, ref, compute)

    def _publish_state(self, k: int, ns: int, ref: RobotReference, compute: float) -> None:
        # The wrench error against the source the coordinator uses (wrench_source).
        w = self._estimate if self.wrench_source == 'observer' else self._wrench
        m = controller_state(
            k,
            ns,
            self.law_name,
            self.law,
            ref,
            None if w is None else w.wrench,
            compute,
            self.deadline_misses,
            self._steps % _NAMES_EVERY == 0,
            self._state_msg,
            self.rejected_inputs,
        )
        self._pub_state.publish(m)
        self._steps += 1


# -- one control period without rclpy: what the node does with messages (bench_controller.py) --


def period_inputs(js: JointState, odom: Odometry, ref_msg) -> tuple[RobotState, RobotReference]:
    """The law's inputs of one period: joint state and odometry, and the contact reference."""
    q, qd = joint_arrays(js, _INDEX, _JOINT_NAMES)
    p = odom.pose.pose
    base = np.array([p.position.x, p.position.y, yaw_of_quaternion(p.orientation)])
    ref = RobotReference(
        twist_required=twist_to_array(ref_msg.twist_required),
        twist_required_dot=twist_to_array(ref_msg.twist_required_dot),
        wrench_required=wrench_to_array(ref_msg.wrench_required),
        twist_desired=twist_to_array(ref_msg.twist_desired),
        twist_desired_dot=twist_to_array(ref_msg.twist_desired_dot),
        pose_desired=pose_to_se3(ref_msg.pose_desired),
    )
    return RobotState(base, q, qd), ref


def observer_sample(
    observer: ForceObserver,
    js: JointState,
    odom: Odometry,
    last_tau: np.ndarray,
    dt: float,
    ns: int,
    robot: str,
    out: WrenchStamped | None = None,
) -> WrenchStamped:
    """One force-observer update (η = (v, ω) of the odometry and the arm rates; the joint
    state's efforts, else ``last_tau``) and its ``ee_wrench_estimate`` message (``out`` filled,
    if given: the node keeps one, the latest estimate, which it also re-publishes)."""
    q, qd = joint_arrays(js, _INDEX, _JOINT_NAMES)
    tw = odom.twist.twist
    eta = np.concatenate([[tw.linear.x, tw.angular.z], qd[2:]])
    tau = _efforts(js, _INDEX)
    F = observer.update(q, eta, last_tau if tau is None else tau, dt)
    m = WrenchStamped() if out is None else out
    set_stamp_ns(m.header, ns)
    m.header.frame_id = f'{robot}/grasp'
    array_to_wrench(F, m.wrench)
    return m


def effort_command(
    k: int,
    ns: int,
    tau: np.ndarray,
    out: JointEffortCommand | None = None,
    qd_r: np.ndarray | None = None,
) -> JointEffortCommand:
    """``effort_command`` of period k (stamp ``ns``): the torques in ACTUATED_JOINTS order, and
    the law's required joint rates ``qd_r`` [rad/s] (None: the law has none).

    ``out``: a message to fill instead of a new one (``publish`` serialises at once, so the node
    fills the same one every period; building one costs more than the VDC evaluation).
    """
    cmd = JointEffortCommand() if out is None else out
    set_stamp_ns(cmd.header, ns)
    cmd.step = k
    cmd.name = list(_JOINT_NAMES)
    cmd.effort = float64_sequence(tau)
    cmd.velocity = float64_sequence(qd_r if qd_r is not None else ())
    return cmd


def controller_state(
    k: int,
    ns: int,
    law_name: str,
    law,
    ref: RobotReference,
    wrench,
    compute: float,
    deadline_misses: int,
    with_names: bool,
    out: ControllerState | None = None,
    rejected_inputs: int = 0,
) -> ControllerState:
    """``controller_state`` of period k: the law's errors, signals, estimates; ``wrench`` the
    measured or estimated contact wrench (a geometry_msgs Wrench, or None); ``out`` as in
    :func:`effort_command`."""
    m = ControllerState() if out is None else out
    set_stamp_ns(m.header, ns)
    m.step = k
    m.law = law_name
    e = np.asarray(law.pose_error, dtype=float)
    m.position_error = e[:3].copy()
    m.orientation_error = e[3:6].copy()
    m.signals = float64_sequence(law.signals)
    m.signal_names = list(law.signal_names) if with_names else []
    m.wrench_error = (
        np.zeros(6) if wrench is None else ref.wrench_required - wrench_to_array(wrench)
    )
    m.theta_hat = float64_sequence(law.theta_hat())
    m.theta_names = law.theta_names() if with_names else []
    m.compute_time = compute
    m.deadline_misses = deadline_misses
    m.rejected_inputs = rejected_inputs
    return m


def _efforts(js: JointState, index: dict[str, int]) -> np.ndarray | None:
    """Applied efforts [N·m] in ``index`` order, or None unless every joint has a finite one."""
    if len(js.effort) != len(js.name):
        return None
    if index is _INDEX and js.name == _JOINT_NAMES:  # the backends' order: copied whole
        tau = np.array(js.effort, dtype=float)
        return tau if np.all(np.isfinite(tau)) else None
    tau = np.full(len(index), np.nan)
    for name, e in zip(js.name, js.effort, strict=True):
        i = index.get(name)
        if i is not None:
            tau[i] = e
    return tau if np.all(np.isfinite(tau)) else None


def _truth(p: dict) -> dict:
    """The observer's ``truth`` scales ({kind: {link: scale}}) from the per-link parameters."""
    out = {}
    for kind in ('mass_scale', 'inertia_scale'):
        values = p[f'observer.{kind}']
        if values and len(values) != len(LINKS):
            raise ValueError(
                f'parameter observer.{kind}: expected {len(LINKS)} values ({", ".join(LINKS)}), '
                f'got {len(values)}'
            )
        out[kind] = dict(zip(LINKS, values, strict=False))
    return out


def main(args=None) -> None:
    spin_node(ControllerNode, 'controller', args)


if __name__ == '__main__':
    main()
