"""The regime-spanning diagnosis corpus: which experiments bench/bench_diagnosis.py writes, and how.

A *regime* is (shape, camera, slide length):

* shapes: the problem files' object blocks of a disk (``problems/disk_tap.yaml``), a square
  (``problems/square_block.yaml``'s 6 cm side), a 2:1 rectangle (9 x 4.5 cm) and an irregular
  convex pentagon, all on mu 0.3 and struck by the point striker of ``problems/disk_tap.yaml``
  (0.1 kg, mu 0.3, restitution 0.5);
* cameras (:data:`CAMERAS`): ``fine`` 500 Hz, 0.05 mm / 0.05 deg; ``lab`` 250 Hz, 0.2 mm /
  0.2 deg; ``coarse`` 100 Hz, 1 mm / 1 deg;
* slide lengths (:data:`LENGTHS`): ``short`` taps of 2-10 mm, ``long`` 10-50 mm (the aimed
  centre-of-mass speed is sqrt(2 mu g d), d the tap's length in pure translation: 0.11-0.24 and
  0.24-0.54 m/s; striker speeds then span about 0.05-0.7 m/s).

A *case* is a regime, a trial count (8-40), an engine (``synth``: taptraj's own forward model;
``independent``: bench/independent_experiments.py, no taptraj code; ``mujoco``: MuJoCo's
physics, a cylinder or a box) and a truth: none (a control), one catalogue effect at a ``small``,
``medium`` or ``large`` size (:data:`SIZES`), two at once (:data:`PAIRS`), or a truth outside
the catalogue (:data:`OUTSIDE`: friction patch, striker mass, camera latency and scale, a
tilted table). A centre-of-mass offset is drawn inside the footprint's kern (:func:`kern_clip`):
the linear pressure tilt that puts the centre of pressure under it (the rigid body on an elastic
foundation, as both simulators model it) must leave at least :data:`KERN_MARGIN` of the mean
pressure at the footprint's most unloaded point, so that no part of the footprint lifts off (a
truth neither simulator nor the catalogue represents); a larger drawn offset is shortened along
its own direction to that limit. The criterion is geometry alone (footprint and offset), fixed
before any diagnosis is run. Seeds: the ``quick`` and ``full`` profiles use the *tuning* seeds
(:data:`TUNING_SEED` + case index) with the ``synth`` engine; the ``heldout`` profile uses the
*held-out* seeds (:data:`HELDOUT_SEED` + case index) with the ``independent`` and ``mujoco``
engines, and is never to be tuned on.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

MU = 0.3
G = 9.81
STRIKER = {"mass": 0.1, "mu": 0.3, "restitution": 0.5, "shape": "point"}
SHAPES: dict[str, dict] = {
    "disk": {"shape": "disk", "radius": 0.05, "mass": 0.2, "height": 0.01},
    "square": {"shape": "square", "side": 0.06, "mass": 0.2},
    "rectangle": {"shape": "rectangle", "length": 0.09, "width": 0.045, "mass": 0.3},
    "pentagon": {"shape": "polygon", "mass": 0.25,
                 "vertices": [[0.03, 0.0], [0.012, 0.03], [-0.028, 0.02], [-0.03, -0.015], [0.01, -0.03]]},
}
#: the half-extent (m) a centre-of-mass offset is scaled by
HALF = {"disk": 0.05, "square": 0.03, "rectangle": 0.0225, "pentagon": 0.025}
#: rate (Hz), position noise (m), heading noise (rad)
CAMERAS: dict[str, tuple[float, float, float]] = {
    "fine": (500.0, 5e-5, math.radians(0.05)),
    "lab": (250.0, 2e-4, math.radians(0.2)),
    "coarse": (100.0, 1e-3, math.radians(1.0)),
}
#: tap lengths (m) in pure translation
LENGTHS: dict[str, tuple[float, float]] = {"short": (0.002, 0.010), "long": (0.010, 0.050)}

#: catalogue effects at three sizes (``com_offset``'s dx, dy in units of the shape's HALF)
SIZES: dict[str, dict[str, dict[str, float]]] = {
    "support_friction": {"small": {"mu_ratio": 1.08}, "medium": {"mu_ratio": 1.2}, "large": {"mu_ratio": 1.5}},
    "torque_scale": {"small": {"scale": 1.3}, "medium": {"scale": 1.8}, "large": {"scale": 3.0}},
    "pressure_distribution": {"small": {"rim": 0.4}, "medium": {"rim": 0.7}, "large": {"rim": 1.0}},
    "load_transfer": {"small": {"com_height": 0.01}, "medium": {"com_height": 0.02}, "large": {"com_height": 0.04}},
    "velocity_friction": {"small": {"beta": 0.3}, "medium": {"beta": 0.8}, "large": {"beta": 1.5}},
    "anisotropic_friction": {"small": {"eps_c": 0.08, "eps_s": 0.0}, "medium": {"eps_c": 0.15, "eps_s": 0.05},
                             "large": {"eps_c": 0.3, "eps_s": 0.1}},
    "com_offset": {"small": {"dx": 0.08, "dy": 0.0}, "medium": {"dx": 0.12, "dy": 0.08},
                   "large": {"dx": 0.25, "dy": -0.1}},
    "impact_friction": {"small": {"mu": 0.22}, "medium": {"mu": 0.12}, "large": {"mu": 0.9}},
    "impact_restitution": {"small": {"restitution": 0.56}, "medium": {"restitution": 0.7},
                           "large": {"restitution": 0.85}},
}
#: two effects at once
PAIRS: list[tuple[tuple[str, str], tuple[str, str]]] = [
    (("torque_scale", "medium"), ("impact_restitution", "medium")),
    (("support_friction", "medium"), ("impact_friction", "medium")),
    (("anisotropic_friction", "large"), ("com_offset", "medium")),
]
#: truths outside the catalogue
OUTSIDE: dict[str, dict[str, float]] = {
    "friction_patch": {"mu_ratio": 1.5, "edge_x": 0.0},
    "striker_mass": {"ratio": 2.0},
    "camera_latency": {"latency": 0.0075},
    "camera_scale": {"scale": 0.03},
    "table_tilt": {"slope_x": 0.03, "slope_y": 0.0},
}
#: catalogue effects bench/independent_experiments.py simulates (it has no load transfer)
INDEPENDENT_CATALOGUE = [e for e in SIZES if e != "load_transfer"]

#: the least pressure a centre-of-mass truth may leave on the footprint, in units of its mean
KERN_MARGIN = 0.1

TUNING_SEED = 1000
HELDOUT_SEED = 9000


@dataclass(frozen=True)
class Truth:
    """One hidden truth: ``name``, its ``size`` label (``small``/``medium``/``large``, or
    ``outside``) and the parameters written."""

    name: str
    size: str
    params: tuple

    @property
    def values(self) -> dict[str, float]:
        return dict(self.params)


@dataclass(frozen=True)
class Case:
    """One experiment of the corpus (see the module docstring)."""

    id: str
    engine: str
    shape: str
    camera: str
    length: str
    trials: int
    truths: tuple[Truth, ...]
    seed: int
    split: str  # "tuning" or "heldout"

    @property
    def regime(self) -> str:
        return f"{self.shape}/{self.camera}/{self.length}"

    @property
    def kind(self) -> str:
        """control, catalogue, pair, outside or mujoco (what the scoring asks of the diagnosis)."""
        if self.engine == "mujoco":
            return "mujoco"
        if not self.truths:
            return "control"
        if len(self.truths) == 2:
            return "pair"
        return "outside" if self.truths[0].size == "outside" else "catalogue"

    def blocks(self) -> dict:
        return {"object": SHAPES[self.shape], "surface": {"mu": MU}, "striker": STRIKER}

    def speed(self) -> tuple[float, float]:
        """Aimed centre-of-mass speeds (m/s) of the regime's tap lengths."""
        lo, hi = LENGTHS[self.length]
        return math.sqrt(2 * MU * G * lo), math.sqrt(2 * MU * G * hi)

    def write(self, folder: Path) -> None:
        """Write the experiment (and its truth.json) into ``folder``."""
        rate, noise_p, noise_t = CAMERAS[self.camera]
        truths = [(t.name, t.values) for t in self.truths]
        if self.engine == "independent":
            ie = independent()
            st = ie.Settings(trials=self.trials, rate_hz=rate, noise_position=noise_p, noise_theta=noise_t,
                             speed=self.speed())
            ie.write_experiment(folder, self.blocks(), truths, st, seed=self.seed)
            return
        from taptraj.diagnosis.synth import SynthSettings, synthesize

        st = SynthSettings(trials=self.trials, rate_hz=rate, noise_position=noise_p, noise_theta=noise_t,
                           speed=self.speed())
        if self.engine == "mujoco":
            from taptraj.diagnosis.mujoco_engine import synthesize_mujoco

            synthesize_mujoco(folder, self.blocks(), st, seed=self.seed)
        else:
            synthesize(folder, self.blocks(), truths, st, seed=self.seed)

    def to_dict(self) -> dict:
        return {"id": self.id, "engine": self.engine, "regime": self.regime, "shape": self.shape,
                "camera": self.camera, "length": self.length, "trials": self.trials, "kind": self.kind,
                "truths": [{"name": t.name, "size": t.size, "params": t.values} for t in self.truths],
                "seed": self.seed, "split": self.split}


