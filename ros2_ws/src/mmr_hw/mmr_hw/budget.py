# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Link budget of the base link (pure): the figures of docs/hw_protocol.md §Budget.

Model: per robot and base cycle, one WheelCommand goes out in a 0x10 Transmit Request (frame id
0: no Transmit Status) and one Telemetry comes back in a 0x90 Receive Packet; a Heartbeat at
1 Hz. Air share = RF payload bits per second / the radio's real throughput (35 kb/s, Digi's
measured application throughput for Zigbee unicast); serial share = bytes on the host UART
(10 bits/byte at 115200 baud) per direction, unescaped and worst-case escaped (every byte after
the start delimiter escaped doubles).
"""

from dataclasses import dataclass

from mmr_hw import payload as pl
from mmr_hw import xbee

RADIO_THROUGHPUT = 35_000.0  # [bit/s] application throughput (Digi, Zigbee unicast)
HOST_BAUD = 115_200  # [baud]
BITS_PER_BYTE = 10  # 8N1 on the UART


@dataclass(frozen=True)
class Budget:
    robots: int
    rate: float  # [Hz] base cycle per robot
    air_bps: float  # [bit/s] RF payload
    air_share: float  # [-] of RADIO_THROUGHPUT
    serial_tx_Bps: float  # [B/s] host → radio, unescaped
    serial_rx_Bps: float  # [B/s] radio → host, unescaped
    serial_share: float  # [-] worst direction, unescaped
    serial_share_escaped_worst: float  # [-] worst direction, every byte escaped


def cycle_bytes() -> dict[str, int]:
    """Bytes of one base cycle of one robot (frames unescaped)."""
    cmd, tel = pl.SIZE[pl.WHEEL_COMMAND], pl.SIZE[pl.TELEMETRY]
    return {
        'cmd_payload': cmd,
        'telemetry_payload': tel,
        'cmd_frame': cmd + xbee.TX_REQUEST_OVERHEAD,
        'telemetry_frame': tel + xbee.RX_PACKET_OVERHEAD,
        'cmd_frame_escaped_worst': 1 + 2 * (cmd + xbee.TX_REQUEST_OVERHEAD - 1),
        'telemetry_frame_escaped_worst': 1 + 2 * (tel + xbee.RX_PACKET_OVERHEAD - 1),
    }


def budget(robots: int, rate: float, heartbeat_rate: float = 1.0) -> Budget:
    """Budget for ``robots`` boards at ``rate`` [Hz] each, sharing one channel (and, as an upper
    bound, one host UART)."""
    c = cycle_bytes()
    hb = pl.SIZE[pl.HEARTBEAT]
    air = robots * 8.0 * (rate * (c['cmd_payload'] + c['telemetry_payload']) + heartbeat_rate * hb)
    tx = robots * (rate * c['cmd_frame'] + heartbeat_rate * (hb + xbee.TX_REQUEST_OVERHEAD))
    rx = robots * rate * c['telemetry_frame']
    cap = HOST_BAUD / BITS_PER_BYTE
    tx_w = robots * (
        rate * c['cmd_frame_escaped_worst']
        + heartbeat_rate * (1 + 2 * (hb + xbee.TX_REQUEST_OVERHEAD - 1))
    )
    rx_w = robots * rate * c['telemetry_frame_escaped_worst']
    return Budget(
        robots, rate, air, air / RADIO_THROUGHPUT, tx, rx, max(tx, rx) / cap, max(tx_w, rx_w) / cap
    )


def max_rate(robots: int, air_share: float = 0.7) -> float:
    """Highest per-robot rate [Hz] keeping the air share at or below ``air_share``."""
    per_hz = budget(robots, 1.0, heartbeat_rate=0.0).air_bps
    hb = budget(robots, 0.0).air_bps
    return (air_share * RADIO_THROUGHPUT - hb) / per_hz
