# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""A controller checks its inputs where they arrive (docs/safety.md).

One ``controller`` process (VDC: it adapts θ̂, so one NaN input that reached the law would make
its estimates, and every later command, NaN) is fed by hand over DDS:

* lockstep: a NaN joint state, then one missing a joint, are refused — the last command is held
  for that period, ``rejected_inputs`` counts them, θ̂ stays finite and the next good period is
  controlled again; five refused periods in a row stop the controller (exit code 3, the reason
  on stderr) and no command is sent for the fifth;
* timer mode: one joint state stamped 100 s ahead is refused; before, it stayed the "newest"
  for the rest of the run and every later command was computed on it.
"""

import math
import time

import numpy as np
import pytest
import yaml
from controller_feeder import Feeder, params_file, start_controller

from mmr_ros.conversions import set_stamp_ns

pytestmark = pytest.mark.system


def _wait_ready(feeder, proc, timeout=60.0):
    t_end = time.monotonic() + timeout
    while not feeder.ready() and time.monotonic() < t_end:
        assert proc.poll() is None, proc.communicate()[1]
        time.sleep(0.1)
    assert feeder.ready(), 'the controller did not subscribe in time'


def _timer_controller(tmp_path, ros_env, ros_domain_id):
    """A computed-torque controller process with trigger timer, and its feeder."""
    sc, path = params_file(tmp_path, law='computed_torque')
    data = yaml.safe_load(path.read_text())
    data['/mmr1/controller']['ros__parameters']['trigger'] = 'timer'
    path.write_text(yaml.safe_dump(data))
    return sc, start_controller(path, ros_env), Feeder(ros_domain_id, sc)


def test_bad_inputs_are_held_over_counted_and_stop_the_controller_when_they_persist(
    tmp_path, ros_env, ros_domain_id
):
    sc, path = params_file(tmp_path, law='vdc')
    proc = start_controller(path, ros_env)
    feeder = Feeder(ros_domain_id, sc)
    try:
        _wait_ready(feeder, proc)
        c1 = feeder.command(1)
        c2 = feeder.command(2)
        assert np.isfinite(c1).all() and np.isfinite(c2).all()
        assert feeder.state(2).rejected_inputs == 0

        js, _, _ = feeder.inputs(3)
        js.position = [math.nan] + list(js.position[1:])
        np.testing.assert_array_equal(feeder.command(3, js=js), c2)  # held
        s3 = feeder.state(3)
        assert s3.rejected_inputs == 1
        assert np.isfinite(np.array(s3.theta_hat)).all() and len(s3.theta_hat) > 0

        js, _, _ = feeder.inputs(4)  # a good period (the arm moving): controlled again
        js.velocity = [0.1] * len(js.velocity)
        c4 = feeder.command(4, js=js)
        assert np.isfinite(c4).all() and np.abs(c4 - c2).max() > 1e-3
        assert np.isfinite(np.array(feeder.state(4).theta_hat)).all()

        js, _, _ = feeder.inputs(5)  # one joint missing: it used to read as 0 rad
        js.name, js.position, js.velocity = js.name[:-1], js.position[:-1], js.velocity[:-1]
        np.testing.assert_array_equal(feeder.command(5, js=js), c4)
        assert feeder.state(5).rejected_inputs == 2

        bad = []
        for k in range(6, 9):  # with step 5: four refused in a row, still held
            js, _, _ = feeder.inputs(k)
            js.velocity = [math.inf] * len(js.velocity)
            bad.append(feeder.command(k, js=js))
        for c in bad:
            np.testing.assert_array_equal(c, c4)
        assert feeder.state(8).rejected_inputs == 5

        js, _, _ = feeder.inputs(9)  # the fifth in a row: the controller stops
        js.velocity = [math.nan] * len(js.velocity)
        t_end = time.monotonic() + 30
        while proc.poll() is None and time.monotonic() < t_end:
            feeder.send(9, js)
            time.sleep(0.2)
        out, err = proc.communicate(timeout=20)
        assert proc.returncode == 3, err
        assert 'controller: fault: mmr1: inputs rejected for 5 control periods in a row' in err
        assert 'joint rates not finite' in err
        assert 9 not in feeder.commands
    finally:
        feeder.close()
        if proc.poll() is None:
            proc.terminate()
            proc.communicate(timeout=20)


def test_timer_mode_refuses_an_input_stamped_ahead_and_goes_on(tmp_path, ros_env, ros_domain_id):
    sc, proc, feeder = _timer_controller(tmp_path, ros_env, ros_domain_id)
    period_ns = int(round(sc.control_period * 1e9))
    try:
        _wait_ready(feeder, proc)

        def publish(offset_ns=0):
            """The inputs stamped now (wall clock: the controller's clock in timer mode)."""
            ns = time.time_ns() + offset_ns
            js, odom, ref = feeder.inputs(0, ns=ns)
            for m in (js, odom, ref):
                set_stamp_ns(m.header, ns)
            feeder.pub_ref.publish(ref)
            feeder.pub_js.publish(js)
            feeder.pub_odom.publish(odom)
            return ns

        t_end = time.monotonic() + 30
        while not feeder.commands and time.monotonic() < t_end:
            publish()
            time.sleep(0.05)
        assert feeder.commands, 'no command in timer mode'
        ahead = publish(offset_ns=100 * 1_000_000_000) // period_ns
        last = None
        for _ in range(20):  # 1 s of good inputs after it
            last = publish() // period_ns
            time.sleep(0.05)
        time.sleep(0.3)
        steps = sorted(feeder.commands)
        assert ahead not in feeder.commands  # never computed on the stamp 100 s ahead
        assert steps[-1] <= last + 1  # the commands follow the good inputs
        assert max(s.rejected_inputs for s in feeder.states.values()) >= 1
        assert proc.poll() is None
    finally:
        feeder.close()
        proc.terminate()
        proc.communicate(timeout=20)


def test_timer_mode_stops_commanding_when_an_input_falls_silent(tmp_path, ros_env, ros_domain_id):
    """The coordinator falls silent (its contact_reference stops; joint states go on): before,
    the controller drove on the last reference for as long as it ran. Now its commands stop
    once the reference is INPUT_TIMEOUT (0.1 s) old, and after INPUT_FAULT_TIMEOUT (1 s) it
    stops (exit 3) naming the silent input."""
    from mmr_control.controller_node import INPUT_FAULT_TIMEOUT, INPUT_TIMEOUT

    sc, proc, feeder = _timer_controller(tmp_path, ros_env, ros_domain_id)
    period_ns = int(round(sc.control_period * 1e9))
    try:
        _wait_ready(feeder, proc)

        def publish(with_reference: bool) -> int:
            ns = time.time_ns()
            js, odom, ref = feeder.inputs(0, ns=ns)
            for m in (js, odom, ref):
                set_stamp_ns(m.header, ns)
            if with_reference:
                feeder.pub_ref.publish(ref)
            feeder.pub_js.publish(js)
            feeder.pub_odom.publish(odom)
            return ns

        t_end = time.monotonic() + 30
        while len(feeder.commands) < 20 and time.monotonic() < t_end:
            last_ref_ns = publish(True)
            time.sleep(0.02)
        assert len(feeder.commands) >= 20, 'no commands in timer mode'
        silent_from = time.monotonic()
        t_end = silent_from + 20
        while proc.poll() is None and time.monotonic() < t_end:
            publish(False)  # joint states and odometry go on, the reference does not
            time.sleep(0.02)
        stopped_after = time.monotonic() - silent_from
        out, err = proc.communicate(timeout=20)
        assert proc.returncode == 3, err
        assert 'controller: fault: mmr1: contact_reference silent for' in err
        assert stopped_after >= INPUT_FAULT_TIMEOUT  # not before its bound
        # No command was computed on joint states much newer than the last reference (the
        # commands carry their joint state's period): the margin is the feeder's own latency.
        newest = max(feeder.commands) * period_ns
        assert newest <= last_ref_ns + int((INPUT_TIMEOUT + 0.4) * 1e9), (
            newest - last_ref_ns
        ) * 1e-9
    finally:
        feeder.close()
        if proc.poll() is None:
            proc.terminate()
            proc.communicate(timeout=20)
