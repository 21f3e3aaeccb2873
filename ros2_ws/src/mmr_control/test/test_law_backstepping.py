# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The Ch. 6.3 law ``backstepping`` against independent truths.

Truths: pinocchio ``rnea`` of the constrained model (exact parameters, zero errors); pinocchio's
body Jacobians (LOCAL) of every joint for the virtual inputs (6.17)/(6.24) and for the force
propagation (6.27) of the sign terms (virtual work: τ = Σ_k S^T J_k^T W_k); the grasp Jacobian
for the ``−e_1`` wrench at the hand; the Ch. 4 object level (``ObjectController``, tested in
test_object_control.py) for the part of (6.21) the two share.
"""

import numpy as np
import pinocchio as pin
import pytest

from mmr_bringup.scenarios import shipped_scenarios
from mmr_control.actuator import actuator_regressor
from mmr_control.grasp import Grasp
from mmr_control.laws import make_object_policy, make_robot_controller
from mmr_control.laws.backstepping import body_wrench_torques, switching
from mmr_control.laws.base import RobotReference, RobotState
from mmr_control.model import MMRModel
from mmr_control.object_control import (
    ObjectControlGains,
    ObjectController,
    internal_force_reference,
    nominal_object_params,
)
from mmr_control.rigid_body import GRAVITY, regressor
from mmr_control.scenario import Scenario
from mmr_control.trajectory import trajectory_from_config

GAINS = {
    'K1_o': 5.0,
    'K2_o': 50.0,
    'K3_o': 1.0,
    'rho_o': 0.7,
    'K2_B': 25.0,
    'K3_B': 0.5,
    'K_a': 15.0,
    'rho_B': 0.8,
    'rho_a': 0.8,
    'K_f': 0.001,
    'lambda_f': 20.0,
}
DT = 0.002


@pytest.fixture(scope='module')
def model():
    return MMRModel.from_parameter_set('thesis_sim')


def _state(rng):
    q_arm = np.array([0.3, -0.7, 0.8, 0.2]) + 0.1 * rng.standard_normal(4)
    return RobotState(
        base=np.array([1.0, -0.5, 0.4]),
        q=np.concatenate([rng.standard_normal(2), q_arm]),
        qd=0.3 * rng.standard_normal(6),
    )


def _kin(model, st, h=1e-6):
    q = model.configuration(st.base, st.q)
    S = model.velocity_map(q)
    J = model.grasp_jacobian_eta(q)
    v = S @ st.qd
    Jf = model.grasp_jacobian_eta(pin.integrate(model.model, q, v * h))
    return q, S, J, (Jf - J) / h  # the controller's own forward difference


def _ref(model, st, V_r, dV_r, F, pose=None):
    q = model.configuration(st.base, st.q)
    pose = model.frame_placement('grasp', q) if pose is None else pose  # e_1 = 0
    return RobotReference(V_r, dV_r, F, V_r, dV_r, pose)


def _body_jacobians(model, ctrl, q, S):
    """J_k S (6, 6) of every body in [platform, joint order], LOCAL frames (pinocchio)."""
    m, d = model.model, model.data
    pin.computeJointJacobians(m, d, q)
    pin.framesForwardKinematics(m, d, q)
    tree = ctrl.vdc.tree
    names = ['root_joint'] + [tree.names[k] for k in ctrl.vdc._perm]
    return [
        pin.getJointJacobian(m, d, m.getJointId(nm), pin.ReferenceFrame.LOCAL) @ S for nm in names
    ]


def test_exact_parameters_and_zero_errors_give_the_inverse_dynamics(model):
    """(6.26)–(6.30) with θ̂ = θ, θ̂_a = 0, e_1 = 0, e_2 = 0: τ = Sᵀ rnea(q, S q̇, S q̈) + Jᵀ F^r.

    A boundary layer (ε = 1e-3) so that the rounding-level e_2 (~1e-16) of q̇^d = J⁻¹ J q̇ gives
    σ ≈ 0 (``sign`` would turn it into ±K_3).
    """
    rng = np.random.default_rng(21)
    ctrl = make_robot_controller('backstepping', model, dict(GAINS, boundary_layer=1e-3))
    for _ in range(3):
        st = _state(rng)
        q, S, J, Jdot = _kin(model, st)
        qdd = rng.normal(size=6)
        F = rng.normal(scale=5.0, size=6)
        tau = ctrl.step(st, _ref(model, st, J @ st.qd, J @ qdd + Jdot @ st.qd, F), DT).copy()
        np.testing.assert_allclose(ctrl.e1, 0.0, atol=1e-9)
        np.testing.assert_allclose(ctrl.e2, 0.0, atol=1e-10)
        fext = [pin.Force.Zero() for _ in range(model.model.njoints)]
        expected = S.T @ pin.rnea(model.model, model.data, q, S @ st.qd, S @ qdd, fext)
        expected = expected + J.T @ F
        scale = np.abs(expected).max()
        np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-5 * scale)


def test_virtual_inputs_are_the_body_twists_of_the_desired_joint_rates(model):
    """(6.17)/(6.24): α_B = J_B q̇^d (pinocchio body Jacobians), e_2 = V_B − α_B = J_B(q̇ − q̇^d)."""
    rng = np.random.default_rng(22)
    ctrl = make_robot_controller('backstepping', model, GAINS)
    st = _state(rng)
    q, S, J, _ = _kin(model, st)
    V_r = J @ st.qd + rng.normal(scale=0.3, size=6)
    ctrl.step(st, _ref(model, st, V_r, rng.normal(size=6), np.zeros(6)), DT)
    qd_d = np.linalg.solve(J, V_r)
    np.testing.assert_allclose(ctrl.qd_d, qd_d, atol=1e-12)
    for k, Jk in enumerate(_body_jacobians(model, ctrl, q, S)):
        np.testing.assert_allclose(ctrl.e2[k], Jk @ (st.qd - qd_d), atol=1e-9)


def test_sign_terms_reach_the_joints_by_virtual_work(model):
    """(6.27)/(6.30): body wrenches W_k give τ = Σ_k Sᵀ J_kᵀ W_k (platform via the no-slip map),
    and the controller's switching torque is that of W_k = −K_3 sign(e_2^k)."""
    rng = np.random.default_rng(23)
    ctrl = make_robot_controller('backstepping', model, dict(GAINS, K3_v=2.0))
    st = _state(rng)
    q, S, J, _ = _kin(model, st)
    V_r = J @ st.qd + rng.normal(scale=0.3, size=6)
    ctrl.step(st, _ref(model, st, V_r, rng.normal(size=6), np.zeros(6)), DT)
    Js = _body_jacobians(model, ctrl, q, S)
    K3 = np.full((7, 6), GAINS['K3_B'])
    K3[0] = 2.0
    W = -K3 * np.sign(ctrl.e2)  # [platform, joint order]
    expected = sum(Jk.T @ Wk for Jk, Wk in zip(Js, W, strict=True))
    np.testing.assert_allclose(ctrl.tau_switching, expected, atol=1e-9)
    # body_wrench_torques alone, random wrenches (tree row order = [platform, joint order][rows]).
    Wr = rng.normal(size=(7, 6))
    Wt = np.empty_like(Wr)
    Wt[ctrl.body_rows] = Wr
    expected = sum(Jk.T @ Wk for Jk, Wk in zip(Js, Wr, strict=True))
    np.testing.assert_allclose(body_wrench_torques(ctrl.vdc, Wt), expected, atol=1e-9)


