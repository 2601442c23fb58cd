"""Adaptive explicit integration: DOP853 (Dormand & Prince's 8th-order Runge-Kutta with its 5th-
and 3rd-order error estimates and 7th-order dense output), ported from scipy.

The method, the step-size control and the first step are scipy's (``scipy.integrate.solve_ivp(
method="DOP853")``: ``_ivp/rk.py``, ``_ivp/common.py``; the coefficients below are scipy's
``_ivp/dop853_coefficients.py``, BSD-3-Clause, Copyright (c) 2001-2002 Enthought, Inc. 2003-2024,
SciPy Developers). Here without scipy, whose import costs more than a short command's whole work,
and with the two controls a slide to rest needs: ``stop(t, y)`` ends the integration after the
first accepted step where it holds, and ``max_step(t, y)`` bounds each step (so a slide never
steps past its stop).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from taptraj.errors import SolveError
from taptraj.roots import brentq

_EPS = float(np.finfo(float).eps)

# --------------------------------------------------------------------------- scipy's coefficients
N_STAGES = 12
N_STAGES_EXTENDED = 16
INTERPOLATOR_POWER = 7

C = np.array([0.0,
              0.526001519587677318785587544488e-01,
              0.789002279381515978178381316732e-01,
              0.118350341907227396726757197510,
              0.281649658092772603273242802490,
              0.333333333333333333333333333333,
              0.25,
              0.307692307692307692307692307692,
              0.651282051282051282051282051282,
              0.6,
              0.857142857142857142857142857142,
              1.0,
              1.0,
              0.1,
              0.2,
              0.777777777777777777777777777778])

A = np.zeros((N_STAGES_EXTENDED, N_STAGES_EXTENDED))
A[1, 0] = 5.26001519587677318785587544488e-2

A[2, 0] = 1.97250569845378994544595329183e-2
A[2, 1] = 5.91751709536136983633785987549e-2

A[3, 0] = 2.95875854768068491816892993775e-2
A[3, 2] = 8.87627564304205475450678981324e-2

A[4, 0] = 2.41365134159266685502369798665e-1
A[4, 2] = -8.84549479328286085344864962717e-1
A[4, 3] = 9.24834003261792003115737966543e-1

A[5, 0] = 3.7037037037037037037037037037e-2
A[5, 3] = 1.70828608729473871279604482173e-1
A[5, 4] = 1.25467687566822425016691814123e-1

A[6, 0] = 3.7109375e-2
A[6, 3] = 1.70252211019544039314978060272e-1
A[6, 4] = 6.02165389804559606850219397283e-2
A[6, 5] = -1.7578125e-2

A[7, 0] = 3.70920001185047927108779319836e-2
A[7, 3] = 1.70383925712239993810214054705e-1
A[7, 4] = 1.07262030446373284651809199168e-1
A[7, 5] = -1.53194377486244017527936158236e-2
A[7, 6] = 8.27378916381402288758473766002e-3

A[8, 0] = 6.24110958716075717114429577812e-1
A[8, 3] = -3.36089262944694129406857109825
A[8, 4] = -8.68219346841726006818189891453e-1
A[8, 5] = 2.75920996994467083049415600797e1
A[8, 6] = 2.01540675504778934086186788979e1
A[8, 7] = -4.34898841810699588477366255144e1

A[9, 0] = 4.77662536438264365890433908527e-1
A[9, 3] = -2.48811461997166764192642586468
A[9, 4] = -5.90290826836842996371446475743e-1
A[9, 5] = 2.12300514481811942347288949897e1
A[9, 6] = 1.52792336328824235832596922938e1
A[9, 7] = -3.32882109689848629194453265587e1
A[9, 8] = -2.03312017085086261358222928593e-2

A[10, 0] = -9.3714243008598732571704021658e-1
A[10, 3] = 5.18637242884406370830023853209
A[10, 4] = 1.09143734899672957818500254654
A[10, 5] = -8.14978701074692612513997267357
A[10, 6] = -1.85200656599969598641566180701e1
A[10, 7] = 2.27394870993505042818970056734e1
A[10, 8] = 2.49360555267965238987089396762
A[10, 9] = -3.0467644718982195003823669022

A[11, 0] = 2.27331014751653820792359768449
A[11, 3] = -1.05344954667372501984066689879e1
A[11, 4] = -2.00087205822486249909675718444
A[11, 5] = -1.79589318631187989172765950534e1
A[11, 6] = 2.79488845294199600508499808837e1
A[11, 7] = -2.85899827713502369474065508674
A[11, 8] = -8.87285693353062954433549289258
A[11, 9] = 1.23605671757943030647266201528e1
A[11, 10] = 6.43392746015763530355970484046e-1

A[12, 0] = 5.42937341165687622380535766363e-2
A[12, 5] = 4.45031289275240888144113950566
A[12, 6] = 1.89151789931450038304281599044
A[12, 7] = -5.8012039600105847814672114227
A[12, 8] = 3.1116436695781989440891606237e-1
A[12, 9] = -1.52160949662516078556178806805e-1
A[12, 10] = 2.01365400804030348374776537501e-1
A[12, 11] = 4.47106157277725905176885569043e-2

A[13, 0] = 5.61675022830479523392909219681e-2
A[13, 6] = 2.53500210216624811088794765333e-1
A[13, 7] = -2.46239037470802489917441475441e-1
A[13, 8] = -1.24191423263816360469010140626e-1
A[13, 9] = 1.5329179827876569731206322685e-1
A[13, 10] = 8.20105229563468988491666602057e-3
A[13, 11] = 7.56789766054569976138603589584e-3
A[13, 12] = -8.298e-3

A[14, 0] = 3.18346481635021405060768473261e-2
A[14, 5] = 2.83009096723667755288322961402e-2
A[14, 6] = 5.35419883074385676223797384372e-2
A[14, 7] = -5.49237485713909884646569340306e-2
A[14, 10] = -1.08347328697249322858509316994e-4
A[14, 11] = 3.82571090835658412954920192323e-4
A[14, 12] = -3.40465008687404560802977114492e-4
A[14, 13] = 1.41312443674632500278074618366e-1

A[15, 0] = -4.28896301583791923408573538692e-1
A[15, 5] = -4.69762141536116384314449447206
A[15, 6] = 7.68342119606259904184240953878
A[15, 7] = 4.06898981839711007970213554331
A[15, 8] = 3.56727187455281109270669543021e-1
A[15, 12] = -1.39902416515901462129418009734e-3
A[15, 13] = 2.9475147891527723389556272149
A[15, 14] = -9.15095847217987001081870187138


B = A[N_STAGES, :N_STAGES]

E3 = np.zeros(N_STAGES + 1)
E3[:-1] = B.copy()
E3[0] -= 0.244094488188976377952755905512
E3[8] -= 0.733846688281611857341361741547
E3[11] -= 0.220588235294117647058823529412e-1

E5 = np.zeros(N_STAGES + 1)
E5[0] = 0.1312004499419488073250102996e-1
E5[5] = -0.1225156446376204440720569753e+1
E5[6] = -0.4957589496572501915214079952
E5[7] = 0.1664377182454986536961530415e+1
E5[8] = -0.3503288487499736816886487290
E5[9] = 0.3341791187130174790297318841
E5[10] = 0.8192320648511571246570742613e-1
E5[11] = -0.2235530786388629525884427845e-1

# First 3 coefficients are computed separately.
D = np.zeros((INTERPOLATOR_POWER - 3, N_STAGES_EXTENDED))
D[0, 0] = -0.84289382761090128651353491142e+1
D[0, 5] = 0.56671495351937776962531783590
D[0, 6] = -0.30689499459498916912797304727e+1
D[0, 7] = 0.23846676565120698287728149680e+1
D[0, 8] = 0.21170345824450282767155149946e+1
D[0, 9] = -0.87139158377797299206789907490
D[0, 10] = 0.22404374302607882758541771650e+1
D[0, 11] = 0.63157877876946881815570249290
D[0, 12] = -0.88990336451333310820698117400e-1
D[0, 13] = 0.18148505520854727256656404962e+2
D[0, 14] = -0.91946323924783554000451984436e+1
D[0, 15] = -0.44360363875948939664310572000e+1

D[1, 0] = 0.10427508642579134603413151009e+2
D[1, 5] = 0.24228349177525818288430175319e+3
D[1, 6] = 0.16520045171727028198505394887e+3
D[1, 7] = -0.37454675472269020279518312152e+3
D[1, 8] = -0.22113666853125306036270938578e+2
D[1, 9] = 0.77334326684722638389603898808e+1
D[1, 10] = -0.30674084731089398182061213626e+2
D[1, 11] = -0.93321305264302278729567221706e+1
D[1, 12] = 0.15697238121770843886131091075e+2
D[1, 13] = -0.31139403219565177677282850411e+2
D[1, 14] = -0.93529243588444783865713862664e+1
D[1, 15] = 0.35816841486394083752465898540e+2

D[2, 0] = 0.19985053242002433820987653617e+2
D[2, 5] = -0.38703730874935176555105901742e+3
D[2, 6] = -0.18917813819516756882830838328e+3
D[2, 7] = 0.52780815920542364900561016686e+3
D[2, 8] = -0.11573902539959630126141871134e+2
D[2, 9] = 0.68812326946963000169666922661e+1
D[2, 10] = -0.10006050966910838403183860980e+1
D[2, 11] = 0.77771377980534432092869265740
D[2, 12] = -0.27782057523535084065932004339e+1
D[2, 13] = -0.60196695231264120758267380846e+2
D[2, 14] = 0.84320405506677161018159903784e+2
D[2, 15] = 0.11992291136182789328035130030e+2

D[3, 0] = -0.25693933462703749003312586129e+2
D[3, 5] = -0.15418974869023643374053993627e+3
D[3, 6] = -0.23152937917604549567536039109e+3
D[3, 7] = 0.35763911791061412378285349910e+3
D[3, 8] = 0.93405324183624310003907691704e+2
D[3, 9] = -0.37458323136451633156875139351e+2
D[3, 10] = 0.10409964950896230045147246184e+3
D[3, 11] = 0.29840293426660503123344363579e+2
D[3, 12] = -0.43533456590011143754432175058e+2
D[3, 13] = 0.96324553959188282948394950600e+2
D[3, 14] = -0.39177261675615439165231486172e+2
D[3, 15] = -0.14972683625798562581422125276e+3


# --------------------------------------------------------------------------- the method
SAFETY = 0.9  # of the step size the error estimate asks for
MIN_FACTOR, MAX_FACTOR = 0.2, 10.0  # the step shrinks or grows by at most these factors
ERROR_ORDER = 7  # of the error estimator: the error it controls grows like h^(7 + 1)
_ERROR_EXPONENT = -1 / (ERROR_ORDER + 1)
_A, _B, _C = A[:N_STAGES, :N_STAGES], B, C[:N_STAGES]
_A_EXTRA, _C_EXTRA = A[N_STAGES + 1:], C[N_STAGES + 1:]


def _rms(x: np.ndarray) -> float:
    return float(math.sqrt(float(x @ x) / x.size))


def _rk_step(fun, t, y, f, h, K):
    """One DOP853 step from ``(t, y)`` (``f`` its rate): the new state and rate; ``K`` (13, n)
    receives the stages (the last is the new rate)."""
    K[0] = f
    for s in range(1, N_STAGES):
        K[s] = fun(t + _C[s] * h, y + h * (_A[s, :s] @ K[:s]))
    y_new = y + h * (_B @ K[:-1])
    K[-1] = fun(t + h, y_new)
    return y_new, K[-1]


def _error_norm(K, h, scale) -> float:
    err5 = (E5 @ K) / scale
    err3 = (E3 @ K) / scale
    e5, e3 = float(err5 @ err5), float(err3 @ err3)
    if e5 == 0 and e3 == 0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * len(scale))


def _initial_step(fun, t0, y0, f0, t_end, max_step, rtol, atol) -> float:
    """scipy's empirical first step (``select_initial_step``)."""
    scale = atol + np.abs(y0) * rtol
    d0, d1 = _rms(y0 / scale), _rms(f0 / scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, t_end - t0, max_step)
    f1 = fun(t0 + h0, y0 + h0 * f0)
    d2 = _rms((f1 - f0) / scale) / h0
    h1 = max(1e-6, h0 * 1e-3) if d1 <= 1e-15 and d2 <= 1e-15 else (0.01 / max(d1, d2)) ** (1 / (ERROR_ORDER + 1))
    return min(100 * h0, h1, t_end - t0, max_step)


