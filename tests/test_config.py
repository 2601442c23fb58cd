"""YAML blocks: typed, validated, and every error one line naming the file and key path."""

import numpy as np
import pytest

from taptraj.config import load_slider, slider_from_blocks
from taptraj.errors import ConfigError


def write(tmp_path, text, name="p.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "obj,surface,expected",
    [
        ({"shape": "hexagon", "radius": 1, "mass": 1}, {"mu": 0.3}, "object.shape: unknown shape 'hexagon'"),
        ({"shape": "disk", "radius": 0.05, "mass": -1}, {"mu": 0.3}, "object.mass: must be at least 1e-06 (got -1)"),
        ({"shape": "disk", "mass": 0.2}, {"mu": 0.3}, "object.radius: missing"),
        ({"shape": "disk", "radius": 0.05, "mass": 0.2, "colour": "red"}, {"mu": 0.3}, "object.colour: unknown key"),
        ({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3, "muu": 1}, "surface.muu: unknown key"),
        ({"shape": "disk", "radius": 0.05, "mass": 0.2}, {}, "surface.mu: missing"),
        ({"radius": 0.05, "mass": 0.2}, {"mu": 0.3}, "object.shape: missing"),
        ({"shape": "square", "side": 0.05, "mass": 0.2, "support": {"kind": "ring", "inner_radius": 0.01}},
         {"mu": 0.3}, "object.support.kind: ring support needs shape disk"),
        ({"shape": "disk", "radius": 0.05, "mass": 0.2, "support": {"kind": "ring", "inner_radius": 0.06}},
         {"mu": 0.3}, "object.support.inner_radius: must be smaller than radius"),
        ({"shape": "disk", "radius": 0.05, "mass": 0.2, "support": "fluffy"}, {"mu": 0.3},
         "object.support.kind: unknown kind 'fluffy'"),
        ({"shape": "disk", "radius": 0.05, "mass": 0.2, "com": [0.2, 0]}, {"mu": 0.3},
         "object.com: centre of mass [0.2, 0.0] lies outside the footprint"),
        ({"shape": "polygon", "vertices": [[0, 0], [1, 0], [0.2, 0.2], [0, 1]], "mass": 1}, {"mu": 0.3},
         "object.vertices: polygon is not convex"),
        ({"shape": "disk", "radius": 0.05, "mass": 0.2,
          "support": {"kind": "points", "points": [[0.01, 0], [-0.01, 0]], "weights": [2, 1]}}, {"mu": 0.3},
         "object.support.weights: centre of pressure"),
        ({"shape": "disk", "radius": 0.05, "mass": 0.2,
          "support": {"kind": "points", "points": [[0.01, 0], [0.3, 0]]}}, {"mu": 0.3},
         "object.support.points[1]: point"),
        ({"shape": "disk", "radius": "big", "mass": 0.2}, {"mu": 0.3}, "object.radius: Input should be a valid number"),
        ({"shape": "disk", "radius": 0.05, "mass": 0.2, "support": {"kind": "points", "points": [[0, 0], [0, 0]]}},
         {"mu": 0.3}, "object.support.points: all the load is on the centre of mass"),
        ({"shape": "disk", "radius": 0.05, "mass": 0.2, "support": {"kind": "points", "points": [[0.01, 0]]}},
         {"mu": 0.3}, "object.support.points: List should have at least 2 items"),
    ],
)
def test_bad_blocks_name_the_key(obj, surface, expected):
    with pytest.raises(ConfigError) as e:
        slider_from_blocks(obj, surface, where="f.yaml")
    msg = str(e.value)
    assert msg.startswith("f.yaml: ") and expected in msg, msg
    assert "\n" not in msg


def test_file_errors(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_slider(tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match=r"p.yaml: line \d+: invalid YAML"):
        load_slider(write(tmp_path, "object:\n  shape: [disk\n"))
    with pytest.raises(ConfigError, match="expected a mapping"):
        load_slider(write(tmp_path, "- 1\n- 2\n"))
    with pytest.raises(ConfigError, match="object: missing"):
        load_slider(write(tmp_path, "surface: {mu: 0.3}\n"))


def test_shapes_and_defaults(tmp_path):
    p = write(tmp_path, """
object: {shape: rectangle, length: 0.08, width: 0.04, mass: 0.3, height: 0.02}
surface: {mu: 0.25, torque_scale: 2.17}
planner: {anything: 1}   # a registered block another command reads
""")
    s = load_slider(p)
    assert s.body.inertia == pytest.approx(0.3 * (0.08**2 + 0.04**2) / 12)
    assert s.torque_scale == 2.17 and s.mu == 0.25 and s.body.height == 0.02
    d = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2, "inertia": 3e-4}, {"mu": 0.3})
    assert d.body.inertia == 3e-4 and d.axisymmetric


def test_polygon_is_recentred_and_oriented():
    s = slider_from_blocks({"shape": "polygon", "vertices": [[0, 0], [0, 2], [2, 2], [2, 0]], "mass": 1}, {"mu": 0.3})
    v = np.array(s.body.footprint.vertices)
    assert np.allclose(v.mean(axis=0), 0) and s.body.footprint.area == pytest.approx(4.0)
    assert s.body.inertia == pytest.approx(4 / 6)  # square of side 2: M a^2 / 6


def test_points_support_from_statics():
    """Three legs with no weights: the weights put the centre of pressure under the COM."""
    s = slider_from_blocks(
        {"shape": "disk", "radius": 0.05, "mass": 0.2, "com": [0.005, 0.0],
         "support": {"kind": "points", "points": [[0.04, 0], [-0.02, 0.0346], [-0.02, -0.0346]]}},
        {"mu": 0.3},
    )
    sup = s.body.support
    assert np.allclose(sup.weights @ sup.points, [0.005, 0.0], atol=1e-12)
    assert not s.axisymmetric
