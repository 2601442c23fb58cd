"""Impact with friction (Routh / Wang-Mason), the friction cone, and the inverse impact."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings, strategies as st

from taptraj.errors import InfeasibleError
from taptraj.model.contact import ContactKind
from taptraj.model import shapes
from taptraj.geometry import perp
from taptraj.inverse.impact import ImpactInfeasible, inverse_impact
from taptraj.inverse.ratios import velocity_ratios
from taptraj.model.friction_cone import disk_ratio_limit, friction_cone
from taptraj.model.impact import impact_on_body, ImpactMode, planar_impact, routh_impulse, Striker
from taptraj.model.impulse import contact_inverse_mass
from taptraj.model.contact import boundary_point_at
from taptraj.geometry import to_world

SETTINGS = settings(max_examples=60, deadline=None)

angles = st.floats(-math.pi, math.pi)
mus = st.floats(0.0, 2.0)
restitutions = st.floats(0.0, 1.0)
striker_masses = st.one_of(st.just(math.inf), st.floats(0.01, 5.0))


def _disk_body(radius=0.05, mass=0.2):
    fp = shapes.Disk(radius)
    return shapes.make_body(fp, mass, shapes.uniform_support(fp))


def _square_body(side=0.06, mass=0.2):
    fp = shapes.rectangle(side, side, kind="square")
    return shapes.make_body(fp, mass, shapes.uniform_support(fp, 4))


@st.composite
def contacts(draw):
    """A random contact: object mass, inertia, contact offset r, normal n, approaching velocity u."""
    M = draw(st.floats(0.05, 2.0))
    rho = draw(st.floats(0.01, 0.1))
    I = M * rho * rho
    a = draw(angles)
    n = np.array([math.cos(a), math.sin(a)])
    # the contact lies on the side the normal enters from, anywhere across it
    r = -draw(st.floats(0.0, 0.1)) * n + draw(st.floats(-0.1, 0.1)) * perp(n)
    b = draw(st.floats(-1.5, 1.5))  # incidence, strictly approaching
    speed = draw(st.floats(0.01, 5.0))
    u = speed * (math.cos(b) * n + math.sin(b) * perp(n))
    return M, I, r, n, u


def _independent_impulse(K, u, mu, e, steps=4000):
    """Impulse by small steps in the normal impulse: each step's friction drives the tangential
    slip towards zero, capped by the cone (an independent discretisation of the same laws).
    A first pass finds the end of compression, a second applies Poisson's total."""
    K = np.asarray(K, float)

    def run(pn_stop, stop_at_compression):
        p = np.zeros(2)
        c = np.asarray(u, float).copy()
        # compression can last longer than u_n / K_nn when friction's coupling K_nt slows it:
        # step for the slowest normal deceleration, sliding on either cone edge or sticking
        slopes = [-mu, 0.0, mu] + ([-K[1, 0] / K[1, 1]] if abs(K[1, 0] / K[1, 1]) <= mu else [])
        slowest = min(v for v in (K[0, 0] + K[0, 1] * s for s in slopes) if v > 0)
        dpn = pn_stop / steps if not stop_at_compression else u[0] / slowest / steps
        k = 0
        while True:
            # tangential increment that would zero c_t this step, capped at mu dpn
            want = (c[1] - K[1, 0] * dpn) / K[1, 1]
            dpt = float(np.clip(want, -mu * dpn, mu * dpn))
            dp = np.array([dpn, dpt])
            if stop_at_compression and c[0] - (K @ dp)[0] <= 0:
                frac = c[0] / (K @ dp)[0]
                p = p + frac * dp
                return p
            p = p + dp
            c = c - K @ dp
            k += 1
            if not stop_at_compression and p[0] >= pn_stop - 1e-15:
                return p
            if k > 50 * steps:
                raise RuntimeError("no end")
    pc = run(0.0, True)
    return run((1 + e) * pc[0], False)


