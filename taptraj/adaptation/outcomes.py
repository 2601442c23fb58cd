"""The targeted fit: an effect's parameters from where the observed taps left the object.

The diagnosis (:func:`~taptraj.diagnosis.diagnose.diagnose`) fits every filmed slide with its
twist free, so on short taps an effect on the rotation (the paper's torque scale) is partly
absorbed by the free twists and the diagnosis may say ``unexplained`` with the right effect first
in its ranking. The planner needs less: the rest pose each commanded tap leads to. So the loop
takes the diagnosis's candidates (the named effect or pair; else its best-ranked effects) and fits
each one's parameters to the **outcomes** of the taps: the commanded tap fired through the impact
model (the known tap's predicted twist, not a free one) from the observed start pose, against the
observed rest pose, residuals relative to the observed move (:func:`residuals`). A candidate is
used only when it predicts held-out taps better than the nominal model, significantly
(:func:`fit_outcomes`: leave-one-tap-out errors from the fit's hat matrix, a paired z-test).

Poses footprint-centre ``(x, y, theta)`` in the world frame, m and rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from taptraj.config.effects import EffectSpec, apply_effects
from taptraj.errors import TaptrajError
from taptraj.model.device import Command, simulate_command
from taptraj.model.effects import Model, effect

#: the relative residuals' floors: moves below 0.5 mm and turns below 0.5 degree count as these
POSITION_FLOOR = 5e-4
HEADING_FLOOR = math.radians(0.5)
#: a candidate is used when its held-out error beats the nominal's by this many standard errors
Z_ACCEPT = 2.0
#: the slides' integration tolerance in the fit (the finite-difference steps are far above it)
RTOL = 1e-8


@dataclass(frozen=True)
class Outcome:
    """One observed tap: the ``command``, the observed start ``pose0`` (3,) and rest ``rest`` (3,)."""

    command: Command
    pose0: np.ndarray
    rest: np.ndarray


@dataclass(frozen=True, eq=False)
class OutcomeFit:
    """One candidate fitted to the outcomes: ``pairs`` ``(name, values)`` with every parameter,
    ``sigma`` their standard errors (same keys), ``cost`` and ``nominal_cost`` the mean
    leave-one-out squared relative error per tap, ``z`` the paired z of the improvement,
    ``accepted`` whether it beats the nominal model (``z >= Z_ACCEPT``)."""

    pairs: tuple
    sigma: dict
    cost: float
    nominal_cost: float
    z: float

    @property
    def accepted(self) -> bool:
        return bool(self.z >= Z_ACCEPT and self.cost < self.nominal_cost)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(n for n, _ in self.pairs)


def outcome_of_film(command: Command, t, poses, t_tap: float, tail: float) -> Outcome:
    """The :class:`Outcome` of a filmed tap: the mean of the frames before ``t_tap`` and of those
    in the last ``tail`` s (at rest)."""
    t, poses = np.asarray(t), np.asarray(poses)
    before, after = t < t_tap, t >= t[-1] - 0.8 * tail
    return Outcome(command, poses[before].mean(axis=0), poses[after].mean(axis=0))


def _wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def residuals(slider, device, outcomes) -> np.ndarray:
    """(3 N,) each tap's predicted minus observed rest pose, x and y in units of the observed move
    (at least :data:`POSITION_FLOOR`), theta in units of the observed turn (at least
    :data:`HEADING_FLOOR`): the one-tap prediction error in the loop's sense. A tap the model
    says misses counts as the whole move (1 per component)."""
    out = np.empty((len(outcomes), 3))
    for i, o in enumerate(outcomes):
        move = o.rest - o.pose0
        scale = np.array([max(math.hypot(move[0], move[1]), POSITION_FLOOR)] * 2
                         + [max(abs(_wrap(move[2])), HEADING_FLOOR)])
        try:
            pred = simulate_command(slider, device, o.command, o.pose0, rtol=RTOL).final_pose
            d = np.array([pred[0] - o.rest[0], pred[1] - o.rest[1], _wrap(pred[2] - o.rest[2])])
        except TaptrajError:  # the model puts the command off the object
            d = np.abs(move) + scale
        out[i] = d / scale
    return out.ravel()


def _model(nominal, pairs):
    slider, device, _ = apply_effects(nominal.slider, nominal.device,
                                      [EffectSpec(name=n, values=dict(v)) for n, v in pairs])
    return slider, device


def _loo_costs(r: np.ndarray, J: np.ndarray | None) -> np.ndarray:
    """(N,) each tap's squared residual with that tap left out of the fit (the hat matrix's
    per-tap 3x3 blocks; ``J`` None: nothing fitted)."""
    e = r.reshape(-1, 3)
    if J is None:
        return (e ** 2).sum(axis=1)
    G = np.linalg.pinv(J.T @ J)
    out = np.empty(len(e))
    for i in range(len(e)):
        Ji = J[3 * i:3 * i + 3]
        H = Ji @ G @ Ji.T
        try:
            ei = np.linalg.solve(np.eye(3) - H, e[i])
        except np.linalg.LinAlgError:
            ei = e[i] * 1e3
        out[i] = ei @ ei
    return out


def fit_candidate(nominal, outcomes, names, start=None) -> OutcomeFit:
    """Fit the effects ``names`` (one, or a pair) to the ``outcomes`` on the problem ``nominal``
    (its slider and device), from ``start`` (``{name: {param: value}}``, e.g. the diagnosis's
    values; default the nominal parameters) within the catalogue's bounds."""
    base = Model(nominal.slider, nominal.device.striker)
    layout = []  # (effect, parameter) per free parameter
    x0, lo, hi = [], [], []
    for n in names:
        e = effect(n)
        for p, nom, a, b in zip(e.parameters(base), e.nominal(base), *e.bounds(base)):
            layout.append((n, p.name))
            v = float((start or {}).get(n, {}).get(p.name, nom))
            span = b - a
            lo.append(a + 1e-3 * span)
            hi.append(b - 1e-3 * span)
            x0.append(min(max(v, lo[-1]), hi[-1]))
    lo, hi, x0 = np.array(lo), np.array(hi), np.array(x0)

    def pairs_of(x):
        d: dict = {n: {} for n in names}
        for (n, p), v in zip(layout, x):
            d[n][p] = float(v)
        return tuple((n, d[n]) for n in names)

    def fun(x):
        return residuals(*_model(nominal, pairs_of(x)), outcomes)

    r0 = residuals(nominal.slider, nominal.device, outcomes)
    sol = least_squares(fun, x0, bounds=(lo, hi), x_scale=(hi - lo) / 10, diff_step=1e-4, max_nfev=20 * len(x0))
    J = sol.jac
    c0, c1 = _loo_costs(r0, None), _loo_costs(sol.fun, J)
    diff = c0 - c1
    se = diff.std(ddof=1) / math.sqrt(len(diff)) if len(diff) > 1 else math.inf
    z = float(diff.mean() / se) if se > 0 else (math.inf if diff.mean() > 0 else 0.0)
    dof = max(len(sol.fun) - len(x0), 1)
    cov = np.linalg.pinv(J.T @ J) * (2 * sol.cost / dof)
    sig: dict = {n: {} for n in names}
    for (n, p), s in zip(layout, np.sqrt(np.maximum(np.diag(cov), 0))):
        sig[n][p] = float(s)
    return OutcomeFit(pairs_of(sol.x), sig, float(c1.mean()), float(c0.mean()), z)


def fit_outcomes(nominal, outcomes, candidates, usable=None) -> tuple[OutcomeFit | None, list[OutcomeFit]]:
    """Fit each candidate (``(names, start)``) to the outcomes; the best accepted one by held-out
    cost for which ``usable(fit)`` holds (e.g. the planner can plan on it; None: keep the nominal
    model), and every fit."""
    fits = []
    for names, start in candidates:
        try:
            fits.append(fit_candidate(nominal, outcomes, tuple(names), start))
        except (TaptrajError, ValueError, np.linalg.LinAlgError):  # a model the fit cannot take
            continue
    ok = sorted((f for f in fits if f.accepted), key=lambda f: f.cost)
    return next((f for f in ok if usable is None or usable(f)), None), fits
