# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""SimWorld without ROS: static hold against pinocchio, grasp wrench convention, unicycle
platform, command validation, schema errors. Real PyBullet, real pinocchio, A's URDFs."""

import math

import numpy as np
import pinocchio as pin
import pytest

from mmr_control.rotations import quat_to_matrix
from mmr_description import ACTUATED_JOINTS, GRASP_FRAME, urdf_file
from mmr_sim.config import WorldConfig
from mmr_sim.layout import default_world
from mmr_sim.world import SimWorld

G = 9.81


def _pin_model(scale_mass: dict, scale_inertia: dict) -> pin.Model:
    """Independent pinocchio model of one robot (planar root) with the TRUE scaled inertias."""
    model = pin.buildModelFromUrdf(str(urdf_file('robot', 'thesis_sim')), pin.JointModelPlanar())
    # Every scaled link here hangs from the revolute joint of the same index (link_k <- joint_k),
    # and the grasp link is massless, so scaling the joint's body scales exactly that link.
    for link, f in scale_mass.items():
        jid = model.getJointId(link.replace('link_', 'joint_'))
        I = model.inertias[jid]
        fi = scale_inertia.get(link, 1.0)
        model.inertias[jid] = pin.Inertia(I.mass * f, I.lever, I.inertia * fi)
    return model


def _configuration(model: pin.Model, base_p, base_q, q_act) -> np.ndarray:
    """pinocchio q (planar root + joints) from the sim's measured base pose and joint angles."""
    phi = math.atan2(*(quat_to_matrix(base_q)[[1, 0], 0]))
    q = pin.neutral(model)
    q[:4] = [base_p[0], base_p[1], math.cos(phi), math.sin(phi)]
    for name, a in zip(ACTUATED_JOINTS, q_act, strict=True):
        j = model.joints[model.getJointId(name)]
        if j.nq == 2:  # continuous joint: (cos, sin)
            q[j.idx_q : j.idx_q + 2] = [math.cos(a), math.sin(a)]
        else:
            q[j.idx_q] = a
    return q


def test_static_hold_with_pinocchio_gravity_compensation():
    """Two robots hold the object still with g(q) + J^T F_share + light PD, on TRUE parameters.

    Truth: the link_2/link_3 masses are scaled in the sim AND in the independent pinocchio model;
    the object mass is scaled too (1.3 kg true vs 1 kg nominal). A constant torque
    tau_d = (2, 0, 0) N.m (world) disturbs the object. Expected (object statics): the grasp
    wrenches moved to the object origin sum to (0, 0, m_o g) and -tau_d.
    """
    m_scale = {'link_2': 1.2, 'link_3': 0.8}
    i_scale = {'link_2': 1.1}
    m_o = 1.3 * 1.0  # thesis_sim object mass 1 kg (Table 5.1) times the truth scale
    tau_d = np.array([2.0, 0.0, 0.0])
    d = default_world('thesis_sim', 2)
    d['truth'] = {'mass_scale': {**m_scale, 'object': 1.3}, 'inertia_scale': i_scale}
    d['disturbances'] = [
        {'target': 'object', 'start': 0.0, 'duration': 100.0, 'wrench': [0, 0, 0, *tau_d]}
    ]
    model = _pin_model(m_scale, i_scale)
    data = model.createData()
    fid = model.getFrameId(GRASP_FRAME)
    act_v = [model.joints[model.getJointId(n)].idx_v for n in ACTUATED_JOINTS]
    with SimWorld(WorldConfig.from_dict(d)) as w:
        s0 = w.state()
        q0 = [r.q.copy() for r in s0.robots]
        p_obj0 = s0.object_position.copy()
        # Each grasp takes half the weight and half the disturbance (symmetric grasps at +-y
        # about the object origin = its centre of gravity: the force moments cancel).
        F_share = np.concatenate([[0.0, 0.0, m_o * G / 2.0], -tau_d / 2.0])
        kp = np.array([50.0, 50.0, 50.0, 50.0, 50.0, 50.0])  # [N.m/rad]
        kd = np.array([10.0, 10.0, 10.0, 10.0, 10.0, 10.0])  # [N.m.s/rad]
        drift = 0.0
        for _ in range(400):  # 2 s at 5 ms
            s = w.state()
            for i, r in enumerate(s.robots):
                q = _configuration(model, r.base_position, r.base_orientation, r.q)
                g = pin.computeGeneralizedGravity(model, data, q)[act_v]
                J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
                tau = g + J[:, act_v].T @ F_share + kp * (q0[i] - r.q) - kd * r.dq
                assert w.set_command(i, ACTUATED_JOINTS, tau.tolist()) == 'ok'
            s = w.step()
            drift = max(drift, float(np.linalg.norm(s.object_position - p_obj0)))
        assert drift < 1e-3  # brief: object drift < 1 mm over 2 s
        f_sum, t_sum = np.zeros(3), np.zeros(3)
        for r in s.robots:
            R = quat_to_matrix(r.grasp_orientation)
            f_w, t_w = R @ r.ee_wrench[:3], R @ r.ee_wrench[3:]
            f_sum += f_w
            t_sum += t_w + np.cross(r.grasp_position - s.object_position, f_w)
        # Object statics: sum of contact forces = m_o g up, within 2 % (brief).
        np.testing.assert_allclose(f_sum, [0.0, 0.0, m_o * G], atol=0.02 * m_o * G)
        # Sum of contact moments about the CoG = -tau_d (sign and frame of the torque part).
        np.testing.assert_allclose(t_sum, -tau_d, atol=0.02 * np.linalg.norm(tau_d))
        assert s.grasp_error < 1e-3


