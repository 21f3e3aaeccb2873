# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Virtual decomposition control (VDC) kinematics and dynamics of open chains and trees.

Thesis Ch. 2.2.1 (2.27)-(2.41) for a serial chain, Ch. 4.2.2 (4.9)-(4.14), (4.18)-(4.24) for the
mobile manipulator tree {v} → {B_wR}, {B_wL}, {B_1} → … → {B_m} → {T_ie}.

* Forward (2.28): ``V_k = Z_k q̇_k + ^pU_k^T V_p`` for body k with parent p; the same for the
  required twists ``V_r`` (from ``q̇_r``) and, differentiated,
  ``V̇_r,k = Z_k q̈_r,k + ^pU_k^T V̇_r,p + (^pU_k^T V_r,p) × (Z_k q̇_k)`` (the last term is
  ``d/dt(^pU_k^T) V_r,p``, with the actual rate ``q̇_k`` since ``^pU_k`` moves with ``q_k``).
* Per body (2.34)/(2.35)/(4.21): ``F*_k = Y_k θ_k + K_k (V_r,k - V_k)``.
* Backward (2.33)/(4.12)/(4.22): ``F_k = F*_k + Σ_children ^kU_c F_c`` (+ an external wrench
  such as ``^{B_m}U_{T_ie} ^{T_ie}F`` at the end-effector).
* Joints (2.41)/(4.24): ``τ_k = Y_a,k θ_a,k + K_a,k (q̇_r,k - q̇_k) + Z_kᵀ F_k``.

