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

The ranges follow a schedule on the leader's x (``ranges``, ``switch_x``: the corridor switch
of (3.40)/(3.41)). Trigger ``lockstep`` (default): the law runs once per period k as soon as the
joint state, odometry and leader odometry stamped t_k have all arrived; the command carries
``step = k``. ``timer``: on a timer with the latest inputs.

Parameters: ``follower_params.yaml`` beside this file (a run's bringup writes them into
``DIR/params.yaml``); a bad value exits 1 with one line ``follower: parameter …``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import JointState

from mmr_control.formation import (
    FormationGains,
    FormationRanges,
    RangeSchedule,
    kinematic_control,
    rate_limit,
)
from mmr_control.inbox import PeriodInbox
from mmr_control.model import MMRModel
from mmr_control.node_config import VALIDATORS
from mmr_control.platform_vdc import PlatformGains, PlatformVDC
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
from mmr_ros.param_spec import load_spec
from mmr_ros.params import declare

SPEC = Path(__file__).with_name('follower_params.yaml')


def _pose_of(od: Odometry) -> np.ndarray:
    p = od.pose.pose
    return np.array([p.position.x, p.position.y, yaw_of_quaternion(p.orientation)])


class FollowerLaw:
    """The follower's whole law for one period, without ROS (arrays in, torques out).

    Parameters
    ----------
    params : str
        mmr_description parameter set of the robot.
    schedule : RangeSchedule
        The follower's ranges (3.24) per phase of the leader's x.
    formation : FormationGains
        Gains and limits of (3.25)–(3.26).
    platform : PlatformGains
        Gains of (3.34)–(3.38).
    theta_scale : float
        Initial estimates as a fraction of the URDF values [-].
    q_hold : (4,) array
        Arm angles held still [rad].
    arm_bandwidth : float
        Bandwidth of the arm's joint PD [rad/s].
    """

    def __init__(
        self,
        params: str,
        schedule: RangeSchedule,
        formation: FormationGains,
        platform: PlatformGains,
        theta_scale: float,
        q_hold,
        arm_bandwidth: float,
    ) -> None:
        self.schedule = schedule
        self.formation = formation
        self.mmr = MMRModel.from_parameter_set(params)
        self.vdc = PlatformVDC.from_model(self.mmr, tuple(q_hold), platform, theta_scale)
        self.q_hold = np.asarray(q_hold, dtype=float)
        # Joint PD of the held arm, critically damped per joint on the diagonal of the joint-space
        # inertia at q_hold: kp = M_jj ω², kd = 2 M_jj ω (the wrist's 3e-5 kg·m² needs this).
        qfull = self.mmr.configuration(np.zeros(3), np.concatenate([np.zeros(2), self.q_hold]))
        M = pin.crba(self.mmr.model, self.mmr.data, qfull)
        idx = self.mmr.actuated_v_indices[2:]
        m_jj = np.diag(M)[idx]
        self.kp = m_jj * arm_bandwidth**2
        self.kd = 2.0 * m_jj * arm_bandwidth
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
        ranges = self.schedule.at(float(P_l[0]))
        u_f, info = kinematic_control(P_l, u_l, P_f, ranges, self.formation)  # (3.25)
        u_f = rate_limit(self._u_prev, u_f, self.formation.accel_limit, dt)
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
        info['phase'] = self.schedule.phase(float(P_l[0]))
        self.info = info
        return tau


class FollowerNode(Node):
    """Runs one follower's formation law (module docstring)."""

    def __init__(self) -> None:
        super().__init__('follower')
        p = declare(self, load_spec(SPEC, 'follower'), VALIDATORS)
        robot = p['robot'] or self.get_namespace().strip('/')
        self.period = p['control_period']
        if not p['arm.bandwidth'] < 0.5 / self.period:
            raise ValueError(
                f'parameter arm.bandwidth: {p["arm.bandwidth"]} must be below '
                f'{0.5 / self.period:g} rad/s at this control period'
            )
        r = p['ranges']
        try:
            schedule = RangeSchedule(
                tuple(FormationRanges(*r[i : i + 4]) for i in range(0, len(r), 4)),
                tuple(p['switch_x']),
            )
        except ValueError as e:
            raise ValueError(f'parameter ranges: {e}') from None
        fo = {k.split('.', 1)[1]: v for k, v in p.items() if k.startswith('formation.')}
        try:
            formation = FormationGains(
                **{k: (tuple(v) if isinstance(v, list) else v) for k, v in fo.items()}
            )
        except ValueError as e:
            raise ValueError(f'parameter formation.*: {e}') from None
        pl = {k.split('.', 1)[1]: v for k, v in p.items() if k.startswith('platform.')}
        theta_scale = pl.pop('theta_scale')
        try:
            platform = PlatformGains(**pl)
        except ValueError as e:
            raise ValueError(f'parameter platform.*: {e}') from None
        self.law = FollowerLaw(
            p['params'],
            schedule,
            formation,
            platform,
            theta_scale,
            p['arm.q_hold'],
            p['arm.bandwidth'],
        )
        self.trigger = p['trigger']
        self.period_ns = int(round(self.period * 1e9))
        self._index = {n: i for i, n in enumerate(ACTUATED_JOINTS)}
        self._inbox = PeriodInbox(('joint_states', 'odom', 'leader'), self.period_ns)
        self._pub = self.create_publisher(JointEffortCommand, 'effort_command', qos.CONTROL)
        self.create_subscription(JointState, 'joint_states', self._on_js, qos.STATE)
        self.create_subscription(Odometry, 'odom', self._on_odom, qos.STATE)
        self.create_subscription(Odometry, p['leader_topic'], self._on_leader, qos.STATE)
        if self.trigger == 'timer':
            self.create_timer(self.period, self._on_timer)
        self.get_logger().info(
            f'follower {robot}: {p["params"]}, {len(schedule.ranges)} phase(s), period '
            f'{self.period} s, trigger {self.trigger}'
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
