# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Rigid-body dynamics in linear-parameter form, thesis (2.32)-(2.34), (4.10), Appendix I.

For a rigid body with body frame B (origin anywhere on the body, not necessarily the centre of
mass), twist ``V = [v; w]`` (6,) in B and the required twist ``V_r`` with its time derivative,

.. math::
    Y_B(V, V_r, \\dot V_r, {}^B g)\\,\\theta_B = M_B \\dot V_r + C_B(w) V_r + G_B   (2.34)

with ``M_B``, ``C_B`` and ``G_B`` of (2.32). With ``V_r = V`` it is the Newton-Euler wrench
``F*_B`` (2.32) the rest of the system must apply to the body, expressed in B.

``θ_B`` (13,) is laid out exactly as (AI-43)-(AI-55), with ``c`` the centre of mass in B [m],
``I_c`` the rotational inertia about the centre of mass in B's axes (tensor entries, so
``I_c[0, 1] = -∫ x y dm``) [kg·m²]::

    θ = [m, m cx, m cy, m cz, m cx², m cy², m cz²,
         m cx cy - I_c[0,1], m cx cz - I_c[0,2], m cy cz - I_c[1,2],
         I_c[0,0], I_c[1,1], I_c[2,2]]

It is over-parametrised (θ[4:7] follow from θ[0:4]) because ``C_B(w) V_r`` with ``V_r ≠ V`` is
linear in these 13 numbers but not in the 10 standard ones; the adaptation laws (2.35)
estimate all 13 independently. The regressor entries are those of Appendix I with two typos
corrected (AI-7, AI-12); see docs/vdc_core.md.
"""

from dataclasses import dataclass

import numpy as np

from mmr_control.spatial import cross, skew

#: Gravity "reaction" vector 𝔤 in the inertial frame [m/s²] (thesis: 𝔤 = [0, 0, 9.81]ᵀ, z up).
GRAVITY = np.array([0.0, 0.0, 9.81])

#: Names of the 13 entries of θ_B, in order (AI-43)-(AI-55).
THETA_NAMES = (
    'm',
    'm*cx',
    'm*cy',
    'm*cz',
    'm*cx^2',
    'm*cy^2',
    'm*cz^2',
    'm*cx*cy-Ic_xy',
    'm*cx*cz-Ic_xz',
    'm*cy*cz-Ic_yz',
    'Ic_xx',
    'Ic_yy',
    'Ic_zz',
)


@dataclass(frozen=True)
class RigidBodyParams:
    """Inertial parameters of one rigid body in its body frame B.

    Attributes
    ----------
    name : str
        Body name, used in error messages.
    mass : float
        ``m`` [kg], > 0.
    mcx, mcy, mcz : float
        First moments ``m c`` [kg·m], ``c`` the centre of mass in B.
    ixx, ixy, ixz, iyy, iyz, izz : float
        Rotational inertia tensor about B's origin, in B's axes [kg·m²] (tensor entries:
        ``ixy = -∫ x y dm``).

    Raises
    ------
    ValueError
        Non-finite values, non-positive mass, or an inertia about the centre of mass that is not
        positive definite; the message names the body.
    """

    name: str
    mass: float
    mcx: float
    mcy: float
    mcz: float
    ixx: float
    ixy: float
    ixz: float
    iyy: float
    iyz: float
    izz: float

    def __post_init__(self) -> None:
        vals = np.array([getattr(self, f) for f in _NUMERIC_FIELDS], dtype=float)
        if not np.all(np.isfinite(vals)):
            raise ValueError(f'rigid body {self.name!r}: non-finite inertial parameters')
        if not self.mass > 0.0:
            raise ValueError(f'rigid body {self.name!r}: mass must be > 0 kg, got {self.mass}')
        eig = np.linalg.eigvalsh(self.inertia_com)
        if eig[0] <= 0.0:
            raise ValueError(
                f'rigid body {self.name!r}: inertia about the centre of mass is not positive '
                f'definite (eigenvalues {eig} kg·m²)'
            )

    # --- derived quantities -------------------------------------------------------------------
    @property
    def first_moment(self) -> np.ndarray:
        """``m c`` (3,) [kg·m]."""
        return np.array([self.mcx, self.mcy, self.mcz])

    @property
    def com(self) -> np.ndarray:
        """Centre of mass ``c`` in B (3,) [m]."""
        return self.first_moment / self.mass

    @property
    def inertia_origin(self) -> np.ndarray:
        """Rotational inertia about B's origin (3, 3) [kg·m²]."""
        return np.array(
            [
                [self.ixx, self.ixy, self.ixz],
                [self.ixy, self.iyy, self.iyz],
                [self.ixz, self.iyz, self.izz],
            ]
        )

    @property
    def inertia_com(self) -> np.ndarray:
        """Rotational inertia about the centre of mass, B's axes (3, 3) [kg·m²].

        ``I_c = I_o + m S(c)²`` (parallel axes; ``-m S(c)² = m(|c|² I - c cᵀ)``).
        """
        Sc = skew(self.com)
        return self.inertia_origin + self.mass * Sc @ Sc

    # --- θ_B ----------------------------------------------------------------------------------
    def theta(self) -> np.ndarray:
        """``θ_B`` (13,) in the layout of (AI-43)-(AI-55) (see :data:`THETA_NAMES`)."""
        m = self.mass
        c = self.com
        Ic = self.inertia_com
        return np.array(
            [
                m,
                m * c[0],
                m * c[1],
                m * c[2],
                m * c[0] ** 2,
                m * c[1] ** 2,
                m * c[2] ** 2,
                m * c[0] * c[1] - Ic[0, 1],
                m * c[0] * c[2] - Ic[0, 2],
                m * c[1] * c[2] - Ic[1, 2],
                Ic[0, 0],
                Ic[1, 1],
                Ic[2, 2],
            ]
        )

    @classmethod
    def from_theta(cls, theta: np.ndarray, name: str, rtol: float = 1e-9) -> 'RigidBodyParams':
        """Parameters from a physically consistent ``θ_B`` (13,).

        Raises
        ------
        ValueError
            Wrong shape, or ``θ[4:7]`` not equal to ``(m c_i)² / m`` within ``rtol`` (an
            estimate θ̂ need not be consistent: use :func:`theta_to_standard` for it).
        """
        theta = np.asarray(theta, dtype=float)
        if theta.shape != (13,):
            raise ValueError(f'rigid body {name!r}: theta must have shape (13,), got {theta.shape}')
        m = theta[0]
        if not m > 0.0:
            raise ValueError(f'rigid body {name!r}: theta[0] (mass) must be > 0, got {m}')
        h = theta[1:4]
        expected = h**2 / m
        scale = max(1.0, float(np.max(np.abs(theta))))
        if not np.allclose(theta[4:7], expected, rtol=rtol, atol=rtol * scale):
            raise ValueError(
                f'rigid body {name!r}: theta[4:7] = {theta[4:7]} inconsistent with '
                f'(m c_i)^2/m = {expected}'
            )
        return cls.from_standard(theta_to_standard(theta), name)

    def standard(self) -> np.ndarray:
        """The 10 standard parameters ``[m, m c, I_o xx, xy, xz, yy, yz, zz]`` (10,)."""
        return np.array(
            [self.mass, self.mcx, self.mcy, self.mcz]
            + [self.ixx, self.ixy, self.ixz, self.iyy, self.iyz, self.izz]
        )

    @classmethod
    def from_standard(cls, pi: np.ndarray, name: str) -> 'RigidBodyParams':
        """From ``[m, m c (3), I_o xx, xy, xz, yy, yz, zz]`` (10,) about B's origin."""
        pi = np.asarray(pi, dtype=float)
        if pi.shape != (10,):
            raise ValueError(f'rigid body {name!r}: standard parameters must be (10,)')
        return cls(name, *(float(x) for x in pi))

    # --- pinocchio ----------------------------------------------------------------------------
    @classmethod
    def from_pinocchio_inertia(cls, inertia: 'pin.Inertia', name: str) -> 'RigidBodyParams':  # noqa: F821
        """From a ``pin.Inertia`` expressed in B (mass, lever = c, inertia about the CoM)."""
        m = float(inertia.mass)
        c = np.asarray(inertia.lever, dtype=float)
        Sc = skew(c)
        Io = np.asarray(inertia.inertia, dtype=float) - m * Sc @ Sc
        return cls(name, m, *(m * c), Io[0, 0], Io[0, 1], Io[0, 2], Io[1, 1], Io[1, 2], Io[2, 2])

    def to_pinocchio_inertia(self) -> 'pin.Inertia':  # noqa: F821
        """The same body as a ``pin.Inertia`` (imports pinocchio)."""
        import pinocchio as pin

        return pin.Inertia(self.mass, self.com, self.inertia_com)

    def scaled(self, mass: float = 1.0, inertia: float = 1.0) -> 'RigidBodyParams':
        """A perturbed copy: mass × ``mass`` (centre of mass kept), ``I_c`` × ``inertia``.

        Parameters
        ----------
        mass, inertia : float
            Positive factors (1.0 = unchanged).
        """
        if not (mass > 0.0 and inertia > 0.0):
            raise ValueError(f'rigid body {self.name!r}: scale factors must be > 0')
        m = self.mass * mass
        c = self.com
        Sc = skew(c)
        Io = self.inertia_com * inertia - m * Sc @ Sc
        return RigidBodyParams(
            self.name, m, *(m * c), Io[0, 0], Io[0, 1], Io[0, 2], Io[1, 1], Io[1, 2], Io[2, 2]
        )

    # --- matrices of (2.32) -------------------------------------------------------------------
    def mass_matrix(self) -> np.ndarray:
        """``M_B`` (6, 6) of (2.32): ``[[m I, -m S(c)], [m S(c), I_c - m S(c)²]]``."""
        m = self.mass
        Sc = skew(self.com)
        M = np.zeros((6, 6))
        M[:3, :3] = m * np.eye(3)
        M[:3, 3:] = -m * Sc
        M[3:, :3] = m * Sc
        M[3:, 3:] = self.inertia_origin
        return M

    def coriolis_matrix(self, omega: np.ndarray) -> np.ndarray:
        """``C_B(w)`` (6, 6) of (2.32), skew-symmetric, ``w`` (3,) the body's angular velocity.

        ``[[m S(w), -m S(w) S(c)], [m S(c) S(w), S(w) I_c + I_c S(w) - m S(c) S(w) S(c)]]``;
        the printed lower-left block ``m S(w) S(c)`` is a typo (it breaks both the
        Newton-Euler identity and skew-symmetry).
        """
        m = self.mass
        Sc = skew(self.com)
        Sw = skew(np.asarray(omega, dtype=float))
        Ic = self.inertia_com
        C = np.zeros((6, 6))
        C[:3, :3] = m * Sw
        C[:3, 3:] = -m * Sw @ Sc
        C[3:, :3] = m * Sc @ Sw
        C[3:, 3:] = Sw @ Ic + Ic @ Sw - m * Sc @ Sw @ Sc
        return C

    def gravity_wrench(self, g_body: np.ndarray) -> np.ndarray:
        """``G_B`` (6,) of (2.32): ``[m ^B g; m S(c) ^B g]``, ``^B g = ^B R_I 𝔤`` (3,) [m/s²]."""
        g = np.asarray(g_body, dtype=float)
        return np.concatenate([self.mass * g, cross(self.first_moment, g)])