def independent():
    """bench/independent_experiments.py as a module (it is not part of the package)."""
    name = "independent_experiments"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / "bench" / "independent_experiments.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


def truth(name: str, size: str, shape: str) -> Truth:
    """The truth ``name`` at ``size`` for ``shape`` (a com_offset is scaled by the shape's half-extent
    and kept inside its kern: :func:`kern_clip`)."""
    if size == "outside":
        values = OUTSIDE[name]
    else:
        values = SIZES[name][size]
        if name == "com_offset":
            dx, dy = kern_clip(shape, values["dx"] * HALF[shape], values["dy"] * HALF[shape])
            values = {"dx": dx, "dy": dy}
    return Truth(name, size, tuple(sorted(values.items())))


def footprint_moments(shape: str) -> tuple[np.ndarray | None, np.ndarray]:
    """The footprint of ``shape``: its vertices about the centroid (m; None for a disk) and its
    second moment of area per unit area about the centroid (2 x 2, m^2)."""
    block = SHAPES[shape]
    if block["shape"] == "disk":
        return None, np.eye(2) * block["radius"] ** 2 / 4
    if block["shape"] == "square":
        a = b = block["side"] / 2
        v = np.array([[a, b], [-a, b], [-a, -b], [a, -b]])
    elif block["shape"] == "rectangle":
        a, b = block["length"] / 2, block["width"] / 2
        v = np.array([[a, b], [-a, b], [-a, -b], [a, -b]])
    else:
        v = np.asarray(block["vertices"], float)
    p, q = v, np.roll(v, -1, axis=0)
    areas = (p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]) / 2  # the fan of triangles (0, p_i, p_i+1)
    area = areas.sum()
    centroid = (areas[:, None] * (p + q)).sum(0) / (3 * area)
    # integral of x x^T over a triangle (0, a, b): A / 12 (a a^T + b b^T + (a + b)(a + b)^T)
    j = sum(A / 12 * (np.outer(a, a) + np.outer(b, b) + np.outer(a + b, a + b)) for A, a, b in zip(areas, p, q))
    return v - centroid, j / area - np.outer(centroid, centroid)


