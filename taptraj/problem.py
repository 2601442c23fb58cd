"""Planning problems: a tap file (``object:``, ``surface:``, ``striker:``) plus where to go and how well.

The blocks (SI units; angles as numbers in rad or strings such as ``10deg``)::

    start: [0.0, 0.0, 0deg]        # footprint-centre pose x (m), y (m), theta; default [0, 0, 0]
    goal: [0.010, 0.0, 10deg]      # required
    tolerance: {position: 0.001, heading: 1deg}   # required: done when |dp| <= position, |dtheta| <= heading
    max_taps: 8                    # default 8
    error_model:                   # one tap's execution error, 1-sigma (the paper's error ellipse, §3.2.2)
      translation: 0.07            # relative error of the slide distance (default 0.07)
      rotation: 0.20               # relative error of the rotation (default 0.20)
      lateral: 0.0                 # sideways error per unit distance (default 0)
      confidence: 2.0              # margins are drawn at this many sigma (default 2)
    planner: {kind: exact}         # exact | conservative | multitap | nlp | robust_nlp; options per kind (default exact)

The defaults of ``error_model`` are the paper's single-tap accuracy (§2.3: translations within
5-10 %, rotations within 10-25 %). The top level is strict: an unknown key (a typo) is an error,
as are missing keys and bad values, each one line naming the file and the key path
(``paper.yaml: tolerance.heading: missing``). ``striker.round_to_resolution: true`` makes every
planner round its commands to ``striker.resolution`` (§3.4).

:func:`load_problem` returns a :class:`Problem`: the model objects (:class:`~taptraj.model.slider.Slider`,
:class:`~taptraj.model.device.TappingDevice`), poses as arrays, a :class:`Tolerance`, an
:class:`ErrorModel` and the planner's options (one pydantic model per :class:`PlannerKind`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import Enum
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
from pydantic import ConfigDict, Field, field_validator

from taptraj.config import (Block, EffectSpec, ObjectSpec, StrikerSpec, SurfaceSpec, angle_field, apply_effects,
                            build_body, build_device, check_keys, dataclass_block, read_yaml, validate)
from taptraj.errors import ConfigError
from taptraj.model.device import TappingDevice
from taptraj.model.shapes import Polygon
from taptraj.geometry import wrap_angle
from taptraj.model.slider import Slider


class PlannerKind(str, Enum):
    """The planner families (``planner.kind``)."""

    EXACT = "exact"  # §3.2.1: one tap if the goal is in the cone, else the first tap of a two-tap plan
    CONSERVATIVE = "conservative"  # §3.2.2: the first tap's error ellipse inside the feasible subgoals
    MULTITAP = "multitap"  # §3.2.3: a chain of cones built backwards from the goal
    NLP = "nlp"  # the CasADi/IPOPT NLP over N taps (taptraj.nlp), re-solved after every tap
    ROBUST_NLP = "robust_nlp"  # the same NLP with its error-ellipse margins as constraints


class NlpObjective(str, Enum):
    """What the NLP minimises among the plans with the fewest feasible taps (the goal tolerance is
    always a constraint; N = 1, 2, ... up to ``max_taps`` is searched, each warm-started).

    ``fewest-taps`` (the default): within the fewest N, the ``excursion`` objective plus the
    squared miss in units of the tolerance (aim at the goal's centre) and 1e-3 of the squared
    impulses in units of a one-object-size tap (keeps it well posed). ``total-impulse``: the sum
    of the impulses' magnitudes.
    ``excursion``: the sum over taps of the squared step ``|dx|^2 + |dy|^2 + (rho dtheta)^2`` (how
    far the object wanders; smooth). ``final-error``: the predicted mean squared final error under
    the error model: the squared nominal miss plus the last tap's error variance (earlier errors
    are corrected by feedback).
    """

    FEWEST_TAPS = "fewest-taps"
    TOTAL_IMPULSE = "total-impulse"
    EXCURSION = "excursion"
    FINAL_ERROR = "final-error"


class HessianKind(str, Enum):
    """IPOPT's Hessian of the Lagrangian (``planner.hessian`` of the NLP kinds)."""

    EXACT = "exact"  # CasADi's exact second derivatives (the default)
    LIMITED_MEMORY = "limited-memory"  # IPOPT's quasi-Newton approximation


