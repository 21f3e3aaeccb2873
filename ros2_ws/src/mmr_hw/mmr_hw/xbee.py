# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""XBee API framing (pure): frames built and parsed by digi-xbee's packet classes, plus a stream
deframer that resynchronises on the 0x7E start delimiter and counts what it drops.

Frame types used (XBee Zigbee, docs/hw_protocol.md): 0x10 Transmit Request (host → radio),
0x90 Receive Packet (radio → host), 0x8B Transmit Status (answer to a 0x10 with frame id ≠ 0),
0x8A Modem Status. API mode 1 (``escaped=False``) or 2 (``escaped=True``, 0x7E 0x7D 0x11 0x13
escaped as 0x7D, byte ^ 0x20). digi-xbee's ``create_packet`` takes *unescaped* frames (its 1.5.0
code never unescapes although the docstring says so), so the deframer unescapes first.
"""

from dataclasses import dataclass, field

from digi.xbee.exception import InvalidPacketException
from digi.xbee.models.address import XBee16BitAddress, XBee64BitAddress
from digi.xbee.models.mode import OperatingMode
from digi.xbee.models.options import TransmitOptions
from digi.xbee.models.status import TransmitStatus
from digi.xbee.packets.base import XBeeAPIPacket, XBeePacket
from digi.xbee.packets.common import (
    ModemStatusPacket,
    ReceivePacket,
    TransmitPacket,
    TransmitStatusPacket,
)

from mmr_hw.errors import FrameError

START = 0x7E
ESCAPE = 0x7D
_ESCAPED = frozenset((0x7E, 0x7D, 0x11, 0x13))

TRANSMIT_REQUEST = 0x10
RECEIVE_PACKET = 0x90
TRANSMIT_STATUS = 0x8B
MODEM_STATUS = 0x8A
_PARSERS = {
    TRANSMIT_REQUEST: TransmitPacket,
    RECEIVE_PACKET: ReceivePacket,
    TRANSMIT_STATUS: TransmitStatusPacket,
    MODEM_STATUS: ModemStatusPacket,
}

#: XBee Zigbee maximum unicast RF payload without APS encryption or source routing [bytes]
#: (Digi XBee Zigbee user guide, NP command).
MAX_UNICAST_PAYLOAD = 84
#: Longest frame-specific-data length the deframer accepts [bytes]; anything longer is noise.
MAX_FRAME_DATA = 255
#: Unescaped bytes of a 0x10 frame around its RF data: 7E, length(2), type, id, addr64(8),
#: addr16(2), radius, options, checksum.
TX_REQUEST_OVERHEAD = 18
#: Unescaped bytes of a 0x90 frame around its RF data: 7E, length(2), type, addr64(8),
#: addr16(2), options, checksum.
RX_PACKET_OVERHEAD = 16


def op_mode(escaped: bool) -> OperatingMode:
    """The digi-xbee operating mode for API mode 2 (escaped) or 1."""
    return OperatingMode.ESCAPED_API_MODE if escaped else OperatingMode.API_MODE


def addr64(address: int) -> XBee64BitAddress:
    """A 64-bit XBee address from an integer (e.g. 0x0013A20040A1B2C3)."""
    if not 0 <= address < 1 << 64:
        raise FrameError(f'64-bit address {address:#x} out of range')
    return XBee64BitAddress(bytearray(address.to_bytes(8, 'big')))


def addr64_int(address: XBee64BitAddress) -> int:
    """The integer value of a digi-xbee 64-bit address."""
    return int.from_bytes(bytes(address.address), 'big')


def transmit_request(frame_id: int, dest: int, rf_data: bytes, escaped: bool) -> bytes:
    """A 0x10 Transmit Request to 64-bit address ``dest`` (16-bit 0xFFFE: unknown).

    ``frame_id`` 0 asks the radio for no Transmit Status.
    """
    if len(rf_data) > MAX_UNICAST_PAYLOAD:
        raise FrameError(f'RF payload of {len(rf_data)} bytes exceeds {MAX_UNICAST_PAYLOAD}')
    pkt = TransmitPacket(
        frame_id,
        addr64(dest),
        XBee16BitAddress.UNKNOWN_ADDRESS,
        0,
        TransmitOptions.NONE.value,
        rf_data=bytearray(rf_data),
        op_mode=op_mode(escaped),
    )
    return bytes(pkt.output(escaped=escaped))


def receive_packet(source: int, source16: int, rf_data: bytes, escaped: bool) -> bytes:
    """A 0x90 Receive Packet from 64-bit ``source`` (what the host's radio emits)."""
    pkt = ReceivePacket(
        addr64(source),
        XBee16BitAddress(bytearray(source16.to_bytes(2, 'big'))),
        0x01,
        rf_data=bytearray(rf_data),
        op_mode=op_mode(escaped),
    )
    return bytes(pkt.output(escaped=escaped))


def transmit_status(frame_id: int, dest16: int, escaped: bool) -> bytes:
    """A 0x8B Transmit Status, delivery success."""
    pkt = TransmitStatusPacket(
        frame_id,
        XBee16BitAddress(bytearray(dest16.to_bytes(2, 'big'))),
        0,
        TransmitStatus.SUCCESS,
        op_mode=op_mode(escaped),
    )
    return bytes(pkt.output(escaped=escaped))


def escaped_length(frame_unescaped: bytes) -> int:
    """Length on the serial line of an unescaped frame once escaped (API mode 2) [bytes]."""
    return 1 + sum(2 if b in _ESCAPED else 1 for b in frame_unescaped[1:])


@dataclass
class DeframerStats:
    """Counters of a Deframer [-] (monotonic)."""

    frames: int = 0  # good frames of a handled type
    bad_checksum: int = 0
    truncated: int = 0  # a new start delimiter inside a frame
    bad_length: int = 0  # length field 0 or above MAX_FRAME_DATA
    unknown_type: int = 0  # good checksum, frame type we do not handle
    invalid: int = 0  # digi-xbee rejected the frame (too short for its type, ...)
    discarded_bytes: int = 0  # bytes outside any frame
    bytes_in: int = 0

    @property
    def errors(self) -> int:
        """All dropped frames [-]."""
        return (
            self.bad_checksum + self.truncated + self.bad_length + self.unknown_type + self.invalid
        )


@dataclass
class Deframer:
    """Byte stream → digi-xbee packets. Never raises on input bytes; counts what it drops.

    Parameters
    ----------
    escaped : bool
        API mode 2 (True) or 1 (False).
    """

    escaped: bool
    stats: DeframerStats = field(default_factory=DeframerStats)

    def __post_init__(self) -> None:
        self._buf = bytearray()  # unescaped bytes of the frame being collected, from 0x7E
        self._esc = False
        self._mode = op_mode(self.escaped)

    def feed(self, data: bytes) -> list[XBeeAPIPacket]:
        """Consume ``data``; return the complete, valid frames of handled types, in order."""
        self.stats.bytes_in += len(data)
        out: list[XBeeAPIPacket] = []
        if self.escaped:
            for b in data:
                if b == START:
                    if self._buf:
                        self.stats.truncated += 1
                    self._buf = bytearray((START,))
                    self._esc = False
                    continue
                if not self._buf:
                    self.stats.discarded_bytes += 1
                    continue
                if b == ESCAPE:
                    self._esc = True
                    continue
                if self._esc:
                    b ^= 0x20
                    self._esc = False
                self._buf.append(b)
                self._try_frame(out)
        else:
            self._buf.extend(data)
            self._scan_unescaped(out)
        return out

    def _try_frame(self, out: list) -> None:
        """Escaped mode: the buffer holds one frame in progress from its start byte."""
        buf = self._buf
        if len(buf) < 3:
            return
        n = (buf[1] << 8) | buf[2]
        if n == 0 or n > MAX_FRAME_DATA:
            self.stats.bad_length += 1
            self._buf = bytearray()
            return
        if len(buf) < n + 4:
            return
        frame = bytes(buf)
        self._buf = bytearray()
        self._check(frame, out)

    def _scan_unescaped(self, out: list) -> None:
        buf = self._buf
        while buf:
            if buf[0] != START:
                i = buf.find(START)
                drop = len(buf) if i < 0 else i
                self.stats.discarded_bytes += drop
                del buf[:drop]
                continue
            if len(buf) < 3:
                return
            n = (buf[1] << 8) | buf[2]
            if n == 0 or n > MAX_FRAME_DATA:
                self.stats.bad_length += 1
                del buf[:1]
                continue
            if len(buf) < n + 4:
                return
            frame = bytes(buf[: n + 4])
            if (sum(frame[3:]) & 0xFF) != 0xFF:
                # A start byte inside the frame means the frame was cut short there.
                inner = frame.find(START, 1)
                if inner > 0:
                    self.stats.truncated += 1
                    del buf[:inner]
                else:
                    self.stats.bad_checksum += 1
                    del buf[:1]
                continue
            del buf[: n + 4]
            self._parse(frame, out)

    def _check(self, frame: bytes, out: list) -> None:
        if (sum(frame[3:]) & 0xFF) != 0xFF:
            self.stats.bad_checksum += 1
            return
        self._parse(frame, out)

    def _parse(self, frame: bytes, out: list) -> None:
        cls = _PARSERS.get(frame[3])
        if cls is None:
            self.stats.unknown_type += 1
            return
        try:
            pkt = cls.create_packet(bytearray(frame), self._mode)
        except InvalidPacketException:
            self.stats.invalid += 1
            return
        self.stats.frames += 1
        out.append(pkt)


def unescape(data: bytes) -> bytes:
    """Un-escape API-mode-2 bytes (digi-xbee's ``XBeePacket.unescape_data``)."""
    return bytes(XBeePacket.unescape_data(bytearray(data)))
