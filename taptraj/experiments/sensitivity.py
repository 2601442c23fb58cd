"""Sensitivity (paper §3.4.1): how device errors map to object errors, over the space of taps.

For a tap planned in the nominal model (:class:`~taptraj.planners.tapmodel.TapModel`: inverse
sliding, inverse impact, device placement; a tap along world +x from rest at the origin, which
loses no generality for a disk), the Jacobian of the final pose with respect to the device pose
is :func:`taptraj.model.tap_sensitivity.tap_jacobian` (analytic impact, numerical slide), checked
against central differences of the full forward model. Its gain is the spectral norm in the
paper's units (mm and degrees, :meth:`~taptraj.model.tap_sensitivity.TapJacobian.norm`): below
one, every small device error maps to a smaller object error.

* :func:`example` — the paper's case: a 10 mm, 3 degree tap and the largest rounding error of
  §3.4, ``[7.5 mm, 7.5 mm, 5 deg]``, which the paper maps to ``[1.1 mm, 0.9 mm, 0.2 deg]``. Given
  three ways: ``J e`` (first order, signed), ``|J| |e|`` (first order, the worst signs) and the
  worst corner of the error box through the full forward model (not linearised). The same for
  the tap at the edge of the reachable cone (a sliding contact), for comparison.
* :func:`heat_map` — the norm over a grid of displacements ``(x_f, theta_f)`` inside the
  reachable cone (Fig. 11), and the region where it is below one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from taptraj.errors import TaptrajError
from taptraj.inverse.sliding import inverse_solver
from taptraj.model.device import Command, simulate_command
from taptraj.model.tap_sensitivity import disk_point_twist_jacobian, forward_jacobian, tap_jacobian
from taptraj.planners.tapmodel import TapModel
from taptraj.problem import Problem

#: the paper's example (§3.4.1): a 10 mm, 3 degree tap; device error and the paper's object error
PAPER_TAP = (0.010, math.radians(3.0))
PAPER_DEVICE_ERROR = (0.0075, 0.0075, math.radians(5.0))
PAPER_OBJECT_ERROR = (0.0011, 0.0009, math.radians(0.2))
#: (mm, mm, deg) per (m, m, rad)
PAPER_UNITS = np.array([1e3, 1e3, 180 / math.pi])


@dataclass(frozen=True)
class Case:
    """One tap's sensitivity: the displacement ``move`` (x m, theta rad), the ``command``, the
    Jacobian (3, 3, SI), its norm (mm/deg), the check against finite differences (largest
    relative difference), whether the contact stuck, and the device error mapped three ways
    (SI, (3,) each)."""

    name: str
    move: tuple[float, float]
    command: Command
    jacobian: np.ndarray
    norm: float
    check: float
    sticking: bool
    linear: np.ndarray
    worst_linear: np.ndarray
    worst_forward: np.ndarray
    final_pose: np.ndarray

    def to_dict(self) -> dict:
        return {"name": self.name, "move": list(self.move), "command": self.command.to_dict(),
                "jacobian": self.jacobian.tolist(), "norm_mm_deg": self.norm, "finite_difference_check": self.check,
                "sticking": self.sticking, "final_pose": self.final_pose.tolist(),
                "object_error": {"linear": self.linear.tolist(), "worst_linear": self.worst_linear.tolist(),
                                 "worst_forward": self.worst_forward.tolist()}}


def _case(problem: Problem, name: str, command: Command, move, error: np.ndarray) -> Case:
    s, d = problem.slider, problem.device
    pose0 = np.zeros(3)
    tj = tap_jacobian(s, d, command, pose0)
    fd = forward_jacobian(s, d, command, pose0)
    check = float(np.abs(tj.jacobian - fd).max() / np.abs(fd).max())
    base = simulate_command(s, d, command, pose0).final_pose
    worst = np.zeros(3)
    for signs in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3):
        try:
            f = simulate_command(s, d, Command(command.pose + signs * error, command.speed), pose0, 1e-9).final_pose
        except TaptrajError:  # that corner's striker misses the object
            continue
        worst = np.maximum(worst, np.abs(f - base))
    return Case(name, (float(move[0]), float(move[1])), command, tj.jacobian, tj.norm(), check, tj.twist.sticking,
                tj.jacobian @ error, np.abs(tj.jacobian) @ np.abs(error), worst, tj.final_pose)


def _edge_command(problem: Problem, distance: float) -> tuple[Command, tuple[float, float]]:
    """A tap along +x whose contact slides throughout (the reachable cone's edge), ``distance`` long:
    the line offset 10% beyond where the contact stops sticking, the speed scaled by the scaling law."""
    s, d = problem.slider, problem.device
    R = s.body.footprint.radius

    def at(offset: float, speed: float) -> Command:
        return Command(np.array([-(R + d.standoff), -offset * R, 0.0]), speed)

    grid = np.linspace(0.02, 0.9, 89)
    slipping = [o for o in grid if not disk_point_twist_jacobian(s, d, at(o, 1.0), np.zeros(3)).sticking]
    if not slipping:
        raise TaptrajError("no strike of this device slides throughout on this disk")
    offset = min(1.1 * slipping[0], 0.95)
    final = simulate_command(s, d, at(offset, 1.0), np.zeros(3)).final_pose
    speed = math.sqrt(distance / math.hypot(final[0], final[1]))  # displacement ~ speed^2
    final = simulate_command(s, d, at(offset, speed), np.zeros(3)).final_pose
    return at(offset, speed), (math.hypot(final[0], final[1]), float(final[2]))


@dataclass(frozen=True)
class Example:
    """The paper's example (``cases[0]``, the 10 mm, 3 degree tap) and the cone-edge tap for comparison."""

    device_error: np.ndarray
    paper_object_error: np.ndarray
    cases: tuple[Case, ...]

    def to_dict(self) -> dict:
        main = self.cases[0]
        return {"device_error": self.device_error.tolist(), "object_error": main.linear.tolist(),
                "paper_object_error": self.paper_object_error.tolist(), "cases": [c.to_dict() for c in self.cases]}


def example(problem: Problem, tap=PAPER_TAP, device_error=PAPER_DEVICE_ERROR) -> Example:
    """The paper's example on ``problem``'s disk and device (see the module docstring)."""
    model = TapModel.for_problem(problem)
    err = np.asarray(device_error, float)
    move = np.array([tap[0], 0.0, tap[1]])
    command, _ = model.command(move, np.zeros(3))
    cases = [_case(problem, "paper", command, (tap[0], tap[1]), err)]
    edge, edge_move = _edge_command(problem, tap[0])
    cases.append(_case(problem, "cone_edge", edge, edge_move, err))
    return Example(err, np.array(PAPER_OBJECT_ERROR), tuple(cases))


@dataclass(frozen=True)
class HeatMap:
    """The Jacobian's norm (mm/deg) over displacements: ``distance`` (n,) m, ``rotation`` (m,)
    rad, ``norm`` (m, n) with NaN outside the reachable cone (or beyond the device's speed)."""

    distance: np.ndarray
    rotation: np.ndarray
    norm: np.ndarray
    half_width: float
    extra: dict = field(default_factory=dict)

    @property
    def below_one(self) -> float:
        """Fraction of the reachable grid cells whose norm is below one."""
        ok = np.isfinite(self.norm)
        return float(np.mean(self.norm[ok] < 1.0)) if ok.any() else math.nan

    @property
    def longest_below_one(self) -> float:
        """The longest tap (m) of the grid all of whose reachable rotations have a norm below one."""
        best = 0.0
        for j, d in enumerate(self.distance):
            col = self.norm[:, j]
            col = col[np.isfinite(col)]
            if len(col) and np.all(col < 1.0):
                best = float(d)
            elif len(col):
                break
        return best

    def to_dict(self) -> dict:
        ok = np.isfinite(self.norm)
        return {"distance": self.distance.tolist(), "rotation": self.rotation.tolist(),
                "norm": [[None if not math.isfinite(x) else float(x) for x in row] for row in self.norm],
                "half_width": float(self.half_width), "below_one": self.below_one,
                "longest_below_one": self.longest_below_one,
                "norm_min": float(np.nanmin(self.norm)) if ok.any() else None,
                "norm_max": float(np.nanmax(self.norm)) if ok.any() else None}


def heat_map(problem: Problem, distances=None, rotations: int = 41, progress=None) -> HeatMap:
    """The norm over ``distances`` (m; default 1 to 60 mm) and ``rotations`` rotations per
    distance across the cone (slopes kept 2% inside its edges). Slides by the scaling-law table."""
    model = TapModel.for_problem(problem)
    k = model.cone(np.zeros(3), 0.0).half_width
    distances = np.linspace(0.001, 0.060, 60) if distances is None else np.asarray(distances, float)
    top = float(distances.max()) * k
    rot = np.linspace(-top, top, rotations)
    norm = np.full((len(rot), len(distances)), np.nan)
    table = inverse_solver(problem.slider).table
    for j, d in enumerate(distances):
        for i, a in enumerate(rot):
            if abs(a) > 0.98 * k * d:
                continue
            try:
                command, _ = model.command(np.array([d, 0.0, a]), np.zeros(3))
                norm[i, j] = tap_jacobian(problem.slider, problem.device, command, np.zeros(3), table).norm()
            except TaptrajError:  # beyond the device's speed range
                continue
        if progress is not None:
            progress(j + 1, len(distances))
    return HeatMap(distances, rot, norm, k)


@dataclass(frozen=True, eq=False)
class SensitivityResult:
    """The sensitivity experiment: the paper's example and the heat map, for ``source``'s disk."""

    source: str
    example: Example
    heat_map: HeatMap

    def to_dict(self) -> dict:
        main = self.example.cases[0]
        return {"experiment": "sensitivity", "problem": self.source, "jacobian": main.jacobian.tolist(),
                "jacobian_units": "rows x, y (m), theta (rad); columns device x, y (m), heading (rad); world frame",
                "norm_mm_deg": main.norm, "finite_difference_check": main.check,
                "example": self.example.to_dict(), "heat_map": self.heat_map.to_dict()}


def run_sensitivity(problem: Problem, source: str = "", progress=None) -> SensitivityResult:
    """The paper's example and the heat map on ``problem``'s disk and device."""
    return SensitivityResult(source or problem.source, example(problem), heat_map(problem, progress=progress))