class WarmStartSource(str, Enum):
    """Where a fresh NLP solve starts (``planner.warm_start`` of the NLP kinds)."""

    EXACT = "exact"  # the exact two-tap policy's plan (§3.2.1) from the same pose, for N = its taps
    MULTITAP = "multitap"  # the multitap chain's plan (§3.2.3; axisymmetric objects; else exact)
    SPLIT = "split"  # the NLP's own split of the move (taptraj.nlp.warmstart.split_guess)


class SubgoalChoice(str, Enum):
    """Which feasible subgoal of a two-tap plan is "closest" (§3.2.1)."""

    CURRENT = "current"  # nearest the current configuration (the smallest first tap)
    GOAL = "goal"  # nearest the goal (the smallest second tap)


# --------------------------------------------------------------------------- blocks
def _pose(v: Any) -> Any:
    """``[x, y, theta]``: metres and an angle (rad, or a string such as '10deg')."""
    # (the message gets the value appended, "(got ...)", where the error is formatted)
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise ValueError("expected [x, y, theta] (m, m, angle)")
    x, y, theta = v[0], v[1], angle_field(v[2])
    if not all(isinstance(q, (int, float)) and not isinstance(q, bool) for q in (x, y, theta)):
        raise ValueError("expected [x, y, theta]: numbers in m, m and an angle (rad or e.g. 10deg)")
    if not all(math.isfinite(q) for q in (x, y, theta)):
        raise ValueError("must be finite numbers")
    return (float(x), float(y), float(theta))


Pose = tuple[float, float, float]


class ToleranceSpec(Block):
    """``tolerance:``: the goal is reached when both errors are within these."""

    position: float = Field(gt=0, description="m, distance between the footprint centres")
    heading: float = Field(gt=0, le=math.pi, description="rad (or e.g. '1deg'), heading error")

    _heading = field_validator("heading", mode="before")(angle_field)


@dataclass(frozen=True)
class ErrorModel:
    """One tap's execution error, 1-sigma, relative to the tap's size: the ``error_model:`` block,
    the planners' ellipses and the NLP's margins (one type for all three).

    In a configuration plane (x along the tap, theta) a tap of displacement ``(dx, dtheta)``
    lands within the **error ellipse** centred on its nominal rest point with semi-axes
    ``confidence * translation * |dx|`` along x and ``confidence * rotation * |dtheta|`` along
    theta (the paper's degenerate error line is ``translation = 0``). The sideways error,
    ``confidence * lateral * |dx|``, leaves the plane. The bounds below are checked where the block
    is read from a file.
    """

    #: relative error of the slide distance
    translation: Annotated[float, Field(ge=0, le=1, description="relative error of the slide distance")] = 0.07
    #: relative error of the rotation
    rotation: Annotated[float, Field(ge=0, le=1, description="relative error of the rotation")] = 0.20
    #: sideways error per unit distance
    lateral: Annotated[float, Field(ge=0, le=1, description="sideways error per unit distance")] = 0.0
    #: margins are drawn at this many sigma
    confidence: Annotated[float, Field(gt=0, le=10, description="margins are drawn at this many sigma")] = 2.0

    @property
    def coefficients(self) -> np.ndarray:
        """``(confidence * translation, confidence * rotation)``: semi-axes per unit |dx| and |dtheta|."""
        return self.confidence * np.array([self.translation, self.rotation])

    def semi_axes(self, dx: float, dtheta: float) -> np.ndarray:
        """Semi-axes (m, rad) of the error ellipse of a tap of displacement ``(dx, dtheta)``."""
        return self.coefficients * np.abs([dx, dtheta])

    @property
    def zero(self) -> bool:
        return self.translation == 0 and self.rotation == 0 and self.lateral == 0

    def to_dict(self) -> dict:
        return {"translation": self.translation, "rotation": self.rotation, "lateral": self.lateral,
                "confidence": self.confidence}


