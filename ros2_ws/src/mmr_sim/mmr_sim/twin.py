# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The lab behind its wire protocols: a PyBullet world of Mob_ETS robots driven by emulated
devices, in wall-clock real time (docs/hw.md §Twin).

What the hw node talks to is the lab's: a host XBee radio (API mode 2) with one ATmega32 base
board per robot behind it, and one Dynamixel protocol-1.0 bus of MX-64T servos per robot, each
on a pseudo-terminal, with the addresses, ids, directions and offsets of the lab's hardware
config (``mmr_hw/config/hw_lab.yaml`` or another). The devices are the emulators of
:mod:`mmr_hw.emulators` with their own plant switched off; here the physics moves them:

- **Base boards**: each board's PI speed loop (thesis Ch. 3.5) runs every physics step on the
  encoder of its simulated wheel; its duty cycle drives the wheel's motor, ``τ = τ_s (u − q̇/ω_0)``
  with ``u = duty · supply / 12 V`` (:meth:`mmr_description.actuators.Actuator.drive`), then the
  sim's motor model (viscous and Coulomb friction, the rotor's inertia). Encoder counts are the
  wheel's angle × gear ratio × counts per motor turn.
- **Servos**: Goal Torque in torque mode (the MX-64's current loop taken as ideal), the position
  hold of Goal Position otherwise, nothing with the torque off or after an alarm shutdown; the
  arm joint's angle, rate and torque read back into the control table.
- **The radio**: :class:`mmr_hw.emulators.radio_link.RadioLink` (one shared channel of
  35 kb/s, a latency, a loss rate). The Dynamixel bus's own time (bytes at 1 Mbps, under
  0.3 ms for a bulk read of four servos) is not modelled.

The physics is **held** (not stepped) until every robot's arm is in torque mode with a non-zero
Goal Torque from the host: the lab's team rests until its controllers take over, as the sim
backend holds until every robot has commanded. From then on it steps at ``physics_dt`` in wall
time; a loop that falls behind catches up (at most :data:`CATCH_UP` steps between two services of
the ports) and reports its lag: a twin more than :data:`LAG_LIMIT` behind the wall clock is no
longer the lab, and its summary says so (``real_time_held``: false).
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import select
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from mmr_hw import mx64
from mmr_hw.emulators.base_board import COUNTS_PER_MOTOR_REV, BaseRadio
from mmr_hw.emulators.mx64_bus import MX64Bus
from mmr_hw.emulators.pty_device import Pty
from mmr_hw.emulators.radio_link import RadioLink
from mmr_hw.hw_config import HwConfig, load_config_file, resolve
from mmr_sim.config import WorldConfig, rt_priority_error
from mmr_sim.world import SimWorld

#: The supply at which the wheel motor's stall torque and no-load speed hold [V].
NOMINAL_SUPPLY = 12.0
#: The twin's default physics rate [Hz]. The sim steps at 1 kHz; the twin must keep the wall
#: clock beside the whole graph, and on a 2-core machine 1 kHz fell behind by seconds (its step
#: costs 0.5 ms alone, 1.1 ms with both cores busy) where 500 Hz held it (lag under 20 ms). The
#: grasp constraints stretch more at 2 ms: 0.1-0.4 mm max against 0.005 mm at 1 kHz (measured on
#: ch4_exp_lab); ``--physics-rate 1000`` where the machine keeps up.
PHYSICS_RATE = 500.0
#: Physics steps at most between two services of the ports when the loop is behind [-].
CATCH_UP = 5
#: Behind the wall clock by more than this, the twin no longer stands for the lab [s]: its
#: robots froze that long and then caught up (at most CATCH_UP steps a service). Measured on
#: this 2-core machine at 500 Hz beside the graph: 2-17 ms in most runs, 60 ms once in 30 s.
LAG_LIMIT = 0.1
#: The twin's real-time priority (SCHED_RR, 1..99; ``--rt-priority``, 0 for none) where this user
#: may set it, else its nice [-]. With a nice alone the twin fell 0.19-0.68 s behind the wall
#: clock on this 2-core machine (its graph's shutdown; a parallel test). With SCHED_RR it
#: preempts every normal process of the machine: one twin per machine and nothing else timed
#: beside it (in CI a hw node of a parallel test missed its guardian's 0.5 s heartbeat, probably
#: for that; not reproduced).
RT_PRIORITY = 10
NICE = -10
#: Period of the twin's own record (object, grasp error, lag) [s].
RECORD_PERIOD = 0.01


