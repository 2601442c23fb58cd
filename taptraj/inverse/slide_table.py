"""The scaling-law table of an axisymmetric slider (§3.1): final pose and stop time as functions
of the twist direction alone, and from them forward slides and the inverse in microseconds.

The scaling law makes the final pose ``s0^2`` times a function of the twist direction
``phi = atan2(rho |omega0|, |v0|)`` alone (``s0`` the speed norm sqrt(|v0|^2 + (rho omega0)^2),
rho the gyration radius), and the displacement direction ``psi = atan2(rho |theta_f|, d)`` a
monotone function of ``phi``. One vectorised integration tabulates both; forward slides and the
inverse are then a spline lookup and a Newton polish (:class:`SlideTable`).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from taptraj.cache import cached, code_digest
from taptraj.errors import SolveError
from taptraj.model.slide_rates import add_tail, rate_in_u
from taptraj.model.slider import Slider
from taptraj.model.sliding import U_END
from taptraj.roots import brentq


class _Cubic:
    """Piecewise cubic (breakpoints ``x`` (n,), coefficients ``c`` (4, n - 1) highest power first,
    as :func:`not_a_knot_coefficients` gives them), evaluated in plain Python (a few microseconds)."""

    def __init__(self, x, c):
        self.x = np.asarray(x).tolist()
        self.c = np.asarray(c).T.tolist()

    def __call__(self, x: float) -> float:
        i = min(max(bisect_right(self.x, x) - 1, 0), len(self.c) - 1)
        a, b, c, d = self.c[i]
        h = x - self.x[i]
        return ((a * h + b) * h + c) * h + d

    def slope(self, x: float) -> float:
        i = min(max(bisect_right(self.x, x) - 1, 0), len(self.c) - 1)
        a, b, c, _ = self.c[i]
        h = x - self.x[i]
        return (3 * a * h + 2 * b) * h + c


def not_a_knot_coefficients(x, y) -> np.ndarray:
    """Coefficients (4, n - 1), highest power first, of the not-a-knot cubic spline through
    ``(x, y)`` (x (n,) strictly increasing, n >= 4): scipy's ``CubicSpline(x, y).c``, computed
    here (the slopes from the same tridiagonal system, by elimination) so that building a slide
    table does not import scipy.interpolate (half a second, more than the build)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    dx = np.diff(x)
    m = np.diff(y) / dx  # the chords' slopes
    n = len(x)
    if n < 4:
        raise ValueError(f"a not-a-knot spline here needs 4 or more nodes, got {n}")
    # the slopes s at the nodes: row i is lower[i] s[i-1] + diag[i] s[i] + upper[i] s[i+1] = b[i]
    lower, diag, upper, b = np.zeros(n), np.empty(n), np.zeros(n), np.empty(n)
    diag[1:-1] = 2 * (dx[:-1] + dx[1:])
    lower[1:-1], upper[1:-1] = dx[1:], dx[:-1]
    b[1:-1] = 3 * (dx[1:] * m[:-1] + dx[:-1] * m[1:])
    d0, d1 = x[2] - x[0], x[-1] - x[-3]  # not-a-knot: the third derivative continuous at x[1], x[-2]
    diag[0], upper[0] = dx[1], d0
    b[0] = ((dx[0] + 2 * d0) * dx[1] * m[0] + dx[0] ** 2 * m[1]) / d0
    diag[-1], lower[-1] = dx[-2], d1
    b[-1] = (dx[-1] ** 2 * m[-2] + (2 * d1 + dx[-1]) * dx[-2] * m[-1]) / d1
    lo, di, up, rhs = lower.tolist(), diag.tolist(), upper.tolist(), b.tolist()
    for i in range(1, n):  # forward elimination (the matrix is diagonally dominant past row 0)
        w = lo[i] / di[i - 1]
        di[i] -= w * up[i - 1]
        rhs[i] -= w * rhs[i - 1]
    s = [0.0] * n
    s[-1] = rhs[-1] / di[-1]
    for i in range(n - 2, -1, -1):
        s[i] = (rhs[i] - up[i] * s[i + 1]) / di[i]
    s = np.array(s)
    t = (s[:-1] + s[1:] - 2 * m) / dx  # Hermite cubics with those slopes
    return np.stack([t / dx, (m - s[:-1]) / dx - t, s[:-1], y[:-1]])


@dataclass(frozen=True)
class TableAccuracy:
    """Largest error of a :class:`SlideTable` against direct integrations at test directions."""

    samples: int
    distance: float  # relative to the pure-translation distance
    rotation: float  # relative to the pure-rotation angle
    time: float  # relative to the pure-translation stop time


