# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The PyBullet world: N torque-driven mobile manipulators rigidly grasping one object.

Pure core: no rclpy. One ``BulletClient`` per :class:`SimWorld`, DIRECT unless ``gui=True``.

Conventions (docs/sim.md):

- Poses are (position [m], quaternion x y z w). Twists are body twists [linear; angular] of a
  frame expressed in that frame (thesis (4.1)), shape (6,).
- PyBullet reports a body's *inertial* frame; every pose and twist here is of the URDF link
  frame, converted through the link's local inertial frame.
- ``ee_wrench[i]`` is the wrench the end-effector of robot i exerts ON the object,
  ^{T_ic}F = [force [N]; torque about the grasp origin [N.m]] in the grasp frame {T_ic}.
- A rejected command (NaN/inf, wrong length, unknown or missing joint names) is never applied:
  the robot gets zero torque until its next valid command. A missed control period
  (:meth:`SimWorld.miss`) also applies zero torque.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pybullet as pb
import pybullet_data
from pybullet_utils import bullet_client

from mmr_control.rotations import matrix_to_quat, rotation_angle
from mmr_sim.actuation import RobotMotors
from mmr_sim.config import RobotConfig, WorldConfig

#: Start of the grasp solver when a robot gives no ``q_arm_guess``: elbow up, wrist down [rad].
DEFAULT_Q_ARM_GUESS = (0.0, 0.6, -1.4, 0.8)
#: URDF inertias as written (not from the collision shapes); wheels as true cylinders (by default
#: PyBullet makes a polygonal convex hull of a URDF cylinder, with a 1 mm margin: a bumpy wheel).
_URDF_FLAGS = pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_USE_IMPLICIT_CYLINDER
#: Mass given to URDF links without an <inertial> (Bullet would give them 1 kg) [kg].
_MASSLESS = 0.0


# --- small SE(3) helpers (numpy; quaternions x y z w as PyBullet) ------------------------------
# The world's quaternion <-> matrix and Euler conversions are PyBullet's own, so what the
# physics is given is exactly what it computes with.
def quat_to_matrix(q: Sequence[float]) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion (x, y, z, w), as PyBullet computes it."""
    return np.array(pb.getMatrixFromQuaternion(q)).reshape(3, 3)


def rpy_to_quat(rpy: Sequence[float]) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of URDF roll-pitch-yaw angles [rad], as PyBullet computes it."""
    return tuple(pb.getQuaternionFromEuler(rpy))


