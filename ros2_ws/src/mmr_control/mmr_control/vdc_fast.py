# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The VDC core of :mod:`mmr_control.vdc` at compiled speed: what the laws call.

:class:`FastVDCTree` and :class:`FastMMRVDC` give the results of :class:`~mmr_control.vdc.VDCTree`
and :class:`~mmr_control.vdc.MMRVDC` (the numpy reference, kept unchanged as the test oracle:
equal to 1e-10 in ``test_vdc_fast.py``) with the same ``evaluate`` arguments and the same
attributes after it — ``V``, ``Vr``, ``dVr``, ``g``, ``Y``, ``F_star``, ``F``, ``tau``, ``Ya``, and
:meth:`FastVDCTree.backward` at the transforms of the last evaluation — plus ``twist_error``
(``V_r − V`` per body, what the adaptation laws (4.21), (5.28), (6.26) read).

The evaluation itself is one call into the C extension ``mmr_control._vdc_core``
(``_vdc_core.c``, built with the package): the same equations in the same order as the
reference, one loop over the bodies — forward pass (2.28) of ``V``, ``V_r``, ``V̇_r`` and the
gravity vector, the regressors of Appendix I (2.34), ``F* = Y θ + K (V_r − V)`` (2.35)/(4.21),
the backward pass (2.33)/(4.22) with the grasp wrench, the joint torques (2.41)/(4.24) with the
actuator regressors (AI-56), and for the mobile manipulator the no-slip map (4.9) into the
platform and ``τ_w += J_vᵀ F_v`` out of it. numpy costs about 1–2 µs per call on these small
arrays whatever their size, and the reference makes ≈ 60 calls; the C pass makes none. Inputs
are read through the buffer protocol (any float64 array of the right shape, strided or not);
anything else goes once more through ``np.asarray`` and, if still wrong, raises the reference's
message.

The pinocchio algorithms were the other candidate: ``forwardKinematics`` /
``computeJointJacobiansTimeVariation`` give body twists in C++ in 1–2 µs, but per joint
(``data.v[i]``, ``data.oMi[i]``: reading the seven bodies back costs more than the whole C pass),
``V̇_r`` of (2.28) mixes the required twist with the actual joint rates (no pinocchio
acceleration is that), and ``computeJointTorqueRegressor`` / ``bodyRegressor`` are the
Newton–Euler regressor in 10 standard parameters, not ``Y(V, V_r, V̇_r)`` in the 13 of
(AI-43)–(AI-55) with ``V_r ≠ V``. pinocchio stays the truth of the tests (``rnea``, LOCAL body
velocities and accelerations).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mmr_control import _vdc_core
from mmr_control.rigid_body import GRAVITY
from mmr_control.spatial import skew
from mmr_control.vdc import MMRVDC, VDCTree

__all__ = ['FastVDCTree', 'FastMMRVDC']


def _as(x, shape: tuple[int, ...], what: str, broadcast: bool = True) -> np.ndarray | None:
    """``x`` as a float64 array of ``shape`` (None stays None); ValueError naming ``what``.

    Gains broadcast as in the reference's numpy arithmetic; joint vectors do not.
    """
    if x is None:
        return None
    a = np.asarray(x, dtype=float)
    if a.shape == shape:
        return a
    if broadcast:
        try:
            return np.broadcast_to(a, shape)
        except ValueError:
            pass
    raise ValueError(f'{what} has shape {a.shape}, expected {shape}')