class SlideTable:
    """Final pose and stop time of an axisymmetric slider as functions of the twist direction.

    With ``s0 = sqrt(|v0|^2 + (rho omega0)^2)`` and ``phi = atan2(rho |omega0|, |v0|)`` in
    [0, pi/2], a slide travels ``s0^2 X(phi)`` along v0, turns ``sign(omega0) s0^2 Theta(phi)``
    and stops after ``s0 T(phi)`` (scaling law, §3.1).

    How it is built. Along a slide the direction obeys ``dphi/du = g(phi)`` (u = ln(s0/s)), and
    the remaining travel per s^2 obeys ``dX/du = 2 X - h_x(phi)`` (likewise Theta; ``dT/du =
    T - h_t``), h being the rates of :func:`~taptraj.model.slide_rates.rate_in_u` at s = 1. So
    ``dX/dphi = (2 X - h_x) / g``: one ODE in phi from each attracting direction (where the
    slide ends, X = h_x / 2) out to the neighbouring repelling ones (pure translation, pure
    rotation), collocated on ``nodes`` directions per piece (:func:`_table_piece`: fixed-step
    Radau IIA, exact at the fixed points where the ODE is singular) and put into cubic splines.
    :attr:`accuracy` checks ``samples`` directions against full slides.
    """

    def __init__(self, slider: Slider, nodes: int = 1200, samples: int = 12):
        if not (slider.friction.axisymmetric and slider.friction.homogeneous):
            raise ValueError("SlideTable needs an axisymmetric, homogeneous friction law")
        self.slider = slider
        self.rho = slider.rho
        # built once per law and kept on disk (taptraj.cache): keyed by the slider's value, the
        # nodes and the code that builds it
        key = (slider.key, int(nodes), code_digest("model", "inverse/slide_table.py", "roots.py"))
        a = cached("slide-table", key, _TABLE_ARRAYS, lambda: _table_arrays(slider, int(nodes)))
        self.phi, self.X, self.THETA, self.T = a["phi"], a["X"], a["THETA"], a["T"]
        self._X, self._TH, self._T = (_Cubic(self.phi, a[c]) for c in ("c_X", "c_THETA", "c_T"))
        self._phi_of_psi = _Cubic(a["psi"], a["c_phi_of_psi"])
        self._samples = samples

    @cached_property
    def accuracy(self) -> TableAccuracy | None:
        """The table against ``samples`` full slides (None if ``samples`` is 0), measured on first
        access: the slides cost ten times the build, which planning does not need."""
        return self._check(self._samples) if self._samples else None

    def _check(self, n: int) -> TableAccuracy:
        """Compare with direct integrations at ``n`` directions between the nodes."""
        rng = np.random.default_rng(0)
        test = np.sort(rng.uniform(0, np.pi / 2, n))
        X, TH, T = _slide_directions(self.slider, test)
        x_ref, th_ref, t_ref = self.X[0], self.THETA[-1], self.T[0]
        return TableAccuracy(
            n,
            max(abs(self._X(p) - x) for p, x in zip(test, X)) / x_ref,
            max(abs(self._TH(p) - x) for p, x in zip(test, TH)) / th_ref,
            max(abs(self._T(p) - x) for p, x in zip(test, T)) / t_ref,
        )

    # ----------------------------------------------------------------- forward
    def final(self, v0, omega0: float, pose0=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, float]:
        """Final pose (3,) and stop time (s) of a slide; ``v0`` (2,) world COM velocity."""
        vx, vy = float(v0[0]), float(v0[1])
        v = math.hypot(vx, vy)
        w = self.rho * abs(omega0)
        s2 = v * v + w * w
        phi = math.atan2(w, v)
        d = s2 * self._X(phi)
        th = math.copysign(s2 * self._TH(phi), omega0) if omega0 else 0.0
        x0, y0, h0 = (float(p) for p in pose0)
        ex, ey = (vx / v, vy / v) if v > 0 else (0.0, 0.0)
        return np.array([x0 + d * ex, y0 + d * ey, h0 + th]), math.sqrt(s2) * self._T(phi)

    # ----------------------------------------------------------------- inverse
    def inverse(self, distance: float, rotation: float) -> tuple[float, float]:
        """Speed |v0| (m/s) and spin omega0 (rad/s) that slide ``distance`` (m, >= 0) and turn
        ``rotation`` (rad)."""
        if distance < 0:
            raise ValueError("distance must be >= 0")
        a = abs(rotation)
        if distance == 0 and a == 0:
            return 0.0, 0.0
        psi = math.atan2(self.rho * a, distance)
        phi = self._phi_of_psi(psi)
        # Newton polish of psi(phi) = atan2(rho Theta(phi), X(phi)) on the forward splines
        for _ in range(3):
            X, TH = self._X(phi), self._TH(phi)
            dX, dTH = self._X.slope(phi), self._TH.slope(phi)
            r2 = X * X + (self.rho * TH) ** 2
            g = math.atan2(self.rho * TH, X) - psi
            dg = self.rho * (X * dTH - TH * dX) / r2
            if dg <= 0:
                break
            phi = min(max(phi - g / dg, 0.0), math.pi / 2)
        X, TH = self._X(phi), self._TH(phi)
        # s0^2 from both components (least squares: well conditioned at either end)
        s2 = (distance * X + self.rho**2 * a * TH) / (X * X + self.rho**2 * TH * TH)
        s0 = math.sqrt(s2)
        return s0 * math.cos(phi), math.copysign(s0 * math.sin(phi) / self.rho, rotation)


