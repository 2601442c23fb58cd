"""Validation at the boundary: the document's keys, numbers and their ranges, and input files.

Every refusal is one ConfigError line naming the file and the key path (or the file alone).
"""

import math
import re
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from taptraj.config import (DOCUMENT_KEYS, MAX_DEPTH, MAX_FILE_BYTES, RANGE_INERTIA_RATIO, check_keys,
                            load_slider, load_tap_problem, read_yaml, slider_from_blocks)
from taptraj.errors import ConfigError

DISK = "object: {shape: disk, radius: 0.05, mass: 0.2}\n"
SURFACE = "surface: {mu: 0.3}\n"
STRIKER = "striker: {mass: 0.1, mu: 0.3, restitution: 0.5}\n"


def write(tmp_path, text, name="p.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def refused(tmp_path, text, loader=load_slider) -> str:
    with pytest.raises(ConfigError) as e:
        loader(write(tmp_path, text))
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(str(tmp_path / "p.yaml") + ":"), msg
    return msg.split("p.yaml: ", 1)[1]


# --------------------------------------------------------------------------- the document
def test_unknown_top_level_key_suggests_the_nearest(tmp_path):
    assert refused(tmp_path, DISK + "surfce: {mu: 0.3}\n") == "surfce: unknown top-level key (did you mean 'surface'?)"
    assert refused(tmp_path, DISK + SURFACE + "colour: red\n") == "colour: unknown top-level key"
    assert refused(tmp_path, DISK + SURFACE + "1: x\n") == "1: unknown top-level key"


def test_registered_blocks_of_other_commands_are_ignored(tmp_path):
    """A planning problem file (issue 8's keys) still slides, taps and cones."""
    read = ("object", "surface", "striker", "effects")  # what slide, tap and cone read
    extra = "".join(f"{k}: {{anything: 1}}\n" for k in DOCUMENT_KEYS if k not in read)
    p = write(tmp_path, DISK + SURFACE + STRIKER + extra)
    assert load_slider(p).mu == 0.3
    slider, device = load_tap_problem(p)
    assert device.striker.mu == 0.3


def test_check_keys_takes_another_schema(tmp_path):
    check_keys({"name": 1, "trials": 2}, "experiment.yaml", known=("name", "trials"))
    with pytest.raises(ConfigError, match=r"^experiment.yaml: trails: unknown top-level key \(did you mean 'trials'\?\)$"):
        check_keys({"trails": 2}, "experiment.yaml", known=("name", "trials"))


@pytest.mark.parametrize("text,expected", [
    ("object: {shape: disk, radus: 0.05, mass: 0.2}\n" + SURFACE, "object.radus: unknown key (did you mean 'radius'?)"),
    (DISK + "surface: {mu: 0.3, torque_scal: 2}\n", "surface.torque_scal: unknown key (did you mean 'torque_scale'?)"),
    ("object: {shape: disk, radius: 0.05, mass: 0.2, support: {kind: ring, inner_radiu: 0.01}}\n" + SURFACE,
     "object.support.inner_radiu: unknown key (did you mean 'inner_radius'?)"),
    (DISK + SURFACE + "striker: {mass: 0.1, mu: 0.3, restitution: 0.5, speed: {mn: 0}}\n",
     "striker.speed.mn: unknown key (did you mean 'min'?)"),
])
def test_unknown_nested_keys_suggest_the_nearest(tmp_path, text, expected):
    assert refused(tmp_path, text, load_tap_problem if "striker" in text else load_slider) == expected


# --------------------------------------------------------------------------- numbers
@pytest.mark.parametrize("block,key", [
    ({"shape": "disk", "radius": True, "mass": 0.2}, "object.radius"),
    ({"shape": "disk", "radius": 0.05, "mass": False}, "object.mass"),
    ({"shape": "disk", "radius": 0.05, "mass": 0.2, "com": [True, 0]}, "object.com[0]"),
    ({"shape": "square", "side": 0.05, "mass": 0.2, "support": {"kind": "uniform", "resolution": True}},
     "object.support.resolution"),
])
def test_booleans_are_not_numbers(block, key):
    with pytest.raises(ConfigError, match=rf"f.yaml: {re.escape(key)}: expected a number, not a boolean"):
        slider_from_blocks(block, {"mu": 0.3}, where="f.yaml")




@pytest.mark.parametrize("key,value,expected", [
    ("radius", 1e-7, "object.radius: must be at least 1e-06"),
    ("radius", 11.0, "object.radius: must be at most 10"),
    ("radius", math.inf, "object.radius: must be a finite number"),
    ("radius", math.nan, "object.radius: must be a finite number"),
    ("mass", 5e-324, "object.mass: must be at least 1e-06"),
    ("mass", 1e5, "object.mass: must be at most 10000"),
    ("height", -0.01, "object.height: must be at least 0"),
    ("inertia", 1e-12, "object.inertia: 1e-12 kg m^2 is 4e-09 times the uniform lamina's"),
    ("inertia", 1000.0, "object.inertia: 1000 kg m^2 is 4e+06 times the uniform lamina's"),
])
def test_object_numbers_in_range(key, value, expected):
    block = {"shape": "disk", "radius": 0.05, "mass": 0.2, key: value}
    with pytest.raises(ConfigError) as e:
        slider_from_blocks(block, {"mu": 0.3}, where="f.yaml")
    assert str(e.value).startswith(f"f.yaml: {expected}"), str(e.value)


@pytest.mark.parametrize("key,value,expected", [
    ("mu", math.inf, "surface.mu: must be a finite number"),
    ("mu", 0.0, "surface.mu: must be at least 0.001"),
    ("torque_scale", 1e12, "surface.torque_scale: must be at most 10"),
    ("g", 0.0, "surface.g: must be at least 0.1"),
])
def test_surface_numbers_in_range(key, value, expected):
    with pytest.raises(ConfigError) as e:
        slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3, key: value}, where="f.yaml")
    assert str(e.value).startswith(f"f.yaml: {expected}"), str(e.value)


