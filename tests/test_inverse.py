"""The inverse sliding problem: fast table, the paper's subdivision, nonaxisymmetric solvers."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from taptraj.errors import InfeasibleError
from taptraj.inverse.slide_table import SlideTable
from taptraj.inverse.sliding import InverseSolver
from taptraj.inverse.subdivision import inverse_subdivision
from taptraj.model.sliding import slide

from cases import disk, ring, square, translation_distance


@pytest.fixture(scope="module")
def solver():
    return InverseSolver(disk())


@settings(max_examples=30, deadline=None)
@given(d=st.floats(0.001, 0.08), a=st.floats(-1.5, 1.5), direction=st.floats(-math.pi, math.pi))
def test_table_inverse_round_trip(solver, d, a, direction):
    """Inverse then forward through the table returns the request (to interpolation accuracy)."""
    v, w = solver.table.inverse(d, a)
    e = np.array([math.cos(direction), math.sin(direction)])
    p, _ = solver.table.final(v * e, w)
    assert p[:2] == pytest.approx(d * e, abs=1e-9 * max(d, 0.01))
    assert p[2] == pytest.approx(a, abs=1e-9)


@pytest.mark.parametrize("d,a", [(0.01, math.radians(3)), (0.05, 1.0), (0.002, 0.5), (0.08, 0.01)])
def test_inverse_verified_by_integration(solver, d, a):
    sol = solver.solve(d, a, direction=0.4)
    assert np.hypot(*sol.residual[:2]) < 1e-7 * d
    assert abs(sol.residual[2]) < 1e-7 * abs(a)


def test_property_1_edges(solver):
    v, w = solver.table.inverse(0.03, 0.0)
    assert w == 0.0 and translation_distance(v, 0.3) == pytest.approx(0.03, rel=1e-12)
    v, w = solver.table.inverse(0.0, -0.7)
    assert v == pytest.approx(0.0, abs=1e-12) and w < 0
    sub = inverse_subdivision(disk(), 0.03, 0.0)
    assert sub.evaluations == 0 and translation_distance(sub.speed, 0.3) == pytest.approx(0.03)


def test_subdivision_agrees_with_table_to_1e6(solver):
    """The paper's method (using table forward slides, to keep the test fast) and the fast inverse agree."""
    tab = solver.table

    def forward(v, w):
        p, _ = tab.final((v, 0.0), w)
        return p[0], p[2]

    for d, a in [(0.01, math.radians(3)), (0.04, 1.2), (0.005, 0.02), (1.0, 0.5)]:
        r = inverse_subdivision(disk(), d, a, tol=1e-9, forward=forward)
        v, w = tab.inverse(d, a)
        assert r.speed == pytest.approx(v, rel=1e-6)
        assert r.omega0 == pytest.approx(w, rel=1e-6)


def test_subdivision_with_integration():
    """The baseline as in the paper: every corner a full integration (coarse tolerance, fast)."""
    s = ring()
    r = inverse_subdivision(s, 0.02, 0.4, tol=3e-4)
    p = slide(s, (r.speed, 0.0), r.omega0).final_pose
    assert p[0] == pytest.approx(0.02, rel=2e-3) and p[2] == pytest.approx(0.4, rel=2e-3)
    assert r.evaluations > 20


def test_ring_and_torque_scale_tables():
    from taptraj.config import slider_from_blocks

    for s in (ring(), slider_from_blocks({"shape": "disk", "radius": 0.04, "mass": 0.1}, {"mu": 0.2, "torque_scale": 3.64})):
        t = SlideTable(s)
        assert max(t.accuracy.distance, t.accuracy.rotation, t.accuracy.time) < 1e-8
        sol = InverseSolver(s).solve(0.02, 0.3)
        assert np.max(np.abs(sol.residual)) < 1e-9


def test_torque_scale_reduces_rotation():
    from taptraj.config import slider_from_blocks

    plain = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    scaled = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3, "torque_scale": 2.17})
    a, b = slide(plain, (0.3, 0), 8.0), slide(scaled, (0.3, 0), 8.0)
    assert b.displacement[2] < a.displacement[2]


@pytest.fixture(scope="module")
def square_solver():
    return InverseSolver(square(resolution=6))


def test_nonaxisymmetric_ignore_normal_and_full(square_solver):
    d, a, direction = 0.02, 0.4, 0.3
    ign = square_solver.solve(d, a, direction, pose0=(0, 0, 0.2), method="ignore-normal")
    full = square_solver.solve(d, a, direction, pose0=(0, 0, 0.2), method="full")
    e = np.array([math.cos(direction), math.sin(direction)])
    # the paper's approach matches along-track distance and rotation, missing only sideways
    assert (ign.verified_pose[:2] @ e) == pytest.approx(d, rel=1e-8)
    assert ign.verified_pose[2] == pytest.approx(0.2 + a, abs=1e-9)
    assert 1e-9 < abs(ign.lateral_error) < 0.01 * d
    # the full root find removes the lateral miss as well
    assert np.max(np.abs(full.residual)) < 1e-10
    assert full.ignore_normal_lateral_error == pytest.approx(ign.lateral_error, rel=1e-6)
    # the full root find starts from the ignore-normal answer: it counts that search's slides and its own
    assert full.evaluations > ign.evaluations > 0


