"""What every ``taptraj experiment KIND`` shares: the report folder (``--out``), the command line
the report names, a progress bar, and the run's tail (compute, write the folder, log the Rerun
recording, print what was written). :mod:`taptraj.cli.experiment` and :mod:`taptraj.cli.adapt`
both use it; it imports neither."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from taptraj.cli.common import claim_folder, open_recording, recording_note


def out_dir(args) -> Path:
    """The report folder, checked (new or empty, in a directory that takes new files) before any work."""
    out = args.out if args.out is not None else Path(f"{args.experiment}_{Path(args.file).stem}")
    return claim_folder(out, "--out", args.force, inputs=(args.file,))


def command_line(args) -> str:
    """The command as typed (for the report's "Reproduce"), or empty when not run as ``taptraj experiment``."""
    return "taptraj " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:2] == ["experiment"] else ""


class ProgressBar:
    """A tqdm progress bar on stderr (hidden when stderr is not a terminal)."""

    def __init__(self, desc: str):
        from tqdm import tqdm

        self.bar = tqdm(total=1, desc=desc, file=sys.stderr, disable=None, leave=False, unit="trial")

    def __call__(self, done: int, total: int) -> None:
        if self.bar.total != total:
            self.bar.total = total
        self.bar.n = done
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()


def run_reported(args: argparse.Namespace, out: Path, name: str, compute, write, log):
    """``compute(progress)`` with a progress bar, its report folder ``write(result, out, command)``
    and (with ``--rrd``) ``log(recording, result)``, inside the run's recording. Returns
    ``(result, written paths)``."""
    with open_recording(args, f"experiment {name}") as rec:
        bar = ProgressBar(name)
        try:
            result = compute(bar)
        finally:
            bar.close()
        written = write(result, out, command_line(args))
        if rec is not None:
            log(rec, result)
    return result, written


def print_written(args: argparse.Namespace, written) -> int:
    """Print the files written and the recording's line; the command's exit code (0)."""
    print(f"wrote        {', '.join(str(p) for p in written)}")
    if recording_note(args):
        print(recording_note(args))
    return 0
