"""The diagnosis: where the nominal model misses the measured trials, which effect causes it, how
far adding that effect closes the gap on held-out trials.

Steps (notation and residuals in :mod:`taptraj.diagnosis.residuals`):

1. **Measure** every trial from its poses (:mod:`taptraj.diagnosis.measure`).
2. **Where.** The nominal model's whitened residuals give a reduced chi-square per stage
   (``chi2 / dof``, about 1 when the model is right up to measurement noise and mu scatter;
   the worst ``TRIM`` = 10% of the trials are left out so that a few badly measured trials do
   not make a gap on their own).
   A stage has a gap when it exceeds ``chi2_threshold``: ``impact``, ``sliding``, ``both`` or
   ``none``. The channel is the largest of the stage's RMS residuals along the path
   (``translation``), across it (``lateral``) and in rotation (``rotation``, times rho); ``when``
   compares the velocity-profile residuals of the first and second half of the slides.
3. **Which.** Every catalogue effect acting on a stage with a gap is fitted to all trials
   (bounded least squares on the whitened residuals; uncertainty from the curvature, scaled
   by the fit's reduced chi-square); the ``screen`` best by a BIC-like score (chi2 + k ln n) are
   then cross-validated: ``folds`` folds (assigned by ``seed``), each fitted on the other folds
   and predicting its own trials. The effect with the smallest held-out chi-square (plus the
   same penalty per parameter) is named if it closes at least ``min_shrink`` of the held-out
   gap (the documented scalar below) or of the held-out chi-square's excess over its degrees of
   freedom (the part not explained by noise; this catches effects whose gap is near the
   noise floor), else the outcome is ``unexplained``; no gap is ``none``. An ``unexplained``
   outcome also cross-validates two effects together (the best of each stage when both stages
   have a gap, else the best two) and reports them as ``combination``: more than one thing can
   be wrong, but the outcome stays a single-effect verdict.
4. **How far.** The documented scalar ``gap``: the RMS over trials of the end-to-end rest-pose
   error (predicted from the tap when there is one, else from the measured twist) in the path
   frame, each divided by that trial's displacement size ``sqrt(d^2 + (rho theta)^2)``. Before:
   the nominal model. After: each trial predicted by the model fitted without it.
   ``shrink = 1 - after / before``. Also per channel, and in the paper's terms: the mean
   absolute final translation error (% of the measured translation) and rotation error (% of
   the measured rotation, over trials that turned at least ``MIN_ROTATION``).

Parallel runs (``workers``) split the fits over processes; every fit is deterministic and the
folds come from ``seed`` alone, so the result does not depend on the worker count.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
from scipy.optimize import least_squares

from taptraj.diagnosis.experiment import MIN_TRIALS, Experiment
from taptraj.diagnosis.measure import Measurement, measure
from taptraj.diagnosis.residuals import (
    TrialData,
    end_to_end,
    impact_residuals,
    path_frame,
    prepare,
    sizes,
    sliding_residuals,
    start_twists,
)
from taptraj.errors import ConfigError, TaptrajError
from taptraj.model.effects import CATALOGUE, Effect, Model, Stage, apply_all
from taptraj.model.sliding import slide_batch

#: trials whose measured rotation is below this (rad) are left out of the rotation error in %
MIN_ROTATION = math.radians(2.0)


class StageName(str, Enum):
    IMPACT = "impact"
    SLIDING = "sliding"
    BOTH = "both"
    NONE = "none"


class Channel(str, Enum):
    TRANSLATION = "translation"
    ROTATION = "rotation"
    LATERAL = "lateral"
    NONE = "none"


class When(str, Enum):
    EARLY = "early"
    LATE = "late"
    THROUGHOUT = "throughout"
    NONE = "none"


NONE = "none"
UNEXPLAINED = "unexplained"


class Verdict(str, Enum):
    """The status of a diagnosis: an effect named, no gap, or a gap no catalogue effect removes."""

    NAMED = "named"
    NONE = "none"
    UNEXPLAINED = "unexplained"


@dataclass(frozen=True)
class DiagnoseSettings:
    """Settings of :func:`diagnose`.

    ``folds`` cross-validation folds; ``seed`` assigns trials to folds; ``workers`` processes;
    ``mu_scatter`` the expected relative trial-to-trial scatter of mu (part of the noise
    model); ``chi2_threshold`` reduced chi-square above which a stage has a gap; ``min_shrink``
    held-out shrink an effect must reach to be named; ``screen`` effects cross-validated;
    ``skip_bad`` skips trials whose poses cannot be measured (e.g. still moving at the end),
    listing them in ``Diagnosis.skipped``, instead of stopping.
    """

    folds: int = 5
    seed: int = 0
    workers: int = 1
    mu_scatter: float = 0.03
    chi2_threshold: float = 1.5
    min_shrink: float = 0.5
    screen: int = 3
    skip_bad: bool = False


@dataclass
class Candidate:
    """One fitted effect: parameters fitted on all trials (``params``, ``sigma`` their standard
    errors), its training chi2, and, if cross-validated, its held-out chi2 and gap."""

    effect: str
    stage: str
    params: dict
    sigma: dict
    train_chi2: float
    score: float
    heldout_chi2: float | None = None
    heldout_gap: float | None = None
    heldout_channels: dict | None = None
    heldout_paper: dict | None = None
    scaling_law: bool = True

    def to_dict(self) -> dict:
        return {"effect": self.effect, "stage": self.stage, "params": self.params, "sigma": self.sigma,
                "heldout_gap": self.heldout_gap, "heldout_chi2": self.heldout_chi2, "train_chi2": self.train_chi2,
                "heldout_channels": self.heldout_channels, "heldout_paper": self.heldout_paper,
                "cross_validated": self.heldout_gap is not None, "scaling_law": self.scaling_law}


@dataclass
class Gap:
    """The documented gap scalar before and after, per channel and in the paper's terms."""

    before: float
    after: float
    shrink: float
    channels_before: dict
    channels_after: dict
    paper_before: dict
    paper_after: dict

    def to_dict(self) -> dict:
        return {"before": self.before, "after": self.after, "shrink": self.shrink,
                "channels": {"before": self.channels_before, "after": self.channels_after},
                "paper": {"before": self.paper_before, "after": self.paper_after}}


