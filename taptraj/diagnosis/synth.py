"""Synthetic experiments: a "truth" world with hidden effects, written in the experiment format.

The truth is the nominal model with effects applied (:func:`taptraj.model.effects.apply_all`),
per-trial scatter of the table's mu (log-normal, ``mu_scatter`` relative), and measurement noise
on the poses (``noise_position`` m and ``noise_theta`` rad, Gaussian, independent per sample) at
``rate_hz``. Tapped trials: the object rests at a random pose, a striker hits a random boundary
point at a random incidence within ``max_incidence`` of the normal, the impact and the slide to
rest are simulated with the truth, and the poses are sampled from before the impact until
``tail`` s after rest. Trials without a tap start sliding at t = 0 from a random twist.

Besides the catalogue (and :data:`taptraj.model.effects.OUTSIDE`), synth writes truths that are
no change of the model at all (:data:`OUT_OF_CATALOGUE`), for checking that a diagnosis does not
explain them away:

* ``friction_patch``: the table's mu is ``mu_ratio`` times the nominal where the centre of mass
  is at world ``x > edge_x`` (m); a slide that crosses the edge goes on from its twist there.
* ``striker_mass``: the striker's true mass is ``ratio`` times the file's (impact stage).
* ``camera_latency``: every pose is stamped ``latency`` s late (the CSV's clock is the tap's).
* ``camera_scale``: the camera reads world positions ``1 + scale`` times their size (about the
  world origin; headings are unchanged).

The folder gets ``experiment.yaml`` (the *nominal* blocks only: the diagnosis never sees the
label), one CSV per trial, and ``truth.json`` (effects, parameters, stages, settings, seed) for
benchmarks; the diagnosis never reads it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import yaml

from taptraj.errors import TaptrajError
from taptraj.geometry import rotation
from taptraj.model.effects import CATALOGUE, Model, apply_all, effect
from taptraj.model.impact import planar_impact
from taptraj.model.shapes import Disk, com_pose, com_world
from taptraj.model.slider import Slider
from taptraj.model.sliding import slide

#: truth magnitudes a benchmark case uses when none are given (units as each parameter's)
DEFAULT_TRUTH: dict[str, dict[str, float]] = {
    "support_friction": {"mu_ratio": 1.3},
    "torque_scale": {"scale": 3.0},
    "pressure_distribution": {"rim": 1.0},
    "load_transfer": {"com_height": 0.04},
    "velocity_friction": {"beta": 1.5},
    "anisotropic_friction": {"eps_c": 0.3, "eps_s": 0.1},
    "com_offset": {"dx": 0.01, "dy": 0.0},
    "impact_friction": {"mu": 0.1},
    "impact_restitution": {"restitution": 0.8},
    "table_tilt": {"slope_x": 0.03, "slope_y": 0.0},
}


@dataclass(frozen=True)
class OutsideTruth:
    """A truth synth writes that is no catalogue effect: ``stage`` where it acts (``sliding``,
    ``impact`` or ``camera``: a measurement error, nothing physical), its parameters'
    ``defaults`` and ``bounds`` (units in the module docstring), one-line ``doc``."""

    name: str
    stage: str
    defaults: dict
    bounds: dict
    doc: str

    def values(self, values: dict | None) -> dict[str, float]:
        """``values`` over the defaults, checked against the bounds (ValueError naming the key)."""
        unknown = set(values or {}) - set(self.defaults)
        if unknown:
            raise ValueError(f"{self.name}: unknown parameter(s) {sorted(unknown)}; it has {sorted(self.defaults)}")
        out = {k: float((values or {}).get(k, v)) for k, v in self.defaults.items()}
        for k, v in out.items():
            lo, hi = self.bounds[k]
            if not (math.isfinite(v) and lo <= v <= hi):
                raise ValueError(f"{self.name}.{k}: {v:g} outside [{lo:g}, {hi:g}]")
        return out


OUT_OF_CATALOGUE: dict[str, OutsideTruth] = {t.name: t for t in (
    OutsideTruth("friction_patch", "sliding", {"mu_ratio": 1.5, "edge_x": 0.0},
                 {"mu_ratio": (0.2, 5.0), "edge_x": (-1.0, 1.0)},
                 "the table's mu is mu_ratio times the nominal where the centre of mass is at x > edge_x (m)"),
    OutsideTruth("striker_mass", "impact", {"ratio": 2.0}, {"ratio": (0.1, 10.0)},
                 "the striker's true mass is ratio times the file's"),
    OutsideTruth("camera_latency", "camera", {"latency": 0.0075}, {"latency": (0.0, 0.05)},
                 "every pose is stamped latency (s) late"),
    OutsideTruth("camera_scale", "camera", {"scale": 0.03}, {"scale": (-0.1, 0.1)},
                 "the camera reads positions 1 + scale times their size (about the world origin)"),
)}


@dataclass(frozen=True)
class SynthSettings:
    """How a synthetic experiment is recorded.

    ``trials`` number of trials; ``rate_hz`` sampling rate (Hz); ``noise_position`` (m) and
    ``noise_theta`` (rad) Gaussian pose noise; ``mu_scatter`` relative trial-to-trial scatter of
    the table's mu; ``taps`` tapped trials (else slides from random twists); ``speed`` range of
    initial COM speeds (m/s) the taps aim for under the nominal impact (a pure translation
    at speed v slides v^2 / (2 mu g): 0.11-0.54 m/s are 2-50 mm taps for mu 0.3);
    ``max_incidence`` (rad) of the striker from the normal; ``before`` (s) of rest recorded
    before the impact; ``tail`` (s) after rest.
    """

    trials: int = 30
    rate_hz: float = 500.0
    noise_position: float = 1e-4
    noise_theta: float = math.radians(0.1)
    mu_scatter: float = 0.03
    taps: bool = True
    speed: tuple[float, float] = (0.2, 0.45)
    max_incidence: float = math.radians(60.0)
    before: float = 0.02
    tail: float = 0.05

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


@dataclass
class SynthCase:
    """What was written: the folder, the truth effects and the settings."""

    folder: Path
    effects: list = field(default_factory=list)
    settings: SynthSettings = field(default_factory=SynthSettings)
    seed: int = 0


@dataclass(frozen=True)
class Camera:
    """How the truth's poses become measured ones: Gaussian noise (m, rad), stamps ``latency``
    s late, positions read ``1 + scale`` times their size."""

    noise_position: float
    noise_theta: float
    latency: float = 0.0
    scale: float = 0.0

    def true_times(self, t: np.ndarray) -> np.ndarray:
        """The truth's times (s) whose poses carry the stamps ``t``."""
        return t - self.latency

    def measure(self, pose: np.ndarray, rng) -> np.ndarray:
        """Measured poses (n, 3) of the true ones (n, 3)."""
        out = np.array(pose, float)
        out[:, :2] *= 1.0 + self.scale
        return out + rng.standard_normal(out.shape) * [self.noise_position, self.noise_position, self.noise_theta]


