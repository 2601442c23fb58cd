"""The one-tap reachable set of a convex polygon, at any heading, from the impact model per edge.

A polygon's reachable set depends on its heading relative to the push. Work in the body frame:
a tap whose impulse points along body angle ``rel`` (rad) gives the centre of mass a velocity
along it (v0 = P / M) and a velocity ratio ``omega0 / |v0| = (r x P_hat) / rho^2`` for the contact
point ``r`` (from the centre of mass); the impulse must lie in the friction cone at the contact
(paper §2.2). Along one edge the ratio is linear in the contact position, so each edge whose
friction cone holds ``rel`` contributes one interval of ratios; the reachable set at ``rel`` is
the union over edges (:meth:`PolygonReach.intervals`, vectorised over ``rel``, nothing sampled).

The contacts modelled. A flat striker face meeting an edge at a point of the edge, kept
``VERTEX_CLEARANCE`` of the edge's length away from both of its vertices, and impulses kept
``CONE_INSET`` of the friction cone's half-angle inside the cone. Vertex contacts are left out
on purpose: at a vertex the face's normal is free, but every such tap has one ratio per push
direction (a ray of zero width), and the outcome jumps as the face slips off the vertex to either
edge (the flush rule of :mod:`taptraj.model.contact`); a planner that needs them is one device
placement error away from a different tap. With the clearance and the inset, a re-aimed tap a
little off its plan still strikes the same edge within its cone.

Near-flush strikes are left out too (a flat face only). The striker approaches at its incidence
``beta`` from the edge's normal (the inverse impact's root), and its face lies across its travel,
so at ``beta = 0`` the face is flush with the edge and the impulse acts at the middle of the
overlap; a heading error of the device either side of flush makes one *end* of the face touch
first, half the face's width away (on the square of ``square_positioning.yaml``: a tap planned to
move it 1.2 mm without turning it turns it by -0.57 or +0.57 deg with a 0.01 deg error either way). Every tap keeps ``|beta| >=``
:data:`FLUSH_CLEARANCE`: then a heading error smaller than that leaves the same end on the same
point. The band of push angles it excludes at a contact is ``(a(-c), a(c))``, ``a(beta)`` the
impulse's angle from the normal for a strike at ``beta`` (Routh's impulse, monotone there),
tabulated along each edge (:data:`_FLUSH_NODES` contacts) once per slider and striker.

Slopes. By the scaling law a tap's slide grows with the speed squared along a fixed path, so
each (``rel``, ratio) is a ray of displacements; its rotation per distance travelled (``turn``,
rad/m) is taken from the equivalent disk's slide table (:func:`~taptraj.inverse.sliding.inverse_solver`),
a function of the ratio alone. That is the approximation of this module: the polygon's own slide
turns it by a slightly different amount and drifts a little sideways (measured in
``tests/test_polygon_reach.py``: within 2% in turn on the square, about 1% at worst);
the planners' commands then come from the polygon's own inverse and slide
(:meth:`~taptraj.planners.tapmodel.TapModel.command`), and the next tap takes out what is left.

Lengths. The device's speed range bounds every tap's length; :attr:`PolygonReach.length_min` and
``length_max`` (m) come from inverse impacts of taps across every edge (the slowest and the
fastest strike per unit travel among them) and are checked again on the actual command.

An outer test (:func:`one_tap_excluded`): the same sets with the NLP's contacts (edges clear of
their vertices by :data:`OUTER_CLEARANCE` only, the whole friction cone), every push angle within
:data:`DRIFT_ALLOWANCE` of the direction to the goal, and turns :data:`TURN_ALLOWANCE` times the
turn map's, say when no single tap can reach a goal; the NLP's fewest-taps search starts above
that count (a one-tap NLP that cannot succeed runs to IPOPT's cap: 6 to 12 s of CPU on a polygon).

Everything here depends on the slider and the striker only (not on where the object is): the
planners keep one per value of both (:func:`polygon_reach`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from taptraj.errors import InfeasibleError
from taptraj.geometry import edge_normals, wrap_angle
from taptraj.inverse.impact import inverse_impact
from taptraj.inverse.sliding import inverse_solver
from taptraj.model.device import TappingDevice
from taptraj.model.friction_cone import in_cone
from taptraj.model.impact import routh_impulse
from taptraj.model.impulse import contact_inverse_mass_nt, contact_matrix
from taptraj.model.shapes import Polygon
from taptraj.model.slider import Slider, ValueCache

#: fraction of each edge kept clear of contact at both of its vertices
VERTEX_CLEARANCE = 0.1
#: fraction of the friction cone's half-angle kept clear at both of its edges
CONE_INSET = 0.1
#: the least angle (rad) between a flat face's approach and the struck edge's normal: three times the
#: device heading scatter of the noisy worlds (``problems/*_noisy_world.yaml``: 1 deg, 1-sigma)
FLUSH_CLEARANCE = math.radians(3.0)
#: how far outside the flush band (a fraction of its half-width) the fan's rays keep (:meth:`PolygonReach.rays`)
FLUSH_DEPTH = 0.25
#: contacts along each edge at which the flush band is tabulated
_FLUSH_NODES = 33
#: velocity-ratio samples of the turn map (twist directions atan(rho k) evenly spaced)
_TURN_NODES = 401

#: the outer test's fraction of each edge kept clear of its vertices (the NLP's contacts:
#: :data:`taptraj.nlp.transcription.EDGE_INSET`)
OUTER_CLEARANCE = 0.02
#: the outer test's allowance on the slide's sideways drift: the angle between a tap's impulse and
#: its centre of mass's travel to rest (sampled: up to 0.6 deg on the square, 1.9 on the pentagon,
#: 4.9 on the 2:1 rectangle; ``tests/test_polygon_reach.py``)
DRIFT_ALLOWANCE = math.radians(10.0)
#: the outer test's factor on the turn map (sampled: the polygon's own turn is 0.83 to 1.21 times
#: the map's on the rectangle, within 6% on the square and the pentagon)
TURN_ALLOWANCE = 1.3

_REACHES = ValueCache(8)
_OUTER = ValueCache(8)


@dataclass(frozen=True, eq=False)
class PolygonReach:
    """What one tap can do to a polygon, in its body frame (see the module docstring).

    ``ends`` (k, 2, 2): each edge's contact segment (clearance applied), as its two end points
    from the centre of mass (m, body frame); ``normal`` (k,) the edges' inward normal angles
    (rad, body frame); ``half_angle`` (rad) the friction cone's, inset; ``rho2`` = I / M (m^2);
    ``ratio_grid``, ``turn_grid`` (n,) the turn map (rad/m against rad/m, increasing);
    ``length_min``, ``length_max`` (m) the tap lengths the device's speed range allows;
    ``flush`` (k, 2, m) the band of impulse angles from each edge's normal (rad; low, high) that a
    strike within :data:`FLUSH_CLEARANCE` of flush gives, at ``m`` contacts evenly along its
    contact segment (None: no band, a point striker).
    """

    ends: np.ndarray
    normal: np.ndarray
    half_angle: float
    rho2: float
    ratio_grid: np.ndarray
    turn_grid: np.ndarray
    length_min: float
    length_max: float
    flush: np.ndarray | None = None

    @property
    def edges(self) -> int:
        return len(self.normal)

    def end_ratios(self, rel) -> tuple[np.ndarray, np.ndarray]:
        """The ratios (n, k) (rad/m) of a push along body angle ``rel`` (n,) (rad) at the two ends of
        each edge's contact segment (``r x e / rho^2``; along the segment the ratio is linear)."""
        rel = np.atleast_1d(np.asarray(rel, float))
        e = np.stack([np.cos(rel), np.sin(rel)], axis=-1)  # (n, 2)
        a, b = self.ends[:, 0], self.ends[:, 1]  # (k, 2)
        ra = (a[None, :, 0] * e[:, None, 1] - a[None, :, 1] * e[:, None, 0]) / self.rho2
        rb = (b[None, :, 0] * e[:, None, 1] - b[None, :, 1] * e[:, None, 0]) / self.rho2
        return ra, rb

    def intervals(self, rel, masked: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Ratio intervals per push angle and edge: ``lo``, ``hi`` (n, k) (rad/m), NaN where the
        edge's (inset) friction cone does not hold body angle ``rel`` (n,) (rad) (every edge's
        interval, cone or not, with ``masked=False``)."""
        rel = np.atleast_1d(np.asarray(rel, float))
        ra, rb = self.end_ratios(rel)
        inside = in_cone(rel[:, None], self.normal[None, :], self.half_angle if masked else np.inf, tol=0.0)
        lo = np.where(inside, np.minimum(ra, rb), np.nan)
        hi = np.where(inside, np.maximum(ra, rb), np.nan)
        return lo, hi

    def fractions(self, rel, ratio) -> np.ndarray:
        """Per push angle and edge (n, k, 5): how far body angle ``rel`` (n,) (rad) is inside the
        edge's (inset) friction cone from its one side and from its other, as fractions of the
        half-angle, how far ``ratio`` (n,) (rad/m) is above the low end of the edge's interval
        and below its high end, as fractions of its width, and how far the push is outside the
        flush band at its contact, as a fraction of the band's half-width (:meth:`outside_flush`;
        each negative outside; the interval of every edge, its cone holding ``rel`` or not). Each
        is linear in ``rel`` near the cone (the last piecewise: either side of the band)."""
        rel = np.atleast_1d(np.asarray(rel, float))
        ratio = np.broadcast_to(np.asarray(ratio, float), rel.shape)
        ra, rb = self.end_ratios(rel)
        lo, hi = np.minimum(ra, rb), np.maximum(ra, rb)
        width = np.maximum(hi - lo, 1e-300)
        along = (ratio[:, None] - lo) / width
        off = wrap_angle(rel[:, None] - self.normal[None, :])
        s = np.where(ra <= rb, along, 1 - along)  # the contact's place along the segment, from its first end
        return np.stack([1 + off / self.half_angle, 1 - off / self.half_angle, along, 1 - along,
                         self.outside_flush(off, s)], axis=-1)

    def outside_flush(self, off, s) -> np.ndarray:
        """How far (n, k) impulse angles ``off`` (n, k) (rad from each edge's normal) are outside
        the flush band at the contact a fraction ``s`` (n, k) along each edge's contact segment
        (from its first end), in units of the band's half-width (1 without a band)."""
        if self.flush is None:
            return np.ones_like(off)
        m = self.flush.shape[-1]
        x = np.clip(s, 0.0, 1.0) * (m - 1)
        i = np.clip(np.floor(x).astype(int), 0, m - 2)
        w = (x - i)[..., None]
        k = np.broadcast_to(np.arange(self.edges)[None, :], off.shape)
        band = self.flush[k, :, i] * (1 - w) + self.flush[k, :, i + 1] * w  # (n, k, 2)
        centre = band.mean(axis=-1)
        half = np.maximum(np.abs(band[..., 1] - band[..., 0]) / 2, 1e-12)
        return np.abs(off - centre) / half - 1.0

    def slack(self, rel, ratio) -> np.ndarray:
        """How far inside the reachable set the tap (``rel``, ``ratio``) is: the largest, over the
        edges, of the smallest of its :meth:`fractions`; ``-inf`` outside every edge's cone.
        Broadcasts (n,)."""
        f = self.fractions(rel, ratio)
        s = np.where(f[..., :2].min(axis=-1) < 0, -np.inf, f.min(axis=-1))
        return s.max(axis=1)

    def turn(self, ratio) -> np.ndarray:
        """Rotation per distance (rad/m) of a tap of velocity ratio ``ratio`` (rad/m)."""
        return np.interp(ratio, self.ratio_grid, self.turn_grid)

    def ratio_for(self, turn) -> np.ndarray:
        """The velocity ratio (rad/m) whose tap turns ``turn`` (rad/m) per distance; NaN beyond
        the map's range (no tap turns that much per distance)."""
        turn = np.asarray(turn, float)
        r = np.interp(turn, self.turn_grid, self.ratio_grid)
        return np.where((turn < self.turn_grid[0]) | (turn > self.turn_grid[-1]), np.nan, r)

    def rays(self, per_edge: int = 9, angles: int = 7, inset: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
        """A fan of taps over every edge: ``rel`` (m,) body push angles (``angles`` across each
        edge's cone) and ``ratio`` (m,) (``per_edge`` across its interval, ``inset`` of its width
        clear of the ends), those in or near the flush band left out (:data:`FLUSH_DEPTH`)."""
        rels, ratios, edge = [], [], []
        for i in range(self.edges):
            for f in np.linspace(-1 + inset, 1 - inset, angles):
                rel = self.normal[i] + f * self.half_angle
                lo, hi = self.intervals([rel])
                if np.isnan(lo[0, i]):
                    continue
                pad = inset * (hi[0, i] - lo[0, i])
                for q in np.linspace(lo[0, i] + pad, hi[0, i] - pad, per_edge):
                    rels.append(rel)
                    ratios.append(q)
                    edge.append(i)
        rels, ratios = np.array(rels), np.array(ratios)
        if self.flush is None or not len(rels):
            return rels, ratios
        # off the flush band at the ray's own edge, with room to spare
        clear = self.fractions(rels, ratios)[np.arange(len(rels)), edge, 4] >= FLUSH_DEPTH
        return rels[clear], ratios[clear]


def polygon_reach(slider: Slider, device: TappingDevice) -> PolygonReach:
    """The :class:`PolygonReach` of ``slider`` struck by ``device`` (kept by their value)."""
    return _REACHES.get((slider.key, device), lambda: _build(slider, device))


def one_tap_excluded(slider: Slider, device: TappingDevice, start, goal, tolerance) -> bool:
    """Whether no single tap can take the polygon from footprint pose ``start`` to within
    ``tolerance`` (position m, heading rad) of ``goal`` (world frame): the heading the goal needs
    per distance, at its least, beyond :data:`TURN_ALLOWANCE` times the most any edge's outer set
    turns at push angles within :data:`DRIFT_ALLOWANCE` of the goal's direction (module
    docstring). False means only "not excluded"."""
    from taptraj.model.shapes import com_pose

    reach = _OUTER.get((slider.key, device), lambda: _build(slider, device, OUTER_CLEARANCE, 0.0))
    c, g = com_pose(slider.body, np.asarray(start, float)), com_pose(slider.body, np.asarray(goal, float))
    d = g[:2] - c[:2]
    tol_p, tol_h = tolerance
    rot = float(g[2] - c[2])
    need = max(abs(rot) - tol_h, 0.0) / (math.hypot(d[0], d[1]) + tol_p)
    if need == 0.0:
        return False
    rel = math.atan2(d[1], d[0]) - c[2] + np.linspace(-DRIFT_ALLOWANCE, DRIFT_ALLOWANCE, 41)
    lo, hi = reach.intervals(rel)
    if np.all(np.isnan(lo)):
        return True  # (no edge's cone holds a push near the goal's direction)
    ratio = np.nanmax(hi) if rot > 0 else np.nanmin(lo)
    most = abs(float(reach.turn(ratio))) if np.sign(float(reach.turn(ratio))) == np.sign(rot) else 0.0
    return bool(need > TURN_ALLOWANCE * most)


def _build(slider: Slider, device: TappingDevice, clearance: float = VERTEX_CLEARANCE,
           inset: float = CONE_INSET) -> PolygonReach:
    body = slider.body
    fp = body.footprint
    if not isinstance(fp, Polygon):
        raise InfeasibleError("the reachable set of a polygon needs a polygonal footprint")
    v = np.asarray(fp.vertices, float) - np.asarray(body.com, float)  # from the centre of mass
    w = np.roll(v, -1, axis=0)
    c = clearance
    ends = np.stack([v + c * (w - v), w - c * (w - v)], axis=1)
    inward = -edge_normals(fp.vertices)
    normal = np.arctan2(inward[:, 1], inward[:, 0])
    rho2 = body.rho2
    rho = math.sqrt(rho2)
    table = inverse_solver(slider).table
    phi = np.linspace(-math.pi / 2, math.pi / 2, _TURN_NODES)[1:-1]
    ratio = np.tan(phi) / rho
    turn = np.empty_like(ratio)
    for j, k in enumerate(ratio):
        f, _ = table.final((1.0, 0.0), float(k))
        turn[j] = f[2] / math.hypot(f[0], f[1])
    planned = clearance == VERTEX_CLEARANCE and inset == CONE_INSET  # the planners' set (else the outer test's)
    flush = _flush_bands(slider, device, ends, inward) if planned and device.striker.flat else None
    reach = PolygonReach(ends, normal, (1 - inset) * device.striker.half_angle, rho2, ratio, turn, 0.0, math.inf,
                         flush)
    return _with_lengths(reach, slider, device) if planned else reach


def _flush_bands(slider: Slider, device: TappingDevice, ends, inward) -> np.ndarray:
    """The flush bands (k, 2, :data:`_FLUSH_NODES`) of :class:`PolygonReach`: the impulse's angle from
    each edge's normal (rad) for strikes at -/+ :data:`FLUSH_CLEARANCE` from it, at contacts evenly
    along the edge's contact segment (``ends`` from the centre of mass, ``inward`` unit normals)."""
    body, striker = slider.body, device.striker
    out = np.empty((len(ends), 2, _FLUSH_NODES))
    c = FLUSH_CLEARANCE
    for k, ((a, b), n) in enumerate(zip(ends, inward)):
        for j, s in enumerate(np.linspace(0.0, 1.0, _FLUSH_NODES)):
            K = contact_matrix(contact_inverse_mass_nt(body.mass, body.inertia, a + s * (b - a), n, striker.mass))
            ang = [math.atan2(*routh_impulse(K, [math.cos(beta), math.sin(beta)], striker.mu,
                                             striker.restitution).impulse[::-1]) for beta in (-c, c)]
            out[k, :, j] = sorted(ang)
    return out


def _with_lengths(reach: PolygonReach, slider: Slider, device: TappingDevice) -> PolygonReach:
    """``reach`` with the tap lengths of the device's speed range, from the inverse impacts of a
    fan of taps over every edge (unit travel per (m/s)^2 of |v0| from the equivalent disk)."""
    table = inverse_solver(slider).table
    per_speed2 = []
    for rel, k in zip(*reach.rays(per_edge=3, angles=3, inset=0.0)):
        e = np.array([math.cos(rel), math.sin(rel)])
        try:
            q = inverse_impact(slider.body, np.zeros(3), device.striker, e, float(k)).speed  # striker speed per |v0|
        except InfeasibleError:
            continue
        f, _ = table.final(e, float(k))
        per_speed2.append(math.hypot(f[0], f[1]) / q**2)  # travel per striker speed^2
    if not per_speed2:
        raise InfeasibleError("no tap of the striker on any edge of the polygon is possible")
    lmin = device.speed_min**2 * max(per_speed2)
    lmax = device.speed_max**2 * min(per_speed2)
    return replace(reach, length_min=float(lmin), length_max=float(lmax))
