"""What every planner is: a :class:`Planner` turns a problem into a nominal :class:`~taptraj.plan.Plan`;
a :class:`FeedbackPolicy` is a planner that answers "which tap now?" from any pose and plans by
rolling itself out.

The rollout (:meth:`FeedbackPolicy.plan`) starts at the problem's start, asks :meth:`step` for a
tap, moves to the tap's predicted rest pose (the policy's nominal model,
:mod:`taptraj.planners.tapmodel`), and repeats until the policy says the pose is within the
tolerance or ``max_taps`` taps are used. The plan comes back :attr:`~taptraj.plan.PlanStatus.UNVERIFIED`
(or infeasible, with the reason and the best pose found, or ``solve_failed`` if a numerical
solve inside a step did not converge); :func:`taptraj.solving.solve` then verifies it.

Infeasibility. Before rolling out, an axisymmetric problem is checked against bounds that hold
for any planner: one tap turns the object by at most (cone half-width) x (longest tap) and moves it
at most the longest tap the device's top speed gives, and a goal outside the cone needs at least
two taps. A policy that finds no tap raises :class:`~taptraj.errors.InfeasibleError`; the plan then
carries the message and the best pose: the nearest to the goal among the poses reached and the
poses one more tap can reach (:meth:`FeedbackPolicy.nearest_reachable`).
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from taptraj import deadline
from taptraj.errors import ConfigError, InfeasibleError, SolveError, TaptrajError
from taptraj.model.device import TapOutcome
from taptraj.model.shapes import Polygon
from taptraj.plan import Plan, PlannedTap, PlanStatus, TapExtras
from taptraj.geometry import Plane
from taptraj.planners.recorder import PlanRecorder
from taptraj.planners.tapmodel import TapModel
from taptraj.problem import PlannerKind, Problem


@dataclass(frozen=True)
class ReachBounds:
    """The goal seen from a pose, against what one tap can do (axisymmetric objects exactly).

    ``distance`` (m) and ``rotation`` (rad) of the goal in the pose's configuration plane;
    ``longest`` (m) the longest tap the device's top speed gives; ``half_width`` (rad/m) the
    reachable cone's; ``taps`` the taps the distance and the rotation need at least (the
    tolerance's slack allowed; ``inf`` if none reach); ``in_cone`` whether one tap's cone holds the goal.
    """

    distance: float
    rotation: float
    longest: float
    half_width: float
    taps: float
    in_cone: bool


class Planner(ABC):
    """A planner for one problem; ``logger`` (optional) receives what it computes as it goes.

    Subclasses set ``kind`` and implement :meth:`plan`. ``problem.planner`` holds the options;
    a problem whose planner block names another kind gets this kind's defaults.
    """

    kind: ClassVar[PlannerKind]
    #: (why, what else to use) if this planner plans axisymmetric objects only, else None
    axisymmetric_only: ClassVar[tuple[str, str] | None] = None
    #: True for the planners of the configuration plane (§3.1) that plan an axisymmetric object by
    #: its reachable cone and a polygon in (x, y, theta): no other object (a disk whose centre of
    #: mass or support is off its centre is neither)
    cone_or_polygon: ClassVar[bool] = False

    def __init__(self, problem: Problem, logger=None):
        why = self.applies(problem)
        if why is not None:
            raise ConfigError(f"{problem.source}: planner.kind: {why}")
        self.problem = problem.with_planner(self.kind)
        self.options = self.problem.planner
        self.record = PlanRecorder(logger, self.problem, self.kind.value)

    @classmethod
    def applies(cls, problem: Problem) -> str | None:
        """None if this planner can plan ``problem``, else why not (one line)."""
        law = problem.slider.friction
        if law.axisymmetric and law.homogeneous:
            return None
        footprint = problem.slider.body.footprint
        if cls.cone_or_polygon and not isinstance(footprint, Polygon):
            return (f"the {cls.kind.value} planner plans axisymmetric objects and polygons; this "
                    f"{type(footprint).__name__.lower()} is not axisymmetric (its centre of mass or support is off "
                    "its centre): use nlp")
        if cls.axisymmetric_only is None:
            return None
        why, instead = cls.axisymmetric_only
        return f"the {cls.kind.value} planner needs an axisymmetric object ({why}); use {instead}"

    @abstractmethod
    def plan(self) -> Plan:
        """The nominal plan (unverified), or an infeasible / failed one with the reason."""

    def _plan(self, status: PlanStatus, taps, t0: float, message: str = "", best=None,
              expected=None, final=None) -> Plan:
        p = self.problem
        final = final if final is not None else (taps[-1].predicted_pose if taps else p.start)
        plan = Plan(status, self.kind.value, p.start, p.goal, p.tolerance, tuple(taps), final,
                    p.tolerance.error(final, p.goal), expected, time.perf_counter() - t0, 0.0, message,
                    best_pose=best)
        return plan


class FeedbackPolicy(Planner):
    """A feedback law: :meth:`step` gives the next tap from any pose (None within tolerance)."""

    def __init__(self, problem: Problem, logger=None):
        super().__init__(problem, logger)
        rays = getattr(self.options, "rays", 41)
        inset = getattr(self.options, "inset", 0.05)
        self.model = TapModel.for_problem(self.problem, rays, inset)
        self.rho = self.problem.slider.rho
        self.size = self.problem.slider.body.footprint.size

    @abstractmethod
    def step(self, pose, index: int = 0) -> PlannedTap | None:
        """The next tap from the object at ``pose`` (3,), or None if it is within the tolerance.

        ``index`` numbers the tap in a rollout (and stamps what is logged).

        Raises
        ------
        InfeasibleError
            If the policy finds no tap that makes progress (the message says why).
        """

    def done(self, pose) -> bool:
        return self.problem.tolerance.holds(pose, self.problem.goal)

    def plane(self, pose) -> Plane:
        """The configuration plane at ``pose``: its x axis towards the goal."""
        return Plane.towards(pose, self.problem.goal, self.size)

    # ------------------------------------------------------------------ rollout
    def plan(self) -> Plan:
        p = self.problem
        t0 = time.perf_counter()
        pose = p.start
        taps: list[PlannedTap] = []
        try:
            self.check_bounds()
            for k in range(p.max_taps):
                deadline.check(f"the {self.kind.value} planner")  # once a tap: a step on cached tables may run no slide
                tap = self.step(pose, k)
                if tap is None:
                    break
                taps.append(tap)
                self.record.tap(tap)
                pose = tap.predicted_pose
            if not self.done(pose):
                e = p.tolerance.error(pose, p.goal)
                raise InfeasibleError(f"{p.max_taps} tap(s) (max_taps) do not reach the tolerance: the "
                                      f"{self.kind.value} plan ends {e.position * 1e3:.3g} mm and "
                                      f"{math.degrees(e.heading):.3g} deg from the goal")
        except InfeasibleError as err:
            plan = self._plan(PlanStatus.INFEASIBLE, taps, t0, str(err), self.best_pose(taps), self._expected(taps))
            self.record.summary(plan)
            return plan
        except SolveError as err:  # a numerical solve inside a step (an inverse) did not converge
            plan = self._plan(PlanStatus.SOLVE_FAILED, taps, t0, f"tap {len(taps)}: {err}", None,
                              self._expected(taps))
            self.record.summary(plan)
            return plan
        return self._plan(PlanStatus.UNVERIFIED, taps, t0, "", None, self._expected(taps))

    @staticmethod
    def _expected(taps) -> int:
        return taps[0].expected_taps if taps and taps[0].expected_taps is not None else len(taps)

    # ------------------------------------------------------------------ bounds and best poses
    def check_bounds(self) -> None:
        """InfeasibleError if no planner could reach the goal in ``max_taps`` taps (axisymmetric
        objects: see the module docstring)."""
        p = self.problem
        if not self.model.axisymmetric:
            return
        b = self.bounds(p.start)
        d, alpha, longest, k, need = b.distance, b.rotation, b.longest, b.half_width, b.taps
        speed = p.device.speed_max
        if need > p.max_taps:
            raise InfeasibleError(
                f"the goal is {d * 1e3:.4g} mm and {math.degrees(abs(alpha)):.4g} deg away, but one tap moves the "
                f"object at most {longest * 1e3:.4g} mm (striker speed at most {speed:g} m/s) and turns it at most "
                f"{math.degrees(k * longest):.4g} deg ({math.degrees(k) / 1e3:.4g} deg/mm): at least {need} taps, "
                f"max_taps is {p.max_taps}")
        if p.max_taps == 1 and not self.done(p.start) and not b.in_cone:
            raise InfeasibleError(
                f"one tap turns the object at most {math.degrees(k) / 1e3:.4g} deg per mm, and the goal needs "
                f"{math.degrees(abs(alpha)) / max(d * 1e3, 1e-12):.4g} deg per mm ({math.degrees(abs(alpha)):.4g} deg "
                f"in {d * 1e3:.4g} mm): outside the reachable cone, so at least two taps; max_taps is 1")

    def minimum_taps(self, pose) -> int:
        """A lower bound on the taps any planner needs from ``pose`` to the goal: 0 within the
        tolerance; for axisymmetric objects the bounds of the module docstring, with the
        tolerance's slack also on the cone test; for others 2 if the goal lies outside the
        (approximate, forward-slide) cone at the pose by more than a quarter of its width, else 1."""
        if self.done(pose):
            return 0
        b = self.bounds(pose)
        tol = self.problem.tolerance
        slack = 1.0 if self.model.axisymmetric else 1.25
        one = abs(b.rotation) - tol.heading <= slack * b.half_width * (b.distance + tol.position)  # the cone, with slack
        return max(b.taps if self.model.axisymmetric else 1, 1 if one else 2)

    def bounds(self, pose) -> ReachBounds:
        """The goal seen from ``pose`` against one tap's reach (:class:`ReachBounds`)."""
        p = self.problem
        plane = self.plane(pose)
        fan, cone = self.model.fan(pose, plane.direction)
        d, alpha = plane.point(p.goal)
        longest, k = fan.longest, cone.half_width
        # tolerance slack: the goal only has to be reached to within it
        d_need = max(d - p.tolerance.position, 0.0)
        a_need = max(abs(alpha) - p.tolerance.heading, 0.0)
        need = max(math.ceil(d_need / longest - 1e-12) if longest > 0 else math.inf,
                   math.ceil(a_need / (k * longest) - 1e-12) if k * longest > 0 else math.inf)
        return ReachBounds(float(d), float(alpha), float(longest), float(k), need,
                           bool(cone.contains([d, plane.heading + alpha])))

    def best_pose(self, taps) -> np.ndarray:
        """The pose nearest the goal (in (x, y, rho theta)) among the start, the taps' predicted
        poses and what one more tap from the last of them can reach."""
        p = self.problem
        cands = [p.start] + [t.predicted_pose for t in taps]
        try:
            cands.append(self.nearest_reachable(cands[-1]))
        except TaptrajError:  # no tap from there either: the poses reached are all there is
            pass
        return min(cands, key=lambda q: self._distance(q, p.goal))

    def _distance(self, a, b) -> float:
        e = self.problem.tolerance.error(a, b)
        return math.hypot(e.position, self.rho * e.heading)

    def nearest_reachable(self, pose) -> np.ndarray:
        """The predicted rest pose of the tap from ``pose`` that lands nearest the goal."""
        plane = self.plane(pose)
        fan, _ = self.model.fan(pose, plane.direction)
        goal = plane.point(self.problem.goal)
        dirs = fan.directions
        if not len(dirs):
            raise InfeasibleError("no tap the device can fire moves the object from this pose towards the goal")
        w = np.array([1.0, self.rho**2])
        lam = np.clip((dirs @ (w * goal)) / ((dirs**2) @ w), fan.length_min, fan.length_max)
        miss = lam[:, None] * dirs - goal
        i = int(np.argmin((miss**2) @ w))
        return self.fire(pose, plane, lam[i] * dirs[i]).final_pose

    # ------------------------------------------------------------------ making a tap
    def fire(self, pose, plane: Plane, aim) -> TapOutcome:
        """The command aiming at plane point ``aim`` (the current state is (0, 0)) and its
        predicted outcome; rounded to the device's resolution when the problem asks (§3.4). A
        polygon's nearly flush tap is refused (InfeasibleError; :meth:`TapModel.command`)."""
        command, _ = self.model.command(plane.move(aim), pose, clear_of_flush=True)
        if self.problem.device.round_to_resolution:
            return self.model.rounded(command, pose, plane.pose(aim))
        return self.model.predict(command, pose)

    def tap_to(self, index: int, pose, target, expected: int, margin: float | None = None, **extras) -> PlannedTap:
        """The :class:`PlannedTap` aiming at footprint pose ``target`` (3,) (its plane: x along the
        footprint centre's move)."""
        pose = np.asarray(pose, float)
        move = np.asarray(target, float) - pose
        plane = Plane(pose[:2].copy(), math.atan2(move[1], move[0]), float(pose[2]))
        return self.make_tap(index, pose, plane, (math.hypot(move[0], move[1]), float(move[2])), expected, margin,
                             **extras)

    def make_tap(self, index: int, pose, plane: Plane, aim, expected: int, margin: float | None = None,
                 **extras) -> PlannedTap:
        """The :class:`PlannedTap` aiming at plane point ``aim``."""
        pred = self.fire(pose, plane, aim)
        if self.problem.device.round_to_resolution:
            extras["rounded"] = True
        return PlannedTap(index, np.asarray(pose, float).copy(), pred.command, pred.twist, pred.contact_point,
                          pred.impulse, pred.final_pose, plane.pose(aim), margin, expected, pred.stop_time,
                          extras=TapExtras(**extras))
