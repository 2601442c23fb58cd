"""The planners' nominal model of one tap: the command that makes a move, and where a command
leaves the object. Policies roll out in this model; the verifier (:mod:`taptraj.verify`) then
re-simulates every command in the time domain.

Forward (:meth:`TapModel.predict`): the forward model of the device, first contact and Routh impact
(:func:`~taptraj.model.device.first_contact`, :func:`~taptraj.model.impact.impact_on_body`),
then the slide to rest: the scaling-law table for axisymmetric sliders (exact to about 2e-10,
microseconds), the log-speed slide (:func:`~taptraj.model.sliding.slide`) otherwise.

Inverse (:meth:`TapModel.command`): the inverse sliding problem, by the table for axisymmetric
sliders and by the paper's ignore-normal inverse for the others (§2.1.1: v0 along the move,
match the along-track distance and the rotation), re-aimed once: the sideways drift ``delta``
the first solve leaves is taken out by a second one along the move turned by
``-atan(delta / d)`` (what drift remains, second order in the drift's change with the direction,
is left to the next tap; the second root search starts from the first's answer), then the inverse impact and the device's placement
(:func:`~taptraj.inverse.command.command_for_twist`), with the speed range checked.

Fans (:meth:`TapModel.fan`): the tap directions of a configuration plane
(:class:`~taptraj.planners.cspace.Fan`). For an axisymmetric slider the cone is the same at every
pose and in every direction, so one fan is built per object and striker (and kept on disk,
:mod:`taptraj.cache`): for each ray the table gives the
twist of a 1 m tap and the inverse impact the striker speed ``q`` it needs, which fixes the ray's
length bounds; the rays' approach angles then warm-start every later inverse impact (a bracket
around the guess instead of a grid). For other objects the cone is computed at
the pose (forward slides, :func:`~taptraj.inverse.cone.reachable_cone`) and each wedge's length
bounds come from one strike at its middle ratio (its travel per speed^2 from the equivalent
disk's table): an approximation, since the actual command's speed is checked again.

Rounding (§3.4, :meth:`TapModel.rounded`): the command rounded to the device's grid, as the
paper did; if that command misses the object or starts overlapping it, the grid neighbour whose
predicted rest pose is nearest the intended one.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import fields
from functools import cached_property

import numpy as np

from taptraj.cache import cached, code_digest
from taptraj.errors import InfeasibleError
from taptraj.geometry import wrap_heading
from taptraj.inverse.command import command_for_twist
from taptraj.inverse.cone import ReachableCone, reachable_cone
from taptraj.inverse.impact import InverseImpact, inverse_impact
from taptraj.inverse.polygon_reach import FLUSH_CLEARANCE, polygon_reach
from taptraj.inverse.sliding import inverse_solver
from taptraj.model.contact import ContactKind
from taptraj.model.device import Command, TapOutcome, round_command, simulate_command
from taptraj.model.slider import ValueCache, value_key
from taptraj.model.sliding import Rest, Slide, slide
from taptraj.planners.cspace import Fan
from taptraj.planners.polygon import TwoTapSearch
from taptraj.problem import Problem

#: rtol of the planners' slides of non-axisymmetric objects (the verifier uses 1e-10)
SLIDE_RTOL = 1e-9
#: the tap models built so far, by the value of their models and settings
_MODELS = ValueCache(16)


class TapModel:
    """One problem's tap model (see the module docstring).

    Parameters
    ----------
    problem : Problem
    rays : int
        Rays per wedge of a fan.
    inset : float
        Fraction of each wedge's slope range kept clear at both edges.
    """

    def __init__(self, problem: Problem, rays: int = 41, inset: float = 0.05):
        self.slider, self.device = problem.slider, problem.device
        self.solver = inverse_solver(self.slider)
        self.rays, self.inset = int(rays), float(inset)
        law = self.slider.friction
        self.axisymmetric = bool(law.axisymmetric and law.homogeneous)
        self.size = self.slider.body.footprint.size
        self._fan: Fan | None = None
        self._cone: ReachableCone | None = None
        self._solved: Rest | None = None  # the last polygon inverse's own slide (:meth:`_rest`)

    @classmethod
    def for_problem(cls, problem: Problem, rays: int = 41, inset: float = 0.05) -> "TapModel":
        """The model shared by every planner of a problem with these models and settings (built
        once per value of the slider, the device, ``rays`` and ``inset``)."""
        key = (problem.slider.key, problem.device, int(rays), float(inset))
        return _MODELS.get(key, lambda: cls(problem, rays, inset))

    @cached_property
    def two_taps(self) -> TwoTapSearch:
        """The two-tap search of a polygon (:mod:`taptraj.planners.polygon`), built on first use."""
        return TwoTapSearch(polygon_reach(self.slider, self.device), self.slider.body, self.inset)

    @property
    def table(self):
        """The slide table: the slider's own if axisymmetric, else its equivalent disk's."""
        return self.solver.table

    # ------------------------------------------------------------------ fans and cones
    def cone(self, pose, direction: float) -> ReachableCone:
        """The reachable cone at ``pose`` along world ``direction`` (apex (0, heading))."""
        pose = np.asarray(pose, float)
        if self.axisymmetric:
            if self._cone is None:
                self._cone = reachable_cone(self.slider, self.device, 0.0, np.zeros(3), table=self.table)
            c = self._cone
            return ReachableCone(np.array([0.0, pose[2]]), float(direction), c.wedges, c.method)
        return reachable_cone(self.slider, self.device, float(direction), pose)

    def fan(self, pose, direction: float) -> tuple[Fan, ReachableCone]:
        """The fan of taps at ``pose`` in the plane along world ``direction``, and its cone."""
        cone = self.cone(pose, direction)
        if self.axisymmetric:
            if self._fan is None:
                # one fan per value of the models and settings, kept on disk (taptraj.cache)
                key = (self.slider.key, value_key(self.device), self.rays, self.inset,
                       code_digest("model", "inverse", "roots.py", "planners/tapmodel.py", "planners/cspace.py"))
                names = tuple(f.name for f in fields(Fan))
                arrays = cached("tap-fan", key, names, lambda: vars(self._axisymmetric_fan(cone)))
                self._fan = Fan(**{n: arrays[n] for n in names})
            return self._fan, cone
        return self._fan_at(cone, np.asarray(pose, float), float(direction)), cone

    def _slopes(self, w) -> np.ndarray:
        pad = self.inset * (w.slope_max - w.slope_min) / 2
        return np.linspace(w.slope_min + pad, w.slope_max - pad, self.rays)

    def _axisymmetric_fan(self, cone: ReachableCone) -> Fan:
        """Rays with exact length bounds: q from the inverse impact of each ray's 1 m tap."""
        body, striker = self.slider.body, self.device.striker
        cols = {k: [] for k in ("sign", "slope", "q", "ratio", "incidence")}
        # the physics of a ray depends on its turn (rotation per length) only: solve each turn once
        # the rays of a wedge in order, each root search started where the approach angles of
        # the two rays before it point (a grid search for the first two, or if that misses)
        solved: dict[float, tuple[float, float, float]] = {}
        for w in cone.wedges:
            guess, last = None, []
            for s in self._slopes(w):
                turn = float(w.sign * s)
                key = round(turn, 12)
                if key not in solved:
                    v, om = self.table.inverse(1.0, turn)
                    sol = inverse_impact(body, np.zeros(3), striker, [v, 0.0], om, incidence_guess=guess)
                    solved[key] = (sol.speed, om / v, sol.incidence)  # speed of a 1 m tap = q
                last = [*last[-1:], solved[key][2]]
                guess = 2 * last[1] - last[0] if len(last) == 2 else None
                q, ratio, beta = solved[key]
                for k, val in zip(cols, (w.sign, s, q, ratio, beta)):
                    cols[k].append(val)
        q = np.array(cols["q"])
        return Fan(np.array(cols["sign"], float), np.array(cols["slope"]), (self.device.speed_min / q) ** 2,
                   (self.device.speed_max / q) ** 2, np.array(cols["ratio"]), np.array(cols["incidence"]))

    def _fan_at(self, cone: ReachableCone, pose: np.ndarray, direction: float) -> Fan:
        """Rays at a pose of a non-axisymmetric object; per-wedge length bounds (see module)."""
        sign, slope, lmin, lmax, ratio = [], [], [], [], []
        for w in cone.wedges:
            psi = direction if w.sign > 0 else direction + math.pi
            e = np.array([math.cos(psi), math.sin(psi)])
            mid = (w.ratio_min + w.ratio_max) / 2
            final, _ = self.table.final(e, mid)
            travel = math.hypot(final[0], final[1])  # per (m/s)^2 of |v0|
            try:
                speed = inverse_impact(self.slider.body, pose, self.device.striker, e, mid).speed
            except InfeasibleError:
                continue
            q = speed / math.sqrt(travel)
            slopes = self._slopes(w)
            sign += [w.sign] * len(slopes)
            slope += list(slopes)
            lmin += [(self.device.speed_min / q) ** 2] * len(slopes)
            lmax += [(self.device.speed_max / q) ** 2] * len(slopes)
            ratio += list(np.linspace(w.ratio_min, w.ratio_max, len(slopes)))
        n = len(sign)
        return Fan(np.array(sign, float), np.array(slope), np.array(lmin), np.array(lmax), np.array(ratio),
                   np.full(n, np.nan))

    @property
    def _guesses(self) -> tuple[np.ndarray, np.ndarray]:
        """The axisymmetric fan's strikes as a table: velocity ratio (rad/m, increasing) -> approach angle."""
        fan, _ = self.fan(np.zeros(3), 0.0)
        ratios, first = np.unique(fan.ratio, return_index=True)
        return ratios, fan.incidence[first]

    # ------------------------------------------------------------------ inverse and forward
    def command(self, move, pose, clear_of_flush: bool = False) -> tuple[Command, InverseImpact]:
        """The command that moves the object resting at ``pose`` by ``move`` = (dx, dy, dtheta).

        ``clear_of_flush``: refuse a polygon's tap whose flat face approaches the struck edge within
        :data:`~taptraj.inverse.polygon_reach.FLUSH_CLEARANCE` of its normal (nearly flush: a small
        heading error of the device moves the contact to either end of the face).

        Raises
        ------
        InfeasibleError
            If no tap gives the move (outside the friction cone, a pure rotation), it needs a
            striker speed outside the device's range, or (``clear_of_flush``) it is nearly flush.
        """
        move = np.asarray(move, float)
        pose = np.asarray(pose, float)
        distance = float(math.hypot(move[0], move[1]))
        if distance <= 1e-12 * self.size:
            raise InfeasibleError("one tap cannot rotate the object in place (a pure rotation lies outside "
                                  "every reachable cone)")
        direction = math.atan2(move[1], move[0])
        if self.axisymmetric:
            v, om = self.table.inverse(distance, float(move[2]))
            v0 = v * np.array([math.cos(direction), math.sin(direction)])
            ratios, incidences = self._guesses
            guess = float(np.interp(om / v, ratios, incidences)) if v > 0 else None
            return command_for_twist(self.slider, self.device, v0, om, pose, incidence_guess=guess)
        inv = self.solver.solve(distance, float(move[2]), direction, pose, method="ignore-normal",
                                rtol=SLIDE_RTOL * 10)
        drift = inv.lateral_error  # m, to the left of the move
        if abs(drift) < distance:  # re-aimed once so that the drift carries the object onto the move
            along = math.sqrt(distance**2 - drift**2)
            inv = self.solver.solve(along, float(move[2]), direction - math.atan2(drift, along), pose,
                                    method="ignore-normal", rtol=SLIDE_RTOL * 10,
                                    guess=inv)
        self._solved = Rest(pose.copy(), np.array([*inv.v0, inv.omega0]), inv.verified_pose, inv.stop_time)
        command, sol = command_for_twist(self.slider, self.device, inv.v0, inv.omega0, pose)
        if (clear_of_flush and self.device.striker.flat and sol.kind is ContactKind.EDGE
                and abs(sol.incidence) < FLUSH_CLEARANCE):
            raise InfeasibleError(f"the tap's flat face would meet the edge {math.degrees(abs(sol.incidence)):.2g} deg "
                                  f"from flush (at least {math.degrees(FLUSH_CLEARANCE):.2g} deg: nearer, a heading "
                                  "error of the device moves the contact to either end of the face)")
        return command, sol

    def predict(self, command: Command, pose) -> TapOutcome:
        """Fire ``command`` at the object resting at ``pose`` in the nominal model.

        Raises
        ------
        InfeasibleError
            If the striker misses the object or starts overlapping it.
        """
        return simulate_command(self.slider, self.device, command, np.asarray(pose, float), rest=self._rest)

    def _rest(self, slider, v0, omega0: float, pose0) -> Rest | Slide:
        """The nominal slide to rest: the scaling-law table for axisymmetric sliders, else the
        log-speed slide at :data:`SLIDE_RTOL`, or, for the twist the last inverse just solved for
        (the command's impact reproduces it to 1e-12), that inverse's own slide (at 10
        :data:`SLIDE_RTOL`; one slide fewer per tap)."""
        if self.axisymmetric:
            final, stop = self.table.final(v0, omega0, pose0)
            return Rest(np.asarray(pose0, float), np.array([v0[0], v0[1], omega0]), final, stop)
        twist = np.array([v0[0], v0[1], omega0])
        last = self._solved
        if (last is not None and slider.key == self.slider.key and np.array_equal(last.pose0, pose0)
                and np.max(np.abs(last.twist0 - twist) * [1, 1, slider.rho]) <= 1e-12 * np.hypot(*twist[:2])):
            return Rest(last.pose0, twist, last.final_pose, last.stop_time)  # the inverse slid this twist already
        return slide(slider, v0, omega0, pose0, rtol=SLIDE_RTOL)

    def rounded(self, command: Command, pose, target) -> TapOutcome:
        """The command rounded to the device's pose resolution (§3.4) and what it does.

        The nearest grid pose, as the paper rounded; if that one misses or starts overlapping
        the object, the grid neighbour whose rest pose lands nearest ``target`` (a pose) in
        (x, y, rho theta).
        """
        first = round_command(command, self.device)
        try:
            return self.predict(first, pose)
        except InfeasibleError as e:
            reason = str(e)
        dx, dh = self.device.position_resolution, self.device.heading_resolution
        x, y, h = (float(q) for q in command.pose)
        best, best_d = None, math.inf
        rho = self.slider.rho
        for fx, fy, fh in itertools.product((math.floor, math.ceil), repeat=3):
            hh = fh(h / dh) * dh
            cand = Command(np.array([fx(x / dx) * dx, fy(y / dx) * dx, wrap_heading(hh)]),
                           command.speed)
            try:
                p = self.predict(cand, pose)
            except InfeasibleError:
                continue
            err = p.final_pose - np.asarray(target, float)
            d = math.hypot(err[0], err[1], rho * err[2])
            if d < best_d:
                best, best_d = p, d
        if best is None:
            raise InfeasibleError(f"the command rounded to the device's resolution misses the object ({reason}), "
                                  "and so do its grid neighbours")
        return best
