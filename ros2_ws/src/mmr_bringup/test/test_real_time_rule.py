# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""When ``mmr run`` fails a real-time run for not keeping real time (``cli._behind_real_time``),
from the sim's /sim/status at the start of the trajectory and now."""

from mmr_bringup.cli import (
    LATE_MIN_STEPS,
    LATE_SHARE,
    MISS_MIN_STEPS,
    MISS_SHARE,
    START_GRACE_S,
    _RunStart,
)
from mmr_bringup.cli import _behind_real_time as behind
from mmr_msgs.msg import SimStatus


def status(
    step: int, missed=(0, 0), late: int = 0, mode: str = 'realtime', period: float = 0.005
) -> SimStatus:
    m = SimStatus(
        mode=mode,
        step=step,
        control_period=period,
        robot_names=['mmr1', 'mmr2'],
        missed_commands=list(missed),
        late_periods=late,
        real_time_factor=0.8,
    )
    ns = round(step * period * 1e9)  # stamped with the sim time of its step
    m.header.stamp.sec, m.header.stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
    return m


def test_a_robot_whose_commands_miss_too_many_periods_fails_the_run():
    # The misses of the start-up (before the first status) do not count: only the change.
    first = status(1000, missed=(900, 900))
    n = MISS_MIN_STEPS
    limit = int(MISS_SHARE * n)
    assert behind(first, status(1000 + n, missed=(900 + limit, 900))) is None
    why = behind(first, status(1000 + n, missed=(900, 901 + limit)))
    assert why is not None and why.startswith('real time not held: mmr2 had no fresh command')
    assert f'{limit + 1} of {n} control periods' in why
    # Not judged on fewer periods than MISS_MIN_STEPS, whatever they missed.
    assert behind(first, status(1000 + n - 1, missed=(900 + n - 1, 900 + n - 1))) is None


def test_late_periods_fail_the_run_once_enough_periods_ran():
    first = status(0)
    n = LATE_MIN_STEPS
    assert behind(first, status(n, late=int(LATE_SHARE * n))) is None
    why = behind(first, status(n, late=int(LATE_SHARE * n) + 1))
    assert why is not None and why.startswith('the sim cannot keep real time')
    assert behind(first, status(n - 1, late=n - 1)) is None


def test_lockstep_and_a_run_not_started_are_never_behind():
    assert behind(None, status(500, missed=(500, 500))) is None
    lock = status(500, missed=(500, 500), late=500, mode='lockstep')
    assert behind(status(0, mode='lockstep'), lock) is None


def test_the_rules_count_from_a_grace_after_the_first_status_sent_after_the_start():
    start = _RunStart()
    held = status(100, missed=(100, 100))  # the held start: every period a miss
    assert start.update(False, held) is None
    # The trajectory starts with that status in hand: it is older than the start, not the base.
    assert start.update(True, held) is None
    assert start.update(True, held) is None  # no new status yet
    after = status(120, missed=(112, 113))  # the periods up to the start were still misses
    assert start.update(True, after) is None  # the first after the start: the grace begins
    grace = round(START_GRACE_S / 0.005)
    early = status(120 + grace - 20, missed=(118, 119))  # the first references on their way
    assert start.update(True, early) is None
    base = status(120 + grace, missed=(118, 119))
    assert start.update(True, base) is base
    assert start.update(True, status(400, missed=(118, 119))) is base  # kept from then on
    # Counted from `base`, 40 periods all in time do not fail the run; counted from `held`
    # (as before d2fb428) its pre-start misses did, and from `after` the first references' 6.
    n = MISS_MIN_STEPS
    assert behind(base, status(120 + grace + n, missed=(118, 119))) is None
    assert behind(held, status(100 + n, missed=(112, 113))) is not None
    assert behind(after, status(120 + n, missed=(118, 119))) is not None
    # No status at all when it started: the first one that comes starts the grace.
    start = _RunStart()
    assert start.update(True, None) is None
    assert start.update(True, status(5)) is None
    late = status(5 + grace)
    assert start.update(True, late) is late


def test_metrics_count_the_misses_since_the_start_not_the_held_start_before_it():
    """metrics.json's since_start: from the first status after the trajectory started; the
    sim's own counters include the held start (every period a miss until the references)."""
    from mmr_bringup.cli import since_start

    held = status(step=160, missed=(160, 160), late=0)  # 2.4 s held at 15 ms, all missed
    end = status(step=493, missed=(164, 161), late=2)
    assert since_start(held, end) == {
        'periods': 333,
        'late_periods': 2,
        'missed_commands': {'mmr1': 4, 'mmr2': 1},
    }
    assert since_start(None, end) is None  # never started (or no sim: the hw backend)
    # With the first status after the start, the misses of the grace are kept apart.
    grace = status(step=150, missed=(150, 150))
    got = since_start(held, end, grace)
    assert got['grace_s'] == START_GRACE_S
    assert got['grace_missed_commands'] == {'mmr1': 10, 'mmr2': 10}
    assert got['missed_commands'] == {'mmr1': 4, 'mmr2': 1}
    assert since_start(held, status(step=200, missed=(1, 2, 3))) is None  # not the same team
