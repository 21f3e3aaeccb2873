# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The ``live_view`` node: every mmr topic served live over the Foxglove WebSocket protocol.

Open Foxglove, "Open connection" → "Foxglove WebSocket" → ``ws://127.0.0.1:8765``, and load
the layout docs/foxglove/mmr.json. The node finds topics as the recorder does
(:class:`mmr_bringup.topic_mirror.TopicMirrorNode`: same topic set, same QoS matching),
subscribes raw (``raw=True``) and hands the serialized CDR bytes untouched to one Foxglove
channel per topic: message encoding ``cdr``, schema ``pkg/msg/Type`` in ``ros2msg`` (the
definition with its nested ones, as the bag stores it). Nothing is decoded, and nothing is
sent to a channel no client subscribes to. The last message of a latched (transient-local)
topic, /robot_description and /tf_static, is sent again to every client that subscribes later.
Messages are stamped with the node clock at reception (``/clock`` time with
``use_sim_time:=true``, as the recorder stamps the bag).

The server listens on 127.0.0.1 only by default: anyone who can reach the port sees every
topic, so ``host:=0.0.0.0`` (or a LAN address) is the user's choice to make.

    ros2 run mmr_bringup live_view --ros-args -p port:=8765
    mmr run ch4_sim --live             # the same node in a run (--live-port N)
"""

from __future__ import annotations

import threading

import foxglove
from foxglove.websocket import ChannelView, Client, ServerListener
from rclpy.qos import DurabilityPolicy

from mmr_bringup.recorder import TypeRegistry
from mmr_bringup.topic_mirror import TopicMirrorNode
from mmr_ros.node_main import spin_node

#: KEEP_LAST depth of every live-view subscription [messages].
QOS_DEPTH = 10
#: Outgoing messages buffered per client before the oldest are dropped (a slow client).
BACKLOG = 4096


class _Latched(ServerListener):
    """Keeps the last message of each latched channel and sends it to a client subscribing
    later (the SDK keeps none). A subscriber already there then receives it once more."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._last: dict[int, tuple[foxglove.Channel, bytes, int]] = {}

    def keep(self, channel: foxglove.Channel, data: bytes, log_time: int) -> None:
        with self._lock:
            self._last[channel.id()] = (channel, data, log_time)

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        with self._lock:
            last = self._last.get(channel.id)
        if last is not None:
            last[0].log(last[1], log_time=last[2])


class LiveViewNode(TopicMirrorNode):
    """Serves the mmr topics (or the ``topics`` parameter) to Foxglove at ``ws://host:port``."""

    verb = 'not served'

    def __init__(self) -> None:
        super().__init__(
            'live_view',
            {
                'host': (
                    '127.0.0.1',
                    'address the WebSocket server listens on; the default serves this machine '
                    'only, opening it (0.0.0.0 or a LAN address) to others is the user\'s choice',
                ),
                'port': (8765, 'TCP port of the WebSocket server; 0 = any free port (logged)'),
            },
        )
        host, port = self.params['host'], self.params['port']
        if not isinstance(host, str) or not host:
            raise ValueError(f'parameter host={host!r}: must be an address such as 127.0.0.1')
        if not isinstance(port, int) or isinstance(port, bool) or not 0 <= port <= 65535:
            raise ValueError(f'parameter port={port!r}: must be an integer 0..65535 (0: any)')
        self._types = TypeRegistry()
        self.counts: dict[str, int] = {}
        self._latched = _Latched()
        self._fg_context = foxglove.Context()
        try:
            self._server = foxglove.start_server(
                name='mmr',
                host=host,
                port=port,
                server_listener=self._latched,
                context=self._fg_context,
                message_backlog_size=BACKLOG,
            )
        except Exception as exc:  # the SDK raises its own error types (address in use, ...)
            raise ValueError(f'parameter host/port: cannot listen on {host}:{port}: {exc}') from exc
        self.port = self._server.port
        self.get_logger().info(f'live view: ws://{host}:{self.port}')
        self.start_discovery()

    def open_topic(self, topic: str, msgtype: str, offered) -> foxglove.Channel:
        msgdef, _ = self._types.definition(msgtype)  # RecorderError: not served
        schema = foxglove.Schema(name=msgtype, encoding='ros2msg', data=msgdef.encode('utf-8'))
        self.counts[topic] = 0
        return foxglove.Channel(
            topic, message_encoding='cdr', schema=schema, context=self._fg_context
        )

    def sink(self, topic: str, handle: object, durability: DurabilityPolicy):
        channel, clock, counts = handle, self.get_clock(), self.counts
        latched = self._latched if durability == DurabilityPolicy.TRANSIENT_LOCAL else None

        def on_message(data: bytes) -> None:
            now = clock.now().nanoseconds
            if latched is not None:
                latched.keep(channel, data, now)
            channel.log(data, log_time=now)
            counts[topic] += 1

        return on_message

    def qos_depth(self) -> int:
        return QOS_DEPTH

    def destroy_node(self) -> None:
        self.get_logger().info(f'live view: messages received per topic {self.counts}')
        self.drop_subscriptions()
        server, self._server = getattr(self, '_server', None), None
        if server is not None:
            server.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run mmr_bringup live_view``."""
    spin_node(LiveViewNode, 'live_view', args)


if __name__ == '__main__':
    main()
