# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Adaptive sliding-mode coordinated control with a bump-function reaching law (thesis Ch. 7.3).

Three laws share the surfaces (7.21)-(7.23) and differ in the control (7.24)/(7.30):

* ``sliding_mode`` — (7.30): adaptive bound estimates (7.36) and the reaching term
  ``K sign(s) / H(s)`` with the bump function of (7.31);
* ``sliding_mode_wang`` — (7.30) without the reaching term (the controller of Wang et al. 2004,
  Remark 7.3);
* ``sliding_mode_conventional`` — (7.24): the nominal model ``A_m^T ψ_m`` plus the conventional
  reaching law ``K sign(s)``.

Per robot i, with the grasp pose error ``e = X_e − X_ed`` (here in the grasp frame,
``e = −[R^T (p_d − p); log(R^T R_d)]``),

.. math::

    V_{er} = V_{ed} - K_p e, \\qquad s = V_e - V_{er} = \\dot e + K_p e
    \\qquad (7.22), (7.23)

and the end-effector wrench U maps to the joint torques by ``τ = J^T U`` (``U = J_e^{+T} E τ``
of (7.19); the six actuated joints make J square). The object level
(:class:`SlidingModeObjectPolicy`) supplies ``V_ed``, ``X_ed`` and the internal-force term
``ρ^T λ_Ir`` with ``λ_Ir = λ_Id − K_λ (λ_I − λ_Id)`` (7.21).

Choices where the thesis is ambiguous (docs/laws.md):

* ψ of (7.30)/(7.36): Assumption 7.2 bounds ``‖M V̇_er + C V_er + G + P‖`` by
  ``a_1 ‖V̇_er‖ + (a_2 + a_3 ‖V_e‖) ‖V_er‖ + a_4 + a_5``, so ``ψ = [‖V̇_ed‖, ‖V_er‖,
  ‖V_e‖ ‖V_er‖, 1, 1]`` — the version for which (7.35) holds (the thesis's (7.34) writes
  ``‖V̇_e‖`` and ``‖V_e‖``, which the closed loop (7.25) does not contain). ψ_1 is the norm of
  the desired acceleration V̇_ed, not of V̇_er = V̇_ed − K_p ė: ``‖V̇_er‖ ≤ ‖V̇_ed‖ + K_p ‖ė‖``
  and the K_p ė part (K_p = 50 times a measured rate error) made ψ_1 a noise amplifier of
  the robust term (the bound a_1 ‖V̇_er‖ ≤ a_1 ‖V̇_ed‖ + a_1 K_p ‖ė‖ is then carried by the
  K_s s and a_2, a_3 terms).
* Driven-wheel torques (``wheel_torque_max``): τ = J^T U maps a hand wrench to the wheels
  through levers of 1–3 m (r = 1 m wheels, the arm d = 1 m behind the axle); a switching or
  high-gain U then asks for more than the ground transmits, the wheels slip, the no-slip map in
  J is wrong and the loop runs away (measured). The two wheel torques are saturated at the
  traction limit μ N r of the least loaded wheel (a plant limit, not a control term; J^T U
  equals the VDC distribution of (4.22), the hand wrench propagated to the platform and through
  the no-slip map to the wheels, by virtual power).
* H(s) of (7.31): printed ``β + (1 − β) h(|s|, 0, s_q)`` makes ``K/H`` largest (K/β) at s = 0,
  the opposite of what Remark 7.3 describes and of the ERL of Remark 7.4 (Fallaha et al. 2011,
  gain K at the surface, K/β far from it). Implemented: ``H = β + (1 − β)(1 − h(|s_j|, 0,
  s_q))`` per component j, which gives K at the surface and K/β for ``|s_j| ≥ s_q``; both
  satisfy ``K/H ≥ K > 0``, so (7.29)/(7.35) hold either way.
* δ_i(t), γ'_i(t) of (7.37): ``δ_0 exp(−t/τ_δ)`` and ``γ'_0 exp(−t/τ_γ)``: positive, decaying,
  with finite integrals ``δ_0 τ_δ`` and ``γ'_0 τ_γ``.
