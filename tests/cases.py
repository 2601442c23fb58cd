"""Shared test problems, most with analytic answers (SI units)."""

from __future__ import annotations

import math

from taptraj.config import slider_from_blocks

G = 9.81


def disk(radius=0.05, mass=0.2, mu=0.3, **obj):
    return slider_from_blocks({"shape": "disk", "radius": radius, "mass": mass, **obj}, {"mu": mu})


def ring(radius=0.05, inner=0.03, mass=0.2, mu=0.3):
    return disk(radius, mass, mu, support={"kind": "ring", "inner_radius": inner})


def square(side=0.06, mass=0.2, mu=0.3, resolution=8, **obj):
    return slider_from_blocks(
        {"shape": "square", "side": side, "mass": mass, "support": {"kind": "uniform", "resolution": resolution}, **obj},
        {"mu": mu},
    )


def translation_distance(v0, mu):
    """Pure translation stops after v0^2 / (2 mu g)."""
    return v0**2 / (2 * mu * G)


def translation_time(v0, mu):
    return v0 / (mu * G)


def disk_spin_angle(omega0, radius, mu):
    """Uniform disk in pure rotation: torque (2/3) mu M g R, I = M R^2 / 2 -> theta = 3 R w^2 / (8 mu g)."""
    return 3 * radius * omega0**2 / (8 * mu * G)


def square_spin_torque(side):
    """Mean distance from the centre of a square of side a: a (sqrt 2 + asinh 1) / 6."""
    return side * (math.sqrt(2) + math.asinh(1.0)) / 6


# The reference case (computed independently): uniform disk R = 0.05, M = 0.2, mu = 0.3,
# v0 = (0.5, 0), omega0 = 10 -> rest at x = 0.054145 m, theta = 1.2302 rad (to about 2e-5) after about 0.228 s.
REFERENCE = dict(v0=(0.5, 0.0), omega0=10.0, x=0.054145, theta=1.2302, tol=3e-5, stop_time=0.228)

# Farkas et al. (PRL 2003): a uniform disk comes to rest with v / (R omega) -> 0.653.
RATIO_AT_REST = 1 / 0.653
