# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The ``main`` of the mmr nodes, written once."""

from __future__ import annotations

import faulthandler
import os
import signal
import sys
import threading
import time
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from mmr_ros.executor import LeanExecutor
from mmr_ros.rt_priority import RT_PRIORITY_ENV, rt_priority_asked, take_rt_priority

__all__ = [
    'FAULT_EXIT_CODE',
    'FINISHED_EXIT_CODES',
    'PARENT_ENV',
    'RT_PRIORITY_ENV',
    'TEARDOWN_EXIT_CODE',
    'TEARDOWN_SIGNAL',
    'TEARDOWN_LIMIT_S',
    'NodeFault',
    'spin',
    'spin_node',
    'rt_priority_asked',
    'take_rt_priority',
    'watch_parent',
]

#: Set by ``mmr run`` (and the formation runner) to their own pid in every node's environment.
PARENT_ENV = 'MMR_PARENT_PID'

#: Exit code of a node that stopped on a :class:`NodeFault` (1: bad parameter or crash).
FAULT_EXIT_CODE = 3

#: How long a node's teardown (``destroy_node``, then rclpy's shutdown) may take [s]. Fast DDS
#: can deadlock deleting a reliable writer or reader while the matched endpoints of other
#: processes are deleted at the same moment (seen in CI: a state publisher stuck 20 s in
#: ``Publisher.destroy`` while the live view, its reader, stopped beside it; eProsima/Fast-DDS
#: #6193 is of this kind). The node's own last work (the hw node's safe stop, the recorder's
#: bag) is done before its endpoints are destroyed, so such a node is ended, not waited for.
#: The limit bounds that work too: a hw node ended during its safe stop leaves the servos to
#: its guardian, which broadcasts torque off when the node's process ends (docs/safety.md).
TEARDOWN_LIMIT_S = 5.0
#: Exit code of a node whose work ended cleanly but whose teardown passed
#: :data:`TEARDOWN_LIMIT_S` (its stacks are in its log): ``mmr run`` warns, and does not fail.
TEARDOWN_EXIT_CODE = 4
#: The return code of a node ended in a teardown stuck with the GIL held (see :func:`_teardown`).
TEARDOWN_SIGNAL = -signal.SIGALRM
#: The return codes of a node that did its work and stopped when asked: 0, or its DDS teardown
#: ended by the limit above (``mmr run`` warns and does not fail; Fast DDS's deadlock is not the
#: node's fault). ``mmr run`` also takes ``-SIGINT`` (a node interrupted before its handlers).
FINISHED_EXIT_CODES = (0, TEARDOWN_EXIT_CODE, TEARDOWN_SIGNAL)


class NodeFault(Exception):
    """Raised from a callback: the node cannot go on safely (its message says why). The node
    stops publishing at once, :func:`spin_node` prints ``<prog>: fault: <message>`` on stderr
    and exits with :data:`FAULT_EXIT_CODE`; what the robots then do is the backend's safe stop on
    missing commands (docs/safety.md)."""


#: Set once SIGINT or SIGTERM arrived: from then on an error out of rclpy is the shutdown.
_stopping = False
#: The signal that makes a node print every thread's stack (faulthandler) and go on.
STACKS_SIGNAL = signal.SIGUSR1


def _on_stop_signal(signum, frame) -> None:
    global _stopping
    _stopping = True
    raise KeyboardInterrupt


def watch_parent(period: float = 1.0) -> threading.Thread | None:
    """Stop this process (SIGTERM to itself: the clean shutdown) once the supervisor that
    started it is gone, so a killed ``mmr run`` leaves no node behind (seen: a run killed by a
    test timeout left its four nodes spinning for 80 minutes).

    Active only when :data:`PARENT_ENV` names the parent pid (the nodes run each in their own
    session, so the supervisor's death sends them nothing); a node started by hand, ``ros2 run``
    or ``ros2 launch`` is left alone. Returns the watcher thread, or None.
    """
    try:
        parent = int(os.environ.get(PARENT_ENV, ''))
    except ValueError:
        return None
    if os.getppid() != parent:
        return None  # not (or no longer) the child of that supervisor

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(period)
        print(f'parent {parent} is gone: stopping', file=sys.stderr, flush=True)
        os.kill(os.getpid(), signal.SIGTERM)

    t = threading.Thread(target=watch, name='watch_parent', daemon=True)
    t.start()
    return t


