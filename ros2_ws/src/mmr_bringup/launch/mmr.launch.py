# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Launch a scenario's graph on a full ROS 2 install — the same graph ``mmr run`` starts.

    ros2 launch mmr_bringup mmr.launch.py scenario:=ch4_sim [law:=computed_torque] \\
        [robots:=3] [duration:=10] [out:=runs/x] [backend:=sim|hw] [hw_config:=hw.yaml] \\
        [realtime:=false] [rt_priority:=5] [gui:=false] [record:=true]

The node list and every node's parameters come from ``mmr_bringup.graph.node_specs`` (the
function ``mmr run`` uses): the scenario is resolved once into ``<out>/params.yaml`` (and the
sim's ``<out>/world.yaml``), which every node is given; ``<out>/scenario.yaml`` records what was
authored. Recording uses
``ros2 bag record`` (MCAP) into ``<out>/bag`` instead of the recorder node. The trajectory starts
as soon as every robot is up (``auto_start``), and the launch ends when it is over: the
coordinator exits then (``shutdown_when_finished``) and its exit shuts the launch down.

ros2 launch is not on PyPI: this file is not exercised by the test suite (docs/launch.md).
"""

from datetime import datetime
from pathlib import Path

from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    EmitEvent,
    ExecuteProcess,
    OpaqueFunction,
    RegisterEventHandler,
)
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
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
    (
        'rt_priority',
        '',
        'SCHED_RR priority 1..99 of the control loop (sim, coordinator, controllers, hw node) '
        'where the user may, 0 for none (empty: 5 with realtime:=true on the sim, else 0)',
    ),
    ('gui', 'false', 'PyBullet GUI'),
    ('record', 'true', 'record every mmr topic with ros2 bag'),
)


def _flag(value: str) -> bool:
    return value.strip().lower() in ('1', 'true', 'yes', 'on')


class RunFailed(RuntimeError):
    """A node of the run failed."""


def _on_exit(event, _context):
    """A node that fails ends the launch, loudly and with a non-zero exit code: ros2 launch
    exits 0 whatever its processes return, unless an event handler raises; it then logs
    "Caught exception in launch", shuts every node down (SIGINT) and exits 1."""
    if event.returncode in (0, -2, -15):  # finished, or stopped by the launch's own shutdown
        return None
    raise RunFailed(f'mmr: {event.action.name} exited with code {event.returncode}: the run failed')


def _graph(context):
    from mmr_bringup.graph import (
        OBSERVERS,
        loop_priority,
        node_specs,
        scenario_path,
        write_run_files,
    )
    from mmr_bringup.recorder import ros2_bag_record_command
    from mmr_control.scenario import Scenario
    from mmr_ros.rt_priority import RT_PRIORITY_ENV

    arg = {name: LaunchConfiguration(name).perform(context) for name, _, _ in ARGUMENTS}
    scenario = Scenario.load(
        scenario_path(arg['scenario']),
        law=arg['law'] or None,
        robots=int(arg['robots']) if arg['robots'] else None,
        duration=float(arg['duration']) if arg['duration'] else None,
    )
    stamp = datetime.now().strftime('%Y%m%d-%H%M%S')
    out = Path(arg['out'] or f'runs/{scenario.name}-{scenario.law}-{stamp}')
    backend = arg['backend']
    asked = int(arg['rt_priority']) if arg['rt_priority'].strip() else None
    rt_priority = loop_priority(_flag(arg['realtime']), backend, asked)
    out.mkdir(parents=True, exist_ok=True)
    specs, params_file = write_run_files(
        scenario,
        out,
        lambda world_file: node_specs(
            scenario,
            backend,
            hw_config=arg['hw_config'] or None,
            realtime=_flag(arg['realtime']),
            gui=_flag(arg['gui']),
            auto_start=True,
            world_file=world_file,
            shutdown_when_finished=True,
        ),
    )
    actions, coordinator = [], None
    for s in specs:
        node = Node(
            package=s.package,
            executable=s.executable,
            name=s.name,
            namespace=s.namespace,
            parameters=[str(params_file.resolve())],
            output='screen',
            # The control loop's nodes take the real-time class themselves (mmr_ros.node_main).
            additional_env=(
                {RT_PRIORITY_ENV: str(rt_priority)}
                if rt_priority and s.executable not in OBSERVERS
                else None
            ),
        )
        actions.append(node)
        actions.append(RegisterEventHandler(OnProcessExit(target_action=node, on_exit=_on_exit)))
        if s.executable == 'coordinator':
            coordinator = node
    # The run ends with the trajectory: the coordinator exits once it is over
    # (shutdown_when_finished), and its exit, or any crash of it, shuts the launch down
    # (SIGINT to every node: the hw node's safe shutdown, the bag closed).
    if coordinator is not None:  # (a formation run has a leader instead)
        actions.append(
            RegisterEventHandler(
                OnProcessExit(
                    target_action=coordinator,
                    on_exit=[EmitEvent(event=Shutdown(reason='the coordinator ended the run'))],
                )
            )
        )
    if _flag(arg['record']):
        cmd = ros2_bag_record_command(out / 'bag', None, use_sim_time=backend == 'sim')
        actions.append(ExecuteProcess(cmd=cmd, output='screen'))
    return actions


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription(
        [DeclareLaunchArgument(n, default_value=d, description=h) for n, d, h in ARGUMENTS]
        + [OpaqueFunction(function=_graph)]
    )
