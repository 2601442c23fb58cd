"""IPOPT's barrier options on the robust NLP's shifted re-solves (closed loop), by the taps that remain.

Run:  python bench/bench_nlp_shifted.py [--task paper|long] [--draws N] [--chain] [--variants a,b,...]

The task's robust plan (``NlpPlanner(robust=True).plan()``); for each k = 1 .. N - 2 taps taken,
the rest (N - k taps) re-solved (``NlpPlanner.resume``) from the plan's predicted pose after
tap k missed by (0.2 mm, 0.2 mm, 0.17 deg) 1-sigma, once per option set of IPOPT for shifted
starts (each a fresh solver; the first draw builds it and is not counted). ``--chain``: instead,
for ``--left`` taps remaining, the plan walked down by shifted re-solves from such noisy poses
first (as a closed loop goes on), then the last re-solve made with each option set from the same
point. Prints IPOPT's iterations per draw (999: not solved), the solved draws and the median CPU.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def variants() -> dict:
    from taptraj.nlp.ipopt import WARM_IPOPT

    return {
        "monotone-1e-3": {**WARM_IPOPT, "mu_strategy": "monotone", "mu_init": 1e-3},
        "monotone-1e-2": {**WARM_IPOPT, "mu_strategy": "monotone", "mu_init": 1e-2},
        "monotone-1e-4": {**WARM_IPOPT, "mu_strategy": "monotone", "mu_init": 1e-4},
        "adaptive-1e-3": {**WARM_IPOPT, "mu_init": 1e-3},
        "adaptive-1e-6": dict(WARM_IPOPT),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="paper", choices=("paper", "long"))
    ap.add_argument("--draws", type=int, default=9)
    ap.add_argument("--chain", action="store_true")
    ap.add_argument("--left", type=int, default=2, help="with --chain: the taps remaining (default 2)")
    ap.add_argument("--variants", default="monotone-1e-3,monotone-1e-2,adaptive-1e-3")
    a = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    from taptraj.nlp import NlpPlanner, TapSequenceProblem
    from taptraj.problem import load_problem

    options = variants()
    names = [v.strip() for v in a.variants.split(",") if v.strip()]
    unknown = [v for v in names if v not in options]
    if unknown:
        ap.error(f"--variants: unknown {', '.join(unknown)} (known: {', '.join(options)})")
    problem = TapSequenceProblem.from_problem(load_problem(ROOT / "problems" / f"{a.task}_positioning.yaml"))
    planner = NlpPlanner(problem, robust=True)
    plan = planner.plan()
    if not plan.solved:
        sys.exit(f"the robust plan failed: {plan.message}")
    N = plan.n_taps
    noise = [2e-4, 2e-4, 0.003]
    rows = []

    def use(nlp, name):  # (a fresh solver for shifted starts with these options)
        nlp._shifted_ipopt = dict(options[name])
        nlp._solvers.clear()
        nlp._ipopt_of.clear()

    def run(sol, obs, k):
        c0 = time.process_time()
        r = planner.resume(problem.values(start=obs), sol, k)
        return (r.iterations if r.solved else 999), time.process_time() - c0

    if a.chain:
        rng = np.random.default_rng(11)
        got = {n: ([], []) for n in names}
        nlp = planner.nlp(a.left)
        for _ in range(a.draws):
            sol = plan
            while sol.n_taps > a.left + 1:
                nxt = planner.resume(problem.values(start=sol.taps[0].rest_pose + rng.normal(size=3) * noise), sol, 1)
                if not nxt.solved:
                    break
                sol = nxt
            if sol.n_taps != a.left + 1:
                continue
            obs = sol.taps[0].rest_pose + rng.normal(size=3) * noise
            k = sol.n_taps - a.left
            for name in names:
                use(nlp, name)
                run(sol, obs, k)  # (builds the solver)
                it, cpu = run(sol, obs, k)
                got[name][0].append(it)
                got[name][1].append(cpu)
        for name, (its, cpus) in got.items():
            rows.append((f"{a.left} left (chained)", name, its, cpus))
    else:
        for k in range(1, N - 1):
            nlp = planner.nlp(N - k)
            for name in names:
                use(nlp, name)
                rng = np.random.default_rng(1)
                its, cpus = [], []
                for r in range(a.draws + 1):
                    obs = plan.taps[k - 1].rest_pose + rng.normal(size=3) * noise
                    it, cpu = run(plan, obs, k)
                    if r:
                        its.append(it)
                        cpus.append(cpu)
                rows.append((f"{N - k} left of {N}", name, its, cpus))
    load = os.getloadavg()
    print(f"\n{a.task} task, robust, shifted re-solves; load {load[0]:.1f} on {os.cpu_count()} cores\n")
    print("| taps left | IPOPT's options for shifted starts | iterations (999: not solved) | solved | median CPU |")
    print("| --- | --- | --- | --- | --- |")
    for left, name, its, cpus in rows:
        ok = sum(i < 999 for i in its)
        med = f"{1e3 * statistics.median(cpus):.0f} ms" if cpus else "-"
        print(f"| {left} | {name} | {sorted(its)} | {ok}/{len(its)} | {med} |")


if __name__ == "__main__":
    main()
