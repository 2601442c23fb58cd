"""Mutation testing with mutmut, per package: how many one-token changes do the tests catch?
A benchmark, never CI (hours for every mutant of every package).

Run:  pip install -e '.[dev]' && python bench/bench_mutation.py [--packages model nlp planners verify diagnosis
      experiments] [--sample N] [--seed S ...] [--keep DIR]

For each package (:data:`PACKAGES`: the code it mutates and the test files that exercise it) the
repository is copied to a temporary directory (mutmut writes ``mutants/`` where it runs; the
checkout is never touched) and its ``[tool.mutmut]`` narrowed to that package and those tests.
mutmut generates every mutant of the package, runs the tests once to learn which tests reach which
function, and then, for a seeded random sample of ``--sample`` mutants (one per ``--seed``), runs only the tests that
reach the mutated function, each mutant under mutmut's CPU-time limit (:data:`TIMEOUT_MULTIPLIER`
times the tests' own time: an endless loop counts as ``timeout``, i.e. caught). Prints per package the score
(killed or timed out / tried), the counts by outcome, and every survivor with its diff, so that
tests can be written for the ones that reveal real gaps; then a table of the packages.
"""

from __future__ import annotations

import argparse
import collections
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COPY = ["pyproject.toml", "setup.py", "README.md", "taptraj", "viz", "tests", "problems", "docs", "mkdocs.yml",
        "bench"]

#: package -> (the files mutated: globs separated by spaces, the test files run against them)
PACKAGES: dict[str, tuple[str, list[str]]] = {
    "model": ("taptraj/model/*", ["tests/test_sliding.py", "tests/test_friction.py", "tests/test_impact.py",
                                  "tests/test_pivot.py", "tests/test_effects.py", "tests/test_independent.py",
                                  "tests/test_shared_physics.py", "tests/test_offset_com.py",
                                  "tests/test_timed_slide.py"]),
    "nlp": ("taptraj/nlp/*", ["tests/test_nlp.py", "tests/test_nlp_planner.py"]),
    "planners": ("taptraj/planners/*", ["tests/test_planning.py", "tests/test_single_tap.py",
                                        "tests/test_polygon_reach.py", "tests/test_planners_records.py",
                                        "tests/test_single_tap_refusals.py", "tests/test_planners_bounds.py"]),
    "verify": ("taptraj/verify.py", ["tests/test_verify.py", "tests/test_planning.py", "tests/test_timed_slide.py"]),
    "diagnosis": ("taptraj/diagnosis/*", ["tests/test_diagnosis.py", "tests/test_synth.py", "tests/test_model_file.py",
                                          "tests/test_paths.py", "tests/test_diagnosis_measures.py"]),
    "experiments": ("taptraj/experiments/*", ["tests/test_experiments.py", "tests/test_independent_experiments.py",
                                              "tests/test_experiments_trials.py"]),
    "inverse": ("taptraj/inverse/*", ["tests/test_inverse.py", "tests/test_polygon_reach.py", "tests/test_cones.py"]),
    # the parts a loaded machine can afford (each package's own tests take minutes of CPU before the first
    # mutant): the experiment folder's reader and the model file (diagnosis), and the world's plant
    "diagnosis-input": ("taptraj/diagnosis/experiment.py taptraj/diagnosis/model_file.py",
                        ["tests/test_paths.py", "tests/test_model_file.py"]),
    "planners-single-tap": ("taptraj/planners/single_tap.py taptraj/planners/cones.py",
                            ["tests/test_single_tap.py", "tests/test_cones.py", "tests/test_single_tap_refusals.py"]),
    "experiments-world": ("taptraj/experiments/plant.py taptraj/experiments/camera.py", ["tests/test_experiments.py"]),
    # the rest of each package, against one or two test files each (a loaded machine's second wave)
    "nlp-core": ("taptraj/nlp/*", ["tests/test_nlp.py"]),
    "planners-policies": ("taptraj/planners/base.py taptraj/planners/exact.py taptraj/planners/conservative.py "
                          "taptraj/planners/multitap.py taptraj/planners/cspace.py taptraj/planners/tapmodel.py "
                          "taptraj/planners/polygon.py taptraj/planners/polygon_chain.py",
                          ["tests/test_planning.py", "tests/test_polygon_chain.py", "tests/test_planners_records.py",
                           "tests/test_planners_bounds.py"]),
    "diagnosis-fit": ("taptraj/diagnosis/diagnose.py taptraj/diagnosis/result.py taptraj/diagnosis/fit.py "
                      "taptraj/diagnosis/gap.py "
                      "taptraj/diagnosis/measure.py taptraj/diagnosis/statistics.py taptraj/diagnosis/synth.py",
                      ["tests/test_diagnosis_fit.py", "tests/test_synth.py", "tests/test_diagnosis_measures.py"]),
    "experiments-studies": ("taptraj/experiments/summary.py taptraj/experiments/calibration.py "
                            "taptraj/experiments/precision.py taptraj/experiments/tradeoff.py "
                            "taptraj/experiments/positioning.py taptraj/experiments/closed_loop.py "
                            "taptraj/experiments/runner.py", ["tests/test_experiments.py"]),
}


