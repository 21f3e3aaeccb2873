# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The parameter specs of the control nodes, and the validators they share (pure, no rclpy).

Each node's static parameters are in ``<node>_params.yaml`` beside this file
(:mod:`mmr_ros.param_spec` dialect); the law's gains are added here as ``gains.<name>`` from the
law's gain list (``config/gains.yaml``: required and optional), writable while running when the
law says they are safe to change (:attr:`mmr_control.laws.Law.tunable`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mmr_description import PARAMETER_SETS
from mmr_ros.param_spec import REQUIRED, ParamSpec, Validator, load_spec

__all__ = ['GAIN_PREFIX', 'VALIDATORS', 'gain_specs', 'gains_of', 'node_spec']

GAIN_PREFIX = 'gains.'


def _law(value: Any, args: list) -> str | None:
    from mmr_control.laws import REGISTRY

    return None if value in REGISTRY else f'is not a control law ({", ".join(REGISTRY)})'


def _parameter_set(value: Any, args: list) -> str | None:
    if value in PARAMETER_SETS:
        return None
    return f'is not a parameter set ({", ".join(PARAMETER_SETS)})'


#: Validators of the control nodes' specs beyond the built-in ones.
VALIDATORS: dict[str, Validator] = {'law<>': _law, 'parameter_set<>': _parameter_set}


def node_spec(node: str) -> dict[str, ParamSpec]:
    """The static parameters of ``node``: controller, coordinator, leader or follower."""
    return load_spec(Path(__file__).with_name(f'{node}_params.yaml'), node)


def gain_specs(law: str) -> dict[str, ParamSpec]:
    """``gains.<name>`` of every gain of ``law``: required ones without a default."""
    from mmr_control.laws import get_law
    from mmr_control.scenario import load_gain_sets

    entry = get_law(law)
    sets = load_gain_sets()[law]
    tunable = set(getattr(entry, 'tunable', ()))
    out = {}
    for names, required in ((sets['_required'], True), (sets.get('_optional') or [], False)):
        for g in names:
            name = GAIN_PREFIX + g
            out[name] = ParamSpec(
                name=name,
                type='double_or_array',
                default=REQUIRED,
                description=f'gain {g} of law {law} (docs/laws.md, config/gains.yaml)',
                read_only=g not in tunable,
                validation=(('finite<>', ()),),
                required=required,
            )
    return out


def gains_of(values: Mapping[str, Any]) -> dict[str, Any]:
    """The gains among declared values: ``{name: value}`` without the prefix, unset ones out."""
    return {
        k[len(GAIN_PREFIX) :]: v
        for k, v in values.items()
        if k.startswith(GAIN_PREFIX) and v is not None
    }
