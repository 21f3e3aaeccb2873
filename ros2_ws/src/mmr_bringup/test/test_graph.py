# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The graph of a run, as data: the scenario resolved once into every node's parameters."""

import ast
import dataclasses
import math
import pathlib

import numpy as np
import pinocchio as pin
import pytest
import yaml

from mmr_bringup.graph import (
    NodeSpec,
    node_specs,
    placements,
    scenario_path,
    sim_world,
    write_run_files,
)
from mmr_bringup.scenarios import load_scenario
from mmr_control.model import MMRModel
from mmr_control.node_config import VALIDATORS, gain_specs, node_spec
from mmr_control.scenario import Scenario
from mmr_ros.param_spec import check_value, load_spec
from mmr_sim.config import WorldConfig

HERE = pathlib.Path(__file__).resolve().parent
LAUNCH = HERE.parent / 'launch' / 'mmr.launch.py'
SRC = HERE.parents[1]
SIM_SPEC = SRC / 'mmr_sim' / 'mmr_sim' / 'sim_params.yaml'
STATE_PUBLISHER_SPEC = SRC / 'mmr_bringup' / 'mmr_bringup' / 'state_publisher_params.yaml'


def test_one_controller_per_robot_in_its_namespace(tmp_path):
    sc = Scenario.load(scenario_path('ch4_sim_3robots'))
    specs, params_file = write_run_files(
        sc, tmp_path, lambda w: node_specs(sc, bag=tmp_path / 'bag', world_file=w)
    )
    labels = [s.label() for s in specs]
    assert labels == [
        'sim',
        'coordinator',
        'mmr1/controller',
        'mmr2/controller',
        'mmr3/controller',
        'state_publisher',
        'recorder',
    ]
    # No node is given the scenario file: each gets its own resolved values.
    assert not any('scenario_file' in s.parameters for s in specs)
    assert specs[2].parameters['robot'] == 'mmr1' and specs[2].namespace == '/mmr1'
    assert specs[2].parameters['law'] == sc.law
    assert specs[2].parameters['control_period'] == sc.control_period
    assert {k[6:]: v for k, v in specs[2].parameters.items() if k.startswith('gains.')} == {
        k: float(v) for k, v in sc.gains.items()
    }
    # The sim owns /clock; in lockstep the coordinator and controllers pair by stamps and do
    # not follow it (no /clock subscription); the recorder stamps the bag in sim time.
    assert 'use_sim_time' not in specs[0].parameters
    assert all(s.parameters['use_sim_time'] is False for s in specs[1:-1])
    assert specs[-1].name == 'recorder' and specs[-1].parameters['use_sim_time'] is True
    # With a timer (real time) they run on sim time; the state publisher reads no clock.
    rt = node_specs(sc, bag=tmp_path / 'bag', realtime=True)
    assert all(s.parameters['use_sim_time'] is (s.name != 'state_publisher') for s in rt[1:])
    # params.yaml holds exactly these sections, keyed by the nodes' full names.
    data = yaml.safe_load(params_file.read_text())
    assert list(data) == ['/sim', '/coordinator', '/mmr1/controller', '/mmr2/controller',
                          '/mmr3/controller', '/state_publisher', '/recorder']  # fmt: skip
    assert data['/mmr3/controller']['ros__parameters'] == specs[4].parameters
    # scenario.yaml reloads to the same scenario (what was authored, overrides baked in).
    back = Scenario.load(tmp_path / 'scenario.yaml')
    assert back.robots == sc.robots and back.law == sc.law


@pytest.mark.parametrize('name', ['ch4_sim', 'ch5_sim2', 'ch7_sim_slow', 'ch6_exp1', 'ch4_exp'])
def test_every_parameter_is_declared_and_valid(name, tmp_path):
    for law in ('vdc', 'sliding_mode', 'backstepping'):
        sc = Scenario.load(scenario_path(name), law=law)
        for spec in node_specs(sc, world_file=tmp_path / 'w.yaml'):
            if spec.executable == 'sim':
                declared = load_spec(SIM_SPEC, 'sim')
            elif spec.executable in ('coordinator', 'controller'):
                declared = {**node_spec(spec.executable), **gain_specs(law)}
            elif spec.executable == 'state_publisher':
                declared = load_spec(STATE_PUBLISHER_SPEC, 'state_publisher')
            else:
                continue
            extra = sorted(set(spec.parameters) - set(declared) - {'use_sim_time'})
            assert not extra, f'{spec.label()}: parameters it does not declare: {extra}'
            for pname, value in spec.parameters.items():
                if pname in declared:
                    why = check_value(declared[pname], value, VALIDATORS)
                    assert why is None, f'{spec.label()}: {why}'
            missing = [
                n
                for n, s in declared.items()
                if n not in spec.parameters and check_value(s, s.default, VALIDATORS)
            ]
            assert not missing, f'{spec.label()}: required and not given: {missing}'


