"""Shared pieces of the subcommands: typed argument converters and output helpers."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from taptraj.errors import TaptrajError
from taptraj.units import parse_angle, parse_angular_rate


def angle(text: str) -> float:
    try:
        return parse_angle(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def angular_rate(text: str) -> float:
    try:
        return parse_angular_rate(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def new_file(text: str) -> Path:
    """An output path that must not exist yet (nothing a user has is overwritten)."""
    return Path(text)


def refuse_overwrite(path: Path | None, force: bool = False) -> None:
    if path is not None and path.exists() and not force:
        raise TaptrajError(f"{path}: exists; refusing to overwrite (pass --force or choose another path)")


def emit_json(obj: dict) -> None:
    json.dump(_plain(obj), sys.stdout, indent=2)
    sys.stdout.write("\n")


def _plain(x):
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    return x


def fmt_pose(p) -> str:
    return f"x = {p[0]:+.6f} m, y = {p[1]:+.6f} m, theta = {p[2]:+.6f} rad ({np.degrees(p[2]):+.3f} deg)"
