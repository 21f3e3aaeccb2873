# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The ``hw`` node: the lab robots of a scenario behind the topic contract of docs/topics.md,
identical to the sim node's (``/<robot>/joint_states``, ``/odom``, ``/ee_wrench``,
``/effort_command``, ``/object/state``, ``/diagnostics``).

Per control period (``control_rate`` = 1 / the scenario's control period): for every robot,
read its base link (telemetry → wheel states, odometry), sync-write the arm's Goal Torques and
bulk-read its state; then publish joint_states / ee_wrench of every robot and the object state
from robot 1's forward kinematics (``object_fk``), all with one stamp. Per base period
(``base_rate``, per robot): wheel torques → speed setpoints (``wheel_core.TorqueToSpeed``) →
WheelCommand. Boards whose ``base_port`` is the same share one host radio (``XBeeHost``).
Configuration: ``hw_config`` (scenario_file, config_file, explicit parameters). Safety: see
docs/hw.md §Safety; a fault on one robot stops the whole team (they hold one object).
"""

import math
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from mmr_hw import mx64
from mmr_hw import payload as pl
from mmr_hw.base_link import BaseLink, XBeeHost
from mmr_hw.budget import BITS_PER_BYTE, RADIO_THROUGHPUT, budget
from mmr_hw.dynamixel_bus import DynamixelBus
from mmr_hw.errors import ConfigError, DynamixelCommError, HwError
from mmr_hw.hw_config import (
    NODE_PARAMS,
    ROBOT_PARAMS,
    HwConfig,
    RobotConfig,
    load_config_file,
    resolve,
    scenario_facts,
)
from mmr_hw.transport import open_port
from mmr_hw.wheel_core import DiffDriveOdometry, EncoderUnwrap, SecondOrderFilter, TorqueToSpeed
from mmr_msgs.msg import JointEffortCommand, ObjectState
from mmr_ros.node_main import watch_parent
from mmr_ros.qos import COMMAND, STATE, STATUS

#: Air share above which the radio is treated as full (docs/hw_protocol.md §Budget).
AIR_SHARE_FULL = 0.7


class _Robot:
    """One robot's devices and state inside the node (publishers included)."""

    def __init__(self, node: 'HwNode', cfg: RobotConfig, host: XBeeHost) -> None:
        self.node = node
        self.cfg = cfg
        self.p = p = cfg.values
        self.name = rn = cfg.name
        self.joints = list(p['joint_names'])
        self.m = m = len(self.joints) - 2
        self._torque = np.zeros(m + 2)  # last accepted command [N.m]
        self._cmd_time = None  # monotonic time of the last accepted command
        self.rejected = 0
        self.watchdog_trips = 0
        self.stopped = True
        self.fault = ''  # latched fault text; '' = none
        self.servo_errors = np.zeros(m, dtype=int)
        self.consecutive_comm = 0
        self.last_arm = None
        self.fresh_arm = False  # the last bus cycle read the arm
        self.clamped = 0
        self.host = host
        self.base = BaseLink(None, int(p['base_address'], 16), p['xbee_api_mode'] == 2, host)
        self.arm = DynamixelBus(
            p['dynamixel_port'],
            p['dynamixel_baud'],
            p['servo_ids'],
            p['servo_directions'],
            p['joint_offsets'],
            p['servo_torque_per_amp'],
            p['arm_torque_limits'],
        )
        self.wheel_dir = np.asarray(p['wheel_directions'], dtype=float)
        self.rad_per_count = 2 * math.pi / (p['encoder_counts_per_rev'] * p['gear_ratio'])
        self.unwrap = (EncoderUnwrap(), EncoderUnwrap())
        self.filters = tuple(
            SecondOrderFilter(p['velocity_filter_omega_n'], p['velocity_filter_zeta'])
            for _ in range(2)
        )
        x0, y0, yaw0 = p['initial_pose']
        self.odom = DiffDriveOdometry(p['wheel_radius'], p['wheel_separation'], x0, y0, yaw0)
        self.admittance = TorqueToSpeed(
            p['wheel_virtual_inertia'], p['wheel_virtual_damping'], p['wheel_max_speed']
        )
        self.wheel_pos = np.zeros(2)
        self.wheel_vel = np.zeros(2)
        self.last_board_ms = None
        self.last_telemetry = None
        self.last_telemetry_time = None
        self.base_setpoint = np.zeros(2)
        self._diag0 = (time.monotonic(), 0, 0, 0, 0)
        self.pub_js = node.create_publisher(JointState, f'/{rn}/joint_states', STATE)
        self.pub_odom = node.create_publisher(Odometry, f'/{rn}/odom', STATE)
        self.pub_wrench = node.create_publisher(WrenchStamped, f'/{rn}/ee_wrench', STATE)
        node.create_subscription(
            JointEffortCommand, f'/{rn}/effort_command', self._on_command, COMMAND
        )

    def start(self) -> None:
        p = self.p
        self.arm.open()
        self.arm.enable_torque_mode()
        self.base.send_config(
            0, round(p['board_watchdog'] * 1000), p['board_kp'], p['board_ki'], p['wheel_max_speed']
        )
        self.node.create_timer(1.0 / p['base_rate'], self._base_cycle)
        self.node.create_timer(1.0 / p['heartbeat_rate'], self._heartbeat)

    # -- command -----------------------------------------------------------------------------
    def _on_command(self, msg: JointEffortCommand) -> None:
        if (
            len(msg.name) != len(msg.effort)
            or set(msg.name) != set(self.joints)
            or len(msg.name) != len(self.joints)
            or not all(math.isfinite(e) for e in msg.effort)
        ):
            self.rejected += 1
            return
        by_name = dict(zip(msg.name, msg.effort, strict=True))
        self._torque = np.array([by_name[j] for j in self.joints])
        self._cmd_time = time.monotonic()

    def _fresh(self) -> bool:
        return (
            self._cmd_time is not None
            and time.monotonic() - self._cmd_time <= self.p['watchdog_timeout']
        )

    # -- cycles ------------------------------------------------------------------------------
    def poll_base(self) -> None:
        """Telemetry in (the host radio may be shared: call from the node's thread only)."""
        for msg in self.base.poll():
            if isinstance(msg, pl.Telemetry):
                self._on_telemetry(msg)

    def bus_cycle(self) -> None:
        """Goal Torques out, arm state in (raises HwError on a fault). Touches this robot's
        bus only, so the robots' cycles run in parallel threads."""
        self.fresh_arm = False
        fresh = self._fresh()
        if not fresh and not self.stopped:
            self.watchdog_trips += 1
            self.node.get_logger().warn(
                f'{self.name} watchdog: no fresh effort command, torques zeroed'
            )
        self.stopped = not fresh
        tau_arm = self._torque[2:] if fresh else np.zeros(self.m)
        self.clamped += self.arm.write_torques(tau_arm)
        try:
            st = self.arm.read_state()
            self.consecutive_comm = 0
        except DynamixelCommError as exc:
            self.consecutive_comm += 1
            if self.consecutive_comm >= self.p['max_comm_errors']:
                raise
            self.node.get_logger().debug(f'{self.name} bus cycle missed: {exc}')
            return
        self.last_arm = st
        self.fresh_arm = True
        self.servo_errors = st.error
        shut = np.bitwise_and(st.error, mx64.SHUTDOWN_ERRORS)
        if np.any(shut):
            k = int(np.flatnonzero(shut)[0])
            raise _ServoShutdown(
                f'servo {self.p["servo_ids"][k]} ({self.joints[2 + k]}): '
                f'{", ".join(mx64.error_names(int(st.error[k])))}'
            )

    def _on_telemetry(self, t: pl.Telemetry) -> None:
        raw = (t.enc_right, t.enc_left)
        dt = 0.0
        if self.last_board_ms is not None:
            dt = ((t.board_time_ms - self.last_board_ms) % (1 << 32)) / 1000.0
        self.last_board_ms = t.board_time_ms
        for k in range(2):
            counts = self.unwrap[k].update(raw[k])
            self.wheel_pos[k] = self.wheel_dir[k] * counts * self.rad_per_count
            _, self.wheel_vel[k] = self.filters[k].update(self.wheel_pos[k], dt)
        self.odom.update(self.wheel_pos[0], self.wheel_pos[1])
        self.last_telemetry = t
        self.last_telemetry_time = time.monotonic()
        self._publish_odom()

    def _base_cycle(self) -> None:
        if self.node.fault:
            return
        try:
            if self._fresh():
                lim = self.p['wheel_torque_limit']
                tau = np.clip(self._torque[:2], -lim, lim)
                self.base_setpoint = self.admittance.update(tau, 1.0 / self.p['base_rate'])
                self.base.send_wheels(*(self.base_setpoint * self.wheel_dir), enable=True)
            else:
                self.admittance.reset()
                self.base_setpoint = np.zeros(2)
                self.base.send_wheels(0.0, 0.0, enable=False)
        except HwError as exc:
            self.node.team_fault(self, f'{type(exc).__name__}: {exc}')

    def _heartbeat(self) -> None:
        if self.node.fault:
            return
        try:
            self.base.send_heartbeat(int(time.monotonic() * 1000))
        except HwError as exc:
            self.node.team_fault(self, f'{type(exc).__name__}: {exc}')

    def safe_stop(self) -> list[str]:
        """Best effort: wheels disabled, every servo torque off. Returns what failed."""
        failures = []
        try:
            self.base.send_wheels(0.0, 0.0, enable=False)
        except HwError as exc:
            failures.append(f'{self.name} base: {exc}')
        failures += [f'{self.name} arm: {f}' for f in self.arm.disable()]
        return failures

    # -- state -------------------------------------------------------------------------------
    def base_pose(self) -> list[float]:
        """Odometry pose ``[x [m], y [m], yaw [rad]]`` of the platform in world."""
        return [self.odom.x, self.odom.y, self.odom.yaw]

    def joint_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles and rates (m + 2,) [rad, rad/s] in topic order, from the last read."""
        st = self.last_arm
        return (
            np.concatenate([self.wheel_pos, st.position]),
            np.concatenate([self.wheel_vel, st.velocity]),
        )

    def publish_joint_states(self, now) -> None:
        st = self.last_arm
        js = JointState()
        js.header.stamp = now
        js.name = self.joints
        pos, vel = self.joint_arrays()
        js.position = [float(v) for v in pos]
        js.velocity = [float(v) for v in vel]
        lim = self.p['wheel_torque_limit']
        wheel_tau = np.clip(self._torque[:2], -lim, lim) if not self.stopped else np.zeros(2)
        js.effort = [float(v) for v in np.concatenate([wheel_tau, st.effort])]
        self.pub_js.publish(js)
        w = WrenchStamped()
        w.header.stamp = now
        w.header.frame_id = f'{self.name}/grasp'
        self.pub_wrench.publish(w)  # zeros: not measured, flagged in /diagnostics

    def _publish_odom(self) -> None:
        o = Odometry()
        o.header.stamp = self.node.get_clock().now().to_msg()
        o.header.frame_id = 'world'
        o.child_frame_id = f'{self.name}/base_link'
        o.pose.pose.position.x, o.pose.pose.position.y = self.odom.x, self.odom.y
        o.pose.pose.orientation.z = math.sin(0.5 * self.odom.yaw)
        o.pose.pose.orientation.w = math.cos(0.5 * self.odom.yaw)
        v, w = self.odom.twist(self.wheel_vel[0], self.wheel_vel[1])
        o.twist.twist.linear.x, o.twist.twist.angular.z = v, w
        self.pub_odom.publish(o)

    # -- diagnostics -------------------------------------------------------------------------
    def diagnostics(self, now: float, port_rates: dict) -> tuple[list, float]:
        """This robot's statuses and its RF payload rate [bit/s]."""
        rn, p = self.name, self.p
        t0, ptx0, prx0, btx0, brx0 = self._diag0
        s = self.base.stats
        span = max(now - t0, 1e-6)
        air_bps = 8.0 * ((s.payload_tx - ptx0) + (s.payload_rx - prx0)) / span
        bus_bps = (self.arm.bytes_tx - btx0 + self.arm.bytes_rx - brx0) / span
        self._diag0 = (now, s.payload_tx, s.payload_rx, self.arm.bytes_tx, self.arm.bytes_rx)
        tx_bps, rx_bps, util, sharing = port_rates[p['base_port']]
        d = self.base.deframer.stats
        tel = self.last_telemetry
        age = now - self.last_telemetry_time if self.last_telemetry_time else float('inf')
        faults = tel.faults if tel else 0
        fault = self.node.fault_text(self)
        base_level, base_msg = DiagnosticStatus.OK, 'ok'
        if fault:
            base_level, base_msg = DiagnosticStatus.ERROR, fault
        elif age > 3.0 / p['base_rate']:
            base_level, base_msg = DiagnosticStatus.WARN, f'no telemetry for {age:.2f} s'
        elif faults & ~pl.FAULT_WATCHDOG or (faults & pl.FAULT_WATCHDOG and not self.stopped):
            base_level = DiagnosticStatus.WARN
            base_msg = ', '.join(n for b, n in pl.FAULT_NAMES.items() if faults & b)
        base = _status(
            base_level,
            f'{rn}/base_link',
            base_msg,
            {
                'serial_port': p['base_port'],
                'serial_port_boards': sharing,
                'serial_tx_bytes_per_s': tx_bps,
                'serial_rx_bytes_per_s': rx_bps,
                'serial_utilisation': util,
                'air_bits_per_s': air_bps,
                'air_utilisation_estimate': air_bps / RADIO_THROUGHPUT,
                'frames_tx': s.frames_tx,
                'frames_ok': d.frames,
                'frame_errors': self.base.frame_errors,
                'bad_checksum': d.bad_checksum,
                'truncated': d.truncated,
                'unknown_type': d.unknown_type,
                'bad_length': d.bad_length,
                'payload_errors': s.payload_crc_errors,
                'unknown_payloads': s.unknown_payloads,
                'foreign_frames': s.foreign_frames,
                'discarded_bytes': d.discarded_bytes,
                'telemetry': s.telemetry,
                'telemetry_age_s': age,
                'board_faults': ', '.join(n for b, n in pl.FAULT_NAMES.items() if faults & b)
                or 'none',
                'supply_voltage_V': (tel.supply_mv / 1000.0) if tel else float('nan'),
                'speed_setpoint_right_rad_s': float(self.base_setpoint[0]),
                'speed_setpoint_left_rad_s': float(self.base_setpoint[1]),
            },
        )
        st = self.last_arm
        arm_level, arm_msg = DiagnosticStatus.OK, 'ok'
        errs = [int(e) for e in self.servo_errors]
        if fault:
            arm_level, arm_msg = DiagnosticStatus.ERROR, fault
        elif any(errs):
            arm_level, arm_msg = DiagnosticStatus.WARN, 'servo error bits set'
        kv = {
            'port': p['dynamixel_port'],
            'comm_errors': self.arm.comm_errors,
            'clamped_commands': self.clamped,
            'bus_tx_bytes': self.arm.bytes_tx,
            'bus_rx_bytes': self.arm.bytes_rx,
            'bus_bytes_per_s': bus_bps,
            'bus_utilisation': bus_bps * BITS_PER_BYTE / p['dynamixel_baud'],
        }
        for k, sid in enumerate(p['servo_ids']):
            kv[f'servo_{sid}_error'] = ', '.join(mx64.error_names(errs[k])) or 'none'
            kv[f'servo_{sid}_temperature_C'] = float(st.temperature[k]) if st else float('nan')
            kv[f'servo_{sid}_voltage_V'] = float(st.voltage[k]) if st else float('nan')
        arm = _status(arm_level, f'{rn}/arm', arm_msg, kv)
        wd = _status(
            DiagnosticStatus.ERROR
            if fault
            else (DiagnosticStatus.WARN if self.stopped else DiagnosticStatus.OK),
            f'{rn}/command',
            fault or ('stopped: no fresh command' if self.stopped else 'commands fresh'),
            {
                'watchdog_timeout_s': p['watchdog_timeout'],
                'watchdog_trips': self.watchdog_trips,
                'rejected_commands': self.rejected,
                'stopped': self.stopped,
                'fault': fault or 'none',
            },
        )
        wrench = _status(
            DiagnosticStatus.WARN,
            f'{rn}/ee_wrench',
            'not measured: zeros published (no force observer yet)',
            {'measured': False},
        )
        return [base, arm, wd, wrench], air_bps


class _ServoShutdown(HwError):
    """A servo reported overload / overheating (the MX-64 alarm shutdown)."""


class HwNode(Node):
    """Lab robots driver; see the module docstring and docs/hw.md."""

    def __init__(self) -> None:
        super().__init__('hw')
        self.robots: list[_Robot] = []
        self.fault = ''  # latched team fault; '' = none
        self.fault_robot = ''
        self.cfg = cfg = self._configure()
        self.control_rate = cfg.control_rate
        hosts: dict[str, XBeeHost] = {}
        self._host_ports = []
        try:
            for rc in cfg.robots:
                url = rc['base_port']
                if url not in hosts:
                    port = open_port(url, rc['base_baud'], timeout=0)
                    self._host_ports.append(port)
                    hosts[url] = XBeeHost(port, rc['xbee_api_mode'] == 2)
                self.robots.append(_Robot(self, rc, hosts[url]))
            for r in self.robots:
                r.start()
        except BaseException:
            self._close()
            raise
        self.hosts = hosts
        self._host_diag0 = {u: (time.monotonic(), 0, 0) for u in hosts}
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', STATUS)
        self.fk = None
        if cfg.object_state and cfg.grasps:
            from mmr_control.model import MMRModel
            from mmr_hw.object_fk import ObjectFK

            model = MMRModel.from_parameter_set(cfg.params)
            self.fk = ObjectFK(model, cfg.grasps[0])
            # The others, for the disagreement in /diagnostics (a model each: own pin data).
            self.fk_check = [
                ObjectFK(MMRModel.from_parameter_set(cfg.params), g) for g in cfg.grasps[1:]
            ]
            self.pub_obj = self.create_publisher(ObjectState, '/object/state', STATE)
        self._pool = ThreadPoolExecutor(len(self.robots), thread_name_prefix='bus')
        self.cycles = 0
        self.overruns = 0
        self._cycle_times: list[float] = []
        self._cycle_diag0 = (time.monotonic(), 0)
        self.create_timer(1.0 / cfg.control_rate, self._control_cycle)
        self.create_timer(1.0 / cfg.diagnostics_rate, self._diagnostics)
        for r in self.robots:
            self.get_logger().info(
                f'{r.name}: arm {r.p["servo_ids"]} on {r.p["dynamixel_port"]}, base '
                f'{r.p["base_address"]} on {r.p["base_port"]} (API {r.p["xbee_api_mode"]}), '
                f'base {r.p["base_rate"]} Hz, start pose {[round(v, 4) for v in r.base_pose()]}'
            )
        self.get_logger().info(
            f'{len(self.robots)} robot(s), bus cycle {cfg.control_rate:g} Hz, '
            f'{len(hosts)} host radio(s), object state '
            f'{"from " + self.robots[0].name + " forward kinematics" if self.fk else "off"}'
        )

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
        facts = None
        scenario_file = explicit.pop('scenario_file', '') or ''
        config_file = explicit.pop('config_file', '') or ''
        if scenario_file:
            from mmr_control.scenario import Scenario, ScenarioError

            try:
                facts = scenario_facts(Scenario.load(scenario_file))
            except (ScenarioError, ValueError) as exc:
                raise ConfigError(f'parameter scenario_file={scenario_file!r}: {exc}') from None
        config = load_config_file(config_file) if config_file else None
        names = facts['robots'] if facts else list((config or {}).get('robots') or {})
        # Per-robot explicit values: <robot>.<name> (declared once the robots are known).
        explicit.update(
            self._explicit(
                [(f'{rn}.{n}', f'{rn}: {d}') for rn in names for n, _, _, d in ROBOT_PARAMS]
            )
        )
        return resolve(explicit, config, facts, config_name=f'config_file {config_file}')

    # -- cycles ------------------------------------------------------------------------------
    def _control_cycle(self) -> None:
        if self.fault:
            return
        t0 = time.perf_counter()
        try:
            for r in self.robots:
                r.poll_base()
        except HwError as exc:
            self.team_fault(r, f'{type(exc).__name__}: {exc}')
            return
        # The buses are independent ports: their round trips overlap (the SDK waits on the
        # serial port without the GIL), so N robots take about one robot's cycle.
        futures = [self._pool.submit(r.bus_cycle) for r in self.robots]
        for r, f in zip(self.robots, futures, strict=True):
            exc = f.exception()
            if isinstance(exc, HwError):
                self.team_fault(r, f'{type(exc).__name__}: {exc}')
            elif exc is not None:
                raise exc
        if self.fault:
            return
        now = self.get_clock().now().to_msg()
        for r in self.robots:
            if r.fresh_arm:
                r.publish_joint_states(now)
        lead = self.robots[0]
        if self.fk is not None and lead.fresh_arm:
            pos, vel = lead.joint_arrays()
            est = self.fk.estimate(lead.base_pose(), pos, vel)
            o = ObjectState()
            o.header.stamp = now
            o.header.frame_id = 'world'
            o.source = 'forward_kinematics'
            o.pose.position.x, o.pose.position.y, o.pose.position.z = est.position.tolist()
            q = est.quaternion_xyzw
            o.pose.orientation.x, o.pose.orientation.y = float(q[0]), float(q[1])
            o.pose.orientation.z, o.pose.orientation.w = float(q[2]), float(q[3])
            v = est.twist
            o.twist.linear.x, o.twist.linear.y, o.twist.linear.z = v[:3].tolist()
            o.twist.angular.x, o.twist.angular.y, o.twist.angular.z = v[3:].tolist()
            self.pub_obj.publish(o)
        dt = time.perf_counter() - t0
        self.cycles += 1
        self._cycle_times.append(dt)
        if dt > 1.0 / self.control_rate:
            self.overruns += 1

    # -- safety ------------------------------------------------------------------------------
    def team_fault(self, robot: _Robot, why: str) -> None:
        """Latch a fault: every robot's arm torque off and wheels disabled (one object)."""
        if self.fault:
            return
        self.fault, self.fault_robot = why, robot.name
        self.get_logger().error(
            f'FAULT {robot.name}: {why}; every arm torque disabled, every platform stopped'
        )
        self.safe_stop()

    def fault_text(self, robot: _Robot) -> str:
        if not self.fault:
            return ''
        if robot.name == self.fault_robot:
            return self.fault
        return f'team stop: {self.fault_robot}: {self.fault}'

    def safe_stop(self) -> list[str]:
        """Best effort on every robot: wheels disabled, servos torque off. Returns failures."""
        failures = []
        for r in self.robots:
            failures += r.safe_stop()
        for f in failures:
            self.get_logger().error(f'safe stop: {f}')
        return failures

    def _close(self) -> None:
        for r in self.robots:
            r.arm.close()
        for port in self._host_ports:
            try:
                port.close()
            except OSError:
                pass

    def destroy_node(self) -> None:
        if hasattr(self, '_pool'):
            self._pool.shutdown(wait=True)
        self.safe_stop()
        self._close()
        super().destroy_node()

    # -- diagnostics -------------------------------------------------------------------------
    def _diagnostics(self) -> None:
        now = time.monotonic()
        port_rates = {}
        for url, host in self.hosts.items():
            t0, tx0, rx0 = self._host_diag0[url]
            span = max(now - t0, 1e-6)
            tx, rx = (host.bytes_tx - tx0) / span, (host.bytes_rx - rx0) / span
            self._host_diag0[url] = (now, host.bytes_tx, host.bytes_rx)
            cap = next(r.p['base_baud'] for r in self.robots if r.p['base_port'] == url)
            cap /= BITS_PER_BYTE
            port_rates[url] = (tx, rx, max(tx, rx) / cap, len(host.links))
        statuses, air = [], 0.0
        for r in self.robots:
            st, bps = r.diagnostics(now, port_rates)
            statuses += st
            air += bps
        rate = max(r.p['base_rate'] for r in self.robots)
        plan = budget(len(self.robots), rate)
        share = air / RADIO_THROUGHPUT
        serial = max(v[2] for v in port_rates.values())
        level, msg = DiagnosticStatus.OK, 'ok'
        if self.fault:
            level, msg = DiagnosticStatus.ERROR, f'{self.fault_robot}: {self.fault}'
        elif share > AIR_SHARE_FULL or serial > 1.0:
            level, msg = DiagnosticStatus.WARN, 'radio link over budget'
        statuses.append(
            _status(
                level,
                'hw/base_radio',
                msg,
                {
                    'robots': len(self.robots),
                    'host_radios': len(self.hosts),
                    'base_rate_Hz': rate,
                    'air_bits_per_s': air,
                    'air_utilisation_estimate': share,
                    'air_utilisation_budget': plan.air_share,
                    'air_utilisation_full': AIR_SHARE_FULL,
                    'serial_utilisation_max': serial,
                    'serial_utilisation_budget': plan.serial_share,
                    'serial_utilisation_budget_escaped_worst': plan.serial_share_escaped_worst,
                },
            )
        )
        t0, n0 = self._cycle_diag0
        times = self._cycle_times
        self._cycle_times = []
        self._cycle_diag0 = (now, self.cycles)
        span = max(now - t0, 1e-6)
        statuses.append(
            _status(
                DiagnosticStatus.ERROR if self.fault else DiagnosticStatus.OK,
                'hw/bus_cycle',
                self.fault or 'ok',
                {
                    'control_rate_Hz': self.control_rate,
                    'cycles_per_s': (self.cycles - n0) / span,
                    'cycles': self.cycles,
                    'cycle_time_mean_ms': 1e3 * float(np.mean(times)) if times else float('nan'),
                    'cycle_time_max_ms': 1e3 * float(np.max(times)) if times else float('nan'),
                    'overruns': self.overruns,
                },
            )
        )
        if self.fk is not None and self.robots[0].last_arm is not None:
            statuses.append(self._fk_status())
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = statuses
        self.pub_diag.publish(arr)

    def _fk_status(self) -> DiagnosticStatus:
        """How far the other robots' forward kinematics put the object from robot 1's."""
        lead = self.robots[0]
        ref = self.fk.estimate(lead.base_pose(), *lead.joint_arrays())
        kv = {'source': f'{lead.name} forward kinematics', 'grasp': str(list(self.cfg.grasps[0]))}
        worst = 0.0
        for r, fk in zip(self.robots[1:], self.fk_check, strict=True):
            if r.last_arm is None:
                continue
            est = fk.estimate(r.base_pose(), *r.joint_arrays())
            gap = float(np.linalg.norm(est.position - ref.position))
            kv[f'{r.name}_position_disagreement_m'] = gap
            worst = max(worst, gap)
        return _status(
            DiagnosticStatus.OK,
            'hw/object_state',
            'robot 1 forward kinematics; disagreement = odometry/calibration drift',
            kv,
        )


def _status(level: int, name: str, message: str, values: dict) -> DiagnosticStatus:
    s = DiagnosticStatus()
    s.level = level
    s.name = name
    s.message = message
    s.hardware_id = name.split('/')[0]
    s.values = [
        KeyValue(key=k, value=f'{v:.6g}' if isinstance(v, float) else str(v))
        for k, v in values.items()
    ]
    return s


def main(args=None) -> None:
    watch_parent()  # a killed mmr run leaves no hw node driving the robots
    rclpy.init(args=args)
    node = None
    error = None
    try:
        node = HwNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except HwError as exc:
        # A bad parameter or a device that does not answer at start-up: one line, no traceback.
        error = f'hw: {type(exc).__name__}: {exc}'
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    if error:
        print(error, file=sys.stderr, flush=True)
        sys.exit(2)


if __name__ == '__main__':
    main()
