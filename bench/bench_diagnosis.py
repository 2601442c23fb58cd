"""Withheld-effect benchmark: synthesize cases with a hidden effect, diagnose them blind, tabulate.

    python bench/bench_diagnosis.py [--seeds 3] [--trials 30] [--workers 1] [--problem problems/disk_tap.yaml]

For every catalogue effect, no effect (``none``) and an effect outside the catalogue
(``table_tilt``), and every seed: ``synth`` writes 30 trials (0.1 mm / 0.1 degree noise at 500 Hz,
3% mu scatter, the truth magnitudes of ``taptraj.diagnosis.synth.DEFAULT_TRUTH``), the diagnosis
runs on the folder (it never reads truth.json), and the table compares. "Right stage": the truth
effect's stage (a body effect is right in any stage with a gap); "shrink" the held-out shrink of
the documented gap. Prints a Markdown table and the totals against the issue's targets, plus the
median diagnosis time per case relative to the time of one 30-trial nominal batch slide measured
in the same run.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from taptraj.diagnosis.diagnose import NONE, UNEXPLAINED, DiagnoseSettings, diagnose  # noqa: E402
from taptraj.diagnosis.experiment import load_experiment  # noqa: E402
from taptraj.diagnosis.synth import SynthSettings, synthesize  # noqa: E402
from taptraj.model.effects import CATALOGUE, OUTSIDE  # noqa: E402
from taptraj.model.sliding import slide_batch  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--trials", type=int, default=30)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--problem", default=str(ROOT / "problems" / "disk_tap.yaml"))
    ap.add_argument("--cases", nargs="*", default=None, help="subset of cases (default: all)")
    ap.add_argument("--json", metavar="PATH", help="also write the rows as JSON")
    args = ap.parse_args()
    blocks = yaml.safe_load(Path(args.problem).read_text())
    cases = args.cases or ["none", *CATALOGUE, *OUTSIDE]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases:
            for seed in range(args.seeds):
                folder = Path(tmp) / f"{case}_{seed}"
                effects = [] if case == "none" else [(case, {})]
                synthesize(folder, blocks, effects, SynthSettings(trials=args.trials), seed=100 + seed)
                exp = load_experiment(folder)
                t0 = time.perf_counter()
                d = diagnose(exp, DiagnoseSettings(seed=seed, workers=args.workers))
                rows.append(_row(case, seed, d, time.perf_counter() - t0))
                print(f"  {case:22s} seed {seed}: {rows[-1]['found']:22s} stage {rows[-1]['stage']:8s} "
                      f"shrink {rows[-1]['shrink']:+.2f}  {rows[-1]['seconds']:.1f} s", file=sys.stderr, flush=True)
        base = _baseline(exp)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    _table(rows, base)


def _row(case, seed, d, seconds):
    truth_stage = "none" if case == "none" else (CATALOGUE.get(case) or OUTSIDE[case]).stage.value
    return {"case": case, "seed": seed, "found": d.effect, "stage": d.location.stage.value, "truth_stage": truth_stage,
            "shrink": d.gap.shrink, "before": d.gap.before, "after": d.gap.after, "seconds": seconds,
            "params": d.ranking[0].params if d.ranking else {}, "chi2": d.location.chi2}


def _right_stage(r) -> bool:
    if r["truth_stage"] == "body":
        return r["stage"] != "none"
    return r["stage"] == r["truth_stage"]


def _baseline(exp) -> float:
    m = exp.model
    rng = np.random.default_rng(0)
    tw = np.column_stack([rng.uniform(0.2, 0.4, 30), rng.uniform(-0.1, 0.1, 30), rng.uniform(-5, 5, 30)])
    t0 = time.perf_counter()
    for _ in range(3):
        slide_batch(m.slider, tw, np.zeros((30, 3)), rtol=1e-5, method="RK45", u_end=10.0)
    return (time.perf_counter() - t0) / 3


def _table(rows, base):
    print("| truth | diagnosed (per seed) | right effect | right stage | held-out shrink (mean) | median time |")
    print("| --- | --- | --- | --- | --- | --- |")
    cases = list(dict.fromkeys(r["case"] for r in rows))
    tot = {"effect": [], "stage": [], "none": [], "shrink_in": [], "outside": []}
    for c in cases:
        rs = [r for r in rows if r["case"] == c]
        if c == "none":
            right = [r["found"] == NONE for r in rs]
            tot["none"] += right
        elif c in OUTSIDE:
            right = [r["found"] in (UNEXPLAINED, NONE) or r["shrink"] < 0.5 for r in rs]
            tot["outside"] += right
        else:
            right = [r["found"] == c for r in rs]
            tot["effect"] += right
            tot["shrink_in"] += [r["shrink"] for r in rs]
        st = [_right_stage(r) for r in rs]
        tot["stage"] += st
        shrink = np.mean([r["shrink"] for r in rs])
        med = np.median([r["seconds"] for r in rs])
        found = ", ".join(r["found"] for r in rs)
        print(f"| {c} | {found} | {sum(right)}/{len(rs)} | {sum(st)}/{len(rs)} | {shrink:.2f} | {med:.1f} s "
              f"({med / base:.0f}x) |")
    pct = lambda xs: 100 * np.mean(xs) if xs else float("nan")  # noqa: E731
    print()
    print(f"right effect (catalogue cases): {pct(tot['effect']):.0f}% (target >= 90%)")
    print(f"right stage (all cases): {pct(tot['stage']):.0f}% (target >= 95%)")
    print(f"none on clean data: {pct(tot['none']):.0f}% (target >= 95%)")
    ins = tot["shrink_in"]
    if ins:
        print(f"held-out shrink, catalogue cases: median {np.median(ins):.2f}, min {np.min(ins):.2f}, "
              f">= 0.7 in {pct([s >= 0.7 for s in ins]):.0f}% (target >= 70%)")
    print(f"outside the catalogue: unexplained, none or shrink < 0.5 in {pct(tot['outside']):.0f}%")
    print(f"baseline: one 30-trial batch slide (RK45, rtol 1e-5) {1e3 * base:.1f} ms")


if __name__ == "__main__":
    main()
