# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The rotation helpers against pinocchio and PyBullet (independent implementations)."""

import math

import numpy as np
import pinocchio as pin
import pybullet as pb
import pytest

from mmr_control.rotations import (
    matrix_to_quat,
    quat_to_matrix,
    rot_z,
    rotation_angle,
    rpy_to_matrix,
    rpy_to_quat,
)

RNG = np.random.default_rng(7)
RPYS = [(0.0, 0.0, math.pi / 2), (0.0, 0.0, -math.pi / 2), (0.0, 0.0, 3 * math.pi / 2)] + [
    tuple(RNG.uniform(-3.0, 3.0, 3)) for _ in range(50)
]


@pytest.mark.parametrize('rpy', RPYS)
def test_rpy_and_quaternions_agree_with_pybullet(rpy):
    R = rpy_to_matrix(rpy)
    R_pb = np.array(pb.getMatrixFromQuaternion(pb.getQuaternionFromEuler(rpy))).reshape(3, 3)
    np.testing.assert_allclose(R, R_pb, atol=1e-12)
    q = matrix_to_quat(R)
    assert q[3] >= 0.0 and abs(np.linalg.norm(q) - 1.0) < 1e-12
    np.testing.assert_allclose(quat_to_matrix(q), R, atol=1e-12)
    # The same rotation as PyBullet's quaternion, up to its sign.
    q_pb = np.array(pb.getQuaternionFromEuler(rpy))
    assert abs(abs(float(np.dot(q, q_pb))) - 1.0) < 1e-12
    np.testing.assert_allclose(quat_to_matrix(rpy_to_quat(rpy)), R, atol=1e-12)


def test_stacks_rot_z_and_angles():
    qs = np.array([pb.getQuaternionFromEuler(rpy) for rpy in RPYS])
    Rs = quat_to_matrix(qs)
    assert Rs.shape == (len(RPYS), 3, 3)
    for R, rpy in zip(Rs, RPYS, strict=True):
        np.testing.assert_allclose(R, rpy_to_matrix(rpy), atol=1e-12)
    np.testing.assert_allclose(rot_z(0.7), pin.rpy.rpyToMatrix(0.0, 0.0, 0.7), atol=1e-15)
    # rotation_angle = |log3|, one matrix or a stack.
    angles = rotation_angle(Rs)
    expect = [np.linalg.norm(pin.log3(R)) for R in Rs]
    np.testing.assert_allclose(angles, expect, atol=1e-7)
    assert rotation_angle(rot_z(0.3)) == pytest.approx(0.3)


def test_no_quaternions_give_no_matrices():
    assert quat_to_matrix(np.array([])).shape == (0, 3, 3)
