"""The closed loop: plan a tap, execute it in the world, observe the pose, re-plan.

One **trial** (:func:`run_trial`): the object starts at the problem's start; the camera observes
it; while the observed pose is outside the tolerance and taps remain in the budget, the policy's
``step(observed_pose, k)`` gives the next tap (a :class:`~taptraj.plan.PlannedTap`, planned in
the planner's own nominal model from the *observed* pose), the plant fires its command at the
*true* pose (:class:`~taptraj.experiments.plant.Plant`), and the camera observes where the
object came to rest. The loop stops when the camera sees the object within the tolerance
(``reached``; in the experiments the tolerance less the camera's rounding,
:meth:`~taptraj.experiments.camera.Camera.reading_tolerance`, to which the policy also plans), the budget is spent (``budget``), the policy finds no tap (``infeasible``), a
numerical solve inside it fails (``solve_failed``) or the policy raises anything else
(``policy_error``: a planner's bug, e.g. a warm start it cannot build from some pose; the trial
is a failure with the exception in its message, and the run goes on). ``success`` is the truth: the *true* final
pose within the tolerance (the camera can be wrong; the paper judged by its camera, which the
report gives as ``observed success``).

Policies. Any object with ``step(pose, index) -> PlannedTap | None`` (every
:class:`~taptraj.planners.base.FeedbackPolicy`; the NLP as receding-horizon control). A policy
may keep state between the steps of a trial (an NLP warm-starts each solve from its previous
solution); if it has ``reset()``, the loop calls it before the trial's first step, so a trial
never depends on the trials that ran before it on the same worker (which keeps a run's numbers
independent of the worker count).

Solves. A policy that keeps a list ``solves`` of its numerical solves (the NLP: one
:class:`~taptraj.plan.SolveRecord` per solve) has the
solves of each step copied into that step's :class:`TrialTap` (``solves``; none for a step on
the plan in effect, which re-solves nothing), and a trial stopped by a failed step carries the
last failed solve's status (``solver_status``, IPOPT's return status, e.g.
``Maximum_Iterations_Exceeded``).

Random numbers: the loop uses one generator for the whole trial; the camera draws 3 and the plant
7 standard normals per observation and tap, so the k-th tap of every planner meets the same world.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from enum import Enum

import numpy as np

from taptraj.errors import InfeasibleError, SolveError
from taptraj.experiments.camera import Camera
from taptraj.experiments.plant import Execution, Plant
from taptraj.plan import PlannedTap, SolveRecord
from taptraj.problem import GoalError, Problem, Tolerance


class StopReason(str, Enum):
    """Why a trial stopped."""

    REACHED = "reached"  # the camera saw the object within the tolerance
    BUDGET = "budget"  # the tap budget was spent first
    INFEASIBLE = "infeasible"  # the policy found no tap from an observed pose
    SOLVE_FAILED = "solve_failed"  # a numerical solve inside the policy failed
    POLICY_ERROR = "policy_error"  # the policy raised an unexpected exception (a planner's bug)


def _lst(a) -> list[float] | None:
    return None if a is None else [float(q) for q in a]


@dataclass(frozen=True, eq=False)
class TrialTap:
    """One tap of a trial: what the planner saw and chose, and what the world did.

    ``observed_pose`` (3,) the pose the policy was given; ``true_pose`` (3,) where the object
    really rested; ``planned`` the policy's tap (its ``predicted_pose`` is the planner's
    expectation from the observed pose); ``execution`` the plant's outcome; ``plan_time_s`` the
    wall time of the policy's step (s); ``observed_after`` (3,) the camera's next observation.
    """

    index: int
    observed_pose: np.ndarray
    true_pose: np.ndarray
    planned: PlannedTap
    execution: Execution
    plan_time_s: float
    observed_after: np.ndarray
    solves: tuple[SolveRecord, ...] = ()

    @property
    def solve_time_s(self) -> float:
        """Wall time of this step's numerical solves (s; 0 without any)."""
        return float(sum(s.time_s for s in self.solves))

    def to_dict(self) -> dict:
        return {"index": self.index, "observed_pose": _lst(self.observed_pose), "true_pose": _lst(self.true_pose),
                "planned": self.planned.to_dict(), "execution": self.execution.to_dict(),
                "plan_time_s": self.plan_time_s, "observed_after": _lst(self.observed_after),
                "solves": [s.to_dict() for s in self.solves]}


@dataclass(frozen=True, eq=False)
class Trial:
    """One closed-loop trial.

    ``label`` names the planner variant; ``index`` the trial number (its random stream);
    ``stop`` why it stopped; ``success`` whether the true final pose is within the tolerance;
    ``observed_success`` whether the camera said so; ``final_pose`` and ``final_observed`` (3,);
    ``error`` the true final pose's :class:`~taptraj.problem.GoalError`; ``expected_taps`` what
    the policy's first step expected (None if it made no tap); ``message`` the reason of a stop
    other than ``reached``; ``solver_status`` the status of the last solve of a step that failed
    (IPOPT's, for the NLP; None otherwise).
    """

    label: str
    index: int
    stop: StopReason
    success: bool
    observed_success: bool
    start: np.ndarray
    goal: np.ndarray
    taps: tuple[TrialTap, ...]
    final_pose: np.ndarray
    final_observed: np.ndarray
    error: GoalError
    expected_taps: int | None = None
    message: str = ""
    solver_status: str | None = None

    @property
    def n_taps(self) -> int:
        return len(self.taps)

    @property
    def plan_time_s(self) -> float:
        """Total wall time of the policy's steps (s)."""
        return float(sum(t.plan_time_s for t in self.taps))

    def to_dict(self) -> dict:
        return {"label": self.label, "index": self.index, "stop": self.stop.value, "success": self.success,
                "observed_success": self.observed_success, "taps": len(self.taps),
                "expected_taps": self.expected_taps, "start": _lst(self.start), "goal": _lst(self.goal),
                "final_pose": _lst(self.final_pose), "final_observed": _lst(self.final_observed),
                "error": self.error.to_dict(), "plan_time_s": self.plan_time_s, "message": self.message,
                "solver_status": self.solver_status,
                "tap_records": [t.to_dict() for t in self.taps]}


