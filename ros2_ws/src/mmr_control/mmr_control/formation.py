# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Leader–follower l–ψ formation with a potential function (thesis Ch. 3.3–3.4), pure numpy.

* l–ψ formation (3.16)–(3.19): :func:`formation_state`, :func:`formation_matrices`.
* p-times differentiable bump function h (3.20): :func:`bump`, :func:`bump_derivative`.
* Potential V (3.22) and its derivative with respect to h (3.23): :func:`potential`,
  :func:`potential_gradient`.
* Kinematic control u_f = F⁻¹(ė_lf^d − H u_l) (3.25) with ė_lf^d = −K_lf ∂V/∂h (3.26), keeping
  l_lf, ψ_lf in the ranges (3.24): :func:`kinematic_control`.
* The virtual leader of Ch. 3.5 — a dynamic model of the robot (3.13) driven along a predefined
  trajectory: :class:`LeaderTrajectory`, :class:`VirtualLeader`.
* Range schedules (the corridor switch of (3.40)/(3.41)) and the geometry of the metrics
  (platform footprints, walls): :class:`RangeSchedule`, :func:`footprint`,
  :func:`polygon_distance`, :func:`polygon_segment_distance`.

Poses are ``P = [x, y, φ]`` [m, m, rad] of the platform frame (the driven-axle midpoint, where
the unicycle kinematics (3.1) hold exactly); velocities ``u = [v, w]`` [m/s, rad/s].

Departures from the printed thesis (each checked by a test in ``test_formation.py``):

1. F of (3.18a) prints ``F[1, 1] = d sin(β)/l``; the derivative of (3.16)–(3.17) gives
   ``d cos(β)/l`` (Das et al. 2002), so ``det F = d/l`` and F is invertible for d > 0.
2. (3.18b) ``ψ̇ = w_l − w_f`` is the heading-error rate ė_φ of (3.31), not ψ̇ (which is the
   second row of (3.18a)); only (3.18a) is used.
3. V of (3.22) is minimal at the *centre* (a + b)/2 of the range, not at (b − a)/2 as printed
   after (3.21) and in the proof of Prop. 3.4.1 (h((a + b)/2) = 1/2 by symmetry, V = 0).
4. V → ∞ at the range edges and is undefined outside (h ∈ {0, 1}); the followers start outside.
   The desired rate (3.26) is therefore saturated, ``|ė_lf^d| ≤ rate_limit`` (outside the
   range: the limit, towards the range), and u_f is scaled down uniformly to the velocity
   limits ``|v| ≤ v_max``, ``|w| ≤ w_max`` ("u_fmin ≤ u_f ≤ u_fmax" of the proof).
5. Bearings are angles: ψ is wrapped to (c − π, c + π], c the centre of its range, so the
   ranges of (3.39) (4–4.2 rad) and the potential are continuous.
6. The reference point: (3.16) places the robot frame at the CG and takes (3.1) to hold there;
   for a platform whose CG is off the axle (Mob_ETS: 0.15 m behind) (3.1) holds at the axle
   midpoint only, so P is the axle midpoint and d the distance from it to the controlled point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Polynomial

__all__ = [
    'FormationRanges',
    'LeaderTrajectory',
    'RangeSchedule',
    'VirtualLeader',
    'bump',
    'bump_derivative',
    'footprint',
    'formation_matrices',
    'formation_state',
    'integrate_unicycle',
    'kinematic_control',
    'polygon_distance',
    'polygon_segment_distance',
    'potential',
    'potential_gradient',
    'rate_limit',
    'wrap_angle',
]


def wrap_angle(a, center=0.0):
    """Wrap angle(s) ``a`` [rad] to ``(center − π, center + π]``."""
    return center - (np.mod(center - np.asarray(a, dtype=float) + math.pi, 2.0 * math.pi) - math.pi)


