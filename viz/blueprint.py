"""The default layout (Rerun blueprint) of a taptraj recording.

Left: the world view (the table from above, ``world/``) over the configuration-space view
(``cspace/``, x to the right, theta up). Right: the time series v(t) and omega(t) over the text
summary. The time panel opens on the ``time`` timeline.

Both spatial views are Rerun 3D views looking straight down on the plane z = 0: Rerun's 2D
views ignore view coordinates and draw +y downwards, which would mirror the table and turn
counter-clockwise rotations clockwise. The eye is placed from the extent of what was logged.
"""

from __future__ import annotations

import math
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


def default_blueprint(
    world: Extent | None = None, cspace: Extent | None = None, cspace_scale: float = 1.0
) -> rrb.Blueprint:
    """The layout of docs/rerun.md; spatial views frame ``world`` and ``cspace`` when given.

    Parameters
    ----------
    world, cspace : Extent, optional
        What was logged under ``world/`` (m) and ``cspace/`` (m, rad); the eye of each view
        looks straight down on its centre from a height that shows it all.
    cspace_scale : float
        The drawing scale of theta in the cspace view (m/rad), as logged on ``cspace``.
    """
    if cspace is not None and not cspace.empty:
        k = np.array([1.0, cspace_scale])
        cspace = Extent(cspace.lo * k, cspace.hi * k)
    world_view = rrb.Spatial3DView(origin=schema.WORLD, name="world (table, from above)", **_top_down(world))
    # origin at the root so that the drawing scale logged on ``cspace`` applies
    cspace_view = rrb.Spatial3DView(
        origin=schema.ROOT,
        contents=f"+ /{schema.CSPACE}/**",
        name="configuration space (x right, theta up, drawn as rho*theta)",
        **_top_down(cspace, grid=False),
    )
    series = rrb.Vertical(
        rrb.TimeSeriesView(origin=schema.SERIES_V, name="speed |v| (m/s)"),
        rrb.TimeSeriesView(origin=schema.SERIES_OMEGA, name="angular velocity omega (rad/s)"),
        rrb.TextDocumentView(origin=schema.RESULTS_SUMMARY, name="summary"),
        row_shares=[2, 2, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(world_view, cspace_view, row_shares=[3, 2]), series, column_shares=[3, 2]
        ),
        rrb.TimePanel(timeline=schema.TIME),
        collapse_panels=False,
    )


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
