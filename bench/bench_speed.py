"""Where users wait: the first command, --version, the slide table, the verifier; old against new.

Run:  python bench/bench_speed.py [--baseline REV] [--repeats N] [--verifier-only]

The baseline is the code of commit ``REV`` (default: the commit before the speed work), unpacked
by ``git archive`` into a temporary folder and run from there, in the same run as this tree's
code: every row is old against new on the same machine at the same load. Whole processes are
timed by the CPU time their children used (``resource.getrusage(RUSAGE_CHILDREN)``: user +
system) next to their wall time; in-process parts by ``time.process_time``. Each row is the
median of ``--repeats`` runs. Rows:

* ``taptraj --version`` and ``taptraj --help``;
* ``taptraj solve problems/paper_positioning.yaml`` (the README's first command): cold (an empty
  disk cache, ``TAPTRAJ_CACHE_DIR``) and warm (the cache the cold run filled);
* every other shipped feasible problem with the exact planner, cold and warm (a problem the
  baseline does not have, e.g. the polygons, shows "-" as old);
* the slide table of the paper's disk (torque scale 2.17, a near-degenerate attractor): built
  (cache off; after a first table has paid the imports), and read back from the disk cache;
* the shooting verifier on the paper's two-tap plan (per plan): step by step in Python, and as
  compiled DOP853 blocks (``verify(compiled=True)``, the default once CasADi is loaded).

The machine is shared: compare ratios, and CPU rather than wall times, between runs.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: the commit before the speed work (issue 16): imports of everything, the Radau table, scipy's verifier
BASELINE = "9f41480"
PROBLEMS = ["paper_positioning.yaml", "long_positioning.yaml", "precision_positioning.yaml",
            "square_positioning.yaml", "rectangle_positioning.yaml", "polygon_positioning.yaml"]

#: run first in every process: this tree's editable install must not shadow the code at sys.argv[1]
BOOT = ("import sys\n"
        "sys.meta_path[:] = [f for f in sys.meta_path if '__editable__' not in getattr(f, '__module__', '')]\n"
        "sys.path.insert(0, sys.argv.pop(1))\n")

TABLE = BOOT + """
import json, time
from taptraj.config import load_slider, slider_from_blocks
from taptraj.inverse.slide_table import SlideTable
SlideTable(slider_from_blocks({"shape": "disk", "radius": 0.04, "mass": 0.1}, {"mu": 0.2}), samples=0)  # imports
s = load_slider("problems/paper_positioning.yaml")
t = time.process_time(); SlideTable(s, samples=0); built = time.process_time() - t
t = time.process_time(); SlideTable(s, samples=0); again = time.process_time() - t
print(json.dumps({"cpu": built, "again": again}))
"""

VERIFY = BOOT + """
import json, time
from taptraj.problem import load_problem
from taptraj.solving import solve
from taptraj.verify import verify
p = load_problem("problems/paper_positioning.yaml")
plan = solve(p)
kw = {kw}
verify(p, plan, **kw)  # first call: imports (and, compiled, the DOP853 block's build)
n = {n}
t, w = time.process_time(), time.perf_counter()
for _ in range(n):
    out = verify(p, plan, **kw)
print(json.dumps({{"cpu": (time.process_time() - t) / n, "wall": (time.perf_counter() - w) / n,
                  "taps": len(plan.taps), "status": out.status.value}}))
