# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Adaptive VDC of a follower platform (thesis Ch. 3.4.2, (3.34)–(3.38)), pure numpy.

Three rigid bodies — the platform {o} (here with the arm held still, lumped into it) and the two
driven wheels {w}, w ∈ {R, L} — and two wheel actuators:

* required wheel rates (3.34): ``q̇_r = q̇_d + λ_f (q_d − q)``, ``q̈_r = q̈_d + λ_f (q̇_d − q̇)``
  (departure 1), platform ``V_r,o = J_v q̇_r`` and wheels
  ``V_r,w = ^oU_w^T V_r,o + Z q̇_r,w`` (the twist of a wheel carried by the platform);
* required net wrenches (3.35) ``F*_r,j = Y_j θ̂_j + K_j (V_r,j − V_j)`` with the regressor
  ``Y_j`` of Appendix I (:func:`mmr_control.rigid_body.regressor`) and the adaptation
  ``θ̂̇_j = ρ_j Y_j^T (V_r,j − V_j)`` (departure 2), j ∈ {o, R, L};
* the backward pass (3.36) ``F_r,o = F*_r,o + Σ_w ^oU_w F*_r,w``;
* wheel actuators (3.37) ``τ*_a = Y_a θ̂_a + K_a (q̇_r − q̇)`` with ``Y_a = [q̈_r, sgn q̇_r,
  q̇_r, 1]`` (AI-56, :func:`mmr_control.actuator.actuator_regressor`) and
  ``θ̂̇_a = ρ_a Y_a^T (q̇_r − q̇)``;
* input torques (3.38) ``τ = τ*_a + J_v^T F_r,o + Z^T F*_r,w`` (departure 3).

Departures from the printed thesis:

1. (3.34) prints ``q̇_r = q̇_d + λ(q̇_d − q̇)``; its derivative would need the measured wheel
   acceleration. The VDC form of Zhu (2010) is used, with ``q_d = ∫ q̇_d dt`` (started at the
   measured q, the error clamped to ``e_max`` while the torques saturate). λ_f = 0 gives
   ``q̇_r = q̇_d``, where both forms agree.
2. The adaptation printed ``θ̂̇ = −ρ Y^T s`` with ``s = V_r − V`` has the destabilising sign; the
   update of Zhu (2010) ``ρ Y^T (V_r − V)`` is used, with θ̂ projected onto a box around the
   initial estimate (``theta_bound``: ± that fraction of |θ̂₀|, at least ``theta_floor``).
3. (3.38) maps the platform wrench through S^T only; the wheels' own required moment about their
   axes, ``Z^T F*_r,w`` (their spin inertia), is added, by the virtual power of the no-slip map
   (as in docs/vdc_core.md, departure 7). With true θ, zero gains and ``q̇_r = q̇`` the torques
   equal ``S^T rnea`` of the constrained pinocchio model (``test_formation_vdc.py``).
