"""Output files: checked before a command runs, written atomically, all or nothing.

An option whose type is :func:`output_file` (or :func:`new_file`) yields an :class:`OutputPath`.
Before a command runs, :func:`check_outputs` checks every one of them: a file name ending in an
extension its writer knows, a directory that exists and takes new files, not a directory itself,
not the same file as another output or as an input, and not an existing file unless ``--force``
is given. Writers use :func:`atomic_output`: the data go to a temporary file beside the target,
which replaces it only when the whole command succeeds (:func:`output_transaction`, which
``main`` opens around every command), so a failed run leaves no output at all and an existing
file is untouched until then. A command that writes a folder (a report, a synthetic experiment)
checks it with :func:`claim_folder` before its work; a failed or interrupted run removes the
folder again, or what it added to an existing one.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path


from taptraj.errors import TaptrajError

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
        """Remove outputs that did not exist before the run, and what the run put into the folders
        it claimed (:func:`claim_folder`): a failed run leaves nothing behind."""
        for dest, p in self.paths.items():
            if not self.existed[dest]:
                try:
                    if p.is_file():
                        p.unlink()
                except OSError:
                    pass
        discard_folders()


# --------------------------------------------------------------------------- output folders
#: folders claimed by the running command: path -> the entries it held before (None: it did not exist)
_claimed: dict[Path, frozenset[str] | None] = {}


def _probe(folder: Path, flag: str, shown: Path) -> None:
    """TaptrajError unless files can be created in ``folder`` (read-only, /proc, a full disk)."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".taptraj.", suffix=".probe", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise TaptrajError(f"{flag} {shown}: cannot create files in {folder} ({e.strerror or e})") from None


def claim_folder(path: Path, flag: str, force: bool = False) -> Path:
    """Check an output folder before any work and claim it: new (its parent a directory that takes
    new files), or an empty directory (any directory with ``force``) that takes new files. If the
    command then fails or is interrupted, ``main`` removes the folder again (if it was new) or
    what the command added to it (:meth:`Outputs.discard_fresh`).

    Raises
    ------
    TaptrajError
        One line naming ``flag`` and the path.
    """
    path = Path(path)
    if os.path.lexists(path) and not path.is_dir():
        raise TaptrajError(f"{flag} {path}: exists and is not a folder; choose another path")
    if path.is_dir():
        try:
            entries = frozenset(os.listdir(path))
        except OSError as e:
            raise TaptrajError(f"{flag} {path}: cannot read the folder ({e.strerror or e})") from None
        if entries and not force:
            raise TaptrajError(f"{flag} {path}: exists and is not empty; refusing to overwrite (pass --force or "
                               "choose another folder)")
        _probe(path, flag, path)
        _claimed.setdefault(path, entries)
        return path
    parent = path.parent
    if not parent.is_dir():
        why = "does not exist" if not os.path.lexists(parent) else "is not a directory"
        raise TaptrajError(f"{flag} {path}: directory {parent} {why}")
    _probe(parent, flag, path)
    _claimed.setdefault(path, None)
    return path


#: files a command writes beside a checked output (a report's figures) that did not exist before it
_fresh_files: list[Path] = []


def claim_files(paths: list[Path], force: bool = False) -> None:
    """Files a writer creates directly beside a checked output (a report's figures): each must
    not exist unless ``force``; those that are new are removed again if the run fails."""
    for p in paths:
        refuse_overwrite(p, force)
    _fresh_files.extend(Path(p) for p in paths if not os.path.lexists(p))


def discard_folders() -> None:
    """Undo the claimed folders and files: remove a folder the run created, or the entries it
    added to one, and the new files beside a checked output."""
    while _fresh_files:
        try:
            _fresh_files.pop().unlink(missing_ok=True)
        except OSError:
            pass
    while _claimed:
        path, before = _claimed.popitem()
        try:
            if before is None:
                if path.is_dir() and not path.is_symlink():
                    shutil.rmtree(path, ignore_errors=True)
                continue
            for name in set(os.listdir(path)) - before:
                p = path / name
                if p.is_dir() and not p.is_symlink():
                    shutil.rmtree(p, ignore_errors=True)
                else:
                    p.unlink(missing_ok=True)
        except OSError:
            pass


def keep_folders() -> None:
    """The run succeeded: its claimed folders and files stay."""
    _claimed.clear()
    _fresh_files.clear()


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
        _probe(parent, flag, p)  # can we create files there? (a read-only directory, /proc, a full disk)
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
        from taptraj.cli.interrupts import quietly

        with quietly():  # the replacements all happen, Ctrl-C or not
            for tmp, path in _pending:
                os.replace(tmp, path)
            keep_folders()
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


