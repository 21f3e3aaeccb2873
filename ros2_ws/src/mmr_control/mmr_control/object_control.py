# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Object-level coordinated VDC (thesis Ch. 4.4.2, steps 1-2): the coordinator's core.

Every control period, from the desired object motion, the measured object pose and twist and
the measured contact wrenches:

* (4.15) required object twist ``^oV^r = ^oV^d + K_λ e_o``;
* (4.17) filtered internal forces, ``d/dt F̃ = λ_f (F - F̃)`` for the desired and the measured;
* (4.16) required contact twists ``V_c^r = ^oU_Tc^T (Γ^T ^oV^r + Ω^T K_f (F̃^d_int - F̃_int))``;
* (4.19) required object wrench ``^oF*^r = Y_o θ̂_o + K_o (^oV^r - ^oV)`` with the adaptation
  ``dθ̂_o/dt = ρ_o Y_o^T (^oV^r - ^oV)``;
* (4.20) required contact wrenches ``^TcF^r = ^TcU_o [Φ_m Φ_f] [^oF*^r; F_int^d]``.

Conventions (docs/control.md): twists and wrenches of the object in its actual frame {O},
[linear; angular]; contact quantities in each grasp frame {T_ic}. The pose error is
``e_o = [R^T (p_d - p); log(R^T R_d)]`` (the error in {O}), and the desired twist is carried
into {O}: ``[R^T ṗ_d; R^T ω_d]``. Printed (4.15) reads ``^oV^r = ^oV^r + K_λ e_o``: the right-hand
``^oV^r`` is a typo for ``^oV^d``. The adaptation law prints ``ρ_o Y_o s_o``; with θ̂_o (13,) and
s_o (6,) it is ``ρ_o Y_o^T s_o`` (as (4.23) prints for the actuators).

No rclpy: arrays in, arrays out, explicit ``dt``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from mmr_control.grasp import Grasp, object_regressor
from mmr_control.rigid_body import GRAVITY, RigidBodyParams
from mmr_control.spatial import cross
from mmr_control.trajectory import TrajectorySample

__all__ = [
    'ObjectControlGains',
    'ObjectController',
    'ContactReferences',
    'internal_force_reference',
    'nominal_object_params',
]


@dataclass(frozen=True)
class ObjectControlGains:
    """Gains of the object level (scalars multiply identities)."""

    K_lambda: float  # (4.15) [1/s]
    K_o: float  # (4.19)
    rho_o: float  # (4.19) adaptation
    K_f: float = 0.0  # (4.16) internal-force gain
    lambda_f: float = 20.0  # (4.17) filter bandwidth [1/s]

    @classmethod
    def for_law(cls, law: str, gains: Mapping[str, float]) -> ObjectControlGains:
        """The object-level gains a law uses.

        ``vdc``: the scenario's K_λ, K_o, ρ_o, K_f, λ_f. ``computed_torque`` (the baseline):
        the nominal object dynamics as feedforward, no adaptation and no object-level feedback
        (its robots close the loop on the grasp pose themselves).
        """
        if law == 'computed_torque':
            return cls(K_lambda=0.0, K_o=0.0, rho_o=0.0, K_f=0.0)
        return cls(
            K_lambda=float(gains['K_lambda']),
            K_o=float(gains['K_o']),
            rho_o=float(gains['rho_o']),
            K_f=float(gains.get('K_f', 0.0)),
            lambda_f=float(gains.get('lambda_f', 20.0)),
        )


@dataclass
class ContactReferences:
    """What the coordinator sends robot i, stacked over the N robots (rows).

    All in each grasp frame {T_ic}, [linear; angular].
    """

    twist_required: np.ndarray  # (N, 6) V_ic^r (4.16) [m/s, rad/s]
    twist_required_dot: np.ndarray  # (N, 6) d/dt V_ic^r [m/s², rad/s²]
    wrench_required: np.ndarray  # (N, 6) ^TicF^r (4.20) [N, N·m]
    twist_desired: np.ndarray  # (N, 6) V_ic^d: the desired object twist carried to the grasp
    twist_desired_dot: np.ndarray  # (N, 6) its derivative
    pose_desired: list[pin.SE3]  # N world placements of the desired grasp frames


def nominal_object_params(params: str) -> RigidBodyParams:
    """The object's parameters in {O} as the URDF gives them (the controllers' belief)."""
    from mmr_description import parameters

    o = parameters(params)['object']
    ixx, iyy, izz = (float(v) for v in o['inertia'])
    # The object frame is its centre of mass (object.urdf.xacro): first moments are zero.
    return RigidBodyParams('object', float(o['mass']), 0.0, 0.0, 0.0, ixx, 0.0, 0.0, iyy, 0.0, izz)


