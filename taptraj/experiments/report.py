"""Reports of the experiments: ``report.md``, PNG figures and ``results.json`` in one folder.

:func:`write_report` writes, for a closed-loop experiment (:class:`~taptraj.experiments.positioning.ExperimentResult`):
a table per planner variant (success, taps mean / std / max, the nominal plan's taps, planning
time per tap) next to the paper's result, the world's calibration (positioning), the conjecture
(precision) or the frontier (trade-off), and figures: ``taps.png`` (how many taps the trials
took), ``trials.png`` (a typical trial of each planner in the configuration plane, planned
against executed, as the paper's Figs. 7-10), ``conjecture.png`` (precision) and
``tradeoff.png``. For the sensitivity experiment: the Jacobian, the paper's example and
``heat_map.png`` (Fig. 11). ``results.json`` is the result's ``to_dict()``. Figures are drawn by
matplotlib without a display; nothing in the folder is overwritten unless the caller allows it
(the CLI checks).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from taptraj.experiments.positioning import ExperimentResult
from taptraj.experiments.sensitivity import PAPER_UNITS, SensitivityResult
from taptraj.experiments.summary import pct
from taptraj.plotting import legend_below, tight_layout

FIGURES = {"positioning": ("taps.png", "trials.png"), "precision": ("taps.png", "trials.png", "conjecture.png"),
           "tradeoff": ("tradeoff.png",), "sensitivity": ("heat_map.png",)}
FILES = ("report.md", "results.json")


def outputs(experiment: str) -> tuple[str, ...]:
    """The file names an experiment writes into its folder."""
    return FILES + FIGURES[experiment]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _json(obj) -> str:
    def default(x):
        if isinstance(x, np.generic):
            return x.item()
        if isinstance(x, np.ndarray):
            return x.tolist()
        raise TypeError(f"not JSON: {type(x).__name__}")

    return json.dumps(obj, indent=1, default=default, allow_nan=True) + "\n"


def write_report(result, out: Path, command: str = "") -> list[Path]:
    """Write the report of ``result`` into the folder ``out`` (created); the paths written."""
    out.mkdir(parents=True, exist_ok=True)
    if isinstance(result, SensitivityResult):
        text, figures = sensitivity_text(result, command), {"heat_map.png": heat_map_figure}
    else:
        text, figures = experiment_text(result, command), experiment_figures(result)
    written = []
    for name, draw in figures.items():
        _save(draw(result), out / name)
        written.append(out / name)
    (out / "report.md").write_text(text)
    (out / "results.json").write_text(_json(result.to_dict()))
    return [out / "report.md", out / "results.json", *written]


def _save(fig, path: Path) -> None:
    fig.savefig(path)
    _plt().close(fig)


# --------------------------------------------------------------------------- closed-loop experiments
def _mm(x: float) -> str:
    return f"{x * 1e3:.3g} mm"


def _deg(x: float) -> str:
    return f"{math.degrees(x):.3g} deg"


def seconds(t: float) -> str:
    """A wall time (s) as ms below one second, three significant digits."""
    return f"{t * 1e3:.3g} ms" if t < 1 else f"{t:.3g} s"


def planner_table(result: ExperimentResult) -> list[str]:
    """The Markdown table of the planner variants."""
    rows = ["| planner | trials | success | camera says reached | taps mean ± std | max | planned | as planned | "
            "setbacks | planning per tap | the paper |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for s in result.summaries:
        rows.append(f"| {s.label} | {s.trials} | {pct(s.success_rate)} | {pct(s.observed_success_rate)} | "
                    f"{s.taps_mean:.2f} ± {s.taps_std:.2f} | {s.taps_max} | {s.planned_taps or '-'} | "
                    f"{pct(s.as_planned_rate)} | {s.setbacks:.2f} | {seconds(s.plan_time_s_per_tap)} | "
                    f"{result.paper.get(s.label, '')} |")
    return rows


def solver_table(result: ExperimentResult) -> list[str]:
    """The receding-horizon rows (policies that report their solves, the NLP): how often a step
    re-solved, the re-solve time, IPOPT solves per step, the longest step, and the failures per
    IPOPT status; empty if no row has solves."""
    mine = [s for s in result.summaries if math.isfinite(s.resolve_rate)]
    if not mine:
        return []
    rows = ["| planner | steps that re-solved | re-solve time (median) | IPOPT solves per step | longest step | "
            "stops: infeasible, solve failed, policy error | failed trials by status |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    for s in mine:
        fails = ", ".join(f"{k} {v}" for k, v in sorted(s.failures.items())) or "none"
        rt = "-" if not math.isfinite(s.resolve_time_s_per_tap) else seconds(s.resolve_time_s_per_tap)
        rows.append(f"| {s.label} | {pct(s.resolve_rate)} | {rt} | {s.solves_per_tap:.2f} | "
                    f"{seconds(s.plan_time_s_max)} | {s.stops.get('infeasible', 0)}, {s.stops.get('solve_failed', 0)}, "
                    f"{s.stops.get('policy_error', 0)} | "
                    f"{fails} |")
    return rows


def _ordering(result: ExperimentResult) -> list[str]:
    ss = result.summaries
    if len(ss) < 2:
        return []
    lo_mean = min(ss, key=lambda s: s.taps_mean)
    hi_std = max(ss, key=lambda s: s.taps_std)
    lo_std = min(ss, key=lambda s: s.taps_std)
    return [f"Lowest mean: {lo_mean.label} ({lo_mean.taps_mean:.2f} taps); largest spread: {hi_std.label} "
            f"(std {hi_std.taps_std:.2f}); smallest spread: {lo_std.label} (std {lo_std.taps_std:.2f}). "
            "The paper's ordering (§3.3): exact the lowest mean and the largest variance, multitap the least "
            "variance."]


def _world(result: ExperimentResult) -> list[str]:
    pl, cam = result.setup.plant, result.setup.camera
    eff = ", ".join(f"{e.name} {dict(e.values)}" for e in pl.effects) or "none"
    sc = pl.scatter
    return [f"The world (plant): model error {eff}; per tap, 1-sigma: mu {pct(sc.mu)}, frictional torque "
            f"{pct(sc.torque_scale)}, striker friction {pct(sc.striker_mu)}, restitution ± {sc.restitution:g}, "
            f"device placement {_mm(sc.device_position)} and {_deg(sc.device_heading)}. Camera: noise "
            f"{_mm(cam.position_noise)} and {_deg(cam.heading_noise)}, resolution {_mm(cam.position_resolution)} "
            f"and {_deg(cam.heading_resolution)}."]


def calibration_table(cal) -> list[str]:
    rows = ["| single-tap error | statistic | measured | the paper's band | the paper (§2.3) |",
            "| --- | --- | --- | --- | --- |"]
    for b in cal.bands:
        v = cal.value(b)
        ok = "" if b.holds(v) else " (outside)"
        rows.append(f"| {b.quantity} | {b.statistic} | {100 * v:.1f}%{ok} | {100 * b.low:.0f}-{100 * b.high:.0f}% | "
                    f"{b.paper} |")
    return rows


def conjecture_table(result: ExperimentResult) -> list[str]:
    rows = ["| planner | device error, median (position, heading) | object error, median | object error, worst | "
            "median ratio object / device | trials below the device's median error |",
            "| --- | --- | --- | --- | --- | --- |"]
    for label, c in result.extra["conjecture"].items():
        d = c.to_dict()
        rows.append(f"| {label} | {_mm(d['device_position']['median'])}, {_deg(d['device_heading']['median'])} | "
                    f"{_mm(d['object_position']['median'])}, {_deg(d['object_heading']['median'])} | "
                    f"{_mm(d['object_position']['max'])}, {_deg(d['object_heading']['max'])} | "
                    f"{d['ratio']['position']:.2f}, {d['ratio']['heading']:.2f} | {pct(d['better'])} |")
    return rows


def frontier_table(result: ExperimentResult) -> list[str]:
    rows = ["| variant | taps mean | taps std | success | on the frontier |", "| --- | --- | --- | --- | --- |"]
    for p in sorted(result.extra["frontier"], key=lambda p: (p.taps_mean, p.taps_std)):
        rows.append(f"| {p.label} | {p.taps_mean:.2f} | {p.taps_std:.2f} | {pct(p.success_rate)} | "
                    f"{'yes' if p.frontier else ''} |")
    return rows


def experiment_text(result: ExperimentResult, command: str = "") -> str:
    p = result.setup.problem
    g, tol = p.goal, p.tolerance
    lines = [f"# {result.name.capitalize()}: {result.setup.source}", "",
             f"{result.trials} closed-loop trials per planner (seed {result.seed}, tap budget {result.budget}): from "
             f"({_mm(p.start[0])}, {_mm(p.start[1])}, {_deg(p.start[2])}) to ({_mm(g[0])}, {_mm(g[1])}, {_deg(g[2])}) "
             f"within {_mm(tol.position)} and {_deg(tol.heading)}. Success is the true final pose within the "
             "tolerance; the camera's verdict (the paper's measure) is next to it. Taps are counted over all trials.",
             "", *_world(result), ""]
    if result.name == "tradeoff":
        lines += ["## Mean against spread", "", *frontier_table(result), "", "![mean against spread](tradeoff.png)", ""]
    else:
        lines += ["## Planners", "", *planner_table(result), "", *_ordering(result), ""]
        solver = solver_table(result)
        if solver:
            lines += ["## Receding horizon", "", "The NLP rows re-solve after every observation unless the object "
                      "rests exactly where the plan in effect predicted; a re-solve starts from the previous solution "
                      "shifted by the taps taken.", "", *solver, ""]
    reasons = [f"* {s.label}: {s.planned_taps or 'no'} planned tap(s); {s.planned_why}." for s in result.summaries
               if s.planned_why]
    if reasons:
        lines += ["## Why the nominal plans have their taps", "", *reasons, ""]
    for kind, why in result.skipped.items():
        lines.append(f"Not run: {kind} ({why}).")
    if result.skipped:
        lines.append("")
    if result.name == "precision":
        res = result.extra["device_resolution"]
        lines += ["## The conjecture: the object placed more precisely than the device", "",
                  f"The device is rounded to {_mm(res['position'])} and {_deg(res['heading'])}; its error is how far "
                  "the placed device was from the unrounded command for the same aim.", "",
                  *conjecture_table(result), "", "![device against object errors](conjecture.png)", ""]
    if result.calibration is not None:
        cal = result.calibration
        lines += ["## The world's single-tap errors", "",
                  f"{cal.taps} random single taps ({_mm(cal.distance[0])} to {_mm(cal.distance[1])}, rotation "
                  f"{cal.turn[0]:g}-{cal.turn[1]:g} of the cone's limit), planned in the planner's model and fired in "
                  f"the world; relative errors. All in the paper's bands: {'yes' if cal.matches else 'no'}.", "",
                  *calibration_table(cal), "",
                  f"Bias (mean signed error): the world moves the object {100 * cal.bias['translation']:+.1f}% and "
                  f"turns it {100 * cal.bias['rotation']:+.1f}% against the plan.", ""]
    if result.name != "tradeoff":
        lines += ["![taps per trial](taps.png)", "", "![a typical trial of each planner](trials.png)", ""]
    if command:
        lines += ["Reproduce:", "", "```", command, "```", ""]
    return "\n".join(lines)


def experiment_figures(result: ExperimentResult) -> dict:
    """The figures of a closed-loop experiment: file name -> function of the result returning the Figure."""
    if result.name == "tradeoff":
        return {"tradeoff.png": tradeoff_figure}
    figs = {"taps.png": taps_figure, "trials.png": trials_figure}
    if result.name == "precision":
        figs["conjecture.png"] = conjecture_figure
    return figs


def taps_figure(result: ExperimentResult):
    """How many taps the trials took, per planner (bars side by side, integer ticks)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 3.4), dpi=100)
    labels = [s.label for s in result.summaries]
    top = max(s.taps_max for s in result.summaries)
    width = 0.8 / max(len(labels), 1)
    for j, s in enumerate(result.summaries):
        n = np.arange(0, top + 1)
        counts = [s.histogram.get(int(k), 0) / s.trials for k in n]
        ax.bar(n + (j - (len(labels) - 1) / 2) * width, counts, width,
               label=f"{s.label} (mean {s.taps_mean:.2f} ± {s.taps_std:.2f})")
    ax.set_xlabel("taps to reach the goal (count)")
    ax.set_ylabel("fraction of trials")
    ax.set_xticks(range(0, top + 1))
    ax.legend(fontsize=8, frameon=False, title="planner (taps: mean ± std)", title_fontsize=8)
    ax.set_title(f"{result.name}: {result.trials} trials per planner, {result.setup.source}", fontsize=9)
    tight_layout(fig)
    return fig


