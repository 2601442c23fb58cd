"""The conservative two-tap planner (paper §3.2.2) as a feedback policy.

As the exact planner (:mod:`taptraj.planners.exact`: one tap if the goal is in the cone, else the
first tap of a two-tap plan), but the subgoal is chosen so that the first tap's whole **error
ellipse** lies inside the region of feasible subgoals: the states reachable from the current one
in one tap from which one more tap reaches the goal (the fan's one-tap wedge intersected with its
backprojection at the goal, device limits included), as in the paper's Fig. 5. The ellipse of a
tap of displacement ``(dx, dtheta)`` has semi-axes ``confidence * translation * |dx|`` along x and
``confidence * rotation * |dtheta|`` along theta (:class:`~taptraj.problem.ErrorModel`; the
paper's degenerate error line is ``translation: 0``). Requiring the ellipse inside the
intersection rather than only inside the backprojection (which is all that reaching the goal in
one more tap needs) follows the paper's figure and is the stricter choice.

The sideways error (``lateral``) leaves the plane: after the tap the next plane is re-oriented
towards the goal from where the object really is, which absorbs it (it changes the distance to
the goal only to second order), so the subgoal choice ignores it.

Among the subgoals whose ellipse fits, the closest (to the current configuration, or to the goal
with ``closest_to: goal``), found by casting the fan's rays with the ellipse's support added to
every half-plane (:func:`~taptraj.planners.cspace.cast`: exact along each ray). The tap's
``margin`` is the clearance (m, in the (x, rho theta) metric) between its ellipse and the region's
boundary. When no ellipse fits (the error model is too wide for the cones), the policy falls back
to the exact subgoal (``extras: fallback: exact``) and reports its negative margin.
"""

from __future__ import annotations

import numpy as np

from taptraj.geometry import Plane
from taptraj.plan import PlannedTap
from taptraj.planners.cspace import cast, ellipse_margin, Fan, nearest, Region
from taptraj.planners.exact import ExactPolicy
from taptraj.problem import PlannerKind


class ConservativePolicy(ExactPolicy):
    """§3.2.2: the first tap's error ellipse inside the feasible subgoals.

    Examples
    --------
    >>> from taptraj.problem import load_problem
    >>> policy = ConservativePolicy(load_problem("problems/paper_positioning.yaml"))
    >>> tap = policy.step(policy.problem.start)
    >>> tap.expected_taps, tap.margin > 0
    (2, True)
    """

    kind = PlannerKind.CONSERVATIVE

    def subgoal(self, index, plane: Plane, fan: Fan, goal):
        back = fan.backprojection(goal, coarse=True)  # a whole ellipse must fit one convex piece
        errors = self.problem.error_model.coefficients
        best, region = None, None
        for sign in (1, -1):
            rays = fan.rays(sign)
            if not len(rays):
                continue
            feasible = fan.wedge(sign) & back  # reachable from here and reaching the goal
            sub = fan.subset(rays)
            lo, hi = cast((0.0, 0.0), sub.directions, feasible, sub.length_min, sub.length_max, errors)
            c = nearest((0.0, 0.0), sub.directions, lo, hi, self.rho, self.reference(goal), self.options.inset)
            if c is not None and (best is None or c.distance < best.distance):
                best, region = c, feasible
        extras = {}
        if best is None:  # no ellipse fits: the exact subgoal, with its (negative) margin
            point, _, _ = super().subgoal(index, plane, fan, goal)
            best, region = point, fan.sectors() & fan.backprojection(goal)
            extras["fallback"] = "exact"
        else:
            best = best.point
        self.record.ellipse(index, plane, best, self.problem.error_model.semi_axes(*best))
        return best, self.margin(region, best), extras

    def polygon_step(self, pose, index: int) -> PlannedTap:
        """The polygon's tap (:mod:`taptraj.planners.polygon`) whose error ellipse (sampled boundary)
        lies in the goal's backprojection; else the exact subgoal (``fallback: exact``). ``margin``
        (m): the ellipse could grow by ``(scale - 1)`` times its smallest semi-axis (x, y, rho theta)
        and its sampled boundary would still reach the goal in one tap (negative: it does not fit);
        None for a tap straight to the goal (its ellipse is the tolerance's business)."""
        em = self.problem.error_model
        errors = (em.confidence * em.translation, em.confidence * em.rotation, em.confidence * em.lateral)
        search = self.model.two_taps
        subs = self.polygon_subgoals(pose, errors)
        extras = {}
        if not any(s.expected == 2 for s in subs):  # no ellipse fits: the exact subgoals, with their scales
            if not subs:
                extras["fallback"] = "exact"
            subs += [search.with_scale(pose, s, self.problem.goal, errors)
                     for s in self.polygon_subgoals(pose, None) if s.expected == 2]

        def margin(sub):
            if sub.expected == 1:
                return None
            axes = np.array(errors) * np.array([sub.length, abs(sub.pose[2] - pose[2]) * self.rho, sub.length])
            smallest = float(np.min(axes[axes > 0])) if np.any(axes > 0) else 0.0
            return (sub.scale - 1.0) * smallest

        return self.first_feasible(index, pose, subs, margin, **extras)

    def margin(self, region: Region, point) -> float:
        """The clearance of the tap's error ellipse in the best piece of ``region`` (m)."""
        axes = self.problem.error_model.semi_axes(*point)
        return max(ellipse_margin(region, j, point, axes, self.rho) for j in range(region.pieces))