def test_the_start_placement_puts_every_hand_on_its_grasp(tmp_path):
    sc = Scenario.load(scenario_path('ch4_sim_3robots'))
    starts = placements(sc)
    model = MMRModel.from_parameter_set(sc.params)
    x, y, z, roll, pitch, yaw = sc.object_start_pose()
    wMo = pin.SE3(pin.rpy.rpyToMatrix(roll, pitch, yaw), np.array([x, y, z]))
    for r, p in zip(sc.robots, starts, strict=True):
        q = model.configuration(np.array(p.base), np.r_[0.0, 0.0, p.q_arm])
        oMg = pin.SE3(pin.rpy.rpyToMatrix(*r.grasp[3:]), np.array(r.grasp[:3]))
        err = pin.log6(model.frame_placement('grasp', q).inverse() * (wMo * oMg)).vector
        assert np.linalg.norm(err) < 1e-8
        # By default the platforms face away from the direction of travel (+x here); mmr2's
        # default start has its footprint over mmr1's, so mmr2 is turned by π
        # (test_feasibility).
        facing = 1.0 if r.name == 'mmr2' else -1.0
        assert math.cos(p.base[2]) == pytest.approx(facing, abs=0.2)
    # The sim's world is the same placement, and the sim's loader accepts it.
    world = sim_world(sc, starts)
    assert [r['base'] for r in world['robots']] == [list(p.base) for p in starts]
    cfg = WorldConfig.from_dict(dict(world, physics_dt=0.001, control_period=sc.control_period))
    assert [r.name for r in cfg.robots] == list(sc.robot_names)
    # ...and the hw node gets the platform poses of that one placement.
    hw = node_specs(sc, backend='hw')[0].parameters
    assert [hw[f'mmr{i + 1}.initial_pose'] for i in range(3)] == [list(p.base) for p in starts]


def test_hw_backend_runs_on_timers_and_wall_time(tmp_path):
    sc = Scenario.load(scenario_path('ch4_exp'))
    specs = node_specs(sc, backend='hw', hw_config=tmp_path / 'hw.yaml')
    assert specs[0].executable == 'hw'
    assert specs[0].parameters['config_file'] == str((tmp_path / 'hw.yaml').resolve())
    assert specs[0].parameters['robots'] == ['mmr1', 'mmr2']
    assert specs[0].parameters['control_rate'] == pytest.approx(1.0 / sc.control_period)
    assert all(s.parameters.get('use_sim_time') is False for s in specs[1:])
    assert specs[1].parameters['trigger'] == specs[2].parameters['trigger'] == 'timer'
    sim = node_specs(sc)
    assert sim[1].parameters['trigger'] == sim[2].parameters['trigger'] == 'lockstep'
    assert node_specs(sc, realtime=True)[0].parameters['mode'] == 'realtime'
    with pytest.raises(ValueError, match="backend must be one of"):
        node_specs(sc, backend='gazebo')


def test_a_hw_run_solves_the_starts_once(tmp_path, monkeypatch):
    # The world and the hw node's initial poses come from one solve (it checks the whole
    # trajectory for every start it tries: seconds for three robots).
    import mmr_bringup.graph as graph

    calls = []
    solve = graph.feasible_start_placements
    monkeypatch.setattr(
        graph, 'feasible_start_placements', lambda *a, **k: calls.append(1) or solve(*a, **k)
    )
    sc = Scenario.load(scenario_path('ch4_exp'))
    specs, _ = write_run_files(
        sc, tmp_path, lambda w: node_specs(sc, backend='hw', hw_config=tmp_path / 'hw.yaml')
    )
    world = yaml.safe_load((tmp_path / 'params.yaml').read_text())['/hw']['ros__parameters']
    assert len(calls) == 1
    starts = graph.placements(sc)
    assert len(calls) == 1
    for p in starts:
        assert world[f'{p.name}.initial_pose'] == pytest.approx(list(p.base))
    # Another scenario (a new object, though equal) is solved again.
    graph.placements(Scenario.load(scenario_path('ch4_exp')))
    assert len(calls) == 2


