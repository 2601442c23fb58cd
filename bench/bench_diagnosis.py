"""Regime-spanning benchmark of `taptraj diagnose`: withheld truths across shapes, cameras, slide lengths.

    python bench/bench_diagnosis.py OUT [--profile quick|full|heldout] [--workers 2] [--only TEXT]
    python bench/bench_diagnosis.py OUT --rescore      # the tables again from OUT/results.json
    python bench/bench_diagnosis.py OUT --profile P --resume   # go on with an interrupted run
    python bench/bench_diagnosis.py OUT --profile quick --trials 30   # every case at 30 trials (CPU per 30)

Writes every case of the profile (bench/diagnosis_corpus.py: regimes, truths, seeds) into
``OUT/<case id>/`` (the folder must not hold results yet), runs ``taptraj diagnose <folder> --json``
on each, as a user would (a separate process, default settings, no ``--skip-bad``; it never reads
truth.json), and prints, per regime (shape / camera / slide length) and per kind of truth, the
issue's target terms with the targets beside:

* **effect right**: a control gives ``none``; one catalogue effect is named (at the ``small``
  size, ``none`` also counts: "lenient"; "strict" does not); a pair is named with both effects
  (``combination`` with a positive held-out shrink); a truth outside the catalogue comes out
  ``unexplained`` or ``none``, or is named with a held-out shrink >= 0.3 ("explained away" is a
  catalogue effect named with a shrink < 0.3).
* **stage right**: the located stage is the truth's (``impact`` or ``sliding``; ``both`` for an
  impact plus a sliding effect; any stage but ``none`` for a body effect; ``none`` for a control;
  any for a camera error).
* **none on controls**, **median held-out shrink** (``gap.shrink``, catalogue and pair cases),
  **2-sigma coverage** (named right: every fitted parameter within 2 sigma of the truth), and
  **CPU s / case** (the diagnosing process's user + system time; wall time beside it); the
  totals give the CPU of a 30-trial case (:func:`cpu_at_30`).

A case the diagnosis refuses (exit code 2) is wrong in every column and counted as ``refused``.
Seeds: quick and full use the tuning seeds, heldout the held-out ones (never tuned on); see
bench/diagnosis_corpus.py.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT))

import diagnosis_corpus as dc  # noqa: E402

#: the issue's targets (fractions; the shrink a median; seconds of CPU per 30-trial case)
TARGETS = {"effect": 0.85, "stage": 0.90, "none": 0.95, "shrink": 0.6, "coverage": 0.90, "cpu": 20.0}
#: a catalogue effect named with less held-out shrink than this explains an outside truth away
EXPLAINED_AWAY = 0.3
TIMEOUT_S = 1800
#: the status of a case whose experiment could not be written: listed, not scored (the corpus's fault)
UNWRITABLE = "unwritable"


# --------------------------------------------------------------------------- running one case
def run_case(case: dc.Case, out: Path) -> dict:
    """Write ``case`` into ``out / case.id``, diagnose it in a fresh process; the result row."""
    folder = out / case.id
    t0 = time.process_time()
    try:
        case.write(folder)
    except ValueError as e:  # a truth outside what its simulator models (e.g. a COM offset that needs lift-off)
        return {**case.to_dict(), "status": UNWRITABLE, "message": str(e), "cpu_s": 0.0, "wall_s": 0.0,
                "gen_cpu_s": time.process_time() - t0}
    gen_cpu = time.process_time() - t0
    r0, w0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    try:
        proc = subprocess.run([sys.executable, "-m", "taptraj", "diagnose", str(folder), "--json"],
                              capture_output=True, text=True, timeout=TIMEOUT_S,
                              env={**os.environ, "TQDM_DISABLE": "1"})
        status = {0: "ok", 2: "refused"}.get(proc.returncode, "crashed")
        stdout, message = proc.stdout, proc.stderr.strip().splitlines()[-1:] if proc.stderr.strip() else []
    except subprocess.TimeoutExpired:
        status, stdout, message = "timeout", "", [f"no answer in {TIMEOUT_S} s"]
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    row = case.to_dict()
    row["corpus_truths"] = row["truths"]
    row["truths"] = json.loads((folder / "truth.json").read_text())["effects"] or row["truths"]
    row.update(status=status, message=message[0] if message and status != "ok" else "",
               cpu_s=(r1.ru_utime + r1.ru_stime) - (r0.ru_utime + r0.ru_stime), wall_s=time.perf_counter() - w0,
               gen_cpu_s=gen_cpu)
    if status == "ok":
        row.update(outcome(json.loads(stdout)))
    return row


def outcome(d: dict) -> dict:
    """What a diagnosis JSON says, in the benchmark's terms (robust to added keys; a pair may come as
    the effect ``a+b`` with parameters ``a.p``, or as ``combination``)."""
    loc = d.get("location") or {}
    effect = d.get("effect")
    named = set(str(effect).split("+")) if effect not in (None, "none", "unexplained") else set()
    combo = d.get("combination") or None
    combo_shrink = (combo or {}).get("shrink", (combo or {}).get("excess_shrink"))
    if combo and (combo_shrink is None or combo_shrink > 0):
        named |= set(combo.get("effects", []))
    fitted = {}
    entries = list(d.get("ranking") or []) + ([combo] if combo else [])
    for r in entries:
        names = r.get("effects") or str(r.get("effect", "")).split("+")
        if len(names) == 1:
            fitted.setdefault(names[0], (r.get("params") or {}, r.get("sigma") or {}))
        elif set(names) == named:  # the pair that was named: its parameters per effect
            for key, v in (r.get("params") or {}).items():
                name, _, p = key.rpartition(".")
                params, sigma = fitted.setdefault(f"combo:{name}", ({}, {}))
                params[p], sigma[p] = v, (r.get("sigma") or {}).get(key)
    gap = d.get("gap") or {}
    return {"effect": effect, "verdict": d.get("verdict"), "stage": loc.get("stage"), "channel": loc.get("channel"),
            "named": sorted(named), "combination": (combo or {}).get("effects"), "combination_shrink": combo_shrink,
            "shrink": gap.get("shrink"), "fitted": fitted, "skipped": len(d.get("skipped") or [])}


# --------------------------------------------------------------------------- scoring
def truth_stage(truths: list[dict]) -> str:
    """The stage the diagnosis should locate for these truths (``any`` when it may be any)."""
    stages = {t["stage"] for t in truths}
    if not stages:
        return "none"
    if "camera" in stages:
        return "any"
    if "body" in stages:
        return "located"
    return "both" if stages == {"impact", "sliding"} else stages.pop()


def judge(row: dict) -> dict:
    """Per-case verdicts: effect right (strict, lenient), stage right, explained away, covered, shrink.

    ``None`` where a column does not apply (e.g. no coverage unless a catalogue effect was named right).
    """
    kind, ok = row["kind"], row["status"] == "ok"
    truths = row["truths"]
    names = {t["name"] for t in truths}
    small = any(t.get("size") == "small" for t in row.get("corpus_truths", truths))
    found = set(row.get("named", [])) if ok else None
    effect = row.get("effect") if ok else None
    j = {"effect": None, "effect_strict": None, "stage": None, "explained_away": None, "covered": None,
         "shrink": None, "none": None}
    if kind == "mujoco":
        return j
    want = truth_stage(truths)
    stage = row.get("stage") if ok else None
    if want == "any":
        j["stage"] = ok
    elif want == "located":
        j["stage"] = ok and stage not in (None, "none")
    else:
        j["stage"] = ok and stage == want
    if kind == "control":
        j["effect"] = j["effect_strict"] = j["none"] = ok and effect == "none"
    elif kind == "catalogue":
        strict = ok and found == names
        j["effect_strict"] = strict
        j["effect"] = strict or (ok and small and effect == "none")
        if small and ok and effect == "none":
            j["stage"] = j["stage"] or stage == "none"
    elif kind == "pair":
        j["effect"] = j["effect_strict"] = ok and found == names
    else:  # outside the catalogue
        shrink = row.get("shrink")
        away = ok and bool(found) and (shrink is None or shrink < EXPLAINED_AWAY)
        j["explained_away"] = away
        j["effect"] = j["effect_strict"] = ok and not away
    if kind in ("catalogue", "pair") and ok:
        j["shrink"] = row.get("shrink")
        if j["effect_strict"]:
            j["covered"] = covered(row)
    return j


def covered(row: dict) -> bool | None:
    """Every fitted parameter of the named truth within 2 sigma of its true value (None: no sigma)."""
    fitted = row.get("fitted") or {}
    ok = []
    for t in row["truths"]:
        params, sigma = fitted.get(f"combo:{t['name']}") or fitted.get(t["name"]) or ({}, {})
        for p, v in t["params"].items():
            if p not in params or sigma.get(p) is None:
                return None
            ok.append(abs(params[p] - v) <= 2 * sigma[p] + 1e-12)
    return all(ok) if ok else None


def _rate(xs) -> tuple[int, int]:
    xs = [x for x in xs if x is not None]
    return sum(map(bool, xs)), len(xs)


def _frac(xs) -> str:
    k, n = _rate(xs)
    return f"{k}/{n}" if n else "-"


def summary(rows: list[dict], key) -> list[dict]:
    """Rows of a table grouped by ``key(row)``: counts per column (see :func:`judge`)."""
    groups: dict[str, list] = {}
    for r in rows:
        groups.setdefault(key(r), []).append(r)
    out = []
    for g, rs in groups.items():
        js = [judge(r) for r in rs]
        shr = [j["shrink"] for j in js if j["shrink"] is not None]
        cpu = [r["cpu_s"] for r in rs if r["status"] == "ok"]
        out.append({"group": g, "cases": len(rs), "effect": _rate(j["effect"] for j in js),
                    "effect_strict": _rate(j["effect_strict"] for j in js), "stage": _rate(j["stage"] for j in js),
                    "none": _rate(j["none"] for j in js), "away": _rate(j["explained_away"] for j in js),
                    "shrink": float(np.median(shr)) if shr else None, "coverage": _rate(j["covered"] for j in js),
                    "cpu": float(np.median(cpu)) if cpu else None,
                    "refused": sum(r["status"] != "ok" for r in rs)})
    return out


def _cell(kn) -> str:
    k, n = kn
    return f"{k}/{n}" if n else "-"


def table(rows: list[dict], key, title: str) -> list[str]:
    lines = [f"| {title} | cases | effect right | (strict) | stage right | none on controls | explained away | "
             "median shrink | 2-sigma coverage | CPU s / case | refused |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for s in summary(rows, key):
        lines.append(f"| {s['group']} | {s['cases']} | {_cell(s['effect'])} | {_cell(s['effect_strict'])} | "
                     f"{_cell(s['stage'])} | {_cell(s['none'])} | {_cell(s['away'])} | "
                     f"{'-' if s['shrink'] is None else format(s['shrink'], '.2f')} | {_cell(s['coverage'])} | "
                     f"{'-' if s['cpu'] is None else format(s['cpu'], '.1f')} | {s['refused']} |")
    return lines


def totals(rows: list[dict]) -> list[str]:
    """The whole profile against the targets."""
    js = [judge(r) for r in rows]
    scored = [r for r in rows if r["kind"] != "mujoco"]

    def pct(xs):
        k, n = _rate(xs)
        return (f"{100 * k / n:.0f}% ({k}/{n})" if n else "-"), (k / n if n else None)

    cat = [j for j, r in zip(js, rows) if r["kind"] == "catalogue"]
    e, _ = pct(j["effect"] for j in cat)
    es, _ = pct(j["effect_strict"] for j in cat)
    st, _ = pct(j["stage"] for j in js)
    no, _ = pct(j["none"] for j in js)
    pr, _ = pct(j["effect"] for j, r in zip(js, rows) if r["kind"] == "pair")
    out_ok, _ = pct(j["effect"] for j, r in zip(js, rows) if r["kind"] == "outside")
    away, _ = pct(j["explained_away"] for j in js)
    cov, _ = pct(j["covered"] for j in js)
    shr = [j["shrink"] for j in js if j["shrink"] is not None]
    cpu = cpu_at_30(scored)
    lines = [
        f"* effect right, catalogue cases: {e} lenient, {es} strict (target >= {100 * TARGETS['effect']:.0f}%)",
        f"* stage right, all scored cases: {st} (target >= {100 * TARGETS['stage']:.0f}%)",
        f"* none on clean controls: {no} (target >= {100 * TARGETS['none']:.0f}% in every regime)",
        f"* held-out shrink, catalogue and pair cases: median "
        f"{'-' if not shr else format(float(np.median(shr)), '.2f')} (target >= {TARGETS['shrink']})",
        f"* two effects named together: {pr}",
        f"* outside the catalogue: unexplained, none or shrink >= {EXPLAINED_AWAY} in {out_ok}; "
        f"explained away (named, shrink < {EXPLAINED_AWAY}) in {away} (target 0)",
        f"* 2-sigma coverage of named effects: {cov} (target >= {100 * TARGETS['coverage']:.0f}%)",
        f"* CPU per 30-trial case: {cpu} (target <= {TARGETS['cpu']:.0f} s)",
        f"* refused or failed: {sum(r['status'] != 'ok' for r in rows)} of {len(rows)}",
    ]
    return lines


def cpu_at_30(rows: list[dict]) -> str:
    """The CPU of a 30-trial case, three ways: the median over the cases of exactly 30 trials; the
    line ``a + b trials`` fitted (least squares) to every diagnosed case, at 30 (the CPU has a
    fixed part, Python's start and imports, and a part per trial); and the median of each case's
    CPU times 30 / its trials (an upper bound when most cases have fewer trials)."""
    ok = [r for r in rows if r["status"] == "ok"]
    if not ok:
        return "-"
    at30 = [r["cpu_s"] for r in ok if r["trials"] == 30]
    n = np.array([r["trials"] for r in ok], float)
    c = np.array([r["cpu_s"] for r in ok], float)
    parts = [f"median of the {len(at30)} 30-trial cases {np.median(at30):.1f} s" if at30 else "no 30-trial case"]
    if len(set(n)) > 1:
        b, a = np.polyfit(n, c, 1)
        parts.append(f"line fit {a:.1f} + {b:.2f} s/trial over {len(ok)} cases: {a + 30 * b:.1f} s at 30")
    scaled = c * 30 / n
    parts.append(f"median scaled x 30/trials {np.median(scaled):.1f} s (max {np.max(scaled):.1f} s)")
    return "; ".join(parts)


def cases_table(rows: list[dict]) -> list[str]:
    lines = ["| case | truth | diagnosed | stage (truth) | shrink | CPU s |", "| --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        t = ", ".join(f"{x['name']} {_params(x['params'])}" for x in r["truths"]) or "none"
        if r["status"] != "ok":
            found = f"{r['status']}: {r['message'].split(r['id'] + '/', 1)[-1][:90]}"
            stage = "-"
        else:
            found = r["effect"] + (f" (+ {'/'.join(r['combination'])})" if r.get("combination") else "")
            stage = r["stage"]
        shrink = r.get("shrink")
        lines.append(f"| {r['id']} | {t} | {found} | {stage} ({truth_stage(r['truths'])}) | "
                     f"{'-' if shrink is None else format(shrink, '+.2f')} | {r['cpu_s']:.1f} |")
    return lines


def _params(p: dict) -> str:
    return " ".join(f"{k}={v:.4g}" for k, v in p.items())


def report(rows: list[dict], profile: str, load: tuple = (), wall: float | None = None, commit: str = "") -> str:
    cpu = sum(r["cpu_s"] + r["gen_cpu_s"] for r in rows)
    lines = [f"## profile {profile}: {len(rows)} cases, {cpu / 60:.1f} min of CPU generating and diagnosing"
             + (f", {wall / 60:.1f} min wall" if wall else "")
             + (f", load average {' -> '.join(f'{x:.1f}' for x in load)}" if load else "")
             + (f", taptraj at {commit}" if commit else ""), ""]
    lines += table(rows, lambda r: r["regime"] + (f" ({r['engine']})" if r["engine"] != "synth" else ""),
                   "regime (shape/camera/length)")
    lines += [""] + table(rows, lambda r: r["kind"] if r["kind"] not in ("catalogue",) else
                          f"catalogue {r.get('corpus_truths', r['truths'])[0].get('size', '')}", "kind of truth")
    lines += [""] + totals(rows) + [""] + cases_table(rows)
    return "\n".join(lines)


# --------------------------------------------------------------------------- the command
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="folder for the corpus and results.json")
    ap.add_argument("--profile", choices=["quick", "full", "heldout"], default="quick")
    ap.add_argument("--workers", type=int, default=1, help="cases diagnosed at once (processes)")
    ap.add_argument("--only", default=None, metavar="TEXT", help="only the cases whose id contains TEXT")
    ap.add_argument("--trials", type=int, default=None, metavar="N",
                    help="every case with N trials instead of its own count (same truths and seeds)")
    ap.add_argument("--rescore", action="store_true", help="print the tables of OUT/results.json again")
    ap.add_argument("--resume", action="store_true", help="go on with the interrupted run in OUT (OUT/rows.jsonl)")
    args = ap.parse_args(argv)
    results, partial = args.out / "results.json", args.out / "rows.jsonl"
    if args.rescore:
        if not results.exists() and partial.exists():  # an interrupted run: the rows it finished
            rows = [json.loads(line) for line in partial.read_text().splitlines() if line.strip()]
            print(report(sorted(rows, key=lambda r: r["id"]), f"{args.profile} (interrupted: {len(rows)} cases)"))
            return 0
        doc = json.loads(results.read_text())
        print(report(doc["rows"], doc["profile"], tuple(doc.get("load", ())), doc.get("wall_s"), doc.get("commit", "")))
        return 0
    if args.workers < 1:
        ap.error("--workers: must be >= 1")
    if args.trials is not None and not 6 <= args.trials <= 200:
        ap.error("--trials: must be 6 (the fewest the diagnosis takes) to 200")
    if results.exists():
        ap.error(f"{results} exists: choose another folder (or --rescore)")
    if partial.exists() and not args.resume:
        ap.error(f"{partial} holds an interrupted run: pass --resume to go on with it, or choose another folder")
    done = [json.loads(line) for line in partial.read_text().splitlines() if line.strip()] if partial.exists() else []
    cases = [c for c in dc.corpus(args.profile) if (args.only is None or args.only in c.id)
             and c.id not in {r["id"] for r in done}]
    if args.trials is not None:
        cases = [replace(c, trials=args.trials) for c in cases]
    stride = next(k for k in range(29, 10**4) if np.gcd(k, max(len(cases), 1)) == 1)
    # interleaved, so that a partial run spans the regimes
    cases = [cases[(i * stride) % len(cases)] for i in range(len(cases))]
    args.out.mkdir(parents=True, exist_ok=True)
    for c in cases:  # a case the interrupted run left half-written starts again
        if (args.out / c.id).exists():
            shutil.rmtree(args.out / c.id)
    from tqdm import tqdm

    rows, load0, w0 = [r for r in done if r["status"] != UNWRITABLE], os.getloadavg()[0], time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool, tqdm(total=len(cases), desc=f"bench {args.profile}",
                                                          file=sys.stderr) as bar, partial.open("a") as log:
        futures = {pool.submit(run_case, c, args.out): c for c in cases}
        for f in as_completed(futures):
            c = futures[f]
            row = f.result()
            if row["status"] != UNWRITABLE:
                rows.append(row)
            log.write(json.dumps(row, default=float) + "\n")
            log.flush()
            bar.update()
            bar.write(f"  {c.id}: {row['status']} {row.get('effect', '')} stage {row.get('stage', '-')} "
                      f"shrink {row.get('shrink')} cpu {row['cpu_s']:.1f} s", file=sys.stderr)
    rows.sort(key=lambda r: r["id"])
    load, wall = (load0, os.getloadavg()[0]), time.perf_counter() - w0
    commit = subprocess.run(["git", "-C", str(ROOT), "describe", "--always", "--dirty"], capture_output=True,
                            text=True).stdout.strip()
    results.write_text(json.dumps({"profile": args.profile, "load": load, "wall_s": wall, "commit": commit,
                                   "rows": rows}, indent=1, default=float) + "\n")
    print(report(rows, args.profile, load, wall, commit))
    unwritable = [json.loads(line) for line in partial.read_text().splitlines() if line.strip()]
    for r in (r for r in unwritable if r["status"] == UNWRITABLE):
        print(f"not scored (its experiment could not be written): {r['id']}: {r['message']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
