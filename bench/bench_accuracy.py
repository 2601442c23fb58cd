"""Accuracy report of the mechanics core: the numbers quoted in the README.

Run:  python bench/bench_accuracy.py

1. Limit surface: the closed forms (disk, annulus, polygon) against independent quadrature.
2. Slides: taptraj against the independent time-domain simulator of tests/independent.py.
3. Nonaxisymmetric inverse: the lateral miss of the paper's ignore-normal solution.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import independent as ind  # noqa: E402
from test_friction import disk_wrench_by_quadrature  # noqa: E402

from taptraj.config import slider_from_blocks  # noqa: E402
from taptraj.model.friction import DiskFriction, PointSupportFriction, PolygonFriction  # noqa: E402
from taptraj.inverse.sliding import InverseSolver
from taptraj.model.sliding import slide  # noqa: E402


def limit_surface() -> None:
    R = 0.05
    worst = 0.0
    for ratio in np.concatenate([np.geomspace(1e-3, 0.99, 12), [1.0], np.geomspace(1.01, 100, 12)]):
        for inner in (0.0, 0.03):
            f, _, t = DiskFriction(R, inner).wrench(1.0, 0.0, ratio / R)
            qf, qt = disk_wrench_by_quadrature(R, 1.0, ratio / R, inner)
            worst = max(worst, abs(f - qf), abs(t - qt) / R)
    print(f"disk/annulus closed form vs adaptive quadrature (25 ratios x 2): max |error| {worst:.1e} "
          "(force per unit load; torque per unit load and radius)")
    V = np.array([[-0.05, -0.015], [0.05, -0.015], [0.05, 0.015], [-0.05, 0.015]])
    law = PolygonFriction(V)
    pts, wts = ind.rectangle_grid(0.1, 0.03, 400)
    grid = PointSupportFriction(pts, wts)
    rng = np.random.default_rng(0)
    out, near = 0.0, 0.0
    for _ in range(300):
        tw = rng.normal(size=3) * [1, 1, 30]
        c = np.hypot(tw[0], tw[1]) / abs(tw[2])  # distance of the rotation centre from the centre
        err = np.max(np.abs(np.array(law.wrench(*tw)) - np.array(grid.wrench(*tw))))
        if c > 0.06:
            out = max(out, err)
        else:
            near = max(near, err)
    print(f"polygon closed form vs 400x400 Gauss grid, rotation centre outside (smooth integrand): "
          f"max |error| {out:.1e}; inside (the grid's own kink error): {near:.1e}")


def slides() -> None:
    cases = ind.accuracy_slides()
    print("\nslides vs the independent simulator (time-domain RK45, its own Gauss grids):")
    for obj, surf, (pts, wts), v0, w0 in cases:
        s = slider_from_blocks(obj, surf)
        ours = slide(s, v0, w0)
        pose, t = ind.simulate(pts, wts, s.body.mass, s.body.inertia, s.mu, v0, w0)
        d = np.hypot(*ours.displacement[:2])
        print(f"  {obj['shape']:<9} {obj.get('support', {}).get('kind', 'uniform'):<7} "
              f"position {np.hypot(*(ours.final_pose[:2] - pose[:2])) / d:.1e}, "
              f"rotation {abs(ours.final_pose[2] - pose[2]) / abs(pose[2]):.1e}, "
              f"stop time {abs(ours.stop_time - t) / t:.1e} (relative)")


def lateral() -> None:
    print("\npaper's ignore-normal inverse for a square (0.06 m, mu 0.3): lateral miss")
    s = slider_from_blocks({"shape": "square", "side": 0.06, "mass": 0.2}, {"mu": 0.3})
    solver = InverseSolver(s)
    for d, a, heading in [(0.01, math.radians(3), 0.0), (0.01, math.radians(10), 0.3), (0.03, 0.5, 0.3)]:
        r = solver.solve(d, a, 0.0, (0.0, 0.0, heading), method="ignore-normal")
        print(f"  d = {d * 1e3:.0f} mm, rotation {math.degrees(a):5.1f} deg, heading {heading:.1f} rad: "
              f"{abs(r.lateral_error) * 1e6:.3f} um ({abs(r.lateral_error) / d:.1e} of d)")


if __name__ == "__main__":
    limit_surface()
    slides()
    lateral()
