# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The controller node's work of one period without rclpy (``controller_node``'s functions).

Truths: the arrays the messages were built from; the law and the force observer called
directly on those arrays. No node, no DDS (messages are plain Python objects).
"""

import numpy as np
from geometry_msgs.msg import Wrench
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from mmr_control.controller_node import (
    controller_state,
    effort_command,
    observer_sample,
    period_inputs,
)
from mmr_control.force_observer import ForceObserver
from mmr_control.laws import make_robot_controller
from mmr_control.model import MMRModel
from mmr_description import ACTUATED_JOINTS
from mmr_msgs.msg import ContactReference, ControllerState, JointEffortCommand
from mmr_ros.conversions import (
    array_to_accel,
    array_to_twist,
    array_to_wrench,
    joint_arrays,
    se3_to_pose,
    stamp_ns,
)

GAINS = {'K_B': 25.0, 'K_a': 15.0, 'rho_B': 0.8, 'rho_a': 0.8}


def _joint_state(names, q, qd, effort=None):
    js = JointState()
    js.name = list(names)
    js.position = [float(x) for x in q]
    js.velocity = [float(x) for x in qd]
    if effort is not None:
        js.effort = [float(x) for x in effort]
    return js


def test_joint_arrays_in_the_backend_order_equal_the_joint_by_joint_copy():
    rng = np.random.default_rng(0)
    q, qd = rng.normal(size=(2, 6))
    index = {n: i for i, n in enumerate(ACTUATED_JOINTS)}
    names = list(ACTUATED_JOINTS)
    js = _joint_state(names, q, qd)
    for got in (joint_arrays(js, index, names), joint_arrays(js, index)):
        np.testing.assert_array_equal(got[0], q)
        np.testing.assert_array_equal(got[1], qd)
    # another order, an extra joint, a missing one: joint by joint (missing ones 0)
    order = [3, 0, 5, 1, 2]
    js = _joint_state([names[i] for i in order] + ['extra'], [*q[order], 9.0], [*qd[order], 9.0])
    got_q, got_qd = joint_arrays(js, index, names)
    expected_q, expected_qd = q.copy(), qd.copy()
    expected_q[4] = expected_qd[4] = 0.0
    np.testing.assert_array_equal(got_q, expected_q)
    np.testing.assert_array_equal(got_qd, expected_qd)


def test_one_period_from_messages_to_messages():
    model = MMRModel.from_parameter_set('thesis_sim')
    law = make_robot_controller('vdc', model, GAINS)
    twin = make_robot_controller('vdc', model, GAINS)  # fed the arrays directly
    rng = np.random.default_rng(1)
    base = np.array([1.0, -0.5, 0.4])
    q = np.concatenate([[0.2, -0.1], [0.3, -0.7, 0.8, 0.2]])
    qd = 0.2 * rng.normal(size=6)
    js = _joint_state(ACTUATED_JOINTS, q, qd)
    odom = Odometry()
    odom.pose.pose.position.x, odom.pose.pose.position.y = float(base[0]), float(base[1])
    odom.pose.pose.orientation.z = float(np.sin(base[2] / 2))
    odom.pose.pose.orientation.w = float(np.cos(base[2] / 2))
    ref_msg = ContactReference()
    pose = model.frame_placement('grasp', model.configuration(base, q))
    se3_to_pose(pose, ref_msg.pose_desired)
    V_r, dV_r, F_r = rng.normal(scale=0.05, size=(3, 6))
    array_to_twist(V_r, ref_msg.twist_required)
    array_to_accel(dV_r, ref_msg.twist_required_dot)
    array_to_wrench(F_r, ref_msg.wrench_required)

    state, ref = period_inputs(js, odom, ref_msg)
    np.testing.assert_allclose(state.base, base, atol=1e-12)
    np.testing.assert_array_equal(state.q, q)
    np.testing.assert_array_equal(state.qd, qd)
    np.testing.assert_array_equal(ref.twist_required, V_r)
    np.testing.assert_array_equal(ref.wrench_required, F_r)
    np.testing.assert_allclose(ref.pose_desired.homogeneous, pose.homogeneous, atol=1e-12)
    tau = law.step(state, ref, 0.002)
    np.testing.assert_array_equal(tau, twin.step(state, ref, 0.002))

    cmd_msg, state_msg = JointEffortCommand(), ControllerState()  # the node reuses these
    for k in (7, 8):
        cmd = effort_command(k, 123_000_000 * k, tau, cmd_msg, law.qd_r)
        assert cmd is cmd_msg and cmd.step == k and stamp_ns(cmd.header) == 123_000_000 * k
        assert list(cmd.name) == list(ACTUATED_JOINTS)
        np.testing.assert_array_equal(np.array(cmd.effort), tau)
        # The law's required rates (4.18): the twist it was asked for, through its Jacobian.
        np.testing.assert_array_equal(np.array(cmd.velocity), law.qd_r)
    _, J, _ = law.kinematics(state)
    np.testing.assert_allclose(J @ law.qd_r, V_r, atol=1e-9)
    assert len(effort_command(9, 0, tau, cmd_msg).velocity) == 0  # a law without rates
    measured = Wrench()
    array_to_wrench(F_r + 1.0, measured)
    m = controller_state(7, 5, 'vdc', law, ref, measured, 1e-4, 2, True, state_msg)
    np.testing.assert_array_equal(m.position_error, law.pose_error[:3])
    np.testing.assert_array_equal(m.orientation_error, law.pose_error[3:])
    np.testing.assert_array_equal(np.array(m.signals), law.signals)
    np.testing.assert_array_equal(np.array(m.theta_hat), law.theta_hat())
    np.testing.assert_allclose(m.wrench_error, -np.ones(6), atol=1e-12)
    assert list(m.signal_names) == list(law.signal_names)
    assert list(m.theta_names) == law.theta_names()
    assert (m.step, m.law, m.compute_time, m.deadline_misses) == (7, 'vdc', 1e-4, 2)
    # the same message next period: no wrench (zeros, as a new message), no names
    m = controller_state(8, 6, 'vdc', law, ref, None, 2e-4, 2, False, state_msg)
    np.testing.assert_array_equal(m.wrench_error, np.zeros(6))
    assert list(m.signal_names) == [] and list(m.theta_names) == []


def test_observer_sample_is_the_observer_on_the_message_arrays():
    model = MMRModel.from_parameter_set('thesis_sim')
    a = ForceObserver(model, 50.0)
    b = ForceObserver(MMRModel.from_parameter_set('thesis_sim'), 50.0)
    rng = np.random.default_rng(2)
    last = np.zeros(6)
    for k in range(3):
        q, qd, effort = rng.normal(size=(3, 6))
        js = _joint_state(ACTUATED_JOINTS, q, qd, effort if k != 1 else None)
        odom = Odometry()
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = 0.1 * k, -0.05
        m = observer_sample(a, js, odom, last, 0.002, 1000 * k, 'mmr2')
        tau = effort if k != 1 else last  # no efforts in the message: the last command
        F = b.update(q, np.concatenate([[0.1 * k, -0.05], qd[2:]]), tau, 0.002)
        assert m.header.frame_id == 'mmr2/grasp' and stamp_ns(m.header) == 1000 * k
        got = [m.wrench.force.x, m.wrench.force.y, m.wrench.force.z]
        got += [m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z]
        np.testing.assert_array_equal(got, F)
