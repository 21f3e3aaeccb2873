# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Benchmark of the sim node in lockstep: real-time factor for N = 2, 4, 8 robots with grasps at
1 kHz physics, beside the limit (bare ``stepSimulation`` of the same world in one process).

Prints figures, asserts nothing. Run after ``source scripts/env.sh``:

    python bench/bench_sim.py            # N = 2, 4, 8
    python bench/bench_sim.py 2 4        # chosen N

The commander is a separate process (``--commander N``) answering every robot's state with a
gravity-holding torque (pinocchio g(q0) + J^T of its share of the object weight, computed once,
plus a PD about the start pose), so the world under test is a held, non-collapsing one.
"""

import math
import os
import random
import subprocess
import sys
import time

import numpy as np

T = 0.005  # control period [s]
WALL = 8.0  # wall seconds measured per N
GRASP_RADIUS = {2: 0.0, 4: 2.5, 8: 2.5}  # [m]; 0: the object faces (robots do not overlap)


def commander(n: int) -> None:
    import pinocchio as pin
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from mmr_description import ACTUATED_JOINTS, GRASP_FRAME, urdf_file
    from mmr_msgs.msg import JointEffortCommand
    from mmr_ros import qos

    model = pin.buildModelFromUrdf(str(urdf_file('robot', 'thesis_sim')))
    data = model.createData()
    fid = model.getFrameId(GRASP_FRAME)
    share = np.array([0.0, 0.0, 9.81 / n, 0.0, 0.0, 0.0])  # 1 kg object (Table 5.1)
    rclpy.init()
    node = Node('bench_commander')
    pubs = [
        node.create_publisher(JointEffortCommand, f'/mmr{i + 1}/effort_command', qos.CONTROL)
        for i in range(n)
    ]
    hold: list = [None] * n
    done: list[set] = [set() for _ in range(n)]

    def on_state(i: int, m: JointState) -> None:
        k = round((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9) / T)
        if k in done[i]:
            return
        done[i].add(k)
        q, dq = np.array(m.position), np.array(m.velocity)
        if hold[i] is None:
            # Fixed-base model: the arm's gravity torques do not depend on the planar base pose.
            qp = pin.neutral(model)
            for name, a in zip(ACTUATED_JOINTS, q, strict=True):
                j = model.joints[model.getJointId(name)]
                if j.nq == 2:
                    qp[j.idx_q : j.idx_q + 2] = [math.cos(a), math.sin(a)]
                else:
                    qp[j.idx_q] = a
            v = [model.joints[model.getJointId(nm)].idx_v for nm in ACTUATED_JOINTS]
            g = pin.computeGeneralizedGravity(model, data, qp)[v]
            J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)[:, v]
            hold[i] = (q.copy(), g + J.T @ share)
        q0, ff = hold[i]
        tau = ff + 50.0 * (q0 - q) - 10.0 * dq
        pubs[i].publish(JointEffortCommand(step=k, name=list(ACTUATED_JOINTS), effort=tau.tolist()))

    for i in range(n):
        node.create_subscription(
            JointState, f'/mmr{i + 1}/joint_states', lambda m, i=i: on_state(i, m), qos.STATE
        )
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def bare_limit(n: int) -> tuple[float, float]:
    """Real-time factor of bare stepSimulation on the same held world, and its grasp error."""
    from mmr_sim.config import WorldConfig
    from mmr_sim.layout import default_world
    from mmr_sim.world import SimWorld

    d = default_world('thesis_sim', n, GRASP_RADIUS[n])
    with SimWorld(WorldConfig.from_dict(d)) as w:
        steps = 2000
        t0 = time.perf_counter()
        w.step_physics_only(steps)
        wall = time.perf_counter() - t0
        w._state = None  # measure after the bare steps
        gerr = w.state().grasp_error
    return steps * w.config.physics_dt / wall, gerr


def node_rtf(n: int) -> tuple[float, float, int]:
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from mmr_msgs.msg import SimStatus
    from mmr_ros import qos

    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    domain = random.randint(1, 100)
    env['ROS_DOMAIN_ID'] = str(domain)
    me = os.path.abspath(__file__)
    cmdr = subprocess.Popen([sys.executable, me, '--commander', str(n)], env=env)
    sim = subprocess.Popen(
        [
            sys.executable,
            '-m',
            'mmr_sim.sim_node',
            '--ros-args',
            '-p',
            f'robots:={n}',
            '-p',
            f'grasp_radius:={GRASP_RADIUS[n]}',
            '-p',
            'command_timeout:=1.0',
            '-p',
            'startup_timeout:=30.0',
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = Node('bench_status', context=ctx)
    got: list = []
    node.create_subscription(
        SimStatus, '/sim/status', lambda m: got.append((time.monotonic(), m)), qos.STATUS
    )
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        t_end = time.monotonic() + 60.0
        while time.monotonic() < t_end and not (got and got[-1][1].step > 100):
            ex.spin_once(timeout_sec=0.1)
        t0, s0 = got[-1] if got else (time.monotonic(), None)
        t_end = time.monotonic() + WALL
        while time.monotonic() < t_end:
            ex.spin_once(timeout_sec=0.1)
        t1, s1 = got[-1] if got else (time.monotonic(), None)
    finally:
        for p in (sim, cmdr):
            p.send_signal(2)
        for p in (sim, cmdr):
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        ex.shutdown(timeout_sec=0.5)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    if s0 is None or s1 is None or s1.step <= s0.step:
        return float('nan'), float('nan'), 0
    rtf = (s1.step - s0.step) * T / (t1 - t0)
    return rtf, s1.grasp_error_max, int(sum(s1.missed_commands))


def main(ns: list[int]) -> None:
    print(
        f'lockstep sim node vs bare stepSimulation, thesis_sim, 1 kHz physics, {T * 1e3:g} ms '
        f'control period, {os.cpu_count()} cores'
    )
    print(
        f'{"N":>3} {"bare RTF":>9} {"node RTF":>9} {"ratio":>6} {"grasp err bare [mm]":>20} '
        f'{"grasp err node max [mm]":>24} {"misses":>7}'
    )
    for n in ns:
        bare, gerr_b = bare_limit(n)
        rtf, gerr_n, misses = node_rtf(n)
        print(
            f'{n:>3} {bare:>9.2f} {rtf:>9.2f} {rtf / bare:>6.2f} {gerr_b * 1e3:>20.4f} '
            f'{gerr_n * 1e3:>24.4f} {misses:>7}',
            flush=True,
        )


if __name__ == '__main__':
    if len(sys.argv) == 3 and sys.argv[1] == '--commander':
        commander(int(sys.argv[2]))
    else:
        main([int(a) for a in sys.argv[1:]] or [2, 4, 8])
