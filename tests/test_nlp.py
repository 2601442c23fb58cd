"""The tap-sequence NLP against physics: analytic answers, the paper's reachable cones, shooting
through the forward model, finite differences, parameters, warm starts and margins."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from cases import G
from taptraj.config import load_tap_problem
from taptraj.model.device import simulate_command
from taptraj.nlp import (
    LogSpeedMesh, NlpInfeasible, NlpPlanner, NlpStatus, TapSequenceNLP,
    TapSequenceProblem, from_guesses, shifted, shoot, split_guess,
)
from taptraj.nlp.transcription import cone_half_width
from taptraj.planners.single_tap import TapPlanner
from taptraj.problem import ErrorModel, NlpObjective, load_problem

ROOT = Path(__file__).resolve().parents[1]
POS, HEAD = 1e-6, 1e-5  # shooting agreement asked of the collocation (m, rad)


def paper_task(**changes) -> TapSequenceProblem:
    """The shipped paper task (problems/paper_positioning.yaml) as the NLP sees it."""
    task = TapSequenceProblem.from_problem(load_problem(ROOT / "problems" / "paper_positioning.yaml"))
    return replace(task, **changes) if changes else task


@pytest.fixture(scope="module")
def paper():
    return paper_task()


@pytest.fixture(scope="module")
def planner(paper):
    return NlpPlanner(paper)


@pytest.fixture(scope="module")
def robust(paper):
    """The robust planner of the paper task and its four-tap plan (the fewest robust taps)."""
    planner = NlpPlanner(paper, robust=True)
    plan = planner.solve(4)
    assert plan.solved, plan.message
    return planner, plan


def _agrees(sol, slider, device):
    shot = shoot(sol, slider, device)
    assert shot.position < POS and shot.heading < HEAD, (shot.position, shot.heading)
    return shot


def test_paper_task_striker_gives_a_third_of_the_rotation(paper):
    """The shipped striker: one 10 mm tap turns the disk at most about 10/3 degrees (§3.3)."""
    per_10mm = math.degrees(cone_half_width(paper.slider, paper.device) * 0.010)
    assert per_10mm == pytest.approx(10 / 3, abs=0.05)


def test_pure_translation_with_least_impulse_stops_at_the_tolerance():
    """Analytic: the least impulse that gets within tol of a goal straight ahead is the pure
    translation of d - tol, v0 = sqrt(2 mu g (d - tol)), no spin (spin only costs travel)."""
    p = paper_task()
    slider, device = p.slider, p.device
    d, tol = 0.020, 0.001
    problem = TapSequenceProblem.of(slider, device, [0, 0, 0], [d, 0, 0], (tol, 0.01),
                                    objective=NlpObjective.TOTAL_IMPULSE)
    sol = NlpPlanner(problem).plan(n_taps=1).raise_for_status()
    tap = sol.taps[0]
    assert sol.final_pose[0] == pytest.approx(d - tol, abs=1e-7)
    assert tap.twist[0] == pytest.approx(math.sqrt(2 * 0.3 * G * (d - tol)), rel=1e-5)
    assert abs(tap.twist[1]) < 1e-6 and abs(tap.twist[2]) < 1e-4
    assert np.allclose(tap.contact, [-0.05, 0.0], atol=1e-6)  # struck head on, from behind
    _agrees(sol, slider, device)


def test_one_tap_inside_the_cone_two_outside(planner, paper):
    """The NLP and the geometric cone agree on what one tap can do (paper §3.1)."""
    S = cone_half_width(paper.slider, paper.device)
    d = 0.010
    inside = paper.values(goal=np.array([d, 0.0, 0.8 * S * d]))
    sol = planner.plan(inside)
    assert sol.solved and sol.n_taps == 1
    _agrees(sol, paper.slider, paper.device)
    outside = paper.values(goal=np.array([d, 0.0, 1.8 * S * d]))  # (beyond the cone by more than tol)
    one = planner.solve(1, outside)
    assert one.status is NlpStatus.INFEASIBLE and "Infeasible_Problem_Detected" in one.message
    with pytest.raises(NlpInfeasible, match="IPOPT"):
        one.raise_for_status()
    two = planner.plan(outside)
    assert two.solved and two.n_taps == 2
    _agrees(two, paper.slider, paper.device)


def test_the_paper_task_needs_two_taps_and_shoots_true(planner, paper):
    sol = planner.plan()
    assert sol.solved and sol.n_taps == 2
    shot = _agrees(sol, paper.slider, paper.device)
    assert shot.within_tolerance
    # every tap is commandable: speeds in range; the NLP's impulse relation is the inverse impact's
    for tap in sol.taps:
        assert paper.device.speed_min <= tap.command.speed <= paper.device.speed_max
        assert tap.speed == pytest.approx(tap.command.speed, rel=1e-6)
        out = simulate_command(paper.slider, paper.device, tap.command, tap.pose0)
        assert np.allclose(out.impulse, tap.impulse, rtol=1e-5, atol=1e-9)
        assert np.allclose(out.contact_point, tap.contact, atol=1e-8)
    json.dumps(sol.to_dict())


def test_random_goals_agree_with_shooting(planner, paper):
    rng = np.random.default_rng(11)
    for _ in range(3):
        goal = np.array([rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), rng.uniform(-0.3, 0.3)])
        sol = planner.plan(paper.values(goal=goal))
        assert sol.solved, sol.message
        _agrees(sol, paper.slider, paper.device)


def test_square_drifts_sideways_and_the_nlp_models_it():
    """A square struck off-axis: the NLP reproduces a shot slide's full (x, y, theta), drift included."""
    slider, device = load_tap_problem("problems/square_tap.yaml")
    plan = TapPlanner(slider, device).plan([0.012, 0.0, 0.05])
    target = plan.verified_pose  # includes the square's sideways drift
    problem = TapSequenceProblem.of(slider, device, [0, 0, 0], target, (1e-4, 1e-3))
    warm = from_guesses(slider, LogSpeedMesh(), [0, 0, 0], [plan.outcome.twist])
    nlp = TapSequenceNLP(slider, device, 1, edges=warm.edges)
    sol = nlp.solve(problem.values(), warm).raise_for_status()
    assert sol.taps[0].edge == warm.edges[0]
    assert sol.goal_error.position < 2e-5  # aims at the goal's centre (in units of the tolerance)
    _agrees(sol, slider, device)


