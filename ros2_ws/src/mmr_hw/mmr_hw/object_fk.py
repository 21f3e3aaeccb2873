# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Object state from one robot's forward kinematics (pure: numpy/pinocchio, no rclpy).

With a rigid grasp (Assumption 4.2) the object frame {O} is fixed in the grasp frame {T_ic} of
every robot: ^oT_ic is the scenario's grasp placement. From robot i's odometry pose and joint
angles (pinocchio forward kinematics of :class:`mmr_control.model.MMRModel`):

.. math:: {}^{w}T_o = {}^{w}T_{ic}(q_i)\\; ({}^{o}T_{ic})^{-1}

and from its joint rates η_i (wheels, arm) through the grasp Jacobian of (4.9):

.. math:: {}^{T_{ic}}V = J_i(q_i)\\, \\eta_i, \\qquad
          {}^{O}V = \\mathrm{Ad}_{{}^{o}T_{ic}}\\; {}^{T_{ic}}V

(the same rigid-body map as the grasp matrix of (4.4), read backwards: a twist expressed in
{T_ic} carried to {O} along the rigid link). Twists are ``[v; ω]`` in their own frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

__all__ = ['ObjectFK', 'ObjectEstimate', 'grasp_placement']


def grasp_placement(grasp: ArrayLike) -> pin.SE3:
    """^oT_ic from the scenario's ``x y z roll pitch yaw`` [m, rad] (fixed-axis RPY)."""
    g = np.asarray(grasp, dtype=float)
    if g.shape != (6,):
        raise ValueError(f'grasp has shape {g.shape}, expected (6,): x y z roll pitch yaw')
    return pin.SE3(pin.rpy.rpyToMatrix(*g[3:]), g[:3].copy())


@dataclass(frozen=True)
class ObjectEstimate:
    """Object pose in world and twist in {O}."""

    position: np.ndarray  # (3,) [m]
    rotation: np.ndarray  # (3, 3)
    twist: np.ndarray  # (6,) [m/s, rad/s], [v; ω] in {O}

    @property
    def quaternion_xyzw(self) -> np.ndarray:
        """Orientation as a unit quaternion (x, y, z, w), w >= 0."""
        q = pin.Quaternion(self.rotation).normalized()
        xyzw = np.array([q.x, q.y, q.z, q.w])
        return -xyzw if xyzw[3] < 0 else xyzw


class ObjectFK:
    """Forward kinematics from one robot to the object it grasps.

    Parameters
    ----------
    model : mmr_control.model.MMRModel
        The robot's model (one per thread: it owns a pinocchio ``data``).
    grasp : array_like, shape (6,)
        ^oT_ic: x y z [m] roll pitch yaw [rad] of the grasp frame in {O}.
    """

    def __init__(self, model, grasp: ArrayLike) -> None:
        self.model = model
        self.oMg = grasp_placement(grasp)
        self.gMo = self.oMg.inverse()

    def estimate(
        self, base_xyphi: ArrayLike, q_joints: ArrayLike, qd_joints: ArrayLike
    ) -> ObjectEstimate:
        """Object state from the platform pose, joint angles and joint rates.

        Parameters
        ----------
        base_xyphi : array_like, shape (3,)
            Odometry pose ``(x [m], y [m], φ [rad])`` of the platform in world.
        q_joints, qd_joints : array_like, shape (6,)
            Angles [rad] and rates [rad/s] in ACTUATED_JOINTS order (wheels, then arm).
        """
        q = self.model.configuration(base_xyphi, q_joints)
        wMg = self.model.frame_placement('grasp', q)
        wMo = wMg * self.gMo
        eta = self.model.eta_from_joint_rates(qd_joints, 'wheels')
        V_g = self.model.grasp_jacobian_eta(q, 'wheels') @ eta
        V_o = self.oMg.act(pin.Motion(V_g)).vector
        return ObjectEstimate(wMo.translation.copy(), wMo.rotation.copy(), V_o)
