# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""``mmr report`` on synthetic bags: the metrics against values built into the bag, the series
it extracts, the figures and report.md it writes, and its errors on bad input.

The bags are written with the recorder core (rosbags, MCAP) from known signals: a desired object
motion, a known position error e(t) and orientation error angle a(t), contact wrenches built by
(4.5) from a known internal force. The expected metrics are computed here from those known
signals, not from the bag and not with ``mmr_bringup.metrics``.
"""

import json
import math
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from matplotlib.image import imread

from mmr_bringup.cli import UNHEALTHY_EXIT_CODE, exit_code_after_metrics, write_metrics
from mmr_bringup.cli import main as mmr_main
from mmr_bringup.graph import scenario_path, write_effective_scenario
from mmr_bringup.recorder import BagRecorder
from mmr_bringup.report import build_report
from mmr_bringup.report_data import (
    ReportError,
    find_bag,
    read_run,
    run_metrics,
)
from mmr_control.grasp import Grasp
from mmr_control.rotations import quat_to_matrix
from mmr_control.scenario import Scenario

DT = 0.01  # sample period of the synthetic run [s]
T = 400  # samples: 4 s
T0_NS = 5_000_000_000  # first paired stamp [ns]: the time axis must start here
#: Grasp placements with roll and pitch, so a wrong rpy convention changes F_int.
GRASPS = [[0.1, -0.5, 0.05, 0.2, -0.3, 1.5], [-0.05, 0.5, 0.0, -0.1, 0.25, -1.6]]
F_INT_D = np.array([5.0, -1.0, 0.5, 0.1, 0.0, -0.2])  # desired internal force [N, N.m]
THETA_NAMES = [f'{b}/{p}' for b in ('base_link', 'link_1') for p in ('m', 'm*cx', 'Ic_zz')]
SIGNAL_NAMES = [f'{b}/s_{c}' for b in ('base_link', 'link_1') for c in ('vx', 'wz')] + [
    'joint_1/s_a',
    'joint_2/s_a',
]
JOINTS = ['wheel_right_joint', 'wheel_left_joint', 'joint_1', 'joint_2', 'joint_3', 'joint_4']
NAMES_EVERY = 50  # names in the first controller_state and every 50th
#: Figures are drawn at this resolution [dpi] (the smallest, 2.6 in high, stays above the 200 px
#: of _check_png); the tests of the metrics and report.md draw none (figures=False).
LOW_DPI = 80


class _Bag:
    """Typed message construction and writing over the recorder core."""

    def __init__(self, path: Path) -> None:
        self.rec = BagRecorder(path)
        self.ts = self.rec.types.typestore
        self.topics = {}

    def T(self, name: str):
        self.rec.types.definition(name)  # registers mmr_msgs types from the installed .msg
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

    def pose(self, p, R):
        q = pin.Quaternion(R).coeffs()  # (x, y, z, w)
        return self.T('geometry_msgs/msg/Pose')(
            position=self.T('geometry_msgs/msg/Point')(x=p[0], y=p[1], z=p[2]),
            orientation=self.T('geometry_msgs/msg/Quaternion')(x=q[0], y=q[1], z=q[2], w=q[3]),
        )

    def twist(self):
        V3 = self.T('geometry_msgs/msg/Vector3')
        return self.T('geometry_msgs/msg/Twist')(
            linear=V3(x=0, y=0, z=0), angular=V3(x=0, y=0, z=0)
        )

    def accel(self):
        V3 = self.T('geometry_msgs/msg/Vector3')
        return self.T('geometry_msgs/msg/Accel')(
            linear=V3(x=0, y=0, z=0), angular=V3(x=0, y=0, z=0)
        )


def _scenario(run: Path, law: str) -> Scenario:
    data = yaml.safe_load(scenario_path('ch4_sim').read_text())
    for r, g in zip(data['robots'], GRASPS, strict=True):
        r['grasp'] = g
    s = Scenario.from_dict(data, source='test', law=law)
    write_effective_scenario(s, run)
    return s


def _truth(seed: int, law: str):
    """The known signals of one synthetic run."""
    rng = np.random.default_rng(seed)
    t = np.arange(T) * DT
    p_des = np.stack([2 + 0.1 * t, 0.5 + 0.25 * np.sin(t), np.ones(T)], axis=1)
    yaw = 0.1 * t
    scale = 0.002 if law == 'vdc' else 0.01
    e = scale * np.stack(
        [np.sin(3 * t + k) for k in range(3)], axis=1
    ) + 1e-4 * rng.standard_normal((T, 3))
    a = scale * (1.5 + np.cos(2 * t))  # orientation error angle [rad], > 0
    axis = rng.standard_normal(3)
    axis /= np.linalg.norm(axis)
    F_int = F_INT_D + rng.standard_normal((T, 6)) * [2, 2, 2, 0.1, 0.1, 0.1]
    F_o = rng.standard_normal((T, 6)) * 20
    return dict(t=t, p_des=p_des, yaw=yaw, e=e, a=a, axis=axis, F_int=F_int, F_o=F_o)


def make_run(
    root: Path,
    name: str,
    law: str = 'vdc',
    seed: int = 0,
    object_state: bool = True,
    samples: int = T,
    rejected: tuple[int, int, int] = (0, 0, 0),
) -> tuple[Path, dict]:
    """A run folder (scenario.yaml + bag) of known signals, the first ``samples`` of them;
    returns it and the truth. ``rejected``: the last rejected_inputs of mmr1's and mmr2's
    controller and the commands the sim rejected, reached linearly over the run."""
    run = root / name
    run.mkdir()
    scenario = _scenario(run, law)
    grasp = Grasp(
        [(pin.rpy.rpyToMatrix(*g[3:]), np.array(g[:3])) for g in GRASPS]
    )  # the (4.5) grasp the bag's wrenches are built with
    tr = _truth(seed, law)
    bag = _Bag(run / 'bag')
    Ref = bag.T('mmr_msgs/msg/ObjectReference')
    State = bag.T('mmr_msgs/msg/ObjectState')
    Wrench = bag.T('geometry_msgs/msg/WrenchStamped')
    W = bag.T('geometry_msgs/msg/Wrench')
    V3 = bag.T('geometry_msgs/msg/Vector3')
    Cmd = bag.T('mmr_msgs/msg/JointEffortCommand')
    Ctrl = bag.T('mmr_msgs/msg/ControllerState')
    Sim = bag.T('mmr_msgs/msg/SimStatus')
    paired = np.ones(T, dtype=bool)
    tr['theta'] = {}
    tr['effort'] = {}
    for k in range(samples):
        ns = T0_NS + round(k * DT * 1e9)
        R_des = pin.rpy.rpyToMatrix(0.0, 0.0, tr['yaw'][k])
        # R_act = exp(-a axis) R_des: the angle of R_des R_act^T is a (metrics.rotation_angle).
        R_act = pin.exp3(-tr['a'][k] * tr['axis']) @ R_des
        p_act = tr['p_des'][k] - tr['e'][k]
        bag.write(
            '/object/reference',
            Ref(
                header=bag.header(ns),
                step=k,
                pose=bag.pose(tr['p_des'][k], R_des),
                twist=bag.twist(),
                accel=bag.accel(),
                internal_force_desired=F_INT_D.copy(),
            ),
            ns,
        )
        if object_state and k % 17 != 5:  # every 17th state lost: not paired
            if k % 23 == 0:  # a stale state at the same stamp first: the last one counts
                bag.write(
                    '/object/state',
                    State(
                        header=bag.header(ns),
                        source='sim_truth',
                        pose=bag.pose(p_act + 1.0, R_des),
                        twist=bag.twist(),
                    ),
                    ns,
                )
            bag.write(
                '/object/state',
                State(
                    header=bag.header(ns),
                    source='sim_truth',
                    pose=bag.pose(p_act, R_act),
                    twist=bag.twist(),
                ),
                ns,
            )
        elif object_state:
            paired[k] = False
        Fc = grasp.distribute(tr['F_o'][k], tr['F_int'][k])  # (4.5)
        for i in range(2):
            f = Fc[6 * i : 6 * i + 6]
            if not (i == 1 and k % 13 == 7):  # an mmr2 wrench lost: no internal force at k
                bag.write(
                    f'/mmr{i + 1}/ee_wrench',
                    Wrench(
                        header=bag.header(ns),
                        wrench=W(
                            force=V3(x=f[0], y=f[1], z=f[2]), torque=V3(x=f[3], y=f[4], z=f[5])
                        ),
                    ),
                    ns,
                )
            tau = np.sin(k * DT + np.arange(6) + i) + (0.3 if k % 2 else 0.0)  # a chatter
            if not (i == 1 and k % 29 == 3):  # an mmr2 command lost: no jump across the gap
                tr['effort'].setdefault(i, []).append(tau)
                tr.setdefault('effort_k', {}).setdefault(i, []).append(k)
                bag.write(
                    f'/mmr{i + 1}/effort_command',
                    Cmd(header=bag.header(ns), step=k, name=JOINTS, effort=tau, velocity=tau * 0.0),
                    ns,
                )
            theta = (1.0 + i + 0.01 * k) * np.arange(1, 7) if law == 'vdc' else np.zeros(0)
            tr['theta'].setdefault(i, []).append(theta)
            named = k % NAMES_EVERY == 0
            bag.write(
                f'/mmr{i + 1}/controller_state',
                Ctrl(
                    header=bag.header(ns),
                    step=k,
                    law=law,
                    position_error=np.zeros(3),
                    orientation_error=np.zeros(3),
                    signals=np.cos(k * DT + np.arange(len(SIGNAL_NAMES))),
                    signal_names=SIGNAL_NAMES if named else [],
                    wrench_error=np.zeros(6),
                    theta_hat=theta,
                    theta_names=(THETA_NAMES if law == 'vdc' else []) if named else [],
                    compute_time=1e-4,
                    deadline_misses=(4 + i) * k // (T - 1),  # last: 4 and 5
                    rejected_inputs=rejected[i] * k // (T - 1),
                ),
                ns,
            )
        if k % 10 == 0:
            bag.write(
                '/sim/status',
                Sim(
                    header=bag.header(ns),
                    mode='lockstep',
                    step=k,
                    physics_dt=0.001,
                    control_period=DT,
                    robot_names=['mmr1', 'mmr2'],
                    missed_commands=np.array([k // 200, 2 * (k // 200)], dtype=np.uint64),
                    clamped_commands=np.zeros(2, dtype=np.uint64),
                    rejected_commands=np.array([rejected[2] * k // (T - 10), 0], dtype=np.uint64),
                    grasp_error=1e-4 * math.sin(k),
                    grasp_error_max=1e-4 * (1 + k / T),
                    wheel_load=np.array([40.0 - 0.01 * k, max(0.0, 30.0 - 0.1 * k)]),
                    wheel_load_min=np.array([40.0 - 0.01 * k, max(0.0, 30.0 - 0.1 * k)]),
                    real_time_factor=0.5,
                    late_periods=0,
                    stopped="",
                ),
                ns,
            )
    bag.rec.close()
    tr['paired'] = paired
    tr['wrench_ok'] = np.array([k % 13 != 7 for k in range(T)])
    tr['scenario'] = scenario
    return run, tr


def expected_metrics(tr: dict, settle: float = 2.0) -> dict:
    """The metrics from the known signals (independent of the bag and of metrics.py)."""
    # The time axis starts at the first paired sample (k = 0 is paired).
    keep = tr['paired'] & (tr['t'] >= settle)
    pos = np.linalg.norm(tr['e'][keep], axis=1)
    ang = tr['a'][keep]
    fk = keep & tr['wrench_ok']
    ferr = (F_INT_D - tr['F_int'][fk])[:, :3]  # force rows of F_int^d - F_int, N = 2
    jumps = []
    for i in range(2):
        ks, tau = tr['effort_k'][i], tr['effort'][i]
        for a in range(len(ks) - 1):
            if ks[a + 1] == ks[a] + 1 and tr['t'][ks[a]] >= settle:
                jumps.extend(np.abs(tau[a + 1] - tau[a]))
    return {
        'control_chatter_nm': float(np.mean(jumps)),
        'position_rms_m': math.sqrt(np.mean(pos**2)),
        'position_max_m': pos.max(),
        'orientation_rms_rad': math.sqrt(np.mean(ang**2)),
        'internal_force_rms_n': math.sqrt(np.mean(np.sum(ferr**2, axis=1))),
        'grasp_error_max_m': 1e-4 * (1 + 390 / T),  # last status at k = 390
        'deadline_misses': 4 + 5 + 1 + 2,  # controllers' last + sim's last missed (k = 390)
        'real_time_factor': 0.5,
        'samples': int(keep.sum()),
        # last status at k = 390: mmr2's wheel has been off the ground since k = 300
        'wheel_load_min_n': {'mmr1': 40.0 - 0.01 * 390, 'mmr2': 0.0},
        'wheel_unloaded': ['mmr2'],
    }


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp('report')
    vdc = make_run(root, 'vdc', 'vdc', seed=1)
    ct = make_run(root, 'ct', 'computed_torque', seed=2)
    return root, vdc, ct


def test_quat_to_matrix_matches_pinocchio():
    rng = np.random.default_rng(7)
    q = rng.standard_normal((50, 4)) * 3  # not normalised: the function normalises
    R = quat_to_matrix(q)
    for qi, Ri in zip(q, R, strict=True):
        x, y, z, w = qi / np.linalg.norm(qi)
        np.testing.assert_allclose(
            Ri, pin.Quaternion(w, x, y, z).toRotationMatrix(), atol=1e-12
        )  # pinocchio's Eigen quaternion is the reference


def test_metrics_from_bag_equal_the_known_signals(runs):
    _, (run, tr), _ = runs
    data = read_run(run)
    assert data.t0_ns == T0_NS
    np.testing.assert_allclose(data.t, tr['t'][tr['paired']], atol=1e-12)
    m = run_metrics(data)
    want = expected_metrics(tr)
    assert m['samples'] == want['samples']
    assert m['deadline_misses'] == want['deadline_misses']
    assert m['wheel_unloaded'] == want['wheel_unloaded']
    assert m['wheel_load_min_n'] == pytest.approx(want['wheel_load_min_n'], rel=1e-12)
    for key in (
        'position_rms_m',
        'position_max_m',
        'orientation_rms_rad',
        'internal_force_rms_n',
        'control_chatter_nm',
        'grasp_error_max_m',
        'real_time_factor',
    ):
        # rtol: quaternion round trip and CDR float64 are exact to ~1e-12; angles near 1e-3 rad
        # from arccos lose ~1e-8 relative.
        np.testing.assert_allclose(m[key], want[key], rtol=1e-6, err_msg=key)


def test_internal_force_per_sample_is_4_8_of_the_recorded_wrenches(runs):
    _, (run, tr), _ = runs
    data = read_run(run)
    idx = np.flatnonzero(tr['paired'])  # sample k of each paired stamp
    np.testing.assert_array_equal(data.fint_mask, tr['wrench_ok'][idx])
    ok = data.fint_mask
    # The bag's wrenches were built by (4.5) from F_int: (4.8) must give it back.
    np.testing.assert_allclose(data.fint_meas[ok], tr['F_int'][idx][ok], atol=1e-9)
    np.testing.assert_allclose(data.fint_des[ok], np.tile(F_INT_D, (ok.sum(), 1)))


def test_rpy_convention_matters(runs):
    """With the grasps' roll and pitch ignored, F_int would be wrong: the test can fail."""
    _, (run, tr), _ = runs
    data = read_run(run)
    wrong = Grasp([(pin.rpy.rpyToMatrix(0, 0, g[5]), np.array(g[:3])) for g in GRASPS])
    ok = data.fint_mask
    F_wrong = data.contact_wrench[ok] @ (wrong.Omega @ wrong.U_oTc).T
    assert np.abs(F_wrong - data.fint_meas[ok]).max() > 0.1


