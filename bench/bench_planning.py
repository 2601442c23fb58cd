"""Planning every shipped problem with every planner that applies: taps, verification, times.

Run:  python bench/bench_planning.py [--repeats N]

Per problem and planner: taps (and the count the planner expected), whether the shooting
verifier confirmed the plan, the one-time setup (the slide table and the tap fan, shared by the
planners of a problem), the time to plan (the nominal rollout), one policy step from the start
(the feedback use: "which tap now?", median of N), and the verifier's time. The baseline, timed
in the same run, is the single-tap planner (`TapPlanner.plan`: inverse sliding, inverse
impact, and a forward re-simulation) on the same object: ratios below 1 mean a policy step
answers faster than one single-tap plan. A 30 Hz camera frame is 33 ms. The machine is shared:
compare ratios, not absolute times, between runs.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from taptraj.errors import InfeasibleError
from taptraj.inverse.sliding import inverse_solver
from taptraj.model.slider import clear_caches
from taptraj.planners.registry import PLANNERS, planner_class
from taptraj.planners.single_tap import TapPlanner
from taptraj.solving import policy
from taptraj.problem import load_problem
from taptraj.verify import verify

from bench_sliding import median_time  # noqa: E402 - the benches share their timer

ROOT = Path(__file__).resolve().parent.parent


def _failing(pol, pose) -> None:
    try:
        pol.step(pose)
    except InfeasibleError:
        pass


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15, help="repeats of one policy step (median)")
    args = ap.parse_args()
    files = sorted((ROOT / "problems").glob("*_positioning.yaml")) + sorted((ROOT / "problems").glob("*infeasible*.yaml"))
    print(f"{'problem':24} {'planner':13} {'taps':>5} {'exp':>4} {'status':20} {'setup s':>8} {'plan s':>8} "
          f"{'step ms':>8} {'verify s':>9} {'step/base':>10} {'mismatch':>9}")
    for path in files:
        problem = load_problem(path)
        clear_caches()  # each problem's one-time setup is timed, even where an earlier one had the same models
        t = time.perf_counter()
        inverse_solver(problem.slider).table  # the one-time setup: slide table ...
        first = None
        for kind in PLANNERS:
            if planner_class(kind).applies(problem) is None:
                try:
                    first = policy(problem, kind)  # ... and the tap fan, shared by the planners
                except Exception:  # noqa: BLE001 - an infeasible chain: setup still counted
                    pass
                break
        setup = time.perf_counter() - t
        # baseline: one single-tap plan of the first tap's move, on the same object
        base = None
        if first is not None:
            try:
                tap = first.step(problem.start)
                if tap is not None:
                    tp = TapPlanner(problem.slider, problem.device)
                    move = tap.target - problem.start
                    base = median_time(lambda: tp.plan(move, problem.start), max(3, args.repeats // 5))
            except Exception:  # noqa: BLE001 - infeasible problems have no first tap
                base = None
        for kind in PLANNERS:
            why = planner_class(kind).applies(problem)
            name = f"{path.name[:-5]:24} {kind.value:13}"
            if why is not None:
                print(f"{name} {'-':>5} {'-':>4} {'does not apply':20}")
                continue
            try:
                pol = policy(problem, kind)
            except Exception as e:  # noqa: BLE001 - e.g. the multitap chain cannot be built
                print(f"{name} {0:5d} {'-':>4} {'infeasible':20}  ({str(e)[:60]}...)")
                continue
            t = time.perf_counter()
            plan = pol.plan()
            plan_s = time.perf_counter() - t
            try:
                step = median_time(lambda: pol.step(problem.start), args.repeats)
            except InfeasibleError:  # the policy finds no tap: time the failing step all the same
                step = median_time(lambda: _failing(pol, problem.start), args.repeats)
            verified = plan
            if plan.status.value == "unverified":
                verified = verify(problem, plan)
            ratio = f"{step / base:10.3f}" if base else f"{'-':>10}"
            exp = "-" if plan.expected_taps is None else str(plan.expected_taps)
            # planners' model vs the verifier: the largest per-tap miss (m, or rad times rho)
            rho = problem.slider.rho
            miss = max((max(np.hypot(*t.mismatch[:2]), rho * abs(t.mismatch[2])) for t in verified.taps
                        if t.mismatch is not None), default=0.0)
            print(f"{name} {len(plan.taps):5d} {exp:>4} {verified.status.value:20} {setup:8.3f} {plan_s:8.3f} "
                  f"{step * 1e3:8.2f} {verified.verify_time_s:9.3f} {ratio} {miss:9.1e}")
        if base:
            print(f"{'':24} {'baseline':13} {'':5} {'':4} {'TapPlanner.plan':20} {'':8} {'':8} {base * 1e3:8.2f}")
    print("\nsetup: slide table + tap fan, once per problem; step: one policy step from the start (median of "
          f"{args.repeats}); mismatch: largest |verified - predicted| rest pose of a tap (m; heading as rho * rad)")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
