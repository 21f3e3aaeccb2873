# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Node ``leader``: the virtual leader of Ch. 3 (a dynamic model of the robot on a trajectory).

It integrates :class:`mmr_control.formation.VirtualLeader` (the reduced dynamics (3.13) of a
Mob_ETS platform with its arm held, driven by a tracking law along the scenario's
:class:`~mmr_control.formation.LeaderTrajectory`) and publishes its state on ``/leader/odom``
exactly like a robot's ``odom`` (nav_msgs/Odometry, ``frame_id = world``, ``child_frame_id =
leader/base_link``, pose of the platform frame, twist in the platform frame, QoS
``qos.STATE``): the followers cannot tell it from a real leader.

Timing: under the sim's lockstep each ``/clock`` tick t_k = k·period advances the model to t_k
(deterministic: the state at step k depends on k only) and publishes the state stamped t_k and,
with ``lookahead`` = 1, also the state of t_{k+1}: the leader does not depend on the
followers, so its next state is known one period early and the followers need not wait for
this hop when the sim publishes step k+1 (they pair messages by stamp). A re-published tick
re-sends the same states. ``trigger: timer`` runs on a timer of the period
instead (wall or sim time).
"""

from __future__ import annotations

import math

from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from mmr_control.formation import VirtualLeader
from mmr_control.formation_config import FormationConfigError, FormationScenario
from mmr_control.model import MMRModel
from mmr_control.platform_vdc import composite_platform_params
from mmr_ros import qos
from mmr_ros.conversions import set_stamp_ns
from mmr_ros.node_main import spin_node

TRIGGERS = ('clock', 'timer')


def make_leader(sc: FormationScenario) -> VirtualLeader:
    """The virtual leader of a scenario: the followers' robot (arm held) as its dynamic model."""
    from mmr_description import WHEEL_JOINTS

    mmr = MMRModel.from_parameter_set(sc.params)
    body = composite_platform_params(mmr, sc.q_hold)
    m, izz, mcx = body.mass, body.izz, body.mcx
    Jw = 0.0
    for name in WHEEL_JOINTS:
        inertia = mmr.model.inertias[mmr.model.getJointId(name)]
        m += inertia.mass
        izz += inertia.mass * mmr.half_track**2
        Jw = max(Jw, float(inertia.inertia[2, 2]))
    return VirtualLeader(
        sc.trajectory(),
        mass=m,
        inertia=izz,
        com_x=mcx / m,
        wheel_radius=mmr.wheel_radius,
        half_track=mmr.half_track,
        wheel_inertia=Jw,
        gains=sc.leader_gains,
    )


class LeaderNode(Node):
    """Publishes the virtual leader's state (module docstring)."""

    def __init__(self) -> None:
        super().__init__('leader')
        for name, default, desc in (
            ('config_file', '', 'formation scenario YAML (config/formation_*.yaml)'),
            ('trigger', 'clock', f'when the model advances: {" | ".join(TRIGGERS)}'),
            ('frame_prefix', 'leader', 'child_frame_id is <frame_prefix>/base_link'),
            ('lookahead', 1, 'clock trigger: also publish the state this many periods ahead'),
        ):
            self.declare_parameter(name, default, ParameterDescriptor(description=desc))
        path = self.get_parameter('config_file').value
        if not path:
            raise ValueError('parameter config_file: required (the formation scenario YAML)')
        try:
            self.sc = FormationScenario.load(path)
        except FormationConfigError as e:
            raise ValueError(f'parameter config_file: {e}') from None
        self.trigger = self.get_parameter('trigger').value
        if self.trigger not in TRIGGERS:
            raise ValueError(f'parameter trigger: {self.trigger!r} is not one of {TRIGGERS}')
        self.child = f'{self.get_parameter("frame_prefix").value}/base_link'
        self.lookahead = int(self.get_parameter('lookahead').value)
        if self.lookahead not in (0, 1):
            raise ValueError(f'parameter lookahead: must be 0 or 1, got {self.lookahead}')
        self._states: dict[int, tuple] = {}
        self.period = self.sc.control_period
        self.period_ns = int(round(self.period * 1e9))
        self.leader = make_leader(self.sc)
        self.k = 0
        self._pub = self.create_publisher(Odometry, 'odom', qos.STATE)
        if self.trigger == 'clock':
            self.create_subscription(Clock, '/clock', self._on_clock, qos.CLOCK)
        else:
            self.create_timer(self.period, self._on_timer)
        self.get_logger().info(
            f'virtual leader {self.sc.name}: {self.sc.leader_start} -> {self.sc.leader_end} in '
            f'{self.sc.leader_duration} s, mass {self.leader.m:.3f} kg, period {self.period} s'
        )

    def _advance_to(self, k: int) -> None:
        while self.k < k:
            self.leader.step(self.period)
            self.k += 1

    def _on_clock(self, msg: Clock) -> None:
        k = int(round((msg.clock.sec * 1_000_000_000 + msg.clock.nanosec) / self.period_ns))
        if k < self.k - 2:
            return  # an old tick (the model does not run backwards)
        for j in range(k, k + self.lookahead + 1):
            self._publish(j)

    def _state(self, k: int) -> tuple:
        if k not in self._states:
            self._advance_to(k)
            self._states[k] = (self.leader.pose.copy(), self.leader.u.copy())
            for old in [j for j in self._states if j < k - 2]:
                del self._states[old]
        return self._states[k]

    def _on_timer(self) -> None:
        self._publish(self.k + 1)

    def _publish(self, k: int) -> None:
        pose, u = self._state(k)
        od = Odometry()
        set_stamp_ns(od.header, k * self.period_ns)
        od.header.frame_id = 'world'
        od.child_frame_id = self.child
        x, y, phi = (float(v) for v in pose)
        od.pose.pose.position.x, od.pose.pose.position.y = x, y
        od.pose.pose.orientation.z = math.sin(0.5 * phi)
        od.pose.pose.orientation.w = math.cos(0.5 * phi)
        od.twist.twist.linear.x = float(u[0])
        od.twist.twist.angular.z = float(u[1])
        self._pub.publish(od)


def main(args=None) -> None:
    spin_node(LeaderNode, 'leader', args)


if __name__ == '__main__':
    main()
