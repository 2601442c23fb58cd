"""The multi-tap chain of a polygon (paper §3.2.3) in its full configuration space (x, y, theta).

A polygon's reachable set turns with it (:mod:`taptraj.inverse.polygon_reach`), so the disk's
chain, one cone per step in one plane (:mod:`taptraj.planners.multitap`), does not describe
every state. Here the chain is a sequence of centre-of-mass poses ``c_0 = goal, c_1, ..., c_n``
(:func:`~taptraj.model.shapes.com_pose`), and **cone i** is the set of poses ``z`` from which

(a) the tap aimed at ``c_{i-1}`` is feasible: its push angle in the friction cone of the edge it
    strikes, its velocity ratio in that edge's interval (:meth:`~taptraj.inverse.polygon_reach.PolygonReach.fractions`)
    and its length in the device's range (:func:`tap_constraints`), and
(b) that tap's error ellipse about ``c_{i-1}`` lies in cone ``i - 1``: for ``i = 1`` the whole
    ellipse in the tolerance (with the centre of mass's offset turned by the heading error); for
    ``i >= 2`` the next tap's constraints, from anywhere in the ellipse, still hold.

The approximation (b, ``i >= 2``): the next tap's constraints are **linearised in the pose
error** ``delta`` about ``c_{i-1}`` (the tap re-aimed from where the object really is, on the
edge the nominal tap strikes), ``g(c + delta) ~ g(c) + J delta`` with ``J`` by central
differences, so their worst case over the ellipse with semi-axis vectors ``a_k`` is
``g - sqrt(sum_k (J a_k)^2)`` (:func:`worst_case`), as the disk NLP's margins do. It is first order
in the ellipse's size; ``tests/test_polygon_chain.py`` checks it against re-aimed taps from
sampled errors. The ellipse (:class:`~taptraj.problem.ErrorModel`, at its confidence) has
semi-axes ``translation * lam`` along the tap's travel, ``lateral * lam`` across it and
``rotation * |lam turn|`` in heading. What the chain does not do: size an ellipse from the
*re-aimed* tap that lands it (a tap from ``c_i + delta`` is a little longer or shorter than the
nominal one); the closed loop's feedback takes the difference out.

Building the chain (:class:`PolygonChain`): backwards from the goal, the candidates for ``c_i``
are the taps of the fan over every edge (:meth:`~taptraj.inverse.polygon_reach.PolygonReach.rays`)
ending at ``c_{i-1}``, at lengths on a geometric grid, whose own tap keeps a slack ``DEPTH`` (room
for the ellipse of the tap that will land on it) and satisfies (b), the next tap also checked
exactly at points of the ellipse's boundary (and its linearisation's second-order part at most
``NONLINEAR`` of the first-order part there). If the start's own tap reaches one of them (cone
``i + 1`` holds the start) the chain takes the one of most clearance and ends; else the one the
start's tap comes nearest to reaching (its constraint of least slack, a rotation per distance
beyond the turn map graded by how far). So each link is chosen to end the chain soonest: taking
the candidate nearest the start in (x, y, rho theta) instead spends the translation first and
leaves rotations no short tap can make (nominal plans of 6 to 7 taps on the shipped polygons,
against 2 to 3 this way: ``bench/bench_polygons.py``).

The policy (§3.2.3, :meth:`PolygonChain.step`): in cone i (the lowest that holds the pose), tap to
``c_{i-1}`` (expected i taps), unless entering a cone below ``i - 1`` takes fewer; else enter:
the tap from the pose, on the same fan, that lands with its whole (linearised) ellipse in the
lowest cone it can reach, the shortest such tap (expected ``1 + i``). A tap's ``margin`` (m): how far, in the (x, y, rho theta) metric, its ellipse could
still move before the linearised constraint nearest to failing fails (for the last tap, the
tolerance's clearance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taptraj.geometry import wrap_angle
from taptraj.inverse.polygon_reach import PolygonReach
from taptraj.model.shapes import Body, com_pose, footprint_pose

#: slack a chain centre's own tap keeps (fraction of its edge's cone and interval): room for the
#: error ellipse of the tap that lands on it
DEPTH = 0.25
#: lengths per ray of the fan (chain building and entry)
LENGTHS = 40
#: the shortest tap the chain asks for, a fraction of the position tolerance (a shorter one does
#: nothing the tolerance would notice, and below about 30 um the inverse slide cannot verify it)
SHORTEST = 0.1
#: where the linearised next tap is checked exactly: unit-ellipse points, in and out of the position plane
BOUNDARY = np.array([[math.cos(a) * math.cos(b), math.sin(a) * math.cos(b), math.sin(b)]
                     for a in np.linspace(0, 2 * math.pi, 12, endpoint=False) for b in (0.0, 0.8)]
                    + [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
#: the largest second-order part of the next tap's constraints over the ellipse, a fraction of the linear part
NONLINEAR = 0.25
#: constraints per tap (:func:`tap_constraints`)
G = 7
#: central-difference steps of the linearisation: position (fraction of the object's size), heading (rad)
STEP_POSITION, STEP_HEADING = 1e-6, 1e-6


def tap_constraints(reach: PolygonReach, start, target, edge=None) -> tuple[np.ndarray, np.ndarray]:
    """The feasibility of the taps from centre-of-mass poses ``start`` (n, 3) to ``target`` ((3,) or
    (n, 3)), each nonnegative when it holds: ``g`` (n, G) = the push angle inside the edge's cone
    from either side, the ratio above and below the ends of its interval, the push outside the
    flush band (fractions, :meth:`PolygonReach.fractions`),
    the length above the device's shortest and below its longest (fractions of the length); and
    the edge (n,) each tap strikes (``edge``, or the edge of most slack when None). A rotation
    beyond the turn map's range counts as -1 on both ratio constraints."""
    start = np.atleast_2d(np.asarray(start, float))
    target = np.broadcast_to(np.asarray(target, float), start.shape)
    d = target[:, :2] - start[:, :2]
    dist = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300)
    rel = wrap_angle(np.arctan2(d[:, 1], d[:, 0]) - start[:, 2])
    ratio = reach.ratio_for(wrap_angle(target[:, 2] - start[:, 2]) / dist)
    beyond = ~np.isfinite(ratio)
    f = reach.fractions(rel, np.nan_to_num(ratio, nan=0.0))  # (n, k, 5)
    if edge is None:
        edge = np.argmax(np.where(f[..., :2].min(axis=-1) < 0, -np.inf, f.min(axis=-1)), axis=1)
    edge = np.broadcast_to(np.asarray(edge, int), (len(start),))
    g = np.empty((len(start), G))
    g[:, :5] = f[np.arange(len(start)), edge]
    g[beyond, 2:4] = -1.0
    g[:, 5] = 1.0 - reach.length_min / dist
    g[:, 6] = 1.0 - dist / reach.length_max
    return g, edge


