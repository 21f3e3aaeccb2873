# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The joint actuators of a parameter set: geared DC motors with rotor inertia and friction.

One model with two users: the PyBullet sim (``mmr_sim.world``, which adds the reflected rotor
inertia and the friction to the simulated joints) and, later, the lab twin behind the wire
protocols. The law-side form of the same physics, thesis (2.37)/(4.13)
``τ_a = J_m q̈ + k_c sign(q̇) + k_v q̇ + c`` with adapted ``θ̂_a``, is
:mod:`mmr_control.actuator`; this module is the *plant*: numbers the controllers do not know.

A set's YAML may carry an ``actuators:`` section with one entry per joint group (``arm``,
``wheel``); a set without one has ideal actuators (``thesis_sim``: the thesis simulation
states none). The stall torque and the no-load speed are the group's URDF ``effort`` and
``velocity`` (one fact, one place: ``arm.effort``/``arm.velocity``, ``wheel.effort``/
``wheel.velocity``). Numbers and sources: docs/models.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

#: Keys of one group of the ``actuators:`` section.
_KEYS = ('model', 'gear_ratio', 'rotor_inertia', 'coulomb', 'viscous')
#: Joint groups and the joints they drive (the names of mmr_description.ACTUATED_JOINTS).
GROUPS = {
    'wheel': ('wheel_right_joint', 'wheel_left_joint'),
    'arm': ('joint_1', 'joint_2', 'joint_3', 'joint_4'),
}


@dataclass(frozen=True)
class Actuator:
    """One geared DC motor driving a joint, every quantity on the joint (output) side unless
    named otherwise.

    Attributes
    ----------
    model : str
        The part, e.g. ``'MX-64T'`` (error messages, docs).
    gear_ratio : float
        ``N`` [-], motor turns per joint turn (> 0).
    rotor_inertia : float
        ``J_r`` [kg·m²], the rotor's inertia on the *motor* side (>= 0).
    coulomb : float
        ``k_c`` [N·m], Coulomb friction at the joint (>= 0).
    viscous : float
        ``k_v`` [N·m·s/rad], viscous friction at the joint (>= 0).
    stall_torque : float
        ``τ_s`` [N·m] at the supply voltage (> 0).
    no_load_speed : float
        ``ω_0`` [rad/s] at the supply voltage (> 0).
    """

    model: str
    gear_ratio: float
    rotor_inertia: float
    coulomb: float
    viscous: float
    stall_torque: float
    no_load_speed: float

    def __post_init__(self) -> None:
        for f in ('gear_ratio', 'stall_torque', 'no_load_speed'):
            v = getattr(self, f)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f'actuator {self.model!r}: {f} must be finite and > 0, got {v}')
        for f in ('rotor_inertia', 'coulomb', 'viscous'):
            v = getattr(self, f)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f'actuator {self.model!r}: {f} must be finite and >= 0, got {v}')

    @property
    def reflected_inertia(self) -> float:
        """``J_m = N² J_r`` [kg·m²]: the rotor seen at the joint, the ``J_m`` of (4.13).

        The rotor turns N times faster than the joint, so its kinetic energy
        ``½ J_r (N q̇)²`` is that of an inertia ``N² J_r`` turning with the joint. Only this
        diagonal term is modelled; the rotor's coupling to the parent link's own rotation
        (``N J_r`` and ``J_r`` terms, Featherstone 2008 §9.6) is ``N`` and ``N²`` times smaller.
        """
        return self.gear_ratio**2 * self.rotor_inertia

    def torque_band(self, qd: float) -> tuple[float, float]:
        """``(τ_min, τ_max)`` [N·m] the motor can give at joint rate ``qd`` [rad/s].

        The DC motor's line at the supply voltage, ``τ = τ_s (1 − q̇/ω_0)`` forwards and
        ``τ = −τ_s (1 + q̇/ω_0)`` backwards, within the stall torque ``±τ_s`` (the current limit):
        at rest the full ``±τ_s``; at the no-load speed nothing more forwards; beyond it the
        back-EMF brakes.
        """
        s, w = self.stall_torque, self.no_load_speed
        hi = min(s, s * (1.0 - qd / w))
        lo = max(-s, -s * (1.0 + qd / w))
        return lo, hi

    def drive(self, u: float, qd: float) -> float:
        """The torque [N·m] at joint rate ``qd`` [rad/s] with ``u`` [-] of the supply voltage at
        the motor's terminals (a PWM H-bridge's duty cycle times the supply over the nominal
        supply): ``τ = τ_s (u − q̇/ω_0)`` within ``±τ_s`` (the current limit). ``u = ±1`` gives
        the edges of :meth:`torque_band`; the back-EMF term is the same at any duty."""
        s = self.stall_torque
        return min(max(s * (u - qd / self.no_load_speed), -s), s)

    def clamp(self, tau: float, qd: float) -> float:
        """``tau`` [N·m] limited to :meth:`torque_band` at ``qd``."""
        lo, hi = self.torque_band(qd)
        return min(max(tau, lo), hi)

    def friction(self, qd: float) -> float:
        """Friction torque ``k_c sign(q̇) + k_v q̇`` [N·m] at joint rate ``qd`` (opposes motion
        when subtracted from the motor torque; Coulomb's stiction at rest is the sim's)."""
        return self.coulomb * math.copysign(1.0, qd) * (qd != 0.0) + self.viscous * qd


