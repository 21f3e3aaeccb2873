# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The ``hw`` node: the lab robots of a run behind the topic contract of docs/topics.md,
identical to the sim node's (``/<robot>/joint_states``, ``/odom``, ``/ee_wrench``,
``/effort_command``, ``/object/state``, ``/diagnostics``).

A thin layer over :class:`mmr_hw.hw_core.HardwareCore` (devices, watchdog, odometry, team
faults) and :func:`mmr_hw.diagnostics.diagnostics`. Per control period (``control_rate``):
``core.write`` (Goal Torques; wheels and heartbeat when due), ``core.read`` (telemetry,
arm state), then joint_states / ee_wrench of every robot, its odometry (the new samples of the
telemetry, or the latest estimate again once one is a base period late) and the object state
from robot 1's forward kinematics, all with one stamp. Commands are handed to the core
as they arrive. Configuration: :mod:`mmr_hw.hw_config` (explicit parameters, config_file).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from mmr_description import odom_frame
from mmr_hw.diagnostics import diagnostics, format_value
from mmr_hw.errors import HwError
from mmr_hw.hw_config import NODE_PARAMS, ROBOT_PARAMS, HwConfig, load_config_file, resolve
from mmr_hw.hw_core import HardwareCore, HwState, OdometrySample
from mmr_msgs.msg import JointEffortCommand, ObjectState
from mmr_ros.estop import ESTOP_FAULT, EmergencyStop
from mmr_ros.node_main import spin_node
from mmr_ros.qos import CONTROL, STATE, STATUS
from mmr_ros.rt_priority import RT_PRIORITY_ENV, rt_priority_asked


