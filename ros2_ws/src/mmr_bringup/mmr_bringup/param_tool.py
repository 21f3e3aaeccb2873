# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""``mmr param``: read and set a running node's parameters without ros2cli.

    mmr param dump NODE [--domain-id N]            # like `ros2 param dump NODE`
    mmr param set NODE NAME VALUE [--domain-id N]  # like `ros2 param set NODE NAME VALUE`

``NODE`` is the node's full name (``/mmr1/controller``, ``/coordinator``, ``/sim``); ``VALUE`` is
YAML (``30.0``, ``"[2.0, 0.0, 0.0]"``, ``true``). The node's own parameter services answer, so
this is exactly what ``ros2 param`` does on a full ROS 2 install. ``mmr run`` prints the run's
``ROS_DOMAIN_ID``; discovery stays on this host (``ROS_AUTOMATIC_DISCOVERY_RANGE``, as set).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Any

import yaml

__all__ = ['DOMAIN_IDS', 'add_arguments', 'domain_id_arg', 'run_param']

#: Wall seconds to wait for the node's parameter services [s].
_TIMEOUT = 10.0


#: The ROS_DOMAIN_ID values Fast DDS can open on Linux (its ports overflow above 232; the
#: ROS 2 docs advise 0..101 so as to stay clear of the ephemeral ports).
DOMAIN_IDS = range(0, 233)


def domain_id_arg(text: str) -> int:
    """``--domain-id`` of ``mmr run`` and ``mmr param``: a whole number in :data:`DOMAIN_IDS`
    (``-1`` used to run in domain 0)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a whole number') from None
    if value not in DOMAIN_IDS:
        raise argparse.ArgumentTypeError(
            f'{value} is outside 0..232 (ROS 2 on Linux: 0..101 advised)'
        )
    return value


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest='action', required=True)
    d = sub.add_parser('dump', help="print every parameter of a node as params.yaml does")
    d.add_argument('node', help='full node name, e.g. /mmr1/controller')
    s = sub.add_parser('set', help='set one parameter of a running node')
    s.add_argument('node', help='full node name, e.g. /mmr1/controller')
    s.add_argument('name', help='parameter name, e.g. gains.K_B')
    s.add_argument('value', help='the value, as YAML (30.0, "[1.0, 0.0, 0.0]", true)')
    for q in (d, s):
        q.add_argument(
            '--domain-id', type=domain_id_arg, help='ROS_DOMAIN_ID of the run (mmr run prints it)'
        )


def _value(v) -> Any:
    from rcl_interfaces.msg import ParameterType as T

    return {
        T.PARAMETER_BOOL: lambda: v.bool_value,
        T.PARAMETER_INTEGER: lambda: v.integer_value,
        T.PARAMETER_DOUBLE: lambda: v.double_value,
        T.PARAMETER_STRING: lambda: v.string_value,
        T.PARAMETER_BOOL_ARRAY: lambda: list(v.bool_array_value),
        T.PARAMETER_INTEGER_ARRAY: lambda: list(v.integer_array_value),
        T.PARAMETER_DOUBLE_ARRAY: lambda: list(v.double_array_value),
        T.PARAMETER_STRING_ARRAY: lambda: list(v.string_array_value),
    }.get(v.type, lambda: None)()


def run_param(args: argparse.Namespace) -> int:
    """Returns the exit code: 0 done, 1 refused by the node, 2 no such node or bad input."""
    import rclpy
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    if args.domain_id is not None:
        os.environ['ROS_DOMAIN_ID'] = str(args.domain_id)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    node_name = '/' + args.node.strip('/')
    rclpy.init(args=None)
    node = Node(f'mmr_param_{os.getpid()}')
    try:
        from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters

        def call(srv, service: str, request):
            client = node.create_client(srv, f'{node_name}/{service}')
            if not client.wait_for_service(timeout_sec=_TIMEOUT):
                raise LookupError(f'no node {node_name} answers (ROS_DOMAIN_ID='
                                  f'{os.environ.get("ROS_DOMAIN_ID", "0")})')  # fmt: skip
            future = client.call_async(request)
            end = time.monotonic() + _TIMEOUT
            while not future.done() and time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.05)
            if not future.done():
                raise LookupError(f'{node_name}/{service}: no answer within {_TIMEOUT:g} s')
            return future.result()

        if args.action == 'dump':
            names = list(
                call(ListParameters, 'list_parameters', ListParameters.Request()).result.names
            )
            got = call(GetParameters, 'get_parameters', GetParameters.Request(names=names))
            values = {n: _value(v) for n, v in zip(names, got.values, strict=True)}
            print(yaml.safe_dump({node_name: {'ros__parameters': values}}, sort_keys=True,
                                 default_flow_style=None), end='')  # fmt: skip
            return 0
        try:
            value = yaml.safe_load(args.value)
        except yaml.YAMLError as exc:
            print(f'mmr param: VALUE is not YAML: {exc}', file=sys.stderr)
            return 2
        request = SetParameters.Request(
            parameters=[Parameter(args.name, value=value).to_parameter_msg()]
        )
        result = call(SetParameters, 'set_parameters', request).results[0]
        if not result.successful:
            print(f'mmr param: {node_name} refused {args.name}: {result.reason}', file=sys.stderr)
            return 1
        print(f'{node_name}: {args.name} = {value!r}')
        return 0
    except LookupError as exc:
        print(f'mmr param: {exc}', file=sys.stderr)
        return 2
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