@dataclass(frozen=True)
class Fault:
    """A fault the twin injects ``at`` [s] after the release (``mmr twin --fault``).

    Kinds (``spec`` forms):

    - ``radio_silent@T:D``: the host radio out of range for ``D`` s (nothing crosses the air);
    - ``servo_overload@T:ROBOT:ID``: that MX-64T's overload alarm (its torque off, latched);
    - ``supply@T:MV``: every board's supply at ``MV`` mV (under 10500: undervoltage);
    - ``corrupt@T:N``: the next ``N`` board frames with a bad XBee checksum.
    """

    kind: str
    at: float
    args: tuple[str, ...] = ()

    KINDS = {'radio_silent': 1, 'servo_overload': 2, 'supply': 1, 'corrupt': 1}

    @classmethod
    def parse(cls, spec: str) -> Fault:
        kind, sep, rest = spec.partition('@')
        parts = rest.split(':')
        if not sep or kind not in cls.KINDS or len(parts) != 1 + cls.KINDS[kind]:
            forms = ', '.join(f'{k}@T' + ':X' * n for k, n in cls.KINDS.items())
            raise ValueError(f'--fault {spec!r}: expected one of {forms}')
        try:
            at = float(parts[0])
            value = {
                'radio_silent': lambda: float(parts[1]),
                'supply': lambda: int(parts[1]),
                'corrupt': lambda: int(parts[1]),
                'servo_overload': lambda: int(parts[2]),
            }[kind]()
        except ValueError:
            raise ValueError(f'--fault {spec!r}: a number is not a number') from None
        if not (math.isfinite(at) and at >= 0.0):
            raise ValueError(f'--fault {spec!r}: the time after the release must be >= 0 s')
        lo, hi = {
            'radio_silent': (1e-3, 3600.0),
            'supply': (0, 65535),
            'corrupt': (1, 100000),
            'servo_overload': (0, 253),
        }[kind]
        if not lo <= value <= hi:
            raise ValueError(f'--fault {spec!r}: {value} is outside {lo}..{hi}')
        return cls(kind, at, tuple(parts[1:]))


@dataclass
class TwinRecord:
    """What the twin saw, every :data:`RECORD_PERIOD` of wall time once released."""

    wall: list[float] = field(default_factory=list)  #: time.time() [s]
    object_position: list[list[float]] = field(default_factory=list)  #: [m]
    object_orientation: list[list[float]] = field(default_factory=list)  #: quaternion xyzw
    grasp_error: list[float] = field(default_factory=list)  #: [m]
    lag: list[float] = field(default_factory=list)  #: behind the wall clock [s]
    #: per robot: the platform's speed |v| [m/s] and the largest arm joint rate [rad/s]
    platform_speed: list[list[float]] = field(default_factory=list)
    arm_rate: list[list[float]] = field(default_factory=list)
    faults: list[tuple[float, str]] = field(default_factory=list)  #: (wall, what) injected
    #: per robot and wheel (right, left): the board's speed setpoint [rad/s], its duty [-] and
    #: the wheel's rate [rad/s]
    wheels: list[list[list[float]]] = field(default_factory=list)
    #: per robot: the platform's pose x [m], y [m], yaw [rad] (the hw node's odometry is its
    #: estimate)
    base_pose: list[list[list[float]]] = field(default_factory=list)
    #: per robot: how many of its servos have their torque on (Torque Enable, no alarm) [-]
    torque_on: list[list[int]] = field(default_factory=list)


