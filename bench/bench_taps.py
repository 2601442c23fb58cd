"""Single-tap planning on random unseen cases: how close do re-simulated taps land?

Run:  python bench/bench_taps.py [--cases N] [--seed S]

Each case draws an object (disks with uniform or ring support, other inertia and torque scale;
squares, rectangles, a triangle), a surface, a striker (point or flat face, finite or infinite
mass), a start pose and a move inside 90 % of the reachable cone, plans one tap and fires the
command through the forward model (contact, impact, slide). Prints the worst miss and the
planning time; the issue asks for 1e-4 m and 1e-4 rad.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from taptraj.config import slider_from_blocks
from taptraj.model.device import TappingDevice
from taptraj.model.impact import Striker
from taptraj.inverse.cone import reachable_cone
from taptraj.planners.single_tap import TapPlanner


def random_object(rng, i: int) -> tuple[dict, dict]:
    kind = ["disk", "ring", "disk-inertia", "square", "rectangle", "triangle"][i % 6]
    mass = float(rng.uniform(0.05, 1.0))
    if kind.startswith("disk") or kind == "ring":
        r = float(rng.uniform(0.02, 0.08))
        obj = {"shape": "disk", "radius": r, "mass": mass}
        if kind == "ring":
            obj["support"] = {"kind": "ring", "inner_radius": float(rng.uniform(0.3, 0.9)) * r}
        if kind == "disk-inertia":
            obj["inertia"] = float(rng.uniform(0.3, 0.8)) * mass * r * r
    elif kind == "square":
        obj = {"shape": "square", "side": float(rng.uniform(0.03, 0.1)), "mass": mass}
    elif kind == "rectangle":
        obj = {"shape": "rectangle", "length": float(rng.uniform(0.04, 0.1)),
               "width": float(rng.uniform(0.02, 0.05)), "mass": mass}
    else:
        a = float(rng.uniform(0.03, 0.07))
        obj = {"shape": "polygon", "vertices": [[0, 0], [a, 0], [0.4 * a, 0.8 * a]], "mass": mass}
    surface = {"mu": float(rng.uniform(0.15, 0.5)), "torque_scale": float(rng.choice([1.0, 1.0, 2.17]))}
    return obj, surface


def random_device(rng) -> TappingDevice:
    flat = rng.random() < 0.4
    striker = Striker(mass=math.inf if rng.random() < 0.3 else float(rng.uniform(0.02, 0.5)),
                      mu=float(rng.uniform(0.1, 0.6)), restitution=float(rng.uniform(0.0, 0.9)),
                      shape="flat" if flat else "point", face_width=float(rng.uniform(0.005, 0.03)) if flat else 0.0)
    return TappingDevice(striker, standoff=float(rng.uniform(0.005, 0.05)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=24)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    worst, times, refused = np.zeros(2), [], 0
    for i in range(args.cases):
        obj, surface = random_object(rng, i)
        slider = slider_from_blocks(obj, surface)
        device = random_device(rng)
        pose0 = np.array([*rng.uniform(-0.2, 0.2, 2), rng.uniform(-math.pi, math.pi)])
        for _ in range(50):  # a line some tap can push along with a range of ratios (not only a corner's one)
            direction = float(rng.uniform(-math.pi, math.pi))
            cone = reachable_cone(slider, device, direction, pose0)
            wedges = [w for w in cone.wedges if w.slope_max - w.slope_min > 1e-9]
            if wedges:
                break
            refused += 1
        w = wedges[int(rng.integers(len(wedges)))]
        d = float(rng.uniform(0.003, 0.03))
        slope = w.slope_min + float(rng.uniform(0.05, 0.95)) * (w.slope_max - w.slope_min)
        x = w.sign * d  # distance along the cone's axis, signed by the side pushed to
        move = np.array([x * math.cos(direction), x * math.sin(direction), slope * x])
        t = time.perf_counter()
        plan = TapPlanner(slider, device).plan(move, pose0)
        times.append(time.perf_counter() - t)
        e = plan.error
        miss = np.array([np.hypot(e[0], e[1]), abs(e[2])])
        worst = np.maximum(worst, miss)
        print(f"[{i + 1:>3}/{args.cases}] {obj['shape']:<9} {device.striker.shape:<5} "
              f"miss {miss[0]:.1e} m {miss[1]:.1e} rad  ({times[-1]:.2f} s)", flush=True)
    print(f"\n{len(times)} taps planned and re-simulated ({refused} drawn lines that no tap pushes along with a range of ratios were redrawn)")
    print(f"worst miss: {worst[0]:.2e} m, {worst[1]:.2e} rad (target 1e-4 m, 1e-4 rad); "
          f"planning time median {np.median(times):.2f} s, max {np.max(times):.2f} s")


if __name__ == "__main__":
    main()
