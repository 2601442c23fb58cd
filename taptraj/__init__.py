"""taptraj: mechanics, planning and control of impulsive manipulation (tapping) of planar sliders."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("taptraj")
except PackageNotFoundError:  # pragma: no cover - running from a source tree that is not installed
    __version__ = "0+unknown"
