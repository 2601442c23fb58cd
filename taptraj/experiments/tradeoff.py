"""Beyond the paper: the trade-off between the mean and the spread of the number of taps.

The paper saw that "the exact two tap plans have the lowest average number of taps but the
highest variance. The multitap plans have very little variance but a higher average" and hoped
to characterise the trade-off formally (§3.3). Here every planner variant of the registry is run
in closed loop, and every variant that reads the error model (all but ``exact`` and ``nlp``, whose
margins are reported, not constrained: robust on or off is the pair ``nlp`` / ``robust_nlp``) is
swept over its robustness settings: the confidence at which margins are drawn
(:data:`CONFIDENCES`) and a scale on the error model's translation and rotation
(:data:`SCALES`: the planner believes the taps are this many times as good or bad as the
problem file says). Each point is (mean, standard deviation) of the taps over the same trials
(common random numbers); the **frontier** is the set of points no other point beats in both.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from taptraj.experiments.positioning import ExperimentResult, planner_variants, run_variants
from taptraj.experiments.runner import Variant
from taptraj.experiments.setup import Setup
from taptraj.experiments.summary import Summary
from taptraj.problem import PlannerKind

CONFIDENCES = (1.0, 2.0, 3.0)
SCALES = (0.5, 1.0, 1.5)


#: the planner kinds whose taps do not depend on the error model
IGNORE_ERROR_MODEL = frozenset({PlannerKind.EXACT, PlannerKind.NLP})


def reads_error_model(v: Variant) -> bool:
    """Whether a variant's planner uses the error model (exact does not; nor the plain NLP, which
    only reports its margins)."""
    return PlannerKind(v.kind) not in IGNORE_ERROR_MODEL


def sweep(setup: Setup, confidences=CONFIDENCES, scales=SCALES) -> tuple[list[Variant], dict[str, str]]:
    """The variants of the sweep: the base rows, and each robust one at every setting."""
    base, skipped = planner_variants(setup)
    em = setup.problem.error_model
    rows = []
    for v in base:
        if not reads_error_model(v):
            rows.append(v)
            continue
        for c in confidences:
            for s in scales:
                model = {"translation": min(em.translation * s, 1.0), "rotation": min(em.rotation * s, 1.0),
                         "lateral": min(em.lateral * s, 1.0), "confidence": c}
                rows.append(Variant(f"{v.label}-c{c:g}-s{s:g}", v.kind, {**v.overrides, "error_model": model}))
    return rows, skipped


@dataclass(frozen=True)
class Point:
    """One variant's (mean, std) of taps, its success rate, and whether it is on the frontier."""

    label: str
    kind: str
    taps_mean: float
    taps_std: float
    success_rate: float
    frontier: bool

    def to_dict(self) -> dict:
        return {"label": self.label, "kind": self.kind, "taps_mean": self.taps_mean, "taps_std": self.taps_std,
                "success_rate": self.success_rate, "frontier": self.frontier}


def frontier(summaries: list[Summary]) -> list[Point]:
    """Each summary as a :class:`Point`; on the frontier if no other is at most as bad in both
    mean and std and better in one."""
    pts = []
    for s in summaries:
        beaten = any(o is not s and o.taps_mean <= s.taps_mean and o.taps_std <= s.taps_std
                     and (o.taps_mean < s.taps_mean or o.taps_std < s.taps_std) for o in summaries)
        pts.append(Point(s.label, s.kind, s.taps_mean, s.taps_std, s.success_rate, not beaten))
    return pts


def run_tradeoff(setup: Setup, trials: int = 100, seed: int = 0, *, workers: int = 1, dask=None,
                 budget: int | None = None, progress=None) -> ExperimentResult:
    """The sweep's trials, summaries and frontier (``extra["frontier"]``)."""
    variants, skipped = sweep(setup)
    result = run_variants("tradeoff", setup, variants, trials, seed, workers=workers, dask=dask, budget=budget,
                          progress=progress, skipped=skipped)
    return replace(result, extra={"frontier": frontier(result.summaries),
                                  "sweep": {"confidences": list(CONFIDENCES), "scales": list(SCALES)}})
