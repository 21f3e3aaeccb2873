# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Where each robot stands at the start of a run: the one owner of the start placement.

Given the object's start pose and every robot's grasp ^oT_ic, each platform's heading is chosen
(given, or backing along its own hand's start of travel) and the grasp is solved for the
platform pose and the arm angles (:meth:`mmr_control.model.MMRModel.solve_grasp_configuration`).
The run's bringup calls this once; the sim is given the solved placement in its world file and
the hardware node the platform poses as its ``<robot>.initial_pose``, so sim and lab start from
the same numbers. No rclpy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from mmr_control.feasibility import (
    check_robot,
    first_overlap,
    grasp_twist,
    overlap_message,
    pair_overlap,
    platform_footprint,
)
from mmr_control.model import MMRModel
from mmr_control.trajectory import ObjectTrajectory

__all__ = [
    'Placement',
    'feasible_start_placements',
    'start_headings',
    'start_placements',
    'start_velocities',
    'travel_heading',
]

#: Arm angles joint_2..joint_4 the grasp solver starts from (elbow up, wrist level) [rad];
#: joint_1 (the waist) starts turned towards the hand's approach direction.
_ARM_GUESS = (-0.78, 0.78, 0.0)
#: The other stance :func:`feasible_start_placements` tries: the arm folded, the platform nearer.
_ARM_GUESS_FOLDED = (-1.5, 1.5, 0.0)


@dataclass(frozen=True)
class Placement:
    """One robot's start: platform pose and arm angles with the grasp frame on the object."""

    name: str
    base: tuple[float, float, float]  # x [m], y [m], φ [rad] in the world
    q_arm: tuple[float, ...]  # joint_1..joint_4 [rad]
    heading_given: float  # the heading solved for [rad]
    q_arm_guess: tuple[float, ...]  # where the solver started [rad]


def travel_heading(trajectory: ObjectTrajectory, point: Sequence[float] = (0.0, 0.0)) -> float:
    """Direction [rad] in which a point fixed to the object starts to move (world xy), 0 if it
    does not: the object's origin by default, else ``point`` = (x, y) in the object frame [m].

    The point moves at v + β̇ ẑ × (R_z(β) p): the object's travel plus its rotation about its
    origin, so with the object turning each grasp point starts its own way.
    """
    # The first instant with a measurable velocity (point-to-point starts at rest).
    px, py = (float(c) for c in point[:2])
    for t in (1e-3, 1e-2, 0.1, 0.5, 1.0):
        s = trajectory.sample(min(t, trajectory.duration))
        c, sn = math.cos(s.x[3]), math.sin(s.x[3])
        rx, ry = c * px - sn * py, sn * px + c * py  # R_z(β) p in the world
        v = (s.dx[0] - s.dx[3] * ry, s.dx[1] + s.dx[3] * rx)
        if math.hypot(*v) > 1e-9:
            return math.atan2(v[1], v[0])
    return 0.0


def start_headings(
    trajectory: ObjectTrajectory,
    headings: Sequence[float | None],
    grasps: Sequence[Sequence[float]] | None = None,
) -> list[float]:
    """Each robot's platform heading at the start [rad]: given, or backing along the travel of
    its own hand.

    The arm stands at d behind the driven axle (docs/models.md). With the grasp held, the
    platform's heading is the one motion the grasp does not fix, and it behaves like the heading
    of a unicycle steered by an off-axle point: stable when that point leads the motion, unstable
    when it trails. Behind the axle it leads when the platform reverses, so by default each
    platform faces away from the direction its hand starts to move in (:func:`travel_heading`
    of its grasp point, ``grasps[i][:2]`` in the object frame) and backs along it. For an object
    that starts without turning every hand moves as the object does; for one that turns, the
    object's own travel would leave some platform trailing (ch5_sim1: one robot 133° off).
    """
    if grasps is None:
        grasps = [(0.0, 0.0)] * len(headings)
    out = []
    for h, g in zip(headings, grasps, strict=True):
        if h is None:
            h = travel_heading(trajectory, g[:2]) + math.pi
            h = math.atan2(math.sin(h), math.cos(h))
        out.append(float(h))
    return out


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
    return [
        _solve(model, object_pose, name, g, heading, _ARM_GUESS)
        for name, g, heading in zip(names, grasps, headings, strict=True)
    ]


def _solve(
    model: MMRModel,
    object_pose: Sequence[float],
    name: str,
    g: Sequence[float],
    heading: float,
    arm_guess: Sequence[float],
) -> Placement:
    x, y, z, roll, pitch, yaw = (float(v) for v in object_pose)
    oMo = pin.SE3(pin.rpy.rpyToMatrix(roll, pitch, yaw), np.array([x, y, z]))
    oMg = pin.SE3(pin.rpy.rpyToMatrix(*g[3:]), np.array(g[:3], dtype=float))
    approach = yaw + float(g[5])
    waist = math.atan2(math.sin(approach - heading), math.cos(approach - heading))
    guess = (waist, *arm_guess)
    try:
        base, q_arm = model.solve_grasp_configuration(oMo * oMg, np.array(guess), heading=heading)
    except ValueError as e:
        raise ValueError(f'{name}: grasp {list(g)} not reachable at the start: {e}') from None
    return Placement(
        name,
        tuple(float(v) for v in base),
        tuple(float(v) for v in q_arm),
        float(heading),
        guess,
    )


def feasible_start_placements(
    params: str,
    trajectory: ObjectTrajectory,
    names: Sequence[str],
    grasps: Sequence[Sequence[float]],
    headings: Sequence[float | None],
    *,
    model: MMRModel | None = None,
) -> tuple[list[Placement], list[str]]:
    """Every robot's start, checked along the whole trajectory (:mod:`mmr_control.feasibility`).

    Per robot, in order: the default start (:func:`start_headings`, the arm's usual stance);
    the arm folded with the platform nearer; then, only where the scenario gives no heading,
    both stances with the platform turned by π. A robot's start is feasible when from it the
    robot can follow the object's desired motion to the end; the team's, when besides no two
    platforms overlap along the way (:func:`~mmr_control.feasibility.first_overlap`). The first
    feasible combination in that order (robot 1's choice varying slowest) is chosen.

    Returns
    -------
    (placements, notes)
        The chosen starts, and one line per robot that did not get its default start.

    Raises
    ------
    ValueError
        If some robot has no feasible start (the message names the robot and, for its default
        start, when and why it fails), or no combination keeps the platforms apart.
    """
    model = model or MMRModel.from_parameter_set(params)
    default = start_headings(trajectory, headings, grasps)
    x0 = trajectory.start().x
    pose = [float(x0[0]), float(x0[1]), float(x0[2]), 0.0, 0.0, float(x0[3])]
    # Per robot: its feasible starts in order of preference [(label, placement, track)], and
    # why the ones before each failed.
    options: list[list[tuple[str, Placement, list]]] = []
    failures: list[list[str]] = []
    for name, g, h, given in zip(names, grasps, default, headings, strict=True):
        turned = math.atan2(math.sin(h + math.pi), math.cos(h + math.pi))
        tries = [(h, _ARM_GUESS, 'default'), (h, _ARM_GUESS_FOLDED, 'arm folded')]
        if given is None:
            tries += [
                (turned, _ARM_GUESS, 'platform turned by pi'),
                (turned, _ARM_GUESS_FOLDED, 'platform turned by pi, arm folded'),
            ]
        mine, why = [], []
        for heading, guess, label in tries:
            try:
                placement = _solve(model, pose, name, g, heading, guess)
            except ValueError as e:
                why.append(f'{label}: {e}')
                continue
            track: list = []
            problem = check_robot(model, trajectory, name, g, placement, track=track)
            if problem is None:
                mine.append((label, placement, track))
            else:
                why.append(f'{label}: {problem}')
        if not mine:
            raise ValueError(
                f'{name}: no start from which it can follow the trajectory; ' + '; '.join(why)
            )
        options.append(mine)
        failures.append(why)
    footprint = platform_footprint(params)
    chosen = _apart(footprint, list(names), options)
    # (a string: the message of the first overlap, no combination keeps them apart)
    if isinstance(chosen, str):
        raise ValueError(
            "no combination of the robots' feasible starts keeps their platforms apart; with "
            f"each robot's first feasible start: {chosen}"
        )
    notes = []
    for i, (name, (label, _, _), why) in enumerate(zip(names, chosen, failures, strict=True)):
        if label == 'default':
            continue
        reason = next((w for w in why if w.startswith('default:')), None)
        if reason is None and options[i][0][0] == 'default':  # feasible alone: it overlaps
            mine = options[i][0][2]
            for j, (_, _, theirs) in enumerate(chosen):
                hit = pair_overlap(footprint, mine, theirs) if j != i else None
                if hit is not None:
                    reason = f'default: {overlap_message([name, names[j]], hit)}'
                    break
        notes.append(f'{name}: start {label} ({reason})')
    return [placement for _, placement, _ in chosen], notes


#: Most partial combinations :func:`_apart` visits before it gives up.
_MAX_VISITS = 20000


def _apart(footprint, names, options):
    """The first combination of ``options`` (robot 1's choice varying slowest) whose platforms
    stay apart, depth first, a robot's option dropped as soon as it meets one chosen before
    it; or, where none, the message of the first overlap of every robot's first option."""
    cache: dict = {}

    def clear(i, a, j, b):
        key = (i, a, j, b)
        if key not in cache:
            cache[key] = pair_overlap(footprint, options[i][a][2], options[j][b][2])
        return cache[key] is None

    visits = 0
    stack: list[int] = []

    def search(i):
        nonlocal visits
        if i == len(options):
            return True
        for a in range(len(options[i])):
            visits += 1
            if visits > _MAX_VISITS:
                raise ValueError(
                    f'the start search gave up after {_MAX_VISITS} partial combinations of '
                    f'{len(options)} robots: give the platforms a heading in the scenario'
                )
            if all(clear(j, b, i, a) for j, b in enumerate(stack)):
                stack.append(a)
                if search(i + 1):
                    return True
                stack.pop()
        return False

    if search(0):
        return [options[i][a] for i, a in enumerate(stack)]
    first = first_overlap(footprint, names, [o[0][2] for o in options])
    return str(first)


def start_velocities(
    params: str,
    trajectory: ObjectTrajectory,
    grasps: Sequence[Sequence[float]],
    starts: Sequence[Placement],
    *,
    model: MMRModel | None = None,
) -> tuple[list[float], list[tuple[list[float], list[float]]]]:
    """The team already moving as the trajectory asks at t = 0 (a run that starts in motion).

    The object's twist is the trajectory's ẋ_od(0); each robot's η follows from its hand held
    on the object, η = J⁻¹ ^TicV^d (4.9), as :mod:`mmr_control.feasibility` integrates it; the
    platform's (v, ω) from its wheel rates (inverse of (3.2)).

    Returns
    -------
    (object_twist, robots)
        ``[vx, vy, vz, ωx, ωy, ωz]`` of the object frame's origin in the world [m/s, rad/s];
        per robot ``([v, ω], joint rates in mmr_description.ACTUATED_JOINTS order)``.
    """
    model = model or MMRModel.from_parameter_set(params)
    sample = trajectory.sample(0.0)
    dx = np.asarray(sample.dx, dtype=float)
    twist = [float(dx[0]), float(dx[1]), float(dx[2]), 0.0, 0.0, float(dx[3])]
    out = []
    for g, p in zip(grasps, starts, strict=True):
        q = model.configuration(p.base, (0.0, 0.0, *p.q_arm))
        J, oMf = model.grasp_jacobian_and_placement(q)
        oMg = pin.SE3(pin.rpy.rpyToMatrix(*g[3:]), np.array(g[:3], dtype=float))
        eta = np.linalg.solve(J, grasp_twist(sample, oMg, oMf.rotation))
        v, w = model.wheel_rates_to_unicycle(eta[:2])
        out.append(([float(v), float(w)], [float(e) for e in eta]))
    return twist, out
