# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The contract of a control law: its state and reference types, the two protocols, the helpers.

A law is two pure cores (docs/laws.md):

* a **robot law** (:class:`RobotLaw`), run by every ``controller`` node: one robot's joint
  torques from its :class:`RobotState` and the coordinator's :class:`RobotReference`;
* an **object policy** (:class:`ObjectPolicy`), run by the ``coordinator``: the references of
  all robots from the desired and measured object motion and the measured contact wrenches.

Both change their gains while running through ``set_gains`` (:class:`TunableGains`): the
values are checked (finite; the gains a gain set must give, ``_required`` of
``config/gains.yaml``, positive, as a scenario checks them), and the law behaves from its next
``step`` on as one built with the new gains whose adapted estimates and filters are the
current ones.

The helpers every robot law shares are public here: the grasp kinematics J, J̇ (4.9)/(4.18)
(:func:`grasp_kinematics`), the grasp pose errors (:func:`grasp_pose_error`,
:func:`grasp_frame_error`), the platform rotation (:func:`platform_rotation`), and the
bookkeeping of the VDC parameter estimates θ̂_B, θ̂_a (4.21)/(4.23) (:class:`VDCEstimates`).

Layouts: joint vectors in :data:`mmr_description.ACTUATED_JOINTS` order (wheels first);
η = joint rates (the 'wheels' layout of :class:`~mmr_control.model.MMRModel`); twists and
wrenches at the grasp in the grasp frame, [linear; angular]. No rclpy.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
import pinocchio as pin

from mmr_control.actuator import THETA_A_NAMES
from mmr_control.grasp import Grasp
from mmr_control.model import MMRModel
from mmr_control.object_control import ContactReferences, ObjectControlGains, ObjectController
from mmr_control.rigid_body import GRAVITY, THETA_NAMES, RigidBodyParams
from mmr_control.trajectory import TrajectorySample
from mmr_control.vdc import MMRVDC
from mmr_control.vdc_fast import FastMMRVDC
from mmr_description import ACTUATED_JOINTS, LINKS

__all__ = [
    'RobotState',
    'RobotReference',
    'RobotLaw',
    'ObjectPolicy',
    'TunableGains',
    'GraspLaw',
    'VDCEstimates',
    'JDOT_EPS',
    'check_gain_changes',
    'grasp_kinematics',
    'grasp_pose_error',
    'grasp_frame_error',
    'platform_rotation',
    'diag6',
]

#: Directional step for J̇ (J(q ⊕ ε v) − J(q)) / ε [s]: exact to O(ε) without noise.
JDOT_EPS = 1e-6


@dataclass
class RobotState:
    """One robot's measured state (from /joint_states and /odom)."""

    base: np.ndarray  # (3,) platform x [m], y [m], φ [rad] in the world
    q: np.ndarray  # (6,) joint angles [rad], ACTUATED_JOINTS order
    qd: np.ndarray  # (6,) joint rates [rad/s]


@dataclass
class RobotReference:
    """The coordinator's reference for one robot, in its grasp frame {T_ic}.

    The array form of one robot's ``mmr_msgs/ContactReference`` (one row of
    :class:`~mmr_control.object_control.ContactReferences`).
    """

    twist_required: np.ndarray  # (6,) V_ic^r [m/s, rad/s]
    twist_required_dot: np.ndarray  # (6,) [m/s², rad/s²]
    wrench_required: np.ndarray  # (6,) ^TicF^r [N, N·m], exerted on the object
    twist_desired: np.ndarray  # (6,) V_ic^d [m/s, rad/s]
    twist_desired_dot: np.ndarray  # (6,) [m/s², rad/s²]
    pose_desired: pin.SE3  # world placement of the desired grasp frame


@runtime_checkable
class RobotLaw(Protocol):
    """The robot level of a law (what the ``controller`` node calls)."""

    law: str
    signals: np.ndarray  # the law's own error signals, published on controller_state
    signal_names: tuple[str, ...]
    pose_error: np.ndarray  # (6,) world-frame [position [m]; orientation [rad]] of the grasp

    def step(self, state: RobotState, ref: RobotReference, dt: float) -> np.ndarray:
        """Torques τ (6,) [N·m] for one control period of ``dt`` [s]."""
        ...

    def theta_hat(self) -> np.ndarray:
        """The adapted estimates, flat (as :meth:`theta_names`)."""
        ...

    def theta_names(self) -> list[str]: ...

    def set_gains(self, changes: Mapping[str, float]) -> None:
        """New gain values from the next ``step`` on (the adapted estimates kept)."""
        ...


