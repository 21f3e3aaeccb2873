# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The formation kind on the common path, without ROS: the metrics of a synthetic run against
values built into it, the same figures through a bag (``read_run`` → ``run_metrics``, what
``mmr run`` writes into metrics.json), and ``mmr report`` of it.

The synthetic run places each follower so that its (l, ψ) is a chosen function of time, by
inverting (3.16)–(3.17): the controlled point is p_l + l [cos(ψ + φ_l), sin(ψ + φ_l)] and the
platform frame is d behind it along the follower's heading. The expected entry times and
fractions follow from those chosen functions (counted here, not by the metrics code).
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from mmr_bringup.cli import write_metrics
from mmr_bringup.formation_report import FormationRun, formation_metrics
from mmr_bringup.graph import scenario_path, write_effective_scenario
from mmr_bringup.recorder import BagRecorder
from mmr_bringup.report import build_report
from mmr_bringup.report_data import read_run, run_metrics
from mmr_bringup.scenarios import load_scenario

DT = 0.05  # sample period of the synthetic run [s] (10 control periods of 5 ms)
N = 200  # samples: 10 s
GONE = 8.0  # mmr2's last command [s]: its samples after GONE + 5 ms are gone


def _follower(P_l: np.ndarray, l: np.ndarray, psi: np.ndarray, phi_f: float, d: float):
    """Follower platform poses with the given (l, ψ) to the leader, by inverting (3.16)."""
    a = psi + P_l[:, 2]
    c = P_l[:, :2] + l[:, None] * np.stack([np.cos(a), np.sin(a)], axis=1)
    p = c - d * np.array([math.cos(phi_f), math.sin(phi_f)])
    return np.column_stack([p, np.full(len(l), phi_f)])


def _synthetic(sc):
    """Leader on a line along x; mmr1 enters l in [1, 1.4] at t = 3 s and leaves its bearing
    range for t in [6, 6.5); mmr2 is inside from t = 1 s to the end."""
    t = np.arange(N) * DT
    P_l = np.column_stack([0.1 * t, np.full(N, 1.05), np.zeros(N)])
    l1 = np.where(t < 3.0 - 1e-9, 2.0, 1.2)
    psi1 = np.where((t >= 6.0 - 1e-9) & (t < 6.5 - 1e-9), 4.5, 4.1)
    l2 = np.where(t < 1.0 - 1e-9, 1.5, 0.95)
    psi2 = np.full(N, 1.7)
    d = sc.formation.d
    return (
        t,
        P_l,
        {'mmr1': _follower(P_l, l1, psi1, 0.0, d), 'mmr2': _follower(P_l, l2, psi2, 0.0, d)},
    )


@pytest.fixture
def sc():
    return load_scenario(scenario_path('formation_sinusoid'), duration=10.0)


def test_metrics_of_a_synthetic_run(sc):
    t, P_l, P_f = _synthetic(sc)
    P_f['mmr2'][t > GONE] = np.nan
    m = formation_metrics(sc, t, P_l, P_f)
    f1, f2 = m['followers']['mmr1'], m['followers']['mmr2']
    assert f1['time_to_enter_s'] == pytest.approx(3.0)
    # After the entry at 3 s: 140 samples, 10 of them (6.0 .. 6.45 s) outside the bearing range.
    assert f1['fraction_inside_after_entry'] == pytest.approx(130 / 140)
    assert f2['time_to_enter_s'] == pytest.approx(1.0)
    assert f2['fraction_inside_after_entry'] == 1.0  # the gone samples do not count
    assert m['samples'] == N and m['duration_s'] == pytest.approx(t[-1])
    assert m['min_wall_clearance_m'] is None  # no corridor
    # Reference points: the smallest pairwise distance, leader included, NaN rows left out.
    pts = np.stack([P_l[:, :2], P_f['mmr1'][:, :2], P_f['mmr2'][:, :2]])
    dist = [np.linalg.norm(pts[i] - pts[j], axis=1) for i, j in ((0, 1), (0, 2), (1, 2))]
    assert m['min_robot_distance_m'] == pytest.approx(float(np.nanmin(np.concatenate(dist))))
    # Footprints: the pruned minimum is the minimum over every pair at every sample.
    from mmr_control.formation import footprint, polygon_distance

    every = [
        polygon_distance(footprint(a), footprint(b))
        for k in range(N)
        for a, b in (
            (P_l[k], P_f['mmr1'][k]),
            (P_l[k], P_f['mmr2'][k]),
            (P_f['mmr1'][k], P_f['mmr2'][k]),
        )
        if np.isfinite(a).all() and np.isfinite(b).all()
    ]
    assert m['min_robot_clearance_m'] == min(every)
    assert 0.0 < m['min_robot_clearance_m'] < m['min_robot_distance_m']
    # ... and the l, psi series are those built in.
    s = m['_series']['mmr1']
    np.testing.assert_allclose(s['l'], np.where(t < 3.0 - 1e-9, 2.0, 1.2), atol=1e-12)


