# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Scenario files: one YAML says everything about a run.

A scenario names the parameter set, the robots and where each grasps the object, the object
trajectory, the control law and its named gain set, the internal-force reference, the
workspace, and the simulated "truth" (model mismatch and disturbances). The ``mmr`` command and
the launch file load it through :meth:`Scenario.load` and resolve it once into every node's
parameters (``mmr_bringup.graph``); no node reads it. The schema is in ``docs/scenarios.md``.

No rclpy here: loading and validating a scenario is pure.
"""

from __future__ import annotations

import copy
import functools
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from mmr_control.laws import REGISTRY
from mmr_control.trajectory import ObjectTrajectory, check_workspace, trajectory_from_config

__all__ = [
    'LAWS',
    'OBSERVER_MODELS',
    'WRENCH_SOURCES',
    'Scenario',
    'ScenarioRobot',
    'ScenarioError',
    'load_gain_sets',
    'read_scenario',
]

#: Control laws the controller node implements (``controller`` parameter ``law``): the registry's.
LAWS: tuple[str, ...] = tuple(REGISTRY)

_PARAMETER_SETS = ('thesis_sim', 'mob_ets')
_TOP_KEYS = {
    'kind',
    'name',
    'description',
    'thesis',
    'params',
    'law',
    'gains',
    'duration',
    'control_period',
    'robots',
    'trajectory',
    'internal_force',
    'workspace',
    'world',
    'domain_id',
    'wrench_source',
    'observer',
    'divergence',
}
#: Contact-wrench sources of the coordinator (``wrench_source``; docs/observer.md).
WRENCH_SOURCES: tuple[str, ...] = ('measured', 'observer')
#: Models of the force observer: the controllers' nominal URDF, or the simulated plant
#: (``world.truth`` scales applied: a perfectly identified model).
OBSERVER_MODELS: tuple[str, ...] = ('nominal', 'truth')
#: Defaults of the ``observer`` section: K_I [1/s] and the model (nominal | truth).
_OBSERVER_DEFAULTS: dict[str, Any] = {'bandwidth': 50.0, 'model': 'nominal'}
#: Keys of the ``world`` section the scenario owns itself (not to be repeated there).
_WORLD_OWNED = ('params', 'robots', 'object', 'control_period')
#: The controllers' period [s] where a scenario gives none: the design's 200 Hz.
DEFAULT_CONTROL_PERIOD = 0.005
#: Most robots of a team (a ring's ``count``, ``--robots``, an explicit list).
MAX_ROBOTS = 16
#: Longest trajectory a scenario may give [s] (an hour of carrying). The start check
#: (mmr_control.feasibility, 0.05 s steps, every start tried) walks the whole of it before
#: anything starts: a trajectory duration fuzzed by x1e6 kept it busy for over 15 min (killed).
MAX_TRAJECTORY_DURATION = 3600.0


class ScenarioError(ValueError):
    """A scenario that cannot run; the message names the file and the key."""


@dataclass(frozen=True)
class ScenarioRobot:
    """One robot of the team.

    Attributes
    ----------
    name : str
        Namespace without slash, e.g. ``mmr1``.
    grasp : tuple of 6 floats
        ^oT_ic: the grasp frame {T_ic} in the object frame {O}, x y z [m] roll pitch yaw [rad].
        The grasp frame's x axis is the approach direction of the hand (docs/models.md).
    heading : float or None
        Platform heading φ [rad] in the world at the start; None: facing away from the
        direction the robot's hand starts to move in, to back along it
        (:func:`mmr_control.placement.start_headings`).
    """

    name: str
    grasp: tuple[float, float, float, float, float, float]
    heading: float | None = None


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. Build it with :meth:`load` or :meth:`from_dict`."""

    name: str
    description: str
    thesis: str
    params: str
    law: str
    gain_set: str
    gains: Mapping[str, Any]
    duration: float
    control_period: float
    robots: tuple[ScenarioRobot, ...]
    trajectory_config: Mapping[str, Any]
    internal_force: Mapping[str, Any]
    workspace: Mapping[str, Any]
    world: Mapping[str, Any]
    source: str = '<dict>'
    #: Where the coordinator takes the contact wrenches from: ``measured`` (``/mmr<i>/ee_wrench``)
    #: or ``observer`` (``/mmr<i>/ee_wrench_estimate``, the controllers' force observer).
    wrench_source: str = 'measured'
    #: The force observer every controller runs: ``bandwidth`` K_I [1/s], ``model``.
    observer: Mapping[str, Any] = field(default_factory=lambda: dict(_OBSERVER_DEFAULTS))
    #: The divergence guard's bounds the scenario states (``position`` [m], ``orientation``
    #: [rad], ``periods``); what it leaves out is the coordinator's default (docs/safety.md).
    divergence: Mapping[str, Any] = field(default_factory=dict)

    # -- construction -----------------------------------------------------------------------------
    @classmethod
    def load(
        cls,
        path: str | Path,
        *,
        law: str | None = None,
        robots: int | None = None,
        duration: float | None = None,
        wrench_source: str | None = None,
    ) -> Scenario:
        """Read and validate a scenario file, with the ``mmr run`` overrides applied.

        Raises
        ------
        ScenarioError
            If the file is missing or not YAML, or any key is missing, unknown or bad.
        """
        path = Path(path)
        return cls.from_dict(
            read_scenario(path),
            source=str(path),
            law=law,
            robots=robots,
            duration=duration,
            wrench_source=wrench_source,
        )

    @classmethod
    def from_dict(
        cls,
        data: Mapping[str, Any],
        *,
        source: str = '<dict>',
        law: str | None = None,
        robots: int | None = None,
        duration: float | None = None,
        wrench_source: str | None = None,
    ) -> Scenario:
        """Validate a scenario mapping; see :meth:`load`."""

        def fail(msg: str) -> ScenarioError:
            return ScenarioError(f'{source}: {msg}')

        if not isinstance(data, Mapping):
            raise fail('a scenario must be a YAML mapping')
        unknown = sorted(set(data) - _TOP_KEYS, key=str)
        if unknown:
            raise fail(f'unknown key(s) {unknown}; allowed: {sorted(_TOP_KEYS)}')
        if data.get('kind', 'transport') != 'transport':
            raise fail(
                f'kind {data["kind"]!r}: not a transport scenario (mmr_bringup.scenarios loads '
                f'every kind)'
            )
        for key in ('name', 'params', 'law', 'gains', 'duration', 'robots', 'trajectory'):
            if key not in data:
                raise fail(f'missing key {key!r}')
        if not _is_safe_name(data['name']):
            raise fail(
                f'name: {data["name"]!r} names the run folder (runs/<name>-<law>-<time>): '
                'letters, digits, "_", "-" and "." only, not starting with "."'
            )
        params = data['params']
        if params not in _PARAMETER_SETS:
            raise fail(f'params: unknown parameter set {params!r}; known: {list(_PARAMETER_SETS)}')
        law = data['law'] if law is None else law
        if law not in LAWS:
            raise fail(f'law: unknown control law {law!r}; known: {list(LAWS)}')
        gain_set, gains = _resolve_gains(data['gains'], law, fail)
        dur = _positive(data['duration'] if duration is None else duration, 'duration', fail)
        period = _control_period(data.get('control_period', DEFAULT_CONTROL_PERIOD), law, fail)
        team = _robots(data['robots'], robots, fail)
        if isinstance(data['trajectory'], Mapping):
            for k, v in data['trajectory'].items():
                if k != 'type' and not (
                    _finite(v) or (isinstance(v, list) and all(map(_finite, v)))
                ):
                    raise fail(f'trajectory.{k}: expected a number or a list of numbers, got {v!r}')
            # Before the trajectory is built: the velocity type integrates its whole duration
            # (at 1.2e7 s it asked numpy for 89 GiB, the fuzz found it).
            length = data['trajectory'].get('duration')
            if _finite(length) and length > MAX_TRAJECTORY_DURATION:
                raise fail(
                    f'trajectory.duration: {length:g} s, longer than the '
                    f'{MAX_TRAJECTORY_DURATION:g} s a scenario may give'
                )
        try:
            traj = trajectory_from_config(dict(data['trajectory']))
        except (ValueError, TypeError) as exc:
            raise fail(str(exc)) from None
        workspace = _mapping(data.get('workspace'), 'workspace', fail)
        for axis, bounds in workspace.items():
            if axis not in ('x', 'y', 'z'):
                raise fail(f'workspace: unknown axis {axis!r} (use x, y, z)')
            if not (isinstance(bounds, list) and len(bounds) == 2 and all(map(_finite, bounds))):
                raise fail(f'workspace.{axis}: expected [low, high] [m], got {bounds!r}')
        try:
            check_workspace(traj, workspace)
        except ValueError as exc:
            raise fail(str(exc)) from None
        internal = _mapping(data.get('internal_force'), 'internal_force', fail)
        _check_internal_force(internal, len(team), fail)
        world = _mapping(data.get('world'), 'world', fail)
        owned = sorted(set(world) & set(_WORLD_OWNED), key=str)
        if owned:
            raise fail(
                f'world: {owned} are given at the top level of the scenario (params, robots, '
                f'trajectory start, control_period), not in world'
            )
        source_ = data.get('wrench_source', 'measured') if wrench_source is None else wrench_source
        if source_ not in WRENCH_SOURCES:
            raise fail(f'wrench_source: {source_!r} is not one of {list(WRENCH_SOURCES)}')
        observer = _observer(data.get('observer') or {}, fail)
        divergence = _divergence(data.get('divergence'), fail)
        return cls(
            name=str(data['name']),
            description=str(data.get('description', '')),
            thesis=str(data.get('thesis', '')),
            params=params,
            law=law,
            gain_set=gain_set,
            gains=gains,
            duration=dur,
            control_period=period,
            robots=team,
            trajectory_config=dict(data['trajectory']),
            internal_force=internal,
            workspace=workspace,
            world=world,
            source=source,
            wrench_source=source_,
            observer=observer,
            divergence=divergence,
        )

    # -- derived ----------------------------------------------------------------------------------
    @property
    def robot_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.robots)

    def trajectory(self) -> ObjectTrajectory:
        """A fresh trajectory object (cheap, but not free for the velocity type)."""
        return trajectory_from_config(dict(self.trajectory_config))

    def object_start_pose(self) -> list[float]:
        """Object pose at t = 0: x y z [m] roll pitch yaw [rad] (yaw-only trajectories)."""
        x = self.trajectory().start().x
        return [float(x[0]), float(x[1]), float(x[2]), 0.0, 0.0, float(x[3])]

    def to_dict(self) -> dict[str, Any]:
        """The scenario as a plain mapping that :meth:`from_dict` reads back to an equal one.

        Overrides are baked in and a ring layout is written out as the explicit robot list, so
        the file ``mmr run`` writes for its nodes (``DIR/scenario.yaml``) says exactly what ran.
        """
        return {
            'name': self.name,
            'description': self.description,
            'thesis': self.thesis,
            'params': self.params,
            'law': self.law,
            'gains': {self.law: self.gain_set if self.gain_set != 'inline' else dict(self.gains)},
            'duration': self.duration,
            'control_period': self.control_period,
            'robots': [
                {'name': r.name, 'grasp': list(r.grasp)}
                | ({} if r.heading is None else {'heading': r.heading})
                for r in self.robots
            ],
            'trajectory': copy.deepcopy(dict(self.trajectory_config)),
            'internal_force': copy.deepcopy(dict(self.internal_force)),
            'workspace': copy.deepcopy(dict(self.workspace)),
            'world': copy.deepcopy(dict(self.world)),
            'wrench_source': self.wrench_source,
            'observer': dict(self.observer),
        } | ({'divergence': dict(self.divergence)} if self.divergence else {})


