"""What MuJoCo's world differs in for rotation: its spin right after a tap against the rigid impact's.

Run:  python bench/bench_adapt_mujoco_spin.py [--speed V]   (needs pip install -e '.[mujoco]')

The disk of problems/adapt_mujoco.yaml at rest at the origin, struck along +x at ``--speed`` m/s
by a striker whose line passes ``b`` m beside the centre (b = 5 to 45 mm of the 50 mm radius), in
MuJoCo's scene (taptraj.diagnosis.mujoco_engine, the adaptive loop's world) and in taptraj's rigid
impact (Routh) with the file's striker friction 0.3 and with 2 (every tap sticks). The disk's speed
and spin in MuJoCo are read 1 to 2 ms after it starts moving (the sphere's contact is over by
then), the rigid ones are the impact's twist. Prints, per offset: MuJoCo's speed and spin; the
rigid model's; MuJoCo's spin over the sticking impact's and its speed over the rigid one; the
final rotations (deg). A catalogue effect that matched MuJoCo's spin would make the spin ratio
what the effect changes: ``impact_friction`` caps the tangential impulse at mu times the normal
one (it changes only taps that slide), ``torque_scale`` acts on the slide after the impact.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from taptraj.config import read_yaml
from taptraj.diagnosis.mujoco_engine import simulate_tap
from taptraj.experiments.setup import setup_from_dict
from taptraj.model.device import Command, simulate_command
from taptraj.model.effects import Model, apply_all

FILE = Path(__file__).resolve().parents[1] / "problems" / "adapt_mujoco.yaml"
OFFSETS = (0.005, 0.01, 0.02, 0.03, 0.035, 0.04, 0.045)  # m


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--speed", type=float, default=0.3, help="striker speed (m/s)")
    args = ap.parse_args()
    doc = read_yaml(FILE)
    p = setup_from_dict(doc, str(FILE)).problem
    blocks = {"object": doc["object"], "striker": doc["striker"]}
    base = Model(p.slider, p.device.striker)

    def rigid(pairs, cmd):
        m = apply_all(base, pairs)
        return simulate_command(m.slider, replace(p.device, striker=m.striker), cmd, np.zeros(3))

    print(f"{'b mm':>5s} {'MJ v':>7s} {'MJ w':>7s} {'rigid v':>8s} {'rigid w':>8s} {'stick w':>8s} "
          f"{'w MJ/stick':>10s} {'v MJ/rigid':>10s} {'MJ deg':>7s} {'rigid deg':>9s}")
    for b in OFFSETS:
        cmd = Command(np.array([-0.08, b, 0.0]), args.speed)
        nom, stick = rigid([], cmd), rigid([("impact_friction", {"mu": 2.0})], cmd)
        c = nom.contact
        incidence = math.atan2(-c.normal[1], c.normal[0])  # the heading +x from the normal
        t, pose, _ = simulate_tap(blocks, float(p.slider.mu), c.point, c.normal, incidence, args.speed,
                                  (0.0, 0.0, 0.0), 5000.0, before=0.0, tail=0.01)
        start = int(np.nonzero(np.abs(pose[:, :2] - pose[0, :2]).max(axis=1) > 1e-7)[0][0])
        k0, k1 = start + 5, start + 10  # 1 to 2 ms after the disk starts moving (5000 Hz record)
        v = math.hypot(*(pose[k1, :2] - pose[k0, :2])) / (t[k1] - t[k0])
        w = (pose[k1, 2] - pose[k0, 2]) / (t[k1] - t[k0])
        vr = math.hypot(*nom.twist[:2])
        print(f"{1e3 * b:5.0f} {v:7.3f} {w:+7.3f} {vr:8.3f} {nom.twist[2]:+8.3f} {stick.twist[2]:+8.3f} "
              f"{w / stick.twist[2]:10.2f} {v / vr:10.2f} {math.degrees(pose[-1, 2]):+7.3f} "
              f"{math.degrees(nom.final_pose[2]):+9.3f}")


if __name__ == "__main__":
    main()
