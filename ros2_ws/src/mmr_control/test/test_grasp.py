# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Object and grasp maths (4.1)-(4.8), (5.8)/(7.10) for N = 2, 3, 4 random grasps."""

import numpy as np
import pinocchio as pin
import pytest

from mmr_control.grasp import Grasp, object_regressor, object_wrench
from mmr_control.rigid_body import RigidBodyParams, gravity_in_body

TOL = 1e-9


def _placements(rng, N):
    out = []
    for _ in range(N):
        q = rng.normal(size=4)
        R = pin.Quaternion(*(q / np.linalg.norm(q))).toRotationMatrix()
        out.append((R, rng.normal(scale=0.5, size=3)))
    return out


@pytest.mark.parametrize('N', [2, 3, 4])
@pytest.mark.parametrize('sharing', ['equal', 'min_norm', 'weights'])
def test_grasp_identities(N, sharing):
    rng = np.random.default_rng(100 + N)
    pl = _placements(rng, N)
    g = Grasp(pl, rng.uniform(0.5, 2.0, size=N) if sharing == 'weights' else sharing)
    I6 = np.eye(6)
    # (4.6)
    np.testing.assert_allclose(g.Gamma @ g.Phi_m, I6, atol=TOL)
    np.testing.assert_allclose(g.Gamma @ g.Phi_f, np.zeros((6, 6 * (N - 1))), atol=TOL)
    # (4.7): [Γ; Ω] is the inverse of [Φ_m Φ_f]
    Phi = np.hstack([g.Phi_m, g.Phi_f])
    np.testing.assert_allclose(np.vstack([g.Gamma, g.Omega]) @ Phi, np.eye(6 * N), atol=TOL)
    # (4.1): contact twists against pinocchio, V_ic = ^oM_Tic.actInv(^oV)
    V_o = rng.normal(size=6)
    V_c = g.contact_twists(V_o)
    for i, (R, p) in enumerate(pl):
        np.testing.assert_allclose(
            V_c[6 * i : 6 * i + 6], pin.SE3(R, p).actInv(pin.Motion(V_o)).vector, atol=TOL
        )
    # (4.5) then (4.4) and (4.8) give back ^oF* and F_int
    F_o = rng.normal(size=6)
    F_int = rng.normal(size=6 * (N - 1))
    F_c = g.distribute(F_o, F_int)
    np.testing.assert_allclose(g.net_wrench(F_c), F_o, atol=TOL)
    np.testing.assert_allclose(g.internal_force(F_c), F_int, atol=TOL)
    # truth for (4.4): the sum of the contact wrenches moved to {o} by pinocchio
    total = sum(
        pin.SE3(R, p).act(pin.Force(F_c[6 * i : 6 * i + 6])).vector for i, (R, p) in enumerate(pl)
    )
    np.testing.assert_allclose(total, F_o, atol=TOL)
    # internal forces exert no net wrench and do no work on any object motion
    F_i = g.distribute(np.zeros(6), F_int)
    np.testing.assert_allclose(g.net_wrench(F_i), np.zeros(6), atol=TOL)
    np.testing.assert_allclose(V_c @ F_i, 0.0, atol=TOL)
    # (5.8)/(7.10): ρᵀ is the projector on null(J_oᵀ), (7.11)
    np.testing.assert_allclose(g.J_o.T @ g.rho_T, np.zeros((6, 6 * N)), atol=TOL)
    np.testing.assert_allclose(g.rho_T @ g.rho_T, g.rho_T, atol=TOL)
    lam = g.lambda_from_internal_force(F_int)
    np.testing.assert_allclose(g.internal_wrenches(lam), lam, atol=TOL)
    np.testing.assert_allclose(g.internal_force_from_lambda(lam), F_int, atol=TOL)
    lam_any = rng.normal(size=6 * N)
    lam_back = g.lambda_from_internal_force(g.internal_force_from_lambda(lam_any))
    np.testing.assert_allclose(
        g.internal_wrenches(lam_back), g.internal_wrenches(lam_any), atol=TOL
    )
    if sharing == 'min_norm':
        # (4.5) then coincides with (7.9): motion part = (J_oᵀ)⁺ ^oF*, internal part ⟂ it
        np.testing.assert_allclose(g.U_Tco @ g.Phi_m, g.J_o_T_pinv, atol=TOL)


def test_two_robot_squeeze_equal_sharing():
    # N = 2, equal sharing: F_int = F̄_1 - F̄_2 (contact wrenches moved to {o})
    rng = np.random.default_rng(2)
    pl = _placements(rng, 2)
    g = Grasp(pl)
    F_c = rng.normal(size=12)
    Fb = [
        pin.SE3(R, p).act(pin.Force(F_c[6 * i : 6 * i + 6])).vector for i, (R, p) in enumerate(pl)
    ]
    np.testing.assert_allclose(g.internal_force(F_c), Fb[0] - Fb[1], atol=TOL)


def test_object_regressor_matches_pinocchio():
    rng = np.random.default_rng(8)
    A = rng.normal(size=(3, 3))
    I = pin.Inertia(1.5, rng.normal(scale=0.1, size=3), A @ A.T + 0.1 * np.eye(3))
    obj = RigidBodyParams.from_pinocchio_inertia(I, 'object')
    V, dV = rng.normal(size=(2, 6))
    q = rng.normal(size=4)
    R = pin.Quaternion(*(q / np.linalg.norm(q))).toRotationMatrix()
    g_o = gravity_in_body(R)
    a = pin.Motion(dV + np.concatenate([g_o, np.zeros(3)]))
    # truth: Newton-Euler of pinocchio's spatial inertia with gravity in {o}
    expected = (I * a + pin.Motion(V).cross(I * pin.Motion(V))).vector
    np.testing.assert_allclose(object_regressor(V, V, dV, g_o) @ obj.theta(), expected, atol=TOL)
    np.testing.assert_allclose(object_wrench(obj, V, dV, g_o), expected, atol=TOL)


def test_bad_grasps():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match='N = 1'):
        Grasp(_placements(rng, 1))
    g = Grasp(_placements(rng, 3))
    with pytest.raises(ValueError, match=r'expected \(18,\) for N = 3'):
        g.internal_force(np.zeros(12))
    with pytest.raises(ValueError, match=r'F_int has shape \(6,\), expected \(12,\)'):
        g.distribute(np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match='load_sharing'):
        Grasp(_placements(rng, 2), 'bogus')
    with pytest.raises(ValueError, match='positive'):
        Grasp(_placements(rng, 2), [1.0, -1.0])
