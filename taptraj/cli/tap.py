"""``taptraj tap`` (a displacement -> one device command, re-simulated) and ``taptraj cone``
(the reachable displacement cone of one tap, its backprojection at a goal, as text/JSON/PNG)."""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING

from taptraj.cli.common import (MAX_LENGTH, add_command, angle, atomic_output, emit_json, fmt_pose, open_recording,
                                output_file, real, recording_note, triple)
from taptraj.errors import TaptrajError

if TYPE_CHECKING:
    from taptraj.planners.cones import ConeStudy


def register(sub) -> None:
    p = add_command(
        sub, "tap", shared=("json", "rrd", "spawn", "force", "pose"),
        help="plan one tap that moves an object by a wanted displacement",
        description="Plan a single tap (paper §2): inverse sliding, then inverse impact, then the "
                    "device command, re-simulated forward (impact, then slide) to report the pose it "
                    "really reaches.",
    )
    p.add_argument("file", help="YAML file with object:, surface: and striker: blocks")
    p.add_argument("--move", nargs=3, required=True, metavar=("DX", "DY", "DTHETA"),
                   help="wanted displacement in the world: m, m, and an angle (rad, or e.g. -3deg)")
    p.add_argument("--round", action="store_true",
                   help="also round the command to the device's pose resolution (paper §3.4) "
                        "and re-simulate it")
    p.set_defaults(run=run_tap)

    q = add_command(
        sub, "cone",
        help="the reachable displacement cone of one tap (and its backprojection at a goal)",
        description="The range of slopes dtheta/dx that one tap can reach in (x, theta) configuration "
                    "space (paper §3.1), its backprojection at a goal, and their intersection: the "
                    "two-tap subgoals.",
    )
    q.add_argument("file", help="YAML file with object:, surface: and striker: blocks")
    q.add_argument("--direction", type=angle, default=0.0, metavar="ANGLE",
                   help="world direction of the x axis of the (x, theta) plane (rad or deg); default 0")
    q.add_argument("--heading", type=angle, default=0.0, metavar="ANGLE",
                   help="the object's heading at the start (matters for non-axisymmetric objects)")
    q.add_argument("--goal", nargs=2, metavar=("X", "THETA"),
                   help="goal in the plane: distance along the direction (m) and heading (rad or e.g. 10deg)")
    q.add_argument("--png", type=output_file(".png"), metavar="PATH", help="draw the cones to this PNG file")
    q.set_defaults(run=run_cone)


_goal_x = real(-MAX_LENGTH, MAX_LENGTH, "m")


def run_tap(args: argparse.Namespace) -> int:
    import numpy as np

    from taptraj.config import load_tap_problem
    from taptraj.planners.single_tap import TapPlanner

    slider, device = load_tap_problem(args.file)
    move = triple(args.move, "--move")
    pose0 = np.asarray(args.pose, dtype=float)
    with open_recording(args, "tap") as rec:
        plan = TapPlanner(slider, device).plan(move, pose0, round_to_resolution=args.round)
        if rec is not None:
            _log_plan(rec, plan, slider, device)
    if args.json:
        out = plan.to_dict()
        if args.rrd is not None:
            out["recording"] = str(args.rrd)
        emit_json(out)
        return 0
    c = plan.command
    o = plan.outcome
    print(f"command      device at ({c.pose[0]:+.6f}, {c.pose[1]:+.6f}) m, heading {c.pose[2]:+.6f} rad "
          f"({math.degrees(c.pose[2]):+.3f} deg), speed {c.speed:.6f} m/s")
    print(f"contact      ({o.contact_point[0]:+.6f}, {o.contact_point[1]:+.6f}) m ({o.contact.kind.value}), "
          f"incidence {math.degrees(plan.inverse_impact.incidence):+.3f} deg, impact {plan.mode}")
    print(f"impulse      ({o.impulse[0]:+.6g}, {o.impulse[1]:+.6g}) N s")
    v0, w0 = plan.inverse_slide.v0, plan.inverse_slide.omega0
    print(f"twist        v0 = ({v0[0]:+.6f}, {v0[1]:+.6f}) m/s, omega0 = {w0:+.6f} rad/s")
    print(f"goal         {fmt_pose(plan.goal_pose)}")
    print(f"predicted    {fmt_pose(plan.predicted_pose)}")
    print(f"verified     {fmt_pose(plan.verified_pose)}  (re-simulated, {o.slide.stop_time:.4f} s)")
    e = plan.error
    print(f"error        {math.hypot(e[0], e[1]):.2e} m, {abs(e[2]):.2e} rad")
    if plan.rounded_command is not None:
        r = plan.rounded_command
        print(f"rounded      device at ({r.pose[0]:+.6f}, {r.pose[1]:+.6f}) m, heading "
              f"{math.degrees(r.pose[2]):+.3f} deg (resolution {device.position_resolution:g} m, "
              f"{math.degrees(device.heading_resolution):g} deg)")
        if plan.rounded_outcome is None:
            print(f"  misses     {plan.rounded_miss}")
        else:
            ro = plan.rounded_outcome
            er = ro.final_pose - plan.goal_pose
            print(f"  reaches    {fmt_pose(ro.final_pose)}  (impact {ro.mode})")
            print(f"  error      {math.hypot(er[0], er[1]):.2e} m, {abs(er[2]):.2e} rad")
    if recording_note(args):
        print(recording_note(args))
    return 0


