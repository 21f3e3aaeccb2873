# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The graph across hosts: each node in a network namespace of its own, over DDS on the test
bed's private network (``mmr_bringup.netbed``; docs/network.md), against the same run on one
host. Lockstep waits for every message, so the network must not change a single bit of the
result."""

import os
import re
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from graph_run import RunningGraph, draw_domain, graph_env, mmr_run, timeout_mark

from mmr_bringup.netbed import FIVE_HOST_PLACES, FIVE_HOSTS, NetBed, available

pytestmark = pytest.mark.system

WHY_NOT = available()
RUN = ['run', 'ch4_sim', '--duration', '2']
#: Five hosts: the operator (mmr run, recorder, state publisher), the backend, the
#: coordinator, one per robot controller.
HOSTS, PLACE = FIVE_HOSTS, FIVE_HOST_PLACES


def _netns_of(pid: int) -> int | None:
    try:
        return os.stat(f'/proc/{pid}/ns/net').st_ino
    except OSError:
        return None


def _node_hosts(pid: int, bed: NetBed) -> dict[str, str]:
    """Node name (``__node:=``, with its namespace) -> bed host, of the children of ``pid``."""
    by_ino = {os.stat(f'/run/netns/{bed.ns(h)}').st_ino: h for h in bed.hosts}
    out = {}
    for child in Path(f'/proc/{pid}/task/{pid}/children').read_text().split():
        try:
            argv = Path(f'/proc/{child}/cmdline').read_bytes().decode().split('\0')
        except OSError:
            continue
        node = next((a.split(':=')[1] for a in argv if a.startswith('__node:=')), None)
        ns = next((a.split(':=')[1] for a in argv if a.startswith('__ns:=')), '/')
        if node is not None:
            label = f'{ns.strip("/")}/{node}'.lstrip('/')
            out[label] = by_ino.get(_netns_of(int(child)), '?')
    return out


def _stamps(run, t) -> np.ndarray:
    """A run's times [s from its origin] as absolute stamps [ns]."""
    return np.round(np.asarray(t) * 1e9).astype(np.int64) + run.t0_ns


def _on(bed: NetBed, host: str, args: list[str], env: dict):
    """``mmr <args>`` run inside ``host``'s namespace, under graph_run's stall rule; returns
    the result and where each node ran (seen while the graph ran)."""

    class OnHost(RunningGraph):
        program = (*bed.prefix(host), sys.executable, '-m', 'mmr_bringup.cli')

    run = OnHost(args, env)
    seen: dict[str, str] = {}
    try:
        while (result := run.poll()) is None:
            seen.update(_node_hosts(run.proc.pid, bed))
            time.sleep(0.5)
    except BaseException:
        run.kill()
        raise
    return result, seen


@pytest.fixture(scope='module')
def one_host(tmp_path_factory):
    out = tmp_path_factory.mktemp('one') / 'run'
    run = mmr_run([*RUN, '--out', str(out)], graph_env(draw_domain()))
    assert run.returncode == 0, run.output[-3000:]
    return run


#: The clean bed (a kernel bridge), and one that delays, jitters and drops frames (the
#: user-space switch): 2 ms ± 1 ms one way, 2 % of the frames lost.
BEDS = {'clean': {}, 'impaired': {'delay_ms': 2.0, 'jitter_ms': 1.0, 'loss': 0.02}}


