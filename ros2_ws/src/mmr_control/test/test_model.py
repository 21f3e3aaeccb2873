# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""MMRModel against independent truth: PyBullet forward kinematics, finite differences, the
rolling/no-side-slip constraints evaluated by pinocchio's own frame velocities."""

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pybullet
import pytest

import mmr_description as d
from mmr_control.model import VDC_FRAMES, MMRModel

SETS = d.PARAMETER_SETS


@pytest.fixture(scope='module', params=SETS)
def mmr(request) -> tuple[str, MMRModel]:
    return request.param, MMRModel.from_parameter_set(request.param)


def random_q(m: MMRModel, rng: np.random.Generator) -> np.ndarray:
    base = np.array([rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-np.pi, np.pi)])
    return m.configuration(base, rng.uniform(-np.pi, np.pi, 6))


def test_forward_kinematics_matches_pybullet(mmr, tmp_path) -> None:
    """Every link frame pose from pinocchio equals PyBullet's URDF link frame, to 1e-6."""
    params, m = mmr
    rng = np.random.default_rng(1)
    cid = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(
            str(d.urdf_file('robot', params, tmp_path)),
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=cid,
        )
        index = {
            pybullet.getJointInfo(body, i, physicsClientId=cid)[12].decode(): i
            for i in range(pybullet.getNumJoints(body, physicsClientId=cid))
        }
        joint_index = {
            pybullet.getJointInfo(body, i, physicsClientId=cid)[1].decode(): i
            for i in range(pybullet.getNumJoints(body, physicsClientId=cid))
        }
        # PyBullet's base pose is that of the base's inertial (CoM) frame.
        info = pybullet.getDynamicsInfo(body, -1, physicsClientId=cid)
        bMi = pin.XYZQUATToSE3(np.concatenate([info[3], info[4]]))
        for _ in range(5):
            q = random_q(m, rng)
            base, qj = m.split_configuration(q)
            oMb = pin.SE3(pin.rpy.rpyToMatrix(0, 0, base[2]), np.array([base[0], base[1], 0.0]))
            xyzquat = pin.SE3ToXYZQUAT(oMb * bMi)
            pybullet.resetBasePositionAndOrientation(
                body, xyzquat[:3], xyzquat[3:], physicsClientId=cid
            )
            for name, angle in zip(d.ACTUATED_JOINTS, qj, strict=True):
                pybullet.resetJointState(body, joint_index[name], angle, physicsClientId=cid)
            for link in (*d.LINKS[1:], d.GRASP_FRAME):
                st = pybullet.getLinkState(
                    body, index[link], computeForwardKinematics=True, physicsClientId=cid
                )
                expected = pin.XYZQUATToSE3(np.concatenate([st[4], st[5]]))
                got = m.frame_placement(link, q)
                np.testing.assert_allclose(
                    got.homogeneous, expected.homogeneous, atol=1e-6, err_msg=link
                )
            np.testing.assert_allclose(
                m.frame_placement('v', q).homogeneous, oMb.homogeneous, atol=1e-12
            )
    finally:
        pybullet.disconnect(cid)


def test_body_inertias_match_pybullet(mmr, tmp_path) -> None:
    """Mass, CoM and principal inertia of every body agree with what PyBullet read."""
    params, m = mmr
    cid = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(
            str(d.urdf_file('robot', params, tmp_path)),
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=cid,
        )
        index = {
            pybullet.getJointInfo(body, i, physicsClientId=cid)[12].decode(): i
            for i in range(pybullet.getNumJoints(body, physicsClientId=cid))
        }
        index[d.BASE_LINK] = -1
        for name, inertia in m.body_inertias().items():
            info = pybullet.getDynamicsInfo(body, index[name], physicsClientId=cid)
            assert inertia.mass == pytest.approx(info[0])
            np.testing.assert_allclose(inertia.lever, info[3], atol=1e-12)
            # the URDFs use principal axes along the link frame (PyBullet's local orn = identity)
            np.testing.assert_allclose(np.diag(inertia.inertia), info[2], rtol=1e-9)
        assert m.body_inertia('B_2').mass == m.body_inertia('link_2').mass
    finally:
        pybullet.disconnect(cid)


