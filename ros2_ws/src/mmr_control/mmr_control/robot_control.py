# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Robot-level laws: one robot's torques from its state and the coordinator's contact reference.

* :class:`VDCRobotController` — thesis (4.18), (4.21)-(4.24): required joint rates from the
  required contact twist, required twists of every rigid body (platform, wheels, links) by the
  VDC propagation, rigid-body control with adaptation of θ̂ for every body, force propagation
  from the required contact wrench back to the platform, actuator control with adaptation,
  and the joint torques.
* :class:`ComputedTorqueController` — the baseline of Ch. 4.6/6.4: the nominal model's reduced
  dynamics ``τ = Sᵀ rnea(q, S η, S η̇_c) + Jᵀ ^TicF^r`` (pinocchio) with the task-space PD
  acceleration ``η̇_c = J⁻¹ (V̇_d + K_d (V_d − V) + K_p e − J̇ η)``.

Both take the same inputs, so the controller node swaps them by its ``law`` parameter.

Layouts: joint vectors in :data:`mmr_description.ACTUATED_JOINTS` order (wheels first);
η = joint rates (the 'wheels' layout of :class:`~mmr_control.model.MMRModel`); the grasp twist
in the grasp frame [linear; angular]. No rclpy.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from mmr_control.actuator import THETA_A_NAMES
from mmr_control.model import MMRModel
from mmr_control.rigid_body import THETA_NAMES
from mmr_control.vdc import MMRVDC
from mmr_description import ACTUATED_JOINTS, LINKS

__all__ = [
    'RobotState',
    'ContactReference',
    'VDCRobotController',
    'ComputedTorqueController',
    'make_robot_controller',
]

#: Directional step for J̇ (J(q ⊕ ε v) − J(q)) / ε [s]: exact to O(ε) without noise.
_JDOT_EPS = 1e-6


@dataclass
class RobotState:
    """One robot's measured state (from /joint_states and /odom)."""

    base: np.ndarray  # (3,) platform x [m], y [m], φ [rad] in the world
    q: np.ndarray  # (6,) joint angles [rad], ACTUATED_JOINTS order
    qd: np.ndarray  # (6,) joint rates [rad/s]


@dataclass
class ContactReference:
    """The coordinator's reference for this robot, in its grasp frame {T_ic}."""

    twist_required: np.ndarray  # (6,) V_ic^r
    twist_required_dot: np.ndarray  # (6,)
    wrench_required: np.ndarray  # (6,) ^TicF^r, exerted on the object
    twist_desired: np.ndarray  # (6,) V_ic^d
    twist_desired_dot: np.ndarray  # (6,)
    pose_desired: pin.SE3  # world placement of the desired grasp frame


class _Base:
    law = ''

    def __init__(self, model: MMRModel) -> None:
        self.model = model
        self.tau = np.zeros(6)
        self.signals = np.zeros(0)
        self.signal_names: tuple[str, ...] = ()
        self.pose_error = np.zeros(6)  # world-frame [position; orientation] of the grasp

    def _kinematics(self, state: RobotState):
        m = self.model
        q = m.configuration(state.base, state.q)
        J = m.grasp_jacobian_eta(q)  # (4.9)/(4.18), grasp twist from η = joint rates
        v = m.velocity_map(q) @ state.qd  # pinocchio v = S η
        J_eps = m.grasp_jacobian_eta(pin.integrate(m.model, q, v * _JDOT_EPS))
        Jdot = (J_eps - J) / _JDOT_EPS
        return q, J, Jdot

    def _grasp_error(self, q: np.ndarray, desired: pin.SE3) -> pin.SE3:
        actual = self.model.frame_placement('grasp', q)
        self.pose_error = np.concatenate(
            [
                desired.translation - actual.translation,
                pin.log3(desired.rotation @ actual.rotation.T),
            ]
        )
        return actual

    def theta_hat(self) -> np.ndarray:
        return np.zeros(0)

    def theta_names(self) -> list[str]:
        return []