def test_parameters_change_without_rebuilding(planner, paper):
    """mu, torque scale and striker friction are Opti parameters: a re-solve uses the new physics."""
    nlp = planner.nlp(2)
    base = planner.plan()
    values = paper.values(mu=0.25, torque_scale=1.6, striker_mu=0.13)
    sol = nlp.solve(values, base.warm)
    assert sol.solved and sol.build_time_s < nlp.build_time_s  # (at most its warm IPOPT solver was created)
    assert nlp.solve(values, base.warm).build_time_s == 0.0  # then nothing is built again
    _agrees(sol, paper.slider, paper.device)  # shot with mu 0.25, torque scale 1.6, striker mu 0.13
    # the same commands in the old physics miss: the parameters really entered
    old = shoot(replace(sol, values=paper.values()), paper.slider, paper.device)
    assert old.position > 1e-4


def test_speed_range_makes_far_goals_infeasible(planner, paper):
    slow = paper.values(speed_range=(0.01, 0.2))  # a 10 mm slide needs about 0.5 m/s
    sol = planner.solve(2, slow)
    assert sol.status in (NlpStatus.INFEASIBLE, NlpStatus.ITERATION_LIMIT) and not sol.taps
    assert "IPOPT" in sol.message


def test_constraint_jacobian_matches_finite_differences(planner, paper):
    nlp = planner.nlp(2)
    x0 = nlp.initial_vector(split_guess(paper, 2, nlp.mesh))
    p = nlp.parameter_vector(paper.values())
    g = ca.Function("g", [nlp._x, nlp._p], [nlp.opti.g])
    J = ca.Function("J", [nlp._x, nlp._p], [ca.jacobian(nlp.opti.g, nlp._x)])(x0, p).full()
    rng = np.random.default_rng(3)
    for i in rng.choice(len(x0), 12, replace=False):
        h = 1e-6 * max(1.0, abs(x0[i]))
        e = np.zeros_like(x0)
        e[i] = h
        fd = (g(x0 + e, p).full() - g(x0 - e, p).full()).ravel() / (2 * h)
        assert np.allclose(J[:, i], fd, rtol=1e-5, atol=1e-6 * max(1.0, np.max(np.abs(fd))))


