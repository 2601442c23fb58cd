"""Sliding to rest: the equations of motion integrated through the rest singularity.

A slide starts at the footprint-centre pose ``pose0 = (x, y, theta)`` (world frame) with the
twist ``(vx, vy, omega)``: velocity of the centre of mass and angular velocity, world frame.
:func:`slide` integrates the rates in log-speed time ``u = ln(s0 / s)`` of
:mod:`taptraj.model.slide_rates` (eq. 3-4, free of the rest singularity) from 0 to ``U_END`` by
DOP853 and closes the slide with the frozen-direction tail; a support point that sticks hands
over to the closed-form pivot (:mod:`taptraj.model.pivot`). Pure translation and pure rotation
are ordinary, non-singular solutions (Property 1). The same equations integrated in time are
:mod:`taptraj.model.timed_slide` (the verifier's independent check); many slides at once,
:mod:`taptraj.model.slide_batch`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taptraj import deadline
from taptraj.errors import InfeasibleError, SolveError
from taptraj.integrate import dop853
from taptraj.model.pivot import PivotSegment, pivot_event, start_pivot
from taptraj.model.shapes import com_pose, footprint_pose
from taptraj.model.slide_rates import add_tail, rate_in_u
from taptraj.model.slider import Slider

U_END = 20.0  # e^{-2U} ~ 4e-18 of the displacement is left to the frozen-direction tail
#: a slide evaluates its rates at most this often (DOP853: 12 per step) before it gives up with a
#: SolveError: the bound on its running time. An evaluation costs 10-100 us (closed-form laws to
#: a tilted 2304-point support), so a slide takes at most about 10 s; a typical one needs 300 to
#: 3000 evaluations, about 100 to 200 per radian turned for a nonaxisymmetric object
MAX_EVALUATIONS = 100_000
#: below this speed norm (m/s) the slide is the frozen-direction stop: it moves less than 1e-200 m
S_TINY = 1e-100
#: a slide pivots on a support point this many times at most (each pivot that breaks away starts
#: a new slide from the breakaway state)
MAX_PIVOTS = 20


@dataclass(frozen=True)
class Trajectory:
    """Samples of a slide. ``t`` (N,) s; ``pose`` (N, 3) footprint-centre pose; ``twist``
    (N, 3) world-frame COM velocity (m/s) and angular velocity (rad/s)."""

    t: np.ndarray
    pose: np.ndarray
    twist: np.ndarray

    @property
    def speed(self) -> np.ndarray:
        return np.hypot(self.twist[:, 0], self.twist[:, 1])


@dataclass(frozen=True, eq=False)
class Rest:
    """Where a slide from ``pose0`` with the world-frame twist ``twist0`` (3,) comes to rest,
    without its path: ``final_pose`` (3,) and ``stop_time`` (s) (e.g. from the scaling-law table,
    :class:`~taptraj.inverse.slide_table.SlideTable`)."""

    pose0: np.ndarray
    twist0: np.ndarray
    final_pose: np.ndarray
    stop_time: float

    @property
    def displacement(self) -> np.ndarray:
        """Final minus initial pose (m, m, rad), world frame."""
        return self.final_pose - self.pose0


@dataclass(frozen=True, eq=False)
class Slide:
    """A slide to rest. ``final_pose`` (3,) and ``stop_time`` (s); :meth:`sample` for the path."""

    slider: Slider
    pose0: np.ndarray
    twist0: np.ndarray
    final_pose: np.ndarray
    stop_time: float
    _solution: object = None  # the dense solution in u (taptraj.integrate or scipy), None for a slide from rest
    _s0: float = 0.0
    _u_end: float = U_END  # where the solution in u ends (earlier if a pivot took over)
    _pivot: PivotSegment | None = None  # a support point that stuck (taptraj.model.pivot)
    _then: "Slide | None" = None  # the slide after the pivot broke away
    evaluations: int = 0  # evaluations of the rates this slide took (pivot continuations included)

    @property
    def displacement(self) -> np.ndarray:
        """Final minus initial pose (m, m, rad), world frame."""
        return self.final_pose - self.pose0

    def to_dict(self) -> dict:
        """Plain numbers for JSON: poses (m, m, rad), stop time (s), the initial twist (m/s, rad/s)."""
        return {
            "final_pose": self.final_pose.tolist(),
            "stop_time": float(self.stop_time),
            "displacement": self.displacement.tolist(),
            "initial_pose": self.pose0.tolist(),
            "v0": self.twist0[:2].tolist(),
            "omega0": float(self.twist0[2]),
        }

    def sample(self, rate_hz: float | None = None, times=None) -> Trajectory:
        """Poses and twists at ``times`` (s) or every ``1 / rate_hz`` s up to and including rest."""
        times = sample_times(self.stop_time, rate_hz, times)
        pose = np.tile(self.final_pose, (len(times), 1))
        twist = np.zeros((len(times), 3))
        if self._solution is None and self._pivot is None:
            return Trajectory(times, pose, twist)
        t_ode = self._pivot.t0 if self._pivot is not None else self.stop_time
        ode = times < t_ode
        if np.any(ode):
            u = _invert_time(self, times[ode])
            y = self._solution(u)
            pose[ode] = footprint_pose(self.slider.body, y[:3].T)
            s = self._s0 * np.exp(-u)
            n = y[3:6] / np.linalg.norm(y[3:6], axis=0)
            twist[ode] = np.column_stack([s * n[0], s * n[1], s * n[2] / self.slider.rho])
        if self._pivot is not None:
            seg = self._pivot
            on = (times >= t_ode) & (times < min(seg.t_end, self.stop_time))
            if np.any(on):
                com, tw = seg.at(times[on])
                pose[on], twist[on] = footprint_pose(self.slider.body, com), tw
            later = (times >= seg.t_end) & (times < self.stop_time)
            if self._then is not None and np.any(later):
                rest = self._then.sample(times=times[later] - seg.t_end)
                pose[later], twist[later] = rest.pose, rest.twist
        return Trajectory(times, pose, twist)


def slide(slider: Slider, v0, omega0: float, pose0=(0.0, 0.0, 0.0), rtol: float = 1e-10,
          max_evaluations: int = MAX_EVALUATIONS) -> Slide:
    """Slide ``slider`` from ``pose0`` with COM velocity ``v0`` (m/s, world) and spin ``omega0``.

    Parameters
    ----------
    slider : Slider
    v0 : array_like, shape (2,)
        Initial velocity of the centre of mass, world frame, m/s.
    omega0 : float
        Initial angular velocity, rad/s (counter-clockwise positive).
    pose0 : array_like, shape (3,)
        Initial footprint-centre pose (m, m, rad).
    rtol : float
        Relative tolerance of the integration (final pose error is about this size).
    max_evaluations : int
        Budget of evaluations of the rates; the slide raises SolveError rather than exceed it.

    Returns
    -------
    Slide
        With ``final_pose``, ``stop_time`` and :meth:`Slide.sample`.

    Raises
    ------
    InfeasibleError
        For a twist or pose that is not finite (or a speed norm above 1e100 m/s).
    SolveError
        If the law dissipates nothing, or the slide needs more than ``max_evaluations``
        evaluations (bounded time: a few seconds at the default; see :data:`MAX_EVALUATIONS`).

    Notes
    -----
    With point supports a support point may stick and the object pivot about it; the pivot
    is solved in closed form (:mod:`taptraj.model.pivot`), and the slide goes on if it breaks away.

    Examples
    --------
    >>> from taptraj.config import slider_from_blocks
    >>> s = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    >>> r = slide(s, [0.5, 0.0], 0.0)
    >>> round(float(r.final_pose[0]), 6)  # v0^2 / (2 mu g)
    0.042474
    """
    return _slide(slider, v0, omega0, pose0, rtol, 0, max_evaluations)


def _slide(slider: Slider, v0, omega0: float, pose0, rtol: float, pivots: int, budget: int) -> Slide:
    """:func:`slide`; ``pivots`` counts the pivots that broke away before this slide."""
    pose0, twist0, s0 = initial_state(slider, v0, omega0, pose0)
    v0, rho = twist0[:2], slider.rho
    if s0 == 0.0:
        return Slide(slider, pose0, twist0, pose0.copy(), 0.0)
    com0 = com_pose(slider.body, pose0)
    y0 = np.array([com0[0], com0[1], pose0[2], v0[0] / s0, v0[1] / s0, rho * omega0 / s0, 0.0])
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        dt_du = rate_in_u(0.0, y0, slider, s0)[6]  # s / (-ds/dt): finite and positive if friction dissipates
    if not 0 < dt_du < np.inf:
        raise SolveError("the slide does not come to rest: the friction law dissipates no energy for this twist")
    if s0 < S_TINY:  # it moves less than 1e-200 m: the frozen-direction stop is exact to that
        final_com, stop_time = add_tail(slider, y0, s0)
        return Slide(slider, pose0, twist0, footprint_pose(slider.body, final_com[None, :])[0], stop_time)
    L = s0**2 / (slider.mu * slider.g)
    atol = rtol * np.array([L, L, L / rho, 1, 1, 1, s0 / (slider.mu * slider.g)])
    rate = Budgeted(lambda u, y: rate_in_u(u, y, slider, s0), budget, "the slide")

    event = pivot_event(slider, s0, eps=max(100 * rtol, 1e-12))  # None: no support point can stick
    if event is not None:
        event.direction = -1.0  # entering a pivot that holds, not leaving one
        if event.pivot(y0, 0.0, tol=max(100 * rtol, 1e-12)) is not None:  # it starts on one
            return _pivot_on(slider, pose0, twist0, 0.0, y0, None, event, s0, rtol, pivots, budget, 0)
    try:
        # DOP853 without scipy (taptraj.integrate: the same method, steps and event location); a
        # support point that may stick is an event: the slide ends there and the pivot takes over
        try:
            run = dop853(rate, 0.0, y0, U_END, rtol, atol, event=event)
        except SolveError as e:  # the step size fell below rounding
            raise SolveError(f"slide integration failed: {e}") from None
        yU, dense, stuck = run.y, run.solution, run.stopped
    except OutOfBudget as e:
        raise SolveError(f"the slide did not come to rest within {budget} evaluations: it had slowed to "
                         f"{math.exp(-e.u):.3g} of its initial speed norm and turned {abs(e.y[2] - pose0[2]):.3g} rad "
                         "(every turn of a nonaxisymmetric object costs integration steps: ask for fewer turns)"
                         ) from None
    if stuck:  # a support point stuck: pivot about it (closed form), maybe break away later
        return _pivot_on(slider, pose0, twist0, run.t, yU, dense, event, s0, rtol, pivots,
                         budget - rate.calls, rate.calls)
    final_com, stop_time = add_tail(slider, yU, s0 * np.exp(-U_END))
    final_pose = footprint_pose(slider.body, final_com[None, :])[0]
    if not (np.all(np.isfinite(final_pose)) and np.isfinite(stop_time)):
        raise SolveError("the slide does not come to rest: the friction law dissipates no energy for this twist")
    return Slide(slider, pose0, twist0, final_pose, stop_time, dense, s0, evaluations=rate.calls)


class OutOfBudget(Exception):
    """What :class:`Budgeted` raises past its budget, at the independent variable ``u`` and state
    ``y`` it had reached (for callers with a fallback of their own)."""

    def __init__(self, u: float, y: np.ndarray):
        self.u, self.y = u, y


class Budgeted:
    """A rate function ``f(x, y)`` for scipy's ``solve_ivp``, bounded: past ``budget`` calls it
    raises ``OutOfBudget(x, y)`` (callers turn it into a SolveError that says how far they got),
    and every 256 calls it checks the command's time limit (:func:`taptraj.deadline.check`, naming
    ``what``). ``calls`` counts the evaluations so far."""

    def __init__(self, f, budget: int, what: str):
        self.f, self.budget, self.what, self.calls = f, budget, what, 0

    def __call__(self, x, y):
        self.calls += 1
        if self.calls > self.budget:
            raise OutOfBudget(x, y)
        if self.calls % 256 == 0:
            deadline.check(self.what)
        return self.f(x, y)


def _pivot_on(slider, pose0, twist0, u_a, y_a, dense, event, s0, rtol, pivots, budget, used) -> Slide:
    """The slide from the state ``y_a`` at ``u_a`` where a pivot took over (``dense`` the solution up
    to there, None if it started on the pivot): the pivot, then (if it breaks away) the rest."""
    pivot = event.pivot(y_a, u_a)
    if pivot is None or pivots >= MAX_PIVOTS:
        raise SolveError(f"the slide pivots on its support points more than {MAX_PIVOTS} times; not followed")
    n = y_a[3:6] / np.linalg.norm(y_a[3:6])
    omega_a = s0 * math.exp(-u_a) * n[2] / slider.rho
    seg = start_pivot(slider, pivot, y_a[:3], omega_a, float(y_a[6]))
    com_end, twist_end = seg.at([seg.t_end])
    pose_end = footprint_pose(slider.body, com_end)[0]
    if seg.omega_end == 0.0:
        return Slide(slider, pose0, twist0, pose_end, seg.t_end, dense, s0, u_a, seg, evaluations=used)
    # the pivot breaks away: its point starts to slip against the force that no longer holds it.
    # Start the rest with that slip at 1e-6 of the speed: from the kink itself the integrator
    # creeps (80000 evaluations in tests/test_pivot.py's case, 20000 from here), and the final
    # pose moves by 2e-8 relative
    v_end = twist_end[0, :2] + 1e-6 * np.hypot(*twist_end[0, :2]) * seg.slip_direction()
    then = _slide(slider, v_end, twist_end[0, 2], pose_end, rtol, pivots + 1, budget)
    return Slide(slider, pose0, twist0, then.final_pose, seg.t_end + then.stop_time, dense, s0, u_a, seg, then,
                 used + then.evaluations)


def sample_times(stop_time: float, rate_hz: float | None = None, times=None) -> np.ndarray:
    """``times`` (s) as an array, or every ``1 / rate_hz`` s from 0 up to and including ``stop_time``."""
    if times is None:
        if not rate_hz or rate_hz <= 0:
            raise ValueError("give rate_hz > 0 or times")
        n = int(np.floor(stop_time * rate_hz + 1e-9)) + 1
        times = np.unique(np.concatenate([np.arange(n) / rate_hz, [stop_time]]))
    return np.asarray(times, dtype=float)


def initial_state(slider: Slider, v0, omega0: float, pose0):
    """Pose (3,), twist (3,) and speed norm s0 of a slide's start; InfeasibleError if not finite."""
    pose0 = np.asarray(pose0, dtype=float)
    v0 = np.asarray(v0, dtype=float)
    s0 = float(np.hypot(np.hypot(v0[0], v0[1]), slider.rho * omega0))
    if not (np.isfinite(s0) and s0 < 1e100 and np.all(np.isfinite(pose0))):
        raise InfeasibleError(f"initial twist {v0.tolist()}, {omega0} or pose {pose0.tolist()} is not a finite, "
                              "physical value")
    return pose0, np.array([v0[0], v0[1], omega0], dtype=float), s0


def _invert_time(sl: Slide, times: np.ndarray) -> np.ndarray:
    """u at which the slide reaches each time (Newton on the dense solution, clamped to its end)."""
    grid = np.linspace(0.0, sl._u_end, 801)
    tg = sl._solution(grid)[6]
    u = np.interp(np.minimum(times, tg[-1]), tg, grid)
    for _ in range(4):
        y = sl._solution(u)
        dt_du = rate_in_u(u, y, sl.slider, sl._s0)[6]
        u = np.clip(u - (y[6] - np.minimum(times, tg[-1])) / dt_du, 0.0, sl._u_end)
    return u
