"""The limit surface against physics: closed form vs quadrature, Mason's monotonicity, limits."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.integrate import quad

from taptraj.model.friction import DiskFriction, PointSupportFriction, PolygonFriction, TorqueScaled
from taptraj.model.shapes import rectangle

from cases import disk, ring, square, square_spin_torque
import independent as ind


def disk_wrench_by_quadrature(R, v, w, inner=0.0):
    """Independent evaluation: adaptive quadrature of eq. (1)-(2) in polar coordinates.

    v along +x, spin w > 0; per unit load. The radial integrand is smooth except where the
    instantaneous centre (0, v/w) lies, which is passed to quad as a break point.
    """
    a = v / w

    def element(r, phi):
        ux, uy = v - w * r * math.sin(phi), w * r * math.cos(phi)
        n = math.hypot(ux, uy) or 1e-300
        return ux / n, uy / n

    def ring_integral(r, comp):
        def f(phi):
            ux, uy = element(r, phi)
            if comp == 0:
                return ux
            return r * math.cos(phi) * uy - r * math.sin(phi) * ux

        pts = [math.pi / 2] if abs(r - a) < 1e-12 else None
        return quad(f, 0, 2 * math.pi, points=pts, limit=200, epsabs=1e-13)[0] * r

    area = math.pi * (R**2 - inner**2)
    br = [a] if inner < a < R else None
    fx = quad(lambda r: ring_integral(r, 0), inner, R, points=br, limit=200, epsabs=1e-13)[0] / area
    t = quad(lambda r: ring_integral(r, 1), inner, R, points=br, limit=200, epsabs=1e-13)[0] / area
    return -fx, -t


@pytest.mark.parametrize("ratio", [0.0, 0.05, 0.4, 0.9, 0.999, 1.0, 1.001, 1.5, 3.0, 40.0])
def test_disk_closed_form_matches_quadrature(ratio):
    R = 0.05
    v = 1.0
    w = ratio * v / R if ratio > 0 else 1e-12  # ratio = R omega / v
    law = DiskFriction(R)
    fx, fy, t = law.wrench(v, 0.0, w)
    qf, qt = disk_wrench_by_quadrature(R, v, w)
    assert fy == pytest.approx(0.0, abs=1e-14)
    assert fx == pytest.approx(qf, abs=1e-9)
    assert t == pytest.approx(qt, abs=1e-9 * R)


@pytest.mark.parametrize("ratio", [0.3, 1.2, 1.9, 5.0])
def test_annulus_closed_form_matches_quadrature(ratio):
    R, r = 0.05, 0.03
    w = ratio / R
    fx, _, t = DiskFriction(R, r).wrench(1.0, 0.0, w)
    qf, qt = disk_wrench_by_quadrature(R, 1.0, w, inner=r)
    assert fx == pytest.approx(qf, abs=1e-9)
    assert t == pytest.approx(qt, abs=1e-9 * R)


@pytest.mark.parametrize("inner", [0.0, 0.02], ids=["disk", "annulus"])
def test_disk_law_matches_carlsons_integrals(inner):
    """The one closed form (AGM elliptic integrals, every backend) against a second evaluation in
    Carlson's integrals (tests/independent.py), scalar and vectorised, over many orders of magnitude
    of |v| / (R |omega|), the rim and the series switch included."""
    R = 0.05
    rng = np.random.default_rng(11)
    speed = np.abs(rng.normal(size=4000)) * 0.3 * np.exp(rng.normal(size=4000) * 3)
    spin = np.abs(rng.normal(size=4000)) * 6.0 * np.exp(rng.normal(size=4000) * 3)
    speed = np.concatenate([speed, [0.3, 0.0, 0.3, 0.3, 0.15, 0.6, 0.0]])
    spin = np.concatenate([spin, [0.0, 6.0, 6.0, 6.0 * (1 + 1e-12), 6.0, 6.0, 0.0]])
    f, t = ind.disk_force_torque_carlson(speed, spin, R)
    if inner:
        fi, ti = ind.disk_force_torque_carlson(speed, spin, inner)
        f, t = (R**2 * f - inner**2 * fi) / (R**2 - inner**2), (R**2 * t - inner**2 * ti) / (R**2 - inner**2)
    law = DiskFriction(R, inner)
    fx, _, tz = law.wrench(speed, np.zeros_like(speed), spin)
    assert np.max(np.abs(-fx - f)) < 2e-14 and np.max(np.abs(-tz - t) / R) < 2e-14
    for j in range(0, len(speed), 97):
        sx, _, st_ = law.wrench(float(speed[j]), 0.0, float(spin[j]))
        assert abs(-sx - f[j]) < 2e-14 and abs(-st_ - t[j]) < 2e-14 * R


def test_disk_limits():
    R = 0.05
    law = DiskFriction(R)
    assert law.wrench(0.3, -0.4, 0.0) == pytest.approx((-0.6, 0.8, 0.0), abs=1e-15)
    fx, fy, t = law.wrench(0.0, 0.0, 7.0)
    assert (fx, fy) == (0.0, 0.0) and t == pytest.approx(-2 * R / 3, rel=1e-14)
    assert law.wrench(0.0, 0.0, 0.0) == (0.0, 0.0, 0.0)


def test_square_pure_rotation_torque():
    """The polygon closed form against the square's mean distance from its centre (exact)."""
    sq = square(side=0.06)
    assert isinstance(sq.friction, PolygonFriction)
    t = sq.friction.wrench(0.0, 0.0, 1.0)[2]
    assert -t == pytest.approx(square_spin_torque(0.06), rel=1e-13)


