"""The self-calibrating closed loop (taptraj.adaptation): films in the diagnosis's format, the
prediction error, switching models on what the diagnosis says, the command's outputs."""

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from taptraj.adaptation import loop
from taptraj.adaptation.loop import AdaptSettings, Learner, TapRecord, run_adaptive_trial
from taptraj.adaptation.report import AFTER
from taptraj.cli import main
from taptraj.config import read_yaml
from taptraj.diagnosis.result import Verdict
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
    # the pose error in the speed norm's metric: (0.5 mm, rho 0.01 rad) against (10 mm, rho 0.05 rad)
    rho = 0.04
    assert r.pose_error(rho) == pytest.approx(100 * math.hypot(0.0005, rho * 0.01) / math.hypot(0.010, rho * 0.05))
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


def _outcomes(setup, n, seed, world_effects=None):
    """``n`` taps of the plant (its scatter, and ``world_effects`` instead of its effects if given)
    from a walk of rest poses, observed with a video camera's averaged noise."""
    from taptraj.adaptation.outcomes import Outcome

    if world_effects is not None:
        setup = replace(setup, plant=setup.plant.model_copy(update={"effects": world_effects}))
    plant, rng = setup.make_plant(), np.random.default_rng(seed)
    pose, out = np.zeros(3), []
    noise = np.array([3e-5, 3e-5, math.radians(0.03)])
    while len(out) < n:
        cmd = Command(np.array([pose[0] - 0.07, pose[1] + rng.uniform(-0.02, 0.02), 0.0]), rng.uniform(0.1, 0.4))
        ex = plant.execute(cmd, pose, rng)
        if not ex.missed:
            out.append(Outcome(cmd, pose + rng.normal(0, noise), ex.final_pose + rng.normal(0, noise)))
            pose = ex.final_pose.copy()
    return out


def test_outcome_residuals_vanish_for_the_world_itself(setup):
    from taptraj.adaptation.outcomes import Outcome, residuals
    from taptraj.model.device import simulate_command

    oracle = loop.model_problem(setup, loop.oracle_pairs(setup))
    cmd = Command(np.array([-0.07, 0.01, 0.0]), 0.3)
    rest = simulate_command(oracle.slider, oracle.device, cmd, np.zeros(3)).final_pose
    o = Outcome(cmd, np.zeros(3), rest)
    assert np.max(np.abs(residuals(oracle.slider, oracle.device, [o]))) < 1e-6
    # the nominal model (torque 1, not 2.17) over-turns this tap by tens of % of its turn, about as far
    r = residuals(setup.problem.slider, setup.problem.device, [o])
    assert abs(r[2]) > 0.2 and abs(r[0]) < 0.1


def test_the_whitening_is_the_covariance_the_world_scatters_with(setup):
    """Monte Carlo against the linearised covariance: one command fired 60 times into the world
    (its per-tap scatter) scatters its rest pose with the covariance :func:`whiteners` carries
    through the prediction at the world's own model (its floor taken off): variances within the
    sample's few tens of %, correlations within 0.25; whitened, the residuals are unit-free."""
    from taptraj.adaptation.outcomes import SCATTER_FLOOR, Outcome, residuals, whiteners

    oracle = loop.model_problem(setup, loop.oracle_pairs(setup))
    plant, rng = setup.make_plant(), np.random.default_rng(5)
    cmd = Command(np.array([-0.07, 0.012, 0.0]), 0.3)
    rests = np.array([plant.execute(cmd, np.zeros(3), rng).final_pose for _ in range(60)])
    outs = [Outcome(cmd, np.zeros(3), r, np.zeros(3)) for r in rests]
    W = whiteners(oracle.slider, oracle.device, outs[:1], setup.plant.scatter)
    pred = np.linalg.inv(W[0].T @ W[0]) - np.diag(SCATTER_FLOOR ** 2)
    sample = np.cov(rests.T)
    assert np.all((np.diag(pred) / np.diag(sample) > 0.6) & (np.diag(pred) / np.diag(sample) < 1.6))

    def corr(c):
        d = np.sqrt(np.diag(c))
        return c / np.outer(d, d)

    assert np.max(np.abs(corr(pred) - corr(sample))) < 0.25
    assert math.radians(0.005) < math.sqrt(sample[2, 2]) < math.radians(2)  # a real scatter, not a trivial one
    r = residuals(oracle.slider, oracle.device, outs, np.repeat(W, len(outs), axis=0)).reshape(-1, 3)
    assert np.all(np.abs(r.mean(axis=0)) < 0.5) and np.all(r.std(axis=0) < 1.3)


