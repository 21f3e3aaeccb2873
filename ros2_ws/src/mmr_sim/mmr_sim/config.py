# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The world schema of the simulation: a plain dict (YAML) validated into dataclasses.

Every key is checked; an unknown key or a bad value raises ``ValueError`` naming the key path
(e.g. ``robots[1].grasp``). The schema is documented in ``docs/sim.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

#: Parameter sets the description package provides (``mmr_description.PARAMETER_SETS``).
KNOWN_PARAMS = ('thesis_sim', 'mob_ets')


@dataclass(frozen=True)
class RobotConfig:
    """One mobile manipulator.

    Either ``grasp`` (the grasp frame {T_ic} in the object frame, ^oT_ic, as x y z [m] roll pitch
    yaw [rad]; the base pose and arm angles are solved so the grasp frame lands there) or
    ``base`` (x y [m], phi [rad]) with ``q_arm`` (arm joint angles [rad]); or all three: a grasp
    with its placement already solved (what a run's bringup writes, from
    :mod:`mmr_control.placement`), checked to put the grasp frame on the object.
    """

    name: str
    grasp: tuple[float, ...] | None = None
    q_arm_guess: tuple[float, ...] | None = None
    base: tuple[float, float, float] | None = None
    q_arm: tuple[float, ...] | None = None
    #: With ``grasp``: the platform heading φ [rad] in the world to solve for (None: the
    #: solution nearest ``q_arm_guess``). A nonholonomic platform can only drive along its
    #: heading, so a robot that must follow the object should face the direction of travel.
    heading: float | None = None
    #: The robot's velocity at the start: platform ``(v [m/s] along its heading, ω [rad/s])``
    #: and the actuated joints' rates [rad/s] (wheels, arm; the state order); None: at rest.
    #: What a run that starts in motion writes (``world.start_in_motion``, mmr_bringup).
    base_velocity: tuple[float, float] | None = None
    joint_velocities: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Disturbance:
    """An external wrench applied during [start, start + duration) [s] of sim time.

    ``target`` is ``object`` or ``<robot>/<link>`` (e.g. ``mmr1/link_3``); ``wrench`` is
    [fx fy fz tx ty tz] [N, N.m] about the target frame's origin, expressed in ``frame``:
    ``world`` or ``body`` (the target's own frame).
    """

    target: str
    start: float
    duration: float
    wrench: tuple[float, ...]
    frame: str = 'world'


@dataclass(frozen=True)
class Friction:
    """Coulomb coefficients [-] (Bullet multiplies the two bodies' coefficients at a contact)."""

    ground: float = 1.0
    wheel_lateral: float = 1.5
    wheel_rolling: float = 0.0
    wheel_spinning: float = 0.0
    caster: float = 0.0


