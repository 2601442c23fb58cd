"""Example problems for the NLP, defined in code until the problem files land (issue 8 ships the
first as ``problems/paper_positioning.yaml``).

* :func:`paper_task` — the paper's positioning task (§3.3): the aluminium disk of
  ``problems/disk_tap.yaml`` (R 0.05 m, M 0.2 kg, mu 0.3) moved 10 mm and turned 10 degrees, to
  within 1 mm and 1 degree. As in the paper one 10 mm tap gives only about a third of the 10
  degrees: the striker's friction is lowered to ``PAPER_STRIKER_MU`` = 0.110, found by bisection
  on the reachable cone's half-width (``tests/test_nlp.py`` checks 3.33 degrees per 10 mm).
* :func:`long_task` — the same disk moved 40 mm forward and 10 mm sideways while turning 60
  degrees.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

from taptraj.nlp.problem import ErrorValues, Objective, TapSequenceProblem

#: striker-disk friction of the paper task: one 10 mm tap turns the disk at most 3.33 degrees
PAPER_STRIKER_MU = 0.110
_DISK = Path(__file__).resolve().parents[2] / "problems" / "disk_tap.yaml"


def paper_models(path: str | Path = _DISK):
    """The disk and the device of the paper task (``disk_tap.yaml`` with the lowered friction)."""
    from taptraj.config import load_tap_problem

    slider, device = load_tap_problem(path)
    return slider, replace(device, striker=replace(device.striker, mu=PAPER_STRIKER_MU))


def paper_task(objective: Objective | str = Objective.FEWEST_TAPS, max_taps: int = 8,
               errors: ErrorValues = ErrorValues()) -> TapSequenceProblem:
    """10 mm and 10 degrees to within 1 mm and 1 degree (paper §3.3)."""
    slider, device = paper_models()
    return TapSequenceProblem.of(slider, device, [0.0, 0.0, 0.0], [0.010, 0.0, math.radians(10)],
                                 (0.001, math.radians(1)), errors, max_taps, objective)


def long_task(objective: Objective | str = Objective.FEWEST_TAPS, max_taps: int = 8,
              errors: ErrorValues = ErrorValues()) -> TapSequenceProblem:
    """40 mm forward, 10 mm sideways and 60 degrees, to within 1 mm and 1 degree."""
    slider, device = paper_models()
    return TapSequenceProblem.of(slider, device, [0.0, 0.0, 0.0], [0.040, 0.010, math.radians(60)],
                                 (0.001, math.radians(1)), errors, max_taps, objective)
