"""The diagnosis's measures by hand: the gap's paper terms and channels, the impact statistic's
scatter, the score of an effect whose slides fail, the start of a fit from given parameters."""

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import taptraj.diagnosis.fit as fit_module
import taptraj.diagnosis.statistics as statistics
from taptraj.config import slider_from_blocks
from taptraj.diagnosis.fit import Priors, Setup, fit, record, residuals, score, with_effects
from taptraj.diagnosis.gap import CHANNELS, MIN_ROTATION, measure_gap
from taptraj.diagnosis.measure import measure, pose_noise
from taptraj.model.effects import Model
from taptraj.model.impact import Striker

from test_diagnosis_fit import _translation_trial

ROOT = Path(__file__).resolve().parents[1]


def _recs(*displacements):
    return [SimpleNamespace(m=SimpleNamespace(displacement=np.array(d, float))) for d in displacements]


def test_the_gap_by_hand():
    """Two trials with rho = 0.02 m: one slides 0.1 m along +x turning 0.5 rad, one 0.05 m along +y
    without turning. In their path frames (along, lateral, rho theta) the sizes are
    sqrt(0.1^2 + 0.01^2) and 0.05; the paper's translation error is |along error| / along move,
    the rotation error counts only the trial that turned."""
    rho = 0.02
    recs = _recs((0.1, 0.0, 0.5), (0.0, 0.05, 0.0))
    e = np.array([[1.0, 0.0], [0.0, 1.0]])
    errors = np.array([[0.002, 0.001, 0.0002], [-0.001, 0.0, 0.0]])
    g = measure_gap(errors, recs, e, rho, np.array([True, True]))
    d1 = math.sqrt(0.1**2 + 0.01**2)
    rel = [np.array([0.002, 0.001, 0.0002]) / d1, np.array([-0.001, 0.0, 0.0]) / 0.05]
    assert g.scalar == pytest.approx(math.sqrt((rel[0] @ rel[0] + rel[1] @ rel[1]) / 2), rel=1e-12)
    for k, c in enumerate(CHANNELS):
        assert g.channels[c] == pytest.approx(math.sqrt((rel[0][k] ** 2 + rel[1][k] ** 2) / 2), rel=1e-12)
    assert g.translation_pct == pytest.approx(100 * (0.002 / 0.1 + 0.001 / 0.05) / 2, rel=1e-12)  # 2 %
    assert g.rotation_pct == pytest.approx(100 * 0.0002 / 0.01, rel=1e-12) and g.rotation_trials == 1
    assert g.paper() == {"translation_pct": g.translation_pct, "rotation_pct": g.rotation_pct, "rotation_trials": 1}
    # only the second trial: it did not turn, so there is no rotation term
    g2 = measure_gap(errors, recs, e, rho, np.array([False, True]))
    assert g2.translation_pct == pytest.approx(2.0) and g2.rotation_pct is None and g2.rotation_trials == 0
    assert g2.scalar == pytest.approx(0.02)
    # a turn just below MIN_ROTATION is left out of the rotation term
    g3 = measure_gap(errors, _recs((0.1, 0.0, 0.99 * MIN_ROTATION), (0.0, 0.05, 0.0)), e, rho, np.array([True, True]))
    assert g3.rotation_pct is None
    # no trials: a gap of nothing
    g0 = measure_gap(errors, recs, e, rho, np.array([False, False]))
    assert g0.scalar == 0.0 and g0.channels == {c: 0.0 for c in CHANNELS}
    assert g0.translation_pct == 0.0 and g0.rotation_pct is None and g0.rotation_trials == 0


def test_the_impact_statistic_by_hand(monkeypatch):
    """sum over tapped trials of d^T (C_fit + (impact_scatter |twist|)^2 I)^-1 d, d the fitted
    minus predicted twist (Priors: the impact's scatter is relative to its speed norm);
    untapped trials add nothing, and without taps there is no impact statistic."""
    imp = np.array([[0.3, 0.0, 0.4], [0.0, 0.0, 0.0], [0.6, 0.8, 0.0]])  # |twist| 0.5, -, 1.0
    monkeypatch.setattr(statistics, "impact_twists", lambda model, recs, rho: imp)
    d = [np.array([0.01, -0.02, 0.005]), None, np.array([0.0, 0.03, -0.01])]
    cov = [np.diag([1e-4, 4e-4, 1e-4]), None, np.diag([2e-4, 1e-4, 3e-4])]
    phis = [np.concatenate([imp[0] + d[0], [0.0, 0.0]]), np.zeros(7), np.concatenate([imp[2] + d[2], [0.0, 0.0]])]
    phi_cov = [np.pad(cov[0], (0, 2)), np.zeros((7, 7)), np.pad(cov[2], (0, 2))]
    setup = SimpleNamespace(recs=[SimpleNamespace(tapped=True), SimpleNamespace(tapped=False),
                                  SimpleNamespace(tapped=True)], rho=0.02, priors=Priors(impact_scatter=0.05))
    f = SimpleNamespace(model=None, phis=phis, phi_cov=phi_cov, cost=12.5)
    s = statistics.stage_statistics(f, setup)
    want = sum(float(np.sum(d[j] ** 2 / (np.diag(cov[j]) + (0.05 * speed) ** 2))) for j, speed in ((0, 0.5), (2, 1.0)))
    assert s.sliding == 12.5 and s.impact == pytest.approx(want, rel=1e-12) and s.total == pytest.approx(12.5 + want)
    untapped = SimpleNamespace(recs=[SimpleNamespace(tapped=False)] * 3, rho=0.02, priors=Priors())
    assert statistics.stage_statistics(f, untapped).impact is None