class FastVDCTree:
    """:class:`~mmr_control.vdc.VDCTree` evaluated by the compiled core (module docstring).

    Parameters
    ----------
    tree : VDCTree
        The reference tree (joints, bodies, root body), kept as :attr:`reference` for what is
        not on the hot path (:meth:`jacobian`, :meth:`update_transforms`, :meth:`true_theta`).

    Attributes after :meth:`evaluate` (preallocated, overwritten by the next call; rows are the
    internal body index as in the reference: 0 the root frame, k + 1 the body of joint k):
    ``V``, ``Vr``, ``dVr``, ``F_star``, ``F``, ``twist_error`` (nb, 6); ``g`` (nb, 3); ``Y``
    (nb, 6, 13); ``tau`` (n,); ``Ya`` (n, 4).
    """

    def __init__(
        self, tree: VDCTree, wheels: tuple[np.ndarray, Sequence[int]] | None = None
    ) -> None:
        if tree.n > _vdc_core.MAXJ:
            raise ValueError(f'FastVDCTree: at most {_vdc_core.MAXJ} joints, got {tree.n}')
        self.reference = tree
        n, nb = tree.n, tree.nb
        self.n, self.nb = n, nb
        self.names = tree.names
        self.bodies = tree.bodies
        self.root_body = tree.root_body
        self.joints = tree.joints
        self.parent = tree.parent
        self.axes = tree.axes
        if hasattr(tree, 'pinocchio_joint_ids'):
            self.pinocchio_joint_ids = tree.pinocchio_joint_ids
        model_len, work_len = _vdc_core.sizes(n)
        # The model array of _vdc_core.c (its header comment).
        J_v, w = (np.zeros((6, 2)), (0, 0)) if wheels is None else wheels
        parts = [
            [n, tree.root_body is not None, wheels is not None, w[0], w[1], -1],
            tree.parent,
            tree.axes,
            tree._R0,
            tree._p0,
            np.asarray(J_v, dtype=float),
            np.eye(6),
        ]
        self._model = np.concatenate([np.asarray(p, dtype=float).ravel() for p in parts])
        assert self._model.size == model_len
        self._work = np.zeros(work_len)
        off = 0

        def take(*shape: int) -> np.ndarray:
            nonlocal off
            size = int(np.prod(shape))
            view = self._work[off : off + size].reshape(shape)
            off += size
            return view

        self.V, self.Vr, self.dVr = take(nb, 6), take(nb, 6), take(nb, 6)
        self.g = take(nb, 3)
        self.Y = take(nb, 6, 13)
        self.F_star, self.F = take(nb, 6), take(nb, 6)
        self.tau = take(n)
        self.Ya = take(n, 4)
        self.twist_error = take(nb, 6)
        self._E = take(n, 3, 3)  # Rᵀ of every joint at the last evaluation
        assert off == work_len
        self._ext = np.zeros((nb, 6))
        self._q = np.zeros(n)

    def _set_grasp(self, body: int, U: np.ndarray) -> None:
        """The body (internal index) whose F gets ``U ^{T_ie}F`` from ``grasp_wrench`` (4.20)."""
        self._model[5] = body
        self._model[-36:] = np.asarray(U, dtype=float).ravel()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_pinocchio(cls, model: pin.Model, root_joint: int = 0) -> FastVDCTree:  # noqa: F821
        """:meth:`VDCTree.from_pinocchio`, evaluated by the compiled core."""
        return cls(VDCTree.from_pinocchio(model, root_joint))

    def reordered(self, names: Sequence[str]) -> FastVDCTree:
        """:meth:`VDCTree.reordered`, evaluated by the compiled core."""
        return FastVDCTree(self.reference.reordered(names))

    def true_theta(self) -> np.ndarray:
        """θ (nb, 13) of the root body (row 0, zeros if none) and of every joint's body."""
        return self.reference.true_theta()

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """The reference's ``J_n`` (2.29)-(2.31) (not on the hot path)."""
        return self.reference.jacobian(q)

    def update_transforms(self, q: np.ndarray) -> np.ndarray:
        """The reference's ``^pU_k^T`` (n, 6, 6) at ``q`` (not on the hot path)."""
        return self.reference.update_transforms(q)

    @property
    def UT(self) -> np.ndarray:
        """``^pU_k^T`` (n, 6, 6) of the last evaluation (a new array)."""
        E = self._E
        UT = np.zeros((self.n, 6, 6))
        UT[:, :3, :3] = E
        UT[:, 3:, 3:] = E
        UT[:, :3, 3:] = -E @ np.array([skew(p) for p in self.reference._p0]).reshape(-1, 3, 3)
        return UT

    @property
    def acc(self) -> np.ndarray:
        """``V̇_r + [^B g; 0]`` (nb, 6) of the last evaluation (a new array)."""
        acc = self.dVr.copy()
        acc[:, :3] += self.g
        return acc

    # ------------------------------------------------------------------ evaluation
    def _call(self, *args) -> None:
        """``_vdc_core.evaluate`` of (q, qd, qd_r, qdd_r, theta, gains, theta_a, gains_a, V0,
        Vr0, dVr0, R0, gravity, external, grasp_wrench) into the work array."""
        try:
            _vdc_core.evaluate(self._model, self._work, *args)
            return
        except (TypeError, ValueError, BufferError):
            pass  # not float64 arrays of the exact shapes: convert (or raise the reference's)
        q, qd, qd_r, qdd_r, theta, gains, theta_a, gains_a, V0, Vr0, dVr0, R0, gravity = args[:13]
        ext, grasp_wrench = args[13:]
        n, nb = (self.n,), self.nb
        args = []
        for x, what in (
            (q, 'joint angles q'),
            (qd, 'joint rates qd'),
            (qd_r, 'required joint rates qd_r'),
            (qdd_r, 'required joint accelerations qdd_r'),
        ):
            a = np.asarray(x, dtype=float)
            if a.shape != n:
                raise ValueError(
                    f'{what} has shape {a.shape}, expected {n} for joints {self.names}'
                )
            args.append(a)
        th = np.asarray(theta, dtype=float)
        if th.shape != (nb, 13):
            raise ValueError(
                f'theta has shape {th.shape}, expected ({nb}, 13): root body and '
                f'{self.n} bodies {self.names}'
            )
        args += [
            th,
            _as(gains, (nb, 6), 'gains'),
            _as(theta_a, (self.n, 4), 'theta_a'),
            _as(gains_a, n, 'gains_a'),
            _as(V0, (6,), 'V0'),
            _as(Vr0, (6,), 'Vr0'),
            _as(dVr0, (6,), 'dVr0'),
            _as(R0, (3, 3), 'R0'),
            _as(gravity, (3,), 'gravity'),
            _as(ext, (nb, 6), 'wrenches'),
            _as(grasp_wrench, (6,), 'grasp_wrench'),
        ]
        _vdc_core.evaluate(self._model, self._work, *args)

    def propagate(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        qd_r: np.ndarray,
        qdd_r: np.ndarray,
        V0: np.ndarray | None = None,
        Vr0: np.ndarray | None = None,
        dVr0: np.ndarray | None = None,
        R0: np.ndarray | None = None,
        gravity: np.ndarray = GRAVITY,
    ) -> None:
        """Forward pass (2.28): ``V``, ``Vr``, ``dVr``, ``g`` (:meth:`VDCTree.propagate`).

        Runs the whole evaluation with the true θ (the core has no partial pass; not a hot path).
        """
        self.evaluate(
            q, qd, qd_r, qdd_r, self.true_theta(), V0=V0, Vr0=Vr0, dVr0=dVr0, R0=R0, gravity=gravity
        )

    def regressors(self) -> np.ndarray:
        """``Y_B`` (nb, 6, 13) of the last evaluation (Appendix I)."""
        return self.Y

    def backward(self, wrenches: dict[int, np.ndarray] | None = None) -> np.ndarray:
        """Backward pass (2.33)/(4.22): ``F`` (nb, 6) from ``F_star``; returns ``F``.

        As :meth:`VDCTree.backward` (``wrenches`` added to ``F*`` of their bodies, ``F_star``
        unchanged), at the transforms of the last :meth:`evaluate`; ``tau`` is left as it is.
        """
        _vdc_core.backward(self._model, self._work, self._external(wrenches))
        return self.F

    def _external(self, wrenches: dict[int, np.ndarray] | None) -> np.ndarray | None:
        if not wrenches:
            return None
        E = self._ext
        E[:] = 0.0
        for b, w in wrenches.items():
            E[b] += w
        return E

    def evaluate(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        qd_r: np.ndarray,
        qdd_r: np.ndarray,
        theta: np.ndarray,
        gains: np.ndarray | None = None,
        theta_a: np.ndarray | None = None,
        gains_a: np.ndarray | None = None,
        wrenches: dict[int, np.ndarray] | None = None,
        V0: np.ndarray | None = None,
        Vr0: np.ndarray | None = None,
        dVr0: np.ndarray | None = None,
        R0: np.ndarray | None = None,
        gravity: np.ndarray = GRAVITY,
    ) -> np.ndarray:
        """One VDC evaluation, as :meth:`VDCTree.evaluate` (same arguments and results).

        Forward pass (2.28), regressors (2.34), ``F* = Y θ + K (V_r − V)`` (2.35), backward
        pass (2.33) with ``wrenches``, ``τ = Y_a θ_a + K_a (q̇_r − q̇) + Z_kᵀ F_k`` (2.41).

        Returns
        -------
        (n,) array
            ``self.tau`` [N·m], overwritten by the next call.
        """
        self._call(
            q,
            qd,
            qd_r,
            qdd_r,
            theta,
            gains,
            theta_a,
            gains_a,
            V0,
            Vr0,
            dVr0,
            R0,
            gravity,
            self._external(wrenches),
            None,
        )
        return self.tau