class HwNode(Node):
    """Lab robots driver; see the module docstring and docs/hw.md."""

    def __init__(self) -> None:
        super().__init__('hw')
        self.cfg = cfg = self._configure()
        # The core beats the heartbeat through a safe stop's torque-off writes too (CI36: a
        # guardian killed the node 501 ms into that sequence, the torque already broadcast off).
        self.core = HardwareCore(cfg, log=self._log, beat=self._beat)
        now = time.monotonic()
        self.core.configure(now)
        # Before torque is enabled: the servos get torque off even if this process is killed.
        self._guardian, self._heartbeat = start_guardian(
            [(rc['dynamixel_port'], rc['dynamixel_baud']) for rc in cfg.robots]
        )
        self.core.activate(now)
        names = self.core.robot_names
        self._pub_js = [
            self.create_publisher(JointState, f'/{r}/joint_states', STATE) for r in names
        ]
        self._pub_odom = [self.create_publisher(Odometry, f'/{r}/odom', STATE) for r in names]
        self._pub_wrench = [
            self.create_publisher(WrenchStamped, f'/{r}/ee_wrench', STATE) for r in names
        ]
        self._cmd_subs = [
            self.create_subscription(
                JointEffortCommand,
                f'/{r}/effort_command',
                lambda msg, i=i: self.core.set_command(
                    i, msg.name, msg.effort, time.monotonic(), msg.velocity
                ),
                CONTROL,
            )
            for i, r in enumerate(names)
        ]
        self._pub_obj = self.create_publisher(ObjectState, '/object/state', STATE)
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', STATUS)
        self._last_status = None
        #: ``now`` of each robot's last odometry message [s] (held estimates: _publish).
        self._odom_sent = [-math.inf] * len(names)
        # The team safe stop, latched (wheels disabled, then every servo torque off).
        self.estop = EmergencyStop(
            self, lambda why: self.core.team_fault('operator', f'{ESTOP_FAULT}: {why}')
        )
        self._fault_reported = False  # the latched fault's diagnostics sent at once
        self.create_timer(1.0 / cfg.control_rate, self._control_cycle)
        self.create_timer(1.0 / cfg.diagnostics_rate, self._diagnostics)
        for rc in cfg.robots:
            p = rc.values
            self.get_logger().info(
                f'{rc.name}: arm {p["servo_ids"]} on {p["dynamixel_port"]}, base '
                f'{p["base_address"]} on {p["base_port"]} (API {p["xbee_api_mode"]}), '
                f'base {p["base_rate"]} Hz, start pose {[round(v, 4) for v in p["initial_pose"]]}'
            )
        self.get_logger().info(
            f'{len(names)} robot(s), bus cycle {cfg.control_rate:g} Hz, '
            f'{len(self.core.hosts)} host radio(s), object state '
            f'{"from " + names[0] + " forward kinematics" if self.core.fk else "off"}'
        )

    def _log(self, level: str, message: str) -> None:
        # One call site per severity: rclpy refuses a severity change at one call site.
        log = self.get_logger()
        if level == 'debug':
            log.debug(message)
        elif level == 'info':
            log.info(message)
        elif level == 'warn':
            log.warning(message)
        else:
            log.error(message)

    # -- parameters ------------------------------------------------------------------------
    def _explicit(self, names) -> dict:
        """Declare ``names`` without a value and return the ones set on the command line."""
        out = {}
        for name, desc in names:
            self.declare_parameter(
                name, None, ParameterDescriptor(description=desc, dynamic_typing=True)
            )
            prm = self.get_parameter(name)
            if prm.type_ != Parameter.Type.NOT_SET:
                out[name] = prm.value
        return out

    def _configure(self) -> HwConfig:
        explicit = self._explicit(
            [(n, f'{d} (default {v!r})') for n, _, v, d in NODE_PARAMS]
            + [(n, f'{d} (default {v!r})') for n, _, v, d in ROBOT_PARAMS]
        )
        config_file = explicit.pop('config_file', '') or ''
        config = load_config_file(config_file) if config_file else None
        names = explicit.get('robots') or list((config or {}).get('robots') or {})
        # Per-robot explicit values: <robot>.<name> (declared once the robots are known).
        explicit.update(
            self._explicit(
                [(f'{rn}.{n}', f'{rn}: {d}') for rn in names for n, _, _, d in ROBOT_PARAMS]
            )
        )
        return resolve(explicit, config, config_name=f'config_file {config_file}')

    # -- cycles ------------------------------------------------------------------------------
    def _control_cycle(self) -> None:
        self._beat()
        if self.core.fault:
            self.core.write(time.monotonic())  # no command: the safe stop repeated (hw_core)
            if not self._fault_reported:
                # At once, not at the next diagnostics period (up to 1 s): the run's watcher
                # names this cause before the controllers report its effects (their inputs
                # gone silent).
                self._fault_reported = True
                self._diagnostics()
            return
        for r, sub in zip(self.core.robot_names, self._cmd_subs, strict=True):
            n = sub.get_publisher_count()  # 2 µs
            if n > 1:  # only the robot's own controller may command it (docs/safety.md)
                self.core.team_fault(
                    r, f'command authority: /{r}/effort_command has {n} publishers'
                )
                return
        self.core.write(time.monotonic())
        state = self.core.read(time.monotonic())
        if not state.fault:
            self._publish(state)

    def _publish(self, s: HwState) -> None:
        stamp = self.get_clock().now().to_msg()
        for i, r in enumerate(s.robots):
            # At least at the base rate: the new samples of this read's telemetry or, when one
            # is late (the radio drops some), the latest estimate again once a base period has
            # passed. A telemetry gap is this node's to judge (its radio_timeout stops the team);
            # a silent /odom would stop the controllers after 0.1 s, the arms limp under the
            # object (a 0.2 s radio gap made one of two twin runs diverge). Not every cycle:
            # with the latest estimate every period, three recorded 12 s twin runs of three
            # diverged (5-12 s), where odometry per telemetry carried two of two (the cause is
            # not established; the bus cycle overran alike in both).
            samples = r.odometry
            if not samples and s.time - self._odom_sent[i] >= 1.0 / self.cfg.robots[i]['base_rate']:
                samples = (OdometrySample(r.base_pose, r.base_twist),)
            if samples:
                self._odom_sent[i] = s.time
            for sample in samples:
                o = Odometry()
                o.header.stamp = stamp
                # REP 105: dead reckoning is in the robot's odom frame, which starts on world
                # (the odometry starts at the placed start pose in world coordinates; nothing
                # corrects its drift, so world -> <robot>/odom stays the identity: /tf_static).
                o.header.frame_id = odom_frame(r.name)
                o.child_frame_id = f'{r.name}/base_link'
                x, y, yaw = sample.pose.tolist()
                o.pose.pose.position.x, o.pose.pose.position.y = x, y
                o.pose.pose.orientation.z = math.sin(0.5 * yaw)
                o.pose.pose.orientation.w = math.cos(0.5 * yaw)
                o.twist.twist.linear.x, o.twist.twist.angular.z = sample.twist.tolist()
                self._pub_odom[i].publish(o)
        for i, r in enumerate(s.robots):
            if not r.fresh:
                continue
            js = JointState()
            js.header.stamp = stamp
            js.name = list(r.joint_names)
            js.position, js.velocity, js.effort = r.q.tolist(), r.qd.tolist(), r.effort.tolist()
            self._pub_js[i].publish(js)
            w = WrenchStamped()
            w.header.stamp = stamp
            w.header.frame_id = f'{r.name}/grasp'
            self._pub_wrench[i].publish(w)  # zeros: not measured, flagged in /diagnostics
        if s.object is not None:
            est = s.object
            o = ObjectState()
            o.header.stamp = stamp
            o.header.frame_id = 'world'
            o.source = 'forward_kinematics'
            o.pose.position.x, o.pose.position.y, o.pose.position.z = est.position.tolist()
            (
                o.pose.orientation.x,
                o.pose.orientation.y,
                o.pose.orientation.z,
                o.pose.orientation.w,
            ) = est.quaternion_xyzw.tolist()
            v = est.twist.tolist()
            o.twist.linear.x, o.twist.linear.y, o.twist.linear.z = v[:3]
            o.twist.angular.x, o.twist.angular.y, o.twist.angular.z = v[3:]
            self._pub_obj.publish(o)

    def _diagnostics(self) -> None:
        status = self.core.status(time.monotonic())
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        for d in diagnostics(status, self._last_status):
            arr.status.append(
                DiagnosticStatus(
                    level=bytes([d.level]),
                    name=d.name,
                    message=d.message,
                    hardware_id=d.hardware_id,
                    values=[KeyValue(key=k, value=format_value(v)) for k, v in d.values.items()],
                )
            )
        self._last_status = status
        self._pub_diag.publish(arr)

    def _beat(self) -> None:
        """One heartbeat byte to the guardian (it kills a node whose heartbeat stops)."""
        fd = getattr(self, '_heartbeat', None)
        if fd is None:
            return  # no guardian yet (configure), or none any more (destroy_node)
        try:
            os.write(fd, b'.')
        except BlockingIOError:
            pass  # the guardian has not read yet: the pipe holds beats enough

    def destroy_node(self) -> None:
        """Safe stop of every robot (wheels disabled, servos torque off), ports closed."""
        if hasattr(self, 'core'):
            self.core.deactivate()
            self.core.close()
        if hasattr(self, '_heartbeat'):
            os.close(self._heartbeat)  # the guardian now waits for this process to end
            del self._heartbeat
        super().destroy_node()


