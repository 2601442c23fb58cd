"""Calibration per experiment: stage statistics, their parametric-bootstrap null, held-out
improvements, p-values and the Holm correction.

**Stage statistics** of a fit of the nominal model with free twists (:func:`fit.fit`,
``prior=False``): the *sliding* statistic is its chi-square (poses and the nuisance priors:
what remains when the twists are free); the *impact* statistic is the discrepancy between each
fitted twist and the twist the impact predicts from the tap, ``sum_j d_j^T (C_j + P_j)^-1 d_j``
with ``C_j`` the fitted twist's covariance and ``P_j`` the impact prior's.

**Null distribution** (:func:`bootstrap`). ``replicates`` experiments are simulated from the
fitted nominal model with the experiment's own taps, sample times, trial count, estimated pose
noise, mu scatter and impact scatter; the noise is re-estimated from each replicate and the
statistics recomputed. Each statistic's null is the scaled chi-square ``a chi2_nu`` with the
replicates' mean and variance (``a = var / (2 mean)``, ``nu = 2 mean^2 / var``), so that p-values
below ``1 / replicates`` are resolved; ``a`` is the null's scale, used for the effects too.

**Held-out improvement** (:func:`heldout`). Folds of trials; each fold's trials are predicted
by the effect parameters fitted on the other folds, ``psi_-f = psi - H_-f^-1 g_-f`` (one Newton
step from the fit on all trials with the per-trial profiled gradients and Hessians, the
influence-function form of refitting; clipped to the bounds), and scored by the quadratic
model of their profiled chi-square there. The held-out improvement of an effect is the nominal
model's chi-square minus that; its *excess shrink* is the improvement over the nominal
chi-square's excess above its null mean (1: the effect removes all of the gap the noise does
not explain; the documented scale of "shrink" in the chi-square).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import chdtrc  # chi-square survival function (scipy.stats costs ~1 s to import)

from taptraj.diagnosis.experiment import Trial, rest_before
from taptraj.diagnosis.fit import Fit, Setup, TrialRecord, _slides, fit, impact_twists
from taptraj.diagnosis.measure import pose_noise


#: largest leave-fold-out step, in standard errors of the fit on all trials
NEWTON_LIMIT = 3.0
#: Levenberg-Marquardt iterations of a replicate's fit (it starts at its truth)
BOOTSTRAP_ITERATIONS = 3


@dataclass(frozen=True)
class StageStatistics:
    """``sliding`` and ``impact`` (None without taps) statistics of one nominal fit."""

    sliding: float
    impact: float | None

    @property
    def total(self) -> float:
        return self.sliding + (self.impact or 0.0)


@dataclass(frozen=True)
class Null:
    """A scaled chi-square ``scale * chi2(dof)`` fitted to bootstrap replicates by moments."""

    scale: float
    dof: float
    replicates: int

    @classmethod
    def from_samples(cls, x) -> "Null":
        x = np.asarray(x, float)
        mean, var = float(np.mean(x)), float(np.var(x, ddof=1)) if len(x) > 1 else 0.0
        if mean <= 0:
            return cls(1e-12, 1.0, len(x))
        var = max(var, 1e-6 * mean**2)
        return cls(var / (2 * mean), 2 * mean**2 / var, len(x))

    @property
    def mean(self) -> float:
        return self.scale * self.dof

    def p_value(self, value: float, less_dof: float = 0.0) -> float:
        """P(null >= value), with ``less_dof`` degrees of freedom fitted away."""
        return float(chdtrc(max(self.dof - less_dof, 0.5), value / self.scale))


def stage_statistics(f: Fit, setup: Setup) -> StageStatistics:
    """The sliding and impact statistics of a nominal fit with free twists."""
    imp = impact_twists(f.model, setup.recs, setup.rho)
    total, any_tap = 0.0, False
    for j, rec in enumerate(setup.recs):
        if not rec.tapped:
            continue
        any_tap = True
        d = f.phis[j][:3] - imp[j]
        s = max(float(np.linalg.norm(imp[j])), 1e-6)
        C = f.phi_cov[j][:3, :3] + (setup.priors.impact_scatter * s) ** 2 * np.eye(3)
        total += float(d @ np.linalg.solve(C, d))
    return StageStatistics(f.cost, total if any_tap else None)


def impact_discrepancy(f: Fit, setup: Setup) -> np.ndarray:
    """(m, 3) each tapped trial's fitted-minus-predicted twist over its expected scatter (the
    square roots of diag(C_j + P_j)); NaN rows for untapped trials."""
    imp = impact_twists(f.model, setup.recs, setup.rho)
    out = np.full((len(setup.recs), 3), np.nan)
    for j, rec in enumerate(setup.recs):
        if rec.tapped:
            s = max(float(np.linalg.norm(imp[j])), 1e-6)
            C = f.phi_cov[j][:3, :3] + (setup.priors.impact_scatter * s) ** 2 * np.eye(3)
            out[j] = (f.phis[j][:3] - imp[j]) / np.sqrt(np.diag(C))
    return out


# --------------------------------------------------------------------------- the bootstrap
def replicate(setup: Setup, nominal_fit: Fit, seed: int) -> tuple[Setup, list[np.ndarray]]:
    """One experiment simulated from the fitted nominal model (see the module notes) and the
    truth nuisance of each trial (the fit's start)."""
    rng = np.random.default_rng(seed)
    pr = setup.priors
    imp = impact_twists(setup.nominal, setup.recs, setup.rho)
    truths, cols = [], []
    for j, rec in enumerate(setup.recs):
        phi = nominal_fit.phis[j].copy()
        if rec.tapped:
            s = float(np.linalg.norm(imp[j]))
            phi[:3] = imp[j] + pr.impact_scatter * s * rng.standard_normal(3)
            phi[4] = 0.0
        phi[3] = pr.mu_scatter * rng.standard_normal()
        truths.append(phi)
        tr = rec.trial
        cols.append((phi[:3], phi[rec.start_pose], phi[3], tr.t - tr.start))
    poses = _slides(setup.nominal, cols, setup.rho)
    sigma = setup.sigma
    trials = []
    for rec, p, (_, p0, _, tt) in zip(setup.recs, poses, cols):
        tr = rec.trial
        q = np.where((tt <= 0)[:, None], p0, p) + rng.standard_normal(p.shape) * sigma
        rest = rest_before(tr.t, q, tr.start) if rec.tapped else None  # measured as the loader does
        trials.append(Trial(tr.id, tr.file, tr.t, q, tr.tap, tr.start, rest))
    new_sigma = pose_noise(trials, setup.rho)
    recs = []
    for rec, tr, phi in zip(setup.recs, trials, truths):
        first = len(tr.t) - len(rec.tau)
        pose0 = tr.rest_pose if rec.tapped else rec.pose0
        recs.append(TrialRecord(rec.m, rec.tau, tr.pose[first:], pose0, phi))
    new = Setup(recs, setup.nominal, new_sigma, setup.rho, setup.priors)
    return new, truths


def bootstrap_one(setup: Setup, nominal_fit: Fit, seed: int) -> StageStatistics:
    """The stage statistics of one null replicate. Its fit starts at its truth, with the nuisance
    Jacobians taken there once and held (the optimum lies within noise of the truth)."""
    rep, truths = replicate(setup, nominal_fit, seed)
    f = fit(rep, phis0=truths, max_iterations=BOOTSTRAP_ITERATIONS, frozen=True)
    return stage_statistics(f, rep)


@dataclass(frozen=True)
class Calibration:
    """The nulls of the sliding, impact (None without taps) and total statistics."""

    sliding: Null
    impact: Null | None
    total: Null
    samples: tuple


def calibrate(samples: list[StageStatistics]) -> Calibration:
    sl = Null.from_samples([s.sliding for s in samples])
    has_imp = samples[0].impact is not None
    im = Null.from_samples([s.impact for s in samples]) if has_imp else None
    tot = Null.from_samples([s.total for s in samples])
    return Calibration(sl, im, tot, tuple(samples))


# --------------------------------------------------------------------------- held out
def folds(m: int, k: int, seed: int) -> list[np.ndarray]:
    """``k`` folds of ``m`` trials (sorted indices), assigned by ``seed``."""
    order = np.random.default_rng(seed).permutation(m)
    k = max(2, min(k, m))
    return [np.sort(order[i::k]) for i in range(k)]


@dataclass(frozen=True)
class HeldOut:
    """Per trial the profiled chi-square at the parameters fitted without its fold
    (``chi2_trials``), and those parameters per fold (``psi`` (folds, k))."""

    chi2_trials: np.ndarray
    psi: np.ndarray
    fold_of: np.ndarray

    @property
    def chi2(self) -> float:
        return float(np.sum(self.chi2_trials))


def heldout(f: Fit, parts: list[np.ndarray], lower, upper) -> HeldOut:
    """Leave-fold-out parameters by one Newton step and the held-out chi-square (module notes)."""
    m, k = f.g.shape
    q = f.chi2_trials.copy()
    # the step is kept within NEWTON_LIMIT standard errors (unit scale) of the full fit: where the
    # chi-square is flat or not quadratic (a friction cone's stick region) it would run off
    sd = np.sqrt(np.maximum(np.diag(np.linalg.pinv(0.5 * f.H.sum(axis=0))), 0.0)) if k else np.zeros(0)
    psis = np.zeros((len(parts), k))
    fold_of = np.zeros(m, int)
    for i, idx in enumerate(parts):
        keep = np.setdiff1d(np.arange(m), idx)
        Hf, gf = f.H[keep].sum(axis=0), f.g[keep].sum(axis=0)
        step = -np.linalg.lstsq(Hf, gf, rcond=None)[0] if k else np.zeros(0)
        step = np.clip(step, -NEWTON_LIMIT * sd, NEWTON_LIMIT * sd)
        psi = np.clip(f.psi + step, lower, upper)
        d = psi - f.psi
        psis[i] = psi
        for j in idx:
            q[j] = max(q[j] + f.g[j] @ d + 0.5 * d @ f.H[j] @ d, 0.0)
            fold_of[j] = i
    return HeldOut(q, psis, fold_of)


def holm(p: list[float]) -> list[float]:
    """Holm-adjusted p-values (same order)."""
    n = len(p)
    order = np.argsort(p)
    out = np.zeros(n)
    run = 0.0
    for rank, i in enumerate(order):
        run = max(run, min(1.0, (n - rank) * p[i]))
        out[i] = run
    return out.tolist()


def sigma_of(f: Fit, scale: float) -> np.ndarray:
    """Standard errors of the effect parameters, the larger per parameter of two estimates:

    * the profiled Gauss-Newton covariance ``(H / 2)^-1`` (``H = 2 J^T J``) times the noise scale
      (the fit's residual per degree of freedom), right where the residuals are the camera's
      white noise and the model is linear in its unknowns within it;
    * the sandwich clustered by trial, ``(H / 2)^-1 (sum_j g_j g_j^T / 4) (H / 2)^-1 m / (m - k)``
      with ``g_j`` trial j's profiled gradient: the trials are independent, so the spread of
      their scores is the variance of the total score whatever the residuals' correlation within
      a trial, the nuisance's nonlinearity or a model error the effect absorbs (m trials, k
      parameters; the small-sample factor of the Huber-White estimator).
    """
    if not len(f.psi):
        return np.zeros(0)
    info = np.linalg.pinv(0.5 * f.H.sum(axis=0))
    gn = np.diag(info) * max(scale, 1e-12)
    m, k = f.g.shape
    meat = 0.25 * f.g.T @ f.g
    sandwich = np.diag(info @ meat @ info) * m / max(m - k, 1)
    return np.sqrt(np.maximum(np.maximum(gn, sandwich), 0.0))


def p_improvement(delta: float, k: int, scale: float) -> float:
    """P-value of a chi-square decrease ``delta`` by ``k`` fitted parameters at the noise scale
    ``scale`` (``delta / scale ~ chi2_k``; the residual chi-square per degree of freedom)."""
    if delta <= 0:
        return 1.0
    return float(chdtrc(k, delta / max(scale, 1e-12)))


__all__ = ["StageStatistics", "Null", "Calibration", "HeldOut", "stage_statistics", "impact_discrepancy",
           "replicate", "bootstrap_one", "calibrate", "folds", "heldout", "holm", "sigma_of", "p_improvement",
]
