"""What a command emits: JSON, printed poses, and the run's Rerun recording (``--rrd``, ``--spawn``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from taptraj.errors import TaptrajError
from taptraj.cli.files import atomic_output, refuse_overwrite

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
    from taptraj.viz.log import DEFAULT_RATE_HZ
    from taptraj.viz.recording import Recording, viewer_unavailable

    def warn(message: str) -> None:
        print(f"taptraj {args.command}: warning: --spawn: {message}", file=sys.stderr)

    if path is None and (why := viewer_unavailable()):  # no viewer and no file: no recording (one warning line)
        warn(f"{why}; not opening the viewer")
        yield None
        return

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
    import numpy as np  # here, not at the top: `taptraj --help` imports no numpy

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
    import numpy as np

    if isinstance(x, dict):
        return next((r for k, v in x.items() if (r := _first_nonfinite(v, f"{key}.{k}" if key else str(k)))), "")
    if isinstance(x, (list, tuple, np.ndarray)):
        return next((r for i, v in enumerate(x) if (r := _first_nonfinite(v, f"{key}[{i}]"))), "")
    if isinstance(x, (float, np.floating)) and not math.isfinite(x):
        return f"{key} = {x}"
    return ""


def fmt_pose(p) -> str:
    return f"x = {p[0]:+.6f} m, y = {p[1]:+.6f} m, theta = {p[2]:+.6f} rad ({math.degrees(p[2]):+.3f} deg)"
