# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The divergence guard: the object far from its desired pose ends the run (docs/safety.md).

A law that diverges (bad gains, a model far off, a robot that lost its grasp) carries the
object away from the trajectory at a growing rate; nothing in the laws themselves notices. The
coordinator, which holds both the desired pose (its trajectory) and the measured one
(``/object/state``), compares them every control period:

    e_p = ‖p_d − p‖                 position error of {O} [m]
    e_R = ∠(R_dᵀ R)                  orientation error of {O}, the angle of the rotation
                                     between desired and measured frames [rad]

Beyond the scenario's bound (``divergence.position`` / ``divergence.orientation``) for
``periods`` periods in a row, or non-finite, :meth:`DivergenceGuard.check` returns the reason,
once: the coordinator then triggers the emergency stop (every robot to its safe state) and the
run fails naming it. Pure: numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mmr_control.rotations import rotation_angle

__all__ = ['DivergenceGuard', 'pose_errors']


def pose_errors(
    p_desired: np.ndarray, R_desired: np.ndarray, p: np.ndarray, R: np.ndarray
) -> tuple[float, float]:
    """``(e_p [m], e_R [rad])`` of a measured pose (p, R) from a desired one (world frame)."""
    e_p = float(np.linalg.norm(np.asarray(p_desired, float) - np.asarray(p, float)))
    R_err = np.asarray(R_desired, float).T @ np.asarray(R, float)
    if not np.all(np.isfinite(R_err)):
        return e_p, math.nan
    return e_p, float(rotation_angle(R_err))


@dataclass
class DivergenceGuard:
    """Counts the periods in a row with the object beyond its bounds.

    Parameters
    ----------
    max_position : float
        Bound of e_p [m], > 0 (``inf``: no bound).
    max_orientation : float
        Bound of e_R [rad], > 0 (``inf``: no bound).
    periods : int
        Periods in a row beyond a bound before it counts (≥ 1); a non-finite error counts at
        once (a NaN pose is never "within" a bound).
    """

    max_position: float
    max_orientation: float
    periods: int = 3
    #: The reason, once tripped (the guard then stays tripped).
    tripped: str | None = None
    #: The largest errors seen so far: (e_p [m], e_R [rad]).
    worst: tuple[float, float] = (0.0, 0.0)
    _beyond: int = field(default=0, repr=False)

    def __post_init__(self) -> None:
        for name in ('max_position', 'max_orientation'):
            v = getattr(self, name)
            if not (isinstance(v, float | int) and v > 0):  # NaN fails too
                raise ValueError(f'{name}={v!r}: must be > 0 (inf: no bound)')
        if not isinstance(self.periods, int) or self.periods < 1:
            raise ValueError(f'periods={self.periods!r}: must be an integer >= 1')

    def check(self, t: float, e_p: float, e_R: float) -> str | None:
        """The reason, at the period the guard trips (once); None otherwise.

        ``t`` is the trajectory time [s], only for the message.
        """
        if self.tripped is not None:
            return None
        finite = math.isfinite(e_p) and math.isfinite(e_R)
        if finite:
            self.worst = (max(self.worst[0], e_p), max(self.worst[1], e_R))
        if finite and e_p <= self.max_position and e_R <= self.max_orientation:
            self._beyond = 0
            return None
        self._beyond += 1
        if finite and self._beyond < self.periods:
            return None
        if not finite:
            what = f'the object pose error is not finite (e_p = {e_p}, e_R = {e_R})'
        else:
            what = (
                f'the object diverged: position error {e_p:.3g} m (bound {self.max_position:g} '
                f'm), orientation error {e_R:.3g} rad (bound {self.max_orientation:g} rad) for '
                f'{self._beyond} periods in a row'
            )
        self.tripped = f'{what} at t = {t:.3f} s'
        return self.tripped
