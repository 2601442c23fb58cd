"""The tapping device: commands, and what a command does to the object (impact, then slide).

A **command** is a device pose ``(x, y, heading)`` in the world (m, m, rad) and a striker
speed (m/s). The pose is where the striker's tip (point striker) or the centre of its face
(flat striker) starts; the striker flies along the heading at constant speed (no forces act
on it in the plane before contact). The **standoff** (m) is the distance it travels to the
contact: the planner puts the device ``standoff`` behind the contact point along the heading
(for a flat face struck near one end, the face centre is offset across the heading as well).
A flat face lies across the heading, so its normal is the heading.

Firing a command (:func:`simulate_command`, the one composition every consumer fires through:
the planners' nominal model, the shooting verifier, the simulated plant, the NLP's shooting):
first contact of the striker's path with the object's outline at its pose
(:func:`taptraj.model.contact.face_contact`), contact normal, impact
(:func:`taptraj.model.impact.planar_impact`), initial twist, slide to rest (by default
:func:`taptraj.model.sliding.slide`; the caller may choose another integration of the same
equations). A command that misses the object raises :class:`~taptraj.errors.InfeasibleError`
saying so.

Pose resolution (paper §3.4): :func:`round_command` rounds the position to a grid of
``position_resolution`` and the heading to multiples of ``heading_resolution`` (world frame),
as in the high-precision experiments; re-simulate the rounded command to see its effect.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from taptraj.errors import InfeasibleError
from taptraj.geometry import wrap_heading
from taptraj.model.contact import FaceContact, NoContact, face_contact
from taptraj.model.impact import Impact, Striker, impact_on_body
from taptraj.model.slider import Slider
from taptraj.model.sliding import Rest, Slide, slide


@dataclass(frozen=True)
class TappingDevice:
    """A striker on a positioning device.

    Parameters
    ----------
    striker : Striker
        Mass, friction, restitution and shape of the striker.
    speed_min, speed_max : float
        Range of striker speeds the device can fire (m/s).
    standoff : float
        Distance (m) from the device pose to the contact point along the heading.
    position_resolution : float
        Grid (m) to which the device position is rounded when rounding is asked for (§3.4).
    heading_resolution : float
        Step (rad) to which the device heading is rounded when rounding is asked for.
    round_to_resolution : bool
        Whether the device can only be placed on that grid (paper §3.4): planners then round
        every command and plan on from the pose the rounded command really reaches.
    """

    striker: Striker = field(default_factory=Striker)
    speed_min: float = 0.0
    speed_max: float = math.inf
    standoff: float = 0.02
    position_resolution: float = 0.015
    heading_resolution: float = math.radians(10.0)
    round_to_resolution: bool = False


@dataclass(frozen=True)
class Command:
    """Device pose ``pose`` (3,) = (x m, y m, heading rad), world frame, and ``speed`` (m/s)."""

    pose: np.ndarray
    speed: float

    @property
    def heading(self) -> np.ndarray:
        """Unit vector of the striker's direction of travel."""
        return np.array([math.cos(self.pose[2]), math.sin(self.pose[2])])

    @property
    def velocity(self) -> np.ndarray:
        """Striker velocity (m/s, world)."""
        return self.speed * self.heading

    def to_dict(self) -> dict:
        return {"pose": [float(q) for q in self.pose], "speed": float(self.speed)}


def round_command(command: Command, device: TappingDevice) -> Command:
    """The command with its position rounded to ``position_resolution`` and its heading to
    multiples of ``heading_resolution`` (world frame; heading kept in (-pi, pi]).

    A rounded heading can put a flat face exactly flush with a polygon edge, where the contact
    is the middle of the overlap by convention (see the flush rule in
    :mod:`taptraj.model.contact`): the re-simulated outcome there is one point of a spread.
    """
    dx, dh = device.position_resolution, device.heading_resolution
    x, y, h = (float(q) for q in command.pose)
    h = wrap_heading(round(h / dh) * dh)
    return Command(np.array([round(x / dx) * dx, round(y / dx) * dx, h]), command.speed)


#: how a fired command's slide to rest is computed: ``(slider, v0, omega0, pose0) -> Slide`` (or any
#: result with ``final_pose`` and ``stop_time``, such as :class:`~taptraj.model.sliding.Rest`)
RestFunction = Callable[[Slider, np.ndarray, float, np.ndarray], "Slide | Rest"]


