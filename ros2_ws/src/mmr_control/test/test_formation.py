# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Ch. 3 formation cores: bump function (3.20), potential (3.22)-(3.23), l-psi kinematics
(3.16)-(3.19), kinematic control (3.25)-(3.26) in a pure kinematic simulation, the virtual
leader, the metrics geometry and the scenario files."""

import math
from pathlib import Path

import numpy as np
import pytest

from mmr_control.formation import (
    FormationGains,
    FormationRanges,
    LeaderTrajectory,
    RangeSchedule,
    VirtualLeader,
    bump,
    bump_derivative,
    footprint,
    formation_matrices,
    formation_state,
    integrate_unicycle,
    kinematic_control,
    polygon_distance,
    polygon_segment_distance,
    potential,
    potential_gradient,
    wrap_angle,
)
from mmr_control.formation_config import FormationConfigError, FormationScenario

#: The formation scenarios (kind: formation) ship with the others in mmr_bringup.
CONFIG = Path(__file__).resolve().parents[2] / 'mmr_bringup' / 'scenarios'


# --------------------------------------------------------------------------- (3.20)
@pytest.mark.parametrize('p', [1, 2, 3, 4])
def test_bump_is_0_below_1_above_strictly_increasing_between(p):
    a, b = 0.8, 1.1
    assert bump(np.array([-5.0, 0.0, a]), a, b, p).tolist() == [0.0, 0.0, 0.0]
    assert bump(np.array([b, 1.5, 9.0]), a, b, p).tolist() == [1.0, 1.0, 1.0]
    x = np.linspace(a, b, 2001)[1:-1]
    h = bump(x, a, b, p)
    assert np.all((h > 0.0) & (h < 1.0))
    assert np.all(np.diff(h) > 0.0)
    assert np.all(bump_derivative(x, a, b, p) > 0.0)


@pytest.mark.parametrize('p', [1, 2, 3])
def test_bump_closed_form_equals_the_integrals_of_3_20(p):
    # Independent truth: trapezoidal quadrature of g(s - a) g(b - s), g(z) = max(z, 0)^p.
    a, b = 4.0, 4.2
    s = np.linspace(a, b, 200001)
    f = np.maximum(s - a, 0.0) ** p * np.maximum(b - s, 0.0) ** p
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(s))])
    for x in (4.03, 4.1, 4.17):
        k = np.searchsorted(s, x)
        np.testing.assert_allclose(bump(s[k], a, b, p), cum[k] / cum[-1], atol=1e-8)


@pytest.mark.parametrize('p', [1, 2, 3, 4])
def test_bump_is_p_times_differentiable(p):
    a, b = 1.0, 1.4
    x = np.linspace(a + 0.01, b - 0.01, 41)
    eps = 1e-5
    # Each analytic derivative of order 1..p equals the central difference of the one below.
    prev = lambda z: bump(z, a, b, p)  # noqa: E731
    for order in range(1, p + 1):
        fd = (prev(x + eps) - prev(x - eps)) / (2 * eps)
        an = bump_derivative(x, a, b, p, order)
        np.testing.assert_allclose(an, fd, rtol=1e-5, atol=1e-5 * np.abs(an).max())
        prev = lambda z, o=order: bump_derivative(z, a, b, p, o)  # noqa: E731

    # Continuity at the ends: derivatives of order 1..p vanish as x -> a+ and b- (they are 0
    # outside; at least linearly in the distance), while order p + 1 tends to a non-zero
    # value (a jump: h is not p + 1 times differentiable).
    def ratio(order, x_near, x_far):
        return abs(bump_derivative(x_near, a, b, p, order) / bump_derivative(x_far, a, b, p, order))

    for order in range(1, p + 1):
        assert ratio(order, a + 1e-7, a + 1e-4) < 1.1e-3
        assert ratio(order, b - 1e-7, b - 1e-4) < 1.1e-3
    assert ratio(p + 1, a + 1e-7, a + 1e-4) > 0.9


# --------------------------------------------------------------------------- (3.22)-(3.23)
def test_potential_has_its_single_minimum_at_the_centre():
    a, b = 1.6, 1.8
    x = np.linspace(a, b, 4001)[1:-1]
    V = potential(x, a, b, 2)
    c = 0.5 * (a + b)
    k = int(np.argmin(V))
    assert x[k] == pytest.approx(c, abs=1e-4)
    assert potential(c, a, b, 2) == pytest.approx(0.0, abs=1e-12)
    assert np.all(np.diff(V[x < c]) < 0.0) and np.all(np.diff(V[x > c]) > 0.0)
    # (3.21): V grows without bound at the edges, and is infinite outside the range.
    assert potential(a + 1e-4, a, b, 2) > 3.0 and potential(b - 1e-4, a, b, 2) > 3.0
    assert potential(a - 0.1, a, b, 2) == math.inf and potential(b, a, b, 2) == math.inf


@pytest.mark.parametrize('p', [1, 2, 3])
def test_gradient_3_23_equals_a_finite_difference_of_V(p):
    a, b = 0.8, 1.1
    x = np.linspace(a + 0.005, b - 0.005, 36)
    eps = 1e-6
    dV_dx = (potential(x + eps, a, b, p) - potential(x - eps, a, b, p)) / (2 * eps)
    # Chain rule: dV/dx = (dV/dh)(dh/dx) with (3.23) and the analytic h'.
    np.testing.assert_allclose(
        potential_gradient(x, a, b, p) * bump_derivative(x, a, b, p),
        dV_dx,
        rtol=1e-5,
        atol=1e-6,
    )
    assert np.all(np.sign(potential_gradient(x, a, b, p)) == np.sign(x - 0.5 * (a + b)))


# --------------------------------------------------------------------------- (3.16)-(3.19)
def test_formation_kinematics_3_18a_against_finite_differences():
    rng = np.random.default_rng(3)
    d, dt = 0.2, 1e-6
    for _ in range(20):
        P_l = np.array([*rng.uniform(-2, 2, 2), rng.uniform(-3, 3)])
        P_f = np.array([*rng.uniform(-2, 2, 2), rng.uniform(-3, 3)])
        u_l, u_f = rng.normal(size=2), rng.normal(size=2)
        l, psi, beta = formation_state(P_l, P_f, d)
        l1, psi1, _ = formation_state(
            integrate_unicycle(P_l, u_l, dt), integrate_unicycle(P_f, u_f, dt), d
        )
        e_dot = np.array([(l1 - l) / dt, wrap_angle(psi1 - psi) / dt])
        F, H = formation_matrices(l, psi, beta, d)
        np.testing.assert_allclose(F @ u_f + H @ u_l, e_dot, rtol=1e-4, atol=1e-4)
        assert np.linalg.det(F) == pytest.approx(d / l)
    # The printed F[1, 1] = d sin(beta)/l would be wrong (departure 1).
    F[1, 1] = d * math.sin(beta) / l
    assert not np.allclose(F @ u_f + H @ u_l, e_dot, rtol=1e-3, atol=1e-3)


def test_bearing_is_measured_from_the_leader_heading():
    # Follower point straight behind the leader: psi = pi; on its left: pi/2.
    d = 0.2
    l, psi, _ = formation_state([0, 0, 0], [-1.2, 0, 0], d)
    assert (l, psi) == pytest.approx((1.0, math.pi))
    l, psi, _ = formation_state([0, 0, 0], [-0.2, 1.0, 0], d)
    assert (l, wrap_angle(psi)) == pytest.approx((1.0, math.pi / 2))


# --------------------------------------------------------------------------- (3.25)-(3.26)
def _kinematic_run(sc: FormationScenario, T: float):
    """Leader on its reference, followers as unicycles integrated exactly under (3.25)."""
    traj = sc.trajectory()
    dt = sc.control_period
    P = {f.name: np.array(f.start) for f in sc.followers}
    rec = {f.name: [] for f in sc.followers}
    for k in range(int(round(T / dt))):
        P_l, u_l, _ = traj.reference(k * dt)
        for f in sc.followers:
            r = f.schedule.at(P_l[0])
            u, info = kinematic_control(P_l, u_l, P[f.name], r, sc.formation)
            rec[f.name].append((k * dt, info['inside'], *P[f.name]))
            P[f.name] = integrate_unicycle(P[f.name], u, dt)
    return {n: np.array(v, dtype=float) for n, v in rec.items()}


def test_kinematic_control_reaches_the_sinusoid_regions():
    sc = FormationScenario.load(CONFIG / 'formation_sinusoid.yaml')
    rec = _kinematic_run(sc, 45.0)
    for name, r in rec.items():
        inside = r[:, 1] > 0.5
        k0 = int(np.argmax(inside))
        assert inside.any() and r[k0, 0] < 10.0, name  # Ch. 3.5: "in less than 10 seconds"
        assert inside[k0:].mean() >= 0.95, name


def test_kinematic_control_reconfigures_for_the_corridor():
    sc = FormationScenario.load(CONFIG / 'formation_corridor.yaml')
    rec = _kinematic_run(sc, 40.0)
    (x0, x1), (ya, yb) = sc.corridor['x'], sc.corridor['y']
    for name, r in rec.items():
        x, y, inside = r[:, 2], r[:, 3], r[:, 1] > 0.5
        m = (x >= x0) & (x <= x1)
        assert m.any()
        assert inside[m].mean() >= 0.9, name
        assert np.all((y[m] > ya + 0.1) & (y[m] < yb - 0.1)), name


def test_outside_the_range_the_rate_saturates_towards_it():
    g = FormationGains()
    r = FormationRanges(1.0, 1.4, 4.0, 4.2)
    # Too close and bearing below the region: l and psi are driven up at the limits.
    _, info = kinematic_control([0, 0, 0], [0.1, 0.0], [-0.5, -0.3, 0.0], r, g)
    assert not info['inside']
    assert info['e_dot_d'][0] == pytest.approx(g.rate_limit[0])
    _, info = kinematic_control([0, 0, 0], [0.1, 0.0], [-3.0, 0.0, 0.0], r, g)
    assert info['e_dot_d'][0] == pytest.approx(-g.rate_limit[0])


# --------------------------------------------------------------------------- the leader
def test_leader_trajectory_matches_the_printed_poses_and_is_consistent():
    tr = LeaderTrajectory([0, 1.05, 0.69], [4.05, 1.05, 0.69], 40.0, 1)
    assert tr.amplitude == pytest.approx(math.tan(0.69) * 4.05 / (2 * math.pi))
    np.testing.assert_allclose(tr.reference(0.0)[0], [0, 1.05, 0.69], atol=1e-12)
    np.testing.assert_allclose(tr.reference(40.0)[0], [4.05, 1.05, 0.69], atol=1e-9)
    h = 1e-5
    for t in (3.0, 11.0, 20.0, 33.0):
        P0, u0, du0 = tr.reference(t - h)
        P1, u1, du1 = tr.reference(t + h)
        P, u, du = tr.reference(t)
        # Unicycle (3.1): the path velocity is v along the heading, the heading rate is w.
        np.testing.assert_allclose(
            (P1[:2] - P0[:2]) / (2 * h),
            u[0] * np.array([math.cos(P[2]), math.sin(P[2])]),
            atol=1e-6,
        )
        assert (P1[2] - P0[2]) / (2 * h) == pytest.approx(u[1], abs=1e-6)
        np.testing.assert_allclose((u1 - u0) / (2 * h), du, atol=1e-5)
    with pytest.raises(ValueError, match='tangent'):
        LeaderTrajectory([0, 0, 0.3], [4, 0, 0.3], 10.0, 0)


def test_virtual_leader_dynamic_model_tracks_its_trajectory():
    tr = LeaderTrajectory([0, 1.05, 0.69], [4.05, 1.05, 0.69], 40.0, 1)
    L = VirtualLeader(
        tr,
        mass=4.8,
        inertia=0.2,
        com_x=-0.14,
        wheel_radius=0.05,
        half_track=0.15,
        wheel_inertia=1.25e-4,
    )
    err = 0.0
    for _ in range(int(40.0 / 0.005)):
        L.step(0.005)
        P_r = tr.reference(L.t)[0]
        err = max(err, float(np.hypot(*(L.pose[:2] - P_r[:2]))))
    assert err < 0.005  # [m]
    np.testing.assert_allclose(L.pose, [4.05, 1.05, 0.69], atol=2e-3)
    assert np.abs(L.u).max() < 1e-3


# --------------------------------------------------------------------------- geometry
def test_polygon_distances_against_closed_forms():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    assert polygon_distance(sq, sq + [3.0, 0.0]) == pytest.approx(2.0)
    assert polygon_distance(sq, sq + [0.5, 0.5]) == 0.0
    assert polygon_distance(sq, sq + [2.0, 2.0]) == pytest.approx(math.sqrt(2.0))
    assert polygon_segment_distance(sq, (-1, 1.5), (2, 1.5)) == pytest.approx(0.5)
    assert polygon_segment_distance(sq, (-1, 0.5), (2, 0.5)) == 0.0
    fp = footprint([1.0, 2.0, math.pi / 2])
    # Mob_ETS box 0.40 x 0.325 m, 0.35 m behind to 0.05 m ahead of the axle, turned 90 deg.
    np.testing.assert_allclose(fp.min(0), [1.0 - 0.1625, 2.0 - 0.35])
    np.testing.assert_allclose(fp.max(0), [1.0 + 0.1625, 2.0 + 0.05])


# --------------------------------------------------------------------------- scenarios
def test_scenarios_load_with_the_printed_numbers():
    s = FormationScenario.load(CONFIG / 'formation_sinusoid.yaml')
    assert s.control_period == 0.005 and s.params == 'mob_ets'
    assert s.follower('mmr1').schedule.at(0.0) == FormationRanges(1.0, 1.4, 4.0, 4.2)
    assert s.follower('mmr2').schedule.at(0.0) == FormationRanges(0.8, 1.1, 1.6, 1.8)
    c = FormationScenario.load(CONFIG / 'formation_corridor.yaml')
    m1, m2 = c.follower('mmr1').schedule, c.follower('mmr2').schedule
    assert m1.at(2.0) == FormationRanges(1.2, 1.4, 3.8, 4.0)  # (3.40)
    assert m2.at(2.0) == FormationRanges(1.0, 1.2, 1.8, 2.1)
    x0 = c.corridor['x'][0]
    assert m1.at(x0) == FormationRanges(1.0, 1.2, 3.09, 3.19)  # (3.41), before the corridor
    assert m2.at(x0) == FormationRanges(0.5, 0.7, 3.09, 3.19)
    assert isinstance(m1, RangeSchedule)


def test_bad_scenario_names_the_key(tmp_path):
    import yaml

    d = yaml.safe_load((CONFIG / 'formation_sinusoid.yaml').read_text())
    d['formation']['K_lf'] = [0.05, -1.0]
    with pytest.raises(FormationConfigError, match='formation'):
        FormationScenario.from_dict(d)
    d = yaml.safe_load((CONFIG / 'formation_sinusoid.yaml').read_text())
    d['followers'][0]['rangez'] = []
    with pytest.raises(FormationConfigError, match=r'followers\[0\]'):
        FormationScenario.from_dict(d)
