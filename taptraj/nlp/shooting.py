"""Shooting check of an NLP solution: its commands fired through the forward model.

Every tap's device command is simulated by :func:`taptraj.model.device.simulate_command`
(first contact, Routh impact, then the slide integrated by scipy in log-speed time with the exact
tail), from the pose the previous *shot* tap reached. The shot rest poses are compared with the
collocated ones: they differ only by the collocation error (one physics, two evaluations). This
is the NLP's own agreement check; the planning layer's verifier is separate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from taptraj.model.device import TapOutcome, TappingDevice, simulate_command
from taptraj.model.slider import Slider
from taptraj.nlp.problem import numeric_models
from taptraj.nlp.result import NlpSolution
from taptraj.problem import GoalError


@dataclass(frozen=True, eq=False)
class ShotTap:
    """One shot tap: ``pose0`` (3,) where it was fired from, ``outcome`` the forward model's
    contact, impact and slide, ``predicted`` (3,) the collocated rest pose, and the mismatch of the
    shot rest pose against it: ``position`` (m) and ``heading`` (rad)."""

    pose0: np.ndarray
    outcome: TapOutcome
    predicted: np.ndarray
    position: float
    heading: float

    @property
    def rest_pose(self) -> np.ndarray:
        return self.outcome.final_pose

    def to_dict(self) -> dict:
        return {"pose0": self.pose0.tolist(), "verified_pose": self.rest_pose.tolist(),
                "predicted_pose": self.predicted.tolist(),
                "mismatch": {"position": self.position, "heading": self.heading}}


@dataclass(frozen=True, eq=False)
class ShotPlan:
    """All taps shot in a chain; ``final_pose`` (3,); the largest mismatches ``position`` (m) and
    ``heading`` (rad); ``goal_error`` of the shot final pose; ``within_tolerance`` of the goal."""

    taps: tuple[ShotTap, ...]
    final_pose: np.ndarray
    position: float
    heading: float
    goal_error: GoalError
    within_tolerance: bool

    def to_dict(self) -> dict:
        return {"taps": [t.to_dict() for t in self.taps], "final_pose": self.final_pose.tolist(),
                "mismatch": {"position": self.position, "heading": self.heading},
                "goal_error": self.goal_error.to_dict(), "within_tolerance": self.within_tolerance}


def shoot(solution: NlpSolution, slider: Slider, device: TappingDevice, rtol: float = 1e-10) -> ShotPlan:
    """Fire a solved NLP's commands in a chain from its start (with its parameter values).

    Parameters
    ----------
    solution : NlpSolution
        A solved NLP (``solution.raise_for_status()`` first).
    slider, device : the models the NLP was built for; the solution's parameter values (mu,
        torque scale, striker friction, speed range) are applied to them.
    rtol : float
        Relative tolerance of the shot slides.
    """
    solution.raise_for_status()
    values = solution.values
    sl, dev = numeric_models(slider, device, values)
    pose = np.asarray(values.start, float)
    shots = []
    for tap in solution.taps:
        out = simulate_command(sl, dev, tap.command, pose, rtol=rtol)
        d = out.final_pose - tap.rest_pose
        shots.append(ShotTap(pose, out, tap.rest_pose, float(np.hypot(d[0], d[1])), float(abs(d[2]))))
        pose = out.final_pose
    err = GoalError.between(pose, values.goal)
    tol_p, tol_h = values.tolerance
    return ShotPlan(tuple(shots), pose, max(s.position for s in shots), max(s.heading for s in shots), err,
                    err.position <= tol_p and err.heading <= tol_h)
