"""A support point that sticks: the slide pivots about it (Filippov sliding on the friction law).

Point supports (legs, feet: :class:`~taptraj.model.friction.PointSupportFriction`) make the
friction law discontinuous at the twists whose instantaneous centre of rotation lies on a
support point j: there point j's velocity vanishes and its Coulomb force may be anything up to
``w_j mu M g`` in size. When that force can hold the point still, the other points' friction
drives nearby twists onto the pivot from every side and the object turns about the leg; an
explicit integrator cannot settle on the discontinuity and chatters with ever smaller steps.
This module solves the pivot in closed form; :func:`taptraj.model.sliding.slide` switches to it
when the twist reaches a pivot that holds (:func:`pivot_event`).

Frames and units as in :mod:`taptraj.model.friction`: body frame, support points ``r_i`` about
the centre of mass (m), forces per unit nominal friction ``mu M g``, ``k = mu g``, ``c`` the
torque scale (paper §2.3), ``rho2 = I / M``. Pivoting about ``r_j`` with spin ``omega``, the
twist is ``v = -omega z x r_j`` and the other points slide along
``u_i = sign(omega) z x (r_i - r_j) / |r_i - r_j|``, giving their force ``f_o`` and torque
``t_o``. Holding point j still (its acceleration vanishes) with the unknown pivot force ``f_j``:

    k (f_o + f_j) = -alpha z x r_j + omega^2 r_j,     rho2 alpha = k c (t_o + r_j x f_j),

so ``alpha = c k (t_o - r_j x f_o) / (rho2 + c |r_j|^2)`` is constant while the pivot holds
(``r_j x r_j = 0``), and ``f_j = A + omega^2 B`` is affine in ``omega^2`` with
``A = -(alpha z x r_j) / k - f_o`` and ``B = r_j / k``. The pivot holds while
``|f_j| <= w_j``; ``|f_j|`` is convex in ``omega^2``, so it holds all the way to rest when it
holds now and at ``omega = 0``, and otherwise breaks away at the ``omega`` where
``|f_j| = w_j``. Meanwhile the spin falls linearly, ``omega(t) = omega_a + alpha t``, and the
body turns about the pivot point, which is fixed in the world, by ``omega_a^2 / (2 |alpha|)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taptraj.model.friction import PointSupportFriction, TorqueScaled
from taptraj.geometry import perp, rotate, rotation, unrotate
from taptraj.model.slider import Slider


@dataclass(frozen=True)
class PointSupport:
    """The point masses of a friction law: ``points`` (N, 2) about the COM (m, body frame),
    ``weights`` (N,) summing to 1, and the torque scale ``c`` applied to their torque."""

    points: np.ndarray
    weights: np.ndarray
    torque_scale: float = 1.0


def point_support_of(slider: Slider) -> PointSupport | None:
    """The slider's support points if its law is a (torque-scaled) point support, else None
    (closed-form laws of continuous pressure have no point that can stick)."""
    law, c = slider.friction, 1.0
    if isinstance(law, TorqueScaled):
        law, c = law.inner, law.scale
    if not isinstance(law, PointSupportFriction):
        return None
    return PointSupport(np.asarray(law.points, float), np.asarray(law.weights, float), float(c))


@dataclass(frozen=True)
class Pivot:
    """Pivoting about support point ``index`` at ``point`` (2,) (m about the COM, body frame)
    with spin of sign ``sign``: constant angular acceleration ``alpha`` (rad/s^2, opposing the
    spin) and the pivot force ``A + omega^2 B`` (per unit mu M g, body frame) against its
    limit ``weight``."""

    index: int
    point: np.ndarray
    sign: float
    alpha: float
    A: np.ndarray
    B: np.ndarray
    weight: float

    def force(self, omega: float) -> float:
        """|f_j| per unit mu M g at spin ``omega`` (rad/s)."""
        return float(np.hypot(*(self.A + omega * omega * self.B)))

    def holds(self, omega: float, slack: float = 1e-12) -> bool:
        """Whether the pivot's friction can hold it still at spin ``omega``."""
        return self.force(omega) <= self.weight * (1 + slack)

    def holds_on(self, omega: float) -> bool:
        """Whether the pivot holds at spin ``omega`` and a little slower (not at its breakaway)."""
        return self.holds(omega) and self.holds(omega * (1 - 1e-6))

    def breakaway(self, omega: float) -> float:
        """The |spin| (rad/s) below ``|omega|`` at which the pivot stops holding (0 if it holds to rest)."""
        if self.holds(0.0):
            return 0.0
        # |A + q B|^2 = w^2, q = omega^2: a quadratic; the largest root below omega^2
        a, b, c = self.B @ self.B, 2 * self.A @ self.B, self.A @ self.A - self.weight**2
        disc = max(b * b - 4 * a * c, 0.0)
        roots = [q for q in ((-b + s * math.sqrt(disc)) / (2 * a) for s in (1, -1)) if 0 <= q <= omega * omega]
        return math.sqrt(max(roots)) if roots else abs(omega)


