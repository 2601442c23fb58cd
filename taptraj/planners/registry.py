"""The planner kinds ``planner.kind`` / ``--planner`` can name, and the classes that plan them.

Each entry maps a :class:`~taptraj.problem.PlannerKind` to ``"module:Class"``, imported on first
use (so ``taptraj --help`` stays quick); the class is a :class:`~taptraj.planners.base.Planner`
(a :class:`~taptraj.planners.base.FeedbackPolicy` for the paper's policies). A new planner family
adds its kind to ``PlannerKind``, its options to :data:`taptraj.problem.SPECS`, and one line here.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from taptraj.problem import PlannerKind, Problem

#: keyed by the kinds' values (a ``PlannerKind`` is a ``str`` and finds its entry), so that
#: ``taptraj solve --help`` lists them without importing the problem layer
PLANNERS: dict[str, str] = {
    "exact": "taptraj.planners.exact:ExactPolicy",
    "conservative": "taptraj.planners.conservative:ConservativePolicy",
    "multitap": "taptraj.planners.multitap:MultitapPolicy",
    "nlp": "taptraj.planners.nlp:NlpPolicy",
    "robust_nlp": "taptraj.planners.nlp:RobustNlpPolicy",
}


def planner_class(kind: PlannerKind | str):
    """The planner class of ``kind``."""
    from taptraj.problem import planner_kind

    kind = planner_kind(kind)
    module, name = PLANNERS[kind].split(":")
    return getattr(importlib.import_module(module), name)


def make_planner(problem: Problem, kind: PlannerKind | str | None = None, logger=None):
    """A planner of ``kind`` (default: the problem's ``planner.kind``) for ``problem``; ConfigError
    if that kind cannot plan on the problem's effects (:func:`~taptraj.problem.check_planner`)."""
    from taptraj.problem import check_planner

    check_planner(problem, kind)
    return planner_class(problem.kind if kind is None else kind)(problem, logger)
