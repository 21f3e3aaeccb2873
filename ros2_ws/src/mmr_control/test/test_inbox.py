# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The lockstep pairing of a node's inputs by control period."""

import pytest

from mmr_control.inbox import PeriodInbox

T = 2_000_000  # 2 ms [ns]


def test_a_period_is_offered_once_when_every_input_is_in():
    box = PeriodInbox(('js', 'odom', 'ref'), T)
    assert box.put('js', 3 * T, 'js3') is None
    assert box.put('odom', 3 * T, 'od3') is None
    got = box.put('ref', 3 * T, 'ref3')
    assert got == {'js': 'js3', 'odom': 'od3', 'ref': 'ref3'}
    assert box.period(3 * T) == 3
    box.done(3 * T)
    # The sim re-publishes the state of a period while it waits: answered periods are ignored.
    assert box.put('js', 3 * T, 'again') is None
    assert box.put('odom', 3 * T, 'again') is None
    assert box.put('ref', 3 * T, 'again') is None


def test_inputs_of_different_periods_do_not_pair():
    box = PeriodInbox(('a', 'b'), T)
    assert box.put('a', 4 * T, 'a4') is None
    assert box.put('b', 5 * T, 'b5') is None
    assert box.put('a', 5 * T, 'a5') == {'a': 'a5', 'b': 'b5'}
    box.done(5 * T)
    # Older leftovers are gone with the answered period.
    assert box.put('b', 4 * T, 'b4') is None
    assert box.latest() is None


def test_an_unanswered_period_is_offered_again():
    # The coordinator refuses a complete period while it waits for the robots (no done()):
    # the next re-published input of that period offers it again.
    box = PeriodInbox(('state', ('wrench', 'mmr1')), T)
    box.put('state', 0, 's0')
    assert box.put(('wrench', 'mmr1'), 0, 'w0') is not None
    assert box.put('state', 0, 's0 again') == {'state': 's0 again', ('wrench', 'mmr1'): 'w0'}


def test_timer_mode_keeps_only_the_newest():
    box = PeriodInbox(('a', 'b'), T)
    for k in range(5):
        box.put('a', k * T, f'a{k}')
    box.put('b', 2 * T, 'b2')
    box.keep_latest()
    assert box.latest() == {'a': 'a4', 'b': 'b2'}


def test_period_must_be_positive():
    with pytest.raises(ValueError, match='period_ns must be positive'):
        PeriodInbox(('a',), 0)


def test_take_runs_the_step_once_per_period_and_retries_a_refusal():
    box = PeriodInbox(('a', 'b'), T)
    calls = []
    answers = iter([False, True])

    def act(k, ns, got):
        calls.append((k, ns, dict(got)))
        return next(answers)

    box.take('a', 2 * T, 'a2', True, act)
    assert calls == []
    box.take('b', 2 * T, 'b2', True, act)  # complete: refused (False), so offered again
    box.take('b', 2 * T, 'b2 again', True, act)  # answered this time
    box.take('a', 2 * T, 'a2 again', True, act)  # re-published: ignored
    assert [c[0] for c in calls] == [2, 2]
    assert calls[1][2] == {'a': 'a2', 'b': 'b2 again'}


def test_timer_trigger_acts_on_the_newest_inputs():
    box = PeriodInbox(('a', 'b'), T)
    calls = []

    def act(k, ns, got):
        calls.append((k, got))
        return True

    box.take('a', 1 * T, {'ns': 1 * T}, False, act)
    box.tick('a', lambda m: m['ns'], act)
    assert calls == []  # 'b' has never arrived
    box.take('b', 1 * T, {'ns': 1 * T}, False, act)
    box.take('a', 3 * T, {'ns': 3 * T}, False, act)
    box.tick('a', lambda m: m['ns'], act)
    assert calls == [(3, {'a': {'ns': 3 * T}, 'b': {'ns': 1 * T}})]


def test_timer_mode_keeps_the_last_arrival_not_the_highest_stamp():
    """One input stamped far in the future is used for one tick, not for the rest of the run."""
    box = PeriodInbox(('a',), T)
    calls = []

    def act(k, ns, got):
        calls.append(k)
        return True

    box.take('a', 1 * T, {'ns': 1 * T}, False, act)
    box.take('a', 10_000 * T, {'ns': 10_000 * T}, False, act)  # a stamp 50 s ahead
    box.tick('a', lambda m: m['ns'], act)
    box.take('a', 2 * T, {'ns': 2 * T}, False, act)
    box.tick('a', lambda m: m['ns'], act)
    box.take('a', 3 * T, {'ns': 3 * T}, False, act)
    box.tick('a', lambda m: m['ns'], act)
    assert calls == [10_000, 2, 3]


def test_only_the_period_answered_last_counts_as_answered_again():
    box = PeriodInbox(['a', 'b'], 10)
    assert not box.answered_last(0)  # nothing answered yet
    box.put('a', 20, 'x')
    box.put('b', 20, 'y')
    box.done(20)
    assert box.answered_last(20) and box.answered_last(21)  # the same period k = 2
    assert not box.answered_last(10) and not box.answered_last(30)  # older, or not yet
