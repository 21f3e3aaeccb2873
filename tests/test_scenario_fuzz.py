# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Property: every malformed scenario is one clear error, and nothing is started (issue 13).

Starting from each shipped scenario, hypothesis deletes keys, replaces any nested value by one of
another type (strings with ``../``, ``#``, NUL or 5000 characters, None, booleans, huge,
negative, NaN and infinite numbers, lists of the wrong length, nested mappings), gives a number
another number, adds unknown keys or list elements, cuts the file's text short, and for a
transport scenario adds ``mmr run`` overrides (--law, --robots, --duration, --wrench-source).
The file is then loaded and resolved the way ``mmr run``
does before it starts a node (``cli.run``: :func:`scenario_kind`, the kind's loader,
:func:`write_run_files` with :func:`node_specs`). Each example either

* is refused with a ``ValueError`` (``ScenarioError``, ``FormationConfigError``: what ``mmr run``
  turns into exit code 2, "refused before start") whose message is one non-empty line naming the
  file or a key, and the run folder stays empty; or
* is a valid scenario: finite positive durations, a team, safe run-folder and robot names, no
  NaN in any node's parameters, a world the sim itself accepts (``mmr_sim.config.WorldConfig``,
  as its node reads it), and a ``scenario.yaml`` that loads back to the same scenario.

Never a TypeError, KeyError, AttributeError, ZeroDivisionError, RecursionError, a YAML error or a
hang. Reproducible: derandomized, no example database. Pure: no process, no DDS.
"""

from __future__ import annotations

import copy
import math
import os
import re
import tempfile
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.configuration import set_hypothesis_home_dir
from hypothesis.control import currently_in_test_context

from mmr_bringup.graph import node_specs, scenario_path, write_run_files
from mmr_bringup.scenarios import load_scenario, scenario_kind, shipped_scenarios
from mmr_control.formation_config import FormationConfigError, FormationScenario
from mmr_control.scenario import (
    LAWS,
    MAX_ROBOTS,
    WRENCH_SOURCES,
    Scenario,
    ScenarioError,
    read_scenario,
)
from mmr_sim.config import WorldConfig

# Hypothesis keeps a cache of the code's constants in <cwd>/.hypothesis even without an example
# database; out of the work tree (pytest would warn that it skips collecting it).
set_hypothesis_home_dir(Path(tempfile.gettempdir()) / 'mmr-hypothesis')

#: What each shipped file says (a variant resolved against its base: the fuzz writes it elsewhere).
SHIPPED = {name: read_scenario(p) for name, p in shipped_scenarios().items()}
TRANSPORT = sorted(n for n, d in SHIPPED.items() if d.get('kind', 'transport') == 'transport')
FORMATION = sorted(n for n, d in SHIPPED.items() if d.get('kind') == 'formation')

#: Examples per kind and run (about 0.1 s each when accepted; the refusals are faster).
EXAMPLES = int(os.environ.get('MMR_FUZZ_EXAMPLES', '200'))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

NASTY_NUMBERS = [
    0,
    -1,
    -1e-9,
    1e-300,
    2**63,
    -(2**63),
    10**400,
    1e308,
    -1e308,
    math.nan,
    math.inf,
    -math.inf,
]
NASTY_STRINGS = ['', '../', '../../etc/passwd', 'a/b', '#', '# x', 'a\x00b', 'x' * 5000, '.hidden']
SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.sampled_from(NASTY_NUMBERS),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(NASTY_STRINGS),
    st.text(st.characters(codec='utf-8'), max_size=12),
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.one_of(
        st.lists(inner, max_size=8),
        st.lists(st.floats(-10, 10), min_size=0, max_size=13),
        st.dictionaries(st.sampled_from(['a', 'name', 'x', 'pose', '../', '#']), inner, max_size=3),
    ),
    max_leaves=6,
)


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path of the tree (mapping keys and list indices), the root's children first."""
    out = []
    if isinstance(node, dict):
        items = list(node.items())
    elif isinstance(node, list):
        items = list(enumerate(node))
    else:
        return out
    for k, v in items:
        out.append(prefix + (k,))
        out.extend(_paths(v, prefix + (k,)))
    return out


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _parent(tree: Any, path: tuple) -> Any:
    for k in path[:-1]:
        tree = tree[k]
    return tree


