"""The reachable displacement cone (paper §3.1) and its backprojection at a goal.

The plane. Configuration space is cut along one world direction: ``x`` (m) is the distance
travelled along ``direction`` and ``theta`` (rad) the object's heading. By the scaling law
every initial twist ``k * (v0, omega0)`` slides ``k^2`` times as far and turns ``k^2`` times as
much, so the displacements of one tap form rays from the start whose slopes ``dtheta/dx`` are
set by the velocity ratio ``omega0/|v0|`` alone, and the friction cone bounds that ratio
(§2.2). Taps that push along ``+direction`` fill one :class:`Wedge` (``sign = +1``), taps that
push along ``-direction`` another (``sign = -1``). Slopes are always ``dtheta/dx`` in the plane
(rad/m): a wedge holds the states ``apex + (x, s x)`` with ``sign * x > 0`` and ``s`` between
its ``slope_min`` and ``slope_max``.

How the slopes are found.

* Axisymmetric objects (the paper's disks): the producible velocity-ratio interval comes from
  :func:`~taptraj.inverse.ratios.velocity_ratios` (analytic for the disk) and each end is mapped to
  a displacement slope by the slide table (:class:`~taptraj.inverse.slide_table.SlideTable`):
  exact, and the same for every direction.
* Other objects: the ratio interval along the direction (boundary search over contacts) is
  mapped to slopes by forward slides of the two extreme twists with v0 along the direction. The
  slide of such an object drifts a little sideways and the slope is measured along the
  direction, so this cone is an approximation to the true (curved) reachable set; it ignores
  gaps inside the ratio interval (disjoint ratio sets are reported in ``ratio_intervals``).

The device's speed range truncates the cone far from the apex; the cone here is the paper's
unbounded one and the planner checks speeds separately.

The backprojection at a goal (§3.1) is the cone reflected through the goal (:meth:`ReachableCone.backprojection`):
the states from which one tap reaches it. Two-tap subgoal regions are in :mod:`taptraj.planners.cones`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import Enum

import numpy as np

from taptraj.inverse.ratios import velocity_ratios
from taptraj.inverse.slide_table import SlideTable
from taptraj.model.device import TappingDevice
from taptraj.model.slider import Slider
from taptraj.model.sliding import slide


@dataclass(frozen=True)
class Wedge:
    """One half of a reachable cone: taps pushing along ``sign`` (+1 or -1) times the direction.

    ``slope_min``, ``slope_max`` bound ``dtheta/dx`` (rad/m) in the cone's plane;
    ``ratio_min``, ``ratio_max`` are the velocity ratios omega0/|v0| (rad/m) that give them and
    ``ratio_intervals`` the full producible ratio set along that push direction.
    """

    sign: int
    slope_min: float
    slope_max: float
    ratio_min: float
    ratio_max: float
    ratio_intervals: tuple[tuple[float, float], ...] = ()

    def contains(self, dx: float, dtheta: float, tol: float = 1e-9) -> bool:
        """Whether the displacement ``(dx m, dtheta rad)`` from the apex lies in the wedge."""
        if self.sign * dx <= 0:
            return False
        s = dtheta / dx
        return self.slope_min - tol <= s <= self.slope_max + tol

    def polygon(self, apex, reach: float) -> np.ndarray:
        """The wedge cut at ``|x| = reach`` (m): a triangle (3, 2) of (x, theta) corners."""
        x0, t0 = apex
        x1 = x0 + self.sign * reach
        dx = x1 - x0
        return np.array([[x0, t0], [x1, t0 + self.slope_min * dx], [x1, t0 + self.slope_max * dx]])


class ConeMethod(str, Enum):
    """How a cone's wedges were computed (:attr:`ReachableCone.method`)."""

    TABLE = "table"  # exact: the scaling-law table of an axisymmetric object
    FORWARD_SLIDES = "forward-slides"  # approximate: forward slides of sampled taps (see the module)


