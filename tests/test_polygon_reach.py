"""The reachable set of a polygon (:mod:`taptraj.inverse.polygon_reach`) against the forward model,
and the two-tap plans built on it (:mod:`taptraj.planners.polygon`) against sampled errors and
the closed loop.

The set is checked with taps fired through the forward model (first contact, Routh's impact, the
polygon's own slide), not with the intervals' formula: every tap that strikes a modelled contact
(an edge, clear of its vertices, the impulse inside the inset cone) must lie in the set, and its
slide must turn as the set's turn map says.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from taptraj.geometry import edge_normals, wrap_angle
from taptraj.inverse.polygon_reach import CONE_INSET, FLUSH_CLEARANCE, VERTEX_CLEARANCE, polygon_reach
from taptraj.model.device import Command, first_contact
from taptraj.model.impact import impact_on_body, planar_impact
from taptraj.model.shapes import com_pose
from taptraj.problem import load_problem
from taptraj.errors import InfeasibleError

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
POLYGONS = ["square_positioning.yaml"]


def _modelled_contact(body, pose, point, impulse, half_angle):
    """The edge index if ``point`` lies on an edge at least the clearance from its vertices and
    ``impulse`` is inside the inset cone of that edge, else None (world frame in)."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    q = np.array([[c, s], [-s, c]]) @ (np.asarray(point) - pose[:2])  # body frame, from the footprint centre
    v = np.asarray(body.footprint.vertices, float)
    w = np.roll(v, -1, axis=0)
    inward = -edge_normals(v)
    for i in range(len(v)):
        e = w[i] - v[i]
        t = float((q - v[i]) @ e / (e @ e))
        off = abs(float(e[0] * (q - v[i])[1] - e[1] * (q - v[i])[0])) / np.hypot(*e)
        if off < 1e-9 and VERTEX_CLEARANCE <= t <= 1 - VERTEX_CLEARANCE:
            rel = math.atan2(impulse[1], impulse[0]) - pose[2]
            if abs(wrap_angle(rel - math.atan2(inward[i, 1], inward[i, 0]))) <= (1 - CONE_INSET) * half_angle:
                return i
    return None


@pytest.mark.parametrize("name", POLYGONS)
def test_fired_taps_land_in_the_reachable_set(name):
    p = load_problem(PROBLEMS / name)
    body, dev = p.slider.body, p.device
    reach = polygon_reach(p.slider, dev)
    rng = np.random.default_rng(1)
    size = body.footprint.size
    hits, slid, flush = 0, 0, 0
    for k in range(400):
        pose = np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)])
        h = rng.uniform(-math.pi, math.pi)
        if k % 8 == 0:  # every eighth nearly flush with an edge the striker faces
            normals = pose[2] + reach.normal
            h = float(normals[np.argmin(np.abs(wrap_angle(normals - h)))]) + rng.uniform(-2, 2) * FLUSH_CLEARANCE
        u = np.array([math.cos(h), math.sin(h)])
        side = np.array([-u[1], u[0]])
        start = -(size + dev.standoff) * u + rng.uniform(-0.9, 0.9) * size * side
        cmd = Command(np.array([*start, h]), 0.3)
        try:
            contact = first_contact(p.slider, dev, cmd, pose)
        except InfeasibleError:
            continue
        imp = impact_on_body(body, pose, contact.point, contact.normal, cmd.velocity, dev.striker)
        edge = _modelled_contact(body, pose, contact.point, imp.impulse, dev.striker.half_angle)
        if edge is None:
            continue
        v0, om = imp.object_velocity, imp.object_omega
        rel = math.atan2(v0[1], v0[0]) - pose[2]
        ratio = om / math.hypot(*v0)
        # the face's approach from the struck edge's normal: near flush the set leaves the tap out
        beta = abs(wrap_angle(h - math.atan2(contact.normal[1], contact.normal[0])))
        if beta < 0.9 * FLUSH_CLEARANCE:
            flush += 1
            assert reach.slack([rel], [ratio])[0] < 0
            continue
        if beta < 1.1 * FLUSH_CLEARANCE:  # at the band's edge: its table is interpolated
            continue
        hits += 1
        assert reach.slack([rel], [ratio])[0] >= -1e-9
        lo, hi = reach.intervals([rel])
        assert lo[0, edge] - 1e-9 <= ratio <= hi[0, edge] + 1e-9
        if slid < 6:  # the polygon's own slide turns it as the turn map says (the map's approximation)
            slid += 1
            from taptraj.model.sliding import slide
            rest = slide(p.slider, v0, om, pose, rtol=1e-9).final_pose
            d = com_pose(body, rest) - com_pose(body, pose)
            along = float(d[:2] @ (v0 / math.hypot(*v0)))
            assert d[2] / along == pytest.approx(float(reach.turn(ratio)), rel=2e-2, abs=1e-3)
    assert hits >= 30  # enough of the random taps struck a modelled contact
    assert flush >= 5  # and enough nearly flush


