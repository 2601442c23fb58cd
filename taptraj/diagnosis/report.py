"""A diagnosis in sentences and figures: a Markdown report with PNGs (matplotlib, no display)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from taptraj.diagnosis.result import Diagnosis, Verdict
from taptraj.diagnosis.fit import impact_twists
from taptraj.diagnosis.gap import CHANNELS
from taptraj.model.shapes import com_twist
from taptraj.model.slide_batch import slide_batch
from taptraj.plotting import tight_layout


def figure_paths(report: Path) -> dict[str, Path]:
    """The PNGs written beside ``report`` (``<stem>_profiles.png`` and so on)."""
    return {k: report.with_name(f"{report.stem}_{k}.png") for k in ("profiles", "residuals", "ranking")}


def _p(p: float) -> str:
    return f"p = {p:.2g}" if p >= 1e-4 else "p < 1e-4"


def _params(c) -> str:
    return ", ".join(f"{k} = {v:.4g} ± {c.sigma.get(k, math.nan):.2g}" + (" (at a bound)" if k in c.at_bound else "")
                     for k, v in c.params.items())


def summary_lines(d: Diagnosis) -> list[str]:
    """The diagnosis in a few sentences (the text output and the report's first section)."""
    loc, g = d.location, d.gap
    out = [f"Experiment {d.experiment}: {d.trials} trials"
           + (f" ({len(d.skipped)} skipped)" if d.skipped else "")
           + f"; camera noise {1e3 * d.noise[0]:.3g} mm, {math.degrees(d.noise[2]):.3g} deg (from the data)."]
    tests = ", ".join(f"{k} {t.reduced:.2f} ({_p(t.p_value)})" for k, t in loc.tests.items())
    if d.verdict is Verdict.NONE:
        out.append(f"No gap beyond what this experiment's noise and scatter explain (statistic over its "
                   f"bootstrap null: {tests}; false-alarm rate {d.settings.alpha:g}). "
                   f"End-to-end rest-pose error {100 * g.before:.1f}%.")
        if d.resolution:
            out.append("Smallest shifts from the nominal it resolves: " + ", ".join(
                f"{e}.{k} {v:.2g}" for e, ps in d.resolution.items() for k, v in ps.items()) + ".")
        out += [f"Note: {n}." for n in d.notes]
        return out
    where = "both the impact and the sliding stage" if loc.stage.value == "both" else f"the {loc.stage.value} stage"
    ch = "no single channel (mixed)" if loc.channel.value == "mixed" else loc.channel.value
    out.append(f"Where: {where} (statistic over its bootstrap null: {tests}), mostly in {ch}"
               + (f", {loc.when.value} in the slide" if loc.when.value != "none" else "") + ".")
    if d.verdict is Verdict.UNEXPLAINED:
        if d.ranking:
            best = d.ranking[0]
            out.append(f"Which: unexplained. The best candidate, {best.effect} ({_params(best)}), removes "
                       f"{100 * best.excess_shrink:.0f}% of the held-out chi-square's excess and leaves a "
                       f"significant residual" + (f" ({_p(d.residual_p)})" if d.residual_p is not None else "")
                       + "; no pair explains it either.")
        else:
            out.append("Which: unexplained (no catalogue effect acts on this stage).")
    else:
        c = d.chosen
        out.append(f"Which: {d.effect} ({_params(c)}); held-out chi-square excess removed "
                   f"{100 * c.excess_shrink:.0f}%, residual {_p(d.residual_p)}.")
    if d.verdict is not Verdict.UNEXPLAINED:
        pb, pa = g.paper_before, g.paper_after
        rot = (f"; rotation {pb['rotation_pct']:.1f}% -> {pa['rotation_pct']:.1f}%"
               if pb["rotation_pct"] is not None and pa["rotation_pct"] is not None else "")
        out.append(f"How far (held-out): gap {100 * g.before:.1f}% -> {100 * g.after:.1f}% (shrink "
                   f"{100 * g.shrink:.0f}%); final translation error {pb['translation_pct']:.1f}% -> "
                   f"{pa['translation_pct']:.1f}%{rot}.")
    out += [f"Note: {n}." for n in d.notes]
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
             "| stage | statistic | null mean | statistic / null mean | p-value (Holm) |",
             "| --- | --- | --- | --- | --- |"]
    lines += [f"| {k} | {t.statistic:.4g} | {t.null_mean:.4g} | {t.reduced:.3g} | {t.p_value:.3g} |"
              for k, t in d.location.tests.items()]
    lines += ["", f"The nulls come from {d.settings.replicates} experiments simulated from the fitted nominal "
              "model with this experiment's taps, sample times, noise and scatter.", "",
              "Per channel (mean whitened squared residual minus 1; 0 = within noise): "
              + ", ".join(f"{k} {v:.2f}" for k, v in d.location.channels.items()) + ".",
              f"Sliding residual excess: first half of the slides {d.location.profile['early']:.3f}, second half "
              f"{d.location.profile['late']:.3f}.", "",
              f"![velocity profiles]({figs['profiles'].name})", "",
              "## Which effect", "",
              "| effect | parameters | chi-square decrease (p, Holm) | held-out decrease | excess shrink | "
              "held-out gap |", "| --- | --- | --- | --- | --- | --- |"]
    for c in d.ranking + ([d.combination] if d.combination is not None else []):
        lines.append(f"| {c.effect} | {_params(c)} | {c.improvement:.1f} ({c.p_holm:.2g}) | "
                     f"{c.heldout_improvement:.1f} | {100 * c.excess_shrink:.0f}% | {100 * c.heldout_gap:.1f}% |")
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
              "with the parameters fitted without its fold (cross-validation).", "",
              f"![residuals]({figs['residuals'].name})", ""]
    path.write_text("\n".join(lines))
    return [path, *figs.values()]


