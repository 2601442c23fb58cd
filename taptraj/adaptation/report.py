"""The adaptive experiment in numbers: per-arm summaries, ``report.md``, ``prediction_error.png``,
``results.json`` and the Rerun recording.

``results.json``::

    {"adaptation": {"nominal" | "adapted" | "oracle": {"success_rate", "taps_mean", "prediction_error": [
        {"taps_observed", "position", "rotation", "pose", "taps"}, ...], ...}},
     "identified": [{"trial", "after_taps", "refit", "effect", "params", "sigma", "diagnosis", "outcome_fits",
                     "taps_used"}, ...],
     "settings": {...}, "targets": {...}}

``success_rate`` is over goals (the true final pose within the tolerance), ``taps_mean`` the taps
per goal; ``prediction_error`` the mean one-tap errors (%) of the taps made after
``taps_observed`` observed taps (over the trials that made one); ``after`` the same over every tap
made after at least ``AFTER`` observed taps (the targets' window). ``position`` and ``rotation`` in %
of the tap's true translation and rotation; ``pose`` both in one number, in the speed norm's metric
(the rotation times the gyration radius; :meth:`~taptraj.adaptation.loop.TapRecord.pose_error`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from taptraj.adaptation.loop import ARMS, AdaptResult
from taptraj.diagnosis.experiment import MIN_TRIALS
from taptraj.experiments.record import log_trial
from taptraj.plotting import legend_below

#: the targets' window: taps made after at least this many observed taps (the first diagnosis's
#: :data:`~taptraj.diagnosis.experiment.MIN_TRIALS`: "after at most 10 observed taps")
AFTER = MIN_TRIALS
FILES = ("report.md", "results.json", "prediction_error.png")


def _nanmean(x) -> float:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return float(x.mean()) if len(x) else math.nan


@dataclass(frozen=True)
class ArmSummary:
    """One arm over all trials (units: taps, %): ``taps_by_goal`` the mean taps of goal k;
    ``overall`` and ``after`` the mean one-tap errors over all taps and over those made after at
    least :data:`AFTER` observed taps."""

    arm: str
    success_rate: float
    taps_mean: float
    taps_by_goal: list
    goals: int
    prediction_error: list
    overall: dict
    after: dict

    def to_dict(self) -> dict:
        return {"success_rate": self.success_rate, "taps_mean": self.taps_mean, "taps_by_goal": self.taps_by_goal,
                "goals": self.goals, "prediction_error": self.prediction_error,
                "prediction_error_overall": self.overall, f"prediction_error_after_{AFTER}": self.after}


def _errors(errs) -> dict:
    return {"position": _nanmean([e[1] for e in errs]), "rotation": _nanmean([e[2] for e in errs]),
            "pose": _nanmean([e[3] for e in errs]), "taps": len(errs)}


def summarize_arm(arm: str, trials, rho: float) -> ArmSummary:
    """``trials`` the arm's :class:`~taptraj.adaptation.loop.ArmTrial` list; ``rho`` the object's
    gyration radius (m) of the pose error (:meth:`~taptraj.adaptation.loop.TapRecord.pose_error`)."""
    goals = [g for t in trials for g in t.goals]
    per_goal = max(len(t.goals) for t in trials)
    by_goal = [float(np.mean([t.goals[k].n_taps for t in trials if len(t.goals) > k])) for k in range(per_goal)]
    errs = [(r.observed, *r.errors(), r.pose_error(rho)) for t in trials for r in t.taps]
    top = max((e[0] for e in errs), default=-1)
    curve = [{"taps_observed": j, **_errors([e for e in errs if e[0] == j])} for j in range(top + 1)]
    return ArmSummary(arm, float(np.mean([g.success for g in goals])), float(np.mean([g.n_taps for g in goals])),
                      by_goal, len(goals), curve, _errors(errs), _errors([e for e in errs if e[0] >= AFTER]))


def summaries(result: AdaptResult) -> dict[str, ArmSummary]:
    rho = result.setup.problem.slider.rho
    return {arm: summarize_arm(arm, result.runs[arm], rho) for arm in result.arms}


def targets(s: dict[str, ArmSummary]) -> dict:
    """The issue's targets, as measured: the adapted arm's errors after :data:`AFTER` observed taps
    against the oracle's (whose model never changes: all its taps) and against the nominal arm's
    (after as many taps), and its taps on the last goal against the oracle's (NaN without an oracle)."""
    a, n = s["adapted"], s["nominal"]
    o = s.get("oracle")

    def ratio(x, y):
        return x / y if y and math.isfinite(y) and y > 0 and math.isfinite(x) else math.nan

    nan = math.nan
    return {"position_error_ratio": ratio(a.after["position"], o.overall["position"]) if o else nan,
            "rotation_error_ratio": ratio(a.after["rotation"], o.overall["rotation"]) if o else nan,
            "taps_ratio_last_goal": ratio(a.taps_by_goal[-1], o.taps_by_goal[-1]) if o else nan,
            "pose_error_ratio": ratio(a.after["pose"], o.overall["pose"]) if o else nan,
            "position_error_vs_nominal": ratio(a.after["position"], n.after["position"]),
            "rotation_error_vs_nominal": ratio(a.after["rotation"], n.after["rotation"]),
            "pose_error_vs_nominal": ratio(a.after["pose"], n.after["pose"])}


