"""Synthetic experiments: a "truth" world with one hidden effect, written in the experiment format.

The truth is the nominal model with effects applied (:func:`taptraj.model.effects.apply_all`),
per-trial scatter of the table's mu (log-normal, ``mu_scatter`` relative), and measurement noise
on the poses (``noise_position`` m and ``noise_theta`` rad, Gaussian, independent per sample) at
``rate_hz``. Tapped trials: the object rests at a random pose, a striker hits a random boundary
point at a random incidence within ``max_incidence`` of the normal, the impact and the slide to
rest are simulated with the truth, and the poses are sampled from before the impact until
``tail`` s after rest. Trials without a tap start sliding at t = 0 from a random twist.

The folder gets ``experiment.yaml`` (the *nominal* blocks only: the diagnosis never sees the
label), one CSV per trial, and ``truth.json`` (effects, parameters, settings, seed) for
benchmarks; the diagnosis never reads it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from taptraj.errors import TaptrajError
from taptraj.model.effects import CATALOGUE, Model, apply_all, effect
from taptraj.model.impact import planar_impact
from taptraj.model.shapes import Disk, rotation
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
class SynthSettings:
    """How a synthetic experiment is recorded.

    ``trials`` number of trials; ``rate_hz`` sampling rate (Hz); ``noise_position`` (m) and
    ``noise_theta`` (rad) Gaussian pose noise; ``mu_scatter`` relative trial-to-trial scatter of
    the table's mu; ``taps`` tapped trials (else slides from random twists); ``speed`` range of
    initial COM speeds (m/s) the taps aim for; ``max_incidence`` (rad) of the striker from the
    normal; ``before`` (s) of rest recorded before the impact; ``tail`` (s) after rest.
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


def truth_values(name: str, model: Model, values: dict | None = None) -> dict[str, float]:
    """The truth parameters of effect ``name``: ``values`` over :data:`DEFAULT_TRUTH` (checked)."""
    e = effect(name)
    base = dict(DEFAULT_TRUTH.get(name, {}))
    base.update(values or {})
    return e.values(model, base)


def synthesize(folder: Path, blocks: dict, effects: list[tuple[str, dict]], settings: SynthSettings,
               seed: int = 0, progress=None, where: str = "<blocks>") -> SynthCase:
    """Write a synthetic experiment into ``folder`` (created; must not hold an experiment yet).

    Parameters
    ----------
    folder : Path
    blocks : dict
        The nominal ``object``, ``surface`` and ``striker`` blocks (as in a problem file).
    effects : list of (name, values)
        The truth's hidden effects; ``[]`` for none.
    settings : SynthSettings
    seed : int
        Seed of the one random generator used for everything.
    progress : callable, optional
        Called once per finished trial.
    where : str
        The file the blocks came from, named in errors (``file: object.radius: ...``).
    """
    from taptraj.config import slider_from_blocks, device_from_block

    rng = np.random.default_rng(seed)
    slider = slider_from_blocks(blocks["object"], blocks["surface"], where)
    striker = device_from_block(blocks["striker"], where).striker if settings.taps else None
    nominal = Model(slider, striker)
    effects = [(n, truth_values(n, nominal, v)) for n, v in effects]
    apply_all(nominal, effects)  # fail early on bad values
    folder.mkdir(parents=True, exist_ok=True)
    trials = []
    for k in range(settings.trials):
        tid = f"trial_{k:03d}"
        scatter = math.exp(settings.mu_scatter * rng.standard_normal())
        world = apply_all(Model(Slider(slider.body, slider.mu * scatter, slider.torque_scale, slider.g), striker),
                          effects)
        try:
            if settings.taps:
                t, pose, tap = _tapped_trial(world, nominal, settings, rng)
                trials.append({"id": tid, "file": f"{tid}.csv", "tap": tap})
            else:
                t, pose = _untapped_trial(world, settings, rng)
                trials.append({"id": tid, "file": f"{tid}.csv", "tap": None, "slide_start": 0.0})
        except TaptrajError as e:  # name the file and the trial (the truth's mu is scattered per trial)
            raise type(e)(f"{where}: {tid} (truth mu {world.slider.mu:.4g}): {e}") from None
        pose = pose + rng.standard_normal(pose.shape) * [settings.noise_position, settings.noise_position,
                                                          settings.noise_theta]
        _write_csv(folder / f"{tid}.csv", t, pose)
        if progress is not None:
            progress()
    doc = {"name": folder.name, "description": "synthetic experiment written by taptraj synth",
           "object": blocks["object"], "surface": blocks["surface"],
           "striker": blocks["striker"] if settings.taps else None,
           "rate_hz": settings.rate_hz, "trials": trials}
    (folder / "experiment.yaml").write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    truth = {"effects": [{"name": n, "params": v, "stage": effect(n).stage.value,
                          "in_catalogue": n in CATALOGUE} for n, v in effects],
             "settings": settings.to_dict(), "seed": seed}
    (folder / "truth.json").write_text(json.dumps(truth, indent=2) + "\n")
    return SynthCase(folder, effects, settings, seed)


def _tapped_trial(world: Model, nominal: Model, st: SynthSettings, rng):
    body = world.slider.body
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
    imp = planar_impact(body.mass, body.inertia, R @ (point - body.com), n_world, u, world.striker)
    sl = slide(world.slider, imp.object_velocity, imp.object_omega, rest, rtol=1e-9)
    dt = 1.0 / st.rate_hz
    t_tap = st.before + rng.uniform(0, dt)
    n = int(math.ceil((t_tap + sl.stop_time + st.tail) / dt))
    t = np.arange(n) * dt
    pose = np.tile(rest, (n, 1))
    after = t >= t_tap
    pose[after] = sl.sample(times=t[after] - t_tap).pose
    tap = {"point": [float(q) for q in point], "normal": [float(q) for q in n_body],
           "striker_velocity": [float(q) for q in u], "time": float(t_tap)}
    return t, pose, tap


def _untapped_trial(world: Model, st: SynthSettings, rng):
    rho = world.slider.rho
    v = rng.uniform(*st.speed)
    psi = rng.uniform(-math.pi, math.pi)
    omega = rng.uniform(-1, 1) * 1.2 * v / rho
    pose0 = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-math.pi, math.pi)])
    sl = slide(world.slider, v * np.array([math.cos(psi), math.sin(psi)]), omega, pose0, rtol=1e-9)
    dt = 1.0 / st.rate_hz
    n = int(math.ceil((sl.stop_time + st.tail) / dt))
    t = np.arange(n) * dt
    return t, sl.sample(times=t).pose


def _write_csv(path: Path, t, pose) -> None:
    lines = ["t,x,y,theta"] + [f"{a:.6f},{p[0]:.7f},{p[1]:.7f},{p[2]:.7f}" for a, p in zip(t, pose)]
    path.write_text("\n".join(lines) + "\n")
