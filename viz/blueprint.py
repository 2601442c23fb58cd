"""The layouts (Rerun blueprints) of taptraj's recordings: one per command.

Each command's recording opens onto the views its data need (docs/rerun.md draws them):

* ``slide``, ``inverse``, ``tap``: the world view over the configuration-space view; v(t),
  omega(t) and the summary beside them; the ``time`` timeline (the slide plays).
* ``cone``: the configuration-space view (the cones and the two-tap subgoal regions) beside the
  summary; the ``tap`` timeline.
* ``solve``: as ``slide``, with the plan drawn in both planes; an optimisation planner adds a
  column with IPOPT's progress (objective, log10 infeasibilities per iteration) and each tap's
  margin. The ``time`` timeline.
* ``experiment``: one world view per planner variant (its trials in its colour), the trials in
  the configuration plane, the errors after each tap and the report; the ``tap`` timeline.
* ``diagnose``: the measured and predicted paths, the velocity profiles of every trial, the
  rest-pose residuals per trial (bars, nominal against fitted) and the report; ``time``.

What a view shows is chosen from :class:`Contents`, the record a :class:`~taptraj.viz.log.Logger`
keeps of what it logged, so that no view opens empty. Every view shows the whole of the default
timeline (the viewer may open a file with its time cursor at the start); the object is drawn at
the cursor.

Both spatial views are Rerun 3D views looking straight down on the plane z = 0: Rerun's 2D
views ignore view coordinates and draw +y downwards, which would mirror the table and turn
counter-clockwise rotations clockwise. The eye is placed from the extent of what was logged.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import rerun.blueprint as rrb

from taptraj.viz import schema

#: how much larger than the logged extent a spatial view opens (1 = tight)
MARGIN = 1.2
#: eye height over the span to show (set by eye from screenshots of the default field of view)
HEIGHT_PER_SPAN = 0.8


@dataclass
class Extent:
    """Axis-aligned bounds of what a spatial view shows, in that view's plane units."""

    lo: np.ndarray = field(default_factory=lambda: np.full(2, np.inf))
    hi: np.ndarray = field(default_factory=lambda: np.full(2, -np.inf))

    @property
    def empty(self) -> bool:
        return not np.all(np.isfinite(self.lo))

    def include(self, points, pad: float = 0.0) -> None:
        """Grow to cover ``points`` (..., 2) plus ``pad`` on every side."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        p = p[np.all(np.isfinite(p), axis=1)]
        if len(p):
            self.lo = np.minimum(self.lo, p.min(axis=0) - pad)
            self.hi = np.maximum(self.hi, p.max(axis=0) + pad)


@dataclass
class Contents:
    """What a recording holds, as far as its layout needs to know (kept by the logger).

    ``world`` (m) and ``cspace`` (m, rad) the logged extents; ``cspace_scale`` the drawing scale
    of theta (m/rad; the plane is drawn in mm, :data:`~taptraj.viz.schema.CSPACE_DRAWING_SCALE`);
    ``slides`` how many slides were logged; ``plans`` the plans (in order),
    ``ipopt`` those with IPOPT progress, ``margins`` those with per-tap margins; ``experiments``
    experiment -> planner variant -> its trials (in order); ``diagnoses`` run -> its trials.
    """

    world: Extent = field(default_factory=Extent)
    cspace: Extent = field(default_factory=Extent)
    cspace_scale: float = 1.0
    slides: int = 0
    plans: list[str] = field(default_factory=list)
    ipopt: list[str] = field(default_factory=list)
    margins: list[str] = field(default_factory=list)
    experiments: dict[str, dict[str, list[str]]] = field(default_factory=dict)
    diagnoses: dict[str, list[str]] = field(default_factory=dict)

    @staticmethod
    def note(names: list[str], name: str) -> None:
        """Append ``name`` to ``names`` unless it is there."""
        if name not in names:
            names.append(name)


# --------------------------------------------------------------------------- the layouts
def slide_blueprint(c: Contents) -> rrb.Blueprint:
    """``slide``, ``inverse``, ``tap``: the slide in both planes, v(t), omega(t), the summary."""
    return _layout(
        rrb.Horizontal(
            rrb.Vertical(_world(c, schema.TIME), _cspace(c, schema.TIME), row_shares=[3, 2]),
            rrb.Vertical(*_velocities(), _summary(), row_shares=[2, 2, 1]),
            column_shares=[3, 2],
        ),
        schema.TIME,
    )


def cone_blueprint(c: Contents) -> rrb.Blueprint:
    """``cone``: what one tap can reach, in the configuration plane, over the summary (a line or two)."""
    return _layout(
        rrb.Vertical(
            _cspace(c, schema.TAP, name="reachable cones and two-tap subgoals (x right, theta up)"),
            _summary(),
            row_shares=[6, 1],
        ),
        schema.TAP,
    )


def solve_blueprint(c: Contents) -> rrb.Blueprint:
    """``solve``: the plan and its verified taps; IPOPT's progress and the margins of NLP plans."""
    columns = [
        rrb.Vertical(_world(c, schema.TIME), _cspace(c, schema.TIME), row_shares=[3, 2]),
        rrb.Vertical(*_velocities(), _summary(), row_shares=[2, 2, 2]),
    ]
    nlp = [p for p in c.plans if p in c.ipopt or p in c.margins]
    if nlp:
        plan = nlp[0]
        views = []
        if plan in c.ipopt:  # one series a chart, named by its title (a legend would print the entity path)
            views += [
                rrb.BarChartView(origin=schema.plan_ipopt_bars(plan, q), name=f"IPOPT {title} per iteration",
                                 plot_legend=rrb.PlotLegend(visible=False))
                for q, title in (("objective", "objective"), ("log10_inf_pr", "log10 primal infeasibility"),
                                 ("log10_inf_du", "log10 dual infeasibility"))
            ]
        if plan in c.margins:
            views.append(_plot(schema.TIME, schema.plan_margin(plan), f"{plan}: margin of each tap (m)",
                               plot_legend=rrb.PlotLegend(visible=False)))
        columns.append(rrb.Vertical(*views))
    return _layout(rrb.Horizontal(*columns, column_shares=[3, 2, 2][: len(columns)]), schema.TIME)


