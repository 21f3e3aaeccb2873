# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Scenario loading: every shipped scenario validates; each bad input is one clear error."""

import copy
import math
import pathlib

import pytest
import yaml

from mmr_control.scenario import LAWS, Scenario, ScenarioError, load_gain_sets

#: The shipped cooperative-transport scenarios (the formation ones are their own kind).
SCENARIOS = sorted(
    p
    for p in (pathlib.Path(__file__).resolve().parents[2] / 'mmr_bringup' / 'scenarios').glob(
        '*.yaml'
    )
    if yaml.safe_load(p.read_text()).get('kind', 'transport') == 'transport'
)
BASE = yaml.safe_load(SCENARIOS[[p.stem for p in SCENARIOS].index('ch4_sim')].read_text())


def test_shipped_scenarios_load_and_name_themselves():
    assert len(SCENARIOS) >= 10
    for path in SCENARIOS:
        s = Scenario.load(path)
        assert s.name == path.stem
        assert s.thesis.startswith('Ch.')
        assert len(s.robots) >= 2
        for law in LAWS:  # every shipped scenario can be run with every law
            assert Scenario.load(path, law=law).gains


def test_thesis_gain_sets_are_the_printed_numbers():
    sets = load_gain_sets()
    # Ch. 4.5: K_B = 25, K_a = 15, K_o = 50, K_λ = 5, ρ_o = 0.7, ρ_B = 0.8, ρ_a = 0.8.
    sim = sets['vdc']['ch4_sim']
    assert [sim[k] for k in ('K_B', 'K_a', 'K_o', 'K_lambda', 'rho_o', 'rho_B', 'rho_a')] == [
        25,
        15,
        50,
        5,
        0.7,
        0.8,
        0.8,
    ]
    # Ch. 4.6: 2.5, 1.5, 5, 5, 0.7, 0.8, 0.8.
    exp = sets['vdc']['ch4_exp']
    assert [exp[k] for k in ('K_B', 'K_a', 'K_o', 'K_lambda', 'rho_o', 'rho_B', 'rho_a')] == [
        2.5,
        1.5,
        5,
        5,
        0.7,
        0.8,
        0.8,
    ]


def test_ring_layout_gives_any_count_facing_the_centre():
    d = copy.deepcopy(BASE)
    d['robots'] = {'layout': 'ring', 'count': 2, 'radius': 0.5}
    for n in (2, 3, 4):
        s = Scenario.from_dict(d, robots=n)
        assert s.robot_names == tuple(f'mmr{i + 1}' for i in range(n))
        for r in s.robots:
            x, y, _, _, _, yaw = r.grasp
            assert math.hypot(x, y) == pytest.approx(0.5)
            # The approach axis (grasp x) points at the object's centre.
            assert math.cos(yaw) * x + math.sin(yaw) * y == pytest.approx(-0.5)


def _bad(**changes):
    d = copy.deepcopy(BASE)
    for k, v in changes.items():
        if v is None:
            d.pop(k)
        else:
            d[k] = v
    return d


