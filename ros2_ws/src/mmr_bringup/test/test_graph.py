# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The graph of a run, as data: the same for ``mmr run`` and the launch file."""

import ast
import pathlib

import pytest
import yaml

from mmr_bringup.graph import (
    NodeSpec,
    node_specs,
    run_parameters,
    scenario_path,
    write_effective_scenario,
)
from mmr_control.scenario import Scenario

HERE = pathlib.Path(__file__).resolve().parent
LAUNCH = HERE.parent / 'launch' / 'mmr.launch.py'


def test_one_controller_per_robot_in_its_namespace(tmp_path):
    sc = Scenario.load(scenario_path('ch4_sim_3robots'))
    path = write_effective_scenario(sc, tmp_path)
    specs = node_specs(sc, path, bag=tmp_path / 'bag')
    labels = [s.label() for s in specs]
    assert labels == [
        'sim',
        'coordinator',
        'mmr1/controller',
        'mmr2/controller',
        'mmr3/controller',
        'recorder',
    ]
    for s in specs:
        # Every node reads the one effective scenario file.
        if s.executable != 'recorder':
            assert s.parameters['scenario_file'] == str(path.resolve())
    assert specs[2].parameters['robot'] == 'mmr1' and specs[2].namespace == '/mmr1'
    # The sim owns /clock; the others follow it.
    assert 'use_sim_time' not in specs[0].parameters
    assert specs[1].parameters['use_sim_time'] is True
    # The file on disk reloads to the same scenario (overrides baked in).
    back = Scenario.load(path)
    assert back.robots == sc.robots and back.law == sc.law


def test_hw_backend_runs_on_timers_and_wall_time(tmp_path):
    sc = Scenario.load(scenario_path('ch4_exp'))
    path = write_effective_scenario(sc, tmp_path)
    specs = node_specs(sc, path, backend='hw', hw_config=tmp_path / 'hw.yaml')
    assert specs[0].executable == 'hw'
    assert specs[0].parameters['config_file'] == str((tmp_path / 'hw.yaml').resolve())
    assert all(s.parameters.get('use_sim_time') is False for s in specs[1:])
    extra = run_parameters('hw')
    assert extra['controller']['trigger'] == extra['coordinator']['trigger'] == 'timer'
    assert run_parameters('sim')['controller']['trigger'] == 'lockstep'
    with pytest.raises(ValueError, match="backend must be one of"):
        node_specs(sc, path, backend='gazebo')


def test_ros_args_are_what_ros2_run_takes():
    spec = NodeSpec(
        'mmr_control',
        'controller',
        'controller',
        '/mmr2',
        {'robot': 'mmr2', 'use_sim_time': True, 'gains': [1.0, 2.5]},
    )
    assert spec.ros_args() == [
        '--ros-args',
        '-r',
        '__node:=controller',
        '-r',
        '__ns:=/mmr2',
        '-p',
        'robot:=mmr2',
        '-p',
        'use_sim_time:=true',
        '-p',
        'gains:=[1.0, 2.5]',
    ]
    # Values are YAML, as ros2 parses them.
    assert yaml.safe_load('[1.0, 2.5]') == [1.0, 2.5]


def test_unknown_scenario_name_lists_the_shipped_ones():
    with pytest.raises(FileNotFoundError, match=r"no scenario 'ch9'.*ch4_sim"):
        scenario_path('ch9')


def test_launch_file_builds_the_graph_from_the_same_functions():
    # ros2 launch is not installable here, so the launch file is checked for what it calls: the
    # graph and its parameters come from mmr_bringup.graph, the bag from the recorder's command.
    tree = ast.parse(LAUNCH.read_text())
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    assert {
        'node_specs',
        'run_parameters',
        'write_effective_scenario',
        'ros2_bag_record_command',
        'Scenario',
    } <= names
    funcs = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert 'generate_launch_description' in funcs
