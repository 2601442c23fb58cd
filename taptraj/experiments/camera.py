"""The overhead camera of the paper's setup (§3.3): how the closed loop sees the object.

An observation of the true footprint-centre pose ``(x, y, theta)`` (m, m, rad, world frame) is
the pose plus independent Gaussian noise (``position_noise`` per axis, ``heading_noise``), then
rounded to the camera's resolution (``position_resolution`` a grid of world positions, e.g. one
pixel; ``heading_resolution`` a step of headings; 0 turns rounding off). The paper's 1 mm and
1 degree accuracy was "limited in part by ... the resolution of the overhead camera"; the
defaults (0.1 mm and 0.1 degree noise, a 0.25 mm pixel and 0.25 degree steps) keep the camera's
error a few times smaller than that tolerance. The closed loop stops on a reading within the
tolerance less the rounding (:meth:`Camera.reading_tolerance`), not on one that merely equals it.

:meth:`Camera.observe` draws exactly three standard normals per observation (see
:mod:`taptraj.experiments.plant` on common random numbers).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field, field_validator

from taptraj.config import Block, angle_field
from taptraj.problem import Tolerance

#: standard normals one observation draws
DRAWS_PER_OBSERVATION = 3


class CameraSpec(Block):
    """The ``camera:`` block of an experiment file (every key optional)."""

    position_noise: float = Field(1e-4, ge=0, le=0.01, description="m, 1-sigma noise per world axis")
    heading_noise: float = Field(math.radians(0.1), ge=0, le=math.radians(10),
                                 description="rad (or e.g. '0.1deg'), 1-sigma heading noise")
    position_resolution: float = Field(2.5e-4, ge=0, le=0.01, description="m, position grid (a pixel); 0: none")
    heading_resolution: float = Field(math.radians(0.25), ge=0, le=math.radians(10),
                                      description="rad, heading step; 0: none")

    _angles = field_validator("heading_noise", "heading_resolution", mode="before")(angle_field)

    @classmethod
    def perfect(cls) -> "CameraSpec":
        """A camera that sees the true pose."""
        return cls(position_noise=0, heading_noise=0, position_resolution=0, heading_resolution=0)


class Camera:
    """Observes poses (see the module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> Camera(CameraSpec.perfect()).observe([0.01, 0.0, 0.2], np.random.default_rng(0)).tolist()
    [0.01, 0.0, 0.2]
    """

    def __init__(self, spec: CameraSpec | None = None):
        self.spec = spec or CameraSpec()

    def reading_tolerance(self, tolerance: Tolerance) -> Tolerance:
        """The tolerance a reading must meet so that every pose it could have been rounded from is
        within ``tolerance``: the position less half a pixel's diagonal, the heading less half a
        heading step (each at least half of ``tolerance``'s). A reading exactly on the tolerance
        stands for true poses on both sides of it: with 0.25 degree steps and a 1 degree
        tolerance, the reading 1.00 degree for any true error from 0.875 to 1.125 degree."""
        s = self.spec
        return Tolerance(max(tolerance.position - s.position_resolution / math.sqrt(2), tolerance.position / 2),
                         max(tolerance.heading - s.heading_resolution / 2, tolerance.heading / 2))

    def observe(self, pose, rng: np.random.Generator) -> np.ndarray:
        """The observed pose (3,) of the true ``pose`` (3,)."""
        s = self.spec
        z = rng.standard_normal(DRAWS_PER_OBSERVATION)
        p = np.asarray(pose, float) + z * [s.position_noise, s.position_noise, s.heading_noise]
        if s.position_resolution > 0:
            p[:2] = np.round(p[:2] / s.position_resolution) * s.position_resolution
        if s.heading_resolution > 0:
            p[2] = round(p[2] / s.heading_resolution) * s.heading_resolution
        return p
