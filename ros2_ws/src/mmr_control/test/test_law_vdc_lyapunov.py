# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The Ch. 5.4 law ``vdc_lyapunov`` against independent truths.

Truths: pinocchio ``rnea`` of the constrained model (exact parameters, zero errors); the
end-effector regressor Q of (5.22) built column by column from unit parameter vectors (for the
update law (5.28) and ``U = Qθ̂ + Γ s − F_e^r`` of (5.33)); ``Grasp.internal_wrenches`` (ρ^T λ_I,
(5.8)) and the nominal object wrench for (5.29).
"""

import numpy as np
import pinocchio as pin
import pytest

from mmr_bringup.scenarios import shipped_scenarios
from mmr_control.grasp import Grasp, object_wrench
from mmr_control.laws import make_object_policy, make_robot_controller
from mmr_control.laws.base import RobotReference, RobotState
from mmr_control.model import MMRModel
from mmr_control.object_control import internal_force_reference, nominal_object_params
from mmr_control.rigid_body import GRAVITY
from mmr_control.scenario import Scenario
from mmr_control.trajectory import trajectory_from_config
from mmr_control.vdc import MMRVDC

GAINS = {'Gamma': 250.0, 'K_p': 125.0, 'K_lambda': 5.0, 'rho_theta': 0.8, 'lambda_f': 4.0}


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


def _ref(V_r, dV_r, F):
    return RobotReference(V_r, dV_r, F, V_r, dV_r, pin.SE3.Identity())


def _kin(model, st, h=1e-6):
    q = model.configuration(st.base, st.q)
    S = model.velocity_map(q)
    J = model.grasp_jacobian_eta(q)
    v = S @ st.qd
    Jp = model.grasp_jacobian_eta(pin.integrate(model.model, q, v * h))
    Jm = model.grasp_jacobian_eta(pin.integrate(model.model, q, -v * h))
    return q, S, J, (Jp - Jm) / (2 * h)


def test_exact_parameters_and_zero_errors_give_the_inverse_dynamics(model):
    """(5.22)/(5.33) with θ̂ = θ and s = 0: τ = Sᵀ rnea(q, S q̇, S q̈) + Jᵀ F^r."""
    rng = np.random.default_rng(11)
    ctrl = make_robot_controller('vdc_lyapunov', model, GAINS)
    for _ in range(3):
        st = _state(rng)
        q, S, J, Jdot = _kin(model, st)
        qdd = rng.normal(size=6)
        F = rng.normal(scale=5.0, size=6)
        ref = _ref(J @ st.qd, J @ qdd + Jdot @ st.qd, F)
        tau = ctrl.step(st, ref, 0.002).copy()
        np.testing.assert_allclose(ctrl.s, 0.0, atol=1e-12)
        fext = [pin.Force.Zero() for _ in range(model.model.njoints)]
        expected = S.T @ pin.rnea(model.model, model.data, q, S @ st.qd, S @ qdd, fext)
        expected = expected + J.T @ F
        scale = np.abs(expected).max()
        np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-5 * scale)


def _regressor_Q(model, st, qd_r, qdd_r):
    """Q (6, 13(n+1)) of (5.22) column by column: τ(θ = e_k) = Jᵀ Q e_k (τ is linear in θ)."""
    vdc = MMRVDC.from_model(model)
    c, s = np.cos(st.base[2]), np.sin(st.base[2])
    R0 = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    q = model.configuration(st.base, st.q)
    J = model.grasp_jacobian_eta(q)
    shape = vdc.true_theta().shape
    cols = []
    for k in range(shape[0] * shape[1]):
        e = np.zeros(shape[0] * shape[1])
        e[k] = 1.0
        tau = vdc.evaluate(st.q, st.qd, qd_r, qdd_r, e.reshape(shape), R0=R0).copy()
        cols.append(np.linalg.solve(J.T, tau))
    return np.array(cols).T, J, R0


def test_control_and_update_law_against_Q_built_column_by_column(model):
    """U = Q θ̂ + Γ s + F^r (5.33) and θ̂⁺ − θ̂ = dt Γ_θ⁻¹ Qᵀ s (5.28), s = V^r − V (5.25)."""
    rng = np.random.default_rng(12)
    gains = dict(GAINS, Gamma=[250.0, 240.0, 230.0, 50.0, 40.0, 30.0])
    ctrl = make_robot_controller('vdc_lyapunov', model, gains)
    ctrl.theta *= 1.0 + 0.2 * rng.random(ctrl.theta.shape)  # θ̂ ≠ θ
    st = _state(rng)
    q, S, J, _ = _kin(model, st)
    V_r = J @ st.qd + rng.normal(scale=0.3, size=6)
    dV_r = rng.normal(size=6)
    F = rng.normal(scale=5.0, size=6)
    theta0 = ctrl.theta.copy()
    dt = 0.002
    tau = ctrl.step(st, _ref(V_r, dV_r, F), dt).copy()
    s = V_r - J @ st.qd
    np.testing.assert_allclose(ctrl.s, s, atol=1e-12)
    Q, J, _ = _regressor_Q(
        model, st, ctrl.qd_r, np.linalg.solve(J, dV_r - _jdot_fd(model, st) @ ctrl.qd_r)
    )
    U = Q @ theta0.reshape(-1) + np.asarray(gains['Gamma']) * s + F
    np.testing.assert_allclose(tau, J.T @ U, rtol=1e-6, atol=1e-6 * np.abs(tau).max())
    dtheta = dt * gains['rho_theta'] * Q.T @ s
    assert np.linalg.norm(dtheta) > 1e-6
    np.testing.assert_allclose(
        (ctrl.theta - theta0).reshape(-1), dtheta, rtol=1e-6, atol=1e-6 * np.abs(dtheta).max()
    )


def _jdot_fd(model, st, h=1e-6):
    """The controller's own forward-difference J̇ (so q̈_r is the same to rounding)."""
    q = model.configuration(st.base, st.q)
    v = model.velocity_map(q) @ st.qd
    J = model.grasp_jacobian_eta(q)
    return (model.grasp_jacobian_eta(pin.integrate(model.model, q, v * h)) - J) / h


