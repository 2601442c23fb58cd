"""Typed YAML configuration: the ``object:`` and ``surface:`` blocks every taptraj file shares,
and the ``striker:`` block (the tapping device) of files that plan taps.

All quantities are SI (m, kg, s, rad). Blocks map one-to-one onto the pydantic models below;
unknown keys (at every level, the top included: see :data:`DOCUMENT_KEYS`), missing keys and
out-of-range values are :class:`~taptraj.errors.ConfigError` with a one-line message naming the
file and the key path, e.g. ``disk.yaml: object.radius: missing`` or
``disk.yaml: surfce: unknown top-level key (did you mean 'surface'?)``.

Numbers. Every number is finite and inside a physical range (the ``RANGE_*`` constants below,
listed in the README's schema table): booleans are not numbers (``radius: true`` is an error,
not a 1 m disk), and ``.inf`` is accepted only where it is documented (an unstoppable striker's
mass, an unlimited top speed). Strings that spell numbers (``1e-3``, which YAML 1.1 reads as a
string) are numbers.

Files. :func:`read_yaml` reads only regular files of at most :data:`MAX_FILE_BYTES` (never a
FIFO, a device or a directory), refuses duplicate keys and nesting deeper than
:data:`MAX_DEPTH`, and turns every failure into one ConfigError line.
"""

from __future__ import annotations

import difflib
import math
import os
import stat
import typing
from collections.abc import Iterable
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
import yaml
from pydantic import (BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, field_validator,
                      model_validator)
from pydantic_core import PydanticCustomError

from taptraj.errors import ConfigError
from taptraj.model import shapes
from taptraj.model.slider import G_DEFAULT, Slider
from taptraj.units import parse_angle

# --------------------------------------------------------------------------- the document
#: Every top-level key a taptraj problem file may hold, and what reads it. Commands read the
#: blocks they need and ignore the others; a key not listed here is an error (with a
#: did-you-mean suggestion). A new block is one line here plus its own pydantic model.
DOCUMENT_KEYS: dict[str, str] = {
    "object": "the slider's body: ObjectSpec (taptraj.config)",
    "surface": "the support surface: SurfaceSpec (taptraj.config)",
    "striker": "the tapping device: StrikerSpec (taptraj.config)",
    "start": "planning: the object's start pose (taptraj.problem)",
    "goal": "planning: the goal pose (taptraj.problem)",
    "tolerance": "planning: how close to the goal is done (taptraj.problem)",
    "max_taps": "planning: the tap budget (taptraj.problem)",
    "error_model": "planning: the model of a tap's error (taptraj.problem)",
    "planner": "planning: which planner and its settings (taptraj.problem)",
}

