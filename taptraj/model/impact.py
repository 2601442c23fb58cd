"""Planar impact with friction: striking a resting object, the friction cone, and its inverse.

Notation (paper §2.2; Routh's method as presented by Wang & Mason, 1992). The object (mass M,
inertia I about its centre of mass) rests on the table; table friction gives no impulse
during the instantaneous impact. A striker of mass m (possibly ``inf``) moving with velocity
``u`` (world frame, m/s) touches it at a boundary point ``r`` (m, relative to the centre of
mass, world frame) with the contact normal ``n`` pointing **into** the object and the tangent
``t = z x n``. Contact coordinates are ``(normal, tangential)`` components on ``(n, t)``.

* The impulse ``P`` (N s) acts on the object, ``-P`` on the striker. The relative velocity of
  the striker's contact point over the object's is ``c(P) = u - K P`` with the contact-space
  inverse mass ``K = (1/M + 1/m) I2 + (1/I) r_perp r_perp^T``, ``r_perp = z x r``.
* Coulomb friction with coefficient ``mu`` (striker on object): while the contact slips
  (``c_t != 0``) the impulse grows along the cone edge ``dP_t = sign(c_t) mu dP_n``; when
  ``c_t`` reaches 0 the contact sticks (``c_t`` stays 0) if the sticking line's slope
  ``|K_nt / K_tt|`` is at most ``mu``, else slip reverses. Compression ends when ``c_n = 0``.
* Poisson's restitution ``e``: the total normal impulse is ``(1 + e)`` times the normal
  impulse at the end of compression.
* The object's initial twist: ``v0 = P / M`` (centre-of-mass velocity, world frame),
  ``omega0 = (r x P) / I`` (rad/s, counter-clockwise positive).

The friction cone constrains only the impulse's *direction*; velocities scale with its size,
so what one tap can produce at a contact is a set of translational directions with their
velocity ratios ``omega0 / |v0|`` (rad/m). For a line of action at signed distance ``d``
from the centre of mass (``d = r x P_hat``) the ratio is ``d / rho^2``, ``rho^2 = I / M``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
from scipy.optimize import brentq

from taptraj import deadline
from taptraj.errors import InfeasibleError, SolveError
from taptraj.model.contact import BoundaryPoint, ContactKind, line_entry
from taptraj.model.shapes import Body, Disk, cross, perp, to_world

#: angles (rad) closer than this to a friction-cone edge count as on it (inside the cone)
ANGLE_TOL = 1e-10


class ImpactMode(str, Enum):
    """What the contact did during the impact."""

    FRICTIONLESS = "frictionless"  # mu = 0: the impulse is along the normal
    STICKING = "sticking"  # no slip from the start
    SLIDING = "sliding"  # slipped one way throughout: the impulse lies on a cone edge
    SLIDING_THEN_STICKING = "sliding-then-sticking"  # slip stopped, the contact stuck
    REVERSED = "reversed"  # slip stopped and reversed (sticking line outside the cone)


@dataclass(frozen=True)
class Striker:
    """The free mass thrown at the object.

    Parameters
    ----------
    mass : float
        kg; ``math.inf`` for a striker whose velocity the impact does not change.
    mu : float
        Coefficient of friction between striker and object.
    restitution : float
        Poisson's coefficient of restitution, in [0, 1].
    shape : str
        ``point`` (a small round tip: the contact normal is the object's) or ``flat`` (a flat
        face across the direction of travel, ``face_width`` m wide).
    face_width : float
        m; 0 for a point striker.
    """

    mass: float = math.inf
    mu: float = 0.0
    restitution: float = 0.0
    shape: str = "point"
    face_width: float = 0.0

    def __post_init__(self):
        if not self.mass > 0:
            raise ValueError("striker mass must be > 0 (or inf)")
        if self.mu < 0 or not 0 <= self.restitution <= 1:
            raise ValueError("striker needs mu >= 0 and restitution in [0, 1]")
        if self.shape not in ("point", "flat"):
            raise ValueError(f"striker shape must be 'point' or 'flat' (got {self.shape!r})")
        if self.shape == "flat" and not self.face_width > 0:
            raise ValueError("a flat striker needs face_width > 0")

    @property
    def flat(self) -> bool:
        return self.shape == "flat" and self.face_width > 0

    @property
    def half_angle(self) -> float:
        """Half-angle of the friction cone, atan(mu) (rad)."""
        return math.atan(self.mu)

    @property
    def width(self) -> float:
        """Width of the striking face (m): 0 for a point striker."""
        return self.face_width if self.flat else 0.0


# --------------------------------------------------------------------------- Routh's method
@dataclass(frozen=True)
class ContactImpulse:
    """An impact solved in contact coordinates ``(n, t)``.

    ``impulse`` (2,) N s on the object; ``compression`` the normal impulse at the end of
    compression (N s); ``path`` (k, 2) the corners of the impulse path from the origin;
    ``velocity_after`` (2,) the relative velocity ``c`` after impact (m/s); ``energy_loss``
    the kinetic energy dissipated (J), ``c0 . P - P^T K P / 2``.
    """

    impulse: np.ndarray
    compression: float
    mode: ImpactMode
    path: np.ndarray
    velocity_after: np.ndarray
    energy_loss: float


def routh_impulse(K, u, mu: float, restitution: float) -> ContactImpulse:
    """Follow the impulse path of Routh's graphical method (Wang & Mason 1992).

    Parameters
    ----------
    K : array_like, shape (2, 2)
        Contact-space inverse mass (1/kg), symmetric positive definite, in ``(n, t)``.
    u : array_like, shape (2,)
        Relative velocity of striker over object at the contact before impact (m/s); ``u[0] > 0``.
    mu, restitution : float
        Coulomb friction coefficient and Poisson's coefficient of restitution.

    Returns
    -------
    ContactImpulse

    Examples
    --------
    >>> r = routh_impulse([[2.0, 0.0], [0.0, 6.0]], [1.0, 0.0], 0.3, 0.5)
    >>> r.impulse.round(6).tolist(), r.mode.value
    ([0.75, 0.0], 'sticking')
    """
    K = np.asarray(K, dtype=float)
    u = np.asarray(u, dtype=float)
    if not u[0] > 0:
        raise ValueError("the striker does not approach the contact (normal relative velocity <= 0)")
    knt, ktt = K[0, 1], K[1, 1]
    stick_ok = abs(knt) <= mu * ktt  # the sticking line lies inside the cone
    p = np.zeros(2)
    c = u.copy()
    path = [p.copy()]
    s = 0.0
    if mu <= 1e-12:  # friction below rounding level: frictionless
        mu = 0.0
        phase, mode = "slide", ImpactMode.FRICTIONLESS
    elif abs(c[1]) <= 1e-14 * abs(c[0]):  # no initial slip
        c[1] = 0.0
        if stick_ok:
            phase, mode = "stick", ImpactMode.STICKING
        else:  # slip starts in the direction the sticking line forces
            phase, mode, s = "slide", ImpactMode.SLIDING, -math.copysign(1.0, knt)
    else:
        phase, mode, s = "slide", ImpactMode.SLIDING, math.copysign(1.0, c[1])
    pn_end = None
    compression = math.nan
    for _ in range(8):
        # direction of the path in the (P_n, P_t) plane per unit of normal impulse
        d = np.array([1.0, -knt / ktt]) if phase == "stick" else np.array([1.0, s * mu])
        kd = K @ d
        steps = []
        if pn_end is None:
            if kd[0] > 0:
                steps.append((c[0] / kd[0], 0, "compression"))
        else:
            steps.append((pn_end - p[0], 1, "end"))
        if phase == "slide" and mu > 0 and s * kd[1] > 0:
            steps.append((c[1] / kd[1], 2, "stick"))
        if not steps:
            raise SolveError("impact path does not terminate (contact matrix not positive definite?)")
        lam, _, event = min(steps)
        lam = max(lam, 0.0)
        p = p + lam * d
        c = c - lam * kd
        path.append(p.copy())
        if event == "compression":
            c[0] = 0.0
            compression = p[0]
            pn_end = (1 + restitution) * compression  # Poisson's hypothesis
            if pn_end <= p[0]:
                break
        elif event == "stick":
            c[1] = 0.0
            if stick_ok:
                phase = "stick"
                if mode is ImpactMode.SLIDING:
                    mode = ImpactMode.SLIDING_THEN_STICKING
            else:
                s = -s
                mode = ImpactMode.REVERSED
        else:
            break
    else:  # pragma: no cover - at most compression, one stick or reversal, and the end
        raise SolveError("impact path did not terminate in 8 segments")
    loss = float(u @ p - 0.5 * p @ K @ p)
    return ContactImpulse(p, float(compression), mode, np.array(path), c, loss)


# --------------------------------------------------------------------------- in the world
@dataclass(frozen=True, eq=False)
class Impact:
    """A solved impact, world frame.

    ``impulse`` (2,) N s on the object; ``contact_offset`` (2,) m, contact point relative to
    the centre of mass; ``normal`` (2,) inward unit normal; ``striker_velocity_before`` and
    ``striker_velocity_after`` (2,) m/s; ``object_velocity`` (2,) m/s and ``object_omega``
    rad/s, the object's initial twist; ``compression_impulse`` N s (normal impulse at the
    end of compression); ``energy_loss`` J; ``path`` (k, 2) impulse path corners in
    contact coordinates ``(n, t)``; ``mode`` what the contact did.
    """

    impulse: np.ndarray
    contact_offset: np.ndarray
    normal: np.ndarray
    striker_velocity_before: np.ndarray
    striker_velocity_after: np.ndarray
    object_velocity: np.ndarray
    object_omega: float
    mode: ImpactMode
    compression_impulse: float
    energy_loss: float
    path: np.ndarray = field(repr=False)

    @property
    def tangent(self) -> np.ndarray:
        return perp(self.normal)

    @property
    def impulse_contact(self) -> np.ndarray:
        """``(P_n, P_t)`` N s."""
        return np.array([self.impulse @ self.normal, self.impulse @ self.tangent])


def contact_inverse_mass(mass: float, inertia: float, r, striker_mass: float = math.inf) -> np.ndarray:
    """World-frame K = (1/M + 1/m) I2 + r_perp r_perp^T / I (1/kg) for contact offset ``r`` (m)."""
    a = 1.0 / mass + (0.0 if math.isinf(striker_mass) else 1.0 / striker_mass)
    rp = perp(np.asarray(r, dtype=float))
    return a * np.eye(2) + np.outer(rp, rp) / inertia


# --------------------------------------------------------------------------- impulse space (numpy or CasADi)
# The relations an optimiser needs when the impulse itself is the unknown: written once, on plain
# numbers or CasADi expressions (no branches), and checked against Routh's method in the tests.
def impulse_twist(mass, inertia, r, impulse):
    """The twist ``(vx, vy, omega)`` an impulse gives a resting object: ``v0 = P / M``,
    ``omega0 = (r x P) / I``; ``r`` (2,) the contact offset from the centre of mass and ``impulse``
    (2,) N s, world frame. numpy or CasADi."""
    return impulse[0] / mass, impulse[1] / mass, (r[0] * impulse[1] - r[1] * impulse[0]) / inertia


def impulse_contact_components(impulse, normal):
    """``(P_n, P_t)``: the impulse on the inward normal ``n`` and on ``t = z x n``. numpy or CasADi."""
    pn = impulse[0] * normal[0] + impulse[1] * normal[1]
    pt = -impulse[0] * normal[1] + impulse[1] * normal[0]
    return pn, pt


def friction_cone_slacks(impulse, normal, mu):
    """``(mu P_n - P_t, mu P_n + P_t)``: both >= 0 exactly when the impulse lies in the friction
    cone at a contact with inward normal ``normal`` (linear in the impulse). numpy or CasADi."""
    pn, pt = impulse_contact_components(impulse, normal)
    return mu * pn - pt, mu * pn + pt


def contact_inverse_mass_nt(mass, inertia, r, normal, striker_mass: float = math.inf):
    """``(K_nn, K_nt, K_tt)``: :func:`contact_inverse_mass` in contact coordinates ``(n, t)`` for
    the contact offset ``r`` and inward unit normal ``normal`` (world frame). numpy or CasADi."""
    a = 1.0 / mass + (0.0 if math.isinf(striker_mass) else 1.0 / striker_mass)
    rpx, rpy = -r[1], r[0]  # r_perp = z x r
    rn = rpx * normal[0] + rpy * normal[1]
    rt = -rpx * normal[1] + rpy * normal[0]
    return a + rn * rn / inertia, rn * rt / inertia, a + rt * rt / inertia


def striker_velocity_for_impulse(K_nt, impulse_nt, restitution):
    """The striker velocity ``(u_n, u_t)`` (contact coordinates, m/s) whose impact gives the
    impulse ``(P_n, P_t)``, when the contact sticks from the end of compression on.

    Sticking keeps ``c_t = 0`` along the sticking line ``d_s = (1, -K_nt / K_tt)``, so at the end
    ``u_t = (K P)_t``; Poisson's hypothesis puts the end of compression ``e / (1 + e) P_n`` back
    along ``d_s``, ``P_c = P - e P_n / (1 + e) d_s``, where ``c_n = 0``: ``u_n = (K P_c)_n``.
    Linear in ``P``. Exact for every impulse strictly inside the friction cone when ``K_nt = 0``
    (a disk, whose contact normals pass through the centre, or a polygon struck at the foot of
    the perpendicular from the centre of mass) and whenever the contact stops slipping before
    compression ends; otherwise an approximation (the inverse impact finds the true speed).
    ``K_nt`` is ``(K_nn, K_nt, K_tt)`` from :func:`contact_inverse_mass_nt`. numpy or CasADi.
    """
    knn, knt, ktt = K_nt
    pn, pt = impulse_nt
    back = restitution / (1 + restitution) * pn
    pcn, pct = pn - back, pt + back * knt / ktt
    return knn * pcn + knt * pct, knt * pn + ktt * pt


def planar_impact(mass: float, inertia: float, r, normal, velocity, striker: Striker) -> Impact:
    """Strike a resting object at offset ``r`` from its centre of mass.

    Parameters
    ----------
    mass, inertia : float
        The object's mass (kg) and moment of inertia about its centre of mass (kg m^2).
    r : array_like, shape (2,)
        Contact point relative to the centre of mass, world frame (m).
    normal : array_like, shape (2,)
        Contact normal into the object (normalised here).
    velocity : array_like, shape (2,)
        Striker velocity before impact, world frame (m/s); must approach (``velocity . n > 0``).
    striker : Striker
        Mass, friction and restitution.

    Returns
    -------
    Impact

    Examples
    --------
    >>> s = Striker(mu=0.3, restitution=0.5)
    >>> imp = planar_impact(0.2, 2.5e-4, [-0.05, 0.0], [1.0, 0.0], [1.0, 0.0], s)
    >>> imp.impulse.round(6).tolist(), imp.mode.value  # head on: (1 + e) M u for an infinite mass
    ([0.3, 0.0], 'sticking')
    """
    r = np.asarray(r, dtype=float)
    n = np.asarray(normal, dtype=float)
    n = n / np.hypot(*n)
    B = np.column_stack([n, perp(n)])
    K = B.T @ contact_inverse_mass(mass, inertia, r, striker.mass) @ B
    u = np.asarray(velocity, dtype=float)
    uc = B.T @ u
    if not uc[0] > 0:
        raise InfeasibleError("the striker does not approach the contact "
                              "(its velocity points out of the object)")
    ci = routh_impulse(K, uc, striker.mu, striker.restitution)
    P = B @ ci.impulse
    after = u if math.isinf(striker.mass) else u - P / striker.mass
    return Impact(P, r, n, u, after, P / mass, cross(r, P) / inertia, ci.mode, ci.compression,
                  ci.energy_loss, ci.path)


def impact_on_body(body: Body, pose, point, normal, velocity, striker: Striker) -> Impact:
    """:func:`planar_impact` for ``body`` at footprint pose ``pose`` hit at world ``point``."""
    return planar_impact(body.mass, body.inertia, np.asarray(point, float) - com_world(body, pose),
                         normal, velocity, striker)


def com_world(body: Body, pose) -> np.ndarray:
    """World position of the centre of mass for a footprint pose (m)."""
    return to_world(pose, body.com)


# --------------------------------------------------------------------------- friction cone
@dataclass(frozen=True)
class FrictionCone:
    """The impulses one tap can apply at one contact, and the twists they produce.

    ``point`` (2,) world contact point; ``normal`` (2,) inward normal; ``mu`` striker friction;
    ``offset`` (2,) the point relative to the centre of mass (m); ``rho2`` = I / M (m^2).
    An impulse of direction ``P_hat`` within ``half_angle`` of the normal gives the object a
    velocity along ``P_hat`` with velocity ratio ``omega0 / |v0| = (offset x P_hat) / rho2``.
    """

    point: np.ndarray
    normal: np.ndarray
    mu: float
    offset: np.ndarray
    rho2: float

    @property
    def half_angle(self) -> float:
        return math.atan(self.mu)

    @property
    def normal_angle(self) -> float:
        """World angle of the inward normal (rad)."""
        return math.atan2(self.normal[1], self.normal[0])

    @property
    def direction_range(self) -> tuple[float, float]:
        """World angles (rad) of the cone's two edges, clockwise edge first."""
        a = self.normal_angle
        return a - self.half_angle, a + self.half_angle

    def ratio(self, direction: float) -> float:
        """Velocity ratio omega0/|v0| (rad/m) of an impulse along world angle ``direction``."""
        return cross(self.offset, (math.cos(direction), math.sin(direction))) / self.rho2

    def contains(self, direction: float, tol: float = ANGLE_TOL) -> bool:
        """Whether an impulse along world angle ``direction`` lies in the cone."""
        return abs(_wrap(direction - self.normal_angle)) <= self.half_angle + tol

    def sample(self, n: int = 33) -> tuple[np.ndarray, np.ndarray]:
        """Directions (n,) rad across the cone and their velocity ratios (n,) rad/m."""
        lo, hi = self.direction_range
        a = np.linspace(lo, hi, n)
        return a, np.array([self.ratio(q) for q in a])


