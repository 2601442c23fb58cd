"""Typed YAML blocks: strict keys, numbers within physical ranges, and one-line errors by key path.

A :class:`Block` (a frozen pydantic model) refuses unknown keys (with a did-you-mean), booleans in
numeric fields and out-of-range values; :func:`format_validation_error` turns pydantic's report
into one line ``file.yaml: key.path: message``. The ``RANGE_*`` constants are the physical ranges
of the README's schema table.
"""

from __future__ import annotations

import difflib
import math
import typing
from collections.abc import Iterable
from typing import Annotated, Any, Union

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from taptraj.errors import ConfigError


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices`` to ``word``, or ``''``."""
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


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


def validate(model, data: Any, where: str, tags: dict[str, set[str]] | None = None):
    """``model.model_validate(data)`` with errors turned into one-line ConfigErrors (``tags``: see
    :func:`format_validation_error`)."""
    try:
        return model.model_validate(data)
    except ValidationError as e:
        raise ConfigError(format_validation_error(e, where, tags)) from None