def _finite(obj):
    """``obj`` with NaN (no tap to average) as None, for JSON."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def to_dict(result: AdaptResult) -> dict:
    """The ``results.json`` mapping (see the module docstring; no tap to average is null)."""
    s = summaries(result)
    return _finite({"adaptation": {arm: s[arm].to_dict() for arm in result.arms},
            "identified": [i.to_dict() for t in result.runs["adapted"] for i in t.identified],
            "settings": result.settings.to_dict(), "targets": targets(s),
            "world": {"engine": result.setup.plant.engine,
                      "effects": [{"name": e.name, "values": dict(e.values)} for e in result.setup.plant.effects]}})


def percent(x: float, fmt: str = ".1f") -> str:
    """``x`` (a percentage) as text with its % sign, or ``n/a`` where there is none (no tap to average)."""
    return "n/a" if not math.isfinite(x) else format(x, fmt) + "%"


def times(x: float) -> str:
    """A ratio as ``x1.23``, or ``n/a`` where there is none."""
    return "n/a" if not math.isfinite(x) else f"x{x:.2f}"


def report_text(result: AdaptResult, command: str = "") -> str:
    s = summaries(result)
    st = result.settings
    world = ("MuJoCo's contact model" if result.setup.plant.engine == "mujoco"
             else ", ".join(f"{e.name} {dict(e.values)}" for e in result.setup.plant.effects))
    ids = [i for t in result.runs["adapted"] for i in t.identified]
    lines = [f"# Adaptation: {result.setup.source}", "",
             f"{st.trials} trials per arm (seed {st.seed}), {st.goals} goals each (budget {st.budget or 'max_taps'} "
             f"taps per goal). The world holds {world} (and per-tap scatter); the nominal arm never calibrates, the "
             f"adapted arm diagnoses its filmed taps after {st.min_taps} and then every {st.every}, the oracle plans "
             "with the world's effects. Prediction errors: the model in use firing each tap's command from the "
             "true rest pose, against the world (% of the true translation and rotation).", "",
             f"| arm | success (goals) | taps per goal | taps, goal by goal | position error: all taps, after {AFTER} "
             f"| rotation error: all taps, after {AFTER} | pose error: all taps, after {AFTER} |",
             "|---|---|---|---|---|---|---|"]
    for arm in result.arms:
        a = s[arm]
        lines.append(f"| {arm} | {100 * a.success_rate:.0f}% of {a.goals} | {a.taps_mean:.2f} | "
                     f"{' / '.join(f'{x:.2f}' for x in a.taps_by_goal)} | {percent(a.overall['position'])}, "
                     f"{percent(a.after['position'])} | {percent(a.overall['rotation'])}, {percent(a.after['rotation'])} | "
                     f"{percent(a.overall['pose'])}, {percent(a.after['pose'])} |")
    t = targets(s)
    lines += ["", f"Adapted (after {AFTER} observed taps) against oracle (all taps): position error "
              f"{times(t['position_error_ratio'])}, rotation error {times(t['rotation_error_ratio'])}; taps "
              f"on the last goal {times(t['taps_ratio_last_goal'])}. Against nominal (after {AFTER}): position "
              f"error {times(t['position_error_vs_nominal'])}, rotation error "
              f"{times(t['rotation_error_vs_nominal'])}, pose error (both in the speed norm's metric) "
              f"{times(t['pose_error_vs_nominal'])}.", ""]
    if ids:
        lines += ["## What the diagnoses found, and the model planned with", "",
                  "| after taps | calibrations | diagnosis verdicts | planned with | mean fitted values |",
                  "|---|---|---|---|---|"]
        for n in sorted({i.after_taps for i in ids}):
            at = [i for i in ids if i.after_taps == n]
            verdicts: dict = {}
            used: dict = {}
            values: dict = {}
            for i in at:
                c = i.calibration
                key = "refit" if i.refit else "no diagnosis" if c is None else "+".join(c.effects) or c.verdict.value
                verdicts[key] = verdicts.get(key, 0) + 1
                name = "+".join(i.effects) or "nominal"
                used[name] = used.get(name, 0) + 1
                for e, vals in (i.model.pairs if i.model is not None else ()):
                    for q, v in vals.items():
                        values.setdefault(f"{e}.{q}", []).append(v)
            vs = ", ".join(f"{k} {np.mean(v):.3g} (sd {np.std(v):.2g})" for k, v in values.items()) or "-"
            lines.append(f"| {n} | {len(at)} | {', '.join(f'{k} {c}' for k, c in verdicts.items())} | "
                         f"{', '.join(f'{k} {c}' for k, c in used.items())} | {vs} |")
        lines.append("")
    lines += ["![prediction error against taps observed](prediction_error.png)", ""]
    if command:
        lines += ["Reproduce:", "", "```", command, "```", ""]
    return "\n".join(lines)


def prediction_error_figure(arms: dict[str, ArmSummary], min_taps: int):
    """The one-tap prediction error (% of the tap's translation, of its rotation) against the taps
    observed before the tap, one line per arm, the oracle's level over all taps dotted, the first
    diagnosis a grey line; integer tap ticks, the legend under the panels. Returns the Figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.ticker import MaxNLocator

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
    handles = []
    for ax, key in zip(axes, ("position", "rotation")):
        for arm, style in zip(arms, ("-o", "-s", "--^")):  # nominal, adapted and (if any) oracle
            c = [q for q in arms[arm].prediction_error if math.isfinite(q[key])]  # (taps that moved or turned)
            line, = ax.plot([q["taps_observed"] for q in c], [q[key] for q in c], style, ms=3, label=arm)
            if ax is axes[0]:
                handles.append(line)
        if "oracle" in arms:  # the oracle's level, all taps (an external world has no oracle)
            ax.axhline(arms["oracle"].overall[key], color=line.get_color(), lw=0.8, ls=":")
        ax.axvline(min_taps, color="0.7", lw=0.8)  # the first diagnosis
        ax.set_xlabel("taps observed before the tap (taps)")
        ax.set_ylabel(f"{key} error (% of the tap's {'translation' if key == 'position' else 'rotation'})")
        ax.set_title(f"one-tap {key} prediction error", fontsize=10)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylim(bottom=0)
    if "oracle" in arms:
        handles.append(Line2D([], [], ls=":", lw=0.8, color=handles[-1].get_color(), label="oracle, over all taps"))
    handles.append(Line2D([], [], lw=0.8, color="0.7", label=f"first diagnosis (after {min_taps} taps)"))
    legend_below(fig, handles, ncol=5, height=0.1)
    return fig


def prediction_figure(result: AdaptResult, path: Path) -> None:
    """:func:`prediction_error_figure` of ``result`` saved to ``path`` (PNG)."""
    import matplotlib.pyplot as plt

    fig = prediction_error_figure(summaries(result), result.settings.min_taps)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_report(result: AdaptResult, out: Path, command: str = "") -> list[Path]:
    """``report.md``, ``results.json`` and ``prediction_error.png`` into the folder ``out`` (created)."""
    out.mkdir(parents=True, exist_ok=True)
    prediction_figure(result, out / "prediction_error.png")
    (out / "report.md").write_text(report_text(result, command))
    (out / "results.json").write_text(json.dumps(to_dict(result), indent=1) + "\n")
    return [out / f for f in FILES]


def log_adaptation(rec, result: AdaptResult, text: str) -> None:
    """Every arm's trials, goal by goal, with the experiment recording helpers
    (``experiment/adapt_goal{g}/{arm}/trials/...``), and the arms' numbers."""
    p = result.setup.problem
    rec.log_object(p.slider.body)
    rec.set_cspace_axis(math.atan2(p.goal[1] - p.start[1], p.goal[0] - p.start[0]), p.start[:2])
    for arm in result.arms:
        for t in result.runs[arm]:
            for g, goal_trial in enumerate(t.goals):
                name = f"adapt_goal{g}"
                if arm == ARMS[0] and t.index == 0:
                    rec.log_experiment_goal(name, goal_trial.goal, p.tolerance.position, p.tolerance.heading)
                log_trial(rec, name, goal_trial, p.tolerance)
    s = summaries(result)
    values = {arm: {"success_rate": s[arm].success_rate, "taps_mean": s[arm].taps_mean,
                    "position_error_after": s[arm].after["position"], "rotation_error_after": s[arm].after["rotation"]}
              for arm in result.arms}
    rec.log_experiment_results("adapt", values, text)
