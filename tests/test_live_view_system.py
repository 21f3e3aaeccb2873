# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""``mmr run --live``: a real Foxglove WebSocket client (``websockets``) during a run.

It connects while the graph runs (``live_view`` node, mmr_bringup.live_view_node), checks the
advertised channels (``cdr`` with the ``ros2msg`` schema the bag stores too), subscribes, and
decodes what it receives with rclpy into the message types; a second client, connecting once
the run is under way, still gets the latched /robot_description. Then the same run without
the live view: lockstep is deterministic, so a connected client changes nothing in the run.

Two identical lockstep runs are equal step by step, but not in metrics.json: ``mmr run``
stops the graph by the wall clock once the duration is reached, so a run holds a few steps
more or fewer (2.000 … 2.014 s) and the metrics of the last window differ in the fourth
digit. The comparison is therefore of the two recorded bags over the steps both hold.
"""

from __future__ import annotations

import json
import socket
import struct
import time
from contextlib import ExitStack

import pytest
import yaml
from graph_run import draw_domain, graph_env, mmr_run, start, timeout_mark

# Two short runs (2 s of sim time) of the graph, limited by their progress (graph_run).
pytestmark = [pytest.mark.system, timeout_mark(runs=2)]

SUBPROTOCOL = 'foxglove.sdk.v1'
#: The status the server answers a subscription with when it has sent a channel's advertise
#: but not yet registered the channel for this client (foxglove-sdk 0.30.3 sends first,
#: registers after: measured with three busy processes on two cores, 5 % of subscriptions
#: sent right after their advertise were refused so). The Foxglove app subscribes when a panel
#: asks, long after; a client subscribing at once must subscribe again.
UNKNOWN = 'Unknown channel ID: '
TOPICS = ('/object/state', '/mmr1/joint_states', '/tf', '/robot_description')
RUN = ['run', 'ch4_sim', '--duration', '2']


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def _msg_class(type_name: str):
    pkg, sub, name = type_name.split('/')
    return getattr(__import__(f'{pkg}.{sub}', fromlist=[name]), name)


class _Client:
    """A minimal Foxglove WebSocket client: serverInfo, advertise, subscribe, message data."""

    def __init__(self, conn) -> None:
        self.conn = conn
        self.server_info: dict | None = None
        self.channels: dict[str, dict] = {}  # topic -> advertised channel
        self.subs: dict[int, str] = {}  # subscription id -> topic
        self.refused: set[int] = set()  # channel ids the server called unknown

    def poll(self, timeout: float) -> tuple[str, bytes] | None:
        """(topic, payload) of one message data frame, else None (text frames are handled)."""
        try:
            frame = self.conn.recv(timeout=timeout)
        except TimeoutError:
            return None
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg['op'] == 'serverInfo':
                self.server_info = msg
            elif msg['op'] == 'advertise':
                self.channels.update({c['topic']: c for c in msg['channels']})
            elif msg['op'] == 'status' and msg['message'].startswith(UNKNOWN):
                self.refused.add(int(msg['message'][len(UNKNOWN) :]))
            return None
        if frame[0] != 0x01:  # only message data (0x01) is asked for
            return None
        sub_id, _ = struct.unpack_from('<IQ', frame, 1)
        return self.subs[sub_id], frame[13:]

    def subscribe(self, topics) -> None:
        subs = []
        for topic in topics:
            sid = len(self.subs) + 1
            self.subs[sid] = topic
            subs.append({'id': sid, 'channelId': self.channels[topic]['id']})
        self.conn.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))

    def resubscribe_refused(self) -> list[str]:
        """Subscribe again to the channels the server refused as unknown; their topics."""
        topics = [t for t, c in self.channels.items() if c['id'] in self.refused]
        self.refused.clear()
        if topics:
            self.subscribe(topics)
        return topics


def _connect(run, port: int):
    """A client connection once the server accepts, polled while the run goes on."""
    from websockets.sync.client import connect

    while run.poll() is None:
        try:
            return connect(
                f'ws://127.0.0.1:{port}', subprotocols=[SUBPROTOCOL], max_size=None, open_timeout=10
            )
        except OSError:  # not listening yet
            time.sleep(0.1)
    raise AssertionError('the run ended before the live view accepted a connection')


def _live_session(run, port: int) -> dict:
    """Connect, subscribe to TOPICS and collect the decoded messages until the run ends; a
    second client subscribes to /robot_description once /object/state flows."""
    from rclpy.serialization import deserialize_message
    from websockets.exceptions import ConnectionClosed

    got: dict[str, list] = {t: [] for t in TOPICS}
    late_got: list = []
    subscribed = False
    with ExitStack() as stack:
        conn = stack.enter_context(_connect(run, port))
        assert conn.subprotocol == SUBPROTOCOL
        client, late = _Client(conn), None
        while run.poll() is None:
            try:
                item = client.poll(0.2)
            except ConnectionClosed:  # the node stopped with the run
                break
            if not subscribed and all(t in client.channels for t in TOPICS):
                client.subscribe(TOPICS)
                subscribed = True
            for topic in client.resubscribe_refused():
                print(f'live view: {topic} refused as an unknown channel: subscribed again')
            if item is not None:
                topic, payload = item
                cls = _msg_class(client.channels[topic]['schemaName'])
                got[topic].append(deserialize_message(payload, cls))
            if late is None and len(got['/object/state']) >= 10:
                late = _Client(stack.enter_context(_connect(run, port)))
                while '/robot_description' not in late.channels and run.poll() is None:
                    late.poll(0.2)
                late.subscribe(['/robot_description'])
            if late is not None and not late_got:
                late.resubscribe_refused()
                try:
                    item = late.poll(0.01)
                except ConnectionClosed:
                    item = None
                if item is not None:
                    late_got.append(deserialize_message(item[1], _msg_class('std_msgs/msg/String')))
    return {'info': client.server_info, 'channels': client.channels, 'got': got, 'late': late_got}


@pytest.fixture(scope='module')
def live_runs(tmp_path_factory):
    """The run with a connected client, then the same run without the live view."""
    domain = draw_domain()
    port = _free_port()
    out = tmp_path_factory.mktemp('live') / 'run'
    args = [*RUN, '--live-port', str(port), '--out', str(out), '--domain-id', str(domain)]
    run = start(args, graph_env(domain))
    try:
        session = _live_session(run, port)
    finally:
        live = run.wait()
    plain_out = tmp_path_factory.mktemp('plain') / 'run'
    plain = mmr_run([*RUN, '--out', str(plain_out), '--domain-id', str(domain)], graph_env(domain))
    return live, session, plain


def test_a_client_gets_the_topics_decoded(live_runs):
    from mmr_bringup.recorder import TypeRegistry
    from mmr_description import ACTUATED_JOINTS

    live, session, _ = live_runs
    assert live.returncode == 0, live.stdout[-3000:] + live.stderr[-3000:]
    assert f'live view: ws://127.0.0.1:{live.args[live.args.index("--live-port") + 1]}' in (
        live.stdout
    )
    assert session['info'] is not None and session['info']['name'] == 'mmr'
    types = TypeRegistry()
    for topic, msgtype in (
        ('/object/state', 'mmr_msgs/msg/ObjectState'),
        ('/mmr1/joint_states', 'sensor_msgs/msg/JointState'),
        ('/tf', 'tf2_msgs/msg/TFMessage'),
        ('/robot_description', 'std_msgs/msg/String'),
    ):
        ch = session['channels'][topic]
        assert (ch['encoding'], ch['schemaName'], ch['schemaEncoding']) == (
            'cdr',
            msgtype,
            'ros2msg',
        )
        assert ch['schema'] == types.definition(msgtype)[0]
    assert 'MSG: std_msgs/Header' in session['channels']['/object/state']['schema']
    got = session['got']
    counts = {t: len(v) for t, v in got.items()}
    print(f'live view: messages received per topic {counts}')
    assert counts['/object/state'] >= 10 and counts['/mmr1/joint_states'] >= 10, counts
    assert counts['/tf'] >= 3 and counts['/robot_description'] >= 1, counts
    # ch4_sim starts the object at (2.0, 0.5, 1.0); in 2 s it moves a few cm at most.
    for m in got['/object/state']:
        p = m.pose.position
        assert abs(p.x - 2.0) < 0.1 and abs(p.y - 0.5) < 0.1 and abs(p.z - 1.0) < 0.05, p
        assert m.header.frame_id == 'world'
    assert all(list(m.name) == list(ACTUATED_JOINTS) for m in got['/mmr1/joint_states'])
    assert all(len(m.effort) == len(ACTUATED_JOINTS) for m in got['/mmr1/joint_states'])
    children = {t.child_frame_id for m in got['/tf'] for t in m.transforms}
    assert 'mmr1/base_link' in children, children
    assert '<link name="mmr1/grasp"' in got['/robot_description'][-1].data
    # Latched: a client connecting once the run is under way still gets the description.
    assert len(session['late']) == 1 and '<link name="mmr1/grasp"' in session['late'][0].data


def test_a_connected_client_leaves_the_run_unchanged(live_runs):
    import numpy as np

    from mmr_bringup.report_data import read_run

    live, _, plain = live_runs
    assert live.returncode == 0, live.stdout[-3000:] + live.stderr[-3000:]
    assert plain.returncode == 0, plain.stdout[-3000:] + plain.stderr[-3000:]
    assert live.metrics['exit_codes'].get('live_view') == 0, live.metrics['exit_codes']
    assert 'live_view' not in plain.metrics['exit_codes']
    for key in ('missed_commands_sim', 'rejected_commands_sim'):
        assert live.metrics[key] == plain.metrics[key], key
    a, b = read_run(live.out), read_run(plain.out)
    n = min(len(a.t), len(b.t))
    period = yaml.safe_load((live.out / 'scenario.yaml').read_text())['control_period']
    assert n >= 0.99 * 2.0 / period, (len(a.t), len(b.t), period)  # the whole 2 s
    print(f'live view: {n} steps compared ({len(a.t)} with the client, {len(b.t)} without)')
    assert np.array_equal(a.t[:n], b.t[:n])
    assert np.array_equal(a.p_act[:n], b.p_act[:n])
    assert np.array_equal(a.R_act[:n], b.R_act[:n])
    assert np.array_equal(a.p_des[:n], b.p_des[:n])
    # Wrenches and joint states are best effort: a bag may miss a sample (then that step's
    # wrenches are NaN, and the effort series is one shorter). Compared where both bags hold
    # the sample, which must then be bit-identical: the measured contact wrenches themselves.
    # (Not the internal force derived from them: read_run multiplies all of a run's rows at
    # once, and numpy's product of 403 and of 409 rows differed by 4.4e-16 in the last common
    # row, CI31 and CI33, with the wrenches identical.)
    ca, cb = a.contact_wrench[:n], b.contact_wrench[:n]
    both = np.isfinite(ca).all(axis=1) & np.isfinite(cb).all(axis=1)
    assert both.sum() >= 0.95 * n, both.sum()
    assert np.array_equal(ca[both], cb[both])
    for robot in ('mmr1', 'mmr2'):
        ea, eb = a.robot[robot], b.robot[robot]
        _, ia, ib = np.intersect1d(ea.effort_t, eb.effort_t, return_indices=True)
        assert len(ia) >= 0.95 * n and np.array_equal(ea.effort[ia], eb.effort[ib]), robot


#: Types of the topics the layout plots (docs/topics.md).
LAYOUT_TOPICS = {
    '/object/state': 'mmr_msgs/msg/ObjectState',
    '/object/reference': 'mmr_msgs/msg/ObjectReference',
    '/mmr1/ee_wrench': 'geometry_msgs/msg/WrenchStamped',
    '/mmr2/ee_wrench': 'geometry_msgs/msg/WrenchStamped',
    '/mmr1/joint_states': 'sensor_msgs/msg/JointState',
    '/mmr2/joint_states': 'sensor_msgs/msg/JointState',
    '/sim/status': 'mmr_msgs/msg/SimStatus',
    '/coordinator/status': 'mmr_msgs/msg/CoordinatorStatus',
}


def _resolve(path: str) -> str:
    """The rosidl type of a Foxglove message path ``/topic.field[i].field``; KeyError if not."""
    import re

    topic, _, fields = path.partition('.')
    cls = _msg_class(LAYOUT_TOPICS[topic])
    kind = LAYOUT_TOPICS[topic]
    for part in fields.split('.') if fields else []:
        name, index = re.fullmatch(r'(\w+)(?:\[(\d+)\])?', part).groups()
        kind = cls.get_fields_and_field_types()[name]
        if index is not None:
            fixed = re.fullmatch(r'(\w+)\[(\d+)\]', kind)
            assert kind.startswith('sequence<') or (fixed and int(index) < int(fixed[2])), path
            kind = fixed[1] if fixed else kind[len('sequence<') : -1]
        if '/' in kind:
            pkg, name = kind.split('/')
            cls = _msg_class(f'{pkg}/msg/{name}')
    return kind


def test_the_foxglove_layout_names_fields_that_exist():
    import pathlib

    from mmr_description import ACTUATED_JOINTS

    doc = pathlib.Path(__file__).resolve().parent.parent / 'docs' / 'foxglove' / 'mmr.json'
    layout = json.loads(doc.read_text())
    assert set(layout) == {'configById', 'layout', 'globalVariables', 'userNodes', 'playbackConfig'}
    panels = layout['configById']

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node['first']) + leaves(node['second'])

    assert sorted(leaves(layout['layout'])) == sorted(panels)
    three_d = panels['3D!mmr']
    assert three_d['followTf'] == 'world'
    assert {'/tf', '/robot_description'} <= set(three_d['topics'])
    kinds = ('Plot', 'StateTransitions')
    paths = [p['value'] for k, c in panels.items() if k.split('!')[0] in kinds for p in c['paths']]
    assert '/object/state.pose.position.z' in paths and '/sim/status.mode' in paths
    for path in paths:
        assert _resolve(path) in ('double', 'string'), path
    assert _resolve(panels['RawMessages!sim_status']['topicPath']) == 'mmr_msgs/msg/SimStatus'
    # joint_states.effort[k] is ACTUATED_JOINTS[k]: the labels name the right joints.
    for p in panels['Plot!joint_efforts']['paths']:
        k = int(p['value'].split('[')[1].rstrip(']'))
        assert p['label'].split()[-1] == ACTUATED_JOINTS[k], p