def jacobian(reach: PolygonReach, start, target, edge, size: float) -> np.ndarray:
    """d g / d start (n, G, 3) of :func:`tap_constraints` (the edge held), by central differences."""
    start = np.atleast_2d(np.asarray(start, float))
    steps = (STEP_POSITION * size, STEP_POSITION * size, STEP_HEADING)
    out = np.empty((len(start), G, 3))
    for k, h in enumerate(steps):
        e = np.zeros(3)
        e[k] = h
        hi, _ = tap_constraints(reach, start + e, target, edge)
        lo, _ = tap_constraints(reach, start - e, target, edge)
        out[:, :, k] = (hi - lo) / (2 * h)
    return out


def semi_axes(start, target, errors) -> np.ndarray:
    """Semi-axis vectors (n, 3, 3) (m, m, rad; axis k is ``[:, k]``) of the error ellipses of the
    taps from ``start`` (n, 3) to ``target`` (centre-of-mass poses); ``errors`` = (translation,
    rotation, lateral) per unit travel and rotation, at the confidence."""
    start = np.atleast_2d(np.asarray(start, float))
    target = np.broadcast_to(np.asarray(target, float), start.shape)
    along, rot, lat = errors
    d = target[:, :2] - start[:, :2]
    lam = np.hypot(d[:, 0], d[:, 1])
    psi = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs(wrap_angle(target[:, 2] - start[:, 2]))
    a = np.zeros((len(start), 3, 3))
    a[:, 0, 0], a[:, 1, 0] = along * lam * np.cos(psi), along * lam * np.sin(psi)
    a[:, 0, 1], a[:, 1, 1] = -lat * lam * np.sin(psi), lat * lam * np.cos(psi)
    a[:, 2, 2] = rot * turn
    return a


