"""Point supports whose points stick: the pivot mode against closed forms and an independent
regularised implicit integration (it once hung: the explicit integrator chattered on the kink)."""

import math
import time

import numpy as np
import pytest

from taptraj.config import slider_from_blocks
from taptraj.model.pivot import pivot_about, point_support_of
from taptraj.model.sliding import slide

import independent as ind

README_LEGS = {"shape": "disk", "radius": 0.05, "mass": 0.2, "com": [0.005, 0],
               "support": {"kind": "points", "points": [[0.02, 0], [-0.02, 0], [0, 0.02], [0, -0.02]]}}
TWO_LEGS = {"shape": "disk", "radius": 0.05, "mass": 0.2, "support": {"kind": "points", "points": [[0.02, 0], [-0.02, 0]]}}


@pytest.mark.parametrize("obj", [README_LEGS, TWO_LEGS], ids=["four-legs-offset-com", "two-legs"])
def test_pivoting_slide_matches_a_regularised_implicit_integration(obj):
    s = slider_from_blocks(obj, {"mu": 0.3})
    t0 = time.perf_counter()
    ours = slide(s, [0.5, 0.0], 10.0)
    assert time.perf_counter() - t0 < 30  # it used to run for ever; the real bound is MAX_EVALUATIONS
    assert ours._pivot is not None  # this case does pivot on a leg
    law = s.friction
    com, t = ind.simulate_regularised(law.points, law.weights, s.body.mass, s.body.inertia, 0.3, [0.5, 0.0], 10.0)
    c = s.body.com
    theta = com[2]
    centre = com[:2] - np.array([math.cos(theta) * c[0] - math.sin(theta) * c[1],
                                 math.sin(theta) * c[0] + math.cos(theta) * c[1]])
    centre += c  # the independent run starts with the COM at the origin, taptraj with the footprint centre
    assert np.hypot(*(ours.final_pose[:2] - centre)) < 1e-6
    assert ours.final_pose[2] == pytest.approx(theta, abs=3e-6)  # the smoothing's error, delta = 1e-6 m/s
    assert ours.stop_time == pytest.approx(t, abs=2e-5)


def test_pivot_about_a_heavy_leg_in_closed_form():
    """Two legs, 90 % of the load on the first: spinning about it, the body turns by
    omega^2 I_j / (2 mu M g w_2 d), I_j = I + M |r_j|^2 (moments about the pivot)."""
    d, M, mu, g = 0.04, 0.2, 0.3, 9.81
    w1 = 0.9
    # COM at the centre of pressure: x = (1 - w1) d from leg 1
    xc = (1 - w1) * d
    s = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": M, "inertia": 2e-4, "com": [xc, 0.0],
                            "support": {"kind": "points", "points": [[0.0, 0.0], [d, 0.0]], "weights": [w1, 1 - w1]}},
                           {"mu": mu})
    omega = 12.0
    rj = np.array([-xc, 0.0])  # leg 1 about the COM
    v = -omega * np.array([-rj[1], rj[0]])  # the pivot twist: leg 1 at rest
    r = slide(s, v, omega)
    Ij = 2e-4 + M * xc**2
    turn = omega**2 * Ij / (2 * mu * M * g * (1 - w1) * d)
    assert r.displacement[2] == pytest.approx(turn, rel=1e-9)
    assert np.hypot(*(r.final_pose[:2] - [0.0, 0.0])) < 1e-12  # leg 1 (the footprint centre) never moved
    assert r.stop_time == pytest.approx(omega * Ij / (mu * M * g * (1 - w1) * d), rel=1e-9)
    p = pivot_about(s, point_support_of(s), 0, 1.0)
    assert p.holds(omega) and p.holds(0.0)


def test_pivot_segment_is_continuous_and_dissipative():
    s = slider_from_blocks(README_LEGS, {"mu": 0.3})
    r = slide(s, [0.5, 0.0], 10.0)
    seg = r._pivot
    tr = r.sample(times=np.linspace(0, r.stop_time, 4001))
    jumps = np.abs(np.diff(tr.pose, axis=0)).max(axis=0)
    assert jumps[2] < 2e-3 and np.hypot(jumps[0], jumps[1]) < 1e-4  # no jump where the pivot takes over
    # kinetic energy never rises (the set-valued friction dissipates in both modes)
    b = s.body
    e = 0.5 * (b.mass * (tr.twist[:, 0] ** 2 + tr.twist[:, 1] ** 2) + b.inertia * tr.twist[:, 2] ** 2)
    assert np.all(np.diff(e) <= 1e-12 * e[0])
    # during the pivot, the leg's world position is still and the COM velocity is omega z x (com - leg)
    on = (tr.t > seg.t0) & (tr.t < seg.t_end)
    assert on.sum() > 100
    th = tr.pose[on, 2]
    com = tr.pose[on, :2] + np.column_stack([np.cos(th) * b.com[0] - np.sin(th) * b.com[1],
                                             np.sin(th) * b.com[0] + np.cos(th) * b.com[1]])
    leg = com + np.column_stack([np.cos(th) * seg.pivot.point[0] - np.sin(th) * seg.pivot.point[1],
                                 np.sin(th) * seg.pivot.point[0] + np.cos(th) * seg.pivot.point[1]])
    assert np.abs(leg - seg.centre).max() < 1e-12
    w = tr.twist[on, 2]
    np.testing.assert_allclose(tr.twist[on, :2], np.column_stack([-w * (com[:, 1] - seg.centre[1]),
                                                                  w * (com[:, 0] - seg.centre[0])]), atol=1e-12)


