"""The README's numbers are tested values: each is read from README.md and recomputed here (the
accuracy rows to the digits printed; the schema table against the ranges the validation uses).
Timings are not asserted: they are printed by the benchmarks, which say how to rerun them."""

import math
import re
from pathlib import Path

import numpy as np
import pytest

import independent as ind
from documentation import ALL, page
from taptraj import config
from taptraj.cli import common
from taptraj.config import load_tap_problem, slider_from_blocks
from taptraj.model.friction import PointSupportFriction, PolygonFriction
from taptraj.inverse.sliding import InverseSolver, Method
from taptraj.model.shapes import MIN_FILL
from taptraj.model.sliding import slide
from taptraj.inverse.cone import reachable_cone

ROOT = Path(__file__).resolve().parents[1]
README = ALL  # every page: a number may stand on any of them


def row(label: str) -> str:
    """The result cell of the README table row whose first cell starts with ``label``."""
    m = re.search(r"^\| " + re.escape(label) + r"[^|]*\| ([^|]+) \|", README, flags=re.M)
    assert m, f"README has no row {label!r}"
    return m.group(1).strip()


def numbers(text: str) -> list[float]:
    return [float(x) for x in re.findall(r"[-+]?\d+\.?\d*(?:e[-+]?\d+)?", text)]


def test_reference_slide():
    x, theta, t = numbers(row("issue's reference slide"))
    r = slide(slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3}), [0.5, 0.0], 10.0)
    assert f"{r.final_pose[0]:.7f}" == f"{x:.7f}" and f"{r.final_pose[2]:.6f}" == f"{theta:.6f}"
    assert f"{r.stop_time:.6f}" == f"{t:.6f}"


def test_shipped_disk_cone():
    m = re.search(r"half-width is ([\d.]+) rad/m \(([\d.]+) deg per mm\).*?= ([\d.]+)`", README, flags=re.S)
    half, per_mm, ratio = (float(g) for g in m.groups())
    slider, device = load_tap_problem(ROOT / "problems" / "disk_tap.yaml")
    cone = reachable_cone(slider, device)
    assert round(cone.half_width, 2) == half and round(math.degrees(cone.half_width) / 1000, 2) == per_mm
    assert round(cone.ratio_limit * 0.05, 4) == ratio == round(2 * 0.3 / math.sqrt(1 + 0.3**2), 4)


def test_polygon_closed_form_against_a_gauss_grid():
    (stated,) = numbers(row("polygon closed form vs 400x400 Gauss grid"))[-1:]
    law = PolygonFriction(np.array([[-0.05, -0.015], [0.05, -0.015], [0.05, 0.015], [-0.05, 0.015]]))
    grid = PointSupportFriction(*ind.rectangle_grid(0.1, 0.03, 400))
    tw = np.random.default_rng(0).normal(size=(300, 3)) * [1, 1, 30]  # the benchmark's twists (bench_accuracy.py)
    tw = tw[np.hypot(tw[:, 0], tw[:, 1]) / np.abs(tw[:, 2]) > 0.06]  # rotation centre outside: smooth integrand
    worst = 0.0
    for chunk in np.array_split(tw, 8):
        ours = np.array(law.wrench(chunk[:, 0], chunk[:, 1], chunk[:, 2]))
        ref = np.array(grid.wrench(chunk[:, 0], chunk[:, 1], chunk[:, 2]))
        worst = max(worst, float(np.max(np.abs(ours - ref))))
    assert worst < stated  # rounding level: the last digits depend on the evaluation order


def test_final_pose_tolerance():
    (stated,) = numbers(row("final pose, rtol 1e-10 vs 1e-13"))[-1:]
    disk = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    ring = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2,
                               "support": {"kind": "ring", "inner_radius": 0.03}}, {"mu": 0.3})
    square = slider_from_blocks({"shape": "square", "side": 0.06, "mass": 0.2}, {"mu": 0.3})
    worst = 0.0
    for slider, v0, w0 in [(disk, (0.5, 0.0), 10.0), (disk, (0.1, 0.3), -40.0), (ring, (0.3, 0.2), -7.0),
                           (square, (0.3, 0.2), -7.0), (square, (0.3, 0.1), -8.0)]:
        a, b = slide(slider, v0, w0, rtol=1e-10), slide(slider, v0, w0, rtol=1e-13)
        scale = np.array([np.hypot(*b.displacement[:2])] * 2 + [abs(b.displacement[2])])
        worst = max(worst, float(np.max(np.abs(a.final_pose - b.final_pose) / scale)))
    assert f"{worst:.1e}" == f"{stated:.1e}"


