# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The pure recorder core: topic set, ros2 bag command line, QoS choice, type definitions, bag
writing read back by rosbags, chunk flushes and crash recovery (no ROS graph needed)."""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
from ruamel.yaml import YAML

from mmr_bringup.recorder import (
    INFINITE_QOS_TIME,
    MMR_TOPIC_REGEX,
    BagRecorder,
    RecorderError,
    TypeRegistry,
    ament_msg_file,
    is_mmr_topic,
    offered_qos,
    recover_bag,
    ros2_bag_record_command,
    scan_mcap,
    subscription_policies,
)

INF = 2**63 - 1  # rmw's RMW_DURATION_INFINITE [ns], what rclpy reports for "no deadline"


def _qos(reliability: int, durability: int):
    # Policy values are the rmw enums: RELIABLE=1, BEST_EFFORT=2; TRANSIENT_LOCAL=1, VOLATILE=2.
    return offered_qos(
        history=1,
        depth=10,
        reliability=reliability,
        durability=durability,
        deadline_ns=INF,
        lifespan_ns=INF,
        liveliness=1,
        liveliness_lease_duration_ns=INF,
        avoid_ros_namespace_conventions=False,
    )


@pytest.mark.parametrize(
    ('topic', 'wanted'),
    [
        # docs/topics.md: every topic of the contract is in the default set ...
        ('/clock', True),
        ('/mmr1/joint_states', True),
        ('/mmr12/effort_command', True),
        ('/mmr3/controller_state', True),
        ('/object/state', True),
        ('/object/reference', True),
        ('/sim/status', True),
        ('/coordinator/status', True),
        ('/diagnostics', True),
        ('/robot_description', True),
        ('/tf', True),
        ('/tf_static', True),
        ('/sim/truth', True),
        # ... and nothing else: ROS infrastructure and foreign topics stay out.
        ('/rosout', False),
        ('/parameter_events', False),
        ('/chatter', False),
        ('/mmr/joint_states', False),
        ('/mmr1', False),
        ('/object', False),
        ('/sim/other', False),
        ('/clock2', False),
        ('/tf2', False),
    ],
)
def test_default_topic_set(topic, wanted):
    assert is_mmr_topic(topic) is wanted
    # The ros2 bag regex is the same set (ros2 bag record -e uses ECMAScript regex search; the
    # pattern is anchored so search and match agree).
    assert (re.search(MMR_TOPIC_REGEX, topic) is not None) is wanted


def test_ros2_bag_record_command():
    cmd = ros2_bag_record_command(Path('/tmp/run/bag'), None)
    # ros2 bag record (Jazzy) options: -s storage, -o output, -e regex.
    assert cmd == [
        'ros2',
        'bag',
        'record',
        '-s',
        'mcap',
        '-o',
        '/tmp/run/bag',
        '-e',
        MMR_TOPIC_REGEX,
    ]
    cmd = ros2_bag_record_command(Path('b'), ['/clock', '/mmr1/odom'], use_sim_time=True)
    assert cmd == [
        'ros2', 'bag', 'record', '-s', 'mcap', '-o', 'b', '--use-sim-time', '/clock', '/mmr1/odom'
    ]  # fmt: skip
    with pytest.raises(RecorderError, match='absolute'):
        ros2_bag_record_command(Path('b'), ['clock'])


def test_subscription_policies_follow_the_weakest_publisher():
    rel_vol, be_vol, rel_tl = _qos(1, 2), _qos(2, 2), _qos(1, 1)
    assert subscription_policies([rel_vol]) == (QosReliability.RELIABLE, QosDurability.VOLATILE)
    # A best-effort publisher is not heard by a reliable subscription: go best effort.
    assert subscription_policies([rel_vol, be_vol])[0] == QosReliability.BEST_EFFORT
    assert subscription_policies([rel_tl]) == (
        QosReliability.RELIABLE,
        QosDurability.TRANSIENT_LOCAL,
    )
    # Transient local only if every publisher keeps history for late joiners.
    assert subscription_policies([rel_tl, rel_vol])[1] == QosDurability.VOLATILE
    with pytest.raises(RecorderError, match='no publisher'):
        subscription_policies([])


def test_offered_qos_durations():
    q = offered_qos(
        history=1,
        depth=5,
        reliability=2,
        durability=2,
        deadline_ns=1_500_000_000,
        lifespan_ns=INF,
        liveliness=1,
        liveliness_lease_duration_ns=INF,
        avoid_ros_namespace_conventions=False,
    )
    assert (q.deadline.sec, q.deadline.nsec) == (1, 500_000_000)
    # rosbag2 writes an infinite duration as sec 2147483647, nsec 4294967295.
    assert q.lifespan == INFINITE_QOS_TIME == (2147483647, 4294967295)


@pytest.mark.parametrize(
    'msgtype',
    [
        'mmr_msgs/msg/JointEffortCommand',
        'mmr_msgs/msg/ObjectState',
        'mmr_msgs/msg/ControllerState',
        'mmr_msgs/msg/ContactReference',
        'sensor_msgs/msg/JointState',
        'nav_msgs/msg/Odometry',
        'rosgraph_msgs/msg/Clock',
    ],
)
def test_type_hashes_match_rosidl(msgtype):
    # Independent truth: the RIHS01 hash rosidl generated at build time, in the installed
    # share/<pkg>/msg/<Name>.json next to the .msg file.
    msg_file = ament_msg_file(msgtype)
    assert msg_file is not None, msgtype
    rosidl = json.loads(msg_file.with_suffix('.json').read_text())
    expected = next(h['hash_string'] for h in rosidl['type_hashes'] if h['type_name'] == msgtype)
    msgdef, rihs01 = TypeRegistry().definition(msgtype)
    assert rihs01 == expected
    # The definition is ros2msg text starting with the type's own fields.
    first_field = rosidl['type_description_msg']['type_description']['fields'][0]['name']
    assert re.search(rf'^\S+ {first_field}\b', msgdef.splitlines()[0])


def test_unknown_type_is_a_clear_error():
    reg = TypeRegistry(find_msg=lambda _t: None)
    with pytest.raises(RecorderError, match='unknown message type mmr_msgs/msg/ObjectState'):
        reg.definition('mmr_msgs/msg/ObjectState')


def _joint_state(ts, i: int) -> bytes:
    JS = ts.types['sensor_msgs/msg/JointState']
    H = ts.types['std_msgs/msg/Header']
    T = ts.types['builtin_interfaces/msg/Time']
    msg = JS(
        header=H(stamp=T(sec=i, nanosec=7 * i), frame_id='world'),
        name=['wheel_right_joint', 'joint_1'],
        position=np.array([0.25 * i, -1.0]),
        velocity=np.array([1.0, 2.0 * i]),
        effort=np.array([], dtype=np.float64),
    )
    return bytes(ts.serialize_cdr(msg, JS.__msgtype__))


def _effort(ts, i: int) -> bytes:
    M = ts.types['mmr_msgs/msg/JointEffortCommand']
    H = ts.types['std_msgs/msg/Header']
    T = ts.types['builtin_interfaces/msg/Time']
    msg = M(
        header=H(stamp=T(sec=0, nanosec=i), frame_id=''),
        step=i,
        name=['joint_1'],
        effort=np.array([0.5 * i]),
        velocity=np.array([0.1 * i]),
    )
    return bytes(ts.serialize_cdr(msg, M.__msgtype__))


def _write_bag(path: Path, n: int, flush_every: int, sizes: list[int] | None = None) -> None:
    bag = BagRecorder(path, flush_period=3600.0)
    js = bag.add_topic('/mmr1/joint_states', 'sensor_msgs/msg/JointState', [_qos(2, 2)])
    ec = bag.add_topic('/mmr1/effort_command', 'mmr_msgs/msg/JointEffortCommand', [_qos(1, 2)])
    ts = bag.types.typestore
    for i in range(n):
        bag.write(js, 1_000 + 10 * i, _joint_state(ts, i))
        bag.write(ec, 1_005 + 10 * i, _effort(ts, i))
        if (i + 1) % flush_every == 0:
            bag.flush()
            if sizes is not None:
                sizes.append((path / f'{path.name}_0.mcap').stat().st_size)
    bag.close()


def test_bag_round_trip_without_type_registration(tmp_path):
    path = tmp_path / 'bag'
    _write_bag(path, 30, 10)
    meta = YAML(typ='safe').load((path / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information'
    ]
    assert meta['version'] == 9
    assert meta['ros_distro'] == 'jazzy'
    assert meta['storage_identifier'] == 'mcap'
    assert meta['message_count'] == 60
    topics = {t['topic_metadata']['name']: t for t in meta['topics_with_message_count']}
    assert (
        topics['/mmr1/joint_states']['topic_metadata']['offered_qos_profiles'][0]['reliability']
        == 'best_effort'
    )
    assert topics['/mmr1/effort_command']['message_count'] == 30
    # A typestore that knows nothing of mmr_msgs: definitions must come from the bag.
    with AnyReader([path], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        got = [(c.topic, t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages()]
    assert len(got) == 60
    efforts = [m for topic, _, m in got if topic == '/mmr1/effort_command']
    # Expected values: the construction in _effort().
    assert [m.step for m in efforts] == list(range(30))
    np.testing.assert_array_equal([m.effort[0] for m in efforts], 0.5 * np.arange(30))
    states = [m for topic, _, m in got if topic == '/mmr1/joint_states']
    assert [m.header.stamp.nanosec for m in states] == [7 * i for i in range(30)]
    assert states[3].name == ['wheel_right_joint', 'joint_1']
    np.testing.assert_array_equal(states[3].position, [0.75, -1.0])
    # Timestamps are the ones given to write().
    assert [t for topic, t, _ in got if topic == '/mmr1/effort_command'] == [
        1_005 + 10 * i for i in range(30)
    ]


def test_bag_parameters_are_validated(tmp_path):
    (tmp_path / 'exists').mkdir()
    with pytest.raises(RecorderError, match='exists already'):
        BagRecorder(tmp_path / 'exists')
    with pytest.raises(RecorderError, match="storage 'sqlite3' is not supported"):
        BagRecorder(tmp_path / 'b', storage='sqlite3')
    with pytest.raises(RecorderError, match='chunk_size'):
        BagRecorder(tmp_path / 'b', chunk_size=0)
    with pytest.raises(RecorderError, match='flush_period'):
        BagRecorder(tmp_path / 'b', flush_period=0.0)
    (tmp_path / 'file').write_text('')
    with pytest.raises(RecorderError, match='cannot create its parent'):
        BagRecorder(tmp_path / 'file' / 'b')
    assert not (tmp_path / 'b').exists()


def test_bag_is_named_as_rosbag2_names_it(tmp_path):
    """<dir>_0.mcap, listed in metadata.yaml (ros2 bag reindex looks for <dir>_<N>.mcap);
    missing parent directories are created as `ros2 bag record -o` creates them."""
    path = tmp_path / 'runs' / 'today' / 'run1'
    _write_bag(path, 3, 3)
    assert sorted(f.name for f in path.iterdir()) == ['metadata.yaml', 'run1_0.mcap']
    meta = YAML(typ='safe').load((path / 'metadata.yaml').read_text())
    meta = meta['rosbag2_bagfile_information']
    assert meta['relative_file_paths'] == ['run1_0.mcap']
    assert [f['path'] for f in meta['files']] == ['run1_0.mcap']
    with Reader(path) as reader:
        assert reader.message_count == 6


def test_maybe_flush_follows_the_flush_period(tmp_path):
    now = [0.0]
    bag = BagRecorder(tmp_path / 'b', flush_period=0.5, clock=lambda: now[0])
    rec = bag.add_topic('/mmr1/effort_command', 'mmr_msgs/msg/JointEffortCommand')
    bag.write(rec, 1, _effort(bag.types.typestore, 1))
    mcap = tmp_path / 'b' / 'b_0.mcap'
    now[0] = 0.4
    assert not bag.maybe_flush()
    assert len(scan_mcap(mcap).messages) == 0  # still in the open chunk, in memory
    now[0] = 0.5
    assert bag.maybe_flush()
    # Flushed: a reader of the file (as after a SIGKILL) sees the message.
    assert len(scan_mcap(mcap).messages) == 1
    bag.close()


def test_chunk_size_closes_chunks(tmp_path):
    bag = BagRecorder(tmp_path / 'b', chunk_size=1000, flush_period=3600.0)
    rec = bag.add_topic('/mmr1/joint_states', 'sensor_msgs/msg/JointState')
    ts = bag.types.typestore
    mcap = tmp_path / 'b' / 'b_0.mcap'
    overhead = bag._storage.chunk.bio.tell()  # the schema and channel records, in the chunk
    n = 0
    while len(scan_mcap(mcap).messages) == 0:
        bag.write(rec, n, _joint_state(ts, n))
        n += 1
        assert n < 100
    one = len(_joint_state(ts, 0)) + 31  # message record: 9 header + 22 fixed bytes + data
    # The first chunk closes on the first write that takes it past 1000 bytes.
    assert overhead + (n - 1) * one <= 1000 < overhead + n * one
    bag.close()


@pytest.mark.parametrize('extra', [0, 1, 9, 200])
def test_recover_keeps_every_flushed_chunk(tmp_path, extra):
    full = tmp_path / 'full'
    sizes: list[int] = []
    _write_bag(full, 40, 10, sizes)  # four chunks of 10 + 10 messages, file size after each
    # A SIGKILL after the 3rd flush while the 4th chunk was being written: the file ends at the
    # 3rd chunk's end plus `extra` bytes of the next one.
    crashed = tmp_path / 'crashed'
    crashed.mkdir()
    data = (full / 'full_0.mcap').read_bytes()
    (crashed / 'crashed_0.mcap').write_bytes(data[: sizes[2] + extra])
    assert recover_bag(crashed) == crashed
    with Reader(crashed) as reader:
        assert reader.message_count == 60  # 3 chunks × (10 joint states + 10 commands)
        assert reader.ros_distro == 'jazzy'
        got = list(reader.messages())
    with Reader(full) as reader:
        want = list(reader.messages())[:60]
    # Same topics, timestamps and CDR bytes as the intact bag.
    assert [(c.topic, t, bytes(d)) for c, t, d in got] == [
        (c.topic, t, bytes(d)) for c, t, d in want
    ]
    assert (crashed / 'crashed_0.mcap.truncated').stat().st_size == sizes[2] + extra
    assert sorted(f.name for f in crashed.iterdir()) == [
        'crashed_0.mcap',
        'crashed_0.mcap.truncated',
        'metadata.yaml',
    ]
    # Type hashes survive (channel metadata topic_type_hash).
    with Reader(crashed) as r1, Reader(full) as r2:
        assert {c.topic: c.digest for c in r1.connections} == {
            c.topic: c.digest for c in r2.connections
        }


def test_recover_complete_bag_is_a_no_op(tmp_path):
    path = tmp_path / 'bag'
    _write_bag(path, 5, 5)
    before = (path / 'bag_0.mcap').read_bytes()
    assert recover_bag(path) == path
    assert (path / 'bag_0.mcap').read_bytes() == before
    assert not (path / 'bag_0.mcap.truncated').exists()


@pytest.mark.system
@pytest.mark.parametrize(
    'command',
    [[sys.executable, '-m', 'mmr_bringup.recorder', 'recover'], ['mmr', 'bag', 'recover']],
    ids=['python-m', 'mmr-bag'],
)
def test_recover_command_line(tmp_path, command):
    full = tmp_path / 'full'
    sizes: list[int] = []
    _write_bag(full, 20, 10, sizes)
    crashed = tmp_path / 'crashed'
    crashed.mkdir()
    shutil.copyfile(full / 'full_0.mcap', crashed / 'crashed_0.mcap')
    with open(crashed / 'crashed_0.mcap', 'r+b') as f:
        f.truncate(sizes[0] + 50)
    run = subprocess.run(
        [*command, str(crashed)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 0, run.stderr
    assert 'recovered, 20 messages' in run.stdout  # first chunk: 10 + 10
    bad = subprocess.run(
        [*command, str(tmp_path / 'none')],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 1
    assert bad.stderr.strip() == f'recorder: {tmp_path / "none"} is not a bag directory'
