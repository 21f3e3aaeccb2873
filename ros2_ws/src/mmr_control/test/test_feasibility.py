# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The start-up feasibility check: every robot's kinematics integrated along the trajectory."""

import math

import numpy as np
import pytest

from mmr_bringup.scenarios import shipped_scenarios
from mmr_control.feasibility import (
    PLATFORM_CLEARANCE,
    _corners,
    _gap,
    check_robot,
    check_trajectory,
    first_overlap,
    platform_footprint,
)
from mmr_control.model import MMRModel
from mmr_control.placement import feasible_start_placements, start_headings, start_placements
from mmr_control.scenario import Scenario
from mmr_control.trajectory import trajectory_from_config

#: ch5_sim1's two robots on the object's ±y faces.
GRASPS = [
    [0.0, -0.5, 0.0, 0.0, 0.0, math.pi / 2],
    [0.0, 0.5, 0.0, 0.0, 0.0, -math.pi / 2],
]


def _turn(yaw: float, duration: float = 12.0):
    """A quarter turn with a rise: the yaw-reversal scenarios of docs/control.md."""
    return trajectory_from_config(
        {
            'type': 'point_to_point',
            'start': [2.0, 0.5, 1.0, 0.0],
            'goal': [3.5, 0.5, 1.2, yaw],
            'duration': duration,
        }
    )


def _waist_stopped_at_pi() -> MMRModel:
    """thesis_sim with the waist's stops at ±π, as it was before 2026-12-23."""
    model = MMRModel.from_parameter_set('thesis_sim')
    j = model.model.joints[model.model.getJointId('joint_1')]
    model.model.lowerPositionLimit[j.idx_q] = -math.pi
    model.model.upperPositionLimit[j.idx_q] = math.pi
    return model


def _default_starts(params, trajectory, grasps):
    headings = start_headings(trajectory, [None] * len(grasps), grasps)
    x = trajectory.start().x
    pose = [x[0], x[1], x[2], 0.0, 0.0, x[3]]
    return start_placements(params, pose, ['mmr1', 'mmr2'][: len(grasps)], grasps, headings)


@pytest.mark.parametrize('name', ['ch4_sim', 'ch5_sim1', 'ch5_sim2', 'ch7_sim_slow', 'ch4_exp'])
def test_every_shipped_scenario_is_feasible_from_its_default_start(name):
    sc = Scenario.load(shipped_scenarios()[name])
    grasps = [r.grasp for r in sc.robots]
    starts, notes = feasible_start_placements(
        sc.params, sc.trajectory(), sc.robot_names, grasps, [r.heading for r in sc.robots]
    )
    assert notes == []
    headings = start_headings(sc.trajectory(), [r.heading for r in sc.robots], grasps)
    assert [p.heading_given for p in starts] == pytest.approx(headings)


def test_a_waist_stop_in_the_way_of_a_turn_is_found_with_the_instant_and_the_joint():
    # Both signs of the turn: with the waist stopped at ±π the hand that starts with its waist
    # at ±π/2 and is carried round the far side runs into the stop (the divergences of
    # docs/control.md at 6.4-8.0 s); with the shipped ±2π the same start is feasible.
    stopped = _waist_stopped_at_pi()
    shipped = MMRModel.from_parameter_set('thesis_sim')
    for yaw in (math.pi / 2, -math.pi / 2):
        tr = _turn(yaw)
        starts = _default_starts('thesis_sim', tr, GRASPS)
        found = check_trajectory('thesis_sim', tr, ['mmr1', 'mmr2'], GRASPS, starts, model=stopped)
        assert found is not None
        assert 'joint_1' in found.what and 'beyond its limits' in found.what
        assert 4.0 < found.t < 8.0, found
        assert abs(abs(float(found.what.split()[2])) - math.pi) < 0.05, found
        names = ['mmr1', 'mmr2']
        assert check_trajectory('thesis_sim', tr, names, GRASPS, starts, model=shipped) is None