def test_the_cone_boundary_is_the_sliding_impulse():
    """A striker sliding along an edge delivers its impulse on the friction cone's edge, atan(mu)
    from the normal; the set holds the angles up to (1 - CONE_INSET) of that, and none beyond."""
    p = load_problem(PROBLEMS / "square_positioning.yaml")
    body, striker = p.slider.body, p.device.striker
    reach = polygon_reach(p.slider, p.device)
    r = np.array([-body.footprint.size / math.sqrt(2) * 0.7, 0.0])  # on the edge x = -side/2
    r[0] = float(np.min(np.asarray(body.footprint.vertices)[:, 0]))
    n = np.array([1.0, 0.0])  # inward normal of that edge
    approach = np.array([math.cos(1.2), math.sin(1.2)])  # far outside the cone: the striker slides
    P = planar_impact(body.mass, body.inertia, r, n, approach, striker).impulse
    angle = math.atan2(P[1], P[0])
    assert angle == pytest.approx(striker.half_angle, rel=1e-9)
    edge = int(np.argmin(np.abs(wrap_angle(reach.normal - 0.0))))
    inside = reach.intervals([(1 - CONE_INSET) * angle * 0.999])[0][0, edge]
    beyond = reach.intervals([(1 - CONE_INSET) * angle * 1.001])[0][0, edge]
    assert np.isfinite(inside) and np.isnan(beyond)


def test_turn_map_inverts():
    p = load_problem(PROBLEMS / "square_positioning.yaml")
    reach = polygon_reach(p.slider, p.device)
    k = np.linspace(-40, 40, 9)
    np.testing.assert_allclose(reach.ratio_for(reach.turn(k)), k, atol=1e-6)
    assert np.isnan(reach.ratio_for([2 * reach.turn_grid[-1]])[0])


@pytest.mark.parametrize("kind", ["exact", "conservative"])
def test_square_two_tap_plans_from_corner_headings(kind):
    """From headings where no edge's cone holds the direction to the goal (the cone along it is
    one ratio per side), a two-tap plan exists: its first tap pushes in another direction."""
    from taptraj.solving import policy

    p = load_problem(PROBLEMS / "square_positioning.yaml")
    pol = policy(p, kind)
    goal = p.goal
    reach = pol.model.two_taps.reach
    for heading in np.radians([15.0, 45.0, 105.0]):
        pose = np.array([goal[0] - 0.004, goal[1] - 0.004, goal[2] - heading])  # direction 45 deg to the goal
        tap = pol.step(pose)
        assert tap.expected_taps in (1, 2)
        nxt = pol.step(tap.predicted_pose)
        assert nxt is not None and nxt.expected_taps == 1  # the second tap goes straight to the goal
        assert p.tolerance.holds(nxt.predicted_pose, goal) or pol.step(nxt.predicted_pose) is not None
    assert reach.length_min > 0 and reach.length_max > 0.1