4. (3.37) uses ``q̇_d − q̇`` in the feedback; ``q̇_r − q̇`` is used (equal for λ_f = 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mmr_control.actuator import actuator_regressor
from mmr_control.rigid_body import GRAVITY, RigidBodyParams, regressor
from mmr_control.rotations import rot_z
from mmr_control.spatial import motion_cross, transform_matrix

__all__ = ['PlatformGains', 'PlatformVDC', 'composite_platform_params']

_Z = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


@dataclass(frozen=True)
class PlatformGains:
    """Gains of (3.34)–(3.37). Thesis Ch. 3.5: K_af = 5, K_of = 2, K_fw = 2, ρ_of = 0.7,
    ρ_afw = 0.8 (ρ_afw read as the wheels' and the actuators' adaptation gain).

    Attributes
    ----------
    K_o, K_w : float
        Platform and wheel twist-error gains K_of, K_fw [N/(m/s)] and [N·m/(rad/s)].
    K_a : float
        Actuator gain K_af [N·m/(rad/s)].
    rho_o, rho_w, rho_a : float
        Adaptation gains (diagonal, equal entries) [θ-units per (N·s) etc.].
    lambda_f : float
        λ_f of (3.34) [1/s].
    e_max : float
        Clamp of the wheel position error q_d − q [rad].
    theta_bound, theta_floor : float
        Projection box of θ̂ (fraction of |θ̂₀|, minimum half-width).
    tau_max : float
        Wheel torque bound [N·m] applied by :meth:`PlatformVDC.step` (below the traction
        limit μ N r, so that a saturated wheel does not slip).
    """

    K_o: float = 2.0
    K_w: float = 2.0
    K_a: float = 5.0
    rho_o: float = 0.7
    rho_w: float = 0.8
    rho_a: float = 0.8
    lambda_f: float = 0.0
    e_max: float = 0.5
    theta_bound: float = 0.5
    theta_floor: float = 1e-3
    tau_max: float = float('inf')

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            if not getattr(self, name) >= 0.0:
                raise ValueError(f'platform gains: {name} must be ≥ 0, got {getattr(self, name)}')


def composite_platform_params(mmr, q_arm) -> RigidBodyParams:
    """The platform with the arm held rigid at ``q_arm``, as one body in ``base_link``.

    Parameters
    ----------
    mmr : mmr_control.model.MMRModel
    q_arm : (4,) array
        Held arm angles [rad].
    """
    import pinocchio as pin

    from mmr_description import ARM_JOINTS

    q = mmr.configuration(np.zeros(3), np.concatenate([np.zeros(2), np.asarray(q_arm, float)]))
    model, data = mmr.model, mmr.data
    pin.forwardKinematics(model, data, q)
    root = model.getJointId('root_joint')
    I = pin.Inertia(model.inertias[root])
    oMb = data.oMi[root]
    for name in ARM_JOINTS:
        j = model.getJointId(name)
        I = I + (oMb.inverse() * data.oMi[j]).act(model.inertias[j])
    return RigidBodyParams.from_pinocchio_inertia(I, 'platform+arm')


@dataclass
class PlatformVDC:
    """Adaptive VDC of a two-wheel platform (module docstring), one control period per call.

    Parameters
    ----------
    wheel_placements : list of 2 (R (3, 3), p (3,))
        ``base_link`` → wheel joint frame at zero wheel angle (the wheel turns about its z).
    J_v : (6, 2) array
        No-slip map ``V_o = J_v q̇`` (:func:`mmr_control.vdc.wheel_map_from_geometry`).
    theta_o : (13,) array
        Initial θ̂ of the platform (AI-43..55).
    theta_w : (2, 13) array
        Initial θ̂ of the wheels.
    theta_a : (2, 4) array
        Initial θ̂_a of the wheel actuators [J_m, k_c, k_v, c] (AI-57).
    gains : PlatformGains
    """

    wheel_placements: list
    J_v: np.ndarray
    theta_o: np.ndarray
    theta_w: np.ndarray
    theta_a: np.ndarray
    gains: PlatformGains = field(default_factory=PlatformGains)

    def __post_init__(self) -> None:
        self.J_v = np.asarray(self.J_v, dtype=float).reshape(6, 2)
        self.theta_o = np.array(self.theta_o, dtype=float).reshape(13)
        self.theta_w = np.array(self.theta_w, dtype=float).reshape(2, 13)
        self.theta_a = np.array(self.theta_a, dtype=float).reshape(2, 4)
        g = self.gains
        self._bounds = [
            (
                th - np.maximum(g.theta_bound * np.abs(th), g.theta_floor),
                th + np.maximum(g.theta_bound * np.abs(th), g.theta_floor),
            )
            for th in (self.theta_o.copy(), self.theta_w.copy(), self.theta_a.copy())
        ]
        self.q_d: np.ndarray | None = None
        self.signals: dict[str, np.ndarray] = {}

    @classmethod
    def from_model(
        cls, mmr, q_arm, gains: PlatformGains | None = None, theta_scale: float = 1.0
    ) -> PlatformVDC:
        """From :class:`mmr_control.model.MMRModel`: θ̂₀ = ``theta_scale`` × the URDF values.

        The platform body is the platform with the arm held at ``q_arm``
        (:func:`composite_platform_params`); the actuators start at θ̂_a = 0.
        """
        from mmr_description import WHEEL_JOINTS

        model = mmr.model
        placements, thetas = [], []
        for name in WHEEL_JOINTS:
            j = model.getJointId(name)
            M = model.jointPlacements[j]
            placements.append((M.rotation.copy(), M.translation.copy()))
            thetas.append(RigidBodyParams.from_pinocchio_inertia(model.inertias[j], name).theta())
        q0 = mmr.configuration(np.zeros(3), np.zeros(6))
        S = mmr.velocity_map(q0, 'wheels')
        J_v = np.zeros((6, 2))
        J_v[[0, 1, 5]] = S[mmr.base_v_indices][:, :2]
        th_o = composite_platform_params(mmr, q_arm).theta()
        return cls(
            placements,
            J_v,
            theta_scale * th_o,
            theta_scale * np.array(thetas),
            np.zeros((2, 4)),
            gains or PlatformGains(),
        )

    def reset(self) -> None:
        """Forget the integrated wheel reference q_d (next call restarts it at the measured q)."""
        self.q_d = None

    def wheel_transforms(self, q: np.ndarray) -> list[np.ndarray]:
        """``^oU_w`` (6, 6) of both wheels at wheel angles q [rad], (3.8)."""
        return [
            transform_matrix(R @ rot_z(q[k]), p) for k, (R, p) in enumerate(self.wheel_placements)
        ]

    def torques(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        qd_r: np.ndarray,
        qdd_r: np.ndarray,
        V_o: np.ndarray,
        R_IB: np.ndarray,
        dt: float = 0.0,
        gains_on: bool = True,
    ) -> np.ndarray:
        """(3.35)–(3.38) for given required rates; adapts θ̂ over dt [s] (0: no adaptation).

        Parameters
        ----------
        q, qd : (2,) arrays
            Wheel angles [rad] and rates [rad/s] (right, left).
        qd_r, qdd_r : (2,) arrays
            Required wheel rates [rad/s] and their derivatives [rad/s²].
        V_o : (6,) array
            Measured platform twist in ``base_link`` [m/s, rad/s].
        R_IB : (3, 3) array
            Platform orientation in the world.
        dt : float
            Adaptation step [s].
        gains_on : bool
            False: K_o = K_w = K_a = 0 (for the model identity tests).

        Returns
        -------
        (2,) array
            Wheel torques [N·m].
        """
        g = self.gains
        q, qd = np.asarray(q, float), np.asarray(qd, float)
        qd_r, qdd_r = np.asarray(qd_r, float), np.asarray(qdd_r, float)
        V_o = np.asarray(V_o, float)
        g_o = R_IB.T @ GRAVITY
        Vr_o = self.J_v @ qd_r
        dVr_o = self.J_v @ qdd_r
        Y_o = regressor(V_o, Vr_o, dVr_o, g_o)
        s_o = Vr_o - V_o
        F_o = Y_o @ self.theta_o + (g.K_o if gains_on else 0.0) * s_o  # (3.35), j = o
        tau_w = np.zeros(2)
        Ys_w, ss_w = [], []
        for k, U in enumerate(self.wheel_transforms(q)):
            UT = U.T
            V_w = UT @ V_o + _Z * qd[k]
            Vr_w = UT @ Vr_o + _Z * qd_r[k]
            dVr_w = UT @ dVr_o + _Z * qdd_r[k] + motion_cross(UT @ Vr_o) @ (_Z * qd[k])
            R_w = U[:3, :3]
            Y_w = regressor(V_w, Vr_w, dVr_w, R_w.T @ g_o)
            s_w = Vr_w - V_w
            Fs_w = Y_w @ self.theta_w[k] + (g.K_w if gains_on else 0.0) * s_w  # (3.35), j = w
            F_o = F_o + U @ Fs_w  # (3.36)
            tau_w[k] = _Z @ Fs_w
            Ys_w.append(Y_w)
            ss_w.append(s_w)
        Y_a = actuator_regressor(qd_r, qdd_r)
        s_a = qd_r - qd
        tau_a = (Y_a * self.theta_a).sum(1) + (g.K_a if gains_on else 0.0) * s_a  # (3.37)
        tau = tau_a + self.J_v.T @ F_o + tau_w  # (3.38)
        if dt > 0.0:
            self.theta_o = np.clip(self.theta_o + dt * g.rho_o * Y_o.T @ s_o, *self._bounds[0])
            for k in range(2):
                self.theta_w[k] = np.clip(
                    self.theta_w[k] + dt * g.rho_w * Ys_w[k].T @ ss_w[k],
                    self._bounds[1][0][k],
                    self._bounds[1][1][k],
                )
            self.theta_a = np.clip(
                self.theta_a + dt * g.rho_a * Y_a * s_a[:, None], *self._bounds[2]
            )
        self.signals = {'s_o': s_o, 's_a': s_a, 'tau_a': tau_a, 'F_o': F_o}
        return tau

    def step(
        self,
        qd_d: np.ndarray,
        qdd_d: np.ndarray,
        q: np.ndarray,
        qd: np.ndarray,
        V_o: np.ndarray,
        R_IB: np.ndarray,
        dt: float,
    ) -> np.ndarray:
        """One control period: (3.34), then :meth:`torques` with adaptation over dt [s].

        Parameters
        ----------
        qd_d, qdd_d : (2,) arrays
            Desired wheel rates from the kinematic control and (3.2) [rad/s], their
            derivatives [rad/s²].
        q, qd, V_o, R_IB
            As in :meth:`torques`.
        dt : float
            Control period [s].

        Returns
        -------
        (2,) array
            Wheel torques [N·m].
        """
        g = self.gains
        q = np.asarray(q, float)
        if self.q_d is None:
            self.q_d = q.copy()
        e = np.clip(self.q_d - q, -g.e_max, g.e_max)
        qd_r = np.asarray(qd_d, float) + g.lambda_f * e  # (3.34), Zhu's form
        qdd_r = np.asarray(qdd_d, float) + g.lambda_f * (np.asarray(qd_d, float) - qd)
        tau = self.torques(q, qd, qd_r, qdd_r, V_o, R_IB, dt)
        self.q_d = q + e + np.asarray(qd_d, float) * dt
        return np.clip(tau, -g.tau_max, g.tau_max)
