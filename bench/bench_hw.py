# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Benchmark (prints, asserts nothing): one Dynamixel bus cycle against the emulated MX-64T bus
on a pty, and the base-link budget for N robots.

    python bench/bench_hw.py [--cycles 500] [--servos 5]
"""

import argparse
import math
import resource
import time

import numpy as np

from mmr_hw import mx64
from mmr_hw.budget import budget, cycle_bytes, max_rate
from mmr_hw.dynamixel_bus import DynamixelBus
from mmr_hw.emulators.mx64_bus import MX64Bus
from mmr_hw.emulators.pty_device import PtyDevice


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_THREAD)
    return r.ru_utime + r.ru_stime


def bench_bus(cycles: int, servos: int) -> None:
    ids = list(range(1, servos + 1))
    with PtyDevice(MX64Bus(ids)) as dev:
        bus = DynamixelBus(
            dev.port,
            1_000_000,
            ids,
            [1] * servos,
            [math.pi] * servos,
            mx64.TORQUE_PER_AMP,
            [1.0] * servos,
        )
        bus.open()
        bus.enable_torque_mode()
        tau = np.full(servos, 0.05)
        tx0, rx0 = bus.bytes_tx, bus.bytes_rx
        c0, w0 = _cpu(), time.perf_counter()
        for _ in range(cycles):
            bus.write_torques(tau)
            bus.read_state()
        cpu = (_cpu() - c0) / cycles
        wall = (time.perf_counter() - w0) / cycles
        tx = (bus.bytes_tx - tx0) / cycles
        rx = (bus.bytes_rx - rx0) / cycles
        bus.disable()
        bus.close()
    wire = (tx + rx) * 10 / 1e6  # 10 bits per byte at 1 Mbps
    print(
        f'Dynamixel cycle, {servos} servos (sync write Goal Torque + bulk read 36..69), '
        f'{cycles} cycles on a pty:'
    )
    print(
        f'  bytes on the wire per cycle: host->bus {tx:.0f}, bus->host {rx:.0f}, '
        f'total {tx + rx:.0f}'
    )
    print(
        f'  1 Mbps wire-time limit: {wire * 1e3:.3f} ms/cycle (+ return delay per servo) '
        f'-> at most {1 / wire:.0f} Hz'
    )
    print(
        f'  host CPU (this thread: SDK + packet handling) per cycle: {cpu * 1e3:.3f} ms; '
        f'wall per cycle on the pty: {wall * 1e3:.3f} ms'
    )
    print(
        '  (the SDK polls the port with timeout 0: its CPU time includes the wait for the '
        'status packets)'
    )


def bench_budget() -> None:
    c = cycle_bytes()
    print('Base link, bytes per cycle per robot:', c)
    print(
        f'{"N":>3} {"rate Hz":>8} {"air kb/s":>9} {"air %":>6} {"UART tx B/s":>12} '
        f'{"UART rx B/s":>12} {"UART %":>7} {"UART % esc worst":>17}'
    )
    for n in (2, 4):
        for rate in (20.0, 40.0, 50.0):
            b = budget(n, rate)
            print(
                f'{n:>3} {rate:>8.0f} {b.air_bps / 1e3:>9.2f} {100 * b.air_share:>6.1f} '
                f'{b.serial_tx_Bps:>12.0f} {b.serial_rx_Bps:>12.0f} '
                f'{100 * b.serial_share:>7.1f} {100 * b.serial_share_escaped_worst:>17.1f}'
            )
        print(f'    N={n}: highest rate at 70 % air share: {max_rate(n):.1f} Hz')


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--cycles', type=int, default=500)
    ap.add_argument('--servos', type=int, default=5)
    args = ap.parse_args()
    bench_bus(args.cycles, args.servos)
    bench_budget()


if __name__ == '__main__':
    main()
