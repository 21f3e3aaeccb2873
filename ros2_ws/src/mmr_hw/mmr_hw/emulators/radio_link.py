# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The air between the host XBee and the base boards: rate, latency and loss.

One Zigbee channel carries every board's traffic in both directions (docs/hw_protocol.md
§Budget): each RF payload occupies it for ``8 · len(payload) / throughput`` once it is free
(``throughput`` is the application throughput, 35 kb/s measured by Digi for unicast, which
already holds the MAC/NWK/APS overhead and the acknowledgements), then arrives ``latency``
later; ``loss`` is the chance that a frame never arrives (after the radio's retries). A burst
that exceeds the rate queues, so an over-budget configuration shows as a growing age of the
commands at the boards, as on the lab radio. Deterministic for a given ``seed``.
"""

from __future__ import annotations

import heapq
import random
from dataclasses import dataclass, field

from mmr_hw.budget import RADIO_THROUGHPUT


@dataclass
class LinkStats:
    """What the air carried."""

    frames: int = 0  #: RF frames sent (both directions) [-]
    payload_bytes: int = 0  #: their RF payload bytes [B]
    lost: int = 0  #: frames lost [-]
    busy: float = 0.0  #: air time used [s]
    delays: list[float] = field(default_factory=list)  #: send → arrival of each frame [s]


class RadioLink:
    """A shared channel: :meth:`send` an item at ``now``, :meth:`due` gives those arrived.

    Parameters
    ----------
    throughput : float
        [bit/s] of RF payload (> 0).
    latency : float
        [s] from the end of a frame's air time to its arrival (>= 0).
    loss : float
        [-] probability that a frame is lost, 0..1.
    seed : int
        Of the loss draws.
    """

    def __init__(
        self,
        throughput: float = RADIO_THROUGHPUT,
        latency: float = 0.01,
        loss: float = 0.0,
        seed: int = 0,
    ) -> None:
        if not throughput > 0.0:
            raise ValueError(f'radio link: throughput must be > 0 bit/s, got {throughput}')
        if not latency >= 0.0:
            raise ValueError(f'radio link: latency must be >= 0 s, got {latency}')
        if not 0.0 <= loss <= 1.0:
            raise ValueError(f'radio link: loss must be in 0..1, got {loss}')
        self.throughput, self.latency, self.loss = throughput, latency, loss
        self._rng = random.Random(seed)
        self._free_at = 0.0  # the channel is busy until then [s]
        self._queue: list[tuple[float, int, object]] = []
        self._n = 0
        self.stats = LinkStats()

    def send(self, now: float, payload_len: int, item: object) -> bool:
        """Put a frame of ``payload_len`` RF bytes on the air at ``now`` [s]; False: lost."""
        air = 8.0 * payload_len / self.throughput
        start = max(now, self._free_at)
        self._free_at = start + air
        s = self.stats
        s.frames += 1
        s.payload_bytes += payload_len
        s.busy += air
        if self.loss and self._rng.random() < self.loss:
            s.lost += 1
            return False
        arrive = self._free_at + self.latency
        s.delays.append(arrive - now)
        self._n += 1
        heapq.heappush(self._queue, (arrive, self._n, item))
        return True

    def due(self, now: float) -> list:
        """The items arrived by ``now`` [s], in arrival order."""
        out = []
        while self._queue and self._queue[0][0] <= now:
            out.append(heapq.heappop(self._queue)[2])
        return out

    def next_arrival(self) -> float | None:
        """When the next item arrives [s] (None: nothing on the air)."""
        return self._queue[0][0] if self._queue else None