def test_conservative_ellipse_holds_sampled_errors():
    """The conservative subgoal's error ellipse was checked on its boundary; sampled errors inside it
    (uniform in the ellipse) leave the goal one tap away."""
    p = load_problem(PROBLEMS / "square_positioning.yaml")
    from taptraj.solving import policy

    pol = policy(p, "conservative")
    search = pol.model.two_taps
    em = p.error_model
    errors = (em.confidence * em.translation, em.confidence * em.rotation, em.confidence * em.lateral)
    sub = search.subgoal(p.start, p.goal, errors)
    assert sub.expected == 2 and sub.scale >= 1.0
    c, s, g = (com_pose(p.slider.body, np.asarray(q, float)) for q in (p.start, sub.pose, p.goal))
    rng = np.random.default_rng(0)
    a, phi = np.sqrt(rng.uniform(0, 1, 500)), rng.uniform(0, 2 * math.pi, 500)
    e = np.array([math.cos(sub.direction), math.sin(sub.direction)])
    pts = np.tile(s, (500, 1))
    pts[:, :2] += (errors[0] * sub.length * a * np.cos(phi))[:, None] * e
    pts[:, 2] += errors[1] * abs(s[2] - c[2]) * a * np.sin(phi)
    assert np.all(search.tap_slack(pts, g) >= 0.0)


def _random_polygon_problem(rng) -> dict:
    """A convex polygon nobody has seen (5 to 7 vertices, an offset centre of mass), a goal
    10-20 mm away turned 30-70 degrees."""
    n = int(rng.integers(5, 8))
    angles = np.sort(rng.uniform(0, 2 * math.pi, n))
    radii = rng.uniform(0.025, 0.04, n)
    verts = [[float(r * math.cos(a)), float(r * math.sin(a))] for r, a in zip(radii, angles)]
    d, side, turn = rng.uniform(0.01, 0.02), rng.uniform(-0.005, 0.005), math.radians(rng.uniform(30, 70))
    return {"object": {"shape": "polygon", "vertices": verts, "mass": 0.2, "com": [0.003, -0.002],
                       "support": {"kind": "uniform", "resolution": 6}},
            "surface": {"mu": float(rng.uniform(0.25, 0.4))},
            "striker": {"mass": ".inf", "mu": 0.4, "restitution": 0.3, "shape": "flat", "face_width": 0.02,
                        "speed": {"min": 0.01, "max": 3.0}, "standoff": 0.02},
            "goal": [d, side, float(rng.choice([-1, 1]) * turn)],
            "tolerance": {"position": 0.001, "heading": "1deg"}, "max_taps": 6}


def test_an_unseen_polygon_is_planned_and_verified():
    from scipy.spatial import ConvexHull

    from taptraj.problem import problem_from_dict
    from taptraj.solving import solve

    rng = np.random.default_rng(18)
    doc = _random_polygon_problem(rng)
    pts = np.array(doc["object"]["vertices"])
    doc["object"]["vertices"] = pts[ConvexHull(pts).vertices].tolist()  # convex, counter-clockwise
    doc["striker"]["mass"] = float("inf")
    p = problem_from_dict(doc, "unseen")
    for kind in ("exact", "conservative"):
        plan = solve(p, kind)
        assert plan.verified, (kind, plan.message)
        assert p.tolerance.holds(plan.taps[-1].verified_pose, p.goal)


@pytest.mark.parametrize("name", ["square_positioning.yaml", "rectangle_positioning.yaml", "polygon_positioning.yaml",
                                  "hexagon"])
