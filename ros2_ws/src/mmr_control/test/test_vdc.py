# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""VDC forward/backward passes against pinocchio (rnea, joint Jacobians, body velocities).

Truth everywhere is pinocchio on the same model: ``pin.rnea`` for fixed-base arms, and
``Sᵀ rnea(q, S η, S η̇)`` (the reduced dynamics of the nonholonomic MMR) for the platform tree.
"""

import numpy as np
import pinocchio as pin
import pytest

from mmr_control.vdc import MMRVDC, TreeJoint, VDCTree, wheel_map_from_geometry

TOL = 1e-8
G = pin.Motion(np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0]))


def _rot(rng):
    q = rng.normal(size=4)
    return pin.Quaternion(*(q / np.linalg.norm(q))).toRotationMatrix()


def _inertia(rng):
    A = rng.normal(size=(3, 3))
    return pin.Inertia(
        rng.uniform(0.2, 5.0), rng.normal(scale=0.3, size=3), A @ A.T + 0.05 * np.eye(3)
    )


def _revolute(rng, k):
    kinds = [
        pin.JointModelRX,
        pin.JointModelRY,
        pin.JointModelRZ,
        lambda: pin.JointModelRevoluteUnaligned(rng.normal(size=3) / 1.0),
        pin.JointModelRUBZ,
    ]
    jm = kinds[k % len(kinds)]()
    if isinstance(jm, pin.JointModelRevoluteUnaligned):
        a = rng.normal(size=3)
        jm = pin.JointModelRevoluteUnaligned(a / np.linalg.norm(a))
    return jm


def _add_arm(model, rng, parent, n, branched=False, prefix='j'):
    ids = [parent]
    for k in range(n):
        par = ids[rng.integers(0, len(ids))] if branched else ids[-1]
        jid = model.addJoint(
            par,
            _revolute(rng, k),
            pin.SE3(_rot(rng), rng.normal(scale=0.5, size=3)),
            f'{prefix}{k}',
        )
        model.appendBodyToJoint(jid, _inertia(rng), pin.SE3.Identity())
        ids.append(jid)
    return ids[1:]


def _q_of_angles(model, ids, angles):
    q = pin.neutral(model)
    for jid, a in zip(ids, angles, strict=True):
        j = model.joints[jid]
        if j.nq == 2:
            q[j.idx_q : j.idx_q + 2] = [np.cos(a), np.sin(a)]
        else:
            q[j.idx_q] = a
    return q


@pytest.mark.parametrize('branched', [False, True])
def test_fixed_base_tree_equals_rnea(branched):
    rng = np.random.default_rng(11 + branched)
    for _ in range(5):
        model = pin.Model()
        model.gravity = G
        ids = _add_arm(model, rng, 0, 5, branched)
        data = model.createData()
        tree = VDCTree.from_pinocchio(model)
        q, qd, qdd = rng.normal(size=(3, 5))
        tau = tree.evaluate(q, qd, qd, qdd, tree.true_theta())
        pq = _q_of_angles(model, ids, q)
        # truth: pinocchio's recursive Newton-Euler
        np.testing.assert_allclose(tau, pin.rnea(model, data, pq, qd, qdd), atol=TOL, rtol=0)
        # body twists and accelerations of the forward pass: pinocchio's LOCAL v and a
        pin.forwardKinematics(model, data, pq, qd, qdd)
        for k, jid in enumerate(ids):
            np.testing.assert_allclose(tree.V[k + 1], data.v[jid].vector, atol=1e-10)
            np.testing.assert_allclose(tree.dVr[k + 1], data.a[jid].vector, atol=1e-10)


def test_external_wrench_and_jacobian():
    rng = np.random.default_rng(5)
    model = pin.Model()
    model.gravity = G
    ids = _add_arm(model, rng, 0, 4)
    data = model.createData()
    tree = VDCTree.from_pinocchio(model)
    q, qd, qdd = rng.normal(size=(3, 4))
    pq = _q_of_angles(model, ids, q)
    F_tip = rng.normal(size=6)  # wrench the last body exerts on its environment, in its frame
    tau = tree.evaluate(q, qd, qd, qdd, tree.true_theta(), wrenches={4: F_tip})
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[ids[-1]] = pin.Force(-F_tip)  # pinocchio: force applied on the body
    np.testing.assert_allclose(tau, pin.rnea(model, data, pq, qd, qdd, fext), atol=TOL)
    # (2.29)-(2.31) against pinocchio's LOCAL joint Jacobians
    J = tree.jacobian(q)
    pin.computeJointJacobians(model, data, pq)
    np.testing.assert_allclose(J[:4], np.eye(4))
    for k, jid in enumerate(ids):
        np.testing.assert_allclose(
            J[4 + 6 * k : 10 + 6 * k], pin.getJointJacobian(model, data, jid, pin.LOCAL), atol=1e-12
        )


def test_required_velocity_propagation():
    # V_r = J(q) q̇_r, and dVr = d/dt [J(q(t)) q̇_r(t)] with q̇(t) the actual rates.
    rng = np.random.default_rng(9)
    model = pin.Model()
    _add_arm(model, rng, 0, 4, branched=True)
    tree = VDCTree.from_pinocchio(model)
    q, qd, qdr, qddr = rng.normal(size=(4, 4))
    tree.propagate(q, qd, qdr, qddr)
    np.testing.assert_allclose(tree.Vr[1:].ravel(), tree.jacobian(q)[4:] @ qdr, atol=1e-12)
    dVr = tree.dVr[1:].ravel().copy()
    h = 1e-6  # truth: central finite difference of the (pinocchio-checked) Jacobian
    fd = (
        tree.jacobian(q + h * qd)[4:] @ (qdr + h * qddr)
        - tree.jacobian(q - h * qd)[4:] @ (qdr - h * qddr)
    ) / (2 * h)
    np.testing.assert_allclose(dVr, fd, atol=1e-7)


def _programmatic_mmr(rng, m=4):
    model = pin.Model()
    model.gravity = G
    root = model.addJoint(0, pin.JointModelPlanar(), pin.SE3.Identity(), 'root_joint')
    model.appendBodyToJoint(root, _inertia(rng), pin.SE3.Identity())
    r, half = 0.3, 0.5
    wheels = []
    for name, y in (('wheel_right_joint', -half), ('wheel_left_joint', half)):
        jid = model.addJoint(
            root, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0.0, y, r])), name
        )
        model.appendBodyToJoint(jid, _inertia(rng), pin.SE3.Identity())
        wheels.append(jid)
    arm = _add_arm(model, rng, root, m, prefix='joint_')
    J_v = wheel_map_from_geometry(
        np.array([[0.0, -half, r], [0.0, half, r]]), np.array([[0, 1.0, 0], [0, 1.0, 0]]), [r, r]
    )
    return model, wheels, arm, J_v


def _S_matrix(model, J_v, joint_ids):
    """pinocchio v = S η, η = rates of joint_ids (wheels first)."""
    S = np.zeros((model.nv, len(joint_ids)))
    S[0:3, 0:2] = J_v[[0, 1, 5]]
    for k, jid in enumerate(joint_ids):
        S[model.joints[jid].idx_v, k] = 1.0
    return S


def test_programmatic_mmr_equals_reduced_rnea():
    rng = np.random.default_rng(31)
    for _ in range(3):
        model, wheels, arm, J_v = _programmatic_mmr(rng)
        data = model.createData()
        tree = VDCTree.from_pinocchio(model, root_joint=1)
        order = [model.names[j] for j in wheels + arm]
        grasp = (_rot(rng), rng.normal(size=3))
        mmr = MMRVDC(tree, J_v, order, order[-1], grasp)
        q, eta, deta = rng.normal(size=(3, 6))
        F_e = rng.normal(size=6)
        tau = mmr.evaluate(q, eta, eta, deta, mmr.true_theta(), grasp_wrench=F_e)
        S = _S_matrix(model, J_v, wheels + arm)
        pq = _q_of_angles(model, wheels + arm, q)
        pq[:4] = [rng.normal(), rng.normal(), np.cos(0.7), np.sin(0.7)]
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        U = pin.SE3(*grasp).toDualActionMatrix()
        fext[arm[-1]] = pin.Force(-U @ F_e)
        # truth: reduced dynamics Sᵀ(M q̈ + C q̇ + g - J_eᵀ F_e) with q̇ = S η, q̈ = S η̇ (Ṡ = 0)
        expected = S.T @ pin.rnea(model, data, pq, S @ eta, S @ deta, fext)
        np.testing.assert_allclose(tau, expected, atol=TOL, rtol=0)


@pytest.mark.parametrize('params', ['thesis_sim', 'mob_ets'])
def test_urdf_mmr_equals_reduced_rnea(params):
    from mmr_control.model import MMRModel

    mm = MMRModel.from_parameter_set(params)
    mmr = MMRVDC.from_model(mm)
    data = mm.model.createData()
    rng = np.random.default_rng(77)
    fid = mm.model.getFrameId('grasp')
    fr = mm.model.frames[fid]
    for _ in range(3):
        qj, eta, deta, F_e = rng.normal(size=(4, 6))
        pq = mm.configuration(rng.normal(size=3), qj)
        S = mm.velocity_map(pq, 'wheels')  # A's S(q) of (3.11)
        tau = mmr.evaluate(qj, eta, eta, deta, mmr.true_theta(), grasp_wrench=F_e)
        fext = [pin.Force.Zero() for _ in range(mm.model.njoints)]
        fext[fr.parentJoint] = pin.Force(-(fr.placement.toDualActionMatrix() @ F_e))
        # truth: Sᵀ rnea of A's pinocchio model (wheels' actuation enters through Sᵀ)
        expected = S.T @ pin.rnea(mm.model, data, pq, S @ eta, S @ deta, fext)
        np.testing.assert_allclose(tau, expected, atol=TOL, rtol=0)


def test_gains_and_actuators_add_as_in_2_41():
    rng = np.random.default_rng(3)
    model = pin.Model()
    model.gravity = G
    _add_arm(model, rng, 0, 3)
    tree = VDCTree.from_pinocchio(model)
    q, qd, qdr, qddr = rng.normal(size=(4, 3))
    th = tree.true_theta()
    base = tree.evaluate(q, qd, qdr, qddr, th).copy()
    K = np.zeros((4, 6))
    K[3] = rng.uniform(1, 2, size=6)  # gain on the last body only
    ta = rng.uniform(0, 1, size=(3, 4))
    Ka = rng.uniform(1, 2, size=3)
    tau = tree.evaluate(q, qd, qdr, qddr, th, K, ta, Ka)
    # truth: (2.35) adds K (V_r - V) to F* of body 3, reaching each ancestor joint k through
    # Z_kᵀ ^kU_3 (= column k of the Jacobian, transposed); (2.40) adds Y_a θ_a + K_a (q̇_r - q̇)
    J = tree.jacobian(q)[3 + 12 : 3 + 18]  # body 3 rows of Ξ
    extra = J.T @ (K[3] * (tree.Vr[3] - tree.V[3]))
    act = ta[:, 0] * qddr + ta[:, 1] * np.sign(qdr) + ta[:, 2] * qdr + ta[:, 3] + Ka * (qdr - qd)
    np.testing.assert_allclose(tau, base + extra + act, atol=1e-10)


def test_bad_input():
    rng = np.random.default_rng(1)
    model = pin.Model()
    _add_arm(model, rng, 0, 3)
    tree = VDCTree.from_pinocchio(model)
    with pytest.raises(ValueError, match=r'joint angles q has shape \(4,\), expected \(3,\)'):
        tree.evaluate(np.zeros(4), np.zeros(3), np.zeros(3), np.zeros(3), tree.true_theta())
    with pytest.raises(ValueError, match=r'theta has shape \(3, 13\), expected \(4, 13\)'):
        tree.evaluate(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros((3, 13)))
    pm = pin.Model()
    pm.addJoint(0, pin.JointModelPZ(), pin.SE3.Identity(), 'slider')
    with pytest.raises(ValueError, match="'slider'.*revolute"):
        VDCTree.from_pinocchio(pm)
    with pytest.raises(ValueError, match='2 joints but 1 bodies'):
        VDCTree([TreeJoint('a', -1, np.eye(3), np.zeros(3))] * 2, tree.bodies[:1])
    with pytest.raises(ValueError, match='inconsistent'):
        wheel_map_from_geometry(
            np.array([[0.0, -0.5, 0.3], [0.2, 0.5, 0.3]]), np.array([[0, 1.0, 0]] * 2), [0.3, 0.3]
        )
