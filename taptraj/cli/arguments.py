"""Typed command-line arguments and the options several commands share.

Numbers. The converters (:func:`real`, :func:`angle`, :func:`angular_rate`, ...) refuse NaN,
infinities and values outside a stated range when the command line is parsed, so a bad value
is argparse's one-line error (exit code 2) before any work starts.

Shared options. :data:`SHARED_OPTIONS` holds every option more than one command takes
(``--json``, ``--rrd``, ``--spawn``, ``--force``, ``--pose``); a command names the ones it
takes, ``add_command(sub, "slide", shared=("json", "rrd", "spawn", "force", "pose"), ...)``,
and gets them from one parent parser, with the same spelling, help and checks everywhere.
A later option (``--seed``, ``--out``, ``--workers``) is one entry in the registry.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from taptraj.deadline import COMMAND_SECONDS
from taptraj.errors import TaptrajError
from taptraj.cli.files import output_file
from taptraj.units import parse_angle, parse_angular_rate

if TYPE_CHECKING:
    import numpy as np

#: command-line ranges (SI): positions and distances, angles, speeds, spins, sample rates
MAX_LENGTH = 100.0  # m: poses, moves, distances, goals
MAX_ANGLE = 1000.0  # rad: rotations and headings (about 160 turns)
MAX_SPEED = 100.0  # m/s: initial velocities
MAX_SPIN = 1e4  # rad/s: initial angular velocities
MAX_RATE = 1e5  # Hz: trajectory sampling
MAX_SAMPLES = 100_000  # rows a sampled trajectory may have (a 1 s slide at 100 kHz; ~10 s to write)


# --------------------------------------------------------------------------- numbers
def real(lo: float = -math.inf, hi: float = math.inf, unit: str = "", *, parse: Callable[[str], float] = float,
         lo_open: bool = False) -> Callable[[str], float]:
    """An argparse ``type``: a finite number in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``)."""
    def convert(text: str) -> float:
        try:
            value = parse(text)
        except ValueError as e:
            msg = str(e) if parse is not float else f"not a number: {text!r}"
            raise argparse.ArgumentTypeError(msg) from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be a finite number (got {text!r})")
        if value < lo or value > hi or (lo_open and value == lo):
            left = "(" if lo_open else "["
            raise argparse.ArgumentTypeError(f"must be in {left}{lo:g}, {hi:g}]{' ' + unit if unit else ''} "
                                             f"(got {text!r})")
        return value

    convert.__name__ = "number"  # argparse names the type in some messages
    return convert


def angle(text: str) -> float:
    """An angle (rad, or e.g. ``3deg``), finite and at most :data:`MAX_ANGLE` rad in size."""
    return _angle(text)


def angular_rate(text: str) -> float:
    """An angular velocity (rad/s, or e.g. ``300deg/s``, ``60rpm``), at most :data:`MAX_SPIN`."""
    return _rate(text)


_angle = real(-MAX_ANGLE, MAX_ANGLE, "rad", parse=parse_angle)
_rate = real(-MAX_SPIN, MAX_SPIN, "rad/s", parse=parse_angular_rate)
length = real(-MAX_LENGTH, MAX_LENGTH, "m")
speed = real(-MAX_SPEED, MAX_SPEED, "m/s")


def triple(values, what: str) -> np.ndarray:
    """Two lengths (m) and an angle (rad or with a unit), e.g. a pose or a move; TaptrajError naming ``what``."""
    import numpy as np  # here, not at the top: `taptraj --help` imports no numpy

    try:
        return np.array([length(values[0]), length(values[1]), angle(values[2])])
    except argparse.ArgumentTypeError as e:
        raise TaptrajError(f"{what}: expected two lengths (m) and an angle: {e}") from None


class PoseAction(argparse.Action):
    """``--pose X Y THETA``: two lengths (m) and an angle (rad, or e.g. ``10deg``) -> array (3,)."""

    def __call__(self, parser, namespace, values, option_string=None):
        try:
            setattr(namespace, self.dest, triple(values, option_string))
        except TaptrajError as e:
            parser.error(str(e))


# --------------------------------------------------------------------------- shared options
def _json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def _rrd(p: argparse.ArgumentParser) -> None:
    p.add_argument("--rrd", type=output_file(".rrd"), metavar="PATH",
                   help="save a Rerun recording of the run (open it with `rerun PATH`)")


def _spawn(p: argparse.ArgumentParser) -> None:
    p.add_argument("--spawn", action="store_true", help="open the Rerun viewer and stream the run to it")


def _force(p: argparse.ArgumentParser) -> None:
    p.add_argument("--force", action="store_true", help="allow the output files to replace existing files")


def _pose(p: argparse.ArgumentParser) -> None:
    p.add_argument("--pose", nargs=3, action=PoseAction, default=(0.0, 0.0, 0.0), metavar=("X", "Y", "THETA"),
                   help="the object's footprint-centre pose at the start: m, m, angle (rad, or e.g. 10deg); "
                        "default 0 0 0")


def count(lo: int, hi: int, what: str) -> Callable[[str], int]:
    """An argparse ``type``: a whole number in ``[lo, hi]``."""
    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{what} must be in [{lo}, {hi}] (got {text!r})")
        return value

    convert.__name__ = "whole number"
    return convert


MAX_WORKERS = 256


def _seed(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=count(0, 2**63 - 1, "the seed"), default=0, metavar="S",
                   help="random seed (default 0): the same seed gives the same result")


def _workers(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=count(1, MAX_WORKERS, "the number of workers"), default=1, metavar="N",
                   help="processes to run in parallel (default 1; the result does not depend on it)")


#: the longest --time-limit (s): a day
MAX_TIME_LIMIT = 86400.0


def _time_limit(p: argparse.ArgumentParser) -> None:
    p.add_argument("--time-limit", type=real(0.0, MAX_TIME_LIMIT, "s", lo_open=True), default=COMMAND_SECONDS,
                   metavar="SECONDS", help=f"give up after this much wall-clock time (default {COMMAND_SECONDS:g} s)")


#: every option shared by several commands: name -> the function that adds it to a parser
SHARED_OPTIONS: dict[str, Callable[[argparse.ArgumentParser], None]] = {
    "json": _json,
    "rrd": _rrd,
    "spawn": _spawn,
    "force": _force,
    "pose": _pose,
    "seed": _seed,
    "workers": _workers,
    "time-limit": _time_limit,
}


def shared_parser(*names: str) -> argparse.ArgumentParser:
    """A parent parser (``parents=[...]``) holding the shared options ``names``."""
    parent = argparse.ArgumentParser(add_help=False)
    for name in names:
        SHARED_OPTIONS[name](parent)
    return parent


def add_command(sub, name: str, *, shared: tuple[str, ...] = ("json", "rrd", "spawn", "force"), timed: bool = True,
                **kwargs) -> argparse.ArgumentParser:
    """``sub.add_parser(name, **kwargs)`` with the shared options ``shared`` from one parent parser,
    and ``--time-limit`` if ``timed`` (batch commands, whose every computation is bounded on its
    own and which show a progress bar, are not)."""
    return sub.add_parser(name, parents=[shared_parser(*shared, *(("time-limit",) if timed else ()))], **kwargs)


def add_recording_flags(parser: argparse.ArgumentParser, *, force: bool = True) -> None:
    """``--rrd PATH`` and ``--spawn`` (and ``--force`` unless the command has its own)."""
    _rrd(parser)
    _spawn(parser)
    if force:
        _force(parser)


