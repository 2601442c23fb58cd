"""The paper's experiments in closed loop: plant, camera, loop, runner, calibration, Jacobian, CLI."""

import json
import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

import taptraj
from documentation import page
from taptraj.cli import main
from taptraj.config import read_yaml
from taptraj.errors import ConfigError, InfeasibleError
from taptraj.experiments.calibration import PAPER, calibrate
from taptraj.experiments.camera import Camera, CameraSpec
from taptraj.experiments.closed_loop import StopReason, run_trial
from taptraj.experiments.plant import DRAWS_PER_TAP, Plant, PlantSpec, ScatterSpec
from taptraj.experiments.positioning import planner_variants
from taptraj.experiments.runner import Variant, jobs_for, run_jobs, trial_rng
from taptraj.experiments.setup import load_setup, setup_from_dict
from taptraj.model.device import Command, first_contact, simulate_command
from taptraj.model.impact import impact_on_body
from taptraj.model.tap_sensitivity import disk_point_twist_jacobian, forward_jacobian, tap_jacobian
from taptraj.planners.registry import PLANNERS
from taptraj.problem import PlannerKind
from taptraj.planners.tapmodel import TapModel

ROOT = Path(__file__).resolve().parents[1]
PAPER_TASK = ROOT / "problems" / "paper_positioning.yaml"
PRECISION = ROOT / "problems" / "precision_positioning.yaml"
G = 9.81


@pytest.fixture(scope="module")
def paper():
    return taptraj.load_problem(PAPER_TASK)


def _ideal(problem):
    return Plant(problem.slider, problem.device, PlantSpec.ideal()), Camera(CameraSpec.perfect())


# --------------------------------------------------------------------------- the closed loop
@pytest.mark.parametrize("path, kind", [(PAPER_TASK, "exact"), (PAPER_TASK, "conservative"), (PAPER_TASK, "multitap"),
                                        (PRECISION, "exact")])
def test_zero_noise_reaches_the_goal_in_exactly_the_planned_taps(path, kind):
    problem = taptraj.load_problem(path)
    plan = taptraj.solve(problem, kind)
    assert plan.verified
    plant, camera = _ideal(problem)
    t = run_trial(problem, taptraj.policy(problem, kind), plant, camera, np.random.default_rng(1), budget=20)
    assert t.stop is StopReason.REACHED and t.success and t.observed_success
    assert t.n_taps == len(plan.taps)
    assert t.final_pose == pytest.approx(plan.final_pose, abs=1e-7)


def test_zero_noise_the_nlp_reaches_the_goal_in_exactly_its_planned_taps(paper):
    # receding horizon without noise: the observed pose differs from the collocated one only by the
    # collocation error, so each step re-solves the rest of the plan (shifted warm start) and the
    # trial takes exactly the nominal plan's taps; the plain and robust NLP share their transcriptions
    from taptraj.verify import verify

    plant, camera = _ideal(paper)
    for kind, planned in (("nlp", 2), ("robust_nlp", 4)):
        pol = taptraj.policy(paper, kind)
        plan = verify(paper, pol.plan())
        assert plan.verified and len(plan.taps) == planned
        t = run_trial(paper, pol, plant, camera, np.random.default_rng(1), budget=8)
        assert t.stop is StopReason.REACHED and t.success and t.n_taps == planned, (kind, t.message)
        assert t.taps[0].solves == ()  # after reset() the first tap is the nominal plan's: nothing re-solved
        assert all(len(tap.solves) >= 1 for tap in t.taps[1:])  # then re-solved after every observation
        assert all(s.status == "solved" and (s.solver == "newton" or s.ipopt_status == "Solve_Succeeded")
                   for tap in t.taps for s in tap.solves), [s for tap in t.taps for s in tap.solves]
        assert t.taps[0].planned.command == plan.taps[0].command
        if kind == "nlp":  # the plain NLP's re-solve lands where the plan did, to the collocation's accuracy
            assert t.final_pose == pytest.approx(plan.final_pose, abs=1e-6)