# --------------------------------------------------------------------------- (3.16)-(3.19)
def formation_state(P_l, P_f, d: float) -> tuple[float, float, float]:
    """Separation l_lf [m], bearing ψ_lf [rad] (3.16)–(3.17) and β_lf [rad] (3.19).

    .. math::
        l_{lf} = \\lVert p_l - p_f - d [\\cos\\phi_f, \\sin\\phi_f] \\rVert, \\quad
        \\psi_{lf} = \\pi + \\varphi_{lf} - \\phi_l, \\quad
        \\beta_{lf} = \\psi_{lf} + \\phi_l - \\phi_f

    Parameters
    ----------
    P_l, P_f : array_like, shape (3,)
        Leader and follower poses ``[x, y, φ]`` [m, m, rad].
    d : float
        Distance from the follower's reference point to its controlled (front) point [m].

    Returns
    -------
    l : float
        [m].
    psi : float
        [rad] in (−π, 3π) (ψ = π + atan2 − φ_l, unwrapped; see :func:`wrap_angle`).
    beta : float
        [rad].
    """
    xl, yl, pl = (float(v) for v in P_l)
    xf, yf, pf = (float(v) for v in P_f)
    rx = xl - xf - d * math.cos(pf)
    ry = yl - yf - d * math.sin(pf)
    l = math.hypot(rx, ry)
    varphi = math.atan2(ry, rx)  # (3.17), four-quadrant
    psi = math.pi + varphi - pl  # (3.16)
    beta = psi + (pl - pf)  # (3.19)
    return l, psi, beta


def formation_matrices(l: float, psi: float, beta: float, d: float) -> tuple[np.ndarray, ...]:
    """F and H of ė_lf = F u_f + H u_l (3.18a), e_lf = [l_lf, ψ_lf].

    .. math::
        F = \\begin{bmatrix} \\cos\\beta & d\\sin\\beta \\\\
                             -\\sin\\beta / l & d\\cos\\beta / l \\end{bmatrix}, \\quad
        H = \\begin{bmatrix} -\\cos\\psi & 0 \\\\ \\sin\\psi / l & -1 \\end{bmatrix}

    ``F[1, 1]`` is printed ``d sin β / l`` (departure 1 of the module docstring).

    Returns
    -------
    F, H : (2, 2) arrays
        Units: rows [m/s, rad/s] per [m/s, rad/s].
    """
    cb, sb = math.cos(beta), math.sin(beta)
    F = np.array([[cb, d * sb], [-sb / l, d * cb / l]])
    H = np.array([[-math.cos(psi), 0.0], [math.sin(psi) / l, -1.0]])
    return F, H


# --------------------------------------------------------------------------- (3.20)
_BUMP_CACHE: dict[int, Polynomial] = {}


def _bump_polynomial(p: int) -> Polynomial:
    """P(t) = ∫₀ᵗ s^p (1 − s)^p ds / B(p+1, p+1): h of (3.20) in t = (x − a)/(b − a)."""
    if p < 1 or int(p) != p:
        raise ValueError(f'bump: p must be a positive integer, got {p!r}')
    p = int(p)
    if p not in _BUMP_CACHE:
        base = Polynomial([0.0, 1.0]) ** p * Polynomial([1.0, -1.0]) ** p
        P = base.integ()
        _BUMP_CACHE[p] = P / P(1.0)
    return _BUMP_CACHE[p]


def _check_range(a: float, b: float) -> None:
    if not b > a:
        raise ValueError(f'bump: the range needs a < b, got a = {a!r}, b = {b!r}')


def bump(x, a: float, b: float, p: int = 2):
    """p-times differentiable bump function h(x, a, b) of (3.20) (Definition 3.4.1).

    .. math::
        h(x, a, b) = \\frac{\\int_a^x g(\\sigma - a) g(b - \\sigma) d\\sigma}
                          {\\int_a^b g(\\sigma - a) g(b - \\sigma) d\\sigma},
        \\quad g(z) = \\max(z, 0)^p

    Evaluated in closed form: with t = (x − a)/(b − a) the integrals are a polynomial of degree
    2p + 1 in t (the regularised incomplete beta function I_t(p + 1, p + 1)).

    Parameters
    ----------
    x : float or array
        Argument (same unit as a, b).
    a, b : float
        Range, a < b.
    p : int
        Order, a positive integer.

    Returns
    -------
    float or array
        0 for x ≤ a, 1 for x ≥ b, strictly increasing in between.
    """
    _check_range(a, b)
    t = np.clip((np.asarray(x, dtype=float) - a) / (b - a), 0.0, 1.0)
    out = np.where(t <= 0.0, 0.0, np.where(t >= 1.0, 1.0, _bump_polynomial(p)(t)))
    return float(out) if np.ndim(out) == 0 else out


