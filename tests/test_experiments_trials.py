"""A closed-loop trial that could not start: the policy of a variant refused the problem."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import taptraj
from taptraj.experiments.closed_loop import StopReason, unplanned_trial

ROOT = Path(__file__).resolve().parents[1]


def test_an_unplanned_trial_stays_at_its_start():
    """No taps: it ends where it started, and its error is the start's: 10 mm and 10 deg from the
    paper's goal (problems/paper_positioning.yaml), outside the tolerance."""
    problem = taptraj.load_problem(ROOT / "problems" / "paper_positioning.yaml")
    t = unplanned_trial(problem, "robust_nlp", 4, "the planner needs an axisymmetric object")
    assert t.stop is StopReason.INFEASIBLE and t.label == "robust_nlp" and t.index == 4
    assert t.message == "the planner needs an axisymmetric object" and t.n_taps == 0
    assert not t.success and not t.observed_success and t.expected_taps is None
    start, goal = np.asarray(problem.start, float), np.asarray(problem.goal, float)
    assert t.final_pose == pytest.approx(start) and t.final_observed == pytest.approx(start)
    assert t.goal.dtype == float and t.goal == pytest.approx(goal)
    assert t.error.position == pytest.approx(float(np.hypot(*(goal - start)[:2])), rel=1e-12)
    assert abs(t.error.heading) == pytest.approx(abs(goal[2] - start[2]), rel=1e-12)
    t.final_pose[0] += 1.0  # its poses are its own
    assert problem.start[0] == pytest.approx(start[0])


def test_an_unplanned_trial_at_the_goal_succeeds():
    """A start already within the tolerance of the goal needs no tap: the trial is a success."""
    problem = taptraj.load_problem(ROOT / "problems" / "paper_positioning.yaml")
    near = problem.goal + np.array([0.3 * problem.tolerance.position, 0.0, 0.0])
    at_goal = replace(problem, start=near)
    t = unplanned_trial(at_goal, "exact", 0, "")
    assert t.success and t.error.position == pytest.approx(0.3 * problem.tolerance.position)


def test_a_trial_as_json_holds_where_each_tap_left_the_object():
    """A trial's JSON (``tap_records``): ``true_pose`` the pose before each tap (the world's; the start for the
    first, the previous tap's rest pose after), the execution's own rest pose after it, in a
    noisy world where the observed poses differ from the true ones."""
    from taptraj.experiments.camera import Camera, CameraSpec
    from taptraj.experiments.closed_loop import run_trial
    from taptraj.experiments.plant import Plant, PlantSpec

    problem = taptraj.load_problem(ROOT / "problems" / "paper_positioning.yaml")
    plant = Plant(problem.slider, problem.device, PlantSpec())
    camera = Camera(CameraSpec())
    t = run_trial(problem, taptraj.policy(problem, "exact"), plant, camera, np.random.default_rng(2), budget=4)
    d = t.to_dict()
    assert t.n_taps >= 1 and d["taps"] == t.n_taps == len(d["tap_records"])
    before = np.asarray(problem.start, float)
    for tap, js in zip(t.taps, d["tap_records"]):
        assert js["true_pose"] == pytest.approx(before.tolist(), abs=1e-12)
        assert js["execution"]["final_pose"] == pytest.approx(tap.execution.final_pose.tolist(), abs=1e-12)
        assert js["observed_pose"] == pytest.approx(tap.observed_pose.tolist(), abs=1e-12)
        before = tap.execution.final_pose
    assert d["final_pose"] == pytest.approx(before.tolist(), abs=1e-12)
    assert any(np.max(np.abs(tap.observed_pose - tap.true_pose)) > 1e-6 for tap in t.taps)  # the camera's noise


def test_the_precision_study_summarises_errors_by_hand():
    """Median, mean, 90th percentile (linear between order statistics) and maximum of five errors;
    none: every entry NaN."""
    import math

    from taptraj.experiments.precision import _stats

    s = _stats(np.array([4.0, 1.0, 10.0, 3.0, 2.0]))
    assert s == {"median": 3.0, "mean": 4.0, "p90": pytest.approx(4.0 + 0.6 * (10.0 - 4.0)), "max": 10.0}
    assert all(math.isnan(v) for v in _stats(np.array([])).values())


def test_the_precision_study_tests_the_conjecture_on_its_trials(tmp_path, monkeypatch, capsys):
    """`experiment precision` on the rounded device (one trial of the exact planner, the paper's
    row): results.json's conjecture agrees with itself (one trial: ``better`` is whether its final
    errors lie below the device's median errors, ``ratio`` their quotients) and the report shows it."""
    import json

    import taptraj.experiments.precision as precision
    from taptraj.cli import main

    every = precision.planner_variants
    monkeypatch.setattr(precision, "planner_variants",
                        lambda setup: ([v for v in every(setup)[0] if v.label == "exact"], {}))
    out = tmp_path / "prec"
    code = main(["experiment", "precision", str(ROOT / "problems" / "precision_positioning.yaml"), "--trials", "1",
                 "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    res = json.loads((out / "results.json").read_text())
    c = res["conjecture"]["exact"]
    dev_p, dev_h = c["device_position"]["median"], c["device_heading"]["median"]
    obj_p, obj_h = c["object_position"]["median"], c["object_heading"]["median"]
    assert c["object_position"]["max"] == obj_p == c["object_position"]["mean"]  # one trial
    assert c["better"] == float(obj_p < dev_p and obj_h < dev_h)
    assert c["ratio"] == pytest.approx({"position": obj_p / dev_p, "heading": obj_h / dev_h})
    assert c["device_position"]["max"] >= c["device_position"]["p90"] >= dev_p > 0
    assert (out / "conjecture.png").stat().st_size > 0 and "onjecture" in (out / "report.md").read_text()
