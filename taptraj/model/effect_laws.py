"""Friction laws for effects beyond the nominal model: each wraps or combines a nominal law.

Conventions as in :mod:`taptraj.model.friction`: a law maps a body-frame twist ``(vx, vy,
omega)`` (m/s, rad/s, about the centre of mass) to the wrench per unit nominal friction load
``mu M g``: a dimensionless force ``(fx, fy)`` and a torque ``t`` in m. Every law here keeps the
nominal law as its ``inner`` term and adds or scales on top of it, so with its parameter at the
nominal value it *is* the nominal law; the support-element sums are
:func:`~taptraj.model.friction.element_directions` and :func:`~taptraj.model.friction.support_wrench`
(no second copy of the physics):

* :class:`LinearCombinationFriction` — a pressure that is a weighted sum of pressures has the
  weighted sum of their wrenches (the wrench is linear in the pressure). A rim-heavy or a
  centre-heavy support is the uniform footprint combined with a uniform half-size footprint.
* :class:`SpeedDependentFriction` — mu(s) = mu (1 + beta s) with s the speed norm
  ``sqrt(|v|^2 + (rho omega)^2)``: Stribeck-like for beta < 0, viscous-like for beta > 0. Not
  homogeneous, so the scaling law (and :class:`~taptraj.inverse.slide_table.SlideTable`) fails.
* :class:`LoadTransferFriction` — a tall object braking shifts its pressure forward. With
  the centre of mass at height ``h`` above the table, the horizontal moment balance of a rigid
  block in planar motion (no tipping) gives the centre of pressure at ``c = -h mu f`` from the
  centre of mass, ``f`` the force per unit mu M g: a distance ``h mu |f|`` *along the motion*,
  against the friction force (as a braking car loads its front wheels). The pressure is tilted
  linearly (an elastic foundation) to put its centre there; ``f`` depends on the tilt, so the
  balance is solved by fixed-point iteration (its contraction factor is about h mu / L, L the
  footprint size). The shift depends on the twist's direction only, so the law **is**
  homogeneous (degree 0: the scaling law holds), but it is not axisymmetric: a spinning disk
  with its load shifted forward feels a lateral force, so slides curve and the table (which needs
  straight slides) cannot be used either. The tilt must stay within the footprint's kern (the
  pressure stays positive); beyond it the negative weights are clipped (approximate lift-off).
* :class:`AnisotropicFriction` — the table's coefficient depends on the world direction psi of
  each element's sliding velocity, ``mu (1 + eps_c cos 2 psi + eps_s sin 2 psi)`` (e.g. a
  grained or brushed surface; the force stays against the element's velocity). Heading
  dependent.
* :class:`TiltedTable` — not friction but a table tilted by small slopes: gravity adds the
  constant world force ``-M g (slope_x, slope_y)``. Heading dependent; used as an effect outside
  the diagnosis catalogue (the truth of a withheld-effect benchmark case).

The corrections of the last three are sums over weighted support points ``points`` (N, 2) about
the centre of mass with ``weights`` (N,) summing to 1, the nominal pressure. All laws evaluate on
numpy arrays of any broadcastable shape; :class:`LinearCombinationFriction` also on CasADi
expressions (the NLP plans with it), the others are numeric only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from taptraj.geometry import rotate, unrotate
from taptraj.model.friction import FrictionLaw, element_directions, support_wrench


def _out(*qs):
    return tuple(q[()] if isinstance(q, np.ndarray) and q.ndim == 0 else q for q in qs)


@dataclass(frozen=True, eq=False)
class LinearCombinationFriction(FrictionLaw):
    """The wrench of the pressure ``sum_k c_k p_k`` for laws of pressures ``p_k`` (unit loads).

    ``terms`` is a tuple of ``(coefficient, law)``; the coefficients must sum to 1 and the
    combined pressure must be non-negative everywhere (the caller's responsibility: see
    :func:`rim_weighted_law`).
    """

    terms: tuple

    def __post_init__(self):
        total = sum(c for c, _ in self.terms)
        if abs(total - 1.0) > 1e-9:
            raise ValueError(f"coefficients must sum to 1 (got {total})")

    @property
    def axisymmetric(self) -> bool:  # type: ignore[override]
        return all(law.axisymmetric for _, law in self.terms)

    @property
    def homogeneous(self) -> bool:  # type: ignore[override]
        return all(law.homogeneous for _, law in self.terms)

    def wrench(self, vx, vy, omega):
        acc = None
        for c, law in self.terms:
            w = [c * np.asarray(q, dtype=float) for q in law.wrench(vx, vy, omega)]
            acc = w if acc is None else [a + q for a, q in zip(acc, w)]
        return _out(*acc)

    def symbolic(self, vx, vy, omega):
        acc = None
        for c, law in self.terms:
            w = [c * q for q in law.symbolic(vx, vy, omega)]
            acc = w if acc is None else [a + q for a, q in zip(acc, w)]
        return tuple(acc)


def rim_weighted_law(outer: FrictionLaw, inner: FrictionLaw, rim: float) -> LinearCombinationFriction:
    """Pressure moved between the rim and the centre of a footprint, exactly.

    ``outer`` is the uniform footprint's law, ``inner`` that of the uniform footprint scaled by
    1/2 about its centre (a quarter of the area). The pressure is ``(1 - rim) U + rim A``, U the
    uniform pressure and A the uniform pressure on the outer band (footprint minus the half-size
    one), i.e. ``(1 + rim/3) W_outer - (rim/3) W_inner`` in wrenches. ``rim`` in [-3, 1]: 1 puts
    all the load on the band, 0 is uniform, -3 puts it all on the central half-size footprint.
    """
    if not -3.0 <= rim <= 1.0:
        raise ValueError(f"rim must be in [-3, 1] (got {rim})")
    return LinearCombinationFriction(((1 + rim / 3, outer), (-rim / 3, inner)))


@dataclass(frozen=True, eq=False)
class SpeedDependentFriction(FrictionLaw):
    """``inner`` with the coefficient mu (1 + beta s), s = sqrt(|v|^2 + (rho omega)^2) (m/s).

    ``beta`` in s/m; the factor is kept >= ``floor`` so that friction never vanishes or pulls.
    """

    inner: FrictionLaw
    beta: float
    rho: float
    floor: float = 0.05
    homogeneous: bool = False

    @property
    def axisymmetric(self) -> bool:  # type: ignore[override]
        return self.inner.axisymmetric

    @property
    def heading_dependent(self) -> bool:  # type: ignore[override]
        return self.inner.heading_dependent

    def factor(self, vx, vy, omega):
        s = np.sqrt(np.asarray(vx, float) ** 2 + np.asarray(vy, float) ** 2 + (self.rho * np.asarray(omega, float)) ** 2)
        return np.maximum(self.floor, 1.0 + self.beta * s)

    def wrench(self, vx, vy, omega):
        k = self.factor(vx, vy, omega)
        return _out(*(k * np.asarray(q, float) for q in self.inner.wrench(vx, vy, omega)))

    def wrench_at(self, theta, vx, vy, omega):
        k = self.factor(vx, vy, omega)
        return _out(*(k * np.asarray(q, float) for q in self.inner.wrench_at(theta, vx, vy, omega)))


@dataclass(frozen=True, eq=False)
class LoadTransferFriction(FrictionLaw):
    """``inner`` with its pressure tilted forward by the braking moment (see the module notes).

    ``points`` (N, 2) and ``weights`` (N,): the nominal pressure about the centre of mass (a
    quadrature of ``inner``'s); ``com_height`` m; ``mu`` the table friction (the shift is
    ``com_height * mu * |f|``); ``iterations`` of the fixed point.
    """

    inner: FrictionLaw
    points: np.ndarray
    weights: np.ndarray
    com_height: float
    mu: float
    iterations: int = 4
    axisymmetric: bool = False

    def __post_init__(self):
        p, w = np.asarray(self.points, float), np.asarray(self.weights, float)
        cp = w @ p
        q = p - cp
        S = (w[:, None] * q).T @ q  # second moment of the pressure about its centre
        object.__setattr__(self, "_q", q)
        object.__setattr__(self, "_cp", cp)
        object.__setattr__(self, "_Sinv", np.linalg.inv(S))

    def centre_of_pressure(self, vx, vy, omega) -> np.ndarray:
        """Centre of pressure (..., 2) about the centre of mass, body frame (m), after the tilt."""
        return self._solve(vx, vy, omega)[1]

    def _solve(self, vx, vy, omega):
        ux, uy = element_directions(self.points, vx, vy, omega)
        f0 = [np.asarray(q, float) for q in self.inner.wrench(vx, vy, omega)]
        f = f0
        hm = self.com_height * self.mu
        cp = np.broadcast_to(self._cp, np.shape(f0[0]) + (2,))
        for _ in range(self.iterations):
            c = np.stack([-hm * f[0], -hm * f[1]], axis=-1) + self._cp  # wanted centre of pressure
            b = (c - self._cp) @ self._Sinv.T  # linear tilt p_i = w_i (1 + b . q_i)
            tilt = 1.0 + b @ self._q.T
            dw = self.weights * (np.maximum(tilt, 0.0) - 1.0)
            extra = support_wrench(self.points, dw, ux, uy)
            f = [a + e for a, e in zip(f0, extra)]
            cp = c
        return f, cp

    def wrench(self, vx, vy, omega):
        return _out(*self._solve(vx, vy, omega)[0])


@dataclass(frozen=True, eq=False)
class AnisotropicFriction(FrictionLaw):
    """``inner`` on a table whose coefficient depends on the world sliding direction psi:
    ``mu (1 + eps_c cos 2 psi + eps_s sin 2 psi)`` per support element (``points`` about the
    centre of mass, ``weights`` the nominal pressure)."""

    inner: FrictionLaw
    points: np.ndarray
    weights: np.ndarray
    eps_c: float
    eps_s: float
    axisymmetric: bool = False
    heading_dependent: bool = True

    def wrench(self, vx, vy, omega):
        return self.wrench_at(0.0, vx, vy, omega)

    def wrench_at(self, theta, vx, vy, omega):
        ux, uy = element_directions(self.points, vx, vy, omega)
        th = np.asarray(theta, float)[..., None]
        c2, s2 = np.cos(2 * th), np.sin(2 * th)
        # cos 2psi, sin 2psi of the world direction psi = theta + body direction
        cb, sb = ux * ux - uy * uy, 2 * ux * uy
        cos2, sin2 = rotate(c2, s2, cb, sb)
        dw = self.weights * (self.eps_c * cos2 + self.eps_s * sin2)
        extra = support_wrench(self.points, dw, ux, uy)
        base = self.inner.wrench(vx, vy, omega)
        return _out(*(np.asarray(a, float) + e for a, e in zip(base, extra)))


@dataclass(frozen=True, eq=False)
class TiltedTable(FrictionLaw):
    """``inner`` on a table with small world slopes ``(slope_x, slope_y)`` (rad, the height
    rises along +x by slope_x): gravity adds the world force ``-M g (slope_x, slope_y)``, i.e.
    ``-(slope_x, slope_y) / mu`` per unit mu M g. The body comes to rest only if mu exceeds the
    slope."""

    inner: FrictionLaw
    slope_x: float
    slope_y: float
    mu: float
    axisymmetric: bool = False
    heading_dependent: bool = True

    def wrench(self, vx, vy, omega):
        return self.wrench_at(0.0, vx, vy, omega)

    def wrench_at(self, theta, vx, vy, omega):
        fx, fy, t = (np.asarray(q, float) for q in self.inner.wrench(vx, vy, omega))
        gx, gy = -np.sin(self.slope_x) / self.mu, -np.sin(self.slope_y) / self.mu
        c, s = np.cos(theta), np.sin(theta)
        bx, by = unrotate(c, s, gx, gy)  # the world force in the body frame
        return _out(fx + bx, fy + by, t + 0.0 * fx)