@dataclass
class DenseSolution:
    """``y(t)`` over the accepted steps, each by DOP853's 7th-order interpolant (built on first use:
    three more rate evaluations per step). Called with a time (s) or an array (m,): ``(n,)`` or ``(n, m)``."""

    fun: Callable
    starts: list = field(default_factory=list)  # t of each step
    steps: list = field(default_factory=list)  # (h, y_old, K (13, n), y_new) of each step
    _F: dict = field(default_factory=dict)

    def _interpolant(self, i: int) -> np.ndarray:
        if i not in self._F:
            h, y_old, K, y_new = self.steps[i]
            t_old = self.starts[i]
            Kx = np.vstack([K, np.empty((len(_C_EXTRA), len(y_old)))])
            for s, (a, c) in enumerate(zip(_A_EXTRA, _C_EXTRA), start=N_STAGES + 1):
                Kx[s] = self.fun(t_old + c * h, y_old + h * (a[:s] @ Kx[:s]))
            dy = y_new - y_old
            F = np.empty((INTERPOLATOR_POWER, len(y_old)))
            F[0], F[1], F[2] = dy, h * K[0] - dy, 2 * dy - h * (K[-1] + K[0])
            F[3:] = h * (D @ Kx)
            self._F[i] = F
        return self._F[i]

    def __getstate__(self) -> dict:
        # pickled (a result sent from a worker process): every interpolant built, the rate (often
        # a closure) left behind
        for i in range(len(self.steps)):
            self._interpolant(i)
        return {**self.__dict__, "fun": None}

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        times = np.atleast_1d(t)
        out = np.empty((len(self.steps[0][1]), len(times)))
        for j, tj in enumerate(times):
            i = min(max(bisect_right(self.starts, tj) - 1, 0), len(self.steps) - 1)
            F, (h, y_old, _, _) = self._interpolant(i), self.steps[i]
            x = (tj - self.starts[i]) / h
            y = np.zeros(len(y_old))
            for k, f in enumerate(reversed(F)):  # Horner in x and 1 - x, as scipy's Dop853DenseOutput
                y = (y + f) * (x if k % 2 == 0 else 1 - x)
            out[:, j] = y + y_old
        return out[:, 0] if t.ndim == 0 else out


