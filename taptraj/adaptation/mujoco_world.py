"""An external world for the adaptive loop: MuJoCo's contact model (``plant: {engine: mujoco}``).

:class:`MujocoPlant` stands where the loop's :class:`~taptraj.experiments.plant.Plant` stands
(``execute(command, pose, rng, keep_slide)``), but every tap is simulated by
:func:`taptraj.diagnosis.mujoco_engine.simulate_tap` (the scene of ``taptraj synth --engine
mujoco``: a cylinder or box on a plane struck by a sphere; soft contacts, pyramid-free elliptic
cones, table friction during the impact, restitution from contact damping). The planner never sees
that model, only the camera. Per tap the world draws the plant's seven standard normals, as the
taptraj plant does (common random numbers): the table's mu is scattered (``scatter.mu``) and the
device placed with its error (``scatter.device_position``, ``device_heading``); the other scatter
keys do not apply (MuJoCo has its own impact). Where the sphere meets the object (contact point and
normal) comes from the nominal geometry at the true pose; the sphere flies along the device's
heading at the commanded speed. Poses footprint-centre ``(x, y, theta)``, world frame, SI.
"""

from __future__ import annotations

import math

import numpy as np

from taptraj.diagnosis.mujoco_engine import simulate_tap
from taptraj.errors import ConfigError, InfeasibleError
from taptraj.experiments.plant import Execution, Perturbation, Plant
from taptraj.model.device import Command, first_contact
from taptraj.geometry import rotation

#: the rate (Hz) at which MuJoCo's trajectory is recorded (the film interpolates it)
RECORD_HZ = 2000.0
#: a frame counts as at rest once it is within this of the final pose (m, rad)
REST_TOL = 1e-7


class MujocoSlide:
    """MuJoCo's recorded motion after the impact, as the camera films it: ``sample(times)`` (s
    after the impact, clipped to the record) returns an object with ``pose`` (N, 3); ``stop_time``
    (s) when it came to rest."""

    def __init__(self, t, poses, t_tap: float):
        keep = t >= t_tap
        self.t, self.poses = t[keep] - t_tap, poses[keep]
        moving = np.nonzero(np.any(np.abs(self.poses - self.poses[-1]) > REST_TOL, axis=1))[0]
        self.stop_time = float(self.t[moving[-1] + 1]) if len(moving) and moving[-1] + 1 < len(self.t) else float(self.t[-1])

    def sample(self, times):
        times = np.clip(np.asarray(times, float), 0.0, self.t[-1])
        pose = np.column_stack([np.interp(times, self.t, self.poses[:, j]) for j in range(3)])
        return type("Samples", (), {"pose": pose})()


class MujocoPlant:
    """The world of MuJoCo (see the module docstring); ``setup`` the experiment's setup (its
    nominal blocks and ``plant.scatter``)."""

    def __init__(self, setup):
        try:
            import mujoco  # noqa: F401
        except ImportError:
            raise ConfigError(f"{setup.source}: plant.engine: mujoco needs the mujoco extra: "
                              "pip install -e '.[mujoco]'") from None
        doc = setup.document
        self.blocks = {"object": doc["object"], "striker": doc["striker"]}
        self.problem = setup.problem
        self.mu = float(setup.problem.slider.mu)
        # the scatter's draws, exactly as the taptraj plant makes them (no effects: its model is the nominal one)
        self._draws = Plant(setup.problem.slider, setup.problem.device, setup.plant, f"{setup.source}: plant")
        self.spec = setup.plant

    def execute(self, command: Command, pose, rng: np.random.Generator, keep_slide: bool = False) -> Execution:
        """Fire ``command`` at the object resting at ``pose`` (3,) in MuJoCo."""
        pose = np.asarray(pose, float).copy()
        p: Perturbation = self._draws.draw(rng)
        placed = Command(np.asarray(command.pose, float) + p.device_offset, float(command.speed))
        try:
            contact = first_contact(self.problem.slider, self.problem.device, placed, pose)
        except InfeasibleError as e:
            return Execution(placed, pose, p, missed=True, final_pose=pose.copy(), message=str(e))
        R = rotation(pose[2])
        point = R.T @ (contact.point - pose[:2])
        normal = R.T @ contact.normal
        h = placed.heading
        n = contact.normal
        incidence = math.atan2(n[0] * h[1] - n[1] * h[0], float(n @ h))
        t, poses, tap = simulate_tap(self.blocks, self.mu * p.mu_ratio, point, normal, incidence, placed.speed,
                                     tuple(pose), RECORD_HZ, before=0.0, tail=0.02)
        slide = MujocoSlide(t, poses, float(tap["time"]))
        final = poses[-1].copy()
        return Execution(placed, poses[0].copy(), p, False, contact.point.copy(), None, None, final,
                         slide.stop_time, slide=slide if keep_slide else None)


def make_world(setup):
    """The loop's world: MuJoCo for ``plant.engine: mujoco``, else the taptraj plant."""
    return MujocoPlant(setup) if setup.plant.engine == "mujoco" else setup.make_plant()
