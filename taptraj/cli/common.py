"""Shared pieces of the subcommands: the shared options, typed argument converters, output files.

Shared options. :data:`SHARED_OPTIONS` holds every option more than one command takes
(``--json``, ``--rrd``, ``--spawn``, ``--force``, ``--pose``); a command names the ones it
takes, ``add_command(sub, "slide", shared=("json", "rrd", "spawn", "force", "pose"), ...)``,
and gets them from one parent parser, with the same spelling, help and checks everywhere.
A later option (``--seed``, ``--out``, ``--workers``) is one entry in the registry.

Numbers. The converters (:func:`real`, :func:`angle`, :func:`angular_rate`, ...) refuse NaN,
infinities and values outside a stated range when the command line is parsed, so a bad value
is argparse's one-line error (exit code 2) before any work starts.

Output files. An option whose type is :func:`output_file` (or :func:`new_file`) yields an
:class:`OutputPath`. Before a command runs, :func:`check_outputs` checks every one of them:
a file name ending in an extension its writer knows, a directory that exists and takes new
files, not a directory itself, not the same file as another output or as an input, and not
an existing file unless ``--force`` is given. Writers use :func:`atomic_output`: the data go
to a temporary file beside the target, which replaces it only when the whole command succeeds
(:func:`output_transaction`, which ``main`` opens around every command), so a failed run
leaves no output at all and an existing file is untouched until then.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from taptraj.errors import TaptrajError
from taptraj.units import parse_angle, parse_angular_rate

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


# --------------------------------------------------------------------------- output files
class OutputPath(type(Path())):
    """A file a command will write: checked by :func:`check_outputs` before the command runs.

    ``suffixes`` are the file extensions its writer knows (empty: any).
    """

    suffixes: tuple[str, ...] = ()


def output_file(*suffixes: str) -> Callable[[str], OutputPath]:
    """An argparse ``type`` for an output file whose name ends in one of ``suffixes`` (e.g. ".csv")."""
    def convert(text: str) -> OutputPath:
        if not text or "\0" in text:
            raise argparse.ArgumentTypeError(f"not a file name: {text!r}")
        p = OutputPath(text)
        if suffixes and p.suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(f"{text}: expected a file name ending in {' or '.join(suffixes)}")
        p.suffixes = suffixes
        return p

    convert.__name__ = "file name"
    return convert


def new_file(text: str) -> OutputPath:
    """An output path of any extension (checked, like every :class:`OutputPath`, before the run)."""
    return output_file()(text)


@dataclass
class Outputs:
    """The output files of one run: what :func:`check_outputs` found, for cleaning up after a failure."""

    paths: dict[str, OutputPath]
    existed: dict[str, bool]

    def discard_fresh(self) -> None:
        """Remove outputs that did not exist before the run (a failed run leaves nothing behind)."""
        for dest, p in self.paths.items():
            if not self.existed[dest]:
                try:
                    if p.is_file():
                        p.unlink()
                except OSError:
                    pass


def _flag(dest: str) -> str:
    return "--" + dest.replace("_", "-")


def check_outputs(args: argparse.Namespace) -> Outputs:
    """Check every :class:`OutputPath` in ``args`` before any work starts (see the module docstring).

    Raises
    ------
    TaptrajError
        One line naming the option and the path: a missing or unwritable directory, a directory,
        an existing file without ``--force``, two outputs or an output and an input that are the
        same file.
    """
    paths = {d: v for d, v in vars(args).items() if isinstance(v, OutputPath)}
    force = bool(getattr(args, "force", False))
    seen: dict[str, str] = {}
    inputs = {os.path.realpath(v): d for d, v in vars(args).items()
              if isinstance(v, (str, Path)) and not isinstance(v, OutputPath) and d not in ("command", "run")
              and _is_file(v)}
    existed = {}
    for dest, p in paths.items():
        flag = _flag(dest)
        real_path = os.path.realpath(p)
        if real_path in seen:
            raise TaptrajError(f"{flag} {p}: the same file as {seen[real_path]}; give each output its own file")
        if real_path in inputs:
            raise TaptrajError(f"{flag} {p}: the same file as the input {inputs[real_path]!r}; choose another path")
        seen[real_path] = f"{flag} {p}"
        parent = p.parent
        if not parent.is_dir():
            why = "does not exist" if not parent.exists() else "is not a directory"
            raise TaptrajError(f"{flag} {p}: directory {parent} {why}")
        if p.is_dir():
            raise TaptrajError(f"{flag} {p}: is a directory; give a file name")
        exists = os.path.lexists(p)
        if exists and not p.is_file():
            raise TaptrajError(f"{flag} {p}: exists and is not a regular file; choose another path")
        if exists and not force:
            raise TaptrajError(f"{p}: exists; refusing to overwrite (pass --force or choose another path)")
        try:  # can we create files there? (a read-only directory, /proc, a full disk)
            fd, probe = tempfile.mkstemp(prefix=f".{p.name[:100]}.", suffix=".probe", dir=parent)
            os.close(fd)
            os.unlink(probe)
        except OSError as e:
            raise TaptrajError(f"{flag} {p}: cannot create files in {parent} ({e.strerror or e})") from None
        existed[dest] = exists
    return Outputs(paths, existed)


def _is_file(v) -> bool:
    try:
        return os.path.isfile(v)
    except (OSError, ValueError):
        return False


#: replacements (temporary file, target) waiting for the command to succeed; None outside a run
_pending: list[tuple[Path, Path]] | None = None


@contextmanager
def output_transaction() -> Iterator[None]:
    """Hold back every :func:`atomic_output` inside the block until the block succeeds: the
    outputs of a run appear together, or (if it fails anywhere) not at all."""
    global _pending
    outer, _pending = _pending, []
    try:
        yield
        for tmp, path in _pending:
            os.replace(tmp, path)
    finally:
        for tmp, _ in _pending:
            tmp.unlink(missing_ok=True)
        _pending = outer


@contextmanager
def atomic_output(path: Path) -> Iterator[Path]:
    """Write to the yielded temporary path; it replaces ``path`` only if the block succeeds (and,
    inside :func:`output_transaction`, only when the whole run does).

    The temporary file sits beside ``path`` with the same extension (writers that pick a format
    by extension pick the right one) and is removed if anything fails.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name[:100]}.", suffix=".part" + path.suffix, dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(tmp, 0o666 & ~mask)  # the permissions of a file created normally, not mkstemp's 0600
    try:
        yield tmp
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if _pending is not None:
        _pending.append((tmp, path))
    else:
        os.replace(tmp, path)


