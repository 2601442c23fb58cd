"""The targeted fit: an effect's parameters from where the observed taps left the object.

The diagnosis (:func:`~taptraj.diagnosis.diagnose.diagnose`) fits every filmed slide with its
twist free, so on short taps an effect on the rotation (the paper's torque scale) is partly
absorbed by the free twists and the diagnosis may say ``unexplained`` with the right effect first
in its ranking. The planner needs less: the rest pose each commanded tap leads to. So the loop
takes the diagnosis's candidates (the named effect or pair; else its best-ranked effects) and fits
each one's parameters to the **outcomes** of the taps: the commanded tap fired through the impact
model (the known tap's predicted twist, not a free one) from the observed start pose, against the
observed rest pose. The residuals are **whitened** by each tap's expected scatter
(:func:`whiteners`): the world's per-tap scatter the robot expects (``plant.scatter``: table and
striker friction, torque, restitution, the device's placement error) carried through that tap's
prediction by finite differences, plus the camera's noise on the two rest poses measured from the
still frames. A tap whose turn is mostly the device's placement error (a small lever arm) then
weighs little, one whose turn is mostly the effect weighs much. Without a scatter the residuals
are relative to the observed move (:func:`residuals`). A candidate is used only when it predicts
held-out taps better than the nominal model, significantly (:func:`fit_outcomes`:
leave-one-tap-out errors from the fit's hat matrix, a paired z-test).

Poses footprint-centre ``(x, y, theta)`` in the world frame, m and rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from taptraj.config.effects import EffectSpec, apply_effects
from taptraj.errors import TaptrajError
from taptraj.experiments.plant import ScatterSpec
from taptraj.geometry import wrap_angle
from taptraj.model.device import Command, simulate_command
from taptraj.model.effects import Model, apply_all, effect

#: the relative residuals' floors: moves below 0.5 mm and turns below 0.5 degree count as these
POSITION_FLOOR = 5e-4
HEADING_FLOOR = math.radians(0.5)
#: a candidate is used when its held-out error beats the nominal's by this many standard errors
Z_ACCEPT = 2.0
#: the slides' integration tolerance in the fit (the finite-difference steps are far above it)
RTOL = 1e-8
#: a one-parameter effect fitted without a start value starts from the best of this many values
#: across its bounds (and its nominal one): a rest pose can be far from linear in it
GRID = 7


#: the whitening's floor on a tap's rest-pose scatter (m, m, rad): no tap is trusted beyond it
SCATTER_FLOOR = np.array([1e-5, 1e-5, math.radians(0.01)])


@dataclass(frozen=True)
class Outcome:
    """One observed tap: the ``command``, the observed start ``pose0`` (3,) and rest ``rest`` (3,);
    ``noise`` (3,) the 1-sigma camera error of ``rest - pose0`` (m, m, rad; None: unknown)."""

    command: Command
    pose0: np.ndarray
    rest: np.ndarray
    noise: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class OutcomeFit:
    """One candidate fitted to the outcomes: ``pairs`` ``(name, values)`` with every parameter,
    ``sigma`` their standard errors (same keys), ``cost`` and ``nominal_cost`` the mean
    leave-one-out squared relative error per tap (:func:`residuals`' relative units; ``loo`` (N,)
    each tap's), ``z`` the paired z of the improvement, ``at_bound`` the ``effect.parameter``
    names fitted at a bound of the catalogue's range (the optimum lies outside it: the effect is
    not what the world differs in), ``accepted`` whether it beats the nominal model
    (``z >= Z_ACCEPT``) with no parameter at a bound."""

    pairs: tuple
    sigma: dict
    cost: float
    nominal_cost: float
    z: float
    loo: np.ndarray | None = None
    at_bound: tuple = ()

    @property
    def accepted(self) -> bool:
        return bool(self.z >= Z_ACCEPT and self.cost < self.nominal_cost and not self.at_bound)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(n for n, _ in self.pairs)


def outcome_of_film(command: Command, t, poses, t_tap: float, tail: float) -> Outcome:
    """The :class:`Outcome` of a filmed tap: the mean of the frames before ``t_tap`` and of those
    in the last ``tail`` s (at rest); its ``noise`` from the still frames' scatter."""
    t, poses = np.asarray(t), np.asarray(poses)
    before, after = t < t_tap, t >= t[-1] - 0.8 * tail
    var = sum(poses[m].var(axis=0, ddof=1) / m.sum() for m in (before, after) if m.sum() > 1)
    return Outcome(command, poses[before].mean(axis=0), poses[after].mean(axis=0), np.sqrt(var))


def _relative_scale(o: Outcome) -> np.ndarray:
    move = o.rest - o.pose0
    return np.array([max(math.hypot(move[0], move[1]), POSITION_FLOOR)] * 2 + [max(abs(wrap_angle(move[2])), HEADING_FLOOR)])