@pytest.mark.skipif(WHY_NOT is not None, reason=f'no network namespaces here: {WHY_NOT}')
@pytest.mark.parametrize('bed_kind', list(BEDS))
@timeout_mark(3)
def test_lockstep_across_five_hosts_gives_the_one_host_result_bit_for_bit(
    one_host, tmp_path, bed_kind
):
    """Lockstep waits for every message, and the control path survives loss (a lost command or
    contact reference is sent again when the sim re-publishes its state, mmr_ros.qos): so not
    a bit of the result changes, whatever the network does (before, with reliable commands, 1 %
    of the frames lost stopped the team within 2 s: a repair waits for Fast DDS's 3 s
    heartbeat)."""
    from mmr_bringup.report_data import read_run

    one = one_host
    layout = tmp_path / 'layout.yaml'
    with NetBed(HOSTS, **BEDS[bed_kind]) as bed:
        layout.write_text(yaml.safe_dump(bed.layout(PLACE, 'ops')))
        args = [*RUN, '--out', str(tmp_path / 'five'), '--hosts', str(layout)]
        five, hosts = _on(bed, 'ops', args, graph_env(draw_domain()))
        carried = {h: bed.port_bytes(h) for h in HOSTS}
        switch = bed.down()
    assert five.returncode == 0, five.output[-3000:]
    # Every node ran in its host's network namespace (seen from /proc while it ran).
    assert hosts == {**PLACE, 'state_publisher': 'ops', 'recorder': 'ops'}, hosts
    # ... and talked over the bed's network, not shared memory: the backend sent megabytes
    # (400 periods of state to every reader), every other host hundreds of kB (measured:
    # backend 4.7 MB, coordinator and controllers 1.4 MB each, the operator 0.65 MB).
    print(f'\n{bed_kind}: bytes each host sent into the switch: {carried}; {switch.strip()}')
    assert carried['backend'] > 2_000_000 and min(carried.values()) > 200_000, carried
    dropped = re.search(r'dropped (\d+)', switch)
    if bed_kind == 'impaired' and dropped is not None:  # (None: killed before it said)
        assert int(dropped.group(1)) > 0, switch  # frames were lost, and it did not matter
    assert five.metrics['missed_commands_sim'] == one.metrics['missed_commands_sim'] == 0
    a, b = read_run(one.out), read_run(five.out)
    # The recorder's own subscriptions are best effort: on the impaired bed it misses a few
    # samples, so the runs are compared at the stamps both bags hold.
    # (Absolute stamps: each run's time origin is the first pair its own bag holds.)
    _, ia, ib = np.intersect1d(_stamps(a, a.t), _stamps(b, b.t), return_indices=True)
    n = len(ia)
    period = yaml.safe_load((one.out / 'scenario.yaml').read_text())['control_period']
    assert n >= 0.9 * 2.0 / period, (len(a.t), len(b.t), n, period)
    print(f'{n} steps compared; RTF {one.metrics["real_time_factor"]:.3f} on one host, '
          f'{five.metrics["real_time_factor"]:.3f} on five')  # fmt: skip
    for field in ('p_act', 'R_act', 'p_des'):
        assert np.array_equal(getattr(a, field)[ia], getattr(b, field)[ib]), field
    ca, cb = a.contact_wrench[ia], b.contact_wrench[ib]
    both = np.isfinite(ca).all(axis=1) & np.isfinite(cb).all(axis=1)
    assert both.sum() >= 0.9 * n and np.array_equal(ca[both], cb[both])
    for robot in ('mmr1', 'mmr2'):
        ea, eb = a.robot[robot], b.robot[robot]
        _, ia, ib = np.intersect1d(
            _stamps(a, ea.effort_t), _stamps(b, eb.effort_t), return_indices=True
        )
        assert len(ia) >= 0.9 * n and np.array_equal(ea.effort[ia], eb.effort[ib]), robot


@pytest.mark.skipif(WHY_NOT is not None, reason=f'no network namespaces here: {WHY_NOT}')
def test_the_switch_delays_and_drops_as_asked():
    """The user-space switch (no netem in this kernel): 5 ms one way is a 10 ms round trip;
    20 % loss per frame loses about 36 % of the round trips (two frames each)."""
    with NetBed(['a', 'b'], delay_ms=5.0) as bed:
        rtt = bed.ping('a', 'b', count=40, timeout=1.0)
    assert rtt is not None and len(rtt) == 40
    med = float(np.median(rtt))
    print(f'\n5 ms one way: round trip median {med:.2f} ms, min {min(rtt):.2f}')
    assert 10.0 <= min(rtt) and med < 25.0  # plus the echo's and the switch's time
    with NetBed(['a', 'b'], loss=0.2, seed=7) as bed:
        back = bed.ping('a', 'b', count=200, timeout=0.2)
    share = len(back or []) / 200
    print(f'20 % loss per frame: {share:.0%} of the round trips came back')
    assert 0.5 < share < 0.78  # 0.8 ** 2 = 0.64


@pytest.mark.skipif(WHY_NOT is not None, reason=f'no network namespaces here: {WHY_NOT}')
def test_a_layout_naming_a_node_the_run_does_not_have_is_refused(tmp_path):
    layout = tmp_path / 'layout.yaml'
    layout.write_text(yaml.safe_dump({
        'hosts': {'ops': {'prefix': []}}, 'nodes': {'mmr3/controller': 'ops'}, 'default': 'ops',
    }))  # fmt: skip
    r = mmr_run([*RUN, '--out', str(tmp_path / 'r'), '--hosts', str(layout)])
    assert r.returncode == 2
    assert "nodes ['mmr3/controller'] are not in this run" in r.stderr, r.stderr