def run_trial(problem: Problem, policy, plant: Plant, camera: Camera, rng: np.random.Generator,
              budget: int, label: str = "", index: int = 0, stop_tolerance: Tolerance | None = None) -> Trial:
    """Run one closed-loop trial (see the module docstring).

    Parameters
    ----------
    problem : Problem
        Start, goal and tolerance (the policy holds its own copy of the problem).
    policy
        ``step(pose, index) -> PlannedTap | None``; ``reset()`` if it keeps state.
    plant : Plant
        The world.
    camera : Camera
    rng : numpy.random.Generator
        The trial's only source of randomness.
    budget : int
        At most this many taps.
    label : str
        Names the planner variant in the result.
    index : int
        The trial's number.
    stop_tolerance : Tolerance, optional
        The loop stops when the camera sees the object within this (default: the problem's
        tolerance; the experiments' runner passes :meth:`Camera.reading_tolerance`, and the
        policy plans to it). ``success`` is always judged by the problem's tolerance.

    Returns
    -------
    Trial

    Examples
    --------
    >>> import numpy as np, taptraj
    >>> from taptraj.experiments.camera import CameraSpec
    >>> from taptraj.experiments.plant import PlantSpec
    >>> p = taptraj.load_problem("problems/paper_positioning.yaml")
    >>> t = run_trial(p, taptraj.policy(p, "exact"), Plant(p.slider, p.device, PlantSpec.ideal()),
    ...               Camera(CameraSpec.perfect()), np.random.default_rng(0), budget=8)
    >>> t.stop.value, t.success, t.n_taps  # no noise: exactly the plan (2 taps)
    ('reached', True, 2)
    """
    if budget < 1:
        raise ValueError(f"budget must be >= 1 (got {budget})")
    if hasattr(policy, "reset"):
        policy.reset()
    tol, goal = problem.tolerance, problem.goal
    stop_tol = stop_tolerance or tol
    pose = np.asarray(problem.start, float).copy()
    observed = camera.observe(pose, rng)
    taps: list[TrialTap] = []
    stop, message, expected, status = StopReason.BUDGET, "", None, None
    log = getattr(policy, "solves", None)
    for k in range(budget):
        if stop_tol.holds(observed, goal):
            stop = StopReason.REACHED
            break
        seen = len(log) if isinstance(log, list) else 0
        t0 = time.perf_counter()
        try:
            tap = policy.step(observed, k)
        except (InfeasibleError, SolveError) as e:
            failed = StopReason.INFEASIBLE if isinstance(e, InfeasibleError) else StopReason.SOLVE_FAILED
            stop, message = failed, f"tap {k}: {e}"
            if isinstance(log, list) and len(log) > seen:
                status = log[-1].ipopt_status
            break
        except Exception as e:  # noqa: BLE001 - a planner's bug ends this trial, not the run
            stop, message = StopReason.POLICY_ERROR, f"tap {k}: {type(e).__name__}: {e}"
            break
        dt = time.perf_counter() - t0
        solves = tuple(log[seen:]) if isinstance(log, list) else ()
        if tap is None:  # the policy says the pose is within the tolerance
            stop = StopReason.REACHED
            break
        if expected is None:
            expected = tap.expected_taps
        ex = plant.execute(tap.command, pose, rng)
        pose = ex.final_pose
        after = camera.observe(pose, rng)
        taps.append(TrialTap(k, observed, ex.pose0, tap, ex, dt, after, solves))
        observed = after
    else:
        if stop_tol.holds(observed, goal):
            stop = StopReason.REACHED
    if stop is StopReason.BUDGET:
        e = tol.error(observed, goal)
        message = (f"the budget of {budget} taps ran out {e.position * 1e3:.3g} mm and "
                   f"{math.degrees(e.heading):.3g} deg from the goal (observed)")
    return Trial(label, index, stop, tol.holds(pose, goal), stop is StopReason.REACHED,
                 np.asarray(problem.start, float).copy(), np.asarray(goal, float).copy(), tuple(taps),
                 pose.copy(), observed.copy(), tol.error(pose, goal), expected, message, status)


def unplanned_trial(problem: Problem, label: str, index: int, message: str) -> Trial:
    """The trial of a policy that could not be set up for ``problem`` (stop ``infeasible``, no taps)."""
    start = np.asarray(problem.start, float).copy()
    return Trial(label, index, StopReason.INFEASIBLE, problem.tolerance.holds(start, problem.goal), False, start,
                 np.asarray(problem.goal, float).copy(), (), start.copy(), start.copy(),
                 problem.tolerance.error(start, problem.goal), None, message)