def friction_cone(body: Body, pose, contact: BoundaryPoint, mu: float, normal=None) -> FrictionCone:
    """The :class:`FrictionCone` at a boundary point (``normal`` overrides the point's own)."""
    n = contact.normal if normal is None else np.asarray(normal, float)
    return FrictionCone(contact.point, n, mu, contact.point - com_world(body, pose), body.inertia / body.mass)


def disk_ratio_limit(radius: float, rho2: float, mu: float) -> float:
    """Largest |omega0| / |v0| (rad/m) a tap can give a disk whose centre of mass is its centre.

    Every contact normal of a disk passes through its centre, so spin comes only from the
    friction component: ``|d| <= R sin(atan mu)`` and the ratio is ``d / rho2``. For the
    uniform disk (``rho2 = R^2 / 2``): ``R omega0 / |v0| <= 2 mu / sqrt(1 + mu^2)``.
    """
    return radius * mu / math.sqrt(1 + mu * mu) / rho2


# --------------------------------------------------------------------------- velocity ratios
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
    rho2 = body.inertia / body.mass
    com = com_world(body, pose) - np.asarray(pose[:2], float)  # centre of mass from the footprint centre
    fp = body.footprint
    gamma = striker.half_angle
    if isinstance(fp, Disk):
        dmax = fp.radius * math.sin(gamma)
        shift = -cross(com, e)
        return RatioSet(direction, (((-dmax + shift) / rho2, (dmax + shift) / rho2),))
    R = _rot(pose[2])
    v = np.array([to_world(pose, q) for q in np.asarray(fp.vertices, float)]) - com_world(body, pose)
    k = len(v)
    pieces = []
    for i in range(k):
        a, b = v[i], v[(i + 1) % k]
        n_in = R @ _inward_edge_normal(fp, i)
        if abs(_wrap(direction - math.atan2(n_in[1], n_in[0]))) <= gamma + ANGLE_TOL:
            ra, rb = cross(a, e) / rho2, cross(b, e) / rho2
            pieces.append((min(ra, rb), max(ra, rb)))
    if striker.flat:
        for j in range(k):
            cone = (R @ _inward_edge_normal(fp, (j - 1) % k), R @ _inward_edge_normal(fp, j))
            for _ in _vertex_normals_for(body, v[j], cone, striker, direction):
                q = cross(v[j], e) / rho2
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