class FastMMRVDC(MMRVDC):
    """:class:`~mmr_control.vdc.MMRVDC` evaluated by the compiled core (same arguments, results).

    The tree is reordered to ``joint_order``, so every row and joint vector is in that order
    (``_perm`` is the identity); the no-slip map ``V_v = J_v [q̇_wR, q̇_wL]`` (4.9), the grasp
    wrench ``^{B_m}U_{T_ie} ^{T_ie}F`` (4.20)/(4.22) and ``τ_w += J_vᵀ F_v`` (4.22)-(4.24) are
    in the core. :meth:`MMRVDC.from_model` builds one (it constructs ``cls``).
    """

    def __init__(
        self,
        tree: VDCTree | FastVDCTree,
        wheel_map: np.ndarray,
        joint_order: Sequence[str],
        grasp_body: str,
        grasp_placement: tuple[np.ndarray, np.ndarray],
    ) -> None:
        ref = tree.reference if isinstance(tree, FastVDCTree) else tree
        order = tuple(joint_order)
        if ref.root_body is not None and sorted(order) == sorted(ref.names):
            ref = ref.reordered(order)  # else MMRVDC raises with the reference's message
        super().__init__(ref, wheel_map, order, grasp_body, grasp_placement)
        self.tree = FastVDCTree(ref, (self.J_v, self._wheels))
        self.tree._set_grasp(self._gb, self.U_grasp)
        self.tau = self.tree.tau

    def evaluate(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        qd_r: np.ndarray,
        qdd_r: np.ndarray,
        theta: np.ndarray,
        gains: np.ndarray | None = None,
        theta_a: np.ndarray | None = None,
        gains_a: np.ndarray | None = None,
        grasp_wrench: np.ndarray | None = None,
        R0: np.ndarray | None = None,
        gravity: np.ndarray = GRAVITY,
    ) -> np.ndarray:
        """Required joint torques (4.21)-(4.24) of wheels and arm, as :meth:`MMRVDC.evaluate`.

        Returns
        -------
        (n,) array
            Torques [N·m] in ``joint_order`` (``self.tau``, overwritten by the next call).
        """
        self.tree._call(
            q,
            qd,
            qd_r,
            qdd_r,
            theta,
            gains,
            theta_a,
            gains_a,
            None,
            None,
            None,
            R0,
            gravity,
            None,
            grasp_wrench,
        )
        return self.tau