@pytest.mark.parametrize("striker,expected", [
    ("{mass: .inf, mu: .inf, restitution: 0.5}", "striker.mu: must be a finite number"),
    ("{mass: 1e-9, mu: 0.3, restitution: 0.5}", "striker.mass: expected 1e-06 to 10000 kg, or .inf"),
    ("{mass: .nan, mu: 0.3, restitution: 0.5}", "striker.mass: must be a finite number"),
    ("{mass: 0.1, mu: 0.3, restitution: 1.5}", "striker.restitution: must be at most 1"),
    ("{mass: 0.1, mu: 0.3, restitution: 0.5, standoff: .inf}", "striker.standoff: must be a finite number"),
    ("{mass: 0.1, mu: 0.3, restitution: 0.5, resolution: {position: 5.0e-324}}",
     "striker.resolution.position: must be at least 1e-06"),
    ("{mass: 0.1, mu: 0.3, restitution: 0.5, speed: [0, 1.0e9]}", "striker.speed: max (1e+09 m/s) must be at most 100"),
    ("{mass: 0.1, mu: 0.3, restitution: yes}", "striker.restitution: expected a number, not a boolean"),
])
def test_striker_numbers_in_range(tmp_path, striker, expected):
    assert refused(tmp_path, DISK + SURFACE + f"striker: {striker}\n", load_tap_problem).startswith(expected)


def test_documented_infinities_are_accepted(tmp_path):
    _, device = load_tap_problem(write(tmp_path, DISK + SURFACE +
                                       "striker: {mass: .inf, mu: 0.3, restitution: 0.5, speed: {max: .inf}}\n"))
    assert math.isinf(device.striker.mass) and math.isinf(device.speed_max)


def test_yaml_1_1_exponents_without_a_dot_are_numbers(tmp_path):
    assert load_slider(write(tmp_path, "object: {shape: disk, radius: 5e-2, mass: 0.2}\n" + SURFACE)).body.footprint.radius == 0.05


# --------------------------------------------------------------------------- geometry
def test_thin_ring_is_refused_with_the_alternative():
    with pytest.raises(ConfigError, match=r"support.inner_radius: a rim thinner than 1% .* kind: points"):
        slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2,
                            "support": {"kind": "ring", "inner_radius": 0.05 * (1 - 1e-12)}}, {"mu": 0.3})


def test_pentagram_is_not_convex():
    star = [[math.cos(a), math.sin(a)] for a in np.arange(5) * 4 * math.pi / 5]
    with pytest.raises(ConfigError, match="self-intersecting"):
        slider_from_blocks({"shape": "polygon", "vertices": (0.05 * np.array(star)).tolist(), "mass": 0.2}, {"mu": 0.3})


def test_sliver_is_refused():
    with pytest.raises(ConfigError, match="nearly\\) zero area"):
        slider_from_blocks({"shape": "polygon", "vertices": [[0, 0], [0.05, 0], [0.025, 1e-7]], "mass": 0.2},
                           {"mu": 0.3})


