"""The paper's planners (§3.2) against its geometry, every shipped problem solved and shot, and
problems nobody has seen.

Geometric properties are checked with the reachable cones (:mod:`taptraj.inverse.cone`) and
brute-force grids, not with the ray casting the planners use; plans are checked by the
time-domain verifier, an integration independent of the planners' table.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings, strategies as st

from taptraj.cli import main
from taptraj.plan import PlanStatus
from taptraj.planners.registry import PLANNERS, planner_class
from taptraj.planners.multitap import MultitapPolicy
from taptraj.solving import policy, solve
from taptraj.problem import PlannerKind, load_problem, problem_from_dict

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"
FEASIBLE = sorted(p.name for p in PROBLEMS.glob("*_positioning.yaml"))
INFEASIBLE = sorted(p.name for p in PROBLEMS.glob("*infeasible*.yaml"))
MISMATCH_M, MISMATCH_RAD = 1e-6, 1e-6  # planners' model vs the time-domain verifier


def _inside_polygon(poly: np.ndarray, pts: np.ndarray, tol: float) -> np.ndarray:
    """Points (n, 2) inside the convex polygon (k, 2), either orientation, in units scaled per axis."""
    v, w = poly, np.roll(poly, -1, axis=0)
    cr = (w[:, 0] - v[:, 0])[None] * (pts[:, None, 1] - v[None, :, 1]) - \
         (w[:, 1] - v[:, 1])[None] * (pts[:, None, 0] - v[None, :, 0])
    orient = np.sign(np.sum(v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]))
    return np.all(orient * cr >= -tol, axis=1)


def _ellipse_points(centre, axes, n=64) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.asarray(centre) + np.column_stack([axes[0] * np.cos(a), axes[1] * np.sin(a)])


# --------------------------------------------------------------------------- the paper's geometry
@pytest.mark.parametrize("closest_to", ["current", "goal"])
def test_exact_subgoal_lies_in_both_cones_and_is_the_closest(problems, closest_to):
    """§3.1, Fig. 4: the subgoal is reachable from the start and reaches the goal in one tap; no
    point of that region (slopes inset as the planner keeps them) is nearer, by brute force."""
    p = problems("paper_positioning.yaml")
    p = p.with_planner("exact")
    p = problem_from_dict(yaml.safe_load((PROBLEMS / "paper_positioning.yaml").read_text())
                          | {"planner": {"kind": "exact", "closest_to": closest_to}})
    pol = policy(p)
    tap = pol.step(p.start)
    plane = pol.plane(p.start)
    cone = pol.model.cone(p.start, plane.direction)
    goal = plane.point(p.goal) + [0, plane.heading]
    sub = plane.point(tap.target) + [0, plane.heading]
    assert tap.expected_taps == 2 and not cone.contains(goal)
    assert cone.contains(sub) and cone.backprojection(goal).contains(sub)
    assert tap.predicted_pose == pytest.approx(tap.target, abs=1e-9)  # the command lands on the subgoal
    # brute force over a fine grid of the plane: states in both cones, slopes inset by the planner's margin
    k = cone.half_width * (1 - p.planner.inset)
    x, t = np.meshgrid(np.linspace(-0.05, 0.06, 1101), np.linspace(-0.3, 0.5, 801) + plane.heading)
    dx, dt = x.ravel(), t.ravel() - plane.heading
    ok = (np.abs(dt) <= k * np.abs(dx)) & (np.abs(goal[1] - t.ravel()) <= k * np.abs(goal[0] - dx))
    ref = np.zeros(2) if closest_to == "current" else np.array([goal[0], goal[1] - plane.heading])
    rho = p.slider.rho
    dist = np.hypot(dx[ok] - ref[0], rho * (dt[ok] - ref[1]))
    chosen = math.hypot(sub[0] - ref[0], rho * (sub[1] - plane.heading - ref[1]))
    assert dist.min() <= chosen <= dist.min() * (1 + 2 * p.planner.inset) + 2e-4
    if closest_to == "current":  # too much rotation for the distance: back first, then forward (see exact.py)
        assert sub[0] < 0
    else:
        assert sub[0] > goal[0]


def test_conservative_ellipse_lies_inside_the_subgoal_region(problems):
    """§3.2.2, Fig. 5: the first tap's whole 2-sigma error ellipse inside cone ∩ backprojection."""
    p = problems("paper_positioning.yaml").with_planner("conservative")
    pol = policy(p)
    exact = policy(p, "exact").step(p.start)
    tap = pol.step(p.start)
    plane = pol.plane(p.start)
    cone = pol.model.cone(p.start, plane.direction)
    goal = plane.point(p.goal) + [0, plane.heading]
    sub = plane.point(tap.target)
    em = p.error_model
    axes = [em.confidence * em.translation * abs(sub[0]), em.confidence * em.rotation * abs(sub[1])]
    back = cone.backprojection(goal)
    for q in _ellipse_points(sub + [0, plane.heading], axes):
        assert cone.contains(q) and back.contains(q)
    assert tap.margin > 0
    # the paper's observation: the conservative plan's excursion is larger than the exact one's
    assert abs(sub[0]) > abs(plane.point(exact.target)[0])
    # the degenerate error line (translation 0) fits in a region closer to the start
    line = problem_from_dict(yaml.safe_load((PROBLEMS / "paper_positioning.yaml").read_text())
                             | {"planner": "conservative", "error_model": {"translation": 0.0}})
    assert abs(policy(line).step(p.start).target[0]) <= abs(tap.target[0])


