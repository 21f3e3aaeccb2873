# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Messages ↔ arrays, for the thin nodes (one place for each conversion)."""

from __future__ import annotations

import array
import math

import numpy as np
import pinocchio as pin

__all__ = [
    'stamp_ns',
    'set_stamp_ns',
    'set_time_ns',
    'pose_to_se3',
    'se3_to_pose',
    'pq_to_pose',
    'twist_to_array',
    'array_to_twist',
    'array_to_accel',
    'wrench_to_array',
    'array_to_wrench',
    'yaw_of_quaternion',
    'joint_arrays',
    'float64_sequence',
]


def stamp_ns(header) -> int:
    """Header stamp as integer nanoseconds (exact: lockstep pairs messages by it)."""
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def set_stamp_ns(header, ns: int) -> None:
    """Set a header's stamp to integer nanoseconds."""
    set_time_ns(header.stamp, ns)


def set_time_ns(time, ns: int) -> None:
    """Set a ``builtin_interfaces/Time`` (a stamp, ``/clock``) to integer nanoseconds."""
    time.sec, time.nanosec = divmod(int(ns), 1_000_000_000)


def pose_to_se3(pose) -> pin.SE3:
    o, p = pose.orientation, pose.position
    q = pin.Quaternion(o.w, o.x, o.y, o.z)
    q.normalize()
    return pin.SE3(q.matrix(), np.array([p.x, p.y, p.z]))


def se3_to_pose(M: pin.SE3, pose) -> None:
    q = pin.Quaternion(M.rotation)
    pq_to_pose(M.translation, (q.x, q.y, q.z, q.w), pose)


# The setters below take the floats of one ``tolist()`` (the values ``float(x)`` gives, without
# a generator per field: they run for every message of every control period).
def pq_to_pose(p, q, pose) -> None:
    """A geometry_msgs Pose from a position (3,) [m] and a quaternion (x, y, z, w)."""
    pos, o = pose.position, pose.orientation
    pos.x, pos.y, pos.z = np.asarray(p, dtype=float).tolist()
    o.x, o.y, o.z, o.w = np.asarray(q, dtype=float).tolist()


def twist_to_array(tw) -> np.ndarray:
    """geometry_msgs Twist/Accel → (6,) [linear; angular]."""
    return np.array(
        [tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z]
    )


def array_to_twist(v: np.ndarray, tw) -> None:
    """(6,) [linear; angular] → geometry_msgs Twist/Accel."""
    lin, ang = tw.linear, tw.angular
    lin.x, lin.y, lin.z, ang.x, ang.y, ang.z = np.asarray(v, dtype=float).tolist()


array_to_accel = array_to_twist


def wrench_to_array(w) -> np.ndarray:
    """geometry_msgs Wrench → (6,) [force; torque]."""
    return np.array([w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z])


def array_to_wrench(f: np.ndarray, w) -> None:
    """(6,) [force; torque] → geometry_msgs Wrench."""
    force, torque = w.force, w.torque
    force.x, force.y, force.z, torque.x, torque.y, torque.z = np.asarray(f, dtype=float).tolist()


def yaw_of_quaternion(o) -> float:
    """Yaw [rad] of a geometry_msgs Quaternion (rotation about world z for a level platform)."""
    return math.atan2(2.0 * (o.w * o.z + o.x * o.y), 1.0 - 2.0 * (o.y * o.y + o.z * o.z))


def joint_arrays(
    js, index: dict[str, int], names: list[str] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Positions [rad] and rates [rad/s] of a sensor_msgs JointState, in the order of ``index``
    (joint name → slot, e.g. ACTUATED_JOINTS); joints not in ``index`` are ignored, missing ones 0.

    ``names``: ``list(index)``, if the caller keeps it: a state whose names are exactly those
    (the sim's and the hw node's) is then copied whole instead of joint by joint (same values).
    """
    if (
        names is not None
        and js.name == names
        and len(js.position) == len(names)
        and len(js.velocity) == len(names)
    ):
        return np.array(js.position, dtype=float), np.array(js.velocity, dtype=float)
    q = np.zeros(len(index))
    qd = np.zeros(len(index))
    for name, pos, vel in zip(js.name, js.position, js.velocity, strict=False):
        i = index.get(name)
        if i is not None:
            q[i], qd[i] = pos, vel
    return q, qd


def float64_sequence(x: np.ndarray) -> array.array:
    """An array as the ``array.array('d')`` a ``float64[]`` message field holds.

    The generated setter takes it as it is; a list of floats is checked value by value (type and
    range), which for a hundred values costs more than the control law.
    """
    return array.array('d', np.ascontiguousarray(x, dtype=float).tobytes())
