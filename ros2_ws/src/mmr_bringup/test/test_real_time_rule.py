# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""When ``mmr run`` fails a real-time run for not keeping real time (``cli._behind_real_time``),
from the sim's /sim/status at the start of the trajectory and now."""

from mmr_bringup.cli import LATE_MIN_STEPS, LATE_SHARE, MISS_MIN_STEPS, MISS_SHARE
from mmr_bringup.cli import _behind_real_time as behind
from mmr_msgs.msg import SimStatus


def status(step: int, missed=(0, 0), late: int = 0, mode: str = 'realtime') -> SimStatus:
    return SimStatus(
        mode=mode,
        step=step,
        control_period=0.005,
        robot_names=['mmr1', 'mmr2'],
        missed_commands=list(missed),
        late_periods=late,
        real_time_factor=0.8,
    )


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
