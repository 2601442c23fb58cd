"""Put a diagnosis into a Rerun recording (through the logger's methods; rerun is not imported here).

Per trial, on ``tap`` = the trial's index: the measured path and the paths the nominal model and
the model with the diagnosed effect predict from the measured initial twist
(``world/diagnosis/{run}/trials/{trial}/...``), the measured and predicted velocity profiles on
the ``time`` timeline (s from the trial's start) and the rest-pose residuals; then the fitted
parameters and the report text. Entity paths: docs/rerun.md.
"""

from __future__ import annotations

import numpy as np

from taptraj.diagnosis.diagnose import Diagnosis
from taptraj.diagnosis.report import summary_lines
from taptraj.diagnosis.residuals import sizes, start_twists
from taptraj.model.sliding import slide_batch

RUN = "run"


def _predicted(model, data, dense):
    dt = 1e-4
    times = [np.concatenate([g, np.maximum(x.m.profile_t - x.m.start - dt, 0.0), x.m.profile_t - x.m.start + dt])
             for g, x in zip(dense, data)]
    b = slide_batch(model.slider, start_twists(model, data), [x.m.pose0 for x in data], times, rtol=1e-8)
    out = []
    for j, x in enumerate(data):
        n, k = len(dense[j]), len(x.m.profile_t)
        p = b.poses[j]
        tt = x.m.profile_t - x.m.start
        h = (tt + dt - np.maximum(tt - dt, 0.0))[:, None]
        v = (p[n + k:] - p[n:n + k]) / h
        out.append((p[:n, :2], np.hypot(v[:, 0], v[:, 1]), v[:, 2]))
    return out


def log_diagnosis(rec, d: Diagnosis, run: str = RUN) -> None:
    """Log ``d`` into ``rec`` (a :class:`taptraj.viz.Logger`)."""
    rec.log_object(d.nominal.slider.body)
    data = d.data
    dense = [np.linspace(0.0, max(x.m.stop_time - x.m.start, 1e-3), 60) for x in data]
    nom = _predicted(d.nominal, data, dense)
    fitted = _predicted(d.chosen_model, data, dense) if d.chosen_model is not d.nominal else None
    D = sizes(d.nominal, data)
    e0 = d.per_trial["nominal_e2e"] / D[:, None]
    e1 = d.per_trial.get("chosen_e2e", d.per_trial["nominal_e2e"]) / D[:, None]
    for k, x in enumerate(data):
        tr = x.m.trial
        m = tr.slide_mask
        paths = {"measured": tr.pose[m, :2], "nominal": nom[k][0]}
        tp = x.m.profile_t - x.m.start
        profiles = {"measured_speed": (tp, x.m.profile_speed), "measured_omega": (tp, x.m.profile_omega),
                    "nominal_speed": (tp, nom[k][1]), "nominal_omega": (tp, nom[k][2])}
        residuals = {f"nominal_{c}": e0[k, i] for i, c in enumerate(("translation", "lateral", "rotation"))}
        if fitted is not None:
            paths["fitted"] = fitted[k][0]
            profiles.update(fitted_speed=(tp, fitted[k][1]), fitted_omega=(tp, fitted[k][2]))
            residuals.update({f"fitted_{c}": e1[k, i] for i, c in enumerate(("translation", "lateral", "rotation"))})
        rec.log_diagnosis_trial(run, k, tr.id, paths, profiles, residuals)
    estimates = {}
    if d.ranking:
        best = d.ranking[0]
        for key, v in best.params.items():
            estimates[key] = v
            estimates[f"{key}_sigma"] = best.sigma.get(key, float("nan"))
    rec.log_diagnosis_summary(run, estimates, "\n\n".join(summary_lines(d)))
