"""``taptraj cache info`` and ``taptraj cache clear``: the disk cache of slide tables and tap fans."""

from __future__ import annotations

import argparse

from taptraj.cli.common import add_command, emit_json


def register(sub) -> None:
    p = sub.add_parser("cache", help="show or empty the disk cache of slide tables and tap fans",
                       description="The slide tables and tap fans built so far, kept between runs in the user "
                                   "cache folder ($TAPTRAJ_CACHE_DIR overrides it; 'off' turns the cache off).")
    actions = p.add_subparsers(dest="action", required=True)
    q = add_command(actions, "info", shared=("json",), timed=False, help="the cache's folder, entries and size")
    q.set_defaults(run=run_info)
    q = add_command(actions, "clear", shared=("json",), timed=False, help="delete every entry (they are rebuilt when needed)")
    q.set_defaults(run=run_clear)


def run_info(args: argparse.Namespace) -> int:
    from taptraj import cache

    info = cache.info()
    if args.json:
        emit_json(info.to_dict())
        return 0
    if info.folder is None:
        print("cache        off (TAPTRAJ_CACHE_DIR=off)")
        return 0
    n = sum(info.entries.values())
    kinds = ", ".join(f"{k}: {v}" for k, v in info.entries.items())
    print(f"cache        {info.folder}: {n} entries{f' ({kinds})' if kinds else ''}, {info.bytes / 1e6:.2f} MB")
    return 0


def run_clear(args: argparse.Namespace) -> int:
    from taptraj import cache

    removed, folder = cache.clear(), cache.cache_dir()
    if args.json:
        emit_json({"folder": None if folder is None else str(folder), "removed": removed})
    elif folder is None:
        print("cache        off (TAPTRAJ_CACHE_DIR=off): nothing to remove")
    else:
        print(f"cache        removed {removed} entries from {folder}")
    return 0
