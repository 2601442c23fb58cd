"""The ``object:`` and ``surface:`` blocks and the slider they build (:class:`~taptraj.model.slider.Slider`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from taptraj.errors import ConfigError
from taptraj.model import shapes
from taptraj.model.slider import G_DEFAULT, Slider
from taptraj.config.blocks import (MAX_POINTS, RANGE_G, RANGE_HEIGHT, RANGE_INERTIA_RATIO, RANGE_MASS,
                                   RANGE_MU, RANGE_SIZE, RANGE_TORQUE_SCALE, RING_MAX_FRACTION, Block, Count,
                                   Point2, Real, Size, validate)
from taptraj.config.document import read_problem
from taptraj.config.effects import EffectSpec, apply_effects


# --------------------------------------------------------------------------- support
class UniformSupport(Block):
    """Uniform pressure over the whole footprint."""

    kind: Literal["uniform"] = "uniform"
    resolution: Count = Field(16, ge=2, le=200, description="polygon quadrature: sub-triangles per fan edge")


class RingSupport(Block):
    """Uniform pressure on an annulus of a disk footprint (e.g. a cup's rim)."""

    kind: Literal["ring"]
    inner_radius: Size = Field(description=f"m, radius of the unsupported hole, at most {RING_MAX_FRACTION} radius")


class PointsSupport(Block):
    """Explicit support points (m, body frame about the footprint centre) with weights."""

    kind: Literal["points"]
    points: list[Point2] = Field(min_length=2, max_length=MAX_POINTS)
    weights: list[Real(0.0, 1e6)] | None = Field(
        None, max_length=MAX_POINTS,
        description="relative pressure per point; default from statics (centre of pressure at the COM)",
    )


Support = Annotated[Union[UniformSupport, RingSupport, PointsSupport], Field(discriminator="kind")]


def _support_shorthand(v: Any) -> Any:
    return {"kind": v} if isinstance(v, str) else v


# --------------------------------------------------------------------------- objects
class ObjectBase(Block):
    mass: Real(*RANGE_MASS) = Field(description="kg")
    height: Real(*RANGE_HEIGHT) = Field(0.0, description="m, height of the object above the table")
    inertia: Real(gt=0.0) | None = Field(
        None, description="kg m^2 about the COM, within RANGE_INERTIA_RATIO of the uniform lamina's; "
                          "default: the uniform lamina's, moved to the COM (parallel axes)")
    com: Point2 = Field((0.0, 0.0), description="m, COM offset from the footprint centre, body frame")
    support: Support = Field(default_factory=UniformSupport)

    _support = field_validator("support", mode="before")(_support_shorthand)


class DiskObject(ObjectBase):
    shape: Literal["disk"]
    radius: Size = Field(description="m")


class SquareObject(ObjectBase):
    shape: Literal["square"]
    side: Size = Field(description="m")


class RectangleObject(ObjectBase):
    shape: Literal["rectangle"]
    length: Size = Field(description="m, side along body x")
    width: Size = Field(description="m, side along body y")


class PolygonObject(ObjectBase):
    shape: Literal["polygon"]
    vertices: list[Point2] = Field(min_length=3, max_length=MAX_POINTS,
                                   description="m, convex; re-centred on the area centroid")


ObjectSpec = Annotated[
    Union[DiskObject, SquareObject, RectangleObject, PolygonObject], Field(discriminator="shape")
]


class SurfaceSpec(Block):
    """The support surface."""

    mu: Real(*RANGE_MU) = Field(description="object-table friction coefficient")
    torque_scale: Real(*RANGE_TORQUE_SCALE) = Field(1.0, description="factor on frictional torque (paper §2.3)")
    g: Real(*RANGE_G) = Field(G_DEFAULT, description="m/s^2")


class _SliderFile(BaseModel):
    model_config = ConfigDict(extra="allow", frozen=True)
    object: ObjectSpec
    surface: SurfaceSpec
    effects: list[EffectSpec] = Field(default_factory=list)


def build_body(obj: DiskObject | SquareObject | RectangleObject | PolygonObject, where: str = "") -> shapes.Body:
    """The model body for a validated ``object:`` block."""
    pre = f"{where}: object" if where else "object"
    if isinstance(obj, DiskObject):
        fp: shapes.Footprint = shapes.Disk(obj.radius)
    elif isinstance(obj, SquareObject):
        fp = shapes.rectangle(obj.side, obj.side, kind="square")
    elif isinstance(obj, RectangleObject):
        if min(obj.length, obj.width) < 2 * shapes.MIN_FILL * max(obj.length, obj.width):
            raise ConfigError(f"{pre}.width: a {obj.length:g} x {obj.width:g} m rectangle is a sliver (sides "
                              f"more than {1 / (2 * shapes.MIN_FILL):.0f}:1)")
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
        if sup.inner_radius > RING_MAX_FRACTION * fp.radius:
            raise ConfigError(f"{pre}.support.inner_radius: a rim thinner than {1 - RING_MAX_FRACTION:.0%} of "
                              f"the radius ({sup.inner_radius} of {fp.radius} m) is beyond the ring law's "
                              "accuracy; give it as kind: points around the rim")
        support = shapes.ring_support(fp, sup.inner_radius)
    else:
        support = None
    if isinstance(obj, PolygonObject) and fp.size < RANGE_SIZE[0]:
        raise ConfigError(f"{pre}.vertices: polygon of size {fp.size:.3g} m is below {RANGE_SIZE[0]:g} m")
    if not fp.contains(np.asarray([obj.com]))[0]:
        raise ConfigError(f"{pre}.com: centre of mass {list(obj.com)} lies outside the footprint")
    if support is None:
        support = _points_support(obj.support, fp, obj.com, pre)
    lamina = obj.mass * fp.polar_moment  # the uniform lamina's inertia about the footprint centre
    inertia = obj.inertia if obj.inertia is not None else shapes.default_inertia(fp, obj.mass, obj.com)
    lo, hi = RANGE_INERTIA_RATIO
    if not lo <= inertia / lamina <= hi:
        if obj.inertia is None:
            raise ConfigError(f"{pre}.com: the centre of mass is so far off centre that the default inertia "
                              f"(the uniform lamina's moved to it, {inertia:.3g} kg m^2) is below {lo:g} of the "
                              "lamina's; give object.inertia")
        raise ConfigError(f"{pre}.inertia: {inertia:g} kg m^2 is {inertia / lamina:.3g} times the uniform "
                          f"lamina's ({lamina:.3g}); expected {lo:g} to {hi:g} times")
    return shapes.make_body(fp, obj.mass, support, inertia, obj.com, obj.height)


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


def _nominal_slider(doc: _SliderFile, where: str) -> Slider:
    body = build_body(doc.object, where)
    s = doc.surface
    return Slider(body, s.mu, s.torque_scale, s.g)


def _slider(doc: _SliderFile, where: str) -> Slider:
    """The slider of the blocks, with the file's ``effects:`` that act on the slide."""
    return apply_effects(_nominal_slider(doc, where), None, doc.effects, f"{where}: effects")[0]


def load_slider(path: str | Path) -> Slider:
    """The slider described by the ``object:`` and ``surface:`` blocks of a YAML file."""
    doc = read_problem(path)
    return _slider(validate(_SliderFile, doc, str(path)), str(path))
