"""taptraj against an independent simulator (tests/independent.py) on assorted unseen cases."""

import math

import numpy as np
import pytest

from taptraj.config import slider_from_blocks
from taptraj.inverse.sliding import InverseSolver
from taptraj.model.sliding import slide

import independent as ind

CASES = [
    # object block, surface block, independent support grid, v0, omega0
    ({"shape": "disk", "radius": 0.03, "mass": 0.05}, {"mu": 0.45}, lambda: ind.disk_grid(0.03), (0.2, -0.35), 25.0),
    ({"shape": "disk", "radius": 0.08, "mass": 1.3, "support": {"kind": "ring", "inner_radius": 0.06}},
     {"mu": 0.15}, lambda: ind.disk_grid(0.08, 0.06), (-0.4, 0.1), -6.0),
    ({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3, "torque_scale": 2.17}, lambda: ind.disk_grid(0.05),
     (0.5, 0.0), 10.0),
    ({"shape": "rectangle", "length": 0.1, "width": 0.03, "mass": 0.4, "support": {"kind": "uniform", "resolution": 20}},
     {"mu": 0.22}, lambda: ind.rectangle_grid(0.1, 0.03), (0.3, 0.25), -12.0),
    ({"shape": "square", "side": 0.1048, "mass": 0.37, "inertia": 0.00081, "support": {"kind": "uniform", "resolution": 20}},
     {"mu": 0.18}, lambda: ind.rectangle_grid(0.1048, 0.1048), (0.05, -0.6), 3.0),
]


def _independent(slider, grid, v0, w0, torque_scale):
    pts, wts = grid()
    return ind.simulate(pts, wts, slider.body.mass, slider.body.inertia, slider.mu, v0, w0,
                        torque_scale=torque_scale)


@pytest.mark.parametrize("obj,surf,grid,v0,w0", CASES, ids=["small-disk", "ring", "scaled-torque", "rectangle", "cube"])
def test_slide_matches_independent_simulation(obj, surf, grid, v0, w0):
    s = slider_from_blocks(obj, surf)
    ours = slide(s, v0, w0)
    pose, t = _independent(s, grid, v0, w0, surf.get("torque_scale", 1.0))
    d = np.hypot(*ours.displacement[:2])
    # the polygon supports are quadratures of the uniform pressure: agreement to ~1e-5 relative
    assert np.hypot(*(ours.final_pose[:2] - pose[:2])) < 3e-5 * d
    assert ours.final_pose[2] == pytest.approx(pose[2], rel=3e-5, abs=1e-7)
    assert ours.stop_time == pytest.approx(t, rel=3e-5)


@pytest.mark.parametrize("obj,surf,grid,goal", [
    (CASES[0][0], CASES[0][1], CASES[0][2], (0.015, -0.4, 0.8)),
    ({**CASES[3][0], "support": {"kind": "uniform", "resolution": 10}}, CASES[3][1], CASES[3][2], (0.02, 1.0, -0.3)),
], ids=["disk", "rectangle"])
def test_inverse_reaches_goal_in_independent_simulation(obj, surf, grid, goal):
    d, direction, rot = goal
    s = slider_from_blocks(obj, surf)
    sol = InverseSolver(s).solve(d, rot, direction)
    pose, _ = _independent(s, grid, sol.v0, sol.omega0, 1.0)
    want = np.array([d * math.cos(direction), d * math.sin(direction), rot])
    assert np.hypot(*(pose[:2] - want[:2])) < 5e-5 * d
    assert pose[2] == pytest.approx(rot, rel=5e-5)
