"""The NLP's speed and memory where users wait, old code against new in one run (issue 16).

Run:  python bench/bench_nlp_versus.py [--baseline REV] [--quick] [--rows resolve,replan,policy,memory,cli]
      [--no-baseline]   (this tree's column only)

``REV`` (default 9f41480, the code before the Newton re-solve) is extracted with ``git archive``
into a temporary directory and every measurement below runs twice, in a fresh process each:
once importing that ``taptraj``, once this tree's. CPU time (``time.process_time``, or the child's
``getrusage``) is printed next to wall time: the machine is shared, and the load changes wall
times far more than CPU times. Rows:

* warm re-solve of the paper task, 2 plain taps and 4 robust taps (the fewest of each since the
  robust ellipses compose; five robust taps, the issue's row, no longer converge cold from the
  NLP's split of the move within 300 iterations), from its own solution with
  the start moved (0.3 mm and 0.2 deg, 1-sigma: what a closed loop asks) or the goal moved; the
  whole ``TapSequenceNLP.solve`` call (the command recovery it does included);
* ``NlpPlanner.replan`` after the first tap (the documented closed-loop API);
* the policy step ``taptraj.policy(problem, kind).step(pose)`` in a closed loop of noisy poses
  after the first step from the start (the plan, its CPU time reported apart)
  (each step re-solves from the pose the last tap's prediction missed by 0.2 mm and 0.17 deg,
  1-sigma; a step at the goal, or back at the start after it, may solve nothing), paper and long
  tasks, ``nlp`` and ``robust_nlp``: median and worst step, and the median of the steps that
  solved something;
* resident memory over a closed loop of ``--steps`` policy steps (default 1000), growth from
  the first step;
* a cold ``taptraj solve FILE --planner nlp|robust_nlp --json`` per shipped problem: the whole
  process's CPU time.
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

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


# ------------------------------------------------------------------ workers (old and new API alike)
def resolve(n: int, robust: bool, moved: str, repeats: int) -> dict:
    from taptraj.nlp import NlpPlanner, TapSequenceProblem, split_guess
    from taptraj.problem import load_problem

    problem = TapSequenceProblem.from_problem(load_problem(PROBLEMS / "paper_positioning.yaml"))
    nlp = NlpPlanner(problem, robust=robust, max_iter=300).nlp(n)
    cold = nlp.solve(problem.values(), split_guess(problem, n, nlp.mesh))
    nlp.solve(problem.values(), cold.warm)
    rng = np.random.default_rng(5)
    cpu, wall, ok = [], [], 0
    for _ in range(repeats):
        dp = rng.normal(size=3) * [3e-4, 3e-4, np.radians(0.2)]
        values = problem.values(**{moved: getattr(problem, moved) + dp})
        c0, t0 = time.process_time(), time.perf_counter()
        sol = nlp.solve(values, cold.warm)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - t0)
        ok += sol.solved
    return {"cpu": statistics.median(cpu), "wall": statistics.median(wall), "ok": f"{ok}/{repeats}"}


def replan(repeats: int) -> dict:
    from taptraj.nlp import NlpPlanner, TapSequenceProblem
    from taptraj.problem import load_problem

    problem = TapSequenceProblem.from_problem(load_problem(PROBLEMS / "paper_positioning.yaml"))
    planner = NlpPlanner(problem)
    plan = planner.plan()
    rng = np.random.default_rng(3)
    cpu, wall, ok = [], [], 0
    for _ in range(repeats):
        observed = plan.taps[0].rest_pose + rng.normal(size=3) * [2e-4, 2e-4, 0.003]
        c0, t0 = time.process_time(), time.perf_counter()
        sol = planner.replan(observed, plan)
        sol.taps[0].command  # (the command about to be fired)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - t0)
        ok += sol.solved
    return {"cpu": statistics.median(cpu), "wall": statistics.median(wall), "ok": f"{ok}/{repeats}"}


def loop(task: str, kind: str, steps: int) -> dict:
    """A closed loop of noisy policy steps: step CPU times and resident memory."""
    import taptraj
    from taptraj.problem import load_problem

    prob = load_problem(PROBLEMS / f"{task}_positioning.yaml")
    pol = taptraj.policy(prob, kind)
    rng = np.random.default_rng(0)
    c0 = time.process_time()
    tap = pol.step(prob.start.copy(), 0)  # (the plan: not one of the loop's steps, its CPU reported apart)
    first = time.process_time() - c0
    rss0, cpu, wall, errors, k = _rss_mb(), [], [], 0, 0
    resolving = []  # (the CPU of the steps that solved something: on-plan steps cost nothing)
    for _ in range(steps):
        if tap is None:
            pose, k = prob.start.copy(), 0
        else:
            pose, k = tap.predicted_pose + rng.normal(size=3) * [2e-4, 2e-4, 0.003], k + 1
        n0 = len(getattr(pol, "solves", ()))
        c0, t0 = time.process_time(), time.perf_counter()
        try:
            tap = pol.step(pose, k)
        except Exception:  # noqa: BLE001 - an infeasible pose ends the trial: start again
            tap, errors = None, errors + 1
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - t0)
        if len(getattr(pol, "solves", ())) > n0:
            resolving.append(cpu[-1])
    return {"median": statistics.median(cpu), "worst": max(cpu), "wall": statistics.median(wall),
            "solving": statistics.median(resolving) if resolving else 0.0, "n_solving": len(resolving),
            "errors": errors, "rss0": rss0, "growth": _rss_mb() - rss0, "steps": steps, "first": first}


WORKERS = {"resolve": resolve, "replan": replan, "loop": loop}


# ------------------------------------------------------------------ the driver
def run(path: Path, worker: str, *args, timeout: float = 3600) -> dict:
    env = dict(os.environ, PYTHONPATH=str(path))
    out = subprocess.run([sys.executable, __file__, "--worker", worker, json.dumps(args)], env=env, cwd=path,
                         capture_output=True, text=True, timeout=timeout)
    if out.returncode != 0:
        return {"failed": out.stderr.strip().splitlines()[-1] if out.stderr.strip() else f"exit {out.returncode}"}
    return json.loads(out.stdout.strip().splitlines()[-1])


def cli_cpu(path: Path, file: Path, kind: str, timeout: float = 600) -> dict:
    env = dict(os.environ, PYTHONPATH=str(path))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    try:
        out = subprocess.run([sys.executable, "-m", "taptraj", "solve", str(file), "--planner", kind, "--json"],
                             env=env, cwd=path, capture_output=True, text=True, timeout=timeout)
        code = out.returncode
    except subprocess.TimeoutExpired:
        code = "timeout"
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    status = "?"
    if code in (0, 2):
        try:
            status = json.loads(out.stdout)["status"]
        except (ValueError, KeyError):
            status = (out.stderr.strip().splitlines() or ["exit 2"])[-1][:60]
    return {"cpu": cpu, "wall": time.perf_counter() - t0, "status": status if code in (0, 2) else str(code)}


def progress(text: str) -> None:
    print(f"  ... {text}", file=sys.stderr, flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default="9f41480", help="the old code's git revision (default 9f41480)")
    ap.add_argument("--quick", action="store_true", help="fewer repeats, fewer problems, a 200-step loop")
    ap.add_argument("--steps", type=int, default=None, help="policy steps of the memory loop (default 1000)")
    ap.add_argument("--rows", default="resolve,replan,policy,memory,cli",
                    help="the groups of rows to run (default: all of resolve, replan, policy, memory, cli)")
    ap.add_argument("--no-baseline", action="store_true", help="run this tree only (no old column)")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("args", nargs="?", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        import taptraj

        assert Path(taptraj.__file__).resolve().parents[1] == Path(os.environ["PYTHONPATH"]).resolve(), taptraj.__file__
        print(json.dumps(WORKERS[a.worker](*json.loads(a.args))))
        return
    repeats = 6 if a.quick else 16
    steps = a.steps or (200 if a.quick else 1000)
    with tempfile.TemporaryDirectory(prefix="taptraj-baseline-") as tmp:
        git = subprocess.run(["git", "-C", str(ROOT), "archive", a.baseline, "taptraj", "viz"], capture_output=True,
                             check=True).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=git, check=True)
        versions = {"new": ROOT} if a.no_baseline else {"old": Path(tmp), "new": ROOT}
        groups = {g.strip() for g in a.rows.split(",") if g.strip()}
        unknown = groups - {"resolve", "replan", "policy", "memory", "cli"}
        if unknown:
            ap.error(f"--rows: unknown group(s) {', '.join(sorted(unknown))}")
        rows = []

        def both(label, worker, *args, fmt):
            got = {}
            for name, path in versions.items():
                progress(f"{label} ({name})")
                got[name] = run(path, worker, *args)
            rows.append((label, *([""] if a.no_baseline else []),
                         *(fmt(got[v]) if "failed" not in got[v] else f"failed: {got[v]['failed']}" for v in versions)))
            return got

        ms = lambda r: f"{r['cpu'] * 1e3:.1f} ms CPU ({r['wall'] * 1e3:.0f} ms wall, {r['ok']} solved)"  # noqa: E731
        for n, robust in ((2, False), (4, True)) if "resolve" in groups else ():
            for moved in ("start", "goal"):
                both(f"warm re-solve, paper, {n} {'robust ' if robust else ''}taps, {moved} moved", "resolve",
                     n, robust, moved, repeats, fmt=ms)
        if "replan" in groups:
            both("NlpPlanner.replan after the first tap, paper (its command included)", "replan", repeats, fmt=ms)
        step = lambda r: (f"{r['median'] * 1e3:.1f} ms median, {r['worst'] * 1e3:.0f} ms worst CPU "  # noqa: E731
                          f"({r['solving'] * 1e3:.0f} ms median of the {r['n_solving']} steps that solved; "
                          f"{r['wall'] * 1e3:.0f} ms wall median{', %d refused' % r['errors'] if r['errors'] else ''}; "
                          f"the first step, the plan, {r['first']:.2f} s CPU)")
        for task in ("paper", "long") if "policy" in groups else ():
            for kind in ("nlp", "robust_nlp"):
                both(f"policy step, {task}, {kind} ({repeats * 4} noisy steps)", "loop", task, kind, repeats * 4, fmt=step)
        mem = lambda r: f"{r['growth']:+.0f} MB over {r['steps']} steps (from {r['rss0']:.0f} MB)"  # noqa: E731
        for kind in ("nlp", "robust_nlp") if "memory" in groups else ():
            progress(f"memory loop {kind} (new)")
            r = run(ROOT, "loop", "paper", kind, steps)
            rows.append((f"resident memory, closed loop, paper, {kind}", "", mem(r) if "failed" not in r else r["failed"]))
        files = sorted(PROBLEMS.glob("*.yaml")) if "cli" in groups else []
        if a.quick:
            files = [f for f in files if f.stem in ("paper_positioning", "square_positioning")]
        for f in files:
            for kind in ("nlp", "robust_nlp"):
                got = {}
                for name, path in versions.items():
                    progress(f"taptraj solve {f.name} --planner {kind} ({name})")
                    got[name] = cli_cpu(path, f, kind)
                rows.append((f"`taptraj solve {f.name} --planner {kind}`", *([""] if a.no_baseline else []),
                             *(f"{got[v]['cpu']:.1f} s CPU ({got[v]['wall']:.1f} s wall), {got[v]['status']}" for v in versions)))
    load = os.getloadavg()
    print(f"\nOld ({a.baseline}) against new, one run; load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} "
          f"on {os.cpu_count()} cores\n")
    print(f"| what | old ({a.baseline}) | new |")
    print("| --- | --- | --- |")
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
