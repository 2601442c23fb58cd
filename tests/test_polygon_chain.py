"""The multitap chain of a polygon (:mod:`taptraj.planners.polygon_chain`): its linearised
feasibility against re-aimed taps from sampled errors, those taps fired through the forward
model, and the policy in a loop with errors drawn from the error model, on every shipped
polygon and on a hexagon written here (not tuned on).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from taptraj.model.shapes import footprint_pose
from taptraj.planners.multitap import MultitapPolicy
from taptraj.planners.polygon_chain import semi_axes, tap_constraints
from taptraj.plan import PlanStatus
from taptraj.problem import load_problem
from taptraj.solving import solve

from conftest import PROBLEMS

SHAPES = ["square_positioning.yaml", "rectangle_positioning.yaml", "polygon_positioning.yaml"]

HEXAGON = """\
object:
  shape: polygon
  vertices: [[0.03, 0.0], [0.015, 0.026], [-0.015, 0.026], [-0.03, 0.0], [-0.015, -0.026], [0.015, -0.026]]
  mass: 0.15
  support: {kind: uniform, resolution: 8}
surface: {mu: 0.25}
striker: {mass: .inf, mu: 0.5, restitution: 0.3, shape: flat, face_width: 0.02, speed: {min: 0.01, max: 3.0},
          standoff: 0.02}
start: [0.0, 0.0, 10deg]
goal: [-0.012, 0.018, 50deg]
tolerance: {position: 0.001, heading: 1deg}
max_taps: 8
planner: {kind: multitap}
"""


@pytest.fixture(scope="module")
def hexagon(tmp_path_factory):
    path = tmp_path_factory.mktemp("hexagon") / "hexagon.yaml"
    path.write_text(HEXAGON)
    return load_problem(path)


def _problem(name, hexagon):
    return hexagon if name == "hexagon" else load_problem(PROBLEMS / name)


def _boundary(axes, count):
    """``count`` points on the ellipse of semi-axis vectors ``axes`` (3, 3), in and out of the
    position plane."""
    out = []
    for a in np.linspace(0, 2 * math.pi, count, endpoint=False):
        for b in (0.0, 0.8):
            out.append(axes @ np.array([math.cos(a) * math.cos(b), math.sin(a) * math.cos(b), math.sin(b)]))
    return np.array(out)


@pytest.mark.parametrize("name", SHAPES + ["hexagon"])
def test_the_linearised_next_tap_holds_for_errors_on_the_ellipse(name, hexagon):
    """Cone i's centre is reached with the error ellipse of its tap: from every point of that
    ellipse's boundary the next tap, re-aimed at the next centre on the same edge, is feasible
    (its constraints evaluated exactly), and the linearisation's error is second order: a small
    part of the linear term, and about a quarter of it at half the error."""
    pol = MultitapPolicy(_problem(name, hexagon))
    ch = pol.polygon
    assert ch.cones >= 2
    for i in range(2, ch.cones + 1):
        c, prev, nxt = ch.centres[i], ch.centres[i - 1], ch.centres[i - 2]
        axes = semi_axes(c[None], prev, ch.errors)[0]
        assert ch.lands(i - 1, c[None])[0] >= 0  # the chain sized it to fit
        resid = {}
        for scale in (1.0, 0.5):
            d = scale * _boundary(axes, 12)
            g, _ = tap_constraints(ch.reach, prev + d, nxt, np.full(len(d), ch.edges[i - 1]))
            linear = d @ ch.jacobians[i - 1].T
            if scale == 1.0:
                assert np.all(g >= 0), (name, i, g.min())
            resid[scale] = float(np.max(np.abs(g - ch.values[i - 1] - linear)))
            assert resid[scale] <= 0.35 * float(np.max(np.abs(linear))) + 1e-6, (name, i, scale, resid)
        assert resid[0.5] <= 0.4 * resid[1.0] + 1e-4, (name, i, resid)


@pytest.mark.parametrize("name", ["square_positioning.yaml", "polygon_positioning.yaml", "hexagon"])
def test_re_aimed_taps_from_sampled_errors_strike_the_planned_edge(name, hexagon):
    """The same re-aimed taps, from errors drawn from the error model (clipped to the ellipse),
    commanded by the polygon's own inverse and fired through the forward model (first contact,
    Routh's impact, the slide): the device can fire them, the striker meets the edge the chain
    planned, the impulse lies in the friction cone, and the object comes to rest near the next
    centre (within 5% of the tap's length: the turn map's approximation)."""
    p = _problem(name, hexagon)
    pol = MultitapPolicy(p)
    ch = pol.polygon
    body = p.slider.body
    rng = np.random.default_rng(3)
    half = p.device.striker.half_angle
    fired = 0
    for i in range(2, min(ch.cones, 4) + 1):  # the last links of the chain
        prev, nxt = ch.centres[i - 1], ch.centres[i - 2]
        axes = semi_axes(ch.centres[i][None], prev, ch.errors)[0]
        for _ in range(1):
            u = rng.normal(size=3) / p.error_model.confidence  # 1 sigma per axis, the ellipse is at confidence
            u /= max(1.0, float(np.linalg.norm(u)))
            start = footprint_pose(body, prev + axes @ u)
            target = footprint_pose(body, nxt)
            tap = pol.tap_to(0, start, target, 1)
            out = pol.model.predict(tap.command, start)
            normal = out.contact.normal
            rel = math.atan2(normal[1], normal[0]) - start[2]
            assert abs(math.remainder(rel - ch.reach.normal[ch.edges[i - 1]], 2 * math.pi)) < 1e-6, (name, i)
            imp = out.impact.impulse
            angle = math.atan2(normal[0] * imp[1] - normal[1] * imp[0], normal @ imp)
            assert abs(angle) <= half + 1e-9
            length = math.hypot(*(target[:2] - start[:2]))
            assert math.hypot(*(out.final_pose[:2] - target[:2])) <= 0.05 * length, (name, i)
            fired += 1
    assert fired >= 2


@pytest.mark.parametrize("name", SHAPES + ["hexagon"])
def test_multitap_plans_verifies_and_closes_the_loop(name, hexagon):
    """A trial with every tap's move perturbed by the error model (along its travel, across it,
    in rotation) still reaches the goal; the hexagon's nominal plan verifies (the shipped
    problems' do in tests/test_planning.py)."""
    p = _problem(name, hexagon)
    if name == "hexagon":
        plan = solve(p, "multitap")
        assert plan.status is PlanStatus.SOLVED and plan.verified, plan.message
        assert all(t.margin is not None for t in plan.taps if t.extras.fallback is None)
    pol = MultitapPolicy(p)
    em = p.error_model
    rng = np.random.default_rng(5)
    for _ in range(1):
        pose = p.start
        for n in range(2 * p.max_taps):
            tap = pol.step(pose, n)
            if tap is None:
                break
            d = tap.predicted_pose - pose
            e = rng.normal(size=3) * [em.translation, em.rotation, 0.02]
            side = np.array([-d[1], d[0]])
            pose = pose + [*(d[:2] * (1 + e[0]) + e[2] * side), d[2] * (1 + e[1])]
        assert p.tolerance.holds(pose, p.goal), (name, n)