def internal_force_reference(grasp: Grasp, lambda_d: Sequence[float] | None) -> np.ndarray:
    """Desired internal-force coordinates F_int^d (6(N-1),) of (4.8) from a scenario's λ_Id.

    * 3 numbers ``[λx, λy, λz]`` (the thesis's λ_Id, Ch. 5.5/7.4): every robot pushes this force
      [N] on the object, expressed in its own grasp frame (x = approach direction, so λx > 0
      squeezes); the set is projected onto the internal wrenches by ρ^T (5.8)/(7.10), which
      removes any net wrench, then mapped to coordinates by (4.8).
    * 6(N-1) numbers: F_int^d itself. None or empty: zero.
    """
    n = grasp.N
    if lambda_d is None or len(lambda_d) == 0:
        return np.zeros(6 * (n - 1))
    lam = np.asarray(lambda_d, dtype=float)
    if lam.shape == (3,):
        full = np.zeros(6 * n)
        for i in range(n):
            full[6 * i : 6 * i + 3] = lam
        return grasp.internal_force(grasp.internal_wrenches(full))
    if lam.shape == (6 * (n - 1),):
        return lam.copy()
    raise ValueError(f'lambda_d must have 3 or 6(N-1) = {6 * (n - 1)} entries, got {lam.size}')