def bump_derivative(x, a: float, b: float, p: int = 2, order: int = 1):
    """Analytic ``order``-th derivative of :func:`bump` with respect to x.

    Zero outside (a, b); for order ≤ p it is continuous at a and b (derivatives of order 1..p
    vanish there), which is what makes h p times differentiable.
    """
    _check_range(a, b)
    if order < 1:
        raise ValueError(f'bump_derivative: order must be ≥ 1, got {order!r}')
    xs = np.asarray(x, dtype=float)
    t = (xs - a) / (b - a)
    val = _bump_polynomial(p).deriv(order)(np.clip(t, 0.0, 1.0)) / (b - a) ** order
    out = np.where((t > 0.0) & (t < 1.0), val, 0.0)
    return float(out) if np.ndim(out) == 0 else out


# --------------------------------------------------------------------------- (3.22)-(3.23)
def potential(x, a: float, b: float, p: int = 2):
    """Potential V(x, a, b) of (3.22) [-]: ``−(1/π) ln cos(π/2 (1 − 2 h(x, a, b)))``.

    V = 0 at the centre (a + b)/2 (its only minimum), V → ∞ at a and b, ∞ outside (a, b).
    """
    h = np.asarray(bump(x, a, b, p))
    c = np.cos(0.5 * math.pi * (1.0 - 2.0 * h))
    with np.errstate(divide='ignore'):
        out = np.where((h > 0.0) & (h < 1.0), -np.log(np.maximum(c, 0.0)) / math.pi, np.inf)
    return float(out) if np.ndim(out) == 0 else out


def potential_gradient(x, a: float, b: float, p: int = 2):
    """∂V/∂h of (3.23) [-]: ``−tan(π/2 (1 − 2 h(x, a, b)))``.

    Negative below the centre, positive above, ∓∞ at and beyond a and b.
    """
    h = np.asarray(bump(x, a, b, p))
    with np.errstate(divide='ignore'):
        g = -np.tan(0.5 * math.pi * (1.0 - 2.0 * h))
    out = np.where(h <= 0.0, -np.inf, np.where(h >= 1.0, np.inf, g))
    return float(out) if np.ndim(out) == 0 else out


# --------------------------------------------------------------------------- (3.24)-(3.26)
@dataclass(frozen=True)
class FormationRanges:
    """Desired distance range [m] and bearing region [rad] of one follower, (3.24).

    ``l_min ≤ l_lf ≤ l_max``, ``psi_min ≤ ψ_lf ≤ psi_max`` (ψ compared after wrapping to the
    centre of its range, departure 5).
    """

    l_min: float
    l_max: float
    psi_min: float
    psi_max: float

    def __post_init__(self) -> None:
        if not 0.0 < self.l_min < self.l_max:
            raise ValueError(f'ranges: need 0 < l_min < l_max, got {self.l_min}, {self.l_max}')
        if not self.psi_min < self.psi_max < self.psi_min + 2.0 * math.pi:
            raise ValueError(
                f'ranges: need psi_min < psi_max < psi_min + 2π, got {self.psi_min}, {self.psi_max}'
            )

    @property
    def psi_center(self) -> float:
        return 0.5 * (self.psi_min + self.psi_max)

    def wrap_psi(self, psi):
        """ψ [rad] wrapped to (c − π, c + π], c the centre of the bearing region."""
        return wrap_angle(psi, self.psi_center)

    def contains(self, l, psi) -> np.ndarray | bool:
        """Whether (l, ψ) lies in the ranges (3.24) (closed intervals)."""
        ps = self.wrap_psi(psi)
        out = (
            (np.asarray(l) >= self.l_min)
            & (np.asarray(l) <= self.l_max)
            & (ps >= self.psi_min)
            & (ps <= self.psi_max)
        )
        return bool(out) if np.ndim(out) == 0 else out