def test_single_grasp_wrench_sign_and_frame():
    """One robot holds the object by one grasp; the object's statics give the wrench exactly.

    The object's CoG is offset from the grasp by r = p_O - p_g, so the EE must exert f = m_o g
    up and the torque -r x (m_o (0, 0, -g)) about the grasp origin (expressed in {T_ic}).
    Truth here is statics, independent of PyBullet's constraint conventions.
    """
    d = default_world('thesis_sim', 1)
    model = _pin_model({}, {})
    data = model.createData()
    fid = model.getFrameId(GRASP_FRAME)
    act_v = [model.joints[model.getJointId(n)].idx_v for n in ACTUATED_JOINTS]
    with SimWorld(WorldConfig.from_dict(d)) as w:
        s = w.state()
        r0 = s.robots[0]
        q0 = r0.q.copy()
        rr = s.object_position - r0.grasp_position
        F = np.concatenate([[0.0, 0.0, G], -np.cross(rr, [0.0, 0.0, -G])])  # m_o = 1 kg
        for _ in range(200):
            r = s.robots[0]
            q = _configuration(model, r.base_position, r.base_orientation, r.q)
            g = pin.computeGeneralizedGravity(model, data, q)[act_v]
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
            tau = g + J[:, act_v].T @ F + 50.0 * (q0 - r.q) - 10.0 * r.dq
            w.set_command(0, ACTUATED_JOINTS, tau.tolist())
            s = w.step()
        r = s.robots[0]
        R = quat_to_matrix(r.grasp_orientation)
        rr = s.object_position - r.grasp_position
        expected = np.concatenate([R.T @ [0.0, 0.0, G], R.T @ -np.cross(rr, [0.0, 0.0, -G])])
        np.testing.assert_allclose(r.ee_wrench, expected, atol=0.02 * G)


