"""A Rerun recording of one taptraj run: saved to an .rrd file, streamed to a viewer, or both.

Each :class:`Recording` owns its own ``rerun.RecordingStream`` (never the global one), so a
process, or a test, can hold several. It is a :class:`~taptraj.viz.log.Logger`: log with its
methods, then :meth:`Recording.close` (or leave the ``with`` block), which writes the default
layout (:func:`~taptraj.viz.blueprint.default_blueprint`) framed on what was logged and
finishes the file. Open a saved file with ``rerun PATH``.
"""

from __future__ import annotations

import os
import shutil
import sys
from collections.abc import Callable
from pathlib import Path

import rerun as rr

from taptraj.viz.blueprint import default_blueprint
from taptraj.viz.log import DEFAULT_RATE_HZ, Logger

APPLICATION_ID = "taptraj"
VIEWER_PORT = 9876
#: seconds to wait for a viewer to take the last data before giving up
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
        Recording name shown in the viewer, e.g. ``"slide"`` (shown as ``taptraj slide``).
    save : str or Path, optional
        .rrd file to write (created or replaced; callers check for overwrites).
    spawn : bool
        Open the Rerun viewer and stream to it. Where it cannot be opened (no display, no
        viewer executable, the viewer fails) ``on_warning`` is called once and the run goes
        on, still saving to ``save``.
    rate_hz : float
        Sampling rate (Hz) of slides on the ``time`` timeline.
    on_warning : callable, optional
        Called with a one-line message when the viewer cannot be used; default: print it to
        stderr.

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
        self._warn = on_warning or (lambda message: print(f"taptraj: warning: {message}", file=sys.stderr))
        self._closed = False
        stream = rr.RecordingStream(APPLICATION_ID)
        sinks = []
        if self.path is not None:
            sinks.append(rr.FileSink(str(self.path)))
        self.viewer = spawn and self._spawn_viewer(stream)
        if self.viewer:
            sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy"))
        if sinks:
            stream.set_sinks(*sinks)
        else:
            stream.memory_recording()  # nowhere to go: keep the (small) data in memory and drop it on close
        stream.send_recording_name(f"taptraj {name}")
        super().__init__(stream, rate_hz=rate_hz)

    def _spawn_viewer(self, stream: rr.RecordingStream) -> bool:
        reason = viewer_unavailable()
        if reason is None:
            try:
                rr.spawn(port=VIEWER_PORT, connect=False, executable_path=_viewer_executable(), recording=stream)
                return True
            except Exception as e:  # the viewer's own failure modes are many; none should stop a run
                reason = f"the viewer did not start ({type(e).__name__}: {e})"
        saved = f"; the recording is saved to {self.path} (open it with `rerun {self.path}`)" if self.path else ""
        self._warn(f"--spawn: {reason}; not opening the viewer{saved}")
        return False

    def close(self) -> None:
        """Write the default layout, flush, and finish the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            self.stream.send_blueprint(default_blueprint(self.world, self.cspace, self.cspace_scale), make_active=True, make_default=True)
            self.stream.flush(timeout_sec=FLUSH_TIMEOUT if self.viewer else 1e38)
        except RuntimeError as e:
            self._warn(f"--spawn: the viewer did not take the recording ({e})")
        finally:
            self.stream.disconnect()

    def __enter__(self) -> "Recording":
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        self.close()
        if exc_type is not None and self.path is not None:
            self.path.unlink(missing_ok=True)  # a run that failed leaves no half recording behind
        return False


def _viewer_executable() -> str | None:
    """The ``rerun`` executable: on PATH, or beside this Python (a venv that is not activated)."""
    found = shutil.which("rerun")
    if found:
        return found
    beside = Path(sys.executable).with_name("rerun")
    return str(beside) if beside.exists() else None
