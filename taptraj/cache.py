"""The disk cache: arrays that are costly to build (slide tables, tap fans), kept between processes.

Where. ``$TAPTRAJ_CACHE_DIR`` if set, else the platform's user cache folder: ``$XDG_CACHE_HOME/taptraj``
(default ``~/.cache/taptraj``) on Linux, ``~/Library/Caches/taptraj`` on macOS,
``%LOCALAPPDATA%\\taptraj\\Cache`` on Windows. ``TAPTRAJ_CACHE_DIR=off`` turns the cache off.

What. One ``.npz`` file per entry, named by the SHA-256 of its key: the kind of value, the value
key of what it was built for (:func:`~taptraj.model.slider.value_key` of the slider, the device,
the settings) and a digest of the source code that builds it, so an edited model never reads an
old entry.

Trust. An entry that cannot be read (truncated, corrupt: zip CRC errors included), holds another
key (its full SHA-256 is stored inside) or lacks an array is a miss: the value is rebuilt and the entry replaced, never trusted. Writes
go to a temporary file in the folder, then ``os.replace``: atomic, so concurrent writers of one
entry each leave a whole file and readers never see half of one. A cache that cannot be written
(read-only, full disk) is skipped silently: it only saves time.

``taptraj cache info`` and ``taptraj cache clear`` show and empty it (:func:`info`, :func:`clear`).
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

#: bump when the layout of entries changes (old entries are then misses)
FORMAT = 1
_SUFFIX = ".npz"
_ROOT = Path(__file__).resolve().parent


def cache_dir() -> Path | None:
    """The cache folder (not created here), or None if ``TAPTRAJ_CACHE_DIR=off``."""
    env = os.environ.get("TAPTRAJ_CACHE_DIR")
    if env:
        return None if env.strip().lower() == "off" else Path(env).expanduser()
    home = Path.home()
    if sys.platform == "win32":
        return Path(os.environ.get("LOCALAPPDATA", home / "AppData" / "Local")) / "taptraj" / "Cache"
    if sys.platform == "darwin":
        return home / "Library" / "Caches" / "taptraj"
    return Path(os.environ.get("XDG_CACHE_HOME") or home / ".cache") / "taptraj"


_DIGESTS: dict[tuple[str, ...], str] = {}


def code_digest(*packages: str) -> str:
    """SHA-256 of the Python sources of ``packages`` (folders or modules under ``taptraj/``, e.g.
    ``"model"``, ``"planners/tapmodel.py"``): part of every key, so edited physics rebuilds."""
    if packages not in _DIGESTS:
        h = hashlib.sha256()
        for name in packages:
            path = _ROOT / name
            for f in sorted(path.rglob("*.py")) if path.is_dir() else [path]:
                h.update(f.relative_to(_ROOT).as_posix().encode())
                h.update(f.read_bytes())
        _DIGESTS[packages] = h.hexdigest()
    return _DIGESTS[packages]


def _entry(kind: str, key_text: str) -> Path | None:
    folder = cache_dir()
    if folder is None:
        return None
    return folder / f"{kind}-{key_text[:40]}{_SUFFIX}"


def _key_text(kind: str, key) -> str:
    """The entry's SHA-256 (hex) of its format, kind and key."""
    return hashlib.sha256(f"taptraj cache {FORMAT}: {kind}: {key!r}".encode()).hexdigest()


def load(kind: str, key, names: tuple[str, ...]):
    """The arrays ``names`` stored for ``(kind, key)`` as a dict, or None (missing, unreadable,
    another key, an array missing)."""
    import numpy as np

    text = _key_text(kind, key)
    path = _entry(kind, text)
    if path is None or not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["_key"]) != text:
                return None
            return {n: z[n] for n in names}  # reading each array checks its CRC
    except Exception:  # noqa: BLE001 - whatever is wrong with an entry, it is a miss, never trusted
        return None


def store(kind: str, key, arrays: dict) -> None:
    """Write ``arrays`` (name -> numpy array) for ``(kind, key)`` atomically; skipped on any OSError."""
    import numpy as np

    text = _key_text(kind, key)
    path = _entry(kind, text)
    if path is None:
        return
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, prefix=".tmp-", suffix=_SUFFIX, delete=False) as fh:
            tmp = fh.name
            np.savez(fh, _key=np.array(text), **arrays)
        os.replace(tmp, path)
        tmp = None
    except OSError:
        pass
    finally:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)


def cached(kind: str, key, names: tuple[str, ...], build: Callable[[], dict]) -> dict:
    """The arrays stored for ``(kind, key)``, or ``build()``'s (then stored)."""
    arrays = load(kind, key, names)
    if arrays is None:
        arrays = build()
        store(kind, key, arrays)
    return arrays


@dataclass(frozen=True)
class CacheInfo:
    """What the cache holds: its ``folder`` (None if off), ``entries`` by kind and ``bytes`` in all."""

    folder: Path | None
    entries: dict[str, int]
    bytes: int

    def to_dict(self) -> dict:
        return {"folder": None if self.folder is None else str(self.folder), "entries": self.entries,
                "bytes": self.bytes}


def _files() -> list[Path]:
    folder = cache_dir()
    if folder is None or not folder.is_dir():
        return []
    return [f for f in folder.iterdir() if f.suffix == _SUFFIX and f.is_file()]


def info() -> CacheInfo:
    """The cache's folder, its entries by kind and their size."""
    entries: dict[str, int] = {}
    size = 0
    for f in _files():
        if f.name.startswith(".tmp-"):
            continue
        kind = f.name.rsplit("-", 1)[0]
        entries[kind] = entries.get(kind, 0) + 1
        size += f.stat().st_size
    return CacheInfo(cache_dir(), dict(sorted(entries.items())), size)


def clear() -> int:
    """Delete every entry (and stray temporary files); the number of entries deleted."""
    removed = 0
    for f in _files():
        try:
            f.unlink()
        except FileNotFoundError:  # another process removed or replaced it first
            continue
        removed += not f.name.startswith(".tmp-")
    return removed
