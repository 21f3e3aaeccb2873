# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Node ``controller``: one robot's law, in its namespace ``/mmr<i>``.

Inputs: ``joint_states``, ``odom`` (the backend), ``contact_reference`` (the coordinator) and
``ee_wrench`` (for the recorded wrench error). Output: ``effort_command`` every control period
and ``controller_state``.

Triggering (parameter ``trigger``):
* ``lockstep`` (the sim's lockstep mode, default): the law runs once per control period k, as
  soon as the joint state, odometry and contact reference stamped t_k = k·period have all
  arrived; the command carries ``step = k``. Deterministic, and as fast as the graph allows.
* ``timer``: a timer every ``control_period`` (in sim time under ``use_sim_time``, else wall
  time) runs the law on the latest inputs, as on the lab robots.
"""

from __future__ import annotations

import time

import numpy as np
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from sensor_msgs.msg import JointState

from mmr_control import qos
from mmr_control.conversions import (
    joint_arrays,
    pose_to_se3,
    set_stamp_ns,
    stamp_ns,
    twist_to_array,
    wrench_to_array,
    yaw_of_quaternion,
)
from mmr_control.inbox import PeriodInbox
from mmr_control.laws import make_robot_controller
from mmr_control.model import MMRModel
from mmr_control.node_main import spin_node
from mmr_control.robot_control import ContactReference, RobotState
from mmr_control.scenario import Scenario, ScenarioError
from mmr_description import ACTUATED_JOINTS
from mmr_msgs.msg import ContactReference as ContactReferenceMsg
from mmr_msgs.msg import ControllerState, JointEffortCommand

TRIGGERS = ('lockstep', 'timer')
#: theta_names is sent with every this many controller_state messages (and the first).
_NAMES_EVERY = 200


class ControllerNode(Node):
    """Runs one robot's control law (module docstring)."""

    def __init__(self) -> None:
        super().__init__('controller')
        for name, default, desc in (
            ('scenario_file', '', 'scenario YAML the graph runs (law, gains, parameter set)'),
            ('robot', '', 'robot name in the scenario, e.g. mmr1 (default: the namespace)'),
            ('trigger', 'lockstep', f'when the law runs: {" | ".join(TRIGGERS)}'),
        ):
            self.declare_parameter(name, default, ParameterDescriptor(description=desc))
        path = self.get_parameter('scenario_file').value
        if not path:
            raise ValueError('parameter scenario_file: required (the scenario YAML to run)')
        try:
            self.scenario = Scenario.load(path)
        except ScenarioError as e:
            raise ValueError(f'parameter scenario_file: {e}') from None
        robot = self.get_parameter('robot').value or self.get_namespace().strip('/')
        if robot not in self.scenario.robot_names:
            raise ValueError(
                f'parameter robot: {robot!r} is not a robot of scenario {self.scenario.name} '
                f'({", ".join(self.scenario.robot_names)})'
            )
        self.robot = robot
        self.trigger = self.get_parameter('trigger').value
        if self.trigger not in TRIGGERS:
            raise ValueError(f'parameter trigger: {self.trigger!r} is not one of {TRIGGERS}')
        self.period = self.scenario.control_period
        self.period_ns = int(round(self.period * 1e9))
        self.law = make_robot_controller(
            self.scenario.law,
            MMRModel.from_parameter_set(self.scenario.params),
            self.scenario.gains,
        )
        self._index = {n: i for i, n in enumerate(ACTUATED_JOINTS)}
        self._inbox = PeriodInbox(('joint_states', 'odom', 'contact_reference'), self.period_ns)
        self._wrench: WrenchStamped | None = None
        self.deadline_misses = 0
        self._steps = 0
        self._pub_cmd = self.create_publisher(JointEffortCommand, 'effort_command', qos.COMMAND)
        self._pub_state = self.create_publisher(
            ControllerState, 'controller_state', qos.CONTROLLER_STATE
        )
        self.create_subscription(JointState, 'joint_states', self._on_js, qos.STATE)
        self.create_subscription(Odometry, 'odom', self._on_odom, qos.STATE)
        self.create_subscription(
            ContactReferenceMsg, 'contact_reference', self._on_ref, qos.COMMAND
        )
        self.create_subscription(WrenchStamped, 'ee_wrench', self._on_wrench, qos.STATE)
        if self.trigger == 'timer':
            self.create_timer(self.period, self._on_timer)
        self.get_logger().info(
            f'{robot}: law {self.scenario.law} (gains {self.scenario.gain_set}), '
            f'{self.scenario.params}, period {self.period} s, trigger {self.trigger}'
        )

    # -- inputs -----------------------------------------------------------------------------------
    def _on_js(self, m: JointState) -> None:
        self._take('joint_states', m)

    def _on_odom(self, m: Odometry) -> None:
        self._take('odom', m)

    def _on_ref(self, m: ContactReferenceMsg) -> None:
        self._take('contact_reference', m)

    def _on_wrench(self, m: WrenchStamped) -> None:
        self._wrench = m

    def _take(self, name: str, m) -> None:
        self._inbox.take(name, stamp_ns(m.header), m, self.trigger == 'lockstep', self._act)

    def _on_timer(self) -> None:
        self._inbox.tick('joint_states', lambda m: stamp_ns(m.header), self._act)

    def _act(self, k: int, ns: int, got: dict) -> bool:
        self._control(k, ns, got['joint_states'], got['odom'], got['contact_reference'])
        return True

    # -- the law ----------------------------------------------------------------------------------
    def _control(self, k: int, ns: int, js: JointState, odom: Odometry, ref_msg) -> None:
        t0 = time.perf_counter()
        q, qd = joint_arrays(js, self._index)
        p = odom.pose.pose
        base = np.array([p.position.x, p.position.y, yaw_of_quaternion(p.orientation)])
        ref = ContactReference(
            twist_required=twist_to_array(ref_msg.twist_required),
            twist_required_dot=twist_to_array(ref_msg.twist_required_dot),
            wrench_required=wrench_to_array(ref_msg.wrench_required),
            twist_desired=twist_to_array(ref_msg.twist_desired),
            twist_desired_dot=twist_to_array(ref_msg.twist_desired_dot),
            pose_desired=pose_to_se3(ref_msg.pose_desired),
        )
        tau = self.law.step(RobotState(base, q, qd), ref, self.period)
        cmd = JointEffortCommand()
        set_stamp_ns(cmd.header, ns)
        cmd.step = k
        cmd.name = list(ACTUATED_JOINTS)
        cmd.effort = [float(x) for x in tau]
        self._pub_cmd.publish(cmd)
        compute = time.perf_counter() - t0
        if compute > self.period:
            self.deadline_misses += 1
        self._publish_state(k, ns, ref, compute)

    def _publish_state(self, k: int, ns: int, ref: ContactReference, compute: float) -> None:
        m = ControllerState()
        set_stamp_ns(m.header, ns)
        m.step = k
        m.law = self.scenario.law
        e = self.law.pose_error
        m.position_error = [float(x) for x in e[:3]]
        m.orientation_error = [float(x) for x in e[3:]]
        m.signals = [float(x) for x in self.law.signals]
        m.signal_names = list(self.law.signal_names) if self._steps % _NAMES_EVERY == 0 else []
        if self._wrench is not None:
            m.wrench_error = [
                float(x) for x in ref.wrench_required - wrench_to_array(self._wrench.wrench)
            ]
        th = self.law.theta_hat()
        m.theta_hat = [float(x) for x in th]
        m.theta_names = self.law.theta_names() if self._steps % _NAMES_EVERY == 0 else []
        m.compute_time = compute
        m.deadline_misses = self.deadline_misses
        self._pub_state.publish(m)
        self._steps += 1


def main(args=None) -> None:
    spin_node(ControllerNode, 'controller', args)


if __name__ == '__main__':
    main()