@dataclass(frozen=True)
class Integration:
    """Where an integration ended: ``t``, ``y`` (n,), whether ``stop`` or ``event`` ended it (else it
    reached ``t_end``), the accepted ``steps`` and the ``solution`` over them."""

    t: float
    y: np.ndarray
    stopped: bool
    steps: int
    solution: DenseSolution


def _crossed(g: float, g_new: float, direction: float) -> bool:
    """Whether an event went from ``g`` to ``g_new`` through zero the way ``direction`` asks
    (> 0 rising, < 0 falling, 0 either): scipy's ``find_active_events``."""
    up, down = g <= 0 <= g_new, g >= 0 >= g_new
    return (up and direction > 0) or (down and direction < 0) or ((up or down) and direction == 0)


def dop853(fun: Callable, t0: float, y0, t_end: float, rtol: float, atol, stop: Callable | None = None,
           max_step: Callable | None = None, event: Callable | None = None) -> Integration:
    """Integrate ``dy/dt = fun(t, y)`` from ``(t0, y0)`` towards ``t_end`` (> t0) by DOP853.

    Parameters
    ----------
    fun : callable
        ``fun(t, y) -> (n,)`` array.
    rtol, atol : float or array (n,)
        Relative and absolute tolerances, as in scipy.
    stop : callable, optional
        ``stop(t, y) -> bool``: end after the first accepted step where it holds.
    max_step : callable, optional
        ``max_step(t, y, f) -> float``: the longest next step from ``(t, y)`` with rate ``f``.
    event : callable, optional
        A terminal event ``event(t, y) -> float`` with an optional ``direction`` attribute, as
        scipy's ``solve_ivp`` takes it: after each accepted step where it crossed zero (rising if
        ``direction > 0``, falling if ``< 0``, either if 0), its root on the step's interpolant
        (Brent's method, scipy's tolerances ``4 eps``) ends the integration there (``stopped``).

    Raises
    ------
    SolveError
        If the step size falls below rounding (the solution is not smooth there).
    """
    t, y = float(t0), np.asarray(y0, dtype=float)
    f = np.asarray(fun(t, y), dtype=float)
    atol = np.asarray(atol, dtype=float)
    bound = (lambda *_: math.inf) if max_step is None else max_step
    h_abs = _initial_step(fun, t, y, f, t_end, bound(t, y, f), rtol, atol)
    solution = DenseSolution(fun)
    K = np.empty((N_STAGES + 1, len(y)))
    if event is not None:
        direction = float(getattr(event, "direction", 0.0))
        g = float(event(t, y))
    while t < t_end:
        h_abs = min(h_abs, bound(t, y, f))
        min_step = 10 * abs(np.nextafter(t, math.inf) - t)
        rejected = False
        while True:
            if h_abs < min_step:
                raise SolveError(f"the integration's step fell below rounding at t = {t:.6g}")
            t_new = min(t + h_abs, t_end)
            h = t_new - t
            y_new, f_new = _rk_step(fun, t, y, f, h, K)
            error = _error_norm(K, h, atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol)
            if error < 1:
                factor = MAX_FACTOR if error == 0 else min(MAX_FACTOR, SAFETY * error**_ERROR_EXPONENT)
                h_abs *= min(1.0, factor) if rejected else factor
                break
            h_abs *= max(MIN_FACTOR, SAFETY * error**_ERROR_EXPONENT)
            rejected = True
        solution.starts.append(t)
        solution.steps.append((h, y, K.copy(), y_new))
        if event is not None:
            g_new = float(event(t_new, y_new))
            if _crossed(g, g_new, direction):
                root = brentq(lambda x: float(event(x, solution(x))), t, t_new, xtol=4 * _EPS, rtol=4 * _EPS)
                return Integration(root, solution(root), True, len(solution.steps), solution)
            g = g_new
        t, y, f = t_new, y_new, np.array(f_new)
        if stop is not None and stop(t, y):
            return Integration(t, y, True, len(solution.steps), solution)
    return Integration(t, y, False, len(solution.steps), solution)