def test_the_outer_one_tap_test_never_excludes_a_fired_tap(name):
    """:func:`one_tap_excluded` against the forward model: taps on random edges (anywhere clear of
    the vertices by the NLP's 2%, impulses anywhere in the friction cone), slid to rest by the
    polygon's own slide; the test must never exclude where such a tap came to rest (to 1e-6 m,
    1e-5 rad), from any heading."""
    from taptraj.inverse.polygon_reach import one_tap_excluded
    from taptraj.model.impulse import impulse_twist
    from taptraj.model.sliding import slide
    from taptraj.problem import problem_from_dict

    if name == "hexagon":  # an unseen shape: a regular hexagon, 30 mm across corners, COM off centre
        a = np.linspace(0, 2 * math.pi, 6, endpoint=False) + 0.3
        doc = {"object": {"shape": "polygon", "vertices": [[0.03 * math.cos(t), 0.03 * math.sin(t)] for t in a],
                          "mass": 0.15, "com": [0.002, 0.001], "support": {"kind": "uniform", "resolution": 3}},
               "surface": {"mu": 0.35}, "striker": {"mass": float("inf"), "mu": 0.5, "restitution": 0.3, "shape": "flat",
                                                    "face_width": 0.02, "speed": {"min": 0.01, "max": 3.0}},
               "start": [0, 0, 0], "goal": [0.01, 0, 0.3], "tolerance": {"position": 0.001, "heading": "1deg"}}
        p = problem_from_dict(doc, "hexagon")
    else:
        p = load_problem(PROBLEMS / name)
    body, dev = p.slider.body, p.device
    V = np.asarray(body.footprint.vertices, float)
    W = np.roll(V, -1, axis=0)
    inward = -edge_normals(V)
    rng = np.random.default_rng(7)
    for _ in range(10):
        j = int(rng.integers(len(V)))
        c, a = rng.uniform(0.02, 0.98), rng.uniform(-1, 1) * dev.striker.half_angle * (1 - 1e-5)
        pose = np.array([rng.uniform(-0.01, 0.01), rng.uniform(-0.01, 0.01), rng.uniform(-math.pi, math.pi)])
        R = np.array([[math.cos(pose[2]), -math.sin(pose[2])], [math.sin(pose[2]), math.cos(pose[2])]])
        r = R @ (V[j] + c * (W[j] - V[j]) - body.com)
        n = math.atan2(inward[j, 1], inward[j, 0]) + pose[2] + a
        P = body.mass * rng.uniform(0.1, 0.5) * np.array([math.cos(n), math.sin(n)])
        vx, vy, w = impulse_twist(body.mass, body.inertia, r, P)
        rest = slide(p.slider, [vx, vy], w, pose, rtol=1e-8).final_pose
        assert not one_tap_excluded(p.slider, dev, pose, rest, (1e-6, 1e-5)), (j, c, a, pose)
    if name in ("square_positioning.yaml", "rectangle_positioning.yaml"):  # and it does exclude: 60 deg in 16 mm
        tol = p.tolerance
        assert one_tap_excluded(p.slider, dev, p.start, p.goal, (tol.position, tol.heading))


def test_the_flush_band_at_an_edge_middle_is_the_sticking_impacts_angle_in_closed_form():
    """At the middle of an edge of a centred square the contact lies on the normal through the
    centre of mass, so the contact mass is diagonal in (normal, tangent): Knn = 1/M + 1/m,
    Ktt = 1/M + a^2/I + 1/m (a the half-side). A strike at angle c from the normal that sticks
    gives the compression impulse (cos c / Knn, sin c / Ktt) per unit speed; Poisson's restitution
    adds e times its normal part, and a stuck contact keeps the tangential one. The band's ends are
    then -/+ atan(tan c Knn / ((1 + e) Ktt)) (worked by hand, not by the Routh integration the
    band is built from)."""
    p = load_problem(PROBLEMS / "square_positioning.yaml")
    body, striker = p.slider.body, p.device.striker
    a = float(np.max(np.abs(np.asarray(body.footprint.vertices, float))))
    knn = 1 / body.mass + 1 / striker.mass
    ktt = 1 / body.mass + a * a / body.inertia + 1 / striker.mass
    edge = math.atan(math.tan(FLUSH_CLEARANCE) * knn / ((1 + striker.restitution) * ktt))
    assert abs(math.tan(FLUSH_CLEARANCE) * knn / ktt) < striker.mu * (1 + striker.restitution)  # it sticks
    band = polygon_reach(p.slider, p.device).flush
    middle = band.shape[-1] // 2  # (an odd count of nodes: the middle one at the edge's middle)
    assert band.shape[-1] % 2 == 1
    for k in range(band.shape[0]):
        assert band[k, :, middle] == pytest.approx([-edge, edge], rel=1e-9, abs=1e-12)