def test_position_error_enters_as_the_wrench_minus_e1_at_the_grasp(model):
    """(6.23)/(6.26): a grasp pose error e_1 = X_e − X_e^d adds Jᵀ(−e_1) to τ (the body carrying
    the grasp), nothing else changes (e_2 is a velocity error)."""
    rng = np.random.default_rng(24)
    st = _state(rng)
    q, S, J, _ = _kin(model, st)
    V_r = J @ st.qd + rng.normal(scale=0.3, size=6)
    dV_r = rng.normal(size=6)
    actual = model.frame_placement('grasp', q)
    offset = pin.SE3(pin.rpy.rpyToMatrix(0.02, -0.03, 0.05), np.array([0.01, -0.02, 0.03]))
    desired = actual * offset  # X^d in the grasp frame: [R^T(p_d − p); log(R^T R_d)] = log(offset)
    taus, e1s = [], []
    for pose in (actual, desired):
        ctrl = make_robot_controller('backstepping', model, GAINS)
        taus.append(ctrl.step(st, _ref(model, st, V_r, dV_r, np.zeros(6), pose), DT).copy())
        e1s.append(ctrl.e1.copy())
    e1 = -np.concatenate([offset.translation, pin.log3(offset.rotation)])
    np.testing.assert_allclose(e1s[1], e1, atol=1e-12)
    np.testing.assert_allclose(taus[1] - taus[0], J.T @ (-e1), atol=1e-9)


