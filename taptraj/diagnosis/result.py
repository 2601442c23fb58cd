"""What a diagnosis answers (:func:`~taptraj.diagnosis.diagnose.diagnose` computes it): where the
gap is (:class:`Location`: stage, channel, when, each stage's :class:`StageTest`), the fitted
effects (:class:`Candidate`), how far the named one closes the documented gap on held-out trials
(:class:`Gap`), and the whole :class:`Diagnosis` with its :class:`Verdict`; the settings
(:class:`DiagnoseSettings`). ``to_dict`` of each gives the JSON of ``taptraj diagnose --json``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from taptraj.diagnosis.fit import Fit, Priors, Setup
from taptraj.diagnosis.statistics import Calibration
from taptraj.model.effects import Model, Stage


class Channel(str, Enum):
    TRANSLATION = "translation"
    ROTATION = "rotation"
    LATERAL = "lateral"
    MIXED = "mixed"
    NONE = "none"


class When(str, Enum):
    EARLY = "early"
    LATE = "late"
    THROUGHOUT = "throughout"
    NONE = "none"


class Verdict(str, Enum):
    """The status of a diagnosis: an effect (or a pair) named, no gap, or a gap no catalogue
    effect removes."""

    NAMED = "named"
    NONE = "none"
    UNEXPLAINED = "unexplained"


@dataclass(frozen=True)
class DiagnoseSettings:
    """Settings of :func:`diagnose`.

    ``folds`` cross-validation folds; ``seed`` assigns trials to folds and seeds the bootstrap;
    ``workers`` processes; ``replicates`` bootstrap experiments; ``alpha`` the false-alarm rate
    of each decision; ``mu_scatter`` the relative trial-to-trial scatter of mu, ``impact_scatter``
    the impact's twist uncertainty relative to its speed (the tap's own) and ``onset_sd`` (s) of
    the onset delay (the fit's priors); ``min_shrink`` excess shrink that names an effect which
    leaves a significant residual; ``name_shrink`` the held-out gap shrink an effect must reach to
    be named (the issue's bar: a catalogue effect that closes less of the documented gap on
    held-out trials does not explain it, however significant its fit; it is ``unexplained``);
    ``screen`` effects fitted after the screening step;
    ``skip_bad`` skips trials whose file cannot be read instead of stopping.
    """

    folds: int = 5
    seed: int = 0
    workers: int = 1
    replicates: int = 16
    alpha: float = 0.01
    mu_scatter: float = 0.03
    impact_scatter: float = 0.02
    onset_sd: float = 0.01
    min_shrink: float = 0.6
    name_shrink: float = 0.3
    screen: int = 4
    skip_bad: bool = False

    @property
    def priors(self) -> Priors:
        return Priors(self.mu_scatter, self.onset_sd, self.impact_scatter)


@dataclass(frozen=True)
class StageTest:
    """A stage's statistic, its null mean and scale (bootstrap), its p-value (Holm over the
    stages) and ``reduced`` = statistic / null mean (about 1 without a gap)."""

    statistic: float
    null_mean: float
    null_scale: float
    p_value: float

    @property
    def reduced(self) -> float:
        return self.statistic / max(self.null_mean, 1e-12)

    def to_dict(self) -> dict:
        return {"statistic": self.statistic, "null_mean": self.null_mean, "null_scale": self.null_scale,
                "p_value": self.p_value, "reduced": self.reduced}


@dataclass
class Location:
    """Where: the stage (``Stage.IMPACT``, ``SLIDING``, ``BOTH`` or ``NONE``), the channel, when
    in the slide; ``tests`` per stage; ``channels`` each channel's whitened residual excess;
    ``profile`` the sliding residual excess in the first and second half of the slides."""

    stage: Stage
    channel: Channel
    when: When
    tests: dict
    channels: dict
    profile: dict

    @property
    def chi2(self) -> dict:
        return {k: t.reduced for k, t in self.tests.items()}

    def to_dict(self) -> dict:
        return {"stage": self.stage.value, "channel": self.channel.value, "when": self.when.value,
                "chi2": self.chi2, "p_values": {k: t.p_value for k, t in self.tests.items()},
                "tests": {k: t.to_dict() for k, t in self.tests.items()}, "channels": self.channels,
                "profile": self.profile}


@dataclass
class Candidate:
    """One fitted effect (or pair): parameters fitted on all trials (``params``, ``sigma`` their
    standard errors at the null's scale, ``at_bound`` the names pinned at a bound), the
    chi-square decrease on all trials (``improvement``) and its p-value (``p_value``, Holm
    ``p_holm``), the held-out chi-square decrease (``heldout_improvement``), its share of the
    nominal's excess (``excess_shrink``) and the held-out documented gap."""

    effects: tuple
    stage: Stage
    params: dict
    sigma: dict
    at_bound: list
    train_chi2: float
    improvement: float
    p_value: float
    heldout_chi2: float
    heldout_improvement: float
    excess_shrink: float
    heldout_gap: float | None = None
    heldout_channels: dict | None = None
    heldout_paper: dict | None = None
    scaling_law: bool = True
    p_holm: float = 1.0
    fit: Fit | None = field(default=None, repr=False)
    heldout_psi: np.ndarray | None = field(default=None, repr=False)
    fold_of: np.ndarray | None = field(default=None, repr=False)
    heldout_errors: np.ndarray | None = field(default=None, repr=False)  # (m, 3) end to end, held out

    @property
    def effect(self) -> str:
        return "+".join(self.effects)

    def to_dict(self) -> dict:
        return {"effect": self.effect, "effects": list(self.effects), "stage": self.stage.value,
                "params": self.params, "sigma": self.sigma, "at_bound": self.at_bound,
                "train_chi2": self.train_chi2, "improvement": self.improvement, "p_value": self.p_value,
                "p_holm": self.p_holm, "heldout_chi2": self.heldout_chi2,
                "heldout_improvement": self.heldout_improvement, "excess_shrink": self.excess_shrink,
                "heldout_gap": self.heldout_gap, "heldout_channels": self.heldout_channels,
                "heldout_paper": self.heldout_paper, "scaling_law": self.scaling_law}


@dataclass
class Gap:
    """The documented gap scalar before and after (held out), per channel and in the paper's
    terms; ``excess_shrink`` the held-out chi-square's (see :class:`Candidate`)."""

    before: float
    after: float
    shrink: float
    channels_before: dict
    channels_after: dict
    paper_before: dict
    paper_after: dict
    excess_shrink: float = 0.0
    trials: int = 0

    def to_dict(self) -> dict:
        return {"before": self.before, "after": self.after, "shrink": self.shrink,
                "excess_shrink": self.excess_shrink, "trials": self.trials,
                "channels": {"before": self.channels_before, "after": self.channels_after},
                "paper": {"before": self.paper_before, "after": self.paper_after}}


@dataclass
class Diagnosis:
    """The result of :func:`diagnose` (``to_dict`` gives the JSON of ``taptraj diagnose --json``).

    ``verdict`` named, none or unexplained; ``effects`` the catalogue effects named (one or a
    pair; empty unless named), ``chosen`` the candidate behind them; ``effect`` their text as the
    JSON writes it (names joined by ``+``, else the verdict's value); ``residual_p`` the p-value of what the named (or best) candidate
    leaves; ``notes`` what the reader should know (trials set aside from the gap, bounds);
    ``resolution`` per effect and parameter the smallest shift from the nominal this experiment
    resolves (a test at 1% finds it half the time: 2.576 standard errors at the null's scale)."""

    experiment: str
    trials: int
    skipped: list
    location: Location
    verdict: Verdict
    ranking: list
    gap: Gap
    settings: DiagnoseSettings
    seconds: float
    noise: np.ndarray
    effects: tuple = ()
    residual_p: float | None = None
    combination: Candidate | None = None
    notes: list = field(default_factory=list)
    setup: Setup | None = field(default=None, repr=False)
    nominal_fit: Fit | None = field(default=None, repr=False)
    chosen: Candidate | None = field(default=None, repr=False)
    per_trial: dict = field(default_factory=dict, repr=False)
    calibration: Calibration | None = field(default=None, repr=False)
    resolution: dict = field(default_factory=dict)

    def __post_init__(self):
        if (self.verdict is Verdict.NAMED) != bool(self.effects):
            raise ValueError(f"a diagnosis {self.verdict.value} with effects {self.effects}")

    @property
    def effect(self) -> str:
        return "+".join(self.effects) if self.verdict is Verdict.NAMED else self.verdict.value

    @property
    def nominal(self) -> Model:
        return self.setup.nominal

    @property
    def chosen_model(self) -> Model:
        return self.chosen.fit.model if self.chosen is not None else self.setup.nominal

    @property
    def records(self) -> list:
        return self.setup.recs

    def to_dict(self) -> dict:
        return {
            "experiment": self.experiment,
            "verdict": self.verdict.value,
            "trials": self.trials,
            "skipped": [{"id": i, "reason": r} for i, r in self.skipped],
            "notes": list(self.notes),
            "noise": {"position_m": float(self.noise[0]), "theta_rad": float(self.noise[2])},
            "location": self.location.to_dict(),
            "effect": self.effect,
            "residual_p": self.residual_p,
            "resolution": self.resolution,
            "ranking": [c.to_dict() for c in self.ranking],
            "gap": self.gap.to_dict(),
            "combination": self.combination.to_dict() if self.combination is not None else None,
            "settings": dict(self.settings.__dict__),
            "seconds": self.seconds,
        }
