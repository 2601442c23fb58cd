"""Positioning (paper §3.3): every planner of the registry, many closed-loop trials, one table.

The rows are taken from the planner registry (:data:`taptraj.planners.registry.PLANNERS`): one
per kind that applies to the problem and is a feedback policy (a kind that does not apply, such as
multitap or robust_nlp on a square, is listed in ``skipped`` with its reason), labelled with the
kind (``exact``, ``conservative``, ``multitap``, ``nlp``, ``robust_nlp``). A row's options are the
file's when the file's ``planner:`` names that kind, else the kind's defaults. The NLP kinds run
as receding-horizon control (:class:`~taptraj.planners.nlp.NlpPolicy`: re-solved after every
observation, warm-started from the previous solution shifted by the taps taken).

Each row runs ``trials`` trials (:mod:`taptraj.experiments.closed_loop`) on common random numbers
(trial i of every row meets the same worlds) and is summarised (:mod:`taptraj.experiments.summary`)
next to its nominal plan's taps (the policy rolled out in its own model and verified,
:func:`taptraj.solve`) and the paper's result for that planner (:data:`PAPER`). The report also
holds the world's single-tap calibration (:mod:`taptraj.experiments.calibration`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from taptraj.errors import ConfigError, TaptrajError
from taptraj.experiments.calibration import Calibration, calibrate
from taptraj.experiments.closed_loop import Trial
from taptraj.experiments.runner import Variant, jobs_for, run_jobs
from taptraj.experiments.setup import Setup, setup_from_dict
from taptraj.experiments.summary import Summary, summarize
from taptraj.plan import TapExtras
from taptraj.problem import check_planner

#: the paper's positioning results (§3.3, a real aluminium disk on formica, 10 mm and 10 degrees)
PAPER: dict[str, str] = {
    "exact": "4-5 taps on average, the highest variance (best run: 2 taps)",
    "conservative": "5-6 taps on average",
    "multitap": "5 taps, executed exactly as planned in all but one trial (almost no variance)",
}


def planner_variants(setup: Setup, kinds=None) -> tuple[list[Variant], dict[str, str]]:
    """The rows for ``setup``'s problem (only ``kinds``, if given), and the kinds left out with why."""
    from taptraj.planners.registry import PLANNERS, planner_class

    rows, skipped = [], {}
    for kind in PLANNERS:
        cls = planner_class(kind)
        try:  # an effects: block the kind cannot plan on: that reason first (it names who accepts it)
            check_planner(setup.problem, kind)
            why = cls.applies(setup.problem)
        except ConfigError as e:
            why = str(e)
        if why is None and kinds is not None and kind not in kinds:
            why = "not asked for (--planners)"
        if why is None and not hasattr(cls, "step"):
            why = "not a feedback policy (no step(pose))"
        if why is not None:
            skipped[kind] = why
            continue
        rows.append(Variant(kind, kind))
    return rows, skipped


def nominal_taps(setup: Setup, variant: Variant) -> tuple[int | None, str]:
    """Taps of the variant's verified nominal plan (None if it does not solve), and why that many:
    its first tap's own account (a multitap chain entered at cone i: 1 + i taps; a fallback to
    another planner's tap when no tap of its own exists from the start), or ``""``."""
    from taptraj.solving import solve

    problem = setup_from_dict(setup.document, setup.source, variant.overrides).problem
    plan = solve(problem, variant.kind)
    return (len(plan.taps) if plan.verified else None), (plan_reason(plan.taps[0].extras) if plan.taps else "")


def plan_reason(extras: TapExtras) -> str:
    """Why a plan starting with a tap of these ``extras`` has its number of taps, or ``""``."""
    if extras.fallback is not None:
        return (f"no tap of its own reaches its target region from the start with the whole error ellipse "
                f"inside, so it takes the {extras.fallback} planner's plan")
    if extras.entry:
        return f"its first tap enters cone {extras.cone} of the chain: 1 + {extras.cone} taps expected"
    if extras.cone is not None:
        return f"the start lies in cone {extras.cone} of the chain: {extras.cone} taps expected"
    return ""