def _log_plan(rec, plan, slider, device) -> None:
    """The planned tap in Rerun: goal, device, contact, impulse, friction cone, and its slide."""
    o, c = plan.outcome, plan.command
    rec.log_object(slider.body)
    rec.log_goal(plan.goal_pose, tap=0, t=0.0)
    rec.log_tap(0, c.pose, o.contact_point, o.impulse, c.speed, slide=o.slide, normal=o.contact.normal,
                mu_contact=device.striker.mu)
    e = plan.error
    values = {"speed": c.speed, "error_translation": float(math.hypot(e[0], e[1])), "error_rotation": float(abs(e[2]))}
    text = (f"**tap** device ({c.pose[0]:+.4f}, {c.pose[1]:+.4f}) m, heading {math.degrees(c.pose[2]):+.2f} deg, "
            f"speed {c.speed:.4f} m/s; impact {plan.mode}; verified error {values['error_translation']:.1e} m, "
            f"{values['error_rotation']:.1e} rad")
    if plan.rounded_outcome is not None:
        er = plan.rounded_outcome.final_pose - plan.goal_pose
        values |= {"rounded_error_translation": float(math.hypot(er[0], er[1])), "rounded_error_rotation": float(abs(er[2]))}
        text += (f"; rounded to the device resolution: error {values['rounded_error_translation']:.1e} m, "
                 f"{values['rounded_error_rotation']:.1e} rad")
    rec.log_results(values, text)


def _log_cones(rec, slider, study: ConeStudy) -> None:
    """The cone at the start, the backprojection at the goal and the two-tap subgoals, in cspace."""
    cone, back, regions, goal = study.cone, study.backprojection, study.subgoals, study.goal
    rec.log_object(slider.body)
    rec.set_cspace_axis(cone.direction)
    span = max(abs(goal[0] - cone.apex[0]) if goal is not None else 0.0, 0.02)
    for name, c in (("start", cone), ("goal", back)):
        for w in (c.wedges if c is not None else ()):
            rec.log_cone(f"{name}_{'pos' if w.sign > 0 else 'neg'}_x", c.apex, (w.slope_min, w.slope_max),
                         w.sign * 1.5 * span, tap=0, t=0.0)
    for i, poly in enumerate(regions):
        rec.log_cspace_set(f"subgoals_{i}", poly, tap=0, t=0.0)
    values = {"half_width": cone.half_width, "ratio_limit": cone.ratio_limit}
    rec.log_results(values, f"reachable cone along {math.degrees(cone.direction):.2f} deg: half-width "
                            f"{cone.half_width:.6g} rad/m ({cone.method.value}); {len(regions)} subgoal region(s)",
                    tap=0, t=0.0)


