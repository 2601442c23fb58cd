"""Package discovery only (the metadata is in pyproject.toml): every package under taptraj/ is found
automatically, and the viz/ folder with its subpackages is installed as taptraj.viz. A new
subpackage needs no edit here (tests/test_packaging.py builds the wheel and imports them all)."""

from setuptools import find_packages, setup

VIZ = ["taptraj.viz"] + [f"taptraj.viz.{p}" for p in find_packages("viz")]

setup(
    packages=find_packages(include=["taptraj", "taptraj.*"]) + VIZ,
    package_dir={"taptraj.viz": "viz"},
)
