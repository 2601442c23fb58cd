"""A Rerun recording of one taptraj run: saved to an .rrd file, streamed to a viewer, or both.

Each :class:`Recording` owns its own ``rerun.RecordingStream`` (never the global one), so a
process, or a test, can hold several. It is a :class:`~taptraj.viz.log.Logger`: log with its
methods, then :meth:`Recording.close` (or leave the ``with`` block), which writes the layout of
the command it records (:func:`~taptraj.viz.blueprint.blueprint_for`), framed on what was logged,
and finishes the file. Open a saved file with ``rerun PATH``.
"""

from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Self

import rerun as rr

from taptraj.viz.blueprint import blueprint_for
from taptraj.viz.log import DEFAULT_RATE_HZ, Logger

APPLICATION_ID = "taptraj"
VIEWER_PORT = 9876
#: seconds to wait for a spawned viewer to listen, and for a viewer to take the last data
SPAWN_TIMEOUT = 10.0
FLUSH_TIMEOUT = 5.0


def viewer_unavailable() -> str | None:
    """Why a native viewer cannot be opened here (no display on Linux), or None if it may."""
    if sys.platform.startswith("linux") and not any(
        os.environ.get(v) for v in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")
    ):
        return "no display (DISPLAY and WAYLAND_DISPLAY are unset)"
    if _viewer_executable() is None:
        return "the `rerun` viewer executable was not found"
    return None


class Recording(Logger):
    """One run's recording, written to ``save`` and/or a spawned viewer.

    Parameters
    ----------
    name : str
        Recording name shown in the viewer, e.g. ``"slide"`` (shown as ``taptraj slide``); its
        first word picks the layout (:data:`~taptraj.viz.blueprint.BLUEPRINTS`).
    save : str or Path, optional
        .rrd file to write (created or replaced; callers check for overwrites).
    spawn : bool
        Open the Rerun viewer and stream to it. Where it cannot be opened (no display, no
        viewer executable, the viewer fails) ``on_warning`` is called once and the run goes
        on, still saving to ``save``.
    rate_hz : float
        Sampling rate (Hz) of slides on the ``time`` timeline.
    on_warning : callable, optional
        Called with a one-line message (why, and where the data went) when the viewer cannot be
        used; default: print it to stderr.

    Examples
    --------
    >>> from taptraj.config import slider_from_blocks
    >>> from taptraj.model.sliding import slide
    >>> s = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "run.rrd"
    >>> with Recording("slide", save=path) as rec:
    ...     _ = rec.log_slide(slide(s, [0.5, 0.0], 2.0))
    >>> path.stat().st_size > 0
    True
    """

    def __init__(
        self,
        name: str,
        *,
        save: str | Path | None = None,
        spawn: bool = False,
        rate_hz: float = DEFAULT_RATE_HZ,
        on_warning: Callable[[str], None] | None = None,
    ):
        self.name = name
        self.path = Path(save) if save is not None else None
        self._warn = on_warning or (
            lambda message: print(f"taptraj: warning: viewer: {message}", file=sys.stderr)
        )
        self._closed = False
        stream = rr.RecordingStream(APPLICATION_ID)
        sinks = []
        if self.path is not None:
            sinks.append(rr.FileSink(str(self.path)))
        self.viewer = spawn and self._spawn_viewer()
        if self.viewer:
            sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy"))
        if sinks:
            stream.set_sinks(*sinks)
        else:
            stream.memory_recording()  # nowhere to go: keep the (small) data in memory and drop it on close
        stream.send_recording_name(f"taptraj {name}")
        super().__init__(stream, rate_hz=rate_hz)

    def _spawn_viewer(self) -> bool:
        reason = viewer_unavailable() or _start_viewer(VIEWER_PORT)
        if reason is None:
            return True
        saved = (
            f"; the recording is saved to {self.path} (open it with `rerun {self.path}`)" if self.path else ""
        )
        self._warn(f"{reason}; not opening the viewer{saved}")
        return False

    def close(self) -> None:
        """Write the command's layout, flush, and finish the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            layout = blueprint_for(self.name, self.contents)
            self.stream.send_blueprint(layout, make_active=True, make_default=True)
            self.stream.flush(timeout_sec=FLUSH_TIMEOUT if self.viewer else 1e38)
        except RuntimeError as e:
            self._warn(f"the viewer did not take the recording ({e})")
        finally:
            self.stream.disconnect()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        self.close()
        if exc_type is not None and self.path is not None:
            self.path.unlink(missing_ok=True)  # a run that failed leaves no half recording behind
        return False


def _start_viewer(port: int) -> str | None:
    """Start a viewer listening on ``port`` (or find one there); None on success, else why not.

    The viewer runs in its own session with its output kept away from ours, so a command's
    stdout can be piped (``taptraj ... --spawn | jq``) without waiting for the viewer to close.
    """
    if _listening(port):
        return None
    # the viewer writes its log to an unlinked file of its own; we read it only if it fails
    with tempfile.TemporaryFile() as log:
        try:
            proc = subprocess.Popen(
                [_viewer_executable(), f"--port={port}"],
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=log,
                start_new_session=True,
                env={**os.environ, "RERUN_APP_ONLY": "true"},
            )
        except OSError as e:
            return f"the viewer did not start ({e})"
        deadline = time.monotonic() + SPAWN_TIMEOUT
        while time.monotonic() < deadline:
            if _listening(port):
                return None
            if proc.poll() is not None:
                return f"the viewer exited with code {proc.returncode}: {_last_line(log)}"
            time.sleep(0.05)
    return f"the viewer did not listen on port {port} within {SPAWN_TIMEOUT:g} s"


def _listening(port: int) -> bool:
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=0.2):
            return True
    except OSError:
        return False


def _last_line(log) -> str:
    """The last line the viewer wrote, without terminal colours."""
    log.seek(0)
    lines = [
        re.sub(r"\x1b\[[0-9;]*m", "", ln).strip() for ln in log.read().decode(errors="replace").splitlines()
    ]
    return next((ln for ln in reversed(lines) if ln), "no output")


def _viewer_executable() -> str | None:
    """The ``rerun`` executable: on PATH, or beside this Python (a venv that is not activated)."""
    found = shutil.which("rerun")
    if found:
        return found
    beside = Path(sys.executable).with_name("rerun")
    return str(beside) if beside.exists() else None
