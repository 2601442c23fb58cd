"""``taptraj diagnose`` (where the model misses measured trials, which effect, how far it closes)
and ``taptraj synth`` (write a synthetic experiment with a hidden effect)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from taptraj.cli.common import (MAX_RATE, add_command, count, emit_json, new_file, open_recording, real,
                                recording_note, refuse_overwrite)
from taptraj.errors import ConfigError, TaptrajError


#: command-line ranges: cross-validation folds, bootstrap replicates, synthetic trials
MAX_FOLDS = 100
MAX_REPLICATES = 1000
MAX_SYNTH_TRIALS = 10_000


def register(sub) -> None:
    p = add_command(
        sub, "diagnose", shared=("json", "rrd", "spawn", "force", "seed", "workers"),
        help="diagnose the sim-to-real gap of an experiment folder",
        description="Where the nominal model misses the measured trials (impact or sliding stage, channel), "
                    "which catalogue effect causes it, and how far adding it closes the gap on held-out trials.",
    )
    p.add_argument("folder", help="experiment folder (experiment.yaml and one CSV per trial)")
    p.add_argument("--report", type=new_file, metavar="PATH",
                   help="write a Markdown report with PNG figures beside it (PATH_<figure>.png)")
    p.add_argument("--skip-bad", action="store_true", help="skip bad trials with a warning instead of stopping")
    p.add_argument("--folds", type=count(2, MAX_FOLDS, "the number of folds"), default=5,
                   help=f"cross-validation folds, 2 to {MAX_FOLDS} (default 5)")
    p.add_argument("--replicates", type=count(4, MAX_REPLICATES, "the number of replicates"), default=16,
                   help=f"bootstrap experiments for the null distributions, 4 to {MAX_REPLICATES} (default 16)")
    p.set_defaults(run=run_diagnose, time_limit=None)

    q = add_command(
        sub, "synth", shared=("json", "force", "seed"),
        help="write a synthetic experiment whose truth hides one effect",
        description="Simulate trials with a truth model (the nominal model of FILE plus one effect), mu scatter "
                    "and pose noise, and write them in the experiment format (the label goes to truth.json only).",
    )
    q.add_argument("out", type=Path, help="folder to write (must not exist, or be empty, unless --force)")
    q.add_argument("--problem", required=True, metavar="FILE",
                   help="YAML file with object:, surface: and (for taps) striker: blocks: the nominal model")
    q.add_argument("--effect", default="none", metavar="NAME",
                   help="the hidden effect: a catalogue name, table_tilt, or none (default)")
    q.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="a truth parameter of the effect (default: a typical magnitude)")
    q.add_argument("--trials", type=count(1, MAX_SYNTH_TRIALS, "the number of trials"), default=30,
                   help=f"number of trials, 1 to {MAX_SYNTH_TRIALS} (default 30)")
    q.add_argument("--no-tap", action="store_true", help="slides from random twists instead of taps")
    q.add_argument("--rate", type=real(0.0, MAX_RATE, "Hz", lo_open=True), default=500.0, metavar="HZ",
                   help=f"sampling rate, at most {MAX_RATE:g} Hz (default 500)")
    q.add_argument("--noise-position", type=real(0.0, 0.1, "m"), default=1e-4, metavar="M",
                   help="pose noise, 0 to 0.1 m (default 1e-4)")
    q.add_argument("--noise-theta", type=real(0.0, 1.0, "rad"), default=math.radians(0.1), metavar="RAD",
                   help="heading noise, 0 to 1 rad (default 0.1 degree)")
    q.add_argument("--scatter", type=real(0.0, 1.0), default=0.03,
                   help="relative trial-to-trial scatter of mu, 0 to 1 (default 0.03)")
    q.add_argument("--engine", choices=["taptraj", "mujoco"], default="taptraj",
                   help="the truth simulator (mujoco: an independent physics engine, needs the mujoco extra)")
    q.set_defaults(run=run_synth, time_limit=None)


class _Progress:
    """A tqdm bar on stderr (hidden when stderr is not a terminal)."""

    def __init__(self, desc: str):
        from tqdm import tqdm

        self.bar = tqdm(total=1, desc=desc, file=sys.stderr, disable=None, leave=False)

    def __call__(self, done, total, what=""):
        if self.bar.total != total:
            self.bar.total = total
        self.bar.n = done
        self.bar.set_postfix_str(what)
        self.bar.refresh()

    def close(self):
        self.bar.close()


def run_diagnose(args: argparse.Namespace) -> int:
    from taptraj.diagnosis.diagnose import DiagnoseSettings, diagnose
    from taptraj.diagnosis.experiment import load_experiment
    from taptraj.diagnosis.report import figure_paths, summary_lines, write_report

    if args.workers < 1:
        raise TaptrajError(f"--workers: must be >= 1 (got {args.workers})")
    if args.folds < 2:
        raise TaptrajError(f"--folds: must be >= 2 (got {args.folds})")
    if args.report is not None:
        for f in [args.report, *figure_paths(args.report).values()]:
            refuse_overwrite(f, args.force)
        if not args.report.parent.is_dir():
            raise TaptrajError(f"--report {args.report}: directory {args.report.parent} does not exist")
    exp = load_experiment(args.folder, skip_bad=args.skip_bad)
    settings = DiagnoseSettings(folds=args.folds, seed=args.seed, workers=args.workers, replicates=args.replicates,
                                skip_bad=args.skip_bad)
    with open_recording(args, "diagnose") as rec:
        bar = _Progress("diagnose")
        try:
            d = diagnose(exp, settings, progress=bar)
        finally:
            bar.close()
        for tid, why in d.skipped:
            print(f"taptraj diagnose: warning: skipping trial {tid}: {why}", file=sys.stderr)
        if rec is not None:
            from taptraj.diagnosis.record import log_diagnosis

            log_diagnosis(rec, d)
        written = write_report(d, args.report) if args.report is not None else []
    out = d.to_dict()
    if args.report is not None:
        out["report"] = str(args.report)
    if args.rrd is not None:
        out["recording"] = str(args.rrd)
    if args.json:
        emit_json(out)
    else:
        lines = summary_lines(d)
        if written:
            lines.append(f"report       {args.report} (+ {len(written) - 1} figures)")
        if recording_note(args):
            lines.append(recording_note(args))
        print("\n".join(lines))
    return 0


def _params(items: list[str]) -> dict[str, float]:
    out = {}
    for it in items:
        name, eq, value = it.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise TaptrajError(f"--param {it!r}: expected NAME=VALUE with a number") from None
        if not eq or not name.strip():
            raise TaptrajError(f"--param {it!r}: expected NAME=VALUE")
    return out


def run_synth(args: argparse.Namespace) -> int:
    from taptraj.config import read_problem
    from taptraj.diagnosis.synth import SynthSettings, synthesize
    from taptraj.model.effects import effect

    if args.out.exists() and (not args.out.is_dir() or any(args.out.iterdir())) and not args.force:
        raise TaptrajError(f"{args.out}: exists and is not empty; refusing to overwrite (pass --force or choose "
                           "another folder)")
    if args.trials < 1:
        raise TaptrajError(f"--trials: must be >= 1 (got {args.trials})")
    for flag, v in (("--rate", args.rate), ("--noise-position", args.noise_position + 1e-300),
                    ("--noise-theta", args.noise_theta + 1e-300), ("--scatter", args.scatter + 1e-300)):
        if not (math.isfinite(v) and v > 0):
            raise TaptrajError(f"{flag}: must be a positive number (got {v:g})")
    doc = read_problem(args.problem)
    blocks = {k: doc.get(k) for k in ("object", "surface", "striker")}
    for k in ("object", "surface") + (() if args.no_tap else ("striker",)):
        if blocks[k] is None:
            raise ConfigError(f"{args.problem}: {k}: missing" + (" (or pass --no-tap)" if k == "striker" else ""))
    params = _params(args.param)
    effects = []
    if args.effect != "none":
        try:
            effect(args.effect)
        except ValueError as e:
            raise TaptrajError(f"--effect: {e}") from None
        effects = [(args.effect, params)]
    elif params:
        raise TaptrajError("--param needs --effect")
    settings = SynthSettings(trials=args.trials, rate_hz=args.rate, noise_position=args.noise_position,
                             noise_theta=args.noise_theta, mu_scatter=args.scatter, taps=not args.no_tap)
    try:
        if args.engine == "mujoco":
            from taptraj.diagnosis.mujoco_engine import synthesize_mujoco

            case = synthesize_mujoco(args.out, blocks, settings, seed=args.seed, where=str(args.problem))
        else:
            case = synthesize(args.out, blocks, effects, settings, seed=args.seed, where=str(args.problem))
    except ValueError as e:
        raise TaptrajError(str(e)) from None
    out = {"folder": str(case.folder), "trials": settings.trials, "effects": [
        {"name": n, "params": v} for n, v in case.effects], "seed": args.seed, "engine": args.engine}
    if args.json:
        emit_json(out)
    else:
        hidden = ", ".join(f"{n} {v}" for n, v in case.effects) or "none"
        print(f"wrote        {case.folder}/experiment.yaml and {settings.trials} trial CSVs "
              f"(hidden effect: {hidden}; label in truth.json)")
    return 0
