"""Residuals of a model against measured trials, per stage, whitened by their expected scatter.

Frames. A trial's residuals are given in its **path frame**: along the measured initial
velocity (``along``), across it (``lateral``, z x along) and the rotation times the gyration
radius rho (``rotation``, m), so that all three are lengths (speeds for twists).

* **Impact stage** (tapped trials): the initial twist the model's impact predicts from the tap
  minus the measured one, both as footprint-centre velocities ``(along, lateral, rho omega)``
  (m/s), so that a candidate centre of mass does not change the measurement.
* **Sliding stage**: the model's slide started from the *measured* twist and pose, minus the
  measured poses at ``SAMPLES`` instants of the slide and the rest pose (m). Expected scatter:
  the measurement noise of each pose, plus the twist and start-pose uncertainty and a
  trial-to-trial scatter of mu (``mu_scatter``, relative) carried through the nominal model
  (their directions by finite differences), ``C = D + U S U^T``.
* **End to end**: the rest pose predicted from the tap (tapped) or from the measured twist
  (otherwise) minus the measured rest pose: what the documented gap scalar is made of.

The whitened residual ``L^-1 r`` (``C = L L^T``) has unit covariance if the model is right, so
its squared norm is a chi-square with as many degrees of freedom as entries.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from taptraj.diagnosis.measure import Measurement
from taptraj.model.effects import Model
from taptraj.model.impact import planar_impact
from taptraj.model.shapes import rotation
from taptraj.model.slider import Slider
from taptraj.model.sliding import slide_batch

#: instants of the slide compared (plus the rest pose)
SAMPLES = 12
#: variance inflation of the measured twist: in the impact stage for the polynomial's bias from a
#: changing deceleration; in the sliding stage a weak prior, so that the whole path, not only its
#: first samples, decides the start twist (residuals then measure the path's shape)
TWIST_INFLATION = 2.0
SLIDING_TWIST_INFLATION = 10.0
#: integration tolerance, end of the integrated range and method of fitting slides (final poses to
#: about 1e-5 relative, poses at the sample instants to about 2e-5 m: a tenth of typical noise)
FIT_RTOL = 1e-5
FIT_U_END = 10.0
FIT_METHOD = "RK45"


@dataclass(frozen=True, eq=False)
class TrialData:
    """One trial prepared for residuals (see the module notes)."""

    m: Measurement
    e: np.ndarray  # (2,) along-track unit vector
    v_centre: np.ndarray  # (3,) measured footprint-centre twist
    times: np.ndarray  # (K,) s from the start
    measured: np.ndarray  # (K + 1, 3) measured poses at the times and the rest pose
    sliding_whiten: np.ndarray  # (3K+3, 3K+3) L^-1
    impact_whiten: np.ndarray | None  # (3, 3)
    final_sd: np.ndarray  # (3,) expected scatter of the rest-pose residual (m)
    impact_sd: np.ndarray | None  # (3,) expected scatter of the impact residual (m/s)

    @property
    def tapped(self) -> bool:
        return self.m.trial.tap is not None


def path_frame(d: np.ndarray, e: np.ndarray, rho: float) -> np.ndarray:
    """(..., 3) world pose differences -> (along, lateral, rho * dtheta)."""
    d = np.asarray(d, float)
    return np.stack([d[..., 0] * e[0] + d[..., 1] * e[1], -d[..., 0] * e[1] + d[..., 1] * e[0], rho * d[..., 2]],
                    axis=-1)


def centre_to_com(twist: np.ndarray, theta: float, com) -> np.ndarray:
    rc = rotation(theta) @ np.asarray(com, float)
    return np.array([twist[0] - twist[2] * rc[1], twist[1] + twist[2] * rc[0], twist[2]])


def com_to_centre(twist: np.ndarray, theta: float, com) -> np.ndarray:
    rc = rotation(theta) @ np.asarray(com, float)
    return np.array([twist[0] + twist[2] * rc[1], twist[1] - twist[2] * rc[0], twist[2]])


def prepare(measurements: list[Measurement], nominal: Model, mu_scatter: float = 0.03) -> list[TrialData]:
    """Sample instants, measured values and whitening matrices of every trial (nominal model)."""
    sl = nominal.slider
    rho, com = sl.rho, sl.body.com
    out = []
    base = []
    for me in measurements:
        tr = me.trial
        mask = (tr.t > me.start) & (tr.t < me.stop_time)
        idx = np.nonzero(mask)[0]
        pick = idx[np.unique(np.linspace(0, len(idx) - 1, min(SAMPLES, len(idx))).round().astype(int))]
        times = tr.t[pick] - me.start
        measured = np.vstack([tr.pose[pick], me.final_pose])
        base.append((me, times, measured))
    # the nuisance directions by finite differences of the nominal slides (one batch)
    tw0 = np.array([me.twist0 for me, _, _ in base])
    s0 = np.hypot(np.hypot(tw0[:, 0], tw0[:, 1]), rho * tw0[:, 2])
    steps = np.column_stack([1e-3 * s0, 1e-3 * s0, 1e-3 * s0 / rho])
    cols, p0s, times = [], [], []
    for j, (me, tm, _) in enumerate(base):
        for k in range(4):
            tw = me.twist0.copy()
            if k < 3:
                tw[k] += steps[j, k]
            cols.append(tw)
            p0s.append(me.pose0)
            times.append(tm)
    batch = slide_batch(sl, cols, p0s, times, rtol=1e-9)
    mu_sl = Slider(sl.body, sl.mu * 1.01, sl.torque_scale, sl.g, sl.friction)
    mu_batch = slide_batch(mu_sl, tw0, [me.pose0 for me, _, _ in base], [tm for _, tm, _ in base], rtol=1e-9)
    for j, (me, tm, measured) in enumerate(base):
        e = me.direction
        K = len(tm)

        def vec(b, c):
            return path_frame(np.vstack([b.poses[c], b.final_pose[c]]), e, rho).ravel()

        p_base = vec(batch, 4 * j + 3)  # the unperturbed column
        U = [(vec(batch, 4 * j + k) - p_base) / steps[j, k] for k in range(3)]
        U.append((vec(mu_batch, j) - p_base) / np.log(1.01))
        # start-pose shifts move the whole predicted path
        for k in range(3):
            dp = np.zeros(3)
            dp[k] = 1.0
            U.append(np.tile(path_frame(dp, e, rho), K + 1))
        U = np.column_stack(U)
        S = np.zeros((7, 7))
        # twist covariance in (vx, vy, omega), inflated for the estimator's bias
        S[:3, :3] = SLIDING_TWIST_INFLATION * me.twist_cov
        S[3, 3] = mu_scatter**2
        S[4:, 4:] = me.pose0_cov
        noise = np.tile([me.sigma[0] ** 2, me.sigma[1] ** 2, (rho * me.sigma[2]) ** 2], K)
        fin = me.final_sigma
        D = np.concatenate([noise, [fin[0] ** 2, fin[1] ** 2, (rho * fin[2]) ** 2]])
        C = np.diag(D) + U @ S @ U.T
        Winv = np.linalg.inv(np.linalg.cholesky(C))
        v_centre = com_to_centre(me.twist0, me.pose0[2], com)
        iw = isd = None
        if me.trial.tap is not None:
            E = np.array([[e[0], e[1], 0.0], [-e[1], e[0], 0.0], [0.0, 0.0, rho]])
            Ci = E @ (TWIST_INFLATION * me.twist_cov) @ E.T + np.diag([1e-12, 1e-12, 1e-12])
            iw = np.linalg.inv(np.linalg.cholesky(Ci))
            isd = np.sqrt(np.diag(Ci))
        out.append(TrialData(me, e, v_centre, tm, measured, Winv, iw, np.sqrt(np.diag(C))[-3:], isd))
    return out


def start_twists(model: Model, data: list[TrialData]) -> np.ndarray:
    """The measured start twists as the model's centre-of-mass twists (m, 3)."""
    com = model.slider.body.com
    return np.array([centre_to_com(d.v_centre, d.m.pose0[2], com) for d in data])