# --------------------------------------------------------------------------- closed forms
@SETTINGS
@given(contacts(), restitutions, striker_masses)
def test_frictionless_closed_form(c, e, m):
    M, I, r, n, u = c
    imp = planar_impact(M, I, r, n, u, Striker(mass=m, mu=0.0, restitution=e))
    K = contact_inverse_mass(M, I, r, m)
    pn = (1 + e) * (u @ n) / (n @ K @ n)  # normal relative velocity u_n - K_nn p_n reverses to -e u_n
    np.testing.assert_allclose(imp.impulse, pn * n, rtol=1e-12, atol=1e-15)
    assert imp.mode is ImpactMode.FRICTIONLESS


@SETTINGS
@given(st.floats(0.05, 2.0), st.floats(0.01, 0.1), st.floats(0.0, 0.1), angles, st.floats(-1.5, 1.5),
       st.floats(0.01, 5.0), mus, restitutions, striker_masses)
def test_head_on_closed_form(M, rho, dist, a, b, speed, mu, e, m):
    """r parallel to n (the normal through the centre of mass): K is diagonal."""
    I = M * rho * rho
    n = np.array([math.cos(a), math.sin(a)])
    t = perp(n)
    r = -dist * n
    u = speed * (math.cos(b) * n + math.sin(b) * t)
    imp = planar_impact(M, I, r, n, u, Striker(mass=m, mu=mu, restitution=e))
    inv_m = 0.0 if math.isinf(m) else 1.0 / m
    kn = 1 / M + inv_m
    kt = kn + dist * dist / I
    pn = (1 + e) * (u @ n) / kn
    ut = u @ t
    pt = math.copysign(min(mu * pn, abs(ut) / kt), ut)
    # (a mu below 1e-12 counts as 0)
    np.testing.assert_allclose(imp.impulse_contact, [pn, pt], rtol=1e-10, atol=1e-11 * pn)
    if mu > 1e-12 and abs(ut) > 1e-14 * speed:
        if mu * pn < abs(ut) / kt * (1 - 1e-9):
            assert imp.mode is ImpactMode.SLIDING
        elif mu * pn > abs(ut) / kt * (1 + 1e-9):
            assert imp.mode is ImpactMode.SLIDING_THEN_STICKING
    if u @ t == 0 and mu > 1e-12:
        assert imp.mode is ImpactMode.STICKING


def test_head_on_straight():
    """Straight on through the centre: P = (1 + e) m M / (m + M) u, no spin."""
    imp = planar_impact(0.2, 2.5e-4, [-0.05, 0.0], [1, 0], [2.0, 0.0], Striker(0.1, 0.3, 0.6))
    np.testing.assert_allclose(imp.impulse, [1.6 * 0.1 * 0.2 / 0.3 * 2.0, 0.0], rtol=1e-13)
    assert imp.object_omega == 0.0
    assert imp.mode is ImpactMode.STICKING
    # momentum is conserved between striker and object
    momentum = 0.1 * imp.striker_velocity_after + 0.2 * imp.object_velocity
    np.testing.assert_allclose(momentum, [0.2, 0.0], rtol=1e-13)


# --------------------------------------------------------------------------- properties
@SETTINGS
@given(contacts(), mus, restitutions, striker_masses)
def test_energy_never_increases(c, mu, e, m):
    M, I, r, n, u = c
    imp = planar_impact(M, I, r, n, u, Striker(mass=m, mu=mu, restitution=e))
    scale = 0.5 * (u @ u) / (1 / M)
    assert imp.energy_loss >= -1e-12 * scale
    if not math.isinf(m):  # the loss is the drop of the kinetic energy of both bodies
        before = 0.5 * m * (u @ u)
        v, w, us = imp.object_velocity, imp.object_omega, imp.striker_velocity_after
        after = 0.5 * m * (us @ us) + 0.5 * M * (v @ v) + 0.5 * I * w * w
        assert before - after == pytest.approx(imp.energy_loss, rel=1e-9, abs=1e-12 * before)