def test_breakaway_spin_solves_the_friction_limit():
    """|A + omega^2 B| = w at the breakaway spin: here |0.5 - 0.1 q| <= 0.3 for q = omega^2 in [2, 8]."""
    from taptraj.model.pivot import Pivot

    p = Pivot(0, np.zeros(2), 1.0, -1.0, np.array([0.5, 0.0]), np.array([-0.1, 0.0]), 0.3)
    assert p.holds(2.0) and not p.holds(0.0) and not p.holds(3.0)
    assert p.breakaway(2.0) == pytest.approx(math.sqrt(2.0), rel=1e-12)
    assert p.holds_on(2.0) and not p.holds_on(math.sqrt(2.0))


BREAKS_AWAY = [[0.025837197056161013, 0.035118182483538984], [-0.020792901087435346, -0.0033776329088018075],
               [0.0019780118837728704, -0.01669258507240449]]


def test_a_pivot_that_breaks_away_then_slides_on():
    """Leg 1 holds at 4 rad/s only thanks to the centripetal term: it breaks away at 3.33 rad/s and
    the slide goes on; the whole matches the regularised implicit integration (found by a search
    over random three-leg supports)."""
    s = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2, "inertia": 0.00042732422605102163,
                            "support": {"kind": "points", "points": BREAKS_AWAY}}, {"mu": 0.3})
    law = s.friction
    p = pivot_about(s, point_support_of(s), 1, 1.0)
    assert p.holds(4.0) and not p.holds(0.0) and p.breakaway(4.0) == pytest.approx(3.3313475153, rel=1e-9)
    om = 4.0
    rj = law.points[1]
    v = -om * np.array([-rj[1], rj[0]])  # starts on the pivot: leg 1 at rest
    ours = slide(s, v, om)
    assert ours._pivot is not None and ours._then is not None and ours._pivot.omega_end == pytest.approx(3.3313475153)
    com, t = ind.simulate_regularised(law.points, law.weights, s.body.mass, s.body.inertia, 0.3, v, om)
    assert np.hypot(*(ours.final_pose[:2] - com[:2])) < 5e-6  # (COM at the footprint centre here)
    assert ours.final_pose[2] == pytest.approx(com[2], abs=5e-5)
    assert ours.stop_time == pytest.approx(t, abs=5e-5)
    # sampled across the pivot, the breakaway and the rest: continuous, ending at the rest pose
    tr = ours.sample(times=np.linspace(0, ours.stop_time, 2001))
    np.testing.assert_allclose(tr.t, np.linspace(0, ours.stop_time, 2001))
    assert np.abs(np.diff(tr.pose, axis=0)).max() < 1e-3
    np.testing.assert_allclose(tr.pose[-1], ours.final_pose, atol=1e-12)
    after = tr.t > ours._pivot.t_end
    np.testing.assert_allclose(tr.pose[after], ours._then.sample(times=tr.t[after] - ours._pivot.t_end).pose)


@pytest.mark.parametrize("obj", [README_LEGS, TWO_LEGS], ids=["four-legs-offset-com", "two-legs"])
def test_the_pivot_starts_where_scipys_event_location_puts_it(obj):
    """taptraj.integrate's DOP853 ends the slide at the pivot event where scipy's solve_ivp (an
    independent code: its own step control, event search and interpolant) does. The step sizes
    agree to rounding (1e-11), which near the kink moves the event by 1e-9 relative."""
    from scipy.integrate import solve_ivp

    from taptraj.integrate import dop853
    from taptraj.model.pivot import pivot_event
    from taptraj.model.shapes import com_pose
    from taptraj.model.slide_rates import rate_in_u
    from taptraj.model.sliding import U_END

    s = slider_from_blocks(obj, {"mu": 0.3})
    v0, omega0, rtol = np.array([0.5, 0.0]), 10.0, 1e-10
    s0 = math.hypot(0.5, s.rho * omega0)
    com0 = com_pose(s.body, np.zeros(3))
    y0 = np.array([com0[0], com0[1], 0.0, v0[0] / s0, v0[1] / s0, s.rho * omega0 / s0, 0.0])
    L = s0**2 / (s.mu * s.g)
    atol = rtol * np.array([L, L, L / s.rho, 1, 1, 1, s0 / (s.mu * s.g)])
    event = pivot_event(s, s0, eps=100 * rtol)
    event.direction = -1.0

    def rate(u, y):
        return rate_in_u(u, y, s, s0)

    ref = solve_ivp(rate, (0.0, U_END), y0, method="DOP853", rtol=rtol, atol=atol, events=event, dense_output=True)
    ours = dop853(rate, 0.0, y0, U_END, rtol, atol, event=event)
    assert ref.status == 1 and ours.stopped  # both stopped at the pivot
    assert ours.t == pytest.approx(ref.t[-1], rel=1e-8) and abs(ours.steps - (len(ref.t) - 1)) <= 1
    np.testing.assert_allclose(ours.y, ref.y[:, -1], rtol=1e-8, atol=1e-8)  # m and unit-vector components
    u = np.linspace(0.0, ours.t, 7)
    np.testing.assert_allclose(ours.solution(u), ref.sol(u), rtol=1e-8, atol=1e-8)
