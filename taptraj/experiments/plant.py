"""The simulated world a closed loop taps: its own model and parameters, apart from the planner's.

As do-mpc keeps a simulator apart from its controller, the :class:`Plant` holds a model of the
world that the planner never reads. It is the forward model (first contact, Routh's impact and
the slide to rest: :func:`~taptraj.model.device.simulate_command`) with documented perturbations,
all built from the effect catalogue (:mod:`taptraj.model.effects`):

* **Model error** (``plant.effects``, systematic, the same at every tap): catalogue effects with
  fixed values. The default is the first deviation the paper names (§2.3): the disk's pressure
  is not uniform, ``pressure_distribution`` with ``rim = 0.5`` (more load at the rim: about 6% more
  frictional torque than the planner's model, so the object turns less than planned, as the
  paper's objects did).
* **Per-tap scatter** (``plant.scatter``, 1-sigma, drawn anew at every tap): the table's mu
  (``support_friction``, log-normal), the frictional torque (``torque_scale``, log-normal: the
  paper's fitted factor varied between experiments), the striker-object friction
  (``impact_friction``, log-normal), Poisson's restitution (``impact_restitution``, normal,
  absolute) and the device's placement (normal: x, y in m, heading in rad, world frame, added to
  the commanded pose; the speed is as commanded).

The defaults are calibrated to the paper's single-tap accuracy (§2.3; measured by
:mod:`taptraj.experiments.calibration` and checked by the tests).

Random numbers. :meth:`Plant.execute` draws exactly six standard normals from the generator it is
given, whatever happens (a striker that misses the object draws them too), so tap k of every
trial with the same generator sees the same world whatever the planner: the planners are compared
on common random numbers. Values are clipped to the effects' bounds. Units SI; poses are
footprint-centre poses ``(x, y, theta)`` (m, m, rad), world frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from taptraj.config import Block, EffectSpec, angle_field, effect_pairs
from taptraj.errors import ConfigError, InfeasibleError
from taptraj.model.device import Command, TappingDevice, simulate_command
from taptraj.model.effects import Model, apply_all
from taptraj.model.slider import Slider

#: the number of standard normals one tap draws (mu, torque, striker mu, restitution, device x, y, heading)
DRAWS_PER_TAP = 7


# --------------------------------------------------------------------------- configuration
class ScatterSpec(Block):
    """``plant.scatter``: how much the world changes from tap to tap, 1-sigma."""

    mu: float = Field(0.07, ge=0, le=1, description="relative (log-normal) scatter of the table's mu")
    torque_scale: float = Field(0.15, ge=0, le=1, description="relative (log-normal) scatter of the frictional torque")
    striker_mu: float = Field(0.20, ge=0, le=1, description="relative (log-normal) scatter of striker-object friction")
    restitution: float = Field(0.04, ge=0, le=0.5, description="absolute scatter of Poisson's restitution")
    device_position: float = Field(5e-4, ge=0, le=0.01, description="m, device placement error per world axis")
    device_heading: float = Field(math.radians(0.5), ge=0, le=math.radians(10),
                                  description="rad (or e.g. '0.5deg'), device heading error")

    _heading = field_validator("device_heading", mode="before")(angle_field)


def _default_effects() -> list[EffectSpec]:
    return [EffectSpec(name="pressure_distribution", values={"rim": 0.5})]


class PlantSpec(Block):
    """The ``plant:`` block of an experiment file (every key optional; defaults calibrated)."""

    effects: list[EffectSpec] = Field(default_factory=_default_effects,
                                      description="systematic model error: catalogue effects with values")
    scatter: ScatterSpec = Field(default_factory=ScatterSpec)
    rtol: float = Field(1e-6, gt=0, le=1e-4, description="relative tolerance of the world's slides")
    engine: Literal["taptraj", "mujoco"] = Field(
        "taptraj", description="the world's physics: taptraj's forward model with the effects, or MuJoCo's contact "
        "model (experiment adapt only; no effects: the gap is MuJoCo's own)")

    @model_validator(mode="before")
    @classmethod
    def _mujoco_has_no_effects(cls, data):
        if isinstance(data, dict) and data.get("engine") == "mujoco":
            if data.get("effects"):
                raise ValueError("effects: the mujoco engine's world is MuJoCo's contact model: list no effects")
            data = {**data, "effects": []}
        return data

    @classmethod
    def ideal(cls) -> "PlantSpec":
        """The world exactly as the planner believes it: no model error, no scatter."""
        zero = ScatterSpec(mu=0, torque_scale=0, striker_mu=0, restitution=0, device_position=0, device_heading=0)
        return cls(effects=[], scatter=zero)


# --------------------------------------------------------------------------- results
@dataclass(frozen=True)
class Perturbation:
    """What one tap's world was: ``mu_ratio`` (table mu over the plant's), ``torque_factor``,
    ``striker_mu``, ``restitution`` and the device placement error ``device_offset`` (3,)
    (m, m, rad, world frame)."""

    mu_ratio: float
    torque_factor: float
    striker_mu: float
    restitution: float
    device_offset: np.ndarray

    def to_dict(self) -> dict:
        return {"mu_ratio": self.mu_ratio, "torque_factor": self.torque_factor, "striker_mu": self.striker_mu,
                "restitution": self.restitution, "device_offset": [float(q) for q in self.device_offset]}


@dataclass(frozen=True, eq=False)
class Execution:
    """What the world did with one command.

    ``command`` as placed (the commanded pose plus the placement error); ``pose0`` (3,) where
    the object rested; ``missed`` True if the striker missed the object (then nothing moved);
    ``contact`` (2,) world contact point (m); ``impulse`` (2,) N s; ``twist`` (3,) the initial
    twist (m/s, m/s, rad/s, world); ``final_pose`` (3,); ``stop_time`` (s); ``perturbation``;
    ``slide`` the world's slide to rest (:class:`~taptraj.model.sliding.Slide`, for a camera that
    films it; None after a miss).
    """

    command: Command
    pose0: np.ndarray
    perturbation: Perturbation
    missed: bool = False
    contact: np.ndarray | None = None
    impulse: np.ndarray | None = None
    twist: np.ndarray | None = None
    final_pose: np.ndarray | None = None
    stop_time: float = 0.0
    message: str = ""
    slide: object = field(default=None, repr=False)

    def to_dict(self) -> dict:
        def lst(a):
            return None if a is None else [float(q) for q in a]

        return {"command": self.command.to_dict(), "pose0": lst(self.pose0), "missed": self.missed,
                "contact": lst(self.contact), "impulse": lst(self.impulse), "twist": lst(self.twist),
                "final_pose": lst(self.final_pose), "stop_time": float(self.stop_time),
                "perturbation": self.perturbation.to_dict(), "message": self.message}


# --------------------------------------------------------------------------- the plant
class Plant:
    """The world: a slider and a tapping device with a model error and per-tap scatter.

    Parameters
    ----------
    slider, device : Slider, TappingDevice
        The physical object and device (the same blocks the planner was given).
    spec : PlantSpec
        Model error and scatter.
    where : str
        Names the block in errors (``file.yaml: plant``).

    Examples
    --------
    >>> import numpy as np
    >>> from taptraj.problem import load_problem
    >>> p = load_problem("problems/paper_positioning.yaml")
    >>> world = Plant(p.slider, p.device, PlantSpec.ideal())
    >>> cmd = Command(np.array([-0.07, 0.0, 0.0]), 0.5)
    >>> ex = world.execute(cmd, np.zeros(3), np.random.default_rng(0))
    >>> round(float(ex.final_pose[0]), 6)  # head on: v0 = (1 + e) u m / (M + m), x = v0^2 / (2 mu g)
    0.010618
    """

    def __init__(self, slider: Slider, device: TappingDevice, spec: PlantSpec | None = None, where: str = "plant"):
        self.spec = spec or PlantSpec()
        self.device = device
        errors = effect_pairs(self.spec.effects, f"{where}.effects")
        try:
            self.model = apply_all(Model(slider, device.striker), errors)
        except ValueError as err:
            raise ConfigError(f"{where}.effects: {err}") from None

    def draw(self, rng: np.random.Generator) -> Perturbation:
        """One tap's perturbation: :data:`DRAWS_PER_TAP` standard normals from ``rng``."""
        z = rng.standard_normal(DRAWS_PER_TAP)
        sc = self.spec.scatter
        striker = self.model.striker
        return Perturbation(
            mu_ratio=float(np.clip(math.exp(sc.mu * z[0]), 0.3, 3.0)),
            torque_factor=float(np.clip(math.exp(sc.torque_scale * z[1]), 0.2, 5.0)),
            striker_mu=float(np.clip(striker.mu * math.exp(sc.striker_mu * z[2]), 0.0, 2.0)),
            restitution=float(np.clip(striker.restitution + sc.restitution * z[3], 0.0, 1.0)),
            device_offset=np.array([sc.device_position * z[4], sc.device_position * z[5], sc.device_heading * z[6]]),
        )

    def world(self, p: Perturbation) -> Model:
        """The model of one tap's world: the plant's model with ``p`` applied (catalogue effects)."""
        return apply_all(self.model, [("support_friction", {"mu_ratio": p.mu_ratio}),
                                      ("torque_scale", {"scale": p.torque_factor}),
                                      ("impact_friction", {"mu": p.striker_mu}),
                                      ("impact_restitution", {"restitution": p.restitution})])

    def execute(self, command: Command, pose, rng: np.random.Generator, keep_slide: bool = False) -> Execution:
        """Fire ``command`` at the object resting at ``pose`` (3,) in a freshly drawn world
        (``keep_slide``: the execution keeps the world's slide, for filming it)."""
        pose = np.asarray(pose, float).copy()
        p = self.draw(rng)
        world = self.world(p)
        placed = Command(np.asarray(command.pose, float) + p.device_offset, float(command.speed))
        device = replace(self.device, striker=world.striker)
        try:
            out = simulate_command(world.slider, device, placed, pose, rtol=self.spec.rtol)
        except InfeasibleError as e:  # the striker missed (or grazed) the object: nothing moves
            return Execution(placed, pose, p, missed=True, final_pose=pose.copy(), message=str(e))
        return Execution(placed, pose, p, False, out.contact_point.copy(), out.impulse.copy(), out.twist,
                         out.final_pose.copy(), float(out.slide.stop_time),
                         slide=out.slide if keep_slide else None)