@SETTINGS
@given(contacts(), mus, restitutions, striker_masses)
def test_impulse_inside_friction_cone(c, mu, e, m):
    M, I, r, n, u = c
    imp = planar_impact(M, I, r, n, u, Striker(mass=m, mu=mu, restitution=e))
    pn, pt = imp.impulse_contact
    assert pn > 0
    assert abs(pt) <= mu * pn * (1 + 1e-12) + 1e-14 * pn  # rounding of the frame change
    if imp.mode is ImpactMode.SLIDING:  # slid throughout: the impulse lies on a cone edge
        assert abs(pt) == pytest.approx(mu * pn, rel=1e-9)


@SETTINGS
@given(contacts(), mus, restitutions, striker_masses, angles)
def test_mirror_symmetry(c, mu, e, m, line):
    """Reflecting the whole configuration across a line reflects the impulse and flips the spin."""
    M, I, r, n, u = c
    a = np.array([math.cos(line), math.sin(line)])
    S = 2 * np.outer(a, a) - np.eye(2)  # reflection across the line through the COM along a
    s = Striker(mass=m, mu=mu, restitution=e)
    imp = planar_impact(M, I, r, n, u, s)
    ref = planar_impact(M, I, S @ r, S @ n, S @ u, s)
    scale = np.hypot(*imp.impulse)
    np.testing.assert_allclose(ref.impulse, S @ imp.impulse, atol=1e-12 * scale)
    assert ref.object_omega == pytest.approx(-imp.object_omega, rel=1e-10, abs=1e-10 * scale / I * 0.1)
    slip = abs(u @ perp(n))
    if mu > 1e-9 and slip > 1e-9 * np.hypot(*u):  # (at rounding-level slip the label may differ)
        assert ref.mode is imp.mode


@settings(max_examples=25, deadline=None)
@given(contacts(), st.floats(0.05, 1.5), restitutions)
@example((1.0, 1e-4, np.array([-0.0625, 0.0625]), np.array([1.0, 0.0]), np.array([0.54030231, -0.84147098])), 1.5, 0.0)
def test_routh_matches_small_step_integration(c, mu, e):  # (the example: a long compression while sticking)
    M, I, r, n, u = c
    K = np.column_stack([n, perp(n)]).T @ contact_inverse_mass(M, I, r) @ np.column_stack([n, perp(n)])
    uc = np.array([u @ n, u @ perp(n)])
    got = routh_impulse(K, uc, mu, e).impulse
    ref = _independent_impulse(K, uc, mu, e)
    np.testing.assert_allclose(got, ref, atol=2e-3 * np.hypot(*got))


def test_slip_reversal():
    """The sticking line outside the cone: slip stops and reverses (Wang & Mason's case)."""
    K = np.array([[2.0, 1.5], [1.5, 2.0]])
    r = routh_impulse(K, [1.0, 0.2], 0.5, 0.5)
    assert r.mode is ImpactMode.REVERSED
    assert r.velocity_after[1] < 0 < 0.2  # tangential slip changed sign
    assert r.impulse[1] == pytest.approx(2 * 0.5 * (0.2 / 2.5) - 0.5 * r.impulse[0], rel=1e-12)
    np.testing.assert_allclose(r.impulse, _independent_impulse(K, [1.0, 0.2], 0.5, 0.5), rtol=1e-3)
    # inside the cone it would stick instead
    assert routh_impulse(K, [1.0, 0.2], 0.9, 0.5).mode is ImpactMode.SLIDING_THEN_STICKING


def test_modes_on_a_square_corner():
    body = _square_body()
    s = Striker(mu=0.3, restitution=0.4)
    corner = np.array([-0.03, -0.03])
    # straight along +x at the corner: the normal is the heading (flat face on the vertex)
    imp = impact_on_body(body, (0, 0, 0), corner, [1, 0], [1, 0], s)
    assert imp.mode in (ImpactMode.STICKING, ImpactMode.SLIDING)
    assert imp.object_omega > 0  # pushed below the centre: counter-clockwise