def test_warm_starts_from_a_geometric_plan_and_shifted(planner, paper):
    """A per-tap guess from the geometric planners (the basic two-tap plan of §3.1 through a
    subgoal on both cones' edges, each tap by the single-tap planner), and the closed-loop shift."""
    S = 0.9 * cone_half_width(paper.slider, paper.device)
    D, alpha = paper.goal[0], paper.goal[2]
    sub = np.array([(alpha + S * D) / (2 * S), 0.0, (alpha + S * D) / 2])
    taps = TapPlanner(paper.slider, paper.device)
    first = taps.plan(sub - paper.start, paper.start)
    second = taps.plan(paper.goal - first.verified_pose, first.verified_pose)
    twists = [first.outcome.twist, second.outcome.twist]
    nlp = planner.nlp(2)
    guess = from_guesses(paper.slider, nlp.mesh, paper.start, twists, poses=[paper.start, first.verified_pose])
    sol = nlp.solve(paper.values(), guess)
    assert sol.solved, sol.message
    _agrees(sol, paper.slider, paper.device)
    cold = planner.plan()
    # closed loop: the first tap lands off by a little; re-plan the rest from the shifted solution
    observed = cold.taps[0].rest_pose + np.array([2e-4, -1e-4, 0.004])
    again = planner.replan(observed, cold)
    assert again.solved and again.n_taps == 1
    assert np.allclose(again.values.start, observed)
    warm = shifted(cold)
    assert len(warm.taps) == 1 and warm.owner is None
    one = planner.nlp(1).shifted(cold.warm)  # by default one tap is dropped: the closed loop after each tap
    assert len(one.taps) == 1 and one.shifted and len(one.x) == len(cold.warm.x) // 2
    _agrees(again, paper.slider, paper.device)


def test_a_warm_re_solve_takes_few_iterations(planner, paper):
    base = planner.plan()
    goal = paper.goal + np.array([3e-4, -2e-4, 0.003])
    sol = planner.nlp(2).solve(paper.values(goal=goal), base.warm)
    assert sol.solved and sol.iterations <= 12


def _reaimed_sizes(sol, c, sd, sr):
    """Per tap (d, a, D, A): the planned distance and rotation, and the re-aimed tap's worst-case
    size after the errors before it (``D_k = d_k + c sd D_{k-1}``, ``A_k = |a_k| + c sr A_{k-1}``)."""
    out = []
    for t in sol.taps:
        d, a = float(np.hypot(*(t.rest_pose - t.pose0)[:2])), float(t.rest_pose[2] - t.pose0[2])
        D, A = (d, abs(a)) if not out else (d + c * sd * out[-1][2], abs(a) + c * sr * out[-1][3])
        out.append((d, a, D, A))
    return out


def test_robust_margins_hold_and_the_last_ellipse_fits(paper, planner, robust):
    """Every ellipse is sized from the re-aimed tap: the last one's 2-sigma box (the worst
    re-aimed last tap's errors) stays inside the tolerance less the clearance."""
    from taptraj.nlp.statement import CLEARANCE

    assert paper.error_model == ErrorModel(0.07, 0.2, 0.0, 2.0)
    robust = robust[1]
    assert all(t.margin.value >= -2e-3 for t in robust.taps)
    _agrees(robust, paper.slider, paper.device)
    plain = planner.solve(4)
    assert plain.solved and min(t.margin.value for t in plain.taps) < -0.05  # the nominal plan has none
    last = robust.taps[-1]
    d, a, D, A = _reaimed_sizes(robust, 2.0, 0.07, 0.2)[-1]
    assert D > d and A > abs(a)  # (the previous taps' errors enlarge it)
    e = (last.rest_pose - last.pose0)[:2] / d
    keep = 1 - CLEARANCE
    for s_t in (-1, 0, 1):
        for s_r in (-1, 0, 1):
            p = last.rest_pose + np.array([*(2 * 0.07 * D * s_t * e), 2 * 0.2 * A * s_r])
            assert np.hypot(*(p - paper.goal)[:2]) <= keep * 1e-3 * (1 + 1e-6)
            assert abs(p[2] - paper.goal[2]) <= keep * math.radians(1) * (1 + 1e-6)


