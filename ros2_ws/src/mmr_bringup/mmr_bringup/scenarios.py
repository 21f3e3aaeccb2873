# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The scenario files shipped with mmr_bringup (``share/mmr_bringup/scenarios/*.yaml``), of
every kind.

A scenario's top-level ``kind`` says what it runs: ``transport`` (the default: an object carried
by the team, :class:`mmr_control.scenario.Scenario`) or ``formation`` (the Ch. 3 leader-follower
formation, :class:`mmr_control.formation_config.FormationScenario`). :func:`load_scenario` reads
either, validated by its kind's class.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from mmr_description import resource_directory

__all__ = [
    'KINDS',
    'AnyScenario',
    'load_scenario',
    'scenario_directory',
    'scenario_kind',
    'shipped_scenarios',
]

#: The scenario kinds (the ``kind`` key; absent: ``transport``).
KINDS = ('transport', 'formation')

AnyScenario = Any  # Scenario | FormationScenario (kept loose: both import heavy models)


def scenario_directory() -> Path:
    """The installed ``scenarios/`` directory, or the source tree's when not installed."""
    return resource_directory('mmr_bringup', 'scenarios', Path(__file__).resolve().parent.parent)


def shipped_scenarios() -> dict[str, Path]:
    """``{name: path}`` of every shipped scenario (the file stem is the scenario's name)."""
    return {p.stem: p for p in sorted(scenario_directory().glob('*.yaml'))}


def scenario_kind(path: str | Path) -> str:
    """The ``kind`` of a scenario file (``transport`` when it has none); a variant's
    (``variant_of``) is its base's unless it gives its own.

    Raises
    ------
    ValueError
        A kind that is not one of :data:`KINDS` (the message names the file); a missing file,
        one that is not YAML or a bad variant (:func:`mmr_control.scenario.read_scenario`'s
        ScenarioError, one line naming the file).
    """
    from mmr_control.scenario import read_scenario

    data = read_scenario(path)
    kind = data.get('kind', 'transport') if isinstance(data, dict) else 'transport'
    if kind not in KINDS:
        raise ValueError(f'{path}: kind {kind!r} is not one of {", ".join(KINDS)}')
    return kind


def load_scenario(path: str | Path, *, duration: float | None = None, **overrides: Any):
    """Read and validate a scenario file of either kind, with the ``mmr run`` overrides.

    Parameters
    ----------
    path : str or Path
    duration : float, optional
        Run length [s] (both kinds).
    **overrides
        Transport only (``law``, ``robots``, ``wrench_source``); a formation scenario refuses
        any that is not None.

    Raises
    ------
    mmr_control.scenario.ScenarioError, mmr_control.formation_config.FormationConfigError
        An invalid file (both are ValueErrors); also an override a formation does not take.
    """
    if scenario_kind(path) == 'transport':
        from mmr_control.scenario import Scenario

        return Scenario.load(path, duration=duration, **overrides)
    import dataclasses

    from mmr_control.formation_config import FormationConfigError, FormationScenario

    given = sorted(k for k, v in overrides.items() if v is not None)
    if given:
        raise FormationConfigError(
            f'{path}: a formation scenario takes no {", ".join(given)} (its followers and laws '
            f'are the scenario\'s)'
        )
    sc = FormationScenario.load(path)
    if duration is not None:
        if not (math.isfinite(duration) and duration > 0.0):
            raise FormationConfigError(
                f'{path}: duration: must be a finite number > 0 [s], got {duration}'
            )
        sc = dataclasses.replace(sc, duration=float(duration))
    return sc