# -- helpers -------------------------------------------------------------------------------------
def _control_period(spec: Any, law: str, fail) -> float:
    """``control_period``: one period [s] for every law, or a mapping ``{law: period,
    default: period}`` for a scenario where a law's sampled gains were chosen at another rate
    than the others' (``default``, when left out, is DEFAULT_CONTROL_PERIOD)."""
    if not isinstance(spec, Mapping):
        return _positive(spec, 'control_period', fail)
    unknown = sorted(set(spec) - set(LAWS) - {'default'}, key=str)
    if unknown:
        raise fail(
            f'control_period: unknown key(s) {unknown}; a period per law of {list(LAWS)} '
            f'and "default"'
        )
    key = law if law in spec else 'default'
    return _positive(spec.get(key, DEFAULT_CONTROL_PERIOD), f'control_period.{key}', fail)


def _positive(value: Any, key: str, fail) -> float:
    if not _is_number(value):
        raise fail(f'{key}: expected a number, got {value!r}')
    v = float(value) if _finite(value) else math.nan
    if not (math.isfinite(v) and v > 0.0):
        raise fail(f'{key}: must be a positive number, got {value!r}')
    return v


def _robots(spec: Any, count: int | None, fail) -> tuple[ScenarioRobot, ...]:
    """Explicit list ``[{name, grasp}, ...]`` or a ring ``{count, radius, height, yaw0}``."""
    if isinstance(spec, Mapping):
        allowed = {'layout', 'count', 'radius', 'height', 'yaw0'}
        unknown = sorted(set(spec) - allowed, key=str)
        if unknown:
            raise fail(f'robots: unknown key(s) {unknown}; allowed: {sorted(allowed)}')
        if spec.get('layout') != 'ring':
            raise fail("robots: a mapping must say layout: ring (or give a list of robots)")
        n = spec.get('count', 2) if count is None else count
        if not _is_int(n):
            raise fail(f'robots.count: expected a whole number of robots, got {n!r}')
        radius = _positive(spec.get('radius'), 'robots.radius', fail)
        height, yaw0 = spec.get('height', 0.0), spec.get('yaw0', -math.pi / 2)
        for key, v in (('height', height), ('yaw0', yaw0)):
            if not _finite(v):
                raise fail(f'robots.{key}: expected a number, got {v!r}')
        height, yaw0 = float(height), float(yaw0)
        if not 2 <= n <= MAX_ROBOTS:
            raise fail(f'robots.count: a team has 2 to {MAX_ROBOTS} robots, got {n}')
        team = []
        for i in range(n):
            a = yaw0 + 2.0 * math.pi * i / n
            # The hand approaches the object's centre: grasp x axis points inward.
            team.append(
                ScenarioRobot(
                    f'mmr{i + 1}',
                    (radius * math.cos(a), radius * math.sin(a), height, 0.0, 0.0, a + math.pi),
                )
            )
        return _distinct_grasps(tuple(team), fail)
    if not isinstance(spec, list):
        raise fail('robots: expected a list of {name, grasp} or a ring layout mapping')
    if count is not None and count != len(spec):
        raise fail(
            f'robots: --robots {count} asked, but this scenario lists {len(spec)} robots with '
            f'their grasps; use a scenario with a ring layout to choose the count'
        )
    if len(spec) < 2:
        raise fail(f'robots: a team needs at least 2 robots to carry the object, got {len(spec)}')
    if len(spec) > MAX_ROBOTS:
        raise fail(f'robots: a team has at most {MAX_ROBOTS} robots, got {len(spec)}')
    team, seen = [], set()
    for i, r in enumerate(spec):
        if not isinstance(r, Mapping) or set(r) - {'name', 'grasp', 'heading'} or 'grasp' not in r:
            raise fail(
                f'robots[{i}]: expected {{name, grasp: [x, y, z, roll, pitch, yaw], heading}}'
            )
        name = str(r.get('name', f'mmr{i + 1}'))
        if name != f'mmr{i + 1}':
            raise fail(f'robots[{i}].name: robots are named mmr1..mmrN in order, got {name!r}')
        if name in seen:
            raise fail(f'robots[{i}].name: duplicate {name!r}')
        seen.add(name)
        g = r['grasp']
        if not (isinstance(g, list) and len(g) == 6 and all(_finite(v) for v in g)):
            raise fail(
                f'robots[{i}].grasp: expected 6 numbers x y z [m] roll pitch yaw [rad], got {g!r}'
            )
        heading = r.get('heading')
        if heading is not None and not _finite(heading):
            raise fail(f'robots[{i}].heading: expected a number [rad], got {heading!r}')
        team.append(
            ScenarioRobot(
                name, tuple(float(v) for v in g), None if heading is None else float(heading)
            )
        )
    return _distinct_grasps(tuple(team), fail)


