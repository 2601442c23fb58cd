"""Planar geometry, written once: frames, angles, polygons and the configuration plane.

Conventions (used throughout taptraj). Lengths in m, angles in rad, counter-clockwise positive.
A pose ``(x, y, theta)`` places a body frame in the world: its origin at ``(x, y)`` and its x axis
at heading ``theta``. Polygons are vertex arrays ``(k, 2)``; their signed area is positive when
the vertices run counter-clockwise. Angle differences are wrapped to ``[-pi, pi)`` (:func:`wrap_angle`),
device headings to ``(-pi, pi]`` (:func:`wrap_heading`).

The configuration plane (paper §3.1, :class:`Plane`) is the 2-D slice of configuration space
along one world direction: ``x`` (m) the distance along it from an origin, ``theta`` (rad) the
heading relative to a reference heading. Reachable cones, fans of taps and the recordings'
``cspace`` view are drawn in it.

Nothing here imports the rest of taptraj: this is the bottom layer (see ``ARCHITECTURE.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


# --------------------------------------------------------------------------- frames and angles
def rotation(theta: float) -> np.ndarray:
    """The 2x2 rotation matrix by ``theta`` (rad)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def rotate(c, s, x, y):
    """``(x, y)`` turned counter-clockwise by the angle whose cosine and sine are ``c``, ``s`` (body
    -> world): numbers, arrays (broadcast) or CasADi expressions."""
    return c * x - s * y, s * x + c * y


def unrotate(c, s, x, y):
    """``(x, y)`` turned clockwise by that angle (world -> body): :func:`rotate` undone."""
    return c * x + s * y, -s * x + c * y


def perp(v: np.ndarray) -> np.ndarray:
    """z x v: ``v`` turned a quarter turn counter-clockwise."""
    return np.array([-v[1], v[0]])


def cross(a, b) -> float:
    """The z component of a x b for planar vectors."""
    return float(a[0] * b[1] - a[1] * b[0])


def wrap_angle(a: float) -> float:
    """The angle ``a`` (rad) wrapped to [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def wrap_heading(a: float) -> float:
    """The angle ``a`` (rad) as a heading in (-pi, pi] (atan2's range: device headings)."""
    return math.atan2(math.sin(a), math.cos(a))


def to_body(pose, p: np.ndarray) -> np.ndarray:
    """World point -> body-frame point of a body at ``pose``."""
    return rotation(pose[2]).T @ (np.asarray(p, float) - np.asarray(pose[:2], float))


def to_world(pose, q: np.ndarray) -> np.ndarray:
    """Body-frame point of a body at ``pose`` -> world point."""
    return np.asarray(pose[:2], float) + rotation(pose[2]) @ np.asarray(q, float)


def unit(angle: float) -> np.ndarray:
    """The unit vector at world angle ``angle`` (rad)."""
    return np.array([math.cos(angle), math.sin(angle)])


def angle_of(v) -> float:
    """The world angle (rad, in (-pi, pi]) of the planar vector ``v``."""
    return math.atan2(v[1], v[0])


# --------------------------------------------------------------------------- polygons
def signed_area(v: np.ndarray) -> float:
    """The shoelace area of the polygon ``v`` (k, 2): positive counter-clockwise (m^2)."""
    v = np.asarray(v, float)
    w = np.roll(v, -1, axis=0)
    return float(np.sum(v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]) / 2)


def polygon_area(poly: np.ndarray) -> float:
    """The area of the polygon ``poly`` (k, 2), either orientation; 0 for fewer than 3 vertices."""
    if len(poly) < 3:
        return 0.0
    return abs(signed_area(poly))


def polygon_centroid(poly: np.ndarray) -> np.ndarray:
    """Area centroid (2,) of a simple polygon (k, 2), either orientation."""
    v = np.asarray(poly, float)
    w = np.roll(v, -1, axis=0)
    cr = v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]
    a = np.sum(cr) / 2
    return np.array([np.sum((v[:, 0] + w[:, 0]) * cr), np.sum((v[:, 1] + w[:, 1]) * cr)]) / (6 * a)


