"""The NLP as a planner of ``taptraj solve`` (kinds ``nlp`` and ``robust_nlp``) and as a feedback
policy, against the paper's planners and their cones, the shooting verifier, and problems
nobody has seen.

Agreement is checked with independent means: the exact two-tap planner's answer (ray casting
through its cones) on unseen problems, the model's reachable cone (forward slides of the
scaling-law table) for what one tap can do, and the time-domain verifier for every plan.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from taptraj.cli import main
from taptraj.nlp import NlpPlanner, NlpStatus, TapSequenceProblem
from taptraj.plan import PlanStatus
from taptraj.planners.nlp import NlpPolicy, RobustNlpPolicy
from taptraj.solving import policy, solve
from taptraj.planners.tapmodel import TapModel
from taptraj.problem import PlannerKind, load_problem, problem_from_dict

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"
POS, HEAD = 1e-6, 1e-5  # collocated vs verified rest poses (m, rad): the target


def _doc(name: str) -> dict:
    return yaml.safe_load((PROBLEMS / name).read_text())


# --------------------------------------------------------------------------- shipped problems
@pytest.mark.parametrize("name, kind", [
    ("paper_positioning.yaml", "nlp"), ("paper_positioning.yaml", "robust_nlp"),
    ("long_positioning.yaml", "nlp"), ("long_positioning.yaml", "robust_nlp"),
    ("precision_positioning.yaml", "nlp"), ("square_positioning.yaml", "nlp"),
    ("rectangle_positioning.yaml", "nlp"), ("polygon_positioning.yaml", "nlp"),
])
def test_every_shipped_problem_solves_and_verifies_with_the_nlp(problems, name, kind):
    p = problems(name)
    plan = solve(p, kind)
    assert plan.status is PlanStatus.SOLVED and plan.verified, plan.message
    assert p.tolerance.holds(plan.final_pose, p.goal)
    info = plan.solver_info
    assert info["ipopt_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level") and info["iterations"] > 0
    assert info["robust"] is (kind == "robust_nlp")
    for t in plan.taps:
        assert p.device.speed_min <= t.command.speed <= p.device.speed_max
        collocated = np.array(t.extras.collocated_pose)
        if t.extras.rounded:  # §3.4: on the grid, and predicted by the planners' model of the rounded command
            x, y, h = t.command.pose
            for q, step in ((x, 0.015), (y, 0.015), (h, math.radians(10))):
                assert abs(q / step - round(q / step)) < 1e-9
            assert np.hypot(*t.mismatch[:2]) < 1e-6 and abs(t.mismatch[2]) < 1e-6
        else:  # the collocated rest pose is the prediction; the verifier's slide agrees to the collocation's accuracy
            assert np.array_equal(t.predicted_pose, collocated)
            assert np.hypot(*t.mismatch[:2]) < POS and abs(t.mismatch[2]) < HEAD, (t.index, t.mismatch)
        if kind == "robust_nlp":  # every ellipse fits: the next tap stays commandable, the last fits the tolerance
            assert t.margin >= -1e-7 and t.extras.nlp_margin["value"] >= -1e-6
    if kind == "nlp" and name == "paper_positioning.yaml":
        assert len(plan.taps) == 2  # as the exact planner: N = 1 lies outside the cone
        assert min(t.margin for t in plan.taps) < 0  # the plain NLP's ellipses do not fit
    if name == "precision_positioning.yaml":
        assert any(t.extras.rounded for t in plan.taps) and len(plan.taps) >= 3
    if name in ("square_positioning.yaml", "rectangle_positioning.yaml"):  # one tap is excluded outright
        assert [s["n_taps"] for s in info["solves"]] == [2]
    if name == "square_positioning.yaml":  # a margin only for what was checked: no cone entry, no margin
        assert all(t.margin is None and "value" not in t.extras.nlp_margin and "speed" in t.extras.nlp_margin
                   for t in plan.taps[:-1])
        assert plan.taps[-1].margin is not None and "position" in plan.taps[-1].extras.nlp_margin


@pytest.mark.parametrize("shape", ["rotated rectangle", "hexagon"])
def test_an_unseen_polygon_is_planned_by_the_nlp_and_verified(problems, shape):
    """Polygons nobody has seen: a 3:2 rectangle started at 37 degrees, and an irregular hexagon;
    the plan verifies and every collocated rest pose agrees with the shooting verifier's to 1e-6 m
    and 1e-5 rad. (Both have the polygon's closed-form limit surface; with an offset centre of
    mass the hexagon's support is weighted points, whose kinks the default mesh does not resolve
    to 1e-5 rad: ``docs/planning.md``.)"""
    doc = _doc("rectangle_positioning.yaml")
    if shape == "rotated rectangle":
        doc["object"].update(length=0.06, width=0.04)
        doc["start"], doc["goal"] = [0.0, 0.0, "37deg"], [0.012, -0.006, "80deg"]
    else:
        a = np.array([0.1, 1.2, 2.0, 3.3, 4.1, 5.2])
        r = np.array([0.032, 0.028, 0.034, 0.030, 0.027, 0.033])
        doc["object"] = {"shape": "polygon", "vertices": np.column_stack([r * np.cos(a), r * np.sin(a)]).tolist(),
                         "mass": 0.15}
        doc["start"], doc["goal"] = [0.0, 0.0, 0.0], [0.015, 0.004, "-40deg"]
    doc.pop("planner", None)
    p = problem_from_dict(doc, shape)
    plan = solve(p, "nlp")
    assert plan.status is PlanStatus.SOLVED and plan.verified, plan.message
    assert p.tolerance.holds(plan.final_pose, p.goal)
    for t in plan.taps:
        assert np.hypot(*t.mismatch[:2]) < POS and abs(t.mismatch[2]) < HEAD, (t.index, t.mismatch)


def test_a_polygon_plan_refines_its_mesh_where_the_collocation_misses_the_shot_slide():
    """docs/planning.md's withheld rectangle (one tap; the default 4 intervals miss the shot slide
    by 2.7e-5 rad): the plan is made again on 8 intervals, and then agrees to 1e-6 m, 1e-5 rad."""
    doc = _doc("rectangle_positioning.yaml")
    doc["object"].update(length=0.07, width=0.035)
    doc["start"], doc["goal"] = [0.01, -0.004, "30deg"], [-0.008, 0.012, "75deg"]
    doc["planner"] = {"kind": "nlp"}
    p = problem_from_dict(doc, "withheld rectangle")
    plan = solve(p, "nlp")
    assert plan.status is PlanStatus.SOLVED and plan.verified, plan.message
    assert plan.solver_info["mesh_intervals"] == 8
    for t in plan.taps:
        assert np.hypot(*t.mismatch[:2]) < POS and abs(t.mismatch[2]) < HEAD, (t.index, t.mismatch)


def test_the_robust_plan_is_longer_and_its_ellipses_fit(problems):
    """§3.2.2-3.2.3 with the NLP: margins cost taps (the multitap chain's trade-off)."""
    p = problems("paper_positioning.yaml")
    plain, robust = solve(p, "nlp"), solve(p, "robust_nlp")
    assert len(robust.taps) > len(plain.taps)
    last = robust.taps[-1]  # its 2-sigma ellipse corners about the collocated rest pose stay in the tolerance
    em = p.error_model
    D = last.predicted_pose - last.pose_before
    d, a = np.hypot(*D[:2]), D[2]
    for s_t in (-1, 1):
        for s_r in (-1, 1):
            corner = last.predicted_pose + [*(em.confidence * em.translation * d * s_t * D[:2] / d),
                                            em.confidence * em.rotation * abs(a) * s_r]
            assert p.tolerance.holds(corner, p.goal)


# --------------------------------------------------------------------------- against the paper's planners
def _unseen(rng) -> dict:
    """A random disk problem written to the schema (the object, striker and task all drawn)."""
    start = [float(q) for q in rng.uniform(-0.05, 0.05, 2)] + [f"{rng.uniform(-180, 180):.1f}deg"]
    d, a = rng.uniform(0.006, 0.03), rng.uniform(0.3, 2.5) * math.radians(12) * rng.choice([-1, 1])
    ang = rng.uniform(-math.pi, math.pi)
    goal = [start[0] + d * math.cos(ang), start[1] + d * math.sin(ang),
            f"{float(start[2][:-3]) + math.degrees(a):.2f}deg"]
    return {"object": {"shape": "disk", "radius": float(rng.uniform(0.02, 0.08)), "mass": float(rng.uniform(0.05, 0.8))},
            "surface": {"mu": float(rng.uniform(0.15, 0.6)), "torque_scale": float(rng.choice([1.0, 2.17]))},
            "striker": {"mass": float(rng.choice([0.05, 0.3, 1.0])), "mu": float(rng.uniform(0.1, 0.6)),
                        "restitution": float(rng.uniform(0.2, 0.9)), "shape": "point", "speed": [0.005, 4.0],
                        "standoff": float(rng.uniform(0.01, 0.04))},
            "start": start, "goal": goal,
            "tolerance": {"position": float(rng.uniform(0.0005, 0.002)), "heading": f"{rng.uniform(0.5, 2):.2f}deg"},
            "max_taps": 6, "planner": {"kind": "nlp"}}


def test_unseen_problems_the_nlp_plans_whenever_the_exact_planner_does_and_one_tap_is_the_cone(tmp_path):
    """Problems written to the schema that nobody has seen: whenever the exact planner (§3.2.1)
    solves one, the NLP does too (verified), with no more taps; and the NLP's one-tap feasibility
    is the model's reachable cone's (§3.1): a goal at 0.8 of the cone's slope is one NLP tap, one
    at 1.3 of it (beyond the tolerance's slack) is refused by IPOPT."""
    rng = np.random.default_rng(909)
    outcomes = []
    for i in range(4):
        path = tmp_path / f"unseen_{i}.yaml"
        path.write_text(yaml.safe_dump(_unseen(rng)))
        p = load_problem(path)
        exact = solve(p, "exact")
        nlp = solve(p, "nlp")
        outcomes.append((exact.status, nlp.status))
        if exact.status is PlanStatus.SOLVED:
            assert nlp.status is PlanStatus.SOLVED and nlp.verified, (path.read_text(), nlp.message)
            assert len(nlp.taps) <= len(exact.taps)
        for t in nlp.taps:
            assert np.hypot(*t.mismatch[:2]) < POS and abs(t.mismatch[2]) < HEAD
        # one tap: the NLP against the model's reachable cone, in a random direction from the start
        S = TapModel.for_problem(p).cone(p.start, 0.0).half_width
        task = TapSequenceProblem.from_problem(p)
        planner = NlpPlanner(task)
        psi, dist = rng.uniform(-math.pi, math.pi), 0.01
        tol_p, tol_h = task.tolerance
        for slope, feasible in ((0.8, True), (1.3, False)):
            turn = slope * S * dist + (0 if feasible else tol_h + S * tol_p)  # (beyond the slack)
            goal = p.start + [dist * math.cos(psi), dist * math.sin(psi), turn * rng.choice([-1, 1])]
            one = planner.solve(1, task.values(goal=goal))
            assert one.solved is feasible, (path.read_text(), slope, one.message)
            if not feasible:
                assert one.status in (NlpStatus.INFEASIBLE, NlpStatus.ITERATION_LIMIT) and not one.taps
                assert "IPOPT" in one.message
    assert sum(e is PlanStatus.SOLVED for e, _ in outcomes) >= 3, outcomes


@pytest.mark.parametrize("name", ["rotation_infeasible.yaml", "speed_infeasible.yaml"])
def test_what_the_cones_call_infeasible_the_nlp_refuses(problems, name, capsys):
    """Refused by the bounds every planner shares (fast), and by IPOPT itself when asked."""
    p = problems(name)
    plan = solve(p, "nlp")
    assert plan.status is PlanStatus.INFEASIBLE and not plan.taps and plan.best_pose is not None
    assert main(["solve", str(PROBLEMS / name), "--planner", "nlp"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "infeasible (nlp planner)" in err
    if name == "rotation_infeasible.yaml":  # the NLP alone: one tap cannot turn the disk that far
        one = NlpPlanner(TapSequenceProblem.from_problem(p)).solve(1)
        assert one.status is NlpStatus.INFEASIBLE and one.ipopt_status == "Infeasible_Problem_Detected"


def test_a_failed_solve_is_never_a_plan_and_says_ipopts_status(tmp_path, capsys):
    path = tmp_path / "capped.yaml"
    path.write_text(yaml.safe_dump(_doc("paper_positioning.yaml") | {"planner": {"kind": "nlp", "max_iter": 3}, "max_taps": 2}))
    plan = solve(load_problem(path))
    assert plan.status is PlanStatus.SOLVE_FAILED and not plan.taps and not plan.verified
    assert "Maximum_Iterations_Exceeded" in plan.message
    assert plan.solver_info["ipopt_status"] == "Maximum_Iterations_Exceeded"
    assert main(["solve", str(path), "--json"]) == 2
    out, err = capsys.readouterr()
    assert json.loads(out)["status"] == "solve_failed"
    assert err.count("\n") == 1 and "solve failed (nlp planner)" in err and "IPOPT: Maximum_Iterations_Exceeded" in err


def test_options_are_typed_and_bad_ones_name_their_key(tmp_path, capsys):
    doc = _doc("paper_positioning.yaml")
    p = problem_from_dict(doc | {"planner": {"kind": "robust_nlp", "objective": "total-impulse",
                                             "mesh": {"intervals": 3}, "warm_start": "multitap"}})
    assert p.kind is PlannerKind.ROBUST_NLP and p.planner.mesh.intervals == 3 and p.planner.mesh.degree == 4
    assert p.planner.objective.value == "total-impulse" and p.planner.max_iter == 200
    for bad, key in (({"kind": "nlp", "mesh": {"degree": 0}}, "planner.mesh.degree"),
                     ({"kind": "nlp", "objective": "fastest"}, "planner.objective"),
                     ({"kind": "robust_nlp", "robust": True}, "planner.robust")):
        path = tmp_path / "bad.yaml"
        path.write_text(yaml.safe_dump(doc | {"planner": bad}))
        assert main(["solve", str(path)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and key in err and "Traceback" not in err
    assert main(["solve", str(PROBLEMS / "square_positioning.yaml"), "--planner", "robust_nlp"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "needs an axisymmetric object" in err and "use nlp" in err


# --------------------------------------------------------------------------- feedback
def test_a_closed_loop_builds_its_shorter_nlps_at_the_step_that_solves(problems):
    """NlpPlanner.prepare builds the NLPs with fewer taps and their shifted solvers, so the next
    re-solve builds (and reports) nothing; a policy's step that solves does it, its plan() not."""
    from taptraj.planners import nlp as nlp_policies

    p = problems("paper_positioning.yaml")
    task = TapSequenceProblem.from_problem(p)
    observed = lambda sol: task.values(start=sol.taps[0].rest_pose + [3e-4, -2e-4, 0.004])  # noqa: E731
    cold = NlpPlanner(task)
    sol = cold.plan()
    assert sol.n_taps == 2 and cold.resume(observed(sol), sol).build_time_s > 0.01  # (built in the re-solve)
    planner = NlpPlanner(task)
    sol = planner.plan()
    assert planner.nlp(1)._newton is None
    planner.prepare(sol)
    one = planner.nlp(1)
    assert "shifted" in one._solvers and one._newton is not None
    kkt, solvers = one._newton, dict(one._solvers)
    later = planner.resume(observed(sol), sol)
    assert later.solved and later.build_time_s == 0.0 and one._newton is kkt and one._solvers == solvers
    nlp_policies._PLANNERS.clear()
    try:
        pol = policy(p, "nlp")
        pol.plan()
        assert (1, None) not in pol.nlp._nlps
        pol.step(p.start, 0)
        assert "shifted" in pol.nlp._nlps[(1, None)]._solvers
    finally:
        nlp_policies._PLANNERS.clear()


def test_the_policy_re_solves_warm_from_its_shifted_plan_and_reaches_the_goal(problems):
    """Closed loop (errors drawn from the error model): every re-solve after an observation starts
    from the previous solution shifted by the taps taken, multipliers included; the goal is reached."""
    p = problems("paper_positioning.yaml")
    pol = policy(p, "nlp")
    em = p.error_model
    rng = np.random.default_rng(4)
    taps = []
    for trial in range(8):
        pose = p.start
        for n in range(12):
            tap = pol.step(pose, n)
            if tap is None:
                break
            d = tap.predicted_pose - pose
            xi = rng.normal(size=2)
            pose = pose + [d[0] * (1 + em.translation * xi[0]), d[1] * (1 + em.translation * xi[0]),
                           d[2] * (1 + em.rotation * xi[1])]
        assert p.tolerance.holds(pose, p.goal), (trial, n)
        taps.append(n)
    starts = [s.start for s in pol.solves]
    shifted = [s for s in pol.solves if s.start == "shifted"]
    assert starts.count("shifted") >= 4 and all(s.n_taps >= 1 for s in shifted)
    assert np.median([s.iterations for s in shifted if s.status == "solved"]) <= 15
    assert np.mean(taps) < 6


def test_the_robust_policy_closes_the_loop(problems):
    p = problems("paper_positioning.yaml")
    pol = policy(p, "robust_nlp")
    em = p.error_model
    rng = np.random.default_rng(8)
    for trial in range(4):
        pose = p.start
        for n in range(12):
            tap = pol.step(pose, n)
            if tap is None:
                break
            assert tap.margin >= -1e-7 or tap.extras.fallback == "nlp"
            d = tap.predicted_pose - pose
            xi = rng.normal(size=2)
            pose = pose + [d[0] * (1 + em.translation * xi[0]), d[1] * (1 + em.translation * xi[0]),
                           d[2] * (1 + em.rotation * xi[1])]
        assert p.tolerance.holds(pose, p.goal), (trial, n)


def test_on_plan_steps_reuse_the_solution_and_shifted_multipliers_restart_at_the_optimum(problems):
    """The rest of an optimal plan, re-solved from the pose it predicted, is that same rest (the
    objective is a sum over taps): warm from the shifted primal and dual values IPOPT stops at
    once; the on-plan step does not even solve."""
    p = problems("paper_positioning.yaml")
    pol = NlpPolicy(p)
    first = pol.step(p.start)
    n_solves = len(pol.solves)
    second = pol.step(first.predicted_pose, 1)
    assert len(pol.solves) == n_solves  # on the plan: no solve
    sol = pol._sol
    again = pol.nlp.resume(sol.values.replace(start=sol.taps[1].pose0), sol, 1)
    assert again.solved and again.iterations <= 2
    assert np.allclose(again.taps[0].rest_pose, second.predicted_pose, atol=1e-9)
    assert np.allclose(again.taps[0].twist, second.twist, rtol=1e-6, atol=1e-9)
    nlp = pol.nlp.nlp(sol.n_taps)
    same = nlp.shifted(sol.warm, 0)  # shifting by nothing is the identity
    assert np.array_equal(same.x, sol.warm.x) and np.array_equal(same.lam_g, sol.warm.lam_g)


def test_robust_policy_steps_are_feedback_from_any_pose(problems):
    p = problems("paper_positioning.yaml")
    pol = RobustNlpPolicy(p)
    assert pol.step(p.goal) is None
    tap = pol.step([0.004, -0.002, 0.05])
    assert tap is not None and tap.expected_taps >= 1 and tap.margin >= -1e-7


# --------------------------------------------------------------------------- the command line and Rerun
def test_cli_json_carries_ipopt_and_the_collocated_poses(capsys):
    assert main(["solve", str(PROBLEMS / "paper_positioning.yaml"), "--planner", "nlp", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["status"] == "solved" and r["planner"] == "nlp" and r["verified"]
    assert r["solver_info"]["ipopt_status"] == "Solve_Succeeded"
    for t in r["taps"]:
        assert t["predicted_pose"] == t["extras"]["collocated_pose"]
        assert set(t["extras"]["nlp_margin"]) >= {"value", "clearance"}
        assert max(abs(m) for m in t["mismatch"]) < HEAD


@pytest.mark.parametrize("kind", ["nlp", "robust_nlp"])
def test_cli_recording_holds_ipopt_the_collocated_and_the_shot_taps(kind, tmp_path, capsys):
    from test_viz import read, verify as verify_rrd

    from taptraj.viz import schema

    path = tmp_path / "nlp.rrd"
    assert main(["solve", str(PROBLEMS / "paper_positioning.yaml"), "--planner", kind, "--rrd", str(path),
                 "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    verify_rrd(path)
    rows = read(path)
    logged = {e for e in rows if not e.startswith("__")}
    assert not [e for e in logged if schema.entity_for(e) is None]
    solves = r["solver_info"]["solves"]
    # IPOPT's progress per iteration, every IPOPT solve of the plan on one iteration timeline
    assert rows[schema.plan_ipopt(kind, "objective")].temporal == sum(s["iterations"] + 1 for s in solves
                                                                      if s["solver"] == "ipopt"), solves
    assert "iteration" in rows[schema.plan_ipopt(kind, "inf_du")].timelines
    for k in range(len(r["taps"])):  # collocated next to shot, with the ellipse and its margin
        assert rows[schema.plan_tap_part(kind, k, "path")].temporal == 1
        assert rows[schema.plan_tap_part(kind, k, "rest")].temporal == 1
        assert rows[schema.plan_ellipse(kind, k)].temporal == 1
        for part in ("device", "contact", "impulse", "friction_cone", "path"):
            assert rows[schema.tap_part(k, part)].temporal == 1
    assert rows[schema.plan_margin(kind)].temporal == len(r["taps"])
    assert f"world/plan/{kind}/path" in logged and f"plan/{kind}/summary" in logged


def test_docstring_examples(monkeypatch):
    import doctest

    import taptraj.nlp.problem
    import taptraj.planners.nlp

    monkeypatch.chdir(ROOT)
    for mod in (taptraj.planners.nlp, taptraj.nlp.problem):
        result = doctest.testmod(mod)
        assert result.attempted > 0 and result.failed == 0, mod.__name__


def test_the_planner_kinds_are_separate_choices():
    from taptraj.planners.registry import PLANNERS

    assert {PlannerKind.NLP, PlannerKind.ROBUST_NLP} <= set(PLANNERS)
    assert set(PLANNERS) == {k.value for k in PlannerKind}  # the registry's names are the kinds, all of them
    p = load_problem(PROBLEMS / "paper_positioning.yaml")
    assert replace(p).with_planner("robust_nlp").planner.kind == "robust_nlp"
