# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Adaptive backstepping coordinated control on the virtual decomposition (thesis Ch. 6.3).

Object level (:class:`BacksteppingObjectPolicy`, the coordinator), in the object frame {O}
(the conventions of :mod:`mmr_control.object_control`):

* (6.18) ``e_1^o = X_o − X_o^d``, here ``−e_o = −[R^T (p_d − p); log(R^T R_d)]``;
  ``e_2^o = ^oV − α_o``;
* (6.19) ``α_o = ^oV^d − K_1^o e_1^o`` (= ``^oV^r`` of (4.15) with ``K_λ = K_1^o``);
* (6.15) the contact twists the robots must follow, ``V_e^d = ^oU_Te^T (Γ^T α_o + Ω^T K_f
  (F̃_int^d − F̃_int))``, with the (6.16) filters (``ObjectController``, (4.16)/(4.17));
* (6.21) ``^oF^{*r} = Y_o(α_o, α̇_o) θ̂_o − e_1^o − K_2^o e_2^o − K_3^o σ(e_2^o)``,
  ``dθ̂_o/dt = ρ_o Y_o^T (α_o − ^oV)``;
* (6.22) ``^TeF^r = ^TeU_o [Φ_m Φ_f] [^oF^{*r}; F_int^d]``.

Robot level (:class:`BacksteppingRobotController`, each controller), on the VDC core
(:class:`mmr_control.vdc.MMRVDC`):

* (6.17) ``q̇^d = J^{-1} V_ie^d``, ``q̈^d = J^{-1}(V̇_ie^d − J̇ q̇^d)``;
* (6.24) the virtual inputs of every body (platform, two wheels, four links):
  ``α_Bj = Z_j q̇_j^d + ^{Bj}U_{Bp}^T α_Bp`` and ``α_v = J_v q̇_w^d`` — the VDC forward pass of
  the required twists (2.28);
* (6.23) ``e_2^{Bj} = V_Bj − α_Bj`` per body; ``e_1 = X_ie − X_ie^d`` the grasp pose error
  (the one position error of the robot, see below);
* (6.26) ``F_Bj^{*r} = Y_Bj θ̂_Bj − K_2^B e_2^{Bj} − K_3^B σ(e_2^{Bj})`` for every body
  (``K_2^v``, ``K_3^v`` on the platform), and ``−e_1`` on the body that carries the grasp (a
  wrench ``−e_1`` at {T_ie}); ``dθ̂_Bj/dt = ρ_B Y_Bj^T (α_Bj − V_Bj)``;
* (6.27) the force propagation from ``^TieF^r − e_1`` at the hand back to the platform, whose
  net wrench reaches the wheel motors through the no-slip map (as (4.22));
* (6.29) ``τ_a^{*r} = Y_a θ̂_a + K_a (q̇^d − q̇)``, ``dθ̂_a/dt = ρ_a Y_a^T (q̇^d − q̇)``;
* (6.30) ``τ_j = τ_a^{*r} + Z_j^T F_Bj^r``.

σ is ``sign`` (the thesis) or, with the gain ``boundary_layer`` ε > 0, the boundary-layer
``tanh(s/ε)`` (default shape) or ``sat(s/ε)`` (``boundary_layer_shape: sat``), per component.

Choices where the print is ambiguous (docs/laws.md, "Ch. 6.3 adaptive backstepping"):

* (6.15): printed with ``^oV^d``; implemented with ``α_o`` (6.19). The virtual powers at the
  grasps cancel between object and robots only if the robots' required twists are the object's
  virtual input carried to the grasps; with ``^oV^d`` nothing would feed the object's position
  error back to the motion (the ``−e_1^o`` of (6.21) is a unit-gain force on a rigidly held
  object).