def truth_values(name: str, model: Model, values: dict | None = None) -> dict[str, float]:
    """The truth parameters of ``name`` (a model effect or an :data:`OUT_OF_CATALOGUE` truth):
    ``values`` over :data:`DEFAULT_TRUTH` (checked)."""
    if name in OUT_OF_CATALOGUE:
        return OUT_OF_CATALOGUE[name].values(values)
    e = effect(name)
    base = dict(DEFAULT_TRUTH.get(name, {}))
    base.update(values or {})
    return e.values(model, base)


def truth_stage(name: str) -> str:
    """Where the truth ``name`` acts: ``impact``, ``sliding``, ``body`` or ``camera``."""
    return OUT_OF_CATALOGUE[name].stage if name in OUT_OF_CATALOGUE else effect(name).stage.value


def synthesize(folder: Path, blocks: dict, effects: list[tuple[str, dict]], settings: SynthSettings,
               seed: int = 0, progress=None, where: str = "<blocks>") -> SynthCase:
    """Write a synthetic experiment into ``folder`` (created; must not hold an experiment yet).

    Parameters
    ----------
    folder : Path
    blocks : dict
        The nominal ``object``, ``surface`` and ``striker`` blocks (as in a problem file).
    effects : list of (name, values)
        The truth's hidden effects (catalogue, outside or :data:`OUT_OF_CATALOGUE` names, at
        most one of each); ``[]`` for none.
    settings : SynthSettings
    seed : int
        Seed of the one random generator used for everything.
    progress : callable, optional
        Called once per finished trial.
    where : str
        The file the blocks came from, named in errors (``file: object.radius: ...``).
    """
    from taptraj.config import device_from_block, slider_from_blocks

    rng = np.random.default_rng(seed)
    slider = slider_from_blocks(blocks["object"], blocks["surface"], where)
    striker = device_from_block(blocks["striker"], where).striker if settings.taps else None
    nominal = Model(slider, striker)
    names = [n for n, _ in effects]
    if len(set(names)) != len(names):
        raise ValueError(f"each hidden effect at most once (got {names})")
    effects = [(n, truth_values(n, nominal, v)) for n, v in effects]
    physical = [(n, v) for n, v in effects if n not in OUT_OF_CATALOGUE]
    extra = {n: v for n, v in effects if n in OUT_OF_CATALOGUE}
    apply_all(nominal, physical)  # fail early on bad values
    if "striker_mass" in extra and not (striker is not None and math.isfinite(striker.mass)):
        raise ValueError("striker_mass: needs tapped trials and a finite striker mass")
    true_striker = striker if "striker_mass" not in extra else replace(
        striker, mass=striker.mass * extra["striker_mass"]["ratio"])
    cam = Camera(settings.noise_position, settings.noise_theta,
                 extra.get("camera_latency", {}).get("latency", 0.0), extra.get("camera_scale", {}).get("scale", 0.0))
    patch = extra.get("friction_patch")
    folder.mkdir(parents=True, exist_ok=True)
    trials = []
    for k in range(settings.trials):
        tid = f"trial_{k:03d}"
        mu = slider.mu * math.exp(settings.mu_scatter * rng.standard_normal())

        def world_at(mu_k):
            return apply_all(Model(Slider(slider.body, mu_k, slider.torque_scale, slider.g), true_striker), physical)

        world = world_at(mu)
        truth = _Truth(world, world_at(mu * patch["mu_ratio"]) if patch else None, patch["edge_x"] if patch else 0.0)
        try:
            if settings.taps:
                t, pose, tap = _tapped_trial(truth, nominal, settings, cam, rng)
                trials.append({"id": tid, "file": f"{tid}.csv", "tap": tap})
            else:
                t, pose = _untapped_trial(truth, settings, cam, rng)
                trials.append({"id": tid, "file": f"{tid}.csv", "tap": None, "slide_start": 0.0})
        except TaptrajError as e:  # name the file and the trial (the truth's mu is scattered per trial)
            raise type(e)(f"{where}: {tid} (truth mu {mu:.4g}): {e}") from None
        _write_csv(folder / f"{tid}.csv", t, cam.measure(pose, rng))
        if progress is not None:
            progress()
    doc = {"name": folder.name, "description": "synthetic experiment written by taptraj synth",
           "object": blocks["object"], "surface": blocks["surface"],
           "striker": blocks["striker"] if settings.taps else None,
           "rate_hz": settings.rate_hz, "trials": trials}
    (folder / "experiment.yaml").write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    truth = {"effects": [{"name": n, "params": v, "stage": truth_stage(n), "in_catalogue": n in CATALOGUE}
                         for n, v in effects],
             "settings": settings.to_dict(), "seed": seed}
    (folder / "truth.json").write_text(json.dumps(truth, indent=2) + "\n")
    return SynthCase(folder, effects, settings, seed)


