# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""One ``controller`` process fed by hand: its params.yaml, the process, and a feeder node that
publishes its inputs of a step and collects its commands and states (tests/test_node_params.py,
tests/test_controller_inputs.py).

The params.yaml is the ``/mmr1/controller`` section ``mmr_bringup.graph`` writes for ch4_sim; the
feeder's inputs hold the robot at its start placement with a 1 cm pose error.
"""

import math
import subprocess
import sys
import threading
import time

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState

from mmr_bringup.graph import node_specs, placements, scenario_path, write_run_files
from mmr_control.model import MMRModel
from mmr_control.scenario import Scenario
from mmr_description import ACTUATED_JOINTS
from mmr_msgs.msg import ContactReference, ControllerState, JointEffortCommand
from mmr_ros import qos
from mmr_ros.conversions import se3_to_pose, set_stamp_ns


def params_file(tmp_path, law='computed_torque'):
    sc = Scenario.load(scenario_path('ch4_sim'), law=law)
    specs, path = write_run_files(sc, tmp_path, lambda w: node_specs(sc, world_file=w))
    return sc, path


def start_controller(path, env):
    return subprocess.Popen(
        [sys.executable, '-m', 'mmr_control.controller_node', '--ros-args']
        + ['-r', '__node:=controller', '-r', '__ns:=/mmr1', '--params-file', str(path)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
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
        self.states: dict[int, ControllerState] = {}
        n = self.node
        self.pub_js = n.create_publisher(JointState, '/mmr1/joint_states', qos.STATE)
        self.pub_odom = n.create_publisher(Odometry, '/mmr1/odom', qos.STATE)
        self.pub_ref = n.create_publisher(ContactReference, '/mmr1/contact_reference', qos.CONTROL)
        n.create_subscription(JointEffortCommand, '/mmr1/effort_command', self._on_cmd, qos.CONTROL)
        n.create_subscription(
            ControllerState, '/mmr1/controller_state', self._on_state, qos.CONTROLLER_STATE
        )
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(n)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while self.ctx.ok() and not self._stop.is_set():
            try:
                self.ex.spin_once(timeout_sec=0.05)
            except Exception:  # context shut down while spinning
                return

    def _on_cmd(self, m: JointEffortCommand) -> None:
        self.commands[m.step] = list(m.effort)

    def _on_state(self, m: ControllerState) -> None:
        self.states[m.step] = m

    def ready(self) -> bool:
        return self.pub_ref.get_subscription_count() > 0 and self.pub_js.get_subscription_count()

    def inputs(
        self, k: int, ns: int | None = None
    ) -> tuple[JointState, Odometry, ContactReference]:
        """Step k's joint state, odometry and contact reference (stamp ``ns``, default k·T)."""
        ns = int(round(k * self.period * 1e9)) if ns is None else ns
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
        return js, odom, ref

    def send(self, k: int, js: JointState | None = None) -> None:
        """Publish step k's inputs once (``js`` instead of the feeder's joint state)."""
        own, odom, ref = self.inputs(k)
        self.pub_ref.publish(ref)
        self.pub_js.publish(own if js is None else js)
        self.pub_odom.publish(odom)

    def command(self, k: int, timeout: float = 30.0, js: JointState | None = None) -> np.ndarray:
        """Publish step k's inputs (again every 0.2 s: state is best effort) until answered."""
        t_end = time.monotonic() + timeout
        while k not in self.commands and time.monotonic() < t_end:
            self.send(k, js)
            time.sleep(0.2)
        assert k in self.commands, f'no command for step {k} within {timeout} s'
        return np.array(self.commands[k])

    def state(self, k: int, timeout: float = 10.0) -> ControllerState:
        """The controller_state of step k (best effort: waits for it)."""
        t_end = time.monotonic() + timeout
        while k not in self.states and time.monotonic() < t_end:
            time.sleep(0.02)
        assert k in self.states, f'no controller_state for step {k} within {timeout} s'
        return self.states[k]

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
        """Stop the spinning thread first: the context is not shut down under a wait."""
        self._stop.set()
        self.thread.join(timeout=10.0)
        self.ex.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)
