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

from dataclasses import dataclass
from fractions import Fraction
from math import comb

import numpy as np
from scipy.special import elliprd, elliprf

from taptraj.model.shapes import Body, Disk, Support


# --------------------------------------------------------------------------- array backends
class _NumpyOps:
    sqrt = staticmethod(np.sqrt)

    @staticmethod
    def const(a):
        return np.asarray(a, dtype=float)

    @staticmethod
    def lift(x):
        return np.asarray(x, dtype=float)[..., None]

    @staticmethod
    def total(x):
        return np.sum(x, axis=-1)


class _CasadiOps:
    def __init__(self):
        import casadi as ca

        self.ca = ca
        self.sqrt = ca.sqrt

    def const(self, a):
        return self.ca.DM(np.asarray(a, dtype=float))

    @staticmethod
    def lift(x):
        return x

    def total(self, x):
        return self.ca.sum1(x)


def _ops_for(x):
    return _NumpyOps if isinstance(x, (int, float, np.ndarray, np.generic)) else _CasadiOps()


# --------------------------------------------------------------------------- the laws
class FrictionLaw:
    """Base class: net friction wrench per unit mu*M*g for a body-frame twist at the COM.

    Subclasses set ``axisymmetric`` (the wrench does not depend on the body's heading and the
    lateral force vanishes, so slides are straight lines) and ``homogeneous`` (the wrench
    depends on the twist's direction only, so the scaling law holds).
    """

    axisymmetric: bool = False
    homogeneous: bool = True

    def wrench(self, vx, vy, omega):
        """Return ``(fx, fy, t)``: force / (mu M g) and torque / (mu M g) in m (body frame)."""
        raise NotImplementedError  # pragma: no cover - abstract

    def symbolic(self, vx, vy, omega):
        """The same wrench on CasADi expressions (defaults to :meth:`wrench`)."""
        return self.wrench(vx, vy, omega)

    def casadi_function(self):
        """A CasADi ``Function`` ``(twist[3]) -> (wrench[3])`` for the NLP."""
        import casadi as ca

        tw = ca.SX.sym("twist", 3)
        fx, fy, t = self.symbolic(tw[0], tw[1], tw[2])
        return ca.Function("friction_wrench", [tw], [ca.vertcat(fx, fy, t)], ["twist"], ["wrench"])


@dataclass(frozen=True, eq=False)
class PointSupportFriction(FrictionLaw):
    """Coulomb friction at weighted support points; ``points`` (N, 2) about the COM (m)."""

    points: np.ndarray
    weights: np.ndarray
    axisymmetric: bool = False
    #: speed below which an element's direction is regularised (relative to |twist|)
    regularisation: float = 1e-12

    def wrench(self, vx, vy, omega):
        ops = _ops_for(vx)
        X, Y, W = ops.const(self.points[:, 0]), ops.const(self.points[:, 1]), ops.const(self.weights)
        vx, vy, om = ops.lift(vx), ops.lift(vy), ops.lift(omega)
        scale = float(np.max(np.abs(self.points))) or 1.0
        # element velocities v_i = v + omega z x r_i
        ux = vx - om * Y
        uy = vy + om * X
        tiny = self.regularisation * (vx * vx + vy * vy + (scale * om) ** 2)
        norm = ops.sqrt(ux * ux + uy * uy + tiny)
        ux, uy = ux / norm, uy / norm
        # eq. (1)-(2): f = -sum w u, t = -sum w (r x u)
        fx = -ops.total(W * ux)
        fy = -ops.total(W * uy)
        t = -ops.total(W * (X * uy - Y * ux))
        return fx, fy, t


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
    is the disk minus the hole, weighted by area. ``symbolic`` uses a polar quadrature.
    """

    radius: float
    inner_radius: float = 0.0
    axisymmetric: bool = True

    def wrench(self, vx, vy, omega):
        vx, vy, omega = np.broadcast_arrays(*(np.asarray(q, dtype=float) for q in (vx, vy, omega)))
        speed = np.hypot(vx, vy)
        R, r = self.radius, self.inner_radius
        f, t = _disk_force_torque(speed, np.abs(omega), R)
        if r > 0:
            fi, ti = _disk_force_torque(speed, np.abs(omega), r)
            f, t = (R**2 * f - r**2 * fi) / (R**2 - r**2), (R**2 * t - r**2 * ti) / (R**2 - r**2)
        with np.errstate(invalid="ignore", divide="ignore"):
            ex, ey = np.where(speed > 0, vx / speed, 0.0), np.where(speed > 0, vy / speed, 0.0)
        out = -f * ex, -f * ey, -np.sign(omega) * t
        return tuple(o[()] if o.ndim == 0 else o for o in out)

    def symbolic(self, vx, vy, omega):
        from taptraj.model.shapes import _annulus_quadrature

        p, w = _annulus_quadrature(self.inner_radius, self.radius, 32, 128)
        return PointSupportFriction(p, w).wrench(vx, vy, omega)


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
    """The friction law of ``body``: closed form for uniform/ring disks, else point support."""
    sup: Support = body.support
    if body.axisymmetric and isinstance(body.footprint, Disk):
        law: FrictionLaw = DiskFriction(body.footprint.radius, sup.inner_radius)
    else:
        law = PointSupportFriction(sup.points - body.com, sup.weights)
    return law if torque_scale == 1.0 else TorqueScaled(law, torque_scale)


# --------------------------------------------------------------------------- disk closed form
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


_Q_SERIES = _outer_torque_series()
_K_SWITCH = 0.5  # k below: series for Q; above: closed form


def _disk_force_torque(speed, spin, R):
    """|f| and |t| for a uniform disk of radius R; arrays of |v| (m/s) and |omega| (rad/s).

    Uses Carlson's symmetric integrals, K = R_F(0, 1-q, 1), E = R_F - q R_D(0, 1-q, 1) / 3,
    in which P(q) = [(1+q)E - (1-q)K] / q = 2 R_F - (1+q) R_D / 3 has no cancellation.
    """
    u = R * spin
    big, small = np.maximum(speed, u), np.minimum(speed, u)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(big > 0, small / big, 0.0)
        inside = speed < u  # instantaneous centre inside the disk
        q = k * k
        rf, rd = elliprf(0.0, 1 - q, 1.0), elliprd(0.0, 1 - q, 1.0)
        E = rf - q * rd / 3
        one_minus_q_K = np.where(q < 1, (1 - q) * rf, 0.0)
        P = 2 * rf - (1 + q) * rd / 3
        P = np.where(q < 1, P, 2.0)  # k = 1: P = 2 E(1) = 2
        E = np.where(q < 1, E, 1.0)
        Q_closed = ((4 * q - 2) * E + (2 - 3 * q) * one_minus_q_K) / (q * q)
        Q = np.where(k < _K_SWITCH, _horner(_Q_SERIES, q), Q_closed)
        t_in = 4 * R / (9 * np.pi) * ((4 - 2 * q) * E - one_minus_q_K)
    f = 4 / (3 * np.pi) * np.where(inside, k * P, P)
    t = np.where(inside, t_in, 4 * R / (9 * np.pi) * k * Q)
    rest = big <= 0
    return np.where(rest, 0.0, f), np.where(rest, 0.0, t)


def _horner(coeffs: np.ndarray, x):
    acc = np.zeros_like(x) + coeffs[0]
    for c in coeffs[1:]:
        acc = acc * x + c
    return acc
