"""The inverse impact: how to strike a resting object so that it starts with a wanted twist.

The impulse must be ``P = M v0`` with moment ``r x P = I omega0``: its line of action runs along
v0 at signed distance ``d = I omega0 / |P|`` from the centre of mass, and the contact is where that
line enters the boundary (:func:`~taptraj.model.contact.line_entry`). There the impulse must lie in
the friction cone (:mod:`taptraj.model.friction_cone`); then the approach angle is found by a
bracketed root search on the forward model (:func:`~taptraj.model.impact.planar_impact`: the
impulse's direction depends on the angle only, its size grows linearly with speed, which fixes the
speed). Notation and frames as in :mod:`taptraj.model.impact`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taptraj import deadline
from taptraj.errors import InfeasibleError, SolveError
from taptraj.geometry import perp, wrap_angle
from taptraj.inverse.ratios import velocity_ratios, vertex_normals_for
from taptraj.model.contact import BoundaryPoint, ContactKind, line_entry
from taptraj.model.friction_cone import ANGLE_TOL, friction_cone
from taptraj.model.impact import ContactImpulse, Impact, ImpactMode, Striker, planar_impact, routh_impulse
from taptraj.model.impulse import contact_inverse_mass_nt, contact_matrix, impulse_twist
from taptraj.model.shapes import Body, com_world
from taptraj.roots import brentq


@dataclass(frozen=True, eq=False)
class InverseImpact:
    """How to strike a resting object so that it starts with a wanted twist.

    ``v0`` (2,) m/s and ``omega0`` rad/s the wanted twist; ``impulse`` (2,) N s the impulse that
    gives it; ``contact`` the boundary point struck (world); ``normal`` (2,) the contact normal
    into the object (for a flat face on a vertex, the face normal); ``approach`` (2,) the unit
    direction of the striker's velocity; ``incidence`` (rad) its angle from the normal, positive
    towards ``t = z x n``; ``speed`` (m/s) the striker speed at impact; ``kind`` (a
    :class:`~taptraj.model.contact.ContactKind`) ``edge`` (the
    striker's tip or face end on the object's boundary) or ``face`` (a vertex on the flat face);
    ``impact`` the forward model at that approach and speed (it reproduces ``impulse``).
    """

    v0: np.ndarray
    omega0: float
    impulse: np.ndarray
    contact: BoundaryPoint
    normal: np.ndarray
    approach: np.ndarray
    incidence: float
    speed: float
    kind: ContactKind
    impact: Impact

    @property
    def mode(self) -> ImpactMode:
        return self.impact.mode


class ImpactInfeasible(InfeasibleError):
    """No tap produces the wanted twist; ``nearest`` is the nearest producible (v0, omega0)."""

    def __init__(self, message: str, nearest: tuple[np.ndarray, float] | None):
        super().__init__(message)
        self.nearest = nearest


def inverse_impact(body: Body, pose, striker: Striker, v0, omega0: float,
                   incidence_guess: float | None = None) -> InverseImpact:
    """Contact point, approach direction and speed that start the object with ``(v0, omega0)``.

    Parameters
    ----------
    body : Body
        The object, at rest at footprint pose ``pose`` (x, y, theta).
    striker : Striker
    v0 : array_like, shape (2,)
        Wanted centre-of-mass velocity, world frame (m/s), not zero.
    omega0 : float
        Wanted angular velocity (rad/s).
    incidence_guess : float, optional
        An approach angle (rad from the normal) near the answer, e.g. from an earlier solve of a
        nearby twist: the root is then bracketed around it instead of searched on a grid (the
        grid remains the fallback).

    Returns
    -------
    InverseImpact

    Raises
    ------
    ImpactInfeasible
        If no tap gives that twist; the message and ``.nearest`` name the nearest that can.

    Notes
    -----
    The impulse must be ``P = M v0`` with moment ``r x P = I omega0``: its line of action runs
    along v0 at signed distance ``d = I omega0 / |P|`` from the centre of mass, and the contact
    is where that line enters the boundary. There the impulse must lie in the friction cone;
    then the approach angle is found by a bracketed root search on the forward model (the
    impulse's direction depends on the angle only; its size grows linearly with speed, which
    fixes the speed). Where several angles give the direction, the slowest strike is taken.
    """
    v0 = np.asarray(v0, dtype=float)
    speed0 = float(np.hypot(*v0))
    if speed0 == 0:
        raise InfeasibleError("a tap cannot start the object spinning without moving it (|v0| = 0)")
    M, I = body.mass, body.inertia
    P = M * v0
    e = v0 / speed0
    d = I * omega0 / float(np.hypot(*P))
    com = com_world(body, pose)
    hit = line_entry(body.footprint, pose, com - d * perp(e), e)
    ratio = omega0 / speed0
    if hit is None:
        _infeasible(body, pose, striker, v0, omega0,
                    f"its line of action passes {abs(d):.4g} m from the centre of mass, outside the object")
    if hit.vertex is not None and striker.flat:  # a face normal in the vertex's normal cone
        sol = _solve_vertex(body, pose, striker, hit, P)
        if sol is not None:
            return sol
    cone = friction_cone(body, pose, hit, striker.mu)
    normals = [hit.normal] if hit.normal_cone is None else list(hit.normal_cone)
    for n in normals:  # at a vertex a point striker may use either edge's normal
        cone = friction_cone(body, pose, hit, striker.mu, n)
        if cone.contains(math.atan2(e[1], e[0])):
            return _solve_edge(body, pose, striker, hit, n, P, v0, omega0, incidence_guess)
    angle = math.degrees(abs(wrap_angle(math.atan2(e[1], e[0]) - cone.normal_angle)))
    _infeasible(body, pose, striker, v0, omega0,
                f"ratio {ratio:+.4g} rad/m needs an impulse {angle:.2f} deg from the contact normal, "
                f"outside the friction cone ({math.degrees(striker.half_angle):.2f} deg, "
                f"striker mu = {striker.mu:g})")


def unit_impulse(K, incidence: float, striker: Striker) -> ContactImpulse:
    """The contact impulse for a unit-speed striker approaching at ``incidence`` from the normal."""
    return routh_impulse(K, [math.cos(incidence), math.sin(incidence)], striker.mu, striker.restitution)


def _solve_edge(body, pose, striker, hit, n, P, v0, omega0, guess=None) -> InverseImpact:
    """Approach angle and speed at a contact with a fixed normal (root search in the angle)."""
    t = perp(n)
    r = hit.point - com_world(body, pose)
    K = contact_matrix(contact_inverse_mass_nt(body.mass, body.inertia, r, n, striker.mass))
    target = math.atan2(P @ t, P @ n)  # the impulse's angle from the normal, in the cone
    gamma = striker.half_angle
    if striker.mu == 0 or abs(target) >= gamma - ANGLE_TOL:
        beta = _edge_of_sliding(K, striker, math.copysign(1.0, target)) if striker.mu > 0 else 0.0
        roots = [beta]
    else:
        def miss(b):
            q = unit_impulse(K, b, striker).impulse
            return math.atan2(q[1], q[0]) - target

        lim = math.pi / 2 * (1 - 1e-9)
        roots = [] if guess is None else _root_near(miss, guess, lim)
        grid = np.linspace(-lim, lim, 241) if not roots else []
        vals = [miss(b) for b in grid]
        for b0, b1, g0, g1 in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
            if g0 == 0:
                roots.append(b0)
            elif g0 * g1 < 0:
                roots.append(brentq(miss, b0, b1, xtol=1e-15, rtol=4 * np.finfo(float).eps))
        if not roots:
            raise SolveError(f"no approach angle gives an impulse {math.degrees(target):.4f} deg "
                             "from the normal")
    best = None
    for beta in roots:
        size = float(np.hypot(*unit_impulse(K, beta, striker).impulse))
        speed = float(np.hypot(*P)) / size
        if best is None or speed < best[1]:
            best = (beta, speed)
    beta, speed = best
    h = math.cos(beta) * n + math.sin(beta) * t
    imp = planar_impact(body.mass, body.inertia, r, n, speed * h, striker)
    return InverseImpact(np.asarray(v0, float), float(omega0), P, hit, n, h, beta, speed, ContactKind.EDGE, imp)


def _root_near(miss, guess: float, lim: float) -> list[float]:
    """A root of ``miss`` bracketed in a small, growing interval around ``guess`` ([] if none)."""
    for width in (1e-4, 1e-3, 1e-2):
        lo, hi = max(guess - width, -lim), min(guess + width, lim)
        g_lo, g_hi = miss(lo), miss(hi)
        if g_lo == 0:
            return [lo]
        if g_lo * g_hi < 0:
            return [brentq(miss, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps)]
    return []


def _edge_of_sliding(K, striker: Striker, sign: float) -> float:
    """The least oblique approach angle whose impact slides one way throughout (the impulse on
    the cone edge ``sign``), by bisection on the mode."""
    def on_edge(b):
        q = unit_impulse(K, b, striker)
        return q.mode is ImpactMode.SLIDING and q.impulse[1] * sign > 0

    lo, hi = 0.0, sign * math.pi / 2 * (1 - 1e-12)
    if on_edge(lo):
        return lo
    for _ in range(80):
        mid = (lo + hi) / 2
        if on_edge(mid):
            hi = mid
        else:
            lo = mid
    return hi


def _solve_vertex(body, pose, striker, hit, P) -> InverseImpact | None:
    """A flat face on a vertex: the face normal (= approach) that sends the impulse along P."""
    r = hit.point - com_world(body, pose)
    direction = math.atan2(P[1], P[0])
    best = None
    for h_angle in vertex_normals_for(body, r, hit.normal_cone, striker, direction):
        h = np.array([math.cos(h_angle), math.sin(h_angle)])
        unit = planar_impact(body.mass, body.inertia, r, h, h, striker)
        speed = float(np.hypot(*P) / np.hypot(*unit.impulse))
        if best is None or speed < best[1]:
            best = (h, speed)
    if best is None:
        return None
    h, speed = best
    imp = planar_impact(body.mass, body.inertia, r, h, speed * h, striker)
    vx, vy, omega = impulse_twist(body.mass, body.inertia, r, P)
    return InverseImpact(np.array([vx, vy]), float(omega), P, hit, h, h, 0.0, speed, ContactKind.FACE, imp)


def nearest_twist(body: Body, pose, striker: Striker, v0, omega0: float,
                  inset: float = 1e-9) -> tuple[np.ndarray, float] | None:
    """The producible twist nearest to ``(v0, omega0)`` at the same speed |v0|.

    Distance is measured in the speed norm ``|dv|^2 + rho^2 domega^2``. The same direction with
    the ratio clipped to the producible set is tried first; if that direction cannot be
    produced at all, nearby directions are searched. A clipped ratio is moved ``inset`` (a
    fraction of its interval's width) inside: the very ends of a polygon edge's interval are
    its vertices, where a strike is ill-defined. None if nothing is producible.
    """
    v0 = np.asarray(v0, dtype=float)
    speed = float(np.hypot(*v0))
    psi = math.atan2(v0[1], v0[0])
    ratio = omega0 / speed
    rho2 = body.rho2

    def best_at(a):  # (clipped a hair inside: the ends of an edge's interval are its vertices)
        deadline.check("the search for the nearest producible twist")
        q = velocity_ratios(body, pose, striker, a).nearest(ratio, inset=inset)
        if q is None:
            return math.inf, None
        dv = 2 * (1 - math.cos(a - psi))
        return dv + rho2 * (q - ratio) ** 2, q

    _, q = best_at(psi)
    if q is not None:
        return v0.copy(), q * speed
    step = 2 * math.pi / 720
    grid = psi + step * np.arange(-359, 361)
    costs = [best_at(a) for a in grid]
    i = int(np.argmin([c for c, _ in costs]))
    if costs[i][1] is None:
        return None
    best = (costs[i][0], float(grid[i]), costs[i][1])
    # refine by bisection towards psi, between the best grid direction and its infeasible neighbour
    ok, bad = float(grid[i]), float(grid[i] - step if grid[i] > psi else grid[i] + step)
    if best_at(bad)[1] is None:
        for _ in range(40):
            mid = (ok + bad) / 2
            if best_at(mid)[1] is None:
                bad = mid
            else:
                ok = mid
        c, q = best_at(ok)
        best = min(best, (c, ok, q))
    _, a, q = best
    return speed * np.array([math.cos(a), math.sin(a)]), q * speed


def _infeasible(body, pose, striker, v0, omega0, why: str):
    near = nearest_twist(body, pose, striker, v0, omega0)
    v = np.asarray(v0, float)
    msg = (f"no tap gives v0 = ({v[0]:+.4g}, {v[1]:+.4g}) m/s with omega0 = {omega0:+.4g} rad/s: {why}")
    if near is None:
        msg += "; no direction can be produced"
    else:
        nv, nw = near
        msg += f"; nearest producible: v0 = ({nv[0]:+.4g}, {nv[1]:+.4g}) m/s, omega0 = {nw:+.4g} rad/s"
    raise ImpactInfeasible(msg, near)
