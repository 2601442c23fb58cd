"""The effect catalogue: documented extensions of the nominal model, one interface for all users.

A :class:`Model` is what the world is believed to be: a :class:`~taptraj.model.slider.Slider`
(body, table friction, friction law) and, for tapped trials, a
:class:`~taptraj.model.impact.Striker`. An :class:`Effect` is a named change of it with a few
parameters (:class:`Parameter`: bounds, nominal value, unit); ``effect.apply(model, values)``
returns the changed model. With every parameter at its nominal value an effect returns the
nominal physics. The same objects serve the diagnosis (which fits them), the synthetic-data
generator (which hides one in its truth) and a closed-loop plant (which perturbs its world with
them).

What an effect changes (:class:`Change`) and where it acts (:class:`Stage`):

==========================  =========  ==========  ===========  ================================
name                        stage      change      scaling law  parameters
==========================  =========  ==========  ===========  ================================
``support_friction``        sliding    surface     kept         ``mu_ratio`` (table mu / nominal)
``torque_scale``            sliding    law         kept         ``scale`` (paper §2.3)
``pressure_distribution``   sliding    law         kept         ``rim`` in [-3, 1]
``load_transfer``           sliding    law         kept*        ``com_height`` (m)
``velocity_friction``       sliding    law         **broken**   ``beta`` (s/m): mu (1 + beta s)
``anisotropic_friction``    sliding    law         kept*        ``eps_c``, ``eps_s``
``com_offset``              body       body        kept*        ``dx``, ``dy`` (m, body frame)
``impact_friction``         impact     impact      kept         ``mu`` (striker-object)
``impact_restitution``      impact     impact      kept         ``restitution``
==========================  =========  ==========  ===========  ================================

(*) The law stays homogeneous (the final pose scales with s0^2) but is no longer axisymmetric,
so slides are not straight and :class:`~taptraj.inverse.slide_table.SlideTable` (which needs
both) cannot be used. :meth:`Model.check_scaling_law` (and
:func:`taptraj.inverse.slide_table.slide_table`) says so instead of falling back silently:
``Model.scaling_law`` is False after ``velocity_friction``, ``Model.axisymmetric`` False after
the starred effects. The laws are in :mod:`taptraj.model.effect_laws`.

``OUTSIDE`` holds effects that are deliberately *not* in the catalogue (``table_tilt``): truths
for checking that the diagnosis says ``unexplained`` rather than naming a wrong effect.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from enum import Enum

import numpy as np

from taptraj.errors import InfeasibleError
from taptraj.model import shapes
from taptraj.model.effect_laws import (
    AnisotropicFriction,
    LoadTransferFriction,
    SpeedDependentFriction,
    TiltedTable,
    rim_weighted_law,
)
from taptraj.model.friction import DiskFriction, FrictionLaw, PointSupportFriction, PolygonFriction, TorqueScaled
from taptraj.model.impact import Striker
from taptraj.model.slider import Slider


class Stage(str, Enum):
    """Where an effect acts: the impact, the slide, or the body (both); and where a diagnosis
    locates a gap: the impact, the slide, both or none."""

    IMPACT = "impact"
    SLIDING = "sliding"
    BODY = "body"
    BOTH = "both"
    NONE = "none"


class Change(str, Enum):
    """What an effect changes in the model."""

    SURFACE = "surface"  # the slider's mu
    LAW = "law"  # the slider's friction law (Slider.with_law)
    BODY = "body"  # the body (centre of mass, support)
    IMPACT = "impact"  # the striker's parameters (Striker, planar_impact)


class ScalingLawBroken(InfeasibleError):
    """The model's slides do not obey the scaling law (or are not straight): no SlideTable."""


@dataclass(frozen=True)
class Parameter:
    """One effect parameter: ``name``, ``nominal`` value (the effect is absent there),
    ``lower``/``upper`` bounds, ``unit`` and a one-line ``doc``."""

    name: str
    nominal: float
    lower: float
    upper: float
    unit: str
    doc: str

    def to_dict(self) -> dict:
        return {"name": self.name, "nominal": self.nominal, "lower": self.lower, "upper": self.upper,
                "unit": self.unit, "doc": self.doc}


