"""Geometry of the configuration plane (paper §3.1-3.2): tap fans with device limits, convex
regions, and rays cast through them with error ellipses.

The plane. At every policy step the plane's x axis is the world line from the object's current
position to the goal's, x (m) the distance along it from the current position and theta (rad)
the heading (:class:`~taptraj.geometry.Plane`). The goal is then ``G = (d, alpha)``: its distance and the heading
change (wrapped to [-pi, pi)). Re-orienting the plane at every step absorbs any sideways error
of the previous tap. A goal straight above the current pose (d = 0, a pure rotation) has no
line: the plane then runs along the object's body x axis, and since a pure rotation lies
outside every cone the planners answer with an away-and-back pair of taps.

Taps. By the scaling law (§3.1) one tap's displacements from a state z are rays
``z + lam * u``, ``u = (sign, sign * slope)``: ``sign = +1`` pushes along +x, ``-1`` along -x, and
the slope dtheta/dx lies in the wedge of the reachable cone (:mod:`taptraj.planners.cones`);
``lam = |dx|`` is the tap's length. The device's speed range bounds it on every ray: at a fixed
strike geometry (a fixed slope) the displacement scales with the striker speed squared, so
``lam`` lies in ``[(v_min / q)^2, (v_max / q)^2]`` with ``q`` the striker speed (m/s) a 1 m tap
of that slope needs. A :class:`Fan` holds rays sampled across each wedge, inset from its edges.

Regions. A :class:`Region` is a union of convex pieces ``{z : A z <= b}``. The one-tap set of a
fan is the union of its sectors (between neighbouring rays, with the tighter of the two rays'
length bounds: an inner approximation), and its backprojection at G, the states from which one
tap reaches G, is ``{y : G - y in the one-tap set}`` (the paper's reflected cone, §3.1).

Error ellipses. A tap of displacement ``D = (dx, dtheta)`` lands within the ellipse of
semi-axes ``(e_x |dx|, e_t |dtheta|)`` about its nominal rest point
(:class:`~taptraj.problem.ErrorModel`). The ellipse lies in the half-plane ``a.z <= b`` iff
``a.centre + h_a(D) <= b`` with the support ``h_a(D) = sqrt((a_x e_x dx)^2 + (a_t e_t dtheta)^2)``.
Along a ray ``D = lam u`` the nominal point and the ellipse both scale with ``lam``, so every
half-plane bounds ``lam`` linearly: casting a ray through a region is closed form (:func:`cast`),
which makes choosing a subgoal one vectorised pass over the fan's rays.

Metric. Distances in the plane are measured in ``(x, rho theta)``, rho the gyration radius, so
that both components are lengths (m).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from taptraj.geometry import clip_halfplane, polygon_area, signed_area

#: a row that every point satisfies (0 . z <= 1), used to pad pieces to one row count
_PAD_B = 1.0
#: convex sectors per wedge of a fan's one-tap set
SECTORS = 8


# --------------------------------------------------------------------------- regions
@dataclass(frozen=True)
class Region:
    """A union of convex pieces ``{z : A[j] z <= b[j]}``: ``A`` (p, m, 2), ``b`` (p, m); pieces
    with fewer rows are padded with ``0 . z <= 1``."""

    A: np.ndarray
    b: np.ndarray

    @classmethod
    def empty(cls) -> "Region":
        return cls(np.zeros((0, 1, 2)), np.zeros((0, 1)))

    @classmethod
    def of(cls, pieces: list[tuple[np.ndarray, np.ndarray]]) -> "Region":
        """From a list of ``(A (m, 2), b (m,))`` pieces."""
        if not pieces:
            return cls.empty()
        m = max(len(b) for _, b in pieces)
        A = np.zeros((len(pieces), m, 2))
        b = np.full((len(pieces), m), _PAD_B)
        for j, (a, c) in enumerate(pieces):
            A[j, : len(c)] = a
            b[j, : len(c)] = c
        return cls(A, b)

    @classmethod
    def polygon(cls, vertices) -> "Region":
        """The convex polygon with these vertices (either orientation), one piece."""
        v = np.asarray(vertices, float)
        e = np.roll(v, -1, axis=0) - v
        n = np.column_stack([e[:, 1], -e[:, 0]]) * (1.0 if signed_area(v) > 0 else -1.0)  # outward normals
        keep = np.hypot(n[:, 0], n[:, 1]) > 0
        n, v = n[keep], v[keep]
        return cls(n[None], np.sum(n * v, axis=1)[None])

    @property
    def pieces(self) -> int:
        return len(self.b)

    def __or__(self, other: "Region") -> "Region":
        m = max(self.b.shape[1], other.b.shape[1])
        return Region(np.concatenate([_pad_A(self.A, m), _pad_A(other.A, m)]),
                      np.concatenate([_pad_b(self.b, m), _pad_b(other.b, m)]))

    def __and__(self, other: "Region") -> "Region":
        """Piecewise intersection: every piece of ``self`` with every piece of ``other``."""
        p, q = self.pieces, other.pieces
        A = np.concatenate([np.repeat(self.A, q, axis=0), np.tile(other.A, (p, 1, 1))], axis=1)
        b = np.concatenate([np.repeat(self.b, q, axis=0), np.tile(other.b, (p, 1))], axis=1)
        return Region(A, b)

    def reflected(self, goal) -> "Region":
        """``{y : goal - y in self}`` (a backprojection)."""
        g = np.asarray(goal, float)
        return Region(-self.A, self.b - self.A @ g)

    def mirrored(self, about_x: float = 0.0) -> "Region":
        """The region reflected in the vertical line x = ``about_x``."""
        A = self.A * np.array([-1.0, 1.0])
        return Region(A, self.b - 2 * about_x * self.A[..., 0])

    def shifted(self, offset) -> "Region":
        """The region moved by ``offset`` (2,)."""
        return Region(self.A, self.b + self.A @ np.asarray(offset, float))

    def piece(self, j: int) -> "Region":
        return Region(self.A[j : j + 1], self.b[j : j + 1])

    def slack(self, z) -> np.ndarray:
        """``b - A z`` per piece and row, (p, m): all >= 0 in a piece that holds z."""
        return self.b - self.A @ np.asarray(z, float)

    def contains(self, z, tol: float = 1e-12) -> bool:
        """Whether some piece holds ``z`` (rows scaled to unit normals, ``tol`` in their units)."""
        if not self.pieces:
            return False
        norm = np.maximum(np.hypot(self.A[..., 0], self.A[..., 1]), 1e-300)
        return bool(np.any(np.all(self.slack(z) / norm >= -tol, axis=1)))

    def polygons(self, window) -> list[np.ndarray]:
        """Each non-empty piece clipped to ``window`` = (x_min, x_max, t_min, t_max): vertices (k, 2)."""
        x0, x1, t0, t1 = window
        box = np.array([[x0, t0], [x1, t0], [x1, t1], [x0, t1]], float)
        out = []
        for A, b in zip(self.A, self.b):
            poly = box
            for a, c in zip(A, b):
                if a[0] == 0 and a[1] == 0:
                    continue
                poly = clip_halfplane(poly, a, c)
                if len(poly) < 3:
                    break
            if len(poly) >= 3 and polygon_area(poly) > 0:
                out.append(poly)
        return out


def _pad_A(A, m):
    return np.concatenate([A, np.zeros((len(A), m - A.shape[1], 2))], axis=1)


def _pad_b(b, m):
    return np.concatenate([b, np.full((len(b), m - b.shape[1]), _PAD_B)], axis=1)


# --------------------------------------------------------------------------- fans of taps
@dataclass(frozen=True)
class Fan:
    """Rays of the taps one state can make, in its configuration plane.

    Ray i pushes along ``sign[i]`` times the plane's x axis with ``slope[i]`` = dtheta/dx (rad/m):
    its displacements are ``lam * (sign, sign * slope)`` for ``lam`` (the tap's length, m) in
    ``[length_min[i], length_max[i]]`` (the device's speed range). ``turn`` = ``sign * slope`` is
    the rotation per unit length (rad/m). Rays of one sign are sorted by slope and span the
    wedge's slopes inset from its edges. ``ratio`` (rad/m) and ``incidence`` (rad) are the
    velocity ratio omega0/|v0| and the approach angle of each ray's strike, where known (else NaN).
    """

    sign: np.ndarray
    slope: np.ndarray
    length_min: np.ndarray
    length_max: np.ndarray
    ratio: np.ndarray
    incidence: np.ndarray

    @property
    def directions(self) -> np.ndarray:
        """(n, 2): ``(sign, sign * slope)`` per ray."""
        return np.column_stack([self.sign, self.sign * self.slope])

    @property
    def turn(self) -> np.ndarray:
        return self.sign * self.slope

    def rays(self, sign: int) -> np.ndarray:
        return np.nonzero(self.sign == sign)[0]

    def sectors(self, sign: int | None = None) -> Region:
        """The one-tap set (displacements from the apex) as convex sectors, ``SECTORS`` per wedge:
        each spans a run of neighbouring rays with the tightest of their length bounds (an inner
        approximation that keeps the device's per-slope speed limits)."""
        if sign is None:
            return self._sectors
        pieces = []
        idx = self.rays(sign)
        if not len(idx):  # no tap of this sign (e.g. a fan whose every ray of it the device cannot fire)
            return Region.empty()
        cuts = np.unique(np.linspace(0, len(idx) - 1, SECTORS + 1).round().astype(int))
        for a, b in zip(cuts[:-1], cuts[1:]):
            run = idx[a : b + 1]
            lo, hi = float(self.length_min[run].max()), float(self.length_max[run].min())
            if hi > lo:
                pieces.append(wedge_rows(sign, self.slope[run[0]], self.slope[run[-1]], lo, hi))
        return Region.of(pieces)

    @cached_property
    def _sectors(self) -> Region:
        return self.sectors(1) | self.sectors(-1)

    def wedge(self, sign: int) -> Region:
        """The whole wedge of one sign as one convex piece, with the length bounds that hold on
        all its rays (an inner approximation)."""
        idx = self.rays(sign)
        if not len(idx):
            return Region.empty()
        lo, hi = float(self.length_min[idx].max()), float(self.length_max[idx].min())
        if not hi > lo:
            return Region.empty()
        return Region.of([wedge_rows(sign, self.slope[idx[0]], self.slope[idx[-1]], lo, hi)])

    def backprojection(self, goal, coarse: bool = False) -> Region:
        """The states from which one tap reaches ``goal`` (x, theta): the sectors reflected at it,
        or with ``coarse`` the two wedges (one convex piece each, the length bounds that hold on
        all their rays), in which a whole error ellipse can fit."""
        region = (self.wedge(1) | self.wedge(-1)) if coarse else self.sectors()
        return region.reflected(goal)

    @property
    def longest(self) -> float:
        return float(self.length_max.max()) if len(self.length_max) else 0.0

    def subset(self, idx) -> "Fan":
        return Fan(*(np.asarray(getattr(self, f))[idx] for f in
                     ("sign", "slope", "length_min", "length_max", "ratio", "incidence")))


def wedge_rows(sign: int, slope_lo: float, slope_hi: float, length_lo: float, length_hi: float):
    """Rows ``(A, b)`` of the displacements ``lam (sign, sign s)``, s in [slope_lo, slope_hi] and
    lam in [length_lo, length_hi]: sign * x within the lengths, theta between the slopes' lines."""
    s = float(sign)
    A = np.array([[-s, 0.0], [s, 0.0], [-s * slope_hi, s], [s * slope_lo, -s]])
    b = np.array([-length_lo, length_hi, 0.0, 0.0])
    return A, b


# --------------------------------------------------------------------------- rays
def support(A: np.ndarray, dirs: np.ndarray, errors) -> np.ndarray:
    """``h_a(u)``: the support of the error ellipse of the tap ``u`` in the direction of each row
    ``a``; ``A`` (..., m, 2), ``dirs`` (n, 2) -> (n, ..., m). ``errors`` = (e_x, e_t) or None (0)."""
    shape = (len(dirs),) + A.shape[:-1]
    if errors is None:
        return np.zeros(shape)
    ex, et = errors
    u = dirs.reshape((len(dirs),) + (1,) * (A.ndim - 1) + (2,))
    return np.sqrt((A[..., 0] * ex * u[..., 0]) ** 2 + (A[..., 1] * et * u[..., 1]) ** 2)


def cast(origin, dirs: np.ndarray, region: Region, length_min, length_max, errors=None):
    """Feasible lengths along rays ``origin + lam * dirs[i]`` through each piece of ``region``.

    With ``errors`` = (e_x, e_t) the tap's whole error ellipse (semi-axes ``lam (e_x |u_x|, e_t
    |u_t|)`` about the landing point) must lie in the piece.

    Returns
    -------
    lo, hi : ndarray, shape (n, p)
        The interval of ``lam`` per ray and piece, within ``[length_min, length_max]`` (n,);
        empty where ``lo > hi``.
    """
    dirs = np.asarray(dirs, float)
    n, p = len(dirs), region.pieces
    lo = np.broadcast_to(np.asarray(length_min, float)[:, None], (n, p)).copy()
    hi = np.broadcast_to(np.asarray(length_max, float)[:, None], (n, p)).copy()
    if not p:
        return lo, hi
    c = np.einsum("pmk,nk->npm", region.A, dirs) + support(region.A, dirs, errors)  # lam * c <= r
    r = region.slack(origin)[None, :, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        q = r / c
    up = np.where(c > 0, q, np.inf)
    down = np.where(c < 0, q, -np.inf)
    blocked = np.any((c == 0) & (r < 0), axis=2)
    lo = np.maximum(lo, down.max(axis=2))
    hi = np.minimum(hi, up.min(axis=2))
    lo[blocked] = np.inf
    return lo, hi


@dataclass(frozen=True)
class RayChoice:
    """The point chosen on ray ``ray`` in piece ``piece`` at length ``length`` (m): ``point`` (2,)."""

    ray: int
    piece: int
    length: float
    point: np.ndarray
    distance: float  # from the reference, in the (x, rho theta) metric (m)


def merge(lo: np.ndarray, hi: np.ndarray):
    """Per ray, the union of its pieces' intervals as disjoint blocks: arrays (n, p) holding each
    block at one position (``lo <= hi``) and empty intervals (``inf``, ``-inf``) elsewhere."""
    n, p = lo.shape
    valid = (lo <= hi) & np.isfinite(lo)
    L = np.where(valid, lo, np.inf)
    order = np.argsort(L, axis=1)
    L = np.take_along_axis(L, order, axis=1)
    H = np.take_along_axis(np.where(valid, hi, -np.inf), order, axis=1)
    valid = np.isfinite(L)
    run = np.maximum.accumulate(H, axis=1)
    scale = np.where(np.isfinite(run), np.abs(run), 0.0)
    starts = valid.copy()
    starts[:, 1:] &= L[:, 1:] > run[:, :-1] + 1e-12 * scale[:, :-1]  # a gap before it
    last = valid.copy()
    last[:, :-1] &= starts[:, 1:] | ~valid[:, 1:]
    block_lo = np.where(starts, L, np.inf)
    block_hi = np.full((n, p), -np.inf)
    block_hi[starts] = run[last]  # row-major: the k-th start of a row pairs with its k-th end
    return block_lo, block_hi


def nearest(origin, dirs, lo, hi, rho: float, reference=None, inset: float = 0.0) -> RayChoice | None:
    """The feasible point nearest ``reference`` (default ``origin``) in the (x, rho theta) metric.

    ``lo``, ``hi`` (n, p) are the rays' feasible intervals per piece (:func:`cast`); they are
    merged per ray (:func:`merge`) and each block shrunk to ``[lo (1 + inset), hi (1 - inset)]``
    (kept off its ends) before the nearest point is taken. ``piece`` of the result is a piece
    whose interval holds it. None if nothing is left.
    """
    origin = np.asarray(origin, float)
    dirs = np.asarray(dirs, float)
    a, b = merge(lo, hi)
    a, b = a * (1 + inset), b * (1 - inset)
    ok = (a <= b) & np.isfinite(a)
    if not np.any(ok):
        return None
    w = np.array([1.0, rho * rho])
    ref = origin if reference is None else np.asarray(reference, float)
    if reference is None:
        lam = a
    else:
        uu = (dirs * dirs) @ w  # |u|^2 in the metric, (n,)
        lam = np.clip(((dirs * (ref - origin)) @ w / uu)[:, None], a, b)
    lam = np.where(ok, lam, 0.0)
    off = lam[..., None] * dirs[:, None, :] + (origin - ref)
    dist = np.where(ok, np.sqrt((off**2) @ w), np.inf)
    i, j = np.unravel_index(int(np.argmin(dist)), dist.shape)
    length = float(lam[i, j])
    holds = np.nonzero((lo[i] <= length * (1 + 1e-12)) & (length <= hi[i] * (1 + 1e-12)))[0]
    return RayChoice(int(i), int(holds[0]) if len(holds) else -1, length, origin + length * dirs[i],
                     float(dist[i, j]))


def fit_lengths(centre, dirs: np.ndarray, region: Region, errors) -> np.ndarray:
    """For each ray direction u, the longest tap ``lam u`` whose error ellipse about ``centre``
    stays inside the (one-piece) ``region``: ``min_a (b - a.centre) / h_a(u)``; (n,), 0 where the
    centre is outside, inf where no row bounds it."""
    r = region.slack(centre)[0]  # (m,)
    h = support(region.A[0], np.asarray(dirs, float), errors)  # (n, m)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(h > 0, r[None, :] / h, np.where(r[None, :] >= 0, np.inf, 0.0))
    return np.maximum(q.min(axis=1), 0.0)


def ellipse_margin(region: Region, piece: int, centre, semi_axes, rho: float) -> float:
    """Clearance (m, in the (x, rho theta) metric) between the ellipse of ``semi_axes`` (m, rad)
    about ``centre`` and the boundary of one piece: negative if the ellipse pokes out."""
    A, b = region.A[piece], region.b[piece]
    real = np.hypot(A[:, 0], A[:, 1]) > 0
    A, b = A[real], b[real]
    h = np.sqrt((A[:, 0] * semi_axes[0]) ** 2 + (A[:, 1] * semi_axes[1]) ** 2)
    dual = np.hypot(A[:, 0], A[:, 1] / rho)  # the row's norm in the dual of (x, rho theta)
    return float(np.min((b - A @ np.asarray(centre, float) - h) / dual))


def ellipse_polygon(centre, semi_axes, n: int = 32) -> np.ndarray:
    """The ellipse about ``centre`` (2,) with ``semi_axes`` as a polygon (n, 2) (for drawing)."""
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.asarray(centre, float) + np.column_stack([semi_axes[0] * np.cos(a), semi_axes[1] * np.sin(a)])
