"""The diagnosis benchmark's corpus and scoring (bench/diagnosis_corpus.py, bench/bench_diagnosis.py):
a known confusion table scores as the issue's terms say; the profiles span the regimes; the seeds
are split; a corpus case writes an experiment the diagnosis loads."""

import importlib.util
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from taptraj.diagnosis.experiment import load_experiment

ROOT = Path(__file__).resolve().parents[1]


def _module(name):
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / "bench" / f"{name}.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


dc = _module("diagnosis_corpus")
bench = _module("bench_diagnosis")


def _row(kind, truths, effect, stage, shrink=0.8, status="ok", combination=None, fitted=None, size="medium",
         regime="disk/fine/long", cpu=10.0, trials=30):
    named = set() if effect in ("none", "unexplained") else {effect}
    if combination:
        named |= set(combination)
    ts = [{"name": n, "params": p, "stage": s, "size": size} for n, p, s in truths]
    return {"id": f"{len(truths)}{effect}", "kind": kind, "truths": ts, "corpus_truths": ts, "status": status,
            "message": "", "effect": effect, "stage": stage, "named": sorted(named), "combination": combination,
            "shrink": shrink, "fitted": fitted or {}, "cpu_s": cpu, "gen_cpu_s": 0.0, "wall_s": cpu, "trials": trials,
            "regime": regime, "engine": "synth"}


TS = [("torque_scale", {"scale": 1.8}, "sliding")]
ROWS = [
    _row("control", [], "none", "none"),  # right
    _row("control", [], "unexplained", "sliding", regime="square/coarse/short"),  # a false alarm
    _row("catalogue", TS, "torque_scale", "sliding", fitted={"torque_scale": ({"scale": 1.75}, {"scale": 0.03})}),
    _row("catalogue", TS, "torque_scale", "sliding", fitted={"torque_scale": ({"scale": 1.6}, {"scale": 0.03})}),
    _row("catalogue", [("impact_restitution", {"restitution": 0.56}, "impact")], "none", "none", size="small"),
    _row("catalogue", [("impact_friction", {"mu": 0.12}, "impact")], "support_friction", "sliding", shrink=0.2),
    _row("pair", TS + [("impact_restitution", {"restitution": 0.7}, "impact")], "unexplained", "both",
         combination=["impact_restitution", "torque_scale"], shrink=0.4),
    _row("outside", [("camera_scale", {"scale": 0.03}, "camera")], "support_friction", "sliding", shrink=0.1),
    _row("outside", [("striker_mass", {"ratio": 2.0}, "impact")], "unexplained", "impact", shrink=-0.1),
    _row("catalogue", TS, None, None, status="refused", shrink=None),
]


def test_a_known_confusion_table_scores_as_documented():
    js = [bench.judge(r) for r in ROWS]
    assert [j["none"] for j in js[:2]] == [True, False]
    assert [j["effect"] for j in js] == [True, False, True, True, True, False, True, False, True, False]
    assert [j["effect_strict"] for j in js][4] is False  # a small effect answered `none`: lenient only
    assert [j["stage"] for j in js] == [True, False, True, True, True, False, True, True, True, False]
    assert [j["covered"] for j in js][2:4] == [True, False]  # 1.75 +- 0.03 covers 1.8; 1.6 does not
    assert js[7]["explained_away"] is True and js[8]["explained_away"] is False
    by = {s["group"]: s for s in bench.summary(ROWS, lambda r: r["regime"])}
    assert by["square/coarse/short"]["none"] == (0, 1) and by["disk/fine/long"]["none"] == (1, 1)
    assert by["disk/fine/long"]["refused"] == 1
    assert by["disk/fine/long"]["shrink"] == pytest.approx(0.8)  # median of 0.8, 0.8, 0.8, 0.2, 0.4
    text = "\n".join(bench.totals(ROWS))
    assert "catalogue cases: 60% (3/5) lenient, 40% (2/5) strict" in text
    assert "none on clean controls: 50% (1/2)" in text
    assert "explained away (named, shrink < 0.3) in 50% (1/2)" in text
    assert "refused or failed: 1 of 10" in text


def test_the_profiles_span_the_regimes_and_split_the_seeds():
    quick, full, held = (dc.corpus(p) for p in ("quick", "full", "heldout"))
    assert len(quick) == 12 and sum(c.trials for c in quick) <= 150
    assert {c.regime for c in full} == {"/".join(r) for r in dc.regimes()}
    sized = {(t.name, t.size) for c in full for t in c.truths}
    assert {(e, s) for e in dc.SIZES for s in ("small", "medium", "large")} <= sized
    assert set(dc.OUTSIDE) <= {t.name for c in full for t in c.truths}
    assert {c.kind for c in held} == {"control", "catalogue", "outside", "mujoco"}
    assert {c.engine for c in held} == {"independent", "mujoco"} and {c.split for c in held} == {"heldout"}
    tuning = {c.seed for c in quick + full}
    assert not tuning & {c.seed for c in held}
    assert min(c.trials for c in full + held) == 8 and max(c.trials for c in full + held) == 40


