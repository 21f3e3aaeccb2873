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
