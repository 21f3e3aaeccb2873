# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""``mmr report``: figures (PNG) and ``report.md`` of one or several recorded runs.

    mmr report DIR_OR_BAG... [--out OUT] [--settle S]

Each input is a run folder of ``mmr run --out DIR`` (its ``bag/`` and ``scenario.yaml``) or a
bag directory. The data come from the bag (:mod:`mmr_bringup.report_data`);
several runs are overlaid in the object-level figures (e.g. VDC against computed torque, as the
thesis's Fig. 4.15). Formation runs (thesis Ch. 3, their run folders) get their own figures,
Figs. 3.5–3.8, and metrics table (:mod:`mmr_bringup.formation_report`); one report holds runs of
one kind. No rclpy: the report is a pure function of files (docs/report.md).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from mmr_bringup.metrics import control_chatter, rotation_angle
from mmr_bringup.report_data import (
    ReportError,
    RunData,
    group_names,
    read_run,
    run_metrics,
    stderr_progress,
    unique_efforts,
)

__all__ = ['Figure', 'ReportResult', 'TABLE_ROWS', 'build_report', 'report_run', 'run_report']

#: Rows of the metrics table: (label, metrics key, scale, format).
TABLE_ROWS: tuple[tuple[str, str, float, str], ...] = (
    ('scenario', 'scenario', 1.0, 's'),
    ('law', 'law', 1.0, 's'),
    ('robots', 'robots', 1.0, 'd'),
    ('position RMS [mm]', 'position_rms_m', 1000.0, '.4g'),
    ('position max [mm]', 'position_max_m', 1000.0, '.4g'),
    ('position RMS, first / last fifth [mm]', 'position_rms_first_last', 1000.0, 'pair'),
    ('orientation RMS [rad]', 'orientation_rms_rad', 1.0, '.4g'),
    ('internal-force RMS [N]', 'internal_force_rms_n', 1.0, '.4g'),
    ('control chatter [N·m/step]', 'control_chatter_nm', 1.0, '.4g'),
    ('grasp error max [mm]', 'grasp_error_max_m', 1000.0, '.4g'),
    ('deadline misses', 'deadline_misses', 1.0, 'd'),
    ('real-time factor', 'real_time_factor', 1.0, '.3g'),
    ('duration [s]', 'duration_s', 1.0, '.3g'),
)

_AXES = ('x', 'y', 'z')
_WRENCH = ('f_x', 'f_y', 'f_z', 'm_x', 'm_y', 'm_z')
#: Internal-wrench components drawn per robot (the thesis's Figs. 5.8/5.12: forces and m_z).
_FINT_ROWS = (0, 1, 2, 5)


@dataclass(frozen=True)
class Figure:
    """One PNG of the report: its file name (in the output folder) and a one-line caption."""

    file: str
    caption: str


@dataclass
class ReportResult:
    """What :func:`build_report` wrote."""

    out: Path
    markdown: Path
    figures: list[Figure]
    metrics: list[dict[str, Any]]


# -- figures ---------------------------------------------------------------------------------------
def _plt():
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    return plt


def _colors(n: int) -> list:
    plt = _plt()
    cycle = plt.rcParams['axes.prop_cycle'].by_key()['color']
    return [cycle[i % len(cycle)] for i in range(n)]


def _yaw(R: np.ndarray) -> np.ndarray:
    """Heading β of ^wR_o about the world z axis [rad], (T, 3, 3) → (T,), unwrapped."""
    return np.unwrap(np.arctan2(R[:, 1, 0], R[:, 0, 0]))


#: Resolution of the PNG figures [dots per inch] unless ``--dpi`` / ``dpi=`` says otherwise.
DPI = 110


def _save(fig, out: Path, name: str) -> str:
    fig.savefig(out / name)  # at savefig.dpi: build_report's dpi
    _plt().close(fig)
    return name


def _thesis(single: str, several: str, runs: Sequence[RunData]) -> str:
    return f'cf. thesis {several if len(runs) > 1 else single}'


def comparison_figure(runs: Sequence[RunData]) -> str:
    """The thesis figure that compares the runs' laws: Fig. 4.15 (VDC vs computed torque),
    6.12 (backstepping vs computed torque), 7.7 (the sliding-mode laws)."""
    laws = {r.law for r in runs}
    if laws and all(str(law).startswith('sliding_mode') for law in laws):
        return 'Fig. 7.7'
    if 'backstepping' in laws and laws <= {'backstepping', 'computed_torque'}:
        return 'Fig. 6.12'
    if laws <= {'vdc', 'computed_torque'}:
        return 'Fig. 4.15'
    return 'Figs. 4.15/6.12/7.7'


def fig_trajectory_xy(runs: Sequence[RunData], out: Path) -> Figure:
    """Desired and actual object path in the XY plane (Figs. 4.7/4.10/5.5)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 5), layout='constrained')
    for run, c in zip(runs, _colors(len(runs)), strict=True):
        ax.plot(
            run.p_des[:, 0], run.p_des[:, 1], '--', color=c, lw=1.2, label=f'desired ({run.label})'
        )
        ax.plot(
            run.p_act[:, 0],
            run.p_act[:, 1],
            '-',
            color=c,
            lw=1.8,
            alpha=0.7,
            label=f'real ({run.label})',
        )
        ax.plot(*run.p_act[0, :2], 'o', color=c, ms=4)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.axis('equal')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(
        f'Object trajectory in the XY plane ({_thesis("Figs. 4.7/4.10", "Figs. 4.7/4.13", runs)})'
    )
    name = _save(fig, out, 'trajectory_xy.png')
    return Figure(name, 'Desired (dashed) and real (solid) object path in the world XY plane.')


def fig_trajectory_axes(runs: Sequence[RunData], out: Path) -> Figure:
    """x, y, z and heading of the object against time, desired and actual (Figs. 4.7/4.10)."""
    plt = _plt()
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True, layout='constrained')
    units = ('x [m]', 'y [m]', 'z [m]', 'heading β [rad]')
    for run, c in zip(runs, _colors(len(runs)), strict=True):
        des = [run.p_des[:, 0], run.p_des[:, 1], run.p_des[:, 2], _yaw(run.R_des)]
        act = [run.p_act[:, 0], run.p_act[:, 1], run.p_act[:, 2], _yaw(run.R_act)]
        for ax, d, a in zip(axes, des, act, strict=True):
            ax.plot(run.t, d, '--', color=c, lw=1.2, label=f'desired ({run.label})')
            ax.plot(run.t, a, '-', color=c, lw=1.6, alpha=0.7, label=f'real ({run.label})')
    for ax, u in zip(axes, units, strict=True):
        ax.set_ylabel(u)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel('time [s]')
    fig.suptitle(
        'Object pose against time, desired and real '
        f'({_thesis("Figs. 4.7/4.10, 5.6", "Figs. 4.10/4.13", runs)})'
    )
    name = _save(fig, out, 'trajectory_axes.png')
    return Figure(
        name, 'Object x, y, z [m] and heading β [rad] against time, desired (dashed) and real.'
    )


def fig_errors(runs: Sequence[RunData], out: Path, settle: float) -> Figure:
    """Position error per axis and orientation error against time (Figs. 4.8/4.11, 4.15)."""
    plt = _plt()
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True, layout='constrained')
    for k, (run, c) in enumerate(zip(runs, _colors(len(runs)), strict=True)):
        e = (run.p_des - run.p_act) * 1000.0
        ang = rotation_angle(run.R_des, run.R_act)
        for i in range(3):
            axes[i].plot(run.t, e[:, i], _STYLES[k % 4], color=c, lw=1.3, label=run.label)
        axes[3].plot(run.t, ang, _STYLES[k % 4], color=c, lw=1.3, label=run.label)
    for i, ax in enumerate(axes[:3]):
        ax.set_ylabel(f'e_{_AXES[i]} = {_AXES[i]}_d − {_AXES[i]} [mm]')
    axes[3].set_ylabel('orientation error |log(R_d Rᵀ)| [rad]')
    for ax in axes:
        ax.axvline(settle, color='0.6', lw=0.8, ls=':')
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel(f'time [s] (dotted line: end of the {settle:g} s settling time)')
    fig.suptitle(
        f'Object tracking errors ({_thesis("Figs. 4.8/4.11", comparison_figure(runs), runs)})'
    )
    name = _save(fig, out, 'tracking_errors.png')
    what = 'overlaid by run, ' if len(runs) > 1 else ''
    return Figure(
        name,
        f'Object position error per world axis [mm] and orientation error angle [rad], {what}'
        f'against time.',
    )


def fig_internal_forces(runs: Sequence[RunData], out: Path) -> Figure | None:
    """Desired and measured internal wrench per robot (Figs. 5.8/5.12).

    Robot i's internal wrench is its part of the contact wrench in (4.5):
    ``^TcF_I = ^TcU_o Φ_f F_int`` (6N,), from the measured F_int (4.8) and from F_int^d.
    """
    runs = [r for r in runs if r.grasp is not None and r.fint_mask.any()]
    if not runs:
        return None
    plt = _plt()
    n = max(len(r.robots) for r in runs)
    fig, axes = plt.subplots(
        len(_FINT_ROWS),
        n,
        figsize=(4.2 * n, 8),
        sharex=True,
        squeeze=False,
        layout='constrained',
    )
    for run, c in zip(runs, _colors(len(runs)), strict=True):
        m = run.fint_mask
        to_contact = (run.grasp.U_Tco @ run.grasp.Phi_f).T  # (6(N-1), 6N)
        meas = run.fint_meas[m] @ to_contact
        des = run.fint_des[m] @ to_contact
        for i, robot in enumerate(run.robots):
            for row, comp in enumerate(_FINT_ROWS):
                ax = axes[row, i]
                col = 6 * i + comp
                ax.plot(
                    run.t[m], des[:, col], '--', color=c, lw=1.2, label=f'desired ({run.label})'
                )
                ax.plot(
                    run.t[m],
                    meas[:, col],
                    '-',
                    color=c,
                    lw=1.0,
                    alpha=0.75,
                    label=f'measured ({run.label})',
                )
                unit = 'N' if comp < 3 else 'N·m'
                ax.set_ylabel(f'{_WRENCH[comp]} [{unit}]')
                ax.grid(True, alpha=0.3)
            axes[0, i].set_title(f'{robot} (in {robot}/grasp)')
    for ax in axes[-1]:
        ax.set_xlabel('time [s]')
    axes[0, 0].legend(fontsize=7)
    fig.suptitle('Desired and measured internal forces per robot (cf. thesis Figs. 5.8/5.12)')
    name = _save(fig, out, 'internal_forces.png')
    return Figure(
        name,
        'Internal part ^TcU_o Φ_f F_int of each robot\'s contact wrench (4.5), desired (dashed, '
        'from F_int^d) and measured (from the ee_wrench of all robots by (4.8)): forces [N], m_z '
        '[N·m].',
    )


def _grid(n: int) -> tuple[int, int]:
    cols = min(4, n)
    return math.ceil(n / cols), cols


def fig_parameters(run: RunData, robot: str, out: Path) -> Figure | None:
    """θ̂ of every body of one robot against time (Fig. 4.12)."""
    rs = run.robot[robot]
    if not rs.theta.size:
        return None
    plt = _plt()
    groups = group_names(rs.theta_names)
    rows, cols = _grid(len(groups))
    fig, axes = plt.subplots(
        rows,
        cols,
        figsize=(4.0 * cols, 2.8 * rows),
        sharex=True,
        squeeze=False,
        layout='constrained',
    )
    for ax, (body, idx) in zip(axes.flat, groups, strict=False):
        for i in idx:
            ax.plot(rs.theta_t, rs.theta[:, i], lw=1.0, label=rs.theta_names[i].split('/', 1)[-1])
        ax.set_title(body or 'θ̂', fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=5, ncol=2)
        ax.set_ylabel('θ̂ [kg, kg·m, kg·m²]' if 'joint' not in body else 'θ̂_a [SI]', fontsize=8)
    for ax in list(axes.flat)[len(groups) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel('time [s]')
    fig.suptitle(f'Parameter estimates θ̂ per body, {robot}, {run.label} (cf. thesis Fig. 4.12)')
    name = _save(fig, out, f'parameters_{run.name}_{robot}.png')
    return Figure(
        name,
        f'{run.label}: adapted parameters θ̂ of each body and actuator of {robot} against time '
        f'(mass [kg], first moments [kg·m], inertias [kg·m²]; actuators: J_m [kg·m²], friction).',
    )


def fig_efforts(run: RunData, out: Path) -> Figure | None:
    """Joint torques per robot against time."""
    robots = [r for r in run.robots if run.robot[r].effort.size]
    if not robots:
        return None
    plt = _plt()
    fig, axes = plt.subplots(
        len(robots),
        1,
        figsize=(8, 2.8 * len(robots)),
        sharex=True,
        squeeze=False,
        layout='constrained',
    )
    for ax, r in zip(axes[:, 0], robots, strict=True):
        rs = run.robot[r]
        for j, jn in enumerate(rs.effort_names):
            ax.plot(rs.effort_t, rs.effort[:, j], lw=0.9, label=jn)
        ax.set_ylabel(f'{r} torque [N·m]')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=3)
    axes[-1, 0].set_xlabel('time [s]')
    fig.suptitle(f'Control efforts (effort_command) per robot, {run.label}')
    name = _save(fig, out, f'efforts_{run.name}.png')
    return Figure(name, f'{run.label}: joint torque commands [N·m] of each robot against time.')


def _first_common_robot(runs: Sequence[RunData]) -> str | None:
    common = set(runs[0].robots).intersection(*(set(r.robots) for r in runs[1:]))
    return min(common, key=lambda r: (len(r), r)) if common else None


def _overlay_panels(titles, ylabels, curves, suptitle: str):
    """One panel per title; ``curves`` yields ``(t, Y (T, len(titles)), style, colour, labels)``
    per run, ``labels`` one legend entry per panel. The legend is on the first panel."""
    plt = _plt()
    rows, cols = _grid(len(titles))
    fig, axes = plt.subplots(
        rows, cols, figsize=(4.2 * cols, 2.6 * rows), sharex=True, squeeze=False
    )
    fig.set_layout_engine('constrained')
    for t, Y, style, c, labels in curves:
        for j, ax in enumerate(axes.flat[: len(titles)]):
            ax.plot(t, Y[:, j], style, color=c, lw=0.9, label=labels[j])
    for ax, title, ylabel in zip(axes.flat, titles, ylabels, strict=False):
        ax.set_title(title, fontsize=9)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(True, alpha=0.3)
    for ax in list(axes.flat)[len(titles) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel('time [s]')
    axes[0, 0].legend(fontsize=6)
    fig.suptitle(suptitle)
    return fig


_STYLES = ('-', '--', '-.', ':')


def fig_efforts_overlay(runs: Sequence[RunData], out: Path, settle: float) -> Figure | None:
    """Several runs: one robot's joint torques overlaid per joint, with each run's chatter (the
    torque chattering the Ch. 7 comparison is about)."""
    if len(runs) < 2:
        return None
    robot = _first_common_robot(runs)
    if robot is None or any(not r.robot[robot].effort.size for r in runs):
        return None
    names = runs[0].robot[robot].effort_names
    if any(r.robot[robot].effort_names != names for r in runs):
        return None
    curves = []
    for k, (run, c) in enumerate(zip(runs, _colors(len(runs)), strict=True)):
        rs = run.robot[robot]
        chatter = control_chatter({robot: unique_efforts(rs)}, settle=settle)
        labels = [f'{run.label} (chatter {chatter:.3g} N·m/step)'] + [run.label] * len(names)
        curves.append((rs.effort_t, rs.effort, _STYLES[k % 4], c, labels))
    fig = _overlay_panels(
        names,
        ['torque [N·m]'] * len(names),
        curves,
        f'Joint torque commands of {robot}, overlaid by run (cf. thesis Fig. 7.8)',
    )
    name = _save(fig, out, 'efforts_overlay.png')
    return Figure(
        name,
        f'Joint torque commands [N·m] of {robot} per joint, overlaid by run; the legend gives each '
        f'run\'s control chatter (mean |Δτ| per control period after {settle:g} s, this robot).',
    )


def fig_surfaces_overlay(runs: Sequence[RunData], out: Path) -> Figure | None:
    """Several runs of laws with a sliding surface (signals named ``…/s_…``): one robot's surface
    components overlaid (Fig. 7.8: proposed vs conventional sliding mode)."""
    if len(runs) < 2:
        return None
    robot = _first_common_robot(runs)
    if robot is None:
        return None
    names = [n for n in runs[0].robot[robot].signal_names if n.rpartition('/')[2].startswith('s_')]
    names = [n for n in names if all(n in r.robot[robot].signal_names for r in runs[1:])]
    if not names or any(not r.robot[robot].signals.size for r in runs):
        return None
    curves = []
    for k, (run, c) in enumerate(zip(runs, _colors(len(runs)), strict=True)):
        rs = run.robot[robot]
        cols = [rs.signal_names.index(n) for n in names]
        curves.append(
            (rs.signal_t, rs.signals[:, cols], _STYLES[k % 4], c, [run.label] * len(names))
        )
    fig = _overlay_panels(
        names,
        [f'[{_signal_unit(n)}]' for n in names],
        curves,
        f'Sliding surfaces of {robot}, overlaid by run (cf. thesis Fig. 7.8)',
    )
    name = _save(fig, out, 'surfaces_overlay.png')
    return Figure(name, f'Sliding-surface components of {robot} against time, overlaid by run.')


def _signal_unit(name: str) -> str:
    """Unit of a controller signal from its name (ControllerState.signal_names)."""
    entry = name.split('/', 1)[-1]
    if entry.startswith(('s_v', 'edot_v')):
        return 'm/s'
    if entry.startswith(('s_w', 'edot_w', 's_a')):
        return 'rad/s'
    if entry.startswith('e_r'):
        return 'rad'
    if entry.startswith('e_'):
        return 'm'
    return '-'


def _signal_groups(names: Sequence[str]) -> list[tuple[str, list[int]]]:
    """Subplots for signals: per body and kind (``s``, ``e``, ``edot``); singletons together."""
    groups: dict[str, list[int]] = {}
    for i, n in enumerate(names):
        body, _, entry = n.rpartition('/')
        groups.setdefault(f'{body}/{entry.split("_")[0]}' if body else entry, []).append(i)
    merged: dict[str, list[int]] = {}
    for key, idx in groups.items():
        if len(idx) == 1:
            entry = names[idx[0]].rpartition('/')[2]
            merged.setdefault(f'joints: {entry}', []).extend(idx)
        else:
            merged[key] = idx
    return list(merged.items())


def fig_signals(run: RunData, robot: str, out: Path) -> Figure | None:
    """The law's own signals of one robot (VDC: V^r − V per body, q̇^r − q̇ per joint)."""
    rs = run.robot[robot]
    if not rs.signals.size:
        return None
    plt = _plt()
    groups = _signal_groups(rs.signal_names)
    rows, cols = _grid(len(groups))
    fig, axes = plt.subplots(
        rows,
        cols,
        figsize=(4.0 * cols, 2.6 * rows),
        sharex=True,
        squeeze=False,
        layout='constrained',
    )
    for ax, (title, idx) in zip(axes.flat, groups, strict=False):
        for i in idx:
            n = rs.signal_names[i]
            label = n.rpartition('/')[2] if not title.startswith('joints') else n.split('/')[0]
            ax.plot(rs.signal_t, rs.signals[:, i], lw=0.9, label=f'{label} [{_signal_unit(n)}]')
        ax.set_title(title, fontsize=9)
        units = sorted({_signal_unit(rs.signal_names[i]) for i in idx})
        ax.set_ylabel(f'[{", ".join(units)}]', fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=5, ncol=2)
    for ax in list(axes.flat)[len(groups) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel('time [s]')
    what = (
        'sliding variables V^r − V per body, q̇^r − q̇ per joint'
        if rs.law.startswith('vdc')
        else 'error signals'
    )
    fig.suptitle(f'Law signals of {robot} ({rs.law}: {what}), {run.label}')
    name = _save(fig, out, f'signals_{run.name}_{robot}.png')
    return Figure(
        name,
        f'{run.label}: the {rs.law} law\'s own signals of {robot} ({what}) against time.',
    )


# -- report.md -------------------------------------------------------------------------------------
def _cell(m: dict[str, Any], key: str, scale: float, fmt: str) -> str:
    if fmt == 'pair':
        a, b = m.get('position_rms_first_m'), m.get('position_rms_last_m')
        if a is None or b is None:
            return 'n/a'
        return f'{a * scale:.3g} / {b * scale:.3g}'
    v = m.get(key)
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return 'n/a'
    if fmt == 's':
        return str(v)
    if fmt == 'd':
        return str(int(v))
    return format(v * scale, fmt)


def metrics_table(runs: Sequence[RunData], metrics: Sequence[dict[str, Any]]) -> str:
    """The markdown metrics table: a row per metric, one column per run."""
    head = '| metric | ' + ' | '.join(f'run {i + 1}: {r.label}' for i, r in enumerate(runs)) + ' |'
    sep = '|---|' + '---:|' * len(runs)
    lines = [head, sep]
    for label, key, scale, fmt in TABLE_ROWS:
        cells = [_cell(m, key, scale, fmt) for m in metrics]
        lines.append(f'| {label} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def write_markdown(
    out: Path,
    runs: Sequence[RunData],
    metrics: Sequence[dict[str, Any]],
    figures: Sequence[Figure],
    inputs: Sequence[str],
    settle: float,
) -> Path:
    """Write ``out/report.md`` (metrics table, figures, inputs); return its path."""
    lines = [
        '# mmr run report',
        '',
        f'Generated {datetime.now().isoformat(timespec="seconds")} by '
        f'`mmr report {" ".join(inputs)}`.',
        '',
        f'## Metrics (from the bags, after the first {settle:g} s)',
        '',
        metrics_table(runs, metrics),
        '',
        'Definitions (docs/report.md): position error |p_d − p| of the object origin, '
        'orientation error the angle of R_d Rᵀ, internal-force error the norm of the force rows '
        'of F_int^d − F_int with F_int from the recorded ee_wrench by (4.8); RMS and max over '
        'the samples after the settling time. Grasp error max and the real-time factor come '
        'from /sim/status, deadline misses from the controllers\' last controller_state plus '
        'the sim\'s missed commands. The same function on the same bag gives the run\'s '
        'metrics.json (`mmr_bringup.report_data.run_metrics`), so with the default settling '
        'time this table is metrics.json.',
        '',
        '## Figures',
        '',
    ]
    for f in figures:
        lines.append(f'- [`{f.file}`]({f.file}): {f.caption}')
    lines += ['']
    for f in figures:
        lines += [f'![{f.file}]({f.file})', '']
    lines += ['## Inputs', '']
    for i, run in enumerate(runs):
        n = sum(run.counts.values())
        scen = (
            f'`{run.run_dir / "scenario.yaml"}`'
            if run.scenario is not None
            else 'none (no scenario.yaml beside the bag: no internal forces)'
        )
        lines.append(
            f'- run {i + 1} ({run.label}): bag `{run.bag}` ({n} messages read on '
            f'{len(run.counts)} topics; {run.t.size} paired object samples over '
            f'{run.t[-1]:.3f} s); scenario {scen}.'
        )
    path = out / 'report.md'
    path.write_text('\n'.join(lines) + '\n', encoding='utf-8')
    return path


# -- entry points ----------------------------------------------------------------------------------
def _unique_labels(runs: Sequence[RunData]) -> None:
    """Number runs that share a label (``ch4_sim / vdc #1``, ``#2``) so legends tell them apart."""
    totals = Counter(r.label for r in runs)
    seen: Counter[str] = Counter()
    for run in runs:
        base = run.label
        if totals[base] > 1:
            seen[base] += 1
            run.label = f'{base} #{seen[base]}'


def build_report(
    inputs: Sequence[str | Path],
    out: str | Path,
    settle: float = 2.0,
    progress: Callable[[str], None] | None = None,
    dpi: int = DPI,
    figures: bool = True,
) -> ReportResult:
    """Read the runs, draw the figures and write ``report.md`` into ``out``.

    Parameters
    ----------
    inputs : sequence of str or Path
        Run folders or bags (:func:`mmr_bringup.report_data.find_bag`), at least one.
    out : str or Path
        Output folder (created).
    settle : float
        Settling time for the metrics [s].
    progress : callable, optional
        One-line progress messages (a line per bag and per figure); default stderr.
    dpi : int
        Resolution of the PNG figures [dots per inch].
    figures : bool
        Draw the figures; False: only the metrics and report.md (its figure list empty).

    Returns
    -------
    ReportResult

    Raises
    ------
    ReportError
        No input, or an input the report cannot use (the message says which and why).
    """
    if not inputs:
        raise ReportError('no input: give one or more run folders or bags')
    progress = progress or stderr_progress()
    runs = [read_run(p, progress) for p in inputs]
    _unique_labels(runs)
    from mmr_bringup.formation_report import FormationRun

    kinds = {isinstance(r, FormationRun) for r in runs}
    if len(kinds) > 1:
        raise ReportError('formation and transport runs cannot share one report: give one kind')
    if True in kinds:
        return _formation_report(runs, Path(out), [str(p) for p in inputs], progress)
    metrics = [run_metrics(r, settle) for r in runs]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    jobs: list[tuple[str, Callable[[], Figure | None]]] = [
        ('trajectory_xy', lambda: fig_trajectory_xy(runs, out)),
        ('trajectory_axes', lambda: fig_trajectory_axes(runs, out)),
        ('tracking_errors', lambda: fig_errors(runs, out, settle)),
        ('internal_forces', lambda: fig_internal_forces(runs, out)),
    ]
    if len(runs) > 1:
        jobs += [
            ('efforts_overlay', lambda: fig_efforts_overlay(runs, out, settle)),
            ('surfaces_overlay', lambda: fig_surfaces_overlay(runs, out)),
        ]
    for run in runs:
        for robot in run.robots:
            jobs.append(
                (
                    f'parameters {run.label} {robot}',
                    lambda run=run, robot=robot: fig_parameters(run, robot, out),
                )
            )
    for run in runs:
        jobs.append((f'efforts {run.label}', lambda run=run: fig_efforts(run, out)))
    for run in runs:
        for robot in run.robots:
            jobs.append(
                (
                    f'signals {run.label} {robot}',
                    lambda run=run, robot=robot: fig_signals(run, robot, out),
                )
            )
    drawn: list[Figure] = []
    with _plt().rc_context({'savefig.dpi': dpi}):
        for k, (what, job) in enumerate(jobs if figures else []):
            fig = job()
            if fig is None:
                progress(f'figure {k + 1}/{len(jobs)} {what}: no data, skipped')
            else:
                progress(f'figure {k + 1}/{len(jobs)} {out / fig.file}')
                drawn.append(fig)
    md = write_markdown(out, runs, metrics, drawn, [str(p) for p in inputs], settle)
    progress(f'wrote {md}')
    return ReportResult(out, md, drawn, metrics)


def _formation_report(
    runs: Sequence[Any], out: Path, inputs: Sequence[str], progress: Callable[[str], None]
) -> ReportResult:
    """The report of formation runs: Figs. 3.5–3.8 per run and the formation metrics table."""
    from mmr_bringup.formation_report import formation_figures, formation_metrics_table

    metrics = [run_metrics(r) for r in runs]
    out.mkdir(parents=True, exist_ok=True)
    figures: list[Figure] = []
    for run in runs:
        for file, caption in formation_figures(run, out):
            progress(f'figure {out / file}')
            figures.append(Figure(file, caption))
    lines = [
        '# mmr run report (formation, thesis Ch. 3)',
        '',
        f'Generated {datetime.now().isoformat(timespec="seconds")} by '
        f'`mmr report {" ".join(inputs)}`.',
        '',
        '## Metrics (from the bags)',
        '',
        formation_metrics_table([r.label for r in runs], metrics),
        '',
        'Definitions (docs/formation.md): l and ψ of each follower from the recorded odometries '
        'of the leader and the follower by (3.16)–(3.17), against the ranges of its current '
        'phase; time to enter its region, the fraction of the samples after it inside; '
        'corridor figures over its path through the corridor; distances between the platform '
        'frames, clearances between the 0.40 × 0.325 m footprints (the leader included) and to '
        'the walls. The same function on the same bag gives the run\'s metrics.json '
        '(`mmr_bringup.formation_report.formation_run_metrics`).',
        '',
        '## Figures',
        '',
    ]
    lines += [f'- [`{f.file}`]({f.file}): {f.caption}' for f in figures] + ['']
    for f in figures:
        lines += [f'![{f.file}]({f.file})', '']
    lines += ['## Inputs', '']
    for i, run in enumerate(runs):
        n = sum(run.counts.values())
        last = f'{run.t[-1]:.3f}' if run.t.size else '0'
        lines.append(
            f'- run {i + 1} ({run.label}): bag `{run.bag}` ({n} messages read on '
            f'{len(run.counts)} topics; {run.t.size} leader samples over {last} s); scenario '
            f'`{run.run_dir / "scenario.yaml"}`.'
        )
    md = out / 'report.md'
    md.write_text('\n'.join(lines) + '\n', encoding='utf-8')
    progress(f'wrote {md}')
    return ReportResult(out, md, figures, metrics)


def report_run(run_dir: str | Path) -> int:
    """``mmr run --report``: the report of one run folder into ``run_dir/report``.

    Returns the exit code: 0, or 2 with one line on stderr if the run cannot be reported.
    """
    return _report_cli([str(run_dir)], Path(run_dir) / 'report', 2.0)


def _report_cli(
    inputs: Sequence[str], out: Path, settle: float, dpi: int = DPI, figures: bool = True
) -> int:
    try:
        result = build_report(inputs, out, settle=settle, dpi=dpi, figures=figures)
    except ReportError as exc:
        print(f'mmr report: {exc}', file=sys.stderr)
        return 2
    print(f'mmr report: {len(result.figures)} figures and {result.markdown}')
    return 0


def _default_out(inputs: Sequence[str]) -> Path:
    if len(inputs) == 1:
        p = Path(inputs[0])
        return (p.parent if p.name == 'bag' or p.suffix == '.mcap' else p) / 'report'
    return Path('reports') / datetime.now().strftime('report-%Y%m%d-%H%M%S')


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``mmr report`` arguments."""
    parser.add_argument(
        'inputs',
        nargs='+',
        metavar='DIR_OR_BAG',
        help='run folders (mmr run --out) or bag directories',
    )
    parser.add_argument(
        '--out',
        help='output folder (default: DIR/report for one run, reports/report-<time> for several)',
    )
    parser.add_argument(
        '--settle',
        type=float,
        default=2.0,
        help='settling time left out of the metrics [s] (default 2)',
    )
    parser.add_argument(
        '--dpi',
        type=int,
        default=DPI,
        help=f'resolution of the PNG figures [dots per inch] (default {DPI})',
    )
    parser.add_argument(
        '--no-figures',
        action='store_true',
        help='only the metrics table and report.md, no figures',
    )


def run_report(args: argparse.Namespace) -> int:
    """``mmr report``: returns the process exit code (2 with one line on stderr on bad input)."""
    out = Path(args.out) if args.out else _default_out(args.inputs)
    return _report_cli(args.inputs, out, args.settle, args.dpi, not args.no_figures)


def main(argv: list[str] | None = None) -> int:
    """``python -m mmr_bringup.report DIR_OR_BAG...`` (same as ``mmr report``)."""
    parser = argparse.ArgumentParser(prog='mmr report', description=__doc__.splitlines()[0])
    add_arguments(parser)
    return run_report(parser.parse_args(argv))


if __name__ == '__main__':
    sys.exit(main())
