"""Measured data: the experiment format (``experiment.yaml`` plus one CSV of poses per trial).

The folder's ``experiment.yaml``::

    name: aluminium-disk-on-formica
    object: {shape: disk, radius: 0.04, mass: 0.15, height: 0.011}   # the problem files' blocks:
    surface: {mu: 0.25}                                             # the nominal model
    striker: {mass: 0.05, mu: 0.3, restitution: 0.5}                # or null when no trial has a tap
    rate_hz: 500
    trials:
      - id: trial_000
        file: trial_000.csv
        tap:
          point: [-0.04, 0.0]           # contact point, object frame (from the footprint centre), m
          normal: [1.0, 0.0]            # unit contact normal into the object, object frame
          striker_velocity: [0.4, 0.1]  # striker velocity just before impact, world frame, m/s
          time: 0.0                     # impact time on the CSV's clock, s
      - id: toss_017
        file: toss_017.csv
        tap: null                       # no tap known: only the slide is diagnosed
        slide_start: 0.0                # from here on the object slides flat on the table

Each CSV has the header ``t,x,y,theta`` (s, m, m, rad; further columns are ignored): the
world-frame pose of the footprint centre from before the impact until after rest. The object
frame of a tapped trial is its pose at rest before the tap. Optional top-level keys ``source``
and ``description`` (text) are kept; any other key is an error naming it.

Errors are :class:`~taptraj.errors.ConfigError` with one line naming the file and the key path
or the CSV row (the header is row 1): a missing column, a value that is not a finite number,
time not increasing, too few samples before the impact (``MIN_BEFORE``) or in the slide
(``MIN_SLIDE``), a missing trial file, a striker that does not approach the object. With
``skip_bad`` a bad trial is left out and reported in :attr:`Experiment.skipped` (the command
prints a warning for each), never silently.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import Field, field_validator, model_validator

from taptraj.config import (Block, ObjectSpec, Real, StrikerSpec, SurfaceSpec, build_body, build_device, read_yaml,
                            validate)
from taptraj.errors import ConfigError
from taptraj.model.effects import Model
from taptraj.geometry import rotation
from taptraj.model.slider import Slider

#: samples needed before the impact (the rest pose and the object frame) and in the slide
MIN_BEFORE = 3
MIN_SLIDE = 4
#: fewest good trials a diagnosis works with (cross-validation needs a few per fold)
MIN_TRIALS = 6

Number = Real()  # finite, not a boolean
Vec2 = tuple[Number, Number]


class TapSpec(Block):
    """One tap: contact (object frame), inward normal (object frame), striker velocity (world)."""

    point: Vec2 = Field(description="m, contact point from the footprint centre, object frame")
    normal: Vec2 = Field(description="unit contact normal into the object, object frame")
    striker_velocity: Vec2 = Field(description="m/s, striker velocity just before impact, world frame")
    time: Number = Field(description="s, impact time on the CSV's clock")

    @field_validator("normal")
    @classmethod
    def _unit(cls, v):
        n = math.hypot(*v)
        if not (math.isfinite(n) and n > 1e-9):
            raise ValueError("must be a non-zero vector")
        if abs(n - 1) > 1e-3:
            raise ValueError(f"must be a unit vector (has length {n:.4g})")
        return (v[0] / n, v[1] / n)

    @field_validator("point", "striker_velocity")
    @classmethod
    def _finite(cls, v):
        if not all(math.isfinite(q) for q in v):
            raise ValueError("must be finite numbers")
        return v


class TrialSpec(Block):
    id: str = Field(min_length=1)
    file: str = Field(min_length=1)
    tap: TapSpec | None = None
    slide_start: Number | None = Field(None, description="s, start of the flat slide (trials without a tap)")

    @model_validator(mode="after")
    def _start(self):
        if self.tap is None and self.slide_start is None:
            raise ValueError("a trial without a tap needs slide_start (s)")
        return self


class ExperimentSpec(Block):
    name: str = Field(min_length=1)
    source: str | None = None
    description: str | None = None
    object: ObjectSpec
    surface: SurfaceSpec
    striker: StrikerSpec | None = None
    rate_hz: Real(gt=0.0) = Field(description="Hz, nominal sampling rate of the CSVs")
    trials: list[TrialSpec] = Field(min_length=1)

    @model_validator(mode="after")
    def _striker_for_taps(self):
        for i, t in enumerate(self.trials):
            if t.tap is not None and self.striker is None:
                raise ValueError(f"trials[{i}] has a tap, so the striker block cannot be null")
        ids = [t.id for t in self.trials]
        dup = sorted({i for i in ids if ids.count(i) > 1})
        if dup:
            raise ValueError(f"trial ids must be unique (repeated: {', '.join(dup)})")
        return self


@dataclass(frozen=True)
class Tap:
    """``point`` (2,) m and ``normal`` (2,) in the object frame; ``striker_velocity`` (2,) m/s
    world; ``time`` s on the trial's clock."""

    point: np.ndarray
    normal: np.ndarray
    striker_velocity: np.ndarray
    time: float

    def to_dict(self) -> dict:
        return {"point": self.point.tolist(), "normal": self.normal.tolist(),
                "striker_velocity": self.striker_velocity.tolist(), "time": self.time}


