"""The one entity-path schema of taptraj's Rerun recordings (documented in docs/rerun.md).

Frames and units. Two spatial roots, each a right-handed plane drawn top-down:

* ``world/``: the table, metres, x and y on the table, z up; angles rad CCW. Poses are
  footprint-centre poses ``(x, y, theta)`` as in :mod:`taptraj.model.shapes`.
* ``cspace/``: the configuration plane ``(x, theta)`` of the paper's §3.2 (first axis m, second
  axis rad), drawn as the plane z = 0 with ``theta`` along the second axis; x is the distance
  along a world line (default the world x axis, see ``Logger.set_cspace_axis``). Data are logged in
  (x, theta); a static scale on ``cspace`` draws theta as ``rho * theta`` (rho the gyration
  radius) so that the view is not a sliver.

Everything else is non-spatial and sits under its own root: ``series/`` (time series),
``results/`` (scalar results and a text summary), and, for later capabilities, ``plan/``,
``diagnosis/`` and ``experiment/``. Geometry a plan or a diagnosis draws goes under the spatial
roots (``world/plan/...``, ``cspace/plan/...``, ``world/diagnosis/...``) so that the default
views show it without being told.

Timelines: ``tap`` (sequence, the tap index k = 0, 1, ...) and ``time`` (duration, seconds
since the start of the run; slide k starts where slide k - 1 came to rest). Static entities
carry no timeline and are logged once.

``ENTITIES`` lists every path the loggers write; docs/rerun.md's table is the same list and a
test keeps the two equal.
"""

from __future__ import annotations

import operator
import re
from dataclasses import dataclass

#: sequence timeline: the tap index
TAP = "tap"
#: duration timeline: seconds since the start of the run
TIME = "time"
#: sequence timeline: IPOPT's iteration index (an optimisation planner's progress)
ITERATION = "iteration"

ROOT = "/"
WORLD = "world"
CSPACE = "cspace"
SERIES = "series"
RESULTS = "results"
#: roots kept for later capabilities (see docs/rerun.md for their layout)
PLAN = "plan"
DIAGNOSIS = "diagnosis"
EXPERIMENT = "experiment"

OBJECT = "world/object"
OBJECT_OUTLINE = "world/object/outline"
OBJECT_COM = "world/object/com"
GOAL = "world/goal"
CSPACE_OBJECT = "cspace/object"
CSPACE_OBJECT_MARKER = "cspace/object/marker"
CSPACE_GOAL = "cspace/goal"
SERIES_V = "series/v"
SERIES_OMEGA = "series/omega"
RESULTS_SUMMARY = "results/summary"

#: parts of one tap under world/taps/{k}/
TAP_PARTS = ("device", "contact", "impulse", "normal", "friction_cone", "path", "rest")

_NAME = re.compile(r"^[A-Za-z0-9_.+\-]+$")


def name(text: str) -> str:
    """A user-chosen path segment (cone, set or result name): letters, digits and ``_.+-``."""
    if not isinstance(text, str) or not _NAME.match(text):
        raise ValueError(f"entity name {text!r}: use letters, digits and _ . + - only")
    return text


def tap_part(k: int, part: str) -> str:
    """``world/taps/{k}/{part}``: what tap ``k`` logged in the world frame."""
    if part not in TAP_PARTS:
        raise ValueError(f"tap part {part!r}: one of {', '.join(TAP_PARTS)}")
    return f"world/taps/{tap_index(k)}/{part}"


def cspace_tap_path(k: int) -> str:
    """``cspace/taps/{k}/path``: the (x, theta) path of slide ``k``."""
    return f"cspace/taps/{tap_index(k)}/path"


def cone(cone_name: str) -> str:
    """``cspace/cones/{name}``: a reachable displacement cone (or its backprojection)."""
    return f"cspace/cones/{name(cone_name)}"


def cspace_set(set_name: str) -> str:
    """``cspace/sets/{name}``: any other set of configurations, a closed polygon in (x, theta)."""
    return f"cspace/sets/{name(set_name)}"


def result(result_name: str) -> str:
    """``results/{name}``: one scalar result (any name but ``summary``)."""
    if result_name == "summary":
        raise ValueError("result name 'summary' is taken by the text summary (results/summary)")
    return f"results/{name(result_name)}"


