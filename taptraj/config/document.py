"""The taptraj document: the top-level keys a file may hold, and reading YAML files safely.

:func:`read_yaml` reads only regular files of at most :data:`MAX_FILE_BYTES` (never a FIFO, a
device or a directory), refuses duplicate keys and nesting deeper than :data:`MAX_DEPTH`, and
turns every failure into one :class:`~taptraj.errors.ConfigError` line naming the file.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import yaml

from taptraj.errors import ConfigError
from taptraj.config.blocks import did_you_mean


# --------------------------------------------------------------------------- the document
#: Every top-level key a taptraj problem file may hold, and what reads it. Commands read the
#: blocks they need and ignore the others; a key not listed here is an error (with a
#: did-you-mean suggestion). A new block is one line here plus its own pydantic model.
DOCUMENT_KEYS: dict[str, str] = {
    "object": "the slider's body: ObjectSpec (taptraj.config)",
    "surface": "the support surface: SurfaceSpec (taptraj.config)",
    "striker": "the tapping device: StrikerSpec (taptraj.config)",
    "effects": "catalogue effects on top of the nominal model: EffectSpec (taptraj.config.effects)",
    "start": "planning: the object's start pose (taptraj.problem)",
    "goal": "planning: the goal pose (taptraj.problem)",
    "tolerance": "planning: how close to the goal is done (taptraj.problem)",
    "max_taps": "planning: the tap budget (taptraj.problem)",
    "error_model": "planning: the model of a tap's error (taptraj.problem)",
    "planner": "planning: which planner and its settings (taptraj.problem)",
    "plant": "experiments: the simulated world that executes taps (taptraj.experiments.plant)",
    "camera": "experiments: the simulated camera that observes poses (taptraj.experiments.camera)",
}

#: input files larger than this (bytes) are refused: problem files are a few hundred bytes
MAX_FILE_BYTES = 1 << 20
#: YAML nesting deeper than this is refused (the schema needs 4 levels)
MAX_DEPTH = 32


def check_keys(doc: dict, where: str, known: Iterable[str] = DOCUMENT_KEYS, what: str = "top-level key") -> None:
    """ConfigError ``where: key: unknown top-level key (did you mean ...?)`` for the first key
    of ``doc`` not in ``known`` (the document registry by default; pass another key set for
    another kind of file, e.g. an experiment's)."""
    known = list(known)
    for key in doc:
        if key not in known:
            raise ConfigError(f"{where}: {key}: unknown {what}{did_you_mean(key, known)}")


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing a key given twice in one mapping (the first would be lost)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: set = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    dup = key in seen
                    seen.add(key)
                except TypeError:  # an unhashable key: the base class says so
                    continue
                if dup:
                    raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}",
                                                            key_node.start_mark)
        return super().construct_mapping(node, deep=deep)


def _os_reason(e: BaseException) -> str:
    return getattr(e, "strerror", None) or str(e) or e.__class__.__name__


def read_yaml(path: str | Path) -> dict:
    """Read a YAML mapping from a regular file of sane size; ConfigError (one line naming the file)
    for a missing or unreadable file, a FIFO, device or directory, bad syntax, a duplicate key,
    nesting deeper than :data:`MAX_DEPTH`, or a document that is not a mapping.

    The top-level keys are not checked here (see :func:`read_problem` and :func:`check_keys`).
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such file") from None
    except (OSError, ValueError) as e:  # a symlink loop, a name too long, a path under a file, a NUL
        raise ConfigError(f"{p}: cannot read ({_os_reason(e)})") from None
    if stat.S_ISDIR(st.st_mode):
        raise ConfigError(f"{p}: is a directory, not a YAML file")
    if not stat.S_ISREG(st.st_mode):
        raise ConfigError(f"{p}: not a regular file (a FIFO, socket or device); give a YAML file")
    if st.st_size > MAX_FILE_BYTES:
        raise ConfigError(f"{p}: too large for a problem file ({st.st_size} bytes; at most {MAX_FILE_BYTES})")
    try:
        with open(p, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise ConfigError(f"{p}: cannot read ({_os_reason(e)})") from None
    if len(data) > MAX_FILE_BYTES:
        raise ConfigError(f"{p}: too large for a problem file (more than {MAX_FILE_BYTES} bytes)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(f"{p}: not UTF-8 text (bad byte at offset {e.start})") from None
    if "\x00" in text:
        raise ConfigError(f"{p}: line {text[:text.index(chr(0))].count(chr(10)) + 1}: contains a NUL byte; "
                          "not a text file")
    try:
        doc = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        line = f" line {mark.line + 1}:" if mark else ""
        why = " ".join(str(getattr(e, "problem", None) or e).split())
        raise ConfigError(f"{p}:{line} invalid YAML ({why})") from None
    except RecursionError:
        raise ConfigError(f"{p}: nested too deeply (at most {MAX_DEPTH} levels)") from None
    _check_shape(doc, p)
    if not isinstance(doc, dict):
        raise ConfigError(f"{p}: expected a mapping with object: and surface: blocks")
    return doc


def _check_shape(doc: Any, p: Path, max_nodes: int = 200_000) -> None:
    """Refuse nesting deeper than MAX_DEPTH and alias expansions of more than ``max_nodes`` nodes
    (a recursive or exponential alias structure); each node is visited once."""
    depth: dict[int, int] = {}
    size: dict[int, int] = {}
    stack: list[tuple[Any, bool]] = [(doc, False)]
    on_path: set[int] = set()
    while stack:
        node, done = stack.pop()
        if not isinstance(node, (dict, list)):
            continue
        key = id(node)
        kids = [v for kv in node.items() for v in kv] if isinstance(node, dict) else node
        if done:
            on_path.discard(key)
            sub = [c for c in kids if isinstance(c, (dict, list))]
            depth[key] = 1 + max((depth[id(c)] for c in sub), default=0)
            size[key] = 1 + len(kids) + sum(size[id(c)] for c in sub)
            if depth[key] > MAX_DEPTH:
                raise ConfigError(f"{p}: nested too deeply (more than {MAX_DEPTH} levels)")
            if size[key] > max_nodes:
                raise ConfigError(f"{p}: too large once its aliases are expanded (more than {max_nodes} values)")
            continue
        if key in depth:
            continue
        if key in on_path:
            raise ConfigError(f"{p}: a YAML alias refers to itself (a recursive structure)")
        if len(on_path) >= MAX_DEPTH:
            raise ConfigError(f"{p}: nested too deeply (more than {MAX_DEPTH} levels)")
        on_path.add(key)
        stack.append((node, True))
        stack.extend((c, False) for c in kids if isinstance(c, (dict, list)) and id(c) not in depth)


def read_problem(path: str | Path) -> dict:
    """:func:`read_yaml`, then the top-level keys checked against :data:`DOCUMENT_KEYS`."""
    doc = read_yaml(path)
    check_keys(doc, str(path))
    return doc
