"""The diagnosis: where the nominal model misses the measured trials, which effect causes it, how
far adding that effect closes the gap on held-out trials, each calibrated on the experiment itself.

Steps (the fit: :mod:`taptraj.diagnosis.fit`; the statistics: :mod:`taptraj.diagnosis.statistics`;
the documented gap: :mod:`taptraj.diagnosis.gap`):

1. **Fit** every trial's whole motion under the nominal model with free twists (per-trial twist,
   friction factor, onset delay or start pose), with the camera noise estimated from the data.
2. **Where.** The sliding statistic (what remains with the twists free) and the impact statistic
   (fitted twists against the impact's predictions, with the fit's covariance) are compared
   with their null distributions from a parametric bootstrap of this experiment; a stage has a
   gap when its Holm-adjusted p-value is below ``alpha``: ``impact``, ``sliding``, ``both`` or
   ``none``. The channel is the one with the largest residual excess (whitened, over its noise
   expectation) by a margin of ``CHANNEL_MARGIN``, else ``mixed``; ``when`` compares the excess
   in the first and second half of the slides.
3. **Which.** Every catalogue effect is screened by its score test, one Gauss-Newton step from
   the nominal fit (impact prior on), its decrease read against ``unit * chi2_k`` (``unit`` the
   nominal fit's residual per degree of freedom); the best ``screen`` are fitted jointly with
   all nuisance. An effect is a candidate when its chi-square decrease is
   significant (Holm over the fitted candidates, at that scale) and it improves the held-out
   chi-square (leave-fold-out). The best candidate by held-out chi-square is chosen if what it
   leaves is within the null (p >= ``alpha``) or it removes at least ``min_shrink`` of the
   held-out chi-square's excess; when it leaves a significant residual, the best pairs are
   fitted and cross-validated, and a pair is chosen when it beats the single on held-out trials
   significantly and its excess shrink is positive. The choice is **named** only if it closes
   at least ``name_shrink`` (0.3) of the documented gap on held-out trials (``min_shrink`` with
   a parameter at a bound). Else ``unexplained``, in the located stage. Its sigmas:
   :func:`taptraj.diagnosis.statistics.sigma_of` (Gauss-Newton, or the trial-clustered
   sandwich, whichever is wider).
4. **How far.** The documented gap scalar (:mod:`taptraj.diagnosis.gap`) before (nominal) and
   after (each trial predicted with the parameters fitted without its fold);
   ``shrink = 1 - after / before``, and the held-out chi-square's ``excess_shrink``.

Parallel runs (``workers``) split the bootstrap and the fits over processes; every replicate's
seed and the folds come from ``seed`` alone, so the result does not depend on the worker count.
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace

import numpy as np

from taptraj.diagnosis.experiment import MIN_TRIALS, Experiment
from taptraj.diagnosis.fit import Fit, Setup, effect_parameters, fit, record, score, with_effects
from taptraj.diagnosis.gap import CHANNELS, GapMeasure, counted, directions, end_to_end, measure_gap, path_frame
from taptraj.diagnosis.measure import measure, pose_noise
from taptraj.diagnosis.result import (
    Candidate,
    Channel,
    DiagnoseSettings,
    Diagnosis,
    Gap,
    Location,
    StageTest,
    Verdict,
    When,
)
from taptraj.diagnosis.statistics import (
    Calibration,
    bootstrap_one,
    calibrate,
    folds,
    heldout,
    holm,
    impact_discrepancy,
    p_improvement,
    sigma_of,
    stage_statistics,
)
from taptraj.errors import ConfigError
from taptraj.model.effects import CATALOGUE, Stage

#: a channel is named when its residual excess is this many times the next one's
CHANNEL_MARGIN = 1.5
#: a parameter within this fraction of its range from a bound is flagged as at the bound
AT_BOUND = 0.01


# --------------------------------------------------------------------------- parallel work
_STATE: dict = {}


def _init(setup, nominal_fit, prior_fit):
    _STATE.update(setup=setup, nominal_fit=nominal_fit, prior_fit=prior_fit)


def _task(args):
    kind, arg = args
    if kind == "bootstrap":
        return bootstrap_one(_STATE["setup"], _STATE["nominal_fit"], arg)
    names, psi0, B0 = (*arg, None)[:3]
    base = _STATE["prior_fit"]
    # a fit from the nominal starts where the prior fit ended and its score test was taken:
    # their Jacobians serve its first iteration
    first = dict(jacobians=base.A, psi_jacobians=B0) if B0 is not None and psi0 is None else {}
    return fit(_STATE["setup"], names, prior=True, psi0=psi0, phis0=base.phis, **first)


def _run(tasks, workers, state, progress=None):
    out = []
    if workers <= 1 or len(tasks) <= 1:
        _init(*state)
        for t in tasks:
            out.append(_task(t))
            if progress:
                progress()
        return out
    with ProcessPoolExecutor(max_workers=workers, initializer=_init, initargs=state) as pool:
        for r in pool.map(_task, tasks):
            out.append(r)
            if progress:
                progress()
    return out


# --------------------------------------------------------------------------- pieces
def _acts_on(name: str) -> set:
    st = CATALOGUE[name].stage
    return {Stage.IMPACT, Stage.SLIDING} if st is Stage.BODY else {st}


def _located(gap_impact: bool, gap_sliding: bool) -> Stage:
    return {(True, True): Stage.BOTH, (True, False): Stage.IMPACT, (False, True): Stage.SLIDING,
            (False, False): Stage.NONE}[(gap_impact, gap_sliding)]


def _channel(excess: dict) -> Channel:
    ranked = sorted(excess.items(), key=lambda kv: -kv[1])
    (top, a), (_, b) = ranked[0], ranked[1]
    if a <= 0:
        return Channel.MIXED
    return Channel(top) if a >= CHANNEL_MARGIN * max(b, 0.0) else Channel.MIXED


def _sliding_excess(setup: Setup, f: Fit, e: np.ndarray):
    """Per channel the mean whitened squared pose residual minus 1 over the moving part of the
    slides, and the same in their first and second half."""
    z2 = {c: [] for c in CHANNELS}
    early, late = [], []
    for j, rec in enumerate(setup.recs):
        n = len(rec.tau)
        r = f.r[j][:3 * n].reshape(n, 3)
        s = setup.sigma
        d = path_frame(r * s, e[j], 1.0)  # (along, lateral) in m, theta in rad
        z = np.column_stack([d[:, 0] / s[0], d[:, 1] / s[0], d[:, 2] / s[2]])
        stop = max(rec.m.stop_time - rec.m.start, 1e-9)
        moving = (rec.tau >= 0) & (rec.tau <= stop)
        if not np.any(moving):
            continue
        for k, c in enumerate(CHANNELS):
            z2[c].extend(z[moving, k] ** 2)
        q = np.sum(z[moving] ** 2, axis=1) / 3
        half = rec.tau[moving] < stop / 2
        early.extend(q[half])
        late.extend(q[~half])
    out = {c: float(np.mean(v) - 1.0) if v else 0.0 for c, v in z2.items()}
    prof = {"early": float(np.mean(early) - 1.0) if early else 0.0,
            "late": float(np.mean(late) - 1.0) if late else 0.0}
    return out, prof


def _impact_excess(setup: Setup, f: Fit, e: np.ndarray) -> dict:
    z = impact_discrepancy(f, setup)
    out = {c: 0.0 for c in CHANNELS}
    rows = [j for j, rec in enumerate(setup.recs) if rec.tapped]
    if not rows:
        return out
    zz = np.array([path_frame(np.array([z[j, 0], z[j, 1], z[j, 2]]), e[j], 1.0) for j in rows])
    for k, c in enumerate(CHANNELS):
        out[c] = float(np.mean(zz[:, k] ** 2) - 1.0)
    return out


#: the resolution of an effect: the parameter shift that a test at alpha = 0.01 detects with
#: 50% power, in standard errors (the normal quantile of 1 - 0.01 / 2)
RESOLUTION_Z = 2.576


def _screen(setup: Setup, prior_fit: Fit, names: list[str], scale: float):
    """Each effect's chi-square decrease predicted by one Gauss-Newton step from the nominal,
    and its resolution there (per parameter, in its unit)."""
    out, res, jac = {}, {}, {}
    for n in names:
        sc = score(setup, prior_fit, (n,))
        out[n], jac[n] = sc.decrease, sc.B
        res[n] = {p.name: float(RESOLUTION_Z * sd * np.sqrt(scale))
                  for p, sd in zip(CATALOGUE[n].parameters(setup.nominal), sc.sd)}
    return out, res, jac


def _candidate(names, f: Fit, w: "_Work") -> Candidate:
    """Effects ``names`` fitted as ``f``: cross-validated, their sigmas, bounds and held-out gap."""
    setup, cal, e, use = w.setup, w.cal, w.e, w.use
    parts = folds(len(setup.recs), w.settings.folds, w.settings.seed)
    nominal_heldout = w.prior_fit.chi2_trials
    excess0 = float(np.sum(nominal_heldout)) - cal.total.mean
    lo, hi, _ = effect_parameters(names, setup.nominal)
    ho = heldout(f, parts, lo, hi)
    pnames = [p.name if len(names) == 1 else f"{n}.{p.name}" for n in names
              for p in CATALOGUE[n].parameters(setup.nominal)]
    sd = sigma_of(f, f.cost / max(f.dof, 1))
    span = hi - lo
    bound = [pn for pn, v, a, b, s in zip(pnames, f.psi, lo, hi, span) if min(v - a, b - v) <= AT_BOUND * s]
    improvement = float(np.sum(nominal_heldout)) - ho.chi2
    # the held-out documented gap: each fold's trials with the parameters fitted without them
    errs = np.zeros((len(setup.recs), 3))
    for i, idx in enumerate(parts):
        m = with_effects(setup.nominal, names, ho.psi[i])
        errs[idx] = end_to_end(m, [setup.recs[j] for j in idx], e[idx], setup.rho)
    after = measure_gap(errs, setup.recs, e, setup.rho, use)
    stages = set().union(*(_acts_on(n) for n in names))
    stage = Stage.BOTH if stages == {Stage.IMPACT, Stage.SLIDING} else next(iter(stages))
    c = Candidate(tuple(names), stage, dict(zip(pnames, map(float, f.psi))), dict(zip(pnames, map(float, sd))),
                  bound, f.cost, 0.0, 1.0, ho.chi2, improvement, improvement / excess0 if excess0 > 0 else 0.0,
                  after.scalar, after.channels, after.paper(), all(CATALOGUE[n].scaling_law for n in names),
                  fit=f, heldout_psi=ho.psi, fold_of=ho.fold_of, heldout_errors=errs)
    return c


# --------------------------------------------------------------------------- the diagnosis
@dataclass
class _Work:
    """What the steps of one diagnosis share (filled in step by step)."""

    exp: Experiment
    settings: DiagnoseSettings
    setup: Setup
    notes: list
    tick: object
    nominal_fit: Fit = None
    prior_fit: Fit = None
    state: tuple = ()
    cal: Calibration = None
    observed: object = None
    names: list = field(default_factory=list)
    unit: float = 1.0
    screened: dict = field(default_factory=dict)
    resolution: dict = field(default_factory=dict)
    score_jacobians: dict = field(default_factory=dict)
    gap_imp: bool = False
    gap_sl: bool = False
    e: np.ndarray = None
    use: np.ndarray = None
    e2e0: np.ndarray = None
    before: GapMeasure = None
    location: Location = None

    @property
    def tapped(self) -> bool:
        return any(r.tapped for r in self.setup.recs)


def diagnose(exp: Experiment, settings: DiagnoseSettings = DiagnoseSettings(), progress=None) -> Diagnosis:
    """Diagnose ``exp`` (see the module notes). ``progress(n_done, n_total, what)`` is called as it works."""
    t_start = time.perf_counter()
    say = progress or (lambda *a: None)
    done = [1]

    def tick(total, what):
        def f():
            done[0] += 1
            say(done[0], total, what)
        return f

    w = _prepare(exp, settings, tick)
    _fit_and_calibrate(w, say)
    _locate(w)
    n, recs = len(w.setup.recs), w.setup.recs
    per_trial = {"nominal_e2e": w.e2e0, "directions": w.e, "counted": w.use}
    common = dict(noise=w.setup.sigma, notes=w.notes, setup=w.setup, nominal_fit=w.nominal_fit,
                  per_trial=per_trial, calibration=w.cal, resolution=w.resolution)
    before = w.before
    if w.location.stage is Stage.NONE:
        gap = Gap(before.scalar, before.scalar, 0.0, before.channels, before.channels, before.paper(),
                  before.paper(), 0.0, int(np.sum(w.use)))
        return Diagnosis(exp.name, n, list(exp.skipped), w.location, Verdict.NONE, [], gap, settings,
                         time.perf_counter() - t_start, **common)
    ranking = _candidates(w)
    chosen, combination, residual_p = _choose(w, ranking)
    chosen, combination = _named(w, chosen, combination)
    shown = chosen if chosen is not None else (ranking[0] if ranking else None)
    if shown is not None and shown.at_bound:
        w.notes.append(f"{shown.effect}: {', '.join(shown.at_bound)} at a bound of its range")
    rho = w.setup.rho
    after = measure_gap(shown.heldout_errors, recs, w.e, rho, w.use) if chosen is not None else before
    shrink = 1 - after.scalar / before.scalar if before.scalar > 0 and chosen is not None else 0.0
    gap = Gap(before.scalar, after.scalar, shrink, before.channels, after.channels, before.paper(), after.paper(),
              chosen.excess_shrink if chosen is not None else 0.0, int(np.sum(w.use)))
    if chosen is not None:
        per_trial["chosen_e2e"] = chosen.heldout_errors
    verdict = Verdict.NAMED if chosen is not None else Verdict.UNEXPLAINED
    return Diagnosis(exp.name, n, list(exp.skipped), w.location, verdict, ranking, gap, settings,
                     time.perf_counter() - t_start, effects=chosen.effects if chosen is not None else (),
                     residual_p=residual_p, combination=combination, chosen=chosen, **common)


def _prepare(exp: Experiment, settings: DiagnoseSettings, tick) -> _Work:
    """Step 0: the camera noise, each trial measured and recorded for the fit."""
    if len(exp.trials) < MIN_TRIALS:
        raise ConfigError(f"{exp.path}: {len(exp.trials)} trial(s), need at least {MIN_TRIALS}")
    rho = exp.model.slider.rho
    sigma = pose_noise(exp.trials, rho)
    ms = [measure(tr, rho, sigma=sigma) for tr in exp.trials]
    recs = [record(m, rho) for m in ms]
    notes = []
    still = [m.trial.id for m in ms if not m.at_rest]
    if still:
        notes.append(f"still moving at the last sample (fitted without a rest pose): {', '.join(still)}")
    return _Work(exp, settings, Setup(recs, exp.model, sigma, rho, settings.priors), notes, tick)


def _fit_and_calibrate(w: _Work, say) -> None:
    """Step 1: the nominal fits (twists free, and with the impact prior) and the bootstrap."""
    st, setup, nominal = w.settings, w.setup, w.setup.nominal
    w.nominal_fit = fit(setup)
    say(1, 3, "nominal fit")
    w.observed = stage_statistics(w.nominal_fit, setup)
    w.prior_fit = fit(setup, prior=True, phis0=w.nominal_fit.phis) if w.tapped else w.nominal_fit
    w.names = [k for k, ef in CATALOGUE.items() if not ef.needs_striker or nominal.striker is not None]
    w.state = (setup, w.nominal_fit, w.prior_fit)
    seeds = [st.seed * 100_003 + i for i in range(st.replicates)]
    samples = _run([("bootstrap", s) for s in seeds], st.workers, w.state, w.tick(st.replicates + 1, "bootstrap"))
    w.cal = calibrate(samples)


def _locate(w: _Work) -> None:
    """Step 2, where: the stage tests, the score tests, the stage, channel and timing, the
    documented gap before."""
    st, setup, cal, obs = w.settings, w.setup, w.cal, w.observed
    nominal, tapped, recs, rho = setup.nominal, w.tapped, setup.recs, setup.rho
    p_raw = {"sliding": cal.sliding.p_value(obs.sliding)}
    if tapped:
        p_raw["impact"] = cal.impact.p_value(obs.impact)
    p_adj = dict(zip(p_raw, holm(list(p_raw.values()))))
    tests = {"sliding": _test(obs.sliding, cal.sliding, p_adj["sliding"])}
    if tapped:
        tests = {"impact": _test(obs.impact, cal.impact, p_adj["impact"]), **tests}
    # the scale the fits' chi-square decreases are read at: the nominal's residual per degree of
    # freedom (the F-test's denominator: a noise estimate off by a factor cancels; an effect
    # inflates it, which errs towards no gap)
    w.unit = unit = max(w.prior_fit.cost / max(w.prior_fit.dof, 1), 1e-12)
    names = w.names
    w.screened, w.resolution, w.score_jacobians = _screen(setup, w.prior_fit, names, unit)
    # each effect's score test (its one-step decrease ~ unit chi2_k without a gap), Holm
    # over the effects: a gap the stage statistics (sums over every pose) dilute shows here
    k_of = {k: len(CATALOGUE[k].parameters(nominal)) for k in names}
    p_score = dict(zip(names, holm([p_improvement(w.screened[k], k_of[k], unit) for k in names])))
    hits = [k for k in names if p_score[k] < st.alpha]
    w.gap_imp = tapped and (p_adj["impact"] < st.alpha or any(CATALOGUE[k].stage is Stage.IMPACT for k in hits))
    # a sliding effect's score with the impact prior on may be an impact effect's shadow: the
    # sliding stage is what it scores with the twists free
    free = {k: p_improvement(score(setup, w.nominal_fit, (k,)).decrease, k_of[k], unit) * len(names)
            for k in hits if CATALOGUE[k].stage is not Stage.IMPACT} if tapped else {}
    w.gap_sl = p_adj["sliding"] < st.alpha or any(
        CATALOGUE[k].stage is not Stage.IMPACT and free.get(k, p_score[k]) < st.alpha for k in hits)
    if hits and not (p_adj["sliding"] < st.alpha or (tapped and p_adj["impact"] < st.alpha)):
        w.notes.append("the gap shows in the score test of " + ", ".join(
            f"{k} (p = {p_score[k]:.2g})" for k in sorted(hits, key=p_score.get)))
    stage = _located(w.gap_imp, w.gap_sl)
    w.e = e = directions(recs, w.nominal_fit.phis)
    w.use = use = counted(recs, e, rho, setup.sigma)
    small = [r.trial.id for r, u in zip(recs, use) if not u]
    if small:
        w.notes.append(f"moved less than the noise allows to measure (fitted, left out of the gap scalar): "
                       f"{', '.join(small)}")
    w.e2e0 = end_to_end(nominal, recs, e, rho)
    w.before = measure_gap(w.e2e0, recs, e, rho, use)
    sl_ex, prof = _sliding_excess(setup, w.nominal_fit, e)
    im_ex = _impact_excess(setup, w.nominal_fit, e) if tapped else {c: 0.0 for c in CHANNELS}
    channels = {c: max(sl_ex[c] if w.gap_sl else -np.inf, im_ex[c] if w.gap_imp else -np.inf) for c in CHANNELS}
    channel, when = Channel.NONE, When.NONE
    if stage is not Stage.NONE:
        channel = _channel(channels)
        if w.gap_sl:
            a, b = prof["early"], prof["late"]
            when = When.EARLY if a > CHANNEL_MARGIN * b else When.LATE if b > CHANNEL_MARGIN * a else When.THROUGHOUT
    w.location = Location(stage, channel, when, tests,
                          {c: (v if np.isfinite(v) else 0.0) for c, v in channels.items()}, prof)


def _candidates(w: _Work) -> list[Candidate]:
    """Step 3a, which: the best screened effects fitted jointly, cross-validated, tested; ranked
    by held-out chi-square."""
    # every effect can make either gap (a sliding law fitted wrongly biases the twists: an
    # impact gap; an impact effect is invisible with the twists free): all were screened
    st = w.settings
    top = sorted(w.names, key=lambda k: -w.screened[k])[: st.screen]
    total = 1 + st.replicates + len(top)
    fits = _run([("fit", ((k,), None, w.score_jacobians[k])) for k in top], st.workers, w.state,
                w.tick(total, "fitting"))
    cands = []
    for k, f in zip(top, fits):
        c = _candidate((k,), f, w)
        c.improvement = w.prior_fit.cost - f.cost
        c.p_value = p_improvement(c.improvement, len(f.psi), w.unit)
        cands.append(c)
    for c, p in zip(cands, holm([c.p_value for c in cands])):
        c.p_holm = p
    return sorted(cands, key=lambda c: c.heldout_chi2)


def _choose(w: _Work, ranking: list[Candidate]):
    """Step 3b: the best significant candidate, or a pair where it leaves a significant residual
    (or the impact stage's gap); ``(chosen, combination, residual_p)``."""
    st, cal, setup, notes = w.settings, w.cal, w.setup, w.notes
    good = [c for c in ranking if c.p_holm < st.alpha and c.heldout_improvement > 0]
    chosen, combination, residual_p = None, None, None
    if good:
        best = good[0]
        residual_p = cal.total.p_value(best.fit.cost, len(best.fit.psi))
        # a sliding effect with the impact stage's gap left: is that gap the effect's shadow
        # (twists fitted under a wrong law) or a second effect?
        p_imp = _impact_left(best, setup, cal) if w.gap_imp and best.stage is Stage.SLIDING else 1.0
        if residual_p >= st.alpha and p_imp >= st.alpha:
            chosen = best
        else:
            others = good[1:] or ranking[1:]
            if p_imp < st.alpha:
                imp = [k for k in w.names if CATALOGUE[k].stage is Stage.IMPACT]
                fitted = {c.effect: c for c in ranking}
                others = [fitted[k] if k in fitted else k for k in sorted(imp, key=lambda k: -w.screened[k])]
            pair = _best_pair(best, others, w)
            if pair is not None:
                combination = pair
                residual_p = cal.total.p_value(pair.fit.cost, len(pair.fit.psi))
                chosen = pair
            elif best.excess_shrink >= st.min_shrink and p_imp >= st.alpha:
                chosen = best
                notes.append(f"{best.effect} leaves a significant residual (p = {residual_p:.2g}) but removes "
                             f"{100 * best.excess_shrink:.0f}% of the held-out chi-square's excess")
        if chosen is best and w.gap_imp and best.stage is Stage.SLIDING:
            w.location.stage = Stage.SLIDING
            notes.append(f"the impact stage's gap goes with {best.effect} (the impact statistic under it: "
                         f"p = {p_imp:.2g})")
    elif ranking:
        residual_p = cal.total.p_value(ranking[0].fit.cost, len(ranking[0].fit.psi))
    return chosen, combination, residual_p


def _named(w: _Work, chosen, combination):
    """Step 4, how far: the choice is named only if it closes at least ``name_shrink`` of the
    documented gap on held-out trials; ``(chosen, combination)``, both None if not named."""
    st, before, notes = w.settings, w.before, w.notes
    if chosen is not None and before.scalar > 0:
        # a fit that closes less explains little of the gap (a camera's scale error is partly
        # absorbed by a restitution), and one pinned at a bound of its range (the optimum lies
        # outside the catalogue's range) is named only if it closes most of it
        sh = 1 - chosen.heldout_gap / before.scalar
        if sh < st.name_shrink or (chosen.at_bound and sh < st.min_shrink):
            why = (f"with {', '.join(chosen.at_bound)} at a bound" if sh >= st.name_shrink else
                   "which widens it" if sh <= 0 else f"below {st.name_shrink:g}")
            notes.append(f"{chosen.effect} lowers the chi-square but is not named: held-out gap shrink "
                         f"{sh:.2f}, {why}")
            chosen, combination = None, None
            w.location.stage = _located(w.gap_imp, w.gap_sl)
            notes[:] = [n for n in notes if not n.startswith("the impact stage's gap goes with")]
    if chosen is not None and chosen.stage is Stage.BOTH and w.location.stage is Stage.IMPACT:
        w.location.stage = Stage.BOTH  # a body effect acts on both, though the slides alone did not show it
    return chosen, combination


def _test(stat: float, null, p: float) -> StageTest:
    return StageTest(float(stat), float(null.mean), float(null.scale), float(p))


def _impact_left(c: Candidate, setup: Setup, cal: Calibration) -> float:
    """The impact statistic's p-value (x2: the twists refitted) under candidate ``c``'s model."""
    under = replace(setup, nominal=c.fit.model)
    return min(1.0, 2 * cal.impact.p_value(stage_statistics(fit(under, phis0=c.fit.phis), under).impact))


def _best_pair(best: Candidate, others: list, w: "_Work") -> Candidate | None:
    """The best single with each of the next candidates (up to two; a candidate or an effect's
    name, started at its nominal): fitted, cross-validated; a pair counts when its decrease over
    the single is significant, it beats the single on held-out trials and its excess shrink is
    positive."""
    setup, settings = w.setup, w.settings
    tasks = []
    for o in others[:2]:
        if isinstance(o, str):
            _, _, nom = effect_parameters((o,), setup.nominal)
            o_names, o_psi = (o,), nom
        else:
            o_names, o_psi = o.effects, o.fit.psi
        tasks.append(("fit", (best.effects + o_names, np.concatenate([best.fit.psi, o_psi]))))
    if not tasks:
        return None
    fits = _run(tasks, settings.workers, w.state)
    out = None
    for (_, (names, _)), f in zip(tasks, fits):
        c = _candidate(names, f, w)
        c.improvement = w.prior_fit.cost - f.cost
        c.p_value = p_improvement(best.fit.cost - f.cost, len(f.psi) - len(best.fit.psi), w.unit)
        c.p_holm = min(1.0, c.p_value * len(tasks))
        if (c.p_holm < settings.alpha and c.heldout_chi2 < best.heldout_chi2 and c.excess_shrink > 0
                and (out is None or c.heldout_chi2 < out.heldout_chi2)):
            out = c
    return out


__all__ = ["diagnose", "DiagnoseSettings", "Diagnosis", "Candidate", "Gap", "Location", "StageTest", "Channel",
           "When", "Verdict"]
