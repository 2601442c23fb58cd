"""Single-tap planning: the tapping device, forward simulation of commands, plans re-simulated."""

from __future__ import annotations

import doctest
import math
from pathlib import Path

import numpy as np
import pytest

import taptraj.model.device
import taptraj.model.impact
import taptraj.planners.cones
import taptraj.planners.single_tap
from taptraj.cli import main
from taptraj.config import device_from_block, load_tap_problem, slider_from_blocks
from taptraj.errors import ConfigError, InfeasibleError
from taptraj.model.contact import ContactKind, face_contact
from taptraj.model.device import Command, TappingDevice, round_command, simulate_command
from taptraj.model.impact import Striker
from taptraj.inverse.sliding import InverseSolver
from taptraj.inverse.cone import reachable_cone
from taptraj.planners.single_tap import OutsideConeError, TapPlanner

ROOT = Path(__file__).resolve().parent.parent
DISK_TAP = str(ROOT / "problems" / "disk_tap.yaml")
TOL_M, TOL_RAD = 1e-6, 1e-6  # the issue asks for 1e-4; the chain is exact to the slide tolerance

DISKS = [  # radius (m), mass (kg), table mu, torque scale
    (0.05, 0.2, 0.3, 1.0),
    (0.03, 0.05, 0.5, 2.17),
    (0.08, 0.6, 0.2, 1.0),
]


@pytest.fixture(scope="module")
def disk_solvers():
    out = []
    for R, m, mu, ts in DISKS:
        s = slider_from_blocks({"shape": "disk", "radius": R, "mass": m}, {"mu": mu, "torque_scale": ts})
        out.append(InverseSolver(s))
    return out


def _random_device(rng) -> TappingDevice:
    flat = rng.random() < 0.5
    striker = Striker(
        mass=math.inf if rng.random() < 0.3 else float(rng.uniform(0.02, 1.0)),
        mu=float(rng.uniform(0.1, 1.0)),
        restitution=float(rng.uniform(0.0, 1.0)),
        shape="flat" if flat else "point",
        face_width=float(rng.uniform(0.005, 0.04)) if flat else 0.0,
    )
    return TappingDevice(striker, standoff=float(rng.uniform(0.005, 0.05)))


def test_random_disk_taps_reach_the_goal(disk_solvers):
    """Unseen cases: random disks, surfaces, strikers, start poses and moves inside the cone."""
    rng = np.random.default_rng(20240603)
    worst = np.zeros(2)
    for i in range(24):
        solver = disk_solvers[i % len(disk_solvers)]
        device = _random_device(rng)
        planner = TapPlanner(solver.slider, device, solver=solver)
        half = reachable_cone(solver.slider, device, table=solver.table).half_width
        d = float(rng.uniform(0.002, 0.03))
        psi = float(rng.uniform(-math.pi, math.pi))
        move = np.array([d * math.cos(psi), d * math.sin(psi), float(rng.uniform(-0.95, 0.95)) * half * d])
        pose0 = np.array([*rng.uniform(-0.3, 0.3, 2), rng.uniform(-math.pi, math.pi)])
        plan = planner.plan(move, pose0)
        err = plan.error
        worst = np.maximum(worst, [np.hypot(err[0], err[1]), abs(err[2])])
        # the contact the command really makes is the planned one
        np.testing.assert_allclose(plan.outcome.contact_point, plan.inverse_impact.contact.point, atol=1e-9)
        assert plan.command.speed == pytest.approx(plan.inverse_impact.speed)
        assert plan.outcome.contact.distance == pytest.approx(device.standoff, rel=1e-9)
    assert worst[0] < TOL_M and worst[1] < TOL_RAD, worst