@dataclass(frozen=True, eq=False)
class Model:
    """The world as modelled: slider, striker (None without taps) and the effects applied.

    ``applied`` lists ``(effect name, parameter values)`` in the order applied; ``scaling_law``
    is False once an effect broke homogeneity.
    """

    slider: Slider
    striker: Striker | None = None
    applied: tuple = ()
    scaling_law: bool = True

    @property
    def axisymmetric(self) -> bool:
        return bool(self.slider.friction.axisymmetric)

    def check_scaling_law(self) -> None:
        """:class:`ScalingLawBroken` unless this model's slides obey the scaling law and run straight
        (what :func:`taptraj.inverse.slide_table.slide_table` needs)."""
        if not self.scaling_law or not self.slider.friction.homogeneous:
            raise ScalingLawBroken(f"effects {self.effect_names} break the scaling law: integrate slides directly")
        if not self.axisymmetric:
            raise ScalingLawBroken(f"effects {self.effect_names} make slides curve: the table needs an "
                                   "axisymmetric law; integrate slides directly")

    @property
    def effect_names(self) -> list[str]:
        return [n for n, _ in self.applied]

    def with_effect(self, name: str, values) -> "Model":
        """Apply the catalogue (or outside) effect ``name`` with ``values``."""
        return effect(name).apply(self, values)


@dataclass(frozen=True, eq=False)
class Effect:
    """A named extension of the nominal model.

    ``stage`` where it acts; ``change`` what it changes; ``scaling_law`` False if it breaks
    homogeneity (then no slide table); ``doc`` one sentence. ``parameters(model)`` gives the
    :class:`Parameter` list (nominal values may come from the model, e.g. the striker's mu);
    ``apply(model, values)`` returns the changed :class:`Model`.
    """

    name: str
    stage: Stage
    change: Change
    doc: str
    _params: Callable[[Model], tuple[Parameter, ...]] = field(repr=False)
    _build: Callable[[Model, dict], Model] = field(repr=False)
    scaling_law: bool = True
    needs_striker: bool = False

    def parameters(self, model: Model) -> tuple[Parameter, ...]:
        return self._params(model)

    def nominal(self, model: Model) -> np.ndarray:
        return np.array([p.nominal for p in self.parameters(model)])

    def bounds(self, model: Model) -> tuple[np.ndarray, np.ndarray]:
        ps = self.parameters(model)
        return np.array([p.lower for p in ps]), np.array([p.upper for p in ps])

    def values(self, model: Model, values) -> dict[str, float]:
        """``values`` (a sequence in parameter order or a mapping) checked against the bounds."""
        ps = self.parameters(model)
        if isinstance(values, Mapping):
            unknown = set(values) - {p.name for p in ps}
            if unknown:
                raise ValueError(f"{self.name}: unknown parameter(s) {sorted(unknown)}")
            vals = {p.name: float(values.get(p.name, p.nominal)) for p in ps}
        else:
            seq = list(np.atleast_1d(np.asarray(values, dtype=float)))
            if len(seq) != len(ps):
                raise ValueError(f"{self.name}: {len(ps)} parameter(s) {[p.name for p in ps]}, got {len(seq)}")
            vals = {p.name: float(v) for p, v in zip(ps, seq)}
        for p in ps:
            v = vals[p.name]
            if not (math.isfinite(v) and p.lower - 1e-12 <= v <= p.upper + 1e-12):
                unit = "" if p.unit in ("", "1") else f" {p.unit}"  # "1": dimensionless
                raise ValueError(f"{self.name}.{p.name}: {v:g} outside [{p.lower:g}, {p.upper:g}]{unit}")
        return vals

    def apply(self, model: Model, values) -> Model:
        """The model with this effect at ``values`` (parameter order, or a mapping by name).

        Examples
        --------
        >>> from taptraj.config import slider_from_blocks
        >>> from taptraj.model.sliding import slide
        >>> m = Model(slider_from_blocks({"shape": "disk", "radius": 0.05, "mass": 0.2}, {"mu": 0.3}))
        >>> fast = CATALOGUE["velocity_friction"].apply(m, {"beta": 1.0})
        >>> fast.effect_names, fast.scaling_law
        (['velocity_friction'], False)
        >>> round(float(slide(fast.slider, [0.5, 0.0], 0.0).final_pose[0]), 6)  # (v0 - ln(1 + v0)) / (mu g)
        0.032122
        """
        if self.needs_striker and model.striker is None:
            raise ValueError(f"{self.name}: the model has no striker")
        vals = self.values(model, values)
        out = self._build(model, vals)
        return replace(out, applied=model.applied + ((self.name, tuple(vals.values())),),
                       scaling_law=model.scaling_law and self.scaling_law)

    def to_dict(self, model: Model) -> dict:
        return {"name": self.name, "stage": self.stage.value, "change": self.change.value,
                "scaling_law": self.scaling_law, "doc": self.doc,
                "parameters": [p.to_dict() for p in self.parameters(model)]}


