# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""What the recorder and the live view share: find the mmr topics, and take them raw.

:class:`TopicMirrorNode` looks the graph up every ``discovery_period`` seconds. Each topic it
wants (the ``topics`` parameter, or every mmr topic, :func:`mmr_bringup.recorder.is_mmr_topic`)
with exactly one type and at least one publisher is subscribed raw (``raw=True``: the
serialized CDR bytes, nothing decoded), with the reliability and durability its publishers
offer (:func:`mmr_bringup.recorder.subscription_policies`). When a publisher with a weaker QoS
joins, the topic is subscribed again so that it is heard too. A topic with several types is
skipped and warned about once.

A subclass says what a topic becomes (:meth:`TopicMirrorNode.open_topic`, once per topic) and
what each message does (:meth:`TopicMirrorNode.sink`, once per subscription).
"""

from __future__ import annotations

from collections.abc import Callable

from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription
from rclpy.topic_endpoint_info import TopicEndpointInfo
from rosbags.interfaces import Qos

from mmr_bringup.recorder import RecorderError, is_mmr_topic, offered_qos, subscription_policies

#: The parameters every mirror declares: (default, description).
COMMON_PARAMETERS = {
    'topics': (
        [],
        'topics to take (absolute names); empty = every mmr topic: /clock, /object/*, '
        '/mmr<i>/*, /leader/* (formation), /sim/status, /sim/truth, /coordinator/status, '
        '/diagnostics, /robot_description, /tf, /tf_static',
    ),
    'discovery_period': (0.5, 'how often new topics and publishers are looked up [s]'),
}


def offered_of(info: TopicEndpointInfo) -> Qos:
    """The QoS a publisher offers, as the mirrors match it."""
    q = info.qos_profile
    return offered_qos(
        history=int(q.history),
        depth=q.depth,
        reliability=int(q.reliability),
        durability=int(q.durability),
        deadline_ns=q.deadline.nanoseconds,
        lifespan_ns=q.lifespan.nanoseconds,
        liveliness=int(q.liveliness),
        liveliness_lease_duration_ns=q.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=q.avoid_ros_namespace_conventions,
    )


class TopicMirrorNode(Node):
    """A node that subscribes raw to every topic it wants, as publishers appear.

    ``parameters`` are the node's own, declared after :data:`COMMON_PARAMETERS`; their values
    (``None`` for a ``topics`` not given) are in :attr:`params` once the constructor returns.
    The subclass validates its own, sets itself up, then calls :meth:`start_discovery`.
    """

    #: What happens to a topic, in log lines: "not recorded", "not served".
    verb = 'taken'

    def __init__(self, name: str, parameters: dict[str, tuple[object, str]]) -> None:
        super().__init__(name)
        specs = {**COMMON_PARAMETERS, **parameters}
        for key, (default, desc) in specs.items():
            if key == 'topics':
                # Declared by type: a default of [] would make it a byte array, and a list of
                # names in a params file would then be refused.
                self.declare_parameter(
                    key,
                    Parameter.Type.STRING_ARRAY,
                    ParameterDescriptor(
                        description=desc, type=ParameterType.PARAMETER_STRING_ARRAY
                    ),
                )
            else:
                self.declare_parameter(key, default, ParameterDescriptor(description=desc))
        self.params = {key: self._value(key) for key in specs}
        topics = [str(t) for t in (self.params['topics'] or [])]
        bad = [t for t in topics if not t.startswith('/')]
        if bad:
            raise ValueError(f'parameter topics: names must be absolute (start with "/"): {bad}')
        period = self.params['discovery_period']
        if not isinstance(period, float | int) or isinstance(period, bool) or not period > 0:
            raise ValueError(f'parameter discovery_period={period!r}: must be > 0 [s]')
        self.explicit = frozenset(topics)
        self._subs: dict[str, tuple[Subscription, tuple[int, int]]] = {}
        self._opened: dict[str, object] = {}
        self._warned: set[str] = set()

    # -- what a subclass says -------------------------------------------------------------
    def open_topic(self, topic: str, msgtype: str, offered: list[Qos]) -> object:
        """Called once, before a topic's first subscription; the value is given to
        :meth:`sink`. Raise :class:`RecorderError` to leave the topic out (logged once)."""
        raise NotImplementedError

    def sink(self, topic: str, handle: object, durability: DurabilityPolicy):
        """The callback of one raw subscription: ``f(data: bytes)``."""
        raise NotImplementedError

    def qos_depth(self) -> int:
        """KEEP_LAST depth of each subscription [messages]."""
        raise NotImplementedError

    # -- the shared part ------------------------------------------------------------------
    def start_discovery(self) -> None:
        """Look the graph up now, then every ``discovery_period`` seconds."""
        self.discover()
        # Steady clock: with use_sim_time a node-clock timer would not tick before the first
        # /clock, and the /clock publisher would never be discovered.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(float(self.params['discovery_period']), self.discover, clock=steady)

    def wanted(self, topic: str) -> bool:
        return topic in self.explicit if self.explicit else is_mmr_topic(topic)

    def _warn_once(self, topic: str, log: Callable[[str], object], text: str) -> None:
        if topic not in self._warned:
            self._warned.add(topic)
            log(text)

    def discover(self) -> None:
        """Subscribe to each wanted topic that has publishers, or again with weaker QoS."""
        for topic, types in self.get_topic_names_and_types():
            if not self.wanted(topic):
                continue
            if len(types) != 1:
                self._warn_once(
                    topic,
                    self.get_logger().warning,
                    f'{topic} has several types {types}: {self.verb}',
                )
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue  # only subscribers so far: nothing to take, nothing to match
            offered = [offered_of(i) for i in infos]
            reliability, durability = subscription_policies(offered)
            policies = (reliability.value, durability.value)
            if topic in self._subs:
                sub, current = self._subs[topic]
                if current == policies:
                    continue
                # A publisher with a weaker QoS joined: resubscribe so it is heard too.
                self.destroy_subscription(sub)
                self.get_logger().info(f'{topic}: resubscribing with {reliability.name}')
            elif topic not in self._opened:
                try:
                    self._opened[topic] = self.open_topic(topic, types[0], offered)
                except RecorderError as exc:
                    self._warn_once(topic, self.get_logger().error, f'{topic} {self.verb}: {exc}')
                    continue
            self._subscribe(topic, types[0], policies)

    def _subscribe(self, topic: str, msgtype: str, policies: tuple[int, int]) -> None:
        pkg, _, name = msgtype.split('/')
        module = __import__(f'{pkg}.msg', fromlist=[name])
        durability = DurabilityPolicy(policies[1])
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=self.qos_depth(),
            reliability=ReliabilityPolicy(policies[0]),
            durability=durability,
        )
        callback = self.sink(topic, self._opened[topic], durability)
        sub = self.create_subscription(getattr(module, name), topic, callback, qos, raw=True)
        self._subs[topic] = (sub, policies)

    def _value(self, name: str):
        try:
            return self.get_parameter(name).value
        except ParameterUninitializedException:  # topics: not given
            return None

    def drop_subscriptions(self) -> None:
        """Destroy every mirror subscription (idempotent)."""
        for sub, _ in self._subs.values():
            self.destroy_subscription(sub)
        self._subs.clear()

    def destroy_node(self) -> None:
        self.drop_subscriptions()
        super().destroy_node()
