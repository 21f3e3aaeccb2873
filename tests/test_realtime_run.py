# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""``mmr run --realtime``: the control loop's nodes (sim, coordinator, controllers) run in the
round-robin real-time class (``--rt-priority``, default mmr_bringup.cli.RT_PRIORITY), the
observers (recorder, state publisher) at normal priority, and the sim applies the team's
commands: the object is carried.

Measured before (docs/sim.md "Real time"): ``ch4_exp_lab --realtime`` at normal priority failed 4
of 7 recorded runs on this 2-core machine, its commands missing 8-11 of the first 42 periods
(or its periods beginning over 15 ms late); in the real-time class 6 of 6 ran through, every
command after the first 0.06 s of the trajectory in time. The test runs in the suite's real-time
group (conftest.py SHARED_RUNS), never beside the lab twin's SCHED_RR.
"""

import os

import pytest
from graph_run import mmr_run

from mmr_bringup.cli import RT_PRIORITY

pytestmark = pytest.mark.system


def _may_take_real_time() -> bool:
    import resource

    soft = resource.getrlimit(resource.RLIMIT_RTPRIO)[0]
    return os.geteuid() == 0 or soft == resource.RLIM_INFINITY or soft >= RT_PRIORITY


def test_a_real_time_run_puts_its_loop_in_the_real_time_class_and_carries(tmp_path, ros_env):
    if not _may_take_real_time():
        pytest.skip('this user may not take SCHED_RR (needs root, CAP_SYS_NICE or RLIMIT_RTPRIO)')
    out = tmp_path / 'run'
    run = mmr_run(
        ['run', 'ch4_exp_lab', '--realtime', '--duration', '5', '--no-record', '--out', str(out)],
        ros_env,
    )
    assert run.returncode == 0, run.output[-4000:]
    m = run.metrics
    assert m['complete'] is True and m['rt_priority'] == RT_PRIORITY, m
    # The commands were applied: the object tracked (ch4_exp_lab carries it at 0.37 mm in real
    # time, 0.33 mm in lockstep; a sim that dropped the commands lost it: 803 mm, issue 17).
    assert m['position_rms_m'] < 2e-3, m
    assert m['real_time_factor'] > 0.9, m
    logs = {p.stem: p.read_text(errors='replace') for p in (out / 'logs').glob('*.log')}
    line = f'SCHED_RR priority {RT_PRIORITY}'
    for node in ('sim', 'coordinator', 'mmr1_controller', 'mmr2_controller'):
        assert line in logs[node], (node, logs[node][-2000:])
    for node in ('recorder', 'state_publisher'):
        assert 'SCHED_RR' not in logs[node], (node, logs[node][-2000:])


def test_the_priority_is_checked_and_is_only_for_runs_in_real_time(tmp_path, ros_env):
    lockstep = mmr_run(
        ['run', 'ch4_exp_lab', '--rt-priority', '5', '--out', str(tmp_path / 'a')], ros_env
    )
    assert lockstep.returncode == 2
    assert '--rt-priority is for a run in real time' in lockstep.stderr, lockstep.output
    bad = mmr_run(
        ['run', 'ch4_exp_lab', '--realtime', '--rt-priority', '100', '--out', str(tmp_path / 'b')]
    )
    assert bad.returncode == 2
    assert '--rt-priority 100: 0 (none) or 1..99' in bad.stderr, bad.output
