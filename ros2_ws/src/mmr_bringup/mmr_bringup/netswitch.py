# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""A learning Ethernet switch in user space that delays, jitters and drops frames: the network
impairment of the multi-host test bed (:mod:`mmr_bringup.netbed`), because this kernel has no
``netem`` qdisc. On a lab machine ``tc qdisc add dev eth0 root netem delay 2ms 1ms loss 1%``
does the same in the kernel (docs/network.md).

    python -m mmr_bringup.netswitch p0 p1 p2 --delay-ms 2 --jitter-ms 1 --loss 0.01 --seed 1

Runs in the switch's network namespace with one port per interface given (the switch ends of
the hosts' veth pairs), each read and written through an ``AF_PACKET`` socket. Every frame a
host sends is forwarded once, to the port its destination MAC was learnt on (or to every other
port: broadcast, multicast, not yet learnt), after ``delay ± jitter`` (uniform; frames can
overtake each other as on a real network with jitter), or dropped with probability ``loss``
(one draw per frame). UDP checksums are cleared on the way (:func:`_no_udp_checksum`). One-way
delay between two hosts is therefore ``delay``, a ping's round
trip ``2 delay``. SIGTERM/SIGINT end it; it prints what it forwarded and dropped to stderr.

With ``MMR_RT_PRIORITY`` set (:func:`mmr_ros.rt_priority.take_rt_priority`) it takes that SCHED_RR
priority first: beside a control loop in the real-time class (``mmr run --realtime``) a normal
process, the network included, runs only in the loop's idle time (netbed gives it the loop's
priority + 1, as a kernel's network processing would be above it).
"""

from __future__ import annotations

import argparse
import heapq
import random
import select
import signal
import socket
import sys
import time

from mmr_ros.rt_priority import take_rt_priority

__all__ = ['Impairment', 'Switch', 'main']

ETH_P_ALL = 0x0003
PACKET_OUTGOING = 4  # sll_pkttype of a frame this host sent (on a packet socket: our own sends)


class Impairment:
    """Delay, jitter [s] and loss [-] applied to every frame; draws from its own generator."""

    def __init__(self, delay: float = 0.0, jitter: float = 0.0, loss: float = 0.0, seed=None):
        if delay < 0 or jitter < 0 or not 0 <= loss < 1:
            raise ValueError(
                f'impairment: delay {delay} s and jitter {jitter} s must be >= 0, loss {loss} '
                'in [0, 1)'
            )
        self.delay, self.jitter, self.loss = delay, jitter, loss
        self._rng = random.Random(seed)

    def draw(self) -> float | None:
        """The frame's delay [s], or None if it is dropped."""
        if self.loss and self._rng.random() < self.loss:
            return None
        if not self.jitter:
            return self.delay
        return max(0.0, self.delay + self._rng.uniform(-self.jitter, self.jitter))


def _no_udp_checksum(frame: bytes) -> bytes:
    """The frame with the UDP checksum of an IPv4 datagram's first fragment set to 0 ("none",
    RFC 768). A veth hands a packet socket the sender's frame with the checksum left to the
    hardware (checksum offload: only the pseudo-header sum is in it), and the receiving host
    drops such a datagram once it has crossed a user-space switch; the image has no ethtool
    to turn the offload off."""
    if len(frame) < 34 or frame[12:14] != b'\x08\x00' or frame[23] != 17:  # IPv4, UDP
        return frame
    if (frame[20] & 0x1F) or frame[21]:  # a later fragment: no UDP header in it
        return frame
    ihl = (frame[14] & 0x0F) * 4
    at = 14 + ihl + 6
    if len(frame) < at + 2:
        return frame
    return frame[:at] + b'\x00\x00' + frame[at + 2 :]


