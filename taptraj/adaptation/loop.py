"""The adaptive closed loop: a world with effects the planner does not know, and a planner that learns them.

One **trial** (:func:`run_adaptive_trial`) is a sequence of ``goals`` moves: goal k is the problem's
start plus k times its move (start to goal, world frame), each reached by the closed loop of
:func:`~taptraj.experiments.closed_loop.run_trial` from wherever the previous one left the object,
with ``budget`` taps per goal. Three **arms** tap the same worlds (common random numbers):

* ``nominal`` plans with the problem's model and never calibrates;
* ``adapted`` starts there; a camera films every slide (:func:`film`: the camera's noise, tracked
  to sub-pixel, at ``rate_hz``, from ``before`` s before the impact until ``tail`` s after rest) and,
  once ``min_taps`` taps are filmed and then after every ``every`` more, the taps so far are
  written in the diagnosis's experiment format (the tap as commanded, its contact from the
  *observed* rest pose: the robot's knowledge, not the truth), diagnosed
  (:func:`~taptraj.diagnosis.diagnose.diagnose`); the diagnosis's candidates (the effect or pair it
  names, its best-ranked effects), the model's scalar effects (:data:`SCALARS`) and the best two
  singles as a pair are fitted to the taps' outcomes (:mod:`taptraj.adaptation.outcomes`: each
  commanded tap through the impact model, its rest pose against the observed one, every tap
  weighed by its expected scatter), and the planner re-plans from then on with the nominal blocks
  plus the best candidate that predicts held-out taps significantly better than the nominal
  model; when none does, the nominal model. Between diagnoses, after every new tap, that model
  (else the best fit) is fitted again to all the outcomes so far (``refit``);
* ``oracle`` plans with the world's systematic effects (the ``plant.effects`` block) from the start.

The **one-tap prediction error** of a tap is how far the arm's model in use, firing the tap's
command from the true rest pose, misses the world's true rest pose (the world also has per-tap
scatter, so the oracle's error is the floor): the position error in % of the true translation
and the rotation error in % of the true rotation (taps that turned at least ``MIN_ROTATION``),
indexed by the taps observed before it. Units SI, poses footprint-centre ``(x, y, theta)``, world.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import yaml

from taptraj.adaptation.mujoco_world import make_world
from taptraj.adaptation.outcomes import OutcomeFit, fit_outcomes, outcome_of_film, whiteners
from taptraj.diagnosis.diagnose import diagnose
from taptraj.diagnosis.result import DiagnoseSettings
from taptraj.diagnosis.experiment import MIN_TRIALS, load_experiment
from taptraj.diagnosis.model_file import MODEL_BLOCKS, Calibration, calibration_of
from taptraj.errors import TaptrajError
from taptraj.experiments.camera import Camera
from taptraj.experiments.closed_loop import Trial, run_trial
from taptraj.experiments.plant import Plant
from taptraj.experiments.setup import Setup, setup_from_dict
from taptraj.model.device import first_contact, simulate_command
from taptraj.geometry import rotation
from taptraj.problem import Problem, check_planner, problem_from_dict

#: the arms, in table order
ARMS = ("nominal", "adapted", "oracle")
#: taps that turned less than this (rad) are left out of the rotation error in %
MIN_ROTATION = math.radians(0.5)
#: the diagnosis's best-ranked effects fitted to the taps' outcomes (besides the one it names)
CANDIDATES = 2
#: fitted at every diagnosis besides its candidates: the model's four scalar quantities the plant
#: also scatters (table mu, frictional torque, striker friction, restitution); the two best of all
#: singles are then fitted as a pair (a world such as MuJoCo's differs in two at once)
SCALARS = ("torque_scale", "support_friction", "impact_friction", "impact_restitution")
#: pairs of scalars fitted together at every diagnosis (from their singles' fitted values), besides
#: the best two singles: the diagnosis names torque scale and striker friction for MuJoCo's taps (a
#: rim-supported cylinder that brakes its spin harder, a soft impact that spins it up less), and
#: the two singles' fits can each absorb part of the other
PAIRS = (("torque_scale", "impact_friction"),)
#: the diagnosis's bootstrap replicates in the loop (it hands candidates over; the outcome fit decides)
REPLICATES = 8


@dataclass(frozen=True)
class AdaptSettings:
    """How the adaptive experiment runs.

    ``trials`` worlds (seeds) per arm; ``seed``; ``goals`` moves per trial; ``budget`` taps per
    goal (None: the problem's ``max_taps``); ``every`` diagnose after every this many new taps
    (1: after every tap); ``min_taps`` taps filmed before the first diagnosis (the diagnosis needs
    :data:`~taptraj.diagnosis.experiment.MIN_TRIALS` taps it can measure: where it has fewer, only
    the :data:`SCALARS` are fitted to the outcomes); ``rate_hz`` the camera's frame rate while filming (Hz);
    ``before``, ``tail`` (s) filmed before the impact and after rest; ``folds`` the diagnosis's
    cross-validation folds (it cross-validates its two best candidates); ``planner`` the planner
    kind (None: the problem's); ``refit`` between diagnoses, fit the last diagnosis's candidates
    to the outcomes again after every new tap (the outcome fit only, seconds cheaper than a
    diagnosis).
    """

    trials: int = 20
    seed: int = 0
    goals: int = 4
    budget: int | None = None
    every: int = 5
    min_taps: int = MIN_TRIALS
    rate_hz: float = 500.0
    before: float = 0.02
    tail: float = 0.05
    folds: int = 3
    planner: str | None = None
    refit: bool = True

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class Identified:
    """One calibration of an adapted trial: after ``after_taps`` filmed taps, the diagnosis's
    :class:`Calibration` (``used`` taps: those the diagnosis could measure; None, 0: the diagnosis
    refused the films, e.g. too few measurable slides, and only :data:`SCALARS` were fitted) and the
    :class:`~taptraj.adaptation.outcomes.OutcomeFit` planned with from then on (None: the nominal
    model; ``fits`` every candidate fitted to the taps' outcomes); ``refit`` a fit between
    diagnoses (the last diagnosis's candidates and calibration, the outcomes so far)."""

    trial: int
    after_taps: int
    calibration: Calibration | None
    used: int
    model: OutcomeFit | None = None
    fits: tuple = ()
    refit: bool = False

    @property
    def effects(self) -> tuple[str, ...]:
        """The effects planned with (empty: the nominal model)."""
        return self.model.names if self.model is not None else ()

    def to_dict(self) -> dict:
        c, m = self.calibration, self.model
        return {"trial": self.trial, "after_taps": self.after_taps, "refit": self.refit,
                "effect": "+".join(m.names) if m is not None else "nominal",
                "params": {n: v for n, v in m.pairs} if m is not None else {},
                "sigma": m.sigma if m is not None else {},
                "diagnosis": None if c is None else {
                    "verdict": c.verdict.value, "effect": "+".join(c.effects) if c.effects else c.verdict.value,
                    "params": {n: c.params[n] for n in c.effects}, "sigma": {n: c.sigmas[n] for n in c.effects}},
                "outcome_fits": [{"effect": "+".join(f.names), "params": {n: v for n, v in f.pairs},
                                  "heldout_error": f.cost, "nominal_heldout_error": f.nominal_cost, "z": f.z,
                                  "at_bound": list(f.at_bound), "accepted": f.accepted} for f in self.fits],
                "taps_used": self.used}


@dataclass(frozen=True, eq=False)
class TapRecord:
    """One tap of an arm: ``observed`` taps filmed before it, ``predicted`` (3,) the model in
    use's rest pose from the true ``pose0`` (3,), ``true_pose`` (3,) the world's."""

    observed: int
    pose0: np.ndarray
    predicted: np.ndarray | None
    true_pose: np.ndarray

    def errors(self) -> tuple[float, float]:
        """(position error % of the true translation, rotation error % of the true rotation;
        NaN where the tap did not move or turn enough, or the model predicted a miss)."""
        d = self.true_pose - self.pose0
        if self.predicted is None:
            return math.nan, math.nan
        move = math.hypot(d[0], d[1])
        pos = 100 * math.hypot(*(self.predicted[:2] - self.true_pose[:2])) / move if move > 1e-6 else math.nan
        turn = abs(d[2])
        rot = 100 * abs((self.predicted[2] - self.pose0[2]) - d[2]) / turn if turn >= MIN_ROTATION else math.nan
        return pos, rot

    def pose_error(self, rho: float) -> float:
        """The rest pose's error in the speed norm's metric, ``sqrt(|dp|^2 + (rho dtheta)^2)``, in %
        of the true move in the same metric (``rho`` the gyration radius, m: position and rotation
        in one number, the rotation weighed as the sliding friction weighs it); NaN where the tap
        did not move or the model predicted a miss."""
        if self.predicted is None:
            return math.nan
        d = self.true_pose - self.pose0
        e = self.predicted - self.true_pose
        move = math.sqrt(d[0] ** 2 + d[1] ** 2 + (rho * d[2]) ** 2)
        return 100 * math.sqrt(e[0] ** 2 + e[1] ** 2 + (rho * e[2]) ** 2) / move if move > 1e-6 else math.nan


@dataclass(frozen=True, eq=False)
class ArmTrial:
    """One arm's trial: the closed-loop trial of each goal, every tap's record, the diagnoses."""

    arm: str
    index: int
    goals: tuple[Trial, ...]
    taps: tuple[TapRecord, ...]
    identified: tuple[Identified, ...] = ()


# --------------------------------------------------------------------------- the models
def model_problem(setup: Setup, pairs) -> Problem:
    """The setup's problem with the nominal blocks plus the effects ``pairs`` ((name, values))."""
    doc = {k: v for k, v in setup.document.items() if k != "effects"}
    doc["effects"] = [{"name": n, "values": dict(v)} for n, v in pairs]
    return problem_from_dict(doc, setup.source)


def arms_of(setup: Setup) -> tuple[str, ...]:
    """The arms a world has: no oracle in MuJoCo's (no catalogue model is its truth)."""
    return ARMS if setup.plant.engine == "taptraj" else ("nominal", "adapted")


def oracle_pairs(setup: Setup) -> list[tuple[str, dict]]:
    """The world's systematic effects (``plant.effects``)."""
    return [(e.name, dict(e.values)) for e in setup.plant.effects]


# --------------------------------------------------------------------------- filming and the experiment format
def film(execution, camera: Camera, settings: AdaptSettings, rng: np.random.Generator):
    """Times (N,) s and observed poses (N, 3) of one tap: at rest ``before`` s, the impact at
    ``t_tap``, the slide, ``tail`` s at rest; every frame through the camera. Returns
    ``(t, poses, t_tap)``."""
    dt = 1.0 / settings.rate_hz
    t_tap = settings.before + rng.uniform(0, dt)
    sl = execution.slide
    n = int(math.ceil((t_tap + sl.stop_time + settings.tail) / dt))
    t = np.arange(n) * dt
    pose = np.tile(execution.pose0, (n, 1))
    after = t >= t_tap
    pose[after] = sl.sample(times=np.minimum(t[after] - t_tap, sl.stop_time)).pose
    return t, np.array([camera.observe(p, rng) for p in pose]), t_tap


def tap_entry(problem: Problem, command, observed_rest, t_tap: float) -> dict:
    """The experiment format's ``tap:`` of a command, its contact found from the observed rest
    pose in the nominal geometry (object frame about the footprint centre)."""
    contact = first_contact(problem.slider, problem.device, command, observed_rest)
    R = rotation(observed_rest[2])
    point = R.T @ (contact.point - observed_rest[:2])
    normal = R.T @ contact.normal
    return {"point": [float(q) for q in point], "normal": [float(q) for q in normal],
            "striker_velocity": [float(q) for q in command.velocity], "time": float(t_tap)}


def write_experiment(folder: Path, setup: Setup, films: list, rate_hz: float) -> None:
    """The filmed taps as an experiment folder (``experiment.yaml`` and one CSV per tap)."""
    trials = []
    for k, (t, pose, tap) in enumerate(films):
        name = f"tap_{k:03d}.csv"
        rows = ["t,x,y,theta"] + [f"{a:.6f},{p[0]:.8f},{p[1]:.8f},{p[2]:.8f}" for a, p in zip(t, pose)]
        (folder / name).write_text("\n".join(rows) + "\n")
        trials.append({"id": f"tap_{k:03d}", "file": name, "tap": tap})
    doc = {"name": "adapt", "description": "taps filmed by taptraj experiment adapt",
           **{k: setup.document[k] for k in MODEL_BLOCKS}, "rate_hz": rate_hz, "trials": trials}
    (folder / "experiment.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))


# --------------------------------------------------------------------------- the learner
class Learner:
    """The model an arm plans with, and (``adaptive``) the films it calibrates from."""

    def __init__(self, setup: Setup, settings: AdaptSettings, arm: str, index: int):
        self.setup, self.settings, self.arm, self.index = setup, settings, arm, index
        self.adaptive = arm == "adapted"
        self.nominal = model_problem(setup, []) if setup.problem.effects else setup.problem
        self.problem = model_problem(setup, oracle_pairs(setup)) if arm == "oracle" else self.nominal
        self.films: list = []
        self.outcomes: list = []
        self._whiten: list = []  # each outcome's whitening at the nominal model (fixed: computed once)
        # the video camera: the overhead camera's noise, tracked to sub-pixel (no rounding: a rounded
        # still scene has no frame-to-frame scatter, which the diagnosis's noise estimate reads as none)
        self.video = Camera(setup.camera.model_copy(update={"position_resolution": 0.0, "heading_resolution": 0.0}))
        self.taps: list[TapRecord] = []
        self.identified: list[Identified] = []
        self._last = 0
        self._fitted = 0  # outcomes the model in use was fitted to
        # the per-tap scatter the robot expects (weighs the taps in the outcome fit): the plant's; MuJoCo's
        # world scatters only the table's mu and the device (its impact is its own)
        sc = setup.plant.scatter
        self.scatter = sc if setup.plant.engine == "taptraj" else sc.model_copy(
            update={"torque_scale": 0.0, "striker_mu": 0.0, "restitution": 0.0})

    def record(self, command, execution, observed_rest, rng) -> None:
        """Predict the tap in the model in use from the true rest pose; film it (adaptive arm)."""
        try:
            pred = simulate_command(self.problem.slider, self.problem.device, command, execution.pose0).final_pose
        except TaptrajError:
            pred = None
        self.taps.append(TapRecord(len(self.taps), execution.pose0.copy(),
                                   pred, execution.final_pose.copy()))
        if not self.adaptive or execution.missed:
            return
        t, poses, t_tap = film(execution, self.video, self.settings, rng)
        try:
            tap = tap_entry(self.nominal, command, observed_rest, t_tap)
        except TaptrajError:  # the observed pose puts the command off the object: nothing to diagnose
            return
        self.films.append((t, poses, tap))
        self.outcomes.append(outcome_of_film(command, t, poses, t_tap, self.settings.tail))

    def due(self) -> bool:
        """A diagnosis is due (``min_taps`` filmed, then every ``every`` more)."""
        s = self.settings
        n = len(self.films)
        return self.adaptive and n >= s.min_taps and (self._last == 0 or n - self._last >= s.every)

    def refit_due(self) -> bool:
        """Between diagnoses (``settings.refit``): a tap filmed since the model in use was fitted."""
        return self.adaptive and self.settings.refit and self._last > 0 and len(self.outcomes) > self._fitted

    def _whitening(self):
        """(N, 3, 3) the outcomes' whitening at the nominal model, the new ones computed."""
        new = self.outcomes[len(self._whiten):]
        if new:
            self._whiten.extend(whiteners(self.nominal.slider, self.nominal.device, new, self.scatter))
        return np.array(self._whiten)

    def _usable(self, f, models: dict) -> bool:
        """Whether the planner can take the fit's model (its kind may refuse an effect's law)."""
        try:
            models[f] = model_problem(self.setup, f.pairs)
            check_planner(models[f], self.settings.planner)
        except TaptrajError:
            return False
        return True

    def _fit(self, cal: Calibration | None, used: int, candidates: list, refit: bool) -> None:
        models: dict = {}
        best, fits = fit_outcomes(self.nominal, self.outcomes, candidates, lambda f: self._usable(f, models),
                                  self._whitening(), pair=not refit, pairs=PAIRS)
        self._fitted = len(self.outcomes)
        self.identified.append(Identified(self.index, len(self.films), cal, used, best, tuple(fits), refit))
        self.problem = models[best] if best is not None else self.nominal

    def refit(self) -> None:
        """Between diagnoses: the model in use (else the last fit's best by held-out cost) fitted
        again to every outcome so far, from its values (the outcome fit only: no diagnosis)."""
        last = self.identified[-1]
        f = last.model or min(last.fits, key=lambda f: f.cost, default=None)
        if f is None:
            self._fitted = len(self.outcomes)
            return
        self._fit(last.calibration, last.used, [(f.names, dict(f.pairs))], True)

    def calibrate(self) -> None:
        """Diagnose the films so far; plan with the nominal blocks plus what was identified. Where
        the diagnosis refuses the films (too few slides it can measure: short or clipped ones), the
        outcome fit still fits the :data:`SCALARS` (it needs only the rest poses)."""
        n = len(self.films)
        s = self.settings
        with tempfile.TemporaryDirectory(prefix="taptraj-adapt-") as tmp:
            write_experiment(Path(tmp), self.setup, self.films, s.rate_hz)
            try:
                exp = load_experiment(tmp, skip_bad=True)
                d = diagnose(exp, DiagnoseSettings(folds=s.folds, seed=s.seed, workers=1, skip_bad=True, screen=2,
                                                   replicates=REPLICATES,
                                                   mu_scatter=max(self.setup.plant.scatter.mu, 0.01)))
            except TaptrajError:
                d = None
        self._last = n
        if d is None:
            self._fit(None, 0, [((name,), None) for name in SCALARS], False)
            return
        cal = calibration_of(d)
        self._fit(cal, d.trials, candidates(d, cal), False)


def candidates(d, cal: Calibration, ranked: int = CANDIDATES) -> list[tuple[tuple[str, ...], dict]]:
    """The effects to fit to the taps' outcomes, each ``(names, start values)``: the diagnosis's
    named effect or pair, then its ``ranked`` best-ranked single effects (whatever its verdict) and,
    when it names none, the best two of them as a pair; then the :data:`SCALARS` it did not rank,
    from their nominal values (with the impact model's spin the outcome fit can see a torque the
    diagnosis's free twists hid, even where it found no gap)."""
    out = [(tuple(cal.effects), cal.params)] if cal.effects else []
    singles = [c for c in d.ranking[:ranked] if len(c.effects) == 1]
    for c in singles:
        if all(c.effects != names for names, _ in out):
            out.append((tuple(c.effects), {c.effects[0]: dict(c.params)}))
    if not cal.effects and len(singles) >= 2:  # nothing named: the two best-ranked together, too
        a, b = singles[:2]
        out.append(((a.effects[0], b.effects[0]), {a.effects[0]: dict(a.params), b.effects[0]: dict(b.params)}))
    out += [((name,), None) for name in SCALARS if all(names != (name,) for names, _ in out)]
    return out


class LearningPolicy:
    """The arm's policy: the planner of the learner's model in use, rebuilt when it changes; it
    calibrates (when due) before choosing a tap."""

    def __init__(self, learner: Learner, goal, kind: str | None):
        self.learner, self.goal, self.kind = learner, np.asarray(goal, float), kind
        self._policy, self._for = None, None

    def reset(self) -> None:
        self._policy, self._for = None, None

    def step(self, pose, index: int = 0):
        from taptraj.solving import policy

        if self.learner.due():
            self.learner.calibrate()
        elif self.learner.refit_due():
            self.learner.refit()
        p = self.learner.problem
        if self._for is not p:
            self._policy = policy(replace(p, start=np.asarray(pose, float), goal=self.goal), self.kind)
            self._for = p
        return self._policy.step(pose, index)


class FilmedPlant:
    """The plant, with every execution shown to the learner (its slide kept for the camera)."""

    def __init__(self, plant: Plant, learner: Learner, film_rng):
        self.plant, self.learner, self.film_rng = plant, learner, film_rng
        self.observed = None

    def execute(self, command, pose, rng):
        ex = self.plant.execute(command, pose, rng, keep_slide=self.learner.adaptive)
        self.learner.record(command, ex, self.observed if self.observed is not None else pose,
                            self.film_rng(len(self.learner.taps)))
        return replace(ex, slide=None)  # filmed: the trial keeps no slide (it would not pickle to the driver)


class ObservingCamera:
    """The camera, remembering its last observation (the rest pose the robot believes in)."""

    def __init__(self, camera: Camera, plant: FilmedPlant):
        self.camera, self.plant = camera, plant

    def observe(self, pose, rng):
        seen = self.camera.observe(pose, rng)
        self.plant.observed = seen
        return seen


# --------------------------------------------------------------------------- one trial
def goal_sequence(problem: Problem, goals: int) -> np.ndarray:
    """(goals, 3): the start plus k times the problem's move, k = 1 .. goals."""
    move = problem.goal - problem.start
    return np.array([problem.start + (k + 1) * move for k in range(goals)])


def run_adaptive_trial(setup: Setup, settings: AdaptSettings, arm: str, index: int) -> ArmTrial:
    """One arm's trial ``index`` (its random streams from ``settings.seed`` and ``index``)."""
    learner = Learner(setup, settings, arm, index)
    rng = np.random.default_rng(np.random.SeedSequence(settings.seed, spawn_key=(index,)))

    def film_rng(k):
        return np.random.default_rng(np.random.SeedSequence(settings.seed, spawn_key=(index, 1, k)))

    plant = FilmedPlant(make_world(setup), learner, film_rng)
    camera = ObservingCamera(Camera(setup.camera), plant)
    budget = settings.budget or setup.problem.max_taps
    pose = setup.problem.start.copy()
    trials = []
    for g, goal in enumerate(goal_sequence(setup.problem, settings.goals)):
        problem = replace(setup.problem, start=pose, goal=goal)
        t = run_trial(problem, LearningPolicy(learner, goal, settings.planner), plant, camera, rng, budget,
                      arm, index * settings.goals + g)
        trials.append(t)
        pose = t.final_pose
    return ArmTrial(arm, index, tuple(trials), tuple(learner.taps), tuple(learner.identified))


# --------------------------------------------------------------------------- many trials
@dataclass(frozen=True)
class AdaptJob:
    """One arm's trial as plain data (pickles to a worker)."""

    document: dict
    source: str
    settings: AdaptSettings
    arm: str
    index: int


def run_job(job: AdaptJob) -> ArmTrial:
    return run_adaptive_trial(setup_from_dict(job.document, job.source), job.settings, job.arm, job.index)


@dataclass(frozen=True, eq=False)
class AdaptResult:
    """All arms' trials (``runs[arm]``, by index) of :func:`run_adapt`."""

    setup: Setup
    settings: AdaptSettings
    runs: dict = field(default_factory=dict)

    @property
    def arms(self) -> tuple[str, ...]:
        return tuple(a for a in ARMS if a in self.runs)


def run_adapt(setup: Setup, document: dict, settings: AdaptSettings, workers: int = 1, progress=None) -> AdaptResult:
    """Run every arm's trials (``document`` the experiment file's mapping, world blocks included)."""
    from concurrent.futures import ProcessPoolExecutor, as_completed

    if not setup.plant.effects and setup.plant.engine == "taptraj":
        raise TaptrajError(f"{setup.source}: plant.effects: empty; the adaptive experiment needs a world "
                           "with effects the planner does not know")
    arms = arms_of(setup)
    jobs = [AdaptJob(document, setup.source, settings, arm, i) for i in range(settings.trials) for arm in arms]
    out: dict = {arm: [None] * settings.trials for arm in arms}
    if workers <= 1:
        for done, job in enumerate(jobs, 1):
            out[job.arm][job.index] = run_job(job)
            if progress:
                progress(done, len(jobs))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(run_job, job): job for job in jobs}
            for done, f in enumerate(as_completed(futures), 1):
                job = futures[f]
                out[job.arm][job.index] = f.result()
                if progress:
                    progress(done, len(jobs))
    return AdaptResult(setup, settings, out)