def pivot_about(slider: Slider, support: PointSupport, j: int, sign: float) -> Pivot:
    """The :class:`Pivot` about support point ``j`` for spin of sign ``sign`` (the formulas above)."""
    r = support.points
    w = support.weights
    rj = r[j]
    d = np.delete(r, j, axis=0) - rj
    wo = np.delete(w, j)
    dist = np.hypot(d[:, 0], d[:, 1])
    keep = dist > 0  # points that coincide with the pivot stick with it
    u = sign * np.column_stack([-d[keep, 1], d[keep, 0]]) / dist[keep, None]
    ri = np.delete(r, j, axis=0)[keep]
    f_o = -(wo[keep] @ u)
    t_o = -float(wo[keep] @ (ri[:, 0] * u[:, 1] - ri[:, 1] * u[:, 0]))
    k = slider.mu * slider.g
    c = support.torque_scale
    rho2 = slider.body.rho2
    alpha = c * k * (t_o - (rj[0] * f_o[1] - rj[1] * f_o[0])) / (rho2 + c * float(rj @ rj))
    A = -alpha * perp(rj) / k - f_o
    return Pivot(j, rj.copy(), float(sign), float(alpha), A, rj / k, float(w[j]))


def pivot_event(slider: Slider, s0: float, eps: float):
    """An event for :func:`scipy.integrate.solve_ivp` on the log-speed state of
    :mod:`taptraj.model.sliding` that reaches zero when the twist comes within ``eps`` (relative
    to the speed norm) of a pivot that holds; None if the slider has no support points.

    The returned callable has ``.terminal = True`` and ``.pivot(y, u, tol)``, which names the
    pivot (:class:`Pivot`) that holds within ``tol`` of the state ``y`` at ``u``, or None.
    """
    support = point_support_of(slider)
    if support is None:
        return None
    rho = slider.rho
    pts = support.points
    cache: dict[tuple[int, float], Pivot] = {}

    def nearest(y, u):
        n = y[3:6] / math.sqrt(y[3] ** 2 + y[4] ** 2 + y[5] ** 2)
        c, s = math.cos(y[2]), math.sin(y[2])
        vb = unrotate(c, s, n[0], n[1])
        om = n[2] / rho  # spin per unit speed norm
        # velocity of each support point (per unit speed norm): v + omega z x r_i
        sp = np.hypot(vb[0] - om * pts[:, 1], vb[1] + om * pts[:, 0])
        j = int(np.argmin(sp))
        return j, float(sp[j]), om

    def event(u, y):
        j, miss, om = nearest(y, u)
        if miss > 1e3 * eps or om == 0:
            return 1.0
        p = _pivot(j, math.copysign(1.0, om))
        return miss - eps if p.holds(s0 * math.exp(-u) * om) else 1.0

    def _pivot(j, sign):
        key = (j, sign)
        if key not in cache:
            cache[key] = pivot_about(slider, support, j, sign)
        return cache[key]

    def pivot(y, u, tol: float = 1e3 * eps) -> Pivot | None:
        j, miss, om = nearest(y, u)
        if miss > tol or om == 0:
            return None
        p = _pivot(j, math.copysign(1.0, om))
        return p if p.holds_on(s0 * math.exp(-u) * om) else None

    event.terminal = True
    event.pivot = pivot
    return event


@dataclass(frozen=True)
class PivotSegment:
    """A pivot from time ``t0`` (s) with COM pose ``com0`` (3,) (world), spin ``omega0`` (rad/s)
    about the world point ``centre`` (2,), decelerating at ``alpha`` until ``|omega| = omega_end``."""

    pivot: Pivot
    t0: float
    com0: np.ndarray
    omega0: float
    centre: np.ndarray
    omega_end: float

    @property
    def duration(self) -> float:
        return (abs(self.omega0) - self.omega_end) / abs(self.pivot.alpha)

    @property
    def t_end(self) -> float:
        return self.t0 + self.duration

    def slip_direction(self) -> np.ndarray:
        """World unit vector along which the pivot point starts to slip when it breaks away:
        against the friction force it needs there (which has reached its limit)."""
        f = self.pivot.A + self.omega_end**2 * self.pivot.B
        turn = self.com0[2] + self.omega0 * self.duration + self.pivot.alpha * self.duration**2 / 2
        return -(rotation(float(turn)) @ f) / max(float(np.hypot(*f)), 1e-300)

    def at(self, times) -> tuple[np.ndarray, np.ndarray]:
        """COM poses (N, 3) and world twists (N, 3) at ``times`` (s) within the segment."""
        tau = np.clip(np.asarray(times, float) - self.t0, 0.0, self.duration)
        alpha = self.pivot.alpha
        om = self.omega0 + alpha * tau
        turn = self.omega0 * tau + alpha * tau**2 / 2
        c, s = np.cos(turn), np.sin(turn)
        d0 = self.com0[:2] - self.centre
        d = np.column_stack(rotate(c, s, d0[0], d0[1]))
        com = np.column_stack([self.centre + d, self.com0[2] + turn])
        twist = np.column_stack([-om * d[:, 1], om * d[:, 0], om])
        return com, twist


def start_pivot(slider: Slider, pivot: Pivot, com_pose: np.ndarray, omega: float, t0: float) -> PivotSegment:
    """The :class:`PivotSegment` from COM pose ``com_pose`` (3,) (world) at spin ``omega`` and time ``t0``."""
    centre = com_pose[:2] + rotation(float(com_pose[2])) @ pivot.point
    return PivotSegment(pivot, t0, np.asarray(com_pose, float).copy(), float(omega), centre,
                        pivot.breakaway(omega))
