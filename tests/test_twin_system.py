# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""``mmr run ... --backend hw --twin``: the unchanged graph against the lab twin (mmr_sim.twin),
a PyBullet world of the two Mob_ETS robots and the object behind the real wire protocols, with a
fault injected by the twin: what the hw node reads back is the physics, and each fault ends in
the team's safe state, in the twin's physics, within its stated time, with the run failing and
saying why (docs/hw.md "Twin").

The scenario is ch4_exp_lab, ch4_exp at the lab's printed 15 ms sampling (this machine holds
real time at 15 ms, not at 5 ms: docs/sim.md), the twin's physics at its default 500 Hz, and
the faults come 0.1 s after the physics starts.
"""

import json
import math
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from graph_run import mmr_run, timeout_mark

pytestmark = [pytest.mark.system, timeout_mark(runs=3)]

SCENARIO = 'ros2_ws/src/mmr_bringup/scenarios/ch4_exp_lab.yaml'
FAULT_AT = 0.1  # [s] after the release of the twin's physics
RADIO_TIMEOUT = 0.5  # [s] hw_config default: no telemetry this long -> team stop
BOARD_WATCHDOG = 0.25  # [s] hw_config default, sent to the boards by Config


def _bag_first_object_state(bag: Path):
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == '/object/state']
        for conn, _, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            p = m.pose.position
            return np.array([p.x, p.y, p.z])
    raise AssertionError('no /object/state in the bag')


def _first(record: dict, key: str, pred, after: float) -> float | None:
    """The first wall time after ``after`` at which ``pred(record[key][k])`` holds."""
    for w, v in zip(record['wall'], record[key], strict=True):
        if w >= after and pred(v):
            return w
    return None


@pytest.mark.parametrize(
    ('fault', 'says'),
    [
        (f'radio_silent@{FAULT_AT}:2.0', 'radio silent'),
        (f'servo_overload@{FAULT_AT}:mmr2:2', 'overload'),
        (f'supply@{FAULT_AT}:10000', 'undervoltage'),
    ],
    ids=['radio_silent_2s', 'servo_overload', 'supply_sag'],
)
def test_a_twin_fault_ends_in_the_teams_safe_state(tmp_path, ros_env, fault, says):
    out = tmp_path / 'run'
    run = mmr_run(
        ['run', SCENARIO, '--backend', 'hw', '--twin', '--twin-fault', fault]
        + ['--duration', '6', '--out', str(out)],
        ros_env,
    )
    logs = '\n'.join(f'--- {p.name}\n{p.read_text()[-2500:]}' for p in (out / 'logs').glob('*'))
    assert run.returncode == 1, f'{run.stdout}\n{run.stderr}\n{logs}'
    assert says in run.stderr, run.stderr
    summary = json.loads((out / 'twin.json').read_text())
    record = json.loads((out / 'twin_record.json').read_text())
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['twin']['physics_steps'] == summary['physics_steps'] > 0
    # The twin stood for the lab: it kept the wall clock within its limit.
    assert summary['real_time_held'], summary
    # What the hw node made of the wire (encoders, odometry, servo tables, robot 1's forward
    # kinematics) is the twin's physics: the object where the twin has it, to the 4096-tick
    # quantisation of the servos (1.5 mrad on about 0.5 m of arm).
    truth = np.array(record['object_position'][0])
    estimate = _bag_first_object_state(out / 'bag')
    assert np.linalg.norm(estimate - truth) < 2e-3, (estimate, truth)
    (fault_wall, what), *_ = record['faults']
    assert fault_wall - summary['released_at'] == pytest.approx(FAULT_AT, abs=0.05), what
    # The safe state, in the physics: every servo of the team torque-off, every board's bridge
    # off (duty 0), within the stated time of the fault.
    torque_off = _first(record, 'torque_on', lambda v: sum(v) == 0, fault_wall)
    bridges_off = _first(record, 'wheels', lambda v: all(w[1] == 0.0 for w in v), fault_wall)
    assert torque_off is not None and bridges_off is not None, record['torque_on'][-5:]
    if fault.startswith('radio_silent'):
        # The boards stop on their own watchdog (nothing reaches them); the hw node latches the
        # team stop once no telemetry came for radio_timeout, and turns the servos off over
        # their buses (not over the radio).
        assert bridges_off - fault_wall < BOARD_WATCHDOG + 0.1, bridges_off - fault_wall
        assert torque_off - fault_wall < RADIO_TIMEOUT + 0.3, torque_off - fault_wall
    elif fault.startswith('supply'):
        # The boards flag undervoltage in their next telemetry (50 ms); the hw node reports it
        # as an error, and the run's watcher stops the graph: the hw node's safe stop.
        assert torque_off - fault_wall < 1.5, torque_off - fault_wall
        assert bridges_off - fault_wall < 1.5, bridges_off - fault_wall
    else:
        # The hw node reads the alarm in the next bus cycle and stops the whole team: the other
        # servos off at once, the wheels by a disabled command (one base period, 50 ms) or, at
        # the latest, the boards' watchdog.
        assert torque_off - fault_wall < 0.2, torque_off - fault_wall
        assert bridges_off - fault_wall < BOARD_WATCHDOG + 0.1, bridges_off - fault_wall
    # Nothing keeps pushing. With the servos off the arms go limp and the object drops (onto
    # the arms and platforms: measured 0.42 -> 0.2 m), shoving the platforms, whose wheels only
    # brake on their motors' back-EMF with the bridges off: they come to rest within 1.5 s
    # (0.25 m/s peak, 0.02 m/s after 1.5 s, measured).
    speeds = [
        max(v)
        for w, v in zip(record['wall'], record['platform_speed'], strict=True)
        if w > max(torque_off, bridges_off) + 1.5
    ]
    assert speeds and max(speeds) < 0.05, speeds[:10]
    assert math.isfinite(summary['grasp_error_max_m'])


#: A corrupted burst of this many board frames (about 0.2 s of the two boards' telemetry).
BURST = 8


def test_a_short_silence_and_a_corrupted_burst_are_ridden_through(tmp_path, ros_env):
    """Faults within the stated limits stop nothing: the radio silent for 0.2 s (under the hw
    node's 0.5 s radio timeout; the boards' 0.25 s watchdog may trip for the one base period
    until the next command re-enables them: docs/hw_protocol.md) and a burst of corrupted board
    frames (dropped on their checksum and counted, never taken for telemetry). The run
    completes, every servo keeps its torque, and the object stays carried in the physics."""
    out = tmp_path / 'run'
    run = mmr_run(
        ['run', SCENARIO, '--backend', 'hw', '--twin']
        + ['--twin-fault', 'radio_silent@1.0:0.2', '--twin-fault', f'corrupt@2.5:{BURST}']
        + ['--duration', '5', '--out', str(out)],
        ros_env,
    )
    logs = '\n'.join(f'--- {p.name}\n{p.read_text()[-2500:]}' for p in (out / 'logs').glob('*'))
    assert run.returncode == 0, f'{run.stdout}\n{run.stderr}\n{logs}'
    metrics = json.loads((out / 'metrics.json').read_text())
    summary = json.loads((out / 'twin.json').read_text())
    record = json.loads((out / 'twin_record.json').read_text())
    assert metrics['complete'] is True and summary['real_time_held'], summary
    released = summary['released_at']
    faults = [(round(w - released, 1), what) for w, what in record['faults']]
    assert [f[1] for f in faults] == [
        'radio silent for 0.2 s',
        'radio back',
        f'{BURST} corrupted board frames',
    ], faults
    assert [f[0] for f in faults] == pytest.approx([1.0, 1.2, 2.5], abs=0.05), faults
    # The team never stopped: all eight servos in torque mode through the run (its end is
    # the graph's stop, then the safe state the twin records after it): up to 0.1 s before the
    # trajectory's end, from the coordinator's start (wall time on hw). Not the twin's release
    # + 4.5 s: on a slow CI the release came 1.1 s after that start, the end's safe state 3.98 s
    # after the release.
    started = re.search(
        r'running from t = ([0-9.]+) s', (out / 'logs' / 'coordinator.log').read_text()
    )
    assert started, 'the coordinator never started the trajectory'
    until = float(started.group(1)) + 5.0 - 0.1
    assert until > released + 2.5 + 0.5, (until, released)  # the faults are inside it
    on = [sum(v) for w, v in zip(record['wall'], record['torque_on'], strict=True) if w < until]
    assert on and min(on) == 8, sorted(set(on))
    # The burst: every corrupted frame the twin sent was dropped and counted by the hw node
    # (the host radio's frame errors, shared by the boards behind it).
    radio, link = summary['radio'], metrics['hw_link']
    assert radio['corrupted'] == BURST, radio
    assert [v['frame_errors'] for v in link['robots'].values()] == [BURST, BURST], link
    # The link figures: a command's age at its board is part of its round trip, which adds
    # at least the way back (10 ms of latency). The bus cycle is a figure, not asserted: on
    # this shared machine beside the twin it overran the 15 ms period in 3 % of the cycles.
    for r, v in link['robots'].items():
        assert v['command_rtts'] > 50, (r, v)
        assert radio['command_age_p50_s'] + 0.01 < v['command_rtt_p50_s'], (r, v, radio)
    # Carried: the object in the physics stayed on its reference (a dropped one falls 0.2 m).
    truth = metrics['twin']['truth']
    assert truth['position_max_m'] < 0.02, truth
    # The hw node's estimate of the object (robot 1's kinematics on its odometry, carried
    # from the encoder sample to the present) stayed on the physics through both faults
    # (measured 1.8 mm; 3.6 mm without the carrying, which the core's test catches; the slow
    # first 5 s of the trajectory hide it here, not the 23-28 mm of 12 s runs: docs/hw.md).
    assert truth['estimate_gap_max_m'] < 0.01, truth

    def rtt(key):
        return [round(v[key] * 1e3, 1) for v in link['robots'].values()]

    print(
        f'\nsilence 0.2 s + {BURST} corrupted frames: object in the physics RMS '
        f'{truth["position_rms_m"] * 1e3:.2f} / max {truth["position_max_m"] * 1e3:.2f} mm, '
        f'estimate gap max {truth["estimate_gap_max_m"] * 1e3:.2f} mm, '
        f'twin lag max {summary["lag_max_s"] * 1e3:.1f} ms; command age at the boards p50/p99 '
        f'{radio["command_age_p50_s"] * 1e3:.1f}/{radio["command_age_p99_s"] * 1e3:.1f} ms, '
        f'round trip p50/p99 {rtt("command_rtt_p50_s")}/{rtt("command_rtt_p99_s")} ms, '
        f'bus cycle p99 {link["bus_cycle_time_p99_s"] * 1e3:.2f} ms'
    )


def test_mmr_twin_on_its_own_opens_the_labs_ports_and_stops_on_ctrl_c(tmp_path, ros_env):
    """``mmr twin``: the twin of a scenario without a run, its ports linked in --out for a hw
    node started by hand, the lab config with only the ports replaced; Ctrl-C ends it with its
    figures (held all along: nobody commanded an arm)."""
    import yaml

    out = tmp_path / 'twin'
    proc = subprocess.Popen(
        ['mmr', 'twin', 'ch4_exp_lab', '--out', str(out)],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        end = time.monotonic() + 120.0
        while not (out / 'twin_hw.yaml').exists():
            assert proc.poll() is None, proc.stdout.read()
            assert time.monotonic() < end, 'no twin_hw.yaml within 120 s'
            time.sleep(0.1)
        cfg = yaml.safe_load((out / 'twin_hw.yaml').read_text())
        lab = yaml.safe_load(Path('ros2_ws/src/mmr_hw/config/hw_lab.yaml').read_text())
        assert cfg['base_port'] == os.path.realpath(out / 'base')
        for name in ('mmr1', 'mmr2'):
            assert cfg['robots'][name]['dynamixel_port'] == os.path.realpath(out / f'dxl_{name}')
            assert cfg['robots'][name]['base_address'] == lab['robots'][name]['base_address']
        # Only the ports differ from the lab's file.
        for key in ('base_port',):
            cfg.pop(key), lab.pop(key)
        for name in ('mmr1', 'mmr2'):
            cfg['robots'][name].pop('dynamixel_port'), lab['robots'][name].pop('dynamixel_port')
        assert cfg == lab
    finally:
        proc.send_signal(signal.SIGINT)
        text, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0, text
    summary = json.loads((out / 'twin.json').read_text())
    assert summary['exit'] == 'ok' and summary['physics_steps'] == 0
    assert summary['released_at'] is None, summary
    assert not (out / 'base').exists()  # the links go with the twin
