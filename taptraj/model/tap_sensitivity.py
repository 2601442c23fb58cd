"""How a tap's outcome changes with the device pose: the Jacobian of paper §3.4.1.

The object's rest pose after a tap is a chain (world frame; device pose ``d = (px, py, psi)``:
where the striker starts, m, m, and its heading, rad; striker speed ``V`` fixed):

    d  --(contact geometry and Routh's impact: analytic)-->  twist (vx, vy, omega)
       --(the slide to rest: numerical)-->  final pose (x, y, theta)

so ``J = J_slide @ J_twist`` (3 x 3). As the paper says, every factor but the slide is analytic:

* :func:`disk_point_twist_jacobian` — a uniform disk (radius R, mass M, inertia I, centre of mass
  at the centre c) struck by a point striker (mass m, friction mu, restitution e). With the
  striker's line at signed offset ``b = (p - c) . h_perp`` from the centre (``h`` the heading,
  ``h_perp = z x h``) and ``s = b / R``, ``C = sqrt(1 - s^2)``, the inward normal is
  ``n = C h - s h_perp`` and the tangent ``t = z x n``; the contact offset is ``r = -R n``, so the
  contact-space inverse mass is diagonal, ``K = diag(a, k_t)`` with ``a = 1/M + 1/m`` and
  ``k_t = a + R^2 / I``, and Routh's method has a closed form
  (:func:`~taptraj.model.impact.routh_impulse_decoupled`, with its derivative in the striker's
  contact velocity ``u = (V C, V s)``): ``P_n = (1 + e) V C / a``,
  ``P_t = sign(s) min(mu P_n, V |s| / k_t)``. The twist is ``v0 = (P_n n + P_t t) / M``,
  ``omega0 = -R P_t / I``. Its derivatives with respect to ``d`` follow by the chain rule through
  ``s(d)`` and ``h(psi)`` (written out in the code); the tests check :func:`disk_point_twist`
  against the forward model's step-by-step Routh impact (:func:`~taptraj.model.impact.impact_on_body`).
* :func:`slide_jacobian` — d(final pose)/d(twist) by central differences of the log-speed slide
  (the log-speed integration :func:`~taptraj.model.sliding.slide`, or the scaling-law table for
  speed when many are needed): there is no analytic form of the sliding displacements (§2.1).

:func:`tap_jacobian` multiplies them; :func:`forward_jacobian` is the independent check, central
differences of the full forward model (:func:`~taptraj.model.device.simulate_command`).
Moving the device along its own heading only changes when the striker arrives, not how it hits:
that column of ``J`` is zero (up to the differences' noise in the check).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taptraj.errors import InfeasibleError
from taptraj.geometry import perp, unit
from taptraj.model.device import Command, TappingDevice, simulate_command
from taptraj.model.impact import routh_impulse_decoupled
from taptraj.model.impulse import contact_inverse_mass_nt, impulse_twist
from taptraj.model.shapes import Disk
from taptraj.model.slider import Slider
from taptraj.model.sliding import slide

#: relative step of the slide's central differences (of the speed norm)
SLIDE_STEP = 1e-4


@dataclass(frozen=True)
class TwistJacobian:
    """The twist a device pose gives and its derivative.

    ``twist`` (3,) = (vx, vy, omega) (m/s, m/s, rad/s, world); ``jacobian`` (3, 3) its derivative
    with respect to the device pose (px, py, psi) (1/s per m, rad/s per rad, ...); ``sticking``
    whether the contact stuck (else it slid throughout).
    """

    twist: np.ndarray
    jacobian: np.ndarray
    sticking: bool


def _check_disk(slider: Slider, device: TappingDevice) -> Disk:
    body = slider.body
    fp = body.footprint
    if not isinstance(fp, Disk) or np.any(np.abs(body.com) > 1e-12) or not slider.friction.axisymmetric:
        raise InfeasibleError("the analytic impact Jacobian is for a disk with its centre of mass at its centre")
    if device.striker.flat:
        raise InfeasibleError("the analytic impact Jacobian is for a point striker")
    return fp


def disk_point_twist_jacobian(slider: Slider, device: TappingDevice, command: Command, pose0) -> TwistJacobian:
    """The twist of ``command`` fired at the disk resting at ``pose0``, and its Jacobian (see module).

    Raises
    ------
    InfeasibleError
        If the object is not a centred disk, the striker not a point, or the striker misses.
    """
    fp = _check_disk(slider, device)
    R, M, I = fp.radius, slider.body.mass, slider.body.inertia
    st = device.striker
    V = float(command.speed)
    px, py, psi = (float(q) for q in command.pose)
    h = unit(psi)
    hp = perp(h)
    p = np.array([px, py]) - np.asarray(pose0, float)[:2]
    b = float(p @ hp)
    s = b / R
    if abs(s) >= 1 or float(p @ h) > -math.sqrt(max(R * R - b * b, 0.0)):
        raise InfeasibleError("the striker's path misses the disk (or starts inside it)")
    C = math.sqrt(1 - s * s)
    dC = -s / C
    # contact normal n = C h - s h_perp at r = -R n: K is diagonal, Routh's method in closed form
    n = C * h - s * hp
    k_n, _, k_t = contact_inverse_mass_nt(M, I, -R * n, n, st.mass)
    (Pn, Pt), dP_du, sticking = routh_impulse_decoupled(k_n, k_t, (V * C, V * s), st.mu, st.restitution)
    dPn, dPt = dP_du @ np.array([V * dC, V])  # u = (V C, V s): its derivative in s
    # the impulse in the (h, h_perp) frame, and its derivative in s
    Ph, Pp = Pn * C + Pt * s, -Pn * s + Pt * C
    dPh = dPn * C + Pn * dC + dPt * s + Pt
    dPp = -dPn * s - Pn + dPt * C + Pt * dC
    # s = b / R with b = p . h_perp: db/dpx, db/dpy = h_perp, db/dpsi = -p . h
    ds = np.array([hp[0], hp[1], -float(p @ h)]) / R
    dP = np.outer(dPh * h + dPp * hp, ds)  # (2, 3) through s
    dP[:, 2] += Ph * hp - Pp * h  # the frame turns with psi
    P = Ph * h + Pp * hp
    twist = np.array(impulse_twist(M, I, -R * n, P))  # omega0 = (r x P) / I = -R P_t / I
    jac = np.vstack([dP / M, -R * dPt * ds / I])
    return TwistJacobian(twist, jac, bool(sticking))


def disk_point_twist(slider: Slider, device: TappingDevice, command: Command, pose0) -> np.ndarray:
    """The closed-form twist (3,) of the analytic Jacobian (for checks against the forward model's impact)."""
    return disk_point_twist_jacobian(slider, device, command, pose0).twist


def _final(slider: Slider, twist, pose0, table, rtol: float) -> np.ndarray:
    if table is not None:
        return table.final(twist[:2], float(twist[2]), pose0)[0]
    return slide(slider, twist[:2], float(twist[2]), pose0, rtol=rtol).final_pose


def slide_jacobian(slider: Slider, twist, pose0, table=None, rtol: float = 1e-11,
                   step: float = SLIDE_STEP) -> np.ndarray:
    """d(final pose)/d(twist) (3, 3) at ``twist`` from ``pose0``, by central differences.

    ``table`` (a :class:`~taptraj.inverse.slide_table.SlideTable`) evaluates the slides by the
    scaling law (microseconds, exact to about 2e-10); else :func:`~taptraj.model.sliding.slide`
    at ``rtol``. The step is ``step`` times the twist's speed norm (in each component's units).
    """
    twist = np.asarray(twist, float)
    pose0 = np.asarray(pose0, float)
    rho = slider.rho
    s0 = math.hypot(twist[0], twist[1], rho * twist[2])
    h = step * s0 * np.array([1.0, 1.0, 1.0 / rho])
    J = np.zeros((3, 3))
    for j in range(3):
        dz = np.zeros(3)
        dz[j] = h[j]
        J[:, j] = (_final(slider, twist + dz, pose0, table, rtol) - _final(slider, twist - dz, pose0, table, rtol)) / (2 * h[j])
    return J


@dataclass(frozen=True)
class TapJacobian:
    """The Jacobian of a tap's final pose with respect to the device pose (SI units, world frame).

    ``jacobian`` (3, 3) = ``slide @ twist_jacobian.jacobian``: rows (x, y, theta) of the final pose
    (m, m, rad), columns (px, py, psi) of the device pose (m, m, rad). ``final_pose`` (3,) the tap's
    rest pose. :meth:`in_units` rescales it, e.g. to the paper's (mm, deg).
    """

    jacobian: np.ndarray
    slide: np.ndarray
    twist: TwistJacobian
    final_pose: np.ndarray

    def in_units(self, length: float = 1e3, angle: float = 180 / math.pi) -> np.ndarray:
        """The Jacobian with lengths in 1/``length`` m and angles in 1/``angle`` rad (default mm, deg)."""
        S = np.diag([length, length, angle])
        return S @ self.jacobian @ np.linalg.inv(S)

    def norm(self, length: float = 1e3, angle: float = 180 / math.pi) -> float:
        """Spectral norm of :meth:`in_units`: the largest gain from a device error to an object error."""
        return float(np.linalg.norm(self.in_units(length, angle), 2))


def tap_jacobian(slider: Slider, device: TappingDevice, command: Command, pose0, table=None,
                 rtol: float = 1e-11) -> TapJacobian:
    """The §3.4.1 Jacobian of ``command`` fired at the disk resting at ``pose0`` (see module).

    Examples
    --------
    >>> from taptraj.problem import load_problem
    >>> p = load_problem("problems/paper_positioning.yaml")
    >>> cmd = Command(np.array([-0.07, 0.01, 0.0]), 0.5)
    >>> J = tap_jacobian(p.slider, p.device, cmd, np.zeros(3)).jacobian
    >>> bool(np.all(J[:, 0] == 0))  # moving the device along its heading changes nothing
    True
    """
    tj = disk_point_twist_jacobian(slider, device, command, pose0)
    Js = slide_jacobian(slider, tj.twist, pose0, table, rtol)
    final = _final(slider, tj.twist, np.asarray(pose0, float), table, rtol)
    return TapJacobian(Js @ tj.jacobian, Js, tj, final)


def forward_jacobian(slider: Slider, device: TappingDevice, command: Command, pose0, step=(1e-6, 1e-6, 1e-6),
                     rtol: float = 1e-12) -> np.ndarray:
    """Central differences (3, 3) of the full forward model's final pose in the device pose
    (``step`` in m, m, rad): contact, Routh's impact and the slide, nothing analytic."""
    J = np.zeros((3, 3))
    base = np.asarray(command.pose, float)
    for j in range(3):
        d = np.zeros(3)
        d[j] = step[j]
        hi = simulate_command(slider, device, Command(base + d, command.speed), pose0, rtol).final_pose
        lo = simulate_command(slider, device, Command(base - d, command.speed), pose0, rtol).final_pose
        J[:, j] = (hi - lo) / (2 * step[j])
    return J