def _distinct_grasps(team: tuple[ScenarioRobot, ...], fail) -> tuple[ScenarioRobot, ...]:
    """The team, if no two robots grasp the object within 1 mm of each other."""
    grasp_points = [r.grasp[:3] for r in team]
    for i in range(len(team)):
        for j in range(i):
            if math.dist(grasp_points[i], grasp_points[j]) < 1e-3:
                raise fail(
                    f'robots: {team[i].name} and {team[j].name} grasp the object at the same point'
                )
    return team


_SAFE_NAME = re.compile(r'[A-Za-z0-9_-][A-Za-z0-9_.-]{0,99}')


def _is_safe_name(v: Any) -> bool:
    """A name used as a path component: no separators, no ``..``, no leading dot."""
    return isinstance(v, str) and _SAFE_NAME.fullmatch(v) is not None


def _is_number(v: Any) -> bool:
    """An int or float of YAML (``true`` and ``'1.5'`` are not numbers)."""
    return isinstance(v, int | float) and not isinstance(v, bool)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _finite(v: Any) -> bool:
    try:
        return _is_number(v) and math.isfinite(v)
    except OverflowError:  # an integer beyond a double's range
        return False


def _mapping(spec: Any, key: str, fail) -> dict:
    """An optional section: a mapping, or absent/empty (``{}``)."""
    if spec is None:
        return {}
    if not isinstance(spec, Mapping):
        raise fail(f'{key}: expected a mapping, got {spec!r}')
    return dict(spec)


