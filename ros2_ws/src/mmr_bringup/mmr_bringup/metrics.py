# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Run metrics from time series (pure numpy): the pieces of ``metrics.json``.

``mmr run`` and ``mmr report`` compute ``metrics.json`` with one function,
:func:`mmr_bringup.report_data.run_metrics`, from the run's bag; it calls these.

Errors are taken after a settling time (2 s by default, "RMS after the first 2 s"): the first
seconds measure the start transient, not tracking. A run shorter than that has NaN (``null`` in
``metrics.json``) for every figure that needs the samples after it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from mmr_control.rotations import rotation_angle as angle_of

__all__ = ['METRIC_KEYS', 'control_chatter', 'rotation_angle', 'run_health', 'tracking_metrics']

#: Keys every metrics.json has (null where a run cannot give them).
METRIC_KEYS = (
    'position_rms_m',
    'position_max_m',
    'orientation_rms_rad',
    'internal_force_rms_n',
    'grasp_error_max_m',
    'deadline_misses',
    'real_time_factor',
)


def run_health(metrics: Mapping[str, Any]) -> str | None:
    """Why a run that ended is unhealthy, from its metrics, or None: commands the sim rejected
    (non-finite or wrong length) or inputs a controller rejected (docs/safety.md). ``mmr run``
    then fails (exit 1, ``complete: false``) with this as ``failure``."""
    reasons = []
    rejected = int(metrics.get('rejected_commands_sim') or 0)
    if rejected:
        reasons.append(f'the sim rejected {rejected} commands (non-finite or wrong length)')
    inputs = {r: int(n) for r, n in (metrics.get('rejected_inputs_controllers') or {}).items()}
    if any(inputs.values()):
        per = ', '.join(f'{r} {n}' for r, n in inputs.items() if n)
        reasons.append(f'controllers rejected inputs ({per}; see their logs)')
    return 'unhealthy run: ' + '; '.join(reasons) if reasons else None


#: The float figures of :func:`tracking_metrics`.
_TRACKING_KEYS = (
    'position_rms_m',
    'position_max_m',
    'orientation_rms_rad',
    'orientation_max_rad',
    'position_rms_first_m',
    'position_rms_last_m',
    'internal_force_rms_n',
)


def rotation_angle(r_des: np.ndarray, r_act: np.ndarray) -> np.ndarray:
    """Angle [rad] of R_d R^T for stacks of rotations, shapes (T, 3, 3) → (T,)."""
    return np.asarray(angle_of(np.einsum('tij,tkj->tik', r_des, r_act)))


def _rms(x: np.ndarray) -> float:
    return float(math.sqrt(np.mean(x**2))) if x.size else float('nan')


