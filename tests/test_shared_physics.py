"""One physics for the NLP and the simulator: every formula the CasADi transcription uses is the
numpy one evaluated on symbols, checked here against the numpy closed forms, against
finite differences, and (impulse space) against Routh's method."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from scipy.special import ellipe, ellipk

from cases import disk, ring, square
from taptraj.model.friction import DiskFriction, TorqueScaled, elliptic_ke_agm, friction_law, ops_for
from taptraj.model.friction_cone import friction_cone_slacks
from taptraj.model.impact import ImpactMode, planar_impact, routh_impulse, Striker
from taptraj.model.impulse import (contact_inverse_mass, contact_inverse_mass_nt, impulse_contact_components,
    impulse_twist, striker_velocity_for_impulse)
from taptraj.geometry import perp
from taptraj.model.slider import Slider
from taptraj.model.slide_rates import add_tail, frozen_tail, rate_in_u


def _twists(rng, n):
    """Random twists over many orders of magnitude of the ratio, plus the awkward ones."""
    tw = rng.normal(size=(n, 3)) * [0.3, 0.3, 8.0] * np.exp(rng.normal(size=(n, 3)) * 2)
    R = 0.05
    special = [
        [0.3, 0.0, 0.0], [0.0, 0.0, 7.0], [0.2, -0.1, 1e-9], [1e-9, 0.0, 4.0],  # near pure motions
        [R * 6.0, 0.0, 6.0], [R * 6.0 * (1 + 1e-9), 0.0, 6.0], [R * 6.0 * (1 - 1e-9), 0.0, -6.0],  # rim
        [R * 6.0 * 2, 0.0, 6.0], [R * 6.0 / 2, 0.0, 6.0], [R * 12.0 * 2.0000001, 0.0, -12.0],  # k = 1/2
    ]
    return np.vstack([tw, special])


def test_agm_elliptic_integrals_match_scipy():
    q = np.concatenate([np.linspace(0, 1, 4001)[:-1], 1 - np.logspace(-3, -15, 40)])
    K, E, D = elliptic_ke_agm(q, ops_for(q))
    assert np.max(np.abs(K / ellipk(q) - 1)) < 1e-14
    assert np.max(np.abs(E / ellipe(q) - 1)) < 1e-14
    inner = q > 1e-3
    assert np.allclose(D[inner], (ellipk(q[inner]) - ellipe(q[inner])) / q[inner], rtol=1e-12)
    assert D[0] == pytest.approx(math.pi / 4, rel=1e-15)  # (K - E) / q -> pi / 4


@pytest.mark.parametrize("inner", [0.0, 0.02], ids=["disk", "annulus"])
def test_disk_symbolic_law_is_the_closed_form_at_a_few_hundred_nodes(inner):
    law = DiskFriction(0.05, inner)
    fun = law.casadi_function()
    assert fun.n_nodes() < 600
    tw = _twists(np.random.default_rng(1), 3000)
    got = np.array(fun.map(len(tw))(tw.T)).T
    want = np.column_stack(law.wrench(tw[:, 0], tw[:, 1], tw[:, 2]))
    assert np.max(np.abs(got - want) / [1.0, 1.0, 0.05]) < 1e-13


@pytest.mark.parametrize("inner", [0.0, 0.02], ids=["disk", "annulus"])
def test_disk_symbolic_derivatives_match_finite_differences(inner):
    law = DiskFriction(0.05, inner)
    x = ca.SX.sym("x", 3)
    w = ca.vertcat(*law.symbolic(x[0], x[1], x[2]))
    jac = ca.Function("j", [x], [ca.jacobian(w, x)])
    hes = ca.Function("h", [x], [ca.hessian(w[2], x)[0]])
    rng = np.random.default_rng(2)
    for tw in _twists(rng, 40)[:44]:
        if abs(abs(tw[0]) - 0.05 * abs(tw[2])) < 1e-3 * abs(tw[0]) or abs(tw[2]) < 1e-6 or np.hypot(*tw[:2]) < 1e-6:
            continue  # (the law is not differentiable on the rim k = 1 and at pure motions)
        J = np.array(jac(tw))
        assert np.all(np.isfinite(J)) and np.all(np.isfinite(np.array(hes(tw))))
        sp = np.hypot(*tw[:2])
        h = 1e-6 * np.array([sp, sp, abs(tw[2])])
        fd = np.column_stack([
            (np.array(law.wrench(*(tw + h[i] * e))) - np.array(law.wrench(*(tw - h[i] * e)))) / (2 * h[i])
            for i, e in enumerate(np.eye(3))
        ])
        assert np.allclose(J, fd, rtol=1e-5, atol=1e-5 * np.max(np.abs(fd)))


def test_disk_symbolic_derivatives_are_finite_everywhere():
    """if_else evaluates both branches: neither may make NaN, at rest, on the rim, at pure motions."""
    law = DiskFriction(0.05, 0.02)
    x = ca.SX.sym("x", 3)
    w = ca.vertcat(*law.symbolic(x[0], x[1], x[2]))
    f = ca.Function("f", [x], [w, ca.jacobian(w, x), ca.hessian(ca.sum1(w), x)[0]])
    for tw in ([0.0, 0.0, 0.0], [0.3, 0.0, 6.0], [0.0, 0.0, 5.0], [0.2, 0.1, 0.0], [0.1, 0.0, 4.0]):
        for out in f(tw):
            assert np.all(np.isfinite(np.array(out))), tw


def test_symbolic_torque_scale_and_mu_work():
    """An Opti parameter as torque scale (no truth test) and as mu, through the slider."""
    d = disk()
    ts, mu = ca.MX.sym("ts"), ca.MX.sym("mu")
    law = friction_law(d.body, ts)
    assert isinstance(law, TorqueScaled)
    sym = Slider(d.body, mu, ts)
    th, vx, vy, om = (ca.MX.sym(q) for q in ("th", "vx", "vy", "om"))
    f = ca.Function("a", [th, vx, vy, om, mu, ts], [ca.vertcat(*sym.acceleration(th, vx, vy, om))])
    ref = Slider(d.body, 0.25, 2.17)
    for args in ([0.3, 0.2, -0.1, 3.0], [1.0, 0.05, 0.0, -9.0]):
        assert np.allclose(np.array(f(*args, 0.25, 2.17)).ravel(), ref.acceleration(*args), rtol=1e-13)


@pytest.mark.parametrize("slider", [disk(), ring(), square(), square(com=(0.004, 0.002))],
                         ids=["disk", "ring", "square", "tilted-points"])
def test_log_speed_rates_and_tail_are_one_function_for_numpy_and_casadi(slider):
    y = ca.SX.sym("y", 6)
    u, s0 = ca.SX.sym("u"), ca.SX.sym("s0")
    rate = ca.Function("r", [u, y, s0], [rate_in_u(u, y, slider, s0)])
    (dx, dy, dth), dt = frozen_tail(slider, y, s0)
    tail = ca.Function("t", [y, s0], [ca.vertcat(dx, dy, dth, dt)])
    rng = np.random.default_rng(4)
    for _ in range(5):
        state = np.concatenate([rng.normal(size=3) * 0.01, rng.normal(size=3), [0.1]])
        uu, ss = rng.uniform(0, 6), rng.uniform(0.05, 1.0)
        want = rate_in_u(uu, state, slider, ss)
        assert np.array(rate(uu, state[:6], ss)).ravel() == pytest.approx(want, rel=1e-11, abs=1e-15)
        com, stop = add_tail(slider, state, ss)
        got = np.array(tail(state[:6], ss)).ravel()
        assert got[:3] + state[:3] == pytest.approx(com, rel=1e-11, abs=1e-15)
        assert got[3] + state[6] == pytest.approx(stop, rel=1e-12)


def test_impulse_twist_and_cone_match_planar_impact():
    rng = np.random.default_rng(5)
    for _ in range(30):
        striker = Striker(mass=rng.choice([math.inf, 0.1]), mu=rng.uniform(0, 1), restitution=rng.uniform(0, 1))
        r = rng.normal(size=2) * 0.03
        n = rng.normal(size=2)
        n /= np.hypot(*n)
        u = rng.normal(size=2)
        if u @ n <= 0.05:
            u = u - 1.1 * (u @ n - 0.05) * n
        imp = planar_impact(0.2, 2.5e-4, r, n, u, striker)
        tw = impulse_twist(0.2, 2.5e-4, r, imp.impulse)
        assert np.allclose(tw, [*imp.object_velocity, imp.object_omega], rtol=1e-13)
        assert np.allclose(impulse_contact_components(imp.impulse, n), imp.impulse_contact, rtol=1e-12, atol=1e-15)
        slack = friction_cone_slacks(imp.impulse, n, striker.mu)
        assert min(slack) >= -1e-12 * np.hypot(*imp.impulse)  # Routh's impulse is in the cone
        K = contact_inverse_mass(0.2, 2.5e-4, r, striker.mass)
        B = np.column_stack([n, perp(n)])
        Kc = B.T @ K @ B
        assert np.allclose(contact_inverse_mass_nt(0.2, 2.5e-4, r, n, striker.mass),
                           [Kc[0, 0], Kc[0, 1], Kc[1, 1]], rtol=1e-13)
    # outside the cone one slack is negative
    n = np.array([1.0, 0.0])
    assert min(friction_cone_slacks([1.0, 0.5], n, 0.3)) < 0 < min(friction_cone_slacks([1.0, 0.25], n, 0.3))


def test_striker_velocity_for_impulse_inverts_routh_on_a_disk():
    """K_nt = 0 (every disk normal passes through the centre): exact inside the cone."""
    rng = np.random.default_rng(6)
    for _ in range(40):
        striker = Striker(mass=rng.choice([math.inf, 0.1]), mu=rng.uniform(0.05, 1), restitution=rng.uniform(0, 1))
        a = rng.uniform(-math.pi, math.pi)
        n = -np.array([math.cos(a), math.sin(a)])
        r = -0.05 * n
        P = rng.uniform(0.01, 0.5) * (n + rng.uniform(-0.95, 0.95) * striker.mu * perp(n))  # inside the cone
        K = contact_inverse_mass_nt(0.2, 2.5e-4, r, n, striker.mass)
        assert abs(K[1]) < 1e-15
        un, ut = striker_velocity_for_impulse(K, impulse_contact_components(P, n), striker.restitution)
        imp = planar_impact(0.2, 2.5e-4, r, n, un * n + ut * perp(n), striker)
        assert np.allclose(imp.impulse, P, rtol=1e-10, atol=1e-14)


def test_striker_velocity_for_impulse_inverts_routh_when_sticking_before_compression_ends():
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(400):
        mu, e = rng.uniform(0.1, 1.5), rng.uniform(0, 1)
        A = rng.normal(size=(2, 2))
        K = A @ A.T + 0.2 * np.eye(2)
        u = np.array([1.0, rng.normal()])
        ci = routh_impulse(K, u, mu, e)
        stuck_early = ci.mode is ImpactMode.STICKING or (
            ci.mode is ImpactMode.SLIDING_THEN_STICKING and ci.path[1][0] < ci.compression * (1 - 1e-9))
        if not stuck_early:
            continue
        checked += 1
        got = striker_velocity_for_impulse((K[0, 0], K[0, 1], K[1, 1]), ci.impulse, e)
        assert np.allclose(got, u, rtol=1e-10, atol=1e-12)
    assert checked > 40


def test_impulse_space_relations_evaluate_on_casadi():
    P, r, n = ca.SX.sym("P", 2), ca.SX.sym("r", 2), ca.SX.sym("n", 2)
    K = contact_inverse_mass_nt(0.2, 2.5e-4, r, n, 0.1)
    out = ca.vertcat(*impulse_twist(0.2, 2.5e-4, r, P), *friction_cone_slacks(P, n, 0.3),
                     *striker_velocity_for_impulse(K, impulse_contact_components(P, n), 0.5))
    f = ca.Function("f", [P, r, n], [out])
    args = (np.array([0.1, 0.02]), np.array([-0.04, 0.01]), np.array([0.9, 0.1]) / np.hypot(0.9, 0.1))
    Kn = contact_inverse_mass_nt(0.2, 2.5e-4, args[1], args[2], 0.1)
    want = [*impulse_twist(0.2, 2.5e-4, args[1], args[0]), *friction_cone_slacks(args[0], args[2], 0.3),
            *striker_velocity_for_impulse(Kn, impulse_contact_components(args[0], args[2]), 0.5)]
    assert np.array(f(*args)).ravel() == pytest.approx(np.array(want, float), rel=1e-14)
