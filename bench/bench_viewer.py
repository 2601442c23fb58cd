"""Every command's recording opened in the real Rerun web viewer, screenshotted, and checked not blank.

Run:  python bench/bench_viewer.py [--only slide,solve] [--out docs/screenshots] [--wait 30]

For each command of the tour (docs/rerun.md names them) it writes the recording with the CLI,
serves it with the viewer that rerun-sdk ships (``rerun FILE --web-viewer --bind 127.0.0.1``),
opens it in headless Chromium driven by Playwright (the system's browser, ``--browser``, no
download; software GL through SwiftShader), waits for the viewer to load and saves a screenshot.
Then it checks each view of the command's layout (:func:`taptraj.viz.blueprint_for`, laid out on
the page from the blueprint's shares) for data: in a plot or spatial view the share of coloured
pixels (saturation > 0.35, value > 0.35; the viewer's chrome and grids are grey), in a text view
the share of dark pixels (the text; an empty document shows a grey placeholder). A view under its threshold is reported BLANK and the
script exits with 1.

Needs ``pip install playwright`` and a Chromium: Debian's ``chromium-headless-shell`` (or
``chromium``). The viewer streams the file in and draws it in software: on a 2-core machine
shared with other work a shot takes minutes, so the script shoots again (``--tries``) while a
view is blank.
"""

from __future__ import annotations

import argparse
import base64
import math
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
P = "problems"  # relative to ROOT, where the commands run (the summaries name the files so)

#: each command's recording, as the tour runs it (``{rrd}`` the file, ``{out}`` a scratch folder);
#: the experiment is the documented smaller run (2 trials per planner, 40 calibration taps)
COMMANDS: dict[str, list[str]] = {
    "slide": ["slide", f"{P}/aluminium_disk.yaml", "--v0", "0.5", "0", "--omega0", "10"],
    "tap": ["tap", f"{P}/disk_tap.yaml", "--move", "0.01", "0.002", "3deg"],
    "cone": ["cone", f"{P}/disk_tap.yaml", "--goal", "0.01", "10deg"],
    "solve": ["solve", f"{P}/paper_positioning.yaml"],
    "solve_nlp": ["solve", f"{P}/paper_positioning.yaml", "--planner", "robust_nlp"],
    "experiment": ["experiment", "positioning", f"{P}/paper_positioning.yaml", "--trials", "2",
                   "--calibration-taps", "40", "--out", "{out}"],
    "diagnose": ["diagnose", f"{P}/experiments/torque_disk"],
}
#: page size (CSS px) and the viewer's chrome around the views (top bar, folded time panel)
WIDTH, HEIGHT = 1280, 800
TOP, BOTTOM = 36, 30
#: least share of data pixels in a view's inner region: plots and spatial views, text views
COLOURED_MIN, TEXT_MIN = 0.002, 0.004
BROWSERS = ("chromium-headless-shell", "chromium", "chromium-browser", "google-chrome")


@dataclass
class Region:
    """One view of a layout and where it lies on the page (px)."""

    name: str
    kind: str  # the view's class: 3D, TimeSeries, BarChart, TextDocument
    box: tuple[float, float, float, float]  # x0, y0, x1, y1


def find_browser(given: str | None) -> str | None:
    """The Chromium to drive: ``given``, or the first of :data:`BROWSERS` on PATH."""
    if given:
        return given if Path(given).exists() or shutil.which(given) else None
    return next((shutil.which(b) for b in BROWSERS if shutil.which(b)), None)


#: the CLI with its 60 s bound per command lifted (a loaded machine can take longer; the result is the same)
_CLI = "import sys, taptraj.cli as c; c.COMMAND_SECONDS = 1800.0; sys.exit(c.main(sys.argv[1:]))"


def record(command: str, folder: Path) -> Path:
    """Run ``command``'s tour line with ``--rrd``; the recording's path."""
    rrd = folder / f"{command}.rrd"
    argv = [a.format(out=folder / f"{command}_out") for a in COMMANDS[command]]
    done = subprocess.run([sys.executable, "-c", _CLI, *argv, "--rrd", str(rrd)], capture_output=True,
                          text=True, timeout=1800, check=False, cwd=ROOT)
    if done.returncode != 0:
        raise RuntimeError(f"taptraj {' '.join(argv)} failed: {done.stderr.strip()[-300:]}")
    return rrd