@dataclass(frozen=True, eq=False)
class TapOutcome:
    """What one command did: contact, impact and slide, world frame.

    ``command`` the command; ``pose0`` (3,) the object's footprint pose before the tap;
    ``contact`` the first contact (point, inward normal, kind, distance travelled);
    ``impact`` the solved impact (impulse N s, mode, initial twist, striker velocity after);
    ``slide`` the slide to rest (a :class:`~taptraj.model.sliding.Rest` where only its end was
    computed). Convenience properties give what loggers and reports need.
    """

    command: Command
    pose0: np.ndarray
    contact: FaceContact
    impact: Impact
    slide: Slide | Rest

    @property
    def final_pose(self) -> np.ndarray:
        return self.slide.final_pose

    @property
    def contact_point(self) -> np.ndarray:
        return self.contact.point

    @property
    def stop_time(self) -> float:
        """Seconds from the impact to rest."""
        return float(self.slide.stop_time)

    @property
    def impulse(self) -> np.ndarray:
        return self.impact.impulse

    @property
    def mode(self) -> str:
        return self.impact.mode.value

    @property
    def twist(self) -> np.ndarray:
        """Initial twist (vx, vy, omega): m/s, m/s, rad/s, world frame, centre of mass."""
        return np.array([*self.impact.object_velocity, self.impact.object_omega])

    @property
    def impact_time(self) -> float:
        """Seconds from firing to contact (standoff travel at the command's speed)."""
        return self.contact.distance / self.command.speed


def first_contact(slider: Slider, device: TappingDevice, command: Command, pose0) -> FaceContact:
    """Where the striker first touches the object at footprint pose ``pose0``.

    Raises
    ------
    InfeasibleError
        If the striker's path misses the object, the object lies behind the device, or the
        striker starts overlapping it.
    """
    try:
        return face_contact(slider.body.footprint, np.asarray(pose0, float), command.pose[:2],
                            command.heading, device.striker.width)
    except NoContact as e:
        p = command.pose
        raise InfeasibleError(
            f"command at ({p[0]:+.4f}, {p[1]:+.4f}) m heading {math.degrees(p[2]):+.2f} deg: {e.reason}"
        ) from None


def simulate_command(slider: Slider, device: TappingDevice, command: Command, pose0=(0.0, 0.0, 0.0),
                     rtol: float = 1e-10, rest: RestFunction | None = None) -> TapOutcome:
    """Fire ``command`` at the object resting at ``pose0``: contact, impact, slide to rest.

    Parameters
    ----------
    slider : Slider
    device : TappingDevice
    command : Command
    pose0 : array_like, shape (3,)
        The object's footprint pose (m, m, rad) before the tap.
    rtol : float
        Relative tolerance of the slide integration (of the default ``rest``).
    rest : callable, optional
        ``rest(slider, v0, omega0, pose0)``: the slide to rest from the impact's twist. Default
        :func:`~taptraj.model.sliding.slide` at ``rtol``; the shooting verifier integrates in time
        (:func:`~taptraj.model.timed_slide.slide_in_time`), the planners' nominal model reads the
        scaling-law table.

    Returns
    -------
    TapOutcome

    Raises
    ------
    InfeasibleError
        If the speed is not positive or the striker misses the object (or starts overlapping it).

    Examples
    --------
    >>> from taptraj.config import slider_from_blocks
    >>> s = slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3})
    >>> dev = TappingDevice(Striker(mu=0.3, restitution=0.5))
    >>> out = simulate_command(s, dev, Command(np.array([-0.07, 0.0, 0.0]), 0.5))
    >>> out.mode, round(float(out.final_pose[0]), 6)  # head on: v0 = (1 + e) u, x = v0^2 / (2 mu g)
    ('sticking', 0.095566)
    """
    pose0 = np.asarray(pose0, dtype=float)
    if not command.speed > 0:
        raise InfeasibleError(f"striker speed must be > 0 (got {command.speed})")
    contact = first_contact(slider, device, command, pose0)
    imp = impact_on_body(slider.body, pose0, contact.point, contact.normal, command.velocity, device.striker)
    if rest is None:
        sl = slide(slider, imp.object_velocity, imp.object_omega, pose0, rtol=rtol)
    else:
        sl = rest(slider, imp.object_velocity, imp.object_omega, pose0)
    return TapOutcome(command, pose0, contact, imp, sl)


def check_speed_range(device: TappingDevice, speed: float, scale_note: str = "") -> None:
    """InfeasibleError if ``speed`` is outside the device's range (``scale_note`` is appended)."""
    if speed > device.speed_max * (1 + 1e-12):
        raise InfeasibleError(f"needs striker speed {speed:.4g} m/s, above the device's maximum "
                              f"{device.speed_max:g} m/s{scale_note}")
    if speed < device.speed_min * (1 - 1e-12):
        raise InfeasibleError(f"needs striker speed {speed:.4g} m/s, below the device's minimum "
                              f"{device.speed_min:g} m/s{scale_note}")
