"""A wall-clock bound on a whole computation.

The evaluation budgets bound each slide and each inverse (:data:`taptraj.model.sliding.MAX_EVALUATIONS`,
:data:`taptraj.inverse.sliding.MAX_INVERSE_EVALUATIONS`); a command that chains many of
them (a tap that searches for the nearest reachable move, a cone of a costly object) is bounded
as a whole by :func:`time_limit`, which the command line opens around every command (``--time-limit
SECONDS``, default :data:`COMMAND_SECONDS`) and :func:`taptraj.solving.solve` around a solve given
``time_limit=``. Long loops call :func:`check`; outside a time limit it does nothing. The refusal
says how to raise the limit.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar

from taptraj.errors import SolveError

#: seconds a command may compute before it gives up (taptraj.cli.main)
COMMAND_SECONDS = 60.0

_limit: ContextVar[tuple[float, float, str] | None] = ContextVar("taptraj_time_limit", default=None)


@contextmanager
def time_limit(seconds: float | None, raise_with: str = "time_limit=SECONDS") -> Iterator[None]:
    """Within the block, :func:`check` raises SolveError once ``seconds`` of wall time have passed
    (``None``: no limit); its message says to raise the limit with ``raise_with``."""
    if seconds is None:
        yield
        return
    token = _limit.set((time.monotonic() + seconds, seconds, raise_with))
    try:
        yield
    finally:
        _limit.reset(token)


def check(what: str = "the computation") -> None:
    """SolveError if the current time limit has passed (a no-op without one)."""
    limit = _limit.get()
    if limit is not None and time.monotonic() > limit[0]:
        raise SolveError(f"{what} gave up: over the {limit[1]:g} s time limit (raise it with {limit[2]})")
