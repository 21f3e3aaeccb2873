# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The ``state_publisher`` node: ``/robot_description``, ``/tf_static`` and ``/tf`` of the team,
what robot_state_publisher does for one robot (it is not installable from PyPI; a full ROS
install may use it instead, docs/viewing.md).

- ``/robot_description`` (std_msgs/String, latched): :func:`mmr_control.tf_tree.team_description`,
  every robot with its prefix and the object, under ``world``.
- ``/tf_static`` (latched): the fixed joints (each grasp frame on its last arm link; on the
  hardware, ``world → <robot>/odom``).
- ``/tf`` at ``rate`` [Hz] of wall time: each robot's wheel and arm joints from its newest
  ``joint_states``, its platform from its newest ``odom`` (``world`` or ``<robot>/odom`` →
  ``<robot>/base_link``) and the object from ``/object/state``, each stamped like the message
  it comes from; only while ``/tf`` has a subscriber (a viewer, the recorder): without one it
  does not even read the state topics. A viewer needs tens of hertz, not the 200–500 Hz of the
  state topics: the inputs are not subscribed with callbacks but sampled at ``rate`` (a depth-1
  reader on a node of its own that is never spun), so the node costs no Python per state
  message.

Every input is checked: a message with a wrong frame, non-finite or unknown joints, or a zero
quaternion is not used (counted and logged once per topic and reason).

    ros2 run mmr_bringup state_publisher --ros-args -p robots:="[mmr1, mmr2]" -p params:=thesis_sim
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from mmr_control.node_config import VALIDATORS
from mmr_control.rotations import matrix_to_quat
from mmr_control.tf_tree import team_description, tree_joints
from mmr_description import BASE_LINK, OBJECT_LINK, WORLD_FRAME, odom_frame
from mmr_msgs.msg import ObjectState
from mmr_ros import qos
from mmr_ros.node_main import spin_node
from mmr_ros.param_spec import load_spec
from mmr_ros.params import declare

__all__ = ['StatePublisherNode', 'main']


def _transform(parent: str, child: str, stamp, T: np.ndarray) -> TransformStamped:
    t = TransformStamped()
    t.header.frame_id = parent
    t.header.stamp = stamp
    t.child_frame_id = child
    tr = t.transform.translation
    tr.x, tr.y, tr.z = (float(v) for v in T[:3, 3])
    ro = t.transform.rotation
    ro.x, ro.y, ro.z, ro.w = (float(v) for v in matrix_to_quat(T[:3, :3]))
    return t


def _pose_transform(parent: str, child: str, stamp, pose) -> TransformStamped | None:
    """The transform of a geometry_msgs/Pose, or None if it is not finite or not a rotation."""
    p, o = pose.position, pose.orientation
    values = (p.x, p.y, p.z, o.x, o.y, o.z, o.w)
    if not all(math.isfinite(v) for v in values):
        return None
    norm = math.sqrt(o.x * o.x + o.y * o.y + o.z * o.z + o.w * o.w)
    if not norm > 1e-6:
        return None
    t = TransformStamped()
    t.header.frame_id = parent
    t.header.stamp = stamp
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = values[:3]
    r = t.transform.rotation
    r.x, r.y, r.z, r.w = (v / norm for v in values[3:])
    return t


