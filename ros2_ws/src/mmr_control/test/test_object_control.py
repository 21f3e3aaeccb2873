# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Object level of the coordinated VDC, thesis (4.15)-(4.20), against independent truth.

Truths used: pinocchio (``pin.Inertia`` Newton-Euler, ``SE3.act``/``actInv`` for wrench and
twist transport), central finite differences in time, the closed-form first-order filter
response, and the equal-sharing identity ``F_int,i = F̄_i - F̄_N`` (docs/vdc_core.md item 9).
"""

import numpy as np
import pinocchio as pin
import pytest

from mmr_control.grasp import Grasp
from mmr_control.object_control import (
    ObjectControlGains,
    ObjectController,
    internal_force_reference,
    nominal_object_params,
)
from mmr_control.rigid_body import GRAVITY, RigidBodyParams, regressor
from mmr_control.trajectory import PointToPoint

TOL = 1e-9
GAINS = ObjectControlGains(K_lambda=5.0, K_o=50.0, rho_o=0.7)  # Ch. 4.5 values


def _rotation(rng):
    q = rng.normal(size=4)
    return pin.Quaternion(*(q / np.linalg.norm(q))).toRotationMatrix()


def _placements(rng, N):
    return [pin.SE3(_rotation(rng), rng.normal(scale=0.5, size=3)) for _ in range(N)]


def _object(rng):
    """Random object, frame NOT at the CoM: (RigidBodyParams, the same body as pin.Inertia)."""
    m = rng.uniform(0.5, 3.0)
    c = rng.normal(scale=0.1, size=3)
    A = rng.normal(size=(3, 3))
    I_c = A @ A.T + 0.5 * np.eye(3)  # about the CoM, positive definite
    # Parallel axes (independent of the code under test): I_o = I_c + m(|c|² I - c cᵀ).
    I_o = I_c + m * (c @ c * np.eye(3) - np.outer(c, c))
    params = RigidBodyParams(
        'object', m, *(m * c), I_o[0, 0], I_o[0, 1], I_o[0, 2], I_o[1, 1], I_o[1, 2], I_o[2, 2]
    )
    return params, pin.Inertia(m, c, I_c)


def _trajectory():
    # Translation, yaw and a y sinusoid all moving: every derivative non-zero mid-motion.
    return PointToPoint([0.2, -0.1, 0.4, 0.3], [1.5, 0.4, 0.6, 1.2], 4.0, 0.2, 1.0)


def _body_twist(R, pdot, yaw_rate):
    """^oV = [Rᵀ ṗ; Rᵀ ω] with the world angular velocity ω = (0, 0, β̇) of a yaw trajectory."""
    return np.concatenate([R.T @ pdot, R.T @ np.array([0.0, 0.0, yaw_rate])])


def _exp3(w):
    return pin.exp3(np.asarray(w, dtype=float))


# --------------------------------------------------------------------------- (4.15)-(4.20)
@pytest.mark.parametrize('N', [2, 3, 4])
def test_on_trajectory_wrench_is_newton_euler(N):
    rng = np.random.default_rng(10 + N)
    placements = _placements(rng, N)
    params, inertia = _object(rng)
    F_int_d = rng.normal(size=6 * (N - 1))
    ctrl = ObjectController(placements, params, GAINS, F_int_d)
    traj = _trajectory()
    t = 1.3
    s = traj.sample(t)
    p, R = s.position, s.rotation
    V = _body_twist(R, s.dx[:3], s.dx[3])  # measured = desired twist
    refs = ctrl.step(s, p, R, V, None, 0.01)

    # (4.15): e_o = 0 and V_r = V_d on the trajectory.
    np.testing.assert_allclose(ctrl.e_o, np.zeros(6), atol=TOL)
    np.testing.assert_allclose(ctrl.V_r, V, atol=TOL)
    # (4.16) with K_f = 0: the contact twists are the object twist moved by pinocchio.
    for i, pl in enumerate(placements):
        Vc = pl.actInv(pin.Motion(V)).vector
        np.testing.assert_allclose(refs.twist_required[i], Vc, atol=TOL)
        np.testing.assert_allclose(refs.twist_desired[i], Vc, atol=TOL)
        # desired grasp pose = ^wT_o^d ^oT_ic, composed by pinocchio
        np.testing.assert_allclose(
            refs.pose_desired[i].homogeneous, (pin.SE3(R, p) * pl).homogeneous, atol=TOL
        )

    # (4.19) with θ̂_o = θ_o and s_o = 0: the Newton-Euler wrench of the true object.
    # Truth: the body acceleration is the central difference of the body twist in time (h²
    # error ≈ 1e-9 here); pinocchio gives f = I a_g + v ×* (I v), a_g = a + [Rᵀ 𝔤; 0].
    h = 1e-4
    sp, sm = traj.sample(t + h), traj.sample(t - h)
    a = (
        _body_twist(sp.rotation, sp.dx[:3], sp.dx[3])
        - _body_twist(sm.rotation, sm.dx[:3], sm.dx[3])
    ) / (2 * h)
    a_g = pin.Motion(a + np.concatenate([R.T @ GRAVITY, np.zeros(3)]))
    v = pin.Motion(V)
    F_ne = (inertia * a_g + v.cross(inertia * v)).vector
    np.testing.assert_allclose(ctrl.F_o_r, F_ne, rtol=1e-7, atol=1e-7)

    # (4.20): the contact wrenches sum back to ^oF*^r, (4.4) by Grasp and by pinocchio ...
    Fc = refs.wrench_required.reshape(-1)
    np.testing.assert_allclose(ctrl.grasp.net_wrench(Fc), F_ne, rtol=1e-7, atol=1e-7)
    total = sum(
        pl.act(pin.Force(refs.wrench_required[i])).vector for i, pl in enumerate(placements)
    )
    np.testing.assert_allclose(total, F_ne, rtol=1e-7, atol=1e-7)
    # ... and their internal force (4.8) is F_int^d. Truth for (4.8) with equal sharing:
    # F_int,i = F̄_i - F̄_N, F̄_i the contact wrench moved to {o} by pinocchio.
    Fbar = [pl.act(pin.Force(refs.wrench_required[i])).vector for i, pl in enumerate(placements)]
    F_int = np.concatenate([Fbar[i] - Fbar[-1] for i in range(N - 1)])
    np.testing.assert_allclose(F_int, F_int_d, atol=1e-8)
    np.testing.assert_allclose(ctrl.grasp.internal_force(Fc), F_int_d, atol=1e-8)


def test_nominal_object_params_match_the_object_urdf():
    from mmr_description import object_urdf

    for params in ('thesis_sim', 'mob_ets'):
        # Truth: pinocchio's inertia of the object URDF (its body frame {O}).
        model = pin.buildModelFromXML(object_urdf(params), pin.JointModelFreeFlyer())
        truth = model.inertias[1]
        got = nominal_object_params(params)
        np.testing.assert_allclose(got.mass, truth.mass, rtol=1e-12)
        np.testing.assert_allclose(got.com, truth.lever, atol=1e-12)
        np.testing.assert_allclose(got.inertia_com, truth.inertia, atol=1e-12)


# --------------------------------------------------------------------------- pose error
def test_pose_error_and_required_twist():
    rng = np.random.default_rng(21)
    N = 3
    placements = _placements(rng, N)
    params, _ = _object(rng)
    ctrl = ObjectController(placements, params, GAINS, np.zeros(6 * (N - 1)))
    s = _trajectory().sample(2.1)
    delta = np.array([0.01, -0.02, 0.015])  # world translation [m]
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = 0.05  # [rad]
    # Measured pose: the desired one displaced by -δ (world) and turned by -angle about axis
    # (in {O}), so that the error X_d - X is +δ and +angle about axis.
    p = s.position - delta
    R = s.rotation @ _exp3(-angle * axis)
    V = rng.normal(size=6)
    ctrl.step(s, p, R, V, None, 0.01)
    # Truth: e_o = [Rᵀ δ; axis·angle], both in {O} (module docstring convention).
    e = np.concatenate([R.T @ delta, angle * axis])
    np.testing.assert_allclose(ctrl.e_o, e, atol=1e-12)
    # (4.15): V_r - V_d = K_λ e_o, V_d = [Rᵀ ṗ_d; Rᵀ ω_d] in the measured frame.
    V_d = _body_twist(R, s.dx[:3], s.dx[3])
    np.testing.assert_allclose(ctrl.V_r - V_d, GAINS.K_lambda * e, atol=1e-12)
    np.testing.assert_allclose(ctrl.s_o, ctrl.V_r - V, atol=1e-12)


def _rigid_motion(p0, v0, a0, R0, w_b):
    """p(t) = p0 + v0 t + a0 t²/2, R(t) = R0 exp(t [w_b]×): (p, R, body twist) at t."""

    def at(t):
        p = p0 + v0 * t + 0.5 * a0 * t**2
        R = R0 @ _exp3(w_b * t)
        return p, R, np.concatenate([R.T @ (v0 + a0 * t), w_b])

    return at


def _fd_check(K_lambda, motion, t0, h=1e-5):
    rng = np.random.default_rng(33)
    placements = _placements(rng, 3)
    params, _ = _object(rng)
    gains = ObjectControlGains(K_lambda=K_lambda, K_o=50.0, rho_o=0.7)
    ctrl = ObjectController(placements, params, gains, np.zeros(12))
    traj = _trajectory()

    def refs(tau):
        p, R, V = motion(tau)
        return ctrl.step(traj.sample(t0 + tau), p, R, V, None, 0.01)

    # Truth: central difference in time of twist_required (and of twist_desired).
    rp, rm, r0 = refs(h), refs(-h), refs(0.0)
    fd = (rp.twist_required - rm.twist_required) / (2 * h)
    np.testing.assert_allclose(r0.twist_required_dot, fd, atol=1e-6)
    fd_d = (rp.twist_desired - rm.twist_desired) / (2 * h)
    np.testing.assert_allclose(r0.twist_desired_dot, fd_d, atol=1e-6)
    return ctrl


def test_twist_dot_is_the_derivative_with_K_lambda_zero_general_rotation():
    # V_r = V_d: d/dt [Rᵀ ṗ_d; Rᵀ ω_d] along a measured 3-D rotation (not about z).
    rng = np.random.default_rng(5)
    motion = _rigid_motion(
        rng.normal(size=3),
        rng.normal(size=3),
        rng.normal(size=3),
        _rotation(rng),
        rng.normal(size=3),
    )
    _fd_check(0.0, motion, 1.3)


def test_twist_dot_is_the_derivative_with_pose_error_planar():
    # K_λ > 0, measured pose off the desired one, measured yaw-only rotation (the thesis's
    # planar motions). Rotations about one axis commute, so log(Rᵀ R_d) is exact and linear.
    rng = np.random.default_rng(6)
    motion = _rigid_motion(
        np.array([0.6, 0.3, 0.45]),
        rng.normal(size=3),
        rng.normal(size=3),
        _exp3([0.0, 0.0, 0.2]),
        np.array([0.0, 0.0, 0.7]),
    )
    ctrl = _fd_check(5.0, motion, 1.3)
    assert np.linalg.norm(ctrl.e_o) > 0.1  # the error term is exercised


def test_twist_dot_is_the_derivative_with_small_3d_orientation_error():
    s0 = _trajectory().sample(1.3)
    axis = np.array([1.0, 0.5, 0.2]) / np.linalg.norm([1.0, 0.5, 0.2])
    motion = _rigid_motion(
        s0.position,
        s0.dx[:3],
        s0.ddx[:3],
        s0.rotation @ _exp3(0.05 * axis),  # 0.05 rad off the desired orientation
        np.array([0.3, -0.2, s0.dx[3]]),  # |w - w_d| ≈ 0.36 rad/s
    )
    _fd_check(5.0, motion, 1.3)


# --------------------------------------------------------------------------- adaptation (4.19)
def test_adaptation_step_and_control_law():
    rng = np.random.default_rng(41)
    N = 2
    placements = _placements(rng, N)
    params, _ = _object(rng)
    ctrl = ObjectController(placements, params, GAINS, np.zeros(6))
    s = _trajectory().sample(0.9)
    p = s.position + rng.normal(scale=0.02, size=3)
    R = s.rotation @ _exp3(rng.normal(scale=0.05, size=3))
    V = rng.normal(size=6)  # off the trajectory: s_o ≠ 0
    dt = 0.01
    theta0 = ctrl.theta_hat.copy()
    np.testing.assert_allclose(theta0, params.theta(), atol=0)
    refs = ctrl.step(s, p, R, V, None, dt)
    # V_r and dV_r read back from what the controller sends: (4.16) with K_f = 0 is V_c = J_o V,
    # J_o (6N, 6) of full column rank (J_o built here by pinocchio, actInv of unit twists).
    J_o = np.vstack([pl.toActionMatrixInverse() for pl in placements])
    V_r = np.linalg.lstsq(J_o, refs.twist_required.reshape(-1), rcond=None)[0]
    dV_r = np.linalg.lstsq(J_o, refs.twist_required_dot.reshape(-1), rcond=None)[0]
    np.testing.assert_allclose(V_r, ctrl.V_r, atol=1e-12)
    s_o = V_r - V
    Y = regressor(V, V_r, dV_r, R.T @ GRAVITY)  # Y_o of Appendix I, independently
    # (4.19) F*^r = Y θ̂ + K_o s_o with the θ̂ before the step, then θ̂ += dt ρ_o Yᵀ s_o.
    np.testing.assert_allclose(ctrl.F_o_r, Y @ theta0 + GAINS.K_o * s_o, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(
        ctrl.theta_hat - theta0, dt * GAINS.rho_o * (Y.T @ s_o), rtol=1e-10, atol=1e-12
    )
    assert np.linalg.norm(ctrl.theta_hat - theta0) > 1e-4  # the law did move θ̂


def test_no_adaptation_with_zero_rho():
    rng = np.random.default_rng(42)
    params, _ = _object(rng)
    gains = ObjectControlGains(K_lambda=5.0, K_o=50.0, rho_o=0.0)
    ctrl = ObjectController(_placements(rng, 3), params, gains, np.zeros(12))
    traj = _trajectory()
    for k in range(5):
        s = traj.sample(0.5 + 0.01 * k)
        ctrl.step(s, s.position + 0.01, s.rotation, rng.normal(size=6), None, 0.01)
    np.testing.assert_array_equal(ctrl.theta_hat, params.theta())
    np.testing.assert_array_equal(ctrl.theta_nominal, params.theta())


def test_for_law_computed_torque_has_no_feedback_nor_adaptation():
    g = ObjectControlGains.for_law('computed_torque', {'K_lambda': 5, 'K_o': 50, 'rho_o': 0.7})
    assert (g.K_lambda, g.K_o, g.rho_o, g.K_f) == (0.0, 0.0, 0.0, 0.0)
    g = ObjectControlGains.for_law('vdc', {'K_lambda': 5, 'K_o': 50, 'rho_o': 0.7, 'K_f': 2})
    assert (g.K_lambda, g.K_o, g.rho_o, g.K_f) == (5.0, 50.0, 0.7, 2.0)


# --------------------------------------------------------------------------- filters (4.17)
def _equal_sharing_internal_force(placements, Fc):
    """(4.8) with equal sharing: F_int,i = F̄_i - F̄_N, F̄_i moved to {o} by pinocchio."""
    Fbar = [pl.act(pin.Force(Fc[i])).vector for i, pl in enumerate(placements)]
    return np.concatenate([Fbar[i] - Fbar[-1] for i in range(len(placements) - 1)])


def test_internal_force_filters_first_order_response():
    rng = np.random.default_rng(51)
    N = 3
    placements = _placements(rng, N)
    params, _ = _object(rng)
    gains = ObjectControlGains(K_lambda=5.0, K_o=50.0, rho_o=0.7, K_f=0.5, lambda_f=20.0)
    F_int_d = rng.normal(size=6 * (N - 1))
    ctrl = ObjectController(placements, params, gains, F_int_d)
    s = _trajectory().sample(1.0)
    V = _body_twist(s.rotation, s.dx[:3], s.dx[3])
    dt = 0.004
    Fc0 = rng.normal(size=(N, 6))
    Fc = rng.normal(size=(N, 6))
    # First measurement: the measured filter starts there.
    ctrl.step(s, s.position, s.rotation, V, Fc0, dt)
    F0 = _equal_sharing_internal_force(placements, Fc0)
    np.testing.assert_allclose(ctrl.F_int_filt, F0, atol=1e-10)
    # The desired filter starts at F_int^d; move it to check its response too.
    Fd0 = rng.normal(size=6 * (N - 1))
    ctrl.F_int_d_filt[:] = Fd0
    n = 7
    for _ in range(n):
        ctrl.step(s, s.position, s.rotation, V, Fc, dt)
    # Truth: explicit-Euler solution of (4.17) for a constant input,
    # F̃_n = F + (F̃_0 - F)(1 - λ_f dt)^n.
    F = _equal_sharing_internal_force(placements, Fc)
    decay = (1.0 - gains.lambda_f * dt) ** n
    np.testing.assert_allclose(ctrl.F_int, F, atol=1e-10)
    np.testing.assert_allclose(ctrl.F_int_filt, F + (F0 - F) * decay, atol=1e-10)
    np.testing.assert_allclose(ctrl.F_int_d_filt, F_int_d + (Fd0 - F_int_d) * decay, atol=1e-10)
    # No measurement: the measured filter holds.
    held = ctrl.F_int_filt.copy()
    refs = ctrl.step(s, s.position, s.rotation, V, None, dt)
    np.testing.assert_array_equal(ctrl.F_int_filt, held)
    # (4.16): V_c^r = ^oU_Tc^T (Γ^T V^r + Ω^T K_f (F̃^d - F̃)); here V^r = V (on the trajectory).
    # Ω^T of equal sharing, independently: Ω F̄ = F̄_i - F̄_N, so (Ω^T x)_i = x_i (i < N),
    # (Ω^T x)_N = -Σ x_i.
    err = ctrl.F_int_d_filt - ctrl.F_int_filt
    xs = err.reshape(N - 1, 6)
    Om_t = list(xs) + [-xs.sum(axis=0)]
    for i, pl in enumerate(placements):
        expected = pl.actInv(pin.Motion(V + gains.K_f * Om_t[i])).vector
        np.testing.assert_allclose(refs.twist_required[i], expected, atol=1e-9)


def test_internal_force_loop_squeezes_inwards():
    # N = 2 facing each other (scenario layout): measured squeeze below the desired one must
    # drive both grasps towards the object along their approach axes (+x of each grasp frame).
    placements = [
        pin.SE3(_exp3([0, 0, np.pi / 2]), np.array([0.0, -0.5, 0.0])),
        pin.SE3(_exp3([0, 0, -np.pi / 2]), np.array([0.0, 0.5, 0.0])),
    ]
    g = Grasp([(pl.rotation, pl.translation) for pl in placements])
    F_int_d = internal_force_reference(g, [10.0, 0.0, 0.0])
    gains = ObjectControlGains(K_lambda=0.0, K_o=0.0, rho_o=0.0, K_f=0.01)
    ctrl = ObjectController(placements, nominal_object_params('thesis_sim'), gains, F_int_d)
    s = PointToPoint([0, 0, 1, 0], [0, 0, 1, 0], 1.0).sample(0.5)  # at rest
    squeeze = np.zeros((2, 6))
    squeeze[:, 0] = 2.0  # each robot pushes 2 N along its approach axis, less than 10 N
    refs = ctrl.step(s, s.position, s.rotation, np.zeros(6), squeeze, 0.01)
    v = refs.twist_required
    assert v[0, 0] > 0.0 and v[1, 0] > 0.0  # both approach
    np.testing.assert_allclose(v[:, 1:], 0.0, atol=1e-12)
    np.testing.assert_allclose(v[0, 0], v[1, 0], rtol=1e-12)  # symmetric


# --------------------------------------------------------------------------- F_int^d
def _facing_pair():
    # The shipped scenarios: robot 1 at (0, -0.5, 0) yaw +π/2, robot 2 at (0, 0.5, 0) yaw -π/2;
    # each grasp x axis points into the object.
    return [
        pin.SE3(_exp3([0, 0, np.pi / 2]), np.array([0.0, -0.5, 0.0])),
        pin.SE3(_exp3([0, 0, -np.pi / 2]), np.array([0.0, 0.5, 0.0])),
    ]


def _ring(N, radius=0.6, height=0.1):
    out = []
    for i in range(N):
        a = 2 * np.pi * i / N
        # grasp at angle a on the ring, x axis pointing to the centre
        out.append(
            pin.SE3(_exp3([0, 0, a + np.pi]), radius * np.array([np.cos(a), np.sin(a), 0.0]))
        )
        out[-1].translation[2] = height
    return out


@pytest.mark.parametrize('layout', ['pair', 'ring3', 'ring4'])
def test_internal_force_reference_squeezes(layout):
    placements = {'pair': _facing_pair(), 'ring3': _ring(3), 'ring4': _ring(4)}[layout]
    N = len(placements)
    g = Grasp([(pl.rotation, pl.translation) for pl in placements])
    lam = 7.5  # [N]
    F_int_d = internal_force_reference(g, [lam, 0.0, 0.0])
    assert F_int_d.shape == (6 * (N - 1),)
    Fc = g.distribute(np.zeros(6), F_int_d).reshape(N, 6)
    # Every robot pushes λ along its approach axis, nothing else (these sets already exert no
    # net wrench, so the projection ρ^T leaves them unchanged).
    expected = np.zeros((N, 6))
    expected[:, 0] = lam
    np.testing.assert_allclose(Fc, expected, atol=1e-9)
    # Truth for "no net wrench": the sum moved to {o} by pinocchio.
    total = sum(pl.act(pin.Force(Fc[i])).vector for i, pl in enumerate(placements))
    np.testing.assert_allclose(total, np.zeros(6), atol=1e-9)
    # Squeeze along the line joining the grasps (pair): robot 1 pushes towards robot 2.
    if layout == 'pair':
        f1 = placements[0].rotation @ Fc[0, :3]
        d12 = placements[1].translation - placements[0].translation
        np.testing.assert_allclose(f1, lam * d12 / np.linalg.norm(d12), atol=1e-9)


def test_internal_force_reference_pass_through_and_errors():
    rng = np.random.default_rng(61)
    for N in (2, 3, 4):
        g = Grasp([(pl.rotation, pl.translation) for pl in _placements(rng, N)])
        raw = rng.normal(size=6 * (N - 1))
        got = internal_force_reference(g, list(raw))
        np.testing.assert_array_equal(got, raw)
        np.testing.assert_array_equal(internal_force_reference(g, None), np.zeros(6 * (N - 1)))
        np.testing.assert_array_equal(internal_force_reference(g, []), np.zeros(6 * (N - 1)))
        for bad in (2, 4, 6 * (N - 1) + 1):
            with pytest.raises(ValueError, match='lambda_d'):
                internal_force_reference(g, np.ones(bad))


def test_bad_inputs():
    rng = np.random.default_rng(71)
    params, _ = _object(rng)
    with pytest.raises(ValueError, match='internal_force_desired'):
        ObjectController(_placements(rng, 3), params, GAINS, np.zeros(6))
    ctrl = ObjectController(_placements(rng, 2), params, GAINS, np.zeros(6))
    s = _trajectory().sample(0.0)
    with pytest.raises(ValueError, match='dt'):
        ctrl.step(s, s.position, s.rotation, np.zeros(6), None, 0.0)