def spin(node: Node, batch_period: float = 0.0) -> None:
    """Spin ``node`` on a :class:`~mmr_ros.executor.LeanExecutor` until shutdown (with its
    ``batch_period`` [s])."""
    executor = LeanExecutor(context=node.context, batch_period=batch_period)
    executor.add_node(node)
    try:
        executor.spin()
    finally:
        executor.shutdown(timeout_sec=0.0)


def spin_node(
    make_node: Callable[[], Node],
    prog: str,
    args=None,
    run: Callable[[Node], object] = spin,
) -> None:
    """Init rclpy, build the node, ``run`` it (default: :func:`spin`) until shutdown, clean up.

    A ``ValueError`` while building the node is a bad parameter: one line ``<prog>: <message>``
    on stderr and exit code 1, nothing left running. A signal can land inside a take or a
    publish: the KeyboardInterrupt then surfaces from pybind11 as a RuntimeError ("Unable to
    convert call argument"). Such an error after SIGINT/SIGTERM is the shutdown, not a fault;
    a :class:`NodeFault` out of a callback ends the node with exit code 3 and its message;
    anything else raised while the context is up is a real error and propagates.
    """
    # Ours alone: rclpy.init below installs none (_StopSignalWake says why).
    signal.signal(signal.SIGINT, _on_stop_signal)
    signal.signal(signal.SIGTERM, _on_stop_signal)
    # SIGUSR1: every thread's stack on stderr (the node's log), from C, even while the main
    # thread is blocked in a call that holds off Python's handlers: what mmr run asks of a node
    # that does not stop after SIGINT (STACKS_SIGNAL), before it escalates.
    faulthandler.register(STACKS_SIGNAL, all_threads=True)
    # A crash (SIGSEGV, SIGABRT, ...) prints every thread's stack before the process ends with
    # the signal's code (CI: a recorder's -11 in its shutdown left one log line, no stack).
    faulthandler.enable(all_threads=True)
    try:
        rt_priority_asked()  # a bad value before anything starts
    except ValueError as e:
        print(f'{prog}: {e}', file=sys.stderr)
        sys.exit(1)
    watch_parent()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = make_node()
    except ValueError as e:
        print(f'{prog}: {e}', file=sys.stderr)
        rclpy.try_shutdown()
        sys.exit(1)
    take_rt_priority(prog)  # built: the loop's class from its first period on
    wake = _StopSignalWake(node)
    fault: NodeFault | None = None
    try:
        run(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except NodeFault as e:
        fault = e
    except Exception:
        if rclpy.ok() and not _stopping:
            raise
    finally:
        wake.close()
        _teardown(node, prog, fault)
    if fault is not None:
        print(f'{prog}: fault: {fault}', file=sys.stderr, flush=True)
        sys.exit(FAULT_EXIT_CODE)


class _StopSignalWake:
    """Wakes the node's executor when SIGINT or SIGTERM arrives, so that :func:`_on_stop_signal`
    (a Python handler: it runs once the main thread is back in Python) ends the spin at once.

    rclpy's own handlers do this from a C++ thread of theirs, which also shuts every context
    down there, and it walks rclpy's list of guard conditions without a lock while the main
    thread, leaving its spin, unregisters the executor's and frees that list (rclpy 7.1
    ``signal_handler.cpp``: ``trigger_guard_conditions`` against ``unregister_sigint_guard_
    condition``): CI, a controller's segfault in a thread with no Python frame, its main thread
    just out of its spin (a recorder's -11 at Ctrl-C before left no stack to tell). So
    :func:`spin_node` starts rclpy without them
    (``SignalHandlerOptions.NO``) and this takes their one needed part: Python's C handler writes
    the signal to a wake-up pipe, a thread here reads it and triggers a guard condition of the
    node (every executor waits on it), under a lock that :meth:`close` takes before the node is
    destroyed."""

    def __init__(self, node: Node) -> None:
        self._read, write = os.pipe()
        os.set_blocking(write, False)
        self._write = write
        self._lock = threading.Lock()
        self._gc = node.create_guard_condition(lambda: None)
        signal.set_wakeup_fd(write, warn_on_full_buffer=False)
        threading.Thread(target=self._watch, name='stop_signal_wake', daemon=True).start()

    def _watch(self) -> None:
        try:
            while os.read(self._read, 64):
                with self._lock:
                    if self._gc is None:
                        return
                    self._gc.trigger()
        except OSError:
            pass
        finally:
            os.close(self._read)

    def close(self) -> None:
        """No more wake-ups (the node and its guard condition go next)."""
        signal.set_wakeup_fd(-1)
        with self._lock:
            self._gc = None
        os.close(self._write)  # the reader sees the end


def _teardown(node: Node, prog: str, fault: NodeFault | None) -> None:
    """``destroy_node`` and rclpy's shutdown, bounded by :data:`TEARDOWN_LIMIT_S`.

    Past the limit a watcher thread prints why with every thread's stack and ends the process
    at once (``os._exit``) with :data:`TEARDOWN_EXIT_CODE`; a node that had failed already
    prints its ``fault`` line last (what ``mmr run`` quotes) and keeps
    :data:`FAULT_EXIT_CODE`. Should the stuck call hold the GIL, so that no Python thread runs,
    faulthandler's C timer prints the stacks 1 s later and SIGALRM ends the process 2 s later
    (return code ``-SIGALRM``, :data:`TEARDOWN_SIGNAL`; a node that had failed: exit code 1).
    """
    done = threading.Event()

    def watch() -> None:
        if done.wait(TEARDOWN_LIMIT_S):
            return
        print(
            f'{prog}: teardown did not end within {TEARDOWN_LIMIT_S:g} s (stuck destroying '
            'its DDS endpoints; stacks below): ending the process without it',
            file=sys.stderr,
            flush=True,
        )
        faulthandler.dump_traceback(all_threads=True)
        sys.stdout.flush()
        if fault is not None:
            print(f'{prog}: fault: {fault}', file=sys.stderr, flush=True)
            os._exit(FAULT_EXIT_CODE)
        os._exit(TEARDOWN_EXIT_CODE)

    if fault is None:
        # A stuck call that holds the GIL lets no Python thread run: faulthandler's C timer
        # dumps the stacks 1 s past the limit and the kernel ends the process 1 s later by
        # SIGALRM (default action, no Python needed), which ``mmr run`` reads as the same
        # stuck teardown as TEARDOWN_EXIT_CODE (CI, a loaded machine: faulthandler's exit 1
        # made a finished run fail).
        faulthandler.dump_traceback_later(TEARDOWN_LIMIT_S + 1.0, exit=False)
        signal.signal(signal.SIGALRM, signal.SIG_DFL)
        signal.setitimer(signal.ITIMER_REAL, TEARDOWN_LIMIT_S + 2.0)
    else:  # a node that failed already keeps failing: faulthandler ends it with exit code 1
        faulthandler.dump_traceback_later(TEARDOWN_LIMIT_S + 2.0, exit=True)
    threading.Thread(target=watch, name='teardown_limit', daemon=True).start()
    try:
        node.destroy_node()
        rclpy.try_shutdown()
    finally:
        done.set()
        faulthandler.cancel_dump_traceback_later()
        if fault is None:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
