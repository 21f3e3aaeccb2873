# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Device layer of the arm: MX-64T servos in torque control mode over dynamixel-sdk
(protocol 1.0), in joint units [rad, rad/s, N·m].

One bus cycle = one GroupSyncWrite of Goal Torque (71, 2 bytes) to every servo + one BULK_READ
of the block 36..69 (position, speed, load, voltage, temperature, …, current) from every servo.

dynamixel-sdk versions: 3.7.31 is the version this is written and tested against. From 3.8 the
protocol-1.0 GroupBulkRead path passes an extra ``fast_option`` argument the protocol-1.0
handler does not take. We build the BULK_READ with ``GroupBulkRead.txPacket`` and read each
status with ``Protocol1PacketHandler.readRx`` (which also hands us the error byte, which
``GroupBulkRead.rxPacket`` drops); a version other than 3.7.x raises SdkVersionError at
construction, and a TypeError from the SDK's call chain is turned into one too.
"""

import importlib.metadata
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from dynamixel_sdk import COMM_SUCCESS, GroupBulkRead, GroupSyncWrite, PacketHandler

from mmr_hw import dxl_protocol as dp
from mmr_hw import mx64
from mmr_hw.errors import (
    ConfigError,
    DynamixelCommError,
    SdkVersionError,
    TransportError,
)
from mmr_hw.transport import PORT_ERRORS, SDK_LATENCY_MS, UrlPortHandler

SUPPORTED_SDK = '3.7.'


def check_sdk_version() -> str:
    """The installed dynamixel-sdk version; SdkVersionError when it is not 3.7.x."""
    version = importlib.metadata.version('dynamixel-sdk')
    if not version.startswith(SUPPORTED_SDK):
        raise SdkVersionError(
            f'dynamixel-sdk {version} is installed; mmr_hw needs 3.7.x (3.7.31 pinned): from 3.8 '
            'the protocol-1.0 GroupBulkRead passes a fast_option argument the protocol-1.0 '
            'handler does not take. Install dynamixel-sdk==3.7.31.'
        )
    return version


#: Attempts of each torque-off write of :meth:`DynamixelBus.disable`.
STOP_TRIES = 3
#: Tries of each start-up read and write (:meth:`DynamixelBus.open`,
#: :meth:`~DynamixelBus.enable_torque_mode`), waiting START_RETRY_WAIT × k [s] after the k-th
#: failure: a servo (or an emulator on a loaded host: CI31 lost three reads of one servo in a
#: row) answering after the SDK's packet timeout is not a missing servo; the next request
#: clears the late bytes from the port first. At most 0.05 × (1 + 2 + 3 + 4) = 0.5 s per value.
START_TRIES = 5
START_RETRY_WAIT = 0.05


@dataclass
class ArmState:
    """One bulk read, per joint in bus order; shapes (m,)."""

    position: np.ndarray  # [rad]
    velocity: np.ndarray  # [rad/s]
    effort: np.ndarray  # [N·m] from Current (68) · k_t
    load: np.ndarray  # [-] Present Load, fraction of max torque, signed in joint sense
    voltage: np.ndarray  # [V]
    temperature: np.ndarray  # [°C]
    error: np.ndarray  # [-] status error byte per servo (int)


def broadcast_torque_off(ph: PacketHandler, port) -> list[str]:
    """The torque-off sequence (:data:`mmr_hw.mx64.TORQUE_OFF`) written to the broadcast id
    254: every servo on the bus, no status packet to wait for (so a bus that does not answer
    costs no timeout). Returns what the SDK refused; an OSError of the port is raised."""
    failed = []
    for what, (addr, size) in mx64.TORQUE_OFF:
        fn = ph.write2ByteTxOnly if size == 2 else ph.write1ByteTxOnly
        result = fn(port, dp.BROADCAST_ID, addr, 0)
        if result != COMM_SUCCESS:
            failed.append(f'{what}: {ph.getTxRxResult(result)}')
    return failed


class DynamixelBus:
    """MX-64T servos on one protocol-1.0 bus.

    Parameters
    ----------
    port : str
        Serial URL (device path, pty, ``socket://``).
    baudrate : int
        [baud], 1 000 000 on the lab robots.
    ids : sequence of int, (m,)
        Servo ids in joint order (joint_1 … joint_m).
    directions : sequence of ±1, (m,)
        Servo CCW → joint positive (+1) or negative (−1).
    zero_rad : sequence of float, (m,)
        Servo angle [rad] (0..2π, 4096 ticks/rev) at which the joint angle is zero.
    torque_per_amp : float
        k_t [N·m/A], see ``mx64``.
    torque_limits : sequence of float, (m,)
        |τ| clamp per joint [N·m], at most what Goal Torque can express.
    """

    def __init__(
        self,
        port: str,
        baudrate: int,
        ids,
        directions,
        zero_rad,
        torque_per_amp: float,
        torque_limits,
        latency_ms: float = SDK_LATENCY_MS,
    ) -> None:
        check_sdk_version()
        self.ids = [int(i) for i in ids]
        m = len(self.ids)
        if m == 0 or len(set(self.ids)) != m or not all(0 <= i <= 252 for i in self.ids):
            raise ConfigError(f'servo_ids={self.ids}: need distinct ids in 0..252')
        self.directions = np.asarray(directions, dtype=int)
        self.zero_rad = np.asarray(zero_rad, dtype=float)
        self.torque_limits = np.asarray(torque_limits, dtype=float)
        for name, arr in (
            ('servo_directions', self.directions),
            ('joint_offsets', self.zero_rad),
            ('arm_torque_limits', self.torque_limits),
        ):
            if arr.shape != (m,):
                raise ConfigError(f'{name} has {arr.size} entries, servo_ids has {m}')
        if not np.all(np.abs(self.directions) == 1):
            raise ConfigError(f'servo_directions={self.directions.tolist()}: each must be +1 or -1')
        if torque_per_amp <= 0.0:
            raise ConfigError(f'servo_torque_per_amp={torque_per_amp}: must be > 0 [N·m/A]')
        self.torque_per_amp = float(torque_per_amp)
        tmax = mx64.max_torque(self.torque_per_amp)
        if np.any(self.torque_limits <= 0.0) or np.any(self.torque_limits > tmax + 1e-9):
            raise ConfigError(
                f'arm_torque_limits={self.torque_limits.tolist()}: each must be in '
                f'(0, {tmax:.3f}] N·m (Goal Torque 1023 · 4.5 mA · k_t)'
            )
        if not latency_ms > 0.0:
            raise ConfigError(f'dynamixel_latency={latency_ms}: must be > 0 [ms]')
        self._port = UrlPortHandler(port, latency_ms)
        self._port.baudrate = int(baudrate)
        self._ph = PacketHandler(1.0)
        self._sync = GroupSyncWrite(self._port, self._ph, mx64.GOAL_TORQUE[0], mx64.GOAL_TORQUE[1])
        self._bulk = GroupBulkRead(self._port, self._ph)
        for i in self.ids:
            self._bulk.addParam(i, mx64.STATE_BLOCK[0], mx64.STATE_BLOCK[1])
        self.bytes_tx = 0
        self.bytes_rx = 0
        self.comm_errors = 0
        self.is_open = False

    # -- transport ---------------------------------------------------------------------------
    def open(self, attempts: int = START_TRIES) -> None:
        """Open the port and ping every servo (DynamixelCommError names a silent one).

        Each servo's model number is read up to ``attempts`` times, as the start-up writes
        (:meth:`enable_torque_mode`): one lost status packet is not a missing servo.
        """
        self._port.setupPort(0)
        self.is_open = True
        for i in self.ids:
            for k in range(attempts):
                try:
                    model = self._call(self._ph.read2ByteTxRx, i, mx64.MODEL_NUMBER[0])
                    break
                except DynamixelCommError:
                    if k == attempts - 1:
                        raise
                    time.sleep(START_RETRY_WAIT * (k + 1))
            if model != mx64.MODEL_NUMBER_MX64:
                raise DynamixelCommError(
                    f'servo {i}: model number {model}, expected MX-64 ({mx64.MODEL_NUMBER_MX64})'
                )

    def close(self) -> None:
        if self.is_open:
            try:
                self._port.closePort()
            except PORT_ERRORS:
                pass
            self.is_open = False

    def _call(self, fn, *args):
        """One SDK TxRx call; COMM failures → DynamixelCommError, port loss → TransportError.

        Returns the data value (reads) or None (writes). Error bits are returned through
        ``last_error``.
        """
        try:
            res = fn(self._port, *args)
        except PORT_ERRORS as exc:
            self._port.is_using = False
            raise TransportError(f'dynamixel port {self._port.port_name!r} lost: {exc}') from exc
        except TypeError as exc:
            self._port.is_using = False
            raise SdkVersionError(f'dynamixel-sdk call {fn.__name__} failed: {exc}') from exc
        if len(res) == 3:
            value, result, error = res
        else:
            value, (result, error) = None, res
        self.last_error = error
        if result != COMM_SUCCESS:
            self.comm_errors += 1
            raise DynamixelCommError(f'{fn.__name__}{args[:2]}: {self._ph.getTxRxResult(result)}')
        return value

    # -- modes -------------------------------------------------------------------------------
    def enable_torque_mode(self, attempts: int = START_TRIES) -> None:
        """Goal Torque 0, Torque Control Mode Enable (70) = 1, Torque Enable (24) = 1.

        Each write is tried up to ``attempts`` times: a status packet lost once at start-up (bus
        noise, or a servo — or an emulator on a busy host — answering after the SDK's packet
        timeout) is not a dead bus; writing the same value again is harmless. Lost packets
        count in ``comm_errors``; the last failure is raised.
        """
        for i in self.ids:
            for addr, size, value in (
                (mx64.GOAL_TORQUE[0], 2, 0),
                (mx64.TORQUE_CONTROL_MODE_ENABLE[0], 1, 1),
                (mx64.TORQUE_ENABLE[0], 1, 1),
            ):
                fn = self._ph.write2ByteTxRx if size == 2 else self._ph.write1ByteTxRx
                for k in range(attempts):
                    try:
                        self._call(fn, i, addr, value)
                        break
                    except DynamixelCommError:
                        if k == attempts - 1:
                            raise
                        time.sleep(START_RETRY_WAIT * (k + 1))

    def broadcast_disable(self) -> list[str]:
        """:func:`broadcast_torque_off` on this bus: no answer awaited; returns the failures."""
        if not self.is_open:
            return [f'port {self._port.port_name!r} not open']
        self._port.is_using = False
        try:
            return broadcast_torque_off(self._ph, self._port)
        except PORT_ERRORS as exc:
            return [f'dynamixel port {self._port.port_name!r}: {exc}']

    def disable(self, progress: Callable[[], object] | None = None) -> list[str]:
        """Torque off on every servo: :data:`mmr_hw.mx64.TORQUE_OFF`, servo by servo.

        Best effort: each write is tried up to :data:`STOP_TRIES` times (a status packet lost
        once is not a servo left on), every servo even when one fails; returns the failures
        (empty = all servos acknowledged). ``progress`` is called before every write: each
        unanswered one waits the SDK's packet timeout, so the whole sequence can outlast the
        guardian's freeze timeout while the node is anything but frozen (the hw node beats its
        heartbeat there).
        """
        failures = []
        if not self.is_open:
            return [f'port {self._port.port_name!r} not open']
        # A signal that interrupted an SDK call leaves the port marked busy (COMM_PORT_BUSY on
        # every later call); the caller owns the bus now.
        self._port.is_using = False
        for i in self.ids:
            for _, (addr, size) in mx64.TORQUE_OFF:
                fn = self._ph.write2ByteTxRx if size == 2 else self._ph.write1ByteTxRx
                for attempt in range(STOP_TRIES):
                    if progress is not None:
                        progress()
                    try:
                        self._call(fn, i, addr, 0)
                        break
                    except DynamixelCommError as exc:  # a lost status packet: write again
                        if attempt == STOP_TRIES - 1:
                            failures.append(f'servo {i} addr {addr}: {exc}')
                    except TransportError as exc:
                        failures.append(f'servo {i} addr {addr}: {exc}')
                        return failures
        return failures

    # -- cycle -------------------------------------------------------------------------------
    def write_torques(self, tau: np.ndarray) -> int:
        """Sync-write Goal Torque for joint torques ``tau`` (m,) [N·m]; returns how many were
        clamped to ``torque_limits``."""
        tau = np.asarray(tau, dtype=float)
        clamped = np.clip(tau, -self.torque_limits, self.torque_limits)
        self._sync.clearParam()
        for k, i in enumerate(self.ids):
            v = mx64.torque_to_goal(clamped[k], int(self.directions[k]), self.torque_per_amp)
            self._sync.addParam(i, [v & 0xFF, v >> 8])
        try:
            result = self._sync.txPacket()
        except PORT_ERRORS as exc:
            self._port.is_using = False
            raise TransportError(f'dynamixel port {self._port.port_name!r} lost: {exc}') from exc
        if result != COMM_SUCCESS:
            self.comm_errors += 1
            raise DynamixelCommError(f'sync write: {self._ph.getTxRxResult(result)}')
        self.bytes_tx += 8 + 3 * len(self.ids)
        return int(np.count_nonzero(clamped != tau))

    def read_state(self) -> ArmState:
        """BULK_READ of the state block of every servo → ArmState in joint units."""
        m = len(self.ids)
        start, length = mx64.STATE_BLOCK
        try:
            result = self._bulk.txPacket()
            if result != COMM_SUCCESS:
                self.comm_errors += 1
                raise DynamixelCommError(f'bulk read tx: {self._ph.getTxRxResult(result)}')
            self.bytes_tx += 7 + 3 * m
            blocks, errors = [], np.zeros(m, dtype=int)
            for k, i in enumerate(self.ids):
                data, result, error = self._ph.readRx(self._port, i, length)
                if result != COMM_SUCCESS:
                    self.comm_errors += 1
                    raise DynamixelCommError(
                        f'bulk read: servo {i}: {self._ph.getTxRxResult(result)}'
                    )
                blocks.append(bytes(data))
                errors[k] = error
                self.bytes_rx += 6 + length
        except PORT_ERRORS as exc:
            self._port.is_using = False
            raise TransportError(f'dynamixel port {self._port.port_name!r} lost: {exc}') from exc
        except TypeError as exc:
            self._port.is_using = False
            raise SdkVersionError(f'dynamixel-sdk bulk read failed: {exc}') from exc
        finally:
            self._port.is_using = False

        def word(b: bytes, addr: int) -> int:
            return b[addr - start] | (b[addr - start + 1] << 8)

        d = self.directions
        st = ArmState(
            np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m), errors
        )
        for k, b in enumerate(blocks):
            st.position[k] = mx64.ticks_to_rad(word(b, 36), int(d[k]), float(self.zero_rad[k]))
            st.velocity[k] = mx64.speed_to_rad_s(word(b, 38), int(d[k]))
            st.load[k] = d[k] * mx64.signed_from_bit10(word(b, 40)) * mx64.LOAD_UNIT
            st.voltage[k] = b[42 - start] * mx64.VOLTAGE_UNIT
            st.temperature[k] = b[43 - start]
            st.effort[k] = d[k] * mx64.current_to_amp(word(b, 68)) * self.torque_per_amp
        return st
