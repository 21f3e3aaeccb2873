# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Test-wide settings: DDS stays on loopback and every test run gets its own ROS domain.

Fast DDS multicasts discovery to 239.255.0.1 unless ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; and
parallel runs on one machine (two developers, CI) must not hear each other, so each pytest
session draws a domain id, and ``ros_env`` hands every test that starts processes a fresh one.
"""

import os
import random

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
# Domain ids 0..101 and 215..232 are the safe range for Fast DDS ports; draw from 1..100.
_rng = random.Random(os.getpid() ^ int.from_bytes(os.urandom(4), 'little'))
os.environ['ROS_DOMAIN_ID'] = str(_rng.randint(1, 100))


@pytest.fixture
def ros_domain_id() -> int:
    """A ROS domain id for one test's processes, distinct from the session's in-process one."""
    session = int(os.environ['ROS_DOMAIN_ID'])
    while True:
        d = _rng.randint(1, 100)
        if d != session:
            return d


@pytest.fixture
def ros_env(ros_domain_id: int) -> dict:
    """Environment for subprocesses of one test: loopback discovery and its own domain."""
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['ROS_DOMAIN_ID'] = str(ros_domain_id)
    env['PYTHONUNBUFFERED'] = '1'
    return env


def run_mmr(args: list[str], env: dict, timeout: float = 900):
    """``mmr <args>`` as a subprocess (the CLI module of the sourced workspace)."""
    import subprocess
    import sys

    return subprocess.run(
        [sys.executable, '-m', 'mmr_bringup.cli', *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.fixture(scope='session')
def ch4_vdc_run(tmp_path_factory):
    """The full Ch. 4 simulation run (22 s of sim time, VDC, 30 % mismatch, recorded, the
    contact wrenches the sim's): ``(out, metrics, stdout)``. Shared by the closed-loop and the
    force-observer tests (every controller publishes its observer's estimate, so the bag has
    both wrenches)."""
    import json

    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    env['ROS_DOMAIN_ID'] = str(_rng.randint(1, 100))
    out = tmp_path_factory.mktemp('vdc') / 'run'
    proc = run_mmr(['run', 'ch4_sim', '--law', 'vdc', '--out', str(out)], env)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return out, json.loads((out / 'metrics.json').read_text()), proc.stdout
