"""``taptraj diagnose`` (where the model misses measured trials, which effect, how far it closes)
and ``taptraj synth`` (write a synthetic experiment with a hidden effect)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from taptraj.cli.common import (MAX_RATE, add_command, atomic_output, claim_files, claim_folder, count, emit_json,
                                new_file, open_recording, output_file, real, recording_note, refuse_replacing)
from taptraj.errors import ConfigError, TaptrajError


#: command-line ranges: cross-validation folds, bootstrap replicates, synthetic trials
MAX_FOLDS = 100
MAX_REPLICATES = 1000
MAX_SYNTH_TRIALS = 10_000


def register(sub) -> None:
    p = add_command(
        sub, "diagnose", shared=("json", "rrd", "spawn", "force", "seed", "workers"), timed=False,
        help="diagnose the sim-to-real gap of an experiment folder",
        description="Where the nominal model misses the measured trials (impact or sliding stage, channel), "
                    "which catalogue effect causes it, and how far adding it closes the gap on held-out trials.",
    )
    p.add_argument("folder", help="experiment folder (experiment.yaml and one CSV per trial)")
    p.add_argument("--report", type=new_file, metavar="PATH",
                   help="write a Markdown report with PNG figures beside it (PATH_<figure>.png)")
    p.add_argument("--write-model", type=output_file(".yaml", ".yml"), metavar="FILE.yaml",
                   help="write the calibrated model: the experiment's nominal blocks plus the identified effect(s) "
                        "with their fitted values (refused when the verdict is unexplained)")
    p.add_argument("--skip-bad", action="store_true", help="skip bad trials with a warning instead of stopping")
    p.add_argument("--allow-outside", action="store_true",
                   help="read trial files outside the folder (absolute paths, '..', links leaving it)")
    p.add_argument("--folds", type=count(2, MAX_FOLDS, "the number of folds"), default=5,
                   help=f"cross-validation folds, 2 to {MAX_FOLDS} (default 5)")
    p.add_argument("--replicates", type=count(4, MAX_REPLICATES, "the number of replicates"), default=16,
                   help=f"bootstrap experiments for the null distributions, 4 to {MAX_REPLICATES} (default 16)")
    p.set_defaults(run=run_diagnose, time_limit=None)

    q = add_command(
        sub, "synth", shared=("json", "force", "seed"), timed=False,
        help="write a synthetic experiment whose truth hides one effect",
        description="Simulate trials with a truth model (the nominal model of FILE plus one effect), mu scatter "
                    "and pose noise, and write them in the experiment format (the label goes to truth.json only).",
    )
    q.add_argument("out", type=Path, help="folder to write (must not exist, or be empty, unless --force)")
    q.add_argument("--problem", required=True, metavar="FILE",
                   help="YAML file with object:, surface: and (for taps) striker: blocks: the nominal model")
    q.add_argument("--effect", action="append", default=[], metavar="NAME",
                   help="a hidden effect (repeat for two at once): a catalogue name, table_tilt, friction_patch, "
                        "striker_mass, camera_latency, camera_scale, or none (the default)")
    q.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="a truth parameter of the effect that has it, or EFFECT.NAME=VALUE (default: a typical "
                        "magnitude)")
    q.add_argument("--trials", type=count(1, MAX_SYNTH_TRIALS, "the number of trials"), default=30,
                   help=f"number of trials, at most {MAX_SYNTH_TRIALS} and at least what diagnose needs (6) "
                        "(default 30)")
    q.add_argument("--no-tap", action="store_true", help="slides from random twists instead of taps")
    q.add_argument("--rate", type=real(0.0, MAX_RATE, "Hz", lo_open=True), default=500.0, metavar="HZ",
                   help=f"sampling rate, at most {MAX_RATE:g} Hz (default 500)")
    q.add_argument("--noise-position", type=real(0.0, 0.1, "m"), default=1e-4, metavar="M",
                   help="pose noise, 0 to 0.1 m (default 1e-4)")
    q.add_argument("--noise-theta", type=real(0.0, 1.0, "rad"), default=math.radians(0.1), metavar="RAD",
                   help="heading noise, 0 to 1 rad (default 0.1 degree)")
    q.add_argument("--scatter", type=real(0.0, 1.0), default=0.03,
                   help="relative trial-to-trial scatter of mu, 0 to 1 (default 0.03)")
    q.add_argument("--speed", nargs=2, type=real(0.0, 10.0, "m/s", lo_open=True), default=(0.2, 0.45),
                   metavar=("MIN", "MAX"), help="range of the centre-of-mass speeds the taps aim for, m/s "
                   "(default 0.2 0.45; v^2 / (2 mu g) is the tap's length in translation)")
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
    from taptraj.diagnosis.diagnose import diagnose
    from taptraj.diagnosis.result import DiagnoseSettings
    from taptraj.diagnosis.experiment import load_experiment
    from taptraj.diagnosis.report import figure_paths, summary_lines, write_report

    if args.workers < 1:
        raise TaptrajError(f"--workers: must be >= 1 (got {args.workers})")
    if args.folds < 2:
        raise TaptrajError(f"--folds: must be >= 2 (got {args.folds})")
    if args.report is not None:  # the report itself is checked before the run; its figures beside it here
        claim_files(list(figure_paths(args.report).values()), args.force)
    exp = load_experiment(args.folder, skip_bad=args.skip_bad, allow_outside=args.allow_outside)
    outputs = {"--report": args.report, "--write-model": args.write_model, "--rrd": args.rrd}
    if args.report is not None:
        outputs.update({"--report's figure": p for p in figure_paths(args.report).values()})
    refuse_replacing(outputs, [Path(args.folder) / "experiment.yaml"] + [t.file for t in exp.trials])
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
    if args.write_model is not None:
        _write_model(args.folder, d, args.write_model)
    out = d.to_dict()
    if args.write_model is not None:
        out["model"] = str(args.write_model)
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
        if args.write_model is not None:
            lines.append(f"model        {args.write_model} (loads in slide, inverse, tap, cone; add start, goal, tolerance for solve, experiment)")
        if recording_note(args):
            lines.append(recording_note(args))
        print("\n".join(lines))
    return 0


def _write_model(folder, d, path: Path) -> None:
    """The calibrated model file of diagnosis ``d`` (TaptrajError if the verdict is unexplained)."""
    from taptraj.config import read_yaml
    from taptraj.diagnosis.model_file import calibration_of, model_document

    text = model_document(read_yaml(Path(folder) / "experiment.yaml"), calibration_of(d), str(folder))
    with atomic_output(path) as tmp:
        tmp.write_text(text)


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


def _effects(names: list[str], params: dict[str, float]) -> list[tuple[str, dict]]:
    """``--effect`` names with their ``--param`` values (``NAME`` goes to the one effect that has it)."""
    from taptraj.config import slider_from_blocks
    from taptraj.diagnosis.synth import OUT_OF_CATALOGUE
    from taptraj.model.effects import Model, effect
    from taptraj.model.impact import Striker

    probe = Model(slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3}), Striker())
    names = [n for n in names if n != "none"]
    if len(set(names)) != len(names):
        raise TaptrajError(f"--effect: each effect at most once (got {', '.join(names)})")
    known = {}
    for n in names:
        if n in OUT_OF_CATALOGUE:
            known[n] = set(OUT_OF_CATALOGUE[n].defaults)
            continue
        try:
            e = effect(n)
        except ValueError as err:
            raise TaptrajError(f"--effect: {err}; or one of {', '.join(OUT_OF_CATALOGUE)}") from None
        known[n] = {p.name for p in e.parameters(probe)}
    values: dict[str, dict] = {n: {} for n in names}
    for key, v in params.items():
        owner, dot, pname = key.rpartition(".")
        owners = [owner] if dot else [n for n in names if pname in known[n]]
        if not names:
            raise TaptrajError("--param needs --effect")
        if len(owners) != 1 or owners[0] not in known or pname not in known[owners[0]]:
            raise TaptrajError(f"--param {key}: not a parameter of {' or '.join(names)}" if len(owners) < 2 else
                               f"--param {key}: ambiguous, write EFFECT.{pname}=VALUE")
        values[owners[0]][pname] = v
    return [(n, values[n]) for n in names]


def run_synth(args: argparse.Namespace) -> int:
    from taptraj.config import read_problem
    from taptraj.diagnosis.experiment import MIN_TRIALS, load_experiment
    from taptraj.diagnosis.synth import SynthSettings, synthesize

    claim_folder(args.out, "OUT", args.force, inputs=(args.problem,))
    if args.trials < MIN_TRIALS:
        raise TaptrajError(f"--trials: must be >= {MIN_TRIALS}, the fewest diagnose works with (got {args.trials})")
    for flag, v in (("--rate", args.rate), ("--noise-position", args.noise_position + 1e-300),
                    ("--noise-theta", args.noise_theta + 1e-300), ("--scatter", args.scatter + 1e-300)):
        if not (math.isfinite(v) and v > 0):
            raise TaptrajError(f"{flag}: must be a positive number (got {v:g})")
    doc = read_problem(args.problem)
    blocks = {k: doc.get(k) for k in ("object", "surface", "striker")}
    for k in ("object", "surface") + (() if args.no_tap else ("striker",)):
        if blocks[k] is None:
            raise ConfigError(f"{args.problem}: {k}: missing" + (" (or pass --no-tap)" if k == "striker" else ""))
    effects = _effects(args.effect, _params(args.param))
    if args.speed[0] > args.speed[1]:
        raise TaptrajError(f"--speed: MIN {args.speed[0]:g} is above MAX {args.speed[1]:g}")
    settings = SynthSettings(trials=args.trials, rate_hz=args.rate, noise_position=args.noise_position,
                             noise_theta=args.noise_theta, mu_scatter=args.scatter, taps=not args.no_tap,
                             speed=tuple(args.speed))
    if args.engine == "mujoco" and effects:
        raise TaptrajError("--engine mujoco: the truth is MuJoCo's physics; drop --effect")
    try:
        if args.engine == "mujoco":
            from taptraj.diagnosis.mujoco_engine import synthesize_mujoco

            case = synthesize_mujoco(args.out, blocks, settings, seed=args.seed, where=str(args.problem))
        else:
            case = synthesize(args.out, blocks, effects, settings, seed=args.seed, where=str(args.problem))
    except ValueError as e:
        raise TaptrajError(str(e)) from None
    try:  # write only what diagnose can read (e.g. enough samples per trial at this --rate)
        load_experiment(case.folder)
    except ConfigError as e:
        raise TaptrajError(f"the synthetic experiment is not one diagnose can use at --rate {args.rate:g} Hz "
                           f"({e}); nothing written") from None
    out = {"folder": str(case.folder), "trials": settings.trials, "effects": [
        {"name": n, "params": v} for n, v in case.effects], "seed": args.seed, "engine": args.engine}
    if args.json:
        emit_json(out)
    else:
        hidden = ", ".join(f"{n} {v}" for n, v in case.effects) or "none"
        print(f"wrote        {case.folder}/experiment.yaml and {settings.trials} trial CSVs "
              f"(hidden effect: {hidden}; label in truth.json)")
    return 0
