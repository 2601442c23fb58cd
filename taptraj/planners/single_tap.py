"""Single-tap planning (paper §2): a wanted displacement -> one device command, re-simulated.

The problem splits in two (§2): the inverse sliding problem gives the initial twist that
slides the object by the displacement (:class:`~taptraj.inverse.sliding.InverseSolver`:
the fast table for axisymmetric objects, a full root find otherwise), and the inverse impact
gives the strike that starts it with that twist
(:func:`~taptraj.inverse.command.command_for_twist`). Every command is then fired again through
the forward model (contact, impact, slide; :func:`~taptraj.model.device.simulate_command`)
and the pose it really reaches is reported next to the prediction.

Frames: a move ``(dx, dy, dtheta)`` is a displacement of the footprint-centre pose in the
world (m, m, rad) from the object's pose ``pose0``. Requests one tap cannot make (too much
rotation per translation: outside the reachable cone of §3.1; a pure rotation; a speed the
device cannot fire) raise :class:`~taptraj.errors.InfeasibleError` naming the nearest move
that can be made.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taptraj.errors import InfeasibleError
from taptraj.inverse.command import command_for_twist
from taptraj.model.device import (check_speed_range, Command, round_command, simulate_command, TapOutcome,
    TappingDevice)
from taptraj.inverse.impact import ImpactInfeasible, InverseImpact
from taptraj.inverse.ratios import velocity_ratios
from taptraj.inverse.sliding import InverseSlide, InverseSolver, inverse_solver
from taptraj.model.slider import Slider
from taptraj.inverse.cone import reachable_cone


class OutsideConeError(InfeasibleError):
    """The move needs more rotation per translation than one tap gives; ``nearest_move`` (3,)
    is the reachable move nearest to it (m, m, rad; see :meth:`TapPlanner.nearest_move`)."""

    def __init__(self, message: str, nearest_move: np.ndarray | None, needed_ratio: float | None = None,
                 ratios=None):
        super().__init__(message)
        self.nearest_move = nearest_move
        self.needed_ratio = needed_ratio  # omega0 / |v0| (rad/m) the move needs
        self.ratios = ratios  # the RatioSet one tap gives along the move's push direction


@dataclass(frozen=True, eq=False)
class TapPlan:
    """One planned tap, checked by forward re-simulation.

    ``move`` (3,) the wanted displacement and ``goal_pose`` (3,) = ``pose0 + move``;
    ``inverse_slide`` the initial twist and its predicted rest pose; ``inverse_impact`` the strike
    (contact, approach, speed, impulse) that gives that twist; ``command`` the device command;
    ``outcome`` the command fired through the forward model. With rounding asked for,
    ``rounded_command`` and ``rounded_outcome`` are the command rounded to the device's pose
    resolution (§3.4) and its re-simulation (None if it misses the object; ``rounded_miss``
    then says why). Poses are footprint-centre poses (m, m, rad), world frame.
    """

    move: np.ndarray
    pose0: np.ndarray
    goal_pose: np.ndarray
    inverse_slide: InverseSlide
    inverse_impact: InverseImpact
    command: Command
    outcome: TapOutcome
    rounded_command: Command | None = None
    rounded_outcome: TapOutcome | None = None
    rounded_miss: str | None = None

    @property
    def predicted_pose(self) -> np.ndarray:
        """Rest pose predicted for the planned twist (inverse sliding, checked by a slide)."""
        return self.inverse_slide.verified_pose

    @property
    def verified_pose(self) -> np.ndarray:
        """Rest pose of the command re-simulated: contact, impact, slide."""
        return self.outcome.final_pose

    @property
    def error(self) -> np.ndarray:
        """verified - goal pose (m, m, rad)."""
        return self.verified_pose - self.goal_pose

    @property
    def mode(self) -> str:
        return self.outcome.mode

    def to_dict(self) -> dict:
        """Plain numbers for JSON output."""
        o = self.outcome
        out = {
            "command": self.command.to_dict(),
            "predicted_pose": self.predicted_pose.tolist(),
            "verified_pose": self.verified_pose.tolist(),
            "mode": self.mode,
            "pose0": self.pose0.tolist(),
            "move": self.move.tolist(),
            "goal_pose": self.goal_pose.tolist(),
            "error": self.error.tolist(),
            "twist": {"v0": self.inverse_slide.v0.tolist(), "omega0": self.inverse_slide.omega0},
            "contact_point": o.contact_point.tolist(),
            "contact_normal": o.contact.normal.tolist(),
            "contact_kind": o.contact.kind.value,
            "impulse": o.impulse.tolist(),
            "incidence": self.inverse_impact.incidence,
            "striker_velocity_after": o.impact.striker_velocity_after.tolist(),
            "stop_time": o.slide.stop_time,
        }
        if self.rounded_command is not None:
            r = {"command": self.rounded_command.to_dict()}
            if self.rounded_outcome is not None:
                ro = self.rounded_outcome
                r.update(verified_pose=ro.final_pose.tolist(), mode=ro.mode,
                         error=(ro.final_pose - self.goal_pose).tolist())
            else:
                r["miss"] = self.rounded_miss
            out["rounded"] = r
        return out


class TapPlanner:
    """Plans single taps for one slider and tapping device (caches the inverse-sliding solver).

    Parameters
    ----------
    slider : Slider
    device : TappingDevice
    rtol : float
        Tolerance of the forward slides used to check plans.
    solver : InverseSolver, optional
        An inverse-sliding solver for the same slider (default: the one shared by every slider of
        its value, :func:`~taptraj.inverse.sliding.inverse_solver`).

    Examples
    --------
    >>> from taptraj.config import load_tap_problem
    >>> planner = TapPlanner(*load_tap_problem("problems/disk_tap.yaml"))
    >>> plan = planner.plan([0.01, 0.0, 0.02])
    >>> bool(np.all(np.abs(plan.error) < 1e-6))
    True
    """

    def __init__(self, slider: Slider, device: TappingDevice, rtol: float = 1e-10,
                 solver: InverseSolver | None = None):
        if solver is not None and solver.slider.key != slider.key:
            raise ValueError("the shared InverseSolver belongs to another slider")
        self.slider = slider
        self.device = device
        self.rtol = rtol
        self._solver = solver

    @property
    def solver(self) -> InverseSolver:
        if self._solver is None:
            self._solver = inverse_solver(self.slider)
        return self._solver

    def plan(self, move, pose0=(0.0, 0.0, 0.0), round_to_resolution: bool = False, nearest: bool = True) -> TapPlan:
        """The command that moves the object resting at ``pose0`` by ``move`` = (dx, dy, dtheta).

        ``nearest``: on a move outside the reachable cone, find the nearest reachable move for
        the error (:meth:`nearest_move`; a few seconds for a nonaxisymmetric object).

        Raises
        ------
        OutsideConeError
            If one tap cannot give that much rotation for that translation.
        InfeasibleError
            For a pure rotation, or a strike outside the device's speed range.
        """
        move = np.asarray(move, dtype=float)
        pose0 = np.asarray(pose0, dtype=float)
        if move.shape != (3,) or not np.all(np.isfinite(move)) or not np.all(np.isfinite(pose0)):
            raise InfeasibleError("move and pose must be three finite numbers each")
        distance = float(np.hypot(move[0], move[1]))
        if distance == 0:
            if move[2] == 0:
                raise InfeasibleError("nothing to do: the move is zero")
            raise InfeasibleError("one tap cannot rotate the object in place: every tap translates it "
                                  "(a pure rotation lies outside every reachable cone)")
        direction = math.atan2(move[1], move[0])
        inv = self.solver.solve(distance, float(move[2]), direction, pose0, rtol=self.rtol)
        try:
            cmd, imp = command_for_twist(self.slider, self.device, inv.v0, inv.omega0, pose0,
                                         check_speed=False)
        except ImpactInfeasible as e:
            raise self._outside_cone(move, pose0, inv, e, nearest) from None
        # displacement grows with the square of the striker speed at a fixed strike geometry
        lo, hi = ((d / imp.speed) ** 2 * distance for d in (self.device.speed_min, self.device.speed_max))
        check_speed_range(self.device, imp.speed, f" (this geometry moves the object between "
                          f"{lo:.4g} m and {hi:.4g} m)")
        outcome = simulate_command(self.slider, self.device, cmd, pose0, rtol=self.rtol)
        rounded = rounded_out = miss = None
        if round_to_resolution:
            rounded = round_command(cmd, self.device)
            try:
                rounded_out = simulate_command(self.slider, self.device, rounded, pose0, rtol=self.rtol)
            except InfeasibleError as e:
                miss = str(e)
        return TapPlan(move, pose0, pose0 + move, inv, imp, cmd, outcome, rounded, rounded_out, miss)

    def _outside_cone(self, move, pose0, inv: InverseSlide, err: ImpactInfeasible, nearest: bool) -> InfeasibleError:
        """The error for a move one tap cannot make, naming the nearest reachable move."""
        d = float(np.hypot(move[0], move[1]))
        what = f"move ({move[0]:+.4g} m, {move[1]:+.4g} m, {move[2]:+.4g} rad)"
        if err.nearest is None:
            return OutsideConeError(f"{what}: no tap can move this object ({err})", None)
        speed = float(np.hypot(*inv.v0))
        psi = math.atan2(inv.v0[1], inv.v0[0])
        ratios = velocity_ratios(self.slider.body, pose0, self.device.striker, psi)
        mu = self.device.striker.mu
        if ratios.empty:
            why = (f"no tap pushes the object along {math.degrees(psi):.2f} deg (the friction cone, "
                   f"striker mu = {mu:g}, points elsewhere at every contact)")
        else:
            have = ", ".join(f"[{lo:+.4g}, {hi:+.4g}]" if hi > lo else f"{{{lo:+.4g}}}"
                             for lo, hi in ratios.intervals)
            why = (f"it needs {move[2] / d:+.4g} rad of rotation per metre, i.e. a velocity ratio "
                   f"omega0/|v0| = {inv.omega0 / speed:+.4g} rad/m, but along {math.degrees(psi):.2f} deg "
                   f"one tap gives only {have} rad/m (friction cone, striker mu = {mu:g})")
        if not nearest:
            return OutsideConeError(f"{what} is outside the reachable cone: {why}", None, inv.omega0 / speed, ratios)
        near = self.nearest_move(move, pose0)
        if near is None:
            return OutsideConeError(f"{what} is outside the reachable cone: {why}; no nearby move could be "
                                    "planned either", None)
        nearest = f"({near[0]:+.6f} m, {near[1]:+.6f} m, {near[2]:+.6f} rad)"
        return OutsideConeError(f"{what} is outside the reachable cone: {why}; nearest reachable move: {nearest}", near)

    def nearest_move(self, move, pose0=(0.0, 0.0, 0.0), directions: int = 49) -> np.ndarray | None:
        """The reachable move nearest to ``move`` = (dx, dy, dtheta) (m, m, rad), in the norm
        ``|dp|^2 + rho^2 dtheta^2`` (rho the gyration radius, as for twists), checked by planning it.

        Every reachable move is ``t (e, s)`` with ``e`` a push direction, ``t >= 0`` and ``s`` a
        slope of the reachable cone along ``e`` (§3.1): for a direction and a slope the best
        ``t`` is a projection, the best slope is an end of the cone or the move's own slope, and
        the best direction is searched over the half circle facing the move (``directions``
        points, then a bounded 1-D minimisation), with the cones of nonaxisymmetric objects
        mapped through the equivalent disk's table. At the direction found the exact cone
        (:func:`~taptraj.inverse.cone.reachable_cone`, two slides) gives the move, moved a
        little inside it (cones of nonaxisymmetric objects are measured along the push, so their
        edges are approximate); it is returned once it plans (two tries), else None. The cost is
        bounded: one exact cone and at most two plans beyond the table lookups.
        """
        move = np.asarray(move, dtype=float)
        pose0 = np.asarray(pose0, dtype=float)
        rho2 = self.slider.rho ** 2
        axi = self.slider.friction.axisymmetric and self.slider.friction.homogeneous
        table = self.solver.table  # the slider's own (axisymmetric) or an equivalent disk's
        cache: dict[tuple[float, bool], tuple | None] = {}

        def slopes(psi: float, exact: bool):
            """The cone's slopes along ``psi``: exact (forward slides), or through the table."""
            key = (psi, exact or axi)
            if key not in cache:
                if exact or axi:
                    w = reachable_cone(self.slider, self.device, psi, pose0, table=table if axi else None,
                                       sides=(1,)).wedge(+1)
                    cache[key] = None if w is None else (w.slope_min, w.slope_max)
                else:
                    rs = velocity_ratios(self.slider.body, pose0, self.device.striker, psi)
                    e = np.array([math.cos(psi), math.sin(psi)])
                    ends = [table.final(e, k, (0.0, 0.0, 0.0))[0] for k in rs.bounds] if not rs.empty else []
                    sl = [f[2] / math.hypot(f[0], f[1]) for f in ends]
                    cache[key] = (min(sl), max(sl)) if sl else None
            return cache[key]

        def along(psi: float, inset: float = 0.0, exact: bool = True):
            """(cost, move) of the best move pushing along ``psi``, slopes ``inset`` inside the cone."""
            sl = slopes(psi, exact)
            if sl is None:
                return math.inf, None
            lo, hi = sl
            pad = inset * (hi - lo)
            lo, hi = lo + pad, hi - pad
            e = np.array([math.cos(psi), math.sin(psi)])
            a, th = float(move[:2] @ e), float(move[2])

            def gain(s):  # the squared distance saved by the best t >= 0 on the ray (e, s)
                return max(a + rho2 * th * s, 0.0) ** 2 / (1 + rho2 * s * s)

            # the gain is unimodal in s on the ray's side: ends, the free optimum s = th / a, clipped
            cands = [lo, hi] + ([min(max(th / a, lo), hi)] if a > 0 else [])
            cand = _project(move, psi, max(cands, key=gain), rho2)
            dv = cand - move
            return float(dv[:2] @ dv[:2] + rho2 * dv[2] ** 2), cand

        # only pushes with a component along the move can beat standing still: a half circle,
        # searched through the table first, then with exact cones around the best direction
        psi0 = math.atan2(move[1], move[0])
        grid = psi0 + math.pi * (np.arange(directions) / (directions - 1) - 0.5)
        costs = [along(float(p), exact=False)[0] for p in grid]
        i = int(np.argmin(costs))
        if not math.isfinite(costs[i]):
            return None
        step = math.pi / (directions - 1)
        from scipy.optimize import minimize_scalar  # imported here: only this fallback uses it

        best = minimize_scalar(lambda p: along(p, exact=False)[0], bounds=(grid[i] - step, grid[i] + step),
                               method="bounded", options={"xatol": 1e-6})
        psi = float(best.x) if math.isfinite(best.fun) else float(grid[i])
        # the exact cone there (two slides), a hair inside; then plans to confirm, each failure
        # scaling the slope by how far the ratio it needed was outside what a tap gives
        _, cand = along(psi, 1e-3)
        for _ in range(3):
            if cand is None or not np.any(cand[:2]):
                return None
            cand = np.round(cand, 6)  # the move as it is printed must itself be reachable
            try:
                self.plan(cand, pose0, nearest=False)
                return cand
            except OutsideConeError as e:
                if e.needed_ratio is None or e.ratios is None or e.ratios.empty:
                    return None
                lo, hi = e.ratios.bounds
                bound = hi if e.needed_ratio > hi else lo
                f = bound / e.needed_ratio if e.needed_ratio else 0.0
                if not 0 < f < 1:
                    return None
                cand = _project(move, psi, cand[2] / math.hypot(cand[0], cand[1]) * f * (1 - 1e-3), rho2)
            except InfeasibleError:
                return None
        return None


def _project(move: np.ndarray, psi: float, slope: float, rho2: float) -> np.ndarray:
    """The point ``t (e, slope)``, t >= 0, of the ray along world angle ``psi`` nearest to ``move``
    in the norm |dp|^2 + rho2 dtheta^2."""
    e = np.array([math.cos(psi), math.sin(psi)])
    t = max(float(move[:2] @ e) + rho2 * float(move[2]) * slope, 0.0) / (1 + rho2 * slope * slope)
    return np.array([t * e[0], t * e[1], t * slope])
