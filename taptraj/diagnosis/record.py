"""Put a diagnosis into a Rerun recording (through the logger's methods; rerun is not imported here).

Per trial, on ``tap`` = the trial's index: the measured path and the paths the nominal model and
the model with the diagnosed effect predict from the tap (or the measured start)
(``world/diagnosis/{run}/trials/{trial}/...``), the measured and predicted velocity profiles on
the ``time`` timeline (s from the trial's start) and the rest-pose residuals; then the fitted
parameters and the report text. Entity paths: docs/rerun.md.
"""

from __future__ import annotations

import numpy as np

from taptraj.diagnosis.result import Diagnosis
from taptraj.diagnosis.gap import CHANNELS, sizes
from taptraj.diagnosis.report import predicted_profiles, summary_lines

RUN = "run"


def log_diagnosis(rec, d: Diagnosis, run: str = RUN) -> None:
    """Log ``d`` into ``rec`` (a :class:`taptraj.viz.Logger`)."""
    rec.log_object(d.nominal.slider.body)
    recs, rho = d.records, d.setup.rho
    dense = [np.linspace(0.0, max(r.m.stop_time - r.m.start, 1e-3), 60) for r in recs]
    prof_t = [r.m.profile_t - r.m.start for r in recs]
    times = [np.concatenate([a, b]) for a, b in zip(dense, prof_t)]
    nom = predicted_profiles(d.nominal, recs, rho, times)
    fitted = predicted_profiles(d.chosen_model, recs, rho, times) if d.chosen is not None else None
    e = d.per_trial["directions"]
    D = np.maximum(sizes(recs, e, rho), 1e-12)
    e0 = d.per_trial["nominal_e2e"] / D[:, None]
    e1 = d.per_trial["chosen_e2e"] / D[:, None] if "chosen_e2e" in d.per_trial else None
    for k, r in enumerate(recs):
        tr = r.trial
        n = len(dense[k])
        tp = prof_t[k]
        paths = {"measured": tr.pose[tr.slide_mask, :2], "nominal": nom[k][0][:n, :2]}
        profiles = {"measured_speed": (tp, r.m.profile_speed), "measured_omega": (tp, r.m.profile_omega),
                    "nominal_speed": (tp, nom[k][1][n:]), "nominal_omega": (tp, nom[k][2][n:])}
        residuals = {f"nominal_{c}": e0[k, i] for i, c in enumerate(CHANNELS)}
        if fitted is not None:
            paths["fitted"] = fitted[k][0][:n, :2]
            profiles.update(fitted_speed=(tp, fitted[k][1][n:]), fitted_omega=(tp, fitted[k][2][n:]))
            residuals.update({f"fitted_{c}": e1[k, i] for i, c in enumerate(CHANNELS)})
        rec.log_diagnosis_trial(run, k, tr.id, paths, profiles, residuals)
    estimates = {}
    shown = d.chosen if d.chosen is not None else (d.ranking[0] if d.ranking else None)
    if shown is not None:
        for key, v in shown.params.items():
            estimates[key] = v
            estimates[f"{key}_sigma"] = shown.sigma.get(key, float("nan"))
    rec.log_diagnosis_summary(run, estimates, "\n\n".join(summary_lines(d)))
