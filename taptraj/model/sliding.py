"""Sliding to rest: the planar equations of motion integrated through the rest singularity.

State and frames. A slide starts at the footprint-centre pose ``pose0 = (x, y, theta)``
(world frame) with the twist ``(vx, vy, omega)``: velocity of the centre of mass and angular
velocity, world frame. The equations of motion are the paper's eq. (3)-(4) in the plane,

    M dv/dt = mu M g f(twist),    I domega/dt = mu M g t(twist),

with the friction law ``(f, t)`` of :mod:`taptraj.model.friction`.

The rest singularity. Friction stays finite as the object stops while the twist direction
jumps, so time is a poor independent variable near rest. With the speed norm
``s = sqrt(|v|^2 + (rho omega)^2)`` (rho the gyration radius: s^2 is twice the kinetic energy
per unit mass) and the unit twist direction ``n``, we integrate in ``u = ln(s0 / s)`` from 0 to
infinity. The direction ``n(u)`` then obeys an ODE free of ``s`` (for homogeneous laws), the
time and displacements decay like ``e^{-u}`` and ``e^{-2u}``, and the remainder after
``u = U`` is the closed-form stop of a frozen direction. Pure translation and pure rotation
are ordinary, non-singular solutions (Property 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taptraj import deadline
from taptraj.errors import InfeasibleError, SolveError
from taptraj.integrate import dop853, dop853_block, dop853_compiled
from taptraj.model.friction import ops_for
from taptraj.model.pivot import PivotSegment, pivot_event, start_pivot
from taptraj.model.shapes import com_pose, footprint_pose
from taptraj.model.slider import Slider, ValueCache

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
    :class:`~taptraj.inverse.sliding.SlideTable`)."""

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
    pose0, twist0, s0 = _initial_state(slider, v0, omega0, pose0)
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
    except _OutOfBudget as e:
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


class _OutOfBudget(Exception):
    def __init__(self, u: float, y: np.ndarray):
        self.u, self.y = u, y


#: what :class:`Budgeted` raises past its budget (for callers with a fallback of their own)
OutOfBudget = _OutOfBudget


class Budgeted:
    """A rate function ``f(x, y)`` for scipy's ``solve_ivp``, bounded: past ``budget`` calls it
    raises ``_OutOfBudget(x, y)`` (callers turn it into a SolveError that says how far they got),
    and every 256 calls it checks the command's time limit (:func:`taptraj.deadline.check`, naming
    ``what``). ``calls`` counts the evaluations so far."""

    def __init__(self, f, budget: int, what: str):
        self.f, self.budget, self.what, self.calls = f, budget, what, 0

    def __call__(self, x, y):
        self.calls += 1
        if self.calls > self.budget:
            raise _OutOfBudget(x, y)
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


def _initial_state(slider: Slider, v0, omega0: float, pose0):
    """Pose (3,), twist (3,) and speed norm s0 of a slide's start; InfeasibleError if not finite."""
    pose0 = np.asarray(pose0, dtype=float)
    v0 = np.asarray(v0, dtype=float)
    s0 = float(np.hypot(np.hypot(v0[0], v0[1]), slider.rho * omega0))
    if not (np.isfinite(s0) and s0 < 1e100 and np.all(np.isfinite(pose0))):
        raise InfeasibleError(f"initial twist {v0.tolist()}, {omega0} or pose {pose0.tolist()} is not a finite, "
                              "physical value")
    return pose0, np.array([v0[0], v0[1], omega0], dtype=float), s0


def planar_rates(slider: Slider, state):
    """Time derivative of ``state = (x, y, theta, vx, vy, omega)`` (COM pose and world twist).

    The paper's eq. (3)-(4) in the plane, for numpy arrays (rows broadcast) or CasADi
    expressions (a transcription collocates this). Singular at rest, where the friction
    direction is undefined; :func:`slide` integrates in log-speed time instead.
    """
    x, y, theta, vx, vy, omega = (state[i] for i in range(6))
    ax, ay, alpha = slider.acceleration(theta, vx, vy, omega)
    return vx, vy, omega, ax, ay, alpha


def axisymmetric_rates(slider: Slider, v, omega):
    """Eq. (3)-(4) for an axisymmetric slider moving along +x: ``(dv/dt, domega/dt)``."""
    ax, _, alpha = slider.acceleration(0.0, v, 0.0, omega)
    return ax, alpha


