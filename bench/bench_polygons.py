"""Cold solves of the shipped polygon problems with every planner that applies (the NLP too).

Run:  python bench/bench_polygons.py [--cold-reaim]

Per problem and planner: the verified plan's taps and the CPU (and wall) time of one cold
``taptraj.solve`` (plan and verify, every cache emptied first: the polygon's reachable set, the
slide table, the tap model; the disk cache is off). The baseline, timed in the same run, is the paper's disk task
(``paper_positioning.yaml``) with the exact planner, also cold. The machine is shared: compare
CPU times and ratios, not wall times, between runs. ``slides``: the trial slides of every
ignore-normal inverse solve (the polygon's commands); ``--cold-reaim`` starts each re-aimed solve
from the equivalent disk's table instead of the first solve's answer (what that warm start saves).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from taptraj.inverse import sliding
from taptraj.model.slider import clear_caches
from taptraj.planners import tapmodel
from taptraj.planners.registry import planner_class
from taptraj.problem import PlannerKind, load_problem
from taptraj.solving import solve

ROOT = Path(__file__).resolve().parent.parent
POLYGONS = ("square_positioning.yaml", "rectangle_positioning.yaml", "polygon_positioning.yaml")
GEOMETRIC = (PlannerKind.EXACT, PlannerKind.CONSERVATIVE, PlannerKind.MULTITAP)
KINDS = GEOMETRIC + (PlannerKind.NLP, PlannerKind.ROBUST_NLP)


SLIDES = [0]
_SOLVE = sliding.InverseSolver.solve


def _counted(self, *args, cold_reaim: bool = False, **kwargs):
    if cold_reaim:
        kwargs.pop("guess", None)
    out = _SOLVE(self, *args, **kwargs)
    SLIDES[0] += out.evaluations
    return out


def cold(problem, kind) -> tuple[object, float, float]:
    """The plan and the CPU and wall seconds of one cold solve."""
    from taptraj.planners import nlp as nlp_policy

    clear_caches()
    tapmodel._MODELS.clear()
    nlp_policy._PLANNERS.clear()  # (the NLP's transcriptions: built again, as in a fresh process)
    SLIDES[0] = 0
    c, w = time.process_time(), time.perf_counter()
    plan = solve(problem, kind)
    return plan, time.process_time() - c, time.perf_counter() - w


def main() -> None:
    reaim = "--cold-reaim" in sys.argv[1:]
    sliding.InverseSolver.solve = lambda self, *a, **k: _counted(self, *a, cold_reaim=reaim, **k)
    os.environ["TAPTRAJ_CACHE_DIR"] = "off"  # cold: no table or fan read from disk (taptraj.cache)
    _, base, base_wall = cold(load_problem(ROOT / "problems" / "paper_positioning.yaml"), PlannerKind.EXACT)
    print(f"baseline: paper disk task, exact, cold: {base:.2f} s CPU ({base_wall:.2f} s wall)")
    print(f"{'problem':28s} {'planner':13s} {'status':10s} {'taps':>4s} {'CPU s':>7s} {'wall s':>7s} {'CPU / base':>10s} {'slides':>6s}")
    for name in POLYGONS:
        p = load_problem(ROOT / "problems" / name)
        for kind in KINDS:
            why = planner_class(kind).applies(p)
            if why is not None:
                print(f"{name:28s} {kind.value:13s} skipped: {why}")
                continue
            plan, cpu, wall = cold(p, kind)
            print(f"{name:28s} {kind.value:13s} {plan.status.value:10s} {len(plan.taps):4d} {cpu:7.2f} {wall:7.2f} "
                  f"{cpu / base:10.2f} {SLIDES[0]:6d}")


if __name__ == "__main__":
    main()