class _TwoTapOptions(Block):
    closest_to: SubgoalChoice = Field(SubgoalChoice.CURRENT,
                                      description="which feasible subgoal is 'closest': current | goal")
    inset: float = Field(0.05, gt=0, lt=0.5,
                         description="fraction of a cone's slope range kept clear at its edges, and of a "
                                     "feasible interval kept clear at its near end")
    rays: int = Field(41, ge=5, le=401, description="tap directions sampled per cone wedge")


class ExactSpec(_TwoTapOptions):
    """``planner: {kind: exact}`` (§3.2.1)."""

    kind: Literal["exact"] = "exact"


class ConservativeSpec(_TwoTapOptions):
    """``planner: {kind: conservative}`` (§3.2.2)."""

    kind: Literal["conservative"] = "conservative"


class MultitapSpec(Block):
    """``planner: {kind: multitap}`` (§3.2.3)."""

    kind: Literal["multitap"] = "multitap"
    cones: int | None = Field(None, ge=1, le=60, description="cones in the chain (default max_taps - 1)")
    inset: float = Field(0.05, gt=0, lt=0.5, description="as for exact")
    rays: int = Field(41, ge=5, le=401, description="tap directions sampled per cone wedge")


class MeshSpec(Block):
    """``planner.mesh`` of the NLP kinds: the Radau collocation mesh of every slide, in u = ln(s0/s)
    (:class:`taptraj.nlp.mesh.LogSpeedMesh`; the defaults collocate to 3e-8 m and 7e-7 rad)."""

    intervals: int = Field(4, ge=1, le=40, description="collocation intervals per slide")
    degree: int = Field(4, ge=1, le=9, description="Radau points per interval")
    horizon: float = Field(5.0, gt=0, le=30, description="U: the collocated part ends at speed s0 e^-U")
    grading: float = Field(1.35, gt=0, le=10, description="ratio of consecutive interval widths")


class _NlpOptions(Block):
    objective: NlpObjective = Field(NlpObjective.FEWEST_TAPS, description="fewest-taps | total-impulse | "
                                    "excursion | final-error (among the plans with the fewest feasible taps)")
    mesh: MeshSpec = Field(default_factory=MeshSpec)
    max_iter: int = Field(200, ge=1, le=10000, description="IPOPT's iteration cap per solve")
    hessian: HessianKind = Field(HessianKind.EXACT, description="exact | limited-memory")
    warm_start: WarmStartSource = Field(WarmStartSource.EXACT, description="exact | multitap | split: where "
                                        "a fresh solve starts")


class NlpSpec(_NlpOptions):
    """``planner: {kind: nlp}``: the NLP, margins reported but not constrained."""

    kind: Literal["nlp"] = "nlp"


class RobustNlpSpec(_NlpOptions):
    """``planner: {kind: robust_nlp}``: the NLP with its error-ellipse margins as constraints
    (axisymmetric objects)."""

    kind: Literal["robust_nlp"] = "robust_nlp"


PlannerSpec = Annotated[Union[ExactSpec, ConservativeSpec, MultitapSpec, NlpSpec, RobustNlpSpec],
                        Field(discriminator="kind")]

#: the planner kinds' option models; a new kind adds its own here and to PlannerSpec
SPECS: dict[PlannerKind, type[Block]] = {
    PlannerKind.EXACT: ExactSpec,
    PlannerKind.CONSERVATIVE: ConservativeSpec,
    PlannerKind.MULTITAP: MultitapSpec,
    PlannerKind.NLP: NlpSpec,
    PlannerKind.ROBUST_NLP: RobustNlpSpec,
}
_UNION_TAGS = {"planner": {k.value for k in SPECS}}


#: the largest tap budget a problem may give (``max_taps``)
MAX_TAPS = 100


class _ProblemFile(Block):
    model_config = ConfigDict(extra="forbid", frozen=True)
    object: ObjectSpec
    surface: SurfaceSpec
    striker: StrikerSpec
    effects: list[EffectSpec] = Field(default_factory=list)
    start: Pose = (0.0, 0.0, 0.0)
    goal: Pose
    tolerance: ToleranceSpec
    max_taps: int = Field(8, ge=1, le=MAX_TAPS)
    error_model: dataclass_block(ErrorModel) = Field(default_factory=ErrorModel)
    planner: PlannerSpec = Field(default_factory=ExactSpec)

    _poses = field_validator("start", "goal", mode="before")(_pose)

    @field_validator("planner", mode="before")
    @classmethod
    def _planner_shorthand(cls, v: Any) -> Any:
        """``planner: exact`` is shorthand for ``planner: {kind: exact}``."""
        return {"kind": v} if isinstance(v, str) else v


