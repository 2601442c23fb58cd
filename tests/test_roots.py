"""Brent's method (taptraj.roots) against scipy's brentq, which it ports: the same roots, bit for bit."""

import math

import pytest
from scipy.optimize import brentq as scipy_brentq

from taptraj.errors import SolveError
from taptraj.roots import brentq

FUNCTIONS = [lambda x: math.cos(x) - x, lambda x: x**3 - 2 * x - 5, lambda x: math.exp(x) - 10,
             lambda x: 1e-8 * math.atan(x - 0.3), lambda x: math.sin(3 * x) + 0.2, lambda x: (x - 1.1) ** 3]


@pytest.mark.parametrize("f", FUNCTIONS)
@pytest.mark.parametrize("bracket", [(-1.0, 3.0), (0.0, 4.0), (0.5, 2.5), (3.0, -1.0)])
@pytest.mark.parametrize("xtol", [2e-12, 1e-15])
def test_the_same_roots_as_scipy(f, bracket, xtol):
    try:
        expected = scipy_brentq(f, *bracket, xtol=xtol)
    except ValueError:
        with pytest.raises(ValueError):
            brentq(f, *bracket, xtol=xtol)
        return
    except RuntimeError:  # a cube's flat root: neither converges in 100 iterations at 1e-15
        with pytest.raises(SolveError):
            brentq(f, *bracket, xtol=xtol)
        return
    assert brentq(f, *bracket, xtol=xtol) == expected
    assert abs(f(expected)) < 1e-6 or abs(expected - 1.1) < 1e-4


def test_roots_at_the_ends_and_no_sign_change():
    assert brentq(lambda x: x - 1.0, 1.0, 2.0) == 1.0 and brentq(lambda x: x - 2.0, 1.0, 2.0) == 2.0
    with pytest.raises(ValueError):
        brentq(lambda x: x * x + 1, -1.0, 1.0)
