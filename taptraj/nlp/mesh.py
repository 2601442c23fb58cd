"""The collocation mesh in log-speed time u = ln(s0 / s) on which every slide is transcribed.

Notation. A slide's state is collocated on ``[0, U]`` (``U`` the *horizon*) cut into
``intervals`` pieces whose widths grow geometrically by ``grading`` (the first is the shortest:
the twist direction turns fastest just after the tap, and the displacement rates decay like
``e^{-2u}``, so late intervals carry little). On each piece the state is a polynomial of
``degree`` through its start and ``degree`` Radau points (the last is the piece's end: Radau
IIA, order ``2 degree - 1``, stiffly accurate); the collocation equations are
``h_i f(u_ij, z_ij) = sum_r C[r, j] z_ir``.

The remainder after ``u = U`` is closed exactly for a frozen direction
(:func:`taptraj.model.slide_rates.frozen_tail`). The speed norm there is ``s0 e^{-U}``, so the
displacement left is ``e^{-2U}`` of the slide's scale and the tail's only error is the
direction's remaining turn times that; with the default ``U = 5`` (``e^{-10} = 4.5e-5`` of the
displacement is left to the tail, whose direction is by then within a few per cent of the
attracting one) the truncation is below the collocation error. Both are measured against shot
slides in ``bench/bench_nlp.py`` (the README's table); the default (4 intervals of degree 4, 16
nodes per slide) was the cheapest mesh among those tried that stays within 1e-6 m and 1e-5 rad.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class LogSpeedMesh:
    """A graded Radau mesh on ``[0, horizon]`` in u = ln(s0 / s).

    Parameters
    ----------
    intervals : int
        Number of collocation intervals.
    degree : int
        Radau points per interval (polynomial degree).
    horizon : float
        ``U``: the collocated part of every slide ends at speed norm ``s0 e^{-U}``.
    grading : float
        Ratio of consecutive interval widths (1 is uniform).
    """

    intervals: int = 4
    degree: int = 4
    horizon: float = 5.0
    grading: float = 1.35

    def __post_init__(self):
        if self.intervals < 1 or self.degree < 1 or not self.horizon > 0 or not self.grading > 0:
            raise ValueError("mesh needs intervals >= 1, degree >= 1, horizon > 0 and grading > 0")

    @cached_property
    def widths(self) -> np.ndarray:
        """Interval widths (intervals,), summing to the horizon."""
        w = self.grading ** np.arange(self.intervals)
        return self.horizon * w / w.sum()

    @cached_property
    def starts(self) -> np.ndarray:
        return np.concatenate([[0.0], np.cumsum(self.widths)[:-1]])

    @cached_property
    def tau(self) -> np.ndarray:
        """Radau points in (0, 1] (degree,)."""
        return np.asarray(ca.collocation_points(self.degree, "radau"))

    @cached_property
    def nodes(self) -> np.ndarray:
        """u at every state node (1 + intervals * degree,): 0, then each interval's Radau points."""
        inner = self.starts[:, None] + self.widths[:, None] * self.tau[None, :]
        return np.concatenate([[0.0], inner.ravel()])

    @property
    def n_nodes(self) -> int:
        return 1 + self.intervals * self.degree

    @cached_property
    def derivative_matrix(self) -> np.ndarray:
        """``C`` (degree + 1, degree + 1): ``C[r, j]`` is the derivative at point j of the Lagrange
        basis polynomial of point r on [0, 1] (points 0 and the Radau points)."""
        pts = np.concatenate([[0.0], self.tau])
        d = self.degree
        C = np.zeros((d + 1, d + 1))
        for r in range(d + 1):
            basis = np.poly1d([1.0])
            for m in range(d + 1):
                if m != r:
                    basis *= np.poly1d([1.0, -pts[m]]) / (pts[r] - pts[m])
            dbasis = np.polyder(basis)
            C[r] = [dbasis(p) for p in pts]
        return C

    @cached_property
    def quadrature_weights(self) -> np.ndarray:
        """Weights (nodes - 1,) of Radau quadrature on the mesh: ``int_0^U phi du`` is about
        ``sum_k w_k phi(nodes[1 + k])`` (exact for polynomials of degree ``2 degree - 2`` per interval)."""
        b = np.zeros(self.degree)
        for j in range(self.degree):
            basis = np.poly1d([1.0])
            for m, t in enumerate(self.tau):
                if m != j:
                    basis *= np.poly1d([1.0, -t]) / (self.tau[j] - t)
            b[j] = np.polyint(basis)(1.0)
        return (self.widths[:, None] * b[None, :]).ravel()

    def interval_nodes(self, i: int) -> range:
        """Indices into :attr:`nodes` of interval i: its start and its Radau points."""
        first = i * self.degree
        return range(first, first + self.degree + 1)