_NUMERIC_FIELDS = ('mass', 'mcx', 'mcy', 'mcz', 'ixx', 'ixy', 'ixz', 'iyy', 'iyz', 'izz')

# θ (13) → standard π (10) = [m, h, Io_xx, Io_xy, Io_xz, Io_yy, Io_yz, Io_zz]:
# Io = I_c - m S(c)²: Io_xx = Ic_xx + m cy² + m cz², Io_xy = Ic_xy - m cx cy = -θ[7], ...
_THETA_TO_STANDARD = np.zeros((10, 13))
_THETA_TO_STANDARD[0:4, 0:4] = np.eye(4)
_THETA_TO_STANDARD[4, [10, 5, 6]] = 1.0  # Io_xx
_THETA_TO_STANDARD[5, 7] = -1.0  # Io_xy
_THETA_TO_STANDARD[6, 8] = -1.0  # Io_xz
_THETA_TO_STANDARD[7, [11, 4, 6]] = 1.0  # Io_yy
_THETA_TO_STANDARD[8, 9] = -1.0  # Io_yz
_THETA_TO_STANDARD[9, [12, 4, 5]] = 1.0  # Io_zz


def theta_to_standard(theta: np.ndarray) -> np.ndarray:
    """Linear map of ``θ_B`` (13,) to ``[m, m c, I_o xx, xy, xz, yy, yz, zz]`` (10,).

    It is what ``Y_B(V, V, V̇) θ`` sees (the Newton-Euler wrench depends on θ only through it);
    defined for any θ, also an inconsistent estimate.
    """
    return _THETA_TO_STANDARD @ np.asarray(theta, dtype=float)


