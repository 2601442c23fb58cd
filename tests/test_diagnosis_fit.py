"""The whole-trial fit against physics: analytic slides, the scaling of time, the leave-out step."""

import math
from pathlib import Path

import numpy as np
import pytest

from cases import G
from taptraj.config import slider_from_blocks
from taptraj.diagnosis.experiment import Tap, Trial
from taptraj.diagnosis.fit import RTOL, Priors, Setup, _slides, fit, record
from taptraj.diagnosis.measure import measure, pose_noise
from taptraj.diagnosis.statistics import Null, holm
from taptraj.model.effects import Model
from taptraj.model.impact import Striker
from taptraj.model.slider import Slider
from taptraj.model.sliding import slide


def test_the_friction_factor_is_a_scaling_of_time():
    """A square (not axisymmetric) with mu e^l: the fit's nominal slide from V e^(-l/2) at time
    t e^(l/2) is the slide integrated with the larger mu itself."""
    sl = slider_from_blocks({"shape": "square", "side": 0.06, "mass": 0.2}, {"mu": 0.3})
    ell, v = math.log(1.2), np.array([0.25, 0.1, 0.035 * 6.0])  # (vx, vy, rho omega) with rho ~ 0.035
    rho = 0.035
    times = np.linspace(0.0, 0.12, 13)
    pose0 = np.array([0.01, -0.02, 0.3])
    got = _slides(Model(sl), [(v, pose0, ell, times)], rho)[0]
    heavy = Slider(sl.body, sl.mu * 1.2, sl.torque_scale, sl.g, sl.friction)
    ref = slide(heavy, v[:2], v[2] / rho, pose0, rtol=1e-10).sample(times=times).pose
    # the fit integrates at RTOL (its error ~1e-5 m / rad here, far below any camera's noise); a
    # wrong scaling (e^l instead of e^(l/2)) would be off by millimetres
    assert got == pytest.approx(ref, abs=3 * RTOL)


def _translation_trial(v0, mu_true, rate=500.0, noise=1e-4, seed=0):
    """A disk struck head-on, sliding at the constant deceleration mu g (no model involved)."""
    t_tap = 0.02
    t_stop = v0 / (mu_true * G)
    t = np.arange(0, t_tap + t_stop + 0.05, 1 / rate)
    tau = np.clip(t - t_tap, 0.0, t_stop)
    x = v0 * tau - mu_true * G * tau**2 / 2
    rng = np.random.default_rng(seed)
    pose = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)]) + rng.normal(0, noise, (len(t), 3)) * [1, 1, 0.1]
    tap = Tap(np.array([-0.05, 0.0]), np.array([1.0, 0.0]), np.array([0.3, 0.0]), t_tap)
    return Trial(f"t{seed}", Path(f"t{seed}.csv"), t, pose, tap, t_tap, np.zeros(3))


def test_whole_trial_fit_recovers_an_analytic_slide():
    """Twist and friction factor of constant-deceleration slides, long and a few millimetres short."""
    sl = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    model = Model(sl, Striker(mass=0.1, mu=0.3, restitution=0.5))
    cases = [(0.4, 0.3 * 1.06), (0.3, 0.3 / 1.04), (0.08, 0.3), (0.05, 0.3 * 1.02)]
    trials = [_translation_trial(v0, mu, seed=k) for k, (v0, mu) in enumerate(cases)]
    sigma = pose_noise(trials, sl.rho)
    assert sigma[0] == pytest.approx(1e-4, rel=0.25)
    recs = [record(measure(tr, sl.rho, sigma=sigma), sl.rho) for tr in trials]
    f = fit(Setup(recs, model, sigma, sl.rho, Priors(mu_scatter=0.2)))
    for (v0, mu), phi, cov in zip(cases, f.phis, f.phi_cov):
        sd = np.sqrt(np.diag(cov))
        assert abs(phi[0] - v0) < 4 * sd[0] + 1e-4 and abs(phi[1]) < 4 * sd[1] + 1e-4
        assert abs(phi[3] - math.log(mu / 0.3)) < 4 * sd[3] + 0.01
    # the residuals are the camera's noise, no more: per coordinate (true sd / assumed sd)^2, the
    # heading's true 1e-5 rad lying below the assumed floor
    true = np.array([1e-4, 1e-4, 1e-5])
    assert f.cost / f.dof == pytest.approx(np.mean((true / sigma) ** 2), rel=0.15)


def test_null_and_holm():
    """A scaled chi-square fitted by moments returns its own scale and dof; Holm's step-down."""
    rng = np.random.default_rng(1)
    x = 2.5 * rng.chisquare(40, 4000)
    n = Null.from_samples(x)
    assert n.scale == pytest.approx(2.5, rel=0.1) and n.dof == pytest.approx(40, rel=0.1)
    assert 0.4 < n.p_value(n.mean) < 0.6 and n.p_value(3 * n.mean) < 1e-6
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])


