"""Sliding to rest against physics: analytic cases, the reference case, scaling law, Properties 2-4."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from taptraj.inverse.slide_table import SlideTable
from taptraj.model.sliding import slide

from cases import (G, RATIO_AT_REST, REFERENCE, disk, disk_spin_angle, ring, square, translation_distance,
                   translation_time)


@pytest.fixture(scope="module")
def disk_table():
    return SlideTable(disk())


def test_reference_case():
    r = slide(disk(), REFERENCE["v0"], REFERENCE["omega0"])
    assert r.final_pose[0] == pytest.approx(REFERENCE["x"], abs=REFERENCE["tol"])
    assert r.final_pose[1] == pytest.approx(0.0, abs=1e-15)
    assert r.final_pose[2] == pytest.approx(REFERENCE["theta"], abs=REFERENCE["tol"])
    assert r.stop_time == pytest.approx(REFERENCE["stop_time"], abs=1e-3)


def test_reference_case_ratio_near_rest():
    """Farkas et al.: the uniform disk ends with v / (R omega) -> 0.653, i.e. R omega / v -> 1.53."""
    r = slide(disk(), REFERENCE["v0"], REFERENCE["omega0"])
    tr = r.sample(times=r.stop_time * (1 - np.array([1e-4, 1e-5, 1e-6])))
    ratio = 0.05 * tr.twist[:, 2] / tr.speed
    assert np.all(np.abs(ratio - RATIO_AT_REST) < 0.01)
    assert abs(ratio[-1] - RATIO_AT_REST) < abs(ratio[0] - RATIO_AT_REST) < 0.002  # settling on the fixed ratio


@pytest.mark.parametrize("slider", [disk(), ring(), square()], ids=["disk", "ring", "square"])
@pytest.mark.parametrize("v0", [0.05, 0.7])
def test_pure_translation(slider, v0):
    """Property 1: with omega0 = 0 the object slides v0^2 / (2 mu g) in v0 / (mu g), without turning."""
    c, s = math.cos(0.7), math.sin(0.7)
    r = slide(slider, (v0 * c, v0 * s), 0.0, pose0=(0.1, -0.2, 0.3))
    d = translation_distance(v0, 0.3)
    assert r.displacement == pytest.approx([d * c, d * s, 0.0], rel=1e-9, abs=1e-12 * d)
    assert r.stop_time == pytest.approx(translation_time(v0, 0.3), rel=1e-9)


@pytest.mark.parametrize("omega0", [-3.0, 25.0])
def test_pure_rotation_disk(omega0):
    r = slide(disk(), (0.0, 0.0), omega0)
    assert r.displacement[:2] == pytest.approx([0.0, 0.0], abs=1e-15)
    assert r.displacement[2] == pytest.approx(math.copysign(disk_spin_angle(omega0, 0.05, 0.3), omega0), rel=1e-9)
    # constant deceleration (4/3) mu g / R
    assert r.stop_time == pytest.approx(abs(omega0) * 3 * 0.05 / (4 * 0.3 * G), rel=1e-9)


def test_final_pose_accuracy():
    """rtol 1e-10 is within 1e-6 relative of a far tighter integration, for several objects."""
    for s in (disk(), ring(), square()):
        a = slide(s, (0.3, 0.2), -7.0)
        b = slide(s, (0.3, 0.2), -7.0, rtol=1e-13)
        scale = np.array([np.hypot(*b.displacement[:2])] * 2 + [abs(b.displacement[2])])
        assert np.all(np.abs(a.final_pose - b.final_pose) <= 1e-6 * scale)
        assert a.stop_time == pytest.approx(b.stop_time, rel=1e-6)


def test_disk_translation_and_spin_stop_together():
    """The uniform disk never stops sliding before spinning or vice versa (Farkas et al.)."""
    for v0, w0 in [(0.5, 0.5), (0.02, 40.0), (0.5, 10.0)]:
        r = slide(disk(), (v0, 0.0), w0)
        tr = r.sample(times=r.stop_time * (1 - np.geomspace(1e-1, 1e-6, 12)))
        assert np.all(tr.speed > 0) and np.all(tr.twist[:, 2] > 0)
        ratio = 0.05 * tr.twist[:, 2] / tr.speed
        # both vanish at the same instant: the ratio stays finite, approaching the fixed RATIO_AT_REST
        assert np.all(np.diff(np.abs(ratio - RATIO_AT_REST)) <= 1e-9)
        assert abs(ratio[-1] - RATIO_AT_REST) < 0.25 * abs(ratio[0] - RATIO_AT_REST) + 1e-3


def test_energy_balance_along_trajectory():
    """Kinetic energy falls monotonically and equals the work of friction integrated along the path."""
    s = square()
    r = slide(s, (0.4, -0.1), 12.0)
    tr = r.sample(rate_hz=20000)
    M, I = s.body.mass, s.body.inertia
    ke = 0.5 * (M * (tr.twist[:, 0] ** 2 + tr.twist[:, 1] ** 2) + I * tr.twist[:, 2] ** 2)
    assert np.all(np.diff(ke) <= 1e-15)
    # power = mu M g (f . v + t omega) in the body frame
    th = tr.pose[:, 2]
    bx = np.cos(th) * tr.twist[:, 0] + np.sin(th) * tr.twist[:, 1]
    by = -np.sin(th) * tr.twist[:, 0] + np.cos(th) * tr.twist[:, 1]
    fx, fy, t = s.friction.wrench(bx, by, tr.twist[:, 2])
    power = 0.3 * M * G * (fx * bx + fy * by + t * tr.twist[:, 2])
    work = np.sum((power[1:] + power[:-1]) / 2 * np.diff(tr.t))
    assert -work == pytest.approx(ke[0], rel=1e-4)


def test_sampling_is_consistent():
    s = disk()
    r = slide(s, (0.3, 0.1), 6.0, pose0=(0.01, 0.02, 0.5))
    tr = r.sample(rate_hz=500)
    assert tr.t[0] == 0.0 and tr.t[-1] == pytest.approx(r.stop_time)
    assert np.allclose(np.diff(tr.t)[:-1], 1 / 500)
    assert tr.pose[0] == pytest.approx([0.01, 0.02, 0.5], abs=1e-12)
    assert tr.pose[-1] == pytest.approx(r.final_pose, abs=1e-12)
    assert tr.twist[0] == pytest.approx([0.3, 0.1, 6.0], rel=1e-9)
    # velocities are the derivatives of the poses (central differences on a fine sub-sample)
    t = np.linspace(0.01, r.stop_time - 0.01, 7)
    h = 1e-6
    a, b, mid = r.sample(times=t - h), r.sample(times=t + h), r.sample(times=t)
    assert np.allclose((b.pose - a.pose) / (2 * h), mid.twist, rtol=1e-5, atol=1e-8)


def test_offset_com_pose_frames():
    """With the COM offset the footprint centre is reported; a pure translation keeps the offset."""
    s = square(com=(0.005, 0.0))
    r = slide(s, (0.2, 0.0), 0.0, pose0=(0.0, 0.0, math.pi / 2))
    assert r.displacement[2] == pytest.approx(0.0, abs=1e-12)
    assert r.displacement[0] == pytest.approx(translation_distance(0.2, 0.3), rel=1e-9)


def test_axisymmetric_slides_are_straight_and_rotation_invariant():
    s = disk()
    a = slide(s, (0.3, 0.0), 5.0)
    c, sn = math.cos(1.1), math.sin(1.1)
    b = slide(s, (0.3 * c, 0.3 * sn), 5.0, pose0=(0, 0, 2.0))
    assert b.displacement[:2] == pytest.approx([a.displacement[0] * c, a.displacement[0] * sn], rel=1e-8)
    assert b.displacement[2] == pytest.approx(a.displacement[2], rel=1e-8)


def test_square_drifts_sideways_a_little_and_mirrors():
    s = square()
    a = slide(s, (0.4, 0.0), 8.0, pose0=(0, 0, 0.3))
    b = slide(s, (0.4, 0.0), -8.0, pose0=(0, 0, -0.3))
    lateral = a.displacement[1]
    assert 0 < abs(lateral) < 0.01 * a.displacement[0]
    assert b.displacement == pytest.approx(a.displacement * [1, -1, -1], abs=1e-9)
    # four-fold symmetry: a quarter turn of the body changes nothing
    c = slide(s, (0.4, 0.0), 8.0, pose0=(0, 0, 0.3 + math.pi / 2))
    assert c.displacement == pytest.approx(a.displacement, rel=1e-7, abs=1e-9)


def test_table_matches_integration(disk_table):
    rng = np.random.default_rng(4)
    s = disk()
    for _ in range(8):
        v0 = rng.normal(size=2) * 0.3
        w0 = rng.normal() * 10
        p, t = disk_table.final(v0, w0)
        r = slide(s, v0, w0)
        d = np.hypot(*r.displacement[:2])
        assert np.hypot(*(p[:2] - r.final_pose[:2])) <= 1e-8 * max(d, 1e-3)
        assert p[2] == pytest.approx(r.final_pose[2], rel=1e-8, abs=1e-10)
        assert t == pytest.approx(r.stop_time, rel=1e-8)
    assert disk_table.accuracy.distance < 1e-8 and disk_table.accuracy.rotation < 1e-8


# --------------------------------------------------------------------------- §3.1 and §2.1 properties
speeds = st.floats(0.01, 1.0)
spins = st.floats(0.1, 40.0)


@settings(max_examples=40, deadline=None)
@given(v=speeds, w=st.floats(-40, 40), k=st.floats(0.1, 10))
def test_scaling_law(disk_table, v, w, k):
    """(k v0, k omega0) -> k^2 times the displacement and k times the stop time."""
    p1, t1 = disk_table.final((v, 0.0), w)
    p2, t2 = disk_table.final((k * v, 0.0), k * w)
    assert p2 == pytest.approx(k**2 * p1, rel=1e-12, abs=1e-15)
    assert t2 == pytest.approx(k * t1, rel=1e-12)


@pytest.mark.parametrize("k", [0.3, 2.5])
def test_scaling_law_by_integration(k):
    """The same law from the ODE itself (exact for axisymmetric objects, whose friction ignores heading)."""
    d = disk()
    a, b = slide(d, (0.2, 0.05), 6.0), slide(d, (0.2 * k, 0.05 * k), 6.0 * k)
    assert b.displacement == pytest.approx(k**2 * a.displacement, rel=1e-8, abs=1e-14)
    assert b.stop_time == pytest.approx(k * a.stop_time, rel=1e-8)


@settings(max_examples=40, deadline=None)
@given(v1=speeds, v2=speeds, w1=spins, w2=spins)
def test_property_2_monotonicity(disk_table, v1, v2, w1, w2):
    """Property 2: x_f and theta_f increase with v0 at fixed omega0, and with omega0 at fixed v0."""
    if abs(v1 - v2) > 1e-6:
        (va, vb) = sorted([v1, v2])
        pa, _ = disk_table.final((va, 0.0), w1)
        pb, _ = disk_table.final((vb, 0.0), w1)
        assert pb[0] > pa[0] and pb[2] > pa[2]
    if abs(w1 - w2) > 1e-6:
        (wa, wb) = sorted([w1, w2])
        pa, _ = disk_table.final((v1, 0.0), wa)
        pb, _ = disk_table.final((v1, 0.0), wb)
        assert pb[0] > pa[0] and pb[2] > pa[2]


@settings(max_examples=30, deadline=None)
@given(d=st.floats(0.001, 0.1), a=st.floats(0.01, 2.0), t1=st.floats(0.05, 0.95), t2=st.floats(0.05, 0.95))
def test_properties_3_and_4_level_curves(disk_table, d, a, t1, t2):
    """Properties 3-4: along the level curve x_f = d, omega0 falls as v0 rises and theta_f rises with v0."""
    if abs(t1 - t2) < 1e-3:
        return
    # points on the level curve x_f = d parameterised by the twist direction phi
    phis = sorted([t1, t2])
    pts = []
    for f in phis:
        phi = f * math.pi / 2
        s2 = d / disk_table._X(phi)
        s0 = math.sqrt(s2)
        pts.append((s0 * math.cos(phi), s0 * math.sin(phi) / disk_table.rho, s2 * disk_table._TH(phi)))
    (v_a, w_a, th_a), (v_b, w_b, th_b) = pts  # phi_a < phi_b: more spin per speed
    assert v_b < v_a and w_b > w_a  # strictly decreasing level curve (Property 3)
    assert th_b > th_a  # theta_f monotone along the x_f level curve (Property 4)


def test_time_domain_rates_match_log_speed_formulation():
    """planar_rates (time domain, for transcriptions) and the integrator's rates agree: d/du = d/dt * dt/du."""
    from taptraj.model.slide_rates import axisymmetric_rates, planar_rates, rate_in_u

    s = square()
    rng = np.random.default_rng(5)
    for _ in range(5):
        th, vx, vy, w = rng.normal(size=4) * [1, 0.3, 0.3, 8]
        rho = s.rho
        s0 = math.sqrt(vx * vx + vy * vy + (rho * w) ** 2)
        y = np.array([0.0, 0.0, th, vx / s0, vy / s0, rho * w / s0, 0.0])
        du = rate_in_u(0.0, y, s, s0)
        dt = np.array(planar_rates(s, [0.0, 0.0, th, vx, vy, w]))
        dt_du = du[6]
        assert du[:3] == pytest.approx(dt[:3] * dt_du, rel=1e-12)
        # the direction's rate is the acceleration's part normal to the twist, over ds/du = -s
        a = np.array([dt[3], dt[4], rho * dt[5]])
        n = y[3:6]
        assert du[3:6] == pytest.approx((a - (a @ n) * n) * dt_du / s0, rel=1e-10, abs=1e-14)
    d = disk()
    dv, dw = axisymmetric_rates(d, 0.4, 0.0)
    assert dv == pytest.approx(-0.3 * G) and dw == 0.0


