# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Trajectories: derivatives against finite differences, ends at rest, Ch. 7.4 integral."""

import math

import numpy as np
import pytest

from mmr_control.trajectory import (
    PointToPoint,
    VelocityTrajectory,
    check_workspace,
    derivative_bounds,
    trajectory_from_config,
)

CH4_SIM = dict(start=[2, 0.5, 1, 0], goal=[5, 0.5, 1, 0], duration=20.0, amplitude=0.2)


def _fd_check(traj, ts, h=1e-5, rtol=1e-5, atol=1e-6):
    # Expected: central finite differences of the next-lower derivative (independent of the
    # closed forms being checked).
    for t in ts:
        s = traj.sample(t)
        lo, hi = traj.sample(t - h), traj.sample(t + h)
        np.testing.assert_allclose(s.dx, (hi.x - lo.x) / (2 * h), rtol=rtol, atol=atol)
        np.testing.assert_allclose(s.ddx, (hi.dx - lo.dx) / (2 * h), rtol=rtol, atol=atol)
        np.testing.assert_allclose(s.dddx, (hi.ddx - lo.ddx) / (2 * h), rtol=rtol, atol=atol)
        np.testing.assert_allclose(
            s.twist_dot, (hi.twist - lo.twist) / (2 * h), rtol=rtol, atol=atol
        )


def test_point_to_point_derivatives_match_finite_differences():
    traj = PointToPoint([2, 0.5, 1, 0.3], [5, 0.7, 1.2, 1.1], 20.0, amplitude=0.2, periods=1.5)
    _fd_check(traj, np.random.default_rng(0).uniform(0.01, 19.99, 25))


def test_point_to_point_rests_at_both_ends_with_continuous_derivatives():
    traj = PointToPoint(**CH4_SIM)
    for t, x in ((0.0, CH4_SIM['start']), (20.0, CH4_SIM['goal'])):
        s = traj.sample(t)
        np.testing.assert_allclose(s.x, x, atol=1e-12)
        for d in (s.dx, s.ddx, s.dddx):
            np.testing.assert_allclose(d, 0.0, atol=1e-12)
    # Just inside the ends the third derivative is small (septic: s''' ~ 840 t / T^3), so it is
    # continuous with the resting value outside.
    assert np.linalg.norm(traj.sample(1e-4).dddx) < 1e-3
    assert np.linalg.norm(traj.sample(20.0 - 1e-4).dddx) < 1e-3
    np.testing.assert_allclose(traj.sample(-1.0).x, CH4_SIM['start'])
    np.testing.assert_allclose(traj.sample(25.0).x, CH4_SIM['goal'])


def test_sinusoid_reaches_amplitude_along_y_only():
    traj = PointToPoint(**CH4_SIM)
    ys = np.array([traj.sample(t).x[1] for t in np.linspace(0, 20, 4001)])
    # One period of 0.2 sin(2π s): extremes 0.5 ± 0.2.
    assert ys.max() == pytest.approx(0.7, abs=1e-4)
    assert ys.min() == pytest.approx(0.3, abs=1e-4)
    zs = [traj.sample(t).x[2] for t in np.linspace(0, 20, 101)]
    np.testing.assert_allclose(zs, 1.0)


def test_velocity_trajectory_matches_thesis_rates_and_integral():
    traj = VelocityTrajectory([0, 0, 1, 0], 12.0)
    _fd_check(traj, np.random.default_rng(1).uniform(0.01, 11.99, 15), h=1e-5, atol=1e-5)
    t = 7.3
    s = traj.sample(t)
    # Expected rates: the printed ẋ_od of Ch. 7.4.
    np.testing.assert_allclose(
        s.dx,
        [
            math.cos(math.sin(t) + math.pi / 2),
            math.sin(math.sin(t) + math.pi / 2),
            0,
            math.cos(t) + 0.01 * math.cos(t),
        ],
        rtol=1e-12,
    )
    # Expected position: an independent fine trapezoid integral of the same rates (1e6 steps).
    tau = np.linspace(0.0, t, 1_000_001)
    xs = np.trapezoid(np.cos(np.sin(tau) + math.pi / 2), tau)
    ys = np.trapezoid(np.sin(np.sin(tau) + math.pi / 2), tau)
    yaw = 1.01 * math.sin(t)
    np.testing.assert_allclose(s.x, [xs, ys, 1.0, yaw], atol=1e-9)


