"""The inverse sliding problem: which initial twist slides the object a wanted displacement.

For an axisymmetric object the slide is a straight line along v0, so the problem is
(d, alpha) -> (|v0|, omega0) (paper §2.1). Two solvers:

* :func:`inverse_subdivision` — the paper's method, exactly as described: a bounding
  rectangle from Property 1, subdivided, with sub-rectangles eliminated by the monotonicity
  of Property 2. Every corner is a full forward integration. This is the baseline.
* :class:`SlideTable` — the scaling law (§3.1) makes the final pose ``s0^2`` times a function
  of the twist direction ``phi = atan2(rho |omega0|, |v0|)`` alone, and the displacement
  direction ``psi = atan2(rho |theta_f|, d)`` a monotone function of ``phi``. One vectorised
  integration tabulates both; forward slides and the inverse are then a spline lookup and a
  Newton polish (``s0`` is the speed norm sqrt(|v0|^2 + (rho omega0)^2), rho the gyration radius).

For nonaxisymmetric objects (§2.1.1) :func:`inverse_slide` offers the paper's approach (ignore
the motion normal to v0: match the along-track distance and the rotation) and a full root find
on all three displacement components; the result reports the former's lateral miss.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from taptraj.cache import cached, code_digest
from taptraj.errors import InfeasibleError, SolveError
from taptraj.inverse.method import Method  # noqa: F401 (the solver's methods, re-exported)
from taptraj.model.friction import DiskFriction, TorqueScaled
from taptraj.model.slider import Slider, ValueCache
from taptraj.model.sliding import MAX_EVALUATIONS, U_END, Slide, add_tail, rate_in_u, slide
from taptraj.roots import brentq


# --------------------------------------------------------------------------- closed forms
def spin_torque(slider: Slider) -> float:
    """Frictional torque of pure rotation per unit mu M g (m): t(v=0, omega=1), Property 1."""
    return float(-slider.friction.wrench(0.0, 0.0, 1.0)[2])


def pure_translation_speed(slider: Slider, distance: float) -> float:
    """Speed (m/s) whose pure translation slides ``distance`` (m): d = v0^2 / (2 mu g |f|)."""
    f = math.hypot(*slider.friction.wrench(1.0, 0.0, 0.0)[:2])
    return math.sqrt(2 * slider.mu * slider.g * f * distance)


def pure_rotation_spin(slider: Slider, angle: float) -> float:
    """Spin (rad/s) whose pure rotation turns ``angle`` (rad): alpha = I omega0^2 / (2 mu M g t_spin)."""
    b = slider.body
    return math.copysign(math.sqrt(2 * slider.mu * b.mass * slider.g * spin_torque(slider) * abs(angle) / b.inertia),
                         angle)


# --------------------------------------------------------------------------- the fast table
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
    T - h_t``), h being the rates of :func:`~taptraj.model.sliding.rate_in_u` at s = 1. So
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
        key = (slider.key, int(nodes), code_digest("model", "inverse/sliding.py", "roots.py"))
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
    ODE's own rates, one vectorised evaluation of :func:`~taptraj.model.sliding.rate_in_u`."""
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


# --------------------------------------------------------------------------- the paper's method
@dataclass
class SubdivisionResult:
    """(|v0|, omega0) found by subdivision, with the number of forward integrations used."""

    speed: float
    omega0: float
    evaluations: int
    levels: int


