# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Time series and metrics of a recorded run, read from its rosbag2 bag (pure: no rclpy).

``mmr report`` (:mod:`mmr_bringup.report`) draws figures from what this module extracts:

* object pose, desired (``/object/reference``) and actual (``/object/state``), paired by header
  stamp; the time axis starts at the first paired stamp (as ``metrics.json``);
* internal forces: measured ``F_int = Ω ^oU_Tc ^TcF`` (4.8) from the ``/mmr<i>/ee_wrench`` of every
  robot at one stamp, with :class:`mmr_control.grasp.Grasp` built from the scenario's grasp
  placements, and desired ``F_int^d`` from ``/object/reference.internal_force_desired``;
* per robot: joint torques (``effort_command``), the law's signals and θ̂ (``controller_state``,
  names from the messages that carry them), deadline misses;
* ``/sim/status``: grasp error, missed commands and real-time factor.

The metrics (:func:`run_metrics`) are ``metrics.json``: ``mmr run`` writes
``run_metrics(read_run(bag))`` once the graph has stopped, and ``mmr report`` calls the same two
functions on the same bag, so the two are equal.

Duplicate stamps on one topic (the sim publishes its state before the trajectory starts, all at
stamp 0): the last message of a stamp is kept.

A formation run (``kind: formation`` in the ``scenario.yaml`` beside the bag) is read by
:func:`mmr_bringup.formation_report.read_formation_run` instead, and its metrics are
:func:`mmr_bringup.formation_report.formation_run_metrics`: ``read_run`` and ``run_metrics``
dispatch on the kind, so ``metrics.json`` is ``run_metrics(read_run(bag))`` for both.
"""

from __future__ import annotations

import re
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from mmr_bringup.metrics import control_chatter, tracking_metrics
from mmr_control.grasp import Grasp
from mmr_control.rotations import quat_to_matrix
from mmr_control.scenario import Scenario, ScenarioError
from mmr_ros.conversions import stamp_ns

__all__ = [
    'ReportError',
    'RobotSeries',
    'RunData',
    'find_bag',
    'grasp_from_scenario',
    'group_names',
    'read_run',
    'metric_topics',
    'run_metrics',
    'stderr_progress',
    'unique_efforts',
]

#: Topics the report and the metrics read (the rest of the bag is skipped without
#: deserialising it): the object's, and these of every robot.
_OBJECT_TOPICS = ('/object/reference', '/object/state', '/sim/status')
_ROBOT_KINDS = ('ee_wrench', 'effort_command', 'controller_state')
_ROBOT_TOPIC = re.compile(rf'^/(mmr[0-9]+)/({"|".join(_ROBOT_KINDS)})$')
#: A driven wheel pressed on the ground by less than this has lost its traction: the run's
#: ``wheel_unloaded`` names the robot (metrics.json; ``mmr run`` warns) [N].
WHEEL_UNLOADED_N = 1.0


def metric_topics(robots: Sequence[str]) -> list[str]:
    """Every topic :func:`read_run` reads from a transport run of ``robots``: what a bag must
    hold for ``metrics.json`` (``mmr run --no-record`` records only these)."""
    return [*_OBJECT_TOPICS, *(f'/{r}/{k}' for r in robots for k in _ROBOT_KINDS)]


class ReportError(RuntimeError):
    """Input the report cannot use; the message names the path and says why, in one sentence."""


def grasp_from_scenario(scenario: Scenario) -> Grasp:
    """The :class:`~mmr_control.grasp.Grasp` of a scenario's grasp placements.

    Each robot's ``grasp`` is ``^oT_ic`` as x y z [m] roll pitch yaw [rad]; the rotation is
    ``pinocchio.rpy.rpyToMatrix(roll, pitch, yaw)`` (= R_z(yaw) R_y(pitch) R_x(roll)).
    """
    import pinocchio as pin

    return Grasp(
        [
            (pin.rpy.rpyToMatrix(*map(float, r.grasp[3:])), np.array(r.grasp[:3]))
            for r in scenario.robots
        ]
    )


def find_bag(path: str | Path) -> tuple[Path, Path | None]:
    """Where the bag of an input is, and the run folder it belongs to.

    Parameters
    ----------
    path : str or Path
        A run folder (``mmr run --out DIR``: ``DIR/bag/``), a bag directory (``metadata.yaml``
        or ``*.mcap`` inside) or a ``.mcap`` file of one.

    Returns
    -------
    bag : Path
        The bag directory.
    run_dir : Path or None
        The folder holding ``scenario.yaml``/``metrics.json`` next to the bag, if there is one.

    Raises
    ------
    ReportError
        No bag at ``path``.
    """
    p = Path(path)
    if not p.exists():
        raise ReportError(f'{p}: no such file or directory')
    if p.is_file() and p.suffix == '.mcap':
        p = p.parent
    if p.is_dir() and (p / 'bag').is_dir():
        bag = p / 'bag'
    elif p.is_dir() and ((p / 'metadata.yaml').is_file() or any(p.glob('*.mcap'))):
        bag = p
    else:
        raise ReportError(
            f'{p}: no bag found (expected a run folder with bag/ inside, as written by '
            f'mmr run --out, or a rosbag2 bag directory)'
        )
    if not (bag / 'metadata.yaml').is_file():
        raise ReportError(
            f'{bag}: bag has no metadata.yaml (the recorder was killed?): recover it first with '
            f'python -m mmr_bringup.recorder recover {bag}'
        )
    parent = bag.parent
    run_dir = (
        parent
        if (parent / 'scenario.yaml').is_file() or (parent / 'metrics.json').is_file()
        else None
    )
    return bag, run_dir


@dataclass
class RobotSeries:
    """What one robot's controller did during a run.

    Attributes
    ----------
    name : str
        Namespace, e.g. ``mmr1``.
    law : str
        Law named in ``controller_state`` ('' if none was recorded).
    effort_t : (K,) ndarray
        Stamps of ``effort_command`` [s] on the run's time axis.
    effort : (K, n) ndarray
        Joint torques [N·m], columns named by ``effort_names``.
    signal_t, signals, signal_names
        The law's signals ``controller_state.signals`` (e.g. V^r − V per body for VDC,
        [m/s], [rad/s]), (K, s).
    theta_t, theta, theta_names
        θ̂ per sample (K, p), named ``<body>/<parameter>``.
    deadline_misses : int or None
        The last ``deadline_misses`` the controller published [-].
    rejected_inputs : int
        The last ``rejected_inputs`` the controller published (0 in bags from before the
        field) [-].
    """

    name: str
    law: str = ''
    effort_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    effort: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    effort_names: list[str] = field(default_factory=list)
    signal_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    signals: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    signal_names: list[str] = field(default_factory=list)
    theta_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    theta: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    theta_names: list[str] = field(default_factory=list)
    deadline_misses: int | None = None
    rejected_inputs: int = 0


@dataclass
class RunData:
    """The time series of one recorded run (module docstring).

    Attributes
    ----------
    label : str
        ``<scenario> / <law>``, for legends and table headers.
    bag : Path
    run_dir : Path or None
    scenario : Scenario or None
        From ``scenario.yaml`` beside the bag (None if absent: no internal forces then).
    law : str
    robots : tuple of str
    t0_ns : int
        First stamp with both a reference and a state [ns]; the time origin (0 if there is
        none, see ``read_run(allow_empty=True)``).
    t : (T,) ndarray
        Paired stamps [s] from ``t0_ns``.
    p_des, p_act : (T, 3) ndarray
        Object position, desired and actual, in the world frame [m].
    R_des, R_act : (T, 3, 3) ndarray
        Object orientation ^wR_o, desired and actual.
    fint_mask : (T,) bool ndarray
        Samples at which every robot's ``ee_wrench`` was recorded.
    fint_meas, fint_des : (T, 6(N-1)) ndarray
        Measured (4.8) and desired internal force [N, N·m]; NaN rows where ``fint_mask`` is
        False. ``fint_des`` is zero where the reference carries none (as metrics.json).
    contact_wrench : (T, 6N) ndarray
        The recorded contact wrenches ``^TcF`` stacked by robot [N, N·m] (NaN where missing).
    grasp : Grasp or None
    sim_t : (S,) ndarray
        ``/sim/status`` stamps [s] from ``t0_ns``.
    grasp_error_max : (S,) ndarray
        ``grasp_error_max`` per status [m].
    rtf : (S,) ndarray
        ``real_time_factor`` per status [-].
    sim_missed : int
        Commands the sim missed (last status, all robots) [-].
    sim_rejected : int
        Commands the sim rejected: non-finite or wrong length (last status, all robots) [-].
    wheel_load_min : dict of str to float
        Per robot, the smallest normal force on a driven wheel since the start (last status's
        ``wheel_load_min``) [N]; empty without one.
    robot : dict of str to RobotSeries
    counts : dict of str to int
        Messages read per topic.
    stamps : dict of str to int
        Distinct header stamps of ``/object/reference`` and ``/object/state``.
    t_last_ns : int
        Last paired stamp [ns] (0 without one).
    """

    label: str
    bag: Path
    run_dir: Path | None
    scenario: Scenario | None
    law: str
    robots: tuple[str, ...]
    t0_ns: int
    t: np.ndarray
    p_des: np.ndarray
    p_act: np.ndarray
    R_des: np.ndarray
    R_act: np.ndarray
    fint_mask: np.ndarray
    fint_meas: np.ndarray
    fint_des: np.ndarray
    contact_wrench: np.ndarray
    grasp: Grasp | None
    sim_t: np.ndarray
    grasp_error_max: np.ndarray
    rtf: np.ndarray
    sim_missed: int
    robot: dict[str, RobotSeries]
    counts: dict[str, int]
    stamps: dict[str, int] = field(default_factory=dict)
    t_last_ns: int = 0
    sim_rejected: int = 0
    wheel_load_min: dict[str, float] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """A file-name-safe form of :attr:`label`."""
        return re.sub(r'[^A-Za-z0-9_.-]+', '_', self.label.replace(' / ', '_')).strip('_')


def _robot_key(name: str) -> int:
    return int(name[3:])


def _load_scenario(run_dir: Path | None) -> Scenario | None:
    if run_dir is None or not (run_dir / 'scenario.yaml').is_file():
        return None
    try:
        return Scenario.load(run_dir / 'scenario.yaml')
    except ScenarioError as exc:
        raise ReportError(f'{run_dir / "scenario.yaml"}: {exc}') from None


def _load_formation(run_dir: Path | None):
    """The run's FormationScenario if its ``scenario.yaml`` is of the formation kind, else None."""
    if run_dir is None or not (run_dir / 'scenario.yaml').is_file():
        return None
    from mmr_bringup.scenarios import scenario_kind
    from mmr_control.formation_config import FormationConfigError, FormationScenario

    path = run_dir / 'scenario.yaml'
    try:
        if scenario_kind(path) != 'formation':
            return None
        return FormationScenario.load(path)
    except (FormationConfigError, ValueError) as exc:
        raise ReportError(f'{path}: {exc}') from None