# --------------------------------------------------------------------------- the model side
@dataclass(frozen=True)
class GoalError:
    """How far a pose is from the goal: ``position`` (m) between the footprint centres and
    ``heading`` (rad, wrapped to [0, pi], >= 0). The one goal error of plans, trials and NLP solutions."""

    position: float
    heading: float

    @classmethod
    def between(cls, pose, goal) -> "GoalError":
        """The errors of ``pose`` against ``goal`` (both (3,) footprint-centre poses, m, m, rad)."""
        p, g = np.asarray(pose, float), np.asarray(goal, float)
        return cls(float(math.hypot(p[0] - g[0], p[1] - g[1])), abs(wrap_angle(float(g[2] - p[2]))))

    def within(self, tolerance) -> bool:
        """Whether both errors are within ``tolerance`` (a :class:`Tolerance`)."""
        return self.position <= tolerance.position and self.heading <= tolerance.heading

    def to_dict(self) -> dict:
        return {"position": self.position, "heading": self.heading}


@dataclass(frozen=True)
class Tolerance:
    """The goal is reached when the footprint centres are within ``position`` (m) and the
    headings within ``heading`` (rad)."""

    position: float
    heading: float

    def error(self, pose, goal) -> GoalError:
        """The errors of ``pose`` against ``goal`` (both (3,) footprint-centre poses)."""
        return GoalError.between(pose, goal)

    def holds(self, pose, goal) -> bool:
        return self.error(pose, goal).within(self)

    def to_dict(self) -> dict:
        return {"position": self.position, "heading": self.heading}


@dataclass(frozen=True, eq=False)
class Problem:
    """A planning problem: move ``slider`` from ``start`` to ``goal`` (footprint-centre poses (3,),
    m, m, rad) within ``tolerance`` in at most ``max_taps`` taps of ``device``.

    ``error_model`` is what conservative planners guard against; ``planner`` the chosen planner's
    options (``planner.kind`` a :class:`PlannerKind` value); ``source`` the file it came from;
    ``effects`` the file's ``effects:`` as ``(name, values)`` pairs, already applied to ``slider``
    and ``device`` (:func:`taptraj.config.apply_effects`).
    A problem holds no planner state: what planners build once (slide tables, tap fans, NLPs) they
    keep by the value of the models (:func:`taptraj.inverse.sliding.inverse_solver`).
    """

    slider: Slider
    device: TappingDevice
    start: np.ndarray
    goal: np.ndarray
    tolerance: Tolerance
    error_model: ErrorModel = field(default_factory=ErrorModel)
    max_taps: int = 8
    planner: Block = field(default_factory=ExactSpec)
    source: str = "<problem>"
    effects: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "start", np.asarray(self.start, dtype=float).copy())
        object.__setattr__(self, "goal", np.asarray(self.goal, dtype=float).copy())
        if self.start.shape != (3,) or self.goal.shape != (3,):
            raise ValueError("start and goal are poses (x, y, theta)")

    @property
    def kind(self) -> PlannerKind:
        return PlannerKind(self.planner.kind)

    def with_planner(self, kind: PlannerKind | str) -> "Problem":
        """The same problem with another planner kind: its options from the file if the file
        names that kind, else its defaults (the same models)."""
        kind = planner_kind(kind)
        if kind is self.kind:
            return self
        return replace(self, planner=SPECS[kind]())


#: the planner kinds that collocate slides (CasADi): their friction law needs a CasADi form,
#: homogeneous (slides per unit s0^2) and free of the world heading
COLLOCATING = (PlannerKind.NLP, PlannerKind.ROBUST_NLP)


def _collocatable(law) -> bool:
    return law.homogeneous and not law.heading_dependent and law.has_symbolic_form()