@pytest.mark.parametrize("shape,width,psi,frac", [("point", 0.0, 0.1, 0.6), ("flat", 0.02, -0.2, -0.8)])
def test_square_taps_reach_the_goal(shape, width, psi, frac):
    """Nonaxisymmetric: the full inverse-sliding root find, then the inverse impact."""
    s = slider_from_blocks({"shape": "square", "side": 0.05, "mass": 0.15, "support": {"kind": "uniform",
                            "resolution": 5}}, {"mu": 0.35})
    device = TappingDevice(Striker(mass=0.3, mu=0.5, restitution=0.4, shape=shape, face_width=width))
    pose0 = np.array([0.02, -0.01, 0.3])
    cone = reachable_cone(s, device, pose0[2] + psi, pose0)
    w = cone.wedge(+1)  # (not symmetric: the direction is oblique to the sides)
    d = 0.012
    rot = frac * (w.slope_max if frac > 0 else -w.slope_min) * d
    move = np.array([d * math.cos(pose0[2] + psi), d * math.sin(pose0[2] + psi), rot])
    plan = TapPlanner(s, device).plan(move, pose0)
    assert np.hypot(*plan.error[:2]) < TOL_M and abs(plan.error[2]) < TOL_RAD


def test_outside_the_cone_names_the_nearest_reachable_move(disk_solvers):
    solver = disk_solvers[0]
    device = TappingDevice(Striker(mass=0.1, mu=0.3, restitution=0.5))
    planner = TapPlanner(solver.slider, device, solver=solver)
    half = reachable_cone(solver.slider, device, table=solver.table).half_width
    d = 0.01
    with pytest.raises(OutsideConeError, match="outside the reachable cone") as info:
        planner.plan([0.0, d, 1.05 * half * d])
    near = info.value.nearest_move
    # the exact answer: the projection onto the cone's edge in the norm |dp|^2 + rho^2 dtheta^2;
    # the answer given is a hair (0.1 % of the cone's width) inside it and rounded to 1e-6
    rho2 = solver.slider.rho ** 2
    t = (d + rho2 * 1.05 * half * d * half) / (1 + rho2 * half * half)
    move = np.array([0.0, d, 1.05 * half * d])

    def dist(m):
        dv = np.asarray(m) - move
        return math.sqrt(dv[0] ** 2 + dv[1] ** 2 + rho2 * dv[2] ** 2)

    exact = [0.0, t, t * half]
    assert dist(exact) <= dist(near) <= dist(exact) + 2e-5  # the inset and rounding: 0.2 % of the move
    assert abs(near[0]) < 1e-6 and near[2] / near[1] <= half
    plan = planner.plan(near)  # and it is reachable
    assert np.max(np.abs(plan.error)) < 1e-6
    with pytest.raises(InfeasibleError, match="rotate the object in place"):
        planner.plan([0.0, 0.0, 0.1])


def test_nearest_reachable_move_is_nearer_than_a_known_reachable_one():
    """The review's case: a flat face on the square cannot give -0.1 rad along 26.6 deg; the old
    answer turned +0.304 rad, while (0.010402, 0.004098, -0.1), 0.99 mm away in the norm, plans."""
    from taptraj.config import load_tap_problem

    planner = TapPlanner(*load_tap_problem(str(ROOT / "problems" / "square_tap.yaml")))
    move = np.array([0.01, 0.005, -0.1])
    with pytest.raises(OutsideConeError) as info:
        planner.plan(move)
    near = info.value.nearest_move
    rho2 = planner.slider.rho ** 2

    def dist(m):
        dv = np.asarray(m) - move
        return math.sqrt(dv[0] ** 2 + dv[1] ** 2 + rho2 * dv[2] ** 2)

    known = [0.010402, 0.004098, -0.1]
    planner.plan(known, nearest=False)  # reachable
    assert dist(near) <= dist(known)
    assert near[2] == pytest.approx(-0.1, abs=1e-6)  # the wanted rotation is kept here
    # (nearest_move returns only a move it has planned: that it is reachable is checked inside)