@dataclass(frozen=True, eq=False)
class ExperimentResult:
    """A closed-loop experiment over planner variants.

    ``name`` the experiment (``positioning``, ``precision``, ``tradeoff``); ``setup`` the file's;
    ``seed``, ``trials`` (per variant) and ``budget`` (taps per trial; default the problem's
    ``max_taps``) as run; ``variants`` the rows;
    ``summaries`` one per row; ``runs`` the trials per row label; ``skipped`` kinds left out and
    why; ``calibration`` the world's single-tap errors (optional); ``paper`` the paper's result
    per row label where it has one; ``extra`` an experiment's own analyses (objects with
    ``to_dict``, or plain values), added to the JSON under their keys.
    """

    name: str
    setup: Setup
    seed: int
    trials: int
    budget: int
    variants: list[Variant]
    summaries: list[Summary]
    runs: dict
    skipped: dict = field(default_factory=dict)
    calibration: Calibration | None = None
    paper: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)

    def summary(self, label: str) -> Summary:
        return next(s for s in self.summaries if s.label == label)

    def to_dict(self) -> dict:
        return {
            "experiment": self.name, "problem": self.setup.source, "seed": self.seed,
            "trials": self.trials, "budget": self.budget,
            "planners": {s.label: s.to_dict() for s in self.summaries},
            "variants": [v.to_dict() for v in self.variants],
            "skipped": dict(self.skipped),
            "paper": {k: v for k, v in self.paper.items()},
            "calibration": None if self.calibration is None else self.calibration.to_dict(),
            "plant": self.setup.plant.model_dump(mode="json"), "camera": self.setup.camera.model_dump(mode="json"),
            "trial_results": {label: [_compact(t) for t in ts] for label, ts in self.runs.items()},
            **{k: _plain(v) for k, v in self.extra.items()},
        }


def _plain(v):
    """Objects with ``to_dict`` (also inside mappings) as plain values."""
    if hasattr(v, "to_dict"):
        return v.to_dict()
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def _compact(t: Trial) -> dict:
    return {"index": t.index, "taps": t.n_taps, "success": t.success, "stop": t.stop.value,
            "expected_taps": t.expected_taps, "position_error": t.error.position, "heading_error": t.error.heading}


def run_variants(name: str, setup: Setup, variants: list[Variant], trials: int, seed: int, *, workers: int = 1,
                 dask=None, budget: int | None = None, progress: Callable[[int, int], None] | None = None,
                 calibration_taps: int = 0, skipped: dict | None = None, paper: dict | None = None) -> ExperimentResult:
    """Run ``trials`` trials of every variant and summarise them (see the module docstring)."""
    if trials < 1:
        raise TaptrajError(f"--trials: must be >= 1 (got {trials})")
    if not variants:
        why = "; ".join(f"{k}: {w}" for k, w in (skipped or {}).items())
        raise TaptrajError(f"{setup.source}: no planner applies to this problem ({why})")
    budget = setup.problem.max_taps if budget is None else budget
    results = run_jobs(jobs_for(setup, variants, trials, seed, budget), workers, dask, progress)
    runs = {v.label: results[i * trials:(i + 1) * trials] for i, v in enumerate(variants)}
    summaries = [summarize(v.label, v.kind, runs[v.label], *nominal_taps(setup, v)) for v in variants]
    cal = None
    if calibration_taps:
        p = setup.problem
        cal = calibrate(p, setup.make_plant(), calibration_taps, seed)
    paper = {v.label: (paper or {}).get(v.kind) for v in variants if (paper or {}).get(v.kind)}
    return ExperimentResult(name, setup, seed, trials, budget, list(variants), summaries, runs, dict(skipped or {}),
                            cal, paper)


def run_positioning(setup: Setup, trials: int = 100, seed: int = 0, *, workers: int = 1, dask=None,
                    budget: int | None = None, progress=None, calibration_taps: int = 400,
                    kinds=None) -> ExperimentResult:
    """The positioning experiment on ``setup`` with every applicable planner of the registry (or
    those of ``kinds``)."""
    variants, skipped = planner_variants(setup, kinds)
    return run_variants("positioning", setup, variants, trials, seed, workers=workers, dask=dask, budget=budget,
                        progress=progress, calibration_taps=calibration_taps, skipped=skipped, paper=PAPER)