def test_polygon_far_from_the_origin_is_the_same_polygon():
    """Vertices written 9.9 m from the origin: the same slide to 1e-12 (it was 2e-8 rad off)."""
    from taptraj.model.sliding import slide

    tri = np.array([[0, 0], [0.05, 0], [0.01, 0.04]])
    poses = [slide(slider_from_blocks({"shape": "polygon", "vertices": (tri + off).tolist(), "mass": 0.2}, {"mu": 0.3}),
                   [0.5, 0.1], 10).final_pose for off in (0.0, 9.9, -9.9)]
    assert np.abs(poses[1] - poses[0]).max() < 1e-12 and np.abs(poses[2] - poses[0]).max() < 1e-12


def test_default_inertia_is_about_the_offset_com():
    """Parallel axes: the lamina's moment about the footprint centre minus M |com|^2."""
    s = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2, "com": [0.01, 0.005]}, {"mu": 0.3})
    assert s.body.inertia == pytest.approx(0.2 * (0.05**2 / 2 - 0.01**2 - 0.005**2), rel=1e-15)
    sq = slider_from_blocks({"shape": "square", "side": 0.06, "mass": 0.2, "com": [0.0, 0.01]}, {"mu": 0.3})
    assert sq.body.inertia == pytest.approx(0.2 * (0.06**2 / 6 - 0.01**2), rel=1e-15)
    with pytest.raises(ConfigError, match="object.com: .*give object.inertia"):
        slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2, "com": [0.0352, 0.0]}, {"mu": 0.3})
    lo, hi = RANGE_INERTIA_RATIO
    assert lo < 1 < hi


# --------------------------------------------------------------------------- files
def test_special_files_are_refused(tmp_path):
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    (tmp_path / "loop1").symlink_to(tmp_path / "loop2")
    (tmp_path / "loop2").symlink_to(tmp_path / "loop1")
    (tmp_path / "afile").write_text("x")
    cases = {
        fifo: "not a regular file",
        tmp_path / "loop1": "cannot read (Too many levels of symbolic links)",
        tmp_path / "afile" / "p.yaml": "cannot read (Not a directory)",
        tmp_path / ("a" * 300 + ".yaml"): "cannot read (File name too long)",
        tmp_path: "is a directory",
        tmp_path / "missing.yaml": "no such file",
        "bad\0name.yaml": "cannot read",
    }
    if sys.platform.startswith("linux"):
        cases["/dev/zero"] = "not a regular file"
    for path, needle in cases.items():
        with pytest.raises(ConfigError) as e:
            read_yaml(path)
        assert needle in str(e.value) and "\n" not in str(e.value), (path, str(e.value))


@pytest.mark.parametrize("content,needle", [
    (b"object: {shape: disk,\0 radius: 1}\n", "line 1: contains a NUL byte"),
    (b"object: \xff\xfe\n", "not UTF-8 text"),
    (b"a: " + b"[" * 10000 + b"]" * 10000 + b"\n", "nested too deeply"),
    (b"a: " + b"[" * (MAX_DEPTH + 1) + b"]" * (MAX_DEPTH + 1) + b"\n", "nested too deeply"),
    (b"a: &a [*a]\n", "refers to itself"),
    (b"a: &a [1, 2, 3, 4, 5, 6, 7, 8, 9]\n" + b"".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 9)}]\n".encode() for i in range(7)),
     "too large once its aliases are expanded"),
    (b"surface: {mu: 0.3, mu: 0.4}\n", "line 1: invalid YAML (duplicate key 'mu')"),
    (b"object:\n  shape: [disk\n", "invalid YAML"),
    (b"x" * (MAX_FILE_BYTES + 1), "too large for a problem file"),
])
def test_malformed_content_is_one_line(tmp_path, content, needle):
    p = tmp_path / "p.yaml"
    p.write_bytes(content)
    with pytest.raises(ConfigError) as e:
        read_yaml(p)
    assert needle in str(e.value) and "\n" not in str(e.value), str(e.value)


def test_merge_keys_still_work(tmp_path):
    doc = read_yaml(write(tmp_path, "base: &b {mu: 0.3}\nsurface: {<<: *b, torque_scale: 2}\n"))
    assert doc["surface"] == {"mu": 0.3, "torque_scale": 2}


