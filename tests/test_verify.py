"""The shooting verifier (taptraj/verify.py) beyond what the planners' tests see: which tap a failed
plan names, the numbers its message gives, and the verified twist (from mutation testing's
survivors: docs/benchmarks.md)."""

import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from taptraj.model.device import Command
from taptraj.plan import PlanStatus
from taptraj.problem import load_problem
from taptraj.solving import policy
from taptraj.verify import verify

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def paper():
    p = load_problem(ROOT / "problems" / "paper_positioning.yaml")
    return p, policy(p, "exact").plan()


def test_the_broken_tap_is_the_first_that_misses_its_prediction_not_the_first_tap(paper):
    """Tap 0 as planned, tap 1 fired 30 % faster: the plan fails at tap 1, and the message gives
    tap 1's miss in mm, as the verified and predicted poses say."""
    p, nominal = paper
    t1 = nominal.taps[1]
    bad = verify(p, replace(nominal, taps=(nominal.taps[0], replace(t1, command=Command(t1.command.pose,
                                                                                        1.3 * t1.command.speed)))))
    assert bad.status is PlanStatus.VERIFICATION_FAILED and bad.broken_tap == 1
    m = bad.taps[1].verified_pose - bad.taps[1].predicted_pose
    mm, deg = (float(x) for x in re.search(r"tap 1 rests ([\d.e+-]+) mm and ([\d.e+-]+) deg", bad.message).groups())
    assert mm == pytest.approx(math.hypot(m[0], m[1]) * 1e3, rel=2e-3) and mm > 1.0  # a miss of millimetres
    assert deg == pytest.approx(math.degrees(abs(m[2])), rel=2e-3, abs=1e-3)


def test_the_verified_twist_is_the_impact_s_twist(paper):
    """Each verified tap keeps the twist its impact gave (the planner's model fires the same
    command from the same pose for tap 0, so the two agree)."""
    p, nominal = paper
    ok = verify(p, nominal)
    assert ok.status is PlanStatus.SOLVED
    for t in ok.taps:
        assert t.verified_twist is not None and np.all(np.isfinite(t.verified_twist))
    assert np.allclose(ok.taps[0].verified_twist, ok.taps[0].twist, rtol=1e-9, atol=1e-12)
    assert np.linalg.norm(ok.taps[0].verified_twist[:2]) > 0.01  # a real tap moves the object


def test_a_plan_that_is_short_breaks_at_its_last_tap(paper):
    """Every tap lands where predicted but the plan stops short: the broken tap is the last one."""
    p, nominal = paper
    short = verify(p, replace(nominal, taps=nominal.taps[:1]))
    assert short.status is PlanStatus.VERIFICATION_FAILED and short.broken_tap == 0
    assert "tap 0 rests" in short.message


def test_a_final_pose_with_the_heading_but_not_the_position_fails(paper):
    """Both errors must be within the tolerance: the goal moved 5 mm off the verified final pose,
    same heading, fails (and the message says how far)."""
    p, nominal = paper
    ok = verify(p, nominal)
    off = replace(p, goal=ok.final_pose + [0.005, 0.0, 0.0])
    bad = verify(off, nominal)
    assert bad.goal_error.heading < 1e-9 and bad.goal_error.position == pytest.approx(0.005, rel=1e-6)
    assert bad.status is PlanStatus.VERIFICATION_FAILED and "ends 5 mm" in bad.message
    turned = verify(replace(p, goal=ok.final_pose + [0.0, 0.0, math.radians(5)]), nominal)
    assert turned.status is PlanStatus.VERIFICATION_FAILED and turned.goal_error.position < 1e-12
