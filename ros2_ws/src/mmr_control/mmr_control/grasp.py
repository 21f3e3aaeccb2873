# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The grasped object: kinematics (4.1), load distribution (4.4)-(4.8), internal forces (5.8).

Frames: {o} the object frame (its origin at the centre of mass in the thesis; any body frame
works), {T_ic} the grasp frame of robot i, rigidly fixed to the object (Assumption 4.2). Contact
wrenches ``^{T_ic}F`` are the wrenches the end-effectors exert **on the object**, in {T_ic}
(docs/topics.md, ``/mmr<i>/ee_wrench``).

* (4.1)  ``V_c = ^oU_Tc^T Γ^T ^oV = J_o ^oV``, ``Γ = [I_6 … I_6]`` (6, 6N).
* (4.4)  ``^oF* = Γ ^oU_Tc ^TcF = J_o^T ^TcF``.
* (4.5)  ``^TcF = ^TcU_o [Φ_m Φ_f] [^oF*; F_int]``, (4.6) ``Γ Φ_m = I``, ``Γ Φ_f = 0``,
  (4.7) ``[Γ; Ω] = [Φ_m Φ_f]^{-1}``, (4.8) ``F_int = Ω ^oU_Tc ^TcF``.
* (5.8)/(7.10) ``F_I = ρ^T λ_I`` with ``ρ^T = I_6N - J_o (J_o^T J_o)^{-1} J_o^T`` the projector on
  the null space of ``J_o^T`` (7.11): contact wrenches that exert no net wrench on the object.