def inverse_subdivision(
    slider: Slider, distance: float, rotation: float, tol: float = 1e-7, forward=None, max_levels: int = 60
) -> SubdivisionResult:
    """The paper's subdivision method (§2.1) for an axisymmetric slider.

    The solution lies in the rectangle ``[0, v_max] x [0, w_max]`` whose sides are the pure
    translation and pure rotation intercepts (Property 1). Each rectangle is split in four; a
    sub-rectangle is dropped when its lower-left corner already slides too far or turns too
    much, or its upper-right corner does neither far enough (Property 2). Splitting stops when
    the surviving rectangles are ``tol`` (relative to the bounds) wide.

    ``forward(speed, omega) -> (distance, rotation)`` defaults to a full integration.
    """
    if distance < 0:
        raise ValueError("distance must be >= 0")
    a = abs(rotation)
    if distance == 0 or a == 0:  # Property 1: the uncoupled arcs have closed forms
        return SubdivisionResult(pure_translation_speed(slider, distance), pure_rotation_spin(slider, rotation), 0, 0)
    if forward is None:

        def forward(v, w):
            p = slide(slider, (v, 0.0), w, rtol=min(1e-10, tol * 1e-3)).final_pose
            return p[0], p[2]

    v_max, w_max = pure_translation_speed(slider, distance), pure_rotation_spin(slider, a)
    cache: dict[tuple[int, int], tuple[float, float]] = {}
    unit = 2**max_levels

    def at(i: int, j: int):
        if (i, j) not in cache:
            cache[(i, j)] = forward(v_max * i / unit, w_max * j / unit)
        return cache[(i, j)]

    cells = [(0, 0, unit)]  # lower-left corner (integer grid) and size
    level = 0
    while cells[0][2] / unit > tol and level < max_levels:
        level += 1
        children = []
        for i, j, size in cells:
            h = size // 2
            for ci, cj in ((i, j), (i + h, j), (i, j + h), (i + h, j + h)):
                x_lo, th_lo = at(ci, cj)
                x_hi, th_hi = at(ci + h, cj + h)
                if x_lo > distance or th_lo > a:  # everything up-right of this corner overshoots
                    continue
                if x_hi < distance or th_hi < a:  # everything down-left of this corner falls short
                    continue
                children.append((ci, cj, h))
        if not children:
            raise SolveError(f"subdivision lost the solution at level {level} (tolerance too tight?)")
        cells = children
    # centre of the surviving cells
    v = float(np.mean([(i + s / 2) for i, _, s in cells])) * v_max / unit
    w = float(np.mean([(j + s / 2) for _, j, s in cells])) * w_max / unit
    return SubdivisionResult(v, math.copysign(w, rotation), len(cache), level)


# --------------------------------------------------------------------------- the general solver
#: a verified slide may miss the goal by this much, relative to the move (else SolveError)
RESIDUAL_TOL = 1e-6
#: the nonaxisymmetric root finds try at most this many slides each, and all the slides of one
#: solve evaluate their rates at most MAX_INVERSE_EVALUATIONS times: the bound on an inverse's time
MAX_ROOT_SLIDES = 100
MAX_INVERSE_EVALUATIONS = 300_000


@dataclass(frozen=True)
class InverseSlide:
    """An initial twist for a wanted displacement, checked by a forward slide.

    ``v0`` (2,) m/s world-frame COM velocity, ``omega0`` rad/s; ``goal_pose`` and
    ``verified_pose`` (3,) footprint-centre poses; ``lateral_error`` (m) is the verified
    pose's miss normal to the goal direction; ``method`` names the solver.
    """

    v0: np.ndarray
    omega0: float
    method: Method
    goal_pose: np.ndarray
    verified_pose: np.ndarray
    stop_time: float
    lateral_error: float
    ignore_normal_lateral_error: float | None = None
    evaluations: int = 0
    #: d(along-track distance m, rotation rad) / d(speed m/s, omega0 rad/s) at the answer, the
    #: ignore-normal root search's (Broyden) estimate; None for the other methods
    jacobian: np.ndarray | None = None

    @property
    def residual(self) -> np.ndarray:
        """verified - goal pose (m, m, rad)."""
        return self.verified_pose - self.goal_pose

    def to_dict(self) -> dict:
        """Plain numbers for JSON (SI units; poses are footprint-centre poses, world frame)."""
        out = {
            "v0": self.v0.tolist(),
            "omega0": float(self.omega0),
            "method": Method(self.method).value,
            "goal_pose": self.goal_pose.tolist(),
            "verified_final_pose": self.verified_pose.tolist(),
            "verified_stop_time": float(self.stop_time),
            "residual": self.residual.tolist(),
            "lateral_error": float(self.lateral_error),
        }
        if self.ignore_normal_lateral_error is not None:
            out["ignore_normal_lateral_error"] = float(self.ignore_normal_lateral_error)
        return out


