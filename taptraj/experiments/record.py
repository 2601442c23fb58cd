"""Put an experiment into a Rerun recording (through the logger's methods; rerun is not imported here).

Every trial of every planner variant, on the ``tap`` timeline (tap k = after k taps): its true
rest poses, the camera's observations and each tap as planned (observed pose to predicted rest
pose), on the table and in the configuration plane along the start-goal line, under
``{world,cspace}/experiment/{name}/{plan}/trials/{trial}/``; its true errors after each tap
(``experiment/{name}/{plan}/trials/{trial}/position_error``, ``heading_error``); the goal region
once; each variant's summary numbers and the report text. Entity paths: docs/rerun.md.
"""

from __future__ import annotations

import math

import numpy as np

from taptraj.experiments.closed_loop import Trial

#: summary numbers logged per planner variant
QUANTITIES = ("success_rate", "observed_success_rate", "taps_mean", "taps_std", "taps_max", "plan_time_s_per_tap")


def trial_id(t: Trial) -> str:
    return f"t{t.index:03d}"


def log_trial(rec, experiment: str, t: Trial, tolerance) -> None:
    """Log one trial (see the module docstring); ``tolerance`` measures its errors."""
    executed = np.array([t.start] + [tap.execution.final_pose for tap in t.taps])
    observed = np.array([t.taps[0].observed_pose if t.taps else t.final_observed]
                        + [tap.observed_after for tap in t.taps])
    planned = np.array([[tap.observed_pose, tap.planned.predicted_pose] for tap in t.taps]).reshape(-1, 2, 3)
    errs = [tolerance.error(p, t.goal) for p in executed]
    rec.log_experiment_trial(experiment, t.label, trial_id(t), executed, observed, planned,
                             {"position_error": [e.position for e in errs], "heading_error": [e.heading for e in errs]})


def log_experiment(rec, result, text: str) -> None:
    """Log an :class:`~taptraj.experiments.positioning.ExperimentResult` into ``rec``."""
    p = result.setup.problem
    rec.log_object(p.slider.body)
    start, goal = p.start, p.goal
    direction = math.atan2(goal[1] - start[1], goal[0] - start[0]) if np.hypot(*(goal[:2] - start[:2])) > 0 else 0.0
    rec.set_cspace_axis(direction, start[:2])
    rec.log_experiment_goal(result.name, goal, p.tolerance.position, p.tolerance.heading)
    for trials in result.runs.values():
        for t in trials:
            log_trial(rec, result.name, t, p.tolerance)
    values = {s.label: {q: getattr(s, q) for q in QUANTITIES} for s in result.summaries}
    rec.log_experiment_results(result.name, values, text)
