"""Many slides of one slider integrated together (one vectorised integration in log-speed
time): for fitting, where tolerances are loose and slides many (:mod:`taptraj.diagnosis`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from taptraj.errors import InfeasibleError, SolveError
from taptraj.model.shapes import com_pose, footprint_pose
from taptraj.model.slide_rates import add_tail, rate_in_u
from taptraj.model.slider import Slider
from taptraj.model.sliding import MAX_EVALUATIONS, Budgeted, OutOfBudget


#: points of the u grid on which slide_batch samples its slides at requested times
SAMPLE_GRID = 1201


@dataclass(frozen=True)
class SlideBatch:
    """Many slides of one slider integrated together.

    ``final_pose`` (m, 3) footprint-centre rest poses; ``stop_time`` (m,) s; ``poses`` a list of
    (k_i, 3) footprint-centre poses at the requested ``times`` (empty if none were asked for).
    """

    final_pose: np.ndarray
    stop_time: np.ndarray
    poses: list


def slide_batch(slider: Slider, twist0, pose0, times=None, rtol: float = 1e-7, u_end: float = 14.0,
                method: str = "DOP853", max_evaluations: int = MAX_EVALUATIONS) -> SlideBatch:
    """Slide ``m`` initial conditions at once: one vectorised integration in u = ln(s0/s).

    Each column has its own speed norm s0, so laws that are not homogeneous (speed-dependent
    friction) are integrated with the true speed, as in :func:`slide`. Intended for fitting:
    the default tolerance is loose (final poses to about ``rtol`` relative) and the frozen-
    direction tail closes each slide from ``u_end`` (displacement left there ~ e^{-2 u_end}).

    Parameters
    ----------
    slider : Slider
    twist0 : array_like, shape (m, 3)
        World-frame COM velocity (m/s) and angular velocity (rad/s) of each slide; none may be 0.
    pose0 : array_like, shape (m, 3)
        Initial footprint-centre poses (m, m, rad).
    times : sequence of m arrays, optional
        Times (s from each slide's start) at which to report poses; past the stop, the rest pose.
    method : str
        scipy's integrator (``RK45`` is cheaper than ``DOP853`` at loose tolerances).
    max_evaluations : int
        SolveError after this many evaluations of the (vectorised) rates, as for :func:`slide`.
    """
    tw = np.atleast_2d(np.asarray(twist0, dtype=float))
    p0 = np.atleast_2d(np.asarray(pose0, dtype=float))
    m = len(tw)
    rho = slider.rho
    s0 = np.sqrt(tw[:, 0] ** 2 + tw[:, 1] ** 2 + (rho * tw[:, 2]) ** 2)
    if not (np.all(np.isfinite(s0)) and np.all(s0 > 0) and np.all(s0 < 1e100)):
        raise InfeasibleError("slide_batch: every initial twist must be finite and non-zero")
    com = com_pose(slider.body, p0)
    y0 = np.array([com[:, 0], com[:, 1], p0[:, 2], tw[:, 0] / s0, tw[:, 1] / s0, rho * tw[:, 2] / s0, np.zeros(m)])

    rate = Budgeted(lambda u, y: rate_in_u(u, y.reshape(7, m), slider, s0).ravel(), max_evaluations,
                    "the batch of slides")

    with np.errstate(divide="ignore", invalid="ignore"):
        dt_du = rate(0.0, y0.ravel()).reshape(7, m)[6]
    if not np.all((dt_du > 0) & np.isfinite(dt_du)):
        raise SolveError("the slide does not come to rest: the friction law dissipates no energy for this twist")
    L = s0**2 / (slider.mu * slider.g)
    atol = rtol * np.concatenate([L, L, L / rho, np.ones(m), np.ones(m), np.ones(m), s0 / (slider.mu * slider.g)])
    try:
        from scipy.integrate import solve_ivp  # imported here: a table-driven plan needs no scipy
        sol = solve_ivp(rate, (0.0, u_end), y0.ravel(), method=method, rtol=rtol, atol=atol,
                        dense_output=times is not None)
    except OutOfBudget as e:
        raise SolveError(f"a batch of {m} slides did not come to rest within {max_evaluations} evaluations "
                         f"(at u = ln(s0/s) = {e.u:.3g} of {u_end:g})") from None
    if not sol.success:
        raise SolveError(f"slide integration failed: {sol.message}")
    yU = sol.y[:, -1].reshape(7, m)
    finals, stops = [], []
    for j in range(m):
        com_f, t_stop = add_tail(slider, yU[:, j], s0[j] * np.exp(-u_end))
        finals.append(com_f)
        stops.append(t_stop)
    final = footprint_pose(slider.body, np.array(finals))
    stop = np.array(stops)
    if not (np.all(np.isfinite(final)) and np.all(np.isfinite(stop))):
        raise SolveError("the slide does not come to rest: the friction law dissipates no energy for this twist")
    poses = []
    if times is not None:
        # every column's path on one grid in u (one evaluation of the dense output for all columns:
        # evaluating it per requested time costs m times more), then t -> pose per column
        # (linear in t on the grid: within 1e-6 m for slides of decimetres)
        grid = np.linspace(0.0, u_end, SAMPLE_GRID)
        yg = sol.sol(grid).reshape(7, m, -1)
        for j, t in enumerate(times):
            t = np.asarray(t, dtype=float)
            com_j = np.column_stack([np.interp(t, yg[6, j], yg[c, j]) for c in range(3)])
            pj = footprint_pose(slider.body, com_j) if len(t) else np.zeros((0, 3))
            pj[t >= stop[j]] = final[j]
            poses.append(pj)
    return SlideBatch(final, stop, poses)
