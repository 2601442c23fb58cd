"""Typed YAML configuration: the ``object:`` and ``surface:`` blocks every taptraj file shares,
and the ``striker:`` block (the tapping device) of files that plan taps.

All quantities are SI (m, kg, s, rad). Blocks map one-to-one onto the pydantic models below;
unknown keys, missing keys and out-of-range values are :class:`~taptraj.errors.ConfigError`
with a one-line message naming the file and the key path, e.g.
``disk.yaml: object.radius: missing``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from taptraj.errors import ConfigError
from taptraj.model import shapes
from taptraj.model.slider import G_DEFAULT, Slider
from taptraj.units import parse_angle

Point2 = tuple[float, float]


class Block(BaseModel):
    """A YAML block: strict keys, immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)


# --------------------------------------------------------------------------- support
class UniformSupport(Block):
    """Uniform pressure over the whole footprint."""

    kind: Literal["uniform"] = "uniform"
    resolution: int = Field(16, ge=2, le=200, description="polygon quadrature: sub-triangles per fan edge")


class RingSupport(Block):
    """Uniform pressure on an annulus of a disk footprint (e.g. a cup's rim)."""

    kind: Literal["ring"]
    inner_radius: float = Field(gt=0, description="m, radius of the unsupported hole")


class PointsSupport(Block):
    """Explicit support points (m, body frame about the footprint centre) with weights."""

    kind: Literal["points"]
    points: list[Point2] = Field(min_length=2)
    weights: list[Annotated[float, Field(ge=0)]] | None = Field(
        None, description="relative pressure per point; default from statics (centre of pressure at the COM)"
    )


Support = Annotated[Union[UniformSupport, RingSupport, PointsSupport], Field(discriminator="kind")]


def _support_shorthand(v: Any) -> Any:
    return {"kind": v} if isinstance(v, str) else v


# --------------------------------------------------------------------------- objects
class ObjectBase(Block):
    mass: float = Field(gt=0, description="kg")
    height: float = Field(0.0, ge=0, description="m, height of the object above the table")
    inertia: float | None = Field(None, gt=0, description="kg m^2 about the COM; default: uniform lamina")
    com: Point2 = Field((0.0, 0.0), description="m, COM offset from the footprint centre, body frame")
    support: Support = Field(default_factory=UniformSupport)

    _support = field_validator("support", mode="before")(_support_shorthand)


class DiskObject(ObjectBase):
    shape: Literal["disk"]
    radius: float = Field(gt=0, description="m")


class SquareObject(ObjectBase):
    shape: Literal["square"]
    side: float = Field(gt=0, description="m")


class RectangleObject(ObjectBase):
    shape: Literal["rectangle"]
    length: float = Field(gt=0, description="m, side along body x")
    width: float = Field(gt=0, description="m, side along body y")


class PolygonObject(ObjectBase):
    shape: Literal["polygon"]
    vertices: list[Point2] = Field(min_length=3, description="m, convex; re-centred on the area centroid")


ObjectSpec = Annotated[
    Union[DiskObject, SquareObject, RectangleObject, PolygonObject], Field(discriminator="shape")
]


class SurfaceSpec(Block):
    """The support surface."""

    mu: float = Field(gt=0, description="object-table friction coefficient")
    torque_scale: float = Field(1.0, gt=0, description="factor on frictional torque (paper §2.3)")
    g: float = Field(G_DEFAULT, gt=0, description="m/s^2")


class _SliderFile(BaseModel):
    model_config = ConfigDict(extra="allow", frozen=True)
    object: ObjectSpec
    surface: SurfaceSpec


# --------------------------------------------------------------------------- loading
_TAGS = {"object": {"disk", "square", "rectangle", "polygon"}, "support": {"uniform", "ring", "points"}}