* (6.24): printed ``α_Bij = z q̇^d − K_1 e_1 − ^BU^T V_B`` with the actual twist of the parent;
  implemented with the parent's virtual input and a plus sign (the kinematics (2.28) of the
  twists themselves), for which ``α_Bj − V_Bj = Z_j(q̇_j^d − q̇_j) + U^T(α_Bp − V_Bp)`` and the
  virtual powers telescope (Zhu's virtual stability).
* (6.23) joint errors ``z(q − q^d)`` and the platform's ``x_v − x_v^d``: no desired joint
  angles or platform pose exist here (the desired motion is the object's, J is the square grasp
  Jacobian of a nonholonomic platform, so joint angles are path-dependent). The position error
  enters once per robot, at the grasp: ``e_1 = X_ie − X_ie^d``, ``−e_1`` in the force of the
  body carrying the grasp. Then ``d/dt ½ e_1^T e_1`` has the cross term ``−e_1^T s_ie``
  (``s_ie = α_ie − V_ie``), cancelled by the virtual power ``s_ie^T e_1`` of that wrench;
  ``K_1`` of the robots is ``K_1^o`` (their α is ``J_io α_o``). A q^d integrated from q̇^d with
  a K_1 of its own would make the grasp's required twist ``α_ie − K_1 J (q − q^d)`` differ from
  the object's, and the power flows at the grasp would no longer cancel.
* (6.21), (6.26): ``s_o = ^oV^d − ^oV`` printed; ``α_o − ^oV = −e_2^o`` implemented (the
  Lyapunov terms of (6.32) are in ``e_2``); ``ρ Y_o s_o`` is ``ρ Y_o^T s_o`` (shapes).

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
    grasp_frame_error,
    platform_rotation,
)
from mmr_control.linalg import solve
from mmr_control.model import MMRModel
from mmr_control.object_control import ContactReferences, ObjectControlGains
from mmr_control.rigid_body import GRAVITY, RigidBodyParams
from mmr_control.vdc import MMRVDC
from mmr_description import ACTUATED_JOINTS, LINKS

__all__ = [
    'BacksteppingRobotController',
    'BacksteppingObjectPolicy',
    'switching',
    'body_wrench_torques',
    'ROBOT_GAINS',
    'OBJECT_GAINS',
    'REQUIRED',
    'FIXED',
]

_AXES = ('vx', 'vy', 'vz', 'wx', 'wy', 'wz')
_POSE = ('x', 'y', 'z', 'rx', 'ry', 'rz')
_SHAPES = ('tanh', 'sat')

#: The gains of each level (the boundary layer is both's), the ones a gain set must give
#: (``config/gains.yaml``), and the one that cannot change while running (a name, not a number).
_LAYER = ('boundary_layer', 'boundary_layer_shape')
ROBOT_GAINS = ('K2_B', 'K3_B', 'K2_v', 'K3_v', 'K_a', 'rho_B', 'rho_a', *_LAYER)
OBJECT_GAINS = ('K1_o', 'K2_o', 'K3_o', 'rho_o', 'K_f', 'lambda_f', *_LAYER)
REQUIRED = frozenset({'K1_o', 'K2_o', 'K3_o', 'rho_o', 'K2_B', 'K3_B', 'K_a', 'rho_B', 'rho_a'})
FIXED = frozenset({'boundary_layer_shape'})


def switching(s: np.ndarray, boundary_layer: float = 0.0, shape: str = 'tanh') -> np.ndarray:
    """σ(s) of the sign terms of (6.21)/(6.26), per component.

    .. math::

        σ(s) = \\operatorname{sign}(s) \\; (ε = 0), \\qquad
        \\tanh(s/ε) \\text{ or } \\operatorname{sat}(s/ε) = \\max(-1, \\min(1, s/ε)) \\; (ε > 0)

    Parameters
    ----------
    s : array
        The error (any shape).
    boundary_layer : float
        ε ≥ 0, in the units of ``s``; 0 is the thesis's ``sign``.
    shape : {'tanh', 'sat'}

    Raises
    ------
    ValueError
        ε < 0 or an unknown shape.
    """
    if boundary_layer < 0.0:
        raise ValueError(f'boundary_layer must be >= 0, got {boundary_layer}')
    if shape not in _SHAPES:
        raise ValueError(f'boundary_layer_shape must be one of {_SHAPES}, got {shape!r}')
    s = np.asarray(s, dtype=float)
    if boundary_layer == 0.0:
        return np.sign(s)
    x = s / boundary_layer
    return np.tanh(x) if shape == 'tanh' else np.clip(x, -1.0, 1.0)