#: a mutant's CPU-time limit in multiples of its tests' own time. mutmut times each test in its one
#: coverage run, where module fixtures and caches built by earlier tests cost a later test nothing; a
#: mutant's run pays them again, so at 3 the diagnosis' passing runs of a mutant were marked "timeout"
#: (caught) though its tests passed: 7 of 20 (re-run at 30: see docs/benchmarks.md)
TIMEOUT_MULTIPLIER = 30.0


def mutmut(workdir: Path, *args: str, timeout: float | None = None) -> str:
    exe = shutil.which("mutmut") or str(Path(sys.executable).with_name("mutmut"))
    out = subprocess.run([exe, *args], cwd=workdir, capture_output=True, text=True, timeout=timeout)
    return out.stdout + out.stderr


def statuses(workdir: Path) -> dict[str, str]:
    """Mutant name -> status from ``mutmut results --all true``."""
    text = mutmut(workdir, "results", "--all", "true")
    return dict(re.findall(r"^\s*(taptraj\.\S+): (.+?)\s*$", text, flags=re.M))


def narrowed(pyproject: str, only: str, tests: list[str]) -> str:
    """``pyproject`` with its [tool.mutmut] mutating ``only`` and running ``tests``."""
    head, _, rest = pyproject.partition("[tool.mutmut]")
    tail = rest[rest.find("\n[") + 1:] if "\n[" in rest else ""
    quoted = ", ".join(f'"{t}"' for t in tests)
    globs = ", ".join(f'"{g}"' for g in only.split())
    return (f'{head}[tool.mutmut]\nsource_paths = ["taptraj/"]\nonly_mutate = [{globs}]\n'
            'also_copy = ["problems/", "viz/", "bench/", "setup.py", "README.md", "docs/", "mkdocs.yml"]\n'
            'pytest_add_cli_args = ["-p", "no:cacheprovider", "-q", "-x"]\n'
            f"pytest_add_cli_args_test_selection = [{quoted}]\n"
            f"timeout_multiplier = {TIMEOUT_MULTIPLIER}\n\n{tail}")


