"""A fuzz harness for the ``taptraj`` command line: every input answered right or refused in one line.

For each example it writes a generated YAML problem file (or raw bytes) into a scratch
directory, with some files already there (a user's files, which must survive), runs
``taptraj.cli.main`` in-process with stdout and stderr captured and a wall-clock limit, and
classifies what happened (:class:`Outcome`):

* ``ok``: exit 0, and the output is finite (every number of a ``--json`` result; no ``nan`` or
  ``inf`` in text);
* ``refused``: exit 2 with exactly one line on stderr and no traceback;
* anything else is a failure: ``internal`` (exit 1, a bug reported on one line), ``escaped``
  (an exception or a traceback got out), ``lines`` (exit 2 with other than one line),
  ``hang`` (over the time limit), ``nonfinite`` (exit 0 with inf/nan in the output),
  ``wrong`` (exit 0 with an answer that fails the command's own check, e.g. a ``solve`` plan
  whose verified final pose is not within the tolerance),
  ``touched`` (a file the user had changed without ``--force``, or the input changed),
  ``leftover`` (a failed run left an output or a temporary file behind), ``exit`` (another
  exit code);
* ``interrupted``: a case that sends Ctrl-C at a random instant (:class:`Interrupt`, the fault
  ``interrupt``) and gets exit code 130, exactly the line ``taptraj <command>: interrupted``
  and nothing left behind (an interrupted case may also finish first and be judged as usual).

Experiment folders may hold trial files outside the folder (an absolute path, ``..``, a link
leaving it): an answer to those is ``wrong``. Report folders (``synth``, ``experiment --out``)
may be unusable (:data:`BAD_FOLDERS`: /proc, under a file, a file), refused before any work.

The registry. :data:`COMMANDS` maps a command name to a :class:`FuzzCommand`: a strategy for
its document and one for its arguments after the file. Argument lists may hold
:class:`Out` placeholders (an output path in the scratch directory, optionally a file the user
already has; a report folder, or a report with its figures beside it) and :data:`INPUT` (the
input file's own path). A command added later joins by one entry, e.g.::

    COMMANDS["solve"] = FuzzCommand(
        "solve", documents=planning_documents(), arguments=solve_arguments(),
        outputs=(("--rrd", ".rrd"),), check=check_solve)

``check`` is what an answer must also satisfy (a solved plan's verified final pose within the
tolerance); ``diagnose`` reads a folder (its documents are :class:`Folder` s: a copy of a shipped
experiment, with bad trial data among the faults); ``synth`` and ``experiment`` place
:data:`INPUT` themselves (``input_first=False``: ``synth OUT --problem FILE``, ``experiment
KIND FILE``); the batch commands have no per-command time limit, so they give the harness
its own (``time_limit``). Every case runs in its scratch directory as the working directory,
so a default output path (``./positioning_problem``) lands there and is checked too. The short
profile (``tests/test_fuzz.py``) runs in CI; ``python bench/bench_fuzz.py`` is the long one and
prints the counts by outcome.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import math
import os
import re
import signal
import time
from dataclasses import dataclass, field
from enum import Enum
from collections.abc import Callable
from pathlib import Path

import yaml
from hypothesis import HealthCheck, Phase, given, seed, settings
from hypothesis import strategies as st

from taptraj.cli import main
from taptraj.cli.interrupts import INTERRUPTED
from taptraj.config import DOCUMENT_KEYS


class Outcome(str, Enum):
    OK = "ok"
    REFUSED = "refused"
    INTERNAL = "internal"
    ESCAPED = "escaped"
    LINES = "lines"
    HANG = "hang"
    NONFINITE = "nonfinite"
    WRONG = "wrong"
    TOUCHED = "touched"
    LEFTOVER = "leftover"
    EXIT = "exit"
    INTERRUPTED = "interrupted"  # Ctrl-C (an INTERRUPT case): exit 130, the one line, nothing left behind

    @property
    def good(self) -> bool:
        return self in (Outcome.OK, Outcome.REFUSED, Outcome.INTERRUPTED)


class OutKind(str, Enum):
    """What a command writes at an output path."""

    FILE = "file"  # one file at the path
    FOLDER = "folder"  # files inside the path (a report folder); an existing one holds a user's file
    FAMILY = "family"  # the path and siblings named after it (a report and its PATH_<figure>.png)


@dataclass(frozen=True)
class Out:
    """An output path ``name`` in the scratch directory; ``existing`` puts a user's file there
    first (inside it, for a folder); ``implicit``: not on the command line (a default the command
    picks), only expected."""

    name: str
    existing: bool = False
    kind: OutKind = OutKind.FILE
    implicit: bool = False

    def holds(self, rel: str) -> bool:
        """Whether the scratch-relative file ``rel`` is (part of) this output."""
        if not self.name:
            return False
        if rel == self.name:
            return True
        if self.kind is OutKind.FOLDER:
            return rel.startswith(self.name.rstrip("/") + "/")
        if self.kind is OutKind.FAMILY:
            stem = str(Path(self.name).with_suffix(""))
            return rel.startswith(stem + "_") and "/" not in rel[len(stem):]
        return False


@dataclass(frozen=True)
class Folder:
    """A document that is a folder: file name -> content (a dict is written as YAML, bytes and
    str as they are, a :class:`Link` as a symbolic link; ``{SCRATCH}`` in a YAML string is the
    scratch directory, a name starting ``../`` lands beside the folder). The command gets the
    folder's path as its input. ``outside``: a trial file lies outside the folder (an absolute
    path, ``..``, a link leaving it), so an answer is wrong: it must be refused."""

    files: dict
    outside: bool = False


@dataclass(frozen=True)
class Link:
    """A symbolic link to ``target`` (relative to the link's folder)."""

    target: str


INPUT = object()  # stands for the input file's path in an argument list


@dataclass(frozen=True)
class FuzzCommand:
    """A command under fuzz: its name, a strategy for documents (a dict written as YAML, or raw
    bytes), and a strategy for the argument list after the file (strings, :class:`Out`,
    :data:`INPUT`)."""

    name: str  # the command's words, e.g. "experiment positioning"
    documents: st.SearchStrategy
    arguments: st.SearchStrategy
    outputs: tuple[tuple[str, str], ...] = ()  # (option, extension) of each output file it writes
    #: the input's path goes right after the command's words; False: the arguments hold INPUT
    input_first: bool = True
    #: the harness's own time limit (s) for commands without the 60 s limit of one command (each of
    #: their slides is bounded by its evaluation budget, so an example of a few trials ends in minutes)
    time_limit: float | None = None
    #: ``check(stdout, argv) -> failure or ''``: what an answer (exit 0) must also satisfy
    check: Callable[[str, list[str]], str] | None = None
    faults: tuple = ()  # the mix of faults drawn from (default FAULTS)
    junk: tuple = ()  # argument junk beyond JUNK_TEXT (e.g. JUNK_COUNTS for commands with counts)

    def __post_init__(self):
        if not self.faults:
            object.__setattr__(self, "faults", tuple(FAULTS))


@dataclass
class Result:
    outcome: Outcome
    code: int | None
    seconds: float
    stderr: str = ""
    detail: str = ""
    argv: list[str] = field(default_factory=list)
    document: str = ""
    fault: "Fault | None" = None

    @property
    def message(self) -> str:
        """The error's text without its prefix and numbers: a key for counting kinds of refusal."""
        line = self.stderr.strip().splitlines()[-1] if self.stderr.strip() else ""
        line = re.sub(r"^taptraj \w+: (error|internal error): ", "", line)
        line = re.sub(r"/\S+", "PATH", line)
        return re.sub(r"[-+]?\d[\d.e+-]*", "N", line)[:90]


# --------------------------------------------------------------------------- values
EXTREMES = [0.0, -0.0, -1.0, 1e-300, 5e-324, 1e-12, 1e12, 1e300, 1.7e308, math.inf, -math.inf, math.nan,
            True, False, None, "abc", "1e-3", [1.0], {"a": 1}]


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Floats spread evenly in log scale over [lo, hi] (lo > 0)."""
    return st.floats(math.log(lo), math.log(hi)).map(math.exp).map(lambda x: min(max(x, lo), hi))


def number(lo: float, hi: float, *, signed: bool = False, extremes: bool = False) -> st.SearchStrategy:
    """Valid numbers in [lo, hi] (log scale), sometimes the range's ends (and junk if ``extremes``)."""
    base = log_uniform(lo, hi)
    if signed:
        base = st.tuples(base, st.booleans()).map(lambda p: -p[0] if p[1] else p[0])
    parts = [base, base, base, st.sampled_from([lo, hi])]
    if extremes:
        parts.append(st.sampled_from(EXTREMES))
    return st.one_of(*parts)


def cli_number(lo: float, hi: float, *, signed: bool = True, units: tuple[str, ...] = ()) -> st.SearchStrategy[str]:
    """Command-line text for a number: mostly in range, sometimes with a unit, sometimes junk."""
    def fmt(x: float, unit: str) -> str:
        return f"{x:.6g}{unit}"

    return st.builds(fmt, number(lo, hi, signed=signed), st.sampled_from(("",) + units))


JUNK_TEXT = ["nan", "inf", "-inf", "1e999", "abc", "", "1e-400", "3dog", "--json", "0x10", "1e308", "-1e308",
             "5e-324", "1e-320", "0", "-0"]


def _slots(x):
    """(container, key) of every leaf value in nested dicts and lists."""
    items = x.items() if isinstance(x, dict) else enumerate(x) if isinstance(x, list) else ()
    for k, v in items:
        if isinstance(v, (dict, list)) and v:
            yield from _slots(v)
        keep = (isinstance(v, str) and v.startswith("--")) or v is INPUT or (  # keep the option names, the
            isinstance(v, Out) and (v.kind is not OutKind.FILE or v.implicit))  # input and the reports (any
        # name is a valid report path: junk there would be a request, not a fault)
        if not keep:
            yield x, k


# --------------------------------------------------------------------------- documents
def _point_in(radius: float) -> st.SearchStrategy:
    return st.tuples(st.floats(0, 2 * math.pi), st.floats(0, 0.95)).map(
        lambda p: [radius * p[1] * math.cos(p[0]), radius * p[1] * math.sin(p[0])])


@st.composite
def objects(draw) -> dict:
    shape = draw(st.sampled_from(["disk", "disk", "square", "rectangle", "polygon"]))
    size = draw(number(1e-6, 10.0))
    obj: dict = {"shape": shape, "mass": draw(number(1e-6, 1e4))}
    r = max(size, 1e-5)
    if shape in ("disk", "hexagon"):
        obj["radius"] = size
    elif shape == "square":
        obj["side"] = size
    elif shape == "rectangle":  # sides within 300:1 (the limit is 500:1) and the width at least 1 um
        obj["length"], obj["width"] = size, max(size * draw(log_uniform(1 / 300, 1.0)), 1e-6)
    else:
        k = draw(st.integers(3, 8))
        jitter = draw(st.lists(st.floats(0.1, 0.9), min_size=k, max_size=k))
        angles = [2 * math.pi * (i + f) / k for i, f in enumerate(jitter)]
        off = draw(st.sampled_from([0.0, 0.0, 5.0])) if r < 4.9 else 0.0
        obj["vertices"] = [[off + r * math.cos(a), off + r * math.sin(a)] for a in angles]
    if draw(st.integers(0, 3)) == 0:
        obj["com"] = draw(_point_in(r * 0.5))
    if draw(st.integers(0, 3)) == 0:
        second_moment = {"disk": r * r / 2, "square": r * r / 6, "rectangle": (r * r + obj.get("width", r) ** 2) / 12,
                         "polygon": r * r / 4}[shape]  # the polygon's is about r^2 / 4: near enough
        obj["inertia"] = draw(number(0.03, 30.0)) * obj["mass"] * second_moment
    if draw(st.integers(0, 2)) == 0:
        obj["height"] = draw(number(1e-6, 10.0))
    support = draw(st.integers(0, 4))
    if support == 1 and shape == "disk":
        obj["support"] = {"kind": "ring", "inner_radius": max(draw(st.floats(0.01, 0.99)) * r, 1e-6)}
    elif support == 2:
        inner = r if shape == "disk" else r * 0.5 * (min(obj.get("width", r), r) / r if shape == "rectangle" else 0.5)
        pts = draw(st.lists(_point_in(inner), min_size=3, max_size=draw(st.sampled_from([4, 8, 40]))))
        obj["support"] = {"kind": "points", "points": pts}
        if draw(st.integers(0, 3)) == 0:  # weights that balance the COM: mirror pairs, equal weights, no COM offset
            obj["support"]["points"] = pts + [[-x, -y] for x, y in pts]
            obj["support"]["weights"] = [1.0] * (2 * len(pts))
            obj.pop("com", None)
    elif support == 3:
        obj["support"] = draw(st.sampled_from(["uniform", {"kind": "uniform", "resolution": 4}]))
    return obj


@st.composite
def surfaces(draw) -> dict:
    s: dict = {"mu": draw(number(1e-3, 10.0))}
    if draw(st.booleans()):
        s["torque_scale"] = draw(number(0.1, 10.0))
    if draw(st.integers(0, 4)) == 0:
        s["g"] = draw(number(0.1, 100.0))
    return s


@st.composite
def strikers(draw) -> dict:
    s: dict = {"mass": draw(st.one_of(number(1e-6, 1e4), st.just(math.inf))),
               "mu": draw(number(1e-3, 10.0)), "restitution": draw(number(1e-3, 1.0))}
    if draw(st.booleans()):
        s["shape"] = "flat"
        s["face_width"] = draw(number(1e-6, 0.2))
    if draw(st.booleans()):
        lo = draw(number(1e-3, 10.0))
        s["speed"] = draw(st.sampled_from([[lo, 100.0], {"min": 0.0, "max": lo}, {"max": math.inf}]))
    if draw(st.integers(0, 3)) == 0:
        s["standoff"] = draw(number(1e-6, 10.0))
    if draw(st.integers(0, 3)) == 0:
        s["resolution"] = {"position": draw(number(1e-6, 1.0)), "heading": draw(st.one_of(
            number(1e-6, math.pi), st.sampled_from(["10deg", "5 deg"])))}
    return s


JUNK_VALUES = st.one_of(st.sampled_from(EXTREMES), st.sampled_from(JUNK_TEXT))
RAW_TEXTS = [b"", b"- 1\n- 2\n", b"object: [\n", b"\x00\x01\x02", b"object: {shape: disk}\n" * 3, b"\xff\xfe",
             b"a: " + b"[" * 200 + b"]" * 200, b"object: &a [*a]\n", b"surface: {mu: 0.3, mu: 0.4}\n"]


def problem_documents(striker: bool = False) -> st.SearchStrategy[dict]:
    """Well-formed problems (object, surface and optionally striker blocks) with every number
    inside its documented range, spread in log scale; :func:`cases` adds the faults."""
    blocks = {"object": objects(), "surface": surfaces()}
    if striker:
        blocks["striker"] = strikers()
    return st.fixed_dictionaries(blocks)


# --------------------------------------------------------------------------- planning problems
PLANNER_KINDS = ["exact", "exact", "conservative", "multitap", "nlp", "robust_nlp"]


@st.composite
def planners(draw) -> dict | str:
    """A ``planner:`` block: a kind and some of its options (each within its documented range)."""
    kind = draw(st.sampled_from(PLANNER_KINDS))
    if draw(st.integers(0, 4)) == 0:
        return kind  # the shorthand
    block: dict = {"kind": kind}
    if kind in ("exact", "conservative", "multitap"):
        if draw(st.booleans()):
            block["inset"] = draw(st.floats(0.01, 0.49))
        if draw(st.integers(0, 3)) == 0:
            block["rays"] = draw(st.integers(5, 101))
        if kind == "multitap" and draw(st.booleans()):
            block["cones"] = draw(st.integers(1, 12))
        elif kind != "multitap" and draw(st.booleans()):
            block["closest_to"] = draw(st.sampled_from(["current", "goal"]))
    else:
        if draw(st.booleans()):
            block["objective"] = draw(st.sampled_from(["fewest-taps", "total-impulse", "excursion", "final-error"]))
        if draw(st.integers(0, 2)) == 0:
            block["mesh"] = {"intervals": draw(st.integers(1, 8)), "degree": draw(st.integers(1, 6))}
        if draw(st.booleans()):
            block["max_iter"] = draw(st.integers(1, 300))
        if draw(st.integers(0, 3)) == 0:
            block["hessian"] = "limited-memory"
        if draw(st.booleans()):
            block["warm_start"] = draw(st.sampled_from(["exact", "multitap", "split"]))
    return block


@st.composite
def planning_documents(draw, world: bool = False) -> dict:
    """A planning problem (tap blocks plus start, goal, tolerance, max_taps, error_model, planner)
    with the goal a fraction to a few of the object's sizes away; ``world`` adds an experiment's
    plant: and camera: blocks."""
    doc = draw(problem_documents(striker=True))
    if draw(st.integers(0, 2)) > 0 if world else draw(st.booleans()):  # the paper's tasks are on disks (the
        # multitap and robust planners and the sensitivity experiment need one); the others span every shape
        doc["object"] = {"shape": "disk", "radius": draw(number(0.01, 0.2)), "mass": draw(number(0.05, 2.0))}
    obj = doc["object"]
    size = obj.get("radius", obj.get("side", obj.get("length", 0.05)))
    if "vertices" in obj:
        size = max(math.hypot(*v) for v in obj["vertices"])
    if draw(st.booleans()):
        doc["start"] = [draw(st.floats(-size, size)), draw(st.floats(-size, size)),
                        draw(st.one_of(st.floats(-math.pi, math.pi), st.sampled_from(["0deg", "30deg"])))]
    sx, sy, st0 = doc.get("start", [0.0, 0.0, 0.0])
    st0 = 0.0 if isinstance(st0, str) else st0
    d = size * draw(log_uniform(1e-3, 5.0))
    a = draw(st.floats(-math.pi, math.pi))
    turn = draw(st.floats(-1.5, 1.5))
    doc["goal"] = [sx + d * math.cos(a), sy + d * math.sin(a),
                   draw(st.sampled_from([st0 + turn, f"{math.degrees(st0 + turn):.4f}deg"]))]
    doc["tolerance"] = {"position": size * draw(log_uniform(1e-4, 0.5)),
                        "heading": draw(st.one_of(log_uniform(1e-4, 0.5), st.sampled_from(["1deg", "5 deg"])))}
    if world:  # an experiment runs every planner on every trial (the NLP searches N = 1 .. max_taps): keep it short
        doc["max_taps"] = draw(st.integers(1, 3))
    elif draw(st.booleans()):
        doc["max_taps"] = draw(st.sampled_from([1, 2, 3, 4, 8, 8, 12, 100]))
    if draw(st.integers(0, 2)) == 0:
        doc["error_model"] = {k: draw(st.floats(0, 1 if k != "confidence" else 10, exclude_min=k == "confidence"))
                              for k in draw(st.lists(st.sampled_from(["translation", "rotation", "lateral",
                                                                      "confidence"]), unique=True))}
    if draw(st.integers(0, 4)) > 0:
        doc["planner"] = draw(planners())
    if draw(st.integers(0, 3)) == 0:
        doc["striker"]["round_to_resolution"] = True
    if world:
        if draw(st.booleans()):
            doc["plant"] = draw(plants())
        if draw(st.booleans()):
            doc["camera"] = {k: draw(st.floats(0, 0.01) if "position" in k else st.floats(0, 0.17))
                             for k in draw(st.lists(st.sampled_from(["position_noise", "heading_noise",
                                                                     "position_resolution", "heading_resolution"]),
                                                    unique=True))}
    return doc


EFFECTS = {"support_friction": {"mu": 0.35}, "torque_scale": {"scale": 1.5}, "pressure_distribution": {"rim": 0.5},
           "velocity_friction": {"beta": 0.5}, "impact_restitution": {"restitution": 0.6}, "com_offset": {}}


@st.composite
def plants(draw) -> dict:
    """A ``plant:`` block: catalogue effects (sometimes with values) and the per-tap scatter."""
    plant: dict = {}
    if draw(st.booleans()):
        names = draw(st.lists(st.sampled_from(sorted(EFFECTS)), max_size=2, unique=True))
        plant["effects"] = [{"name": n, **({"values": EFFECTS[n]} if EFFECTS[n] and draw(st.booleans()) else {})}
                            for n in names]
    if draw(st.booleans()):
        plant["scatter"] = {k: draw(st.floats(0, hi)) for k, hi in draw(st.lists(st.sampled_from(
            [("mu", 1.0), ("torque_scale", 1.0), ("striker_mu", 1.0), ("restitution", 0.5),
             ("device_position", 0.01), ("device_heading", 0.17)]), unique=True))}
    if draw(st.integers(0, 3)) == 0:
        plant["rtol"] = draw(log_uniform(1e-10, 1e-4))
    return plant


# --------------------------------------------------------------------------- experiment folders (diagnose)
EXAMPLES = Path(__file__).resolve().parents[1] / "problems" / "experiments"


def _example_folder(name: str) -> dict:
    """The shipped synthetic experiment ``name`` (problems/experiments/): file name -> content."""
    folder = EXAMPLES / name
    files: dict = {"experiment.yaml": yaml.safe_load((folder / "experiment.yaml").read_text())}
    for p in sorted(folder.glob("*.csv")):
        files[p.name] = p.read_text()
    return files


def _csv_rows(text: str) -> list[str]:
    return text.splitlines()


#: one thing wrong with a trial CSV: (name, function of the CSV's lines -> new text or bytes)
CSV_FAULTS = {
    "missing column": lambda rows: "\n".join(",".join(c for i, c in enumerate(r.split(",")) if i != 3)
                                             for r in rows),
    "renamed column": lambda rows: "\n".join(["t,x,y,heading"] + rows[1:]),
    "NaN": lambda rows: "\n".join(rows[:5] + [rows[5].rsplit(",", 1)[0] + ",nan"] + rows[6:]),
    "inf": lambda rows: "\n".join(rows[:7] + [rows[7].split(",", 1)[0] + ",inf,0,0"] + rows[8:]),
    "text": lambda rows: "\n".join(rows[:3] + [rows[3].replace(rows[3].split(",")[1], "12mm", 1)] + rows[4:]),
    "degrees": lambda rows: "\n".join(rows[:1] + [",".join(r.split(",")[:3] + [f"{math.degrees(float(r.split(',')[3])):.4f}"])
                                                  for r in rows[1:]]),
    "milliseconds": lambda rows: "\n".join(rows[:1] + [",".join([f"{1e3 * float(r.split(',')[0]):.3f}"] + r.split(",")[1:])
                                                       for r in rows[1:]]),
    "millimetres": lambda rows: "\n".join(rows[:1] + [",".join([r.split(",")[0]] + [f"{1e3 * float(q):.4f}" for q in
                                                                                      r.split(",")[1:3]] + r.split(",")[3:])
                                                      for r in rows[1:]]),
    "empty": lambda rows: "",
    "header only": lambda rows: rows[0] + "\n",
    "duplicated rows": lambda rows: "\n".join(rows[:10] + rows[5:]),
    "repeated time": lambda rows: "\n".join(rows[:4] + [rows[4]] + rows[4:]),
    "short row": lambda rows: "\n".join(rows[:6] + [rows[6].rsplit(",", 2)[0]] + rows[7:]),
    "few samples": lambda rows: "\n".join(rows[:4]),
    "huge": lambda rows: "\n".join(rows[:1] + [f"{i * 1e-5:.6f},0,0,0" for i in range(120_000)]),
    "non-UTF-8": lambda rows: ("\n".join(rows[:3]) + "\n").encode() + b"0.1,\xff\xfe,0,0\n",
    "binary": lambda rows: b"\x00\x01\x02\x03" * 64,
    "extra columns": lambda rows: "\n".join([rows[0] + ",vx,note"] + [r + ",0.0,ok" for r in rows[1:]]),
    "semicolons": lambda rows: "\n".join(r.replace(",", ";") for r in rows),
}

#: one thing wrong with the trials list of experiment.yaml
TRIAL_FAULTS = ["missing file", "duplicate id", "no tap, no slide_start", "normal not unit", "point inside",
                "striker receding", "time NaN", "few trials", "file is a folder", "rate zero",
                "absolute path", "path with ..", "link leaving", "rate true", "time true"]


@st.composite
def experiment_folders(draw) -> Folder:
    """A shipped synthetic experiment (a copy), sometimes with fewer trials or other nominal
    numbers; :func:`cases` adds the faults (:data:`CSV_FAULTS`, :data:`TRIAL_FAULTS`)."""
    files = _example_folder(draw(st.sampled_from(["clean_disk", "restitution_disk", "torque_disk"])))
    exp = files["experiment.yaml"]
    keep = draw(st.integers(6, 8))  # the fewest a diagnosis takes, and a few more
    for t in exp["trials"][keep:]:
        files.pop(t["file"])
    exp["trials"] = exp["trials"][:keep]
    if draw(st.booleans()):
        exp["surface"]["mu"] = draw(number(0.05, 2.0))
    if draw(st.integers(0, 3)) == 0:
        exp["rate_hz"] = draw(number(1.0, 1e4))
    return Folder(files)


def _data_fault(draw, doc: Folder) -> Folder:
    files = doc.files
    exp = files["experiment.yaml"]
    trials = exp["trials"]
    i = draw(st.integers(0, len(trials) - 1))
    t = trials[i]
    if draw(st.booleans()):
        name = draw(st.sampled_from(sorted(CSV_FAULTS)))
        files[t["file"]] = CSV_FAULTS[name](_csv_rows(files[t["file"]]))
        return doc
    kind = draw(st.sampled_from(TRIAL_FAULTS))
    if kind == "missing file":
        files.pop(t["file"])
    elif kind == "duplicate id":
        t["id"] = trials[(i + 1) % len(trials)]["id"]
    elif kind == "no tap, no slide_start":
        t["tap"] = None
    elif kind == "normal not unit":
        t["tap"]["normal"] = [2 * q for q in t["tap"]["normal"]]
    elif kind == "point inside":
        t["tap"]["point"] = [0.5 * q for q in t["tap"]["point"]]
    elif kind == "striker receding":
        t["tap"]["striker_velocity"] = [-q for q in t["tap"]["striker_velocity"]]
    elif kind == "time NaN":
        t["tap"]["time"] = math.nan
    elif kind == "few trials":
        exp["trials"] = trials[:3]
    elif kind == "file is a folder":
        files.pop(t["file"])
        t["file"] = "."
    elif kind in ("absolute path", "path with ..", "link leaving"):  # a good CSV, but outside the folder
        outside = "../outside.csv"
        files[outside] = files.pop(t["file"])
        if kind == "absolute path":
            t["file"] = "{SCRATCH}/outside.csv"
        elif kind == "path with ..":
            t["file"] = outside
        else:
            files[t["file"]] = Link(outside)
        return Folder(files, outside=True)
    elif kind == "rate true":
        exp["rate_hz"] = True
    elif kind == "time true":
        t["tap"]["time"] = True
    else:
        exp["rate_hz"] = 0
    return doc


class Fault(str, Enum):
    """At most one thing wrong with a generated case."""

    NONE = "none"  # a valid problem and valid arguments
    VALUE = "value"  # one value in the document replaced by junk or an extreme
    KEY = "key"  # a typo'd, extra, registered-but-unused or missing key
    RAW = "raw"  # a file that is not a problem file at all
    ARGUMENT = "argument"  # one command-line value replaced by junk text
    OUTPUT = "output"  # an output path that is a directory, the input, in no directory, ...
    DATA = "data"  # (experiment folders) a trial CSV or a trial entry that is bad
    INTERRUPT = "interrupt"  # a valid case, Ctrl-C at a random instant (see run_case)


FAULTS = [Fault.NONE] * 6 + [Fault.VALUE] * 2 + [Fault.KEY, Fault.RAW, Fault.ARGUMENT, Fault.ARGUMENT, Fault.OUTPUT,
                                                  Fault.INTERRUPT]
#: the mix for commands that read an experiment folder: bad data as often as bad values
FOLDER_FAULTS = FAULTS + [Fault.DATA] * 3


@st.composite
def cases(draw, command: "FuzzCommand"):
    """(fault, document, arguments) for ``command``: valid, or with exactly one fault. An
    INTERRUPT case ends its arguments with :class:`Interrupt` (the instant, CPU seconds)."""
    fault = draw(st.sampled_from(command.faults))
    doc = draw(command.documents)
    args = draw(command.arguments)
    # the YAML mapping a fault goes into: the document, or a folder's experiment.yaml
    target = doc.files["experiment.yaml"] if isinstance(doc, Folder) else doc
    if fault is Fault.VALUE:
        _replace_one(draw, target, JUNK_VALUES)
    elif fault is Fault.KEY:
        kind = draw(st.integers(0, 3))
        unused = sorted(set(DOCUMENT_KEYS) - set(target))
        if kind == 1 and not unused:  # a planning problem uses every registered key: a typo instead
            kind = 0
        if kind == 0:
            target[draw(st.sampled_from(["surfce", "objet", "strikr", "notes", "goall", "toleranse", "plnner"]))] = {
                "mu": 0.3}
        elif kind == 1:
            target[draw(st.sampled_from(unused))] = {"x": 1}
        elif kind == 2:
            del target[draw(st.sampled_from(sorted(target)))]
        else:
            blocks = [k for k in sorted(target) if isinstance(target[k], dict)]
            if blocks:
                block = target[draw(st.sampled_from(blocks))]
                block[draw(st.sampled_from(["radus", "colour", "mass ", "Inertia", "mu_", "knd", "max_iters"]))] = 1
    elif fault is Fault.RAW:
        raw = draw(st.sampled_from(RAW_TEXTS))
        if isinstance(doc, Folder):
            doc.files["experiment.yaml"] = raw
        else:
            doc = raw
    elif fault is Fault.ARGUMENT:
        args = _replace_one(draw, args, st.sampled_from(JUNK_TEXT + list(command.junk)))
    elif fault is Fault.OUTPUT and command.outputs:
        option, suffix = draw(st.sampled_from(command.outputs))
        args = args + draw(bad_outputs(option, suffix))
    elif fault is Fault.DATA and isinstance(doc, Folder):
        doc = _data_fault(draw, doc)
    elif fault is Fault.INTERRUPT:
        args = args + [Interrupt(draw(st.floats(0.0, 3.0)))]
    return fault, doc, args


@dataclass(frozen=True)
class Interrupt:
    """Ctrl-C after ``after`` s of the harness's CPU time (the start-up included): SIGINT sent to
    the process, as a terminal does; not an argument of the command."""

    after: float


def _replace_one(draw, x, junk):
    slots = list(_slots(x))
    if slots:
        parent, key = draw(st.sampled_from(slots))
        parent[key] = draw(junk)
    return x


# --------------------------------------------------------------------------- arguments
def _flags(*names: str) -> st.SearchStrategy[list[str]]:
    return st.lists(st.sampled_from(names), unique=True, max_size=len(names))


def _outputs(option: str, suffix: str) -> st.SearchStrategy[list]:
    """No output, a new output file, or an output onto a file the user already has."""
    return st.one_of(st.just([]), st.just([]), st.just([]),
                     st.builds(lambda e: [option, Out("out" + suffix, e == 0)], st.integers(0, 3)))


#: options whose output is a report with figures beside it (PATH and PATH-stem_<figure>.png), of any extension
REPORTS = ("--report",)


def bad_outputs(option: str, suffix: str) -> st.SearchStrategy[list]:
    """An output path that must be refused before any work (or, with --force, replace a file)."""
    kind = OutKind.FAMILY if option in REPORTS else OutKind.FILE
    return st.sampled_from([[option, Out("out.txt", kind=kind)], [option, Out("sub/out" + suffix, kind=kind)],
                            [option, INPUT], [option, Out("", kind=kind)], [option, Out("dir" + suffix, kind=kind)],
                            [option, "/proc/out" + suffix], [option, Out("out" + suffix.upper(), kind=kind)]])


#: output folders that must be refused before any work: where no one can create files, under a
#: file, a file itself, in no directory (a synth or experiment report folder)
BAD_FOLDERS = ["/proc/taptraj_out", "/proc/self/taptraj_out", "problem.yaml/out", "problem.yaml", "no/such/out"]


def bad_folder(kind: str = "report") -> st.SearchStrategy:
    """A bad output folder (1 in 6), else a good one (``Out`` of kind FOLDER, sometimes existing)."""
    return st.one_of(*[st.builds(lambda e: Out(kind, e == 0, OutKind.FOLDER), st.integers(0, 3))] * 5,
                     st.sampled_from(BAD_FOLDERS))


L, A, W, V = 100.0, 1000.0, 1e4, 100.0  # the command line's ranges: m, rad, rad/s, m/s


def _pose() -> st.SearchStrategy[list[str]]:
    return st.one_of(st.just([]), st.builds(lambda x, y, t: ["--pose", x, y, t], cli_number(1e-3, L),
                                            cli_number(1e-3, L), cli_number(1e-3, A, units=("deg",))))


@st.composite
def slide_arguments(draw) -> list:
    argv = ["--v0", draw(cli_number(1e-4, V)), draw(cli_number(1e-4, V)),
            "--omega0", draw(cli_number(1e-3, W, units=("deg/s", "rpm", "rad/s")))]
    argv += draw(_pose())
    if draw(st.booleans()):
        argv += ["--rate", draw(cli_number(1.0, 1e5, signed=False))]
    if draw(st.integers(0, 3)) == 0:
        argv += ["--rtol", draw(cli_number(1e-13, 1e-3, signed=False))]
    argv += draw(_outputs("--csv", ".csv")) + draw(_outputs("--rrd", ".rrd"))
    return argv + draw(_flags("--json", "--force"))


@st.composite
def inverse_arguments(draw) -> list:
    argv = ["--distance", draw(cli_number(1e-5, L, signed=False)),
            "--rotation", draw(cli_number(1e-4, A, units=("deg",)))]
    if draw(st.booleans()):
        argv += ["--direction", draw(cli_number(1e-3, A, units=("deg",)))]
    if draw(st.booleans()):
        argv += ["--heading", draw(cli_number(1e-3, A, units=("deg",)))]
    if draw(st.booleans()):
        argv += ["--method", draw(st.sampled_from(["auto", "table", "subdivision", "ignore-normal", "full", "magic"]))]
    argv += draw(_outputs("--rrd", ".rrd"))
    return argv + draw(_flags("--json", "--force"))


@st.composite
def tap_arguments(draw) -> list:
    d = draw(log_uniform(1e-5, 1.0))
    a = draw(st.floats(-math.pi, math.pi))
    turn = d * draw(log_uniform(1e-3, 30.0)) * draw(st.sampled_from([1, -1]))  # rad per m across the cone
    argv = ["--move", f"{d * math.cos(a):.6g}", f"{d * math.sin(a):.6g}", f"{turn:.6g}"]
    argv += draw(_pose()) + draw(_outputs("--rrd", ".rrd"))
    return argv + draw(_flags("--json", "--force", "--round"))


@st.composite
def cone_arguments(draw) -> list:
    argv: list = []
    if draw(st.booleans()):
        argv += ["--direction", draw(cli_number(1e-3, A, units=("deg",)))]
    if draw(st.booleans()):
        argv += ["--heading", draw(cli_number(1e-3, A, units=("deg",)))]
    if draw(st.booleans()):
        argv += ["--goal", draw(cli_number(1e-5, L)), draw(cli_number(1e-4, A, units=("deg",)))]
    argv += draw(_outputs("--png", ".png")) + draw(_outputs("--rrd", ".rrd"))
    return argv + draw(_flags("--json", "--force"))


def _count(lo: int, hi: int) -> st.SearchStrategy[str]:
    """Command-line text of a whole number in [lo, hi] (small, to keep an example bounded; the
    argument fault puts in the out-of-range ones, :data:`JUNK_COUNTS`)."""
    return st.integers(lo, hi).map(str)


#: junk for whole-number options, beyond :data:`JUNK_TEXT`: valid syntax, out of any range (a run
#: of a billion trials must be refused, not started)
JUNK_COUNTS = ["1000000000", "100000000000000000000000", "-1", "1.5", "0x10"]


@st.composite
def solve_arguments(draw) -> list:
    argv: list = []
    if draw(st.booleans()):
        argv += ["--planner", draw(st.sampled_from(PLANNER_KINDS))]
    argv += draw(_outputs("--rrd", ".rrd"))
    flags = draw(_flags("--json", "--force"))
    if draw(st.booleans()) and "--json" not in flags:
        flags.append("--json")  # most answers are checked from the JSON (the text is checked too)
    return argv + flags


def _goal_error_text(stdout: str) -> tuple[float, float] | None:
    m = re.search(r"goal error\s+([-\d.e+]+) mm, ([-\d.e+]+) deg", stdout)
    return None if m is None else (float(m.group(1)) * 1e-3, math.radians(float(m.group(2))))


def check_solve(stdout: str, argv: list[str]) -> str:
    """A plan that exits 0 verified: its re-simulated final pose is within the tolerance of the
    goal. From the JSON, the distance and the wrapped heading error are recomputed here from
    ``final_pose`` and ``goal``; from the text, the printed goal error against the printed tolerance."""
    if "--json" in argv:
        plan = json.loads(stdout)
        if plan.get("status") != "solved" or plan.get("verified") is not True:
            return f"exit 0 but status {plan.get('status')!r}, verified {plan.get('verified')!r}"
        p, g, tol = plan["final_pose"], plan["goal"], plan["tolerance"]
        dist = math.hypot(p[0] - g[0], p[1] - g[1])
        turn = abs(math.remainder(p[2] - g[2], 2 * math.pi))
        if not (dist <= tol["position"] * (1 + 1e-9) and turn <= tol["heading"] * (1 + 1e-9)):
            return (f"exit 0 but the verified final pose misses the goal by {dist:.3g} m and {turn:.3g} rad "
                    f"(tolerance {tol['position']:.3g} m, {tol['heading']:.3g} rad)")
        if len(plan["taps"]) == 0 and not (math.hypot(plan["start"][0] - g[0], plan["start"][1] - g[1]) <=
                                            tol["position"] * (1 + 1e-9)):
            return "exit 0 with no taps, but the start is not at the goal"
        return ""
    if not re.search(r"^status\s+solved", stdout, flags=re.M):
        return "exit 0 but the status line does not say solved"
    err = _goal_error_text(stdout)
    tol = re.search(r"within ([-\d.e+]+) mm and ([-\d.e+]+) deg", stdout)
    if err is None or tol is None:
        return "exit 0 but no goal error or tolerance printed"
    # the text rounds: the error to 1e-4 mm / deg, the tolerance to 6 digits
    if err[0] > float(tol.group(1)) * 1e-3 * (1 + 1e-5) + 5e-8 or \
            err[1] > math.radians(float(tol.group(2))) * (1 + 1e-5) + math.radians(5e-5):
        return f"exit 0 but the printed goal error {err} exceeds the printed tolerance {tol.groups()}"
    return ""


@st.composite
def diagnose_arguments(draw) -> list:
    argv: list = []
    if draw(st.integers(0, 4)) > 0:  # few folds (each fits every catalogue effect): a bounded example
        argv += ["--folds", draw(_count(2, 3))]
    if draw(st.integers(0, 3)) == 0:
        argv += ["--workers", draw(st.sampled_from(["1", "2"]))]
    if draw(st.booleans()):
        argv += ["--seed", draw(_count(0, 1000))]
    if draw(st.integers(0, 2)) == 0:
        argv += ["--report", Out("report.md", draw(st.integers(0, 3)) == 0, OutKind.FAMILY)]
    argv += draw(_outputs("--rrd", ".rrd"))
    return argv + draw(_flags("--json", "--force", "--skip-bad"))


SYNTH_EFFECTS = ["none", "none", "support_friction", "torque_scale", "pressure_distribution", "impact_restitution",
                 "table_tilt", "no_such_effect"]


@st.composite
def synth_arguments(draw) -> list:
    out = draw(bad_folder("synth_out"))
    argv: list = [out, "--problem", INPUT, "--trials", draw(st.sampled_from(["5", "6", "6", "7"]))]
    effect = draw(st.sampled_from(SYNTH_EFFECTS))
    if effect != "none" or draw(st.booleans()):
        argv += ["--effect", effect]
    if effect in EFFECTS and EFFECTS[effect] and draw(st.booleans()):
        name, value = next(iter(EFFECTS[effect].items()))
        argv += ["--param", f"{name}={draw(st.sampled_from([value, value * 2, 0.0]))}"]
    if draw(st.integers(0, 3)) == 0:
        argv.append("--no-tap")
    if draw(st.booleans()):
        argv += ["--rate", draw(cli_number(10.0, 2000.0, signed=False))]
    for flag, lo, hi in (("--noise-position", 1e-6, 1e-3), ("--noise-theta", 1e-5, 0.05), ("--scatter", 1e-3, 0.3)):
        if draw(st.integers(0, 3)) == 0:
            argv += [flag, draw(cli_number(lo, hi, signed=False))]
    if draw(st.booleans()):
        argv += ["--seed", draw(_count(0, 1000))]
    return argv + draw(_flags("--json", "--force"))


EXPERIMENT_KINDS = ["positioning", "precision", "tradeoff", "sensitivity"]


@st.composite
def experiment_arguments(draw) -> list:
    kind = draw(st.sampled_from(EXPERIMENT_KINDS))
    out = Out(f"{kind}_problem", draw(st.integers(0, 3)) == 0, OutKind.FOLDER)
    argv: list = [kind, INPUT]
    if draw(st.integers(0, 4)) == 0:
        argv.append(Out(out.name, out.existing, OutKind.FOLDER, implicit=True))  # the default: ./KIND_<file name>
    else:
        argv += ["--out", draw(bad_folder())]
    if kind != "sensitivity":
        argv += ["--trials", draw(_count(1, 2))]
        if draw(st.booleans()):
            argv += ["--budget", draw(_count(1, 3))]
        if draw(st.integers(0, 3)) == 0:
            argv += ["--seed", draw(_count(0, 1000))]
        if draw(st.integers(0, 5)) == 0:
            argv += ["--workers", draw(st.sampled_from(["1", "2"]))]
        if draw(st.integers(0, 11)) == 0:  # no scheduler there: refused after its 5 s connect timeout
            argv += ["--dask", draw(st.sampled_from(["tcp://127.0.0.1:1", "not an address"]))]
        if kind == "positioning":
            argv += ["--calibration-taps", draw(_count(0, 3))]
    argv += draw(_outputs("--rrd", ".rrd"))
    return argv + draw(_flags("--json", "--force"))


#: the commands under fuzz; a new command joins with one entry (see the module docstring)
COMMANDS: dict[str, FuzzCommand] = {
    # in the order the commands joined (their seeds are offset by it: see command_seed)
    "cone": FuzzCommand("cone", problem_documents(striker=True), cone_arguments(), (("--png", ".png"), ("--rrd", ".rrd"))),
    "inverse": FuzzCommand("inverse", problem_documents(), inverse_arguments(), (("--rrd", ".rrd"),)),
    "slide": FuzzCommand("slide", problem_documents(), slide_arguments(), (("--csv", ".csv"), ("--rrd", ".rrd"))),
    "tap": FuzzCommand("tap", problem_documents(striker=True), tap_arguments(), (("--rrd", ".rrd"),)),
    "solve": FuzzCommand("solve", planning_documents(), solve_arguments(), (("--rrd", ".rrd"),), check=check_solve),
    "diagnose": FuzzCommand("diagnose", experiment_folders(), diagnose_arguments(),
                            (("--rrd", ".rrd"), ("--report", ".md")), time_limit=300.0, faults=tuple(FOLDER_FAULTS),
                            junk=tuple(JUNK_COUNTS)),
    "synth": FuzzCommand("synth", problem_documents(striker=True), synth_arguments(), (), input_first=False,
                         time_limit=300.0, junk=tuple(JUNK_COUNTS)),
    "experiment": FuzzCommand("experiment", planning_documents(world=True), experiment_arguments(),
                              (("--rrd", ".rrd"),), input_first=False, time_limit=300.0, junk=tuple(JUNK_COUNTS)),
}


# --------------------------------------------------------------------------- running one case
class _Hang(BaseException):
    pass


def _snapshot(d: Path) -> dict[str, str]:
    out = {}
    for p in sorted(d.rglob("*")):
        if p.is_file():
            out[str(p.relative_to(d))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def _finite_json(x) -> bool:
    if isinstance(x, dict):
        return all(_finite_json(v) for v in x.values())
    if isinstance(x, list):
        return all(_finite_json(v) for v in x)
    if isinstance(x, float):
        return math.isfinite(x)
    return True


def _write_input(document, scratch: Path) -> tuple[Path, str]:
    """Write the case's input into ``scratch``: a problem file, or a folder; (its path, its text)."""
    if isinstance(document, Folder):
        folder = scratch / "experiment"
        folder.mkdir()
        texts = []
        for name, content in document.files.items():
            p = folder / name
            if isinstance(content, Link):
                p.symlink_to(content.target)
                texts.append(f"{name}: a link to {content.target}")
                continue
            if isinstance(content, bytes):
                p.write_bytes(content)
            elif isinstance(content, str):
                p.write_text(content)
            else:
                text = yaml.safe_dump(content, sort_keys=False, default_flow_style=None, width=1000)
                p.write_text(text.replace("{SCRATCH}", str(scratch)))
            texts.append(f"{name}: " + p.read_bytes()[:400].decode("utf-8", "replace"))
        return folder, "\n".join(texts)
    src = scratch / "problem.yaml"
    if isinstance(document, bytes):
        src.write_bytes(document)
    else:
        src.write_text(yaml.safe_dump(document, sort_keys=False, default_flow_style=None, width=1000))
    return src, src.read_bytes().decode("utf-8", "replace")


def run_case(command: str, document, arguments: list, scratch: Path, time_limit: float = 30.0) -> Result:
    """Run one generated case in the empty directory ``scratch`` (also the working directory,
    so that default output paths land there) and classify it."""
    cmd = COMMANDS.get(command)
    if cmd is not None and cmd.time_limit is not None:  # a batch command, without the 60 s limit of one command
        time_limit = cmd.time_limit
    interrupt = next((a for a in arguments if isinstance(a, Interrupt)), None)
    arguments = [a for a in arguments if not isinstance(a, Interrupt)]
    src, text = _write_input(document, scratch)
    (scratch / "dir.png").mkdir()
    (scratch / "dir.rrd").mkdir()
    argv = command.split() + ([str(src)] if cmd is None or cmd.input_first else [])
    outs = [a for a in arguments if isinstance(a, Out)]
    for a in arguments:
        if a is INPUT:
            argv.append(str(src))
        elif isinstance(a, Out):
            p = scratch / a.name
            if a.existing and a.kind is OutKind.FOLDER:
                p.mkdir(exist_ok=True)
                (p / "notes.txt").write_text("the user's file")
            elif a.existing:
                p.write_text("the user's file")
            if not a.implicit:
                argv.append(str(p) if a.name else "")
        else:
            argv.append(a)
    before = _snapshot(scratch)
    out, err = io.StringIO(), io.StringIO()
    code: int | None = None
    escaped = ""

    def alarm(signum, frame):
        raise _Hang()

    in_main = False

    def ctrl_c(signum, frame):  # what a terminal does on Ctrl-C: SIGINT to the process
        if in_main:
            os.kill(os.getpid(), signal.SIGINT)

    old = signal.signal(signal.SIGALRM, alarm)
    old_vt = signal.signal(signal.SIGVTALRM, ctrl_c)
    old_int = signal.getsignal(signal.SIGINT)
    cwd = os.getcwd()
    os.chdir(scratch)
    signal.setitimer(signal.ITIMER_REAL, time_limit)
    if interrupt is not None:
        argv.append(f"# Ctrl-C after {interrupt.after:.3f} s of CPU time")
        signal.setitimer(signal.ITIMER_VIRTUAL, max(interrupt.after, 1e-6))
    t0 = time.perf_counter()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                in_main = True
                code = main(argv[:-1] if interrupt is not None else argv)
            except SystemExit as e:  # argparse's own errors and --help/--version
                code = e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
            finally:
                in_main = False
    except _Hang:
        signal.setitimer(signal.ITIMER_REAL, 0)
        return Result(Outcome.HANG, None, time.perf_counter() - t0, err.getvalue(), f"over {time_limit:g} s", argv,
                      text)
    except KeyboardInterrupt:  # Ctrl-C that got out of main
        escaped = "KeyboardInterrupt"
    except Exception as e:  # noqa: BLE001 - an exception that got out of main is the finding
        escaped = f"{type(e).__name__}: {e}"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.setitimer(signal.ITIMER_VIRTUAL, 0)
        signal.signal(signal.SIGALRM, old)
        signal.signal(signal.SIGVTALRM, old_vt)
        if signal.getsignal(signal.SIGINT) is not old_int:
            escaped = escaped or f"the SIGINT handler was left changed ({signal.getsignal(signal.SIGINT)})"
            signal.signal(signal.SIGINT, old_int)
        os.chdir(cwd)
    seconds = time.perf_counter() - t0
    stdout, stderr = out.getvalue(), err.getvalue()
    after = _snapshot(scratch)
    r = Result(Outcome.OK, code, seconds, stderr, "", argv, text)
    if escaped or "Traceback" in stderr:
        r.outcome, r.detail = Outcome.ESCAPED, escaped or stderr[-300:]
        return r
    changed = [k for k in before if after.get(k) != before[k]]
    force = "--force" in argv

    def expected(k: str) -> bool:
        return any(o.holds(k) for o in outs)

    # --force lets a run replace its own outputs; it never deletes a file (a user's notes in a report folder)
    illegal = [k for k in changed if k not in after or not (force and code == 0 and expected(k))]
    if illegal:
        r.outcome, r.detail = Outcome.TOUCHED, f"changed: {illegal}"
        return r
    new = [k for k in after if k not in before]
    if code != 0 and new:
        r.outcome, r.detail = Outcome.LEFTOVER, f"left behind: {new}"
        return r
    if code == 0 and any(not expected(k) for k in new):
        r.outcome, r.detail = Outcome.LEFTOVER, f"unexpected files: {[k for k in new if not expected(k)]}"
        return r
    skipped_outside = "--skip-bad" in argv and "the experiment folder (--allow-outside" in stderr  # a warning
    if (code == 0 and isinstance(document, Folder) and document.outside and "--allow-outside" not in argv
            and not skipped_outside):
        r.outcome, r.detail = Outcome.WRONG, "read a trial file outside the experiment folder"
        return r
    if code == 0:
        if "--json" in argv and "--help" not in argv:
            try:
                ok = _finite_json(json.loads(stdout))
            except ValueError:
                ok = False
        else:
            ok = not re.search(r"\b(nan|inf)\b", stdout)
        if not ok:
            r.outcome, r.detail = Outcome.NONFINITE, stdout[:300]
        elif stderr.strip() and not all(_warning(line) for line in stderr.strip().splitlines()):
            r.outcome, r.detail = Outcome.LINES, stderr[:300]
        elif cmd is not None and cmd.check is not None and (why := cmd.check(stdout, argv)):
            r.outcome, r.detail = Outcome.WRONG, why
        return r
    if code == 2:
        lines = stderr.splitlines()
        if len(lines) == 1:
            r.outcome = Outcome.REFUSED
        else:
            r.outcome, r.detail = Outcome.LINES, stderr[:300]
        return r
    if code == INTERRUPTED and interrupt is not None:
        if re.fullmatch(r"taptraj[\w ]*: interrupted\n", stderr):
            r.outcome = Outcome.INTERRUPTED
        else:
            r.outcome, r.detail = Outcome.LINES, stderr[:300]
        return r
    r.outcome = Outcome.INTERNAL if code == 1 else Outcome.EXIT
    r.detail = stderr[:300]
    return r


def _warning(line: str) -> bool:
    """A documented one-line warning of a run that succeeded (a viewer that would not open, a skipped trial)."""
    return bool(re.match(r"taptraj [\w ]+: warning: (--spawn|skipping trial)", line))


def fuzz(name: str, examples: int, seed_value: int, root: Path, time_limit: float = 30.0, progress=None) -> list[Result]:
    """Run ``examples`` generated cases of command ``name`` (same seed, same cases) under ``root``;
    every case gets a fresh scratch directory. ``progress(name, i, examples, result)`` is called
    after each. Returns the :class:`Result` of each case, with its ``fault`` (:class:`Fault`)."""
    cmd = COMMANDS[name]
    results: list[Result] = []

    @seed(seed_value)
    @settings(max_examples=examples, deadline=None, database=None, derandomize=False,
              suppress_health_check=list(HealthCheck), phases=[Phase.generate])
    @given(case=cases(cmd))
    def one(case):
        fault, doc, args = case
        d = scratch_dir(root, len(results))
        r = run_case(name, doc, args, d, time_limit)
        r.fault = fault
        results.append(r)
        cleanup(d)
        if progress is not None:
            progress(name, len(results), examples, r)

    one()
    return results


#: the short profile (CI, tests/test_fuzz.py) and the long one (bench/bench_fuzz.py): examples per command
#: (``per_command`` overrides it for the commands whose answers cost seconds: every answered
#: ``solve`` plans and verifies, every ``experiment`` runs each planner in closed loop), seed
SHORT = {"examples": 8, "seed": 7, "per_command": {"solve": 4, "diagnose": 4, "synth": 4, "experiment": 2}}
LONG = {"examples": 300, "seed": 1, "per_command": {"solve": 40, "diagnose": 60, "synth": 100, "experiment": 30}}


def command_seed(seed_value: int, name: str) -> int:
    """The seed of command ``name`` in a profile of seed ``seed_value``: offset by the order in
    which the commands joined the registry, so a command that joins never changes the others' cases."""
    return seed_value + list(COMMANDS).index(name)


def examples(profile: dict, name: str) -> int:
    """Examples of command ``name`` in ``profile`` (:data:`SHORT` or :data:`LONG`)."""
    return profile.get("per_command", {}).get(name, profile["examples"])


def scratch_dir(root: Path, i: int) -> Path:
    d = root / f"case{i}"
    d.mkdir(parents=True)
    return d


def cleanup(d: Path) -> None:
    for p in sorted(d.rglob("*"), key=lambda q: -len(q.parts)):
        if p.is_dir() and not p.is_symlink():
            p.rmdir()
        else:
            p.unlink()
    d.rmdir()


def os_supports_timer() -> bool:
    return hasattr(signal, "setitimer") and os.name == "posix"