class Twin:
    """The devices of the lab on the physics of ``world`` (no I/O: :class:`TwinRunner` serves
    the ports).

    Parameters
    ----------
    world : WorldConfig
        The run's world (``world.yaml``: robots placed and grasping).
    hw : HwConfig
        The lab's hardware config resolved for the world's robots (addresses, ids, directions).
    link : RadioLink, optional
        The air of the base radio (None: every frame at once).
    """

    def __init__(self, world: WorldConfig, hw: HwConfig, link: RadioLink | None = None) -> None:
        self.world = SimWorld(world)
        try:
            self._setup(hw, link)
        except BaseException:
            self.world.close()
            raise

    def _setup(self, hw: HwConfig, link: RadioLink | None) -> None:
        w = self.world
        names = w.robot_names
        by_name = {r.name: r for r in hw.robots}
        missing = [n for n in names if n not in by_name]
        if missing:
            raise ValueError(f'the hardware config has no robot {missing} of the world {names}')
        self.hw = [by_name[n] for n in names]
        joints = w.joint_names
        if tuple(self.hw[0]['joint_names']) != tuple(joints):
            raise ValueError(f'hardware joint_names {self.hw[0]["joint_names"]} != {joints}')
        acts = w.desc.actuators
        if not all(j in acts for j in joints[:2]):
            raise ValueError(
                f'parameter set {w.config.params!r} has no wheel actuators: the twin drives the '
                'wheels through their motors (mmr_description actuators:)'
            )
        self._wheel_act = [acts[j] for j in joints[:2]]
        for r in self.hw:
            if r['encoder_counts_per_rev'] != COUNTS_PER_MOTOR_REV:
                raise ValueError(
                    f'{r.name}.encoder_counts_per_rev: {r["encoder_counts_per_rev"]}, but the '
                    f'base board counts {COUNTS_PER_MOTOR_REV} per motor turn (E4P-100, x4)'
                )
        addresses = [int(r['base_address'], 16) for r in self.hw]
        if len(set(addresses)) != len(addresses):
            raise ValueError(f'two robots share a base_address: {[hex(a) for a in addresses]}')
        self.radio = BaseRadio(addresses, escaped=self.hw[0]['xbee_api_mode'] == 2, link=link)
        self.boards = [self.radio.boards[a] for a in addresses]
        for b in self.boards:
            b.own_plant = False
        s0 = w.state()
        self._q = [r.q.copy() for r in s0.robots]
        self._qd = [r.dq.copy() for r in s0.robots]
        self.buses: list[MX64Bus] = []
        for r, q in zip(self.hw, self._q, strict=True):
            d, off = np.array(r['servo_directions']), np.array(r['joint_offsets'])
            bus = MX64Bus(r['servo_ids'], q0=list(off + d * q[2:]))
            bus.own_plant = False
            self.buses.append(bus)
        self.released_at: float | None = None  # wall time the physics started [s]
        self.physics_steps = 0
        self._stale = [True] * len(names)
        #: Wall time each robot's arm was first commanded (torque mode, a torque) [s].
        self.commanded_at: list[float | None] = [None] * len(names)
        self._arm_cache: list[tuple[int, np.ndarray] | None] = [None] * len(names)
        for k, bus in enumerate(self.buses):
            bus.before_serve = lambda k=k: self._sense_servos(k)
        self._sense(np.zeros((len(names), len(joints))))

    # -- devices <-> physics --------------------------------------------------------------------
    def _sense(self, applied: np.ndarray) -> None:
        """The physics' joint state into the devices: the wheels' encoders now; the servos'
        control tables when the host next talks to their bus (:meth:`_sense_servos`)."""
        self._applied = applied
        for k, r in enumerate(self.hw):
            b, q, qd, per_rad = self.boards[k], self._q[k], self._qd[k], r['gear_ratio']
            sr, sl = r['wheel_directions']
            b.right.theta_m, b.right.omega_m = sr * per_rad * q[0], sr * per_rad * qd[0]
            b.left.theta_m, b.left.omega_m = sl * per_rad * q[1], sl * per_rad * qd[1]
            self._stale[k] = True

    def _sense_servos(self, k: int) -> None:
        if not self._stale[k]:
            return
        self._stale[k] = False
        r, q, qd, tau = self.hw[k], self._q[k], self._qd[k], self._applied[k]
        servos = self.buses[k].servos
        for n, (i, d, off) in enumerate(
            zip(r['servo_ids'], r['servo_directions'], r['joint_offsets'], strict=True)
        ):
            servos[i].follow(off + d * q[2 + n], d * qd[2 + n], d * tau[2 + n])

    def efforts(self) -> np.ndarray:
        """Each robot's joint torques [N·m] the devices give now (wheels, arm)."""
        out = np.zeros((len(self.hw), len(self.world.joint_names)))
        for k, r in enumerate(self.hw):
            b = self.boards[k]
            u = b.supply_mv / 1000.0 / NOMINAL_SUPPLY
            sr, sl = r['wheel_directions']
            out[k, 0] = self._wheel_act[0].drive(sr * b.right.duty * u, self._qd[k][0])
            out[k, 1] = self._wheel_act[1].drive(sl * b.left.duty * u, self._qd[k][1])
            out[k, 2:] = self._arm_torques(k)
        return out

    def _arm_torques(self, k: int) -> np.ndarray:
        """The servos' torques [N·m] on robot ``k``'s arm joints. In torque mode they change
        only with the control table (a write, a fault): cached until then."""
        bus = self.buses[k]
        cached = self._arm_cache[k]
        if cached is not None and cached[0] == bus.writes:
            return cached[1]
        self._sense_servos(k)  # the position hold reads the shaft
        r = self.hw[k]
        tau = np.array(
            [
                d * bus.servos[i].torque()
                for i, d in zip(r['servo_ids'], r['servo_directions'], strict=True)
            ]
        )
        in_torque_mode = all(s.table[70] for s in bus.servos.values())
        self._arm_cache[k] = (bus.writes, tau) if in_torque_mode else None
        return tau

    def _commanded(self) -> bool:
        """Every robot's arm in torque mode with some non-zero Goal Torque (the release)."""
        done = True
        for k, bus in enumerate(self.buses):
            if self.commanded_at[k] is not None:
                continue
            tables = [s.table for s in bus.servos.values()]
            if all(t[70] and t[24] for t in tables) and any(
                (t[71] | t[72] << 8) & 0x3FF for t in tables
            ):
                self.commanded_at[k] = time.time()
            else:
                done = False
        return done

    def step(self, now: float, held_dt: float | None = None) -> bytes:
        """One physics step at wall time ``now`` [s]; the boards' radio frames it produced.
        Until the release the physics is held and the boards advance ``held_dt`` [s] (default
        one physics step): the held world may skip time, the moving one may not."""
        dt = self.world.config.physics_dt
        if self.released_at is None and self._commanded():
            self.released_at = time.time()
        if self.released_at is None:
            return self.radio.step_boards(dt if held_dt is None else held_dt, now)
        tau = self.efforts()
        for k, (q, qd) in enumerate(self.world.physics_step(tau)):
            self._q[k], self._qd[k] = q, qd
        self.physics_steps += 1
        applied = np.array([r.tau for r in self.world.robots])
        self._sense(applied)
        return self.radio.step_boards(dt, now)

    def close(self) -> None:
        self.world.close()


