"""Withheld experiments: a generator of tapping experiments that shares no code with taptraj.

    python bench/independent_experiments.py OUT --problem problems/disk_tap.yaml [--effect NAME[:k=v,...]]...
        [--trials 20] [--rate 500] [--noise-position 1e-4] [--noise-theta 0.00175] [--speed 0.2 0.45] [--seed 0]

It imports nothing from taptraj (tests/test_independent_experiments.py checks that, and checks it
against taptraj's forward model). It reads the problem file's ``object``, ``surface`` and
``striker`` blocks itself (disk, square, rectangle, convex polygon recentred on its centroid; a
point striker) and writes the documented experiment format (``experiment.yaml``, one
``t,x,y,theta`` CSV per trial, and ``truth.json`` for the benchmark).

Physics, all written here:

* **Support.** Uniform pressure by quadrature: a disk on Gauss-Legendre radii times equally
  spaced angles; a polygon as a fan of triangles from its centroid, each on a collapsed
  (Duffy) Gauss-Legendre grid. Weights are area fractions; a lamina's inertia about the centre
  of mass unless the block gives ``inertia``.
* **Slide.** Time-domain integration of the rigid body on the table (RK45, rtol 1e-9): each
  support element carries ``mu_i g w_i`` of Coulomb friction against its own world velocity;
  the slide ends when the kinetic energy falls below 1e-14 of its start.
* **Impact.** Routh's method for a point contact (Wang & Mason 1992), written from scratch:
  the impulse path in contact coordinates (normal, tangent = z x normal), slip along a cone
  edge, sticking when the sticking line lies in the cone else slip reversal, compression ends
  when the normal relative velocity vanishes, Poisson's restitution on the normal impulse.
* **Camera.** Gaussian pose noise at ``rate``, optionally stamps ``latency`` s late and
  positions read ``1 + scale`` times their size.

Truths (``--effect NAME:key=value,...``; each parameter has a default): ``support_friction``
(``mu_ratio``), ``torque_scale`` (``scale``: the frictional torque times it),
``pressure_distribution`` (``rim`` in [-3, 1]: weights 1 + rim/3 outside the half-size footprint,
1 - rim inside), ``velocity_friction`` (``beta`` s/m: mu (1 + beta s), s = sqrt(v^2 + (rho w)^2)),
``anisotropic_friction`` (``eps_c``, ``eps_s``: each element's mu times 1 + eps_c cos 2 psi +
eps_s sin 2 psi, psi its world sliding direction), ``com_offset`` (``dx``, ``dy`` m: the pressure
tilted linearly to lie under the moved centre of mass), ``impact_friction`` (``mu``),
``impact_restitution`` (``restitution``), ``striker_mass`` (``ratio``: the true mass over the
file's), ``table_tilt`` (``slope_x``, ``slope_y`` rad: gravity downhill), ``friction_patch``
(``mu_ratio``, ``edge_x``: each element's mu times mu_ratio where it is at world x > edge_x),
``camera_latency`` (``latency`` s), ``camera_scale`` (``scale``).
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from scipy.integrate import solve_ivp

G = 9.81

#: each truth's stage and parameters with their default (benchmark) values
TRUTHS: dict[str, tuple[str, dict[str, float]]] = {
    "support_friction": ("sliding", {"mu_ratio": 1.3}),
    "torque_scale": ("sliding", {"scale": 2.0}),
    "pressure_distribution": ("sliding", {"rim": 1.0}),
    "velocity_friction": ("sliding", {"beta": 1.5}),
    "anisotropic_friction": ("sliding", {"eps_c": 0.3, "eps_s": 0.1}),
    "com_offset": ("body", {"dx": 0.01, "dy": 0.0}),
    "impact_friction": ("impact", {"mu": 0.1}),
    "impact_restitution": ("impact", {"restitution": 0.8}),
    "striker_mass": ("impact", {"ratio": 2.0}),
    "table_tilt": ("sliding", {"slope_x": 0.03, "slope_y": 0.0}),
    "friction_patch": ("sliding", {"mu_ratio": 1.5, "edge_x": 0.0}),
    "camera_latency": ("camera", {"latency": 0.0075}),
    "camera_scale": ("camera", {"scale": 0.03}),
}
#: the truths that are effects of taptraj's catalogue (the rest are not)
IN_CATALOGUE = ("support_friction", "torque_scale", "pressure_distribution", "velocity_friction",
                "anisotropic_friction", "com_offset", "impact_friction", "impact_restitution")


# --------------------------------------------------------------------------- the object
@dataclass(frozen=True)
class Footprint:
    """A disk (``radius`` m) or a convex polygon (``vertices`` (k, 2) m, counter-clockwise, centroid at 0)."""

    radius: float = 0.0
    vertices: np.ndarray | None = None

    @property
    def is_disk(self) -> bool:
        return self.vertices is None

    def grid(self, n: int = 24) -> tuple[np.ndarray, np.ndarray]:
        """Quadrature points (N, 2) and area-fraction weights (N,) of the uniform footprint."""
        x, w = np.polynomial.legendre.leggauss(n)
        if self.is_disk:
            r = self.radius * (x + 1) / 2
            na = 4 * n
            a = 2 * math.pi * (np.arange(na) + 0.5) / na
            R, A = np.meshgrid(r, a, indexing="ij")
            W = np.repeat((w * r)[:, None], na, axis=1)
            pts = np.column_stack([(R * np.cos(A)).ravel(), (R * np.sin(A)).ravel()])
            return pts, (W / W.sum()).ravel()
        u, wu = (x + 1) / 2, w / 2  # Gauss-Legendre on [0, 1]
        U, V = np.meshgrid(u, u, indexing="ij")
        WW = np.outer(wu, wu) * U  # Duffy: (s, t) = (U, U V) on the unit triangle, Jacobian U
        pts, wts = [], []
        k = len(self.vertices)
        for i in range(k):
            a, b = self.vertices[i], self.vertices[(i + 1) % k]
            area2 = a[0] * b[1] - a[1] * b[0]  # twice the fan triangle (0, a, b)
            s, t = U.ravel(), (U * V).ravel()
            pts.append(np.outer(s - t, a) + np.outer(t, b))
            wts.append(WW.ravel() * area2)
        w_all = np.concatenate(wts)
        return np.vstack(pts), w_all / w_all.sum()

    def second_moment(self) -> float:
        """Polar second moment of area per unit area about the centroid (m^2)."""
        if self.is_disk:
            return self.radius**2 / 2
        p, w = self.grid(24)
        return float(w @ (p**2).sum(axis=1))

    def boundary(self, s: float) -> tuple[np.ndarray, np.ndarray]:
        """The boundary point at parameter s in [0, 1) and the inward unit normal there."""
        if self.is_disk:
            a = 2 * math.pi * s
            out = np.array([math.cos(a), math.sin(a)])
            return self.radius * out, -out
        k = len(self.vertices)
        i = int(s * k) % k
        f = s * k - int(s * k)
        a, b = self.vertices[i], self.vertices[(i + 1) % k]
        e = b - a
        return a + f * e, np.array([-e[1], e[0]]) / np.hypot(*e)  # left of a ccw edge is inside


def footprint_of(block: dict) -> Footprint:
    """The footprint of a problem file's ``object`` block (polygons recentred on their centroid)."""
    shape = block["shape"]
    if shape == "disk":
        return Footprint(radius=float(block["radius"]))
    if shape == "square":
        a = float(block["side"]) / 2
        v = [[-a, -a], [a, -a], [a, a], [-a, a]]
    elif shape == "rectangle":
        a, b = float(block["length"]) / 2, float(block["width"]) / 2
        v = [[-a, -b], [a, -b], [a, b], [-a, b]]
    elif shape == "polygon":
        v = block["vertices"]
    else:
        raise ValueError(f"object.shape: {shape!r} is not disk, square, rectangle or polygon")
    v = np.asarray(v, float)
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cr = x * yn - xn * y
    area = cr.sum() / 2
    if area < 0:
        v, area = v[::-1], -area
        x, y = v[:, 0], v[:, 1]
        xn, yn = np.roll(x, -1), np.roll(y, -1)
        cr = x * yn - xn * y
    c = np.array([((x + xn) * cr).sum(), ((y + yn) * cr).sum()]) / (6 * area)
    return Footprint(vertices=v - c)