#: what a slide table keeps on disk: its nodes and values, the coefficients of its splines
_TABLE_ARRAYS = ("phi", "X", "THETA", "T", "c_X", "c_THETA", "c_T", "psi", "c_phi_of_psi")


def _table_arrays(slider: Slider, nodes: int) -> dict:
    """The table of ``slider`` as arrays (:data:`_TABLE_ARRAYS`): X, Theta, T on the directions
    phi, their cubic splines, and the spline of phi in the displacement direction psi."""
    phi, X, TH, T = _direction_table(slider, nodes)
    # displacement direction psi(phi) = atan2(rho Theta, X), strictly increasing 0 -> pi/2
    psi = np.arctan2(slider.rho * TH, X)
    if np.any(np.diff(psi) <= 0):
        raise SolveError("displacement ratio is not monotone in the velocity ratio (Property 4 fails)")
    spline = not_a_knot_coefficients
    return {"phi": phi, "X": X, "THETA": TH, "T": T, "c_X": spline(phi, X), "c_THETA": spline(phi, TH),
            "c_T": spline(phi, T), "psi": psi, "c_phi_of_psi": spline(psi, phi)}


def slide_table(model) -> "SlideTable":
    """The scaling-law table of a catalogue :class:`~taptraj.model.effects.Model`;
    :class:`~taptraj.model.effects.ScalingLawBroken` if its effects break the scaling law or make
    slides curve (:meth:`~taptraj.model.effects.Model.check_scaling_law`)."""
    model.check_scaling_law()
    return SlideTable(model.slider)


def _direction_rates(slider: Slider, phi):
    """(g, h_x, h_theta, h_t) at twist direction(s) ``phi`` (float or array) with s = 1: the slide
    ODE's own rates, one vectorised evaluation of :func:`~taptraj.model.slide_rates.rate_in_u`."""
    phi = np.asarray(phi, dtype=float)
    c, s = np.cos(phi), np.sin(phi)
    y = np.zeros((7,) + phi.shape)
    y[3], y[5] = c, s
    r = rate_in_u(0.0, y, slider, 1.0)
    g = c * r[5] - s * r[3]  # dphi/du from dn/du
    return g, r[0], r[2], r[6]


def _direction_table(slider: Slider, nodes: int):
    """phi (ascending) and X, Theta, T on it, from the ODEs in phi (see :class:`SlideTable`)."""
    ends = (0.0, math.pi / 2)
    grid = np.linspace(*ends, 401)[1:-1]
    gs = _direction_rates(slider, grid)[0]
    fixed = [ends[0]]
    for i in np.nonzero(np.sign(gs[:-1]) != np.sign(gs[1:]))[0]:
        fixed.append(brentq(lambda p: float(_direction_rates(slider, p)[0]), grid[i], grid[i + 1], xtol=1e-15))
    fixed.append(ends[1])
    pieces = []
    for lo, hi in zip(fixed[:-1], fixed[1:]):
        g_mid = float(_direction_rates(slider, (lo + hi) / 2)[0])
        start, stop = (hi, lo) if g_mid > 0 else (lo, hi)  # the flow runs towards ``start``
        pieces.append(_table_piece(slider, start, stop, nodes))
    phi = np.concatenate([p[0] for p in pieces])
    order = np.argsort(phi)
    phi, vals = phi[order], np.concatenate([p[1] for p in pieces], axis=1)[:, order]
    keep = np.concatenate([[True], np.diff(phi) > 1e-12])
    return phi[keep], vals[0][keep], vals[1][keep], vals[2][keep]


