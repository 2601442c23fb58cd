"""The inverse sliding problem: which initial twist slides the object a wanted displacement.

For an axisymmetric object the slide is a straight line along v0, so the problem is
(d, alpha) -> (|v0|, omega0) (paper §2.1), solved by the scaling-law table
(:class:`~taptraj.inverse.slide_table.SlideTable`) or the paper's subdivision
(:func:`~taptraj.inverse.subdivision.inverse_subdivision`). For nonaxisymmetric objects (§2.1.1)
:class:`InverseSolver` offers the paper's approach (ignore the motion normal to v0: match the
along-track distance and the rotation, Newton with Broyden updates) and a full root find on all
three displacement components; the result reports the former's lateral miss. Every answer is
checked by a forward slide.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from taptraj.errors import InfeasibleError, SolveError
from taptraj.inverse.method import Method  # noqa: F401 (the solver's methods, re-exported)
from taptraj.inverse.slide_table import SlideTable
from taptraj.inverse.subdivision import inverse_subdivision
from taptraj.model.friction import DiskFriction, TorqueScaled
from taptraj.model.slider import Slider, ValueCache
from taptraj.model.sliding import MAX_EVALUATIONS, Slide, slide


#: a verified slide may miss the goal by this much, relative to the move (else SolveError)
RESIDUAL_TOL = 1e-6
#: the nonaxisymmetric root finds try at most this many slides each, and all the slides of one
#: solve evaluate their rates at most MAX_INVERSE_EVALUATIONS times: the bound on an inverse's time
MAX_ROOT_SLIDES = 100
MAX_INVERSE_EVALUATIONS = 300_000


@dataclass(frozen=True)
class InverseSlide:
    """An initial twist for a wanted displacement, checked by a forward slide.

    ``v0`` (2,) m/s world-frame COM velocity, ``omega0`` rad/s; ``goal_pose`` and
    ``verified_pose`` (3,) footprint-centre poses; ``lateral_error`` (m) is the verified
    pose's miss normal to the goal direction; ``method`` names the solver.
    """

    v0: np.ndarray
    omega0: float
    method: Method
    goal_pose: np.ndarray
    verified_pose: np.ndarray
    stop_time: float
    lateral_error: float
    ignore_normal_lateral_error: float | None = None
    evaluations: int = 0
    #: d(along-track distance m, rotation rad) / d(speed m/s, omega0 rad/s) at the answer, the
    #: ignore-normal root search's (Broyden) estimate; None for the other methods
    jacobian: np.ndarray | None = None

    @property
    def residual(self) -> np.ndarray:
        """verified - goal pose (m, m, rad)."""
        return self.verified_pose - self.goal_pose

    def to_dict(self) -> dict:
        """Plain numbers for JSON (SI units; poses are footprint-centre poses, world frame)."""
        out = {
            "v0": self.v0.tolist(),
            "omega0": float(self.omega0),
            "method": Method(self.method).value,
            "goal_pose": self.goal_pose.tolist(),
            "verified_final_pose": self.verified_pose.tolist(),
            "verified_stop_time": float(self.stop_time),
            "residual": self.residual.tolist(),
            "lateral_error": float(self.lateral_error),
        }
        if self.ignore_normal_lateral_error is not None:
            out["ignore_normal_lateral_error"] = float(self.ignore_normal_lateral_error)
        return out


@dataclass(eq=False)
class InverseSolver:
    """Inverse sliding for one slider, caching its fast table (axisymmetric) or initial guess."""

    slider: Slider

    @cached_property
    def table(self) -> SlideTable:
        """The fast table: the slider's own law if axisymmetric, else an equivalent disk's."""
        s = self.slider
        if s.friction.axisymmetric and s.friction.homogeneous:
            return SlideTable(s)
        return SlideTable(s.with_law(equivalent_disk_law(s)), samples=0)

    def solve(self, distance: float, rotation: float, direction: float = 0.0, pose0=(0.0, 0.0, 0.0),
              method: Method | str = Method.AUTO, rtol: float = 1e-10, guess=None) -> InverseSlide:
        """Twist sliding from ``pose0`` by ``distance`` (m) along world angle ``direction`` (rad)
        while turning ``rotation`` (rad).

        ``method``: ``table`` or ``subdivision`` (axisymmetric), ``ignore-normal`` or ``full``
        (any object); ``auto`` picks ``table`` for axisymmetric sliders, else ``full``.
        ``guess``: the ignore-normal :class:`InverseSlide` of a nearby move: the root search starts
        from its speed and spin with its Jacobian; by default from the equivalent disk's table.

        Raises
        ------
        InfeasibleError
            For a negative distance or a method the object does not allow.
        SolveError
            If a root find fails, or the verifying slide misses the goal by more than
            :data:`RESIDUAL_TOL` of the move (along-track and rotation only for ignore-normal,
            whose sideways drift is reported, not corrected).
        """
        try:
            method = Method(method)
        except ValueError:
            raise ValueError(f"unknown method {method!r}") from None
        if not (math.isfinite(distance) and math.isfinite(rotation) and math.isfinite(direction)):
            raise InfeasibleError("distance, rotation and direction must be finite numbers")
        if distance < 0:
            raise InfeasibleError(f"distance must be >= 0 (got {distance}); reverse the direction instead")
        pose0 = np.asarray(pose0, dtype=float)
        e = np.array([math.cos(direction), math.sin(direction)])
        goal = pose0 + np.array([distance * e[0], distance * e[1], rotation])
        axi = self.slider.friction.axisymmetric and self.slider.friction.homogeneous
        if method is Method.AUTO:
            method = Method.TABLE if axi else Method.FULL
        if method in (Method.TABLE, Method.SUBDIVISION) and not axi:
            raise InfeasibleError(f"method {method.value!r} needs an axisymmetric object; use 'ignore-normal' "
                                  "or 'full'")
        evals = 0
        jac = None
        ign_err = None
        check = None  # the slide of the answer, if the root search already ran it
        if method is Method.TABLE:
            v, w = self.table.inverse(distance, rotation)
            v0 = v * e
        elif method is Method.SUBDIVISION:
            r = inverse_subdivision(self.slider, distance, rotation)
            v0, w, evals = r.speed * e, r.omega0, r.evaluations
        else:
            v0, w, evals, check, jac = self._ignore_normal(distance, rotation, e, pose0, rtol, guess)
            if method is Method.FULL:
                ign = (check or slide(self.slider, v0, w, pose0, rtol)).final_pose
                ign_err = _lateral(ign - goal, e)
                v0, w, n = self._full(goal, v0, w, pose0, rtol)
                evals += n + 1
                check = None
        if check is None:
            check = slide(self.slider, v0, w, pose0, rtol)
        lat = _lateral(check.final_pose - goal, e)
        if method is Method.IGNORE_NORMAL:
            ign_err = lat
        out = InverseSlide(np.asarray(v0, float), float(w), method, goal, check.final_pose,
                           check.stop_time, lat, ign_err, evals, jac)
        self._check_residual(out, distance, rotation, e)
        return out

    def _check_residual(self, sol: InverseSlide, distance: float, rotation: float, e: np.ndarray) -> None:
        """SolveError if the verifying slide missed the goal by more than RESIDUAL_TOL of the move."""
        rho = self.slider.rho
        r = sol.residual
        miss = float(r[:2] @ e) if sol.method is Method.IGNORE_NORMAL else float(np.hypot(r[0], r[1]))
        tol_x = RESIDUAL_TOL * max(distance, rho * abs(rotation)) + 1e-12
        tol_th = RESIDUAL_TOL * max(abs(rotation), distance / rho) + 1e-12
        if not (abs(miss) <= tol_x and abs(r[2]) <= tol_th):
            raise SolveError(f"the {sol.method.value} inverse did not verify: its twist slides to within "
                             f"{abs(miss):.3g} m and {abs(r[2]):.3g} rad of the goal (tolerance {tol_x:.2g} m, "
                             f"{tol_th:.2g} rad)")

    def _ignore_normal(self, distance, rotation, e, pose0, rtol, guess=None):
        """Paper §2.1.1: v0 along the goal direction; match along-track distance and rotation,
        starting from ``guess`` (an :class:`InverseSlide`) or the equivalent disk's table.
        Returns v0, omega0, the trial slides run, the answer's own slide (None if not run) and
        the Jacobian d(distance, rotation) / d(speed, omega0) at it (None if not estimated)."""
        if guess is None:
            v_guess, w_guess = self.table.inverse(distance, rotation)
        else:
            v_guess, w_guess = float(np.hypot(*guess.v0)), float(guess.omega0)
        if self.slider.friction.axisymmetric:
            return v_guess * e, w_guess, 0, None, None
        scale = np.array([max(v_guess, 1e-3), max(abs(w_guess), 1e-3 / self.slider.rho)])
        count = [0]
        run = self._budgeted_slide(pose0, rtol, "ignore-normal")
        last = [None]  # the latest trial slide

        # residuals in units of the move, as _check_residual measures them (a short tap's
        # residual in units of the object's size converged short of what the check asks)
        rho, floor = self.slider.rho, 1e-9 * self.slider.body.footprint.size
        den = np.array([max(distance, rho * abs(rotation), floor), max(abs(rotation), distance / rho, floor / rho)])

        def resid(z):
            count[0] += 1
            v, w = z * scale
            last[0] = run(v * e, w)
            p = last[0].final_pose - pose0
            return [(p[:2] @ e - distance) / den[0], (p[2] - rotation) / den[1]]

        z = np.array([v_guess / scale[0], w_guess / scale[1]])
        # Newton with Broyden updates, started from the equivalent disk's Jacobian (the table, in
        # microseconds): one slide per step
        known = guess.jacobian if guess is not None and guess.jacobian is not None else self._table_jacobian(z * scale)
        J = known * scale[None, :] / den[:, None]
        r = np.asarray(resid(z))
        for _ in range(20):
            if np.max(np.abs(r)) <= max(10 * rtol, 1e-12):
                v, w = z * scale
                # r is the residual of that slide
                return v * e, float(w), count[0], last[0], J * den[:, None] / scale[None, :]
            dz = -np.linalg.solve(J, r)
            r_new = np.asarray(resid(z + dz))
            J = J + np.outer(r_new - r - J @ dz, dz) / (dz @ dz)
            z, r = z + dz, r_new
        from scipy.optimize import root  # imported here: only non-axisymmetric inverses use it
        sol = root(resid, z, method="hybr", options={"xtol": 1e-12, "maxfev": MAX_ROOT_SLIDES})  # the fallback: from where Newton got
        if not sol.success and np.max(np.abs(sol.fun)) > 1e-8:
            raise SolveError(f"ignore-normal inverse did not converge: {' '.join(sol.message.split())}")
        v, w = sol.x * scale
        return v * e, float(w), count[0], None, None

    def _table_jacobian(self, vw) -> np.ndarray:
        """d(distance, rotation) / d(|v0|, omega0) of the equivalent disk's table, central differences."""
        def final(v, w):
            f, _ = self.table.final((v, 0.0), w)
            return np.array([f[0], f[2]])

        hv, hw = 1e-6 * max(vw[0], 1e-3), 1e-6 * max(abs(vw[1]), 1e-3 / self.slider.rho)
        return np.column_stack([(final(vw[0] + hv, vw[1]) - final(vw[0] - hv, vw[1])) / (2 * hv),
                                (final(vw[0], vw[1] + hw) - final(vw[0], vw[1] - hw)) / (2 * hw)])

    def _budgeted_slide(self, pose0, rtol, what: str):
        """``slide`` from ``pose0`` drawing on one budget of :data:`MAX_INVERSE_EVALUATIONS` per solve."""
        left = [MAX_INVERSE_EVALUATIONS]

        def run(v0, omega0) -> Slide:
            if left[0] <= 0:
                raise SolveError(f"the {what} inverse did not converge within {MAX_INVERSE_EVALUATIONS} "
                                 "evaluations of its trial slides")
            sl = slide(self.slider, v0, omega0, pose0, rtol, max_evaluations=min(MAX_EVALUATIONS, left[0]))
            left[0] -= max(sl.evaluations, 1)
            return sl

        return run

    def _full(self, goal, v0, w0, pose0, rtol):
        """Full root find on (dx, dy, dtheta) from the ignore-normal solution."""
        size = self.slider.body.footprint.size
        sv = max(float(np.hypot(*v0)), 1e-3)
        sw = max(abs(w0), 1e-3 / self.slider.rho)
        count = [0]
        d_scale = max(float(np.hypot(*(goal[:2] - pose0[:2]))), size)
        run = self._budgeted_slide(pose0, rtol, "full")

        def resid(z):
            count[0] += 1
            p = run(z[:2] * sv, z[2] * sw).final_pose - goal
            return [p[0] / d_scale, p[1] / d_scale, p[2] / max(abs(goal[2] - pose0[2]), 1e-2)]

        from scipy.optimize import root  # imported here: only non-axisymmetric inverses use it
        sol = root(resid, [v0[0] / sv, v0[1] / sv, w0 / sw], method="hybr",
                   options={"xtol": 1e-12, "maxfev": MAX_ROOT_SLIDES})
        if not sol.success and np.max(np.abs(sol.fun)) > 1e-8:
            raise SolveError(f"full inverse did not converge: {' '.join(sol.message.split())} "
                             f"(residual {np.max(np.abs(sol.fun)):.2e})")
        return sol.x[:2] * sv, float(sol.x[2] * sw), count[0]


_SOLVERS = ValueCache(16)


def inverse_solver(slider: Slider) -> InverseSolver:
    """The :class:`InverseSolver` of ``slider``, shared by every slider of the same value (its table
    is built once: about half a second)."""
    return _SOLVERS.get(slider.key, lambda: InverseSolver(slider))


def equivalent_disk_law(slider: Slider):
    """An axisymmetric stand-in: the uniform disk with the same support moment sum w |r|^2."""
    sup = slider.body.support
    r2 = float(sup.weights @ np.sum((sup.points - slider.body.com) ** 2, axis=1))
    law = DiskFriction(math.sqrt(2 * r2))
    return law if slider.torque_scale == 1.0 else TorqueScaled(law, slider.torque_scale)


def _lateral(miss: np.ndarray, e: np.ndarray) -> float:
    return float(-miss[0] * e[1] + miss[1] * e[0])