def experiment_blueprint(c: Contents) -> rrb.Blueprint:
    """``experiment``: one world view per planner variant, the trials in (x, theta), the errors, the report."""
    if not c.experiments:  # ``experiment sensitivity`` logs one tap
        return slide_blueprint(c)
    name, variants = next(iter(c.experiments.items()))
    root = f"{schema.EXPERIMENT}/{name}"
    region = f"+ /{schema.experiment_goal_region(name)}"
    per_variant = [
        _world(c, schema.TAP, f"{v}: trials on the table", contents=[f"+ /{schema.WORLD}/{root}/{v}/**", region])
        for v in variants
    ]
    def errors(metric: str, title: str) -> rrb.TimeSeriesView:  # the legend where the errors have fallen
        return _plot(schema.TAP, root, title, plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightTop),
                     contents=[f"+ $origin/{v}/trials/{t}/{metric}" for v, trials in variants.items() for t in trials])

    trials = _cspace(c, schema.TAP, name="trials in (x along start-goal, theta up)")
    report = rrb.TextDocumentView(origin=schema.experiment_summary(name), name="report")
    # the grid holds the variants two by two, and the configuration plane when it fills the last cell
    grid, column = (per_variant + [trials], []) if len(per_variant) % 2 else (per_variant, [trials])
    return _layout(
        rrb.Horizontal(
            rrb.Grid(*grid, grid_columns=2 if len(grid) > 1 else 1),
            rrb.Vertical(
                *column,
                errors("position_error", "position error after each tap (m)"),
                errors("heading_error", "heading error after each tap (rad)"),
                report,
                row_shares=([2] if column else []) + [1.5, 1.5, 2],
            ),
            column_shares=[3, 2],
        ),
        schema.TAP,
    )


def diagnose_blueprint(c: Contents) -> rrb.Blueprint:
    """``diagnose``: paths, velocity profiles, residual bars per trial and the report."""
    if not c.diagnoses:
        return slide_blueprint(c)
    run, trials = next(iter(c.diagnoses.items()))
    profiles = f"{schema.DIAGNOSIS}/{run}/profiles"

    def profile(quantity: str, title: str) -> rrb.TimeSeriesView:
        return _plot(schema.TIME, profiles, title,
                     contents=[f"+ $origin/{t}/{w}_{quantity}" for t in trials for w in schema.DIAGNOSIS_PATHS])

    residuals = f"{schema.DIAGNOSIS}/{run}/residuals"
    bars = [
        rrb.BarChartView(  # the title says the colours: a legend would print the entity paths over the bars
            origin=residuals,
            contents=[f"+ $origin/{w}_{part}" for w in ("nominal", "fitted")],
            name=f"{part}: nominal blue, fitted red",
            plot_legend=rrb.PlotLegend(visible=False),
        )
        for part in ("translation", "lateral", "rotation")
    ]
    paths = _world(c, schema.TIME, name="measured (green), nominal (blue), fitted (red) paths",
                   contents=f"+ /{schema.WORLD}/{schema.DIAGNOSIS}/**")
    return _layout(
        rrb.Horizontal(
            rrb.Vertical(paths, rrb.TextDocumentView(origin=schema.diagnosis_report(run), name="report"),
                         row_shares=[3, 2]),
            rrb.Vertical(*bars),
            rrb.Vertical(profile("speed", "speed |v| (m/s), every trial"),
                         profile("omega", "angular velocity omega (rad/s), every trial")),
            column_shares=[2, 1.7, 2],
        ),
        schema.TIME,
    )


