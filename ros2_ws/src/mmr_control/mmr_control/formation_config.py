# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Formation scenario files (``kind: formation``, Ch. 3.5): load and validate, pure.

The shipped ones are ``mmr_bringup/scenarios/formation_*.yaml`` (``mmr list``).

Schema (every key required unless marked optional; unknown keys are errors)::

    kind: formation                  # the scenario kind (mmr_bringup.scenarios)
    name: formation_sinusoid       # = the file name
    description: "..."               # optional: one line for `mmr list`
    thesis: "Ch. 3.5, Figs. 3.5-3.6" # optional: the thesis section it reproduces
    params: mob_ets                  # mmr_description parameter set of the followers
    control_period: 0.005            # [s] (Ch. 3.5: 5 ms)
    duration: 45.0                   # [s] sim time of a run
    leader:
      start: [x, y, phi]             # [m, m, rad], Ch. 3.5
      end: [x, y, phi]
      duration: 40.0                 # [s] of the rest-to-rest motion (not printed: chosen)
      periods: 1                     # sine periods along the path (0: straight line)
      gains: {k_x: 2.0, k_y: 8.0, k_phi: 4.0, k_u: 10.0}   # optional, VirtualLeader
    formation: {d, p, K_lf: [.,.], rate_limit: [.,.], v_max, w_max}   # FormationGains
    platform: {K_o, K_w, K_a, rho_o, rho_w, rho_a, lambda_f, theta_scale}  # optional keys
    arm: {q_hold: [4 angles], bandwidth}   # [rad], [rad/s]: the arm held still by a joint PD
    followers:
      - name: mmr1
        start: [x, y, phi]
        ranges: [[l_min, l_max, psi_min, psi_max], ...]   # [m, m, rad, rad], one per phase
        switch_x: [x_1, ...]         # leader x [m] where phase j ends (len(ranges) - 1)
    corridor: {x: [x0, x1], y: [y_low, y_high]}   # optional: virtual walls (segments)
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from mmr_control.formation import (
    FormationGains,
    FormationRanges,
    LeaderTrajectory,
    RangeSchedule,
)
from mmr_control.platform_vdc import PlatformGains
from mmr_control.scenario import ScenarioError, read_scenario

__all__ = ['FollowerConfig', 'FormationScenario', 'FormationConfigError']


class FormationConfigError(ValueError):
    """A bad formation scenario file; the message names the key."""


@dataclass(frozen=True)
class FollowerConfig:
    name: str
    start: tuple[float, float, float]
    schedule: RangeSchedule


#: A name used as a path component (the run folder) or a ROS namespace.
_SAFE_NAME = re.compile(r'[A-Za-z0-9_-][A-Za-z0-9_.-]{0,99}')
_ROBOT_NAME = re.compile(r'[A-Za-z][A-Za-z0-9_]{0,62}')
#: The VirtualLeader gains a scenario may set (``leader.gains``).
_LEADER_GAINS = ('k_x', 'k_y', 'k_phi', 'k_u')


def _is_number(v: Any) -> bool:
    """An int or float of YAML (``true`` and ``'1.5'`` are not numbers)."""
    return isinstance(v, int | float) and not isinstance(v, bool)


def _num(v: Any, where: str, low: float | None = None, strict: bool = True, inf: bool = False):
    """A finite number (``inf``: +inf too), above ``low`` (``strict``) or at least it."""
    try:
        f = float(v) if _is_number(v) else math.nan
    except OverflowError:  # an integer beyond a double's range
        f = math.nan
    ok = not math.isnan(f) and (math.isfinite(f) or (inf and f > 0))
    ok = ok and (low is None or (f > low if strict else f >= low))
    if not ok:
        what = '' if low is None else f' > {low}' if strict else f' >= {low}'
        raise FormationConfigError(f'{where}: expected a number{what}, got {v!r}')
    return f