def test_multitap_ellipses_nest(problems):
    """§3.2.3: from every state of cone i, the tap to the centre of cone i - 1 is a tap the cone
    allows and lands with its whole error ellipse inside cone i - 1 (cone 0: the tolerance)."""
    p = problems("paper_positioning.yaml").with_planner("multitap")
    pol = policy(p)
    assert len(pol.cones) - 1 == p.max_taps - 1
    cone = pol.model.cone(p.goal, 0.0)  # the disk's cone, the same everywhere
    em = p.error_model
    rng = np.random.default_rng(3)
    for i in range(1, len(pol.cones)):
        poly, c, target = pol.cones[i], pol.centres[i - 1], pol.cones[i - 1]
        centroid = pol.centres[i]
        states = np.vstack([centroid + 0.999 * (poly - centroid),
                            [centroid + rng.uniform(0, 0.999) * (v - centroid) for v in poly[rng.integers(0, len(poly), 20)]]])
        scale = np.array([1.0, 1.0 / p.slider.rho])  # compare in (x, rho theta)
        for z in states:
            d = c - z
            assert cone.contains([d[0], cone.apex[1] + d[1]])  # a tap one tap can make
            ex = em.confidence * (max(em.translation, em.lateral) if i == 1 else em.translation)
            pts = _ellipse_points(c, [ex * abs(d[0]), em.confidence * em.rotation * abs(d[1])])
            assert np.all(_inside_polygon(target / scale, pts / scale, 1e-9)), (i, z)
        assert centroid[0] < c[0]  # the chain runs away from the goal
        assert abs(centroid[1]) < 1e-9  # symmetric about the goal heading


# --------------------------------------------------------------------------- shipped problems
#: the paper's planners (the NLP kinds have their own tests, tests/test_nlp_planner.py)
PAPER_KINDS = [PlannerKind.EXACT, PlannerKind.CONSERVATIVE, PlannerKind.MULTITAP]


def _applicable(problem):
    return [k for k in PAPER_KINDS if k in PLANNERS and planner_class(k).applies(problem) is None]


@pytest.mark.parametrize("name", FEASIBLE)
def test_every_shipped_problem_solves_and_verifies_with_every_planner_that_applies(problems, name):
    p = problems(name)
    kinds = _applicable(p)
    assert PlannerKind.EXACT in kinds and PlannerKind.CONSERVATIVE in kinds
    for kind in kinds:
        plan = solve(p, kind)
        assert plan.status is PlanStatus.SOLVED and plan.verified, (name, kind, plan.message)
        assert 1 <= len(plan.taps) <= p.max_taps
        assert p.tolerance.holds(plan.final_pose, p.goal)
        for t in plan.taps:
            m = t.mismatch
            assert math.hypot(m[0], m[1]) < MISMATCH_M and abs(m[2]) < MISMATCH_RAD, (name, kind, t.index)
            assert p.device.speed_min <= t.command.speed <= p.device.speed_max
        if p.device.round_to_resolution:  # §3.4: every command on the device's grid
            for t in plan.taps:
                x, y, h = t.command.pose
                for q, step in ((x, 0.015), (y, 0.015), (h, math.radians(10))):
                    assert abs(q / step - round(q / step)) < 1e-9


