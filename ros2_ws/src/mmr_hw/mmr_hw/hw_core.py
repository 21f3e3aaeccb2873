# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The hardware of the hw node as a pure core (no rclpy, no ROS messages), in the shape of
ros2_control's ``SystemInterface``.

:class:`HardwareCore` owns the devices of every robot of the node: one Dynamixel bus (MX-64T
arm) per robot and one base board per robot behind a host XBee radio (boards whose
``base_port`` is the same share one :class:`~mmr_hw.base_link.XBeeHost`). Time is always an
argument: ``now`` is monotonic seconds (``time.monotonic()`` in the node; any clock in tests).
Only the cycle-time statistic (write start to read end, ``hw/bus_cycle``) reads a clock of its
own (``time.perf_counter``); no behaviour depends on it.

Lifecycle and cycle::

    core = HardwareCore(cfg)        # nothing opened yet
    core.configure(now)             # open the ports, ping every servo
    core.activate(now)              # torque-mode start-up writes, board config
    every control period:
        core.set_command(i, names, efforts, now)   # whenever a command arrives
        core.write(now)             # arm Goal Torques; wheels / heartbeat when due
        state = core.read(now)      # telemetry -> odometry; arm bulk read -> HwState
    core.status(now)                # counters for diagnostics (mmr_hw.diagnostics)
    core.deactivate()               # safe stop: wheels disabled, every servo torque off
    core.close()                    # ports closed

Behaviour (docs/hw.md §Safety):

- **Command watchdog**: a robot whose last accepted command (:meth:`HardwareCore.set_command`)
  is older than its ``watchdog_timeout`` [s] at ``write(now)`` gets zero torque: Goal Torque 0
  on every servo, and at its next wheel period the wheels disabled (ENABLE off, setpoint 0,
  admittance reset). The transition counts one ``watchdog_trip``; a fresh command resumes.
- **Team fault**: any :class:`~mmr_hw.errors.HwError` of a device (a port lost, ``max_comm_errors``
  bulk reads in a row without answer, a failed sync write) or a servo reporting overload /
  overheating latches a fault and stops the whole team (they hold one object): every robot's
  wheels disabled and servos torque-disabled. Afterwards :meth:`write` sends no command, only
  the safe stop again every :data:`SAFE_STOP_REPEAT_S` (wheels disabled, torque off broadcast:
  no answer awaited), so that a bus that missed it (a pulled cable plugged back) gets it when
  it is back; :meth:`read` returns no fresh state, until the core is rebuilt.
- **Undervoltage**: a board's telemetry with its undervoltage fault (supply under its limit,
  10.5 V on the emulated boards) latches a team fault the same way (:class:`BoardUndervoltage`).
- **Radio loss**: a board without telemetry for its ``radio_timeout`` [s] (0.5 by default;
  from the first :meth:`HardwareCore.read` before the first one) latches a team fault the same way:
  the board stops its motors by its own watchdog, and the latch keeps the link's return from
  re-enabling them on a stale setpoint.
- **Team stop**: once the team has been commanded, a robot without an accepted command for its
  ``team_stop_timeout`` [s] (0.5 by default, longer than the watchdog) latches a team fault the
  same way: a frozen or dead controller must not leave its partners pushing the object alone.
  A robot not commanded yet has :data:`TEAM_START_S` from the team's first command.
- **Wheels**: the boards run a PI loop on the wheel speed, so they get speed setpoints at
  ``base_rate``: with ``wheel_command: velocity`` (the default) the law's required wheel rates
  q̇_r of the command (clamped to ``wheel_max_speed``); for a law that sends none, or with
  ``wheel_command: admittance``, the commanded wheel torque clamped to ``wheel_torque_limit``
  through the virtual wheel (:class:`~mmr_hw.wheel_core.TorqueToSpeed`). The reported wheel
  effort is the clamped torque either way.
- **Odometry**: every telemetry of a board gives the wheel angles (encoder counts) and the
  filtered wheel speeds; :class:`~mmr_hw.wheel_core.DiffDriveOdometry` integrates the pose from
  ``initial_pose``. The pose reported at ``now`` is carried forward from the telemetry's
  encoder sample (its host time from the board clock, :class:`~mmr_hw.wheel_core.BoardClock`)
  at the filtered twist, by at most ``odometry_prediction_max``.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor, wait
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from mmr_hw import mx64
from mmr_hw import payload as pl
from mmr_hw.base_link import BaseLink, LinkStats, XBeeHost
from mmr_hw.dynamixel_bus import ArmState, DynamixelBus
from mmr_hw.errors import DynamixelCommError, HwError
from mmr_hw.histogram import LatencyHistogram
from mmr_hw.hw_config import HwConfig, RobotConfig
from mmr_hw.transport import open_port
from mmr_hw.wheel_core import (
    BoardClock,
    DiffDriveOdometry,
    EncoderUnwrap,
    SecondOrderFilter,
    TorqueToSpeed,
)
from mmr_hw.xbee import DeframerStats

