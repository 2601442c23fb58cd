"""The paper's inverse of an axisymmetric slide (§2.1): Property 1's closed forms for pure
translation and pure rotation, and the subdivision of the rectangle they bound (Property 2).

Every corner the subdivision visits is a full forward integration: the baseline that the
scaling-law table (:mod:`taptraj.inverse.slide_table`) is measured against.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taptraj.errors import SolveError
from taptraj.model.slider import Slider
from taptraj.model.sliding import slide


def spin_torque(slider: Slider) -> float:
    """Frictional torque of pure rotation per unit mu M g (m): t(v=0, omega=1), Property 1."""
    return float(-slider.friction.wrench(0.0, 0.0, 1.0)[2])


def pure_translation_speed(slider: Slider, distance: float) -> float:
    """Speed (m/s) whose pure translation slides ``distance`` (m): d = v0^2 / (2 mu g |f|)."""
    f = math.hypot(*slider.friction.wrench(1.0, 0.0, 0.0)[:2])
    return math.sqrt(2 * slider.mu * slider.g * f * distance)


def pure_rotation_spin(slider: Slider, angle: float) -> float:
    """Spin (rad/s) whose pure rotation turns ``angle`` (rad): alpha = I omega0^2 / (2 mu M g t_spin)."""
    b = slider.body
    return math.copysign(math.sqrt(2 * slider.mu * b.mass * slider.g * spin_torque(slider) * abs(angle) / b.inertia),
                         angle)


@dataclass
class SubdivisionResult:
    """(|v0|, omega0) found by subdivision, with the number of forward integrations used."""

    speed: float
    omega0: float
    evaluations: int
    levels: int


def inverse_subdivision(
    slider: Slider, distance: float, rotation: float, tol: float = 1e-7, forward=None, max_levels: int = 60
) -> SubdivisionResult:
    """The paper's subdivision method (§2.1) for an axisymmetric slider.

    The solution lies in the rectangle ``[0, v_max] x [0, w_max]`` whose sides are the pure
    translation and pure rotation intercepts (Property 1). Each rectangle is split in four; a
    sub-rectangle is dropped when its lower-left corner already slides too far or turns too
    much, or its upper-right corner does neither far enough (Property 2). Splitting stops when
    the surviving rectangles are ``tol`` (relative to the bounds) wide.

    ``forward(speed, omega) -> (distance, rotation)`` defaults to a full integration.
    """
    if distance < 0:
        raise ValueError("distance must be >= 0")
    a = abs(rotation)
    if distance == 0 or a == 0:  # Property 1: the uncoupled arcs have closed forms
        return SubdivisionResult(pure_translation_speed(slider, distance), pure_rotation_spin(slider, rotation), 0, 0)
    if forward is None:

        def forward(v, w):
            p = slide(slider, (v, 0.0), w, rtol=min(1e-10, tol * 1e-3)).final_pose
            return p[0], p[2]

    v_max, w_max = pure_translation_speed(slider, distance), pure_rotation_spin(slider, a)
    cache: dict[tuple[int, int], tuple[float, float]] = {}
    unit = 2**max_levels

    def at(i: int, j: int):
        if (i, j) not in cache:
            cache[(i, j)] = forward(v_max * i / unit, w_max * j / unit)
        return cache[(i, j)]

    cells = [(0, 0, unit)]  # lower-left corner (integer grid) and size
    level = 0
    while cells[0][2] / unit > tol and level < max_levels:
        level += 1
        children = []
        for i, j, size in cells:
            h = size // 2
            for ci, cj in ((i, j), (i + h, j), (i, j + h), (i + h, j + h)):
                x_lo, th_lo = at(ci, cj)
                x_hi, th_hi = at(ci + h, cj + h)
                if x_lo > distance or th_lo > a:  # everything up-right of this corner overshoots
                    continue
                if x_hi < distance or th_hi < a:  # everything down-left of this corner falls short
                    continue
                children.append((ci, cj, h))
        if not children:
            raise SolveError(f"subdivision lost the solution at level {level} (tolerance too tight?)")
        cells = children
    # centre of the surviving cells
    v = float(np.mean([(i + s / 2) for i, _, s in cells])) * v_max / unit
    w = float(np.mean([(j + s / 2) for _, j, s in cells])) * w_max / unit
    return SubdivisionResult(v, math.copysign(w, rotation), len(cache), level)