@dataclass(frozen=True, eq=False)
class Trial:
    """One trial's samples: ``t`` (N,) s and ``pose`` (N, 3) footprint-centre poses (m, m, rad,
    world); ``start`` the time (s) the slide starts (the impact, or ``slide_start``);
    ``rest_pose`` (3,) the pose before the tap (tapped trials only)."""

    id: str
    file: Path
    t: np.ndarray
    pose: np.ndarray
    tap: Tap | None
    start: float
    rest_pose: np.ndarray | None = None

    @property
    def slide_mask(self) -> np.ndarray:
        return self.t >= self.start


@dataclass(frozen=True, eq=False)
class Experiment:
    """A loaded experiment: the nominal :class:`~taptraj.model.effects.Model`, the good trials,
    and the ``skipped`` ones as ``(id, reason)``."""

    name: str
    path: Path
    model: Model
    rate_hz: float
    trials: list[Trial]
    skipped: list[tuple[str, str]] = field(default_factory=list)

    @property
    def tapped(self) -> bool:
        return any(t.tap is not None for t in self.trials)


def load_experiment(folder: str | Path, skip_bad: bool = False, allow_outside: bool = False) -> Experiment:
    """Load and check an experiment folder; ConfigError (one line) for bad data.

    With ``skip_bad`` a trial whose CSV or tap is bad is skipped and listed in
    ``Experiment.skipped``; errors in ``experiment.yaml``'s blocks are always fatal. Trial files,
    and experiment.yaml itself, must lie inside the folder (:func:`trial_path`; a link leaving it
    is refused) unless ``allow_outside``.
    """
    folder = Path(folder)
    try:
        is_folder, has_yaml = folder.is_dir(), (folder / "experiment.yaml").is_file()
    except (OSError, ValueError) as e:  # a name too long, a NUL
        raise ConfigError(f"{folder}: not an experiment folder ({getattr(e, 'strerror', None) or e})") from None
    if not is_folder:
        raise ConfigError(f"{folder}: not an experiment folder (no such directory)")
    yml = folder / "experiment.yaml"
    if not has_yaml:
        raise ConfigError(f"{folder}: no experiment.yaml")
    if not allow_outside and not yml.resolve().is_relative_to(folder.resolve()):
        raise ConfigError(f"{yml}: a link to {yml.resolve()}, outside the experiment folder "
                          "(--allow-outside reads it anyway)")
    spec = validate(ExperimentSpec, read_yaml(yml), str(yml))
    body = build_body(spec.object, str(yml))
    s = spec.surface
    slider = Slider(body, s.mu, s.torque_scale, s.g)
    striker = build_device(spec.striker).striker if spec.striker is not None else None
    model = Model(slider, striker)
    trials, skipped = [], []
    for i, ts in enumerate(spec.trials):
        try:
            trials.append(_load_trial(folder, yml, i, ts, model, allow_outside))
        except ConfigError as e:
            if not skip_bad:
                raise
            skipped.append((ts.id, str(e)))
    if len(trials) < MIN_TRIALS:
        raise ConfigError(f"{yml}: {len(trials)} good trial(s), need at least {MIN_TRIALS}"
                          + (f" ({len(skipped)} skipped)" if skipped else ""))
    return Experiment(spec.name, folder, model, spec.rate_hz, trials, skipped)


def rest_before(t, pose, t_tap: float) -> np.ndarray:
    """The rest pose (3,) before a tap at ``t_tap`` (s): the median of each coordinate of the
    samples ``pose`` (n, 3) taken at times ``t`` (n,) before it."""
    return np.median(np.asarray(pose, float)[np.asarray(t) < t_tap], axis=0)