if TYPE_CHECKING:  # pinocchio and the model load only when the object state is on
    from mmr_hw.object_fk import ObjectEstimate

__all__ = [
    'HardwareCore',
    'HostStatus',
    'HwState',
    'HwStatus',
    'ObjectStatus',
    'OdometrySample',
    'RobotState',
    'RobotStatus',
    'ServoShutdown',
]

#: ``log(level, message)``, level one of 'debug', 'info', 'warn', 'error'.
LogFn = Callable[[str, str], None]


#: While a fault is latched, the safe stop is sent again this often [s] (module docstring).
SAFE_STOP_REPEAT_S = 0.1
#: Team stop: a robot not commanded yet has this long after the team's first command [s].
TEAM_START_S = 2.0
#: Wheel commands kept for their round trip until answered [-]: 64 base periods (3 s at 20 Hz);
#: older ones were lost on the way or never answered.
SENT_KEPT = 64


class ServoShutdown(HwError):
    """A servo reported overload / overheating (the MX-64 alarm shutdown)."""


class BoardUndervoltage(HwError):
    """A base board reported its supply under its undervoltage limit: its motors can no longer
    give what they are asked (and the board may brown out), so the team stops."""


# --- what read() returns ---------------------------------------------------------------------
@dataclass(frozen=True)
class OdometrySample:
    """The platform after one telemetry of its board."""

    pose: np.ndarray  # (3,) x [m], y [m], yaw [rad] in world
    twist: np.ndarray  # (2,) v [m/s] along the platform x axis, omega [rad/s] about z


@dataclass(frozen=True)
class RobotState:
    """One robot after :meth:`HardwareCore.read`; joint arrays in ``joint_names`` order."""

    name: str
    joint_names: tuple[str, ...]  # (m + 2,) wheels (right, left), then the arm
    fresh: bool  # the arm was read in this read(): q, qd, effort are new (publish them)
    q: np.ndarray | None  # (m + 2,) [rad]; None before the first arm read
    qd: np.ndarray | None  # (m + 2,) [rad/s]
    effort: np.ndarray | None  # (m + 2,) [N.m]: wheels = commanded (clamped), arm = measured
    base_pose: np.ndarray  # (3,) odometry x [m], y [m], yaw [rad] in world
    base_twist: np.ndarray  # (2,) v [m/s], omega [rad/s], from the filtered wheel speeds
    odometry: tuple[OdometrySample, ...]  # one per telemetry received in this read()
    stopped: bool  # the watchdog holds this robot at zero torque
    fault: str  # '' or this robot's fault text (the team's for the other robots)


@dataclass(frozen=True)
class HwState:
    """Every robot after :meth:`HardwareCore.read`, plus the object from robot 1's kinematics."""

    time: float  # [s] the ``now`` of the read
    robots: tuple[RobotState, ...]
    object: ObjectEstimate | None  # None: no grasps / object_state off, or robot 1 not read
    fault: str  # '' or the latched team fault


# --- what status() returns (plain data for mmr_hw.diagnostics) ------------------------------
@dataclass(frozen=True)
class RobotStatus:
    """Counters and state of one robot; counts are totals since :meth:`HardwareCore.configure`."""

    name: str
    config: Mapping[str, Any]  # the robot's resolved parameters (hw_config.ROBOT_PARAMS)
    fault: str
    stopped: bool
    watchdog_trips: int
    rejected_commands: int
    clamped_commands: int
    comm_errors: int
    bus_tx_bytes: int
    bus_rx_bytes: int
    servo_errors: tuple[int, ...]  # status error byte per servo
    servo_temperature: tuple[float, ...] | None  # [degC], None before the first arm read
    servo_voltage: tuple[float, ...] | None  # [V]
    link: LinkStats  # this board's counters (copy)
    deframer: DeframerStats  # the host radio's deframer (copy; shared by its boards)
    frame_errors: int
    host_boards: int  # boards behind this robot's host radio
    telemetry_age: float  # [s] since the last telemetry (inf: none yet)
    board_faults: int  # payload.FAULT_* bits of the last telemetry
    supply_voltage: float  # [V] (nan: no telemetry yet)
    speed_setpoint: tuple[float, float]  # [rad/s] right, left, last sent
    #: [s] since configure: a wheel command's send -> the telemetry it triggered, as this node
    #: reads it (the radio both ways, the board, and up to one control period of waiting).
    command_rtt_p50: float
    command_rtt_p99: float
    command_rtts: int  # commands answered (the round trips measured) [-]


@dataclass(frozen=True)
class HostStatus:
    """One host XBee radio (one serial port)."""

    port: str
    baud: int
    boards: int
    bytes_tx: int
    bytes_rx: int


@dataclass(frozen=True)
class ObjectStatus:
    """How far the other robots' forward kinematics put the object from robot 1's."""

    source: str  # robot 1's name
    grasp: tuple[float, ...]  # its ^oT_ic
    disagreement: Mapping[str, float]  # other robot -> position gap [m]