def test_not_approaching_is_an_error():
    with pytest.raises(InfeasibleError, match="does not approach"):
        planar_impact(0.2, 2.5e-4, [-0.05, 0], [1, 0], [-1, 0.2], Striker(mu=0.3))


# --------------------------------------------------------------------------- friction cone, ratios
@pytest.mark.parametrize("mu", [0.1, 0.3, 1.0])
def test_disk_ratio_limit_from_forward_impacts(mu):
    """Scanning approach angles of real impacts reaches, never exceeds, 2 mu / sqrt(1 + mu^2)."""
    R = 0.05
    body = _disk_body(R)
    s = Striker(mass=0.1, mu=mu, restitution=0.5)
    best = 0.0
    for b in np.linspace(-1.55, 1.55, 301):
        n = np.array([1.0, 0.0])
        u = np.array([math.cos(b), math.sin(b)])
        imp = impact_on_body(body, (0, 0, 0), [-R, 0], n, u, s)
        best = max(best, R * abs(imp.object_omega) / np.hypot(*imp.object_velocity))
    bound = 2 * mu / math.sqrt(1 + mu * mu)
    assert best == pytest.approx(bound, rel=1e-12)
    assert disk_ratio_limit(R, R * R / 2, mu) * R == pytest.approx(bound, rel=1e-14)
    rs = velocity_ratios(body, (0.1, -0.2, 1.0), s, 0.7)
    assert rs.bounds == pytest.approx((-bound / R, bound / R), rel=1e-12)


def test_friction_cone_at_a_contact():
    body = _disk_body()
    bp = boundary_point_at(body.footprint, (0, 0, 0), [-0.05, 0.0])
    cone = friction_cone(body, (0, 0, 0), bp, 0.3)
    np.testing.assert_allclose(cone.normal, [1, 0])
    lo, hi = cone.direction_range
    assert hi - lo == pytest.approx(2 * math.atan(0.3))
    a, k = cone.sample(5)
    # contact at the left, an impulse tilted up (+y) spins the disk clockwise
    assert k[-1] == pytest.approx(-2 * math.sin(math.atan(0.3)) / 0.05)
    assert k[2] == pytest.approx(0, abs=1e-12)
    assert cone.contains(0.2) and not cone.contains(0.4)


@pytest.mark.parametrize("shape,width", [("point", 0.0), ("flat", 0.02)])
def test_square_ratio_set_matches_brute_force(shape, width):
    """The boundary search's interval per direction against sampled contacts and cone directions."""
    body = _square_body()
    s = Striker(mu=0.4, restitution=0.3, shape=shape, face_width=width)
    rho2 = body.inertia / body.mass
    direction = 0.25
    sets = velocity_ratios(body, (0, 0, 0), s, direction)
    samples = []
    for frac in np.linspace(0, 1, 8000, endpoint=False):  # 2000 per side: 3e-5 m apart
        q, n_out = body.footprint.boundary_point(frac)
        n_in = -n_out
        ang = math.atan2(n_in[1], n_in[0])
        if abs(((direction - ang + math.pi) % (2 * math.pi)) - math.pi) <= math.atan(0.4):
            samples.append((q[0] * math.sin(direction) - q[1] * math.cos(direction)) / rho2)
    samples = np.array(samples)
    assert all(sets.contains(k, tol=1e-9) for k in samples)
    lo, hi = sets.bounds
    step = 0.06 / 2000 / rho2  # the ratio changes by this much between neighbouring samples
    assert lo == pytest.approx(samples.min(), abs=step) and hi == pytest.approx(samples.max(), abs=step)
    # along the diagonal only a flat face (on the corner) can push a square with mu < 1
    diag = velocity_ratios(body, (0, 0, 0), s, math.pi / 4)
    assert diag.empty == (shape == "point")