def body_wrench_torques(vdc: MMRVDC, wrenches: np.ndarray) -> np.ndarray:
    """Joint torques (n,) [N·m] of body wrenches by the force propagation (6.27)/(6.30).

    ``τ_j = Z_j^T F_Bj`` with ``F_Bj = W_j + Σ_children ^jU_c F_c``, and the platform's net
    wrench to the wheel motors through the no-slip map, ``τ_w += J_v^T F_v`` (as (4.22)), at the
    transforms of the last ``vdc.evaluate``. ``wrenches`` (n + 1, 6) in the tree's internal row
    order (row 0 the platform). Uses the tree's ``F_star``/``F`` as scratch: the caller restores
    them.
    """
    t = vdc.tree
    t.F_star[:] = wrenches
    F = t.backward()
    tau = np.einsum('ki,ki->k', F[1:, 3:], t.axes)
    tau[vdc._wheels] += vdc.J_v.T @ F[0]
    return tau[vdc._perm]


def _boundary(gains: Mapping[str, float]) -> tuple[float, str]:
    eps = float(gains.get('boundary_layer', 0.0))
    shape = str(gains.get('boundary_layer_shape', 'tanh'))
    switching(np.zeros(1), eps, shape)  # validates
    return eps, shape


class BacksteppingRobotController(VDCEstimates, GraspLaw):
    """One robot's Ch. 6.3 law, (6.17), (6.23)–(6.30) (module docstring).

    Parameters
    ----------
    model : MMRModel
        The robot's nominal model: θ̂_B starts at its parameters, θ̂_a at zero.
    gains : mapping
        ``K2_B`` [N·s/m] / [N·m·s/rad], ``K3_B`` [N] / [N·m] (one number or six, (6.26)),
        optional ``K2_v``, ``K3_v`` for the platform (default the body values), ``K_a``
        [N·m·s/rad] (6.29), ``rho_B``, ``rho_a`` (adaptation), ``boundary_layer`` ε [m/s, rad/s]
        (0: sign), ``boundary_layer_shape`` ('tanh' or 'sat').
    """

    law = 'backstepping'
    gain_names = ROBOT_GAINS
    other_gain_names = OBJECT_GAINS
    positive_gains = REQUIRED
    fixed_gains = FIXED

    def __init__(self, model: MMRModel, gains: Mapping[str, float]) -> None:
        GraspLaw.__init__(self, model)
        self.init_estimates(model, actuators=True)
        n = self.vdc.n
        self.init_gains(gains)
        self.signal_names = (
            tuple(f'grasp/e1_{c}' for c in _POSE)
            + tuple(f'{b}/e2_{c}' for b in LINKS for c in _AXES)
            + tuple(f'{j}/e2_a' for j in ACTUATED_JOINTS)
        )
        self.e1 = np.zeros(6)
        self.e2 = np.zeros((n + 1, 6))  # [platform, joint order]
        self.qd_d = np.zeros(n)
        self.tau_switching = np.zeros(n)

    def gain_attributes(self, gains: Mapping[str, Any]) -> dict[str, Any]:
        n = self.vdc.n
        K2, K3 = diag6(gains['K2_B']), diag6(gains['K3_B'])
        # Rows [platform, joint order] as θ̂ (MMRVDC.evaluate's order): only the platform differs.
        a: dict[str, Any] = {'K2': np.tile(K2, (n + 1, 1)), 'K3': np.tile(K3, (n + 1, 1))}
        a['K2'][0] = diag6(gains.get('K2_v', K2))
        a['K3'][0] = diag6(gains.get('K3_v', K3))
        a['K_a'] = np.full(n, float(gains['K_a']))
        a['rho_B'] = float(gains['rho_B'])
        a['rho_a'] = float(gains['rho_a'])
        a['boundary_layer'], a['boundary_shape'] = _boundary(gains)
        return a

    def step(self, state: RobotState, ref: RobotReference, dt: float) -> np.ndarray:
        """Torques (6,) [N·m] for one period; advances θ̂_B, θ̂_a over ``dt`` [s]."""
        q, J, Jdot = self.kinematics(state)
        actual = self.grasp_error(q, ref.pose_desired)
        # (6.23) e_1 = X_ie − X_ie^d in the grasp frame (the negative of the error toward X^d).
        self.e1 = -grasp_frame_error(actual, ref.pose_desired)
        # (6.15), (6.17): q̇^d from the object's virtual input carried to this grasp.
        qd_d = solve(J, ref.twist_required)
        qdd_d = solve(J, ref.twist_required_dot - Jdot @ qd_d)
        R0 = platform_rotation(state.base[2])
        vdc, tree = self.vdc, self.vdc.tree
        # (6.24)–(6.30) without the sign terms: Y θ̂ − K_2 e_2 per body (K_2(α − V)), the grasp
        # wrench ^TieF^r − e_1, (6.29) and (6.30) — the VDC evaluation with body gains K_2.
        tau = vdc.evaluate(
            state.q,
            state.qd,
            qd_d,
            qdd_d,
            self.theta,
            self.K2,  # [platform, joint order], as theta
            self.theta_a,
            self.K_a,
            grasp_wrench=ref.wrench_required - self.e1,
            R0=R0,
        ).copy()
        rows = self.body_rows
        e2 = tree.V[rows] - tree.Vr[rows]  # (6.23) e_2 = V_B − α_B, [platform, joint order]
        # (6.26) −K_3 σ(e_2) of every body, propagated by (6.27) and added by linearity.
        F_star, F = tree.F_star.copy(), tree.F.copy()
        W = np.empty_like(F_star)
        W[rows] = -self.K3 * switching(e2, self.boundary_layer, self.boundary_shape)
        self.tau_switching = body_wrench_torques(vdc, W)
        tree.F_star[:] = F_star + W
        tree.F[:] = F + tree.F  # the full F^r of (6.27)
        self.tau[:] = tau + self.tau_switching
        # Adaptation: dθ̂_B/dt = ρ_B Y_B^T (α_B − V_B), dθ̂_a/dt = ρ_a Y_a^T (q̇^d − q̇).
        self.adapt_bodies(dt * self.rho_B, -e2)
        s_a = qd_d - state.qd
        self.adapt_actuators(dt * self.rho_a, s_a)
        self.e2 = e2
        self.qd_d = qd_d
        self.signals = np.concatenate([self.e1, e2[1:].reshape(-1), e2[0], -s_a])
        return self.tau