@dataclass(frozen=True)
class Truth:
    """Deviations of the simulated bodies from the nominal URDF (the "true" plant).

    Keys are ``object``, ``<link>`` (that link of every robot) or ``<robot>/<link>``; a robot-
    specific key wins over the all-robot key. ``mass_scale`` and ``inertia_scale`` multiply the
    URDF mass and rotational inertia [-]; ``joint_friction`` is a Coulomb friction torque [N.m]
    on ``<joint>`` or ``<robot>/<joint>``.
    """

    mass_scale: Mapping[str, float] = field(default_factory=dict)
    inertia_scale: Mapping[str, float] = field(default_factory=dict)
    joint_friction: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class WorldConfig:
    """Everything that defines one simulated world. Build it with :meth:`from_dict`."""

    params: str = 'thesis_sim'
    robots: tuple[RobotConfig, ...] = ()
    #: Object frame {O} in the world: x y z [m] roll pitch yaw [rad]; None: no object.
    object_pose: tuple[float, ...] | None = None
    #: The object's twist at the start: linear velocity of {O}'s origin and angular velocity,
    #: both in the world [m/s, rad/s]; None: at rest.
    object_twist: tuple[float, ...] | None = None
    physics_dt: float = 1e-3
    control_period: float = 5e-3
    gravity: float = -9.81
    #: Per-joint torque limit [N.m] (joint name, all robots); unlisted: the URDF effort limit.
    torque_limits: Mapping[str, float] = field(default_factory=dict)
    friction: Friction = field(default_factory=Friction)
    truth: Truth = field(default_factory=Truth)
    disturbances: tuple[Disturbance, ...] = ()
    #: Largest force/torque each grasp constraint may apply [N] (Bullet's maxForce).
    grasp_max_force: float = 1e7
    #: Bullet constraint solver iterations per physics step [-].
    solver_iterations: int = 20

    @property
    def substeps(self) -> int:
        """Physics steps per control period [-]."""
        return int(round(self.control_period / self.physics_dt))

    @classmethod
    def from_world_file(cls, d: Any, control_period: float, physics_dt: float) -> WorldConfig:
        """A world file's world (``world.yaml`` of a run, docs/sim.md) with the node's timing:
        the file may not set ``physics_dt`` or ``control_period`` (they are the sim's
        ``physics_rate_hz`` and ``control_period`` parameters).

        Raises
        ------
        ValueError
            As :meth:`from_dict`, and for a timing key in the file.
        """
        if not isinstance(d, Mapping):
            raise ValueError(f'world: expected a mapping, got {type(d).__name__}')
        for key in ('physics_dt', 'control_period'):
            if key in d:
                raise ValueError(
                    f'world: sets {key!r}; timing comes from the sim parameters physics_rate_hz '
                    'and control_period'
                )
        return cls.from_dict({**d, 'physics_dt': physics_dt, 'control_period': control_period})

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> WorldConfig:
        """Validate a plain dict (e.g. loaded from YAML) into a :class:`WorldConfig`.

        Raises
        ------
        ValueError
            On an unknown key or a bad value; the message names the key.
        """
        if not isinstance(d, Mapping):
            raise ValueError(f'world: expected a mapping, got {type(d).__name__}')
        allowed = {
            'params',
            'robots',
            'object',
            'physics_dt',
            'control_period',
            'gravity',
            'torque_limits',
            'friction',
            'truth',
            'disturbances',
            'grasp_max_force',
            'solver_iterations',
        }
        _no_unknown(d, allowed, 'world')
        params = d.get('params', 'thesis_sim')
        if params not in KNOWN_PARAMS:
            raise ValueError(f'params: unknown parameter set {params!r}; known: {KNOWN_PARAMS}')
        physics_dt = _pos_float(d.get('physics_dt', 1e-3), 'physics_dt')
        control_period = _pos_float(d.get('control_period', 5e-3), 'control_period')
        ratio = control_period / physics_dt
        if abs(ratio - round(ratio)) > 1e-6 * ratio or round(ratio) < 1:
            raise ValueError(
                f'control_period: {control_period} s is not a whole multiple of '
                f'physics_dt {physics_dt} s'
            )
        gravity = _float(d.get('gravity', -9.81), 'gravity')

        obj = d.get('object')
        object_pose = object_twist = None
        if obj is not None:
            if not isinstance(obj, Mapping):
                raise ValueError('object: expected a mapping with key "pose"')
            _no_unknown(obj, {'pose', 'twist'}, 'object')
            if 'pose' not in obj:
                raise ValueError('object.pose: missing (x y z [m] roll pitch yaw [rad])')
            object_pose = _vec(obj['pose'], 6, 'object.pose')
            if obj.get('twist') is not None:
                object_twist = _vec(obj['twist'], 6, 'object.twist')

        robots_raw = d.get('robots')
        if not isinstance(robots_raw, Sequence) or isinstance(robots_raw, str | bytes):
            raise ValueError('robots: expected a list of at least one robot')
        if len(robots_raw) < 1:
            raise ValueError('robots: at least one robot is needed')
        robots = []
        names = set()
        for i, r in enumerate(robots_raw):
            key = f'robots[{i}]'
            if not isinstance(r, Mapping):
                raise ValueError(f'{key}: expected a mapping')
            _no_unknown(
                r,
                {
                    'name',
                    'grasp',
                    'q_arm_guess',
                    'heading',
                    'base',
                    'q_arm',
                    'base_velocity',
                    'joint_velocities',
                },
                key,
            )
            name = r.get('name', f'mmr{i + 1}')
            if not isinstance(name, str) or not name.isidentifier():
                raise ValueError(f'{key}.name: {name!r} is not a valid ROS name component')
            if name in names:
                raise ValueError(f'{key}.name: duplicate robot name {name!r}')
            names.add(name)
            grasp = _vec(r['grasp'], 6, f'{key}.grasp') if r.get('grasp') is not None else None
            guess = r.get('q_arm_guess')
            guess = _vec(guess, None, f'{key}.q_arm_guess') if guess is not None else None
            base = _vec(r['base'], 3, f'{key}.base') if r.get('base') is not None else None
            q_arm = _vec(r['q_arm'], None, f'{key}.q_arm') if r.get('q_arm') is not None else None
            if (base is None) != (q_arm is None):
                raise ValueError(f'{key}: "base" and "q_arm" go together')
            if grasp is not None and base is not None and (guess or r.get('heading')) is not None:
                raise ValueError(
                    f'{key}: a solved placement (grasp with base and q_arm) takes no '
                    '"q_arm_guess" or "heading"'
                )
            if grasp is None and (base is None or q_arm is None):
                raise ValueError(f'{key}: needs "grasp" (^oT_ic) or both "base" and "q_arm"')
            if grasp is not None and object_pose is None:
                raise ValueError(f'{key}.grasp: a grasp needs an object (key "object")')
            heading = r.get('heading')
            if heading is not None:
                if grasp is None or base is not None:
                    raise ValueError(f'{key}.heading: only with "grasp" (it is solved for)')
                heading = _float(heading, f'{key}.heading')
            bv, jv = r.get('base_velocity'), r.get('joint_velocities')
            if (bv is None) != (jv is None):
                raise ValueError(f'{key}: "base_velocity" and "joint_velocities" go together')
            if bv is not None:
                if base is None:
                    raise ValueError(f'{key}.base_velocity: only with a solved "base" and "q_arm"')
                bv = _vec(bv, 2, f'{key}.base_velocity')
                jv = _vec(jv, None, f'{key}.joint_velocities')
            robots.append(RobotConfig(name, grasp, guess, base, q_arm, heading, bv, jv))

        limits = d.get('torque_limits', {}) or {}
        if not isinstance(limits, Mapping):
            raise ValueError('torque_limits: expected a mapping joint name -> limit [N.m]')
        limits = {str(k): _pos_float(v, f'torque_limits.{k}') for k, v in limits.items()}

        fr = d.get('friction', {}) or {}
        if not isinstance(fr, Mapping):
            raise ValueError('friction: expected a mapping')
        fr_fields = set(Friction.__dataclass_fields__)
        _no_unknown(fr, fr_fields, 'friction')
        friction = Friction(**{k: _nonneg_float(v, f'friction.{k}') for k, v in fr.items()})

        tr = d.get('truth', {}) or {}
        if not isinstance(tr, Mapping):
            raise ValueError('truth: expected a mapping')
        _no_unknown(tr, {'mass_scale', 'inertia_scale', 'joint_friction'}, 'truth')
        truth_kw = {}
        for k in ('mass_scale', 'inertia_scale', 'joint_friction'):
            m = tr.get(k, {}) or {}
            if not isinstance(m, Mapping):
                raise ValueError(f'truth.{k}: expected a mapping name -> value')
            check = _nonneg_float if k == 'joint_friction' else _pos_float
            truth_kw[k] = {str(n): check(v, f'truth.{k}.{n}') for n, v in m.items()}
        truth = Truth(**truth_kw)

        dist_raw = d.get('disturbances', []) or []
        if not isinstance(dist_raw, Sequence) or isinstance(dist_raw, str | bytes):
            raise ValueError('disturbances: expected a list')
        dists = []
        for i, w in enumerate(dist_raw):
            key = f'disturbances[{i}]'
            if not isinstance(w, Mapping):
                raise ValueError(f'{key}: expected a mapping')
            _no_unknown(w, {'target', 'start', 'duration', 'wrench', 'frame'}, key)
            for req in ('target', 'start', 'duration', 'wrench'):
                if req not in w:
                    raise ValueError(f'{key}.{req}: missing')
            target = w['target']
            if not isinstance(target, str) or not (
                target == 'object' or (target.count('/') == 1 and target.split('/')[0] in names)
            ):
                raise ValueError(
                    f'{key}.target: {target!r} is neither "object" nor "<robot>/<link>" '
                    f'with a robot of {sorted(names)}'
                )
            if target == 'object' and object_pose is None:
                raise ValueError(f'{key}.target: "object" but the world has no object')
            frame = w.get('frame', 'world')
            if frame not in ('world', 'body'):
                raise ValueError(f'{key}.frame: {frame!r} is neither "world" nor "body"')
            dists.append(
                Disturbance(
                    target,
                    _nonneg_float(w['start'], f'{key}.start'),
                    _pos_float(w['duration'], f'{key}.duration'),
                    _vec(w['wrench'], 6, f'{key}.wrench'),
                    frame,
                )
            )
        iters = d.get('solver_iterations', 20)
        if isinstance(iters, bool) or not isinstance(iters, int) or iters < 1:
            raise ValueError(f'solver_iterations: {iters!r} is not a positive integer')
        return cls(
            params=params,
            robots=tuple(robots),
            object_pose=object_pose,
            object_twist=object_twist,
            physics_dt=physics_dt,
            control_period=control_period,
            gravity=gravity,
            torque_limits=limits,
            friction=friction,
            truth=truth,
            disturbances=tuple(dists),
            grasp_max_force=_pos_float(d.get('grasp_max_force', 1e7), 'grasp_max_force'),
            solver_iterations=iters,
        )


