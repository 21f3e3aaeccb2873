# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Pure cores of the wheel side: encoder unwrapping, the second-order velocity filter, odometry
integrated from encoder counts and carried forward to the present, the board's clock on the
host's, and the torque → speed-setpoint mapping for the board's PI loop.
"""

import math
from collections import deque

import numpy as np

from mmr_hw.errors import ConfigError


class EncoderUnwrap:
    """i32 encoder counts (wrapping) → continuous counts [counts]."""

    def __init__(self) -> None:
        self._last: int | None = None
        self.total = 0

    def update(self, raw: int) -> int:
        if self._last is not None:
            d = (raw - self._last + (1 << 31)) % (1 << 32) - (1 << 31)
            self.total += d
        else:
            self.total = raw
        self._last = raw
        return self.total


class SecondOrderFilter:
    r"""Second-order low-pass state-variable filter giving position and velocity (thesis
    Ch. 3.5: "a second order filter is used to compute the right and left velocity").

    .. math:: \ddot x_f = \omega_n^2 (x - x_f) - 2\zeta\omega_n \dot x_f

    discretised exactly for an input that ramps linearly between samples (first-order hold,
    ramp invariant): stable for any sample period, and a constant-speed wheel gives exactly its
    speed at every sample once the transient has died out (a zero-order hold would bias the
    sampled velocity at 20 Hz). The output :math:`\dot x_f` is the velocity estimate [unit/s].

    Parameters
    ----------
    omega_n : float
        Natural frequency [rad/s].
    zeta : float
        Damping ratio [-] (1 = critically damped, no overshoot).
    """

    def __init__(self, omega_n: float, zeta: float = 1.0) -> None:
        if omega_n <= 0.0 or zeta <= 0.0:
            raise ConfigError(f'velocity filter: omega_n={omega_n}, zeta={zeta} must be > 0')
        self.omega_n, self.zeta = omega_n, zeta
        self._a = np.array([[0.0, 1.0], [-(omega_n**2), -2.0 * zeta * omega_n]])
        self._b = np.array([0.0, omega_n**2])
        self._cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self.x = None  # (2,) [x_f, ẋ_f]

    def _discrete(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        key = round(dt, 6)
        if key not in self._cache:
            # States (x_f, ẋ_f, u, u̇): expm gives Φ, Γ0 (from u_k) and Γ1 (from u̇).
            m = np.zeros((4, 4))
            m[:2, :2], m[:2, 2], m[2, 3] = self._a, self._b, 1.0
            e = _expm(m * dt)
            self._cache[key] = e[:2, :2], e[:2, 2], e[:2, 3]
            if len(self._cache) > 64:
                self._cache.pop(next(iter(self._cache)))
        return self._cache[key]

    def update(self, x: float, dt: float) -> tuple[float, float]:
        """New input sample ``x`` after ``dt`` [s]; returns (x_f, ẋ_f)."""
        if self.x is None:
            self.x = np.array([x, 0.0])
        elif dt > 0.0:
            phi, g0, g1 = self._discrete(dt)
            self.x = phi @ self.x + g0 * self._u + g1 * (x - self._u) / dt
        self._u = x
        return float(self.x[0]), float(self.x[1])


def _expm(m: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring with a 12-term Taylor series (small m)."""
    norm = np.abs(m).sum(axis=1).max()
    s = max(0, math.ceil(math.log2(norm)) + 1) if norm > 0.5 else 0
    a = m / (2**s)
    term = np.eye(len(m))
    out = term.copy()
    for k in range(1, 13):
        term = term @ a / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


class DiffDriveOdometry:
    """Pose of the platform frame in `world` integrated from wheel angles (exact arc).

    Parameters
    ----------
    wheel_radius : float [m]
    wheel_separation : float [m] between the driven wheels' contact points.
    """

    def __init__(
        self,
        wheel_radius: float,
        wheel_separation: float,
        x: float = 0.0,
        y: float = 0.0,
        yaw: float = 0.0,
    ) -> None:
        self.r, self.d = wheel_radius, wheel_separation
        self.x, self.y, self.yaw = x, y, yaw
        self._last: tuple[float, float] | None = None

    def update(self, theta_right: float, theta_left: float) -> None:
        """New wheel angles [rad] (continuous)."""
        if self._last is not None:
            ds_r = self.r * (theta_right - self._last[0])
            ds_l = self.r * (theta_left - self._last[1])
            ds, dyaw = 0.5 * (ds_r + ds_l), (ds_r - ds_l) / self.d
            mid = self.yaw + 0.5 * dyaw
            if abs(dyaw) > 1e-9:  # exact arc: chord length 2 R sin(dyaw/2)
                ds *= math.sin(0.5 * dyaw) / (0.5 * dyaw)
            self.x += ds * math.cos(mid)
            self.y += ds * math.sin(mid)
            self.yaw = math.atan2(math.sin(self.yaw + dyaw), math.cos(self.yaw + dyaw))
        self._last = (theta_right, theta_left)

    def predicted(self, v: float, omega: float, dt: float) -> tuple[float, float, float]:
        """The pose ``dt`` [s] after the last update at a constant twist ``v`` [m/s], ``omega``
        [rad/s] (the exact arc, as :meth:`update`): the dead reckoning carried from its last
        encoder sample to the present."""
        ds, dyaw = v * dt, omega * dt
        if abs(dyaw) > 1e-9:
            ds *= math.sin(0.5 * dyaw) / (0.5 * dyaw)
        mid = self.yaw + 0.5 * dyaw
        yaw = math.atan2(math.sin(self.yaw + dyaw), math.cos(self.yaw + dyaw))
        return self.x + ds * math.cos(mid), self.y + ds * math.sin(mid), yaw

    def twist(self, omega_right: float, omega_left: float) -> tuple[float, float]:
        """(v [m/s] along x, ω [rad/s] about z) of the platform from wheel speeds [rad/s]."""
        return (
            0.5 * self.r * (omega_right + omega_left),
            self.r * (omega_right - omega_left) / self.d,
        )