def plan_path(plan: str) -> str:
    """``world/plan/{plan}/path``: the planned footprint-centre path (predicted rest poses joined)."""
    return f"world/plan/{name(plan)}/path"


def plan_subgoals(plan: str) -> str:
    """``world/plan/{plan}/subgoals``: the poses the planner aimed its taps at."""
    return f"world/plan/{name(plan)}/subgoals"


def plan_cspace_path(plan: str) -> str:
    """``cspace/plan/{plan}/path``: the planned path in (x, theta)."""
    return f"cspace/plan/{name(plan)}/path"


def plan_cone(plan: str, i: int) -> str:
    """``cspace/plan/{plan}/cones/{i}``: cone i of a multi-tap chain (§3.2.3)."""
    return f"cspace/plan/{name(plan)}/cones/{tap_index(i)}"


def plan_summary(plan: str) -> str:
    """``plan/{plan}/summary``: the plan as text."""
    return f"plan/{name(plan)}/summary"


def plan_result(plan: str, quantity: str) -> str:
    """``plan/{plan}/{quantity}``: one scalar of the plan (taps, margin, ...)."""
    if quantity == "summary":
        raise ValueError("plan result name 'summary' is taken by the plan's text (plan/{plan}/summary)")
    return f"plan/{name(plan)}/{name(quantity)}"


def plan_tap_part(plan: str, k: int, part: str) -> str:
    """``world/plan/{plan}/taps/{k}/{part}``: what plan ``plan`` predicts for tap ``k`` (path, rest)."""
    if part not in ("path", "rest"):
        raise ValueError(f"plan tap part {part!r}: one of path, rest")
    return f"world/plan/{name(plan)}/taps/{tap_index(k)}/{part}"


def plan_ellipse(plan: str, k: int) -> str:
    """``cspace/plan/{plan}/ellipses/{k}``: tap k's error ellipse about its predicted rest pose."""
    return f"cspace/plan/{name(plan)}/ellipses/{tap_index(k)}"


def plan_ipopt(plan: str, quantity: str) -> str:
    """``plan/{plan}/ipopt/{quantity}``: IPOPT's progress (objective, inf_pr, inf_du) per iteration."""
    if quantity not in ("objective", "inf_pr", "inf_du"):
        raise ValueError(f"IPOPT quantity {quantity!r}: one of objective, inf_pr, inf_du")
    return f"plan/{name(plan)}/ipopt/{quantity}"


#: IPOPT's progress as bars, one per iteration (a plot against the iteration on any timeline)
IPOPT_BARS = ("objective", "log10_inf_pr", "log10_inf_du")


def plan_ipopt_bars(plan: str, quantity: str) -> str:
    """``plan/{plan}/ipopt_bars/{quantity}``: IPOPT's progress so far, one bar per iteration (static)."""
    if quantity not in IPOPT_BARS:
        raise ValueError(f"IPOPT bar quantity {quantity!r}: one of {', '.join(IPOPT_BARS)}")
    return f"plan/{name(plan)}/ipopt_bars/{quantity}"


def plan_margin(plan: str) -> str:
    """``plan/{plan}/margin``: each planned tap's robustness margin, on the ``tap`` timeline."""
    return plan_result(plan, "margin")


def tap_index(k) -> int:
    try:
        if isinstance(k, bool):
            raise TypeError
        k = operator.index(k)
    except TypeError:
        raise ValueError(f"tap index {k!r}: must be an integer") from None
    if k < 0:
        raise ValueError(f"tap index {k}: must be >= 0")
    return k


@dataclass(frozen=True)
class Entity:
    """One row of the schema: path pattern, Rerun archetype, timelines, static or not, meaning."""

    pattern: str
    archetype: str
    timelines: str
    static: bool
    what: str

    def matches(self, path: str) -> bool:
        """True if an entity path (with or without the leading ``/``) fits this pattern."""
        if self.pattern == ROOT:
            return path == ROOT
        return re.fullmatch(_pattern_regex(self.pattern), path.lstrip("/")) is not None


def _pattern_regex(pattern: str) -> str:
    parts = re.split(r"(\{\w+\})", pattern)
    return "".join(
        r"\d+" if p == "{k}" else r"[A-Za-z0-9_.+\-]+" if p.startswith("{") else re.escape(p) for p in parts
    )