@dataclass(frozen=True)
class HwStatus:
    """A snapshot of the core for diagnostics; see :meth:`HardwareCore.status`."""

    time: float  # [s] the ``now`` of the snapshot
    start_time: float  # [s] the ``now`` of configure(): the counters' origin
    robots: tuple[RobotStatus, ...]
    hosts: tuple[HostStatus, ...]
    control_rate: float  # [Hz]
    cycles: int  # completed write/read cycles
    overruns: int  # cycles longer than 1 / control_rate
    cycle_times: tuple[float, ...]  # [s] of the cycles since the previous status()
    cycle_time_p99: float  # [s] over every cycle since configure
    fault: str
    fault_robot: str
    object: ObjectStatus | None


class _Robot:
    """One robot's devices and state inside the core."""

    def __init__(
        self, cfg: RobotConfig, host: XBeeHost, log: LogFn, beat: Callable[[], object]
    ) -> None:
        self.cfg = cfg
        self.p = p = cfg.values
        self.name = cfg.name
        self.log = log
        self.beat = beat
        self.joints = tuple(p['joint_names'])
        self.m = m = len(self.joints) - 2
        self.torque = np.zeros(m + 2)  # last accepted command [N.m]
        self.wheel_rate: np.ndarray | None = None  # its required wheel rates [rad/s], if sent
        self.warned_no_rates = False
        self.cmd_time: float | None = None  # ``now`` of the last accepted command [s]
        self.rejected = 0
        self.watchdog_trips = 0
        self.stopped = True
        self.wheel_effort = np.zeros(2)  # commanded (clamped) wheel torque of the last write
        self.servo_errors = np.zeros(m, dtype=int)
        self.consecutive_comm = 0
        self.last_arm: ArmState | None = None
        self.clamped = 0
        self.host = host
        self.base = BaseLink(None, int(p['base_address'], 16), p['xbee_api_mode'] == 2, host)
        self.arm = DynamixelBus(
            p['dynamixel_port'],
            p['dynamixel_baud'],
            p['servo_ids'],
            p['servo_directions'],
            p['joint_offsets'],
            p['servo_torque_per_amp'],
            p['arm_torque_limits'],
            p['dynamixel_latency'],
        )
        self.wheel_dir = np.asarray(p['wheel_directions'], dtype=float)
        self.rad_per_count = 2 * math.pi / (p['encoder_counts_per_rev'] * p['gear_ratio'])
        self.unwrap = (EncoderUnwrap(), EncoderUnwrap())
        self.filters = tuple(
            SecondOrderFilter(p['velocity_filter_omega_n'], p['velocity_filter_zeta'])
            for _ in range(2)
        )
        x0, y0, yaw0 = p['initial_pose']
        self.odom = DiffDriveOdometry(p['wheel_radius'], p['wheel_separation'], x0, y0, yaw0)
        self.admittance = TorqueToSpeed(
            p['wheel_virtual_inertia'], p['wheel_virtual_damping'], p['wheel_max_speed']
        )
        self.wheel_pos = np.zeros(2)
        self.wheel_vel = np.zeros(2)
        self.last_board_ms: int | None = None
        self.board_time = 0.0  # the last telemetry's stamp, unwrapped [s, board clock]
        self.clock = BoardClock(SENT_KEPT)
        #: The last telemetry's encoder sample on the host clock [s] (None: not known yet).
        self.sample_time: float | None = None
        self.last_telemetry: pl.Telemetry | None = None
        self.last_telemetry_time: float | None = None
        self.base_setpoint = np.zeros(2)
        self.next_base = math.inf  # ``now`` of the next wheel command / heartbeat [s]
        self.next_heartbeat = math.inf
        #: The wheel commands not answered yet: sequence number -> ``now`` of their send [s].
        self.sent: dict[int, float] = {}
        self.rtt = LatencyHistogram()

    # -- start-up ----------------------------------------------------------------------------
    def activate(self, now: float) -> None:
        p = self.p
        self.arm.enable_torque_mode()
        self.base.send_config(
            0, round(p['board_watchdog'] * 1000), p['board_kp'], p['board_ki'], p['wheel_max_speed']
        )
        self.next_base = now + 1.0 / p['base_rate']
        self.next_heartbeat = now + 1.0 / p['heartbeat_rate']

    # -- command -----------------------------------------------------------------------------
    def set_command(
        self,
        names: Sequence[str],
        efforts: Sequence[float],
        now: float,
        velocities: Sequence[float] = (),
    ) -> bool:
        if (
            len(names) != len(efforts)
            or set(names) != set(self.joints)
            or len(names) != len(self.joints)
            or not all(math.isfinite(e) for e in efforts)
            or len(velocities) not in (0, len(names))
            or not all(math.isfinite(v) for v in velocities)
        ):
            self.rejected += 1
            return False
        by_name = dict(zip(names, efforts, strict=True))
        self.torque = np.array([float(by_name[j]) for j in self.joints])
        if len(velocities):
            rate = dict(zip(names, velocities, strict=True))
            self.wheel_rate = np.array([float(rate[j]) for j in self.joints[:2]])
        else:
            self.wheel_rate = None
        self.cmd_time = now
        return True

    def wheel_setpoint(self) -> np.ndarray:
        """The wheels' speed setpoints [rad/s] of the fresh command (``wheel_command``
        docs/hw.md "Wheels"): the law's required wheel rates when it sent them and the node
        tracks them, else the clamped torque through the virtual wheel (admittance)."""
        p = self.p
        if p['wheel_command'] == 'velocity' and self.wheel_rate is not None:
            self.admittance.reset()
            lim = p['wheel_max_speed']
            return np.clip(self.wheel_rate, -lim, lim)
        if p['wheel_command'] == 'velocity' and not self.warned_no_rates:
            self.warned_no_rates = True
            self.log(
                'warn',
                f'{self.name}: wheel_command velocity, but the commands carry no required '
                'rates (the law computes none): the wheels go through the admittance',
            )
        lim = p['wheel_torque_limit']
        tau = np.clip(self.torque[:2], -lim, lim)
        return self.admittance.update(tau, 1.0 / p['base_rate'])

    def fresh(self, now: float) -> bool:
        return self.cmd_time is not None and now - self.cmd_time <= self.p['watchdog_timeout']

    # -- write -------------------------------------------------------------------------------
    def write_arm(self, now: float) -> None:
        """Watchdog, then the Goal Torques of the arm (one sync write)."""
        fresh = self.fresh(now)
        if not fresh and not self.stopped:
            self.watchdog_trips += 1
            self.log('warn', f'{self.name} watchdog: no fresh effort command, torques zeroed')
        self.stopped = not fresh
        lim = self.p['wheel_torque_limit']
        self.wheel_effort = np.clip(self.torque[:2], -lim, lim) if fresh else np.zeros(2)
        tau_arm = self.torque[2:] if fresh else np.zeros(self.m)
        self.clamped += self.arm.write_torques(tau_arm)

    def write_base(self, now: float) -> None:
        """Wheel setpoints every 1 / base_rate, heartbeat every 1 / heartbeat_rate."""
        p = self.p
        if now >= self.next_base:
            self.next_base = _next(self.next_base, 1.0 / p['base_rate'], now)
            if self.fresh(now):
                self.base_setpoint = self.wheel_setpoint()
                seq = self.base.send_wheels(*(self.base_setpoint * self.wheel_dir), enable=True)
            else:
                self.admittance.reset()
                self.base_setpoint = np.zeros(2)
                seq = self.base.send_wheels(0.0, 0.0, enable=False)
            self.sent[seq] = now
            while len(self.sent) > SENT_KEPT:  # the oldest: lost on the way, or unanswered
                del self.sent[next(iter(self.sent))]
        if now >= self.next_heartbeat:
            self.next_heartbeat = _next(self.next_heartbeat, 1.0 / p['heartbeat_rate'], now)
            self.base.send_heartbeat(int(now * 1000))

    # -- read --------------------------------------------------------------------------------
    def poll_base(self, now: float) -> list[OdometrySample]:
        """Telemetry in (the host radio may be shared: call from one thread only)."""
        out = []
        for msg in self.base.poll():
            if isinstance(msg, pl.Telemetry):
                out.append(self._on_telemetry(msg, now))
        return out

    def _on_telemetry(self, t: pl.Telemetry, now: float) -> OdometrySample:
        raw = (t.enc_right, t.enc_left)
        dt = 0.0
        if self.last_board_ms is not None:
            dt = ((t.board_time_ms - self.last_board_ms) % (1 << 32)) / 1000.0
        self.last_board_ms = t.board_time_ms
        self.board_time += dt
        for k in range(2):
            counts = self.unwrap[k].update(raw[k])
            self.wheel_pos[k] = self.wheel_dir[k] * counts * self.rad_per_count
            _, self.wheel_vel[k] = self.filters[k].update(self.wheel_pos[k], dt)
        self.odom.update(self.wheel_pos[0], self.wheel_pos[1])
        self.last_telemetry = t
        self.last_telemetry_time = now
        sent = self.sent.pop(t.cmd_seq, None)  # the first telemetry that names the command
        if sent is not None:
            self.rtt.add(now - sent)
            self.clock.add(sent, self.board_time, now)
        self.sample_time = self.clock.host_time(self.board_time)
        if t.faults & pl.FAULT_UNDERVOLTAGE:
            raise BoardUndervoltage(
                f'{self.name} base board: undervoltage, supply {t.supply_mv} mV'
            )
        return OdometrySample(self.base_pose(now), self.base_twist())

    def read_arm(self) -> bool:
        """Bulk read of the arm; True when it answered. Raises HwError on a fault (a servo in
        alarm shutdown, ``max_comm_errors`` misses in a row). Touches this robot's bus only, so
        the robots' reads run in parallel threads."""
        try:
            st = self.arm.read_state()
            self.consecutive_comm = 0
        except DynamixelCommError as exc:
            self.consecutive_comm += 1
            if self.consecutive_comm >= self.p['max_comm_errors']:
                raise
            self.log('debug', f'{self.name} bus cycle missed: {exc}')
            return False
        self.last_arm = st
        self.servo_errors = st.error
        shut = np.bitwise_and(st.error, mx64.SHUTDOWN_ERRORS)
        if np.any(shut):
            k = int(np.flatnonzero(shut)[0])
            raise ServoShutdown(
                f'servo {self.p["servo_ids"][k]} ({self.joints[2 + k]}): '
                f'{", ".join(mx64.error_names(int(st.error[k])))}'
            )
        return True

    def safe_stop(self) -> list[str]:
        """Best effort: wheels disabled, then every servo torque off. Returns what failed.

        The torque-off sequence is broadcast first (no answer awaited: every servo that can
        hear it at once), then written to each servo with its status packet checked, unless
        the bus has stopped answering (``max_comm_errors`` reads in a row missed: a pulled
        cable): each unanswered write waits the SDK's packet timeout, and the dozens of them
        would freeze the node (its guardian then kills it) for servos that cannot hear it.
        """
        failures = []
        try:
            self.base.send_wheels(0.0, 0.0, enable=False)
        except HwError as exc:
            failures.append(f'{self.name} base: {exc}')
        failures += [f'{self.name} arm: {f}' for f in self.arm.broadcast_disable()]
        if self.consecutive_comm >= self.p['max_comm_errors']:
            failures.append(
                f'{self.name} arm: torque off broadcast, not verified: the bus did not answer '
                f'its last {self.consecutive_comm} reads'
            )
        else:
            failures += [f'{self.name} arm: {f}' for f in self.arm.disable(self.beat)]
        return failures

    def repeat_safe_stop(self) -> None:
        """The safe stop again, without waiting for any answer: wheels disabled, the torque-off
        sequence broadcast. Failures are expected (a bus that is gone) and not reported."""
        try:
            self.base.send_wheels(0.0, 0.0, enable=False)
        except HwError:
            pass
        self.arm.broadcast_disable()

    # -- state -------------------------------------------------------------------------------
    def base_pose(self, now: float) -> np.ndarray:
        """The platform's pose at ``now``: the dead reckoning of the last telemetry, carried
        forward from its encoder sample at the filtered twist, by at most
        ``odometry_prediction_max`` (the telemetry is tens of ms old when it is read: the
        radio's two legs and the bus cycle; the sample's host time is from the board clock,
        :class:`~mmr_hw.wheel_core.BoardClock`)."""
        age = 0.0 if self.sample_time is None else now - self.sample_time
        age = min(max(age, 0.0), self.p['odometry_prediction_max'])
        if age == 0.0:
            return np.array([self.odom.x, self.odom.y, self.odom.yaw])
        return np.array(self.odom.predicted(*self.base_twist(), age))

    def base_twist(self) -> np.ndarray:
        return np.array(self.odom.twist(self.wheel_vel[0], self.wheel_vel[1]))

    def joint_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        st = self.last_arm
        if st is None:
            return None
        return (
            np.concatenate([self.wheel_pos, st.position]),
            np.concatenate([self.wheel_vel, st.velocity]),
            np.concatenate([self.wheel_effort, st.effort]),
        )


