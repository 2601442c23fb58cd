"""The world's single-tap errors against the paper's (§2.3): how the plant's defaults are calibrated.

The paper's single-tap experiments predicted object motion "on average to within 5-10% for
translations and to within 10-25% for rotations", and its impact model the initial translational
velocity "to within a few percent" and the rotational one "within a few percent up to 33%". This
module repeats that experiment in simulation: random single taps are planned in the planner's
nominal model (:class:`~taptraj.planners.tapmodel.TapModel`: inverse sliding, inverse impact,
device placement) and fired in the plant; each tap's relative errors are

* translation: ``|dp_world - dp_planned| / |dp_planned|`` (dp the position change, a vector, so
  a sideways miss counts too);
* rotation: ``|dtheta_world - dtheta_planned| / |dtheta_planned|``;
* initial velocity: ``|v0_world - v0_planned| / |v0_planned|`` (vectors);
* initial spin: ``|omega0_world - omega0_planned| / |omega0_planned|``.

The signed errors' means (``bias``: ``|dp_world| / |dp_planned| - 1`` and
``dtheta_world / dtheta_planned - 1``) say whether the world moves or turns the object more or
less than planned on average.

The taps: distance uniform in ``distance`` (m), rotation a uniform fraction (``turn``) of the
most the reachable cone allows at that distance, either sign, in a random world direction from
a random heading (taps without rotation are left out: their relative rotation error is
undefined). :data:`PAPER` states the paper's figures as bands on the statistics, and
:meth:`Calibration.matches` says whether every measured statistic lies in its band.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from taptraj.errors import InfeasibleError
from taptraj.experiments.plant import Plant
from taptraj.planners.tapmodel import TapModel
from taptraj.problem import Problem

QUANTITIES = ("translation", "rotation", "velocity", "spin")


@dataclass(frozen=True)
class Band:
    """The paper's figure for one statistic: ``quantity``, ``statistic`` (mean, median or p90),
    the band ``[low, high]`` (relative errors) and the paper's words."""

    quantity: str
    statistic: str
    low: float
    high: float
    paper: str

    def holds(self, value: float) -> bool:
        return self.low <= value <= self.high

    def to_dict(self) -> dict:
        return {"quantity": self.quantity, "statistic": self.statistic, "low": self.low, "high": self.high,
                "paper": self.paper}


#: the paper's §2.3 figures as bands on the statistics of the relative errors
PAPER: tuple[Band, ...] = (
    Band("translation", "mean", 0.05, 0.10, "translations predicted on average to within 5-10%"),
    Band("rotation", "mean", 0.10, 0.25, "rotations predicted on average to within 10-25%"),
    Band("velocity", "mean", 0.01, 0.05, "initial translational velocity to within a few percent"),
    Band("spin", "median", 0.01, 0.10, "initial rotational velocity within a few percent ..."),
    Band("spin", "p90", 0.10, 0.33, "... up to 33%"),
)


@dataclass(frozen=True, eq=False)
class Calibration:
    """Relative single-tap errors (n,) per quantity (``errors``), their statistics, and the bands.

    ``stats[q]`` maps ``mean``, ``median``, ``p90`` and ``max`` to numbers; ``skipped`` counts the
    random taps the planner's model could not make (outside the device's speed range) and the taps
    whose striker missed in the world.
    """

    errors: dict
    seed: int
    bias: dict
    distance: tuple[float, float]
    turn: tuple[float, float]
    skipped: int = 0
    bands: tuple[Band, ...] = PAPER
    stats: dict = field(init=False)

    def __post_init__(self):
        stats = {}
        for q, e in self.errors.items():
            e = np.asarray(e, float)
            stats[q] = {"mean": float(e.mean()), "median": float(np.median(e)),
                        "p90": float(np.quantile(e, 0.9)), "max": float(e.max())}
        object.__setattr__(self, "stats", stats)

    @property
    def taps(self) -> int:
        return len(next(iter(self.errors.values())))

    def value(self, band: Band) -> float:
        return self.stats[band.quantity][band.statistic]

    @property
    def matches(self) -> bool:
        """True if every statistic lies in its paper band."""
        return all(b.holds(self.value(b)) for b in self.bands)

    def to_dict(self) -> dict:
        return {"taps": self.taps, "seed": self.seed, "bias": dict(self.bias), "distance": list(self.distance),
                "turn": list(self.turn),
                "skipped": self.skipped, "stats": self.stats, "matches": self.matches,
                "bands": [{**b.to_dict(), "measured": self.value(b), "holds": b.holds(self.value(b))}
                          for b in self.bands]}


def calibrate(problem: Problem, plant: Plant, taps: int = 400, seed: int = 0,
              distance: tuple[float, float] = (0.005, 0.025), turn: tuple[float, float] = (0.1, 0.95)) -> Calibration:
    """Fire ``taps`` random single taps (see the module docstring) and measure their errors.

    Parameters
    ----------
    problem : Problem
        The object, the device and the planner's nominal model (the problem's blocks).
    plant : Plant
        The world.
    taps : int
        Number of taps.
    seed : int
        Seeds one generator for the taps' choice and the world's draws (taps in order).
    distance : (float, float)
        Range of tap lengths (m).
    turn : (float, float)
        Range of |rotation| as a fraction of the cone's limit at that length.

    Examples
    --------
    >>> from taptraj.experiments.plant import Plant, PlantSpec
    >>> from taptraj.problem import load_problem
    >>> p = load_problem("problems/paper_positioning.yaml")
    >>> ideal = calibrate(p, Plant(p.slider, p.device, PlantSpec.ideal()), taps=5)
    >>> max(s["max"] for s in ideal.stats.values()) < 1e-6  # the world as believed: no error
    True
    """
    model = TapModel.for_problem(problem)
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    k = model.cone(np.zeros(3), 0.0).half_width
    errors = {q: [] for q in QUANTITIES}
    signed = {"translation": [], "rotation": []}
    skipped = 0
    while len(errors["translation"]) < taps:
        d = rng.uniform(*distance)
        rot = rng.choice([-1.0, 1.0]) * rng.uniform(*turn) * k * d
        psi, heading = rng.uniform(-math.pi, math.pi, size=2)
        pose = np.array([0.0, 0.0, heading])
        move = np.array([d * math.cos(psi), d * math.sin(psi), rot])
        try:
            command, _ = model.command(move, pose)
            planned = model.predict(command, pose)
        except InfeasibleError:
            skipped += 1
            continue
        ex = plant.execute(command, pose, rng)
        if ex.missed:
            skipped += 1
            continue
        dp_w, dp_p = ex.final_pose - pose, planned.final_pose - pose
        errors["translation"].append(float(np.hypot(*(dp_w[:2] - dp_p[:2])) / np.hypot(*dp_p[:2])))
        errors["rotation"].append(float(abs(dp_w[2] - dp_p[2]) / abs(dp_p[2])))
        errors["velocity"].append(float(np.hypot(*(ex.twist[:2] - planned.twist[:2])) / np.hypot(*planned.twist[:2])))
        errors["spin"].append(float(abs(ex.twist[2] - planned.twist[2]) / abs(planned.twist[2])))
        signed["translation"].append(float(np.hypot(*dp_w[:2]) / np.hypot(*dp_p[:2]) - 1))
        signed["rotation"].append(float(dp_w[2] / dp_p[2] - 1))
    bias = {q: float(np.mean(v)) for q, v in signed.items()}
    return Calibration({q: np.array(v) for q, v in errors.items()}, seed, bias, tuple(distance), tuple(turn), skipped)
