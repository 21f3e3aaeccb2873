# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The servo guardian: torque off on every Dynamixel bus once the hw node is gone.

Protocol 1.0 MX-64Ts have no bus watchdog: a hw node killed (SIGKILL, a crash, the OOM killer)
used to leave every servo at Torque Enable = 1 with its last Goal Torque (≈5 N·m, for as long as
it was watched). The hw node starts this small process at configure, in a session of its own (a
signal to the node's process group does not reach it):

    python -m mmr_hw.guardian --pid PID --bus URL BAUD [--bus URL BAUD ...]

It waits for PID to end (``os.pidfd_open``: woken at once, no polling; a 10 ms poll where the
kernel has no pidfd), then opens each bus and writes, to the broadcast id 254, Goal Torque 0,
Torque Control Mode Enable 0 and Torque Enable 0 — the hw node's own shutdown order — three
times over (the dead node may have left half a packet on the wire), prints what it did on
stderr (the node's log) and exits. After a clean shutdown the node has done the same already; the
guardian's writes then change nothing. The base boards stop their motors by their own watchdog
(0.25 s without a frame).
"""

from __future__ import annotations

import argparse
import os
import select
import sys
import time

from dynamixel_sdk import COMM_SUCCESS, PacketHandler

from mmr_hw import mx64
from mmr_hw.errors import HwError
from mmr_hw.transport import UrlPortHandler

#: The broadcast id of Dynamixel protocol 1.0 (every servo on the bus, no status packet).
BROADCAST_ID = 254
#: Each write sequence is sent this many times [-].
REPEATS = 3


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
            for what, result in (
                ('Goal Torque', ph.write2ByteTxOnly(port, BROADCAST_ID, mx64.GOAL_TORQUE[0], 0)),
                (
                    'Torque Control Mode Enable',
                    ph.write1ByteTxOnly(port, BROADCAST_ID, mx64.TORQUE_CONTROL_MODE_ENABLE[0], 0),
                ),
                (
                    'Torque Enable',
                    ph.write1ByteTxOnly(port, BROADCAST_ID, mx64.TORQUE_ENABLE[0], 0),
                ),
            ):
                if result != COMM_SUCCESS:
                    failed.append(f'{what}: {ph.getTxRxResult(result)}')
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
    args = ap.parse_args(argv)
    buses = [(url, int(baud)) for url, baud in args.bus]
    wait_for_exit(args.pid)
    t0 = time.monotonic()
    errors = [e for url, baud in buses if (e := torque_off(url, baud)) is not None]
    took = (time.monotonic() - t0) * 1e3
    done = len(buses) - len(errors)
    print(
        f'guardian: hw node {args.pid} gone: torque off broadcast on {done} of {len(buses)} '
        f'Dynamixel buses in {took:.1f} ms' + (f'; failed: {"; ".join(errors)}' if errors else ''),
        file=sys.stderr,
        flush=True,
    )
    return 1 if errors else 0


if __name__ == '__main__':
    sys.exit(main())