def test_another_heading_is_chosen_where_the_default_cannot_follow():
    stopped = _waist_stopped_at_pi()
    tr = _turn(math.pi / 2)
    starts, notes = feasible_start_placements(
        'thesis_sim', tr, ['mmr1', 'mmr2'], GRASPS, [None, None], model=stopped
    )
    default = start_headings(tr, [None, None], GRASPS)
    # mmr2 is turned by π, and says so; mmr1 keeps its default start.
    assert starts[0].heading_given == pytest.approx(default[0])
    turned = math.atan2(math.sin(default[1] + math.pi), math.cos(default[1] + math.pi))
    assert starts[1].heading_given == pytest.approx(turned)
    assert len(notes) == 1 and notes[0].startswith('mmr2: start platform turned by pi')
    assert 'joint_1' in notes[0]
    # And that start is feasible on the stopped model.
    assert check_robot(stopped, tr, 'mmr2', GRASPS[1], starts[1]) is None


def test_a_given_heading_is_kept_and_a_start_with_none_feasible_is_refused():
    stopped = _waist_stopped_at_pi()
    tr = _turn(math.pi / 2)
    default = start_headings(tr, [None, None], GRASPS)
    with pytest.raises(ValueError, match=r'mmr2: no start from which it can follow') as info:
        feasible_start_placements(
            'thesis_sim', tr, ['mmr1', 'mmr2'], GRASPS, default, model=stopped
        )
    # Each start it tried, with the instant and the limit.
    msg = str(info.value)
    assert 'default: mmr2 at t = ' in msg and 'arm folded: ' in msg
    assert 'turned by pi' not in msg  # a heading the scenario gives is not changed


def test_a_trajectory_faster_than_the_wheels_is_refused_by_rate():
    # 20 rad/s wheels of radius 1 m: an object moved 60 m in 2 s asks more of them.
    tr = trajectory_from_config(
        {
            'type': 'point_to_point',
            'start': [2.0, 0.5, 1.0, 0.0],
            'goal': [62.0, 0.5, 1.0, 0.0],
            'duration': 2.0,
        }
    )
    starts = _default_starts('thesis_sim', tr, GRASPS)
    found = check_trajectory('thesis_sim', tr, ['mmr1', 'mmr2'], GRASPS, starts)
    assert found is not None and 'wheel' in found.what and 'rad/s, beyond its limit' in found.what
    assert 0.0 < found.t < 1.0


def test_a_bad_step_is_refused():
    sc = Scenario.load(shipped_scenarios()['ch4_sim'])
    tr, grasps = sc.trajectory(), [r.grasp for r in sc.robots]
    starts = _default_starts('thesis_sim', tr, grasps)
    model = MMRModel.from_parameter_set('thesis_sim')
    with pytest.raises(ValueError, match='step must be a positive number'):
        check_robot(model, tr, 'mmr1', grasps[0], starts[0], step=0.0)


def test_the_footprint_is_the_chassis_the_wheels_and_the_casters():
    fp = platform_footprint('thesis_sim')
    # Box 2.8 x 1.8 centred at x = -1; wheels r = 1 m, 0.1 m wide at y = +-1; casters r = 0.3 m
    # at (-2, +-0.8) (mmr_description/config/thesis_sim.yaml).
    expected = [
        [-2.4, 0.4, -0.9, 0.9],
        [-1.0, 1.0, 0.95, 1.05],
        [-1.0, 1.0, -1.05, -0.95],
        [-2.3, -1.7, 0.5, 1.1],
        [-2.3, -1.7, -1.1, -0.5],
    ]
    np.testing.assert_allclose(fp, expected, atol=1e-12)
    at = lambda x, y, phi: _corners(fp, x, y, phi)  # noqa: E731
    # Side by side 3 m apart: wheel to wheel, 3 - 2 x 1.1 (the casters reach 1.1 m).
    assert _gap(at(0, 0, 0), at(0, 3, 0)) == pytest.approx(0.8)
    # Turned by pi about its own origin: B's casters now reach forward (x 1.7..2.3), beside A's
    # wheels (x -1..1), not facing them: the nearest pair across y is A's wheel and B's caster,
    # 1.9 - 1.05 (the larger of the two axes' separations; the separating axis bound).
    assert _gap(at(0, 0, 0), at(0, 3, math.pi)) == pytest.approx(0.85)
    # Nose to tail along x: A's wheels reach x = 1, B's box starts at 3.5 - 2.4 = 1.1.
    assert _gap(at(0, 0, 0), at(3.5, 0, 0)) == pytest.approx(0.1)
    # Overlapping by 0.6 m laterally: negative.
    assert _gap(at(0, 0, 0), at(0, 1.6, 0)) == pytest.approx(-0.6)
    # Diagonal, rotated by pi/4, clear of each other.
    assert _gap(at(0, 0, 0), at(5, 5, math.pi / 4)) > 2.0


