"""Where the plain NLP's warm re-solve spends its CPU (Newton's method on the KKT system), part by part.

Run:  python bench/bench_nlp_kkt.py [--codegen] [--repeats N]

The paper task's 2-tap NLP (``problems/paper_positioning.yaml``), re-solved from its own
solution with the start moved by (0.2 mm, 0.1 mm, 0.002 rad): the whole ``TapSequenceNLP.solve``
call, then each part alone (median CPU time of ``--repeats`` calls, ``time.process_time``): the
parameter vector and bounds, Newton's solve, one evaluation of the KKT residual and matrix (their
CasADi instruction counts), one factorisation of the matrix by SuperLU (COLAMD), the solution's
outputs, the next tap's command (the inverse impact); the KKT matrix with CasADi's ``cse`` option;
the matrix factored by CasADi's sparse linear solvers. ``--codegen`` also generates C for the KKT
matrix (``casadi.CodeGenerator``) and times gcc at -O0 and -O1 and the compiled function's
evaluation (minutes of CPU).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np
from scipy.sparse import csc_matrix
from scipy.sparse.linalg import splu

ROOT = Path(__file__).resolve().parents[1]


def cpu_ms(f, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        c0 = time.process_time()
        f()
        times.append(time.process_time() - c0)
    return 1e3 * statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--codegen", action="store_true", help="also compile the KKT matrix with gcc (minutes)")
    ap.add_argument("--repeats", type=int, default=40)
    a = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    from taptraj.nlp import NlpPlanner, TapSequenceProblem, split_guess
    from taptraj.problem import load_problem

    problem = TapSequenceProblem.from_problem(load_problem(ROOT / "problems" / "paper_positioning.yaml"))
    nlp = NlpPlanner(problem).nlp(2)
    cold = nlp.solve(problem.values(), split_guess(problem, 2, nlp.mesh))
    warm = nlp.solve(problem.values(), cold.warm).warm
    values = problem.values(start=problem.start + [2e-4, 1e-4, 0.002])
    kkt = nlp._kkt()
    n = a.repeats
    rows = [("whole re-solve (TapSequenceNLP.solve, memoised factors)", cpu_ms(lambda: nlp.solve(values, warm), n))]
    pvec = nlp.parameter_vector(values)
    rows.append(("parameter vector", cpu_ms(lambda: nlp.parameter_vector(values), n)))
    lbg, ubg = (np.array(b).ravel() for b in nlp._bounds(pvec))
    rows.append(("bounds", cpu_ms(lambda: nlp._bounds(pvec), n)))
    res = kkt.solve(warm.x, warm.lam_g, pvec, lbg, ubg, factors=warm.factors)
    rows.append((f"Newton ({res.steps} steps, {res.factorisations} factorisation(s))",
                 cpu_ms(lambda: kkt.solve(warm.x, warm.lam_g, pvec, lbg, ubg, factors=warm.factors), n)))
    rows.append((f"KKT residual ({kkt._residual.n_instructions()} instructions)",
                 cpu_ms(lambda: kkt._eval(res.x, pvec, res.lam_g), n)))
    act = res.active.astype(float)
    rows.append((f"KKT matrix ({kkt._matrix.n_instructions()} instructions)",
                 cpu_ms(lambda: kkt._matrix(res.x, pvec, res.lam_g, act), n)))
    row, colind, shape = kkt._pattern
    data = np.asarray(kkt._matrix(res.x, pvec, res.lam_g, act), float).ravel()
    A = csc_matrix((data, row, colind), shape=shape)
    rows.append((f"SuperLU factorisation ({shape[0]} x {shape[1]}, {A.nnz} nonzeros)", cpu_ms(lambda: splu(A), n)))
    base = dict(n_taps=2, build_time_s=0.0, robust=False, values=values, iterations=res.steps, ipopt_time_s=0.0,
                ipopt_cpu_time_s=0.0, progress=(), solver="newton")
    rows.append(("the solution's outputs and the next tap's command",
                 cpu_ms(lambda: nlp._solution(res.x, res.lam_g, np.zeros(len(res.x)), res.f, pvec, values,
                                              time.perf_counter(), base, "not_run", ""), n)))
    sol = nlp._solution(res.x, res.lam_g, np.zeros(len(res.x)), res.f, pvec, values, time.perf_counter(), base,
                        "not_run", "")
    rows.append(("of it, the next tap's command (inverse impact)", cpu_ms(lambda: sol.taps[0].recover(), n)))
    f = kkt._matrix
    c0 = time.process_time()
    cse = ca.Function("kkt_matrix_cse", f.sx_in(), f.call(f.sx_in()), {"cse": True})
    build = time.process_time() - c0
    rows.append((f"KKT matrix with cse ({cse.n_instructions()} instructions, {build:.1f} s to build)",
                 cpu_ms(lambda: cse(res.x, pvec, res.lam_g, act), n)))
    sp = ca.Sparsity(shape[0], shape[1], colind.tolist(), row.tolist())
    M = ca.DM(sp, data)
    for name in ("qr", "mumps", "csparse", "lapacklu"):
        try:
            ls = ca.Linsol(f"kkt_{name}", name, sp)
            ls.sfact(M)
            rows.append((f"CasADi linsol {name} (numeric factorisation)", cpu_ms(lambda: ls.nfact(M), n)))
        except RuntimeError as e:
            rows.append((f"CasADi linsol {name}", f"unavailable: {str(e).splitlines()[0][:60]}"))
    if a.codegen:
        with tempfile.TemporaryDirectory(prefix="taptraj-kkt-") as tmp:
            src = Path(tmp) / "kkt_matrix.c"
            gen = ca.CodeGenerator(src.name, {"with_header": False})
            gen.add(f)
            gen.generate(str(Path(tmp)) + os.sep)
            for opt in ("-O0", "-O1"):
                lib = Path(tmp) / f"kkt{opt}.so"
                before = os.times()
                subprocess.run(["gcc", opt, "-fPIC", "-shared", str(src), "-o", str(lib)], check=True)
                after = os.times()
                gcc = after.children_user + after.children_system - before.children_user - before.children_system
                ext = ca.external(f.name(), str(lib))
                rows.append((f"KKT matrix compiled, gcc {opt} ({src.stat().st_size / 1e6:.1f} MB of C, {gcc:.0f} s of "
                             f"CPU to compile)", cpu_ms(lambda: ext(res.x, pvec, res.lam_g, act), n)))
    load = os.getloadavg()
    print(f"\nPaper task, 2 taps, warm re-solve; median CPU of {n} calls; load {load[0]:.1f} on {os.cpu_count()} cores\n")
    print("| part | CPU |")
    print("| --- | --- |")
    for name, ms in rows:
        print(f"| {name} | {ms if isinstance(ms, str) else f'{ms:.3f} ms'} |")


if __name__ == "__main__":
    main()