def start_guardian(buses: list[tuple[str, int]]) -> tuple[subprocess.Popen, int]:
    """Start :mod:`mmr_hw.guardian` for this process and its Dynamixel ``(url, baud)`` buses,
    in a session of its own (it outlives this process to turn every servo's torque off).

    Returns the guardian and the write end of the heartbeat pipe (non-blocking): a byte per
    control cycle, or the guardian takes the node for frozen after ``FREEZE_TIMEOUT``.
    """
    read, write = os.pipe()
    os.set_blocking(write, False)
    # A node in the real-time class (mmr run --rt-priority on hw) takes it once built, after
    # this: the guardian gets one priority above it, or a spinning node would starve its killer.
    env = dict(os.environ)
    asked = rt_priority_asked()
    if asked:
        env[RT_PRIORITY_ENV] = str(min(99, asked + 1))
    args = [sys.executable, '-m', 'mmr_hw.guardian', '--pid', str(os.getpid())]
    args += ['--heartbeat-fd', str(read)]
    for url, baud in dict.fromkeys(buses):
        args += ['--bus', str(url), str(int(baud))]
    try:
        proc = subprocess.Popen(
            args, start_new_session=True, stdin=subprocess.DEVNULL, pass_fds=(read,), env=env
        )
    finally:
        os.close(read)
    return proc, write


class _StartError(Exception):
    """A HwError while building the node (bad parameter, device silent at start-up)."""


def _make_node() -> HwNode:
    try:
        return HwNode()
    except HwError as exc:  # a ConfigError is a ValueError: keep it from spin_node's exit 1
        raise _StartError(f'hw: {type(exc).__name__}: {exc}') from None


def main(args=None) -> None:
    """``ros2 run mmr_hw hw``: one line and exit code 2 for a bad parameter or a silent device;
    Ctrl-C, SIGTERM or a killed ``mmr run`` (``watch_parent``) stop it with a safe stop."""
    import rclpy

    try:
        spin_node(_make_node, 'hw', args)
    except _StartError as exc:
        rclpy.try_shutdown()
        print(exc, file=sys.stderr, flush=True)
        sys.exit(2)


if __name__ == '__main__':
    main()
