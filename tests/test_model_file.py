"""``taptraj diagnose DIR --write-model FILE.yaml``: the calibrated model file, and that it loads everywhere."""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from taptraj.cli import main
from taptraj.config import load_slider, load_tap_problem, read_yaml
from taptraj.diagnosis.result import Verdict
from taptraj.diagnosis.model_file import Calibration, model_document
from taptraj.errors import TaptrajError
from taptraj.problem import load_problem

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "problems" / "experiments"
PLANNING = "start: [0, 0, 0]\ngoal: [0.01, 0.0, 0.05]\ntolerance: {position: 0.001, heading: 1deg}\nmax_taps: 4\n"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def torque_model(tmp_path_factory):
    """The model file of the shipped torque_disk experiment (truth: torque_scale)."""
    path = tmp_path_factory.mktemp("model") / "torque.yaml"
    assert main(["diagnose", str(EXAMPLES / "torque_disk"), "--write-model", str(path), "--json"]) == 0
    return path


def test_the_model_file_holds_the_nominal_blocks_and_the_fitted_effect(torque_model):
    text = torque_model.read_text()
    doc = yaml.safe_load(text)
    exp = read_yaml(EXAMPLES / "torque_disk" / "experiment.yaml")
    for k in ("object", "surface", "striker"):
        assert doc[k] == exp[k]
    (e,) = doc["effects"]
    truth = json.loads((EXAMPLES / "torque_disk" / "truth.json").read_text())["effects"][0]
    assert e["name"] == truth["name"] == "torque_scale"
    assert e["values"]["scale"] == pytest.approx(truth["params"]["scale"], rel=0.15)
    assert "# +- " in text and "(1 sigma)" in text  # the uncertainty, as a comment


def test_the_model_file_loads_in_every_command(torque_model, tmp_path, capsys):
    slider = load_slider(torque_model)
    _, device = load_tap_problem(torque_model)
    scale = yaml.safe_load(torque_model.read_text())["effects"][0]["values"]["scale"]
    assert slider.friction.scale == pytest.approx(scale) and device.striker.mu == 0.3
    assert run(capsys, "slide", torque_model, "--v0", "0.3", "0", "--omega0", "2")[0] == 0
    assert run(capsys, "tap", torque_model, "--move", "0.01", "0", "0.02")[0] == 0
    assert run(capsys, "cone", torque_model)[0] == 0
    assert run(capsys, "inverse", torque_model, "--distance", "0.01", "--rotation", "0.02")[0] == 0
    problem = tmp_path / "problem.yaml"
    problem.write_text(torque_model.read_text() + PLANNING)
    p = load_problem(problem)
    assert p.effects == (("torque_scale", {"scale": scale}),)
    code, out, _ = run(capsys, "solve", problem, "--json")
    assert code == 0 and json.loads(out)["status"] == "solved"
    code, _, err = run(capsys, "experiment", "positioning", problem, "--trials", "1", "--calibration-taps", "0",
                       "--out", tmp_path / "out", "--json")
    assert code == 0, err


def test_existing_files_are_kept_unless_forced(torque_model, capsys):
    before = torque_model.read_text()
    code, _, err = run(capsys, "diagnose", EXAMPLES / "torque_disk", "--write-model", torque_model)
    assert code == 2 and "refusing to overwrite" in err and torque_model.read_text() == before


def test_none_writes_the_nominal_model_and_unexplained_refuses(tmp_path):
    blocks = read_yaml(EXAMPLES / "clean_disk" / "experiment.yaml")
    p = tmp_path / "nominal.yaml"
    p.write_text(model_document(blocks, Calibration(Verdict.NONE)))
    assert yaml.safe_load(p.read_text())["effects"] == []
    nominal = load_slider(p)
    assert nominal.law is None and nominal.mu == blocks["surface"]["mu"]
    with pytest.raises(TaptrajError, match="unexplained.*no calibrated model to write"):
        model_document(blocks, Calibration(Verdict.UNEXPLAINED), "exp")


