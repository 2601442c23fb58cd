"""``taptraj experiment positioning|precision|tradeoff|sensitivity FILE``: the paper's experiments
in closed-loop simulation, written as a report folder (report.md, PNG figures, results.json)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from taptraj.cli import adapt
from taptraj.cli.common import add_command, count, emit_json, refuse_overwrite
from taptraj.cli.report_folder import out_dir, print_written, run_reported
from taptraj.errors import TaptrajError

CLOSED_LOOP = {
    "positioning": "closed-loop positioning with every planner (§3.3), and the world's single-tap calibration (§2.3)",
    "precision": "high-precision positioning with a device rounded to a grid (§3.4), and the paper's conjecture",
    "tradeoff": "mean against spread of the taps over the planners and a sweep of their robustness settings",
}


#: command-line ranges: trials per planner (and calibration taps), taps per trial (max_taps' range)
MAX_TRIALS = 100_000
MAX_BUDGET = 100


def register(sub) -> None:
    p = sub.add_parser("experiment", help="run the paper's experiments in closed-loop simulation",
                       description="The paper's experiments (§2.3, §3.3-3.4) in closed-loop simulation: plan a tap, "
                                   "execute it in a simulated world with scatter, observe it with a simulated camera, "
                                   "re-plan. Each writes a report folder (--out).")
    kinds = p.add_subparsers(dest="experiment", required=True, metavar="KIND", parser_class=type(p))
    for kind, text in CLOSED_LOOP.items():
        q = add_command(kinds, kind, shared=("json", "rrd", "spawn", "force", "seed", "workers"), timed=False, help=text,
                        description=text[0].upper() + text[1:] + ".")
        _common(q, kind)
        q.add_argument("--trials", type=count(1, MAX_TRIALS, "the number of trials"), default=100, metavar="N",
                       help=f"trials per planner, 1 to {MAX_TRIALS} (default 100)")
        q.add_argument("--dask", metavar="ADDRESS",
                       help="run the trials on an existing Dask cluster (scheduler address; needs taptraj[dask])")
        q.add_argument("--budget", type=count(1, MAX_BUDGET, "the tap budget"), default=None, metavar="N",
                       help=f"at most N taps per trial, 1 to {MAX_BUDGET} (default: the file's max_taps)")
        if kind == "positioning":
            q.add_argument("--calibration-taps", type=count(0, MAX_TRIALS, "the number of calibration taps"),
                           default=400, metavar="N",
                           help="single taps of the world's calibration (default 400; 0: none)")
            q.add_argument("--planners", metavar="KIND[,KIND...]", default=None,
                           help="only these planner kinds (default: every kind that applies to the problem)")
        q.set_defaults(run=run_closed_loop, time_limit=None)
    q = add_command(kinds, "sensitivity", shared=("json", "rrd", "spawn", "force"), timed=False, help="the Jacobian of the final pose with respect to the device pose (§3.4.1)",
                         description="The Jacobian of the object's final pose with respect to the device pose "
                                     "(analytic impact, numerical slide, checked by finite differences), the paper's "
                                     "10 mm, 3 degree example, and its norm over the space of taps (Fig. 11).")
    _common(q, "sensitivity")
    q.set_defaults(run=run_sensitivity, time_limit=None)
    adapt.register(kinds, _common, MAX_TRIALS, MAX_BUDGET)


def _common(q, kind: str) -> None:
    q.add_argument("file", help="YAML problem (optionally with plant: and camera: blocks)")
    q.add_argument("--out", type=Path, metavar="DIR",
                   help=f"report folder, new or empty unless --force (default ./{kind}_<file name>)")


def _kinds(text: str | None):
    """The planner kinds of ``--planners`` (None: all); a one-line error naming an unknown one."""
    if text is None:
        return None
    from taptraj.problem import PlannerKind

    kinds = []
    for word in text.split(","):
        try:
            kinds.append(PlannerKind(word.strip()))
        except ValueError:
            raise TaptrajError(f"--planners: unknown planner kind {word.strip()!r} (one of "
                               f"{', '.join(k.value for k in PlannerKind)})") from None
    return kinds


def run_closed_loop(args: argparse.Namespace) -> int:
    from taptraj.experiments.positioning import run_positioning
    from taptraj.experiments.precision import run_precision
    from taptraj.experiments.record import log_experiment
    from taptraj.experiments.report import experiment_text, write_report
    from taptraj.experiments.setup import load_setup
    from taptraj.experiments.tradeoff import run_tradeoff

    for flag, v in (("--trials", args.trials), ("--workers", args.workers)):
        if v < 1:
            raise TaptrajError(f"{flag}: must be >= 1 (got {v})")
    budget = args.budget
    if budget is not None and budget < 1:
        raise TaptrajError(f"--budget: must be >= 1 (got {budget})")
    cal = getattr(args, "calibration_taps", 0)
    if cal < 0:
        raise TaptrajError(f"--calibration-taps: must be >= 0 (got {cal})")
    out = out_dir(args)
    refuse_overwrite(args.rrd, args.force)
    setup = load_setup(args.file)
    kw = dict(workers=args.workers, dask=args.dask, budget=budget)

    def compute(bar):
        if args.experiment == "positioning":
            return run_positioning(setup, args.trials, args.seed, progress=bar, calibration_taps=cal,
                                   kinds=_kinds(args.planners), **kw)
        if args.experiment == "precision":
            return run_precision(setup, args.trials, args.seed, progress=bar, **kw)
        return run_tradeoff(setup, args.trials, args.seed, progress=bar, **kw)

    result, written = run_reported(args, out, args.experiment, compute, write_report,
                                   lambda rec, r: log_experiment(rec, r, experiment_text(r)))
    if args.json:
        emit_json(result.to_dict())
        return 0
    print(f"{'planner':24s} {'trials':>6s} {'success':>8s} {'taps mean ± std':>16s} {'max':>4s} {'planned':>8s} "
          f"{'per tap':>9s}")
    for s in result.summaries:
        print(f"{s.label:24s} {s.trials:6d} {100 * s.success_rate:7.0f}% {s.taps_mean:8.2f} ± {s.taps_std:5.2f} "
              f"{s.taps_max:4d} {str(s.planned_taps or '-'):>8s} {s.plan_time_s_per_tap * 1e3:7.2f} ms")
    for s in result.summaries:
        if math.isfinite(s.resolve_rate):
            fails = ", ".join(f"{k} {v}" for k, v in sorted(s.failures.items())) or "no failed solve"
            rt = s.resolve_time_s_per_tap * 1e3 if math.isfinite(s.resolve_time_s_per_tap) else math.nan
            print(f"{'':12s} {s.label}: {100 * s.resolve_rate:.0f}% of the steps re-solved, {rt:.1f} ms each "
                  f"(median), longest step {s.plan_time_s_max:.2f} s; {fails}")
    for kind, why in result.skipped.items():
        print(f"not run      {kind}: {why}")
    if result.calibration is not None:
        c = result.calibration
        print(f"calibration  {c.taps} single taps: translation {100 * c.stats['translation']['mean']:.1f}%, rotation "
              f"{100 * c.stats['rotation']['mean']:.1f}% (means); in the paper's bands: {'yes' if c.matches else 'no'}")
    return print_written(args, written)


def run_sensitivity(args: argparse.Namespace) -> int:
    from taptraj.experiments.report import sensitivity_text, write_report
    from taptraj.experiments.sensitivity import PAPER_UNITS, run_sensitivity as sensitivity
    from taptraj.model.device import simulate_command
    from taptraj.experiments.setup import load_setup

    out = out_dir(args)
    refuse_overwrite(args.rrd, args.force)
    problem = load_setup(args.file).problem  # an experiment file: its plant: and camera: blocks are allowed

    def log(rec, result):
        main = result.example.cases[0]
        tap = simulate_command(problem.slider, problem.device, main.command)
        rec.log_tap(0, main.command.pose, tap.contact_point, tap.impulse, main.command.speed, slide=tap.slide,
                    normal=tap.contact.normal, mu_contact=problem.device.striker.mu)
        rec.log_results({"norm_mm_deg": main.norm}, text=sensitivity_text(result))

    result, written = run_reported(args, out, "sensitivity",
                                   lambda bar: sensitivity(problem, str(args.file), progress=bar), write_report, log)
    if args.json:
        emit_json(result.to_dict())
        return 0
    main = result.example.cases[0]
    e = main.linear * PAPER_UNITS
    d = result.example.device_error * PAPER_UNITS
    print(f"tap          {main.move[0] * 1e3:g} mm, {math.degrees(main.move[1]):.3g} deg: Jacobian norm {main.norm:.3f} "
          f"(mm, deg); finite-difference check {main.check:.1e}")
    print(f"example      device error [{d[0]:.2f} mm, {d[1]:.2f} mm, {d[2]:.2f} deg] -> object error "
          f"[{e[0]:+.2f} mm, {e[1]:+.2f} mm, {e[2]:+.2f} deg] (J e; the paper: [1.1 mm, 0.9 mm, 0.2 deg])")
    hm = result.heat_map
    print(f"heat map     norm below one for {100 * hm.below_one:.0f}% of the taps, every tap up to "
          f"{hm.longest_below_one * 1e3:.3g} mm")
    return print_written(args, written)