# --------------------------------------------------------------------------- inverse impact
@st.composite
def twist_cases(draw):
    kind = draw(st.sampled_from(["disk", "square"]))
    size = draw(st.floats(0.02, 0.1))
    body = _disk_body(size) if kind == "disk" else _square_body(size)
    shape = draw(st.sampled_from(["point", "flat"]))
    striker = Striker(mass=draw(striker_masses), mu=draw(st.floats(0.05, 1.2)),
                      restitution=draw(restitutions), shape=shape,
                      face_width=0.0 if shape == "point" else draw(st.floats(0.005, 0.05)))
    pose = np.array([draw(st.floats(-0.2, 0.2)), draw(st.floats(-0.2, 0.2)), draw(angles)])
    psi = draw(angles)
    rs = velocity_ratios(body, pose, striker, psi)
    if rs.empty:  # pick a pushable direction instead: along an inward normal
        psi = pose[2] + math.pi / 2 * draw(st.integers(0, 3))
        rs = velocity_ratios(body, pose, striker, psi)
    lo, hi = draw(st.sampled_from(rs.intervals))
    k = lo + (hi - lo) * draw(st.floats(1e-6, 1 - 1e-6))  # (the very ends are vertices: see nearest_twist)
    speed = draw(st.floats(0.05, 1.0))
    return body, striker, pose, speed * np.array([math.cos(psi), math.sin(psi)]), k * speed


@settings(max_examples=80, deadline=None)
@given(twist_cases())
def test_inverse_impact_round_trip(case):
    body, striker, pose, v0, w0 = case
    sol = inverse_impact(body, pose, striker, v0, w0)
    imp = impact_on_body(body, pose, sol.contact.point, sol.normal, sol.speed * sol.approach, striker)
    scale = np.hypot(*v0)
    np.testing.assert_allclose(imp.object_velocity, v0, atol=1e-9 * scale)
    assert imp.object_omega == pytest.approx(w0, abs=1e-9 * scale / math.sqrt(body.inertia / body.mass))
    assert sol.approach @ sol.normal > 0
    assert imp.mode is sol.mode


def test_inverse_impact_outside_the_cone_names_the_nearest():
    body = _disk_body()
    s = Striker(mu=0.3, restitution=0.5)
    limit = disk_ratio_limit(0.05, 0.05**2 / 2, 0.3)
    with pytest.raises(ImpactInfeasible, match="nearest producible") as info:
        inverse_impact(body, (0, 0, 0), s, [0.3, 0.0], 1.2 * limit * 0.3)
    nv, nw = info.value.nearest
    np.testing.assert_allclose(nv, [0.3, 0.0])
    assert nw == pytest.approx(limit * 0.3, rel=1e-8)
    sol = inverse_impact(body, (0, 0, 0), s, nv, nw)  # the nearest is producible: at the cone edge
    assert sol.mode in (ImpactMode.SLIDING, ImpactMode.SLIDING_THEN_STICKING)
    assert abs(sol.impact.impulse_contact[1]) == pytest.approx(0.3 * sol.impact.impulse_contact[0], rel=1e-7)
    with pytest.raises(InfeasibleError, match="without moving"):
        inverse_impact(body, (0, 0, 0), s, [0.0, 0.0], 1.0)


def test_inverse_impact_direction_a_point_cannot_push():
    body = _square_body()
    s = Striker(mu=0.3, restitution=0.5)
    with pytest.raises(ImpactInfeasible) as info:
        inverse_impact(body, (0, 0, 0), s, [0.2, 0.2], 0.0)
    nv, nw = info.value.nearest  # the nearest pushable direction: the edge of a side's cone
    edge = math.degrees(math.atan(0.3))
    got = math.degrees(math.atan2(nv[1], nv[0]))
    assert min(abs(got - edge), abs(got - (90 - edge))) < 1e-6
    assert np.hypot(*nv) == pytest.approx(np.hypot(0.2, 0.2))
    inverse_impact(body, (0, 0, 0), s, nv, nw)


