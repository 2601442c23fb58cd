"""Objects whose centre of mass is off the footprint centre, against references that share no
code with the model: momentum balance about the contact, brute force over contacts, and the
independent simulator with its own tilted pressure. (Two one-line mutations once passed the
whole suite: the impact's contact offset taken from the footprint centre, and the sign of the
COM shift in the disk's velocity ratios; these tests fail for both.)"""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from taptraj.config import slider_from_blocks
from taptraj.model.device import Command, TappingDevice, first_contact
from taptraj.inverse.ratios import velocity_ratios
from taptraj.model.impact import impact_on_body, Striker
from taptraj.model.sliding import slide
from taptraj.planners.single_tap import TapPlanner

import independent as ind

MU = 0.3


def body_with_com(shape, com):
    obj = {"shape": "disk", "radius": 0.05} if shape == "disk" else {"shape": "square", "side": 0.08}
    return slider_from_blocks({**obj, "mass": 0.25, "com": list(com)}, {"mu": MU})


coms = st.tuples(st.floats(-0.012, 0.012), st.floats(-0.012, 0.012))


@settings(max_examples=40, deadline=None)
@given(shape=st.sampled_from(["disk", "square"]), com=coms, heading=st.floats(-math.pi, math.pi),
       aim=st.floats(-0.6, 0.6), tilt=st.floats(-0.6, 0.6), mass=st.sampled_from([math.inf, 0.05, 0.5]),
       mu=st.floats(0.0, 1.0), e=st.floats(0.0, 1.0), pose_theta=st.floats(-math.pi, math.pi))
def test_a_tap_conserves_angular_momentum_about_the_contact(shape, com, heading, aim, tilt, mass, mu, e, pose_theta):
    """The impulse acts at the contact point, so the object's angular momentum about that point
    stays zero: I omega + M (c - p) x v = 0, with c the true centre of mass."""
    s = body_with_com(shape, com)
    pose = np.array([0.1, -0.05, pose_theta])
    h = np.array([math.cos(heading + tilt), math.sin(heading + tilt)])
    side = np.array([-h[1], h[0]])
    start = pose[:2] - 0.2 * h + aim * s.body.footprint.size * side  # aimed across the object
    device = TappingDevice(Striker(mass, mu, e))
    cmd = Command(np.array([*start, heading + tilt]), 0.7)
    contact = first_contact(s, device, cmd, pose)  # what simulate_command does, without the slide
    imp = impact_on_body(s.body, pose, contact.point, contact.normal, cmd.velocity, device.striker)
    c = pose[:2] + np.array([[math.cos(pose[2]), -math.sin(pose[2])], [math.sin(pose[2]), math.cos(pose[2])]]) @ s.body.com
    p = contact.point
    v, w = imp.object_velocity, imp.object_omega
    M, I = s.body.mass, s.body.inertia
    L = I * w + M * ((c - p)[0] * v[1] - (c - p)[1] * v[0])
    assert abs(L) <= 1e-12 * M * np.hypot(*v) * s.body.footprint.size + 1e-18
    np.testing.assert_allclose(M * v, imp.impulse, rtol=1e-12, atol=1e-15)
    # the striker loses at least the kinetic energy the object gains (no energy from nowhere)
    ke = 0.5 * (M * v @ v + I * w * w)
    u0, u1 = imp.striker_velocity_before, imp.striker_velocity_after
    if math.isfinite(mass):
        assert ke <= 0.5 * mass * (u0 @ u0 - u1 @ u1) * (1 + 1e-9)


@pytest.mark.parametrize("com", [(0.01, 0.0), (0.0, -0.008), (-0.006, 0.009)])
@pytest.mark.parametrize("psi", [0.0, 0.7, -2.0])
@pytest.mark.parametrize("heading", [0.0, 1.1])
def test_disk_velocity_ratios_by_brute_force_over_contacts(com, psi, heading):
    """Every boundary point whose friction cone holds the direction e gives the ratio
    ((p - c) x e) / rho^2; the producible set is their range."""
    s = body_with_com("disk", com)
    striker = Striker(math.inf, 0.4, 0.5)
    pose = np.array([0.3, 0.2, heading])
    rs = velocity_ratios(s.body, pose, striker, psi)
    e = np.array([math.cos(psi), math.sin(psi)])
    a = np.linspace(0, 2 * math.pi, 200001)
    R = 0.05
    p = pose[:2] + R * np.column_stack([np.cos(a), np.sin(a)])
    n_in = -np.column_stack([np.cos(a), np.sin(a)])
    inside = n_in @ e >= math.cos(math.atan(0.4))
    rot = np.array([[math.cos(heading), -math.sin(heading)], [math.sin(heading), math.cos(heading)]])
    c = pose[:2] + rot @ np.asarray(com)
    d = (p[inside, 0] - c[0]) * e[1] - (p[inside, 1] - c[1]) * e[0]
    rho2 = s.body.inertia / s.body.mass
    lo, hi = rs.bounds
    tol = 2 * (a[1] - a[0]) * R / rho2  # the sampling of the boundary (the COM shift is ~1000 times larger)
    assert lo == pytest.approx(d.min() / rho2, abs=tol)
    assert hi == pytest.approx(d.max() / rho2, abs=tol)


