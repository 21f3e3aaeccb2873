# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Test-wide settings: DDS stays on loopback, every test run gets its own ROS domain, and a test
that starts a process or a DDS participant must be marked ``system``.

Fast DDS multicasts discovery to 239.255.0.1 unless ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; and
parallel runs on one machine (two developers, CI) must not hear each other, so each pytest
session draws a domain id, and ``ros_env`` hands every test that starts processes a fresh one
(both from ``tests/graph_run.py``'s pool, ``MMR_TEST_DOMAINS`` if set).

``python -m pytest -m "not system"`` is the fast tier (``make check``): tests that run in this
process only. The hooks below enforce the marker: while a test without ``system`` is set up,
run or torn down (its fixtures of every scope included), starting a subprocess (``subprocess``,
``os.system``, ``os.fork``, ``os.posix_spawn``) or initialising an rclpy context fails it, naming
what it started.

``make test`` runs the suite in two pytest-xdist workers (``-n 2``), one per core: in one
process the second core idled much of the time (between a graph's lockstep round trips, in
the single-threaded tests), 1707-1919 s of pytest from a fresh clone (CI14, CI17); two workers
keep both cores busy (CI18: 1390 s). :func:`pytest_xdist_make_scheduler` keeps each file on one
worker (its module fixtures run once), and the files that share a session run, or that start
hw nodes (never beside the lab twin), run on the same one;
:func:`pytest_collection_modifyitems` hands out the longest first, so both workers end together.
"""

import os
import signal
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / 'tests'))

import graph_run  # noqa: E402

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
# A shell without job control starts a background job (`make test &`, nohup) with SIGINT
# ignored, and every process below inherits that: a test's child that relies on Python's
# default KeyboardInterrupt then ignores the SIGINT that stops it (graph_run's stand-in waited
# out its 60 s grace). A handler here is reset to the default in every child at exec.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
os.environ['ROS_DOMAIN_ID'] = str(graph_run.draw_domain())


@pytest.fixture
def ros_domain_id() -> int:
    """A ROS domain id for one test's processes, distinct from the session's in-process one."""
    return graph_run.draw_domain({int(os.environ['ROS_DOMAIN_ID'])})


@pytest.fixture
def ros_env(ros_domain_id: int) -> dict:
    """Environment for subprocesses of one test: loopback discovery and its own domain."""
    return graph_run.graph_env(ros_domain_id)


@pytest.fixture(scope='session')
def graph_runs(tmp_path_factory) -> graph_run.RunCache:
    """Whole ``mmr run`` runs shared by the session (``graph_run.RunCache``)."""
    return graph_run.RunCache(tmp_path_factory)


@pytest.fixture(scope='session')
def ch4_vdc_run(graph_runs):
    """The full Ch. 4 simulation run (22 s of sim time, VDC, 30 % mismatch, recorded, the
    contact wrenches the sim's): ``(out, metrics, stdout)``. Shared by the closed-loop and the
    force-observer tests (every controller publishes its observer's estimate, so the bag has
    both wrenches)."""
    run = graph_runs.get('ch4_sim', '--law', 'vdc', name='vdc')
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    return run.out, run.metrics, run.stdout


# The marker check ---------------------------------------------------------------------------


def _refuse(nodeid: str, what: str):
    def refused(*args, **kwargs):
        raise pytest.fail.Exception(
            f'{nodeid} {what} but is not marked system: add @pytest.mark.system '
            '(or pytestmark = pytest.mark.system for the module)',
            pytrace=False,
        )

    return refused


@contextmanager
def _guard(item: pytest.Item):
    if item.get_closest_marker('system') is not None:
        yield
        return
    patches = [
        (subprocess.Popen, '_execute_child', 'starts a subprocess'),
        (os, 'system', 'starts a subprocess (os.system)'),
        (os, 'fork', 'forks a process'),
        (os, 'posix_spawn', 'spawns a process'),
        (os, 'posix_spawnp', 'spawns a process'),
    ]
    try:  # imported here, so that a test importing rclpy only in its body is guarded too
        from rclpy.context import Context
    except ImportError:  # no ROS 2 on this machine: no context to guard
        pass
    else:
        patches.append((Context, 'init', 'initialises an rclpy context (DDS)'))
    saved = [(obj, name, getattr(obj, name)) for obj, name, _ in patches if hasattr(obj, name)]
    for obj, name, what in patches:
        if hasattr(obj, name):
            setattr(obj, name, _refuse(item.nodeid, what))
    try:
        yield
    finally:
        for obj, name, original in saved:
            setattr(obj, name, original)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item):
    with _guard(item):
        return (yield)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item):
    with _guard(item):
        return (yield)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_teardown(item, nextitem):
    with _guard(item):
        return (yield)


# pytest-xdist: groups and order ---------------------------------------------------------------

#: Files run as one work unit: those that share a session run (``ch4_vdc_run``), so the run is
#: made once, and the real-time ones (``real_time``): the hw node's, so that no hw node runs
#: beside the lab twin (the twin's SCHED_RR preempts every normal process, and a hw node missing
#: its guardian's 0.5 s heartbeat is killed: CI, 2026-12-24, one was, in its start-up, with the
#: twin tests probably on the other worker), and the run whose control loop is SCHED_RR itself,
#: so that it and the twin never take each other's cores.
SHARED_RUNS = {
    'tests/test_closed_loop.py': 'ch4_vdc_run',
    'tests/test_force_observer_system.py': 'ch4_vdc_run',
    'tests/test_hw_node.py': 'real_time',
    'tests/test_hw_system.py': 'real_time',
    'tests/test_twin_system.py': 'real_time',
    'tests/test_realtime_run.py': 'real_time',
}
#: The work units that take longest, longest first (``--durations`` of a full ``make test``):
#: handed out first; everything else follows, files with system tests before the others.
LONGEST_FIRST = [
    'ch4_vdc_run',
    'tests/test_laws_system.py',
    'tests/test_sliding_mode_system.py',
    'tests/test_formation_system.py',
    'real_time',
    'tests/test_run_stop.py',
]


def _unit(nodeid: str) -> str:
    """The work unit of a test: its file, or its shared run's name."""
    path = nodeid.split('::', 1)[0]
    return SHARED_RUNS.get(path, path)


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    """Whole files to a worker (their module fixtures run once), :data:`SHARED_RUNS` together,
    in the order of the collection (sorted below). xdist's own ``loadgroup`` would do it by
    marks, but it reads the ``_nodeid`` that pytest 9 no longer has."""
    from xdist.scheduler import LoadScopeScheduling

    class FileUnits(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            return _unit(nodeid)

    return FileUnits(config, log)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if 'PYTEST_XDIST_WORKER' not in os.environ:
        return

    def rank(item: pytest.Item) -> int:
        unit = _unit(item.nodeid)
        if unit in LONGEST_FIRST:
            return LONGEST_FIRST.index(unit)
        return len(LONGEST_FIRST) + (item.get_closest_marker('system') is None)

    items.sort(key=rank)  # stable: each file keeps its own order; the same in every worker