Choice of Φ_m, Φ_f (the thesis leaves them open): ``Φ_m = W Γ^T`` with load-sharing weights
``w_i`` (``W = blockdiag(w_i I_6)``, Σ w_i = 1, default equal) or the minimum-norm distribution
``Φ_m = ^oU_Tc (J_o^T)^+`` (``load_sharing='min_norm'``, which makes (4.5) coincide with (7.9));
``Φ_f = (I - Φ_m Γ) E`` with ``E = [I_6(N-1); 0]``. With equal weights the internal force
coordinates are ``F_int,i = F̄_i - F̄_N`` (i < N), ``F̄_i = ^oU_Tic ^TicF`` the contact wrenches
moved to {o}: for N = 2, ``F_int = F̄_1 - F̄_2``, the squeeze.
"""

from collections.abc import Sequence

import numpy as np

from mmr_control.rigid_body import RigidBodyParams, fill_regressors
from mmr_control.spatial import transform_matrix


class Grasp:
    """Grasp matrices of N ≥ 2 robots rigidly holding one object.

    Parameters
    ----------
    placements : sequence of (rotation (3, 3), translation (3,))
        ``(^oR_Tic, ^or_o,Tic)``: placement of each grasp frame {T_ic} in {o} [m].
    load_sharing : 'equal' | 'min_norm' | sequence of N floats
        Choice of Φ_m (module docstring); explicit weights must be positive (normalised here).

    Attributes
    ----------
    N : int
    U_oTc : (6N, 6N) array
        ``^oU_Tc = blockdiag(^oU_Tic)`` (4.1).
    Gamma : (6, 6N) array
    J_o : (6N, 6) array
    Phi_m : (6N, 6) array
    Phi_f : (6N, 6(N-1)) array
    Omega : (6(N-1), 6N) array
    rho_T : (6N, 6N) array
        ``ρ^T`` of (5.8) (corrected).

    Raises
    ------
    ValueError
        N < 2, bad shapes, non-positive weights, an unknown ``load_sharing``.
    """

    def __init__(
        self,
        placements: Sequence[tuple[np.ndarray, np.ndarray]],
        load_sharing: str | Sequence[float] = 'equal',
    ) -> None:
        N = len(placements)
        if N < 2:
            raise ValueError(f'Grasp: N = {N} robots; a cooperative grasp needs N >= 2')
        self.N = N
        U = np.zeros((6 * N, 6 * N))
        for i, (R, p) in enumerate(placements):
            R = np.asarray(R, dtype=float)
            p = np.asarray(p, dtype=float)
            if R.shape != (3, 3) or p.shape != (3,):
                raise ValueError(
                    f'Grasp: placement {i} must be (rotation (3, 3), translation (3,)), '
                    f'got {R.shape}, {p.shape}'
                )
            if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
                raise ValueError(f'Grasp: rotation of placement {i} is not a rotation matrix')
            U[6 * i : 6 * i + 6, 6 * i : 6 * i + 6] = transform_matrix(R, p)
        self.U_oTc = U
        self.U_Tco = np.linalg.inv(U)  # ^TcU_o
        self.Gamma = np.tile(np.eye(6), (1, N))
        self.J_o = U.T @ self.Gamma.T  # (4.1)
        JtJ = self.J_o.T @ self.J_o
        self.J_o_T_pinv = self.J_o @ np.linalg.inv(JtJ)  # (J_o^T)^+ (6N, 6)
        if isinstance(load_sharing, str):
            if load_sharing == 'equal':
                self.Phi_m = self.Gamma.T / N
            elif load_sharing == 'min_norm':
                self.Phi_m = U @ self.J_o_T_pinv
            else:
                raise ValueError(
                    f"Grasp: unknown load_sharing {load_sharing!r} ('equal', 'min_norm' or N "
                    'weights)'
                )
        else:
            w = np.asarray(load_sharing, dtype=float)
            if w.shape != (N,) or np.any(w <= 0) or not np.all(np.isfinite(w)):
                raise ValueError(f'Grasp: load_sharing weights must be {N} positive numbers')
            self.Phi_m = np.kron((w / w.sum())[:, None], np.eye(6))
        E = np.zeros((6 * N, 6 * (N - 1)))
        E[: 6 * (N - 1)] = np.eye(6 * (N - 1))
        self.Phi_f = (np.eye(6 * N) - self.Phi_m @ self.Gamma) @ E
        Phi = np.hstack([self.Phi_m, self.Phi_f])
        if np.linalg.cond(Phi) > 1e10:
            raise ValueError('Grasp: [Phi_m Phi_f] is singular for this load sharing')
        inv = np.linalg.inv(Phi)  # (4.7)
        self.Omega = inv[6:]
        self.rho_T = np.eye(6 * N) - self.J_o_T_pinv @ self.J_o.T  # (5.8) corrected
        self._Y = np.zeros((1, 6, 13))

    # ------------------------------------------------------------------ kinematics
    def contact_twists(self, V_o: np.ndarray) -> np.ndarray:
        """``V_c = J_o ^oV`` (6N,) (4.1): grasp-frame twists from the object twist (6,)."""
        return self.J_o @ np.asarray(V_o, dtype=float)

    # ------------------------------------------------------------------ wrenches
    def net_wrench(self, F_c: np.ndarray) -> np.ndarray:
        """``^oF* = Γ ^oU_Tc ^TcF`` (6,) (4.4) from the contact wrenches (6N,)."""
        return self.J_o.T @ self._check_Fc(F_c)

    def internal_force(self, F_c: np.ndarray) -> np.ndarray:
        """``F_int = Ω ^oU_Tc ^TcF`` (6(N-1),) (4.8) from the contact wrenches (6N,)."""
        return self.Omega @ (self.U_oTc @ self._check_Fc(F_c))

    def distribute(self, F_o: np.ndarray, F_int: np.ndarray) -> np.ndarray:
        """Contact wrenches ``^TcF`` (6N,) of (4.5)/(4.20) from ``^oF*`` (6,) and ``F_int``."""
        F_int = np.asarray(F_int, dtype=float)
        if F_int.shape != (6 * (self.N - 1),):
            raise ValueError(
                f'F_int has shape {F_int.shape}, expected ({6 * (self.N - 1)},) for N = {self.N}'
            )
        return self.U_Tco @ (self.Phi_m @ np.asarray(F_o, dtype=float) + self.Phi_f @ F_int)

    def _check_Fc(self, F_c: np.ndarray) -> np.ndarray:
        F_c = np.asarray(F_c, dtype=float)
        if F_c.shape != (6 * self.N,):
            raise ValueError(
                f'contact wrenches have shape {F_c.shape}, expected ({6 * self.N},) for '
                f'N = {self.N}'
            )
        return F_c

    # ------------------------------------------------------------------ λ_I, (5.8)/(7.10)
    def internal_wrenches(self, lambda_I: np.ndarray) -> np.ndarray:
        """``F_I = ρ^T λ_I`` (6N,) (7.10), λ_I (6N,) [N, N·m]."""
        return self.rho_T @ self._check_Fc(lambda_I)

    def lambda_from_internal_force(self, F_int: np.ndarray) -> np.ndarray:
        """The minimum-norm λ_I (6N,) whose ``ρ^T λ_I`` has internal coordinates ``F_int`` (4.8).

        ``λ_I = ^TcU_o Φ_f F_int``, which lies in the range of ρ^T (so ``ρ^T λ_I = λ_I``).
        """
        return self.distribute(np.zeros(6), F_int)

    def internal_force_from_lambda(self, lambda_I: np.ndarray) -> np.ndarray:
        """``F_int`` (4.8) of the internal wrenches ``ρ^T λ_I``."""
        return self.internal_force(self.internal_wrenches(lambda_I))


def object_regressor(
    V_o: np.ndarray,
    Vr_o: np.ndarray,
    dVr_o: np.ndarray,
    g_o: np.ndarray,
) -> np.ndarray:
    """Object regressor ``Y_o`` (6, 13) of (4.3)/(4.19): Appendix I applied to the object.

    ``Y_o θ_o = M_o ^oV̇_r + C_o ^oV_r + G_o`` with ``θ_o = RigidBodyParams.theta()`` of the
    object in {o}; ``g_o = ^oR_I 𝔤`` (3,) [m/s²].
    """
    from mmr_control.rigid_body import regressor

    return regressor(V_o, Vr_o, dVr_o, g_o)


def object_wrench(params: RigidBodyParams, V_o, dV_o, g_o) -> np.ndarray:
    """Newton-Euler wrench ``^oF = Y_o θ_o`` (6,) (4.3) the robots must apply to the object."""
    Y = np.zeros((1, 6, 13))
    acc = np.array(dV_o, dtype=float).reshape(1, 6)
    acc[0, :3] += g_o
    V = np.asarray(V_o, dtype=float)
    fill_regressors(Y, V[3:].reshape(1, 3), V.reshape(1, 6), acc)
    return Y[0] @ params.theta()
