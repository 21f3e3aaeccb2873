# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The node graph of one run, as data: which executables, in which namespaces, with which
parameters. The scenario is resolved here, once: every node's parameters (``params.yaml``, a
``ros__parameters`` section per node), the sim's world (``world.yaml``) and the start placement
(:mod:`mmr_control.placement`). No node opens the scenario file. ``mmr run`` starts these as
processes; the launch file turns the same list into ``launch_ros`` Nodes, so both start exactly
the same graph with the same parameters.
"""

from __future__ import annotations

import copy
import importlib.resources
import math
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from mmr_control.formation_config import FormationConfigError, FormationScenario
from mmr_control.placement import Placement, feasible_start_placements, start_velocities
from mmr_control.scenario import Scenario, ScenarioError
from mmr_description import LINKS
from mmr_ros.param_spec import load_spec
from mmr_sim.config import rt_priority_error

__all__ = [
    'BACKENDS',
    'STARTUP_TIMEOUT',
    'NodeSpec',
    'formation_node_specs',
    'node_specs',
    'placements',
    'sim_world',
    'write_effective_scenario',
    'write_run_files',
    'scenario_path',
]

#: The two interchangeable robot backends (same topics, docs/topics.md).
BACKENDS = ('sim', 'hw')
#: Wall seconds the graph may take to come up (the sim holds step 0 that long) [s].
STARTUP_TIMEOUT = 60.0
#: Team stop of a transport run (the robots hold one object; the sim's ``team_stop_misses``):
#: in lockstep after this many steps in a row without a robot's command (each one already
#: waited the sim's command timeout, 0.5 s of wall time) ...
TEAM_STOP_LOCKSTEP_MISSES = 4
#: ... in real time once a robot's command has been missing this long [s] (the sim holds a
#: command that long).
TEAM_STOP_REALTIME_S = 0.5


#: The SCHED_RR priority the control loop's nodes (sim, coordinator, controllers) take in a
#: real-time sim run (``mmr run --rt-priority``, the launch file's ``rt_priority``; the nodes
#: take it themselves: mmr_ros.rt_priority.take_rt_priority), below the lab twin's
#: (mmr_sim.twin.RT_PRIORITY). Measured on this 2-core machine (docs/sim.md "Real time"):
#: ch4_exp_lab at 15 ms in real time, recorded, failed 5 of 10 runs at normal priority (its
#: commands missed 5-8 of the first 43 periods, or its periods began over 15 ms late), and ran
#: through 8 of 8 at this one.
RT_PRIORITY = 5
#: The nodes that watch the control loop and are not in it: they stay at normal priority.
OBSERVERS = ('recorder', 'live_view', 'state_publisher')


def loop_priority(realtime: bool, backend: str, asked: int | None = None) -> int:
    """The SCHED_RR priority of a run's control loop: ``asked`` (0..99), else
    :data:`RT_PRIORITY` in real time against the sim, else 0 (lockstep needs none; on the hw
    backend the lab twin shares this machine's two cores with the graph: with the loop at
    priority 5 beside it, the twin fell 121 ms behind and failed the run). Raises ValueError."""
    if asked is None:
        return RT_PRIORITY if realtime and backend == 'sim' else 0
    # The twin's priority and this one: one range check (mmr_sim.config).
    bad = rt_priority_error(asked) if type(asked) is int else f'{asked!r}: 0 (none) or 1..99'
    if bad is not None:
        raise ValueError(bad)
    if asked and not (realtime or backend == 'hw'):
        raise ValueError('is for a run in real time (--realtime, or --backend hw)')
    return asked


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph: ``ros2 run <package> <executable> --ros-args ...``."""

    package: str
    executable: str
    name: str
    namespace: str = '/'
    parameters: dict[str, Any] = field(default_factory=dict)

    def ros_args(self, params_file: Path | None = None) -> list[str]:
        """The ``--ros-args`` part of the command line: name, namespace and the parameters (the
        run's ``params.yaml``, or ``-p`` for each value without one)."""
        args = ['--ros-args', '-r', f'__node:={self.name}', '-r', f'__ns:={self.namespace}']
        if params_file is not None:
            return args + ['--params-file', str(params_file)]
        for key, value in self.parameters.items():
            args += ['-p', f'{key}:={_param_literal(value)}']
        return args

    def fqn(self) -> str:
        """The node's fully qualified name, e.g. ``/mmr1/controller`` (its params.yaml key)."""
        return f'{self.namespace.rstrip("/")}/{self.name}'

    def label(self) -> str:
        return f'{self.namespace.rstrip("/")}/{self.name}'.lstrip('/') or self.name


