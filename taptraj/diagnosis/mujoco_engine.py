"""Trials that no part of taptraj's model wrote: a cylinder or a box on a plane struck by a sphere in MuJoCo.

Needs the optional extra ``mujoco`` (``pip install -e '.[mujoco]'``). The scene (MJCF, built
here): a plane with friction ``surface.mu`` (scattered per trial by ``mu_scatter``), a cylinder
(the ``object`` block's disk: radius, mass, height, with a free joint) or a box (a square or
rectangle block) resting on it, and a
small sphere of the ``striker`` block's mass and friction, flying at the cylinder's mid-height
with gravity compensated and no contact with the plane. It is fired at a random point of the
rim at a random incidence, as in :mod:`taptraj.diagnosis.synth`; once the impact is over the
sphere is parked far away. The cylinder's pose (centre, yaw) is recorded at ``rate_hz`` with the
same pose noise, and the trial is written in the experiment format with the tap as MuJoCo was
told it (contact point and normal from the aim, the sphere's velocity).

MuJoCo's contact model is not taptraj's: contacts are soft (a spring-damper of time constant
``TIMECONST`` s) rather than rigid, friction cones are pyramids of ``CONE_EDGES``, the impact
lasts a few milliseconds with table friction acting during it, restitution comes from the
contact damping (``STRIKER_SOLREF``) rather than Poisson's coefficient, and a cylinder on a plane
touches at a few points of its rim (a box at its corners) rather than over a uniform footprint. The
nominal blocks are what a user would write for this scene; what the diagnosis finds is the MuJoCo-vs-taptraj gap.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import yaml

from taptraj.diagnosis.synth import SynthCase, SynthSettings, _write_csv
from taptraj.errors import ConfigError
from taptraj.geometry import rotation

TIMESTEP = 2e-4
TIMECONST = 0.004
STRIKER_SOLREF = (0.002, 0.3)
STRIKER_RADIUS = 0.005


def _object_geom(obj: dict, half: float) -> str:
    """The object's MJCF geom: a cylinder for a disk, a box for a square or a rectangle."""
    shape = obj.get("shape")
    if shape == "disk":
        return f'type="cylinder" size="{float(obj["radius"])} {half}"'
    if shape in ("square", "rectangle"):
        a, b = (float(obj["side"]),) * 2 if shape == "square" else (float(obj["length"]), float(obj["width"]))
        return f'type="box" size="{a / 2} {b / 2} {half}"'
    raise ConfigError("the mujoco engine simulates a cylinder or a box: the object block must be a disk, a square "
                      "or a rectangle")


def _scene(geom, half, M, ms, mu, mu_s) -> str:
    return f"""
<mujoco model="tap">
  <option timestep="{TIMESTEP}" gravity="0 0 -9.81" cone="elliptic" integrator="implicitfast"/>
  <default><geom solref="{TIMECONST} 1" solimp="0.95 0.99 0.001"/></default>
  <worldbody>
    <geom name="table" type="plane" size="1 1 0.1" friction="{mu} 0 0" contype="1" conaffinity="1"
          priority="1"/>
    <body name="object" pos="0 0 {half}">
      <freejoint/>
      <geom name="obj" {geom} mass="{M}" friction="{mu} 0 0" contype="1"
            conaffinity="3" condim="3"/>
    </body>
    <body name="striker" pos="1 1 {half}" gravcomp="1">
      <freejoint/>
      <geom name="ball" type="sphere" size="{STRIKER_RADIUS}" mass="{ms}" friction="{mu_s} 0 0" contype="2"
            conaffinity="0" condim="3" solref="{STRIKER_SOLREF[0]} {STRIKER_SOLREF[1]}" priority="2"/>
    </body>
  </worldbody>
</mujoco>"""