def test_first_overlap_gives_the_first_instant_and_both_robots():
    fp = platform_footprint('thesis_sim')
    # mmr2 drives towards mmr1 along y at 1 m/s from 4.01 m: the gap 4.01 - 2.2 - t falls below
    # the clearance after 1.76 s (on the 0.05 s grid: first at 1.80 s).
    ts = [0.05 * k for k in range(100)]
    tracks = [[(t, 0.0, 0.0, 0.0) for t in ts], [(t, 0.0, 4.01 - t, 0.0) for t in ts]]
    hit = first_overlap(fp, ['mmr1', 'mmr2'], tracks)
    assert hit is not None and hit.robot == 'mmr1' and 'that of mmr2 overlap on the way' in hit.what
    assert hit.t == pytest.approx(1.8) and PLATFORM_CLEARANCE == 0.05
    assert first_overlap(fp, ['mmr1', 'mmr2'], [tracks[0], tracks[0][:1] * 0]) is None


def test_a_start_whose_platforms_overlap_is_replaced_and_said():
    # ch4_sim_3robots: with every robot's default start the footprints of mmr1 and mmr2 overlap
    # by 61 mm (PyBullet's bodies themselves are 103 mm apart: the footprint is the 2-D
    # rectangles around them, as a navigation footprint); mmr2 gets its platform turned by π.
    sc = Scenario.load(shipped_scenarios()['ch4_sim_3robots'])
    grasps, heads = [r.grasp for r in sc.robots], [r.heading for r in sc.robots]
    starts, notes = feasible_start_placements(
        sc.params, sc.trajectory(), sc.robot_names, grasps, heads
    )
    assert len(notes) == 1 and notes[0].startswith('mmr2: start platform turned by pi')
    assert (
        'default: mmr2 at t = 0.00 s: its platform and that of mmr1 overlap at the start'
        in (notes[0])
    )
    fp = platform_footprint(sc.params)
    for i in range(3):
        for j in range(i + 1, 3):
            gap = _gap(_corners(fp, *starts[i].base), _corners(fp, *starts[j].base))
            assert gap >= PLATFORM_CLEARANCE
    # The whole trajectory is clear from the chosen starts.
    assert check_trajectory(sc.params, sc.trajectory(), sc.robot_names, grasps, starts) is None


def test_a_team_with_no_start_that_keeps_the_platforms_apart_is_refused():
    # Ch. 7.4's profile with a 2 s ramp: mmr1's default start cannot follow (at 8.45 s), and
    # every start left to it overlaps mmr2's (before 2026-12-23 it started 0.6 m inside mmr2's
    # platform and the run blew up at once).
    tr = trajectory_from_config(
        {'type': 'velocity_ch7', 'start': [2.0, 0.5, 1.0, 0.0], 'duration': 12.0, 'ramp': 2.0}
    )
    with pytest.raises(ValueError, match='keeps their platforms apart') as info:
        feasible_start_placements('thesis_sim', tr, ['mmr1', 'mmr2'], GRASPS, [None, None])
    assert 'its platform and that of mmr2 overlap at the start' in str(info.value)
