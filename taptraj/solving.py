"""Solving a planning problem: plan with the chosen planner, then verify by shooting.

:func:`solve` is what ``taptraj solve`` runs and what :func:`taptraj.solve` exports; :func:`policy`
gives the feedback law itself (``step(pose) -> next tap or None``) for closed-loop use.
"""

from __future__ import annotations

import time
from dataclasses import replace

from taptraj import deadline
from taptraj.errors import InfeasibleError
from taptraj.plan import Plan, PlanStatus
from taptraj.planners.registry import make_planner
from taptraj.problem import PlannerKind, Problem
from taptraj.verify import verify


def policy(problem: Problem, kind: PlannerKind | str | None = None, logger=None):
    """The feedback policy of ``kind`` (default the problem's) for ``problem``.

    Examples
    --------
    >>> from taptraj.problem import load_problem
    >>> pol = policy(load_problem("problems/paper_positioning.yaml"), "exact")
    >>> pol.step(pol.problem.goal) is None  # at the goal: nothing to do
    True
    """
    planner = make_planner(problem, kind, logger)
    if not hasattr(planner, "step"):
        raise TypeError(f"planner {planner.kind.value!r} is not a feedback policy")
    return planner


def solve(problem: Problem, planner: PlannerKind | str | None = None, logger=None,
          time_limit: float | None = None) -> Plan:
    """Plan ``problem`` with ``planner`` (default its ``planner.kind``), then verify the plan.

    Parameters
    ----------
    problem : Problem
    planner : PlannerKind or str, optional
        The planner kind; the problem file's options apply if it names the same kind.
    logger : taptraj.viz.Logger, optional
        Receives the plan as it is built and the verified taps as they are re-simulated.
    time_limit : float, optional
        Wall-clock seconds for planning and verifying (``taptraj solve --time-limit``); past it a
        SolveError says so (default: no limit beyond the evaluation budgets, or the enclosing
        command's limit).

    Returns
    -------
    Plan
        ``status`` SOLVED only if the shooting verifier's final pose is within the tolerance;
        INFEASIBLE (with ``message`` and ``best_pose``) if the planner found no plan.

    Examples
    --------
    >>> from taptraj.problem import load_problem
    >>> plan = solve(load_problem("problems/paper_positioning.yaml"))
    >>> plan.status.value, len(plan.taps), plan.verified
    ('solved', 2, True)
    """
    with deadline.time_limit(time_limit):
        return _solve(problem, planner, logger)


def _solve(problem: Problem, planner, logger) -> Plan:
    t0 = time.perf_counter()
    try:
        nominal = make_planner(problem, planner, logger).plan()
    except InfeasibleError as e:  # a planner that cannot even be set up for this problem
        kind = problem.kind.value if planner is None else str(getattr(planner, "value", planner))
        return Plan(PlanStatus.INFEASIBLE, kind, problem.start, problem.goal, problem.tolerance,
                    final_pose=problem.start, goal_error=problem.tolerance.error(problem.start, problem.goal),
                    solve_time_s=time.perf_counter() - t0, message=str(e), best_pose=problem.start)
    nominal = replace(nominal, solve_time_s=time.perf_counter() - t0)
    if nominal.status is not PlanStatus.UNVERIFIED:
        return nominal
    return verify(problem, nominal, logger)
