# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Ch. 3 formation in the simulation (lockstep), on the common path: ``mmr run`` then
``mmr report``.

``mmr run formation_<name>`` starts ``sim`` (a world of two Mob_ETS robots without object, arms
held), the virtual ``leader`` and two ``follower`` nodes as separate processes over DDS in the
test's own domain, records the bag and writes metrics.json from it; ``mmr report`` draws
Figs. 3.5–3.8 and the metrics table from the same bag (docs/formation.md).
"""

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import yaml
from graph_run import paired_to_the_end

from mmr_bringup.graph import node_specs, scenario_path, write_run_files
from mmr_bringup.report_data import read_run, run_metrics
from mmr_bringup.scenarios import load_scenario
from mmr_control.formation import formation_state
from mmr_ros.node_main import FINISHED_EXIT_CODES

pytestmark = pytest.mark.system


def _mmr(env: dict, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, '-m', 'mmr_bringup.cli', *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )


def _run(scenario: str, out: pathlib.Path, env: dict, *extra: str) -> dict:
    proc = _mmr(env, 'run', scenario, '--out', str(out), *extra)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    left = subprocess.run(['pgrep', '-af', str(out)], capture_output=True, text=True).stdout
    assert not [x for x in left.splitlines() if 'pgrep' not in x], 'processes left running'
    return json.loads((out / 'metrics.json').read_text())


#: A run at 0.1-0.3x real time on a loaded 2-core machine, then its report.
RUN_TIMEOUT = pytest.mark.timeout(900)


@RUN_TIMEOUT
def test_sinusoid_followers_enter_their_regions_and_stay(tmp_path, ros_env):
    # 20 s of the 45 s scenario (the leader is halfway along the sine, at its peak speed).
    out = tmp_path / 'sin'
    m = _run('formation_sinusoid', out, ros_env, '--duration', '20')
    assert m['complete'] and paired_to_the_end(m, 20.0, below=0.01), m
    assert all(c in FINISHED_EXIT_CODES for c in m['exit_codes'].values()), m['exit_codes']
    for name, f in m['followers'].items():
        # Ch. 3.5: "follow their desired generated trajectory in less than 10 seconds".
        assert f['time_to_enter_s'] is not None and f['time_to_enter_s'] < 10.0, (name, f)
        assert f['fraction_inside_after_entry'] >= 0.95, (name, f)
    # mmr report: the Ch. 3 figures and the same metrics (same function, same bag).
    proc = _mmr(ros_env, 'report', str(out))
    assert proc.returncode == 0, proc.stderr[-2000:]
    report = out / 'report'
    assert (report / 'formation_sinusoid_formation.png').is_file()
    assert (report / 'formation_sinusoid_trajectories.png').is_file()
    again = run_metrics(read_run(out))
    assert json.loads(json.dumps(again['followers'])) == m['followers']
    md = (report / 'report.md').read_text()
    t1 = m['followers']['mmr1']['time_to_enter_s']
    assert f'| mmr1: time to enter its region [s] | {t1:.3f} |' in md


@RUN_TIMEOUT
def test_corridor_reconfigures_before_the_walls_without_collision(tmp_path, ros_env):
    # 36 s: both followers through the corridor (x in [5, 7.5] m) and out.
    m = _run('formation_corridor', tmp_path / 'cor', ros_env, '--duration', '36')
    assert m['complete'], m
    for name, f in m['followers'].items():
        assert f['phase_at_corridor_entry'] == 1, (name, f)  # switched to (3.41) before it
        assert f['inside_at_corridor_entry'], (name, f)
        assert f['corridor_fraction_inside'] >= 0.90, (name, f)
    # Virtual walls: footprint (0.40 x 0.325 m box) to wall segment.
    assert m['min_wall_clearance_m'] >= 0.10, m
    # Robots: reference points at least 0.1 m apart, and the platforms never touch (the
    # ranges (3.41) leave a nominal 0.10 m gap between 0.40 m platforms: docs/formation.md).
    assert m['min_robot_distance_m'] >= 0.10, m
    assert m['min_robot_clearance_m'] > 0.0, m


@RUN_TIMEOUT
def test_a_follower_lost_mid_run_leaves_the_other_following(tmp_path, ros_env):
    # --kill (a testing option of mmr run): SIGKILL mmr2's follower at 6 s of the run; the sim
    # then waits --command-timeout for it every period and applies zero torque.
    out = tmp_path / 'kill'
    m = _run(
        'formation_sinusoid',
        out,
        ros_env,
        '--duration',
        '10',
        '--kill',
        'mmr2@6.0',
        '--command-timeout',
        '0.02',
    )
    assert m['complete'] and m['killed'] == 'mmr2/follower', m
    assert m['exit_codes']['mmr2/follower'] == -9
    codes = [c for n, c in m['exit_codes'].items() if n != 'mmr2/follower']
    assert all(c in FINISHED_EXIT_CODES for c in codes), m
    assert 6.0 <= m['last_command_s']['mmr2'] < 7.0, m
    run = read_run(out)
    after = run.t > 7.0
    assert np.isnan(run.P_f['mmr2'][after]).all()  # gone: no command after the kill
    assert m['missed_commands'] > 0
    # mmr1 stays in its region after the loss, while the leader keeps moving.
    r = run.scenario.follower('mmr1').schedule.at(0.0)
    d = run.scenario.formation.d
    inside = [
        r.contains(*formation_state(pl, pf, d)[:2])
        for pl, pf in zip(run.P_l[after], run.P_f['mmr1'][after], strict=True)
    ]
    assert np.mean(inside) >= 0.95
    assert run.P_l[after][-1, 0] - run.P_l[after][0, 0] > 0.1  # [m] the leader moved


@pytest.mark.parametrize(
    'node, key, value, message',
    [
        ('/leader/leader', 'control_period', -0.005, 'parameter control_period: -0.005 must be'),
        ('/leader/leader', 'lookahead', 3, 'parameter lookahead: 3 must be one of [0, 1]'),
        ('/leader/leader', 'trajectory.end', [1.0, 2.0], 'parameter trajectory.end'),
        ('/mmr1/follower', 'ranges', [1.0, 1.4, 4.0], 'parameter ranges'),
        ('/mmr1/follower', 'switch_x', [1.0], 'parameter ranges: range schedule'),
        ('/mmr1/follower', 'params', 'mob', "parameter params: 'mob' is not a parameter set"),
        ('/mmr1/follower', 'arm.bandwidth', 150.0, 'parameter arm.bandwidth'),
    ],
)
def test_a_bad_parameter_stops_the_node_with_one_line(tmp_path, ros_env, node, key, value, message):
    sc = load_scenario(scenario_path('formation_sinusoid'))
    specs, path = write_run_files(sc, tmp_path, lambda w: node_specs(sc, world_file=w))
    data = yaml.safe_load(path.read_text())
    data[node]['ros__parameters'][key] = value
    path.write_text(yaml.safe_dump(data))
    spec = next(s for s in specs if s.fqn() == node)
    module = {'leader': 'formation_leader_node', 'follower': 'formation_follower_node'}
    proc = subprocess.Popen(
        [sys.executable, '-m', f'mmr_control.{module[spec.executable]}', *spec.ros_args(path)],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail(f'{node} did not refuse its bad parameter')
    assert proc.returncode == 1
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith(f'{spec.executable}: ') and message in lines[0]