_T = "tap, time"
#: every entity the loggers write (the table in docs/rerun.md)
ENTITIES: tuple[Entity, ...] = (
    Entity(ROOT, "ViewCoordinates", "-", True, "right-handed, z up: both planes are seen from above"),
    Entity(
        OBJECT,
        "Transform3D",
        _T,
        False,
        "object pose over time: footprint centre (x, y, 0), rotation theta about z",
    ),
    Entity(OBJECT_OUTLINE, "LineStrips3D", "-", True, "footprint outline and a heading tick, body frame, m"),
    Entity(OBJECT_COM, "Points3D", "-", True, "centre of mass, body frame, m"),
    Entity(GOAL, "LineStrips3D", _T, False, "goal pose: the outline placed at the goal"),
    Entity(
        "world/taps/{k}/device",
        "Boxes3D + AnyValues",
        _T,
        False,
        "tapping device at tap k: its front face centred on (x, y), long axis along the heading; "
        "hover: striker speed (m/s), heading (rad)",
    ),
    Entity("world/taps/{k}/contact", "Points3D", _T, False, "contact point of tap k, world frame, m"),
    Entity(
        "world/taps/{k}/impulse",
        "Arrows3D + AnyValues",
        _T,
        False,
        "impulse on the object at the contact, drawn at a fixed scale (m per N s); hover: impulse (N s)",
    ),
    Entity("world/taps/{k}/normal", "Arrows3D", _T, False, "inward contact normal of tap k (when given)"),
    Entity(
        "world/taps/{k}/friction_cone",
        "LineStrips3D",
        _T,
        False,
        "edges of the contact friction cone (when given)",
    ),
    Entity(
        "world/taps/{k}/path",
        "LineStrips3D",
        _T,
        False,
        "footprint-centre path of slide k (logged at its start)",
    ),
    Entity(
        "world/taps/{k}/rest",
        "LineStrips3D",
        _T,
        False,
        "outline at the rest pose of slide k (logged at its stop)",
    ),
    Entity(
        CSPACE,
        "Transform3D",
        "-",
        True,
        "drawing scale (1, rho, 1), logged with the object: theta is drawn as rho * theta (rho the "
        "gyration radius, m) so both axes are lengths; the data below stay (x m, theta rad)",
    ),
    Entity(CSPACE_OBJECT, "Transform3D", _T, False, "object configuration (x, theta) over time"),
    Entity(CSPACE_OBJECT_MARKER, "Points3D", "-", True, "marker drawn at the object configuration"),
    Entity(CSPACE_GOAL, "Points3D", _T, False, "goal configuration (x, theta)"),
    Entity("cspace/taps/{k}/path", "LineStrips3D", _T, False, "(x, theta) path of slide k"),
    Entity(
        "cspace/cones/{name}",
        "LineStrips3D + AnyValues",
        _T,
        False,
        "reachable displacement cone: apex, two rays of slope dtheta/dx (rad/m); hover: apex, slopes",
    ),
    Entity("cspace/sets/{name}", "LineStrips3D", _T, False, "a closed polygon of configurations (x, theta)"),
    Entity(
        SERIES_V,
        "Scalars (+ static SeriesLines)",
        _T,
        False,
        "speed of the centre of mass, the norm of v(t), m/s",
    ),
    Entity(SERIES_OMEGA, "Scalars (+ static SeriesLines)", _T, False, "angular velocity omega(t), rad/s"),
    Entity(
        "world/plan/{plan}/path",
        "LineStrips3D",
        _T,
        False,
        "planned footprint-centre path: the start and the predicted rest poses joined, grown tap by tap",
    ),
    Entity(
        "world/plan/{plan}/subgoals",
        "Points3D",
        _T,
        False,
        "the positions the planner aimed its taps at (subgoals, cone centres, the goal), labelled by tap",
    ),
    Entity("cspace/plan/{plan}/path", "LineStrips3D", _T, False, "the planned path in (x, theta)"),
    Entity(
        "cspace/plan/{plan}/cones/{i}",
        "LineStrips3D",
        _T,
        False,
        "cone i of a multi-tap chain (§3.2.3): the states whose tap to the centre of cone i - 1 lands "
        "with its whole error ellipse inside it (cone 0 is the goal tolerance)",
    ),
    Entity(PLAN + "/{plan}/summary", "TextDocument", "-", True, "the plan as text (markdown)"),
    Entity(PLAN + "/{plan}/{quantity}", "Scalars", _T, False, "one scalar of the plan (taps, margins, times)"),
    Entity(RESULTS_SUMMARY, "TextDocument", "-", True, "text summary of the run (markdown; the last one logged)"),
    Entity("results/{name}", "Scalars", _T, False, "one scalar result, SI units (named in the summary)"),
    Entity("world/diagnosis/{run}/trials/{trial}/measured", "LineStrips3D", "-", True,
           "measured footprint-centre path of a diagnosed trial (white)"),
    Entity("world/diagnosis/{run}/trials/{trial}/nominal", "LineStrips3D", "-", True,
           "path the nominal model predicts from the measured initial twist (blue)"),
    Entity("world/diagnosis/{run}/trials/{trial}/fitted", "LineStrips3D", "-", True,
           "path the model with the diagnosed effect predicts (red)"),
    Entity("diagnosis/{run}/profiles/{trial}/{quantity}", "Scalars (+ static SeriesLines)", _T, False,
           "velocity profile, time = s from the trial's start, tap = trial index: measured_speed, nominal_speed, "
           "fitted_speed (m/s), measured_omega, nominal_omega, fitted_omega (rad/s)"),
    Entity("diagnosis/{run}/residuals/{quantity}", "BarChart", "-", True,
           "one bar per trial (in trial order): rest-pose residual over displacement size, nominal_ and fitted_ "
           "translation, lateral, rotation (nominal bars left of fitted)"),
    Entity("diagnosis/{run}/estimates/{parameter}", "Scalars", "-", True,
           "fitted parameter of the diagnosed effect (SI units), and its standard error ({parameter}_sigma)"),
    Entity("diagnosis/{run}/report", "TextDocument", "-", True, "the diagnosis in sentences (markdown)"),
    Entity("world/experiment/{name}/goal_region", "LineStrips3D", "-", True,
           "the goal's tolerance: a circle of the position tolerance about the goal, and the outline at the goal"),
    Entity("cspace/experiment/{name}/goal_region", "LineStrips3D", "-", True,
           "the tolerance box about the goal in (x, theta), x along the start-goal line"),
    Entity("world/experiment/{name}/{plan}/trials/{trial}/executed", "LineStrips3D", TAP, False,
           "true rest poses of a closed-loop trial joined, grown tap by tap, solid, in the variant's colour"),
    Entity("world/experiment/{name}/{plan}/trials/{trial}/planned", "LineStrips3D", TAP, False,
           "each tap as planned: from the observed pose to the planner's predicted rest pose (thin, lighter)"),
    Entity("world/experiment/{name}/{plan}/trials/{trial}/observed", "Points3D", TAP, False,
           "the camera's observations so far (what the planner was given)"),
    Entity("cspace/experiment/{name}/{plan}/trials/{trial}/executed", "LineStrips3D", TAP, False,
           "the executed trial in (x, theta)"),
    Entity("cspace/experiment/{name}/{plan}/trials/{trial}/planned", "LineStrips3D", TAP, False,
           "the planned taps in (x, theta)"),
    Entity("cspace/experiment/{name}/{plan}/trials/{trial}/observed", "Points3D", TAP, False,
           "the observations in (x, theta)"),
    Entity("experiment/{name}/{plan}/trials/{trial}/{metric}", "Scalars (+ static SeriesLines)", TAP, False,
           "after each tap k: the true position_error (m) and heading_error (rad) to the goal, in the variant's colour"),
    Entity("experiment/{name}/{plan}/{quantity}", "Scalars", TAP, False,
           "one number of a planner variant's summary (success_rate, taps_mean, taps_std, taps_max, "
           "plan_time_s_per_tap, ...), at tap 0"),
    Entity("experiment/{name}/summary", "TextDocument", "-", True, "the experiment's report (markdown)"),
    Entity(
        "world/plan/{plan}/taps/{k}/path",
        "LineStrips3D",
        _T,
        False,
        "the plan's predicted footprint-centre path of tap k (an NLP: its collocation nodes), logged at the tap",
    ),
    Entity(
        "world/plan/{plan}/taps/{k}/rest",
        "LineStrips3D",
        _T,
        False,
        "outline at the plan's predicted rest pose of tap k (shot taps are the ordinary world/taps/{k})",
    ),
    Entity(
        "cspace/plan/{plan}/ellipses/{k}",
        "LineStrips3D",
        _T,
        False,
        "tap k's error ellipse (error model at its confidence) about its predicted rest pose, (x, theta)",
    ),
    Entity(
        "plan/{plan}/ipopt/{quantity}",
        "Scalars",
        ITERATION,
        False,
        "IPOPT's progress per iteration: objective, inf_pr (primal), inf_du (dual infeasibility)",
    ),
    Entity(
        "plan/{plan}/ipopt_bars/{quantity}",
        "BarChart",
        "-",
        True,
        "IPOPT's progress as one bar per iteration (all solves of the plan in order): objective, "
        "log10_inf_pr, log10_inf_du; what the default layout plots, whatever the timeline",
    ),
)