def run_package(name: str, sample: int, seeds: list[int], keep: Path | None, children: int) -> list[dict]:
    only, tests = PACKAGES[name]
    tmp = Path(tempfile.mkdtemp(prefix=f"taptraj-mutation-{name}-"))
    work = (keep / name) if keep else tmp / "repo"
    work.mkdir(parents=True, exist_ok=True)
    for item in COPY:
        src = ROOT / item
        if src.is_dir():
            shutil.copytree(src, work / item, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"),
                            dirs_exist_ok=True)
        elif src.exists():
            shutil.copy(src, work / item)
    (work / "pyproject.toml").write_text(narrowed((ROOT / "pyproject.toml").read_text(), only, tests))
    t0, c0 = time.perf_counter(), time.process_time()
    print(f"[{name}] generating mutants of {only}; one run of {len(tests)} test files for the coverage ...",
          flush=True)
    out = mutmut(work, "run", "--max-children", str(children), "no_such_mutant_*")
    every = statuses(work)
    if not every or "failed to collect stats" in out:  # the unmutated tests must pass before any mutant runs
        print(f"[{name}] no mutants, or the unmutated tests failed under mutmut:\n{out[-3000:]}")
        return [{"package": name, "error": out[-500:]}]
    names = sorted(every)
    samples = {}
    for seed in seeds:  # one coverage run serves every seed's sample
        order = list(names)
        random.Random(f"{seed}-{name}").shuffle(order)
        samples[seed] = order if sample == 0 else order[:sample]
    todo = sorted(set().union(*samples.values()))
    print(f"[{name}] {len(every)} mutants; running {len(todo)} (samples of {sample} for seeds "
          f"{', '.join(map(str, seeds))}) ...", flush=True)
    for i in range(0, len(todo), 10):
        mutmut(work, "run", "--max-children", str(children), *todo[i:i + 10])
        done = statuses(work)
        killed = sum(done.get(n) in ("killed", "timeout") for n in todo[: i + 10])
        print(f"[{name}]   {min(i + 10, len(todo))}/{len(todo)} run, {killed} caught", flush=True)
    result = statuses(work)
    wall = time.perf_counter() - t0
    rows = []
    for seed, chosen in samples.items():
        got = {n: result.get(n, "not checked") for n in chosen}
        counts = collections.Counter(got.values())
        tried = sum(v for k, v in counts.items() if k not in ("not checked", "skipped"))
        caught = counts.get("killed", 0) + counts.get("timeout", 0)
        print(f"\n[{name}] mutation score: {caught} / {tried} = {caught / max(tried, 1):.1%} (killed or timed out, of "
              f"a random sample of {len(chosen)} of {len(every)} mutants, seed {seed}; {wall:.0f} s wall)")
        print(f"[{name}] by outcome: " + ", ".join(f"{k} {v}" for k, v in counts.most_common()))
        survivors = [n for n, v in got.items() if v not in ("killed", "timeout")]
        print(f"[{name}] {len(survivors)} not caught:")
        for n in survivors:
            print(f"--- {n} ({got[n]})\n{mutmut(work, 'show', n).strip()}\n", flush=True)
        rows.append({"package": name, "seed": seed, "mutants": len(every), "sample": len(chosen), "tried": tried,
                     "caught": caught, "survived": len(survivors), "counts": dict(counts), "wall_s": wall,
                     "cpu_s": time.process_time() - c0})
    if not keep:
        shutil.rmtree(tmp, ignore_errors=True)
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--packages", nargs="+", default=list(PACKAGES), choices=list(PACKAGES))
    ap.add_argument("--sample", type=int, default=40, help="mutants to run per package (default 40; 0 = all)")
    ap.add_argument("--seed", type=int, nargs="+", default=[0],
                    help="one or more seeds: a sample per seed, all from one coverage run")
    ap.add_argument("--keep", type=Path, help="keep the mutmut working directories here (one per package)")
    ap.add_argument("--max-children", type=int, default=2)
    a = ap.parse_args()
    if shutil.which("mutmut") is None and not Path(sys.executable).with_name("mutmut").exists():
        print("mutmut is not installed: pip install -e '.[dev]'")
        return 2
    rows = [r for p in a.packages for r in run_package(p, a.sample, a.seed, a.keep, a.max_children)]
    print("\n| package | seed | mutants | sample | caught / tried | score | not caught | wall |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        if "error" in r:
            print(f"| {r['package']} | - | - | - | - | not measured (see above) | - | - |")
            continue
        print(f"| {r['package']} | {r['seed']} | {r['mutants']} | {r['sample']} | {r['caught']} / {r['tried']} | "
              f"{r['caught'] / max(r['tried'], 1):.0%} | {r['survived']} | {r['wall_s']:.0f} s |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
