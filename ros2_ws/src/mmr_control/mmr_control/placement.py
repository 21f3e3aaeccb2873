# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Where each robot stands at the start of a run: the one owner of the start placement.

Given the object's start pose and every robot's grasp ^oT_ic, each platform's heading is chosen
(given, or backing along the direction of travel) and the grasp is solved for the platform pose
and the arm angles (:meth:`mmr_control.model.MMRModel.solve_grasp_configuration`). The run's
bringup calls this once; the sim is given the solved placement in its world file and the
hardware node the platform poses as its ``<robot>.initial_pose``, so sim and lab start from the
same numbers. No rclpy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from mmr_control.model import MMRModel
from mmr_control.trajectory import ObjectTrajectory

__all__ = ['Placement', 'start_headings', 'start_placements', 'travel_heading']

#: Arm angles joint_2..joint_4 the grasp solver starts from (elbow up, wrist level) [rad];
#: joint_1 (the waist) starts turned towards the hand's approach direction.
_ARM_GUESS = (-0.78, 0.78, 0.0)


@dataclass(frozen=True)
class Placement:
    """One robot's start: platform pose and arm angles with the grasp frame on the object."""

    name: str
    base: tuple[float, float, float]  # x [m], y [m], φ [rad] in the world
    q_arm: tuple[float, ...]  # joint_1..joint_4 [rad]
    heading_given: float  # the heading solved for [rad]
    q_arm_guess: tuple[float, ...]  # where the solver started [rad]


def travel_heading(trajectory: ObjectTrajectory) -> float:
    """Direction [rad] in which the object starts to move (world xy), 0 if it does not."""
    # The first instant with a measurable velocity (point-to-point starts at rest).
    for t in (1e-3, 1e-2, 0.1, 0.5, 1.0):
        v = trajectory.sample(min(t, trajectory.duration)).dx[:2]
        if math.hypot(*v) > 1e-9:
            return math.atan2(v[1], v[0])
    return 0.0


def start_headings(trajectory: ObjectTrajectory, headings: Sequence[float | None]) -> list[float]:
    """Each robot's platform heading at the start [rad]: given, or backing along the travel.

    The arm stands at d behind the driven axle (docs/models.md). With the grasp held, the
    platform's heading is the one motion the grasp does not fix, and it behaves like the heading
    of a unicycle steered by an off-axle point: stable when that point leads the motion, unstable
    when it trails. Behind the axle it leads when the platform reverses, so by default the
    platforms face away from the travel direction and back along it.
    """
    default = travel_heading(trajectory) + math.pi
    default = math.atan2(math.sin(default), math.cos(default))
    return [default if h is None else float(h) for h in headings]


def start_placements(
    params: str,
    object_pose: Sequence[float],
    names: Sequence[str],
    grasps: Sequence[Sequence[float]],
    headings: Sequence[float],
) -> list[Placement]:
    """Solve every robot's grasp at the object's start pose.

    Parameters
    ----------
    params : str
        mmr_description parameter set of the robots.
    object_pose : sequence of 6 floats
        Object pose x y z [m] roll pitch yaw [rad] at t = 0.
    names : sequence of str
        Robot names, in order.
    grasps : sequence of 6-sequences
        ^oT_ic per robot: x y z [m] roll pitch yaw [rad] of the grasp frame in the object frame.
    headings : sequence of float
        Platform heading φ [rad] per robot (:func:`start_headings`).

    Raises
    ------
    ValueError
        If a grasp cannot be reached at its heading (the message names the robot).
    """
    model = MMRModel.from_parameter_set(params)
    x, y, z, roll, pitch, yaw = (float(v) for v in object_pose)
    oMo = pin.SE3(pin.rpy.rpyToMatrix(roll, pitch, yaw), np.array([x, y, z]))
    out = []
    for name, g, heading in zip(names, grasps, headings, strict=True):
        oMg = pin.SE3(pin.rpy.rpyToMatrix(*g[3:]), np.array(g[:3], dtype=float))
        approach = yaw + float(g[5])
        waist = math.atan2(math.sin(approach - heading), math.cos(approach - heading))
        guess = (waist, *_ARM_GUESS)
        try:
            base, q_arm = model.solve_grasp_configuration(
                oMo * oMg, np.array(guess), heading=heading
            )
        except ValueError as e:
            raise ValueError(f'{name}: grasp {list(g)} not reachable at the start: {e}') from None
        out.append(
            Placement(
                name,
                tuple(float(v) for v in base),
                tuple(float(v) for v in q_arm),
                float(heading),
                guess,
            )
        )
    return out