class Switch:
    """The ports (interface names) and the forwarding loop."""

    def __init__(self, ports: list[str], impairment: Impairment) -> None:
        if len(ports) < 2 or len(set(ports)) != len(ports):
            raise ValueError(f'netswitch: need at least two distinct ports, got {ports}')
        self.impairment = impairment
        self.socks: list[socket.socket] = []
        for name in ports:
            s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
            s.bind((name, 0))
            s.setblocking(False)
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
            self.socks.append(s)
        self.ports = ports
        self.macs: dict[bytes, int] = {}  # learnt: source MAC -> port index
        self.queue: list[tuple[float, int, int, bytes]] = []  # (due, seq, port, frame)
        self._seq = 0
        self.forwarded = self.dropped = self.errors = 0
        self._stop = False

    def stop(self, *_args) -> None:
        self._stop = True

    def _receive(self, i: int) -> None:
        s = self.socks[i]
        while True:
            try:
                frame, addr = s.recvfrom(65536)
            except BlockingIOError:
                return
            if addr[2] == PACKET_OUTGOING or len(frame) < 14:
                continue
            self.macs[frame[6:12]] = i
            frame = _no_udp_checksum(frame)
            dst = frame[0:6]
            out = self.macs.get(dst) if not dst[0] & 1 else None
            targets = (
                [out]
                if out is not None and out != i
                else [k for k in range(len(self.socks)) if k != i]
            )
            delay = self.impairment.draw()
            if delay is None:
                self.dropped += 1
                continue
            due = time.monotonic() + delay
            for k in targets:
                self._seq += 1
                heapq.heappush(self.queue, (due, self._seq, k, frame))

    def _send_due(self) -> None:
        now = time.monotonic()
        while self.queue and self.queue[0][0] <= now:
            _, _, k, frame = heapq.heappop(self.queue)
            try:
                self.socks[k].send(frame)
                self.forwarded += 1
            except OSError:
                self.errors += 1

    def run(self) -> None:
        poller = select.poll()
        fds = {}
        for i, s in enumerate(self.socks):
            poller.register(s.fileno(), select.POLLIN)
            fds[s.fileno()] = i
        while not self._stop:
            timeout_ms = 50
            if self.queue:
                # Whole milliseconds, rounded down: poll() rounds a fraction up, which made every
                # frame up to 1 ms late. The last fraction is slept, not spun (spinning took a
                # core from the tests beside it); arrivals meanwhile wait in the socket buffer.
                wait = self.queue[0][0] - time.monotonic()
                if 0 < wait < 1e-3:
                    time.sleep(wait)
                timeout_ms = max(0, int(wait * 1e3))
            for fd, _ in poller.poll(timeout_ms):
                self._receive(fds[fd])
            self._send_due()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('ports', nargs='+', help='interfaces to switch between')
    ap.add_argument('--delay-ms', type=float, default=0.0, help='one-way delay [ms]')
    ap.add_argument('--jitter-ms', type=float, default=0.0, help='uniform jitter, ± [ms]')
    ap.add_argument('--loss', type=float, default=0.0, help='frame loss probability [-]')
    ap.add_argument('--seed', type=int, default=None, help='seed of the loss/jitter draws')
    args = ap.parse_args(argv)
    try:
        take_rt_priority('netswitch')
        imp = Impairment(args.delay_ms * 1e-3, args.jitter_ms * 1e-3, args.loss, args.seed)
        sw = Switch(args.ports, imp)
    except (ValueError, OSError) as e:
        print(f'netswitch: {e}', file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, sw.stop)
    signal.signal(signal.SIGINT, sw.stop)
    print(
        f'netswitch: {len(args.ports)} ports ({", ".join(args.ports)}), delay {args.delay_ms:g} '
        f'ms ± {args.jitter_ms:g} ms, loss {args.loss:g}',
        file=sys.stderr,
        flush=True,
    )
    sw.run()
    print(
        f'netswitch: forwarded {sw.forwarded}, dropped {sw.dropped}, send errors {sw.errors}',
        file=sys.stderr,
        flush=True,
    )
    return 0


if __name__ == '__main__':
    sys.exit(main())