@dataclass(frozen=True)
class FormationGains:
    """Gains and limits of the kinematic control (3.25)–(3.26).

    Attributes
    ----------
    K_lf : (2,) tuple
        Diagonal of K_lf [m/s, rad/s] (∂V/∂h is dimensionless).
    rate_limit : (2,) tuple
        Saturation of ė_lf^d: [m/s, rad/s] (departure 4).
    v_max : float
        Follower speed limit [m/s].
    w_max : float
        Follower yaw-rate limit [rad/s].
    d : float
        Controlled-point offset of (3.16) [m].
    p : int
        Order of the bump function (3.20).
    l_eps : float
        Smallest l used in F⁻¹ and H [m] (l → 0 is the singular configuration).
    accel_limit : (2,) tuple
        Rate limits [m/s², rad/s²] of the commanded u_f (applied by the follower between
        periods, :func:`rate_limit`; not part of (3.25)).
    """

    K_lf: tuple[float, float] = (0.05, 0.05)
    rate_limit: tuple[float, float] = (0.3, 0.6)
    v_max: float = 0.6
    w_max: float = 2.5
    d: float = 0.2
    p: int = 2
    l_eps: float = 0.05
    accel_limit: tuple[float, float] = (float('inf'), float('inf'))

    def __post_init__(self) -> None:
        for name in ('v_max', 'w_max', 'd', 'l_eps'):
            if not getattr(self, name) > 0.0:
                raise ValueError(f'formation gains: {name} must be > 0, got {getattr(self, name)}')
        for name in ('K_lf', 'rate_limit', 'accel_limit'):
            v = getattr(self, name)
            if len(v) != 2 or not all(x > 0.0 for x in v):
                raise ValueError(f'formation gains: {name} must be two numbers > 0, got {v}')
        if self.p < 1 or int(self.p) != self.p:
            raise ValueError(f'formation gains: p must be a positive integer, got {self.p}')


def desired_formation_rate(l: float, psi: float, ranges: FormationRanges, gains: FormationGains):
    """ė_lf^d = −K_lf ∂V/∂h (3.26), saturated to ``gains.rate_limit`` (departure 4).

    Returns
    -------
    (2,) array
        [l̇ [m/s], ψ̇ [rad/s]].
    """
    ps = float(ranges.wrap_psi(psi))
    g = np.array(
        [
            potential_gradient(l, ranges.l_min, ranges.l_max, gains.p),
            potential_gradient(ps, ranges.psi_min, ranges.psi_max, gains.p),
        ]
    )
    lim = np.asarray(gains.rate_limit, dtype=float)
    return np.clip(-np.asarray(gains.K_lf, dtype=float) * g, -lim, lim)


def kinematic_control(
    P_l, u_l, P_f, ranges: FormationRanges, gains: FormationGains
) -> tuple[np.ndarray, dict]:
    """Follower velocity u_f = F⁻¹(ė_lf^d − H u_l) (3.25) with ė_lf^d of (3.26).

    .. math::
        u_f = F^{-1}\\left(-K_{lf} \\frac{\\partial V_{e_{lf}}}{\\partial h} - H u_l\\right)

    u_f is then scaled down uniformly (direction kept) so that ``|v| ≤ v_max``,
    ``|w| ≤ w_max``.

    Parameters
    ----------
    P_l, P_f : array_like, shape (3,)
        Leader and follower poses [m, m, rad].
    u_l : array_like, shape (2,)
        Leader velocity [v_l [m/s], w_l [rad/s]] (Assumption 3.4.1: measured).
    ranges : FormationRanges
    gains : FormationGains

    Returns
    -------
    u_f : (2,) array
        [v_f [m/s], w_f [rad/s]].
    info : dict
        ``l``, ``psi`` (wrapped), ``beta``, ``e_dot_d`` (2,), ``inside`` (bool), ``scale``.
    """
    l, psi, beta = formation_state(P_l, P_f, gains.d)
    e_dot_d = desired_formation_rate(l, psi, ranges, gains)
    F, H = formation_matrices(max(l, gains.l_eps), psi, beta, gains.d)
    u_f = np.linalg.solve(F, e_dot_d - H @ np.asarray(u_l, dtype=float))  # (3.25)
    scale = max(1.0, abs(u_f[0]) / gains.v_max, abs(u_f[1]) / gains.w_max)
    u_f = u_f / scale
    psi_w = float(ranges.wrap_psi(psi))
    info = {
        'l': l,
        'psi': psi_w,
        'beta': beta,
        'e_dot_d': e_dot_d,
        'inside': bool(ranges.contains(l, psi_w)),
        'scale': scale,
    }
    return u_f, info


def rate_limit(u_prev, u, limit, dt: float) -> np.ndarray:
    """u moved from u_prev by at most ``limit · dt`` per component (a slew-rate limiter)."""
    u_prev = np.asarray(u_prev, dtype=float)
    step = np.asarray(limit, dtype=float) * dt
    return u_prev + np.clip(np.asarray(u, dtype=float) - u_prev, -step, step)


