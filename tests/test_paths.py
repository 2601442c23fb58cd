"""Paths the system refuses and files in the encodings spreadsheets write, on every command that
takes them: a name too long for the file system, a trial CSV with a byte-order mark, bytes that
are not UTF-8 or a field longer than the csv module reads, and a cache folder pointed at the
user's own files. Each is answered, or refused on one line with exit code 2, naming the option or
file and writing nothing."""

import shutil
from pathlib import Path

import numpy as np
import pytest

from taptraj import cache
from taptraj.cli import main
from taptraj.diagnosis.experiment import load_experiment, read_poses
from taptraj.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = str(ROOT / "problems" / "disk_tap.yaml")
POSITIONING = str(ROOT / "problems" / "paper_positioning.yaml")
EXPERIMENT = ROOT / "problems" / "experiments" / "clean_disk"
LONG = "a" * 300  # one path component longer than any file system's 255 bytes


@pytest.mark.parametrize("argv,names", [
    (["slide", PROBLEM, "--v0", "0.1", "0", "--omega0", "0", "--rate", "10", "--csv", "{L}.csv"], "--csv {L}.csv"),
    (["solve", POSITIONING, "--rrd", "{L}.rrd"], "--rrd {L}.rrd"),
    (["synth", "{L}", "--problem", PROBLEM, "--trials", "6"], "OUT {L}"),
    (["diagnose", "{L}"], "{L}: not an experiment folder"),
    (["diagnose", str(EXPERIMENT), "--report", "{L}.md"], "--report {L}.md"),
    (["diagnose", str(EXPERIMENT), "--write-model", "{L}.yaml"], "--write-model {L}.yaml"),
    (["experiment", "sensitivity", POSITIONING, "--out", "{L}"], "--out {L}"),
    (["slide", "{L}.yaml", "--v0", "0.1", "0", "--omega0", "0"], "{L}.yaml: cannot read (File name too long)"),
], ids=["slide --csv", "solve --rrd", "synth OUT", "diagnose FOLDER", "diagnose --report", "diagnose --write-model",
        "experiment --out", "the input"])
