"""The ways the inverse sliding problem is solved (its own module: ``taptraj inverse --help`` lists
them without importing the solver)."""

from __future__ import annotations

from enum import Enum


class Method(str, Enum):
    """How :meth:`InverseSolver.solve` finds the twist."""

    AUTO = "auto"  # table for axisymmetric sliders, else full
    TABLE = "table"  # the scaling-law table and a Newton polish (axisymmetric)
    SUBDIVISION = "subdivision"  # the paper's method (axisymmetric)
    IGNORE_NORMAL = "ignore-normal"  # §2.1.1: match along-track distance and rotation (any object)
    FULL = "full"  # root find on all three displacement components (any object)