def _last_named(series: list[tuple[int, Any, Any]]) -> list[str]:
    names: list[str] = []
    for _, _, n in series:
        if len(n):
            names = list(n)
    return names


def _matrix(rows: list[np.ndarray]) -> np.ndarray:
    """Stack equal-length rows (T, k); rows of another length (a layout change) are dropped."""
    if not rows:
        return np.zeros((0, 0))
    k = len(rows[-1])
    return np.array([r for r in rows if len(r) == k], dtype=float).reshape(-1, k)


def read_run(
    path: str | Path,
    progress: Callable[[str], None] | None = None,
    run_dir: str | Path | None = None,
    allow_empty: bool = False,
) -> RunData:
    """Read one run's bag (and the ``scenario.yaml`` beside it).

    Parameters
    ----------
    path : str or Path
        Run folder or bag (:func:`find_bag`).
    progress : callable, optional
        Called with a one-line progress message (start and end of the bag).
    run_dir : str or Path, optional
        The run folder holding ``scenario.yaml``, for a bag kept elsewhere (``mmr run
        --no-record`` records into a temporary folder); default: beside the bag.
    allow_empty : bool
        Return a run without object samples (empty ``t``) instead of raising, for the metrics
        of a run that failed before its trajectory started.

    Returns
    -------
    RunData

    Raises
    ------
    ReportError
        No bag or an unreadable bag; unless ``allow_empty``, also no ``/object/state`` or
        ``/object/reference`` in it, or no stamp at which both were recorded.
    """
    from rosbags.highlevel import AnyReader
    from rosbags.highlevel.anyreader import AnyReaderError

    bag, beside = find_bag(path)
    run_dir = Path(run_dir) if run_dir is not None else beside
    formation = _load_formation(run_dir)
    if formation is not None:
        from mmr_bringup.formation_report import read_formation_run

        return read_formation_run(bag, run_dir, formation, progress)
    scenario = _load_scenario(run_dir)
    started = time.monotonic()
    ref: dict[int, tuple] = {}
    state: dict[int, tuple] = {}
    wrench: dict[str, dict[int, np.ndarray]] = {}
    effort: dict[str, list] = {}
    ctrl: dict[str, list] = {}
    sim: list[tuple[int, float, float, int]] = []
    wheel_load_min: dict[str, float] = {}
    counts: dict[str, int] = {}
    try:
        with AnyReader([bag]) as reader:
            conns = [
                c
                for c in reader.connections
                if c.topic in _OBJECT_TOPICS or _ROBOT_TOPIC.match(c.topic)
            ]
            topics = {c.topic for c in reader.connections}
            for needed in ('/object/state', '/object/reference'):
                if needed not in topics and not allow_empty:
                    raise ReportError(
                        f'{bag}: the bag has no {needed} topic: the report needs the object\'s '
                        f'desired and actual pose (topics in the bag: '
                        f'{", ".join(sorted(topics)) or "none"})'
                    )
            total = sum(c.msgcount for c in conns)
            if progress:
                progress(f'reading {bag} ({total} messages of {len(conns)} topics)')
            for conn, _, raw in reader.messages(connections=conns):
                msg = reader.deserialize(raw, conn.msgtype)
                topic = conn.topic
                counts[topic] = counts.get(topic, 0) + 1
                if topic == '/object/reference':
                    p, o = msg.pose.position, msg.pose.orientation
                    ref[stamp_ns(msg.header)] = (
                        (p.x, p.y, p.z),
                        (o.x, o.y, o.z, o.w),
                        np.array(msg.internal_force_desired, dtype=float),
                    )
                elif topic == '/object/state':
                    p, o = msg.pose.position, msg.pose.orientation
                    state[stamp_ns(msg.header)] = ((p.x, p.y, p.z), (o.x, o.y, o.z, o.w))
                elif topic == '/sim/status':
                    sim.append(
                        (
                            stamp_ns(msg.header),
                            float(msg.grasp_error_max),
                            float(msg.real_time_factor),
                            int(np.sum(msg.missed_commands)),
                            int(np.sum(msg.rejected_commands)),
                        )
                    )
                    # (a bag recorded before SimStatus had the field has no such attribute)
                    mins = getattr(msg, 'wheel_load_min', ())
                    wheel_load_min = dict(zip(msg.robot_names, map(float, mins), strict=False))
                else:
                    robot, kind = _ROBOT_TOPIC.match(topic).groups()
                    if kind == 'ee_wrench':
                        f, n = msg.wrench.force, msg.wrench.torque
                        wrench.setdefault(robot, {})[stamp_ns(msg.header)] = np.array(
                            [f.x, f.y, f.z, n.x, n.y, n.z]
                        )
                    elif kind == 'effort_command':
                        effort.setdefault(robot, []).append(
                            (
                                stamp_ns(msg.header),
                                np.array(msg.effort, dtype=float),
                                list(msg.name),
                            )
                        )
                    else:
                        ctrl.setdefault(robot, []).append(
                            (
                                stamp_ns(msg.header),
                                msg.law,
                                np.array(msg.signals, dtype=float),
                                list(msg.signal_names),
                                np.array(msg.theta_hat, dtype=float),
                                list(msg.theta_names),
                                int(msg.deadline_misses),
                                int(getattr(msg, 'rejected_inputs', 0)),
                            )
                        )
    except AnyReaderError as exc:
        raise ReportError(f'{bag}: cannot read the bag: {exc}') from None
    stamps = sorted(set(ref) & set(state))
    if not stamps and not allow_empty:
        raise ReportError(
            f'{bag}: no /object/reference and /object/state messages with the same stamp '
            f'({len(ref)} references, {len(state)} states)'
        )
    t0 = stamps[0] if stamps else 0
    t = (np.array(stamps, dtype=np.int64) - t0) * 1e-9
    p_des = np.array([ref[s][0] for s in stamps], dtype=float).reshape(-1, 3)
    p_act = np.array([state[s][0] for s in stamps], dtype=float).reshape(-1, 3)
    R_des = quat_to_matrix(np.array([ref[s][1] for s in stamps]))
    R_act = quat_to_matrix(np.array([state[s][1] for s in stamps]))

    if scenario is not None:
        robots = scenario.robot_names
    else:
        robots = tuple(sorted(set(wrench) | set(effort) | set(ctrl), key=_robot_key))
    n = len(robots)
    grasp = grasp_from_scenario(scenario) if scenario is not None and n >= 2 else None
    k = 6 * max(n - 1, 0)
    Fc = np.full((len(stamps), 6 * n), np.nan)
    for i, r in enumerate(robots):
        w = wrench.get(r, {})
        for j, s in enumerate(stamps):
            if s in w:
                Fc[j, 6 * i : 6 * i + 6] = w[s]
    mask = ~np.isnan(Fc).any(axis=1) if n else np.zeros(len(stamps), dtype=bool)
    fint_meas = np.full((len(stamps), k), np.nan)
    fint_des = np.full((len(stamps), k), np.nan)
    if grasp is not None:
        fint_meas[mask] = Fc[mask] @ (grasp.Omega @ grasp.U_oTc).T  # (4.8)
        for j, s in enumerate(stamps):
            if mask[j]:
                d = ref[s][2]
                fint_des[j] = d if d.size == k else 0.0
    else:
        mask = np.zeros(len(stamps), dtype=bool)

    series: dict[str, RobotSeries] = {}
    for r in robots:
        rs = RobotSeries(r)
        e = effort.get(r, [])
        if e:
            rs.effort_names = e[-1][2]
            kept = [x for x in e if len(x[1]) == len(rs.effort_names)]
            rs.effort_t = (np.array([x[0] for x in kept], dtype=np.int64) - t0) * 1e-9
            rs.effort = _matrix([x[1] for x in kept])
        c = ctrl.get(r, [])
        if c:
            rs.law = c[-1][1]
            rs.deadline_misses = c[-1][6]
            rs.rejected_inputs = c[-1][7]
            rs.signal_names = _last_named([(x[0], x[2], x[3]) for x in c])
            rs.theta_names = _last_named([(x[0], x[4], x[5]) for x in c])
            ns, nt = len(rs.signal_names), len(rs.theta_names)
            sig = [x for x in c if len(x[2]) == ns]
            th = [x for x in c if len(x[4]) == nt]
            if ns:
                rs.signal_t = (np.array([x[0] for x in sig], dtype=np.int64) - t0) * 1e-9
                rs.signals = _matrix([x[2] for x in sig])
            if nt:
                rs.theta_t = (np.array([x[0] for x in th], dtype=np.int64) - t0) * 1e-9
                rs.theta = _matrix([x[4] for x in th])
        series[r] = rs

    laws = {rs.law for rs in series.values() if rs.law}
    law = scenario.law if scenario is not None else (laws.pop() if len(laws) == 1 else '?')
    name = scenario.name if scenario is not None else bag.parent.name or bag.name
    sim_arr = np.array(sim, dtype=float).reshape(-1, 5)
    if progress:
        span = t[-1] if t.size else 0.0
        progress(
            f'read {bag}: {len(stamps)} paired object samples over {span:.2f} s in '
            f'{time.monotonic() - started:.1f} s'
        )
    return RunData(
        label=f'{name} / {law}',
        bag=bag,
        run_dir=run_dir,
        scenario=scenario,
        law=law,
        robots=robots,
        t0_ns=t0,
        t=t,
        p_des=p_des,
        p_act=p_act,
        R_des=R_des,
        R_act=R_act,
        fint_mask=mask,
        fint_meas=fint_meas,
        fint_des=fint_des,
        contact_wrench=Fc,
        grasp=grasp,
        sim_t=(sim_arr[:, 0] - t0) * 1e-9,
        grasp_error_max=sim_arr[:, 1],
        rtf=sim_arr[:, 2],
        sim_missed=int(sim_arr[-1, 3]) if len(sim_arr) else 0,
        sim_rejected=int(sim_arr[-1, 4]) if len(sim_arr) else 0,
        wheel_load_min=wheel_load_min,
        robot=series,
        counts=counts,
        stamps={'/object/reference': len(ref), '/object/state': len(state)},
        t_last_ns=stamps[-1] if stamps else 0,
    )


