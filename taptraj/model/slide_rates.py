"""The slide's equations of motion: eq. (3)-(4) in time and in log-speed time, and the
frozen-direction tail that closes a slide.

State and frames. The time-domain state is ``(x, y, theta, vx, vy, omega)``: the centre of mass
(m, world frame), the heading (rad) and the world-frame twist (m/s, rad/s); the equations of
motion are the paper's eq. (3)-(4) in the plane,

    M dv/dt = mu M g f(twist),    I domega/dt = mu M g t(twist),

with the friction law ``(f, t)`` of :mod:`taptraj.model.friction`.

The rest singularity. Friction stays finite as the object stops while the twist direction
jumps, so time is a poor independent variable near rest. With the speed norm
``s = sqrt(|v|^2 + (rho omega)^2)`` (rho the gyration radius: s^2 is twice the kinetic energy
per unit mass) and the unit twist direction ``n``, :func:`rate_in_u` gives the rates in
``u = ln(s0 / s)``. The direction ``n(u)`` then obeys an ODE free of ``s`` (for homogeneous laws),
the time and displacements decay like ``e^{-u}`` and ``e^{-2u}``, and the remainder after
``u = U`` is the closed-form stop of a frozen direction (:func:`frozen_tail`). Every numpy
function here also evaluates on CasADi expressions (the NLP collocates them, :mod:`taptraj.nlp`).
"""

from __future__ import annotations

import numpy as np

from taptraj.model.friction import ops_for
from taptraj.model.slider import Slider


def planar_rates(slider: Slider, state):
    """Time derivative of ``state = (x, y, theta, vx, vy, omega)`` (COM pose and world twist).

    The paper's eq. (3)-(4) in the plane, for numpy arrays (rows broadcast) or CasADi
    expressions (a transcription collocates this). Singular at rest, where the friction
    direction is undefined; :func:`slide` integrates in log-speed time instead.
    """
    x, y, theta, vx, vy, omega = (state[i] for i in range(6))
    ax, ay, alpha = slider.acceleration(theta, vx, vy, omega)
    return vx, vy, omega, ax, ay, alpha


def axisymmetric_rates(slider: Slider, v, omega):
    """Eq. (3)-(4) for an axisymmetric slider moving along +x: ``(dv/dt, domega/dt)``."""
    ax, _, alpha = slider.acceleration(0.0, v, 0.0, omega)
    return ax, alpha


def rate_in_u(u, y, slider: Slider, s0):
    """d/du of ``y = (X, Y, theta, n_x, n_y, n_w, t)`` with u = ln(s0/s); numpy or CasADi.

    ``(X, Y)`` is the centre of mass (m), ``theta`` the heading (rad), ``n`` the unit twist
    direction ``(v_x, v_y, rho omega) / s`` (world frame; normalised here, so any positive
    multiple will do) and ``t`` the time (s). Only ``y[2:6]`` are read, so a 6-component state
    (no time) works too. numpy arrays (7, ...) broadcast; CasADi expressions give a (7, 1)
    expression: the NLP collocates this same function (:mod:`taptraj.nlp`).
    """
    ops = ops_for(y, u, s0)
    theta = y[2]
    norm = ops.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5])
    n = (y[3] / norm, y[4] / norm, y[5] / norm)
    s = s0 * ops.exp(-u)
    rho = slider.rho
    ax, ay, alpha = slider.acceleration(theta, s * n[0], s * n[1], s * n[2] / rho)
    a = (ax, ay, rho * alpha)
    na = n[0] * a[0] + n[1] * a[1] + n[2] * a[2]  # ds/dt = n.a < 0 (dissipation)
    dn = [-(a[i] - na * n[i]) / na for i in range(3)]
    dt = -s / na
    return ops.stack([s * n[0] * dt, s * n[1] * dt, s * n[2] / rho * dt, dn[0], dn[1], dn[2], dt])


def frozen_tail(slider: Slider, y, s):
    """The rest of a slide from speed norm ``s`` with its direction frozen; numpy or CasADi.

    With the direction ``n = y[3:6] / |y[3:6]|`` held fixed the (homogeneous) friction is
    constant, so the speed falls linearly to 0 after ``dt = s / -(n . a)`` while the centre of
    mass travels ``s dt / 2`` along ``n``. Returns ``((dX, dY, dtheta), dt)``: m, m, rad and s.
    """
    ops = ops_for(y, s)
    norm = ops.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5])
    n = (y[3] / norm, y[4] / norm, y[5] / norm)
    rho = slider.rho
    ax, ay, alpha = slider.acceleration(y[2], s * n[0], s * n[1], s * n[2] / rho)
    na = n[0] * ax + n[1] * ay + n[2] * rho * alpha
    dt = s / -na
    travel = s * dt / 2
    return (n[0] * travel, n[1] * travel, n[2] / rho * travel), dt


def add_tail(slider: Slider, y, s):
    """The rest pose of the COM and the stop time from state ``y`` (7,) at speed norm ``s`` (numpy),
    closed by :func:`frozen_tail`."""
    (dx, dy, dth), dt = frozen_tail(slider, y, s)
    com = np.array([y[0] + dx, y[1] + dy, y[2] + dth])
    return com, float(y[6] + dt)
