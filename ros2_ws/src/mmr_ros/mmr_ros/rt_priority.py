# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The round-robin real-time class a process takes when ``MMR_RT_PRIORITY`` asks for it: the
control loop's nodes (:func:`mmr_ros.node_main.spin_node`), the hw node's guardian and the
network test bed's switch. Only ``os``: the guardian, a safety process, imports no rclpy."""

from __future__ import annotations

import os
import sys

__all__ = ['RT_PRIORITY_ENV', 'rt_priority_asked', 'take_rt_priority']

#: Set by ``mmr run --rt-priority`` in the environment of the control loop's nodes of a real-time
#: run (docs/sim.md "Real time"): the SCHED_RR priority 1..99 each takes at its start.
RT_PRIORITY_ENV = 'MMR_RT_PRIORITY'


def rt_priority_asked(environ=os.environ) -> int:
    """The SCHED_RR priority :data:`RT_PRIORITY_ENV` asks for (unset, empty or 0: 0, none).
    Raises ValueError for a value that is not 0..99."""
    raw = environ.get(RT_PRIORITY_ENV, '').strip()
    if not raw:
        return 0
    try:
        priority = int(raw)
    except ValueError:
        priority = -1
    if not 0 <= priority <= 99:
        raise ValueError(
            f'{RT_PRIORITY_ENV}={raw!r}: expected 0 (none) or a SCHED_RR priority 1..99'
        )
    return priority


def take_rt_priority(prog: str, environ=os.environ) -> str | None:
    """Put every thread of this process in the round-robin real-time class at the priority
    :data:`RT_PRIORITY_ENV` names (:func:`rt_priority_asked`); threads started later inherit it
    from the thread that starts them. Returns the line it printed on stderr (the node's log), or
    None (nothing asked). Refused (neither root nor CAP_SYS_NICE, nor an RLIMIT_RTPRIO that
    high): the process runs at normal priority and says so. Raises ValueError for a value that
    is not 0..99.

    :func:`mmr_ros.node_main.spin_node` calls it once the node is built, before it spins: a
    start-up (imports, its model, the sim's world) in the real-time class took whole 100 ms
    round-robin slices from the loop nodes already running on its core (CI: a controller's
    executor held off 0.1 s at the start rejected its inputs as ahead of its stale clock)."""
    priority = rt_priority_asked(environ)
    if priority == 0:
        return None
    try:
        tids = [int(t) for t in os.listdir('/proc/self/task')]
    except OSError:
        tids = [0]  # no /proc: this thread only
    try:
        for tid in tids:
            try:
                os.sched_setscheduler(tid, os.SCHED_RR, os.sched_param(priority))
            except ProcessLookupError:
                pass  # a thread that ended meanwhile
        line = f'{prog}: SCHED_RR priority {priority} ({RT_PRIORITY_ENV})'
    except (OSError, AttributeError) as exc:
        why = getattr(exc, 'strerror', None) or str(exc)
        line = (
            f'{prog}: {RT_PRIORITY_ENV}={priority}: the real-time class was refused ({why}): '
            'normal priority'
        )
    print(line, file=sys.stderr, flush=True)
    return line
