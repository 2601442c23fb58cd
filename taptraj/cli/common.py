"""Shared pieces of the subcommands: typed argument converters, output helpers, recording flags."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterator
from contextlib import contextmanager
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


def add_recording_flags(parser: argparse.ArgumentParser, *, force: bool = True) -> None:
    """``--rrd PATH`` and ``--spawn`` (and ``--force`` unless the command has its own)."""
    parser.add_argument("--rrd", type=new_file, metavar="PATH",
                        help="save a Rerun recording of the run (open it with `rerun PATH`)")
    parser.add_argument("--spawn", action="store_true", help="open the Rerun viewer and stream the run to it")
    if force:
        parser.add_argument("--force", action="store_true", help="allow --rrd to replace an existing file")


@contextmanager
def open_recording(args: argparse.Namespace, name: str, rate_hz: float | None = None) -> Iterator:
    """The run's :class:`taptraj.viz.Recording`, or None without ``--rrd``/``--spawn``.

    Use it around the computation: ``with open_recording(args, "tap") as rec: ...; if rec:
    rec.log_tap(...)``. An existing ``--rrd`` file is refused (unless ``--force``) before anything
    runs; rerun is imported only when a recording is asked for; a run that fails leaves no file;
    a viewer that cannot be opened is a one-line warning on stderr, not an error.
    """
    path = getattr(args, "rrd", None)
    if path is None and not getattr(args, "spawn", False):
        yield None
        return
    refuse_overwrite(path, getattr(args, "force", False))
    if path is not None and not path.parent.is_dir():
        raise TaptrajError(f"--rrd {path}: directory {path.parent} does not exist")
    from taptraj.viz.log import DEFAULT_RATE_HZ
    from taptraj.viz.recording import Recording

    def warn(message: str) -> None:
        print(f"taptraj {args.command}: warning: --spawn: {message}", file=sys.stderr)

    rate_hz = rate_hz or DEFAULT_RATE_HZ
    with Recording(name, save=path, spawn=args.spawn, rate_hz=rate_hz, on_warning=warn) as rec:
        yield rec


def recording_note(args: argparse.Namespace) -> str | None:
    """The line a command prints about its saved recording, or None."""
    path = getattr(args, "rrd", None)
    return None if path is None else f"recording    {path}  (open it with: rerun {path})"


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