def test_ignore_normal_started_from_a_nearby_answer(square_solver):
    """The re-aimed move (the tap model's second solve: shorter, turned by the drift) started from
    the first answer reaches the same answer as a cold start, verified by its own slide, in fewer
    trial slides."""
    d, a, direction, pose0 = 0.03, -0.5, 0.7, (0.01, 0.0, 0.3)
    first = square_solver.solve(d, a, direction, pose0, method="ignore-normal", rtol=1e-8)
    drift = first.lateral_error
    along = math.sqrt(d**2 - drift**2)
    turned = direction - math.atan2(drift, along)
    cold = square_solver.solve(along, a, turned, pose0, method="ignore-normal", rtol=1e-8)
    warm = square_solver.solve(along, a, turned, pose0, method="ignore-normal", rtol=1e-8, guess=first)
    assert first.jacobian is not None and first.jacobian.shape == (2, 2)
    np.testing.assert_allclose(warm.v0, cold.v0, rtol=1e-5)
    assert warm.omega0 == pytest.approx(cold.omega0, rel=1e-5)
    e = np.array([math.cos(turned), math.sin(turned)])
    assert (warm.verified_pose[:2] - pose0[:2]) @ e == pytest.approx(along, rel=1e-6)
    assert warm.verified_pose[2] == pytest.approx(pose0[2] + a, abs=1e-6)
    assert warm.evaluations < cold.evaluations


def test_bad_requests(solver):
    with pytest.raises(InfeasibleError):
        solver.solve(-0.01, 0.1)
    with pytest.raises(InfeasibleError):
        InverseSolver(square(resolution=4)).solve(0.01, 0.1, method="table")


def test_property_1_closed_forms():
    from taptraj.inverse.subdivision import pure_rotation_spin, pure_translation_speed

    from cases import disk_spin_angle

    s = disk()
    assert translation_distance(pure_translation_speed(s, 0.02), 0.3) == pytest.approx(0.02, rel=1e-12)
    w = pure_rotation_spin(s, -0.4)
    assert w < 0 and disk_spin_angle(w, 0.05, 0.3) == pytest.approx(0.4, rel=1e-12)
    # and against the integrator, for a square whose spin torque has no simple closed form here
    sq = square()
    w = pure_rotation_spin(sq, 0.7)
    assert slide(sq, (0.0, 0.0), w).displacement[2] == pytest.approx(0.7, rel=1e-9)


@pytest.mark.parametrize("k", [1.0, 2.0, 3.0])
def test_direction_flow_near_translation_is_one_minus_half_the_torque_scale(k):
    """Near pure translation a uniform disk's spin decays like omega'/omega = -(k/2) mu g / v
    (torque (omega/v) M <y^2> = (omega/v) M R^2/4, I = M R^2/2) while v' / v = -mu g / v, so
    phi = rho omega / v obeys d ln(phi)/du = 1 - k/2: translation attracts for k > 2."""
    from taptraj.config import slider_from_blocks
    from taptraj.inverse.slide_table import _direction_rates

    s = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3, "torque_scale": k})
    phi = 1e-4
    assert _direction_rates(s, phi)[0] / phi == pytest.approx(1 - k / 2, abs=1e-6)


def test_table_at_the_degenerate_torque_scale_two():
    """At torque scale 2 pure translation is a degenerate attractor (g ~ phi^3): the table's ODE in
    phi is stiff there (an explicit method did not finish); it must still build and be exact."""
    from taptraj.config import slider_from_blocks

    s = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3, "torque_scale": 2.0})
    t = SlideTable(s)
    assert max(t.accuracy.distance, t.accuracy.rotation, t.accuracy.time) < 1e-8
    sol = InverseSolver(s).solve(0.01, 0.05)
    p = slide(s, sol.v0, sol.omega0).final_pose
    assert p[0] == pytest.approx(0.01, rel=1e-8) and p[2] == pytest.approx(0.05, rel=1e-8)


def test_table_splines_slopes_are_their_derivatives(solver):
    """The Newton polish of the fast inverse uses the splines' slopes: check them by central differences."""
    t = solver.table
    h = 1e-6
    for phi in np.linspace(0.05, 1.5, 13):
        for f in (t._X, t._TH, t._T):
            fd = (f(phi + h) - f(phi - h)) / (2 * h)
            assert f.slope(phi) == pytest.approx(fd, rel=1e-5, abs=1e-9 * abs(f(phi)))