def _observer(spec: Any, fail) -> dict[str, Any]:
    """The ``observer`` section: ``{bandwidth: K_I [1/s] > 0, model: nominal | truth}``."""
    if not isinstance(spec, Mapping):
        raise fail(f'observer: expected a mapping {{bandwidth, model}}, got {spec!r}')
    unknown = sorted(set(spec) - set(_OBSERVER_DEFAULTS), key=str)
    if unknown:
        raise fail(f'observer: unknown key(s) {unknown}; allowed: {sorted(_OBSERVER_DEFAULTS)}')
    out = dict(_OBSERVER_DEFAULTS, **spec)
    out['bandwidth'] = _positive(out['bandwidth'], 'observer.bandwidth', fail)
    if out['model'] not in OBSERVER_MODELS:
        raise fail(f"observer.model: {out['model']!r} is not one of {list(OBSERVER_MODELS)}")
    return out


def _divergence(spec: Any, fail) -> dict[str, Any]:
    """The ``divergence`` section: ``{position: [m] > 0, orientation: [rad] > 0, periods: int
    >= 1}``, each optional (mmr_control.divergence)."""
    section = _mapping(spec, 'divergence', fail)
    allowed = ('position', 'orientation', 'periods')
    unknown = sorted(set(section) - set(allowed), key=str)
    if unknown:
        raise fail(f'divergence: unknown key(s) {unknown}; allowed: {list(allowed)}')
    out: dict[str, Any] = {}
    for key in ('position', 'orientation'):
        if key in section:
            out[key] = _positive(section[key], f'divergence.{key}', fail)
    if 'periods' in section:
        n = section['periods']
        if not (_is_int(n) and 1 <= n <= 10**6):
            raise fail(f'divergence.periods: expected an integer 1..1000000, got {n!r}')
        out['periods'] = int(n)
    return out