def _next(due: float, period: float, now: float) -> float:
    """The next deadline after ``due`` on a ``period`` grid; restarted from ``now`` when late
    by more than one period (a stalled host does not send a burst)."""
    due += period
    return due if due > now else now + period


def _default_log(level: str, message: str) -> None:
    logging.getLogger('mmr_hw.hw_core').log(
        {'debug': logging.DEBUG, 'info': logging.INFO, 'warn': logging.WARNING}.get(
            level, logging.ERROR
        ),
        message,
    )


class HardwareCore:
    """Every robot of the hw node behind read/write (module docstring).

    Parameters
    ----------
    cfg : HwConfig
        Resolved configuration (:func:`mmr_hw.hw_config.resolve`).
    log : callable, optional
        ``log(level, message)`` for events (watchdog trips, faults, safe-stop failures);
        default: the ``logging`` module.
    beat : callable, optional
        Called before every verified torque-off write of a safe stop (the hw node's heartbeat
        to its guardian: that sequence can take longer than the guardian's freeze timeout).
    """

    def __init__(
        self,
        cfg: HwConfig,
        log: LogFn | None = None,
        beat: Callable[[], object] | None = None,
    ) -> None:
        self.cfg = cfg
        self.log = log or _default_log
        self.beat = beat or (lambda: None)
        self.control_rate = float(cfg.control_rate)
        #: ``now`` of the team's first accepted command (the team stop counts from it).
        self._team_commanded: float | None = None
        self.robots: list[_Robot] = []
        self.hosts: dict[str, XBeeHost] = {}
        self._host_ports: list = []
        self._pool: ThreadPoolExecutor | None = None
        self.fault = ''  # latched team fault; '' = none
        self.fault_robot = ''
        self._last_safe_stop = -math.inf  # when the safe stop was last repeated [s]
        self._first_read_at: float | None = None  # the first read() [s]
        self.cycles = 0
        self.overruns = 0
        self._cycle_times: list[float] = []
        self._cycle_hist = LatencyHistogram()
        self._cycle_t0: float | None = None
        self.start_time = math.nan
        self.active = False
        self.fk = None
        self.fk_check: list = []

    # -- lifecycle ---------------------------------------------------------------------------
    @property
    def robot_names(self) -> list[str]:
        return [rc.name for rc in self.cfg.robots]

    def joint_names(self, i: int) -> tuple[str, ...]:
        """Joint names of robot ``i`` in the order of every joint array."""
        return tuple(self.cfg.robots[i]['joint_names'])

    def configure(self, now: float) -> None:
        """Open every host radio and Dynamixel bus and ping every servo.

        On any error everything opened so far is closed and the error raised (a HwError names
        the port or servo: ``TransportError``, ``DynamixelCommError``, ``SdkVersionError``).
        """
        self.start_time = now
        try:
            for rc in self.cfg.robots:
                url = rc['base_port']
                if url not in self.hosts:
                    port = open_port(url, rc['base_baud'], timeout=0)
                    self._host_ports.append(port)
                    self.hosts[url] = XBeeHost(port, rc['xbee_api_mode'] == 2)
                self.robots.append(_Robot(rc, self.hosts[url], self.log, self.beat))
            for r in self.robots:
                r.arm.open()
        except BaseException:
            self.close()
            raise
        if self.cfg.object_state and self.cfg.grasps:
            from mmr_control.model import MMRModel
            from mmr_hw.object_fk import ObjectFK

            model = MMRModel.from_parameter_set(self.cfg.params)
            self.fk = ObjectFK(model, self.cfg.grasps[0])
            # The others, for the disagreement in status() (a model each: own pinocchio data).
            self.fk_check = [
                ObjectFK(MMRModel.from_parameter_set(self.cfg.params), g)
                for g in self.cfg.grasps[1:]
            ]

    def activate(self, now: float) -> None:
        """Per robot: Goal Torque 0, torque control mode, torque enable (each write tried three
        times, :meth:`DynamixelBus.enable_torque_mode`), then the board's Config. Wheel commands
        start one base period after ``now``.

        On an error every robot is safe-stopped, the ports closed and the error raised.
        """
        try:
            for r in self.robots:
                r.activate(now)
        except BaseException:
            for f in self._safe_stop():
                self.log('error', f'safe stop: {f}')
            self.close()
            raise
        self.active = True

    def deactivate(self) -> list[str]:
        """Safe stop of every robot, in this order per robot: wheels disabled (ENABLE off,
        setpoint 0), then every servo torque off (:data:`mmr_hw.mx64.TORQUE_OFF`). Best
        effort: every device is tried; returns (and logs) what failed. A read still in flight
        in a bus thread (a signal landed in :meth:`read`) is waited for first."""
        self.active = False
        self._stop_pool()
        failures = self._safe_stop()
        for f in failures:
            self.log('error', f'safe stop: {f}')
        return failures

    def close(self) -> None:
        """Stop the bus threads and close every port (after :meth:`deactivate`)."""
        self._stop_pool()
        for r in self.robots:
            r.arm.close()
        for port in self._host_ports:
            try:
                port.close()
            except OSError:
                pass
        self._host_ports = []

    def _stop_pool(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def _safe_stop(self) -> list[str]:
        failures = []
        for r in self.robots:
            failures += r.safe_stop()
        return failures

    # -- commands ----------------------------------------------------------------------------
    def set_command(
        self,
        i: int,
        names: Sequence[str],
        efforts: Sequence[float],
        now: float,
        velocities: Sequence[float] = (),
    ) -> bool:
        """Robot ``i``'s effort command [N.m] by joint name, received at ``now`` [s], with the
        law's required joint rates [rad/s] (same order; empty: none).

        Accepted (True) when ``names`` are exactly the robot's joints (any order), every effort
        and rate is finite and the rates are all or none; it then holds until the next one, for
        ``watchdog_timeout`` at most. Rejected ones are counted (``rejected_commands``) and
        change nothing.
        """
        return self.robots[i].set_command(list(names), list(efforts), now, list(velocities))

    def write(self, now: float, efforts: Sequence[ArrayLike | None] | None = None) -> None:
        """Send the commands to the devices.

        Per robot: the watchdog (module docstring), the arm's Goal Torques (clamped to
        ``arm_torque_limits``, one sync write) and, when due at ``now``, the wheel setpoints
        (wheel torque clamped to ``wheel_torque_limit``, through the admittance) and the
        heartbeat. ``efforts``, when given, are new commands per robot in
        :meth:`joint_names` order (None: no new one), accepted as by :meth:`set_command` at
        ``now``. Does nothing once a fault is latched; a device error latches one.
        """
        if efforts is not None:
            for i, e in enumerate(efforts):
                if e is not None:
                    self.set_command(i, self.joint_names(i), np.asarray(e, dtype=float), now)
        if self.fault:
            self._repeat_safe_stop(now)
            return
        if self._team_silent(now):
            return
        self._cycle_t0 = time.perf_counter()
        for r in self.robots:
            try:
                r.write_arm(now)
                r.write_base(now)
            except HwError as exc:
                self.team_fault(r.name, f'{type(exc).__name__}: {exc}')
                return

    def read(self, now: float) -> HwState:
        """Read every device: each board's telemetry (wheel angles and speeds, odometry), then
        every arm (bulk read; the buses are independent ports, read in parallel threads).

        Returns the state of every robot; ``fresh`` is False for a robot whose arm did not
        answer this time (fewer than ``max_comm_errors`` misses in a row), and for every robot
        once a fault is latched (this read's or an earlier one).
        """
        if self.fault:
            return self._state(now, [()] * len(self.robots), fresh=None)
        t0 = self._cycle_t0 if self._cycle_t0 is not None else time.perf_counter()
        self._cycle_t0 = None
        odo: list[tuple[OdometrySample, ...]] = []
        for r in self.robots:
            try:
                odo.append(tuple(r.poll_base(now)))
            except HwError as exc:
                self.team_fault(r.name, f'{type(exc).__name__}: {exc}')
                return self._state(now, [()] * len(self.robots), fresh=None)
        if self._first_read_at is None:
            self._first_read_at = now
        if self._radio_silent(now):
            return self._state(now, [()] * len(self.robots), fresh=None)
        # The buses are independent ports: their round trips overlap (the SDK waits on the
        # serial port without the GIL), so N robots take about one robot's read.
        if self._pool is None:
            self._pool = ThreadPoolExecutor(len(self.robots), thread_name_prefix='bus')
        futures = [self._pool.submit(r.read_arm) for r in self.robots]
        wait(futures)  # every bus idle before a fault's safe stop writes to them
        fresh = []
        for r, f in zip(self.robots, futures, strict=True):
            exc = f.exception()
            if isinstance(exc, HwError):
                self.team_fault(r.name, f'{type(exc).__name__}: {exc}')
            elif exc is not None:
                raise exc
            fresh.append(exc is None and f.result())
        if self.fault:
            return self._state(now, odo, fresh=None)
        state = self._state(now, odo, fresh)
        dt = time.perf_counter() - t0
        self.cycles += 1
        self._cycle_times.append(dt)
        self._cycle_hist.add(dt)
        if dt > 1.0 / self.control_rate:
            self.overruns += 1
        return state

    def _state(self, now: float, odo, fresh: list[bool] | None) -> HwState:
        robots = []
        for k, r in enumerate(self.robots):
            arrays = r.joint_arrays()
            q, qd, eff = arrays if arrays is not None else (None, None, None)
            robots.append(
                RobotState(
                    name=r.name,
                    joint_names=r.joints,
                    fresh=bool(fresh and fresh[k]),
                    q=q,
                    qd=qd,
                    effort=eff,
                    base_pose=r.base_pose(now),
                    base_twist=r.base_twist(),
                    odometry=odo[k],
                    stopped=r.stopped,
                    fault=self.fault_text(r.name),
                )
            )
        obj = None
        lead = robots[0] if robots else None
        if self.fk is not None and lead is not None and lead.fresh:
            obj = self.fk.estimate(lead.base_pose, lead.q, lead.qd)
        return HwState(now, tuple(robots), obj, self.fault)

    # -- safety ------------------------------------------------------------------------------
    def _team_silent(self, now: float) -> bool:
        """Team stop: once any robot has been commanded, a robot without an accepted command
        for its ``team_stop_timeout`` latches a team fault (its partners would otherwise push
        the object alone; the watchdog only zeroes the silent robot). True if it did."""
        if self._team_commanded is None:
            times = [r.cmd_time for r in self.robots if r.cmd_time is not None]
            if not times:
                return False  # start-up: nobody commands before the trajectory starts
            self._team_commanded = min(times)
        for r in self.robots:
            limit = r.p['team_stop_timeout']
            since = r.cmd_time if r.cmd_time is not None else self._team_commanded
            if r.cmd_time is None and limit > 0:
                # Not commanded yet: its controller may start a little after its partners'
                # (discovery, a busy machine: seen at 0.5 s in CI); it has TEAM_START_S.
                limit = max(limit, TEAM_START_S)
            if limit > 0 and now - since > limit:
                self.team_fault(
                    r.name,
                    f'team stop: no effort command for {now - since:.3f} s '
                    f'(team_stop_timeout {limit:g} s)',
                )
                return True
        return False

    def _radio_silent(self, now: float) -> bool:
        """Radio loss: a board without telemetry for its ``radio_timeout`` (counted from the
        first :meth:`read` before the first one) latches a team fault. The board has stopped its
        motors by its own watchdog by then; the latch keeps the link's return from re-enabling
        them on a stale setpoint. True if it did."""
        for r in self.robots:
            limit = r.p['radio_timeout']
            since = r.last_telemetry_time
            if since is None:
                since = self._first_read_at
            if limit > 0 and since is not None and now - since > limit:
                self.team_fault(
                    r.name,
                    f'radio silent: no telemetry from the base board for {now - since:.3f} s '
                    f'(radio_timeout {limit:g} s)',
                )
                return True
        return False

    def _repeat_safe_stop(self, now: float) -> None:
        """While a fault is latched: the safe stop again every :data:`SAFE_STOP_REPEAT_S`, so
        that a bus that did not hear it (a pulled cable plugged back, a loose connector, a
        servo that was powered off) gets torque off the moment it is back."""
        if now - self._last_safe_stop < SAFE_STOP_REPEAT_S:
            return
        self._last_safe_stop = now
        for r in self.robots:
            r.repeat_safe_stop()

    def team_fault(self, robot: str, why: str) -> None:
        """Latch a fault of ``robot``: every robot's wheels disabled and arm torque off (they
        hold one object). The first fault is kept; later ones are ignored."""
        if self.fault:
            return
        self.fault, self.fault_robot = why, robot
        self.log(
            'error', f'FAULT {robot}: {why}; every arm torque disabled, every platform stopped'
        )
        for f in self._safe_stop():
            self.log('error', f'safe stop: {f}')

    def fault_text(self, robot: str) -> str:
        """'' without a fault; the fault for its robot, ``team stop: <robot>: <why>`` else."""
        if not self.fault:
            return ''
        if robot == self.fault_robot:
            return self.fault
        return f'team stop: {self.fault_robot}: {self.fault}'

    # -- status ------------------------------------------------------------------------------
    def status(self, now: float) -> HwStatus:
        """Counters and state for diagnostics (``mmr_hw.diagnostics.diagnostics``). The cycle
        times are those since the previous call: each call starts a new window."""
        times, self._cycle_times = tuple(self._cycle_times), []
        robots = []
        for r in self.robots:
            st, tel = r.last_arm, r.last_telemetry
            age = now - r.last_telemetry_time if r.last_telemetry_time is not None else math.inf
            robots.append(
                RobotStatus(
                    name=r.name,
                    config=r.p,
                    fault=self.fault_text(r.name),
                    stopped=r.stopped,
                    watchdog_trips=r.watchdog_trips,
                    rejected_commands=r.rejected,
                    clamped_commands=r.clamped,
                    comm_errors=r.arm.comm_errors,
                    bus_tx_bytes=r.arm.bytes_tx,
                    bus_rx_bytes=r.arm.bytes_rx,
                    servo_errors=tuple(int(e) for e in r.servo_errors),
                    servo_temperature=None if st is None else tuple(map(float, st.temperature)),
                    servo_voltage=None if st is None else tuple(map(float, st.voltage)),
                    link=dataclasses.replace(r.base.stats),
                    deframer=dataclasses.replace(r.base.deframer.stats),
                    frame_errors=r.base.frame_errors,
                    host_boards=len(r.host.links),
                    telemetry_age=age,
                    board_faults=tel.faults if tel else 0,
                    supply_voltage=(tel.supply_mv / 1000.0) if tel else math.nan,
                    speed_setpoint=(float(r.base_setpoint[0]), float(r.base_setpoint[1])),
                    command_rtt_p50=r.rtt.quantile(0.5),
                    command_rtt_p99=r.rtt.quantile(0.99),
                    command_rtts=r.rtt.n,
                )
            )
        hosts = tuple(
            HostStatus(
                port=url,
                baud=next(r.p['base_baud'] for r in self.robots if r.p['base_port'] == url),
                boards=len(h.links),
                bytes_tx=h.bytes_tx,
                bytes_rx=h.bytes_rx,
            )
            for url, h in self.hosts.items()
        )
        return HwStatus(
            time=now,
            start_time=self.start_time,
            robots=tuple(robots),
            hosts=hosts,
            control_rate=self.control_rate,
            cycles=self.cycles,
            overruns=self.overruns,
            cycle_times=times,
            cycle_time_p99=self._cycle_hist.quantile(0.99),
            fault=self.fault,
            fault_robot=self.fault_robot,
            object=self._object_status(now),
        )

    def _object_status(self, now: float) -> ObjectStatus | None:
        if self.fk is None or not self.robots or self.robots[0].last_arm is None:
            return None
        lead = self.robots[0]
        q, qd, _ = lead.joint_arrays()
        ref = self.fk.estimate(lead.base_pose(now), q, qd)
        gaps = {}
        for r, fk in zip(self.robots[1:], self.fk_check, strict=True):
            arrays = r.joint_arrays()
            if arrays is None:
                continue
            est = fk.estimate(r.base_pose(now), arrays[0], arrays[1])
            gaps[r.name] = float(np.linalg.norm(est.position - ref.position))
        return ObjectStatus(lead.name, tuple(self.cfg.grasps[0]), gaps)
