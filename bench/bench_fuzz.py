"""The long fuzz profile: many generated inputs per command, counted by outcome.

Run:  python bench/bench_fuzz.py [--examples N] [--seed S] [--commands slide inverse ... experiment] [--limit SECONDS]
      python bench/bench_fuzz.py --short     (exactly the examples CI runs in tests/test_fuzz.py)

Every example is a generated problem file and argument list (tests/fuzz.py: the registry of
commands and their strategies) run through ``taptraj.cli.main`` in-process. Prints, per command,
how many were answered (ok), refused in one line (refused) and how many failed in any other
way (internal, escaped, lines, hang, nonfinite, wrong, touched, leftover, exit), the slowest example,
and every failure with its command line; then the most common refusals. Exit code 1 if any
example failed.
"""

from __future__ import annotations

import argparse
import collections
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from fuzz import COMMANDS, LONG, SHORT, Outcome, command_seed, examples, fuzz  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", type=int, default=None,
                    help=f"examples per command (default: the long profile's, {LONG['examples']} or "
                         f"{LONG['per_command']} for the costly commands)")
    ap.add_argument("--seed", type=int, default=LONG["seed"])
    ap.add_argument("--short", action="store_true", help="the CI profile of tests/test_fuzz.py (its examples and seed)")
    ap.add_argument("--commands", nargs="+", default=list(COMMANDS), choices=list(COMMANDS))
    ap.add_argument("--limit", type=float, default=120.0,
                    help="seconds before an example counts as a hang (commands give up at 60 s)")
    a = ap.parse_args()
    profile = SHORT if a.short else LONG
    if a.short:
        a.seed = SHORT["seed"]

    def count(name: str) -> int:
        return a.examples if a.examples is not None else examples(profile, name)

    def progress(name, i, n, r):
        bar = "#" * int(30 * i / n)
        sys.stderr.write(f"\r{name:8s} [{bar:30s}] {i}/{n} {r.outcome.value:9s} {r.seconds:6.2f} s")
        sys.stderr.flush()

    everything = {}
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.commands:
            everything[name] = fuzz(name, count(name), command_seed(a.seed, name), Path(tmp) / name,
                                    a.limit, progress)
            sys.stderr.write("\n")
    total = time.perf_counter() - t0
    kinds = [o.value for o in Outcome]
    print(f"fuzz {'short' if a.short else 'long'} profile: seed {a.seed}, "
          f"{', '.join(f'{n} {len(rs)}' for n, rs in everything.items())} examples, {total:.0f} s\n")
    print("| command | tried | " + " | ".join(kinds) + " | slowest (s) |")
    print("| --- | --- | " + " | ".join("---" for _ in kinds) + " | --- |")
    failures = []
    refusals = collections.Counter()
    sums = collections.Counter()
    for name, rs in everything.items():
        c = collections.Counter(r.outcome.value for r in rs)
        sums.update(c)
        print(f"| {name} | {len(rs)} | " + " | ".join(str(c.get(k, 0)) for k in kinds)
              + f" | {max(r.seconds for r in rs):.2f} |")
        failures += [r for r in rs if not r.outcome.good]
        refusals.update(r.message for r in rs if r.outcome is Outcome.REFUSED)
    n = sum(len(rs) for rs in everything.values())
    print(f"| all | {n} | " + " | ".join(str(sums.get(k, 0)) for k in kinds) + " | |")
    print(f"\n{len(failures)} failures")
    for r in failures:
        doc = " ".join(r.document.split())[:600]
        print(f"- {r.outcome.value} ({r.fault.value}): taptraj {' '.join(r.argv)}\n    {r.detail.strip()[:300]}\n"
              f"    problem.yaml: {doc}")
    print("\nmost common refusals:")
    for msg, k in refusals.most_common(25):
        print(f"  {k:5d}  {msg}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
