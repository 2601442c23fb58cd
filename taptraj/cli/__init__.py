"""The ``taptraj`` command: one entry point, a subcommand per job.

User errors (bad files, bad arguments, unreachable goals, failed solves) print one line,
``taptraj <command>: error: ...``, to stderr and exit with code 2; never a traceback. Output
files are checked before a command starts and written atomically, so a failed run leaves none
(:mod:`taptraj.cli.common`). A command gives up after ``--time-limit`` seconds of computation
(default :data:`~taptraj.deadline.COMMAND_SECONDS`), on one line that says how to raise it (batch commands, whose every slide is bounded by its own budget and
whose progress bar shows how far they got, set ``time_limit=None``). Python and numpy warnings are errors inside a command: a
numerical failure says so on one line (exit code 2) instead of printing warnings. A bug in
taptraj itself is one line too, ``internal error`` with exit code 1 (set ``TAPTRAJ_DEBUG=1``
for the traceback). Ctrl-C, at any instant, prints one line, ``taptraj <command>: interrupted``,
and exits with code 130 (128 + SIGINT, the shells' convention), leaving no output behind
(:mod:`taptraj.cli.interrupts`).
"""

from __future__ import annotations

from taptraj.cli import interrupts

if interrupts.is_command():
    interrupts.startup()  # before anything heavy: Ctrl-C while the command starts is one line too

import argparse  # noqa: E402
import errno  # noqa: E402
import os  # noqa: E402
import re  # noqa: E402
import sys  # noqa: E402
import warnings  # noqa: E402

from taptraj.deadline import COMMAND_SECONDS, time_limit  # noqa: E402
from taptraj.errors import TaptrajError  # noqa: E402

#: modules that add subcommands; each has ``register(subparsers)``
COMMAND_MODULES = ("taptraj.cli.slide", "taptraj.cli.tap", "taptraj.cli.solve", "taptraj.cli.diagnose",
                   "taptraj.cli.experiment", "taptraj.cli.cache")


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2), reading ``-3deg`` as a value, not an option."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse takes '-3' but not '-3deg' or '-1e-3rad' for a number; teach it units
        self._negative_number_matcher = re.compile(
            r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?(deg|rad|°|deg/s|rad/s|rpm)?$"
        )

    def error(self, message: str):  # pragma: no cover - exercised through the CLI tests
        self.exit(2, f"{self.prog}: error: {one_line(message)}\n")


def one_line(text: str) -> str:
    """``text`` with its line breaks turned into spaces."""
    return " ".join(str(text).splitlines()).strip()


def build_parser() -> argparse.ArgumentParser:
    import importlib

    from taptraj import __version__

    parser = _Parser(prog="taptraj", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"taptraj {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``taptraj`` with ``argv`` (default: the command line); the exit code."""
    previous = interrupts.current()
    interrupts.set_name("taptraj")  # until the arguments say which command
    if interrupts.is_command():
        interrupts.startup()  # Ctrl-C while the command starts ends it at once (one line, 130)
    try:
        return _main(argv)
    except KeyboardInterrupt:  # main() called in-process, interrupted before the command ran: nothing written
        return interrupts.report()
    finally:
        if interrupts.is_command():
            interrupts.ignore()  # the command is over (an error reported too): Python's shutdown is left
        else:
            interrupts.restore(previous)  # main called in-process (tests): their handler again


def _main(argv: list[str] | None) -> int:
    from taptraj.cli.common import check_outputs, output_transaction

    parser = build_parser()
    args = parser.parse_args(argv)
    name = f"taptraj {args.command}"
    interrupts.set_name(name)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a warning inside a command is a numerical failure, not noise
            outputs = check_outputs(args)
            interrupts.running()  # from here Ctrl-C unwinds through the cleanup below
            try:
                # batch commands (many bounded computations, with a progress bar) set time_limit=None
                seconds = getattr(args, "time_limit", COMMAND_SECONDS)
                with output_transaction(), time_limit(seconds, "--time-limit SECONDS"):
                    code = int(args.run(args) or 0)
                    if sys.stdout is not None:
                        sys.stdout.flush()  # a result that cannot be printed fails the run (its files too)
                if interrupts.is_command():  # done, outputs whole: a later Ctrl-C (while Python shuts
                    interrupts.ignore()      # down) must not turn the exit code into -SIGINT
                return code
            except BaseException:
                with interrupts.quietly():
                    outputs.discard_fresh()
                raise
    except TaptrajError as e:
        print(f"{name}: error: {one_line(e)}", file=sys.stderr)
        return 2
    except (Warning, FloatingPointError) as w:
        print(f"{name}: error: numerical failure ({type(w).__name__}: {one_line(w)})", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return interrupts.report()
    except BrokenPipeError:  # e.g. `taptraj ... --json | head`: the reader left, nothing to report
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as e:
        if e.errno in _PATH_FAILURES and e.filename is not None:  # a path checked nowhere else: still one line
            print(f"{name}: error: {e.filename}: {e.strerror}; choose another path", file=sys.stderr)
            return 2
        if e.errno not in _WRITE_FAILURES:
            return _internal(name, e)
        print(f"{name}: error: cannot write the output ({e.strerror}); nothing written", file=sys.stderr)
        return 2
    except (MemoryError, RecursionError) as e:
        print(f"{name}: error: out of resources ({type(e).__name__})", file=sys.stderr)
        return 2
    except Exception as e:  # a bug in taptraj: still one line, but not exit code 2
        if interrupts.received():  # Ctrl-C surfaced as another error (an import cut short)
            return interrupts.report()
        return _internal(name, e)


#: errors of a write that the machine, not taptraj, causes (a full disk or quota, a device error):
#: one line, exit code 2
_WRITE_FAILURES = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS}
#: errors of a path the user gave that the system refuses to look up or open (a name too long, a loop of
#: links, no permission): one line naming the path, exit code 2
_PATH_FAILURES = {errno.ENAMETOOLONG, errno.ELOOP, errno.EACCES, errno.EPERM}


def _internal(name: str, e: Exception) -> int:
    if os.environ.get("TAPTRAJ_DEBUG"):
        raise e
    print(f"{name}: internal error: {type(e).__name__}: {one_line(e)} (please report it; "
          "TAPTRAJ_DEBUG=1 shows the traceback)", file=sys.stderr)
    return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
