"""Fixtures shared by the planning tests."""

from pathlib import Path

import pytest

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