#: input files larger than this (bytes) are refused: problem files are a few hundred bytes
MAX_FILE_BYTES = 1 << 20
#: YAML nesting deeper than this is refused (the schema needs 4 levels)
MAX_DEPTH = 32


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices`` to ``word``, or ``''``."""
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_keys(doc: dict, where: str, known: Iterable[str] = DOCUMENT_KEYS, what: str = "top-level key") -> None:
    """ConfigError ``where: key: unknown top-level key (did you mean ...?)`` for the first key
    of ``doc`` not in ``known`` (the document registry by default; pass another key set for
    another kind of file, e.g. an experiment's)."""
    known = list(known)
    for key in doc:
        if key not in known:
            raise ConfigError(f"{where}: {key}: unknown {what}{did_you_mean(key, known)}")


# --------------------------------------------------------------------------- numbers and ranges
def _not_bool(v: Any) -> Any:
    if isinstance(v, bool):
        raise PydanticCustomError("bool_number", "expected a number, not a boolean")
    return v


def _not_nan(v: Any) -> Any:
    if isinstance(v, float) and math.isnan(v):
        raise PydanticCustomError("finite_number", "must be a number, not NaN", {})
    return v


def Real(ge: float | None = None, le: float | None = None, *, gt: float | None = None,
         allow_inf: bool = False) -> Any:
    """A float that is not a boolean, finite (unless ``allow_inf``) and within the bounds."""
    checks = [BeforeValidator(_not_bool)] + ([BeforeValidator(_not_nan)] if allow_inf else [])
    return Annotated[float, Field(ge=ge, le=le, gt=gt, allow_inf_nan=allow_inf), *checks]


Count = Annotated[int, BeforeValidator(_not_bool)]

#: physical ranges (SI). Sizes run from a micrometre to 10 m; see the README's schema table.
RANGE_SIZE = (1e-6, 10.0)  # m: radius, side, length, width, vertex and point coordinates, standoff
RANGE_MASS = (1e-6, 1e4)  # kg: object and (finite) striker mass
RANGE_INERTIA_RATIO = (0.01, 100.0)  # object inertia / the uniform lamina's about the COM
RANGE_HEIGHT = (0.0, 10.0)  # m
RANGE_MU = (1e-3, 10.0)  # object-table friction
RANGE_STRIKER_MU = (0.0, 10.0)  # striker-object friction (0: frictionless)
RANGE_TORQUE_SCALE = (0.1, 10.0)  # the paper's 1.0, 2.17, 3.64 sit inside
RANGE_G = (0.1, 100.0)  # m/s^2
RANGE_SPEED = (0.0, 100.0)  # m/s, striker speeds (max may be .inf: no limit)
RANGE_RESOLUTION = (1e-6, 1.0)  # m, device position grid
RANGE_HEADING_RESOLUTION = (1e-6, math.pi)  # rad
RING_MAX_FRACTION = 0.99  # inner_radius / radius: thinner rims are point supports
MAX_POINTS = 1000  # support points, polygon vertices

Size = Real(*RANGE_SIZE)
Coordinate = Real(-RANGE_SIZE[1], RANGE_SIZE[1])
Point2 = tuple[Coordinate, Coordinate]


def _numeric(annotation: Any) -> bool:
    """Whether a field of this type holds a number (``float``, ``int``, optionally ``None``), not a boolean."""
    if annotation in (float, int):
        return True
    union = getattr(annotation, "__origin__", None) is Union or type(annotation).__name__ == "UnionType"
    args = getattr(annotation, "__args__", ())
    return union and all(a in (float, int, type(None)) for a in args) and any(a in (float, int) for a in args)


class Block(BaseModel):
    """A YAML block: strict keys (an unknown one is named, with a did-you-mean), immutable, and
    booleans are not numbers in any numeric field (``max_taps: true`` is an error, not 1)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            for key, value in data.items():
                if key not in cls.model_fields:
                    raise PydanticCustomError("unknown_key", "unknown key",
                                              {"key": str(key), "hint": did_you_mean(key, cls.model_fields)})
                if isinstance(value, bool) and _numeric(cls.model_fields[key].annotation):
                    raise PydanticCustomError("bool_field", "expected a number, not a boolean", {"key": str(key)})
        return data


def dataclass_block(cls: type) -> Any:
    """A frozen stdlib dataclass ``cls`` (its fields ``Annotated`` with ``Field`` bounds) as a YAML
    block: the keys and numbers are as strict as a :class:`Block`'s, with the same one-line errors,
    and what comes out is an instance of ``cls`` itself (one type for the file and the code)."""
    hints = typing.get_type_hints(cls, include_extras=True)

    def check(data: Any) -> Any:
        if isinstance(data, cls):
            return data
        if not isinstance(data, dict):
            raise PydanticCustomError("model_type", "Input should be a valid dictionary or instance of {name}",
                                      {"name": cls.__name__})
        for key, value in data.items():
            if key not in hints:
                raise PydanticCustomError("unknown_key", "unknown key",
                                          {"key": str(key), "hint": did_you_mean(key, hints)})
            hint = hints[key]
            if typing.get_origin(hint) is Annotated:
                hint = typing.get_args(hint)[0]
            if isinstance(value, bool) and _numeric(hint):
                raise PydanticCustomError("bool_field", "expected a number, not a boolean", {"key": str(key)})
        return data

    return Annotated[cls, BeforeValidator(check)]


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


# --------------------------------------------------------------------------- loading
_TAGS = {"object": {"disk", "square", "rectangle", "polygon"}, "support": {"uniform", "ring", "points"}}


_RANGE_WORDS = {"greater_than_equal": "must be at least", "greater_than": "must be greater than",
                "less_than_equal": "must be at most", "less_than": "must be less than"}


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
    if kind == "value_error":
        msg = msg.removeprefix("Value error, ")
    if kind == "missing":
        msg = "missing"
    elif kind == "unknown_key":
        ctx = e.get("ctx", {})
        path = f"{path}.{ctx['key']}" if path else ctx["key"]
        msg = f"unknown key{ctx.get('hint', '')}"
    elif kind == "bool_field":
        key = e.get("ctx", {})["key"]
        path = f"{path}.{key}" if path else key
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
    elif kind == "finite_number":
        msg = f"must be a finite number (got {e['input']!r})"
    elif kind in _RANGE_WORDS:
        ctx = e.get("ctx", {})
        bound = next((v for v in ctx.values() if isinstance(v, (int, float))), None)
        msg = f"{_RANGE_WORDS[kind]} {bound:g} (got {e['input']!r})" if bound is not None else msg
    elif "input" in e and kind not in ("model_type", "dict_type"):
        msg = f"{msg} (got {e['input']!r})"
    return f"{where}: {path}: {msg}" if path else f"{where}: {msg}"


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing a key given twice in one mapping (the first would be lost)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: set = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    dup = key in seen
                    seen.add(key)
                except TypeError:  # an unhashable key: the base class says so
                    continue
                if dup:
                    raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}",
                                                            key_node.start_mark)
        return super().construct_mapping(node, deep=deep)


def _os_reason(e: BaseException) -> str:
    return getattr(e, "strerror", None) or str(e) or e.__class__.__name__


def read_yaml(path: str | Path) -> dict:
    """Read a YAML mapping from a regular file of sane size; ConfigError (one line naming the file)
    for a missing or unreadable file, a FIFO, device or directory, bad syntax, a duplicate key,
    nesting deeper than :data:`MAX_DEPTH`, or a document that is not a mapping.

    The top-level keys are not checked here (see :func:`read_problem` and :func:`check_keys`).
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such file") from None
    except (OSError, ValueError) as e:  # a symlink loop, a name too long, a path under a file, a NUL
        raise ConfigError(f"{p}: cannot read ({_os_reason(e)})") from None
    if stat.S_ISDIR(st.st_mode):
        raise ConfigError(f"{p}: is a directory, not a YAML file")
    if not stat.S_ISREG(st.st_mode):
        raise ConfigError(f"{p}: not a regular file (a FIFO, socket or device); give a YAML file")
    if st.st_size > MAX_FILE_BYTES:
        raise ConfigError(f"{p}: too large for a problem file ({st.st_size} bytes; at most {MAX_FILE_BYTES})")
    try:
        with open(p, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise ConfigError(f"{p}: cannot read ({_os_reason(e)})") from None
    if len(data) > MAX_FILE_BYTES:
        raise ConfigError(f"{p}: too large for a problem file (more than {MAX_FILE_BYTES} bytes)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(f"{p}: not UTF-8 text (bad byte at offset {e.start})") from None
    if "\x00" in text:
        raise ConfigError(f"{p}: line {text[:text.index(chr(0))].count(chr(10)) + 1}: contains a NUL byte; "
                          "not a text file")
    try:
        doc = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        line = f" line {mark.line + 1}:" if mark else ""
        why = " ".join(str(getattr(e, "problem", None) or e).split())
        raise ConfigError(f"{p}:{line} invalid YAML ({why})") from None
    except RecursionError:
        raise ConfigError(f"{p}: nested too deeply (at most {MAX_DEPTH} levels)") from None
    _check_shape(doc, p)
    if not isinstance(doc, dict):
        raise ConfigError(f"{p}: expected a mapping with object: and surface: blocks")
    return doc


def _check_shape(doc: Any, p: Path, max_nodes: int = 200_000) -> None:
    """Refuse nesting deeper than MAX_DEPTH and alias expansions of more than ``max_nodes`` nodes
    (a recursive or exponential alias structure); each node is visited once."""
    depth: dict[int, int] = {}
    size: dict[int, int] = {}
    stack: list[tuple[Any, bool]] = [(doc, False)]
    on_path: set[int] = set()
    while stack:
        node, done = stack.pop()
        if not isinstance(node, (dict, list)):
            continue
        key = id(node)
        kids = [v for kv in node.items() for v in kv] if isinstance(node, dict) else node
        if done:
            on_path.discard(key)
            sub = [c for c in kids if isinstance(c, (dict, list))]
            depth[key] = 1 + max((depth[id(c)] for c in sub), default=0)
            size[key] = 1 + len(kids) + sum(size[id(c)] for c in sub)
            if depth[key] > MAX_DEPTH:
                raise ConfigError(f"{p}: nested too deeply (more than {MAX_DEPTH} levels)")
            if size[key] > max_nodes:
                raise ConfigError(f"{p}: too large once its aliases are expanded (more than {max_nodes} values)")
            continue
        if key in depth:
            continue
        if key in on_path:
            raise ConfigError(f"{p}: a YAML alias refers to itself (a recursive structure)")
        if len(on_path) >= MAX_DEPTH:
            raise ConfigError(f"{p}: nested too deeply (more than {MAX_DEPTH} levels)")
        on_path.add(key)
        stack.append((node, True))
        stack.extend((c, False) for c in kids if isinstance(c, (dict, list)) and id(c) not in depth)


def read_problem(path: str | Path) -> dict:
    """:func:`read_yaml`, then the top-level keys checked against :data:`DOCUMENT_KEYS`."""
    doc = read_yaml(path)
    check_keys(doc, str(path))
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


def _slider(doc: _SliderFile, where: str) -> Slider:
    body = build_body(doc.object, where)
    s = doc.surface
    return Slider(body, s.mu, s.torque_scale, s.g)


def load_slider(path: str | Path) -> Slider:
    """The slider described by the ``object:`` and ``surface:`` blocks of a YAML file."""
    doc = read_problem(path)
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
    doc = validate(_TapFile, read_problem(path), str(path))
    return _slider(doc, str(path)), build_device(doc.striker)