def _yaw(q) -> float:
    w, x, y, z = q
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def simulate_tap(blocks: dict, mu: float, point, normal, incidence: float, speed: float,
                 rest=(0.0, 0.0, 0.0), rate_hz: float = 500.0, before: float = 0.02, tail: float = 0.05):
    """One MuJoCo trial: times (n,), poses (n, 3) of the object (cylinder or box), and the tap.

    ``point`` (m) and ``normal`` (unit, into the object) are the contact in the object frame
    (from the footprint centre); the sphere flies at ``incidence`` (rad) from the normal.
    """
    import mujoco

    obj, st = blocks["object"], blocks["striker"]
    M = float(obj["mass"])
    half = max(float(obj.get("height", 0.02)) / 2, 0.002)
    model = mujoco.MjModel.from_xml_string(_scene(_object_geom(obj, half), half, M, float(st["mass"]), mu,
                                                  float(st["mu"])))
    data = mujoco.MjData(model)
    # settle the object at the rest pose
    data.qpos[:7] = [rest[0], rest[1], half, math.cos(rest[2] / 2), 0, 0, math.sin(rest[2] / 2)]
    data.qpos[7:14] = [5, 5, half, 1, 0, 0, 0]
    mujoco.mj_forward(model, data)
    for _ in range(int(0.05 / TIMESTEP)):
        mujoco.mj_step(model, data)
    data.qvel[:6] = 0.0
    # the sphere aimed at the boundary point, at the incidence, from 3 mm away
    Rm = rotation(rest[2])
    p_body, n_body = np.asarray(point, float), np.asarray(normal, float)
    n_world = Rm @ n_body
    h = rotation(incidence) @ n_world
    contact = np.array(data.qpos[:2]) + Rm @ p_body
    # the sphere's centre sits one radius out along the normal from the contact when they touch
    start = contact - STRIKER_RADIUS * n_world - 0.003 * h
    dt = 1.0 / rate_hz
    t_fire = before
    t, poses = [], []
    clock, next_sample, fired, parked, t_tap = 0.0, 0.0, False, False, None
    limit = 5.0
    while clock < limit:
        if not fired and clock >= t_fire:
            data.qpos[7:10] = [start[0], start[1], data.qpos[2]]
            data.qvel[6:12] = [speed * h[0], speed * h[1], 0, 0, 0, 0]
            fired = True
            t_tap = clock + 0.003 / (speed * max(float(h @ n_world), 1e-3))
        if fired and not parked and t_tap is not None and clock > t_tap + 0.02:
            data.qpos[7:10] = [5, 5, half]
            data.qvel[6:12] = 0.0
            parked = True
        while next_sample <= clock + 1e-12:
            t.append(next_sample)
            poses.append([data.qpos[0], data.qpos[1], _yaw(data.qpos[3:7])])
            next_sample += dt
        mujoco.mj_step(model, data)
        clock += TIMESTEP
        if parked and np.linalg.norm(data.qvel[:6]) < 1e-6 and clock > t_tap + 0.1:
            break
    # stop recording ``tail`` after rest
    t_end = clock + tail
    while next_sample <= t_end:
        mujoco.mj_step(model, data)
        clock += TIMESTEP
        while next_sample <= clock + 1e-12:
            t.append(next_sample)
            poses.append([data.qpos[0], data.qpos[1], _yaw(data.qpos[3:7])])
            next_sample += dt
    pose = np.array(poses)
    pose[:, 2] = np.unwrap(pose[:, 2])
    tap = {"point": [float(q) for q in p_body], "normal": [float(q) for q in n_body],
           "striker_velocity": [float(speed * h[0]), float(speed * h[1])], "time": float(t_tap)}
    return np.array(t), pose, tap


def synthesize_mujoco(folder: Path, blocks: dict, settings: SynthSettings, seed: int = 0, progress=None,
                      where: str = "<blocks>") -> SynthCase:
    """Write ``settings.trials`` MuJoCo trials into ``folder`` in the experiment format (errors in
    the blocks name ``where``, the file they came from)."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        raise ConfigError("--engine mujoco needs the mujoco extra: pip install -e '.[mujoco]'") from None
    if not settings.taps:
        raise ConfigError("--engine mujoco simulates taps (drop --no-tap)")
    from taptraj.config import device_from_block, slider_from_blocks
    from taptraj.model.impact import planar_impact
    from taptraj.model.shapes import Disk

    rng = np.random.default_rng(seed)
    nominal = slider_from_blocks(blocks["object"], blocks["surface"], where)  # validated before anything is written
    _object_geom(blocks["object"], 0.01)  # a shape MuJoCo is given here
    striker = device_from_block(blocks["striker"], where).striker
    mu0 = nominal.mu
    folder.mkdir(parents=True, exist_ok=True)
    b = nominal.body
    trials = []
    for k in range(settings.trials):
        tid = f"trial_{k:03d}"
        mu = mu0 * math.exp(settings.mu_scatter * rng.standard_normal())
        rest = (rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-math.pi, math.pi))
        fp = b.footprint
        if isinstance(fp, Disk):
            point, out_n = fp.boundary_point(rng.uniform(0, 2 * math.pi))
        else:  # away from the corners, as synth strikes
            k = len(fp.vertices)
            point, out_n = fp.boundary_point((rng.integers(k) + rng.uniform(0.1, 0.9)) / k)
        n = -out_n
        beta = rng.uniform(-settings.max_incidence, settings.max_incidence)
        # the striker speed that gives the aimed initial speed under the nominal (taptraj) impact
        h = rotation(beta) @ n
        unit = planar_impact(b.mass, b.inertia, point - b.com, n, h, striker)
        speed = rng.uniform(*settings.speed) / float(np.hypot(*unit.object_velocity))
        t, pose, tap = simulate_tap(blocks, mu, point, n, beta, speed, rest, settings.rate_hz, settings.before,
                                    settings.tail)
        pose = pose + rng.standard_normal(pose.shape) * [settings.noise_position, settings.noise_position,
                                                          settings.noise_theta]
        _write_csv(folder / f"{tid}.csv", t, pose)
        trials.append({"id": tid, "file": f"{tid}.csv", "tap": tap})
        if progress is not None:
            progress()
    doc = {"name": folder.name, "description": "MuJoCo: a cylinder or box on a plane struck by a sphere "
           "(taptraj synth --engine mujoco)", "object": blocks["object"], "surface": blocks["surface"],
           "striker": blocks["striker"], "rate_hz": settings.rate_hz, "trials": trials}
    (folder / "experiment.yaml").write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    truth = {"engine": "mujoco", "effects": [], "settings": settings.to_dict(), "seed": seed,
             "mujoco": {"timestep": TIMESTEP, "timeconst": TIMECONST, "striker_solref": list(STRIKER_SOLREF)}}
    (folder / "truth.json").write_text(json.dumps(truth, indent=2) + "\n")
    return SynthCase(folder, [], settings, seed)
