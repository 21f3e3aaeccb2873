# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""``LeanExecutor``: rclpy's single-threaded executor without the per-callback rebuild.

rclpy's ``SingleThreadedExecutor`` (Jazzy 7.1) rebuilds its wait set in Python for every
callback: it walks every node's entities, enters each handle, sizes a new ``WaitSet``, wraps the
callback in a ``Task`` and checks callback groups. On this 2-core machine that costs about as
much as the message itself (a ping-pong of ``sensor_msgs/JointState`` between two processes:
813 µs of CPU per round trip on the answering side with ``rclpy.spin``, 397 µs with a wait set
kept between waits; docs/sim.md). A lockstep period of the graph is a chain of such callbacks.

This executor keeps the entity list, the entered handles and the ``WaitSet`` between waits and
rebuilds them only when the executor's guard condition fires (rclpy triggers it on
``add_node``, on every entity a node creates or destroys, and on shutdown) or a handle turns
out destroyed. One ``spin_once`` waits once and runs **every** ready callback (timers first,
then subscriptions, services, clients, guard conditions, waitables), each exactly as rclpy
would: the same takes, the same service responses, the same futures. Callback groups are not
consulted: one thread runs every callback, so no two ever overlap (as in rclpy's
single-threaded executor). Coroutine callbacks run as rclpy's ``Task``.

With ``batch_period`` > 0 (a node off the control loop: the recorder) it waits at most once per
``batch_period`` and then takes **every** queued message of each ready subscription, oldest
first, not one: one wake-up for many messages. Messages wait up to that long (their queues must
hold that many), services answer up to that late.