def integrate_unicycle(P, u, dt: float) -> np.ndarray:
    """Exact solution of (3.1) over dt [s] with constant u = [v, w]: the arc of a circle."""
    x, y, phi = (float(v) for v in P)
    v, w = float(u[0]), float(u[1])
    if abs(w * dt) < 1e-9:
        return np.array([x + v * dt * math.cos(phi), y + v * dt * math.sin(phi), phi + w * dt])
    phi1 = phi + w * dt
    r = v / w
    return np.array(
        [x + r * (math.sin(phi1) - math.sin(phi)), y - r * (math.cos(phi1) - math.cos(phi)), phi1]
    )


# --------------------------------------------------------------------------- schedules
@dataclass(frozen=True)
class RangeSchedule:
    """Ranges that switch with the leader's progress along x (Ch. 3.5, corridor test).

    Phase j applies while ``x_l < until_x[j]`` (the last phase has no bound): the corridor is a
    known position for the leader, and the followers switch from (3.40) to (3.41) before it.
    """

    ranges: tuple[FormationRanges, ...]
    until_x: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if len(self.until_x) != len(self.ranges) - 1:
            raise ValueError(
                f'range schedule: {len(self.ranges)} phases need {len(self.ranges) - 1} '
                f'switch positions, got {len(self.until_x)}'
            )
        if any(b <= a for a, b in zip(self.until_x, self.until_x[1:], strict=False)):
            raise ValueError(f'range schedule: switch positions must increase: {self.until_x}')

    def phase(self, x_l: float) -> int:
        for j, x in enumerate(self.until_x):
            if x_l < x:
                return j
        return len(self.ranges) - 1

    def at(self, x_l: float) -> FormationRanges:
        return self.ranges[self.phase(x_l)]


# --------------------------------------------------------------------------- the leader
def _septic(tau: float) -> tuple[float, float, float]:
    """s, ds/dτ, d²s/dτ² of 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷ (rest to rest, jerk-free ends)."""
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    t = tau
    s = t**4 * (35.0 - 84.0 * t + 70.0 * t**2 - 20.0 * t**3)
    ds = t**3 * (140.0 - 420.0 * t + 420.0 * t**2 - 140.0 * t**3)
    dds = t**2 * (420.0 - 1680.0 * t + 2100.0 * t**2 - 840.0 * t**3)
    return s, ds, dds