class TwinRunner:
    """The twin's devices on pseudo-terminals, stepped in wall-clock time."""

    def __init__(
        self, twin: Twin, link_dir: Path | None = None, faults: tuple[Fault, ...] = ()
    ) -> None:
        self.twin = twin
        names = twin.world.robot_names
        for f in faults:
            if f.kind == 'servo_overload' and (
                f.args[0] not in names
                or int(f.args[1]) not in twin.buses[names.index(f.args[0])].servos
            ):
                raise ValueError(f'fault {f.kind}: no servo {f.args[1]} on a robot {f.args[0]!r}')
        self._faults = sorted(faults, key=lambda f: f.at)
        self._restore: list[tuple[float, Fault]] = []
        self.radio_pty = Pty(str(link_dir / 'base') if link_dir else None)
        self.dxl_ptys = [Pty(str(link_dir / f'dxl_{n}') if link_dir else None) for n in names]
        self.record = TwinRecord()
        self.late_steps = 0  # physics steps taken more than LAG_LIMIT after their due time
        #: Wall time of the loop [s]: waiting in select, serving the ports, stepping, recording.
        self.cost = {'wait': 0.0, 'ports': 0.0, 'physics': 0.0, 'record': 0.0}
        self.lag_max = 0.0

    def hw_config(self, lab: dict) -> dict:
        """``lab`` (a hardware config file's mapping) with only the port names replaced."""
        out = copy.deepcopy(lab)
        out['base_port'] = self.radio_pty.port
        robots = out.setdefault('robots', {})
        for n, pty in zip(self.twin.world.robot_names, self.dxl_ptys, strict=True):
            robots.setdefault(n, {})['dynamixel_port'] = pty.port
            robots[n].pop('base_port', None)
        return out

    def run(self, stop) -> None:
        """Serve and step until ``stop()`` is true."""
        tw = self.twin
        dt = tw.world.config.physics_dt
        ports = [(self.radio_pty, tw.radio)] + list(zip(self.dxl_ptys, tw.buses, strict=True))
        fds = {p.master: (p, dev) for p, dev in ports}
        t0 = time.monotonic()
        n = 0  # steps taken
        next_record = 0.0
        cost = self.cost
        while not stop():
            due = t0 + (n + 1) * dt
            t_a = time.monotonic()
            timeout = max(0.0, due - t_a)
            ready, _, _ = select.select(list(fds), [], [], timeout)
            now = time.monotonic()
            cost['wait'] += now - t_a
            for fd in ready:
                pty, dev = fds[fd]
                data = pty.read()
                if data:
                    out = dev.on_bytes(data, now)
                    if out:
                        pty.write(out)
            t_b = time.monotonic()
            cost['ports'] += t_b - now
            steps = 0
            out = bytearray()
            if tw.released_at is None:
                # Held: nothing moves, so the clock may jump; the boards still count the time.
                behind = math.floor((time.monotonic() - t0) / dt) - n
                if behind > 0:
                    out += tw.step(now, behind * dt)
                    n += behind
            while steps < CATCH_UP and time.monotonic() >= t0 + (n + 1) * dt:
                late = time.monotonic() - (t0 + (n + 1) * dt)
                if late > LAG_LIMIT:
                    self.late_steps += 1
                out += tw.step(now)
                n += 1
                steps += 1
            t_c = time.monotonic()
            cost['physics'] += t_c - t_b
            if tw.released_at is not None and (self._faults or self._restore):
                self._inject(time.time() - tw.released_at)
            out += tw.radio.injected() + tw.radio.arrived(t_c)
            if out:
                self.radio_pty.write(bytes(out))
            t_d = time.monotonic()
            cost['ports'] += t_d - t_c
            lag = t_d - (t0 + n * dt)
            if tw.released_at is not None:
                self.lag_max = max(self.lag_max, lag)
                if now >= next_record:
                    next_record = now + RECORD_PERIOD
                    self._record(lag)
                    cost['record'] += time.monotonic() - t_d

    def _inject(self, t: float) -> None:
        """Apply the faults due at ``t`` [s] after the release, and end those that last."""
        tw, names = self.twin, self.twin.world.robot_names
        while self._faults and self._faults[0].at <= t:
            f = self._faults.pop(0)
            if f.kind == 'radio_silent':
                tw.radio.out_of_range(True)
                self._restore.append((f.at + float(f.args[0]), f))
                what = f'radio silent for {f.args[0]} s'
            elif f.kind == 'servo_overload':
                tw.buses[names.index(f.args[0])].set_error(int(f.args[1]), mx64.ERR_OVERLOAD)
                what = f'{f.args[0]} servo {f.args[1]} overload (its torque off)'
            elif f.kind == 'supply':
                tw.radio.set_supply(int(f.args[0]))
                what = f'board supply {f.args[0]} mV'
            else:
                tw.radio.corrupt_next(int(f.args[0]))
                what = f'{f.args[0]} corrupted board frames'
            self.record.faults.append((time.time(), what))
            print(f'mmr twin: fault at {t:.3f} s after the release: {what}', flush=True)
        for end, f in list(self._restore):
            if end <= t:
                self._restore.remove((end, f))
                tw.radio.out_of_range(False)
                self.record.faults.append((time.time(), 'radio back'))
                print(f'mmr twin: radio back at {t:.3f} s after the release', flush=True)

    def _record(self, lag: float) -> None:
        r = self.record
        r.wall.append(time.time())
        speeds, rates, poses = [], [], []
        c = self.twin.world.client
        for k, rob in enumerate(self.twin.world.robots):
            v = c.getBaseVelocity(rob.body)[0]
            T = self.twin.world._link_frame(rob.body, -1)  # the platform frame, not its CoM
            poses.append([float(T[0, 3]), float(T[1, 3]), float(math.atan2(T[1, 0], T[0, 0]))])
            speeds.append(float(math.hypot(v[0], v[1])))
            rates.append(float(np.max(np.abs(self.twin._qd[k][2:]))))
        r.platform_speed.append(speeds)
        r.base_pose.append(poses)
        r.arm_rate.append(rates)
        r.torque_on.append(
            [
                sum(
                    1
                    for sv in bus.servos.values()
                    if sv.table[24] and not sv.error & mx64.SHUTDOWN_ERRORS
                )
                for bus in self.twin.buses
            ]
        )
        r.wheels.append(
            [
                [w.speed_sp, w.duty, self.twin._qd[k][n]]
                for k, b in enumerate(self.twin.boards)
                for n, w in enumerate((b.right, b.left))
            ]
        )
        got = self.twin.world.object_and_grasp_error()
        if got is not None:
            op, oq, gerr = got
            r.object_position.append([float(v) for v in op])
            r.object_orientation.append([float(v) for v in oq])
            r.grasp_error.append(gerr)
        r.lag.append(float(lag))

    def summary(self) -> dict:
        """The twin's figures (``twin.json``)."""
        tw, rec = self.twin, self.record
        link = tw.radio.link
        out: dict = {
            'physics_steps': tw.physics_steps,
            'physics_dt': tw.world.config.physics_dt,
            'released_at': tw.released_at,
            'commanded_at': list(tw.commanded_at),
            'lag_limit_s': LAG_LIMIT,
            'lag_max_s': self.lag_max,
            'lag_p99_s': _pct(rec.lag, 99),
            'late_steps': self.late_steps,
            'real_time_held': self.lag_max <= LAG_LIMIT,
            'loop_wall_s': dict(self.cost),
            'grasp_error_max_m': max(rec.grasp_error, default=math.nan),
            'grasp_error_p99_m': _pct(rec.grasp_error, 99),
        }
        if link is not None:
            span = (rec.wall[-1] - rec.wall[0]) if len(rec.wall) > 1 else math.nan
            st = link.stats
            out['radio'] = {
                'throughput_bps': link.throughput,
                'latency_s': link.latency,
                'loss': link.loss,
                'frames': st.frames,
                'lost': st.lost,
                'payload_bytes': st.payload_bytes,
                'air_time_s': st.busy,
                'utilisation': st.busy / span if span == span and span > 0 else math.nan,
                'delay_p50_s': _pct(st.delays, 50),
                'delay_p99_s': _pct(st.delays, 99),
                # A wheel command's age at its board: from the host port (the hw node's write,
                # as the twin reads it) through the air to the board [s].
                'command_age_p50_s': _pct(tw.radio.command_ages, 50),
                'command_age_p99_s': _pct(tw.radio.command_ages, 99),
                'commands': len(tw.radio.command_ages),
                'corrupted': tw.radio.faulted['corrupt'],
            }
        return out

    def close(self) -> None:
        for p in [self.radio_pty, *self.dxl_ptys]:
            p.close()


