"""An NLP solution into an optional logger (a :class:`taptraj.viz.Logger`, or anything with its
methods): IPOPT's progress, the collocated taps with their margins and error ellipses, and the
shot taps next to them. This module never imports rerun; the logger does.
"""

from __future__ import annotations

import math

import numpy as np

from taptraj.nlp.result import NlpSolution
from taptraj.nlp.shooting import ShotPlan


def ellipse_ring(tap, errors, origin, direction: float, n: int = 32) -> np.ndarray:
    """Tap's error ellipse (``errors`` at their confidence) about its collocated rest pose, as a
    ring (n, 2) of configurations (x along the world line ``origin`` + direction, theta)."""
    D = tap.rest_pose - tap.pose0
    d = float(np.hypot(D[0], D[1]))
    e = D[:2] / d if d > 0 else np.array([1.0, 0.0])
    axis = np.array([math.cos(direction), math.sin(direction)])
    c = errors.confidence
    a = np.linspace(0, 2 * math.pi, n, endpoint=False)
    # ellipse points in the world: along e, across e, and in heading
    along = c * errors.translation * d * np.cos(a)
    turn = c * errors.rotation * abs(D[2]) * np.sin(a)
    across = c * errors.lateral * d * np.cos(a)
    pts = tap.rest_pose[:2] + np.outer(along, e) + np.outer(across, [-e[1], e[0]])
    x = (pts - np.asarray(origin, float)) @ axis
    return np.column_stack([x, tap.rest_pose[2] + turn])


def log_solution(logger, solution: NlpSolution, shot: ShotPlan | None = None, name: str = "nlp",
                 device=None) -> None:
    """Log a solved NLP: IPOPT's progress, the collocated taps (paths, rest poses, margins, error
    ellipses in the start-goal configuration plane), the goal, and, with ``shot``, each shot tap
    (device, contact, impulse, slide) on the same ``tap`` stamps. ``device`` (a TappingDevice)
    adds the striker friction cones."""
    if logger is None:
        return
    logger.log_ipopt(name, solution.progress)
    if not solution.solved:
        return
    v = solution.values
    start, goal = np.asarray(v.start, float), np.asarray(v.goal, float)
    direction = math.atan2(goal[1] - start[1], goal[0] - start[0]) if np.any(goal[:2] != start[:2]) else 0.0
    logger.set_cspace_axis(direction, start[:2])
    if shot is not None:
        logger.log_object(shot.taps[0].outcome.slide.slider.body)
    logger.log_plan(name, [t.path for t in solution.taps], margins=[t.margin.clearance for t in solution.taps],
                    ellipses=[ellipse_ring(t, v.errors, start[:2], direction) for t in solution.taps])
    if shot is not None:
        logger.log_goal(goal, tap=0)
        mu = None if device is None else float(v.striker_mu)
        for k, st in enumerate(shot.taps):
            out = st.outcome
            logger.log_tap(k, out.command.pose, out.contact_point, out.impulse, out.command.speed, slide=out.slide,
                           normal=out.contact.normal, mu_contact=mu)
