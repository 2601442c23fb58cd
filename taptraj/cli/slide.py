"""``taptraj slide`` (forward: twist -> rest pose) and ``taptraj inverse`` (displacement -> twist)."""

from __future__ import annotations

import argparse
import csv

from taptraj.cli.common import (
    MAX_LENGTH,
    MAX_RATE,
    MAX_SAMPLES,
    add_command,
    angle,
    angular_rate,
    atomic_output,
    emit_json,
    fmt_pose,
    open_recording,
    output_file,
    real,
    recording_note,
    speed,
)
from taptraj.errors import TaptrajError
from taptraj.inverse.method import Method

SHARED = ("json", "rrd", "spawn", "force", "pose")


def register(sub) -> None:
    p = add_command(
        sub, "slide", shared=SHARED,
        help="slide an object from an initial twist to rest",
        description="Integrate the planar sliding equations (paper eq. 3-4) from an initial twist to rest.",
    )
    p.add_argument("file", help="YAML file with object: and surface: blocks")
    p.add_argument("--v0", nargs=2, type=speed, required=True, metavar=("VX", "VY"),
                   help="initial velocity of the centre of mass, world frame, m/s")
    p.add_argument("--omega0", type=angular_rate, required=True, metavar="W",
                   help="initial angular velocity (rad/s; or e.g. 300deg/s, 60rpm)")
    p.add_argument("--rate", type=real(0.0, MAX_RATE, "Hz", lo_open=True), metavar="HZ",
                   help="sample the trajectory at this rate (--csv needs it; --rrd defaults to 100 Hz)")
    p.add_argument("--csv", type=output_file(".csv"), metavar="PATH",
                   help="write the sampled trajectory (t,x,y,theta,vx,vy,omega)")
    p.add_argument("--rtol", type=real(1e-13, 1e-3), default=1e-10,
                   help="integration tolerance, 1e-13 to 1e-3 (default 1e-10)")
    p.set_defaults(run=run_slide)

    q = add_command(
        sub, "inverse", shared=SHARED,
        help="find the initial twist that slides a wanted distance and rotation",
        description="Solve the inverse sliding problem (paper §2.1): (distance, rotation) -> (v0, omega0).",
    )
    q.add_argument("file", help="YAML file with object: and surface: blocks")
    q.add_argument("--distance", type=real(0.0, MAX_LENGTH, "m"), required=True, metavar="D",
                   help="translation, m (>= 0)")
    q.add_argument("--rotation", type=angle, required=True, metavar="A", help="rotation (rad, or e.g. 3deg)")
    q.add_argument("--direction", type=angle, default=0.0, metavar="ANGLE",
                   help="world direction of the translation (rad or deg); default 0")
    q.add_argument("--heading", type=angle, default=None, metavar="ANGLE",
                   help="initial heading of the object (matters for non-axisymmetric objects); "
                        "short for --pose 0 0 ANGLE")
    q.add_argument("--method", default=Method.AUTO.value, choices=[m.value for m in Method],
                   help="table/subdivision (axisymmetric), ignore-normal/full (any); default auto")
    q.set_defaults(run=run_inverse)


def run_slide(args: argparse.Namespace) -> int:
    from taptraj.config import load_slider
    from taptraj.model.sliding import slide

    slider = load_slider(args.file)
    if args.csv is not None and not args.rate:
        raise TaptrajError("--csv needs --rate HZ")
    with open_recording(args, "slide", rate_hz=args.rate) as rec:
        result = slide(slider, args.v0, args.omega0, args.pose, rtol=args.rtol)
        if args.rate is not None and result.stop_time * args.rate > MAX_SAMPLES:
            raise TaptrajError(f"--rate {args.rate:g}: the slide lasts {result.stop_time:.4g} s, which would be "
                               f"{result.stop_time * args.rate:.3g} samples (at most {MAX_SAMPLES}); lower the rate")
        if args.csv is not None:
            traj = result.sample(rate_hz=args.rate)
            with atomic_output(args.csv) as tmp, open(tmp, "w", newline="") as fh:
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
    out = result.to_dict()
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
    import numpy as np

    from taptraj.config import load_slider
    from taptraj.inverse.sliding import InverseSolver
    from taptraj.model.sliding import slide

    slider = load_slider(args.file)
    pose0 = np.array(args.pose, dtype=float)
    if args.heading is not None:
        if np.any(pose0 != 0):
            raise TaptrajError("--heading is short for --pose 0 0 ANGLE: give one of them")
        pose0[2] = args.heading
    solver = InverseSolver(slider)
    with open_recording(args, "inverse") as rec:
        sol = solver.solve(args.distance, args.rotation, args.direction, pose0, method=Method(args.method))
        lines = _inverse_lines(sol)
        if rec is not None:
            # the forward slide that verified the answer, and the goal it was asked to reach; the
            # configuration plane measures x along the wanted direction, so the goal is (D, A)
            rec.set_cspace_axis(args.direction, origin=pose0[:2])
            rec.log_slide(slide(slider, sol.v0, sol.omega0, pose0))
            rec.log_goal(sol.goal_pose, t=0.0)
            r = sol.residual
            rec.log_results({"speed": float(np.hypot(*sol.v0)), "omega0": sol.omega0, "stop_time": sol.stop_time,
                             "residual_position": float(np.hypot(r[0], r[1])), "residual_theta": abs(r[2]),
                             "lateral_error": sol.lateral_error}, text=_summary(args, lines))
    out = sol.to_dict()
    if args.rrd is not None:
        out["recording"] = str(args.rrd)
    if args.json:
        emit_json(out)
    else:
        print("\n".join(lines + ([recording_note(args)] if recording_note(args) else [])))
    return 0


def _inverse_lines(sol) -> list[str]:
    import numpy as np

    r = sol.residual
    lines = [
        f"v0           ({sol.v0[0]:+.6f}, {sol.v0[1]:+.6f}) m/s   |v0| = {np.hypot(*sol.v0):.6f} m/s",
        f"omega0       {sol.omega0:+.6f} rad/s",
        f"method       {sol.method.value}",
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
