# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The compiled VDC core (``mmr_control.vdc_fast``) against the numpy reference and pinocchio.

Truths: the reference :class:`~mmr_control.vdc.VDCTree` / :class:`~mmr_control.vdc.MMRVDC`
(itself tested against pinocchio in ``test_vdc.py``) on many random states, parameter estimates
θ̂ (inconsistent ones too), gains and grasp wrenches — every attribute the laws read after an
evaluation; and, independently, pinocchio on the same models: ``rnea`` (fixed base, external
force), ``Sᵀ rnea`` of the constrained mobile manipulator, LOCAL body velocities and
accelerations (``forwardKinematics``), joint placements (``liMi``).
"""

import numpy as np
import pinocchio as pin
import pytest

from mmr_control.laws import make_robot_controller
from mmr_control.laws.base import RobotReference, RobotState
from mmr_control.model import MMRModel
from mmr_control.vdc import MMRVDC, VDCTree
from mmr_control.vdc_fast import FastMMRVDC, FastVDCTree

TOL = 1e-10
G = pin.Motion(np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0]))
#: What the laws read after ``evaluate`` (laws/base.py, backstepping.py), plus the transforms.
ATTRIBUTES = ('V', 'Vr', 'dVr', 'g', 'Y', 'F_star', 'F', 'Ya', 'UT')


def _rot(rng):
    q = rng.normal(size=4)
    return pin.Quaternion(*(q / np.linalg.norm(q))).toRotationMatrix()


def _inertia(rng):
    A = rng.normal(size=(3, 3))
    return pin.Inertia(
        rng.uniform(0.2, 5.0), rng.normal(scale=0.3, size=3), A @ A.T + 0.05 * np.eye(3)
    )


def _arm(model, rng, parent, n, branched):
    """n revolute joints about random axes below ``parent`` (a chain, or a random tree)."""
    ids = [parent]
    for k in range(n):
        a = rng.normal(size=3)
        jm = [pin.JointModelRX(), pin.JointModelRY(), pin.JointModelRZ()][k % 3]
        if k % 4 == 3:
            jm = pin.JointModelRevoluteUnaligned(a / np.linalg.norm(a))
        par = ids[rng.integers(0, len(ids))] if branched else ids[-1]
        jid = model.addJoint(par, jm, pin.SE3(_rot(rng), rng.normal(scale=0.5, size=3)), f'j{k}')
        model.appendBodyToJoint(jid, _inertia(rng), pin.SE3.Identity())
        ids.append(jid)
    return ids[1:]


def _q_of_angles(model, ids, angles):
    q = pin.neutral(model)
    for jid, a in zip(ids, angles, strict=True):
        q[model.joints[jid].idx_q] = a
    return q


def _estimate(theta, rng):
    """A θ̂ off the truth in every entry (θ[4:7] no longer (m c)²/m: inconsistent)."""
    return theta * rng.uniform(0.5, 1.5, size=theta.shape) + 0.05 * rng.normal(size=theta.shape)


def _assert_same(fast, ref, what=''):
    for name in ATTRIBUTES:
        np.testing.assert_allclose(
            getattr(fast, name), getattr(ref, name), atol=TOL, rtol=0, err_msg=f'{what} {name}'
        )
    np.testing.assert_allclose(fast.twist_error, ref.Vr - ref.V, atol=TOL, rtol=0)


@pytest.mark.parametrize('params', ['thesis_sim', 'mob_ets'])
def test_mobile_manipulator_equals_the_reference(params):
    mm = MMRModel.from_parameter_set(params)
    ref, fast = MMRVDC.from_model(mm), FastMMRVDC.from_model(mm)
    assert fast.tree.names == ref.tree.names and fast.joint_order == ref.joint_order
    rng = np.random.default_rng(2026)
    n = fast.n
    for trial in range(60):
        q = rng.uniform(-np.pi, np.pi, n)
        qd, qd_r, qdd_r = rng.normal(scale=2.0, size=(3, n))
        theta = _estimate(ref.true_theta(), rng)
        # every combination of the optional terms, and θ̂ = θ with q̇_r = q̇ (the plant)
        opt = trial % 4
        K = rng.uniform(0.0, 50.0, size=(n + 1, 6)) if opt != 1 else None
        ta = rng.normal(size=(n, 4)) if opt != 2 else None
        Ka = rng.uniform(0.0, 20.0, size=n) if opt != 3 else None
        F_e = rng.normal(scale=20.0, size=6) if opt != 1 else None
        R0 = _rot(rng) if opt != 2 else None
        if trial == 0:
            theta, qd_r = ref.true_theta(), qd
        tau_ref = ref.evaluate(q, qd, qd_r, qdd_r, theta, K, ta, Ka, F_e, R0).copy()
        tau = fast.evaluate(q, qd, qd_r, qdd_r, theta, K, ta, Ka, F_e, R0)
        np.testing.assert_allclose(tau, tau_ref, atol=TOL, rtol=0)
        assert tau is fast.tau
        _assert_same(fast.tree, ref.tree, f'{params} trial {trial}')


@pytest.mark.parametrize('branched', [False, True])
def test_fixed_base_tree_equals_the_reference(branched):
    rng = np.random.default_rng(7 + branched)
    for _ in range(4):
        model = pin.Model()
        model.gravity = G
        _arm(model, rng, 0, 6, branched)
        ref = VDCTree.from_pinocchio(model)
        fast = FastVDCTree.from_pinocchio(model)
        assert fast.root_body is None
        for _ in range(10):
            q, qd, qd_r, qdd_r = rng.normal(size=(4, 6))
            theta = _estimate(ref.true_theta(), rng)
            K = rng.uniform(0.0, 30.0, size=(7, 6))
            ta, Ka = rng.normal(size=(6, 4)), rng.uniform(0.0, 5.0, size=6)
            wrenches = {int(rng.integers(1, 7)): rng.normal(size=6), 6: rng.normal(size=6)}
            args = (q, qd, qd_r, qdd_r, theta, K, ta, Ka, wrenches)
            tau_ref = ref.evaluate(*args).copy()
            np.testing.assert_allclose(fast.evaluate(*args), tau_ref, atol=TOL, rtol=0)
            _assert_same(fast, ref)


def test_floating_root_with_given_twists_equals_the_reference():
    # VDCTree with a root body and explicit V0, Vr0, dVr0, R0 (no wheel map).
    rng = np.random.default_rng(17)
    model = pin.Model()
    model.gravity = G
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), 'root')
    model.appendBodyToJoint(root, _inertia(rng), pin.SE3.Identity())
    _arm(model, rng, root, 5, branched=True)
    ref = VDCTree.from_pinocchio(model, root_joint=root)
    fast = FastVDCTree(ref)
    for _ in range(20):
        q, qd, qd_r, qdd_r = rng.normal(size=(4, 5))
        V0, Vr0, dVr0 = rng.normal(size=(3, 6))
        theta = _estimate(ref.true_theta(), rng)
        kw = dict(V0=V0, Vr0=Vr0, dVr0=dVr0, R0=_rot(rng), gravity=rng.normal(size=3))
        K = rng.uniform(0.0, 30.0, size=(6, 6))
        tau_ref = ref.evaluate(q, qd, qd_r, qdd_r, theta, K, **kw).copy()
        np.testing.assert_allclose(
            fast.evaluate(q, qd, qd_r, qdd_r, theta, K, **kw), tau_ref, atol=TOL, rtol=0
        )
        _assert_same(fast, ref)


def test_backward_alone_equals_the_reference_and_keeps_tau():
    # backstepping's body_wrench_torques: F of given body wrenches at the last transforms.
    mm = MMRModel.from_parameter_set('thesis_sim')
    ref, fast = MMRVDC.from_model(mm), FastMMRVDC.from_model(mm)
    rng = np.random.default_rng(4)
    q, qd, qd_r, qdd_r = rng.normal(size=(4, 6))
    theta = ref.true_theta()
    ref.evaluate(q, qd, qd_r, qdd_r, theta)
    tau = fast.evaluate(q, qd, qd_r, qdd_r, theta).copy()
    W = rng.normal(size=(7, 6))
    extra = {3: rng.normal(size=6)}
    ref.tree.F_star[:] = W
    fast.tree.F_star[:] = W
    np.testing.assert_allclose(fast.tree.backward(extra), ref.tree.backward(extra), atol=TOL)
    np.testing.assert_allclose(fast.tree.F_star, W, atol=0)  # as the reference: F* unchanged
    np.testing.assert_allclose(fast.tau, tau, atol=0)


def test_fixed_base_torques_and_kinematics_equal_pinocchio():
    """Independent of the reference: θ = θ_true, q̇_r = q̇, no gains → pin.rnea with f_ext;
    V, V̇_r are pinocchio's LOCAL v and a, ^pU_k^T its liMi⁻¹ as a motion transform."""
    rng = np.random.default_rng(23)
    for branched in (False, True):
        model = pin.Model()
        model.gravity = G
        ids = _arm(model, rng, 0, 6, branched)
        data = model.createData()
        fast = FastVDCTree.from_pinocchio(model)
        q, qd, qdd = rng.normal(size=(3, 6))
        F_tip = rng.normal(size=6)  # wrench body 6 exerts on its environment, in its frame
        tau = fast.evaluate(q, qd, qd, qdd, fast.true_theta(), wrenches={6: F_tip})
        pq = _q_of_angles(model, ids, q)
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        fext[ids[-1]] = pin.Force(-F_tip)
        np.testing.assert_allclose(tau, pin.rnea(model, data, pq, qd, qdd, fext), atol=1e-8)
        pin.forwardKinematics(model, data, pq, qd, qdd)
        for k, jid in enumerate(ids):
            np.testing.assert_allclose(fast.V[k + 1], data.v[jid].vector, atol=1e-10)
            np.testing.assert_allclose(fast.dVr[k + 1], data.a[jid].vector, atol=1e-10)
            U = data.liMi[jid].inverse().toActionMatrix()
            np.testing.assert_allclose(fast.UT[k], U, atol=1e-12)


