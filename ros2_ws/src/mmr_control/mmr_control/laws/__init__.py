# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The registry of control laws: each law's robot-level class and object-level policy.

A law is two pure cores, split as the graph splits (docs/laws.md), whose contract is
:mod:`mmr_control.laws.base`:

* the **robot level** (:class:`~mmr_control.laws.base.RobotLaw`), run by every ``controller``
  node: ``step(state, ref, dt) -> τ`` (6,) with the attributes ``signals``/``signal_names``
  (its own error signals, published on ``controller_state``), ``pose_error``,
  ``theta_hat()``/``theta_names()``, and ``set_gains(changes)``;
* the **object level** (:class:`~mmr_control.laws.base.ObjectPolicy`), run by the
  ``coordinator``: ``step(desired, p, R, V_o, F_c, dt) -> ContactReferences``, the attributes
  ``grasp``, ``F_int_d``, and ``set_gains(changes)``, ``set_internal_force_desired(F_int_d)``.

One module per law (``vdc``, ``computed_torque``, ``sliding_mode`` for the three Ch. 7 laws,
``vdc_lyapunov``, ``backstepping``). Its gain sets are the ``<law>:`` section of
``config/gains.yaml``. :data:`REGISTRY` is the one list of laws (``mmr_control.scenario.LAWS``
is its keys); the nodes look laws up here and nowhere else. No rclpy.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from mmr_control.laws import backstepping, computed_torque, sliding_mode, vdc, vdc_lyapunov
from mmr_control.laws.backstepping import BacksteppingObjectPolicy, BacksteppingRobotController
from mmr_control.laws.base import ObjectPolicy, RobotLaw
from mmr_control.laws.computed_torque import ComputedTorqueController, ComputedTorqueObjectPolicy
from mmr_control.laws.sliding_mode import (
    VARIANTS,
    SlidingModeObjectPolicy,
    SlidingModeRobotController,
)
from mmr_control.laws.vdc import VDCObjectPolicy, VDCRobotController
from mmr_control.laws.vdc_lyapunov import VDCLyapunovObjectPolicy, VDCLyapunovRobotController
from mmr_control.model import MMRModel
from mmr_control.rigid_body import RigidBodyParams

__all__ = ['Law', 'REGISTRY', 'get_law', 'make_robot_controller', 'make_object_policy']

RobotFactory = Callable[[MMRModel, Mapping[str, float]], object]
ObjectFactory = Callable[
    [Sequence[pin.SE3], RigidBodyParams, Mapping[str, float], np.ndarray], object
]


@dataclass(frozen=True)
class Law:
    """One control law.

    Attributes
    ----------
    name : str
        As in scenarios and ``--law``.
    thesis : str
        Where the equations are.
    robot : callable
        ``robot(model, gains)`` -> the robot-level controller.
    object_policy : callable
        ``object_policy(placements, object_params, gains, F_int_d)`` -> the object level.
    force_gain : str or None
        The gain that closes the law's internal-force loop (zeroed, with F_int^d, when a
        scenario turns internal-force control off); None: the law has no such loop.
    tunable : tuple of str
        The gains ``set_gains`` may change while running (docs/laws.md, "Gains while
        running"): every gain of the law but its initial values and structural choices.
    """

    name: str
    thesis: str
    robot: RobotFactory
    object_policy: ObjectFactory
    force_gain: str | None = None
    tunable: tuple[str, ...] = ()


def _tunable(module) -> tuple[str, ...]:
    """The gains of a law module, both levels, in order, without its fixed ones."""
    fixed = getattr(module, 'FIXED', frozenset())
    names = dict.fromkeys((*module.ROBOT_GAINS, *module.OBJECT_GAINS))
    return tuple(n for n in names if n not in fixed)


def _smc_object(feedforward: bool) -> ObjectFactory:
    def make(placements, params, gains, F_int_d):
        return SlidingModeObjectPolicy(placements, params, gains, F_int_d, feedforward)

    return make


def _smc_robot(variant: str) -> RobotFactory:
    def make(model, gains):
        return SlidingModeRobotController(model, gains, variant)

    return make


REGISTRY: dict[str, Law] = {
    'vdc': Law(
        'vdc',
        'Ch. 4.4 (4.15)-(4.24)',
        VDCRobotController,
        VDCObjectPolicy,
        'K_f',
        _tunable(vdc),
    ),
    'computed_torque': Law(
        'computed_torque',
        'Ch. 4.6/6.4 baseline',
        ComputedTorqueController,
        ComputedTorqueObjectPolicy,
        None,
        _tunable(computed_torque),
    ),
    **{
        name: Law(
            name,
            'Ch. 7.3 ' + ('(7.24)' if variant == 'conventional' else '(7.30), (7.36)'),
            _smc_robot(variant),
            _smc_object(feedforward=variant == 'conventional'),
            'K_lambda',  # (7.21)
            _tunable(sliding_mode),
        )
        for name, variant in VARIANTS.items()
    },
    'vdc_lyapunov': Law(
        'vdc_lyapunov',
        'Ch. 5.4 (5.11)-(5.33)',
        VDCLyapunovRobotController,
        VDCLyapunovObjectPolicy,
        'K_p',  # (5.29)
        _tunable(vdc_lyapunov),
    ),
    'backstepping': Law(
        'backstepping',
        'Ch. 6.3 (6.15)-(6.30)',
        BacksteppingRobotController,
        BacksteppingObjectPolicy,
        'K_f',  # (6.15)
        _tunable(backstepping),
    ),
}


def get_law(name: str) -> Law:
    """The registry entry of a law; ValueError naming the known laws otherwise."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(
            f'unknown control law {name!r}: known laws are {", ".join(REGISTRY)}'
        ) from None


def make_robot_controller(law: str, model: MMRModel, gains: Mapping[str, float]) -> RobotLaw:
    """The robot-level controller of ``law`` with its gains."""
    return get_law(law).robot(model, gains)


def make_object_policy(
    law: str,
    placements: Sequence[pin.SE3],
    object_params: RigidBodyParams,
    gains: Mapping[str, float],
    internal_force_desired: np.ndarray,
    internal_force_control: bool = True,
) -> ObjectPolicy:
    """The object-level policy of ``law`` (the coordinator's core).

    ``internal_force_control=False`` (a scenario's ``internal_force: {enabled: false}``, the
    first test of Ch. 5.5, Fig. 5.13a): position control only. The policy gets F_int^d = 0 and
    the law's :attr:`Law.force_gain` = 0, so it neither feeds forward nor feeds back the
    internal force; the caller still publishes F_int^d as the reference it is measured against.
    The switch holds while running: the force gain is then not tunable (``set_gains`` raises)
    and ``set_internal_force_desired`` raises.
    """
    entry = get_law(law)
    if not internal_force_control:
        internal_force_desired = np.zeros_like(np.asarray(internal_force_desired, float))
        if entry.force_gain is not None:
            gains = {**gains, entry.force_gain: 0.0}
    policy = entry.object_policy(placements, object_params, gains, internal_force_desired)
    if not internal_force_control:
        policy.internal_force_control = False
        if entry.force_gain is not None:
            policy.fixed_gains = policy.fixed_gains | {entry.force_gain}
    return policy
