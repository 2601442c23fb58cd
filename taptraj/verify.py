"""The shooting verifier: every plan, from every planner family, re-simulated before it is reported.

Each tap's device command is fired through the forward model from the pose the previous
*verified* tap really reached (the start for the first): first contact of the striker with the
object and Routh's impact (:func:`~taptraj.model.device.simulate_command`), then the slide
integrated **in the time domain** by DOP853 (:func:`~taptraj.model.timed_slide.slide_in_time`; not the
scaling-law table and not a collocation, so a planner's model and the verifier share only the
equations of motion; step by step in Python, or the same steps compiled as CasADi blocks when
CasADi is loaded and no logger needs the slides' paths). Each
tap records its verified pose and twist next to the planner's prediction (``mismatch`` = verified
- predicted).

A plan is :attr:`~taptraj.plan.PlanStatus.SOLVED` only if the verified final pose is within the
goal tolerance. Otherwise it is ``verification_failed`` and ``broken_tap`` names the tap that
broke it: the first whose verified rest pose misses its predicted one by more than the goal
tolerance (in position or heading), else the last tap; a command that misses the object from the
verified pose breaks the plan at that tap, and the taps after it stay unverified.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import replace
from functools import partial

import numpy as np

from taptraj.errors import InfeasibleError
from taptraj.model.device import simulate_command
from taptraj.model.timed_slide import slide_in_time
from taptraj.plan import Plan, PlanStatus
from taptraj.problem import Problem
from taptraj.recording import begin_recording, log_summary

#: rtol of the verifier's time-domain slides
RTOL = 1e-10


def verify(problem: Problem, plan: Plan, logger=None, rtol: float = RTOL, compiled: bool | None = None) -> Plan:
    """Re-simulate ``plan`` tap by tap (see the module docstring) and return it with verified
    poses, ``final_pose``, ``goal_error``, ``verify_time_s`` and its status.

    ``logger`` (optional) receives each verified tap (device, contact, impulse, friction cone and
    its slide, on the ``tap`` and ``time`` timelines) and the plan's summary. ``compiled``: the
    slides' DOP853 steps as one compiled CasADi block (``slide_in_time(compiled=True)``: the same
    method, step control and rtol, several times faster, no dense output); by default when no
    logger needs the slides' paths and CasADi is already imported (importing it costs more than
    verifying a plan step by step in Python).
    """
    t0 = time.perf_counter()
    slider, device = problem.slider, problem.device
    begin_recording(logger, problem)
    pose = np.asarray(problem.start, float)
    taps = list(plan.taps)
    broken, why = None, ""
    if compiled is None:
        compiled = logger is None and "casadi" in sys.modules
    in_time = partial(slide_in_time, rtol=rtol, compiled=bool(compiled))
    for k, tap in enumerate(plan.taps):
        try:
            out = simulate_command(slider, device, tap.command, pose, rest=in_time)
        except InfeasibleError as e:
            broken, why = k, f"tap {k} fired from the verified pose: {e}"
            break
        s = out.slide
        taps[k] = replace(tap, verified_pose=s.final_pose, verified_twist=s.twist0.copy())
        if logger is not None:
            logger.log_tap(k, tap.command.pose, out.contact.point, out.impulse, tap.command.speed, slide=s,
                           normal=out.contact.normal, mu_contact=device.striker.mu)
        pose = s.final_pose
    tol = problem.tolerance
    err = tol.error(pose, problem.goal)
    ok = broken is None and err.within(tol)
    if ok:
        status = PlanStatus.SOLVED
        message = (f"verified: {len(taps)} tap(s) re-simulated, final pose {err.position * 1e3:.3g} mm and "
                   f"{math.degrees(err.heading):.3g} deg from the goal")
    else:
        status = PlanStatus.VERIFICATION_FAILED
        if broken is None and not taps:
            why = "the plan has no taps"
        elif broken is None:
            broken = _breaking_tap(taps, tol)
            m = taps[broken].mismatch
            why = (f"tap {broken} rests {math.hypot(m[0], m[1]) * 1e3:.3g} mm and "
                   f"{math.degrees(abs(m[2])):.3g} deg from where the plan predicted")
        message = (f"verification failed: the re-simulated plan ends {err.position * 1e3:.3g} mm and "
                   f"{math.degrees(err.heading):.3g} deg from the goal (tolerance {tol.position * 1e3:.3g} mm, "
                   f"{math.degrees(tol.heading):.3g} deg); {why}")
    out = replace(plan, status=status, taps=tuple(taps), final_pose=pose.copy(), goal_error=err,
                  verify_time_s=time.perf_counter() - t0, message=message, broken_tap=None if ok else broken)
    log_summary(logger, out)
    return out


def _breaking_tap(taps, tol) -> int:
    """The first tap whose verified rest pose misses its prediction by more than the tolerance."""
    for k, t in enumerate(taps):
        m = t.mismatch
        if m is not None and (math.hypot(m[0], m[1]) > tol.position or abs(m[2]) > tol.heading):
            return k
    return len(taps) - 1
