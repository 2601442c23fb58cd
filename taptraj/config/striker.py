"""The ``striker:`` block and the tapping device it builds (:class:`~taptraj.model.device.TappingDevice`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from taptraj.units import parse_angle
from taptraj.config.blocks import (RANGE_HEADING_RESOLUTION, RANGE_MASS, RANGE_RESOLUTION, RANGE_SIZE, RANGE_SPEED,
                                   RANGE_STRIKER_MU, Block, Real, Size, validate)
from taptraj.config.document import read_problem
from taptraj.config.effects import EffectSpec, apply_effects
from taptraj.config.objects import ObjectSpec, SurfaceSpec, _nominal_slider


# --------------------------------------------------------------------------- the tapping device
def angle_field(v: Any) -> Any:
    """Angles may be numbers (rad) or strings such as '10deg'."""
    if isinstance(v, str):
        try:
            return parse_angle(v)
        except ValueError as e:
            raise ValueError(str(e)) from None
    return v


class SpeedRange(Block):
    """The striker speeds the device can fire."""

    min: Real(*RANGE_SPEED) = Field(0.0, description="m/s, slowest strike")
    max: Real(gt=0.0, allow_inf=True) = Field(float("inf"), description="m/s, fastest strike (default .inf: no limit)")

    @model_validator(mode="after")
    def _ordered(self):
        if self.min >= self.max:
            raise ValueError(f"min ({self.min}) must be below max ({self.max})")
        if math.isfinite(self.max) and self.max > RANGE_SPEED[1]:
            raise ValueError(f"max ({self.max:g} m/s) must be at most {RANGE_SPEED[1]:g} m/s (or .inf: no limit)")
        return self


class PoseResolution(Block):
    """How finely the device can be placed (paper §3.4 rounds to 15 mm and 10 degrees)."""

    position: Real(*RANGE_RESOLUTION) = Field(0.015, description="m, grid of the device position")
    heading: Real(*RANGE_HEADING_RESOLUTION) = Field(
        math.radians(10.0), description="rad (or e.g. '10deg'), step of the device heading")

    _heading = field_validator("heading", mode="before")(angle_field)


class StrikerSpec(Block):
    """The ``striker:`` block: the free mass thrown at the object and the device that fires it."""

    mass: Real(gt=0.0, allow_inf=True) = Field(
        description="kg; .inf (or 'inf') for a striker the impact does not slow")
    mu: Real(*RANGE_STRIKER_MU) = Field(description="striker-object friction coefficient")
    restitution: Real(0.0, 1.0) = Field(description="Poisson's coefficient of restitution")
    shape: Literal["point", "flat"] = Field("point", description="round tip (point) or flat face")
    face_width: Real(0.0, RANGE_SIZE[1]) = Field(0.0, validate_default=True,
                                                 description="m, width of a flat face (needed for shape flat)")
    speed: SpeedRange = Field(default_factory=SpeedRange, description="m/s, speeds the device can fire")
    standoff: Size = Field(0.02, description="m, travel from the device pose to the contact")
    resolution: PoseResolution = Field(default_factory=PoseResolution, description="device pose resolution")
    round_to_resolution: bool = Field(False, description="planners round every command to the resolution (§3.4)")

    @field_validator("speed", mode="before")
    @classmethod
    def _speed_pair(cls, v: Any) -> Any:
        """``speed: [min, max]`` is shorthand for ``speed: {min: .., max: ..}``."""
        if isinstance(v, (list, tuple)):
            if len(v) != 2:
                raise ValueError("give [min, max] in m/s")
            return {"min": v[0], "max": v[1]}
        return v

    @field_validator("mass", mode="after")
    @classmethod
    def _mass(cls, v: float) -> float:
        lo, hi = RANGE_MASS
        if math.isfinite(v) and not lo <= v <= hi:
            raise ValueError(f"expected {lo:g} to {hi:g} kg, or .inf for a striker the impact does not slow")
        return v

    @field_validator("face_width", mode="after")
    @classmethod
    def _face(cls, v: float, info) -> float:
        shape = info.data.get("shape", "point")
        if shape == "flat" and v < RANGE_SIZE[0]:
            raise ValueError(f"shape flat needs face_width of at least {RANGE_SIZE[0]:g} m")
        if shape == "point" and v > 0:
            raise ValueError("face_width is for shape flat; a point striker has none")
        return v


class _TapFile(BaseModel):
    model_config = ConfigDict(extra="allow", frozen=True)
    object: ObjectSpec
    surface: SurfaceSpec
    striker: StrikerSpec
    effects: list[EffectSpec] = Field(default_factory=list)


def build_device(spec: StrikerSpec):
    """The model :class:`~taptraj.model.device.TappingDevice` for a validated ``striker:`` block."""
    from taptraj.model.device import TappingDevice
    from taptraj.model.impact import Striker

    striker = Striker(spec.mass, spec.mu, spec.restitution, spec.shape, spec.face_width)
    return TappingDevice(striker, spec.speed.min, spec.speed.max, spec.standoff,
                         spec.resolution.position, spec.resolution.heading, spec.round_to_resolution)


class _StrikerOnly(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    striker: StrikerSpec


def device_from_block(striker: dict, where: str = "<blocks>"):
    """A :class:`~taptraj.model.device.TappingDevice` from a raw ``striker:`` mapping."""
    return build_device(validate(_StrikerOnly, {"striker": striker}, where).striker)


def load_tap_problem(path: str | Path):
    """The slider and the tapping device of a YAML file with object:, surface: and striker: blocks.

    Returns
    -------
    (Slider, TappingDevice)
        With the file's ``effects:`` applied (:mod:`taptraj.config.effects`).
    """
    doc = validate(_TapFile, read_problem(path), str(path))
    slider, device, _ = apply_effects(_nominal_slider(doc, str(path)), build_device(doc.striker), doc.effects,
                                      f"{path}: effects")
    return slider, device
