# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Ch. 3 formation in the simulation (lockstep), the real graph in separate processes.

``python -m mmr_control.formation_run`` starts ``sim`` (a world of two Mob_ETS robots without
object, arms held), the virtual ``leader`` and two ``follower`` nodes over DDS in the test's
own domain, records the odometries and writes metrics.json (docs/formation.md).
"""

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

pytestmark = pytest.mark.system

ROOT = pathlib.Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'ros2_ws' / 'src' / 'mmr_control' / 'config'


def _run(config: str, out: pathlib.Path, env: dict, *extra: str) -> dict:
    proc = subprocess.run(
        [
            sys.executable,
            '-m',
            'mmr_control.formation_run',
            str(CONFIG / config),
            '--out',
            str(out),
            *extra,
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    left = subprocess.run(['pgrep', '-af', str(out)], capture_output=True, text=True).stdout
    assert not [x for x in left.splitlines() if 'pgrep' not in x], 'processes left running'
    return json.loads((out / 'metrics.json').read_text())


def test_sinusoid_followers_enter_their_regions_and_stay(tmp_path, ros_env):
    # 20 s of the 45 s scenario (the leader is halfway along the sine, at its peak speed).
    m = _run('formation_sinusoid.yaml', tmp_path / 'sin', ros_env, '--duration', '20')
    assert m['complete'] and m['duration_s'] == pytest.approx(20.0, abs=0.01)
    assert all(c == 0 for c in m['exit_codes'].values()), m['exit_codes']
    for name, f in m['followers'].items():
        # Ch. 3.5: "follow their desired generated trajectory in less than 10 seconds".
        assert f['time_to_enter_s'] is not None and f['time_to_enter_s'] < 10.0, (name, f)
        assert f['fraction_inside_after_entry'] >= 0.95, (name, f)
    assert (tmp_path / 'sin' / 'formation.png').is_file()


def test_corridor_reconfigures_before_the_walls_without_collision(tmp_path, ros_env):
    # 36 s: both followers through the corridor (x in [5, 7.5] m) and out.
    m = _run(
        'formation_corridor.yaml', tmp_path / 'cor', ros_env, '--duration', '36', '--no-figures'
    )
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


def test_a_follower_lost_mid_run_leaves_the_other_following(tmp_path, ros_env):
    out = tmp_path / 'kill'
    m = _run(
        'formation_sinusoid.yaml',
        out,
        ros_env,
        '--duration',
        '10',
        '--kill',
        'mmr2@6.0',
        '--command-timeout',
        '0.02',
        '--no-figures',
    )
    assert m['complete'] and m['killed'] == 'mmr2'
    assert m['exit_codes']['mmr2'] == -9
    assert all(c == 0 for n, c in m['exit_codes'].items() if n != 'mmr2'), m['exit_codes']
    d = np.load(out / 'trajectory.npz')
    t = d['t']
    after = t > 6.5
    assert np.isnan(d['mmr2'][after]).all()
    # mmr1 stays in its region after the loss, while the leader keeps moving.
    from mmr_control.formation import formation_state
    from mmr_control.formation_config import FormationScenario

    sc = FormationScenario.load(CONFIG / 'formation_sinusoid.yaml')
    r = sc.follower('mmr1').schedule.at(0.0)
    inside = [
        r.contains(*formation_state(pl, pf, sc.formation.d)[:2])
        for pl, pf in zip(d['leader'][after], d['mmr1'][after], strict=True)
    ]
    assert np.mean(inside) >= 0.95
    assert d['leader'][after][-1, 0] - d['leader'][after][0, 0] > 0.1  # [m] the leader moved