def _number(v: object, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ValueError(f'{where}: expected a number, got {v!r}')
    return float(v)


def from_parameters(p: Mapping) -> dict[str, Actuator]:
    """The actuator of every actuated joint from a raw parameter set
    (:func:`mmr_description.parameters`); empty for a set without an ``actuators:`` section.

    Raises
    ------
    ValueError
        Naming the key path (``actuators.arm.gear_ratio``) of a missing, unknown or bad value.
    """
    section = p.get('actuators')
    if section is None:
        return {}
    if not isinstance(section, Mapping):
        raise ValueError('actuators: expected a mapping of joint groups (arm, wheel)')
    unknown = sorted(set(section) - set(GROUPS))
    if unknown:
        raise ValueError(f'actuators: unknown groups {unknown}; known: {sorted(GROUPS)}')
    out: dict[str, Actuator] = {}
    for group, joints in GROUPS.items():
        g = section.get(group)
        if g is None:
            raise ValueError(f'actuators.{group}: missing (give both groups or none)')
        if not isinstance(g, Mapping):
            raise ValueError(f'actuators.{group}: expected a mapping')
        bad = sorted(set(g) - set(_KEYS))
        if bad:
            raise ValueError(f'actuators.{group}: unknown keys {bad}; known: {list(_KEYS)}')
        missing = [k for k in _KEYS if k not in g]
        if missing:
            raise ValueError(f'actuators.{group}: missing keys {missing}')
        limits = p[group]
        effort, velocity = limits['effort'], limits['velocity']
        for k, j in enumerate(joints):
            stall = effort[k] if isinstance(effort, list) else effort
            speed = velocity[k] if isinstance(velocity, list) else velocity
            try:
                out[j] = Actuator(
                    model=str(g['model']),
                    gear_ratio=_number(g['gear_ratio'], f'actuators.{group}.gear_ratio'),
                    rotor_inertia=_number(g['rotor_inertia'], f'actuators.{group}.rotor_inertia'),
                    coulomb=_number(g['coulomb'], f'actuators.{group}.coulomb'),
                    viscous=_number(g['viscous'], f'actuators.{group}.viscous'),
                    stall_torque=_number(stall, f'{group}.effort'),
                    no_load_speed=_number(speed, f'{group}.velocity'),
                )
            except ValueError as e:
                raise ValueError(f'actuators.{group} ({j}): {e}') from None
    return out


def actuators(params: str) -> dict[str, Actuator]:
    """The actuators of parameter set ``params`` by joint name (empty: ideal actuators)."""
    from mmr_description import parameters

    return from_parameters(parameters(params))