def test_unicycle_no_side_slip_and_wheel_odometry():
    """A wheel-speed pair drives one platform along an arc; the truth is the unicycle model.

    Wheel radius r and half track b are read from the URDF with pinocchio (joint placements and
    the wheel collision cylinder); x' = r (w_R + w_L)/2 cos(phi), phi' = r (w_R - w_L) / (2 b).
    """
    robot = pin.buildModelFromUrdf(str(urdf_file('robot', 'thesis_sim')))
    geom = pin.buildGeomFromUrdf(robot, str(urdf_file('robot', 'thesis_sim')), pin.COLLISION)
    jr, jl = robot.getJointId('wheel_right_joint'), robot.getJointId('wheel_left_joint')
    b = abs(robot.jointPlacements[jr].translation[1] - robot.jointPlacements[jl].translation[1])
    b /= 2.0
    radius = next(g.geometry.radius for g in geom.geometryObjects if g.parentJoint == jr)
    d = {'robots': [{'base': [0.0, 0.0, 0.0], 'q_arm': [0.0, 0.6, -1.4, 0.8]}]}
    with SimWorld(WorldConfig.from_dict(d)) as w:
        s = w.state()
        q_arm0 = s.robots[0].q[2:].copy()
        # Wheel speeds [rad/s]: right faster than left -> an arc to the left.
        wd = np.array([0.9, 0.7])
        x, y, phi = 0.0, 0.0, 0.0
        q_prev = s.robots[0].q[:2].copy()
        slip = 0.0
        dist = 0.0
        while dist < 1.0 or s.time < 1.0:
            r = s.robots[0]
            tau_w = 30.0 * (wd - r.dq[:2])
            tau_a = 200.0 * (q_arm0 - r.q[2:]) - 40.0 * r.dq[2:]
            w.set_command(0, ACTUATED_JOINTS, [*tau_w, *tau_a])
            s = w.step()
            r = s.robots[0]
            dq = r.q[:2] - q_prev  # wheel angle increments [rad]
            q_prev = r.q[:2].copy()
            ds = radius * (dq[0] + dq[1]) / 2.0
            dphi = radius * (dq[0] - dq[1]) / (2.0 * b)
            x += ds * math.cos(phi + dphi / 2.0)
            y += ds * math.sin(phi + dphi / 2.0)
            phi += dphi
            dist += abs(ds)
            if s.time > 0.3:  # after the wheel loop has spun up
                slip = max(slip, abs(r.base_twist[1]))  # lateral speed at the axle midpoint
        truth = s.robots[0].base_position
        assert slip < 1e-3  # brief: lateral slip speed < 1 mm/s
        err = math.hypot(x - truth[0], y - truth[1])
        assert err < 0.01 * dist  # brief: wheel odometry within 1 % of the truth over >= 1 m