def tilted_disk_grid(radius, com):
    pts, wts = ind.disk_grid(radius)
    return pts - np.asarray(com), ind.tilted(pts, wts, com)


@pytest.mark.parametrize("com,v0,w0", [((0.008, 0.0), (0.4, 0.1), 12.0), ((-0.005, 0.007), (-0.2, 0.35), -20.0)])
def test_offset_com_slide_matches_the_independent_simulator(com, v0, w0):
    s = body_with_com("disk", com)
    ours = slide(s, v0, w0)
    pts, wts = tilted_disk_grid(0.05, com)
    pose, t = ind.simulate(pts, wts, s.body.mass, s.body.inertia, MU, v0, w0)
    rot = np.array([[math.cos(pose[2]), -math.sin(pose[2])], [math.sin(pose[2]), math.cos(pose[2])]])
    centre = pose[:2] + np.asarray(com) - rot @ np.asarray(com)  # started with the footprint centre at 0
    d = np.hypot(*ours.displacement[:2])
    assert np.hypot(*(ours.final_pose[:2] - centre)) < 2e-4 * d  # taptraj's 2304-point quadrature vs 9216
    assert ours.final_pose[2] == pytest.approx(pose[2], rel=2e-4)
    assert ours.stop_time == pytest.approx(t, rel=2e-4)


def test_planned_tap_on_an_offset_com_disk_lands_in_the_independent_simulator():
    """Plan a tap (inverse slide, inverse impact), then check its twist with the independent
    slide and its impulse with momentum: nothing here is taptraj checking itself."""
    com = (0.006, -0.004)
    s = body_with_com("disk", com)
    device = TappingDevice(Striker(0.3, 0.5, 0.4))
    plan = TapPlanner(s, device).plan([0.012, 0.004, 0.06])
    imp = plan.outcome.impact
    pts, wts = tilted_disk_grid(0.05, com)
    pose, _ = ind.simulate(pts, wts, s.body.mass, s.body.inertia, MU, imp.object_velocity, imp.object_omega)
    rot = np.array([[math.cos(pose[2]), -math.sin(pose[2])], [math.sin(pose[2]), math.cos(pose[2])]])
    centre = pose[:2] + np.asarray(com) - rot @ np.asarray(com)
    assert np.hypot(*(centre - plan.goal_pose[:2])) < 2e-4 * 0.0127
    assert pose[2] == pytest.approx(plan.goal_pose[2], rel=2e-4)
    c = np.asarray(com)
    p = plan.outcome.contact.point
    v, w = imp.object_velocity, imp.object_omega
    L = s.body.inertia * w + s.body.mass * ((c - p)[0] * v[1] - (c - p)[1] * v[0])
    assert abs(L) < 1e-13


@settings(max_examples=30, deadline=None)
@given(com=coms, theta=st.floats(-math.pi, math.pi), vx=st.floats(-1, 1), vy=st.floats(-1, 1), omega=st.floats(-20, 20))
def test_the_com_twist_is_the_rate_of_the_com_pose(com, theta, vx, vy, omega):
    """A body moving with the footprint centre's twist (vx, vy, omega): its centre of mass (by
    com_pose, which knows no twists) moves at com_twist's velocity (central differences), and
    footprint_twist undoes it."""
    from taptraj.model.shapes import com_pose, com_twist, footprint_twist

    body = body_with_com("disk", com).body
    h = 1e-6
    pose = lambda t: np.array([0.1 + vx * t, -0.2 + vy * t, theta + omega * t])  # noqa: E731
    rate = (com_pose(body, pose(h)) - com_pose(body, pose(-h))) / (2 * h)
    tw = com_twist([vx, vy, omega], theta, body.com)
    assert np.allclose(tw, rate, atol=1e-7)
    assert np.allclose(footprint_twist(tw, theta, body.com), [vx, vy, omega], atol=1e-15)