def test_iteration_cap_is_a_status_not_a_plan(paper):
    sol = NlpPlanner(paper, max_iter=2).solve(2)
    assert sol.status is NlpStatus.ITERATION_LIMIT and not sol.taps
    assert "Maximum_Iterations_Exceeded" in sol.message and "\n" not in sol.message


def test_ipopt_options_and_statistics_of_a_built_nlp(planner, paper):
    """set_ipopt_options re-creates the solvers (a cap of 2 stops the next solve), solver_stats
    reports the last solve, and a solution carries IPOPT's CPU time (Newton's re-solve off)."""
    nlp = planner.nlp(2)
    base = planner.plan()
    nlp.newton = False
    sol = nlp.solve(paper.values(goal=paper.goal + [2e-4, 0, 0.002]), base.warm)
    stats = nlp.solver_stats(warm=True)
    assert sol.solved and stats["iter_count"] == sol.iterations and stats["t_proc_nlp_hess_l"] > 0
    assert 0 < sol.ipopt_cpu_time_s and sol.to_dict()["ipopt_cpu_time_s"] == sol.ipopt_cpu_time_s
    try:
        nlp.set_ipopt_options({"max_iter": 2})
        capped = nlp.solve(paper.values(goal=paper.goal + [1e-3, 1e-3, 0.02]), split_guess(paper, 2, nlp.mesh))
        assert capped.status is NlpStatus.ITERATION_LIMIT and capped.iterations == 2
    finally:
        nlp.set_ipopt_options({"max_iter": planner.max_iter})
        nlp.newton = True
    assert nlp.solve(paper.values(), base.warm).solved


def test_a_solution_is_logged_collocated_next_to_shot(tmp_path, planner, paper):
    """IPOPT's progress per iteration, the collocated taps and the shot ones, in one recording."""
    from rerun.chunk import RrdReader

    from taptraj.nlp import log_solution
    from taptraj.viz import Recording, schema

    sol = planner.plan()
    shot = shoot(sol, paper.slider, paper.device)
    path = tmp_path / "nlp.rrd"
    with Recording("nlp", save=path) as rec:
        log_solution(rec, sol, shot, device=paper.device)
    rows: dict[str, int] = {}
    for chunk in RrdReader(path).stream():
        entity = chunk.entity_path.lstrip("/") or "/"
        rows[entity] = rows.get(entity, 0) + chunk.num_rows
    assert rows[schema.plan_ipopt("nlp", "objective")] == len(sol.progress) == sol.iterations + 1
    for k in range(sol.n_taps):
        assert rows[schema.plan_tap_part("nlp", k, "path")] == 1
        assert rows[schema.plan_ellipse("nlp", k)] == 1
        assert rows[schema.tap_part(k, "device")] == 1  # the shot tap
    assert all(schema.entity_for(p) is not None for p in rows if not p.startswith("__"))


def test_the_nlp_never_imports_rerun():
    import subprocess
    import sys

    code = ("import sys, taptraj.nlp, taptraj.nlp.record, taptraj.planners.nlp; "
            "assert 'rerun' not in sys.modules, 'rerun imported'")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True).returncode == 0


def test_docstring_examples(monkeypatch):
    import doctest
    from pathlib import Path

    import taptraj.nlp.planner
    import taptraj.nlp.transcription

    monkeypatch.chdir(Path(__file__).resolve().parents[1])  # the examples name problems/*.yaml
    for mod in (taptraj.nlp.transcription, taptraj.nlp.planner):
        failures, tried = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
        assert failures == 0 and tried > 0, mod.__name__