@pytest.mark.parametrize(
    ('data', 'kwargs', 'match'),
    [
        (_bad(law='pid'), {}, r"law: unknown control law 'pid'"),
        (BASE, {'law': 'pid'}, r"law: unknown control law 'pid'"),
        (_bad(gains={'vdc': 'ch9'}), {}, r"unknown gain set 'ch9' for law 'vdc'"),
        (_bad(gains={'K_B': 25.0}), {}, r"gains: missing \['K_a', 'K_lambda'"),
        (_bad(gains=None), {}, r"missing key 'gains'"),
        (_bad(params='ur5'), {}, r"unknown parameter set 'ur5'"),
        (BASE, {'robots': 3}, r'--robots 3 asked, but this scenario lists 2 robots'),
        (_bad(robots=[{'name': 'mmr1', 'grasp': [0, 0, 0, 0, 0, 0]}]), {}, 'at least 2 robots'),
        (
            _bad(
                robots=[
                    {'name': 'mmr1', 'grasp': [0, 0.5, 0, 0, 0, 0]},
                    {'name': 'mmr2', 'grasp': [0, 0.5, 0, 0, 0, 0]},
                ]
            ),
            {},
            'mmr2 and mmr1 grasp the object at the same point',
        ),
        (
            _bad(
                robots=[
                    {'name': 'mmr1', 'grasp': [0, 0.5, 0]},
                    {'name': 'mmr2', 'grasp': [0, -0.5, 0, 0, 0, 0]},
                ]
            ),
            {},
            r'robots\[0\].grasp: expected 6 numbers',
        ),
        (_bad(internal_force={'lambda_d': [1, 2]}), {}, r'lambda_d: expected 3 or 6\(N-1\) = 6'),
        (_bad(workspace={'x': [0, 4]}), {}, r'leaves the workspace: at t = .* x = 4\.\d+ m'),
        (_bad(duration=-3), {}, 'duration: must be a positive number'),
        (_bad(speed=3), {}, r"unknown key\(s\) \['speed'\]"),
        (_bad(world={'robots': []}), {}, r"world: \['robots'\] are given at the top level"),
        # Accepted before (docs/safety.md): booleans and strings as numbers, fractional counts,
        # names that reach outside runs/.
        (
            _bad(
                robots=[
                    {'name': 'mmr1', 'grasp': [0, 0.5, 0, 0, 0, True]},
                    {'name': 'mmr2', 'grasp': [0, -0.5, 0, 0, 0, 0]},
                ]
            ),
            {},
            r'robots\[0\].grasp: expected 6 numbers',
        ),
        (_bad(duration='3'), {}, "duration: expected a number, got '3'"),
        (_bad(duration=True), {}, 'duration: expected a number, got True'),
        (
            _bad(robots={'layout': 'ring', 'count': 2.9, 'radius': 0.5}),
            {},
            'robots.count: expected a whole',
        ),
        (_bad(robots={'layout': 'ring', 'count': 'three', 'radius': 0.5}), {}, 'robots.count'),
        (
            _bad(robots={'layout': 'ring', 'radius': 0.5, 'height': [1]}),
            {},
            r'robots.height: expected a number',
        ),
        (_bad(name='../../etc/x'), {}, r"name: '../../etc/x' names the run folder"),
        (_bad(name='.hidden'), {}, 'not starting with'),
        (_bad(name='a b'), {}, 'letters, digits'),
        (_bad(divergence={'position': 0}), {}, 'divergence.position: must be a positive number'),
        (_bad(divergence={'orientation': '1'}), {}, 'divergence.orientation: expected a number'),
        (_bad(divergence={'periods': 2.5}), {}, 'divergence.periods: expected an integer'),
        (_bad(divergence={'periods': True}), {}, 'divergence.periods: expected an integer'),
        (_bad(divergence={'pos': 1.0}), {}, r"divergence: unknown key\(s\) \['pos'\]"),
        (_bad(divergence=[0.3]), {}, 'divergence: expected a mapping'),
        (_bad(control_period=0), {}, 'control_period: must be a positive number'),
        # A trajectory of 3.2e7 s: the start check would walk it for days (the fuzz found one).
        (
            _bad(trajectory={**BASE['trajectory'], 'duration': 3.2e7}),
            {},
            'trajectory.duration: 3.2e[+]?07 s, longer than the 3600 s',
        ),
        # The velocity type integrates its duration when built: refused before (89 GiB asked).
        (
            _bad(trajectory={'type': 'velocity_ch7', 'start': [2, 0.5, 1, 0], 'duration': 1.2e7}),
            {},
            'trajectory.duration: 1.2e[+]?07 s, longer than the 3600 s',
        ),
        (
            _bad(control_period={'vdc': 0.005, 'smc': 0.002}),
            {},
            r"control_period: unknown key\(s\) \['smc'\]",
        ),
        (
            _bad(control_period={'default': '5 ms'}),
            {},
            "control_period.default: expected a number, got '5 ms'",
        ),
        (
            _bad(control_period={'sliding_mode': -1}),
            {'law': 'sliding_mode'},
            'control_period.sliding_mode: must be a positive number',
        ),
    ],
)
def test_bad_scenarios_are_one_clear_error(data, kwargs, match):
    with pytest.raises(ScenarioError, match=match) as info:
        Scenario.from_dict(data, source='bad.yaml', **kwargs)
    assert str(info.value).startswith('bad.yaml: ')


