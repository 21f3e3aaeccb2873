# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""spatial.py against pinocchio's SE3 action matrices, Motion and Force (independent truth)."""

import numpy as np
import pinocchio as pin
import pytest

from mmr_control.spatial import (
    cross,
    force_cross,
    motion_cross,
    skew,
    transform_matrix,
    transform_matrix_from_homogeneous,
    transform_matrix_inverse,
    twist_to_child,
    wrench_to_parent,
)

TOL = 1e-12  # exact algebra, round-off only


@pytest.fixture
def rng():
    return np.random.default_rng(20260301)


def test_cross_is_np_cross_to_the_bit(rng):
    # The same operations as np.cross in the same order: equal, not close (the control
    # periods use it where np.cross was, and their results must not move).
    for _ in range(2000):
        a = rng.normal(size=3) * 10.0 ** rng.uniform(-6, 6)
        b = rng.normal(size=3) * 10.0 ** rng.uniform(-6, 6)
        assert np.array_equal(cross(a, b), np.cross(a, b))
    assert np.array_equal(cross([1, 0, 0], (0, 1, 0)), [0.0, 0.0, 1.0])  # sequences too
    # and pinocchio's cross (independent truth)
    a, b = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(cross(a, b), pin.skew(a) @ b, rtol=0, atol=TOL)


def _random_se3(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return pin.SE3(pin.Quaternion(*q).toRotationMatrix(), rng.normal(size=3))


def test_skew_is_cross_product(rng):
    a, b = rng.normal(size=(2, 3))
    # truth: numpy's cross product
    np.testing.assert_allclose(skew(a) @ b, np.cross(a, b), atol=TOL)


def test_U_is_pinocchio_dual_action(rng):
    for _ in range(10):
        M = _random_se3(rng)
        U = transform_matrix(M.rotation, M.translation)
        # truth: pinocchio's dual action (acts on pin.Force), and its inverse action on Motion
        np.testing.assert_allclose(U, M.toDualActionMatrix(), atol=TOL)
        np.testing.assert_allclose(U.T, M.toActionMatrixInverse(), atol=TOL)
        np.testing.assert_allclose(transform_matrix_from_homogeneous(M.homogeneous), U, atol=TOL)
        np.testing.assert_allclose(
            transform_matrix_inverse(M.rotation, M.translation), np.linalg.inv(U), atol=1e-10
        )


def test_twist_and_wrench_transport(rng):
    M = _random_se3(rng)  # placement of B in A
    U = transform_matrix(M.rotation, M.translation)
    V_A = rng.normal(size=6)
    F_B = rng.normal(size=6)
    # truth: pin.SE3.actInv moves a Motion from A to B; act moves a Force from B to A
    np.testing.assert_allclose(twist_to_child(U, V_A), M.actInv(pin.Motion(V_A)).vector, atol=TOL)
    np.testing.assert_allclose(wrench_to_parent(U, F_B), M.act(pin.Force(F_B)).vector, atol=TOL)
    # power is frame independent: V_B . F_B == V_A . F_A
    np.testing.assert_allclose(
        twist_to_child(U, V_A) @ F_B, V_A @ wrench_to_parent(U, F_B), atol=1e-12
    )


def test_cross_products(rng):
    V, X, F = rng.normal(size=(3, 6))
    # truth: pin.Motion.cross on motions and on forces
    np.testing.assert_allclose(
        motion_cross(V) @ X, pin.Motion(V).cross(pin.Motion(X)).vector, atol=TOL
    )
    np.testing.assert_allclose(
        force_cross(V) @ F, pin.Motion(V).cross(pin.Force(F)).vector, atol=TOL
    )