@pytest.mark.parametrize('params', ['thesis_sim', 'mob_ets'])
def test_mobile_manipulator_equals_reduced_rnea(params):
    """τ = Sᵀ rnea(q, S η, S η̇, f_ext) with the true parameters (A's nonholonomic model)."""
    mm = MMRModel.from_parameter_set(params)
    fast = FastMMRVDC.from_model(mm)
    data = mm.model.createData()
    fr = mm.model.frames[mm.model.getFrameId('grasp')]
    rng = np.random.default_rng(78)
    for _ in range(5):
        qj, eta, deta, F_e = rng.normal(size=(4, 6))
        base = rng.normal(size=3)
        pq = mm.configuration(base, qj)
        S = mm.velocity_map(pq, 'wheels')
        R0 = pin.rpy.rpyToMatrix(0.0, 0.0, base[2])
        tau = fast.evaluate(qj, eta, eta, deta, fast.true_theta(), grasp_wrench=F_e, R0=R0)
        fext = [pin.Force.Zero() for _ in range(mm.model.njoints)]
        fext[fr.parentJoint] = pin.Force(-(fr.placement.toDualActionMatrix() @ F_e))
        expected = S.T @ pin.rnea(mm.model, data, pq, S @ eta, S @ deta, fext)
        np.testing.assert_allclose(tau, expected, atol=1e-8, rtol=0)