@dataclass(frozen=True, eq=False)
class _Truth:
    """The truth's table: ``world`` everywhere, or ``patch`` where the centre of mass is at x > ``edge``."""

    world: Model
    patch: Model | None = None
    edge: float = 0.0

    def model_at(self, pose) -> Model:
        if self.patch is None or com_world(self.world.slider.body, pose)[0] <= self.edge:
            return self.world
        return self.patch

    def slide(self, v0, omega0: float, pose0) -> "_Slides":
        """The slide to rest from ``pose0``, restarted from its twist each time the COM crosses the edge."""
        pieces, t0 = [], 0.0
        v0, omega0, pose0 = np.asarray(v0, float), float(omega0), np.asarray(pose0, float)
        for _ in range(8):
            sl = slide(self.model_at(pose0).slider, v0, omega0, pose0, rtol=1e-9)
            cross = self._crossing(sl) if self.patch is not None else None
            if cross is None:
                pieces.append((t0, math.inf, sl))
                break
            pieces.append((t0, t0 + cross, sl))
            tr = sl.sample(times=np.array([cross]))
            t0, pose0, v0, omega0 = t0 + cross, tr.pose[0], tr.twist[0, :2], float(tr.twist[0, 2])
        return _Slides(pieces)

    def _crossing(self, sl) -> float | None:
        """The first time (s) the COM of slide ``sl`` crosses the edge (None if it does not)."""
        body = self.world.slider.body

        def x(t):  # the COM's signed distance past the edge at times t (m)
            return com_pose(body, sl.sample(times=np.atleast_1d(t)).pose)[:, 0] - self.edge

        ts = np.linspace(0.0, sl.stop_time, max(8, int(sl.stop_time / 1e-3)))
        xs = x(ts)
        change = np.nonzero(np.sign(xs[1:]) != np.sign(xs[0]))[0]
        if not len(change) or xs[0] == 0.0:
            return None
        a, b = ts[change[0]], ts[change[0] + 1]
        for _ in range(40):  # bisection to ~1e-12 of the slide's time
            m = 0.5 * (a + b)
            a, b = (m, b) if np.sign(x(m)[0]) == np.sign(xs[0]) else (a, m)
        return b if b > 1e-9 else None


