"""The NLP as a planner: fewest taps by N = 1, 2, ..., and closed-loop re-planning.

:class:`NlpPlanner` keeps one :class:`~taptraj.nlp.transcription.TapSequenceNLP` per tap count
(and, for polygons, per sequence of struck edges), built on first use and re-solved with new
parameter values afterwards. ``plan()`` tries N = 1, 2, ... up to the problem's ``max_taps``
(from ``first`` on), each warm-started from the caller's guess for that N or
:func:`~taptraj.nlp.warmstart.split_guess`, and returns the first solved N (every objective is
minimised among the plans with the fewest feasible taps); ``n_taps`` fixes N instead. A solve
that stops at IPOPT's cap (iterations or CPU time) is not a proof that N taps are infeasible,
and its status and message (naming ``max_iter``) say so. A capped
solve first gets a feasibility phase (the constraints alone: locally infeasible, N is refuted;
a feasible point, N is solved again from it); still capped, the search goes on to N + 1 but the
plan it finds lists N in ``unproven`` and says so (and with no plan, the answer is the cap).
``resume(values, previous, k)`` is the closed-loop step: after the first ``k`` taps of
``previous`` were executed and the object was measured (``values.start``), the remaining taps
are re-solved warm-started from ``previous`` shifted by k taps, multipliers included
(:meth:`~taptraj.nlp.transcription.TapSequenceNLP.shifted`); ``replan(pose, previous)`` does
that for k = 1 and makes a fresh fewest-taps plan when it fails.
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from dataclasses import replace

import numpy as np

from taptraj.nlp.bounds import robust_taps_possible

from taptraj.nlp.mesh import LogSpeedMesh
from taptraj.nlp.problem import ParameterValues, TapSequenceProblem, move_of, numeric_models
from taptraj.nlp.result import NlpSolution, NlpStatus
from taptraj.nlp.transcription import TapSequenceNLP, WarmStart, cone_half_width
from taptraj.nlp.warmstart import split_guess


#: a robust resume's first try (the adaptive barrier from the moved plan) stops here and the second
#: (the shifted plan, :func:`~taptraj.nlp.ipopt.shifted_ipopt_options`) takes over: on the paper
#: task's closed loop the first try solved in a median 28 iterations, and the tries that failed ran
#: to the cap without converging
RESUME_ITERATIONS = 100
#: transcriptions one planner keeps (a closed loop on an N-tap plan uses N of them, N, N - 1, ..., 1)
KEPT_NLPS = 8


class NlpPlanner:
    """Plans a :class:`TapSequenceProblem` with the NLP.

    Parameters
    ----------
    problem : TapSequenceProblem
    mesh : LogSpeedMesh, optional
    robust : bool
        Margins as constraints.
    hessian : str
        ``exact`` or ``limited-memory``.
    max_iter : int
        IPOPT's iteration cap per solve.
    newton : bool, optional
        Warm re-solves by Newton's method on the KKT system first (:mod:`taptraj.nlp.newton`;
        default: plain NLPs only, see :class:`~taptraj.nlp.transcription.TapSequenceNLP`).

    Examples
    --------
    >>> from taptraj.config import load_tap_problem
    >>> slider, device = load_tap_problem("problems/disk_tap.yaml")
    >>> problem = TapSequenceProblem.of(slider, device, [0, 0, 0], [0.01, 0.0, 0.04], (1e-3, 0.01))
    >>> plan = NlpPlanner(problem).plan()
    >>> plan.status.value, plan.n_taps
    ('solved', 1)
    """

    def __init__(self, problem: TapSequenceProblem, mesh: LogSpeedMesh | None = None, robust: bool = False,
                 hessian: str = "exact", max_iter: int = 200, newton: bool | None = None):
        self.problem = problem
        self.mesh = mesh or LogSpeedMesh()
        self.robust = robust
        self.hessian = getattr(hessian, "value", hessian)
        self.max_iter = max_iter
        self.newton = newton
        self._nlps: OrderedDict[tuple, TapSequenceNLP] = OrderedDict()

    def nlp(self, n_taps: int, edges: tuple[int, ...] | None = None) -> TapSequenceNLP:
        """The transcription for ``n_taps`` taps (and polygon ``edges``), kept for re-solves: the
        :data:`KEPT_NLPS` used last (each holds IPOPT's solvers and its derivatives: tens of MB)."""
        key = (n_taps, edges)
        if key in self._nlps:
            self._nlps.move_to_end(key)
        else:
            while len(self._nlps) >= KEPT_NLPS:
                self._nlps.popitem(last=False)
            self._nlps[key] = TapSequenceNLP(self.problem.slider, self.problem.device, n_taps, self.mesh, edges,
                                             self.problem.objective, self.robust, self.hessian, max_iter=self.max_iter,
                                             newton=self.newton)
        return self._nlps[key]

    def prepare(self, solution: NlpSolution) -> None:
        """Build ahead what re-solving the rest of ``solution`` in closed loop needs (after 1, 2,
        ... of its taps: :meth:`resume`): the transcriptions with fewer taps, on its edges, and each
        one's solver for shifted starts (:meth:`TapSequenceNLP.prepare_shifted`). A policy does this
        after a fresh solve, so that the closed loop's steps do not build (a robust three-tap NLP and
        its solver: about 0.5 s)."""
        n = solution.n_taps if solution.solved else 0
        edges = solution.warm.edges if n and solution.warm is not None else None
        for m in range(min(n - 1, KEPT_NLPS - 1), 0, -1):
            self.nlp(m, None if edges is None else tuple(edges[n - m:])).prepare_shifted()

    def solve(self, n_taps: int, values: ParameterValues | None = None, warm: WarmStart | None = None,
              probe: int | None = None) -> NlpSolution:
        """One solve with ``n_taps`` taps (own initialiser unless ``warm`` is given). A robust
        planner first checks the necessary conditions of :mod:`taptraj.nlp.bounds`: when they
        fail, the answer is INFEASIBLE without running IPOPT (``solver`` ``bound``). ``probe``: at
        most this many IPOPT iterations and no feasibility phase (stopped there, the tap count is
        not proven infeasible and the solution says so)."""
        values = values or self.problem.values()
        refuted = self.refuted(n_taps, values)
        if refuted is not None:
            return refuted
        if warm is None:
            warm = split_guess(replace(self.problem, start=values.start, goal=values.goal), n_taps, self.mesh)
        nlp = self.nlp(n_taps, warm.edges[:n_taps] if warm.edges else None)
        if probe is not None:
            return nlp.solve(values, warm, max_iter=probe)
        return self.feasibility_phase(nlp, values, warm, nlp.solve(values, warm))

    def feasibility_phase(self, nlp: TapSequenceNLP, values: ParameterValues, warm: WarmStart,
                          sol: NlpSolution) -> NlpSolution:
        """``sol`` unless IPOPT stopped it at its cap; then the constraints alone are solved from
        ``warm`` (:meth:`~taptraj.nlp.transcription.TapSequenceNLP.feasibility`): locally
        infeasible, the answer is INFEASIBLE (``solver`` ``feasibility``: the next tap count may
        be tried); a feasible point, the NLP is solved again from it; stopped again, ``sol``
        stays ITERATION_LIMIT and says so."""
        if sol.status is not NlpStatus.ITERATION_LIMIT:
            return sol
        status, point, iters, cpu = nlp.feasibility(values, warm)
        total = dict(iterations=sol.iterations + iters, ipopt_cpu_time_s=sol.ipopt_cpu_time_s + cpu)
        if status is NlpStatus.INFEASIBLE:
            return replace(sol, status=NlpStatus.INFEASIBLE, solver="feasibility", message=(
                f"no {sol.n_taps}-tap plan: IPOPT stopped at its cap ({sol.ipopt_status}), then its feasibility "
                f"phase (the constraints alone) found them locally infeasible in {iters} iterations"), **total)
        if status is NlpStatus.SOLVED:
            again = nlp.solve(values, point)
            if again.status is not NlpStatus.ITERATION_LIMIT:
                return replace(again, iterations=again.iterations + total["iterations"],
                               ipopt_cpu_time_s=again.ipopt_cpu_time_s + total["ipopt_cpu_time_s"])
            return replace(again, message=f"{again.message} (restarted from a feasible point its feasibility phase "
                                          "found)", **{k: v + getattr(again, k) for k, v in total.items()})
        return replace(sol, message=f"{sol.message}; its feasibility phase stopped too ({iters} iterations)", **total)

    def refuted(self, n_taps: int, values: ParameterValues) -> NlpSolution | None:
        """For a robust planner, an INFEASIBLE solution (``solver`` ``bound``, IPOPT not run) when
        the necessary conditions of :mod:`taptraj.nlp.bounds` fail for ``n_taps``; else None."""
        if not self.robust:
            return None
        t0, c0 = time.perf_counter(), time.process_time()
        dist, _, rot = move_of(values.start, values.goal)
        slope = cone_half_width(*numeric_models(self.problem.slider, self.problem.device, values))
        if robust_taps_possible(n_taps, dist, rot, values.tolerance, values.errors, slope):
            return None
        dt = time.perf_counter() - t0
        return NlpSolution(NlpStatus.INFEASIBLE, "not_run", f"no robust {n_taps}-tap plan: its necessary "
                           "conditions (reachable cones, margins, the last ellipse in the tolerance) are "
                           "infeasible", n_taps, (), None, None, math.nan, 0, dt, dt, 0.0, True, values,
                           ipopt_cpu_time_s=time.process_time() - c0, solver="bound")

    def plan(self, values: ParameterValues | None = None, n_taps: int | None = None,
             guesses: dict[int, WarmStart] | None = None, first: int = 1, last: int | None = None,
             probe: int | None = None) -> NlpSolution:
        """The fewest feasible taps, N = ``first`` .. ``last`` (default ``max_taps``), unless
        ``n_taps`` fixes N; ``guesses`` maps N to a warm start (else :func:`split_guess`).

        Returns the solution; a failure (status not solved) says, in ``message``, up to which N
        it tried and what IPOPT returned for the last.
        """
        values = values or self.problem.values()
        guesses = guesses or {}
        if n_taps is not None:
            return self.solve(n_taps, values, guesses.get(n_taps), probe)
        last_n = self.problem.max_taps if last is None else min(last, self.problem.max_taps)
        if max(first, 1) > last_n:
            raise ValueError(f"no tap count to try: {first} to {last_n}")
        return fewest_taps(lambda n: self.solve(n, values, guesses.get(n)), max(first, 1), last_n, self.max_iter)

    def resume(self, values: ParameterValues, previous: NlpSolution, k: int = 1) -> NlpSolution:
        """The taps of ``previous`` after its first ``k``, re-solved for ``values`` (the measured
        start), warm from ``previous`` shifted by k taps with its multipliers. A robust planner
        first checks the bound, as :meth:`solve` does; then IPOPT starts from the shifted plan
        moved rigidly onto the measured start (:meth:`~taptraj.nlp.transcription.TapSequenceNLP.moved`:
        every constraint but the goal holds there) with the adaptive barrier, at most
        :data:`RESUME_ITERATIONS`; if that does not solve, once more from the shifted plan as it
        is with a shifted start's barrier (:func:`~taptraj.nlp.ipopt.shifted_ipopt_options`;
        a last tap: from the single tap re-aimed at the goal,
        :func:`~taptraj.nlp.warmstart.split_guess`); the answer's iterations and times are both
        tries'."""
        if not previous.solved or previous.n_taps <= k:
            raise ValueError(f"cannot resume a {previous.n_taps}-tap {previous.status.value} solution after {k} tap(s)")
        refuted = self.refuted(previous.n_taps - k, values)
        if refuted is not None:
            return refuted
        edges = None if previous.warm.edges is None else tuple(previous.warm.edges[k:])
        nlp = self.nlp(previous.n_taps - k, edges)
        warm = nlp.shifted(previous.warm, k)
        if not self.robust:
            return nlp.solve(values, warm)
        # the rest of the plan moved rigidly onto the measured start (only the goal is off), IPOPT's
        # adaptive barrier from it; stopped or refuted there, the plan as it was (its first slide
        # off the measured start) with a shifted start's barrier, or a last tap re-aimed at the goal
        moved = nlp.moved(warm, previous.taps[k].pose0, values.start)
        first = nlp.solve(values, replace(moved, shifted=False), max_iter=min(RESUME_ITERATIONS, self.max_iter))
        if first.solved or first.solver != "ipopt":
            return first
        if nlp.n_taps == 1:
            warm = split_guess(replace(self.problem, start=values.start, goal=values.goal), 1, self.mesh)
        again = nlp.solve(values, warm)
        spent = dict(iterations=first.iterations + again.iterations,
                     ipopt_cpu_time_s=first.ipopt_cpu_time_s + again.ipopt_cpu_time_s,
                     solve_time_s=first.solve_time_s + again.solve_time_s)
        return replace(again, message=f"{again.message} (after the adaptive barrier's {first.ipopt_status} in "
                                      f"{first.iterations} iterations)", **spent)

    def replan(self, pose, previous: NlpSolution, values: ParameterValues | None = None) -> NlpSolution:
        """Closed loop: the taps after ``previous``'s first, re-solved from the measured ``pose``."""
        values = (values or previous.values).replace(start=np.asarray(pose, float))
        if previous.solved and previous.n_taps > 1:
            sol = self.resume(values, previous, 1)
            if sol.solved:
                return sol
        return self.plan(values)


def fewest_taps(solve, first: int, last: int, max_iter: int) -> NlpSolution:
    """The first of ``solve(n)``, n = ``first`` .. ``last``, that is solved. A tap count IPOPT
    stopped at its cap (after the feasibility phase) is not proven infeasible: the search goes on,
    and a plan found after it lists it in ``unproven`` and says so; if none is solved, the answer
    is the first capped solve (status ITERATION_LIMIT, naming ``max_iter``), else the last."""
    sol, first_capped, unproven = None, None, []
    for n in range(first, last + 1):
        sol = solve(n)
        if sol.solved:
            if not unproven:
                return sol
            counts = ", ".join(map(str, unproven))
            return replace(sol, unproven=tuple(unproven), message=f"{sol.message}; fewer taps ({counts}) are not "
                           f"proven infeasible: IPOPT stopped at its cap (raise max_iter, now {max_iter})")
        if sol.status is NlpStatus.ITERATION_LIMIT:
            unproven.append(n)
            first_capped = first_capped or sol
    if first_capped is not None:
        return capped(first_capped, max_iter)
    span = f"{first} to {last}" if first < last else f"{last}"
    return replace(sol, message=f"no plan of {span} taps reaches the goal (last try, {sol.message})")


def capped(sol: NlpSolution, max_iter: int) -> NlpSolution:
    """``sol``, its message saying how to go on if IPOPT stopped at its cap (else unchanged)."""
    if sol.status is not NlpStatus.ITERATION_LIMIT:
        return sol
    return replace(sol, message=f"{sol.message}: {sol.n_taps} taps are not proven infeasible; raise the planner's "
                                f"max_iter (now {max_iter}) to let IPOPT go on")
