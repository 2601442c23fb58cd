"""Typed results of the tap-sequence NLP: a status that says honestly what IPOPT did, and per tap
everything a plan needs (device command, twist, contact, impulse, collocated rest pose, margin).

Frames and units as everywhere in taptraj: world frame, SI (m, kg, s, rad, N s); poses are
footprint-centre poses ``(x, y, theta)``; a twist is ``(vx, vy, omega)`` of the centre of mass
just after the impact.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum
from functools import cached_property

import numpy as np

from taptraj.errors import InfeasibleError, SolveError
from taptraj.model.device import Command
from taptraj.problem import GoalError


class NlpStatus(str, Enum):
    """What the solve came to."""

    SOLVED = "solved"  # IPOPT converged (to its tolerance or its acceptable level)
    INFEASIBLE = "infeasible"  # IPOPT found the constraints locally infeasible
    ITERATION_LIMIT = "iteration-limit"  # stopped at the iteration or time cap
    FAILED = "failed"  # any other IPOPT failure, or the solution could not be commanded


#: IPOPT's return statuses and what they mean here
IPOPT_STATUS = {
    "Solve_Succeeded": NlpStatus.SOLVED,
    "Solved_To_Acceptable_Level": NlpStatus.SOLVED,
    "Infeasible_Problem_Detected": NlpStatus.INFEASIBLE,
    "Maximum_Iterations_Exceeded": NlpStatus.ITERATION_LIMIT,
    "Maximum_CpuTime_Exceeded": NlpStatus.ITERATION_LIMIT,
    "Maximum_WallTime_Exceeded": NlpStatus.ITERATION_LIMIT,
}


class NlpInfeasible(InfeasibleError):
    """The NLP found no feasible tap sequence; ``solution`` is the failed :class:`NlpSolution`."""

    def __init__(self, message: str, solution: "NlpSolution"):
        super().__init__(message)
        self.solution = solution


class NlpFailed(SolveError):
    """IPOPT failed or stopped at its cap; ``solution`` is the failed :class:`NlpSolution`."""

    def __init__(self, message: str, solution: "NlpSolution"):
        super().__init__(message)
        self.solution = solution


@dataclass(frozen=True)
class TapMargin:
    """Robustness margin of one tap (smooth worst cases over its error ellipse at ``confidence``).

    ``cone`` (rad): for a tap followed by another, the smaller worst-case slack of the next tap's
    reachable-cone constraint ``|dtheta| <= slope d`` over the ellipse (the paper's conservative
    plan, linearised); ``speed`` (dimensionless): the worst-case slack of the next tap's speed
    range, as a fraction of the range's ends; for the last tap, ``position`` (m) and ``heading``
    (rad): the tolerance left once the whole ellipse is placed about the final pose. Absent
    entries are None. ``value`` is the smallest entry, each in units of its own scale (cone:
    the next tap's slope times its length; position and heading: the tolerance); >= 0 means the
    ellipse fits. ``clearance`` (m) is the smallest entry as a length in the configuration
    plane's metric (x, rho theta), as the paper's planners report theirs: the cone slack's distance
    to the cone's edge ``rho cone / sqrt(1 + (rho S)^2)``, the speed slack times the next tap's
    length (a tap's length goes with its speed squared), the position entry, and rho times the
    heading entry. A margin is reported only for what was checked: for a tap followed by another
    on an object that is not axisymmetric (a polygon: its reachable cone depends on the pose and
    the struck edge, and no cone entry is computed), ``value`` and ``clearance`` are None and
    only the speed entry is kept.
    """

    value: float | None
    clearance: float | None = 0.0
    cone: float | None = None
    speed: float | None = None
    position: float | None = None
    heading: float | None = None

    def to_dict(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if v is not None}


@dataclass(frozen=True, eq=False)
class NlpTap:
    """One tap of a solved NLP.

    ``pose0`` (3,) the collocated pose before the tap; ``command`` the device command (pose,
    speed) recovered by the inverse impact (on first use: a closed loop fires only the next tap,
    so only its command is recovered; ``recover`` does it and raises
    :class:`~taptraj.errors.TaptrajError` if the twist cannot be commanded); ``twist`` (3,) the object's twist just after the
    impact; ``contact`` (2,) and ``normal`` (2,) the contact point and inward normal; ``impulse``
    (2,) on the object; ``edge`` the struck polygon edge (None for a disk); ``speed`` (m/s) the
    striker speed the NLP's impulse relation asked for (``command.speed`` is the inverse impact's,
    the one fired); ``rest_pose`` (3,) the collocated rest pose; ``margin`` its
    :class:`TapMargin`; ``path`` (m, 3) the collocated footprint poses: ``pose0``, every
    collocation node, the rest pose; ``stop_time`` (s) the slide's duration by quadrature of the
    collocated clock rate. World frame, SI.
    """

    pose0: np.ndarray
    recover: Callable[[], Command] = field(repr=False)
    twist: np.ndarray
    contact: np.ndarray
    normal: np.ndarray
    impulse: np.ndarray
    edge: int | None
    speed: float
    rest_pose: np.ndarray
    margin: TapMargin
    path: np.ndarray = field(default=None, repr=False)
    stop_time: float = float("nan")

    @cached_property
    def command(self) -> Command:
        """The device command (recovered on first use)."""
        return self.recover()

    def to_dict(self) -> dict:
        return {
            "command": self.command.to_dict(),
            "twist": {"v0": self.twist[:2].tolist(), "omega0": float(self.twist[2])},
            "contact": self.contact.tolist(),
            "normal": self.normal.tolist(),
            "impulse": self.impulse.tolist(),
            "edge": self.edge,
            "nlp_speed": self.speed,
            "pose0": self.pose0.tolist(),
            "predicted_pose": self.rest_pose.tolist(),
            "margin": self.margin.to_dict(),
        }


@dataclass(frozen=True, eq=False)
class NlpSolution:
    """The outcome of one NLP solve.

    ``status`` (:class:`NlpStatus`) and ``ipopt_status`` (IPOPT's own return status, verbatim;
    ``not_run`` when a warm re-solve was answered by Newton's method, :mod:`taptraj.nlp.newton`);
    ``solver`` which one answered (``ipopt`` or ``newton``);
    ``message`` one line for a user; ``taps`` (empty unless solved); ``final_pose`` (3,) the
    collocated final pose (solved) and ``goal_error`` its miss (position m, heading rad);
    ``objective`` the objective's value; ``iterations`` (IPOPT's, or Newton's steps); ``solve_time_s`` (s, the whole call:
    parameters, IPOPT, the commands' inverse impacts); ``ipopt_time_s`` (s, IPOPT or Newton alone; ``ipopt_cpu_time_s`` its CPU time);
    ``build_time_s`` (s, building the transcription and the IPOPT solver this solve first needed, 0 when reused); ``n_taps``; ``robust``
    whether margins were constraints; ``values`` the
    :class:`~taptraj.nlp.problem.ParameterValues` solved for; ``progress`` IPOPT's record per
    iteration, ``(objective, inf_pr, inf_du)``. ``warm`` holds the primal and dual values for warm starts
    (:func:`taptraj.nlp.warmstart.shifted`). ``unproven`` the fewer tap counts a fewest-taps
    search passed over because IPOPT stopped at its cap (not proven infeasible: the plan may not
    have the fewest taps), empty when every fewer count was refuted.
    """

    status: NlpStatus
    ipopt_status: str
    message: str
    n_taps: int
    taps: tuple[NlpTap, ...]
    final_pose: np.ndarray | None
    goal_error: GoalError | None
    objective: float
    iterations: int
    solve_time_s: float
    ipopt_time_s: float
    build_time_s: float
    robust: bool
    values: object = field(default=None, repr=False)
    progress: tuple = field(default=(), repr=False)
    warm: object = field(default=None, repr=False)
    ipopt_cpu_time_s: float = 0.0
    solver: str = "ipopt"
    unproven: tuple = ()

    @property
    def solved(self) -> bool:
        return self.status is NlpStatus.SOLVED

    def raise_for_status(self) -> "NlpSolution":
        """Return self if solved, else raise :class:`NlpInfeasible` or :class:`NlpFailed` (one line)."""
        if self.status is NlpStatus.SOLVED:
            return self
        if self.status is NlpStatus.INFEASIBLE:
            raise NlpInfeasible(self.message, self)
        raise NlpFailed(self.message, self)

    def to_dict(self) -> dict:
        return {
            "status": self.status.value,
            "ipopt_status": self.ipopt_status,
            "solver": self.solver,
            "message": self.message,
            "n_taps": self.n_taps,
            "robust": self.robust,
            "taps": [t.to_dict() for t in self.taps],
            "final_pose": None if self.final_pose is None else self.final_pose.tolist(),
            "goal_error": None if self.goal_error is None else self.goal_error.to_dict(),
            "objective": self.objective,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
            "ipopt_time_s": self.ipopt_time_s,
            "ipopt_cpu_time_s": self.ipopt_cpu_time_s,
            "build_time_s": self.build_time_s,
        }