@pytest.mark.parametrize("engine", ["synth", "independent"])
def test_a_corpus_case_writes_an_experiment_the_diagnosis_loads(tmp_path, engine):
    case = next(c for c in dc.corpus("full") if c.shape == "pentagon" and c.camera == "coarse"
                and c.length == "short" and c.kind == "pair")
    case = replace(case, engine=engine, trials=6)
    case.write(tmp_path / "x")
    exp = load_experiment(tmp_path / "x")
    assert len(exp.trials) == 6
    truth = (tmp_path / "x" / "truth.json").read_text()
    assert all(t.name in truth for t in case.truths)


def test_a_diagnosis_json_is_read_in_either_form_of_a_pair():
    base = {"location": {"stage": "both", "channel": "rotation"}, "gap": {"shrink": 0.7}, "verdict": "named"}
    old = bench.outcome({**base, "effect": "unexplained", "ranking": [
        {"effect": "torque_scale", "params": {"scale": 1.7}, "sigma": {"scale": 0.1}}],
        "combination": {"effects": ["impact_restitution", "torque_scale"], "shrink": 0.6,
                        "params": {"impact_restitution.restitution": 0.69, "torque_scale.scale": 1.79},
                        "sigma": {"impact_restitution.restitution": 0.01, "torque_scale.scale": 0.02}}})
    new = bench.outcome({**base, "effect": "impact_restitution+torque_scale", "combination": None, "ranking": [
        {"effect": "impact_restitution+torque_scale", "effects": ["impact_restitution", "torque_scale"],
         "params": {"impact_restitution.restitution": 0.69, "torque_scale.scale": 1.79},
         "sigma": {"impact_restitution.restitution": 0.01, "torque_scale.scale": 0.02}},
        {"effect": "torque_scale", "effects": ["torque_scale"], "params": {"scale": 1.7}, "sigma": {"scale": 0.1}}]})
    truths = [{"name": "torque_scale", "params": {"scale": 1.8}, "stage": "sliding"},
              {"name": "impact_restitution", "params": {"restitution": 0.7}, "stage": "impact"}]
    for o in (old, new):
        assert o["named"] == ["impact_restitution", "torque_scale"]
        row = {**o, "kind": "pair", "truths": truths, "status": "ok"}
        assert bench.judge(row)["effect"] and bench.judge(row)["stage"] and bench.covered(row)
    negative = bench.outcome({**base, "effect": "unexplained", "ranking": [],
                              "combination": {"effects": ["a", "b"], "shrink": -2.97}})
    assert negative["named"] == []  # a combination with negative shrink explains nothing


def test_the_kern_of_a_square_is_its_middle_third_and_of_a_disk_a_quarter_radius():
    """The lift-off criterion against the textbook kern: a linear pressure on a square of side 2a
    stays >= 0 for centres of pressure within a/3 of the centre along an axis (a/6 along a diagonal,
    where both coordinates count); on a disk of radius R within R/4."""
    a = dc.SHAPES["square"]["side"] / 2
    assert dc.least_pressure("square", (a / 3, 0.0)) == pytest.approx(0.0, abs=1e-12)
    assert dc.least_pressure("square", (a / 6, a / 6)) == pytest.approx(0.0, abs=1e-12)
    r = dc.SHAPES["disk"]["radius"]
    assert dc.least_pressure("disk", (0.0, r / 4)) == pytest.approx(0.0, abs=1e-12)
    assert dc.least_pressure("disk", (0.0, 0.0)) == 1.0


def test_no_profile_draws_a_centre_of_mass_offset_that_lifts_off():
    """Every com_offset truth of every profile keeps, on the independent simulator's own quadrature
    (no lift-off check of its own to rely on), at least the margin of its pressure everywhere."""
    ie = dc.independent()
    seen = 0
    for c in dc.corpus("full") + dc.corpus("heldout"):
        for t in (t for t in c.truths if t.name == "com_offset"):
            v = t.values
            body, flat = ie.body_of(dc.SHAPES[c.shape], (v["dx"], v["dy"])), ie.body_of(dc.SHAPES[c.shape])
            assert min(body.weights / flat.weights) >= dc.KERN_MARGIN - 1e-9, c.id
            seen += 1
    assert seen >= 20
    large = dc.truth("com_offset", "large", "pentagon").values  # drawn outside the kern, so shortened
    drawn = dc.SIZES["com_offset"]["large"]
    assert large["dx"] / large["dy"] == pytest.approx(drawn["dx"] / drawn["dy"])
    assert abs(large["dx"]) < drawn["dx"] * dc.HALF["pentagon"]


def test_the_cpu_of_a_30_trial_case_counts_the_fixed_part_once():
    """Cases costing 3 s + 0.5 s per trial: 18 s at 30 trials by the line fit and the 30-trial
    median; scaling an 8-trial case by 30/8 would say 26.2 s."""
    rows = [_row("control", [], "none", "none", cpu=3 + 0.5 * n, trials=n) for n in (8, 20, 30, 40)]
    text = bench.cpu_at_30(rows)
    assert "median of the 1 30-trial cases 18.0 s" in text
    assert "3.0 + 0.50 s/trial over 4 cases: 18.0 s at 30" in text
    assert "max 26.2 s" in text
