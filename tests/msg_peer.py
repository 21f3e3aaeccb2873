# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""One side of a cross-process message exchange, used by tests/test_msgs.py.

    python msg_peer.py pub TYPE TOPIC SEED   publishes a message filled from SEED until killed
    python msg_peer.py sub TYPE TOPIC        prints the first message received as JSON and exits

TYPE is 'mmr_msgs/JointEffortCommand' style. Fill and dump are generic (field introspection), so
every field of every type, nested ones included, is exercised.
"""

import importlib
import json
import random
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSProfile, ReliabilityPolicy

_INT_RANGES = {
    'int8': (-128, 127),
    'uint8': (0, 255),
    'int16': (-(2**15), 2**15 - 1),
    'uint16': (0, 2**16 - 1),
    'int32': (-(2**31), 2**31 - 1),
    'uint32': (0, 2**32 - 1),
    'int64': (-(2**63), 2**63 - 1),
    'uint64': (0, 2**64 - 1),
    'octet': (0, 255),
    'byte': (0, 255),
    'char': (0, 255),
}


def msg_class(type_name: str):
    pkg, name = type_name.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


def _value(ftype: str, rng: random.Random):
    if ftype in ('double', 'float'):
        # float32 fields keep only float32 precision: draw values that are exact in it.
        return rng.randint(-(2**20), 2**20) / 1024.0
    if ftype in _INT_RANGES:
        lo, hi = _INT_RANGES[ftype]
        return rng.randint(lo, hi)
    if ftype == 'boolean':
        return rng.random() < 0.5
    if ftype.startswith('string'):
        return ''.join(rng.choice('abcdefghijklmnopqrstuvwxyz_/0123456789') for _ in range(7))
    return fill(msg_class(ftype)(), rng)


def _field_value(ftype: str, rng: random.Random):
    if ftype.startswith('sequence<'):
        inner = ftype[len('sequence<') : -1].split(',')[0]
        return [_value(inner, rng) for _ in range(rng.randint(1, 5))]
    if ftype.endswith(']'):
        inner, n = ftype[:-1].split('[')
        return [_value(inner, rng) for _ in range(int(n))]
    return _value(ftype, rng)


def fill(msg, rng: random.Random):
    """Set every field of ``msg`` (recursively) to a value drawn from ``rng``."""
    for field, ftype in msg.get_fields_and_field_types().items():
        setattr(msg, field, _field_value(ftype, rng))
    return msg


def dump(msg):
    """Message → plain JSON-able structure (lists for arrays)."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {f: dump(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, str | bool | int | float) or msg is None:
        return msg
    return [dump(x) for x in msg]


def main() -> int:
    role, type_name, topic = sys.argv[1:4]
    cls = msg_class(type_name)
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    rclpy.init()
    node = rclpy.create_node(f'msg_peer_{role}')
    try:
        if role == 'pub':
            msg = fill(cls(), random.Random(int(sys.argv[4])))
            pub = node.create_publisher(cls, topic, qos)
            while True:
                pub.publish(msg)
                rclpy.spin_once(node, timeout_sec=0.05)
        got = []
        node.create_subscription(cls, topic, got.append, qos)
        deadline = time.monotonic() + 20.0
        while not got and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        if not got:
            print('no message received', file=sys.stderr)
            return 1
        print(json.dumps(dump(got[0])))
        return 0
    except (KeyboardInterrupt, ExternalShutdownException):
        # The test's SIGINT: rclpy's handler raises one or the other, depending on whether it
        # lands inside spin_once's wait (ExternalShutdownException, seen on a loaded machine).
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