def refuse_overwrite(path: Path | None, force: bool = False) -> None:
    """TaptrajError if ``path`` exists and ``force`` is not set (kept for commands that check by hand)."""
    if path is not None and path.exists() and not force:
        raise TaptrajError(f"{path}: exists; refusing to overwrite (pass --force or choose another path)")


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
    p.add_argument("--pose", nargs=3, action=PoseAction, default=np.zeros(3), metavar=("X", "Y", "THETA"),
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


#: every option shared by several commands: name -> the function that adds it to a parser
SHARED_OPTIONS: dict[str, Callable[[argparse.ArgumentParser], None]] = {
    "json": _json,
    "rrd": _rrd,
    "spawn": _spawn,
    "force": _force,
    "pose": _pose,
    "seed": _seed,
    "workers": _workers,
}


def shared_parser(*names: str) -> argparse.ArgumentParser:
    """A parent parser (``parents=[...]``) holding the shared options ``names``."""
    parent = argparse.ArgumentParser(add_help=False)
    for name in names:
        SHARED_OPTIONS[name](parent)
    return parent


def add_command(sub, name: str, *, shared: tuple[str, ...] = ("json", "rrd", "spawn", "force"),
                **kwargs) -> argparse.ArgumentParser:
    """``sub.add_parser(name, **kwargs)`` with the shared options ``shared`` from one parent parser."""
    return sub.add_parser(name, parents=[shared_parser(*shared)], **kwargs)


def add_recording_flags(parser: argparse.ArgumentParser, *, force: bool = True) -> None:
    """``--rrd PATH`` and ``--spawn`` (and ``--force`` unless the command has its own)."""
    _rrd(parser)
    _spawn(parser)
    if force:
        _force(parser)


# --------------------------------------------------------------------------- recording
@contextmanager
def open_recording(args: argparse.Namespace, name: str, rate_hz: float | None = None) -> Iterator:
    """The run's :class:`taptraj.viz.Recording`, or None without ``--rrd``/``--spawn``.

    Use it around the computation: ``with open_recording(args, "tap") as rec: ...; if rec:
    rec.log_tap(...)``. The ``--rrd`` path has been checked before the run (see
    :func:`check_outputs`); rerun is imported only when a recording is asked for; the file is
    written atomically, so a run that fails leaves none; a viewer that cannot be opened is a
    one-line warning on stderr, not an error.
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

    def recording(save):
        try:
            return Recording(name, save=save, spawn=args.spawn, rate_hz=rate_hz or DEFAULT_RATE_HZ, on_warning=warn)
        except RuntimeError as e:  # rerun could not open the file sink
            raise TaptrajError(f"--rrd {path}: cannot write the recording ({e})") from None

    if path is None:
        with recording(None) as rec:
            yield rec
        return
    with atomic_output(path) as tmp, recording(tmp) as rec:
        yield rec


def recording_note(args: argparse.Namespace) -> str | None:
    """The line a command prints about its saved recording, or None."""
    path = getattr(args, "rrd", None)
    return None if path is None else f"recording    {path}  (open it with: rerun {path})"


# --------------------------------------------------------------------------- printing
def emit_json(obj: dict) -> None:
    """Print ``obj`` as JSON (numpy arrays and scalars as plain numbers); a non-finite number is an error."""
    try:
        text = json.dumps(_plain(obj), indent=2, allow_nan=False)
    except ValueError:
        raise TaptrajError(f"the result holds a non-finite number, not printed: {_first_nonfinite(obj)}") from None
    sys.stdout.write(text + "\n")


def _plain(x):
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, Path):
        return str(x)
    return x


def _first_nonfinite(x, key: str = "") -> str:
    if isinstance(x, dict):
        return next((r for k, v in x.items() if (r := _first_nonfinite(v, f"{key}.{k}" if key else str(k)))), "")
    if isinstance(x, (list, tuple, np.ndarray)):
        return next((r for i, v in enumerate(x) if (r := _first_nonfinite(v, f"{key}[{i}]"))), "")
    if isinstance(x, (float, np.floating)) and not math.isfinite(x):
        return f"{key} = {x}"
    return ""


def fmt_pose(p) -> str:
    return f"x = {p[0]:+.6f} m, y = {p[1]:+.6f} m, theta = {p[2]:+.6f} rad ({np.degrees(p[2]):+.3f} deg)"
