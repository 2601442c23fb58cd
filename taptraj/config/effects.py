"""The ``effects:`` block: catalogue effects (:mod:`taptraj.model.effects`) on top of the nominal model.

A problem file (and an experiment's ``plant:`` block, with the same schema) may list effects by
name with parameter values (SI units, as each parameter's ``unit``; parameters left out keep their
nominal value)::

    effects:
      - {name: torque_scale, values: {scale: 2.17}}      # the paper's §2.3 factor
      - {name: impact_restitution, values: {restitution: 0.6}}

Every command that reads the file then uses the extended model: the slider's friction law and
body, and the striker's friction and restitution (:func:`apply_effects`). Effects acting on the
impact are skipped where there is no striker (``slide``). Errors are one line naming the file and
the key path (``file.yaml: effects[0].name: unknown effect 'torqe_scale' ...``).
"""

from __future__ import annotations

from dataclasses import replace

from pydantic import Field

from taptraj.config.blocks import Block, Real
from taptraj.errors import ConfigError
from taptraj.model.effects import Model, Stage, apply_all, effect
from taptraj.model.slider import Slider


class EffectSpec(Block):
    """One effect: a catalogue name and its parameter values (SI units; the others nominal)."""

    name: str = Field(description="a catalogue effect (taptraj.model.effects.CATALOGUE)")
    values: dict[str, Real()] = Field(default_factory=dict, description="parameter values; others nominal")


def effect_pairs(specs, where: str = "effects") -> list[tuple[str, dict]]:
    """``(name, values)`` of each spec; ConfigError ``where[i].name: ...`` for an unknown name."""
    pairs = []
    for i, e in enumerate(specs or ()):
        try:
            effect(e.name)
        except ValueError as err:
            raise ConfigError(f"{where}[{i}].name: {err}") from None
        pairs.append((e.name, dict(e.values)))
    return pairs


def apply_effects(slider: Slider, device, specs, where: str = "effects"):
    """The slider and device (None without a striker) with the effects ``specs`` applied.

    Returns ``(slider, device, applied)``: ``applied`` the ``(name, values)`` pairs in the order
    applied, values complete (every parameter). ConfigError (one line naming ``where``) for an
    unknown effect, parameter or an out-of-bounds value.
    """
    pairs = effect_pairs(specs, where)
    if device is None:  # no impact here: only what acts on the slide matters
        pairs = [(n, v) for n, v in pairs if effect(n).stage is not Stage.IMPACT]
    if not pairs:
        return slider, device, ()
    try:
        model = apply_all(Model(slider, device.striker if device is not None else None), pairs)
    except ValueError as err:
        raise ConfigError(f"{where}: {err}") from None
    if device is not None:
        device = replace(device, striker=model.striker)
    applied = tuple((n, dict(zip((p.name for p in effect(n).parameters(model)), v))) for n, v in model.applied)
    return model.slider, device, applied
