# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The recorder node across OS processes: a publisher process, the recorder process(es), and an
independent subscriber in this test process, all over DDS on loopback in the test's own domain.

Run as a script this file is the publisher:

    python test_recorder_system.py pub N RATE NSUBS CLOCK_EXTRA

waits until every mmr publisher has NSUBS subscribers (/clock NSUBS + CLOCK_EXTRA: a node with
use_sim_time has its own /clock subscription besides the recorder's), prints MATCHED,
publishes message i for i = 0 .. N-1 on each topic at RATE [Hz] (N = 0: without end), prints
DONE, and spins until SIGINT. The message content is a function of (topic, i) below, which
the tests use as truth.
"""

import dataclasses
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

TOPICS = {
    # topic: (rclpy type module, type name, QoS name in mmr_ros.qos)
    '/mmr1/effort_command': ('mmr_msgs.msg', 'JointEffortCommand', 'COMMAND'),
    '/object/state': ('mmr_msgs.msg', 'ObjectState', 'STATE'),
    '/mmr1/joint_states': ('sensor_msgs.msg', 'JointState', 'STATE'),
    '/clock': ('rosgraph_msgs.msg', 'Clock', 'CLOCK'),
}
RELIABLE = {'/mmr1/effort_command', '/clock'}  # docs/topics.md: reliable, 10
FOREIGN = '/chatter'  # not an mmr topic: must not be recorded


def _cls(topic: str):
    import importlib

    mod, name, _ = TOPICS[topic]
    return getattr(importlib.import_module(mod), name)


def build(topic: str, i: int):
    """Message i on ``topic``: every field a known function of i."""
    msg = _cls(topic)()
    if topic == '/clock':
        msg.clock.sec = i
        msg.clock.nanosec = 1000 * i
        return msg
    msg.header.stamp.sec = i
    msg.header.stamp.nanosec = 17 * i
    msg.header.frame_id = 'world'
    if topic == '/mmr1/effort_command':
        msg.step = i
        msg.name = ['wheel_right_joint', 'wheel_left_joint', 'joint_1']
        msg.effort = [0.125 * i, -0.5 * i, 1.5]
    elif topic == '/object/state':
        msg.source = 'sim_truth'
        msg.pose.position.x = 0.01 * i
        msg.pose.position.z = 0.45
        msg.pose.orientation.w = 1.0
        msg.twist.linear.x = 0.5 * i
        msg.twist.angular.z = -0.25
    elif topic == '/mmr1/joint_states':
        msg.name = ['wheel_right_joint', 'joint_1']
        msg.position = [0.1 * i, -1.0]
        msg.velocity = [2.0, 0.2 * i]
        msg.effort = [float(i), 0.0]
    return msg


def index_of(topic: str, msg) -> int:
    """The i a message was built from."""
    return msg.clock.sec if topic == '/clock' else msg.header.stamp.sec


def plain(msg):
    """rclpy or rosbags message → nested dicts/lists of Python values, for field comparison."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {f: plain(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if dataclasses.is_dataclass(msg):
        # (rosbags message classes carry their type name as a __msgtype__ field)
        return {
            f.name: plain(getattr(msg, f.name))
            for f in dataclasses.fields(msg)
            if not f.name.startswith('__')
        }
    if isinstance(msg, str | bool | int | float):
        return msg
    return [plain(x) for x in msg]


def _publisher_main(n: int, rate: float, nsubs: int, clock_extra: int) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from std_msgs.msg import String

    from mmr_ros import qos

    rclpy.init()
    node = rclpy.create_node('recorder_test_pub')
    pubs = {t: node.create_publisher(_cls(t), t, getattr(qos, TOPICS[t][2])) for t in TOPICS}
    foreign = node.create_publisher(String, FOREIGN, 10)
    try:
        deadline = time.monotonic() + 60.0
        need = {t: nsubs + (clock_extra if t == '/clock' else 0) for t in pubs}
        while any(p.get_subscription_count() < need[t] for t, p in pubs.items()):
            if time.monotonic() > deadline:
                print('publisher: subscribers did not match within 60 s', file=sys.stderr)
                return 2
            rclpy.spin_once(node, timeout_sec=0.05)
        print('MATCHED', flush=True)
        if sys.stdin.readline().strip() != 'GO':  # the test's listener has matched us too
            return 2
        i = 0
        period = 1.0 / rate
        next_t = time.monotonic()
        while n == 0 or i < n:
            for topic, pub in pubs.items():
                pub.publish(build(topic, i))
            foreign.publish(String(data=str(i)))
            i += 1
            next_t += period
            time.sleep(max(0.0, next_t - time.monotonic()))
        print('DONE', flush=True)
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


# --- test helpers ---------------------------------------------------------------------------


def _recorder_exe() -> str:
    from ament_index_python.packages import get_package_prefix

    exe = Path(get_package_prefix('mmr_bringup')) / 'lib' / 'mmr_bringup' / 'recorder'
    assert exe.is_file(), f'{exe} missing: run scripts/setup.sh'
    return str(exe)


def _start_recorder(bag: Path, env: dict, *extra: str) -> subprocess.Popen:
    cmd = [_recorder_exe(), '--ros-args', '-p', f'output:={bag}', *extra]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _start_publisher(
    env: dict, n: int, rate: float, nsubs: int, clock_extra: int = 0
) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, __file__, 'pub', str(n), str(rate), str(nsubs), str(clock_extra)],
        env=env,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _go(publisher: subprocess.Popen) -> None:
    """Let the publisher start (it waits for this line once its writers matched)."""
    publisher.stdin.write('GO\n')
    publisher.stdin.flush()


