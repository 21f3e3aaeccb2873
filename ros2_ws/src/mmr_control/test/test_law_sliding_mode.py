# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The law registry and the Ch. 7.3 sliding-mode cores, against independent truths.

Truths: numerical quadrature of the bump integral (7.31); pinocchio ``rnea`` and the
``Ṁ − 2C`` skew property (Property 7.2) from finite differences of ``crba``; the grasp's
internal-force map (4.8) applied to the distributed wrenches.
"""

import numpy as np
import pinocchio as pin
import pytest

from mmr_bringup.scenarios import shipped_scenarios
from mmr_control.grasp import Grasp
from mmr_control.laws import REGISTRY, get_law, make_object_policy, make_robot_controller
from mmr_control.laws.base import RobotReference, RobotState
from mmr_control.laws.sliding_mode import (
    SlidingModeRobotController,
    bump,
    nominal_passive_torque,
    reaching_gain,
)
from mmr_control.model import MMRModel
from mmr_control.object_control import internal_force_reference, nominal_object_params
from mmr_control.scenario import LAWS, Scenario, load_gain_sets
from mmr_control.trajectory import trajectory_from_config


@pytest.fixture(scope='module')
def model():
    return MMRModel.from_parameter_set('thesis_sim')


def _state(rng, model):
    q_arm = np.array([0.3, -0.7, 0.8, 0.2]) + 0.1 * rng.standard_normal(4)
    return RobotState(
        base=np.array([1.0, -0.5, 0.4]),
        q=np.concatenate([rng.standard_normal(2), q_arm]),
        qd=0.3 * rng.standard_normal(6),
    )


# -- registry ----------------------------------------------------------------------------------
def test_registry_names_the_scenario_laws_and_their_gain_sets():
    assert tuple(REGISTRY) == LAWS
    sets = load_gain_sets()
    for law in LAWS:
        assert law in sets, f'gains.yaml has no section for {law}'
    with pytest.raises(ValueError, match='known laws are vdc'):
        get_law('pid')


@pytest.mark.parametrize('law', LAWS)
def test_every_law_builds_both_levels_and_names_its_signals(law, model):
    sc = Scenario.load(shipped_scenarios()['ch4_sim'], law=law)
    placements = [
        pin.SE3(pin.rpy.rpyToMatrix(*r.grasp[3:]), np.array(r.grasp[:3])) for r in sc.robots
    ]
    grasp = Grasp([(p.rotation, p.translation) for p in placements])
    F_int_d = internal_force_reference(grasp, [5.0, 0.0, 0.0])
    policy = make_object_policy(
        law, placements, nominal_object_params(sc.params), sc.gains, F_int_d
    )
    traj = trajectory_from_config(dict(sc.trajectory_config))
    x0 = traj.sample(0.0)
    refs = policy.step(x0, x0.position, x0.rotation, np.zeros(6), None, sc.control_period)
    assert refs.wrench_required.shape == (2, 6)
    ctrl = make_robot_controller(law, model, sc.gains)
    rng = np.random.default_rng(3)
    ref = RobotReference(
        refs.twist_required[0],
        refs.twist_required_dot[0],
        refs.wrench_required[0],
        refs.twist_desired[0],
        refs.twist_desired_dot[0],
        refs.pose_desired[0],
    )
    tau = ctrl.step(_state(rng, model), ref, sc.control_period)
    assert tau.shape == (6,) and np.all(np.isfinite(tau))
    assert len(ctrl.signal_names) == len(ctrl.signals) > 0
    assert len(ctrl.theta_names()) == len(ctrl.theta_hat())


# -- bump function and reaching gain (7.31) ----------------------------------------------------
@pytest.mark.parametrize('order', [1, 2, 3])
def test_bump_is_the_normalised_integral_of_7_31(order):
    b = 0.3
    sig = np.linspace(0.0, b, 200001)
    f = sig**order * (b - sig) ** order  # g(σ) g(b − σ)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(sig))])
    xs = np.array([0.01, 0.07, 0.15, 0.22, 0.29])
    expected = np.interp(xs, sig, cum / cum[-1])  # trapezoidal quadrature, error ~1e-10
    np.testing.assert_allclose(bump(xs, b, order), expected, atol=1e-8)
    np.testing.assert_allclose(bump([-1.0, 0.0, b, 2 * b], b, order), [0.0, 0.0, 1.0, 1.0])
    assert np.all(np.diff(bump(np.linspace(1e-4, b - 1e-4, 50), b, order)) > 0)


def test_reaching_gain_is_K_at_the_surface_and_K_over_beta_beyond_s_q():
    K, beta, s_q = 10.0, 0.1, 0.05
    g = reaching_gain(np.array([0.0, 1e-9, -0.2, 0.05, 0.025, -0.025]), K, beta, s_q)
    np.testing.assert_allclose(g[:4], [K, K, K / beta, K / beta], rtol=1e-6)
    assert K < g[4] < K / beta and g[4] == pytest.approx(g[5])  # even in s
    # Remark 7.5: β = 1 is the conventional reaching law.
    np.testing.assert_allclose(reaching_gain(np.array([0.0, 0.3]), K, 1.0, s_q), [K, K])


# -- the nominal model term of (7.24) ----------------------------------------------------------
def test_passive_torque_matches_rnea_and_keeps_Mdot_minus_2C_skew(model):
    rng = np.random.default_rng(7)
    st = _state(rng, model)
    q = model.configuration(st.base, st.q)
    S = model.velocity_map(q)
    a = rng.standard_normal(6)
    # With q̇_r = q̇: M q̈_r + C q̇ + G is the reduced inverse dynamics (pinocchio rnea).
    data = model.model.createData()
    expected = S.T @ pin.rnea(model.model, data, q, S @ st.qd, S @ a)
    np.testing.assert_allclose(
        nominal_passive_torque(model, q, st.qd, st.qd, a), expected, rtol=1e-9, atol=1e-9
    )
    # Property 7.2 for the reduced C of the term: x^T (Ṁ − 2C) x = 0, Ṁ by a central difference.
    eps = 1e-6
    v = S @ st.qd

    def M_red(qq):
        M = pin.crba(model.model, data, qq)
        return S.T @ (np.triu(M) + np.triu(M, 1).T) @ S

    Mdot = (
        M_red(pin.integrate(model.model, q, v * eps))
        - M_red(pin.integrate(model.model, q, -v * eps))
    ) / (2 * eps)
    C = S.T @ pin.computeCoriolisMatrix(model.model, data, q, v) @ S
    x = rng.standard_normal(6)
    assert abs(x @ (Mdot - 2 * C) @ x) < 1e-6 * (1 + np.abs(Mdot).max())


# -- the robot level: surfaces (7.22)-(7.23) and the laws (7.24), (7.30), (7.36) ---------------
def _smc_gains(**kw):
    g = dict(load_gain_sets()['sliding_mode']['ch7_sim'])
    g.update(kw)
    return g


def _ref_at_actual(model, st, V_d):
    q = model.configuration(st.base, st.q)
    return RobotReference(
        np.zeros(6), np.zeros(6), np.zeros(6), V_d, np.zeros(6), model.frame_placement('grasp', q)
    )


def test_surface_is_velocity_error_on_the_desired_pose_and_laws_act_against_it(model):
    rng = np.random.default_rng(11)
    st = _state(rng, model)
    q = model.configuration(st.base, st.q)
    J = model.grasp_jacobian_eta(q)
    V_d = 0.1 * rng.standard_normal(6)
    ref = _ref_at_actual(model, st, V_d)  # e = 0: s = V_e − V_ed (7.23)
    for variant in ('bump', 'wang', 'conventional'):
        c = SlidingModeRobotController(model, _smc_gains(a_hat_0=2.0, gamma=1.0), variant)
        tau = c.step(st, ref, 0.002)
        s = J @ st.qd - V_d
        np.testing.assert_allclose(c.s, s, atol=1e-12)
        # τ = τ_ff + J^T U: the feedback part U opposes s (s^T U < 0, (7.29)/(7.35)).
        U = np.linalg.solve(J.T, tau - c.tau_ff)
        np.testing.assert_allclose(U, c.U, atol=1e-9)
        assert s @ U < 0.0
        if variant == 'wang':
            # U = −K_s s − Σ s â ψ² / (‖s‖ψ + δ): exactly along −s.
            np.testing.assert_allclose(np.cross(U[:3], s[:3]), 0.0, atol=1e-9)


def test_bound_adaptation_follows_7_36(model):
    rng = np.random.default_rng(5)
    st = _state(rng, model)
    V_d = 0.2 * rng.standard_normal(6)
    g = _smc_gains(a_hat_0=[1.0, 2.0, 3.0, 4.0, 5.0], gamma=[10.0, 20.0, 30.0, 40.0, 50.0])
    c = SlidingModeRobotController(model, g, 'bump')
    a0 = c.a_hat.copy()
    dt = 0.002
    c.step(st, _ref_at_actual(model, st, V_d), dt)
    s, psi = c.s, c.signals[12:]
    ns = np.linalg.norm(s)
    delta, gp = g['delta_0'], g['gamma_prime']  # t = 0: δ_i(0), γ'_i(0)
    expected = a0 + dt * np.array(g['gamma']) * (ns**2 * psi**2 / (ns * psi + delta) - gp * a0)
    np.testing.assert_allclose(c.a_hat, expected, rtol=1e-12)


def test_bound_projection_keeps_a_hat_in_0_a_max(model):
    rng = np.random.default_rng(5)
    st = _state(rng, model)
    V_d = 0.2 * rng.standard_normal(6)
    dt = 0.002
    a_max = [0.5, 1.0, 2.5, 100.0, 4.0]
    g = _smc_gains(
        a_hat_0=[1.0, 2.0, 3.0, 4.0, 5.0], gamma=[1e3, 1e3, 1e3, 1e3, 1e3], gamma_prime=0.0
    )
    free = SlidingModeRobotController(model, g, 'bump')
    c = SlidingModeRobotController(model, dict(g, a_hat_max=a_max), 'bump')
    # â(0) is projected too: min(â_0, â_max).
    np.testing.assert_allclose(c.a_hat, [0.5, 1.0, 2.5, 4.0, 4.0])
    free.a_hat[:] = c.a_hat
    ref = _ref_at_actual(model, st, V_d)
    free.step(st, ref, dt)
    c.step(st, ref, dt)
    # Expected: the unprojected (7.36) step (growing: no leakage) clipped to [0, â_max].
    np.testing.assert_allclose(c.a_hat, np.clip(free.a_hat, 0.0, a_max), rtol=1e-12)
    assert c.a_hat[3] == free.a_hat[3]  # below its â_max: (7.36) unchanged
    assert np.any(free.a_hat > a_max)
    # A leakage step from below never drives â negative either.
    g2 = _smc_gains(a_hat_0=1.0, gamma=1e4, a_hat_max=10.0)
    c2 = SlidingModeRobotController(model, g2, 'bump')
    c2.step(st, _ref_at_actual(model, st, np.zeros(6)), dt)
    assert np.all(c2.a_hat >= 0.0) and np.all(c2.a_hat <= 10.0)
    with pytest.raises(ValueError, match='a_hat_max'):
        SlidingModeRobotController(model, _smc_gains(a_hat_max=-1.0), 'bump')


def test_object_policy_internal_force_law_7_21():
    sc = Scenario.load(shipped_scenarios()['ch4_sim'], law='sliding_mode')
    placements = [
        pin.SE3(pin.rpy.rpyToMatrix(*r.grasp[3:]), np.array(r.grasp[:3])) for r in sc.robots
    ]
    grasp = Grasp([(p.rotation, p.translation) for p in placements])
    F_int_d = internal_force_reference(grasp, [5.0, 0.0, 0.0])
    pol = make_object_policy(
        'sliding_mode', placements, nominal_object_params(sc.params), sc.gains, F_int_d
    )
    x0 = trajectory_from_config(dict(sc.trajectory_config)).sample(0.0)
    err = np.zeros_like(F_int_d)
    err[0] = 0.4  # measured internal force 0.4 N above the reference
    Fc = grasp.distribute(np.zeros(6), F_int_d + err)
    for _ in range(2000):  # the (4.17) filter settles (λ_f T = 0.04 per step)
        refs = pol.step(x0, x0.position, x0.rotation, np.zeros(6), Fc.reshape(2, 6), 0.002)
    # (7.21): λ_Ir = λ_Id − K_λ (λ_I − λ_Id); (7.30) carries no object dynamics.
    expected = F_int_d - sc.gains['K_lambda'] * err
    F_int = grasp.internal_force(refs.wrench_required.reshape(-1))
    np.testing.assert_allclose(F_int, expected, atol=1e-9)
    np.testing.assert_allclose(grasp.net_wrench(refs.wrench_required.reshape(-1)), 0, atol=1e-9)


def test_psi_1_is_the_desired_acceleration_not_the_reference_one(model):
    # ψ_1 = ‖V̇_ed‖ (docs/laws.md): a pose error (which puts K_p ė into V̇_er) leaves it unchanged.
    rng = np.random.default_rng(3)
    st = _state(rng, model)
    q = model.configuration(st.base, st.q)
    dV_d = np.array([0.3, -0.2, 0.1, 0.0, 0.05, -0.1])
    X = model.frame_placement('grasp', q)
    for offset in (np.zeros(3), np.array([0.02, -0.01, 0.03])):
        X_d = pin.SE3(X.rotation, X.translation + offset)
        ref = RobotReference(np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6), dV_d, X_d)
        c = SlidingModeRobotController(model, _smc_gains(), 'bump')
        c.step(st, ref, 0.002)
        # Expected: the norm of the V̇_ed passed in, whatever the pose error.
        assert c.signals[12] == pytest.approx(np.linalg.norm(dV_d), rel=1e-12)


@pytest.mark.parametrize('variant', ['bump', 'wang', 'conventional'])
def test_wheel_torques_are_saturated_at_the_traction_limit_and_the_arm_is_not(model, variant):
    rng = np.random.default_rng(8)
    st = _state(rng, model)
    V_d = 0.5 * rng.standard_normal(6)
    ref = _ref_at_actual(model, st, V_d)
    free = SlidingModeRobotController(model, _smc_gains(a_hat_0=5.0), variant)
    tau_free = free.step(st, ref, 0.002).copy()
    limit = 0.5 * np.abs(tau_free[:2]).min()  # both wheels beyond the limit
    assert limit > 0.0
    c = SlidingModeRobotController(model, _smc_gains(a_hat_0=5.0, wheel_torque_max=limit), variant)
    tau = c.step(st, ref, 0.002)
    # Expected: the unsaturated law's wheel torques clipped to ±limit, the arm's unchanged.
    np.testing.assert_allclose(tau[:2], np.sign(tau_free[:2]) * limit, rtol=1e-12)
    np.testing.assert_allclose(tau[2:], tau_free[2:], rtol=1e-12)
    with pytest.raises(ValueError, match='wheel_torque_max'):
        SlidingModeRobotController(model, _smc_gains(wheel_torque_max=0.0), variant)


def test_sampled_gain_set_keeps_the_printed_gains_and_a_stable_leakage():
    sets = load_gain_sets()
    printed = sets['sliding_mode']['ch7_sim']
    # The printed Ch. 7.4 values (thesis p. "The control gains ... are chosen as").
    assert (printed['K_p'], printed['K_lambda'], printed['K_s'], printed['beta'], printed['K']) == (
        50.0,
        25.0,
        50.0,
        0.1,
        10.0,
    )
    for law in ('sliding_mode', 'sliding_mode_wang', 'sliding_mode_conventional'):
        g = sets[law]['ch7_sim_sampled']
        for k in ('K_p', 'K_lambda', 'K_s', 'beta', 'gamma_prime'):
            assert g[k] == printed[k], (law, k)
        # Discrete leakage of (7.36): γ'_0 γ_i T < 1 keeps â from flipping sign (T = 2 ms).
        assert 0.8 * max(g['gamma']) * 0.002 < 1.0
        # One-period-delayed (7.21) loop through the (4.17) filter: |1 − λ_f T (1 + K_λ)| < 1.
        assert abs(1.0 - g['lambda_f'] * 0.002 * (1.0 + g['K_lambda'])) < 1.0