@dataclass(frozen=True)
class Body:
    """The object: footprint, mass (kg), inertia about the centre of mass (kg m^2), centre of mass
    ``com`` (m, from the footprint centre, body frame), support ``points`` (from the centre of
    mass, body frame) and their pressure fractions ``weights``."""

    footprint: Footprint
    mass: float
    inertia: float
    com: np.ndarray
    points: np.ndarray
    weights: np.ndarray


def body_of(block: dict, com_offset=(0.0, 0.0), rim: float = 0.0, n: int = 24) -> Body:
    """The object block's body, with the truth's centre-of-mass offset and rim pressure."""
    fp = footprint_of(block)
    p, w = fp.grid(n)
    if rim:
        half = _inside_half(fp, p)
        w = w * np.where(half, 1 - rim, 1 + rim / 3)
        w = w / w.sum()
    com = np.asarray(block.get("com", (0.0, 0.0)), float) + np.asarray(com_offset, float)
    if np.any(com):  # a linear tilt of the pressure moves its centre under the centre of mass
        m = (w[:, None] * p).T @ p
        b = np.linalg.solve(m, com - w @ p)
        w = w * (1 + (p - w @ p) @ b)
        if np.any(w <= 0):
            raise ValueError(f"com_offset: {com.tolist()} needs lift-off, not a tilted pressure")
        w = w / w.sum()
    mass = float(block["mass"])
    inertia = float(block["inertia"]) if block.get("inertia") is not None else mass * (fp.second_moment() - com @ com)
    return Body(fp, mass, inertia, com, p - com, w)