def test_the_nlp_plans_from_a_pose_on_the_goals_position_with_a_turn_left(paper):
    # the camera's pixel grid can put the observed position exactly on the goal's: the NLP's own
    # initialiser split the move into taps without translation there (a ValueError ended the run)
    # (after a failed shifted re-solve with one tap left, the fresh search starts at one tap)
    from dataclasses import replace

    from taptraj.nlp.warmstart import split_guess

    pose = np.array([paper.goal[0], paper.goal[1], paper.goal[2] - math.radians(3)])
    pol = taptraj.policy(paper, "nlp")
    warm = split_guess(replace(pol.task, start=pose, goal=paper.goal), 1, pol.mesh)
    assert len(warm.taps) == 1
    sol = pol.nlp.solve(1, pol.values(pose), warm)  # one tap cannot turn without moving: IPOPT says so
    assert not sol.solved and sol.ipopt_status
    assert pol.step(pose, 0).expected_taps >= 2


def test_the_ideal_plant_is_the_forward_model_and_scatter_of_mu_is_the_analytic_stop(paper):
    cmd = Command(np.array([-0.07, 0.0, 0.0]), 0.5)  # head on: pure translation
    ideal = Plant(paper.slider, paper.device, PlantSpec.ideal())
    ex = ideal.execute(cmd, np.zeros(3), np.random.default_rng(0))
    ref = simulate_command(paper.slider, paper.device, cmd)
    assert ex.final_pose == pytest.approx(ref.final_pose, abs=1e-8)
    v0 = 1.5 * 0.5 * 0.1 / 0.3  # (1 + e) u m / (M + m)
    assert ex.final_pose[0] == pytest.approx(v0**2 / (2 * 0.3 * G), rel=1e-6)
    only_mu = PlantSpec(effects=[], scatter=ScatterSpec(mu=0.2, torque_scale=0, striker_mu=0, restitution=0,
                                                        device_position=0, device_heading=0))
    rng = np.random.default_rng(5)
    ex = Plant(paper.slider, paper.device, only_mu).execute(cmd, np.zeros(3), rng)
    mu = 0.3 * ex.perturbation.mu_ratio
    assert ex.perturbation.mu_ratio != 1.0
    assert ex.final_pose[0] == pytest.approx(v0**2 / (2 * mu * G), rel=1e-6)


def test_tradeoff_says_why_multitap_plans_its_taps():
    """Issue 20: multitap-c3-s1.5 plans 2 taps and c3-s1 plans 6; the summary says why (the exact
    planner's plan as a fallback; the chain entered at cone 5)."""
    from taptraj.experiments.positioning import nominal_taps
    from taptraj.experiments.tradeoff import sweep

    setup = load_setup(PAPER_TASK)
    rows = {v.label: v for v in sweep(setup)[0]}
    taps, why = nominal_taps(setup, rows["multitap-c3-s1.5"])
    assert taps == 2 and "exact planner's plan" in why
    taps, why = nominal_taps(setup, rows["multitap-c3-s1"])
    assert taps == 6 and "enters cone 5 of the chain: 1 + 5 taps" in why


def test_every_tap_draws_the_same_numbers_even_when_the_striker_misses(paper):
    plant = Plant(paper.slider, paper.device)
    a, b = np.random.default_rng(3), np.random.default_rng(3)
    miss = plant.execute(Command(np.array([-0.07, 0.2, 0.0]), 0.5), np.zeros(3), a)
    assert miss.missed and np.array_equal(miss.final_pose, np.zeros(3))
    # one standard normal per scattered quantity of plant.scatter (docs/experiments.md): table mu, torque
    # scale, striker mu, restitution, device x and y (device_position is per world axis) and heading
    scattered = ["mu", "torque_scale", "striker_mu", "restitution", "device_x", "device_y", "device_heading"]
    assert len(ScatterSpec.model_fields) + 1 == len(scattered)  # the schema's keys, position counted per axis
    b.standard_normal(len(scattered))
    assert a.standard_normal() == b.standard_normal()
    # and a tap that lands draws the same count
    c, d = np.random.default_rng(4), np.random.default_rng(4)
    hit = plant.execute(Command(np.array([-0.07, 0.0, 0.0]), 0.3), np.zeros(3), c)
    assert not hit.missed
    d.standard_normal(len(scattered))
    assert c.standard_normal() == d.standard_normal()
    assert DRAWS_PER_TAP == len(scattered)  # the plant's constant says what it does


