# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The formation kind of run (thesis Ch. 3): its series, metrics and figures from the bag (pure).

What a formation run records (``mmr run formation_sinusoid``, docs/formation.md): the virtual
leader's ``/leader/odom`` and every follower's ``/<name>/odom`` and ``/<name>/effort_command``,
beside ``/sim/status`` and ``/leader/status``. :func:`read_formation_run` pairs them by step
(stamp / control period) over ``0 <= t <= duration`` (the scenario's, from ``scenario.yaml``
beside the bag, with the ``mmr run`` overrides applied), and :func:`formation_metrics` is
``metrics.json``:

* per follower: the time to enter its region (the first sample inside the ranges of its current
  phase), the fraction of the remaining samples inside; with a corridor, the fraction of its
  path through the corridor (its x in the corridor's x range, weighted by |dx|) spent inside its
  current ranges, and whether it was inside them (and in which phase) when its platform frame
  reached the corridor;
* over all followers: the minimum distance between robot reference points (platform frames),
  the minimum footprint clearance between robots (the virtual leader included, as a box of the
  same robot) and the minimum footprint clearance to the corridor walls (virtual segments).

A follower's pose at step k counts only while it is controlled: its odometry at k results from
its command of step k − 1, so after its last recorded command (a follower lost mid-run) its
samples are NaN ("gone"), although the sim keeps publishing the uncontrolled robot.

``mmr report`` draws Figs. 3.5–3.8 from the same series (:func:`formation_figures`) and its
table from the same :func:`formation_run_metrics`, so the report and metrics.json agree.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mmr_control.formation import (
    footprint,
    formation_state,
    polygon_distance,
    polygon_segment_distance,
)
from mmr_control.formation_config import FormationScenario

__all__ = [
    'FORMATION_METRIC_KEYS',
    'FormationRun',
    'formation_figures',
    'formation_metrics',
    'formation_metrics_table',
    'formation_run_metrics',
    'formation_series',
    'formation_summary',
    'read_formation_run',
]

#: Keys every formation metrics.json has (null where a run cannot give them).
FORMATION_METRIC_KEYS = (
    'duration_s',
    'samples',
    'min_robot_distance_m',
    'min_robot_clearance_m',
    'min_wall_clearance_m',
    'followers',
)

_FOLLOWER_KINDS = ('odom', 'effort_command')
_ODOM = re.compile(rf'^/([A-Za-z0-9_]+)/({"|".join(_FOLLOWER_KINDS)})$')
_SHARED_TOPICS = ('/leader/odom', '/sim/status')


def formation_metric_topics(followers: Sequence[str]) -> list[str]:
    """Every topic :func:`read_formation_run` reads from a formation run of ``followers``
    (``mmr run --no-record`` records only these)."""
    return [*_SHARED_TOPICS, *(f'/{f}/{k}' for f in followers for k in _FOLLOWER_KINDS)]


@dataclass
class FormationRun:
    """The series of one formation run (module docstring).

    Attributes
    ----------
    label : str
        The scenario's name.
    bag, run_dir : Path
    scenario : FormationScenario
        From ``run_dir/scenario.yaml``.
    t : (n,) ndarray
        Sim time of the samples [s] (the steps with a leader state, 0 <= t <= duration).
    P_l : (n, 3) ndarray
        Leader poses [m, m, rad].
    P_f : dict of str to (n, 3) ndarray
        Follower poses; NaN rows where it has no odometry or is no longer controlled.
    last_command_s : dict of str to float or None
        Sim time of each follower's last recorded command [s].
    sim_missed : int
        Commands the sim missed (last /sim/status, all robots) [-].
    real_time_factor : float
        Median of the sim's real-time factor [-] (NaN without a status).
    counts : dict of str to int
        Messages read per topic.
    """

    label: str
    bag: Path
    run_dir: Path
    scenario: FormationScenario
    t: np.ndarray
    P_l: np.ndarray
    P_f: dict[str, np.ndarray]
    last_command_s: dict[str, float | None] = field(default_factory=dict)
    sim_missed: int = 0
    real_time_factor: float = float('nan')
    counts: dict[str, int] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """A file-name-safe form of :attr:`label`."""
        return re.sub(r'[^A-Za-z0-9_.-]+', '_', self.label.replace(' / ', '_')).strip('_')

    @property
    def robots(self) -> tuple[str, ...]:
        return tuple(self.scenario.follower_names)


def _stamp(msg: Any) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def _yaw(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def read_formation_run(
    bag: Path,
    run_dir: Path,
    scenario: FormationScenario,
    progress: Callable[[str], None] | None = None,
) -> FormationRun:
    """Read a formation run's bag (the module docstring says what is paired and how).

    Raises
    ------
    mmr_bringup.report_data.ReportError
        An unreadable bag.
    """
    from rosbags.highlevel import AnyReader
    from rosbags.highlevel.anyreader import AnyReaderError

    from mmr_bringup.report_data import ReportError

    sc = scenario
    period_ns = int(round(sc.control_period * 1e9))
    names = set(sc.follower_names)
    leader: dict[int, tuple[float, float, float]] = {}
    odom: dict[str, dict[int, tuple[float, float, float]]] = {n: {} for n in names}
    last_cmd: dict[str, int] = {}
    sim: list[tuple[float, int]] = []
    counts: dict[str, int] = {}
    try:
        with AnyReader([bag]) as reader:
            conns = []
            for c in reader.connections:
                m = _ODOM.match(c.topic)
                if c.topic in _SHARED_TOPICS or (m and m.group(1) in names):
                    conns.append(c)
            if progress:
                total = sum(c.msgcount for c in conns)
                progress(f'reading {bag} ({total} messages of {len(conns)} topics)')
            for conn, _, raw in reader.messages(connections=conns):
                msg = reader.deserialize(raw, conn.msgtype)
                topic = conn.topic
                counts[topic] = counts.get(topic, 0) + 1
                if topic == '/sim/status':
                    sim.append((float(msg.real_time_factor), int(np.sum(msg.missed_commands))))
                    continue
                k = int(round(_stamp(msg) / period_ns))
                if topic == '/leader/odom':
                    p = msg.pose.pose
                    leader[k] = (p.position.x, p.position.y, _yaw(p.orientation))
                    continue
                robot, kind = _ODOM.match(topic).groups()
                if kind == 'odom':
                    p = msg.pose.pose
                    odom[robot][k] = (p.position.x, p.position.y, _yaw(p.orientation))
                else:
                    last_cmd[robot] = max(last_cmd.get(robot, -1), k)
    except AnyReaderError as exc:
        raise ReportError(f'{bag}: cannot read the bag: {exc}') from None
    k_end = int(round(sc.duration / sc.control_period))
    steps = sorted(k for k in leader if 0 <= k <= k_end)
    t = np.array(steps, dtype=float) * sc.control_period
    P_l = np.array([leader[k] for k in steps], dtype=float).reshape(-1, 3)
    nan = (math.nan,) * 3
    P_f = {}
    for n in sc.follower_names:
        # The pose at step k follows the command of step k - 1 (module docstring).
        live = last_cmd.get(n, -2) + 1
        P_f[n] = np.array(
            [odom[n].get(k, nan) if k <= live else nan for k in steps], dtype=float
        ).reshape(-1, 3)
    rtf = np.array([r for r, _ in sim if r > 0.0])
    return FormationRun(
        label=sc.name,
        bag=bag,
        run_dir=run_dir,
        scenario=sc,
        t=t,
        P_l=P_l,
        P_f=P_f,
        last_command_s={
            n: (last_cmd[n] * sc.control_period if n in last_cmd else None)
            for n in sc.follower_names
        },
        sim_missed=sim[-1][1] if sim else 0,
        real_time_factor=float(np.median(rtf)) if rtf.size else math.nan,
        counts=counts,
    )


def formation_series(sc: FormationScenario, t, P_l, P_f: dict) -> dict[str, dict]:
    """Per follower: ``l`` [m], ``psi`` [rad] (wrapped to its current region) by (3.16)–(3.17),
    ``inside`` (its current ranges) and ``ok`` (a pose); (n,) arrays, NaN / False where the
    follower has no pose."""
    t = np.asarray(t, dtype=float)
    P_l = np.asarray(P_l, dtype=float)
    d = sc.formation.d
    per: dict = {}
    for f in sc.followers:
        P = np.asarray(P_f[f.name], dtype=float)
        ok = np.all(np.isfinite(P), axis=1)
        l = np.full(len(t), np.nan)
        psi = np.full(len(t), np.nan)
        inside = np.zeros(len(t), dtype=bool)
        for k in np.flatnonzero(ok):
            r = f.schedule.at(P_l[k, 0])
            lk, pk, _ = formation_state(P_l[k], P[k], d)  # (3.16)-(3.17)
            l[k], psi[k] = lk, float(r.wrap_psi(pk))
            inside[k] = bool(r.contains(lk, pk))
        per[f.name] = {'l': l, 'psi': psi, 'inside': inside, 'ok': ok}
    return per


def _reach(P) -> float:
    """Largest distance [m] from a platform frame to a corner of its footprint."""
    return float(np.max(np.linalg.norm(footprint(P) - np.asarray(P[:2], dtype=float), axis=1)))


def _point_segment(p: np.ndarray, a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ab = b - a
    u = float(np.clip(np.dot(p - a, ab) / max(float(np.dot(ab, ab)), 1e-300), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + u * ab)))


def formation_metrics(sc: FormationScenario, t, P_l, P_f: dict) -> dict:
    """Metrics of one run (module docstring), with the l, ψ series under ``_series``.

    Parameters
    ----------
    sc : FormationScenario
    t : (n,) array
        Sim time [s] of the samples.
    P_l : (n, 3) array
        Leader poses [m, m, rad].
    P_f : dict name -> (n, 3) array
        Follower poses; NaN rows for samples after a follower stopped.

    The footprint clearances are exact minima: a pair (or a wall) is measured only when the
    bound ``|p_a − p_b| − reach_a − reach_b`` (each footprint lies within its reach of its
    platform frame) could still lower the minimum found so far.
    """
    t = np.asarray(t, dtype=float)
    P_l = np.asarray(P_l, dtype=float)
    out: dict = {'duration_s': float(t[-1]) if len(t) else 0.0, 'samples': int(len(t))}
    per = formation_series(sc, t, P_l, P_f)
    for f in sc.followers:
        m = per[f.name]
        P = np.asarray(P_f[f.name], dtype=float)
        ok, inside = m.pop('ok'), m['inside']
        entered = np.flatnonzero(inside)
        if entered.size:
            k0 = entered[0]
            live = ok[k0:]
            m['time_to_enter_s'] = float(t[k0])
            m['fraction_inside_after_entry'] = float(inside[k0:][live].mean())
        else:
            m['time_to_enter_s'] = None
            m['fraction_inside_after_entry'] = 0.0
        if sc.corridor is not None:
            x0, x1 = sc.corridor['x']
            x = np.where(ok, P[:, 0], np.nan)
            dx = np.abs(np.diff(x, prepend=x[0])) if len(x) else x
            inc = (x >= x0) & (x <= x1) & np.isfinite(dx)
            total = float(dx[inc].sum())
            m['corridor_fraction_inside'] = (
                float(dx[inc & inside].sum() / total) if total > 0 else None
            )
            entry = np.flatnonzero(np.nan_to_num(x, nan=-np.inf) >= x0)
            m['inside_at_corridor_entry'] = bool(inside[entry[0]]) if entry.size else None
            m['phase_at_corridor_entry'] = (
                int(f.schedule.phase(P_l[entry[0], 0])) if entry.size else None
            )
    # Distances: reference points, footprints (robots and virtual leader), walls.
    names = [f.name for f in sc.followers]
    d_ref, d_fp, d_wall = math.inf, math.inf, math.inf
    walls = sc.walls()
    reach = _reach(np.zeros(3))  # the same box for every robot, the leader included
    for k in range(len(t)):
        poses = {'leader': P_l[k]}
        for n in names:
            P = np.asarray(P_f[n][k], dtype=float)
            if np.all(np.isfinite(P)):
                poses[n] = P
        pts = {n: np.asarray(P[:2], dtype=float) for n, P in poses.items()}
        polys: dict = {}

        def poly(n: str, poses=poses, polys=polys) -> np.ndarray:
            if n not in polys:
                polys[n] = footprint(poses[n])
            return polys[n]

        keys = list(poses)
        for i, a in enumerate(keys):
            for b in keys[i + 1 :]:
                dist = float(np.linalg.norm(pts[a] - pts[b]))
                d_ref = min(d_ref, dist)
                if dist - 2.0 * reach < d_fp:
                    d_fp = min(d_fp, polygon_distance(poly(a), poly(b)))
            if a != 'leader':
                for wa, wb in walls:
                    if _point_segment(pts[a], wa, wb) - reach < d_wall:
                        d_wall = min(d_wall, polygon_segment_distance(poly(a), wa, wb))
    out['min_robot_distance_m'] = d_ref
    out['min_robot_clearance_m'] = d_fp
    out['min_wall_clearance_m'] = d_wall if walls else None
    out['followers'] = {
        n: {k: v for k, v in m.items() if k not in ('l', 'psi', 'inside')} for n, m in per.items()
    }
    out['_series'] = per
    return out


def formation_run_metrics(run: FormationRun) -> dict[str, Any]:
    """``metrics.json`` of a formation run: :func:`formation_metrics` of its series, with the
    sim's missed commands, its real-time factor and each follower's last command time."""
    m = formation_metrics(run.scenario, run.t, run.P_l, run.P_f)
    m.pop('_series')
    m['kind'] = 'formation'
    m['missed_commands'] = int(run.sim_missed)
    m['real_time_factor'] = run.real_time_factor
    m['last_command_s'] = dict(run.last_command_s)
    return m


def _fmt(v: Any, fmt: str) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return 'n/a'
    if isinstance(v, bool):
        return 'yes' if v else 'no'
    return format(v, fmt)


def _rows(m: dict[str, Any]) -> list[tuple[str, str]]:
    rows = [
        ('duration [s]', _fmt(m.get('duration_s'), '.3f')),
        ('samples', _fmt(m.get('samples'), 'd')),
    ]
    for n, f in (m.get('followers') or {}).items():
        frac = f.get('fraction_inside_after_entry')
        rows += [
            (f'{n}: time to enter its region [s]', _fmt(f.get('time_to_enter_s'), '.3f')),
            (f'{n}: inside after entry [%]', _fmt(None if frac is None else 100 * frac, '.2f')),
        ]
        if 'corridor_fraction_inside' in f:
            cf = f.get('corridor_fraction_inside')
            rows += [
                (f'{n}: corridor inside [%]', _fmt(None if cf is None else 100 * cf, '.2f')),
                (f'{n}: inside at corridor entry', _fmt(f.get('inside_at_corridor_entry'), '')),
                (f'{n}: phase at corridor entry', _fmt(f.get('phase_at_corridor_entry'), 'd')),
            ]
    rows += [
        ('min distance, reference points [m]', _fmt(m.get('min_robot_distance_m'), '.4f')),
        ('min clearance, footprints [m]', _fmt(m.get('min_robot_clearance_m'), '.4f')),
        ('min clearance to the walls [m]', _fmt(m.get('min_wall_clearance_m'), '.4f')),
        ('missed commands (sim)', _fmt(m.get('missed_commands'), 'd')),
        ('real-time factor', _fmt(m.get('real_time_factor'), '.3g')),
    ]
    return rows


def formation_summary(metrics: dict[str, Any]) -> str:
    """A short fixed-width table of a formation run's metrics, for the terminal."""
    return '\n'.join(f'  {label:<38} {value:>10}' for label, value in _rows(metrics))


def formation_metrics_table(labels: Sequence[str], metrics: Sequence[dict[str, Any]]) -> str:
    """The markdown metrics table of formation runs: a row per metric, a column per run."""
    tables = [dict(_rows(m)) for m in metrics]
    keys: list[str] = []
    for m in metrics:
        for label, _ in _rows(m):
            if label not in keys:
                keys.append(label)
    head = '| metric | ' + ' | '.join(f'run {i + 1}: {x}' for i, x in enumerate(labels)) + ' |'
    lines = [head, '|---|' + '---:|' * len(labels)]
    for k in keys:
        lines.append(f'| {k} | ' + ' | '.join(t.get(k, '') for t in tables) + ' |')
    return '\n'.join(lines)


def formation_figures(run: FormationRun, out: Path) -> list[tuple[str, str]]:
    """Figs. 3.5–3.8 of one run: ``[(file, caption)]`` written into ``out``.

    ``<run>_trajectories.png``: the leader's and the followers' paths with the walls;
    ``<run>_formation.png``: l and ψ of each follower against time with its ranges shaded.
    """
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    sc = run.scenario
    t, P_l, P_f = run.t, run.P_l, run.P_f
    series = formation_series(sc, t, P_l, P_f)
    colors = ['tab:red', 'tab:green', 'tab:purple', 'tab:orange']
    files = []
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(P_l[:, 0], P_l[:, 1], 'b-', label='leader (virtual)')
    for c, n in zip(colors, sc.follower_names, strict=False):
        ax.plot(P_f[n][:, 0], P_f[n][:, 1], '-', color=c, label=n)
    for wa, wb in sc.walls():
        ax.plot([wa[0], wb[0]], [wa[1], wb[1]], 'k-', lw=3)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_aspect('equal')
    ax.legend(loc='best')
    ax.set_title(f'{sc.name}: trajectories (cf. Figs. 3.5, 3.7)')
    fig.tight_layout()
    name = f'{run.name}_trajectories.png'
    fig.savefig(out / name, dpi=120)
    plt.close(fig)
    files.append((name, f'{run.label}: leader and follower paths (cf. thesis Figs. 3.5, 3.7)'))
    n_f = len(sc.followers)
    fig, axes = plt.subplots(2, n_f, figsize=(5 * n_f, 6), squeeze=False)
    for j, f in enumerate(sc.followers):
        s = series[f.name]
        lo = np.array(
            [
                [r.l_min, r.l_max, r.psi_min, r.psi_max]
                for r in (f.schedule.at(x) for x in P_l[:, 0])
            ]
        ).reshape(-1, 4)
        c = colors[j % len(colors)]
        axes[0, j].plot(t, s['l'], color=c)
        axes[0, j].fill_between(t, lo[:, 0], lo[:, 1], color='gray', alpha=0.3)
        axes[0, j].set_ylabel('l_lf [m]')
        axes[0, j].set_title(f'{f.name}: distance and bearing (cf. Figs. 3.6, 3.8)')
        axes[1, j].plot(t, s['psi'], color=c)
        axes[1, j].fill_between(t, lo[:, 2], lo[:, 3], color='gray', alpha=0.3)
        axes[1, j].set_ylabel('psi_lf [rad]')
        axes[1, j].set_xlabel('t [s]')
    fig.tight_layout()
    name = f'{run.name}_formation.png'
    fig.savefig(out / name, dpi=120)
    plt.close(fig)
    files.append(
        (name, f'{run.label}: l and psi against time, ranges shaded (cf. thesis Figs. 3.6, 3.8)')
    )
    return files