def contents_of(rrd: Path):
    """The :class:`~taptraj.viz.blueprint.Contents` a recording's layout was built from, read back
    from its entity paths (extents are not needed to place the views)."""
    from rerun.chunk import RrdReader

    from taptraj.viz.blueprint import Contents

    c = Contents()
    for chunk in RrdReader(rrd).stream():
        parts = chunk.entity_path.strip("/").split("/")
        if parts[:2] == ["world", "plan"] and len(parts) > 2:
            Contents.note(c.plans, parts[2])
        elif parts[0] == "plan" and len(parts) > 2 and parts[2] == "ipopt_bars":
            Contents.note(c.ipopt, parts[1])
        elif parts[0] == "plan" and len(parts) == 3 and parts[2] == "margin":
            Contents.note(c.margins, parts[1])
        elif parts[:2] == ["world", "experiment"] and len(parts) > 5 and parts[4] == "trials":
            Contents.note(c.experiments.setdefault(parts[2], {}).setdefault(parts[3], []), parts[5])
        elif parts[:2] == ["world", "diagnosis"] and len(parts) > 4:
            Contents.note(c.diagnoses.setdefault(parts[2], []), parts[4])
    return c


def regions(blueprint, width: float = WIDTH, height: float = HEIGHT) -> list[Region]:
    """Where each view of ``blueprint`` lies on a page of ``width`` x ``height`` px."""
    out: list[Region] = []

    def walk(part, x0, y0, x1, y1):
        kids = getattr(part, "contents", None)
        if not hasattr(part, "kind"):  # a view
            out.append(Region(str(part.name), part.class_identifier, (x0, y0, x1, y1)))
            return
        kind = str(part.kind).lower()
        n = len(kids)
        if "grid" in kind:
            cols = part.grid_columns or math.ceil(math.sqrt(n))
            rows = math.ceil(n / cols)
            w, h = (x1 - x0) / cols, (y1 - y0) / rows
            for i, kid in enumerate(kids):
                r, q = divmod(i, cols)
                walk(kid, x0 + q * w, y0 + r * h, x0 + (q + 1) * w, y0 + (r + 1) * h)
            return
        horizontal = "horizontal" in kind
        shares = np.asarray((part.column_shares if horizontal else part.row_shares) or [1.0] * n, dtype=float)
        edges = np.concatenate([[0.0], np.cumsum(shares) / shares.sum()])
        for kid, a, b in zip(kids, edges[:-1], edges[1:]):
            if horizontal:
                walk(kid, x0 + a * (x1 - x0), y0, x0 + b * (x1 - x0), y1)
            else:
                walk(kid, x0, y0 + a * (y1 - y0), x1, y0 + b * (y1 - y0))

    walk(blueprint.root_container, 0.0, TOP, width, height - BOTTOM)
    return out


def data_share(image: np.ndarray, region: Region) -> float:
    """The share of data pixels inside ``region`` (its title bar and a border left out)."""
    x0, y0, x1, y1 = region.box
    mx, my = 0.06 * (x1 - x0), 0.06 * (y1 - y0)
    crop = image[int(y0 + 24 + my):int(y1 - my), int(x0 + mx):int(x1 - mx), :3].astype(float) / 255
    if crop.size == 0:
        return 0.0
    hi, lo = crop.max(axis=2), crop.min(axis=2)
    if "Text" in region.kind:  # dark text on the light theme (the "(empty)" placeholder is grey)
        return float(np.mean(hi < 0.35))
    saturation = np.where(hi > 0, (hi - lo) / np.maximum(hi, 1e-9), 0.0)
    return float(np.mean((saturation > 0.35) & (hi > 0.35)))