@dataclass
class Location:
    stage: StageName
    channel: Channel
    when: When
    chi2: dict  # reduced chi-square per stage
    channels: dict  # per channel: RMS residual over its expected scatter, located stage(s)
    profile: dict  # early / late velocity-profile residuals (relative)

    def to_dict(self) -> dict:
        return {"stage": self.stage.value, "channel": self.channel.value, "when": self.when.value,
                "chi2": self.chi2, "channels": self.channels, "profile": self.profile}


@dataclass
class Diagnosis:
    """The result of :func:`diagnose` (``to_dict`` gives the JSON of ``taptraj diagnose --json``)."""

    experiment: str
    trials: int
    skipped: list
    location: Location
    effect: str
    ranking: list[Candidate]
    gap: Gap
    settings: DiagnoseSettings
    seconds: float
    measurements: list = field(default_factory=list, repr=False)
    data: list = field(default_factory=list, repr=False)
    nominal: Model | None = field(default=None, repr=False)
    chosen_model: Model | None = field(default=None, repr=False)
    per_trial: dict = field(default_factory=dict, repr=False)
    combination: dict | None = None

    @property
    def verdict(self) -> Verdict:
        if self.effect == NONE:
            return Verdict.NONE
        return Verdict.UNEXPLAINED if self.effect == UNEXPLAINED else Verdict.NAMED

    def to_dict(self) -> dict:
        return {
            "experiment": self.experiment,
            "verdict": self.verdict.value,
            "trials": self.trials,
            "skipped": [{"id": i, "reason": r} for i, r in self.skipped],
            "location": self.location.to_dict(),
            "effect": self.effect,
            "ranking": [c.to_dict() for c in self.ranking],
            "gap": self.gap.to_dict(),
            "combination": self.combination,
            "settings": dict(self.settings.__dict__),
            "seconds": self.seconds,
        }