def least_pressure(shape: str, offset) -> float:
    """The least pressure on the footprint (units of its mean) of the linear tilt p = 1 + x . b that
    puts the centre of pressure at ``offset`` (m, from the centroid): b = M^-1 offset, M the
    footprint's second moment per unit area; the least is at a vertex (on the rim for a disk)."""
    v, m = footprint_moments(shape)
    b = np.linalg.solve(m, np.asarray(offset, float))
    if v is None:
        return 1.0 - SHAPES[shape]["radius"] * float(np.hypot(*b))
    return 1.0 + float(np.min(v @ b))


def kern_clip(shape: str, dx: float, dy: float) -> tuple[float, float]:
    """The offset (dx, dy) shortened along its own direction, if need be, so that its pressure tilt
    leaves at least :data:`KERN_MARGIN` of the mean pressure everywhere (see the module docstring)."""
    drop = 1.0 - least_pressure(shape, (dx, dy))  # linear in the offset's length
    if drop <= 1.0 - KERN_MARGIN:
        return dx, dy
    k = (1.0 - KERN_MARGIN) / drop
    return dx * k, dy * k


def regimes(shapes=SHAPES, cameras=CAMERAS, lengths=LENGTHS) -> list[tuple[str, str, str]]:
    return [(s, c, ln) for s in shapes for c in cameras for ln in lengths]