def format_validation_error(err: ValidationError, where: str, tags: dict[str, set[str]] | None = None) -> str:
    """One line for the first error: ``where: key.path: message``.

    ``tags`` adds discriminated unions of other blocks: key -> the union's tag values. An unknown
    key is reported before anything else (a typo also leaves the key it meant missing).
    """
    errors = err.errors()
    e = next((x for x in errors if x["type"] == "extra_forbidden"), errors[0])
    loc: list[str] = []
    tag_seen = False
    known = _TAGS if tags is None else {**_TAGS, **tags}
    for part in e["loc"]:
        # pydantic puts the union's tag after a discriminated key (object.disk.radius): drop it once
        if not tag_seen and loc and isinstance(part, str) and part in known.get(str(loc[-1]), ()):
            tag_seen = True
            continue
        tag_seen = False
        loc.append(str(part) if not isinstance(part, int) else f"[{part}]")
    path = ".".join(loc).replace(".[", "[")
    kind, msg = e["type"], e["msg"]
    if kind == "missing":
        msg = "missing"
    elif kind == "extra_forbidden":
        msg = "unknown key"
    elif kind == "union_tag_invalid":
        ctx = e.get("ctx", {})
        tag = ctx.get("discriminator", "").strip("'")
        path = f"{path}.{tag}" if path else tag
        msg = f"unknown {tag} {ctx.get('tag')!r} (expected {ctx.get('expected_tags')})"
    elif kind == "union_tag_not_found":
        tag = e.get("ctx", {}).get("discriminator", "").strip("'")
        path, msg = f"{path}.{tag}" if path else tag, "missing"
    elif "input" in e and kind not in ("model_type", "dict_type"):
        msg = f"{msg} (got {e['input']!r})"
    return f"{where}: {path}: {msg}" if path else f"{where}: {msg}"


def read_yaml(path: str | Path) -> dict:
    """Read a YAML mapping; ConfigError for a missing file, bad syntax or a non-mapping."""
    p = Path(path)
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such file") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as e:
        raise ConfigError(f"{p}: cannot read ({e.__class__.__name__})") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        line = f" line {mark.line + 1}" if mark else ""
        raise ConfigError(f"{p}:{line}: invalid YAML ({getattr(e, 'problem', e)})") from None
    if not isinstance(doc, dict):
        raise ConfigError(f"{p}: expected a mapping with object: and surface: blocks")
    return doc


def validate(model, data: Any, where: str, tags: dict[str, set[str]] | None = None):
    """``model.model_validate(data)`` with errors turned into one-line ConfigErrors (``tags``: see
    :func:`format_validation_error`)."""
    try:
        return model.model_validate(data)
    except ValidationError as e:
        raise ConfigError(format_validation_error(e, where, tags)) from None


def build_body(obj: DiskObject | SquareObject | RectangleObject | PolygonObject, where: str = "") -> shapes.Body:
    """The model body for a validated ``object:`` block."""
    pre = f"{where}: object" if where else "object"
    if isinstance(obj, DiskObject):
        fp: shapes.Footprint = shapes.Disk(obj.radius)
    elif isinstance(obj, SquareObject):
        fp = shapes.rectangle(obj.side, obj.side, kind="square")
    elif isinstance(obj, RectangleObject):
        fp = shapes.rectangle(obj.length, obj.width)
    else:
        fp = shapes.polygon(obj.vertices, where=f"{pre}.vertices")
    sup = obj.support
    if isinstance(sup, UniformSupport):
        support = shapes.uniform_support(fp, sup.resolution)
    elif isinstance(sup, RingSupport):
        if not isinstance(fp, shapes.Disk):
            raise ConfigError(f"{pre}.support.kind: ring support needs shape disk")
        if sup.inner_radius >= fp.radius:
            raise ConfigError(f"{pre}.support.inner_radius: must be smaller than radius {fp.radius}")
        support = shapes.ring_support(fp, sup.inner_radius)
    else:
        support = _points_support(sup, fp, obj.com, pre)
    if not fp.contains(np.asarray([obj.com]))[0]:
        raise ConfigError(f"{pre}.com: centre of mass lies outside the footprint")
    return shapes.make_body(fp, obj.mass, support, obj.inertia, obj.com, obj.height)