def _inward_edge_normal(fp, i: int) -> np.ndarray:
    v = np.asarray(fp.vertices, float)
    e = v[(i + 1) % len(v)] - v[i]
    return np.array([-e[1], e[0]]) / np.hypot(*e)


def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _vertex_normals_for(body: Body, r, cone, striker: Striker, direction: float, n: int = 48) -> list[float]:
    """Face-normal angles h in a vertex's normal cone whose head-on impact (velocity along h)
    sends the impulse along world angle ``direction``."""
    a0 = math.atan2(cone[0][1], cone[0][0])
    width = _wrap(math.atan2(cone[1][1], cone[1][0]) - a0)
    if width <= 1e-9:
        return []

    def miss(frac):
        h = a0 + frac * width
        u = np.array([math.cos(h), math.sin(h)])
        P = planar_impact(body.mass, body.inertia, r, u, u, striker).impulse
        return _wrap(math.atan2(P[1], P[0]) - direction)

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


# --------------------------------------------------------------------------- inverse impact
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
    angle = math.degrees(abs(_wrap(math.atan2(e[1], e[0]) - cone.normal_angle)))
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
    B = np.column_stack([n, t])
    r = hit.point - com_world(body, pose)
    K = B.T @ contact_inverse_mass(body.mass, body.inertia, r, striker.mass) @ B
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
    for h_angle in _vertex_normals_for(body, r, hit.normal_cone, striker, direction):
        h = np.array([math.cos(h_angle), math.sin(h_angle)])
        unit = planar_impact(body.mass, body.inertia, r, h, h, striker)
        speed = float(np.hypot(*P) / np.hypot(*unit.impulse))
        if best is None or speed < best[1]:
            best = (h, speed)
    if best is None:
        return None
    h, speed = best
    imp = planar_impact(body.mass, body.inertia, r, h, speed * h, striker)
    v0 = P / body.mass
    return InverseImpact(v0, float(cross(r, P) / body.inertia), P, hit, h, h, 0.0, speed, ContactKind.FACE, imp)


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
    rho2 = body.inertia / body.mass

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
