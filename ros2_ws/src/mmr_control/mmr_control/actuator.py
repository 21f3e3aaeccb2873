# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Joint actuator dynamics in linear-parameter form, thesis (2.37)-(2.39), (4.13), (AI-56/57).

.. math::
    \\tau_a = J_m \\ddot q + k_c\\,\\mathrm{sign}(\\dot q) + k_v \\dot q + c
          = Y_a(\\dot q, \\ddot q)\\,\\theta_a                         (2.37), (2.38)

and in the required-velocity form (2.39), ``Y_a(q̇_r, q̈_r) θ_a``, used by the control law
(2.40)/(4.23). ``θ_a = [J_m, k_c, k_v, c]`` (AI-57): rotor inertia reflected to the joint
[kg·m²], Coulomb friction [N·m], viscous friction [N·m·s/rad], constant offset torque [N·m].
"""

from dataclasses import dataclass

import numpy as np

#: Names of the 4 entries of θ_a, in order (AI-57).
THETA_A_NAMES = ('J_m', 'k_c', 'k_v', 'c')


@dataclass(frozen=True)
class ActuatorParams:
    """Parameters of one joint actuator (AI-57).

    Attributes
    ----------
    name : str
        Joint name, used in error messages.
    rotor_inertia : float
        ``J_m`` [kg·m²], >= 0 (reflected to the joint side).
    coulomb : float
        ``k_c`` [N·m], >= 0.
    viscous : float
        ``k_v`` [N·m·s/rad], >= 0.
    offset : float
        ``c`` [N·m], any sign.
    """

    name: str
    rotor_inertia: float = 0.0
    coulomb: float = 0.0
    viscous: float = 0.0
    offset: float = 0.0

    def __post_init__(self) -> None:
        for field in ('rotor_inertia', 'coulomb', 'viscous', 'offset'):
            if not np.isfinite(getattr(self, field)):
                raise ValueError(f'actuator {self.name!r}: {field} is not finite')
        for field in ('rotor_inertia', 'coulomb', 'viscous'):
            if getattr(self, field) < 0.0:
                raise ValueError(
                    f'actuator {self.name!r}: {field} must be >= 0, got {getattr(self, field)}'
                )

    def theta(self) -> np.ndarray:
        """``θ_a = [J_m, k_c, k_v, c]`` (4,) (AI-57)."""
        return np.array([self.rotor_inertia, self.coulomb, self.viscous, self.offset])

    @classmethod
    def from_theta(cls, theta: np.ndarray, name: str) -> 'ActuatorParams':
        """From ``θ_a`` (4,) (AI-57)."""
        theta = np.asarray(theta, dtype=float)
        if theta.shape != (4,):
            raise ValueError(f'actuator {name!r}: theta must have shape (4,), got {theta.shape}')
        return cls(name, *(float(x) for x in theta))

    def torque(self, qd: float, qdd: float) -> float:
        """Actuator torque ``τ_a`` [N·m] of (2.37) at joint rate ``qd`` and acceleration ``qdd``."""
        return (
            self.rotor_inertia * qdd
            + self.coulomb * float(np.sign(qd))
            + self.viscous * qd
            + self.offset
        )


def actuator_regressor(qd_r: np.ndarray, qdd_r: np.ndarray, out: np.ndarray | None = None):
    """Regressor rows ``Y_a = [q̈_r, sign(q̇_r), q̇_r, 1]`` (AI-56) for n joints.

    Parameters
    ----------
    qd_r : (n,) array
        Required joint rates [rad/s] (actual rates for the plant form (2.38)).
    qdd_r : (n,) array
        Their derivatives [rad/s²].
    out : (n, 4) array, optional
        Preallocated output.

    Returns
    -------
    (n, 4) array
        Row j is ``Y_a`` of joint j; ``(Y_a * θ_a).sum(1)`` is τ_a (2.39).
    """
    qd_r = np.asarray(qd_r, dtype=float)
    qdd_r = np.asarray(qdd_r, dtype=float)
    if qd_r.shape != qdd_r.shape or qd_r.ndim != 1:
        raise ValueError(
            f'actuator_regressor: qd_r {qd_r.shape} and qdd_r {qdd_r.shape} must be equal (n,)'
        )
    if out is None:
        out = np.empty((qd_r.shape[0], 4))
    out[:, 0] = qdd_r
    np.sign(qd_r, out=out[:, 1])
    out[:, 2] = qd_r
    out[:, 3] = 1.0
    return out


def stack_theta(actuators: 'list[ActuatorParams]') -> np.ndarray:
    """``θ_a`` of n actuators as an (n, 4) array, row j for joint j."""
    return np.array([a.theta() for a in actuators]).reshape(len(actuators), 4)