def gravity_in_body(R_IB: np.ndarray, gravity: np.ndarray = GRAVITY) -> np.ndarray:
    """``^B g = ^B R_I 𝔤`` (3,) from the orientation ``^I R_B`` (3, 3) of B in the world."""
    return np.asarray(R_IB, dtype=float).T @ gravity


def fill_regressors(
    Y: np.ndarray,
    omega: np.ndarray,
    Vr: np.ndarray,
    acc: np.ndarray,
) -> np.ndarray:
    """Write ``Y_B`` for a batch of n bodies into ``Y`` (n, 6, 13), Appendix I (corrected).

    Only the non-zero pattern is written, so a zeroed ``Y`` can be reused between calls.

    Parameters
    ----------
    Y : (n, 6, 13) array
        Output, zero outside the pattern of Appendix I.
    omega : (n, 3) array
        Actual angular velocities ``w`` of the bodies in their frames [rad/s] (``^B v(4:6)``).
    Vr : (n, 6) array
        Required twists ``V_r`` [m/s, rad/s].
    acc : (n, 6) array
        ``[d/dt v_r + ^B g; d/dt w_r]`` [m/s², rad/s²]: the required twist derivative with the
        gravity vector ``^B g = ^B R_I 𝔤`` added to its linear part (gravity enters Y only
        there, (AI-1), (AI-5), (AI-9)).

    Returns
    -------
    (n, 6, 13) array
        ``Y``.
    """
    ox, oy, oz = omega[:, 0], omega[:, 1], omega[:, 2]
    ux, uy, uz = Vr[:, 0], Vr[:, 1], Vr[:, 2]
    wx, wy, wz = Vr[:, 3], Vr[:, 4], Vr[:, 5]
    alx, aly, alz = acc[:, 3], acc[:, 4], acc[:, 5]  # angular accelerations
    bx = acc[:, 0] + oy * uz - oz * uy  # (AI-1)
    by = acc[:, 1] + oz * ux - ox * uz  # (AI-5)
    bz = acc[:, 2] + ox * uy - oy * ux  # (AI-9)
    oxwx, oywy, ozwz = ox * wx, oy * wy, oz * wz
    oxwy, oxwz, oywx = ox * wy, ox * wz, oy * wx
    oywz, ozwx, ozwy = oy * wz, oz * wx, oz * wy
    y22 = alz + oxwy  # (AI-6)
    y32 = -aly + oxwz  # (AI-10)
    y13 = -alz + oywx  # (AI-3)
    y33 = alx + oywz  # (AI-11)
    y14 = aly + ozwx  # (AI-4)
    y24 = -alx + ozwy  # (AI-8)
    Y[:, 0, 0] = bx
    Y[:, 1, 0] = by
    Y[:, 2, 0] = bz
    Y[:, 0, 1] = -oywy - ozwz  # (AI-2)
    Y[:, 1, 1] = y22
    Y[:, 2, 1] = y32
    Y[:, 0, 2] = y13
    Y[:, 1, 2] = -oxwx - ozwz  # (AI-7) corrected: printed -v4 vr4 - v6 vr5
    Y[:, 2, 2] = y33
    Y[:, 0, 3] = y14
    Y[:, 1, 3] = y24
    Y[:, 2, 3] = -oxwx - oywy  # (AI-12) corrected: printed -v4 vr4 - v6 vr5
    Y[:, 3, 2] = bz  # (AI-13)
    Y[:, 3, 3] = -by  # (AI-14)
    Y[:, 3, 5] = y33  # (AI-15)
    Y[:, 3, 6] = -y24  # (AI-16)
    Y[:, 3, 7] = y32
    Y[:, 3, 8] = -y22
    Y[:, 3, 9] = ozwz - oywy
    Y[:, 3, 10] = alx + oywz - ozwy
    Y[:, 3, 11] = -ozwy
    Y[:, 3, 12] = oywz
    Y[:, 4, 1] = -bz
    Y[:, 4, 3] = bx
    Y[:, 4, 4] = -y32
    Y[:, 4, 6] = y14
    Y[:, 4, 7] = -y33
    Y[:, 4, 8] = oxwx - ozwz
    Y[:, 4, 9] = y13
    Y[:, 4, 10] = ozwx
    Y[:, 4, 11] = aly + ozwx - oxwz
    Y[:, 4, 12] = -oxwz
    Y[:, 5, 1] = by
    Y[:, 5, 2] = -bx
    Y[:, 5, 4] = y22
    Y[:, 5, 5] = -y13
    Y[:, 5, 7] = oywy - oxwx  # (AI-37)
    Y[:, 5, 8] = y24  # (AI-38)
    Y[:, 5, 9] = -y14  # (AI-39)
    Y[:, 5, 10] = -oywx  # (AI-40)
    Y[:, 5, 11] = oxwy  # (AI-41)
    Y[:, 5, 12] = alz + oxwy - oywx  # (AI-42)
    return Y


