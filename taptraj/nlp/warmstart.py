"""Initial guesses for the tap-sequence NLP.

Three sources, each a :class:`~taptraj.nlp.transcription.WarmStart`:

* :func:`from_guesses` — per tap an initial twist (and optionally the pose before it and the
  contact point): the form the geometric planners' plans take. Each tap's slide is integrated
  with the forward model's rates (:func:`~taptraj.model.slide_rates.rate_in_u`, scipy, rtol
  :data:`GUESS_RTOL`: a guess) at the mesh's nodes and closed by the frozen-direction tail, as
  the NLP collocates it, so the collocation starts on a true trajectory. The integration is
  bounded (:data:`GUESS_EVALUATIONS` rate evaluations, and the command's clock): past that the
  tap's guess is its twist's direction held frozen for the whole slide; the contact is where the impulse's line of
  action enters the footprint (:func:`~taptraj.model.contact.line_entry`), which also fixes a
  polygon's struck edge.
* :func:`split_guess` — our own: the move is split into N sub-moves in the paper's
  configuration plane (distance along the start-goal line, heading). If one tap's cone (half-width
  S, rad/m) holds the move's slope, N equal sub-moves; otherwise a zig-zag of taps alternately
  forward and back along the line, each at 0.8 S, whose lengths add up to the move (the basic
  two-tap plan of §3.1 for N = 2). Each sub-move's twist comes from the inverse sliding table.
* :func:`shifted` — closed loop: a previous solution with its first ``k`` taps dropped (after
  they were executed), primal values only, for any transcription;
  :meth:`~taptraj.nlp.transcription.TapSequenceNLP.shifted` also moves the multipliers onto the
  shorter transcription (what :meth:`~taptraj.nlp.planner.NlpPlanner.replan` uses).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from taptraj.model.contact import line_entry
from taptraj.model.shapes import com_world, footprint_pose
from taptraj.inverse.sliding import InverseSolver, inverse_solver
from taptraj.geometry import perp, to_body
from taptraj.model.shapes import Disk
from taptraj.model.slider import Slider
from taptraj.model.slide_rates import add_tail, rate_in_u
from taptraj.model.sliding import Budgeted, OutOfBudget
from taptraj.nlp.mesh import LogSpeedMesh
from taptraj.nlp.problem import TapSequenceProblem, move_of, numeric_models
from taptraj.nlp.result import NlpSolution
from taptraj.nlp.transcription import EDGE_INSET, WarmStart
from taptraj.inverse.cone import reachable_cone

#: relative tolerance of a guess's slide (an initial point for IPOPT, not a prediction)
GUESS_RTOL = 1e-6
#: rate evaluations one guessed slide may take before it falls back to a frozen direction
GUESS_EVALUATIONS = 20_000


def tap_guess(slider: Slider, mesh: LogSpeedMesh, pose0, twist, contact=None) -> tuple[dict, int | None]:
    """Raw NLP values for one tap from its twist (world, at the centre of mass) at ``pose0``."""
    body = slider.body
    pose0 = np.asarray(pose0, float)
    vx, vy, w = (float(q) for q in twist)
    speed = math.hypot(vx, vy)
    if speed == 0:
        raise ValueError("a tap guess needs a twist that translates the object (|v0| > 0)")
    e = np.array([vx, vy]) / speed
    com = com_world(body, pose0)
    size = body.footprint.size
    if contact is None:
        d = body.inertia * w / (body.mass * speed)  # the line of action's offset from the COM
        d = max(-0.9 * size, min(0.9 * size, d))
        hit = line_entry(body.footprint, pose0, com - d * perp(e), e)
        if hit is None:
            hit = line_entry(body.footprint, pose0, com, e)
        point, edge = hit.point, hit.edge
    else:
        point, edge = np.asarray(contact, float), None
    if isinstance(body.footprint, Disk):
        q = point - pose0[:2]
        c, edge = math.atan2(q[1], q[0]), None
    else:
        verts = np.asarray(body.footprint.vertices, float)
        qb = to_body(pose0, point)
        if edge is None:
            edge = _nearest_edge(verts, qb)
        a, b = verts[edge], verts[(edge + 1) % len(verts)]
        c = float(np.clip((qb - a) @ (b - a) / ((b - a) @ (b - a)), EDGE_INSET, 1 - EDGE_INSET))
    P = body.mass * np.array([vx, vy])
    rho = slider.rho
    s0 = math.sqrt(speed**2 + (rho * w) ** 2)
    y0 = np.array([com[0], com[1], pose0[2], vx / s0, vy / s0, rho * w / s0, 0.0])
    u = mesh.nodes[1:]
    rate = Budgeted(lambda x, y: rate_in_u(x, y, slider, s0), GUESS_EVALUATIONS, "the NLP's warm start")
    try:
        sol = solve_ivp(rate, (0.0, float(u[-1])), y0, method="DOP853", rtol=GUESS_RTOL, atol=1e-12, t_eval=u)
        Y = np.array(sol.y) if sol.success and sol.y.shape[1] == len(u) else None
    except OutOfBudget:
        Y = None
    if Y is None:  # (out of budget or failed: the twist's direction frozen for the whole slide)
        Y, s_end = np.tile(y0[:, None], (1, len(u))), s0
    else:
        s_end = s0 * math.exp(-float(u[-1]))
    com, _ = add_tail(slider, Y[:, -1], s_end)
    rest = footprint_pose(body, com[None, :])[0]
    Z = Y[:6].copy()
    Z[:3] = (Z[:3] - y0[:3, None]) / s0**2
    return {"c": c, "P": P, "s0": s0, "Z": Z, "q_next": rest}, edge


def from_guesses(slider: Slider, mesh: LogSpeedMesh, start, twists, poses=None, contacts=None) -> WarmStart:
    """A warm start from per-tap twists (N, 3): (vx, vy, omega), world frame, m/s and rad/s.

    ``poses`` (N, 3) the pose before each tap (default: chained, each tap from the previous
    guess's rest pose); ``contacts`` (N, 2) world contact points (default: from the line of action).
    """
    taps, edges = [], []
    pose = np.asarray(start, float)
    for k, tw in enumerate(np.asarray(twists, float)):
        if poses is not None:
            pose = np.asarray(poses[k], float)
        raw, edge = tap_guess(slider, mesh, pose, tw, None if contacts is None else contacts[k])
        taps.append(raw)
        edges.append(edge)
        pose = raw["q_next"]
    return WarmStart(taps, None if edges[0] is None else tuple(edges))


def sub_moves(problem: TapSequenceProblem, n: int, solver: InverseSolver | None = None) -> list[np.ndarray]:
    """The N sub-moves (dx, dy, dtheta) of :func:`split_guess` (world frame, m and rad)."""
    dist, direction, rot = move_of(problem.start, problem.goal)
    e = np.array([math.cos(direction), math.sin(direction)])
    slope = 0.8 * reachable_cone(*numeric_models(problem.slider, problem.device, problem.values()),
                                 direction, problem.start, table=_table(problem, solver)).half_width
    if n == 1 or not slope > 0 or abs(rot) <= slope * dist:  # (a cone of no width: no zig-zag turns)
        return [np.array([*(dist / n * e), rot / n])] * n
    # zig-zag: forward taps (odd) and back taps (even) at the slope, adding up to the move
    total = abs(rot) / slope
    fwd, back = (total + dist) / 2, (total - dist) / 2
    nf, nb = (n + 1) // 2, n // 2
    out = []
    for k in range(n):
        length = fwd / nf if k % 2 == 0 else -back / nb
        out.append(np.array([*(length * e), math.copysign(slope * abs(length), rot)]))
    return out


def split_guess(problem: TapSequenceProblem, n: int, mesh: LogSpeedMesh | None = None,
                solver: InverseSolver | None = None) -> WarmStart:
    """Our own initialiser: single-tap inverses of :func:`sub_moves` (see the module docstring)."""
    mesh = mesh or LogSpeedMesh()
    slider, _ = numeric_models(problem.slider, problem.device, problem.values())
    table = _table(problem, solver)
    twists, poses = [], []
    pose = np.asarray(problem.start, float)
    for mv in sub_moves(problem, n, solver):
        d = math.hypot(mv[0], mv[1])
        v, w = table.inverse(max(d, 1e-6), float(mv[2]))
        # a sub-move without translation (the position already at the goal's, a turn left: e.g. a
        # camera's pixel grid puts it there exactly) gets a 1e-6 m tap along the body's x axis
        u = np.asarray(mv[:2]) / d if d > 1e-12 else np.array([math.cos(pose[2]), math.sin(pose[2])])
        twists.append([v * u[0], v * u[1], w])
        poses.append(pose.copy())
        pose = pose + mv
    return from_guesses(slider, mesh, problem.start, twists, poses)


def shifted(solution: NlpSolution, k: int = 1) -> WarmStart:
    """The solution's taps after the first ``k`` (primal values; the pose chain is re-made by IPOPT)."""
    w = solution.warm
    if w is None or k >= len(w.taps):
        raise ValueError(f"cannot shift a {len(solution.taps)}-tap solution by {k}")
    return WarmStart([dict(t) for t in w.taps[k:]], None if w.edges is None else tuple(w.edges[k:]))


def _table(problem: TapSequenceProblem, solver: InverseSolver | None):
    """The inverse-sliding table of the problem's slider (built once per slider value, 0.7 s)."""
    if solver is not None:
        return solver.table
    slider, _ = numeric_models(problem.slider, problem.device, problem.values())
    return inverse_solver(slider).table


def _nearest_edge(verts: np.ndarray, qb: np.ndarray) -> int:
    best, edge = math.inf, 0
    for j in range(len(verts)):
        a, b = verts[j], verts[(j + 1) % len(verts)]
        t = np.clip((qb - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
        dist = float(np.hypot(*(a + t * (b - a) - qb)))
        if dist < best:
            best, edge = dist, j
    return edge