#: ``mmr run``'s overrides of a transport scenario (argparse gives str, int and float).
OVERRIDES = st.fixed_dictionaries(
    {},
    optional={
        'law': st.sampled_from([*LAWS, 'nope', '']),
        'robots': st.sampled_from([0, 1, 2, 3, MAX_ROBOTS + 1, 2**63, -2]),
        'duration': st.sampled_from([5.0, 0.0, -1.0, math.nan, math.inf, 1e-300]),
        'wrench_source': st.sampled_from([*WRENCH_SOURCES, 'nope']),
    },
)


@st.composite
def mutated(draw, names: list[str]) -> tuple[str, Any, list[tuple], float | None, dict]:
    """``(name, data, the mutated key paths, cut, overrides)``: a shipped scenario with 1-3
    mutations, and for a transport one in four ``mmr run`` overrides."""
    name = draw(st.sampled_from(names))
    data = copy.deepcopy(SHIPPED[name])
    touched = []
    for _ in range(draw(st.sampled_from([1, 1, 2, 3]))):
        op = draw(st.sampled_from(['delete', 'replace', 'replace', 'extra', 'nudge', 'nudge']))
        paths = _paths(data)
        numbers = [p for p in paths if _is_number(_parent(data, p)[p[-1]])]
        if not paths or (op == 'nudge' and not numbers):
            break
        path = draw(st.sampled_from(numbers if op == 'nudge' else paths))
        parent = _parent(data, path)
        old = parent[path[-1]]
        if op == 'nudge':
            # A number of the right type but another value: what the accepting path sees most.
            parent[path[-1]] = draw(
                st.sampled_from([0, -old, 2 * old, old + 1e-4, old * 1e6, -1])
                | st.floats(-3 * abs(old) - 1, 3 * abs(old) + 1)
            )
        elif op == 'delete':
            del parent[path[-1]]
        elif op == 'replace':
            parent[path[-1]] = draw(VALUES)
        else:
            # An unknown key into a mapping, one element too many into a list.
            target = parent[path[-1]]
            if not isinstance(target, dict | list):
                target = parent
            if isinstance(target, list):
                target.append(draw(VALUES))
            else:
                key = draw(st.sampled_from(['unknown', 'x', '../', '#', 'name', '', 7, None]))
                target[key] = draw(VALUES)
                path = path + (key,)
        touched.append(path)
    # One in eight: the text itself cut short, to this fraction of its length.
    cut = draw(st.sampled_from([None] * 7 + [0.0]))
    cut = None if cut is None else draw(st.floats(0.0, 1.0))
    transport = SHIPPED[name].get('kind', 'transport') == 'transport'
    overrides = draw(OVERRIDES) if transport and draw(st.integers(0, 3)) == 0 else {}
    return name, data, touched, cut, overrides


def _refuse_or_run(
    text: str, tmp: Path, kind: str | None = None, overrides: dict | None = None
) -> tuple[Any, Path, Path]:
    """What ``mmr run FILE`` does up to its first node: ``(scenario, file, out)``; raises.

    ``kind`` given: skip ``scenario_kind`` and load with that kind's loader (a file that is not
    YAML; ``scenario_kind`` lets the YAML error through, test_a_cut_file_through_scenario_kind).
    """
    file = tmp / 'scenario.yaml'
    file.write_text(text, encoding='utf-8')
    out = tmp / 'run'
    path = scenario_path(str(file))
    if (kind or scenario_kind(path)) == 'formation':
        scenario = FormationScenario.load(path) if kind else load_scenario(path, duration=None)
    else:
        given = {'law': None, 'robots': None, 'duration': None, 'wrench_source': None}
        scenario = Scenario.load(path, **(given | (overrides or {})))
    write_run_files(scenario, out, lambda world_file: node_specs(scenario, world_file=world_file))
    return scenario, file, out