def _regressor_feature_map() -> np.ndarray:
    """Constant T (15, 78): vec(Y_B) = f @ T with f = [b (3), dw_r (3), outer(w, w_r) (9)].

    Every entry of Appendix I is linear in the linear term ``b = dv_r + ^Bg + w × v_r``, the
    angular acceleration ``dw_r`` and the products ``w_i w_r,j``; T is read off
    :func:`fill_regressors` with unit inputs (so both paths are the same formulas).
    """
    T = np.zeros((15, 78))
    Y = np.zeros((1, 6, 13))
    for k in range(6):  # b and dw_r, with w = 0
        acc = np.zeros((1, 6))
        acc[0, k] = 1.0
        Y[:] = 0.0
        fill_regressors(Y, np.zeros((1, 3)), np.zeros((1, 6)), acc)
        T[k] = Y.reshape(78)
    for i in range(3):
        for j in range(3):
            w = np.zeros((1, 3))
            w[0, i] = 1.0
            Vr = np.zeros((1, 6))
            Vr[0, 3 + j] = 1.0
            Y[:] = 0.0
            fill_regressors(Y, w, Vr, np.zeros((1, 6)))
            T[6 + 3 * i + j] = Y.reshape(78)
    return T


class RegressorBatch:
    """Fast batched ``Y_B`` for n bodies with preallocated buffers (one matmul per call).

    Same values as :func:`fill_regressors` (tested); used by the VDC hot path.
    """

    _T = None

    def __init__(self, n: int) -> None:
        if RegressorBatch._T is None:
            RegressorBatch._T = _regressor_feature_map()
        self.n = n
        self._f = np.zeros((n, 15))
        self._outer = self._f[:, 6:].reshape(n, 3, 3)
        self.Y = np.zeros((n, 6, 13))
        self._Yflat = self.Y.reshape(n, 78)

    def __call__(self, omega: np.ndarray, Vr: np.ndarray, acc: np.ndarray) -> np.ndarray:
        """``Y`` (n, 6, 13); arguments as in :func:`fill_regressors`. Overwritten next call."""
        f = self._f
        ox, oy, oz = omega[:, 0], omega[:, 1], omega[:, 2]
        f[:, 0] = acc[:, 0] + oy * Vr[:, 2] - oz * Vr[:, 1]
        f[:, 1] = acc[:, 1] + oz * Vr[:, 0] - ox * Vr[:, 2]
        f[:, 2] = acc[:, 2] + ox * Vr[:, 1] - oy * Vr[:, 0]
        f[:, 3:6] = acc[:, 3:]
        np.multiply(omega[:, :, None], Vr[:, None, 3:], out=self._outer)
        np.matmul(f, self._T, out=self._Yflat)
        return self.Y