def test_series_theta_signals_efforts(runs):
    _, (run, tr), (ct_run, _) = runs
    data = read_run(run)
    assert data.law == 'vdc'
    assert data.robots == ('mmr1', 'mmr2')
    for i, r in enumerate(data.robots):
        rs = data.robot[r]
        assert rs.theta_names == THETA_NAMES
        assert rs.signal_names == SIGNAL_NAMES
        assert rs.effort_names == JOINTS
        np.testing.assert_allclose(rs.theta, np.array(tr['theta'][i]))
        np.testing.assert_allclose(rs.effort, np.array(tr['effort'][i]))
        np.testing.assert_allclose(rs.theta_t, tr['t'], atol=1e-12)
        assert rs.deadline_misses == 4 + i
    ct = read_run(ct_run)
    assert ct.law == 'computed_torque'
    assert ct.robot['mmr1'].theta.size == 0 and ct.robot['mmr1'].theta_names == []


def _json(x):
    """x as metrics.json holds it: NaN as null, tuples as lists."""
    return json.loads(json.dumps(x).replace('NaN', 'null'))


def test_metrics_json_equals_the_report_metrics_exactly(tmp_path):
    """mmr run's metrics.json and mmr report's metrics: the same function on the same bag."""
    run, tr = make_run(tmp_path, 'vdc', 'vdc', seed=3)
    codes = {'sim': 0, 'coordinator': 0}
    write_metrics(run, run / 'bag', {'scenario': 'ch4_sim', 'exit_codes': codes})
    written = json.loads((run / 'metrics.json').read_text())
    assert written['complete'] is True and written['failure'] is None
    assert written['exit_codes'] == codes
    res = build_report([run], tmp_path / 'out', figures=False)
    (report,) = res.metrics
    for key, value in report.items():
        assert written[key] == _json(value), key  # exactly: no tolerance
    # The figures are those of the known signals, not just equal to each other.
    want = expected_metrics(tr)
    np.testing.assert_allclose(written['position_rms_m'], want['position_rms_m'], rtol=1e-6)
    assert written['deadline_misses'] == want['deadline_misses']
    assert written['deadline_misses_controllers'] == {'mmr1': 4, 'mmr2': 5}
    assert written['missed_commands_sim'] == 1 + 2
    assert written['rejected_inputs_controllers'] == {'mmr1': 0, 'mmr2': 0}
    assert written['rejected_commands_sim'] == 0
    # 400 references, 400 - 24 states (every 17th lost), 376 paired, stamps from T0_NS.
    assert written['messages'] == {
        'object_reference': T,
        'object_state': T - len(range(5, T, 17)),
        'matched': T - len(range(5, T, 17)),
        'first_s': T0_NS * 1e-9,
        'last_s': (T0_NS + round((T - 1) * DT * 1e9)) * 1e-9,
    }
    md = res.markdown.read_text()
    assert f'| position RMS [mm] | {written["position_rms_m"] * 1000:.4g} |' in md
    assert 'Against metrics.json' not in md and 'tolerance' not in md


