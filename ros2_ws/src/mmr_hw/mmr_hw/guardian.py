# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The servo guardian: torque off on every Dynamixel bus once the hw node is gone.

Protocol 1.0 MX-64Ts have no bus watchdog: a hw node killed (SIGKILL, a crash, the OOM killer)
used to leave every servo at Torque Enable = 1 with its last Goal Torque (≈5 N·m, for as long as
it was watched). The hw node starts this small process at configure, in a session of its own (a
signal to the node's process group does not reach it):

    python -m mmr_hw.guardian --pid PID --bus URL BAUD [--bus URL BAUD ...] [--heartbeat-fd FD]

It waits for PID to end (``os.pidfd_open``: woken at once, no polling; a 10 ms poll where the
kernel has no pidfd), or, with ``--heartbeat-fd`` (the read end of a pipe the node writes one
byte to every control cycle), for the heartbeat to stop for :data:`FREEZE_TIMEOUT` (a frozen
node: SIGSTOP, a deadlock; the guardian then SIGKILLs it, so it never writes to a bus again).
Then it opens each bus and writes, to the broadcast id 254, the torque-off sequence
(``mmr_hw.mx64.TORQUE_OFF``: Goal Torque 0, Torque Enable 0, torque mode 0, Torque Enable 0;
the hw node's own shutdown order;
``mmr_hw.dynamixel_bus.broadcast_torque_off``) three times over (the dead node may have left
half a packet on the wire), prints what it did on stderr (the node's log) and exits. After a
clean shutdown the node has done the same already; the guardian's writes then change nothing.
The base boards stop their motors by their own watchdog (0.25 s without a frame).
"""

from __future__ import annotations

import argparse
import os
import select
import signal
import sys
import time

from dynamixel_sdk import PacketHandler

from mmr_hw.dynamixel_bus import broadcast_torque_off
from mmr_hw.errors import HwError
from mmr_hw.transport import UrlPortHandler
from mmr_ros.rt_priority import take_rt_priority

#: Each write sequence is sent this many times [-].
REPEATS = 3
#: A hw node whose heartbeat (one byte per control cycle on the heartbeat pipe) stops this long
#: is frozen (SIGSTOP, a deadlock, a stuck driver call): the guardian kills it [s].
FREEZE_TIMEOUT = 0.5


def watch(pid: int, heartbeat_fd: int | None = None, freeze: float = FREEZE_TIMEOUT) -> float:
    """Return once process ``pid`` has ended (0.0), or once its heartbeat on ``heartbeat_fd``
    has been silent for ``freeze`` seconds (the silence [s]).

    The heartbeat is watched from its first byte on (start-up may take long); an end of file
    (the node closed the pipe: its own shutdown) stops watching it.
    """
    if heartbeat_fd is None:
        wait_for_exit(pid)
        return 0.0
    try:
        pidfd = os.pidfd_open(pid)
    except (AttributeError, OSError):
        pidfd = None
    last: float | None = None
    try:
        while True:
            now = time.monotonic()
            if last is not None and now - last >= freeze:
                return now - last
            fds = [f for f in (pidfd, heartbeat_fd) if f is not None]
            timeout = 0.01 if pidfd is None else None
            if last is not None:
                left = last + freeze - now
                timeout = left if timeout is None else min(timeout, left)
            ready, _, _ = select.select(fds, [], [], timeout)
            if pidfd is not None and pidfd in ready:
                return 0.0
            if pidfd is None and not _alive(pid):
                return 0.0
            if heartbeat_fd in ready:
                if os.read(heartbeat_fd, 4096):
                    last = time.monotonic()
                else:  # closed: the node is shutting down; only its end matters now
                    os.close(heartbeat_fd)
                    heartbeat_fd, last = None, None
                    if pidfd is None:
                        wait_for_exit(pid)
                        return 0.0
                    select.select([pidfd], [], [])
                    return 0.0
    finally:
        if pidfd is not None:
            os.close(pidfd)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    return True


def wait_for_exit(pid: int, poll: float = 0.01) -> None:
    """Return once process ``pid`` has ended."""
    try:
        fd = os.pidfd_open(pid)
    except (AttributeError, OSError):
        fd = None
    if fd is not None:
        try:
            select.select([fd], [], [])
        finally:
            os.close(fd)
        return
    while True:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        except PermissionError:
            pass
        time.sleep(poll)


def process_state(pid: int) -> str:
    """Process ``pid``'s scheduler state and, when it sleeps, the kernel function it waits in
    (``/proc/<pid>/stat`` and ``wchan``; Linux), e.g. ``state S, in n_tty_write``."""
    try:
        with open(f'/proc/{pid}/stat', encoding='ascii', errors='replace') as f:
            state = f.read().rsplit(')', 1)[1].split()[0]  # the name may hold spaces
    except (OSError, IndexError):
        return 'state unknown'
    try:
        with open(f'/proc/{pid}/wchan', encoding='ascii', errors='replace') as f:
            wchan = f.read().strip()
    except OSError:
        wchan = ''
    return f'state {state}' + (f', in {wchan}' if wchan and wchan != '0' else '')


def torque_off(url: str, baudrate: int) -> str | None:
    """Broadcast the torque-off sequence on one bus; the error text, or None."""
    port = UrlPortHandler(url)
    port.baudrate = int(baudrate)
    ph = PacketHandler(1.0)
    try:
        port.setupPort(0)
    except (HwError, OSError) as exc:
        return f'{url}: cannot open: {exc}'
    failed = []
    try:
        for _ in range(REPEATS):
            failed += broadcast_torque_off(ph, port)
            port.ser.flush()
    except OSError as exc:
        return f'{url}: {exc}'
    finally:
        try:
            port.closePort()
        except OSError:
            pass
    return f'{url}: {"; ".join(failed)}' if failed else None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='python -m mmr_hw.guardian', description=__doc__)
    ap.add_argument('--pid', type=int, required=True, help='the hw node process to watch')
    ap.add_argument(
        '--bus', nargs=2, action='append', required=True, metavar=('URL', 'BAUD'), default=[]
    )
    ap.add_argument('--heartbeat-fd', type=int, help='read end of the node\'s heartbeat pipe')
    ap.add_argument(
        '--freeze-timeout', type=float, default=FREEZE_TIMEOUT, help='heartbeat silence [s]'
    )
    args = ap.parse_args(argv)
    buses = [(url, int(baud)) for url, baud in args.bus]
    try:
        take_rt_priority('guardian')  # above its node's, when that is in the real-time class
    except ValueError as e:  # it guards all the same, at normal priority
        print(f'guardian: {e}: normal priority', file=sys.stderr, flush=True)
    silent = watch(args.pid, args.heartbeat_fd, args.freeze_timeout)
    what = 'gone'
    if silent:
        # Where it was, read before the kill (microseconds): starved or busy (R), blocked in a
        # call (S or D, and in which kernel function), stopped (T).
        where = process_state(args.pid)
        # Frozen: it must never wake up and write to a bus again. SIGKILL reaches a stopped
        # process too.
        try:
            os.kill(args.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        wait_for_exit(args.pid)
        what = f'frozen (no heartbeat for {silent * 1e3:.0f} ms; {where}): killed'
    t0 = time.monotonic()
    errors = [e for url, baud in buses if (e := torque_off(url, baud)) is not None]
    took = (time.monotonic() - t0) * 1e3
    done = len(buses) - len(errors)
    print(
        f'guardian: hw node {args.pid} {what}: torque off broadcast on {done} of {len(buses)} '
        f'Dynamixel buses in {took:.1f} ms' + (f'; failed: {"; ".join(errors)}' if errors else ''),
        file=sys.stderr,
        flush=True,
    )
    return 1 if errors else 0


if __name__ == '__main__':
    sys.exit(main())