def typical(trials) -> object:
    """The first trial whose taps equal the median number of taps (a typical run)."""
    med = int(np.median([t.n_taps for t in trials]))
    return next((t for t in trials if t.n_taps == med), trials[0])


#: at most this many planners side by side in a row of trials.png
TRIALS_COLUMNS = 3


def trials_figure(result: ExperimentResult):
    """A typical trial of each planner in the configuration plane (x along the start-goal line, mm;
    heading, deg): planned taps dotted from the observed pose, executed taps solid, the goal
    tolerance shaded; the legend under the panels."""
    plt = _plt()
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    n = len(result.summaries)
    cols = min(n, TRIALS_COLUMNS)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.3 * cols, 2.9 * rows + 0.5), dpi=100, squeeze=False)
    p = result.setup.problem
    start, goal = p.start, p.goal
    axis = goal[:2] - start[:2]
    axis = axis / np.hypot(*axis) if np.hypot(*axis) > 0 else np.array([1.0, 0.0])

    def cs(q):
        q = np.atleast_2d(q)
        return np.column_stack([(q[:, :2] - start[:2]) @ axis * 1e3, np.degrees(q[:, 2])])

    tol = p.tolerance
    for ax, s in zip(axes.flat, result.summaries):
        t = typical(result.runs[s.label])
        ex = cs(np.array([t.start] + [tap.execution.final_pose for tap in t.taps]))
        gx = cs(goal)[0]
        ax.add_patch(plt.Rectangle((gx[0] - tol.position * 1e3, gx[1] - math.degrees(tol.heading)),
                                   2 * tol.position * 1e3, 2 * math.degrees(tol.heading), color="tab:green", alpha=0.3))
        for tap in t.taps:
            seg = cs(np.array([tap.observed_pose, tap.planned.predicted_pose]))
            ax.plot(seg[:, 0], seg[:, 1], ":", color="tab:blue", lw=1.2)
            ax.plot(seg[1, 0], seg[1, 1], "o", mfc="none", mec="tab:blue", ms=5)
        ax.plot(ex[:, 0], ex[:, 1], "-o", color="black", ms=3, lw=1.2)
        ax.set_title(f"{s.label}: trial {t.index}, {t.n_taps} taps", fontsize=9)
        ax.set_xlabel("x along the start-goal line (mm)", fontsize=8)
        ax.set_ylabel("heading (deg)", fontsize=8)
        ax.tick_params(labelsize=8)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    legend_below(fig, [Line2D([], [], ls=":", color="tab:blue", label="planned tap (from the observed pose)"),
                       Line2D([], [], ls="", marker="o", mfc="none", mec="tab:blue", label="planned rest pose"),
                       Line2D([], [], ls="-", marker="o", ms=3, color="black", label="executed (true rest poses)"),
                       Patch(color="tab:green", alpha=0.3, label="goal tolerance")], ncol=2,
                 height=0.55 / (2.9 * rows + 0.5))
    return fig