def rate_in_u(u, y, slider: Slider, s0):
    """d/du of ``y = (X, Y, theta, n_x, n_y, n_w, t)`` with u = ln(s0/s); numpy or CasADi.

    ``(X, Y)`` is the centre of mass (m), ``theta`` the heading (rad), ``n`` the unit twist
    direction ``(v_x, v_y, rho omega) / s`` (world frame; normalised here, so any positive
    multiple will do) and ``t`` the time (s). Only ``y[2:6]`` are read, so a 6-component state
    (no time) works too. numpy arrays (7, ...) broadcast; CasADi expressions give a (7, 1)
    expression: the NLP collocates this same function (:mod:`taptraj.nlp`).
    """
    ops = ops_for(y, u, s0)
    theta = y[2]
    norm = ops.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5])
    n = (y[3] / norm, y[4] / norm, y[5] / norm)
    s = s0 * ops.exp(-u)
    rho = slider.rho
    ax, ay, alpha = slider.acceleration(theta, s * n[0], s * n[1], s * n[2] / rho)
    a = (ax, ay, rho * alpha)
    na = n[0] * a[0] + n[1] * a[1] + n[2] * a[2]  # ds/dt = n.a < 0 (dissipation)
    dn = [-(a[i] - na * n[i]) / na for i in range(3)]
    dt = -s / na
    return ops.stack([s * n[0] * dt, s * n[1] * dt, s * n[2] / rho * dt, dn[0], dn[1], dn[2], dt])




def frozen_tail(slider: Slider, y, s):
    """The rest of a slide from speed norm ``s`` with its direction frozen; numpy or CasADi.

    With the direction ``n = y[3:6] / |y[3:6]|`` held fixed the (homogeneous) friction is
    constant, so the speed falls linearly to 0 after ``dt = s / -(n . a)`` while the centre of
    mass travels ``s dt / 2`` along ``n``. Returns ``((dX, dY, dtheta), dt)``: m, m, rad and s.
    """
    ops = ops_for(y, s)
    norm = ops.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5])
    n = (y[3] / norm, y[4] / norm, y[5] / norm)
    rho = slider.rho
    ax, ay, alpha = slider.acceleration(y[2], s * n[0], s * n[1], s * n[2] / rho)
    na = n[0] * ax + n[1] * ay + n[2] * rho * alpha
    dt = s / -na
    travel = s * dt / 2
    return (n[0] * travel, n[1] * travel, n[2] / rho * travel), dt


def add_tail(slider: Slider, y, s):
    """The rest pose of the COM and the stop time from state ``y`` (7,) at speed norm ``s`` (numpy),
    closed by :func:`frozen_tail`."""
    (dx, dy, dth), dt = frozen_tail(slider, y, s)
    com = np.array([y[0] + dx, y[1] + dy, y[2] + dth])
    return com, float(y[6] + dt)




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


# --------------------------------------------------------------------------- the time domain
#: the time-domain slide hands over to the frozen-direction tail when the speed norm falls to
#: this fraction of its initial value: the displacement left then is ~ (1e-7)^2 of the total and
#: the time left ~ 1e-7 of the stop time, so the tail's frozen direction errs by far less than that
STOP_FRACTION = 1e-7


@dataclass(frozen=True, eq=False)
class TimedSlide(Slide):
    """A slide to rest integrated in time (:func:`slide_in_time`), sampled like any :class:`Slide`.

    ``final_pose`` (3,) and ``stop_time`` (s); ``handover_time`` (s) is when the integration
    ended (speed norm at most ``STOP_FRACTION`` of s0) and the frozen-direction tail took over. Its
    ``_solution`` is the dense output in t of the COM pose and world twist
    (:class:`taptraj.integrate.DenseSolution`).
    """

    handover_time: float = 0.0
    _handover: np.ndarray | None = None  # COM state (X, Y, theta, vx, vy, omega) at the handover
    _deceleration: float = 0.0  # -ds/dt of the tail (m/s^2)

    def sample(self, rate_hz: float | None = None, times=None) -> Trajectory:
        """Poses and twists at ``times`` (s) or every ``1 / rate_hz`` s up to and including rest."""
        times = sample_times(self.stop_time, rate_hz, times)
        if self._solution is None:
            return Trajectory(times, np.tile(self.final_pose, (len(times), 1)), np.zeros((len(times), 3)))
        rho = self.slider.rho
        state = np.empty((len(times), 6))
        ode = times <= self.handover_time
        state[ode] = self._solution(times[ode]).T
        # the tail: direction frozen, speed norm falling linearly to zero at stop_time
        h = self._handover
        s_h = math.sqrt(h[3] ** 2 + h[4] ** 2 + (rho * h[5]) ** 2)
        n = np.array([h[3], h[4], rho * h[5]]) / s_h
        tau = np.clip(times[~ode] - self.handover_time, 0.0, self.stop_time - self.handover_time)
        travel = s_h * tau - self._deceleration * tau**2 / 2
        speed = s_h - self._deceleration * tau
        state[~ode, 0] = h[0] + n[0] * travel
        state[~ode, 1] = h[1] + n[1] * travel
        state[~ode, 2] = h[2] + n[2] / rho * travel
        state[~ode, 3] = n[0] * speed
        state[~ode, 4] = n[1] * speed
        state[~ode, 5] = n[2] / rho * speed
        pose = footprint_pose(self.slider.body, state[:, :3])
        twist = state[:, 3:].copy()
        at_rest = times >= self.stop_time
        pose[at_rest] = self.final_pose
        twist[at_rest] = 0.0
        return Trajectory(times, pose, twist)