# --------------------------------------------------------------------------- chi-square pieces
def _stages(e: Effect) -> set[Stage]:
    return {Stage.IMPACT, Stage.SLIDING} if e.stage is Stage.BODY else {e.stage}


def whitened(model: Model, data: list[TrialData], stages: set[Stage]) -> np.ndarray:
    """All whitened residuals of ``data`` for ``stages`` under ``model``, one vector."""
    parts = []
    if Stage.IMPACT in stages:
        tapped = [d for d in data if d.tapped]
        if tapped:
            for d, r in zip(tapped, impact_residuals(model, tapped)):
                parts.append(d.impact_whiten @ r)
    if Stage.SLIDING in stages:
        for d, r in zip(data, sliding_residuals(model, data)):
            parts.append(d.sliding_whiten @ r.ravel())
    return np.concatenate(parts) if parts else np.zeros(0)


def per_trial_chi2(model: Model, data: list[TrialData], stages: set[Stage]) -> np.ndarray:
    """(m,) chi-square of each trial for ``stages``."""
    out = np.zeros(len(data))
    if Stage.IMPACT in stages:
        idx = [j for j, d in enumerate(data) if d.tapped]
        if idx:
            res = impact_residuals(model, [data[j] for j in idx])
            for j, r in zip(idx, res):
                out[j] += float(np.sum((data[j].impact_whiten @ r) ** 2))
    if Stage.SLIDING in stages:
        for j, r in enumerate(sliding_residuals(model, data)):
            out[j] += float(np.sum((data[j].sliding_whiten @ r.ravel()) ** 2))
    return out


def _dof(data: list[TrialData], stages: set[Stage]) -> int:
    n = 0
    if Stage.IMPACT in stages:
        n += 3 * sum(d.tapped for d in data)
    if Stage.SLIDING in stages:
        n += sum(3 * (len(d.times) + 1) for d in data)
    return max(n, 1)


#: fraction of the trials with the largest chi-square left out of a stage's gap statistic
TRIM = 0.1


def robust_chi2(model: Model, data: list[TrialData], stage: Stage) -> float:
    """A stage's reduced chi-square over the trials, without the worst ``TRIM`` of them (a few
    badly measured trials, e.g. very short slides, must not make a gap on their own)."""
    use = [d for d in data if d.tapped] if stage is Stage.IMPACT else data
    chi = per_trial_chi2(model, use, {stage})
    dof = np.array([_dof([d], {stage}) for d in use], dtype=float)
    keep = np.argsort(chi / dof)[: max(1, len(use) - int(TRIM * len(use)))]
    return float(np.sum(chi[keep]) / np.sum(dof[keep]))


# --------------------------------------------------------------------------- fitting one effect
def _names(name) -> tuple[str, ...]:
    return (name,) if isinstance(name, str) else tuple(name)


def _bounds(names, nominal: Model):
    es = [CATALOGUE[n] for n in names]
    lo = np.concatenate([e.bounds(nominal)[0] for e in es])
    hi = np.concatenate([e.bounds(nominal)[1] for e in es])
    nom = np.concatenate([e.nominal(nominal) for e in es])
    return lo, hi, nom


def apply_effects(nominal: Model, name, x) -> Model:
    """``nominal`` with effect ``name`` (a name, or a tuple of names for a combination) at ``x``
    (the parameters in catalogue order, concatenated)."""
    out, i = [], 0
    for n in _names(name):
        k = len(CATALOGUE[n].parameters(nominal))
        out.append((n, list(x[i:i + k])))
        i += k
    return apply_all(nominal, out)