# --------------------------------------------------------------------------- helpers
def support_quadrature(slider: Slider) -> tuple[np.ndarray, np.ndarray]:
    """A modest quadrature of the slider's nominal pressure: points (N, 2) about the centre of
    mass (m, body frame) and weights (N,) summing to 1 (for the effects' correction terms)."""
    body = slider.body
    fp = body.footprint
    if body.support.kind == "uniform" and not np.any(body.com):
        p, w = fp.quadrature(8, 32) if isinstance(fp, shapes.Disk) else fp.quadrature(6)
    else:
        p, w = body.support.points, body.support.weights
    return np.asarray(p, float) - body.com, np.asarray(w, float)


def _with_law(model: Model, law: FrictionLaw) -> Model:
    return replace(model, slider=model.slider.with_law(law))


def _half_size_law(slider: Slider) -> FrictionLaw:
    """The law of the uniform footprint scaled by 1/2 about its centre."""
    fp = slider.body.footprint
    if isinstance(fp, shapes.Disk):
        return DiskFriction(fp.radius / 2)
    return PolygonFriction(np.asarray(fp.vertices, float) / 2)


def _p(name, nominal, lower, upper, unit, doc):
    return Parameter(name, float(nominal), float(lower), float(upper), unit, doc)


# --------------------------------------------------------------------------- the catalogue
def _support_friction(model: Model, v: dict) -> Model:
    s = model.slider
    return replace(model, slider=Slider(s.body, s.mu * v["mu_ratio"], s.torque_scale, s.g, s.friction))


def _torque_scale(model: Model, v: dict) -> Model:
    return _with_law(model, TorqueScaled(model.slider.friction, v["scale"]))


def _pressure_distribution(model: Model, v: dict) -> Model:
    s = model.slider
    law, scale = s.friction, 1.0
    if isinstance(law, TorqueScaled):  # the §2.3 factor stays on top of the reweighted pressure
        law, scale = law.inner, law.scale
    if isinstance(law, (DiskFriction, PolygonFriction)) and getattr(law, "inner_radius", 0.0) == 0.0:
        new: FrictionLaw = rim_weighted_law(law, _half_size_law(s), v["rim"])
    else:
        # any other support: reweight its points (1 + rim/3 outside the half-size footprint, 1 - rim inside)
        p, w = s.body.support.points, s.body.support.weights
        inside = s.body.footprint.contains(2 * p)
        a = v["rim"]
        w2 = w * np.where(inside, 1 - a, 1 + a / 3)
        new = PointSupportFriction(p - s.body.com, w2 / w2.sum())
    return _with_law(model, new if scale == 1.0 else TorqueScaled(new, scale))


def _load_transfer(model: Model, v: dict) -> Model:
    s = model.slider
    p, w = support_quadrature(s)
    return _with_law(model, LoadTransferFriction(s.friction, p, w, v["com_height"], s.mu))


def _velocity_friction(model: Model, v: dict) -> Model:
    s = model.slider
    return _with_law(model, SpeedDependentFriction(s.friction, v["beta"], s.rho))


def _anisotropic(model: Model, v: dict) -> Model:
    s = model.slider
    p, w = support_quadrature(s)
    return _with_law(model, AnisotropicFriction(s.friction, p, w, v["eps_c"], v["eps_s"]))


def _com_offset(model: Model, v: dict) -> Model:
    s = model.slider
    b = s.body
    com = b.com + np.array([v["dx"], v["dy"]])
    if not b.footprint.contains(com[None, :])[0]:
        raise ValueError(f"com_offset: centre of mass {com.tolist()} outside the footprint")
    if b.support.kind.startswith("uniform"):  # a modest quadrature: the tilted pressure is a point law
        fp = b.footprint
        base = shapes.Support("uniform", *(fp.quadrature(12, 48) if isinstance(fp, shapes.Disk) else fp.quadrature(8)))
    else:
        base = b.support
    body = shapes.make_body(b.footprint, b.mass, base, b.inertia, com, b.height)
    return replace(model, slider=Slider(body, s.mu, s.torque_scale, s.g))


def _impact_friction(model: Model, v: dict) -> Model:
    return replace(model, striker=replace(model.striker, mu=v["mu"]))


def _impact_restitution(model: Model, v: dict) -> Model:
    return replace(model, striker=replace(model.striker, restitution=v["restitution"]))


def _table_tilt(model: Model, v: dict) -> Model:
    s = model.slider
    return _with_law(model, TiltedTable(s.friction, v["slope_x"], v["slope_y"], s.mu))


