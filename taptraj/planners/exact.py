"""The exact two-tap planner (paper §3.2.1) as a feedback policy.

At every step, in the configuration plane re-oriented at the current pose
(:class:`~taptraj.geometry.Plane`: x towards the goal, theta the heading change):

1. If the pose is within the tolerance, stop.
2. If the goal ``G = (d, alpha)`` lies in the reachable cone
   (:class:`~taptraj.inverse.cone.ReachableCone`) and one tap of that slope and length is
   within the device's speed range, tap straight to it.
3. Otherwise tap to the first point of an exact two-tap plan: a **subgoal** in the current
   state's one-tap set (its fan, device limits included) from which one more tap reaches G,
   i.e. in the fan reflected at G (§3.1, Fig. 4).

"Closest" feasible subgoal. The paper does not say closest to what; we define it as the point of
the feasible set nearest a reference in the (x, rho theta) metric: the current configuration by
default (``closest_to: current``: the smallest first tap), or the goal (``closest_to: goal``: the
smallest last tap, so its error is smallest). Because the nearest point of the set lies on its
boundary (both taps at the edge of their cones), both taps' slopes are kept ``inset`` (a
fraction of the slope range) inside the wedges' edges, and the tap's length a fraction
``inset`` inside its feasible interval. For a goal with too much rotation for its distance
(alpha > k d), the subgoal is either beyond the goal (tap forward, then back) or behind the start
(back, then forward); closest to the current configuration picks the one behind, whose first tap
is the shorter.

Found by casting the fan's rays (:func:`~taptraj.planners.cspace.cast`) through the
backprojection: exact along each ray, so the only approximation is the rays' spacing.

Margins: none (the exact planner ignores the error model). ``extras``: ``two_tap`` (bool).
"""

from __future__ import annotations

import math

import numpy as np

from taptraj.errors import InfeasibleError
from taptraj.plan import PlannedTap
from taptraj.planners.base import FeedbackPolicy
from taptraj.planners.cones import subgoal_region
from taptraj.geometry import Plane
from taptraj.planners.cspace import cast, Fan, nearest, RayChoice, Region
from taptraj.planners.polygon import Subgoal
from taptraj.problem import PlannerKind, SubgoalChoice


