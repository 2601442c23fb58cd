"""taptraj synth's truths outside the model checked against physics: the camera's latency and scale,
a striker heavier than its file says (momentum), a friction patch (energy along a straight slide)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from taptraj.cli import main
from taptraj.diagnosis.synth import SynthSettings, synthesize

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = yaml.safe_load((ROOT / "problems" / "disk_tap.yaml").read_text())
#: noiseless, no mu scatter, strikes along the normal: a disk struck through its centre translates
CLEAN = SynthSettings(trials=5, noise_position=0.0, noise_theta=0.0, mu_scatter=0.0, max_incidence=0.0,
                      speed=(0.15, 0.35))


def _trials(folder):
    doc = yaml.safe_load((folder / "experiment.yaml").read_text())
    return [(tr["tap"], np.loadtxt(folder / tr["file"], delimiter=",", skiprows=1)) for tr in doc["trials"]]


def _central_v0(tap, ratio=1.0):
    """COM speed (m/s) after a central frictionless-equivalent strike: (1 + e) m / (m + M) u."""
    m, M, e = BLOCKS["striker"]["mass"] * ratio, BLOCKS["object"]["mass"], BLOCKS["striker"]["restitution"]
    return (1 + e) * m / (m + M) * math.hypot(*tap["striker_velocity"])


def test_latency_shifts_the_stamps_and_scale_stretches_the_positions(tmp_path):
    one = SynthSettings(**{**CLEAN.to_dict(), "trials": 1})  # one trial per seed: the draws stay aligned
    for seed in range(4):
        base, late, big = tmp_path / f"base{seed}", tmp_path / f"late{seed}", tmp_path / f"big{seed}"
        synthesize(base, BLOCKS, [], one, seed=seed)
        synthesize(late, BLOCKS, [("camera_latency", {"latency": 0.006})], one, seed=seed)  # 3 samples at 500 Hz
        synthesize(big, BLOCKS, [("camera_scale", {"scale": 0.03})], one, seed=seed)
        [(tap, a)], [(tap_l, b)], [(_, c)] = _trials(base), _trials(late), _trials(big)
        assert tap == tap_l  # the tap (robot clock) is the same; only the camera's stamps are late
        np.testing.assert_allclose(b[3:len(a) + 3, 1:], a[:, 1:], atol=2e-7)
        np.testing.assert_allclose(b[:3, 1:], a[:3, 1:], atol=2e-7)  # at rest before the late stamps begin
        np.testing.assert_allclose(c[:, 1:3], 1.03 * a[:, 1:3], atol=2e-7)
        np.testing.assert_allclose(c[:, 3], a[:, 3], atol=2e-7)
    truth = json.loads((late / "truth.json").read_text())["effects"]
    assert truth == [{"name": "camera_latency", "params": {"latency": 0.006}, "stage": "camera",
                      "in_catalogue": False}]


def test_a_heavier_striker_than_the_file_says_conserves_momentum(tmp_path):
    synthesize(tmp_path / "m", BLOCKS, [("striker_mass", {"ratio": 2.0})], CLEAN, seed=4)
    mu, g = BLOCKS["surface"]["mu"], 9.81
    for tap, rows in _trials(tmp_path / "m"):
        dist = math.hypot(*(rows[-1, 1:3] - rows[0, 1:3]))
        assert dist == pytest.approx(_central_v0(tap, 2.0) ** 2 / (2 * mu * g), rel=1e-5)
        assert dist > 1.2 * _central_v0(tap, 1.0) ** 2 / (2 * mu * g)  # the file's mass would be far short
        assert abs(rows[-1, 3] - rows[0, 3]) < 1e-6  # no spin from a central strike


def test_a_friction_patch_takes_the_energy_at_its_own_mu(tmp_path):
    ratio, edge = 2.0, 0.0
    synthesize(tmp_path / "p", BLOCKS, [("friction_patch", {"mu_ratio": ratio, "edge_x": edge})],
               SynthSettings(**{**CLEAN.to_dict(), "trials": 12, "speed": (0.3, 0.4)}), seed=5)
    mu, g = BLOCKS["surface"]["mu"], 9.81
    crossed = 0
    for tap, rows in _trials(tmp_path / "p"):
        p0, p1 = rows[0, 1:3], rows[-1, 1:3]
        d = (p1 - p0) / np.linalg.norm(p1 - p0)
        energy = _central_v0(tap) ** 2 / 2  # per unit mass, spent as mu_i g over each part of the straight path
        inside = p0[0] > edge
        k0 = mu * g * (ratio if inside else 1.0)
        to_edge = (edge - p0[0]) / d[0] if d[0] != 0 and (edge - p0[0]) / d[0] > 0 else math.inf
        if energy <= k0 * to_edge:
            length = energy / k0
        else:
            crossed += 1
            length = to_edge + (energy - k0 * to_edge) / (mu * g * (1.0 if inside else ratio))
        assert np.linalg.norm(p1 - p0) == pytest.approx(length, rel=1e-5, abs=1e-7)
    assert crossed >= 2  # the case tests the crossing, not only the two mus


def test_synth_cli_writes_two_effects_and_names_bad_parameters(tmp_path, capsys):
    out = tmp_path / "two"
    argv = ["synth", str(out), "--problem", str(ROOT / "problems" / "disk_tap.yaml"), "--trials", "6",
            "--effect", "torque_scale", "--effect", "camera_scale", "--param", "scale=2", "--speed", "0.1", "0.2"]
    assert main(argv) == 2  # 'scale' is a parameter of both: ambiguous
    assert "ambiguous" in capsys.readouterr().err and not out.exists()
    argv[-4] = "torque_scale.scale=2"
    assert main(argv) == 0
    truth = json.loads((out / "truth.json").read_text())
    assert [(e["name"], e["params"], e["stage"]) for e in truth["effects"]] == [
        ("torque_scale", {"scale": 2.0}, "sliding"), ("camera_scale", {"scale": 0.03}, "camera")]
    assert truth["settings"]["speed"] == [0.1, 0.2]
    capsys.readouterr()
    assert main(["synth", str(tmp_path / "x"), "--problem", str(ROOT / "problems" / "disk_tap.yaml"),
                 "--effect", "friction_patch", "--param", "mu_ratio=9"]) == 2
    err = capsys.readouterr().err
    assert "friction_patch.mu_ratio: 9 outside" in err and "\n" not in err.strip() and not (tmp_path / "x").exists()


def test_mujoco_strikes_a_box_as_well_as_a_cylinder(tmp_path):
    """A square block in MuJoCo (a box: its table contacts at the corners, not a uniform pressure)
    slides the way the striker pushes it, about as far as the nominal model says."""
    pytest.importorskip("mujoco")
    from taptraj.config import slider_from_blocks
    from taptraj.diagnosis.mujoco_engine import synthesize_mujoco
    from taptraj.geometry import rotation
    from taptraj.model.impact import Striker, planar_impact
    from taptraj.model.sliding import slide

    blocks = {**BLOCKS, "object": {"shape": "square", "side": 0.06, "mass": 0.2, "height": 0.02}}
    synthesize_mujoco(tmp_path / "box", blocks, SynthSettings(**{**CLEAN.to_dict(), "trials": 2}), seed=3)
    s = slider_from_blocks(blocks["object"], blocks["surface"])
    st = BLOCKS["striker"]
    for tap, rows in _trials(tmp_path / "box"):
        rest = rows[0, 1:]
        R = rotation(rest[2])
        imp = planar_impact(s.body.mass, s.body.inertia, R @ tap["point"], R @ tap["normal"],
                            np.asarray(tap["striker_velocity"]), Striker(st["mass"], st["mu"], st["restitution"]))
        ref = slide(s, imp.object_velocity, imp.object_omega, rest).final_pose
        moved, want = rows[-1, 1:3] - rest[:2], ref[:2] - rest[:2]
        assert moved @ want > 0.9 * np.linalg.norm(moved) * np.linalg.norm(want)  # the same way, within 25 deg
        assert 0.5 < np.linalg.norm(moved) / np.linalg.norm(want) < 2.0


def test_untapped_trials_are_sampled_at_the_stated_rate(tmp_path):
    """An untapped trial's rows are 1 / rate_hz apart, from 0 s, as experiment.yaml says."""
    from taptraj.diagnosis.experiment import load_experiment

    synthesize(tmp_path / "u", BLOCKS, [], SynthSettings(**{**CLEAN.to_dict(), "trials": 6, "taps": False,
                                                            "rate_hz": 250.0}), seed=2)
    assert yaml.safe_load((tmp_path / "u" / "experiment.yaml").read_text())["rate_hz"] == 250.0
    for trial in load_experiment(tmp_path / "u").trials:
        assert trial.t[0] == 0.0 and np.diff(trial.t) == pytest.approx(1 / 250.0, rel=1e-9)
