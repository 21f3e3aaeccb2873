# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The hw node's configuration, resolved from its three sources (pure: no rclpy).

Sources, per value (docs/hw.md §Configuration):

1. **explicit ROS parameters** (``-p``, ``--params-file``): ``<robot>.<name>`` for one robot,
   ``<name>`` for every robot; they win over
2. the **hardware config file** (``config_file``): ``robots.<robot>.<name>``, then a top-level
   ``<name>`` as the default of every robot; which win over
3. the declared **defaults** of :data:`ROBOT_PARAMS` / :data:`NODE_PARAMS`.

The **run** (its bringup, through explicit parameters) owns what the controllers also read:
``robots`` (the robots of the run, in order), ``params`` (the mmr_description parameter set,
which gives the joint names, the wheel radius and separation: :func:`description_facts`),
``control_rate`` (the bus-cycle rate = 1 / the control period) and ``grasps`` (^oT_ic of each
robot, for the object state). Those are not overridden: a config-file or per-robot value that
differs from them is refused (``ConfigError`` naming the parameter), since a hw node on another
geometry or rate than the controllers' model would fail silently. ``<robot>.initial_pose`` (where
the lab places each platform) is a plain per-robot parameter; the run computes it.

Without ``robots`` the node runs the robots listed in the config file, or the single robot
``robot_name`` (everything from explicit parameters).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from mmr_description import ACTUATED_JOINTS
from mmr_hw import mx64
from mmr_hw.errors import ConfigError
from mmr_hw.transport import SDK_LATENCY_MS

__all__ = [
    'NODE_PARAMS',
    'ROBOT_PARAMS',
    'HwConfig',
    'RobotConfig',
    'load_config_file',
    'description_facts',
    'resolve',
]

# name, type, default (None: must come from a source), description
ROBOT_PARAMS: tuple[tuple[str, str, Any, str], ...] = (
    ('joint_names', 'list[str]', list(ACTUATED_JOINTS), 'actuated joints: 2 wheels, then arm'),
    ('dynamixel_port', 'str', '', 'Dynamixel bus serial URL (/dev/ttyUSB0, a pty, socket://)'),
    ('dynamixel_baud', 'int', 1_000_000, 'Dynamixel bus rate [baud]'),
    (
        'dynamixel_latency',
        'float',
        SDK_LATENCY_MS,
        'USB-serial latency in the status packet timeout (2x it + bytes + 2 ms) [ms]',
    ),
    ('servo_ids', 'list[int]', [1, 2, 3, 4], 'MX-64T ids of joint_1..joint_m [-]'),
    ('servo_directions', 'list[int]', [1, 1, 1, 1], 'per joint: +1 servo CCW = joint +, -1'),
    ('joint_offsets', 'list[float]', [math.pi] * 4, 'per joint: servo angle at joint zero [rad]'),
    ('servo_torque_per_amp', 'float', mx64.TORQUE_PER_AMP, 'MX-64 torque constant [N.m/A]'),
    ('arm_torque_limits', 'list[float]', [5.0] * 4, 'per joint |torque| clamp [N.m]'),
    ('base_port', 'str', '', 'host XBee serial URL (boards on one port share the radio)'),
    ('base_baud', 'int', 115_200, 'host XBee UART rate [baud]'),
    ('xbee_api_mode', 'int', 2, 'XBee API mode: 1 (unescaped) or 2 (escaped)'),
    ('base_address', 'str', '0x0013A20040000001', "base board's XBee 64-bit address (hex)"),
    ('base_rate', 'float', 20.0, 'wheel command / telemetry rate per robot [Hz] (budget: docs)'),
    ('heartbeat_rate', 'float', 1.0, 'heartbeat rate [Hz]'),
    ('watchdog_timeout', 'float', 0.1, 'no fresh effort command this long: torques 0 [s]'),
    (
        'team_stop_timeout',
        'float',
        0.5,
        'no effort command this long, once the team commanded: the whole team stops [s]; 0: off',
    ),
    (
        'radio_timeout',
        'float',
        0.5,
        'no telemetry from the base board this long: the whole team stops, latched (no '
        're-enable on stale setpoints when the link returns) [s]; 0: off',
    ),
    ('board_watchdog', 'float', 0.25, "base board's own watchdog [s]"),
    ('board_kp', 'float', 0.05, 'board PI proportional gain [duty/(rad/s)]'),
    ('board_ki', 'float', 0.5, 'board PI integral gain [duty/rad]'),
    ('wheel_radius', 'float', None, 'driven wheel radius [m] (from params: mmr_description)'),
    ('wheel_separation', 'float', None, 'driven wheel distance [m] (from params)'),
    ('encoder_counts_per_rev', 'int', 400, 'encoder counts per motor revolution (E4P-100)'),
    ('gear_ratio', 'float', 30.0, 'motor revolutions per wheel revolution [-]'),
    ('wheel_directions', 'list[int]', [1, 1], 'right, left: +1 when + counts = wheel forward'),
    (
        'wheel_command',
        'str',
        'velocity',
        "velocity: the law's required wheel rates to the boards; admittance: the torque "
        'through the virtual wheel (docs/hw.md "Wheels")',
    ),
    ('wheel_torque_limit', 'float', 2.0, 'wheel |torque| command clamp [N.m]'),
    ('wheel_virtual_inertia', 'float', 0.05, 'admittance inertia J_v, torque -> speed [kg.m^2]'),
    ('wheel_virtual_damping', 'float', 0.0, 'admittance damping b_v [N.m.s/rad]'),
    ('wheel_max_speed', 'float', 20.0, 'wheel speed setpoint clamp [rad/s] (200 rpm = 20.9)'),
    ('velocity_filter_omega_n', 'float', 30.0, 'wheel velocity filter bandwidth [rad/s]'),
    ('velocity_filter_zeta', 'float', 1.0, 'wheel velocity filter damping [-]'),
    (
        'odometry_prediction_max',
        'float',
        0.1,
        'the odometry carried from its encoder sample to the present at the filtered twist, '
        "the sample's age from the board clock, by at most this long [s]; 0: the last sample's",
    ),
    ('initial_pose', 'list[float]', [0.0, 0.0, 0.0], 'start pose in world: x [m], y [m], yaw'),
    ('max_comm_errors', 'int', 5, 'consecutive Dynamixel comm failures before a fault [-]'),
)