@runtime_checkable
class ObjectPolicy(Protocol):
    """The object level of a law (what the ``coordinator`` node calls)."""

    grasp: Grasp
    N: int
    F_int_d: np.ndarray  # (6(N-1),) the desired internal force of (4.8)

    def step(
        self,
        desired: TrajectorySample,
        p: np.ndarray,
        R: np.ndarray,
        V_o: np.ndarray,
        contact_wrenches: np.ndarray | None,
        dt: float,
    ) -> ContactReferences: ...

    def set_gains(self, changes: Mapping[str, float]) -> None: ...

    def set_internal_force_desired(self, F_int_d: np.ndarray) -> None: ...


def check_gain_changes(
    changes: Mapping[str, Any],
    own: Iterable[str],
    other: Iterable[str] = (),
    positive: Iterable[str] = (),
    fixed: Iterable[str] = (),
    where: str = 'law',
) -> dict[str, Any]:
    """The changes of ``own`` gains, checked; the ``other`` level's gains are checked, then left.

    Every value must be finite (a number, or numbers for gains given per axis); the gains in
    ``positive`` (a gain set's ``_required``) must be > 0, as a scenario requires; a gain in
    ``fixed`` cannot change while running.

    Raises
    ------
    ValueError
        Naming the unknown gains, the gains not tunable, or the bad value.
    """
    own, other = tuple(own), tuple(other)
    positive, fixed = frozenset(positive), frozenset(fixed)
    unknown = sorted(set(changes) - set(own) - set(other))
    if unknown:
        known = sorted(set(own) | set(other))
        raise ValueError(f'{where}: unknown gain(s) {unknown}; known: {known}')
    frozen = sorted(set(changes) & fixed)
    if frozen:
        raise ValueError(f'{where}: gain(s) {frozen} cannot change while running')
    out: dict[str, Any] = {}
    for name, value in changes.items():
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f'{where}: gain {name}: expected a number, got {value!r}') from None
        if arr.size == 0 or not np.all(np.isfinite(arr)):
            raise ValueError(f'{where}: gain {name}: must be finite, got {value!r}')
        if name in positive and not np.all(arr > 0.0):
            raise ValueError(f'{where}: gain {name}: must be a positive number, got {value!r}')
        if name in own:
            out[name] = float(arr) if arr.ndim == 0 else arr.copy()
    return out


class TunableGains:
    """``set_gains`` for a law level whose gain-dependent attributes come from one function.

    A subclass names its gains (class attributes) and implements :meth:`gain_attributes`,
    which maps a full gain mapping to the attributes that depend on it and nothing else; its
    constructor calls :meth:`init_gains`. :meth:`set_gains` then makes the level equal, from
    the next step on, to one constructed with the merged gains, its state untouched.
    """

    #: Gains this level reads.
    gain_names: ClassVar[tuple[str, ...]] = ()
    #: The other level's gains of the same law (accepted by set_gains, and ignored).
    other_gain_names: ClassVar[tuple[str, ...]] = ()
    #: The law's ``_required`` gains: positive.
    positive_gains: ClassVar[frozenset[str]] = frozenset()
    #: Gains that cannot change while running (initial values, structural choices).
    fixed_gains: ClassVar[frozenset[str]] = frozenset()

    gain_values: dict[str, Any]

    def gain_attributes(self, gains: Mapping[str, Any]) -> dict[str, Any]:
        """The attributes that depend on the gains (raises ValueError on a bad combination)."""
        raise NotImplementedError

    def init_gains(self, gains: Mapping[str, Any]) -> None:
        """Set the gain attributes of a new level from its gain mapping."""
        self.gain_values = dict(gains)
        self.__dict__.update(self.gain_attributes(self.gain_values))

    def set_gains(self, changes: Mapping[str, float]) -> None:
        """Apply new gain values from the next ``step`` on; adapted estimates and filters kept.

        Parameters
        ----------
        changes : mapping
            Gain name -> new value (a number, or numbers for the gains given per axis). Gains
            of the law's other level are checked and ignored.

        Raises
        ------
        ValueError
            An unknown gain, one that cannot change while running, a value not finite, a
            required gain not positive, or a combination the law rejects; nothing is applied.
        """
        own = check_gain_changes(
            changes,
            self.gain_names,
            self.other_gain_names,
            self.positive_gains,
            self.fixed_gains,
            where=type(self).__name__,
        )
        if not own:
            return
        merged = {**self.gain_values, **own}
        attrs = self.gain_attributes(merged)  # may raise: nothing applied yet
        self.gain_values = merged
        self.__dict__.update(attrs)