@pytest.fixture(scope="module")
def analytic_setup():
    """Constant-deceleration slides of a disk (the nominal model is their truth)."""
    sl = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    model = Model(sl, Striker(mass=0.1, mu=0.3, restitution=0.5))
    trials = [_translation_trial(v0, 0.3, seed=20 + k) for k, v0 in enumerate((0.4, 0.2))]
    sigma = pose_noise(trials, sl.rho)
    return Setup([record(measure(tr, sl.rho, sigma=sigma), sl.rho) for tr in trials], model, sigma, sl.rho,
                 Priors(mu_scatter=0.2))


def test_an_effect_whose_slides_fail_scores_nothing(analytic_setup, monkeypatch):
    """When the slides of a stepped effect cannot be integrated (residuals None) the score test
    offers no decrease and no resolution (infinite standard errors), rather than a number."""
    nominal = fit(analytic_setup)
    good = score(analytic_setup, nominal, ("velocity_friction",))
    assert math.isfinite(good.decrease) and np.all(np.isfinite(good.sd)) and good.B is not None
    monkeypatch.setattr(fit_module, "residuals", lambda *a, **k: None)
    s = score(analytic_setup, nominal, ("velocity_friction",))
    assert s.decrease == 0.0 and s.sd.shape == (1,) and np.all(np.isinf(s.sd)) and s.B is None


def test_a_fit_from_given_parameters_starts_from_their_model(analytic_setup):
    """Given ``psi0`` and no iterations, the fit's residuals are those of the model with the effect
    at ``psi0`` (not the nominal one), evaluated independently here."""
    names = ("velocity_friction",)
    nominal = fit(analytic_setup)
    psi0 = np.array([0.8])
    f = fit(analytic_setup, names, psi0=psi0, phis0=nominal.phis, max_iterations=0)
    assert f.psi == pytest.approx(psi0)
    model = with_effects(analytic_setup.nominal, names, psi0)
    r = residuals(analytic_setup, model, [np.asarray(p, float) for p in nominal.phis], False)
    assert f.cost == pytest.approx(sum(float(x @ x) for x in r), rel=1e-9)
    r_nominal = residuals(analytic_setup, analytic_setup.nominal, [np.asarray(p, float) for p in nominal.phis], False)
    assert abs(f.cost - sum(float(x @ x) for x in r_nominal)) > 1e-3 * f.cost  # the effect shows at psi0


def test_a_nominal_fit_with_the_impact_prior_keeps_it_in_its_residuals(analytic_setup):
    """With the impact prior on, the fitted residuals are the poses' and the prior's, as
    :func:`residuals` evaluates them again at the fitted nuisance (every accepted step included
    the prior)."""
    f = fit(analytic_setup, prior=True)
    again = residuals(analytic_setup, f.model, f.phis, True)
    without = residuals(analytic_setup, f.model, f.phis, False)
    for rec, r, a, w in zip(analytic_setup.recs, f.r, again, without):
        assert len(r) == len(a) > len(w) >= 3 * len(rec.tau)
        # whitened, in noise sigmas: the fit's slides are batched, these one by one (to 1.4e-6 since
        # the rest pose is a fitted nuisance); a prior row left out would differ by O(1)
        assert r == pytest.approx(a, abs=1e-5)


def test_an_impact_effect_changes_only_the_impact_prior(analytic_setup):
    """An impact effect (the striker's restitution) leaves every slide as it is: its Jacobian is
    zero in the pose rows; without the impact prior it offers no decrease at all, with it the
    prior rows of the tapped trials move."""
    names = ("impact_restitution",)
    off = fit(analytic_setup)
    s_off = score(analytic_setup, off, names)
    assert s_off.decrease == pytest.approx(0.0, abs=1e-12)
    for rec, b in zip(analytic_setup.recs, s_off.B):
        assert np.all(b == 0.0)
    on = fit(analytic_setup, prior=True)
    s_on = score(analytic_setup, on, names)
    for rec, b in zip(analytic_setup.recs, s_on.B):
        n = 3 * len(rec.tau)
        assert np.all(b[:n] == 0.0) and np.any(b[n:] != 0.0)


def test_a_fit_from_parameters_beyond_their_bounds_starts_at_the_bounds(analytic_setup):
    """The catalogue's bounds hold for a start given outside them: clipped at both ends."""
    from taptraj.model.effects import CATALOGUE

    names = ("velocity_friction",)
    lo, hi = CATALOGUE["velocity_friction"].bounds(analytic_setup.nominal)
    nominal = fit(analytic_setup)
    for start, end in ((hi[0] + 5.0, hi[0]), (lo[0] - 5.0, lo[0])):
        f = fit(analytic_setup, names, psi0=[start], phis0=nominal.phis, max_iterations=0)
        assert f.psi == pytest.approx([end])


