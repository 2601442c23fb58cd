"""Footprints, support pressure distributions and mass properties of a planar slider.

Frames and units (used throughout taptraj):

* Lengths in m, masses in kg, angles in rad (counter-clockwise positive), time in s.
* The **body frame** has its origin at the footprint centre (the disk centre, or the area
  centroid of a polygon) and its axes fixed to the object. A pose ``(x, y, theta)`` is the
  position of that origin and the heading of the body x axis in the world frame.
* The centre of mass may be offset from the footprint centre by ``com`` (body frame). The
  dynamics are written about the centre of mass; ``inertia`` is the moment about it (kg m^2).
* A **support distribution** is the normal pressure between footprint and table, normalised to
  unit total load. For a rigid body at rest its centre of pressure lies below the centre of
  mass, so weights that would put it elsewhere are corrected (uniform, ring) or refused
  (explicit weights).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from taptraj.errors import ConfigError
from taptraj.geometry import polygon_centroid, rotate, rotation, signed_area


# --------------------------------------------------------------------------- footprints
@dataclass(frozen=True)
class Disk:
    """A circular footprint of ``radius`` (m), centred on the body origin."""

    radius: float

    @property
    def area(self) -> float:
        return np.pi * self.radius**2

    @property
    def polar_moment(self) -> float:
        """Mean of r^2 over the area about the centre (m^2): the uniform lamina's I / M."""
        return self.radius**2 / 2

    @property
    def size(self) -> float:
        """Circumradius (m): a length scale for tolerances and plots."""
        return self.radius

    def outline(self, n: int = 96) -> np.ndarray:
        """Closed outline, shape (n, 2), body frame, counter-clockwise."""
        a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
        return self.radius * np.column_stack([np.cos(a), np.sin(a)])

    def boundary_point(self, s: float) -> tuple[np.ndarray, np.ndarray]:
        """Point and outward unit normal at polar angle ``s`` (rad), body frame."""
        n = np.array([np.cos(s), np.sin(s)])
        return self.radius * n, n

    def contains(self, p: np.ndarray, tol: float = 1e-12) -> np.ndarray:
        p = np.atleast_2d(p)
        return np.hypot(p[:, 0], p[:, 1]) <= self.radius * (1 + tol)

    def quadrature(self, n_radial: int = 24, n_angular: int = 96) -> tuple[np.ndarray, np.ndarray]:
        """Points (N, 2) and weights (N,) summing to 1 for the uniform disk.

        Gauss-Legendre in r (weight r dr) times the periodic trapezoid rule in angle,
        which is spectrally accurate for smooth periodic integrands.
        """
        return _annulus_quadrature(0.0, self.radius, n_radial, n_angular)


@dataclass(frozen=True)
class Polygon:
    """A convex polygonal footprint; ``vertices`` (m) counter-clockwise about the area centroid.

    Build with :func:`polygon` (which validates, orders and centres the vertices).
    ``kind`` records how the user named it (square, rectangle or polygon).
    """

    vertices: tuple[tuple[float, float], ...]
    kind: str = "polygon"

    @cached_property
    def _v(self) -> np.ndarray:
        return np.asarray(self.vertices, dtype=float)

    @property
    def area(self) -> float:
        return signed_area(self._v)

    @property
    def polar_moment(self) -> float:
        """Mean of r^2 over the area about the centroid (m^2)."""
        v, w = self._v, np.roll(self._v, -1, axis=0)
        cross = v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]
        ixx = np.sum(cross * (v[:, 1] ** 2 + v[:, 1] * w[:, 1] + w[:, 1] ** 2)) / 12
        iyy = np.sum(cross * (v[:, 0] ** 2 + v[:, 0] * w[:, 0] + w[:, 0] ** 2)) / 12
        return float((ixx + iyy) / self.area)

    @property
    def size(self) -> float:
        """Circumradius about the centroid (m)."""
        return float(np.max(np.hypot(self._v[:, 0], self._v[:, 1])))

    def outline(self, n: int | None = None) -> np.ndarray:
        """The vertices, shape (k, 2), body frame, counter-clockwise."""
        return self._v.copy()

    def boundary_point(self, s: float) -> tuple[np.ndarray, np.ndarray]:
        """Point and outward edge normal at arclength fraction ``s`` in [0, 1) of the perimeter.

        Edge ``i`` runs from vertex ``i`` to vertex ``i + 1``; at a vertex the normal of the
        edge that starts there is returned.
        """
        v, w = self._v, np.roll(self._v, -1, axis=0)
        lengths = np.hypot(*(w - v).T)
        cum = np.concatenate([[0.0], np.cumsum(lengths)])
        arc = (s % 1.0) * cum[-1]
        i = min(int(np.searchsorted(cum, arc, side="right") - 1), len(v) - 1)
        e = (w[i] - v[i]) / lengths[i]
        return v[i] + (arc - cum[i]) * e, np.array([e[1], -e[0]])

    def contains(self, p: np.ndarray, tol: float = 1e-12) -> np.ndarray:
        p = np.atleast_2d(p)
        v, w = self._v, np.roll(self._v, -1, axis=0)
        e = w - v
        side = e[None, :, 0] * (p[:, None, 1] - v[None, :, 1]) - e[None, :, 1] * (p[:, None, 0] - v[None, :, 0])
        return np.all(side >= -tol * self.size**2, axis=1)

    def quadrature(self, resolution: int = 16) -> tuple[np.ndarray, np.ndarray]:
        """Points (N, 2) and weights (N,) summing to 1 for the uniform polygon.

        The fan of triangles from the centroid is split into ``resolution^2`` similar
        sub-triangles each, integrated by the 3-point degree-2 rule; points are spread
        uniformly, all weights positive.
        """
        pts, wts = [], []
        m = resolution
        # barycentric grid of sub-triangles on the reference triangle (0,0),(1,0),(0,1)
        ref_p, ref_w = _subdivided_triangle_rule(m)
        for a, b in zip(self._v, np.roll(self._v, -1, axis=0)):
            jac = np.column_stack([a, b])  # maps reference (s, t) -> s*a + t*b (apex at centroid)
            pts.append(ref_p @ jac.T)
            wts.append(ref_w * abs(np.linalg.det(jac)))
        w = np.concatenate(wts)
        return np.concatenate(pts), w / w.sum()