def run_cone(args: argparse.Namespace) -> int:
    import numpy as np

    from taptraj.config import load_tap_problem
    from taptraj.planners.cones import study_cone

    slider, device = load_tap_problem(args.file)
    goal = None
    if args.goal is not None:
        try:
            goal = np.array([_goal_x(args.goal[0]), angle(args.goal[1])])
        except argparse.ArgumentTypeError as e:
            raise TaptrajError(f"--goal: expected a distance (m) and an angle: {e}") from None
    study = study_cone(slider, device, args.direction, args.heading, goal)
    cone = study.cone
    out = study.to_dict()
    if args.png is not None:
        with atomic_output(args.png) as tmp:
            draw_cones(tmp, study, str(args.file))
        out["png"] = str(args.png)
    with open_recording(args, "cone") as rec:
        if rec is not None:
            _log_cones(rec, slider, study)
    if args.rrd is not None:
        out["recording"] = str(args.rrd)
    if args.json:
        emit_json(out)
        return 0
    print(f"direction    {math.degrees(cone.direction):+.3f} deg ({cone.method.value})")
    for w in cone.wedges:
        side = "+x" if w.sign > 0 else "-x"
        print(f"taps to {side}  slopes dtheta/dx in [{w.slope_min:+.6g}, {w.slope_max:+.6g}] rad/m "
              f"({math.degrees(w.slope_min) / 1000:+.4g} .. {math.degrees(w.slope_max) / 1000:+.4g} deg/mm); "
              f"velocity ratios [{w.ratio_min:+.6g}, {w.ratio_max:+.6g}] rad/m")
    print(f"half-width   {cone.half_width:.6g} rad/m")
    if study.uniform_disk_limit is not None:
        got, closed = study.uniform_disk_limit
        print(f"disk check   R omega0/|v0| <= {got:.6f} (2 mu/sqrt(1+mu^2) = {closed:.6f} for a uniform disk)")
    if goal is not None:
        print(f"goal         x = {goal[0]:+.6f} m, theta = {goal[1]:+.6f} rad: "
              f"{'reachable in one tap' if study.reachable_in_one_tap else 'needs two taps'}")
        print(f"subgoals     {len(study.subgoals)} region(s) within the window")
    if args.png is not None:
        print(f"figure       {args.png}")
    if recording_note(args):
        print(recording_note(args))
    return 0


def draw_cones(path, study: ConeStudy, title: str) -> None:
    """PNG of the cone at the start, its backprojection at the goal and the two-tap subgoals
    (x in mm, theta in degrees, like the paper's Fig. 4)."""
    cone, back, regions = study.cone, study.backprojection, study.subgoals
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.patches import Polygon as Patch

    from taptraj.plotting import tight_layout

    if back is not None:
        window = study.window
    else:
        r = 0.02
        window = (-r, r, cone.apex[1] - 1.2 * cone.half_width * r, cone.apex[1] + 1.2 * cone.half_width * r)
    reach = 4 * (window[1] - window[0])
    scale = np.array([1e3, 180 / math.pi])
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=120)
    for i, poly in enumerate(cone.polygons(reach)):
        ax.add_patch(Patch(poly * scale, closed=True, alpha=0.3, color="tab:blue",
                           label="reachable from start" if i == 0 else None))
    ax.plot(*(cone.apex * scale), "o", color="tab:blue")
    if back is not None:
        for i, poly in enumerate(back.polygons(reach)):
            ax.add_patch(Patch(poly * scale, closed=True, alpha=0.3, color="tab:orange",
                               label="backprojection of goal" if i == 0 else None))
        ax.plot(*(back.apex * scale), "*", color="tab:orange", markersize=12)
        for i, poly in enumerate(regions):
            ax.add_patch(Patch(poly * scale, closed=True, fill=False, hatch="//", edgecolor="tab:green",
                               label="two-tap subgoals" if i == 0 else None))
    ax.set_xlim(window[0] * scale[0], window[1] * scale[0])
    ax.set_ylim(window[2] * scale[1], window[3] * scale[1])
    ax.set_xlabel(f"x along {math.degrees(cone.direction):.1f} deg (mm)")
    ax.set_ylabel("theta (deg)")
    ax.set_title(f"reachable displacement cone: {title}", fontsize=9)
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    tight_layout(fig)
    fig.savefig(path)
    plt.close(fig)