class BoardClock:
    """The board's clock on the host's, from the wheel commands' round trips.

    A telemetry answering wheel command ``seq`` was stamped by the board (board time ``b``)
    after the command left the host (host time ``s``) and before the host read it (``r``), so
    the offset θ = host − board lies in [s − b, r − b] whatever the radio's latency on either
    leg. The intersection of these intervals over the last ``window`` round trips is the
    offset's bound; its midpoint is the estimate, off by at most half its width (a clock drift
    of 50 ppm moves θ by 0.15 ms over a 64-sample window at 20 Hz: negligible). Nothing is
    assumed of the radio: no symmetric legs, no latency figure.

    Parameters
    ----------
    window : int
        Round trips kept [-].
    """

    def __init__(self, window: int = 64) -> None:
        if window < 1:
            raise ConfigError(f'board clock: window={window} must be >= 1')
        self._lo: deque[float] = deque(maxlen=window)
        self._hi: deque[float] = deque(maxlen=window)

    def add(self, sent: float, board: float, received: float) -> None:
        """One round trip: the command's send and the answer's read [s, host clock], the
        answer's stamp ``board`` [s, board clock]."""
        self._lo.append(sent - board)
        self._hi.append(received - board)

    def offset(self) -> tuple[float, float] | None:
        """(θ estimate, half the bound's width) [s], or None before the first round trip. A
        bound that came out empty (a drifting or reset board clock) gives the midpoint of the
        crossed ends and a width of 0."""
        if not self._lo:
            return None
        lo, hi = max(self._lo), min(self._hi)
        return 0.5 * (lo + hi), max(0.0, 0.5 * (hi - lo))

    def host_time(self, board: float) -> float | None:
        """Board time ``board`` [s] on the host clock [s], or None before the first round
        trip."""
        off = self.offset()
        return None if off is None else board + off[0]


class TorqueToSpeed:
    r"""Wheel torque command → speed setpoint of the board's PI loop.

    The ATmega closes a PI *speed* loop; it takes no torque. The host turns the commanded
    wheel torque τ into a speed setpoint by integrating a virtual wheel (admittance)

    .. math:: J_v \dot\omega_{sp} = \tau - b_v \omega_{sp}, \qquad |\omega_{sp}| \le \omega_{max}

    so that a controller commanding the torque it would apply to a wheel of inertia J_v with
    viscous friction b_v sees the wheel accelerate as it expects, as far as the PI loop can
    track. This is not torque control: the real wheel torque is whatever the PI loop needs.

    Parameters
    ----------
    inertia : float [kg·m²] J_v > 0.
    damping : float [N·m·s/rad] b_v ≥ 0.
    max_speed : float [rad/s].
    """

    def __init__(self, inertia: float, damping: float, max_speed: float) -> None:
        if inertia <= 0.0 or damping < 0.0 or max_speed <= 0.0:
            raise ConfigError(
                f'wheel admittance: inertia={inertia} (> 0), damping={damping} '
                f'(≥ 0), max_speed={max_speed} (> 0)'
            )
        self.j, self.b, self.max_speed = inertia, damping, max_speed
        self.speed = np.zeros(2)

    def update(self, tau: np.ndarray, dt: float) -> np.ndarray:
        """Advance by ``dt`` [s] under wheel torques ``tau`` (2,) [N·m]; returns ω_sp (2,)."""
        tau = np.asarray(tau, dtype=float)
        if self.b > 0.0:  # exact for τ held over dt
            a = math.exp(-self.b * dt / self.j)
            self.speed = a * self.speed + (1.0 - a) * tau / self.b
        else:
            self.speed = self.speed + dt * tau / self.j
        self.speed = np.clip(self.speed, -self.max_speed, self.max_speed)
        return self.speed.copy()

    def reset(self) -> None:
        self.speed = np.zeros(2)