def test_run_shorter_than_the_settling_time_gives_null_metrics(tmp_path):
    run, _ = make_run(tmp_path, 'short', 'vdc', seed=4, samples=150)  # 1.49 s < 2 s
    m = write_metrics(run, run / 'bag', {})
    written = json.loads((run / 'metrics.json').read_text())
    assert written == m
    for key in ('position_rms_m', 'position_max_m', 'orientation_rms_rad'):
        assert written[key] is None, key
    assert written['internal_force_rms_n'] is None and written['control_chatter_nm'] is None
    assert written['samples'] == 0
    assert written['complete'] is True  # short, not failed: what it has is still there
    np.testing.assert_allclose(written['duration_s'], 1.49, atol=1e-9)
    # deadline misses of the last controller_state (k = 149) and the sim's last status (k = 140)
    assert written['deadline_misses'] == 4 * 149 // (T - 1) + 5 * 149 // (T - 1)
    res = build_report([run], tmp_path / 'out', figures=False)
    assert _json(res.metrics[0]) == {k: v for k, v in written.items() if k in res.metrics[0]}
    assert '| position RMS [mm] | n/a |' in res.markdown.read_text()


def test_failed_run_metrics_say_why(tmp_path):
    run, _ = make_run(tmp_path, 'nostate', object_state=False)  # the sim never sent a state
    write_metrics(run, run / 'bag', {'exit_codes': {'sim': 1}}, 'sim exited with code 1: boom')
    written = json.loads((run / 'metrics.json').read_text())
    assert written['complete'] is False
    assert written['failure'] == 'sim exited with code 1: boom'
    assert written['position_rms_m'] is None and written['messages']['matched'] == 0
    assert written['deadline_misses'] == 4 + 5 + 1 + 2  # still from the statuses in the bag
    # No failure reported by the run, but nothing to compute the metrics from: it says so.
    write_metrics(run, run / 'bag', {})
    written = json.loads((run / 'metrics.json').read_text())
    assert written['complete'] is False and 'no /object/reference' in written['failure']
    # No bag at all (the recorder never started): every metric null, the reason kept.
    (tmp_path / 'nobag').mkdir()
    write_metrics(tmp_path / 'nobag', tmp_path / 'nobag' / 'bag', {}, 'the graph did not come up')
    written = json.loads((tmp_path / 'nobag' / 'metrics.json').read_text())
    assert written['failure'] == 'the graph did not come up' and written['complete'] is False
    assert written['position_rms_m'] is None and written['real_time_factor'] is None


