# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Coordinated VDC of Ch. 4.4: the robot level (4.18), (4.21)-(4.24) and its object level.

Robot level (:class:`VDCRobotController`, each controller): required joint rates from the
required contact twist (4.18), required twists of every rigid body (platform, wheels, links) by
the VDC propagation, rigid-body control with adaptation of θ̂ for every body (4.21), force
propagation from the required contact wrench back to the platform (4.22), actuator control with
adaptation (4.23), and the joint torques (4.24).

Object level (:class:`VDCObjectPolicy`, the coordinator): (4.15)-(4.20) of
:class:`mmr_control.object_control.ObjectController` with the scenario's K_λ, K_o, ρ_o, K_f, λ_f.

No rclpy.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from mmr_control.laws.base import (
    GainedObjectController,
    GraspLaw,
    RobotReference,
    RobotState,
    VDCEstimates,
    platform_rotation,
)
from mmr_control.linalg import solve
from mmr_control.model import MMRModel
from mmr_description import ACTUATED_JOINTS, LINKS

__all__ = ['VDCRobotController', 'VDCObjectPolicy', 'ROBOT_GAINS', 'OBJECT_GAINS', 'REQUIRED']

#: The gains of each level and the ones a gain set must give (``config/gains.yaml``).
ROBOT_GAINS = ('K_B', 'K_a', 'rho_B', 'rho_a')
OBJECT_GAINS = ('K_lambda', 'K_o', 'rho_o', 'K_f', 'lambda_f')
REQUIRED = frozenset({'K_B', 'K_a', 'K_o', 'K_lambda', 'rho_o', 'rho_B', 'rho_a'})


class VDCRobotController(VDCEstimates, GraspLaw):
    """VDC of one mobile manipulator, (4.18)-(4.24), with adaptation of every body and actuator.

    Parameters
    ----------
    model : MMRModel
        The robot's nominal model (the URDF): θ̂ starts at its parameters, θ̂_a at zero.
    gains : mapping
        ``K_B``, ``K_a``, ``rho_B``, ``rho_a`` (scalars; (4.21), (4.23)).
    """

    law = 'vdc'
    gain_names = ROBOT_GAINS
    other_gain_names = OBJECT_GAINS
    positive_gains = REQUIRED

    def __init__(self, model: MMRModel, gains: Mapping[str, float]) -> None:
        GraspLaw.__init__(self, model)
        self.init_estimates(model, actuators=True)
        self.init_gains(gains)
        self.signal_names = tuple(
            f'{b}/s_{c}' for b in LINKS for c in ('vx', 'vy', 'vz', 'wx', 'wy', 'wz')
        ) + tuple(f'{j}/s_a' for j in ACTUATED_JOINTS)
        self.qd_r = np.zeros(self.vdc.n)

    def gain_attributes(self, gains: Mapping[str, Any]) -> dict[str, Any]:
        n = self.vdc.n
        return {
            'K_B': np.full((n + 1, 6), float(gains['K_B'])),
            'K_a': np.full(n, float(gains['K_a'])),
            'rho_B': float(gains['rho_B']),
            'rho_a': float(gains['rho_a']),
        }

    def step(self, state: RobotState, ref: RobotReference, dt: float) -> np.ndarray:
        """Torques (6,) [N·m] for one control period; updates θ̂ and θ̂_a by ``dt`` [s]."""
        q, J, Jdot = self.kinematics(state)
        self.grasp_error(q, ref.pose_desired)
        qd_r = solve(J, ref.twist_required)  # (4.18)
        qdd_r = solve(J, ref.twist_required_dot - Jdot @ qd_r)
        tau = self.vdc.evaluate(
            state.q,
            state.qd,
            qd_r,
            qdd_r,
            self.theta,
            self.K_B,
            self.theta_a,
            self.K_a,
            grasp_wrench=ref.wrench_required,  # (4.22): ^{B_m}U_{T_ie} ^{T_ic}F^r
            R0=platform_rotation(state.base[2]),
        )
        self.tau[:] = tau
        # Adaptation (4.21), (4.23): dθ̂/dt = ρ Yᵀ s, s = V^r − V per body, q̇^r − q̇ per joint.
        s_B = self.body_twist_errors()  # (n + 1, 6)
        self.adapt_bodies(dt * self.rho_B, s_B)
        s_a = qd_r - state.qd
        self.adapt_actuators(dt * self.rho_a, s_a)
        self.signals = np.concatenate([s_B.reshape(-1), s_a])
        self.qd_r = qd_r
        return self.tau


class VDCObjectPolicy(GainedObjectController):
    """The object level of Ch. 4.4, (4.15)-(4.20) (:class:`ObjectController`).

    Parameters
    ----------
    grasp_placements, object_params, internal_force_desired, gravity :
        As :class:`~mmr_control.object_control.ObjectController`.
    gains : mapping
        ``K_lambda`` [1/s] (4.15), ``K_o`` (4.19), ``rho_o`` (4.19), optional ``K_f`` (4.16),
        ``lambda_f`` [1/s] (4.17).
    """

    law = 'vdc'
    gain_names = OBJECT_GAINS
    other_gain_names = ROBOT_GAINS
    positive_gains = REQUIRED