#: the 3-stage Radau IIA collocation (order 5, L-stable, its last node the step's end): nodes, matrix
_RADAU_C = np.array([(4 - math.sqrt(6)) / 10, (4 + math.sqrt(6)) / 10, 1.0])
_RADAU_A = np.array([
    [(88 - 7 * math.sqrt(6)) / 360, (296 - 169 * math.sqrt(6)) / 1800, (-2 + 3 * math.sqrt(6)) / 225],
    [(296 + 169 * math.sqrt(6)) / 1800, (88 + 7 * math.sqrt(6)) / 360, (-2 - 3 * math.sqrt(6)) / 225],
    [(16 - math.sqrt(6)) / 36, (16 + math.sqrt(6)) / 36, 1 / 9],
])


def _table_piece(slider: Slider, attractor: float, stop: float, nodes: int):
    """X, Theta, T on ``nodes + 2`` directions from the attracting direction out to ``stop``.

    The ODEs ``g dX/dphi = 2 X - h_x`` (likewise Theta; ``g dT/dphi = T - h_t``) are linear in the
    unknowns, and stiff at both ends of the piece, where g vanishes (near a degenerate attractor,
    e.g. a uniform disk at torque scale 2, g ~ (phi - phi_a)^3). Written as they stand, multiplied
    through by g, they are collocated step by step with Radau IIA, which is L-stable and never
    divides by g: at a fixed point its rows give X = h_x / 2, the slide that ends in that
    direction (the frozen-direction stop). Being linear, each step is an affine map
    ``y_{n+1} = alpha_n y_n + beta_n`` whose coefficients come from one vectorised evaluation of
    the rates at every stage of every step and a batch of 3 x 3 solves.
    """
    # nodes clustered at both ends of the piece (where the solution bends most), ends included
    c = (1 - np.cos(np.linspace(0, np.pi, nodes + 2))) / 2
    p = attractor + (stop - attractor) * c
    step = np.diff(p)
    stages = p[:-1, None] + step[:, None] * _RADAU_C  # (steps, 3)
    g, hx, hth, ht = _direction_rates(slider, stages)
    # F = W (Y - y_n 1) with W = A^-1 / step; g F = k Y - h  =>  (G W - k I) Y = G W 1 y_n - h
    gw = g[:, :, None] * np.linalg.inv(_RADAU_A)[None] / step[:, None, None]
    gw1 = gw.sum(axis=2)
    out = np.empty((3, len(p)))
    _, hx_a, hth_a, ht_a = (float(v) for v in _direction_rates(slider, attractor))
    out[:, 0] = hx_a / 2, hth_a / 2, ht_a  # the slide that starts in the attracting direction
    for rows, k, hs in ((slice(0, 2), 2.0, (hx, hth)), (slice(2, 3), 1.0, (ht,))):
        rhs = np.stack([gw1, *hs], axis=2)  # (steps, 3 stages, 1 + len(hs))
        sol = np.linalg.solve(gw - k * np.eye(3), rhs)[:, -1, :]  # the last stage: the step's end
        alpha, beta = sol[:, 0], -sol[:, 1:]
        y = out[rows, 0].copy()
        for n in range(len(step)):
            y = alpha[n] * y + beta[n]
            out[rows, n + 1] = y
    return p, out


def _slide_directions(slider: Slider, phi: np.ndarray, rtol: float = 1e-12):
    """X, Theta, T at twist directions ``phi`` (rad): one vectorised integration with s0 = 1."""
    m = len(phi)
    y0 = np.zeros((7, m))
    y0[3], y0[5] = np.cos(phi), np.sin(phi)

    def rate(u, y):
        return rate_in_u(u, y.reshape(7, m), slider, 1.0).ravel()

    L = 1 / (slider.mu * slider.g)
    atol = np.repeat(rtol * np.array([L, L, L / slider.rho, 1, 1, 1, L]), m)
    from scipy.integrate import solve_ivp  # imported here: a table-driven plan needs no scipy
    sol = solve_ivp(rate, (0.0, U_END), y0.ravel(), method="DOP853", rtol=rtol, atol=atol)
    if not sol.success:
        raise SolveError(f"table integration failed: {sol.message}")
    yU = sol.y[:, -1].reshape(7, m)
    out = np.array([add_tail(slider, yU[:, j], math.exp(-U_END)) for j in range(m)], dtype=object)
    com = np.stack(out[:, 0])
    return com[:, 0], com[:, 2], out[:, 1].astype(float)