def residuals(slider, device, outcomes, whiten=None) -> np.ndarray:
    """(3 N,) each tap's predicted minus observed rest pose: without ``whiten``, x and y in units
    of the observed move (at least :data:`POSITION_FLOOR`), theta in units of the observed turn
    (at least :data:`HEADING_FLOOR`), the one-tap prediction error in the loop's sense; with
    ``whiten`` (N, 3, 3, :func:`whiteners`) the absolute difference (m, m, rad) times each tap's
    whitening matrix (units of its expected scatter). A tap the model says misses counts as its
    whole move plus the floors."""
    out = np.empty((len(outcomes), 3))
    for i, o in enumerate(outcomes):
        scale = _relative_scale(o)
        try:
            pred = simulate_command(slider, device, o.command, o.pose0, rtol=RTOL).final_pose
            d = np.array([pred[0] - o.rest[0], pred[1] - o.rest[1], wrap_angle(pred[2] - o.rest[2])])
        except TaptrajError:  # the model puts the command off the object
            d = np.abs(o.rest - o.pose0) + scale
        out[i] = d / scale if whiten is None else whiten[i] @ d
    return out.ravel()


def _scatter_steps(scatter: ScatterSpec, striker) -> list:
    """The per-tap scatter's 1-sigma steps, each ``(effects, device offset (3,))``: what the
    plant (:meth:`~taptraj.experiments.plant.Plant.draw`) varies from tap to tap."""
    z = np.zeros(3)
    steps = [([("support_friction", {"mu_ratio": math.exp(scatter.mu)})], z),
             ([("torque_scale", {"scale": math.exp(scatter.torque_scale)})], z)]
    if striker is not None:
        steps += [([("impact_friction", {"mu": min(striker.mu * math.exp(scatter.striker_mu), 2.0)})], z),
                  ([("impact_restitution", {"restitution": min(striker.restitution + scatter.restitution, 1.0)})], z)]
    steps += [([], np.array([scatter.device_position, 0, 0])), ([], np.array([0, scatter.device_position, 0])),
              ([], np.array([0, 0, scatter.device_heading]))]
    nonzero = [scatter.mu, scatter.torque_scale] + ([scatter.striker_mu, scatter.restitution] if striker else []) + \
        [scatter.device_position] * 2 + [scatter.device_heading]
    return [s for s, v in zip(steps, nonzero) if v > 0]


def whiteners(slider, device, outcomes, scatter: ScatterSpec) -> np.ndarray:
    """(N, 3, 3) each tap's whitening matrix ``L^-1`` (``C = L L^T``): ``C`` the covariance of
    its rest pose (m, m, rad) the model predicts under the per-tap ``scatter`` (each source's
    1-sigma step through the prediction, one finite difference each), plus the outcome's camera
    noise and :data:`SCATTER_FLOOR`. A tap the model cannot fire gets its relative scale."""
    model = Model(slider, device.striker)
    steps = _scatter_steps(scatter, device.striker)
    out = np.empty((len(outcomes), 3, 3))
    for i, o in enumerate(outcomes):
        C = np.diag(SCATTER_FLOOR ** 2 + (o.noise ** 2 if o.noise is not None else 0.0))
        try:
            base = simulate_command(slider, device, o.command, o.pose0, rtol=RTOL).final_pose
            for pairs, offset in steps:
                m = apply_all(model, pairs) if pairs else model
                cmd = Command(np.asarray(o.command.pose, float) + offset, float(o.command.speed))
                d = simulate_command(m.slider, replace(device, striker=m.striker), cmd, o.pose0, rtol=RTOL).final_pose - base
                d[2] = wrap_angle(d[2])
                C += np.outer(d, d)
        except TaptrajError:  # a step off the object: the tap is too uncertain to weigh by its scatter
            C = np.diag(_relative_scale(o) ** 2)
        out[i] = np.linalg.inv(np.linalg.cholesky(C))
    return out


def _model(nominal, pairs):
    slider, device, _ = apply_effects(nominal.slider, nominal.device,
                                      [EffectSpec(name=n, values=dict(v)) for n, v in pairs])
    return slider, device


def _loo_costs(r: np.ndarray, J: np.ndarray | None, outcomes, whiten=None) -> np.ndarray:
    """(N,) each tap's squared relative residual (the prediction error of :func:`residuals`
    without ``whiten``) with that tap left out of the fit: the hat matrix's per-tap 3x3 blocks on
    the fitted residuals ``r`` (whitened by ``whiten`` if given, then mapped back: ``L e`` over the
    tap's relative scale); ``J`` None: nothing fitted."""
    e = r.reshape(-1, 3).copy()
    if J is not None:
        G = np.linalg.pinv(J.T @ J)
        for i in range(len(e)):
            Ji = J[3 * i:3 * i + 3]
            try:
                e[i] = np.linalg.solve(np.eye(3) - Ji @ G @ Ji.T, e[i])
            except np.linalg.LinAlgError:
                e[i] = e[i] * 1e3
    if whiten is not None:
        e = np.array([np.linalg.solve(w, ei) / _relative_scale(o) for w, ei, o in zip(whiten, e, outcomes)])
    return (e ** 2).sum(axis=1)