def _points_support(sup: PointsSupport, fp, com, pre: str) -> shapes.Support:
    pts = np.asarray(sup.points, dtype=float)
    inside = fp.contains(pts, tol=1e-9)
    if not np.all(inside):
        i = int(np.argmin(inside))
        raise ConfigError(f"{pre}.support.points[{i}]: point {sup.points[i]} lies outside the footprint")
    if sup.weights is None:
        base = shapes.point_support(pts)
        support = shapes.shift_pressure_to(base, com, where=f"{pre}.support.points")
    else:
        support = _weighted_points(sup, pts, fp, com, pre)
    arm = support.weights @ np.hypot(*(support.points - np.asarray(com)).T)
    if arm <= 1e-9 * fp.size:
        raise ConfigError(f"{pre}.support.points: all the load is on the centre of mass, so nothing would "
                          "resist spinning; give points spread around it")
    return support


def _weighted_points(sup: PointsSupport, pts, fp, com, pre: str) -> shapes.Support:
    if len(sup.weights) != len(pts):
        raise ConfigError(f"{pre}.support.weights: {len(sup.weights)} weights for {len(pts)} points")
    if sum(sup.weights) <= 0:
        raise ConfigError(f"{pre}.support.weights: all zero")
    support = shapes.point_support(pts, sup.weights)
    cp = support.centre_of_pressure
    if np.hypot(*(cp - np.asarray(com))) > 1e-6 * fp.size:
        raise ConfigError(
            f"{pre}.support.weights: centre of pressure {[round(float(c), 6) for c in cp]} is not under the "
            f"centre of mass {list(com)}; a body at rest needs them to coincide"
        )
    return support


def slider_from_blocks(obj: dict, surface: dict, where: str = "<blocks>") -> Slider:
    """A :class:`Slider` from raw ``object:`` and ``surface:`` mappings."""
    doc = validate(_SliderFile, {"object": obj, "surface": surface}, where)
    return _slider(doc, where)


def _slider(doc: _SliderFile, where: str) -> Slider:
    body = build_body(doc.object, where)
    s = doc.surface
    return Slider(body, s.mu, s.torque_scale, s.g)


def load_slider(path: str | Path) -> Slider:
    """The slider described by the ``object:`` and ``surface:`` blocks of a YAML file."""
    doc = read_yaml(path)
    return _slider(validate(_SliderFile, doc, str(path)), str(path))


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

    min: float = Field(0.0, ge=0, description="m/s, slowest strike")
    max: float = Field(float("inf"), gt=0, description="m/s, fastest strike (default: no limit)")

    @model_validator(mode="after")
    def _ordered(self):
        if self.min >= self.max:
            raise ValueError(f"min ({self.min}) must be below max ({self.max})")
        return self


class PoseResolution(Block):
    """How finely the device can be placed (paper §3.4 rounds to 15 mm and 10 degrees)."""

    position: float = Field(0.015, gt=0, description="m, grid of the device position")
    heading: float = Field(math.radians(10.0), gt=0, le=math.pi,
                           description="rad (or e.g. '10deg'), step of the device heading")

    _heading = field_validator("heading", mode="before")(angle_field)


class StrikerSpec(Block):
    """The ``striker:`` block: the free mass thrown at the object and the device that fires it."""

    mass: float = Field(gt=0, description="kg; .inf (or 'inf') for a striker the impact does not slow")
    mu: float = Field(ge=0, description="striker-object friction coefficient")
    restitution: float = Field(ge=0, le=1, description="Poisson's coefficient of restitution")
    shape: Literal["point", "flat"] = Field("point", description="round tip (point) or flat face")
    face_width: float = Field(0.0, ge=0, validate_default=True,
                              description="m, width of a flat face (needed for shape flat)")
    speed: SpeedRange = Field(default_factory=SpeedRange, description="m/s, speeds the device can fire")
    standoff: float = Field(0.02, gt=0, description="m, travel from the device pose to the contact")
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

    @field_validator("face_width", mode="after")
    @classmethod
    def _face(cls, v: float, info) -> float:
        shape = info.data.get("shape", "point")
        if shape == "flat" and v <= 0:
            raise ValueError("shape flat needs face_width > 0 (m)")
        if shape == "point" and v > 0:
            raise ValueError("face_width is for shape flat; a point striker has none")
        return v


class _TapFile(BaseModel):
    model_config = ConfigDict(extra="allow", frozen=True)
    object: ObjectSpec
    surface: SurfaceSpec
    striker: StrikerSpec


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
    """
    doc = validate(_TapFile, read_yaml(path), str(path))
    return _slider(doc, str(path)), build_device(doc.striker)