def _no_unknown(d: Mapping, allowed: set[str], where: str) -> None:
    unknown = set(d) - allowed
    if unknown:
        raise ValueError(f'{where}: unknown key(s) {sorted(unknown)}; allowed: {sorted(allowed)}')


def _float(v: Any, key: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ValueError(f'{key}: {v!r} is not a number')
    f = float(v)
    if not math.isfinite(f):
        raise ValueError(f'{key}: {v!r} is not finite')
    return f


def _pos_float(v: Any, key: str) -> float:
    f = _float(v, key)
    if f <= 0.0:
        raise ValueError(f'{key}: {v!r} must be positive')
    return f


def _nonneg_float(v: Any, key: str) -> float:
    f = _float(v, key)
    if f < 0.0:
        raise ValueError(f'{key}: {v!r} must not be negative')
    return f


def _vec(v: Any, n: int | None, key: str) -> tuple[float, ...]:
    if not isinstance(v, Sequence) or isinstance(v, str | bytes):
        raise ValueError(f'{key}: expected a list of {n if n else "some"} numbers, got {v!r}')
    if n is not None and len(v) != n:
        raise ValueError(f'{key}: expected {n} numbers, got {len(v)}')
    return tuple(_float(x, f'{key}[{i}]') for i, x in enumerate(v))


def rt_priority_error(value: int) -> str | None:
    """What is wrong with a real-time priority for the lab twin (``mmr twin --rt-priority``,
    ``mmr run --twin-rt-priority``) or the run's control loop (``mmr run --rt-priority``), or
    None: 0 (a nice only for the twin, none for the loop) or a SCHED_RR priority 1..99.
    Here, not in :mod:`mmr_sim.twin`, so that ``mmr run`` checks it without PyBullet."""
    return None if 0 <= value <= 99 else f'{value}: 0 (none) or 1..99'
