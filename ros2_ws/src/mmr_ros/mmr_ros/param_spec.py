# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Declarative parameter specs: one YAML per node says every parameter it takes (pure, no rclpy).

The dialect is a subset of generate_parameter_library's (which is not installable from PyPI)::

    controller:                      # the spec's name (one node)
      control_period:
        type: double                 # bool | int | double | string | *_array of those
        default_value: 0.005         # omitted: required (the node refuses to start without it),
                                     # unless `required: false` (then it may stay unset: None)
        description: "control period: the law runs once per period"
        unit: s                      # shown in the description as [s]
        read_only: true              # false: may be changed with `ros2 param set` while running
        validation:
          gt<>: [0.0]

Validators (``validation`` keys, each with a list of arguments): ``gt<>``, ``gt_eq<>``,
``lt<>``, ``lt_eq<>`` (a number, or every element of an array), ``bounds<>`` ``[lo, hi]``,
``one_of<>`` ``[[allowed, ...]]``, ``fixed_size<>`` ``[n]``, ``size_multiple<>`` ``[n]``,
``not_empty<>`` ``[]``, ``finite<>`` ``[]``; a node may add named validators of its own (e.g.
the law names of the registry), looked up by name. Every failure is one sentence naming the
parameter.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

__all__ = ['ParamSpec', 'REQUIRED', 'check_value', 'load_spec', 'parse_spec']

TYPES = (
    'bool',
    'int',
    'double',
    'string',
    'bool_array',
    'int_array',
    'double_array',
    'string_array',
    'double_or_array',  # a number or a list of numbers (dynamically typed: per-axis gains)
)


class _Required:
    def __repr__(self) -> str:
        return 'REQUIRED'


#: The default of a parameter without one: it must be given.
REQUIRED: Any = _Required()

Validator = Callable[[Any, list], str | None]


@dataclass(frozen=True)
class ParamSpec:
    """One declared parameter."""

    name: str
    type: str
    default: Any = REQUIRED
    description: str = ''
    unit: str = ''
    read_only: bool = True
    validation: tuple[tuple[str, tuple], ...] = field(default_factory=tuple)
    #: False: without a default it may stay unset (its value is then None).
    required: bool = True

    def full_description(self) -> str:
        unit = f' [{self.unit}]' if self.unit else ''
        mode = '' if self.read_only else ' (may be set while running)'
        return f'{self.description}{unit}{mode}'


def _numbers(v: Any) -> list[float]:
    return [float(x) for x in (v if isinstance(v, list | tuple) else [v])]


def _cmp(op: Callable[[float, float], bool], word: str) -> Validator:
    def check(v: Any, args: list) -> str | None:
        bound = float(args[0])
        bad = [x for x in _numbers(v) if not op(x, bound)]
        return f'must be {word} {bound:g}' if bad else None

    return check


def _bounds(v: Any, args: list) -> str | None:
    lo, hi = float(args[0]), float(args[1])
    bad = [x for x in _numbers(v) if not lo <= x <= hi]
    return f'must be within [{lo:g}, {hi:g}]' if bad else None


def _one_of(v: Any, args: list) -> str | None:
    allowed = list(args[0])
    values = v if isinstance(v, list | tuple) else [v]
    bad = [x for x in values if x not in allowed]
    return f'must be one of {allowed}' if bad else None


def _fixed_size(v: Any, args: list) -> str | None:
    return None if len(v) == int(args[0]) else f'must have {int(args[0])} elements'


def _size_multiple(v: Any, args: list) -> str | None:
    n = int(args[0])
    return None if len(v) % n == 0 else f'must have a multiple of {n} elements'


def _not_empty(v: Any, args: list) -> str | None:
    return None if len(v) > 0 else 'must not be empty'


def _finite(v: Any, args: list) -> str | None:
    return None if all(math.isfinite(x) for x in _numbers(v)) else 'must be finite'