def test_fitting_an_effect_the_data_lack_buys_no_more_than_chance():
    """Constant-deceleration slides (the nominal model is the truth) fitted with one more parameter
    (velocity-dependent friction): the nested fit is at least as good, and its improvement, a
    likelihood-ratio statistic ~ chi2(1) under the truth, stays below 16 (about 4 sigma)."""
    sl = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    model = Model(sl, Striker(mass=0.1, mu=0.3, restitution=0.5))
    trials = [_translation_trial(v0, 0.3, seed=10 + k) for k, v0 in enumerate((0.4, 0.3, 0.15))]
    sigma = pose_noise(trials, sl.rho)
    setup = Setup([record(measure(tr, sl.rho, sigma=sigma), sl.rho) for tr in trials], model, sigma, sl.rho,
                  Priors(mu_scatter=0.2))
    nominal, extended = fit(setup), fit(setup, ("velocity_friction",))
    assert extended.names == ("velocity_friction",) and len(extended.psi) == 1
    assert extended.cost <= nominal.cost * (1 + 1e-6)
    assert nominal.cost - extended.cost < 16


def test_a_replicate_fit_with_its_jacobians_frozen_at_its_truth_reaches_the_same_minimum():
    """The bootstrap's replicate fit (Jacobians taken at its truth and held) against the
    same fit with its Jacobians recomputed every iteration: the sliding statistic (a minimum)
    agrees to 5% of the null's own spread (sqrt(2 dof) for a chi-square), the impact statistic
    (whose twist covariance is then the one at the truth, not at the estimate: asymptotically the
    same) to 20%, replicate by replicate."""
    from taptraj.diagnosis.statistics import BOOTSTRAP_ITERATIONS, replicate, stage_statistics

    sl = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    model = Model(sl, Striker(mass=0.1, mu=0.3, restitution=0.5))
    trials = [_translation_trial(v0, 0.3, seed=k) for k, v0 in enumerate((0.4, 0.25, 0.08))]
    sigma = pose_noise(trials, sl.rho)
    setup = Setup([record(measure(tr, sl.rho, sigma=sigma), sl.rho) for tr in trials], model, sigma, sl.rho, Priors())
    nominal = fit(setup)
    for seed in range(3):
        rep, truths = replicate(setup, nominal, seed)
        a = stage_statistics(fit(rep, phis0=truths, max_iterations=BOOTSTRAP_ITERATIONS), rep)
        b = stage_statistics(fit(rep, phis0=truths, max_iterations=BOOTSTRAP_ITERATIONS,
                                 frozen=True), rep)
        spread = math.sqrt(2 * nominal.dof)
        assert abs(a.sliding - b.sliding) < 0.05 * spread
        assert abs(a.impact - b.impact) < 0.2 * math.sqrt(2 * 3 * len(trials))


def test_the_rest_pose_before_the_tap_is_fitted_not_taken_from_the_stated_median():
    """Constant-deceleration slides from the rest pose (0, 0, 0) whose stated pre-tap median is
    3 noise sigmas off in x and y: the whole-trial fit puts the rest pose back at the truth
    (within 4 of its standard errors), from the samples before the tap and the slide together."""
    sl = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    model = Model(sl, Striker(mass=0.1, mu=0.3, restitution=0.5))
    trials = []
    for k, v0 in enumerate((0.3, 0.12)):
        tr = _translation_trial(v0, 0.3, seed=20 + k)
        trials.append(Trial(tr.id, tr.file, tr.t, tr.pose, tr.tap, tr.start, np.array([3e-4, -3e-4, 0.0])))
    sigma = pose_noise(trials, sl.rho)
    recs = [record(measure(tr, sl.rho, sigma=sigma), sl.rho) for tr in trials]
    assert all(len(r.tau) == len(r.trial.t) for r in recs)  # every sample, the rest before the tap too
    f = fit(Setup(recs, model, sigma, sl.rho, Priors(mu_scatter=0.2)))
    for rec, phi, cov in zip(recs, f.phis, f.phi_cov):
        sd = np.sqrt(np.diag(cov))[rec.start_pose]
        assert sd[0] < 1e-4  # constrained by the data: the noise is 1e-4 per sample
        assert np.all(np.abs(phi[rec.start_pose][:2]) < 4 * sd[:2] + 1e-6)


def _fit_with_scores(g, H):
    from taptraj.diagnosis.fit import Fit

    m, k = g.shape
    return Fit((), np.zeros(k), None, [], [], False, g, H, [], 0)


def test_sigmas_are_the_wider_of_gauss_newton_and_the_trial_clustered_sandwich():
    """Per-trial profiled gradients whose spread matches the information give the Gauss-Newton
    sigma; a spread twice as wide (a model error or a nonlinearity the information misses) gives
    twice the sigma, the sandwich's; no spread at all leaves the Gauss-Newton one at the noise scale."""
    from taptraj.diagnosis.statistics import sigma_of

    rng = np.random.default_rng(3)
    m, h = 4000, 2.0  # H_j = 2 J_j^T J_j with J_j^T J_j = 1; g_j = 2 J_j^T r_j ~ N(0, 2 H_j)
    H = np.full((m, 1, 1), h)
    gn = 1 / math.sqrt(0.5 * h * m)
    honest = _fit_with_scores(rng.normal(0, math.sqrt(2 * h), (m, 1)), H)
    assert sigma_of(honest, 1.0)[0] == pytest.approx(gn, rel=0.05)
    wide = _fit_with_scores(rng.normal(0, 2 * math.sqrt(2 * h), (m, 1)), H)
    assert sigma_of(wide, 1.0)[0] == pytest.approx(2 * gn, rel=0.05)
    assert sigma_of(_fit_with_scores(np.zeros((m, 1)), H), 4.0)[0] == pytest.approx(2 * gn)
