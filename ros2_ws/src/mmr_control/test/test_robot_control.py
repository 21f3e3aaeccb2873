# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Robot-level laws (4.18)-(4.24) and the computed-torque baseline, against pinocchio.

Truths: pinocchio's LOCAL frame Jacobian, frame velocities and accelerations
(``forwardKinematics`` + ``getFrameAcceleration``), ``rnea`` with the object's reaction as an
external force, ``crba``; central finite differences of ``J(q)`` along the motion.
"""

import numpy as np
import pinocchio as pin
import pytest

from mmr_control.actuator import actuator_regressor
from mmr_control.laws import make_robot_controller
from mmr_control.laws.base import RobotReference, RobotState
from mmr_control.laws.computed_torque import ComputedTorqueController
from mmr_control.laws.vdc import VDCRobotController
from mmr_control.model import MMRModel
from mmr_description import ACTUATED_JOINTS, GRASP_FRAME

PARAMS = ('thesis_sim', 'mob_ets')
ZERO_VDC = {'K_B': 0.0, 'K_a': 0.0, 'rho_B': 0.0, 'rho_a': 0.0}
CH4_VDC = {'K_B': 25.0, 'K_a': 15.0, 'rho_B': 0.8, 'rho_a': 0.8}  # Ch. 4.5 gains


@pytest.fixture(scope='module', params=PARAMS)
def model(request):
    return MMRModel.from_parameter_set(request.param)


class Truth:
    """Pinocchio quantities of one state, computed here (own data, no controller code)."""

    def __init__(self, m: MMRModel, state: RobotState):
        self.m = m
        self.model = m.model
        self.data = m.model.createData()
        self.q = m.configuration(state.base, state.q)
        self.S = m.velocity_map(self.q)  # pinocchio v = S η (constant in body coordinates)
        self.fid = m.model.getFrameId(GRASP_FRAME)
        self.frame = m.model.frames[self.fid]
        self.eta = np.asarray(state.qd, dtype=float)
        self.J = self.jacobian(self.q)

    def jacobian(self, q, frame=GRASP_FRAME):
        fid = self.model.getFrameId(frame)
        Jf = pin.computeFrameJacobian(self.model, self.data, q, fid, pin.LOCAL)
        return Jf @ self.S

    def placement(self):
        pin.framesForwardKinematics(self.model, self.data, self.q)
        return self.data.oMf[self.fid].copy()

    def frame_acceleration(self, eta_dot, frame=GRASP_FRAME, classical=False):
        """LOCAL acceleration of a frame for η, η̇ (with η̇ = 0: the drift J̇ η)."""
        fid = self.model.getFrameId(frame)
        pin.forwardKinematics(self.model, self.data, self.q, self.S @ self.eta, self.S @ eta_dot)
        get = pin.getFrameClassicalAcceleration if classical else pin.getFrameAcceleration
        return get(self.model, self.data, fid, pin.LOCAL).vector

    def frame_velocity(self, frame):
        fid = self.model.getFrameId(frame)
        pin.forwardKinematics(self.model, self.data, self.q, self.S @ self.eta)
        return pin.getFrameVelocity(self.model, self.data, fid, pin.LOCAL).vector

    def jdot(self, h=1e-6):
        """J̇ along the actual motion, central difference of J(q ⊕ t S η) in t."""
        v = self.S @ self.eta
        Jp = self.jacobian(pin.integrate(self.model, self.q, v * h))
        Jm = self.jacobian(pin.integrate(self.model, self.q, -v * h))
        return (Jp - Jm) / (2 * h)

    def reduced_rnea(self, eta_dot, F_on_object):
        """Sᵀ rnea(q, S η, S η̇, f_ext): the object pushes back on the grasp with -F."""
        fext = [pin.Force.Zero() for _ in range(self.model.njoints)]
        # F is in {T_ie}; fext is in the parent joint's frame: move it by the frame placement.
        fext[self.frame.parentJoint] = self.frame.placement.act(pin.Force(-F_on_object))
        tau = pin.rnea(self.model, self.data, self.q, self.S @ self.eta, self.S @ eta_dot, fext)
        return self.S.T @ tau

    def reduced_mass(self):
        M = pin.crba(self.model, self.data, self.q)
        M = np.triu(M) + np.triu(M, 1).T
        return self.S.T @ M @ self.S


def _state(m, rng, min_sigma=0.05):
    """A random state with the grasp Jacobian well conditioned (Assumption 4.4.1)."""
    while True:
        base = np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-np.pi, np.pi)])
        q = np.concatenate([rng.uniform(-np.pi, np.pi, 2), rng.uniform(-1.2, 1.2, 4)])
        state = RobotState(base, q, rng.normal(size=6))
        J = Truth(m, state).J
        if np.linalg.svd(J, compute_uv=False)[-1] > min_sigma * m.wheel_radius:
            return state


def _ref(twist_r, dtwist_r, wrench, twist_d=None, dtwist_d=None, pose=None):
    z = np.zeros(6)
    return RobotReference(
        twist_required=np.asarray(twist_r, dtype=float),
        twist_required_dot=np.asarray(dtwist_r, dtype=float),
        wrench_required=np.asarray(wrench, dtype=float),
        twist_desired=z if twist_d is None else np.asarray(twist_d, dtype=float),
        twist_desired_dot=z if dtwist_d is None else np.asarray(dtwist_d, dtype=float),
        pose_desired=pin.SE3.Identity() if pose is None else pose,
    )


# --------------------------------------------------------------------------- (4.18), J̇
def test_required_joint_rates_invert_the_grasp_jacobian(model):
    rng = np.random.default_rng(1)
    ctrl = VDCRobotController(model, ZERO_VDC)
    for _ in range(3):
        state = _state(model, rng)
        tr = Truth(model, state)
        qd_r = rng.normal(size=6)
        # Truth: V_ic^r = J q̇^r with J pinocchio's LOCAL grasp Jacobian times S (4.18).
        ctrl.step(state, _ref(tr.J @ qd_r, np.zeros(6), np.zeros(6)), 0.01)
        np.testing.assert_allclose(ctrl.qd_r, qd_r, rtol=1e-9, atol=1e-9)


def test_jdot_matches_pinocchio_spatial_drift(model):
    rng = np.random.default_rng(2)
    ctrl = VDCRobotController(model, ZERO_VDC)
    for _ in range(3):
        state = _state(model, rng)
        tr = Truth(model, state)
        _, J, Jdot = ctrl.kinematics(state)
        np.testing.assert_allclose(J, tr.J, atol=1e-12)
        drift = tr.frame_acceleration(np.zeros(6))  # spatial, LOCAL: J̇ η
        # The controller's forward difference (ε = 1e-6) is exact to O(ε |v|²).
        np.testing.assert_allclose(Jdot @ tr.eta, drift, rtol=1e-5, atol=1e-5)
        # Which acceleration is d/dt of the body twist J(q) η? The central difference of J
        # along the motion says: the spatial one, not the classical one (which adds ω × v).
        fd = tr.jdot() @ tr.eta
        np.testing.assert_allclose(fd, drift, rtol=1e-7, atol=1e-7)
        classical = tr.frame_acceleration(np.zeros(6), classical=True)
        V = tr.J @ tr.eta
        np.testing.assert_allclose(classical[:3] - drift[:3], np.cross(V[3:], V[:3]), atol=1e-9)
        assert np.linalg.norm(classical - fd) > 1e-3


# --------------------------------------------------------------------------- (4.21)-(4.24)
def test_vdc_with_true_parameters_equals_reduced_rnea(model):
    rng = np.random.default_rng(3)
    ctrl = VDCRobotController(model, ZERO_VDC)
    for _ in range(3):
        state = _state(model, rng)
        tr = Truth(model, state)
        qdd = rng.normal(size=6)
        F = rng.normal(scale=5.0, size=6)
        # Reference with q̇_r = q̇ and q̈_r = q̈: V_r = J q̇, V̇_r = J̇ q̇ + J q̈ (pinocchio's
        # LOCAL spatial frame acceleration with a = S q̈).
        ref = _ref(tr.J @ tr.eta, tr.frame_acceleration(qdd), F)
        tau = ctrl.step(state, ref, 0.01).copy()
        np.testing.assert_allclose(ctrl.qd_r, state.qd, rtol=1e-9, atol=1e-9)
        expected = tr.reduced_rnea(qdd, F)
        # Tolerance: the controller's J̇ is a forward difference, O(1e-6) relative in q̈_r.
        scale = np.abs(expected).max()
        np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-5 * scale)
        # Same truth written as (4.24) expects: Sᵀ rnea(q, Sq̇, Sq̈) + Jᵀ F.
        fext0 = [pin.Force.Zero() for _ in range(tr.model.njoints)]
        free = tr.S.T @ pin.rnea(tr.model, tr.data, tr.q, tr.S @ tr.eta, tr.S @ qdd, fext0)
        np.testing.assert_allclose(tau, free + tr.J.T @ F, rtol=0, atol=1e-5 * scale)


def test_vdc_adaptation_step(model):
    rng = np.random.default_rng(4)
    ctrl = VDCRobotController(model, CH4_VDC)
    state = _state(model, rng)
    tr = Truth(model, state)
    qd_r = state.qd + rng.normal(scale=0.3, size=6)  # s ≠ 0
    dV_r = rng.normal(size=6)
    dt = 0.005
    theta0, theta_a0 = ctrl.theta.copy(), ctrl.theta_a.copy()
    ctrl.step(state, _ref(tr.J @ qd_r, dV_r, rng.normal(size=6)), dt)
    tree = ctrl.vdc.tree
    for body, joint in (
        ('base_link', None),
        ('wheel_left', 'wheel_left_joint'),
        ('link_2', 'joint_2'),
        ('link_4', 'joint_4'),
    ):
        row = 0 if joint is None else 1 + ACTUATED_JOINTS.index(joint)  # θ rows: platform, joints
        trow = 0 if joint is None else tree.names.index(joint) + 1  # tree rows: pinocchio order
        # Truth for s_B = V^r - V: pinocchio's LOCAL frame velocity for V, the body's LOCAL
        # Jacobian times q̇_r for V^r (4.18).
        V = tr.frame_velocity(body)
        V_r = tr.jacobian(tr.q, body) @ qd_r
        np.testing.assert_allclose(tree.V[trow], V, atol=1e-9)
        np.testing.assert_allclose(tree.Vr[trow], V_r, atol=1e-9)
        # (4.21): dθ̂/dt = ρ_B Y_Bᵀ s_B, one explicit-Euler step.
        dtheta = dt * CH4_VDC['rho_B'] * tree.Y[trow].T @ (V_r - V)
        np.testing.assert_allclose(ctrl.theta[row] - theta0[row], dtheta, rtol=1e-9, atol=1e-12)
        assert np.linalg.norm(dtheta) > 1e-6
    # (4.23): dθ̂_a/dt = ρ_a Y_aᵀ s_a, Y_a of q̇_r and q̈_r = J⁻¹(V̇_r - J̇ q̇_r) (J̇ by a central
    # difference here).
    qdd_r = np.linalg.solve(tr.J, dV_r - tr.jdot() @ qd_r)
    Ya = actuator_regressor(qd_r, qdd_r)
    dtheta_a = dt * CH4_VDC['rho_a'] * Ya * (qd_r - state.qd)[:, None]
    np.testing.assert_allclose(ctrl.theta_a - theta_a0, dtheta_a, rtol=1e-4, atol=1e-8)
    np.testing.assert_allclose(ctrl.qd_r, qd_r, rtol=1e-9, atol=1e-9)


# --------------------------------------------------------------------------- computed torque
CT_GAINS = {'K_p': 100.0, 'K_d': 20.0}


def test_computed_torque_on_reference_equals_reduced_rnea(model):
    rng = np.random.default_rng(5)
    ctrl = ComputedTorqueController(model, CT_GAINS)
    for _ in range(3):
        state = _state(model, rng)
        tr = Truth(model, state)
        eta_dot_d = rng.normal(size=6)
        F_r = rng.normal(scale=5.0, size=6)
        # Reference = the current grasp pose and twist; V̇_d = J̇ η + J η̇_d (pinocchio).
        ref = _ref(
            np.zeros(6),
            np.zeros(6),
            F_r,
            twist_d=tr.J @ tr.eta,
            dtwist_d=tr.frame_acceleration(eta_dot_d),
            pose=tr.placement(),
        )
        tau = ctrl.step(state, ref, 0.01).copy()
        expected = tr.reduced_rnea(eta_dot_d, F_r)
        scale = np.abs(expected).max()
        np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-5 * scale)
        np.testing.assert_allclose(ctrl.pose_error, np.zeros(6), atol=1e-12)


@pytest.mark.parametrize('error', ['translation', 'rotation', 'velocity'])
def test_computed_torque_feedback_terms(model, error):
    rng = np.random.default_rng(6)
    ctrl = ComputedTorqueController(model, CT_GAINS)
    state = _state(model, rng)
    tr = Truth(model, state)
    actual = tr.placement()
    F_r = rng.normal(size=6)
    dV_d = tr.frame_acceleration(rng.normal(size=6))
    V = tr.J @ tr.eta
    base = ctrl.step(state, _ref(V, dV_d, F_r, V, dV_d, actual), 0.01).copy()
    delta = np.array([0.02, -0.01, 0.015])  # world [m]
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = 0.04  # [rad], about axis in the grasp frame
    dV = rng.normal(scale=0.1, size=6)
    if error == 'translation':
        ref = _ref(V, dV_d, F_r, V, dV_d, pin.SE3(actual.rotation, actual.translation + delta))
        # Truth: e = [Rᵀ δ; 0] in the grasp frame, commanded task acceleration + K_p e.
        extra = CT_GAINS['K_p'] * np.concatenate([actual.rotation.T @ delta, np.zeros(3)])
    elif error == 'rotation':
        R_d = actual.rotation @ pin.exp3(angle * axis)
        ref = _ref(V, dV_d, F_r, V, dV_d, pin.SE3(R_d, actual.translation))
        extra = CT_GAINS['K_p'] * np.concatenate([np.zeros(3), angle * axis])
    else:
        ref = _ref(V, dV_d, F_r, V + dV, dV_d, actual)
        extra = CT_GAINS['K_d'] * dV
    tau = ctrl.step(state, ref, 0.01).copy()
    # rnea is affine in the acceleration: Δτ = Sᵀ M S Δη̇_c, so the implied task acceleration
    # change is J Δη̇_c = J (Sᵀ M S)⁻¹ Δτ (crba, independent of the controller).
    d_eta_dot = np.linalg.solve(tr.reduced_mass(), tau - base)
    np.testing.assert_allclose(tr.J @ d_eta_dot, extra, rtol=1e-7, atol=1e-7 * np.abs(extra).max())


# --------------------------------------------------------------------------- factory
def test_make_robot_controller(model):
    assert isinstance(make_robot_controller('vdc', model, ZERO_VDC), VDCRobotController)
    assert isinstance(
        make_robot_controller('computed_torque', model, CT_GAINS), ComputedTorqueController
    )
    with pytest.raises(ValueError, match="'pid'"):
        make_robot_controller('pid', model, CT_GAINS)
