# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The end-effector force observer (Alcocer et al. 2003) against independent truths.

Truths: pinocchio ``rnea`` (the reduced dynamics must equal Sᵀ rnea), finite differences of
``crba`` along the motion (Ṁ_r = C_r + C_rᵀ, the identity the observer rests on), and a
simulation of the reduced robot by pinocchio with an external wrench applied at the grasp frame
through ``rnea``'s ``fext`` argument (not through the grasp Jacobian the observer inverts).
"""

import re

import numpy as np
import pinocchio as pin
import pytest

from mmr_control.force_observer import ForceObserver, reduced_dynamics
from mmr_control.model import MMRModel
from mmr_description import GRASP_FRAME


@pytest.fixture(scope='module')
def model():
    return MMRModel.from_parameter_set('thesis_sim')


def _q(model, rng):
    q_arm = np.array([0.3, -0.7, 0.8, 0.2]) + 0.1 * rng.standard_normal(4)
    return model.configuration([1.0, -0.5, 0.4], np.concatenate([rng.standard_normal(2), q_arm]))


def test_reduced_dynamics_equal_projected_rnea(model):
    rng = np.random.default_rng(1)
    S = model.velocity_map(model.configuration([0, 0, 0], np.zeros(6)))
    for _ in range(5):
        q = _q(model, rng)
        eta, deta = rng.standard_normal(6), rng.standard_normal(6)
        M_r, C_r, g_r = reduced_dynamics(model, q, eta)
        # S is constant (body-frame planar root), so v̇ = S η̇.
        truth = S.T @ pin.rnea(model.model, model.data, q, S @ eta, S @ deta)
        np.testing.assert_allclose(M_r @ deta + C_r @ eta + g_r, truth, atol=1e-9)
        np.testing.assert_allclose(M_r, M_r.T, atol=1e-12)
        assert np.linalg.eigvalsh(M_r).min() > 0.0


def test_reduced_inertia_rate_is_coriolis_plus_transpose(model):
    # Ṁ_r by central differences along q̇ = S η; the observer's ṗ = τ + τ_ext + C_rᵀη − g_r.
    rng = np.random.default_rng(2)
    S = model.velocity_map(model.configuration([0, 0, 0], np.zeros(6)))
    h = 1e-6
    for _ in range(5):
        q, eta = _q(model, rng), rng.standard_normal(6)
        Mp = reduced_dynamics(model, pin.integrate(model.model, q, S @ eta * h), eta)[0]
        Mm = reduced_dynamics(model, pin.integrate(model.model, q, -S @ eta * h), eta)[0]
        C_r = reduced_dynamics(model, q, eta)[1]
        np.testing.assert_allclose((Mp - Mm) / (2 * h), C_r + C_r.T, atol=1e-6)


class _ReducedRobot:
    """The no-slip robot integrated by RK4 (sub-steps of h) with pinocchio's dynamics.

    ``F_ee_on_object`` (6,), in the grasp frame: the robot feels its opposite at the grasp frame,
    applied as an external force on the grasp's parent joint (rnea ``fext``).
    """

    def __init__(self, model: MMRModel, q0: np.ndarray, F_ee_on_object: np.ndarray) -> None:
        self.m = model
        self.S = model.velocity_map(q0)
        self.q = q0.copy()
        self.eta = np.zeros(6)
        frame = model.model.frames[model.model.getFrameId(GRASP_FRAME)]
        self.fext = pin.StdVec_Force()
        for _ in range(model.model.njoints):
            self.fext.append(pin.Force.Zero())
        self.fext[frame.parentJoint] = frame.placement.act(pin.Force(-np.asarray(F_ee_on_object)))

    def accel(self, q, eta, tau):
        m, d, S = self.m.model, self.m.data, self.S
        v = S @ eta
        M = pin.crba(m, d, q)
        M = np.triu(M) + np.triu(M, 1).T
        # rnea(q, v, 0, fext) = h(q, v) − Σ Jᵀ fext: the external wrench's generalised force.
        h_ext = pin.rnea(m, d, q, v, np.zeros(m.nv), self.fext)
        return np.linalg.solve(S.T @ M @ S, tau - S.T @ h_ext)

    def step(self, tau, T, n_sub=8):
        h = T / n_sub
        for _ in range(n_sub):
            q, e = self.q, self.eta

            def f(dq_v, de, q=q, e=e):
                qi = pin.integrate(self.m.model, q, dq_v)
                ei = e + de
                return self.S @ ei, self.accel(qi, ei, tau)

            k1 = f(np.zeros(self.m.nv), np.zeros(6))
            k2 = f(0.5 * h * k1[0], 0.5 * h * k1[1])
            k3 = f(0.5 * h * k2[0], 0.5 * h * k2[1])
            k4 = f(h * k3[0], h * k3[1])
            self.q = pin.integrate(self.m.model, q, h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]))
            self.eta = e + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])


def _run(model, F, K_I, T, n, layout='unicycle'):
    """Drive the robot through a smooth motion against the wrench F.

    Returns the estimates F̂ (n, 6), the true τ_ext (n, 6) = Sᵀ(rnea(q, v, 0, fext) − rnea(q, v,
    0)) sign-flipped, and the grasp Jacobians (n, 6, 6) at the samples.
    """
    q0 = model.configuration([0.0, 0.0, 0.3], [0.0, 0.0, 0.2, -0.7, 0.8, 0.1])
    robot = _ReducedRobot(model, q0, F)
    obs = ForceObserver(model, K_I, eta=layout)
    m, d = model.model, model.data
    tau = np.zeros(6)
    est, tau_ext, jac = [], [], []
    for k in range(n):
        _, qj = model.split_configuration(robot.q)
        eta = robot.eta  # the truth's η are the joint rates (no slip: (v, ω) follow from them)
        if layout == 'unicycle':
            eta = np.concatenate([model.wheel_rates_to_unicycle(eta[:2]), eta[2:]])
        est.append(obs.update(qj, eta, tau, T))
        v, a0 = robot.S @ robot.eta, np.zeros(m.nv)
        h_ext = pin.rnea(m, d, robot.q, v, a0, robot.fext).copy()
        tau_ext.append(robot.S.T @ (pin.rnea(m, d, robot.q, v, a0) - h_ext))
        J = model.grasp_jacobian_eta(robot.q)
        jac.append(J)
        # Gravity compensation, the hand pushing back against F (Jᵀ F), and a damped push along
        # a slow sinusoid of every joint rate (0.3 rad/s, 0.5 Hz): the same motion for every F.
        _, _, g_r = reduced_dynamics(model, robot.q, robot.eta)
        eta_d = 0.3 * np.sin(2.0 * np.pi * 0.5 * k * T + np.arange(6))
        tau = g_r + J.T @ F + 5.0 * (eta_d - robot.eta)
        robot.step(tau, T)
    return np.array(est), np.array(tau_ext), np.array(jac)


@pytest.mark.parametrize('layout', ['unicycle', 'wheels'])
def test_zero_external_wrench_gives_zero_estimate(model, layout):
    est, tau_ext, _ = _run(model, np.zeros(6), K_I=50.0, T=0.002, n=250, layout=layout)
    np.testing.assert_allclose(tau_ext, 0.0, atol=1e-12)
    # Source of the bound: the trapezoid rule on Cᵀη − g over T = 2 ms of a motion at 0.3 rad/s
    # (the RK4 truth is exact to ~1e-9); measured ~1e-4 N.
    np.testing.assert_allclose(est, 0.0, atol=2e-3)


@pytest.mark.parametrize(('K_I', 'layout'), [(20.0, 'unicycle'), (50.0, 'wheels')])
def test_estimate_is_the_first_order_lag_of_the_applied_wrench(model, K_I, layout):
    F = np.array([3.0, -2.0, 6.0, 0.5, -0.8, 0.3])  # EE on object, grasp frame [N, N·m]
    T, n = 0.002, 500
    est, tau_ext, jac = _run(model, F, K_I, T, n, layout)
    # The robot feels −F: τ_ext = −Jᵀ F (checks the sign convention of fext and of J).
    np.testing.assert_allclose(tau_ext, -np.einsum('kij,i->kj', jac, F), atol=1e-9)
    # The stated dynamics ṙ = K_I(τ_ext − r), r(0) = 0, sampled as the observer is: backward
    # Euler in r, the period's integral of τ_ext by the trapezoid rule.
    r = np.zeros(6)
    lag = [np.zeros(6)]
    for k in range(1, n):
        r = (r + K_I * T * 0.5 * (tau_ext[k - 1] + tau_ext[k])) / (1.0 + K_I * T)
        lag.append(-np.linalg.solve(jac[k].T, r))
    lag = np.array(lag)
    # Source of the bound: the RK4 truth (~1e-9) and the trapezoid rule on Cᵀη − g (the zero-
    # wrench test); measured < 2e-3 of |F|.
    np.testing.assert_allclose(est, lag, atol=0.005 * np.linalg.norm(F))
    # From r(0) = 0 at rest-to-slow motion: 63 % of F at t = 1/K_I (the discrete pole
    # 1/(1 + K_I T) gives 1 − (1 + K_I T)^-k), and F itself after 10 time constants.
    k_tau = int(round(1.0 / (K_I * T)))
    frac = 1.0 - (1.0 + K_I * T) ** -k_tau
    assert abs(frac - (1.0 - np.exp(-1.0))) < 0.05
    np.testing.assert_allclose(est[k_tau], frac * F, atol=0.01 * np.linalg.norm(F))
    # Converged: the lag of a τ_ext that changes with the motion, |τ̇_ext|/K_I, stays < 2 % |F|.
    tail = est[10 * k_tau :]
    np.testing.assert_allclose(tail, np.tile(F, (len(tail), 1)), atol=0.02 * np.linalg.norm(F))


def test_bad_bandwidth_and_dt_are_refused(model):
    with pytest.raises(ValueError, match='bandwidth'):
        ForceObserver(model, 0.0)
    obs = ForceObserver(model)
    obs.update(np.zeros(6), np.zeros(6), np.zeros(6), 0.002)
    with pytest.raises(ValueError, match='dt'):
        obs.update(np.zeros(6), np.zeros(6), np.zeros(6), 0.0)
    obs.reset()
    assert not obs.initialised


# -- selection through the scenario ---------------------------------------------------------------
def _ch4(**kw):
    from mmr_bringup.scenarios import shipped_scenarios
    from mmr_control.scenario import Scenario

    return Scenario.load(shipped_scenarios()['ch4_sim'], **kw)


def test_the_scenario_selects_the_wrench_source_and_the_observer():
    from mmr_control.scenario import Scenario, ScenarioError

    sc = _ch4()
    assert sc.wrench_source == 'measured'  # the sim measures the grasp wrench
    assert sc.observer == {'bandwidth': 50.0, 'model': 'nominal'}
    obs = _ch4(wrench_source='observer')
    assert obs.wrench_source == 'observer'
    # mmr run writes the effective scenario (DIR/scenario.yaml); it reads back the same choice.
    back = Scenario.from_dict(obs.to_dict())
    assert (back.wrench_source, back.observer) == ('observer', obs.observer)
    d = sc.to_dict()
    for bad, message in (
        ({'wrench_source': 'sensor'}, "wrench_source: 'sensor' is not one of"),
        ({'observer': {'bandwidth': -1.0}}, 'observer.bandwidth: must be a positive number'),
        ({'observer': {'model': 'adapted'}}, "observer.model: 'adapted' is not one of"),
        ({'observer': {'gain': 3}}, "observer: unknown key(s) ['gain']"),
    ):
        with pytest.raises(ScenarioError, match=re.escape(message)):
            Scenario.from_dict(d | bad)


def test_the_truth_model_applies_the_sims_mass_and_inertia_scales():
    from mmr_control.force_observer import observer_for, observer_model

    sc = _ch4()
    truth = sc.world['truth']  # links and object 1.3× heavier than the URDF (30 % mismatch)
    nominal = observer_model(sc.params)
    true = observer_model(sc.params, 'truth', truth, 'mmr1')
    for link in ('link_1', 'link_2', 'link_3', 'link_4', 'base_link'):
        a, b = nominal.body_inertia(link), true.body_inertia(link)
        s = truth['mass_scale'].get(link, 1.0)
        assert b.mass == pytest.approx(s * a.mass)
        np.testing.assert_allclose(b.lever, a.lever)
        np.testing.assert_allclose(b.inertia, truth['inertia_scale'].get(link, 1.0) * a.inertia)
    # <robot>/<link> wins over <link>.
    only = observer_model(sc.params, 'truth', {'mass_scale': {'link_2': 2.0, 'mmr1/link_2': 3.0}})
    assert only.body_inertia('link_2').mass == pytest.approx(
        2.0 * nominal.body_inertia('link_2').mass
    )
    own = observer_model(sc.params, 'truth', {'mass_scale': {'mmr1/link_2': 3.0}}, 'mmr1')
    assert own.body_inertia('link_2').mass == pytest.approx(
        3.0 * nominal.body_inertia('link_2').mass
    )
    assert observer_for(sc, 'mmr2').bandwidth == 50.0