def _check_internal_force(internal: dict, n: int, fail) -> None:
    # The loop's gains (K_f, K_p, K_lambda, lambda_f) are the law's, in its gain set.
    allowed = {'lambda_d', 'enabled'}
    unknown = sorted(set(internal) - allowed, key=str)
    if unknown:
        raise fail(f'internal_force: unknown key(s) {unknown}; allowed: {sorted(allowed)}')
    lam = internal.get('lambda_d')
    if lam is not None:
        # λ_Id: 3 numbers (the thesis's [λ_Ix, λ_Iy, λ_Iz], squeezing along the grasp line) or
        # the full 6(N-1) vector of (5.8)/(7.10).
        if not (isinstance(lam, list) and len(lam) in (3, 6 * (n - 1)) and all(map(_finite, lam))):
            raise fail(
                f'internal_force.lambda_d: expected 3 or 6(N-1) = {6 * (n - 1)} numbers, '
                f'got {lam!r}'
            )
    if not isinstance(internal.get('enabled', True), bool):
        raise fail(f'internal_force.enabled: expected true or false, got {internal["enabled"]!r}')


def _read_yaml(path: Path) -> Any:
    if not path.is_file():
        raise ScenarioError(f'scenario file {path} does not exist')
    try:
        with open(path, encoding='utf-8') as f:
            return yaml.safe_load(f)
    except yaml.YAMLError as exc:
        # One line: where and what (the YAML error's own text spans several lines).
        mark, problem = getattr(exc, 'problem_mark', None), getattr(exc, 'problem', None)
        at = f' at line {mark.line + 1}, column {mark.column + 1}' if mark is not None else ''
        raise ScenarioError(
            f'{path}: not valid YAML{at}: {problem or str(exc).splitlines()[0]}'
        ) from None