def read_poses(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """``t`` (N,) and poses (N, 3) from a ``t,x,y,theta`` CSV; ConfigError naming the row."""
    try:
        fh = open(path, newline="", encoding="utf-8-sig")  # a spreadsheet's byte-order mark is not in the header
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except OSError as e:
        raise ConfigError(f"{path}: cannot read ({e.__class__.__name__})") from None
    rows = csv.reader(fh)
    try:
        with fh:
            return _poses(path, rows)
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: {_bad_byte(path)}: not UTF-8 text") from None
    except csv.Error as e:  # a field longer than the csv module takes
        raise ConfigError(f"{path}: row {rows.line_num}: not a t,x,y,theta row ({e})") from None


NEWLINE = b"\n"


def _bad_byte(path: Path) -> str:
    """Where the first byte that is not UTF-8 lies: ``row N`` (1-based, the header is row 1)."""
    data = path.read_bytes()
    try:
        data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        return f"row {data[:e.start].count(NEWLINE) + 1}"
    return "a row"


def _poses(path: Path, rows) -> tuple[np.ndarray, np.ndarray]:
    """The rows of :func:`read_poses`' CSV reader, checked: ``(t, poses)``."""
    header = next(rows, None)
    if header is None:
        raise ConfigError(f"{path}: empty file (expected the header t,x,y,theta)")
    names = [h.strip() for h in header]
    cols = []
    for key in ("t", "x", "y", "theta"):
        if key not in names:
            raise ConfigError(f"{path}: row 1: missing column {key!r} (the header must hold t,x,y,theta)")
        cols.append(names.index(key))
    data = []
    for r, row in enumerate(rows, start=2):
        if not row or all(not c.strip() for c in row):
            continue
        vals = []
        for key, c in zip(("t", "x", "y", "theta"), cols):
            if c >= len(row):
                raise ConfigError(f"{path}: row {r}: missing value for {key}")
            try:
                v = float(row[c])
            except ValueError:
                raise ConfigError(f"{path}: row {r}: {key} = {row[c]!r} is not a number") from None
            if not math.isfinite(v):
                raise ConfigError(f"{path}: row {r}: {key} = {row[c]!r} is not a finite number")
            vals.append(v)
        if data and vals[0] <= data[-1][0]:
            raise ConfigError(f"{path}: row {r}: time t = {vals[0]:g} s does not increase "
                              f"(previous {data[-1][0]:g} s)")
        data.append(vals)
    a = np.array(data, dtype=float).reshape(-1, 4)
    return a[:, 0], a[:, 1:]


def trial_path(folder: Path, name: str, where: str, allow_outside: bool = False) -> Path:
    """The trial file ``name`` of the experiment in ``folder``: a relative path that stays inside
    the folder, symbolic links resolved (a shared folder never makes taptraj read files outside
    it); with ``allow_outside`` any path. ConfigError naming ``where`` otherwise."""
    path = folder / name
    if allow_outside:
        return path
    if Path(name).is_absolute() or ".." in Path(name).parts:
        why = "an absolute path" if Path(name).is_absolute() else "a path with '..'"
        raise ConfigError(f"{where}: {name}: {why}; trial files must lie inside the experiment folder "
                          "(--allow-outside reads it anyway)")
    try:
        exists = path.exists()
    except (OSError, ValueError) as e:  # a name too long, a NUL
        raise ConfigError(f"{where}: {name}: unusable file name ({getattr(e, 'strerror', None) or e})") from None
    if exists and not path.resolve().is_relative_to(folder.resolve()):
        raise ConfigError(f"{where}: {name}: a link to {path.resolve()}, outside the experiment folder "
                          "(--allow-outside reads it anyway)")
    return path


def _load_trial(folder: Path, yml: Path, i: int, ts: TrialSpec, model: Model, allow_outside: bool = False) -> Trial:
    where = f"{yml}: trials[{i}]"
    path = trial_path(folder, ts.file, f"{where}.file", allow_outside)
    try:
        is_file = path.is_file()
    except (OSError, ValueError) as e:  # with --allow-outside: a name too long, a NUL
        raise ConfigError(f"{where}.file: {ts.file}: unusable file name ({getattr(e, 'strerror', None) or e})") from None
    if not is_file:
        raise ConfigError(f"{where}.file: {ts.file}: no such file")
    t, pose = read_poses(path)
    if ts.tap is None:
        start = float(ts.slide_start)
        n_slide = int(np.sum(t >= start))
        if n_slide < MIN_SLIDE:
            raise ConfigError(f"{path}: {n_slide} sample(s) from slide_start = {start:g} s on (need at least {MIN_SLIDE})")
        return Trial(ts.id, path, t, pose, None, start)
    tp = ts.tap
    tap = Tap(np.array(tp.point, float), np.array(tp.normal, float), np.array(tp.striker_velocity, float), tp.time)
    n_before = int(np.sum(t < tap.time))
    if n_before < MIN_BEFORE:
        raise ConfigError(f"{path}: {n_before} sample(s) before the impact at t = {tap.time:g} s "
                          f"(need at least {MIN_BEFORE})")
    n_slide = int(np.sum(t >= tap.time))
    if n_slide < MIN_SLIDE:
        raise ConfigError(f"{path}: {n_slide} sample(s) after the impact at t = {tap.time:g} s "
                          f"(need at least {MIN_SLIDE})")
    rest = rest_before(t, pose, tap.time)
    fp = model.slider.body.footprint
    if not fp.contains(0.95 * tap.point[None, :])[0] or fp.contains(1.05 * tap.point[None, :])[0]:
        raise ConfigError(f"{where}.tap.point: {tap.point.tolist()} is not on the object's boundary")
    n_world = rotation(rest[2]) @ tap.normal
    approach = float(tap.striker_velocity @ n_world)
    if not approach > 0:
        raise ConfigError(f"{where}.tap.striker_velocity: the striker is not approaching the object "
                          f"(velocity along the inward normal {approach:+.4g} m/s)")
    return Trial(ts.id, path, t, pose, tap, tap.time, rest)