@pytest.mark.parametrize("slider", [square(), square(com=(0.004, 0.002))], ids=["polygon", "tilted-points"])
def test_planar_rates_in_casadi_match_numpy(slider):
    """The same equations of motion evaluate on CasADi symbols (for the NLP) and on numbers."""
    import casadi as ca

    from taptraj.model.slide_rates import planar_rates

    x = ca.SX.sym("x", 6)
    f = ca.Function("f", [x], [ca.vertcat(*planar_rates(slider, [x[i] for i in range(6)]))])
    state = np.array([0.01, -0.02, 0.7, 0.3, -0.1, 9.0])
    assert np.array(f(state)).ravel() == pytest.approx(np.array(planar_rates(slider, state)), rel=1e-12, abs=1e-15)


def test_a_law_that_never_stops_the_slide_is_an_error_not_nan():
    from taptraj.errors import SolveError
    from taptraj.model.friction import PointSupportFriction

    point = disk().with_law(PointSupportFriction(np.zeros((1, 2)), np.ones(1)))  # one contact at the COM
    with pytest.raises(SolveError, match="does not come to rest"):
        slide(point, (0.0, 0.0), 5.0)


def test_sample_times_are_the_requested_ones_and_end_at_rest():
    r = slide(disk(), (0.5, 0.0), 10.0)
    tr = r.sample(rate_hz=100)
    n = int(r.stop_time * 100) + 1
    np.testing.assert_allclose(tr.t[:n], np.arange(n) / 100, atol=1e-15)
    assert tr.t[-1] == r.stop_time and np.all(np.diff(tr.t) > 0)
    np.testing.assert_allclose(tr.pose[-1], r.final_pose) and np.testing.assert_array_equal(tr.twist[-1], 0.0)
    times = np.array([0.0, 0.05, 0.1, r.stop_time, r.stop_time + 1.0])
    got = r.sample(times=times)
    np.testing.assert_array_equal(got.t, times)
    np.testing.assert_allclose(got.pose[0], r.pose0) and np.testing.assert_allclose(got.twist[0], [0.5, 0.0, 10.0])
    np.testing.assert_allclose(got.pose[-1], r.final_pose)


