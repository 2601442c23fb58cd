"""A diagnosis in sentences and figures: a Markdown report with PNGs (matplotlib, no display)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from taptraj.diagnosis.diagnose import NONE, UNEXPLAINED, Diagnosis
from taptraj.model.sliding import slide_batch
from taptraj.plotting import tight_layout


def figure_paths(report: Path) -> dict[str, Path]:
    """The PNGs written beside ``report`` (``<stem>_profiles.png`` and so on)."""
    return {k: report.with_name(f"{report.stem}_{k}.png") for k in ("profiles", "residuals", "ranking")}


def summary_lines(d: Diagnosis) -> list[str]:
    """The diagnosis in a few sentences (the text output and the report's first section)."""
    loc, g = d.location, d.gap
    out = [f"Experiment {d.experiment}: {d.trials} trials"
           + (f" ({len(d.skipped)} skipped)" if d.skipped else "") + "."]
    chi = ", ".join(f"{k} {v:.2f}" for k, v in loc.chi2.items() if k in ("impact", "sliding"))
    if d.effect == NONE:
        out.append(f"No gap beyond measurement noise and trial-to-trial scatter (reduced chi-square {chi}; "
                   f"threshold {d.settings.chi2_threshold:g}). End-to-end rest-pose error {100 * g.before:.1f}%.")
        return out
    where = "both the impact and the sliding stage" if loc.stage.value == "both" else f"the {loc.stage.value} stage"
    out.append(f"Where: {where} (reduced chi-square {chi}), mostly in {loc.channel.value}"
               + (f", {loc.when.value} in the slide" if loc.when.value != "none" else "") + ".")
    best = d.ranking[0]
    pars = ", ".join(f"{k} = {v:.4g} ± {best.sigma.get(k, math.nan):.2g}" for k, v in best.params.items())
    if d.effect == UNEXPLAINED:
        out.append(f"Which: unexplained. The best candidate, {best.effect} ({pars}), closes only "
                   f"{100 * g.shrink:.0f}% of the held-out gap (needs {100 * d.settings.min_shrink:.0f}%).")
        c = d.combination
        if c is not None:
            cp = ", ".join(f"{k} = {v:.4g}" for k, v in c["params"].items())
            out.append(f"Two effects together, {' + '.join(c['effects'])} ({cp}), close {100 * c['shrink']:.0f}% "
                       f"of the held-out gap ({100 * c['excess_shrink']:.0f}% of its chi-square excess).")
    else:
        out.append(f"Which: {d.effect} ({pars}).")
    pb, pa = g.paper_before, g.paper_after
    rot = (f"; rotation {pb['rotation_pct']:.1f}% -> {pa['rotation_pct']:.1f}%" if pb["rotation_pct"] is not None
           else "")
    out.append(f"How far (held-out): gap {100 * g.before:.1f}% -> {100 * g.after:.1f}% (shrink "
               f"{100 * g.shrink:.0f}%); final translation error {pb['translation_pct']:.1f}% -> "
               f"{pa['translation_pct']:.1f}%{rot}.")
    return out


def write_report(d: Diagnosis, path: Path) -> list[Path]:
    """Write the Markdown report at ``path`` and its figures beside it; returns the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = figure_paths(path)
    _profiles_figure(d, figs["profiles"], plt)
    _residuals_figure(d, figs["residuals"], plt)
    _ranking_figure(d, figs["ranking"], plt)
    g = d.gap
    lines = [f"# Sim-to-real diagnosis: {d.experiment}", "", *summary_lines(d), "",
             "## Where the model misses", "",
             "| stage | reduced chi-square |", "| --- | --- |"]
    lines += [f"| {k} | {v:.3g} |" for k, v in d.location.chi2.items()]
    lines += ["", "Per channel (RMS residual over its expected scatter, 1 = within noise): "
              + ", ".join(f"{k} {v:.2f}" for k, v in d.location.channels.items()) + ".",
              f"Velocity-profile residuals (relative to the initial speed): first half "
              f"{d.location.profile['early']:.3f}, second half {d.location.profile['late']:.3f}.", "",
              f"![velocity profiles]({figs['profiles'].name})", "",
              "## Which effect", "",
              "| effect | parameters | held-out gap | held-out chi-square | training chi-square |",
              "| --- | --- | --- | --- | --- |"]
    for c in d.ranking:
        pars = ", ".join(f"{k} = {v:.4g} ± {c.sigma.get(k, math.nan):.2g}" for k, v in c.params.items())
        hg = f"{100 * c.heldout_gap:.1f}%" if c.heldout_gap is not None else "(screened out)"
        hc = f"{c.heldout_chi2:.0f}" if c.heldout_chi2 is not None else "-"
        lines.append(f"| {c.effect} | {pars} | {hg} | {hc} | {c.train_chi2:.0f} |")
    if d.ranking:
        lines += ["", f"![ranking]({figs['ranking'].name})"]
    lines += ["", "## How far it closes (held-out trials)", "",
              "| | gap | translation | lateral | rotation | final translation error | final rotation error |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for name, gv, ch, pp in (("nominal", g.before, g.channels_before, g.paper_before),
                             ("with the effect", g.after, g.channels_after, g.paper_after)):
        rot = f"{pp['rotation_pct']:.1f}%" if pp["rotation_pct"] is not None else "-"
        lines.append(f"| {name} | {100 * gv:.1f}% | {100 * ch['translation']:.1f}% | {100 * ch['lateral']:.1f}% | "
                     f"{100 * ch['rotation']:.1f}% | {pp['translation_pct']:.1f}% | {rot} |")
    lines += ["", "The gap is the RMS over trials of the rest-pose error (predicted from the tap when there is "
              "one, else from the measured initial twist) in the path frame (along, lateral, rho x rotation), "
              "divided by each trial's displacement size sqrt(d^2 + (rho theta)^2); after: each trial predicted "
              "by the model fitted without it (cross-validation).", "",
              f"![residuals]({figs['residuals'].name})", ""]
    path.write_text("\n".join(lines))
    return [path, *figs.values()]


def _predicted_profiles(d: Diagnosis, model, data):
    from taptraj.diagnosis.residuals import start_twists

    dt = 1e-4
    times = [np.concatenate([np.maximum(x.m.profile_t - x.m.start - dt, 0.0), x.m.profile_t - x.m.start + dt])
             for x in data]
    b = slide_batch(model.slider, start_twists(model, data), [x.m.pose0 for x in data], times, rtol=1e-8)
    out = []
    for j, x in enumerate(data):
        k = len(x.m.profile_t)
        tt = x.m.profile_t - x.m.start
        h = (tt + dt - np.maximum(tt - dt, 0.0))[:, None]
        v = (b.poses[j][k:] - b.poses[j][:k]) / h
        out.append((np.hypot(v[:, 0], v[:, 1]), v[:, 2]))
    return out


def _profiles_figure(d: Diagnosis, path: Path, plt):
    use = [x for x in d.data if len(x.m.profile_t) >= 4][:4]
    fig, axes = plt.subplots(2, max(len(use), 1), figsize=(3.2 * max(len(use), 1), 5), squeeze=False)
    if use:
        nom = _predicted_profiles(d, d.nominal, use)
        fit = _predicted_profiles(d, d.chosen_model, use) if d.chosen_model is not d.nominal else None
        for j, x in enumerate(use):
            t = x.m.profile_t - x.m.start
            for row, (meas, k, label) in enumerate(((x.m.profile_speed, 0, "|v| (m/s)"),
                                                    (x.m.profile_omega, 1, "omega (rad/s)"))):
                ax = axes[row, j]
                ax.plot(t, meas, ".", ms=3, color="k", label="measured")
                ax.plot(t, nom[j][k], "-", color="tab:blue", label="nominal")
                if fit is not None:
                    ax.plot(t, fit[j][k], "--", color="tab:red", label=d.ranking[0].effect)
                ax.set_xlabel("t (s)")
                ax.set_ylabel(label)
                if row == 0:
                    ax.set_title(x.m.trial.id, fontsize=9)
        axes[0, 0].legend(fontsize=7)
    fig.suptitle("Velocity profiles: measured vs predicted from the measured initial twist", fontsize=10)
    tight_layout(fig)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _residuals_figure(d: Diagnosis, path: Path, plt):
    from taptraj.diagnosis.residuals import sizes

    D = sizes(d.nominal, d.data)
    before = d.per_trial["nominal_e2e"] / D[:, None]
    after = d.per_trial.get("chosen_e2e", d.per_trial["nominal_e2e"]) / D[:, None]
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.2))
    for k, name in enumerate(("translation", "lateral", "rotation")):
        ax = axes[k]
        idx = np.arange(len(D))
        ax.bar(idx - 0.2, 100 * before[:, k], 0.4, label="nominal", color="tab:blue")
        ax.bar(idx + 0.2, 100 * after[:, k], 0.4, label="with effect (held out)", color="tab:red")
        ax.axhline(0, color="k", lw=0.5)
        ax.set_title(f"{name} (% of displacement)", fontsize=9)
        ax.set_xlabel("trial")
    axes[0].legend(fontsize=7)
    tight_layout(fig)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _ranking_figure(d: Diagnosis, path: Path, plt):
    cv = [c for c in d.ranking if c.heldout_gap is not None]
    fig, ax = plt.subplots(figsize=(5, 0.5 + 0.45 * (len(cv) + 1)))
    names = ["nominal"] + [c.effect for c in cv]
    vals = [100 * d.gap.before] + [100 * c.heldout_gap for c in cv]
    ax.barh(names[::-1], vals[::-1], color=["tab:red"] * len(cv) + ["tab:blue"])
    ax.set_xlabel("held-out gap (%)")
    tight_layout(fig)
    fig.savefig(path, dpi=90)
    plt.close(fig)
