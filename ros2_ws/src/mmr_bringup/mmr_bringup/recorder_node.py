# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The ``recorder`` node: every mmr topic into one rosbag2 bag (MCAP), without ros2 bag.

Thin node over :mod:`mmr_bringup.recorder`. It discovers topics every ``discovery_period``
seconds, subscribes raw (``raw=True``: the serialized CDR bytes go to the bag untouched) with
the reliability/durability its publishers offer, and stamps each message with the node clock
at reception: wall time, or ``/clock`` time with ``use_sim_time:=true`` (so a bag of a sim run
replays in sim time; messages received before the first ``/clock`` are stamped 0, as in
``ros2 bag record --use-sim-time``). SIGINT and SIGTERM close the bag complete.

    ros2 run mmr_bringup recorder --ros-args -p output:=/tmp/run1/bag
"""

from __future__ import annotations

import sys
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy

from mmr_bringup.recorder import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_FLUSH_PERIOD,
    STORAGES,
    BagRecorder,
    RecorderError,
    TopicRecord,
)
from mmr_bringup.topic_mirror import TopicMirrorNode
from mmr_ros.node_main import spin, spin_node

#: The recorder's default batch: 10 ms of messages per wake-up (5 periods of a 500 Hz run;
#: every queue holds ``qos_depth`` = 100). Larger batches than MAX_BATCH_PERIOD could overrun
#: those queues at the rates of the graph.
DEFAULT_BATCH_PERIOD = 0.01
MAX_BATCH_PERIOD = 0.05


class RecorderNode(TopicMirrorNode):
    """Records the mmr topics (or the ``topics`` parameter) into the bag at ``output``."""

    verb = 'not recorded'

    def __init__(self) -> None:
        super().__init__(
            'recorder',
            {
                'output': ('', 'bag directory to create [path]; must not exist yet'),
                'storage': ('mcap', f'rosbag2 storage plugin, one of {list(STORAGES)}'),
                'max_chunk_size': (
                    DEFAULT_CHUNK_SIZE,
                    'an MCAP chunk is closed when its records exceed this size [bytes]',
                ),
                'flush_period': (
                    DEFAULT_FLUSH_PERIOD,
                    'the open chunk is closed and flushed to disk at least this often [s]; '
                    'bounds what a SIGKILL loses',
                ),
                'qos_depth': (100, 'KEEP_LAST depth of every recorder subscription [messages]'),
                'batch_period': (
                    DEFAULT_BATCH_PERIOD,
                    'messages are taken in batches, at most one wake-up this often [s] (a '
                    'recorder off the control loop costs the loop less CPU); 0: each on arrival',
                ),
            },
        )
        p = self.params
        output = str(p['output'])
        if not output:
            raise ValueError('parameter output is required: the bag directory to create')
        if p['storage'] not in STORAGES:
            raise ValueError(
                f'parameter storage={p["storage"]!r}: unsupported, the recorder writes '
                f'{list(STORAGES)}'
            )
        for name in ('max_chunk_size', 'qos_depth'):
            if not isinstance(p[name], int) or p[name] <= 0:
                raise ValueError(f'parameter {name}={p[name]!r}: must be a positive integer')
        if not isinstance(p['flush_period'], float | int) or not p['flush_period'] > 0:
            raise ValueError(f'parameter flush_period={p["flush_period"]!r}: must be > 0 [s]')
        bp = p['batch_period']
        if not isinstance(bp, float | int) or not 0 <= bp <= MAX_BATCH_PERIOD:
            raise ValueError(
                f'parameter batch_period={bp!r}: must be in [0, {MAX_BATCH_PERIOD:g}] [s]'
            )
        self.batch_period = float(bp)
        if Path(output).exists():
            raise ValueError(f'parameter output={output!r}: exists already, choose a new path')
        try:
            self._bag = BagRecorder(
                Path(output),
                storage=p['storage'],
                chunk_size=p['max_chunk_size'],
                flush_period=float(p['flush_period']),
            )
        except RecorderError as exc:
            raise ValueError(f'parameter output={output!r}: {exc}') from exc
        self._depth = int(p['qos_depth'])
        self._records: dict[str, TopicRecord] = {}
        self.start_discovery()
        # Ticks at half the flush period; maybe_flush flushes only chunks older than it.
        # Steady clock, as the discovery timer: /clock may not tick yet.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(float(p['flush_period']) / 2, self._bag.maybe_flush, clock=steady)
        what = ', '.join(sorted(self.explicit)) if self.explicit else 'every mmr topic'
        self.get_logger().info(f'recording {what} into {output}')

    def open_topic(self, topic: str, msgtype: str, offered) -> TopicRecord:
        self._records[topic] = self._bag.add_topic(topic, msgtype, offered)
        return self._records[topic]

    def sink(self, topic: str, handle: object, durability: DurabilityPolicy):
        record, bag, clock = handle, self._bag, self.get_clock()

        def on_message(data: bytes) -> None:
            bag.write(record, clock.now().nanoseconds, data)

        return on_message

    def qos_depth(self) -> int:
        return self._depth

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic."""
        return {t: r.count for t, r in self._records.items()}

    def close_bag(self) -> None:
        """Write the MCAP summary/footer and metadata.yaml (idempotent)."""
        if not self._bag.closed:
            self._bag.close()
            total = sum(self.counts.values())
            text = f'bag {self._bag.path} closed: {total} messages on {len(self._records)} topics'
            if self.context.ok():
                self.get_logger().info(text)
            else:  # after SIGINT/SIGTERM the context is shut down: /rosout is gone
                print(f'[recorder] {text}', file=sys.stderr)

    def destroy_node(self) -> None:
        # The bag first: no callback runs once the executor has stopped, and destroying the
        # subscriptions is middleware teardown, which can be cut short (node_main's limit).
        self.close_bag()
        self.drop_subscriptions()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run mmr_bringup recorder``."""
    spin_node(RecorderNode, 'recorder', args, run=lambda node: spin(node, node.batch_period))


if __name__ == '__main__':
    main()