def conjecture_figure(result: ExperimentResult):
    """Small multiples, one row per planner: device errors (per tap, outline) against final object
    errors (per trial, filled), position (mm) and heading (deg); the legend under the panels."""
    plt = _plt()
    from matplotlib.patches import Patch

    conj = result.extra["conjecture"]
    rows = max(len(conj), 1)
    fig, axes = plt.subplots(rows, 2, figsize=(7.0, 1.45 * rows + 0.6), dpi=100, squeeze=False, sharex="col")
    top_p = max(max(c.device_position.max(initial=0), c.object_position.max(initial=0)) for c in conj.values()) * 1e3
    top_h = max(max(c.device_heading.max(initial=0), c.object_heading.max(initial=0)) for c in conj.values())
    bins_p, bins_h = np.linspace(0, max(top_p, 1e-6), 30), np.linspace(0, max(math.degrees(top_h), 1e-6), 30)
    for (a, b), (label, c) in zip(axes, conj.items()):
        for ax, device, obj, bins in ((a, c.device_position * 1e3, c.object_position * 1e3, bins_p),
                                      (b, np.degrees(c.device_heading), np.degrees(c.object_heading), bins_h)):
            ax.hist(device, bins=bins, histtype="step", color="black", density=True)
            ax.hist(obj, bins=bins, alpha=0.6, color="tab:orange", density=True)
            ax.tick_params(labelsize=7)
        a.set_ylabel(f"{label}\ndensity (1/mm)", fontsize=8)
        b.set_ylabel("density (1/deg)", fontsize=8)
    axes[-1][0].set_xlabel("position error (mm)", fontsize=8)
    axes[-1][1].set_xlabel("heading error (deg)", fontsize=8)
    legend_below(fig, [Patch(fill=False, edgecolor="black", label="device error, per tap"),
                       Patch(color="tab:orange", alpha=0.6, label="object error at the end, per trial")], ncol=2,
                 height=0.45 / (1.45 * rows + 0.6))
    return fig