# --------------------------------------------------------------------------- the method, compiled
#: step attempts (accepted or rejected) per call of a compiled DOP853 block
ATTEMPTS = 8


def dop853_block(fun: Callable, stop_norm: Callable, max_step: Callable, n: int, attempts: int = ATTEMPTS):
    """:func:`dop853`'s steps and step-size control as one CasADi function of ``attempts`` attempts,
    for an autonomous rate ``fun(y)`` (n,), a stop measure ``stop_norm(y)`` and a step bound
    ``max_step(y, f)``, each taking CasADi SX symbols (the same physics the Python path
    evaluates, on symbols).

    Branch-free: the state ``w = (t, y, f, h_abs, rejected, stopped, failed, evaluations)``
    (2 n + 6,) goes through each attempt as :func:`dop853`'s loop goes through it (the step bounded
    by ``max_step``, cut at ``t_end``, accepted when the error norm is below 1, the factors of
    :data:`SAFETY`, :data:`MIN_FACTOR`, :data:`MAX_FACTOR`, a step after a rejection not growing),
    and stays where it is once ``stopped`` (the speed-like ``stop_norm(y)`` at most
    ``stop_value``) or ``failed`` (the step fell below rounding). Parameters
    ``p = (rtol, atol (n,), stop_value, t_end)``. Returns a ``casadi.Function`` ``(w, p) -> w``
    (:func:`dop853_compiled` drives it).
    """
    import casadi as ca

    return _Block(ca, (fun, stop_norm, max_step), n, attempts).function


