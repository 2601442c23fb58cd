"""A cheap proof that no robust plan of N taps exists: necessary conditions as a linear program.

The robust NLP (:mod:`taptraj.nlp.statement`, margins as constraints, axisymmetric objects)
asks of taps k = 1 .. N with distances ``d_k >= 0`` (m) and rotations ``a_k`` (rad), S the
reachable cone's half-width (rad/m), ``c`` the confidence, ``sigma_d = sqrt(sigma_t^2 +
sigma_l^2)``, ``sigma_r`` the error model's relative errors and ``kappa = 1 - CLEARANCE``:

* each tap inside the reachable cone, ``|a_k| <= S d_k``;
* the re-aimed taps' sizes, ``D_1 = d_1``, ``D_k = d_k + c sigma_d D_{k-1}`` and ``B_1 = |a_1|``,
  ``B_k = |a_k| + c sigma_r B_{k-1}`` (the ellipses are sized from them);
* after each tap but the last, the next one's cone slack covers the worst case over the ellipse,
  ``kappa S d_{k+1} - |a_{k+1}| >= c sqrt((S sigma_d D_k)^2 + (sigma_r B_k)^2)``, so it is at
  least ``c (S sigma_d D_k cos t + sigma_r B_k sin t)`` for every t in [0, 90 deg] (:data:`CUTS`);
* the last ellipse inside the tolerance: ``|miss| + c sigma_d D_N <= kappa tol_p`` and
  ``|sum a_k - rotation| + c sigma_r B_N <= kappa tol_h``; the taps' distances add up to at least
  the distance moved less the miss (the triangle inequality), ``sum d_k >= D - kappa tol_p + c
  sigma_d D_N``.

These are linear in ``(d, a, |a|, D, B)`` (``D_k`` and ``B_k`` enter as lower bounds: every
condition asks them small): if :func:`scipy.optimize.linprog` finds them infeasible, so is the
robust NLP with N taps (IPOPT, on such a tap count, ran to its iteration cap instead of saying
so). Feasible bounds prove nothing; the NLP then decides.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linprog

from taptraj.nlp.statement import CLEARANCE

#: the angles t of the cuts ``sqrt(x^2 + y^2) >= x cos t + y sin t`` (a polygon under the margin's circle)
CUTS = np.radians(np.arange(0.0, 90.1, 7.5))


def robust_taps_possible(n: int, distance: float, rotation: float, tolerance: tuple[float, float],
                         errors, cone_slope: float) -> bool:
    """Whether the necessary conditions above hold for ``n`` taps.

    ``distance`` (m) and ``rotation`` (rad) from start to goal, ``tolerance`` (position m, heading
    rad), ``errors`` the :class:`~taptraj.problem.ErrorModel` (``translation``, ``rotation``,
    ``lateral``, ``confidence``), ``cone_slope`` S (rad/m).
    """
    tol_p, tol_h = tolerance
    keep = 1 - CLEARANCE
    c = float(errors.confidence)
    sd, sr = c * math.hypot(errors.translation, errors.lateral), c * float(errors.rotation)
    S = float(cone_slope)
    # variables: d_1..d_n, a_1..a_n, b_1..b_n (b_k >= |a_k|), D_1..D_n, B_1..B_n (re-aimed sizes),
    # m (>= |sum a - rotation|)
    nv = 5 * n + 1
    d, a, b = (lambda k: k), (lambda k: n + k), (lambda k: 2 * n + k)
    D, B, m = (lambda k: 3 * n + k), (lambda k: 4 * n + k), 5 * n
    rows, rhs = [], []

    def le(coeffs: dict, value: float) -> None:
        row = np.zeros(nv)
        for i, q in coeffs.items():
            row[i] += q
        rows.append(row)
        rhs.append(value)

    for k in range(n):
        le({a(k): 1, b(k): -1}, 0.0)  # |a_k| <= b_k
        le({a(k): -1, b(k): -1}, 0.0)
        le({b(k): 1, d(k): -S}, 0.0)  # the reachable cone
        # D_k >= d_k + sd D_{k-1}, B_k >= b_k + sr B_{k-1}
        le({d(k): 1, D(k): -1, **({D(k - 1): sd} if k else {})}, 0.0)
        le({b(k): 1, B(k): -1, **({B(k - 1): sr} if k else {})}, 0.0)
        if k + 1 < n:  # the next tap's cone slack covers this tap's ellipse: sqrt(x^2 + y^2) >= x cos t + y sin t
            for t in CUTS:
                le({b(k + 1): 1, d(k + 1): -keep * S, D(k): S * sd * math.cos(t), B(k): sr * math.sin(t)}, 0.0)
    total = {a(k): 1 for k in range(n)}
    le({**total, m: -1}, rotation)  # m >= |sum a - rotation|
    le({**{a(k): -1 for k in range(n)}, m: -1}, -rotation)
    le({m: 1, B(n - 1): sr}, keep * tol_h)  # the last ellipse in heading
    le({D(n - 1): sd}, keep * tol_p)  # ... and in position
    le({**{d(k): -1.0 for k in range(n)}, D(n - 1): sd}, keep * tol_p - distance)  # sum d >= D - kappa tol_p + sd D_N
    bounds = [(0, None)] * n + [(None, None)] * n + [(0, None)] * (3 * n) + [(0, None)]
    res = linprog(np.zeros(nv), A_ub=np.array(rows), b_ub=np.array(rhs), bounds=bounds, method="highs")
    return res.status != 2  # 2: infeasible (anything else, including a solver hiccup, proves nothing)
