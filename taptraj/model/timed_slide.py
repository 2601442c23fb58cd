"""The slide to rest integrated in time: eq. (3)-(4) as they stand, the independent check of
:func:`taptraj.model.sliding.slide` that the shooting verifier (:mod:`taptraj.verify`) runs.

State: the centre-of-mass pose and world twist ``(X, Y, theta, vx, vy, omega)`` (m, m, rad, m/s,
m/s, rad/s), integrated by DOP853 in Python or as compiled CasADi blocks of steps, handed over to
the frozen-direction tail (:func:`taptraj.model.slide_rates.add_tail`) near rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taptraj import deadline
from taptraj.errors import SolveError
from taptraj.integrate import dop853, dop853_block, dop853_compiled
from taptraj.model.shapes import com_pose, footprint_pose
from taptraj.model.slide_rates import add_tail, planar_rates
from taptraj.model.slider import Slider, ValueCache
from taptraj.model.sliding import (MAX_EVALUATIONS, Budgeted, OutOfBudget, Slide, Trajectory, initial_state,
                                    sample_times)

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
    pose0, twist0, s0 = initial_state(slider, v0, omega0, pose0)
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
    except OutOfBudget as e:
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
