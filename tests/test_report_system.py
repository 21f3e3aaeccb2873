# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""``mmr run ch4_sim --duration 3 --report`` end to end: the report written next to the run, its
metrics against the raw bag read here independently, and metrics.json equal to them exactly.

One real run per module (~20 s wall on the 2-core dev machine).
"""

import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from graph_run import mmr_run, timeout_mark
from rosbags.highlevel import AnyReader

from mmr_bringup.report_data import read_run, run_metrics
from mmr_control.grasp import Grasp
from mmr_control.scenario import Scenario

# One run of the graph, limited by its progress (graph_run); pytest-timeout a backstop.
pytestmark = [pytest.mark.system, timeout_mark(runs=1)]

SETTLE = 2.0


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp('report_system') / 'run'
    proc = mmr_run(  # in a fresh domain of its own
        [
            'run',
            'ch4_sim',
            '--duration',
            '3',
            '--out',
            str(out),
            '--report',
        ]
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return out, proc


def _bag_series(bag: Path):
    """Object pose pairs and wrenches straight from the bag (last message per stamp)."""
    ref, state, wrench = {}, {}, {}
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic not in ('/object/reference', '/object/state') and not conn.topic.endswith(
                '/ee_wrench'
            ):
                continue
            m = reader.deserialize(raw, conn.msgtype)
            s = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
            if conn.topic.endswith('/ee_wrench'):
                f, n = m.wrench.force, m.wrench.torque
                wrench.setdefault(s, {})[conn.topic.split('/')[1]] = [f.x, f.y, f.z, n.x, n.y, n.z]
            else:
                p, o = m.pose.position, m.pose.orientation
                R = pin.Quaternion(o.w, o.x, o.y, o.z).normalized().toRotationMatrix()
                item = (np.array([p.x, p.y, p.z]), R)
                if conn.topic == '/object/reference':
                    item += (np.array(m.internal_force_desired),)
                (ref if conn.topic == '/object/reference' else state)[s] = item
    return ref, state, wrench


def test_report_written_by_mmr_run_report(run):
    out, proc = run
    md = (out / 'report' / 'report.md').read_text()
    for name in (
        'trajectory_xy.png',
        'tracking_errors.png',
        'internal_forces.png',
        'parameters_ch4_sim_vdc_mmr1.png',
        'efforts_ch4_sim_vdc.png',
        'signals_ch4_sim_vdc_mmr1.png',
    ):
        assert (out / 'report' / name).stat().st_size > 20_000, name
        assert f'`{name}`' in md
    assert 'report: figure' in proc.stderr
    assert '| law | vdc |' in md


def test_report_metrics_equal_independent_bag_metrics(run):
    out, _ = run
    ref, state, wrench = _bag_series(out / 'bag')
    stamps = sorted(set(ref) & set(state))
    t = (np.array(stamps) - stamps[0]) * 1e-9
    keep = t >= SETTLE
    pos = np.array([np.linalg.norm(ref[s][0] - state[s][0]) for s in stamps])[keep]
    # Angle of R_d R^T from its log (pinocchio), not from the trace as metrics.py does.
    ang = np.array([np.linalg.norm(pin.log3(ref[s][1] @ state[s][1].T)) for s in stamps])[keep]
    scenario = Scenario.load(out / 'scenario.yaml')
    grasp = Grasp(
        [(pin.rpy.rpyToMatrix(*r.grasp[3:]), np.array(r.grasp[:3])) for r in scenario.robots]
    )
    forces = []
    for s, k in zip(stamps, keep, strict=True):
        w = wrench.get(s, {})
        if k and len(w) == len(scenario.robots):
            F = grasp.internal_force(np.concatenate([w[r] for r in scenario.robot_names]))
            d = ref[s][2] if ref[s][2].size == F.size else np.zeros_like(F)
            forces.append((d - F).reshape(-1, 6)[:, :3].ravel())
    forces = np.array(forces)

    m = run_metrics(read_run(out), SETTLE)
    np.testing.assert_allclose(m['position_rms_m'], math.sqrt(np.mean(pos**2)), rtol=1e-9)
    np.testing.assert_allclose(m['position_max_m'], pos.max(), rtol=1e-9)
    # log3 and arccos of the trace agree to ~1e-8 rad at these small angles.
    np.testing.assert_allclose(m['orientation_rms_rad'], math.sqrt(np.mean(ang**2)), atol=1e-7)
    np.testing.assert_allclose(
        m['internal_force_rms_n'], math.sqrt(np.mean(np.sum(forces**2, axis=1))), rtol=1e-9
    )
    # metrics.json is the same function on the same bag: equal, key by key, no tolerance.
    recorded = json.loads((out / 'metrics.json').read_text())
    assert recorded['complete'] is True and recorded['failure'] is None
    shown = json.loads(json.dumps(m).replace('NaN', 'null'))
    for key, value in shown.items():
        assert recorded[key] == value, key
    md = (out / 'report' / 'report.md').read_text()
    assert 'Against metrics.json' not in md
    assert f'| position RMS [mm] | {recorded["position_rms_m"] * 1000:.4g} |' in md
