"""Robustness of every planner (issue 9): one tap's execution error drawn from the error model, the
rest of the plan re-planned after every draw, for the paper's three planners and the two NLPs.

Run:  python bench/bench_robustness.py [--draws 200] [--task paper|long|both]
      [--planners exact,conservative,multitap,nlp,robust_nlp] [--seed 1] [--json rows.json]
      [--confidence C]   (the planners' margins at C sigma; the draws keep the error model's sigmas)
      python bench/bench_robustness.py --merge rows_a.json rows_b.json     (print one table)
      [--failures]   (also list every failed shifted re-solve: its tap count, IPOPT's status and
                      iterations, and whether the policy's fresh start of the same count solved)

Tasks: the shipped problems/paper_positioning.yaml (10 mm and 10 deg to 1 mm and 1 deg) and
problems/long_positioning.yaml (40 mm, 10 mm sideways and 60 deg), each with its own error model
(1-sigma 7 % of a tap's distance along it, 20 % of its rotation; the long task also 2 % of the
distance sideways). Every planner runs as the feedback policy ``taptraj.policy(problem, kind)``:

* **nominal plan**: the policy rolled out from the start (``policy.plan()``): N taps.
* **draws**: each draw executes the plan's first tap with an error: the executed displacement is
  ``d (1 + sigma_t xi_1)`` along the planned one, ``d sigma_l xi_2`` across it and
  ``alpha (1 + sigma_r xi_3)`` in heading (``xi`` standard normal); draw i uses the same random
  numbers for every planner (seeded by (seed, i)).
* **rest feasible**: after the first tap's draw, can N - 1 taps (the plan's remaining number)
  still reach the goal from the executed pose, in the planners' nominal model? One test for
  every planner (:class:`RestOracle`: the exact planner's cones, or the plain NLP from two warm
  starts); for a one-tap plan, the executed tap came to rest within the tolerance. The robust planners
  promise this for errors inside their ellipses.
* **within planned**: the share of draws whose closed loop reaches the goal within the nominal
  plan's N taps (what a robust plan promises for errors inside its ellipses);
* **shifted re-solves failed**: of the NLP policies' re-solves of a plan's remaining taps from
  where the object came to rest (warm from the plan shifted by the taps taken), the share that did not
  solve (the robust margins are there to keep them feasible);
* **taps to goal**: the closed loop goes on, each later tap executed with fresh errors from the
  same draw's stream, the policy asked for the next tap from where the object really is, until
  the pose is within tolerance (or 16 taps, or the policy finds no tap): the share of draws that
  reach the goal and the taps they take (mean, sd), and each policy step's CPU time
  (``time.process_time``: the load changes it far less than wall time). The NLP policies
  re-solve warm from their previous solution shifted by one tap (``taptraj.planners.nlp``).

The errors are those the margins are planned for (the planners' own error model), so this checks
the margins' construction, not the model's fidelity to a real table. A margin at ``confidence``
c sigma covers the draws inside the c-sigma ellipse (for c = 2, 86 % of Gaussian draws in two
dimensions, 74 % in three), but the margins are worst cases of linearised constraints, so draws
outside the ellipse mostly stay feasible too; ``--confidence`` re-plans with other margins.
The test is weak for plans of three taps or more: in the README's run the exact planner's two
taps reached the goal from every executed pose of every such plan. Times are per policy step
(median CPU time), on a shared machine: compare within a run.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from taptraj.errors import TaptrajError
from taptraj.nlp import NlpPlanner, TapSequenceProblem, from_guesses
from taptraj.solving import policy
from taptraj.problem import load_problem

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"
TASKS = {"paper": "paper_positioning.yaml", "long": "long_positioning.yaml"}
KINDS = ("exact", "conservative", "multitap", "nlp", "robust_nlp")
MAX_LOOP = 16


def execute(pose0, predicted, errors, xi) -> np.ndarray:
    """The pose a tap planned from ``pose0`` to ``predicted`` really reaches with errors ``xi`` (3,)."""
    D = np.asarray(predicted, float) - pose0
    d = float(np.hypot(D[0], D[1]))
    e = D[:2] / d if d > 0 else np.array([1.0, 0.0])
    along = d * (1 + errors.translation * xi[0])
    side = d * errors.lateral * xi[1]
    return pose0 + np.array([*(along * e + side * np.array([-e[1], e[0]])), D[2] * (1 + errors.rotation * xi[2])])


class RestOracle:
    """Can N remaining taps still reach the goal from a pose (in the planners' nominal model)?

    Yes if any of three independent witnesses finds such a plan: the paper's exact planner (its
    one or two taps through the reachable cones; axisymmetric objects), the plain NLP with the
    plan's remaining taps warm-started from their twists, or the plain NLP's fewest taps (1 .. N)
    from its own split of the move. One witness alone is not enough: from a plan's own twists
    IPOPT reports ``Infeasible_Problem_Detected`` for poses the exact planner reaches in one tap
    (measured on the paper task, robust plan at 2.8 sigma: 2 of 6 draws).
    """

    def __init__(self, problem):
        self.problem = problem
        self.nlp = NlpPlanner(TapSequenceProblem.from_problem(problem))
        self.exact = policy(problem, "exact") if policy_applies(problem, "exact") else None
        self.witness: dict[str, int] = {"tolerance": 0, "exact": 0, "nlp_plan_warm": 0, "nlp_split": 0, "none": 0}

    def __call__(self, plan, pose) -> bool:
        problem, n = self.problem, len(plan.taps) - 1
        found = self._witness(plan, pose, n)
        self.witness[found or "none"] += 1
        return found is not None

    def _witness(self, plan, pose, n: int) -> str | None:
        problem = self.problem
        if problem.tolerance.holds(pose, problem.goal):
            return "tolerance"
        if n == 0:
            return None
        if self.exact is not None:
            try:
                tap = self.exact.step(pose, 0)
            except TaptrajError:
                tap = None
            if tap is not None and tap.expected_taps is not None and tap.expected_taps <= n:
                return "exact"
        goal = problem.goal.copy()
        goal[2] = pose[2] + math.remainder(goal[2] - pose[2], 2 * math.pi)
        values = self.nlp.problem.values(start=pose, goal=goal)
        try:
            warm = from_guesses(problem.slider, self.nlp.mesh, pose, [t.twist for t in plan.taps[1:]])
        except (TaptrajError, ValueError):
            warm = None
        if warm is not None and self.nlp.solve(n, values, warm).solved:
            return "nlp_plan_warm"
        if self.nlp.plan(values, first=1, last=n).solved:
            return "nlp_split"
        return None


def policy_applies(problem, kind: str) -> bool:
    from taptraj.planners.registry import planner_class
    from taptraj.problem import PlannerKind

    return planner_class(PlannerKind(kind)).applies(problem) is None


def run(task: str, kind: str, draws: int, seed: int, confidence: float | None = None) -> dict:
    problem = load_problem(PROBLEMS / TASKS[task])
    if confidence is not None:  # the planners' margins at another confidence (the draws' sigmas unchanged)
        problem = replace(problem, error_model=replace(problem.error_model, confidence=confidence))
    pol = policy(problem, kind)
    t0 = time.perf_counter()
    nominal = pol.plan()
    plan_time = time.perf_counter() - t0
    row = dict(task=task, planner=kind, confidence=problem.error_model.confidence, draws=draws, planned=len(nominal.taps), status=nominal.status.value,
               plan_time=plan_time)
    if nominal.status.value not in ("unverified", "solved") or not nominal.taps:
        return row | {"message": nominal.message}
    margins = [t.margin for t in nominal.taps if t.margin is not None]
    row["margin"] = min(margins) if margins else None
    oracle = RestOracle(problem)
    errors = problem.error_model
    feasible, reached, counts, step_times, failures, fallbacks = 0, 0, [], [], 0, 0
    solves0 = len(getattr(pol, "solves", ()))
    bar = tqdm(range(draws), desc=f"{task} {kind}", unit="draw", file=sys.stderr, leave=False)
    for i in bar:
        rng = np.random.default_rng([seed, i])
        if hasattr(pol, "reset"):
            pol.reset()
        first = nominal.taps[0]
        pose = execute(problem.start, first.predicted_pose, errors, rng.normal(size=3))
        feasible += oracle(nominal, pose)
        # the closed loop: the policy's next tap from where the object really is
        pol.step(problem.start, 0)  # (the plan's first tap, executed above: the policy now acts on its plan)
        n = 1
        while not problem.tolerance.holds(pose, problem.goal) and n < MAX_LOOP:
            t1 = time.process_time()
            try:
                tap = pol.step(pose, n)
            except TaptrajError:
                failures += 1
                break
            step_times.append(time.process_time() - t1)
            if tap is None:
                break
            fallbacks += tap.extras.fallback is not None
            pose = execute(pose, tap.predicted_pose, errors, rng.normal(size=3))
            n += 1
        if problem.tolerance.holds(pose, problem.goal):
            reached += 1
            counts.append(n)
        bar.set_postfix_str(f"rest feasible {feasible / (i + 1) * 100:.1f} %, reached {reached / (i + 1) * 100:.1f} %")
    bar.close()
    solves = list(getattr(pol, "solves", ())[solves0:])
    shifted = [s for s in solves if s.start == "shifted"]
    # each failed shifted re-solve, and whether the policy's fresh start of the same count then solved
    failed = []
    for i, s in enumerate(solves):
        if s.start == "shifted" and s.status != "solved":
            after = next((t for t in solves[i + 1:] if t.tap == s.tap and t.n_taps == s.n_taps), None)
            failed.append(dict(n_taps=s.n_taps, ipopt_status=s.ipopt_status, iterations=s.iterations,
                               fresh_same_count=None if after is None else after.status))
    return row | dict(feasible=feasible / draws, reached=reached / draws,
                      within=sum(c <= len(nominal.taps) for c in counts) / draws,
                      shifted=len(shifted), shifted_failed=sum(s.status != "solved" for s in shifted),
                      shifted_failures=failed,
                      mean=statistics.mean(counts) if counts else math.nan,
                      sd=statistics.pstdev(counts) if counts else math.nan,
                      step=statistics.median(step_times) if step_times else math.nan,
                      failures=failures, fallbacks=fallbacks / draws, witness=oracle.witness, wall=time.perf_counter() - t0)


def label(row: dict) -> str:
    """The planner kind, with the margins' confidence where it is not the task's (2 sigma)."""
    c = row.get("confidence", 2.0)
    return row["planner"] if c == 2.0 else f"{row['planner']} (margins at {c:g} sigma)"


def table(rows: list[dict]) -> str:
    lines = ["| task | planner | planned taps | smallest margin (mm) | rest feasible | reached goal | "
             "within planned taps | shifted re-solves failed | taps to goal (mean +- sd) | one policy step (median CPU) "
             "| plan |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if "feasible" not in r:
            lines.append(f"| {r['task']} | {label(r)} | - | - | - | - | - | - | {r.get('message', r['status'])} | - | - |")
            continue
        shifted = (f"{r['shifted_failed']} of {r['shifted']}" if r.get("shifted") else "-")
        margin = "-" if r.get("margin") is None else f"{round(r['margin'] * 1e3, 3) + 0.0:+.3f}"
        lines.append(f"| {r['task']} | {label(r)} | {r['planned']} | {margin} | {r['feasible'] * 100:.1f} % | "
                     f"{r['reached'] * 100:.1f} % | {r.get('within', math.nan) * 100:.1f} % | {shifted} | {r['mean']:.2f} +- {r['sd']:.2f} | {r['step'] * 1e3:.1f} ms | "
                     f"{r['plan_time']:.2f} s |")
    return "\n".join(lines)


def failures(rows: list[dict]) -> str:
    """Every failed shifted re-solve of the rows, one line each."""
    lines = ["", "Failed shifted re-solves (remaining taps, IPOPT's status, iterations; then the policy's fresh "
             "start of the same count)", ""]
    for r in rows:
        for f in r.get("shifted_failures", ()):
            lines.append(f"{r['task']} {label(r)}: {f['n_taps']} taps, {f['ipopt_status']}, {f['iterations']} "
                         f"iterations; fresh start of {f['n_taps']}: {f['fresh_same_count'] or 'not tried'}")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=200)
    ap.add_argument("--task", choices=("paper", "long", "both"), default="both")
    ap.add_argument("--planners", default=",".join(KINDS), help="comma-separated planner kinds")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--confidence", type=float, help="the planners' margins at this many sigma (default: the task's)")
    ap.add_argument("--json", type=Path, help="write the rows here (JSON) as well")
    ap.add_argument("--merge", type=Path, nargs="+", help="print one table from rows written by --json")
    ap.add_argument("--failures", action="store_true",
                    help="list every failed shifted re-solve and whether a fresh start of the same tap count solved")
    args = ap.parse_args()
    if args.merge:
        rows = [r for path in args.merge for r in json.loads(path.read_text())]
        print(table(rows))
        if args.failures:
            print(failures(rows))
        return
    kinds = [k.strip() for k in args.planners.split(",") if k.strip()]
    unknown = sorted(set(kinds) - set(KINDS))
    if unknown:
        ap.error(f"--planners: unknown kind(s) {', '.join(unknown)} (expected {', '.join(KINDS)})")
    tasks = [t for t in TASKS if args.task in (t, "both")]
    rows = []
    for task in tasks:
        for kind in kinds:
            rows.append(run(task, kind, args.draws, args.seed, args.confidence))
            print(f"row: {json.dumps(rows[-1])}", file=sys.stderr, flush=True)
            if args.json:
                args.json.write_text(json.dumps(rows, indent=1))
    print(f"\nRobustness ({args.draws} draws per row, seed {args.seed}; errors from each task's error model)\n")
    print(table(rows))
    if args.failures:
        print(failures(rows))


if __name__ == "__main__":
    main()
