"""The limit surface: net support friction on a planar slider as a function of its twist.

Conventions. A twist ``(vx, vy, omega)`` is the velocity (m/s) of the centre of mass and the
angular velocity (rad/s), in the **body frame**. A law returns the wrench per unit nominal
friction load mu*M*g: a dimensionless force ``(fx, fy)`` (body frame, |f| <= 1 for Coulomb
friction) and a torque ``t`` about the centre of mass in metres. Multiply by mu*M*g for N and N m.

Under Coulomb friction each support element slides against its own velocity, so the wrench is

    f = -sum_i w_i u_i,    t = -sum_i w_i (r_i x u_i),    u_i = v_i / |v_i|,

with r_i the element's position about the centre of mass and v_i = v + omega z x r_i; this is
the paper's eq. (1)-(2) in all three dimensions of motion. The wrench depends only on the
direction of the twist (it is homogeneous of degree 0), which gives the scaling law.

Every law evaluates on numpy arrays (any broadcastable shapes) and, through
:meth:`FrictionLaw.symbolic`, on CasADi symbols, so the NLP and the simulator share one formula.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from functools import cache
from fractions import Fraction
from math import comb

import numpy as np

from taptraj.geometry import signed_area
from taptraj.model.shapes import Body, Disk, Polygon, Support


# --------------------------------------------------------------------------- array backends
class _NumpyOps:
    numeric = True
    sqrt = staticmethod(np.sqrt)
    cos = staticmethod(np.cos)
    sin = staticmethod(np.sin)
    log = staticmethod(np.log)
    fabs = staticmethod(np.abs)
    sign = staticmethod(np.sign)
    fmax = staticmethod(np.maximum)
    fmin = staticmethod(np.minimum)
    exp = staticmethod(np.exp)
    where = staticmethod(np.where)
    asinh = staticmethod(np.arcsinh)

    @staticmethod
    def drop(x):
        """Undo :meth:`lift` (the trailing axis of length 1)."""
        return x[..., 0]

    @staticmethod
    def total(x):
        return np.sum(x, axis=-1)

    @staticmethod
    def const(a):
        return np.asarray(a, dtype=float)

    @staticmethod
    def lift(x):
        return np.asarray(x, dtype=float)[..., None]

    @staticmethod
    def wsum(w, x):
        """sum_i w_i x_i over the last axis (``w`` (N,) fixed weights, or (..., N) per twist)."""
        return x @ w if w.ndim == 1 else np.sum(w * x, axis=-1)

    @staticmethod
    def stack(items):
        """Components -> one array (stacked along a new first axis)."""
        return np.array(items)

    @staticmethod
    def select(cond, then, otherwise):
        """``where(cond, then(), otherwise())``: both branches evaluated (arrays)."""
        return np.where(cond, then(), otherwise())


class _MathOps:
    """Plain floats through :mod:`math`: the integrator's hot path (no numpy per-call overhead).
    :meth:`select` evaluates only the branch it takes."""

    numeric = True
    sqrt = staticmethod(math.sqrt)
    fabs = staticmethod(abs)
    asinh = staticmethod(math.asinh)

    @staticmethod
    def fmax(a, b):
        return a if a > b else b

    @staticmethod
    def fmin(a, b):
        return a if a < b else b

    @staticmethod
    def where(cond, a, b):
        return a if cond else b

    @staticmethod
    def select(cond, then, otherwise):
        return then() if cond else otherwise()


class _CasadiOps:
    def __init__(self):
        import casadi as ca

        self.ca = ca
        self.numeric = False
        self.cos, self.sin = ca.cos, ca.sin
        self.sqrt, self.log, self.fabs, self.sign, self.fmax = ca.sqrt, ca.log, ca.fabs, ca.sign, ca.fmax
        self.fmin, self.exp = ca.fmin, ca.exp
        self.where = ca.if_else
        self.asinh = ca.asinh

    @staticmethod
    def drop(x):
        return x

    def total(self, x):
        return self.ca.sum1(x)

    def const(self, a):
        return self.ca.DM(np.asarray(a, dtype=float))

    @staticmethod
    def lift(x):
        return x

    def wsum(self, w, x):
        return self.ca.dot(w, x)

    def stack(self, items):
        return self.ca.vertcat(*items)

    def select(self, cond, then, otherwise):
        return self.ca.if_else(cond, then(), otherwise())


_NUMERIC = (int, float, np.ndarray, np.generic)


def ops_for(*xs):
    """The array backend for the arguments: numpy if all are numbers or arrays, else CasADi."""
    for x in xs:  # a loop, not all(...): this runs on every rate evaluation of a slide
        if not isinstance(x, _NUMERIC):
            return _casadi_ops()
    return _NumpyOps


@cache
def _casadi_ops() -> _CasadiOps:
    return _CasadiOps()


# --------------------------------------------------------------------------- support elements (eq. 1-2)
def _columns(points):
    """``(x, y)`` coordinate columns of ``points`` (N, 2), or ``points`` if it is already that pair."""
    if isinstance(points, tuple):
        return points
    p = np.asarray(points, float)
    return p[:, 0], p[:, 1]


def element_directions(points, vx, vy, omega, ops=None):
    """Unit sliding directions ``(ux, uy)`` (..., N) of support elements at ``points`` (N, 2), or
    its columns ``(x, y)``, about the centre of mass (m, body frame) under the body-frame twist
    ``(vx, vy, omega)``: the element at ``r`` moves with ``v + omega z x r``. An element exactly at
    the instantaneous centre of rotation gets direction 0 (the floor under the norm only matters
    there). numpy or CasADi."""
    ops = ops or ops_for(vx, vy, omega)
    X, Y = _columns(points)
    X, Y = ops.const(X), ops.const(Y)
    vx, vy, om = ops.lift(vx), ops.lift(vy), ops.lift(omega)
    ux = vx - om * Y
    uy = vy + om * X
    norm = ops.sqrt(ux * ux + uy * uy + 1e-300)
    return ux / norm, uy / norm


def support_wrench(points, weights, ux, uy, ops=None):
    """The paper's eq. (1)-(2) on support elements: ``f = -sum_i w_i u_i``,
    ``t = -sum_i w_i (r_i x u_i)`` for elements at ``points`` (N, 2) with pressure ``weights``
    ((N,), or (..., N) per twist; signed for a correction to a pressure) sliding along ``u``.
    numpy or CasADi."""
    ops = ops or ops_for(ux)
    X, Y = _columns(points)
    X, Y = ops.const(X), ops.const(Y)
    W = ops.const(weights)
    return -ops.wsum(W, ux), -ops.wsum(W, uy), -ops.wsum(W, X * uy - Y * ux)


# --------------------------------------------------------------------------- the laws
class FrictionLaw(ABC):
    """Base class: net friction wrench per unit mu*M*g for a body-frame twist at the COM.

    Subclasses set ``axisymmetric`` (the wrench does not depend on the body's heading and the
    lateral force vanishes, so slides are straight lines) and ``homogeneous`` (the wrench
    depends on the twist's direction only, so the scaling law holds).
    """

    axisymmetric: bool = False
    homogeneous: bool = True
    #: the wrench depends on the body's world heading too (a surface property fixed in the world,
    #: e.g. anisotropic friction): :class:`~taptraj.model.slider.Slider` then calls :meth:`wrench_at`
    heading_dependent: bool = False

    @abstractmethod
    def wrench(self, vx, vy, omega):
        """Return ``(fx, fy, t)``: force / (mu M g) and torque / (mu M g) in m (body frame)."""

    def wrench_at(self, theta, vx, vy, omega):
        """The wrench of a body at world heading ``theta`` (rad); heading-free laws ignore it."""
        return self.wrench(vx, vy, omega)

    def symbolic(self, vx, vy, omega):
        """The same wrench on CasADi expressions (defaults to :meth:`wrench`)."""
        return self.wrench(vx, vy, omega)

    def has_symbolic_form(self) -> bool:
        """Whether the wrench evaluates on CasADi symbols as the slider calls it (:meth:`wrench_at`
        for a heading-dependent law, else :meth:`symbolic`): the NLP and the compiled slides need
        it. A numeric-only law raises on symbols, whatever it raises."""
        import casadi as ca

        theta, tw = ca.SX.sym("theta"), ca.SX.sym("twist", 3)
        try:
            if self.heading_dependent:
                self.wrench_at(theta, tw[0], tw[1], tw[2])
            else:
                self.symbolic(tw[0], tw[1], tw[2])
        except Exception:  # noqa: BLE001 - see the docstring
            return False
        return True

    def casadi_function(self):
        """A CasADi ``Function`` ``(twist[3]) -> (wrench[3])`` for the NLP."""
        import casadi as ca

        tw = ca.SX.sym("twist", 3)
        fx, fy, t = self.symbolic(tw[0], tw[1], tw[2])
        return ca.Function("friction_wrench", [tw], [ca.vertcat(fx, fy, t)], ["twist"], ["wrench"])


@dataclass(frozen=True, eq=False)
class PointSupportFriction(FrictionLaw):
    """Coulomb friction at weighted support points; ``points`` (N, 2) about the COM (m).

    Exact for true point contacts (legs, feet); for a continuous pressure it is a quadrature,
    whose error comes mostly from the element nearest the instantaneous centre of rotation
    (there the integrand has a kink), so it converges only like the point spacing squared.
    """

    points: np.ndarray
    weights: np.ndarray
    axisymmetric: bool = False

    def __post_init__(self):
        p = np.asarray(self.points, float)
        object.__setattr__(self, "_xy", (np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1])))

    def wrench(self, vx, vy, omega):
        ops = ops_for(vx)
        ux, uy = element_directions(self._xy, vx, vy, omega, ops)
        return support_wrench(self._xy, self.weights, ux, uy, ops)


@dataclass(frozen=True, eq=False)
class DiskFriction(FrictionLaw):
    """Exact limit surface of a uniformly loaded disk or annulus (closed form, numpy).

    With the instantaneous centre of rotation at distance ``a = |v| / |omega|`` from the centre
    the disk of radius R gives, in complete elliptic integrals of modulus ``k`` (Farkas et al.,
    PRL 90, 248302, 2003; derived afresh and checked against quadrature in the tests):

        a < R, k = a/R:  |f| = 4/(3 pi) [(1+k^2) E - (1-k^2) K] / k
                         |t| = 4 R/(9 pi) [(4-2k^2) E - (1-k^2) K]
        a > R, k = R/a:  |f| = 4/(3 pi) [(1+k^2) E - (1-k^2) K] / k^2
                         |t| = 4 R/(9 pi k^3) [(4k^2-2) E + (2-5k^2+3k^4) K]

    The force is antiparallel to v and the torque opposes omega. An annulus ``inner_radius``
    is the disk minus the hole, weighted by area.

    One closed form for every backend (:func:`disk_force_torque`): floats (the integrator's hot
    path), numpy arrays and CasADi expressions (a few hundred nodes) evaluate the same
    expressions, with K and E by :data:`AGM_STEPS` arithmetic-geometric-mean steps
    (:func:`elliptic_ke_agm`) and an exact series for the outer torque bracket below k = 1/2, where
    the closed form cancels. Every branch is kept finite so that CasADi's ``if_else`` (which
    evaluates both) and its derivatives stay NaN-free. The tests check it against Carlson's
    integrals (scipy) and against quadrature.
    """

    radius: float
    inner_radius: float = 0.0
    axisymmetric: bool = True

    def wrench(self, vx, vy, omega):
        if np.ndim(vx) == 0 and np.ndim(vy) == 0 and np.ndim(omega) == 0:  # the integrator's hot path
            vx, vy, omega = float(vx), float(vy), float(omega)
            speed = math.hypot(vx, vy)
            f, t = self.magnitudes(speed, abs(omega), _MathOps)
            ex, ey = (vx / speed, vy / speed) if speed > 0 else (0.0, 0.0)
            return -f * ex, -f * ey, -math.copysign(t, omega) if omega else 0.0
        vx, vy, omega = np.broadcast_arrays(*(np.asarray(q, dtype=float) for q in (vx, vy, omega)))
        speed = np.hypot(vx, vy)
        with np.errstate(invalid="ignore", divide="ignore"):
            f, t = self.magnitudes(speed, np.abs(omega), _NumpyOps)
            ex, ey = np.where(speed > 0, vx / speed, 0.0), np.where(speed > 0, vy / speed, 0.0)
        out = -f * ex, -f * ey, -np.sign(omega) * t
        return tuple(o[()] if o.ndim == 0 else o for o in out)

    def magnitudes(self, speed, spin, ops):
        """|f| and |t| (per unit mu M g; t in m) for |v| (m/s) and |omega| (rad/s) on the backend
        ``ops``: the disk of :func:`disk_force_torque`, minus the hole by area."""
        R, r = self.radius, self.inner_radius
        f, t = disk_force_torque(speed, spin, R, ops)
        if r > 0:
            fi, ti = disk_force_torque(speed, spin, r, ops)
            f, t = (R**2 * f - r**2 * fi) / (R**2 - r**2), (R**2 * t - r**2 * ti) / (R**2 - r**2)
        return f, t

    def symbolic(self, vx, vy, omega):
        ops = ops_for(vx, vy, omega)
        # (the floor, 1e-100 m/s, only keeps the direction finite at exact rest)
        speed = ops.sqrt(vx * vx + vy * vy + 1e-200)
        f, t = self.magnitudes(speed, ops.fabs(omega), ops)
        return -f * vx / speed, -f * vy / speed, -ops.sign(omega) * t


@dataclass(frozen=True, eq=False)
class PolygonFriction(FrictionLaw):
    """Exact limit surface of a uniformly loaded convex polygon (closed form, numpy and CasADi).

    With the instantaneous centre of rotation c = z x v / omega, the element directions are
    u = sign(omega) z x (r - c) / |r - c|, so the wrench needs only Phi = int |r - c| dA and
    G = int (r - c) / |r - c| dA:

        f = -sign(omega) z x G / A,    t = -sign(omega) (Phi + c . G) / A.

    Both are sums over edges of the triangles (c, a, b) in polar coordinates about c. For an
    edge at signed distance h from c, with s the arclength coordinate along it and r = |p|,

        Phi_e = [h r s + h^3 asinh(s/|h|)] / 6,    G_e = [h^2 n asinh(s/|h|) + h t r] / 2

    taken between the edge's ends (n its outward normal, t its direction). These cancel more and
    more as c recedes; when |c| > 10 L (L the circumradius) the integrand is analytic over the
    polygon and a collapsed Gauss rule (``gauss_order``^2 points per fan triangle) is used
    instead: at order 5 it agrees with order 24 to 8e-16 on the square and 5e-15 on a 2:1
    rectangle at |c| >= 10 L (order 4: 1e-12 and 3e-12), so higher orders only cost (order 8,
    256 points on a square, made the NLP's symbolic rate 2.5 times longer). ``vertices`` (K, 2):
    counter-clockwise about the COM.
    """

    vertices: np.ndarray
    gauss_order: int = 5
    axisymmetric: bool = False

    def __post_init__(self):
        v = np.asarray(self.vertices, dtype=float)
        w = np.roll(v, -1, axis=0)
        e = w - v
        length = np.hypot(e[:, 0], e[:, 1])
        area = signed_area(v)
        size = float(np.max(np.hypot(v[:, 0], v[:, 1])))
        pts, wts = _fan_gauss_rule(v, self.gauss_order)
        far = PointSupportFriction(pts, wts)
        object.__setattr__(self, "_geometry", dict(a=v, b=w, t=e / length[:, None], area=area, size=size, far=far))
        # the edges as tuples of floats (a, b, t): the scalar path's loop
        object.__setattr__(self, "_edges", [tuple(float(q) for q in (*v[i], *w[i], *e[i] / length[i]))
                                            for i in range(len(v))])

    def wrench(self, vx, vy, omega):
        ops = ops_for(vx)
        g = self._geometry
        A, L = g["area"], g["size"]
        is_far = (vx * vx + vy * vy) >= (10 * L * omega) ** 2  # includes pure translation
        if ops is _NumpyOps and np.ndim(is_far) == 0 and np.ndim(vy) == 0 and np.ndim(omega) == 0:
            if is_far:  # the integrator's hot path: floats, the edges one by one
                return g["far"].wrench(vx, vy, omega)
            om = float(omega)
            cx, cy = -float(vy) / om, float(vx) / om
            phi = gx = gy = 0.0
            for edge in self._edges:
                p, x, y = _polygon_edge_terms(_MathOps, *edge, cx, cy, L)
                phi, gx, gy = phi + p, gx + x, gy + y
            sgn = math.copysign(1.0, om)
            return sgn * gy / A, -sgn * gx / A, -sgn * (phi + cx * gx + cy * gy) / A
        far = g["far"].wrench(vx, vy, omega)
        ax, ay, bx, by = (ops.const(q) for q in (g["a"][:, 0], g["a"][:, 1], g["b"][:, 0], g["b"][:, 1]))
        tx, ty = ops.const(g["t"][:, 0]), ops.const(g["t"][:, 1])
        vx, vy, om = ops.lift(vx), ops.lift(vy), ops.lift(omega)
        om_ = ops.where(ops.lift(is_far), 1.0, om)
        cx, cy = -vy / om_, vx / om_  # instantaneous centre of rotation
        p, x, y = _polygon_edge_terms(ops, ax, ay, bx, by, tx, ty, cx, cy, L)
        phi, gx, gy = ops.total(p), ops.total(x), ops.total(y)
        sgn = ops.sign(ops.drop(om_))
        fx, fy = sgn * gy / A, -sgn * gx / A
        t = -sgn * (phi + ops.drop(cx) * gx + ops.drop(cy) * gy) / A
        return tuple(ops.where(is_far, fa, ex) for fa, ex in zip(far, (fx, fy, t)))


def _polygon_edge_terms(ops, ax, ay, bx, by, tx, ty, cx, cy, L):
    """Each edge's ``(Phi_e, G_e)`` of :class:`PolygonFriction` about the instantaneous centre
    ``(cx, cy)``: edges ``a -> b`` with unit direction ``t`` (one edge as floats with
    :class:`_MathOps`, or every edge at once as arrays or CasADi expressions)."""
    nx, ny = ty, -tx  # outward normals of a counter-clockwise polygon
    # edge ends relative to c, and their coordinates along the edge's normal and direction
    pax, pay, pbx, pby = ax - cx, ay - cy, bx - cx, by - cy
    h = pax * nx + pay * ny
    sa, sb = pax * tx + pay * ty, pbx * tx + pby * ty
    ra, rb = ops.sqrt(pax * pax + pay * pay), ops.sqrt(pbx * pbx + pby * pby)
    hs = ops.fmax(ops.fabs(h), 1e-30 * L)
    dA = ops.asinh(sb / hs) - ops.asinh(sa / hs)
    return ((h * (rb * sb - ra * sa) + h**3 * dA) / 6, (h * h * nx * dA + h * tx * (rb - ra)) / 2,
            (h * h * ny * dA + h * ty * (rb - ra)) / 2)


def _fan_gauss_rule(v: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Collapsed Gauss-Legendre rule on the fan of triangles (origin, v_i, v_i+1); weights sum to 1."""
    x, wx = np.polynomial.legendre.leggauss(n)
    xi, wxi = (x + 1) / 2, wx / 2
    XI, ETA = np.meshgrid(xi, xi, indexing="ij")
    W = np.outer(wxi, wxi) * (1 - XI)  # Duffy: (s, t) = (xi, (1 - xi) eta)
    s, t = XI.ravel(), ((1 - XI) * ETA).ravel()
    pts, wts = [], []
    for a, b in zip(v, np.roll(v, -1, axis=0)):
        pts.append(np.outer(s, a) + np.outer(t, b))
        wts.append(W.ravel() * abs(a[0] * b[1] - a[1] * b[0]))
    w = np.concatenate(wts)
    return np.concatenate(pts), w / w.sum()


@dataclass(frozen=True, eq=False)
class TorqueScaled(FrictionLaw):
    """The paper's §2.3 correction: the torque of ``inner`` multiplied by ``scale``."""

    inner: FrictionLaw
    scale: float

    @property
    def axisymmetric(self) -> bool:  # type: ignore[override]
        return self.inner.axisymmetric

    @property
    def homogeneous(self) -> bool:  # type: ignore[override]
        return self.inner.homogeneous

    def wrench(self, vx, vy, omega):
        fx, fy, t = self.inner.wrench(vx, vy, omega)
        return fx, fy, self.scale * t

    def symbolic(self, vx, vy, omega):
        fx, fy, t = self.inner.symbolic(vx, vy, omega)
        return fx, fy, self.scale * t


def friction_law(body: Body, torque_scale: float = 1.0) -> FrictionLaw:
    """The friction law of ``body``: closed forms for uniform disks, annuli and polygons,
    weighted support points otherwise (explicit points, or pressure tilted by an offset COM)."""
    sup: Support = body.support
    if sup.kind in ("uniform", "ring") and isinstance(body.footprint, Disk):
        law: FrictionLaw = DiskFriction(body.footprint.radius, sup.inner_radius)
    elif sup.kind == "uniform" and isinstance(body.footprint, Polygon):
        law = PolygonFriction(np.asarray(body.footprint.vertices))
    else:
        law = PointSupportFriction(sup.points - body.com, sup.weights)
    # (a CasADi symbol, e.g. an Opti parameter, is always wrapped: it has no truth value)
    if isinstance(torque_scale, (int, float, np.generic)) and torque_scale == 1.0:
        return law
    return TorqueScaled(law, torque_scale)


# --------------------------------------------------------------------------- disk closed form (every backend)
_N_SERIES = 24  # at k = 0.5 the truncation is 0.25^24 ~ 4e-15


def _outer_torque_series() -> np.ndarray:
    """Series in q = k^2 of Q(q) = [(4q-2)E + (2-5q+3q^2)K] / q^2 (highest power first).

    The bracket cancels to O(q^2) as k -> 0 (nearly pure translation); doing the
    cancellation in exact rational arithmetic keeps full precision there.
    """
    n = _N_SERIES + 2
    c = [Fraction(comb(2 * j, j), 4**j) ** 2 for j in range(n)]  # K / (pi/2) = sum c_j q^j
    K, E = c, [cj / (1 - 2 * j) for j, cj in enumerate(c)]

    def times(a, b):
        out = [Fraction(0)] * n
        for i, ai in enumerate(a):
            for j, bj in enumerate(b[: n - i]):
                out[i + j] += ai * bj
        return out

    br = [x + y for x, y in zip(times([-2, 4], E), times([2, -5, 3], K))]
    assert br[0] == 0 and br[1] == 0
    return np.array([float(x) for x in br[2:]][::-1]) * np.pi / 2


_Q_SERIES = _outer_torque_series().tolist()
_K_SWITCH = 0.5  # k below: series for Q; above: closed form


_F = 4 / (3 * math.pi)
_T = 4 / (9 * math.pi)


#: AGM steps of :func:`elliptic_ke_agm`: 8 reach double precision down to 1 - k^2 = 1e-16
AGM_STEPS = 8
_KP2_FLOOR = 1e-16  # 1 - k^2 is floored here: K stays finite and its derivative bounded at the rim


def elliptic_ke_agm(q, ops=None, steps: int = AGM_STEPS):
    """Complete elliptic integrals ``K(q)``, ``E(q)`` (parameter q = k^2 in [0, 1]) and
    ``D(q) = (K - E) / q``, by the arithmetic-geometric mean; numpy or CasADi.

    With ``a_0 = 1``, ``b_0 = k' = sqrt(1 - q)``, ``c_0 = k``: ``a_{n+1} = (a_n + b_n) / 2``,
    ``b_{n+1} = sqrt(a_n b_n)``, ``c_{n+1} = c_n^2 / (4 a_{n+1})`` (no cancellation), and
    ``K = pi / (2 a_N)``, ``K - E = K sum_n 2^(n-1) c_n^2``. ``D`` is summed as
    ``K (1/2 + sum_{n>=1} 2^(n-1) c_n^2 / q)``, finite at q = 0. Quadratic convergence: 8 steps
    give about 1e-14 relative over the whole range (1 - q is floored at 1e-16).
    """
    ops = ops or ops_for(q)
    a, b = 1.0, ops.sqrt(ops.fmax(1 - q, _KP2_FLOOR))
    c = d = None
    total = 0.5
    for n in range(steps):
        a1 = (a + b) / 2
        if n == 0:
            c, d = q / (4 * a1), q / (16 * a1 * a1)  # c_1 and c_1^2 / q
        else:
            d = d * c * c / (16 * a1 * a1)  # c_{n+1}^2 / q
            c = c * c / (4 * a1)
        total = total + 2.0**n * d
        b = ops.sqrt(a * b)
        a = a1
    K = math.pi / (2 * a)
    D = K * total
    return K, K - q * D, D


def disk_force_torque(speed, spin, R, ops):
    """|f| and |t| of the uniform disk of radius ``R`` (m) for the speed |v| (m/s) and the spin
    |omega| (rad/s): the closed form of :class:`DiskFriction` on the backend ``ops`` (floats,
    numpy arrays or CasADi expressions), every branch finite.

    With ``k = min(|v|, R |omega|) / max(|v|, R |omega|)`` and ``q = k^2``, ``P(q) = [(1+q)E -
    (1-q)K] / q = 2K - (1+q)D`` (no cancellation), the inner torque bracket ``(4 - 2q)E - (1-q)K``
    and the outer one ``Q(q) = [(4q-2)E + (2-5q+3q^2)K] / q^2`` (its exact series below k = 1/2).
    """
    u = R * spin
    big, small = ops.fmax(speed, u), ops.fmin(speed, u)
    k = small / ops.fmax(big, 1e-300)
    q = k * k
    K, E, D = elliptic_ke_agm(q, ops)
    P = 2 * K - (1 + q) * D
    omqK = (1 - q) * K

    def series():
        acc = 0.0
        for coeff in _Q_SERIES:
            acc = acc * q + coeff
        return acc

    def closed():
        return ((4 * q - 2) * E + (2 - 3 * q) * omqK) / ops.fmax(q * q, _K_SWITCH**4 / 4)

    inside = speed < u  # the instantaneous centre of rotation inside the disk
    f = _F * ops.where(inside, k * P, P)
    t = R * _T * ops.select(inside, lambda: (4 - 2 * q) * E - omqK,
                            lambda: k * ops.select(k < _K_SWITCH, series, closed))
    return f, t