def fit_effect(name, nominal: Model, data: list[TrialData], stages: set[Stage], x0=None):
    """Fit effect ``name`` (or a tuple of names) to ``data``: (values (k,), standard errors (k,), chi2)."""
    names = _names(name)
    lo, hi, nom = _bounds(names, nominal)
    span = hi - lo
    if x0 is None:
        x0 = np.clip(nom, lo + 0.02 * span, hi - 0.02 * span)
    scale = span / 10

    def fun(z):
        try:
            return whitened(apply_effects(nominal, names, lo + (hi - lo) * z), data, stages)
        except (TaptrajError, ValueError):
            return np.full(n_res, 1e3)

    z0 = (np.asarray(x0, float) - lo) / span
    n_res = len(whitened(nominal, data, stages))
    sol = least_squares(fun, z0, bounds=(0.0, 1.0), x_scale=scale / span, diff_step=1e-3, xtol=1e-4, ftol=1e-6,
                        max_nfev=60 * len(names))
    x = lo + span * sol.x
    chi2 = float(np.sum(sol.fun**2))
    J = sol.jac * (1.0 / span)
    try:
        cov = np.linalg.pinv(J.T @ J) * max(1.0, chi2 / max(len(sol.fun) - len(x), 1))
        sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    except np.linalg.LinAlgError:
        sd = np.full(len(x), np.nan)
    return x, sd, chi2


def _task(args):
    """Worker: ('screen' | 'cv', name(s), train idx, test idx, x0) -> fit, or held-out chi2 and errors."""
    kind, name, train, test, x0 = args
    nominal, data, stages = _STATE["nominal"], _STATE["data"], _STATE["stages"]
    if kind == "screen":
        x, sd, chi2 = fit_effect(name, nominal, [data[j] for j in train], stages)
        return x, sd, chi2
    tr, te = [data[j] for j in train], [data[j] for j in test]
    x, _, _ = fit_effect(name, nominal, tr, stages, x0=x0)
    model = apply_effects(nominal, name, x)
    return x, per_trial_chi2(model, te, stages), end_to_end(model, te)


_STATE: dict = {}


def _init(nominal, data, stages):
    _STATE.update(nominal=nominal, data=data, stages=stages)


def _run(tasks, workers, state, progress=None):
    if workers <= 1:
        _init(*state)
        out = []
        for t in tasks:
            out.append(_task(t))
            if progress:
                progress()
        return out
    with ProcessPoolExecutor(max_workers=workers, initializer=_init, initargs=state) as pool:
        out = []
        for r in pool.map(_task, tasks):
            out.append(r)
            if progress:
                progress()
        return out


# --------------------------------------------------------------------------- gap measures
def gap_measures(errors: np.ndarray, data: list[TrialData], nominal: Model) -> tuple[float, dict, dict]:
    """Scalar gap, per-channel RMS and the paper's % terms from end-to-end errors (m, 3)."""
    D = sizes(nominal, data)
    rel = errors / D[:, None]
    scalar = float(np.sqrt(np.mean(np.sum(rel**2, axis=1))))
    ch = {"translation": float(np.sqrt(np.mean(rel[:, 0] ** 2))), "lateral": float(np.sqrt(np.mean(rel[:, 1] ** 2))),
          "rotation": float(np.sqrt(np.mean(rel[:, 2] ** 2)))}
    rho = nominal.slider.rho
    disp = np.array([path_frame(d.m.displacement, d.e, rho) for d in data])
    trans = np.abs(errors[:, 0]) / np.maximum(np.abs(disp[:, 0]), 1e-9)
    turned = np.abs(disp[:, 2]) >= rho * MIN_ROTATION
    rot = np.abs(errors[turned, 2]) / np.abs(disp[turned, 2]) if np.any(turned) else np.zeros(0)
    paper = {"translation_pct": 100 * float(np.mean(trans)),
             "rotation_pct": 100 * float(np.mean(rot)) if len(rot) else None,
             "rotation_trials": int(np.sum(turned))}
    return scalar, ch, paper