def _accepts(kind: PlannerKind, slider: Slider) -> bool:
    """Whether planner ``kind`` can plan on ``slider`` (its friction law and body). The NLP kinds
    collocate the law; the cone planners of a disk (``exact``, ``conservative``, ``multitap``) need
    its slides straight and scaling with s0^2 (an axisymmetric, homogeneous law about the centre);
    a polygon's ``exact`` and ``conservative`` integrate any law (``multitap``: disks only)."""
    law = slider.friction
    if kind in COLLOCATING:
        return _collocatable(law)
    if isinstance(slider.body.footprint, Polygon):
        return kind is not PlannerKind.MULTITAP
    return bool(law.axisymmetric and law.homogeneous)


def check_planner(problem: Problem, kind: PlannerKind | str | None = None) -> None:
    """ConfigError (one line) if planner ``kind`` (default the problem's) cannot plan on the
    problem's ``effects:`` (:func:`_accepts`, each effect alone on the nominal model), naming the
    first such effect and the planner kinds that accept it on this object (or that none does:
    then ``slide``, ``inverse``, ``tap`` and ``cone`` still take it)."""
    kind = problem.kind if kind is None else planner_kind(kind)
    if not problem.effects:
        return
    from taptraj.model.effects import Change, Model, effect

    s = problem.slider
    base = Model(Slider(s.body, s.mu, s.torque_scale, s.g))  # the nominal law (a com_offset's body moves)
    for name, values in problem.effects:
        e = effect(name)
        if e.change not in (Change.LAW, Change.BODY):
            continue
        changed = e.apply(base, values).slider
        if _accepts(kind, changed):
            continue
        others = [k.value for k in PlannerKind if _accepts(k, changed)]
        what = (f"planner {kind.value!r} cannot collocate this effect's friction law (not homogeneous, "
                "heading-dependent or numeric only)" if kind in COLLOCATING else
                f"planner {kind.value!r} plans a {type(s.body.footprint).__name__.lower()} on straight slides "
                "that scale with s0^2, which this effect breaks")
        accept = (f"the planner kinds that accept it: {', '.join(others)}" if others else
                  "no planner kind accepts it on this object (slide, inverse, tap and cone do)")
        raise ConfigError(f"{problem.source}: effects: {name}: {what}; {accept}")


def planner_kind(kind: PlannerKind | str) -> PlannerKind:
    """``kind`` as a :class:`PlannerKind`; ConfigError naming the known kinds otherwise."""
    try:
        return PlannerKind(kind)
    except ValueError:
        known = ", ".join(k.value for k in PlannerKind)
        raise ConfigError(f"planner kind {kind!r}: unknown (expected one of {known})") from None


def problem_from_dict(doc: dict, where: str = "<problem>") -> Problem:
    """A :class:`Problem` from a parsed YAML mapping; ConfigError naming ``where`` and the key path."""
    if not isinstance(doc, dict):
        raise ConfigError(f"{where}: expected a mapping with object:, surface:, striker:, goal: and tolerance:")
    check_keys(doc, where)  # every registered block may be there; a planning problem reads its own
    spec = validate(_ProblemFile, {k: v for k, v in doc.items() if k in _ProblemFile.model_fields}, where, _UNION_TAGS)
    body = build_body(spec.object, where)
    s = spec.surface
    slider, device, effects = apply_effects(Slider(body, s.mu, s.torque_scale, s.g), build_device(spec.striker),
                                            spec.effects, f"{where}: effects")
    return Problem(
        slider=slider,
        device=device,
        start=np.array(spec.start),
        goal=np.array(spec.goal),
        tolerance=Tolerance(spec.tolerance.position, spec.tolerance.heading),
        error_model=spec.error_model,
        max_taps=spec.max_taps,
        planner=spec.planner,
        source=where,
        effects=effects,
    )


def load_problem(path: str | Path) -> Problem:
    """The planning problem of a YAML file (see the module docstring for its blocks).

    Examples
    --------
    >>> p = load_problem("problems/paper_positioning.yaml")
    >>> p.kind.value, p.goal.round(4).tolist()
    ('exact', [0.01, 0.0, 0.1745])
    """
    return problem_from_dict(read_yaml(path), str(path))