def test_ros_args_are_what_ros2_run_takes(tmp_path):
    spec = NodeSpec(
        'mmr_control',
        'controller',
        'controller',
        '/mmr2',
        {'robot': 'mmr2', 'use_sim_time': True, 'gains': [1.0, 2.5]},
    )
    assert spec.fqn() == '/mmr2/controller'
    assert spec.ros_args(tmp_path / 'params.yaml') == [
        '--ros-args',
        '-r',
        '__node:=controller',
        '-r',
        '__ns:=/mmr2',
        '--params-file',
        str(tmp_path / 'params.yaml'),
    ]
    assert spec.ros_args()[-2:] == ['-p', 'gains:=[1.0, 2.5]']


def test_unknown_scenario_name_lists_the_shipped_ones():
    with pytest.raises(FileNotFoundError, match=r"no scenario 'ch9'.*ch4_sim"):
        scenario_path('ch9')


def test_launch_file_builds_the_graph_from_the_same_functions():
    # ros2 launch is not installable here, so the launch file is checked for what it calls: the
    # graph and its parameters come from mmr_bringup.graph, the bag from the recorder's command.
    tree = ast.parse(LAUNCH.read_text())
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    assert {'node_specs', 'write_run_files', 'ros2_bag_record_command', 'Scenario'} <= names
    funcs = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert 'generate_launch_description' in funcs


def test_no_node_reads_the_scenario():
    """The nodes run from their parameters alone: none loads a scenario or is given its file."""
    nodes = [p for p in SRC.glob('*/*/*.py') if p.stem.endswith('_node')]
    graph = {'sim_node', 'hw_node', 'coordinator_node', 'controller_node', 'recorder_node'}
    graph |= {'formation_leader_node', 'formation_follower_node'}
    assert graph <= {p.stem for p in nodes}
    nodes = [p for p in nodes if p.stem in graph]
    for p in nodes:
        text = p.read_text()
        for word in (
            'Scenario',
            'scenario_file',
            'mmr_control.scenario',
            'formation_config',
            'config_file',
        ):
            if word == 'config_file' and p.stem == 'hw_node':
                continue  # the hardware YAML (ports, ids), not a scenario
            assert word not in text, f'{p.relative_to(SRC)} mentions {word}'


def _formation_specs(tmp_path, **kw):
    sc = load_scenario(scenario_path('formation_corridor'), **kw)
    specs, params_file = write_run_files(
        sc, tmp_path, lambda w: node_specs(sc, bag=tmp_path / 'bag', world_file=w)
    )
    return sc, specs, params_file


def test_formation_graph_is_resolved_once(tmp_path):
    sc, specs, params_file = _formation_specs(tmp_path, duration=12.0)
    assert [s.label() for s in specs] == [
        'sim',
        'leader/leader',
        'mmr1/follower',
        'mmr2/follower',
        'state_publisher',
        'recorder',
    ]
    sim, leader, f1, f2 = (s.parameters for s in specs[:4])
    assert sim['robots'] == 2 and sim['mode'] == 'lockstep' and sim['params'] == 'mob_ets'
    assert leader['duration'] == 12.0 and leader['trajectory.end'] == [10.0, 2.0, 0.0]
    assert f1['robot'] == 'mmr1' and f1['trigger'] == 'lockstep'
    # corridor mmr1 (formation_corridor.yaml): 4 phases of [l_min, l_max, psi_min, psi_max].
    assert f1['ranges'][:8] == [1.2, 1.4, 3.8, 4.0, 1.0, 1.2, 3.09, 3.19]
    assert f1['switch_x'] == [4.4, 8.8, 9.4] and f2['switch_x'] == [3.6, 9.6]
    assert f2['platform.tau_max'] == 0.6 and f2['platform.theta_scale'] == 0.8
    data = yaml.safe_load(params_file.read_text())
    assert list(data) == ['/sim', '/leader/leader', '/mmr1/follower', '/mmr2/follower',
                          '/state_publisher', '/recorder']  # fmt: skip
    assert data['/mmr2/follower']['ros__parameters'] == f2
    # The sim's world: the followers at their starts, arms held, no object.
    world = yaml.safe_load((tmp_path / 'world.yaml').read_text())
    assert world == sc.world() and 'object' not in world
    # scenario.yaml reloads to the same scenario, the duration override baked in.
    assert load_scenario(tmp_path / 'scenario.yaml') == dataclasses.replace(sc, path=str(
        tmp_path / 'scenario.yaml'))  # fmt: skip