Footprint = Disk | Polygon


#: a polygonal footprint's area is at least this fraction of its circumradius squared (a 1:1000 strip
#: has 4e-3): thinner slivers are not slider footprints and make the friction law stiff
MIN_FILL = 1e-3


def polygon(vertices, kind: str = "polygon", where: str = "vertices") -> Polygon:
    """Validate a convex polygon, order it counter-clockwise and centre it on its centroid."""
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
        raise ConfigError(f"{where}: need at least 3 [x, y] vertices")
    if not np.all(np.isfinite(v)):
        raise ConfigError(f"{where}: vertices must be finite numbers")
    v = v - v.mean(axis=0)  # work about the vertex mean: far from the origin the sums below would cancel
    size = float(np.max(np.hypot(v[:, 0], v[:, 1])))
    area = signed_area(v)
    if abs(area) < MIN_FILL * size**2:
        raise ConfigError(f"{where}: polygon has (nearly) zero area ({abs(area):.3g} m^2 for a size of "
                          f"{size:.3g} m): a sliver is not a slider footprint")
    if area < 0:
        v = v[::-1]
        area = -area
    e = np.roll(v, -1, axis=0) - v
    length = np.hypot(e[:, 0], e[:, 1])
    if np.any(length < 1e-9 * size):
        raise ConfigError(f"{where}: polygon has repeated vertices")
    e_next = np.roll(e, -1, axis=0)
    turn = e[:, 0] * e_next[:, 1] - e[:, 1] * e_next[:, 0]
    if np.any(turn < -1e-12 * np.max(length) ** 2):
        raise ConfigError(f"{where}: polygon is not convex")
    # a convex polygon turns once around: a star (pentagram) turns every corner left but winds twice
    winding = np.sum(np.arctan2(turn, np.sum(e * e_next, axis=1))) / (2 * np.pi)
    if abs(winding - 1) > 1e-6:
        raise ConfigError(f"{where}: polygon is self-intersecting (its outline winds {winding:.0f} times)")
    c = polygon_centroid(v)
    return Polygon(tuple(map(tuple, (v - c).tolist())), kind=kind)


def rectangle(length: float, width: float, kind: str = "rectangle") -> Polygon:
    """Rectangle with sides ``length`` along body x and ``width`` along body y (m)."""
    a, b = length / 2, width / 2
    return Polygon(((-a, -b), (a, -b), (a, b), (-a, b)), kind=kind)


# --------------------------------------------------------------------------- support
@dataclass(frozen=True, eq=False)
class Support:
    """Normal pressure over the footprint as weighted points about the footprint centre.

    ``kind`` is ``uniform``, ``ring`` or ``points``; ``inner_radius`` (m) is the ring's hole.
    ``points`` (N, 2) in m, body frame; ``weights`` (N,) sum to 1. For uniform and ring
    supports of a disk the points are a quadrature only; the friction law uses the exact
    closed form instead (:mod:`taptraj.model.friction`).
    """

    kind: str
    points: np.ndarray
    weights: np.ndarray
    inner_radius: float = 0.0

    @property
    def centre_of_pressure(self) -> np.ndarray:
        return self.weights @ self.points


