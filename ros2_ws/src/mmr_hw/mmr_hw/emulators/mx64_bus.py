# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""An emulated bus of MX-64T servos speaking Dynamixel protocol 1.0.

Instructions: PING, READ, WRITE, SYNC_WRITE, BULK_READ (status return level 2, return delay 0).
Control table: the subset in ``mmr_hw.mx64`` (74 bytes, little-endian words).

Dynamics per servo (output shaft, joint unloaded): ``J q̈ = τ − b q̇ − τ_c tanh(q̇/0.01)`` with
``τ = k_t · I`` in torque control mode (70 = 1, Goal Torque 71: 4.5 mA/unit, bit 10 = CW; the
servo's current loop is taken as ideal), a PD hold on Goal Position (30) in position mode and
τ = 0 with Torque Enable (24) = 0. Present Current (68) = 2048 + I/4.5 mA, Present Load (40) =
τ/stall torque in 0.1 %.

Faults: ``set_error(id, bits)`` puts error bits in that servo's status packets; overload or
overheating also switch its torque off (the MX-64 alarm shutdown) until ``clear_error``.
``drop_next`` / ``corrupt_next`` lose or damage the next status packets.
"""

import argparse
import math
import struct
import time

import numpy as np

from mmr_hw import dxl_protocol as dp
from mmr_hw import mx64

#: ``dynamixel_latency`` for a host that talks to this emulator from the same process [ms]: it
#: answers from a Python thread beside the SDK's polling and, in the suite, beside whole graphs,
#: so on a loaded machine later than the 34 ms the SDK's 16 ms latency allows a status packet
#: ("There is no status packet!", CI18, CI22). A servo on a real bus answers within its return
#: delay.
HOST_LATENCY_MS = 50.0


class Servo:
    def __init__(
        self, dxl_id: int, inertia: float, damping: float, coulomb: float, q0: float
    ) -> None:
        self.table = bytearray(mx64.CONTROL_TABLE_SIZE)
        struct.pack_into('<H', self.table, 0, mx64.MODEL_NUMBER_MX64)
        self.table[2] = 39  # firmware version
        self.table[3] = dxl_id
        self.table[4] = 1  # baud 1 Mbps
        self.table[16] = 2  # status return level
        struct.pack_into('<H', self.table, 68, mx64.CURRENT_ZERO)
        self.table[42] = 120  # 12.0 V
        self.table[43] = 40  # °C
        self.inertia, self.damping, self.coulomb = inertia, damping, coulomb
        self.q = q0  # servo angle [rad], CCW +, continuous
        self.dq = 0.0
        struct.pack_into('<H', self.table, 30, round(q0 / (2 * math.pi) * 4096) % 4096)
        self.error = 0
        self.tau = 0.0
        self.stale = False  # present values behind the shaft's state (follow)
        self._update_present()

    def word(self, addr: int) -> int:
        return self.table[addr] | (self.table[addr + 1] << 8)

    def torque(self) -> float:
        if not self.table[24] and not self.table[70] or self.error & mx64.SHUTDOWN_ERRORS:
            return 0.0
        if self.table[70]:
            current = mx64.signed_from_bit10(self.word(71)) * mx64.CURRENT_UNIT
            return mx64.TORQUE_PER_AMP * current
        goal = self.word(30) * 2 * math.pi / 4096
        tau = 20.0 * (goal - self.q) - 1.0 * self.dq
        return max(-mx64.STALL_TORQUE, min(mx64.STALL_TORQUE, tau))

    def step(self, dt: float) -> None:
        self.tau = self.torque()
        acc = (
            self.tau - self.damping * self.dq - self.coulomb * math.tanh(self.dq / 0.01)
        ) / self.inertia
        self.dq += acc * dt
        self.q += self.dq * dt
        self._update_present()

    def follow(self, q: float, dq: float, tau: float) -> None:
        """Take the shaft's angle [rad], rate [rad/s] and the torque it gave [N·m] from outside
        (the twin's physics) instead of :meth:`step`; the control table follows when read."""
        self.q, self.dq, self.tau = q, dq, tau
        self.stale = True

    def fresh_table(self) -> bytearray:
        """The control table with the present values of the shaft."""
        if self.stale:
            self._update_present()
        return self.table

    def _update_present(self) -> None:
        self.stale = False
        t = self.table
        struct.pack_into('<H', t, 36, round(self.q * 4096 / (2 * math.pi)) % 4096)
        struct.pack_into('<H', t, 38, mx64.bit10_from_signed(round(self.dq / mx64.SPEED_UNIT)))
        struct.pack_into(
            '<H',
            t,
            40,
            mx64.bit10_from_signed(round(self.tau / mx64.STALL_TORQUE / mx64.LOAD_UNIT)),
        )
        amp = self.tau / mx64.TORQUE_PER_AMP
        struct.pack_into(
            '<H', t, 68, max(0, min(4095, mx64.CURRENT_ZERO + round(amp / mx64.CURRENT_UNIT)))
        )

    def write(self, addr: int, data: bytes) -> int:
        """Write bytes; returns an error byte (ERR_RANGE outside the table)."""
        if addr + len(data) > mx64.CONTROL_TABLE_SIZE or addr < 3:
            return mx64.ERR_RANGE
        self.table[addr : addr + len(data)] = data
        if self.error & mx64.SHUTDOWN_ERRORS:
            self.table[24] = 0
        return 0


class MX64Bus:
    """Several MX-64T on one bus: the Device behind a PtyDevice.

    Parameters
    ----------
    ids : sequence of int
    inertia, damping, coulomb : float
        [kg·m²], [N·m·s/rad], [N·m] of every joint's model.
    q0 : sequence of float or None
        Initial servo angles [rad] (0..2π); default π (tick 2048).
    """

    def __init__(
        self, ids, inertia: float = 0.02, damping: float = 0.5, coulomb: float = 0.02, q0=None
    ) -> None:
        q0 = [math.pi] * len(ids) if q0 is None else list(q0)
        self.servos = {
            int(i): Servo(int(i), inertia, damping, coulomb, q)
            for i, q in zip(ids, q0, strict=True)
        }
        self.parser = dp.InstructionParser()
        self._last = None
        self._drop = 0
        self._corrupt = 0
        self.pulled = False
        self.instructions: list[dp.Instruction] = []
        #: Step each servo's own unloaded-joint model (False: the twin's physics moves them,
        #: :meth:`Servo.follow`).
        self.own_plant = True
        #: Called before an instruction is served (the twin brings the servos' shafts up to
        #: date there, instead of on every physics step).
        self.before_serve = None
        self.writes = 0  # instructions that may have changed a control table [-]

    # -- fault injection ---------------------------------------------------------------------
    def set_error(self, dxl_id: int, bits: int) -> None:
        self.writes += 1
        s = self.servos[dxl_id]
        s.error |= bits
        if bits & mx64.SHUTDOWN_ERRORS:
            s.table[24] = 0

    def clear_error(self, dxl_id: int) -> None:
        self.writes += 1
        self.servos[dxl_id].error = 0

    def drop_next(self, n: int = 1) -> None:
        self._drop += n

    def pull_cable(self) -> None:
        """The bus cable pulled between the adapter and the servos: nothing reaches them and
        nothing comes back (the servos keep what they were last told) until :meth:`plug_cable`."""
        self.pulled = True

    def plug_cable(self) -> None:
        self.pulled = False
        self.parser = dp.InstructionParser()  # what was on the wire when it was pulled is lost

    def corrupt_next(self, n: int = 1) -> None:
        self._corrupt += n

    # -- Device ------------------------------------------------------------------------------
    def _status(self, dxl_id: int, error: int, params: bytes = b'') -> bytes:
        pkt = dp.status_packet(dxl_id, error | self.servos[dxl_id].error, params)
        if self._drop:
            self._drop -= 1
            return b''
        if self._corrupt:
            self._corrupt -= 1
            pkt = pkt[:-1] + bytes(((pkt[-1] + 1) & 0xFF,))
        return pkt

    def on_bytes(self, data: bytes, now: float) -> bytes:
        if self.pulled:
            return b''
        out = bytearray()
        for ins in self.parser.feed(data):
            self.instructions.append(ins)
            if self.before_serve is not None:
                self.before_serve()
            if ins.inst in (dp.WRITE, dp.SYNC_WRITE):
                self.writes += 1
            out += self.handle(ins)
        return bytes(out)

    def handle(self, ins: dp.Instruction) -> bytes:
        if ins.inst == dp.SYNC_WRITE and ins.dxl_id == dp.BROADCAST_ID:
            try:
                addr, _, items = dp.parse_sync_write(ins.params)
            except dp.ProtocolError:
                return b''
            for i, d in items.items():
                if i in self.servos:
                    self.servos[i].write(addr, d)
            return b''
        if ins.inst == dp.BULK_READ and ins.dxl_id == dp.BROADCAST_ID:
            try:
                items = dp.parse_bulk_read(ins.params)
            except dp.ProtocolError:
                return b''
            out = bytearray()
            for i, addr, length in items:
                s = self.servos.get(i)
                if s is None:
                    break  # the next servo waits for this one's status: the chain stops
                if addr + length > mx64.CONTROL_TABLE_SIZE:
                    out += self._status(i, mx64.ERR_RANGE)
                else:
                    out += self._status(i, 0, bytes(s.fresh_table()[addr : addr + length]))
            return bytes(out)
        if ins.dxl_id == dp.BROADCAST_ID and ins.inst == dp.WRITE and len(ins.params) >= 1:
            for s in self.servos.values():
                s.write(ins.params[0], ins.params[1:])
            return b''
        s = self.servos.get(ins.dxl_id)
        if s is None:
            return b''
        if ins.inst == dp.PING:
            return self._status(ins.dxl_id, 0)
        if ins.inst == dp.READ and len(ins.params) == 2:
            addr, length = ins.params
            if addr + length > mx64.CONTROL_TABLE_SIZE:
                return self._status(ins.dxl_id, mx64.ERR_RANGE)
            return self._status(ins.dxl_id, 0, bytes(s.fresh_table()[addr : addr + length]))
        if ins.inst == dp.WRITE and len(ins.params) >= 2:
            return self._status(ins.dxl_id, s.write(ins.params[0], ins.params[1:]))
        return self._status(ins.dxl_id, mx64.ERR_INSTRUCTION)

    def on_tick(self, now: float) -> bytes:
        if not self.own_plant:
            return b''
        if self._last is None:
            self._last = now
        dt = now - self._last
        self._last = now
        # Substeps of at most 1 ms keep the explicit integration well inside its stability
        # bound (J/b = 0.04 s with the defaults).
        n = max(1, min(100, math.ceil(dt / 0.001)))
        for s in self.servos.values():
            for _ in range(n):
                s.step(dt / n)
        return b''

    def positions(self) -> np.ndarray:
        """Servo angles [rad] (continuous), in id order."""
        return np.array([self.servos[i].q for i in sorted(self.servos)])


def main(argv=None) -> None:
    from mmr_hw.emulators.pty_device import PtyDevice

    ap = argparse.ArgumentParser(description='Emulated MX-64T bus (protocol 1.0) on a pty.')
    ap.add_argument(
        '--port',
        default='/tmp/mmr_dxl',
        help='symlink to create for the pty slave (open this from the hw node)',
    )
    ap.add_argument('--ids', type=int, nargs='+', default=[1, 2, 3, 4], help='servo ids')
    args = ap.parse_args(argv)
    dev = PtyDevice(MX64Bus(args.ids), link=args.port).start()
    print(f'MX-64T bus ids {args.ids} on {dev.port} (link {args.port}); Ctrl-C to stop', flush=True)
    try:
        while dev.error is None:
            time.sleep(0.2)
        raise SystemExit(f'emulator stopped: {dev.error}')
    except KeyboardInterrupt:
        pass
    finally:
        dev.close()


if __name__ == '__main__':
    main()