def edge_normals(v: np.ndarray) -> np.ndarray:
    """Outward unit normals (k, 2) of the edges ``v[i] -> v[i+1]`` of a counter-clockwise polygon
    (turn them around, ``-n``, for the inward normals)."""
    v = np.asarray(v, float)
    e = np.roll(v, -1, axis=0) - v
    return np.column_stack([e[:, 1], -e[:, 0]]) / np.hypot(e[:, 0], e[:, 1])[:, None]


def clip_halfplane(poly: np.ndarray, a, b: float) -> np.ndarray:
    """The convex polygon ``poly`` (k, 2) cut by the half-plane ``a . z <= b``."""
    s = poly @ np.asarray(a, float) - b
    out = []
    for i in range(len(poly)):
        p, q = poly[i], poly[(i + 1) % len(poly)]
        sp, sq = s[i], s[(i + 1) % len(poly)]
        if sp <= 0:
            out.append(p)
        if (sp < 0 < sq) or (sq < 0 < sp):
            out.append(p + (q - p) * (sp / (sp - sq)))
    return np.array(out, float).reshape(-1, 2)


def clip_convex(subject: np.ndarray, clip: np.ndarray) -> np.ndarray:
    """The convex polygon ``subject`` (k, 2) cut by the convex polygon ``clip`` (either
    orientation): :func:`clip_halfplane` once per edge of ``clip`` (Sutherland-Hodgman); an empty
    (0, 2) array if they do not overlap."""
    out = np.asarray(subject, float).reshape(-1, 2)
    clip = np.asarray(clip, float)
    orient = 1.0 if signed_area(clip) >= 0 else -1.0
    for p, q in zip(clip, np.roll(clip, -1, axis=0)):
        if not len(out):
            break
        # the inside of edge p -> q is to its left (counter-clockwise clip): a . z <= b with a = -orient z x (q - p)
        a = -orient * np.array([-(q[1] - p[1]), q[0] - p[0]])
        out = clip_halfplane(out, a, float(a @ p))
    return out.reshape(-1, 2)


# --------------------------------------------------------------------------- the configuration plane
@dataclass(frozen=True)
class Plane:
    """The configuration plane at a pose: x along world ``direction`` (rad) from ``origin`` (2,)
    (m), theta relative to ``heading`` (rad). Plane points are (x m, theta rad)."""

    origin: np.ndarray
    direction: float
    heading: float

    @classmethod
    def towards(cls, pose, goal, size: float) -> "Plane":
        """The plane at ``pose`` whose x axis points at ``goal``; along the body x axis when the
        goal is straight above (closer than ``1e-9 * size`` in the world, ``size`` a length)."""
        p, g = np.asarray(pose, float), np.asarray(goal, float)
        dx, dy = g[0] - p[0], g[1] - p[1]
        direction = math.atan2(dy, dx) if math.hypot(dx, dy) > 1e-9 * size else float(p[2])
        return cls(p[:2].copy(), direction, float(p[2]))

    @property
    def axis(self) -> np.ndarray:
        return np.array([math.cos(self.direction), math.sin(self.direction)])

    def point(self, pose) -> np.ndarray:
        """The plane point (x, theta) of a world pose; theta relative to ``heading``, wrapped."""
        p = np.asarray(pose, float)
        return np.array([float((p[:2] - self.origin) @ self.axis), wrap_angle(float(p[2]) - self.heading)])

    def pose(self, z) -> np.ndarray:
        """The world pose (x, y, theta) of the plane point ``z`` (on the plane's line)."""
        xy = self.origin + float(z[0]) * self.axis
        return np.array([xy[0], xy[1], self.heading + float(z[1])])

    def move(self, d) -> np.ndarray:
        """The world displacement (dx, dy, dtheta) of the plane displacement ``d``."""
        e = float(d[0]) * self.axis
        return np.array([e[0], e[1], float(d[1])])