def test_speed_range_is_enforced(disk_solvers):
    solver = disk_solvers[0]
    device = TappingDevice(Striker(mass=0.1, mu=0.3, restitution=0.5), speed_max=0.5)
    planner = TapPlanner(solver.slider, device, solver=solver)
    planner.plan([0.005, 0.0, 0.0])
    with pytest.raises(InfeasibleError, match=r"above the device's maximum 0.5 m/s \(this geometry moves"):
        planner.plan([0.2, 0.0, 0.0])
    slow = TapPlanner(solver.slider, TappingDevice(device.striker, speed_min=0.3), solver=solver)
    with pytest.raises(InfeasibleError, match="below the device's minimum"):
        slow.plan([0.0005, 0.0, 0.0])


def test_mirrored_moves_give_mirrored_commands(disk_solvers):
    solver = disk_solvers[1]
    device = TappingDevice(Striker(mass=0.1, mu=0.4, restitution=0.2))
    planner = TapPlanner(solver.slider, device, solver=solver)
    a = planner.plan([0.01, 0.004, 0.05])
    b = planner.plan([0.01, -0.004, -0.05])
    np.testing.assert_allclose(b.command.pose, a.command.pose * [1, -1, -1], atol=1e-12)
    assert b.command.speed == pytest.approx(a.command.speed, rel=1e-12)
    assert b.mode == a.mode


def test_rounding_to_the_device_resolution(disk_solvers):
    solver = disk_solvers[0]
    device = TappingDevice(Striker(mass=0.1, mu=0.3, restitution=0.5), standoff=0.03)
    planner = TapPlanner(solver.slider, device, solver=solver)
    plan = planner.plan([0.01, 0.003, 0.04], round_to_resolution=True)
    r = plan.rounded_command.pose
    assert r[0] / 0.015 == pytest.approx(round(r[0] / 0.015), abs=1e-9)
    assert r[2] / math.radians(10) == pytest.approx(round(r[2] / math.radians(10)), abs=1e-9)
    assert np.all(np.abs(r[:2] - plan.command.pose[:2]) <= 0.0075 + 1e-12)
    assert plan.rounded_outcome is not None  # the rounded command still hits, and lands elsewhere
    assert np.max(np.abs(plan.rounded_outcome.final_pose - plan.goal_pose)) > 1e-4
    fine = TappingDevice(device.striker, position_resolution=1e-12, heading_resolution=1e-12)
    rc = round_command(plan.command, fine)
    np.testing.assert_allclose(rc.pose, plan.command.pose, atol=1e-12)


def test_commands_that_miss_say_so():
    s = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    dev = TappingDevice(Striker(mu=0.3))
    with pytest.raises(InfeasibleError, match="misses the object"):
        simulate_command(s, dev, Command(np.array([-0.1, 0.06, 0.0]), 0.5))
    with pytest.raises(InfeasibleError, match="behind the striker"):
        simulate_command(s, dev, Command(np.array([-0.1, 0.0, math.pi]), 0.5))
    with pytest.raises(InfeasibleError, match="overlapping"):
        simulate_command(s, dev, Command(np.array([-0.04, 0.0, 0.0]), 0.5))


def test_flat_face_contacts():
    sq = slider_from_blocks({"shape": "square", "side": 0.06, "mass": 0.2}, {"mu": 0.3}).body.footprint
    # flush with the left side: a line contact in the middle of the overlap
    c = face_contact(sq, (0, 0, 0), [-0.1, 0.025], [1, 0], 0.02)
    assert c.kind is ContactKind.LINE and c.distance == pytest.approx(0.07)
    np.testing.assert_allclose(c.point, [-0.03, 0.0225])
    # tilted: the corner touches the face, the normal is the heading
    h = np.array([math.cos(0.2), math.sin(0.2)])
    c = face_contact(sq, (0, 0, 0), np.array([-0.03, -0.03]) - 0.05 * h, h, 0.02)
    assert c.kind is ContactKind.FACE
    np.testing.assert_allclose(c.point, [-0.03, -0.03], atol=1e-15)
    np.testing.assert_allclose(c.normal, h)
    disk = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3}).body.footprint
    c = face_contact(disk, (0, 0, 0), [-0.1, 0.0], [1, 0], 0.02)  # the extreme point on the face
    assert c.kind is ContactKind.FACE and c.distance == pytest.approx(0.05)
    c = face_contact(disk, (0, 0, 0), [-0.1, 0.04], [1, 0], 0.02)  # one end of the face on the rim
    assert c.kind is ContactKind.EDGE
    np.testing.assert_allclose(c.point, [-math.sqrt(0.05**2 - 0.03**2), 0.03])
    np.testing.assert_allclose(c.normal, -c.point / 0.05)