def _no_nan(value: Any, where: str) -> None:
    if isinstance(value, float):
        assert not math.isnan(value), f'{where} is NaN'
    elif isinstance(value, dict):
        for k, v in value.items():
            _no_nan(v, f'{where}.{k}')
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            _no_nan(v, f'{where}[{i}]')


def _check_valid(scenario: Any, out: Path) -> None:
    """An accepted scenario is one a run can start with."""
    assert math.isfinite(scenario.duration) and scenario.duration > 0.0
    assert math.isfinite(scenario.control_period) and scenario.control_period > 0.0
    assert sorted(p.name for p in out.iterdir()) == ['params.yaml', 'scenario.yaml', 'world.yaml']
    params = yaml.safe_load((out / 'params.yaml').read_text())
    _no_nan(params, 'params.yaml')
    # The sim's own check of its world file, as its node does it (sim_node._world_config).
    world = yaml.safe_load((out / 'world.yaml').read_text())
    assert 'physics_dt' not in world and 'control_period' not in world
    team = scenario.followers if isinstance(scenario, FormationScenario) else scenario.robots
    assert len(world['robots']) == len(team)
    WorldConfig.from_dict(world | {'physics_dt': 1e-3, 'control_period': scenario.control_period})
    effective = yaml.safe_load((out / 'scenario.yaml').read_text())
    # The run folder (runs/<name>-...) and the robots' namespaces.
    assert re.fullmatch(r'[A-Za-z0-9_-][A-Za-z0-9_.-]{0,99}', scenario.name), scenario.name
    names = [r.name for r in team]
    assert all(re.fullmatch(r'[A-Za-z][A-Za-z0-9_]*', n) for n in names) and len(set(names)) == len(
        names
    ), names
    if isinstance(scenario, FormationScenario):
        assert len(scenario.followers) >= 1
        assert math.isfinite(scenario.leader_duration) and scenario.leader_duration > 0.0
        assert FormationScenario.from_dict(effective) == scenario.__class__.from_dict(
            scenario.to_dict()
        )
    else:
        assert len(scenario.robots) >= 2
        assert all(math.isfinite(v) for r in scenario.robots for v in r.grasp)
        assert Scenario.from_dict(effective).to_dict() == scenario.to_dict()


def _check(name: str, data: Any, touched: list[tuple], cut: float | None, overrides: dict) -> None:
    text = yaml.safe_dump(data, sort_keys=False)
    if cut is not None:
        text = text[: int(len(text) * cut)]
    kind = None if cut is None else SHIPPED[name].get('kind', 'transport')
    with tempfile.TemporaryDirectory() as tmp:
        try:
            scenario, file, out = _refuse_or_run(text, Path(tmp), kind, overrides)
        except (ScenarioError, FormationConfigError, ValueError) as exc:
            assert type(exc) in (ScenarioError, FormationConfigError, ValueError), type(exc)
            msg = str(exc)
            assert msg and '\n' not in msg, f'not one line: {msg!r}'
            named = {str(Path(tmp) / 'scenario.yaml')} | {
                str(k) for p in touched for k in p if k != ''
            }
            named |= {k for k in _keys(SHIPPED[name]) if len(k) > 1} | set(overrides)
            quoted = {repr(k) for p in touched for k in p}  # e.g. unknown key(s) ['']
            assert any(re.search(rf'(?<!\w){re.escape(n)}(?!\w)', msg) for n in named) or any(
                q in msg for q in quoted
            ), f'names neither the file nor a key: {msg!r}'
            assert not (Path(tmp) / 'run').exists() or not any((Path(tmp) / 'run').iterdir()), (
                f'refused ({msg}) but wrote {sorted((Path(tmp) / "run").iterdir())}'
            )
            _event('refused')
            return
        _event('accepted')
        _check_valid(scenario, out)


def _event(outcome: str) -> None:
    """Count the outcome (``--hypothesis-show-statistics``) when hypothesis runs the check."""
    if currently_in_test_context():
        event(outcome)


def _keys(node: Any) -> list[str]:
    return [str(p[-1]) for p in _paths(node) if isinstance(p[-1], str)]