def _policy(law_gains=GAINS):
    sc = Scenario.load(shipped_scenarios()['ch5_sim2'], law='vdc_lyapunov')
    placements = [
        pin.SE3(pin.rpy.rpyToMatrix(*r.grasp[3:]), np.array(r.grasp[:3])) for r in sc.robots
    ]
    grasp = Grasp([(p.rotation, p.translation) for p in placements])
    F_int_d = internal_force_reference(grasp, [5.0, 0.0, 0.0])
    params = nominal_object_params(sc.params)
    pol = make_object_policy('vdc_lyapunov', placements, params, law_gains, F_int_d)
    x0 = trajectory_from_config(dict(sc.trajectory_config)).sample(0.0)
    return pol, grasp, params, x0


def test_object_level_wrench_is_the_object_dynamics_plus_K_p_times_the_internal_error():
    """(5.29): net wrench Y_o θ_o (5.18) at V_o^r (5.11); internal part K_p ρᵀ(λ_Id − λ_I)."""
    pol, grasp, params, x0 = _policy()
    Fc = np.zeros((2, 6))  # nothing measured: λ_I = 0
    for _ in range(3000):  # the (4.17) filter settles on 0 (λ_f T = 0.008 per step)
        refs = pol.step(x0, x0.position, x0.rotation, np.zeros(6), Fc, 0.002)
    Fr = refs.wrench_required.reshape(-1)
    # Truth of the internal part: every robot pushes λ_Id = [5, 0, 0] in its grasp frame,
    # projected by ρᵀ (5.8): Grasp.internal_wrenches.
    lam = np.tile([5.0, 0.0, 0.0, 0.0, 0.0, 0.0], 2)
    internal = GAINS['K_p'] * grasp.internal_wrenches(lam)
    net_only = grasp.distribute(grasp.net_wrench(Fr), np.zeros(6))
    np.testing.assert_allclose(Fr - net_only, internal, atol=1e-6 * np.abs(internal).max())
    g_o = x0.rotation.T @ GRAVITY
    V_r = pol.V_r
    np.testing.assert_allclose(V_r, 0.0, atol=1e-12)  # at rest on the pose: no C_o term
    F_o = object_wrench(params, V_r, _dVr(pol, x0), g_o)
    np.testing.assert_allclose(grasp.net_wrench(Fr), F_o, atol=1e-9)
    # (5.15): the contact twists are the object's required twist carried to each grasp.
    np.testing.assert_allclose(refs.twist_required.reshape(-1), grasp.contact_twists(V_r))


def _dVr(pol, x0):
    """V̇_o^r of (5.11) at rest on the desired pose at t = 0: the desired acceleration."""
    R = x0.rotation
    return np.concatenate([R.T @ x0.ddx[:3], R.T @ np.array([0.0, 0.0, x0.ddx[3]])])


def test_internal_force_loop_settles_at_K_p_over_1_plus_K_p_with_one_period_delay():
    """The printed proportional loop (5.29) with the chosen λ_f: stable at T = 2 ms, K_p = 125."""
    pol, grasp, _, x0 = _policy()
    Fc = np.zeros((2, 6))
    for _ in range(1000):
        refs = pol.step(x0, x0.position, x0.rotation, np.zeros(6), Fc, 0.002)
        # A rigid grasp: next period's measured internal force is what was commanded.
        Fc = grasp.distribute(np.zeros(6), grasp.internal_force(refs.wrench_required.reshape(-1)))
        Fc = Fc.reshape(2, 6)
    K = GAINS['K_p']
    np.testing.assert_allclose(pol.F_int_filt, K / (1 + K) * pol.F_int_d, atol=1e-6)