def slide_in_time(slider: Slider, v0, omega0: float, pose0=(0.0, 0.0, 0.0), rtol: float = 1e-10,
                  stop_fraction: float = STOP_FRACTION, max_evaluations: int = MAX_EVALUATIONS,
                  compiled: bool = False) -> TimedSlide:
    """Slide to rest integrating the equations of motion in time: an independent check of :func:`slide`.

    :func:`planar_rates` (eq. 3-4 in the plane) integrated in t by DOP853 (:mod:`taptraj.integrate`,
    scipy's method without scipy; no step longer than half the time the slide would take to stop
    with its direction frozen), ended after the first step at which the speed norm
    s = sqrt(|v|^2 + (rho omega)^2) has fallen to ``stop_fraction`` of its initial value s0, and
    closed by the same frozen-direction tail as :func:`slide` (the displacement left at the
    handover is at most ``stop_fraction^2`` of the total, so the tail's approximation does not
    show). Used by the shooting verifier (:mod:`taptraj.verify`).

    Parameters
    ----------
    slider : Slider
    v0 : array_like, shape (2,)
        Initial velocity of the centre of mass, world frame, m/s.
    omega0 : float
        Initial angular velocity, rad/s.
    pose0 : array_like, shape (3,)
        Initial footprint-centre pose (m, m, rad).
    rtol : float
        Relative tolerance of the integration.
    stop_fraction : float
        Speed fraction at which the tail takes over, in (0, 0.1].
    max_evaluations : int
        SolveError (one line, saying how far it got) after this many evaluations of the rates, as
        for :func:`slide`; inside a command's time limit (:mod:`taptraj.deadline`) also when that passes.
    compiled : bool
        Take the same DOP853 steps as one CasADi function of a block of attempts
        (:func:`~taptraj.integrate.dop853_block`, built once per slider value, on
        :func:`planar_rates` evaluated on symbols) instead of step by step in Python: several
        times faster, but it needs CasADi and keeps no dense output (the slide knows its rest
        pose and stop time; :meth:`TimedSlide.sample` gives the rest pose throughout). A law
        that has no symbolic form, or a long one (:data:`COMPILED_RATE_INSTRUCTIONS`: polygons),
        is integrated in Python.

    Returns
    -------
    TimedSlide

    Examples
    --------
    >>> from taptraj.config import slider_from_blocks
    >>> s = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    >>> r = slide_in_time(s, [0.5, 0.0], 0.0)
    >>> round(float(r.final_pose[0]), 6), round(r.stop_time, 6)  # v0^2 / (2 mu g), v0 / (mu g)
    (0.042474, 0.169895)
    """
    if not 0 < stop_fraction <= 0.1:
        raise ValueError(f"stop_fraction must be in (0, 0.1] (got {stop_fraction})")
    pose0, twist0, s0 = _initial_state(slider, v0, omega0, pose0)
    v0, rho = twist0[:2], slider.rho
    if s0 == 0.0:
        return TimedSlide(slider, pose0, twist0, pose0.copy(), 0.0)
    com0 = com_pose(slider.body, pose0)
    y0 = np.array([com0[0], com0[1], pose0[2], v0[0], v0[1], omega0])
    k = slider.mu * slider.g

    rate = Budgeted(lambda t, y: np.array(planar_rates(slider, y), dtype=float), max_evaluations,
                    "the time-domain slide")

    def speed(y) -> float:
        return math.sqrt(y[3] ** 2 + y[4] ** 2 + (rho * y[5]) ** 2)

    def dissipation(y, f) -> float:  # -ds/dt
        return -(y[3] * f[3] + y[4] * f[4] + rho**2 * y[5] * f[5]) / speed(y)

    def half_the_stop(t, y, f) -> float:  # never step past rest: at most half the time to it, direction frozen
        d = dissipation(y, f)
        return 0.5 * speed(y) / d if d > 0 else math.inf

    f0 = rate(0.0, y0)
    if not dissipation(y0, f0) > 0:
        raise SolveError("the slide does not come to rest: the friction law dissipates no energy for this twist")
    t_end = 100.0 * s0 / min(dissipation(y0, f0), k)  # far beyond the stop: ``stop`` ends the integration
    L = s0**2 / k
    atol = rtol * np.array([L, L, L / rho, s0, s0, s0 / rho])
    block = _timed_block(slider) if compiled else None
    if block is not None:
        try:
            t_h, h, calls = dop853_compiled(block, rate, y0, t_end, rtol, atol, stop_fraction * s0,
                                            lambda y, f: half_the_stop(0.0, y, f), max_evaluations,
                                            check=lambda: deadline.check("the time-domain slide"))
        except SolveError as e:
            raise SolveError(f"time-domain slide failed: {e}") from None
        s_h = speed(h)
        n = np.array([h[3], h[4], rho * h[5]]) / s_h
        final_com, stop_time = add_tail(slider, np.array([h[0], h[1], h[2], n[0], n[1], n[2], t_h]), s_h)
        return TimedSlide(slider, pose0, twist0, footprint_pose(slider.body, final_com[None, :])[0], stop_time,
                          None, s0, handover_time=t_h, _handover=h, _deceleration=s_h / (stop_time - t_h),
                          evaluations=calls)
    try:
        run = dop853(rate, 0.0, y0, t_end, rtol, atol, stop=lambda t, y: speed(y) <= stop_fraction * s0,
                     max_step=half_the_stop)
    except SolveError as e:  # the step size fell below rounding
        raise SolveError(f"slide integration failed: {e}") from None
    except _OutOfBudget as e:
        raise SolveError(f"the time-domain slide did not come to rest within {max_evaluations} evaluations: it "
                         f"had slowed to {speed(e.y) / s0:.3g} of its initial speed norm at t = {e.u:.3g} s and turned "
                         f"{abs(e.y[2] - pose0[2]):.3g} rad") from None
    if not run.stopped:
        raise SolveError(f"time-domain slide did not slow down to rest by t = {t_end:.3g} s")
    t_h, h = run.t, run.y
    s_h = speed(h)
    n = np.array([h[3], h[4], rho * h[5]]) / s_h
    y_tail = np.array([h[0], h[1], h[2], n[0], n[1], n[2], t_h])
    final_com, stop_time = add_tail(slider, y_tail, s_h)
    final_pose = footprint_pose(slider.body, final_com[None, :])[0]
    decel = s_h / (stop_time - t_h)
    return TimedSlide(slider, pose0, twist0, final_pose, stop_time, run.solution, s0, handover_time=t_h,
                      _handover=h, _deceleration=decel, evaluations=rate.calls)