def _raise_priority(rt_priority: int = RT_PRIORITY) -> str:
    """The physical world is never starved: the twin asks for the round-robin real-time class
    at ``rt_priority`` (1..99) where this user may (root, CAP_SYS_NICE), else (or with 0) a nice
    of :data:`NICE`, so that the graph's processes do not push its physics behind the wall
    clock. It sleeps in ``select`` between physics steps; in the real-time class it preempts
    every normal process of the machine, bounded by the kernel's real-time throttling (95 % of
    a core by default) if it cannot keep up. Returns what it got."""
    if rt_priority:
        try:
            os.sched_setscheduler(0, os.SCHED_RR, os.sched_param(rt_priority))
            return f'SCHED_RR priority {rt_priority}'
        except (OSError, AttributeError):
            pass
    try:
        os.setpriority(os.PRIO_PROCESS, 0, NICE)
    except OSError as exc:
        return f'priority unchanged (nice {os.getpriority(os.PRIO_PROCESS, 0)}: {exc.strerror})'
    return f'nice {os.getpriority(os.PRIO_PROCESS, 0)}'


def _pct(v, q: float) -> float:
    return float(np.percentile(v, q)) if len(v) else math.nan


def load_hw(path: Path, world: WorldConfig, control_period: float) -> tuple[dict, HwConfig]:
    """The lab's hardware config file and its resolution for the world's robots and the run's
    ``control_period`` [s] (as the hw node will resolve it)."""
    lab = load_config_file(path)
    rate = 1.0 / control_period
    explicit = {
        'robots': [r.name for r in world.robots],
        'params': world.params,
        'control_rate': rate,
    }
    return lab, resolve(explicit, lab, str(path))