#: each command's layout (the recording's name, first word)
BLUEPRINTS: dict[str, Callable[[Contents], rrb.Blueprint]] = {
    "slide": slide_blueprint,
    "inverse": slide_blueprint,
    "tap": slide_blueprint,
    "cone": cone_blueprint,
    "solve": solve_blueprint,
    "experiment": experiment_blueprint,
    "diagnose": diagnose_blueprint,
}


def blueprint_for(command: str, contents: Contents) -> rrb.Blueprint:
    """The layout of ``command``'s recording (its name, e.g. ``"experiment positioning"``).

    A name that is not a command (a script's own recording) gets the ``slide`` layout, or the
    ``solve`` one if a plan was logged.
    """
    word = command.split()[0] if command.split() else ""
    default = solve_blueprint if contents.plans else slide_blueprint
    return BLUEPRINTS.get(word, default)(contents)


# --------------------------------------------------------------------------- the pieces
def _layout(root, timeline: str) -> rrb.Blueprint:
    """``root`` with the side panels folded away and the time panel on ``timeline``."""
    return rrb.Blueprint(
        root,
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=timeline, state="collapsed"),
    )


def _whole(timeline: str) -> rrb.VisibleTimeRange:
    """The whole of ``timeline``: a view shows all of the run, wherever the time cursor stands (the
    viewer may open a file with the cursor at its start)."""
    return rrb.VisibleTimeRange(timeline, start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.infinite())


def _world(c: Contents, timeline: str, name: str = "world (table, from above)", **view) -> rrb.Spatial3DView:
    return rrb.Spatial3DView(origin=schema.WORLD, name=name, time_ranges=_whole(timeline), **_top_down(c.world),
                             **view)


def _cspace(c: Contents, timeline: str, name: str = "configuration space (x right, theta up)") -> rrb.Spatial3DView:
    """The (x, theta) plane; the origin at the root so that the drawing scale on ``cspace`` applies."""
    extent = None
    if not c.cspace.empty:
        k = schema.CSPACE_DRAWING_SCALE * np.array([1.0, c.cspace_scale])
        extent = Extent(c.cspace.lo * k, c.cspace.hi * k)
    return rrb.Spatial3DView(
        origin=schema.ROOT, contents=f"+ /{schema.CSPACE}/**", name=name, time_ranges=_whole(timeline),
        **_top_down(extent, grid=False),
    )


def _plot(timeline: str, origin: str, name: str, **view) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(origin=origin, name=name, time_ranges=_whole(timeline), **view)


def _velocities() -> list[rrb.TimeSeriesView]:
    return [
        _plot(schema.TIME, schema.SERIES_V, "speed |v| (m/s)"),
        _plot(schema.TIME, schema.SERIES_OMEGA, "angular velocity omega (rad/s)"),
    ]


def _summary() -> rrb.TextDocumentView:
    return rrb.TextDocumentView(origin=schema.RESULTS_SUMMARY, name="summary")


def _top_down(extent: Extent | None, grid: bool = True) -> dict:
    """Eye straight above the centre of ``extent`` (y up on screen), and a grid to match."""
    if extent is None or extent.empty:
        return {}
    centre = (extent.lo + extent.hi) / 2
    span = max(float(np.max(extent.hi - extent.lo)), 1e-3) * MARGIN
    height = HEIGHT_PER_SPAN * span
    eye = rrb.EyeControls3D(
        position=[centre[0], centre[1], height],
        look_target=[centre[0], centre[1], 0.0],
        eye_up=[0.0, 1.0, 0.0],
    )
    line_grid = (
        rrb.LineGrid3D(visible=True, spacing=_grid_spacing(span)) if grid else rrb.LineGrid3D(visible=False)
    )
    return {"eye_controls": eye, "line_grid": line_grid}


def _grid_spacing(span: float) -> float:
    """A round spacing (1, 2 or 5 times a power of ten) giving about ten lines across ``span``."""
    raw = span / 10
    power = 10 ** math.floor(math.log10(raw))
    return next(m * power for m in (1, 2, 5, 10) if m * power >= raw)
