# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""mmr_control.input_check: what a controller refuses before its law runs (docs/safety.md)."""

import math

import numpy as np
import pinocchio as pin
import pytest

from mmr_control.input_check import joint_state_fault, output_fault, period_fault, stamp_fault
from mmr_control.laws.base import RobotReference, RobotState
from mmr_description import ACTUATED_JOINTS

J = list(ACTUATED_JOINTS)


def _good():
    state = RobotState(np.array([0.1, 0.2, 0.3]), np.zeros(6), np.zeros(6))
    ref = RobotReference(*(np.zeros(6) for _ in range(5)), pin.SE3.Identity())
    return state, ref


def test_good_inputs_pass():
    assert period_fault(*_good()) is None
    assert joint_state_fault(J, [0.0] * 6, [0.0] * 6, J) is None
    assert joint_state_fault(J[::-1], [0.0] * 6, [0.0] * 6, J) is None  # any order, all there
    assert joint_state_fault([*J, 'gripper'], [0.0] * 7, [0.0] * 7, J) is None  # extra ignored


@pytest.mark.parametrize(
    'where, message',
    [
        ('q', 'joint positions not finite'),
        ('qd', 'joint rates not finite'),
        ('base', 'odometry pose not finite'),
        ('twist_required', 'contact_reference twist_required not finite'),
        ('twist_required_dot', 'contact_reference twist_required_dot not finite'),
        ('wrench_required', 'contact_reference wrench_required not finite'),
        ('twist_desired', 'contact_reference twist_desired not finite'),
        ('twist_desired_dot', 'contact_reference twist_desired_dot not finite'),
        ('translation', 'contact_reference pose_desired not finite'),
    ],
)
@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
def test_every_non_finite_input_is_named(where, message, bad):
    state, ref = _good()
    if where in ('q', 'qd', 'base'):
        getattr(state, where)[-1] = bad
    elif where == 'translation':
        ref.pose_desired.translation = np.array([0.0, bad, 0.0])
    else:
        getattr(ref, where)[2] = bad
    assert period_fault(state, ref) == message


def test_joint_state_shape_and_names():
    assert joint_state_fault(J, [0.0] * 5, [0.0] * 6, J) == (
        'joint_states: 6 names but 5 positions and 6 velocities'
    )
    assert joint_state_fault(J[:-1], [0.0] * 5, [0.0] * 5, J) == f'joint_states: no {J[-1]}'
    twice = [J[0], *J]
    assert (
        joint_state_fault(twice, [0.0] * 7, [0.0] * 7, J) == 'joint_states: a joint is named twice'
    )


def test_output_fault_names_torque_and_estimates():
    assert output_fault(np.zeros(6), np.ones(10)) is None
    tau = np.zeros(6)
    tau[3] = math.nan
    assert 'non-finite torque' in output_fault(tau, np.ones(10))
    theta = np.ones(10)
    theta[[1, 4]] = math.inf
    assert output_fault(np.zeros(6), theta) == '2 adapted estimate(s) theta_hat became non-finite'


def test_stamp_ahead():
    assert stamp_fault(1_050_000_000, 1_000_000_000, 50_000_000) is None  # exactly the bound
    msg = stamp_fault(1_050_000_001, 1_000_000_000, 50_000_000)
    assert msg is not None and 'ahead' in msg and '0.05 s' in msg
    assert stamp_fault(0, 10**12, 50_000_000) is None  # old is not "ahead" (staleness: open)


def test_an_input_ahead_of_a_clock_that_stopped_moving_is_the_nodes_own_lateness():
    from mmr_control.input_check import ClockWatch

    period, ahead = 0.015, 60_000_000
    w = ClockWatch(2 * period)
    t0 = 1_000_000_000
    # The clock moving every period: a stamp 0.105 s ahead is a fault.
    for k in range(5):
        assert w.fault(t0 + k * 15_000_000, t0 + k * 15_000_000, ahead, 10.0 + k * period) is None
    now = t0 + 4 * 15_000_000
    assert 'ahead' in w.fault(now + 105_000_000, now, ahead, 10.0 + 4 * period + 0.001)
    # The node held off 0.1 s without taking a /clock tick, then the sim's queued states: its
    # clock has not moved for longer than two periods: not the input's fault.
    assert w.fault(now + 105_000_000, now, ahead, 10.0 + 4 * period + 0.1) is None
    # The clock moves again: the same stamp, still ahead of it, is a fault again.
    now2 = now + 15_000_000
    assert 'ahead' in w.fault(now2 + 105_000_000, now2, ahead, 10.0 + 4 * period + 0.101)


def test_stalest_input():
    from mmr_control.input_check import stalest

    assert stalest({}, 5.0) is None
    assert stalest({'joint_states': 4.9, 'contact_reference': 3.0, 'odom': 4.95}, 5.0) == (
        'contact_reference',
        2.0,
    )