def test_velocity_trajectory_at_t_0_is_the_printed_velocity_and_at_rest_before():
    traj = VelocityTrajectory([2, 0.5, 1, 0], 12.0)
    # ẋ_od(0) = [cos(pi/2), sin(pi/2), 0, 1.01], ẍ_od(0) = [-1, 0, 0, 0] (u' = cos 0 = 1).
    s0 = traj.sample(0.0)
    np.testing.assert_allclose(s0.dx, [0.0, 1.0, 0.0, 1.01], atol=1e-15)
    np.testing.assert_allclose(s0.ddx, [-1.0, 0.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(s0.x, [2, 0.5, 1, 0])
    before = traj.sample(-1e-3)
    np.testing.assert_allclose([before.dx, before.ddx], 0.0)
    np.testing.assert_allclose(before.x, [2, 0.5, 1, 0])


def test_velocity_trajectory_ramp_starts_at_rest_and_is_the_print_after_it():
    traj = VelocityTrajectory([2, 0.5, 1, 0], 12.0, scale=0.1, yaw_scale=0.1, ramp=2.0)
    _fd_check(traj, np.random.default_rng(2).uniform(0.01, 11.99, 15), h=1e-5, atol=1e-5)
    # Expected at t -> 0+: at rest (the septic ramp's first three derivatives vanish at 0).
    s0 = traj.sample(1e-6)  # r ~ (t/2)^4, r' ~ t^3, r'' ~ t^2: 2.7e-12 m/s^3 for dddx
    np.testing.assert_allclose([s0.dx, s0.ddx, s0.dddx], 0.0, atol=1e-11)
    # Expected after the ramp: the printed rates of Ch. 7.4 times the scales.
    t = 7.3
    u = math.sin(t) + math.pi / 2
    np.testing.assert_allclose(
        traj.sample(t).dx, [0.1 * math.cos(u), 0.1 * math.sin(u), 0, 0.1 * 1.01 * math.cos(t)]
    )
    with pytest.raises(ValueError, match='ramp'):
        VelocityTrajectory([0, 0, 1, 0], 12.0, ramp=12.0)
    # The scenario key reaches the class.
    cfg = {'type': 'velocity_ch7', 'start': [0, 0, 1, 0], 'duration': 5.0, 'ramp': 1.0}
    assert trajectory_from_config(cfg).ramp == 1.0


def test_twist_is_body_frame():
    traj = PointToPoint([0, 0, 1, 0], [1, 1, 1, math.pi / 2], 10.0)
    s = traj.sample(5.0)
    # Expected: R^T ṗ with R the yaw rotation; at β = π/4 a world velocity along (1, 1) is pure
    # body x.
    assert s.x[3] == pytest.approx(math.pi / 4)
    assert s.twist[1] == pytest.approx(0.0, abs=1e-12)
    assert s.twist[0] == pytest.approx(math.hypot(s.dx[0], s.dx[1]))
    assert s.twist[5] == pytest.approx(s.dx[3])


def test_derivative_bounds_are_finite_and_scale_with_duration():
    fast = derivative_bounds(PointToPoint([0, 0, 1, 0], [3, 0, 1, 0], 5.0))
    slow = derivative_bounds(PointToPoint([0, 0, 1, 0], [3, 0, 1, 0], 10.0))
    # Time scaling by 2 divides the k-th derivative by 2^k.
    np.testing.assert_allclose(np.array(fast) / np.array(slow), [2, 4, 8], rtol=2e-2)


def test_workspace_check_names_time_and_axis():
    traj = PointToPoint(**CH4_SIM)
    check_workspace(traj, {'x': [0, 6], 'y': [0, 1], 'z': [0.5, 1.5]})
    with pytest.raises(
        ValueError, match=r'leaves the workspace: at t = .* y = 0\.\d+ m is outside'
    ):
        check_workspace(traj, {'y': [0.4, 0.6]})


@pytest.mark.parametrize(
    ('cfg', 'match'),
    [
        ({'type': 'spline'}, 'trajectory.type must be one of'),
        (
            {'type': 'point_to_point', 'start': [0, 0, 1, 0], 'duration': 3},
            'trajectory.goal is required',
        ),
        (
            {
                'type': 'sinusoid_y',
                'start': [0, 0, 1, 0],
                'goal': [1, 0, 1, 0],
                'duration': 3,
                'amplitude': 0.1,
                'periods': 0.7,
            },
            'multiple of 0.5',
        ),
        (
            {'type': 'point_to_point', 'start': [0, 0, 1], 'goal': [1, 0, 1, 0], 'duration': 3},
            'start must be 4 finite numbers',
        ),
        (
            {'type': 'point_to_point', 'start': [0, 0, 1, 0], 'goal': [1, 0, 1, 0], 'duration': -1},
            'positive number of seconds',
        ),
        (
            {
                'type': 'point_to_point',
                'start': [0, 0, 1, 0],
                'goal': [1, 0, 1, 0],
                'duration': 3,
                'speed': 2,
            },
            r"unknown key\(s\) \['speed'\]",
        ),
    ],
)
def test_bad_config_is_a_clear_error(cfg, match):
    with pytest.raises(ValueError, match=match):
        trajectory_from_config(cfg)
