"""The effect catalogue and its friction laws, checked against physics and independent evaluations."""

import math

import numpy as np
import pytest

from cases import G, disk, square
from independent import disk_grid
from taptraj.model.effect_laws import LoadTransferFriction, element_directions
from taptraj.inverse.slide_table import slide_table
from taptraj.model.effects import CATALOGUE, OUTSIDE, Model, ScalingLawBroken, apply_all, effect
from taptraj.model.friction import PointSupportFriction
from taptraj.model.impact import Striker
from taptraj.model.shapes import Support, shift_pressure_to
from taptraj.model.slide_batch import slide_batch
from taptraj.model.sliding import slide


def _model(slider):
    return Model(slider, Striker(mu=0.3, restitution=0.5))


def _toward_upper(e, m, frac=0.3):
    lo, hi = e.bounds(m)
    nom = e.nominal(m)
    return nom + frac * (hi - nom)


def _torque_scaled_disk():
    """The paper's disk with its §2.3 torque scale: effects must keep the factor."""
    from taptraj.config import slider_from_blocks

    return slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3, "torque_scale": 2.17})


@pytest.mark.parametrize("make", [disk, square, _torque_scaled_disk])
def test_every_effect_at_nominal_is_the_nominal_model(make):
    s = make()
    m = _model(s)
    ref = slide(s, [0.4, 0.05], 9.0, (0.01, -0.02, 0.3)).final_pose
    for name, e in {**CATALOGUE, **OUTSIDE}.items():
        out = e.apply(m, e.nominal(m))
        got = slide(out.slider, [0.4, 0.05], 9.0, (0.01, -0.02, 0.3)).final_pose
        assert got == pytest.approx(ref, rel=1e-7, abs=1e-9), name
        assert out.effect_names == [name]


def test_parameters_are_checked_against_bounds():
    m = _model(disk())
    with pytest.raises(ValueError, match=r"torque_scale.scale: 9 outside \[0.2, 5\]"):
        m.with_effect("torque_scale", [9.0])
    with pytest.raises(ValueError, match="unknown effect 'tilt'"):
        effect("tilt")
    with pytest.raises(ValueError, match="has no striker"):
        Model(disk()).with_effect("impact_friction", [0.5])
    assert m.with_effect("impact_restitution", {"restitution": 0.8}).striker.restitution == 0.8


@pytest.mark.parametrize("make", [disk, square])
def test_every_law_dissipates(make):
    m = _model(make())
    rng = np.random.default_rng(1)
    tw = rng.normal(size=(200, 3)) * [0.3, 0.3, 8.0]
    for name, e in CATALOGUE.items():
        if e.stage.value == "impact":
            continue
        law = e.apply(m, _toward_upper(e, m)).slider.friction
        fx, fy, t = law.wrench_at(0.7, tw[:, 0], tw[:, 1], tw[:, 2])
        power = fx * tw[:, 0] + fy * tw[:, 1] + t * tw[:, 2]
        assert np.all(power < 0), name


def test_pressure_distribution_matches_an_independent_quadrature():
    R, a = 0.05, 0.6
    law = _model(disk(radius=R)).with_effect("pressure_distribution", [a]).slider.friction
    pts, w = disk_grid(R, nr=96, na=384)
    inside = np.hypot(pts[:, 0], pts[:, 1]) < R / 2
    w = w * np.where(inside, 1 - a, 1 + a / 3)
    ref = PointSupportFriction(pts, w / w.sum())
    rng = np.random.default_rng(2)
    for vx, vy, om in rng.normal(size=(20, 3)) * [0.3, 0.3, 8.0]:
        assert np.allclose(np.divide(law.wrench(vx, vy, om), (1, 1, R)), np.divide(ref.wrench(vx, vy, om), (1, 1, R)), atol=2e-4)
    # the rim carries more torque: a pure spin brakes harder than on the uniform disk (2R/3)
    assert -law.wrench(0.0, 0.0, 1.0)[2] > 2 * R / 3


@pytest.mark.parametrize("beta", [-0.8, 0.5, 3.0])
def test_speed_dependent_friction_stops_where_the_ode_says(beta):
    """Pure translation: dv/dt = -mu g (1 + beta v), so d = [v0 - ln(1 + beta v0) / beta] / (mu g beta)."""
    mu, v0 = 0.3, 0.5
    s = _model(disk(mu=mu)).with_effect("velocity_friction", [beta]).slider
    d = (v0 - math.log1p(beta * v0) / beta) / (mu * G * beta)
    assert slide(s, [v0, 0.0], 0.0).final_pose[0] == pytest.approx(d, rel=1e-8)
    assert slide_batch(s, [[v0, 0.0, 0.0]], [[0, 0, 0]]).final_pose[0, 0] == pytest.approx(d, rel=1e-6)
    t_stop = math.log1p(beta * v0) / (mu * G * beta)
    assert slide(s, [v0, 0.0], 0.0).stop_time == pytest.approx(t_stop, rel=1e-7)


