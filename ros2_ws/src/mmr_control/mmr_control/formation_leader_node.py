# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Node ``leader``: the virtual leader of Ch. 3 (a dynamic model of the robot on a trajectory).

It integrates :class:`mmr_control.formation.VirtualLeader` (the reduced dynamics (3.13) of a
Mob_ETS platform with its arm held, driven by a tracking law along the
:class:`~mmr_control.formation.LeaderTrajectory` of its ``trajectory.*`` parameters) and publishes
its state on ``/leader/odom`` exactly like a robot's ``odom`` (nav_msgs/Odometry, ``frame_id =
world``, ``child_frame_id = leader/base_link``, pose of the platform frame, twist in the platform
frame, QoS ``qos.STATE``): the followers cannot tell it from a real leader.

Parameters: ``leader_params.yaml`` beside this file (a run's bringup writes them into
``DIR/params.yaml``); a bad value exits 1 with one line ``leader: parameter …``.

Timing: under the sim's lockstep each ``/clock`` tick t_k = k·period advances the model to t_k
(deterministic: the state at step k depends on k only) and publishes the state stamped t_k and,
with ``lookahead`` = 1, also the state of t_{k+1}: the leader does not depend on the
followers, so its next state is known one period early and the followers need not wait for
this hop when the sim publishes step k+1 (they pair messages by stamp). A re-published tick
re-sends the same states. ``trigger: timer`` runs on a timer of the period instead (wall or sim
time).

Status (the part the coordinator plays in a transport run): ``status`` (``/leader/status``,
``mmr_msgs/CoordinatorStatus``, every ``status_period`` of wall time) with the phase ``waiting``
(``auto_start`` false, until ``start`` (``/leader/start``, std_srvs/Trigger) is called: nothing
is published and the lockstep sim holds step 0), ``running``, then ``finished`` once the
leader's time reaches ``duration``; ``elapsed`` is the leader's time t_k since step 0 [s].
"""

from __future__ import annotations

import math
from pathlib import Path

import rclpy.clock
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from mmr_control.formation import LeaderTrajectory, VirtualLeader
from mmr_control.model import MMRModel
from mmr_control.node_config import VALIDATORS
from mmr_control.platform_vdc import composite_platform_params
from mmr_msgs.msg import CoordinatorStatus
from mmr_ros import qos
from mmr_ros.conversions import set_stamp_ns
from mmr_ros.node_main import spin_node
from mmr_ros.param_spec import load_spec
from mmr_ros.params import declare

SPEC = Path(__file__).with_name('leader_params.yaml')


def make_leader(
    params: str, q_hold, trajectory: LeaderTrajectory, gains: dict | None = None
) -> VirtualLeader:
    """The virtual leader: the followers' robot (parameter set ``params``, arm held at
    ``q_hold`` [rad]) as its dynamic model, on ``trajectory``."""
    from mmr_description import WHEEL_JOINTS

    mmr = MMRModel.from_parameter_set(params)
    body = composite_platform_params(mmr, q_hold)
    m, izz, mcx = body.mass, body.izz, body.mcx
    Jw = 0.0
    for name in WHEEL_JOINTS:
        inertia = mmr.model.inertias[mmr.model.getJointId(name)]
        m += inertia.mass
        izz += inertia.mass * mmr.half_track**2
        Jw = max(Jw, float(inertia.inertia[2, 2]))
    return VirtualLeader(
        trajectory,
        mass=m,
        inertia=izz,
        com_x=mcx / m,
        wheel_radius=mmr.wheel_radius,
        half_track=mmr.half_track,
        wheel_inertia=Jw,
        gains=gains,
    )


class LeaderNode(Node):
    """Publishes the virtual leader's state (module docstring)."""

    def __init__(self) -> None:
        super().__init__('leader')
        p = declare(self, load_spec(SPEC, 'leader'), VALIDATORS)
        try:
            trajectory = LeaderTrajectory(
                tuple(p['trajectory.start']),
                tuple(p['trajectory.end']),
                p['trajectory.duration'],
                p['trajectory.periods'],
            )
        except ValueError as e:
            raise ValueError(f'parameter trajectory.*: {e}') from None
        self.trigger = p['trigger']
        self.child = f'{p["frame_prefix"]}/base_link'
        self.lookahead = int(p['lookahead'])
        self.scenario = p['scenario_name']
        self._states: dict[int, tuple] = {}
        self.period = p['control_period']
        self.period_ns = int(round(self.period * 1e9))
        self.k_end = int(round(p['duration'] / self.period))
        gains = {k.split('.', 1)[1]: v for k, v in p.items() if k.startswith('gains.')}
        self.leader = make_leader(p['params'], p['q_hold'], trajectory, gains)
        self.k = 0
        self.k_published = -1
        self._started = bool(p['auto_start'])
        self._pub = self.create_publisher(Odometry, 'odom', qos.STATE)
        self._pub_status = self.create_publisher(CoordinatorStatus, 'status', qos.STATUS)
        self.create_service(Trigger, 'start', self._srv_start)
        if self.trigger == 'clock':
            self.create_subscription(Clock, '/clock', self._on_clock, qos.CLOCK)
        else:
            self.create_timer(self.period, self._on_timer)
        # Status on the wall clock: it goes on while the sim holds a step.
        self.create_timer(p['status_period'], self._publish_status, clock=rclpy.clock.Clock())
        self.get_logger().info(
            f'virtual leader {self.scenario}: {tuple(p["trajectory.start"])} -> '
            f'{tuple(p["trajectory.end"])} in {p["trajectory.duration"]} s, mass '
            f'{self.leader.m:.3f} kg, period {self.period} s'
        )

    @property
    def phase(self) -> str:
        if not self._started:
            return 'waiting'
        return 'finished' if self.k_published >= self.k_end else 'running'

    def _srv_start(self, _req, res):
        self._started = True
        res.success, res.message = True, 'starting'
        return res

    def _publish_status(self) -> None:
        m = CoordinatorStatus()
        m.header.stamp = self.get_clock().now().to_msg()
        m.phase = self.phase
        m.scenario = self.scenario
        m.elapsed = max(self.k_published, 0) * self.period
        m.duration = self.k_end * self.period
        self._pub_status.publish(m)

    def _advance_to(self, k: int) -> None:
        while self.k < k:
            self.leader.step(self.period)
            self.k += 1

    def _on_clock(self, msg: Clock) -> None:
        if not self._started:
            return
        k = int(round((msg.clock.sec * 1_000_000_000 + msg.clock.nanosec) / self.period_ns))
        if k < self.k - 2:
            return  # an old tick (the model does not run backwards)
        for j in range(k, k + self.lookahead + 1):
            self._publish(j)
        self.k_published = max(self.k_published, k)

    def _state(self, k: int) -> tuple:
        if k not in self._states:
            self._advance_to(k)
            self._states[k] = (self.leader.pose.copy(), self.leader.u.copy())
            for old in [j for j in self._states if j < k - 2]:
                del self._states[old]
        return self._states[k]

    def _on_timer(self) -> None:
        if not self._started:
            return
        self._publish(self.k + 1)
        self.k_published = self.k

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
