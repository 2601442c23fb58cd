"""Benchmark of the tap-sequence NLP (issue 9): speed of builds, cold and warm solves by IPOPT, and
the collocation's accuracy against shooting. (Every NLP here is built with ``newton=False``: these
are IPOPT's times; ``bench/bench_nlp_versus.py`` measures the re-solves users get, old code
against new.)

Run:  python bench/bench_nlp.py [--quick] [--no-jit] [--no-variants] [--accuracy-only]

Tasks (taptraj.nlp.examples): the paper's (10 mm and 10 deg to 1 mm and 1 deg, a disk whose
striker gives a third of the rotation per 10 mm tap) and a long one (40 mm, 10 mm sideways,
60 deg). Per task and configuration: the build (transcription and IPOPT's solver), the cold solve
from our own initialiser, and the median warm re-solve over perturbed problems as in closed
loop (alternately the goal and the start moved by 0.3 mm / 0.2 deg, 1-sigma), warm-started from
the unperturbed solution; then IPOPT's iterations, the inverse impacts that recover the commands,
and the geometric single-tap planner's time for one tap (the baseline of the ratio column). The
accuracy table fires each plan's commands through the forward model (scipy, rtol 1e-10) and
reports the largest mismatch of the shot rest poses against the collocated ones, per mesh.
The variants table re-solves the robust 5-tap paper task warm under one change each (mesh,
compiled rates, IPOPT's options, the Hessian) and splits IPOPT's time: its wall and CPU time
(``time.process_time``; on a loaded machine wall time is up to three times the CPU time), the CPU
time of the NLP's function evaluations (Lagrangian Hessian, constraint Jacobian, all; CasADi's
``t_proc_nlp_*`` statistics) and the rest (IPOPT's own linear solves and iterations), then the
wall time of recovering the five commands afterwards (inverse impacts).
The machine is shared: compare ratios, not absolute times, between runs.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from taptraj.nlp import LogSpeedMesh, NlpPlanner, shoot, split_guess
from taptraj.nlp import TapSequenceNLP, TapSequenceProblem
from taptraj.nlp.ipopt import WARM_IPOPT
from taptraj.problem import load_problem

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


def paper_task() -> TapSequenceProblem:
    """The shipped paper task (problems/paper_positioning.yaml)."""
    return TapSequenceProblem.from_problem(load_problem(PROBLEMS / "paper_positioning.yaml"))


def long_task() -> TapSequenceProblem:
    """The shipped long task (problems/long_positioning.yaml)."""
    return TapSequenceProblem.from_problem(load_problem(PROBLEMS / "long_positioning.yaml"))
from taptraj.planners.single_tap import TapPlanner


def progress(text: str) -> None:
    print(f"  ... {text}", file=sys.stderr, flush=True)


def speed_rows(task, name: str, n: int, robust: bool, jit: bool, repeats: int, baseline: float) -> dict:
    problem = task()
    planner = NlpPlanner(problem, robust=robust, max_iter=300, newton=False)  # (IPOPT's re-solves)
    t0 = time.perf_counter()
    nlp = planner.nlp(n) if not jit else None
    if jit:
        from taptraj.nlp import TapSequenceNLP

        nlp = TapSequenceNLP(problem.slider, problem.device, n, planner.mesh, None, problem.objective, robust,
                             jit=True, max_iter=300, newton=False)
    build = time.perf_counter() - t0
    warm0 = split_guess(problem, n, nlp.mesh)
    cold = nlp.solve(problem.values(), warm0)
    if not cold.solved:
        return dict(task=name, config=f"{n} {'robust ' if robust else ''}taps{' jit' if jit else ''}",
                    build=build, cold=cold.solve_time_s, cold_iters=cold.iterations, warm=float("nan"),
                    warm_iters=float("nan"), cpu=float("nan"), ok=f"cold: {cold.ipopt_status}", recover=float("nan"), ratio=float("nan"))
    nlp.solve(problem.values(), cold.warm)  # (creates the warm-start solver once)
    rng = np.random.default_rng(5)
    times, iters, rec, ok, cpus = [], [], [], 0, []
    for i in range(repeats):
        dp = rng.normal(size=3) * [3e-4, 3e-4, np.radians(0.2)]
        values = problem.values(goal=problem.goal + dp) if i % 2 == 0 else problem.values(start=problem.start + dp)
        sol = nlp.solve(values, cold.warm)
        times.append(sol.ipopt_time_s)
        cpus.append(sol.ipopt_cpu_time_s)
        iters.append(sol.iterations)
        rec.append(sol.solve_time_s - sol.ipopt_time_s)
        ok += sol.solved
    warm = statistics.median(times)
    return dict(task=name, config=f"{n} {'robust ' if robust else ''}taps{' jit' if jit else ''}", build=build,
                cpu=statistics.median(cpus), cold=cold.ipopt_time_s, cold_iters=cold.iterations, warm=warm, warm_iters=statistics.median(iters),
                ok=f"{ok}/{repeats}", recover=statistics.median(rec), ratio=warm / baseline)


#: the robust 5-tap warm re-solve under one change each: (label, mesh, jit, hessian, cold options, warm options)
VARIANTS = [
    ("default (4 x 4 mesh, exact Hessian)", LogSpeedMesh(), False, "exact", {}, None),
    ("mesh 1 x 8", LogSpeedMesh(1, 8), False, "exact", {}, None),
    ("mesh 1 x 9", LogSpeedMesh(1, 9), False, "exact", {}, None),
    ("mesh 2 x 5", LogSpeedMesh(2, 5), False, "exact", {}, None),
    ("compiled rates (jit)", LogSpeedMesh(), True, "exact", {}, None),
    ("limited-memory Hessian", LogSpeedMesh(), False, "limited-memory", {}, None),
    ("tol 1e-8 (default 1e-10)", LogSpeedMesh(), False, "exact", {"tol": 1e-8}, None),
    ("mu_oracle quality-function", LogSpeedMesh(), False, "exact", {}, WARM_IPOPT | {"mu_oracle": "quality-function"}),
    ("mu_strategy monotone", LogSpeedMesh(), False, "exact", {}, WARM_IPOPT | {"mu_strategy": "monotone"}),
    ("warm bound pushes 1e-6 (default 1e-9)", LogSpeedMesh(), False, "exact", {},
     WARM_IPOPT | {k: 1e-6 for k in ("warm_start_bound_push", "warm_start_mult_bound_push",
                                     "warm_start_slack_bound_push")}),
    ("no warm_start_init_point (primal start only)", LogSpeedMesh(), False, "exact", {},
     {k: v for k, v in WARM_IPOPT.items() if not k.startswith("warm_start")}),
]


def variant_rows(repeats: int, jit: bool) -> list[dict]:
    """The robust 5-tap warm re-solve of the paper task under each of :data:`VARIANTS`."""
    problem = paper_task()
    rows = []
    for label, mesh, use_jit, hessian, cold_opts, warm_opts in VARIANTS:
        if use_jit and not jit:
            continue
        progress(f"variant: {label}")
        nlp = TapSequenceNLP(problem.slider, problem.device, 5, mesh, None, problem.objective, True, hessian,
                             jit=use_jit, max_iter=300, newton=False)
        nlp.set_ipopt_options(cold_opts, warm_opts)
        cold = nlp.solve(problem.values(), split_guess(problem, 5, mesh))
        if not cold.solved:
            rows.append(dict(label=label, failed=f"cold: {cold.ipopt_status} after {cold.iterations} iterations"))
            continue
        nlp.solve(problem.values(), cold.warm)
        rng = np.random.default_rng(5)
        wall, cpu, iters, split, ok, recover = [], [], [], {}, 0, []
        for i in range(repeats):
            dp = rng.normal(size=3) * [3e-4, 3e-4, np.radians(0.2)]
            values = problem.values(goal=problem.goal + dp) if i % 2 == 0 else problem.values(start=problem.start + dp)
            sol = nlp.solve(values, cold.warm)
            cpu.append(sol.ipopt_cpu_time_s)
            wall.append(sol.ipopt_time_s)
            recover.append(sol.solve_time_s - sol.ipopt_time_s)
            iters.append(sol.iterations)
            ok += sol.solved
            stats = nlp.solver_stats(warm=True)
            for key in ("hess_l", "jac_g"):
                split.setdefault(key, []).append(stats.get(f"t_proc_nlp_{key}", 0.0))
            split.setdefault("functions", []).append(sum(v for k, v in stats.items() if k.startswith("t_proc_nlp_")))
        med = {k: statistics.median(v) for k, v in split.items()}
        rows.append(dict(label=label, nodes=mesh.n_nodes - 1, size=nlp.size, wall=statistics.median(wall),
                         cpu=statistics.median(cpu), iters=statistics.median(iters), ok=f"{ok}/{repeats}",
                         hess=med["hess_l"], jac=med["jac_g"], functions=med["functions"],
                         rest=statistics.median(cpu) - med["functions"], recover=statistics.median(recover)))
    return rows


def square_task() -> TapSequenceProblem:
    """The shipped square task (problems/square_positioning.yaml)."""
    return TapSequenceProblem.from_problem(load_problem(PROBLEMS / "square_positioning.yaml"))


def accuracy_rows(meshes, goals, task=paper_task) -> list[dict]:
    rows = []
    problem = task()
    for mesh in meshes:
        planner = NlpPlanner(problem, mesh=mesh, newton=False)
        worst = [0.0, 0.0]
        t_warm = []
        for g in goals:
            sol = planner.plan(problem.values(goal=g))
            if not sol.solved:
                continue
            shot = shoot(sol, problem.slider, problem.device)
            worst = [max(worst[0], shot.position), max(worst[1], shot.heading)]
            again = planner.nlp(sol.n_taps, sol.warm.edges).solve(problem.values(goal=g + [2e-4, 0, 0.002]), sol.warm)
            t_warm.append(again.ipopt_time_s)
        rows.append(dict(mesh=f"{mesh.intervals} x {mesh.degree}, U {mesh.horizon:g}, grading {mesh.grading:g}",
                         nodes=mesh.n_nodes, position=worst[0], heading=worst[1],
                         warm=statistics.median(t_warm) if t_warm else float("nan")))
        progress(f"mesh {rows[-1]['mesh']}")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer re-solves and meshes")
    ap.add_argument("--no-jit", action="store_true", help="skip the compiled variants (they need gcc)")
    ap.add_argument("--no-variants", action="store_true", help="skip the table of speed variants")
    ap.add_argument("--accuracy-only", action="store_true", help="only the collocation-vs-shooting table")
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

    # the geometric planners' policy step ("which tap now?") from perturbed poses, for comparison
    from taptraj.solving import policy

    steps = {}
    for task_file, name in (() if args.accuracy_only else (("paper_positioning.yaml", "paper"),
                                                             ("long_positioning.yaml", "long"))):
        prob = load_problem(PROBLEMS / task_file)
        for kind in ("exact", "conservative", "multitap"):
            pol = policy(prob, kind)
            pol.step(prob.start, 0)
            rng = np.random.default_rng(2)
            t = []
            for _ in range(repeats):
                pose = prob.start + rng.normal(size=3) * [1e-3, 1e-3, 0.02]
                t0 = time.perf_counter()
                pol.step(pose, 1)
                t.append(time.perf_counter() - t0)
            steps[(name, kind)] = statistics.median(t)

    rows = []
    for task, name in (() if args.accuracy_only else ((paper_task, "paper"), (long_task, "long"))):
        for n, robust in ((2, False), (5, True)):
            for jit in ((False,) if args.no_jit else (False, True)):
                progress(f"{name}: {n} {'robust ' if robust else ''}taps{' (jit)' if jit else ''}")
                rows.append(speed_rows(task, name, n, robust, jit, repeats, baseline))

    if rows:
        print(f"\nSpeed (one run; warm = median of {repeats} perturbed re-solves; baseline: the geometric "
              f"single-tap planner, {baseline * 1e3:.1f} ms per tap)\n")
        print("Geometric planners, one policy step from a perturbed pose (median): " + "; ".join(
            f"{name} {kind} {t * 1e3:.2f} ms" for (name, kind), t in steps.items()) + "\n")
        print("| task | NLP | build | cold solve (iterations) | warm re-solve (iterations) | its CPU time | solved | "
              "command recovery | warm / single-tap planner |")
        print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        for r in rows:
            print(f"| {r['task']} | {r['config']} | {r['build']:.2f} s | {r['cold'] * 1e3:.0f} ms ({r['cold_iters']}) | "
                  f"{r['warm'] * 1e3:.1f} ms ({r['warm_iters']:g}) | {r['cpu'] * 1e3:.1f} ms | {r['ok']} | {r['recover'] * 1e3:.1f} ms | "
                  f"{r['ratio']:.2f}x |")

    if not (args.no_variants or args.accuracy_only):
        var = variant_rows(repeats, not args.no_jit)
        print(f"\nWhat the robust 5-tap warm re-solve spends (paper task, median of {repeats} perturbed re-solves; "
              "CPU ms; one change per row)\n")
        print("| variant | points per slide | variables, constraints | wall | CPU | iterations | solved | "
              "Hessian | Jacobian | all functions | IPOPT's own (linear solves, iterations) | command recovery (wall) |")
        print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        for r in var:
            if "failed" in r:
                print(f"| {r['label']} | | | | | | {r['failed']} | | | | | |")
                continue
            print(f"| {r['label']} | {r['nodes']} | {r['size'][0]}, {r['size'][1]} | {r['wall'] * 1e3:.1f} | "
                  f"{r['cpu'] * 1e3:.1f} | {r['iters']:g} | {r['ok']} | {r['hess'] * 1e3:.1f} | {r['jac'] * 1e3:.1f} | "
                  f"{r['functions'] * 1e3:.1f} | {r['rest'] * 1e3:.1f} | {r['recover'] * 1e3:.1f} |")

    rng = np.random.default_rng(9)
    goals = [problem.goal] + [np.array([rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), rng.uniform(-0.3, 0.3)])
                              for _ in range(2 if args.quick else 5)]
    meshes = [LogSpeedMesh(4, 4, 5.0), LogSpeedMesh(8, 3, 7.0), LogSpeedMesh(12, 3, 7.0, 1.0), LogSpeedMesh(4, 4, 7.0),
              LogSpeedMesh(3, 4, 5.0), LogSpeedMesh(4, 5, 5.0), LogSpeedMesh(8, 2, 5.0), LogSpeedMesh(1, 8, 5.0),
              LogSpeedMesh(1, 9, 5.0), LogSpeedMesh(2, 5, 5.0)]
    if args.quick:
        meshes = meshes[:3]
    acc = accuracy_rows(meshes, goals)
    print(f"\nCollocation vs shooting ({len(goals)} paper-task goals, fewest taps; worst shot rest-pose mismatch)\n")
    print("| mesh (intervals x degree, horizon U, grading) | nodes per slide | position | heading | warm re-solve |")
    print("| --- | --- | --- | --- | --- |")
    for r in acc:
        print(f"| {r['mesh']} | {r['nodes']} | {r['position']:.1e} m | {r['heading']:.1e} rad | {r['warm'] * 1e3:.1f} ms |")

    square = square_task()
    goals = [square.goal] + [square.goal + np.array([rng.uniform(-0.01, 0.01), rng.uniform(-0.01, 0.01),
                                                     rng.uniform(-0.2, 0.2)]) for _ in range(2 if args.quick else 4)]
    acc = accuracy_rows([LogSpeedMesh(), LogSpeedMesh(1, 8, 5.0)], goals, square_task)
    print(f"\nThe same for the square (problems/square_positioning.yaml, {len(goals)} goals)\n")
    print("| mesh (intervals x degree, horizon U, grading) | nodes per slide | position | heading | warm re-solve |")
    print("| --- | --- | --- | --- | --- |")
    for r in acc:
        print(f"| {r['mesh']} | {r['nodes']} | {r['position']:.1e} m | {r['heading']:.1e} rad | {r['warm'] * 1e3:.1f} ms |")


if __name__ == "__main__":
    main()
