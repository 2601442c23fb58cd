"""The NLP (:mod:`taptraj.nlp`) as a planner of ``taptraj solve`` and as a feedback policy.

Two kinds, so that tables and experiments can name both: ``nlp`` (:class:`NlpPolicy`: the
margins of every tap are computed and reported, not constrained) and ``robust_nlp``
(:class:`RobustNlpPolicy`: the margins are constraints, so every tap's error ellipse leaves the
next tap commandable and the last one's fits the tolerance; axisymmetric objects). Both take the
options of :class:`taptraj.problem.NlpSpec` (objective, mesh, IPOPT's iteration cap and Hessian,
the warm start), and the problem's ``tolerance``, ``error_model`` and ``max_taps``.

Receding horizon. :meth:`NlpPolicy.step` answers "which tap now?" from any pose:

1. within the tolerance, None;
2. if the pose is where the solution in effect predicted its next tap to start (to 1e-9 m and
   rad), that tap: the rest of a plan is a plan from there, nothing is re-solved; with no
   solution in effect (after the goal was reached), a pose at the start of the policy's first
   solution takes that solution's first tap (as after :meth:`reset`: the same problem);
3. otherwise, if the solution in effect has taps left, they are re-solved from the pose,
   warm-started from it shifted by the taps taken, multipliers included (robust: moved onto
   the pose first, then the tries of :meth:`~taptraj.nlp.planner.NlpPlanner.resume`);
4. otherwise, or if that fails, a fresh solve: N from a lower bound (the taps the distance and
   the rotation need, :meth:`~taptraj.planners.base.FeedbackPolicy.minimum_taps`, and no fewer
   than the failed re-solve had) up to ``max_taps`` (after a failed re-solve, at most two more
   than it had), each N warm-started from the geometric planner's plan from the same pose when
   that plan has N taps (``warm_start: exact`` or ``multitap``), else from the NLP's own split of
   the move; on a polygon the search starts at 2 where the outer one-tap test excludes one tap
   (:meth:`fewest_possible`), and tap counts below the geometric plan's are only probed
   (:data:`PROBE_ITERATIONS`, no feasibility phase); a solve stopped at IPOPT's cap (iterations or CPU time), after its feasibility
   phase (:meth:`~taptraj.nlp.planner.NlpPlanner.feasibility_phase`), is not proven
   infeasible: the search goes on, and the taps of the plan it finds say so
   (``extras: unproven_taps``, the capped counts); with no plan the error names ``max_iter``;
5. a robust policy with no robust plan takes the plain NLP's tap (``extras: fallback: nlp``; its
   negative margin says the ellipse does not fit), as the paper's conservative planners fall back
   to the exact tap.

In closed loop (steps called from outside :meth:`NlpPolicy.plan`), a step that takes the first
tap of a solution (a fresh one, or the first one again) also builds what re-solving the rest of
it needs, the NLPs with fewer taps and their solvers for shifted starts
(:meth:`~taptraj.nlp.planner.NlpPlanner.prepare`): that step costs more, the loop's later steps
build nothing.

A plan (:meth:`NlpPolicy.plan`) is this policy rolled out in its nominal model, so it is one
solve of the fewest taps followed by the on-plan steps of 2: each tap's ``predicted_pose`` is the
NLP's collocated rest pose (on a polygon checked against the forward model's slide, and made
again on a finer mesh where it misses by more than :data:`COLLOCATION_BOUND`). With ``striker.round_to_resolution`` (§3.4) each command is rounded to
the device's grid and the next tap is planned from where the rounded command really leaves the
object (the planners' nominal model, :meth:`~taptraj.planners.tapmodel.TapModel.rounded`): the
plan is then a sequence of re-solves (step 3), as the paper's exact planner was run.

Each tap's ``margin`` is the NLP's clearance (m, in the configuration plane's metric (x, rho
theta); :class:`~taptraj.nlp.result.TapMargin`), its ``extras`` hold the margin's entries
(``nlp_margin``), the collocated rest pose, IPOPT's status and iterations of the solve it came
from, and ``fallback`` / ``rounded`` where they apply. The plan's ``solver_info`` lists every
solve (tap count, IPOPT's return status, iterations, time, how it was started).

A solve that fails is never a tap: when no N works the policy raises
:class:`~taptraj.errors.InfeasibleError` (IPOPT found the last N infeasible) or
:class:`~taptraj.errors.SolveError` (it stopped at its cap or failed), with IPOPT's status in the
message, and the plan is ``infeasible`` or ``solve_failed``.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import ClassVar

import numpy as np

from taptraj.errors import InfeasibleError, SolveError, TaptrajError
from taptraj.model.slider import ValueCache
from taptraj.plan import Plan, PlannedTap, SolveRecord, TapExtras
from taptraj.planners.base import FeedbackPolicy
from taptraj.problem import PlannerKind, Problem, WarmStartSource

#: a pose within this of where the solution in effect predicted (m and rad) is on the plan
ON_PLAN = 1e-9
#: after a failed re-solve, a fresh search tries at most this many taps more than it had
MORE_TAPS = 2
#: a polygon's tap counts below the geometric planner's plan are probed with at most this many
#: IPOPT iterations (no feasibility phase): a one-tap NLP the outer test does not exclude took 400
#: iterations (16 s of CPU) on the pentagon task to stop unproven; solved counts took 13 to 22
PROBE_ITERATIONS = 60
#: a collocated tap may differ from the forward model's slide of its command by this much (m, rad;
#: issue 18's bound) before :meth:`NlpPolicy.plan` refines the mesh
COLLOCATION_BOUND = (1e-6, 1e-5)
#: the most intervals per slide the refinement goes to (16: a hexagon with an offset centre of
#: mass, whose weighted support points put kinks in the rates, within 6.6e-6 rad; 8: 1.7e-5)
MAX_INTERVALS = 16
#: the NLPs built so far, by the value of their models and options (building one takes about a second)
_PLANNERS = ValueCache(8)


class NlpPolicy(FeedbackPolicy):
    """The NLP, re-solved after every observation (see the module docstring).

    Examples
    --------
    >>> from taptraj.problem import load_problem
    >>> policy = NlpPolicy(load_problem("problems/paper_positioning.yaml"))
    >>> tap = policy.step(policy.problem.start)
    >>> tap.expected_taps, policy.solves[-1].ipopt_status
    (2, 'Solve_Succeeded')
    """

    kind = PlannerKind.NLP
    robust: ClassVar[bool] = False

    def __init__(self, problem: Problem, logger=None):
        super().__init__(problem, logger)
        from taptraj.nlp import LogSpeedMesh, TapSequenceProblem

        o = self.options
        p = self.problem
        self.task = TapSequenceProblem.from_problem(p, o.objective)
        m = o.mesh
        self.mesh = LogSpeedMesh(m.intervals, m.degree, m.horizon, m.grading)

        self.nlp = self._planner(self.robust)
        self.plain = self._planner(False) if self.robust else self.nlp
        #: every solve this policy made (:class:`~taptraj.plan.SolveRecord`)
        self.solves: list[SolveRecord] = []
        self._sol = None  # the solution in effect
        self._nominal = None  # (the first solution of the last plan(), whether it is a fallback)
        self._next = 0  # its next tap
        self._fallback = False  # the solution in effect is the plain NLP's (robust policy)
        self._planning = False  # (in plan(): a rollout on the nominal model re-solves nothing)

    def _planner(self, robust: bool):
        """The NLP planner on this policy's mesh (kept across policies by value)."""
        from taptraj.nlp import NlpPlanner

        o, p = self.options, self.problem
        key = (robust, self.mesh, o.hessian, o.max_iter, o.objective, p.slider.key, p.device)
        return _PLANNERS.get(key, lambda: NlpPlanner(self.task, self.mesh, robust, o.hessian.value, o.max_iter))

    # ------------------------------------------------------------------ the policy
    def step(self, pose, index: int = 0) -> PlannedTap | None:
        pose = np.asarray(pose, float)
        if self.done(pose):
            self._sol = None
            return None
        sol = self._sol
        if sol is None and self._nominal is not None and _close(pose, self._nominal[0].taps[0].pose0):
            self.reset()  # (back at the first solution's start: that solution, nothing re-solved)
            sol = self._sol
        if not (sol is not None and self._next < sol.n_taps
                and _close(pose, sol.taps[self._next].pose0)):
            self._sol, self._fallback = self._solve_from(pose, index)
            self._next = 0
            if self._nominal is None:
                self._nominal = (self._sol, self._fallback)
        k = self._next
        if k == 0 and not self._planning:  # (a closed loop: its shorter NLPs built now, not in its later steps)
            (self.plain if self._fallback else self.nlp).prepare(self._sol)
        self._next += 1
        return self._planned(index, pose, self._sol, k)

    def plan(self) -> Plan:
        """The policy rolled out (see the module docstring), with every solve in ``solver_info``.
        Afterwards :meth:`reset` acts on this plan again. On an object that is not axisymmetric
        each collocated tap is shot through the forward model from where it starts; if one differs
        by more than :data:`COLLOCATION_BOUND`, the mesh's intervals are doubled (up to
        :data:`MAX_INTERVALS`) and the plan made again (``solver_info``: ``mesh_intervals``)."""
        while True:
            self._sol, self._next, self.solves = None, 0, []
            self._nominal = None
            self._planning = True
            try:
                plan = super().plan()
            finally:
                self._planning = False
            if self.model.axisymmetric or self.mesh.intervals * 2 > MAX_INTERVALS or self._collocated_within(plan):
                break
            self._refine()
        return replace(plan, solver_info={**self.solver_info(), "mesh_intervals": self.mesh.intervals})

    def _collocated_within(self, plan: Plan) -> bool:
        """Whether every collocated tap of ``plan`` lands within :data:`COLLOCATION_BOUND` of
        where the forward model's slide of its command, from the same pose, comes to rest."""
        from taptraj.model.device import simulate_command

        for t in plan.taps:
            if t.extras.rounded or t.extras.collocated_pose is None:
                continue
            shot = simulate_command(self.problem.slider, self.problem.device, t.command, t.pose_before).final_pose
            d = shot - np.asarray(t.extras.collocated_pose, float)
            if math.hypot(d[0], d[1]) > COLLOCATION_BOUND[0] or abs(d[2]) > COLLOCATION_BOUND[1]:
                return False
        return True

    def _refine(self) -> None:
        """The mesh with twice the intervals, and the NLPs on it."""
        from taptraj.nlp import LogSpeedMesh

        m = self.mesh
        self.mesh = LogSpeedMesh(2 * m.intervals, m.degree, m.horizon, m.grading)
        self.nlp = self._planner(self.robust)
        self.plain = self._planner(False) if self.robust else self.nlp

    @property
    def solution(self):
        """The :class:`~taptraj.nlp.result.NlpSolution` in effect (None before the first step)."""
        return self._sol

    def reset(self) -> None:
        """A new trial from the start: act on the first solution of the last :meth:`plan` again
        (its first tap next, nothing re-solved), or, without one, forget the solution in effect."""
        self._sol, self._fallback = self._nominal if self._nominal is not None else (None, False)
        self._next = 0

    def solver_info(self) -> dict:
        """The solves so far: IPOPT's status of the last, the total iterations, and each solve."""
        return {"ipopt_status": self.solves[-1].ipopt_status if self.solves else None,
                "iterations": sum(s.iterations for s in self.solves), "robust": self.robust,
                "solves": [s.to_dict() for s in self.solves]}

    # ------------------------------------------------------------------ solving
    def values(self, pose):
        """The NLP's parameter values from ``pose``; the goal's heading unwrapped to the nearest
        turn (the NLP does not wrap headings)."""
        goal = self.problem.goal.copy()
        goal[2] = pose[2] + math.remainder(goal[2] - pose[2], 2 * math.pi)
        return self.task.values(start=pose, goal=goal)

    def _solve_from(self, pose, index: int):
        """The solution to act on from ``pose`` (steps 3-5 of the module docstring), and whether it
        is a fallback."""
        values = self.values(pose)
        prev, done = self._sol, self._next
        first = self.fewest_possible(pose)
        last = self.problem.max_taps
        if first > last:
            raise InfeasibleError(f"from here the goal needs at least {first} taps (distance and rotation per "
                                  f"tap), max_taps is {last}")
        if prev is not None and 0 < done < prev.n_taps:
            nlp = self.plain if self._fallback else self.nlp
            sol = self._record(index, nlp.resume(values, prev, done), "shifted")
            if sol.solved:
                return sol, self._fallback
            first, last = max(first, prev.n_taps - done), min(last, prev.n_taps - done + MORE_TAPS)
        guesses = self._guesses(pose, first, last)
        sol = self._search(index, self.nlp, values, guesses, first, last)
        if sol.solved:
            return sol, False
        if self.robust:  # no robust plan: the plain NLP's, flagged
            plain = self._search(index, self.plain, values, guesses, self.fewest_possible(pose),
                                 self.problem.max_taps)
            if plain.solved:
                return plain, True
        self._raise(sol)

    def fewest_possible(self, pose) -> int:
        """The tap count a fresh search starts from: :meth:`minimum_taps` (at least 1), and for a
        polygon at least 2 when the outer one-tap test excludes one tap
        (:func:`~taptraj.inverse.polygon_reach.one_tap_excluded`)."""
        first = max(self.minimum_taps(pose), 1)
        if first == 1 and not self.model.axisymmetric:
            from taptraj.inverse.polygon_reach import one_tap_excluded

            tol = self.problem.tolerance
            if one_tap_excluded(self.problem.slider, self.problem.device, pose, self.problem.goal,
                                (tol.position, tol.heading)):
                return 2
        return first

    def _search(self, index: int, planner, values, guesses, first: int, last: int):
        """Fewest taps from ``first`` to ``last`` (each solve recorded)."""
        from taptraj.nlp.planner import fewest_taps

        known = min(guesses, default=None) if not self.model.axisymmetric else None  # (a polygon's geometric count)

        def solve(n: int):
            probe = PROBE_ITERATIONS if known is not None and n < known else None
            start = "geometric" if n in guesses else ("probe" if probe else "split")
            return self._record(index, planner.plan(values, n_taps=n, guesses=guesses, probe=probe), start)

        return fewest_taps(solve, first, last, planner.max_iter)

    def _record(self, index: int, sol, start: str):
        """Keep a solve's summary and log its IPOPT progress."""
        self.solves.append(SolveRecord(index, sol.n_taps, sol.robust, start, sol.solver, sol.ipopt_status,
                                       sol.status.value, sol.iterations, sol.solve_time_s))
        self.record.ipopt(sol.progress)
        return sol

    def _raise(self, sol):
        from taptraj.nlp import NlpStatus

        kind = "robust NLP" if self.robust else "NLP"
        if sol.status is NlpStatus.INFEASIBLE:
            raise InfeasibleError(f"{kind}: {sol.message}")
        raise SolveError(f"{kind}: {sol.message}")

    def _guesses(self, pose, first: int, last: int) -> dict:
        """N -> warm start from the geometric planner's plan from ``pose`` (if it has N taps)."""
        source = self.options.warm_start
        if source is WarmStartSource.SPLIT:
            return {}
        from taptraj.nlp import from_guesses
        from taptraj.planners.registry import planner_class

        kind = PlannerKind(source.value)
        if planner_class(kind).applies(self.problem) is not None:
            kind = PlannerKind.EXACT
        try:
            plan = planner_class(kind)(replace(self.problem, start=np.asarray(pose, float).copy())).plan()
        except TaptrajError:
            return {}
        taps = plan.taps
        if not taps or not first <= len(taps) <= last:
            return {}
        try:
            warm = from_guesses(self.task.slider, self.mesh, pose, [t.twist for t in taps],
                                [t.pose_before for t in taps])
        except (TaptrajError, ValueError):
            return {}
        return {len(taps): warm}

    # ------------------------------------------------------------------ taps
    def _planned(self, index: int, pose, sol, k: int) -> PlannedTap:
        """Tap k of ``sol`` as the plan's tap ``index`` from ``pose`` (rounded when asked)."""
        t = sol.taps[k]
        rounded = bool(self.problem.device.round_to_resolution)
        extras = TapExtras(rounded=rounded, fallback="nlp" if self._fallback else None,
                           collocated_pose=tuple(float(q) for q in t.rest_pose), nlp_margin=t.margin.to_dict(),
                           ipopt_status=sol.ipopt_status, iterations=sol.iterations if k == 0 else 0,
                           # (fewer taps stopped at IPOPT's cap: not proven infeasible)
                           unproven_taps=tuple(sol.unproven) if sol.unproven else None)
        if rounded:
            pred = self.model.rounded(t.command, pose, t.rest_pose)
            out = PlannedTap(index, pose.copy(), pred.command, pred.twist, pred.contact_point, pred.impulse,
                             pred.final_pose, t.rest_pose.copy(), t.margin.clearance, sol.n_taps - k,
                             pred.stop_time, extras=extras)
        else:
            out = PlannedTap(index, pose.copy(), t.command, t.twist.copy(), t.contact.copy(), t.impulse.copy(),
                             t.rest_pose.copy(), t.rest_pose.copy(), t.margin.clearance, sol.n_taps - k, t.stop_time,
                             extras=extras)
        self.record.nlp_tap(index, t, self.problem.error_model, self.record.clock)
        return out


class RobustNlpPolicy(NlpPolicy):
    """The NLP with its margins as constraints (see the module docstring).

    Examples
    --------
    >>> from taptraj.problem import load_problem
    >>> policy = RobustNlpPolicy(load_problem("problems/paper_positioning.yaml"))
    >>> tap = policy.step(policy.problem.start)
    >>> tap.expected_taps, tap.margin >= -1e-9
    (4, True)
    """

    kind = PlannerKind.ROBUST_NLP
    robust = True

    axisymmetric_only = ("its margins use the reachable cone, the same at every state", "nlp")


def _close(a, b) -> bool:
    return bool(np.all(np.abs(np.asarray(a, float) - np.asarray(b, float)) <= ON_PLAN))
