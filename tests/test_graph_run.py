# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The tests' graph runner (graph_run.py): a run is stopped when its progress stalls, not while
it progresses, however long it takes. A stand-in for ``mmr`` prints progress lines as
``mmr run`` does (mmr_bringup.cli: ``  [ running] t = ... / ... s``)."""

import sys

import pytest
from graph_run import PROGRESS, RunningGraph, graph_env

FAKE = """
import sys, time
mode, n = sys.argv[1], int(sys.argv[2])
print('mmr run: fake', flush=True)
for k in range(n):
    t = k * 0.5 if mode == 'advancing' else 1.0
    print(f'  [ running] t = {t:6.2f} / 22 s ( 10.0 %) | RTF 0.50x | wall {k:6.1f} s', flush=True)
    time.sleep(0.5)
print('done', flush=True)
"""


class _Fake(RunningGraph):
    program = (sys.executable, '-c', FAKE)


def test_progress_pattern_reads_mmr_run_lines():
    m = PROGRESS.match('  [ running] t =  12.34 / 22 s ( 56.1 %) | RTF 0.50x | wall   40.2 s')
    assert m is not None and m.groups() == ('running', '12.34')
    m = PROGRESS.match('  [ waiting] t =   0.00 / 4 s (  0.0 %) | wall    1.0 s')
    assert m is not None and m.groups() == ('waiting', '0.00')
    assert PROGRESS.match('mmr run: ch4_sim (...) with law vdc') is None


@pytest.mark.system
def test_a_run_that_progresses_outlives_the_stall_limit():
    # 12 lines 0.5 s apart, each a new scenario time: 6 s in all, 3 times the 2 s stall limit.
    result = _Fake(['advancing', '12'], graph_env(), stall_s=2.0, ceiling_s=60.0).wait()
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[-1] == 'done'
    assert 'graph_run:' not in result.stderr


@pytest.mark.system
def test_a_stalled_run_is_stopped_with_the_reason():
    # The same scenario time printed again and again: no progress after the first line.
    result = _Fake(['stalled', '1000'], graph_env(), stall_s=2.0, ceiling_s=60.0).wait()
    assert result.returncode != 0
    assert 'done' not in result.stdout
    assert 'graph_run: stopped' in result.stderr and 'no progress for' in result.stderr


@pytest.mark.system
def test_the_ceiling_stops_a_run_that_progresses_forever():
    result = _Fake(['advancing', '1000'], graph_env(), stall_s=60.0, ceiling_s=2.0).wait()
    assert result.returncode != 0
    assert 'ceiling' in result.stderr


def test_xdist_workers_draw_from_disjoint_shares_of_the_domain_pool(monkeypatch):
    import graph_run

    monkeypatch.setenv('MMR_TEST_DOMAINS', '200-209,230')
    monkeypatch.delenv('PYTEST_XDIST_WORKER', raising=False)
    assert graph_run._domains() == [*range(200, 210), 230]
    shares = []
    for k in range(2):
        monkeypatch.setenv('PYTEST_XDIST_WORKER', f'gw{k}')
        monkeypatch.setenv('PYTEST_XDIST_WORKER_COUNT', '2')
        shares.append(graph_run._domains())
        assert {graph_run.draw_domain() for _ in range(50)} <= set(shares[k])
    assert shares == [[200, 202, 204, 206, 208, 230], [201, 203, 205, 207, 209]]
    monkeypatch.setenv('MMR_TEST_DOMAINS', '200')
    monkeypatch.setenv('PYTEST_XDIST_WORKER', 'gw1')
    with pytest.raises(ValueError, match='fewer ids than the 2 workers'):
        graph_run._domains()