#: the compiled time-domain slide is used only for rates of at most this many CasADi instructions:
#: the disk's closed form (about 290) integrates six times faster compiled than in Python, the
#: square's (about 2300: its far-field quadrature is evaluated next to its closed form, branch-free)
#: 1.8 times faster; a support of many points (the pentagon's 960) stays in Python
COMPILED_RATE_INSTRUCTIONS = 4000


def _timed_block(slider: Slider):
    """The compiled DOP853 block of :func:`slide_in_time` for ``slider`` (cached per slider value),
    or None (integrate in Python) if its friction law has no symbolic form or a long one
    (:data:`COMPILED_RATE_INSTRUCTIONS`)."""

    def make():
        import casadi as ca

        rho = slider.rho

        def speed(y):
            return ca.sqrt(y[3] ** 2 + y[4] ** 2 + (rho * y[5]) ** 2)

        def half_the_stop(y, f):  # as the Python path's max_step
            d = -(y[3] * f[3] + y[4] * f[4] + rho**2 * y[5] * f[5]) / speed(y)
            return ca.if_else(d > 0, 0.5 * speed(y) / ca.fmax(d, 1e-300), ca.inf)

        if not slider.friction.has_symbolic_form():
            return None
        y = ca.SX.sym("y", 6)
        rate = ca.Function("planar_rates", [y], [ca.vertcat(*planar_rates(slider, y))])
        if rate.n_instructions() > COMPILED_RATE_INSTRUCTIONS:
            return None
        return dop853_block(rate, speed, half_the_stop, 6)

    return _TIMED_BLOCKS.get(slider.key, make)


_TIMED_BLOCKS = ValueCache(16)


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
    except _OutOfBudget as e:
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
