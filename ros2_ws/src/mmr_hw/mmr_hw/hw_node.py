# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The ``hw`` node: one lab robot (namespace-free topic names ``/<robot_name>/...``) behind the
topic contract of docs/topics.md, identical to the sim node's.

Per control period (``control_rate``): read the base link (telemetry → wheel states, odometry),
sync-write the arm's Goal Torques and bulk-read its state, publish joint_states / ee_wrench.
Per base period (``base_rate``): wheel torques → speed setpoints (``wheel_core.TorqueToSpeed``)
→ WheelCommand. Safety: see docs/hw.md §Safety.
"""

import math
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import JointState

from mmr_control.qos import COMMAND, STATE, STATUS
from mmr_hw import DEFAULT_JOINTS, mx64, xbee
from mmr_hw import payload as pl
from mmr_hw.base_link import BaseLink
from mmr_hw.budget import BITS_PER_BYTE, RADIO_THROUGHPUT
from mmr_hw.dynamixel_bus import DynamixelBus
from mmr_hw.errors import ConfigError, DynamixelCommError, HwError
from mmr_hw.transport import open_port
from mmr_hw.wheel_core import DiffDriveOdometry, EncoderUnwrap, SecondOrderFilter, TorqueToSpeed
from mmr_msgs.msg import JointEffortCommand

_PARAMS = (
    # name, default (None = required), description
    ('robot_name', 'mmr1', 'robot namespace in topic names, e.g. mmr1'),
    ('joint_names', list(DEFAULT_JOINTS), 'actuated joints in topic order: 2 wheels, then arm'),
    ('dynamixel_port', '', 'Dynamixel bus serial URL (/dev/ttyUSB0, a pty, socket://)'),
    ('dynamixel_baud', 1_000_000, 'Dynamixel bus rate [baud]'),
    ('servo_ids', [1, 2, 3, 4], 'MX-64T ids of joint_1..joint_m [-]'),
    ('servo_directions', [1, 1, 1, 1], 'per joint: +1 servo CCW = joint positive, -1 reversed'),
    ('joint_offsets', [math.pi] * 4, 'per joint: servo angle at joint zero [rad] (0..2pi)'),
    ('servo_torque_per_amp', mx64.TORQUE_PER_AMP, 'MX-64 current-to-torque constant [N.m/A]'),
    ('arm_torque_limits', [5.0] * 4, 'per joint |torque| clamp [N.m]'),
    ('base_port', '', 'host XBee serial URL'),
    ('base_baud', 115_200, 'host XBee UART rate [baud]'),
    ('xbee_api_mode', 2, 'XBee API mode: 1 (unescaped) or 2 (escaped)'),
    ('base_address', '0x0013A20040000001', "base board's XBee 64-bit address (hex string)"),
    ('base_rate', 20.0, 'wheel command / telemetry rate per robot [Hz] (budget: docs)'),
    ('heartbeat_rate', 1.0, 'heartbeat rate [Hz]'),
    ('control_rate', 200.0, 'Dynamixel bus cycle and joint_states rate [Hz]'),
    ('diagnostics_rate', 1.0, '/diagnostics rate [Hz]'),
    ('watchdog_timeout', 0.1, 'no fresh effort command this long: zero torque, wheels off [s]'),
    ('board_watchdog', 0.25, "base board's own watchdog [s]"),
    ('board_kp', 0.05, 'board PI proportional gain [duty/(rad/s)]'),
    ('board_ki', 0.5, 'board PI integral gain [duty/rad]'),
    ('wheel_radius', 0.0, 'driven wheel radius [m] (mmr_description mob_ets)'),
    ('wheel_separation', 0.0, 'distance between driven wheels [m] (mmr_description mob_ets)'),
    ('encoder_counts_per_rev', 400, 'encoder counts per motor revolution (E4P-100: 4 x 100)'),
    ('gear_ratio', 30.0, 'motor revolutions per wheel revolution [-]'),
    ('wheel_directions', [1, 1], 'right, left: +1 when positive counts = wheel forward'),
    ('wheel_torque_limit', 2.0, 'wheel |torque| command clamp [N.m]'),
    ('wheel_virtual_inertia', 0.05, 'admittance inertia J_v for torque -> speed [kg.m^2]'),
    ('wheel_virtual_damping', 0.0, 'admittance damping b_v [N.m.s/rad]'),
    ('wheel_max_speed', 20.0, 'wheel speed setpoint clamp [rad/s] (200 rpm = 20.9)'),
    ('velocity_filter_omega_n', 30.0, 'second-order wheel velocity filter bandwidth [rad/s]'),
    ('velocity_filter_zeta', 1.0, 'second-order wheel velocity filter damping [-]'),
    (
        'initial_pose',
        [0.0, 0.0, 0.0],
        'start pose of the platform in world: x [m], y [m], yaw [rad]',
    ),
    ('max_comm_errors', 5, 'consecutive Dynamixel comm failures before the arm is faulted [-]'),
)


class HwNode(Node):
    """Lab robot driver; see the module docstring and docs/hw.md."""

    def __init__(self) -> None:
        super().__init__('hw')
        p = {}
        for name, default, desc in _PARAMS:
            self.declare_parameter(name, default, ParameterDescriptor(description=desc))
            p[name] = self.get_parameter(name).value
        self.p = p
        self._validate(p)
        rn = p['robot_name']
        self.joints = list(p['joint_names'])
        m = len(self.joints) - 2
        self.m = m
        self._torque = np.zeros(m + 2)  # last accepted command [N.m]
        self._cmd_time = None  # monotonic time of the last accepted command
        self.rejected = 0
        self.watchdog_trips = 0
        self._stopped = True
        self.fault = ''  # latched fault text; '' = none
        self.servo_errors = np.zeros(m, dtype=int)
        self.arm = None
        self._consecutive_comm = 0
        self.last_arm = None
        self.clamped = 0

        self.base_serial = open_port(p['base_port'], p['base_baud'], timeout=0)
        self.base = BaseLink(self.base_serial, int(p['base_address'], 16), p['xbee_api_mode'] == 2)
        self.arm = DynamixelBus(
            p['dynamixel_port'],
            p['dynamixel_baud'],
            p['servo_ids'],
            p['servo_directions'],
            p['joint_offsets'],
            p['servo_torque_per_amp'],
            p['arm_torque_limits'],
        )
        self.arm.open()
        self.arm.enable_torque_mode()
        self.base.send_config(
            0, round(p['board_watchdog'] * 1000), p['board_kp'], p['board_ki'], p['wheel_max_speed']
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
        self.telemetry_count = 0
        self.base_setpoint = np.zeros(2)

        self.pub_js = self.create_publisher(JointState, f'/{rn}/joint_states', STATE)
        self.pub_odom = self.create_publisher(Odometry, f'/{rn}/odom', STATE)
        self.pub_wrench = self.create_publisher(WrenchStamped, f'/{rn}/ee_wrench', STATE)
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', STATUS)
        self.create_subscription(
            JointEffortCommand, f'/{rn}/effort_command', self._on_command, COMMAND
        )
        self._diag_t0 = (time.monotonic(), 0, 0)
        self.create_timer(1.0 / p['control_rate'], self._control_cycle)
        self.create_timer(1.0 / p['base_rate'], self._base_cycle)
        self.create_timer(1.0 / p['heartbeat_rate'], self._heartbeat)
        self.create_timer(1.0 / p['diagnostics_rate'], self._diagnostics)
        self.get_logger().info(
            f'{rn}: arm {p["servo_ids"]} on {p["dynamixel_port"]}, base '
            f'{p["base_address"]} on {p["base_port"]} (API '
            f'{p["xbee_api_mode"]}), base {p["base_rate"]} Hz'
        )

    # -- parameters ------------------------------------------------------------------------
    @staticmethod
    def _validate(p: dict) -> None:
        def need(cond: bool, name: str, why: str) -> None:
            if not cond:
                raise ConfigError(f'parameter {name}={p[name]!r}: {why}')

        need(bool(p['robot_name']), 'robot_name', 'must not be empty')
        need(
            len(p['joint_names']) == 2 + len(p['servo_ids']),
            'joint_names',
            'need 2 wheel joints then one per servo id',
        )
        need(bool(p['dynamixel_port']), 'dynamixel_port', 'set the Dynamixel bus port')
        need(bool(p['base_port']), 'base_port', 'set the host XBee port')
        need(p['xbee_api_mode'] in (1, 2), 'xbee_api_mode', 'must be 1 or 2')
        try:
            int(p['base_address'], 16)
        except ValueError:
            need(False, 'base_address', 'must be a hex string such as 0x0013A20040000001')
        for k in (
            'base_rate',
            'heartbeat_rate',
            'control_rate',
            'diagnostics_rate',
            'watchdog_timeout',
            'board_watchdog',
            'wheel_radius',
            'wheel_separation',
            'gear_ratio',
            'wheel_torque_limit',
            'encoder_counts_per_rev',
            'dynamixel_baud',
            'base_baud',
        ):
            need(p[k] > 0, k, 'must be > 0')
        need(p['board_watchdog'] >= 0.02, 'board_watchdog', 'must be >= 0.02 s')
        need(p['base_rate'] <= p['control_rate'], 'base_rate', 'must not exceed control_rate')
        need(
            len(p['wheel_directions']) == 2 and all(abs(d) == 1 for d in p['wheel_directions']),
            'wheel_directions',
            'two entries, each +1 or -1',
        )
        need(len(p['initial_pose']) == 3, 'initial_pose', 'x, y, yaw')
        need(p['max_comm_errors'] >= 1, 'max_comm_errors', 'must be >= 1')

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
    def _control_cycle(self) -> None:
        if self.fault:
            return
        try:
            self._poll_base()
            fresh = self._fresh()
            if not fresh and not self._stopped:
                self.watchdog_trips += 1
                self.get_logger().warn('watchdog: no fresh effort command, torques zeroed')
            self._stopped = not fresh
            tau_arm = self._torque[2:] if fresh else np.zeros(self.m)
            self.clamped += self.arm.write_torques(tau_arm)
            try:
                st = self.arm.read_state()
                self._consecutive_comm = 0
            except DynamixelCommError as exc:
                self._consecutive_comm += 1
                if self._consecutive_comm >= self.p['max_comm_errors']:
                    raise
                self.get_logger().debug(f'bus cycle missed: {exc}')
                return
            self.last_arm = st
            self.servo_errors = st.error
            shut = np.bitwise_and(st.error, mx64.SHUTDOWN_ERRORS)
            if np.any(shut):
                k = int(np.flatnonzero(shut)[0])
                self._fault(
                    f'servo {self.p["servo_ids"][k]} ({self.joints[2 + k]}): '
                    f'{", ".join(mx64.error_names(int(st.error[k])))}'
                )
            self._publish_joint_states(st)
        except HwError as exc:
            self._fault(f'{type(exc).__name__}: {exc}')

    def _poll_base(self) -> None:
        for msg in self.base.poll():
            if isinstance(msg, pl.Telemetry):
                self._on_telemetry(msg)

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
        self.telemetry_count += 1
        self._publish_odom()

    def _base_cycle(self) -> None:
        if self.fault:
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
            self._fault(f'{type(exc).__name__}: {exc}')

    def _heartbeat(self) -> None:
        if self.fault:
            return
        try:
            self.base.send_heartbeat(int(time.monotonic() * 1000))
        except HwError as exc:
            self._fault(f'{type(exc).__name__}: {exc}')

    # -- safety ------------------------------------------------------------------------------
    def _fault(self, why: str) -> None:
        """Latch a fault: arm torque off, wheels disabled; the node keeps reporting."""
        if self.fault:
            return
        self.fault = why
        self.get_logger().error(f'FAULT: {why}; arm torque disabled, wheels stopped')
        self.safe_stop()

    def safe_stop(self) -> list[str]:
        """Best effort: wheels disabled, every servo torque off. Returns what failed."""
        failures = []
        try:
            self.base.send_wheels(0.0, 0.0, enable=False)
        except HwError as exc:
            failures.append(f'base: {exc}')
        if self.arm is not None:
            failures += self.arm.disable()
        for f in failures:
            self.get_logger().error(f'safe stop: {f}')
        return failures

    def destroy_node(self) -> None:
        self.safe_stop()
        if self.arm is not None:
            self.arm.close()
        try:
            self.base_serial.close()
        except OSError:
            pass
        super().destroy_node()

    # -- publishing --------------------------------------------------------------------------
    def _publish_joint_states(self, st) -> None:
        now = self.get_clock().now().to_msg()
        js = JointState()
        js.header.stamp = now
        js.name = self.joints
        js.position = [float(v) for v in np.concatenate([self.wheel_pos, st.position])]
        js.velocity = [float(v) for v in np.concatenate([self.wheel_vel, st.velocity])]
        wheel_tau = (
            np.clip(self._torque[:2], -self.p['wheel_torque_limit'], self.p['wheel_torque_limit'])
            if not self._stopped
            else np.zeros(2)
        )
        js.effort = [float(v) for v in np.concatenate([wheel_tau, st.effort])]
        self.pub_js.publish(js)
        w = WrenchStamped()
        w.header.stamp = now
        w.header.frame_id = f'{self.p["robot_name"]}/grasp'
        self.pub_wrench.publish(w)  # zeros: not measured, flagged in /diagnostics

    def _publish_odom(self) -> None:
        o = Odometry()
        o.header.stamp = self.get_clock().now().to_msg()
        o.header.frame_id = 'world'
        o.child_frame_id = f'{self.p["robot_name"]}/base_link'
        o.pose.pose.position.x, o.pose.pose.position.y = self.odom.x, self.odom.y
        o.pose.pose.orientation.z = math.sin(0.5 * self.odom.yaw)
        o.pose.pose.orientation.w = math.cos(0.5 * self.odom.yaw)
        v, w = self.odom.twist(self.wheel_vel[0], self.wheel_vel[1])
        o.twist.twist.linear.x, o.twist.twist.angular.z = v, w
        self.pub_odom.publish(o)

    def _diagnostics(self) -> None:
        rn = self.p['robot_name']
        now = time.monotonic()
        t0, tx0, rx0 = self._diag_t0
        s = self.base.stats
        span = max(now - t0, 1e-6)
        tx_bps, rx_bps = (s.bytes_tx - tx0) / span, (s.bytes_rx - rx0) / span
        self._diag_t0 = (now, s.bytes_tx, s.bytes_rx)
        cap = self.p['base_baud'] / BITS_PER_BYTE
        d = self.base.deframer.stats
        tel = self.last_telemetry
        age = now - self.last_telemetry_time if self.last_telemetry_time else float('inf')
        faults = tel.faults if tel else 0
        base_level = DiagnosticStatus.OK
        base_msg = 'ok'
        if self.fault:
            base_level, base_msg = DiagnosticStatus.ERROR, self.fault
        elif age > 3.0 / self.p['base_rate']:
            base_level, base_msg = DiagnosticStatus.WARN, f'no telemetry for {age:.2f} s'
        elif faults & ~pl.FAULT_WATCHDOG or (faults & pl.FAULT_WATCHDOG and not self._stopped):
            base_level = DiagnosticStatus.WARN
            base_msg = ', '.join(n for b, n in pl.FAULT_NAMES.items() if faults & b)
        base = _status(
            base_level,
            f'{rn}/base_link',
            base_msg,
            {
                'serial_tx_bytes_per_s': tx_bps,
                'serial_rx_bytes_per_s': rx_bps,
                'serial_utilisation': max(tx_bps, rx_bps) / cap,
                'air_utilisation_estimate': self._air_share(tx_bps, rx_bps),
                'frames_ok': d.frames,
                'frame_errors': self.base.frame_errors,
                'bad_checksum': d.bad_checksum,
                'truncated': d.truncated,
                'unknown_type': d.unknown_type,
                'bad_length': d.bad_length,
                'payload_errors': s.payload_crc_errors,
                'unknown_payloads': s.unknown_payloads,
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
        if self.fault:
            arm_level, arm_msg = DiagnosticStatus.ERROR, self.fault
        elif any(errs):
            arm_level, arm_msg = DiagnosticStatus.WARN, 'servo error bits set'
        kv = {
            'comm_errors': self.arm.comm_errors,
            'clamped_commands': self.clamped,
            'bus_tx_bytes': self.arm.bytes_tx,
            'bus_rx_bytes': self.arm.bytes_rx,
        }
        for k, sid in enumerate(self.p['servo_ids']):
            kv[f'servo_{sid}_error'] = ', '.join(mx64.error_names(errs[k])) or 'none'
            kv[f'servo_{sid}_temperature_C'] = float(st.temperature[k]) if st else float('nan')
            kv[f'servo_{sid}_voltage_V'] = float(st.voltage[k]) if st else float('nan')
        arm = _status(arm_level, f'{rn}/arm', arm_msg, kv)
        wd = _status(
            DiagnosticStatus.ERROR
            if self.fault
            else (DiagnosticStatus.WARN if self._stopped else DiagnosticStatus.OK),
            f'{rn}/command',
            self.fault or ('stopped: no fresh command' if self._stopped else 'commands fresh'),
            {
                'watchdog_timeout_s': self.p['watchdog_timeout'],
                'watchdog_trips': self.watchdog_trips,
                'rejected_commands': self.rejected,
                'stopped': self._stopped,
                'fault': self.fault or 'none',
            },
        )
        wrench = _status(
            DiagnosticStatus.WARN,
            f'{rn}/ee_wrench',
            'not measured: zeros published (no force observer yet)',
            {'measured': False},
        )
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [base, arm, wd, wrench]
        self.pub_diag.publish(arr)

    def _air_share(self, tx_bps: float, rx_bps: float) -> float:
        """RF payload share of the radio's throughput, from the serial bytes of this robot."""
        n_tx = self.base.stats.frames_tx
        if not n_tx:
            return 0.0
        # Payload fraction of a frame: (frame − framing) / frame, for command and telemetry.
        cmd = pl.SIZE[pl.WHEEL_COMMAND]
        tel = pl.SIZE[pl.TELEMETRY]
        f_tx = cmd / (cmd + xbee.TX_REQUEST_OVERHEAD)
        f_rx = tel / (tel + xbee.RX_PACKET_OVERHEAD)
        return 8.0 * (tx_bps * f_tx + rx_bps * f_rx) / RADIO_THROUGHPUT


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
    rclpy.init(args=args)
    node = None
    try:
        node = HwNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
