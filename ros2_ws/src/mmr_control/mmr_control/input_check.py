# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Checks of a controller's inputs and outputs, before the law runs and before a command leaves.

Pure (no rclpy): the controller node calls them every period (docs/safety.md says what it does
on a fault and within which time).

* :func:`joint_state_fault` — a ``sensor_msgs/JointState`` naming every actuated joint once,
  with one position and one rate per name (a missing joint used to read as 0 rad);
* :func:`period_fault` — every array the law reads is finite (a NaN joint state used to make the
  adapted estimates NaN for the rest of the run);
* :func:`output_fault` — the torques and the adapted estimates after the step are finite (the
  law's state is then lost: the controller stops);
* :func:`stamp_fault` — an input stamped ahead of the node's clock (one such joint state used to
  stay the "newest" for the rest of a timer-mode run);
* :func:`stalest` — timer mode: the input silent the longest (a stopped coordinator used to
  leave both robots driving on its last reference).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from mmr_control.laws.base import RobotReference, RobotState


def joint_state_fault(
    names: Sequence[str],
    positions: Sequence[float],
    velocities: Sequence[float],
    expected: Sequence[str],
) -> str | None:
    """Why a joint state cannot be used (None if it can): lengths, missing or repeated joints."""
    n = len(names)
    if len(positions) != n or len(velocities) != n:
        return (
            f'joint_states: {n} names but {len(positions)} positions and '
            f'{len(velocities)} velocities'
        )
    if list(names) == list(expected):  # the backends' order: nothing more to look at
        return None
    if len(set(names)) != n:
        return 'joint_states: a joint is named twice'
    missing = [j for j in expected if j not in set(names)]
    if missing:
        return f'joint_states: no {", ".join(missing)}'
    return None


def period_fault(state: RobotState, ref: RobotReference) -> str | None:
    """The first input of the period that is not finite, or None."""
    arrays = (
        ('joint positions', state.q),
        ('joint rates', state.qd),
        ('odometry pose', state.base),
        ('contact_reference twist_required', ref.twist_required),
        ('contact_reference twist_required_dot', ref.twist_required_dot),
        ('contact_reference wrench_required', ref.wrench_required),
        ('contact_reference twist_desired', ref.twist_desired),
        ('contact_reference twist_desired_dot', ref.twist_desired_dot),
        ('contact_reference pose_desired', ref.pose_desired.translation),
        ('contact_reference pose_desired', ref.pose_desired.rotation),
    )
    for name, a in arrays:
        if not np.isfinite(a).all():
            return f'{name} not finite'
    return None


def output_fault(tau: np.ndarray, theta_hat: np.ndarray) -> str | None:
    """Why the law's step cannot be used (non-finite torque or adapted estimate), or None."""
    if not np.isfinite(tau).all():
        return f'the law gave a non-finite torque {np.asarray(tau).tolist()}'
    if not np.isfinite(theta_hat).all():
        bad = int(np.count_nonzero(~np.isfinite(theta_hat)))
        return f'{bad} adapted estimate(s) theta_hat became non-finite'
    return None


def stamp_fault(stamp_ns: int, now_ns: int, max_ahead_ns: int) -> str | None:
    """An input stamped more than ``max_ahead_ns`` after the node's clock ``now_ns``, or None."""
    if stamp_ns > now_ns + max_ahead_ns:
        return (
            f'stamped {(stamp_ns - now_ns) * 1e-9:.3f} s ahead of this node\'s clock '
            f'(more than {max_ahead_ns * 1e-9:g} s)'
        )
    return None


class ClockWatch:
    """When a node's own clock (sim time from ``/clock``) last moved, in wall time: an input
    stamped ahead of a clock that has not moved for ``stale_s`` is this node late in taking its
    ``/clock`` (its executor held off, or its ``/clock`` samples late), not an input from the
    future. CI, twice: a controller's clock 0.105 s behind the sim's joint states during a
    real-time run's held start, the run failed for rejecting them (what held the clock back
    was not established)."""

    def __init__(self, stale_s: float) -> None:
        self.stale_s = stale_s
        self._clock_ns: int | None = None
        self._since = 0.0  # wall time [s] at which _clock_ns was first seen

    def fault(self, stamp_ns: int, now_ns: int, max_ahead_ns: int, wall: float) -> str | None:
        """:func:`stamp_fault`, or None while the clock ``now_ns`` has not moved for
        ``stale_s`` of wall time ``wall`` [s] (the node's timer on that clock acts on the
        newest input once it moves; a stamp still ahead then is judged then)."""
        if now_ns != self._clock_ns:
            self._clock_ns, self._since = now_ns, wall
        fault = stamp_fault(stamp_ns, now_ns, max_ahead_ns)
        if fault is not None and wall - self._since > self.stale_s:
            return None
        return fault


def stalest(arrived: Mapping[str, float], now: float) -> tuple[str, float] | None:
    """The input that arrived longest ago and its silence ``now - arrival`` [s] (monotonic
    clock: no stamp, so clock offsets between hosts do not matter); None before any."""
    if not arrived:
        return None
    name = min(arrived, key=arrived.__getitem__)
    return name, now - arrived[name]
