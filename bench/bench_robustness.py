"""Robustness benchmark of the NLP planner (issue 9): execution errors drawn from the error model,
the rest of the plan re-planned after every draw.

Run:  python bench/bench_robustness.py [--draws 200] [--task paper|long|both] [--variant robust|nominal|both]
      [--loop-draws N] [--quick]

For each task (taptraj.nlp.examples: the paper's, and the long one) and for the robust and the
non-robust NLP (fewest taps; margins as constraints or not), the nominal plan is made once from
the start. Each draw then executes its first tap with an error sampled from the task's error model
(1-sigma: 7 % of the slide distance along it, 20 % of its rotation, no sideways error): the
executed displacement is ``d (1 + 0.07 xi_1)`` along the tap's direction and ``alpha (1 + 0.2 xi_3)``
in heading. We report

* **rest feasible**: the fraction of draws after which the remaining N - 1 taps can still reach
  the goal tolerance: the (non-robust) NLP with N - 1 taps re-solved from the executed pose,
  warm-started from the nominal plan shifted by one tap — the same test for both rows (for a
  one-tap plan: the executed tap landed within tolerance);
* **taps to goal**: the closed loop continued (execute the next tap with a fresh error, re-plan
  the rest with the same NLP, robust or not, warm-started from the last plan shifted by one tap;
  when that fails, a fresh *nominal* fewest-taps plan of up to 3 taps, for both rows: re-planning
  robustly from scratch costs seconds per step) until the pose is within tolerance, at most 8
  taps: mean, standard deviation, the share of draws that got there, and the fallbacks per draw.

The errors are those the margins are planned for (the planner's own error model), so this tests
the margins' construction, not the model's fidelity to a real table.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import replace

import numpy as np

from taptraj.nlp import NlpPlanner, shifted
from taptraj.nlp.examples import long_task, paper_task

MAX_LOOP = 8


def execute(pose0, rest, errors, rng) -> np.ndarray:
    """The pose a tap planned from ``pose0`` to ``rest`` really reaches under the error model."""
    D = rest - pose0
    d = float(np.hypot(D[0], D[1]))
    e = D[:2] / d if d > 0 else np.array([1.0, 0.0])
    xi = rng.normal(size=3)
    along = d * (1 + errors.translation * xi[0])
    side = d * errors.lateral * xi[1]
    turn = D[2] * (1 + errors.rotation * xi[2])
    return pose0 + np.array([*(along * e + side * np.array([-e[1], e[0]])), turn])


def within(pose, values) -> bool:
    m = pose - values.goal
    return bool(np.hypot(m[0], m[1]) <= values.tolerance[0] and abs(m[2]) <= values.tolerance[1])


def run(task, robust: bool, draws: int, seed: int, loop_draws: int | None = None) -> dict:
    problem = task()
    planner = NlpPlanner(problem, robust=robust, max_iter=300)
    t0 = time.perf_counter()
    nominal = planner.plan()
    if not nominal.solved:
        return dict(n=0, message=nominal.message)
    loop = NlpPlanner(problem, robust=robust, max_iter=100)
    loop._nlps = planner._nlps  # share the built transcriptions
    check = NlpPlanner(problem, max_iter=300)  # is the rest still feasible? (the same test for both)
    fallback = NlpPlanner(replace(problem, max_taps=3), max_iter=300)  # a fresh nominal plan (both rows)
    fallback._nlps = check._nlps
    errors = problem.error_model
    rng = np.random.default_rng(seed)
    feasible, counts, reached, solves, fallbacks = 0, [], 0, 0, 0
    for i in range(draws):
        tap = nominal.taps[0]
        pose = execute(tap.pose0, tap.rest_pose, errors, rng)
        sol = None
        if within(pose, nominal.values):
            rest_ok = True
        elif nominal.n_taps == 1:
            rest_ok = False
        else:
            rest = check.nlp(nominal.n_taps - 1).solve(nominal.values.replace(start=pose), shifted(nominal))
            rest_ok = rest.solved
            if loop_draws is None or i < loop_draws:
                sol = loop.replan(pose, nominal)
                solves += 1
        feasible += rest_ok
        if loop_draws is not None and i >= loop_draws:
            continue
        n_taps = 1
        while not within(pose, nominal.values) and n_taps < MAX_LOOP:
            if sol is None or not sol.solved:
                sol = fallback.plan(nominal.values.replace(start=pose))
                solves += 1
                fallbacks += 1
                if not sol.solved:
                    break
            t = sol.taps[0]
            pose = execute(pose, pose + (t.rest_pose - t.pose0), errors, rng)
            n_taps += 1
            sol = loop.replan(pose, sol) if sol.n_taps > 1 and not within(pose, nominal.values) else None
            solves += sol is not None
        if within(pose, nominal.values):
            reached += 1
            counts.append(n_taps)
        if (i + 1) % 20 == 0:
            mean = statistics.mean(counts) if counts else float("nan")
            looped = i + 1 if loop_draws is None else min(i + 1, loop_draws)
            print(f"  ... {task.__name__} {'robust' if robust else 'nominal'}: {i + 1}/{draws} draws, rest feasible "
                  f"{feasible / (i + 1) * 100:.1f} %, reached {reached / looped * 100:.1f} % of {looped}, taps {mean:.2f}",
                  file=sys.stderr, flush=True)
    looped = draws if loop_draws is None else min(draws, loop_draws)
    return dict(n=nominal.n_taps, feasible=feasible / draws, reached=reached / looped, looped=looped,
                mean=statistics.mean(counts) if counts else float("nan"),
                std=statistics.pstdev(counts) if counts else float("nan"),
                time=(time.perf_counter() - t0) / max(solves, 1), margin=min(t.margin.value for t in nominal.taps),
                fallbacks=fallbacks / looped)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=200)
    ap.add_argument("--quick", action="store_true", help="20 draws, paper task only")
    ap.add_argument("--task", choices=("paper", "long", "both"), default="both")
    ap.add_argument("--variant", choices=("robust", "nominal", "both"), default="both")
    ap.add_argument("--loop-draws", type=int, default=None,
                    help="run the closed loop (taps to goal) on the first N draws only (it costs seconds per draw)")
    args = ap.parse_args()
    draws = 20 if args.quick else args.draws
    tasks = [(t, n) for t, n in ((paper_task, "paper"), (long_task, "long")) if args.task in (n, "both")]
    if args.quick:
        tasks = tasks[:1]
    rows = []
    for task, name in tasks:
        for robust in (True, False):
            if args.variant not in ("both", "robust" if robust else "nominal"):
                continue
            r = run(task, robust, draws, seed=1, loop_draws=args.loop_draws)
            rows.append((name, "robust" if robust else "nominal", r))
            print(f"row: {name} {'robust' if robust else 'nominal'} {r}", file=sys.stderr, flush=True)
    print(f"\nRobustness ({draws} draws per row; errors 1-sigma 7 % distance, 20 % rotation)\n")
    print("| task | NLP | planned taps | smallest margin | rest feasible | reached goal | taps to goal (mean +- sd) |"
          " fallbacks per draw | time per solve |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, kind, r in rows:
        if not r["n"]:
            print(f"| {name} | {kind} | - | - | - | - | {r['message']} | - | - |")
            continue
        print(f"| {name} | {kind} | {r['n']} | {r['margin']:+.3f} | {r['feasible'] * 100:.1f} % | "
              f"{r['reached'] * 100:.1f} % of {r['looped']} | {r['mean']:.2f} +- {r['std']:.2f} | {r['fallbacks']:.2f} | "
              f"{r['time'] * 1e3:.0f} ms |")


if __name__ == "__main__":
    main()
