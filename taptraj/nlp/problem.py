"""What a multi-tap problem asks, apart from how it is transcribed (rockit's ocp vs its methods).

A :class:`TapSequenceProblem` is the object and table (a :class:`~taptraj.model.slider.Slider`),
the tapping device, a start and a goal pose (footprint-centre poses, m, m, rad, world frame), a
goal tolerance, one tap's execution error model and an objective. The tolerance and the error
model are taken as any objects with the attributes of ``taptraj.problem``'s ``Tolerance``
(``position`` m, ``heading`` rad) and ``ErrorModel`` (``translation``, ``rotation``, ``lateral``:
1-sigma relative errors of a tap's slide distance, its rotation, and its sideways error per unit
distance; ``confidence``: margins are drawn at this many sigma), or as plain tuples in that order.

:class:`ParameterValues` are the numbers that enter the NLP as Opti parameters (start, goal,
tolerance, mu, torque scale, striker friction, speed range, error model): changing any of them
re-solves the built NLP without rebuilding it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from taptraj.model.device import TappingDevice
from taptraj.model.slider import Slider
from taptraj.problem import ErrorModel, NlpObjective


def _pair(tolerance) -> tuple[float, float]:
    if hasattr(tolerance, "position"):
        return float(tolerance.position), float(tolerance.heading)
    p, h = tolerance
    return float(p), float(h)


def _errors(error_model) -> ErrorModel:
    if error_model is None:
        return ErrorModel()
    if hasattr(error_model, "translation"):
        return ErrorModel(float(error_model.translation), float(error_model.rotation),
                           float(error_model.lateral), float(error_model.confidence))
    return ErrorModel(*(float(q) for q in error_model))


@dataclass(frozen=True, eq=False)
class TapSequenceProblem:
    """A multi-tap positioning problem.

    Parameters
    ----------
    slider : Slider
        The object on its surface (mu and torque scale are taken from it).
    device : TappingDevice
        Striker (friction, restitution, mass), speed range.
    start, goal : array_like, shape (3,)
        Footprint-centre poses (m, m, rad), world frame.
    tolerance : Tolerance-like or (position m, heading rad)
    error_model : ErrorModel-like or (translation, rotation, lateral, confidence), optional
    max_taps : int
        The fewest-taps search stops here.
    objective : NlpObjective
    """

    slider: Slider
    device: TappingDevice
    start: np.ndarray
    goal: np.ndarray
    tolerance: tuple[float, float]
    error_model: ErrorModel
    max_taps: int = 8
    objective: NlpObjective = NlpObjective.FEWEST_TAPS

    @classmethod
    def of(cls, slider: Slider, device: TappingDevice, start, goal, tolerance, error_model=None,
           max_taps: int = 8, objective: NlpObjective | str = NlpObjective.FEWEST_TAPS) -> "TapSequenceProblem":
        """Build from any Tolerance-like / ErrorModel-like objects or tuples."""
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        if start.shape != (3,) or goal.shape != (3,) or not (np.all(np.isfinite(start)) and np.all(np.isfinite(goal))):
            raise ValueError("start and goal must be three finite numbers each (x m, y m, theta rad)")
        tol = _pair(tolerance)
        if not (tol[0] > 0 and tol[1] > 0):
            raise ValueError(f"tolerance must be positive (got position {tol[0]}, heading {tol[1]})")
        return cls(slider, device, start, goal, tol, _errors(error_model), int(max_taps), NlpObjective(objective))

    @classmethod
    def from_problem(cls, problem, objective: NlpObjective | str | None = None) -> "TapSequenceProblem":
        """The NLP's view of a planning problem (:class:`taptraj.problem.Problem`): its slider,
        device, poses, tolerance, error model and ``max_taps``; ``objective`` (default: the
        problem's ``planner.objective`` if it is an NLP kind, else fewest taps).

        Examples
        --------
        >>> from taptraj.problem import load_problem
        >>> tp = TapSequenceProblem.from_problem(load_problem("problems/paper_positioning.yaml"))
        >>> tp.tolerance, tp.objective.value
        ((0.001, 0.017453292519943295), 'fewest-taps')
        """
        if objective is None:
            objective = getattr(problem.planner, "objective", NlpObjective.FEWEST_TAPS)
        return cls.of(problem.slider, problem.device, problem.start, problem.goal, problem.tolerance,
                      problem.error_model, problem.max_taps, objective)

    def values(self, **changes) -> "ParameterValues":
        """The Opti parameter values of this problem (``changes`` override fields)."""
        s, d = self.slider, self.device
        v = ParameterValues(
            start=self.start, goal=self.goal, tolerance=self.tolerance, mu=s.mu, torque_scale=s.torque_scale,
            striker_mu=d.striker.mu, speed_range=(d.speed_min, d.speed_max), errors=self.error_model,
        )
        return v.replace(**changes) if changes else v


@dataclass(frozen=True)
class ParameterValues:
    """Values of the NLP's parameters; every field can change between solves of a built NLP.

    ``start``, ``goal`` (3,) poses; ``tolerance`` (position m, heading rad); ``mu`` table
    friction; ``torque_scale`` the §2.3 factor; ``striker_mu`` striker friction; ``speed_range``
    (min, max) m/s; ``errors`` the :class:`ErrorModel`.
    """

    start: np.ndarray
    goal: np.ndarray
    tolerance: tuple[float, float]
    mu: float
    torque_scale: float
    striker_mu: float
    speed_range: tuple[float, float]
    errors: ErrorModel

    def replace(self, **changes) -> "ParameterValues":
        fields = dict(self.__dict__)
        for k, v in changes.items():
            if k not in fields:
                raise TypeError(f"unknown parameter {k!r}")
            fields[k] = v
        if "errors" in changes and not isinstance(fields["errors"], ErrorModel):
            fields["errors"] = _errors(fields["errors"])
        if "tolerance" in changes:
            fields["tolerance"] = _pair(fields["tolerance"])
        fields["start"], fields["goal"] = np.asarray(fields["start"], float), np.asarray(fields["goal"], float)
        return ParameterValues(**fields)

    def vector(self) -> dict:
        """Name -> numbers, as the transcription's parameters take them (inf speed capped)."""
        lo, hi = self.speed_range
        e = self.errors
        return {
            "start": self.start, "goal": self.goal, "tolerance": np.array(self.tolerance, float),
            "mu": self.mu, "torque_scale": self.torque_scale, "striker_mu": self.striker_mu,
            "speed": np.array([lo, min(hi, 1e3)], float),
            "errors": np.array([e.translation, e.rotation, e.lateral, e.confidence], float),
        }


def numeric_models(slider: Slider, device: TappingDevice, values: ParameterValues) -> tuple[Slider, TappingDevice]:
    """The slider and device with the parameter values' mu, torque scale, striker friction and
    speed range: the models the solution's commands are recovered and shot with."""
    if slider.law is None:
        sl = Slider(slider.body, float(values.mu), float(values.torque_scale), slider.g)
    else:
        sl = Slider(slider.body, float(values.mu), slider.torque_scale, slider.g, slider.law)
    lo, hi = values.speed_range
    dev = replace(device, striker=replace(device.striker, mu=float(values.striker_mu)),
                  speed_min=float(lo), speed_max=float(hi))
    return sl, dev


def move_of(start, goal) -> tuple[float, float, float]:
    """Distance (m), world direction (rad) and rotation (rad) from ``start`` to ``goal``."""
    d = np.asarray(goal, float) - np.asarray(start, float)
    return float(math.hypot(d[0], d[1])), float(math.atan2(d[1], d[0])), float(d[2])