@pytest.mark.parametrize('eta', ['wheels', 'unicycle'])
def test_velocity_map_no_side_slip_and_rolling(mmr, eta: str) -> None:
    """v = S(q) η gives zero lateral platform speed (3.3) and zero wheel contact-point speed."""
    _, m = mmr
    rng = np.random.default_rng(2)
    for _ in range(10):
        q = random_q(m, rng)
        e = rng.normal(size=6)
        v = m.velocity_map(q, eta) @ e
        pin.forwardKinematics(m.model, m.data, q, v)
        pin.updateFramePlacements(m.model, m.data)
        base, _ = m.split_configuration(q)
        vb = pin.getFrameVelocity(m.model, m.data, m.frame_id('v'), pin.LOCAL_WORLD_ALIGNED)
        qd_v = np.array([vb.linear[0], vb.linear[1], vb.angular[2]])
        np.testing.assert_allclose(m.constraint_matrix(base) @ qd_v, [0.0], atol=1e-12)  # (3.3)
        for w, r in zip(('wheel_right', 'wheel_left'), m.wheel_radii, strict=True):
            vw = pin.getFrameVelocity(m.model, m.data, m.frame_id(w), pin.LOCAL_WORLD_ALIGNED)
            contact = vw.linear + np.cross(vw.angular, [0.0, 0.0, -r])
            np.testing.assert_allclose(contact, np.zeros(3), atol=1e-12, err_msg=w)
        # arm rates pass through unchanged
        np.testing.assert_allclose(v[m.actuated_v_indices[2:]], e[2:], atol=0)
        # (2.6): world platform velocity = R(q) (v, ω)
        u = e[:2] if eta == 'unicycle' else m.wheel_rates_to_unicycle(e[:2])
        np.testing.assert_allclose(qd_v, m.null_space_basis(base) @ u, atol=1e-12)
        np.testing.assert_allclose(
            m.constraint_matrix(base) @ m.null_space_basis(base), np.zeros((1, 2)), atol=1e-15
        )  # (2.5)


def test_wheel_maps_are_3_2(mmr) -> None:
    """(3.2) with r and L/2 read from the URDF: q̇_R = (v + L/2 ω)/r, q̇_L = (v − L/2 ω)/r."""
    params, m = mmr
    p = d.parameters(params)['wheel']
    assert m.wheel_radius == pytest.approx(p['radius'])
    assert m.half_track == pytest.approx(p['half_track'])
    v, w = 0.7, -0.3
    r, b = p['radius'], p['half_track']
    np.testing.assert_allclose(
        m.unicycle_to_wheel_rates([v, w]), [(v + b * w) / r, (v - b * w) / r], rtol=1e-12
    )
    np.testing.assert_allclose(
        m.wheel_rates_to_unicycle(m.unicycle_to_wheel_rates([v, w])), [v, w], rtol=1e-12
    )


@pytest.mark.parametrize('eta', ['wheels', 'unicycle'])
def test_grasp_jacobian_is_derivative_of_grasp_pose(mmr, eta: str) -> None:
    """J(q) η equals the central finite difference of the grasp pose along q̇ = S(q) η."""
    _, m = mmr
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(5):
        q = random_q(m, rng)
        e = rng.normal(size=6)
        v = m.velocity_map(q, eta) @ e
        plus = m.frame_placement('grasp', pin.integrate(m.model, q, h * v))
        minus = m.frame_placement('grasp', pin.integrate(m.model, q, -h * v))
        fd = pin.log6(minus.actInv(plus)).vector / (2 * h)
        # body twist of the grasp frame, [v; ω] in {T_ie}; O(h^2) + rounding ~1e-9
        np.testing.assert_allclose(m.grasp_jacobian_eta(q, eta) @ e, fd, atol=1e-6)


def test_eta_layouts_consistent(mmr) -> None:
    _, m = mmr
    rng = np.random.default_rng(4)
    q = random_q(m, rng)
    qd = rng.normal(size=6)
    np.testing.assert_allclose(
        m.velocity_map(q, 'wheels') @ m.eta_from_joint_rates(qd, 'wheels'),
        m.velocity_map(q, 'unicycle') @ m.eta_from_joint_rates(qd, 'unicycle'),
        atol=1e-12,
    )
    assert set(m.frame_placements(q)) == set(VDC_FRAMES)