def _triangle_gauss_grid(v, n):
    """Independent quadrature: tensor Gauss-Legendre on the unit square collapsed onto the triangle,
    p = a + xi (b - a) + xi eta (c - b), whose Jacobian is proportional to xi (Duffy)."""
    x, w = np.polynomial.legendre.leggauss(n)
    XI, ETA = np.meshgrid((x + 1) / 2, (x + 1) / 2, indexing="ij")
    W = np.outer(w, w) * XI
    a, b, c = (np.asarray(p, float) for p in v)
    p = a + XI.ravel()[:, None] * (b - a) + (XI * ETA).ravel()[:, None] * (c - b)
    return p, (W / W.sum()).ravel()


@pytest.mark.parametrize("shape", ["rectangle", "triangle"])
def test_polygon_closed_form_matches_independent_quadrature(shape):
    """Where the rotation centre lies outside the polygon the integrand is smooth and a fine Gauss
    grid is exact to rounding; inside, the grid's kink error (~1e-5) bounds the agreement."""
    import independent as ind

    if shape == "rectangle":
        V = np.array([[-0.05, -0.015], [0.05, -0.015], [0.05, 0.015], [-0.05, 0.015]])
        pts, wts = ind.rectangle_grid(0.1, 0.03, 300)
    else:
        V = np.array([[0.0, 0.0], [0.05, 0.0], [0.02, 0.04]])
        V = V - V.mean(axis=0)  # a triangle's centroid is its vertex mean
        pts, wts = _triangle_gauss_grid(V, 300)
    law, grid = PolygonFriction(V), PointSupportFriction(pts, wts)
    assert np.allclose(wts @ pts, 0.0, atol=1e-15)
    rng = np.random.default_rng(11)
    size = np.max(np.hypot(*V.T))
    for _ in range(60):
        tw = rng.normal(size=3) * [1, 1, 30]
        centre = np.hypot(tw[0], tw[1]) / abs(tw[2])  # distance of the rotation centre from the COM
        err = np.max(np.abs(np.array(law.wrench(*tw)) - np.array(grid.wrench(*tw))))
        assert err < (1e-12 if centre > size else 1e-4), (tw, err)


@pytest.mark.parametrize("slider", [disk(), ring(), square()], ids=["disk", "ring", "square"])
def test_mason_monotonicity(slider):
    """|force| decreases and |torque| increases with omega / v (Mason)."""
    law = slider.friction
    for direction in (0.0, 0.4, math.pi / 4):
        c, s = math.cos(direction), math.sin(direction)
        ratios = np.geomspace(1e-3, 1e4, 300) / slider.body.footprint.size
        fx, fy, t = law.wrench(c * np.ones_like(ratios), s * np.ones_like(ratios), ratios)
        f = np.hypot(fx, fy)
        assert np.all(np.diff(f) < 1e-12) and f[0] > 0.99 and f[-1] < 0.01
        assert np.all(np.diff(-t) > -1e-12)


@settings(max_examples=60, deadline=None)
@given(
    vx=st.floats(-2, 2), vy=st.floats(-2, 2), w=st.floats(-60, 60), k=st.floats(0.01, 100),
)
def test_homogeneous_and_dissipative(vx, vy, w, k):
    """The wrench depends on the twist's direction only, and friction always dissipates."""
    if math.hypot(vx, vy) + 0.05 * abs(w) < 1e-6:
        return
    for law in (DiskFriction(0.05), square().friction):
        a = np.array(law.wrench(vx, vy, w))
        b = np.array(law.wrench(k * vx, k * vy, k * w))
        assert np.allclose(a, b, atol=1e-12)
        assert a[0] * vx + a[1] * vy + a[2] * w < 0
        assert math.hypot(a[0], a[1]) <= 1 + 1e-12