NODE_PARAMS: tuple[tuple[str, str, Any, str], ...] = (
    ('robots', 'list[str]', None, 'the robots of the run, in order (e.g. [mmr1, mmr2])'),
    ('params', 'str', None, 'mmr_description parameter set (thesis_sim | mob_ets): geometry'),
    ('grasps', 'list[float]', None, 'per robot x y z [m] roll pitch yaw [rad] of ^oT_ic (6 each)'),
    ('config_file', 'str', '', 'hardware YAML: ports, ids, addresses per robot (docs/hw.md)'),
    ('robot_name', 'str', 'mmr1', 'the one robot without robots or config robots'),
    ('control_rate', 'float', 200.0, 'Dynamixel bus cycle and joint_states rate [Hz]'),
    ('diagnostics_rate', 'float', 1.0, '/diagnostics rate [Hz]'),
    ('object_state', 'bool', True, 'publish /object/state from the forward kinematics'),
)

_ROBOT = {n: (t, d) for n, t, d, _ in ROBOT_PARAMS}
_NODE = {n: (t, d) for n, t, d, _ in NODE_PARAMS}
#: Robot values the parameter set owns (refused when given otherwise, module docstring).
PARAMS_OWNED = ('joint_names', 'wheel_radius', 'wheel_separation')
_FILE_NODE_KEYS = ('control_rate', 'diagnostics_rate', 'object_state')


@dataclass(frozen=True)
class RobotConfig:
    """One robot's resolved hardware parameters (``values``, keyed like :data:`ROBOT_PARAMS`)."""

    name: str
    values: Mapping[str, Any]

    def __getitem__(self, key: str) -> Any:
        return self.values[key]


@dataclass(frozen=True)
class HwConfig:
    """The whole node: its robots (the run's order) and the node-wide values."""

    robots: tuple[RobotConfig, ...]
    control_rate: float
    diagnostics_rate: float
    object_state: bool
    params: str | None  # mmr_description parameter set (None: geometry given explicitly)
    grasps: tuple[tuple[float, ...], ...] | None  # ^oT_ic x y z roll pitch yaw per robot
    sources: Mapping[str, str]  # '<robot>.<name>' or '<name>' -> where the value came from