def test_a_name_too_long_is_refused_on_one_line_before_any_work(argv, names, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = [a.replace("{L}", str(tmp_path / LONG)) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and ": error: " in err, err
    assert names.replace("{L}", str(tmp_path / LONG)) in err, err
    assert list(tmp_path.iterdir()) == []


def _experiment_copy(tmp_path: Path) -> Path:
    folder = tmp_path / "experiment"
    shutil.copytree(EXPERIMENT, folder)
    return folder


def test_a_trial_file_name_too_long_names_its_key(tmp_path):
    folder = _experiment_copy(tmp_path)
    yml = folder / "experiment.yaml"
    yml.write_text(yml.read_text().replace("file: trial_000.csv", f"file: {LONG}.csv", 1))
    for allow_outside in (False, True):
        with pytest.raises(ConfigError) as e:
            load_experiment(folder, allow_outside=allow_outside)
        assert f"experiment.yaml: trials[0].file: {LONG}.csv: unusable file name (File name too long)" in str(e.value)


ROWS = "t,x,y,theta\n0.0,0.001,0.002,0.1\n0.002,0.0015,0.0025,0.12\n0.004,0.002,0.003,0.13\n"


def test_a_csv_with_a_byte_order_mark_reads_as_without(tmp_path):
    plain, marked = tmp_path / "plain.csv", tmp_path / "marked.csv"
    plain.write_text(ROWS)
    marked.write_bytes(b"\xef\xbb\xbf" + ROWS.encode())  # what a spreadsheet's "CSV UTF-8" export starts with
    t, pose = read_poses(marked)
    assert t.tolist() == [0.0, 0.002, 0.004]
    assert pose.tolist() == [[0.001, 0.002, 0.1], [0.0015, 0.0025, 0.12], [0.002, 0.003, 0.13]]
    assert np.array_equal(read_poses(plain)[1], pose)


@pytest.mark.parametrize("content,needle", [
    (ROWS.encode() + b"0.006,\xff\xfe,0,0\n", "row 5: not UTF-8 text"),  # latin-1 or UTF-16 bytes, line 5
    ((ROWS + "1" * 200_000 + ",0,0,0\n").encode(), "row 5: not a t,x,y,theta row (field larger than field limit"),
], ids=["not UTF-8", "a huge field"])
def test_a_csv_that_is_not_text_or_rows_is_one_line_naming_the_row(tmp_path, content, needle):
    p = tmp_path / "trial.csv"
    p.write_bytes(content)
    with pytest.raises(ConfigError) as e:
        read_poses(p)
    assert str(e.value).startswith(f"{p}: {needle}") and "\n" not in str(e.value), str(e.value)


def test_the_cache_counts_and_clears_only_its_own_entries(tmp_path, monkeypatch, capsys):
    folder = tmp_path / "data"  # TAPTRAJ_CACHE_DIR pointed at a folder of the user's
    folder.mkdir()
    mine = {"measurements.npz": b"user", "notes.txt": b"user", "slide-table-old.npz": b"user",
            ".tmp-notmine.npz": b"user"}
    for name, data in mine.items():
        (folder / name).write_bytes(data)
    monkeypatch.setenv("TAPTRAJ_CACHE_DIR", str(folder))
    cache.store("slide-table", ("a key",), {"X": np.arange(3.0)})
    assert cache.load("slide-table", ("a key",), ("X",))["X"].tolist() == [0.0, 1.0, 2.0]
    assert cache.info().entries == {"slide-table": 1}
    assert main(["cache", "clear"]) == 0
    assert "removed 1 entries" in capsys.readouterr().out
    assert sorted(p.name for p in folder.iterdir()) == sorted(mine)
    assert all((folder / n).read_bytes() == b"user" for n in mine)


def test_a_cache_folder_name_too_long_is_no_cache(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("TAPTRAJ_CACHE_DIR", str(tmp_path / LONG))
    cache.store("tap-fan", ("k",), {"X": np.zeros(2)})  # skipped, like a read-only cache
    assert cache.load("tap-fan", ("k",), ("X",)) is None
    assert cache.info().entries == {} and cache.clear() == 0
    assert main(["cache", "info"]) == 0 and "0 entries" in capsys.readouterr().out
    assert list(tmp_path.iterdir()) == []


def _digests(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.parametrize("flag,name", [("--write-model", "experiment.yaml"), ("--report", "trial_003.csv"),
                                       ("--rrd", "experiment.yaml")])
def test_diagnose_never_replaces_its_experiment_even_with_force(flag, name, tmp_path, capsys):
    """--force allows replacing files, not the experiment's own experiment.yaml or trial CSVs
    (found once experiment.yaml is read, before the diagnosis runs)."""
    folder = _experiment_copy(tmp_path)
    before = _digests(folder)
    target = folder / name
    if flag == "--rrd":  # the recording's extension: a link named .rrd to the experiment's file
        (tmp_path / "link.rrd").symlink_to(target)
        target = tmp_path / "link.rrd"
    assert main(["diagnose", str(folder), flag, str(target), "--force"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{flag} {target}: the same file as the input" in err, err
    assert _digests(folder) == before


def test_synth_and_experiment_never_write_over_their_problem_file_even_with_force(tmp_path, capsys):
    folder = tmp_path / "out"
    folder.mkdir()
    problem = folder / "experiment.yaml"  # the name synth writes
    problem.write_text(Path(PROBLEM).read_text())
    before = _digests(folder)
    assert main(["synth", str(folder), "--problem", str(problem), "--trials", "6", "--force"]) == 2
    assert f"OUT {folder}: holds the input {problem}" in capsys.readouterr().err
    positioning = folder / "report.md"  # the name an experiment's report has
    positioning.write_text(Path(POSITIONING).read_text())
    before = _digests(folder)
    assert main(["experiment", "sensitivity", str(positioning), "--out", str(folder), "--force"]) == 2
    assert f"--out {folder}: holds the input {positioning}" in capsys.readouterr().err
    assert _digests(folder) == before


def test_an_experiment_yaml_linking_outside_the_folder_is_not_read(tmp_path):
    """The folder's own experiment.yaml, a link to a file elsewhere, is refused like a trial file
    leaving the folder (a shared folder never makes taptraj read files outside it)."""
    folder = _experiment_copy(tmp_path)
    outside = tmp_path / "elsewhere.yaml"
    (folder / "experiment.yaml").rename(outside)
    (folder / "experiment.yaml").symlink_to(outside)
    with pytest.raises(ConfigError, match=r"experiment\.yaml: a link to .*elsewhere\.yaml, outside the experiment folder"):
        load_experiment(folder)
    assert len(load_experiment(folder, allow_outside=True).trials) == outside.read_text().count("\n- id: ")


@pytest.mark.parametrize("name,why", [("/abs/trial.csv", "an absolute path"), ("../trial.csv", "a path with '..'"),
                                      ("sub/../../trial.csv", "a path with '..'")])
def test_a_trial_path_leaving_the_folder_is_refused_saying_why(name, why, tmp_path):
    folder = _experiment_copy(tmp_path)
    yml = folder / "experiment.yaml"
    yml.write_text(yml.read_text().replace("file: trial_002.csv", f"file: {name}", 1))
    with pytest.raises(ConfigError) as e:
        load_experiment(folder)
    assert str(e.value) == (f"{yml}: trials[2].file: {name}: {why}; trial files must lie inside the experiment "
                            "folder (--allow-outside reads it anyway)")


def test_a_link_leaving_the_folder_and_too_few_trials_are_refused_in_full(tmp_path):
    folder = _experiment_copy(tmp_path)
    (tmp_path / "outside.csv").write_bytes((folder / "trial_001.csv").read_bytes())
    (folder / "trial_001.csv").unlink()
    (folder / "trial_001.csv").symlink_to(tmp_path / "outside.csv")
    yml = folder / "experiment.yaml"
    with pytest.raises(ConfigError) as e:
        load_experiment(folder)
    assert str(e.value) == (f"{yml}: trials[1].file: trial_001.csv: a link to {tmp_path / 'outside.csv'}, outside "
                            "the experiment folder (--allow-outside reads it anyway)")
    doc = yml.read_text()
    yml.write_text(doc[:doc.index("- id: trial_003")])  # trials 0, 1 (the link, read with --allow-outside), 2
    with pytest.raises(ConfigError) as e:
        load_experiment(folder, allow_outside=True)
    assert str(e.value) == f"{yml}: 3 good trial(s), need at least 6"
