"""Benchmark of the sliding core: forward slides and the inverse sliding problem.

Run:  python bench/bench_sliding.py [--quick]

One table from one run, on the uniform disk R = 0.05 m, M = 0.2 kg, mu = 0.3. Accuracy is
measured against a far tighter integration (rtol 5e-14) in the same process, and every time
is a median over repeats; ratios are against the paper's subdivision method (the baseline)
and the direct integration, both measured here too. The machine is shared: compare ratios,
not absolute times, between runs.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from taptraj.config import slider_from_blocks
from taptraj.inverse.slide_table import SlideTable
from taptraj.inverse.subdivision import inverse_subdivision
from taptraj.model.sliding import slide


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def rel_pose_error(p, ref) -> float:
    d = max(np.hypot(*ref[:2]), 1e-12)
    return max(np.hypot(*(p[:2] - ref[:2])) / d, abs(p[2] - ref[2]) / max(abs(ref[2]), 1e-12))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer cases and repeats")
    args = ap.parse_args()
    n_cases = 3 if args.quick else 8
    n_sub = 1 if args.quick else 3
    reps = 20 if args.quick else 100

    s = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    rng = np.random.default_rng(7)
    twists = [(rng.uniform(0.05, 0.8), rng.uniform(-40, 40)) for _ in range(n_cases)]
    goals = [(rng.uniform(0.002, 0.06), rng.uniform(-1.5, 1.5)) for _ in range(n_cases)]

    t0 = time.perf_counter()
    table = SlideTable(s)
    build = time.perf_counter() - t0

    rows = []
    # --- forward: direct integration (rtol 1e-10) and the table, against rtol 5e-14 (at 1e-13 the reference
    # itself erred by up to 1.2e-11 in one case: more than the table it measures)
    ref = [slide(s, (v, 0.0), w, rtol=5e-14) for v, w in twists]
    t_ode = statistics.median(median_time(lambda v=v, w=w: slide(s, (v, 0.0), w), max(3, reps // 10)) for v, w in twists)
    e_ode = max(rel_pose_error(slide(s, (v, 0.0), w).final_pose, r.final_pose) for (v, w), r in zip(twists, ref))
    t_tab = statistics.median(median_time(lambda v=v, w=w: table.final((v, 0.0), w), reps) for v, w in twists)
    e_tab = max(rel_pose_error(table.final((v, 0.0), w)[0], r.final_pose) for (v, w), r in zip(twists, ref))
    rows.append(("forward slide, direct ODE (rtol 1e-10)", t_ode, e_ode))
    rows.append(("forward slide, scaling-law table", t_tab, e_tab))

    # --- inverse: fast table, and the paper's subdivision (every corner a direct integration)
    def verify(v, w, d, a):
        p = slide(s, (v, 0.0), w, rtol=1e-13).final_pose
        return max(abs(p[0] - d) / d, abs(p[2] - a) / abs(a))

    t_fast = statistics.median(median_time(lambda d=d, a=a: table.inverse(d, a), reps) for d, a in goals)
    e_fast = max(verify(*table.inverse(d, a), d, a) for d, a in goals)
    rows.append(("inverse, fast (table + Newton)", t_fast, e_fast))
    sub_t, sub_e, agree, evals = [], [], [], []
    for d, a in goals[:n_sub]:
        t = time.perf_counter()
        r = inverse_subdivision(s, d, a, tol=1e-7)
        sub_t.append(time.perf_counter() - t)
        sub_e.append(verify(r.speed, r.omega0, d, a))
        v, w = table.inverse(d, a)
        agree.append(max(abs(r.speed - v) / v, abs(r.omega0 - w) / abs(w)))
        evals.append(r.evaluations)
    t_sub = statistics.median(sub_t)
    rows.append((f"inverse, paper's subdivision (tol 1e-7, ~{int(statistics.median(evals))} slides)", t_sub, max(sub_e)))

    print(f"\ntaptraj sliding benchmark: uniform disk, {n_cases} random cases, medians over repeats")
    print(f"table build: {build * 1e3:.0f} ms (once per slider); table self-check "
          f"{max(table.accuracy.distance, table.accuracy.rotation, table.accuracy.time):.1e}\n")
    print(f"| {'operation':<58} | {'median time':>12} | {'max rel. error':>14} | {'speed-up':>10} |")
    print(f"|{'-' * 60}|{'-' * 14}|{'-' * 16}|{'-' * 12}|")
    base = {"forward": t_ode, "inverse": t_sub}
    for name, t, e in rows:
        ratio = base["forward" if name.startswith("forward") else "inverse"] / t
        print(f"| {name:<58} | {_fmt(t):>12} | {e:>14.1e} | {ratio:>9.0f}x |")
    print(f"\nsubdivision vs fast inverse: max relative difference in (v0, omega0) {max(agree):.1e}")
    print("speed-up: against the direct ODE (forward rows) and the subdivision baseline (inverse rows)")
    targets = [("forward table <= 0.5 ms", t_tab <= 5e-4), ("fast inverse <= 0.1 ms", t_fast <= 1e-4),
               (">= 100x faster than subdivision", t_sub / t_fast >= 100), ("agree to 1e-6", max(agree) <= 1e-6)]
    print("targets: " + ", ".join(f"{n}: {'met' if ok else 'MISSED'}" for n, ok in targets))


def _fmt(t: float) -> str:
    return f"{t * 1e6:.1f} us" if t < 1e-3 else (f"{t * 1e3:.2f} ms" if t < 1 else f"{t:.2f} s")


if __name__ == "__main__":
    main()
