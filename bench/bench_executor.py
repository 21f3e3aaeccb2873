# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Benchmark: one message hop through rclpy, per executor (what a lockstep period is made of).

Run after ``source scripts/env.sh``::

    python bench/bench_executor.py            # 3000 round trips per executor
    python bench/bench_executor.py --quick    # 500

Two processes over real DDS (loopback discovery, a domain of this benchmark's own): a pinger
publishes a ``sensor_msgs/JointState`` (9 joints, as the sim does) and waits for it to come
back; the answering process re-publishes every message it takes, spinning on the executor
under test: rclpy's ``SingleThreadedExecutor`` (``rclpy.spin``) or mmr's ``LeanExecutor``
(``mmr_ros.executor``, what every mmr node spins on). Prints, per executor, the round trip's
wall time and the answering process's CPU time per message (take, callback, publish); asserts
nothing. On a loaded machine the figures grow.
"""

import argparse
import os
import subprocess
import sys
import time

ANSWER = r'''
import sys, time, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from mmr_ros.executor import LeanExecutor
from rclpy.executors import SingleThreadedExecutor
rclpy.init()
node = rclpy.create_node('bench_answer')
qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
pub = node.create_publisher(JointState, 'pong', qos)
first = [None]
def on(m):
    if first[0] is None:
        first[0] = time.process_time()
    pub.publish(m)
node.create_subscription(JointState, 'ping', on, qos)
ex = LeanExecutor() if sys.argv[1] == 'lean' else SingleThreadedExecutor()
ex.add_node(node)
try:
    ex.spin()
except BaseException:
    pass
print(time.process_time() - (first[0] or time.process_time()), flush=True)
'''


def _ping(n: int) -> float:
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from mmr_ros.executor import LeanExecutor

    node = rclpy.create_node('bench_ping')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(JointState, 'ping', qos)
    got = [0]
    node.create_subscription(JointState, 'pong', lambda _m: got.__setitem__(0, got[0] + 1), qos)
    ex = LeanExecutor()
    ex.add_node(node)
    deadline = time.monotonic() + 60
    while pub.get_subscription_count() == 0 or node.count_publishers('pong') == 0:
        if time.monotonic() > deadline:
            raise SystemExit('bench_executor: the answering process never matched')
        ex.spin_once(timeout_sec=0.1)
    time.sleep(1.0)
    msg = JointState()
    msg.name = [f'j{i}' for i in range(9)]
    t0 = time.perf_counter()
    for k in range(n):
        msg.header.stamp.sec = k
        msg.position = [0.1 * k] * 9
        msg.velocity = [0.0] * 9
        msg.effort = [0.0] * 9
        pub.publish(msg)
        while got[0] <= k:
            ex.spin_once(timeout_sec=1.0)
    dt = time.perf_counter() - t0
    ex.shutdown(timeout_sec=0.0)
    node.destroy_node()
    return dt / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true')
    args = ap.parse_args()
    n = 500 if args.quick else 3000
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_DOMAIN_ID', str(200 + os.getpid() % 30))
    import rclpy

    rclpy.init()
    print(
        f'{n} round trips of a 9-joint JointState between two processes '
        f'(ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]}, load {os.getloadavg()[0]:.2f})'
    )
    print(f'{"answering executor":<26} {"round trip [us]":>16} {"answer CPU/msg [us]":>20}')
    for kind in ('rclpy', 'lean'):
        proc = subprocess.Popen(
            [sys.executable, '-c', ANSWER, kind], stdout=subprocess.PIPE, text=True
        )
        try:
            rt = _ping(n)
        finally:
            proc.send_signal(2)
            out, _ = proc.communicate(timeout=30)
        cpu = float(out.strip().splitlines()[-1]) / n
        name = 'SingleThreadedExecutor' if kind == 'rclpy' else 'LeanExecutor'
        print(f'{name:<26} {rt * 1e6:>16.0f} {cpu * 1e6:>20.0f}')
    rclpy.shutdown()


if __name__ == '__main__':
    main()
