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
  ``touched`` (a file the user had changed without ``--force``, or the input changed),
  ``leftover`` (a failed run left an output or a temporary file behind), ``exit`` (another
  exit code).

The registry. :data:`COMMANDS` maps a command name to a :class:`FuzzCommand`: a strategy for
its document and one for its arguments after the file. Argument lists may hold
:class:`Out` placeholders (an output path in the scratch directory, optionally a file the user
already has) and :data:`INPUT` (the input file's own path). A command added later joins by one
entry, e.g.::

    COMMANDS["solve"] = FuzzCommand(
        "solve", documents=problem_documents(planning=True),
        arguments=st.lists(st.sampled_from(["--json", "--force"]), unique=True).map(
            lambda flags: ["--planner", "exact-two-tap", *flags, "--out", Out("plan.json")]),
    )

(``diagnose`` and ``experiment`` take a folder: give them ``documents`` that return a dict of
file name -> content, written as a folder, and pass :data:`INPUT` as the folder.) The short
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
from pathlib import Path

import yaml
from hypothesis import HealthCheck, Phase, given, seed, settings
from hypothesis import strategies as st

from taptraj.cli import main
from taptraj.config import DOCUMENT_KEYS


class Outcome(str, Enum):
    OK = "ok"
    REFUSED = "refused"
    INTERNAL = "internal"
    ESCAPED = "escaped"
    LINES = "lines"
    HANG = "hang"
    NONFINITE = "nonfinite"
    TOUCHED = "touched"
    LEFTOVER = "leftover"
    EXIT = "exit"

    @property
    def good(self) -> bool:
        return self in (Outcome.OK, Outcome.REFUSED)


@dataclass(frozen=True)
class Out:
    """An output path ``name`` in the scratch directory; ``existing`` puts a user's file there first."""

    name: str
    existing: bool = False


INPUT = object()  # stands for the input file's path in an argument list


@dataclass(frozen=True)
class FuzzCommand:
    """A command under fuzz: its name, a strategy for documents (a dict written as YAML, or raw
    bytes), and a strategy for the argument list after the file (strings, :class:`Out`,
    :data:`INPUT`)."""

    name: str
    documents: st.SearchStrategy
    arguments: st.SearchStrategy
    outputs: tuple[tuple[str, str], ...] = ()  # (option, extension) of each output file it writes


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
        if not (isinstance(v, str) and v.startswith("--")):  # keep the option names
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


class Fault(str, Enum):
    """At most one thing wrong with a generated case."""

    NONE = "none"  # a valid problem and valid arguments
    VALUE = "value"  # one value in the document replaced by junk or an extreme
    KEY = "key"  # a typo'd, extra, registered-but-unused or missing key
    RAW = "raw"  # a file that is not a problem file at all
    ARGUMENT = "argument"  # one command-line value replaced by junk text
    OUTPUT = "output"  # an output path that is a directory, the input, in no directory, ...


FAULTS = [Fault.NONE] * 6 + [Fault.VALUE] * 2 + [Fault.KEY, Fault.RAW, Fault.ARGUMENT, Fault.ARGUMENT, Fault.OUTPUT]


@st.composite
def cases(draw, command: "FuzzCommand"):
    """(fault, document, arguments) for ``command``: valid, or with exactly one fault."""
    fault = draw(st.sampled_from(FAULTS))
    doc = draw(command.documents)
    args = draw(command.arguments)
    if fault is Fault.VALUE:
        doc = _replace_one(draw, doc, JUNK_VALUES)
    elif fault is Fault.KEY:
        kind = draw(st.integers(0, 3))
        if kind == 0:
            doc[draw(st.sampled_from(["surfce", "objet", "strikr", "notes"]))] = {"mu": 0.3}
        elif kind == 1:
            doc[draw(st.sampled_from(sorted(set(DOCUMENT_KEYS) - {"object", "surface", "striker"})))] = {"x": 1}
        elif kind == 2:
            del doc[draw(st.sampled_from(sorted(doc)))]
        else:
            block = doc[draw(st.sampled_from(sorted(doc)))]
            block[draw(st.sampled_from(["radus", "colour", "mass ", "Inertia", "mu_"]))] = 1
    elif fault is Fault.RAW:
        doc = draw(st.sampled_from(RAW_TEXTS))
    elif fault is Fault.ARGUMENT:
        args = _replace_one(draw, args, st.sampled_from(JUNK_TEXT))
    elif fault is Fault.OUTPUT and command.outputs:
        option, suffix = draw(st.sampled_from(command.outputs))
        args = args + draw(bad_outputs(option, suffix))
    return fault, doc, args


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


def bad_outputs(option: str, suffix: str) -> st.SearchStrategy[list]:
    """An output path that must be refused before any work (or, with --force, replace a file)."""
    return st.sampled_from([[option, Out("out.txt")], [option, Out("sub/out" + suffix)], [option, INPUT],
                            [option, Out("")], [option, Out("dir" + suffix)], [option, "/proc/out" + suffix],
                            [option, Out("out" + suffix.upper())]])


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


#: the commands under fuzz; a new command joins with one entry (see the module docstring)
COMMANDS: dict[str, FuzzCommand] = {
    "slide": FuzzCommand("slide", problem_documents(), slide_arguments(), (("--csv", ".csv"), ("--rrd", ".rrd"))),
    "inverse": FuzzCommand("inverse", problem_documents(), inverse_arguments(), (("--rrd", ".rrd"),)),
    "tap": FuzzCommand("tap", problem_documents(striker=True), tap_arguments(), (("--rrd", ".rrd"),)),
    "cone": FuzzCommand("cone", problem_documents(striker=True), cone_arguments(), (("--png", ".png"), ("--rrd", ".rrd"))),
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


def run_case(command: str, document, arguments: list, scratch: Path, time_limit: float = 30.0) -> Result:
    """Run one generated case in the empty directory ``scratch`` and classify it."""
    src = scratch / "problem.yaml"
    if isinstance(document, bytes):
        src.write_bytes(document)
    else:
        src.write_text(yaml.safe_dump(document, sort_keys=False, default_flow_style=None, width=1000))
    text = src.read_bytes().decode("utf-8", "replace")
    (scratch / "dir.png").mkdir()
    (scratch / "dir.rrd").mkdir()
    argv = [command, str(src)]
    for a in arguments:
        if a is INPUT:
            argv.append(str(src))
        elif isinstance(a, Out):
            p = scratch / a.name
            if a.existing:
                p.write_text("the user's file")
            argv.append(str(p) if a.name else "")
        else:
            argv.append(a)
    before = _snapshot(scratch)
    out, err = io.StringIO(), io.StringIO()
    code: int | None = None
    escaped = ""

    def alarm(signum, frame):
        raise _Hang()

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, time_limit)
    t0 = time.perf_counter()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as e:  # argparse's own errors and --help/--version
                code = e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
    except _Hang:
        signal.setitimer(signal.ITIMER_REAL, 0)
        return Result(Outcome.HANG, None, time.perf_counter() - t0, err.getvalue(), f"over {time_limit:g} s", argv,
                      text)
    except Exception as e:  # noqa: BLE001 - an exception that got out of main is the finding
        escaped = f"{type(e).__name__}: {e}"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    seconds = time.perf_counter() - t0
    stdout, stderr = out.getvalue(), err.getvalue()
    after = _snapshot(scratch)
    r = Result(Outcome.OK, code, seconds, stderr, "", argv, text)
    if escaped or "Traceback" in stderr:
        r.outcome, r.detail = Outcome.ESCAPED, escaped or stderr[-300:]
        return r
    changed = [k for k in before if after.get(k) != before[k]]
    force = "--force" in argv
    outputs = {str(Path(a.name)) for a in arguments if isinstance(a, Out) and a.name}
    illegal = [k for k in changed if not (force and code == 0 and k in outputs)]
    if illegal:
        r.outcome, r.detail = Outcome.TOUCHED, f"changed: {illegal}"
        return r
    new = [k for k in after if k not in before]
    if code != 0 and new:
        r.outcome, r.detail = Outcome.LEFTOVER, f"left behind: {new}"
        return r
    if code == 0 and any(k not in outputs for k in new):
        r.outcome, r.detail = Outcome.LEFTOVER, f"unexpected files: {[k for k in new if k not in outputs]}"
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
        elif stderr.strip() and "warning: --spawn" not in stderr:
            r.outcome, r.detail = Outcome.LINES, stderr[:300]
        return r
    if code == 2:
        lines = stderr.splitlines()
        if len(lines) == 1:
            r.outcome = Outcome.REFUSED
        else:
            r.outcome, r.detail = Outcome.LINES, stderr[:300]
        return r
    r.outcome = Outcome.INTERNAL if code == 1 else Outcome.EXIT
    r.detail = stderr[:300]
    return r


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


#: the short profile (CI, tests/test_fuzz.py) and the long one (bench/bench_fuzz.py): examples per command, seed
SHORT = {"examples": 8, "seed": 7}
LONG = {"examples": 300, "seed": 1}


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
