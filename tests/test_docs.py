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


def test_the_site_builds_strictly(tmp_path):
    pytest.importorskip("mkdocs")
    run = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
                         cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    assert (tmp_path / "site" / "api" / "index.html").exists()
