"""Benchmark of the tap-sequence NLP (issue 9): speed of builds, cold and warm solves, and the
collocation's accuracy against shooting.

Run:  python bench/bench_nlp.py [--quick] [--no-jit]

Tasks (taptraj.nlp.examples): the paper's (10 mm and 10 deg to 1 mm and 1 deg, a disk whose
striker gives a third of the rotation per 10 mm tap) and a long one (40 mm, 10 mm sideways,
60 deg). Per task and configuration: the build (transcription and IPOPT's solver), the cold solve
from our own initialiser, and the median warm re-solve over perturbed problems as in closed
loop (alternately the goal and the start moved by 0.3 mm / 0.2 deg, 1-sigma), warm-started from
the unperturbed solution; then IPOPT's iterations, the inverse impacts that recover the commands,
and the geometric single-tap planner's time for one tap (the baseline of the ratio column). The
accuracy table fires each plan's commands through the forward model (scipy, rtol 1e-10) and
reports the largest mismatch of the shot rest poses against the collocated ones, per mesh.
The machine is shared: compare ratios, not absolute times, between runs.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from taptraj.nlp import LogSpeedMesh, NlpPlanner, shoot, split_guess
from taptraj.nlp.examples import long_task, paper_task
from taptraj.planners.single_tap import TapPlanner


def progress(text: str) -> None:
    print(f"  ... {text}", file=sys.stderr, flush=True)


def speed_rows(task, name: str, n: int, robust: bool, jit: bool, repeats: int, baseline: float) -> dict:
    problem = task()
    planner = NlpPlanner(problem, robust=robust, max_iter=300)
    t0 = time.perf_counter()
    nlp = planner.nlp(n) if not jit else None
    if jit:
        from taptraj.nlp import TapSequenceNLP

        nlp = TapSequenceNLP(problem.slider, problem.device, n, planner.mesh, None, problem.objective, robust,
                             jit=True, max_iter=300)
    build = time.perf_counter() - t0
    warm0 = split_guess(problem, n, nlp.mesh)
    cold = nlp.solve(problem.values(), warm0)
    if not cold.solved:
        return dict(task=name, config=f"{n} {'robust ' if robust else ''}taps{' jit' if jit else ''}",
                    build=build, cold=cold.solve_time, cold_iters=cold.iterations, warm=float("nan"),
                    warm_iters=float("nan"), ok=f"cold: {cold.ipopt_status}", recover=float("nan"), ratio=float("nan"))
    nlp.solve(problem.values(), cold.warm)  # (creates the warm-start solver once)
    rng = np.random.default_rng(5)
    times, iters, rec, ok = [], [], [], 0
    for i in range(repeats):
        dp = rng.normal(size=3) * [3e-4, 3e-4, np.radians(0.2)]
        values = problem.values(goal=problem.goal + dp) if i % 2 == 0 else problem.values(start=problem.start + dp)
        sol = nlp.solve(values, cold.warm)
        times.append(sol.ipopt_time)
        iters.append(sol.iterations)
        rec.append(sol.solve_time - sol.ipopt_time)
        ok += sol.solved
    warm = statistics.median(times)
    return dict(task=name, config=f"{n} {'robust ' if robust else ''}taps{' jit' if jit else ''}", build=build,
                cold=cold.ipopt_time, cold_iters=cold.iterations, warm=warm, warm_iters=statistics.median(iters),
                ok=f"{ok}/{repeats}", recover=statistics.median(rec), ratio=warm / baseline)


def accuracy_rows(meshes, goals) -> list[dict]:
    rows = []
    problem = paper_task()
    for mesh in meshes:
        planner = NlpPlanner(problem, mesh=mesh)
        worst = [0.0, 0.0]
        t_warm = []
        for g in goals:
            sol = planner.plan(problem.values(goal=g))
            if not sol.solved:
                continue
            shot = shoot(sol, problem.slider, problem.device)
            worst = [max(worst[0], shot.position), max(worst[1], shot.heading)]
            again = planner.nlp(sol.n_taps).solve(problem.values(goal=g + [2e-4, 0, 0.002]), sol.warm)
            t_warm.append(again.ipopt_time)
        rows.append(dict(mesh=f"{mesh.intervals} x {mesh.degree}, U {mesh.horizon:g}, grading {mesh.grading:g}",
                         nodes=mesh.n_nodes, position=worst[0], heading=worst[1],
                         warm=statistics.median(t_warm) if t_warm else float("nan")))
        progress(f"mesh {rows[-1]['mesh']}")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer re-solves and meshes")
    ap.add_argument("--no-jit", action="store_true", help="skip the compiled variants (they need gcc)")
    args = ap.parse_args()
    repeats = 6 if args.quick else 20

    # baseline: the geometric single-tap planner (inverse slide, inverse impact, forward check) for one tap
    problem = paper_task()
    taps = TapPlanner(problem.slider, problem.device)
    taps.plan([0.005, 0.0, 0.02])
    t = []
    for _ in range(10):
        t0 = time.perf_counter()
        taps.plan([0.005, 0.0, 0.02])
        t.append(time.perf_counter() - t0)
    baseline = statistics.median(t)

    rows = []
    for task, name in ((paper_task, "paper"), (long_task, "long")):
        for n, robust in ((2, False), (5, True)):
            for jit in ((False,) if args.no_jit else (False, True)):
                progress(f"{name}: {n} {'robust ' if robust else ''}taps{' (jit)' if jit else ''}")
                rows.append(speed_rows(task, name, n, robust, jit, repeats, baseline))

    print(f"\nSpeed (one run; warm = median of {repeats} perturbed re-solves; baseline: the geometric "
          f"single-tap planner, {baseline * 1e3:.1f} ms per tap)\n")
    print("| task | NLP | build | cold solve (iterations) | warm re-solve (iterations) | solved | "
          "command recovery | warm / single-tap planner |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['task']} | {r['config']} | {r['build']:.2f} s | {r['cold'] * 1e3:.0f} ms ({r['cold_iters']}) | "
              f"{r['warm'] * 1e3:.1f} ms ({r['warm_iters']:g}) | {r['ok']} | {r['recover'] * 1e3:.1f} ms | "
              f"{r['ratio']:.2f}x |")

    rng = np.random.default_rng(9)
    goals = [problem.goal] + [np.array([rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), rng.uniform(-0.3, 0.3)])
                              for _ in range(2 if args.quick else 5)]
    meshes = [LogSpeedMesh(4, 4, 5.0), LogSpeedMesh(8, 3, 7.0), LogSpeedMesh(12, 3, 7.0, 1.0), LogSpeedMesh(4, 4, 7.0),
              LogSpeedMesh(3, 4, 5.0), LogSpeedMesh(4, 5, 5.0), LogSpeedMesh(8, 2, 5.0)]
    if args.quick:
        meshes = meshes[:3]
    acc = accuracy_rows(meshes, goals)
    print(f"\nCollocation vs shooting ({len(goals)} paper-task goals, fewest taps; worst shot rest-pose mismatch)\n")
    print("| mesh (intervals x degree, horizon U, grading) | nodes per slide | position | heading | warm re-solve |")
    print("| --- | --- | --- | --- | --- |")
    for r in acc:
        print(f"| {r['mesh']} | {r['nodes']} | {r['position']:.1e} m | {r['heading']:.1e} rad | {r['warm'] * 1e3:.1f} ms |")


if __name__ == "__main__":
    main()
