"""Parsing quantities typed by users: plain numbers are SI; angles may carry ``deg`` or ``rad``."""

from __future__ import annotations

import math
import re

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_ANGLE = re.compile(rf"^\s*({_NUMBER})\s*(deg|rad|°)?\s*$")
_RATE = re.compile(rf"^\s*({_NUMBER})\s*(deg/s|rad/s|rpm)?\s*$")


def parse_angle(text: str | float) -> float:
    """An angle in rad from ``0.1``, ``0.1rad``, ``3deg`` or ``3°``; ValueError otherwise."""
    if isinstance(text, (int, float)):
        return float(text)
    m = _ANGLE.match(text)
    if not m:
        raise ValueError(f"not an angle: {text!r} (use e.g. 0.05, 0.05rad or 3deg)")
    value = float(m.group(1))
    return math.radians(value) if m.group(2) in ("deg", "°") else value


def parse_angular_rate(text: str | float) -> float:
    """An angular velocity in rad/s from ``10``, ``10rad/s``, ``573deg/s`` or ``95rpm``."""
    if isinstance(text, (int, float)):
        return float(text)
    m = _RATE.match(text)
    if not m:
        raise ValueError(f"not an angular velocity: {text!r} (use e.g. 10, 10rad/s, 573deg/s or 95rpm)")
    value, unit = float(m.group(1)), m.group(2)
    if unit == "deg/s":
        return math.radians(value)
    if unit == "rpm":
        return value * 2 * math.pi / 60
    return value
