"""From a diagnosis to a calibrated model: what it identified, and the problem-file blocks that say so.

:func:`calibration_of` is the one place that reads a :class:`~taptraj.diagnosis.result.Diagnosis`
for its consumers (``taptraj diagnose --write-model``, the adaptive closed loop of
:mod:`taptraj.experiments.adapt`): it returns a :class:`Calibration`, the verdict, the effect (or
the pair of effects) identified and their fitted values with standard errors. :func:`model_document`
turns a calibration and an experiment's nominal blocks into the text of a problem file with an
``effects:`` block (:mod:`taptraj.config.effects`), the uncertainty as YAML comments.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import yaml

from taptraj.diagnosis.result import Diagnosis, Verdict
from taptraj.errors import TaptrajError

#: the blocks of an experiment's ``experiment.yaml`` a model file keeps (the nominal model)
MODEL_BLOCKS = ("object", "surface", "striker")


@dataclass(frozen=True)
class Calibration:
    """What a diagnosis identified.

    ``verdict`` ``named`` (``effects`` holds one name, or two for a pair), ``none`` (the nominal
    model explains the data: ``effects`` empty) or ``unexplained`` (no catalogue effect does);
    ``params`` and ``sigmas`` map each effect to its fitted parameter values and their standard
    errors (the parameters' units, as in :data:`taptraj.model.effects.CATALOGUE`).
    """

    verdict: Verdict
    effects: tuple[str, ...] = ()
    params: dict[str, dict[str, float]] = field(default_factory=dict)
    sigmas: dict[str, dict[str, float]] = field(default_factory=dict)

    @property
    def usable(self) -> bool:
        """Whether a model can be written: an effect named, or none needed."""
        return self.verdict is not Verdict.UNEXPLAINED

    def pairs(self) -> list[tuple[str, dict[str, float]]]:
        """``(name, values)`` of each effect, as :func:`taptraj.model.effects.apply_all` takes them."""
        return [(n, dict(self.params[n])) for n in self.effects]

    def to_dict(self) -> dict:
        return {"verdict": self.verdict.value, "effects": [
            {"effect": n, "params": self.params[n], "sigma": self.sigmas[n]} for n in self.effects]}


def _split(flat: dict, names) -> dict[str, dict[str, float]]:
    """``{"a.p": v}`` of a pair (or ``{"p": v}`` of one effect) as ``{"a": {"p": v}}``."""
    out: dict[str, dict[str, float]] = {n: {} for n in names}
    for key, v in flat.items():
        name, dot, p = key.partition(".")
        out[name if dot else names[0]][p if dot else key] = float(v)
    return out


def calibration_of(d: Diagnosis) -> Calibration:
    """The :class:`Calibration` of diagnosis ``d`` (the adapter every consumer reads it through)."""
    verdict = d.verdict
    if verdict is not Verdict.NAMED:
        return Calibration(verdict)
    names, chosen = tuple(d.effects), d.chosen
    return Calibration(verdict, names, _split(chosen.params, names), _split(chosen.sigma, names))


def model_document(blocks: dict, cal: Calibration, source: str = "") -> str:
    """The text of a problem file: the nominal ``blocks`` (``object``, ``surface``, ``striker``;
    a null striker is left out) and an ``effects:`` block with ``cal``'s values, each parameter's
    standard error as a comment. TaptrajError for an ``unexplained`` calibration."""
    if not cal.usable:
        raise TaptrajError(f"{source or 'the diagnosis'}: the diagnosis is 'unexplained' (no catalogue effect "
                           "closes the gap): no calibrated model to write")
    head = [f"# Calibrated model written by taptraj diagnose --write-model{f' from {source}' if source else ''}.",
            f"# Verdict: {cal.verdict.value}" + (f" ({' + '.join(cal.effects)})." if cal.effects else
                                                 ": the nominal model explains the trials."),
            "# Add start:, goal: and tolerance: (or paste these blocks into a problem) to plan with it."]
    nominal = {k: blocks[k] for k in MODEL_BLOCKS if blocks.get(k) is not None}
    body = yaml.safe_dump(nominal, sort_keys=False, default_flow_style=None).rstrip("\n").split("\n")
    if not cal.effects:
        return "\n".join(head + body + ["effects: []"]) + "\n"
    lines = ["effects:"]
    for name in cal.effects:
        lines.append(f"  - name: {name}")
        lines.append("    values:")
        for p, v in cal.params[name].items():
            sd = cal.sigmas.get(name, {}).get(p)
            note = f"  # +- {sd:.3g} (1 sigma)" if sd is not None else ""
            lines.append(f"      {p}: {v:.8g}{note}")
    return "\n".join(head + body + lines) + "\n"