"""


def process(argv: list[str], code_root: Path, env: dict) -> tuple[float, float, str]:
    """CPU (user + system) and wall seconds of one process running ``argv`` on the code at ``code_root``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    argv = [argv[0], argv[1], argv[2], str(code_root), *argv[3:]]  # python -c CODE ROOT ARGS...
    out = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({code_root}): {out.stderr.strip()[-400:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall, out.stdout


def command(code_root: Path, *args: str) -> list[str]:
    return [sys.executable, "-c", BOOT + "from taptraj.cli import main\nsys.exit(main(sys.argv[1:]))", *args]


def median(rows):
    return tuple(statistics.median(col) for col in zip(*rows))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=BASELINE, help=f"the old code's commit (default {BASELINE})")
    ap.add_argument("--repeats", type=int, default=3, help="runs per row, median reported (default 3)")
    ap.add_argument("--verifier-only", action="store_true", help="only the verifier's rows")
    args = ap.parse_args()
    n = max(1, args.repeats)

    with tempfile.TemporaryDirectory(prefix="taptraj-bench-speed-") as tmp:
        old = Path(tmp) / "old"
        old.mkdir()
        archive = subprocess.run(["git", "archive", args.baseline], cwd=ROOT, capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(old)], input=archive, check=True)
        # the baseline's viz/ is installed as taptraj.viz; its code here imports only what the rows use
        new = ROOT
        env = dict(os.environ)
        rows = []

        def row(what, old_times, new_times, note=""):
            (oc, ow), (nc, nw) = old_times or (None, None), new_times
            rows.append((what, oc, nc, ow, nw, note))
            print(f"  {what}: old {oc} s CPU ({ow} s wall), new {nc:.3f} s CPU ({nw:.3f} s wall) {note}",
                  file=sys.stderr)

        for flag in ("--version", "--help") if not args.verifier_only else ():
            times = [process(command(r, flag), r, env)[:2] for r in (old, new) for _ in range(n)]
            row(f"`taptraj {flag}`, whole process", median(times[:n]), median(times[n:]))

        paper = "problems/paper_positioning.yaml"
        olds, colds, warms = [], [], []
        for i in range(n if not args.verifier_only else 0):
            cache = Path(tmp) / f"cache{i}"
            olds.append(process(command(old, "solve", paper), old, env)[:2])
            colds.append(process(command(new, "solve", paper), new, dict(env, TAPTRAJ_CACHE_DIR=str(cache)))[:2])
            warms.append(process(command(new, "solve", paper), new, dict(env, TAPTRAJ_CACHE_DIR=str(cache)))[:2])
        if not args.verifier_only:
            row("`taptraj solve problems/paper_positioning.yaml`, whole process, cold cache", median(olds), median(colds))
            row("the same, warm cache", median(olds), median(warms))

        for name in PROBLEMS[1:] if not args.verifier_only else ():
            argv = ("solve", f"problems/{name}", "--planner", "exact")
            o = ([process(command(old, *argv), old, env)[:2] for _ in range(n)]
                 if (old / "problems" / name).exists() else None)
            c, w = [], []
            for i in range(n):
                env_c = dict(env, TAPTRAJ_CACHE_DIR=str(Path(tmp) / f"cache-{name}-{i}"))
                c.append(process(command(new, *argv), new, env_c)[:2])  # fills the cache
                w.append(process(command(new, *argv), new, env_c)[:2])
            row(f"`taptraj solve problems/{name} --planner exact`, cold cache", o and median(o), median(c))
            row("the same, warm cache", o and median(o), median(w))

        def inner(code_root, snippet, env_x):
            out = [json.loads(process([sys.executable, "-c", snippet], code_root, env_x)[2].splitlines()[-1])
                   for _ in range(n)]
            return out

        if not args.verifier_only:
            t_old = inner(old, TABLE, env)
            t_new = inner(new, TABLE, dict(env, TAPTRAJ_CACHE_DIR="off"))
            t_read = inner(new, TABLE, dict(env, TAPTRAJ_CACHE_DIR=str(Path(tmp) / "cache0")))
            build_old = statistics.median(r["cpu"] for r in t_old)
            build_new = statistics.median(r["cpu"] for r in t_new)
            read = statistics.median(r["cpu"] for r in t_read)
            rows.append(("slide table, paper disk (torque scale 2.17): built", build_old, build_new, None, None, ""))
            rows.append(("the same, read from the disk cache", build_old, read, None, None, ""))

        v_old = inner(old, VERIFY.format(n=5, kw={}), env)
        v_new = inner(new, VERIFY.format(n=5, kw={}), env)
        v_comp = inner(new, VERIFY.format(n=5, kw={"compiled": True}), env)
        for what, got in (("step by step (a geometric solve: CasADi not loaded)", v_new),
                          ("compiled DOP853 blocks (CasADi loaded: the NLP planners, closed loops)", v_comp)):
            rows.append((f"shooting verifier, the paper's 2-tap plan, per plan, {what}",
                         statistics.median(r["cpu"] for r in v_old), statistics.median(r["cpu"] for r in got),
                         statistics.median(r["wall"] for r in v_old), statistics.median(r["wall"] for r in got), ""))

    load = os.getloadavg()
    print(f"\nbench_speed: old = {args.baseline}, new = this tree; median of {n}; load average "
          f"{load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} on {os.cpu_count()} cores\n")
    print("| what | old CPU | new CPU | speed-up (CPU) | old wall | new wall |")
    print("| --- | --- | --- | --- | --- | --- |")
    for what, oc, nc, ow, nw, _ in rows:
        walls = ("-" if ow is None else _fmt(ow), "-" if nw is None else _fmt(nw))
        ratio = "-" if oc is None else f"{oc / nc:.1f}x"
        print(f"| {what} | {'-' if oc is None else _fmt(oc)} | {_fmt(nc)} | {ratio} | {walls[0]} | {walls[1]} |")


def _fmt(seconds: float) -> str:
    return f"{seconds * 1e3:.1f} ms" if seconds < 1 else f"{seconds:.2f} s"


if __name__ == "__main__":
    main()
