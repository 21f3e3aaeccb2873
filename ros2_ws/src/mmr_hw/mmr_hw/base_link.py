# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Device layer of the platform: one robot's ATmega32 base board through the XBee link.

Speaks docs/hw_protocol.md: sends WheelCommand / Heartbeat / Config in 0x10 Transmit Requests
to the board's 64-bit address, reads Telemetry / Ack from 0x90 Receive Packets. Counts every
byte and every dropped frame; never raises on received bytes.

Several boards may sit behind one host radio (one serial port, one channel): an
:class:`XBeeHost` owns the port and its deframer and hands each Receive Packet to the
:class:`BaseLink` of its source address. A BaseLink made without a host gets a private one.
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
    bytes_tx: int = 0  # serial bytes of this board's frames, host -> radio
    bytes_rx: int = 0  # serial bytes of the frames from this board (escaped as on the line)
    frames_tx: int = 0
    payload_tx: int = 0  # RF payload bytes to this board (what goes on the air)
    payload_rx: int = 0  # RF payload bytes from this board
    payload_crc_errors: int = 0  # payload length/CRC bad
    unknown_payloads: int = 0
    foreign_frames: int = 0  # from another address, or not a Receive Packet
    telemetry: int = 0
    acks: int = 0


class XBeeHost:
    """The host XBee on the serial port ``port`` (an open pyserial object), API mode 1 or 2.

    Counts every byte of the port (``bytes_tx``, ``bytes_rx`` [B]); frames whose source is no
    attached board, and frame types we do not expect, are ``foreign_frames`` [-].
    """

    def __init__(self, port: serial.SerialBase, escaped: bool) -> None:
        self.port = port
        self.escaped = escaped
        self.deframer = xbee.Deframer(escaped)
        self.links: dict[int, BaseLink] = {}
        self.bytes_tx = 0
        self.bytes_rx = 0
        self.foreign_frames = 0

    def attach(self, link: 'BaseLink') -> None:
        if link.address in self.links:
            raise ValueError(f'board {link.address:#018x} is attached to this host already')
        self.links[link.address] = link

    def write(self, frame: bytes) -> None:
        try:
            self.port.write(frame)
        except PORT_ERRORS as exc:
            raise TransportError(f'base link port {self.port.name!r} lost: {exc}') from exc
        self.bytes_tx += len(frame)

    def poll(self) -> None:
        """Read what is waiting (non-blocking) and hand each frame to its board's link."""
        try:
            n = self.port.in_waiting
            data = self.port.read(n) if n else b''
        except PORT_ERRORS as exc:
            raise TransportError(f'base link port {self.port.name!r} lost: {exc}') from exc
        if not data:
            return
        self.bytes_rx += len(data)
        for pkt in self.deframer.feed(data):
            kind = pkt.get_frame_type_value()
            if kind != xbee.RECEIVE_PACKET:
                if kind != xbee.TRANSMIT_STATUS:
                    self._foreign()
                continue
            link = self.links.get(xbee.addr64_int(pkt.x64bit_source_addr))
            if link is None:
                self._foreign()
                continue
            link._receive(pkt)

    def _foreign(self) -> None:
        self.foreign_frames += 1
        for link in self.links.values():
            link.stats.foreign_frames += 1


class BaseLink:
    """One board at ``address`` behind ``host``, or alone on the serial port ``port``.

    Parameters
    ----------
    port : serial.SerialBase or None
        Open port of a private host radio; None when ``host`` is given.
    address : int
        The board's 64-bit XBee address.
    escaped : bool
        API mode 2 (True) or 1.
    host : XBeeHost, optional
        A host radio shared with other boards (then ``port`` is ignored).
    """

    def __init__(
        self,
        port: serial.SerialBase | None,
        address: int,
        escaped: bool,
        host: XBeeHost | None = None,
    ) -> None:
        self.host = host if host is not None else XBeeHost(port, escaped)
        if self.host.escaped != escaped:
            raise ValueError('a board and its host radio must use the same API mode')
        self.port = self.host.port
        self.address = address
        self.escaped = escaped
        self.stats = LinkStats()
        self._inbox: list[pl.Telemetry | pl.Ack] = []
        self._seq = 0
        self._frame_id = 0
        self.host.attach(self)

    @property
    def deframer(self) -> xbee.Deframer:
        """The host radio's deframer (shared by every board behind it)."""
        return self.host.deframer

    def _send(self, msg: pl.Message, want_status: bool = False) -> int:
        self._seq = (self._seq + 1) & 0xFFFF
        msg = dataclasses.replace(msg, seq=self._seq)
        fid = 0
        if want_status:
            self._frame_id = self._frame_id % 255 + 1
            fid = self._frame_id
        data = pl.encode(msg)
        frame = xbee.transmit_request(fid, self.address, data, self.escaped)
        self.host.write(frame)
        self.stats.bytes_tx += len(frame)
        self.stats.frames_tx += 1
        self.stats.payload_tx += len(data)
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

    def _receive(self, pkt) -> None:
        """A Receive Packet from this board (called by the host)."""
        rf = bytes(pkt.rf_data or b'')
        self.stats.payload_rx += len(rf)
        self.stats.bytes_rx += len(pkt.output(escaped=self.escaped))
        try:
            msg = pl.decode(rf)
        except PayloadError:
            self.stats.payload_crc_errors += 1
            return
        except UnknownFrameError:
            self.stats.unknown_payloads += 1
            return
        if isinstance(msg, pl.Telemetry):
            self.stats.telemetry += 1
            self._inbox.append(msg)
        elif isinstance(msg, pl.Ack):
            self.stats.acks += 1
            self._inbox.append(msg)
        else:
            self.stats.unknown_payloads += 1

    def poll(self) -> list[pl.Telemetry | pl.Ack]:
        """Read what is waiting on the host port and return this board's new messages."""
        self.host.poll()
        out, self._inbox = self._inbox, []
        return out

    @property
    def frame_errors(self) -> int:
        """Frames dropped so far: XBee framing of the host port + this board's payloads [-]."""
        return (
            self.deframer.stats.errors + self.stats.payload_crc_errors + self.stats.unknown_payloads
        )