Each body frame ``B_k`` is the frame of joint k (pinocchio's joint frame): its origin on the
joint axis, fixed to the child body. ``Z_k = [0; a_k]`` with ``a_k`` the unit joint axis in
``B_k``; the thesis takes ``a_k = z`` (``Z = [0 0 0 0 0 1]ᵀ``), URDF axes along x or y are the
same thing in a rotated frame. Only revolute joints are supported (a prismatic or other joint
raises ValueError naming it).

Hot-path use: build a :class:`VDCTree` (or :class:`MMRVDC`) once, call ``evaluate`` each control
period; it writes into preallocated arrays (attributes ``V``, ``Vr``, ``dVr``, ``g``, ``Y``,
``F_star``, ``F``, ``tau``), which the next call overwrites.
"""

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from mmr_control.actuator import actuator_regressor
from mmr_control.rigid_body import GRAVITY, RegressorBatch, RigidBodyParams
from mmr_control.spatial import cross, skew


@dataclass(frozen=True)
class TreeJoint:
    """A revolute joint of a kinematic tree, and the frame ``B_k`` of the body it moves.

    Attributes
    ----------
    name : str
    parent : int
        Index of the parent joint in the tree's joint list, -1 for the root frame.
    rotation : (3, 3) array
        Orientation of ``B_k`` in the parent frame at ``q_k = 0``.
    translation : (3,) array
        Origin of ``B_k`` in the parent frame [m] (on the joint axis).
    axis : (3,) array
        Unit joint axis in ``B_k`` (default z, the thesis's ``Z``).
    """

    name: str
    parent: int
    rotation: np.ndarray
    translation: np.ndarray
    axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))


def _rodrigues(axis: np.ndarray, angle: float) -> np.ndarray:
    K = skew(axis)
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * K @ K


class VDCTree:
    """VDC of a tree of rigid bodies joined by revolute joints, below a root frame.

    Parameters
    ----------
    joints : sequence of TreeJoint
        In topological order (a parent before its children).
    bodies : sequence of RigidBodyParams
        One per joint, in the frame ``B_k`` of that joint; used by :meth:`true_theta` only
        (``evaluate`` takes θ explicitly so estimates θ̂ can be passed).
    root_body : RigidBodyParams, optional
        The body of the root frame (the platform {v}); None for a fixed base that is no part of
        the VDC (a fixed-base arm).

    Raises
    ------
    ValueError
        Inconsistent lengths, a parent index that is not earlier in the list, a zero axis.
    """

    def __init__(
        self,
        joints: Sequence[TreeJoint],
        bodies: Sequence[RigidBodyParams],
        root_body: RigidBodyParams | None = None,
    ) -> None:
        n = len(joints)
        if len(bodies) != n:
            raise ValueError(f'VDCTree: {n} joints but {len(bodies)} bodies')
        self.n: int = n
        self.names: tuple[str, ...] = tuple(j.name for j in joints)
        self.bodies: tuple[RigidBodyParams, ...] = tuple(bodies)
        self.root_body = root_body
        self.parent = np.array([j.parent for j in joints], dtype=int)
        for k, j in enumerate(joints):
            if not -1 <= j.parent < k:
                raise ValueError(
                    f'VDCTree: joint {j.name!r} has parent index {j.parent}; parents must come '
                    'earlier in the list (or be -1 for the root)'
                )
        # Internal body index: 0 = root frame, k + 1 = body of joint k.
        self._pidx = self.parent + 1
        axes = np.array([np.asarray(j.axis, dtype=float) for j in joints]).reshape(n, 3)
        norms = np.linalg.norm(axes, axis=1)
        for k in range(n):
            if norms[k] < 1e-12:
                raise ValueError(f'VDCTree: joint {self.names[k]!r} has a zero axis')
        self.axes = axes / norms[:, None]
        R0 = np.array([np.asarray(j.rotation, dtype=float) for j in joints]).reshape(n, 3, 3)
        p0 = np.array([np.asarray(j.translation, dtype=float) for j in joints]).reshape(n, 3)
        self._R0 = R0
        self._p0 = p0
        K = np.array([skew(a) for a in self.axes]).reshape(n, 3, 3)
        self._K = K
        self._K2 = K @ K
        # Rows 0:3 of ^pU_k^T = Rot_kᵀ [R0ᵀ, -R0ᵀ S(p0)] with Rot_k = exp(S(a_k) q_k).
        self._B = np.concatenate(
            [
                np.transpose(R0, (0, 2, 1)),
                -np.transpose(R0, (0, 2, 1)) @ np.array([skew(p) for p in p0]).reshape(n, 3, 3),
            ],
            axis=2,
        )
        nb = n + 1
        self.nb = nb
        self.joints: tuple[TreeJoint, ...] = tuple(joints)
        self.UT = np.zeros((n, 6, 6))  # ^pU_k^T, per joint
        # Forward state per body (12, 3): columns [V; -], [V_r; dV_r], [[g; 0]; -].
        self._X = np.zeros((nb, 12, 3))
        self._A = np.zeros((n, 12, 12))  # [[U^T, 0], [L U^T, U^T]], L = -blockdiag(S(s), S(s))
        self._KK = np.zeros((n, 6, 6))
        self._KK[:, :3, :3] = K
        self._KK[:, 3:, 3:] = K
        self._bias = np.zeros((n, 12, 3))
        self.V = self._X[:, :6, 0]
        self.Vr = self._X[:, :6, 1]
        self.dVr = self._X[:, 6:, 1]
        self.g = self._X[:, :3, 2]  # ^B g = ^B R_I 𝔤 of each body
        self.acc = np.zeros((nb, 6))  # dVr + [g; 0]
        self._first = 0 if root_body is not None else 1
        self._reg = RegressorBatch(nb - self._first)
        self.Y = np.zeros((nb, 6, 13))
        self.F_star = np.zeros((nb, 6))
        self.F = np.zeros((nb, 6))
        self.tau = np.zeros(n)
        self.Ya = np.zeros((n, 4))
        self._tmp6 = np.zeros(6)
        self._tmp123 = np.zeros((12, 3))

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_pinocchio(cls, model: 'pin.Model', root_joint: int = 0) -> 'VDCTree':  # noqa: F821
        """The subtree of ``model`` below ``root_joint`` (0 = universe, a fixed base).

        Every joint below the root must be revolute with one degree of freedom (bounded or
        continuous, any axis); ``model.inertias`` give the bodies (fixed links merged by
        pinocchio). With ``root_joint > 0`` its body becomes ``root_body``.

        Raises
        ------
        ValueError
            A joint below the root that is not a 1-dof revolute joint, named.
        """
        import pinocchio as pin

        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        below = {root_joint}
        joints, bodies, index = [], [], {}
        for j in range(1, model.njoints):
            if model.parents[j] not in below:
                continue
            below.add(j)
            name = model.names[j]
            S = np.asarray(data.joints[j].S).reshape(6, -1)
            if S.shape[1] != 1 or np.linalg.norm(S[:3, 0]) > 1e-12:
                raise ValueError(
                    f'joint {name!r} ({model.joints[j].shortname()}) is not a 1-dof revolute '
                    'joint; the VDC tree supports revolute joints only'
                )
            M = model.jointPlacements[j]
            parent = index.get(model.parents[j], -1)
            index[j] = len(joints)
            joints.append(
                TreeJoint(name, parent, M.rotation.copy(), M.translation.copy(), S[3:, 0])
            )
            bodies.append(RigidBodyParams.from_pinocchio_inertia(model.inertias[j], name))
        root_body = (
            RigidBodyParams.from_pinocchio_inertia(
                model.inertias[root_joint], model.names[root_joint]
            )
            if root_joint > 0
            else None
        )
        tree = cls(joints, bodies, root_body)
        tree.pinocchio_joint_ids = np.array(sorted(index, key=index.get))
        return tree

    def reordered(self, names: Sequence[str]) -> 'VDCTree':
        """The same tree with its joints listed in the order ``names`` (parents first).

        Raises
        ------
        ValueError
            ``names`` is not a permutation of the joint names, or puts a child before its parent.
        """
        names = tuple(names)
        if sorted(names) != sorted(self.names):
            raise ValueError(f'reordered: {names} is not a permutation of {self.names}')
        new_index = {self.names.index(nm): i for i, nm in enumerate(names)}
        joints, bodies = [], []
        for nm in names:
            k = self.names.index(nm)
            j = self.joints[k]
            parent = -1 if j.parent < 0 else new_index[j.parent]
            joints.append(TreeJoint(j.name, parent, self._R0[k], self._p0[k], self.axes[k]))
            bodies.append(self.bodies[k])
        return VDCTree(joints, bodies, self.root_body)

    def true_theta(self) -> np.ndarray:
        """θ (nb, 13) of the root body (row 0, zeros if none) and of every joint's body."""
        th = np.zeros((self.nb, 13))
        if self.root_body is not None:
            th[0] = self.root_body.theta()
        for k, b in enumerate(self.bodies):
            th[k + 1] = b.theta()
        return th

    # ------------------------------------------------------------------ kinematics
    def _check(self, x: np.ndarray, what: str) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n,):
            raise ValueError(
                f'{what} has shape {x.shape}, expected ({self.n},) for joints {self.names}'
            )
        return x

    def update_transforms(self, q: np.ndarray) -> np.ndarray:
        """``^pU_k^T`` (n, 6, 6) of every joint at angles ``q`` (n,) [rad] (4.2), (2.28)."""
        q = self._check(q, 'joint angles q')
        s = np.sin(q)[:, None, None]
        c1 = (1.0 - np.cos(q))[:, None, None]
        RotT = np.eye(3) - s * self._K + c1 * self._K2  # Rot_kᵀ = exp(-S(a) q)
        top = RotT @ self._B  # (n, 3, 6) = [Rᵀ, -Rᵀ S(p)]
        UT = self.UT
        UT[:, :3, :] = top
        UT[:, 3:, 3:] = top[:, :, :3]
        return UT

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """VDC Jacobian ``J_n`` (n + 6n, n) of (2.29)-(2.31): ``[q̇; V_B1; …; V_Bn] = J_n q̇``.

        For a fixed root. Block (i, j) of Ξ is ``^{B_j}U_{B_i}^T Z_j`` when joint j is joint i or
        one of its ancestors, 0 otherwise (the printed last row of (2.31) lacks the factor Z).
        """
        UT = self.update_transforms(q).copy()
        n = self.n
        Xi = np.zeros((n, 6, n))
        for k in range(n):
            p = self.parent[k]
            if p >= 0:
                Xi[k] = UT[k] @ Xi[p]
            Xi[k, 3:, k] += self.axes[k]
        return np.vstack([np.eye(n), Xi.reshape(6 * n, n)])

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
        """Forward pass (2.28): fill ``V``, ``Vr``, ``dVr``, ``g`` (row 0 = root frame).

        Parameters
        ----------
        q, qd : (n,) arrays
            Actual joint angles [rad] and rates [rad/s].
        qd_r, qdd_r : (n,) arrays
            Required joint rates [rad/s] (4.18) and their derivatives [rad/s²].
        V0, Vr0, dVr0 : (6,) arrays, optional
            Actual and required twist of the root frame and the derivative of the latter, in
            the root frame (zeros: fixed base).
        R0 : (3, 3) array, optional
            Orientation of the root frame in the inertial frame (identity if None).
        gravity : (3,) array
            𝔤 in the inertial frame [m/s²] (default ``[0, 0, 9.81]``).
        """
        UT = self.update_transforms(q)
        qd = self._check(qd, 'joint rates qd')
        qd_r = self._check(qd_r, 'required joint rates qd_r')
        qdd_r = self._check(qdd_r, 'required joint accelerations qdd_r')
        X = self._X
        X[0, :6, 0] = 0.0 if V0 is None else V0
        X[0, :6, 1] = 0.0 if Vr0 is None else Vr0
        X[0, 6:, 1] = 0.0 if dVr0 is None else dVr0
        X[0, :3, 2] = gravity if R0 is None else np.asarray(R0).T @ gravity
        A = self._A
        A[:, :6, :6] = UT
        A[:, 6:, 6:] = UT
        # d/dt(U^T) V_r,p = (U^T V_r,p) × (Z q̇) = L U^T V_r,p with L = -blockdiag(S(s), S(s)),
        # s = a q̇ (the Z q̇_r part drops out: s × a = 0).
        np.matmul(self._KK, UT, out=A[:, 6:, :6])
        A[:, 6:, :6] *= -qd[:, None, None]
        b = self._bias
        b[:, 3:6, 0] = self.axes * qd[:, None]
        b[:, 3:6, 1] = self.axes * qd_r[:, None]
        b[:, 9:12, 1] = self.axes * qdd_r[:, None]
        pidx, tmp = self._pidx, self._tmp123
        for k in range(self.n):
            np.matmul(A[k], X[pidx[k]], out=tmp)
            np.add(tmp, b[k], out=X[k + 1])
        acc = self.acc
        acc[:] = self.dVr
        acc[:, :3] += self.g

    # ------------------------------------------------------------------ dynamics
    def regressors(self) -> np.ndarray:
        """``Y_B`` (nb, 6, 13) of every body from the last :meth:`propagate` (Appendix I).

        Row 0 (the root) is filled only if the tree has a root body.
        """
        f = self._first
        self.Y[f:] = self._reg(self.V[f:, 3:], self.Vr[f:], self.acc[f:])
        return self.Y

    def backward(self, wrenches: dict[int, np.ndarray] | None = None) -> np.ndarray:
        """Backward pass (2.33)/(4.22): ``F`` (nb, 6) from ``F_star``; returns ``F``.

        Parameters
        ----------
        wrenches : dict, optional
            Extra wrenches ``{internal body index: (6,)}`` added to ``F*`` of that body in its
            own frame, e.g. ``^{B_m}U_{T_ie} ^{T_ie}F`` the end-effector exerts on the object.
        """
        F = self.F
        F[:] = self.F_star
        if wrenches:
            for b, w in wrenches.items():
                F[b] += w
        UT, pidx, t6 = self.UT, self._pidx, self._tmp6
        for k in range(self.n - 1, -1, -1):
            np.matmul(UT[k].T, F[k + 1], out=t6)
            F[pidx[k]] += t6
        return F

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
        """One VDC evaluation: forward pass, regressors, (2.35), backward pass, (2.41).

        Parameters
        ----------
        q, qd, qd_r, qdd_r : (n,) arrays
            See :meth:`propagate`.
        theta : (nb, 13) array
            ``θ_B`` (or θ̂) of the root body (row 0, ignored without one) and of each body.
        gains : (nb, 6) array, optional
            Diagonals of ``K_B`` of (2.35) [N·s/m, N·m·s/rad]; None for 0 (plant dynamics).
        theta_a : (n, 4) array, optional
            ``θ_a`` (or θ̂_a) of each actuator (AI-57); None for ideal actuators.
        gains_a : (n,) array, optional
            ``K_a`` of (2.40) [N·m·s/rad]; None for 0.
        wrenches, V0, Vr0, dVr0, R0, gravity
            See :meth:`backward` and :meth:`propagate`.

        Returns
        -------
        (n,) array
            Joint torques ``τ`` [N·m] (2.41): ``Y_a θ_a + K_a (q̇_r - q̇) + Z_kᵀ F_k``. The
            array is ``self.tau``, overwritten by the next call.
        """
        theta = np.asarray(theta, dtype=float)
        if theta.shape != (self.nb, 13):
            raise ValueError(
                f'theta has shape {theta.shape}, expected ({self.nb}, 13): root body and '
                f'{self.n} bodies {self.names}'
            )
        self.propagate(q, qd, qd_r, qdd_r, V0, Vr0, dVr0, R0, gravity)
        self.regressors()
        f = self._first
        Fs = self.F_star
        np.einsum('bij,bj->bi', self.Y[f:], theta[f:], out=Fs[f:])
        if f:
            Fs[0] = 0.0
        if gains is not None:
            Fs += gains * (self.Vr - self.V)
        F = self.backward(wrenches)
        tau = self.tau
        np.einsum('ki,ki->k', F[1:, 3:], self.axes, out=tau)
        if theta_a is not None:
            actuator_regressor(qd_r, qdd_r, out=self.Ya)
            tau += np.einsum('ki,ki->k', self.Ya, theta_a)
        if gains_a is not None:
            tau += gains_a * (qd_r - qd)
        return tau


class MMRVDC:
    """VDC of one mobile manipulator: platform {v}, two driven wheels, an m-joint arm (Fig. 4.3).

    The platform twist follows the wheel rates through the no-slip map ``J_v`` (6, 2),
    ``V_v = J_v [q̇_wR, q̇_wL]`` (4.9); the platform's net wrench ``F_v`` of (4.22) reaches the
    wheel motors through its transpose, ``τ_w = Z_wᵀ F_Bw + J_vᵀ F_v`` (by virtual power: the
    ground constraint forces do no work). With θ the true parameters, zero gains and
    ``q̇_r = q̇`` this equals ``Sᵀ rnea(q, S η, S η̇)`` of the constrained multibody model
    (tested).

    Parameters
    ----------
    tree : VDCTree
        Rooted at the platform (``root_body`` = platform), wheels and arm joints below it.
    wheel_map : (6, 2) array
        ``J_v``.
    joint_order : sequence of str
        Joint names in the order of every joint vector of ``evaluate`` (wheels first, e.g.
        :data:`mmr_description.ACTUATED_JOINTS`).
    grasp_body : str
        Joint whose body carries the grasp frame {T_ie}.
    grasp_placement : (rotation (3, 3), translation (3,))
        Placement of {T_ie} in that body's frame.
    """

    def __init__(
        self,
        tree: VDCTree,
        wheel_map: np.ndarray,
        joint_order: Sequence[str],
        grasp_body: str,
        grasp_placement: tuple[np.ndarray, np.ndarray],
    ) -> None:
        if tree.root_body is None:
            raise ValueError('MMRVDC: the tree needs the platform as root_body')
        self.tree = tree
        self.joint_order = tuple(joint_order)
        missing = [j for j in self.joint_order if j not in tree.names]
        if missing or len(self.joint_order) != tree.n:
            raise ValueError(
                f'MMRVDC: joint_order {self.joint_order} does not match the tree joints '
                f'{tree.names}'
            )
        self.n = tree.n
        self._perm = np.array([tree.names.index(j) for j in self.joint_order])  # order → tree
        self._identity = bool(np.all(self._perm == np.arange(tree.n)))
        self.J_v = np.asarray(wheel_map, dtype=float).reshape(6, 2)
        self._wheels = self._perm[:2]
        if any(tree.parent[w] != -1 for w in self._wheels):
            raise ValueError('MMRVDC: the first two joints of joint_order must be the wheels')
        self._gb = tree.names.index(grasp_body) + 1
        R, p = grasp_placement
        from mmr_control.spatial import transform_matrix

        self.U_grasp = transform_matrix(R, p)  # ^{B_m}U_{T_ie}
        self._q = np.zeros(tree.n)
        self._qd = np.zeros(tree.n)
        self._qdr = np.zeros(tree.n)
        self._qddr = np.zeros(tree.n)
        self.tau = np.zeros(tree.n)

    @classmethod
    def from_model(cls, mmr: 'MMRModel') -> 'MMRVDC':  # noqa: F821
        """From :class:`mmr_control.model.MMRModel` (A's URDF; ``J_v`` from its ``S(q)``)."""
        from mmr_description import ACTUATED_JOINTS, GRASP_FRAME

        model = mmr.model
        root = model.getJointId('root_joint')
        tree = VDCTree.from_pinocchio(model, root).reordered(ACTUATED_JOINTS)
        q0 = mmr.configuration(np.zeros(3), np.zeros(len(ACTUATED_JOINTS)))
        S = mmr.velocity_map(q0, 'wheels')
        base = mmr.base_v_indices
        J_v = np.zeros((6, 2))
        J_v[[0, 1, 5]] = S[base][:, :2]
        fr = model.frames[model.getFrameId(GRASP_FRAME)]
        jname = model.names[fr.parentJoint]
        return cls(
            tree, J_v, ACTUATED_JOINTS, jname, (fr.placement.rotation, fr.placement.translation)
        )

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
        """Required joint torques (4.21)-(4.24) of wheels and arm, in ``joint_order``.

        Parameters
        ----------
        q, qd, qd_r, qdd_r : (n,) arrays
            Joint angles [rad], rates [rad/s], required rates [rad/s] and their derivatives
            [rad/s²] in ``joint_order`` (wheels first).
        theta : (n + 1, 13) array
            θ (or θ̂) of the platform (row 0) then of the bodies of ``joint_order``.
        gains : (n + 1, 6) array, optional
            ``K`` diagonals, same row order.
        theta_a : (n, 4) array, optional
        gains_a : (n,) array, optional
        grasp_wrench : (6,) array, optional
            ``^{T_ie}F`` (4.20): the wrench the end-effector exerts on the object, in {T_ie}.
        R0 : (3, 3) array, optional
            Platform orientation in the world (gravity only; identity for a level floor).

        Returns
        -------
        (n,) array
            Torques [N·m] in ``joint_order`` (``self.tau``, overwritten by the next call).
        """
        t, perm = self.tree, self._perm
        for src, dst, what in (
            (q, self._q, 'joint angles q'),
            (qd, self._qd, 'joint rates qd'),
            (qd_r, self._qdr, 'required joint rates qd_r'),
            (qdd_r, self._qddr, 'required joint accelerations qdd_r'),
        ):
            src = np.asarray(src, dtype=float)
            if src.shape != (self.n,):
                raise ValueError(
                    f'{what} has shape {src.shape}, expected ({self.n},) for {self.joint_order}'
                )
            dst[perm] = src
        theta = np.asarray(theta, dtype=float)
        if theta.shape != (self.n + 1, 13):
            raise ValueError(
                f'theta has shape {theta.shape}, expected ({self.n + 1}, 13): platform and '
                f'{self.joint_order}'
            )
        K, ta, ga = gains, theta_a, gains_a
        if not self._identity:
            th = np.empty_like(theta)
            th[0] = theta[0]
            th[perm + 1] = theta[1:]
            theta = th
            if gains is not None:
                K = np.empty((self.n + 1, 6))
                K[0] = gains[0]
                K[perm + 1] = gains[1:]
            if theta_a is not None:
                ta = np.empty((self.n, 4))
                ta[perm] = theta_a
            if gains_a is not None:
                ga = np.empty(self.n)
                ga[perm] = gains_a
        w = self._wheels
        V0 = self.J_v @ self._qd[w]
        Vr0 = self.J_v @ self._qdr[w]
        dVr0 = self.J_v @ self._qddr[w]  # J_v is constant in {v}
        wrenches = None
        if grasp_wrench is not None:
            wrenches = {self._gb: self.U_grasp @ np.asarray(grasp_wrench, dtype=float)}
        tau_tree = t.evaluate(
            self._q,
            self._qd,
            self._qdr,
            self._qddr,
            theta,
            K,
            ta,
            ga,
            wrenches,
            V0,
            Vr0,
            dVr0,
            R0,
            gravity,
        )
        tau_tree[w] += self.J_v.T @ t.F[0]  # platform wrench to the wheel motors (4.22)-(4.24)
        self.tau[:] = tau_tree[perm]
        return self.tau

    def true_theta(self) -> np.ndarray:
        """θ (n + 1, 13) of the platform and of the bodies in ``joint_order``."""
        th = self.tree.true_theta()
        out = np.empty_like(th)
        out[0] = th[0]
        out[1:] = th[self._perm + 1]
        return out


def wheel_map_from_geometry(
    positions: np.ndarray, axes: np.ndarray, radii: np.ndarray
) -> np.ndarray:
    """No-slip map ``J_v`` (6, 2) of a two-wheel differential platform, (3.2)-(3.3).

    Rolling without slip of wheel k: the velocity of its ground contact point
    ``c_k = p_k - r_k e_z`` is zero, ``v + ω e_z × c_k + q̇_k a_k × (c_k - p_k) = 0`` (x, y).

    Parameters
    ----------
    positions : (2, 3) array
        Wheel centres (joint origins) in the platform frame [m]; the platform z axis is vertical.
    axes : (2, 3) array
        Unit wheel axes in the platform frame.
    radii : (2,) array
        Wheel radii [m].

    Returns
    -------
    (6, 2) array
        Platform twist ``[v_x, v_y, 0, 0, 0, ω]`` per unit wheel rate.

    Raises
    ------
    ValueError
        If the no-slip equations are inconsistent (wheels not coaxial, axes not horizontal).
    """
    A = np.zeros((4, 3))
    B = np.zeros((4, 2))
    for k in range(2):
        c = positions[k] - np.array([0.0, 0.0, radii[k]])
        A[2 * k] = [1.0, 0.0, -c[1]]
        A[2 * k + 1] = [0.0, 1.0, c[0]]
        B[2 * k : 2 * k + 2, k] = cross(axes[k], c - positions[k])[:2]
    X, *_ = np.linalg.lstsq(A, -B, rcond=None)
    if np.abs(A @ X + B).max() > 1e-9 or np.linalg.matrix_rank(X) < 2:
        raise ValueError(
            'wheel_map_from_geometry: the rolling-without-slip constraints of the two wheels are '
            'inconsistent (wheels must be coaxial with horizontal axes)'
        )
    J = np.zeros((6, 2))
    J[[0, 1, 5]] = X
    return J
