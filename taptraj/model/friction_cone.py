"""The friction cone of a tap: the impulses a striker can apply at one contact (paper §2.2).

Coulomb friction with coefficient ``mu`` (striker on object) bounds the impulse's direction to
within ``atan(mu)`` of the inward contact normal; the impulse's size is free. Two forms of the one
cone, for two uses:

* angles (:func:`in_cone`, :class:`FrictionCone`): a world direction (rad) against the normal's
  angle, for the geometric code (velocity ratios, the inverse impact, reachable cones);
* linear slacks (:func:`friction_cone_slacks`): ``mu P_n -+ P_t >= 0``, on numbers or CasADi
  expressions, for the NLP, where the impulse itself is the unknown.

An impulse along world angle ``a`` at contact offset ``r`` (m from the centre of mass) gives the
object the velocity ratio ``omega0 / |v0| = (r x P_hat) / rho^2`` (rad/m), ``rho^2 = I / M``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taptraj.geometry import cross, wrap_angle
from taptraj.model.contact import BoundaryPoint
from taptraj.model.impulse import impulse_contact_components
from taptraj.model.shapes import Body, com_world

#: angles (rad) closer than this to a friction-cone edge count as on it (inside the cone)
ANGLE_TOL = 1e-10


def cone_half_angle(mu: float) -> float:
    """Half-angle (rad) of the friction cone of coefficient ``mu``: ``atan(mu)``."""
    return math.atan(mu)


def in_cone(direction, normal_angle, half_angle: float, tol: float = ANGLE_TOL):
    """Whether world angle ``direction`` (rad) lies within ``half_angle`` (+ ``tol``) of ``normal_angle``:
    a bool for numbers, a bool array for arrays (broadcast)."""
    return abs(wrap_angle(direction - normal_angle)) <= half_angle + tol


def velocity_ratio(offset, direction, rho2: float) -> float:
    """``omega0 / |v0|`` (rad/m) of an impulse along the unit vector ``direction`` (2,) acting at
    ``offset`` (2,) from the centre of mass (m), ``rho2 = I / M`` (m^2): ``(offset x P_hat) / rho2``."""
    return cross(offset, direction) / rho2


def friction_cone_slacks(impulse, normal, mu):
    """``(mu P_n - P_t, mu P_n + P_t)``: both >= 0 exactly when the impulse lies in the friction
    cone at a contact with inward normal ``normal`` (linear in the impulse). numpy or CasADi."""
    pn, pt = impulse_contact_components(impulse, normal)
    return mu * pn - pt, mu * pn + pt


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
        return cone_half_angle(self.mu)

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
        return velocity_ratio(self.offset, (math.cos(direction), math.sin(direction)), self.rho2)

    def contains(self, direction: float, tol: float = ANGLE_TOL) -> bool:
        """Whether an impulse along world angle ``direction`` lies in the cone."""
        return in_cone(direction, self.normal_angle, self.half_angle, tol)

    def sample(self, n: int = 33) -> tuple[np.ndarray, np.ndarray]:
        """Directions (n,) rad across the cone and their velocity ratios (n,) rad/m."""
        lo, hi = self.direction_range
        a = np.linspace(lo, hi, n)
        return a, np.array([self.ratio(q) for q in a])


def friction_cone(body: Body, pose, contact: BoundaryPoint, mu: float, normal=None) -> FrictionCone:
    """The :class:`FrictionCone` at a boundary point (``normal`` overrides the point's own)."""
    n = contact.normal if normal is None else np.asarray(normal, float)
    return FrictionCone(contact.point, n, mu, contact.point - com_world(body, pose), body.rho2)


def disk_ratio_limit(radius: float, rho2: float, mu: float) -> float:
    """Largest |omega0| / |v0| (rad/m) a tap can give a disk whose centre of mass is its centre.

    Every contact normal of a disk passes through its centre, so spin comes only from the
    friction component: ``|d| <= R sin(atan mu)`` and the ratio is ``d / rho2``. For the
    uniform disk (``rho2 = R^2 / 2``): ``R omega0 / |v0| <= 2 mu / sqrt(1 + mu^2)``.
    """
    return radius * mu / math.sqrt(1 + mu * mu) / rho2
