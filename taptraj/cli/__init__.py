"""The ``taptraj`` command: one entry point, a subcommand per job.

User errors (bad files, bad arguments, unreachable goals, failed solves) print one line,
``taptraj <command>: error: ...``, to stderr and exit with code 2; never a traceback.
"""

from __future__ import annotations

import argparse
import re
import sys

from taptraj.errors import TaptrajError

#: modules that add subcommands; each has ``register(subparsers)``
COMMAND_MODULES = ("taptraj.cli.slide", "taptraj.cli.tap", "taptraj.cli.solve", "taptraj.cli.diagnose",
                   "taptraj.cli.experiment")


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2), reading ``-3deg`` as a value, not an option."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse takes '-3' but not '-3deg' or '-1e-3rad' for a number; teach it units
        self._negative_number_matcher = re.compile(
            r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?(deg|rad|°|deg/s|rad/s|rpm)?$"
        )

    def error(self, message: str):  # pragma: no cover - exercised through the CLI tests
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    import importlib

    parser = _Parser(prog="taptraj", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except TaptrajError as e:
        print(f"taptraj {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"taptraj {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `taptraj ... --json | head`: the reader left, nothing to report
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
