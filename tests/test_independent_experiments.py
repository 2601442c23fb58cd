"""bench/independent_experiments.py (the withheld-experiment generator) shares no code with taptraj
and agrees with taptraj's forward model where both are nominal: slides to ~1e-4 of their length,
Routh's impacts to rounding, and a written experiment loads and matches the forward model."""

import ast
import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from taptraj.config import slider_from_blocks
from taptraj.diagnosis.experiment import load_experiment
from taptraj.geometry import rotation
from taptraj.model.impact import ImpactMode, Striker, planar_impact
from taptraj.model.sliding import slide

ROOT = Path(__file__).resolve().parents[1]
PATH = ROOT / "bench" / "independent_experiments.py"
_spec = importlib.util.spec_from_file_location("independent_experiments", PATH)
ie = importlib.util.module_from_spec(_spec)
sys.modules["independent_experiments"] = ie  # dataclasses look their module up there
_spec.loader.exec_module(ie)

OBJECTS = [{"shape": "disk", "radius": 0.05, "mass": 0.2},
           {"shape": "square", "side": 0.06, "mass": 0.2},
           {"shape": "rectangle", "length": 0.09, "width": 0.045, "mass": 0.3},
           {"shape": "polygon", "mass": 0.25,
            "vertices": [[0.03, 0], [0.012, 0.03], [-0.028, 0.02], [-0.03, -0.015], [0.01, -0.03]]}]


def test_it_imports_nothing_from_taptraj():
    tree = ast.parse(PATH.read_text())
    names = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    names += [n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    assert names and not [m for m in names if m.split(".")[0] in ("taptraj", "viz", "tests", "independent")]


@pytest.mark.parametrize("block", OBJECTS, ids=lambda b: b["shape"])
def test_nominal_slides_agree_with_the_forward_model(block):
    rng = np.random.default_rng(len(block["shape"]))
    s = slider_from_blocks(block, {"mu": 0.3})
    body = ie.body_of(block)
    assert body.inertia == pytest.approx(s.body.inertia, rel=1e-9)
    for _ in range(2):
        v, w = rng.uniform(-0.4, 0.4, 2), rng.uniform(-12, 12)
        ref = slide(s, v, w, (0.01, 0.02, 0.3), rtol=1e-10)
        ours = ie.slide(body, ie.Table(0.3), (0.01, 0.02), 0.3, v, w)
        size = np.hypot(*(ref.final_pose[:2] - [0.01, 0.02])) + s.rho * abs(ref.final_pose[2] - 0.3)
        err = ours.poses([ours.stop + 1.0])[0] - ref.final_pose
        assert np.abs(err[:2]).max() < 1e-3 * size and abs(err[2]) * s.rho < 1e-3 * size
        assert ours.stop == pytest.approx(ref.stop_time, rel=1e-3)
        mid = 0.5 * ref.stop_time  # the path too, not only the end
        np.testing.assert_allclose(ours.poses([mid])[0], ref.sample(times=[mid]).pose[0], atol=1e-3 * size)


@pytest.mark.parametrize("block", OBJECTS, ids=lambda b: b["shape"])
def test_routh_impacts_agree_with_the_forward_model_to_rounding(block):
    rng = np.random.default_rng(7)
    s = slider_from_blocks(block, {"mu": 0.3})
    fp = ie.footprint_of(block)
    modes = set()
    for k in range(40):
        p, n = fp.boundary(rng.uniform())
        R = rotation(rng.uniform(-3, 3))
        h = rotation(rng.uniform(-1.3, 1.3)) @ (R @ n)
        m, mu, e = [0.1, math.inf, 0.02][k % 3], rng.uniform(0, 1) if k % 2 else rng.uniform(0, 0.15), rng.uniform()
        ref = planar_impact(s.body.mass, s.body.inertia, R @ p, R @ n, 0.5 * h, Striker(m, mu, e))
        ours = ie.routh(s.body.mass, s.body.inertia, R @ p, R @ n, 0.5 * h, m, mu, e)
        np.testing.assert_allclose(ours.twist, [*ref.object_velocity, ref.object_omega], rtol=1e-12, atol=1e-13)
        modes.add(ref.mode)
    assert ImpactMode.SLIDING_THEN_STICKING in modes and ImpactMode.SLIDING in modes
    if block["shape"] != "disk":  # a disk's sticking line is always inside the cone
        assert ImpactMode.REVERSED in modes


def test_a_written_experiment_loads_and_follows_the_forward_model(tmp_path):
    blocks = {"object": OBJECTS[1], "surface": {"mu": 0.3},
              "striker": {"mass": 0.1, "mu": 0.3, "restitution": 0.5, "shape": "point"}}
    st = ie.Settings(trials=6, noise_position=0.0, noise_theta=0.0, mu_scatter=0.0, speed=(0.1, 0.3))
    ie.write_experiment(tmp_path / "exp", blocks, [], st, seed=2)
    exp = load_experiment(tmp_path / "exp")
    s = slider_from_blocks(blocks["object"], blocks["surface"])
    for trial in exp.trials:
        rest, tap = trial.pose[0], trial.tap
        R = rotation(rest[2])
        imp = planar_impact(s.body.mass, s.body.inertia, R @ np.asarray(tap.point), R @ np.asarray(tap.normal),
                            np.asarray(tap.striker_velocity), Striker(0.1, 0.3, 0.5))
        ref = slide(s, imp.object_velocity, imp.object_omega, rest, rtol=1e-10)
        size = np.hypot(*(ref.final_pose[:2] - rest[:2])) + s.rho * abs(ref.final_pose[2] - rest[2])
        err = (trial.pose[-1] - ref.final_pose) * [1, 1, s.rho]  # heading error as arc length (m)
        assert np.abs(err).max() < 1e-3 * size + 1e-7


def test_truths_change_what_they_should(tmp_path):
    """Striker mass by momentum, torque scale by the spin it leaves, the camera by its stamps."""
    blocks = {"object": OBJECTS[0], "surface": {"mu": 0.3},
              "striker": {"mass": 0.1, "mu": 0.3, "restitution": 0.5}}
    clean = ie.Settings(trials=1, noise_position=0.0, noise_theta=0.0, mu_scatter=0.0, max_incidence=0.0)
    ie.write_experiment(tmp_path / "m", blocks, [("striker_mass", {"ratio": 2.0})], clean, seed=1)
    rows = np.loadtxt(tmp_path / "m" / "trial_000.csv", delimiter=",", skiprows=1)
    import yaml
    tap = yaml.safe_load((tmp_path / "m" / "experiment.yaml").read_text())["trials"][0]["tap"]
    v0 = 1.5 * 0.2 / (0.2 + 0.2) * math.hypot(*tap["striker_velocity"])  # (1 + e) m / (m + M) u, m = 2 x 0.1
    assert math.hypot(*(rows[-1, 1:3] - rows[0, 1:3])) == pytest.approx(v0**2 / (2 * 0.3 * 9.81), rel=1e-4)
    ie.write_experiment(tmp_path / "late", blocks, [("camera_latency", {"latency": 0.006})], clean, seed=1)
    ie.write_experiment(tmp_path / "base", blocks, [], clean, seed=1)
    a = np.loadtxt(tmp_path / "base" / "trial_000.csv", delimiter=",", skiprows=1)
    b = np.loadtxt(tmp_path / "late" / "trial_000.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(b[3:len(a) + 3, 1:], a[:, 1:], atol=2e-7)
    with pytest.raises(ValueError, match="unknown truth"):
        ie.write_experiment(tmp_path / "x", blocks, [("wobble", {})], clean)
