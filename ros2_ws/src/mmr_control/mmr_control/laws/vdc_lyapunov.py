# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Adaptive VDC with a Lyapunov proof for N mobile manipulators carrying an object (Ch. 5.4).

Object level (:class:`VDCLyapunovObjectPolicy`, the coordinator):

* (5.11) ``V_o^r = V_o^d + K_λ e_o``, ``s_o = V_o^r − V_o`` (e_o in {O}, as (4.15));
* (5.12), (5.15) ``V_ie^r = J_io^T V_o^r = V_ie^d + K_λ J_io^T e_o``: the object's required twist
  carried to each grasp (the rigid-grasp map of (4.16), ``Grasp.contact_twists``);
* (5.18) ``F_o^{*r} = Y_o θ_o`` of the nominal object (the thesis adapts no object parameter);
* (5.29) ``F_ie^r = (J_o)^+ F_o^{*r} + K_p (F_I^d − F_I)``: the object wrench distributed by
  Φ_m and the internal-force feedback in the λ_I coordinates of (4.8)/(5.8), distributed by Φ_f.
  Sign: the thesis's ``U_f^r = −(J_o)^+F_o^{*r} − K_p(F_I^d − F_I)`` enters ``U = U_p^r − U_f^r``;
  here every wrench is the one the end effector exerts on the object (docs/control.md), so
  ``−U_f^r`` is ``wrench_required``. F_I is the (4.17)-filtered measurement: the printed loop is
  proportional with no feed-forward of F_I^d, so its steady state is ``K_p/(1 + K_p) F_I^d``,
  and one period of delay makes it ``λ_{k+1} = K_p(λ^d − λ_k)`` — divergent for K_p > 1
  unfiltered; filtered, the error factor per step is ``1 − λ_f T (1 + K_p)``, so λ_f must be
  below ``2 / (T (1 + K_p))`` (gains.yaml, CHOSEN).

Robot level (:class:`VDCLyapunovRobotController`, each controller):

* (5.25) ``s_i = V_ie^r − V_ie`` with ``V_ie^r`` from (5.15) and its derivative;
* (5.17) ``^iV_B^r = J_i V_ie^r``: the required twists of every body (platform, wheels, links) by
  the VDC propagation of ``q̇_r = J^{-1} V_ie^r``, ``q̈_r = J^{-1}(V̇_ie^r − J̇ q̇_r)``;
* (5.19)–(5.22) ``^iQ ^iθ̂ = ^iM̂ V̇_ie^r + ^iĈ V_ie^r + ^iĜ``: the required net wrenches
  ``Y_Bj θ̂_Bj`` of every body summed by the force propagation (5.20)/(5.21) (the VDC backward
  pass, :class:`mmr_control.vdc.MMRVDC` with zero body gains and ideal actuators);
* (5.26), (5.27), (5.29) ``U = Q θ̂ + Γ s_i − F_e^r``: the end-effector wrench ``Γ s_i + F^r``
  enters the same backward pass at the grasp, so ``τ = J^T U`` (the platform part through the
  no-slip map of (4.22), as the Ch. 4 VDC);
* (5.28) ``dθ̂/dt = Γ_θ^{-1} Q^T s_i``, explicit Euler. ``Q = J^{-T} Σ_j J_Bj^T Y_Bj``, so
  ``Q^T s_i = [Y_Bj^T J_Bj J^{-1} s_i]_j = [Y_Bj^T (V_Bj^r − V_Bj)]_j``: the body-wise update
  of every body's 13 parameters with ``Γ_θ^{-1} = ρ_θ I`` (tested against Q built column by
  column). Γ_θ is not printed (CHOSEN, gains.yaml).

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
    diag6,
    platform_rotation,
)
from mmr_control.linalg import solve
from mmr_control.model import MMRModel
from mmr_control.object_control import ContactReferences, ObjectControlGains
from mmr_control.rigid_body import GRAVITY, RigidBodyParams

__all__ = [
    'VDCLyapunovRobotController',
    'VDCLyapunovObjectPolicy',
    'ROBOT_GAINS',
    'OBJECT_GAINS',
    'REQUIRED',
]

_AXES = ('vx', 'vy', 'vz', 'wx', 'wy', 'wz')

#: The gains of each level and the ones a gain set must give (``config/gains.yaml``).
ROBOT_GAINS = ('Gamma', 'rho_theta')
OBJECT_GAINS = ('K_lambda', 'K_p', 'lambda_f')
REQUIRED = frozenset({'Gamma', 'K_p', 'K_lambda', 'rho_theta'})