def test_table_splines_are_scipys_not_a_knot_splines(disk_table):
    """The table's own spline coefficients against scipy's CubicSpline (an independent code), on
    the table's nodes and on random ones; a cubic is reproduced exactly (not-a-knot's property)."""
    from scipy.interpolate import CubicSpline

    from taptraj.inverse.slide_table import not_a_knot_coefficients

    rng = np.random.default_rng(7)
    x = np.sort(rng.uniform(-1.0, 2.0, 40))
    for xs, ys in ((disk_table.phi, disk_table.X), (disk_table.phi, disk_table.T), (x, np.exp(x)),
                   (x[:4], x[:4] ** 2), (x, 2 * x**3 - x + 1)):
        ref = CubicSpline(xs, ys).c
        np.testing.assert_allclose(not_a_knot_coefficients(xs, ys), ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    np.testing.assert_allclose(not_a_knot_coefficients(x, 2 * x**3 - x + 1)[0], 2.0, rtol=1e-9)
    with pytest.raises(ValueError, match="4 or more nodes"):
        not_a_knot_coefficients(x[:3], x[:3])


@pytest.mark.parametrize("timed", [False, True], ids=["log-speed", "time-domain"])
def test_a_slide_survives_pickling_as_from_a_worker_process(timed):
    """A slide sent back from a worker (``--workers``) samples as the one computed in place."""
    import pickle

    from taptraj.model.timed_slide import slide_in_time

    r = (slide_in_time if timed else slide)(square(), (0.3, 0.05), 2.0)
    times = np.linspace(0.0, r.stop_time, 7)
    back = pickle.loads(pickle.dumps(r))
    a, b = back.sample(times=times), r.sample(times=times)
    assert np.array_equal(a.pose, b.pose) and np.array_equal(a.twist, b.twist)
