"""``taptraj experiment adapt FILE``: the closed loop that calibrates its model from what it films
(:mod:`taptraj.adaptation`), nominal / adapted / oracle over the same worlds, as a report folder."""

from __future__ import annotations

import argparse
import math

from taptraj.cli.common import add_command, count, emit_json, real, refuse_overwrite
from taptraj.cli.report_folder import out_dir, print_written, run_reported
from taptraj.errors import TaptrajError

TEXT = "a world with effects the planner does not know: nominal, self-calibrating (adapted) and oracle planners"


def register(kinds, common, trials_cap: int, budget_cap: int) -> None:
    """The ``adapt`` kind of ``taptraj experiment`` (``common`` adds FILE and --out)."""
    q = add_command(kinds, "adapt", shared=("json", "rrd", "spawn", "force", "seed", "workers"), help=TEXT,
                    description="Tap toward a sequence of goals in a world whose plant: effects the planner does not "
                                "know. The adapted planner films its taps, diagnoses them after --min-taps and then "
                                "every --every taps, and re-plans with the calibrated model; the nominal planner never "
                                "calibrates; the oracle plans with the world's effects. Same worlds for all three.")
    common(q, "adapt")
    q.add_argument("--trials", type=count(1, trials_cap, "the number of trials"), default=20, metavar="N",
                   help=f"trials (worlds) per planner, 1 to {trials_cap} (default 20)")
    q.add_argument("--goals", type=count(1, 50, "the number of goals"), default=4, metavar="G",
                   help="goals per trial, each the file's move (start to goal) once more, 1 to 50 (default 4)")
    q.add_argument("--budget", type=count(1, budget_cap, "the tap budget"), default=None, metavar="N",
                   help=f"at most N taps per goal, 1 to {budget_cap} (default: the file's max_taps)")
    q.add_argument("--every", type=count(1, 1000, "the taps between diagnoses"), default=5, metavar="K",
                   help="diagnose again after every K new taps (1: after every tap; default 5)")
    q.add_argument("--min-taps", type=count(6, 1000, "the taps before the first diagnosis"), default=6, metavar="N",
                   help="taps filmed before the first diagnosis, at least 6 (default 6)")
    q.add_argument("--rate", type=real(10.0, 100_000.0, "Hz"), default=500.0, metavar="HZ",
                   help="the camera's frame rate while filming a slide, 10 to 100000 Hz (default 500)")
    q.add_argument("--planner", default=None, metavar="KIND", help="planner kind (default: the file's)")
    q.set_defaults(run=run, time_limit=None)


def run(args: argparse.Namespace) -> int:
    from taptraj.adaptation.loop import AdaptSettings, run_adapt
    from taptraj.adaptation.report import (AFTER, log_adaptation, percent, report_text, summaries, targets, to_dict,
                                          write_report)
    from taptraj.config import read_yaml
    from taptraj.experiments.setup import setup_from_dict
    from taptraj.problem import planner_kind

    if args.workers < 1:
        raise TaptrajError(f"--workers: must be >= 1 (got {args.workers})")
    out = out_dir(args)
    refuse_overwrite(args.rrd, args.force)
    doc = read_yaml(args.file)
    setup = setup_from_dict(doc, str(args.file))
    kind = planner_kind(args.planner).value if args.planner is not None else None
    settings = AdaptSettings(trials=args.trials, seed=args.seed, goals=args.goals, budget=args.budget,
                             every=args.every, min_taps=args.min_taps, rate_hz=args.rate, planner=kind)
    result, written = run_reported(args, out, "adapt", lambda bar: run_adapt(setup, doc, settings, args.workers, bar),
                                   write_report, lambda rec, r: log_adaptation(rec, r, report_text(r)))
    if args.json:
        emit_json(to_dict(result))
        return 0
    s = summaries(result)
    print(f"{'arm':9s} {'success':>8s} {'taps/goal':>10s} {'last goal':>10s} {'pos err':>8s} {f'>={AFTER}':>6s} "
          f"{'rot err':>8s} {f'>={AFTER}':>6s}")
    for arm in result.arms:
        a = s[arm]
        print(f"{arm:9s} {100 * a.success_rate:7.0f}% {a.taps_mean:10.2f} {a.taps_by_goal[-1]:10.2f} "  # n/a: no tap
              f"{percent(a.overall['position']):>8s} {percent(a.after['position']):>6s} "
              f"{percent(a.overall['rotation']):>8s} {percent(a.after['rotation']):>6s}")
    t = targets(s)
    print("targets  " + ", ".join(f"{k} {v:.2f}" for k, v in t.items() if math.isfinite(v)))
    return print_written(args, written)