def tracking_metrics(
    t: np.ndarray,
    p_des: np.ndarray,
    p_act: np.ndarray,
    r_des: np.ndarray,
    r_act: np.ndarray,
    internal_force_error: np.ndarray | None = None,
    settle: float = 2.0,
) -> dict[str, float]:
    """Object tracking metrics.

    Parameters
    ----------
    t : (T,) ndarray
        Sample times [s] from the start of the trajectory.
    p_des, p_act : (T, 3) ndarray
        Desired and actual object positions in the world frame [m].
    r_des, r_act : (T, 3, 3) ndarray
        Desired and actual object orientations ^wR_o.
    internal_force_error : (T, k) ndarray, optional
        F_int^d − F_int per sample; the force rows (3 per robot pair) in [N]. Its RMS is of the
        Euclidean norm per sample.
    settle : float
        Samples with ``t < settle`` [s] are left out.

    Returns
    -------
    dict
        ``position_rms_m``, ``position_max_m``, ``orientation_rms_rad``,
        ``orientation_max_rad``, ``internal_force_rms_n``, ``samples``, and the same position
        figures over the first and last fifth of the kept samples (``position_rms_first_m``,
        ``position_rms_last_m``) so a run can show its error shrinking. Without a sample after
        ``settle`` every figure is NaN and ``samples`` is 0.
    """
    t = np.asarray(t, dtype=float)
    keep = t >= settle
    if not np.any(keep):
        out = {k: float('nan') for k in _TRACKING_KEYS}
        out['samples'] = 0
        return out
    pos = np.linalg.norm(np.asarray(p_des) - np.asarray(p_act), axis=1)[keep]
    ang = rotation_angle(np.asarray(r_des), np.asarray(r_act))[keep]
    fifth = max(1, pos.size // 5)
    out = {
        'position_rms_m': _rms(pos),
        'position_max_m': float(pos.max()),
        'orientation_rms_rad': _rms(ang),
        'orientation_max_rad': float(ang.max()),
        'position_rms_first_m': _rms(pos[:fifth]),
        'position_rms_last_m': _rms(pos[-fifth:]),
        'samples': int(pos.size),
    }
    if internal_force_error is not None and np.size(internal_force_error):
        e = np.asarray(internal_force_error, dtype=float)[keep]
        out['internal_force_rms_n'] = _rms(np.linalg.norm(e, axis=1))
    else:
        out['internal_force_rms_n'] = float('nan')
    return out


def control_chatter(
    series: Mapping[str, tuple[np.ndarray, np.ndarray]], settle: float = 2.0
) -> float:
    """Control chatter [N·m]: the mean absolute change of a joint torque command between
    successive control periods, over every joint of every robot, after ``settle`` (the measure
    of the Ch. 7 comparison, Fig. 7.8).

    Parameters
    ----------
    series : mapping
        Per robot ``(t, tau)``: command stamps (K,) [s] on the run's time axis and the torques
        (K, n) [N·m], in any order (sorted here). Only pairs one control period apart count (the
        period is the median stamp spacing), so a lost command never counts as a jump.
    settle : float
        Pairs with their first command before ``settle`` [s] are left out.

    Returns
    -------
    float
        NaN when no pair is left.
    """
    jumps = []
    for t, tau in series.values():
        t = np.asarray(t, dtype=float)
        tau = np.asarray(tau, dtype=float)
        if t.size < 2:
            continue
        order = np.argsort(t, kind='stable')
        t, tau = t[order], tau[order]
        dt = np.diff(t)
        period = float(np.median(dt))
        ok = (t[:-1] >= settle) & (dt > 0.5 * period) & (dt < 1.5 * period)
        jumps.append(np.abs(np.diff(tau, axis=0))[ok].reshape(-1))
    flat = np.concatenate(jumps) if jumps else np.zeros(0)
    return float(flat.mean()) if flat.size else float('nan')


def summary_table(metrics: Mapping[str, Any]) -> str:
    """A short fixed-width table of the headline metrics, for the terminal; a warning line
    for each robot of ``wheel_unloaded`` (a driven wheel that lost the ground)."""
    loads = metrics.get('wheel_load_min_n') or {}
    rows = [
        ('object position RMS', metrics.get('position_rms_m'), 1000.0, 'mm'),
        ('object position max', metrics.get('position_max_m'), 1000.0, 'mm'),
        ('orientation RMS', metrics.get('orientation_rms_rad'), 1.0, 'rad'),
        ('internal force RMS', metrics.get('internal_force_rms_n'), 1.0, 'N'),
        ('control chatter', metrics.get('control_chatter_nm'), 1.0, 'N.m/step'),
        ('grasp error max', metrics.get('grasp_error_max_m'), 1000.0, 'mm'),
        ('deadline misses', metrics.get('deadline_misses'), 1.0, ''),
        ('real-time factor', metrics.get('real_time_factor'), 1.0, 'x'),
        ('wheel load min', min((v for v in loads.values() if v == v), default=None), 1.0, 'N'),
    ]
    lines = []
    for label, value, scale, unit in rows:
        if value is None or (isinstance(value, float) and math.isnan(value)):
            shown = 'n/a'
        elif isinstance(value, int):
            shown = f'{value}'
        else:
            shown = f'{value * scale:.4g}'
        lines.append(f'  {label:<22} {shown:>10} {unit}')
    for robot in metrics.get('wheel_unloaded') or ():
        lines.append(
            f'  warning: a driven wheel of {robot} lost the ground (smallest normal force '
            f'{loads.get(robot, math.nan):.3g} N): no traction there (docs/sim.md)'
        )
    return '\n'.join(lines)
