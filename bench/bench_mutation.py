"""Mutation testing of the physics (taptraj/model/) with mutmut: how many one-token changes does the
test suite catch? A benchmark, never CI (hours for every mutant).

Run:  pip install -e '.[dev]' && python bench/bench_mutation.py [--sample N] [--seed S] [--modules pivot sliding ...]

The repository is copied to a temporary directory (mutmut writes ``mutants/`` where it runs;
the checkout is never touched). There mutmut generates every mutant of ``taptraj/model/``
([tool.mutmut] in pyproject.toml: the fuzz, packaging, Rerun and README tests are left out),
runs the suite once to learn which tests reach which function, and then, for a random sample
of ``--sample`` mutants (seeded), runs only the tests that reach the mutated function. Prints the
mutation score (killed / tried), counts by outcome and module, and every survivor with its
diff, so that tests can be written for the ones that reveal real gaps. ``--keep DIR`` keeps the
mutmut directory for ``mutmut show`` / ``mutmut browse``.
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
COPY = ["pyproject.toml", "setup.py", "README.md", "taptraj", "viz", "tests", "problems"]


def mutmut(workdir: Path, *args: str, timeout: float | None = None) -> str:
    exe = Path(sys.executable).with_name("mutmut")
    out = subprocess.run([str(exe), *args], cwd=workdir, capture_output=True, text=True, timeout=timeout)
    return out.stdout + out.stderr


def statuses(workdir: Path) -> dict[str, str]:
    """Mutant name -> status from ``mutmut results --all true``."""
    text = mutmut(workdir, "results", "--all", "true")
    return dict(re.findall(r"^\s*(taptraj\.\S+): (.+?)\s*$", text, flags=re.M))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sample", type=int, default=200, help="mutants to run (default 200; 0 = all)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--modules", nargs="*", default=[], help="only these modules of taptraj/model/ (e.g. pivot impact)")
    ap.add_argument("--keep", type=Path, help="keep the mutmut working directory here")
    ap.add_argument("--max-children", type=int, default=2)
    a = ap.parse_args()
    if shutil.which("mutmut") is None and not Path(sys.executable).with_name("mutmut").exists():
        print("mutmut is not installed: pip install -e '.[dev]'")
        return 2
    tmp = Path(tempfile.mkdtemp(prefix="taptraj-mutation-"))
    work = a.keep or tmp / "repo"
    work.mkdir(parents=True, exist_ok=True)
    for name in COPY:
        src = ROOT / name
        (shutil.copytree(src, work / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"), dirs_exist_ok=True)
         if src.is_dir() else shutil.copy(src, work / name))
    t0 = time.perf_counter()
    print("generating mutants and collecting which tests reach which function (one full run) ...", flush=True)
    out = mutmut(work, "run", "--max-children", str(a.max_children), "no_such_mutant_*")  # generate + stats only
    if not (work / "mutants" / "mutmut-stats.json").exists():
        print("the unmutated test suite failed under mutmut, so nothing can be measured:\n" + out[-3000:])
        return 1
    every = statuses(work)
    if not every:
        print("mutmut produced no mutants; its output:\n" + mutmut(work, "run", "no_such_mutant_*")[-3000:])
        return 1
    names = sorted(n for n in every if not a.modules or n.split(".")[2] in a.modules)
    random.Random(a.seed).shuffle(names)
    chosen = names if a.sample == 0 else names[: a.sample]
    print(f"{len(every)} mutants in taptraj/model/; running {len(chosen)} (seed {a.seed}) ...", flush=True)
    for i in range(0, len(chosen), 20):
        mutmut(work, "run", "--max-children", str(a.max_children), *chosen[i:i + 20])
        done = statuses(work)
        killed = sum(done.get(n) == "killed" for n in chosen[: i + 20])
        print(f"  {min(i + 20, len(chosen))}/{len(chosen)} run, {killed} killed", flush=True)
    result = statuses(work)
    got = {n: result.get(n, "not checked") for n in chosen}
    counts = collections.Counter(got.values())
    tried = sum(v for k, v in counts.items() if k not in ("not checked", "skipped"))
    killed = counts.get("killed", 0) + counts.get("timeout", 0)
    print(f"\nmutation score: {killed} / {tried} = {killed / max(tried, 1):.1%} (killed or timed out, of a random "
          f"sample of {len(chosen)} of {len(every)} mutants, seed {a.seed}; {time.perf_counter() - t0:.0f} s)")
    print("by outcome: " + ", ".join(f"{k} {v}" for k, v in counts.most_common()))
    per = collections.defaultdict(collections.Counter)
    for n, v in got.items():
        per[n.split(".")[2]][v] += 1
    for mod, c in sorted(per.items()):
        print(f"  {mod:16s} " + ", ".join(f"{k} {v}" for k, v in c.most_common()))
    survivors = [n for n, v in got.items() if v == "survived"]
    print(f"\n{len(survivors)} survivors:")
    for n in survivors:
        print(f"--- {n}\n{mutmut(work, 'show', n).strip()}\n")
    if not a.keep:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