def test_the_outcome_fit_finds_the_papers_torque_scale_from_eight_taps(setup):
    from taptraj.adaptation.outcomes import fit_outcomes

    best, fits = fit_outcomes(setup.problem, _outcomes(setup, 8, 3), [(("torque_scale",), None),
                                                                    (("support_friction",), None)])
    assert best is not None and best.names == ("torque_scale",)
    scale, sd = best.pairs[0][1]["scale"], best.sigma["torque_scale"]["scale"]
    assert abs(scale - 2.17) < max(3 * sd, 0.05) and sd < 0.2  # the world's 2.17, within its standard error
    assert best.cost < 0.2 * best.nominal_cost


def test_the_outcome_fit_pairs_the_best_two_singles(setup):
    """A world with two effects (torque 1.5 and striker friction 0.06): the two singles, then the
    pair of the best two (from the best's values and the second's grid), which predicts held-out
    taps better than either single and finds the striker friction."""
    from taptraj.adaptation.outcomes import EffectSpec, fit_outcomes

    cands = [(("torque_scale",), None), (("impact_friction",), None)]
    two = [EffectSpec(name="torque_scale", values={"scale": 1.5}), EffectSpec(name="impact_friction", values={"mu": 0.06})]
    best, fits = fit_outcomes(setup.problem, _outcomes(setup, 8, 6, world_effects=two), cands, pair=True)
    pair = fits[-1]
    assert len(fits) == 3 and set(pair.names) == {"torque_scale", "impact_friction"} and pair.accepted
    assert pair.cost < min(f.cost for f in fits[:2]) and abs(dict(pair.pairs)["impact_friction"]["mu"] - 0.06) < 0.015


def test_a_pair_replaces_the_best_single_only_when_it_beats_it_tap_by_tap(monkeypatch):
    from taptraj.adaptation import outcomes
    from taptraj.adaptation.outcomes import OutcomeFit

    nominal = np.full(8, 1.0)
    single = np.array([0.10, 0.12, 0.08, 0.11, 0.09, 0.10, 0.12, 0.08])
    fits = {"a": OutcomeFit((("a", {}),), {}, single.mean(), 1.0, 9.0, single),
            "close": OutcomeFit((("a", {}), ("b", {})), {}, single.mean() - 0.005, 1.0, 9.0,
                                single - np.array([0.02, -0.01, 0.0, 0.01, -0.01, 0.02, -0.02, 0.02])),
            "far": OutcomeFit((("a", {}), ("c", {})), {}, 0.5 * single.mean(), 1.0, 9.0, 0.5 * single)}
    monkeypatch.setattr(outcomes, "fit_candidate", lambda nom, outs, names, start, whiten: fits[names[0]])
    assert all(f.accepted for f in fits.values()) and nominal.mean() > single.mean()
    best, _ = outcomes.fit_outcomes(None, [], [(("a",), None), (("close",), None)])
    assert best is fits["a"]  # lower held-out cost, but not significantly: the single
    best, _ = outcomes.fit_outcomes(None, [], [(("a",), None), (("close",), None), (("far",), None)])
    assert best is fits["far"]
    best, _ = outcomes.fit_outcomes(None, [], [(("a",), None), (("far",), None)], usable=lambda f: f is not fits["far"])
    assert best is fits["a"]  # the planner cannot take the pair
    fits["far"] = OutcomeFit(fits["far"].pairs, {}, fits["far"].cost, 1.0, 9.0, fits["far"].loo, ("c.x",))
    best, _ = outcomes.fit_outcomes(None, [], [(("a",), None), (("far",), None)])
    assert not fits["far"].accepted and best is fits["a"]  # a parameter at its bound: not the world's effect


