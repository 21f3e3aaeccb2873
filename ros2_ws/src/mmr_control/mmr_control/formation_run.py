# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Run a Ch. 3 formation scenario in the simulation and print its metrics.

``python -m mmr_control.formation_run CONFIG --out DIR [--kill mmr2@12.0]``

Starts the graph as separate processes — ``sim`` (lockstep, a world of the followers without
object), ``leader`` (namespace ``/leader``) and one ``follower`` per robot (namespace
``/<name>``) — records ``/leader/odom`` and every ``/<name>/odom`` by stamp, stops the graph
(SIGINT, then SIGTERM, then SIGKILL) after ``duration`` s of sim time or on Ctrl-C, and writes
``DIR/metrics.json``, ``DIR/trajectory.npz``, the node logs ``DIR/logs/*.log`` and, with
matplotlib, ``DIR/trajectories.png`` and ``DIR/formation.png`` (Figs. 3.5–3.8).

Metrics (:func:`formation_metrics`, pure): per follower the time to enter its region (the
first time it is inside the ranges of its current phase), the fraction of the remaining time
inside; over all followers the minimum distance between robot reference points (platform
frames), the minimum footprint clearance between robots (the virtual leader included, as a
box of the same robot), the minimum footprint clearance to the corridor walls (virtual
segments), and per follower the fraction of its path through the corridor (its x in the
corridor's x range, weighted by |dx|) during which it was inside its current ranges, and whether
it was inside them (and in which phase) when its platform frame reached the corridor.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from mmr_control.formation import (
    footprint,
    formation_state,
    polygon_distance,
    polygon_segment_distance,
)
from mmr_control.formation_config import FormationConfigError, FormationScenario
from mmr_ros.node_main import PARENT_ENV

_STOP_GRACE = 5.0


def formation_metrics(sc: FormationScenario, t, P_l, P_f: dict) -> dict:
    """Metrics of one run (module docstring).

    Parameters
    ----------
    sc : FormationScenario
    t : (n,) array
        Sim time [s] of the samples.
    P_l : (n, 3) array
        Leader poses [m, m, rad].
    P_f : dict name -> (n, 3) array
        Follower poses; NaN rows for samples after a follower stopped.
    """
    t = np.asarray(t, dtype=float)
    P_l = np.asarray(P_l, dtype=float)
    out: dict = {'duration_s': float(t[-1]) if len(t) else 0.0, 'samples': int(len(t))}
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
            lk, pk, _ = formation_state(P_l[k], P[k], d)
            l[k], psi[k] = lk, float(r.wrap_psi(pk))
            inside[k] = bool(r.contains(lk, pk))
        entered = np.flatnonzero(inside)
        m = {'l': l, 'psi': psi, 'inside': inside}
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
            dx = np.abs(np.diff(x, prepend=x[0]))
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
        per[f.name] = m
    # Distances: reference points, footprints (robots and virtual leader), walls.
    names = [f.name for f in sc.followers]
    d_ref, d_fp, d_wall = math.inf, math.inf, math.inf
    walls = sc.walls()
    for k in range(len(t)):
        polys = {'leader': footprint(P_l[k])}
        pts = {'leader': P_l[k, :2]}
        for n in names:
            P = np.asarray(P_f[n][k], dtype=float)
            if np.all(np.isfinite(P)):
                polys[n] = footprint(P)
                pts[n] = P[:2]
        keys = list(polys)
        for i, a in enumerate(keys):
            for b in keys[i + 1 :]:
                if a == 'leader' and b not in names:
                    continue
                d_ref = min(d_ref, float(np.linalg.norm(pts[a] - pts[b])))
                d_fp = min(d_fp, polygon_distance(polys[a], polys[b]))
            if a != 'leader':
                for wa, wb in walls:
                    d_wall = min(d_wall, polygon_segment_distance(polys[a], wa, wb))
    out['min_robot_distance_m'] = d_ref
    out['min_robot_clearance_m'] = d_fp
    out['min_wall_clearance_m'] = d_wall if walls else None
    out['followers'] = {
        n: {k: v for k, v in m.items() if k not in ('l', 'psi', 'inside')} for n, m in per.items()
    }
    out['_series'] = per
    return out


# --------------------------------------------------------------------------- the graph
def _exe(package: str, name: str) -> str:
    from ament_index_python.packages import get_package_prefix

    path = Path(get_package_prefix(package)) / 'lib' / package / name
    if not path.is_file():
        raise FileNotFoundError(f'{package} has no executable {name!r} (run scripts/setup.sh)')
    return str(path)


def _ros_args(params: dict, ns: str | None = None) -> list[str]:
    args = ['--ros-args']
    if ns:
        args += ['-r', f'__ns:={ns}']
    for k, v in params.items():
        lit = json.dumps(v) if not isinstance(v, str) else v
        if isinstance(v, bool):
            lit = 'true' if v else 'false'
        args += ['-p', f'{k}:={lit}']
    return args


class Graph:
    """The child processes of one run (each in its own session: Ctrl-C is forwarded)."""

    def __init__(self, sc: FormationScenario, config: Path, out: Path, command_timeout: float):
        logs = out / 'logs'
        logs.mkdir(parents=True, exist_ok=True)
        world = out / 'world.yaml'
        world.write_text(yaml.safe_dump(sc.world()))
        common = {'use_sim_time': True}
        specs = [
            (
                'sim',
                _exe('mmr_sim', 'sim'),
                {
                    'world_file': str(world),
                    'robots': len(sc.followers),
                    'params': sc.params,
                    'mode': 'lockstep',
                    'control_period': sc.control_period,
                    'command_timeout': command_timeout,
                    'startup_timeout': 30.0,
                },
                None,
            ),
            (
                'leader',
                _exe('mmr_control', 'leader'),
                {**common, 'config_file': str(config)},
                '/leader',
            ),
        ]
        for f in sc.followers:
            specs.append(
                (
                    f.name,
                    _exe('mmr_control', 'follower'),
                    {**common, 'config_file': str(config), 'robot': f.name},
                    f'/{f.name}',
                )
            )
        self.procs: dict[str, subprocess.Popen] = {}
        try:
            for name, exe, params, ns in specs:
                with open(logs / f'{name}.log', 'wb') as fh:
                    self.procs[name] = subprocess.Popen(
                        [exe, *_ros_args(params, ns)],
                        env=dict(os.environ, **{PARENT_ENV: str(os.getpid())}),
                        stdout=fh,
                        stderr=subprocess.STDOUT,
                        stdin=subprocess.DEVNULL,
                        start_new_session=True,
                    )
        except BaseException:
            self.stop()
            raise

    def kill(self, name: str) -> None:
        """SIGKILL one node (a robot lost mid-run)."""
        p = self.procs[name]
        if p.poll() is None:
            p.kill()
            p.wait()

    def stop(self) -> dict[str, int]:
        """SIGINT every node, then SIGTERM, then SIGKILL; each exit code."""
        for sig in (signal.SIGINT, signal.SIGTERM):
            for p in self.procs.values():
                if p.poll() is None:
                    try:
                        p.send_signal(sig)
                    except ProcessLookupError:
                        pass
            deadline = time.monotonic() + _STOP_GRACE
            while time.monotonic() < deadline and any(
                p.poll() is None for p in self.procs.values()
            ):
                time.sleep(0.05)
        for p in self.procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
        return {n: p.returncode for n, p in self.procs.items()}


def record(
    sc: FormationScenario, graph: Graph, kill: tuple[str, float] | None, wall_timeout: float
) -> tuple[np.ndarray, np.ndarray, dict, bool]:
    """Record the odometries until ``duration`` of sim time (or Ctrl-C / a wall timeout)."""
    import rclpy
    import rclpy.signals
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor

    from mmr_ros import qos
    from mmr_ros.conversions import stamp_ns, yaw_of_quaternion

    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node('formation_recorder')
    period_ns = int(round(sc.control_period * 1e9))
    data: dict[str, dict[int, tuple]] = {n: {} for n in ['leader', *sc.follower_names]}

    def cb(name):
        def f(m: Odometry):
            p = m.pose.pose
            data[name][stamp_ns(m.header) // period_ns] = (
                p.position.x,
                p.position.y,
                yaw_of_quaternion(p.orientation),
            )

        return f

    node.create_subscription(Odometry, '/leader/odom', cb('leader'), qos.STATE)
    for n in sc.follower_names:
        node.create_subscription(Odometry, f'/{n}/odom', cb(n), qos.STATE)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    stop = {'flag': False}
    previous = signal.getsignal(signal.SIGINT)
    signal.signal(signal.SIGINT, lambda *_: stop.update(flag=True))
    signal.signal(signal.SIGTERM, lambda *_: stop.update(flag=True))
    k_end = int(round(sc.duration / sc.control_period))
    t0 = time.monotonic()
    killed = False
    complete = False
    try:
        while not stop['flag'] and time.monotonic() - t0 < wall_timeout:
            ex.spin_once(timeout_sec=0.05)
            k_now = max(data['leader'], default=-1)
            if kill and not killed and k_now * sc.control_period >= kill[1]:
                graph.kill(kill[0])
                killed = True
            if k_now >= k_end:
                complete = True
                break
            if any(
                p.poll() is not None
                for n, p in graph.procs.items()
                if not (killed and n == kill[0])
            ):
                break
    finally:
        signal.signal(signal.SIGINT, previous)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    # Samples at the steps the leader and every live follower were seen.
    steps = sorted(data['leader'])
    t = np.array(steps, dtype=float) * sc.control_period
    P_l = np.array([data['leader'][k] for k in steps]).reshape(-1, 3)
    P_f = {}
    for n in sc.follower_names:
        P_f[n] = np.array([data[n].get(k, (np.nan,) * 3) for k in steps]).reshape(-1, 3)
    if kill and killed:
        # After the kill the sim still publishes the dead robot; mark it gone.
        k_kill = kill[1]
        P_f[kill[0]][t > k_kill] = np.nan
    return t, P_l, P_f, complete


def figures(sc: FormationScenario, t, P_l, P_f, metrics: dict, out: Path) -> list[str]:
    """Figs. 3.5–3.8: trajectories, and distance/bearing vs time with the ranges."""
    try:
        import matplotlib

        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
    except ImportError:
        return []
    colors = ['tab:red', 'tab:green', 'tab:purple', 'tab:orange']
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
    fig.savefig(out / 'trajectories.png', dpi=120)
    plt.close(fig)
    n_f = len(sc.followers)
    fig, axes = plt.subplots(2, n_f, figsize=(5 * n_f, 6), squeeze=False)
    for j, f in enumerate(sc.followers):
        s = metrics['_series'][f.name]
        lo = np.array(
            [
                [
                    f.schedule.at(x).l_min,
                    f.schedule.at(x).l_max,
                    f.schedule.at(x).psi_min,
                    f.schedule.at(x).psi_max,
                ]
                for x in P_l[:, 0]
            ]
        )
        axes[0, j].plot(t, s['l'], color=colors[j])
        axes[0, j].fill_between(t, lo[:, 0], lo[:, 1], color='gray', alpha=0.3)
        axes[0, j].set_ylabel('l_lf [m]')
        axes[0, j].set_title(f'{f.name}: distance and bearing (cf. Figs. 3.6, 3.8)')
        axes[1, j].plot(t, s['psi'], color=colors[j])
        axes[1, j].fill_between(t, lo[:, 2], lo[:, 3], color='gray', alpha=0.3)
        axes[1, j].set_ylabel('psi_lf [rad]')
        axes[1, j].set_xlabel('t [s]')
    fig.tight_layout()
    fig.savefig(out / 'formation.png', dpi=120)
    plt.close(fig)
    return ['trajectories.png', 'formation.png']


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='formation_run', description=__doc__.splitlines()[0])
    ap.add_argument('config', help='formation scenario YAML (config/formation_*.yaml)')
    ap.add_argument('--out', required=True, help='output directory')
    ap.add_argument('--kill', default='', help='NAME@T: kill follower NAME at sim time T [s]')
    ap.add_argument('--duration', type=float, default=None, help='override duration [s]')
    ap.add_argument(
        '--command-timeout',
        type=float,
        default=0.5,
        help='sim lockstep wait for a command [wall s]',
    )
    ap.add_argument('--wall-timeout', type=float, default=600.0, help='[wall s]')
    ap.add_argument('--no-figures', action='store_true')
    args = ap.parse_args(argv)
    config = Path(args.config).resolve()
    try:
        sc = FormationScenario.load(config)
    except FormationConfigError as e:
        print(f'formation_run: {e}', file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.duration is not None:
        import dataclasses

        sc = dataclasses.replace(sc, duration=float(args.duration))
    kill = None
    if args.kill:
        name, _, at = args.kill.partition('@')
        if name not in sc.follower_names or not at:
            print(
                f'formation_run: --kill {args.kill!r}: expected NAME@T with NAME a follower',
                file=sys.stderr,
            )
            return 2
        kill = (name, float(at))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(101, 200)))
    os.environ['PYTHONUNBUFFERED'] = '1'
    graph = Graph(sc, config, out, args.command_timeout)
    try:
        t, P_l, P_f, complete = record(sc, graph, kill, args.wall_timeout)
    finally:
        codes = graph.stop()
    if len(t) == 0:
        print('formation_run: no leader state recorded (see the logs)', file=sys.stderr)
        return 1
    m = formation_metrics(sc, t, P_l, P_f)
    m['complete'] = complete
    m['exit_codes'] = codes
    m['killed'] = kill[0] if kill else None
    np.savez(out / 'trajectory.npz', t=t, leader=P_l, **{n: P_f[n] for n in P_f})
    if not args.no_figures:
        m['figures'] = figures(sc, t, P_l, P_f, m, out)
    m.pop('_series')
    (out / 'metrics.json').write_text(json.dumps(m, indent=2))
    print(f'{sc.name}: {m["duration_s"]:.2f} s of sim time, complete {complete}')
    for n, fm in m['followers'].items():
        print(
            f'  {n}: enters at {fm["time_to_enter_s"]} s, inside '
            f'{100 * fm["fraction_inside_after_entry"]:.1f} % after'
            + (
                f', corridor {100 * fm["corridor_fraction_inside"]:.1f} % inside'
                if fm.get('corridor_fraction_inside') is not None
                else ''
            )
        )
    print(
        f'  min distance robots {m["min_robot_distance_m"]:.3f} m (reference points), '
        f'footprint clearance {m["min_robot_clearance_m"]:.3f} m, walls '
        f'{m["min_wall_clearance_m"]}'
    )
    return 0 if complete else 1


if __name__ == '__main__':
    sys.exit(main())