def test_inputs_of_any_layout_and_the_reference_errors():
    mm = MMRModel.from_parameter_set('thesis_sim')
    ref, fast = MMRVDC.from_model(mm), FastMMRVDC.from_model(mm)
    rng = np.random.default_rng(5)
    q, qd, qd_r, qdd_r = rng.normal(size=(4, 6))
    theta = _estimate(ref.true_theta(), rng)
    R0 = np.asfortranarray(_rot(rng))  # pinocchio hands out column-major matrices
    expected = ref.evaluate(q, qd, qd_r, qdd_r, theta, 10.0, None, 2.0, np.ones(6), R0).copy()
    # lists, strided views, scalar gains (broadcast as the reference's arithmetic), ints
    big = np.zeros((6, 3))
    big[:, 1] = qd
    got = fast.evaluate(list(q), big[:, 1], qd_r, qdd_r, theta.tolist(), 10.0, None, 2, [1] * 6, R0)
    np.testing.assert_allclose(got, expected, atol=TOL, rtol=0)
    with pytest.raises(ValueError, match=r'joint angles q has shape \(5,\), expected \(6,\)'):
        fast.evaluate(np.zeros(5), qd, qd_r, qdd_r, theta)
    with pytest.raises(ValueError, match=r'required joint rates qd_r has shape \(\), expected'):
        fast.evaluate(q, qd, 1.0, qdd_r, theta)
    with pytest.raises(ValueError, match=r'theta has shape \(6, 13\), expected \(7, 13\)'):
        fast.evaluate(q, qd, qd_r, qdd_r, theta[1:])
    with pytest.raises(ValueError, match=r'grasp_wrench has shape \(3,\), expected \(6,\)'):
        fast.evaluate(q, qd, qd_r, qdd_r, theta, grasp_wrench=np.zeros(3))


