"""Plans: the taps a planner chose, what it predicted, and what the shooting verifier found.

Every planner family (the paper's geometric policies, the NLP) returns a :class:`Plan`. Poses are
footprint-centre poses ``(x, y, theta)`` in the world (m, m, rad); twists ``(vx, vy, omega)`` the
centre of mass's velocity and the angular velocity right after the impact, world frame (m/s,
rad/s); commands as :class:`~taptraj.model.device.Command` (device pose where the striker
starts, and its speed).

A plan is built in the planner's own (nominal) model: each :class:`PlannedTap` has its
``pose_before`` and ``predicted_pose``, and the next tap starts from the predicted pose. The
verifier (:func:`taptraj.verify.verify`) then fires every command through the forward model from
the pose the previous *verified* tap reached and fills in ``verified_pose`` and ``mismatch``;
only then can the status be :attr:`PlanStatus.SOLVED`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from enum import Enum

import numpy as np

from taptraj.model.device import Command
from taptraj.problem import GoalError, Tolerance


class PlanStatus(str, Enum):
    """What became of a planning problem."""

    SOLVED = "solved"  # planned and verified: the re-simulated final pose is within the tolerance
    UNVERIFIED = "unverified"  # planned in the nominal model, not yet re-simulated
    VERIFICATION_FAILED = "verification_failed"  # re-simulated, and the final pose misses the tolerance
    INFEASIBLE = "infeasible"  # no plan: the problem (or this planner) cannot reach the goal
    SOLVE_FAILED = "solve_failed"  # a numerical solve failed (e.g. an NLP's solver)


def _pose_list(p) -> list[float] | None:
    return None if p is None else [float(q) for q in p]


@dataclass(frozen=True)
class TapExtras:
    """What a planner says of one tap beyond :class:`PlannedTap`'s common fields; each field is
    None (or False) where the planner has nothing to say, and only the others reach JSON.

    ``rounded``: the command was rounded to the device's resolution (§3.4). ``fallback``: the
    planner whose tap this is when the policy could not make its own (``"exact"``, ``"nlp"``).
    ``two_tap`` (exact planners): the tap aims at a two-tap subgoal. ``cone``, ``entry`` (polygon
    chain): the chain's cone the tap aims into (the start lies in cone ``cone`` when ``entry`` is
    False; the tap enters it from outside the chain when True), ``beyond_goal`` (entering taps of the
    disk's chain): the cone entered is its mirror image beyond the goal. NLP planner: ``collocated_pose``
    (3,) the NLP's own rest pose (m, m, rad), ``nlp_margin`` its margin's entries
    (:meth:`~taptraj.nlp.result.TapMargin.to_dict`), ``ipopt_status`` and ``iterations`` of the
    solve the tap came from (0 for its later taps), ``unproven_taps`` the tap counts stopped at
    IPOPT's iteration cap.
    """

    rounded: bool = False
    fallback: str | None = None
    two_tap: bool | None = None
    cone: int | None = None
    entry: bool | None = None
    beyond_goal: bool | None = None
    collocated_pose: tuple[float, ...] | None = None
    nlp_margin: dict[str, float] | None = None
    ipopt_status: str | None = None
    iterations: int | None = None
    unproven_taps: tuple[int, ...] | None = None

    def to_dict(self) -> dict:
        """The fields with something to say, as plain JSON values."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None or v is False and f.name == "rounded":
                continue
            out[f.name] = list(v) if isinstance(v, tuple) else dict(v) if isinstance(v, dict) else v
        return out


@dataclass(frozen=True, eq=False)
class PlannedTap:
    """One tap of a plan.

    Parameters
    ----------
    index : int
        Tap number k (0 first).
    pose_before : ndarray, shape (3,)
        The object's pose the planner planned the tap from (its nominal model's).
    command : Command
        What the device fires (already rounded to the device resolution when the problem asks).
    twist : ndarray, shape (3,)
        The object's twist right after the impact, world frame (m/s, m/s, rad/s), as predicted.
    contact : ndarray, shape (2,)
        Contact point, world frame (m), as predicted.
    impulse : ndarray, shape (2,)
        Impulse on the object, world frame (N s), as predicted.
    predicted_pose : ndarray, shape (3,)
        Where the planner's model says the object comes to rest.
    target : ndarray, shape (3,), optional
        The pose the planner aimed at (a subgoal, a cone centre or the goal).
    margin : float, optional
        The planner's robustness margin for this tap (m, in the configuration plane's metric),
        where it has one; its meaning is in the planner's docstring.
    expected_taps : int, optional
        How many taps (this one included) the planner expected to need from ``pose_before``.
    stop_time : float
        Predicted time from the impact to rest (s).
    verified_pose, verified_twist : ndarray, optional
        The shooting verifier's rest pose and initial twist (filled in by :func:`taptraj.verify.verify`).
    extras : TapExtras
        What the planner says of the tap beyond these fields.
    """

    index: int
    pose_before: np.ndarray
    command: Command
    twist: np.ndarray
    contact: np.ndarray
    impulse: np.ndarray
    predicted_pose: np.ndarray
    target: np.ndarray | None = None
    margin: float | None = None
    expected_taps: int | None = None
    stop_time: float = 0.0
    verified_pose: np.ndarray | None = None
    verified_twist: np.ndarray | None = None
    extras: TapExtras = field(default_factory=TapExtras)

    @property
    def mismatch(self) -> np.ndarray | None:
        """verified - predicted pose (m, m, rad), None before verification."""
        if self.verified_pose is None:
            return None
        return self.verified_pose - self.predicted_pose

    def to_dict(self) -> dict:
        """Plain numbers for JSON."""
        out = {
            "command": self.command.to_dict(),
            "twist": {"v0": [float(self.twist[0]), float(self.twist[1])], "omega0": float(self.twist[2])},
            "contact": [float(q) for q in self.contact],
            "impulse": [float(q) for q in self.impulse],
            "pose_before": _pose_list(self.pose_before),
            "predicted_pose": _pose_list(self.predicted_pose),
            "verified_pose": _pose_list(self.verified_pose),
            "mismatch": _pose_list(self.mismatch),
            "stop_time": float(self.stop_time),
        }
        if self.target is not None:
            out["target"] = _pose_list(self.target)
        if self.margin is not None:
            out["margin"] = float(self.margin)
        if self.expected_taps is not None:
            out["expected_taps"] = int(self.expected_taps)
        if self.verified_twist is not None:
            vt = self.verified_twist
            out["verified_twist"] = {"v0": [float(vt[0]), float(vt[1])], "omega0": float(vt[2])}
        extras = self.extras.to_dict()
        if extras:
            out["extras"] = extras
        return out


@dataclass(frozen=True)
class SolveRecord:
    """One numerical solve a policy made (the NLP's): the plan tap ``tap`` it was made for,
    ``n_taps``, ``robust`` (margins as constraints), ``start`` (how it was started: ``shifted``,
    ``geometric`` or ``split``), ``solver`` (``ipopt``, ``newton``, ``bound`` or ``feasibility``),
    IPOPT's ``ipopt_status`` verbatim, the outcome ``status`` (an ``NlpStatus`` value),
    ``iterations`` and ``time_s`` (wall, s)."""

    tap: int
    n_taps: int
    robust: bool
    start: str
    solver: str
    ipopt_status: str
    status: str
    iterations: int
    time_s: float

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True, eq=False)
class Plan:
    """A planner's answer to a :class:`~taptraj.problem.Problem`.

    Parameters
    ----------
    status : PlanStatus
    planner : str
        The planner kind that made it (``exact``, ``conservative``, ``multitap``, ...).
    start, goal : ndarray, shape (3,)
        The problem's poses.
    tolerance : Tolerance
    taps : tuple of PlannedTap
    final_pose : ndarray, shape (3,), optional
        The verified final pose once verified, else the predicted one.
    goal_error : GoalError, optional
        Errors of ``final_pose`` against the goal.
    expected_taps : int, optional
        How many taps the planner expected from the start.
    solve_time_s, verify_time_s : float
        Wall time of planning and of the verification (s).
    message : str
        One line: why it is infeasible, what broke verification, or a summary.
    broken_tap : int, optional
        The tap at which verification broke (see :mod:`taptraj.verify`).
    best_pose : ndarray, shape (3,), optional
        For an infeasible problem: the reachable pose nearest the goal that the planner found.
    solver_info : dict
        Solver details (e.g. an NLP's return status and iterations).
    """

    status: PlanStatus
    planner: str
    start: np.ndarray
    goal: np.ndarray
    tolerance: Tolerance
    taps: tuple[PlannedTap, ...] = ()
    final_pose: np.ndarray | None = None
    goal_error: GoalError | None = None
    expected_taps: int | None = None
    solve_time_s: float = 0.0
    verify_time_s: float = 0.0
    message: str = ""
    broken_tap: int | None = None
    best_pose: np.ndarray | None = None
    solver_info: dict = field(default_factory=dict)

    @property
    def verified(self) -> bool:
        """True only if the shooting verifier found the final pose within the tolerance."""
        return self.status is PlanStatus.SOLVED

    @property
    def predicted_final_pose(self) -> np.ndarray:
        """Where the planner's own model ends (the start if there are no taps)."""
        return self.taps[-1].predicted_pose if self.taps else self.start

    def to_dict(self) -> dict:
        """The plan as plain JSON values (the shape ``taptraj solve --json`` prints)."""
        out = {
            "status": self.status.value,
            "verified": self.verified,
            "planner": self.planner,
            "taps": [t.to_dict() for t in self.taps],
            "final_pose": _pose_list(self.final_pose),
            "goal_error": None if self.goal_error is None else self.goal_error.to_dict(),
            "solve_time_s": float(self.solve_time_s),
            "verify_time_s": float(self.verify_time_s),
            "start": _pose_list(self.start),
            "goal": _pose_list(self.goal),
            "tolerance": self.tolerance.to_dict(),
            "expected_taps": self.expected_taps,
            "message": self.message,
        }
        if self.broken_tap is not None:
            out["broken_tap"] = int(self.broken_tap)
        if self.best_pose is not None:
            out["best_pose"] = _pose_list(self.best_pose)
        if self.solver_info:
            out["solver_info"] = dict(self.solver_info)
        return out
