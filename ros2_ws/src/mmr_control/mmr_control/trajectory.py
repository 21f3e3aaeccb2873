# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Desired object trajectories with bounded derivatives up to third order (Assumption 4.1).

The thesis gives its trajectories as a start and a goal in (x, y, z, β) — position of the
object's centre of gravity in the world frame [m] and yaw β about the world z axis [rad] — with
"a sinusoidal trajectory along the Y-axis" for most of them (Ch. 4.5, 4.6, 5.5, 5.6, 6.4), and
once by its velocity (Ch. 7.4). Assumption 4.1 (printed "Assumption 3.1" in Ch. 4.3) asks the
desired trajectory to be smooth with bounded first, second and third derivatives; the
controllers use the desired twist and its derivative, and the derivative of the required
velocity, so the third derivative must exist and be bounded.

* :class:`PointToPoint` moves along the straight line with the septic time scaling
  ``s(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷`` (τ = t/T), whose first three derivatives vanish at both
  ends, optionally with ``A sin(2π n s)`` added along y (n a multiple of 1/2, so the sine is
  zero at both ends too). Before 0 it rests at the start, after T at the goal: every derivative
  up to the third is continuous everywhere.
* :class:`VelocityTrajectory` integrates the Ch. 7.4 velocity
  ``ẋ_od = [cos(sin t + π/2), sin(sin t + π/2), 0, cos t + 0.01 cos t]``.

The thesis does not give durations nor sinusoid amplitudes; the scenario files choose them and
say so.

Orientation is a yaw about the world z axis only (roll = pitch = 0), as in every thesis
trajectory. Twists are returned in the VDC body-frame convention (Ch. 2.2, (4.1)): ``^oV =
[R^T ṗ; R^T ω]``, linear first.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from mmr_control.rotations import rot_z
from mmr_control.spatial import cross

__all__ = [
    'TrajectorySample',
    'ObjectTrajectory',
    'PointToPoint',
    'VelocityTrajectory',
    'trajectory_from_config',
    'derivative_bounds',
    'check_workspace',
]


@dataclass(frozen=True)
class TrajectorySample:
    """The desired object state at one instant.

    Attributes
    ----------
    t : float
        Time [s].
    x : (4,) ndarray
        (x, y, z, β): position in the world frame [m] and yaw [rad].
    dx, ddx, dddx : (4,) ndarray
        First, second and third time derivatives of ``x`` [m/s^k, rad/s^k].
    """

    t: float
    x: np.ndarray
    dx: np.ndarray
    ddx: np.ndarray
    dddx: np.ndarray

    @property
    def position(self) -> np.ndarray:
        """Desired position of {O} in the world frame, (3,) [m]."""
        return self.x[:3]

    @property
    def rotation(self) -> np.ndarray:
        """Desired orientation ^wR_o, (3, 3): a yaw β about the world z axis."""
        return rot_z(self.x[3])

    @property
    def twist(self) -> np.ndarray:
        """Desired body twist ^oV_d = [R^T ṗ; R^T ω], (6,) [m/s, rad/s] (VDC convention)."""
        rt = self.rotation.T
        return np.concatenate([rt @ self.dx[:3], [0.0, 0.0, self.dx[3]]])

    @property
    def twist_dot(self) -> np.ndarray:
        """Time derivative of ^oV_d, (6,) [m/s², rad/s²].

        d/dt(R^T ṗ) = R^T p̈ − ω_b × (R^T ṗ), since Ṙ = R [ω_b]×; ω_b = (0, 0, β̇) for a yaw.
        """
        rt = self.rotation.T
        v_b = rt @ self.dx[:3]
        w_b = np.array([0.0, 0.0, self.dx[3]])
        return np.concatenate([rt @ self.ddx[:3] - cross(w_b, v_b), [0.0, 0.0, self.ddx[3]]])


class ObjectTrajectory(ABC):
    """Base class: a desired object trajectory over [0, duration]."""

    duration: float

    @abstractmethod
    def sample(self, t: float) -> TrajectorySample:
        """The desired object state at time ``t`` [s] (at rest outside [0, duration])."""

    def start(self) -> TrajectorySample:
        return self.sample(0.0)


def _septic(t: float, duration: float) -> tuple[float, float, float, float]:
    """Septic time scaling s(t) and its first three time derivatives; clamped outside [0, T]."""
    if t <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    if t >= duration:
        return 1.0, 0.0, 0.0, 0.0
    T = duration
    u = t / T
    s = u**4 * (35.0 - 84.0 * u + 70.0 * u**2 - 20.0 * u**3)
    ds = u**3 * (140.0 - 420.0 * u + 420.0 * u**2 - 140.0 * u**3) / T
    dds = u**2 * (420.0 - 1680.0 * u + 2100.0 * u**2 - 840.0 * u**3) / T**2
    ddds = u * (840.0 - 5040.0 * u + 8400.0 * u**2 - 4200.0 * u**3) / T**3
    return s, ds, dds, ddds


class PointToPoint(ObjectTrajectory):
    """Straight line from ``start`` to ``goal`` with an optional sinusoid along world y.

    Parameters
    ----------
    start, goal : sequence of 4 floats
        (x, y, z, β) [m, m, m, rad].
    duration : float
        Time to go from start to goal, T [s] > 0.
    amplitude : float
        Sinusoid amplitude A along y [m] (0: straight line).
    periods : float
        Number n of sine periods over the motion; a multiple of 1/2, so the offset
        ``A sin(2π n s)`` is zero at both ends.
    """

    def __init__(
        self,
        start,
        goal,
        duration: float,
        amplitude: float = 0.0,
        periods: float = 1.0,
    ) -> None:
        self.x0 = _vec4(start, 'start')
        self.xf = _vec4(goal, 'goal')
        if not (math.isfinite(duration) and duration > 0.0):
            raise ValueError(
                f'trajectory duration must be a positive number of seconds, got {duration!r}'
            )
        if not math.isfinite(amplitude):
            raise ValueError(f'trajectory amplitude must be finite, got {amplitude!r}')
        if not (periods > 0 and abs(2.0 * periods - round(2.0 * periods)) < 1e-9):
            raise ValueError(
                f'trajectory periods must be a positive multiple of 0.5 (so the sinusoid is zero '
                f'at start and goal), got {periods!r}'
            )
        self.duration = float(duration)
        self.amplitude = float(amplitude)
        self.periods = float(periods)

    def sample(self, t: float) -> TrajectorySample:
        s, ds, dds, ddds = _septic(t, self.duration)
        delta = self.xf - self.x0
        x = self.x0 + delta * s
        dx, ddx, dddx = delta * ds, delta * dds, delta * ddds
        if self.amplitude != 0.0:
            a, k = self.amplitude, 2.0 * math.pi * self.periods
            ph, d1, d2, d3 = k * s, k * ds, k * dds, k * ddds
            sn, cs = math.sin(ph), math.cos(ph)
            x[1] += a * sn
            dx[1] += a * cs * d1
            ddx[1] += a * (-sn * d1**2 + cs * d2)
            dddx[1] += a * (-cs * d1**3 - 3.0 * sn * d1 * d2 + cs * d3)
        return TrajectorySample(float(t), x, dx, ddx, dddx)


class VelocityTrajectory(ObjectTrajectory):
    """The trajectory of Ch. 7.4, given by its velocity and integrated from ``start``.

    .. math::
        \\dot x_{od} = [\\cos(\\sin t + \\pi/2),\\ \\sin(\\sin t + \\pi/2),\\ 0,\\
                        \\cos t + 0.01 \\cos t]^T

    (x, y, z, β) rates in [m/s] and [rad/s]. ``scale`` multiplies the translational rates and
    ``yaw_scale`` the yaw rate (1 and 1 reproduce the thesis). ``ramp`` > 0 [s] multiplies the
    rates by the septic time scaling r(t) of :class:`PointToPoint` over [0, ramp] (r = 1 after):
    the printed ẋ_od(0) = [0, 1, 0, 1.01] is a velocity step, which robots starting at rest
    cannot follow (0 reproduces the print). The velocity is analytic; the
    position is its integral, tabulated once on a 1 ms grid with Simpson's rule and interpolated
    with cubic Hermite polynomials whose end slopes are the exact velocity (error O(h⁴)).
    """

    _GRID = 1e-3

    def __init__(
        self,
        start,
        duration: float,
        scale: float = 1.0,
        yaw_scale: float = 1.0,
        ramp: float = 0.0,
    ) -> None:
        self.x0 = _vec4(start, 'start')
        if not (math.isfinite(duration) and duration > 0.0):
            raise ValueError(
                f'trajectory duration must be a positive number of seconds, got {duration!r}'
            )
        if not (math.isfinite(ramp) and 0.0 <= ramp < duration):
            raise ValueError(f'trajectory ramp must be in [0, duration) seconds, got {ramp!r}')
        self.duration = float(duration)
        self.scale = float(scale)
        self.yaw_scale = float(yaw_scale)
        self.ramp = float(ramp)
        n = int(math.ceil(self.duration / self._GRID))
        self._t = np.linspace(0.0, n * self._GRID, n + 1)
        v = self._vel(self._t)
        mid = self._vel(self._t[:-1] + 0.5 * self._GRID)
        steps = (self._GRID / 6.0) * (v[:, :-1] + 4.0 * mid + v[:, 1:])  # Simpson per interval
        self._x = self.x0[:, None] + np.concatenate([np.zeros((4, 1)), np.cumsum(steps, axis=1)], 1)
        self._v = v

    def _vel(self, t):
        t = np.asarray(t, dtype=float)
        u = np.sin(t) + math.pi / 2.0
        k = self.scale
        r = np.array([_septic(float(ti), self.ramp)[0] if self.ramp > 0 else 1.0 for ti in t.flat])
        r = r.reshape(t.shape)
        return r * np.array(
            [k * np.cos(u), k * np.sin(u), 0.0 * t, self.yaw_scale * 1.01 * np.cos(t)]
        )

    def _derivs(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        u = math.sin(t) + math.pi / 2.0
        su, cu, st, ct, k, ky = (
            math.sin(u),
            math.cos(u),
            math.sin(t),
            math.cos(t),
            self.scale,
            self.yaw_scale,
        )
        v = np.array([k * cu, k * su, 0.0, ky * 1.01 * ct])
        # d/dt cos(u) = -sin(u) u', u' = cos t;  d/dt sin(u) = cos(u) u'
        a = np.array([-k * su * ct, k * cu * ct, 0.0, -ky * 1.01 * st])
        j = np.array(
            [k * (-cu * ct**2 + su * st), k * (-su * ct**2 - cu * st), 0.0, -ky * 1.01 * ct]
        )
        if self.ramp > 0.0 and t < self.ramp:
            # The septic start r(t): (r v)' = r' v + r a, (r v)'' = r'' v + 2 r' a + r j.
            r, dr, ddr, _ = _septic(t, self.ramp)
            v, a, j = r * v, dr * v + r * a, ddr * v + 2.0 * dr * a + r * j
        return v, a, j

    def sample(self, t: float) -> TrajectorySample:
        if t < 0.0 or t >= self.duration:
            # Outside [0, T) the object rests at the end point (the thesis runs it over [0, T]);
            # at t = 0 it moves at the printed ẋ_od(0) (a run can start in motion,
            # docs/scenarios.md).
            x = self._position(min(max(t, 0.0), self.duration))
            z = np.zeros(4)
            return TrajectorySample(float(t), x, z, z.copy(), z.copy())
        v, a, j = self._derivs(t)
        return TrajectorySample(float(t), self._position(t), v, a, j)

    def _position(self, t: float) -> np.ndarray:
        i = min(int(t / self._GRID), len(self._t) - 2)
        h = self._GRID
        u = (t - self._t[i]) / h
        h00 = 2 * u**3 - 3 * u**2 + 1
        h10 = u**3 - 2 * u**2 + u
        h01 = -2 * u**3 + 3 * u**2
        h11 = u**3 - u**2
        return (
            h00 * self._x[:, i]
            + h10 * h * self._v[:, i]
            + h01 * self._x[:, i + 1]
            + h11 * h * self._v[:, i + 1]
        )


def _vec4(value, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (4,) or not np.all(np.isfinite(arr)):
        raise ValueError(
            f'trajectory {name} must be 4 finite numbers (x, y, z, yaw), got {value!r}'
        )
    return arr


_TYPES = {
    'point_to_point': ('start', 'goal', 'duration'),
    'sinusoid_y': ('start', 'goal', 'duration', 'amplitude'),
    'velocity_ch7': ('start', 'duration'),
}


def trajectory_from_config(cfg: dict) -> ObjectTrajectory:
    """Build a trajectory from its scenario mapping.

    ``{type: point_to_point, start: [x, y, z, yaw], goal: [...], duration: T}``,
    ``{type: sinusoid_y, ..., amplitude: A, periods: n}`` or
    ``{type: velocity_ch7, start: [...], duration: T, scale: 1, yaw_scale: 1, ramp: 0}``.
    A missing or unknown key is a ValueError naming it.
    """
    if not isinstance(cfg, dict):
        raise ValueError(f'trajectory must be a mapping, got {type(cfg).__name__}')
    kind = cfg.get('type')
    if kind not in _TYPES:
        raise ValueError(f'trajectory.type must be one of {sorted(_TYPES)}, got {kind!r}')
    allowed = (
        set(_TYPES[kind])
        | {'type'}
        | (
            {'periods'}
            if kind == 'sinusoid_y'
            else {'scale', 'yaw_scale', 'ramp'}
            if kind == 'velocity_ch7'
            else set()
        )
    )
    for key in _TYPES[kind]:
        if key not in cfg:
            raise ValueError(f'trajectory.{key} is required for type {kind}')
    unknown = sorted(set(cfg) - allowed)
    if unknown:
        raise ValueError(
            f'trajectory: unknown key(s) {unknown} for type {kind}; allowed: {sorted(allowed)}'
        )
    if kind == 'velocity_ch7':
        return VelocityTrajectory(
            cfg['start'],
            cfg['duration'],
            cfg.get('scale', 1.0),
            cfg.get('yaw_scale', 1.0),
            cfg.get('ramp', 0.0),
        )
    return PointToPoint(
        cfg['start'],
        cfg['goal'],
        cfg['duration'],
        amplitude=cfg.get('amplitude', 0.0),
        periods=cfg.get('periods', 1.0),
    )


def derivative_bounds(traj: ObjectTrajectory, samples: int = 2001) -> tuple[float, float, float]:
    """Sampled max norms (ε1, ε2, ε3) of the first three derivatives (Assumption 4.1)."""
    ts = np.linspace(0.0, traj.duration, samples)
    out = np.zeros(3)
    for t in ts:
        s = traj.sample(float(t))
        out = np.maximum(out, [np.linalg.norm(s.dx), np.linalg.norm(s.ddx), np.linalg.norm(s.dddx)])
    return float(out[0]), float(out[1]), float(out[2])


def check_workspace(traj: ObjectTrajectory, workspace: dict, samples: int = 2001) -> None:
    """Raise ValueError if the desired object position leaves ``workspace``.

    ``workspace`` maps any of ``x``, ``y``, ``z`` to ``[low, high]`` [m]; the message names the
    first time and coordinate out of bounds.
    """
    bounds = {}
    for key, value in workspace.items():
        if key not in ('x', 'y', 'z'):
            raise ValueError(f'workspace: unknown axis {key!r} (use x, y, z)')
        lo, hi = (float(v) for v in value)
        if not lo < hi:
            raise ValueError(f'workspace.{key} must be [low, high] with low < high, got {value!r}')
        bounds['xyz'.index(key)] = (lo, hi, key)
    for t in np.linspace(0.0, traj.duration, samples):
        p = traj.sample(float(t)).position
        for i, (lo, hi, key) in bounds.items():
            if not lo <= p[i] <= hi:
                raise ValueError(
                    f'the object trajectory leaves the workspace: at t = {t:.2f} s, '
                    f'{key} = {p[i]:.3f} m is outside [{lo}, {hi}] m'
                )