def _inside_half(fp: Footprint, p: np.ndarray) -> np.ndarray:
    """Which points lie inside the footprint scaled by 1/2 about its centre."""
    if fp.is_disk:
        return np.hypot(*p.T) < fp.radius / 2
    v = fp.vertices / 2
    e = np.roll(v, -1, axis=0) - v
    dx, dy = p[:, 0][None] - v[:, 0][:, None], p[:, 1][None] - v[:, 1][:, None]
    cross = e[:, 0][:, None] * dy - e[:, 1][:, None] * dx
    return np.all(cross > 0, axis=0)


# --------------------------------------------------------------------------- the table and the slide
@dataclass(frozen=True)
class Table:
    """What the table does: ``mu``; the truth's torque scale, speed dependence ``beta`` (s/m),
    anisotropy ``eps_c``/``eps_s``, slopes (rad), and a patch of mu times ``patch_ratio`` at
    world x > ``patch_edge``."""

    mu: float
    torque_scale: float = 1.0
    beta: float = 0.0
    eps_c: float = 0.0
    eps_s: float = 0.0
    slope_x: float = 0.0
    slope_y: float = 0.0
    patch_ratio: float = 1.0
    patch_edge: float = 0.0


@dataclass(frozen=True)
class Slide:
    """A slide: ``stop`` time (s) and the COM state's dense solution; :meth:`poses` of the footprint centre."""

    body: Body
    stop: float
    solution: object
    final: np.ndarray

    def poses(self, t) -> np.ndarray:
        """Footprint-centre poses (n, 3) at times t (s from the start of the slide)."""
        t = np.asarray(t, float)
        y = np.tile(self.final, (len(t), 1))
        on = t < self.stop
        if np.any(on):
            y[on] = self.solution(t[on]).T
        c, s = np.cos(y[:, 2]), np.sin(y[:, 2])
        cx, cy = self.body.com
        return np.column_stack([y[:, 0] - (c * cx - s * cy), y[:, 1] - (s * cx + c * cy), y[:, 2]])


