# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Rigid-body regressor Y_B θ_B of Appendix I against pinocchio's spatial inertia."""

import numpy as np
import pinocchio as pin
import pytest

from mmr_control.rigid_body import (
    RigidBodyParams,
    gravity_in_body,
    regressor,
    theta_to_standard,
)

TOL = 1e-9


@pytest.fixture
def rng():
    return np.random.default_rng(4242)


def _random_inertia(rng):
    m = rng.uniform(0.1, 10.0)
    c = rng.normal(scale=0.5, size=3)
    A = rng.normal(size=(3, 3))
    Ic = A @ A.T + 0.05 * np.eye(3)
    return pin.Inertia(m, c, Ic)


def _random_rotation(rng):
    q = rng.normal(size=4)
    return pin.Quaternion(*(q / np.linalg.norm(q))).toRotationMatrix()


def test_regressor_is_newton_euler_of_pinocchio(rng):
    for _ in range(20):
        I = _random_inertia(rng)
        body = RigidBodyParams.from_pinocchio_inertia(I, 'link')
        V, dV = rng.normal(size=(2, 6))
        R = _random_rotation(rng)
        g = gravity_in_body(R)
        Y = regressor(V, V, dV, g)
        # truth: body-frame Newton-Euler with pinocchio's spatial inertia, gravity as the
        # acceleration of the inertial frame (RNEA's a_0 = -g): I (a + [R^T 𝔤; 0]) + v ×* I v
        a = pin.Motion(dV + np.concatenate([R.T @ np.array([0.0, 0.0, 9.81]), np.zeros(3)]))
        v = pin.Motion(V)
        expected = (I * a + v.cross(I * v)).vector
        np.testing.assert_allclose(Y @ body.theta(), expected, atol=TOL, rtol=0)


def test_required_form_is_M_dVr_plus_C_Vr_plus_G(rng):
    for _ in range(20):
        body = RigidBodyParams.from_pinocchio_inertia(_random_inertia(rng), 'link')
        V, Vr, dVr = rng.normal(size=(3, 6))
        g = gravity_in_body(_random_rotation(rng))
        lhs = regressor(V, Vr, dVr, g) @ body.theta()
        # truth: (2.34) with M_B (= pinocchio's Inertia.matrix()), C_B(w) and G_B of (2.32)
        M = body.to_pinocchio_inertia().matrix()
        rhs = M @ dVr + body.coriolis_matrix(V[3:]) @ Vr + body.gravity_wrench(g)
        np.testing.assert_allclose(lhs, rhs, atol=TOL, rtol=0)
        np.testing.assert_allclose(body.mass_matrix(), M, atol=1e-12)


def test_coriolis_is_skew_symmetric_and_consistent(rng):
    body = RigidBodyParams.from_pinocchio_inertia(_random_inertia(rng), 'link')
    V = rng.normal(size=6)
    C = body.coriolis_matrix(V[3:])
    # skew symmetry is what the virtual-stability proof (AII-8) needs
    np.testing.assert_allclose(C, -C.T, atol=1e-12)
    # C(w) V equals pinocchio's v ×* (I v)
    I = body.to_pinocchio_inertia()
    np.testing.assert_allclose(C @ V, pin.Motion(V).cross(I * pin.Motion(V)).vector, atol=1e-12)


def test_printed_AI7_AI12_would_be_wrong(rng):
    # Evaluate (AI-7) and (AI-12) as printed and show they break the Newton-Euler identity.
    body = RigidBodyParams.from_pinocchio_inertia(_random_inertia(rng), 'link')
    V, dV = rng.normal(size=(2, 6))
    Y = regressor(V, V, dV, np.zeros(3))
    w = V[3:]
    printed = Y.copy()
    printed[1, 2] = -w[0] * w[0] - w[2] * w[1]  # (AI-7) as printed
    printed[2, 3] = -w[0] * w[0] - w[2] * w[1]  # (AI-12) as printed
    I = body.to_pinocchio_inertia()
    truth = (I * pin.Motion(dV) + pin.Motion(V).cross(I * pin.Motion(V))).vector
    assert np.abs(printed @ body.theta() - truth).max() > 1e-6
    np.testing.assert_allclose(Y @ body.theta(), truth, atol=TOL)


def test_theta_layout_and_round_trips(rng):
    I = _random_inertia(rng)
    body = RigidBodyParams.from_pinocchio_inertia(I, 'link')
    th = body.theta()
    m, c, Ic = I.mass, I.lever, I.inertia
    # truth: (AI-43)-(AI-55) evaluated from pinocchio's mass, lever and inertia about the CoM
    np.testing.assert_allclose(th[:4], [m, m * c[0], m * c[1], m * c[2]], atol=1e-12)
    np.testing.assert_allclose(th[4:7], m * c**2, atol=1e-12)
    np.testing.assert_allclose(
        th[7:10],
        [m * c[0] * c[1] - Ic[0, 1], m * c[0] * c[2] - Ic[0, 2], m * c[1] * c[2] - Ic[1, 2]],
        atol=1e-12,
    )
    np.testing.assert_allclose(th[10:], np.diag(Ic), atol=1e-12)
    back = RigidBodyParams.from_theta(th, 'link')
    np.testing.assert_allclose(back.standard(), body.standard(), atol=1e-10)
    np.testing.assert_allclose(back.to_pinocchio_inertia().matrix(), I.matrix(), atol=1e-10)
    # standard parameters: pinocchio's dynamic parameters use the inertia about the origin too
    pi = I.toDynamicParameters()  # [m, mc, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] about the origin
    np.testing.assert_allclose(
        theta_to_standard(th), pi[[0, 1, 2, 3, 4, 5, 7, 6, 8, 9]], atol=1e-10
    )


def test_scaled(rng):
    body = RigidBodyParams.from_pinocchio_inertia(_random_inertia(rng), 'link')
    s = body.scaled(mass=1.3, inertia=0.7)
    np.testing.assert_allclose(s.mass, 1.3 * body.mass)
    np.testing.assert_allclose(s.com, body.com, atol=1e-12)
    np.testing.assert_allclose(s.inertia_com, 0.7 * body.inertia_com, atol=1e-12)
    assert body.scaled() == body or np.allclose(body.scaled().standard(), body.standard())


def test_bad_bodies():
    with pytest.raises(ValueError, match="'link_3'.*mass"):
        RigidBodyParams('link_3', -1.0, 0, 0, 0, 1, 0, 0, 1, 0, 1)
    with pytest.raises(ValueError, match="'link_2'.*positive definite"):
        RigidBodyParams('link_2', 1.0, 0, 0, 0, 1, 0, 0, -1, 0, 1)
    with pytest.raises(ValueError, match="'obj'.*inconsistent"):
        th = RigidBodyParams('obj', 1.0, 0.1, 0, 0, 1, 0, 0, 1, 0, 1).theta()
        th[4] += 0.5
        RigidBodyParams.from_theta(th, 'obj')
    with pytest.raises(ValueError, match="'obj'.*shape"):
        RigidBodyParams.from_theta(np.zeros(10), 'obj')


def test_batch_regressor_equals_reference(rng):
    from mmr_control.rigid_body import RegressorBatch, fill_regressors

    n = 7
    omega = rng.normal(size=(n, 3))
    Vr = rng.normal(size=(n, 6))
    acc = rng.normal(size=(n, 6))
    # truth: the entry-by-entry Appendix I formulas (themselves checked against pinocchio above)
    ref = fill_regressors(np.zeros((n, 6, 13)), omega, Vr, acc)
    np.testing.assert_allclose(RegressorBatch(n)(omega, Vr, acc), ref, atol=1e-12)