def _wait_line(proc: subprocess.Popen, word: str, timeout: float) -> None:
    result: list[str] = []

    def read() -> None:
        for line in proc.stdout:
            if line.strip() == word:
                result.append(line)
                return

    t = threading.Thread(target=read, daemon=True)
    t.start()
    t.join(timeout)
    if not result:
        proc.kill()
        _, err = proc.communicate(timeout=10)
        raise AssertionError(f'{word} not printed within {timeout} s; stderr: {err}')


def _stop(proc: subprocess.Popen, sig: int = signal.SIGINT) -> tuple[int, str]:
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
    return proc.returncode, err


class _Listener:
    """The independent subscriber: its own rclpy context in the test's domain."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.event_handler import SubscriptionEventCallbacks
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = rclpy.create_node('recorder_test_listener', context=self.ctx)
        self.got: dict[str, list] = {t: [] for t in TOPICS}
        self.lock = threading.Lock()
        self.matched: dict[str, int] = {t: 0 for t in TOPICS}
        for topic in TOPICS:
            rel = ReliabilityPolicy.RELIABLE if topic in RELIABLE else ReliabilityPolicy.BEST_EFFORT
            self.node.create_subscription(
                _cls(topic),
                topic,
                lambda m, t=topic: self._on(t, m),
                QoSProfile(depth=100, reliability=rel),
                event_callbacks=SubscriptionEventCallbacks(
                    matched=lambda info, t=topic: self.matched.__setitem__(t, info.current_count)
                ),
            )
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def publisher_hash(self, topic: str, timeout: float = 30.0) -> str:
        """The type hash the topic's publisher advertises, once this participant's graph cache
        has it (its discovery can lag the publisher's own match of our reader)."""
        deadline = time.monotonic() + timeout
        while True:
            info = self.node.get_publishers_info_by_topic(topic)
            if info:
                return str(info[0].topic_type_hash)
            if time.monotonic() > deadline:
                raise AssertionError(f'no publisher of {topic} in the graph after {timeout} s')
            time.sleep(0.05)

    def wait_matched(self, timeout: float = 30.0) -> None:
        """Until every reader of this listener has matched the publisher's writer. The
        writer's own match (the publisher's MATCHED) can come first; a volatile reader misses
        what was written before its side matched (CI17: the first 6 of 60 on /clock)."""
        deadline = time.monotonic() + timeout
        while any(n < 1 for n in self.matched.values()):
            if time.monotonic() > deadline:
                raise AssertionError(f'no match within {timeout} s: {self.matched}')
            time.sleep(0.02)

    def _on(self, topic: str, msg) -> None:
        with self.lock:
            self.got[topic].append(msg)

    def count(self, topic: str) -> int:
        with self.lock:
            return len(self.got[topic])

    def close(self) -> None:
        import rclpy

        self.executor.shutdown(timeout_sec=5)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)
        self.thread.join(5)


