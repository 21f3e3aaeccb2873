# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
r"""End-effector force observer (thesis Ch. 4.6, 5.6, 6.4; Alcocer et al. 2003).

The lab robots have no wrist force sensor; the thesis estimates the contact wrench with the
observer of Alcocer, Robertsson, Valera and Johansson, "Force estimation and control in robot
manipulators" (IFAC SYROCO 2003). It needs the rigid-body model, the joint positions and rates
and the applied torques, but no acceleration: it is of the generalised-momentum type (De Luca
and Mattone 2003). No rclpy here: arrays in, arrays out.

Model (the no-slip reduction of docs/models.md): η = ``(v, ω, q̇_1..q̇_4)`` (``eta='unicycle'``,
the default) or the six actuated joint rates (``eta='wheels'``); pinocchio ``v = S η`` with a
constant S in the body-frame planar root (:meth:`mmr_control.model.MMRModel.velocity_map`):

.. math::

    M_r(q)\dot\eta + C_r(q,\eta)\eta + g_r(q) = \tau_\eta + \tau_{ext},\qquad
    M_r = S^T M S,\; C_r = S^T C S,\; g_r = S^T g,\; \tau_\eta = S^T B\,\tau,\;
    \tau_{ext} = J^T\, {}^{T_{ic}}F_{on\,EE}

The constraint forces of the no-slip conditions vanish under Sᵀ; τ (6,) are the actuated torques
as applied, B places them in pinocchio's velocity space (Sᵀ B = I for ``'wheels'``; for
``'unicycle'`` it maps the wheel torques to the platform's driving force and yaw moment). C is
pinocchio's Coriolis *matrix*, for which Ṁ = C + Cᵀ; hence, with the generalised momentum
p = M_r η,

.. math:: \dot p = \tau_\eta + \tau_{ext} + C_r^T\eta - g_r .

Observer (Alcocer et al. 2003; De Luca and Mattone 2003, (9)):

.. math::

    r(t) = K_I\Big(p(t) - \int_0^t (\tau_\eta + C_r^T\eta - g_r + r)\,ds - p(0)\Big),\qquad
    \dot r = K_I(\tau_{ext} - r),

a first-order low pass of τ_ext with bandwidth K_I [1/s] (time constant 1/K_I), r(0) = 0.
The wrench the end-effector exerts on the object (the convention of ``/mmr<i>/ee_wrench``,
docs/topics.md) is the opposite of the one on the end-effector:

.. math:: \hat F = {}^{T_{ic}}\hat F_{EE\to o} = -J^{-T} r,

with J the 6×6 grasp Jacobian of (4.9) (``grasp_jacobian_eta``, same η layout), the grasp twist
[v; ω] in the grasp frame; F̂ = [force [N]; torque about the grasp origin [N·m]] in {T_ic}.

Why (v, ω) by default: the platform's twist (odometry; in the sim the true body twist) carries
the platform's momentum, whereas the wheel rates jitter when a wheel's ground contact chatters
(PyBullet, measured: ±0.005 rad/s steps of a 1 m wheel under the 6 kg platform). In the wheel
layout that jitter reads as momentum jumps of the whole platform: spikes of several newtons in
the estimate, which destabilised the (4.16) internal-force loop (docs/observer.md).

Sampling: the torque held over [t_{k−1}, t_k] is τ_{k−1} (what ``joint_states.effort`` of
period k reports in the sim); the integral of Cᵀη − g over the period by the trapezoid rule;
r inside the integral implicitly (backward Euler), so the discrete update is

.. math::

    r_k = \frac{r_{k-1} + K_I\big(p_k - p_{k-1} - T(\tau_{\eta,k-1} + \bar\beta)\big)}{1 + K_I T},
    \qquad \bar\beta = \tfrac12(\beta_{k-1} + \beta_k),\; \beta = C_r^T\eta - g_r,

stable for every K_I T > 0, with the pole 1/(1 + K_I T) (≈ e^{−K_I T}).
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from mmr_control.linalg import solve
from mmr_control.model import MMRModel
from mmr_control.scenario import OBSERVER_MODELS, Scenario
from mmr_description import GRASP_FRAME, LINKS

__all__ = [
    'DEFAULT_BANDWIDTH',
    'ForceObserver',
    'observer_for',
    'observer_model',
    'reduced_dynamics',
]

#: Default observer bandwidth K_I [1/s]: time constant 20 ms, K_I·T = 0.25 at 200 Hz, faster than
#: the coordinator's internal-force filter λ_f = 20 s⁻¹ (docs/observer.md).
DEFAULT_BANDWIDTH = 50.0


def observer_model(
    params: str, model: str = 'nominal', truth: Mapping[str, Any] | None = None, robot: str = ''
) -> MMRModel:
    """The rigid-body model the observer runs on.

    Parameters
    ----------
    params : str
        mmr_description parameter set (``thesis_sim`` | ``mob_ets``).
    model : {'nominal', 'truth'}
        ``nominal``: the URDF, as the controllers. ``truth``: the URDF with the sim's
        ``truth.mass_scale`` / ``truth.inertia_scale`` of this robot's links applied (keys
        ``<link>`` or ``<robot>/<link>``, the robot-specific one winning, as in ``mmr_sim``): the
        stand-in for an identified model. Mass scales keep the centre of mass; inertia scales
        multiply the rotational inertia about it.
    truth : mapping, optional
        The scenario's ``world.truth`` section.
    robot : str
        Robot name, for ``<robot>/<link>`` keys.
    """
    if model not in OBSERVER_MODELS:
        raise ValueError(f'observer model {model!r}: expected one of {OBSERVER_MODELS}')
    m = MMRModel.from_parameter_set(params)
    if model == 'nominal' or not truth:
        return m

    def scale(kind: str, link: str) -> float:
        table = truth.get(kind) or {}
        for key in (f'{robot}/{link}', link):
            if key in table:
                return float(table[key])
        return 1.0

    for link in LINKS:
        frame = m.model.frames[m.model.getFrameId(link)]
        I0 = m.model.inertias[frame.parentJoint]
        ms, js = scale('mass_scale', link), scale('inertia_scale', link)
        if ms != 1.0 or js != 1.0:
            m.model.inertias[frame.parentJoint] = pin.Inertia(
                I0.mass * ms, I0.lever.copy(), I0.inertia * js
            )
    m.data = m.model.createData()
    return m


def observer_for(scenario: Scenario, robot: str) -> ForceObserver:
    """The force observer of one robot of a scenario (its ``observer`` section)."""
    obs = scenario.observer
    model = observer_model(scenario.params, obs['model'], scenario.world.get('truth'), robot)
    return ForceObserver(model, obs['bandwidth'])


def reduced_dynamics(
    model: MMRModel,
    q: ArrayLike,
    eta: ArrayLike,
    layout: str = 'wheels',
    S: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reduced inertia, Coriolis matrix and gravity of the no-slip model.

    Parameters
    ----------
    model : MMRModel
    q : array_like, shape (nq,)
        Pinocchio configuration (:meth:`MMRModel.configuration`).
    eta : array_like, shape (6,)
        Reduced velocity in ``layout``: the actuated joint rates [rad/s] (``'wheels'``) or
        ``(v [m/s], ω [rad/s], q̇_1..q̇_4)`` (``'unicycle'``).
    layout : {'wheels', 'unicycle'}
    S : numpy.ndarray, shape (nv, 6), optional
        ``model.velocity_map(q, layout)`` if already at hand (it does not depend on q).

    Returns
    -------
    M_r : numpy.ndarray, shape (6, 6)
        Sᵀ M(q) S [kg·m², symmetric].
    C_r : numpy.ndarray, shape (6, 6)
        Sᵀ C(q, S η) S, with pinocchio's Coriolis matrix (Ṁ = C + Cᵀ).
    g_r : numpy.ndarray, shape (6,)
        Sᵀ g(q) [N·m].
    """
    q = model.check_configuration(q)
    eta = np.asarray(eta, dtype=float)
    S = model.velocity_map(q, layout) if S is None else S
    m, d = model.model, model.data
    M = pin.crba(m, d, q)
    M = np.where(_upper(m.nv), M, M.T)  # crba fills the upper triangle (np.triu: 10 µs a call)
    C = pin.computeCoriolisMatrix(m, d, q, S @ eta)
    g = pin.computeGeneralizedGravity(m, d, q)
    return S.T @ M @ S, S.T @ C @ S, S.T @ g


