# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""An object that turns: ch5_sim1 (x-y translation with a 3π/2 rotation) through the real
graph with ``vdc``. Each platform starts backing along the direction its own hand starts to
move in (``mmr_control.placement.start_headings``). With every platform backing along the
object's travel instead, one started 133° off its hand's and the run diverged: the divergence
guard stopped it at t = 5.7 s (docs/safety.md). The whole 22 s ran at 0.64 mm RMS with this
rule at 200 Hz on the 2 m track (docs/control.md); the suite runs the first 8 s, past where it
used to diverge.
"""

import json

import pytest
from graph_run import mmr_run, timeout_mark

pytestmark = [pytest.mark.system, timeout_mark(runs=1)]

#: Sim time of the run [s]: past the 5.7 s at which the object diverged before.
DURATION = 8.0


def test_vdc_carries_an_object_that_turns(tmp_path, ros_env):
    out = tmp_path / 'run'
    args = ['run', 'ch5_sim1', '--duration', f'{DURATION:g}', '--no-record', '--out', str(out)]
    proc = mmr_run(args, ros_env)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    m = json.loads((out / 'metrics.json').read_text())
    print(
        f'\nch5_sim1 vdc {DURATION:g} s: '
        + json.dumps(
            {
                k: m.get(k)
                for k in (
                    'position_rms_m',
                    'position_max_m',
                    'orientation_rms_rad',
                    'wheel_load_min_n',
                )
            }
        )
    )
    assert m['complete'] is True and m['failure'] is None
    assert m['duration_s'] > DURATION - 0.1
    assert m['position_rms_m'] < 0.01  # the thesis-scenario issue's bound; measured 0.5 mm
    assert m['orientation_rms_rad'] < 0.01
    assert m['wheel_unloaded'] == []  # every driven wheel on the ground