def _coerce(name: str, kind: str, value: Any, where: str) -> Any:
    """``value`` as ``kind``; ConfigError naming the parameter and its source otherwise."""

    def bad(why: str) -> ConfigError:
        return ConfigError(f'parameter {name}={value!r} ({where}): {why}')

    def scalar(k: str, v: Any) -> Any:
        if k == 'str':
            is_int = isinstance(v, int) and not isinstance(v, bool)
            if name.rpartition('.')[2] == 'base_address' and is_int:
                return f'{v:#018x}'  # YAML reads 0x0013A200... as an int
            if not isinstance(v, str):
                raise bad('must be a string')
            return v
        if k == 'bool':
            if not isinstance(v, bool):
                raise bad('must be true or false')
            return v
        if k == 'int':
            if isinstance(v, bool) or not isinstance(v, int):
                raise bad('must be an integer')
            return v
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise bad('must be a number')
        if not math.isfinite(v):
            raise bad('must be finite')
        return float(v)

    if kind.startswith('list['):
        if not isinstance(value, list | tuple):
            raise bad('must be a list')
        return [scalar(kind[5:-1], v) for v in value]
    return scalar(kind, value)


def load_config_file(path: str | Path) -> dict[str, Any]:
    """Read and check the keys of a hardware config file (docs/hw.md §Configuration)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f'parameter config_file={str(path)!r}: no such file')
    try:
        data = yaml.safe_load(path.read_text(encoding='utf-8'))
    except yaml.YAMLError as exc:
        first = str(exc).splitlines()[0]
        raise ConfigError(f'parameter config_file={str(path)!r}: not valid YAML: {first}') from None
    data = {} if data is None else data
    if not isinstance(data, Mapping):
        raise ConfigError(f'parameter config_file={str(path)!r}: must be a YAML mapping')
    allowed = set(_ROBOT) | set(_FILE_NODE_KEYS) | {'robots'}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ConfigError(
            f'parameter config_file={str(path)!r}: unknown key(s) {unknown}; allowed: robots, '
            f'{", ".join(_FILE_NODE_KEYS)} and the robot parameters of docs/hw.md'
        )
    robots = data.get('robots') or {}
    if not isinstance(robots, Mapping):
        raise ConfigError(f'parameter config_file={str(path)!r}: robots must map name -> values')
    for rn, vals in robots.items():
        if not isinstance(vals, Mapping):
            raise ConfigError(f'parameter config_file={str(path)!r}: robots.{rn} must be a map')
        unknown = sorted(set(vals) - set(_ROBOT))
        if unknown:
            raise ConfigError(
                f'parameter config_file={str(path)!r}: robots.{rn}: unknown key(s) {unknown}'
            )
    return dict(data)


def description_facts(params: str) -> dict[str, Any]:
    """What the parameter set ``params`` fixes for the hw node (mmr_description).

    Returns ``wheel_radius`` and ``wheel_separation`` [m] and ``joint_names`` (topic order).
    ConfigError naming ``params`` when it is no known parameter set.
    """
    from mmr_description import ACTUATED_JOINTS, PARAMETER_SETS, parameters

    if params not in PARAMETER_SETS:
        raise ConfigError(
            f'parameter params={params!r} (parameter): unknown parameter set; known: '
            f'{", ".join(PARAMETER_SETS)}'
        )
    wheel = parameters(params)['wheel']
    return {
        'wheel_radius': float(wheel['radius']),
        'wheel_separation': 2.0 * float(wheel['half_track']),
        'joint_names': list(ACTUATED_JOINTS),
    }


def resolve(
    explicit: Mapping[str, Any],
    config: Mapping[str, Any] | None = None,
    config_name: str = 'config_file',
) -> HwConfig:
    """Resolve every value from its sources and validate it (module docstring).

    Parameters
    ----------
    explicit : mapping
        ROS parameters that were set (``<name>`` or ``<robot>.<name>``); unset ones absent.
        The run's values are among them: ``robots``, ``params``, ``control_rate``, ``grasps``
        and ``<robot>.initial_pose``. With ``robots``, ``params`` and ``control_rate`` are
        required (the run always knows them; a default could differ from the controllers').
    config : mapping, optional
        :func:`load_config_file` output.
    config_name : str
        The config file's name for messages.

    Raises
    ------
    ConfigError
        Naming the parameter (as ``<robot>.<name>`` when the node runs several robots).
    """
    config = dict(config or {})
    cfg_robots = dict(config.get('robots') or {})
    sources: dict[str, str] = {}
    run = 'robots' in explicit
    if run:
        names = _coerce('robots', 'list[str]', explicit['robots'], 'parameter')
        if not names or len(set(names)) != len(names) or not all(names):
            raise ConfigError(
                f'parameter robots={names!r} (parameter): need one or more distinct names'
            )
        if 'robot_name' in explicit:
            raise ConfigError(
                f'parameter robot_name={explicit["robot_name"]!r}: the robots come from the '
                f'parameter robots ({", ".join(names)}); do not set robot_name with it'
            )
        for name, why in (
            ('params', 'the mmr_description parameter set of the run'),
            ('control_rate', '1 / the control period of the run [Hz]'),
        ):
            if name not in explicit:
                raise ConfigError(f'parameter {name}: required with robots ({why})')
    elif cfg_robots:
        names = [str(n) for n in cfg_robots]
    else:
        names = [_coerce('robot_name', 'str', explicit.get('robot_name', 'mmr1'), 'parameter')]
    legacy = not run and not cfg_robots
    for key in explicit:
        head, _, tail = key.partition('.')
        if tail and (head not in names or tail not in _ROBOT):
            raise ConfigError(
                f'parameter {key}: no robot {head!r} ({", ".join(names)}) or no parameter '
                f'{tail!r} of a robot'
            )
    params = None
    facts: dict[str, Any] = {}
    if 'params' in explicit:
        params = _coerce('params', 'str', explicit['params'], 'parameter')
        facts = description_facts(params)
    grasps = None
    if 'grasps' in explicit:
        flat = _coerce('grasps', 'list[float]', explicit['grasps'], 'parameter')
        if len(flat) != 6 * len(names):
            raise ConfigError(
                f'parameter grasps=<{len(flat)} numbers> (parameter): need 6 per robot '
                f'(x y z roll pitch yaw of ^oT_ic) for {len(names)} robot(s) '
                f'({", ".join(names)}): {6 * len(names)}'
            )
        grasps = tuple(tuple(flat[6 * k : 6 * k + 6]) for k in range(len(names)))

    def node_value(name: str) -> Any:
        kind, default = _NODE[name]
        if name in explicit:
            sources[name] = 'parameter'
            return _coerce(name, kind, explicit[name], 'parameter')
        if name in config:
            sources[name] = config_name
            return _coerce(name, kind, config[name], config_name)
        sources[name] = 'default'
        return default

    control_rate = node_value('control_rate')
    if run and 'control_rate' in config:
        other = _coerce('control_rate', 'float', config['control_rate'], config_name)
        if not _same(other, control_rate):
            raise ConfigError(
                f'parameter control_rate={config["control_rate"]!r} ({config_name}) conflicts '
                f"with the run's control_rate {control_rate:g} Hz (parameter); drop it"
            )
    diagnostics_rate = node_value('diagnostics_rate')
    object_state = node_value('object_state')
    for name, v in (('control_rate', control_rate), ('diagnostics_rate', diagnostics_rate)):
        if not v > 0:
            raise ConfigError(f'parameter {name}={v!r} ({sources[name]}): must be > 0')

    robots = []
    for rn in names:
        vals = {}
        per = cfg_robots.get(rn) or {}
        for name, (kind, default) in _ROBOT.items():
            label = name if legacy else f'{rn}.{name}'
            for key, where, pool in (
                (f'{rn}.{name}', 'parameter', explicit),
                (name, 'parameter', explicit),
                (name, f'{config_name} robots.{rn}', per),
                (name, config_name, config),
            ):
                if key in pool:
                    vals[name] = _coerce(label, kind, pool[key], where)
                    sources[label] = where
                    break
            else:
                vals[name] = default
                sources[label] = 'default'
            if name in facts:
                own = facts[name]
                if sources[label] != 'default' and not _same(vals[name], own):
                    raise ConfigError(
                        f'parameter {label}={vals[name]!r} ({sources[label]}) conflicts with '
                        f'params {params} (mmr_description: {own!r}); drop it'
                    )
                vals[name] = own
                sources[label] = 'params'
        _validate_robot(vals, lambda n, rn=rn: n if legacy else f'{rn}.{n}', sources, control_rate)
        robots.append(RobotConfig(rn, vals))
    _validate_team(robots, legacy)
    return HwConfig(
        robots=tuple(robots),
        control_rate=float(control_rate),
        diagnostics_rate=float(diagnostics_rate),
        object_state=bool(object_state),
        params=params,
        grasps=grasps,
        sources=sources,
    )


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) or isinstance(b, float):
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    return a == b


def _validate_robot(p: dict, label, sources: dict, control_rate: float) -> None:
    def need(cond: bool, name: str, why: str) -> None:
        if not cond:
            lab = label(name)
            raise ConfigError(f'parameter {lab}={p[name]!r} ({sources.get(lab, "?")}): {why}')

    for name in ('wheel_radius', 'wheel_separation'):
        need(p[name] is not None, name, 'required: give it, or params (mmr_description)')
    m = len(p['servo_ids'])
    need(len(p['joint_names']) == 2 + m, 'joint_names', 'need 2 wheel joints, then one per servo')
    for name in ('servo_directions', 'joint_offsets', 'arm_torque_limits'):
        need(len(p[name]) == m, name, f'need one entry per servo id ({m})')
    need(len(set(p['servo_ids'])) == m, 'servo_ids', 'ids must be distinct')
    need(
        p['wheel_command'] in ('velocity', 'admittance'),
        'wheel_command',
        "must be 'velocity' or 'admittance'",
    )
    need(all(0 <= i <= 252 for i in p['servo_ids']), 'servo_ids', 'ids are 0..252')
    need(all(abs(d) == 1 for d in p['servo_directions']), 'servo_directions', 'each +1 or -1')
    need(bool(p['dynamixel_port']), 'dynamixel_port', 'set the Dynamixel bus port')
    need(bool(p['base_port']), 'base_port', 'set the host XBee port')
    need(p['xbee_api_mode'] in (1, 2), 'xbee_api_mode', 'must be 1 or 2')
    try:
        int(p['base_address'], 16)
    except ValueError:
        need(False, 'base_address', 'must be a hex string such as 0x0013A20040000001')
    for k in (
        'base_rate',
        'heartbeat_rate',
        'watchdog_timeout',
        'board_watchdog',
        'wheel_radius',
        'wheel_separation',
        'gear_ratio',
        'wheel_torque_limit',
        'wheel_virtual_inertia',
        'wheel_max_speed',
        'encoder_counts_per_rev',
        'dynamixel_baud',
        'dynamixel_latency',
        'base_baud',
        'servo_torque_per_amp',
        'velocity_filter_omega_n',
        'velocity_filter_zeta',
    ):
        need(p[k] > 0, k, 'must be > 0')
    need(all(v > 0 for v in p['arm_torque_limits']), 'arm_torque_limits', 'each must be > 0')
    need(p['wheel_virtual_damping'] >= 0, 'wheel_virtual_damping', 'must be >= 0')
    need(p['board_watchdog'] >= 0.02, 'board_watchdog', 'must be >= 0.02 s')
    need(p['base_rate'] <= control_rate, 'base_rate', f'must be <= control_rate {control_rate:g}')
    need(
        len(p['wheel_directions']) == 2 and all(abs(d) == 1 for d in p['wheel_directions']),
        'wheel_directions',
        'two entries, each +1 or -1',
    )
    need(len(p['initial_pose']) == 3, 'initial_pose', 'x, y, yaw')
    need(p['max_comm_errors'] >= 1, 'max_comm_errors', 'must be >= 1')
    need(p['odometry_prediction_max'] >= 0, 'odometry_prediction_max', 'must be >= 0')
    need(
        p['team_stop_timeout'] == 0 or p['team_stop_timeout'] >= p['watchdog_timeout'],
        'team_stop_timeout',
        f'must be 0 (off) or >= watchdog_timeout {p["watchdog_timeout"]:g} s',
    )
    need(
        p['radio_timeout'] == 0 or p['radio_timeout'] >= 2.0 / p['base_rate'],
        'radio_timeout',
        f'must be 0 (off) or >= two base periods ({2.0 / p["base_rate"]:g} s)',
    )


def _validate_team(robots: list[RobotConfig], legacy: bool) -> None:
    """Robots are distinct devices: own Dynamixel bus, own board address on a shared radio."""
    buses: dict[str, str] = {}
    boards: dict[tuple[str, int], str] = {}
    radios: dict[str, RobotConfig] = {}
    for r in robots:
        port = r['dynamixel_port']
        if port in buses:
            raise ConfigError(
                f'parameter {r.name}.dynamixel_port={port!r}: also the bus of {buses[port]}; '
                'each robot has its own Dynamixel bus'
            )
        buses[port] = r.name
        key = (r['base_port'], int(r['base_address'], 16))
        if key in boards:
            raise ConfigError(
                f'parameter {r.name}.base_address={r["base_address"]!r}: also the board of '
                f'{boards[key]} on {r["base_port"]!r}'
            )
        boards[key] = r.name
        first = radios.setdefault(r['base_port'], r)
        for k in ('base_baud', 'xbee_api_mode'):
            if r[k] != first[k]:
                raise ConfigError(
                    f'parameter {r.name}.{k}={r[k]!r}: {first.name} shares the host radio '
                    f'{r["base_port"]!r} with {k}={first[k]!r}'
                )