def test_the_camera_rounds_to_its_grid_and_has_its_noise():
    cam = Camera(CameraSpec(position_noise=2e-4, heading_noise=0.002, position_resolution=0, heading_resolution=0))
    rng = np.random.default_rng(0)
    obs = np.array([cam.observe([0.01, 0.0, 0.1], rng) for _ in range(4000)])
    assert obs.std(axis=0) == pytest.approx([2e-4, 2e-4, 0.002], rel=0.05)
    grid = Camera(CameraSpec(position_resolution=2.5e-4, heading_resolution=math.radians(0.25)))
    o = grid.observe([0.0101, 0.00004, 0.1], rng)
    assert np.allclose(o[:2] / 2.5e-4, np.round(o[:2] / 2.5e-4)) and np.isclose(o[2] / math.radians(0.25),
                                                                                  round(o[2] / math.radians(0.25)))


class _Counting:
    """A stateful policy around a real one: counts resets and raises after ``fail_at`` steps."""

    def __init__(self, inner, fail_at=None):
        self.inner, self.fail_at, self.resets, self.steps = inner, fail_at, 0, 0

    def reset(self):
        self.resets += 1
        self.steps = 0

    def step(self, pose, index=0):
        self.steps += 1
        if self.fail_at is not None and self.steps > self.fail_at:
            raise InfeasibleError("no tap from here")
        return self.inner.step(pose, index)


def test_stop_reasons_and_reset(paper):
    plant, camera = _ideal(paper)
    pol = _Counting(taptraj.policy(paper, "multitap"), fail_at=1)
    t = run_trial(paper, pol, plant, camera, np.random.default_rng(0), budget=10)
    assert t.stop is StopReason.INFEASIBLE and t.n_taps == 1 and "no tap from here" in t.message and not t.success
    t = run_trial(paper, _Counting(taptraj.policy(paper, "multitap")), plant, camera, np.random.default_rng(0), budget=2)
    assert t.stop is StopReason.BUDGET and t.n_taps == 2 and "budget of 2 taps" in t.message
    assert pol.resets == 1
    run_trial(paper, pol, plant, camera, np.random.default_rng(0), budget=10)
    assert pol.resets == 2


# --------------------------------------------------------------------------- the runner
def test_trial_streams_are_the_spawned_seed_sequences():
    kids = np.random.SeedSequence(7).spawn(5)
    for i, k in enumerate(kids):
        assert trial_rng(7, i).standard_normal() == np.random.default_rng(k).standard_normal()


def _strip_times(trials):
    out = []
    for t in trials:
        d = t.to_dict()
        d.pop("plan_time_s")
        for r in d["tap_records"]:
            r.pop("plan_time_s")
            for solve in r["solves"]:
                solve.pop("time_s")
        out.append(d)
    return out


@pytest.fixture(scope="module")
def jobs():
    setup = load_setup(PAPER_TASK)
    variants = [Variant("exact", "exact"), Variant("multitap", "multitap")]
    return jobs_for(setup, variants, 4, seed=11, budget=12)


@pytest.fixture(scope="module")
def serial(jobs):
    return run_jobs(jobs, workers=1)


