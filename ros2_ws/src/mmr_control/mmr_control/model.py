# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Pinocchio model of one mobile manipulator (MMR): frames, nonholonomic reduction, Jacobians.

The model is built once from the URDF of :mod:`mmr_description` with a planar root joint for the
platform. Layouts (see ``docs/models.md``):

* pinocchio configuration ``q`` (nq = 12): planar root ``(x, y, cos φ, sin φ)``, every continuous
  wheel joint ``(cos θ, sin θ)``, every revolute arm joint ``q_j``; the slots are found by joint
  name, never assumed. :meth:`MMRModel.configuration` builds ``q`` from ``(x, y, φ)`` and the six
  actuated joint angles in :data:`mmr_description.ACTUATED_JOINTS` order.
* pinocchio velocity ``v`` (nv = 9): planar root ``(v_x, v_y, ω)`` in the platform frame {v}
  (body velocity), then one rate per joint.
* reduced velocity ``η`` (6): ``eta='wheels'`` (default) is the actuated joint rates
  ``(q̇_wR, q̇_wL, q̇_1..q̇_4)`` of (4.9) and of the topics; ``eta='unicycle'`` is
  ``(v, ω, q̇_1..q̇_4)``, i.e. ``η = [ϑ_v, q̇_a]`` of (2.8) with ϑ_v = (v, ω) of (3.1).

No rclpy here: arrays in, arrays out.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from mmr_description import (
    ACTUATED_JOINTS,
    ARM_JOINTS,
    BASE_LINK,
    GRASP_FRAME,
    LINKS,
    WHEEL_JOINTS,
    robot_urdf,
)

ETA_LAYOUTS: tuple[str, ...] = ('wheels', 'unicycle')
"""Layouts of the reduced velocity η accepted by every ``eta=`` argument."""

VDC_FRAMES: dict[str, str] = {
    'v': BASE_LINK,
    'B_wR': 'wheel_right',
    'B_wL': 'wheel_left',
    'B_1': 'link_1',
    'B_2': 'link_2',
    'B_3': 'link_3',
    'B_4': 'link_4',
    'T_ie': GRASP_FRAME,
}
"""Thesis symbol (Fig. 4.3) → URDF frame name. :meth:`MMRModel.frame_placement` takes either."""

_GROUND_TOL = 1e-9


def _inertia_of(link: ET.Element) -> tuple[float, np.ndarray] | None:
    inertial = link.find('inertial')
    if inertial is None:
        return None
    mass_el = inertial.find('mass')
    inertia_el = inertial.find('inertia')
    mass = float(mass_el.get('value')) if mass_el is not None else 0.0
    a = {k: float(v) for k, v in inertia_el.attrib.items()} if inertia_el is not None else {}
    g = a.get
    inertia = np.array(
        [
            [g('ixx', 0.0), g('ixy', 0.0), g('ixz', 0.0)],
            [g('ixy', 0.0), g('iyy', 0.0), g('iyz', 0.0)],
            [g('ixz', 0.0), g('iyz', 0.0), g('izz', 0.0)],
        ]
    )
    return mass, inertia


def _check_link_inertias(root: ET.Element) -> None:
    """Every massive link has a positive-definite inertia obeying the triangle inequality."""
    for link in root.iter('link'):
        name = link.get('name')
        got = _inertia_of(link)
        if got is None:
            continue
        mass, inertia = got
        if mass < 0.0:
            raise ValueError(f'link {name!r} has a negative mass {mass} kg')
        ev = np.linalg.eigvalsh(inertia)
        if mass == 0.0:
            if np.any(np.abs(inertia) > 0.0):
                raise ValueError(f'link {name!r} is massless but has a non-zero inertia')
            continue
        if ev.min() <= 0.0:
            raise ValueError(
                f'link {name!r} has an inertia that is not positive definite '
                f'(principal moments {ev.tolist()} kg*m^2)'
            )
        if 2.0 * ev.max() > ev.sum() * (1.0 + 1e-12):
            raise ValueError(
                f'link {name!r} has principal moments {ev.tolist()} kg*m^2 that violate the '
                'triangle inequality (no rigid body has them)'
            )