def test_the_named_pairs_are_fitted_from_their_singles_values(monkeypatch):
    """Besides the best two singles, each of ``pairs`` whose singles were both fitted is fitted
    together, from the singles' fitted values; one already fitted is not fitted again."""
    from taptraj.adaptation import outcomes
    from taptraj.adaptation.outcomes import OutcomeFit

    costs = {"a": 0.1, "b": 0.2, "c": 0.3}
    calls = []

    def fake(nom, outs, names, start, whiten):
        calls.append((names, start))
        cost = costs[names[0]] if len(names) == 1 else 0.05
        return OutcomeFit(tuple((n, {"x": costs[n]}) for n in names), {}, cost, 1.0, 9.0, np.full(4, cost))

    monkeypatch.setattr(outcomes, "fit_candidate", fake)
    outcomes.fit_outcomes(None, [], [(("a",), None), (("b",), None), (("c",), None)], pair=True,
                          pairs=(("c", "a"), ("a", "b"), ("a", "d")))
    assert calls[3:] == [(("a", "b"), {"a": {"x": 0.1}}), (("c", "a"), {"c": {"x": 0.3}, "a": {"x": 0.1}})]
    calls.clear()
    outcomes.fit_outcomes(None, [], [(("a",), None), (("c",), None)], pair=False, pairs=(("c", "a"),))
    assert len(calls) == 2  # a refit: no pairs


def test_a_refused_diagnosis_still_fits_the_scalars(setup, monkeypatch):
    """Where the diagnosis refuses the films (too few slides it can measure), the outcome fit still
    fits the model's scalar effects and the learner plans on what it accepts."""
    from taptraj.adaptation.outcomes import OutcomeFit
    from taptraj.errors import TaptrajError

    def refuse(*a, **k):
        raise TaptrajError("too few trials")

    monkeypatch.setattr(loop, "write_experiment", lambda *a: None)
    monkeypatch.setattr(loop, "load_experiment", refuse)
    fit = OutcomeFit((("impact_friction", {"mu": 0.1}),), {"impact_friction": {"mu": 0.01}}, 0.01, 0.1, 5.0)
    seen = []

    def fake_fit(nominal, outcomes, candidates, usable, whiten=None, pair=False, pairs=()):
        seen.append(candidates)
        return (fit if usable(fit) else None), [fit]

    monkeypatch.setattr(loop, "fit_outcomes", fake_fit)
    learner = Learner(setup, AdaptSettings(min_taps=6, every=3), "adapted", 0)
    learner.films = [None] * 6
    learner.calibrate()
    assert seen == [[((name,), None) for name in loop.SCALARS]] and not learner.due()
    ident = learner.identified[-1]
    assert ident.calibration is None and ident.to_dict()["diagnosis"] is None and ident.after_taps == 6
    assert learner.problem.effects == (("impact_friction", {"mu": 0.1}),)


def test_the_outcome_fit_keeps_the_nominal_model_on_a_world_without_effects(setup):
    from taptraj.adaptation.outcomes import fit_outcomes

    best, fits = fit_outcomes(setup.problem, _outcomes(setup, 10, 4, world_effects=[]),
                              [(("torque_scale",), None), (("impact_restitution",), None)])
    assert best is None and len(fits) == 2 and not any(f.accepted for f in fits)
    for f in fits:  # the fitted values near the nominal ones
        (name, values), = f.pairs
        assert abs(next(iter(values.values())) - {"torque_scale": 1.0, "impact_restitution": 0.5}[name]) < 0.1


@pytest.mark.parametrize("fitted", [True, False])
def test_the_learner_plans_on_what_the_outcome_fit_accepts(setup, monkeypatch, fitted):
    from taptraj.adaptation.outcomes import OutcomeFit

    cal = Calibration(Verdict.UNEXPLAINED)
    ranked = type("C", (), {"effects": ("torque_scale",), "params": {"scale": 1.9}})()
    monkeypatch.setattr(loop, "load_experiment", lambda *a, **k: None)
    monkeypatch.setattr(loop, "diagnose", lambda *a, **k: type("D", (), {"trials": 6, "ranking": [ranked]})())
    monkeypatch.setattr(loop, "calibration_of", lambda d: cal)
    seen = []
    fit = OutcomeFit((("torque_scale", {"scale": 2.1}),), {"torque_scale": {"scale": 0.1}}, 0.01, 0.1, 5.0)

    def fake_fit(nominal, outcomes, candidates, usable, whiten=None, pair=False, pairs=()):
        seen.append(candidates)
        return (fit if fitted and usable(fit) else None), [fit]

    monkeypatch.setattr(loop, "fit_outcomes", fake_fit)
    learner = Learner(setup, AdaptSettings(min_taps=6, every=3), "adapted", 0)
    learner.films = [None] * 5
    assert not learner.due()
    learner.films = [None] * 6
    monkeypatch.setattr(loop, "write_experiment", lambda *a: None)
    assert learner.due()
    learner.calibrate()
    # an unexplained diagnosis still hands its best-ranked effect to the outcome fit, from its values,
    # and the model's other scalar effects from their nominal values
    assert seen == [[(("torque_scale",), {"torque_scale": {"scale": 1.9}}), (("support_friction",), None),
                     (("impact_friction",), None), (("impact_restitution",), None)]]
    assert not learner.due() and learner.identified[-1].after_taps == 6
    learner.films = [None] * 9
    assert learner.due()
    d = learner.identified[-1].to_dict()
    assert d["diagnosis"]["verdict"] == "unexplained"
    if fitted:
        assert learner.problem.effects == (("torque_scale", {"scale": 2.1}),)
        assert learner.problem.slider.friction.scale == 2.1 and d["effect"] == "torque_scale"
    else:
        assert learner.problem is learner.nominal and learner.problem.effects == () and d["effect"] == "nominal"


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
        assert saved[arm][f"prediction_error_after_{AFTER}"]["taps"] == 0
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