def test_never_inside_gives_no_entry_time(sc):
    t, P_l, P_f = _synthetic(sc)
    P_f['mmr1'] = _follower(P_l, np.full(N, 3.0), np.full(N, 4.1), 0.0, sc.formation.d)
    m = formation_metrics(sc, t, P_l, P_f)
    assert m['followers']['mmr1']['time_to_enter_s'] is None
    assert m['followers']['mmr1']['fraction_inside_after_entry'] == 0.0


def test_corridor_figures(tmp_path):
    sc = load_scenario(scenario_path('formation_corridor'))
    # Leader along y = 2 from x = 2 to 10; each follower straight behind it in its line (phase
    # 1 of the corridor ranges: l = 1.1 / 0.6, psi = pi) all the way.
    t = np.arange(0.0, 50.0, 0.05)
    P_l = np.column_stack([2.0 + 8.0 * t / 50.0, np.full(t.size, 2.0), np.zeros(t.size)])
    P_f = {
        'mmr1': _follower(P_l, np.full(t.size, 1.1), np.full(t.size, math.pi), 0.0, 0.2),
        'mmr2': _follower(P_l, np.full(t.size, 0.6), np.full(t.size, math.pi), 0.0, 0.2),
    }
    m = formation_metrics(sc, t, P_l, P_f)
    for n in ('mmr1', 'mmr2'):
        f = m['followers'][n]
        # Its platform frame reaches x = 5 once the leader is past its switch into phase 1.
        assert f['phase_at_corridor_entry'] == 1 and f['inside_at_corridor_entry'] is True
    # mmr2 holds phase 1 (l in [0.5, 0.7]) until the leader's x = 9.6, past the corridor.
    assert m['followers']['mmr2']['corridor_fraction_inside'] == pytest.approx(1.0)
    # mmr1 leaves phase 1 at the leader's x = 8.8, when its platform is at the corridor's end
    # (x = 7.5): at most its last step (0.008 m of the 2.5 m) is outside.
    assert 1.0 - 0.008 / 2.5 - 1e-9 <= m['followers']['mmr1']['corridor_fraction_inside'] <= 1.0
    # On the centre line y = 2: the footprint's outer edge is 0.1625 m off it, the walls 0.45.
    assert m['min_wall_clearance_m'] == pytest.approx(0.45 - 0.1625, abs=1e-9)


class _Bag:
    """Typed message construction and writing over the recorder core."""

    def __init__(self, path: Path) -> None:
        self.rec = BagRecorder(path)
        self.ts = self.rec.types.typestore
        self.topics = {}

    def T(self, name: str):
        self.rec.types.definition(name)
        return self.ts.types[name]

    def header(self, ns: int):
        Time = self.T('builtin_interfaces/msg/Time')
        return self.T('std_msgs/msg/Header')(
            stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id='world'
        )

    def write(self, topic: str, msg, ns: int) -> None:
        if topic not in self.topics:
            self.topics[topic] = self.rec.add_topic(topic, msg.__msgtype__)
        self.rec.write(self.topics[topic], ns, self.ts.serialize_cdr(msg, msg.__msgtype__))

    def odom(self, ns: int, P) -> object:
        T = self.T
        V3 = T('geometry_msgs/msg/Vector3')
        pose = T('geometry_msgs/msg/Pose')(
            position=T('geometry_msgs/msg/Point')(x=P[0], y=P[1], z=0.0),
            orientation=T('geometry_msgs/msg/Quaternion')(
                x=0.0, y=0.0, z=math.sin(P[2] / 2), w=math.cos(P[2] / 2)
            ),
        )
        cov = np.zeros(36)
        return T('nav_msgs/msg/Odometry')(
            header=self.header(ns),
            child_frame_id='base_link',
            pose=T('geometry_msgs/msg/PoseWithCovariance')(pose=pose, covariance=cov),
            twist=T('geometry_msgs/msg/TwistWithCovariance')(
                twist=T('geometry_msgs/msg/Twist')(
                    linear=V3(x=0.0, y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=0.0)
                ),
                covariance=cov,
            ),
        )

    def command(self, ns: int, step: int) -> object:
        return self.T('mmr_msgs/msg/JointEffortCommand')(
            header=self.header(ns),
            step=step,
            name=['wheel_right_joint'],
            effort=np.zeros(1),
            velocity=np.zeros(0),
        )


