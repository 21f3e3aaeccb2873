# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""An emulated host XBee radio with ATmega32 base boards behind it (docs/hw_protocol.md).

The host writes 0x10 Transmit Requests to a board's 64-bit address; the board with that
address decodes our payload and answers through 0x90 Receive Packets (and a 0x8B Transmit
Status when the request's frame id is not 0).

Each board runs a PI loop on the wheel speed setpoint (thesis Ch. 3.5: a low-level PI per
motor) at 1 kHz over a DC-motor model of the HN-GH12-2217Y (12 V, 200 rpm at the 30:1 output):
``J ω̇_m = k (V d − k ω_m)/R − b ω_m``, ``ω_wheel = ω_m / 30``, the E4P-100 encoder on the motor
shaft giving 400 counts/rev (100 CPR × 4). Motor constants: k = 12 V / (6000 rpm) =
0.0191 V·s/rad (no-load speed 200 rpm × 30), R = 3 Ω, J = 1e-5 kg·m² (rotor + reflected
wheel and platform share), b = 1e-6 N·m·s/rad. These are a plausible model, not an
identification of the lab motors.

Faults: ``drop_next``, ``corrupt_next`` (bad XBee checksum), ``corrupt_payload_next`` (good
XBee checksum, bad payload CRC), ``truncate_next``, ``inject`` (raw bytes), ``set_supply``.
"""

import argparse
import math
import time
from dataclasses import dataclass

from mmr_hw import payload as pl
from mmr_hw import xbee
from mmr_hw.emulators.radio_link import RadioLink

GEAR = 30.0
COUNTS_PER_MOTOR_REV = 400
K_MOTOR = 12.0 / (200.0 * GEAR * 2.0 * math.pi / 60.0)  # [V·s/rad] = [N·m/A]
R_MOTOR = 3.0  # [Ω]
J_MOTOR = 1e-5  # [kg·m²]
B_MOTOR = 1e-6  # [N·m·s/rad]
UNDERVOLTAGE_MV = 10500


@dataclass
class Wheel:
    speed_sp: float = 0.0  # [rad/s] wheel
    omega_m: float = 0.0  # [rad/s] motor
    theta_m: float = 0.0  # [rad] motor
    integ: float = 0.0  # [rad] ∫ speed error
    duty: float = 0.0  # [-] −1..1

    def control(self, dt: float, kp: float, ki: float, enabled: bool) -> None:
        """The board's PI on the wheel speed from the encoder (``omega_m``): the duty cycle."""
        if enabled:
            err = self.speed_sp - self.omega_m / GEAR
            u = kp * err + ki * (self.integ + err * dt)
            if -1.0 < u < 1.0:  # conditional integration: anti-windup
                self.integ += err * dt
            self.duty = max(-1.0, min(1.0, u))
        else:
            self.duty, self.integ = 0.0, 0.0

    def plant(self, dt: float, supply: float) -> None:
        """This emulator's own motor and wheel, unloaded (the twin drives a physics wheel
        instead: ``Board.own_plant``)."""
        current = (supply * self.duty - K_MOTOR * self.omega_m) / R_MOTOR
        self.omega_m += dt * (K_MOTOR * current - B_MOTOR * self.omega_m) / J_MOTOR
        self.theta_m += dt * self.omega_m

    @property
    def counts(self) -> int:
        return math.floor(self.theta_m * COUNTS_PER_MOTOR_REV / (2.0 * math.pi))


class Board:
    """One ATmega32 base board (right, left wheel)."""

    def __init__(self, address: int, source16: int) -> None:
        self.address, self.source16 = address, source16
        self.right, self.left = Wheel(), Wheel()
        self.enabled = False
        self.kp, self.ki = 0.05, 0.5  # [duty/(rad/s)], [duty/rad]
        self.max_speed = 20.0  # [rad/s]
        self.telemetry_period_ms = 0
        self.watchdog_ms = 250
        self.supply_mv = 12000
        self.time_ms = 0.0
        self.last_rx_ms = -1e9
        self.cmd_seq = 0
        self.seq = 0
        self.bad_payload = False
        self.watchdog_tripped = True
        self.next_telemetry_ms = 0.0
        self.commands: list[pl.WheelCommand] = []
        #: Step the emulator's own motor model (False: something else sets each wheel's
        #: ``omega_m``/``theta_m`` and takes its ``duty``: the twin's physics).
        self.own_plant = True

    def faults(self) -> int:
        f = pl.FAULT_WATCHDOG if self.watchdog_tripped else 0
        if self.supply_mv < UNDERVOLTAGE_MV:
            f |= pl.FAULT_UNDERVOLTAGE
        if self.bad_payload:
            f |= pl.FAULT_BAD_PAYLOAD
        return f

    def telemetry(self) -> bytes:
        self.seq = (self.seq + 1) & 0xFFFF
        msg = pl.Telemetry(
            self.seq,
            self.cmd_seq,
            int(self.time_ms) & 0xFFFFFFFF,
            _i32(self.right.counts),
            _i32(self.left.counts),
            self.supply_mv,
            round(self.right.duty * 127),
            round(self.left.duty * 127),
            self.faults(),
        )
        self.bad_payload = False
        return pl.encode(msg)

    def receive(self, data: bytes) -> list[bytes]:
        """Handle one RF payload; return payloads to send back."""
        try:
            msg = pl.decode(data)
        except pl.PayloadError:
            self.bad_payload = True
            return []
        except pl.UnknownFrameError:
            return []
        self.last_rx_ms = self.time_ms
        if isinstance(msg, pl.WheelCommand):
            self.commands.append(msg)
            self.watchdog_tripped = False
            self.enabled = msg.enable
            lim = self.max_speed
            self.right.speed_sp = max(-lim, min(lim, msg.speed_right))
            self.left.speed_sp = max(-lim, min(lim, msg.speed_left))
            self.cmd_seq = msg.seq
            return [self.telemetry()] if self.telemetry_period_ms == 0 else []
        if isinstance(msg, pl.Heartbeat):
            return []
        if isinstance(msg, pl.Config):
            ok = msg.watchdog_ms >= 20 and msg.max_speed > 0.0
            if ok:
                self.telemetry_period_ms = msg.telemetry_period_ms
                self.watchdog_ms = msg.watchdog_ms
                self.kp, self.ki, self.max_speed = msg.kp, msg.ki, msg.max_speed
            self.seq = (self.seq + 1) & 0xFFFF
            return [
                pl.encode(
                    pl.Ack(self.seq, pl.CONFIG, msg.seq, pl.ACK_OK if ok else pl.ACK_BAD_VALUE)
                )
            ]
        return []

    def step(self, dt: float) -> list[bytes]:
        self.time_ms += dt * 1000.0
        if self.time_ms - self.last_rx_ms > self.watchdog_ms:
            if not self.watchdog_tripped:
                self.watchdog_tripped = True
            self.enabled = False
            self.right.speed_sp = self.left.speed_sp = 0.0
        supply = self.supply_mv / 1000.0
        for w in (self.right, self.left):
            w.control(dt, self.kp, self.ki, self.enabled)
            if self.own_plant:
                w.plant(dt, supply)
        if self.telemetry_period_ms and self.time_ms >= self.next_telemetry_ms:
            self.next_telemetry_ms = self.time_ms + self.telemetry_period_ms
            return [self.telemetry()]
        return []


def _i32(v: int) -> int:
    return (v + (1 << 31)) % (1 << 32) - (1 << 31)


class BaseRadio:
    """The host-side XBee with boards behind it: the Device behind a PtyDevice.

    Parameters
    ----------
    addresses : sequence of int
        64-bit XBee addresses of the boards.
    escaped : bool
        API mode 2 (True) or 1.
    link : RadioLink, optional
        The air between the host radio and the boards (rate, latency, loss: the twin); None:
        every frame arrives at once.
    """

    def __init__(self, addresses, escaped: bool, link: RadioLink | None = None) -> None:
        self.escaped = escaped
        self.link = link
        self.boards = {int(a): Board(int(a), 0x1000 + k) for k, a in enumerate(addresses)}
        self.deframer = xbee.Deframer(escaped)
        self._last = None
        self._drop = self._corrupt = self._corrupt_payload = self._truncate = 0
        self._inject = bytearray()
        self.gone = False
        #: Through a link: each wheel command's age at its board, from the ``now`` its frame came
        #: off the host port (``on_bytes``) to that of its delivery (``arrived``) [s].
        self.command_ages: list[float] = []
        #: Reply frames sent with a fault applied, by kind (drop, corrupt, ...) [-].
        self.faulted = {'drop': 0, 'corrupt': 0, 'corrupt_payload': 0, 'truncate': 0}

    # -- fault injection ---------------------------------------------------------------------
    def drop_next(self, n: int = 1) -> None:
        self._drop += n

    def corrupt_next(self, n: int = 1) -> None:
        self._corrupt += n

    def corrupt_payload_next(self, n: int = 1) -> None:
        self._corrupt_payload += n

    def truncate_next(self, n: int = 1) -> None:
        self._truncate += n

    def out_of_range(self, gone: bool = True) -> None:
        """The radio link lost (``gone``) or back: while lost, nothing reaches the boards and
        nothing comes back; the boards go on (their own watchdog stops the motors)."""
        self.gone = gone

    def inject(self, data: bytes) -> None:
        self._inject += data

    def set_supply(self, mv: int) -> None:
        for b in self.boards.values():
            b.supply_mv = mv

    # -- Device ------------------------------------------------------------------------------
    def _frame(self, board: Board, data: bytes) -> bytes:
        """One reply frame; at most one pending fault is applied to it, in the order drop,
        corrupt (XBee checksum), corrupt payload (CRC), truncate."""
        fault = next(
            (f for f in ('_drop', '_corrupt', '_corrupt_payload', '_truncate') if getattr(self, f)),
            None,
        )
        if fault:
            setattr(self, fault, getattr(self, fault) - 1)
            self.faulted[fault[1:]] += 1
        if fault == '_drop':
            return b''
        if fault == '_corrupt_payload':
            data = data[:-1] + bytes(((data[-1] ^ 0x5A),))
        frame = xbee.receive_packet(board.address, board.source16, data, self.escaped)
        if fault == '_corrupt':
            # Flip one bit of a byte in the middle that is no framing byte either way.
            k = len(frame) // 2
            while frame[k] in (0x7E, 0x7D, 0x11, 0x13) or frame[k] ^ 0x04 in (
                0x7E,
                0x7D,
                0x11,
                0x13,
            ):
                k += 1
            frame = frame[:k] + bytes((frame[k] ^ 0x04,)) + frame[k + 1 :]
        elif fault == '_truncate':
            frame = frame[: len(frame) // 2]
        return frame

    def on_bytes(self, data: bytes, now: float) -> bytes:
        if self.gone:
            return b''
        out = bytearray()
        for pkt in self.deframer.feed(data):
            if pkt.get_frame_type_value() != xbee.TRANSMIT_REQUEST:
                continue
            if self.link is None:
                out += self._deliver(pkt, now)[0]
            else:
                self.link.send(now, len(pkt.rf_data or b''), ('up', pkt, now))
        return bytes(out)

    def _deliver(self, pkt, now: float) -> tuple[bytes, bool]:
        """A Transmit Request at its board: its Transmit Status and the frames of the board's
        replies (through the air when there is a link), and whether the board took a wheel
        command from it."""
        board = self.boards.get(xbee.addr64_int(pkt.x64bit_dest_addr))
        if board is None:
            return b'', False
        out = bytearray()
        if pkt.frame_id:
            out += xbee.transmit_status(pkt.frame_id, board.source16, self.escaped)
        n = len(board.commands)
        for reply in board.receive(bytes(pkt.rf_data or b'')):
            out += self._reply(board, reply, now)
        return bytes(out), len(board.commands) > n

    def _reply(self, board: Board, data: bytes, now: float) -> bytes:
        if self.link is None:
            return self._frame(board, data)
        self.link.send(now, len(data), ('down', board, data))
        return b''

    def arrived(self, now: float) -> bytes:
        """What the air delivered by ``now``: requests to their boards (replies go back on the
        air), replies to the host (their frames)."""
        if self.link is None:
            return b''
        out = bytearray()
        for item in self.link.due(now):
            if self.gone:
                continue
            if item[0] == 'up':
                frames, wheels = self._deliver(item[1], now)
                out += frames
                if wheels:
                    self.command_ages.append(now - item[2])
            else:
                out += self._frame(item[1], item[2])
        return bytes(out)

    def on_tick(self, now: float) -> bytes:
        out = bytearray(self.injected())
        if self._last is None:
            self._last = now
        dt, self._last = now - self._last, now
        n = max(1, min(200, math.ceil(dt / 0.001)))
        for _ in range(n):
            out += self.step_boards(dt / n, now)
        out += self.arrived(now)
        return bytes(out)

    def injected(self) -> bytes:
        """The raw bytes :meth:`inject` queued (once)."""
        out = bytes(self._inject)
        self._inject.clear()
        return out

    def step_boards(self, dt: float, now: float) -> bytes:
        """Every board ``dt`` [s] on; the frames of what they send (telemetry at its period)."""
        out = bytearray()
        for board in self.boards.values():
            for reply in board.step(dt):
                if not self.gone:
                    out += self._reply(board, reply, now)
        return bytes(out)


def main(argv=None) -> None:
    from mmr_hw.emulators.pty_device import PtyDevice

    ap = argparse.ArgumentParser(description='Emulated host XBee + ATmega32 base boards on a pty.')
    ap.add_argument('--port', default='/tmp/mmr_base', help='symlink to create for the pty slave')
    ap.add_argument(
        '--addresses',
        nargs='+',
        default=['0x0013A20040000001'],
        help='64-bit XBee addresses of the boards (hex)',
    )
    ap.add_argument('--api-mode', type=int, choices=(1, 2), default=2, help='XBee API mode')
    args = ap.parse_args(argv)
    radio = BaseRadio([int(a, 16) for a in args.addresses], escaped=args.api_mode == 2)
    dev = PtyDevice(radio, link=args.port).start()
    print(
        f'base boards {args.addresses} (API {args.api_mode}) on {dev.port} '
        f'(link {args.port}); Ctrl-C to stop',
        flush=True,
    )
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
