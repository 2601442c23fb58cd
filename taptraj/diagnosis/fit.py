"""The whole-trial fit: each trial's motion from all of its poses, effect parameters jointly with
the per-trial nuisance (errors in variables).

**Nuisance per trial** ``phi_j`` (the slide's own unknowns):

* tapped: the footprint-centre twist after the impact ``(vx, vy, rho omega)`` (m/s, world
  frame, ``rho`` the nominal gyration radius), the log friction factor ``l`` (the trial's table
  mu is ``mu e^l``), the onset delay ``delta`` (s) and the rest pose ``(x0, y0, theta0)``: the
  pose at sample time t is the slide's pose from the rest pose at ``t - t_tap - delta``, and the
  rest pose before it. The rest pose is fitted from every sample before the tap and the slide
  together, not fixed at the pre-tap samples' median: that median's error (``sigma / sqrt(n)``
  for n samples before the tap) would shift every pose of the slide, which no twist absorbs; it
  leaked into the effects' score tests (a start heading off by 0.4 sigma, on a short spinning
  slide of the square at 500 Hz, moved the load-transfer score by 3 standard errors);
* untapped: the twist, ``l`` and the start pose ``(x0, y0, theta0)`` at ``slide_start``.

**Residuals** of trial j (the ``whitened`` vector ``r_j``, unit variance when the model is
right): measured minus predicted poses over the camera's noise ``sigma`` (per channel, from the
data: :func:`taptraj.diagnosis.measure.pose_noise`) at every sample from the start on (the rest
tail included); ``l / mu_scatter``; ``delta / onset_sd``; and, with the **impact prior** on,
``(twist - I_j(psi)) / (impact_scatter * s_j)``: the twist the model's impact predicts from the
tap (``s_j`` its speed norm), a prior with its own uncertainty. Without the prior the twists
are free: what remains is the sliding stage.

A trial's mu scatter is exact for homogeneous laws by the scaling of time: the slide with table
mu ``mu e^l`` from twist ``V`` is at time ``tau`` where the nominal slide from ``V e^(-l/2)`` is
at ``tau e^(l/2)`` (same path length ``s0^2 / (mu g)``, times scaled by ``s0 / (mu g)``).

**Solver.** Levenberg-Marquardt on all trials at once with the block structure of the problem
(the effect parameters ``psi`` shared, each ``phi_j`` in its own trial's residuals only): the
``phi`` blocks are eliminated (Schur complement), so a step costs a few 3x3..7x7 solves per trial
and one k x k solve. Sensitivities: every trial's ``phi`` columns are forward differences
inside *one* batch integration with the unperturbed slides (same steps, so the differences are
smooth); each ``psi`` component is one more batch.

The profiled per-trial objective ``Q_j(psi) = min_phi |r_j|^2`` has at the optimum the gradient
``2 B_j^T r_j`` and Gauss-Newton Hessian ``2 B_j^T (I - P_j) B_j`` (``B_j = dr_j/dpsi``, ``P_j``
the projection on ``dr_j/dphi_j``'s columns): :class:`Fit` keeps them per trial for the
cross-validation and the uncertainty (:mod:`taptraj.diagnosis.statistics`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from taptraj.diagnosis.experiment import Trial
from taptraj.diagnosis.measure import Measurement
from taptraj.errors import TaptrajError
from taptraj.geometry import rotation, wrap_angle
from taptraj.model.effects import CATALOGUE, Model, Stage, apply_all
from taptraj.model.impact import planar_impact
from taptraj.model.shapes import com_twist, footprint_twist
from taptraj.model.slide_batch import slide_batch

#: integration tolerance and end of the integrated range (u = ln(s0/s)) of the fit's slides
RTOL = 1e-5
U_END = 10.0
#: Levenberg-Marquardt: most iterations; a decrease of the chi-square below ``TOLERANCE`` (plus
#: 1e-6 of it) ends it (per trial for the nominal fit: converged trials leave the batch)
MAX_ITERATIONS = 20
TOLERANCE = 1e-2
#: residual of a trial whose slide cannot be integrated (pushes the step back)
FAILED = 1e3


@dataclass(frozen=True)
class Priors:
    """The nuisance priors (standard deviations): ``mu_scatter`` of ``l`` (relative mu scatter
    between trials), ``onset_sd`` (s) of the onset delay, ``impact_scatter`` of the impact's
    twist relative to its speed norm (the tap's own uncertainty)."""

    mu_scatter: float = 0.03
    onset_sd: float = 0.01
    impact_scatter: float = 0.03


@dataclass(frozen=True, eq=False)
class TrialRecord:
    """A trial prepared for the fit: ``tau`` (n,) s from the start (impact or ``slide_start``) and
    ``poses`` (n, 3) measured there; ``pose0`` (3,) the rest pose before the tap (tapped) or the
    first sample (untapped); ``guess`` (p,) a data-driven start of ``phi``; ``m`` the model-free
    measurement (rest pose, profiles)."""

    m: Measurement
    tau: np.ndarray
    poses: np.ndarray
    pose0: np.ndarray
    guess: np.ndarray

    @property
    def trial(self) -> Trial:
        return self.m.trial

    @property
    def tapped(self) -> bool:
        return self.m.trial.tap is not None

    @property
    def n_phi(self) -> int:
        return 8 if self.tapped else 7

    @property
    def start_pose(self) -> slice:
        """Where the start (rest) pose sits in ``phi``."""
        return slice(5, 8) if self.tapped else slice(4, 7)


def record(m: Measurement, rho: float) -> TrialRecord:
    """The fit's view of a measured trial (every sample, when tapped: the rest pose is fitted)."""
    tr = m.trial
    if tr.tap is not None:
        first = 0
        pose0 = tr.rest_pose
    else:
        first = int(np.searchsorted(tr.t, tr.start))
        pose0 = tr.pose[first]
    tau, poses = tr.t[first:] - tr.start, tr.pose[first:]
    v = m.twist0 if m.moved else np.array([1e-3, 0.0, 0.0])
    centre = footprint_twist(v, pose0[2], (0.0, 0.0))  # m.twist0 is measured with com = 0 here
    tw = np.array([centre[0], centre[1], rho * centre[2]])
    guess = np.concatenate([tw, [0.0, 0.0], pose0]) if tr.tap is not None else np.concatenate([tw, [0.0], pose0])
    return TrialRecord(m, tau, poses, np.asarray(pose0, float), guess)


def impact_twists(model: Model, recs: list[TrialRecord], rho: float) -> np.ndarray:
    """(m, 3) the twist ``(vx, vy, rho omega)`` of the footprint centre that the model's impact
    predicts from each tap (rows of untapped trials are NaN)."""
    b = model.slider.body
    out = np.full((len(recs), 3), np.nan)
    for j, r in enumerate(recs):
        if not r.tapped:
            continue
        tap, th = r.trial.tap, r.pose0[2]
        R = rotation(th)
        imp = planar_impact(b.mass, b.inertia, R @ (tap.point - b.com), R @ tap.normal, tap.striker_velocity,
                            model.striker)
        c = footprint_twist([*imp.object_velocity, imp.object_omega], th, b.com)
        out[j] = [c[0], c[1], rho * c[2]]
    return out


# --------------------------------------------------------------------------- forward model
def _slides(model: Model, cols: list[tuple[np.ndarray, np.ndarray, float, np.ndarray]], rho: float):
    """Poses (list of (n, 3)) of slides given as (centre twist (vx, vy, rho omega), start pose,
    log friction factor l, times from the start (s; <= 0: the start pose)); None if any fails."""
    if not cols:
        return []
    com = model.slider.body.com
    tw, p0, tt = [], [], []
    for v, pose0, ell, times in cols:
        c = com_twist([v[0], v[1], v[2] / rho], pose0[2], com)
        k = np.exp(0.5 * ell)
        if not np.all(np.isfinite(c)) or np.hypot(np.hypot(c[0], c[1]), rho * c[2]) < 1e-9:
            c = np.array([1e-9, 0.0, 0.0])
        tw.append(c / k)
        p0.append(pose0)
        tt.append(np.maximum(times, 0.0) * k)
    try:
        b = slide_batch(model.slider, np.array(tw), np.array(p0), tt, rtol=RTOL, u_end=U_END, method="RK45")
    except (TaptrajError, ValueError, FloatingPointError):
        return None
    return b.poses


def _columns(rec: TrialRecord, phi: np.ndarray):
    """(twist, pose0, l, times) of trial ``rec`` at nuisance ``phi``."""
    if rec.tapped:
        return phi[:3], phi[5:8], phi[3], rec.tau - phi[4]
    return phi[:3], phi[4:7], phi[3], rec.tau


def _pose_residual(rec: TrialRecord, pred: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    d = rec.poses - pred
    d[:, 2] = wrap_angle(d[:, 2])
    return (d / sigma).ravel()


def _prior_residual(rec: TrialRecord, phi: np.ndarray, priors: Priors, impact: np.ndarray | None):
    out = [phi[3] / priors.mu_scatter]
    if rec.tapped:
        out.append(phi[4] / priors.onset_sd)
        if impact is not None:
            s = max(float(np.linalg.norm(impact)), 1e-6)
            out.extend((phi[:3] - impact) / (priors.impact_scatter * s))
    return np.array(out)


@dataclass(frozen=True, eq=False)
class Setup:
    """What every fit of one experiment shares: the records, the nominal model, the camera noise
    ``sigma`` (3,) (m, m, rad), the gyration radius ``rho`` (m) of the twist metric, the priors."""

    recs: list
    nominal: Model
    sigma: np.ndarray
    rho: float
    priors: Priors

    def subset(self, idx) -> "Setup":
        return replace(self, recs=[self.recs[j] for j in idx])


def residuals(setup: Setup, model: Model, phis: list[np.ndarray], prior: bool) -> list[np.ndarray] | None:
    """Each trial's whitened residuals ``r_j`` (see the module notes); None if a slide fails."""
    preds = _slides(model, [_columns(r, p) for r, p in zip(setup.recs, phis)], setup.rho)
    if preds is None:
        return None
    imp = impact_twists(model, setup.recs, setup.rho) if prior else None
    return [np.concatenate([_pose_residual(r, q, setup.sigma),
                            _prior_residual(r, p, setup.priors, imp[j] if prior and r.tapped else None)])
            for j, (r, p, q) in enumerate(zip(setup.recs, phis, preds))]


def _phi_steps(rec: TrialRecord, phi: np.ndarray) -> np.ndarray:
    s = float(np.linalg.norm(phi[:3]))
    h = np.full(rec.n_phi, 1e-3 * s + 1e-6)
    h[3] = 1e-3
    if rec.tapped:
        h[4] = 2e-5
    h[rec.start_pose] = [1e-6, 1e-6, 1e-5]
    return h


def _phi_jacobians(setup: Setup, model: Model, phis: list[np.ndarray], prior: bool, base: list[np.ndarray]):
    """Each trial's dr_j/dphi_j (forward differences in one batch; the start pose's x, y exactly)."""
    cols, index = [], []
    for j, (r, p) in enumerate(zip(setup.recs, phis)):
        h = _phi_steps(r, p)
        x0 = r.start_pose.start
        for k in range(r.n_phi):
            if k in (x0, x0 + 1):
                continue  # a start-pose shift moves every pose by itself
            q = p.copy()
            q[k] += h[k]
            cols.append(_columns(r, q))
            index.append((j, k, h[k]))
    preds = _slides(model, cols, setup.rho)
    if preds is None:
        return None
    imp = impact_twists(model, setup.recs, setup.rho) if prior else None
    jac = [np.zeros((len(b), r.n_phi)) for b, r in zip(base, setup.recs)]
    for (j, k, h), q in zip(index, preds):
        r, p = setup.recs[j], phis[j].copy()
        p[k] += h
        rj = np.concatenate([_pose_residual(r, q, setup.sigma),
                             _prior_residual(r, p, setup.priors, imp[j] if prior and r.tapped else None)])
        jac[j][:, k] = (rj - base[j]) / h
    for j, r in enumerate(setup.recs):
        n, x0 = len(r.tau), r.start_pose.start
        for k, c in ((x0, 0), (x0 + 1, 1)):
            col = np.zeros(len(base[j]))
            col[c: 3 * n: 3] = -1.0 / setup.sigma[c]
            jac[j][:, k] = col
    return jac


# --------------------------------------------------------------------------- the effect parameters
def effect_parameters(names: tuple[str, ...], nominal: Model):
    """(lower, upper, nominal) of the concatenated parameters of effects ``names``."""
    lo, hi, nom = [], [], []
    for n in names:
        e = CATALOGUE[n]
        a, b = e.bounds(nominal)
        lo.append(a)
        hi.append(b)
        nom.append(e.nominal(nominal))
    cat = (lambda v: np.concatenate(v) if v else np.zeros(0))
    return cat(lo), cat(hi), cat(nom)


def with_effects(nominal: Model, names: tuple[str, ...], psi) -> Model:
    """``nominal`` with effects ``names`` at the concatenated parameters ``psi``."""
    out, i = [], 0
    for n in names:
        k = len(CATALOGUE[n].parameters(nominal))
        out.append((n, list(psi[i:i + k])))
        i += k
    return apply_all(nominal, out)


def changes_slides(names) -> bool:
    """Whether any of effects ``names`` acts on the slides (not on the impact alone)."""
    return any(CATALOGUE[n].stage is not Stage.IMPACT for n in names)


@dataclass(frozen=True, eq=False)
class Fit:
    """A converged fit. ``names`` the effects fitted (``()`` the nominal model), ``psi`` (k,) their
    parameters, ``phis`` each trial's nuisance, ``r`` each trial's whitened residuals, ``cost``
    ``sum |r_j|^2`` (the chi-square), ``prior`` whether the impact prior was on; per trial the
    profiled gradients ``g`` (m, k) and Hessians ``H`` (m, k, k) in psi (see the module notes);
    ``phi_cov`` each trial's nuisance covariance (unit noise scale)."""

    names: tuple
    psi: np.ndarray
    model: Model
    phis: list
    r: list
    prior: bool
    g: np.ndarray
    H: np.ndarray
    phi_cov: list
    iterations: int
    A: list = None  # each trial's dr_j/dphi_j at (about) the optimum

    @property
    def chi2_trials(self) -> np.ndarray:
        return np.array([float(r @ r) for r in self.r])

    @property
    def cost(self) -> float:
        return float(np.sum(self.chi2_trials))

    @property
    def dof(self) -> int:
        return int(sum(len(r) for r in self.r)) - int(sum(len(p) for p in self.phis)) - len(self.psi)


def fit(setup: Setup, names: tuple[str, ...] = (), prior: bool = False, psi0=None, phis0=None,
        max_iterations: int = MAX_ITERATIONS, frozen: bool = False, jacobians: list | None = None,
        psi_jacobians: list | None = None) -> Fit:
    """Fit the nuisance of every trial and the parameters of effects ``names`` (none: the nominal
    model) by Levenberg-Marquardt (see the module notes); ``prior`` turns the impact prior on.

    ``frozen`` (nominal fits only): each trial's dr_j/dphi_j is taken once at the start and held
    (Gauss-Newton with a frozen Jacobian: for a start within noise of the optimum, e.g. a
    bootstrap replicate started at its truth). With effects, ``jacobians`` and ``psi_jacobians``
    are each trial's dr_j/dphi_j and dr_j/dpsi at the start if known (the first iteration's)."""
    lo, hi, nom = effect_parameters(names, setup.nominal)
    k = len(nom)
    psi = np.clip(np.asarray(nom if psi0 is None else psi0, float), lo, hi)
    model = with_effects(setup.nominal, names, psi) if k else setup.nominal
    if phis0 is None:
        phis, r = _start(setup, model, prior)
    else:
        phis = [np.array(p, float) for p in phis0]
        r = residuals(setup, model, phis, prior)
    if r is None:
        raise TaptrajError("the fit's first slides cannot be integrated")
    # the Jacobians of the last iteration serve the covariances and the profiled gradients (the
    # last accepted step is small at convergence)
    if k == 0:
        phis, r, it, A = _fit_trials(setup, model, phis, r, prior, max_iterations, frozen)
        B = None
    else:
        psi, model, phis, r, it, A, B = _fit_joint(setup, names, psi, model, phis, r, prior, lo, hi, max_iterations,
                                                   (jacobians, psi_jacobians))
    if A is None or any(a is None for a in A):
        A = _phi_jacobians(setup, model, phis, prior, r)
    if A is None:
        A = [np.zeros((len(x), len(p))) for x, p in zip(r, phis)]
    if k and B is None:
        B = _psi_jacobian(setup, names, psi, model, phis, prior, r, lo, hi)
    g, H, cov = _profiled(A, B, r, k)
    return Fit(tuple(names), psi, model, phis, r, prior, g, H, cov, it, A)


def _start(setup: Setup, model: Model, prior: bool):
    """Each trial's start: the data-driven guess or, for a tapped trial, the twist its impact
    predicts, whichever fits its poses better."""
    first = [r.guess.copy() for r in setup.recs]
    imp = impact_twists(model, setup.recs, setup.rho)
    second = [np.concatenate([imp[j], g[3:]]) if rec.tapped else g
              for j, (rec, g) in enumerate(zip(setup.recs, first))]
    r1, r2 = residuals(setup, model, first, prior), residuals(setup, model, second, prior)
    if r1 is None or r2 is None:
        return (second, r2) if r1 is None else (first, r1)
    pick = _cost(r2) < _cost(r1)
    return ([b if p else a for a, b, p in zip(first, second, pick)],
            [b if p else a for a, b, p in zip(r1, r2, pick)])


def _cost(r) -> np.ndarray:
    return np.array([float(x @ x) for x in r])


def _fit_trials(setup, model, phis, r, prior, max_iterations, frozen=False):
    """The nominal fit: independent trials, each with its own damping; converged ones leave
    (``frozen``: the first iteration's Jacobians held)."""
    phis, r = list(phis), list(r)
    lam = np.full(len(phis), 1e-3)
    moved = np.zeros(len(phis), bool)
    active = list(range(len(phis)))
    jac = [None] * len(phis)
    it = 0
    for it in range(1, max_iterations + 1):
        sub = setup.subset(active)
        if frozen and it > 1:
            A = [jac[j] for j in active]
        else:
            A = _phi_jacobians(sub, model, [phis[j] for j in active], prior, [r[j] for j in active])
        if A is None:
            break
        for j, a in zip(active, A):
            jac[j] = a
        old = _cost([r[j] for j in active])
        for _ in range(6):
            _, steps = _step(A, None, [r[j] for j in active], np.zeros(0), [phis[j] for j in active],
                             lam[active], 0.0, None, None, None)
            new_r = residuals(sub, model, steps, prior)
            if new_r is not None:
                break
            lam[active] *= 10
        if new_r is None:
            break
        new = _cost(new_r)
        still = []
        for i, j in enumerate(active):
            if new[i] < old[i]:
                phis[j], r[j] = steps[i], new_r[i]
                lam[j] /= 3
                moved[j] = True
                if old[i] - new[i] > TOLERANCE + 1e-6 * old[i]:
                    still.append(j)
            else:
                lam[j] *= 10
                if lam[j] < (1.0 if moved[j] else 1e6):  # after a few rejected steps: at the cost's floor
                    still.append(j)
        active = still
        if not active:
            break
    return phis, r, it, jac


def _fit_joint(setup, names, psi, model, phis, r, prior, lo, hi, max_iterations, first=(None, None)):
    """Effect parameters with every trial's nuisance: one damping, steps accepted as a whole
    (``first``: the phi and psi Jacobians at the start, if known)."""
    k = len(psi)
    span = hi - lo
    cost = float(np.sum(_cost(r)))
    lam = np.full(len(phis), 1e-3)
    lam_psi = 1e-3
    it = 0
    A = B = None
    for it in range(1, max_iterations + 1):
        known = it == 1 and first[0] is not None and first[1] is not None
        A = first[0] if known else _phi_jacobians(setup, model, phis, prior, r)
        B = first[1] if known else _psi_jacobian(setup, names, psi, model, phis, prior, r, lo, hi)
        if A is None or B is None:
            A = B = None
            break
        improved = False
        for _ in range(6):
            new_psi, new_phis = _step(A, B, r, psi, phis, lam, lam_psi, lo, hi, span)
            new_model = with_effects(setup.nominal, names, new_psi) if k else setup.nominal
            new_r = residuals(setup, new_model, new_phis, prior)
            if new_r is not None and float(np.sum(_cost(new_r))) <= cost:
                improved = True
                break
            lam, lam_psi = lam * 10, lam_psi * 10
        if not improved:
            break
        psi, phis, r, model = new_psi, new_phis, new_r, new_model
        lam, lam_psi = lam / 3, lam_psi / 3
        new_cost = float(np.sum(_cost(r)))
        done = cost - new_cost <= TOLERANCE + 1e-6 * cost
        cost = new_cost
        if done:
            break
    return psi, model, phis, r, it, A, B


@dataclass(frozen=True)
class Score:
    """What one Gauss-Newton step in an effect's parameters from the nominal fit would bring:
    the chi-square ``decrease`` and the parameters' standard errors ``sd`` there (unit noise
    scale; the resolution of the effect at the nominal)."""

    decrease: float
    sd: np.ndarray
    B: list | None = None  # each trial's dr_j/dpsi at the nominal (what a fit from there starts with)


def score(setup: Setup, f: Fit, names: tuple[str, ...]) -> Score:
    """The :class:`Score` of effects ``names`` at the nominal fit ``f`` (its nuisance profiled
    out; the step clipped to the bounds): one batch of slides per parameter."""
    lo, hi, nom = effect_parameters(names, setup.nominal)
    B = _psi_jacobian(setup, names, nom, f.model, f.phis, f.prior, f.r, lo, hi)
    if B is None:
        return Score(0.0, np.full(len(nom), np.inf))
    g, H, _ = _profiled(f.A, B, f.r, len(nom))
    G, Hs = g.sum(axis=0), H.sum(axis=0)
    d = np.clip(nom - np.linalg.lstsq(Hs, G, rcond=None)[0], lo, hi) - nom
    sd = np.sqrt(np.maximum(np.diag(np.linalg.pinv(0.5 * Hs)), 0.0))
    return Score(float(-(G @ d + 0.5 * d @ Hs @ d)), sd, B)


def _psi_jacobian(setup, names, psi, model, phis, prior, r, lo, hi):
    """dr/dpsi (per trial (n_j, k)) by forward (or, at the upper bound, backward) differences."""
    k = len(psi)
    cols = [np.zeros((len(x), k)) for x in r]
    for i in range(k):
        h = 3e-3 * (hi[i] - lo[i])
        if psi[i] + h > hi[i]:
            h = -h
        q = psi.copy()
        q[i] += h
        m = with_effects(setup.nominal, names, q)
        if changes_slides(names):
            new = residuals(setup, m, phis, prior)
            if new is None:
                return None
        else:  # an impact effect changes the prior only
            imp = impact_twists(m, setup.recs, setup.rho) if prior else None
            new = []
            for j, (rec, p, x) in enumerate(zip(setup.recs, phis, r)):
                n = 3 * len(rec.tau)
                new.append(np.concatenate([x[:n], _prior_residual(rec, p, setup.priors,
                                                                  imp[j] if prior and rec.tapped else None)]))
        for j in range(len(r)):
            cols[j][:, i] = (new[j] - r[j]) / h
    return cols


def _step(A, B, r, psi, phis, lam, lam_psi, lo, hi, span):
    """One damped Gauss-Newton step with the phi blocks eliminated (Schur complement)."""
    k = len(psi)
    S = np.zeros((k, k))
    rhs = np.zeros(k)
    parts = []
    for j, (a, x) in enumerate(zip(A, r)):
        N = a.T @ a
        N = N + lam[j] * np.diag(np.maximum(np.diag(N), 1e-12))
        Ni = np.linalg.pinv(N)
        ga = a.T @ x
        if k:
            b = B[j]
            M = a.T @ b
            S += b.T @ b - M.T @ Ni @ M
            rhs += b.T @ x - M.T @ Ni @ ga
            parts.append((Ni, ga, M))
        else:
            parts.append((Ni, ga, None))
    dpsi = np.zeros(k)
    if k:
        S = S + lam_psi * np.diag(np.maximum(np.diag(S), 1e-12 / span**2))
        dpsi = -np.linalg.lstsq(S, rhs, rcond=None)[0]
        new_psi = np.clip(psi + dpsi, lo, hi)
        dpsi = new_psi - psi
    else:
        new_psi = psi
    new_phis = []
    for p, (Ni, ga, M) in zip(phis, parts):
        d = -Ni @ (ga + (M @ dpsi if M is not None else 0.0))
        new_phis.append(p + d)
    return new_psi, new_phis


def _profiled(A, B, r, k):
    """Per-trial profiled gradient (m, k) and Gauss-Newton Hessian (m, k, k) in psi, and each
    trial's nuisance covariance (A^T A)^-1."""
    m = len(r)
    g, H = np.zeros((m, k)), np.zeros((m, k, k))
    cov = []
    for j, (a, x) in enumerate(zip(A, r)):
        Ni = np.linalg.pinv(a.T @ a)
        cov.append(Ni)
        if k:
            b = B[j]
            Pb = b - a @ (Ni @ (a.T @ b))
            g[j] = 2 * Pb.T @ x
            H[j] = 2 * b.T @ Pb
    return g, H, cov