def test_flat_face_on_a_vertex():
    """A flat face on a square's corner: the face normal is chosen so the impulse runs along v0."""
    body = _square_body()
    s = Striker(mu=0.4, restitution=0.3, shape="flat", face_width=0.02)
    corner = to_world((0, 0, 0), [-0.03, -0.03])
    e = np.array([math.cos(0.5), math.sin(0.5)])
    w0 = (corner[0] * e[1] - corner[1] * e[0]) * body.mass / body.inertia * 0.3  # line through the corner
    sol = inverse_impact(body, (0, 0, 0), s, 0.3 * e, w0)
    assert sol.kind is ContactKind.FACE
    np.testing.assert_allclose(sol.contact.point, corner, atol=1e-12)
    np.testing.assert_allclose(sol.impact.object_velocity, 0.3 * e, atol=1e-10)


@pytest.mark.parametrize("m,mu,e,k", [(math.inf, 0.3, 0.5, 6.0), (0.1, 0.5, 0.2, -9.0),
                                     (0.05, 1.0, 0.9, 20.0)])
def test_inverse_impact_on_a_disk_in_closed_form(m, mu, e, k):
    """Disk: the line of action is offset d = rho^2 k; inside the cone the contact ends stuck, so
    p_n = (1 + e) u_n / K_nn and p_t = u_t / K_tt give the approach in closed form."""
    R, M = 0.05, 0.2
    body = _disk_body(R, M)
    rho2 = R * R / 2
    s = Striker(mass=m, mu=mu, restitution=e)
    v = 0.4
    sol = inverse_impact(body, (0, 0, 0), s, [v, 0.0], k * v)
    d = rho2 * k
    np.testing.assert_allclose(sol.contact.point, [-math.sqrt(R * R - d * d), -d], atol=1e-14)
    delta = math.asin(d / R)  # impulse angle from the (radial) normal
    assert math.tan(abs(delta)) < mu
    a = 1 / M + (0 if math.isinf(m) else 1 / m)
    P = M * v
    pn, pt = P * math.cos(delta), P * math.sin(delta)  # (t = z x n: signs follow the normal's frame)
    un, ut = pn * a / (1 + e), abs(pt) * (a + R * R / body.inertia)
    assert sol.speed == pytest.approx(math.hypot(un, ut), rel=1e-10)
    assert abs(sol.incidence) == pytest.approx(math.atan2(ut, un), rel=1e-9)
    assert sol.mode is ImpactMode.SLIDING_THEN_STICKING


def test_decoupled_closed_form_is_rouths_path_for_a_diagonal_contact_mass():
    """K_nt = 0 (a normal through the centre of mass): the closed form of Routh's method, its mode
    and its derivative in u agree with the step-by-step path (and with central differences)."""
    from taptraj.model.impact import routh_impulse_decoupled

    rng = np.random.default_rng(3)
    modes = set()
    for _ in range(300):
        kn, kt = rng.uniform(1, 10), rng.uniform(1, 40)
        u = np.array([rng.uniform(0.05, 2), rng.normal()])
        mu, e = rng.uniform(0, 1.5), rng.uniform(0, 1)
        P, J, sticking = routh_impulse_decoupled(kn, kt, u, mu, e)
        ref = routh_impulse(np.diag([kn, kt]), u, mu, e)
        np.testing.assert_allclose(P, ref.impulse, rtol=1e-12, atol=1e-15)
        assert sticking == (ref.mode in (ImpactMode.STICKING, ImpactMode.SLIDING_THEN_STICKING)) or \
            ref.mode is ImpactMode.FRICTIONLESS
        modes.add(sticking)
        h = 1e-7
        for j in range(2):
            du = np.zeros(2)
            du[j] = h
            lo, hi = routh_impulse(np.diag([kn, kt]), u - du, mu, e), routh_impulse(np.diag([kn, kt]), u + du, mu, e)
            if lo.mode is hi.mode is ref.mode:  # (not across a change of mode)
                np.testing.assert_allclose(J[:, j], (hi.impulse - lo.impulse) / (2 * h), rtol=1e-6, atol=1e-8)
    assert modes == {True, False}
