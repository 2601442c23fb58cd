"""What the planners leave behind: the summary a failed plan logs, the pieces of a subgoal region
as drawn, and cache entries that follow the code that builds them."""

import shutil
from pathlib import Path

import numpy as np
import pytest

import taptraj
from taptraj import cache
from taptraj.geometry import polygon_area
from taptraj.model.slider import clear_caches
from taptraj.plan import PlanStatus
from taptraj.planners.cspace import Region
from taptraj.planners.tapmodel import TapModel

ROOT = Path(__file__).resolve().parents[1]


class SpyLogger:
    """A logger that keeps every call: ``calls[name]`` is a list of (args, kwargs)."""

    def __init__(self):
        self.calls = {}

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        return lambda *a, **k: self.calls.setdefault(name, []).append((a, k))


@pytest.mark.parametrize("kind", ["exact", "conservative", "multitap"])
def test_an_infeasible_plan_logs_its_own_summary(kind):
    """A plan that fails logs its status, message and tap count (docs/rerun.md: the plan's results)."""
    problem = taptraj.load_problem(ROOT / "problems" / "rotation_infeasible.yaml")
    spy = SpyLogger()
    plan = taptraj.policy(problem, kind, logger=spy).plan()
    assert plan.status is PlanStatus.INFEASIBLE
    (args, _), = spy.calls["log_plan_results"]
    name, values, text = args[:3]
    assert name == kind and values["taps"] == len(plan.taps)
    assert text.startswith(f"**{kind}**: infeasible, {len(plan.taps)} tap(s)")
    assert plan.message and plan.message in text


def test_a_region_draws_each_piece_clipped_to_the_window():
    """Two pieces by hand: the triangle x, t >= 0, x + t <= 1 and the square [2, 3] x [0, 1]; a third
    piece lies outside the window and is not drawn; the square is cut by the window at x = 2.5."""
    tri = (np.array([[-1.0, 0.0], [0.0, -1.0], [1.0, 1.0]]), np.array([0.0, 0.0, 1.0]))
    sq = (np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]]), np.array([-2.0, 3.0, 0.0, 1.0]))
    far = (np.array([[-1.0, 0.0], [1.0, 0.0]]), np.array([-10.0, 11.0]))
    region = Region.of([tri, sq, far])
    drawn = region.polygons((-1.0, 2.5, -1.0, 2.0))
    assert len(drawn) == 2
    assert sorted(polygon_area(p) for p in drawn) == pytest.approx([0.5, 0.5])
    triangle, square = sorted(drawn, key=lambda p: p[:, 0].mean())
    assert {tuple(np.round(v, 12)) for v in triangle} == {(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)}
    assert {tuple(np.round(v, 12)) for v in square} == {(2.0, 0.0), (2.5, 0.0), (2.5, 1.0), (2.0, 1.0)}
    assert Region.empty().polygons((-1.0, 1.0, -1.0, 1.0)) == []


@pytest.fixture
def source_copy(tmp_path, monkeypatch):
    """taptraj's sources copied to a folder that the cache digests instead of the package."""
    copy = tmp_path / "src"
    shutil.copytree(Path(cache.__file__).parent, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(cache, "_ROOT", copy)
    monkeypatch.setattr(cache, "_DIGESTS", {})
    monkeypatch.setenv("TAPTRAJ_CACHE_DIR", str(tmp_path / "cache"))
    clear_caches()
    yield copy
    clear_caches()


def _entries(folder: Path, kind: str) -> int:
    return len(list(folder.glob(f"{kind}-*.npz")))


@pytest.mark.parametrize("edited", ["inverse/cone.py", "inverse/command.py", "inverse/impact.py",
                                    "model/impact.py", "planners/cspace.py"])
def test_an_edit_of_the_code_that_builds_a_tap_fan_builds_a_new_one(source_copy, tmp_path, monkeypatch, edited):
    """The fan's rays come from the reachable cone (inverse/cone.py), the commands placed on the
    device (inverse/command.py, inverse/impact.py), the forward impact (model/) and the fan's own
    layout (planners/cspace.py): an edit of any of them must not read the old entry."""
    problem = taptraj.load_problem(ROOT / "problems" / "paper_positioning.yaml")
    folder = tmp_path / "cache"
    TapModel(problem).fan(problem.start, 0.0)
    assert _entries(folder, "tap-fan") == 1
    with open(source_copy / edited, "a") as f:
        f.write("\n# an edit\n")
    monkeypatch.setattr(cache, "_DIGESTS", {})
    clear_caches()
    TapModel(problem).fan(problem.start, 0.0)
    assert _entries(folder, "tap-fan") == 2


@pytest.mark.parametrize("edited", ["inverse/slide_table.py", "model/slide_rates.py", "model/friction.py", "roots.py"])
def test_an_edit_of_the_code_that_builds_a_slide_table_builds_a_new_one(source_copy, tmp_path, monkeypatch, edited):
    """The table integrates the slide's rates (model/slide_rates.py) of the friction law
    (model/friction.py), finds its fixed directions by Brent (roots.py) and collocates in
    inverse/slide_table.py."""
    from taptraj.config import slider_from_blocks
    from taptraj.inverse.slide_table import SlideTable

    slider = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3, "torque_scale": 1.7})
    folder = tmp_path / "cache"
    SlideTable(slider, samples=0)
    assert _entries(folder, "slide-table") == 1
    with open(source_copy / edited, "a") as f:
        f.write("\n# an edit\n")
    monkeypatch.setattr(cache, "_DIGESTS", {})
    SlideTable(slider, samples=0)
    assert _entries(folder, "slide-table") == 2
