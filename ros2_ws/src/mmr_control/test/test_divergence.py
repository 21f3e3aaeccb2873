# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The divergence guard (mmr_control.divergence): errors against pinocchio, and when it trips."""

import math

import numpy as np
import pinocchio as pin
import pytest

from mmr_control.divergence import DivergenceGuard, pose_errors


def test_the_pose_errors_are_the_distance_and_the_angle_of_pinocchio_log3():
    pin.seed(7)
    for _ in range(50):
        desired, measured = pin.SE3.Random(), pin.SE3.Random()
        e_p, e_R = pose_errors(
            desired.translation, desired.rotation, measured.translation, measured.rotation
        )
        assert e_p == pytest.approx(np.linalg.norm(desired.translation - measured.translation))
        # The angle of R_d^T R is the norm of its log (pinocchio's log3).
        angle = np.linalg.norm(pin.log3(desired.rotation.T @ measured.rotation))
        assert e_R == pytest.approx(angle, abs=1e-9)
        assert e_R == pytest.approx(
            np.linalg.norm(pin.log6(desired.inverse() * measured).angular), abs=1e-9
        )
    # Identical poses: zero; a small rotation about z: its angle.
    R = pin.rpy.rpyToMatrix(0.0, 0.0, 0.01)
    assert pose_errors(np.zeros(3), np.eye(3), np.zeros(3), R) == pytest.approx((0.0, 0.01))


def test_it_trips_after_periods_in_a_row_beyond_a_bound_and_once():
    g = DivergenceGuard(0.1, 0.2, periods=3)
    assert g.check(0.0, 0.05, 0.0) is None
    assert g.check(0.1, 0.2, 0.0) is None  # 1 beyond
    assert g.check(0.2, 0.2, 0.0) is None  # 2 beyond
    assert g.check(0.3, 0.05, 0.0) is None  # back inside: the count starts again
    assert g.check(0.4, 0.0, 0.3) is None
    assert g.check(0.5, 0.0, 0.3) is None
    reason = g.check(0.6, 0.0, 0.3)  # 3 in a row beyond the orientation bound
    assert reason is not None and 'the object diverged' in reason and 't = 0.600 s' in reason
    assert 'orientation error 0.3 rad (bound 0.2 rad)' in reason
    assert g.tripped == reason
    assert g.check(0.7, 5.0, 5.0) is None  # said once
    assert g.worst == (0.2, 0.3)  # up to the trip


def test_a_bound_itself_is_inside():
    g = DivergenceGuard(0.1, 0.2, periods=1)
    assert g.check(0.0, 0.1, 0.2) is None
    assert g.check(0.0, math.nextafter(0.1, 1.0), 0.0) is not None


@pytest.mark.parametrize('e', [(math.nan, 0.0), (0.0, math.nan), (math.inf, 0.0)])
def test_a_non_finite_error_trips_at_once(e):
    g = DivergenceGuard(0.1, 0.2, periods=100)
    reason = g.check(1.0, *e)
    assert reason is not None and 'not finite' in reason
    assert g.worst == (0.0, 0.0)  # a NaN is not a "largest error"


def test_a_nan_pose_gives_a_nan_error():
    R = np.full((3, 3), np.nan)
    e_p, e_R = pose_errors(np.zeros(3), np.eye(3), np.zeros(3), R)
    assert e_p == 0.0 and math.isnan(e_R)


@pytest.mark.parametrize(
    'kwargs',
    [
        {'max_position': 0.0, 'max_orientation': 1.0},
        {'max_position': -1.0, 'max_orientation': 1.0},
        {'max_position': math.nan, 'max_orientation': 1.0},
        {'max_position': 1.0, 'max_orientation': 1.0, 'periods': 0},
        {'max_position': 1.0, 'max_orientation': 1.0, 'periods': 1.5},
    ],
)
def test_bad_bounds_are_refused(kwargs):
    with pytest.raises(ValueError):
        DivergenceGuard(**kwargs)