def test_every_formation_parameter_is_declared_and_valid(tmp_path):
    for name in ('formation_sinusoid', 'formation_corridor'):
        sc = load_scenario(scenario_path(name))
        for spec in node_specs(sc, world_file=tmp_path / 'w.yaml'):
            if spec.executable == 'sim':
                declared = load_spec(SIM_SPEC, 'sim')
            elif spec.executable in ('leader', 'follower'):
                declared = node_spec(spec.executable)
            elif spec.executable == 'state_publisher':
                declared = load_spec(STATE_PUBLISHER_SPEC, 'state_publisher')
            else:
                continue
            extra = sorted(set(spec.parameters) - set(declared) - {'use_sim_time'})
            assert not extra, f'{spec.label()}: parameters it does not declare: {extra}'
            for pname, value in spec.parameters.items():
                if pname in declared:
                    why = check_value(declared[pname], value, VALIDATORS)
                    assert why is None, f'{spec.label()}: {why}'
            given = set(spec.parameters)
            if spec.executable in ('leader', 'follower'):
                # Fully resolved: every declared parameter is written, defaults included.
                assert given >= set(declared), sorted(set(declared) - given)


def test_formation_graph_runs_in_the_sim_only(tmp_path):
    sc = load_scenario(scenario_path('formation_sinusoid'))
    with pytest.raises(ValueError, match='sim only'):
        node_specs(sc, backend='hw')
    with pytest.raises(ValueError, match='takes no law'):
        load_scenario(scenario_path('formation_sinusoid'), law='vdc')


def test_no_record_records_only_what_the_metrics_read(tmp_path):
    from mmr_bringup.formation_report import formation_metric_topics
    from mmr_bringup.report_data import _ROBOT_TOPIC, metric_topics

    sc = Scenario.load(scenario_path('ch4_sim_3robots'))
    every = node_specs(sc, bag=tmp_path / 'a')[-1].parameters
    assert 'topics' not in every  # every mmr topic
    only = node_specs(sc, bag=tmp_path / 'b', metrics_only=True)[-1].parameters
    assert only['topics'] == metric_topics(['mmr1', 'mmr2', 'mmr3'])
    assert {t for t in only['topics'] if _ROBOT_TOPIC.match(t)} == {
        f'/mmr{i}/{k}' for i in (1, 2, 3) for k in ('ee_wrench', 'effort_command',
                                                   'controller_state')}  # fmt: skip
    assert '/mmr1/joint_states' not in only['topics'] and '/clock' not in only['topics']
    fsc, fspecs, _ = _formation_specs(tmp_path / 'f', duration=12.0)
    assert 'topics' not in fspecs[-1].parameters
    fonly = node_specs(fsc, bag=tmp_path / 'g', metrics_only=True)[-1].parameters
    assert fonly['topics'] == formation_metric_topics(['mmr1', 'mmr2'])
    assert fonly['topics'][:2] == ['/leader/odom', '/sim/status']


@pytest.mark.parametrize(
    ('value', 'message'),
    [('-1', '-1 is outside 0..232'), ('233', '233 is outside 0..232'), ('x', "'x' is not")],
)
def test_domain_id_out_of_range_is_refused_before_anything_starts(capsys, value, message):
    """``--domain-id -1`` used to run in domain 0 (rcl's default for a negative id)."""
    from mmr_bringup.cli import main

    for argv in (
        ['run', 'ch4_sim', '--domain-id', value],
        ['param', 'dump', '/sim', '--domain-id', value],
    ):
        with pytest.raises(SystemExit) as info:
            main(argv)
        assert info.value.code == 2
        assert f'argument --domain-id: {message}' in capsys.readouterr().err


def test_a_refused_run_writes_nothing(tmp_path, capsys):
    """The run files are written only once everything is resolved (scenario.yaml used to be
    written, and an earlier run's overwritten, before the node list was refused)."""
    from mmr_bringup.cli import main
    from mmr_bringup.graph import scenario_path, write_run_files
    from mmr_control.scenario import Scenario

    sc = Scenario.load(scenario_path('ch4_sim'))

    def refuse(world_file):
        raise ValueError('mmr1: grasp out of reach')

    with pytest.raises(ValueError, match='out of reach'):
        write_run_files(sc, tmp_path / 'run', refuse)
    assert not (tmp_path / 'run').exists()
    # --out below a file: one clear line, exit 2, nothing started.
    (tmp_path / 'file').write_text('')
    assert main(['run', 'ch4_sim', '--out', str(tmp_path / 'file' / 'run')]) == 2
    err = capsys.readouterr().err
    assert f'mmr run: --out {tmp_path}/file/run: cannot write the run files:' in err