def impact_twists(model: Model, data: list[TrialData]) -> np.ndarray:
    """The model's initial COM twists from the taps (m, 3) (tapped trials only)."""
    b = model.slider.body
    out = []
    for d in data:
        tap, rest = d.m.trial.tap, d.m.trial.rest_pose
        R = rotation(rest[2])
        imp = planar_impact(b.mass, b.inertia, R @ (tap.point - b.com), R @ tap.normal, tap.striker_velocity,
                            model.striker)
        out.append([*imp.object_velocity, imp.object_omega])
    return np.array(out)


def impact_residuals(model: Model, data: list[TrialData]) -> list[np.ndarray]:
    """Per tapped trial: (along, lateral, rho omega) predicted minus measured centre twist (m/s)."""
    rho, com = model.slider.rho, model.slider.body.com
    tw = impact_twists(model, data)
    out = []
    for d, t in zip(data, tw):
        pred = com_to_centre(t, d.m.trial.rest_pose[2], com)
        out.append(path_frame(pred - d.v_centre, d.e, rho))
    return out


def sliding_residuals(model: Model, data: list[TrialData], rtol: float = FIT_RTOL) -> list[np.ndarray]:
    """Per trial: (K + 1, 3) predicted minus measured poses in the path frame (m)."""
    rho = model.slider.rho
    b = slide_batch(model.slider, start_twists(model, data), [d.m.pose0 for d in data], [d.times for d in data],
                    rtol=rtol, u_end=FIT_U_END, method=FIT_METHOD)
    out = []
    for j, d in enumerate(data):
        pred = np.vstack([b.poses[j], b.final_pose[j]])
        out.append(path_frame(pred - d.measured, d.e, rho))
    return out


def end_to_end(model: Model, data: list[TrialData], rtol: float = FIT_RTOL) -> np.ndarray:
    """(m, 3) predicted minus measured rest pose in the path frame (m): from the tap when known."""
    rho = model.slider.rho
    start = start_twists(model, data)
    tapped = [j for j, d in enumerate(data) if d.tapped]
    if tapped:
        start[tapped] = impact_twists(model, [data[j] for j in tapped])
    p0 = [d.m.trial.rest_pose if d.tapped else d.m.pose0 for d in data]
    b = slide_batch(model.slider, start, p0, rtol=rtol, u_end=FIT_U_END, method=FIT_METHOD)
    return np.array([path_frame(b.final_pose[j] - d.m.final_pose, d.e, rho) for j, d in enumerate(data)])


def sizes(model: Model, data: list[TrialData]) -> np.ndarray:
    """(m,) measured displacement sizes sqrt(d^2 + (rho theta)^2) (m), the gap's normaliser."""
    rho = model.slider.rho
    return np.array([float(np.linalg.norm(path_frame(d.m.displacement, d.e, rho))) for d in data])