@dataclass(frozen=True, eq=False)
class _Slides:
    """A slide in pieces ``(t_start, t_end, Slide)`` (s from the first piece's start)."""

    pieces: list

    @property
    def stop_time(self) -> float:
        t0, _, sl = self.pieces[-1]
        return t0 + sl.stop_time

    def poses(self, times) -> np.ndarray:
        times = np.asarray(times, float)
        out = np.zeros((len(times), 3))
        for t0, t1, sl in self.pieces:
            on = (times >= t0) & (times < t1)
            if np.any(on):
                out[on] = sl.sample(times=times[on] - t0).pose
        return out


def _tapped_trial(truth: _Truth, nominal: Model, st: SynthSettings, cam: Camera, rng):
    body = truth.world.slider.body
    fp = body.footprint
    rest = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-math.pi, math.pi)])
    if isinstance(fp, Disk):
        point, out_n = fp.boundary_point(rng.uniform(0, 2 * math.pi))
    else:
        k = len(fp.vertices)
        edge = rng.integers(k)
        point, out_n = fp.boundary_point((edge + rng.uniform(0.1, 0.9)) / k)
    n_body = -out_n
    R = rotation(rest[2])
    n_world = R @ n_body
    beta = rng.uniform(-st.max_incidence, st.max_incidence)
    h = rotation(beta) @ n_world
    # the striker speed that gives the aimed COM speed under the nominal impact
    nb = nominal.slider.body
    unit = planar_impact(nb.mass, nb.inertia, R @ (point - nb.com), n_world, h, nominal.striker)
    target = rng.uniform(*st.speed)
    speed = target / float(np.hypot(*unit.object_velocity))
    u = speed * h
    world = truth.model_at(rest)
    imp = planar_impact(body.mass, body.inertia, R @ (point - body.com), n_world, u, world.striker)
    sl = truth.slide(imp.object_velocity, imp.object_omega, rest)
    dt = 1.0 / st.rate_hz
    t_tap = st.before + rng.uniform(0, dt)
    n = int(math.ceil((t_tap + sl.stop_time + cam.latency + st.tail) / dt))
    t = np.arange(n) * dt
    true_t = cam.true_times(t)
    pose = np.tile(rest, (n, 1))
    after = true_t >= t_tap
    pose[after] = sl.poses(true_t[after] - t_tap)
    tap = {"point": [float(q) for q in point], "normal": [float(q) for q in n_body],
           "striker_velocity": [float(q) for q in u], "time": float(t_tap)}
    return t, pose, tap


def _untapped_trial(truth: _Truth, st: SynthSettings, cam: Camera, rng):
    rho = truth.world.slider.rho
    v = rng.uniform(*st.speed)
    psi = rng.uniform(-math.pi, math.pi)
    omega = rng.uniform(-1, 1) * 1.2 * v / rho
    pose0 = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-math.pi, math.pi)])
    sl = truth.slide(v * np.array([math.cos(psi), math.sin(psi)]), omega, pose0)
    dt = 1.0 / st.rate_hz
    n = int(math.ceil((sl.stop_time + cam.latency + st.tail) / dt))
    t = np.arange(n) * dt
    true_t = cam.true_times(t)
    pose = np.tile(pose0, (n, 1))
    moving = true_t >= 0
    pose[moving] = sl.poses(true_t[moving])
    return t, pose


def _write_csv(path: Path, t, pose) -> None:
    lines = ["t,x,y,theta"] + [f"{a:.6f},{p[0]:.7f},{p[1]:.7f},{p[2]:.7f}" for a, p in zip(t, pose)]
    path.write_text("\n".join(lines) + "\n")
