"""Shared pieces of the matplotlib figures (the ``--png`` of ``cone``, the reports of
``diagnose`` and ``experiment``)."""

from __future__ import annotations

import warnings


def tight_layout(fig) -> None:
    """``fig.tight_layout()``, or the figure as it is when its labels cannot be fitted (matplotlib
    warns "Tight layout not applied" for extreme axis ranges: a cosmetic matter, not a failure
    of the run, so it must not become one under the command line's warnings-as-errors)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Tight layout not applied", category=UserWarning)
        fig.tight_layout()
