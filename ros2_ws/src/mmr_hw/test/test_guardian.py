# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""mmr_hw.guardian over an emulated MX-64 bus on a pty: torque off for every servo once the
watched process is gone, in the hw node's shutdown order (tests/test_hw_node.py kills a real hw
node)."""

import os
import subprocess
import sys
import time

import pytest

from mmr_hw import mx64
from mmr_hw.emulators.mx64_bus import MX64Bus
from mmr_hw.emulators.pty_device import PtyDevice
from mmr_hw.guardian import main, wait_for_exit

pytestmark = pytest.mark.system  # a child process to watch

IDS = [1, 2, 3, 4]


def _enabled(bus: MX64Bus) -> None:
    for s in bus.servos.values():
        s.write(mx64.GOAL_TORQUE[0], bytes([0x00, 0x02]))  # Goal Torque 512
        s.write(mx64.TORQUE_CONTROL_MODE_ENABLE[0], bytes([1]))
        s.write(mx64.TORQUE_ENABLE[0], bytes([1]))


def test_torque_off_on_every_servo_once_the_process_is_gone(capsys):
    buses = [MX64Bus(IDS), MX64Bus(IDS)]
    devs = [PtyDevice(b).start() for b in buses]
    try:
        for b in buses:
            _enabled(b)
        child = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(0.3)'])
        t0 = time.monotonic()
        argv = ['--pid', str(child.pid)]
        for d in devs:
            argv += ['--bus', d.port, '1000000']
        assert main(argv) == 0
        assert time.monotonic() - t0 >= 0.25  # it waited for the process
        child.wait()

        def off() -> bool:
            return all(
                s.table[mx64.TORQUE_ENABLE[0]] == 0
                and s.table[mx64.TORQUE_CONTROL_MODE_ENABLE[0]] == 0
                and s.word(mx64.GOAL_TORQUE[0]) == 0
                for b in buses
                for s in b.servos.values()
            )

        # The emulators apply the bytes in their own threads, after main() has written them.
        end = time.monotonic() + 10.0
        while not off() and time.monotonic() < end:
            time.sleep(0.005)
        assert off()
        assert 'torque off broadcast on 2 of 2 Dynamixel buses' in capsys.readouterr().err
    finally:
        for d in devs:
            d.close()


def test_a_bus_it_cannot_open_is_named_and_the_exit_code_says_so(capsys):
    done = subprocess.Popen([sys.executable, '-c', 'pass'])
    done.wait()
    wait_for_exit(done.pid)  # already gone: returns at once
    assert main(['--pid', str(done.pid), '--bus', '/nonexistent/tty', '1000000']) == 1
    err = capsys.readouterr().err
    assert 'on 0 of 1 Dynamixel buses' in err and '/nonexistent/tty: cannot open' in err


def test_a_silent_heartbeat_is_a_frozen_process_and_an_eof_is_not():
    from mmr_hw.guardian import watch

    # A process that beats 5 times, then freezes (stays alive without beating).
    read, write = os.pipe()
    child = subprocess.Popen(
        [sys.executable, '-c', f'import os, time\nfor _ in range(5):\n    os.write({write}, b".")'
         '\n    time.sleep(0.02)\ntime.sleep(30)'],
        pass_fds=(write,),
    )  # fmt: skip
    os.close(write)
    try:
        t0 = time.monotonic()
        silent = watch(child.pid, read, freeze=0.2)
        assert 0.2 <= silent < 1.0 and child.poll() is None  # frozen, not gone
        assert time.monotonic() - t0 < 5.0
    finally:
        child.kill()
        child.wait()
    # The heartbeat pipe closed (the node's own shutdown), then the process ends: gone, 0.0.
    read, write = os.pipe()
    child = subprocess.Popen(
        [sys.executable, '-c', f'import os, time\nos.write({write}, b".")\nos.close({write})'
         '\ntime.sleep(0.5)'],
        pass_fds=(write,),
    )  # fmt: skip
    os.close(write)
    assert watch(child.pid, read, freeze=0.1) == 0.0
    assert child.wait(timeout=10) == 0


def test_the_frozen_process_state_is_read_from_proc():
    """What the guardian prints about a node it kills: asleep (and where), busy, or stopped."""
    import signal

    from mmr_hw.guardian import process_state

    sleeper = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(30)'])
    busy = subprocess.Popen([sys.executable, '-c', 'while True: pass'])
    try:
        time.sleep(0.5)  # both past their start-up
        assert process_state(sleeper.pid).startswith('state S'), process_state(sleeper.pid)
        assert process_state(busy.pid) == 'state R'
        sleeper.send_signal(signal.SIGSTOP)
        time.sleep(0.1)
        assert process_state(sleeper.pid).startswith('state T'), process_state(sleeper.pid)
    finally:
        for p in (sleeper, busy):
            p.kill()
            p.wait()
    assert process_state(sleeper.pid) == 'state unknown'  # gone