# --------------------------------------------------------------------------- configuration
def test_striker_block():
    dev = device_from_block({"mass": "inf", "mu": 0.2, "restitution": 0.5, "shape": "flat",
                             "face_width": 0.01,
                             "resolution": {"heading": "5deg"}, "speed": {"max": 2}})
    assert math.isinf(dev.striker.mass) and dev.striker.flat
    assert dev.heading_resolution == pytest.approx(math.radians(5)) and dev.position_resolution == 0.015
    assert dev.speed_max == 2.0 and dev.speed_min == 0.0
    pair = device_from_block({"mass": 0.1, "mu": 0.2, "restitution": 0.5, "speed": [0.1, 1.5]})
    assert (pair.speed_min, pair.speed_max) == (0.1, 1.5) and pair.striker.shape == "point"
    bad = [
        ({"mass": 0.1, "mu": 0.2, "restitution": 0.5, "colour": 1}, "striker.colour: unknown key"),
        ({"mass": 0.1, "mu": 0.2}, "striker.restitution: missing"),
        ({"mass": 0.1, "mu": 0.2, "restitution": 1.5}, "striker.restitution"),
        ({"mass": 0.1, "mu": 0.2, "restitution": 0.5, "shape": "flat"}, "face_width of at least"),
        ({"mass": 0.1, "mu": 0.2, "restitution": 0.5, "shape": "round"}, "striker.shape"),
        ({"mass": 0.1, "mu": 0.2, "restitution": 0.5, "speed": {"min": 2, "max": 1}}, "striker.speed"),
        ({"mass": 0.1, "mu": 0.2, "restitution": 0.5, "resolution": {"heading": "ten"}}, "not an angle"),
        ({"mass": -1, "mu": 0.2, "restitution": 0.5}, "striker.mass"),
        ({"mass": 0.1, "mu": 0.2, "restitution": 0.5, "speed": [1]}, "striker.speed"),
    ]
    for block, msg in bad:
        with pytest.raises(ConfigError, match=msg):
            device_from_block(block, "f.yaml")


def test_problem_files_load():
    for name in ("disk_tap", "square_tap"):
        slider, device = load_tap_problem(ROOT / "problems" / f"{name}.yaml")
        assert device.speed_max > device.speed_min


def test_docstring_examples(monkeypatch):
    monkeypatch.chdir(ROOT)  # the examples name problems/*.yaml
    modules = (taptraj.model.impact, taptraj.model.device, taptraj.planners.single_tap,
               taptraj.planners.cones)
    for mod in modules:
        failures, _ = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
        assert failures == 0, mod.__name__


