# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""``spin_node``: a node asked for its stacks (STACKS_SIGNAL) prints every thread's stack and
goes on; SIGINT then stops it cleanly. ``mmr run`` asks this of a node that did not stop
within its grace after SIGINT, before it escalates (the log then says where it hung)."""

import os
import signal
import subprocess
import sys
import time

import pytest

from mmr_ros.node_main import FAULT_EXIT_CODE, STACKS_SIGNAL, TEARDOWN_EXIT_CODE, TEARDOWN_SIGNAL

pytestmark = pytest.mark.system

NODE = """
import rclpy.node
from mmr_ros.node_main import spin_node

def make():
    node = rclpy.node.Node('stacks_probe')
    node.create_timer(0.05, lambda: None)
    print('up', flush=True)
    return node

spin_node(make, 'stacks_probe')
"""


def test_a_node_prints_its_stacks_on_request_and_still_stops_cleanly(tmp_path):
    log = tmp_path / 'node.log'
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    with open(log, 'w') as fh:
        proc = subprocess.Popen(
            [sys.executable, '-c', NODE], stdout=fh, stderr=subprocess.STDOUT, env=env
        )
        try:
            end = time.monotonic() + 60
            while 'up' not in log.read_text() and time.monotonic() < end:
                assert proc.poll() is None, log.read_text()
                time.sleep(0.05)
            time.sleep(0.3)  # spinning
            proc.send_signal(STACKS_SIGNAL)
            end = time.monotonic() + 10
            while 'most recent call first' not in log.read_text() and time.monotonic() < end:
                time.sleep(0.05)
            text = log.read_text()
            assert 'most recent call first' in text and 'Current thread' in text, text
            assert 'in spin' in text, text  # the main thread's stack, in the executor
            assert proc.poll() is None  # and it goes on
            proc.send_signal(signal.SIGINT)
            assert proc.wait(timeout=30) == 0, log.read_text()
        finally:
            if proc.poll() is None:
                proc.kill()


STUCK_NODE = """
import ctypes, sys, time
import rclpy.node
import mmr_ros.node_main as nm

nm.TEARDOWN_LIMIT_S = 0.5  # the test's own limit: the behaviour, not the number

class Stuck(rclpy.node.Node):
    def destroy_node(self):
        print('destroying', flush=True)
        if sys.argv[1] == 'gil':
            ctypes.PyDLL(None).sleep(60)  # a C call that keeps the GIL: no Python thread runs
        else:
            time.sleep(60)  # stuck as the DDS deadlock is, with the GIL released
        super().destroy_node()

def tick():
    # 'up' once spinning: printed at construction, a SIGINT right after it could land before
    # spin_node's loop (a stop during construction: CI38, exit -2 instead of 4).
    print('up', flush=True)
    if sys.argv[1] == 'fault':
        raise nm.NodeFault('boom')

def make():
    node = Stuck('stuck_probe')
    node.create_timer(0.05, tick)
    return node

nm.spin_node(make, 'stuck_probe')
"""


@pytest.mark.parametrize(
    ('how', 'code', 'says'),
    [
        ('released', TEARDOWN_EXIT_CODE, 'teardown did not end within 0.5 s'),
        ('gil', TEARDOWN_SIGNAL, 'Timeout (0:00:01'),
        ('fault', FAULT_EXIT_CODE, 'teardown did not end within 0.5 s'),
    ],
)
def test_a_node_stuck_in_its_teardown_is_ended_with_its_stacks(tmp_path, how, code, says):
    """A teardown that hangs ends the process past TEARDOWN_LIMIT_S: exit code 4 (``mmr run``
    warns) with a message and the stuck stack, or, if the stuck call holds the GIL, the stacks
    from faulthandler's timer 1 s later and SIGALRM 2 s later (``mmr run`` warns the same)."""
    log = tmp_path / 'node.log'
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    with open(log, 'w') as fh:
        proc = subprocess.Popen(
            [sys.executable, '-c', STUCK_NODE, how], stdout=fh, stderr=subprocess.STDOUT, env=env
        )
        try:
            end = time.monotonic() + 60
            while 'up' not in log.read_text() and time.monotonic() < end:
                assert proc.poll() is None, log.read_text()
                time.sleep(0.05)
            if how != 'fault':  # the fault ends the spin by itself
                proc.send_signal(signal.SIGINT)
            assert proc.wait(timeout=30) == code, log.read_text()
        finally:
            if proc.poll() is None:
                proc.kill()
    text = log.read_text()
    assert 'destroying' in text and says in text, text
    assert 'in destroy_node' in text, text  # where it was stuck
    if how == 'fault':  # the node's own reason stays its last line (what mmr run quotes)
        assert text.strip().splitlines()[-1] == 'stuck_probe: fault: boom', text


RT_PROBE = """
import os, threading
from mmr_ros.node_main import take_rt_priority
# A thread started before (as rclpy's and Fast DDS's are, spin_node takes it once the node is
# built): it is in the class too.
ev = threading.Event()
t = threading.Thread(target=ev.wait)
t.start()
line = take_rt_priority('probe')
same = os.sched_getscheduler(t.native_id) == os.sched_getscheduler(0)
ev.set()
print(os.sched_getscheduler(0) == os.SCHED_RR, os.sched_getparam(0).sched_priority, same, line)
"""


def _probe(value: str) -> subprocess.CompletedProcess:
    """A process that takes the priority ``MMR_RT_PRIORITY=value`` asks (not this one: pytest's
    own process stays at normal priority)."""
    env = dict(os.environ, MMR_RT_PRIORITY=value)
    return subprocess.run(
        [sys.executable, '-c', RT_PROBE], env=env, capture_output=True, text=True, timeout=60
    )


def test_a_node_takes_the_real_time_class_it_is_given_or_says_it_was_refused():
    got = _probe('3')
    assert got.returncode == 0, got.stderr
    granted, priority, same, _ = got.stdout.split(' ', 3)
    assert same == 'True', got.stdout  # every thread, not only the caller
    if granted == 'True':
        assert priority == '3'
        assert 'probe: SCHED_RR priority 3 (MMR_RT_PRIORITY)' in got.stderr
    else:  # a user without the right: normal priority, said
        assert priority == '0'
        assert 'the real-time class was refused' in got.stderr and 'normal priority' in got.stderr
    for off in ('0', '', ' '):
        got = _probe(off)
        assert got.returncode == 0 and got.stdout.startswith('False 0 True None'), (off, got)


def test_a_bad_priority_is_refused_before_the_node_starts(monkeypatch):
    from mmr_ros import node_main

    for bad in ('100', '-1', 'high', '5.5'):
        with pytest.raises(ValueError, match=r'MMR_RT_PRIORITY=.*0 \(none\) or a SCHED_RR'):
            node_main.take_rt_priority('probe', {'MMR_RT_PRIORITY': bad})

    def refuse(pid, policy, param):
        raise PermissionError(1, 'Operation not permitted')

    monkeypatch.setattr(node_main.os, 'sched_setscheduler', refuse)
    line = node_main.take_rt_priority('probe', {'MMR_RT_PRIORITY': '5'})
    assert line == (
        'probe: MMR_RT_PRIORITY=5: the real-time class was refused (Operation not permitted): '
        'normal priority'
    )