def test_not_a_knot_coefficients_are_scipys():
    """The table's own spline solve against scipy's CubicSpline (not-a-knot), on uneven nodes."""
    from scipy.interpolate import CubicSpline

    from taptraj.inverse.slide_table import not_a_knot_coefficients

    rng = np.random.default_rng(3)
    for n in (4, 5, 9):
        x = np.cumsum(rng.uniform(0.1, 1.0, n))
        y = rng.standard_normal(n)
        assert not_a_knot_coefficients(x, y) == pytest.approx(CubicSpline(x, y).c, rel=1e-9, abs=1e-9)


def test_inverse_slide_json_residual_is_verified_minus_goal(solver):
    d = solver.solve(0.03, 0.4, direction=0.7).to_dict()
    assert d["residual"] == pytest.approx(np.subtract(d["verified_final_pose"], d["goal_pose"]), abs=1e-15)
    assert np.hypot(*d["v0"]) > 0 and d["method"] and d["verified_stop_time"] > 0


def test_ratio_set_nearest_clips_an_inset_inside():
    """Worked by hand: intervals (-1, 1) and (2, 3); a clipped ratio moves ``inset`` of its interval's width in."""
    from taptraj.inverse.ratios import RatioSet

    rs = RatioSet(0.0, ((-1.0, 1.0), (2.0, 3.0)))
    assert rs.nearest(5.0, inset=0.1) == pytest.approx(2.9)
    assert rs.nearest(-5.0, inset=0.1) == pytest.approx(-0.8)
    assert rs.nearest(0.5, inset=0.1) == 0.5 and rs.nearest(1.8) == 2.0
    assert RatioSet(0.0, ()).nearest(1.0) is None


def test_nearest_twist_of_too_much_spin_is_the_disk_limit():
    """A uniform disk struck by a point: the moment arm is at most R sin(atan mu), so the ratio
    omega0 / |v0| is at most 2 mu / (R sqrt(1 + mu^2)) (rho^2 = R^2 / 2); a larger spin is clipped
    to it, ``inset`` of the interval (-L, L)'s width inside; a producible one is kept."""
    from taptraj.inverse.impact import nearest_twist
    from taptraj.model.impact import Striker

    R, mu = 0.05, 0.3
    body, striker = disk(radius=R).body, Striker(mass=0.1, mu=mu, restitution=0.5)
    limit = 2 * mu / (R * math.sqrt(1 + mu * mu))
    for inset in (0.0, 0.05):
        v, w = nearest_twist(body, np.zeros(3), striker, (0.4, 0.0), 1e3, inset=inset)
        assert list(v) == [0.4, 0.0] and w / 0.4 == pytest.approx(limit * (1 - 2 * inset), rel=1e-9)
    v, w = nearest_twist(body, np.zeros(3), striker, (0.0, 0.4), -0.5 * 0.4 * limit)
    assert list(v) == [0.0, 0.4] and w == pytest.approx(-0.5 * 0.4 * limit, rel=1e-12)


def test_inverse_impact_refuses_spin_without_motion():
    from taptraj.inverse.impact import inverse_impact
    from taptraj.model.impact import Striker

    with pytest.raises(InfeasibleError, match=r"cannot start the object spinning without moving it \(\|v0\| = 0\)"):
        inverse_impact(disk().body, np.zeros(3), Striker(mu=0.3), (0.0, 0.0), 2.0)


def test_inverse_impact_of_a_flat_face_on_a_vertex():
    """A line of action through a square's corner, with a flat striker: the face normal must lie in
    the corner's normal cone, and the forward (Routh) impact of that approach at that speed gives
    the wanted twist (P = M v0, r x P = I omega0)."""
    from taptraj.geometry import perp
    from taptraj.inverse.impact import inverse_impact
    from taptraj.model.impact import planar_impact, Striker

    body = square(side=0.06).body
    striker = Striker(mass=0.1, mu=0.3, restitution=0.5, shape="flat", face_width=0.01)
    e, corner, speed = np.array([-math.cos(0.5), -math.sin(0.5)]), np.array([0.03, 0.03]), 0.3
    omega0 = -float(corner @ perp(e)) * body.mass * speed / body.inertia  # the arm that puts the line on the corner
    sol = inverse_impact(body, np.zeros(3), striker, speed * e, omega0)
    assert sol.contact.vertex is not None and sol.contact.point == pytest.approx(corner, abs=1e-12)
    h = sol.approach
    assert h[0] < 0 and h[1] < 0  # between the two edges' inward normals (-1, 0) and (0, -1)
    fwd = planar_impact(body.mass, body.inertia, corner, h, sol.speed * h, striker)
    assert fwd.object_velocity == pytest.approx(speed * e, rel=1e-9)
    assert fwd.object_omega == pytest.approx(omega0, rel=1e-9)
