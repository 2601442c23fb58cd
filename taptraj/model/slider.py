"""A slider: a body on a surface, with its friction law. The one object every model consumer uses.

Units and frames as in :mod:`taptraj.model.shapes`. ``mu`` is the support friction coefficient,
``g`` gravity (m/s^2), ``torque_scale`` the paper's §2.3 factor on the frictional torque.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property


from taptraj.model.friction import FrictionLaw, friction_law, ops_for
from taptraj.model.shapes import Body

G_DEFAULT = 9.81


@dataclass(frozen=True, eq=False)
class Slider:
    """A body sliding on a support surface under Coulomb friction.

    Parameters
    ----------
    body : Body
        Footprint, mass, inertia, centre of mass and support distribution.
    mu : float
        Coefficient of friction between object and table.
    torque_scale : float
        Factor on the frictional torque (paper §2.3); 1 is the plain Coulomb model.
    g : float
        Gravity, m/s^2.
    law : FrictionLaw, optional
        Override the friction law (else built from the body and ``torque_scale``).
    """

    body: Body
    mu: float
    torque_scale: float = 1.0
    g: float = G_DEFAULT
    law: FrictionLaw | None = field(default=None)

    @cached_property
    def friction(self) -> FrictionLaw:
        return self.law if self.law is not None else friction_law(self.body, self.torque_scale)

    @property
    def rho(self) -> float:
        """Radius of gyration (m); the speed norm is s = sqrt(|v|^2 + (rho omega)^2)."""
        return self.body.gyration_radius

    @property
    def axisymmetric(self) -> bool:
        return self.friction.axisymmetric

    def with_law(self, law: FrictionLaw) -> "Slider":
        """The same body and surface with another friction law (for studies and diagnosis)."""
        return Slider(self.body, self.mu, self.torque_scale, self.g, law)

    def acceleration(self, theta, vx, vy, omega):
        """World-frame accelerations ``(ax, ay, alpha)`` of the COM for a world-frame twist.

        Works on numpy arrays (broadcast) and on CasADi expressions alike.
        """
        ops = ops_for(theta, vx, vy, omega)
        c, s = ops.cos(theta), ops.sin(theta)
        # twist into the body frame, friction there, force back to the world frame
        bx, by = c * vx + s * vy, -s * vx + c * vy
        if self.friction.heading_dependent:
            fx, fy, t = self.friction.wrench_at(theta, bx, by, omega)
        else:
            law = self.friction.wrench if ops.numeric else self.friction.symbolic
            fx, fy, t = law(bx, by, omega)
        k = self.mu * self.g
        return k * (c * fx - s * fy), k * (s * fx + c * fy), k * self.body.mass * t / self.body.inertia

