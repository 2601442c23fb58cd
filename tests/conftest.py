"""Fixtures shared by the planning tests; the disk cache of every test run in a fresh folder."""

import os
import shutil
import tempfile
from pathlib import Path

import pytest

# the tests never read or write the user's cache (taptraj.cache): one empty folder per run (per
# xdist worker), inherited by the commands the tests start in subprocesses
_CACHE = tempfile.mkdtemp(prefix="taptraj-test-cache-")
os.environ["TAPTRAJ_CACHE_DIR"] = _CACHE


def pytest_unconfigure(config):
    shutil.rmtree(_CACHE, ignore_errors=True)

from taptraj.problem import load_problem

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"


@pytest.fixture(scope="module")
def problems():
    """``problems(name)``: the shipped problem ``problems/<name>``, loaded once per module."""
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = load_problem(PROBLEMS / name)
        return cache[name]

    return get