* Optional parameter projection of (7.36) (``a_hat_max``): each â_i clipped to
  ``[0, â_max,i]`` after every step (Ioannou & Sun 1996), which does not increase V̇ for a true
  bound inside the box; not set in the shipped gain sets (measured, docs/laws.md).

No rclpy.
"""

from __future__ import annotations

from collections.abc import Mapping
from math import comb
from typing import Any

import numpy as np
import pinocchio as pin

from mmr_control.laws.base import (
    GraspLaw,
    RobotReference,
    RobotState,
    TunableGains,
    grasp_frame_error,
)
from mmr_control.linalg import solve
from mmr_control.model import MMRModel
from mmr_control.object_control import ContactReferences, ObjectControlGains, ObjectController
from mmr_control.rigid_body import GRAVITY, RigidBodyParams
from mmr_control.spatial import cross

__all__ = [
    'VARIANTS',
    'bump',
    'reaching_gain',
    'nominal_passive_torque',
    'SlidingModeRobotController',
    'SlidingModeObjectPolicy',
    'ROBOT_GAINS',
    'OBJECT_GAINS',
    'REQUIRED',
    'FIXED',
]

#: The three Ch. 7 laws: law name -> variant.
VARIANTS = {
    'sliding_mode': 'bump',
    'sliding_mode_wang': 'wang',
    'sliding_mode_conventional': 'conventional',
}
_AXES = ('vx', 'vy', 'vz', 'wx', 'wy', 'wz')
_BOUNDS = ('a1_M', 'a2_C', 'a3_Cv', 'a4_G', 'a5_P')

#: The gains of each level (K_p is both's: (7.22) and the object's V_or), the ones a gain set
#: must give (``config/gains.yaml``), and the ones that cannot change while running: â(0) is an
#: initial value, the bump order l the smoothness class of (7.31).
ROBOT_GAINS = (
    'K_p',
    'K_s',
    'K',
    'beta',
    's_q',
    'bump_order',
    'gamma',
    'gamma_prime',
    'tau_gamma',
    'delta_0',
    'tau_delta',
    'a_hat_0',
    'a_hat_max',
    'wheel_torque_max',
)
OBJECT_GAINS = ('K_p', 'K_lambda', 'lambda_f')
REQUIRED = frozenset({'K_p', 'K_lambda', 'K_s', 'K'})
FIXED = frozenset({'a_hat_0', 'bump_order'})


def bump(x: np.ndarray | float, b: float, order: int = 2) -> np.ndarray:
    """The p-times differentiable bump function h(x, 0, b) of (7.31) (Do 2008), elementwise.

    .. math::

        h(x, 0, b) = \\frac{\\int_0^x g(σ) g(b − σ) dσ}{\\int_0^b g(σ) g(b − σ) dσ},
        \\qquad g(z) = z^l \\; (z > 0), \\; 0 \\; (z ≤ 0)

    With u = x/b the ratio is the regularised incomplete beta function ``I_u(l + 1, l + 1)``,
    which for integer l is the binomial tail ``Σ_{j=l+1}^{2l+1} C(2l+1, j) u^j (1−u)^{2l+1−j}``.

    Parameters
    ----------
    x : array_like
        Argument (|s| in (7.31)).
    b : float
        Upper limit s_q > 0: h = 1 for x ≥ b.
    order : int
        The exponent l ≥ 1 of g (h is l times continuously differentiable).
    """
    if not b > 0.0:
        raise ValueError(f'bump: upper limit b must be positive, got {b}')
    if order < 1:
        raise ValueError(f'bump: order l must be >= 1, got {order}')
    u = np.clip(np.asarray(x, dtype=float) / b, 0.0, 1.0)
    n = 2 * order + 1
    return sum(comb(n, j) * u**j * (1.0 - u) ** (n - j) for j in range(order + 1, n + 1))


def reaching_gain(s: np.ndarray, K: float, beta: float, s_q: float, order: int = 2) -> np.ndarray:
    """Per-component gain ``K / H(s_j)`` of the reaching term of (7.30), (6,).

    ``H = β + (1 − β)(1 − h(|s_j|, 0, s_q))`` (module docstring): K at the surface, rising
    smoothly to K/β for ``|s_j| ≥ s_q``. ``β = 1`` gives the conventional K (Remark 7.5).
    """
    if not 0.0 < beta <= 1.0:
        raise ValueError(f'beta must be in (0, 1], got {beta}')
    H = beta + (1.0 - beta) * (1.0 - bump(np.abs(s), s_q, order))
    return K / H


def nominal_passive_torque(
    model: MMRModel, q: np.ndarray, qd: np.ndarray, qd_r: np.ndarray, qdd_r: np.ndarray
) -> np.ndarray:
    """``M q̈_r + C(q, q̇) q̇_r + G`` (6,) of the nominal model, in the reduced coordinates η.

    This is ``J^T A_m^T ψ_m`` of (7.24) for one robot: with ``M_e = J^{-T} M J^{-1}`` and
    ``C_e = J^{-T}(M d(J^{-1})/dt + C J^{-1})`` of (7.19), ``M_e V̇_er + C_e V_er + G_e =
    J^{-T}(M q̈_r + C q̇_r + G)`` for ``q̇_r = J^{-1} V_er``, ``q̈_r = J^{-1}(V̇_er − J̇ q̇_r)``.
    The Coriolis matrix (not ``rnea``'s ``C q̇``) keeps ``Ṁ − 2C`` skew (Property 7.2).
    The velocity map S is constant in pinocchio's body-frame root velocity, so the reduced
    ``M = S^T M S`` and ``C = S^T C S``.
    """
    m = model
    S = m.velocity_map(q)
    v = S @ qd
    M = pin.crba(m.model, m.data, q)
    M = np.triu(M) + np.triu(M, 1).T
    C = pin.computeCoriolisMatrix(m.model, m.data, q, v)
    g = pin.computeGeneralizedGravity(m.model, m.data, q)
    return S.T @ (M @ (S @ qdd_r) + C @ (S @ qd_r) + g)


class SlidingModeRobotController(GraspLaw):
    """One robot's Ch. 7 sliding-mode law (module docstring).

    Parameters
    ----------
    model : MMRModel
        The robot's nominal model (the feedforward of (7.24) only).
    gains : mapping
        ``K_p`` [1/s] (7.22), ``K_s`` [N·s/m] (7.30), ``K`` [N] reaching gain, and for the
        bump/Wang variants ``beta``, ``s_q`` [m/s], ``bump_order``, ``gamma`` (γ_i of (7.36)),
        ``gamma_prime`` (γ'_0), ``tau_gamma`` [s], ``delta_0``, ``tau_delta`` [s], ``a_hat_0``
        (the initial bound estimates, one number for all five), ``a_hat_max`` (the optional
        projection of (7.36) onto ``[0, â_max]``, one number or five; default none), and for
        every variant
        ``wheel_torque_max`` [N·m] (the traction limit of the two driven wheels; default none).
    variant : {'bump', 'wang', 'conventional'}
    """

    gain_names = ROBOT_GAINS
    other_gain_names = OBJECT_GAINS
    positive_gains = REQUIRED
    fixed_gains = FIXED

    def __init__(self, model: MMRModel, gains: Mapping[str, float], variant: str) -> None:
        super().__init__(model)
        if variant not in VARIANTS.values():
            raise ValueError(f'unknown sliding-mode variant {variant!r}')
        self.variant = variant
        self.law = next(k for k, v in VARIANTS.items() if v == variant)
        self.init_gains(gains)
        self.a_hat = np.broadcast_to(
            np.asarray(self.gain_values.get('a_hat_0', 0.0), dtype=float), (5,)
        ).copy()
        self.a_hat = np.clip(self.a_hat, 0.0, self.a_hat_max)
        self.t = 0.0
        self.signal_names = (
            tuple(f'grasp/s_{c}' for c in _AXES)
            + tuple(f'grasp/reaching_gain_{c}' for c in _AXES)
            + tuple(f'grasp/psi_{i + 1}' for i in range(5))
        )
        self.s = np.zeros(6)
        self.qd_r = np.zeros(6)
        self.tau_ff = np.zeros(6)
        self.U = np.zeros(6)

    def gain_attributes(self, gains: Mapping[str, Any]) -> dict[str, Any]:
        g = gains
        a: dict[str, Any] = {}
        a['K_p'] = float(g['K_p'])
        a['K_s'] = float(g['K_s'])
        a['K'] = float(g['K'])
        a['beta'] = float(g.get('beta', 1.0))
        a['s_q'] = float(g.get('s_q', 0.1))
        a['order'] = int(g.get('bump_order', 2))
        # γ_i of (7.36): one number for all five, or five (Γ_a = diag(γ_1..γ_5)).
        a['gamma'] = np.broadcast_to(np.asarray(g.get('gamma', 0.0), dtype=float), (5,)).copy()
        a['gamma_prime'] = float(g.get('gamma_prime', 0.0))
        a['tau_gamma'] = float(g.get('tau_gamma', 10.0))
        a['delta_0'] = float(g.get('delta_0', 1.0))
        a['tau_delta'] = float(g.get('tau_delta', 10.0))
        # Parameter projection of (7.36) onto [0, â_max] (docs/laws.md): one number or five.
        a['a_hat_max'] = np.broadcast_to(
            np.asarray(g.get('a_hat_max', np.inf), dtype=float), (5,)
        ).copy()
        if np.any(a['a_hat_max'] < 0.0):
            raise ValueError(f'a_hat_max must be non-negative, got {a["a_hat_max"]}')
        a['wheel_torque_max'] = float(g.get('wheel_torque_max', np.inf))
        if not a['wheel_torque_max'] > 0.0:
            raise ValueError(
                f'wheel_torque_max must be positive [N.m], got {a["wheel_torque_max"]}'
            )
        return a

    def step(self, state: RobotState, ref: RobotReference, dt: float) -> np.ndarray:
        """Torques (6,) [N·m] for one period; advances â by (7.36) over ``dt`` [s]."""
        q, J, Jdot = self.kinematics(state)
        actual = self.grasp_error(q, ref.pose_desired)
        V = J @ state.qd
        # -e of (7.22) in the grasp frame and its exact rate (as the object level, (4.15)).
        e_neg = grasp_frame_error(actual, ref.pose_desired)
        e_p = e_neg[:3]
        R_e = actual.rotation.T @ ref.pose_desired.rotation
        V_d = ref.twist_desired
        w = V[3:]
        de_neg = np.concatenate(
            [V_d[:3] - V[:3] - cross(w, e_p), pin.Jlog3(R_e) @ R_e.T @ (V_d[3:] - w)]
        )
        V_r = V_d + self.K_p * e_neg  # (7.22)
        dV_r = ref.twist_desired_dot + self.K_p * de_neg
        s = V - V_r  # (7.23)
        qd_r = solve(J, V_r)
        U = -self.K_s * s + ref.wrench_required  # F^r carries ρ^T λ_Ir (7.21)
        psi = np.array(
            [
                np.linalg.norm(ref.twist_desired_dot),  # ‖V̇_ed‖ (module docstring)
                np.linalg.norm(V_r),
                np.linalg.norm(V) * np.linalg.norm(V_r),
                1.0,
                1.0,
            ]
        )
        ns = float(np.linalg.norm(s))
        if self.variant == 'conventional':
            gain = np.full(6, self.K)
            U -= gain * np.sign(s)  # (7.24)
            qdd_r = solve(J, dV_r - Jdot @ qd_r)
            tau_ff = nominal_passive_torque(self.model, q, state.qd, qd_r, qdd_r)
        else:
            delta = self.delta_0 * np.exp(-self.t / self.tau_delta)  # (7.37)
            gp = self.gamma_prime * np.exp(-self.t / self.tau_gamma)
            den = ns * psi + delta
            U -= s * float(np.sum(self.a_hat * psi**2 / den))  # (7.30) robust term
            if self.variant == 'bump':
                gain = reaching_gain(s, self.K, self.beta, self.s_q, self.order)
                U -= gain * np.sign(s)
            else:
                gain = np.zeros(6)
            # (7.36): dâ_i/dt = γ_i(‖s‖² ψ_i² / (‖s‖ ψ_i + δ_i) − γ'_i â_i).
            self.a_hat += dt * self.gamma * (ns**2 * psi**2 / den - gp * self.a_hat)
            # Projection: â_i stays in [0, â_max,i] (a bounded estimate; Ioannou & Sun 1996).
            np.clip(self.a_hat, 0.0, self.a_hat_max, out=self.a_hat)
            tau_ff = np.zeros(6)
        self.t += dt
        self.tau_ff = tau_ff  # the model term J^T A_m^T ψ_m of (7.24) (zero for (7.30))
        self.U = U  # end-effector wrench of (7.24)/(7.30) without the model term
        self.tau[:] = tau_ff + J.T @ U
        # The driven wheels (η = [wheels, arm]) at their traction limit (module docstring).
        self.tau[:2] = np.clip(self.tau[:2], -self.wheel_torque_max, self.wheel_torque_max)
        self.s = s
        self.qd_r = qd_r
        self.signals = np.concatenate([s, gain, psi])
        return self.tau

    def theta_hat(self) -> np.ndarray:
        return self.a_hat.copy() if self.variant != 'conventional' else np.zeros(0)

    def theta_names(self) -> list[str]:
        return [f'grasp/{n}' for n in _BOUNDS] if self.variant != 'conventional' else []


class SlidingModeObjectPolicy(TunableGains, ObjectController):
    """The object level of the Ch. 7 laws: desired grasp motion and ``ρ^T λ_Ir`` (7.21).

    The desired end-effector poses and twists X_ed, V_ed follow from the object's by (7.16)
    (the rigid grasp); each robot closes its own pose loop (7.22). The required contact wrench
    is the internal-force term ``λ_Ir = λ_Id − K_λ (λ̃_I − λ_Id)`` in the coordinates of (4.8)
    (λ̃_I the measurement through the (4.17) filter: a one-period-delayed force loop of gain K_λ
    diverges unfiltered, ``|1 − λ_f T (1 + K_λ)| < 1`` bounds λ_f), distributed by Φ_f. With
    ``object_feedforward`` (the model-based (7.24)) it adds the nominal object dynamics
    ``Y_o(V_or, V̇_or) θ_o`` with ``V_or = V_od + K_p e_o`` (the object twist the robots'
    V_er (7.22) make), distributed by Φ_m; (7.30) carries the object through its bounds.

    Parameters
    ----------
    grasp_placements, object_params, internal_force_desired, gravity :
        As :class:`~mmr_control.object_control.ObjectController`.
    gains : mapping
        ``K_p`` [1/s], ``K_lambda`` [-] (7.21), optional ``lambda_f`` [1/s].
    object_feedforward : bool
    """

    gain_names = OBJECT_GAINS
    other_gain_names = ROBOT_GAINS
    positive_gains = REQUIRED
    fixed_gains = FIXED

    def __init__(
        self,
        grasp_placements,
        object_params: RigidBodyParams,
        gains: Mapping[str, float],
        internal_force_desired: np.ndarray,
        object_feedforward: bool,
        gravity: np.ndarray = GRAVITY,
    ) -> None:
        attrs = self.gain_attributes(gains)
        ObjectController.__init__(
            self, grasp_placements, object_params, attrs['gains'], internal_force_desired, gravity
        )
        self.init_gains(gains)
        self.object_feedforward = bool(object_feedforward)
        self.F_int_r = self.F_int_d.copy()

    def gain_attributes(self, gains: Mapping[str, Any]) -> dict[str, Any]:
        base = ObjectControlGains(
            K_lambda=float(gains['K_p']),
            K_o=0.0,
            rho_o=0.0,
            K_f=0.0,
            lambda_f=float(gains.get('lambda_f', 20.0)),
        )
        return {'gains': base, 'K_lambda_f': float(gains['K_lambda'])}

    def step(self, desired, p, R, V_o, contact_wrenches, dt) -> ContactReferences:
        """One period (arguments as :meth:`ObjectController.step`)."""
        refs = super().step(desired, p, R, V_o, contact_wrenches, dt)
        F_int = self.F_int_d if self.F_int_filt is None else self.F_int_filt
        self.F_int_r = self.F_int_d - self.K_lambda_f * (F_int - self.F_int_d)  # (7.21)
        F_o = self.F_o_r if self.object_feedforward else np.zeros(6)
        refs.wrench_required = self.grasp.distribute(F_o, self.F_int_r).reshape(self.N, 6)
        return refs
