# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Every mmr_msgs type crosses DDS between two OS processes with every field intact."""

import json
import pathlib
import random
import signal
import subprocess
import sys

import pytest

HERE = pathlib.Path(__file__).parent
sys.path.insert(0, str(HERE))
import msg_peer  # noqa: E402

MSG_DIR = HERE.parent / 'ros2_ws' / 'src' / 'mmr_msgs' / 'msg'
TYPES = sorted(f'mmr_msgs/{p.stem}' for p in MSG_DIR.glob('*.msg'))


def test_every_message_file_is_tested():
    # The message set named by the workspace issue must all exist.
    names = {t.split('/')[1] for t in TYPES}
    assert {
        'JointEffortCommand',
        'ObjectReference',
        'ContactReference',
        'ObjectState',
        'ControllerState',
    } <= names


@pytest.mark.system
@pytest.mark.parametrize('type_name', TYPES)
def test_roundtrip_between_processes(type_name, ros_env):
    seed = 1234
    topic = '/test_' + type_name.split('/')[1].lower()
    peer = str(HERE / 'msg_peer.py')
    pub = subprocess.Popen(
        [sys.executable, peer, 'pub', type_name, topic, str(seed)],
        env=ros_env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        sub = subprocess.run(
            [sys.executable, peer, 'sub', type_name, topic],
            env=ros_env,
            capture_output=True,
            text=True,
            timeout=60,
        )
    finally:
        pub.send_signal(signal.SIGINT)
        _, pub_err = pub.communicate(timeout=20)
    assert sub.returncode == 0, sub.stderr
    assert pub.returncode == 0, pub_err
    received = json.loads(sub.stdout.strip().splitlines()[-1])
    # Expected: the same seeded fill, computed here independently of both processes.
    expected = msg_peer.dump(msg_peer.fill(msg_peer.msg_class(type_name)(), random.Random(seed)))
    assert received == expected


def test_fill_sets_every_field_to_non_default():
    # Guards the round trip against a fill that leaves fields at their defaults (which would
    # survive any transport trivially).
    rng = random.Random(7)
    for type_name in TYPES:
        cls = msg_peer.msg_class(type_name)
        filled = msg_peer.dump(msg_peer.fill(cls(), rng))
        default = msg_peer.dump(cls())
        for field in cls.get_fields_and_field_types():
            assert filled[field] != default[field], f'{type_name}.{field}'
