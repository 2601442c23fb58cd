"""CPU time of one closed-loop step on the polygons: the policy's ``step(observed pose)`` as the
positioning experiment calls it, in the worlds of ``problems/*_noisy_world.yaml``.

Run:  python bench/bench_polygon_steps.py [--trials N] [--planners exact,multitap] [--shapes square,polygon]

Per shape and planner: ``N`` trials (default 10, seed 0, the experiment's trial streams) run in
this process through the experiment's runner (the policy built once, its nominal plan made
outside the trials), every step timed with ``time.process_time`` (CPU, not wall: the machine is
shared); prints the median, mean and 90th percentile of the step times, the steps timed and the
trials' true success. The experiment's own ``plan_time_s`` is wall time, which the load inflates.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from taptraj.experiments.runner import Variant, context, jobs_for, run_job
from taptraj.experiments.setup import load_setup

ROOT = Path(__file__).resolve().parent.parent
SHAPES = ("square", "rectangle", "polygon")
PLANNERS = ("exact", "conservative", "multitap")


def steps(shape: str, kind: str, trials: int) -> tuple[list[float], int]:
    """The CPU seconds of every step of ``trials`` trials, and how many trials succeeded."""
    setup = load_setup(ROOT / "problems" / f"{shape}_noisy_world.yaml")
    jobs = jobs_for(setup, [Variant(kind, kind)], trials, 0)
    policy = context(jobs[0])[1]
    times: list[float] = []
    step = policy.step

    def timed(pose, index=0):
        t = time.process_time()
        try:
            return step(pose, index)
        finally:
            times.append(time.process_time() - t)

    policy.step = timed
    ok = sum(run_job(job).success for job in jobs)
    return times, ok


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--planners", default=",".join(PLANNERS))
    ap.add_argument("--shapes", default=",".join(SHAPES))
    a = ap.parse_args()
    print(f"{'shape':<10} {'planner':<13} {'median':>8} {'mean':>8} {'p90':>8} {'steps':>6} success")
    for shape in a.shapes.split(","):
        for kind in a.planners.split(","):
            t, ok = steps(shape, kind, a.trials)
            ms = np.array(t) * 1e3
            print(f"{shape:<10} {kind:<13} {np.median(ms):6.1f}ms {ms.mean():6.1f}ms {np.percentile(ms, 90):6.1f}ms "
                  f"{len(ms):>6} {ok}/{a.trials}", flush=True)


if __name__ == "__main__":
    main()
