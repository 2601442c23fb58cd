"""What a table row says about a set of trials: success, taps, planning time.

:func:`summarize` turns the trials of one planner variant into a :class:`Summary`. Taps are
counted over **all** trials (a trial that ran out of budget counts the taps it used);
``taps_std`` is the sample standard deviation (ddof 1); ``plan_time_s_per_tap`` is the median
wall time of one policy step (s; the median leaves out the one-time set-up a policy does at its
first step in a process, such as building its tap fan; noisy on a shared machine) and
``plan_time_s_max`` the longest step. For a policy that reports its numerical solves (the NLP:
:mod:`taptraj.experiments.closed_loop`), ``resolve_rate`` is the fraction of steps that solved
anything (the rest acted on the plan in effect: an observation exactly where it predicted),
``resolve_time_s_per_tap`` the median wall time of those steps (the re-solve time of receding-
horizon control), ``solves_per_tap`` the mean number of IPOPT solves per step (a fresh search
tries N = 1, 2, ...) and ``failures`` counts the failed trials per solver status (IPOPT's return
status; ``policy_error: <exception>`` for a policy that raised); NaN / empty for the other
policies. ``success_rate``
is the truth (the true final pose within the tolerance), ``observed_success_rate`` the camera's
verdict, the paper's measure. ``setbacks`` counts, per trial, the taps after which the planner
expected at least as many taps as before that tap (its own tally did not go down by one: the
tap landed where the plan needed re-planning, e.g. outside the goal's backprojection).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from taptraj.experiments.closed_loop import StopReason, Trial


@dataclass(frozen=True)
class Summary:
    """One planner variant's trials in numbers (units: taps, s, m, rad).

    ``planned_taps`` is the number of taps of the variant's nominal plan (the policy rolled out
    in its own model, verified), ``as_planned_rate`` the fraction of trials that succeeded in
    exactly that many taps (the paper's "executed exactly as planned"; NaN without a plan),
    ``planned_why`` why the plan has that many (e.g. the multitap cone its first tap enters, or a
    fallback to the exact planner; ``""`` if the planner says nothing); ``stops`` counts the trials per
    :class:`~taptraj.experiments.closed_loop.StopReason`; ``histogram`` the trials per number of
    taps; ``final_position_error`` / ``final_heading_error`` the mean true final errors.
    """

    label: str
    kind: str
    trials: int
    success_rate: float
    observed_success_rate: float
    taps_mean: float
    taps_std: float
    taps_max: int
    taps_min: int
    plan_time_s_per_tap: float
    as_planned_rate: float
    planned_taps: int | None
    final_position_error: float
    final_heading_error: float
    worst_position_error: float
    setbacks: float = 0.0
    stops: dict = field(default_factory=dict)
    histogram: dict = field(default_factory=dict)
    plan_time_s_max: float = 0.0
    resolve_rate: float = math.nan
    resolve_time_s_per_tap: float = math.nan
    solves_per_tap: float = math.nan
    failures: dict = field(default_factory=dict)
    planned_why: str = ""

    def to_dict(self) -> dict:
        return {"label": self.label, "kind": self.kind, "trials": self.trials, "success_rate": self.success_rate,
                "observed_success_rate": self.observed_success_rate, "taps_mean": self.taps_mean,
                "taps_std": self.taps_std, "taps_max": self.taps_max, "taps_min": self.taps_min,
                "plan_time_s_per_tap": self.plan_time_s_per_tap,
                "as_planned_rate": None if math.isnan(self.as_planned_rate) else self.as_planned_rate,
                "planned_taps": self.planned_taps, "planned_why": self.planned_why,
                "final_position_error": self.final_position_error,
                "final_heading_error": self.final_heading_error, "worst_position_error": self.worst_position_error,
                "setbacks": self.setbacks, "stops": dict(self.stops),
                "histogram": {str(k): v for k, v in sorted(self.histogram.items())},
                "plan_time_s_max": self.plan_time_s_max, "resolve_rate": _finite(self.resolve_rate),
                "resolve_time_s_per_tap": _finite(self.resolve_time_s_per_tap),
                "solves_per_tap": _finite(self.solves_per_tap), "failures": dict(self.failures)}


def _finite(x: float) -> float | None:
    return None if math.isnan(x) else x


def summarize(label: str, kind: str, trials: list[Trial], planned_taps: int | None = None,
              planned_why: str = "") -> Summary:
    """The :class:`Summary` of ``trials`` (all of one variant)."""
    if not trials:
        raise ValueError(f"{label}: no trials to summarize")
    n = np.array([t.n_taps for t in trials], float)
    all_taps = [tap for t in trials for tap in t.taps]
    steps = [tap.plan_time_s for tap in all_taps]
    stops = Counter(t.stop.value for t in trials)
    solving = any(tap.solves for tap in all_taps) or any(t.solver_status for t in trials)
    resolved = [tap.plan_time_s for tap in all_taps if tap.solves]
    return Summary(
        label=label, kind=kind, trials=len(trials),
        success_rate=float(np.mean([t.success for t in trials])),
        observed_success_rate=float(np.mean([t.observed_success for t in trials])),
        taps_mean=float(n.mean()),
        taps_std=float(n.std(ddof=1)) if len(n) > 1 else 0.0,
        taps_max=int(n.max()), taps_min=int(n.min()),
        plan_time_s_per_tap=float(np.median(steps)) if steps else 0.0,
        as_planned_rate=(float(np.mean([t.success and t.n_taps == planned_taps for t in trials]))
                         if planned_taps else math.nan),
        planned_taps=planned_taps, planned_why=planned_why,
        final_position_error=float(np.mean([t.error.position for t in trials])),
        final_heading_error=float(np.mean([t.error.heading for t in trials])),
        worst_position_error=float(max(t.error.position for t in trials)),
        setbacks=float(np.mean([_setbacks(t) for t in trials])),
        stops={s.value: stops.get(s.value, 0) for s in StopReason},
        histogram=dict(Counter(int(k) for k in n)),
        plan_time_s_max=float(max(steps)) if steps else 0.0,
        resolve_rate=len(resolved) / len(all_taps) if solving and all_taps else math.nan,
        resolve_time_s_per_tap=float(np.median(resolved)) if solving and resolved else math.nan,
        solves_per_tap=float(np.mean([len(tap.solves) for tap in all_taps])) if solving and all_taps else math.nan,
        failures=dict(Counter(_failure(t) for t in trials if _failure(t))),
    )


def _failure(t: Trial) -> str | None:
    """A failed step's solver status, or ``policy_error: <exception>``; None for the others."""
    if t.stop is StopReason.POLICY_ERROR:
        return f"policy_error: {t.message.split(': ', 2)[1]}"
    return t.solver_status


def _setbacks(t: Trial) -> int:
    """Taps after which the planner expected at least as many taps as before them."""
    e = [tap.planned.expected_taps for tap in t.taps]
    return sum(1 for a, b in zip(e, e[1:]) if a is not None and b is not None and b >= a)


def pct(x: float) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{100 * x:.0f}%"
