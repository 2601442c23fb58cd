"""taptraj: mechanics, planning and control of tapping (Huang & Mason), as a library and a command.

The planning API, imported on first use (so that ``import taptraj`` and ``taptraj --help`` stay quick):

* :func:`load_problem` (path) -> :class:`~taptraj.problem.Problem`
* :func:`solve` (problem, planner=None, logger=None) -> :class:`~taptraj.plan.Plan`
* :func:`policy` (problem, kind=None) -> a feedback policy with ``step(pose)``
"""

from __future__ import annotations

import importlib

#: the package's version, read by the build (pyproject.toml: dynamic version) and by ``taptraj --version``
#: (here, not from importlib.metadata, whose import costs more than the rest of ``--version``)
__version__ = "0.1.0"

_EXPORTS = {
    "load_problem": "taptraj.problem",
    "Problem": "taptraj.problem",
    "PlannerKind": "taptraj.problem",
    "solve": "taptraj.solving",
    "policy": "taptraj.solving",
    "Plan": "taptraj.plan",
    "PlanStatus": "taptraj.plan",
    "PlannedTap": "taptraj.plan",
    "verify": "taptraj.verify",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'taptraj' has no attribute {name!r}")
