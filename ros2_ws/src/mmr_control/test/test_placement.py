# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Start headings: each platform backs along the direction its own hand starts to move in."""

import math

import numpy as np
import pytest

from mmr_bringup.scenarios import shipped_scenarios
from mmr_control.placement import start_headings, travel_heading
from mmr_control.rotations import rot_z
from mmr_control.scenario import Scenario


def _hand_direction(trajectory, grasp) -> float:
    """The direction in which the grasp point has first moved from t = 0, from its world
    positions (independent of the velocity formula under test): over the shortest of 1, 10,
    50 ms that moves it a micrometre. A profile that starts at rest has its translation and
    rotation on one time law, so its first displacement has the direction of its first
    velocity; one that starts moving hardly turns in 1 ms."""

    def where(tt):
        s = trajectory.sample(tt)
        return s.position[:2] + (rot_z(s.x[3]) @ np.array(grasp[:3], dtype=float))[:2]

    for tau in (1e-3, 1e-2, 5e-2):
        d = where(tau) - where(0.0)
        if np.linalg.norm(d) > 1e-6:
            break
    return math.atan2(d[1], d[0])


def _angle(a: float, b: float) -> float:
    return abs(math.atan2(math.sin(a - b), math.cos(a - b)))


@pytest.mark.parametrize('name', ['ch4_sim', 'ch5_sim1', 'ch7_sim', 'ch4_sim_3robots'])
def test_each_platform_backs_along_its_own_hand(name):
    sc = Scenario.load(shipped_scenarios()[name])
    tr = sc.trajectory()
    grasps = [r.grasp for r in sc.robots]
    got = start_headings(tr, [None] * len(grasps), grasps)
    for g, heading in zip(grasps, got, strict=True):
        assert _angle(heading, _hand_direction(tr, g) + math.pi) < 1e-3, (name, g, heading)


def test_without_rotation_every_hand_moves_as_the_object():
    sc = Scenario.load(shipped_scenarios()['ch4_sim'])
    tr = sc.trajectory()
    assert tr.sample(1e-3).dx[3] == 0.0  # ch4_sim translates only
    got = start_headings(tr, [None, None], [r.grasp for r in sc.robots])
    want = travel_heading(tr) + math.pi
    assert all(_angle(h, want) < 1e-12 for h in got), (got, want)


def test_a_turning_object_starts_its_hands_different_ways():
    """ch5_sim1 turns as it moves: with the object's travel as everyone's heading one platform
    starts far from backing along its hand (the review measured 133°)."""
    sc = Scenario.load(shipped_scenarios()['ch5_sim1'])
    tr = sc.trajectory()
    grasps = [r.grasp for r in sc.robots]
    own = start_headings(tr, [None] * len(grasps), grasps)
    common = travel_heading(tr) + math.pi
    assert max(_angle(h, common) for h in own) > math.radians(45), (own, common)


def test_a_given_heading_is_kept():
    sc = Scenario.load(shipped_scenarios()['ch5_sim1'])
    got = start_headings(sc.trajectory(), [0.25, None], [r.grasp for r in sc.robots])
    assert got[0] == 0.25