@lru_cache(maxsize=8)
def _upper(n: int) -> np.ndarray:
    """The upper triangle (diagonal included) of an n × n matrix, as a mask."""
    return np.triu(np.ones((n, n), dtype=bool))


class ForceObserver:
    """Generalised-momentum observer of the end-effector wrench of one MMR (module docstring).

    Parameters
    ----------
    model : MMRModel
        The observer's model (:func:`observer_model`: nominal or identified). One observer per
        model instance (its pinocchio data).
    bandwidth : float
        K_I [1/s] > 0: the estimate follows τ_ext as a first-order lag of time constant 1/K_I.
    eta : {'unicycle', 'wheels'}
        Layout of the velocities given to :meth:`update` (module docstring).

    Notes
    -----
    The estimate contains everything the model does not: the contact wrench, and also model
    mismatch (links heavier than the model give the quasi-static bias
    J⁻ᵀ(g_r,true − g_r,model) on F̂), joint friction and wheel slip. docs/observer.md quantifies
    it.
    """

    def __init__(
        self, model: MMRModel, bandwidth: float = DEFAULT_BANDWIDTH, eta: str = 'unicycle'
    ) -> None:
        bandwidth = float(bandwidth)
        if not (np.isfinite(bandwidth) and bandwidth > 0.0):
            raise ValueError(f'bandwidth K_I must be a positive number [1/s], got {bandwidth}')
        self.model = model
        self.bandwidth = bandwidth
        self.eta = eta
        #: S (nv, 6): pinocchio v = S η (constant in the body-frame planar root).
        self.S = model.velocity_map(model.configuration([0.0, 0.0, 0.0], np.zeros(6)), eta)
        #: Sᵀ B (6, 6): actuated torques → generalised forces of η.
        self.tau_map = self.S[model.actuated_v_indices].T
        self._grasp = model.frame_id(GRASP_FRAME)
        self.reset()

    def reset(self) -> None:
        """Forget the history: the next :meth:`update` restarts the integral with r = 0."""
        self.r = np.zeros(6)  #: residual r (6,) [N·m]: estimate of τ_ext
        self.wrench = np.zeros(6)  #: F̂ (6,): EE on object, grasp frame [N; N·m]
        self.initialised = False
        self._p: np.ndarray | None = None
        self._beta: np.ndarray | None = None

    def update(
        self,
        q_joints: ArrayLike,
        eta: ArrayLike,
        tau_applied: ArrayLike,
        dt: float,
        base_xyphi: ArrayLike = (0.0, 0.0, 0.0),
    ) -> np.ndarray:
        """One sample: the state at t_k and the torque held over the period before it.

        Parameters
        ----------
        q_joints : array_like, shape (6,)
            Actuated joint angles [rad] at t_k (ACTUATED_JOINTS order).
        eta : array_like, shape (6,)
            Reduced velocity at t_k in the observer's layout: ``(v [m/s], ω [rad/s], q̇_1..q̇_4)``
            (the odometry's body twist and the arm rates) or the six joint rates [rad/s].
        tau_applied : array_like, shape (6,)
            Actuated torques [N·m] applied over [t_k − dt, t_k]; ignored on the first sample.
        dt : float
            t_k − t_{k−1} [s] > 0 (ignored on the first sample).
        base_xyphi : array_like, shape (3,)
            Platform pose; the reduced dynamics do not depend on it (planar, gravity along z).

        Returns
        -------
        numpy.ndarray, shape (6,)
            F̂: the wrench the end-effector exerts on the object, grasp frame [N; N·m].
        """
        m = self.model
        q = m.configuration(base_xyphi, q_joints)
        eta = np.asarray(eta, dtype=float)
        M_r, C_r, g_r = reduced_dynamics(m, q, eta, self.eta, self.S)
        p = M_r @ eta
        beta = C_r.T @ eta - g_r
        if not self.initialised:
            self.r[:] = 0.0
            self.initialised = True
        else:
            if not dt > 0.0:
                raise ValueError(f'dt must be positive, got {dt}')
            tau = self.tau_map @ np.asarray(tau_applied, dtype=float)
            k = self.bandwidth
            innov = p - self._p - dt * (tau + 0.5 * (self._beta + beta))
            self.r = (self.r + k * innov) / (1.0 + k * dt)
        self._p, self._beta = p, beta
        # Grasp Jacobian (4.9) in the η layout (MMRModel.grasp_jacobian_eta, S cached).
        J = pin.computeFrameJacobian(m.model, m.data, q, self._grasp, pin.LOCAL) @ self.S
        self.wrench = -solve(J.T, self.r)
        return self.wrench.copy()
