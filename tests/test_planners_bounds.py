"""The planners' bounds before planning: one tap is enough only inside the reachable cone."""

from pathlib import Path

import pytest

import taptraj
from taptraj.plan import PlanStatus

ROOT = Path(__file__).resolve().parents[1]
#: the paper's disk with max_taps 1; one tap turns it at most 0.33 deg per mm (its reachable cone)
ONE_TAP = (ROOT / "problems" / "rotation_infeasible.yaml").read_text()


@pytest.mark.parametrize("heading, feasible", [("2deg", True), ("10deg", False)])
def test_one_tap_reaches_a_goal_inside_its_cone_and_refuses_one_outside(tmp_path, heading, feasible):
    """10 mm and 2 deg (0.2 deg/mm, inside the cone): one tap, verified; 10 mm and 10 deg
    (1 deg/mm): refused before planning, saying why."""
    f = tmp_path / "one_tap.yaml"
    f.write_text(ONE_TAP.replace("goal: [0.010, 0.0, 10deg]", f"goal: [0.010, 0.0, {heading}]"))
    plan = taptraj.solve(taptraj.load_problem(f), "exact")
    if feasible:
        assert plan.status is PlanStatus.SOLVED and len(plan.taps) == 1
    else:
        assert plan.status is PlanStatus.INFEASIBLE and not plan.taps
        assert "outside the reachable cone, so at least two taps; max_taps is 1" in plan.message