def lab_config_file() -> Path:
    """The lab's hardware config, ``mmr_hw``'s ``config/hw_lab.yaml``."""
    import mmr_hw
    from mmr_description import resource_directory

    source = Path(mmr_hw.__file__).resolve().parent.parent
    return resource_directory('mmr_hw', 'config', source) / 'hw_lab.yaml'


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog='mmr twin',
        description='The lab behind its wire protocols: a PyBullet world driven by emulated '
        'base boards and MX-64T buses on pseudo-terminals, in real time (docs/hw.md).',
    )
    ap.add_argument('--world', required=True, help="the run's world.yaml")
    ap.add_argument(
        '--control-period', type=float, required=True, help="[s] of the run (the hw bus cycle)"
    )
    ap.add_argument(
        '--physics-rate',
        type=float,
        default=PHYSICS_RATE,
        help=f'[Hz] (default {PHYSICS_RATE:g}: what a 2-core machine steps in real time beside '
        'the graph; docs/hw.md)',
    )
    ap.add_argument(
        '--lab-config', help="the lab's hardware config (default: mmr_hw's config/hw_lab.yaml)"
    )
    ap.add_argument('--hw-config-out', required=True, help='write the twin hardware config here')
    ap.add_argument('--summary', help="write the twin's figures here (JSON) at the end")
    ap.add_argument('--links', help='also make symlinks base, dxl_<robot> to the ports here')
    ap.add_argument('--radio-latency', type=float, default=0.01, help='[s] (default 0.01)')
    ap.add_argument('--radio-loss', type=float, default=0.0, help='[-] frame loss (default 0)')
    ap.add_argument('--radio-throughput', type=float, default=35_000.0, help='[bit/s]')
    ap.add_argument('--seed', type=int, default=0, help='of the radio loss draws')
    ap.add_argument(
        '--rt-priority',
        type=int,
        default=RT_PRIORITY,
        help=f'SCHED_RR priority 1..99 where allowed, 0 for a nice of {NICE} only (default '
        f'{RT_PRIORITY}; it preempts every normal process of the machine; docs/hw.md)',
    )
    ap.add_argument(
        '--fault',
        action='append',
        default=[],
        help='inject a fault, T s after the release: radio_silent@T:D, '
        'servo_overload@T:ROBOT:ID, supply@T:MV, corrupt@T:N (repeatable)',
    )
    args = ap.parse_args(argv)
    if (bad := rt_priority_error(args.rt_priority)) is not None:
        ap.error(f'--rt-priority {bad}')
    try:
        d = yaml.safe_load(Path(args.world).read_text(encoding='utf-8'))
        # The twin has no control period of its own: its devices act on every physics step.
        world = WorldConfig.from_world_file(d, 1.0 / args.physics_rate, 1.0 / args.physics_rate)
        lab, hw = load_hw(Path(args.lab_config or lab_config_file()), world, args.control_period)
        link = RadioLink(args.radio_throughput, args.radio_latency, args.radio_loss, args.seed)
        faults = tuple(Fault.parse(f) for f in args.fault)
        twin = Twin(world, hw, link)
    except (OSError, ValueError, yaml.YAMLError) as exc:
        print(f'mmr twin: {exc}', file=sys.stderr)
        return 2
    priority = _raise_priority(args.rt_priority)
    stopping = []
    signal.signal(signal.SIGINT, lambda *_: stopping.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stopping.append(1))
    try:
        runner = TwinRunner(twin, Path(args.links) if args.links else None, faults)
    except ValueError as exc:
        twin.close()
        print(f'mmr twin: {exc}', file=sys.stderr)
        return 2
    code = 0
    try:
        out = Path(args.hw_config_out)
        tmp = out.with_suffix('.tmp')
        tmp.write_text(yaml.safe_dump(runner.hw_config(lab), sort_keys=False), encoding='utf-8')
        os.replace(tmp, out)  # appears whole: the ready signal
        print(
            f'mmr twin: {len(world.robots)} robots, radio on {runner.radio_pty.port}, '
            f'buses {", ".join(p.port for p in runner.dxl_ptys)}; motors: '
            f'{twin.world.motors_summary()}; {priority}; held until every arm is commanded',
            flush=True,
        )
        runner.run(lambda: bool(stopping))
    except BaseException as exc:  # a model error ends the twin loudly
        print(f'mmr twin: stopped by {type(exc).__name__}: {exc}', file=sys.stderr, flush=True)
        code = 1
        raise
    finally:
        summary = runner.summary()
        summary['exit'] = 'ok' if code == 0 else 'error'
        if args.summary:
            Path(args.summary).write_text(json.dumps(summary, indent=1), encoding='utf-8')
            rec = Path(args.summary).with_name('twin_record.json')
            rec.write_text(json.dumps(runner.record.__dict__), encoding='utf-8')
        print(
            f'mmr twin: {summary["physics_steps"]} physics steps, lag max '
            f'{summary["lag_max_s"] * 1000:.1f} ms (limit {LAG_LIMIT * 1000:g}), grasp error max '
            f'{summary["grasp_error_max_m"] * 1000:.3f} mm',
            flush=True,
        )
        runner.close()
        twin.close()
    return code


if __name__ == '__main__':
    sys.exit(main())