def grasp_kinematics(
    model: MMRModel, state: RobotState
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pinocchio configuration q, grasp Jacobian J (6, 6) and its rate J̇ (6, 6) of a state.

    ``V_grasp = J η`` (4.9)/(4.18) with η the joint rates; ``J̇ = (J(q ⊕ ε S η) − J(q)) / ε``
    along the motion (ε = :data:`JDOT_EPS`).
    """
    return _grasp_kinematics(model, state)[:3]


def _grasp_kinematics(
    model: MMRModel, state: RobotState
) -> tuple[np.ndarray, np.ndarray, np.ndarray, pin.SE3]:
    """:func:`grasp_kinematics` and the grasp placement at q (its forward kinematics)."""
    q = model.configuration(state.base, state.q)
    # (4.9)/(4.18): grasp twist from η = joint rates; J̇ along pinocchio v = S η
    J, Jdot, actual = model.grasp_kinematics(q, state.qd, JDOT_EPS)
    return q, J, Jdot, actual


def grasp_pose_error(
    model: MMRModel, q: np.ndarray, desired: pin.SE3, actual: pin.SE3 | None = None
) -> tuple[pin.SE3, np.ndarray]:
    """The actual grasp placement and the world-frame error ``[p_d − p; log(R_d Rᵀ)]`` (6,).

    ``actual``: the grasp placement at ``q`` if already at hand (else computed).
    """
    if actual is None:
        actual = model.frame_placement('grasp', q)
    error = np.concatenate(
        [
            desired.translation - actual.translation,
            pin.log3(desired.rotation @ actual.rotation.T),
        ]
    )
    return actual, error


def grasp_frame_error(actual: pin.SE3, desired: pin.SE3) -> np.ndarray:
    """The pose error toward the desired in the actual grasp frame, ``[Rᵀ(p_d − p); log(Rᵀ R_d)]``.

    (6,) [m, rad]; the convention of the object level's e_o (4.15).
    """
    Rt = actual.rotation.T
    return np.concatenate(
        [Rt @ (desired.translation - actual.translation), pin.log3(Rt @ desired.rotation)]
    )


def platform_rotation(phi: float) -> np.ndarray:
    """World rotation (3, 3) of the platform at heading φ [rad] (a rotation about z)."""
    return pin.rpy.rpyToMatrix(0.0, 0.0, float(phi))


def diag6(x: Any) -> np.ndarray:
    """A gain given as one number or six, as the six diagonal entries (6,)."""
    return np.broadcast_to(np.asarray(x, dtype=float), (6,)).copy()


class GraspLaw(TunableGains):
    """What every robot law of this package has: its model, its outputs, the grasp helpers.

    Subclasses set :attr:`law`, their gain names, :meth:`gain_attributes` and ``step``.
    """

    law: str = ''

    def __init__(self, model: MMRModel) -> None:
        self.model = model
        self.tau = np.zeros(6)
        self.signals = np.zeros(0)
        self.signal_names: tuple[str, ...] = ()
        self.pose_error = np.zeros(6)  # world-frame [position; orientation] of the grasp
        self._grasp_at: tuple[np.ndarray, pin.SE3] | None = None  # (q, grasp placement at q)

    def kinematics(self, state: RobotState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, J, J̇ of the state (:func:`grasp_kinematics`); keeps the grasp placement at q."""
        q, J, Jdot, actual = _grasp_kinematics(self.model, state)
        self._grasp_at = (q, actual)
        return q, J, Jdot

    def grasp_error(self, q: np.ndarray, desired: pin.SE3) -> pin.SE3:
        """The actual grasp placement; sets :attr:`pose_error` (:func:`grasp_pose_error`)."""
        at = self._grasp_at
        actual = at[1] if at is not None and at[0] is q else None  # q of the last kinematics
        actual, self.pose_error = grasp_pose_error(self.model, q, desired, actual)
        return actual

    def theta_hat(self) -> np.ndarray:
        return np.zeros(0)

    def theta_names(self) -> list[str]:
        return []


class VDCEstimates:
    """The VDC parameter estimates of one robot: θ̂_B (n + 1, 13), optionally θ̂_a (n, 4).

    Rows of θ̂_B are [platform, joints in ``ACTUATED_JOINTS`` order] (the order of
    :meth:`MMRVDC.evaluate`); θ̂_B starts at the nominal model's parameters, θ̂_a at zero. The
    VDC core is :class:`~mmr_control.vdc_fast.FastMMRVDC` (the compiled evaluation; the same
    results as :class:`~mmr_control.vdc.MMRVDC`, its tree in ``ACTUATED_JOINTS`` order).
    """

    vdc: MMRVDC
    theta: np.ndarray
    theta_nominal: np.ndarray
    theta_a: np.ndarray | None

    def init_estimates(self, model: MMRModel, actuators: bool = True) -> None:
        """Build the VDC core of ``model`` and the initial estimates."""
        self.vdc = FastMMRVDC.from_model(model)
        n = self.vdc.n
        self.theta = self.vdc.true_theta().copy()  # (n + 1, 13): platform, then joint order
        self.theta_nominal = self.theta.copy()
        self.theta_a = np.zeros((n, 4)) if actuators else None
        # Rows of the tree's arrays for [platform, joint order...]: all rows in order for
        # FastMMRVDC (its tree is in joint order), so no row is gathered on the hot path.
        self.body_rows = np.concatenate([[0], self.vdc._perm + 1])
        self._in_order = bool(np.array_equal(self.body_rows, np.arange(n + 1)))

    def body_twist_errors(self) -> np.ndarray:
        """``V^r − V`` (n + 1, 6) of every body at the last evaluation, rows as θ̂_B."""
        tree = self.vdc.tree
        if self._in_order:
            return tree.Vr - tree.V
        return tree.Vr[self.body_rows] - tree.V[self.body_rows]

    def adapt_bodies(self, rate: float, s_B: np.ndarray) -> None:
        """``θ̂_B += rate · Y_Bᵀ s_B`` per body, ``rate = dt ρ`` [s]: (4.21), (5.28), (6.26)."""
        Y = self.vdc.tree.Y
        if not self._in_order:
            Y = Y[self.body_rows]
        self.theta += rate * np.matmul(s_B[:, None, :], Y)[:, 0, :]  # Y_Bᵀ s_B per body

    def adapt_actuators(self, rate: float, s_a: np.ndarray) -> None:
        """``θ̂_a += rate · Y_aᵀ s_a`` per actuator, ``rate = dt ρ_a`` [s]: (4.23), (6.29)."""
        Ya = self.vdc.tree.Ya
        if not self._in_order:
            Ya = Ya[self.vdc._perm]
        self.theta_a += rate * Ya * s_a[:, None]

    def theta_hat(self) -> np.ndarray:
        parts = [self.theta.reshape(-1)]
        if self.theta_a is not None:
            parts.append(self.theta_a.reshape(-1))
        return np.concatenate(parts)

    def theta_names(self) -> list[str]:
        names = [f'{b}/{p}' for b in LINKS for p in THETA_NAMES]
        if self.theta_a is not None:
            names += [f'{j}/{p}' for j in ACTUATED_JOINTS for p in THETA_A_NAMES]
        return names


class GainedObjectController(TunableGains, ObjectController):
    """The object level of Ch. 4.4 (:class:`~mmr_control.object_control.ObjectController`)
    with the gains of law :attr:`law` (``ObjectControlGains.for_law``), tunable while running.

    Subclasses set ``law`` and the gain names of :class:`TunableGains`.
    """

    law: ClassVar[str] = ''

    def __init__(
        self,
        grasp_placements,
        object_params: RigidBodyParams,
        gains: Mapping[str, float],
        internal_force_desired: np.ndarray,
        gravity: np.ndarray = GRAVITY,
    ) -> None:
        attrs = self.gain_attributes(gains)
        ObjectController.__init__(
            self, grasp_placements, object_params, attrs['gains'], internal_force_desired, gravity
        )
        self.init_gains(gains)

    def gain_attributes(self, gains: Mapping[str, Any]) -> dict[str, Any]:
        return {'gains': ObjectControlGains.for_law(self.law, gains)}
