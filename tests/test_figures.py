"""The experiments' figures explain themselves: legends in the figure, units on the axes, integer
tap ticks, labels inside the axes (matplotlib's artists read back from a small real run)."""

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from taptraj.experiments.positioning import planner_variants, run_variants
from taptraj.experiments.precision import conjecture
from taptraj.experiments.report import conjecture_figure, taps_figure, tradeoff_figure, trials_figure
from taptraj.experiments.setup import load_setup
from taptraj.experiments.tradeoff import frontier

ROOT = Path(__file__).resolve().parents[1]
UNITS = re.compile(r"\((mm|deg|taps|count|1/mm|1/deg)\)")


@pytest.fixture(scope="module")
def result():
    """Two trials of two planners on the precision task (a device that rounds its poses)."""
    setup = load_setup(ROOT / "problems" / "precision_positioning.yaml")
    variants = [v for v in planner_variants(setup)[0] if v.label in ("exact", "conservative")]
    r = run_variants("precision", setup, variants, trials=2, seed=0)
    return replace(r, extra={"conjecture": {v.label: conjecture(setup, v.label, r.runs[v.label]) for v in variants},
                             "frontier": frontier(r.summaries)})


def texts(legend) -> list[str]:
    return [t.get_text() for t in legend.get_texts()]


def shown_axes(fig):
    return [ax for ax in fig.axes if ax.get_visible()]


def test_trials_has_its_legend_under_the_panels_and_units(result):
    fig = trials_figure(result)
    (legend,) = fig.legends
    assert texts(legend) == ["planned tap (from the observed pose)", "planned rest pose", "executed (true rest poses)",
                             "goal tolerance"]
    axes = shown_axes(fig)
    assert len(axes) == len(result.summaries)
    for ax in axes:
        assert ax.get_xlabel() == "x along the start-goal line (mm)" and ax.get_ylabel() == "heading (deg)"
        assert ax.get_legend() is None  # the one legend is the figure's, over no data
    fig.canvas.draw()
    below = legend.get_window_extent()
    assert all(below.y1 <= ax.get_window_extent().y0 for ax in axes)


def test_taps_has_integer_ticks_and_a_legend_per_planner(result):
    fig = taps_figure(result)
    (ax,) = fig.axes
    assert all(float(t).is_integer() for t in ax.get_xticks())
    assert [t.split(" (")[0] for t in texts(ax.get_legend())] == [s.label for s in result.summaries]
    assert UNITS.search(ax.get_xlabel()) and ax.get_ylabel() == "fraction of trials"


def test_conjecture_is_small_multiples_with_one_legend(result):
    fig = conjecture_figure(result)
    axes = shown_axes(fig)
    assert len(axes) == 2 * len(result.extra["conjecture"])  # a row per planner: position, heading
    assert texts(fig.legends[0]) == ["device error, per tap", "object error at the end, per trial"]
    for ax in axes:
        assert UNITS.search(ax.get_ylabel()), ax.get_ylabel()
    assert {ax.get_xlabel() for ax in axes} >= {"position error (mm)", "heading error (deg)"}


def test_tradeoff_labels_stay_inside_the_axes(result):
    fig = tradeoff_figure(result)
    (ax,) = fig.axes
    assert UNITS.search(ax.get_xlabel()) and UNITS.search(ax.get_ylabel())
    assert "frontier" in texts(ax.get_legend())
    fig.canvas.draw()
    box = ax.get_window_extent()
    labels = [c for c in ax.get_children() if type(c).__name__ == "Annotation"]
    assert labels
    for a in labels:
        e = a.get_window_extent()
        assert box.x0 <= e.x0 and e.x1 <= box.x1 and box.y0 <= e.y0 and e.y1 <= box.y1, a.get_text()
    assert np.isfinite(ax.get_xlim()).all()