@dataclass(eq=False)
class InverseSolver:
    """Inverse sliding for one slider, caching its fast table (axisymmetric) or initial guess."""

    slider: Slider

    @cached_property
    def table(self) -> SlideTable:
        """The fast table: the slider's own law if axisymmetric, else an equivalent disk's."""
        s = self.slider
        if s.friction.axisymmetric and s.friction.homogeneous:
            return SlideTable(s)
        return SlideTable(s.with_law(equivalent_disk_law(s)), samples=0)

    def solve(self, distance: float, rotation: float, direction: float = 0.0, pose0=(0.0, 0.0, 0.0),
              method: Method | str = Method.AUTO, rtol: float = 1e-10, guess=None) -> InverseSlide:
        """Twist sliding from ``pose0`` by ``distance`` (m) along world angle ``direction`` (rad)
        while turning ``rotation`` (rad).

        ``method``: ``table`` or ``subdivision`` (axisymmetric), ``ignore-normal`` or ``full``
        (any object); ``auto`` picks ``table`` for axisymmetric sliders, else ``full``.
        ``guess``: the ignore-normal :class:`InverseSlide` of a nearby move: the root search starts
        from its speed and spin with its Jacobian; by default from the equivalent disk's table.

        Raises
        ------
        InfeasibleError
            For a negative distance or a method the object does not allow.
        SolveError
            If a root find fails, or the verifying slide misses the goal by more than
            :data:`RESIDUAL_TOL` of the move (along-track and rotation only for ignore-normal,
            whose sideways drift is reported, not corrected).
        """
        try:
            method = Method(method)
        except ValueError:
            raise ValueError(f"unknown method {method!r}") from None
        if not (math.isfinite(distance) and math.isfinite(rotation) and math.isfinite(direction)):
            raise InfeasibleError("distance, rotation and direction must be finite numbers")
        if distance < 0:
            raise InfeasibleError(f"distance must be >= 0 (got {distance}); reverse the direction instead")
        pose0 = np.asarray(pose0, dtype=float)
        e = np.array([math.cos(direction), math.sin(direction)])
        goal = pose0 + np.array([distance * e[0], distance * e[1], rotation])
        axi = self.slider.friction.axisymmetric and self.slider.friction.homogeneous
        if method is Method.AUTO:
            method = Method.TABLE if axi else Method.FULL
        if method in (Method.TABLE, Method.SUBDIVISION) and not axi:
            raise InfeasibleError(f"method {method.value!r} needs an axisymmetric object; use 'ignore-normal' "
                                  "or 'full'")
        evals = 0
        jac = None
        ign_err = None
        check = None  # the slide of the answer, if the root search already ran it
        if method is Method.TABLE:
            v, w = self.table.inverse(distance, rotation)
            v0 = v * e
        elif method is Method.SUBDIVISION:
            r = inverse_subdivision(self.slider, distance, rotation)
            v0, w, evals = r.speed * e, r.omega0, r.evaluations
        else:
            v0, w, evals, check, jac = self._ignore_normal(distance, rotation, e, pose0, rtol, guess)
            if method is Method.FULL:
                ign = (check or slide(self.slider, v0, w, pose0, rtol)).final_pose
                ign_err = _lateral(ign - goal, e)
                v0, w, n = self._full(goal, v0, w, pose0, rtol)
                evals += n + 1
                check = None
        if check is None:
            check = slide(self.slider, v0, w, pose0, rtol)
        lat = _lateral(check.final_pose - goal, e)
        if method is Method.IGNORE_NORMAL:
            ign_err = lat
        out = InverseSlide(np.asarray(v0, float), float(w), method, goal, check.final_pose,
                           check.stop_time, lat, ign_err, evals, jac)
        self._check_residual(out, distance, rotation, e)
        return out

    def _check_residual(self, sol: InverseSlide, distance: float, rotation: float, e: np.ndarray) -> None:
        """SolveError if the verifying slide missed the goal by more than RESIDUAL_TOL of the move."""
        rho = self.slider.rho
        r = sol.residual
        miss = float(r[:2] @ e) if sol.method is Method.IGNORE_NORMAL else float(np.hypot(r[0], r[1]))
        tol_x = RESIDUAL_TOL * max(distance, rho * abs(rotation)) + 1e-12
        tol_th = RESIDUAL_TOL * max(abs(rotation), distance / rho) + 1e-12
        if not (abs(miss) <= tol_x and abs(r[2]) <= tol_th):
            raise SolveError(f"the {sol.method.value} inverse did not verify: its twist slides to within "
                             f"{abs(miss):.3g} m and {abs(r[2]):.3g} rad of the goal (tolerance {tol_x:.2g} m, "
                             f"{tol_th:.2g} rad)")

    def _ignore_normal(self, distance, rotation, e, pose0, rtol, guess=None):
        """Paper §2.1.1: v0 along the goal direction; match along-track distance and rotation,
        starting from ``guess`` (an :class:`InverseSlide`) or the equivalent disk's table.
        Returns v0, omega0, the trial slides run, the answer's own slide (None if not run) and
        the Jacobian d(distance, rotation) / d(speed, omega0) at it (None if not estimated)."""
        if guess is None:
            v_guess, w_guess = self.table.inverse(distance, rotation)
        else:
            v_guess, w_guess = float(np.hypot(*guess.v0)), float(guess.omega0)
        if self.slider.friction.axisymmetric:
            return v_guess * e, w_guess, 0, None, None
        scale = np.array([max(v_guess, 1e-3), max(abs(w_guess), 1e-3 / self.slider.rho)])
        count = [0]
        run = self._budgeted_slide(pose0, rtol, "ignore-normal")
        last = [None]  # the latest trial slide

        # residuals in units of the move, as _check_residual measures them (a short tap's
        # residual in units of the object's size converged short of what the check asks)
        rho, floor = self.slider.rho, 1e-9 * self.slider.body.footprint.size
        den = np.array([max(distance, rho * abs(rotation), floor), max(abs(rotation), distance / rho, floor / rho)])

        def resid(z):
            count[0] += 1
            v, w = z * scale
            last[0] = run(v * e, w)
            p = last[0].final_pose - pose0
            return [(p[:2] @ e - distance) / den[0], (p[2] - rotation) / den[1]]

        z = np.array([v_guess / scale[0], w_guess / scale[1]])
        # Newton with Broyden updates, started from the equivalent disk's Jacobian (the table, in
        # microseconds): one slide per step
        known = guess.jacobian if guess is not None and guess.jacobian is not None else self._table_jacobian(z * scale)
        J = known * scale[None, :] / den[:, None]
        r = np.asarray(resid(z))
        for _ in range(20):
            if np.max(np.abs(r)) <= max(10 * rtol, 1e-12):
                v, w = z * scale
                # r is the residual of that slide
                return v * e, float(w), count[0], last[0], J * den[:, None] / scale[None, :]
            dz = -np.linalg.solve(J, r)
            r_new = np.asarray(resid(z + dz))
            J = J + np.outer(r_new - r - J @ dz, dz) / (dz @ dz)
            z, r = z + dz, r_new
        from scipy.optimize import root  # imported here: only non-axisymmetric inverses use it
        sol = root(resid, z, method="hybr", options={"xtol": 1e-12, "maxfev": MAX_ROOT_SLIDES})  # the fallback: from where Newton got
        if not sol.success and np.max(np.abs(sol.fun)) > 1e-8:
            raise SolveError(f"ignore-normal inverse did not converge: {' '.join(sol.message.split())}")
        v, w = sol.x * scale
        return v * e, float(w), count[0], None, None

    def _table_jacobian(self, vw) -> np.ndarray:
        """d(distance, rotation) / d(|v0|, omega0) of the equivalent disk's table, central differences."""
        def final(v, w):
            f, _ = self.table.final((v, 0.0), w)
            return np.array([f[0], f[2]])

        hv, hw = 1e-6 * max(vw[0], 1e-3), 1e-6 * max(abs(vw[1]), 1e-3 / self.slider.rho)
        return np.column_stack([(final(vw[0] + hv, vw[1]) - final(vw[0] - hv, vw[1])) / (2 * hv),
                                (final(vw[0], vw[1] + hw) - final(vw[0], vw[1] - hw)) / (2 * hw)])

    def _budgeted_slide(self, pose0, rtol, what: str):
        """``slide`` from ``pose0`` drawing on one budget of :data:`MAX_INVERSE_EVALUATIONS` per solve."""
        left = [MAX_INVERSE_EVALUATIONS]

        def run(v0, omega0) -> Slide:
            if left[0] <= 0:
                raise SolveError(f"the {what} inverse did not converge within {MAX_INVERSE_EVALUATIONS} "
                                 "evaluations of its trial slides")
            sl = slide(self.slider, v0, omega0, pose0, rtol, max_evaluations=min(MAX_EVALUATIONS, left[0]))
            left[0] -= max(sl.evaluations, 1)
            return sl

        return run

    def _full(self, goal, v0, w0, pose0, rtol):
        """Full root find on (dx, dy, dtheta) from the ignore-normal solution."""
        size = self.slider.body.footprint.size
        sv = max(float(np.hypot(*v0)), 1e-3)
        sw = max(abs(w0), 1e-3 / self.slider.rho)
        count = [0]
        d_scale = max(float(np.hypot(*(goal[:2] - pose0[:2]))), size)
        run = self._budgeted_slide(pose0, rtol, "full")

        def resid(z):
            count[0] += 1
            p = run(z[:2] * sv, z[2] * sw).final_pose - goal
            return [p[0] / d_scale, p[1] / d_scale, p[2] / max(abs(goal[2] - pose0[2]), 1e-2)]

        from scipy.optimize import root  # imported here: only non-axisymmetric inverses use it
        sol = root(resid, [v0[0] / sv, v0[1] / sv, w0 / sw], method="hybr",
                   options={"xtol": 1e-12, "maxfev": MAX_ROOT_SLIDES})
        if not sol.success and np.max(np.abs(sol.fun)) > 1e-8:
            raise SolveError(f"full inverse did not converge: {' '.join(sol.message.split())} "
                             f"(residual {np.max(np.abs(sol.fun)):.2e})")
        return sol.x[:2] * sv, float(sol.x[2] * sw), count[0]


_SOLVERS = ValueCache(16)


def inverse_solver(slider: Slider) -> InverseSolver:
    """The :class:`InverseSolver` of ``slider``, shared by every slider of the same value (its table
    is built once: about half a second)."""
    return _SOLVERS.get(slider.key, lambda: InverseSolver(slider))


def equivalent_disk_law(slider: Slider):
    """An axisymmetric stand-in: the uniform disk with the same support moment sum w |r|^2."""
    sup = slider.body.support
    r2 = float(sup.weights @ np.sum((sup.points - slider.body.com) ** 2, axis=1))
    law = DiskFriction(math.sqrt(2 * r2))
    return law if slider.torque_scale == 1.0 else TorqueScaled(law, slider.torque_scale)


def _lateral(miss: np.ndarray, e: np.ndarray) -> float:
    return float(-miss[0] * e[1] + miss[1] * e[0])
