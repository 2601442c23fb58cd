"""Planning problems from YAML: the schema, its one-line errors, and the shipped files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import taptraj
from taptraj.cli import main
from taptraj.errors import ConfigError
from taptraj.planners.tapmodel import TapModel
from taptraj.problem import PlannerKind, SubgoalChoice, load_problem, problem_from_dict

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = sorted((ROOT / "problems").glob("*_positioning.yaml")) + sorted((ROOT / "problems").glob("*infeasible*.yaml"))
PAPER = ROOT / "problems" / "paper_positioning.yaml"


def _doc() -> dict:
    return yaml.safe_load(PAPER.read_text())


def _error(doc, tmp_path) -> str:
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError) as e:
        load_problem(path)
    msg = str(e.value)
    assert msg.startswith(f"{path}: ") and "\n" not in msg
    return msg[len(str(path)) + 2:]


def test_every_shipped_problem_loads():
    assert len(PROBLEMS) >= 7
    for path in PROBLEMS:
        p = load_problem(path)
        assert p.source == str(path) and p.max_taps >= 1 and p.tolerance.position > 0


def test_the_paper_problem():
    p = load_problem(PAPER)
    assert p.goal == pytest.approx([0.01, 0.0, math.radians(10)])
    assert p.tolerance.position == 0.001 and p.tolerance.heading == pytest.approx(math.radians(1))
    assert p.kind is PlannerKind.EXACT and p.planner.closest_to is SubgoalChoice.CURRENT
    assert (p.error_model.translation, p.error_model.rotation, p.error_model.confidence) == (0.07, 0.2, 2.0)
    # as in the paper: one 10 mm tap gives about a third of the task's 10 degrees
    cone = TapModel(p).cone(p.start, 0.0)
    assert math.degrees(cone.half_width * 0.010) == pytest.approx(10 / 3, rel=0.01)


def test_defaults_and_shorthands(tmp_path):
    doc = _doc()
    for key in ("start", "max_taps", "error_model", "planner"):
        doc.pop(key)
    p = problem_from_dict(doc)
    assert p.start.tolist() == [0, 0, 0] and p.max_taps == 8 and p.kind is PlannerKind.EXACT
    assert p.error_model.lateral == 0.0 and p.device.round_to_resolution is False
    doc["planner"] = "multitap"
    assert problem_from_dict(doc).kind is PlannerKind.MULTITAP
    doc["start"] = [0.001, -0.002, "-5deg"]
    doc["planner"] = {"kind": "conservative", "closest_to": "goal", "inset": 0.1}
    p = problem_from_dict(doc)
    assert p.start == pytest.approx([0.001, -0.002, math.radians(-5)]) and p.planner.inset == 0.1
    q = p.with_planner("exact")
    assert q.kind is PlannerKind.EXACT and q.slider is p.slider and q.device is p.device  # the same models
    assert p.with_planner(PlannerKind.CONSERVATIVE) is p


@pytest.mark.parametrize("edit, expected", [
    (lambda d: d.update(tolerence=d.pop("tolerance")), "tolerence: unknown top-level key (did you mean 'tolerance'?)"),
    (lambda d: d.pop("goal"), "goal: missing"),
    (lambda d: d["tolerance"].pop("heading"), "tolerance.heading: missing"),
    (lambda d: d.update(goal=[0.01, 0.0, "10dgr"]), "goal: "),
    (lambda d: d.update(goal=[0.01, 0.0]), "goal: "),
    (lambda d: d.update(start=["a", 0.0, 0.0]), "start: "),
    (lambda d: d.update(max_taps=0), "max_taps: "),
    (lambda d: d["error_model"].update(translation=-0.1), "error_model.translation: "),
    (lambda d: d["error_model"].update(sigma=1), "error_model.sigma: unknown key"),
    (lambda d: d.update(planner={"kind": "greedy"}), "planner.kind: unknown kind 'greedy'"),
    (lambda d: d.update(planner={"kind": "exact", "inset2": 0.1}), "planner.inset2: unknown key"),
    (lambda d: d.update(planner={"kind": "exact", "closest_to": "start"}), "planner.closest_to: "),
    (lambda d: d.update(planner={"kind": "multitap", "cones": 0}), "planner.cones: "),
    (lambda d: d["striker"].update(round_to_resolution="maybe"), "striker.round_to_resolution: "),
    (lambda d: d.pop("striker"), "striker: missing"),
    (lambda d: d["object"].pop("radius"), "object.radius: missing"),
])
def test_errors_name_the_file_and_the_key(edit, expected, tmp_path):
    doc = _doc()
    edit(doc)
    assert _error(doc, tmp_path).startswith(expected)


def test_cli_reports_bad_files_in_one_line(tmp_path, capsys):
    doc = _doc()
    doc["tolerance"]["postion"] = 0.001
    path = tmp_path / "typo.yaml"
    path.write_text(yaml.safe_dump(doc))
    assert main(["solve", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{path}: tolerance.postion: unknown key" in err and "Traceback" not in err
    assert main(["solve", str(tmp_path / "none.yaml")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_api_exports_are_lazy_and_typed():
    assert taptraj.load_problem is load_problem
    from taptraj.solving import policy, solve

    assert taptraj.solve is solve and taptraj.policy is policy
    with pytest.raises(AttributeError):
        taptraj.no_such_thing  # noqa: B018


def test_tolerance_and_error_model():
    p = load_problem(PAPER)
    tol = p.tolerance
    e = tol.error([0.0, 0.0, math.radians(359.5)], [0.0, 0.0, 0.0])  # headings wrap
    assert e.heading == pytest.approx(math.radians(0.5)) and tol.holds([0.0006, 0.0008, 0.0], [0, 0, 0])
    assert not tol.holds([0.0006, 0.0009, 0.0], [0, 0, 0])
    assert p.error_model.semi_axes(-0.01, 0.1) == pytest.approx([2 * 0.07 * 0.01, 2 * 0.2 * 0.1])
    assert np.all(p.error_model.coefficients == [0.14, 0.4])