class _Block:
    def __init__(self, ca, rate, n, attempts):
        self.ca, self.n = ca, n
        w, p = ca.SX.sym("w", 2 * n + 6), ca.SX.sym("p", n + 3)
        self.rtol, self.atol, self.stop_value, self.t_end = p[0], p[1:n + 1], p[n + 1], p[n + 2]
        state = w
        for _ in range(attempts):
            state = self.attempt(rate[0], rate[1], rate[2], state)
        self.function = ca.Function("dop853_block", [w, p], [state])

    def attempt(self, fun, stop_norm, max_step, w):
        ca, n = self.ca, self.n
        t, y, f, h_abs, rejected, stopped, failed, evals = (w[0], w[1:n + 1], w[n + 1:2 * n + 1], w[2 * n + 1],
                                                            w[2 * n + 2], w[2 * n + 3], w[2 * n + 4], w[2 * n + 5])
        idle = ca.logic_or(stopped > 0, failed > 0)
        h_abs = ca.fmin(h_abs, max_step(y, f))
        small = h_abs < 10 * _EPS * ca.fmax(ca.fabs(t), 1e-300)
        t_new = ca.fmin(t + h_abs, self.t_end)
        h = t_new - t
        K = [f]
        for s in range(1, N_STAGES):
            K.append(fun(y + h * sum(float(_A[s, j]) * K[j] for j in range(s) if _A[s, j] != 0)))
        y_new = y + h * sum(float(_B[j]) * K[j] for j in range(N_STAGES) if _B[j] != 0)
        f_new = fun(y_new)
        K.append(f_new)
        scale = self.atol + ca.fmax(ca.fabs(y), ca.fabs(y_new)) * self.rtol
        err5 = sum(float(E5[j]) * K[j] for j in range(N_STAGES + 1) if E5[j] != 0) / scale
        err3 = sum(float(E3[j]) * K[j] for j in range(N_STAGES + 1) if E3[j] != 0) / scale
        e5, e3 = ca.dot(err5, err5), ca.dot(err3, err3)
        both = e5 + 0.01 * e3
        error = ca.if_else(both > 0, ca.fabs(h) * e5 / ca.sqrt(ca.fmax(both, 1e-300) * n), 0.0)
        grow = ca.if_else(error > 0, ca.fmin(MAX_FACTOR, SAFETY * ca.fmax(error, 1e-300) ** _ERROR_EXPONENT),
                          MAX_FACTOR)
        grow = ca.if_else(rejected > 0, ca.fmin(1.0, grow), grow)
        shrink = ca.fmax(MIN_FACTOR, SAFETY * ca.fmax(error, 1e-300) ** _ERROR_EXPONENT)
        accept = error < 1
        go = ca.logic_and(ca.logic_not(idle), ca.logic_not(small))
        take = ca.logic_and(go, accept)
        out = ca.vertcat(
            ca.if_else(take, t_new, t),
            ca.if_else(take, y_new, y),
            ca.if_else(take, f_new, f),
            ca.if_else(go, h_abs * ca.if_else(accept, grow, shrink), h_abs),
            ca.if_else(go, ca.if_else(accept, 0.0, 1.0), rejected),
            ca.if_else(ca.logic_or(stopped > 0, ca.logic_and(take, stop_norm(y_new) <= self.stop_value)), 1.0, 0.0),
            ca.if_else(ca.logic_or(failed > 0, ca.logic_and(ca.logic_not(idle), small)), 1.0, 0.0),
            evals + ca.if_else(go, float(N_STAGES), 0.0),
        )
        return out


