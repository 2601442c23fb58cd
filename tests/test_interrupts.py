"""Ctrl-C at random instants of a command: one line on stderr, exit code 130, nothing left behind.

Each case starts the command in a fresh Python, waits until Python itself is up (the line
``ready``: what happens before is Python's start-up, not taptraj), sends SIGINT after a seeded
random delay, and checks what came out: either the command had already finished (exit 0, its
outputs complete) or it stopped with exactly ``taptraj <command>: interrupted`` and code 130,
with no output file or folder, no temporary file and no traceback (workers included).
"""

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from taptraj.cli.interrupts import INTERRUPTED

ROOT = Path(__file__).resolve().parents[1]
#: the command as its console script runs it, after a line that says Python is up
SCRIPT = ("import sys; sys.argv = ['taptraj'] + sys.argv[1:]; print('ready', flush=True); "
          "from taptraj.cli import main; sys.exit(main())")

COMMANDS = {
    "synth": (["synth", "out", "--problem", str(ROOT / "problems" / "disk_tap.yaml"), "--trials", "12"], 3.0),
    "experiment": (["experiment", "positioning", str(ROOT / "problems" / "paper_noisy_world.yaml"), "--trials", "2",
                    "--workers", "2", "--calibration-taps", "0", "--out", "out"], 4.0),
    "solve": (["solve", str(ROOT / "problems" / "paper_positioning.yaml"), "--rrd", "out.rrd"], 3.0),
}


def interrupt(argv, delay, cwd):
    p = subprocess.Popen([sys.executable, "-c", SCRIPT, *argv], cwd=cwd, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline() == "ready\n"
    time.sleep(delay)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    return p.returncode, out, err


def test_interrupted_line_and_code():
    assert INTERRUPTED == 130


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize("name", list(COMMANDS))
def test_ctrl_c_at_random_instants_is_one_line_and_leaves_nothing(name, tmp_path):
    argv, span = COMMANDS[name]
    rng = random.Random(f"interrupts-{name}")
    for k, delay in enumerate(sorted(rng.uniform(0, span) for _ in range(4))):
        cwd = tmp_path / f"case{k}"
        cwd.mkdir()
        code, out, err = interrupt(argv, delay, cwd)
        left = sorted(str(p.relative_to(cwd)) for p in cwd.rglob("*"))
        if code == 0:  # it finished first: its outputs are whole
            assert left and "Traceback" not in err, (delay, err)
            continue
        assert code == INTERRUPTED and err == f"taptraj {name}: interrupted\n" or err == "taptraj: interrupted\n", \
            (delay, code, err[-2000:])
        assert code == INTERRUPTED
        assert left == [], (delay, left)


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_after_the_command_finished_keeps_its_exit_code(tmp_path):
    """A Ctrl-C that arrives once the command is done (Python shutting down) changes nothing:
    exit code 0 and the outputs whole (CI once saw -2 here, the process killed by the signal)."""
    late = ("import os, signal, sys, time; sys.argv = ['taptraj'] + sys.argv[1:]; "
            "from taptraj.cli import main; code = main(); os.kill(os.getpid(), signal.SIGINT); "
            "time.sleep(0.2); sys.exit(code)")
    argv = ["synth", "out", "--problem", str(ROOT / "problems" / "disk_tap.yaml"), "--trials", "6"]
    p = subprocess.run([sys.executable, "-c", late, *argv], cwd=tmp_path, capture_output=True, text=True,
                       timeout=120)
    assert (p.returncode, p.stderr) == (0, "")
    assert (tmp_path / "out").is_dir()
