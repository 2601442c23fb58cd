"""Planar impact with friction: the forward model of striking a resting object (Routh's method).

Notation (paper §2.2; Routh's method as presented by Wang & Mason, 1992). The object (mass M,
inertia I about its centre of mass) rests on the table; table friction gives no impulse
during the instantaneous impact. A striker of mass m (possibly ``inf``) moving with velocity
``u`` (world frame, m/s) touches it at a boundary point ``r`` (m, relative to the centre of
mass, world frame) with the contact normal ``n`` pointing **into** the object and the tangent
``t = z x n``. Contact coordinates are ``(normal, tangential)`` components on ``(n, t)``.

* The impulse ``P`` (N s) acts on the object, ``-P`` on the striker. The relative velocity of
  the striker's contact point over the object's is ``c(P) = u - K P`` with the contact-space
  inverse mass ``K`` of :mod:`taptraj.model.impulse`.
* Coulomb friction with coefficient ``mu`` (striker on object): while the contact slips
  (``c_t != 0``) the impulse grows along the cone edge ``dP_t = sign(c_t) mu dP_n``; when
  ``c_t`` reaches 0 the contact sticks (``c_t`` stays 0) if the sticking line's slope
  ``|K_nt / K_tt|`` is at most ``mu``, else slip reverses. Compression ends when ``c_n = 0``.
* Poisson's restitution ``e``: the total normal impulse is ``(1 + e)`` times the normal
  impulse at the end of compression.
* The object's initial twist: ``v0 = P / M`` (centre-of-mass velocity, world frame),
  ``omega0 = (r x P) / I`` (rad/s, counter-clockwise positive).

The friction cone is :mod:`taptraj.model.friction_cone`; the inverse impact (which strike gives a
wanted twist) and the velocity ratios one tap can produce are in :mod:`taptraj.inverse.impact`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from taptraj.errors import InfeasibleError, SolveError
from taptraj.geometry import perp
from taptraj.model.friction_cone import cone_half_angle
from taptraj.model.impulse import contact_inverse_mass_nt, contact_matrix, impulse_twist
from taptraj.model.shapes import Body, com_world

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
        return cone_half_angle(self.mu)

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


def routh_impulse_decoupled(k_n: float, k_t: float, u, mu: float, restitution: float
                            ) -> tuple[np.ndarray, np.ndarray, bool]:
    """Routh's method in closed form when the contact inverse mass is diagonal, ``K = diag(k_n, k_t)``.

    ``K_nt = 0`` when the contact normal passes through the centre of mass (every contact of a disk
    whose centre of mass is its centre). The normal impulse is ``P_n = (1 + e) u_n / k_n``
    (compression ends at ``u_n / k_n``; Poisson's hypothesis); the tangential impulse grows along
    the cone edge while the contact slips, and since the sticking line (``K_nt = 0``) lies inside
    every cone the contact sticks once the slip stops: ``P_t = sign(u_t) min(mu P_n, |u_t| / k_t)``.
    :func:`routh_impulse` follows the same path step by step (the tests check they agree).

    Parameters
    ----------
    k_n, k_t : float
        The diagonal of K in contact coordinates (1/kg).
    u : array_like, shape (2,)
        Relative velocity of striker over object at the contact before impact, ``(u_n, u_t)`` (m/s).
    mu, restitution : float

    Returns
    -------
    impulse : ndarray, shape (2,)
        ``(P_n, P_t)`` (N s).
    jacobian : ndarray, shape (2, 2)
        ``d(P_n, P_t) / d(u_n, u_t)`` (kg), constant within the mode.
    sticking : bool
        Whether the contact stuck (else it slid throughout, on the cone's edge).
    """
    un, ut = (float(q) for q in u)
    e1 = 1.0 + restitution
    pn = e1 * un / k_n
    sign = math.copysign(1.0, ut) if ut != 0 else 0.0
    sticking = mu * pn >= abs(ut) / k_t
    if sticking:  # the slip stops before the impact ends: c_t = 0 from then on
        return np.array([pn, ut / k_t]), np.array([[e1 / k_n, 0.0], [0.0, 1.0 / k_t]]), True
    return (np.array([pn, sign * mu * pn]), np.array([[e1 / k_n, 0.0], [sign * mu * e1 / k_n, 0.0]]), False)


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
    K = contact_matrix(contact_inverse_mass_nt(mass, inertia, r, n, striker.mass))
    u = np.asarray(velocity, dtype=float)
    uc = B.T @ u
    if not uc[0] > 0:
        raise InfeasibleError("the striker does not approach the contact "
                              "(its velocity points out of the object)")
    ci = routh_impulse(K, uc, striker.mu, striker.restitution)
    P = B @ ci.impulse
    after = u if math.isinf(striker.mass) else u - P / striker.mass
    vx, vy, omega = impulse_twist(mass, inertia, r, P)
    return Impact(P, r, n, u, after, np.array([vx, vy]), float(omega), ci.mode, ci.compression,
                  ci.energy_loss, ci.path)


def impact_on_body(body: Body, pose, point, normal, velocity, striker: Striker) -> Impact:
    """:func:`planar_impact` for ``body`` at footprint pose ``pose`` hit at world ``point``."""
    return planar_impact(body.mass, body.inertia, np.asarray(point, float) - com_world(body, pose),
                         normal, velocity, striker)