It uses rclpy's wait-set binding (``rclpy.impl.implementation_singleton``), an internal API
of rclpy; ``tests`` in mmr_ros pin its behaviour (subscriptions, timers, services, clients,
parameters, waking on new entities, shutdown).
"""

from __future__ import annotations

import inspect
import time
from contextlib import ExitStack

from rclpy.exceptions import InvalidHandle
from rclpy.executors import Executor, ExternalShutdownException, TimeoutObject
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.task import Task
from rclpy.utilities import timeout_sec_to_nsec
from rclpy.waitable import NumberOfEntities

__all__ = ['LeanExecutor']


class _Plan:
    """The entities of one wait set, their entered handles, and the wait set."""

    def __init__(self, executor: LeanExecutor) -> None:
        self.stack = ExitStack()
        subs, timers, clients, services, guards, waitables = [], [], [], [], [], []
        for node in executor.get_nodes():
            subs.extend(node.subscriptions)
            timers.extend(node.timers)
            clients.extend(node.clients)
            services.extend(node.services)
            guards.extend(node.guards)
            waitables.extend(node.waitables)
        guards.extend((executor._guard, executor._sigint_gc))
        try:
            for e in (*subs, *timers, *clients, *services, *guards):
                self.stack.enter_context(e.handle)
            for w in waitables:
                self.stack.enter_context(w)
            self.stack.enter_context(executor.context.handle)
        except InvalidHandle:
            # Destroyed while we gathered: the destroy woke the guard, so the next wait rebuilds.
            self.stack.close()
            raise
        count = NumberOfEntities(len(subs), len(guards), len(timers), len(clients), len(services))
        for w in waitables:
            count += w.get_num_entities()
        self.wait_set = _rclpy.WaitSet(
            count.num_subscriptions,
            count.num_guard_conditions,
            count.num_timers,
            count.num_clients,
            count.num_services,
            count.num_events,
            executor.context.handle,
        )
        self.subs = {s.handle.pointer: s for s in subs}
        self.timers = {t.handle.pointer: t for t in timers}
        self.clients = {c.handle.pointer: c for c in clients}
        self.services = {s.handle.pointer: s for s in services}
        self.guards = {g.handle.pointer: g for g in guards}
        self.waitables = waitables
        self._handles = (
            [s.handle for s in subs],
            [c.handle for c in clients],
            [s.handle for s in services],
            [t.handle for t in timers],
            [g.handle for g in guards],
        )

    def fill(self) -> None:
        ws = self.wait_set
        ws.clear_entities()
        subs, clients, services, timers, guards = self._handles
        for h in subs:
            ws.add_subscription(h)
        for h in clients:
            ws.add_client(h)
        for h in services:
            ws.add_service(h)
        for h in timers:
            ws.add_timer(h)
        for h in guards:
            ws.add_guard_condition(h)
        for w in self.waitables:
            w.add_to_wait_set(ws)

    def close(self) -> None:
        self.stack.close()


class LeanExecutor(Executor):
    """Single-threaded executor that keeps its wait set between waits (see the module doc)."""

    #: Messages taken from one subscription in one wake-up at most, with ``batch_period``
    #: (a publisher faster than the takes cannot hold the executor on one subscription).
    BATCH_TAKES = 1000

    def __init__(self, *, context=None, batch_period: float = 0.0) -> None:
        if not batch_period >= 0.0:
            self._sigint_gc = None  # read by rclpy's Executor.__del__; never made here
            raise ValueError(f'batch_period must be >= 0 [s], got {batch_period!r}')
        super().__init__(context=context)
        self._plan: _Plan | None = None
        self._batch_ns = int(batch_period * 1e9)
        self._woke_ns: int | None = None

    # --- the public spinning API (rclpy's Executor calls these) --------------------------------
    def spin_once(self, timeout_sec: float | None = None) -> None:
        """Wait up to ``timeout_sec`` (forever if None or negative) and run every ready callback."""
        self._spin(timeout_sec)

    def spin_once_until_future_complete(self, future, timeout_sec=None) -> None:
        future.add_done_callback(lambda _f: self.wake())
        if not future.done():
            self._spin(timeout_sec)

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        self._drop_plan()
        return super().shutdown(timeout_sec)

    # --- one wait ------------------------------------------------------------------------------
    def _drop_plan(self) -> None:
        if self._plan is not None:
            self._plan.close()
            self._plan = None

    def _spin(self, timeout_sec) -> None:
        if self._is_shutdown or not self._context.ok():
            return
        if self._run_tasks():
            return
        if isinstance(timeout_sec, TimeoutObject):
            timeout_sec = timeout_sec.timeout
        timeout_ns = timeout_sec_to_nsec(timeout_sec)
        if self._batch_ns and self._woke_ns is not None:
            rest = self._woke_ns + self._batch_ns - time.monotonic_ns()
            if rest > 0:
                time.sleep(rest * 1e-9)
                timeout_ns = -1 if timeout_ns < 0 else max(0, timeout_ns - rest)
        try:
            if self._plan is None:
                self._plan = _Plan(self)
            plan = self._plan
            plan.fill()
            plan.wait_set.wait(timeout_ns)
        except InvalidHandle:
            self._drop_plan()
            return
        self._woke_ns = time.monotonic_ns()
        if self._is_shutdown:
            return
        if not self._context.ok():
            raise ExternalShutdownException()
        ws = plan.wait_set
        timers = ws.get_ready_entities('timer')
        subs = ws.get_ready_entities('subscription')
        services = ws.get_ready_entities('service')
        clients = ws.get_ready_entities('client')
        guards = ws.get_ready_entities('guard_condition')
        ready_waitables = [w for w in plan.waitables if w.is_ready(ws)]
        try:
            for p in timers:
                self._timer(plan.timers[p])
            for p in subs:
                self._subscription(plan.subs[p])
            for p in services:
                self._service(plan.services[p])
            for p in clients:
                self._client(plan.clients[p])
            for p in guards:
                g = plan.guards[p]
                if g is self._guard:
                    # Entities added or destroyed, a task queued, or shutdown: rebuild.
                    self._drop_plan()
                elif g is not self._sigint_gc and g.callback is not None:
                    self._call(g.callback)
            for w in ready_waitables:
                self._waitable(w)
        except InvalidHandle:
            self._drop_plan()

    # --- the takes, as rclpy's Executor does them ----------------------------------------------
    def _call(self, fn, *args):
        if inspect.iscoroutinefunction(fn):
            task = Task(fn, args, executor=self)
            task()
            if not task.done():
                with self._tasks_lock:
                    self._tasks.append((task, None, None))
            elif task.exception() is not None:
                raise task.exception()
            return task.result() if task.done() else None
        return fn(*args)

    def _timer(self, tmr) -> None:
        with tmr.handle:
            if not tmr.handle.is_timer_ready():
                return
            tmr.handle.call_timer()
        self._call(tmr.callback)

    def _subscription(self, sub) -> None:
        for _ in range(self.BATCH_TAKES if self._batch_ns else 1):
            with sub.handle:
                info = sub.handle.take_message(sub.msg_type, sub.raw)
            if info is None:
                return
            if sub._callback_type is sub.CallbackType.MessageOnly:
                self._call(sub.callback, info[0])
            else:
                self._call(sub.callback, *info)

    def _service(self, srv) -> None:
        with srv.handle:
            request, header = srv.handle.service_take_request(srv.srv_type.Request)
        if header is None:
            return
        response = self._call(srv.callback, request, srv.srv_type.Response())
        srv.send_response(response, header)

    def _client(self, client) -> None:
        with client.handle:
            header, response = client.handle.take_response(client.srv_type.Response)
        if header is None:
            return
        try:
            future = client.get_pending_request(header.request_id.sequence_number)
        except KeyError:
            return  # cancelled
        future._set_executor(self)
        future.set_result(response)

    def _waitable(self, w) -> None:
        data = w.take_data()
        for future in w._futures:
            future._set_executor(self)
        self._call(w.execute, data)

    def _run_tasks(self) -> bool:
        """Run the queued tasks (done-callbacks of futures, coroutines); True if any ran."""
        with self._tasks_lock:
            tasks = [t for t, _e, _n in self._tasks if not t.executing() and not t.done()]
        for task in tasks:
            task()
            if task.done() and task.exception() is not None:
                raise task.exception()
        if tasks:
            with self._tasks_lock:
                self._tasks = [x for x in self._tasks if not x[0].done() and not x[0].cancelled()]
        return bool(tasks)
