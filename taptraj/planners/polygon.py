"""Two-tap subgoals of a polygon in its full planar configuration space (x, y, theta).

A polygon's reachable set turns with it (:mod:`taptraj.inverse.polygon_reach`), so the disk's
picture, one cone in one plane towards the goal, does not carry over: at headings where no edge's
friction cone holds the direction to the goal, the plane holds no tap at all. Here the first tap
may push in any direction an edge allows, and the goal's backprojection is taken at the heading
the subgoal has.

Coordinates are centre-of-mass poses (:func:`~taptraj.model.shapes.com_pose`): a tap moves the
centre of mass along its impulse (the paper's ignore-normal model, §2.1.1: the small sideways
drift is left to the next tap) by its length ``lam`` (m) and turns it by ``lam * turn``.

The search (:class:`TwoTapSearch`). The first taps are a fan over every edge
(:meth:`~taptraj.inverse.polygon_reach.PolygonReach.rays`: push angles across each edge's cone,
ratios across its interval) at lengths on a geometric grid; every one of those subgoals is
checked exactly for the second tap: the direction from it to the goal, the rotation still to do
per distance, the ratio that gives it and whether an edge's cone and interval hold it (its
``slack``, a fraction of the interval and of the cone, :meth:`~taptraj.inverse.polygon_reach.PolygonReach.slack`)
within the device's lengths. So the set is exact along each first tap's ray at the grid's
lengths; the only approximations are the fan's spacing, the length grid, and the module's
turn map. With an error ellipse (the conservative planner) the subgoal's ellipse boundary,
sampled at ``ELLIPSE_POINTS`` points, must lie in the backprojection too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from taptraj.geometry import wrap_angle
from taptraj.inverse.polygon_reach import PolygonReach
from taptraj.model.shapes import Body, com_pose, footprint_pose

#: lengths per first-tap ray
LENGTHS = 64
#: slack the second tap of a two-tap plan keeps (a fraction of its edge's interval and cone): a
#: subgoal at the edge of the goal's backprojection is reached by a first tap so small that its
#: execution error (the device's placement alone) undoes it
DEPTH = 0.25
#: targets the planner tries in turn (:meth:`TwoTapSearch.subgoals`)
CANDIDATES = 6
#: points on an error ellipse's boundary that must stay in the goal's backprojection
ELLIPSE_POINTS = 8


@dataclass(frozen=True)
class Subgoal:
    """A tap's target: ``pose`` (3,) the footprint pose it aims at (world), ``expected`` the taps
    to the goal from the tap's start (1: straight to the goal, 2: through this subgoal),
    ``length`` (m) and ``direction`` (rad, world) of its centre-of-mass travel, ``slack`` of the
    next tap (None for a tap straight to the goal), ``scale`` the largest factor on the tap's
    error ellipse checked to stay in the backprojection (None if no ellipse was asked for)."""

    pose: np.ndarray
    expected: int
    length: float
    direction: float
    slack: float | None = None
    scale: float | None = None


class TwoTapSearch:
    """Two-tap plans of one polygon (see the module docstring).

    Parameters
    ----------
    reach : PolygonReach
    body : Body
    inset : float
        Slack every planned tap keeps inside its edge's interval and cone (a fraction).
    """

    def __init__(self, reach: PolygonReach, body: Body, inset: float = 0.05):
        self.reach, self.body, self.inset = reach, body, float(inset)
        self.rho = math.sqrt(reach.rho2)
        self.rel, self.ratio = reach.rays(inset=inset)
        self.turn = reach.turn(self.ratio)

    # ------------------------------------------------------------------ one tap
    def tap_slack(self, start, goal) -> np.ndarray:
        """Slack of the one tap from each centre-of-mass pose ``start`` (m, 3) to ``goal`` (3,):
        its push angle in an edge's cone and the ratio its rotation per distance needs in that
        edge's interval; ``-inf`` outside the device's lengths."""
        start = np.atleast_2d(start)
        d = np.asarray(goal, float)[:2] - start[:, :2]
        dist = np.hypot(d[:, 0], d[:, 1])
        rel = wrap_angle(np.arctan2(d[:, 1], d[:, 0]) - start[:, 2])
        with np.errstate(divide="ignore", invalid="ignore"):
            turn = wrap_angle(goal[2] - start[:, 2]) / dist
        ratio = self.reach.ratio_for(turn)
        s = self.reach.slack(rel, np.nan_to_num(ratio, nan=0.0))
        ok = np.isfinite(ratio) & (dist >= self.reach.length_min) & (dist <= self.reach.length_max)
        return np.where(ok, s, -np.inf)

    # ------------------------------------------------------------------ the plan
    def subgoal(self, pose, goal, errors=None, toward_goal: bool = False) -> Subgoal | None:
        """The best of :meth:`subgoals` (None if there is none)."""
        found = self.subgoals(pose, goal, errors, toward_goal, 1)
        return found[0] if found else None

    def subgoals(self, pose, goal, errors=None, toward_goal: bool = False, count: int = CANDIDATES) -> list[Subgoal]:
        """Targets for the next tap from footprint pose ``pose`` to footprint pose ``goal``, best first.

        The goal itself if one tap reaches it; then subgoals of two-tap plans whose second tap
        keeps the slack ``DEPTH`` (at least the ``inset``), nearest the start (``toward_goal``:
        nearest the goal) in the (x, y, rho theta) metric, one per first-tap ray, up to ``count``
        in all (the planner tries them in turn: a tap the model says is feasible can still miss
        its edge by the turn map's approximation). ``errors`` = (along, rotation, lateral): the
        tap's error ellipse's semi-axes per unit length along its travel, per unit rotation, and
        sideways per unit length; every sampled point of its boundary must reach the goal in one
        tap too.
        """
        c = com_pose(self.body, np.asarray(pose, float))
        g = com_pose(self.body, np.asarray(goal, float))
        out = []
        if self.tap_slack(c, g)[0] >= 0.0:
            d = g[:2] - c[:2]
            out.append(Subgoal(np.asarray(goal, float).copy(), 1, float(np.hypot(*d)), float(math.atan2(d[1], d[0]))))
        lam = self._lengths(c, g)
        psi = (self.rel + c[2])[:, None]  # (m, 1) world push angles
        L = lam[None, :]
        s = np.stack(np.broadcast_arrays(c[0] + L * np.cos(psi), c[1] + L * np.sin(psi),
                                         c[2] + L * self.turn[:, None]), axis=-1).reshape(-1, 3)
        ok = self.tap_slack(s, g) >= max(self.inset, DEPTH)
        if errors is not None and np.any(ok):
            idx = np.nonzero(ok)[0]
            fits = self._ellipse_fits(s[idx], np.repeat(psi[:, 0], len(lam))[idx],
                                      np.tile(lam, len(psi))[idx], np.repeat(self.turn, len(lam))[idx], g,
                                      errors, 1.0)
            ok[idx[~fits]] = False
        ref = g if toward_goal else c
        off = s - ref
        dist = np.where(ok, np.sqrt(off[:, 0] ** 2 + off[:, 1] ** 2 + (self.rho * wrap_angle(off[:, 2])) ** 2), np.inf)
        per_ray = dist.reshape(len(psi), len(lam))
        best = np.argmin(per_ray, axis=1)
        order = np.argsort(per_ray[np.arange(len(psi)), best])
        for i in order[: max(count - len(out), 0)]:
            k = int(best[i])
            if not np.isfinite(per_ray[i, k]):
                break
            j = i * len(lam) + k
            sub = Subgoal(footprint_pose(self.body, s[j]), 2, float(lam[k]), float(psi[i, 0]),
                          float(self.tap_slack(s[j], g)[0]))
            out.append(sub if errors is None else self.with_scale(pose, sub, goal, errors))
        return out

    def with_scale(self, pose, sub: Subgoal, goal, errors, top: float = 4.0) -> Subgoal:
        """``sub`` with ``scale``: the largest factor (up to ``top``) on the error ellipse of the tap
        from ``pose`` to it whose sampled boundary still reaches ``goal`` in one tap (bisection;
        0 if not even the subgoal does)."""
        c = com_pose(self.body, np.asarray(pose, float))
        s = com_pose(self.body, sub.pose)
        g = com_pose(self.body, np.asarray(goal, float))
        turn = (s[2] - c[2]) / sub.length
        args = (s[None], np.array([sub.direction]), np.array([sub.length]), np.array([turn]), g, errors)
        if self._ellipse_fits(*args, top)[0]:
            return replace(sub, scale=top)
        lo, hi = 0.0, top
        for _ in range(12):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if self._ellipse_fits(*args, mid)[0] else (lo, mid)
        return replace(sub, scale=lo)

    def _lengths(self, c, g) -> np.ndarray:
        """First-tap lengths (m): a geometric grid up to what two taps may need (the distance
        and the rotation at the smallest turn per distance the fan holds, twice), within the
        device's lengths."""
        dist = float(np.hypot(*(g[:2] - c[:2])))
        rot = abs(wrap_angle(g[2] - c[2]))
        turn = float(np.max(np.abs(self.turn)))
        top = min(self.reach.length_max, 2.0 * (dist + rot / max(turn, 1e-12)) + 1e-3)
        low = max(self.reach.length_min, 1e-3 * top)
        return np.geomspace(low, max(top, 1.01 * low), LENGTHS)

    def _ellipse_points(self, centre, psi, lam, turn, errors, scale: float) -> np.ndarray:
        """Points (n, q, 3) on the boundary of each tap's error ellipse about its subgoal ``centre``
        (n, 3): semi-axes ``scale * (along * lam, lateral * lam, rotation * |lam turn|)``, sampled
        in the travel-rotation and travel-sideways planes."""
        along, rot, lat = errors
        q = np.linspace(0, 2 * math.pi, ELLIPSE_POINTS, endpoint=False)
        a = scale * along * lam[:, None] * np.cos(q)[None, :]
        t = scale * rot * np.abs(lam * turn)[:, None] * np.sin(q)[None, :]
        side = scale * lat * lam[:, None] * np.sin(q)[None, :]
        ex, ey = np.cos(psi)[:, None], np.sin(psi)[:, None]
        dx, dy = a * ex - side * ey, a * ey + side * ex
        return centre[:, None, :] + np.stack([dx, dy, t], axis=-1)

    def _ellipse_fits(self, centre, psi, lam, turn, g, errors, scale: float) -> np.ndarray:
        pts = self._ellipse_points(centre, psi, lam, turn, errors, scale)
        n, q, _ = pts.shape
        return np.all((self.tap_slack(pts.reshape(-1, 3), g) >= 0).reshape(n, q), axis=1)
