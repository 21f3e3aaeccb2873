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

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import yaml

from mmr_control.formation import (
    FormationGains,
    FormationRanges,
    LeaderTrajectory,
    RangeSchedule,
)
from mmr_control.platform_vdc import PlatformGains

__all__ = ['FollowerConfig', 'FormationScenario', 'FormationConfigError']


class FormationConfigError(ValueError):
    """A bad formation scenario file; the message names the key."""


@dataclass(frozen=True)
class FollowerConfig:
    name: str
    start: tuple[float, float, float]
    schedule: RangeSchedule


def _vec(d: dict, key: str, n: int, where: str) -> tuple[float, ...]:
    v = d.get(key)
    try:
        arr = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise FormationConfigError(f'{where}.{key}: expected {n} numbers, got {v!r}') from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise FormationConfigError(f'{where}.{key}: expected {n} finite numbers, got {v!r}')
    return tuple(float(x) for x in arr)


def _keys(d, allowed: set, required: set, where: str) -> None:
    if not isinstance(d, dict):
        raise FormationConfigError(f'{where}: expected a mapping, got {d!r}')
    unknown = set(d) - allowed
    if unknown:
        raise FormationConfigError(f'{where}: unknown key(s) {sorted(unknown)}')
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
        if d['params'] not in ('thesis_sim', 'mob_ets'):
            raise FormationConfigError(f'params: unknown parameter set {d["params"]!r}')
        dt = float(d['control_period'])
        if not dt > 0.0:
            raise FormationConfigError(f'control_period: must be > 0 [s], got {dt}')
        dur = float(d['duration'])
        if not dur > 0.0:
            raise FormationConfigError(f'duration: must be > 0 [s], got {dur}')
        ld = d['leader']
        _keys(
            ld,
            {'start', 'end', 'duration', 'periods', 'gains'},
            {'start', 'end', 'duration', 'periods'},
            'leader',
        )
        fo = d['formation']
        _keys(fo, set(FormationGains.__dataclass_fields__), set(), 'formation')
        try:
            formation = FormationGains(
                **{k: (tuple(v) if isinstance(v, list) else v) for k, v in fo.items()}
            )
        except (TypeError, ValueError) as e:
            raise FormationConfigError(f'formation: {e}') from None
        pl = dict(d.get('platform') or {})
        theta_scale = float(pl.pop('theta_scale', 1.0))
        _keys(pl, set(PlatformGains.__dataclass_fields__), set(), 'platform')
        try:
            platform = PlatformGains(**{k: float(v) for k, v in pl.items()})
        except (TypeError, ValueError) as e:
            raise FormationConfigError(f'platform: {e}') from None
        arm = d['arm']
        _keys(arm, {'q_hold', 'bandwidth'}, {'q_hold', 'bandwidth'}, 'arm')
        if not 0.0 < float(arm['bandwidth']) < 0.5 / dt:
            raise FormationConfigError(
                f'arm.bandwidth: must be in (0, {0.5 / dt}) [rad/s] at this control period'
            )
        followers = []
        if not isinstance(d['followers'], list) or not d['followers']:
            raise FormationConfigError('followers: expected a non-empty list')
        for i, f in enumerate(d['followers']):
            where = f'followers[{i}]'
            _keys(f, {'name', 'start', 'ranges', 'switch_x'}, {'name', 'start', 'ranges'}, where)
            try:
                ranges = tuple(FormationRanges(*map(float, r)) for r in f['ranges'])
                sched = RangeSchedule(ranges, tuple(float(x) for x in f.get('switch_x', [])))
            except (TypeError, ValueError) as e:
                raise FormationConfigError(f'{where}.ranges: {e}') from None
            followers.append(FollowerConfig(str(f['name']), _vec(f, 'start', 3, where), sched))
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
            leader_duration=float(ld['duration']),
            leader_periods=float(ld['periods']),
            leader_gains=dict(ld.get('gains') or {}),
            formation=formation,
            platform=platform,
            theta_scale=theta_scale,
            q_hold=_vec(arm, 'q_hold', 4, 'arm'),
            arm_bandwidth=float(arm['bandwidth']),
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
        with open(p) as fh:
            d = yaml.safe_load(fh)
        return cls.from_dict(d, str(p))
