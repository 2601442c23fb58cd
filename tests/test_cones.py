"""The reachable displacement cone (§3.1): analytic disk bound, boundary, backprojection, two taps."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from taptraj.cli import main
from taptraj.config import slider_from_blocks
from taptraj.errors import InfeasibleError
from taptraj.model.device import TappingDevice
from taptraj.model.impact import Striker
from taptraj.inverse.sliding import InverseSolver
from taptraj.model.sliding import slide
from taptraj.geometry import clip_convex, polygon_area
from taptraj.inverse.cone import ConeMethod, reachable_cone
from taptraj.planners.cones import subgoal_region
from taptraj.planners.single_tap import TapPlanner

ROOT = Path(__file__).resolve().parent.parent
DISK_TAP = str(ROOT / "problems" / "disk_tap.yaml")


@pytest.fixture(scope="module")
def disk():
    s = slider_from_blocks({"shape": "disk", "radius": 0.04, "mass": 0.15}, {"mu": 0.25})
    return InverseSolver(s)


@pytest.mark.parametrize("mu", [0.15, 0.4, 1.0])
def test_disk_half_width_follows_from_the_friction_cone(disk, mu):
    """R omega0/|v0| <= 2 mu / sqrt(1 + mu^2), and the half-width is the slope of that slide."""
    s = disk.slider
    R = 0.04
    device = TappingDevice(Striker(mass=0.2, mu=mu, restitution=0.5, shape="flat", face_width=0.01))
    cone = reachable_cone(s, device, 0.4, table=disk.table)
    assert cone.ratio_limit * R == pytest.approx(2 * mu / math.sqrt(1 + mu * mu), rel=1e-12)
    # independent of the table: a direct slide started at the limiting ratio
    final = slide(s, [1.0, 0.0], cone.ratio_limit).final_pose
    assert cone.half_width == pytest.approx(final[2] / final[0], rel=1e-8)
    for w in cone.wedges:  # symmetric about the x axis, identical for both push directions
        assert w.slope_min == pytest.approx(-cone.half_width, rel=1e-12)
        assert w.slope_max == pytest.approx(cone.half_width, rel=1e-12)


def test_disk_cone_is_the_planners_boundary(disk):
    device = TappingDevice(Striker(mass=0.2, mu=0.4, restitution=0.5))
    cone = reachable_cone(disk.slider, device, table=disk.table)
    planner = TapPlanner(disk.slider, device, solver=disk)
    d = 0.01
    for direction in (0.0, 2.0):
        e = d * np.array([math.cos(direction), math.sin(direction)])
        plan = planner.plan([*e, 0.99 * cone.half_width * d])
        assert np.max(np.abs(plan.error)) < 1e-6
        assert plan.mode in ("sliding", "sliding-then-sticking")
        with pytest.raises(InfeasibleError, match="outside the reachable cone"):
            planner.plan([*e, -1.01 * cone.half_width * d])


def test_backprojection_is_the_reflection(disk):
    device = TappingDevice(Striker(mu=0.3))
    cone = reachable_cone(disk.slider, device, table=disk.table)
    rng = np.random.default_rng(4)
    goal = np.array([0.01, 0.1])
    back = cone.backprojection(goal)
    for _ in range(200):
        q = goal + rng.uniform(-0.02, 0.02) * np.array([1, 0]) + rng.uniform(-0.5, 0.5) * np.array([0, 1])
        # q can reach the goal in one tap exactly when goal - q is a displacement of the cone
        assert back.contains(q) == cone.contains(cone.apex + (goal - q))


def test_two_taps_through_a_subgoal(disk):
    """A goal outside the cone: any state of the subgoal region reaches it in two taps (Fig. 4)."""
    device = TappingDevice(Striker(mass=0.2, mu=0.3, restitution=0.5))
    cone = reachable_cone(disk.slider, device, table=disk.table)
    goal = np.array([0.008, 2.0 * cone.half_width * 0.008])
    assert not cone.contains(goal)
    back = cone.backprojection(goal)
    regions = subgoal_region(cone, back, (-0.01, 0.02, -0.3, 0.6))
    assert regions
    sub = regions[0].mean(axis=0)  # the centroid of a convex region lies inside it
    assert cone.contains(sub) and back.contains(sub)
    planner = TapPlanner(disk.slider, device, solver=disk)
    first = planner.plan([sub[0], 0.0, sub[1]])
    p = first.verified_pose
    second = planner.plan([goal[0] - p[0], -p[1], goal[1] - p[2]], p)
    np.testing.assert_allclose(second.verified_pose, [goal[0], 0.0, goal[1]], atol=1e-6)


def test_square_cone_by_boundary_search():
    s = slider_from_blocks({"shape": "square", "side": 0.05, "mass": 0.15, "support": {"kind": "uniform",
                            "resolution": 5}}, {"mu": 0.35})
    point = TappingDevice(Striker(mu=0.5, restitution=0.4))
    cone = reachable_cone(s, point, 0.0)
    assert cone.method is ConeMethod.FORWARD_SLIDES and len(cone.wedges) == 2
    # along a side the square is symmetric: so is its cone; the extreme ratios hit the corners
    w = cone.wedge(+1)
    assert w.slope_min == pytest.approx(-w.slope_max, rel=1e-6)
    rho2 = s.body.inertia / s.body.mass
    assert w.ratio_max == pytest.approx(0.025 / rho2, rel=1e-12)
    # a point striker cannot push a square along its diagonal (mu < 1); a flat face can, on the corner
    assert not reachable_cone(s, point, math.pi / 4).wedges
    flat = TappingDevice(Striker(mu=0.5, restitution=0.4, shape="flat", face_width=0.02))
    diag = reachable_cone(s, flat, math.pi / 4)
    assert diag.wedges and diag.wedge(+1).slope_min == pytest.approx(diag.wedge(+1).slope_max)


def test_clip_convex():
    a = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert polygon_area(clip_convex(a, a + 0.5)) == pytest.approx(0.25)
    assert polygon_area(clip_convex(a, a[::-1] + [0.5, 0])) == pytest.approx(0.5)
    assert len(clip_convex(a, a + 2)) == 0


def test_cli_cone(tmp_path, capsys):
    import json

    png = tmp_path / "cone.png"
    assert main(["cone", DISK_TAP, "--goal", "0.01", "10deg", "--png", str(png), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out["disk_check"]["R_ratio_limit"] == pytest.approx(out["disk_check"]["analytic_uniform_disk"])
    assert out["goal"]["reachable_in_one_tap"] is False and out["goal"]["subgoal_region"]
    assert out["cone"]["method"] == "table"  # the enum's value: the JSON is plain text
    assert main(["cone", DISK_TAP, "--png", str(png)]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err
    assert main(["cone", DISK_TAP, "--png", str(png), "--force"]) == 0
    assert "half-width" in capsys.readouterr().out


def test_the_cone_study_checks_a_uniform_disk_against_its_closed_form(disk):
    """With or without a goal, a uniform disk's study carries the check: the cone's largest
    R omega0 / |v0| next to 2 mu / sqrt(1 + mu^2) (paper §3.1; striker mu 0.3: 0.5747)."""
    from taptraj.planners.cones import study_cone

    device = TappingDevice(Striker(mass=0.1, mu=0.3, restitution=0.5))
    for goal in (None, [0.01, 0.02]):
        limit, closed_form = study_cone(disk.slider, device, goal=goal).uniform_disk_limit
        assert closed_form == pytest.approx(0.6 / math.sqrt(1.09), rel=1e-12)
        assert limit == pytest.approx(closed_form, rel=2e-3)


def test_the_subgoal_window_frames_apex_and_goal_with_room_for_the_cones():
    """Half the x span on each side, 0.6 of the theta span (at least the cone's width over the x
    span) above and below: apex (0.02 m, 0.1 rad), goal (0.05 m, 0.3 rad), half-width 2 rad/m."""
    from types import SimpleNamespace

    from taptraj.planners.cones import subgoal_window

    cone = SimpleNamespace(apex=np.array([0.02, 0.1]), half_width=2.0)
    assert subgoal_window(cone, np.array([0.05, 0.3])) == pytest.approx((0.005, 0.065, -0.02, 0.42), abs=1e-12)
    wide = SimpleNamespace(apex=np.array([0.02, 0.1]), half_width=10.0)  # the cones' width sets the theta span
    assert subgoal_window(wide, np.array([0.05, 0.11])) == pytest.approx((0.005, 0.065, -0.08, 0.29), abs=1e-12)
