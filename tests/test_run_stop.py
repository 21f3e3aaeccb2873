# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""``/coordinator/stop`` ends an ``mmr run``: before, the coordinator froze the trajectory but
the run never ended (its watcher waited for ``finished``). Now every node is stopped, the run
exits with STOPPED_EXIT_CODE (4) saying when, and metrics.json says ``complete: false``."""

import time

import pytest
import rclpy
from graph_run import start
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_srvs.srv import Trigger

from mmr_bringup.cli import STOPPED_EXIT_CODE

pytestmark = pytest.mark.system


def test_coordinator_stop_ends_the_run_with_its_own_code(tmp_path, ros_env, ros_domain_id):
    out = tmp_path / 'run'
    run = start(['run', 'ch4_sim', '--duration', '30', '--no-record', '--out', str(out)], ros_env)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=ros_domain_id)
    node = Node('operator', context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    try:
        client = node.create_client(Trigger, '/coordinator/stop')
        answer = None
        t_end = time.monotonic() + 240
        while time.monotonic() < t_end and run.proc.poll() is None:
            if client.wait_for_service(timeout_sec=1.0):
                future = client.call_async(Trigger.Request())
                executor.spin_until_future_complete(future, timeout_sec=10.0)
                answer = future.result()
                if answer is not None and answer.success:
                    break  # stopped while running ('not running (phase waiting)' before)
            time.sleep(0.5)
        assert answer is not None and answer.success, answer
        result = run.wait()
    finally:
        run.kill()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert result.returncode == STOPPED_EXIT_CODE, result.output
    assert 'mmr run: stopped by /coordinator/stop at t = ' in result.stderr
    m = result.metrics
    assert m is not None and m['complete'] is False
    assert m['failure'].startswith('stopped by /coordinator/stop at t = ')
    t_stop = float(m['failure'].split('t = ')[1].split(' s')[0])
    assert 0.0 <= t_stop < 30.0
    # Every node stopped cleanly on the way out (SIGINT), none was killed.
    assert set(m['exit_codes'].values()) <= {0, -2}, m['exit_codes']
