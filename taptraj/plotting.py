"""Shared pieces of the matplotlib figures (the ``--png`` of ``cone``, the reports of
``diagnose`` and ``experiment``)."""

from __future__ import annotations

import warnings


def tight_layout(fig, rect=None) -> None:
    """``fig.tight_layout(rect=rect)``, or the figure as it is when its labels cannot be fitted
    (matplotlib warns "Tight layout not applied" for extreme axis ranges: a cosmetic matter, not a
    failure of the run, so it must not become one under the command line's warnings-as-errors).
    ``rect`` (left, bottom, right, top, figure fractions) leaves room for a figure legend."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Tight layout not applied", category=UserWarning)
        fig.tight_layout(rect=rect)


def legend_below(fig, handles, ncol: int, height: float = 0.1) -> None:
    """A figure legend in one band under the axes (``height`` its share of the figure), the axes
    laid out above it, so that it covers no data."""
    fig.legend(handles=handles, loc="lower center", ncol=ncol, frameon=False, fontsize=9)
    tight_layout(fig, rect=(0.0, height, 1.0, 1.0))