#: the parts of one closed-loop trial under {world,cspace}/experiment/{name}/{plan}/trials/{trial}/
EXPERIMENT_PARTS = ("executed", "planned", "observed")
_SPACES = (WORLD, CSPACE)


def experiment_goal_region(experiment: str, space: str = WORLD) -> str:
    """``{world,cspace}/experiment/{name}/goal_region``: the goal's tolerance."""
    if space not in _SPACES:
        raise ValueError(f"space {space!r}: one of {', '.join(_SPACES)}")
    return f"{space}/{EXPERIMENT}/{name(experiment)}/goal_region"


def experiment_trial(experiment: str, plan: str, trial: str, part: str, space: str = WORLD) -> str:
    """``{world,cspace}/experiment/{name}/{plan}/trials/{trial}/{part}``: one closed-loop trial."""
    if part not in EXPERIMENT_PARTS:
        raise ValueError(f"experiment part {part!r}: one of {', '.join(EXPERIMENT_PARTS)}")
    if space not in _SPACES:
        raise ValueError(f"space {space!r}: one of {', '.join(_SPACES)}")
    return f"{space}/{EXPERIMENT}/{name(experiment)}/{name(plan)}/trials/{name(trial)}/{part}"


def experiment_metric(experiment: str, plan: str, trial: str, metric: str) -> str:
    """``experiment/{name}/{plan}/trials/{trial}/{metric}``: a per-tap number of one trial."""
    return f"{EXPERIMENT}/{name(experiment)}/{name(plan)}/trials/{name(trial)}/{name(metric)}"