def test_parallel_and_serial_runs_agree(jobs, serial):
    parallel = run_jobs(jobs, workers=2)
    assert _strip_times(parallel) == _strip_times(serial)
    assert [t.label for t in serial] == ["exact"] * 4 + ["multitap"] * 4
    # the same trial index meets the same first world for every planner (common random numbers)
    assert serial[0].taps[0].execution.perturbation.to_dict() == serial[4].taps[0].execution.perturbation.to_dict()


def test_parallel_and_serial_nlp_runs_agree():
    # the NLP keeps state between steps (its solution in effect) and is built with its nominal plan in
    # every process: its outcomes and IPOPT's iterations must not depend on the worker count either
    jobs = jobs_for(load_setup(PAPER_TASK), [Variant("nlp", "nlp")], 3, seed=11, budget=8)
    serial, parallel = run_jobs(jobs, workers=1), run_jobs(jobs, workers=2)
    assert _strip_times(parallel) == _strip_times(serial)
    solves = [s for t in serial for tap in t.taps for s in tap.solves]
    assert solves and all(s.ipopt_status and s.iterations >= 0 for s in solves)


def _same(a, b, rel=1e-9):
    """Equal, floats to ``rel`` (a Dask worker's BLAS rounds the slide table's spline differently)."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k], rel) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y, rel) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=rel, abs_tol=1e-15)
    return a == b


def test_a_local_dask_cluster_gives_the_same_numbers(jobs, serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        on_dask = run_jobs(jobs, dask=client)
        by_address = run_jobs(jobs[:2], dask=cl.scheduler_address)
    assert _same(_strip_times(on_dask), _strip_times(serial))
    assert _same(_strip_times(by_address), _strip_times(serial[:2]))
    assert not _same(_strip_times(on_dask), _strip_times(serial[::-1]))  # the comparison can fail


def test_variants_come_from_the_registry():
    rows, skipped = planner_variants(load_setup(PAPER_TASK))
    assert {r.kind for r in rows} | set(skipped) == set(PLANNERS)
    rows, skipped = planner_variants(load_setup(ROOT / "problems" / "square_positioning.yaml"))
    assert "multitap" not in skipped and "robust_nlp" in skipped and "axisymmetric" in skipped["robust_nlp"]
    rows, skipped = planner_variants(load_setup(PAPER_TASK), [PlannerKind.EXACT, PlannerKind.CONSERVATIVE])
    assert [r.kind for r in rows] == ["exact", "conservative"] and "--planners" in skipped["nlp"]


def test_planners_option_names_an_unknown_kind(tmp_path, capsys):
    assert main(["experiment", "positioning", str(PAPER_TASK), "--planners", "exact,nope", "--trials", "1",
                 "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--planners: unknown planner kind 'nope'" in err
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------- calibration
def _readme_calibration() -> dict:
    section = page("experiments.md")
    rows = re.findall(r"^\| (translation|rotation|velocity|spin) \| (mean|median|p90) \| ([\d.]+)% \|", section,
                      flags=re.MULTILINE)
    return {(q, s): float(v) / 100 for q, s, v in rows}


def test_the_readme_documents_the_plant_and_camera_defaults():
    text = page("experiments.md")
    block = yaml.safe_load(re.findall(r"```yaml\n(.*?)```", text, flags=re.S)[0])
    s = setup_from_dict({**read_yaml(PAPER_TASK), **block}, "README.md")
    assert s.plant == PlantSpec() and s.camera == CameraSpec()


def test_the_calibration_matches_the_paper_and_the_documented_table(paper):
    cal = calibrate(paper, Plant(paper.slider, paper.device), taps=400, seed=0)
    assert cal.matches, cal.to_dict()["bands"]
    documented = _readme_calibration()
    assert len(documented) == len(PAPER)
    for b in PAPER:
        assert cal.value(b) == pytest.approx(documented[(b.quantity, b.statistic)], abs=0.0006), b
    ideal = calibrate(paper, Plant(paper.slider, paper.device, PlantSpec.ideal()), taps=20, seed=0)
    assert max(s["max"] for s in ideal.stats.values()) < 1e-6 and not ideal.matches


# --------------------------------------------------------------------------- the Jacobian
@pytest.fixture(scope="module")
def commands(paper):
    model = TapModel.for_problem(paper)
    rng = np.random.default_rng(4)
    out = []
    k = model.cone(np.zeros(3), 0.0).half_width
    for _ in range(5):
        d = rng.uniform(0.004, 0.03)
        psi, heading = rng.uniform(-math.pi, math.pi, 2)
        pose = np.array([rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), heading])
        move = np.array([d * math.cos(psi), d * math.sin(psi), rng.uniform(-0.9, 0.9) * k * d])
        out.append((model.command(move, pose)[0], pose))
    return out


def test_the_closed_form_twist_is_rouths_and_its_jacobian_its_derivative(paper, commands):
    s, dev = paper.slider, paper.device
    for cmd, pose in commands:
        tj = disk_point_twist_jacobian(s, dev, cmd, pose)
        c = first_contact(s, dev, cmd, pose)
        imp = impact_on_body(s.body, pose, c.point, c.normal, cmd.velocity, dev.striker)
        assert tj.twist == pytest.approx([*imp.object_velocity, imp.object_omega], rel=1e-9, abs=1e-12)
        fd = np.zeros((3, 3))
        for j in range(3):
            d = np.zeros(3)
            d[j] = 1e-7
            hi = disk_point_twist_jacobian(s, dev, Command(cmd.pose + d, cmd.speed), pose).twist
            lo = disk_point_twist_jacobian(s, dev, Command(cmd.pose - d, cmd.speed), pose).twist
            fd[:, j] = (hi - lo) / 2e-7
        assert np.abs(tj.jacobian - fd).max() <= 1e-6 * np.abs(fd).max()


def test_the_jacobian_against_finite_differences_of_the_full_forward_model(paper, commands):
    for cmd, pose in commands[:3]:
        J = tap_jacobian(paper.slider, paper.device, cmd, pose)
        fd = forward_jacobian(paper.slider, paper.device, cmd, pose)
        assert np.abs(J.jacobian - fd).max() <= 1e-6 * np.abs(fd).max()
        # the device moved along its own heading changes nothing
        h = np.array([math.cos(cmd.pose[2]), math.sin(cmd.pose[2])])
        assert np.abs(J.jacobian[:, :2] @ h).max() <= 1e-9 * np.abs(J.jacobian).max()
        # the scaling law: twice the speed, four times the displacement and its derivatives
        J2 = tap_jacobian(paper.slider, paper.device, Command(cmd.pose, 2 * cmd.speed), pose)
        assert J2.jacobian == pytest.approx(4 * J.jacobian, rel=1e-6, abs=1e-9 * np.abs(J.jacobian).max())


# --------------------------------------------------------------------------- configuration and the CLI
def test_world_blocks_are_typed_with_key_paths(tmp_path):
    doc = read_yaml(PAPER_TASK)
    with pytest.raises(ConfigError, match=r"^x.yaml: plant.scatter.mux: unknown key \(did you mean 'mu'\?\)$"):
        setup_from_dict({**doc, "plant": {"scatter": {"mux": 0.1}}}, "x.yaml")
    with pytest.raises(ConfigError, match=r"x.yaml: camera.heading_noise: "):
        setup_from_dict({**doc, "camera": {"heading_noise": "a lot"}}, "x.yaml")
    s = setup_from_dict({**doc, "plant": {"effects": [{"name": "no_such"}]}}, "x.yaml")
    with pytest.raises(ConfigError, match=r"plant.effects\[0\].name: unknown effect 'no_such'"):
        Plant(s.problem.slider, s.problem.device, s.plant, "x.yaml: plant")
    s = setup_from_dict({**doc, "camera": {"heading_noise": "1deg"}}, "x.yaml", {"error_model": {"confidence": 3}})
    assert s.camera.heading_noise == pytest.approx(math.radians(1)) and s.problem.error_model.confidence == 3


def _run(args, capsys):
    try:
        code = main(args)
    except SystemExit as e:  # argparse refuses a malformed option before the command runs
        code = e.code
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_positioning_writes_the_report_and_results_keys(tmp_path, capsys):
    out = tmp_path / "pos"
    rrd = tmp_path / "pos.rrd"
    code, stdout, err = _run(["experiment", "positioning", str(PAPER_TASK), "--trials", "3", "--seed", "2", "--out",
                              str(out), "--calibration-taps", "20", "--rrd", str(rrd)], capsys)
    assert code == 0, err
    assert {p.name for p in out.iterdir()} == {"report.md", "results.json", "taps.png", "trials.png"}
    res = json.loads((out / "results.json").read_text())
    from taptraj.planners.registry import PLANNERS
    assert set(res["planners"]) == set(PLANNERS)  # every registered planner kind gets a row
    for row in res["planners"].values():
        assert {"trials", "success_rate", "taps_mean", "taps_std", "taps_max", "plan_time_s_per_tap"} <= set(row)
        assert row["trials"] == 3
    assert res["calibration"]["taps"] == 20 and res["seed"] == 2
    assert "| exact | 3 |" in (out / "report.md").read_text() and "exact" in stdout
    assert "enters cone" in res["planners"]["multitap"]["planned_why"]  # why multitap plans its taps
    assert "## Why the nominal plans have their taps" in (out / "report.md").read_text()
    from test_viz import read
    from taptraj.viz import schema

    logged = {p for p in read(rrd) if not p.startswith("__")}
    assert not [p for p in logged if schema.entity_for(p) is None]
    for kind in PLANNERS:  # every planner's trials, the NLP's included
        assert any(p.startswith(f"world/experiment/positioning/{kind}/trials/t002") for p in logged), kind
    for kind in ("nlp", "robust_nlp"):  # the receding-horizon rows say how often and how long they re-solved
        row = res["planners"][kind]
        assert 0 < row["resolve_rate"] <= 1 and row["resolve_time_s_per_tap"] > 0 and row["solves_per_tap"] >= 0.5
        assert row["plan_time_s_max"] >= row["plan_time_s_per_tap"] and isinstance(row["failures"], dict)
    assert res["planners"]["exact"]["resolve_rate"] is None
    assert "## Receding horizon" in (out / "report.md").read_text()
    # nothing is overwritten: the folder is not empty now
    code, _, err = _run(["experiment", "positioning", str(PAPER_TASK), "--trials", "1", "--out", str(out)], capsys)
    assert code == 2 and err.count("\n") == 1 and "not empty" in err


def test_cli_sensitivity_results_hold_the_jacobian_and_the_example(tmp_path, capsys):
    out = tmp_path / "sens"
    code, stdout, err = _run(["experiment", "sensitivity", str(PRECISION), "--out", str(out)], capsys)
    assert code == 0, err
    res = json.loads((out / "results.json").read_text())
    J = np.array(res["jacobian"])
    assert J.shape == (3, 3) and np.all(np.isfinite(J))
    assert set(res["example"]) >= {"device_error", "object_error"}
    assert res["example"]["device_error"] == pytest.approx([0.0075, 0.0075, math.radians(5)])
    assert np.array(res["example"]["object_error"]) == pytest.approx(J @ np.array(res["example"]["device_error"]))
    assert res["finite_difference_check"] < 1e-6 and (out / "heat_map.png").stat().st_size > 1000


@pytest.mark.parametrize("args, message", [
    (["positioning", "missing.yaml"], "missing.yaml: no such file"),
    (["positioning", str(PAPER_TASK), "--trials", "0"], "--trials: the number of trials must be in [1, 100000]"),
    (["positioning", str(PAPER_TASK), "--workers", "0"], "--workers: the number of workers must be in [1, 256]"),
    (["precision", str(PAPER_TASK), "--trials", "1"], "round_to_resolution"),
    (["tradeoff", str(PAPER_TASK), "--trials", "1", "--dask", "tcp://127.0.0.1:9"], "--dask tcp://127.0.0.1:9"),
])
def test_cli_errors_are_one_line_with_exit_code_2(args, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = _run(["experiment", *args], capsys)
    assert code == 2 and err.count("\n") == 1 and message in err, err
    assert not any(tmp_path.iterdir())  # nothing written


def test_cli_bad_world_block_names_the_key(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(PAPER_TASK.read_text() + "plant:\n  scatter: {mu: -1}\n")
    code, _, err = _run(["experiment", "positioning", str(bad), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "bad.yaml: plant.scatter.mu:" in err and err.count("\n") == 1


@pytest.mark.parametrize("module", ["taptraj.experiments.plant", "taptraj.experiments.camera",
                                    "taptraj.experiments.closed_loop", "taptraj.experiments.calibration",
                                    "taptraj.model.tap_sensitivity"])
def test_docstring_examples_run(module, monkeypatch):
    import doctest
    import importlib

    monkeypatch.chdir(ROOT)
    result = doctest.testmod(importlib.import_module(module))
    assert result.attempted > 0 and result.failed == 0


def test_an_ideal_worlds_perturbation_is_the_nominal_striker_and_no_offset():
    """No scatter: each tap's perturbation (as results.json writes it) is the identity, whatever the
    draws (the striker's own mu 0.155 and restitution 0.5 of problems/paper_positioning.yaml)."""
    from taptraj.problem import load_problem

    p = load_problem(Path(taptraj.__file__).resolve().parents[1] / "problems" / "paper_positioning.yaml")
    world = Plant(p.slider, p.device, PlantSpec.ideal())
    for seed in (0, 1):
        assert world.draw(np.random.default_rng(seed)).to_dict() == {
            "mu_ratio": 1.0, "torque_factor": 1.0, "striker_mu": 0.155, "restitution": 0.5,
            "device_offset": [0.0, 0.0, 0.0]}


def test_a_reading_on_the_tolerance_does_not_stop_the_loop():
    """The camera rounds headings to 0.25 deg: a reading of exactly 1.00 deg off stands for true
    errors from 0.875 to 1.125 deg, so the loop stops only on readings within the tolerance less
    half a step (and half a pixel's diagonal in position); success is judged on the true pose."""
    from taptraj.problem import Tolerance

    p = taptraj.load_problem("problems/paper_positioning.yaml")
    cam = Camera(CameraSpec(position_noise=0, heading_noise=0))
    seen = cam.reading_tolerance(p.tolerance)
    assert seen.heading == pytest.approx(p.tolerance.heading - math.radians(0.125), rel=1e-12)
    assert seen.position == pytest.approx(p.tolerance.position - 2.5e-4 / math.sqrt(2), rel=1e-12)
    wide = Camera(CameraSpec(position_resolution=0.01, heading_resolution=math.radians(10)))
    assert wide.reading_tolerance(p.tolerance) == Tolerance(p.tolerance.position / 2, p.tolerance.heading / 2)

    off = p.goal + np.array([0.0, 0.0, math.radians(1.05)])  # true: outside; read: 1.00 deg, on the bound
    asked = []

    class Stub:
        def step(self, pose, index=0):
            asked.append(np.asarray(pose).copy())
            return None  # "within the tolerance"

    start = replace(p, start=off)
    plant = Plant(p.slider, p.device, PlantSpec.ideal())
    t = run_trial(start, Stub(), plant, cam, np.random.default_rng(0), budget=3)
    assert t.stop is StopReason.REACHED and not asked and not t.success  # stopped on the reading
    t = run_trial(start, Stub(), plant, cam, np.random.default_rng(0), budget=3, stop_tolerance=seen)
    assert len(asked) == 1 and math.degrees(asked[0][2] - p.goal[2]) == pytest.approx(1.0, abs=1e-9)
