# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""A run that starts in motion (``world.start_in_motion``): the simulated team already moves
as the trajectory asks at t = 0, consistently (grasps, rolling wheels), in real PyBullet."""

import copy

import numpy as np
import pytest

from mmr_bringup.graph import node_specs, placements, scenario_path, sim_world
from mmr_control.scenario import Scenario, ScenarioError
from mmr_sim.config import WorldConfig
from mmr_sim.world import SimWorld


def _ch7(in_motion=True) -> Scenario:
    sc = Scenario.load(scenario_path('ch7_sim'))
    d = sc.to_dict()
    d['world'] = dict(d['world'], start_in_motion=in_motion)
    return Scenario.from_dict(d, source='ch7_sim in motion')


def test_the_team_starts_moving_as_the_trajectory_asks():
    sc = _ch7()
    world = sim_world(sc, placements(sc))
    # The printed x_od'(0) of Ch. 7.4: 1 m/s along +y, 1.01 rad/s of yaw.
    np.testing.assert_allclose(world['object']['twist'], [0, 1, 0, 0, 0, 1.01], atol=1e-12)
    sim = SimWorld(WorldConfig.from_world_file(world, sc.control_period, 1e-3))
    try:
        c = sim._c
        v_o, w_o = (np.array(a) for a in c.getBaseVelocity(sim._object))
        p_o = np.array(c.getBasePositionAndOrientation(sim._object)[0])
        np.testing.assert_allclose(w_o, [0, 0, 1.01], atol=1e-12)
        for r in sim.robots:
            # Every hand moves with the object's point where it is ...
            s = c.getLinkState(r.body, r.grasp_link, computeLinkVelocity=1)
            p, v, w = (np.array(s[i]) for i in (0, 6, 7))
            np.testing.assert_allclose(v, v_o + np.cross(w_o, p - p_o), atol=1e-9)
            np.testing.assert_allclose(w, w_o, atol=1e-9)
            # ... the platform moves (this robot's platform: metres per second) ...
            assert np.linalg.norm(c.getBaseVelocity(r.body)[0]) > 1.0
            # ... and its driven wheels roll: the contact point (radius 1 m below the axle)
            # does not slide.
            for link in r.wheels:
                s = c.getLinkState(r.body, link, computeLinkVelocity=1)
                v_c = np.array(s[6]) + np.cross(np.array(s[7]), [0.0, 0.0, -1.0])
                np.testing.assert_allclose(v_c, 0.0, atol=1e-9)
        # The grasps hold in the first physics steps without a torque (an inconsistent start
        # would open them at the relative speed: millimetres per millisecond).
        for _ in range(5):
            sim.step_physics_only(1)
        sim._state = None
        assert sim.state().grasp_error < 1e-4
    finally:
        sim.close()


def test_at_rest_by_default_and_the_flag_is_checked():
    sc = _ch7(in_motion=False)
    world = sim_world(sc, placements(sc))
    assert 'twist' not in world['object']
    assert all('base_velocity' not in r for r in world['robots'])
    bad = _ch7()
    d = bad.to_dict()
    d['world'] = dict(d['world'], start_in_motion='yes')
    bad = Scenario.from_dict(d, source='bad')
    with pytest.raises(ScenarioError, match='world.start_in_motion: expected true or false'):
        sim_world(bad, placements(bad))


def test_the_hardware_starts_at_rest():
    with pytest.raises(ScenarioError, match='start at rest on the hardware'):
        node_specs(_ch7(), backend='hw')


def test_the_sim_refuses_velocities_without_a_solved_start():
    sc = _ch7()
    world = copy.deepcopy(sim_world(sc, placements(sc)))
    del world['robots'][0]['joint_velocities']
    with pytest.raises(ValueError, match='"base_velocity" and "joint_velocities" go together'):
        WorldConfig.from_world_file(world, sc.control_period, 1e-3)
    world = sim_world(sc, placements(sc))
    world['robots'][0]['joint_velocities'] = [0.0] * 5
    sim_cfg = WorldConfig.from_world_file(world, sc.control_period, 1e-3)
    with pytest.raises(ValueError, match='expected 6 rates'):
        SimWorld(sim_cfg)