def test_an_untapped_trial_is_recorded_from_its_slide_start():
    """An untapped trial (slide_start 0.05 s, 100 Hz): the fit sees the samples from the first at
    or after the start, times from there, and starts from that sample's pose."""
    from taptraj.diagnosis.experiment import Trial

    t = np.arange(0.0, 0.3, 0.01)
    x = np.where(t < 0.05, 0.0, np.minimum(0.4 * (t - 0.05) - 1.47 * (t - 0.05) ** 2, 0.4**2 / (4 * 1.47)))
    pose = np.column_stack([x + 0.1, np.full_like(t, -0.02), np.full_like(t, 0.3)])
    start = 0.055  # between samples: the first one used is at 0.06 s
    tr = Trial("u", Path("u.csv"), t, pose, None, start)
    rho = 0.035
    sigma = np.array([1e-4, 1e-4, 1e-3])
    m = measure(tr, rho, sigma=sigma)
    assert m.start == start and m.sigma == pytest.approx(sigma) and m.moved
    assert len(m.profile_t) == len(m.profile_speed) == len(m.profile_omega) > 0
    rec = record(m, rho)
    first = 6
    assert rec.tau == pytest.approx(t[first:] - start) and rec.tau[0] > 0
    assert rec.poses == pytest.approx(pose[first:]) and rec.pose0 == pytest.approx(pose[first])
    assert rec.guess[4:7] == pytest.approx(pose[first]) and not rec.tapped and rec.n_phi == 7


def test_the_noise_scale_of_white_noise_is_its_sigma():
    """Second differences of white noise of sd s have sd sqrt(6) s; their median absolute deviation
    times 1.4826 estimates that: 20000 samples of sd 1e-4 give 1e-4 within 3 %, and a parabola
    (constant second difference: a uniform deceleration) adds nothing."""
    from taptraj.diagnosis.measure import noise_scale

    rng = np.random.default_rng(5)
    t = np.arange(20000) / 500.0
    q = 0.4 * t - 1.47 * t**2 + rng.normal(0.0, 1e-4, len(t))
    assert noise_scale(q) == pytest.approx(1e-4, rel=0.03)
    assert noise_scale(q[:3]) == 0.0


def test_the_end_to_end_error_of_a_central_tap_by_hand(analytic_setup):
    """The analytic trials' tap strikes the disk's rim head-on through its centre at 0.3 m/s: by
    momentum and restitution the disk leaves at (1 + e) m_s v_s / (m_s + M) = 0.15 m/s without
    spin, and slides v^2 / (2 mu g) along +x. The end-to-end error is that rest pose minus the
    measured one, in the path frame (along +x here; rotation times rho)."""
    from taptraj.diagnosis.gap import end_to_end

    from cases import G

    v = (1 + 0.5) * 0.1 * 0.3 / (0.1 + 0.2)
    d = v**2 / (2 * 0.3 * G)
    recs, rho = analytic_setup.recs, analytic_setup.rho
    e = np.array([[1.0, 0.0]] * len(recs))
    err = end_to_end(analytic_setup.nominal, recs, e, rho)
    for rec, row in zip(recs, err):
        measured = rec.m.final_pose
        assert row == pytest.approx([d - measured[0], -measured[1], -rho * measured[2]], abs=2e-6)


def test_the_null_p_value_loses_the_fitted_degrees_of_freedom():
    """P(scale chi2(dof - k) >= value) against scipy's chi-square survival function (an independent
    evaluation): fitting k parameters away leaves dof - k, never fewer than 0.5."""
    from scipy.stats import chi2

    from taptraj.diagnosis.statistics import Null

    n = Null(scale=2.0, dof=10.0, replicates=100)
    assert n.p_value(24.0) == pytest.approx(chi2.sf(12.0, 10.0), rel=1e-10)
    assert n.p_value(24.0, less_dof=3.0) == pytest.approx(chi2.sf(12.0, 7.0), rel=1e-10)
    assert n.p_value(3.0, less_dof=20.0) == pytest.approx(chi2.sf(1.5, 0.5), rel=1e-10)


def test_synth_writes_into_an_empty_folder_that_exists(tmp_path):
    """A folder made beforehand (empty) is the experiment's folder: six trials (the fewest a
    diagnosis takes), their files in it."""
    import yaml

    from taptraj.diagnosis.experiment import load_experiment
    from taptraj.diagnosis.synth import SynthSettings, synthesize

    blocks = yaml.safe_load((ROOT / "problems" / "disk_tap.yaml").read_text())
    out = tmp_path / "made"
    out.mkdir()
    synthesize(out, blocks, [], SynthSettings(trials=6), seed=3)
    exp = load_experiment(out)
    assert len(exp.trials) == 6 and all(tr.file.parent == out for tr in exp.trials)