def test_one_tap_is_the_single_tap_planners_inverse(paper):
    """Inside the cone, one tap hitting the goal exactly is unique: the NLP finds the twist of the
    inverse sliding + inverse impact (table, Newton, root search) to collocation accuracy."""
    move = np.array([0.008, -0.003, 0.03])
    problem = TapSequenceProblem.of(paper.slider, paper.device, [0, 0, 0.2], np.array([0, 0, 0.2]) + move,
                                    (1e-3, 0.01), ErrorModel(0, 0, 0, 0), objective=NlpObjective.FINAL_ERROR)
    sol = NlpPlanner(problem).plan(n_taps=1).raise_for_status()
    ref = TapPlanner(paper.slider, paper.device).plan(move, [0, 0, 0.2])
    tap = sol.taps[0]
    assert np.allclose(tap.twist[:2], ref.inverse_slide.v0, rtol=1e-5)
    assert tap.twist[2] == pytest.approx(ref.inverse_slide.omega0, rel=5e-5)  # (heading: ~1e-6 rad of 0.03)
    assert tap.command.speed == pytest.approx(ref.command.speed, rel=5e-5)
    assert np.allclose(tap.contact, ref.outcome.contact_point, atol=1e-7)


def test_a_live_callback_sees_every_iteration(planner, paper):
    seen = []
    nlp = planner.nlp(2)
    sol = nlp.solve(paper.values(), split_guess(paper, 2, nlp.mesh), callback=lambda *row: seen.append(row))
    assert sol.solved and len(seen) == sol.iterations + 1 == len(sol.progress)
    assert [i for i, _, _ in seen] == list(range(len(seen)))
    assert seen[-1][1] == pytest.approx(sol.objective, rel=1e-9) and seen[-1][2] < 1e-8


def test_bad_requests_are_one_line_errors(paper):
    slider, device = load_tap_problem("problems/square_tap.yaml")
    with pytest.raises(ValueError, match="struck edge"):
        TapSequenceNLP(slider, device, 1)
    with pytest.raises(ValueError, match="axisymmetric"):
        TapSequenceNLP(slider, device, 1, edges=(0,), robust=True)
    with pytest.raises(ValueError, match="n_taps"):
        TapSequenceNLP(paper.slider, paper.device, 0)
    with pytest.raises(ValueError, match="three finite numbers"):
        TapSequenceProblem.of(paper.slider, paper.device, [0, 0], [0.01, 0, 0], (1e-3, 0.01))
    with pytest.raises(ValueError, match="tolerance must be positive"):
        TapSequenceProblem.of(paper.slider, paper.device, [0, 0, 0], [0.01, 0, 0], (0.0, 0.01))
    with pytest.raises(TypeError, match="unknown parameter"):
        paper.values(friction=0.3)


def test_newtons_re_solve_is_the_kkt_point_ipopt_finds(planner, paper):
    """Re-solved from a moved start, Newton on the KKT system (with the old solution's active set)
    and IPOPT, each from the same warm start, reach the same point; both shoot true."""
    base = planner.plan()
    nlp = planner.nlp(2)
    values = paper.values(start=paper.start + [3e-4, -2e-4, 0.004])
    fast = nlp.solve(values, base.warm)
    nlp.newton = False
    try:
        ref = nlp.solve(values, base.warm)
    finally:
        nlp.newton = True
    assert fast.solved and fast.solver == "newton" and fast.ipopt_status == "not_run" and 1 <= fast.iterations <= 6
    assert ref.solved and ref.solver == "ipopt"
    assert np.allclose(fast.warm.x, ref.warm.x, atol=1e-7) and fast.objective == pytest.approx(ref.objective, abs=1e-9)
    assert np.allclose(fast.warm.lam_g, ref.warm.lam_g, atol=1e-6)
    _agrees(fast, paper.slider, paper.device)
    again = nlp.solve(paper.values(start=paper.start + [1e-4, 1e-4, -0.002]), fast.warm)  # a chain of re-solves
    assert again.solved and again.solver == "newton"