def _profiles(nominal: Model, data: list[TrialData]) -> dict:
    """Velocity-profile residuals (nominal slide from the measured twist), first vs second half."""
    rho = nominal.slider.rho
    dt = 1e-4
    use = [d for d in data if len(d.m.profile_t) >= 4]
    if not use:
        return {"early": 0.0, "late": 0.0, "speed": [], "omega": []}
    times = []
    for d in use:
        tt = d.m.profile_t - d.m.start
        times.append(np.concatenate([np.maximum(tt - dt, 0.0), tt + dt]))
    b = slide_batch(nominal.slider, start_twists(nominal, use), [d.m.pose0 for d in use], times, rtol=1e-8)
    early, late = [], []
    pred_v, pred_w = [], []
    for j, d in enumerate(use):
        k = len(d.m.profile_t)
        lo, hi = b.poses[j][:k], b.poses[j][k:]
        tt = d.m.profile_t - d.m.start
        h = tt + dt - np.maximum(tt - dt, 0.0)
        v = (hi - lo) / h[:, None]
        sp, om = np.hypot(v[:, 0], v[:, 1]), v[:, 2]
        pred_v.append(sp)
        pred_w.append(om)
        s0 = float(np.hypot(np.hypot(*d.m.twist0[:2]), rho * d.m.twist0[2]))
        r = np.hypot(sp - d.m.profile_speed, rho * (om - d.m.profile_omega)) / s0
        half = tt < (d.m.stop_time - d.m.start) / 2
        early.extend(r[half] ** 2)
        late.extend(r[~half] ** 2)
    return {"early": float(np.sqrt(np.mean(early))) if early else 0.0,
            "late": float(np.sqrt(np.mean(late))) if late else 0.0,
            "speed": pred_v, "omega": pred_w, "trials": [d.m.trial.id for d in use]}


