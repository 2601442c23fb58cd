"""The documentation site builds strictly (broken links, missing pages and stale API references fail)
and the README stays a front page: short, with the two set-up commands first."""

import subprocess
import sys

import pytest

from documentation import ROOT, page


def test_the_readme_is_a_front_page():
    text = page("README.md")
    assert len(text.splitlines()) <= 80
    first = text.split("```bash\n", 1)[1].split("```", 1)[0].splitlines()
    assert first[0].startswith("pip install -e . && taptraj ")
    assert first[1] == "pip install -e '.[test]' && pytest -q -n auto"
    # .ci/run runs exactly that test command (and times it)
    ci = (ROOT / ".ci" / "run").read_text()
    assert "pip install -e '.[test]' && " in ci and "time pytest -q -n auto\n" in ci
    # ... and then builds the site strictly, with the docs extra
    tail = ci.split("time pytest -q -n auto\n", 1)[1]
    assert "pip install -e '.[docs]' && " in tail and "mkdocs build --strict" in tail


def test_the_site_builds_strictly(tmp_path):
    pytest.importorskip("mkdocs")
    run = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
                         cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    assert (tmp_path / "site" / "api" / "index.html").exists()


def test_every_picture_a_page_shows_is_in_the_repository():
    """MkDocs's strict build passes an image that is missing; this does not."""
    import re

    from documentation import PAGES

    missing = [f"{p.name}: {src}" for p in PAGES for src in re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", p.read_text())
               if not src.startswith("http") and not (p.parent / src).is_file()]
    assert re.findall(r"!\[", "".join(p.read_text() for p in PAGES)) and not missing, missing
