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


@pytest.mark.parametrize("turns, says", [(3.0, "the goal needs"), (0.5, "within the device's speed range")])
def test_no_two_tap_plan_says_which_bound_the_goal_breaks(turns, says):
    """10 mm away, the goal turns ``turns`` times what two of the longest taps turn at the cone's
    edge (its half-width times the tap's length, twice): beyond it the refusal names the rotation,
    within it the speed range."""
    from taptraj.inverse.cone import reachable_cone

    problem = taptraj.load_problem(ROOT / "problems" / "paper_positioning.yaml")
    policy = taptraj.policy(problem, "exact")
    fan, _ = policy.model.fan(problem.start, 0.0)
    k = reachable_cone(problem.slider, problem.device).half_width
    alpha = turns * 2 * k * fan.longest
    message = policy.why_no_subgoal(fan, (0.01, alpha))
    assert message.startswith("no two-tap plan") and says in message


def test_the_chain_measures_poses_in_x_y_and_rho_theta():
    """The multitap chain's distance between poses: sqrt(dx^2 + dy^2 + (rho dtheta)^2), the heading
    difference wrapped (a full turn is no turn), or the position's alone; by hand."""
    import math

    import numpy as np

    from taptraj.planners.polygon_chain import PolygonChain

    chain = PolygonChain.__new__(PolygonChain)  # the metric needs only the gyration radius
    chain.rho = 0.02
    a = np.array([[0.03, -0.04, 0.0], [-0.03, 0.04, 2 * math.pi + 0.1], [0.0, 0.0, -0.3]])
    got = chain._distance(a, (0.0, 0.0, 0.0))
    assert got == pytest.approx([0.05, math.hypot(0.05, 0.02 * 0.1), 0.02 * 0.3], rel=1e-12)
    assert chain._distance(a, (0.0, 0.0, 0.0), position=True) == pytest.approx([0.05, 0.05, 0.0], abs=1e-15)