def regressor(
    V: np.ndarray,
    Vr: np.ndarray,
    dVr: np.ndarray,
    g_body: np.ndarray,
) -> np.ndarray:
    """Rigid-body regressor ``Y_B`` (6, 13) of Appendix I (2.34).

    ``Y_B θ_B = M_B dVr + C_B(w) Vr + G_B``; with ``Vr = V`` and ``dVr = V̇`` it is the
    Newton-Euler wrench ``F*_B`` of (2.32).

    Parameters
    ----------
    V : (6,) array
        Actual twist of B in B [m/s, rad/s]; only its angular part ``w`` enters ``C_B``.
    Vr : (6,) array
        Required twist ``V_r`` [m/s, rad/s].
    dVr : (6,) array
        ``d/dt V_r`` (body-frame components) [m/s², rad/s²].
    g_body : (3,) array
        ``^B g = ^B R_I 𝔤`` [m/s²] (:func:`gravity_in_body`); zeros for no gravity.

    Returns
    -------
    (6, 13) array
    """
    acc = np.array(dVr, dtype=float).reshape(1, 6)
    acc[0, :3] += g_body
    Y = np.zeros((1, 6, 13))
    fill_regressors(
        Y,
        np.asarray(V, dtype=float)[3:].reshape(1, 3),
        np.asarray(Vr, dtype=float).reshape(1, 6),
        acc,
    )
    return Y[0]
