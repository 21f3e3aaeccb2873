# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Resolution of the hw node's configuration (mmr_hw.hw_config): precedence of explicit
parameters over the config file over defaults, the run's owned values (robots, params ->
mmr_description geometry, control_rate, grasps), and one-line errors naming the parameter."""

import pytest
import yaml

from mmr_description import ACTUATED_JOINTS, parameters
from mmr_hw.errors import ConfigError
from mmr_hw.hw_config import description_facts, load_config_file, resolve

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


#: What the run's bringup gives the node (ch4_exp: two mob_ets robots, 5 ms control period).
RUN = {'robots': ['mmr1', 'mmr2'], 'params': 'mob_ets', 'control_rate': 200.0}


@pytest.fixture(scope='module')
def run():
    return dict(RUN)


def test_run_gives_robots_geometry_and_rate(run):
    poses = {'mmr1.initial_pose': [0.5, -0.4, 1.5], 'mmr2.initial_pose': [0.5, 0.4, -1.5]}
    grasps = [0.0, -0.3, 0.0, 0.0, 0.0, 1.57, 0.0, 0.3, 0.0, 0.0, 0.0, -1.57]
    cfg = resolve(dict(run, grasps=grasps, **poses), CFG)
    wheel = parameters('mob_ets')['wheel']  # mmr_description, the controllers' model
    assert [r.name for r in cfg.robots] == ['mmr1', 'mmr2']
    assert cfg.control_rate == pytest.approx(200.0) and cfg.params == 'mob_ets'
    for r in cfg.robots:
        assert r['wheel_radius'] == wheel['radius']
        assert r['wheel_separation'] == 2 * wheel['half_track']
        assert r['joint_names'] == list(ACTUATED_JOINTS)
    assert cfg.sources['mmr1.wheel_radius'] == 'params'
    # Robot value > config default > declared default; YAML int address -> hex string.
    assert cfg.robots[0]['base_rate'] == 25.0 and cfg.robots[1]['base_rate'] == 30.0
    assert cfg.robots[1]['base_address'] == '0x0013a20040000002'
    assert cfg.robots[0]['dynamixel_baud'] == 1_000_000
    assert cfg.sources['mmr2.base_rate'].endswith('robots.mmr2')
    # The start placement is the run's, per robot; the grasps are split 6 per robot, in order.
    assert [r['initial_pose'] for r in cfg.robots] == [
        poses['mmr1.initial_pose'],
        poses['mmr2.initial_pose'],
    ]
    assert cfg.grasps == (tuple(grasps[:6]), tuple(grasps[6:]))
    # Without initial_pose the platform starts at the origin (no scenario is read any more).
    assert resolve(run, CFG).robots[0]['initial_pose'] == [0.0, 0.0, 0.0]


def test_description_facts_are_mmr_description():
    wheel = parameters('thesis_sim')['wheel']
    f = description_facts('thesis_sim')
    assert f['wheel_radius'] == wheel['radius']
    assert f['wheel_separation'] == 2 * wheel['half_track']
    with pytest.raises(ConfigError, match=r"^parameter params='lab' \(parameter\): unknown"):
        description_facts('lab')


def test_explicit_parameters_win(run):
    cfg = resolve(dict(run, base_rate=40.0, **{'mmr2.dynamixel_port': '/dev/other'}), CFG)
    assert [r['base_rate'] for r in cfg.robots] == [40.0, 40.0]
    assert cfg.robots[1]['dynamixel_port'] == '/dev/other'
    assert cfg.sources['mmr1.base_rate'] == 'parameter'


@pytest.mark.parametrize(
    ('explicit', 'match'),
    [
        ({'wheel_radius': 0.1}, r'mmr1\.wheel_radius=0\.1 \(parameter\) conflicts with params'),
        ({'mmr2.joint_names': ['a'] * 6}, r'mmr2\.joint_names=.*conflicts with params mob_ets'),
        ({'robot_name': 'mmr7'}, r'robot_name=.*do not set robot_name'),
        ({'params': 'lab'}, r"params='lab' \(parameter\): unknown parameter set"),
        ({'grasps': [0.0] * 6}, r'grasps=<6 numbers> .*need 6 per robot .*2 robot'),
        ({'robots': ['mmr1', 'mmr1']}, r'robots=.*distinct'),
        ({'dynamixel_port': '/dev/same'}, r'mmr2\.dynamixel_port=.*also the bus of mmr1'),
        ({'mmr2.xbee_api_mode': 1}, r'mmr2\.xbee_api_mode=1: mmr1 shares the host radio'),
        ({'mmr3.base_rate': 1.0}, r'mmr3\.base_rate: no robot'),
        ({'mmr2.wheel_command': 'torque'}, r"mmr2\.wheel_command=.*'velocity' or 'admittance'"),
        ({'mmr1.servo_ids': [1, 2, 3]}, r'mmr1\.joint_names=.*2 wheel joints'),
        ({'base_rate': 'fast'}, r'base_rate=.fast. \(parameter\): must be a number'),
        ({'base_rate': 500.0}, r'mmr1\.base_rate=500\.0 .*<= control_rate 200'),
    ],
)
def test_conflicts_and_bad_values_name_the_parameter(run, explicit, match):
    with pytest.raises(ConfigError, match=match) as exc:
        resolve(dict(run, **explicit), CFG)
    assert '\n' not in str(exc.value)


@pytest.mark.parametrize(
    ('config', 'drop', 'match'),
    [
        # A config file written for another geometry or rate than the run's is refused.
        (dict(CFG, wheel_radius=0.1), None, r'mmr1\.wheel_radius=0\.1 \(config_file\) conflicts'),
        (
            dict(CFG, control_rate=100.0),
            None,
            r"control_rate=100\.0 \(config_file\) conflicts with the run's",
        ),
        # With robots, the run's params and control_rate are required (no silent default).
        (CFG, 'params', r'^parameter params: required with robots'),
        (CFG, 'control_rate', r'^parameter control_rate: required with robots'),
    ],
)
def test_run_owned_values_are_refused_or_required(run, config, drop, match):
    explicit = {k: v for k, v in run.items() if k != drop}
    with pytest.raises(ConfigError, match=match):
        resolve(explicit, config)


def test_same_value_as_the_run_is_accepted(run):
    wheel = parameters('mob_ets')['wheel']
    cfg = resolve(dict(run, wheel_radius=wheel['radius']), dict(CFG, control_rate=200))
    assert cfg.sources['mmr1.wheel_radius'] == 'params'
    assert cfg.control_rate == 200.0
    # Robots of the config file that are not in the run are ignored (one lab file, many runs).
    assert [r.name for r in resolve(dict(run, robots=['mmr2']), CFG).robots] == ['mmr2']


def test_without_scenario_the_single_robot_needs_its_geometry():
    explicit = {'dynamixel_port': '/dev/a', 'base_port': '/dev/b'}
    with pytest.raises(ConfigError, match=r'^parameter wheel_radius=None \(default\): required'):
        resolve(explicit)
    cfg = resolve(dict(explicit, wheel_radius=0.1, wheel_separation=0.5, robot_name='mmr4'))
    assert [r.name for r in cfg.robots] == ['mmr4'] and cfg.grasps is None
    # A single robot may take its geometry from a parameter set too.
    cfg = resolve(dict(explicit, params='mob_ets'))
    assert cfg.robots[0]['wheel_radius'] == parameters('mob_ets')['wheel']['radius']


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