def _check_png(path: Path) -> None:
    assert path.is_file(), path
    img = imread(path)
    assert img.shape[0] > 200 and img.shape[1] > 200, path
    # Not blank: many distinct pixel values (axes, curves, text).
    assert np.unique(img.reshape(-1, img.shape[-1]), axis=0).shape[0] > 20, path


def _table_columns(md: str) -> list[int]:
    rows = [line for line in md.splitlines() if line.startswith('| ')]
    return [len(line.strip().strip('|').split('|')) for line in rows]


# Draws the 9 figures of one run: ~1 s of CPU each, minutes on an overloaded 2-core machine.
@pytest.mark.timeout(900)
def test_report_single_vdc_run(runs, capsys):
    # The figures are drawn (and checked) once, by the comparison below: here the table only.
    root, (run, tr), _ = runs
    res = build_report([run], root / 'out_vdc', dpi=LOW_DPI, figures=False)
    assert not res.figures
    md = res.markdown.read_text()
    assert set(_table_columns(md)) == {2}  # metric + one run
    err = capsys.readouterr().err
    assert 'report: figure' not in err and 'report: reading' in err


# Draws the 14 figures of a comparison: ~1 s of CPU each (see above).
@pytest.mark.timeout(900)
def test_report_vdc_vs_computed_torque(runs):
    root, (vdc, tr_v), (ct, tr_c) = runs
    res = build_report([vdc, ct], root / 'out_cmp', dpi=LOW_DPI)
    files = [f.file for f in res.figures]
    # Every figure of one run is drawn for each run of a comparison.
    assert {
        'trajectory_xy.png',
        'trajectory_axes.png',
        'tracking_errors.png',
        'internal_forces.png',
        'parameters_ch4_sim_vdc_mmr1.png',
        'efforts_ch4_sim_vdc.png',
        'signals_ch4_sim_vdc_mmr2.png',
    } <= set(files)
    assert not any(f.startswith('parameters_ch4_sim_computed_torque') for f in files)  # no θ̂
    assert 'signals_ch4_sim_computed_torque_mmr1.png' in files
    assert 'efforts_ch4_sim_computed_torque.png' in files
    # Several runs: torques and sliding surfaces overlaid (Fig. 7.8).
    assert {'efforts_overlay.png', 'surfaces_overlay.png'} <= set(files)
    for f in files:
        _check_png(root / 'out_cmp' / f)
    md = res.markdown.read_text()
    for f in files:
        assert f'`{f}`' in md
    assert set(_table_columns(md)) == {3}  # metric + two runs
    assert '| law | vdc | computed_torque |' in md
    assert '| deadline misses | 12 | 12 |' in md
    # The table's position RMS is the one computed from the known signals.
    rms = [expected_metrics(t)['position_rms_m'] * 1000 for t in (tr_v, tr_c)]
    assert f'| position RMS [mm] | {rms[0]:.4g} | {rms[1]:.4g} |' in md
    ch = [expected_metrics(t)['control_chatter_nm'] for t in (tr_v, tr_c)]
    assert f'| control chatter [N·m/step] | {ch[0]:.4g} | {ch[1]:.4g} |' in md


