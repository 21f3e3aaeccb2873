# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""A node runs from its params.yaml alone; its parameters show what it runs with, and the gains
that are safe to change can be set while it runs (validated), the others refuse.

One ``controller`` process is started from the ``/mmr1/controller`` section of the params.yaml
``mmr_bringup.graph`` writes for ch4_sim with computed torque (no adapted state: the same inputs
give the same torques, so a changed command can only come from the changed gain). The test feeds
it lockstep inputs at the robot's start placement with a 1 cm pose error and reads its commands.
"""

import math
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import rclpy
import yaml
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState

from mmr_bringup.graph import node_specs, placements, scenario_path, write_run_files
from mmr_control.model import MMRModel
from mmr_control.scenario import Scenario
from mmr_description import ACTUATED_JOINTS
from mmr_msgs.msg import ContactReference, JointEffortCommand
from mmr_ros import qos
from mmr_ros.conversions import se3_to_pose, set_stamp_ns

pytestmark = pytest.mark.system


def _params_file(tmp_path, law='computed_torque'):
    sc = Scenario.load(scenario_path('ch4_sim'), law=law)
    specs, path = write_run_files(sc, tmp_path, lambda w: node_specs(sc, world_file=w))
    return sc, path


def _start_controller(path, env):
    return subprocess.Popen(
        [sys.executable, '-m', 'mmr_control.controller_node', '--ros-args']
        + ['-r', '__node:=controller', '-r', '__ns:=/mmr1', '--params-file', str(path)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _mmr_param(env, *args):
    return subprocess.run(
        [sys.executable, '-m', 'mmr_bringup.cli', 'param', *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


class Feeder:
    """Publishes the controller's lockstep inputs, collects its commands, calls its services."""

    def __init__(self, domain_id: int, sc: Scenario) -> None:
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = Node('feeder', context=self.ctx)
        self.period = sc.control_period
        start = placements(sc)[0]
        model = MMRModel.from_parameter_set(sc.params)
        self.q = np.r_[0.0, 0.0, start.q_arm]
        self.base = np.array(start.base)
        desired = model.frame_placement('grasp', model.configuration(self.base, self.q))
        desired.translation = desired.translation + np.array([0.01, 0.0, 0.0])
        self.desired = desired
        self.commands: dict[int, list[float]] = {}
        n = self.node
        self.pub_js = n.create_publisher(JointState, '/mmr1/joint_states', qos.STATE)
        self.pub_odom = n.create_publisher(Odometry, '/mmr1/odom', qos.STATE)
        self.pub_ref = n.create_publisher(ContactReference, '/mmr1/contact_reference', qos.COMMAND)
        n.create_subscription(JointEffortCommand, '/mmr1/effort_command', self._on_cmd, qos.COMMAND)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(n)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while self.ctx.ok():
            try:
                self.ex.spin_once(timeout_sec=0.05)
            except Exception:  # context shut down while spinning
                return

    def _on_cmd(self, m: JointEffortCommand) -> None:
        self.commands[m.step] = list(m.effort)

    def ready(self) -> bool:
        return self.pub_ref.get_subscription_count() > 0 and self.pub_js.get_subscription_count()

    def command(self, k: int, timeout: float = 30.0) -> np.ndarray:
        """Publish step k's inputs (again every 0.2 s: state is best effort) until answered."""
        ns = int(round(k * self.period * 1e9))
        js = JointState(name=list(ACTUATED_JOINTS), position=list(self.q))
        js.velocity = [0.0] * len(ACTUATED_JOINTS)
        odom = Odometry()
        odom.pose.pose.position.x, odom.pose.pose.position.y = self.base[:2]
        odom.pose.pose.orientation.z = math.sin(self.base[2] / 2)
        odom.pose.pose.orientation.w = math.cos(self.base[2] / 2)
        ref = ContactReference()
        se3_to_pose(self.desired, ref.pose_desired)
        for m in (js, odom, ref):
            set_stamp_ns(m.header, ns)
        self.pub_ref.publish(ref)
        t_end = time.monotonic() + timeout
        while k not in self.commands and time.monotonic() < t_end:
            self.pub_js.publish(js)
            self.pub_odom.publish(odom)
            time.sleep(0.2)
        assert k in self.commands, f'no command for step {k} within {timeout} s'
        return np.array(self.commands[k])

    def call(self, srv_type, name: str, request, timeout: float = 20.0):
        client = self.node.create_client(srv_type, f'/mmr1/controller/{name}')
        assert client.wait_for_service(timeout_sec=timeout), f'no service {name}'
        future = client.call_async(request)
        t_end = time.monotonic() + timeout
        while not future.done() and time.monotonic() < t_end:
            time.sleep(0.02)
        assert future.done(), f'{name}: no answer within {timeout} s'
        return future.result()

    def set(self, name: str, value):
        v = ParameterValue()
        if isinstance(value, str):
            v.type, v.string_value = ParameterType.PARAMETER_STRING, value
        else:
            v.type, v.double_value = ParameterType.PARAMETER_DOUBLE, float(value)
        req = SetParameters.Request(parameters=[ParameterMsg(name=name, value=v)])
        return self.call(SetParameters, 'set_parameters', req).results[0]

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def test_controller_runs_from_params_yaml_and_tunes_gains_while_running(
    tmp_path, ros_env, ros_domain_id
):
    sc, path = _params_file(tmp_path)
    given = yaml.safe_load(path.read_text())['/mmr1/controller']['ros__parameters']
    proc = _start_controller(path, ros_env)
    feeder = Feeder(ros_domain_id, sc)
    try:
        t_end = time.monotonic() + 60
        while not feeder.ready() and time.monotonic() < t_end:
            assert proc.poll() is None, proc.communicate()[1]
            time.sleep(0.1)
        # What `ros2 param dump /mmr1/controller` shows: the law, its gains, the period.
        names = feeder.call(ListParameters, 'list_parameters', ListParameters.Request())
        names = list(names.result.names)
        for n in ('law', 'control_period', 'gains.K_p', 'gains.K_d', 'params', 'trigger'):
            assert n in names
        got = feeder.call(GetParameters, 'get_parameters', GetParameters.Request(names=names))
        values = {}
        for n, v in zip(names, got.values, strict=True):
            values[n] = {
                ParameterType.PARAMETER_STRING: v.string_value,
                ParameterType.PARAMETER_DOUBLE: v.double_value,
                ParameterType.PARAMETER_BOOL: v.bool_value,
            }.get(v.type)
        assert values['law'] == 'computed_torque'
        assert values['control_period'] == given['control_period'] == sc.control_period
        assert values['gains.K_p'] == given['gains.K_p'] == sc.gains['K_p']

        tau = {sc.gains['K_p']: feeder.command(1)}
        # No adapted state: the same inputs give the same torques.
        np.testing.assert_allclose(feeder.command(2), tau[sc.gains['K_p']], atol=1e-12)
        k = 3
        for K_p in (2 * sc.gains['K_p'], 3 * sc.gains['K_p']):
            r = feeder.set('gains.K_p', K_p)
            assert r.successful, r.reason
            tau[K_p] = feeder.command(k)
            k += 1
        a, b, c = (tau[x] for x in sorted(tau))
        assert np.linalg.norm(b - a) > 1e-3  # the gain changed the command stream...
        # ...exactly as the law says: tau is affine in K_p at a fixed state (eta_dot ~ K_p e).
        np.testing.assert_allclose(c - b, b - a, rtol=1e-6, atol=1e-9)

        # Refused, with the reason naming the parameter, and the command unchanged after it.
        r = feeder.set('gains.K_p', float('nan'))
        assert not r.successful and 'gains.K_p' in r.reason
        r = feeder.set('law', 'vdc')
        assert not r.successful and 'read-only' in r.reason.lower()
        r = feeder.set('control_period', 0.01)
        assert not r.successful
        np.testing.assert_allclose(feeder.command(k), c, atol=1e-12)
        # `mmr param` (ros2 param without ros2cli) sees the same node: dump, set, refusal.
        dump = _mmr_param(ros_env, 'dump', '/mmr1/controller')
        assert dump.returncode == 0, dump.stderr
        values = yaml.safe_load(dump.stdout)['/mmr1/controller']['ros__parameters']
        assert values['law'] == 'computed_torque' and values['gains.K_p'] == max(tau)
        r = _mmr_param(ros_env, 'set', '/mmr1/controller', 'gains.K_d', '12.5')
        assert r.returncode == 0, r.stderr
        assert _mmr_param(ros_env, 'set', '/mmr1/controller', 'law', 'vdc').returncode == 1
        assert proc.poll() is None
    finally:
        feeder.close()
        proc.terminate()
        proc.communicate(timeout=20)


@pytest.mark.parametrize(
    'key, value, message',
    [
        ('control_period', -0.002, 'parameter control_period: -0.002 must be greater than 0'),
        ('law', 'pid', "parameter law: 'pid' is not a control law"),
        ('gains.K_p', 'x', 'gains.K_p'),
        ('trigger', 'sometimes', 'parameter trigger'),
    ],
)
def test_a_bad_parameter_stops_the_node_with_one_line(tmp_path, ros_env, key, value, message):
    sc, path = _params_file(tmp_path)
    data = yaml.safe_load(path.read_text())
    data['/mmr1/controller']['ros__parameters'][key] = value
    path.write_text(yaml.safe_dump(data))
    proc = _start_controller(path, ros_env)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail('the controller did not refuse its bad parameter')
    assert proc.returncode == 1
    assert message in err
    assert 'Traceback' not in err