def test_expected_taps(problems):
    p = problems("paper_positioning.yaml")
    assert [solve(p, k).expected_taps for k in ("exact", "conservative")] == [2, 2]
    multi = solve(p, "multitap")
    assert len(multi.taps) == multi.expected_taps  # nominally executed exactly as planned
    assert [t.extras.cone for t in multi.taps][1:] == list(range(len(multi.taps) - 1, 0, -1))


def test_the_square_drift_is_re_aimed_away(problems):
    from taptraj.planners.tapmodel import TapModel

    p = problems("square_positioning.yaml")
    plan = solve(p, "exact")
    first = plan.taps[0]
    miss = float(np.hypot(*(first.predicted_pose[:2] - first.target[:2])))
    move = first.target - first.pose_before
    d = math.hypot(move[0], move[1])
    # the paper's ignore-normal inverse (§2.1.1) leaves a sideways drift ...
    plain = TapModel.for_problem(p).solver.solve(d, float(move[2]), math.atan2(move[1], move[0]), first.pose_before,
                                                 method="ignore-normal", rtol=1e-8)
    assert abs(plain.lateral_error) > 1e-5
    # ... which the re-aimed tap (its direction turned against the drift) takes out to second order
    assert miss < 0.1 * abs(plain.lateral_error)
    assert plan.verified and len(plan.taps) == 2