def test_find_bag_accepts_run_folder_bag_and_mcap(runs):
    _, (run, _), _ = runs
    assert find_bag(run) == (run / 'bag', run)
    assert find_bag(run / 'bag') == (run / 'bag', run)
    mcap = next((run / 'bag').glob('*.mcap'))
    assert find_bag(mcap) == (run / 'bag', run)


def test_folder_without_bag_is_one_clear_error(tmp_path, capsys):
    (tmp_path / 'empty').mkdir()
    with pytest.raises(ReportError, match='no bag found'):
        read_run(tmp_path / 'empty')
    assert mmr_main(['report', str(tmp_path / 'empty'), '--out', str(tmp_path / 'o')]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('mmr report: ') and 'no bag found' in err[0]


def test_bag_without_object_state_is_one_clear_error(tmp_path, capsys):
    run, _ = make_run(tmp_path, 'nostate', object_state=False)
    with pytest.raises(ReportError, match='no /object/state topic'):
        read_run(run)
    assert mmr_main(['report', str(run)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('mmr report: ') and '/object/state' in err[0]
    assert not (run / 'report' / 'report.md').exists()


def test_control_chatter_counts_only_successive_periods():
    from mmr_bringup.metrics import control_chatter

    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 6.0, 7.0])  # period 1, one command lost at 5
    tau = np.array([[0.0], [5.0], [1.0], [2.0], [4.0], [100.0], [101.0]])
    # After settle 1: pairs (1,2) 4, (2,3) 1, (3,4) 2, (6,7) 1; (4,6) spans the gap.
    assert control_chatter({'a': (t, tau)}, settle=1.0) == pytest.approx(2.0)
    shuffled = np.random.default_rng(0).permutation(len(t))
    assert control_chatter({'a': (t[shuffled], tau[shuffled])}, settle=1.0) == pytest.approx(2.0)
    two = control_chatter({'a': (t, tau), 'b': (t, 2 * tau)}, settle=1.0)
    assert two == pytest.approx(3.0)  # every joint of every robot, averaged
    assert math.isnan(control_chatter({'a': (t, tau)}, settle=10.0))


def test_comparison_names_the_thesis_figure_of_the_laws():
    from types import SimpleNamespace as R

    from mmr_bringup.report import comparison_figure

    def of(*laws):
        return comparison_figure([R(law=law) for law in laws])

    assert of('vdc', 'computed_torque') == 'Fig. 4.15'
    assert of('backstepping', 'computed_torque') == 'Fig. 6.12'
    assert of('sliding_mode', 'sliding_mode_wang', 'sliding_mode_conventional') == 'Fig. 7.7'
    assert of('vdc', 'sliding_mode') == 'Figs. 4.15/6.12/7.7'


@pytest.mark.parametrize(
    ('rejected', 'reason'),
    [
        ((0, 3, 0), 'controllers rejected inputs (mmr2 3; see their logs)'),
        ((0, 0, 7), 'the sim rejected 7 commands (non-finite or wrong length)'),
    ],
)
def test_a_run_with_rejected_inputs_or_commands_fails(tmp_path, rejected, reason):
    """Every command rejected used to end a run with complete: true and exit 0."""
    run, _ = make_run(tmp_path, 'rejected', 'vdc', seed=5, rejected=rejected)
    m = write_metrics(run, run / 'bag', {'exit_codes': {'sim': 0}})
    assert m['complete'] is False
    assert m['failure'] == f'unhealthy run: {reason}'
    assert m['rejected_inputs_controllers'] == {'mmr1': rejected[0], 'mmr2': rejected[1]}
    assert m['rejected_commands_sim'] == rejected[2]
    assert m['position_rms_m'] is not None  # the figures are still there
    # mmr run then exits with the unhealthy code, distinct from a fault's 1 ...
    assert exit_code_after_metrics(0, None, m) == UNHEALTHY_EXIT_CODE == 6
    # ... and a run that already failed or was stopped keeps its own code.
    assert exit_code_after_metrics(1, 'sim exited with code 1', m) == 1
    assert exit_code_after_metrics(5, None, m) == 5
    ok, _ = make_run(tmp_path, 'healthy', 'vdc', seed=5)
    healthy = write_metrics(ok, ok / 'bag', {'exit_codes': {'sim': 0}})
    assert healthy['complete'] is True
    assert exit_code_after_metrics(0, None, healthy) == 0


def test_the_terminal_table_warns_of_a_wheel_off_the_ground(runs):
    """``mmr run``'s summary: the smallest wheel load of the run, and a warning naming each
    robot of ``wheel_unloaded`` (here mmr2, whose wheel load reached 0 N at k = 300)."""
    from mmr_bringup.metrics import summary_table

    _, (run, _), _ = runs
    text = summary_table(run_metrics(read_run(run)))
    assert re.search(r'wheel load min\s+0 N', text), text
    warnings = [line for line in text.splitlines() if 'warning' in line]
    assert len(warnings) == 1 and 'mmr2 lost the ground' in warnings[0], text
    assert 'no traction' in summary_table({'wheel_unloaded': ['mmr1']})
    assert 'warning' not in summary_table({'wheel_load_min_n': {'mmr1': 12.0}})