def test_re_solves_from_one_point_reuse_its_kkt_factors(planner, paper):
    """Two re-solves from the same warm start: the second takes its first step on the factors the
    first made at that point (memoised on the warm start) and reaches the KKT point a fresh
    factorisation reaches."""
    base = planner.plan()
    nlp = planner.nlp(2)
    warm = nlp.solve(paper.values(start=paper.start + [1e-4, 0.0, 0.0]), base.warm).warm
    kkt = nlp._kkt()
    pvec = nlp.parameter_vector(paper.values(start=paper.start + [2e-4, -3e-4, 0.003]))
    lbg, ubg = (np.array(b).ravel() for b in nlp._bounds(pvec))
    assert not warm.factors
    first = kkt.solve(warm.x, warm.lam_g, nlp.parameter_vector(paper.values()), lbg, ubg, factors=warm.factors)
    assert first is not None and len(warm.factors) == 1
    fresh = kkt.solve(warm.x, warm.lam_g, pvec, lbg, ubg)
    memo = kkt.solve(warm.x, warm.lam_g, pvec, lbg, ubg, factors=warm.factors)
    assert fresh is not None and memo is not None
    assert memo.factorisations < fresh.factorisations
    assert np.allclose(memo.x, fresh.x, atol=1e-9) and np.allclose(memo.lam_g, fresh.lam_g, atol=1e-7)
    again = nlp.solve(paper.values(start=paper.start + [2e-4, -3e-4, 0.003]), warm)
    assert again.solver == "newton" and np.allclose(again.warm.x, fresh.x, atol=1e-9)


def test_newton_hands_a_changed_active_set_to_ipopt(planner, paper):
    """A goal moved so far that other constraints bind: Newton cannot certify a KKT point, IPOPT
    answers (and an infeasible move stays infeasible)."""
    base = planner.plan()
    nlp = planner.nlp(2)
    far = nlp.solve(paper.values(goal=paper.goal + [0.01, 0.004, 0.1]), base.warm)
    assert far.solver == "ipopt"
    bad = nlp.solve(paper.values(goal=paper.goal + [0.0, 0.0, 1.5]), base.warm)
    assert not bad.solved and bad.solver == "ipopt"


def test_the_collocated_clock_gives_the_shot_stop_time(planner, paper):
    sol = planner.plan()
    shot = shoot(sol, paper.slider, paper.device)
    for tap, s in zip(sol.taps, shot.taps):
        assert tap.stop_time == pytest.approx(s.outcome.stop_time, rel=1e-5)


def test_only_the_next_command_is_recovered(planner, paper):
    sol = planner.plan()
    assert "command" in sol.taps[0].__dict__ and all("command" not in t.__dict__ for t in sol.taps[1:])
    cmd = sol.taps[1].command  # on first use, the inverse impact's
    assert "command" in sol.taps[1].__dict__ and cmd.speed > 0


def test_a_guess_out_of_its_budget_is_a_frozen_direction(monkeypatch, paper):
    """The warm start's slide integration is bounded; past its budget the guess holds the twist's
    direction frozen (the rest pose of a constant friction force) and IPOPT still solves."""
    import taptraj.nlp.warmstart as ws

    monkeypatch.setattr(ws, "GUESS_EVALUATIONS", 5)
    warm = split_guess(paper, 2)
    assert all(np.allclose(t["Z"][3:], t["Z"][3:, :1]) for t in warm.taps)
    sol = NlpPlanner(paper).solve(2, warm=warm)
    assert sol.solved, sol.message


def test_an_iteration_cap_is_reported_never_read_as_infeasibility(planner, paper):
    """A cap is not infeasibility: the fewest-taps search goes past a capped tap count but the
    plan it finds says so (``unproven``, max_iter in the message); with every count capped the
    answer is the cap itself, at the first capped count, naming max_iter."""
    from taptraj.nlp.planner import fewest_taps

    capped1 = NlpPlanner(paper, max_iter=3).solve(1)
    assert capped1.status is NlpStatus.ITERATION_LIMIT and "feasibility phase stopped too" in capped1.message
    solved2 = planner.solve(2)
    sol = fewest_taps({1: capped1, 2: solved2}.get, 1, 2, 3)
    assert sol.solved and sol.n_taps == 2 and sol.unproven == (1,)
    assert "fewer taps (1) are not proven infeasible" in sol.message and "max_iter, now 3" in sol.message
    none = fewest_taps({1: capped1, 2: replace(solved2, status=NlpStatus.ITERATION_LIMIT)}.get, 1, 2, 3)
    assert none.status is NlpStatus.ITERATION_LIMIT and none.n_taps == 1
    assert "max_iter (now 3)" in none.message and "not proven infeasible" in none.message
    assert fewest_taps({1: solved2}.get, 1, 1, 3).unproven == ()