def corpus(profile: str) -> list[Case]:
    """The cases of ``profile``: ``quick`` (12 cases, 3 regimes, <= ~5 min of CPU), ``full``
    (every regime: 2 controls, each catalogue effect at a size that rotates with the regime, one
    pair, one outside truth) or ``heldout`` (16 regimes with the independent engine on held-out
    seeds: a control, two catalogue effects, one outside truth each; two MuJoCo disks and two boxes)."""
    plan: list[tuple] = []  # (engine, shape, camera, length, trials, [(name, size)])
    if profile == "quick":
        for (shape, cam, length), truths in (
                (("disk", "fine", "long"), [[], [("torque_scale", "medium")], [("impact_restitution", "small")],
                                            [("camera_latency", "outside")]]),
                (("square", "coarse", "short"), [[], [("support_friction", "medium")], [("impact_friction", "medium")],
                                                 [("striker_mass", "outside")]]),
                (("pentagon", "lab", "long"), [[], [("anisotropic_friction", "medium")], list(PAIRS[0]),
                                               [("friction_patch", "outside")]])):
            plan += [("synth", shape, cam, length, 12, t) for t in truths]
    elif profile == "full":
        sizes, outs = ("small", "medium", "large"), list(OUTSIDE)
        for i, (shape, cam, length) in enumerate(regimes()):
            trials = (8, 15, 30, 40)[i % 4]
            cases = [[], []]
            cases += [[(e, sizes[(i + j) % 3])] for j, e in enumerate(SIZES)]
            cases += [list(PAIRS[i % len(PAIRS)]), [(outs[i % len(outs)], "outside")]]
            plan += [("synth", shape, cam, length, trials, t) for t in cases]
    elif profile == "heldout":
        sizes, outs = ("small", "medium", "large"), list(OUTSIDE)
        cat = INDEPENDENT_CATALOGUE
        for i, (shape, cam, length) in enumerate(regimes(cameras=("fine", "coarse"))):
            k = i + i // 4  # turned by one each shape, so that no camera or length keeps the same truths
            trials = (8, 20, 30, 40)[k % 4]
            cases = [[], [(cat[(2 * k + i // 4) % len(cat)], sizes[k % 3])],
                     [(cat[(2 * k + i // 4 + 1) % len(cat)], sizes[(k + 1) % 3])], [(outs[i % len(outs)], "outside")]]
            plan += [("independent", shape, cam, length, trials, t) for t in cases]
        plan += [("mujoco", "disk", "fine", "long", 30, []), ("mujoco", "disk", "coarse", "short", 20, []),
                 ("mujoco", "square", "fine", "long", 20, []), ("mujoco", "rectangle", "lab", "long", 20, [])]
    else:
        raise ValueError(f"unknown profile {profile!r}: quick, full or heldout")
    base, split = (HELDOUT_SEED, "heldout") if profile == "heldout" else (TUNING_SEED, "tuning")
    out = []
    for k, (engine, shape, cam, length, trials, ts) in enumerate(plan):
        truths = tuple(truth(n, s, shape) for n, s in ts)
        label = "+".join(f"{t.name}-{t.size}" for t in truths) or "control"
        out.append(Case(f"{k:03d}_{engine}_{shape}_{cam}_{length}_{label}", engine, shape, cam, length, trials,
                        truths, base + k, split))
    return out