class VDCLyapunovRobotController(VDCEstimates, GraspLaw):
    """One robot's Ch. 5.4 law, (5.25)–(5.29) (module docstring).

    Parameters
    ----------
    model : MMRModel
        The robot's nominal model: θ̂ starts at its parameters.
    gains : mapping
        ``Gamma`` (one number or six: Γ of (5.27), [N·s/m] / [N·m·s/rad]), ``rho_theta``
        (Γ_θ^{-1} = ρ_θ I of (5.28)).
    """

    law = 'vdc_lyapunov'
    gain_names = ROBOT_GAINS
    other_gain_names = OBJECT_GAINS
    positive_gains = REQUIRED

    def __init__(self, model: MMRModel, gains: Mapping[str, float]) -> None:
        GraspLaw.__init__(self, model)
        self.init_estimates(model, actuators=False)  # θ̂ starts at the nominal parameters
        self.init_gains(gains)
        self.signal_names = tuple(f'grasp/s_{c}' for c in _AXES)
        self.s = np.zeros(6)
        self.U = np.zeros(6)
        self.qd_r = np.zeros(self.vdc.n)

    def gain_attributes(self, gains: Mapping[str, Any]) -> dict[str, Any]:
        return {'Gamma': diag6(gains['Gamma']), 'rho_theta': float(gains['rho_theta'])}

    def step(self, state: RobotState, ref: RobotReference, dt: float) -> np.ndarray:
        """Torques (6,) [N·m] for one period; advances θ̂ by (5.28) over ``dt`` [s]."""
        q, J, Jdot = self.kinematics(state)
        self.grasp_error(q, ref.pose_desired)
        V = J @ state.qd
        V_r = ref.twist_required  # (5.15)
        s = V_r - V  # (5.25)
        qd_r = solve(J, V_r)  # (5.17) through q̇_r
        qdd_r = solve(J, ref.twist_required_dot - Jdot @ qd_r)
        R0 = platform_rotation(state.base[2])
        # (5.26)/(5.27)/(5.29): Γ s − F_e^r at the grasp, Q θ̂ from the bodies (5.19)–(5.22).
        self.U = self.Gamma * s + ref.wrench_required
        self.tau[:] = self.vdc.evaluate(
            state.q, state.qd, qd_r, qdd_r, self.theta, grasp_wrench=self.U, R0=R0
        )
        # (5.28): dθ̂/dt = Γ_θ^{-1} Q^T s = ρ_θ [Y_Bj^T (V_Bj^r − V_Bj)]_j.
        s_B = self.body_twist_errors()
        self.adapt_bodies(dt * self.rho_theta, s_B)
        self.s = s
        self.qd_r = qd_r
        self.signals = s.copy()
        return self.tau


class VDCLyapunovObjectPolicy(GainedObjectController):
    """The object level of Ch. 5.4: (5.11), (5.15), (5.18), (5.29) (module docstring).

    Parameters
    ----------
    grasp_placements, object_params, internal_force_desired, gravity :
        As :class:`~mmr_control.object_control.ObjectController`.
    gains : mapping
        ``K_lambda`` [1/s] (5.11), ``K_p`` [-] (5.29), optional ``lambda_f`` [1/s] (4.17).
    """

    gain_names = OBJECT_GAINS
    other_gain_names = ROBOT_GAINS
    positive_gains = REQUIRED

    def __init__(
        self,
        grasp_placements,
        object_params: RigidBodyParams,
        gains: Mapping[str, float],
        internal_force_desired: np.ndarray,
        gravity: np.ndarray = GRAVITY,
    ) -> None:
        super().__init__(grasp_placements, object_params, gains, internal_force_desired, gravity)
        # The (4.17) filter starts at the reference (zero error, zero commanded squeeze), not at
        # the first measurement: from 0 the first period would command K_p F_I^d at once.
        self.F_int_filt = self.F_int_d.copy()
        self.F_int_r = np.zeros_like(self.F_int_d)

    def gain_attributes(self, gains: Mapping[str, Any]) -> dict[str, Any]:
        base = ObjectControlGains(
            K_lambda=float(gains['K_lambda']),
            K_o=0.0,
            rho_o=0.0,
            K_f=0.0,
            lambda_f=float(gains.get('lambda_f', 4.0)),
        )
        return {'gains': base, 'K_p': float(gains['K_p'])}

    def step(self, desired, p, R, V_o, contact_wrenches, dt) -> ContactReferences:
        """One period (arguments as :meth:`ObjectController.step`)."""
        refs = super().step(desired, p, R, V_o, contact_wrenches, dt)  # (5.11), (5.15), (5.18)
        F_int = self.F_int_d if self.F_int_filt is None else self.F_int_filt
        self.F_int_r = self.K_p * (self.F_int_d - F_int)  # (5.29) force term
        refs.wrench_required = self.grasp.distribute(self.F_o_r, self.F_int_r).reshape(self.N, 6)
        return refs
