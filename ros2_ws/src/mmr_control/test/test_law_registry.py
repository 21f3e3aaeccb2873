# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""The law registry's internal-force switch (``internal_force: {enabled: false}``, Fig. 5.13a):
with it off, no law's object level asks for an internal force; with it on, each law with an
internal-force loop does."""

import numpy as np
import pinocchio as pin
import pytest

from mmr_bringup.scenarios import shipped_scenarios
from mmr_control.grasp import Grasp
from mmr_control.laws import REGISTRY, make_object_policy
from mmr_control.object_control import internal_force_reference, nominal_object_params
from mmr_control.scenario import Scenario, ScenarioError


def _internal_part(law: str, enabled: bool) -> np.ndarray:
    """The internal force (4.8) of the required contact wrenches after 1 s at rest on the
    desired start pose, nothing measured (λ_I = 0), λ_Id = [5, 0, 0] (ch5_sim2)."""
    sc = Scenario.load(shipped_scenarios()['ch5_sim2'], law=law)
    placements = [
        pin.SE3(pin.rpy.rpyToMatrix(*r.grasp[3:]), np.array(r.grasp[:3])) for r in sc.robots
    ]
    grasp = Grasp([(p.rotation, p.translation) for p in placements])
    F_int_d = internal_force_reference(grasp, sc.internal_force['lambda_d'])
    assert np.abs(F_int_d).max() > 1.0
    pol = make_object_policy(
        law,
        placements,
        nominal_object_params(sc.params),
        sc.gains,
        F_int_d,
        internal_force_control=enabled,
    )
    x0 = sc.trajectory().sample(0.0)
    for _ in range(int(1.0 / sc.control_period)):
        refs = pol.step(x0, x0.position, x0.rotation, np.zeros(6), np.zeros((2, 6)), 0.002)
    return grasp.internal_force(refs.wrench_required.reshape(-1))


@pytest.mark.parametrize('law', sorted(REGISTRY))
def test_internal_force_control_off_asks_for_no_internal_force(law):
    np.testing.assert_allclose(_internal_part(law, enabled=False), 0.0, atol=1e-9)


@pytest.mark.parametrize('law', sorted(n for n, e in REGISTRY.items() if e.force_gain))
def test_internal_force_control_on_asks_for_the_reference(law):
    # Every law with a loop pushes along the reference's direction (its gain sets the share).
    on = _internal_part(law, enabled=True)
    sc = Scenario.load(shipped_scenarios()['ch5_sim2'], law=law)
    grasp = Grasp([(pin.rpy.rpyToMatrix(*r.grasp[3:]), np.array(r.grasp[:3])) for r in sc.robots])
    F_int_d = internal_force_reference(grasp, sc.internal_force['lambda_d'])
    assert float(on @ F_int_d) > 0.5 * float(F_int_d @ F_int_d), (on, F_int_d)


def test_enabled_must_be_a_boolean(tmp_path):
    import yaml

    d = yaml.safe_load(shipped_scenarios()['ch5_sim2'].read_text())
    d['internal_force']['enabled'] = 'no'
    p = tmp_path / 's.yaml'
    p.write_text(yaml.safe_dump(d))
    with pytest.raises(ScenarioError, match='internal_force.enabled: expected true or false'):
        Scenario.load(p)
    d['internal_force'] = {'lambda_d': [5.0, 0.0, 0.0], 'K_f': 0.001}
    p.write_text(yaml.safe_dump(d))
    with pytest.raises(ScenarioError, match=r"unknown key\(s\) \['K_f'\]"):
        Scenario.load(p)
