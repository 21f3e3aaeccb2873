# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Benchmark: one control period of one robot's ``controller`` node, without DDS.

Run after ``source scripts/env.sh``::

    python bench/bench_controller.py            # 3000 periods
    python bench/bench_controller.py --quick    # 500 periods

Builds what the node builds for robot mmr1 of the ``ch4_sim`` scenario (its parameters as
``mmr run`` resolves them: law, parameter set, gains, observer), and times, period by period,
what the node does with the messages of one period (``controller_node``'s pure functions, the
code the node runs):

* the control step (``ControllerNode._control`` less the two ``publish`` calls):
  ``period_inputs`` (joint state, odometry, contact reference → arrays), ``law.step`` (grasp
  kinematics q, J, J̇ (4.9), the two 6×6 solves (4.18), the VDC evaluation (4.21)-(4.24),
  adaptation), ``effort_command`` and ``controller_state`` (message packing);
* the force-observer sample of the same period (``observer_sample``: ``ee_wrench_estimate``).

The state moves along (joint angles integrate the rates) so the adaptation works as in a run.
Prints median and p99 of each and of their sum, beside the goal (≤ 250 µs per robot at the lab
rate) and the period; asserts nothing. Wall time per period (``time.perf_counter_ns``): on a
loaded machine the figures grow.
"""

import argparse
import os
import statistics
import time

import numpy as np
import pinocchio as pin
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from mmr_bringup.graph import node_specs, placements
from mmr_bringup.scenarios import load_scenario, shipped_scenarios
from mmr_control.controller_node import (
    _truth,
    controller_state,
    effort_command,
    observer_sample,
    period_inputs,
)
from mmr_control.force_observer import ForceObserver, observer_model
from mmr_control.laws import make_robot_controller
from mmr_control.model import MMRModel
from mmr_control.node_config import gains_of
from mmr_description import ACTUATED_JOINTS
from mmr_msgs.msg import ContactReference, ControllerState, JointEffortCommand
from mmr_ros.conversions import array_to_accel, array_to_twist, array_to_wrench, se3_to_pose

GOAL_US = 250.0
SCENARIO = 'ch4_sim'
ROBOT = 'mmr1'
#: pin.rnea of this robot on the idle dev machine [us] (docs/vdc_core.md, bench_vdc.py): the
#: figures scaled by it are what this run's ratios would give there.
RNEA_IDLE_US = 1.65


def _controller_parameters() -> dict:
    scenario = load_scenario(shipped_scenarios()[SCENARIO])
    for spec in node_specs(scenario):
        if spec.fqn() == f'/{ROBOT}/controller':
            return scenario, spec.parameters
    raise RuntimeError(f'{SCENARIO} has no controller /{ROBOT}/controller')


def _rnea_us(model: MMRModel) -> float:
    """pin.rnea on the robot's model [us], median of 5 x 2000 calls in thread CPU time."""
    data = model.model.createData()
    q = model.configuration(np.zeros(3), np.zeros(6))
    v = np.full(model.nv, 0.1)
    runs = []
    for _ in range(5):
        t0 = time.thread_time_ns()
        for _ in range(2000):
            pin.rnea(model.model, data, q, v, v)
        runs.append((time.thread_time_ns() - t0) / 2000 * 1e-3)
    return statistics.median(runs)


