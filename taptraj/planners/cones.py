"""What the reachable cone (:mod:`taptraj.inverse.cone`) says about a goal (paper §3.1).

The backprojection at a goal is the cone reflected through the goal: the states from which one
tap reaches it. Its intersection with the start's cone is the set of two-tap subgoals (Fig. 4);
:func:`subgoal_region` returns it clipped to a window as convex polygons. :func:`study_cone` is
what ``taptraj cone`` prints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taptraj.errors import InfeasibleError
from taptraj.geometry import clip_convex, polygon_area
from taptraj.inverse.cone import ReachableCone, reachable_cone
from taptraj.model.device import TappingDevice
from taptraj.model.friction_cone import disk_ratio_limit
from taptraj.model.shapes import Disk
from taptraj.model.slider import Slider


@dataclass(frozen=True, eq=False)
class ConeStudy:
    """The reachable cone at the start and, with a goal, what §3.1 says about reaching it.

    ``cone`` the cone at the start; ``goal`` (2,) = (x m, theta rad) in its plane or None;
    ``backprojection`` the cone reflected through the goal; ``window`` (x_min, x_max,
    theta_min, theta_max) around apex and goal; ``subgoals`` the two-tap subgoal regions in the
    window (convex polygons (k, 2), largest first); ``uniform_disk_limit`` for an axisymmetric
    disk, the largest ``R omega0 / |v0|`` of the cone next to the uniform disk's closed form
    ``2 mu / sqrt(1 + mu^2)`` (striker mu), as a check.
    """

    cone: ReachableCone
    goal: np.ndarray | None = None
    backprojection: ReachableCone | None = None
    window: tuple[float, float, float, float] | None = None
    subgoals: tuple[np.ndarray, ...] = ()
    uniform_disk_limit: tuple[float, float] | None = None

    @property
    def reachable_in_one_tap(self) -> bool | None:
        return None if self.goal is None else self.cone.contains(self.goal)

    def to_dict(self) -> dict:
        out: dict = {"cone": self.cone.to_dict()}
        if self.uniform_disk_limit is not None:
            out["disk_check"] = {"R_ratio_limit": self.uniform_disk_limit[0],
                                 "analytic_uniform_disk": self.uniform_disk_limit[1]}
        if self.goal is not None:
            out["goal"] = {
                "point": self.goal.tolist(),
                "reachable_in_one_tap": self.reachable_in_one_tap,
                "backprojection": self.backprojection.to_dict(),
                "window": list(self.window),
                "subgoal_region": [p.tolist() for p in self.subgoals],
            }
        return out


def study_cone(slider: Slider, device: TappingDevice, direction: float = 0.0, heading: float = 0.0,
               goal=None) -> ConeStudy:
    """The :class:`ConeStudy` along world ``direction`` (rad) for an object at heading ``heading``
    (rad), with an optional ``goal`` (x m, theta rad) in the cone's plane.

    Raises
    ------
    InfeasibleError
        If no tap can push the object along the direction either way.
    """
    cone = reachable_cone(slider, device, direction, (0.0, 0.0, heading))
    if not cone.wedges:
        raise InfeasibleError(f"no tap can push this object along {math.degrees(direction):.2f} deg "
                              "(the striker's friction cone points elsewhere at every contact)")
    check = None
    fp = slider.body.footprint
    if isinstance(fp, Disk) and slider.axisymmetric:
        mu = device.striker.mu
        check = (cone.ratio_limit * fp.radius, disk_ratio_limit(1.0, 0.5, mu))  # the uniform disk's: rho^2 = R^2 / 2
    if goal is None:
        return ConeStudy(cone, uniform_disk_limit=check)
    goal = np.asarray(goal, dtype=float)
    back = cone.backprojection(goal)
    window = subgoal_window(cone, goal)
    return ConeStudy(cone, goal, back, window, tuple(subgoal_region(cone, back, window)), check)


def subgoal_window(cone: ReachableCone, goal) -> tuple[float, float, float, float]:
    """A window (x_min, x_max, theta_min, theta_max) around apex and goal with room for the cones."""
    xs = [cone.apex[0], goal[0]]
    span = max(abs(goal[0] - cone.apex[0]), 1e-3)
    t_span = max(abs(goal[1] - cone.apex[1]), cone.half_width * span, 1e-3)
    return (min(xs) - 0.5 * span, max(xs) + 0.5 * span,
            min(cone.apex[1], goal[1]) - 0.6 * t_span, max(cone.apex[1], goal[1]) + 0.6 * t_span)


def subgoal_region(start: ReachableCone, goal: ReachableCone, window) -> list[np.ndarray]:
    """Two-tap subgoals (Fig. 4): ``start`` cone ∩ ``goal`` backprojection within ``window``.

    ``window`` = (x_min, x_max, theta_min, theta_max). Returns convex polygons (k, 2) of
    (x, theta) corners, largest first; pass ``goal = cone.backprojection(g)``.
    """
    x0, x1, t0, t1 = window
    box = np.array([[x0, t0], [x1, t0], [x1, t1], [x0, t1]], dtype=float)
    reach = 4 * max(x1 - x0, 1e-9)
    # the slopes are steep in m and shallow in rad: clip in a plane scaled to the window's aspect
    scale = np.array([1.0, (x1 - x0) / max(t1 - t0, 1e-12)])
    parts = []
    for a in start.polygons(reach):
        for b in goal.polygons(reach):
            p = clip_convex(clip_convex(a * scale, b * scale), box * scale) / scale
            if polygon_area(p * scale) > 1e-12 * (x1 - x0) ** 2:
                parts.append(p)
    return sorted(parts, key=lambda p: -polygon_area(p * scale))
