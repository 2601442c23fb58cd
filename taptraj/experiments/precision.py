"""High-precision positioning (paper §3.4): a coarse device, and the paper's conjecture tested.

The problem file rounds every device pose the planner asks for to a grid (the paper: 15 mm and 10
degrees, world frame; ``striker.round_to_resolution: true``) and plans on from where the object
really is. The rows are those of :mod:`taptraj.experiments.positioning` (the paper ran the exact
planner only; :data:`PAPER`).

The conjecture: "by tapping, an object could be positioned more precisely than the manipulator
could position the tapping device". For every executed tap the **device error** is how far the
device really was from the command the planner would have fired without rounding (the same
nominal model's inverse, :meth:`~taptraj.planners.tapmodel.TapModel.command`, for the same aim
from the same observed pose): position (m, in the plane) and heading (rad); it holds the rounding
and the plant's placement scatter. The **object error** is each trial's true final distance to
the goal (m) and heading error (rad). :class:`Conjecture` compares the two distributions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from taptraj.errors import TaptrajError
from taptraj.experiments.positioning import ExperimentResult, planner_variants, run_variants
from taptraj.experiments.setup import Setup
from taptraj.geometry import wrap_angle
from taptraj.planners.tapmodel import TapModel
from taptraj.problem import GoalError

PAPER: dict[str, str] = {
    "exact": "every trial succeeded; a typical trial took 5-6 taps",
}


def _stats(x: np.ndarray) -> dict:
    x = np.asarray(x, float)
    if not len(x):
        return {"median": math.nan, "mean": math.nan, "p90": math.nan, "max": math.nan}
    return {"median": float(np.median(x)), "mean": float(x.mean()), "p90": float(np.quantile(x, 0.9)),
            "max": float(x.max())}


@dataclass(frozen=True)
class Conjecture:
    """Device errors (per executed tap) against object errors (per trial), one planner variant.

    ``device_position`` (m) and ``device_heading`` (rad) per tap; ``object_position`` (m) and
    ``object_heading`` (rad) per trial (true final errors). ``better`` is the fraction of trials
    whose final object error is below the device's median error in both position and heading.
    """

    label: str
    device_position: np.ndarray
    device_heading: np.ndarray
    object_position: np.ndarray
    object_heading: np.ndarray

    @property
    def better(self) -> float:
        dp, dh = np.median(self.device_position), np.median(self.device_heading)
        return float(np.mean((self.object_position < dp) & (self.object_heading < dh)))

    @property
    def ratio(self) -> tuple[float, float]:
        """Median object error over median device error: (position, heading)."""
        return (float(np.median(self.object_position) / np.median(self.device_position)),
                float(np.median(self.object_heading) / np.median(self.device_heading)))

    def to_dict(self) -> dict:
        return {"label": self.label, "device_position": _stats(self.device_position),
                "device_heading": _stats(self.device_heading), "object_position": _stats(self.object_position),
                "object_heading": _stats(self.object_heading), "better": self.better,
                "ratio": {"position": self.ratio[0], "heading": self.ratio[1]}}


def conjecture(setup: Setup, label: str, trials) -> Conjecture:
    """Device and object errors of ``trials`` (see the module docstring)."""
    model = TapModel.for_problem(setup.problem)
    dpos, dhead = [], []
    for t in trials:
        for tap in t.taps:
            aim = tap.planned.target
            if aim is None:
                continue
            obs = tap.observed_pose
            move = np.array([aim[0] - obs[0], aim[1] - obs[1], wrap_angle(float(aim[2] - obs[2]))])
            try:
                ideal, _ = model.command(move, obs)
            except TaptrajError:  # the aim needs a speed outside the device's range unrounded: no reference
                continue
            placed = tap.execution.command.pose
            miss = GoalError.between(ideal.pose, placed)  # the rounded placement against the ideal one
            dpos.append(miss.position)
            dhead.append(miss.heading)
    return Conjecture(label, np.array(dpos), np.array(dhead), np.array([t.error.position for t in trials]),
                      np.array([t.error.heading for t in trials]))


def run_precision(setup: Setup, trials: int = 100, seed: int = 0, *, workers: int = 1, dask=None,
                  budget: int | None = None, progress=None) -> ExperimentResult:
    """The high-precision experiment on ``setup`` (whose device rounds its poses)."""
    if not setup.problem.device.round_to_resolution:
        raise TaptrajError(f"{setup.source}: striker.round_to_resolution: the high-precision experiment needs a "
                           "device that rounds its poses (set it to true, with striker.resolution)")
    variants, skipped = planner_variants(setup)
    result = run_variants("precision", setup, variants, trials, seed, workers=workers, dask=dask, budget=budget,
                          progress=progress, skipped=skipped, paper=PAPER)
    conj = {v.label: conjecture(setup, v.label, result.runs[v.label]) for v in variants}
    d = setup.problem.device
    return replace(result, extra={"conjecture": conj, "device_resolution": {"position": d.position_resolution,
                                                                            "heading": d.heading_resolution}})
