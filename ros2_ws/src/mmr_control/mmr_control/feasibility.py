# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Can the team follow the object's trajectory from its start configuration? Checked before a run.

Each robot's hand is held on the object (^oT_ic), so along the desired trajectory its motion is
fixed: η = J⁻¹ ^TicV^d, with J the 6×6 grasp Jacobian of (4.9) (Remark 7.1: non-redundant). The
one motion the grasp does not fix is the platform heading (the configuration has 7 coordinates,
η 6): it follows from integrating η, and it runs away where the arm's mount trails the motion
(docs/control.md). This module integrates that kinematics along the whole trajectory, every
robot from its start :class:`~mmr_control.placement.Placement`, with a little pose feedback
(closed-loop inverse kinematics) so the numerical drift stays small, and reports the first
instant a robot leaves what it can do: an arm joint beyond its limit, a joint or wheel rate
beyond its limit, the grasp Jacobian near singular, or the hand unable to follow; and, for the
team, the first instant two platforms' footprints (chassis, wheels and casters: the rectangle of
:func:`platform_footprint`) come closer than PLATFORM_CLEARANCE. It is the desired motion, not
the controlled one: a trajectory it refuses cannot be carried by any law; one it passes can
still be lost by a law. Not checked: an arm against another robot, the object against a
platform. No rclpy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from mmr_control.model import MMRModel
from mmr_control.rotations import rot_z
from mmr_control.spatial import cross
from mmr_control.trajectory import ObjectTrajectory
from mmr_description import ACTUATED_JOINTS, ARM_JOINTS, parameters

__all__ = [
    'Infeasible',
    'check_robot',
    'check_trajectory',
    'first_overlap',
    'grasp_twist',
    'overlap_message',
    'pair_overlap',
    'platform_footprint',
    'PLATFORM_CLEARANCE',
    'CHECK_STEP',
    'MIN_SIGMA',
    'MAX_POSE_ERROR',
]

#: Integration step of the check [s].
CHECK_STEP = 0.05
#: Gain of the pose feedback that keeps the integrated hand on its desired pose [1/s].
_K_POSE = 10.0
#: Smallest singular value of the grasp Jacobian counted as reachable [m or rad per unit of η].
MIN_SIGMA = 1e-3
#: Hand pose error [m, rad] beyond which, for FOLLOW_TIME, the robot counts as unable to follow
#: (a velocity step at the start, as ch7_sim's, is a transient the pose feedback closes).
MAX_POSE_ERROR = 0.01
FOLLOW_TIME = 0.2
#: Margin kept from an arm joint's position limit [rad].
LIMIT_MARGIN = 0.0
#: Least distance kept between two platforms' footprints [m].
PLATFORM_CLEARANCE = 0.05


@dataclass(frozen=True)
class Infeasible:
    """The first instant one robot cannot do what the trajectory asks."""

    robot: str
    t: float  # [s] from the start of the trajectory
    what: str  # one sentence, for the user

    def __str__(self) -> str:
        return f'{self.robot} at t = {self.t:.2f} s: {self.what}'


def grasp_twist(sample, oMg: pin.SE3, R_hand: np.ndarray) -> np.ndarray:
    """The desired twist of a point-and-frame fixed to the object, ``[v; ω]`` expressed in the
    frame ``R_hand`` (the integrated hand's orientation)."""
    r = rot_z(float(sample.x[3])) @ oMg.translation
    omega = np.array([0.0, 0.0, float(sample.dx[3])])
    v = np.asarray(sample.dx[:3], dtype=float) + cross(omega, r)
    return np.concatenate([R_hand.T @ v, R_hand.T @ omega])


def check_trajectory(
    params: str,
    trajectory: ObjectTrajectory,
    names: Sequence[str],
    grasps: Sequence[Sequence[float]],
    placements: Sequence,
    *,
    step: float = CHECK_STEP,
    model: MMRModel | None = None,
) -> Infeasible | None:
    """Integrate every robot's kinematics along ``trajectory``; None if all of it is feasible.

    Parameters
    ----------
    params : str
        mmr_description parameter set of the robots (their joint limits).
    trajectory : ObjectTrajectory
        The object's desired motion (yaw-only, as every trajectory of this package).
    names, grasps : sequences
        Robot names and ^oT_ic (x y z [m] roll pitch yaw [rad]) in order.
    placements : sequence of Placement
        Each robot's start (:func:`mmr_control.placement.start_placements`).
    step : float
        Integration step [s].

    Returns
    -------
    Infeasible or None
        The earliest violation over the robots, or None.
    """
    model = model or MMRModel.from_parameter_set(params)
    first: Infeasible | None = None
    tracks = []
    for name, g, pl in zip(names, grasps, placements, strict=True):
        track: list = []
        found = check_robot(model, trajectory, name, g, pl, step=step, track=track)
        tracks.append(track)
        if found is not None and (first is None or found.t < first.t):
            first = found
    hit = first_overlap(platform_footprint(params), list(names), tracks)
    if hit is not None and (first is None or hit.t < first.t):
        first = hit
    return first