def test_update_laws_match_their_equations(model):
    """(6.26): θ̂_B⁺ − θ̂_B = dt ρ_B Y_Bᵀ(α_B − V_B); (6.29): θ̂_a⁺ − θ̂_a = dt ρ_a Y_aᵀ(q̇^d − q̇),
    with Y_B of Appendix I at (V_B, α_B, α̇_B) and Y_a = [q̈^d, sign q̇^d, q̇^d, 1]."""
    rng = np.random.default_rng(25)
    ctrl = make_robot_controller('backstepping', model, GAINS)
    st = _state(rng)
    q, S, J, Jdot = _kin(model, st)
    V_r = J @ st.qd + rng.normal(scale=0.3, size=6)
    dV_r = rng.normal(size=6)
    th0, tha0 = ctrl.theta.copy(), ctrl.theta_a.copy()
    ctrl.step(st, _ref(model, st, V_r, dV_r, np.zeros(6)), DT)
    qd_d = np.linalg.solve(J, V_r)
    qdd_d = np.linalg.solve(J, dV_r - Jdot @ qd_d)
    tree, rows = ctrl.vdc.tree, ctrl.body_rows
    Rb = pin.rpy.rpyToMatrix(0.0, 0.0, st.base[2])
    pin.framesForwardKinematics(model.model, model.data, q)
    names = ['root_joint'] + [tree.names[k] for k in ctrl.vdc._perm]
    for k, nm in enumerate(names):
        V, alpha, dalpha = tree.V[rows[k]], tree.Vr[rows[k]], tree.dVr[rows[k]]
        R = model.data.oMi[model.model.getJointId(nm)].rotation
        Y = regressor(V, alpha, dalpha, R.T @ GRAVITY)
        expected = DT * GAINS['rho_B'] * Y.T @ (alpha - V)
        np.testing.assert_allclose(ctrl.theta[k] - th0[k], expected, atol=1e-10)
    assert np.allclose(Rb, model.data.oMi[model.model.getJointId('root_joint')].rotation)
    Ya = actuator_regressor(qd_d, qdd_d)
    expected = DT * GAINS['rho_a'] * Ya * (qd_d - st.qd)[:, None]
    np.testing.assert_allclose(ctrl.theta_a - tha0, expected, atol=1e-10)
    assert np.abs(ctrl.theta - th0).max() > 1e-6


@pytest.mark.parametrize('shape', ['tanh', 'sat'])
def test_boundary_layer_is_sign_outside_and_continuous_inside(shape):
    eps = 0.01
    s = np.linspace(-0.1, 0.1, 20001)
    np.testing.assert_array_equal(switching(s), np.sign(s))  # ε = 0: the thesis's sign
    sig = switching(s, eps, shape)
    out = np.abs(s) >= eps
    if shape == 'sat':
        np.testing.assert_array_equal(sig[out], np.sign(s[out]))
    else:  # tanh: 1 − tanh(|s|/ε) ≤ 2 exp(−2|s|/ε) outside (0.27 at the edge, 4e-9 at 10 ε)
        bound = 2.0 * np.exp(-2.0 * np.abs(s[out]) / eps) + 1e-15  # + rounding
        assert np.all(np.abs(sig[out] - np.sign(s[out])) <= bound)
        assert np.all(np.sign(sig) == np.sign(s))
    # Continuous inside: Lipschitz with constant 1/ε (sign jumps by 2 across 0).
    assert np.abs(np.diff(sig)).max() <= (s[1] - s[0]) / eps * (1 + 1e-9)
    assert switching(np.array([0.0]), eps, shape)[0] == 0.0
    with pytest.raises(ValueError, match='boundary_layer'):
        switching(s, -1.0)
    with pytest.raises(ValueError, match='boundary_layer_shape'):
        switching(s, eps, 'cubic')


