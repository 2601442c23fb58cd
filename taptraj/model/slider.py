"""A slider: a body on a surface, with its friction law. The one object every model consumer uses.

Units and frames as in :mod:`taptraj.model.shapes`. ``mu`` is the support friction coefficient,
``g`` gravity (m/s^2), ``torque_scale`` the paper's §2.3 factor on the frictional torque.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field, fields, is_dataclass
from enum import Enum
from functools import cached_property
from typing import Callable, Hashable, TypeVar

import numpy as np

from taptraj.geometry import rotate, unrotate
from taptraj.model.friction import FrictionLaw, friction_law, ops_for
from taptraj.model.shapes import Body

G_DEFAULT = 9.81


def value_key(obj) -> Hashable:
    """A hashable key that is equal for equal values: dataclasses by their type and fields, arrays
    by shape, dtype and bytes, sequences item by item. For caches keyed by what a model *is*
    (never by ``id()``, which a new object may reuse)."""
    if obj is None or isinstance(obj, (bool, int, float, str, bytes, Enum)):
        return obj
    if isinstance(obj, np.ndarray):
        return ("array", obj.shape, obj.dtype.str, obj.tobytes())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, (tuple, list)):
        return tuple(value_key(q) for q in obj)
    if is_dataclass(obj):
        return (type(obj).__qualname__, tuple(value_key(getattr(obj, f.name)) for f in fields(obj)))
    raise TypeError(f"no value key for a {type(obj).__name__}")


V = TypeVar("V")
#: every :class:`ValueCache` made
CACHES: list["ValueCache"] = []


def clear_caches() -> None:
    """Empty every :class:`ValueCache` (slide tables, tap models, NLPs built so far)."""
    for c in CACHES:
        c.clear()


class ValueCache:
    """At most ``size`` values built by ``make`` and kept by key (least recently used dropped).
    Every cache is listed in :data:`CACHES` (:func:`clear_caches` empties them all, e.g. so that a
    benchmark times each problem's one-time setup)."""

    def __init__(self, size: int):
        self.size = size
        self._items: OrderedDict = OrderedDict()
        CACHES.append(self)

    def get(self, key: Hashable, make: Callable[[], V]) -> V:
        if key in self._items:
            self._items.move_to_end(key)
            return self._items[key]
        value = make()
        self._items[key] = value
        if len(self._items) > self.size:
            self._items.popitem(last=False)
        return value

    def clear(self) -> None:
        self._items.clear()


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

    @cached_property
    def key(self) -> Hashable:
        """What this slider is, as a hashable value (:func:`value_key` of body, mu, torque scale, g
        and friction law): equal sliders share what caches build for them."""
        return value_key((self.body, self.mu, self.torque_scale, self.g, self.law))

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
        bx, by = unrotate(c, s, vx, vy)
        if self.friction.heading_dependent:
            fx, fy, t = self.friction.wrench_at(theta, bx, by, omega)
        else:
            law = self.friction.wrench if ops.numeric else self.friction.symbolic
            fx, fy, t = law(bx, by, omega)
        k = self.mu * self.g
        wx, wy = rotate(c, s, fx, fy)
        return k * wx, k * wy, k * self.body.mass * t / self.body.inertia

