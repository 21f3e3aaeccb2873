# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Pure cores: encoder unwrap, second-order velocity filter, odometry, torque → speed."""

import math

import numpy as np
import pytest

from mmr_hw.errors import ConfigError
from mmr_hw.wheel_core import (
    BoardClock,
    DiffDriveOdometry,
    EncoderUnwrap,
    SecondOrderFilter,
    TorqueToSpeed,
)


def test_unwrap_across_int32_wrap():
    u = EncoderUnwrap()
    u.update(2**31 - 10)
    assert u.update(-(2**31) + 5) == 2**31 + 5  # +15 counts across the i32 wrap


def test_filter_tracks_a_ramp_slope():
    # Type-1 tracking: for x = 2 t the velocity estimate converges to 2 (filter DC gain 1).
    f = SecondOrderFilter(30.0, 1.0)
    for k in range(200):
        _, v = f.update(2.0 * k * 0.05, 0.05)  # 20 Hz, omega_n dt = 1.5: exact ZOH stays stable
    assert v == pytest.approx(2.0, rel=1e-6)
    # Step response of a critically damped filter has no overshoot.
    g = SecondOrderFilter(30.0, 1.0)
    g.update(0.0, 0.0)
    xs = [g.update(1.0, 0.01)[0] for _ in range(200)]
    assert max(xs) <= 1.0 + 1e-9 and xs[-1] == pytest.approx(1.0, abs=1e-6)
    with pytest.raises(ConfigError):
        SecondOrderFilter(0.0)


def test_odometry_circle_is_exact():
    # Right wheel faster: a circle of radius R_c = d/2 (wr + wl)/(wr - wl) (diff-drive kinematics)
    r, d = 0.1, 0.5
    o = DiffDriveOdometry(r, d)
    wr, wl = 3.0, 1.0
    rc = d / 2 * (wr + wl) / (wr - wl)
    omega = r * (wr - wl) / d
    t_quarter = (math.pi / 2) / omega
    n = 7  # coarse steps: the exact-arc update makes the result step-independent
    for k in range(n + 1):
        t = t_quarter * k / n
        o.update(wr * t, wl * t)
    np.testing.assert_allclose([o.x, o.y, o.yaw], [rc, rc, math.pi / 2], atol=1e-12)
    assert o.twist(wr, wl) == pytest.approx((r * (wr + wl) / 2, omega))


def test_the_prediction_is_the_exact_arc_of_the_update():
    r, d = 0.1, 0.5
    o = DiffDriveOdometry(r, d, 1.0, -2.0, 3.0)
    o.update(0.0, 0.0)
    wr, wl, dt = 3.0, 1.0, 0.4
    pred = o.predicted(*o.twist(wr, wl), dt)
    o.update(wr * dt, wl * dt)
    np.testing.assert_allclose(pred, [o.x, o.y, o.yaw], atol=1e-12)
    assert o.predicted(0.7, 0.0, 0.0) == (o.x, o.y, o.yaw)


def test_the_board_clock_is_bounded_by_the_round_trips():
    """Round trips with random, asymmetric legs: the true offset is always inside the bound,
    the estimate within its half width of it, and the bound tightens with the fastest legs."""
    rng = np.random.default_rng(3)
    clock = BoardClock(window=64)
    assert clock.offset() is None and clock.host_time(1.0) is None
    theta = 1234.5  # [s] host = board + theta
    for k in range(200):
        sent = 2000.0 + 0.05 * k
        up, down = rng.uniform(0.008, 0.03), rng.uniform(0.012, 0.05)
        board = sent + up - theta
        clock.add(sent, board, board + theta + down)
        est, half = clock.offset()
        assert est - half - 1e-12 <= theta <= est + half + 1e-12
    assert half < 0.5 * (0.03 + 0.05)  # tighter than one round trip's worst
    assert clock.host_time(5.0) == pytest.approx(5.0 + est)
    # A board clock reset (the intervals no longer meet): the crossed ends' midpoint, width 0.
    clock.add(0.0, 100.0, 0.04)
    assert clock.offset()[1] == 0.0
    with pytest.raises(ConfigError):
        BoardClock(0)


def test_torque_to_speed_admittance():
    a = TorqueToSpeed(0.5, 0.0, 10.0)
    np.testing.assert_allclose(a.update(np.array([1.0, -1.0]), 0.05), [0.1, -0.1])  # τ dt / J
    b = TorqueToSpeed(0.5, 2.0, 10.0)
    for _ in range(400):
        s = b.update(np.array([1.0, 1.0]), 0.05)
    np.testing.assert_allclose(s, [0.5, 0.5])  # steady state τ / b
    c = TorqueToSpeed(0.01, 0.0, 3.0)
    assert c.update(np.array([100.0, -100.0]), 1.0).tolist() == [3.0, -3.0]  # clamp