def test_boundary_layer_makes_the_torque_continuous_in_the_error(model):
    """Across e_2 = 0 the torque jumps by the sign terms with ε = 0, not with ε > 0."""
    rng = np.random.default_rng(26)
    st = _state(rng)
    q, S, J, Jdot = _kin(model, st)
    jumps = {}
    for eps in (0.0, 1e-3):
        taus = []
        for d in (-1e-9, 1e-9):  # V_r = J(q̇ + d): e_2 = −J_B d of one sign, then the other
            ctrl = make_robot_controller('backstepping', model, dict(GAINS, boundary_layer=eps))
            V_r = J @ (st.qd + d)
            taus.append(ctrl.step(st, _ref(model, st, V_r, Jdot @ st.qd, np.zeros(6)), DT).copy())
        jumps[eps] = np.abs(taus[1] - taus[0]).max()
    assert jumps[0.0] > 0.1  # several K_3 = 0.5 terms flip
    assert jumps[1e-3] < 1e-3


def _policy(gains=GAINS):
    sc = Scenario.load(shipped_scenarios()['ch5_sim2'], law='backstepping')
    placements = [
        pin.SE3(pin.rpy.rpyToMatrix(*r.grasp[3:]), np.array(r.grasp[:3])) for r in sc.robots
    ]
    grasp = Grasp([(p.rotation, p.translation) for p in placements])
    F_int_d = internal_force_reference(grasp, [5.0, 0.0, 0.0])
    params = nominal_object_params(sc.params)
    pol = make_object_policy('backstepping', placements, params, gains, F_int_d)
    ch4 = ObjectController(
        placements,
        params,
        ObjectControlGains(
            K_lambda=gains['K1_o'],
            K_o=gains['K2_o'],
            rho_o=gains['rho_o'],
            K_f=gains['K_f'],
            lambda_f=gains['lambda_f'],
        ),
        F_int_d,
    )
    x0 = trajectory_from_config(dict(sc.trajectory_config)).sample(0.5)
    return pol, ch4, grasp, x0


def test_object_level_adds_minus_e1_and_the_sign_term_to_the_ch4_object_control():
    """(6.19)–(6.22): α_o = V^d − K_1 e_1 is (4.15); F^{*r} = [Y_o θ̂_o − K_2 e_2] (the Ch. 4
    object control with K_o = K_2) − e_1 − K_3 sign(e_2); the contact wrenches carry it (6.22)."""
    pol, ch4, grasp, x0 = _policy()
    rng = np.random.default_rng(27)
    p = x0.position + np.array([0.01, -0.02, 0.005])
    R = x0.rotation @ pin.rpy.rpyToMatrix(0.01, 0.0, -0.02)
    V = rng.normal(scale=0.05, size=6)
    Fc = rng.normal(scale=2.0, size=(2, 6))
    refs = pol.step(x0, p, R, V, Fc, DT)
    r4 = ch4.step(x0, p, R, V, Fc, DT)
    np.testing.assert_allclose(refs.twist_required, r4.twist_required, atol=1e-12)  # (6.15)
    e1 = -np.concatenate([R.T @ (x0.position - p), pin.log3(R.T @ x0.rotation)])
    e2 = V - ch4.V_r
    np.testing.assert_allclose(pol.e1_o, e1, atol=1e-12)
    np.testing.assert_allclose(pol.e2_o, e2, atol=1e-12)
    F_o = ch4.F_o_r - e1 - GAINS['K3_o'] * np.sign(e2)
    np.testing.assert_allclose(pol.F_o_r, F_o, atol=1e-9)
    np.testing.assert_allclose(grasp.net_wrench(refs.wrench_required.reshape(-1)), F_o, atol=1e-9)
    np.testing.assert_allclose(pol.theta_hat, ch4.theta_hat, atol=1e-12)  # same update law
