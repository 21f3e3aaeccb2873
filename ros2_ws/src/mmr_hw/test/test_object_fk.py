# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Object state from forward kinematics (mmr_hw.object_fk) against independent truths:
grasp configurations solved for a chosen object pose, pinocchio finite differences on SE(3),
and agreement between the two robots of ch4_exp."""

import numpy as np
import pinocchio as pin
import pytest

from mmr_control.model import MMRModel
from mmr_hw.object_fk import ObjectFK, grasp_placement

# ch4_exp grasps (ros2_ws/src/mmr_bringup/scenarios/ch4_exp.yaml): ^oT_ic per robot.
GRASPS = [(0.0, -0.2, 0.0, 0.0, 0.0, np.pi / 2), (0.0, 0.2, 0.0, 0.0, 0.0, -np.pi / 2)]
GUESS = [(np.pi / 2, 0.6, -1.4, 0.8), (-np.pi / 2, 0.6, -1.4, 0.8)]


@pytest.fixture(scope='module')
def model():
    return MMRModel.from_parameter_set('mob_ets')


def _object_pose(rng) -> pin.SE3:
    # Inside the ch4_exp workspace (z 0.42-0.47 m), yaw-only like the trajectory, plus a small
    # roll/pitch so that every rotation axis is exercised.
    rpy = [rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-np.pi, np.pi)]
    xyz = [rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.42, 0.47)]
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz))


def _solve(model, wMo, k):
    """Robot k's configuration with its grasp at wMo * ^oT_ik (the model's IK, free heading)."""
    wMg = wMo * grasp_placement(GRASPS[k])
    base, q_arm = model.solve_grasp_configuration(wMg, np.array(GUESS[k]), heading=None)
    wheels = np.array([0.3, -1.1])  # arbitrary: wheel angles do not move the grasp
    return base, np.concatenate([wheels, q_arm])


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_pose_of_both_robots_is_the_chosen_object_pose(model, seed):
    rng = np.random.default_rng(seed)
    wMo = _object_pose(rng)
    for k in range(2):
        base, qj = _solve(model, wMo, k)
        est = ObjectFK(model, GRASPS[k]).estimate(base, qj, np.zeros(6))
        # IK tolerance 1e-10 (SE(3) log norm): the estimate is the chosen pose to ~1e-9.
        np.testing.assert_allclose(est.position, wMo.translation, atol=1e-8)
        np.testing.assert_allclose(est.rotation, wMo.rotation, atol=1e-8)
        np.testing.assert_allclose(est.twist, np.zeros(6), atol=1e-12)
        q = est.quaternion_xyzw
        expect = pin.Quaternion(wMo.rotation)
        sign = 1.0 if expect.w >= 0 else -1.0
        np.testing.assert_allclose(q, sign * np.array([expect.x, expect.y, expect.z, expect.w]))


# Seeds whose random pose both arms reach within their joint limits (seeds 3-5 do not).
@pytest.mark.parametrize('seed', [6, 7])
def test_twist_matches_finite_differences_of_the_pose(model, seed):
    rng = np.random.default_rng(seed)
    wMo = _object_pose(rng)
    base, qj = _solve(model, wMo, 0)
    fk = ObjectFK(model, GRASPS[0])
    eta = rng.uniform(-1.0, 1.0, 6)  # wheel and arm rates [rad/s]
    est = fk.estimate(base, qj, eta)
    # Independent: move the pinocchio configuration along v = S(q) eta (no side slip, rolling)
    # with pin.integrate and differentiate the object placement with log6, central, h = 1e-6.
    q = model.configuration(base, qj)
    v = model.velocity_map(q, 'wheels') @ eta
    h = 1e-6
    gMo = grasp_placement(GRASPS[0]).inverse()
    plus = model.frame_placement('grasp', pin.integrate(model.model, q, v * h)) * gMo
    minus = model.frame_placement('grasp', pin.integrate(model.model, q, -v * h)) * gMo
    V_fd = pin.log6(minus.actInv(plus)).vector / (2 * h)
    np.testing.assert_allclose(est.twist, V_fd, atol=1e-6)  # O(h^2) + round-off ~1e-10/h
    assert np.linalg.norm(est.twist) > 0.05  # not a trivial zero


def test_both_robots_report_the_same_object_twist(model):
    """A rigid motion of the object seen through each robot's own Jacobian (4.9)."""
    rng = np.random.default_rng(9)
    wMo = _object_pose(rng)
    V_o = rng.uniform(-0.2, 0.2, 6)
    for k in range(2):
        base, qj = _solve(model, wMo, k)
        q = model.configuration(base, qj)
        # Grasp twist of a rigid attachment: ^{T_ic}V = Ad_{^{T_ic}T_o} ^oV (pinocchio act).
        V_g = grasp_placement(GRASPS[k]).inverse().act(pin.Motion(V_o)).vector
        eta = np.linalg.solve(model.grasp_jacobian_eta(q, 'wheels'), V_g)
        est = ObjectFK(model, GRASPS[k]).estimate(base, qj, eta)
        np.testing.assert_allclose(est.twist, V_o, atol=1e-9)


def test_bad_grasp_shape_is_refused():
    with pytest.raises(ValueError, match=r'expected \(6,\)'):
        grasp_placement([0.0, 0.1, 0.2])