def test_the_feasibility_phase_refutes_a_capped_infeasible_tap_count(planner, paper):
    """A capped solve of one tap on the paper task (the goal lies outside the one-tap cone) goes
    to the feasibility phase, whose IPOPT finds the constraints alone locally infeasible: the
    answer is INFEASIBLE, by ``feasibility``, and the search may try two taps."""
    nlp = planner.nlp(1)
    warm = split_guess(paper, 1, nlp.mesh)
    stopped = replace(nlp.solve(paper.values(), warm), status=NlpStatus.ITERATION_LIMIT)
    sol = planner.feasibility_phase(nlp, paper.values(), warm, stopped)
    assert sol.status is NlpStatus.INFEASIBLE and sol.solver == "feasibility"
    assert "feasibility phase" in sol.message and sol.iterations > stopped.iterations


def test_the_robust_bound_refutes_what_no_robust_plan_can_do(paper, robust):
    """The bound's conditions are necessary: a robust plan IPOPT finds satisfies them (checked
    here tap by tap, with the re-aimed taps' sizes), its tap count passes; one tap fails as the
    last ellipse alone shows (c sigma_d D > tol_p), and two and three are refuted without IPOPT."""
    from taptraj.nlp.bounds import robust_taps_possible
    from taptraj.nlp.problem import move_of, numeric_models
    from taptraj.nlp.statement import CLEARANCE

    values = paper.values()
    S = cone_half_width(*numeric_models(paper.slider, paper.device, values))
    D, _, rot = move_of(paper.start, paper.goal)
    e = paper.error_model
    c, sd, sr = e.confidence, math.hypot(e.translation, e.lateral), e.rotation
    tol_p, tol_h = paper.tolerance
    keep = 1 - CLEARANCE
    assert c * sd * D > tol_p and not robust_taps_possible(1, D, rot, paper.tolerance, e, S)
    planner, four = robust
    for n in (2, 3):
        refuted = planner.solve(n)
        assert refuted.status is NlpStatus.INFEASIBLE and refuted.solver == "bound" and refuted.iterations == 0
    assert robust_taps_possible(4, D, rot, paper.tolerance, e, S)
    sizes = _reaimed_sizes(four, c, sd, sr)
    slack = 1e-6
    for k, (d, a, Dk, Ak) in enumerate(sizes):
        assert abs(a) <= S * d * (1 + slack) + 1e-9
        if k + 1 < len(sizes):
            d1, a1 = sizes[k + 1][:2]
            assert keep * S * d1 - abs(a1) >= c * math.hypot(S * sd * Dk, sr * Ak) - 1e-6
    miss = four.final_pose - paper.goal
    assert np.hypot(*miss[:2]) + c * sd * sizes[-1][2] <= keep * tol_p * (1 + slack)
    assert abs(miss[2]) + c * sr * sizes[-1][3] <= keep * tol_h * (1 + slack)
    assert sum(x[0] for x in sizes) >= D - np.hypot(*miss[:2]) - 1e-9


def test_robust_margins_compose_over_sampled_errors(paper, robust):
    """Margins that compose: after the first tap of a robust plan ends with an error drawn from
    the problem's own error model (inside the 2-sigma ellipse, its extreme points included), the
    remaining taps re-solve from where the object came to rest (shifted warm start), and the re-solved plan's
    last ellipse still fits the tolerance."""
    planner, plan = robust
    e = paper.error_model
    t0 = plan.taps[0]
    D = t0.rest_pose - t0.pose0
    d = float(np.hypot(*D[:2]))
    u = D[:2] / d
    rng = np.random.default_rng(7)
    draws = [np.array([2.0, 0, 2]), np.array([-2.0, 0, -2]), np.array([2.0, 0, -2]), rng.normal(size=3)]
    for xi in draws:
        xi = xi * min(1.0, 2.0 / np.linalg.norm(xi))  # (inside the c = 2 ellipse)
        came_to_rest = t0.pose0 + np.array([*(d * (1 + e.translation * xi[0]) * u), D[2] * (1 + e.rotation * xi[2])])
        rest = planner.resume(plan.values.replace(start=came_to_rest), plan, 1)
        assert rest.solved and rest.n_taps == 3, (xi, rest.message)
        assert rest.taps[-1].margin.position >= 0 and rest.taps[-1].margin.heading >= 0


