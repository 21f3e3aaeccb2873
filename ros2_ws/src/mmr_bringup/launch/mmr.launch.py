# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Launch a scenario's graph on a full ROS 2 install — the same graph ``mmr run`` starts.

    ros2 launch mmr_bringup mmr.launch.py scenario:=ch4_sim [law:=computed_torque] \\
        [robots:=3] [duration:=10] [out:=runs/x] [backend:=sim|hw] [hw_config:=hw.yaml] \\
        [realtime:=false] [gui:=false] [record:=true]

The node list comes from ``mmr_bringup.graph.node_specs`` and the mode parameters from
``run_parameters`` (the functions ``mmr run`` uses), read from the same scenario file; the
effective scenario is written to ``<out>/scenario.yaml`` and every node loads it. Recording uses
``ros2 bag record`` (MCAP) into ``<out>/bag`` instead of the recorder node. The trajectory starts
as soon as every robot is up (``auto_start``).

ros2 launch is not on PyPI: this file is not exercised by the test suite (docs/launch.md).
"""

from datetime import datetime
from pathlib import Path

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

ARGUMENTS = (
    ('scenario', 'ch4_sim', 'scenario name (mmr list) or YAML file'),
    ('law', '', "control law (empty: the scenario's)"),
    ('robots', '', 'number of robots (ring-layout scenarios; empty: the scenario\'s)'),
    ('duration', '', "run length [s] (empty: the scenario's)"),
    ('out', '', 'output folder (empty: runs/<scenario>-<law>-<time>)'),
    ('backend', 'sim', 'sim | hw'),
    ('hw_config', '', 'hardware YAML for backend:=hw (docs/hw.md)'),
    ('realtime', 'false', 'pace the sim by the wall clock'),
    ('gui', 'false', 'PyBullet GUI'),
    ('record', 'true', 'record every mmr topic with ros2 bag'),
)


def _flag(value: str) -> bool:
    return value.strip().lower() in ('1', 'true', 'yes', 'on')


def _graph(context):
    from mmr_bringup.graph import (
        node_specs,
        run_parameters,
        scenario_path,
        write_effective_scenario,
    )
    from mmr_bringup.recorder import ros2_bag_record_command
    from mmr_control.scenario import Scenario

    arg = {name: LaunchConfiguration(name).perform(context) for name, _, _ in ARGUMENTS}
    scenario = Scenario.load(
        scenario_path(arg['scenario']),
        law=arg['law'] or None,
        robots=int(arg['robots']) if arg['robots'] else None,
        duration=float(arg['duration']) if arg['duration'] else None,
    )
    stamp = datetime.now().strftime('%Y%m%d-%H%M%S')
    out = Path(arg['out'] or f'runs/{scenario.name}-{scenario.law}-{stamp}')
    scenario_file = write_effective_scenario(scenario, out)
    backend = arg['backend']
    specs = node_specs(scenario, scenario_file, backend=backend, hw_config=arg['hw_config'] or None)
    extra = run_parameters(backend, _flag(arg['realtime']), _flag(arg['gui']), auto_start=True)
    actions = [
        Node(
            package=s.package,
            executable=s.executable,
            name=s.name,
            namespace=s.namespace,
            parameters=[dict(s.parameters, **extra.get(s.executable, {}))],
            output='screen',
        )
        for s in specs
    ]
    if _flag(arg['record']):
        cmd = ros2_bag_record_command(out / 'bag', None, use_sim_time=backend == 'sim')
        actions.append(ExecuteProcess(cmd=cmd, output='screen'))
    return actions


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription(
        [DeclareLaunchArgument(n, default_value=d, description=h) for n, d, h in ARGUMENTS]
        + [OpaqueFunction(function=_graph)]
    )
