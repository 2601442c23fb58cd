"""Experiment files: a planning problem (:mod:`taptraj.problem`) plus the world it is tried in.

Any problem file is an experiment file. Two optional blocks describe the simulated world; their
defaults are the calibrated ones (:mod:`taptraj.experiments.plant`, :mod:`taptraj.experiments.camera`)::

    plant:
      effects: [{name: pressure_distribution, values: {rim: 0.5}}]   # systematic model error
      scatter: {mu: 0.07, torque_scale: 0.15, striker_mu: 0.20, restitution: 0.04,
                device_position: 0.0005, device_heading: 0.5deg}       # per tap, 1-sigma
    camera: {position_noise: 0.0001, heading_noise: 0.1deg, position_resolution: 0.00025,
             heading_resolution: 0.25deg}

The planner sees only the problem blocks (with the problem's own ``effects:``, if any: the model it
believes, e.g. one written by ``taptraj diagnose --write-model``); the plant and the camera are the
world's. The plant's effects act on the *nominal* blocks (``object``, ``surface``, ``striker``),
never on the planner's ``effects:``: :meth:`Setup.make_plant`. Errors are
one line naming the file and the key path (``exp.yaml: plant.scatter.mu: ...``), as for
problems. A **variant** of a setup overrides keys of the problem document (the planner kind and
its options, the error model) without touching the file: :func:`merged`.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path

from pydantic import Field

from taptraj.config import Block, read_yaml, validate
from taptraj.errors import ConfigError
from taptraj.experiments.camera import CameraSpec
from taptraj.experiments.plant import Plant, PlantSpec
from taptraj.problem import Problem, problem_from_dict

#: top-level keys of an experiment file that are not the problem's
WORLD_KEYS = ("plant", "camera")
#: keys a variant replaces whole instead of merging (a planner block is one kind's options)
REPLACED = ("planner",)


class _WorldBlocks(Block):
    plant: PlantSpec = Field(default_factory=PlantSpec)
    camera: CameraSpec = Field(default_factory=CameraSpec)


@dataclass(frozen=True, eq=False)
class Setup:
    """A problem and the world it is tried in.

    ``document`` is the problem's YAML mapping (plain values, without the world blocks), kept so
    that worker processes can rebuild the problem; ``source`` names the file in messages.
    """

    document: dict
    source: str
    problem: Problem
    plant: PlantSpec = field(default_factory=PlantSpec)
    camera: CameraSpec = field(default_factory=CameraSpec)

    def make_plant(self) -> Plant:
        """The world: the nominal blocks (the document without its ``effects:``) with the
        plant's effects and scatter."""
        if self.plant.engine != "taptraj":
            raise ConfigError(f"{self.source}: plant.engine: {self.plant.engine}: only `taptraj experiment adapt` "
                              "runs this world")
        nominal = self.problem
        if nominal.effects:
            nominal = problem_from_dict({k: v for k, v in self.document.items() if k != "effects"}, self.source)
        return Plant(nominal.slider, nominal.device, self.plant, f"{self.source}: plant")


def merged(document: dict, overrides: dict | None) -> dict:
    """``document`` with ``overrides`` merged in (mappings recursively, :data:`REPLACED` keys whole)."""
    out = copy.deepcopy(document)
    for key, value in (overrides or {}).items():
        if isinstance(value, dict) and isinstance(out.get(key), dict) and key not in REPLACED:
            out[key] = merged(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def setup_from_dict(doc: dict, where: str = "<experiment>", overrides: dict | None = None) -> Setup:
    """A :class:`Setup` from a parsed mapping; ConfigError naming ``where`` and the key path."""
    if not isinstance(doc, dict):
        raise ConfigError(f"{where}: expected a mapping (a planning problem, optionally with plant: and camera:)")
    world = validate(_WorldBlocks, {k: doc[k] for k in WORLD_KEYS if k in doc}, where)
    document = merged({k: v for k, v in doc.items() if k not in WORLD_KEYS}, overrides)
    problem = problem_from_dict(document, where)  # (its slide table and tap fan are shared by value)
    return Setup(document, where, problem, world.plant, world.camera)


#: the first problem built for each (object, surface, striker): its slider, device, solver and cache


def load_setup(path: str | Path) -> Setup:
    """The experiment setup of a YAML file (see the module docstring)."""
    return setup_from_dict(read_yaml(path), str(path))