class VDCRobotController(_Base):
    """VDC of one mobile manipulator, (4.18)-(4.24), with adaptation of every body and actuator.

    Parameters
    ----------
    model : MMRModel
        The robot's nominal model (the URDF): θ̂ starts at its parameters, θ̂_a at zero.
    gains : mapping
        ``K_B``, ``K_a``, ``rho_B``, ``rho_a`` (scalars; (4.21), (4.23)).
    """

    law = 'vdc'

    def __init__(self, model: MMRModel, gains: Mapping[str, float]) -> None:
        super().__init__(model)
        self.vdc = MMRVDC.from_model(model)
        n = self.vdc.n
        self.K_B = np.full((n + 1, 6), float(gains['K_B']))
        self.K_a = np.full(n, float(gains['K_a']))
        self.rho_B = float(gains['rho_B'])
        self.rho_a = float(gains['rho_a'])
        self.theta = self.vdc.true_theta().copy()  # (n + 1, 13): platform, then joint_order
        self.theta_nominal = self.theta.copy()
        self.theta_a = np.zeros((n, 4))
        # Rows of the tree's arrays for [platform, joint_order...].
        self._rows = np.concatenate([[0], self.vdc._perm + 1])
        self.signal_names = tuple(
            f'{b}/s_{c}' for b in LINKS for c in ('vx', 'vy', 'vz', 'wx', 'wy', 'wz')
        ) + tuple(f'{j}/s_a' for j in ACTUATED_JOINTS)
        self.qd_r = np.zeros(n)

    def step(self, state: RobotState, ref: ContactReference, dt: float) -> np.ndarray:
        """Torques (6,) [N·m] for one control period; updates θ̂ and θ̂_a by ``dt`` [s]."""
        q, J, Jdot = self._kinematics(state)
        self._grasp_error(q, ref.pose_desired)
        qd_r = np.linalg.solve(J, ref.twist_required)  # (4.18)
        qdd_r = np.linalg.solve(J, ref.twist_required_dot - Jdot @ qd_r)
        c, s = np.cos(state.base[2]), np.sin(state.base[2])
        R0 = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        tau = self.vdc.evaluate(
            state.q,
            state.qd,
            qd_r,
            qdd_r,
            self.theta,
            self.K_B,
            self.theta_a,
            self.K_a,
            grasp_wrench=ref.wrench_required,  # (4.22): ^{B_m}U_{T_ie} ^{T_ic}F^r
            R0=R0,
        )
        self.tau[:] = tau
        # Adaptation (4.21), (4.23): dθ̂/dt = ρ Yᵀ s, s = V^r − V per body, q̇^r − q̇ per joint.
        tree = self.vdc.tree
        rows = self._rows
        s_B = tree.Vr[rows] - tree.V[rows]  # (n + 1, 6)
        self.theta += dt * self.rho_B * np.einsum('bij,bi->bj', tree.Y[rows], s_B)
        s_a = qd_r - state.qd
        Ya = tree.Ya[self.vdc._perm]
        self.theta_a += dt * self.rho_a * Ya * s_a[:, None]
        self.signals = np.concatenate([s_B.reshape(-1), s_a])
        self.qd_r = qd_r
        return self.tau

    def theta_hat(self) -> np.ndarray:
        return np.concatenate([self.theta.reshape(-1), self.theta_a.reshape(-1)])

    def theta_names(self) -> list[str]:
        bodies = [f'{b}/{p}' for b in LINKS for p in THETA_NAMES]
        actuators = [f'{j}/{p}' for j in ACTUATED_JOINTS for p in THETA_A_NAMES]
        return bodies + actuators


class ComputedTorqueController(_Base):
    """Computed-torque baseline on the nominal model (module docstring).

    Parameters
    ----------
    model : MMRModel
        Nominal model (pinocchio ``rnea`` on it).
    gains : mapping
        ``K_p`` [1/s²] and ``K_d`` [1/s], task-space (grasp frame) PD gains.
    """

    law = 'computed_torque'

    def __init__(self, model: MMRModel, gains: Mapping[str, float]) -> None:
        super().__init__(model)
        self.K_p = float(gains['K_p'])
        self.K_d = float(gains['K_d'])
        self._S = None
        self.signal_names = tuple(
            f'grasp/e_{c}' for c in ('x', 'y', 'z', 'rx', 'ry', 'rz')
        ) + tuple(f'grasp/edot_{c}' for c in ('vx', 'vy', 'vz', 'wx', 'wy', 'wz'))

    def step(self, state: RobotState, ref: ContactReference, dt: float) -> np.ndarray:
        """Torques (6,) [N·m] for one control period (``dt`` unused: no internal state)."""
        m = self.model
        q, J, Jdot = self._kinematics(state)
        actual = self._grasp_error(q, ref.pose_desired)
        S = m.velocity_map(q)
        V = J @ state.qd
        # Pose error in the grasp frame: e = [R^T (p_d - p); log(R^T R_d)] (as the object level).
        Rt = actual.rotation.T
        e = np.concatenate(
            [
                Rt @ (ref.pose_desired.translation - actual.translation),
                pin.log3(Rt @ ref.pose_desired.rotation),
            ]
        )
        dV = V_err = ref.twist_desired - V
        acc = ref.twist_desired_dot + self.K_d * V_err + self.K_p * e
        eta_dot = np.linalg.solve(J, acc - Jdot @ state.qd)
        tau_full = pin.rnea(m.model, m.data, q, S @ state.qd, S @ eta_dot)
        # Reduced dynamics S^T(M v̇ + h) = τ − Jᵀ F_env; the object pushes back with −F^r.
        self.tau[:] = S.T @ tau_full + J.T @ ref.wrench_required
        self.signals = np.concatenate([e, dV])
        return self.tau


def make_robot_controller(law: str, model: MMRModel, gains: Mapping[str, float]):
    """The robot-level controller of a law (see :data:`mmr_control.laws.REGISTRY`)."""
    from mmr_control.laws import make_robot_controller as make

    return make(law, model, gains)