def test_a_robust_resume_the_bound_refutes_runs_no_ipopt(paper, robust):
    """Resuming a robust plan from a pose its remaining taps cannot robustly reach (back at the
    start, from which three taps are too few) is refuted by the bound, not by IPOPT's cap."""
    planner, plan = robust
    rest = planner.resume(plan.values, plan, 1)
    assert rest.status is NlpStatus.INFEASIBLE and rest.solver == "bound" and rest.iterations == 0


def test_parameter_values_take_errors_as_numbers_or_a_model(paper):
    """``replace(errors=...)`` reads (translation, rotation, lateral, confidence) or an error model,
    and the transcription's parameter vector carries them in that order."""
    from taptraj.problem import ErrorModel

    values = paper.values()
    for given in ((0.1, 0.05, 0.02, 3.0), ErrorModel(0.1, 0.05, 0.02, 3.0)):
        got = values.replace(errors=given)
        assert (got.errors.translation, got.errors.rotation, got.errors.lateral, got.errors.confidence) == \
            (0.1, 0.05, 0.02, 3.0)
        assert list(got.vector()["errors"]) == [0.1, 0.05, 0.02, 3.0]
    with pytest.raises(TypeError, match="unknown parameter 'friction'"):
        values.replace(friction=0.3)


def test_a_solution_whose_command_cannot_be_recovered_fails(planner, paper, monkeypatch):
    """When the inverse impact cannot give the first tap's command (forced here), the solve is a
    FAILED solution that says why, with no taps, no goal error and no objective."""
    import taptraj.nlp.transcription as transcription
    from taptraj.errors import InfeasibleError

    def refuse(*args, **kwargs):
        raise InfeasibleError("no tap gives that twist")

    warm = planner.plan().warm  # (a two-tap plan)
    monkeypatch.setattr(transcription, "command_for_twist", refuse)
    sol = planner.nlp(2).solve(paper.values(), warm)
    assert sol.status is NlpStatus.FAILED and not sol.solved
    assert "2-tap solution cannot be commanded: no tap gives that twist" in sol.message
    assert sol.taps == () and sol.goal_error is None and math.isnan(sol.objective)


def test_a_plan_moved_rigidly_keeps_its_physics_and_misses_only_the_goal(paper, robust):
    """A uniform table's physics does not change under a rigid motion of the plane: the robust
    plan moved onto another start (1 mm, -0.5 mm, 3 deg off) satisfies every collocation, chain,
    cone, speed and margin row as the plan does from its own start, and only the goal rows move."""
    planner, plan = robust
    nlp = planner.nlp(plan.n_taps)
    g = ca.Function("g", [nlp._x, nlp._p], [nlp._nlp["g"]])
    start = plan.values.start + np.array([1e-3, -5e-4, math.radians(3)])
    moved = nlp.moved(plan.warm, plan.values.start, start)
    before = np.array(g(plan.warm.x, nlp.parameter_vector(plan.values))).ravel()
    after = np.array(g(moved.x, nlp.parameter_vector(plan.values.replace(start=start)))).ravel()
    goal = [r for (k, name), rows in nlp._groups.items() if k is None and name.startswith("goal") for r in rows]
    rest = np.setdiff1d(np.arange(len(before)), goal)
    assert np.max(np.abs(after[rest] - before[rest])) < 1e-9 * max(1.0, np.max(np.abs(before[rest])))
    assert np.max(np.abs(after[goal] - before[goal])) > 0.1  # (the goal is missed by about the motion)
    # the moved first tap, fired through the forward model from the new start, rests where the moved plan says
    sol = nlp.solve(plan.values.replace(start=start), moved)
    assert sol.solved, sol.message
    shot = simulate_command(paper.slider, paper.device, sol.taps[0].command, start).final_pose
    assert np.allclose(shot, sol.taps[0].rest_pose, atol=1e-6)