def test_robust_nlp_needs_an_axisymmetric_object(problems, capsys):
    p = problems("square_positioning.yaml")
    assert "axisymmetric" in planner_class("robust_nlp").applies(p)
    assert planner_class("multitap").applies(p) is None  # its chain lives in (x, y, theta) for a polygon
    assert main(["solve", str(PROBLEMS / "square_positioning.yaml"), "--planner", "robust_nlp"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "needs an axisymmetric object" in err


@pytest.mark.parametrize("name", INFEASIBLE)
def test_infeasible_problems_fail_cleanly(problems, name, capsys):
    p = problems(name)
    plan = solve(p)
    assert plan.status is PlanStatus.INFEASIBLE and not plan.verified and plan.message
    assert plan.best_pose is not None
    path = str(PROBLEMS / name)
    assert main(["solve", path]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "infeasible" in err and "best reachable pose" in err
    assert "Traceback" not in err
    if name == INFEASIBLE[0]:
        assert main(["solve", path, "--json"]) == 2
        out, err = capsys.readouterr()
        assert json.loads(out)["status"] == "infeasible" and err.count("\n") == 1


# --------------------------------------------------------------------------- feedback
@pytest.mark.parametrize("kind", ["exact", "conservative", "multitap"])
def test_the_policies_are_feedback_laws(problems, kind):
    """Taps executed with errors drawn from the error model: re-planning from where the object
    really is still reaches the goal (20 trials)."""
    p = problems("paper_positioning.yaml")
    pol = policy(p, kind)
    em = p.error_model
    rng = np.random.default_rng(11)
    taps = []
    for _ in range(20):
        pose = p.start
        for n in range(30):
            tap = pol.step(pose, n)
            if tap is None:
                break
            d = tap.predicted_pose - pose
            along = np.array([d[0], d[1]])
            e = rng.normal(size=3) * [em.translation, em.rotation, 0.02]
            pose = pose + [*(along * (1 + e[0]) + e[2] * np.hypot(*along) * np.array([-d[1], d[0]]) /
                             max(np.hypot(*along), 1e-12)), d[2] * (1 + e[1])]
        assert p.tolerance.holds(pose, p.goal), (kind, n)
        taps.append(n)
    assert np.mean(taps) < 10


# --------------------------------------------------------------------------- the verifier
def test_a_broken_plan_fails_verification_at_the_tap_that_broke_it(problems):
    from dataclasses import replace

    from taptraj.model.device import Command
    from taptraj.verify import verify

    p = problems("paper_positioning.yaml")
    nominal = policy(p, "exact").plan()
    assert nominal.status is PlanStatus.UNVERIFIED and nominal.final_pose is not None
    t = nominal.taps[0]
    faster = replace(t, command=Command(t.command.pose, 1.3 * t.command.speed))
    bad = verify(p, replace(nominal, taps=(faster, *nominal.taps[1:])))
    assert bad.status is PlanStatus.VERIFICATION_FAILED and bad.broken_tap == 0 and not bad.verified
    assert "verification failed" in bad.message and "tap 0" in bad.message
    away = replace(nominal.taps[1], command=Command(nominal.taps[1].command.pose + [0.0, 0.2, 0.0], 0.5))
    missed = verify(p, replace(nominal, taps=(nominal.taps[0], away)))
    assert missed.broken_tap == 1 and "misses the object" in missed.message
    assert missed.taps[1].verified_pose is None and missed.taps[0].verified_pose is not None


# --------------------------------------------------------------------------- unseen problems
def _random_problem(rng, i: int) -> dict:
    disk = rng.random() < 0.75
    if disk:
        obj = {"shape": "disk", "radius": float(rng.uniform(0.02, 0.08)), "mass": float(rng.uniform(0.05, 0.8))}
    else:
        obj = {"shape": "rectangle", "length": float(rng.uniform(0.03, 0.08)),
               "width": float(rng.uniform(0.03, 0.08)), "mass": float(rng.uniform(0.05, 0.5)),
               "support": {"kind": "uniform", "resolution": 6}}
    flat = not disk or rng.random() < 0.3
    striker = {"mass": float(rng.choice([0.05, 0.3, 1.0])), "mu": float(rng.uniform(0.1, 0.6)),
               "restitution": float(rng.uniform(0.2, 0.9)), "shape": "flat" if flat else "point",
               "speed": [0.005, 4.0], "standoff": float(rng.uniform(0.01, 0.04))}
    if flat:
        striker["face_width"] = float(rng.uniform(0.005, 0.02))
    start = [float(q) for q in rng.uniform(-0.05, 0.05, 2)] + [f"{rng.uniform(-180, 180):.1f}deg"]
    d, a = rng.uniform(0.005, 0.03), rng.uniform(0.3, 3.0) * math.radians(15) * rng.choice([-1, 1])
    ang = rng.uniform(-math.pi, math.pi)
    goal = [start[0] + d * math.cos(ang), start[1] + d * math.sin(ang), f"{float(start[2][:-3]) + math.degrees(a):.2f}deg"]
    return {"object": obj, "surface": {"mu": float(rng.uniform(0.15, 0.6)),
                                       "torque_scale": float(rng.choice([1.0, 2.17]))},
            "striker": striker, "start": start, "goal": goal,
            "tolerance": {"position": float(rng.uniform(0.0005, 0.002)), "heading": f"{rng.uniform(0.5, 2):.2f}deg"},
            "max_taps": 10, "planner": {"kind": "exact"}}


def test_unseen_problems_written_to_the_schema_solve_and_verify(tmp_path):
    rng = np.random.default_rng(2026)
    for i in range(6):
        path = tmp_path / f"unseen_{i}.yaml"
        path.write_text(yaml.safe_dump(_random_problem(rng, i)))
        p = load_problem(path)
        for kind in _applicable(p):
            plan = solve(p, kind)
            assert plan.status is PlanStatus.SOLVED, (path.read_text(), kind, plan.message)
            assert p.tolerance.holds(plan.final_pose, p.goal)


# --------------------------------------------------------------------------- the command line
def test_cli_json_has_the_issue_shape(capsys):
    assert main(["solve", str(PROBLEMS / "paper_positioning.yaml"), "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert {"status", "verified", "planner", "taps", "final_pose", "goal_error", "solve_time_s",
            "verify_time_s"} <= set(r)
    assert r["status"] == "solved" and r["verified"] is True and r["planner"] == "exact"
    tap = r["taps"][0]
    assert len(tap["command"]["pose"]) == 3 and tap["command"]["speed"] > 0
    assert len(tap["twist"]["v0"]) == 2 and isinstance(tap["twist"]["omega0"], float)
    assert len(tap["contact"]) == 2 and len(tap["predicted_pose"]) == 3 and len(tap["verified_pose"]) == 3
    assert set(r["goal_error"]) == {"position", "heading"} and r["goal_error"]["position"] < 1e-3
    # the twist is the object's right after the impact: |v0| and the contact fit the disk
    goal = r["final_pose"]
    assert goal == pytest.approx([0.01, 0.0, math.radians(10)], abs=1e-9)


def test_cli_table(capsys):
    assert main(["solve", str(PROBLEMS / "paper_positioning.yaml"), "--planner", "conservative"]) == 0
    out = capsys.readouterr().out
    assert "solved: 2 tap(s) (expected 2)" in out and "verify" in out and out.count("\n") == 7


def test_cli_recording_holds_the_plan(tmp_path, capsys):
    from test_viz import read, verify as verify_rrd

    from taptraj.viz import schema

    for kind, expect in (("exact", ["cspace/sets/subgoals_0", "cspace/cones/goal_pos_x"]),
                         ("conservative", ["cspace/sets/ellipse"]),
                         ("multitap", ["cspace/plan/multitap/cones/1", "cspace/sets/ellipse"])):
        path = tmp_path / f"{kind}.rrd"
        assert main(["solve", str(PROBLEMS / "paper_positioning.yaml"), "--planner", kind, "--rrd", str(path)]) == 0
        capsys.readouterr()
        verify_rrd(path)
        rows = read(path)
        logged = {e for e in rows if not e.startswith("__")}
        assert not [e for e in logged if schema.entity_for(e) is None]
        n = 2 if kind != "multitap" else 4
        for e in [f"world/plan/{kind}/path", f"cspace/plan/{kind}/path", f"world/plan/{kind}/subgoals",
                  f"plan/{kind}/summary", "cspace/cones/reach_pos_x", "world/goal", *expect]:
            assert e in logged, (kind, e)
        assert rows[f"world/plan/{kind}/path"].temporal == n  # grown tap by tap, as planned
        for k in range(n):  # the verified taps: device, contact, impulse, friction cone, slide
            for part in ("device", "contact", "impulse", "friction_cone", "path", "rest"):
                assert rows[schema.tap_part(k, part)].temporal == 1, (kind, k, part)
        assert rows[schema.OBJECT].temporal > 10


# --------------------------------------------------------------------------- fallbacks, rounding, docs
def test_policies_fall_back_to_the_exact_tap_when_their_margins_cannot_be_met():
    doc = yaml.safe_load((PROBLEMS / "paper_positioning.yaml").read_text())
    short = problem_from_dict(doc | {"planner": {"kind": "multitap", "cones": 1}})  # too short a chain to enter
    plan = solve(short)
    assert plan.verified and plan.taps[0].extras.fallback == "exact"
    wide = problem_from_dict(doc | {"planner": "conservative",
                                    "error_model": {"translation": 0.5, "rotation": 0.9, "confidence": 3}},
                             "wide.yaml")
    plan = solve(wide)
    first = plan.taps[0]
    assert plan.verified and first.extras.fallback == "exact" and first.margin < 0  # says it does not fit


def test_rounding_takes_a_grid_neighbour_when_the_nearest_grid_pose_misses(problems):
    from taptraj.errors import InfeasibleError
    from taptraj.model.device import Command, round_command

    p = problems("precision_positioning.yaml")
    pol = policy(p, "exact")
    model = pol.model
    # 2 mm behind the disk's edge: its nearest grid pose (x = -45 mm) starts inside the disk
    cmd = Command(np.array([-0.052, 0.0, 0.0]), 0.3)
    with pytest.raises(InfeasibleError, match="overlapping"):
        model.predict(round_command(cmd, p.device), p.start)
    target = model.predict(cmd, p.start).final_pose
    got = model.rounded(cmd, p.start, target)
    dx = p.device.position_resolution
    assert all(abs(q / dx - round(q / dx)) < 1e-9 for q in got.command.pose[:2])
    assert got.command.pose[0] == pytest.approx(-0.06)  # the neighbour outside the object
    assert np.hypot(*(got.final_pose[:2] - target[:2])) < 0.01


@pytest.mark.parametrize("module", ["taptraj.problem", "taptraj.planners.exact", "taptraj.planners.conservative",
                                    "taptraj.planners.multitap", "taptraj.solving"])
def test_docstring_examples_run(module, monkeypatch):
    import doctest
    import importlib

    monkeypatch.chdir(ROOT)
    result = doctest.testmod(importlib.import_module(module))
    assert result.attempted > 0 and result.failed == 0


def test_a_pure_rotation_is_an_away_and_back_pair(problems):
    """A goal straight above the start in the plane lies outside every cone (see cspace.py)."""
    paper = problems("paper_positioning.yaml")
    doc = yaml.safe_load((PROBLEMS / "paper_positioning.yaml").read_text())
    p = problem_from_dict(doc | {"goal": [0.0, 0.0, "-20deg"]})
    plan = solve(p, "exact")
    assert plan.verified and len(plan.taps) == 2
    away = plan.taps[0].predicted_pose
    assert np.hypot(*away[:2]) > 1e-3  # the first tap leaves the goal position ...
    assert np.hypot(*plan.final_pose[:2]) < p.tolerance.position  # ... and the second comes back
    there = problem_from_dict(doc | {"goal": [0.0003, 0.0, "0.5deg"]})
    assert solve(there).taps == () and solve(there).verified  # already within the tolerance


@settings(max_examples=40, deadline=None)
@given(d=st.floats(0.0005, 0.05), alpha=st.floats(-1.2, 1.2), psi=st.floats(-math.pi, math.pi),
       kind=st.sampled_from(["exact", "conservative"]))
def test_property_every_first_tap_is_one_the_cones_allow(paper_problem, d, alpha, psi, kind):
    """Any goal: the first tap goes to the goal if the cone holds it, else to a point in both
    the start's cone and the goal's backprojection (the reachable cones, §3.1), and lands there."""
    from dataclasses import replace

    p = replace(paper_problem, goal=np.array([d * math.cos(psi), d * math.sin(psi), alpha])).with_planner(kind)
    pol = policy(p)
    tap = pol.step(p.start)
    if tap is None:
        assert p.tolerance.holds(p.start, p.goal)
        return
    plane = pol.plane(p.start)
    cone = pol.model.cone(p.start, plane.direction)
    goal = plane.point(p.goal) + [0, plane.heading]
    aim = plane.point(tap.target) + [0, plane.heading]
    assert cone.contains(aim)
    if tap.expected_taps == 2:
        assert cone.backprojection(goal).contains(aim)
    else:
        assert aim == pytest.approx(goal, abs=1e-12)
    assert tap.predicted_pose == pytest.approx(tap.target, abs=1e-9)


@pytest.fixture(scope="module")
def paper_problem():
    return load_problem(PROBLEMS / "paper_positioning.yaml")


def test_the_warm_started_inverse_impact_is_the_grid_search(paper_problem):
    """The fan's stored approach angles only bracket the root: the strike is the same."""
    from taptraj.inverse.impact import inverse_impact

    p = paper_problem
    fan, _ = policy(p).model.fan(p.start, 0.0)
    rng = np.random.default_rng(5)
    for ratio in rng.uniform(fan.ratio.min(), fan.ratio.max(), 6):
        v0 = 0.3 * np.array([math.cos(1.0), math.sin(1.0)])
        order = np.argsort(fan.ratio)
        guess = float(np.interp(ratio, fan.ratio[order], fan.incidence[order]))
        a = inverse_impact(p.slider.body, p.start, p.device.striker, v0, 0.3 * ratio)
        b = inverse_impact(p.slider.body, p.start, p.device.striker, v0, 0.3 * ratio, incidence_guess=guess)
        assert b.incidence == pytest.approx(a.incidence, abs=1e-12) and b.speed == pytest.approx(a.speed, rel=1e-12)
        assert b.impulse == pytest.approx(a.impulse, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("name", ["paper_positioning.yaml", "precision_positioning.yaml"])
def test_the_fan_started_from_its_neighbours_is_the_grid_search(name, monkeypatch):
    """Each ray's root search starts where its two neighbours' approach angles point: the fan is
    the one a grid search per ray gives."""
    import taptraj.planners.tapmodel as tapmodel
    from taptraj.planners.tapmodel import TapModel

    p = load_problem(PROBLEMS / name)
    model = TapModel(p)
    cone = model.cone(p.start, 0.0)
    fast = model._axisymmetric_fan(cone)
    grid_search = tapmodel.inverse_impact
    monkeypatch.setattr(tapmodel, "inverse_impact",
                        lambda *a, incidence_guess=None: grid_search(*a))
    slow = model._axisymmetric_fan(cone)
    for field in ("sign", "slope", "ratio"):
        np.testing.assert_array_equal(getattr(fast, field), getattr(slow, field))
    np.testing.assert_allclose(fast.incidence, slow.incidence, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.length_min, slow.length_min, rtol=1e-12)
    np.testing.assert_allclose(fast.length_max, slow.length_max, rtol=1e-12)


def test_polygon_policies_fall_back_to_the_exact_tap_and_refuse_a_goal_out_of_reach():
    """On the square: an error model so wide that no ellipse fits any subgoal makes the conservative
    policy take the exact two-tap subgoal (saying so, with a negative margin); a goal 3 m away is
    beyond two taps of a 3 m/s striker (v^2 / (2 mu g) = 1.5 m each) and the refusal names its distance."""
    doc = yaml.safe_load((PROBLEMS / "square_positioning.yaml").read_text())
    wide = problem_from_dict(doc | {"planner": "conservative",
                                    "error_model": {"translation": 0.5, "rotation": 0.9, "confidence": 3}},
                             "wide.yaml")
    plan = solve(wide)
    first = plan.taps[0]
    assert plan.verified and first.extras.fallback == "exact" and first.extras.two_tap and first.margin < 0
    assert plan.to_dict()["taps"][0]["extras"]["fallback"] == "exact"
    far = problem_from_dict(doc | {"goal": [3.0, 0.0, "30deg"]}, "far.yaml")
    plan = solve(far)
    assert plan.status is PlanStatus.INFEASIBLE and not plan.taps
    assert plan.message.startswith("no two-tap plan reaches the goal (3000 mm, 30 deg)")


def test_the_polygon_chain_expects_its_cones_taps():
    """The multitap policy on the square: a tap entering cone i of the chain expects 1 + i taps, a
    tap from inside cone i expects i; the last expects one. Where the exact planner expects fewer
    taps than the chain (its two-tap plan from the start against the chain's entry, 1 + 2), the
    policy takes the exact planner's tap (``fallback: exact``)."""
    doc = yaml.safe_load((PROBLEMS / "square_positioning.yaml").read_text())
    problem = problem_from_dict(doc | {"planner": "multitap"}, "chain.yaml")
    plan = solve(problem)
    assert plan.verified and plan.taps[-1].expected_taps == 1
    policy = MultitapPolicy(problem)
    for t in plan.taps:
        chain = policy.polygon.step(t.pose_before)
        if t.extras.fallback == "exact":  # fewer taps than the chain's, or no cone to enter
            assert chain is None or t.expected_taps < chain.expected
        else:
            assert t.expected_taps == chain.expected
            assert t.expected_taps == (1 + t.extras.cone if t.extras.entry else t.extras.cone)
    assert plan.taps[0].extras.fallback == "exact" and plan.taps[0].expected_taps == 2


def test_the_plane_planners_refuse_a_disk_whose_centre_of_mass_is_off_its_centre(tmp_path, capsys):
    """Such a disk is neither axisymmetric (no one reachable cone) nor a polygon (no reach in (x, y, theta)):
    the exact, conservative and multitap planners say so in one line (exit 2) and name the nlp planner,
    which plans it."""
    doc = yaml.safe_load((PROBLEMS / "paper_positioning.yaml").read_text())
    doc["object"]["com"] = [0.004, 0.002]
    p = problem_from_dict(doc, "offset.yaml")
    for kind in ("exact", "conservative", "multitap"):
        why = planner_class(kind).applies(p)
        assert why.startswith(f"the {kind} planner plans axisymmetric objects and polygons") and why.endswith("use nlp")
    assert planner_class("nlp").applies(p) is None
    path = tmp_path / "offset.yaml"
    path.write_text(yaml.safe_dump(doc))
    assert main(["solve", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "planner.kind: the exact planner plans axisymmetric objects" in err