def test_a_centre_of_mass_the_legs_cannot_carry_is_refused():
    """Outside the legs' triangle no pressure (>= 0) puts its centre under the COM: a ConfigError,
    not a silently unbalanced support (a mutated tolerance in the tilt once passed the suite)."""
    legs = [[0.02, 0.0], [-0.02, 0.02], [-0.02, -0.02]]
    with pytest.raises(ConfigError, match=r"object.support.points: centre of mass \[0.03, 0.0\] cannot be balanced"):
        slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2, "com": [0.03, 0.0],
                            "support": {"kind": "points", "points": legs}}, {"mu": 0.3})
    inside = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2, "com": [0.019, 0.0],
                                 "support": {"kind": "points", "points": legs}}, {"mu": 0.3})
    sup = inside.body.support
    np.testing.assert_allclose(sup.weights @ sup.points, [0.019, 0.0], atol=1e-13)
    assert np.all(sup.weights >= 0)


# --------------------------------------------------------------------------- found by the fuzz suite (issue 7)
PLANNING = STRIKER + "goal: [0.01, 0.0, 10deg]\ntolerance: {position: 0.001, heading: 1deg}\n"


@pytest.mark.parametrize("block, path", [
    ("max_taps: true\n", "max_taps"),
    ("tolerance: {position: true, heading: 1deg}\n", "tolerance.position"),
    ("error_model: {confidence: true}\n", "error_model.confidence"),
    ("planner: {kind: multitap, cones: false}\n", "planner.cones"),
    ("planner: {kind: nlp, mesh: {intervals: true}}\n", "planner.mesh.intervals"),
    ("camera: {position_noise: true}\n", "camera.position_noise"),
    ("plant: {scatter: {mu: false}}\n", "plant.scatter.mu"),
])
def test_booleans_are_not_numbers_in_the_planning_and_world_blocks(tmp_path, block, path):
    from taptraj.experiments.setup import load_setup

    text = DISK + SURFACE + PLANNING.replace("tolerance: {position: 0.001, heading: 1deg}\n", "")
    text += "" if block.startswith("tolerance") else "tolerance: {position: 0.001, heading: 1deg}\n"
    assert refused(tmp_path, text + block, load_setup) == f"{path}: expected a number, not a boolean"


def test_time_domain_slide_and_batch_are_bounded():
    from taptraj.errors import SolveError
    from taptraj.model.slide_batch import slide_batch
    from taptraj.model.timed_slide import slide_in_time

    s = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    with pytest.raises(SolveError, match="did not come to rest within 20 evaluations"):
        slide_in_time(s, [0.5, 0.0], 3.0, max_evaluations=20)
    with pytest.raises(SolveError, match="did not come to rest within 20 evaluations"):
        slide_batch(s, [[0.5, 0.0, 3.0]], [[0.0, 0.0, 0.0]], max_evaluations=20)
    assert slide_in_time(s, [0.5, 0.0], 0.0).final_pose[0] == pytest.approx(0.5**2 / (2 * 0.3 * 9.81), rel=1e-6)


def test_a_fan_without_taps_of_one_sign_has_no_sectors_of_it():
    from taptraj.planners.cspace import Fan

    one = np.ones(3)
    fan = Fan(one, np.array([-1.0, 0.0, 1.0]), 0.01 * one, 0.1 * one, np.full(3, np.nan), np.full(3, np.nan))
    assert len(fan.sectors(-1).A) == 0 and len(fan.sectors(1).A) > 0