def test_command_validation_and_clamping():
    """Rejected commands are counted and never applied (zero torque held); over-limit clamped."""
    d = {
        'robots': [{'base': [0.0, 0.0, 0.0], 'q_arm': [0.0, 0.6, -1.4, 0.8]}],
        'torque_limits': {'joint_1': 5.0},
    }
    with SimWorld(WorldConfig.from_dict(d)) as w:
        names = list(ACTUATED_JOINTS)
        assert w.set_command(0, names, [1.0] * 6) == 'ok'
        assert w.set_command(0, names, [1.0, float('nan'), 0, 0, 0, 0]).startswith('rejected')
        np.testing.assert_array_equal(w.robots[0].tau, np.zeros(6))
        assert w.set_command(0, names[:5], [1.0] * 5).startswith('rejected')
        assert w.set_command(0, names, [1.0] * 5).startswith('rejected')
        assert w.set_command(0, [*names[:5], 'joint_9'], [1.0] * 6).startswith('rejected')
        assert w.set_command(0, names, [0, 0, float('inf'), 0, 0, 0]).startswith('rejected')
        # Any order of names is accepted and mapped by name.
        assert w.set_command(0, names[::-1], [6.0, 5.0, 4.0, 3.0, 2.0, 1.0]) == 'ok'
        np.testing.assert_array_equal(w.robots[0].tau, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
        assert w.set_command(0, names, [0, 0, 7.0, 0, 0, 0]) == 'clamped'
        assert w.robots[0].tau[2] == 5.0
        s = w.step()
        assert s.robots[0].tau[2] == 5.0  # the applied, clamped torque is what is reported
        assert w.counters() == {'missed': [0], 'clamped': [1], 'rejected': [5]}


@pytest.mark.parametrize(
    ('patch', 'key'),
    [
        ({'params': 'nope'}, 'params'),
        ({'physics_dt': -1.0}, 'physics_dt'),
        ({'control_period': 0.0055}, 'control_period'),
        ({'robots': []}, 'robots'),
        ({'robots': [{'name': 'mmr1'}]}, 'robots[0]'),
        ({'frobnicate': 1}, 'frobnicate'),
        ({'torque_limits': {'joint_1': -2.0}}, 'torque_limits.joint_1'),
        ({'truth': {'mass_scale': {'link_2': 0.0}}}, 'truth.mass_scale.link_2'),
        (
            {
                'disturbances': [
                    {'target': 'mmr7/link_2', 'start': 0, 'duration': 1, 'wrench': [0] * 6}
                ]
            },
            'disturbances[0].target',
        ),
        (
            {'disturbances': [{'target': 'object', 'start': 0, 'duration': 1, 'wrench': [0] * 5}]},
            'disturbances[0].wrench',
        ),
        ({'object': {'pose': [0, 0, 1]}}, 'object.pose'),
    ],
)
def test_bad_world_values_name_the_key(patch, key):
    d = default_world('thesis_sim', 2)
    d.update(patch)
    with pytest.raises(ValueError, match=key.replace('[', r'\[').replace(']', r'\]')):
        WorldConfig.from_dict(d)


def test_wheel_load_is_the_ground_normal_force_and_zero_off_the_ground():
    """``RobotState.wheel_load``: the normal force on each driven wheel [N]. At rest the wheels
    and the casters together carry the robot's weight (m g, m from pinocchio: a force, not an
    impulse per step); how it splits among four or more contacts is the solver's (statically
    indeterminate). Lifted, a wheel carries 0 and ``wheel_load_min`` remembers it."""
    # A free-flyer root, so that the platform's own mass counts (a fixed root merges it into
    # the universe, which computeTotalMass leaves out).
    model = pin.buildModelFromUrdf(str(urdf_file('robot', 'thesis_sim')), pin.JointModelFreeFlyer())
    weight = pin.computeTotalMass(model) * G
    d = {'robots': [{'base': [0.0, 0.0, 0.0], 'q_arm': [0.0, 0.6, -1.4, 0.8]}]}
    with SimWorld(WorldConfig.from_dict(d)) as w:
        assert math.isnan(w.wheel_load_min()[0])  # nothing measured before a step
        q0 = w.state().robots[0].q.copy()
        for _ in range(200):  # 0.4 s: settle on the ground, joints held by PD
            r = w.state().robots[0]
            w.set_command(0, ACTUATED_JOINTS, list(200.0 * (q0 - r.q) - 40.0 * r.dq))
            s = w.step()
        load = s.robots[0].wheel_load
        assert load.shape == (2,) and np.all(load > 0.05 * weight), (load, weight)
        body = w.robots[0].body
        total = sum(cp[9] for cp in w._c.getContactPoints(bodyA=body))
        assert abs(total - weight) < 0.01 * weight, (total, weight)
        assert 0.0 < w.wheel_load_min()[0] <= min(load)  # the smallest since the first step
        # Lifted 0.3 m: no wheel touches the ground.
        p, q = w._c.getBasePositionAndOrientation(body)
        w._c.resetBasePositionAndOrientation(body, [p[0], p[1], p[2] + 0.3], q)
        w._c.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0])
        s = w.step()
        assert np.all(s.robots[0].wheel_load == 0.0), s.robots[0].wheel_load
        assert w.wheel_load_min() == [0.0]
