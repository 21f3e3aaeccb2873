# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The twin's truth figures (``twin.truth`` of metrics.json) measure the physics' object, not the
sampling of its record: the record (about 90 Hz) is read at each reference's stamp."""

import math

import numpy as np

from mmr_bringup.twin_run import truth_against


def _motion(t):
    """An object moving at 0.2 m/s in x and turning at 0.5 rad/s about z (rows x, y, z, q)."""
    yaw = 0.5 * t
    return np.c_[
        0.2 * t,
        0.01 * np.sin(t),
        np.full_like(t, 0.42),
        np.zeros_like(t),
        np.zeros_like(t),
        np.sin(yaw / 2),
        np.cos(yaw / 2),
    ]


def _rows(t, motion):
    return np.c_[t, motion]


def test_the_record_is_read_at_each_stamp_not_at_its_nearest_sample():
    rng = np.random.default_rng(3)
    # The twin's record: 88 Hz on average, jittered; the references at 66.7 Hz, offset from it.
    wall = 100.0 + np.cumsum(rng.uniform(0.008, 0.0147, 1200))
    rec = _motion(wall - 100.0)
    ref_t = np.arange(wall[0] + 0.003, wall[-1], 0.015)
    ref = _rows(ref_t, _motion(ref_t - 100.0))
    out = truth_against(wall, rec[:, :3], rec[:, 3:], ref, ref[::7], settle=2.0)
    # The object is exactly on its reference: what is left is the record's chord of the motion
    # (the sine's curvature over 15 ms, the turn's over 0.5 rad/s), not half a period of
    # motion (nearest sample: 0.2 m/s × up to 7 ms = 1.4 mm, about 0.7 mm RMS).
    assert out['position_rms_m'] < 2e-6, out
    assert out['position_max_m'] < 5e-6, out
    assert out['orientation_rms_rad'] < 1e-5, out
    assert out['estimate_gap_max_m'] < 5e-6, out
    assert out['samples'] == int(np.sum((ref_t >= ref_t[0] + 2.0) & (ref_t <= wall[-1])))


def test_an_offset_is_measured_whole_and_the_settle_window_is_left_out():
    wall = np.arange(0.0, 10.0, 0.011)
    rec = _motion(wall)
    ref_t = np.arange(0.0, 9.0, 0.015)
    ref = _rows(ref_t, _motion(ref_t))
    rec_off = rec[:, :3] + np.array([0.003, -0.004, 0.0])  # 5 mm off everywhere
    # ...but 1 m off during the first 2 s, which the figures leave out.
    rec_off[wall < 1.99] += 1.0
    est = ref.copy()
    est[:, 1] += 0.010  # the hw node's estimate 10 mm ahead in x
    out = truth_against(wall, rec_off, rec[:, 3:], ref, est, settle=2.0)
    assert math.isclose(out['position_rms_m'], 0.005, abs_tol=1e-6)
    assert math.isclose(out['position_max_m'], 0.005, abs_tol=1e-6)
    # The estimate gap is over the whole run (the start transient included).
    assert out['estimate_gap_max_m'] > 1.0


def test_a_quaternion_sign_flip_between_samples_is_not_an_error():
    wall = np.arange(0.0, 6.0, 0.011)
    rec = _motion(wall)
    rec[1::2, 3:] *= -1.0  # q and −q: the same orientation
    ref_t = np.arange(0.0, 5.9, 0.015)
    out = truth_against(wall, rec[:, :3], rec[:, 3:], _rows(ref_t, _motion(ref_t)), [], 2.0)
    assert out['orientation_rms_rad'] < 1e-5, out
    assert 'estimate_gap_max_m' not in out


def test_no_data_no_figures():
    wall = np.arange(0.0, 1.0, 0.01)
    rec = _motion(wall)
    ref = _rows(wall, rec)
    assert truth_against(wall[:1], rec[:1, :3], rec[:1, 3:], ref, []) is None
    assert truth_against(wall, rec[:, :3], rec[:, 3:], [], []) is None
    # every reference inside the settle window: nothing to measure
    assert truth_against(wall, rec[:, :3], rec[:, 3:], ref, [], settle=2.0) is None