def test_ignore_normal_lateral_miss():
    text = row("paper's ignore-normal inverse, 60 mm square, lateral miss")
    small, d1, a1, big, d2, a2 = numbers(text)
    solver = InverseSolver(slider_from_blocks({"shape": "square", "side": 0.06, "mass": 0.2}, {"mu": 0.3}))
    r1 = solver.solve(d1 / 1e3, math.radians(a1), 0.0, (0.0, 0.0, 0.0), method=Method.IGNORE_NORMAL)
    r2 = solver.solve(d2 / 1e3, 0.5, 0.0, (0.0, 0.0, 0.3), method=Method.IGNORE_NORMAL)  # 0.5 rad = 28.6 deg
    assert round(math.degrees(0.5)) == a2
    assert round(abs(r1.lateral_error) * 1e6, 1) == small and round(abs(r2.lateral_error) * 1e6) == big


def test_schema_table_states_the_ranges_the_validation_uses():
    def cell(key: str) -> str:
        m = re.search(r"^\| `" + re.escape(key) + r"`[^|]*\| [^|]*\| ([^|]+) \|", README, flags=re.M)
        assert m, f"README's schema table has no row for {key}"
        return m.group(1)

    g = "{:g}".format
    want = {
        "object.radius": f"{g(config.RANGE_SIZE[0])} to {g(config.RANGE_SIZE[1])}; a rectangle's sides at most "
                         f"{g(1 / (2 * MIN_FILL))}:1",
        "object.vertices": f"3 to {config.MAX_POINTS} points, coordinates -{g(config.RANGE_SIZE[1])} to "
                           f"{g(config.RANGE_SIZE[1])}; convex, not self-intersecting, area at least {g(MIN_FILL)}",
        "object.mass": f"{g(config.RANGE_MASS[0])} to {g(config.RANGE_MASS[1])}",
        "object.height": f"{g(config.RANGE_HEIGHT[0])} to {g(config.RANGE_HEIGHT[1])}",
        "object.inertia": f"{g(config.RANGE_INERTIA_RATIO[0])} to {g(config.RANGE_INERTIA_RATIO[1])} times",
        "object.support.inner_radius": f"{g(config.RANGE_SIZE[0])} to {g(config.RING_MAX_FRACTION)} of the radius",
        "object.support.points": f"2 to {config.MAX_POINTS} points",
        "surface.mu": f"{g(config.RANGE_MU[0])} to {g(config.RANGE_MU[1])}",
        "surface.torque_scale": f"{g(config.RANGE_TORQUE_SCALE[0])} to {g(config.RANGE_TORQUE_SCALE[1])}",
        "surface.g": f"{g(config.RANGE_G[0])} to {g(config.RANGE_G[1])}",
        "striker.mass": f"{g(config.RANGE_MASS[0])} to {g(config.RANGE_MASS[1])}, or .inf",
        "striker.mu": f"{g(config.RANGE_STRIKER_MU[0])} to {g(config.RANGE_STRIKER_MU[1])}",
        "striker.speed.min": f"{g(config.RANGE_SPEED[0])} to {g(config.RANGE_SPEED[1])}",
        "striker.standoff": f"{g(config.RANGE_SIZE[0])} to {g(config.RANGE_SIZE[1])}",
        "striker.resolution.position": f"{g(config.RANGE_RESOLUTION[0])} to {g(config.RANGE_RESOLUTION[1])}",
        "striker.resolution.heading": f"{g(config.RANGE_HEADING_RESOLUTION[0])} to pi",
    }
    for key, text in want.items():
        assert cell(key).startswith(text), (key, cell(key), text)
    for key in config.DOCUMENT_KEYS:
        assert f"`{key}`" in page("problem-files.md"), key
    cli = (f"within {g(common.MAX_LENGTH)} m", f"within {g(common.MAX_ANGLE)}\nrad", f"within {g(common.MAX_SPEED)} m/s",
           f"within {g(common.MAX_SPIN)} rad/s", f"up to {g(common.MAX_RATE)} Hz")
    text = " ".join(README.split())
    for phrase in cli:
        assert " ".join(phrase.split()) in text, phrase
    assert f"{config.MAX_FILE_BYTES // 2**20} MiB" in text and f"deeper than {config.MAX_DEPTH} levels" in text
    assert f"(and {g(common.MAX_SAMPLES)} samples)" in text
    from taptraj.cli import diagnose, experiment
    from taptraj.diagnosis.experiment import MIN_TRIALS
    from taptraj.problem import MAX_TAPS

    assert f"`max_taps` 1 to {MAX_TAPS}" in text
    for phrase in (f"`experiment --trials` (and `--calibration-taps`) up to {experiment.MAX_TRIALS}",
                   f"`--budget` 1 to {experiment.MAX_BUDGET}", f"`synth --trials` {MIN_TRIALS} (the fewest `diagnose` works with) to {diagnose.MAX_SYNTH_TRIALS}",
                   f"`diagnose --folds` 2 to {diagnose.MAX_FOLDS}", f"`synth --rate` up to {g(common.MAX_RATE)} Hz"):
        assert phrase in text, phrase