def platform_footprint(params: str) -> np.ndarray:
    """What a platform covers on the ground, in its own frame {v}: rectangles ``[[x_min, x_max,
    y_min, y_max], ...]`` [m] around the chassis box, each driven wheel and each caster of the
    parameter set ``params`` (mmr_description), shape (k, 4)."""
    d = parameters(params)
    box, centre = d['platform']['box_size'], d['platform']['box_center']
    r, b, w = d['wheel']['radius'], d['wheel']['half_track'], d['wheel']['width']
    rc = d['caster']['radius']
    out = [
        [
            centre[0] - box[0] / 2,
            centre[0] + box[0] / 2,
            centre[1] - box[1] / 2,
            centre[1] + box[1] / 2,
        ],
        [-r, r, b - w / 2, b + w / 2],
        [-r, r, -b - w / 2, -b + w / 2],
    ]
    out += [[cx - rc, cx + rc, cy - rc, cy + rc] for cx, cy in d['caster']['positions']]
    return np.array(out, dtype=float)


def _corners(footprint: np.ndarray, x: float, y: float, phi: float) -> np.ndarray:
    """The rectangles' corners in the world, shape (k, 4, 2)."""
    x0, x1, y0, y1 = footprint.T
    local = np.stack(
        [
            np.stack([x0, y0], -1),
            np.stack([x1, y0], -1),
            np.stack([x1, y1], -1),
            np.stack([x0, y1], -1),
        ],
        axis=1,
    )
    c, s = math.cos(phi), math.sin(phi)
    return local @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def _gap(a: np.ndarray, b: np.ndarray) -> float:
    """Least separation [m] between two sets of rectangles (k, 4, 2) and (l, 4, 2): per pair the
    separating axis theorem over both rectangles' edge normals (> 0 apart, <= 0 overlapping),
    then the smallest over the pairs."""
    A = np.repeat(a, len(b), axis=0)  # (k l, 4, 2)
    B = np.tile(b, (len(a), 1, 1))
    edges = np.concatenate([A[:, [1, 2]] - A[:, [0, 1]], B[:, [1, 2]] - B[:, [0, 1]]], axis=1)
    n = np.stack([-edges[..., 1], edges[..., 0]], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)  # (k l, 4, 2): two normals per rectangle
    pa = np.einsum('pvd,pnd->pnv', A, n)  # projections (k l, normals, vertices)
    pb = np.einsum('pvd,pnd->pnv', B, n)
    sep = np.maximum(pb.min(-1) - pa.max(-1), pa.min(-1) - pb.max(-1))  # per normal
    return float(sep.max(-1).min())


def pair_overlap(footprint: np.ndarray, a: Sequence[tuple], b: Sequence[tuple]):
    """The first sample of two tracks (:func:`check_robot`'s ``track``, one time grid) at which
    the two platforms are closer than PLATFORM_CLEARANCE: ``(k, t, gap [m])``, or None."""
    for k in range(min(len(a), len(b))):
        t, xa, ya, pa = a[k]
        _, xb, yb, pb = b[k]
        gap = _gap(_corners(footprint, xa, ya, pa), _corners(footprint, xb, yb, pb))
        if gap < PLATFORM_CLEARANCE:
            return k, t, gap
    return None


def overlap_message(names: Sequence[str], hit: tuple) -> Infeasible:
    """The :class:`Infeasible` of a :func:`pair_overlap` hit between ``names[0]`` and
    ``names[1]``."""
    k, t, gap = hit
    where = 'at the start' if k == 0 else 'on the way'
    return Infeasible(
        names[0],
        t,
        f'its platform and that of {names[1]} overlap {where} '
        f'({1e3 * gap:.0f} mm apart, {1e3 * PLATFORM_CLEARANCE:.0f} mm needed)',
    )


def first_overlap(
    footprint: np.ndarray, names: Sequence[str], tracks: Sequence[Sequence[tuple]]
) -> Infeasible | None:
    """The first instant two platforms come closer than PLATFORM_CLEARANCE, or None.

    ``tracks[i]`` is robot i's ``[(t, x, y, φ), ...]`` on a common time grid (:func:`check_robot`'s
    ``track``); a track that ends early (its robot's own violation) is compared while it lasts.
    """
    first = None
    for i in range(len(tracks)):
        for j in range(i + 1, len(tracks)):
            hit = pair_overlap(footprint, tracks[i], tracks[j])
            if hit is not None and (first is None or hit[0] < first[0][0]):
                first = (hit, (names[i], names[j]))
    return None if first is None else overlap_message(first[1], first[0])


