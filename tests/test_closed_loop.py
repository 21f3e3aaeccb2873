# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Closed loop in simulation (lockstep): the Ch. 4 scenario with 30 % mismatch, VDC vs computed
torque, three robots, and bad input stopping at start-up.

Each run is the real graph — sim, coordinator, one controller per robot, recorder — started by
``mmr run`` as separate processes over DDS in the test's own domain.
"""

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import yaml
from graph_run import mmr_run, paired_to_the_end, timeout_mark

from mmr_ros.node_main import FINISHED_EXIT_CODES

# Whole 22 s runs of the graph, a few minutes each on a busy 2-core machine: limited by their
# progress (graph_run); pytest-timeout a backstop behind that, for the two runs of ch4_runs.
pytestmark = [pytest.mark.system, timeout_mark(runs=2)]

ROOT = pathlib.Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / 'ros2_ws' / 'src' / 'mmr_bringup' / 'scenarios'


def _leftovers(marker: str) -> list[str]:
    out = subprocess.run(['pgrep', '-af', marker], capture_output=True, text=True).stdout
    return [line for line in out.splitlines() if 'pgrep' not in line]


@pytest.fixture(scope='module')
def ch4_runs(ch4_vdc_run, graph_runs):
    """Full Ch. 4 simulation runs (22 s of sim time) with VDC (recorded, the session's shared
    run) and computed torque."""
    assert not _leftovers(str(ch4_vdc_run[0])), 'processes left running after the run'
    runs = {'vdc': ch4_vdc_run}
    proc = graph_runs.get('ch4_sim', '--law', 'computed_torque', '--no-record')
    out = proc.out
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert not _leftovers(str(out)), 'processes left running after the run'
    runs['computed_torque'] = (out, json.loads((out / 'metrics.json').read_text()), proc.stdout)
    return runs


def test_vdc_tracks_the_ch4_trajectory_under_mismatch(ch4_runs):
    out, m, stdout = ch4_runs['vdc']
    # Acceptance: RMS after 2 s below 10 mm and 0.02 rad (goal reported: < 2 mm, < 0.005 rad).
    assert m['position_rms_m'] < 0.010, m
    assert m['orientation_rms_rad'] < 0.02, m
    assert m['complete'] and all(c in FINISHED_EXIT_CODES for c in m['exit_codes'].values()), m
    # The whole trajectory was run, every period paired.
    assert paired_to_the_end(m, 22.0), m
    assert m['missed_commands_sim'] == 0
    # At the design's 200 Hz, every driven wheel on the ground the whole run (issue 15: on the
    # 0.5 m half-track plant one lost it for 4 s, and 200 Hz diverged).
    assert yaml.safe_load((out / 'scenario.yaml').read_text())['control_period'] == 0.005
    assert not m['wheel_unloaded'] and min(m['wheel_load_min_n'].values()) > 5.0, m
    # The grasp held (rigid constraint stretch) and the internal force stayed bounded.
    assert m['grasp_error_max_m'] < 1e-3
    assert m['internal_force_rms_n'] < 20.0
    # The error shrinks: the last fifth (object at rest at the goal) is below the first.
    assert m['position_rms_last_m'] < m['position_rms_first_m'], m
    assert 'object position RMS' in stdout


def test_vdc_beats_computed_torque_with_the_same_mismatch(ch4_runs):
    vdc = ch4_runs['vdc'][1]
    ct = ch4_runs['computed_torque'][1]
    # Thesis Fig. 4.15: the adaptive coordinated law tracks better than computed torque.
    assert vdc['position_rms_m'] < ct['position_rms_m'], (vdc, ct)


def test_estimates_stay_bounded(ch4_runs):
    from rosbags.highlevel import AnyReader

    out = ch4_runs['vdc'][0]
    with AnyReader([out / 'bag']) as reader:
        conns = [c for c in reader.connections if c.topic == '/mmr1/controller_state']
        thetas = [
            np.array(reader.deserialize(raw, c.msgtype).theta_hat)
            for c, _, raw in reader.messages(connections=conns)
        ]
    period = yaml.safe_load((out / 'scenario.yaml').read_text())['control_period']
    assert len(thetas) >= 22.0 / period  # the whole 22 s, every period recorded
    th = np.array(thetas)
    assert np.all(np.isfinite(th))
    # Bounded: no estimate wanders more than 10 units (kg, kg·m, kg·m², N·m·s) from its start.
    assert np.abs(th - th[0]).max() < 10.0
    # And the estimates moved: the adaptation is on.
    assert np.abs(th[-1] - th[0]).max() > 1e-4


def test_the_latched_layout_names_every_state_array(ch4_runs):
    from rosbags.highlevel import AnyReader

    out = ch4_runs['vdc'][0]
    with AnyReader([out / 'bag']) as reader:
        for robot in ('mmr1', 'mmr2'):
            layouts = [c for c in reader.connections if c.topic == f'/{robot}/controller_layout']
            assert layouts and sum(c.msgcount for c in layouts) == 1
            (conn, _, raw), *_ = reader.messages(connections=layouts)
            layout = reader.deserialize(raw, conn.msgtype)
            states = [c for c in reader.connections if c.topic == f'/{robot}/controller_state']
            first = None
            for c, _, data in reader.messages(connections=states):
                first = reader.deserialize(data, c.msgtype)
                if first.signal_names:
                    break
            # The same names the controller_state messages carry now and then, one per entry.
            assert layout.law == first.law == 'vdc'
            assert list(layout.signal_names) == list(first.signal_names)
            assert list(layout.theta_names) == list(first.theta_names)
            assert len(layout.signal_names) == len(first.signals) > 0
            assert len(layout.theta_names) == len(first.theta_hat) > 0


def test_three_robots_by_changing_only_the_scenario(tmp_path, ros_env):
    out = tmp_path / 'run'
    proc = mmr_run(
        ['run', 'ch4_sim_3robots', '--duration', '6', '--no-record', '--out', str(out)], ros_env
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    m = json.loads((out / 'metrics.json').read_text())
    assert m['robots'] == 3
    assert set(m['deadline_misses_controllers']) == {'mmr1', 'mmr2', 'mmr3'}
    assert m['position_rms_m'] < 0.010, m
    assert m['grasp_error_max_m'] < 1e-3


def _scenario_with(tmp_path: pathlib.Path, **changes) -> pathlib.Path:
    d = yaml.safe_load((SCENARIOS / 'ch4_sim.yaml').read_text())
    for key, value in changes.items():
        if value is None:
            d.pop(key)
        else:
            d[key] = value
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(d))
    return path


@pytest.mark.parametrize(
    ('changes', 'args', 'message'),
    [
        ({'law': 'pid'}, [], "law: unknown control law 'pid'"),
        ({'gains': None}, [], "missing key 'gains'"),
        ({}, ['--robots', '3'], '--robots 3 asked, but this scenario lists 2 robots'),
        (
            {'robots': [{'name': 'mmr1', 'grasp': [0, -0.5, 0, 0, 0, 1.57]}]},
            [],
            'at least 2 robots',
        ),
        ({'workspace': {'x': [0.0, 4.0]}}, [], 'the object trajectory leaves the workspace'),
        # The Ch. 4 path in 0.2 s instead of 20: beyond the joints' and wheels' rates from every
        # start (the start-up feasibility check, docs/scenarios.md).
        (
            {
                'trajectory': {
                    'type': 'sinusoid_y',
                    'start': [2.0, 0.5, 1.0, 0.0],
                    'goal': [5.0, 0.5, 1.0, 0.0],
                    'duration': 0.2,
                    'amplitude': 0.25,
                    'periods': 1,
                }
            },
            [],
            'mmr1: no start from which it can follow the trajectory; default: mmr1 at t = ',
        ),
    ],
)
def test_bad_input_stops_at_start_up_with_one_message(tmp_path, ros_env, changes, args, message):
    out = tmp_path / 'run'
    proc = mmr_run(
        ['run', str(_scenario_with(tmp_path, **changes)), '--out', str(out), *args], ros_env
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert not out.exists()  # nothing was started, nothing written
    assert not _leftovers(str(out))


def test_a_node_failing_at_start_up_stops_the_whole_graph(tmp_path, ros_env):
    # The hw backend without its hardware configuration cannot start: mmr run must say which
    # node failed and why, and stop the others.
    out = tmp_path / 'run'
    proc = mmr_run(['run', 'ch4_exp', '--backend', 'hw', '--no-record', '--out', str(out)], ros_env)
    assert proc.returncode == 1
    assert 'hw exited with code' in proc.stderr, proc.stderr
    assert not _leftovers(str(out))


def test_a_killed_mmr_run_leaves_no_node_behind(tmp_path, ros_env):
    """SIGKILL of ``mmr run`` (no chance to stop its graph; e.g. a CI timeout): every node sees
    its supervisor gone and stops itself (node_main.watch_parent), instead of spinning on."""
    import signal
    import time

    out = tmp_path / 'run'
    cli = subprocess.Popen(
        [sys.executable, '-m', 'mmr_bringup.cli', 'run', 'ch4_exp', '--duration', '60']
        + ['--no-record', '--out', str(out)],
        env=ros_env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        log = out / 'logs' / 'coordinator.log'
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if log.exists() and 'running from' in log.read_text():
                break
            time.sleep(0.2)
        else:
            pytest.fail('the run did not start')
        # mmr run, sim, coordinator, two controllers, the state publisher and the recorder
        # (--no-record: a temporary bag)
        assert len(_leftovers(str(out))) == 7
    finally:
        cli.send_signal(signal.SIGKILL)
        cli.wait(timeout=10)
    deadline = time.monotonic() + 20
    while _leftovers(str(out)) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = _leftovers(str(out))
    for line in left:  # never leave them to the next test
        subprocess.run(['kill', '-9', line.split()[0]], check=False)
    assert not left, left
    # Each stopped cleanly, saying why.
    for name in ('sim', 'coordinator', 'mmr1_controller', 'mmr2_controller', 'state_publisher'):
        assert 'is gone: stopping' in (out / 'logs' / f'{name}.log').read_text(), name