def _stats(samples_ns: list[int]) -> tuple[float, float]:
    us = sorted(x * 1e-3 for x in samples_ns)
    return statistics.median(us), us[min(len(us) - 1, int(0.99 * len(us)))]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--quick', action='store_true', help='500 periods instead of 3000')
    args = ap.parse_args()
    periods = 500 if args.quick else 3000
    scenario, p = _controller_parameters()
    period = float(p['control_period'])
    model = MMRModel.from_parameter_set(p['params'])
    law = make_robot_controller(p['law'], model, gains_of(p))
    scales = ('observer.mass_scale', 'observer.inertia_scale')
    truth = _truth({k: p[k] for k in scales})
    observer = ForceObserver(
        observer_model(p['params'], p['observer.model'], truth, ROBOT), p['observer.bandwidth']
    )
    # Messages of one period, at the robot's start (the placement mmr run solves).
    start = placements(scenario)[0]
    q = np.concatenate([[0.0, 0.0], start.q_arm])
    qd = np.array([0.2, 0.25, 0.01, -0.02, 0.03, 0.01])
    js = JointState()
    js.name = list(ACTUATED_JOINTS)
    js.effort = [1.0, -1.0, 5.0, 20.0, 3.0, 0.5]
    odom = Odometry()
    x, y, phi = start.base
    odom.pose.pose.position.x, odom.pose.pose.position.y = x, y
    odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = np.sin(phi / 2), np.cos(phi / 2)
    odom.twist.twist.linear.x, odom.twist.twist.angular.z = 0.05, 0.01
    ref_msg = ContactReference()
    grasp = model.frame_placement('grasp', model.configuration(start.base, q))
    se3_to_pose(grasp * pin.SE3(np.eye(3), np.array([0.001, -0.002, 0.001])), ref_msg.pose_desired)
    for field, value in (
        (ref_msg.twist_required, [0.05, 0.01, 0.0, 0.0, 0.0, 0.02]),
        (ref_msg.twist_desired, [0.05, 0.01, 0.0, 0.0, 0.0, 0.02]),
    ):
        array_to_twist(np.array(value), field)
    array_to_accel(np.array([0.01, 0.0, 0.0, 0.0, 0.0, 0.005]), ref_msg.twist_required_dot)
    array_to_accel(np.array([0.01, 0.0, 0.0, 0.0, 0.0, 0.005]), ref_msg.twist_desired_dot)
    array_to_wrench(np.array([2.0, -15.0, 30.0, 0.5, -0.2, 0.1]), ref_msg.wrench_required)
    measured = ref_msg.wrench_required  # the wrench error's other side (content immaterial)

    # Per period: [observer, inputs, law.step, packing] in wall and in thread CPU time [ns].
    wall, cpu = [], []
    last_tau = np.zeros(6)
    # the node's messages, filled every period
    cmd_msg, state_msg, estimate_msg = JointEffortCommand(), ControllerState(), WrenchStamped()
    clocks = (time.perf_counter_ns, time.thread_time_ns)
    for k in range(periods + 100):
        q = q + period * qd
        js.position = q.tolist()
        js.velocity = qd.tolist()
        ns = k * int(round(period * 1e9))
        t = [(w(), c()) for w, c in (clocks,)]
        observer_sample(observer, js, odom, last_tau, period, ns, ROBOT, estimate_msg)
        t.append((clocks[0](), clocks[1]()))
        state, ref = period_inputs(js, odom, ref_msg)
        t.append((clocks[0](), clocks[1]()))
        tau = law.step(state, ref, period)
        last_tau = np.asarray(tau, dtype=float).copy()
        t.append((clocks[0](), clocks[1]()))
        effort_command(k, ns, tau, cmd_msg)
        compute = (t[3][0] - t[1][0]) * 1e-9
        controller_state(k, ns, p['law'], law, ref, measured, compute, 0, k % 200 == 0, state_msg)
        t.append((clocks[0](), clocks[1]()))
        if k >= 100:  # warm-up
            wall.append([t[i + 1][0] - t[i][0] for i in range(4)])
            cpu.append([t[i + 1][1] - t[i][1] for i in range(4)])
    print(
        f'{SCENARIO} / {ROBOT}: law {p["law"]}, {p["params"]}, period {period * 1e3:.0f} ms; '
        f'{periods} periods; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores'
    )
    print(f'{"":>34} | wall median [us] |  p99 | CPU median [us] |  p99')
    rows = (
        ('control step (inputs, law, msgs)', (1, 2, 3)),
        ('  inputs (messages → arrays)', (1,)),
        ('  law.step', (2,)),
        ('  packing (command, state msgs)', (3,)),
        ('observer sample', (0,)),
        ('period (control + observer)', (0, 1, 2, 3)),
    )
    result = {}
    for name, cols in rows:
        w = _stats([sum(x[c] for c in cols) for x in wall])
        c = _stats([sum(x[c] for c in cols) for x in cpu])
        result[name] = (w, c)
        print(f'{name:>34} | {w[0]:16.1f} | {w[1]:4.0f} | {c[0]:15.1f} | {c[1]:4.0f}')
    rnea = _rnea_us(model)
    print(
        f'pin.rnea of this robot in this run: {rnea:.2f} us (CPU); '
        f'scaled to the {RNEA_IDLE_US} us of an idle machine: x {RNEA_IDLE_US / rnea:.2f}'
    )
    for name in ('control step (inputs, law, msgs)', 'period (control + observer)'):
        (w, _), (c, _) = result[name]
        idle = c * RNEA_IDLE_US / rnea
        here = 'met' if c <= GOAL_US else 'MISSED'
        there = 'met' if idle <= GOAL_US else 'MISSED'
        print(
            f'goal <= {GOAL_US:.0f} us per robot (period {period * 1e6:.0f} us), '
            f'{name.split()[0]}: CPU median {c:.0f} us here ({here}), '
            f'{c / rnea:.0f} x rnea = {idle:.0f} us idle-equivalent ({there})'
        )


if __name__ == '__main__':
    main()
