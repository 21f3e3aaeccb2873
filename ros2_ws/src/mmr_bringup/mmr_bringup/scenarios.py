# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The scenario files shipped with mmr_bringup (``share/mmr_bringup/scenarios/*.yaml``)."""

from __future__ import annotations

from pathlib import Path

from mmr_description import resource_directory

__all__ = ['scenario_directory', 'shipped_scenarios']


def scenario_directory() -> Path:
    """The installed ``scenarios/`` directory, or the source tree's when not installed."""
    return resource_directory('mmr_bringup', 'scenarios', Path(__file__).resolve().parent.parent)


def shipped_scenarios() -> dict[str, Path]:
    """``{name: path}`` of every shipped scenario (the file stem is the scenario's name)."""
    return {p.stem: p for p in sorted(scenario_directory().glob('*.yaml'))}