def test_a_pair_is_written_with_both_effects(tmp_path):
    blocks = read_yaml(EXAMPLES / "clean_disk" / "experiment.yaml")
    cal = Calibration(Verdict.NAMED, ("impact_restitution", "torque_scale"),
                      {"impact_restitution": {"restitution": 0.7}, "torque_scale": {"scale": 1.8}},
                      {"impact_restitution": {"restitution": 0.02}, "torque_scale": {"scale": 0.05}})
    p = tmp_path / "pair.yaml"
    p.write_text(model_document(blocks, cal))
    slider, device = load_tap_problem(p)
    assert device.striker.restitution == 0.7 and slider.friction.scale == pytest.approx(1.8)
    assert np.isfinite(slider.acceleration(0.0, 0.1, 0.0, 1.0)).all()


def test_the_header_says_the_verdict_and_the_source(tmp_path):
    """The model file's first lines (from mutation testing: their wording was not checked)."""
    blocks = read_yaml(EXAMPLES / "clean_disk" / "experiment.yaml")
    none = model_document(blocks, Calibration(Verdict.NONE), "exp").splitlines()
    assert none[:2] == ["# Calibrated model written by taptraj diagnose --write-model from exp.",
                        "# Verdict: none: the nominal model explains the trials."]
    named = model_document(blocks, Calibration(Verdict.NAMED, ("torque_scale",), {"torque_scale": {"scale": 2.0}},
                                               {"torque_scale": {"scale": 0.1}})).splitlines()
    assert named[:2] == ["# Calibrated model written by taptraj diagnose --write-model.",
                         "# Verdict: named (torque_scale)."]
    assert "      scale: 2  # +- 0.1 (1 sigma)" in named


def test_a_calibration_as_json_names_each_effect_with_its_values():
    cal = Calibration(Verdict.NAMED, ("impact_restitution", "torque_scale"),
                      {"impact_restitution": {"restitution": 0.7}, "torque_scale": {"scale": 1.8}},
                      {"impact_restitution": {"restitution": 0.02}, "torque_scale": {"scale": 0.05}})
    assert cal.to_dict() == {"verdict": "named", "effects": [
        {"effect": "impact_restitution", "params": {"restitution": 0.7}, "sigma": {"restitution": 0.02}},
        {"effect": "torque_scale", "params": {"scale": 1.8}, "sigma": {"scale": 0.05}}]}
    assert Calibration(Verdict.NONE).to_dict() == {"verdict": "none", "effects": []}


def _diagnosis(verdict, effects=(), chosen=None):
    from taptraj.diagnosis.result import Channel, DiagnoseSettings, Diagnosis, Gap, Location, When
    from taptraj.model.effects import Stage

    loc = Location(Stage.BOTH, Channel.MIXED, When.NONE, {}, {}, {})
    gap = Gap(0.2, 0.05, 0.75, {}, {}, {}, {})
    return Diagnosis("exp", 12, [], loc, verdict, [chosen] if chosen else [], gap, DiagnoseSettings(), 1.0,
                     np.array([1e-4, 1e-4, 1e-3]), effects=effects, chosen=chosen)


def test_a_diagnosis_verdict_is_typed_and_its_json_text_is_the_same():
    """The verdict is a Verdict and the named effects a tuple; the JSON keeps ``effect`` as text
    (``a+b``, ``none``, ``unexplained``), and a pair's calibration splits its parameters."""
    from taptraj.diagnosis.result import Candidate
    from taptraj.diagnosis.model_file import calibration_of
    from taptraj.model.effects import Stage

    pair = ("impact_restitution", "torque_scale")
    c = Candidate(pair, Stage.BOTH, {"impact_restitution.restitution": 0.7, "torque_scale.scale": 1.8},
                  {"impact_restitution.restitution": 0.02, "torque_scale.scale": 0.05}, [], 10.0, 5.0, 1e-6,
                  11.0, 4.0, 0.8)
    d = _diagnosis(Verdict.NAMED, pair, c)
    assert d.verdict is Verdict.NAMED and d.effects == pair
    js = d.to_dict()
    assert js["effect"] == "impact_restitution+torque_scale" and js["verdict"] == "named"
    cal = calibration_of(d)
    assert cal.effects == pair and cal.params == {"impact_restitution": {"restitution": 0.7},
                                                  "torque_scale": {"scale": 1.8}}
    for v in (Verdict.NONE, Verdict.UNEXPLAINED):
        assert _diagnosis(v).to_dict()["effect"] == v.value == _diagnosis(v).to_dict()["verdict"]
    with pytest.raises(ValueError):
        _diagnosis(Verdict.NAMED)
    with pytest.raises(ValueError):
        _diagnosis(Verdict.UNEXPLAINED, ("torque_scale",), c)