class MMRModel:
    """Kinematic and inertial model of one MMR, built once from its URDF.

    Parameters
    ----------
    urdf_xml : str
        Processed URDF (e.g. :func:`mmr_description.robot_urdf`), unprefixed names.

    Raises
    ------
    ValueError
        If the URDF lacks the grasp frame, the base link or an actuated joint, if a link's
        inertia is not physically valid, or if the wheels do not form a differential drive whose
        axle passes through the base-link origin on the ground.

    Notes
    -----
    One :class:`pinocchio.Data` lives in ``self.data``; use one ``MMRModel`` per thread.
    """

    def __init__(self, urdf_xml: str) -> None:
        root = ET.fromstring(urdf_xml)
        _check_link_inertias(root)
        links = {e.get('name'): e for e in root.iter('link')}
        joints = {e.get('name'): e for e in root.iter('joint')}
        if GRASP_FRAME not in links:
            raise ValueError(f'the URDF has no grasp frame {GRASP_FRAME!r} (a link of that name)')
        if BASE_LINK not in links:
            raise ValueError(f'the URDF has no platform link {BASE_LINK!r}')
        for name in ACTUATED_JOINTS:
            if name not in joints:
                raise ValueError(f'the URDF has no actuated joint {name!r}')

        self.model: pin.Model = pin.buildModelFromXML(urdf_xml, pin.JointModelPlanar())
        self.data: pin.Data = self.model.createData()
        self.nq: int = self.model.nq
        self.nv: int = self.model.nv
        self._root = self.model.getJointId('root_joint')
        self._jid = {n: self.model.getJointId(n) for n in ACTUATED_JOINTS}
        self._q_idx = {n: self.model.joints[j].idx_q for n, j in self._jid.items()}
        self._q_len = {n: self.model.joints[j].nq for n, j in self._jid.items()}
        self.actuated_v_indices: np.ndarray = np.array(
            [self.model.joints[self._jid[n]].idx_v for n in ACTUATED_JOINTS]
        )
        """Indices (6,) of the actuated joint rates in pinocchio ``v``, ACTUATED_JOINTS order."""
        self.base_v_indices: np.ndarray = np.arange(3) + self.model.joints[self._root].idx_v
        """Indices (3,) of the planar root velocity ``(v_x, v_y, ω)`` in pinocchio ``v``."""
        self._grasp_id = self.model.getFrameId(GRASP_FRAME)
        self._init_wheels(links, joints)
        # Precomputed for the control period (configuration, velocity_map, grasp Jacobian).
        self._q_neutral = pin.neutral(self.model)
        self._iq_root = self.model.joints[self._root].idx_q
        two = [k for k, n in enumerate(ACTUATED_JOINTS) if self._q_len[n] == 2]
        one = [k for k, n in enumerate(ACTUATED_JOINTS) if self._q_len[n] != 2]
        self._k_two = np.array(two, dtype=int)  # actuated joints stored as (cos, sin)
        self._iq_cos = np.array([self._q_idx[ACTUATED_JOINTS[k]] for k in two], dtype=int)
        self._iq_sin = self._iq_cos + 1
        self._k_one = np.array(one, dtype=int)  # actuated joints stored as the angle
        self._iq_one = np.array([self._q_idx[ACTUATED_JOINTS[k]] for k in one], dtype=int)
        self._S = {eta: self._velocity_map(eta) for eta in ETA_LAYOUTS}

    @classmethod
    def from_parameter_set(cls, params: str = 'thesis_sim') -> MMRModel:
        """Model of the MMR of a parameter set of :mod:`mmr_description`."""
        return cls(robot_urdf(params))

    # ------------------------------------------------------------------ wheels, (3.1)-(3.3)
    def _init_wheels(self, links: dict, joints: dict) -> None:
        radius, lateral, sign = [], [], []
        for name in WHEEL_JOINTS:
            jid = self._jid[name]
            if self.model.parents[jid] != self._root:
                raise ValueError(f'wheel joint {name!r} is not attached to {BASE_LINK!r}')
            M = self.model.jointPlacements[jid]
            # URDF joint axes are the child frame's z in this description; read the axis anyway.
            axis_el = joints[name].find('axis')
            axis = np.array(
                [float(x) for x in axis_el.get('xyz').split()] if axis_el is not None else [1, 0, 0]
            )
            a = M.rotation @ (axis / np.linalg.norm(axis))
            if abs(abs(a[1]) - 1.0) > 1e-9:
                raise ValueError(
                    f'wheel joint {name!r} turns about {a.round(6).tolist()} in {BASE_LINK!r}, '
                    'not about the lateral y axis of a differential drive'
                )
            p = M.translation
            if abs(p[0]) > 1e-9:
                raise ValueError(
                    f'wheel joint {name!r} sits {p[0]} m ahead of the {BASE_LINK!r} origin: the '
                    'platform frame must lie on the driven-wheel axle (no-side-slip (3.3))'
                )
            child = joints[name].find('child').get('link')
            cyl = links[child].find('collision/geometry/cylinder')
            if cyl is None:
                raise ValueError(f'wheel link {child!r} has no collision cylinder (its radius)')
            r = float(cyl.get('radius'))
            if abs(r - p[2]) > _GROUND_TOL:
                raise ValueError(
                    f'wheel link {child!r}: radius {r} m differs from its axle height {p[2]} m '
                    f'above the {BASE_LINK!r} origin (which must lie on the ground)'
                )
            radius.append(r)
            lateral.append(p[1])
            sign.append(np.sign(a[1]))
        self.wheel_radii: np.ndarray = np.array(radius)
        """Radii (2,) [m] of the right and left wheels, from the URDF."""
        self.wheel_lateral: np.ndarray = np.array(lateral)
        """Lateral positions (2,) [m] of the right and left wheels in the platform frame."""
        self._wheel_sign = np.array(sign)
        if not lateral[0] < 0.0 < lateral[1]:
            raise ValueError(
                f'{WHEEL_JOINTS[0]!r} must be on the right (y < 0) and {WHEEL_JOINTS[1]!r} on the '
                f'left (y > 0); got y = {lateral}'
            )
        # Rolling without slip of wheel w at lateral position y_w: s_w r_w q̇_w = v - y_w ω.
        self._w_from_u = np.diag(1.0 / (self._wheel_sign * self.wheel_radii)) @ np.array(
            [[1.0, -lateral[0]], [1.0, -lateral[1]]]
        )
        self._u_from_w = np.linalg.inv(self._w_from_u)

    @property
    def wheel_radius(self) -> float:
        """Wheel radius r [m] of (3.2) (both wheels; the right one if they differ)."""
        return float(self.wheel_radii[0])

    @property
    def half_track(self) -> float:
        """Half the distance between the driven wheels, L/2 of (3.2) [m]."""
        return float(0.5 * (self.wheel_lateral[1] - self.wheel_lateral[0]))

    def wheel_rates_to_unicycle(self, qd_wheels: ArrayLike) -> np.ndarray:
        """Platform forward speed and yaw rate from the wheel rates, inverse of (3.2).

        Parameters
        ----------
        qd_wheels : array_like, shape (2,)
            ``(q̇_wR, q̇_wL)`` [rad/s].

        Returns
        -------
        numpy.ndarray, shape (2,)
            ``(v [m/s], ω [rad/s])``.
        """
        return self._u_from_w @ np.asarray(qd_wheels, dtype=float)

    def unicycle_to_wheel_rates(self, v_omega: ArrayLike) -> np.ndarray:
        """Wheel rates ``(q̇_wR, q̇_wL)`` [rad/s] from ``(v [m/s], ω [rad/s])``, (3.2).

        .. math:: \\dot q_R = (v + \\tfrac{L}{2} \\omega)/r, \\quad
                  \\dot q_L = (v - \\tfrac{L}{2} \\omega)/r
        """
        return self._w_from_u @ np.asarray(v_omega, dtype=float)

    @staticmethod
    def constraint_matrix(base_xyphi: ArrayLike) -> np.ndarray:
        """A(q_v) of (2.4)/(3.3), shape (1, 3): ``A q̇_v = 0`` with ``q̇_v = (ẋ, ẏ, φ̇)``.

        .. math:: \\dot y \\cos\\varphi - \\dot x \\sin\\varphi = 0
        """
        phi = float(np.asarray(base_xyphi, dtype=float)[2])
        return np.array([[-np.sin(phi), np.cos(phi), 0.0]])

    @staticmethod
    def null_space_basis(base_xyphi: ArrayLike) -> np.ndarray:
        """R(q_v) of (2.5)-(2.6), shape (3, 2): ``q̇_v = R ϑ_v`` with ϑ_v = (v, ω), (3.1).

        Its columns span the null space of :meth:`constraint_matrix` (``A R = 0``, (2.5)).
        """
        phi = float(np.asarray(base_xyphi, dtype=float)[2])
        return np.array([[np.cos(phi), 0.0], [np.sin(phi), 0.0], [0.0, 1.0]])

    # ------------------------------------------------------------------ configurations
    def check_configuration(self, q: ArrayLike) -> np.ndarray:
        """``q`` as a float array of shape (nq,); ValueError naming both lengths otherwise."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise ValueError(
                f'configuration q has shape {q.shape}, expected ({self.nq},) (pinocchio layout: '
                'planar root (x, y, cos, sin), wheels (cos, sin), arm joints)'
            )
        return q

    def _check_vec(self, x: ArrayLike, n: int, what: str) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape != (n,):
            raise ValueError(f'{what} has shape {x.shape}, expected ({n},)')
        return x

    def configuration(self, base_xyphi: ArrayLike, q_joints: ArrayLike) -> np.ndarray:
        """Pinocchio ``q`` (nq,) from the platform pose and the actuated joint angles.

        Parameters
        ----------
        base_xyphi : array_like, shape (3,)
            Platform pose ``(x [m], y [m], φ [rad])`` of {v} in the world.
        q_joints : array_like, shape (6,)
            Joint angles [rad] in :data:`mmr_description.ACTUATED_JOINTS` order (wheels, arm).
        """
        b = self._check_vec(base_xyphi, 3, 'base pose (x, y, phi)')
        qj = self._check_vec(q_joints, len(ACTUATED_JOINTS), 'actuated joint angles')
        q = self._q_neutral.copy()
        iq = self._iq_root
        q[iq : iq + 4] = [b[0], b[1], np.cos(b[2]), np.sin(b[2])]
        two = qj[self._k_two]
        q[self._iq_cos] = np.cos(two)
        q[self._iq_sin] = np.sin(two)
        q[self._iq_one] = qj[self._k_one]
        return q

    def split_configuration(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Inverse of :meth:`configuration`: ``(base_xyphi (3,), q_joints (6,))``.

        Wheel angles come back in (-π, π].
        """
        q = self.check_configuration(q)
        iq = self.model.joints[self._root].idx_q
        base = np.array([q[iq], q[iq + 1], np.arctan2(q[iq + 3], q[iq + 2])])
        qj = np.empty(len(ACTUATED_JOINTS))
        for k, name in enumerate(ACTUATED_JOINTS):
            i = self._q_idx[name]
            qj[k] = np.arctan2(q[i + 1], q[i]) if self._q_len[name] == 2 else q[i]
        return base, qj

    # ------------------------------------------------------------------ frames
    def frame_id(self, name: str) -> int:
        """Pinocchio frame id of a URDF frame name or a thesis symbol of :data:`VDC_FRAMES`."""
        urdf_name = VDC_FRAMES.get(name, name)
        if not self.model.existFrame(urdf_name):
            raise ValueError(
                f'no frame {name!r} in the model: use a link name '
                f'({", ".join((*LINKS, GRASP_FRAME))}) or a symbol ({", ".join(VDC_FRAMES)})'
            )
        return self.model.getFrameId(urdf_name)

    def frame_placement(self, name: str, q: ArrayLike) -> pin.SE3:
        """World placement ``oMf`` of a frame at configuration ``q`` (forward kinematics).

        Parameters
        ----------
        name : str
            URDF frame (``base_link``, ``wheel_right``, ``link_3``, ``grasp`` …) or a thesis
            symbol (``v``, ``B_wR``, ``B_1`` … ``T_ie``).
        q : array_like, shape (nq,)
        """
        fid = self.frame_id(name)
        pin.framesForwardKinematics(self.model, self.data, self.check_configuration(q))
        return self.data.oMf[fid].copy()

    def frame_placements(self, q: ArrayLike) -> dict[str, pin.SE3]:
        """World placements of every VDC frame, keyed by thesis symbol of :data:`VDC_FRAMES`."""
        pin.framesForwardKinematics(self.model, self.data, self.check_configuration(q))
        return {s: self.data.oMf[self.model.getFrameId(n)].copy() for s, n in VDC_FRAMES.items()}

    # ------------------------------------------------------------------ velocities
    def _check_eta(self, eta: str) -> None:
        if eta not in ETA_LAYOUTS:
            raise ValueError(
                f'unknown eta layout {eta!r}: valid layouts are {", ".join(ETA_LAYOUTS)}'
            )

    def velocity_map(self, q: ArrayLike, eta: str = 'wheels') -> np.ndarray:
        """S(q) of (3.11) extended to the arm: pinocchio ``v = S(q) η``, shape (nv, 6).

        The platform block enforces no side slip (3.3) at the axle midpoint (``v_y = 0`` in {v})
        and rolling without slip of both wheels (3.2); the arm block is the identity. In
        pinocchio's body-frame root velocity the map does not depend on ``q`` (``q`` is checked
        for length only); in world coordinates the platform block is R(q) of (2.6), see
        :meth:`null_space_basis`.

        Parameters
        ----------
        q : array_like, shape (nq,)
        eta : {'wheels', 'unicycle'}
            Layout of η (module docstring).
        """
        self.check_configuration(q)
        self._check_eta(eta)
        return self._S[eta].copy()

    def _velocity_map(self, eta: str) -> np.ndarray:
        """S of :meth:`velocity_map` (constant in the body-frame planar root), built once."""
        S = np.zeros((self.nv, 6))
        if eta == 'wheels':
            u_from_eta = np.hstack([self._u_from_w, np.zeros((2, 4))])
            w_from_eta = np.hstack([np.eye(2), np.zeros((2, 4))])
        else:
            u_from_eta = np.hstack([np.eye(2), np.zeros((2, 4))])
            w_from_eta = np.hstack([self._w_from_u, np.zeros((2, 4))])
        S[self.base_v_indices[0]] = u_from_eta[0]  # v_x = v
        S[self.base_v_indices[2]] = u_from_eta[1]  # ω
        S[self.actuated_v_indices[:2]] = w_from_eta
        S[self.actuated_v_indices[2:], 2:] = np.eye(4)
        return S

    def eta_from_joint_rates(self, qd_joints: ArrayLike, eta: str = 'wheels') -> np.ndarray:
        """η (6,) from the actuated joint rates (6,) [rad/s] (ACTUATED_JOINTS order)."""
        qd = self._check_vec(qd_joints, len(ACTUATED_JOINTS), 'actuated joint rates')
        self._check_eta(eta)
        if eta == 'wheels':
            return qd.copy()
        return np.concatenate([self.wheel_rates_to_unicycle(qd[:2]), qd[2:]])

    # ------------------------------------------------------------------ Jacobians, (4.9)
    def frame_jacobian(self, name: str, q: ArrayLike) -> np.ndarray:
        """Body Jacobian (6, nv) of a frame: its twist ``[v; ω]`` in itself from pinocchio ``v``.

        This is pinocchio's ``LOCAL`` frame Jacobian (linear first, as in the VDC convention).
        """
        fid = self.frame_id(name)
        q = self.check_configuration(q)
        return pin.computeFrameJacobian(self.model, self.data, q, fid, pin.LOCAL)

    def frame_jacobian_eta(self, name: str, q: ArrayLike, eta: str = 'wheels') -> np.ndarray:
        """Jacobian (6, 6) from η to a frame's body twist, ``V_f = J_f S(q) η``; (4.9) per frame.

        Stacking it over the frames {v}, {B_wR}, {B_wL}, {B_1}..{B_m} gives J_in of (4.9).
        """
        return self.frame_jacobian(name, q) @ self.velocity_map(q, eta)

    def grasp_jacobian_eta(self, q: ArrayLike, eta: str = 'wheels') -> np.ndarray:
        """Grasp Jacobian J_iq of (4.9) (J_ie of (7.13)), shape (6, 6).

        .. math:: {}^{T_{ie}}V = J(q)\\, \\eta

        with the grasp twist ``[v; ω]`` [m/s, rad/s] expressed in the grasp frame {T_ie}.
        Square and invertible away from singularities (Remark 7.1: non-redundant MMR).
        """
        q = self.check_configuration(q)
        self._check_eta(eta)
        J = pin.computeFrameJacobian(self.model, self.data, q, self._grasp_id, pin.LOCAL)
        return J @ self._S[eta]

    def grasp_kinematics(
        self, q: ArrayLike, eta: ArrayLike, eps: float
    ) -> tuple[np.ndarray, np.ndarray, pin.SE3]:
        """J (6, 6) of :meth:`grasp_jacobian_eta`, ``J̇ = (J(q ⊕ ε S η) − J(q)) / ε`` along the
        motion η (joint rates, 'wheels' layout) and the grasp's world placement ``oMf``: what a
        control period needs, with ``q`` checked once."""
        q = self.check_configuration(q)
        m, d, fid, S = self.model, self.data, self._grasp_id, self._S['wheels']
        pin.forwardKinematics(m, d, q)
        oMf = pin.updateFramePlacement(m, d, fid).copy()
        J = pin.computeFrameJacobian(m, d, q, fid, pin.LOCAL) @ S
        q_eps = pin.integrate(m, q, (S @ np.asarray(eta, dtype=float)) * eps)
        J_eps = pin.computeFrameJacobian(m, d, q_eps, fid, pin.LOCAL) @ S
        return J, (J_eps - J) / eps, oMf

    def grasp_jacobian_and_placement(
        self, q: ArrayLike, eta: str = 'wheels'
    ) -> tuple[np.ndarray, pin.SE3]:
        """:meth:`grasp_jacobian_eta` and the grasp frame's world placement ``oMf`` (the values
        of :meth:`frame_placement` ``('grasp', q)``), with the joint placements only."""
        q = self.check_configuration(q)
        pin.forwardKinematics(self.model, self.data, q)
        oMf = pin.updateFramePlacement(self.model, self.data, self._grasp_id).copy()
        return self.grasp_jacobian_eta(q, eta), oMf

    # ------------------------------------------------------------------ inverse kinematics
    def solve_grasp_configuration(
        self,
        T_world_grasp: pin.SE3,
        q_arm_guess: ArrayLike,
        heading: float | None = None,
        tol: float = 1e-10,
        max_iter: int = 200,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Platform pose and arm angles putting the grasp frame exactly at a world pose.

        The planar base (x, y, φ) and the 4 arm joints give 7 unknowns for 6 equations: with
        ``heading=None`` the solution nearest (damped least squares) to the start is returned;
        the start places the platform so that ``q_arm_guess`` alone reaches the target (exact
        when the target is reachable with those angles). With ``heading`` given, φ is fixed.

        Parameters
        ----------
        T_world_grasp : pinocchio.SE3
            Desired world placement of the grasp frame {T_ie}.
        q_arm_guess : array_like, shape (4,)
            Start for ``joint_1..joint_4`` [rad].
        heading : float, optional
            Fixed platform heading φ [rad].
        tol : float
            Bound on the norm of the SE(3) log error [m, rad].
        max_iter : int
            Iteration limit.

        Returns
        -------
        base_xyphi : numpy.ndarray, shape (3,)
        q_arm : numpy.ndarray, shape (4,)
            Wrapped to (-π, π].

        Raises
        ------
        ValueError
            If the pose is not reached (the residual is given) or a joint limit is violated.
        """
        q_arm_guess = self._check_vec(q_arm_guess, len(ARM_JOINTS), 'arm joint guess')
        T = pin.SE3(T_world_grasp)
        # Grasp relative to the platform for the guessed arm angles.
        q0 = self.configuration([0.0, 0.0, 0.0], np.concatenate([[0.0, 0.0], q_arm_guess]))
        bMg = self.frame_placement(GRASP_FRAME, q0)
        oMb = T * bMg.inverse()
        phi0 = np.arctan2(oMb.rotation[1, 0], oMb.rotation[0, 0]) if heading is None else heading
        q = self.configuration(
            [oMb.translation[0], oMb.translation[1], phi0],
            np.concatenate([[0.0, 0.0], q_arm_guess]),
        )
        cols = [self.base_v_indices[0], self.base_v_indices[1]]
        if heading is None:
            cols.append(self.base_v_indices[2])
        cols += list(self.actuated_v_indices[2:])
        damping = 1e-12
        err = np.full(6, np.inf)
        for _ in range(max_iter):
            pin.framesForwardKinematics(self.model, self.data, q)
            dMf = T.actInv(self.data.oMf[self._grasp_id])
            err = pin.log6(dMf).vector
            if np.linalg.norm(err) < tol:
                break
            J = pin.computeFrameJacobian(self.model, self.data, q, self._grasp_id, pin.LOCAL)
            J = pin.Jlog6(dMf) @ J[:, cols]
            dv = -J.T @ np.linalg.solve(J @ J.T + damping * np.eye(6), err)
            v = np.zeros(self.nv)
            v[cols] = dv
            q = pin.integrate(self.model, q, v)
        residual = float(np.linalg.norm(err))
        if residual >= tol:
            raise ValueError(
                f'grasp pose unreachable: residual {residual:.3e} (SE(3) log norm [m, rad]) after '
                f'{max_iter} iterations, target translation {T.translation.round(4).tolist()}'
            )
        base, qj = self.split_configuration(q)
        q_arm = np.mod(qj[2:] + np.pi, 2.0 * np.pi) - np.pi
        lo = np.array([self.model.lowerPositionLimit[self._q_idx[n]] for n in ARM_JOINTS])
        hi = np.array([self.model.upperPositionLimit[self._q_idx[n]] for n in ARM_JOINTS])
        for name, x, a, b in zip(ARM_JOINTS, q_arm, lo, hi, strict=True):
            if not a <= x <= b:
                raise ValueError(
                    f'grasp pose reached only with {name} = {x:.4f} rad outside its limits '
                    f'[{a:.4f}, {b:.4f}]'
                )
        return base, q_arm

    # ------------------------------------------------------------------ inertial parameters
    def body_inertia(self, name: str) -> pin.Inertia:
        """Spatial inertia (mass, CoM, rotational inertia about the CoM) of a body in its frame.

        ``name`` is a link of :data:`mmr_description.LINKS` or a thesis symbol (``v``, ``B_wR``,
        ``B_1`` …). The inertia is expressed in that link's frame (the VDC frame B_j) and includes
        any link fixed to it (only the massless grasp frame here).
        """
        urdf_name = VDC_FRAMES.get(name, name)
        if urdf_name not in LINKS:
            raise ValueError(f'no body {name!r}: bodies are {", ".join(LINKS)}')
        frame = self.model.frames[self.model.getFrameId(urdf_name, pin.BODY)]
        if not frame.placement.isIdentity():
            raise ValueError(f'body {name!r} is not the frame of its joint')
        return pin.Inertia(self.model.inertias[frame.parentJoint])

    def body_inertias(self) -> dict[str, pin.Inertia]:
        """:meth:`body_inertia` of every link, keyed by link name (LINKS order)."""
        return {n: self.body_inertia(n) for n in LINKS}


__all__ = ['ETA_LAYOUTS', 'MMRModel', 'VDC_FRAMES']