def _sim_real_time_factor(sim_t: np.ndarray, rtf: np.ndarray) -> float:
    """Sim time over wall time from the per-period RTF values of ``/sim/status`` [-].

    Each status reports the RTF of the sim-time interval since the previous one, so the run's
    RTF is ``Σ Δt_sim / Σ (Δt_sim / rtf)``.
    """
    ok = np.isfinite(rtf) & (rtf > 0)
    if ok.sum() < 2:
        return float(rtf[ok][0]) if ok.any() else float('nan')
    t, r = sim_t[ok], rtf[ok]
    dt = np.diff(t)
    good = dt > 0
    if not good.any():
        return float(np.mean(r))
    return float(dt[good].sum() / np.sum(dt[good] / r[1:][good]))


def unique_efforts(rs: RobotSeries) -> tuple[np.ndarray, np.ndarray]:
    """A robot's torque commands with one per stamp, the last received (as the run's monitor
    keeps them): ``(t (K,), tau (K, n))``."""
    d = dict(zip(rs.effort_t.tolist(), rs.effort, strict=True))
    return np.array(list(d), dtype=float), np.array(list(d.values())).reshape(len(d), -1)


def run_metrics(data: RunData, settle: float = 2.0) -> dict[str, Any]:
    """The metrics of a run: ``metrics.json`` (``mmr run``) and the table of ``mmr report``.

    Parameters
    ----------
    data : RunData
    settle : float
        Settling time [s]: samples with ``t < settle`` are left out.

    Returns
    -------
    dict
        Everything :func:`~mmr_bringup.metrics.tracking_metrics` returns, then
        ``internal_force_rms_n`` — RMS over the kept samples of the Euclidean norm of the force
        rows (3 per robot pair) of ``F_int^d − F_int`` [N] (NaN without a scenario);
        ``control_chatter_nm`` [N·m] (:func:`~mmr_bringup.metrics.control_chatter` of every
        robot's ``effort_command``, :func:`unique_efforts`);
        ``grasp_error_max_m`` — largest ``/sim/status.grasp_error_max`` [m] (NaN without one);
        ``wheel_load_min_n`` — per robot, the smallest normal force on a driven wheel [N], and
        ``wheel_unloaded`` — the robots for which it fell below :data:`WHEEL_UNLOADED_N`;
        ``deadline_misses`` — the controllers' last ``deadline_misses`` summed, plus the sim's
        missed commands [-], and the two parts (``deadline_misses_controllers`` per robot,
        ``missed_commands_sim``); ``real_time_factor`` [-] (:func:`_sim_real_time_factor`);
        ``duration_s`` [s] (last paired sample; 0 without one); ``messages`` (distinct stamps
        of the object reference and state, paired samples, first and last paired stamp [s]);
        ``scenario``, ``law``, ``robots``. A run shorter than ``settle`` (or without a paired
        sample) has NaN for every figure that needs the samples after it, never an error.

        A formation run (:class:`mmr_bringup.formation_report.FormationRun`) gives
        :func:`~mmr_bringup.formation_report.formation_run_metrics` (no settling time: the
        time to enter the region is one of its figures).
    """
    from mmr_bringup.formation_report import FormationRun, formation_run_metrics

    if isinstance(data, FormationRun):
        return formation_run_metrics(data)
    out: dict[str, Any] = tracking_metrics(
        data.t, data.p_des, data.p_act, data.R_des, data.R_act, settle=settle
    )
    keep = data.fint_mask & (data.t >= settle)
    if np.any(keep):
        err = (data.fint_des - data.fint_meas)[keep]
        forces = err.reshape(err.shape[0], -1, 6)[:, :, :3].reshape(err.shape[0], -1)
        out['internal_force_rms_n'] = float(np.sqrt(np.mean(np.sum(forces**2, axis=1))))
    else:
        out['internal_force_rms_n'] = float('nan')
    out['control_chatter_nm'] = control_chatter(
        {r: unique_efforts(rs) for r, rs in data.robot.items() if rs.effort.size}, settle=settle
    )
    out['grasp_error_max_m'] = (
        float(np.max(data.grasp_error_max)) if data.grasp_error_max.size else float('nan')
    )
    controllers = {r: int(rs.deadline_misses or 0) for r, rs in data.robot.items()}
    out['deadline_misses'] = int(sum(controllers.values())) + data.sim_missed
    out['deadline_misses_controllers'] = controllers
    out['missed_commands_sim'] = data.sim_missed
    out['rejected_inputs_controllers'] = {r: rs.rejected_inputs for r, rs in data.robot.items()}
    out['rejected_commands_sim'] = data.sim_rejected
    out['real_time_factor'] = _sim_real_time_factor(data.sim_t, data.rtf)
    out['wheel_load_min_n'] = data.wheel_load_min
    out['wheel_unloaded'] = sorted(
        r for r, f in data.wheel_load_min.items() if f < WHEEL_UNLOADED_N
    )
    out['duration_s'] = float(data.t[-1]) if data.t.size else 0.0
    out['messages'] = {
        'object_reference': data.stamps.get('/object/reference', 0),
        'object_state': data.stamps.get('/object/state', 0),
        'matched': int(data.t.size),
        'first_s': data.t0_ns * 1e-9 if data.t.size else None,
        'last_s': data.t_last_ns * 1e-9 if data.t.size else None,
    }
    out['scenario'] = data.scenario.name if data.scenario is not None else data.label
    out['law'] = data.law
    out['robots'] = len(data.robots)
    return out


def stderr_progress(stream: TextIO | None = None) -> Callable[[str], None]:
    """A progress callback writing ``report: <message>`` lines to ``stream`` (stderr)."""

    def show(message: str) -> None:
        out = stream if stream is not None else sys.stderr
        out.write(f'report: {message}\n')
        out.flush()

    return show


def group_names(names: Sequence[str]) -> list[tuple[str, list[int]]]:
    """Group ``<body>/<entry>`` names by body, in first-seen order.

    Returns
    -------
    list of (group, indices)
        Names without a slash go into the group ''.
    """
    groups: dict[str, list[int]] = {}
    for i, n in enumerate(names):
        body = n.split('/', 1)[0] if '/' in n else ''
        groups.setdefault(body, []).append(i)
    return list(groups.items())