def dop853_compiled(block, fun: Callable, y0, t_end: float, rtol: float, atol, stop_value: float,
                    max_step: Callable, max_evaluations: int, check: Callable | None = None) -> tuple[float, np.ndarray, int]:
    """Integrate an autonomous ``dy/dt = fun(y)`` from ``(0, y0)`` by a compiled block of
    :func:`dop853_block` until its stop (``stop_value``) holds after an accepted step: scipy's
    first step (:func:`dop853`'s, from ``fun`` in numpy), then blocks of attempts. ``max_step(y, f)``
    (numpy) bounds the first step as the block bounds the others. Returns ``(t, y, evaluations)``.

    Raises
    ------
    SolveError
        If the step size falls below rounding, ``t_end`` is reached before the stop, or more than
        ``max_evaluations`` rates were evaluated (the message says how far it got).
    """
    y = np.asarray(y0, dtype=float)
    atol = np.broadcast_to(np.asarray(atol, dtype=float), y.shape)
    f = np.asarray(fun(0.0, y), dtype=float)
    h = _initial_step(fun, 0.0, y, f, t_end, max_step(y, f), rtol, atol)
    n = len(y)
    w = np.concatenate([[0.0], y, f, [h, 0.0, 0.0, 0.0, 2.0]])
    p = np.concatenate([[rtol], atol, [stop_value, t_end]])
    while True:
        w = np.asarray(block(w, p), dtype=float).ravel()
        t, evals = w[0], int(w[2 * n + 5])
        if w[2 * n + 3] > 0:
            return float(t), w[1:n + 1].copy(), evals
        if w[2 * n + 4] > 0:
            raise SolveError(f"the integration's step fell below rounding at t = {t:.6g}")
        if t >= t_end:
            raise SolveError(f"the integration reached t = {t_end:.3g} s before its stop")
        if evals > max_evaluations:
            raise SolveError(f"the integration did not stop within {max_evaluations} evaluations (at t = {t:.3g} s)")
        if check is not None:
            check()