def predicted_profiles(model, recs, rho: float, times: list[np.ndarray]):
    """Per trial the poses (k, 3) at ``times`` (s from the start) and the speed (m/s) and spin
    (rad/s) there, predicted from the tap (tapped) or the measured start twist (untapped)."""
    dt = 1e-4
    imp = impact_twists(model, recs, rho)
    tw, p0, tt = [], [], []
    for j, r in enumerate(recs):
        v, pose0 = (imp[j], r.pose0) if r.tapped else (r.guess[:3], r.guess[4:7])
        tw.append(com_twist([v[0], v[1], v[2] / rho], pose0[2], model.slider.body.com))
        p0.append(pose0)
        t = np.asarray(times[j], float)
        tt.append(np.concatenate([t, np.maximum(t - dt, 0.0), t + dt]))
    b = slide_batch(model.slider, np.array(tw), np.array(p0), tt, rtol=1e-7)
    out = []
    for j, t in enumerate(times):
        k = len(t)
        p = b.poses[j]
        h = (t + dt - np.maximum(t - dt, 0.0))[:, None]
        v = (p[2 * k:] - p[k:2 * k]) / h
        out.append((p[:k], np.hypot(v[:, 0], v[:, 1]), v[:, 2]))
    return out


def _profiles_figure(d: Diagnosis, path: Path, plt):
    use = [r for r in d.records if len(r.m.profile_t) >= 4][:4]
    fig, axes = plt.subplots(2, max(len(use), 1), figsize=(3.2 * max(len(use), 1), 5.4), squeeze=False)
    if use:
        times = [r.m.profile_t - r.m.start for r in use]
        nom = predicted_profiles(d.nominal, use, d.setup.rho, times)
        fit = predicted_profiles(d.chosen_model, use, d.setup.rho, times) if d.chosen is not None else None
        for j, r in enumerate(use):
            t = times[j]
            for row, (meas, k, label) in enumerate(((r.m.profile_speed, 1, "|v| (m/s)"),
                                                    (r.m.profile_omega, 2, "omega (rad/s)"))):
                ax = axes[row, j]
                ax.plot(t, meas, ".", ms=3, color="k", label="measured")
                ax.plot(t, nom[j][k], "-", color="tab:blue", label="nominal")
                if fit is not None and np.max(np.abs(fit[j][k] - nom[j][k])) > 1e-9:
                    ax.plot(t, fit[j][k], "--", color="tab:red", label=d.effect)
                ax.set_xlabel("t from the start (s)")
                ax.set_ylabel(label)
                if row == 0:
                    ax.set_title(r.trial.id, fontsize=9)
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle("Velocity profiles: measured vs predicted from the tap (or the measured start)", fontsize=10)
    tight_layout(fig)
    fig.subplots_adjust(bottom=0.16)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _residuals_figure(d: Diagnosis, path: Path, plt):
    from taptraj.diagnosis.gap import sizes

    e = d.per_trial["directions"]
    D = np.maximum(sizes(d.records, e, d.setup.rho), 1e-12)
    before = d.per_trial["nominal_e2e"] / D[:, None]
    after = d.per_trial.get("chosen_e2e")
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.6))
    idx = np.arange(len(D))
    for k, name in enumerate(CHANNELS):
        ax = axes[k]
        ax.bar(idx - 0.2, 100 * before[:, k], 0.4, label="nominal", color="tab:blue")
        if after is not None:
            ax.bar(idx + 0.2, 100 * after[:, k] / D, 0.4, label="with the effect (held out)", color="tab:red")
        ax.axhline(0, color="k", lw=0.5)
        ax.set_title(f"{name} residual of the rest pose", fontsize=9)
        ax.set_xlabel("trial (index)")
        ax.set_ylabel("residual (% of the displacement)")
        step = max(1, int(math.ceil(len(D) / 10)))
        ax.set_xticks(idx[::step])
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=8, frameon=False)
    tight_layout(fig)
    fig.subplots_adjust(bottom=0.25)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _ranking_figure(d: Diagnosis, path: Path, plt):
    cands = d.ranking + ([d.combination] if d.combination is not None else [])
    fig, ax = plt.subplots(figsize=(5.5, 0.6 + 0.45 * max(len(cands), 1)))
    names = [c.effect for c in cands]
    vals = [100 * c.excess_shrink for c in cands]
    ax.barh(names[::-1], vals[::-1], color="tab:red")
    ax.axvline(100 * d.settings.min_shrink, color="k", lw=0.8, ls="--")
    ax.set_xlabel("held-out chi-square excess removed (%)")
    tight_layout(fig)
    fig.savefig(path, dpi=90)
    plt.close(fig)