def experiment_result(experiment: str, plan: str, quantity: str) -> str:
    """``experiment/{name}/{plan}/{quantity}``: one number of a planner variant's summary."""
    if plan == "summary" or quantity == "trials":
        raise ValueError("'summary' (as a plan) and 'trials' (as a quantity) are taken")
    return f"{EXPERIMENT}/{name(experiment)}/{name(plan)}/{name(quantity)}"


def experiment_summary(experiment: str) -> str:
    return f"{EXPERIMENT}/{name(experiment)}/summary"


#: the parts of one diagnosed trial's paths under world/diagnosis/{run}/trials/{trial}/
DIAGNOSIS_PATHS = ("measured", "nominal", "fitted")


def diagnosis_path(run: str, trial: str, which: str) -> str:
    """``world/diagnosis/{run}/trials/{trial}/{which}``: a measured or predicted path."""
    if which not in DIAGNOSIS_PATHS:
        raise ValueError(f"diagnosis path {which!r}: one of {', '.join(DIAGNOSIS_PATHS)}")
    return f"world/diagnosis/{name(run)}/trials/{name(trial)}/{which}"


def diagnosis_profile(run: str, trial: str, quantity: str) -> str:
    """``diagnosis/{run}/profiles/{trial}/{quantity}``: a measured or predicted velocity profile."""
    return f"diagnosis/{name(run)}/profiles/{name(trial)}/{name(quantity)}"


def diagnosis_residual(run: str, quantity: str) -> str:
    """``diagnosis/{run}/residuals/{quantity}``: one residual per trial (on ``tap`` = the trial index)."""
    return f"diagnosis/{name(run)}/residuals/{name(quantity)}"


def diagnosis_estimate(run: str, parameter: str) -> str:
    """``diagnosis/{run}/estimates/{parameter}``: a fitted effect parameter."""
    return f"diagnosis/{name(run)}/estimates/{name(parameter)}"


def diagnosis_report(run: str) -> str:
    return f"diagnosis/{name(run)}/report"


def entity_for(path: str) -> Entity | None:
    """The schema row an entity path belongs to, or None."""
    return next((e for e in ENTITIES if e.matches(path)), None)