def _write_run(run: Path, sc) -> tuple:
    """A run folder (scenario.yaml, bag/) of the synthetic run, every sample at its step."""
    write_effective_scenario(sc, run)
    t, P_l, P_f = _synthetic(sc)
    bag = _Bag(run / 'bag')
    period_ns = int(round(sc.control_period * 1e9))
    for i, ti in enumerate(t):
        k = int(round(ti / sc.control_period))
        ns = k * period_ns
        bag.write('/leader/odom', bag.odom(ns, P_l[i]), ns)
        for n in ('mmr1', 'mmr2'):
            bag.write(f'/{n}/odom', bag.odom(ns, P_f[n][i]), ns)
            if n == 'mmr1' or ti <= GONE:
                bag.write(f'/{n}/effort_command', bag.command(ns, k), ns)
    # A leader state beyond the run's duration (the lookahead): not a sample.
    k_after = int(round(10.5 / sc.control_period))
    bag.write('/leader/odom', bag.odom(k_after * period_ns, P_l[-1]), k_after * period_ns)
    bag.rec.close()
    # What the bag should give: mmr2's samples after its last command + one period are gone.
    P_f['mmr2'][t > GONE + 1e-9] = np.nan
    return t, P_l, P_f


def test_metrics_json_is_the_metrics_of_the_bag_and_the_report_agrees(tmp_path, sc):
    run = tmp_path / 'run'
    t, P_l, P_f = _write_run(run, sc)
    data = read_run(run)
    assert isinstance(data, FormationRun)
    np.testing.assert_allclose(data.t, t, atol=1e-12)  # 10.5 s is past the duration: left out
    np.testing.assert_allclose(data.P_l, P_l, atol=1e-12)
    for n in ('mmr1', 'mmr2'):
        np.testing.assert_allclose(data.P_f[n], P_f[n], atol=1e-12)
    expected = formation_metrics(sc, t, P_l, P_f)
    expected.pop('_series')
    got = run_metrics(data)
    for key in ('duration_s', 'samples', 'min_robot_distance_m', 'min_robot_clearance_m'):
        assert got[key] == pytest.approx(expected[key], abs=1e-12), key
    for n in ('mmr1', 'mmr2'):
        assert got['followers'][n] == pytest.approx(expected['followers'][n], abs=1e-12)
    assert got['last_command_s']['mmr2'] == pytest.approx(GONE)
    m = write_metrics(run, run / 'bag', {'scenario': sc.name, 'killed': None})
    assert m['complete'] and m['failure'] is None
    on_disk = json.loads((run / 'metrics.json').read_text())
    assert on_disk['followers'] == json.loads(json.dumps(got['followers']))
    result = build_report([run], run / 'report', progress=lambda _: None)
    assert result.metrics[0]['followers'] == got['followers']
    md = (run / 'report' / 'report.md').read_text()
    assert '| mmr1: time to enter its region [s] | 3.000 |' in md
    assert f'| mmr1: inside after entry [%] | {100 * 130 / 140:.2f} |' in md
    files = [f.file for f in result.figures]
    assert any(f.endswith('_trajectories.png') for f in files)
    assert any(f.endswith('_formation.png') for f in files)
    for f in files:
        assert imread(run / 'report' / f).shape[0] > 100


@pytest.mark.parametrize(
    'extra, flag',
    [
        (['--law', 'vdc'], '--law'),
        (['--backend', 'hw'], '--backend hw'),
        (['--wrench-source', 'observer'], '--wrench-source'),
        (['--robots', '3'], '--robots'),
    ],
)
def test_mmr_run_refuses_the_transport_options(tmp_path, capsys, extra, flag):
    from mmr_bringup.cli import main as mmr_main

    out = tmp_path / 'run'
    assert mmr_main(['run', 'formation_sinusoid', '--out', str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'formation scenario' in err[0] and flag in err[0]
    assert not out.exists()  # refused before anything is written or started
