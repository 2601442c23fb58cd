"""The documented gap: end-to-end rest-pose errors in each trial's path frame, relative to its size.

Frames. A trial's errors are given in its **path frame**: along the fitted initial velocity
(``along``), across it (``lateral``, z x along) and the rotation times the gyration radius rho
(``rotation``, m), so that all three are lengths.

The end-to-end error of a trial is the rest pose the model predicts from the tap (tapped
trials; the table's nominal mu, no onset delay) or from the twist measured model-free at the
start of the slide (untapped: :func:`taptraj.diagnosis.measure.measure`), minus the measured
rest pose. The gap scalar is the RMS over trials of that error divided by the trial's
displacement size ``sqrt(d^2 + (rho theta)^2)``; trials that moved less than ``MIN_SIZE``
noise sigmas are left out of it (their relative error is noise over noise; the fit still uses
them). The paper's terms: the mean absolute final translation error in % of the measured
translation, and the rotation error in % of the measured rotation over trials that turned at
least ``MIN_ROTATION``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taptraj.diagnosis.fit import TrialRecord, impact_twists
from taptraj.model.effects import Model
from taptraj.model.shapes import com_twist
from taptraj.model.slide_batch import slide_batch

#: trials whose measured rotation is below this (rad) are left out of the rotation error in %
MIN_ROTATION = math.radians(2.0)
#: trials whose displacement is below this many pose-noise sigmas are left out of the gap scalar
MIN_SIZE = 5.0
CHANNELS = ("translation", "lateral", "rotation")


def path_frame(d: np.ndarray, e: np.ndarray, rho: float) -> np.ndarray:
    """(..., 3) world pose differences -> (along, lateral, rho * dtheta)."""
    d = np.asarray(d, float)
    return np.stack([d[..., 0] * e[0] + d[..., 1] * e[1], -d[..., 0] * e[1] + d[..., 1] * e[0], rho * d[..., 2]],
                    axis=-1)


def directions(recs: list[TrialRecord], phis: list[np.ndarray]) -> np.ndarray:
    """(m, 2) each trial's along-track unit vector: its fitted initial velocity (else its
    measured displacement)."""
    out = []
    for rec, p in zip(recs, phis):
        v = np.asarray(p[:2], float)
        if np.hypot(*v) < 1e-9:
            v = rec.m.displacement[:2]
        out.append(v / max(float(np.hypot(*v)), 1e-300))
    return np.array(out)


def end_to_end(model: Model, recs: list[TrialRecord], e: np.ndarray, rho: float) -> np.ndarray:
    """(m, 3) predicted minus measured rest pose in the path frame (m) (see the module notes)."""
    imp = impact_twists(model, recs, rho)
    com = model.slider.body.com
    tw, p0 = [], []
    for j, rec in enumerate(recs):
        if rec.tapped:
            v = imp[j]
            pose0 = rec.pose0
        else:
            v = rec.guess[:3]
            pose0 = rec.guess[4:7]
        c = com_twist([v[0], v[1], v[2] / rho], pose0[2], com)
        if np.hypot(np.hypot(c[0], c[1]), rho * c[2]) < 1e-9:
            c = np.array([1e-9, 0.0, 0.0])
        tw.append(c)
        p0.append(pose0)
    b = slide_batch(model.slider, np.array(tw), np.array(p0), rtol=1e-6, u_end=10.0, method="RK45")
    d = b.final_pose - np.array([rec.m.final_pose for rec in recs])
    return np.array([path_frame(d[j], e[j], rho) for j in range(len(recs))])


def sizes(recs: list[TrialRecord], e: np.ndarray, rho: float) -> np.ndarray:
    """(m,) measured displacement sizes sqrt(d^2 + (rho theta)^2) (m), the gap's normaliser."""
    return np.array([float(np.linalg.norm(path_frame(rec.m.displacement, e[j], rho))) for j, rec in enumerate(recs)])


def counted(recs: list[TrialRecord], e: np.ndarray, rho: float, sigma: np.ndarray) -> np.ndarray:
    """(m,) bool: the trials the gap scalar counts (moved more than ``MIN_SIZE`` sigmas)."""
    floor = MIN_SIZE * float(np.hypot(sigma[0], rho * sigma[2]))
    return sizes(recs, e, rho) > floor


@dataclass(frozen=True)
class GapMeasure:
    """The gap scalar (relative RMS), its channels (relative RMS each) and the paper's % terms."""

    scalar: float
    channels: dict
    translation_pct: float
    rotation_pct: float | None
    rotation_trials: int

    def paper(self) -> dict:
        return {"translation_pct": self.translation_pct, "rotation_pct": self.rotation_pct,
                "rotation_trials": self.rotation_trials}


def measure_gap(errors: np.ndarray, recs: list[TrialRecord], e: np.ndarray, rho: float,
                use: np.ndarray) -> GapMeasure:
    """The gap measures of end-to-end ``errors`` (m, 3) over the trials ``use`` (bool (m,))."""
    if not np.any(use):
        return GapMeasure(0.0, {c: 0.0 for c in CHANNELS}, 0.0, None, 0)
    D = sizes(recs, e, rho)[use]
    err = errors[use]
    rel = err / D[:, None]
    scalar = float(np.sqrt(np.mean(np.sum(rel**2, axis=1))))
    ch = {c: float(np.sqrt(np.mean(rel[:, k] ** 2))) for k, c in enumerate(CHANNELS)}
    disp = np.array([path_frame(rec.m.displacement, e[j], rho) for j, rec in enumerate(recs)])[use]
    trans = np.abs(err[:, 0]) / np.maximum(np.abs(disp[:, 0]), 1e-9)
    turned = np.abs(disp[:, 2]) >= rho * MIN_ROTATION
    rot = np.abs(err[turned, 2]) / np.abs(disp[turned, 2]) if np.any(turned) else np.zeros(0)
    return GapMeasure(scalar, ch, 100 * float(np.mean(trans)), 100 * float(np.mean(rot)) if len(rot) else None,
                      int(np.sum(turned)))
