"""What a plan logs into an optional logger, shared by the planners and the shooting verifier.

Core code never imports rerun: these functions call the methods of whatever logger they are
given (a :class:`taptraj.viz.Logger` or a recording; see docs/rerun.md for the entity paths) and
do nothing without one. The recording's configuration plane is the start-goal line
(:func:`recording_plane`): x the distance from the start along it, theta the absolute heading.
The planners' own drawing (cones, subgoal regions, ellipses, the planned path) is
:class:`taptraj.planners.recorder.PlanRecorder`, which builds on these.
"""

from __future__ import annotations

import math

from taptraj.geometry import Plane
from taptraj.plan import Plan
from taptraj.problem import Problem


def recording_plane(problem: Problem) -> Plane:
    """The plane of a plan's recording: along the start-goal line, from the start."""
    return Plane.towards(problem.start, problem.goal, problem.slider.body.footprint.size)


def begin_recording(logger, problem: Problem) -> Plane:
    """Log the object and the recording's configuration plane (once per recording); the plane."""
    plane = recording_plane(problem)
    if logger is not None:
        logger.log_object(problem.slider.body)
        logger.set_cspace_axis(plane.direction, plane.origin)
    return plane


def log_summary(logger, plan: Plan, name: str | None = None) -> None:
    """The finished plan's text and scalars, at the end of its last tap (``name`` defaults to the
    plan's planner kind)."""
    if logger is None:
        return
    e = plan.goal_error
    lines = [f"**{plan.planner}**: {plan.status.value}, {len(plan.taps)} tap(s)"
             + (f" (expected {plan.expected_taps})" if plan.expected_taps is not None else ""),
             plan.message]
    values = {"taps": len(plan.taps), "solve_time_s": plan.solve_time_s}
    if e is not None:
        lines.append(f"goal error {e.position * 1e3:.3f} mm, {math.degrees(e.heading):.3f} deg")
        values |= {"error_position": e.position, "error_heading": e.heading}
    if plan.verify_time_s:
        values["verify_time_s"] = plan.verify_time_s
    text = "\n\n".join(line for line in lines if line)
    k = max(len(plan.taps) - 1, 0)
    logger.log_plan_results(plan.planner if name is None else name, values, text, tap=k)
    logger.log_results({}, text, tap=k)
