# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The emergency stop every backend honours (docs/safety.md).

Two ways in, for any operator tool:

* the topic ``/estop`` (``std_msgs/Bool``, ``data: true``): e.g.
  ``ros2 topic pub --once /estop std_msgs/msg/Bool "{data: true}"``. The backends subscribe
  reliable and volatile, which every publisher matches (a transient-local one too);
* the service ``~/estop`` of each backend node (``std_srvs/Trigger``): ``/sim/estop``,
  ``/hw/estop``;
* without ros2cli: ``mmr estop [--domain-id N]`` (:func:`send`).

It latches: ``data: false`` does not release it; the backend node must be restarted. The backend
puts every robot in its safe state from the next control period on (sim: zero torque for every
robot; hw: the team safe stop, wheels disabled then every servo torque off) and reports it
(``/sim/status.stopped``, the hw diagnostics at ERROR), and ``mmr run`` ends the run with exit code
5.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

__all__ = ['ESTOP_FAULT', 'QOS', 'TOPIC', 'EmergencyStop', 'send']

TOPIC = '/estop'
#: The fault text a backend reports for it (the hw diagnostics: ``team stop: operator: ...``).
ESTOP_FAULT = 'emergency stop'
#: Reliable and volatile: matched by any publisher, `ros2 topic pub`'s default included.
QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


class EmergencyStop:
    """The /estop subscription and ``~/estop`` service of one backend node.

    ``on_stop(reason)`` is called once, at the first trigger, from the node's executor (the
    backend applies its safe state there and on every later period while :attr:`reason` is set).
    """

    def __init__(self, node: Node, on_stop: Callable[[str], None]) -> None:
        self.reason = ''
        self._node = node
        self._on_stop = on_stop
        node.create_subscription(Bool, TOPIC, self._on_msg, QOS)
        node.create_service(Trigger, '~/estop', self._on_srv)

    @property
    def active(self) -> bool:
        return bool(self.reason)

    def trigger(self, reason: str) -> None:
        if self.reason:
            return
        self.reason = reason
        self._node.get_logger().error(f'EMERGENCY STOP: {reason}')
        self._on_stop(reason)

    def _on_msg(self, msg: Bool) -> None:
        if msg.data:
            self.trigger(f'{TOPIC} (data: true)')

    def _on_srv(self, _req, res):
        self.trigger(f'{self._node.get_fully_qualified_name()}/estop service')
        res.success, res.message = True, f'emergency stop active: {self.reason}'
        return res


def send(node: Node, timeout: float) -> int:
    """Publish ``/estop`` ``data: true`` from ``node`` once a backend listens (waiting up to
    ``timeout`` [s]), three times over 0.3 s (reliable); returns how many subscriptions matched
    (0: nobody listened, nothing sent)."""
    pub = node.create_publisher(Bool, TOPIC, QOS)
    end = time.monotonic() + timeout
    while pub.get_subscription_count() == 0 and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    n = pub.get_subscription_count()
    if n:
        for _ in range(3):
            pub.publish(Bool(data=True))
            rclpy.spin_once(node, timeout_sec=0.1)
    return n
