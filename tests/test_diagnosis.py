"""Sim-to-real diagnosis: the experiment format, twist estimation, the diagnosis, its commands."""

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from cases import G
from taptraj.cli import main
from taptraj.diagnosis.diagnose import diagnose
from taptraj.diagnosis.result import DiagnoseSettings
from taptraj.diagnosis.experiment import Trial, load_experiment
from taptraj.diagnosis.measure import measure, noise_scale, pose_noise
from taptraj.diagnosis.synth import SynthSettings, synthesize

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "problems" / "experiments"
DATA = Path(os.environ.get("TAPTRAJ_DATA", ROOT.parent / "shared" / "data"))
BLOCKS = yaml.safe_load((ROOT / "problems" / "disk_tap.yaml").read_text())


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A clean 8-trial tapped experiment to corrupt."""
    folder = tmp_path_factory.mktemp("exp") / "small"
    synthesize(folder, BLOCKS, [], SynthSettings(trials=8), seed=5)
    return folder


def _copy(small, tmp_path):
    dst = tmp_path / "exp"
    shutil.copytree(small, dst)
    return dst


def _edit_yaml(folder, fn):
    p = folder / "experiment.yaml"
    doc = yaml.safe_load(p.read_text())
    fn(doc)
    p.write_text(yaml.safe_dump(doc, sort_keys=False))


def _edit_csv(folder, name, fn):
    p = folder / name
    lines = p.read_text().splitlines()
    p.write_text("\n".join(fn(lines)) + "\n")


# --------------------------------------------------------------------------- format and loading
def test_load_a_good_experiment(small):
    e = load_experiment(small)
    assert len(e.trials) == 8 and e.tapped and not e.skipped
    tr = e.trials[0]
    assert tr.pose.shape == (len(tr.t), 3) and tr.rest_pose is not None and tr.start == tr.tap.time


@pytest.mark.parametrize("corrupt, message", [
    (lambda f: _edit_csv(f, "trial_002.csv", lambda ls: ["t,x,y"] + [",".join(l.split(",")[:3]) for l in ls[1:]]),
     "trial_002.csv: row 1: missing column 'theta'"),
    (lambda f: _edit_csv(f, "trial_002.csv", lambda ls: ls[:4] + [ls[4].rsplit(",", 1)[0] + ",nan"] + ls[5:]),
     "trial_002.csv: row 5: theta = 'nan' is not a finite number"),
    (lambda f: _edit_csv(f, "trial_002.csv", lambda ls: ls[:6] + [ls[4]] + ls[7:]),
     "trial_002.csv: row 7: time t = 0.006 s does not increase"),
    (lambda f: _edit_csv(f, "trial_002.csv", lambda ls: ls[:1] + ls[10:]),
     "sample(s) before the impact"),
    (lambda f: _edit_csv(f, "trial_002.csv", lambda ls: ls[:13]),
     "sample(s) after the impact"),
    (lambda f: (f / "trial_002.csv").unlink(), "trials[2].file: trial_002.csv: no such file"),
    (lambda f: _edit_yaml(f, lambda d: d["trials"][2]["tap"].update(
        striker_velocity=[-v for v in d["trials"][2]["tap"]["striker_velocity"]])),
     "trials[2].tap.striker_velocity: the striker is not approaching"),
    (lambda f: _edit_yaml(f, lambda d: d.update(bogus=1)), "experiment.yaml: bogus: unknown key"),
    (lambda f: _edit_yaml(f, lambda d: d["object"].update(radius=-1)), "object.radius"),
    (lambda f: _edit_yaml(f, lambda d: d.update(striker=None)), "cannot be null"),
    (lambda f: _edit_yaml(f, lambda d: d["trials"][1].update(tap=None)), "trials.[1]"),
])
def test_bad_data_is_one_line_naming_file_and_row(small, tmp_path, capsys, corrupt, message):
    f = _copy(small, tmp_path)
    corrupt(f)
    code, out, err = run(capsys, "diagnose", f)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("taptraj diagnose: error: ")
    assert message in err.replace("trials[1]", "trials.[1]") or message in err, err


def test_a_trial_that_does_not_move_is_used_not_refused(small, tmp_path, capsys):
    """A tap that barely moved the object is information (the fit uses it), never a refusal."""
    f = _copy(small, tmp_path)
    _edit_csv(f, "trial_002.csv", lambda ls: ls[:1] + [f"{0.002 * i:.3f},0,0,0" for i in range(60)])
    _edit_yaml(f, lambda d: d["trials"][2]["tap"].update(time=0.02))
    code, out, err = run(capsys, "diagnose", f, "--json", "--replicates", "4")
    assert code == 0, err
    r = json.loads(out)
    assert r["trials"] == 8 and not r["skipped"]
    assert any("trial_002" in n for n in r["notes"])  # left out of the gap scalar, with a note


def test_skip_bad_warns_and_goes_on(small, tmp_path, capsys):
    f = _copy(small, tmp_path)
    _edit_csv(f, "trial_003.csv", lambda ls: ls[:4] + ["0.1,nan,0,0"] + ls[5:])
    code, out, err = run(capsys, "diagnose", f, "--skip-bad", "--json", "--replicates", "4")
    assert code == 0
    assert "warning: skipping trial trial_003:" in err and "row 5" in err
    r = json.loads(out)
    assert r["trials"] == 7 and r["skipped"][0]["id"] == "trial_003"


# --------------------------------------------------------------------------- measurement
def test_twist_and_rest_from_analytic_poses():
    """Pure translation at constant deceleration mu g (no model involved): x = v0 t - mu g t^2 / 2."""
    mu, v0, rate = 0.3, 0.4, 500.0
    t_stop = v0 / (mu * G)
    t = np.arange(0, t_stop + 0.05, 1 / rate)
    tau = np.minimum(t, t_stop)
    x = v0 * tau - mu * G * tau**2 / 2
    rng = np.random.default_rng(0)
    pose = np.column_stack([x, 0.5 * x, np.full_like(x, 0.2)]) + rng.normal(0, 1e-4, (len(t), 3)) * [1, 1, 0.01]
    tr = Trial("a", Path("a.csv"), t, pose, None, 0.0)
    m = measure(tr, rho=0.035)
    sd = np.sqrt(np.diag(m.twist_cov))
    assert abs(m.twist0[0] - v0) < 4 * sd[0] + 1e-3 and abs(m.twist0[1] - v0 / 2) < 4 * sd[1] + 1e-3
    assert m.final_pose[:2] == pytest.approx([x[-1], x[-1] / 2], abs=1e-4)
    assert m.stop_time == pytest.approx(t_stop, abs=4 / rate)
    assert m.sigma[0] == pytest.approx(1e-4, rel=0.2)
    assert noise_scale(np.zeros(10)) == 0.0


# --------------------------------------------------------------------------- the diagnosis
def _truth(folder):
    t = json.loads((folder / "truth.json").read_text())["effects"]
    return t[0]["name"] if t else "none"


@pytest.mark.parametrize("name", ["torque_disk", "restitution_disk", "clean_disk"])
def test_shipped_examples_are_diagnosed_right(name, capsys):
    folder = EXAMPLES / name
    code, out, _ = run(capsys, "diagnose", folder, "--json")
    assert code == 0
    r = json.loads(out)
    assert set(r["location"]) >= {"stage", "channel"} and set(r["gap"]) >= {"before", "after", "shrink"}
    assert r["effect"] == _truth(folder)
    assert r["verdict"] == ("none" if r["effect"] == "none" else "named")
    if r["effect"] == "none":
        assert r["location"] == {**r["location"], "stage": "none", "channel": "none"} and r["ranking"] == []
        return
    best = r["ranking"][0]
    assert set(best) >= {"effect", "params", "heldout_gap"} and best["effect"] == r["effect"]
    assert r["gap"]["shrink"] == pytest.approx(1 - r["gap"]["after"] / r["gap"]["before"])
    assert r["gap"]["shrink"] > 0.7
    stage = {"torque_disk": "sliding", "restitution_disk": "impact"}[name]
    assert r["location"]["stage"] == stage
    truth = json.loads((folder / "truth.json").read_text())["effects"][0]["params"]
    for k, v in truth.items():  # the fitted parameter is near the truth (the twist noise biases it a little)
        assert best["params"][k] == pytest.approx(v, rel=0.15)


def test_same_result_whatever_the_worker_count():
    exp = load_experiment(EXAMPLES / "restitution_disk")
    a = diagnose(exp, DiagnoseSettings(seed=3, workers=1)).to_dict()
    b = diagnose(exp, DiagnoseSettings(seed=3, workers=2)).to_dict()
    for r in (a, b):
        r.pop("seconds")
        r["settings"].pop("workers")
    assert a == b


def test_report_and_recording(tmp_path, capsys):
    rep, rrd = tmp_path / "r.md", tmp_path / "d.rrd"
    code, out, _ = run(capsys, "diagnose", EXAMPLES / "restitution_disk", "--report", rep, "--rrd", rrd)
    assert code == 0 and "report" in out
    text = rep.read_text()
    assert "Which: impact_restitution" in text and "r_profiles.png" in text
    for f in ("r_profiles.png", "r_residuals.png", "r_ranking.png"):
        assert (tmp_path / f).read_bytes()[:4] == b"\x89PNG"
    from test_viz import read, verify
    from taptraj.viz import schema

    verify(rrd)
    logged = [p for p in read(rrd) if not p.startswith("__")]
    assert all(schema.entity_for(p) is not None for p in logged)
    assert any(p.startswith("world/diagnosis/run/trials/trial_000/") for p in logged)
    assert "diagnosis/run/estimates/restitution" in logged and "diagnosis/run/report" in logged
    # nothing is overwritten without --force
    code, _, err = run(capsys, "diagnose", EXAMPLES / "restitution_disk", "--report", rep)
    assert code == 2 and "refusing to overwrite" in err


# --------------------------------------------------------------------------- synth
def test_synth_writes_the_format_and_hides_the_label(tmp_path, capsys):
    out = tmp_path / "s"
    code, text, _ = run(capsys, "synth", out, "--problem", ROOT / "problems" / "disk_tap.yaml", "--effect",
                        "torque_scale", "--param", "scale=2.5", "--trials", "6", "--seed", "4")
    assert code == 0 and "truth.json" in text
    doc = yaml.safe_load((out / "experiment.yaml").read_text())
    assert "torque_scale" not in (out / "experiment.yaml").read_text()
    assert doc["surface"] == BLOCKS["surface"] and len(doc["trials"]) == 6
    assert json.loads((out / "truth.json").read_text())["effects"][0]["params"] == {"scale": 2.5}
    assert load_experiment(out).trials[5].t[0] == 0.0
    code, _, err = run(capsys, "synth", out, "--problem", ROOT / "problems" / "disk_tap.yaml")
    assert code == 2 and "refusing to overwrite" in err
    for bad, msg in ((["--effect", "tilt"], "unknown effect 'tilt'"), (["--param", "x"], "NAME=VALUE"),
                     (["--effect", "torque_scale", "--param", "scale=99"], "outside")):
        code, _, err = run(capsys, "synth", tmp_path / "t", "--problem", ROOT / "problems" / "disk_tap.yaml", *bad)
        assert code == 2 and msg in err, err


def test_untapped_synth_is_diagnosed_on_the_sliding_stage(tmp_path):
    out = tmp_path / "u"
    synthesize(out, BLOCKS, [("support_friction", {"mu_ratio": 1.4})], SynthSettings(trials=10, taps=False), seed=1)
    d = diagnose(load_experiment(out), DiagnoseSettings(folds=3, screen=2))
    assert d.location.stage.value == "sliding" and "impact" not in d.location.chi2
    assert d.effect == "support_friction"
    assert d.ranking[0].params["mu_ratio"] == pytest.approx(1.4, rel=0.05)
    # the JSON's keys as docs/diagnosis.md lists them
    doc = d.to_dict()
    assert {"verdict", "effect", "location", "noise", "ranking", "residual_p", "gap", "notes", "trials",
            "skipped"} <= set(doc)
    assert {"stage", "channel", "when", "tests", "p_values", "chi2", "channels", "profile"} <= set(doc["location"])
    assert set(doc["location"]["tests"]) == {"sliding"}  # per stage; untapped trials have no impact stage
    assert {"effect", "effects", "stage", "params", "sigma", "at_bound", "improvement", "p_value", "p_holm",
            "heldout_improvement", "excess_shrink", "heldout_gap"} <= set(doc["ranking"][0])
    assert {"before", "after", "shrink", "excess_shrink", "channels", "paper"} <= set(doc["gap"])
    assert doc["gap"]["shrink"] == pytest.approx(1 - doc["gap"]["after"] / doc["gap"]["before"])


# --------------------------------------------------------------------------- real data
def test_real_cube_tosses(tmp_path):
    src = DATA / "cube_toss"
    if not (src / "experiment.yaml").is_file():
        pytest.skip(f"real cube-toss data not found at {src} (set TAPTRAJ_DATA)")
    doc = yaml.safe_load((src / "experiment.yaml").read_text())
    doc["trials"] = [dict(t, file=str(src / t["file"])) for t in doc["trials"][:8]]
    (tmp_path / "experiment.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    exp = load_experiment(tmp_path, allow_outside=True)  # the trial files stay where the data are
    assert not exp.tapped and exp.rate_hz == 148.0
    d = diagnose(exp, DiagnoseSettings(skip_bad=True, folds=3, screen=2))
    # the tosses slide decimetres and come to rest; the nominal model misses them by far more than noise
    assert d.location.stage.value == "sliding" and d.location.chi2["sliding"] > 10
    assert all(0.01 < np.hypot(*r.m.displacement[:2]) < 0.3 for r in d.records)
    assert d.gap.before > 0.05 and d.ranking


# --------------------------------------------------------------------------- an independent engine
def test_mujoco_trials_in_the_experiment_format(tmp_path, capsys):
    pytest.importorskip("mujoco")
    out = tmp_path / "mj"
    code, _, _ = run(capsys, "synth", out, "--problem", ROOT / "problems" / "disk_tap.yaml", "--engine", "mujoco",
                     "--trials", "8", "--seed", "1")
    assert code == 0
    exp = load_experiment(out)
    assert len(exp.trials) == 8 and exp.tapped
    for tr in exp.trials:  # at rest before the tap, moving after it, at rest at the end
        before = tr.pose[tr.t < tr.start]
        assert np.ptp(before[:, :2], axis=0).max() < 1e-3
        assert np.hypot(*(tr.pose[-1, :2] - tr.rest_pose[:2])) > 2e-3
    from taptraj.diagnosis.fit import Priors, Setup, fit, record
    from taptraj.diagnosis.statistics import stage_statistics

    sl = exp.model.slider
    sigma = pose_noise(exp.trials, sl.rho)
    recs = [record(measure(tr, sl.rho, sigma=sigma), sl.rho) for tr in exp.trials]
    setup = Setup(recs, exp.model, sigma, sl.rho, Priors())
    stats = stage_statistics(fit(setup), setup)
    # MuJoCo's soft impact is not Routh's: the fitted twists are far outside the impact's
    # predictions (about 3 per trial if they agreed)
    assert stats.impact > 10 * 3 * len(recs)