@dataclass(frozen=True)
class ReachableCone:
    """The displacements one tap can make, as a cone at ``apex`` in the (x, theta) plane.

    ``apex`` (2,) = (x m, theta rad); ``direction`` (rad) the world direction of the plane's x
    axis; ``wedges`` the taps along +x and -x (a direction no tap can push along has no wedge);
    ``method`` (:class:`ConeMethod`) ``table`` (exact, axisymmetric) or ``forward-slides``
    (approximate, see module).
    """

    apex: np.ndarray
    direction: float
    wedges: tuple[Wedge, ...]
    method: ConeMethod

    @property
    def half_width(self) -> float:
        """Largest |dtheta/dx| (rad/m) of the cone: the rotation per translation one tap gives."""
        return max((max(abs(w.slope_min), abs(w.slope_max)) for w in self.wedges), default=0.0)

    @property
    def ratio_limit(self) -> float:
        """Largest |omega0|/|v0| (rad/m) among the wedges' ratios."""
        return max((max(abs(w.ratio_min), abs(w.ratio_max)) for w in self.wedges), default=0.0)

    def wedge(self, sign: int) -> Wedge | None:
        return next((w for w in self.wedges if w.sign == sign), None)

    def contains(self, point, tol: float = 1e-9) -> bool:
        """Whether the state ``point`` = (x m, theta rad) is reachable from the apex in one tap."""
        dx, dt = float(point[0] - self.apex[0]), float(point[1] - self.apex[1])
        if dx == 0 and dt == 0:
            return True
        return any(w.contains(dx, dt, tol) for w in self.wedges)

    def backprojection(self, goal) -> "ReachableCone":
        """The states that reach ``goal`` (x, theta) in one tap: this cone reflected through it."""
        flipped = tuple(replace(w, sign=-w.sign) for w in self.wedges)
        return ReachableCone(np.asarray(goal, dtype=float), self.direction, flipped, self.method)

    def polygons(self, reach: float) -> list[np.ndarray]:
        """Each wedge as a triangle cut at distance ``reach`` (m) from the apex."""
        return [w.polygon(self.apex, reach) for w in self.wedges]

    def to_dict(self) -> dict:
        return {
            "apex": self.apex.tolist(),
            "direction": self.direction,
            "method": self.method.value,
            "half_width": self.half_width,
            "ratio_limit": self.ratio_limit,
            "wedges": [
                {"sign": w.sign, "slopes": [w.slope_min, w.slope_max], "ratios": [w.ratio_min, w.ratio_max],
                 "ratio_intervals": [list(q) for q in w.ratio_intervals]}
                for w in self.wedges
            ],
        }


def reachable_cone(slider: Slider, device: TappingDevice, direction: float = 0.0, pose0=(0.0, 0.0, 0.0),
                   table: SlideTable | None = None, sides: tuple[int, ...] = (1, -1)) -> ReachableCone:
    """The reachable displacement cone of one tap from ``pose0`` along world ``direction``.

    Parameters
    ----------
    slider : Slider
    device : TappingDevice
    direction : float
        World direction (rad) of the cone plane's x axis.
    pose0 : array_like, shape (3,)
        The object's footprint pose; the apex is (0, pose0[2]).
    table : SlideTable, optional
        A prebuilt table for an axisymmetric slider (else built here).
    sides : tuple of int
        The wedges to compute: taps pushing along ``+direction`` (1) and/or ``-direction`` (-1).

    Returns
    -------
    ReachableCone

    Examples
    --------
    >>> from taptraj.config import load_tap_problem
    >>> cone = reachable_cone(*load_tap_problem("problems/disk_tap.yaml"))
    >>> round(cone.ratio_limit * 0.05, 4)  # R omega0/|v0| <= 2 mu / sqrt(1 + mu^2)
    0.5747
    """
    pose0 = np.asarray(pose0, dtype=float)
    axi = slider.friction.axisymmetric and slider.friction.homogeneous
    if axi and table is None:
        table = SlideTable(slider)
    wedges = []
    for sign in sides:
        psi = direction if sign > 0 else direction + math.pi
        rs = velocity_ratios(slider.body, pose0, device.striker, psi)
        if rs.empty:
            continue
        lo, hi = rs.bounds
        e = np.array([math.cos(psi), math.sin(psi)])
        slopes = []
        for k in (lo, hi):
            if axi:
                final, _ = table.final(e, k, (0.0, 0.0, 0.0))
                per_distance = final[2] / math.hypot(final[0], final[1])
            else:
                d = slide(slider, e, k, pose0, rtol=1e-8).displacement
                per_distance = d[2] / float(d[:2] @ e)
            slopes.append(sign * per_distance)  # dtheta/dx in the plane: x = sign * distance
        wedges.append(Wedge(sign, min(slopes), max(slopes), lo, hi, rs.intervals))
    return ReachableCone(np.array([0.0, pose0[2]]), float(direction), tuple(wedges),
                         ConeMethod.TABLE if axi else ConeMethod.FORWARD_SLIDES)