def _homog(p: Sequence[float], q: Sequence[float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(q)
    T[:3, 3] = p
    return T


def _pq(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position (3,) and quaternion (x, y, z, w) (4,) of a homogeneous transform."""
    return T[:3, 3].copy(), matrix_to_quat(T[:3, :3])


def _inv(T: np.ndarray) -> np.ndarray:
    Ti = np.eye(4)
    Ti[:3, :3] = T[:3, :3].T
    Ti[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return Ti


# --- the description package (mmr_description) ------------------------------------------------
@dataclass(frozen=True)
class Description:
    """What the sim needs from ``mmr_description``: URDF paths and frame/joint names."""

    robot_urdf: Path
    object_urdf: Path
    actuated_joints: tuple[str, ...]
    grasp_frame: str
    base_link: str
    #: The plant's motors by joint name (mmr_description.actuators); empty: ideal actuators.
    actuators: Mapping = field(default_factory=dict)

    @classmethod
    def load(cls, params: str) -> Description:
        """The description of parameter set ``params`` ('thesis_sim' or 'mob_ets')."""
        import mmr_description as d
        from mmr_description.actuators import actuators

        if params not in d.PARAMETER_SETS:
            raise ValueError(
                f'params: unknown parameter set {params!r}; known: {tuple(d.PARAMETER_SETS)}'
            )
        return cls(
            robot_urdf=Path(d.urdf_file('robot', params)),
            object_urdf=Path(d.urdf_file('object', params)),
            actuated_joints=tuple(d.ACTUATED_JOINTS),
            grasp_frame=d.GRASP_FRAME,
            base_link=d.BASE_LINK,
            actuators=actuators(params),
        )


# --- results -----------------------------------------------------------------------------------
@dataclass
class RobotState:
    """Measured state of one robot after a control period."""

    q: np.ndarray  #: (n,) actuated joint positions [rad], ACTUATED_JOINTS order
    dq: np.ndarray  #: (n,) joint velocities [rad/s]
    tau: np.ndarray  #: (n,) the command held over the last period, after the clamp [N.m]
    base_position: np.ndarray  #: (3,) platform frame origin in world [m]
    base_orientation: np.ndarray  #: (4,) quaternion x y z w of the platform frame
    base_twist: np.ndarray  #: (6,) platform body twist [m/s; rad/s] in the platform frame
    grasp_position: np.ndarray  #: (3,) grasp frame origin in world [m]
    grasp_orientation: np.ndarray  #: (4,) quaternion of the grasp frame
    ee_wrench: np.ndarray  #: (6,) wrench the EE exerts on the object, in {T_ic} [N; N.m]
    #: (w,) normal force of the ground on each driven wheel, at the last physics step [N]
    wheel_load: np.ndarray = field(default_factory=lambda: np.zeros(0))


@dataclass
class WorldState:
    """Measured state of the whole world after a control period."""

    step: int  #: control periods simulated [-]
    time: float  #: sim time [s]
    robots: list[RobotState]
    object_position: np.ndarray | None  #: (3,) object frame origin in world [m]
    object_orientation: np.ndarray | None  #: (4,) quaternion of {O}
    object_twist: np.ndarray | None  #: (6,) object body twist in {O} [m/s; rad/s]
    grasp_error: float  #: max distance grasp frame -- attachment point, now [m]
    grasp_error_max: float  #: same, max since start [m]
    grasp_angle_error: float  #: max rotation angle grasp frame -- attachment, now [rad]


@dataclass
class _Robot:
    name: str
    body: int
    joints: list[int]  # pybullet joint indices of the actuated joints
    grasp_link: int
    limits: np.ndarray  # (n,) [N.m]
    tau: np.ndarray  # (n,) held torque command [N.m]
    constraint: int | None = None
    T_com_grasp: np.ndarray | None = None  # grasp frame in the grasp link's inertial frame
    T_o_attach: np.ndarray | None = None  # attachment frame in the object frame {O}
    raw_sum: np.ndarray | None = None  # constraint wrench on the EE, mean over the period
    clamped: int = 0
    rejected: int = 0
    missed: int = 0
    wheels: list[int] = field(default_factory=list)  # link indices of the driven wheels
    wheel_load_min: float = float('inf')  # smallest wheel normal force since the first step [N]
    motors: RobotMotors | None = None  # the plant's motors when the parameter set has them


class SimWorld:
    """N mobile manipulators, one object, rigid grasps; torque control of every actuated joint.

    Parameters
    ----------
    config : WorldConfig
        The world (see :meth:`WorldConfig.from_dict` and docs/sim.md).
    gui : bool
        Open the PyBullet GUI instead of DIRECT.
    description : Description, optional
        Override of the URDFs and names (default: ``Description.load(config.params)``).
    """

    def __init__(
        self, config: WorldConfig, gui: bool = False, description: Description | None = None
    ) -> None:
        self.config = config
        self.desc = description or Description.load(config.params)
        self._c = bullet_client.BulletClient(connection_mode=pb.GUI if gui else pb.DIRECT)
        c = self._c
        try:
            c.setAdditionalSearchPath(pybullet_data.getDataPath())
            c.setGravity(0.0, 0.0, config.gravity)
            c.setPhysicsEngineParameter(
                fixedTimeStep=config.physics_dt,
                numSubSteps=0,
                numSolverIterations=config.solver_iterations,
                deterministicOverlappingPairs=1,
            )
            self._ground = c.loadURDF('plane.urdf')
            c.changeDynamics(
                self._ground,
                -1,
                lateralFriction=config.friction.ground,
                rollingFriction=0.0,
                spinningFriction=0.0,
            )
            self._model = None
            self._base_inertial_inv: dict[int, np.ndarray] = {}
            self._massless_robot = _links_without_inertial(self.desc.robot_urdf)
            self._massless_object = _links_without_inertial(self.desc.object_urdf)
            self._object = None
            if config.object_pose is not None:
                self._object = c.loadURDF(str(self.desc.object_urdf), flags=_URDF_FLAGS)
                self._prepare_body(self._object, 'object', self._massless_object, is_object=True)
                p, q = config.object_pose[:3], rpy_to_quat(config.object_pose[3:])
                self._set_link_frame_pose(self._object, _homog(p, q))
                if config.object_twist is not None:
                    tw = config.object_twist
                    self._set_body_velocity(self._object, p, tw[:3], tw[3:])
            self.robots: list[_Robot] = [self._add_robot(rc) for rc in config.robots]
            self._known_names = set(self.desc.actuated_joints)
            self._index = {n: k for k, n in enumerate(self.desc.actuated_joints)}
            if self._object is not None:
                for r in self.robots:
                    if r.constraint is None:
                        continue
                    for link in range(-1, c.getNumJoints(r.body)):
                        c.setCollisionFilterPair(r.body, self._object, link, -1, 0)
            self._dist = self._resolve_disturbances()
            self.step_count = 0
            self.grasp_error_max = 0.0
            self._qd: dict[int, np.ndarray] = {}  # joint rates after the last physics_step
            self._sub = config.substeps
            # T_com_link of the object base: object frame {O} from the base inertial frame.
            self._state: WorldState | None = None
        except BaseException:
            self.close()
            raise

    # --- construction --------------------------------------------------------------------------
    def _prepare_body(self, body: int, name: str, massless: set[str], is_object: bool) -> None:
        c = self._c
        truth = self.config.truth
        links = [(-1, _base_name(c, body))] + [
            (j, c.getJointInfo(body, j)[12].decode()) for j in range(c.getNumJoints(body))
        ]
        for link, lname in links:
            keys = ['object'] if is_object else [f'{name}/{lname}', lname]
            kw = {'linearDamping': 0.0, 'angularDamping': 0.0, 'jointDamping': 0.0}
            if link >= 0:
                kw.pop('linearDamping')
                kw.pop('angularDamping')
            info = c.getDynamicsInfo(body, link)
            mass, inertia = info[0], np.array(info[2])
            if lname in massless:
                mass, inertia = _MASSLESS, np.zeros(3)
            ms = _lookup(truth.mass_scale, keys)
            iscale = _lookup(truth.inertia_scale, keys)
            kw['mass'] = mass * (ms if ms is not None else 1.0)
            kw['localInertiaDiagonal'] = list(inertia * (iscale if iscale is not None else 1.0))
            c.changeDynamics(body, link, **kw)

    def _add_robot(self, rc: RobotConfig) -> _Robot:
        c = self._c
        body = c.loadURDF(str(self.desc.robot_urdf), flags=_URDF_FLAGS)
        self._prepare_body(body, rc.name, self._massless_robot, is_object=False)
        joint_by_name = {}
        link_by_name = {_base_name(c, body): -1}
        for j in range(c.getNumJoints(body)):
            info = c.getJointInfo(body, j)
            joint_by_name[info[1].decode()] = j
            link_by_name[info[12].decode()] = j
        missing = [n for n in self.desc.actuated_joints if n not in joint_by_name]
        if missing:
            raise ValueError(f'robot URDF {self.desc.robot_urdf} lacks actuated joints {missing}')
        if self.desc.grasp_frame not in link_by_name:
            raise ValueError(f'robot URDF lacks the grasp frame link {self.desc.grasp_frame!r}')
        joints = [joint_by_name[n] for n in self.desc.actuated_joints]
        grasp_link = link_by_name[self.desc.grasp_frame]
        limits = []
        for n, j in zip(self.desc.actuated_joints, joints, strict=True):
            lim = self.config.torque_limits.get(n)
            if lim is None:
                lim = c.getJointInfo(body, j)[10]
                if not lim > 0.0:
                    raise ValueError(
                        f'torque_limits.{n}: the URDF gives no effort limit; set one [N.m]'
                    )
            limits.append(lim)
        # Friction: driven wheels grip (no side slip), everything else on the robot slides.
        fr = self.config.friction
        wheel_links = {
            j
            for n, j in zip(self.desc.actuated_joints, joints, strict=True)
            if n.startswith('wheel')
        }
        for link in range(-1, c.getNumJoints(body)):
            if link in wheel_links:
                c.changeDynamics(
                    body,
                    link,
                    lateralFriction=fr.wheel_lateral,
                    rollingFriction=fr.wheel_rolling,
                    spinningFriction=fr.wheel_spinning,
                )
            else:
                c.changeDynamics(
                    body,
                    link,
                    lateralFriction=fr.caster,
                    rollingFriction=0.0,
                    spinningFriction=0.0,
                )
        # Motors off (torque control), joint friction as a velocity motor with target 0.
        n_all = c.getNumJoints(body)
        movable = [j for j in range(n_all) if c.getJointInfo(body, j)[2] != pb.JOINT_FIXED]
        friction = []
        jname = {j: c.getJointInfo(body, j)[1].decode() for j in movable}
        acts = self.desc.actuators
        for j in movable:
            f = _lookup(self.config.truth.joint_friction, [f'{rc.name}/{jname[j]}', jname[j]])
            # The motor's Coulomb friction is the same velocity motor (it holds at rest too).
            a = acts.get(jname[j])
            friction.append((f if f is not None else 0.0) + (a.coulomb if a else 0.0))
        c.setJointMotorControlArray(
            body,
            movable,
            pb.VELOCITY_CONTROL,
            targetVelocities=[0.0] * len(movable),
            forces=friction,
        )
        robot = _Robot(rc.name, body, joints, grasp_link, np.array(limits), np.zeros(len(joints)))
        robot.wheels = sorted(wheel_links)
        if acts:
            robot.motors = RobotMotors(self.desc.actuated_joints, acts)
            add_rotors(c, body, joints, robot.motors.rotor)
        # Placement.
        n_arm = sum(1 for n in self.desc.actuated_joints if not n.startswith('wheel'))
        arm_joints = [
            j
            for n, j in zip(self.desc.actuated_joints, joints, strict=True)
            if not n.startswith('wheel')
        ]
        T_wo = None
        if self._object is not None:
            p, q = self.config.object_pose[:3], rpy_to_quat(self.config.object_pose[3:])
            T_wo = _homog(p, q)
        if rc.grasp is not None:
            T_og = _homog(rc.grasp[:3], rpy_to_quat(rc.grasp[3:]))
            if rc.base is not None:
                base, q_arm = rc.base, rc.q_arm  # solved by the run (mmr_control.placement)
            else:
                base, q_arm = self._solve_grasp(T_wo @ T_og, rc)
        else:
            base, q_arm = rc.base, rc.q_arm
        if len(q_arm) != n_arm:
            raise ValueError(
                f'robots[{rc.name}].q_arm: expected {n_arm} arm angles, got {len(q_arm)}'
            )
        x, y, phi = base
        self._set_link_frame_pose(body, _homog((x, y, 0.0), rpy_to_quat((0.0, 0.0, phi))))
        for j, qa in zip(arm_joints, q_arm, strict=True):
            c.resetJointState(body, j, qa, 0.0)
        if rc.base_velocity is not None:
            self._set_robot_velocity(body, joints, phi, rc)
        if T_wo is not None:
            T_wg = self._link_frame(body, grasp_link)
            if rc.grasp is not None:
                err = np.linalg.norm(T_wg[:3, 3] - (T_wo @ T_og)[:3, 3])
                ang = rotation_angle(T_wg[:3, :3].T @ (T_wo @ T_og)[:3, :3])
                if err > 1e-3 or ang > 1e-3:
                    raise ValueError(
                        f'robots[{rc.name}].grasp: not reachable (residual {err:.2e} m, '
                        f'{ang:.2e} rad)'
                    )
            self._attach(robot, T_wg, T_wo)
        return robot

    def _set_robot_velocity(self, body: int, joints: list[int], phi: float, rc: RobotConfig):
        """A robot that starts in motion: the platform's (v, ω) and every actuated joint's
        rate (RobotConfig), the platform's velocity given at its centre of mass."""
        c = self._c
        if len(rc.joint_velocities) != len(joints):
            raise ValueError(
                f'robots[{rc.name}].joint_velocities: expected {len(joints)} rates (wheels, '
                f'arm), got {len(rc.joint_velocities)}'
            )
        for j, rate in zip(joints, rc.joint_velocities, strict=True):
            c.resetJointState(body, j, c.getJointState(body, j)[0], rate)
        v, w = rc.base_velocity
        origin = self._link_frame(body, -1)[:3, 3]
        self._set_body_velocity(
            body, origin, (v * math.cos(phi), v * math.sin(phi), 0.0), (0.0, 0.0, w)
        )

    def _set_body_velocity(self, body: int, point, v_point, omega) -> None:
        """resetBaseVelocity from the velocity of ``point`` (world) and ω: PyBullet's base
        velocity is that of the base's centre of mass."""
        p_com = np.array(self._c.getBasePositionAndOrientation(body)[0])
        v_com = np.asarray(v_point, float) + np.cross(omega, p_com - np.asarray(point, float))
        self._c.resetBaseVelocity(body, v_com.tolist(), list(omega))

    def _solve_grasp(self, T_wg: np.ndarray, rc: RobotConfig) -> tuple[tuple, tuple]:
        """Base pose and arm angles placing the grasp frame at ``T_wg`` (A's MMRModel)."""
        import pinocchio as pin

        from mmr_control.model import MMRModel

        if self._model is None:
            self._model = MMRModel.from_parameter_set(self.config.params)
        guess = rc.q_arm_guess if rc.q_arm_guess is not None else DEFAULT_Q_ARM_GUESS
        try:
            base, q_arm = self._model.solve_grasp_configuration(
                pin.SE3(T_wg), np.array(guess), heading=rc.heading
            )
        except ValueError as e:
            raise ValueError(f'robots[{rc.name}].grasp: {e}') from e
        return tuple(float(v) for v in base), tuple(float(v) for v in q_arm)

    def _attach(self, robot: _Robot, T_wg: np.ndarray, T_wo: np.ndarray) -> None:
        """Weld the grasp frame to the object where it is now (JOINT_FIXED, pivot at grasp)."""
        c = self._c
        T_w_gcom = self._com_frame(robot.body, robot.grasp_link)
        T_w_ocom = self._com_frame(self._object, -1)
        robot.T_com_grasp = _inv(T_w_gcom) @ T_wg
        T_ocom_attach = _inv(T_w_ocom) @ T_wg
        robot.T_o_attach = _inv(T_wo) @ T_wg
        pp, pq = _pq(robot.T_com_grasp)
        cp, cq = _pq(T_ocom_attach)
        cid = c.createConstraint(
            robot.body,
            robot.grasp_link,
            self._object,
            -1,
            pb.JOINT_FIXED,
            [0.0, 0.0, 0.0],
            parentFramePosition=pp.tolist(),
            childFramePosition=cp.tolist(),
            parentFrameOrientation=pq.tolist(),
            childFrameOrientation=cq.tolist(),
        )
        c.changeConstraint(cid, maxForce=self.config.grasp_max_force)
        robot.constraint = cid

    def _resolve_disturbances(self) -> list[tuple]:
        out = []
        for d in self.config.disturbances:
            if d.target == 'object':
                body, link = self._object, -1
            else:
                rname, lname = d.target.split('/')
                r = next(r for r in self.robots if r.name == rname)
                link = _link_index(self._c, r.body, lname)
                if link is None:
                    raise ValueError(f'disturbances: {d.target!r}: robot has no link {lname!r}')
                body = r.body
            out.append((d, body, link))
        return out

    # --- frames --------------------------------------------------------------------------------
    def _com_frame(self, body: int, link: int) -> np.ndarray:
        c = self._c
        if link == -1:
            p, q = c.getBasePositionAndOrientation(body)
        else:
            s = c.getLinkState(body, link, computeForwardKinematics=1)
            p, q = s[0], s[1]
        return _homog(p, q)

    def _link_frame(self, body: int, link: int) -> np.ndarray:
        """The URDF frame of ``link`` in the world, now. A link's pose comes with
        ``computeForwardKinematics``: without it ``getLinkState`` gives the pose at the start of
        the last physics step, one step behind the base and the joints (measured: 1.1 mm of
        grasp error at once for a hand moving at 1.1 m/s, none at rest)."""
        c = self._c
        if link == -1:
            p, q = c.getBasePositionAndOrientation(body)
            inv = self._base_inertial_inv.get(body)
            if inv is None:
                info = c.getDynamicsInfo(body, -1)
                inv = self._base_inertial_inv[body] = _inv(_homog(info[3], info[4]))
            return _homog(p, q) @ inv
        s = c.getLinkState(body, link, computeForwardKinematics=1)
        return _homog(s[4], s[5])

    def _set_link_frame_pose(self, body: int, T_wl: np.ndarray) -> None:
        info = self._c.getDynamicsInfo(body, -1)
        p, q = _pq(T_wl @ _homog(info[3], info[4]))
        self._c.resetBasePositionAndOrientation(body, p.tolist(), q.tolist())

    def _base_twist(self, body: int, T_wl: np.ndarray) -> np.ndarray:
        c = self._c
        v_com, w = (np.array(a) for a in c.getBaseVelocity(body))
        p_com = np.array(c.getBasePositionAndOrientation(body)[0])
        r = T_wl[:3, 3] - p_com
        v = v_com + np.array(
            [w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0]]
        )
        R = T_wl[:3, :3]
        return np.concatenate([R.T @ v, R.T @ w])

    # --- commands ------------------------------------------------------------------------------
    @property
    def robot_names(self) -> list[str]:
        """Robot names in world order."""
        return [r.name for r in self.robots]

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Actuated joint names in state order."""
        return self.desc.actuated_joints

    def set_command(self, i: int, names: Sequence[str], efforts: Sequence[float]) -> str:
        """Hold a torque command for robot ``i`` until the next one.

        Returns ``'ok'``, ``'clamped'`` (some torque over its limit, clamped, counted) or
        ``'rejected: <reason>'`` (not applied; zero torque is held instead; counted).
        """
        r = self.robots[i]
        reason = self._validate(names, efforts)
        if reason is not None:
            r.rejected += 1
            r.tau[:] = 0.0
            return f'rejected: {reason}'
        tau = np.zeros(len(r.joints))
        for n, e in zip(names, efforts, strict=True):
            tau[self._index[n]] = e
        over = np.abs(tau) > r.limits
        r.tau[:] = np.clip(tau, -r.limits, r.limits)
        if over.any():
            r.clamped += 1
            return 'clamped'
        return 'ok'

    def _validate(self, names: Sequence[str], efforts: Sequence[float]) -> str | None:
        n = len(self.desc.actuated_joints)
        if len(names) != len(efforts):
            return f'{len(names)} names but {len(efforts)} efforts'
        if len(names) != n:
            return f'{len(names)} joints, expected all {n} actuated joints'
        unknown = [x for x in names if x not in self._known_names]
        if unknown:
            return f'unknown joint names {unknown}'
        if len(set(names)) != n:
            return 'duplicate joint names'
        e = np.asarray(efforts, dtype=float)
        if not np.all(np.isfinite(e)):
            return 'non-finite effort'
        return None

    def torque_off(self, i: int) -> None:
        """Robot ``i`` holds zero torque until its next command (the emergency stop)."""
        self.robots[i].tau[:] = 0.0

    def miss(self, i: int) -> None:
        """Robot ``i`` sent no command for this period: count it and hold zero torque."""
        self.robots[i].missed += 1
        self.robots[i].tau[:] = 0.0

    def motors_summary(self) -> str:
        """The plant's motors in a line (the sim's start-up log): 'ideal' or each motor model
        with its reflected rotor inertia."""
        acts = self.desc.actuators
        if not acts:
            return 'ideal (no rotor inertia, friction or torque-speed line)'
        seen: dict[str, list[str]] = {}
        for j, a in acts.items():
            seen.setdefault(f'{a.model} (J_m {a.reflected_inertia:.3g} kg.m^2)', []).append(j)
        return ', '.join(f'{m} on {"/".join(js)}' for m, js in seen.items())

    def counters(self) -> dict[str, list[int]]:
        """Per-robot ``missed``, ``clamped``, ``rejected`` command counts [-]."""
        return {
            'missed': [r.missed for r in self.robots],
            'clamped': [r.clamped for r in self.robots],
            'rejected': [r.rejected for r in self.robots],
        }

    # --- stepping ------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Sim time [s]."""
        return self.step_count * self.config.control_period

    def step(self) -> WorldState:
        """Advance one control period (``substeps`` physics steps) holding the torques."""
        c = self._c
        dt = self.config.physics_dt
        t0 = self.time
        taus = {r.body: r.tau.tolist() for r in self.robots}
        grasped = [r for r in self.robots if r.constraint is not None]
        for r in grasped:
            r.raw_sum = np.zeros(6)
        for k in range(self._sub):
            for r in self.robots:
                tau = taus[r.body] if r.motors is None else self._motor_torques(r).tolist()
                c.setJointMotorControlArray(r.body, r.joints, pb.TORQUE_CONTROL, forces=tau)
            if self._dist:
                self._apply_disturbances(t0 + k * dt)
            c.stepSimulation()
            for r in grasped:
                r.raw_sum += c.getConstraintState(r.constraint)
        for r in grasped:
            r.raw_sum /= self._sub
        self.step_count += 1
        self._state = None
        return self.state()

    def _motor_torques(self, r: _Robot) -> np.ndarray:
        """What the motors give ``r``'s joints this physics step: its held command within each
        torque-speed line, less viscous friction (:mod:`mmr_sim.actuation`)."""
        qd = [s[1] for s in self._c.getJointStates(r.body, r.joints)]
        return r.motors.torque(r.tau, qd)

    def hold(self) -> WorldState:
        """Advance the clock one control period without stepping the physics: every body stays
        where it is (the real-time sim before the whole team has commanded, as the lab's servos
        hold their position until their controller takes over; without it the arms sagged at
        zero torque while the graph came up, and the trajectory started from a fallen team)."""
        s = self.state()
        self.step_count += 1
        self._state = replace(s, step=self.step_count, time=self.time)
        return self._state

    def physics_step(self, efforts: Sequence[Sequence[float]]) -> list[tuple[np.ndarray, ...]]:
        """One physics step (``physics_dt``) with each robot's actuated-joint torques [N·m],
        new on every step: what the twin's devices give (:mod:`mmr_sim.twin`). They act through
        the robot's motors where the set has them (the torque-speed band, viscous friction),
        within the joints' limits otherwise. Returns each robot's ``(q, q̇)`` after the step.
        The control clock (:attr:`time`) does not advance; :meth:`state` measures afresh."""
        c = self._c
        for r, tau in zip(self.robots, efforts, strict=True):
            r.tau[:] = np.clip(np.asarray(tau, dtype=float), -r.limits, r.limits)
            if r.motors is not None:
                qd = self._qd.get(r.body)
                if qd is None:
                    qd = [js[1] for js in c.getJointStates(r.body, r.joints)]
                applied = r.motors.torque(r.tau, qd).tolist()
            else:
                applied = r.tau.tolist()
            c.setJointMotorControlArray(r.body, r.joints, pb.TORQUE_CONTROL, forces=applied)
        c.stepSimulation()
        self._state = None
        out = []
        for r in self.robots:
            js = c.getJointStates(r.body, r.joints)
            q, qd = np.array([j[0] for j in js]), np.array([j[1] for j in js])
            self._qd[r.body] = qd
            out.append((q, qd))
        return out

    def step_physics_only(self, n: int) -> None:
        """``n`` bare ``stepSimulation`` calls (no torques, no measurements): the speed limit."""
        for _ in range(n):
            self._c.stepSimulation()

    def _apply_disturbances(self, t: float) -> None:
        c = self._c
        for d, body, link in self._dist:
            if not (d.start <= t < d.start + d.duration):
                continue
            T = self._link_frame(body, link)
            f, tq = np.array(d.wrench[:3]), np.array(d.wrench[3:])
            if d.frame == 'body':
                f, tq = T[:3, :3] @ f, T[:3, :3] @ tq
            c.applyExternalForce(body, link, f.tolist(), T[:3, 3].tolist(), pb.WORLD_FRAME)
            c.applyExternalTorque(body, link, tq.tolist(), pb.WORLD_FRAME)

    # --- measurements --------------------------------------------------------------------------
    def state(self) -> WorldState:
        """The measured state after the last step (cached until the next step)."""
        if self._state is not None:
            return self._state
        c = self._c
        robots = []
        if self._object is not None:
            T_wo = self._link_frame(self._object, -1)
            op, oq = _pq(T_wo)
            otw = self._base_twist(self._object, T_wo)
        else:
            T_wo, op, oq, otw = None, None, None, None
        gerr, aerr = 0.0, 0.0
        for r in self.robots:
            js = c.getJointStates(r.body, r.joints)
            q = np.array([s[0] for s in js])
            dq = np.array([s[1] for s in js])
            T_wb = self._link_frame(r.body, -1)
            bp, bq = _pq(T_wb)
            btw = self._base_twist(r.body, T_wb)
            T_wg = self._link_frame(r.body, r.grasp_link)
            gp, gq = _pq(T_wg)
            wrench = np.zeros(6)
            if r.constraint is not None:
                wrench = self._grasp_wrench(r)
                T_wa = T_wo @ r.T_o_attach
                gerr = max(gerr, _grasp_gap(T_wg, T_wa))
                aerr = max(aerr, rotation_angle(T_wg[:3, :3].T @ T_wa[:3, :3]))
            load = self._wheel_load(r)
            if self.step_count > 0 and load.size:  # contacts exist once physics has stepped
                r.wheel_load_min = min(r.wheel_load_min, float(np.min(load)))
            robots.append(RobotState(q, dq, r.tau.copy(), bp, bq, btw, gp, gq, wrench, load))
        self.grasp_error_max = max(self.grasp_error_max, gerr)
        self._state = WorldState(
            self.step_count, self.time, robots, op, oq, otw, gerr, self.grasp_error_max, aerr
        )
        return self._state

    def object_and_grasp_error(self) -> tuple[np.ndarray, np.ndarray, float] | None:
        """The object's position [m], quaternion (x y z w) and the largest grasp error [m] now:
        the part of :meth:`state` the twin records (about a tenth of its cost). None without an
        object."""
        if self._object is None:
            return None
        T_wo = self._link_frame(self._object, -1)
        gerr = 0.0
        for r in self.robots:
            if r.constraint is not None:
                T_wg = self._link_frame(r.body, r.grasp_link)
                gerr = max(gerr, _grasp_gap(T_wg, T_wo @ r.T_o_attach))
        op, oq = _pq(T_wo)
        return op, oq, gerr

    def _wheel_load(self, r: _Robot) -> np.ndarray:
        """Normal force on each driven wheel of ``r`` at the last physics step [N]: the sum
        over its contact points (``getContactPoints`` item 9). Zero is a wheel off the ground:
        no traction, and the wheel's speed is then set by its torque alone."""
        c = self._c
        return np.array(
            [sum(cp[9] for cp in c.getContactPoints(bodyA=r.body, linkIndexA=w)) for w in r.wheels]
        )

    def wheel_load_min(self) -> list[float]:
        """Per robot, the smallest normal force on any of its driven wheels at the end of a
        control period since the first step [N]; NaN before the first step or without wheels."""
        return [
            r.wheel_load_min if np.isfinite(r.wheel_load_min) else math.nan for r in self.robots
        ]

    def _grasp_wrench(self, r: _Robot) -> np.ndarray:
        """^{T_ic}F: wrench EE -> object in the grasp frame, about the grasp origin.

        ``getConstraintState`` of a multibody JOINT_FIXED constraint returns the constraint
        impulses of the last physics step over the step, as the wrench ON THE PARENT (the
        end-effector) about the pivot: the force [N] expressed in the world frame, the torque
        [N.m] expressed in the constraint frame of the parent (here the grasp frame, since the
        parent frame of the constraint is the grasp frame). The wrench the EE exerts on the
        object is its negative. It is averaged over the physics steps of the control period (a
        sensor's anti-alias filter: the mean impulse over the period, divided by the period).
        Verified in test_world.py against the object's statics.
        """
        raw = r.raw_sum if r.raw_sum is not None else np.zeros(6)
        R_wg = self._link_frame(r.body, r.grasp_link)[:3, :3]
        return np.concatenate([-(R_wg.T @ raw[:3]), -raw[3:]])

    # --- lifetime ------------------------------------------------------------------------------
    def close(self) -> None:
        """Disconnect PyBullet (idempotent)."""
        c = getattr(self, '_c', None)
        if c is not None:
            try:
                c.disconnect()
            except pb.error:
                pass
            self._c = None

    def __enter__(self) -> SimWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()

    @property
    def client(self) -> bullet_client.BulletClient:
        """The PyBullet client (for tests and the GUI)."""
        return self._c

    @property
    def object_body(self) -> int | None:
        """PyBullet body id of the object (None without an object)."""
        return self._object


def add_rotors(c, body: int, joints: Sequence[int], rotor: Sequence[float]) -> None:
    """Each motor's rotor as a flywheel of ``J_m`` [kg·m²] about its joint's axis on the joint's
    child link (:mod:`mmr_sim.actuation`); ``joints`` are PyBullet joint indices."""
    for j, jm in zip(joints, rotor, strict=True):
        if jm == 0.0:
            continue
        info = c.getJointInfo(body, j)
        axis, orient = np.array(info[13]), c.getDynamicsInfo(body, j)[4]
        if not (np.allclose(axis, [0.0, 0.0, 1.0]) and np.allclose(orient, [0, 0, 0, 1])):
            raise ValueError(
                f'{info[1].decode()}: a rotor needs the joint to turn about its child '
                f"link's z axis with an unrotated inertial frame (axis {axis.tolist()})"
            )
        inertia = list(c.getDynamicsInfo(body, j)[2])
        inertia[2] += float(jm)
        c.changeDynamics(body, j, localInertiaDiagonal=inertia)


def _grasp_gap(T_wg: np.ndarray, T_wa: np.ndarray) -> float:
    """The grasp error [m]: how far the grasp frame's origin is from its attachment point on
    the object (the fixed constraint's stretch)."""
    return float(np.linalg.norm(T_wa[:3, 3] - T_wg[:3, 3]))


def _base_name(c: bullet_client.BulletClient, body: int) -> str:
    return c.getBodyInfo(body)[0].decode()


def _link_index(c: bullet_client.BulletClient, body: int, name: str) -> int | None:
    if _base_name(c, body) == name:
        return -1
    for j in range(c.getNumJoints(body)):
        if c.getJointInfo(body, j)[12].decode() == name:
            return j
    return None


def _lookup(m: dict, keys: list[str]) -> float | None:
    for k in keys:
        if k in m:
            return m[k]
    return None


def _links_without_inertial(urdf: Path) -> set[str]:
    """Names of URDF links with no <inertial> (PyBullet would give them 1 kg and unit inertia)."""
    root = ET.parse(urdf).getroot()
    return {ln.get('name') for ln in root.iter('link') if ln.find('inertial') is None}
