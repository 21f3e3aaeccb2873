# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Actuator regressor (AI-56/57) against the actuator model (2.37) written out term by term."""

import numpy as np
import pytest

from mmr_control.actuator import ActuatorParams, actuator_regressor, stack_theta


def test_regressor_times_theta_is_torque():
    rng = np.random.default_rng(7)
    acts = [ActuatorParams(f'j{k}', *rng.uniform(0.0, 2.0, size=3), rng.normal()) for k in range(5)]
    qd = rng.normal(size=5)
    qdd = rng.normal(size=5)
    Y = actuator_regressor(qd, qdd)
    tau = (Y * stack_theta(acts)).sum(axis=1)
    # truth: (2.37) J q̈ + k_c sign(q̇) + k_v q̇ + c, evaluated directly
    expected = [
        a.rotor_inertia * qdd[k] + a.coulomb * np.sign(qd[k]) + a.viscous * qd[k] + a.offset
        for k, a in enumerate(acts)
    ]
    np.testing.assert_allclose(tau, expected, atol=1e-12)
    np.testing.assert_allclose([a.torque(qd[k], qdd[k]) for k, a in enumerate(acts)], expected)
    a = acts[0]
    assert ActuatorParams.from_theta(a.theta(), a.name) == a


def test_bad_actuator_input():
    with pytest.raises(ValueError, match='joint_2.*viscous'):
        ActuatorParams('joint_2', viscous=-1.0)
    with pytest.raises(ValueError, match='qd_r'):
        actuator_regressor(np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match='joint_1.*shape'):
        ActuatorParams.from_theta(np.zeros(3), 'joint_1')
