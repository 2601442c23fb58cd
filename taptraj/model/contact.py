"""Contact geometry on a footprint: where a line, a ray or a moving flat face first touches it.

Frames and conventions (shared with :mod:`taptraj.model.impact` and :mod:`taptraj.model.device`):

* The footprint is placed at a pose ``(x, y, theta)``: its centre and heading in the world.
  Every point and direction passed in or returned is **world frame** (m, unit vectors).
* Normals returned point **into** the object: the direction in which a contact impulse pushes.
* A line ``origin + lam * direction`` meets a convex footprint in one segment
  ``[lam_enter, lam_exit]``; the entry point is where an impulse along ``direction`` can act.
* At a polygon vertex the normal is not unique: the inward normals of the two edges that meet
  there bound its **normal cone**; :class:`BoundaryPoint` carries both.
* Ties are decided with a tolerance of ``TOL * size`` (size = the footprint's circumradius).

The flush rule (a modelling choice). When a flat striker face lies flush with a polygon edge
the two touch along a segment, and rigid-body theory does not say where on it the impulse
acts: any point of the overlap (any distribution along it) is consistent. taptraj takes the
middle of the overlap (:class:`FaceContact` kind ``line``). Outcomes are discontinuous there: a
heading a hair either side of flush makes one end of the overlap touch first. For the square of
``problems/square_tap.yaml`` struck with its 20 mm face centred on an edge at 0.3 m/s, flush
gives a rotation of 0 while headings 1e-9 rad either side give -0.206 and +0.206 rad; the
flush result lies between the two (``tests/test_single_tap.py::test_flush_flat_face_lies_between_its_limits``
measures this). Rounding the device heading to its resolution (paper §3.4,
:func:`taptraj.model.device.round_command`) lands exactly flush whenever the object's edge is
at a multiple of the heading step (a square at heading 0 with 10 degree steps), so a rounded
command's predicted rotation there is the middle of a spread that real striking would sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from taptraj.geometry import edge_normals, perp, rotation, to_body, to_world
from taptraj.model.shapes import Disk, Footprint, Polygon

TOL = 1e-10  # relative to the footprint size: points closer than TOL * size are the same point


@dataclass(frozen=True, eq=False)
class BoundaryPoint:
    """A point on the footprint's boundary, world frame.

    ``point`` (2,) m; ``normal`` (2,) the inward unit normal chosen there; ``distance`` (m) the
    line parameter at which it was reached (0 if not from a line). For polygons ``edge`` is the
    edge index it lies on and ``vertex`` the vertex index if it is a vertex (else None); at a
    vertex ``normal_cone`` holds the inward normals of the edge ending and the edge starting
    there, counter-clockwise order of their angles.
    """

    point: np.ndarray
    normal: np.ndarray
    distance: float = 0.0
    edge: int | None = None
    vertex: int | None = None
    normal_cone: tuple[np.ndarray, np.ndarray] | None = None


def _edges(fp: Polygon):
    """Vertices (k, 2), edge vectors (k, 2) and outward unit normals (k, 2), body frame."""
    v = np.asarray(fp.vertices, float)
    return v, np.roll(v, -1, axis=0) - v, edge_normals(v)


def line_segment(fp: Footprint, pose, origin, direction) -> tuple[float, float, int | None] | None:
    """The chord of the line ``origin + lam * direction`` (unit direction, world) through ``fp``.

    Returns ``(lam_enter, lam_exit, entry_edge)`` (entry_edge is None for a disk), or None if
    the line misses the footprint or only grazes it.
    """
    o = to_body(pose, origin)
    d = rotation(pose[2]).T @ np.asarray(direction, float)
    if isinstance(fp, Disk):
        b = float(o @ d)
        disc = b * b - (float(o @ o) - fp.radius**2)
        if disc <= (TOL * fp.radius) ** 2:
            return None
        root = math.sqrt(disc)
        return -b - root, -b + root, None
    v, _, n = _edges(fp)
    lo, hi, entry = -math.inf, math.inf, None
    # Cyrus-Beck: the chord is the intersection of the edges' inner half-planes
    for i in range(len(v)):
        num = float(n[i] @ (v[i] - o))  # > 0 when o is inside this half-plane
        den = float(n[i] @ d)
        if abs(den) < 1e-15:
            if num < -TOL * fp.size:
                return None
            continue
        lam = num / den
        if den < 0 and lam > lo:
            lo, entry = lam, i
        elif den > 0 and lam < hi:
            hi = lam
    if hi - lo <= TOL * fp.size:
        return None
    return lo, hi, entry


def boundary_point_at(fp: Footprint, pose, p_world, edge: int | None = None, facing=None) -> BoundaryPoint:
    """The boundary point ``p_world`` with its inward normal (and normal cone at a vertex).

    ``edge`` names the polygon edge it lies on, if known. At a vertex the chosen normal is the
    edge normal most opposed to ``facing`` (a direction of approach), else the bisector.
    """
    R = rotation(pose[2])
    q = to_body(pose, p_world)
    if isinstance(fp, Disk):
        n_in = -q / np.hypot(*q)
        return BoundaryPoint(np.asarray(p_world, float), R @ n_in)
    v, _, n = _edges(fp)
    k = len(v)
    near = np.hypot(*(v - q).T)
    j = int(np.argmin(near))
    if near[j] <= TOL * fp.size:  # at vertex j: between edge j-1 (ending) and edge j (starting)
        cone = (R @ -n[(j - 1) % k], R @ -n[j])
        if facing is not None:
            f = np.asarray(facing, float)
            normal = cone[0] if cone[0] @ f >= cone[1] @ f else cone[1]
        else:
            b = cone[0] + cone[1]
            normal = b / np.hypot(*b)
        return BoundaryPoint(to_world(pose, v[j]), normal, edge=j, vertex=j, normal_cone=cone)
    if edge is None:
        edge = int(np.argmin(np.abs(np.sum(n * (q - v), axis=1))))
    return BoundaryPoint(np.asarray(p_world, float), R @ -n[edge], edge=edge)


def line_entry(fp: Footprint, pose, origin, direction) -> BoundaryPoint | None:
    """Where the line ``origin + lam * direction`` enters ``fp`` (any sign of lam), or None."""
    seg = line_segment(fp, pose, origin, direction)
    if seg is None:
        return None
    lam, _, edge = seg
    p = np.asarray(origin, float) + lam * np.asarray(direction, float)
    bp = boundary_point_at(fp, pose, p, edge, facing=direction)
    return BoundaryPoint(bp.point, bp.normal, lam, bp.edge, bp.vertex, bp.normal_cone)


class ContactKind(str, Enum):
    """How a striker first touches the object (:attr:`FaceContact.kind`, :attr:`InverseImpact.kind`)."""

    EDGE = "edge"  # the striker's tip or a face end on the object's boundary: normal = the object's
    FACE = "face"  # a vertex or the disk's extreme point on the striker's flat face: normal = the heading
    LINE = "line"  # the face flush with a polygon edge: impulse at the middle of the overlap


@dataclass(frozen=True, eq=False)
class FaceContact:
    """First contact of a striker moving along ``heading`` with the object, world frame.

    ``distance`` (m) travelled before contact; ``point`` (2,) contact point; ``normal`` (2,)
    inward contact normal; ``kind`` (:class:`ContactKind`) is ``edge`` (the striker's tip or a face end touches the
    object's boundary: normal = the object's), ``face`` (a vertex or the disk's extreme point
    touches the striker's face: normal = the heading) or ``line`` (the face lies flush with a
    polygon edge: the impulse acts at the middle of the overlap, normal = the heading).
    ``lateral`` (m) is the contact's offset from the striker's centre across the heading.
    """

    distance: float
    point: np.ndarray
    normal: np.ndarray
    kind: ContactKind
    lateral: float
    boundary: BoundaryPoint | None = None


class NoContact(Exception):
    """The striker path misses the object (``reason`` says how)."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


