"""What the poses say, without the model: noise, the initial twist, the rest pose, velocity profiles.

Per trial (all world frame; twists are centre-of-mass velocities under the nominal centre of
mass, as everywhere in taptraj):

* **Noise.** The pose noise (m for x and y, rad for theta) from second differences of the
  samples in the slide, ``var(d2 q) = 6 sigma^2`` for white noise (the motion's own second
  difference, ``a dt^2``, is far smaller at the rates used), as a robust (median-based) scale.
* **Rest.** The rest pose is the median of the samples after the object stopped: those within
  ``4 sigma`` of the last sample in the speed-norm metric, counted back from the end. The stop
  time is where the speed norm of the last 40% of the visible motion, extrapolated linearly
  (the deceleration is nearly constant), reaches zero.
* **Initial twist.** The deceleration is nearly constant early in a slide, so the poses of the
  first ``WINDOW`` of it (at least ``MIN_WINDOW`` samples) are fitted by a polynomial in
  ``tau = t - start``: for a tapped trial ``q - q_rest = v tau + a tau^2 / 2 + j tau^3 / 6``
  (the pose at the impact is the rest pose before it, known precisely), else a quadratic with
  a free constant. ``twist_cov`` is the least-squares covariance from the estimated noise.
* **Profiles.** Speed ``|v|(t)`` and ``omega(t)`` from local quadratic fits over sliding windows
  of ``PROFILE_SAMPLES`` samples (Savitzky-Golay): the measured velocity profiles of Figure 3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from taptraj.diagnosis.experiment import Trial
from taptraj.model.shapes import com_twist

#: fraction of the measured slide duration used to fit the initial twist, and the fewest samples
WINDOW = 0.3
MIN_WINDOW = 6
PROFILE_SAMPLES = 9


@dataclass(frozen=True, eq=False)
class Measurement:
    """A trial as measured. ``start`` s; ``pose0`` (3,) pose at the start; ``twist0`` (3,)
    initial COM twist (m/s, m/s, rad/s) and ``twist_cov`` (3, 3) its covariance; ``pose0_cov``
    (3, 3); ``final_pose`` (3,) rest pose and ``final_sigma`` (3,) its standard errors;
    ``stop_time`` s (absolute, on the trial's clock); ``sigma`` (3,) pose noise (m, m, rad);
    ``profile_t``, ``profile_speed`` (m/s), ``profile_omega`` (rad/s): velocity profiles;
    ``moved`` False when the poses stay within noise of the rest pose (the tap barely moved it),
    ``at_rest`` False when the object is still moving at the last sample."""

    trial: Trial
    start: float
    pose0: np.ndarray
    pose0_cov: np.ndarray
    twist0: np.ndarray
    twist_cov: np.ndarray
    final_pose: np.ndarray
    final_sigma: np.ndarray
    stop_time: float
    sigma: np.ndarray
    profile_t: np.ndarray
    profile_speed: np.ndarray
    profile_omega: np.ndarray
    moved: bool = True
    at_rest: bool = True

    @property
    def displacement(self) -> np.ndarray:
        return self.final_pose - self.pose0

    @property
    def direction(self) -> np.ndarray:
        """Unit direction of the initial velocity (the path frame's along-track axis)."""
        v = self.twist0[:2]
        n = float(np.hypot(*v))
        if n > 0:
            return v / n
        d = self.displacement[:2]
        return d / max(float(np.hypot(*d)), 1e-300)


def noise_scale(q: np.ndarray) -> float:
    """Robust white-noise sigma from second differences (median absolute deviation)."""
    if len(q) < 4:
        return 0.0
    d2 = q[2:] - 2 * q[1:-1] + q[:-2]
    return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / np.sqrt(6.0))


#: the smallest pose noise assumed (m, m, rad): exactly noiseless data would otherwise have
#: infinite weight
NOISE_FLOOR = (2e-6, 2e-6, 2e-5)


def pose_noise(trials: list[Trial], rho: float, floor=NOISE_FLOOR) -> np.ndarray:
    """(3,) the camera's pose noise (m, m, rad), pooled over the trials: the robust scale of the
    second differences of the samples at rest (before the tap, and from the last sample farther
    than 5 first-guess sigmas from the final pose on), where the motion adds nothing; all
    samples when fewer than 12 such differences exist (the motion's ``a dt^2`` then inflates it a
    little, which errs on the side of no gap)."""
    rest, every = [], []
    for tr in trials:
        p = tr.pose
        every.append(p)
        guess = np.maximum([noise_scale(p[:, k]) for k in range(3)], floor)
        last = np.median(p[-3:], axis=0)
        d = np.max(np.abs(p - last) / guess, axis=1)
        far = np.nonzero(d > 5.0)[0]
        tail = p[int(far[-1]) + 1:] if len(far) else p
        segs = [tail] + ([p[tr.t < tr.start]] if tr.tap is not None else [])
        rest.extend(s for s in segs if len(s) >= 3)

    def pooled(segs):
        d2 = [s[2:] - 2 * s[1:-1] + s[:-2] for s in segs]
        return np.concatenate(d2) if d2 else np.zeros((0, 3))

    d2 = pooled(rest)
    if len(d2) < 12:
        d2 = pooled(every)
    sd = [1.4826 * np.median(np.abs(d2[:, k] - np.median(d2[:, k]))) / np.sqrt(6.0) for k in range(3)]
    out = np.maximum(sd, floor)
    out[:2] = max(out[0], out[1])  # one camera: x and y alike
    return out


def measure(trial: Trial, rho: float, com=(0.0, 0.0), floor=NOISE_FLOOR, sigma=None) -> Measurement:
    """Estimate the initial twist, rest pose, noise and profiles of ``trial`` from its poses.

    ``rho`` is the gyration radius (m) used by the speed-norm metric; ``com`` (2,) the nominal
    centre of mass in the body frame (m); ``floor`` the smallest noise assumed (m, m, rad);
    ``sigma`` (3,) the pose noise when known (e.g. :func:`pose_noise`), else estimated from this
    trial. Never refuses a trial: one that barely moved or is still moving is flagged
    (``moved``, ``at_rest``).
    """
    m = trial.slide_mask
    t, p = trial.t[m], trial.pose[m]
    if sigma is None:
        sigma = np.maximum([noise_scale(p[:, k]) for k in range(3)], floor)
    sigma = np.asarray(sigma, float)
    # rest: counted back from the end while within 4 sigma of the last sample
    last = np.median(p[-3:], axis=0)
    d = np.hypot(np.hypot(p[:, 0] - last[0], p[:, 1] - last[1]), rho * (p[:, 2] - last[2]))
    tol = 4 * np.hypot(np.hypot(sigma[0], sigma[1]), rho * sigma[2])
    moving = np.nonzero(d > tol)[0]
    moved = len(moving) >= 3
    i_stop = min(int(moving[-1]) + 1 if len(moving) else 1, len(t) - 1)
    at_rest = not (len(moving) and int(moving[-1]) + 1 >= len(t))
    rest = p[i_stop:]
    final = np.median(rest, axis=0)
    final_sigma = sigma * np.sqrt(np.pi / 2 / len(rest))  # standard error of a median
    stop = float(t[i_stop])
    start = trial.start
    duration = max(stop - start, 1e-9)
    tau = t - start
    n_win = max(MIN_WINDOW, int(np.sum(tau <= WINDOW * duration)))
    n_win = min(n_win, max(i_stop, MIN_WINDOW), len(t))
    tw, q = tau[:n_win], p[:n_win]
    if trial.tap is not None:
        A = np.column_stack([tw, tw**2 / 2, tw**3 / 6])
        base = trial.rest_pose
        coef = np.linalg.lstsq(A, q - base, rcond=None)[0]
        v = coef[0]
        pose0 = base.copy()
        n_before = int(np.sum(trial.t < start))
        pose0_cov = np.diag((sigma / np.sqrt(max(n_before, 1))) ** 2)
        var = np.linalg.pinv(A.T @ A)[0, 0]
    else:
        A = np.column_stack([np.ones_like(tw), tw, tw**2 / 2])
        coef = np.linalg.lstsq(A, q, rcond=None)[0]
        pose0, v = coef[0], coef[1]
        cinv = np.linalg.pinv(A.T @ A)
        var = cinv[1, 1]
        pose0_cov = np.diag(sigma**2 * cinv[0, 0])
    twist0 = com_twist(v, pose0[2], com)  # the centre of mass's
    twist_cov = np.diag(sigma**2 * var)
    pt, ps, po = velocity_profiles(t[: i_stop + 1], p[: i_stop + 1])
    # the last few samples of motion hide under the noise: extrapolate the (nearly linear) speed
    # norm of the last 40% of the visible motion to zero
    late = pt > start + 0.6 * (stop - start)
    if np.sum(late) >= 3:
        sn = np.hypot(ps[late], rho * po[late])
        slope, icpt = np.polyfit(pt[late], sn, 1)
        if slope < 0:
            stop = float(min(max(stop, -icpt / slope), t[-1]))
    return Measurement(trial, start, pose0, pose0_cov, twist0, twist_cov, final, final_sigma, stop, sigma,
                       pt, ps, po, moved, at_rest)


def velocity_profiles(t: np.ndarray, p: np.ndarray, n: int = PROFILE_SAMPLES):
    """Times (k,), speeds |v| (k,) m/s and omega (k,) rad/s from local quadratic fits of ``n``
    samples (the centre sample's time)."""
    if len(t) < n:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    h = n // 2
    out_t, out_v, out_w = [], [], []
    for c in range(h, len(t) - h):
        tt = t[c - h: c + h + 1] - t[c]
        A = np.column_stack([np.ones_like(tt), tt, tt**2])
        coef = np.linalg.lstsq(A, p[c - h: c + h + 1], rcond=None)[0]
        out_t.append(t[c])
        out_v.append(float(np.hypot(coef[1, 0], coef[1, 1])))
        out_w.append(float(coef[1, 2]))
    return np.array(out_t), np.array(out_v), np.array(out_w)