@FUZZ
@given(mutated(TRANSPORT))
def test_a_mutated_transport_scenario_is_refused_clearly_or_valid(case):
    _check(*case)


@FUZZ
@given(mutated(FORMATION))
def test_a_mutated_formation_scenario_is_refused_clearly_or_valid(case):
    _check(*case)


def test_every_shipped_scenario_is_fuzzed():
    assert len(TRANSPORT) >= 10 and len(FORMATION) >= 2
    assert set(TRANSPORT) | set(FORMATION) == set(SHIPPED)


@pytest.mark.parametrize('name', sorted(SHIPPED))
def test_the_unmutated_scenarios_pass_the_property(name):
    """The property's own baseline: every shipped scenario is accepted and valid."""
    with tempfile.TemporaryDirectory() as tmp:
        scenario, _, out = _refuse_or_run(yaml.safe_dump(SHIPPED[name]), Path(tmp))
        _check_valid(scenario, out)


def test_a_cut_file_through_scenario_kind(tmp_path):
    """scenario_kind let a YAML error through: `mmr run` then ended in a traceback."""
    with pytest.raises(ValueError, match='not valid YAML'):
        _refuse_or_run('name: [ch4_sim\n', tmp_path)


def test_the_kind_of_a_variant_is_its_base_s(tmp_path):
    """scenario_kind read only the variant's own keys: a variant of a formation scenario (no
    ``kind`` of its own) was taken for a transport one; and the formation loader did not resolve
    ``variant_of`` (refused as an unknown key)."""
    base = FORMATION[0]
    (tmp_path / f'{base}.yaml').write_text(yaml.safe_dump(SHIPPED[base]), encoding='utf-8')
    variant = tmp_path / 'variant.yaml'
    variant.write_text(yaml.safe_dump({'variant_of': base, 'name': 'variant'}), encoding='utf-8')
    assert scenario_kind(tmp_path / f'{base}.yaml') == 'formation'
    assert scenario_kind(variant) == 'formation'
    loaded = load_scenario(variant, duration=None)
    assert isinstance(loaded, FormationScenario)
    assert loaded.name == 'variant'
    assert loaded.to_dict() == {
        **FormationScenario.load(tmp_path / f'{base}.yaml').to_dict(),
        'name': 'variant',
    }