def _read_bag(path: Path) -> tuple[dict, dict[str, list[tuple[int, object, bytes]]]]:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    from ruamel.yaml import YAML

    meta = YAML(typ='safe').load((path / 'metadata.yaml').read_text())
    out: dict[str, list] = {}
    # Stores.EMPTY: no type registered here, every definition must come from the bag.
    with AnyReader([path], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        for conn, stamp, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            out.setdefault(conn.topic, []).append((stamp, msg, bytes(raw)))
    return meta['rosbag2_bagfile_information'], out


# --- tests ----------------------------------------------------------------------------------

N = 60  # messages per topic in the round trip
RATE = 50.0  # [Hz]


@pytest.mark.system
def test_round_trip(tmp_path, ros_env, ros_domain_id):
    bag = tmp_path / 'bag'
    t_start = time.time_ns()
    recorder = _start_recorder(bag, ros_env)
    sim_bag = tmp_path / 'sim_bag'
    sim_recorder = _start_recorder(sim_bag, ros_env, '-p', 'use_sim_time:=true')
    listener = _Listener(ros_domain_id)
    # 2 recorders and the listener; on /clock also the sim-time recorder's time source.
    publisher = _start_publisher(ros_env, N, RATE, nsubs=3, clock_extra=1)
    try:
        _wait_line(publisher, 'MATCHED', 90)
        listener.wait_matched()
        _go(publisher)
        # The type hashes the publisher advertises over DDS: independent truth for the bag's.
        dds_hash = {t: listener.publisher_hash(t) for t in TOPICS}
        _wait_line(publisher, 'DONE', 60)
        deadline = time.monotonic() + 10
        while any(listener.count(t) < N for t in RELIABLE) and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(1.0)  # in-flight best-effort samples
        rc, err = _stop(recorder, signal.SIGINT)
        t_end = time.time_ns()
        sim_rc, sim_err = _stop(sim_recorder, signal.SIGINT)
    finally:
        listener.close()
        _stop(publisher)
        for proc in (recorder, sim_recorder):
            if proc.poll() is None:
                _stop(proc)
    assert rc == 0, err
    assert f'bag {bag} closed' in err

    meta, got = _read_bag(bag)
    assert meta['version'] == 9
    assert meta['ros_distro'] == 'jazzy'
    assert meta['storage_identifier'] == 'mcap'
    topics = {
        t['topic_metadata']['name']: t['topic_metadata'] for t in meta['topics_with_message_count']
    }
    # Exactly the mmr topics: /chatter (and /rosout, /parameter_events) are not recorded.
    assert set(topics) == set(TOPICS)
    for topic, md in topics.items():
        mod, name, _ = TOPICS[topic]
        assert md['type'] == f'{mod.split(".")[0]}/msg/{name}', topic
        assert md['type_description_hash'] == dds_hash[topic], topic
        # Offered QoS as the publisher declared it in mmr_ros.qos (docs/topics.md).
        want = 'reliable' if topic in RELIABLE else 'best_effort'
        assert [q['reliability'] for q in md['offered_qos_profiles']] == [want], topic

    for topic in TOPICS:
        bag_msgs = {index_of(topic, m): (stamp, m) for stamp, m, _ in got.get(topic, [])}
        heard = {index_of(topic, m): m for m in listener.got[topic]}
        if topic in RELIABLE:
            # Reliable: everything published is in the bag, and the listener heard the same.
            assert sorted(bag_msgs) == list(range(N)), topic
            assert sorted(heard) == list(range(N)), topic
        else:
            # Best effort: every sample the listener heard is in the bag (on loopback with
            # depth 100 nothing is expected to be lost; a loss would show as a missing index).
            assert set(heard) <= set(bag_msgs), (topic, sorted(set(heard) - set(bag_msgs)))
            assert set(bag_msgs) <= set(range(N)), topic
        for i, (stamp, m) in bag_msgs.items():
            # Content: field by field against the publisher's construction and the listener.
            assert plain(m) == plain(build(topic, i)), (topic, i)
            if i in heard:
                assert plain(m) == plain(heard[i]), (topic, i)
            # Receive time on the node clock (wall time here: no use_sim_time).
            assert t_start <= stamp <= t_end, (topic, i)
        print(f'{topic}: published {N}, bag {len(bag_msgs)}, listener {len(heard)}')

    # use_sim_time:=true: messages are stamped with the /clock time the recorder last heard.
    # /clock message i carries i s + 1000 i ns (build()), so every stamp lies in
    # [0, (N - 1) s + 1000 (N - 1) ns] and never decreases along /clock.
    assert sim_rc == 0, sim_err
    _, sim_got = _read_bag(sim_bag)
    last_clock = (N - 1) * 1_000_000_000 + 1000 * (N - 1)
    for topic, msgs in sim_got.items():
        assert all(0 <= stamp <= last_clock for stamp, _, _ in msgs), topic
    clock_stamps = [stamp for stamp, _, _ in sim_got['/clock']]
    assert clock_stamps == sorted(clock_stamps)
    assert clock_stamps[-1] >= (N - 2) * 1_000_000_000  # it followed /clock to the end


@pytest.mark.system
def test_sigint_sigterm_complete_sigkill_recoverable(tmp_path, ros_env):
    from rosbags.rosbag2 import Reader

    from mmr_bringup.recorder import recover_bag

    bags = {name: tmp_path / name for name in ('int', 'term', 'kill')}
    recorders = {name: _start_recorder(path, ros_env) for name, path in bags.items()}
    publisher = _start_publisher(ros_env, 0, 100.0, nsubs=3)  # without end, at 100 Hz
    try:
        _wait_line(publisher, 'MATCHED', 90)
        _go(publisher)
        time.sleep(3.0)
        t_kill = time.time_ns()
        recorders['kill'].send_signal(signal.SIGKILL)
        recorders['int'].send_signal(signal.SIGINT)
        recorders['term'].send_signal(signal.SIGTERM)
        results = {}
        for name, proc in recorders.items():
            _, err = proc.communicate(timeout=30)  # signalled above: only wait
            results[name] = (proc.returncode, err)
    finally:
        _stop(publisher)
        for proc in recorders.values():
            if proc.poll() is None:
                _stop(proc, signal.SIGKILL)
    assert results['int'][0] == 0, results['int'][1]
    assert results['term'][0] == 0, results['term'][1]
    assert results['kill'][0] == -signal.SIGKILL

    topic = '/mmr1/effort_command'  # reliable: no gaps expected
    steps = {}
    for name in ('int', 'term'):
        with Reader(bags[name]) as reader:  # complete: summary, footer, metadata.yaml
            assert reader.message_count > 0
        _, got = _read_bag(bags[name])
        steps[name] = {m.step: (stamp, raw) for stamp, m, raw in got[topic]}
        # Every command from the first to the last recorded one, none missing.
        assert sorted(steps[name]) == list(range(min(steps[name]), max(steps[name]) + 1))

    # SIGKILL: no metadata.yaml, no MCAP summary; recover_bag rebuilds the bag.
    assert not (bags['kill'] / 'metadata.yaml').exists()
    recover_bag(bags['kill'])
    _, got = _read_bag(bags['kill'])
    killed = {m.step: (stamp, raw) for stamp, m, raw in got[topic]}
    assert killed, 'nothing recovered'
    ref = steps['int']
    # What the SIGINT recorder received more than 1 s before the kill (2 × the 0.5 s flush
    # period) was flushed by the killed recorder too: it must all be back.
    old = {s for s, (stamp, _) in ref.items() if stamp < t_kill - 1_000_000_000}
    assert old, 'the run was too short to test recovery'
    assert old <= set(killed), sorted(old - set(killed))[:10]
    # Same bytes as received by the other recorder.
    for s, (_, raw) in killed.items():
        if s in ref:
            assert raw == ref[s][1], s
    lost_ms = (t_kill - max(stamp for stamp, _ in killed.values())) / 1e6
    print(f'SIGKILL: recovered {len(killed)} commands; newest {lost_ms:.0f} ms before the kill')


@pytest.mark.system
@pytest.mark.parametrize(
    ('params', 'message'),
    [
        (['-p', 'storage:=sqlite3'], "recorder: parameter storage='sqlite3': unsupported"),
        ([], 'exists already'),
        (['-p', 'flush_period:=0.0'], 'recorder: parameter flush_period=0.0: must be > 0 [s]'),
    ],
)
def test_bad_parameter_exits_with_one_message(tmp_path, ros_env, params, message):
    bag = tmp_path / 'bag'
    if message == 'exists already':
        bag.mkdir()
    proc = _start_recorder(bag, ros_env, *params)
    _, err = proc.communicate(timeout=60)
    rc = proc.returncode
    assert rc == 1
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert message in lines[0]
    if message != 'exists already':
        assert not bag.exists()  # nothing created on a bad parameter


if __name__ == '__main__':
    if len(sys.argv) == 6 and sys.argv[1] == 'pub':
        n, rate, nsubs, extra = int(sys.argv[2]), float(sys.argv[3]), *map(int, sys.argv[4:])
        sys.exit(_publisher_main(n, rate, nsubs, extra))
    print(__doc__, file=sys.stderr)
    sys.exit(2)