BUILTIN_VALIDATORS: dict[str, Validator] = {
    'gt<>': _cmp(lambda a, b: a > b, 'greater than'),
    'gt_eq<>': _cmp(lambda a, b: a >= b, 'at least'),
    'lt<>': _cmp(lambda a, b: a < b, 'less than'),
    'lt_eq<>': _cmp(lambda a, b: a <= b, 'at most'),
    'bounds<>': _bounds,
    'one_of<>': _one_of,
    'fixed_size<>': _fixed_size,
    'size_multiple<>': _size_multiple,
    'not_empty<>': _not_empty,
    'finite<>': _finite,
}

_KEYS = {'type', 'default_value', 'description', 'unit', 'read_only', 'validation', 'required'}


def _type_ok(kind: str, v: Any) -> bool:
    def scalar(k: str, x: Any) -> bool:
        if k == 'bool':
            return isinstance(x, bool)
        if k == 'int':
            return isinstance(x, int) and not isinstance(x, bool)
        if k == 'double':
            return isinstance(x, int | float) and not isinstance(x, bool)
        return isinstance(x, str)

    if kind == 'double_or_array':
        return scalar('double', v) or _type_ok('double_array', v)
    if kind.endswith('_array'):
        return isinstance(v, list | tuple) and all(scalar(kind[:-6], x) for x in v)
    return scalar(kind, v)


def parse_spec(data: Mapping[str, Any], name: str) -> dict[str, ParamSpec]:
    """The parameters of spec ``name`` in a parsed spec YAML; ValueError if malformed."""
    if name not in data or not isinstance(data[name], Mapping):
        raise ValueError(f'parameter spec: no section {name!r}')
    out = {}
    for pname, entry in data[name].items():
        where = f'parameter spec {name}.{pname}'
        if not isinstance(entry, Mapping) or 'type' not in entry:
            raise ValueError(f'{where}: expected a mapping with a type')
        unknown = sorted(set(entry) - _KEYS)
        if unknown:
            raise ValueError(f'{where}: unknown key(s) {unknown}')
        if entry['type'] not in TYPES:
            raise ValueError(f'{where}: type {entry["type"]!r} is not one of {TYPES}')
        default = entry.get('default_value', REQUIRED)
        if default is not REQUIRED and not _type_ok(entry['type'], default):
            raise ValueError(f'{where}: default {default!r} is not a {entry["type"]}')
        validation = tuple(
            (str(k), tuple(v or ())) for k, v in (entry.get('validation') or {}).items()
        )
        out[str(pname)] = ParamSpec(
            name=str(pname),
            type=entry['type'],
            default=default,
            description=str(entry.get('description', '')),
            unit=str(entry.get('unit', '')),
            read_only=bool(entry.get('read_only', True)),
            validation=validation,
            required=bool(entry.get('required', True)),
        )
    return out


def load_spec(path: str | Path, name: str) -> dict[str, ParamSpec]:
    """Read spec ``name`` from a YAML file (see the module docstring)."""
    with open(path, encoding='utf-8') as f:
        return parse_spec(yaml.safe_load(f), name)


def check_value(
    spec: ParamSpec, value: Any, validators: Mapping[str, Validator] | None = None
) -> str | None:
    """None if ``value`` is valid for ``spec``, else one sentence naming the parameter."""
    if value is REQUIRED:
        if not spec.required:
            return None
        return f'parameter {spec.name}: required ({spec.full_description()})'
    if spec.type in ('double', 'double_or_array') and type(value) is int:
        value = float(value)
    if not _type_ok(spec.type, value):
        return f'parameter {spec.name}: expected a {spec.type}, got {value!r}'
    table = {**BUILTIN_VALIDATORS, **(validators or {})}
    for vname, args in spec.validation:
        fn = table.get(vname)
        if fn is None:
            return f'parameter {spec.name}: unknown validator {vname!r} in the spec'
        why = fn(value, list(args))
        if why:
            return f'parameter {spec.name}: {value!r} {why}'
    return None
