"""What planners and the verifier draw while they work, into an optional logger.

Core code never imports rerun: a :class:`PlanRecorder` calls the methods of whatever logger it
is given (a :class:`taptraj.viz.Logger` or a recording; see docs/rerun.md for the entity paths)
and does nothing without one. Everything is logged as it is computed, at the tap it belongs to.

The recording's configuration plane is the start-goal line (:func:`recording_plane`): x is the
distance from the start along it, theta the absolute heading. A policy step works in its own
re-oriented plane (:class:`~taptraj.geometry.Plane`); its points map into the recording's
exactly (the plane's line is straight, so x maps affinely), and its cones map with their slopes
divided by the cosine between the two lines (a step whose line is almost perpendicular to the
start-goal line draws no cones).
"""

from __future__ import annotations

import numpy as np

from taptraj.inverse.cone import ReachableCone
from taptraj.geometry import Plane
from taptraj.planners.cspace import ellipse_polygon
from taptraj.problem import Problem
from taptraj.recording import begin_recording, log_summary, recording_plane


class PlanRecorder:
    """Logs one plan (named ``name``, e.g. the planner kind) of ``problem`` into ``logger`` (or nowhere).

    Times: tap k's entities are stamped at the predicted time its slide starts (``clock``, s),
    the sum of the predicted slides before it, which is where the verified slides land too.
    With ``begin`` (default) the object, the recording's plane, the goal and the tolerance box
    are logged first.
    """

    def __init__(self, logger, problem: Problem, name: str, begin: bool = True):
        self.logger = logger
        self.problem = problem
        self.name = name
        self.plane = recording_plane(problem)
        self.clock = 0.0
        self._aims: list[np.ndarray] = []
        self._path: list[np.ndarray] = [problem.start]
        self._iterations = 0
        if logger is not None and begin:
            begin_recording(logger, problem)
            logger.log_goal(problem.goal, tap=0, t=0.0)
            tol = problem.tolerance
            g = self.plane.point(problem.goal) + np.array([0.0, self.plane.heading])
            box = g + np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * [tol.position, tol.heading]
            logger.log_cspace_set("tolerance", box, tap=0, t=0.0)

    def __bool__(self) -> bool:
        return self.logger is not None

    # ------------------------------------------------------------------ mapping
    def to_recording(self, plane: Plane, points) -> np.ndarray:
        """Plane points (k, 2) = (x m, theta rad relative to the plane's heading) -> recording
        points (x along the start-goal line m, absolute theta rad)."""
        z = np.asarray(points, float).reshape(-1, 2)
        xy = plane.origin + z[:, :1] * plane.axis
        return np.column_stack([(xy - self.plane.origin) @ self.plane.axis, plane.heading + z[:, 1]])

    # ------------------------------------------------------------------ per step
    def cone(self, k: int, plane: Plane, cone: ReachableCone, name: str, apex, reach: float) -> None:
        """The wedges of a reachable cone placed at ``apex`` (plane point), rays ``reach`` m long."""
        if self.logger is None:
            return
        c = float(plane.axis @ self.plane.axis)
        if abs(c) < 0.2:
            return
        a = self.to_recording(plane, apex)[0]
        for w in cone.wedges:
            self.logger.log_cone(f"{name}_{'pos' if w.sign > 0 else 'neg'}_x", a, (w.slope_min / c, w.slope_max / c),
                                 w.sign * reach * c, tap=k, t=self.clock)

    def polygons(self, k: int, plane: Plane, name: str, polygons) -> None:
        """Convex sets of the step's plane (e.g. the two-tap subgoal regions) at ``cspace/sets/{name}_{i}``."""
        if self.logger is None:
            return
        for i, poly in enumerate(polygons):
            self.logger.log_cspace_set(f"{name}_{i}", self.to_recording(plane, poly), tap=k, t=self.clock)

    def ellipse(self, k: int, plane: Plane, centre, semi_axes) -> None:
        """The error ellipse of tap k about its aim (plane point), at ``cspace/sets/ellipse``."""
        if self.logger is None or not np.any(np.asarray(semi_axes) > 0):
            return
        axes = np.maximum(np.asarray(semi_axes, float), 1e-9 * np.max(semi_axes))  # a degenerate line stays drawable
        self.logger.log_cspace_set("ellipse", self.to_recording(plane, ellipse_polygon(centre, axes)), tap=k,
                                   t=self.clock)

    def chain(self, plane: Plane, polygons) -> None:
        """A multi-tap chain's cones (plane points), logged once at tap 0."""
        if self.logger is None:
            return
        for i, poly in enumerate(polygons):
            self.logger.log_plan_cone(self.name, i, self.to_recording(plane, poly), tap=0, t=0.0)

    def ipopt(self, progress) -> None:
        """One NLP solve's IPOPT progress rows (objective, inf_pr, inf_du), continuing the
        ``iteration`` count of the plan's earlier solves."""
        if self.logger is None or not len(progress):
            return
        self.logger.log_ipopt(self.name, progress, start=self._iterations)
        self._iterations += len(progress)

    def nlp_tap(self, k: int, tap, errors, t: float) -> None:
        """An NLP tap (:class:`~taptraj.nlp.result.NlpTap`) taken as tap k: its collocated path,
        its margin (clearance, m) and its error ellipse (``errors`` an ErrorModel) about the
        collocated rest pose, in the recording's plane."""
        if self.logger is None:
            return
        from taptraj.nlp.record import ellipse_ring

        ring = ellipse_ring(tap, errors, self.plane.origin, self.plane.direction)
        self.logger.log_plan_tap(self.name, k, tap.path, margin=tap.margin.clearance, ellipse=ring, t=t)

    def tap(self, tap) -> None:
        """Tap ``tap`` (a PlannedTap) is planned: grow the planned path, mark its aim, move the clock."""
        if tap.index == 0:
            self._aims, self._path = [], [self.problem.start]
        self._aims.append(tap.target if tap.target is not None else tap.predicted_pose)
        self._path.append(tap.predicted_pose)
        if self.logger is not None:
            self.logger.log_plan_path(self.name, np.array(self._path), tap=tap.index, t=self.clock)
            self.logger.log_plan_subgoals(self.name, np.array(self._aims), tap=tap.index, t=self.clock)
        self.clock += tap.stop_time

    def summary(self, plan) -> None:
        """The finished plan's text and scalars, at the end of its last tap."""
        log_summary(self.logger, plan, self.name)
