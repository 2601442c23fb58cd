"""An independent simulator for cross-checks: time-domain integration, its own quadrature.

It shares no code with taptraj's model: support points come from tensor/polar Gauss grids built
here, friction is summed directly in the world frame, time is the independent variable and the
slide ends at an event where the kinetic energy falls below a small threshold.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp


def disk_grid(radius, inner=0.0, nr=48, na=192):
    x, w = np.polynomial.legendre.leggauss(nr)
    r = inner + (radius - inner) * (x + 1) / 2
    wr = w * r
    a = 2 * np.pi * (np.arange(na) + 0.25) / na
    R, A = np.meshgrid(r, a, indexing="ij")
    W = np.repeat(wr[:, None], na, axis=1)
    return np.column_stack([(R * np.cos(A)).ravel(), (R * np.sin(A)).ravel()]), (W / W.sum()).ravel()


def rectangle_grid(length, width, n=64):
    x, w = np.polynomial.legendre.leggauss(n)
    X, Y = np.meshgrid(x * length / 2, x * width / 2, indexing="ij")
    W = np.outer(w, w)
    return np.column_stack([X.ravel(), Y.ravel()]), (W / W.sum()).ravel()


def accuracy_slides():
    """The four slides bench/bench_accuracy.py reports against :func:`simulate` (and
    tests/test_readme_numbers.py checks): (object block, surface block, (points, weights),
    v0 (m/s, world frame), omega0 (rad/s))."""
    return [
        ({"shape": "disk", "radius": 0.03, "mass": 0.05}, {"mu": 0.45}, disk_grid(0.03), (0.2, -0.35), 25.0),
        ({"shape": "disk", "radius": 0.08, "mass": 1.3, "support": {"kind": "ring", "inner_radius": 0.06}},
         {"mu": 0.15}, disk_grid(0.08, 0.06), (-0.4, 0.1), -6.0),
        ({"shape": "rectangle", "length": 0.1, "width": 0.03, "mass": 0.4}, {"mu": 0.22},
         rectangle_grid(0.1, 0.03, 128), (0.3, 0.25), -12.0),
        ({"shape": "square", "side": 0.1048, "mass": 0.37, "inertia": 0.00081}, {"mu": 0.18},
         rectangle_grid(0.1048, 0.1048, 128), (0.05, -0.6), 3.0),
    ]


def simulate(points, weights, mass, inertia, mu, v0, omega0, g=9.81, torque_scale=1.0, energy_stop=1e-14):
    """Final (x, y, theta) of the support centre (== COM here) and the stop time."""

    def rhs(t, s):
        x, y, th, vx, vy, w = s
        c, sn = np.cos(th), np.sin(th)
        px = c * points[:, 0] - sn * points[:, 1]
        py = sn * points[:, 0] + c * points[:, 1]
        ux, uy = vx - w * py, vy + w * px
        nrm = np.sqrt(ux * ux + uy * uy) + 1e-300
        fx, fy = -np.sum(weights * ux / nrm), -np.sum(weights * uy / nrm)
        tq = -np.sum(weights * (px * uy - py * ux) / nrm) * torque_scale
        k = mu * g
        return [vx, vy, w, k * fx, k * fy, k * mass * tq / inertia]

    e0 = 0.5 * (mass * (v0[0] ** 2 + v0[1] ** 2) + inertia * omega0**2)

    def stopped(t, s):
        return 0.5 * (mass * (s[3] ** 2 + s[4] ** 2) + inertia * s[5] ** 2) - energy_stop * e0

    stopped.terminal = True
    sol = solve_ivp(rhs, (0, 100.0), [0, 0, 0, v0[0], v0[1], omega0], method="RK45", rtol=1e-10, atol=1e-13,
                    events=stopped)
    return sol.y[:3, -1], sol.t[-1]


def tilted(points, weights, com):
    """Weights of a uniform pressure tilted linearly so that its centre lies at ``com`` (no lift-off):
    p(r) = 1 + b . r with b from the second moments (needs the tilt to stay positive)."""
    m = (weights[:, None] * points).T @ points  # second moments of the untilted pressure
    b = np.linalg.solve(m, np.asarray(com, float))
    p = weights * (1 + points @ b)
    assert np.all(p > 0), "the centre of mass is too far out for a tilt without lift-off"
    return p / p.sum()


def simulate_regularised(points, weights, mass, inertia, mu, v0, omega0, delta=1e-6, g=9.81):
    """Friction smoothed as u_i = v_i / sqrt(|v_i|^2 + delta^2) (delta in m/s) and integrated by an
    implicit method in time (Radau): converges to the set-valued (sticking) Coulomb solution as
    delta -> 0, with no event handling. ``points`` about the COM; returns the final COM pose, stop time."""

    def rhs(t, s):
        x, y, th, vx, vy, w = s
        c, sn = np.cos(th), np.sin(th)
        px = c * points[:, 0] - sn * points[:, 1]
        py = sn * points[:, 0] + c * points[:, 1]
        ux, uy = vx - w * py, vy + w * px
        nrm = np.sqrt(ux * ux + uy * uy + delta * delta)
        fx, fy = -np.sum(weights * ux / nrm), -np.sum(weights * uy / nrm)
        tq = -np.sum(weights * (px * uy - py * ux) / nrm)
        k = mu * g
        return [vx, vy, w, k * fx, k * fy, k * mass * tq / inertia]

    e0 = 0.5 * (mass * (v0[0] ** 2 + v0[1] ** 2) + inertia * omega0**2)

    def stopped(t, s):
        return 0.5 * (mass * (s[3] ** 2 + s[4] ** 2) + inertia * s[5] ** 2) - 1e-16 * e0

    stopped.terminal = True
    sol = solve_ivp(rhs, (0, 100.0), [0, 0, 0, v0[0], v0[1], omega0], method="Radau", rtol=1e-10, atol=1e-14,
                    events=stopped)
    return sol.y[:3, -1], sol.t[-1]


def disk_force_torque_carlson(speed, spin, radius):
    """|f| and |t| (per unit mu M g; t in m) of the uniform disk for arrays of |v| (m/s) and |omega|
    (rad/s), in Carlson's symmetric integrals (scipy's ``elliprf``, ``elliprd``): a second
    evaluation of the closed form of Farkas et al. (2003) beside taptraj's AGM one, sharing none of
    its code.

    With k the ratio of the smaller to the larger of |v| and R |omega|, q = k^2, K = R_F(0, 1-q, 1)
    and E = R_F - q R_D(0, 1-q, 1) / 3: inside (|v| < R |omega|) |f| = 4/(3 pi) k P and
    |t| = 4 R/(9 pi) [(4-2q)E - (1-q)K]; outside |f| = 4/(3 pi) P and |t| = 4 R/(9 pi) k Q, with
    P = 2 R_F - (1+q) R_D / 3 and Q = [(4q-2)E + (2-3q)(1-q)K] / q^2. Below k = 1/2, where Q
    cancels in floating point, Q is evaluated in 40-digit arithmetic (mpmath's K and E) instead.
    """
    import mpmath
    from math import pi

    from scipy.special import elliprd, elliprf

    speed, spin = np.broadcast_arrays(np.asarray(speed, float), np.asarray(spin, float))
    u = radius * spin
    big, small = np.maximum(speed, u), np.minimum(speed, u)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(big > 0, small / big, 0.0)
        q = np.minimum(k * k, 1 - 1e-300)
        rf, rd = elliprf(0.0, 1 - q, 1.0), elliprd(0.0, 1 - q, 1.0)
        E, omqK = rf - q * rd / 3, (1 - q) * rf
        P = 2 * rf - (1 + q) * rd / 3
        t_in = (4 - 2 * q) * E - omqK
        Q = ((4 * q - 2) * E + (2 - 3 * q) * omqK) / (q * q)
    with mpmath.workdps(40):
        for i in np.flatnonzero((k < 0.5) & ~(speed < u)):
            m = mpmath.mpf(float(q.flat[i]))
            if m == 0:
                Q.flat[i] = 9 * pi / 16  # the limit of Q as q -> 0 (t = k Q vanishes there anyway)
                continue
            Km, Em = mpmath.ellipk(m), mpmath.ellipe(m)
            Q.flat[i] = float(((4 * m - 2) * Em + (2 - 5 * m + 3 * m * m) * Km) / (m * m))
    P, Q, t_in = (np.where(k >= 1, 2.0, x) for x in (P, Q, t_in))
    inside = speed < u
    f = 4 / (3 * pi) * np.where(inside, k * P, P)
    t = 4 * radius / (9 * pi) * np.where(inside, t_in, k * Q)
    rest = big <= 0
    return np.where(rest, 0.0, f), np.where(rest, 0.0, t)
