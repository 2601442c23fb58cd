"""The single-tap planner's refusal outside the reachable cone when no nearby move plans."""

from pathlib import Path

import numpy as np
import pytest

from taptraj.config import load_tap_problem
from taptraj.planners.single_tap import OutsideConeError, TapPlanner

ROOT = Path(__file__).resolve().parents[1]
#: a flat face of the square cannot give -0.1 rad along 26.6 deg (tests/test_single_tap.py)
SQUARE_MOVE = np.array([0.01, 0.005, -0.1])


def test_outside_the_cone_with_no_nearby_move_says_so(monkeypatch):
    """When the nearest reachable move cannot be planned the refusal says so in its one line and
    names no move (nearest_move None)."""
    planner = TapPlanner(*load_tap_problem(str(ROOT / "problems" / "square_tap.yaml")))
    monkeypatch.setattr(TapPlanner, "nearest_move", lambda self, move, pose0=None, directions=49: None)
    with pytest.raises(OutsideConeError) as info:
        planner.plan(SQUARE_MOVE)
    e = info.value
    assert e.nearest_move is None
    assert str(e).endswith("no nearby move could be planned either") and "\n" not in str(e)
    assert "outside the reachable cone" in str(e)

