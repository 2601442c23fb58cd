"""The verifier's time-domain slide: analytic cases, and agreement with the log-speed slide()."""

import doctest
import math

import numpy as np
import pytest

import taptraj.errors
import taptraj.model.timed_slide
from taptraj.model.sliding import slide
from taptraj.model.timed_slide import slide_in_time

from cases import G, disk, disk_spin_angle, ring, square, translation_distance, translation_time


@pytest.mark.parametrize("slider", [disk(), square()], ids=["disk", "square"])
def test_pure_translation_stops_after_v0_squared_over_2_mu_g(slider):
    c, s = math.cos(-1.1), math.sin(-1.1)
    r = slide_in_time(slider, (0.6 * c, 0.6 * s), 0.0, pose0=(0.02, 0.01, 0.4))
    d = translation_distance(0.6, 0.3)
    assert r.displacement == pytest.approx([d * c, d * s, 0.0], rel=1e-9, abs=1e-12)
    assert r.stop_time == pytest.approx(translation_time(0.6, 0.3), rel=1e-9)


def test_pure_rotation_of_a_disk():
    r = slide_in_time(disk(), (0.0, 0.0), -12.0)
    assert r.displacement[:2] == pytest.approx([0.0, 0.0], abs=1e-15)
    assert r.displacement[2] == pytest.approx(-disk_spin_angle(12.0, 0.05, 0.3), rel=1e-9)
    assert r.stop_time == pytest.approx(12.0 * 3 * 0.05 / (4 * 0.3 * G), rel=1e-9)


@pytest.mark.parametrize("slider", [disk(), ring(), square(com=(0.006, -0.004))],
                         ids=["disk", "ring", "square-offset-com"])
def test_agrees_with_the_log_speed_slide(slider):
    """Two integrations in different independent variables (t here, u = ln(s0/s) in slide())."""
    rng = np.random.default_rng(7)
    for _ in range(4):
        v0 = rng.uniform(-0.6, 0.6, 2)
        w0 = float(rng.uniform(-25, 25))
        pose0 = rng.uniform(-0.1, 0.1, 3)
        a, b = slide(slider, v0, w0, pose0), slide_in_time(slider, v0, w0, pose0)
        s0 = math.hypot(*v0, slider.rho * w0)
        scale = s0**2 / (slider.mu * G)  # the slide's length scale (m)
        assert np.abs(b.final_pose[:2] - a.final_pose[:2]).max() < 1e-6 * scale
        assert abs(b.final_pose[2] - a.final_pose[2]) < 1e-6 * scale / slider.rho
        assert b.stop_time == pytest.approx(a.stop_time, rel=1e-8)
        # the sampled paths agree too, through the handover to the tail and at rest
        times = np.concatenate([np.linspace(0, a.stop_time, 7), [b.handover_time, 2 * a.stop_time]])
        pa, pb = a.sample(times=times), b.sample(times=times)
        assert np.abs(pa.pose[:, :2] - pb.pose[:, :2]).max() < 1e-6 * scale
        assert np.abs(pa.pose[:, 2] - pb.pose[:, 2]).max() < 1e-6 * scale / slider.rho
        assert np.abs(pa.twist[:, :2] - pb.twist[:, :2]).max() < 1e-6 * s0
        assert np.abs(pa.twist[:, 2] - pb.twist[:, 2]).max() < 1e-6 * s0 / slider.rho


def test_the_compiled_steps_meet_the_analytic_cases_and_the_python_steps():
    """The compiled DOP853 block (the verifier's fast path): the analytic translation and spin,
    and the same rest as the step-by-step integration for spinning, sliding disks, rings and squares."""
    c, s = math.cos(0.7), math.sin(0.7)
    r = slide_in_time(disk(), (0.6 * c, 0.6 * s), 0.0, pose0=(0.02, 0.01, 0.4), compiled=True)
    d = translation_distance(0.6, 0.3)
    assert r.displacement == pytest.approx([d * c, d * s, 0.0], rel=1e-9, abs=1e-12)
    assert r.stop_time == pytest.approx(translation_time(0.6, 0.3), rel=1e-9)
    spin = slide_in_time(disk(), (0.0, 0.0), -12.0, compiled=True)
    assert spin.displacement[2] == pytest.approx(-disk_spin_angle(12.0, 0.05, 0.3), rel=1e-9)
    rng = np.random.default_rng(3)
    for slider in (disk(), ring(), square()):
        for _ in range(3):
            v0, w0, pose0 = rng.uniform(-0.6, 0.6, 2), float(rng.uniform(-25, 25)), rng.uniform(-0.1, 0.1, 3)
            a = slide_in_time(slider, v0, w0, pose0)
            b = slide_in_time(slider, v0, w0, pose0, compiled=True)
            scale = (v0 @ v0 + (slider.rho * w0) ** 2) / (slider.mu * G)
            assert np.abs(b.final_pose - a.final_pose).max() < 1e-9 * scale
            assert b.stop_time == pytest.approx(a.stop_time, rel=1e-9)
            assert 0 < b.evaluations < 2 * a.evaluations


def test_the_compiled_steps_keep_the_evaluation_budget():
    with pytest.raises(taptraj.errors.SolveError, match="within 30 evaluations"):
        slide_in_time(disk(), (0.5, 0.0), 3.0, max_evaluations=30, compiled=True)


def test_the_tail_is_continuous_and_energy_only_falls():
    r = slide_in_time(disk(), (0.4, 0.1), 9.0)
    t = np.linspace(0, r.stop_time, 400)
    tr = r.sample(times=np.sort(np.concatenate([t, r.handover_time + np.array([-1e-12, 0, 1e-12])])))
    rho = disk().rho
    s = np.sqrt(tr.speed**2 + (rho * tr.twist[:, 2]) ** 2)
    assert np.all(np.diff(s) <= 1e-12) and s[-1] == 0.0  # friction dissipates: the speed norm never grows
    i = int(np.searchsorted(tr.t, r.handover_time))
    around = slice(i - 1, i + 2)  # no jump in pose or twist where the tail takes over
    assert np.abs(np.diff(tr.pose[around], axis=0)).max() < 1e-12
    assert np.abs(np.diff(tr.twist[around], axis=0)).max() < 1e-9
    assert r.sample(rate_hz=100).t[-1] == pytest.approx(r.stop_time)


def test_bad_input():
    with pytest.raises(ValueError, match="stop_fraction"):
        slide_in_time(disk(), (0.1, 0.0), 0.0, stop_fraction=0.5)
    at_rest = slide_in_time(disk(), (0.0, 0.0), 0.0, pose0=(1, 2, 3))
    assert at_rest.stop_time == 0 and at_rest.final_pose.tolist() == [1, 2, 3]


def test_docstring_example():
    finder = doctest.DocTestFinder()
    tests = [t for t in finder.find(taptraj.model.timed_slide) if t.name.endswith("slide_in_time")]
    runner = doctest.DocTestRunner()
    for t in tests:
        runner.run(t)
    assert tests and runner.failures == 0