def uniform_support(fp: Footprint, resolution: int = 16) -> Support:
    p, w = fp.quadrature() if isinstance(fp, Disk) else fp.quadrature(resolution)
    return Support("uniform", p, w)


def ring_support(fp: Disk, inner_radius: float) -> Support:
    p, w = _annulus_quadrature(inner_radius, fp.radius, 16, 96)
    return Support("ring", p, w, inner_radius=inner_radius)


def point_support(points, weights=None) -> Support:
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    w = np.full(len(p), 1.0 / len(p)) if weights is None else np.asarray(weights, dtype=float)
    return Support("points", p, w / w.sum())


def shift_pressure_to(support: Support, com: np.ndarray, where: str = "object.com") -> Support:
    """Tilt the pressure so that its centre lies below ``com`` (vertical moment balance).

    A rigid body's pressure is statically indeterminate; the usual choice (a rigid body on an
    elastic foundation) is a linear tilt, p_i = w_i max(0, lam + b . (r_i - r_cp)), with the part
    of the footprint that would pull on the table lifting off. ``lam`` and ``b`` solve the three
    balance equations sum p_i = 1, sum p_i r_i = com (a convex problem, solved by Newton).
    """
    p, w = support.points, support.weights
    cp = w @ p
    d = np.asarray(com, dtype=float) - cp
    if np.hypot(*d) < 1e-12 * max(1e-3, np.max(np.abs(p))):
        return support
    q = p - cp
    A = np.column_stack([np.ones(len(p)), q])  # rows (1, q_i)
    target = np.array([1.0, d[0], d[1]])
    if np.linalg.matrix_rank((w[:, None] * A).T @ A) < 3:
        raise ConfigError(f"{where}: support points are collinear; cannot carry an offset centre of mass")
    # Newton on the gradient of the convex potential sum w (lam + b.q)_+^2 / 2 - z . target
    z = np.linalg.solve((w[:, None] * A).T @ A, target)  # the linear tilt (no lift-off)
    for _ in range(100):
        s = A @ z
        on = s > 0
        grad = (w * np.maximum(s, 0)) @ A - target
        if np.max(np.abs(grad)) < 1e-14:
            break
        H = (w[on, None] * A[on]).T @ A[on]
        if np.linalg.matrix_rank(H) < 3:
            break
        step = np.linalg.solve(H, grad)
        z = z - step
    w2 = w * np.maximum(A @ z, 0.0)
    if np.max(np.abs(w2 @ A - target)) > 1e-9 or w2.sum() <= 0:
        raise ConfigError(
            f"{where}: centre of mass {[round(float(c), 6) for c in com]} cannot be balanced by the "
            "support (it must lie well inside the supported area)"
        )
    return Support(support.kind + "+tilted", p, w2 / w2.sum(), support.inner_radius)


# --------------------------------------------------------------------------- the body
@dataclass(frozen=True, eq=False)
class Body:
    """A rigid planar slider: footprint, mass (kg), inertia about the COM (kg m^2), support.

    ``com`` (m, body frame) is the centre of mass relative to the footprint centre;
    ``height`` (m) is kept for effects that need it (load transfer), else 0.
    """

    footprint: Footprint
    mass: float
    inertia: float
    support: Support
    com: np.ndarray = field(default_factory=lambda: np.zeros(2))
    height: float = 0.0

    @property
    def rho2(self) -> float:
        """rho^2 = I / M (m^2), the squared gyration radius: an impulse's moment arm d (m) about the COM
        gives the velocity ratio omega0 / |v0| = d / rho2 (1/m)."""
        return float(self.inertia / self.mass)

    @property
    def gyration_radius(self) -> float:
        """rho = sqrt(I / M) (m): the length that makes rho*omega a speed."""
        return float(np.sqrt(self.rho2))

    @property
    def axisymmetric(self) -> bool:
        """True if the pressure depends on radius only and the COM is on the axis."""
        return (
            isinstance(self.footprint, Disk)
            and self.support.kind in ("uniform", "ring")
            and not np.any(self.com)
        )


def com_world(body: Body, pose) -> np.ndarray:
    """World position (2,) of the centre of mass of ``body`` at footprint pose ``pose`` (m)."""
    return com_pose(body, pose)[:2]


def com_pose(body: Body, pose) -> np.ndarray:
    """Centre-of-mass poses (..., 3) of ``body`` at footprint-centre poses ``pose`` (..., 3) (m, m, rad,
    world frame): the footprint centre moved by the body-frame offset ``com`` turned by theta."""
    p = np.asarray(pose, float)
    c, th = body.com, p[..., 2]
    cos, sin = np.cos(th), np.sin(th)
    dx, dy = rotate(cos, sin, c[0], c[1])
    return np.stack([p[..., 0] + dx, p[..., 1] + dy, th], axis=-1)