def face_contact(fp: Footprint, pose, centre, heading, width: float) -> FaceContact:
    """First contact of a flat face (``width`` m, 0 for a point) centred at ``centre`` moving
    along the unit vector ``heading``; the face lies across the heading.

    Candidates (the object is convex, so the first contact is among them): the rays from the
    face's ends (or from the point), and, for a face of positive width, the object's points
    facing it inside the swept strip: polygon vertices, or the disk's extreme point along the
    heading. Raises :class:`NoContact` if the strip misses the object, the object lies behind
    the striker, or the striker starts overlapping it.
    """
    c = np.asarray(centre, float)
    h = np.asarray(heading, float)
    h = h / np.hypot(*h)
    side = perp(h)
    tol = TOL * fp.size
    cands: list[tuple[float, np.ndarray, ContactKind, BoundaryPoint | None]] = []
    latest = -math.inf  # the far end of the object within the strip, to tell "behind" from "overlap"
    ends = [0.0] if width <= 0 else [-width / 2, width / 2]
    for sigma in ends:
        o = c + sigma * side
        seg = line_segment(fp, pose, o, h)
        if seg is None:
            continue
        lam, lam_out, edge = seg
        latest = max(latest, lam_out)
        p = o + lam * h
        cands.append((lam, p, ContactKind.EDGE, boundary_point_at(fp, pose, p, edge, facing=h)))
    if width > 0:
        if isinstance(fp, Disk):
            pts = [np.asarray(pose[:2], float) - fp.radius * h]
        else:
            pts = [to_world(pose, q) for q in np.asarray(fp.vertices, float)]
        for p in pts:
            sigma = float((p - c) @ side)
            if abs(sigma) <= width / 2 + tol:
                lam = float((p - c) @ h)
                latest = max(latest, lam)
                cands.append((lam, p, ContactKind.FACE, None))
    if not cands:
        raise NoContact("the striker's path misses the object")
    first = min(q[0] for q in cands)
    if first < -tol:
        if latest < -tol:
            raise NoContact("the object lies behind the striker")
        raise NoContact(f"the striker starts overlapping the object ({-first:.3g} m deep)")
    tied = [q for q in cands if q[0] <= first + tol]
    lat = np.array([float((q[1] - c) @ side) for q in tied])
    if lat.max() - lat.min() > tol:  # flush with an edge: a line contact
        mid = (lat.max() + lat.min()) / 2
        p = c + first * h + mid * side
        return FaceContact(first, p, h.copy(), ContactKind.LINE, mid, boundary_point_at(fp, pose, p, facing=h))
    face = [q for q in tied if q[2] is ContactKind.FACE]
    lam, p, kind, bp = face[0] if face else tied[0]
    if kind is ContactKind.FACE:
        bp = boundary_point_at(fp, pose, p, facing=h)
        return FaceContact(lam, p, h.copy(), ContactKind.FACE, float((p - c) @ side), bp)
    return FaceContact(lam, p, bp.normal, ContactKind.EDGE, float((p - c) @ side), bp)
