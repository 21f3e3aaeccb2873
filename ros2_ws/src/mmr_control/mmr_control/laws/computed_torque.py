# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The computed-torque baseline of Ch. 4.6/6.4, robot and object level.

Robot level (:class:`ComputedTorqueController`): the nominal model's reduced dynamics
``τ = Sᵀ rnea(q, S η, S η̇_c) + Jᵀ ^TicF^r`` (pinocchio) with the task-space PD acceleration
``η̇_c = J⁻¹ (V̇_d + K_d (V_d − V) + K_p e − J̇ η)``.

Object level (:class:`ComputedTorqueObjectPolicy`): the nominal object dynamics as
feedforward, no adaptation and no object-level feedback (its robots close the loop on the grasp
pose themselves): :class:`~mmr_control.object_control.ObjectController` with
``ObjectControlGains.for_law('computed_torque', ...)``.

No rclpy.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pinocchio as pin

from mmr_control.laws.base import (
    GainedObjectController,
    GraspLaw,
    RobotReference,
    RobotState,
    grasp_frame_error,
)
from mmr_control.linalg import solve
from mmr_control.model import MMRModel

__all__ = [
    'ComputedTorqueController',
    'ComputedTorqueObjectPolicy',
    'ROBOT_GAINS',
    'OBJECT_GAINS',
    'REQUIRED',
]

#: The gains of each level and the ones a gain set must give (``config/gains.yaml``).
ROBOT_GAINS = ('K_p', 'K_d')
OBJECT_GAINS: tuple[str, ...] = ()
REQUIRED = frozenset(ROBOT_GAINS)


class ComputedTorqueController(GraspLaw):
    """Computed-torque baseline on the nominal model (module docstring).

    Parameters
    ----------
    model : MMRModel
        Nominal model (pinocchio ``rnea`` on it).
    gains : mapping
        ``K_p`` [1/s²] and ``K_d`` [1/s], task-space (grasp frame) PD gains.
    """

    law = 'computed_torque'
    gain_names = ROBOT_GAINS
    other_gain_names = OBJECT_GAINS
    positive_gains = REQUIRED

    def __init__(self, model: MMRModel, gains: Mapping[str, float]) -> None:
        super().__init__(model)
        self.init_gains(gains)
        self.signal_names = tuple(
            f'grasp/e_{c}' for c in ('x', 'y', 'z', 'rx', 'ry', 'rz')
        ) + tuple(f'grasp/edot_{c}' for c in ('vx', 'vy', 'vz', 'wx', 'wy', 'wz'))

    def gain_attributes(self, gains: Mapping[str, Any]) -> dict[str, Any]:
        return {'K_p': float(gains['K_p']), 'K_d': float(gains['K_d'])}

    def step(self, state: RobotState, ref: RobotReference, dt: float) -> np.ndarray:
        """Torques (6,) [N·m] for one control period (``dt`` unused: no internal state)."""
        m = self.model
        q, J, Jdot = self.kinematics(state)
        actual = self.grasp_error(q, ref.pose_desired)
        S = m.velocity_map(q)
        V = J @ state.qd
        # Pose error in the grasp frame: e = [R^T (p_d - p); log(R^T R_d)] (as the object level).
        e = grasp_frame_error(actual, ref.pose_desired)
        dV = V_err = ref.twist_desired - V
        acc = ref.twist_desired_dot + self.K_d * V_err + self.K_p * e
        eta_dot = solve(J, acc - Jdot @ state.qd)
        tau_full = pin.rnea(m.model, m.data, q, S @ state.qd, S @ eta_dot)
        # Reduced dynamics S^T(M v̇ + h) = τ − Jᵀ F_env; the object pushes back with −F^r.
        self.tau[:] = S.T @ tau_full + J.T @ ref.wrench_required
        self.signals = np.concatenate([e, dV])
        return self.tau


class ComputedTorqueObjectPolicy(GainedObjectController):
    """The baseline's object level: nominal feedforward only (module docstring).

    It has no gains of its own; ``set_gains`` checks and ignores the robot level's.
    """

    law = 'computed_torque'
    gain_names = OBJECT_GAINS
    other_gain_names = ROBOT_GAINS
    positive_gains = REQUIRED
