# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""An operator ends an ``mmr run``.

* ``/coordinator/stop``: before, the coordinator froze the trajectory but the run never ended
  (its watcher waited for ``finished``). Now every node is stopped, the run exits with
  STOPPED_EXIT_CODE (4) saying when, and metrics.json says ``complete: false``.
* the emergency stop (``/estop`` topic, ``/sim/estop`` service; mmr_ros.estop): every robot at
  zero torque from the control period it arrived in (no joint state after it carries a torque),
  the run ends with ESTOP_EXIT_CODE (5) naming it.
* the divergence guard: the object beyond the scenario's bound sends the same stop, and the run
  fails (1) naming the bound.
"""

import re
import time
from pathlib import Path

import pytest
import rclpy
import yaml
from graph_run import start
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from mmr_bringup.cli import ESTOP_EXIT_CODE, STOPPED_EXIT_CODE
from mmr_bringup.graph import TEAM_STOP_LOCKSTEP_MISSES
from mmr_msgs.msg import CoordinatorStatus, SimStatus
from mmr_ros import qos
from mmr_ros.node_main import FINISHED_EXIT_CODES

pytestmark = pytest.mark.system

SCENARIOS = Path(__file__).resolve().parents[1] / 'ros2_ws/src/mmr_bringup/scenarios'


def _operator(domain_id: int):
    """An operator's node in the run's domain, with its own context and executor."""
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    node = Node('operator', context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    return ctx, node, executor


def _close(ctx, node, executor) -> None:
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)


def test_coordinator_stop_ends_the_run_with_its_own_code(tmp_path, ros_env, ros_domain_id):
    out = tmp_path / 'run'
    run = start(['run', 'ch4_sim', '--duration', '30', '--no-record', '--out', str(out)], ros_env)
    ctx, node, executor = _operator(ros_domain_id)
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
        _close(ctx, node, executor)
    assert result.returncode == STOPPED_EXIT_CODE, result.output
    assert 'mmr run: stopped by /coordinator/stop at t = ' in result.stderr
    m = result.metrics
    assert m is not None and m['complete'] is False
    assert m['failure'].startswith('stopped by /coordinator/stop at t = ')
    t_stop = float(m['failure'].split('t = ')[1].split(' s')[0])
    assert 0.0 <= t_stop < 30.0
    # Every node stopped on the way out (SIGINT), none was killed: 0 or -SIGINT, or its work done
    # and its DDS teardown ended by the limit (CI: a controller's, by SIGALRM, -14; mmr run warns).
    assert set(m['exit_codes'].values()) <= {*FINISHED_EXIT_CODES, -2}, m['exit_codes']


def _watch(node) -> dict:
    """The coordinator's phase, the stamp of the first /sim/status saying ``stopped``, and
    mmr1's applied torques by stamp, as the operator's node receives them."""
    seen = {'phase': '', 'estop_ns': None, 'stopped': '', 'efforts': []}

    def on_coord(m):
        seen['phase'] = m.phase

    def on_sim(m):
        if m.stopped and seen['estop_ns'] is None:
            seen['estop_ns'] = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
            seen['stopped'] = m.stopped

    def on_js(m):
        seen['efforts'].append(
            (m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, list(m.effort))
        )

    node.create_subscription(CoordinatorStatus, '/coordinator/status', on_coord, qos.STATUS)
    node.create_subscription(SimStatus, '/sim/status', on_sim, qos.STATUS)
    node.create_subscription(JointState, '/mmr1/joint_states', on_js, qos.STATE)
    return seen


def _zero_torque_after_the_stop(seen: dict) -> None:
    before = [e for ns, e in seen['efforts'] if ns < seen['estop_ns'] - 10**7]
    after = [e for ns, e in seen['efforts'] if ns >= seen['estop_ns']]
    assert before and any(max(map(abs, e)) > 1.0 for e in before)  # the arms were working
    assert after, 'no joint state after the stop'
    assert all(max(map(abs, e)) == 0.0 for e in after)  # zero torque from then on


@pytest.mark.parametrize(
    ('option', 'target'),
    [('--kill', 'mmr2'), ('--freeze', 'mmr2'), ('--freeze', 'coordinator')],
    ids=['killed-controller', 'frozen-controller', 'frozen-coordinator'],
)
def test_a_silent_controller_stops_the_whole_team(tmp_path, ros_env, ros_domain_id, option, target):
    # A node SIGKILLed (--kill) or SIGSTOPped (--freeze, testing options) at 2 s: mmr2's
    # controller, whose partner must not go on pushing the object alone, or the coordinator,
    # without whose references every controller falls silent in lockstep. The sim stops every
    # robot after TEAM_STOP_LOCKSTEP_MISSES steps without a robot's command, and the run fails
    # naming it.
    out = tmp_path / 'run'
    args = ['run', 'ch4_sim', '--duration', '30', '--no-record', '--out', str(out)]
    # The sim's default lockstep wait for a step's commands (0.5 s): the stop comes 4 waits
    # after the node fell silent (2 s wall), and a busy machine does not make a live partner
    # miss 4 waits in a row (with 0.05 s it did, once: the stop named mmr1).
    run = start([*args, option, f'{target}@2.0'], ros_env)
    ctx, node, executor = _operator(ros_domain_id)
    seen = _watch(node)
    try:
        t_end = time.monotonic() + 300
        while run.proc.poll() is None and time.monotonic() < t_end:
            executor.spin_once(timeout_sec=0.02)
        result = run.wait()
    finally:
        run.kill()
        _close(ctx, node, executor)
    silent = re.escape(target) if target != 'coordinator' else 'mmr[12]'
    why = re.compile(
        f'team stop: {silent} sent no command for {TEAM_STOP_LOCKSTEP_MISSES} control periods '
        'in a row'
    )
    assert result.returncode == 1, result.output
    assert why.fullmatch(seen['stopped']), seen['stopped']
    assert f'the sim stopped every robot: {seen["stopped"]}' in result.stderr, result.output
    assert result.metrics['complete'] is False and why.search(result.metrics['failure'])
    _zero_torque_after_the_stop(seen)


@pytest.mark.parametrize('how', ['topic', 'service'])
def test_emergency_stop_zeroes_every_torque_and_ends_the_run(tmp_path, ros_env, ros_domain_id, how):
    out = tmp_path / 'run'
    run = start(['run', 'ch4_sim', '--duration', '30', '--no-record', '--out', str(out)], ros_env)
    ctx, node, executor = _operator(ros_domain_id)
    seen = _watch(node)
    pub = node.create_publisher(Bool, '/estop', 10)
    client = node.create_client(Trigger, '/sim/estop')
    try:
        t_end = time.monotonic() + 240
        while seen['phase'] != 'running' and time.monotonic() < t_end:
            assert run.proc.poll() is None, run.wait().output
            executor.spin_once(timeout_sec=0.1)
        assert seen['phase'] == 'running'
        t_run = time.monotonic() + 2.0  # 2 s of the run before the stop
        while time.monotonic() < t_run:
            executor.spin_once(timeout_sec=0.01)
        if how == 'service':
            assert client.wait_for_service(timeout_sec=30.0)
            future = client.call_async(Trigger.Request())
            executor.spin_until_future_complete(future, timeout_sec=30.0)
            assert future.result() is not None and future.result().success
        t_end = time.monotonic() + 120
        while seen['estop_ns'] is None and time.monotonic() < t_end:
            if how == 'topic':
                pub.publish(Bool(data=True))
            executor.spin_once(timeout_sec=0.02)
        assert seen['estop_ns'] is not None, 'no /sim/status with stopped'
        while run.proc.poll() is None and time.monotonic() < t_end:
            executor.spin_once(timeout_sec=0.02)
        result = run.wait()
    finally:
        run.kill()
        _close(ctx, node, executor)
    assert result.returncode == ESTOP_EXIT_CODE, result.output
    what = '/estop (data: true)' if how == 'topic' else '/sim/estop service'
    assert f'mmr run: emergency stop: {what}; every node stopped' in result.stderr
    assert result.metrics['complete'] is False and 'emergency stop' in result.metrics['failure']
    _zero_torque_after_the_stop(seen)
    log = (out / 'logs' / 'sim.log').read_text()
    assert 'EMERGENCY STOP' in log and 'every robot at zero torque from step' in log


def test_a_diverging_object_stops_every_robot_and_fails_the_run(tmp_path, ros_env):
    # The divergence guard (mmr_control.divergence): ch4_sim with a position bound far below
    # what the law keeps (about 1.3 mm in the first 2 s, docs/control.md), so it trips at the
    # start as a diverging law would later. The coordinator sends the emergency stop: every
    # robot at zero torque, and the run fails (exit 1, not the operator's 5) naming the bound.
    from rosbags.highlevel import AnyReader

    d = yaml.safe_load((SCENARIOS / 'ch4_sim.yaml').read_text())
    d['divergence'] = {'position': 2e-4, 'orientation': 0.5, 'periods': 3}
    scenario = tmp_path / 'ch4_sim_tight.yaml'
    scenario.write_text(yaml.safe_dump(d))
    out = tmp_path / 'run'
    result = start(['run', str(scenario), '--duration', '30', '--out', str(out)], ros_env).wait()
    assert result.returncode == 1, result.output
    assert 'mmr run: coordinator: the object diverged: position error ' in result.stderr
    assert '(bound 0.0002 m)' in result.stderr and 'for 3 periods in a row' in result.stderr
    assert result.metrics['complete'] is False
    assert 'the object diverged' in result.metrics['failure']
    # The bound went to the coordinator as its parameters (what ran).
    params = yaml.safe_load((out / 'params.yaml').read_text())
    coordinator = params['/coordinator']['ros__parameters']
    assert coordinator['divergence.position'] == 2e-4 and coordinator['divergence.periods'] == 3
    # The coordinator sent the emergency stop and the sim honoured it ...
    log = (out / 'logs' / 'coordinator.log').read_text()
    assert 'the object diverged' in log and 'emergency stop' in log
    sim_log = (out / 'logs' / 'sim.log').read_text()
    found = re.search(r'every robot at zero torque from step (\d+) on: emergency stop', sim_log)
    assert found, sim_log
    # ... every applied torque is zero from that step on (the bag's joint states, both robots:
    # the state stamped k+1 carries the torque applied from step k).
    period = params['/sim']['ros__parameters']['control_period']
    stop_ns = (int(found.group(1)) + 1) * round(period * 1e9)
    with AnyReader([out / 'bag']) as reader:
        for robot in ('mmr1', 'mmr2'):
            conns = [c for c in reader.connections if c.topic == f'/{robot}/joint_states']
            efforts = [
                (m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, list(m.effort))
                for m in (reader.deserialize(r, c.msgtype) for c, _, r in reader.messages(conns))
            ]
            before = [e for ns, e in efforts if ns < stop_ns - 10**7]
            after = [e for ns, e in efforts if ns >= stop_ns]
            assert any(max(map(abs, e)) > 1.0 for e in before), robot  # the arms worked
            assert after, f'{robot}: no joint state after the stop'
            assert all(max(map(abs, e)) == 0.0 for e in after), robot
