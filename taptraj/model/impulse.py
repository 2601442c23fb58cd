"""Impulse relations of a tap, written once on plain numbers or CasADi expressions (no branches).

Notation as in :mod:`taptraj.model.impact`: an object of mass M (kg) and inertia I about its
centre of mass (kg m^2) at rest; a striker of mass m (``inf`` allowed) touching it at offset
``r`` (2,) from the centre of mass (m, world frame) with the inward unit normal ``n`` and the
tangent ``t = z x n``; the impulse ``P`` (2,) N s on the object. Contact coordinates are the
components on ``(n, t)``.

* Contact inverse mass ``K = (1/M + 1/m) I2 + r_perp r_perp^T / I`` (1/kg), ``r_perp = z x r``
  (:func:`contact_inverse_mass_nt`; :func:`contact_inverse_mass` is the same matrix in world
  coordinates).
* Impulse to twist ``v0 = P / M``, ``omega0 = (r x P) / I`` (:func:`impulse_twist`).
* The striker velocity whose impact gives a wanted impulse when the contact sticks
  (:func:`striker_velocity_for_impulse`).

The friction cone of these impulses is :mod:`taptraj.model.friction_cone`. The forward model
(Routh's method, :mod:`taptraj.model.impact`) and the NLP (:mod:`taptraj.nlp`) evaluate these
same functions; the tests check them against Routh's method.
"""

from __future__ import annotations

import math

import numpy as np


def translational_inverse_mass(mass: float, striker_mass: float = math.inf) -> float:
    """``1/M + 1/m`` (1/kg): the inverse mass of the pair along any direction through the centre
    of mass (``m = inf``: a striker whose velocity the impact does not change)."""
    return 1.0 / mass + (0.0 if math.isinf(striker_mass) else 1.0 / striker_mass)


def contact_inverse_mass_nt(mass, inertia, r, normal, striker_mass: float = math.inf):
    """``(K_nn, K_nt, K_tt)`` (1/kg): the contact-space inverse mass for the contact offset ``r``
    and inward unit normal ``normal`` (world frame). numpy or CasADi."""
    a = translational_inverse_mass(mass, striker_mass)
    rpx, rpy = -r[1], r[0]  # r_perp = z x r
    rn = rpx * normal[0] + rpy * normal[1]
    rt = -rpx * normal[1] + rpy * normal[0]
    return a + rn * rn / inertia, rn * rt / inertia, a + rt * rt / inertia


def contact_inverse_mass(mass: float, inertia: float, r, striker_mass: float = math.inf) -> np.ndarray:
    """The world-frame matrix K (2, 2) (1/kg) of :func:`contact_inverse_mass_nt` (its components
    on the world axes: the normal ``(1, 0)``)."""
    kxx, kxy, kyy = contact_inverse_mass_nt(mass, inertia, np.asarray(r, float), (1.0, 0.0), striker_mass)
    return np.array([[kxx, kxy], [kxy, kyy]])


def contact_matrix(K_nt) -> np.ndarray:
    """``(K_nn, K_nt, K_tt)`` as the symmetric matrix (2, 2) in contact coordinates."""
    knn, knt, ktt = (float(q) for q in K_nt)
    return np.array([[knn, knt], [knt, ktt]])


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
