"""The command line: results as JSON, user errors as one line with exit code 2."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from taptraj.cli import main

ROOT = Path(__file__).resolve().parents[1]
DISK = str(ROOT / "problems" / "aluminium_disk.yaml")
SQUARE = str(ROOT / "problems" / "square_block.yaml")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_slide_json(capsys):
    code, out, _ = run(capsys, "slide", DISK, "--v0", "0.5", "0", "--omega0", "10", "--json")
    assert code == 0
    r = json.loads(out)
    assert r["final_pose"][0] == pytest.approx(0.054145, abs=2e-5)
    assert r["final_pose"][2] == pytest.approx(1.2302, abs=3e-5)
    assert r["stop_time"] == pytest.approx(0.2277, abs=1e-3)


def test_slide_units_and_csv(capsys, tmp_path):
    csv = tmp_path / "traj.csv"
    code, out, _ = run(capsys, "slide", DISK, "--v0", "0.3", "0.1", "--omega0", "573deg/s", "--rate", "200",
                       "--csv", str(csv))
    assert code == 0 and "final pose" in out
    lines = csv.read_text().splitlines()
    assert lines[0] == "t,x,y,theta,vx,vy,omega"
    assert float(lines[1].split(",")[6]) == pytest.approx(math.radians(573), rel=1e-6)
    # an existing file is never overwritten
    code, _, err = run(capsys, "slide", DISK, "--v0", "0.3", "0", "--omega0", "1", "--rate", "200", "--csv", str(csv))
    assert code == 2 and "refusing to overwrite" in err and len(csv.read_text().splitlines()) == len(lines)


def test_inverse_json_disk(capsys):
    code, out, _ = run(capsys, "inverse", DISK, "--distance", "0.01", "--rotation", "3deg", "--json")
    assert code == 0
    r = json.loads(out)
    assert set(r) >= {"v0", "omega0", "verified_final_pose"}
    assert r["verified_final_pose"] == pytest.approx([0.01, 0.0, math.radians(3)], abs=1e-9)


def test_inverse_square_reports_lateral_error(capsys):
    code, out, _ = run(capsys, "inverse", SQUARE, "--distance", "0.01", "--rotation", "0.05", "--direction",
                       "30deg", "--json")
    assert code == 0
    r = json.loads(out)
    goal = [0.01 * math.cos(math.radians(30)), 0.01 * math.sin(math.radians(30)), 0.05]
    assert r["verified_final_pose"] == pytest.approx(goal, abs=1e-9)
    assert "ignore_normal_lateral_error" in r and abs(r["ignore_normal_lateral_error"]) < 1e-4


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["slide", "nope.yaml", "--v0", "1", "0", "--omega0", "1"], "nope.yaml: no such file"),
        (["inverse", DISK, "--distance", "0.01", "--rotation", "3dog"], "not an angle"),
        (["inverse", DISK, "--distance", "-0.01", "--rotation", "0.1"], "--distance"),
        (["slide", DISK, "--v0", "1", "--omega0", "1"], "--v0"),
        (["slide", DISK, "--v0", "1", "0", "--omega0", "1", "--csv", "x.csv"], "--csv needs --rate"),
        (["inverse", SQUARE, "--distance", "0.01", "--rotation", "0.1", "--method", "table"], "axisymmetric"),
        (["slide", DISK, "--v0", "1e200", "0", "--omega0", "1"], "argument --v0: must be in [-100, 100] m/s"),
    ],
)
def test_user_errors_are_one_line_exit_2(capsys, argv, needle):
    code = _exit_code(argv)
    out, err = capsys.readouterr()
    assert code == 2
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err


def _exit_code(argv):
    try:
        return main(argv)
    except SystemExit as e:  # argparse's own errors
        return e.code


def test_bad_yaml_through_cli(capsys, tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("object: {shape: disk, mass: 0.2}\nsurface: {mu: 0.3}\n")
    code = _exit_code(["slide", str(p), "--v0", "1", "0", "--omega0", "0"])
    _, err = capsys.readouterr()
    assert code == 2 and err.strip().endswith("bad.yaml: object.radius: missing")


def test_console_script_runs():
    out = subprocess.run([sys.executable, "-m", "taptraj", "slide", DISK, "--v0", "0.2", "0", "--omega0", "0",
                          "--json"], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout)["final_pose"][0] == pytest.approx(0.2**2 / (2 * 0.3 * 9.81), rel=1e-9)


def test_negative_values_with_units_are_values_not_options(capsys):
    code, out, _ = run(capsys, "slide", DISK, "--v0", "-0.3", "0", "--omega0", "-300deg/s", "--json")
    assert code == 0
    r = json.loads(out)
    assert r["omega0"] == pytest.approx(-math.radians(300)) and r["final_pose"][2] < 0
    code, out, _ = run(capsys, "inverse", DISK, "--distance", "0.01", "--rotation", "-2deg", "--json")
    assert code == 0 and json.loads(out)["omega0"] < 0


# --------------------------------------------------------------------------- shared options and outputs
def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.startswith("taptraj ")


def test_shared_options_are_the_same_everywhere():
    """One parent parser: every command that takes a shared option spells and documents it alike."""
    from taptraj.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    seen: dict[str, tuple] = {}
    for name, p in sub.choices.items():
        for a in p._actions:
            if a.option_strings and a.dest in ("json", "rrd", "spawn", "force", "pose"):
                key = (tuple(a.option_strings), a.help, a.nargs, str(a.metavar))
                assert seen.setdefault(a.dest, key) == key, (name, a.dest)
    assert set(seen) == {"json", "rrd", "spawn", "force", "pose"}


def test_pose_is_taken_by_slide_with_units(capsys):
    code, out, _ = run(capsys, "slide", DISK, "--v0", "0.3", "0", "--omega0", "0", "--pose", "0.1", "0", "10deg",
                       "--json")
    assert code == 0
    r = json.loads(out)
    assert r["initial_pose"] == pytest.approx([0.1, 0, math.radians(10)])
    assert r["final_pose"][0] == pytest.approx(0.1 + 0.3**2 / (2 * 0.3 * 9.81), rel=1e-9)


def test_inverse_from_a_pose(capsys):
    code, out, _ = run(capsys, "inverse", SQUARE, "--distance", "0.01", "--rotation", "0.05", "--pose", "1", "2",
                       "0.3", "--json")
    assert code == 0
    r = json.loads(out)
    assert r["verified_final_pose"] == pytest.approx([1.01, 2, 0.35], abs=1e-9)
    code = _exit_code(["inverse", SQUARE, "--distance", "0.01", "--rotation", "0.05", "--pose", "1", "2", "0",
                       "--heading", "0.3"])
    assert code == 2 and "give one of them" in capsys.readouterr().err


@pytest.mark.parametrize("extra,needle", [
    (["--rtol", "nan"], "argument --rtol: must be a finite number"),
    (["--rtol", "0.5"], "argument --rtol: must be in [1e-13, 0.001]"),
    (["--rate", "inf"], "argument --rate: must be a finite number"),
    (["--rate", "1e9"], "argument --rate: must be in (0, 100000] Hz"),
    (["--rate", "0"], "argument --rate: must be in (0, 100000] Hz"),
    (["--pose", "0", "0", "1e999"], "--pose: expected two lengths (m) and an angle: must be a finite number"),
    (["--csv", "out"], "argument --csv: out: expected a file name ending in .csv"),
])
def test_bad_numbers_and_names_are_refused_by_the_parser(capsys, extra, needle):
    code = _exit_code(["slide", DISK, "--v0", "0.3", "0", "--omega0", "1"] + extra)
    err = capsys.readouterr().err
    assert code == 2 and needle in err and err.count("\n") == 1, err


def test_outputs_are_checked_before_any_work(tmp_path, capsys):
    base = ["slide", DISK, "--v0", "0.3", "0", "--omega0", "1", "--rate", "100"]
    (tmp_path / "d.csv").mkdir()
    mine = tmp_path / "mine.csv"
    mine.write_text("mine")
    cases = [
        (["--csv", str(tmp_path / "d.csv")], "is a directory"),
        (["--csv", str(tmp_path / "no" / "t.csv")], "does not exist"),
        (["--csv", str(tmp_path / "f.csv" / "t.csv")], "does not exist"),
        (["--csv", str(mine)], "refusing to overwrite"),
        (["--csv", str(tmp_path / "a.csv"), "--rrd", str(tmp_path / "a.csv")], "expected a file name ending in .rrd"),
        (["--csv", "/proc/x.csv"], "cannot create files in /proc"),
    ]
    for extra, needle in cases:
        code = _exit_code(base + extra)
        err = capsys.readouterr().err
        assert code == 2 and needle in err and err.count("\n") == 1, (extra, err)
    assert mine.read_text() == "mine" and sorted(p.name for p in tmp_path.iterdir()) == ["d.csv", "mine.csv"]


def test_an_output_may_not_be_an_input(tmp_path, capsys):
    src = tmp_path / "p.csv"  # a problem file that happens to end in .csv
    src.write_text(open(DISK).read())
    code = _exit_code(["slide", str(src), "--v0", "0.3", "0", "--omega0", "1", "--rate", "100", "--csv", str(src),
                       "--force"])
    assert code == 2 and "the same file as the input" in capsys.readouterr().err
    assert src.read_text() == open(DISK).read()


def test_force_replaces_and_a_failed_run_leaves_nothing(tmp_path, capsys, monkeypatch):
    out = tmp_path / "t.csv"
    out.write_text("old")
    base = ["slide", DISK, "--v0", "0.3", "0", "--omega0", "1", "--rate", "100", "--csv", str(out)]
    assert main(base + ["--force"]) == 0 and out.read_text().startswith("t,x,y")
    capsys.readouterr()
    # a run that fails after writing: the old file stays, no temporary file is left behind
    out.write_text("old")
    import taptraj.cli.slide as cli_slide

    def boom(*a, **k):
        raise cli_slide.TaptrajError("solver blew up")

    monkeypatch.setattr(cli_slide, "fmt_pose", boom)
    assert main(base + ["--force", "--rrd", str(tmp_path / "r.rrd")]) == 2
    assert out.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]


def test_too_many_samples_is_refused_before_writing(tmp_path, capsys):
    out = tmp_path / "t.csv"
    code = _exit_code(["slide", DISK, "--v0", "50", "0", "--omega0", "0", "--rate", "1e5", "--csv", str(out)])
    assert code == 2 and "samples" in capsys.readouterr().err and not out.exists()


def test_json_never_prints_infinities(capsys):
    from taptraj.cli.common import emit_json
    from taptraj.errors import TaptrajError

    with pytest.raises(TaptrajError, match=r"non-finite number, not printed: a\[1\] = inf"):
        emit_json({"a": [1.0, math.inf]})
    assert capsys.readouterr().out == ""


def test_results_render_themselves():
    from taptraj.config import load_slider
    from taptraj.inverse.sliding import InverseSolver
    from taptraj.model.sliding import slide

    s = load_slider(DISK)
    r = slide(s, [0.5, 0.0], 10.0)
    assert json.loads(json.dumps(r.to_dict()))["stop_time"] == pytest.approx(r.stop_time)
    inv = InverseSolver(s).solve(0.01, 0.05)
    assert json.loads(json.dumps(inv.to_dict()))["method"] == "table"


def test_outputs_get_the_usual_permissions(tmp_path, capsys):
    import os
    import stat

    out = tmp_path / "t.csv"
    assert main(["slide", DISK, "--v0", "0.3", "0", "--omega0", "1", "--rate", "100", "--csv", str(out)]) == 0
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~mask


def test_an_hours_long_slide_is_recorded_sparsely(tmp_path, capsys):
    """Slow friction (mu g = 1e-4 m/s^2): a 10000 s slide; the recording samples it at most
    MAX_SLIDE_SAMPLES times instead of a million times at 100 Hz (which ran for minutes)."""
    p = tmp_path / "slow.yaml"
    p.write_text("object: {shape: disk, radius: 0.05, mass: 1}\nsurface: {mu: 0.001, g: 0.1}\n")
    out = tmp_path / "r.rrd"
    assert main(["slide", str(p), "--v0", "1", "0", "--omega0", "-1", "--rrd", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["stop_time"] > 9000 and out.stat().st_size > 0


def test_a_command_gives_up_at_its_time_limit(capsys):
    code = main(["inverse", SQUARE, "--distance", "0.01", "--rotation", "0.05", "--time-limit", "1e-9"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert "gave up: over the 1e-09 s time limit (raise it with --time-limit SECONDS)" in err
    for bad in ("0", "-3", "nan", "1e9"):  # the limit itself is checked like every number
        with pytest.raises(SystemExit) as e:
            main(["inverse", SQUARE, "--distance", "0.01", "--rotation", "0.05", "--time-limit", bad])
        assert e.value.code == 2 and "--time-limit" in capsys.readouterr().err
    # the default, and the batch commands (bounded computation by computation) without the option
    from taptraj.cli import build_parser
    from taptraj.deadline import COMMAND_SECONDS

    parser = build_parser()
    assert parser.parse_args(["solve", DISK]).time_limit == COMMAND_SECONDS == 60.0
    assert parser.parse_args(["diagnose", "x"]).time_limit is None
    with pytest.raises(SystemExit):
        parser.parse_args(["diagnose", "x", "--time-limit", "5"])
    from taptraj.deadline import check

    check()  # outside a command: no limit


# --------------------------------------------------------------------------- outputs checked before the work
NOISY = str(ROOT / "problems" / "paper_noisy_world.yaml")
DISK_TAP = str(ROOT / "problems" / "disk_tap.yaml")
CLEAN = ROOT / "problems" / "experiments" / "clean_disk"


def refused_line(capsys, *argv) -> str:
    code, out, err = run(capsys, *argv)
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, (code, err)
    return err


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs /proc (Linux): a folder no one can write")
@pytest.mark.parametrize("argv, flag", [
    (["experiment", "sensitivity", NOISY, "--out", "/proc/r"], "--out /proc/r"),
    (["experiment", "positioning", NOISY, "--out", "/proc/r", "--trials", "1"], "--out /proc/r"),
    (["synth", "/proc/r", "--problem", DISK_TAP, "--trials", "6"], "OUT /proc/r"),
    (["solve", NOISY, "--rrd", "/proc/r.rrd"], "--rrd /proc/r.rrd"),
    (["diagnose", str(CLEAN), "--report", "/proc/r.md"], "--report /proc/r.md"),
    (["experiment", "tradeoff", NOISY, "--out", "/proc/self/r", "--trials", "1"], "--out /proc/self/r"),
])
def test_unwritable_outputs_are_refused_before_any_work(capsys, argv, flag):
    """Issue 20: `--out /proc/r` computed for 49 s before an internal error; now one line at once."""
    import time

    t = time.process_time()
    err = refused_line(capsys, *argv)
    assert flag in err and "cannot create files" in err
    assert time.process_time() - t < 5  # refused before the computation (a sensitivity run takes a minute)


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only folder")
def test_read_only_parent_is_refused_before_any_work(capsys, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        assert "cannot create files" in refused_line(capsys, "synth", str(ro / "out"), "--problem", DISK_TAP)
        assert "cannot create files" in refused_line(capsys, "experiment", "sensitivity", NOISY, "--out",
                                                     str(ro / "out"))
    finally:
        ro.chmod(0o755)


def test_a_failed_synth_names_file_and_trial_and_leaves_nothing(capsys, tmp_path):
    """Issue 20: table_tilt on a table of mu 0.02 cannot be integrated; the line says where, no out/ stays."""
    p = tmp_path / "lowmu.yaml"
    p.write_text(Path(DISK_TAP).read_text().replace("surface:\n  mu: 0.3", "surface:\n  mu: 0.02"))
    out = tmp_path / "out"
    err = refused_line(capsys, "synth", str(out), "--problem", str(p), "--trials", "6", "--effect", "table_tilt",
                       "--param", "slope_x=0.1")
    assert f"{p}: trial_000" in err and "the integration's step fell below rounding" in err  # taptraj/integrate.py
    assert sorted(x.name for x in tmp_path.iterdir()) == ["lowmu.yaml"]
    # an existing empty folder stays, empty
    out.mkdir()
    refused_line(capsys, "synth", str(out), "--problem", str(p), "--trials", "6", "--effect", "table_tilt",
                 "--param", "slope_x=0.1")
    assert out.is_dir() and not any(out.iterdir())


@pytest.mark.parametrize("rate", ["1e-300", "1", "50"])
def test_synth_refuses_a_rate_diagnose_cannot_use(capsys, tmp_path, rate):
    err = refused_line(capsys, "synth", str(tmp_path / "out"), "--problem", DISK_TAP, "--trials", "6",
                       "--rate", rate)
    assert f"--rate {float(rate):g} Hz" in err and "sample(s)" in err
    assert not any(tmp_path.iterdir())


def test_synth_refuses_fewer_trials_than_diagnose_needs(capsys, tmp_path):
    assert "--trials: must be >= 6" in refused_line(capsys, "synth", str(tmp_path / "o"), "--problem", DISK_TAP,
                                                    "--trials", "5")


# --------------------------------------------------------------------------- trial files stay in their folder
def _experiment_with_file(tmp_path, name, link_to=None):
    import shutil

    import yaml

    folder = tmp_path / "exp"
    shutil.copytree(CLEAN, folder)
    doc = yaml.safe_load((folder / "experiment.yaml").read_text())
    if link_to is not None:
        (folder / name).unlink(missing_ok=True)
        (folder / name).symlink_to(link_to)
    else:
        doc["trials"][0]["file"] = name
    (folder / "experiment.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    return folder


@pytest.mark.parametrize("case", ["absolute", "dotdot", "link"])
def test_trial_files_outside_the_folder_are_refused(capsys, tmp_path, case):
    """Issue 20: `file: /etc/passwd` was opened and parsed, a link to ../outside.csv read."""
    from taptraj.diagnosis.experiment import load_experiment

    outside = tmp_path / "outside.csv"
    outside.write_text((CLEAN / "trial_000.csv").read_text())
    folder = {"absolute": lambda: _experiment_with_file(tmp_path, str(outside)),
              "dotdot": lambda: _experiment_with_file(tmp_path, "../outside.csv"),
              "link": lambda: _experiment_with_file(tmp_path, "trial_000.csv", link_to=outside)}[case]()
    err = refused_line(capsys, "diagnose", str(folder))
    assert "trials[0].file" in err and ("inside the experiment folder" in err or "outside the experiment folder" in err)
    assert "--allow-outside" in err
    assert load_experiment(folder, allow_outside=True).trials[0].t.size > 10  # the explicit option reads it


def test_a_link_inside_the_folder_is_read(tmp_path):
    from taptraj.diagnosis.experiment import load_experiment

    folder = _experiment_with_file(tmp_path, "trial_000.csv", link_to=CLEAN / "trial_001.csv")
    (folder / "data").mkdir()
    (folder / "data" / "t1.csv").write_text((CLEAN / "trial_001.csv").read_text())
    (folder / "trial_000.csv").unlink()
    (folder / "trial_000.csv").symlink_to("data/t1.csv")
    assert load_experiment(folder).trials[0].t.size > 10


# --------------------------------------------------------------------------- consistency
def test_spawn_without_a_display_is_one_warning_line(capsys, monkeypatch):
    for v in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(v, raising=False)
    code, out, err = run(capsys, "slide", DISK, "--v0", "0.3", "0", "--omega0", "1", "--spawn")
    assert code == 0 and "final pose" in out
    assert err.count("\n") == 1 and "warning: --spawn: no display" in err, err
#: what a command imports only where it uses it (the NLP, recordings, figures, the MuJoCo engine)
HEAVY = ("casadi", "rerun", "matplotlib", "mujoco")


def _imported_after(code: str, env: dict | None = None) -> set[str]:
    """The top-level packages a fresh interpreter has imported after running ``code``."""
    probe = f"import sys\n{code}\nprint(' '.join(sorted({{m.split('.')[0] for m in sys.modules}})))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, cwd=ROOT,
                         env=None if env is None else {**os.environ, **env})
    assert out.returncode == 0, out.stderr
    return set(out.stdout.split())


def test_version_and_help_import_nothing_heavy():
    # not a timing assertion: what `taptraj --version` and `--help` load (bench/bench_speed.py times them)
    loaded = _imported_after("import taptraj.cli\ntry:\n    taptraj.cli.main(['--version'])\nexcept SystemExit:\n    pass")
    assert "taptraj" in loaded and not loaded & {*HEAVY, "numpy", "scipy", "pydantic"}, loaded
    loaded = _imported_after("import taptraj.cli\nparser = taptraj.cli.build_parser()\nparser.format_help()")
    assert not loaded & {*HEAVY, "numpy", "scipy", "pydantic"}, loaded


@pytest.mark.parametrize("name", ["paper_positioning.yaml", "polygon_positioning.yaml"])
def test_a_geometric_solve_imports_no_nlp_viewer_figures_or_scipy(name):
    """Not even cold (the disk cache off: the table's splines, the fan and a polygon's pivoting
    slides are built here), since importing scipy costs more than the whole solve."""
    loaded = _imported_after("import taptraj.cli\nassert taptraj.cli.main(['solve', "
                             f"{str(ROOT / 'problems' / name)!r}, '--json']) == 0", {"TAPTRAJ_CACHE_DIR": "off"})
    assert "numpy" in loaded and not loaded & {*HEAVY, "scipy"}, loaded


def test_claimed_outputs_are_undone_after_a_failure(tmp_path):
    """What a failed run wrote into claimed places goes; what the user had stays."""
    from taptraj.cli import files

    new, old = tmp_path / "new", tmp_path / "old"
    old.mkdir()
    (old / "notes.txt").write_text("the user's")
    files.claim_folder(new, "--out")
    files.claim_folder(old, "--out", force=True)
    figure = tmp_path / "report_profiles.png"
    files.claim_files([figure])
    new.mkdir()
    (new / "report.md").write_text("half")
    (old / "report.md").write_text("half")
    (old / "figs").mkdir()
    figure.write_bytes(b"png")
    files.discard_folders()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old"]
    assert [p.name for p in old.iterdir()] == ["notes.txt"]
    files.claim_folder(new, "--out")  # a success keeps them
    new.mkdir()
    files.keep_folders()
    files.discard_folders()
    assert new.is_dir()
    with pytest.raises(Exception, match="exists; refusing to overwrite"):
        files.claim_files([old / "notes.txt"])


def test_the_library_solve_takes_a_time_limit():
    from taptraj.errors import SolveError
    from taptraj.problem import load_problem
    from taptraj.solving import solve

    from taptraj import deadline
    from taptraj.verify import verify

    for name in ("square_positioning.yaml", "paper_positioning.yaml"):  # the planner checks it once a tap
        plan = solve(load_problem(ROOT / "problems" / name), time_limit=1e-9)
        assert plan.status.value == "solve_failed" and "time limit (raise it with time_limit=SECONDS)" in plan.message
    problem = load_problem(ROOT / "problems" / "paper_positioning.yaml")
    nominal = solve(problem)
    with deadline.time_limit(1e-9), pytest.raises(SolveError, match=r"time limit \(raise it with time_limit=SECONDS\)"):
        verify(problem, nominal)  # the verifier's slides check it too


def test_a_full_disk_is_one_line_and_leaves_no_file(tmp_path, monkeypatch, capsys):
    """stdout on a full device (`> /dev/full`): one line, exit 2, and the --csv the run wrote is gone."""
    import errno
    import io

    class Full(io.StringIO):
        def write(self, text):
            raise OSError(errno.ENOSPC, "No space left on device")

    csv = tmp_path / "traj.csv"
    monkeypatch.setattr(sys, "stdout", Full())
    code = main(["slide", DISK, "--v0", "0.3", "0", "--omega0", "1", "--rate", "100", "--csv", str(csv)])
    err = capsys.readouterr().err
    assert code == 2 and err == "taptraj slide: error: cannot write the output (No space left on device); nothing written\n"
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("fmt", [[], ["--json"]], ids=["text", "json"])
def test_a_closed_stdout_prints_nothing_and_keeps_the_files(fmt, tmp_path, monkeypatch, capsys):
    """stdout closed (`>&-`, sys.stdout None): the run asked for no printed result; the files it was
    asked for are written, whether the result is text or JSON (JSON was an internal error)."""
    csv = tmp_path / "traj.csv"
    monkeypatch.setattr(sys, "stdout", None)
    code = main(["slide", DISK, "--v0", "0.3", "0", "--omega0", "1", "--rate", "100", "--csv", str(csv), *fmt])
    assert code == 0 and capsys.readouterr().err == ""
    assert csv.read_text().splitlines()[0].split(",")[:4] == ["t", "x", "y", "theta"]