class ObjectController:
    """The object level of the coordinated law (module docstring).

    Parameters
    ----------
    grasp_placements : sequence of pin.SE3
        ^oT_ic of each robot's grasp frame in the object frame.
    object_params : RigidBodyParams
        Nominal object parameters in {O} (the initial θ̂_o).
    gains : ObjectControlGains
    internal_force_desired : (6(N-1),) array
        F_int^d (:func:`internal_force_reference`).
    gravity : (3,) array
        𝔤 in the world [m/s²].
    """

    def __init__(
        self,
        grasp_placements: Sequence[pin.SE3],
        object_params: RigidBodyParams,
        gains: ObjectControlGains,
        internal_force_desired: np.ndarray,
        gravity: np.ndarray = GRAVITY,
    ) -> None:
        self.placements = [pin.SE3(p) for p in grasp_placements]
        self.grasp = Grasp([(p.rotation, p.translation) for p in self.placements])
        self.N = self.grasp.N
        self.gains = gains
        self.theta_hat = object_params.theta().copy()
        self.theta_nominal = self.theta_hat.copy()
        self.F_int_d = self._checked_internal_force(internal_force_desired)
        #: False: position control only (F_int^d held at zero, see ``make_object_policy``).
        self.internal_force_control = True
        self.gravity = np.asarray(gravity, dtype=float)
        self.F_int_d_filt = self.F_int_d.copy()  # (4.17) start at the reference
        self.F_int_filt: np.ndarray | None = None  # starts at the first measurement
        # Last values, for the status/recording.
        self.e_o = np.zeros(6)
        self.s_o = np.zeros(6)
        self.V_r = np.zeros(6)
        self.F_o_r = np.zeros(6)
        self.F_int = np.zeros(6 * (self.N - 1))

    def _checked_internal_force(self, F_int_d: np.ndarray) -> np.ndarray:
        F = np.asarray(F_int_d, dtype=float)
        if F.shape != (6 * (self.N - 1),):
            raise ValueError(
                f'internal_force_desired has shape {F.shape}, expected '
                f'({6 * (self.N - 1)},) for N = {self.N}'
            )
        return F

    def set_internal_force_desired(self, F_int_d: np.ndarray) -> None:
        """A new F_int^d (6(N-1),) of (4.8) from the next ``step`` on.

        The (4.17) filter of the desired internal force keeps its state and moves toward the
        new value with bandwidth λ_f (no step in the reference the law feeds back), and the
        adapted θ̂_o is kept. Raises ValueError on a wrong shape, a value not finite, or with
        internal-force control off (:attr:`internal_force_control`).
        """
        if not self.internal_force_control:
            raise ValueError('internal-force control is off: F_int^d stays zero in the law')
        F = self._checked_internal_force(F_int_d)
        if not np.all(np.isfinite(F)):
            raise ValueError(f'internal_force_desired must be finite, got {F}')
        self.F_int_d = F.copy()

    def step(
        self,
        desired: TrajectorySample,
        p: np.ndarray,
        R: np.ndarray,
        V_o: np.ndarray,
        contact_wrenches: np.ndarray | None,
        dt: float,
    ) -> ContactReferences:
        """One control period.

        Parameters
        ----------
        desired : TrajectorySample
            X_o^d and its derivatives at this instant.
        p, R : (3,), (3, 3) arrays
            Measured object position [m] and orientation in the world.
        V_o : (6,) array
            Measured object twist ^oV in {O} [m/s, rad/s].
        contact_wrenches : (N, 6) array or None
            Measured ^TicF (exerted on the object) [N, N·m]; None: not measured (the
            internal-force loop holds its filter state).
        dt : float
            Control period [s] > 0.
        """
        if not dt > 0.0:
            raise ValueError(f'dt must be positive, got {dt}')
        g = self.gains
        Rt = R.T
        w = V_o[3:]
        # Desired twist carried into {O} and its derivative (d/dt(R^T x) = R^T ẋ - ω × R^T x).
        pd, Rd = desired.position, desired.rotation
        wd_world = np.array([0.0, 0.0, desired.dx[3]])
        dwd_world = np.array([0.0, 0.0, desired.ddx[3]])
        v_d = Rt @ desired.dx[:3]
        w_d = Rt @ wd_world
        V_d = np.concatenate([v_d, w_d])
        dV_d = np.concatenate(
            [Rt @ desired.ddx[:3] - cross(w, v_d), Rt @ dwd_world - cross(w, w_d)]
        )
        # (4.15) e_o in {O} and its exact rate: d/dt R^T(p_d - p) = R^T ṗ_d - v - ω × e_p, and
        # with R_e = R^T R_d, Ṙ_e = [w_d - w]× R_e, so d/dt log(R_e) = Jlog3(R_e) R_e^T (w_d - w).
        e_p = Rt @ (pd - p)
        R_e = Rt @ Rd
        e_r = pin.log3(R_e)
        self.e_o = np.concatenate([e_p, e_r])
        de_o = np.concatenate([v_d - V_o[:3] - cross(w, e_p), pin.Jlog3(R_e) @ R_e.T @ (w_d - w)])
        V_r = V_d + g.K_lambda * self.e_o  # (4.15), typo corrected
        dV_r = dV_d + g.K_lambda * de_o
        # (4.17) internal-force filters.
        if contact_wrenches is not None:
            Fc = np.asarray(contact_wrenches, dtype=float).reshape(6 * self.N)
            self.F_int = self.grasp.internal_force(Fc)  # (4.8)
            if self.F_int_filt is None:
                self.F_int_filt = self.F_int.copy()
            self.F_int_filt += dt * g.lambda_f * (self.F_int - self.F_int_filt)
        self.F_int_d_filt += dt * g.lambda_f * (self.F_int_d - self.F_int_d_filt)
        # (4.16): contact twists; the internal-force term and its derivative from (4.17).
        Vc_r = self.grasp.contact_twists(V_r)
        dVc_r = self.grasp.contact_twists(dV_r)
        if g.K_f and self.F_int_filt is not None:
            M = self.grasp.U_oTc.T @ self.grasp.Omega.T
            err = self.F_int_d_filt - self.F_int_filt
            derr = g.lambda_f * (
                (self.F_int_d - self.F_int_d_filt) - (self.F_int - self.F_int_filt)
            )
            Vc_r = Vc_r + g.K_f * (M @ err)
            dVc_r = dVc_r + g.K_f * (M @ derr)
        # (4.19) object control and adaptation.
        g_o = Rt @ self.gravity
        Y_o = object_regressor(V_o, V_r, dV_r, g_o)
        self.s_o = V_r - V_o
        self.F_o_r = Y_o @ self.theta_hat + g.K_o * self.s_o
        self.theta_hat += dt * g.rho_o * (Y_o.T @ self.s_o)
        self.V_r = V_r
        # (4.20) contact wrenches.
        Fc_r = self.grasp.distribute(self.F_o_r, self.F_int_d)
        # Desired grasp poses and twists (for the computed-torque baseline and the records).
        T_d = pin.SE3(Rd, pd)
        Vc_d = self.grasp.contact_twists(V_d)
        dVc_d = self.grasp.contact_twists(dV_d)
        return ContactReferences(
            twist_required=Vc_r.reshape(self.N, 6),
            twist_required_dot=dVc_r.reshape(self.N, 6),
            wrench_required=Fc_r.reshape(self.N, 6),
            twist_desired=Vc_d.reshape(self.N, 6),
            twist_desired_dot=dVc_d.reshape(self.N, 6),
            pose_desired=[T_d * pl for pl in self.placements],
        )
