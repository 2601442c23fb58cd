"""A cheap proof that no robust plan of N taps exists: necessary conditions as a linear program.

The robust NLP (:mod:`taptraj.nlp.transcription`, margins as constraints, axisymmetric objects)
asks of taps k = 1 .. N with distances ``d_k >= 0`` (m) and rotations ``a_k`` (rad), S the
reachable cone's half-width (rad/m), ``c`` the confidence and ``sigma_d = sqrt(sigma_t^2 +
sigma_l^2)``, ``sigma_r`` the error model's relative errors:

* each tap inside the reachable cone, ``|a_k| <= S d_k``;
* after each tap but the last, the next one's cone slack covers the worst case over the ellipse,
  ``S d_{k+1} - |a_{k+1}| >= c sqrt((S sigma_d d_k)^2 + (sigma_r a_k)^2)``, so it is at least
  each of ``c S sigma_d d_k`` and ``c sigma_r |a_k|``;
* the last ellipse inside the tolerance: ``|miss| + c sigma_d d_N <= tol_p`` and
  ``|sum a_k - rotation| + c sigma_r |a_N| <= tol_h``; the taps' distances add up to at least the
  distance moved less the miss (the triangle inequality), ``sum d_k >= D - tol_p + c sigma_d d_N``.

These are linear in ``(d, a, |a|)``: if :func:`scipy.optimize.linprog` finds them infeasible, so
is the robust NLP with N taps (IPOPT, on such a tap count, ran to its iteration cap instead of
saying so). Feasible bounds prove nothing; the NLP then decides.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linprog


def robust_taps_possible(n: int, distance: float, rotation: float, tolerance: tuple[float, float],
                         errors, cone_slope: float) -> bool:
    """Whether the necessary conditions above hold for ``n`` taps.

    ``distance`` (m) and ``rotation`` (rad) from start to goal, ``tolerance`` (position m, heading
    rad), ``errors`` the :class:`~taptraj.problem.ErrorModel` (``translation``, ``rotation``,
    ``lateral``, ``confidence``), ``cone_slope`` S (rad/m).
    """
    tol_p, tol_h = tolerance
    c = float(errors.confidence)
    sd, sr = c * math.hypot(errors.translation, errors.lateral), c * float(errors.rotation)
    S = float(cone_slope)
    # variables: d_1..d_n, a_1..a_n, b_1..b_n (b_k >= |a_k|), m (>= |sum a - rotation|)
    nv = 3 * n + 1
    d, a, b, m = (lambda k: k), (lambda k: n + k), (lambda k: 2 * n + k), 3 * n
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
        if k + 1 < n:  # the next tap's cone slack covers this tap's ellipse
            le({b(k + 1): 1, d(k + 1): -S, d(k): S * sd}, 0.0)
            le({b(k + 1): 1, d(k + 1): -S, b(k): sr}, 0.0)
    total = {a(k): 1 for k in range(n)}
    le({**total, m: -1}, rotation)  # m >= |sum a - rotation|
    le({**{a(k): -1 for k in range(n)}, m: -1}, -rotation)
    le({m: 1, b(n - 1): sr}, tol_h)  # the last ellipse in heading
    le({d(n - 1): sd}, tol_p)  # ... and in position
    le({**{d(k): -1.0 for k in range(n)}, d(n - 1): sd - 1}, tol_p - distance)  # sum d >= D - tol_p + sd d_N
    bounds = [(0, None)] * n + [(None, None)] * n + [(0, None)] * n + [(0, None)]
    res = linprog(np.zeros(nv), A_ub=np.array(rows), b_ub=np.array(rhs), bounds=bounds, method="highs")
    return res.status != 2  # 2: infeasible (anything else, including a solver hiccup, proves nothing)
