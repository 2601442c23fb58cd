"""The self-calibrating closed loop (taptraj.adaptation): films in the diagnosis's format, the
prediction error, switching models on what the diagnosis says, the command's outputs."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from taptraj.adaptation import loop
from taptraj.adaptation.loop import AdaptSettings, Learner, TapRecord, run_adaptive_trial
from taptraj.cli import main
from taptraj.config import read_yaml
from taptraj.diagnosis.diagnose import Verdict
from taptraj.diagnosis.experiment import load_experiment
from taptraj.diagnosis.model_file import Calibration
from taptraj.experiments.camera import Camera
from taptraj.experiments.setup import setup_from_dict
from taptraj.model.device import Command

ROOT = Path(__file__).resolve().parents[1]
TORQUE = ROOT / "problems" / "adapt_torque_scale.yaml"


@pytest.fixture(scope="module")
def setup():
    return setup_from_dict(read_yaml(TORQUE), str(TORQUE))


def test_films_are_an_experiment_the_diagnosis_reads(setup, tmp_path):
    plant = setup.make_plant()
    rng = np.random.default_rng(1)
    films = []
    for k in range(6):
        pose0 = np.array([0.01 * k, 0.0, 0.1 * k])
        cmd = Command(np.array([pose0[0] - 0.07, 0.002 * (k - 3), 0.0]), 0.2 + 0.02 * k)
        ex = plant.execute(cmd, pose0, rng, keep_slide=True)
        t, poses, t_tap = loop.film(ex, Camera(setup.camera.model_copy(update={"position_resolution": 0.0,
                                                                             "heading_resolution": 0.0})),
                                    AdaptSettings(), rng)
        noise = np.array([1e-4, 1e-4, math.radians(0.1)])  # the camera's 1-sigma
        before = t < t_tap
        assert np.all(np.abs(poses[before].mean(axis=0) - pose0) < 5 * noise / math.sqrt(before.sum()))  # at rest
        assert np.all(np.abs(poses[-1] - ex.final_pose) < 5 * noise)  # at rest after the slide
        films.append((t, poses, loop.tap_entry(setup.problem, cmd, pose0, t_tap)))
    loop.write_experiment(tmp_path, setup, films, 500.0)
    exp = load_experiment(tmp_path)
    assert len(exp.trials) == 6 and exp.model.slider.torque_scale == 1.0
    for tr in exp.trials:  # on the disk's rim, the normal towards its centre (a disk's normals pass through it)
        assert np.hypot(*tr.tap.point) == pytest.approx(0.05) and np.allclose(tr.tap.normal, -tr.tap.point / 0.05)


def test_prediction_error_in_percent():
    r = TapRecord(0, np.zeros(3), np.array([0.0105, 0.0, 0.06]), np.array([0.010, 0.0, 0.05]))
    pos, rot = r.errors()
    assert pos == pytest.approx(5.0) and rot == pytest.approx(20.0)
    still = TapRecord(0, np.zeros(3), np.array([0.01, 0.0, 0.001]), np.array([0.01, 0.0, 0.001]))
    assert still.errors()[0] == 0.0 and math.isnan(still.errors()[1])  # turned less than MIN_ROTATION


def test_oracle_predicts_the_torque_the_nominal_model_misses(setup):
    st = AdaptSettings(trials=1, goals=1, min_taps=1000)
    nominal = run_adaptive_trial(setup, st, "nominal", 0)
    oracle = run_adaptive_trial(setup, st, "oracle", 0)
    # the same world for both: the first tap starts from the same pose
    assert np.allclose(nominal.taps[0].pose0, oracle.taps[0].pose0)
    rot = {t.arm: np.nanmean([r.errors()[1] for r in t.taps]) for t in (nominal, oracle)}
    # 2.17 times the torque the nominal model believes: it over-predicts every rotation by tens of %
    assert rot["nominal"] > 20 and rot["oracle"] < 10
    assert oracle.goals[0].success and oracle.goals[0].n_taps <= nominal.goals[0].n_taps


@pytest.mark.parametrize("verdict, effects, calibrated", [
    (Verdict.NAMED, ("torque_scale",), True), (Verdict.UNEXPLAINED, (), False), (Verdict.NONE, (), False)])
def test_the_learner_plans_on_what_the_diagnosis_found(setup, monkeypatch, verdict, effects, calibrated):
    cal = Calibration(verdict, effects, {e: {"scale": 2.1} for e in effects}, {e: {"scale": 0.1} for e in effects})
    monkeypatch.setattr(loop, "load_experiment", lambda *a, **k: None)
    monkeypatch.setattr(loop, "diagnose", lambda *a, **k: type("D", (), {"trials": 6})())
    monkeypatch.setattr(loop, "calibration_of", lambda d: cal)
    learner = Learner(setup, AdaptSettings(min_taps=6, every=3), "adapted", 0)
    learner.films = [None] * 5
    assert not learner.due()
    learner.films = [None] * 6
    monkeypatch.setattr(loop, "write_experiment", lambda *a: None)
    assert learner.due()
    learner.calibrate()
    assert not learner.due() and learner.identified[-1].after_taps == 6
    learner.films = [None] * 9
    assert learner.due()
    if calibrated:
        assert learner.problem.effects == (("torque_scale", {"scale": 2.1}),)
        assert learner.problem.slider.friction.scale == 2.1
    else:
        assert learner.problem is learner.nominal and learner.problem.effects == ()


def test_the_command_writes_its_report(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["experiment", "adapt", str(TORQUE), "--trials", "1", "--goals", "1", "--min-taps", "1000",
                 "--out", str(out), "--rrd", str(tmp_path / "adapt.rrd"), "--json"])
    assert code == 0
    r = json.loads(capsys.readouterr().out)
    assert set(r["adaptation"]) == {"nominal", "adapted", "oracle"}
    for arm in r["adaptation"].values():
        assert {"success_rate", "taps_mean", "prediction_error"} <= set(arm)
        assert all({"taps_observed", "position", "rotation"} <= set(q) for q in arm["prediction_error"])
    assert r["identified"] == [] and json.loads((out / "results.json").read_text())["targets"]
    assert (out / "prediction_error.png").stat().st_size > 0 and "| adapted |" in (out / "report.md").read_text()
    assert (tmp_path / "adapt.rrd").stat().st_size > 0


def test_a_world_without_effects_is_refused(tmp_path, capsys):
    doc = yaml.safe_load(TORQUE.read_text())
    doc["plant"]["effects"] = []
    p = tmp_path / "none.yaml"
    p.write_text(yaml.safe_dump(doc))
    assert main(["experiment", "adapt", str(p), "--out", str(tmp_path / "o")]) == 2
    assert "plant.effects: empty" in capsys.readouterr().err and not (tmp_path / "o").exists()


def test_too_few_taps_for_the_late_errors_read_n_a_not_nan(tmp_path, capsys):
    """One goal of at most 2 taps: no arm observes AFTER taps, so the late errors have no tap to
    average; the table and the report say n/a (no 'nan', no 'n/a%'), the other cells are
    results.json's numbers."""
    out = tmp_path / "out"
    assert main(["experiment", "adapt", str(TORQUE), "--trials", "1", "--goals", "1", "--budget", "2",
                 "--min-taps", "1000", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    report = (out / "report.md").read_text()
    assert "nan" not in text.lower() and "nan" not in report.lower()
    assert "n/a%" not in report and "xn/a" not in report
    saved = json.loads((out / "results.json").read_text())["adaptation"]
    for arm in ("nominal", "adapted", "oracle"):
        row = next(line for line in text.splitlines() if line.startswith(arm + " "))
        cells = row.split()
        overall = saved[arm]["prediction_error_overall"]
        assert saved[arm]["prediction_error_after_10"]["taps"] == 0
        assert cells[4] == f"{overall['position']:.1f}%" and cells[6] == f"{overall['rotation']:.1f}%", row
        assert cells[5] == cells[7] == "n/a", row


def test_workers_give_the_serial_result(tmp_path, capsys):
    """--workers 2 (its help: "the result does not depend on it") returned Slides whose dense solutions
    held a lambda and failed to pickle: an internal error. Now the same JSON as one process."""
    runs = []
    for workers in ("1", "2"):
        assert main(["experiment", "adapt", str(TORQUE), "--trials", "2", "--goals", "1", "--budget", "2",
                     "--min-taps", "1000", "--workers", workers, "--out", str(tmp_path / workers), "--json"]) == 0
        r = json.loads(capsys.readouterr().out)
        r.pop("settings")  # the same settings: workers is not one of them
        runs.append(r)
    assert runs[0] == runs[1]
