"""Ctrl-C: one line on stderr and exit code :data:`INTERRUPTED` (130, the shell's 128 + SIGINT),
at any instant of a command, with nothing left behind.

Two phases. While the command starts (imports, building the parser, reading the arguments,
checking the outputs) nothing has been written, so :func:`startup` installs a SIGINT handler
that prints the line and ends the process at once. :func:`running` then restores Python's
handler, so an interrupt inside the computation is a ``KeyboardInterrupt`` that unwinds through
the output transaction (temporary files and fresh output folders removed); :func:`quietly`
ignores further interrupts while that cleanup runs. Worker processes forked by the command
ignore SIGINT (the handler they inherit does nothing outside the parent): the parent alone
answers it, terminating them first.
This module imports nothing of taptraj, so :mod:`taptraj.cli` installs it before anything heavy.
"""

from __future__ import annotations

import os
import signal
import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager

#: the exit code of an interrupted command (128 + SIGINT, what shells report for Ctrl-C)
INTERRUPTED = 128 + signal.SIGINT

_name = "taptraj"


def message(name: str) -> str:
    """The one line an interrupted command prints."""
    return f"{name}: interrupted"


def _exit_now(signum, frame) -> None:  # the startup handler: nothing to clean up yet
    try:
        os.write(2, (message(_name) + "\n").encode())
    finally:
        os._exit(INTERRUPTED)


def startup(name: str = "taptraj") -> None:
    """Until :func:`running`: Ctrl-C prints :func:`message` and exits :data:`INTERRUPTED` at once."""
    global _name
    _name = name
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:  # started with Ctrl-C ignored (nohup, `&`): keep it so
        return
    try:
        signal.signal(signal.SIGINT, _exit_now)
    except ValueError:  # not the main thread (main() called from a thread): leave Python's handler
        pass


def current():
    """The SIGINT handler now (to :func:`restore` after a command run in-process)."""
    return signal.getsignal(signal.SIGINT)


def is_command() -> bool:
    """Whether this process is the ``taptraj`` command (its script or ``python -m taptraj``), not a
    program that imports taptraj.cli (a test runner keeps its own Ctrl-C)."""
    argv0 = sys.argv[0] if sys.argv else ""
    return os.path.basename(argv0) == "taptraj" or argv0.endswith(os.path.join("taptraj", "__main__.py"))


def restore(handler) -> None:
    """Put back the handler :func:`current` returned."""
    if handler is not None:
        try:
            signal.signal(signal.SIGINT, handler)
        except ValueError:
            pass


def ignore() -> None:
    """Ignore Ctrl-C from here on (the command has finished; only Python's shutdown is left)."""
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:
        pass


def set_name(name: str) -> None:
    """The command's name in the startup line, once the arguments say which it is."""
    global _name
    _name = name


_parent = os.getpid()
_received = False


def received() -> bool:
    """Whether Ctrl-C reached the running handler: an error raised while it unwinds (e.g. an
    ``ImportError`` from a C extension interrupted half-way through its import) is the interrupt."""
    return _received


def _quiet(unraisable) -> None:  # an interrupted command's unraisable exceptions: not reported
    pass


def _interrupt(signum, frame) -> None:  # the running handler
    global _received
    if os.getpid() != _parent:  # a forked worker: the parent answers Ctrl-C and stops it
        return
    _received = True
    # what unwinding may say besides the one line is noise (e.g. a source file an interrupted import
    # left open: its ResourceWarning, an error under the command's filter, "Exception ignored in")
    warnings.simplefilter("ignore")
    if is_command():
        sys.unraisablehook = _quiet
    mp = sys.modules.get("multiprocessing")
    if mp is not None:  # stop the workers first: a pool would otherwise finish its queue before unwinding
        for child in mp.active_children():
            child.terminate()
    raise KeyboardInterrupt


def running() -> None:
    """From here on Ctrl-C raises KeyboardInterrupt in this process (the command's cleanup runs);
    worker processes forked from it ignore it and are terminated by this process."""
    global _parent, _received
    _parent = os.getpid()
    _received = False
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        return
    try:
        signal.signal(signal.SIGINT, _interrupt)
    except ValueError:
        pass


@contextmanager
def quietly() -> Iterator[None]:
    """Ignore Ctrl-C inside the block (a cleanup that must finish), then restore the handler."""
    try:
        old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def report() -> int:
    """Print the interrupted line (naming the command, once known); :data:`INTERRUPTED`."""
    print(message(_name), file=sys.stderr)
    return INTERRUPTED
