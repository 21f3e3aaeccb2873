# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Device layer of the platform: one robot's ATmega32 base board through the XBee link.

Speaks docs/hw_protocol.md: sends WheelCommand / Heartbeat / Config in 0x10 Transmit Requests
to the board's 64-bit address, reads Telemetry / Ack from 0x90 Receive Packets. Counts every
byte and every dropped frame; never raises on received bytes.
"""

import dataclasses
from dataclasses import dataclass

import serial

from mmr_hw import payload as pl
from mmr_hw import xbee
from mmr_hw.errors import PayloadError, TransportError, UnknownFrameError
from mmr_hw.transport import PORT_ERRORS


@dataclass
class LinkStats:
    bytes_tx: int = 0
    bytes_rx: int = 0
    frames_tx: int = 0
    payload_crc_errors: int = 0  # payload length/CRC bad
    unknown_payloads: int = 0
    foreign_frames: int = 0  # from another address, or not a Receive Packet
    telemetry: int = 0
    acks: int = 0


class BaseLink:
    """One board at ``address`` on the serial port ``port`` (an open pyserial object)."""

    def __init__(self, port: serial.SerialBase, address: int, escaped: bool) -> None:
        self.port = port
        self.address = address
        self.escaped = escaped
        self.deframer = xbee.Deframer(escaped)
        self.stats = LinkStats()
        self._seq = 0
        self._frame_id = 0

    def _send(self, msg: pl.Message, want_status: bool = False) -> int:
        self._seq = (self._seq + 1) & 0xFFFF
        msg = dataclasses.replace(msg, seq=self._seq)
        fid = 0
        if want_status:
            self._frame_id = self._frame_id % 255 + 1
            fid = self._frame_id
        frame = xbee.transmit_request(fid, self.address, pl.encode(msg), self.escaped)
        try:
            self.port.write(frame)
        except PORT_ERRORS as exc:
            raise TransportError(f'base link port {self.port.name!r} lost: {exc}') from exc
        self.stats.bytes_tx += len(frame)
        self.stats.frames_tx += 1
        return self._seq

    def send_wheels(self, speed_right: float, speed_left: float, enable: bool) -> int:
        """Wheel speed setpoints [rad/s]; returns the sequence number used."""
        return self._send(pl.WheelCommand(0, enable, speed_right, speed_left))

    def send_heartbeat(self, host_time_ms: int) -> int:
        return self._send(pl.Heartbeat(0, host_time_ms & 0xFFFFFFFF))

    def send_config(
        self, telemetry_period_ms: int, watchdog_ms: int, kp: float, ki: float, max_speed: float
    ) -> int:
        return self._send(
            pl.Config(0, telemetry_period_ms, watchdog_ms, kp, ki, max_speed), want_status=True
        )

    def poll(self) -> list[pl.Telemetry | pl.Ack]:
        """Read what is waiting (non-blocking) and return decoded messages from our board."""
        try:
            n = self.port.in_waiting
            data = self.port.read(n) if n else b''
        except PORT_ERRORS as exc:
            raise TransportError(f'base link port {self.port.name!r} lost: {exc}') from exc
        if not data:
            return []
        self.stats.bytes_rx += len(data)
        out = []
        for pkt in self.deframer.feed(data):
            if pkt.get_frame_type_value() != xbee.RECEIVE_PACKET:
                if pkt.get_frame_type_value() != xbee.TRANSMIT_STATUS:
                    self.stats.foreign_frames += 1
                continue
            if xbee.addr64_int(pkt.x64bit_source_addr) != self.address:
                self.stats.foreign_frames += 1
                continue
            try:
                msg = pl.decode(bytes(pkt.rf_data or b''))
            except PayloadError:
                self.stats.payload_crc_errors += 1
                continue
            except UnknownFrameError:
                self.stats.unknown_payloads += 1
                continue
            if isinstance(msg, pl.Telemetry):
                self.stats.telemetry += 1
                out.append(msg)
            elif isinstance(msg, pl.Ack):
                self.stats.acks += 1
                out.append(msg)
            else:
                self.stats.unknown_payloads += 1
        return out

    @property
    def frame_errors(self) -> int:
        """All frames dropped so far: XBee framing + payload [-]."""
        return (
            self.deframer.stats.errors + self.stats.payload_crc_errors + self.stats.unknown_payloads
        )
