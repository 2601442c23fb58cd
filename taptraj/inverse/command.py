"""The command for a wanted twist: the inverse impact placed on the tapping device.

:func:`command_for_twist` solves the inverse impact (:func:`~taptraj.inverse.impact.inverse_impact`:
contact, approach and speed) and places the device ``standoff`` behind the contact along the
approach (:func:`place_device`), checking with the contact geometry that the striker first touches
the planned point. Commands as in :mod:`taptraj.model.device`.
"""

from __future__ import annotations

import math

import numpy as np

from taptraj.errors import SolveError
from taptraj.geometry import perp
from taptraj.inverse.impact import InverseImpact, inverse_impact
from taptraj.model.contact import TOL, ContactKind, NoContact, face_contact
from taptraj.model.device import Command, TappingDevice, check_speed_range
from taptraj.model.slider import Slider


def place_device(slider: Slider, device: TappingDevice, sol: InverseImpact, pose0) -> Command:
    """The command that delivers the inverse impact ``sol``: device ``standoff`` behind the
    contact along the approach, checked by the contact geometry.

    A point striker aims its tip at the contact. A flat face on a vertex is centred on it; a
    flat face meeting the boundary with one end is offset by half its width to the side where
    the rest of the face stays clear of the object (or centred, for a head-on strike).
    """
    h = sol.approach
    heading = math.atan2(h[1], h[0])
    w = device.striker.width
    side = perp(h)
    back = sol.contact.point - device.standoff * h
    if w == 0 or sol.kind is ContactKind.FACE:
        offsets = [0.0]
    else:
        # the face must lie outside the object: on the side where side . n < 0 seen from the contact
        s = -math.copysign(1.0, float(side @ sol.normal)) if abs(side @ sol.normal) > 1e-12 else 1.0
        offsets = [s * w / 2, 0.0, -s * w / 2]
    size = slider.body.footprint.size
    for off in offsets:
        cmd = Command(np.array([*(back + off * side), heading]), sol.speed)
        try:
            c = face_contact(slider.body.footprint, pose0, cmd.pose[:2], h, w)
        except NoContact:
            continue
        if np.hypot(*(c.point - sol.contact.point)) <= 1e3 * TOL * size and c.normal @ sol.normal > 1 - 1e-12:
            return cmd
    raise SolveError("could not place the striker so that it first touches the planned contact point")


def command_for_twist(slider: Slider, device: TappingDevice, v0, omega0: float, pose0=(0.0, 0.0, 0.0),
                      check_speed: bool = True, incidence_guess: float | None = None
                      ) -> tuple[Command, InverseImpact]:
    """The command that starts the object at ``pose0`` with twist ``(v0, omega0)`` (inverse impact).

    ``incidence_guess`` (rad) is passed to :func:`~taptraj.inverse.impact.inverse_impact`.
    Raises :class:`~taptraj.inverse.impact.ImpactInfeasible` if no tap gives the twist and
    :class:`~taptraj.errors.InfeasibleError` if it needs a speed outside the device's range.
    """
    pose0 = np.asarray(pose0, dtype=float)
    sol = inverse_impact(slider.body, pose0, device.striker, v0, omega0, incidence_guess)
    if check_speed:
        check_speed_range(device, sol.speed)
    return place_device(slider, device, sol, pose0), sol
