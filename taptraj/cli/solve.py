"""``taptraj solve``: a planning problem from YAML -> a plan of taps, verified by shooting."""

from __future__ import annotations

import argparse
import math

from taptraj.cli.common import add_command, emit_json, open_recording, recording_note
from taptraj.errors import TaptrajError
from taptraj.planners.registry import PLANNERS


def register(sub) -> None:
    p = add_command(
        sub, "solve", shared=("json", "rrd", "spawn", "force"),
        help="plan a sequence of taps that brings an object to a goal pose, and verify it",
        description="Solve a planning problem (start:, goal:, tolerance:, max_taps:, error_model:, planner: "
                    "next to the object:, surface: and striker: blocks) with the paper's planners (§3.2) or the "
                    "CasADi/IPOPT NLP (nlp, robust_nlp), then re-simulate every tap in the time domain from where "
                    "the previous one really ended.",
    )
    p.add_argument("file", help="YAML planning problem (see problems/paper_positioning.yaml)")
    p.add_argument("--planner", choices=list(PLANNERS), metavar="KIND",
                   help=f"planner kind, overriding the file's planner: ({', '.join(PLANNERS)})")
    p.set_defaults(run=run_solve)


def _deg(rad: float) -> str:
    return f"{math.degrees(rad):+8.3f}"


def _pose(p) -> str:
    return "-" if p is None else f"{p[0] * 1e3:+8.3f} {p[1] * 1e3:+8.3f} {_deg(p[2])}"


def run_solve(args: argparse.Namespace) -> int:
    from taptraj.plan import PlanStatus
    from taptraj.solving import solve
    from taptraj.problem import load_problem

    problem = load_problem(args.file)
    with open_recording(args, "solve") as rec:
        plan = solve(problem, args.planner, logger=rec)
    if args.json:
        out = plan.to_dict()
        out["problem"] = str(args.file)
        if args.rrd is not None:
            out["recording"] = str(args.rrd)
        emit_json(out)
    elif plan.status is not PlanStatus.INFEASIBLE:  # an infeasible problem is the one error line
        _print(plan, problem, args)
    if plan.status is not PlanStatus.SOLVED:
        raise TaptrajError(_failure(plan, args.file))
    return 0


def _failure(plan, file) -> str:
    """The one line for a plan that is not solved."""
    from taptraj.plan import PlanStatus

    text = f"{file}: {plan.status.value.replace('_', ' ')} ({plan.planner} planner): {plan.message}"
    if plan.status is PlanStatus.INFEASIBLE and plan.best_pose is not None:
        b = plan.best_pose
        text += (f"; best reachable pose found: x = {b[0]:+.6f} m, y = {b[1]:+.6f} m, "
                 f"theta = {math.degrees(b[2]):+.3f} deg")
    return text


def _print(plan, problem, args) -> None:
    """The plan as a table: one row per tap, then the verification and the times."""
    from taptraj.plan import PlanStatus

    g, tol = problem.goal, problem.tolerance
    print(f"problem      {args.file}: goal ({g[0]:+.4f} m, {g[1]:+.4f} m, {math.degrees(g[2]):+.2f} deg) within "
          f"{tol.position * 1e3:g} mm and {math.degrees(tol.heading):g} deg, at most {problem.max_taps} taps; "
          f"planner {plan.planner}")
    if plan.taps:
        print("tap  device x, y (mm), heading (deg)  speed (m/s)  predicted x, y (mm), theta (deg)  "
              "verified x, y (mm), theta (deg)  margin (mm)")
    for k, t in enumerate(plan.taps):
        margin = "-" if t.margin is None else f"{t.margin * 1e3:.3f}"
        print(f"{k:3d}  {_pose(t.command.pose)}  {t.command.speed:10.4f}  {_pose(t.predicted_pose)}  "
              f"{_pose(t.verified_pose)}  {margin:>8}")
    expected = "" if plan.expected_taps is None else f" (expected {plan.expected_taps})"
    print(f"status       {plan.status.value}: {len(plan.taps)} tap(s){expected}; {plan.message}")
    if plan.goal_error is not None and plan.status is not PlanStatus.INFEASIBLE:
        e = plan.goal_error
        print(f"goal error   {e.position * 1e3:.4f} mm, {math.degrees(e.heading):.4f} deg (verified final pose)")
    info = plan.solver_info
    if info.get("solves"):
        n = len(info["solves"])
        print(f"solver       IPOPT: {info['ipopt_status']} (last of {n} solve{'s' * (n > 1)}), "
              f"{info['iterations']} iterations in all")
    print(f"time         plan {plan.solve_time_s:.3f} s, verify {plan.verify_time_s:.3f} s")
    if recording_note(args):
        print(recording_note(args))