def slide(body: Body, table: Table, com0, theta0: float, v0, omega0: float, rtol: float = 1e-9) -> Slide:
    """Slide ``body`` from its COM at ``com0`` (m, world) and heading ``theta0`` with COM velocity
    ``v0`` (m/s, world) and spin ``omega0`` (rad/s) until it rests."""
    px, py, w = body.points[:, 0], body.points[:, 1], body.weights
    rho = math.sqrt(body.inertia / body.mass)
    k_ang = body.mass / body.inertia * table.torque_scale

    def rhs(_t, y):
        c, s = math.cos(y[2]), math.sin(y[2])
        rx, ry = c * px - s * py, s * px + c * py
        ux, uy = y[3] - y[5] * ry, y[4] + y[5] * rx
        nrm = np.sqrt(ux * ux + uy * uy) + 1e-300
        mu = table.mu * w
        if table.eps_c or table.eps_s:
            mu = mu * (1 + (table.eps_c * (ux * ux - uy * uy) + table.eps_s * 2 * ux * uy) / (nrm * nrm))
        if table.patch_ratio != 1.0:
            mu = mu * np.where(y[0] + rx > table.patch_edge, table.patch_ratio, 1.0)
        if table.beta:
            mu = mu * max(0.05, 1 + table.beta * math.sqrt(y[3] ** 2 + y[4] ** 2 + (rho * y[5]) ** 2))
        fx, fy = -G * mu * ux / nrm, -G * mu * uy / nrm
        ax = fx.sum() - G * math.sin(table.slope_x)
        ay = fy.sum() - G * math.sin(table.slope_y)
        return [y[3], y[4], y[5], ax, ay, k_ang * float((rx * fy - ry * fx).sum())]

    e0 = body.mass * (v0[0] ** 2 + v0[1] ** 2) + body.inertia * omega0**2

    def resting(_t, y):
        return body.mass * (y[3] ** 2 + y[4] ** 2) + body.inertia * y[5] ** 2 - 1e-14 * e0

    resting.terminal = True
    y0 = [com0[0], com0[1], theta0, v0[0], v0[1], omega0]
    sol = solve_ivp(rhs, (0.0, 60.0), y0, method="RK45", rtol=rtol, atol=1e-12, events=resting, dense_output=True)
    final = np.array(sol.y[:, -1])
    final[3:] = 0.0
    return Slide(body, float(sol.t[-1]), sol.sol, final)


# --------------------------------------------------------------------------- the impact
@dataclass(frozen=True)
class Impact:
    """The impulse on the object (N s, world), its twist after (m/s, m/s, rad/s) and how it went."""

    impulse: np.ndarray
    twist: np.ndarray
    phases: list = field(default_factory=list)


def routh(mass: float, inertia: float, r, n, u, striker_mass: float, mu: float, e: float) -> Impact:
    """Routh's impact of a point striker on an object at rest.

    ``r`` contact point from the centre of mass (m, world), ``n`` unit normal into the object,
    ``u`` striker velocity (m/s, world), ``striker_mass`` kg (inf allowed), ``mu`` striker-object
    friction, ``e`` Poisson's restitution.
    """
    r, n, u = (np.asarray(q, float) for q in (r, n, u))
    t = np.array([-n[1], n[0]])
    rp = np.array([-r[1], r[0]])  # z x r: the contact point's velocity per unit spin
    inv_m = (0.0 if math.isinf(striker_mass) else 1.0 / striker_mass) + 1.0 / mass
    E = np.column_stack([n, t])
    K = E.T @ (inv_m * np.eye(2) + np.outer(rp, rp) / inertia) @ E  # contact-space inverse mass
    c = E.T @ u  # striker over object at the contact
    if not c[0] > 0:
        raise ValueError("the striker does not approach the object")
    P = np.zeros(2)
    total_n = math.inf  # the total normal impulse, known once compression ends (Poisson)
    phases = []
    for _ in range(8):
        if abs(c[1]) > 1e-12 * abs(u @ n):  # slipping: the impulse on the cone edge the slip points to
            slip = math.copysign(1.0, c[1])
        elif abs(K[0, 1]) <= mu * K[1, 1]:  # stuck, and the sticking line lies inside the cone
            slip = 0.0
        else:  # stuck, but the sticking line is outside the cone: slip reverses
            slip = -math.copysign(1.0, K[0, 1])
        d = np.array([1.0, -K[0, 1] / K[1, 1]]) if slip == 0.0 else np.array([1.0, slip * mu])
        rate = -K @ d  # dc per unit of normal impulse
        events = {"end": total_n - P[0]}
        if math.isinf(total_n) and rate[0] < 0:
            events["compressed"] = -c[0] / rate[0]
        if slip and abs(c[1]) > 0 and rate[1] * slip < 0:
            events["stuck"] = -c[1] / rate[1]
        what = min(events, key=events.get)
        dn = max(0.0, events[what])
        P, c = P + dn * d, c + dn * rate
        phases.append("stick" if slip == 0.0 else "slip")
        if what == "end":
            break
        if what == "compressed":
            total_n, c[0] = (1 + e) * P[0], 0.0
        else:
            c[1] = 0.0
    impulse = E @ P
    twist = np.array([impulse[0] / mass, impulse[1] / mass, float(rp @ impulse) / inertia])
    return Impact(impulse, twist, phases)