def _size(m: Model) -> float:
    return m.slider.body.footprint.size


CATALOGUE: dict[str, Effect] = {e.name: e for e in (
    Effect("support_friction", Stage.SLIDING, Change.SURFACE,
           "the table's friction coefficient differs from the nominal mu",
           lambda m: (_p("mu_ratio", 1, 0.3, 3, "1", "table mu over the nominal mu"),), _support_friction),
    Effect("torque_scale", Stage.SLIDING, Change.LAW,
           "the frictional torque is scaled (the paper's §2.3 factor)",
           lambda m: (_p("scale", 1, 0.2, 5, "1", "factor on the frictional torque"),), _torque_scale),
    Effect("pressure_distribution", Stage.SLIDING, Change.LAW,
           "the support pressure is not uniform: moved towards the rim (rim > 0) or the centre (rim < 0)",
           lambda m: (_p("rim", 0, -3, 1, "1", "1: all on the outer band, 0: uniform, -3: all on the central "
                      "half-size footprint"),), _pressure_distribution),
    Effect("load_transfer", Stage.SLIDING, Change.LAW,
           "a tall object's braking moment shifts its pressure forward by com_height * mu * |f|",
           lambda m: (_p("com_height", 0, 0, 2 * max(m.slider.body.height, _size(m)), "m",
                         "height of the centre of mass above the table"),), _load_transfer),
    Effect("velocity_friction", Stage.SLIDING, Change.LAW,
           "the friction coefficient depends on speed: mu (1 + beta s), s the speed norm",
           lambda m: (_p("beta", 0, -1.5, 5, "s/m", "relative change of mu per m/s of speed norm"),),
           _velocity_friction, scaling_law=False),
    Effect("anisotropic_friction", Stage.SLIDING, Change.LAW,
           "the table's mu depends on the world sliding direction psi: mu (1 + eps_c cos 2psi + eps_s sin 2psi)",
           lambda m: (_p("eps_c", 0, -0.6, 0.6, "1", "cos 2psi amplitude"),
                      _p("eps_s", 0, -0.6, 0.6, "1", "sin 2psi amplitude")), _anisotropic),
    Effect("com_offset", Stage.BODY, Change.BODY,
           "the centre of mass is away from the footprint centre (pressure balanced below it)",
           lambda m: (_p("dx", 0, -0.4 * _size(m), 0.4 * _size(m), "m", "offset along body x"),
                      _p("dy", 0, -0.4 * _size(m), 0.4 * _size(m), "m", "offset along body y")), _com_offset),
    Effect("impact_friction", Stage.IMPACT, Change.IMPACT,
           "the striker-object friction coefficient differs from the nominal",
           lambda m: (_p("mu", m.striker.mu if m.striker else 0.0, 0, 2, "1", "striker-object friction"),),
           _impact_friction, needs_striker=True),
    Effect("impact_restitution", Stage.IMPACT, Change.IMPACT,
           "Poisson's coefficient of restitution differs from the nominal",
           lambda m: (_p("restitution", m.striker.restitution if m.striker else 0.0, 0, 1, "1",
                         "Poisson's coefficient of restitution"),), _impact_restitution, needs_striker=True),
)}

OUTSIDE: dict[str, Effect] = {e.name: e for e in (
    Effect("table_tilt", Stage.SLIDING, Change.LAW,
           "the table is tilted by small slopes: gravity pulls downhill (not in the catalogue)",
           lambda m: (_p("slope_x", 0, -0.1, 0.1, "rad", "rise along world x"),
                      _p("slope_y", 0, -0.1, 0.1, "rad", "rise along world y")), _table_tilt),
)}


def effect(name: str) -> Effect:
    """The catalogue (or outside) effect called ``name``; ValueError naming the known ones."""
    if name in CATALOGUE:
        return CATALOGUE[name]
    if name in OUTSIDE:
        return OUTSIDE[name]
    raise ValueError(f"unknown effect {name!r}; the catalogue: {', '.join(CATALOGUE)}; outside: {', '.join(OUTSIDE)}")


def apply_all(model: Model, effects: Sequence[tuple[str, object]]) -> Model:
    """Apply ``(name, values)`` pairs in order (body changes first, then laws, heading-dependent last)."""
    order = {Change.BODY: 0, Change.SURFACE: 1, Change.IMPACT: 1, Change.LAW: 2}

    def key(item):
        e = effect(item[0])
        return order[e.change] + (1 if e.name in ("anisotropic_friction", "table_tilt") else 0)

    for name, values in sorted(effects, key=key):
        model = effect(name).apply(model, values)
    return model