def footprint_pose(body: Body, com: np.ndarray) -> np.ndarray:
    """Footprint-centre poses (..., 3) from centre-of-mass poses ``com`` (..., 3): :func:`com_pose` undone."""
    q = np.asarray(com, float)
    c, th = body.com, q[..., 2]
    cos, sin = np.cos(th), np.sin(th)
    dx, dy = rotate(cos, sin, c[0], c[1])
    return np.stack([q[..., 0] - dx, q[..., 1] - dy, th], axis=-1)


def com_twist(twist, theta: float, com) -> np.ndarray:
    """Centre-of-mass twist (3,) from the footprint centre's twist ``(vx, vy, omega)`` (m/s, m/s,
    rad/s, world frame) of a body at heading ``theta`` whose centre of mass sits at the body-frame
    offset ``com`` (2,) (m): ``v_com = v_centre + omega z x R(theta) com``."""
    rc = rotation(theta) @ np.asarray(com, float)
    return np.array([twist[0] - twist[2] * rc[1], twist[1] + twist[2] * rc[0], twist[2]])


def footprint_twist(twist, theta: float, com) -> np.ndarray:
    """The footprint centre's twist (3,) from the centre-of-mass twist: :func:`com_twist` undone."""
    rc = rotation(theta) @ np.asarray(com, float)
    return np.array([twist[0] + twist[2] * rc[1], twist[1] - twist[2] * rc[0], twist[2]])


def default_inertia(footprint: Footprint, mass: float, com=(0.0, 0.0)) -> float:
    """The uniform lamina's moment of inertia moved to the centre of mass (kg m^2).

    The lamina's second moment about the footprint centre is ``M * polar_moment``; about a
    centre of mass offset by ``com`` it is smaller by ``M |com|^2`` (parallel axes). ConfigError
    if the offset is so large that nothing is left.
    """
    c = np.asarray(com, dtype=float)
    inertia = mass * (footprint.polar_moment - float(c @ c))
    if not inertia > 0:
        raise ConfigError(f"object.com: the centre of mass {c.tolist()} is too far off centre for the default "
                          "inertia (the uniform lamina's, moved to it); give object.inertia")
    return inertia


def make_body(
    footprint: Footprint,
    mass: float,
    support: Support,
    inertia: float | None = None,
    com=(0.0, 0.0),
    height: float = 0.0,
) -> Body:
    """A :class:`Body` with inertia defaulted to the uniform lamina's about the centre of mass
    (:func:`default_inertia`) and pressure balanced."""
    com = np.asarray(com, dtype=float)
    if inertia is None:
        inertia = default_inertia(footprint, mass, com)
    support = shift_pressure_to(support, com) if support.kind != "points" else support
    return Body(footprint, float(mass), float(inertia), support, com, float(height))


# --------------------------------------------------------------------------- quadrature rules
def _annulus_quadrature(r_in: float, r_out: float, n_radial: int, n_angular: int):
    x, wx = np.polynomial.legendre.leggauss(n_radial)
    r = r_in + (r_out - r_in) * (x + 1) / 2
    wr = wx * r * (r_out - r_in) / 2
    a = (np.arange(n_angular) + 0.5) * 2 * np.pi / n_angular
    R, A = np.meshgrid(r, a, indexing="ij")
    W = np.repeat(wr[:, None], n_angular, axis=1)
    pts = np.column_stack([(R * np.cos(A)).ravel(), (R * np.sin(A)).ravel()])
    w = W.ravel()
    return pts, w / w.sum()


def _subdivided_triangle_rule(m: int):
    """Points and weights on the reference triangle from m^2 sub-triangles, 3-point rule each."""
    rule = np.array([[1 / 6, 1 / 6], [2 / 3, 1 / 6], [1 / 6, 2 / 3]])
    pts = []
    for i in range(m):
        for j in range(m - i):
            # upright sub-triangle with corner (i, j)
            base = np.array([i, j], float)
            pts.append((base + rule) / m)
            if i + j < m - 1:
                # inverted sub-triangle: corners (i+1, j), (i, j+1), (i+1, j+1)
                c = np.array([[i + 1, j], [i, j + 1], [i + 1, j + 1]], float)
                pts.append((rule[:, :1] * (c[1] - c[0]) + rule[:, 1:] * (c[2] - c[0]) + c[0]) / m)
    p = np.concatenate(pts)
    return p, np.full(len(p), 1.0 / len(p))
