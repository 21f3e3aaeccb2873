# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""``LeanExecutor`` serves what rclpy's single-threaded executor serves: subscriptions, timers,
services, clients, parameters, entities made while it spins, coroutine callbacks, errors out of
callbacks, and shutdown. Each test runs two nodes in one rclpy context of its own (real DDS,
this session's domain)."""

import threading
import time

import pytest
import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.context import Context
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Int32
from std_srvs.srv import Trigger

from mmr_ros.executor import LeanExecutor

pytestmark = pytest.mark.system

QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture
def graph():
    ctx = Context()
    rclpy.init(context=ctx)
    a = rclpy.create_node('lean_a', context=ctx)
    b = rclpy.create_node('lean_b', context=ctx)
    ex = LeanExecutor(context=ctx)
    ex.add_node(a)
    ex.add_node(b)
    yield ctx, a, b, ex
    ex.shutdown(timeout_sec=0.0)
    a.destroy_node()
    b.destroy_node()
    rclpy.try_shutdown(context=ctx)


def _spin_until(ex, cond, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, 'condition not reached'
        ex.spin_once(timeout_sec=0.05)


def _matched(ex, pub):
    _spin_until(ex, lambda: pub.get_subscription_count() > 0)


def test_subscription_gets_every_message_in_order(graph):
    _ctx, a, b, ex = graph
    got = []
    b.create_subscription(Int32, 'n', lambda m: got.append(m.data), QOS)
    pub = a.create_publisher(Int32, 'n', QOS)
    _matched(ex, pub)
    for i in range(40):
        pub.publish(Int32(data=i))
    _spin_until(ex, lambda: len(got) == 40)
    assert got == list(range(40))


def test_entities_made_while_spinning_are_served_and_destroyed_ones_dropped(graph):
    _ctx, a, b, ex = graph
    ex.spin_once(timeout_sec=0.0)  # the wait set exists before the subscription does
    got = []
    sub = b.create_subscription(Int32, 'late', lambda m: got.append(m.data), QOS)
    pub = a.create_publisher(Int32, 'late', QOS)
    _matched(ex, pub)
    pub.publish(Int32(data=7))
    _spin_until(ex, lambda: got == [7])
    b.destroy_subscription(sub)
    pub.publish(Int32(data=8))
    for _ in range(10):
        ex.spin_once(timeout_sec=0.02)
    assert got == [7]


def test_timer_fires_and_a_cancelled_timer_does_not(graph):
    _ctx, a, _b, ex = graph
    ticks = []
    tmr = a.create_timer(0.01, lambda: ticks.append(1))
    _spin_until(ex, lambda: len(ticks) >= 5)
    tmr.cancel()
    n = len(ticks)
    for _ in range(10):
        ex.spin_once(timeout_sec=0.02)
    assert len(ticks) == n


def test_service_answers_a_client_and_the_future_completes(graph):
    _ctx, a, b, ex = graph
    calls = []

    def on_call(_req, res):
        calls.append(1)
        res.success, res.message = True, f'call {len(calls)}'
        return res

    a.create_service(Trigger, 'go', on_call)
    cli = b.create_client(Trigger, 'go')
    _spin_until(ex, cli.service_is_ready)
    for i in (1, 2):
        fut = cli.call_async(Trigger.Request())
        ex.spin_until_future_complete(fut, timeout_sec=20.0)
        assert fut.done() and fut.result().message == f'call {i}'


def test_parameter_service_sets_a_parameter(graph):
    _ctx, a, b, ex = graph
    a.declare_parameter('gain', 1.0)
    cli = b.create_client(SetParameters, '/lean_a/set_parameters')
    _spin_until(ex, cli.service_is_ready)
    req = SetParameters.Request()
    req.parameters = [
        Parameter(
            name='gain',
            value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=2.5),
        )
    ]
    fut = cli.call_async(req)
    ex.spin_until_future_complete(fut, timeout_sec=20.0)
    assert fut.result().results[0].successful
    assert a.get_parameter('gain').value == 2.5


def test_coroutine_callback_runs(graph):
    _ctx, a, b, ex = graph
    got = []

    async def on_msg(m):
        got.append(m.data)

    b.create_subscription(Int32, 'co', on_msg, QOS)
    pub = a.create_publisher(Int32, 'co', QOS)
    _matched(ex, pub)
    pub.publish(Int32(data=3))
    _spin_until(ex, lambda: got == [3])


def test_an_error_in_a_callback_propagates(graph):
    _ctx, a, b, ex = graph

    def boom(_m):
        raise RuntimeError('callback failed')

    b.create_subscription(Int32, 'boom', boom, QOS)
    pub = a.create_publisher(Int32, 'boom', QOS)
    _matched(ex, pub)
    pub.publish(Int32(data=1))
    with pytest.raises(RuntimeError, match='callback failed'):
        _spin_until(ex, lambda: False)


def test_spin_returns_on_context_shutdown_from_another_thread(graph):
    ctx, _a, _b, ex = graph
    done = threading.Event()

    def spin():
        try:
            ex.spin()
        except rclpy.executors.ExternalShutdownException:
            pass
        done.set()

    t = threading.Thread(target=spin, daemon=True)
    t.start()
    time.sleep(0.2)
    assert not done.is_set()  # blocked in its wait, not returned early
    rclpy.shutdown(context=ctx)
    assert done.wait(10.0), 'spin() did not return after the context shut down'


@pytest.mark.parametrize(('batch_period', 'wake_ups'), [(0.0, 30), (0.05, 1)])
def test_batch_period_takes_every_queued_message_in_one_wake_up(batch_period, wake_ups):
    ctx = Context()
    rclpy.init(context=ctx)
    a = rclpy.create_node('batch_a', context=ctx)
    b = rclpy.create_node('batch_b', context=ctx)
    ex = LeanExecutor(context=ctx, batch_period=batch_period)
    ex.add_node(a)
    ex.add_node(b)
    try:
        got, wakes = [], []
        b.create_subscription(Int32, 'batch', lambda m: got.append((m.data, len(wakes))), QOS)
        pub = a.create_publisher(Int32, 'batch', QOS)
        _matched(ex, pub)
        for i in range(30):
            pub.publish(Int32(data=i))
        time.sleep(0.2)  # all 30 queued before the next wait
        t0 = time.monotonic()
        while len(got) < 30:
            assert time.monotonic() - t0 < 20.0, got
            wakes.append(None)
            ex.spin_once(timeout_sec=0.5)
        assert [n for n, _ in got] == list(range(30))  # every one, oldest first
        # rclpy's way (and batch_period 0): one message a wake-up; batched: all in one
        assert len({w for _, w in got}) == wake_ups
    finally:
        ex.shutdown(timeout_sec=0.0)
        a.destroy_node()
        b.destroy_node()
        rclpy.try_shutdown(context=ctx)


@pytest.mark.parametrize('bad', [-0.01, float('nan')])
def test_batch_period_must_not_be_negative(bad):
    with pytest.raises(ValueError, match='batch_period'):
        LeanExecutor(batch_period=bad)
