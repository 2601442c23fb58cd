"""The command line: results as JSON, user errors as one line with exit code 2."""

import json
import math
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
        (["slide", DISK, "--v0", "1e200", "0", "--omega0", "1"], "not a finite, physical value"),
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
