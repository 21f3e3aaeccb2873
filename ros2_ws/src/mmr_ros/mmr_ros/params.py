# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Declare a node's parameters from its spec (:mod:`mmr_ros.param_spec`) and validate changes.

:func:`declare` declares every parameter of a spec with its type, description (unit included)
and read-only flag, so ``ros2 param list/get/describe/dump`` show what the node runs with, and
returns the validated values; a bad or missing value raises ``ValueError`` with one sentence
naming the parameter (``mmr_ros.node_main.spin_node`` prints it and exits 1).
:func:`on_change` validates ``ros2 param set`` of the writable ones and hands them to the node.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter

from mmr_ros.param_spec import REQUIRED, ParamSpec, Validator, check_value

__all__ = ['declare', 'on_change']

_ROS_TYPES = {
    'bool': (ParameterType.PARAMETER_BOOL, Parameter.Type.BOOL),
    'int': (ParameterType.PARAMETER_INTEGER, Parameter.Type.INTEGER),
    'double': (ParameterType.PARAMETER_DOUBLE, Parameter.Type.DOUBLE),
    'string': (ParameterType.PARAMETER_STRING, Parameter.Type.STRING),
    'bool_array': (ParameterType.PARAMETER_BOOL_ARRAY, Parameter.Type.BOOL_ARRAY),
    'int_array': (ParameterType.PARAMETER_INTEGER_ARRAY, Parameter.Type.INTEGER_ARRAY),
    'double_array': (ParameterType.PARAMETER_DOUBLE_ARRAY, Parameter.Type.DOUBLE_ARRAY),
    'string_array': (ParameterType.PARAMETER_STRING_ARRAY, Parameter.Type.STRING_ARRAY),
    # typed by the value given (a number or a list of numbers)
    'double_or_array': (ParameterType.PARAMETER_NOT_SET, None),
}


def _as_declared(spec: ParamSpec, value: Any) -> Any:
    if value is None or value is REQUIRED:
        return value
    if spec.type == 'double' or (spec.type == 'double_or_array' and type(value) is int):
        return float(value)
    if spec.type == 'double_or_array' and isinstance(value, list):
        return [float(v) for v in value]
    return value


def _plain(value: Any) -> Any:
    """rclpy gives arrays as array.array or numpy: lists of Python scalars instead."""
    if isinstance(value, str | bool | int | float) or value is None:
        return value
    return [v.item() if hasattr(v, 'item') else v for v in value]


def declare(
    node: Node,
    specs: Mapping[str, ParamSpec],
    validators: Mapping[str, Validator] | None = None,
) -> dict[str, Any]:
    """Declare ``specs`` on ``node``; return ``{name: value}``, every value validated."""
    values = {}
    for spec in specs.values():
        ros_type, py_type = _ROS_TYPES[spec.type]
        desc = ParameterDescriptor(
            description=spec.full_description(),
            type=ros_type,
            read_only=spec.read_only,
            dynamic_typing=py_type is None,
        )
        default = spec.default
        if py_type is None:
            node.declare_parameter(spec.name, None if default is REQUIRED else default, desc)
        elif default is REQUIRED or default == []:
            # typed but unset (an empty list would be declared as a byte array)
            node.declare_parameter(spec.name, py_type, desc)
        else:
            if spec.type == 'double' and isinstance(default, int):
                default = float(default)
            if spec.type == 'double_array':
                default = [float(v) for v in default]
            try:
                node.declare_parameter(spec.name, default, desc)
            except Exception as e:  # a value of the wrong type given on the command line
                raise ValueError(f'parameter {spec.name}: {e}') from None
        try:
            param = node.get_parameter(spec.name)
        except ParameterUninitializedException:
            param = None
        if param is None or param.type_ == Parameter.Type.NOT_SET or param.value is None:
            value = [] if default == [] else REQUIRED
        else:
            value = _plain(param.value)
        why = check_value(spec, value, validators)
        if why:
            raise ValueError(why)
        values[spec.name] = None if value is REQUIRED else _as_declared(spec, value)
    return values


def on_change(
    node: Node,
    specs: Mapping[str, ParamSpec],
    apply: Callable[[dict[str, Any]], str | None],
    validators: Mapping[str, Validator] | None = None,
) -> None:
    """Validate every ``ros2 param set`` against ``specs``, then ``apply`` the accepted ones.

    ``apply`` gets ``{name: value}`` of the changed parameters of the spec (read-only ones never
    reach it: rclpy refuses them first) and returns None, or a reason to refuse the change.
    Parameters outside the spec (``use_sim_time``) pass through untouched.
    """

    def callback(params: list[Parameter]) -> SetParametersResult:
        changes = {}
        for p in params:
            spec = specs.get(p.name)
            if spec is None:
                continue
            value = _plain(p.value)
            why = check_value(spec, value, validators)
            if why:
                node.get_logger().warning(f'refused: {why}')
                return SetParametersResult(successful=False, reason=why)
            changes[p.name] = _as_declared(spec, value)
        if changes:
            why = apply(changes)
            if why:
                node.get_logger().warning(f'refused: {why}')
                return SetParametersResult(successful=False, reason=why)
            node.get_logger().info(f'parameters changed: {changes}')
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)
