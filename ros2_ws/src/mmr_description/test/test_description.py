# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Both parameter sets process, load in pinocchio and PyBullet, and carry valid inertias."""

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pybullet
import pytest

import mmr_description as d


@pytest.mark.parametrize('params', d.PARAMETER_SETS)
def test_robot_urdf_names_and_pinocchio(params: str) -> None:
    xml = d.robot_urdf(params)
    root = ET.fromstring(xml)
    links = {e.get('name') for e in root.iter('link')}
    joints = {e.get('name'): e.get('type') for e in root.iter('joint')}
    assert set(d.LINKS) | {d.GRASP_FRAME} == links
    for name in d.ACTUATED_JOINTS:
        assert joints[name] in ('continuous', 'revolute'), name
    model = pin.buildModelFromXML(xml, pin.JointModelPlanar())
    # planar root (nq 4, nv 3) + 2 continuous wheels (nq 2, nv 1) + 4 revolute arm joints
    assert (model.nq, model.nv) == (4 + 2 * 2 + 4, 3 + 6)
    assert model.existFrame(d.GRASP_FRAME)
    assert model.existFrame(d.BASE_LINK)


@pytest.mark.parametrize('params', d.PARAMETER_SETS)
def test_inertias_physically_valid(params: str) -> None:
    """Every inertial in both URDFs: m > 0, principal moments > 0 and triangle inequality."""
    for xml in (d.robot_urdf(params), d.object_urdf(params)):
        for link in ET.fromstring(xml).iter('link'):
            inertial = link.find('inertial')
            if link.get('name') == d.GRASP_FRAME:
                assert float(inertial.find('mass').get('value')) == 0.0  # massless frame
                continue
            m = float(inertial.find('mass').get('value'))
            a = {k: float(v) for k, v in inertial.find('inertia').attrib.items()}
            inertia = np.array(
                [
                    [a['ixx'], a['ixy'], a['ixz']],
                    [a['ixy'], a['iyy'], a['iyz']],
                    [a['ixz'], a['iyz'], a['izz']],
                ]
            )
            ev = np.linalg.eigvalsh(inertia)
            assert m > 0, link.get('name')
            assert ev.min() > 0, link.get('name')
            # triangle inequality of principal moments (a rigid body's mass distribution)
            assert 2 * ev.max() <= ev.sum() + 1e-12, link.get('name')


def test_thesis_sim_numbers_from_tables() -> None:
    """thesis_sim carries Tables 5.1/7.1: m_v 6 kg, I 19 kg m^2, links 1 kg, r 1 m, L 1,1,.5,.5."""
    model = pin.buildModelFromXML(d.robot_urdf('thesis_sim'), pin.JointModelPlanar())
    base = model.inertias[model.getJointId('root_joint')]
    assert base.mass == 6.0
    # yaw inertia about the CoM = 19 (Table 5.1): pinocchio's inertia is about the CoM
    assert base.inertia[2, 2] == pytest.approx(19.0)
    for j in d.ARM_JOINTS:
        assert model.inertias[model.getJointId(j)].mass == 1.0
    data = model.createData()
    q = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q)
    wheel = data.oMf[model.getFrameId('wheel_right')].translation
    assert wheel[2] == pytest.approx(1.0)  # axle height = r = 1 m on flat ground
    # home pose: arm straight ahead, so the grasp lies L2+L3+L4 = 2 m ahead of the shoulder
    g = data.oMf[model.getFrameId(d.GRASP_FRAME)].translation
    s = data.oMf[model.getFrameId('link_2')].translation
    np.testing.assert_allclose(g - s, [2.0, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize('params', d.PARAMETER_SETS)
def test_pybullet_loads_with_file_inertias(params: str, tmp_path) -> None:
    cid = pybullet.connect(pybullet.DIRECT)
    try:
        robot = pybullet.loadURDF(
            str(d.urdf_file('robot', params, tmp_path)),
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=cid,
        )
        obj = pybullet.loadURDF(
            str(d.urdf_file('object', params, tmp_path)),
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=cid,
        )
        names = [
            pybullet.getJointInfo(robot, i, physicsClientId=cid)[1].decode()
            for i in range(pybullet.getNumJoints(robot, physicsClientId=cid))
        ]
        assert names[:6] == list(d.ACTUATED_JOINTS)
        pars = d.parameters(params)
        base = pybullet.getDynamicsInfo(robot, -1, physicsClientId=cid)
        assert base[0] == pytest.approx(pars['platform']['mass'])
        np.testing.assert_allclose(base[2], pars['platform']['inertia'], rtol=1e-9)
        # the grasp frame is massless (no 1 kg PyBullet default)
        assert pybullet.getDynamicsInfo(robot, 6, physicsClientId=cid)[0] == 0.0
        o = pybullet.getDynamicsInfo(obj, -1, physicsClientId=cid)
        assert o[0] == pytest.approx(pars['object']['mass'])
        np.testing.assert_allclose(o[2], pars['object']['inertia'], rtol=1e-9)
    finally:
        pybullet.disconnect(cid)


def test_urdf_file_is_cached(tmp_path) -> None:
    a = d.urdf_file('robot', 'mob_ets', tmp_path)
    mtime = a.stat().st_mtime_ns
    b = d.urdf_file('robot', 'mob_ets', tmp_path)
    assert a == b and b.stat().st_mtime_ns == mtime
    assert a.read_text() == d.robot_urdf('mob_ets')


def test_prefix_prefixes_every_name() -> None:
    root = ET.fromstring(d.robot_urdf('mob_ets', prefix='mmr1/'))
    assert all(e.get('name').startswith('mmr1/') for e in root.iter('link'))
    assert all(e.get('name').startswith('mmr1/') for e in root.iter('joint'))


def test_unknown_names_raise() -> None:
    with pytest.raises(ValueError, match=r"'nope'.*thesis_sim, mob_ets"):
        d.robot_urdf('nope')
    with pytest.raises(ValueError, match=r"'nope'.*thesis_sim, mob_ets"):
        d.object_urdf('nope')
    with pytest.raises(ValueError, match=r"'arm'.*robot, object"):
        d.urdf_file('arm', 'thesis_sim')