def check_robot(
    model: MMRModel,
    trajectory: ObjectTrajectory,
    name: str,
    grasp: Sequence[float],
    placement,
    *,
    step: float = CHECK_STEP,
    track: list | None = None,
) -> Infeasible | None:
    """One robot of :func:`check_trajectory` (each robot's kinematics is its own: the object's
    desired motion fixes its hand), along the whole trajectory. With ``track`` (a list), the
    platform pose ``(t, x, y, φ)`` of every step is appended to it, up to the first violation."""
    if not (math.isfinite(step) and step > 0.0):
        raise ValueError(f'step must be a positive number of seconds, got {step!r}')
    m, S = model.model, model.velocity_map(model.configuration([0, 0, 0], [0] * 6))
    arm = [ACTUATED_JOINTS.index(n) for n in ARM_JOINTS]
    joints = [m.joints[m.getJointId(n)] for n in ACTUATED_JOINTS]
    lower = np.array([m.lowerPositionLimit[joints[a].idx_q] for a in arm]) + LIMIT_MARGIN
    upper = np.array([m.upperPositionLimit[joints[a].idx_q] for a in arm]) - LIMIT_MARGIN
    vmax = np.array([m.velocityLimit[j.idx_v] for j in joints])
    iq = [joints[a].idx_q for a in arm]
    oMg = pin.SE3(pin.rpy.rpyToMatrix(*grasp[3:]), np.array(grasp[:3], dtype=float))
    q = model.configuration(placement.base, (0.0, 0.0, *placement.q_arm))
    t_end = trajectory.duration
    track = [] if track is None else track
    found = _follow(model, S, trajectory, oMg, q, t_end, step, arm, iq, lower, upper, vmax, track)
    return None if found is None else Infeasible(name, *found)


def _follow(model, S, trajectory, oMg, q, t_end, step, arm, iq, lower, upper, vmax, track):
    """Integrate one robot; ``(t, what)`` at its first violation, or None."""
    m = model.model
    names = ACTUATED_JOINTS
    n = max(1, int(math.ceil(t_end / step)))
    off_since = None
    for k in range(n + 1):
        t = min(k * step, t_end)
        sample = trajectory.sample(t)
        base, _ = model.split_configuration(q)
        track.append((t, float(base[0]), float(base[1]), float(base[2])))
        oMo = pin.SE3(rot_z(float(sample.x[3])), np.asarray(sample.x[:3], dtype=float))
        J, oMf = model.grasp_jacobian_and_placement(q)
        err = pin.log6(oMf.actInv(oMo * oMg)).vector  # hand → desired, in the hand frame
        off = np.linalg.norm(err[:3]) > MAX_POSE_ERROR or np.linalg.norm(err[3:]) > MAX_POSE_ERROR
        off_since = (t if off_since is None else off_since) if off else None
        if off_since is not None and t - off_since >= FOLLOW_TIME:
            return off_since, (
                f'the hand cannot follow the object ({1e3 * np.linalg.norm(err[:3]):.1f} mm, '
                f'{np.linalg.norm(err[3:]):.3f} rad off its grasp {FOLLOW_TIME:g} s later)'
            )
        qa = q[iq]  # the arm joints are revolute: one coordinate each
        for j, a in enumerate(arm):
            if not lower[j] <= qa[j] <= upper[j]:
                return t, (
                    f'{names[a]} at {qa[j]:+.3f} rad, beyond its limits '
                    f'[{lower[j]:+.3f}, {upper[j]:+.3f}] rad'
                )
        sigma = np.linalg.svd(J, compute_uv=False)[-1]
        if sigma < MIN_SIGMA:
            return t, f'the grasp Jacobian is singular (smallest singular value {sigma:.1e})'
        # The desired twist at the middle of the step (second-order accurate in the step).
        h = min((k + 1) * step, t_end) - t
        mid = trajectory.sample(t + 0.5 * h) if h > 0.0 else sample
        eta = np.linalg.solve(J, grasp_twist(mid, oMg, oMf.rotation) + _K_POSE * err)
        fast = np.flatnonzero(np.abs(eta) > vmax)
        if fast.size:
            j = int(fast[0])
            return t, (
                f'{names[j]} would turn at {abs(eta[j]):.2f} rad/s, beyond its limit '
                f'{vmax[j]:.2f} rad/s'
            )
        if k < n:
            q = pin.integrate(m, q, (S @ eta) * h)
    return None