class LeaderTrajectory:
    """The leader's predefined path of Ch. 3.5, from ``start`` to ``end`` in ``duration`` s.

    ``x(s) = x_0 + s (x_1 − x_0)``, ``y(s) = y_0 + s (y_1 − y_0) + A sin(2π n s)`` with the
    septic time scaling s(t/T) (rest to rest). The sinusoid of the first test
    (``periods = n > 0``) has its amplitude fixed by the printed headings: the start
    [0, 1.05, 0.69] and the end [4.05, 1.05, 0.69] are [x_l, y_l, φ_l], so
    ``tan φ_0 = A 2π n / (x_1 − x_0)``; n = 1 (one period, the gentlest curvature) gives
    A = 0.533 m. ``periods = 0`` is the straight line of the corridor test.

    Parameters
    ----------
    start, end : array_like, shape (3,)
        [x, y, φ] [m, m, rad]; φ must equal the path tangent at both ends (checked).
    duration : float
        [s].
    periods : float
        Number n of sine periods along the path (integer, or 0 for a line).
    """

    def __init__(self, start, end, duration: float, periods: float = 0.0) -> None:
        self.start = np.asarray(start, dtype=float)
        self.end = np.asarray(end, dtype=float)
        if self.start.shape != (3,) or self.end.shape != (3,):
            raise ValueError('leader trajectory: start and end must be [x, y, phi]')
        if not duration > 0.0:
            raise ValueError(f'leader trajectory: duration must be > 0, got {duration}')
        self.duration = float(duration)
        self.periods = float(periods)
        dx, dy = self.end[:2] - self.start[:2]
        if self.periods > 0.0:
            if abs(dy) > 1e-9 or dx <= 0.0:
                raise ValueError('leader trajectory: a sinusoid needs start and end at one y')
            self.amplitude = math.tan(self.start[2]) * dx / (2.0 * math.pi * self.periods)
        else:
            self.amplitude = 0.0
        for which, pose in (('start', self.start), ('end', self.end)):
            s = 0.0 if which == 'start' else 1.0
            xs, ys = self._ps(s)[0]
            tangent = math.atan2(ys, xs)
            if abs(wrap_angle(pose[2] - tangent)) > 1e-3:
                raise ValueError(
                    f'leader trajectory: {which} heading {pose[2]:.4f} rad is not the path '
                    f'tangent {tangent:.4f} rad'
                )

    def _ps(self, s: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """(dx/ds, dy/ds), (d²x/ds², d²y/ds²)."""
        dx, dy = self.end[:2] - self.start[:2]
        k = 2.0 * math.pi * self.periods
        ys = dy + self.amplitude * k * math.cos(k * s)
        yss = -self.amplitude * k * k * math.sin(k * s)
        return (dx, ys), (0.0, yss)

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose [m, m, rad], velocity u_r = [v, w] and its derivative at time t [s]."""
        T = self.duration
        s, ds, dds = _septic(t / T)
        sd, sdd = ds / T, dds / T**2
        k = 2.0 * math.pi * self.periods
        x = self.start[0] + s * (self.end[0] - self.start[0])
        y = self.start[1] + s * (self.end[1] - self.start[1]) + self.amplitude * math.sin(k * s)
        (xs, ys), (xss, yss) = self._ps(s)
        n2 = xs * xs + ys * ys
        n = math.sqrt(n2)
        phi = math.atan2(ys, xs)
        kappa_s = (xs * yss - ys * xss) / n2  # dφ/ds
        v = n * sd
        w = kappa_s * sd
        # d/ds of |p_s| and of dφ/ds, by the chain rule on the analytic second derivatives.
        dn_s = (xs * xss + ys * yss) / n
        yssss = self.amplitude * k**3 * math.cos(k * s) * -1.0  # d/ds of yss
        dkappa_s = (xs * yssss) / n2 - kappa_s * 2.0 * dn_s / n
        dv = dn_s * sd * sd + n * sdd
        dw = dkappa_s * sd * sd + kappa_s * sdd
        return np.array([x, y, phi]), np.array([v, w]), np.array([dv, dw])


class VirtualLeader:
    """Dynamic model of the leader robot, integrated along its trajectory (Ch. 3.5).

    Reduced dynamics (3.13) of a differential-drive platform of mass m, yaw inertia I_A about
    the axle midpoint and CG at x_c on the body x axis, in u = [v, w]:

    .. math::
        m_e \\dot v = (\\tau_R + \\tau_L)/r + m x_c w^2, \\quad
        I_e \\dot w = b (\\tau_R - \\tau_L)/r - m x_c v w

    with ``m_e = m + 2 J_w/r²``, ``I_e = I_A + 2 J_w b²/r²`` (wheel spin inertia J_w). The
    wheel torques come from a tracking law (Kanayama-type kinematic loop, then computed torque
    on u), and the model is integrated with RK4 over the control period.

    Parameters
    ----------
    trajectory : LeaderTrajectory
    mass : float
        m [kg].
    inertia : float
        I_A [kg·m²] about the vertical through the axle midpoint.
    com_x : float
        x_c [m] (negative: behind the axle).
    wheel_radius, half_track : float
        r, b [m].
    wheel_inertia : float
        J_w [kg·m²].
    gains : dict, optional
        ``k_x`` [1/s], ``k_y`` [1/m²], ``k_phi`` [1/m], ``k_u`` [1/s].
    """

    def __init__(
        self,
        trajectory: LeaderTrajectory,
        mass: float,
        inertia: float,
        com_x: float,
        wheel_radius: float,
        half_track: float,
        wheel_inertia: float = 0.0,
        gains: dict | None = None,
    ) -> None:
        self.traj = trajectory
        self.m, self.I, self.xc = float(mass), float(inertia), float(com_x)
        self.r, self.b, self.Jw = float(wheel_radius), float(half_track), float(wheel_inertia)
        self.me = self.m + 2.0 * self.Jw / self.r**2
        self.Ie = self.I + 2.0 * self.Jw * self.b**2 / self.r**2
        g = {'k_x': 2.0, 'k_y': 8.0, 'k_phi': 4.0, 'k_u': 10.0}
        g.update(gains or {})
        self.gains = g
        self.t = 0.0
        self.pose = self.traj.reference(0.0)[0].copy()
        self.u = np.zeros(2)
        self.tau = np.zeros(2)

    def _torques(self, t: float, pose: np.ndarray, u: np.ndarray) -> np.ndarray:
        P_r, u_r, du_r = self.traj.reference(t)
        g = self.gains
        c, s = math.cos(pose[2]), math.sin(pose[2])
        dx, dy = P_r[0] - pose[0], P_r[1] - pose[1]
        ex, ey = c * dx + s * dy, -s * dx + c * dy
        ephi = float(wrap_angle(P_r[2] - pose[2]))
        v_c = u_r[0] * math.cos(ephi) + g['k_x'] * ex
        w_c = u_r[1] + u_r[0] * (g['k_y'] * ey + g['k_phi'] * math.sin(ephi))
        dv = du_r[0] + g['k_u'] * (v_c - u[0])
        dw = du_r[1] + g['k_u'] * (w_c - u[1])
        # Inverse of the reduced model: total force and yaw moment, then the two wheels.
        f = self.me * dv - self.m * self.xc * u[1] ** 2
        n = self.Ie * dw + self.m * self.xc * u[0] * u[1]
        return np.array([(f + n / self.b) * self.r / 2.0, (f - n / self.b) * self.r / 2.0])

    def _f(self, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        _, _, phi, v, w = state
        F = (tau[0] + tau[1]) / self.r
        N = self.b * (tau[0] - tau[1]) / self.r
        return np.array(
            [
                v * math.cos(phi),
                v * math.sin(phi),
                w,
                (F + self.m * self.xc * w * w) / self.me,
                (N - self.m * self.xc * v * w) / self.Ie,
            ]
        )

    def step(self, dt: float) -> None:
        """Advance the model by dt [s]: torques held over the period (ZOH), RK4."""
        self.tau = self._torques(self.t, self.pose, self.u)
        x = np.concatenate([self.pose, self.u])
        k1 = self._f(x, self.tau)
        k2 = self._f(x + 0.5 * dt * k1, self.tau)
        k3 = self._f(x + 0.5 * dt * k2, self.tau)
        k4 = self._f(x + dt * k3, self.tau)
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        self.pose, self.u = x[:3], x[3:]
        self.t += dt


# --------------------------------------------------------------------------- geometry
def footprint(P, box_min=(-0.35, -0.1625), box_max=(0.05, 0.1625)) -> np.ndarray:
    """Corners (4, 2) [m] of a platform's rectangular footprint at pose P in the world.

    The default box is Mob_ETS (``mob_ets``): chassis x ∈ [−0.35, 0.05] m in the platform frame
    (box 0.40 m centred 0.15 m behind the axle), y out to the outer wheel faces ±0.1625 m.
    """
    x, y, phi = (float(v) for v in P)
    (x0, y0), (x1, y1) = box_min, box_max
    local = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    R = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    return local @ R.T + np.array([x, y])


def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = float(np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-300), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def _segments_intersect(a, b, c, d) -> bool:
    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    return (orient(a, b, c) * orient(a, b, d) < 0.0) and (orient(c, d, a) * orient(c, d, b) < 0.0)


def _inside_convex(p: np.ndarray, poly: np.ndarray) -> bool:
    n = len(poly)
    signs = [
        (poly[(i + 1) % n][0] - poly[i][0]) * (p[1] - poly[i][1])
        - (poly[(i + 1) % n][1] - poly[i][1]) * (p[0] - poly[i][0])
        for i in range(n)
    ]
    return all(s >= 0.0 for s in signs) or all(s <= 0.0 for s in signs)


def polygon_segment_distance(poly: np.ndarray, a, b) -> float:
    """Distance [m] between a convex polygon (n, 2) and the segment a–b (0 if they touch)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = len(poly)
    edges = [(poly[i], poly[(i + 1) % n]) for i in range(n)]
    if _inside_convex(a, poly) or any(_segments_intersect(p, q, a, b) for p, q in edges):
        return 0.0
    d = min(_point_segment(v, a, b) for v in poly)
    return min(d, min(_point_segment(e, p, q) for e in (a, b) for p, q in edges))


def polygon_distance(P: np.ndarray, Q: np.ndarray) -> float:
    """Distance [m] between two convex polygons (n, 2), (m, 2) (0 if they overlap)."""
    m = len(Q)
    if _inside_convex(P[0], Q) or _inside_convex(Q[0], P):
        return 0.0
    return min(polygon_segment_distance(P, Q[j], Q[(j + 1) % m]) for j in range(m))