def _viewer() -> str:
    """The viewer executable rerun-sdk ships (not the ``rerun`` script on PATH, which starts it as
    a child that would outlive the script's end)."""
    import rerun_cli

    return str(Path(rerun_cli.__file__).parent / "rerun")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def screenshot(rrd: Path, png: Path, browser: str, wait_s: float, passes, tries: int = 3) -> float:
    """Serve ``rrd`` in the web viewer, open it in headless Chromium and save ``png`` once
    ``passes(png)`` holds (a loaded machine can take minutes to stream a file into the viewer):
    after ``wait_s`` seconds, then again after each further ``wait_s``, ``tries`` shots at most.
    Returns the wall seconds it took."""
    from playwright.sync_api import sync_playwright

    grpc, web = _free_port(), _free_port()
    rerun = _viewer()
    with tempfile.TemporaryFile() as log:
        server = subprocess.Popen([rerun, str(rrd), "--web-viewer", "--bind", "127.0.0.1", "--port", str(grpc),
                                   "--web-viewer-port", str(web)], stdout=log, stderr=log,
                                  stdin=subprocess.DEVNULL, env={**os.environ, "BROWSER": "true"})
        t0 = time.perf_counter()
        try:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                try:
                    socket.create_connection(("127.0.0.1", web), timeout=0.2).close()
                    break
                except OSError:
                    if server.poll() is not None:
                        raise RuntimeError(f"the viewer exited with code {server.returncode}") from None
                    time.sleep(0.1)
            url = f"http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}%2Fproxy"
            with sync_playwright() as pw:
                b = pw.chromium.launch(executable_path=browser, args=[
                    "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"])
                try:
                    page = b.new_page(viewport={"width": WIDTH, "height": HEIGHT})
                    page.goto(url, timeout=300_000)
                    cdp = page.context.new_cdp_session(page)  # the page as drawn, without Playwright's waits
                    for attempt in range(tries):
                        page.wait_for_timeout(wait_s * 1000)
                        shot = cdp.send("Page.captureScreenshot", {"format": "png"})
                        png.write_bytes(base64.b64decode(shot["data"]))
                        if passes(png):
                            break
                        print(f"  ({png.name}: shot {attempt + 1} at {time.perf_counter() - t0:.0f} s has a blank "
                              "view; waiting longer)", flush=True)
                finally:
                    b.close()
        finally:
            server.terminate()
            server.wait(timeout=30)
    return time.perf_counter() - t0


def check(command: str, rrd: Path, png: Path) -> list[tuple[Region, float, bool]]:
    """Each view of ``command``'s layout, its data share in ``png`` and whether it passes."""
    import matplotlib.image

    from taptraj.viz.blueprint import blueprint_for

    image = (matplotlib.image.imread(png) * 255).astype(np.uint8)
    name = COMMANDS[command][0]
    rows = []
    for r in regions(blueprint_for(name, contents_of(rrd))):
        share = data_share(image, r)
        rows.append((r, share, share >= (TEXT_MIN if "Text" in r.kind else COLOURED_MIN)))
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", help=f"comma-separated commands (default all: {', '.join(COMMANDS)})")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "screenshots", help="folder for the PNGs")
    parser.add_argument("--browser", help="Chromium executable (default: found on PATH)")
    parser.add_argument("--wait", type=float, default=30.0,
                        help="seconds to let the viewer load before a shot (default 30)")
    parser.add_argument("--tries", type=int, default=3, help="shots at most while a view is blank (default 3)")
    args = parser.parse_args(argv)
    commands = args.only.split(",") if args.only else list(COMMANDS)
    unknown = [c for c in commands if c not in COMMANDS]
    if unknown:
        print(f"bench_viewer: --only: unknown command(s) {', '.join(unknown)}", file=sys.stderr)
        return 2
    browser = find_browser(args.browser)
    if browser is None:
        print("bench_viewer: no Chromium found (apt-get install chromium-headless-shell, or --browser)",
              file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    failed = 0
    print(f"{'command':<11} {'view':<58} {'kind':<13} {'data px':>8}  verdict")
    with tempfile.TemporaryDirectory() as tmp:
        for command in commands:
            c0 = time.process_time()
            rrd = record(command, Path(tmp))
            png = args.out / f"{command}.png"
            wall = screenshot(rrd, png, browser, args.wait,
                              lambda shot: all(ok for _, _, ok in check(command, rrd, shot)), args.tries)
            for r, share, ok in check(command, rrd, png):
                failed += not ok
                print(f"{command:<11} {r.name[:58]:<58} {r.kind:<13} {share:8.2%}  {'ok' if ok else 'BLANK'}")
            print(f"{command:<11} screenshot {png.relative_to(ROOT) if png.is_relative_to(ROOT) else png}: "
                  f"{wall:.0f} s wall (viewer and browser), {time.process_time() - c0:.1f} s CPU here")
    print("every view holds data" if not failed else f"{failed} view(s) BLANK")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
