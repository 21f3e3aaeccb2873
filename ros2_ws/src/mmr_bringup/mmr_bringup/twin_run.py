# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""``mmr run ... --backend hw --twin``: the lab twin (:mod:`mmr_sim.twin`) as the run's hardware.

The twin is started first, on the run's ``world.yaml``, and writes ``twin_hw.yaml``: the lab's
hardware config with only its port names replaced by the twin's pseudo-terminals. The hw node
is then started on that file, unchanged. At the end the twin is stopped and its figures
(``twin.json``: real time held, grasp error, radio) go into the run's metrics.
"""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

#: The twin has this long to build its world and open its ports [s] (PyBullet and the URDFs
#: load in about 2 s here; a busy machine takes longer).
READY_TIMEOUT = 60.0
#: And this long to write its figures once asked to stop [s].
STOP_TIMEOUT = 20.0
#: The twin runs on at least this long after the run's graph was told to stop [s], so that its
#: record shows the team's safe state (the arms, the object, the platforms after a fault).
SAFE_STATE_S = 2.5


def twin_command(
    exe: Path,
    out: Path,
    control_period: float,
    lab_config: Path | None,
    options: list[str] | None = None,
) -> list[str]:
    """The twin's command line for the run folder ``out``: its world ``out/world.yaml``, the
    hw config it writes ``out/twin_hw.yaml``, its figures ``out/twin.json``."""
    return [
        str(exe),
        '--world',
        str(out / 'world.yaml'),
        '--control-period',
        repr(control_period),
        '--hw-config-out',
        str(out / 'twin_hw.yaml'),
        '--summary',
        str(out / 'twin.json'),
        *(['--lab-config', str(lab_config)] if lab_config else []),
        *(options or []),
    ]


class TwinError(RuntimeError):
    """The twin did not start, or died."""


class TwinProcess:
    """The twin of one run: ``out/twin_hw.yaml`` once ready, ``out/twin.json`` at the end.

    Parameters
    ----------
    exe : Path
        The ``twin`` executable (``mmr_sim``).
    out : Path
        The run folder (``world.yaml`` inside).
    control_period : float
        Of the run [s].
    lab_config : Path, optional
        The lab's hardware config (default: the twin's, ``mmr_hw/config/hw_lab.yaml``).
    env : dict
        The run's environment.
    options : list of str
        More twin arguments (radio latency, loss).
    """

    def __init__(
        self,
        exe: Path,
        out: Path,
        control_period: float,
        lab_config: Path | None,
        env: dict,
        options: list[str] | None = None,
    ) -> None:
        self.hw_config = out / 'twin_hw.yaml'
        self.summary_file = out / 'twin.json'
        self.log = out / 'logs' / 'twin.log'
        self.log.parent.mkdir(parents=True, exist_ok=True)
        cmd = twin_command(exe, out, control_period, lab_config, options)
        with open(self.log, 'wb') as fh:
            self.proc = subprocess.Popen(
                cmd,
                env=env,
                stdout=fh,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                start_new_session=True,
            )

    def wait_ready(self, timeout: float = READY_TIMEOUT) -> None:
        """Until ``twin_hw.yaml`` exists; :class:`TwinError` if the twin exits or is late."""
        end = time.monotonic() + timeout
        while not self.hw_config.exists():
            code = self.proc.poll()
            if code is not None:
                raise TwinError(f'the twin exited with code {code}: {self.tail()}')
            if time.monotonic() > end:
                self.stop()
                raise TwinError(f'the twin did not open its ports within {timeout:g} s')
            time.sleep(0.05)

    def exited(self) -> int | None:
        return self.proc.poll()

    def tail(self, lines: int = 5) -> str:
        try:
            text = self.log.read_text(encoding='utf-8', errors='replace').strip().splitlines()
        except OSError:
            return '(no log)'
        return ' | '.join(text[-lines:]) or '(no output)'

    def stop(self, not_before: float | None = None) -> dict | None:
        """SIGINT (not before ``not_before``, a ``time.monotonic()``), wait for its figures
        (kill after :data:`STOP_TIMEOUT`); ``twin.json`` or None when it wrote none."""
        while not_before is not None and self.proc.poll() is None:
            left = not_before - time.monotonic()
            if left <= 0:
                break
            time.sleep(min(left, 0.1))
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        try:
            return json.loads(self.summary_file.read_text(encoding='utf-8'))
        except (OSError, ValueError):
            return None


def twin_failure(summary: dict | None, proc: TwinProcess) -> str | None:
    """Why a run over the twin is not a run of the lab, or None: the twin wrote no figures,
    ended with an error, or fell behind the wall clock by more than its limit (its physics then
    ran slower than the hw node's clock: the motion it gave is not the robots')."""
    if summary is None:
        return f'the twin wrote no figures ({proc.summary_file}): {proc.tail()}'
    if summary.get('exit') != 'ok':
        return f'the twin ended with an error: {proc.tail()}'
    if not summary.get('real_time_held'):
        return (
            f'the twin fell behind the wall clock by {summary["lag_max_s"] * 1000:.0f} ms '
            f'(limit {summary["lag_limit_s"] * 1000:g} ms, {summary["late_steps"]} late physics '
            'steps): its physics was not the lab\'s; a lower --twin-physics-rate, or a '
            'machine with more cores'
        )
    return None


def summary_lines(summary: dict | None) -> str:
    """The twin's figures for the end of ``mmr run``."""
    if summary is None:
        return '  twin: no figures'
    out = [
        f'  twin physics            {1.0 / summary["physics_dt"]:g} Hz, '
        f'{summary["physics_steps"]} steps, lag max {summary["lag_max_s"] * 1000:.1f} ms '
        f'(limit {summary["lag_limit_s"] * 1000:g})',
        f'  twin grasp error max    {summary["grasp_error_max_m"] * 1000:.3f} mm',
    ]
    truth = summary.get('truth')
    if truth:
        out.append(
            f'  twin truth position     RMS {truth["position_rms_m"] * 1000:.2f} mm, max '
            f'{truth["position_max_m"] * 1000:.2f} mm; orientation RMS '
            f'{truth["orientation_rms_rad"]:.4f} rad; estimate gap max '
            f'{truth.get("estimate_gap_max_m", float("nan")) * 1000:.2f} mm'
        )
    radio = summary.get('radio')
    if radio:
        out.append(
            f'  twin radio              {radio["utilisation"] * 100:.1f} % of '
            f'{radio["throughput_bps"] / 1000:g} kb/s, {radio["frames"]} frames, '
            f'{radio["lost"]} lost, {radio.get("corrupted", 0)} corrupted, delay p50/p99 '
            f'{radio["delay_p50_s"] * 1000:.1f}/{radio["delay_p99_s"] * 1000:.1f} ms'
        )
        if 'command_age_p50_s' in radio:
            out.append(
                f'  twin wheel commands     {radio["commands"]}, age at the boards p50/p99 '
                f'{radio["command_age_p50_s"] * 1000:.1f}/'
                f'{radio["command_age_p99_s"] * 1000:.1f} ms'
            )
    return '\n'.join(out)