def test_live_adds_the_live_view_after_the_state_publisher(tmp_path):
    sc = Scenario.load(scenario_path('ch4_sim'))
    plain = node_specs(sc, bag=tmp_path / 'a')
    assert 'live_view' not in [s.executable for s in plain]
    specs = node_specs(sc, bag=tmp_path / 'b', live=9123)
    labels = [s.label() for s in specs]
    assert labels[labels.index('state_publisher') + 1] == 'live_view'
    live = specs[labels.index('live_view')]
    assert (live.package, live.namespace) == ('mmr_bringup', '/')
    assert live.parameters == {'port': 9123, 'use_sim_time': True}  # host stays 127.0.0.1
    fsc, _, _ = _formation_specs(tmp_path / 'f', duration=12.0)
    fspecs = node_specs(fsc, bag=tmp_path / 'g', live=0)
    assert [s.parameters for s in fspecs if s.executable == 'live_view'] == [
        {'port': 0, 'use_sim_time': True}
    ]
    with pytest.raises(ValueError, match='live view port 70000'):
        node_specs(sc, live=70000)


def test_the_scenario_divergence_bounds_are_the_coordinator_parameters(tmp_path):
    sc = Scenario.load(scenario_path('ch4_sim'))
    assert sc.divergence  # every shipped transport scenario states its bounds
    (coordinator,) = [
        s for s in node_specs(sc, world_file=tmp_path / 'w.yaml') if s.executable == 'coordinator'
    ]
    for key, value in sc.divergence.items():
        assert coordinator.parameters[f'divergence.{key}'] == value
    # A scenario without the section leaves the coordinator's defaults (nothing passed).
    d = sc.to_dict()
    d.pop('divergence')
    (coordinator,) = [
        s
        for s in node_specs(Scenario.from_dict(d), world_file=tmp_path / 'w.yaml')
        if s.executable == 'coordinator'
    ]
    assert not [k for k in coordinator.parameters if k.startswith('divergence.')]
    declared = node_spec('coordinator')
    assert declared['divergence.position'].default == 0.5
    assert declared['divergence.orientation'].default == 0.5


@pytest.mark.parametrize(
    ('argv', 'message'),
    [
        (['--twin'], '--twin stands in for the lab hardware: use it with --backend hw'),
        (['--twin-fault', 'supply@1:10000'], '--twin-fault is an option of --twin'),
        (['--radio-latency', '0.02'], '--radio-latency is an option of --twin'),
        (['--backend', 'hw', '--twin-physics-rate', '500'], '--twin-physics-rate is an option'),
        (
            ['--backend', 'hw', '--twin', '--twin-rt-priority', '100'],
            '--twin-rt-priority 100: 0 (none) or 1..99',
        ),
    ],
)
def test_twin_options_without_the_twin_are_refused_before_anything_starts(
    tmp_path, capsys, argv, message
):
    from mmr_bringup.cli import main

    out = tmp_path / 'run'
    assert main(['run', 'ch4_exp_lab', '--out', str(out), *argv]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.system
def test_a_twin_fault_the_twin_cannot_parse_fails_the_run_before_the_graph(
    tmp_path, capsys, ros_domain_id
):
    """The twin refuses a bad --twin-fault when it starts (exit 2): the run fails naming it and
    no node of the graph is started."""
    from mmr_bringup.cli import main

    out = tmp_path / 'run'
    code = main(
        ['run', 'ch4_exp_lab', '--backend', 'hw', '--twin', '--twin-fault', 'brownout@1:2']
        + ['--out', str(out), '--domain-id', str(ros_domain_id)]
    )
    err = capsys.readouterr().err
    assert code == 1, err
    assert 'the twin exited with code 2' in err and "--fault 'brownout@1:2'" in err, err
    assert sorted(p.name for p in (out / 'logs').iterdir()) == ['twin.log']


def test_the_control_loop_is_real_time_by_default_only_in_real_time_against_the_sim():
    from mmr_bringup.graph import RT_PRIORITY, loop_priority

    assert loop_priority(True, 'sim') == RT_PRIORITY
    assert loop_priority(False, 'sim') == 0  # lockstep: no clock to keep
    assert loop_priority(True, 'hw') == loop_priority(False, 'hw') == 0  # beside the twin
    assert loop_priority(False, 'hw', 7) == 7 and loop_priority(True, 'sim', 0) == 0
    for asked, why in ((100, '0 \\(none\\) or 1..99'), (-1, '1..99'), (True, '1..99')):
        with pytest.raises(ValueError, match=why):
            loop_priority(True, 'sim', asked)
    with pytest.raises(ValueError, match='is for a run in real time'):
        loop_priority(False, 'sim', 5)
