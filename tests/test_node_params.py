# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""A node runs from its params.yaml alone; its parameters show what it runs with, and the gains
that are safe to change can be set while it runs (validated), the others refuse.

One ``controller`` process is started from the ``/mmr1/controller`` section of the params.yaml
``mmr_bringup.graph`` writes for ch4_sim with computed torque (no adapted state: the same inputs
give the same torques, so a changed command can only come from the changed gain). The test feeds
it lockstep inputs at the robot's start placement with a 1 cm pose error and reads its commands.
"""

import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from controller_feeder import Feeder, params_file, start_controller
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import GetParameters, ListParameters

pytestmark = pytest.mark.system


def _mmr_param(env, *args):
    return subprocess.run(
        [sys.executable, '-m', 'mmr_bringup.cli', 'param', *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_controller_runs_from_params_yaml_and_tunes_gains_while_running(
    tmp_path, ros_env, ros_domain_id
):
    sc, path = params_file(tmp_path)
    given = yaml.safe_load(path.read_text())['/mmr1/controller']['ros__parameters']
    proc = start_controller(path, ros_env)
    feeder = Feeder(ros_domain_id, sc)
    try:
        t_end = time.monotonic() + 60
        while not feeder.ready() and time.monotonic() < t_end:
            assert proc.poll() is None, proc.communicate()[1]
            time.sleep(0.1)
        # What `ros2 param dump /mmr1/controller` shows: the law, its gains, the period.
        names = feeder.call(ListParameters, 'list_parameters', ListParameters.Request())
        names = list(names.result.names)
        for n in ('law', 'control_period', 'gains.K_p', 'gains.K_d', 'params', 'trigger'):
            assert n in names
        got = feeder.call(GetParameters, 'get_parameters', GetParameters.Request(names=names))
        values = {}
        for n, v in zip(names, got.values, strict=True):
            values[n] = {
                ParameterType.PARAMETER_STRING: v.string_value,
                ParameterType.PARAMETER_DOUBLE: v.double_value,
                ParameterType.PARAMETER_BOOL: v.bool_value,
            }.get(v.type)
        assert values['law'] == 'computed_torque'
        assert values['control_period'] == given['control_period'] == sc.control_period
        assert values['gains.K_p'] == given['gains.K_p'] == sc.gains['K_p']

        tau = {sc.gains['K_p']: feeder.command(1)}
        # No adapted state: the same inputs give the same torques.
        np.testing.assert_allclose(feeder.command(2), tau[sc.gains['K_p']], atol=1e-12)
        k = 3
        for K_p in (2 * sc.gains['K_p'], 3 * sc.gains['K_p']):
            r = feeder.set('gains.K_p', K_p)
            assert r.successful, r.reason
            tau[K_p] = feeder.command(k)
            k += 1
        a, b, c = (tau[x] for x in sorted(tau))
        assert np.linalg.norm(b - a) > 1e-3  # the gain changed the command stream...
        # ...exactly as the law says: tau is affine in K_p at a fixed state (eta_dot ~ K_p e).
        np.testing.assert_allclose(c - b, b - a, rtol=1e-6, atol=1e-9)

        # Refused, with the reason naming the parameter, and the command unchanged after it.
        r = feeder.set('gains.K_p', float('nan'))
        assert not r.successful and 'gains.K_p' in r.reason
        r = feeder.set('law', 'vdc')
        assert not r.successful and 'read-only' in r.reason.lower()
        r = feeder.set('control_period', 0.01)
        assert not r.successful
        np.testing.assert_allclose(feeder.command(k), c, atol=1e-12)
        # `mmr param` (ros2 param without ros2cli) sees the same node: dump, set, refusal.
        dump = _mmr_param(ros_env, 'dump', '/mmr1/controller')
        assert dump.returncode == 0, dump.stderr
        values = yaml.safe_load(dump.stdout)['/mmr1/controller']['ros__parameters']
        assert values['law'] == 'computed_torque' and values['gains.K_p'] == max(tau)
        r = _mmr_param(ros_env, 'set', '/mmr1/controller', 'gains.K_d', '12.5')
        assert r.returncode == 0, r.stderr
        assert _mmr_param(ros_env, 'set', '/mmr1/controller', 'law', 'vdc').returncode == 1
        assert proc.poll() is None
    finally:
        feeder.close()
        proc.terminate()
        proc.communicate(timeout=20)


@pytest.mark.parametrize(
    'key, value, message',
    [
        ('control_period', -0.002, 'parameter control_period: -0.002 must be greater than 0'),
        ('law', 'pid', "parameter law: 'pid' is not a control law"),
        ('gains.K_p', 'x', 'gains.K_p'),
        ('trigger', 'sometimes', 'parameter trigger'),
    ],
)
def test_a_bad_parameter_stops_the_node_with_one_line(tmp_path, ros_env, key, value, message):
    sc, path = params_file(tmp_path)
    data = yaml.safe_load(path.read_text())
    data['/mmr1/controller']['ros__parameters'][key] = value
    path.write_text(yaml.safe_dump(data))
    proc = start_controller(path, ros_env)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail('the controller did not refuse its bad parameter')
    assert proc.returncode == 1
    assert message in err
    assert 'Traceback' not in err
