"""The documentation's examples run as written: every `taptraj ...` command line and every Python block of
README.md and of the pages in docs/ (a command that stands on several pages runs once)."""

import re
import shlex
from pathlib import Path

import pytest

from taptraj.cli import main

from documentation import PAGES

ROOT = Path(__file__).resolve().parents[1]


def _blocks(lang: str) -> list[str]:
    return [b for p in PAGES for b in re.findall(rf"```{lang}\n(.*?)```", p.read_text(), flags=re.S)]


def _commands() -> list[str]:
    out = []
    for block in _blocks("bash"):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            for part in line.split("&&"):
                part = part.strip()
                if part.startswith("taptraj ") and part not in out:
                    out.append(part)
    return out


def test_the_readme_has_examples():
    assert len(_commands()) >= 6 and _blocks("python")


@pytest.mark.parametrize("line", _commands())
def test_readme_command_runs(line, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # outputs (csv, png, rrd) land here, never in the checkout
    args = [str(ROOT / a) if a.startswith("problems/") else a for a in shlex.split(line)[1:]]
    assert main(args) == 0, line
    capsys.readouterr()


@pytest.mark.parametrize("code", _blocks("python"))
def test_readme_python_runs(code, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    exec(compile(code, "README.md", "exec"), {})
    capsys.readouterr()