MUJOCO = ROOT / "problems" / "adapt_mujoco.yaml"


def test_the_mujoco_world_slides_a_head_on_tap_straight_and_films_it():
    pytest.importorskip("mujoco")
    from taptraj.adaptation.mujoco_world import MujocoPlant

    s = setup_from_dict(read_yaml(MUJOCO), str(MUJOCO))
    s = replace(s, plant=s.plant.model_copy(update={"scatter": s.plant.scatter.model_copy(
        update={"mu": 0.0, "device_position": 0.0, "device_heading": 0.0})}))
    world = MujocoPlant(s)
    slow, fast = (world.execute(Command(np.array([-0.07, 0.0, 0.0]), u), np.zeros(3), np.random.default_rng(0),
                                keep_slide=True) for u in (0.2, 0.4))
    for ex in (slow, fast):  # through the centre: straight along +x, no turn
        assert ex.final_pose[0] > 1e-3 and abs(ex.final_pose[1]) < 1e-2 * ex.final_pose[0]
        assert abs(ex.final_pose[2]) < math.radians(0.5)
        assert 0 < ex.stop_time < 1 and np.allclose(ex.slide.sample([ex.stop_time + 1]).pose[0], ex.final_pose)
    # a slide's length grows with the square of the speed (Coulomb friction; MuJoCo's impact about linear)
    assert 2.5 < fast.final_pose[0] / slow.final_pose[0] < 5.5


def test_the_mujoco_engine_takes_no_effects_and_only_adapt_runs_it(tmp_path, capsys):
    doc = read_yaml(MUJOCO)
    s = setup_from_dict(doc, str(MUJOCO))
    assert s.plant.engine == "mujoco" and s.plant.effects == []
    with pytest.raises(Exception, match="plant.engine: mujoco: only `taptraj experiment adapt`"):
        s.make_plant()
    doc["plant"]["effects"] = [{"name": "torque_scale", "values": {"scale": 2.0}}]
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(doc))
    assert main(["experiment", "adapt", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "the mujoco engine's world is MuJoCo's contact model" in err and len(err.strip().splitlines()) == 1
    assert loop.arms_of(s) == ("nominal", "adapted")


def test_the_command_runs_the_mujoco_world_without_an_oracle(tmp_path, capsys):
    pytest.importorskip("mujoco")
    out = tmp_path / "out"
    code = main(["experiment", "adapt", str(MUJOCO), "--trials", "1", "--goals", "1", "--budget", "2",
                 "--min-taps", "1000", "--out", str(out), "--json"])
    assert code == 0
    r = json.loads(capsys.readouterr().out)
    assert set(r["adaptation"]) == {"nominal", "adapted"} and r["world"]["engine"] == "mujoco"
    assert r["targets"]["position_error_ratio"] is None and "position_error_vs_nominal" in r["targets"]
    # the same world and the same model before any calibration: the same taps, the same errors
    a, n = r["adaptation"]["adapted"], r["adaptation"]["nominal"]
    assert a["prediction_error"] == n["prediction_error"] and a["taps_mean"] == n["taps_mean"]
    assert "| oracle |" not in (out / "report.md").read_text() and (out / "prediction_error.png").stat().st_size > 0


def test_an_adapted_trial_pickles_to_the_driver(setup):
    import pickle

    t = run_adaptive_trial(setup, AdaptSettings(trials=1, goals=1, min_taps=1000), "adapted", 0)
    assert all(tap.execution.slide is None for g in t.goals for tap in g.taps)  # filmed, then dropped
    assert len(pickle.loads(pickle.dumps(t)).taps) == len(t.taps)
