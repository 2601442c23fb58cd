"""The wheel holds every package and imports it (an explicit package list once dropped new
subpackages from wheels while the editable install used by CI kept working)."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def source_packages() -> set[str]:
    """Every package in the checkout, by the name it is installed under."""
    names = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "taptraj").rglob("__init__.py")}
    names |= {"taptraj.viz" + "".join("." + q for q in p.parent.relative_to(ROOT / "viz").parts)
              for p in (ROOT / "viz").rglob("__init__.py")}
    return names


def test_the_wheel_holds_and_imports_every_subpackage(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for d in ("taptraj", "viz"):
        shutil.copytree(ROOT / d, src / d, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(tmp_path / "dist"),
                            str(src)], capture_output=True, text=True, timeout=300)
    if build.returncode != 0 and "Could not find a version" in build.stderr + build.stdout:
        pytest.skip("pip cannot fetch the build backend (setuptools) here: no package index")
    assert build.returncode == 0, build.stderr[-2000:]
    wheel = next((tmp_path / "dist").glob("taptraj-*.whl"))
    files = zipfile.ZipFile(wheel).namelist()
    in_wheel = {str(Path(f).parent).replace("/", ".") for f in files if f.endswith("/__init__.py")}
    assert in_wheel == source_packages()
    assert all(f.startswith(("taptraj/", "taptraj-")) for f in files)  # nothing else (tests, bench) shipped
    # import every package from the unpacked wheel, not from the checkout (PYTHONPATH comes first)
    unpacked = tmp_path / "unpacked"
    zipfile.ZipFile(wheel).extractall(unpacked)
    code = ("import importlib, sys; root = sys.argv[1]\n"
            "for name in sys.argv[2:]:\n"
            "    m = importlib.import_module(name)\n"
            "    assert m.__file__.startswith(root), (name, m.__file__)\n"
            "print('ok')")
    run = subprocess.run([sys.executable, "-c", code, str(unpacked), *sorted(in_wheel)], capture_output=True,
                         text=True, timeout=120, cwd=tmp_path, env={"PYTHONPATH": str(unpacked), "PATH": "/usr/bin:/bin"})
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr[-2000:]
