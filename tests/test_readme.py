"""The documentation's examples run as written and print what the pages say they print.

* every `taptraj ...` command line of README.md and of the pages in docs/ runs (a command that
  stands on several pages runs once);
* a transcript (a text block whose lines start ``$ taptraj ...``, followed by what it prints)
  is run and its output compared with the page line by line (stdout and stderr, as a terminal
  shows them);
* every Python block runs, and each ``print(...)  # claim`` line prints what its claim says: the
  claim's numbers, in order, to the precision they are written with (``# about (0.054145, 0,
  1.230179), 0.2277 s``), its words among the printed ones (``# solved 4 4``), or every printed
  number below a bound (``# below 1e-6 ...``). A comment without numbers is a description.
"""

import re
import shlex
from pathlib import Path

import pytest

from taptraj.cli import main

from documentation import PAGES

ROOT = Path(__file__).resolve().parents[1]


def _blocks(lang: str) -> list[str]:
    return [b for p in PAGES for b in re.findall(rf"```{lang}\n(.*?)```", p.read_text(), flags=re.S)]


def _transcripts() -> list[tuple[str, list[str]]]:
    """(command line, the lines it prints) of every ``$ taptraj`` transcript in the pages' text blocks."""
    out = []
    for block in _blocks("text"):
        lines = block.splitlines()
        starts = [i for i, ln in enumerate(lines) if ln.startswith("$ taptraj ")]
        for k, i in enumerate(starts):
            end = starts[k + 1] if k + 1 < len(starts) else len(lines)
            out.append((lines[i][2:], lines[i + 1:end]))
    return out


def _commands() -> list[str]:
    out, shown = [], {c for c, _ in _transcripts()}  # a transcript's command runs (and is compared) there
    for block in _blocks("bash"):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            for part in line.split("&&"):
                part = part.strip()
                if part.startswith("taptraj ") and part not in out and part not in shown:
                    out.append(part)
    return out


def test_the_readme_has_examples():
    assert len(_commands()) >= 6 and _blocks("python") and len(_transcripts()) >= 2


@pytest.mark.parametrize("line", _commands())
def test_readme_command_runs(line, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # outputs (csv, png, rrd) land here, never in the checkout
    args = [str(ROOT / a) if a.startswith("problems/") else a for a in shlex.split(line)[1:]]
    assert main(args) == 0, line
    capsys.readouterr()


@pytest.mark.parametrize("line, shown", _transcripts(), ids=[c for c, _ in _transcripts()])
def test_transcripts_print_what_the_page_shows(line, shown, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)  # the pages name files relative to the checkout; transcripts write nothing
    main(shlex.split(line)[1:])
    out, err = capsys.readouterr()
    printed = [ln.rstrip() for ln in (out + err).splitlines()]
    assert printed == [ln.rstrip() for ln in shown], f"{line}: printed\n" + "\n".join(printed)


NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _claimed(claim: str, printed: str) -> str:
    """'' if ``printed`` is what ``claim`` says, else why not (see the module docstring)."""
    got = [float(x) for x in NUMBER.findall(printed)]
    if claim.startswith("below "):
        bound = float(NUMBER.findall(claim)[0])
        return "" if got and all(abs(v) < bound for v in got) else f"not all below {bound:g}: {got}"
    want = NUMBER.findall(claim)
    if len(want) != len(got):
        return f"{len(want)} numbers claimed, {len(got)} printed"
    for text, v in zip(want, got):
        digits = len(text.split(".")[1].split("e")[0]) if "." in text else 0
        if abs(float(text) - v) > 0.5 * 10.0 ** -digits * (1 + 1e-9):
            return f"claimed {text}, printed {v!r}"
    words = [w for w in re.findall(r"[A-Za-z_]+", NUMBER.sub(" ", claim)) if w not in ("about", "s", "m", "rad")]
    missing = [w for w in words if w not in printed]
    return f"words not printed: {missing}" if missing else ""


@pytest.mark.parametrize("code", _blocks("python"))
def test_readme_python_prints_what_its_comments_say(code, monkeypatch, capsys):
    import sys

    monkeypatch.chdir(ROOT)
    said: dict[int, list[str]] = {}

    def record(*args, **kwargs):  # print, remembering which line of the block printed what
        print(*args, **kwargs)
        said.setdefault(sys._getframe(1).f_lineno, []).append(" ".join(str(a) for a in args))

    exec(compile(code, "the page's block", "exec"), {"print": record})
    capsys.readouterr()
    checked = 0
    for n, line in enumerate(code.splitlines(), start=1):
        m = re.match(r"\s*print\(.*\)\s+# (.*)$", line)
        if not m or not NUMBER.search(m.group(1)):
            continue
        assert n in said, f"line {n} printed nothing: {line}"
        for text in said[n]:
            why = _claimed(m.group(1), text)
            assert not why, f"line {n}: {line.strip()}\n  printed: {text}\n  {why}"
        checked += 1
    assert checked or not any("print(" in ln and "  # " in ln for ln in code.splitlines())