def test_synth_names_the_problem_file_and_writes_nothing_on_a_bad_block(tmp_path, capsys):
    from taptraj.cli import main

    bad = write(tmp_path, "object: {shape: polygon, mass: 0.2, vertices: [[0, 0], [0.05, 0.05], [0.05, 0], [0, 0.05]]}\n"
                + SURFACE + STRIKER)
    out = tmp_path / "out"
    assert main(["synth", str(out), "--problem", str(bad), "--trials", "6"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"taptraj synth: error: {bad}: object.vertices:") and "\n" not in err
    assert not out.exists()


@pytest.mark.parametrize("argv", [["synth", "OUT", "--problem", "P", "--trials", "100000000"],
                                  ["synth", "OUT", "--problem", "P", "--rate", "1e9"],
                                  ["diagnose", "P", "--folds", "1000000"],
                                  ["experiment", "positioning", "P", "--trials", "0"],
                                  ["experiment", "tradeoff", "P", "--budget", "1000"]])
def test_batch_command_counts_and_rates_are_ranges(argv, capsys):
    from taptraj.cli import main

    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2 and "must be in" in capsys.readouterr().err


def test_a_tight_layout_that_cannot_fit_is_no_failure():
    """A report figure whose labels do not fit is drawn as it is (an experiment with extreme
    numbers failed on matplotlib's warning, which the command line turns into an error)."""
    import warnings

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from taptraj.plotting import tight_layout

    fig, ax = plt.subplots(figsize=(2, 0.3))
    ax.set_ylabel("x\n" * 60)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(UserWarning, match="Tight layout not applied"):
            fig.tight_layout()
        tight_layout(fig)
    plt.close(fig)


# --------------------------------------------------------------------------- every number of a file
def _numbers(doc, path=""):
    """(key path as the errors print it, setter) for every number in a parsed YAML document."""
    if isinstance(doc, dict):
        items = [(f"{path}.{k}" if path else str(k), doc, k) for k in doc]
    elif isinstance(doc, list):
        items = [(f"{path}[{i}]", doc, i) for i in range(len(doc))]
    else:
        return []
    out = []
    for p, parent, k in items:
        v = parent[k]
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            out.append((p, parent, k))
        else:
            out.extend(_numbers(v, p))
    return out


#: where the schema documents .inf (an unstoppable striker, an unlimited top speed)
DOCUMENTED_INFINITIES = {"striker.mass", "striker.speed.max"}
EXPERIMENT = Path(__file__).resolve().parents[1] / "problems" / "experiments" / "clean_disk"


def _experiment_numbers():
    import yaml

    doc = yaml.safe_load((EXPERIMENT / "experiment.yaml").read_text())
    doc["trials"] = doc["trials"][:2]
    return doc, [p for p, _, _ in _numbers(doc)]


@pytest.mark.parametrize("junk", [True, False, math.nan, math.inf, -math.inf])
def test_every_number_of_an_experiment_refuses_booleans_and_non_finite_values(tmp_path, junk):
    """Each number of experiment.yaml (every block, rate_hz, every tap key) given a boolean, NaN or
    an infinity is one ConfigError naming that key path (issue 20: ``rate_hz: true``, ``tap.time: .nan``)."""
    import copy

    import yaml

    from taptraj.diagnosis.experiment import load_experiment

    doc, paths = _experiment_numbers()
    assert {"rate_hz", "trials[0].tap.time", "trials[1].tap.point[0]", "object.radius"} <= set(paths)
    for path in paths:
        if junk == math.inf and path in DOCUMENTED_INFINITIES:
            continue
        bad = copy.deepcopy(doc)
        _, parent, key = next(x for x in _numbers(bad) if x[0] == path)
        parent[key] = junk
        folder = tmp_path / re.sub(r"\W", "_", path)
        folder.mkdir()
        (folder / "experiment.yaml").write_text(yaml.safe_dump(bad))
        with pytest.raises(ConfigError) as e:
            load_experiment(folder)
        msg = str(e.value)
        assert "\n" not in msg and f"experiment.yaml: {path}:" in msg, (path, msg)


@pytest.mark.parametrize("junk", [True, math.nan, -math.inf])
def test_every_number_of_a_world_file_refuses_booleans_and_non_finite_values(tmp_path, junk):
    """The same for every number of a planning problem with plant: and camera: blocks."""
    import copy

    import yaml

    from taptraj.experiments.setup import load_setup

    doc = yaml.safe_load((Path(__file__).resolve().parents[1] / "problems" / "paper_noisy_world.yaml").read_text())
    paths = [p for p, _, _ in _numbers(doc)]
    assert {"plant.scatter.mu", "camera.position_noise", "error_model.translation", "goal[0]"} <= set(paths)
    for path in paths:
        bad = copy.deepcopy(doc)
        _, parent, key = next(x for x in _numbers(bad) if x[0] == path)
        parent[key] = junk
        p = write(tmp_path, yaml.safe_dump(bad))
        with pytest.raises(ConfigError) as e:
            load_setup(p)
        msg = str(e.value)
        pose = re.sub(r"\[\d\]$", "", path) if path.startswith(("start", "goal")) else path  # a pose is one key
        assert "\n" not in msg and f"p.yaml: {pose}:" in msg, (path, msg)


def test_a_planning_problem_reads_its_blocks_and_ignores_the_worlds(tmp_path):
    """``solve`` takes the experiment file (plant:, camera: are registered blocks); a typo is still named."""
    from taptraj.problem import load_problem

    world = Path(__file__).resolve().parents[1] / "problems" / "paper_noisy_world.yaml"
    assert load_problem(world).goal[0] == 0.010
    p = write(tmp_path, "plnt: {}\n" + world.read_text())
    with pytest.raises(ConfigError, match=r"plnt: unknown top-level key \(did you mean 'plant'\?\)"):
        load_problem(p)
