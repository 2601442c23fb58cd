"""The slide recording opened in the real Rerun web viewer (headless Chromium), no view blank.

Marked ``viewer`` and deselected by default (``pytest -m viewer`` runs it): it needs Playwright and
a Chromium (Debian's ``chromium-headless-shell``), and takes minutes of software rendering. Every
command's screenshot is ``python bench/bench_viewer.py``.
"""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("bench_viewer", ROOT / "bench" / "bench_viewer.py")
bench = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bench)

pytestmark = [
    pytest.mark.viewer,
    pytest.mark.skipif(importlib.util.find_spec("playwright") is None, reason="playwright is not installed"),
    pytest.mark.skipif(bench.find_browser(None) is None, reason="no Chromium on PATH"),
]


def test_the_slide_recording_has_no_blank_view_in_the_web_viewer(tmp_path):
    rrd = bench.record("slide", tmp_path)
    png = tmp_path / "slide.png"
    bench.screenshot(rrd, png, bench.find_browser(None), 30.0,
                     lambda shot: all(ok for _, _, ok in bench.check("slide", rrd, shot)), tries=6)
    rows = bench.check("slide", rrd, png)
    assert [r.kind for r, _, _ in rows] == ["3D", "3D", "TimeSeries", "TimeSeries", "TextDocument"]
    blank = [f"{r.name} ({share:.2%})" for r, share, ok in rows if not ok]
    assert not blank, f"blank in the viewer: {', '.join(blank)}"
