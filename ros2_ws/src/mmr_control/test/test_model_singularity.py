# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The kinematic choice: two MMRs on opposite sides of the object follow the thesis trajectories
with the 6x6 grasp Jacobian (Remark 7.1, non-redundant MMR) well away from singularity.

Expected bounds come from docs/models.md ("Singularity margin"), measured with this procedure;
the bounds are ~20 % below the measured minima so that a change of geometry that brings a robot
near a singularity fails here.
"""

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import mmr_description as d
from mmr_control.model import MMRModel

# Object paths: Ch. 4.5 (sim) (2, 0.5, 1) -> (5, 0.5, 1); Ch. 4.6 (experiment)
# (0.1, -0.1, 0.42) -> (3, -0.1, 0.47); both with a sinusoid in y (amplitude not printed in the
# thesis: 0.25 m and 0.1 m assumed, one period) and constant orientation.
TRAJECTORIES = {
    'thesis_sim': ((2.0, 0.5, 1.0), (5.0, 0.5, 1.0), 0.25),
    'mob_ets': ((0.1, -0.1, 0.42), (3.0, -0.1, 0.47), 0.1),
}
# Lower bounds on the smallest singular value of J (eta = (v, omega, q_1..q_4)), mixed units
# [m/s or rad/s per m/s or rad/s]; measured minima: path 0.249 / 0.064, neighbourhood 0.197 / 0.049.
BOUND_PATH = {'thesis_sim': 0.2, 'mob_ets': 0.05}
BOUND_NEIGHBOURHOOD = {'thesis_sim': 0.15, 'mob_ets': 0.04}


def grasp_rotation(side: int) -> np.ndarray:
    """Grasp frame of the robot on the ``side`` (-1: -y, +1: +y) of the object: x points into
    the object (towards its centre), z up."""
    return np.array([[0.0, side, 0.0], [-side, 0.0, 0.0], [0.0, 0.0, 1.0]])


def sigma_min(m: MMRModel, q: np.ndarray) -> float:
    return float(np.linalg.svd(m.grasp_jacobian_eta(q, 'unicycle'), compute_uv=False)[-1])


@pytest.mark.parametrize('params', d.PARAMETER_SETS)
@pytest.mark.parametrize('side', [-1, 1])
def test_grasp_jacobian_well_conditioned_along_thesis_path(params: str, side: int) -> None:
    m = MMRModel.from_parameter_set(params)
    pars = d.parameters(params)
    p0, pf, amplitude = (np.array(x) if k < 2 else x for k, x in enumerate(TRAJECTORIES[params]))
    half_width = pars['object']['size'][1] / 2
    # Nominal arm: waist turned towards the object, forearm horizontal at the start height.
    shoulder_z = pars['platform']['arm_mount'][2] + pars['arm']['lengths'][0]
    a = np.arcsin((p0[2] - shoulder_z) / pars['arm']['lengths'][1])
    guess = np.array([-side * np.pi / 2, a, -a, 0.0])
    rng = np.random.default_rng(7)
    path_min, nbhd_min = np.inf, np.inf
    for t in np.linspace(0.0, 1.0, 21):
        p = p0 + t * (pf - p0) + np.array([0.0, amplitude * np.sin(2 * np.pi * t), 0.0])
        # platform heading along the path tangent (the object does not turn)
        heading = np.arctan(amplitude * 2 * np.pi * np.cos(2 * np.pi * t) / (pf[0] - p0[0]))
        T = pin.SE3(grasp_rotation(side), p + np.array([0.0, side * half_width, 0.0]))
        base, q_arm = m.solve_grasp_configuration(T, guess, heading=heading)
        guess = q_arm
        q = m.configuration(base, np.concatenate([[0.0, 0.0], q_arm]))
        path_min = min(path_min, sigma_min(m, q))
        for _ in range(5):
            dq = rng.uniform(-0.2, 0.2, 5)  # +-0.2 rad on heading and every arm joint
            qp = m.configuration(
                base + [0.0, 0.0, dq[0]], np.concatenate([[0.0, 0.0], q_arm + dq[1:]])
            )
            nbhd_min = min(nbhd_min, sigma_min(m, qp))
    assert path_min > BOUND_PATH[params], path_min
    assert nbhd_min > BOUND_NEIGHBOURHOOD[params], nbhd_min


@pytest.mark.parametrize('params', d.PARAMETER_SETS)
def test_arm_on_the_axle_would_be_singular(params: str) -> None:
    """Why the arm base is offset from the wheel axle: with the offset removed the platform yaw
    rate and the waist yaw rate produce the same grasp twist (rank 5)."""
    root = ET.fromstring(d.robot_urdf(params))
    j1 = next(e for e in root.iter('joint') if e.get('name') == 'joint_1').find('origin')
    xyz = j1.get('xyz').split()
    j1.set('xyz', f'0 0 {xyz[2]}')
    m = MMRModel(ET.tostring(root, encoding='unicode'))
    q = m.configuration([0.0, 0.0, 0.0], [0.0, 0.0, np.pi / 2, 0.4, -0.4, 0.0])
    assert sigma_min(m, q) < 1e-12
    m0 = MMRModel.from_parameter_set(params)
    assert (
        sigma_min(m0, m0.configuration([0.0, 0.0, 0.0], [0.0, 0.0, np.pi / 2, 0.4, -0.4, 0.0]))
        > 0.01
    )