def test_scaling_law_is_explicit():
    m = _model(disk())
    assert slide_table(m.with_effect("torque_scale", [1.2])) is not None
    with pytest.raises(ScalingLawBroken, match="break the scaling law"):
        slide_table(m.with_effect("velocity_friction", [1.0]))
    with pytest.raises(ScalingLawBroken, match="curve"):
        slide_table(m.with_effect("load_transfer", [0.02]))
    assert not CATALOGUE["velocity_friction"].scaling_law and CATALOGUE["load_transfer"].scaling_law


def test_load_transfer_moment_balance():
    """Centre of pressure at -h mu f (forward along the motion), checked by an independent fixed
    point on the model's pressure tilt (with lift-off) of a fine grid; homogeneous, not axisymmetric."""
    R, mu, h = 0.05, 0.3, 0.04
    m = _model(disk(radius=R, mu=mu))
    law = m.with_effect("load_transfer", [h]).slider.friction
    assert isinstance(law, LoadTransferFriction)
    # pure translation: every element slides along v, f = -1, the centre of pressure moves h mu ahead
    assert law.wrench(0.3, 0.0, 0.0)[0] == pytest.approx(-1.0, abs=1e-12)
    assert law.centre_of_pressure(0.3, 0.0, 0.0) == pytest.approx([h * mu, 0.0], abs=1e-12)
    pts, w = disk_grid(R, nr=48, na=192)
    base = Support("points", pts, w)
    for tw in ([0.3, 0.0, 6.0], [0.1, -0.2, -12.0], [0.05, 0.0, 20.0]):
        f = np.array(m.slider.friction.wrench(*tw))
        for _ in range(30):
            tilted = shift_pressure_to(base, -h * mu * f[:2])
            f = np.array(PointSupportFriction(tilted.points, tilted.weights).wrench(*tw))
        assert np.allclose(np.divide(law.wrench(*tw), (1, 1, R)), f / (1, 1, R), atol=1e-3)
        assert np.allclose(law.wrench(*(2.5 * np.array(tw))), law.wrench(*tw), atol=1e-12)  # homogeneous
    fx, fy, _ = law.wrench(0.3, 0.0, 6.0)  # loaded front swings sideways: force to -y for a CCW spin
    assert fy < -1e-3


def test_anisotropic_friction_in_translation():
    mu, eps_c, eps_s = 0.3, 0.2, -0.1
    s = _model(disk(mu=mu)).with_effect("anisotropic_friction", [eps_c, eps_s]).slider
    for psi, theta0 in ((0.0, 0.0), (0.6, 1.1), (2.0, -0.4)):
        k = 1 + eps_c * math.cos(2 * psi) + eps_s * math.sin(2 * psi)
        v0 = 0.4 * np.array([math.cos(psi), math.sin(psi)])
        d = slide(s, v0, 0.0, (0.0, 0.0, theta0)).final_pose[:2]
        assert np.hypot(*d) == pytest.approx(0.16 / (2 * mu * G * k), rel=1e-9)


def test_tilted_table_in_translation():
    mu, slope = 0.3, 0.02
    s = Model(disk(mu=mu)).with_effect("table_tilt", [slope, 0.0]).slider
    up = slide(s, [0.4, 0.0], 0.0).final_pose[0]
    down = slide(s, [-0.4, 0.0], 0.0).final_pose[0]
    assert up == pytest.approx(0.16 / (2 * G * (mu + math.sin(slope))), rel=1e-9)
    assert -down == pytest.approx(0.16 / (2 * G * (mu - math.sin(slope))), rel=1e-9)


def test_com_offset_balances_the_pressure():
    m = _model(square())
    out = m.with_effect("com_offset", [0.006, -0.004])
    b = out.slider.body
    assert b.com == pytest.approx([0.006, -0.004])
    assert b.support.centre_of_pressure == pytest.approx(b.com, abs=1e-9)
    both = apply_all(m, [("torque_scale", [2.0]), ("com_offset", [0.006, -0.004])])
    assert both.effect_names == ["com_offset", "torque_scale"]  # the body first, then its law


def test_element_directions_are_unit_or_zero():
    ux, uy = element_directions(np.array([[0.0, 0.0], [0.01, 0.0]]), 0.0, 0.0, 2.0)
    assert ux.tolist() == [0.0, 0.0] and uy.tolist() == [0.0, 1.0]


def test_docstring_examples_run():
    import doctest

    import taptraj.model.effects as mod

    assert doctest.testmod(mod).failed == 0