# --------------------------------------------------------------------------- the CLI
def test_cli_tap_json(capsys):
    import json

    assert main(["tap", DISK_TAP, "--move", "0.01", "-0.004", "2deg", "--round", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["command"]) == {"pose", "speed"} and len(out["command"]["pose"]) == 3
    for key in ("predicted_pose", "verified_pose", "mode", "rounded"):
        assert key in out
    assert np.allclose(out["verified_pose"], [0.01, -0.004, math.radians(2)], atol=1e-6)


def test_cli_tap_text_and_errors(capsys, tmp_path):
    assert main(["tap", DISK_TAP, "--move", "0.01", "0", "0.05"]) == 0
    text = capsys.readouterr().out
    assert "command" in text and "verified" in text and "predicted" in text
    assert main(["tap", DISK_TAP, "--move", "0.01", "0", "0.5"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "outside the reachable cone" in err and "nearest reachable move" in err
    assert main(["tap", str(ROOT / "problems" / "aluminium_disk.yaml"), "--move", "0.01", "0", "0"]) == 2
    assert "striker: missing" in capsys.readouterr().err
    assert main(["tap", DISK_TAP, "--move", "0.01", "0", "x"]) == 2
    assert "--move" in capsys.readouterr().err


@pytest.mark.parametrize("shape,m,e", [("point", 0.1, 0.5), ("flat", math.inf, 0.2)])
def test_pure_translation_tap_in_closed_form(disk_solvers, shape, m, e):
    """No rotation: a head-on strike, v0 = sqrt(2 mu g d) and, by momentum and Poisson's law,
    striker speed u = v0 (1/M + 1/m) M / (1 + e)."""
    solver = disk_solvers[0]
    M, mu, g = 0.2, 0.3, 9.81
    device = TappingDevice(Striker(mass=m, mu=0.3, restitution=e, shape=shape,
                                   face_width=0.02 if shape == "flat" else 0.0))
    d, psi = 0.012, 2.5
    plan = TapPlanner(solver.slider, device, solver=solver).plan([d * math.cos(psi), d * math.sin(psi), 0.0])
    v0 = math.sqrt(2 * mu * g * d)
    u = v0 * (1 / M + (0 if math.isinf(m) else 1 / m)) * M / (1 + e)
    assert plan.command.speed == pytest.approx(u, rel=1e-8)
    assert plan.command.pose[2] == pytest.approx(psi, abs=1e-9)
    assert plan.mode == "sticking"
    assert plan.outcome.contact.kind is (ContactKind.FACE if shape == "flat" else ContactKind.EDGE)
    np.testing.assert_allclose(plan.outcome.contact_point, -0.05 * np.array([math.cos(psi), math.sin(psi)]),
                               atol=1e-9)


def test_flush_flat_face_lies_between_its_limits():
    """The flush rule (impulse at the middle of the overlap) and its effect, as documented in
    taptraj.model.contact: 0 rad flush, -/+0.206 rad at headings 1e-9 rad either side."""
    from taptraj.config import load_tap_problem
    from taptraj.model.device import Command, simulate_command

    slider, device = load_tap_problem(str(ROOT / "problems" / "square_tap.yaml"))
    turn = {}
    for dh in (-1e-9, 0.0, 1e-9):
        out = simulate_command(slider, device, Command(np.array([-0.06, 0.0, dh]), 0.3))
        turn[dh] = (out.contact.kind.value, round(float(out.final_pose[2]), 3))
    assert turn == {-1e-9: ("edge", -0.206), 0.0: ("line", 0.0), 1e-9: ("edge", 0.206)}
    for lateral in (0.004, 0.013):  # off centre: the flush result still lies between the two ends'
        t = [float(simulate_command(slider, device, Command(np.array([-0.06, lateral, dh]), 0.3)).final_pose[2])
             for dh in (-1e-9, 0.0, 1e-9)]
        assert min(t[0], t[2]) < t[1] < max(t[0], t[2])


def test_outside_the_cone_without_nearest_says_what_one_tap_gives(disk_solvers):
    """nearest=False: no nearest move, the needed ratio, and the ratios one tap gives along the push,
    whose largest is the uniform disk's closed form 2 mu / (R sqrt(1 + mu^2)) (paper §3.1)."""
    solver = disk_solvers[0]  # R = 0.05 m, uniform
    device = TappingDevice(Striker(mass=0.1, mu=0.3, restitution=0.5))
    planner = TapPlanner(solver.slider, device, solver=solver)
    half = reachable_cone(solver.slider, device, table=solver.table).half_width
    with pytest.raises(OutsideConeError) as info:
        planner.plan([0.0, 0.01, 1.05 * half * 0.01], nearest=False)
    e = info.value
    assert e.nearest_move is None and not e.ratios.empty
    top = max(hi for _, hi in e.ratios.intervals)
    assert top == pytest.approx(0.6 / (0.05 * math.sqrt(1.09)), rel=1e-6)
    assert e.needed_ratio > top
