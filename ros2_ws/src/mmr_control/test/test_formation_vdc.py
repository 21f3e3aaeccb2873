# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Platform VDC (3.34)-(3.38) against the constrained pinocchio model of the MMR."""

import numpy as np
import pinocchio as pin
import pytest

from mmr_control.model import MMRModel
from mmr_control.platform_vdc import PlatformGains, PlatformVDC, composite_platform_params


@pytest.fixture(scope='module', params=['mob_ets', 'thesis_sim'])
def mmr(request):
    return MMRModel.from_parameter_set(request.param)


def _rz(phi):
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_torques_equal_the_constrained_rnea_with_true_parameters(mmr):
    # With the true theta, zero gains and qd_r = qd, (3.35)-(3.38) is the inverse dynamics of
    # the platform + wheels (+ held arm) under the no-slip constraint: S^T rnea(q, S eta, S eta').
    q_arm = np.array([0.3, 1.0, -2.0, 0.4])
    vdc = PlatformVDC.from_model(mmr, q_arm)
    rng = np.random.default_rng(7)
    for _ in range(10):
        phi = rng.uniform(-3, 3)
        qw, qd, qdd = rng.uniform(-3, 3, 2), rng.normal(size=2) * 3, rng.normal(size=2) * 5
        q = mmr.configuration([0.3, -0.2, phi], np.concatenate([qw, q_arm]))
        eta = np.concatenate([qd, np.zeros(4)])
        deta = np.concatenate([qdd, np.zeros(4)])
        S = mmr.velocity_map(q)
        ref = (S.T @ pin.rnea(mmr.model, mmr.data, q, S @ eta, S @ deta))[:2]
        tau = vdc.torques(qw, qd, qd, qdd, vdc.J_v @ qd, _rz(phi), 0.0, gains_on=False)
        np.testing.assert_allclose(tau, ref, rtol=1e-9, atol=1e-9)


def test_composite_platform_is_the_platform_plus_the_arm(mmr):
    q_arm = np.array([0.5, 0.8, -1.5, 0.0])
    body = composite_platform_params(mmr, q_arm)
    q = mmr.configuration([0.0, 0.0, 0.0], np.concatenate([np.zeros(2), q_arm]))
    pin.centerOfMass(mmr.model, mmr.data, q)
    wheels = sum(
        mmr.model.inertias[mmr.model.getJointId(n)].mass
        for n in ('wheel_right_joint', 'wheel_left_joint')
    )
    m_tot = mmr.data.mass[0]
    assert body.mass == pytest.approx(m_tot - wheels, rel=1e-12)
    # Total first moment: the wheels' CoMs lie on the axle at y = -b, +b (sum 0 in x, y).
    np.testing.assert_allclose(body.first_moment[:2], (m_tot * mmr.data.com[0])[:2], atol=1e-12)


def test_adaptation_moves_theta_along_Y_transpose_s():
    mmr = MMRModel.from_parameter_set('mob_ets')
    gains = PlatformGains(theta_bound=10.0, theta_floor=10.0)
    vdc = PlatformVDC.from_model(mmr, np.zeros(4), gains, theta_scale=0.8)
    th0 = vdc.theta_o.copy()
    qd_r, qdd_r = np.array([2.0, 1.0]), np.array([4.0, -3.0])
    V_o = np.zeros(6)
    from mmr_control.rigid_body import GRAVITY, regressor

    Y = regressor(V_o, vdc.J_v @ qd_r, vdc.J_v @ qdd_r, GRAVITY)
    vdc.torques(np.zeros(2), np.zeros(2), qd_r, qdd_r, V_o, np.eye(3), 0.01)
    np.testing.assert_allclose(vdc.theta_o - th0, 0.01 * 0.7 * Y.T @ (vdc.J_v @ qd_r))
    # The update raises the estimated required power along s (it reduces the Lyapunov term).
    assert (vdc.J_v @ qd_r) @ Y @ (vdc.theta_o - th0) > 0.0


def test_step_clamps_the_torque_and_integrates_the_reference():
    mmr = MMRModel.from_parameter_set('mob_ets')
    vdc = PlatformVDC.from_model(mmr, np.zeros(4), PlatformGains(tau_max=0.6, lambda_f=5.0))
    tau = vdc.step(
        np.array([20.0, -20.0]),
        np.zeros(2),
        np.zeros(2),
        np.zeros(2),
        np.zeros(6),
        np.eye(3),
        0.005,
    )
    assert np.all(np.abs(tau) <= 0.6) and np.abs(tau).max() == pytest.approx(0.6)
    np.testing.assert_allclose(vdc.q_d, [0.1, -0.1])  # q_d = q + qd_d dt