class BacksteppingObjectPolicy(GainedObjectController):
    """The object level of Ch. 6.3: (6.15), (6.16), (6.18)–(6.22) (module docstring).

    Parameters
    ----------
    grasp_placements, object_params, internal_force_desired, gravity :
        As :class:`~mmr_control.object_control.ObjectController`.
    gains : mapping
        ``K1_o`` [1/s] (6.19), ``K2_o`` [N·s/m] (6.21), ``K3_o`` [N] (6.21), ``rho_o``,
        optional ``K_f`` [m/(N·s)] (6.15), ``lambda_f`` [1/s] (6.16), ``boundary_layer``,
        ``boundary_layer_shape`` (as the robot level).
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
        gravity: np.ndarray = GRAVITY,
    ) -> None:
        super().__init__(grasp_placements, object_params, gains, internal_force_desired, gravity)
        self.e1_o = np.zeros(6)
        self.e2_o = np.zeros(6)

    def gain_attributes(self, gains: Mapping[str, Any]) -> dict[str, Any]:
        base = ObjectControlGains(
            K_lambda=float(gains['K1_o']),  # (6.19) = (4.15)
            K_o=float(gains['K2_o']),  # (6.21) −K_2 e_2 = K_2 (α_o − V)
            rho_o=float(gains['rho_o']),
            K_f=float(gains.get('K_f', 0.0)),
            lambda_f=float(gains.get('lambda_f', 20.0)),
        )
        eps, shape = _boundary(gains)
        return {
            'gains': base,
            'K3_o': diag6(gains['K3_o']),
            'boundary_layer': eps,
            'boundary_shape': shape,
        }

    def step(self, desired, p, R, V_o, contact_wrenches, dt) -> ContactReferences:
        """One period (arguments as :meth:`ObjectController.step`)."""
        # (6.15)/(6.16)/(6.19): α_o and the contact twists; Y_o θ̂_o + K_2 (α_o − V) and the
        # update of θ̂_o (ObjectController, (4.15)–(4.19) with K_λ = K_1^o, K_o = K_2^o).
        refs = super().step(desired, p, R, V_o, contact_wrenches, dt)
        self.e1_o = -self.e_o  # (6.18) X_o − X_o^d
        self.e2_o = -self.s_o  # (6.18) V − α_o
        # (6.21): − e_1^o − K_3^o σ(e_2^o).
        self.F_o_r = (
            self.F_o_r
            - self.e1_o
            - self.K3_o * switching(self.e2_o, self.boundary_layer, self.boundary_shape)
        )
        refs.wrench_required = self.grasp.distribute(self.F_o_r, self.F_int_d).reshape(self.N, 6)
        return refs  # (6.22)
