# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""CRC-16/CCITT-FALSE, the payload CRC of the base link (docs/hw_protocol.md).

Parameters (Rocksoft model): width 16, poly 0x1021, init 0xFFFF, refin false, refout false,
xorout 0x0000; check value for b'123456789' is 0x29B1 (the CRC catalogue's check value).
The ATmega side uses avr-libc's ``_crc_ccitt_update``-compatible MSB-first loop with the same
init; a 256-entry table keeps the host side cheap.
"""


def _make_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
        table.append(crc)
    return tuple(table)


_TABLE = _make_table()


def crc16_ccitt_false(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE of ``data`` [-], continuing from ``crc`` (init 0xFFFF)."""
    for b in data:
        crc = ((crc << 8) & 0xFFFF) ^ _TABLE[((crc >> 8) ^ b) & 0xFF]
    return crc
