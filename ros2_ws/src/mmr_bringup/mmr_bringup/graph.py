# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The node graph of one run, as data: which executables, in which namespaces, with which
parameters. ``mmr run`` starts these as processes; the launch file turns the same list into
``launch_ros`` Nodes, so both start exactly the same graph from the same scenario file.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from mmr_control.scenario import Scenario

__all__ = [
    'BACKENDS',
    'STARTUP_TIMEOUT',
    'NodeSpec',
    'node_specs',
    'run_parameters',
    'write_effective_scenario',
    'scenario_path',
]

#: The two interchangeable robot backends (same topics, DESIGN.md "The graph").
BACKENDS = ('sim', 'hw')
#: Wall seconds the graph may take to come up (the sim holds step 0 that long) [s].
STARTUP_TIMEOUT = 60.0


def run_parameters(
    backend: str = 'sim', realtime: bool = False, gui: bool = False, auto_start: bool = True
) -> dict[str, dict[str, Any]]:
    """Per-executable parameters of a run's mode, added to :func:`node_specs`' ones.

    Lockstep simulation pairs every message by its step; real time (``realtime`` or the
    hardware) runs the coordinator and the controllers on timers on the latest inputs.
    ``auto_start`` False leaves the trajectory's start to a ``/coordinator/start`` call (what
    ``mmr run`` does once its watcher and the recorder are connected).
    """
    trigger = 'timer' if (realtime or backend == 'hw') else 'lockstep'
    return {
        'sim': {
            'mode': 'realtime' if realtime else 'lockstep',
            'gui': gui,
            'startup_timeout': STARTUP_TIMEOUT,
        },
        'coordinator': {'trigger': trigger, 'auto_start': auto_start},
        'controller': {'trigger': trigger},
    }


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph: ``ros2 run <package> <executable> --ros-args ...``."""

    package: str
    executable: str
    name: str
    namespace: str = '/'
    parameters: dict[str, Any] = field(default_factory=dict)

    def ros_args(self) -> list[str]:
        """The ``--ros-args`` part of the command line (node name, namespace, parameters)."""
        args = ['--ros-args', '-r', f'__node:={self.name}', '-r', f'__ns:={self.namespace}']
        for key, value in self.parameters.items():
            args += ['-p', f'{key}:={_param_literal(value)}']
        return args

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


def write_effective_scenario(scenario: Scenario, out_dir: Path) -> Path:
    """Write the scenario with its overrides applied to ``out_dir/scenario.yaml``.

    Every node reads this one file, so the sim, the coordinator and the controllers run exactly
    the same scenario, and the output folder records what ran.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / 'scenario.yaml'
    tmp = path.with_suffix('.yaml.tmp')
    tmp.write_text(yaml.safe_dump(scenario.to_dict(), sort_keys=False))
    tmp.replace(path)
    return path


def node_specs(
    scenario: Scenario,
    scenario_file: Path,
    backend: str = 'sim',
    bag: Path | None = None,
    hw_config: Path | None = None,
) -> list[NodeSpec]:
    """The nodes of a run: the backend, the coordinator and one controller per robot.

    Parameters
    ----------
    scenario : Scenario
        The validated scenario (its robot list decides the controllers).
    scenario_file : Path
        The file every node loads (``write_effective_scenario``).
    backend : {'sim', 'hw'}
        PyBullet simulation, or the lab hardware node.
    bag : Path, optional
        Record every mmr topic into this rosbag2 folder (the ``recorder`` node); None: no bag.
    hw_config : Path, optional
        The hardware YAML of the ``hw`` node (ports, ids, directions; docs/hw.md).
    """
    if backend not in BACKENDS:
        raise ValueError(f'backend must be one of {BACKENDS}, got {backend!r}')
    scenario_file = str(Path(scenario_file).resolve())
    # The sim owns the clock; every other node runs on it (use_sim_time) in simulation.
    common = {'scenario_file': scenario_file, 'use_sim_time': backend == 'sim'}
    specs = []
    if backend == 'sim':
        specs.append(NodeSpec('mmr_sim', 'sim', 'sim', '/', {'scenario_file': scenario_file}))
    else:
        hw = {'scenario_file': scenario_file}
        if hw_config is not None:
            hw['config_file'] = str(Path(hw_config).resolve())
        specs.append(NodeSpec('mmr_hw', 'hw', 'hw', '/', hw))
    specs.append(NodeSpec('mmr_control', 'coordinator', 'coordinator', '/', dict(common)))
    for robot in scenario.robots:
        specs.append(
            NodeSpec(
                'mmr_control',
                'controller',
                'controller',
                f'/{robot.name}',
                dict(common, robot=robot.name),
            )
        )
    if bag is not None:
        specs.append(
            NodeSpec(
                'mmr_bringup',
                'recorder',
                'recorder',
                '/',
                {'output': str(Path(bag).resolve()), 'use_sim_time': backend == 'sim'},
            )
        )
    return specs