def truth_errors(bag: Path, record_file: Path, settle: float = 2.0) -> dict | None:
    """The object's errors in the twin's physics (its truth, not the hw node's estimate):
    position RMS and max [m] and orientation RMS [rad] against ``/object/reference`` at the
    reference's stamps (wall time on the hardware, as the twin's record), over the samples where
    the twin was recording from ``settle`` [s] after the first reference on (the start
    transient left out, as in the run's own metrics: :func:`mmr_bringup.metrics.tracking_metrics`);
    and the largest gap, over the whole run, between the hw node's ``/object/state`` (robot 1's
    forward kinematics on its odometry) and that truth [m]. None without data."""
    import numpy as np
    from rosbags.highlevel import AnyReader

    try:
        rec = json.loads(Path(record_file).read_text(encoding='utf-8'))
    except (OSError, ValueError):
        return None
    wall = np.asarray(rec.get('wall') or [])
    pos = np.asarray(rec.get('object_position') or [])
    quat = np.asarray(rec.get('object_orientation') or [])
    if len(wall) < 2 or len(pos) != len(wall):
        return None
    series: dict[str, list] = {'/object/reference': [], '/object/state': []}
    with AnyReader([Path(bag)]) as reader:
        conns = [c for c in reader.connections if c.topic in series]
        for conn, _, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            p, q = m.pose.position, m.pose.orientation
            t = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
            series[conn.topic].append((t, p.x, p.y, p.z, q.x, q.y, q.z, q.w))
    return truth_against(
        wall,
        pos,
        quat,
        np.array(series['/object/reference']),
        np.array(series['/object/state']),
        settle,
    )


def truth_against(wall, pos, quat, ref, est, settle: float = 2.0) -> dict | None:
    """The figures of :func:`truth_errors` from arrays: the twin's record (``wall`` (K,) [s],
    ``pos`` (K, 3) [m], ``quat`` (K, 4) x, y, z, w), the references and the estimates as rows
    ``(stamp, x, y, z, qx, qy, qz, qw)``. The record (about 90 Hz) is interpolated linearly to
    each stamp, the orientation as the normalised blend of the two quaternions about it (the
    nearest sample instead was off by up to half a record period of motion: 1 mm at 0.2 m/s).
    None without data."""
    import numpy as np

    wall, pos, quat = np.asarray(wall, float), np.asarray(pos, float), np.asarray(quat, float)
    ref, est = np.asarray(ref, float).reshape(-1, 8), np.asarray(est, float).reshape(-1, 8)
    if len(wall) < 2 or len(pos) != len(wall) or len(quat) != len(wall) or not len(ref):
        return None

    def at(t):
        """The record's object position and orientation at the stamps ``t`` (within its span)."""
        k = np.clip(np.searchsorted(wall, t), 1, len(wall) - 1)
        w = ((t - wall[k - 1]) / np.maximum(wall[k] - wall[k - 1], 1e-9))[:, None]
        p = (1.0 - w) * pos[k - 1] + w * pos[k]
        q0, q1 = quat[k - 1], quat[k]
        q1 = np.where(np.sum(q0 * q1, axis=1, keepdims=True) < 0.0, -q1, q1)  # the short way
        q = (1.0 - w) * q0 + w * q1
        return p, q / np.linalg.norm(q, axis=1, keepdims=True)

    ref = ref[(ref[:, 0] >= max(wall[0], ref[:, 0].min() + settle)) & (ref[:, 0] <= wall[-1])]
    if not len(ref):
        return None
    p, q = at(ref[:, 0])
    e = np.linalg.norm(p - ref[:, 1:4], axis=1)
    dots = np.abs(np.sum(q * ref[:, 4:8], axis=1)).clip(0.0, 1.0)
    ang = 2.0 * np.arccos(dots)
    out = {
        'position_rms_m': float(np.sqrt(np.mean(e**2))),
        'position_max_m': float(np.max(e)),
        'orientation_rms_rad': float(np.sqrt(np.mean(ang**2))),
        'samples': len(ref),
        'settle_s': settle,
    }
    est = est[(est[:, 0] >= wall[0]) & (est[:, 0] <= wall[-1])]
    if len(est):
        gap = np.linalg.norm(at(est[:, 0])[0] - est[:, 1:4], axis=1)
        out['estimate_gap_max_m'] = float(np.max(gap))
    return out
