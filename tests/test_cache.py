"""The disk cache (taptraj.cache): entries rebuilt when corrupt, never trusted; atomic writes; info/clear."""

import json
import os
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from taptraj import cache
from taptraj.cli import main
from taptraj.config import slider_from_blocks
from taptraj.inverse.slide_table import SlideTable
from taptraj.model.slider import clear_caches
from taptraj.model.sliding import slide

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.setenv("TAPTRAJ_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def _disk(torque_scale=1.3):
    return slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3, "torque_scale": torque_scale})


def _final(table, slider):
    # the table against a direct slide (rtol 1e-10): what a trusted entry must reproduce
    p, t = table.final((0.3, 0.0), 7.0)
    r = slide(slider, (0.3, 0.0), 7.0)
    return np.max(np.abs(p - r.final_pose)), abs(t - r.stop_time)


def test_a_table_is_stored_then_read_back_equal(folder):
    s = _disk()
    built = SlideTable(s)
    (entry,) = folder.glob("slide-table-*.npz")
    mtime = entry.stat().st_mtime_ns
    read = SlideTable(s)  # from the entry, not rebuilt
    assert entry.stat().st_mtime_ns == mtime
    for name in ("phi", "X", "THETA", "T"):
        assert np.array_equal(getattr(built, name), getattr(read, name))
    assert max(_final(read, s)) < 1e-9
    # another law is another entry
    SlideTable(_disk(2.5))
    assert len(list(folder.glob("slide-table-*.npz"))) == 2


@pytest.mark.parametrize("damage", ["truncate", "garbage", "flip", "other-key", "empty"])
def test_a_corrupt_entry_is_rebuilt_not_trusted(folder, damage):
    s = _disk()
    good = SlideTable(s)
    (entry,) = folder.glob("slide-table-*.npz")
    data = entry.read_bytes()
    if damage == "truncate":
        entry.write_bytes(data[: len(data) // 2])
    elif damage == "garbage":
        entry.write_bytes(os.urandom(len(data)))
    elif damage == "flip":  # one byte of the table's values changed: the zip's CRC catches it
        with np.load(entry) as z:
            off = data.find(z["X"].tobytes()[64:96])
        assert off > 0
        entry.write_bytes(data[:off] + bytes([data[off] ^ 0x40]) + data[off + 1:])
    elif damage == "other-key":  # a whole, valid entry of another law under this name
        other = {n: np.full(3, 0.5) for n in ("phi", "X", "THETA", "T", "c_X", "c_THETA", "c_T", "psi",
                                              "c_phi_of_psi")}
        np.savez(entry, _key=np.array("0" * 64), **other)
    else:
        entry.write_bytes(b"")
    again = SlideTable(s)
    assert np.array_equal(again.X, good.X) and np.array_equal(again.T, good.T)
    assert max(_final(again, s)) < 1e-9
    with np.load(entry) as z:  # and the entry was replaced by the rebuilt table
        assert np.array_equal(z["X"], good.X)


def _build_table(folder: str) -> float:
    os.environ["TAPTRAJ_CACHE_DIR"] = folder
    clear_caches()
    t = SlideTable(_disk(1.7))
    return float(t.X[10])


def test_concurrent_writers_leave_one_whole_entry(folder):
    folder.mkdir()
    with ProcessPoolExecutor(2) as pool:
        values = list(pool.map(_build_table, [str(folder)] * 4))
    assert len(set(values)) == 1
    entries = list(folder.iterdir())
    assert len(entries) == 1 and entries[0].name.startswith("slide-table-")  # no temporary files left
    assert cache.load("slide-table", None, ("X",)) is None  # and a key never stored is a miss


def test_an_unwritable_cache_is_skipped(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("TAPTRAJ_CACHE_DIR", str(blocker / "cache"))
    assert max(_final(SlideTable(_disk()), _disk())) < 1e-9
    monkeypatch.setenv("TAPTRAJ_CACHE_DIR", "off")
    assert cache.cache_dir() is None and max(_final(SlideTable(_disk()), _disk())) < 1e-9


def test_the_default_folder_is_the_platforms_user_cache(monkeypatch, tmp_path):
    monkeypatch.delenv("TAPTRAJ_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    if sys.platform.startswith("linux"):
        assert cache.cache_dir() == tmp_path / "taptraj"


def test_cache_info_and_clear_commands(folder, capsys):
    SlideTable(_disk())
    assert main(["cache", "info", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["folder"] == str(folder) and out["entries"] == {"slide-table": 1} and out["bytes"] > 0
    assert main(["cache", "clear"]) == 0
    assert "removed 1" in capsys.readouterr().out and not list(folder.glob("*.npz"))
    assert main(["cache", "info"]) == 0
    assert "0 entries" in capsys.readouterr().out


def test_a_warm_solve_reads_the_table_and_fan_from_disk(folder):
    paper = str(ROOT / "problems" / "paper_positioning.yaml")
    env = dict(os.environ, TAPTRAJ_CACHE_DIR=str(folder))
    probe = ("import sys, taptraj.cli, taptraj.inverse.slide_table as s, taptraj.planners.tapmodel as t\n"
             "built = []\n"
             "def spy(owner, name):\n"
             "    f = getattr(owner, name)\n"
             "    setattr(owner, name, lambda *a, **k: built.append(name) or f(*a, **k))\n"
             "spy(s, '_table_arrays'); spy(t.TapModel, '_axisymmetric_fan')\n"
             "assert taptraj.cli.main(['solve', sys.argv[1], '--json']) == 0\n"
             "print('BUILT', ' '.join(built))")
    runs = [subprocess.run([sys.executable, "-c", probe, paper], capture_output=True, text=True, env=env, timeout=300)
            for _ in range(2)]
    assert all(r.returncode == 0 for r in runs), runs[0].stderr
    assert {p.name.split("-")[0] + "-" + p.name.split("-")[1] for p in folder.glob("*.npz")} == {"slide-table", "tap-fan"}
    cold, warm = (r.stdout.split("BUILT")[1].split() for r in runs)
    assert cold == ["_table_arrays", "_axisymmetric_fan"] and not warm  # the warm run built neither
    plan = [json.loads(r.stdout.split("BUILT")[0])["taps"] for r in runs]
    assert plan[0] == plan[1]  # and planned the same taps