@pytest.mark.parametrize("key", ["object.mass", "surface.mu", "striker.restitution"])
def test_schema_table_rows_are_enforced(key):
    """A value just outside the stated range is refused (the table is not just prose)."""
    block, name = key.split(".")
    lo = {"object.mass": config.RANGE_MASS[0], "surface.mu": config.RANGE_MU[0], "striker.restitution": 0.0}[key]
    blocks = {"object": {"shape": "disk", "radius": 0.05, "mass": 0.2}, "surface": {"mu": 0.3},
              "striker": {"mass": 0.1, "mu": 0.3, "restitution": 0.5}}
    blocks[block][name] = lo - 1e-7 if lo else -1e-7
    with pytest.raises(config.ConfigError, match=re.escape(key)):
        slider_from_blocks(blocks["object"], blocks["surface"])
        config.device_from_block(blocks["striker"])


def test_disk_and_annulus_closed_forms_against_adaptive_quadrature():
    from test_friction import disk_wrench_by_quadrature
    from taptraj.model.friction import DiskFriction

    (stated,) = numbers(row("disk and annulus closed forms vs adaptive quadrature"))[-1:]
    R, worst = 0.05, 0.0
    for ratio in np.concatenate([np.geomspace(1e-3, 0.99, 12), [1.0], np.geomspace(1.01, 100, 12)]):
        for inner in (0.0, 0.03):  # the benchmark's 50 cases (bench/bench_accuracy.py)
            f, _, t = DiskFriction(R, inner).wrench(1.0, 0.0, ratio / R)
            qf, qt = disk_wrench_by_quadrature(R, 1.0, ratio / R, inner)
            worst = max(worst, abs(f - qf), abs(t - qt) / R)
    assert f"{worst:.1e}" == f"{stated:.1e}"


def test_slides_against_the_independent_simulator():
    lo, hi = numbers(row("slides vs an independent time-domain simulator"))[:2]
    cases = ind.accuracy_slides()  # bench/bench_accuracy.py's four slides
    errors = []
    for obj, surf, (pts, wts), v0, w0 in cases:
        s = slider_from_blocks(obj, surf)
        ours = slide(s, v0, w0)
        pose, t = ind.simulate(pts, wts, s.body.mass, s.body.inertia, s.mu, v0, w0)
        errors += [np.hypot(*(ours.final_pose[:2] - pose[:2])) / np.hypot(*ours.displacement[:2]),
                   abs(ours.final_pose[2] - pose[2]) / abs(pose[2]), abs(ours.stop_time - t) / t]
    assert f"{min(errors):.0e}" == f"{lo:.0e}" and f"{max(errors):.0e}" == f"{hi:.0e}"