def test_configuration_round_trip(mmr) -> None:
    _, m = mmr
    rng = np.random.default_rng(5)
    base = np.array([1.0, -2.0, 2.5])
    qj = rng.uniform(-3.0, 3.0, 6)
    b2, qj2 = m.split_configuration(m.configuration(base, qj))
    np.testing.assert_allclose(b2, base, atol=1e-12)
    np.testing.assert_allclose(qj2, qj, atol=1e-12)


def test_solve_grasp_configuration_round_trip(mmr) -> None:
    """FK of a random reachable configuration, solved back from a perturbed guess."""
    _, m = mmr
    rng = np.random.default_rng(6)
    for k in range(6):
        base = np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-np.pi, np.pi)])
        q_arm = np.array(
            [
                rng.uniform(-2, 2),
                rng.uniform(-0.8, 0.8),
                rng.uniform(-1.5, -0.3),
                rng.uniform(-1, 1),
            ]
        )
        T = m.frame_placement('grasp', m.configuration(base, np.concatenate([[0, 0], q_arm])))
        guess = q_arm + rng.uniform(-0.1, 0.1, 4)
        heading = base[2] if k % 2 else None
        b, qa = m.solve_grasp_configuration(T, guess, heading=heading)
        got = m.frame_placement('grasp', m.configuration(b, np.concatenate([[0, 0], qa])))
        np.testing.assert_allclose(got.homogeneous, T.homogeneous, atol=1e-9)
        if heading is not None:
            assert b[2] == pytest.approx(heading)


def test_solve_grasp_configuration_unreachable(mmr) -> None:
    _, m = mmr
    T = pin.SE3(np.eye(3), np.array([0.0, 0.0, 50.0]))
    with pytest.raises(ValueError, match='unreachable: residual'):
        m.solve_grasp_configuration(T, [0.0, 0.5, -0.5, 0.0], max_iter=30)


def test_bad_inputs_name_the_culprit(mmr) -> None:
    _, m = mmr
    with pytest.raises(ValueError, match=r'shape \(11,\), expected \(12,\)'):
        m.frame_placement('grasp', np.zeros(11))
    with pytest.raises(ValueError, match="'hand'"):
        m.frame_placement('hand', pin.neutral(m.model))
    with pytest.raises(ValueError, match="'polar'"):
        m.velocity_map(pin.neutral(m.model), 'polar')
    with pytest.raises(ValueError, match=r'arm joint guess has shape \(3,\)'):
        m.solve_grasp_configuration(pin.SE3.Identity(), [0.0, 0.0, 0.0])


def _edited_urdf(edit) -> str:
    root = ET.fromstring(d.robot_urdf('thesis_sim'))
    edit(root)
    return ET.tostring(root, encoding='unicode')


def test_urdf_without_grasp_frame_raises() -> None:
    def drop_grasp(root):
        root.remove(next(e for e in root.iter('link') if e.get('name') == 'grasp'))
        root.remove(next(e for e in root.iter('joint') if e.get('name') == 'grasp_joint'))

    with pytest.raises(ValueError, match="grasp frame 'grasp'"):
        MMRModel(_edited_urdf(drop_grasp))


@pytest.mark.parametrize(
    ('moments', 'why'),
    [((1.0, 1.0, -0.5), 'not positive definite'), ((1.0, 1.0, 3.0), 'triangle inequality')],
)
def test_urdf_with_invalid_inertia_raises(moments, why) -> None:
    def bad_inertia(root):
        link = next(e for e in root.iter('link') if e.get('name') == 'link_3')
        el = link.find('inertial/inertia')
        for k, x in zip(('ixx', 'iyy', 'izz'), moments, strict=True):
            el.set(k, str(x))

    with pytest.raises(ValueError, match=f"link 'link_3'.*{why}"):
        MMRModel(_edited_urdf(bad_inertia))
