"""The ``effects:`` block of problem files: every command's models carry it, the NLP refuses what it
cannot collocate, the plant of an experiment acts on the nominal blocks."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from taptraj.config import load_slider, load_tap_problem
from taptraj.errors import ConfigError
from taptraj.model.device import Command, simulate_command
from taptraj.model.sliding import slide
from taptraj.problem import check_planner, load_problem

ROOT = Path(__file__).resolve().parents[1]


def _write(tmp_path, name, doc) -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(doc))
    return p


def _paper(**changes) -> dict:
    doc = yaml.safe_load((ROOT / "problems/paper_positioning.yaml").read_text())
    doc.update(changes)
    return doc


def test_torque_scale_effect_slides_as_the_surface_factor(tmp_path):
    doc = _paper()
    doc["surface"] = {"mu": 0.3}
    with_effect = _write(tmp_path, "effect.yaml", {**doc, "effects": [{"name": "torque_scale", "values": {"scale": 2.17}}]})
    nominal = _write(tmp_path, "surface.yaml", {**doc, "surface": {"mu": 0.3, "torque_scale": 2.17}})
    a, b = load_slider(with_effect), load_slider(nominal)
    assert a.law is not None and b.law is None  # two different routes to the same physics
    for v0, w0 in (([0.3, 0.05], 4.0), ([0.1, -0.2], -9.0), ([0.4, 0.0], 0.5)):
        ra, rb = slide(a, v0, w0), slide(b, v0, w0)
        np.testing.assert_allclose(ra.final_pose, rb.final_pose, rtol=1e-9, atol=1e-12)
        assert ra.stop_time == pytest.approx(rb.stop_time, rel=1e-9)
    pa, pb = load_problem(with_effect), load_problem(nominal)
    assert pa.effects == (("torque_scale", {"scale": 2.17}),) and pb.effects == ()


@pytest.mark.parametrize("e", [0.0, 0.8, 1.0])
def test_restitution_effect_changes_a_head_on_tap_as_poisson_says(tmp_path, e):
    # head on, point striker of mass m at speed u on a disk of mass M: v0 = (1 + e) m u / (M + m),
    # then a straight slide of v0^2 / (2 mu g) (no spin: the normal passes through the centre)
    p = _write(tmp_path, "tap.yaml", {**yaml.safe_load((ROOT / "problems/disk_tap.yaml").read_text()),
                                      "effects": [{"name": "impact_restitution", "values": {"restitution": e}}]})
    slider, device = load_tap_problem(p)
    assert device.striker.restitution == e
    u, m, M, mu, g = 0.5, 0.1, 0.2, 0.3, 9.81
    out = simulate_command(slider, device, Command(np.array([-0.07, 0.0, 0.0]), u), np.zeros(3))
    v0 = (1 + e) * m * u / (M + m)
    assert out.final_pose[0] == pytest.approx(v0 ** 2 / (2 * mu * g), rel=1e-6)
    assert abs(out.final_pose[1]) < 1e-12 and abs(out.final_pose[2]) < 1e-12


def test_impact_effects_do_not_touch_a_slide_only_file(tmp_path):
    doc = {"object": {"shape": "disk", "radius": 0.05, "mass": 0.2}, "surface": {"mu": 0.3},
           "effects": [{"name": "impact_friction", "values": {"mu": 0.1}}]}
    s = load_slider(_write(tmp_path, "s.yaml", doc))
    assert s.law is None


def test_bad_effects_are_one_line_errors_naming_the_key(tmp_path):
    doc = _paper(effects=[{"name": "torqe_scale"}])
    with pytest.raises(ConfigError, match=r"effects\[0\]\.name: unknown effect 'torqe_scale'"):
        load_problem(_write(tmp_path, "a.yaml", doc))
    doc = _paper(effects=[{"name": "torque_scale", "values": {"scale": 50}}])
    with pytest.raises(ConfigError, match=r"effects: torque_scale.scale: 50 outside"):
        load_problem(_write(tmp_path, "b.yaml", doc))
    doc = _paper(effects=[{"name": "torque_scale", "value": {"scale": 2}}])
    with pytest.raises(ConfigError, match=r"effects\.0\.value|effects\[0\]\.value"):
        load_problem(_write(tmp_path, "c.yaml", doc))


def test_the_nlp_refuses_what_it_cannot_collocate_and_names_who_accepts_it(tmp_path):
    square = yaml.safe_load((ROOT / "problems/square_positioning.yaml").read_text())
    for name, values in (("velocity_friction", {"beta": 1.0}), ("load_transfer", {"com_height": 0.02}),
                         ("anisotropic_friction", {"eps_c": 0.2})):
        p = load_problem(_write(tmp_path, f"{name}.yaml", {**square, "effects": [{"name": name, "values": values}]}))
        check_planner(p, "exact")
        check_planner(p, "conservative")
        with pytest.raises(ConfigError, match=rf"effects: {name}: planner 'nlp' .*accept it: exact, conservative$"):
            check_planner(p, "nlp")
    for name, values in (("torque_scale", {"scale": 2.0}), ("pressure_distribution", {"rim": 0.5}),
                         ("impact_restitution", {"restitution": 0.7}), ("com_offset", {"dx": 0.005})):
        p = load_problem(_write(tmp_path, f"{name}.yaml", _paper(effects=[{"name": name, "values": values}])))
        check_planner(p, "nlp")
        check_planner(p, "robust_nlp")


@pytest.mark.parametrize("name, values, accepted", [
    ("velocity_friction", {"beta": 1.0}, ()), ("load_transfer", {"com_height": 0.02}, ()),
    ("anisotropic_friction", {"eps_c": 0.2}, ()), ("com_offset", {"dx": 0.005}, ("nlp", "robust_nlp"))])
def test_a_disks_cone_planners_refuse_curved_or_unscaled_slides_in_one_line(tmp_path, name, values, accepted):
    # a disk's exact, conservative and multitap planners read one reachable cone off straight slides
    # that scale with s0^2: an effect that bends them (or breaks the scaling) is refused by name
    p = load_problem(_write(tmp_path, f"{name}.yaml", _paper(effects=[{"name": name, "values": values}])))
    tail = (f"the planner kinds that accept it: {', '.join(accepted)}$" if accepted
            else r"no planner kind accepts it on this object \(slide, inverse, tap and cone do\)$")
    for kind in ("exact", "conservative", "multitap", *(k for k in ("nlp", "robust_nlp") if k not in accepted)):
        with pytest.raises(ConfigError, match=rf"effects: {name}: planner '{kind}' .*; {tail}"):
            check_planner(p, kind)
    for kind in accepted:
        check_planner(p, kind)


def test_pressure_distribution_law_has_the_same_casadi_form():
    import casadi as ca

    p = load_problem(ROOT / "problems/paper_positioning.yaml")
    from taptraj.model.effects import CATALOGUE, Model

    law = CATALOGUE["pressure_distribution"].apply(Model(p.slider), {"rim": 0.7}).slider.friction
    f = law.casadi_function()
    rng = np.random.default_rng(3)
    for tw in rng.normal(size=(5, 3)):
        np.testing.assert_allclose(f(ca.DM(tw)).full().ravel(), [float(q) for q in law.wrench(*tw)], rtol=1e-10)


def test_the_plant_acts_on_the_nominal_blocks_not_the_planners_effects(tmp_path):
    from taptraj.experiments.setup import load_setup

    doc = _paper(effects=[{"name": "torque_scale", "values": {"scale": 1.5}}], plant={"effects": []})
    setup = load_setup(_write(tmp_path, "exp.yaml", doc))
    plant = setup.make_plant()
    assert setup.problem.slider.law is not None and plant.model.slider.law is None
    assert plant.model.slider.torque_scale == 2.17
    assert math.isclose(setup.problem.slider.torque_scale, 2.17)


@pytest.mark.parametrize("copies", [2, 1000])
def test_an_effect_given_twice_is_refused_naming_the_second(tmp_path, copies):
    """Which values would hold? (1000 copies ran out of recursion, naming no key.) The plant of an
    experiment file reads effects the same way."""
    doc = _paper(effects=[{"name": "torque_scale", "values": {"scale": 2.0}}] * copies)
    with pytest.raises(ConfigError, match=r"a\.yaml: effects\[1\]\.name: torque_scale is given twice; each effect at most once$"):
        load_problem(_write(tmp_path, "a.yaml", doc))
    world = _paper(plant={"effects": [{"name": "support_friction"}, {"name": "support_friction"}]})
    from taptraj.experiments.setup import setup_from_dict

    with pytest.raises(ConfigError, match=r"plant\.effects\[1\]\.name: support_friction is given twice"):
        setup_from_dict(world, str(tmp_path / "w.yaml")).make_plant()


def test_a_dimensionless_bound_names_no_unit_and_a_dimensioned_one_does(tmp_path):
    doc = _paper(effects=[{"name": "torque_scale", "values": {"scale": 50}}])
    with pytest.raises(ConfigError, match=r"torque_scale\.scale: 50 outside \[0\.2, 5\]$"):
        load_problem(_write(tmp_path, "a.yaml", doc))
    doc = _paper(effects=[{"name": "velocity_friction", "values": {"beta": -5}}])
    with pytest.raises(ConfigError, match=r"velocity_friction\.beta: -5 outside \[-1\.5, 5\] s/m$"):
        load_problem(_write(tmp_path, "b.yaml", doc))


#: one value of each catalogue effect, away from its nominal one
EFFECTS = {"support_friction": {"mu_ratio": 1.3}, "torque_scale": {"scale": 1.5}, "pressure_distribution": {"rim": 0.5},
           "load_transfer": {"com_height": 0.02}, "velocity_friction": {"beta": 1.0},
           "anisotropic_friction": {"eps_c": 0.2}, "com_offset": {"dx": 0.005}, "impact_friction": {"mu": 0.3},
           "impact_restitution": {"restitution": 0.7}}


def _run(capsys, *argv) -> tuple[int, dict | None, str]:
    from taptraj.cli import main

    code = main([*map(str, argv)])
    out, err = capsys.readouterr()
    return code, (json.loads(out) if code == 0 and out.strip().startswith("{") else None), err


def test_the_catalogue_is_the_table_above():
    from taptraj.model.effects import CATALOGUE

    assert set(EFFECTS) == set(CATALOGUE)


@pytest.mark.parametrize("name", sorted(EFFECTS))
def test_every_command_takes_every_catalogue_effect(tmp_path, capsys, name):
    """slide, inverse, tap, cone, solve and experiment on the paper's disk with one effect: each
    either runs on the extended model or refuses in one line naming the effect (exit 2)."""
    from taptraj.model.effects import CATALOGUE, Stage

    doc = _paper(effects=[{"name": name, "values": EFFECTS[name]}])
    f, nominal = _write(tmp_path, "e.yaml", doc), _write(tmp_path, "n.yaml", _paper())
    slide = ("slide", "--v0", 0.3, 0.05, "--omega0", 3, "--json")
    code, got, _ = _run(capsys, *slide, f)
    _, ref, _ = _run(capsys, *slide, nominal)
    assert code == 0
    moved = not np.allclose(got["final_pose"], ref["final_pose"], rtol=1e-6, atol=1e-9)
    assert moved == (CATALOGUE[name].stage is not Stage.IMPACT)  # the slide uses the effect, and only a slide's
    code, got, err = _run(capsys, "inverse", f, "--distance", 0.01, "--rotation", "3deg", "--json")
    assert code == 0, err
    code, got, err = _run(capsys, "tap", f, "--move", 0.005, 0, "1deg", "--json")
    assert code == 0, err
    assert np.allclose(got["verified_pose"], [0.005, 0, math.radians(1)], atol=2e-4)  # the verifier agrees
    code, _, err = _run(capsys, "cone", f, "--json")
    assert code == 0, err
    try:
        check_planner(load_problem(f), "exact")
        plannable = True
    except ConfigError as e:
        plannable, refusal = False, str(e)
    out = tmp_path / "exp"
    for argv in (("solve", f, "--json"), ("experiment", "positioning", f, "--planners", "exact", "--trials", 1,
                                          "--calibration-taps", 0, "--budget", 2, "--out", out, "--json")):
        code, got, err = _run(capsys, *argv)
        if plannable:
            assert code == 0, err
        else:
            assert code == 2 and len(err.strip().splitlines()) == 1 and f"effects: {name}:" in err
            assert refusal.split(": effects: ")[1] in err and "Traceback" not in err