def read_scenario(path: str | Path) -> Any:
    """What a scenario file says, not validated: its YAML, with a variant (``variant_of``)
    resolved against its base (:func:`_variant`). Raises ScenarioError for a missing file, bad
    YAML or a bad variant."""
    path = Path(path)
    data = _read_yaml(path)
    if isinstance(data, Mapping) and 'variant_of' in data:
        data = _variant(path, data)
    return data


def _variant(path: Path, data: Mapping[str, Any]) -> dict[str, Any]:
    """A scenario written as ``variant_of: <name>``: the scenario ``<name>.yaml`` of the same
    directory with the variant's top-level keys in place of its own (each key whole: a
    variant's ``gains`` or ``trajectory`` replaces the base's). One level: the base is not a
    variant itself."""
    name = data['variant_of']
    if not isinstance(name, str) or not name or '/' in name or name.endswith('.yaml'):
        raise ScenarioError(
            f'{path}: variant_of: the name of a scenario in the same directory (without '
            f'.yaml), got {name!r}'
        )
    base_path = path.parent / f'{name}.yaml'
    if not base_path.is_file():
        raise ScenarioError(f'{path}: variant_of: no scenario {base_path}')
    base = _read_yaml(base_path)
    if not isinstance(base, Mapping):
        raise ScenarioError(f'{base_path}: a scenario must be a YAML mapping')
    if 'variant_of' in base:
        raise ScenarioError(
            f'{path}: variant_of: {name!r} is itself a variant (of {base["variant_of"]!r}); '
            'name the scenario it varies'
        )
    return {**base, **{k: v for k, v in data.items() if k != 'variant_of'}}


def load_gain_sets() -> dict[str, dict[str, dict[str, Any]]]:
    """The named gain sets of the thesis, ``{law: {set_name: {gain: value}}}``.

    Read from ``config/gains.yaml`` of this package (installed share directory, or the source
    tree when running from a checkout).
    """
    return copy.deepcopy(_gain_sets())


@functools.cache
def _gain_sets() -> dict[str, dict[str, dict[str, Any]]]:
    """``config/gains.yaml``, parsed once per process (callers get a copy)."""
    with open(_config_dir() / 'gains.yaml', encoding='utf-8') as f:
        return yaml.safe_load(f)


def _config_dir() -> Path:
    from mmr_description import resource_directory

    return resource_directory('mmr_control', 'config', Path(__file__).resolve().parent.parent)


def _resolve_gains(spec: Any, law: str, fail) -> tuple[str, dict[str, Any]]:
    """A gain-set name (looked up for the law) or an inline mapping (checked against it)."""
    sets = load_gain_sets()
    if law not in sets:
        raise fail(f'gains: no gain sets are defined for law {law!r}')
    required = sets[law]['_required']
    if isinstance(spec, str):
        named = {k: v for k, v in sets[law].items() if not k.startswith('_')}
        if spec not in named:
            raise fail(f'gains: unknown gain set {spec!r} for law {law!r}; known: {sorted(named)}')
        return spec, dict(named[spec])
    if isinstance(spec, Mapping):
        # A mapping keyed by law (so one scenario can be run with --law) or the gains themselves.
        if law in spec and isinstance(spec[law], str | Mapping):
            return _resolve_gains(spec[law], law, fail)
        missing = sorted(set(required) - set(spec))
        if missing:
            raise fail(f'gains: missing {missing} for law {law!r} (required: {required})')
        extra = sorted(set(spec) - set(required) - set(sets[law].get('_optional', [])), key=str)
        if extra:
            raise fail(f'gains: unknown gain(s) {extra} for law {law!r}')
        for k in required:
            _positive(spec[k], f'gains.{k}', fail)
        for k, v in spec.items():
            if not (_finite(v) or (isinstance(v, list) and v and all(map(_finite, v)))):
                raise fail(f'gains.{k}: expected a number or a list of numbers, got {v!r}')
        return 'inline', dict(spec)
    raise fail(f'gains: expected a gain-set name or a mapping, got {spec!r}')