# --------------------------------------------------------------------------- the diagnosis
def diagnose(exp: Experiment, settings: DiagnoseSettings = DiagnoseSettings(), progress=None) -> Diagnosis:
    """Diagnose ``exp`` (see the module notes). ``progress(n_done, n_total, what)`` is called as it works."""
    t_start = time.perf_counter()
    nominal = exp.model
    sl = nominal.slider
    say = progress or (lambda *a: None)
    measurements: list[Measurement] = []
    skipped = list(exp.skipped)
    for tr in exp.trials:
        try:
            measurements.append(measure(tr, sl.rho, sl.body.com))
        except ConfigError as e:
            if not settings.skip_bad:
                raise
            skipped.append((tr.id, str(e)))
    if len(measurements) < MIN_TRIALS:
        raise ConfigError(f"{exp.path}: {len(measurements)} measurable trial(s), need at least {MIN_TRIALS}")
    data = prepare(measurements, nominal, settings.mu_scatter)
    n = len(data)
    say(0, 1, "measured")
    tapped = any(d.tapped for d in data)
    # ---------------------------------------------------------------- where
    chi2 = {}
    if tapped:
        chi2["impact"] = robust_chi2(nominal, data, Stage.IMPACT)
    chi2["sliding"] = robust_chi2(nominal, data, Stage.SLIDING)
    gap_imp = chi2.get("impact", 0.0) > settings.chi2_threshold
    gap_sl = chi2["sliding"] > settings.chi2_threshold
    stage = {(True, True): StageName.BOTH, (True, False): StageName.IMPACT, (False, True): StageName.SLIDING,
             (False, False): StageName.NONE}[(gap_imp, gap_sl)]
    e2e0 = end_to_end(nominal, data)
    before, ch_before, paper_before = gap_measures(e2e0, data, nominal)
    prof = _profiles(nominal, data)
    channels = _channels(nominal, data, stage, e2e0)
    channel = Channel(max(channels, key=channels.get)) if stage is not StageName.NONE else Channel.NONE
    when = When.NONE
    if stage in (StageName.SLIDING, StageName.BOTH):
        e_, l_ = prof["early"], prof["late"]
        when = When.EARLY if e_ > 1.5 * l_ else When.LATE if l_ > 1.5 * e_ else When.THROUGHOUT
    location = Location(stage, channel, when, chi2, channels, {"early": prof["early"], "late": prof["late"]})
    per_trial = {"nominal_e2e": e2e0, "profiles": prof}
    if stage is StageName.NONE:
        gap = Gap(before, before, 0.0, ch_before, ch_before, paper_before, paper_before)
        return Diagnosis(exp.name, n, skipped, location, NONE, [], gap, settings,
                         time.perf_counter() - t_start, measurements, data, nominal, nominal, per_trial)
    # ---------------------------------------------------------------- which: screen on all trials
    stages = set()
    if gap_imp:
        stages.add(Stage.IMPACT)
    if gap_sl:
        stages.add(Stage.SLIDING)
    names = [k for k, e in CATALOGUE.items()
             if _stages(e) & stages and (not e.needs_striker or nominal.striker is not None)]
    state = (nominal, data, stages)
    total = len(names) + settings.screen * settings.folds
    done = [0]

    def tick():
        done[0] += 1
        say(done[0], total, "fitting")

    screened = _run([("screen", k, list(range(n)), None, None) for k in names], settings.workers, state, tick)
    chi2_nom = float(np.sum(whitened(nominal, data, stages) ** 2))
    cands = []
    for k, (x, sd, c2) in zip(names, screened):
        e = CATALOGUE[k]
        ps = e.parameters(nominal)
        score = c2 + len(ps) * math.log(max(_dof(data, stages), 2))
        cands.append(Candidate(k, e.stage.value, {p.name: float(v) for p, v in zip(ps, x)},
                               {p.name: float(s) for p, s in zip(ps, sd)}, c2, score, scaling_law=e.scaling_law))
    cands.sort(key=lambda c: c.score)
    top = cands[: settings.screen]
    # ---------------------------------------------------------------- cross-validation of the best
    rng = np.random.default_rng(settings.seed)
    order = rng.permutation(n)
    folds = [sorted(order[i:: settings.folds].tolist()) for i in range(min(settings.folds, n))]
    tasks = []
    for c in top:
        x0 = np.array(list(c.params.values()))
        for f in folds:
            train = [j for j in range(n) if j not in f]
            tasks.append(("cv", c.effect, train, f, x0))
    results = _run(tasks, settings.workers, state, tick)
    chi2_nom_trials = per_trial_chi2(nominal, data, stages)
    best = None
    for i, c in enumerate(top):
        chi = np.zeros(n)
        e2e = np.zeros((n, 3))
        for f, (x, c2, err) in zip(folds, results[i * len(folds): (i + 1) * len(folds)]):
            chi[f] = c2
            e2e[f] = err
        c.heldout_chi2 = float(np.sum(chi))
        c.heldout_gap, c.heldout_channels, c.heldout_paper = gap_measures(e2e, data, nominal)
        pen = len(c.params) * math.log(max(_dof(data, stages), 2))
        if best is None or c.heldout_chi2 + pen < best[0]:
            best = (c.heldout_chi2 + pen, c, e2e)
    _, chosen, e2e_after = best
    after, ch_after, paper_after = gap_measures(e2e_after, data, nominal)
    # shrink of the held-out chi-square excess, and of the documented gap
    excess0 = max(float(np.sum(chi2_nom_trials)) - _dof(data, stages), 1e-12)
    excess1 = max(chosen.heldout_chi2 - _dof(data, stages), 0.0)
    chi_shrink = 1 - excess1 / excess0
    shrink = 1 - after / before if before > 0 else 0.0
    effect_name = chosen.effect if max(shrink, chi_shrink) >= settings.min_shrink else UNEXPLAINED
    ranking = sorted(top, key=lambda c: c.heldout_chi2) + cands[settings.screen:]
    gap = Gap(before, after, shrink, ch_before, ch_after, paper_before, paper_after)
    location.chi2["heldout_after"] = chosen.heldout_chi2 / _dof(data, stages)
    location.chi2["excess_shrink"] = chi_shrink
    chosen_model = CATALOGUE[chosen.effect].apply(nominal, list(chosen.params.values()))
    per_trial.update(chosen_e2e=e2e_after, chi2_nominal=chi2_nom_trials, train_chi2_nominal=chi2_nom)
    combination = None
    if effect_name == UNEXPLAINED and len(cands) >= 2:
        # no single effect: do two together (one per stage when both have a gap) close it?
        if gap_imp and gap_sl:
            imp = [c for c in cands if c.stage == Stage.IMPACT.value]
            sld = [c for c in cands if c.stage == Stage.SLIDING.value]
            pair = [imp[0], sld[0]] if imp and sld else cands[:2]
        else:
            pair = cands[:2]
        pnames = tuple(c.effect for c in pair)
        x0 = np.concatenate([list(c.params.values()) for c in pair])
        res = _run([("cv", pnames, [j for j in range(n) if j not in f], f, x0) for f in folds], settings.workers,
                   state)
        chi = np.zeros(n)
        e2e = np.zeros((n, 3))
        for f, (x, c2, err) in zip(folds, res):
            chi[f] = c2
            e2e[f] = err
        g2, ch2, pp2 = gap_measures(e2e, data, nominal)
        x_all, sd_all, _ = fit_effect(pnames, nominal, data, stages, x0=x0)
        pn = [p.name if len(pnames) == 1 else f"{c.effect}.{p.name}" for c in pair
              for p in CATALOGUE[c.effect].parameters(nominal)]
        combination = {"effects": list(pnames), "params": dict(zip(pn, map(float, x_all))),
                       "sigma": dict(zip(pn, map(float, sd_all))), "heldout_gap": g2, "heldout_channels": ch2,
                       "heldout_paper": pp2, "heldout_chi2": float(np.sum(chi)),
                       "shrink": 1 - g2 / before if before > 0 else 0.0,
                       "excess_shrink": 1 - max(float(np.sum(chi)) - _dof(data, stages), 0.0) / excess0}
    return Diagnosis(exp.name, n, skipped, location, effect_name, ranking, gap, settings,
                     time.perf_counter() - t_start, measurements, data, nominal, chosen_model, per_trial,
                     combination)


def _channels(nominal: Model, data: list[TrialData], stage: StageName, e2e: np.ndarray) -> dict:
    """Per channel, the RMS of the located stage's residuals over their expected scatter (1 when
    the channel is within noise): rest-pose residuals of the slides, twist residuals of the taps."""
    out = {"translation": 0.0, "lateral": 0.0, "rotation": 0.0}
    parts = []
    if stage in (StageName.IMPACT, StageName.BOTH):
        tapped = [d for d in data if d.tapped]
        parts.append(np.array(impact_residuals(nominal, tapped)) / np.array([d.impact_sd for d in tapped]))
    if stage in (StageName.SLIDING, StageName.BOTH):
        res = np.array([r[-1] for r in sliding_residuals(nominal, data)])
        parts.append(res / np.array([d.final_sd for d in data]))
    for z in parts:
        for k, c in enumerate(out):
            out[c] = max(out[c], float(np.sqrt(np.mean(z[:, k] ** 2))))
    return out


__all__ = ["diagnose", "DiagnoseSettings", "Diagnosis", "Candidate", "Gap", "Location", "StageName", "Channel",
           "When", "Verdict", "NONE", "UNEXPLAINED"]