class ExactPolicy(FeedbackPolicy):
    """§3.2.1: one tap when the goal is in the cone, else the first tap of an exact two-tap plan.

    Examples
    --------
    >>> from taptraj.problem import load_problem
    >>> policy = ExactPolicy(load_problem("problems/paper_positioning.yaml"))
    >>> tap = policy.step(policy.problem.start)
    >>> tap.expected_taps, tap.extras.two_tap
    (2, True)
    """

    kind = PlannerKind.EXACT
    cone_or_polygon = True

    def step(self, pose, index: int = 0) -> PlannedTap | None:
        if self.done(pose):
            return None
        if not self.model.axisymmetric:
            return self.polygon_step(pose, index)
        plane = self.plane(pose)
        fan, cone = self.model.fan(pose, plane.direction)
        goal = plane.point(self.problem.goal)
        self.record.cone(index, plane, cone, "reach", (0.0, 0.0), 1.5 * max(goal[0], self.size))
        if self.one_tap(fan, cone, plane, goal):
            try:
                return self.direct(index, pose, plane, goal)
            except InfeasibleError:
                pass  # at a device limit after all: take two taps
        return self.two_tap(index, pose, plane, fan, cone, goal)

    # ------------------------------------------------------------------ one tap
    def one_tap(self, fan: Fan, cone, plane: Plane, goal) -> bool:
        """Whether one tap reaches the plane point ``goal``: in the cone, with a length the
        device's speed range allows on that slope (interpolated between the fan's rays)."""
        if goal[0] <= 0 or not cone.contains([goal[0], plane.heading + goal[1]]):
            return False
        rays = fan.rays(1)
        slope = goal[1] / goal[0]
        lo = np.interp(slope, fan.slope[rays], fan.length_min[rays])
        hi = np.interp(slope, fan.slope[rays], fan.length_max[rays])
        return bool(lo <= goal[0] <= hi)

    def direct(self, index, pose, plane: Plane, goal) -> PlannedTap:
        """The tap straight to the goal (expected: this one)."""
        return self.make_tap(index, pose, plane, goal, 1, None, two_tap=False)

    # ------------------------------------------------------------------ polygons
    def polygon_step(self, pose, index: int) -> PlannedTap:
        """The tap of a polygon (:mod:`taptraj.planners.polygon`): straight to the goal, or to
        the closest subgoal of a two-tap plan in (x, y, theta)."""
        return self.first_feasible(index, pose, self.polygon_subgoals(pose, None))

    def polygon_subgoals(self, pose, errors, required: bool = True) -> list[Subgoal]:
        """The search's targets from ``pose``, best first; InfeasibleError if there is none (an
        empty list if not ``required``)."""
        found = self.model.two_taps.subgoals(pose, self.problem.goal, errors,
                                             self.options.closest_to is SubgoalChoice.GOAL)
        if not found and errors is None and required:
            e = self.problem.tolerance.error(pose, self.problem.goal)
            raise InfeasibleError(f"no two-tap plan reaches the goal ({e.position * 1e3:.4g} mm, "
                                  f"{math.degrees(e.heading):.4g} deg) with taps on the polygon's edges within the "
                                  f"device's speed range")
        return found

    def first_feasible(self, index, pose, subs, margin=lambda sub: None, **extras) -> PlannedTap:
        """The tap to the first of ``subs`` whose command the device can fire (InfeasibleError, the
        last one's, if none)."""
        error = None
        for sub in subs:
            try:
                return self.polygon_tap(index, pose, sub, margin(sub), **extras)
            except InfeasibleError as e:
                error = e
        raise error

    def polygon_tap(self, index, pose, sub: Subgoal, margin: float | None, **extras) -> PlannedTap:
        """The tap aiming at ``sub`` (its plane: x along the footprint centre's move)."""
        return self.tap_to(index, pose, sub.pose, sub.expected, margin, two_tap=sub.expected == 2, **extras)

    # ------------------------------------------------------------------ two taps
    def two_tap(self, index, pose, plane: Plane, fan: Fan, cone, goal) -> PlannedTap:
        """The first tap of a two-tap plan through the subgoal :meth:`subgoal` chooses."""
        self.record.cone(index, plane, cone.backprojection([goal[0], plane.heading + goal[1]]), "goal",
                         goal, -1.5 * max(goal[0], self.size))
        if self.record:
            self._log_subgoals(index, plane, cone, goal)
        point, margin, extras = self.subgoal(index, plane, fan, goal)
        return self.make_tap(index, pose, plane, point, 2, margin, two_tap=True, **extras)

    def subgoal(self, index, plane: Plane, fan: Fan, goal):
        """The subgoal (plane point), the tap's margin (None here) and extras for the tap."""
        choice = self.choose(fan, fan.backprojection(goal), goal)
        if choice is None:
            raise InfeasibleError(self.why_no_subgoal(fan, goal))
        return choice.point, None, {}

    def reference(self, goal):
        return goal if self.options.closest_to is SubgoalChoice.GOAL else None

    def choose(self, fan: Fan, back: Region, goal) -> RayChoice | None:
        """The closest feasible subgoal (see the module docstring)."""
        lo, hi = cast((0.0, 0.0), fan.directions, back, fan.length_min, fan.length_max)
        return nearest((0.0, 0.0), fan.directions, lo, hi, self.rho, self.reference(goal), self.options.inset)

    def why_no_subgoal(self, fan: Fan, goal) -> str:
        d, alpha = goal
        longest = fan.longest
        slope = float(np.max(np.abs(fan.slope))) if len(fan.slope) else 0.0
        if 2 * longest < d:
            return (f"no two-tap plan: the goal is {d * 1e3:.4g} mm away and one tap moves the object at most "
                    f"{longest * 1e3:.4g} mm (the device's top speed)")
        if abs(alpha) > 2 * slope * longest:
            return (f"no two-tap plan: the goal needs {math.degrees(abs(alpha)):.4g} deg and one tap turns the "
                    f"object at most {math.degrees(slope * longest):.4g} deg")
        return (f"no two-tap plan reaches the goal ({d * 1e3:.4g} mm, {math.degrees(alpha):.4g} deg) within the "
                f"device's speed range (taps {fan.length_min.min() * 1e3:.3g} to {longest * 1e3:.4g} mm long)")

    def _log_subgoals(self, index, plane: Plane, cone, goal) -> None:
        """The two-tap subgoal region of the reachable cones (cone ∩ backprojection, Fig. 4) for the recording."""
        h = plane.heading
        g = np.array([goal[0], h + goal[1]])
        span = max(abs(goal[0]), self.size * 0.2)
        tspan = max(abs(goal[1]), cone.half_width * span)
        window = (-1.5 * span, 2.5 * span, h - 2 * tspan, h + 2 * tspan)
        regions = subgoal_region(cone, cone.backprojection(g), window)
        self.record.polygons(index, plane, "subgoals", [r - np.array([0.0, h]) for r in regions])