def tradeoff_figure(result: ExperimentResult):
    """Mean against standard deviation of taps, one point per variant, the frontier joined and
    labelled inside the axes."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=100)
    pts = result.extra["frontier"]
    kinds = sorted({p.kind for p in pts})
    for kind in kinds:
        mine = [p for p in pts if p.kind == kind]
        ax.scatter([p.taps_mean for p in mine], [p.taps_std for p in mine], label=kind, s=18)
    front = sorted((p for p in pts if p.frontier), key=lambda p: p.taps_mean)
    ax.plot([p.taps_mean for p in front], [p.taps_std for p in front], "-", color="black", lw=0.8, label="frontier")
    ax.margins(x=0.25, y=0.2)  # room for the labels inside the axes
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    at: dict = {}  # label the frontier only (the rest are in the report's table), one label per point
    for p in front:
        at.setdefault((p.taps_mean, p.taps_std), []).append(p.label)
    for (x, y), labels in at.items():
        right, top = x > (x0 + x1) / 2, y > (y0 + y1) / 2  # write towards the middle of the axes
        ax.annotate(", ".join(labels), (x, y), fontsize=7, xytext=(-4 if right else 4, -8 if top else 4),
                    textcoords="offset points", ha="right" if right else "left", va="top" if top else "bottom")
    ax.set_xlabel("mean of the taps a trial took (taps)")
    ax.set_ylabel("standard deviation of the taps (taps)")
    ax.legend(fontsize=8, frameon=False, loc="best", title="planner kind", title_fontsize=8)
    ax.set_title(f"{result.trials} trials per point: {result.setup.source}\n"
                 "labels: c the confidence, s the error-model scale", fontsize=8)
    tight_layout(fig)
    return fig


# --------------------------------------------------------------------------- sensitivity
def _vec(x, units=PAPER_UNITS) -> str:
    v = np.asarray(x) * units
    return f"[{v[0]:.2f} mm, {v[1]:.2f} mm, {v[2]:.2f} deg]"


def sensitivity_text(result: SensitivityResult, command: str = "") -> str:
    ex = result.example
    main, edge = ex.cases
    J = main.jacobian
    hm = result.heat_map.to_dict()
    lines = [f"# Sensitivity: {result.source}", "",
             f"The Jacobian of the final pose with respect to the device pose for the paper's {main.move[0] * 1e3:g} mm, "
             f"{math.degrees(main.move[1]):.3g} deg tap along +x (analytic impact, numerical slide; SI units, rows x, y, "
             "theta; columns device x, y, heading):", "", "```",
             *("  ".join(f"{v:+.5f}" for v in row) for row in J), "```", "",
             f"It agrees with central differences of the full forward model to {main.check:.1e} (relative); its norm "
             f"in mm and degrees is {main.norm:.3f}. The contact {'sticks' if main.sticking else 'slides throughout'}.",
             "", "| device error | object error | how |", "| --- | --- | --- |",
             f"| {_vec(ex.device_error)} | {_vec(ex.paper_object_error)} | the paper |",
             f"| | {_vec(main.linear)} | J e (first order) |",
             f"| | {_vec(main.worst_linear)} | abs(J) abs(e) (first order, worst signs) |",
             f"| | {_vec(main.worst_forward)} | worst corner of the error box, full forward model |",
             f"| | {_vec(edge.linear)} | J e at the cone's edge ({edge.move[0] * 1e3:.3g} mm, "
             f"{math.degrees(edge.move[1]):.3g} deg, contact {'sticks' if edge.sticking else 'slides'}) |", "",
             "## Over the space of taps", "",
             f"The norm (mm, deg) over {len(hm['distance'])} x {len(hm['rotation'])} taps inside the cone: from "
             f"{hm['norm_min']:.3g} to {hm['norm_max']:.3g}; below one for {100 * hm['below_one']:.0f}% of them and for "
             f"every tap up to {hm['longest_below_one'] * 1e3:.3g} mm.", "", "![norm of the Jacobian](heat_map.png)", ""]
    if command:
        lines += ["Reproduce:", "", "```", command, "```", ""]
    return "\n".join(lines)


def heat_map_figure(result: SensitivityResult):
    """Fig. 11: the Jacobian's norm (mm, deg) over displacements, the norm-one contour."""
    plt = _plt()
    hm = result.heat_map
    fig, ax = plt.subplots(figsize=(6.0, 3.6), dpi=100)
    X, Y = np.meshgrid(hm.distance * 1e3, np.degrees(hm.rotation))
    m = ax.pcolormesh(X, Y, np.ma.masked_invalid(hm.norm), shading="nearest", cmap="viridis")
    fig.colorbar(m, ax=ax, label="norm of the Jacobian (mm, deg)")
    if np.nanmin(hm.norm) < 1 < np.nanmax(hm.norm):
        cs = ax.contour(X, Y, np.ma.masked_invalid(hm.norm), levels=[1.0], colors="white")
        ax.clabel(cs, fmt="%g", fontsize=8)
    main = result.example.cases[0]
    ax.plot(main.move[0] * 1e3, math.degrees(main.move[1]), "r+", ms=10, label="the paper's example")
    ax.set_xlabel("x_f (mm)")
    ax.set_ylabel("theta_f (deg)")
    ax.legend(fontsize=8, frameon=False, loc="lower left")
    ax.set_title(result.source, fontsize=9)
    tight_layout(fig)
    return fig
