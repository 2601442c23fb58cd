"""The multi-tap planner (paper §3.2.3) as a feedback policy: a chain of cones built backwards from the goal.

Coordinates. The chain lives in the goal's configuration plane: ``zeta = state - goal`` in the
re-oriented plane of :mod:`taptraj.planners.cspace` (x towards the goal, theta the heading), so
the current state is always ``zeta = (-d, -alpha)``, to the left of the goal. Taps along the
chain push towards the goal (+x). Because the plane is re-oriented at every step, a state beyond
the goal is the mirror image of one before it (x -> -x); the chain is built for an axisymmetric
object, whose cone is the same at every state and symmetric, so one chain serves both sides.

The chain. Cone 0 is the goal tolerance, the box ``|x| <= position``, ``|theta| <= heading``
about the goal; its centre is the goal. Cone i (i >= 1) is the set of states whose tap aimed at
the centre ``c_{i-1}`` of cone i - 1 is within the device's limits and lands with its whole
error ellipse (:class:`~taptraj.problem.ErrorModel`) inside cone i - 1: with ``D = c_{i-1} - zeta``
the tap, ``zeta = c_{i-1} - lam u`` for the fan's +x rays ``u`` and ``lam`` up to the longest tap
whose ellipse about ``c_{i-1}`` fits (:func:`~taptraj.planners.cspace.fit_lengths`, closed form per
ray) and the speed range allows. Cone 1's ellipse must fit the tolerance with the position
error combining the along-track and the sideways error (``max(translation, lateral)``); later
cones ignore the sideways error, which the next plane's re-orientation absorbs. Each cone is
convex (the fan's wedge intersected with a convex set of taps); its polygon through the rays'
boundary points is an inner approximation; its centre is the polygon's area centroid (on the
axis theta = 0, by symmetry). The number of cones is ``planner.cones`` (default ``max_taps - 1``:
one tap to enter the chain plus one per cone).

The policy (§3.2.3): within the tolerance, stop; in cone i (the lowest i that holds the state),
tap to the centre of cone i - 1 (to the goal from cone 1); otherwise tap into the closest cone
(nearest to the current configuration in (x, rho theta)), on either side of the goal, such that
the tap's whole error ellipse lies inside that cone. The expected number of taps is i from cone
i and 1 + i when entering cone i. A tap's ``margin`` is its ellipse's clearance (m, in the
(x, rho theta) metric) inside the cone it aims into. If no cone can be entered (the chain is too
short for the rotation still to be done), the policy takes the exact planner's tap
(``extras: fallback: exact``).

Polygons. A polygon's cone depends on its heading relative to the push, so one chain of cones in
one plane would not describe every state: for a polygon the chain lives in (x, y, theta), its
cones are where the tap to the previous centre is feasible and lands its error ellipse in the
previous cone, with the next tap's feasibility linearised in the pose error
(:mod:`taptraj.planners.polygon_chain`); the policy is the same.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from taptraj.errors import InfeasibleError
from taptraj.plan import PlannedTap
from taptraj.planners.base import FeedbackPolicy
from taptraj.geometry import polygon_centroid
from taptraj.planners.cspace import cast, ellipse_margin, fit_lengths, nearest, Region
from taptraj.planners.exact import ExactPolicy
from taptraj.planners.polygon_chain import PolygonChain
from taptraj.problem import PlannerKind, Problem


class MultitapPolicy(FeedbackPolicy):
    """§3.2.3: a chain of cones from the goal; tap along it, or into it.

    Attributes
    ----------
    cones : list of ndarray
        Cone i's polygon (k, 2) in goal coordinates (x m, theta rad); cone 0 is the tolerance box.
    centres : list of ndarray
        Each cone's centre (2,), goal coordinates.

    Examples
    --------
    >>> from taptraj.problem import load_problem
    >>> policy = MultitapPolicy(load_problem("problems/paper_positioning.yaml"))
    >>> len(policy.cones) - 1 == policy.problem.max_taps - 1
    True
    """

    kind = PlannerKind.MULTITAP
    cone_or_polygon = True

    def __init__(self, problem: Problem, logger=None):
        super().__init__(problem, logger)
        self._exact = None
        if not self.model.axisymmetric:
            self.polygon = self._polygon_chain()
            return
        self.polygon = None
        self.cones, self.centres, self.regions = self._chain()
        chain = self.regions[1:]  # cones 1..n, then their mirror images beyond the goal
        self.targets = Region.of([(r.A[0], r.b[0]) for r in chain] + [(r.mirrored().A[0], r.mirrored().b[0])
                                                                      for r in chain])
        start = self.plane(self.problem.start)  # the chain drawn in the start's plane, about the goal
        goal = start.point(self.problem.goal)
        self.record.chain(start, [goal + c for c in self.cones])

    # ------------------------------------------------------------------ the chain
    def _polygon_chain(self) -> PolygonChain:
        p = self.problem
        em = p.error_model
        errors = (em.confidence * em.translation, em.confidence * em.rotation, em.confidence * em.lateral)
        chain = PolygonChain(self.model.two_taps.reach, p.slider.body, p.start, p.goal, p.tolerance, errors,
                             self.options.cones or max(p.max_taps - 1, 1), self.options.inset)
        if not chain.cones:
            raise InfeasibleError("the tolerance cannot hold: no tap on the polygon's edges lands its whole error "
                                  "ellipse in it (the device's slowest strike is too long, or the error model too "
                                  "wide)")
        return chain

    def _chain(self):
        p = self.problem
        fan, _ = self.model.fan(p.goal, 0.0)
        fwd = fan.subset(fan.rays(1))
        dirs = fwd.directions
        em = p.error_model
        tol = p.tolerance
        box = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * [tol.position, tol.heading]
        cones, centres, regions = [box], [np.zeros(2)], [Region.polygon(box)]
        n = self.options.cones or max(p.max_taps - 1, 1)
        inner = float(fwd.length_min.max())
        for i in range(1, n + 1):
            ex = em.confidence * (max(em.translation, em.lateral) if i == 1 else em.translation)
            fit = fit_lengths(centres[-1], dirs, regions[-1], (ex, em.confidence * em.rotation))
            top = np.minimum(fit, fwd.length_max)
            ok = np.nonzero(top > inner * (1 + 1e-9))[0]
            if not len(ok):
                if i == 1:
                    raise InfeasibleError(self._why_no_last_cone(fwd, ex))
                break
            c = centres[-1]
            poly = np.array([c - inner * dirs[ok[0]], *(c - top[j] * dirs[j] for j in ok), c - inner * dirs[ok[-1]]])
            cones.append(poly)
            centres.append(polygon_centroid(poly))
            regions.append(Region.polygon(poly))
        return cones, centres, regions

    def _why_no_last_cone(self, fwd, ex: float) -> str:
        tol = self.problem.tolerance
        longest_ok = tol.position / ex if ex > 0 else math.inf
        return (f"the tolerance cannot hold: the last tap's error ellipse (confidence x translation = {ex:.3g} of "
                f"its length) fits the {tol.position * 1e3:.3g} mm tolerance only for taps up to "
                f"{longest_ok * 1e3:.3g} mm, but the device's slowest strike moves the object at least "
                f"{fwd.length_min.min() * 1e3:.3g} mm")

    # ------------------------------------------------------------------ the policy
    def step(self, pose, index: int = 0) -> PlannedTap | None:
        if self.done(pose):
            return None
        if self.polygon is not None:
            return self.polygon_step(pose, index)
        plane = self.plane(pose)
        goal = plane.point(self.problem.goal)
        zeta = -goal
        fan, cone = self.model.fan(pose, plane.direction)
        self.record.cone(index, plane, cone, "reach", (0.0, 0.0), 1.5 * max(goal[0], self.size))
        em = self.problem.error_model
        errors = em.confidence * np.array([em.translation, em.rotation])
        for i in range(1, len(self.regions)):
            if self.regions[i].contains(zeta):
                aim = self.centres[i - 1]
                axes = errors * np.abs(aim - zeta)
                margin = ellipse_margin(self.regions[i - 1], 0, aim, axes, self.rho)
                self.record.ellipse(index, plane, goal + aim, axes)
                return self.make_tap(index, pose, plane, goal + aim, i, margin, cone=i, entry=False)
        # enter the chain: the closest cone (either side of the goal) that holds the tap's ellipse
        targets, n = self.targets, len(self.regions) - 1
        lo, hi = cast(zeta, fan.directions, targets, fan.length_min, fan.length_max, tuple(errors))
        choice = nearest(zeta, fan.directions, lo, hi, self.rho, None, self.options.inset)
        if choice is None:
            return self._fallback(index, pose)
        i = choice.piece % n + 1
        axes = errors * np.abs(choice.point - zeta)
        margin = ellipse_margin(targets, choice.piece, choice.point, axes, self.rho)
        self.record.ellipse(index, plane, goal + choice.point, axes)
        return self.make_tap(index, pose, plane, goal + choice.point, 1 + i, margin, cone=i, entry=True,
                             beyond_goal=bool(choice.piece >= n))

    def polygon_step(self, pose, index: int) -> PlannedTap:
        """The polygon chain's tap (:meth:`~taptraj.planners.polygon_chain.PolygonChain.step`), or
        the exact planner's if no cone can be entered (or its command cannot be fired), or if the
        exact planner expects fewer taps from here (one straight to the goal against the chain's
        two or more, two against its three or more: outside the error model a tap often lands
        short of the cone it aimed into, and following the chain from there would spend taps the
        exact planner does not need; on ties the chain)."""
        tap = self.polygon.step(pose)
        if tap is None:
            return self._fallback(index, pose)
        if tap.expected >= 2:
            fewer = [s for s in self._exact_policy().polygon_subgoals(pose, None, required=False)
                     if s.expected < tap.expected]
            if fewer:
                try:
                    return self._tagged(self._exact_policy().first_feasible(index, pose, fewer))
                except InfeasibleError:
                    pass
        try:
            return self.tap_to(index, pose, tap.target, tap.expected, tap.margin, cone=tap.cone,
                               entry=tap.entry)
        except InfeasibleError:
            return self._fallback(index, pose)

    def _exact_policy(self) -> ExactPolicy:
        if self._exact is None:
            self._exact = ExactPolicy(self.problem.with_planner(PlannerKind.EXACT))
        return self._exact

    @staticmethod
    def _tagged(tap: PlannedTap) -> PlannedTap:
        return replace(tap, extras=replace(tap.extras, fallback="exact"))

    def _fallback(self, index, pose) -> PlannedTap:
        return self._tagged(self._exact_policy().step(pose, index))