def test_closed_form_agrees_with_point_support():
    """The exact disk law and a polar point quadrature of the same support agree (away from the rim)."""
    s = disk()
    pts, wts = s.body.support.points, s.body.support.weights
    approx = PointSupportFriction(pts, wts)
    rng = np.random.default_rng(1)
    for _ in range(20):
        tw = rng.normal(size=3) * [1, 1, 20]
        assert np.allclose(s.friction.wrench(*tw), approx.wrench(*tw), atol=2e-3)


def test_vectorised_equals_scalar():
    law = DiskFriction(0.05, 0.02)
    tw = np.random.default_rng(2).normal(size=(3, 50)) * np.array([[1], [1], [30]])
    vec = np.array(law.wrench(*tw))
    sca = np.array([law.wrench(*tw[:, j]) for j in range(50)]).T
    assert np.allclose(vec, sca, atol=1e-15)


def test_torque_scale_scales_torque_only():
    base = DiskFriction(0.05)
    law = TorqueScaled(base, 2.17)
    a, b = np.array(base.wrench(0.2, 0.1, 5.0)), np.array(law.wrench(0.2, 0.1, 5.0))
    assert np.allclose(b[:2], a[:2]) and b[2] == pytest.approx(2.17 * a[2])
    assert law.axisymmetric and law.homogeneous


def test_casadi_function_matches_numpy_and_finite_differences():
    import casadi as ca

    sq = square(resolution=6)
    fun = sq.friction.casadi_function()
    x = ca.MX.sym("x", 3)
    jac = ca.Function("j", [x], [ca.jacobian(fun(x), x)])
    rng = np.random.default_rng(3)
    for _ in range(5):
        tw = rng.normal(size=3) * [0.5, 0.5, 10]
        assert np.allclose(np.array(fun(tw)).ravel(), sq.friction.wrench(*tw), atol=1e-12)
        J = np.array(jac(tw))
        h = 1e-6
        fd = np.column_stack([
            (np.array(sq.friction.wrench(*(tw + h * e))) - np.array(sq.friction.wrench(*(tw - h * e)))) / (2 * h)
            for e in np.eye(3)
        ])
        assert np.allclose(J, fd, atol=1e-5)
    # the disk's symbolic form is the same closed form (AGM elliptic integrals; tests/test_shared_physics.py)
    dfun = DiskFriction(0.05).casadi_function()
    tw = np.array([0.3, 0.1, 4.0])
    assert np.allclose(np.array(dfun(tw)).ravel(), DiskFriction(0.05).wrench(*tw), rtol=1e-14, atol=1e-15)


def test_offset_com_moves_centre_of_pressure_under_it():
    s = square(com=(0.01, -0.005))
    sup = s.body.support
    assert np.allclose(sup.weights @ sup.points, [0.01, -0.005], atol=1e-12)
    assert np.all(sup.weights >= 0)
    # pure translation: the tilted pressure still gives no torque about the COM
    assert s.friction.wrench(1.0, 0.0, 0.0)[2] == pytest.approx(0.0, abs=1e-12)


def test_rectangle_inertia_and_polygon_moments():
    r = rectangle(0.08, 0.02)
    assert r.area == pytest.approx(0.0016)
    assert r.polar_moment == pytest.approx((0.08**2 + 0.02**2) / 12)


def test_which_laws_have_a_symbolic_form():
    """The closed forms and the weighted points evaluate on CasADi symbols (the NLP and the compiled
    slides use them); load transfer (a numeric root) and heading-dependent anisotropy do not, and
    then slides integrate in Python with the same result."""
    from taptraj.config.objects import slider_from_blocks
    from taptraj.model.effects import Model, effect
    from taptraj.model.timed_slide import _timed_block, slide_in_time

    sl = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    assert DiskFriction(0.05).has_symbolic_form() and TorqueScaled(DiskFriction(0.05), 2.17).has_symbolic_form()
    assert PolygonFriction(np.array(rectangle(0.06, 0.03).vertices)).has_symbolic_form()
    for name, symbolic in (("velocity_friction", True), ("load_transfer", False), ("anisotropic_friction", False)):
        e = effect(name)
        law = e.apply(Model(sl), {}).slider.friction
        assert law.has_symbolic_form() is symbolic, name
        changed = e.apply(Model(sl), {}).slider
        assert (_timed_block(changed) is not None) is symbolic, name
        assert slide_in_time(changed, (0.3, 0.05), 2.0).stop_time > 0