class StatePublisherNode(Node):
    """Publishes the team's description and transforms (module doc)."""

    def __init__(self, **kwargs) -> None:
        super().__init__('state_publisher', **kwargs)
        spec = load_spec(Path(__file__).with_name('state_publisher_params.yaml'), 'state_publisher')
        p = declare(self, spec, VALIDATORS)
        self.robots: list[str] = list(p['robots'])
        for r in self.robots:
            if not r or '/' in r or not r.replace('_', '').isalnum():
                raise ValueError(
                    f'parameter robots: {r!r} is not a robot name (letters, digits, _)'
                )
        if len(set(self.robots)) != len(self.robots):
            raise ValueError(f'parameter robots: names repeat in {self.robots}')
        self.odom_frames: bool = p['odom_frames']
        self.description = team_description(
            p['params'], self.robots, with_object=p['object'], odom_frames=self.odom_frames
        )
        joints = tree_joints(self.description)
        #: per robot: unprefixed joint name (as on joint_states) -> TreeJoint
        self._movable = [
            {j.name[len(r) + 1 :]: j for j in joints if j.movable and j.name.startswith(f'{r}/')}
            for r in self.robots
        ]
        #: Messages not used, per (topic, reason).
        self.rejected: dict[tuple[str, str], int] = {}
        self.published = 0

        self.create_publisher(String, '/robot_description', qos.LATCHED).publish(
            String(data=self.description)
        )
        stamp = Time()  # tf2 takes static transforms as valid at every time
        static = [
            _transform(j.parent, j.child, stamp, j.transform()) for j in joints if j.kind == 'fixed'
        ]
        self.create_publisher(TFMessage, '/tf_static', qos.LATCHED).publish(
            TFMessage(transforms=static)
        )
        self._pub_tf = self.create_publisher(TFMessage, '/tf', qos.TF)

        # The sampled inputs live on a node no executor spins: their readers keep the newest
        # sample, taken once per tick.
        # Not renamed by this process's `-r __node:=` (use_global_arguments): one name each.
        self._sampler = Node(
            'state_publisher_sampler',
            context=self.context,
            use_global_arguments=False,
            start_parameter_services=False,
            enable_rosout=False,
        )
        self._with_object: bool = p['object']
        self._js: list = []  # the readers exist only while /tf has a subscriber (_tick)
        self._odom: list = []
        self._obj = None
        self._last: dict[str, object] = {}
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / p['rate'], self._tick, clock=steady)
        self.get_logger().info(
            f'/robot_description and /tf of {", ".join(self.robots)} ({p["params"]}'
            f'{", odom frames" if self.odom_frames else ""}) at {p["rate"]:g} Hz'
        )

    def _reader(self, msg_type, topic: str):
        return self._sampler.create_subscription(msg_type, topic, lambda _msg: None, qos.LATEST)

    def _open_readers(self) -> None:
        self._js = [self._reader(JointState, f'/{r}/joint_states') for r in self.robots]
        self._odom = [self._reader(Odometry, f'/{r}/odom') for r in self.robots]
        if self._with_object:
            self._obj = self._reader(ObjectState, '/object/state')

    def _close_readers(self) -> None:
        for sub in [*self._js, *self._odom, *([self._obj] if self._obj else [])]:
            self._sampler.destroy_subscription(sub)
        self._js, self._odom, self._obj = [], [], None

    def _newest(self, sub):
        """The newest sample of ``sub`` since the last tick, else the one used then."""
        taken = None
        with sub.handle:
            while True:  # depth 1: at most one, but drain whatever is queued
                got = sub.handle.take_message(sub.msg_type, False)
                if got is None:
                    break
                taken = got[0]
        if taken is not None:
            self._last[sub.topic_name] = taken
            return taken, True
        return self._last.get(sub.topic_name), False

    def _reject(self, topic: str, reason: str) -> None:
        key = (topic, reason)
        self.rejected[key] = self.rejected.get(key, 0) + 1
        if self.rejected[key] == 1:
            self.get_logger().warning(f'{topic}: {reason}: not used for /tf')

    def _tick(self) -> None:
        if self._pub_tf.get_subscription_count() == 0:
            # Nobody views (a --no-record run without --live): no readers, no transforms.
            # Measured in real time on ch4_exp: the node took 21 % of a core building a /tf
            # nobody read, and 14 % with only its readers receiving the 200 Hz state topics.
            if self._js:
                self._close_readers()
            return
        if not self._js:
            self._open_readers()  # sampled from the next tick on
            return
        out: list[TransformStamped] = []
        for i, r in enumerate(self.robots):
            js, fresh = self._newest(self._js[i])
            if js is not None and fresh:
                out += self._joints(i, js)
            od, fresh = self._newest(self._odom[i])
            if od is not None and fresh:
                t = self._platform(r, od)
                if t is not None:
                    out.append(t)
        if self._obj is not None:
            obj, fresh = self._newest(self._obj)
            if obj is not None and fresh:
                if obj.header.frame_id != WORLD_FRAME:
                    self._reject('/object/state', f'frame {obj.header.frame_id!r} is not world')
                else:
                    t = _pose_transform(WORLD_FRAME, OBJECT_LINK, obj.header.stamp, obj.pose)
                    if t is None:
                        self._reject('/object/state', 'non-finite pose or zero quaternion')
                    else:
                        out.append(t)
        if out:
            self._pub_tf.publish(TFMessage(transforms=out))
            self.published += 1

    def _joints(self, i: int, js: JointState) -> list[TransformStamped]:
        topic = f'/{self.robots[i]}/joint_states'
        movable = self._movable[i]
        if len(js.position) != len(js.name):
            self._reject(topic, 'name and position lengths differ')
            return []
        out = []
        for name, q in zip(js.name, js.position, strict=True):
            j = movable.get(name)
            if j is None:
                self._reject(topic, f'unknown joint {name!r}')
                return []
            if not math.isfinite(q):
                self._reject(topic, f'non-finite position of {name!r}')
                return []
            out.append(_transform(j.parent, j.child, js.header.stamp, j.transform(q)))
        return out

    def _platform(self, robot: str, od: Odometry) -> TransformStamped | None:
        topic = f'/{robot}/odom'
        parent = odom_frame(robot) if self.odom_frames else WORLD_FRAME
        child = f'{robot}/{BASE_LINK}'
        if od.header.frame_id != parent or od.child_frame_id != child:
            self._reject(
                topic,
                f'frames {od.header.frame_id!r} -> {od.child_frame_id!r}, expected '
                f'{parent!r} -> {child!r}',
            )
            return None
        t = _pose_transform(parent, child, od.header.stamp, od.pose.pose)
        if t is None:
            self._reject(topic, 'non-finite pose or zero quaternion')
        return t

    def destroy_node(self) -> None:
        self._sampler.destroy_node()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run mmr_bringup state_publisher``."""
    spin_node(StatePublisherNode, 'state_publisher', args)


if __name__ == '__main__':
    main()
