# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Gains changed while running (``set_gains``, ``set_internal_force_desired``), for every law.

Truth: a law built afresh by the registry with the new gains and given the running law's
adapted state (θ̂, â, filters). After ``set_gains`` the running law's next step must equal that
law's step and differ from the step of one with the old gains; bad values must raise and
change nothing. The gain names each level declares are checked against ``config/gains.yaml``.
"""

import numpy as np
import pinocchio as pin
import pytest

from mmr_control.laws import REGISTRY, make_object_policy, make_robot_controller
from mmr_control.laws.base import ObjectPolicy, RobotLaw, RobotReference, RobotState
from mmr_control.model import MMRModel
from mmr_control.object_control import nominal_object_params
from mmr_control.scenario import LAWS, load_gain_sets
from mmr_control.trajectory import TrajectorySample

SETS = load_gain_sets()
DT = 0.005
#: The adapted state of a robot law / an object policy (what set_gains must keep).
ROBOT_STATE = ('theta', 'theta_a', 'a_hat', 't')
OBJECT_STATE = ('theta_hat', 'F_int_filt', 'F_int_d_filt')
PLACEMENTS = [
    pin.SE3(np.eye(3), np.array([0.5, 0.0, 0.0])),
    pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, np.pi), np.array([-0.5, 0.0, 0.0])),
]


@pytest.fixture(scope='module')
def model():
    return MMRModel.from_parameter_set('thesis_sim')


def _gains(law: str) -> dict:
    named = [k for k in SETS[law] if not k.startswith('_')]
    return dict(SETS[law][named[0]])


def _changes(law: str, gains: dict) -> dict:
    """Every tunable gain the set gives, changed (β stays in (0, 1])."""
    out = {}
    for k in REGISTRY[law].tunable:
        if k not in gains:
            continue
        v = np.asarray(gains[k], dtype=float)
        new = v * 0.8 if k == 'beta' else v * 1.25 + 0.1
        out[k] = float(new) if new.ndim == 0 else new.tolist()
    return out


def _robot_io(rng):
    state = RobotState(
        np.r_[rng.normal(size=2), rng.uniform(-3.0, 3.0)],
        rng.uniform(-1.0, 1.0, 6),
        rng.normal(scale=0.3, size=6),
    )
    pose = pin.SE3(pin.rpy.rpyToMatrix(*rng.normal(scale=0.3, size=3)), rng.normal(size=3))
    return state, RobotReference(*(rng.normal(size=6) for _ in range(5)), pose)


def _object_io(rng):
    d = TrajectorySample(0.0, *(rng.normal(size=4) for _ in range(4)))
    R = pin.rpy.rpyToMatrix(*rng.normal(scale=0.2, size=3))
    return d, rng.normal(size=3), R, rng.normal(size=6), rng.normal(size=(2, 6)), DT


def _copy_state(src, dst, names) -> None:
    for n in names:
        v = getattr(src, n, None)
        if v is not None:
            setattr(dst, n, v.copy() if isinstance(v, np.ndarray) else v)


def _refs(refs) -> np.ndarray:
    return np.concatenate(
        [refs.twist_required.ravel(), refs.twist_required_dot.ravel(), refs.wrench_required.ravel()]
    )


@pytest.mark.parametrize('law', LAWS)
def test_gain_names_match_gains_yaml(law, model):
    spec = SETS[law]
    known = set(spec['_required']) | set(spec['_optional'])
    ctrl = make_robot_controller(law, model, _gains(law))
    pol = make_object_policy(
        law, PLACEMENTS, nominal_object_params('thesis_sim'), _gains(law), np.zeros(6)
    )
    assert isinstance(ctrl, RobotLaw) and isinstance(pol, ObjectPolicy)
    for level in (ctrl, pol):
        assert set(level.gain_names) | set(level.other_gain_names) == known
        assert level.positive_gains == set(spec['_required'])
    assert set(ctrl.gain_names) | set(pol.gain_names) == known
    assert set(REGISTRY[law].tunable) <= known


@pytest.mark.parametrize('law', LAWS)
def test_robot_set_gains_equals_a_fresh_law_with_the_adapted_state(law, model):
    rng = np.random.default_rng(3)
    gains = _gains(law)
    ctrl = make_robot_controller(law, model, gains)
    for _ in range(10):  # adapt θ̂ / â away from their initial values
        ctrl.step(*_robot_io(rng), DT)
    changes = _changes(law, gains)
    assert changes
    objects = {k: 1.0 for k in ctrl.other_gain_names if k not in ctrl.gain_names}
    ctrl.set_gains({**changes, **objects})  # the object level's gains: accepted, ignored
    new = make_robot_controller(law, model, {**gains, **changes})
    old = make_robot_controller(law, model, gains)
    for other in (new, old):
        _copy_state(ctrl, other, ROBOT_STATE)
    state, ref = _robot_io(rng)
    tau = ctrl.step(state, ref, DT).copy()
    np.testing.assert_array_equal(tau, new.step(state, ref, DT))
    np.testing.assert_array_equal(ctrl.theta_hat(), new.theta_hat())
    np.testing.assert_array_equal(ctrl.signals, new.signals)
    assert np.abs(tau - old.step(state, ref, DT)).max() > 1e-6


@pytest.mark.parametrize('law', LAWS)
def test_object_set_gains_equals_a_fresh_policy_with_the_adapted_state(law, model):
    rng = np.random.default_rng(4)
    gains = _gains(law)
    params = nominal_object_params('thesis_sim')
    F_int_d = rng.normal(size=6)
    pol = make_object_policy(law, PLACEMENTS, params, gains, F_int_d)
    for _ in range(10):
        pol.step(*_object_io(rng))
    changes = _changes(law, gains)
    pol.set_gains(changes)  # the robot level's gains among them: ignored
    new = make_object_policy(law, PLACEMENTS, params, {**gains, **changes}, F_int_d)
    old = make_object_policy(law, PLACEMENTS, params, gains, F_int_d)
    for other in (new, old):
        _copy_state(pol, other, OBJECT_STATE)
    io = _object_io(rng)
    refs = _refs(pol.step(*io))
    np.testing.assert_array_equal(refs, _refs(new.step(*io)))
    np.testing.assert_array_equal(pol.theta_hat, new.theta_hat)
    if set(changes) & set(pol.gain_names):  # computed torque's object level has no gains
        assert np.abs(refs - _refs(old.step(*io))).max() > 1e-6


@pytest.mark.parametrize('law', LAWS)
def test_bad_gains_raise_and_change_nothing(law, model):
    rng = np.random.default_rng(5)
    gains = _gains(law)
    ctrl = make_robot_controller(law, model, gains)
    pol = make_object_policy(
        law, PLACEMENTS, nominal_object_params('thesis_sim'), gains, np.zeros(6)
    )
    required = SETS[law]['_required']
    name = ctrl.gain_names[0]
    for level in (ctrl, pol):
        with pytest.raises(ValueError, match=r"unknown gain\(s\) \['no_such_gain'\]"):
            level.set_gains({name: 1.0, 'no_such_gain': 1.0})
        for bad in (float('nan'), float('inf'), 'ten'):
            with pytest.raises(ValueError, match=name):
                level.set_gains({name: bad})
        for k in required:  # the scenario's rule for required gains: positive
            for bad in (0.0, -1.0):
                with pytest.raises(ValueError, match='positive'):
                    level.set_gains({k: bad})
        for k in getattr(level, 'fixed_gains', ()):
            with pytest.raises(ValueError, match='cannot change while running'):
                level.set_gains({k: 1.0})
    # Nothing of a rejected call was applied: the steps equal a law never touched.
    ref_ctrl = make_robot_controller(law, model, gains)
    state, ref = _robot_io(rng)
    np.testing.assert_array_equal(ctrl.step(state, ref, DT), ref_ctrl.step(state, ref, DT))


def test_a_rejected_combination_applies_nothing(model):
    gains = _gains('sliding_mode')
    ctrl = make_robot_controller('sliding_mode', model, gains)
    K_s = ctrl.K_s
    with pytest.raises(ValueError, match='wheel_torque_max'):
        ctrl.set_gains({'K_s': 2.0 * K_s, 'wheel_torque_max': -1.0})
    assert ctrl.K_s == K_s


@pytest.mark.parametrize('law', LAWS)
def test_set_internal_force_desired_equals_a_fresh_policy(law):
    rng = np.random.default_rng(6)
    gains = _gains(law)
    params = nominal_object_params('thesis_sim')
    pol = make_object_policy(law, PLACEMENTS, params, gains, rng.normal(size=6))
    for _ in range(10):
        pol.step(*_object_io(rng))
    F_new = rng.normal(size=6)
    pol.set_internal_force_desired(F_new)
    new = make_object_policy(law, PLACEMENTS, params, gains, F_new)
    _copy_state(pol, new, OBJECT_STATE)
    io = _object_io(rng)
    np.testing.assert_array_equal(_refs(pol.step(*io)), _refs(new.step(*io)))
    with pytest.raises(ValueError, match='shape'):
        pol.set_internal_force_desired(np.zeros(5))
    with pytest.raises(ValueError, match='finite'):
        pol.set_internal_force_desired(np.full(6, np.nan))


@pytest.mark.parametrize('law', [n for n, e in REGISTRY.items() if e.force_gain])
def test_internal_force_control_off_holds_while_running(law):
    # make_object_policy(internal_force_control=False): F_int^d and the force gain stay zero.
    pol = make_object_policy(
        law,
        PLACEMENTS,
        nominal_object_params('thesis_sim'),
        _gains(law),
        np.ones(6),
        internal_force_control=False,
    )
    force_gain = REGISTRY[law].force_gain
    with pytest.raises(ValueError, match='cannot change while running'):
        pol.set_gains({force_gain: 1.0})
    with pytest.raises(ValueError, match='internal-force control is off'):
        pol.set_internal_force_desired(np.ones(6))
    np.testing.assert_array_equal(pol.F_int_d, np.zeros(6))