# -- the bugs the property found, each as a plain example ----------------------------------------
# (each crashed, was accepted and then refused by the sim or a node, or was refused with a message
# naming nothing; the last few of each kind were found reading the loaders while fixing them)
VDC_INLINE = {'K_B': 25, 'K_a': 15, 'K_o': 50, 'K_lambda': 5, 'rho_o': 0.7, 'rho_B': 0.8}
REGRESSIONS = [
    # transport (mmr_control.scenario)
    ('ch4_sim', {('workspace', 'z'): [None, 1.5]}, r'workspace\.z: expected \[low, high\]'),
    ('ch4_sim', {('workspace',): [0.0, 7.0]}, r'workspace: expected a mapping'),
    ('ch4_sim', {('internal_force',): 'off'}, r'internal_force: expected a mapping'),
    ('ch4_sim', {('world', 'truth', 'mass_scale'): [1.3]}, r'world\.truth\.mass_scale: expected'),
    ('ch4_sim', {('world', 'truth', 'mass_scale', 'link_4'): [1.3]}, r'mass_scale\.link_4'),
    (
        'ch4_sim',
        {('world', 'truth', 'mass_scale', 'object'): -1.3},
        r'mass_scale\.object: .*positive',
    ),
    ('ch4_sim', {('world', 'physics_dt'): 0.002}, r"world: sets 'physics_dt'; timing comes from"),
    ('ch4_sim', {('world', 'friction'): {'ground': -1.0}}, r'world\.friction\.ground'),
    ('ch4_sim', {('control_period',): 0.0015}, r'control_period: .*whole multiple'),
    ('ch4_sim', {('duration',): 10**400}, r'duration: must be a positive number'),
    ('ch4_sim', {('trajectory', 'goal', 0): 10**400}, r'trajectory\.goal: expected'),
    ('ch4_sim', {('robots', 1, 'grasp', 1): 10**400}, r'robots\[1\]\.grasp: expected 6 numbers'),
    ('ch4_sim', {(7,): 1, ('zz',): 1}, r'unknown key\(s\) \[7, .zz.\]'),
    ('ch4_sim', {('gains',): {'vdc': VDC_INLINE | {'rho_a': 0.8, 'K_f': 'x'}}}, r'gains\.K_f'),
    ('ch4_sim_3robots', {('robots', 'count'): 2**63}, rf'robots\.count: .*2 to {MAX_ROBOTS}'),
    ('ch4_sim_3robots', {('robots', 'radius'): 1e-300}, r'grasp the object at the same point'),
    # formation (mmr_control.formation_config)
    ('formation_corridor', {('arm', 'bandwidth'): {}}, r'arm\.bandwidth: expected a number'),
    ('formation_corridor', {('control_period',): None}, r'control_period: expected a number'),
    ('formation_corridor', {('control_period',): 'abc'}, r'control_period: expected a number'),
    ('formation_corridor', {('control_period',): 0.0015}, r'control_period: .*whole multiple'),
    ('formation_corridor', {('duration',): math.inf}, r'duration: expected a number > 0'),
    ('formation_corridor', {('leader', 'periods'): math.nan}, r'leader\.periods: expected'),
    ('formation_corridor', {('arm', 'q_hold', 0): 10**400}, r'arm\.q_hold\[0\]: expected'),
    ('formation_corridor', {('name',): '../../x'}, r'name: .* names the run folder'),
    ('formation_corridor', {('followers', 0, 'name'): None}, r'followers\[0\]\.name: None'),
    ('formation_corridor', {('leader', 'gains'): {'k_x': 'x'}}, r'leader\.gains\.k_x: expected'),
    ('formation_corridor', {('leader', 'gains'): {'k_q': 1.0}}, r"leader\.gains: unknown .*k_q"),
    ('formation_corridor', {('platform', 'K_o'): -2.0}, r'platform\.K_o: expected a number >= 0'),
]


@pytest.mark.parametrize(
    ('name', 'changes', 'message'),
    REGRESSIONS,
    ids=[f'{n}:{".".join(map(str, next(iter(c))))}' for n, c, _ in REGRESSIONS],
)
def test_a_bug_the_property_found_is_one_clear_refusal(name, changes, message, tmp_path):
    data = copy.deepcopy(SHIPPED[name])
    for path, value in changes.items():
        _parent(data, path)[path[-1]] = value
    _check(name, data, list(changes), None, {})  # the property's own checks
    with pytest.raises((ScenarioError, FormationConfigError), match=message):
        _refuse_or_run(yaml.safe_dump(data, sort_keys=False), tmp_path)
    assert not (tmp_path / 'run').exists()


def test_an_infinite_duration_override_of_a_formation_is_refused(tmp_path):
    """load_scenario checked a formation's --duration with "> 0" only: inf was accepted."""
    file = tmp_path / 'f.yaml'
    file.write_text(yaml.safe_dump(SHIPPED['formation_corridor']))
    with pytest.raises(ValueError, match='duration'):
        load_scenario(file, duration=math.inf)


@pytest.mark.parametrize('name', ['ch4_sim', 'formation_corridor'])
@pytest.mark.parametrize(
    ('text', 'message'),
    [('name: x\nrobots: [{name: mmr1\n', 'not valid YAML at line 3'), ('', 'YAML mapping')],
)
def test_a_file_that_is_not_a_yaml_mapping_is_one_line_naming_it(name, text, message, tmp_path):
    """Both loaders (the YAML error's own text spans several lines and the formation loader let
    it through; an empty formation file was "scenario: expected a mapping", naming no file)."""
    kind = SHIPPED[name].get('kind', 'transport')
    with pytest.raises((ScenarioError, FormationConfigError)) as exc:
        _refuse_or_run(text, tmp_path, kind)
    msg = str(exc.value)
    assert '\n' not in msg and str(tmp_path / 'scenario.yaml') in msg and message in msg
