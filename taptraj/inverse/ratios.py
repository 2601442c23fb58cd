"""The velocity ratios one tap can produce: which spins per speed a strike along a direction can give.

The friction cone constrains only the impulse's *direction*; velocities scale with its size, so
what one tap can produce at a contact is a set of translational directions with their velocity
ratios ``omega0 / |v0|`` (rad/m). For a line of action at signed distance ``d`` from the centre of
mass (``d = r x P_hat``) the ratio is ``d / rho^2``, ``rho^2 = I / M``. Notation and frames as in
:mod:`taptraj.model.impact`; the cone itself is :mod:`taptraj.model.friction_cone`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taptraj.geometry import angle_of, edge_normals, rotation, to_world, wrap_angle
from taptraj.model.friction_cone import disk_ratio_limit, in_cone, velocity_ratio
from taptraj.model.impact import Striker, planar_impact
from taptraj.model.shapes import Body, Disk, com_world
from taptraj.roots import brentq


@dataclass(frozen=True)
class RatioSet:
    """The velocity ratios omega0/|v0| (rad/m) one tap can give along one world direction.

    ``direction`` (rad) is the world angle of v0; ``intervals`` sorted, disjoint closed
    intervals (lo, hi) (a single producible ratio is an interval of zero width).
    """

    direction: float
    intervals: tuple[tuple[float, float], ...]

    @property
    def empty(self) -> bool:
        return not self.intervals

    @property
    def bounds(self) -> tuple[float, float]:
        """Smallest and largest producible ratio (rad/m); ValueError if none."""
        if self.empty:
            raise ValueError(f"no impulse along {self.direction:.4f} rad can be produced")
        return self.intervals[0][0], self.intervals[-1][1]

    def contains(self, ratio: float, tol: float = 1e-9) -> bool:
        return any(lo - tol <= ratio <= hi + tol for lo, hi in self.intervals)

    def nearest(self, ratio: float, inset: float = 0.0) -> float | None:
        """The producible ratio nearest to ``ratio`` (None if the set is empty); a clipped value
        is moved ``inset`` (a fraction of the interval's width) inside it."""
        best = None
        for lo, hi in self.intervals:
            pad = inset * (hi - lo)
            q = min(max(ratio, lo + pad), hi - pad)
            if best is None or abs(q - ratio) < abs(best - ratio):
                best = q
        return best


def velocity_ratios(body: Body, pose, striker: Striker, direction: float) -> RatioSet:
    """Velocity ratios one tap can produce with v0 along world angle ``direction`` (rad).

    The impulse's line of action enters the object at a boundary point; the impulse must lie
    in the friction cone there (paper §2.2). Disks: the analytic range (every normal passes
    through the centre; see :func:`disk_ratio_limit`), shifted by an offset centre of mass.
    Polygons: a boundary search over the edges, exact because the ratio is linear in the
    contact position along an edge: each edge whose cone holds the direction contributes the
    interval between its end points' ratios; a flat striker adds, at each vertex, the ratios
    of the face normals in the vertex's normal cone whose impact sends the impulse along the
    direction (a point striker cannot choose a normal at a vertex).
    """
    e = np.array([math.cos(direction), math.sin(direction)])
    rho2 = body.rho2
    com = com_world(body, pose) - np.asarray(pose[:2], float)  # centre of mass from the footprint centre
    fp = body.footprint
    gamma = striker.half_angle
    if isinstance(fp, Disk):  # every normal through the centre; an offset centre of mass shifts the range
        limit = disk_ratio_limit(fp.radius, rho2, striker.mu)
        shift = velocity_ratio(-com, e, rho2)
        return RatioSet(direction, ((shift - limit, shift + limit),))
    R = rotation(pose[2])
    v = np.array([to_world(pose, q) for q in np.asarray(fp.vertices, float)]) - com_world(body, pose)
    k = len(v)
    inward = -edge_normals(fp.vertices)
    pieces = []
    for i in range(k):
        a, b = v[i], v[(i + 1) % k]
        n_in = R @ inward[i]
        if in_cone(direction, angle_of(n_in), gamma):
            ra, rb = velocity_ratio(a, e, rho2), velocity_ratio(b, e, rho2)
            pieces.append((min(ra, rb), max(ra, rb)))
    if striker.flat:
        for j in range(k):
            cone = (R @ inward[(j - 1) % k], R @ inward[j])
            for _ in vertex_normals_for(body, v[j], cone, striker, direction):
                q = velocity_ratio(v[j], e, rho2)
                pieces.append((q, q))
    return RatioSet(direction, _merge(pieces, 1e-12 * max(1.0, fp.size / rho2)))


def _merge(pieces, tol):
    out: list[list[float]] = []
    for lo, hi in sorted(pieces):
        if out and lo <= out[-1][1] + tol:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return tuple((a, b) for a, b in out)


def vertex_normals_for(body: Body, r, cone, striker: Striker, direction: float, n: int = 48) -> list[float]:
    """Face-normal angles h in a vertex's normal cone whose head-on impact (velocity along h)
    sends the impulse along world angle ``direction``."""
    a0 = math.atan2(cone[0][1], cone[0][0])
    width = wrap_angle(math.atan2(cone[1][1], cone[1][0]) - a0)
    if width <= 1e-9:
        return []

    def miss(frac):
        h = a0 + frac * width
        u = np.array([math.cos(h), math.sin(h)])
        P = planar_impact(body.mass, body.inertia, r, u, u, striker).impulse
        return wrap_angle(math.atan2(P[1], P[0]) - direction)

    eps = 1e-9
    grid = np.linspace(eps, 1 - eps, n)
    vals = [miss(f) for f in grid]
    roots = []
    for f0, f1, g0, g1 in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if g0 == 0:
            roots.append(a0 + f0 * width)
        elif g0 * g1 < 0 and abs(g0 - g1) < math.pi:  # a crossing, not the +-pi wrap
            roots.append(a0 + brentq(miss, f0, f1, xtol=1e-15) * width)
    return roots