def worst_case(g, jac, axes) -> np.ndarray:
    """The linearised worst case (n, G) over an ellipse of semi-axis vectors ``axes`` (n, 3, 3) of
    constraints ``g`` (n, G) with Jacobians ``jac`` (n, G, 3): ``g - |J a|`` summed in quadrature."""
    ja = np.einsum("nij,njk->nik", jac, axes)  # (n, G, axis)
    return g - np.sqrt(np.sum(ja**2, axis=-1))


@dataclass(frozen=True)
class ChainTap:
    """The tap the chain asks for: ``target`` (3,) the footprint pose it aims at, ``expected`` the
    taps to the goal from its start, ``cone`` the cone it starts in (aiming at that cone's
    predecessor's centre) or, with ``entry``, the cone it enters, ``margin`` (m) its ellipse's clearance (module docstring)."""

    target: np.ndarray
    expected: int
    cone: int
    entry: bool
    margin: float


class PolygonChain:
    """The chain of cones of one polygon problem (see the module docstring).

    Parameters
    ----------
    reach : PolygonReach
    body : Body
    start, goal : array (3,)
        Footprint poses (m, m, rad).
    tolerance : Tolerance
    errors : (float, float, float)
        Error ellipse per unit travel and rotation: translation, rotation, lateral (at the confidence).
    cones : int
        The most cones to build.
    inset : float
        Fraction of each edge's cone and interval the fan's rays keep clear.
    """

    def __init__(self, reach: PolygonReach, body: Body, start, goal, tolerance, errors, cones: int,
                 inset: float = 0.05):
        self.reach, self.body, self.tolerance = reach, body, tolerance
        self.errors = tuple(float(e) for e in errors)
        self.rho = math.sqrt(reach.rho2)
        self.shortest = max(reach.length_min, SHORTEST * tolerance.position)
        self.size = float(body.footprint.size)
        self.offset = float(np.hypot(*np.asarray(body.com, float)))  # centre of mass from the footprint centre
        self.rel, self.ratio = reach.rays(inset=inset)
        self.turn = reach.turn(self.ratio)
        self.centres = [com_pose(body, np.asarray(goal, float))]
        self.edges: list[int] = [-1]
        self.values: list[np.ndarray] = [np.zeros(G)]
        self.jacobians: list[np.ndarray] = [np.zeros((G, 3))]
        self._build(com_pose(body, np.asarray(start, float)), int(cones))

    @property
    def cones(self) -> int:
        return len(self.centres) - 1

    def centre(self, i: int) -> np.ndarray:
        """Cone i's centre as a footprint pose (3,)."""
        return footprint_pose(self.body, self.centres[i])

    # ------------------------------------------------------------------ membership
    def lands(self, i: int, start, target=None) -> np.ndarray:
        """The linearised worst case (n,) over the ellipses of the taps from ``start`` (n, 3) to
        ``target`` (default ``c_i``; centre-of-mass poses) of the taps from ``c_i`` onwards (b of the
        module docstring: nonnegative when cone i holds them), in metres of the
        (x, y, rho theta) metric for i >= 1; for i = 0 the tolerance's clearance (m)."""
        start = np.atleast_2d(np.asarray(start, float))
        target = self.centres[i] if target is None else target
        axes = semi_axes(start, target, self.errors)
        if i == 0:
            along, rot, lat = self.errors
            d = np.asarray(target, float)[None, :2] - start[:, :2]
            heading = rot * np.abs(wrap_angle(np.asarray(target, float)[2] - start[:, 2]))
            position = math.hypot(along, lat) * np.hypot(d[:, 0], d[:, 1]) + self.offset * heading
            return np.minimum(self.tolerance.position - position, self.rho * (self.tolerance.heading - heading))
        n = len(start)
        g = np.broadcast_to(self.values[i], (n, G))
        jac = np.broadcast_to(self.jacobians[i], (n, G, 3))
        return self._metres(worst_case(g, jac, axes), jac)

    def _metres(self, worst, jac) -> np.ndarray:
        """The smallest of each row's worst cases (n, G) turned into metres by its gradient's norm."""
        norm = np.sqrt(jac[..., 0] ** 2 + jac[..., 1] ** 2 + (jac[..., 2] / self.rho) ** 2)
        return np.min(worst / np.maximum(norm, 1e-12), axis=-1)

    def member(self, i: int, start) -> np.ndarray:
        """Whether cone i (i >= 1) holds the centre-of-mass poses ``start`` (n, 3): the tap to
        ``c_{i-1}`` feasible (a) and its ellipse in cone ``i - 1`` (b)."""
        start = np.atleast_2d(np.asarray(start, float))
        g, _ = tap_constraints(self.reach, start, self.centres[i - 1])
        long = self._distance(start, self.centres[i - 1], position=True) >= self.shortest
        return np.all(g >= 0, axis=1) & long & (self.lands(i - 1, start) >= 0)

    # ------------------------------------------------------------------ the fan
    def _fan(self, pose, lengths, backwards: bool) -> np.ndarray:
        """Centre-of-mass poses (rays, lengths, 3) one tap of the fan away from ``pose``: ending at
        it (``backwards``) or starting from it."""
        lam = np.asarray(lengths, float)[None, :]
        t = self.turn[:, None]
        if backwards:
            heading = pose[2] - lam * t
            psi = self.rel[:, None] + heading
            return np.stack(np.broadcast_arrays(pose[0] - lam * np.cos(psi), pose[1] - lam * np.sin(psi), heading),
                            axis=-1)
        psi = self.rel[:, None] + pose[2]
        return np.stack(np.broadcast_arrays(pose[0] + lam * np.cos(psi), pose[1] + lam * np.sin(psi),
                                            pose[2] + lam * t), axis=-1)

    def _lengths(self, top: float) -> np.ndarray:
        low = self.shortest * (1 + 1e-6)
        top = min(self.reach.length_max, top)
        return np.geomspace(low, max(top, 1.01 * low), LENGTHS)

    def _distance(self, a, b, position: bool = False) -> np.ndarray:
        """Distances (n,) from poses ``a`` (n, 3) to ``b`` (3,) in (x, y, rho theta), or in (x, y)."""
        d = np.atleast_2d(a) - np.asarray(b, float)
        if position:
            return np.hypot(d[:, 0], d[:, 1])
        return np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2 + (self.rho * wrap_angle(d[:, 2])) ** 2)

    # ------------------------------------------------------------------ building
    def _build(self, start, cones: int) -> None:
        for i in range(1, cones + 1):
            prev = self.centres[-1]
            top = 2.0 * float(self._distance(start, prev)[0]) + self.size
            cand = self._fan(prev, self._lengths(top), backwards=True).reshape(-1, 3)
            g, edge = tap_constraints(self.reach, cand, prev)
            ok = np.all(g[:, :5] >= DEPTH, axis=1) & np.all(g[:, 5:] >= 0, axis=1)
            ok[ok] = self.lands(i - 1, cand[ok], prev) >= 0
            if i >= 2:
                ok[ok] = self._holds(i - 1, cand[ok])
            if not np.any(ok):
                break
            idx = np.nonzero(ok)[0]
            val, _ = tap_constraints(self.reach, cand[idx], prev, edge[idx])
            jac = jacobian(self.reach, cand[idx], prev, edge[idx], self.size)
            reach = self._reaches(start, cand[idx], val, jac)
            if np.any(reach >= 0):  # the start's tap lands in one of them: the chain ends here
                j = int(np.argmax(reach))
            else:  # none: the one the start's tap comes nearest to reaching
                j = int(np.argmax(self._nearness(start, cand[idx])))
            c = cand[idx[j]]
            self.centres.append(c)
            self.edges.append(int(edge[idx[j]]))
            self.values.append(val[j])
            self.jacobians.append(jac[j])
            if self.member(i, start)[0]:
                break

    def _holds(self, i: int, start) -> np.ndarray:
        """Whether (n,) the linearisation of cone i (i >= 1) can be trusted over the ellipses of the
        taps from ``start`` (n, 3) to ``c_i``: at the ellipse's boundary points (:data:`BOUNDARY`)
        the next tap, re-aimed on its edge, is feasible evaluated exactly, and its constraints
        differ from their linearisation by at most :data:`NONLINEAR` of the linear term."""
        start = np.atleast_2d(np.asarray(start, float))
        d = np.einsum("nij,mj->nmi", semi_axes(start, self.centres[i], self.errors), BOUNDARY)
        pts = (self.centres[i] + d).reshape(-1, 3)
        g, _ = tap_constraints(self.reach, pts, self.centres[i - 1], np.full(len(pts), self.edges[i]))
        g = g.reshape(len(start), len(BOUNDARY), G)
        linear = d @ self.jacobians[i].T
        resid = np.abs(g - self.values[i] - linear).max(axis=(1, 2))
        return np.all(g >= 0, axis=(1, 2)) & (resid <= NONLINEAR * np.abs(linear).max(axis=(1, 2)) + 1e-9)

    def _nearness(self, start, cand) -> np.ndarray:
        """How near (n,) the tap from ``start`` (3,) to each of ``cand`` (n, 3) is to feasible: its
        constraint of least slack (:func:`tap_constraints`, negative outside), a rotation beyond the
        turn map's range graded by how far beyond (fractions of the map's range)."""
        z = np.broadcast_to(start, cand.shape)
        g, _ = tap_constraints(self.reach, z, cand)
        d = np.maximum(np.hypot(*(cand[:, :2] - start[:2]).T), 1e-300)
        turn = wrap_angle(cand[:, 2] - start[2]) / d
        lo, hi = self.reach.turn_grid[0], self.reach.turn_grid[-1]
        beyond = np.maximum(lo - turn, turn - hi) / (hi - lo)
        g[:, 2:4] = np.where(beyond[:, None] > 0, -beyond[:, None], g[:, 2:4])
        return g.min(axis=1)

    def _reaches(self, start, cand, val, jac) -> np.ndarray:
        """How well (n,) the tap from ``start`` (3,) to each candidate centre ``cand`` (n, 3) (its own
        tap's constraints ``val`` (n, G), Jacobians ``jac`` (n, G, 3)) lands: its linearised
        clearance (m) if the tap is feasible and long enough, else -inf."""
        z = np.broadcast_to(start, cand.shape)
        g, _ = tap_constraints(self.reach, z, cand)
        long = np.hypot(*(cand[:, :2] - start[:2]).T) >= self.shortest
        feasible = np.all(g >= 0, axis=1) & long
        out = np.full(len(cand), -np.inf)
        if np.any(feasible):
            out[feasible] = self._metres(worst_case(val[feasible], jac[feasible],
                                                    semi_axes(z[feasible], cand[feasible], self.errors)), jac[feasible])
        return out

    # ------------------------------------------------------------------ the policy
    def step(self, pose) -> ChainTap | None:
        """The chain's tap from footprint pose ``pose`` (None if no cone can be entered)."""
        z = com_pose(self.body, np.asarray(pose, float))
        for i in range(1, self.cones + 1):
            if self.member(i, z)[0]:
                inside = ChainTap(self.centre(i - 1), i, i, False, float(self.lands(i - 1, z)[0]))
                return (self._enter(z, i - 2) if i >= 3 else None) or inside
        return self._enter(z, self.cones)

    def _enter(self, z, cones: int) -> ChainTap | None:
        """The shortest tap from ``z`` whose linearised ellipse lands in the lowest of cones 1..``cones`` it can reach."""
        top = max(float(self._distance(c, z)[0]) for c in self.centres) + self.size
        cand = self._fan(z, self._lengths(top), backwards=False).reshape(-1, 3)
        ok0, _ = tap_constraints(self.reach, z[None].repeat(len(cand), 0), cand)
        feasible = np.all(ok0 >= 0, axis=1)
        for i in range(1, cones + 1):
            idx = np.nonzero(feasible)[0]
            if not len(idx):
                return None
            w = cand[idx]
            inside = self.member(i, w)
            if not np.any(inside):
                continue
            idx, w = idx[inside], w[inside]
            g, edge = tap_constraints(self.reach, w, self.centres[i - 1])
            jac = jacobian(self.reach, w, self.centres[i - 1], edge, self.size)
            margin = self._metres(worst_case(g, jac, semi_axes(np.broadcast_to(z, w.shape), w, self.errors)), jac)
            good = margin >= 0
            if not np.any(good):
                continue
            d = np.where(good, self._distance(w, z), np.inf)
            j = int(np.argmin(d))
            return ChainTap(footprint_pose(self.body, w[j]), 1 + i, i, True, float(margin[j]))
        return None