def _vec(d: dict, key: str, n: int, where: str) -> tuple[float, ...]:
    v = d.get(key)
    if not (isinstance(v, list) and len(v) == n and all(map(_is_number, v))):
        raise FormationConfigError(f'{where}.{key}: expected {n} numbers, got {v!r}')
    return tuple(_num(x, f'{where}.{key}[{i}]') for i, x in enumerate(v))  # finite ones


def _keys(d, allowed: set, required: set, where: str) -> None:
    if not isinstance(d, dict):
        raise FormationConfigError(f'{where}: expected a mapping, got {d!r}')
    unknown = set(d) - allowed
    if unknown:
        raise FormationConfigError(f'{where}: unknown key(s) {sorted(unknown, key=str)}')
    missing = required - set(d)
    if missing:
        raise FormationConfigError(f'{where}: missing key(s) {sorted(missing)}')


@dataclass(frozen=True)
class FormationScenario:
    """A validated formation scenario (module docstring)."""

    name: str
    params: str
    control_period: float
    duration: float
    leader_start: tuple[float, float, float]
    leader_end: tuple[float, float, float]
    leader_duration: float
    leader_periods: float
    leader_gains: dict
    formation: FormationGains
    platform: PlatformGains
    theta_scale: float
    q_hold: tuple[float, ...]
    arm_bandwidth: float
    followers: tuple[FollowerConfig, ...]
    corridor: dict | None
    path: str = ''
    description: str = ''
    thesis: str = ''

    #: The scenario kind of this class (``kind`` key of the file).
    kind = 'formation'

    @property
    def follower_names(self) -> list[str]:
        return [f.name for f in self.followers]

    def follower(self, name: str) -> FollowerConfig:
        for f in self.followers:
            if f.name == name:
                return f
        raise FormationConfigError(
            f'robot {name!r} is not a follower of {self.name} ({", ".join(self.follower_names)})'
        )

    def trajectory(self) -> LeaderTrajectory:
        return LeaderTrajectory(
            self.leader_start, self.leader_end, self.leader_duration, self.leader_periods
        )

    def walls(self) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        """The corridor's two walls as segments ((x0, y), (x1, y)) [m]; [] without one."""
        if self.corridor is None:
            return []
        (x0, x1), (ya, yb) = self.corridor['x'], self.corridor['y']
        return [((x0, ya), (x1, ya)), ((x0, yb), (x1, yb))]

    def world(self) -> dict:
        """World description for ``mmr_sim`` (robots without object, arms at q_hold)."""
        return {
            'params': self.params,
            'robots': [
                {'name': f.name, 'base': list(f.start), 'q_arm': list(self.q_hold)}
                for f in self.followers
            ],
        }

    def to_dict(self) -> dict:
        """The scenario as a mapping that :meth:`from_dict` reads back to an equal one."""
        out: dict = {'kind': 'formation', 'name': self.name}
        if self.description:
            out['description'] = self.description
        if self.thesis:
            out['thesis'] = self.thesis
        leader = {
            'start': list(self.leader_start),
            'end': list(self.leader_end),
            'duration': self.leader_duration,
            'periods': self.leader_periods,
        }
        if self.leader_gains:
            leader['gains'] = dict(self.leader_gains)
        out.update(
            {
                'params': self.params,
                'control_period': self.control_period,
                'duration': self.duration,
                'leader': leader,
                'formation': {
                    k: (list(v) if isinstance(v, tuple) else v)
                    for k, v in asdict(self.formation).items()
                },
                'platform': {**asdict(self.platform), 'theta_scale': self.theta_scale},
                'arm': {'q_hold': list(self.q_hold), 'bandwidth': self.arm_bandwidth},
                'followers': [
                    {
                        'name': f.name,
                        'start': list(f.start),
                        'ranges': [
                            [r.l_min, r.l_max, r.psi_min, r.psi_max] for r in f.schedule.ranges
                        ],
                        'switch_x': list(f.schedule.until_x),
                    }
                    for f in self.followers
                ],
            }
        )
        if self.corridor is not None:
            out['corridor'] = {k: list(v) for k, v in self.corridor.items()}
        return out

    @classmethod
    def from_dict(cls, d: dict, path: str = '') -> FormationScenario:
        top = {
            'kind',
            'description',
            'thesis',
            'name',
            'params',
            'control_period',
            'duration',
            'leader',
            'formation',
            'platform',
            'arm',
            'followers',
            'corridor',
        }
        _keys(d, top, top - {'platform', 'corridor', 'kind', 'description', 'thesis'}, 'scenario')
        if d.get('kind', 'formation') != 'formation':
            raise FormationConfigError(f'kind: {d["kind"]!r} is not a formation scenario')
        if not (isinstance(d['name'], str) and _SAFE_NAME.fullmatch(d['name'])):
            raise FormationConfigError(
                f'name: {d["name"]!r} names the run folder (runs/<name>-<time>): letters, digits, '
                '"_", "-" and "." only, not starting with "."'
            )
        if d['params'] not in ('thesis_sim', 'mob_ets'):
            raise FormationConfigError(f'params: unknown parameter set {d["params"]!r}')
        dt = _num(d['control_period'], 'control_period', 0.0)
        dur = _num(d['duration'], 'duration', 0.0)
        for key in ('description', 'thesis'):
            if not isinstance(d.get(key, ''), str):
                raise FormationConfigError(f'{key}: expected one line of text, got {d[key]!r}')
        ld = d['leader']
        _keys(
            ld,
            {'start', 'end', 'duration', 'periods', 'gains'},
            {'start', 'end', 'duration', 'periods'},
            'leader',
        )
        leader_duration = _num(ld['duration'], 'leader.duration', 0.0)
        leader_periods = _num(ld['periods'], 'leader.periods', 0.0, strict=False)
        leader_gains = ld.get('gains') or {}
        _keys(leader_gains, set(_LEADER_GAINS), set(), 'leader.gains')
        leader_gains = {
            k: _num(v, f'leader.gains.{k}', 0.0, strict=False) for k, v in leader_gains.items()
        }
        fo = d['formation']
        _keys(fo, set(FormationGains.__dataclass_fields__), set(), 'formation')
        kw: dict[str, Any] = {}
        for k, v in fo.items():
            if k == 'p':
                if not (isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 16):
                    raise FormationConfigError(
                        f'formation.p: expected the bump order, a whole number 1..16, got {v!r}'
                    )
                kw[k] = v
            elif k in ('K_lf', 'rate_limit', 'accel_limit'):
                if not (isinstance(v, list) and len(v) == 2):
                    raise FormationConfigError(f'formation.{k}: expected 2 numbers, got {v!r}')
                inf = k == 'accel_limit'
                kw[k] = tuple(_num(x, f'formation.{k}[{i}]', 0.0, inf=inf) for i, x in enumerate(v))
            else:
                kw[k] = _num(v, f'formation.{k}', 0.0)
        try:
            formation = FormationGains(**kw)
        except (TypeError, ValueError) as e:
            raise FormationConfigError(f'formation: {e}') from None
        pl = d.get('platform')
        pl = {} if pl is None else pl
        _keys(pl, set(PlatformGains.__dataclass_fields__) | {'theta_scale'}, set(), 'platform')
        # tau_max may be .inf: no torque bound (the default).
        pl = {
            k: _num(v, f'platform.{k}', 0.0, strict=False, inf=k == 'tau_max')
            for k, v in pl.items()
        }
        theta_scale = _num(pl.pop('theta_scale', 1.0), 'platform.theta_scale', 0.0)
        try:
            platform = PlatformGains(**pl)
        except (TypeError, ValueError) as e:
            raise FormationConfigError(f'platform: {e}') from None
        arm = d['arm']
        _keys(arm, {'q_hold', 'bandwidth'}, {'q_hold', 'bandwidth'}, 'arm')
        bandwidth = _num(arm['bandwidth'], 'arm.bandwidth')
        if not 0.0 < bandwidth < 0.5 / dt:
            raise FormationConfigError(
                f'arm.bandwidth: must be in (0, {0.5 / dt}) [rad/s] at this control period'
            )
        followers = []
        if not isinstance(d['followers'], list) or not d['followers']:
            raise FormationConfigError('followers: expected a non-empty list')
        for i, f in enumerate(d['followers']):
            where = f'followers[{i}]'
            _keys(f, {'name', 'start', 'ranges', 'switch_x'}, {'name', 'start', 'ranges'}, where)
            if not (isinstance(f['name'], str) and _ROBOT_NAME.fullmatch(f['name'])):
                raise FormationConfigError(
                    f'{where}.name: {f["name"]!r} is not a robot namespace (a letter, then '
                    'letters, digits and "_")'
                )
            ranges, switch_x = f['ranges'], f.get('switch_x', [])
            if not (isinstance(ranges, list) and ranges):
                raise FormationConfigError(
                    f'{where}.ranges: expected a list of [l_min, l_max, psi_min, psi_max]'
                )
            if not isinstance(switch_x, list):
                raise FormationConfigError(f'{where}.switch_x: expected a list, got {switch_x!r}')
            try:
                ranges = tuple(
                    FormationRanges(*_vec({'r': r}, 'r', 4, f'{where}.ranges[{j}]'))
                    for j, r in enumerate(ranges)
                )
                switch = tuple(_num(x, f'{where}.switch_x[{j}]') for j, x in enumerate(switch_x))
                sched = RangeSchedule(ranges, switch)
            except FormationConfigError:
                raise
            except ValueError as e:
                raise FormationConfigError(f'{where}.ranges: {e}') from None
            followers.append(FollowerConfig(f['name'], _vec(f, 'start', 3, where), sched))
        if len({f.name for f in followers}) != len(followers):
            raise FormationConfigError('followers: names must be unique')
        corridor = d.get('corridor')
        if corridor is not None:
            _keys(corridor, {'x', 'y'}, {'x', 'y'}, 'corridor')
            cx, cy = _vec(corridor, 'x', 2, 'corridor'), _vec(corridor, 'y', 2, 'corridor')
            if not (cx[0] < cx[1] and cy[0] < cy[1]):
                raise FormationConfigError('corridor: x and y must be increasing pairs')
            corridor = {'x': cx, 'y': cy}
        out = cls(
            name=str(d['name']),
            params=d['params'],
            control_period=dt,
            duration=dur,
            leader_start=_vec(ld, 'start', 3, 'leader'),
            leader_end=_vec(ld, 'end', 3, 'leader'),
            leader_duration=leader_duration,
            leader_periods=leader_periods,
            leader_gains=leader_gains,
            formation=formation,
            platform=platform,
            theta_scale=theta_scale,
            q_hold=_vec(arm, 'q_hold', 4, 'arm'),
            arm_bandwidth=bandwidth,
            followers=tuple(followers),
            corridor=corridor,
            path=path,
            description=str(d.get('description', '')),
            thesis=str(d.get('thesis', '')),
        )
        try:
            out.trajectory()
        except ValueError as e:
            raise FormationConfigError(f'leader: {e}') from None
        return out

    @classmethod
    def load(cls, path: str | Path) -> FormationScenario:
        p = Path(path)
        if not p.is_file():
            raise FormationConfigError(f'no scenario file {str(p)!r}')
        try:
            # The transport scenarios' reader: the same YAML errors, a variant resolved.
            d = read_scenario(p)
        except ScenarioError as e:
            raise FormationConfigError(str(e)) from None
        if not isinstance(d, dict):
            raise FormationConfigError(f'{p}: a scenario must be a YAML mapping, got {d!r}')
        return cls.from_dict(d, str(p))