@pytest.mark.parametrize('law', ['vdc', 'vdc_lyapunov', 'backstepping'])
def test_laws_on_the_fast_core_equal_the_laws_on_the_reference(law):
    """The laws build FastMMRVDC; with the reference core swapped in, 300 periods of torques,
    estimates and signals are the same (the adaptation would amplify any discrepancy)."""
    mm = MMRModel.from_parameter_set('thesis_sim')
    gains = {
        'vdc': {'K_B': 25.0, 'K_a': 15.0, 'rho_B': 0.8, 'rho_a': 0.8},
        'vdc_lyapunov': {'Gamma': 20.0, 'rho_theta': 0.5},
        'backstepping': {
            **{'K2_B': 20.0, 'K3_B': 0.5, 'K_a': 10.0, 'rho_B': 0.5, 'rho_a': 0.5},
            **{'K1_o': 2.0, 'K2_o': 1.0, 'K3_o': 1.0, 'rho_o': 0.1, 'boundary_layer': 0.01},
        },
    }[law]
    fast = make_robot_controller(law, mm, gains)
    slow = make_robot_controller(law, mm, gains)
    assert isinstance(fast.vdc, FastMMRVDC)
    slow.vdc = MMRVDC.from_model(mm)
    rng = np.random.default_rng(8)
    q = np.array([0.0, 0.0, 0.3, -0.6, 0.9, 0.2])
    pose = pin.SE3(pin.rpy.rpyToMatrix(0.1, 0.0, 0.3), np.array([0.5, 0.1, 0.6]))
    for k in range(300):
        t = 0.005 * k
        qd = 0.3 * np.sin(t * np.arange(1, 7)) + 0.01 * rng.normal(size=6)
        q = q + 0.005 * qd
        ref = RobotReference(
            0.05 * np.sin(t + np.arange(6)),
            0.05 * np.cos(t + np.arange(6)),
            np.array([1.0, -2.0, 3.0, 0.1, 0.2, -0.1]) * np.cos(t),
            np.zeros(6),
            np.zeros(6),
            pose,
        )
        state = RobotState(np.array([0.1, -0.2, 0.3]), q.copy(), qd)
        tau = fast.step(state, ref, 0.005).copy()
        np.testing.assert_allclose(tau, slow.step(state, ref, 0.005), atol=1e-9, rtol=0)
        np.testing.assert_allclose(fast.theta_hat(), slow.theta_hat(), atol=1e-12, rtol=0)
        np.testing.assert_allclose(fast.signals, slow.signals, atol=1e-12, rtol=0)