def fit_candidate(nominal, outcomes, names, start=None, whiten=None) -> OutcomeFit:
    """Fit the effects ``names`` (one, or a pair) to the ``outcomes`` on the problem ``nominal``
    (its slider and device), from ``start`` (``{name: {param: value}}``, e.g. the diagnosis's
    values; default the nominal parameters) within the catalogue's bounds; a lone
    one-parameter effect without a start value starts from the best of :data:`GRID` values
    across its bounds; ``whiten`` the residuals' whitening (:func:`residuals`; None: relative)."""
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
    free = [n for n in names if n not in (start or {})]  # no start given: the best of a grid across the bounds

    def pairs_of(x):
        d: dict = {n: {} for n in names}
        for (n, p), v in zip(layout, x):
            d[n][p] = float(v)
        return tuple((n, d[n]) for n in names)

    def fun(x):
        return residuals(*_model(nominal, pairs_of(x)), outcomes, whiten)

    r0 = residuals(nominal.slider, nominal.device, outcomes, whiten)
    if len(free) == 1 and len(effect(free[0]).parameters(base)) == 1:
        j = [n for n, _ in layout].index(free[0])
        tries = [x0] + [np.where(np.arange(len(x0)) == j, v, x0) for v in np.linspace(lo[j], hi[j], GRID)]
        x0 = min(tries, key=lambda x: float(np.sum(fun(x) ** 2)))
    sol = least_squares(fun, x0, bounds=(lo, hi), x_scale=(hi - lo) / 10, diff_step=1e-4, max_nfev=20 * len(x0))
    J = sol.jac
    c0, c1 = _loo_costs(r0, None, outcomes, whiten), _loo_costs(sol.fun, J, outcomes, whiten)
    z = paired_z(c0, c1)
    dof = max(len(sol.fun) - len(x0), 1)
    cov = np.linalg.pinv(J.T @ J) * (2 * sol.cost / dof)
    sig: dict = {n: {} for n in names}
    for (n, p), s in zip(layout, np.sqrt(np.maximum(np.diag(cov), 0))):
        sig[n][p] = float(s)
    edge = 1e-6 * (hi - lo)
    at_bound = tuple(f"{n}.{q}" for (n, q), v, a, b, t in zip(layout, sol.x, lo, hi, edge) if v <= a + t or v >= b - t)
    return OutcomeFit(pairs_of(sol.x), sig, float(c1.mean()), float(c0.mean()), z, c1, at_bound)


def paired_z(a: np.ndarray, b: np.ndarray) -> float:
    """The paired z of ``b`` improving on ``a`` (per-tap costs): mean(a - b) over its standard error."""
    diff = np.asarray(a) - np.asarray(b)
    se = diff.std(ddof=1) / math.sqrt(len(diff)) if len(diff) > 1 else math.inf
    return float(diff.mean() / se) if se > 0 else (math.inf if diff.mean() > 0 else 0.0)


def fit_outcomes(nominal, outcomes, candidates, usable=None, whiten=None, pair: bool = False, pairs=()
                 ) -> tuple[OutcomeFit | None, list[OutcomeFit]]:
    """Fit each candidate (``(names, start)``) to the outcomes, residuals whitened by ``whiten``
    (:func:`whiteners` at the nominal model: the same weights for every candidate; None: relative
    residuals); held-out costs are relative prediction errors either way, so candidates compare.
    With ``pair``, the two best single effects that each predict held-out taps better than the
    nominal model are fitted together too (from the best one's values and the second's best grid
    value), and so is each of ``pairs`` (two effect names) whose singles were both fitted (from
    their fitted values), unless that pair was already fitted. Returns the fit planned with, and every fit: of
    the accepted fits for which ``usable(fit)`` holds (e.g. the planner can plan on it), the single
    effect with the least held-out cost, replaced by the best pair only where the pair's held-out
    errors beat it by a paired z of :data:`Z_ACCEPT` (the simpler model unless the data need two);
    None: keep the nominal model."""
    fits = []

    def fit(names, start):
        try:
            fits.append(fit_candidate(nominal, outcomes, tuple(names), start, whiten))
        except (TaptrajError, ValueError, np.linalg.LinAlgError):  # a model the fit cannot take
            pass

    for names, start in candidates:
        fit(names, start)
    if pair:
        singles = sorted((f for f in fits if len(f.names) == 1 and f.cost < f.nominal_cost), key=lambda f: f.cost)
        if len(singles) >= 2:
            names = (singles[0].names[0], singles[1].names[0])
            if all(set(f.names) != set(names) for f in fits):
                fit(names, dict(singles[0].pairs))  # from the best single's values, the second's grid
        fitted = {f.names[0]: f for f in fits if len(f.names) == 1}
        for names in pairs:
            if all(n in fitted for n in names) and all(set(f.names) != set(names) for f in fits):
                fit(names, {n: dict(fitted[n].pairs)[n] for n in names})
    ok = [f for f in sorted((f for f in fits if f.accepted), key=lambda f: f.cost) if usable is None or usable(f)]
    best = next((f for f in ok if len(f.names) == 1), None)
    for f in ok:  # a pair only where it beats the best single significantly, tap by tap
        if len(f.names) > 1 and (best is None or (f.cost < best.cost and paired_z(best.loo, f.loo) >= Z_ACCEPT)):
            best = f
            break
    return best, fits