# --------------------------------------------------------------------------- an experiment
@dataclass(frozen=True)
class Settings:
    """How the experiment is recorded (units as in taptraj synth's settings)."""

    trials: int = 20
    rate_hz: float = 500.0
    noise_position: float = 1e-4
    noise_theta: float = math.radians(0.1)
    mu_scatter: float = 0.03
    speed: tuple = (0.2, 0.45)
    max_incidence: float = math.radians(60.0)
    before: float = 0.02
    tail: float = 0.05


def truth_params(name: str, values: dict | None = None) -> dict[str, float]:
    """The truth's parameters: ``values`` over the defaults (unknown names are errors)."""
    if name not in TRUTHS:
        raise ValueError(f"unknown truth {name!r}; known: {', '.join(TRUTHS)}")
    defaults = TRUTHS[name][1]
    unknown = set(values or {}) - set(defaults)
    if unknown:
        raise ValueError(f"{name}: unknown parameter(s) {sorted(unknown)}")
    return {k: float((values or {}).get(k, v)) for k, v in defaults.items()}


def write_experiment(folder: Path, blocks: dict, truths: list[tuple[str, dict]], settings: Settings,
                     seed: int = 0, progress=None) -> dict:
    """Write ``settings.trials`` tapped trials of the truth into ``folder`` (created, must be empty);
    returns the truth (also in ``truth.json``)."""
    truths = [(n, truth_params(n, v)) for n, v in truths]
    tv = {n: v for n, v in truths}

    def get(name, param, absent):  # the truth's parameter, or the value that leaves the world nominal
        return tv.get(name, {}).get(param, absent)

    obj, surf, stk = blocks["object"], blocks["surface"], blocks["striker"]
    if stk.get("shape", "point") != "point":
        raise ValueError("striker.shape: the independent generator strikes with a point")
    mu0 = float(surf["mu"])
    body = body_of(obj, (get("com_offset", "dx", 0.0), get("com_offset", "dy", 0.0)),
                   get("pressure_distribution", "rim", 0.0))
    nominal = body_of(obj)
    m_file = float(stk["mass"])
    m_true = m_file * get("striker_mass", "ratio", 1.0)
    mu_s = get("impact_friction", "mu", float(stk.get("mu", 0.0)))
    e_true = get("impact_restitution", "restitution", float(stk.get("restitution", 0.0)))
    latency, scale = get("camera_latency", "latency", 0.0), get("camera_scale", "scale", 0.0)
    rng = np.random.default_rng(seed)
    if folder.exists() and any(folder.iterdir()):
        raise ValueError(f"{folder}: not empty")
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    dt = 1.0 / settings.rate_hz
    for k in range(settings.trials):
        mu = mu0 * get("support_friction", "mu_ratio", 1.0) * math.exp(settings.mu_scatter * rng.standard_normal())
        table = Table(mu, get("torque_scale", "scale", 1.0), get("velocity_friction", "beta", 0.0),
                      get("anisotropic_friction", "eps_c", 0.0), get("anisotropic_friction", "eps_s", 0.0),
                      get("table_tilt", "slope_x", 0.0), get("table_tilt", "slope_y", 0.0),
                      get("friction_patch", "mu_ratio", 1.0), get("friction_patch", "edge_x", 0.0))
        rest = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-math.pi, math.pi)])
        point, n_body = body.footprint.boundary(rng.uniform(0.0, 1.0) if body.footprint.is_disk else
                                                (rng.integers(len(body.footprint.vertices)) + rng.uniform(0.1, 0.9))
                                                / len(body.footprint.vertices))
        c, s = math.cos(rest[2]), math.sin(rest[2])
        Rm = np.array([[c, -s], [s, c]])
        n_world = Rm @ n_body
        beta = rng.uniform(-settings.max_incidence, settings.max_incidence)
        h = np.array([[math.cos(beta), -math.sin(beta)], [math.sin(beta), math.cos(beta)]]) @ n_world
        # the striker speed that gives the aimed COM speed under the file's (nominal) impact
        unit = routh(nominal.mass, nominal.inertia, Rm @ (point - nominal.com), n_world, h, m_file,
                     float(stk.get("mu", 0.0)), float(stk.get("restitution", 0.0)))
        speed = rng.uniform(*settings.speed) / float(np.hypot(*unit.twist[:2]))
        u = speed * h
        imp = routh(body.mass, body.inertia, Rm @ (point - body.com), n_world, u, m_true, mu_s, e_true)
        com0 = rest[:2] + Rm @ body.com
        sl = slide(body, table, com0, rest[2], imp.twist[:2], imp.twist[2])
        t_tap = settings.before + rng.uniform(0, dt)
        t = np.arange(int(math.ceil((t_tap + sl.stop + latency + settings.tail) / dt))) * dt
        true_t = t - latency
        pose = np.tile(rest, (len(t), 1))
        after = true_t >= t_tap
        pose[after] = sl.poses(true_t[after] - t_tap)
        pose[:, :2] *= 1.0 + scale
        noise = [settings.noise_position, settings.noise_position, settings.noise_theta]
        pose += rng.standard_normal(pose.shape) * noise
        tid = f"trial_{k:03d}"
        lines = ["t,x,y,theta"] + [f"{a:.6f},{p[0]:.7f},{p[1]:.7f},{p[2]:.7f}" for a, p in zip(t, pose)]
        (folder / f"{tid}.csv").write_text("\n".join(lines) + "\n")
        rows.append({"id": tid, "file": f"{tid}.csv", "tap": {
            "point": [float(q) for q in point], "normal": [float(q) for q in n_body],
            "striker_velocity": [float(q) for q in u], "time": float(t_tap)}})
        if progress is not None:
            progress()
    doc = {"name": folder.name, "description": "withheld experiment (bench/independent_experiments.py)",
           "object": obj, "surface": surf, "striker": stk, "rate_hz": settings.rate_hz, "trials": rows}
    (folder / "experiment.yaml").write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    truth = {"engine": "independent", "effects": [{"name": n, "params": v, "stage": TRUTHS[n][0],
                                                   "in_catalogue": n in IN_CATALOGUE} for n, v in truths],
             "settings": {k: (list(v) if isinstance(v, tuple) else v) for k, v in settings.__dict__.items()},
             "seed": seed}
    (folder / "truth.json").write_text(json.dumps(truth, indent=2) + "\n")
    return truth


def _truth_arg(text: str) -> tuple[str, dict]:
    name, _, rest = text.partition(":")
    values = {}
    for item in filter(None, rest.split(",")):
        k, _, v = item.partition("=")
        values[k.strip()] = float(v)
    return name.strip(), values


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--problem", required=True, type=Path)
    ap.add_argument("--effect", action="append", default=[], type=_truth_arg, metavar="NAME[:k=v,...]")
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--noise-position", type=float, default=1e-4)
    ap.add_argument("--noise-theta", type=float, default=math.radians(0.1))
    ap.add_argument("--speed", type=float, nargs=2, default=(0.2, 0.45))
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    blocks = yaml.safe_load(a.problem.read_text())
    st = Settings(trials=a.trials, rate_hz=a.rate, noise_position=a.noise_position, noise_theta=a.noise_theta,
                  speed=tuple(a.speed))
    truth = write_experiment(a.out, blocks, a.effect, st, a.seed)
    print(f"wrote {a.out}: {a.trials} trials, truth {truth['effects'] or 'none'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