def test_divergence_bounds_are_optional_and_round_trip():
    assert Scenario.from_dict(_bad(divergence=None)).divergence == {}
    s = Scenario.from_dict(_bad(divergence={'position': 0.2, 'periods': 5}))
    assert s.divergence == {'position': 0.2, 'periods': 5}
    assert Scenario.from_dict(s.to_dict()).divergence == s.divergence


def test_a_control_period_per_law_falls_back_to_the_default():
    per_law = {'default': 0.005, 'sliding_mode': 0.002}
    assert Scenario.from_dict(_bad(control_period=per_law)).control_period == 0.005
    s = Scenario.from_dict(_bad(control_period=per_law), law='sliding_mode')
    assert s.control_period == 0.002
    # The run's scenario.yaml says the one period that ran.
    assert s.to_dict()['control_period'] == 0.002
    assert Scenario.from_dict(s.to_dict()).control_period == 0.002
    # Without a default: the design's 200 Hz, as for a scenario without control_period.
    bare = Scenario.from_dict(_bad(control_period={'sliding_mode': 0.002}), law='vdc')
    assert bare.control_period == 0.005
    assert Scenario.from_dict(_bad(control_period=None)).control_period == 0.005


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ScenarioError, match=r'scenario file .*nope.yaml does not exist'):
        Scenario.load(tmp_path / 'nope.yaml')
    bad = tmp_path / 'broken.yaml'
    bad.write_text('name: [unclosed\n')
    with pytest.raises(ScenarioError, match='not valid YAML'):
        Scenario.load(bad)


def test_to_dict_round_trips_with_overrides_baked_in():
    d = copy.deepcopy(BASE)
    d['robots'] = {'layout': 'ring', 'count': 2, 'radius': 0.5}
    s = Scenario.from_dict(d, law='computed_torque', robots=3, duration=4.0)
    back = Scenario.from_dict(yaml.safe_load(yaml.safe_dump(s.to_dict())))
    assert back.law == 'computed_torque' and back.duration == 4.0
    assert back.robots == s.robots and back.gains == s.gains
    assert back.to_dict() == s.to_dict()


def test_a_variant_replaces_whole_keys_of_its_base(tmp_path):
    base = copy.deepcopy(BASE)
    (tmp_path / 'base.yaml').write_text(yaml.safe_dump(base))
    (tmp_path / 'fast.yaml').write_text(
        yaml.safe_dump(
            {
                'variant_of': 'base',
                'name': 'fast',
                'control_period': 0.01,
                'trajectory': {**base['trajectory'], 'duration': 5.0},
            }
        )
    )
    v, b = Scenario.load(tmp_path / 'fast.yaml'), Scenario.load(tmp_path / 'base.yaml')
    assert v.name == 'fast' and v.control_period == 0.01 and b.control_period == 0.005
    assert v.trajectory_config['duration'] == 5.0 != b.trajectory_config['duration']
    assert v.robots == b.robots and v.gains == b.gains and v.duration == b.duration
    # What a run writes (scenario.yaml) is whole: it loads without its base.
    assert Scenario.from_dict(v.to_dict()).to_dict() == v.to_dict()
    for body, match in [
        ({'variant_of': 'nope'}, r'variant_of: no scenario .*nope\.yaml'),
        ({'variant_of': 'base.yaml'}, 'the name of a scenario in the same directory'),
        ({'variant_of': '../base'}, 'the name of a scenario in the same directory'),
        ({'variant_of': 'fast'}, "'fast' is itself a variant"),
        ({'variant_of': 'base', 'nonsense': 1}, r"unknown key\(s\) \['nonsense'\]"),
    ]:
        (tmp_path / 'bad.yaml').write_text(yaml.safe_dump(body))
        with pytest.raises(ScenarioError, match=match):
            Scenario.load(tmp_path / 'bad.yaml')


def test_the_lab_variants_are_their_experiments_at_15_ms():
    by_name = {p.stem: p for p in SCENARIOS}
    for name in ('ch4_exp', 'ch5_exp', 'ch6_exp1', 'ch6_exp2', 'ch7_exp'):
        lab, exp = Scenario.load(by_name[f'{name}_lab']), Scenario.load(by_name[name])
        assert lab.control_period == 0.015 and lab.gains != exp.gains
        assert lab.trajectory_config == exp.trajectory_config and lab.robots == exp.robots
        assert lab.internal_force == exp.internal_force and lab.duration == exp.duration
