"""``taptraj slide`` (forward: twist -> rest pose) and ``taptraj inverse`` (displacement -> twist)."""

from __future__ import annotations

import argparse
import csv

import numpy as np

from taptraj.cli.common import (
    add_recording_flags,
    angle,
    angular_rate,
    emit_json,
    fmt_pose,
    new_file,
    open_recording,
    recording_note,
    refuse_overwrite,
)
from taptraj.config import load_slider
from taptraj.errors import TaptrajError
from taptraj.model.inverse_sliding import InverseSolver
from taptraj.model.sliding import slide


def register(sub) -> None:
    p = sub.add_parser(
        "slide",
        help="slide an object from an initial twist to rest",
        description="Integrate the planar sliding equations (paper eq. 3-4) from an initial twist to rest.",
    )
    p.add_argument("file", help="YAML file with object: and surface: blocks")
    p.add_argument("--v0", nargs=2, type=float, required=True, metavar=("VX", "VY"),
                   help="initial velocity of the centre of mass, world frame, m/s")
    p.add_argument("--omega0", type=angular_rate, required=True, metavar="W",
                   help="initial angular velocity (rad/s; or e.g. 300deg/s, 60rpm)")
    p.add_argument("--pose", nargs=3, type=float, default=(0.0, 0.0, 0.0), metavar=("X", "Y", "THETA"),
                   help="initial footprint-centre pose (m, m, rad); default 0 0 0")
    p.add_argument("--rate", type=float, metavar="HZ",
                   help="sample the trajectory at this rate (--csv needs it; --rrd defaults to 100 Hz)")
    p.add_argument("--csv", type=new_file, metavar="PATH", help="write the sampled trajectory (t,x,y,theta,vx,vy,omega)")
    p.add_argument("--force", action="store_true", help="allow --csv and --rrd to replace existing files")
    p.add_argument("--rtol", type=float, default=1e-10, help="integration tolerance (default 1e-10)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    add_recording_flags(p, force=False)
    p.set_defaults(run=run_slide)

    q = sub.add_parser(
        "inverse",
        help="find the initial twist that slides a wanted distance and rotation",
        description="Solve the inverse sliding problem (paper §2.1): (distance, rotation) -> (v0, omega0).",
    )
    q.add_argument("file", help="YAML file with object: and surface: blocks")
    q.add_argument("--distance", type=float, required=True, metavar="D", help="translation, m (>= 0)")
    q.add_argument("--rotation", type=angle, required=True, metavar="A", help="rotation (rad, or e.g. 3deg)")
    q.add_argument("--direction", type=angle, default=0.0, metavar="ANGLE",
                   help="world direction of the translation (rad or deg); default 0")
    q.add_argument("--heading", type=angle, default=0.0, metavar="ANGLE",
                   help="initial heading of the object (matters for non-axisymmetric objects)")
    q.add_argument("--method", default="auto", choices=["auto", "table", "subdivision", "ignore-normal", "full"],
                   help="table/subdivision (axisymmetric), ignore-normal/full (any); default auto")
    q.add_argument("--json", action="store_true", help="print the result as JSON")
    add_recording_flags(q)
    q.set_defaults(run=run_inverse)


def run_slide(args: argparse.Namespace) -> int:
    slider = load_slider(args.file)
    if args.rtol <= 0 or args.rtol >= 1e-2:
        raise TaptrajError(f"--rtol: must be in (0, 1e-2) (got {args.rtol})")
    if args.csv is not None and not args.rate:
        raise TaptrajError("--csv needs --rate HZ")
    if args.rate is not None and args.rate <= 0:
        raise TaptrajError(f"--rate: must be > 0 (got {args.rate})")
    if not np.all(np.isfinite(list(args.v0) + [args.omega0] + list(args.pose))):
        raise TaptrajError("--v0, --omega0 and --pose must be finite numbers")
    refuse_overwrite(args.csv, args.force)
    with open_recording(args, "slide", rate_hz=args.rate) as rec:
        result = slide(slider, args.v0, args.omega0, args.pose, rtol=args.rtol)
        if args.csv is not None:
            traj = result.sample(rate_hz=args.rate)
            with open(args.csv, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["t", "x", "y", "theta", "vx", "vy", "omega"])
                for t, p, v in zip(traj.t, traj.pose, traj.twist):
                    w.writerow([f"{t:.6f}", *(f"{q:.9g}" for q in p), *(f"{q:.9g}" for q in v)])
        lines = [f"final pose   {fmt_pose(result.final_pose)}", f"stop time    {result.stop_time:.6f} s"]
        if rec is not None:
            rec.log_slide(result)
            x, y, theta = result.final_pose
            rec.log_results({"stop_time": result.stop_time, "final_x": x, "final_y": y, "final_theta": theta},
                            text=_summary(args, lines))
    out = {
        "final_pose": result.final_pose,
        "stop_time": result.stop_time,
        "displacement": result.displacement,
        "initial_pose": result.pose0,
        "v0": result.twist0[:2],
        "omega0": result.twist0[2],
    }
    if args.rrd is not None:
        out["recording"] = str(args.rrd)
    if args.json:
        emit_json(out)
    else:
        if args.csv is not None:
            lines.append(f"trajectory   {args.csv} at {args.rate:g} Hz")
        if recording_note(args):
            lines.append(recording_note(args))
        print("\n".join(lines))
    return 0


def run_inverse(args: argparse.Namespace) -> int:
    slider = load_slider(args.file)
    if not np.isfinite(args.distance) or args.distance < 0:
        raise TaptrajError(f"--distance: must be a finite number >= 0 (got {args.distance})")
    solver = InverseSolver(slider)
    pose0 = (0.0, 0.0, args.heading)
    with open_recording(args, "inverse") as rec:
        sol = solver.solve(args.distance, args.rotation, args.direction, pose0, method=args.method)
        lines = _inverse_lines(sol)
        if rec is not None:
            # the forward slide that verified the answer, and the goal it was asked to reach; the
            # configuration plane measures x along the wanted direction, so the goal is (D, A)
            rec.set_cspace_axis(args.direction)
            rec.log_slide(slide(slider, sol.v0, sol.omega0, pose0))
            rec.log_goal(sol.goal_pose, t=0.0)
            r = sol.residual
            rec.log_results({"speed": float(np.hypot(*sol.v0)), "omega0": sol.omega0, "stop_time": sol.stop_time,
                             "residual_position": float(np.hypot(r[0], r[1])), "residual_theta": abs(r[2]),
                             "lateral_error": sol.lateral_error}, text=_summary(args, lines))
    out = {
        "v0": sol.v0,
        "omega0": sol.omega0,
        "method": sol.method,
        "goal_pose": sol.goal_pose,
        "verified_final_pose": sol.verified_pose,
        "verified_stop_time": sol.stop_time,
        "residual": sol.residual,
        "lateral_error": sol.lateral_error,
    }
    if sol.ignore_normal_lateral_error is not None:
        out["ignore_normal_lateral_error"] = sol.ignore_normal_lateral_error
    if args.rrd is not None:
        out["recording"] = str(args.rrd)
    if args.json:
        emit_json(out)
    else:
        print("\n".join(lines + ([recording_note(args)] if recording_note(args) else [])))
    return 0


def _inverse_lines(sol) -> list[str]:
    r = sol.residual
    lines = [
        f"v0           ({sol.v0[0]:+.6f}, {sol.v0[1]:+.6f}) m/s   |v0| = {np.hypot(*sol.v0):.6f} m/s",
        f"omega0       {sol.omega0:+.6f} rad/s",
        f"method       {sol.method}",
        f"verified     {fmt_pose(sol.verified_pose)}  (forward slide, {sol.stop_time:.4f} s)",
        f"residual     {np.hypot(r[0], r[1]):.2e} m, {abs(r[2]):.2e} rad",
    ]
    if sol.ignore_normal_lateral_error is not None:
        lines.append(f"lateral miss of the paper's ignore-normal solution: {sol.ignore_normal_lateral_error:+.3e} m")
    return lines


def _summary(args: argparse.Namespace, lines: list[str]) -> str:
    """The recording's text summary (markdown): the command's file and its printed result."""
    body = "\n".join(lines)
    return f"**taptraj {args.command}** `{args.file}`\n\n```\n{body}\n```\n"
