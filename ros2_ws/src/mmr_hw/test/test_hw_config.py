# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Resolution of the hw node's configuration (mmr_hw.hw_config): precedence of explicit
parameters over the config file over defaults, the scenario's owned values, and one-line errors
naming the parameter."""

import pytest
import yaml

from mmr_control.scenario import Scenario
from mmr_description import parameters
from mmr_hw.errors import ConfigError
from mmr_hw.hw_config import load_config_file, resolve, scenario_facts

SCENARIO = 'ros2_ws/src/mmr_bringup/scenarios/ch4_exp.yaml'
CFG = {
    'base_port': '/dev/xbee',
    'base_rate': 25.0,
    'robots': {
        'mmr1': {'dynamixel_port': '/dev/dxl1', 'base_address': '0x0013A20040000001'},
        'mmr2': {
            'dynamixel_port': '/dev/dxl2',
            'base_address': 0x0013A20040000002,  # unquoted in YAML: an int
            'base_rate': 30,
        },
    },
}


@pytest.fixture(scope='module')
def facts():
    return scenario_facts(Scenario.load(SCENARIO))


def test_scenario_gives_robots_geometry_and_rate(facts):
    cfg = resolve({}, CFG, facts)
    wheel = parameters('mob_ets')['wheel']  # mmr_description, the controllers' model
    assert [r.name for r in cfg.robots] == ['mmr1', 'mmr2']
    assert cfg.control_rate == pytest.approx(200.0)  # ch4_exp control period 5 ms
    for r in cfg.robots:
        assert r['wheel_radius'] == wheel['radius']
        assert r['wheel_separation'] == 2 * wheel['half_track']
    # Robot value > config default > declared default; YAML int address -> hex string.
    assert cfg.robots[0]['base_rate'] == 25.0 and cfg.robots[1]['base_rate'] == 30.0
    assert cfg.robots[1]['base_address'] == '0x0013a20040000002'
    assert cfg.robots[0]['dynamixel_baud'] == 1_000_000
    assert cfg.sources['mmr2.base_rate'].endswith('robots.mmr2')
    # The start pose is the sim's: the platforms are on opposite sides of the object start.
    y = [r['initial_pose'][1] for r in cfg.robots]
    assert y[0] < -0.1 < 0.0 < y[1]


def test_explicit_parameters_win(facts):
    cfg = resolve({'base_rate': 40.0, 'mmr2.dynamixel_port': '/dev/other'}, CFG, facts)
    assert [r['base_rate'] for r in cfg.robots] == [40.0, 40.0]
    assert cfg.robots[1]['dynamixel_port'] == '/dev/other'
    assert cfg.sources['mmr1.base_rate'] == 'parameter'


@pytest.mark.parametrize(
    ('explicit', 'match'),
    [
        ({'wheel_radius': 0.1}, r'mmr1\.wheel_radius=0\.1 \(parameter\) conflicts'),
        ({'control_rate': 100.0}, r'control_rate=100\.0 .*conflicts'),
        ({'robot_name': 'mmr7'}, r'robot_name=.*do not set robot_name'),
        ({'dynamixel_port': '/dev/same'}, r'mmr2\.dynamixel_port=.*also the bus of mmr1'),
        ({'mmr2.xbee_api_mode': 1}, r'mmr2\.xbee_api_mode=1: mmr1 shares the host radio'),
        ({'mmr3.base_rate': 1.0}, r'mmr3\.base_rate: no robot'),
        ({'mmr1.servo_ids': [1, 2, 3]}, r'mmr1\.joint_names=.*2 wheel joints'),
        ({'base_rate': 'fast'}, r'base_rate=.fast. \(parameter\): must be a number'),
        ({'base_rate': 500.0}, r'mmr1\.base_rate=500\.0 .*<= control_rate 200'),
    ],
)
def test_conflicts_and_bad_values_name_the_parameter(facts, explicit, match):
    with pytest.raises(ConfigError, match=match) as exc:
        resolve(explicit, CFG, facts)
    assert '\n' not in str(exc.value)


def test_same_value_as_the_scenario_is_accepted(facts):
    cfg = resolve({'wheel_radius': parameters('mob_ets')['wheel']['radius']}, CFG, facts)
    assert cfg.sources['mmr1.wheel_radius'] == 'scenario'


def test_without_scenario_the_single_robot_needs_its_geometry():
    explicit = {'dynamixel_port': '/dev/a', 'base_port': '/dev/b'}
    with pytest.raises(ConfigError, match=r'^parameter wheel_radius=None \(default\): required'):
        resolve(explicit)
    cfg = resolve(dict(explicit, wheel_radius=0.1, wheel_separation=0.5, robot_name='mmr4'))
    assert [r.name for r in cfg.robots] == ['mmr4'] and cfg.grasps is None


def test_config_file_keys_are_checked(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump({'robots': {'mmr1': {'dynamixel_prot': '/dev/x'}}}))
    with pytest.raises(ConfigError, match=r"robots\.mmr1: unknown key\(s\) \['dynamixel_prot'\]"):
        load_config_file(bad)
    with pytest.raises(ConfigError, match='no such file'):
        load_config_file(tmp_path / 'missing.yaml')
    good = tmp_path / 'good.yaml'
    good.write_text(yaml.safe_dump(CFG))
    assert load_config_file(good)['robots']['mmr2']['base_rate'] == 30