def _param_literal(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return value
    return yaml.safe_dump(value, default_flow_style=True).strip()


def scenario_path(name_or_path: str) -> Path:
    """A scenario file from a path, or a shipped scenario by name (``mmr list``)."""
    p = Path(name_or_path)
    if p.suffix in ('.yaml', '.yml') or p.exists():
        return p
    from mmr_bringup.scenarios import shipped_scenarios

    shipped = shipped_scenarios()
    if name_or_path not in shipped:
        raise FileNotFoundError(
            f'no scenario {name_or_path!r}: not a file, and not one of the shipped scenarios '
            f'({", ".join(sorted(shipped))}); `mmr list` prints them'
        )
    return shipped[name_or_path]


def write_effective_scenario(scenario: Scenario | FormationScenario, out_dir: Path) -> Path:
    """Write the scenario with its overrides applied to ``out_dir/scenario.yaml``.

    What was authored, with the ``mmr run`` overrides baked in; no node reads it (the nodes run
    from ``params.yaml``, :func:`write_run_files`), the report does.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / 'scenario.yaml'
    _write_yaml(path, scenario.to_dict())
    return path


def _gains(gains: Mapping[str, Any]) -> dict[str, Any]:
    """``gains.<name>`` parameters, numbers as doubles (ROS parameters are typed)."""
    out = {}
    for k, v in gains.items():
        out[f'gains.{k}'] = [float(x) for x in v] if isinstance(v, list | tuple) else float(v)
    return out


def _trajectory(config: Mapping[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in config.items():
        if k == 'type':
            out['trajectory.type'] = str(v)
        elif isinstance(v, list | tuple):
            out[f'trajectory.{k}'] = [float(x) for x in v]
        else:
            out[f'trajectory.{k}'] = float(v)
    return out


def _scales(truth: Mapping[str, Any], kind: str, robot: str) -> list[float]:
    """Per-link scales of one robot (``<robot>/<link>`` winning over ``<link>``), LINKS order."""
    table = truth.get(kind) or {}
    if not any(k in table for link in LINKS for k in (link, f'{robot}/{link}')):
        return []
    return [float(table.get(f'{robot}/{link}', table.get(link, 1.0))) for link in LINKS]


#: The last scenario :func:`placements` solved and its starts (a run's world and its hw node
#: both need them: solved and said once).
_LAST_PLACEMENTS: tuple[Scenario, list[Placement]] | None = None


def placements(scenario: Scenario) -> list[Placement]:
    """Every robot's start (platform pose, arm angles) for the scenario: the one solve, checked
    along the whole trajectory (joint limits, rates, singularity, the platforms' footprints:
    mmr_control.feasibility). A robot whose default start cannot follow gets another stance or
    heading where one can, said on stderr; where none can, ValueError names the robot, the
    instant and the limit. The scenario is frozen: asked again for the same one, the same
    starts (solved once)."""
    global _LAST_PLACEMENTS
    if _LAST_PLACEMENTS is not None and _LAST_PLACEMENTS[0] is scenario:
        return list(_LAST_PLACEMENTS[1])
    chosen, notes = feasible_start_placements(
        scenario.params,
        scenario.trajectory(),
        scenario.robot_names,
        [r.grasp for r in scenario.robots],
        [r.heading for r in scenario.robots],
    )
    for note in notes:
        print(f'mmr: start of {note}', file=sys.stderr)
    _LAST_PLACEMENTS = (scenario, chosen)
    return list(chosen)


def sim_world(scenario: Scenario, starts: list[Placement]) -> dict[str, Any]:
    """The sim's world (``mmr_sim`` ``WorldConfig.from_dict``, docs/sim.md) of a scenario.

    The robots are given with their grasp and their solved start (:func:`placements`); timing
    is not in the world (the sim's ``control_period`` and ``physics_rate_hz`` parameters).
    """
    world = copy.deepcopy(dict(scenario.world))
    in_motion = world.pop('start_in_motion', False)
    if not isinstance(in_motion, bool):
        raise ScenarioError(
            f'{scenario.source}: world.start_in_motion: expected true or false, got {in_motion!r}'
        )
    world['params'] = scenario.params
    world['object'] = {'pose': scenario.object_start_pose()}
    world['robots'] = [
        {'name': r.name, 'grasp': list(r.grasp), 'base': list(p.base), 'q_arm': list(p.q_arm)}
        for r, p in zip(scenario.robots, starts, strict=True)
    ]
    if in_motion:
        # The team already moving as the trajectory asks at t = 0 (docs/scenarios.md).
        twist, robots = start_velocities(
            scenario.params, scenario.trajectory(), [r.grasp for r in scenario.robots], starts
        )
        world['object']['twist'] = twist
        for entry, (base_velocity, rates) in zip(world['robots'], robots, strict=True):
            entry['base_velocity'] = base_velocity
            entry['joint_velocities'] = rates
    return world


def _sim_spec(
    params: str,
    robots: int,
    period: float,
    world_file: Path | None,
    realtime: bool,
    gui: bool,
    command_timeout: float | None,
    truth_frames: bool = False,
    team_stop: bool = False,
) -> NodeSpec:
    """The ``sim`` node of any run: its world in ``world_file``, the run's timing and mode."""
    return NodeSpec(
        'mmr_sim',
        'sim',
        'sim',
        '/',
        {
            'world_file': '' if world_file is None else str(Path(world_file).resolve()),
            'params': params,
            'robots': robots,
            'control_period': period,
            'mode': 'realtime' if realtime else 'lockstep',
            'gui': gui,
            'startup_timeout': STARTUP_TIMEOUT,
            **({} if command_timeout is None else {'command_timeout': command_timeout}),
            **({'truth_frames': True} if truth_frames else {}),
            'team_stop_misses': _team_stop_misses(period, realtime) if team_stop else 0,
        },
    )


def _team_stop_misses(period: float, realtime: bool) -> int:
    """The sim's ``team_stop_misses`` of a transport run (:data:`TEAM_STOP_LOCKSTEP_MISSES`,
    :data:`TEAM_STOP_REALTIME_S`)."""
    if not realtime:
        return TEAM_STOP_LOCKSTEP_MISSES
    return max(1, math.ceil(TEAM_STOP_REALTIME_S / period - 1e-9))


def node_specs(
    scenario: Scenario | FormationScenario,
    backend: str = 'sim',
    bag: Path | None = None,
    hw_config: Path | None = None,
    *,
    realtime: bool = False,
    gui: bool = False,
    auto_start: bool = True,
    world_file: Path | None = None,
    command_timeout: float | None = None,
    metrics_only: bool = False,
    truth_frames: bool = False,
    live: int | None = None,
    shutdown_when_finished: bool = False,
) -> list[NodeSpec]:
    """The nodes of a run with every parameter they run with: the scenario resolved once.

    Parameters
    ----------
    scenario : Scenario
        The validated scenario (its robot list decides the controllers).
    backend : {'sim', 'hw'}
        PyBullet simulation, or the lab hardware node.
    bag : Path, optional
        Record every mmr topic into this rosbag2 folder (the ``recorder`` node); None: no bag.
    hw_config : Path, optional
        The hardware YAML of the ``hw`` node (ports, ids, directions; docs/hw.md).
    realtime, gui : bool
        Pace the sim by the wall clock; open its GUI.
    auto_start : bool
        False leaves the trajectory's start to a ``/coordinator/start`` call (what ``mmr run``
        does once its watcher and the recorder are connected).
    world_file : Path, optional
        Where the sim's world (:func:`sim_world`) is written (:func:`write_run_files`).
    command_timeout : float, optional
        The sim's lockstep wait for a step's commands [wall s] (default: the sim's own).
    metrics_only : bool
        Record only the topics the metrics read (:func:`mmr_bringup.report_data.metric_topics`,
        about half of the messages: what ``mmr run --no-record`` records into its temporary
        bag) instead of every mmr topic.
    truth_frames : bool
        The sim also publishes its own frames on ``/sim/truth`` (sim backend only).
    shutdown_when_finished : bool
        The coordinator ends itself once the trajectory is over (the launch file ends the run
        on its exit; ``mmr run`` stops the graph itself).
    live : int, optional
        Serve every mmr topic to Foxglove on this port of 127.0.0.1 (the ``live_view`` node,
        docs/foxglove/mmr.json; 0: any free port); None: no live view.

    Lockstep simulation pairs every message by its step; real time (``realtime`` or the
    hardware) runs the coordinator and the controllers on timers on the latest inputs. A
    formation scenario gives :func:`formation_node_specs` (sim only).
    """
    if isinstance(scenario, FormationScenario):
        if backend != 'sim':
            raise ValueError(f'a formation scenario runs in the sim only, not on {backend!r}')
        return formation_node_specs(
            scenario,
            bag,
            realtime=realtime,
            gui=gui,
            auto_start=auto_start,
            world_file=world_file,
            command_timeout=command_timeout,
            metrics_only=metrics_only,
            truth_frames=truth_frames,
            live=live,
        )
    if backend not in BACKENDS:
        raise ValueError(f'backend must be one of {BACKENDS}, got {backend!r}')
    if truth_frames and backend != 'sim':
        raise ValueError('truth frames come from the simulator: they need the sim backend')
    trigger = 'timer' if (realtime or backend == 'hw') else 'lockstep'
    sim_time = backend == 'sim'
    # In lockstep the coordinator and the controllers act on their inputs' stamps and read no
    # clock: they do not subscribe to /clock (one delivery per node and period fewer; the
    # recorder keeps sim time for the bag). With a timer they run on sim time.
    node_sim_time = sim_time and trigger != 'lockstep'
    period = scenario.control_period
    law = {'law': scenario.law, 'params': scenario.params, 'control_period': period}
    specs = []
    if backend == 'sim':
        specs.append(
            _sim_spec(
                scenario.params,
                len(scenario.robots),
                period,
                world_file,
                realtime,
                gui,
                command_timeout,
                truth_frames,
                team_stop=True,
            )
        )
    else:
        hw: dict[str, Any] = {
            'robots': list(scenario.robot_names),
            'params': scenario.params,
            'control_rate': 1.0 / period,
            'grasps': [float(v) for r in scenario.robots for v in r.grasp],
        }
        if scenario.world.get('start_in_motion'):
            raise ScenarioError(
                f'{scenario.source}: world.start_in_motion: the robots start at rest on the '
                'hardware (a start in motion is for the simulation)'
            )
        for p in placements(scenario):
            hw[f'{p.name}.initial_pose'] = list(p.base)
        if hw_config is not None:
            hw['config_file'] = str(Path(hw_config).resolve())
        specs.append(NodeSpec('mmr_hw', 'hw', 'hw', '/', hw))
    coordinator = {
        **law,
        'scenario_name': scenario.name,
        'duration': scenario.duration,
        'robots': list(scenario.robot_names),
        'grasps': [float(v) for r in scenario.robots for v in r.grasp],
        **_trajectory(scenario.trajectory_config),
        'internal_force.lambda_d': [
            float(v) for v in scenario.internal_force.get('lambda_d') or []
        ],
        'internal_force.enabled': bool(scenario.internal_force.get('enabled', True)),
        'wrench_source': scenario.wrench_source,
        **{f'divergence.{k}': v for k, v in scenario.divergence.items()},
        'trigger': trigger,
        'auto_start': auto_start,
        'shutdown_when_finished': shutdown_when_finished,
        **_gains(scenario.gains),
        'use_sim_time': node_sim_time,
    }
    specs.append(NodeSpec('mmr_control', 'coordinator', 'coordinator', '/', coordinator))
    truth = scenario.world.get('truth') or {}
    for robot in scenario.robots:
        controller = {
            **law,
            'robot': robot.name,
            'trigger': trigger,
            'wrench_source': scenario.wrench_source,
            'observer.bandwidth': float(scenario.observer['bandwidth']),
            'observer.model': scenario.observer['model'],
            'observer.mass_scale': _scales(truth, 'mass_scale', robot.name),
            'observer.inertia_scale': _scales(truth, 'inertia_scale', robot.name),
            **_gains(scenario.gains),
            'use_sim_time': node_sim_time,
        }
        specs.append(
            NodeSpec('mmr_control', 'controller', 'controller', f'/{robot.name}', controller)
        )
    specs.append(_state_publisher(scenario.params, scenario.robot_names, True, backend == 'hw'))
    if live is not None:
        specs.append(_live_view(live, sim_time))
    if bag is not None:
        from mmr_bringup.report_data import metric_topics

        topics = metric_topics(scenario.robot_names) if metrics_only else []
        specs.append(_recorder(bag, sim_time, topics))
    return specs


def _state_publisher(
    params: str, robots: list[str], with_object: bool, odom_frames: bool
) -> NodeSpec:
    """/robot_description and /tf of the team (docs/viewing.md). It stamps /tf like its inputs
    and ticks on the steady clock, so it reads no clock: on sim time it took every /clock
    message, one per control period (in real time, with /tf unread, the node still took 13 % of
    a core on this machine; its logs are stamped in wall time)."""
    return NodeSpec(
        'mmr_bringup',
        'state_publisher',
        'state_publisher',
        '/',
        {
            'robots': list(robots),
            'params': params,
            'object': with_object,
            'odom_frames': odom_frames,
            'use_sim_time': False,
        },
    )


def _live_view(port: int, sim_time: bool) -> NodeSpec:
    """The Foxglove live view of every mmr topic on ``port`` (its host stays 127.0.0.1); it
    stamps messages with the node clock, so ``use_sim_time`` as the recorder."""
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(f'live view port {port!r}: must be an integer 0..65535')
    return NodeSpec(
        'mmr_bringup', 'live_view', 'live_view', '/', {'port': port, 'use_sim_time': sim_time}
    )


def _recorder(bag: Path, sim_time: bool, topics: list[str]) -> NodeSpec:
    """The recorder into ``bag``: ``topics``, or every mmr topic if empty."""
    params: dict[str, Any] = {'output': str(Path(bag).resolve()), 'use_sim_time': sim_time}
    if topics:
        params['topics'] = list(topics)
    return NodeSpec('mmr_bringup', 'recorder', 'recorder', '/', params)


def formation_node_specs(
    scenario: FormationScenario,
    bag: Path | None = None,
    *,
    realtime: bool = False,
    gui: bool = False,
    auto_start: bool = True,
    world_file: Path | None = None,
    command_timeout: float | None = None,
    metrics_only: bool = False,
    truth_frames: bool = False,
    live: int | None = None,
) -> list[NodeSpec]:
    """The nodes of a formation run (thesis Ch. 3, docs/formation.md), fully resolved.

    ``sim`` with the followers' world (no object, arms at ``q_hold``:
    :meth:`FormationScenario.world`), the virtual ``leader`` in ``/leader`` and one
    ``follower`` per robot in ``/<name>``, and the ``recorder`` with a bag. The options are
    those of :func:`node_specs`; ``auto_start`` False holds the leader until
    ``/leader/start`` is called (what ``mmr run`` does once the recorder listens).
    """
    from mmr_control.node_config import node_spec

    sc = scenario
    period = sc.control_period
    specs = [
        _sim_spec(
            sc.params,
            len(sc.followers),
            period,
            world_file,
            realtime,
            gui,
            command_timeout,
            truth_frames,
        )
    ]
    gains = {k: float(v.default) for k, v in node_spec('leader').items() if k.startswith('gains.')}
    gains.update({f'gains.{k}': float(v) for k, v in sc.leader_gains.items()})
    leader = {
        'scenario_name': sc.name,
        'params': sc.params,
        'control_period': period,
        'duration': sc.duration,
        'trigger': 'clock',
        'frame_prefix': 'leader',
        'lookahead': 1,
        'auto_start': auto_start,
        'status_period': 0.1,
        'q_hold': [float(v) for v in sc.q_hold],
        'trajectory.start': [float(v) for v in sc.leader_start],
        'trajectory.end': [float(v) for v in sc.leader_end],
        'trajectory.duration': float(sc.leader_duration),
        'trajectory.periods': float(sc.leader_periods),
        **gains,
        'use_sim_time': True,
    }
    specs.append(NodeSpec('mmr_control', 'leader', 'leader', '/leader', leader))
    fo, pl = sc.formation, sc.platform
    for f in sc.followers:
        follower = {
            'robot': f.name,
            'params': sc.params,
            'control_period': period,
            'trigger': 'timer' if realtime else 'lockstep',
            'leader_topic': '/leader/odom',
            'ranges': [
                float(v)
                for r in f.schedule.ranges
                for v in (r.l_min, r.l_max, r.psi_min, r.psi_max)
            ],
            'switch_x': [float(x) for x in f.schedule.until_x],
            'formation.d': float(fo.d),
            'formation.p': int(fo.p),
            'formation.K_lf': [float(v) for v in fo.K_lf],
            'formation.rate_limit': [float(v) for v in fo.rate_limit],
            'formation.v_max': float(fo.v_max),
            'formation.w_max': float(fo.w_max),
            'formation.l_eps': float(fo.l_eps),
            'formation.accel_limit': [float(v) for v in fo.accel_limit],
            **{f'platform.{k}': float(getattr(pl, k)) for k in pl.__dataclass_fields__},
            'platform.theta_scale': float(sc.theta_scale),
            'arm.q_hold': [float(v) for v in sc.q_hold],
            'arm.bandwidth': float(sc.arm_bandwidth),
            'use_sim_time': True,
        }
        specs.append(NodeSpec('mmr_control', 'follower', 'follower', f'/{f.name}', follower))
    specs.append(_state_publisher(sc.params, [f.name for f in sc.followers], False, False))
    if live is not None:
        specs.append(_live_view(live, True))
    if bag is not None:
        from mmr_bringup.formation_report import formation_metric_topics

        names = [f.name for f in sc.followers]
        specs.append(_recorder(bag, True, formation_metric_topics(names) if metrics_only else []))
    return specs


def write_run_files(
    scenario: Scenario | FormationScenario,
    out_dir: Path,
    specs_for: Callable[[Path], list[NodeSpec]],
    world: bool = False,
) -> tuple[list[NodeSpec], Path]:
    """Write what a run runs with: ``scenario.yaml`` (as authored, overrides applied),
    ``world.yaml`` (the sim's world) and ``params.yaml`` (a ``ros__parameters`` section per node).

    ``specs_for(world_file)`` gives the node list (:func:`node_specs` with the run's options).
    ``world``: write ``world.yaml`` also without a sim node (the lab twin's world).
    Returns the node list and the params.yaml path. Everything is resolved before the first file
    is written: a run refused on the way (e.g. a grasp out of reach) writes nothing.
    """
    world_file = out_dir / 'world.yaml'
    # The world first, on any backend (its truth scales reach the controllers too), checked as
    # the sim checks it.
    if isinstance(scenario, FormationScenario):
        world_dict = scenario.world()
    else:
        world_dict = sim_world(scenario, placements(scenario))
    _check_world(scenario, world_dict)
    specs = specs_for(world_file)
    with_sim = any(s.executable == 'sim' for s in specs)
    params = {s.fqn(): {'ros__parameters': dict(s.parameters)} for s in specs}
    write_effective_scenario(scenario, out_dir)
    if with_sim or world:
        _write_yaml(world_file, world_dict)
    path = out_dir / 'params.yaml'
    _write_yaml(path, params)
    return specs, path


def _check_world(scenario: Scenario | FormationScenario, world: dict) -> None:
    """The sim's own check of the world it will be given (``mmr_sim.config.WorldConfig``, as
    its node reads ``world.yaml`` with its timing), so that a world the sim would refuse is
    refused before any node starts, naming the scenario key."""
    from mmr_sim.config import WorldConfig

    spec = Path(str(importlib.resources.files('mmr_sim') / 'sim_params.yaml'))
    rate = load_spec(spec, 'sim')['physics_rate_hz'].default
    try:
        WorldConfig.from_world_file(world, scenario.control_period, 1.0 / rate)
    except ValueError as exc:
        text = str(exc)
        where = '' if text.startswith(('world', 'control_period')) else 'world.'
        error = FormationConfigError if isinstance(scenario, FormationScenario) else ScenarioError
        source = scenario.path if isinstance(scenario, FormationScenario) else scenario.source
        raise error(f'{source}: {where}{text}') from None


def _write_yaml(path: Path, data: Any) -> None:
    tmp = path.with_suffix('.yaml.tmp')
    tmp.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None))
    tmp.replace(path)
