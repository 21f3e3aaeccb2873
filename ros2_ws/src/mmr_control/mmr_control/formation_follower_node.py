# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Node ``follower``: one follower robot of the Ch. 3 formation, in its namespace ``/mmr<i>``.

Inputs: its own ``joint_states`` and ``odom`` (sim or hardware), the leader's ``/leader/odom``
(the virtual leader, or any robot's odometry remapped there). Output: ``effort_command`` for
all actuated joints every control period:

* wheels: the kinematic formation control (3.25)–(3.26) gives u_f = [v_f, w_f]; (3.2) gives the
  desired wheel rates; the adaptive platform VDC (3.34)–(3.38)
  (:class:`mmr_control.platform_vdc.PlatformVDC`) gives the wheel torques;
* arm: held still at ``arm.q_hold`` by a joint PD with gravity compensation (pinocchio
  ``computeGeneralizedGravity``), critically damped at ``arm.bandwidth`` on each joint's
  inertia — Ch. 3 drives mobile platforms only.

The ranges follow the scenario's schedule on the leader's x (the corridor switch of
(3.40)/(3.41)). Trigger ``lockstep`` (default): the law runs once per period k as soon as the
joint state, odometry and leader odometry stamped t_k have all arrived; the command carries
``step = k``. ``timer``: on a timer with the latest inputs.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from sensor_msgs.msg import JointState

from mmr_control.formation import kinematic_control, rate_limit
from mmr_control.formation_config import FormationConfigError, FormationScenario
from mmr_control.inbox import PeriodInbox
from mmr_control.model import MMRModel
from mmr_control.platform_vdc import PlatformVDC
from mmr_description import ACTUATED_JOINTS
from mmr_msgs.msg import JointEffortCommand
from mmr_ros import qos
from mmr_ros.conversions import (
    joint_arrays,
    set_stamp_ns,
    stamp_ns,
    twist_to_array,
    yaw_of_quaternion,
)
from mmr_ros.node_main import spin_node

TRIGGERS = ('lockstep', 'timer')


def _pose_of(od: Odometry) -> np.ndarray:
    p = od.pose.pose
    return np.array([p.position.x, p.position.y, yaw_of_quaternion(p.orientation)])


class FollowerLaw:
    """The follower's whole law for one period, without ROS (arrays in, torques out).

    Parameters
    ----------
    sc : FormationScenario
    name : str
        The follower's name in the scenario.
    """

    def __init__(self, sc: FormationScenario, name: str) -> None:
        self.sc = sc
        self.cfg = sc.follower(name)
        self.mmr = MMRModel.from_parameter_set(sc.params)
        self.vdc = PlatformVDC.from_model(self.mmr, sc.q_hold, sc.platform, sc.theta_scale)
        self.q_hold = np.asarray(sc.q_hold)
        # Joint PD of the held arm, critically damped per joint on the diagonal of the joint-space
        # inertia at q_hold: kp = M_jj ω², kd = 2 M_jj ω (the wrist's 3e-5 kg·m² needs this).
        qfull = self.mmr.configuration(np.zeros(3), np.concatenate([np.zeros(2), self.q_hold]))
        M = pin.crba(self.mmr.model, self.mmr.data, qfull)
        idx = self.mmr.actuated_v_indices[2:]
        m_jj = np.diag(M)[idx]
        self.kp = m_jj * sc.arm_bandwidth**2
        self.kd = 2.0 * m_jj * sc.arm_bandwidth
        self._qd_d_prev: np.ndarray | None = None
        self._u_prev = np.zeros(2)
        self.info: dict = {}

    def step(self, P_f, V_o, q, qd, P_l, u_l, dt: float) -> np.ndarray:
        """Torques (6,) [N·m] in ACTUATED_JOINTS order.

        Parameters
        ----------
        P_f : (3,) follower pose [m, m, rad]; V_o : (6,) its body twist [m/s, rad/s]
        q, qd : (6,) joint angles [rad] and rates [rad/s] (ACTUATED_JOINTS order)
        P_l : (3,) leader pose; u_l : (2,) leader [v [m/s], w [rad/s]]
        dt : control period [s]
        """
        ranges = self.cfg.schedule.at(float(P_l[0]))
        u_f, info = kinematic_control(P_l, u_l, P_f, ranges, self.sc.formation)  # (3.25)
        u_f = rate_limit(self._u_prev, u_f, self.sc.formation.accel_limit, dt)
        self._u_prev = u_f
        qd_d = self.mmr.unicycle_to_wheel_rates(u_f)  # (3.2)
        if self._qd_d_prev is None:
            qdd_d = np.zeros(2)
        else:
            qdd_d = (qd_d - self._qd_d_prev) / dt
        self._qd_d_prev = qd_d
        c, s = np.cos(P_f[2]), np.sin(P_f[2])
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        tau = np.zeros(6)
        tau[:2] = self.vdc.step(qd_d, qdd_d, q[:2], qd[:2], V_o, R, dt)  # (3.34)-(3.38)
        qfull = self.mmr.configuration(P_f, q)
        g = pin.computeGeneralizedGravity(self.mmr.model, self.mmr.data, qfull)
        tau[2:] = (
            self.kp * (self.q_hold - q[2:]) - self.kd * qd[2:] + g[self.mmr.actuated_v_indices[2:]]
        )
        info['u_f'] = u_f
        info['phase'] = self.cfg.schedule.phase(float(P_l[0]))
        self.info = info
        return tau


class FollowerNode(Node):
    """Runs one follower's formation law (module docstring)."""

    def __init__(self) -> None:
        super().__init__('follower')
        for name, default, desc in (
            ('config_file', '', 'formation scenario YAML (config/formation_*.yaml)'),
            ('robot', '', 'follower name in the scenario, e.g. mmr1 (default: the namespace)'),
            ('trigger', 'lockstep', f'when the law runs: {" | ".join(TRIGGERS)}'),
            ('leader_topic', '/leader/odom', "the leader's odometry topic"),
        ):
            self.declare_parameter(name, default, ParameterDescriptor(description=desc))
        path = self.get_parameter('config_file').value
        if not path:
            raise ValueError('parameter config_file: required (the formation scenario YAML)')
        try:
            self.sc = FormationScenario.load(path)
        except FormationConfigError as e:
            raise ValueError(f'parameter config_file: {e}') from None
        robot = self.get_parameter('robot').value or self.get_namespace().strip('/')
        try:
            self.law = FollowerLaw(self.sc, robot)
        except FormationConfigError as e:
            raise ValueError(f'parameter robot: {e}') from None
        self.trigger = self.get_parameter('trigger').value
        if self.trigger not in TRIGGERS:
            raise ValueError(f'parameter trigger: {self.trigger!r} is not one of {TRIGGERS}')
        self.period = self.sc.control_period
        self.period_ns = int(round(self.period * 1e9))
        self._index = {n: i for i, n in enumerate(ACTUATED_JOINTS)}
        self._inbox = PeriodInbox(('joint_states', 'odom', 'leader'), self.period_ns)
        self._pub = self.create_publisher(JointEffortCommand, 'effort_command', qos.COMMAND)
        self.create_subscription(JointState, 'joint_states', self._on_js, qos.STATE)
        self.create_subscription(Odometry, 'odom', self._on_odom, qos.STATE)
        self.create_subscription(
            Odometry, self.get_parameter('leader_topic').value, self._on_leader, qos.STATE
        )
        if self.trigger == 'timer':
            self.create_timer(self.period, self._on_timer)
        self.get_logger().info(
            f'follower {robot} of {self.sc.name}: {self.sc.params}, period {self.period} s, '
            f'trigger {self.trigger}'
        )

    def _on_js(self, m: JointState) -> None:
        self._take('joint_states', m)

    def _on_odom(self, m: Odometry) -> None:
        self._take('odom', m)

    def _on_leader(self, m: Odometry) -> None:
        self._take('leader', m)

    def _take(self, name: str, m) -> None:
        self._inbox.take(name, stamp_ns(m.header), m, self.trigger == 'lockstep', self._act)

    def _on_timer(self) -> None:
        self._inbox.tick('joint_states', lambda m: stamp_ns(m.header), self._act)

    def _act(self, k: int, ns: int, got: dict) -> bool:
        self._control(k, ns, got['joint_states'], got['odom'], got['leader'])
        return True

    def _control(self, k: int, ns: int, js: JointState, od: Odometry, lo: Odometry) -> None:
        q, qd = joint_arrays(js, self._index)
        u_l = np.array([lo.twist.twist.linear.x, lo.twist.twist.angular.z])
        tau = self.law.step(
            _pose_of(od), twist_to_array(od.twist.twist), q, qd, _pose_of(lo), u_l, self.period
        )
        cmd = JointEffortCommand()
        set_stamp_ns(cmd.header, ns)
        cmd.step = k
        cmd.name = list(ACTUATED_JOINTS)
        cmd.effort = [float(x) for x in tau]
        self._pub.publish(cmd)


def main(args=None) -> None:
    spin_node(FollowerNode, 'follower', args)


if __name__ == '__main__':
    main()
