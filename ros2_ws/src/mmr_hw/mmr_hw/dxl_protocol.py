# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Dynamixel protocol 1.0 packets (pure), for the emulator side of the bus.

The host side uses dynamixel-sdk (``dynamixel_bus``); this module is what a servo does:
parse instruction packets ``FF FF id len inst params… chk`` and build status packets
``FF FF id len err params… chk``, chk = ~(id + len + … ) & 0xFF (e-manual, protocol 1.0).
"""

from dataclasses import dataclass

from mmr_hw.errors import ProtocolError

PING = 0x01
READ = 0x02
WRITE = 0x03
SYNC_WRITE = 0x83
BULK_READ = 0x92
BROADCAST_ID = 0xFE


def checksum(body: bytes) -> int:
    """Protocol 1.0 checksum of id..last parameter."""
    return ~sum(body) & 0xFF


@dataclass(frozen=True)
class Instruction:
    dxl_id: int
    inst: int
    params: bytes


def status_packet(dxl_id: int, error: int, params: bytes = b'') -> bytes:
    """A status packet from servo ``dxl_id`` with error byte ``error``."""
    body = bytes((dxl_id, len(params) + 2, error)) + params
    return b'\xff\xff' + body + bytes((checksum(body),))


def instruction_packet(dxl_id: int, inst: int, params: bytes = b'') -> bytes:
    """An instruction packet (what the SDK sends; used by tests and the benchmark)."""
    body = bytes((dxl_id, len(params) + 2, inst)) + params
    return b'\xff\xff' + body + bytes((checksum(body),))


class InstructionParser:
    """Byte stream → instructions; bad checksums are counted and skipped, never raised."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self.bad_checksum = 0
        self.discarded_bytes = 0

    def feed(self, data: bytes) -> list[Instruction]:
        self._buf.extend(data)
        out = []
        buf = self._buf
        while True:
            i = buf.find(b'\xff\xff')
            if i < 0:
                keep = 1 if buf[-1:] == b'\xff' else 0
                self.discarded_bytes += len(buf) - keep
                del buf[: len(buf) - keep]
                return out
            if i:
                self.discarded_bytes += i
                del buf[:i]
            # FF FF FF id…: the extra FF is part of the preamble noise.
            while len(buf) > 2 and buf[2] == 0xFF:
                self.discarded_bytes += 1
                del buf[:1]
            if len(buf) < 4:
                return out
            n = buf[3]
            if n < 2:
                self.discarded_bytes += 2
                del buf[:2]
                continue
            if len(buf) < n + 4:
                return out
            pkt = bytes(buf[: n + 4])
            if checksum(pkt[2:-1]) != pkt[-1]:
                self.bad_checksum += 1
                del buf[:2]
                continue
            del buf[: n + 4]
            out.append(Instruction(pkt[2], pkt[4], pkt[5:-1]))


def parse_sync_write(params: bytes) -> tuple[int, int, dict[int, bytes]]:
    """SYNC_WRITE params → (start address, data length, {id: data})."""
    if len(params) < 2:
        raise ProtocolError('SYNC_WRITE without address/length')
    addr, length = params[0], params[1]
    rest = params[2:]
    if length == 0 or len(rest) % (length + 1):
        raise ProtocolError(f'SYNC_WRITE: {len(rest)} data bytes not a multiple of {length + 1}')
    items = {}
    for k in range(0, len(rest), length + 1):
        items[rest[k]] = bytes(rest[k + 1 : k + 1 + length])
    return addr, length, items


def parse_bulk_read(params: bytes) -> list[tuple[int, int, int]]:
    """BULK_READ params (0x00, then len id addr triplets) → [(id, addr, length)]."""
    if not params or params[0] != 0x00 or (len(params) - 1) % 3:
        raise ProtocolError('BULK_READ params malformed')
    return [(params[k + 1], params[k + 2], params[k]) for k in range(1, len(params), 3)]
