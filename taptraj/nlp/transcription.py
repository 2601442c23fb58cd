"""Direct collocation of N taps and their slides as one CasADi Opti problem, solved by IPOPT.

Notation (k = 0 .. N-1 the tap index; world frame, SI; rho the gyration radius, M the mass, I the
inertia about the centre of mass):

* ``q_k`` (3,) the footprint-centre pose before tap k; ``q_0`` is the *start* parameter and
  ``q_1 .. q_N`` are variables (lifted: each slide starts where the previous one rests, by an
  equality). Lifting the poses and every slide's states keeps the Jacobian and Hessian sparse:
  without it the heading chain couples every tap with every later one.
* **Contact.** A disk is struck at world angle ``c_k`` of its rim (contact ``centre + R (cos c,
  sin c)``, inward normal ``-(cos c, sin c)``); a polygon on edge ``j_k`` at fraction ``c_k`` in
  [0.02, 0.98] from its first vertex (normal the edge's inward normal, rotated with ``q_k``).
  The struck edge is a discrete choice and is **taken from the warm start** (a transcription is
  built per edge sequence; :class:`~taptraj.nlp.planner.NlpPlanner` caches them); vertices and a
  flat face on a vertex are not modelled.
* **Impact.** The impulse ``P_k`` (2,) is a variable in the striker's friction cone,
  ``mu_s P_n -+ P_t >= 0`` (linear, :func:`~taptraj.model.friction_cone.friction_cone_slacks`, with
  ``mu_s`` shrunk by 1e-5 so that the inverse impact's strict test accepts it). The twist just
  after the impact is ``v0 = P / M``, ``omega0 = (r x P) / I``
  (:func:`~taptraj.model.impulse.impulse_twist`; the object is at rest before every tap). The
  striker velocity that produces ``P`` is :func:`~taptraj.model.impact.striker_velocity_for_impulse`
  (Poisson restitution, contact stuck from the end of compression: exact for disks), and its
  squared speed lies in the device's range. The command itself (device pose and speed) is
  recovered after the solve by the inverse impact
  (:func:`~taptraj.inverse.command.command_for_twist`).
* **Slides.** Each slide is collocated in u = ln(s0/s) (:mod:`taptraj.nlp.mesh`) with the forward
  model's rates :func:`~taptraj.model.slide_rates.rate_in_u` and closed by its
  :func:`~taptraj.model.slide_rates.frozen_tail` — the same functions the simulator integrates, on
  CasADi symbols. Since every law the NLP takes is homogeneous, the state is collocated *per unit
  s0^2*: ``z = (xi, eta, Theta, n)`` with the centre-of-mass displacement ``s0^2 (xi, eta)``, the
  heading ``theta_k + s0^2 Theta`` and ``n`` the unit twist direction; ``s0`` (speed norm
  ``sqrt(|v0|^2 + (rho omega0)^2)``) is a variable with ``s0^2`` equal to the twist's, and
  ``n(0) = (v0, rho omega0) / s0``. Displacements are then O(1 / (mu g)) whatever the tap's size,
  and the full planar motion (x, y, theta) is collocated, so a square's sideways drift is in
  the model.
* **Goal, margins, objective**: the problem's side, stated on these expressions by
  :class:`~taptraj.nlp.statement.TapSequenceStatement` (see there).
* **Scaling.** Every constraint is written in units where IPOPT's absolute tolerances are
  relative ones: impulses over a one-object-size tap's impulse, the twist's norm over ``s0^2``,
  speeds over the device's, the goal over the tolerance, poses over the object's size.
* **Parameters** (Opti parameters: a re-solve with new values reuses the built NLP): start,
  goal, tolerance, mu, torque scale, striker friction, speed range and the error model (and,
  for axisymmetric objects, the cone's half-width S computed from them).
* **Warm starts.** A solution's own warm start restores its primal and dual values
  (:meth:`TapSequenceNLP.solve`); :meth:`TapSequenceNLP.shifted` moves a solution's values, the
  multipliers included, to the NLP with k fewer taps (closed loop after k taps were executed):
  every constraint is recorded in a named group per tap, and group (tap j, name) of the shorter
  NLP takes the multipliers of (tap j + k, name) of the longer one (zero where it has none).

IPOPT: exact Hessian by default (``hessian="limited-memory"`` is the quasi-Newton option), the
MX graph expanded to SX (``expand``) when the collocated rates are small (:data:`EXPAND_OPS`: a
disk's closed form); a polygon's rates (its limit surface in closed form, or hundreds of support
points) stay one SX Function called from MX, with its derivatives generated once instead of
once per node and tap (the pentagon's 2-tap NLP: 24 s of CPU to build expanded, 2 s not; its
iterations cost about the same). ``jit=True`` instead compiles the collocated rates (one
C function and its derivatives, a few seconds once; needs gcc) and keeps the rest as MX (compiling
the whole expanded NLP costs minutes and gains nothing). Each slide is one mapped call of the rates and
one matrix equality ``rates diag(h) = [z0, Z] D`` (a small graph either way).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from taptraj import deadline
from taptraj.errors import TaptrajError
from taptraj.geometry import rotate, rotation
from taptraj.inverse.command import command_for_twist
from taptraj.model.device import TappingDevice
from taptraj.model.friction_cone import friction_cone_slacks
from taptraj.model.impulse import (contact_inverse_mass_nt, impulse_contact_components, impulse_twist,
    striker_velocity_for_impulse)
from taptraj.model.shapes import Disk
from taptraj.model.slider import Slider, ValueCache
from taptraj.model.slide_rates import frozen_tail, rate_in_u
from taptraj.nlp.ipopt import (IPOPT_CPU_SECONDS, IPOPT_WALL_SECONDS, WARM_IPOPT, IpoptProgress,
    shifted_ipopt_options)
from taptraj.nlp.mesh import LogSpeedMesh
from taptraj.nlp.newton import KktNewton
from taptraj.nlp.problem import ParameterValues, numeric_models
from taptraj.nlp.statement import INSET, TapSequenceStatement
from taptraj.nlp.result import IPOPT_STATUS, NlpSolution, NlpStatus, NlpTap, TapMargin
from taptraj.problem import GoalError, NlpObjective

#: fraction of a polygon edge kept clear of its vertices
EDGE_INSET = 0.02
#: the collocated rates' SX operations up to which the NLP is expanded to SX (a disk: 331; the
#: square's closed-form limit surface 5.6e3, the pentagon's 960 support points 2.2e4: those not)
EXPAND_OPS = 2000
# |x| is smoothed as sqrt(x^2 + e^2) with e = 1e-4 of the object's size for lengths and 1e-3 of
# the heading tolerance for angles: finite curvature (IPOPT diverges on e -> 0), negligible bias


@dataclass
class _TapVars:
    c: ca.MX
    P: ca.MX
    s0: ca.MX
    Z: ca.MX
    q_next: ca.MX


@dataclass(eq=False)
class WarmStart:
    """Primal (and optionally dual) values to start IPOPT from.

    ``taps`` one dict per tap with ``c`` (contact parameter), ``P`` (2,), ``s0``, ``Z`` (6, nodes - 1)
    and ``q_next`` (3,); ``edges`` the struck polygon edges (None for a disk). A solution's own
    warm start (and one made by :meth:`TapSequenceNLP.shifted`) also carries the full primal
    vector ``x`` and the multipliers ``lam_g``, ``lam_x`` of the NLP ``owner`` it is for (used
    only by that NLP); ``factors`` memoises the KKT matrix's factors at that point for Newton's
    re-solves from it (:meth:`~taptraj.nlp.newton.KktNewton.solve`).
    """

    taps: list[dict]
    edges: tuple[int, ...] | None = None
    x: np.ndarray | None = None
    lam_g: np.ndarray | None = None
    lam_x: np.ndarray | None = None
    owner: object = None
    shifted: bool = False
    factors: dict = field(default_factory=dict, repr=False)


class TapSequenceNLP:
    """The collocated N-tap problem for one slider and device, built once, solved many times.

    Parameters
    ----------
    slider : Slider
        Its body and friction law (mu and torque scale are parameters, set per solve).
    device : TappingDevice
        Its striker's mass and restitution are fixed here; friction and speed range are parameters.
    n_taps : int
    mesh : LogSpeedMesh
    edges : tuple of int, optional
        Polygons: the struck edge of each tap (from the warm start).
    objective : NlpObjective
    robust : bool
        Margins as constraints (axisymmetric objects only).
    hessian : str
        ``exact`` or ``limited-memory``.
    jit : bool
        Compile the collocated rates (one-time cost of seconds; needs gcc).
    max_iter : int
        IPOPT's iteration cap.
    newton : bool, optional
        Answer warm re-solves by Newton's method on the KKT system first (:mod:`taptraj.nlp.newton`);
        default: for the plain NLP, not the robust one. (Newton keeps the old solution's active set
        and checks first-order conditions only: on the robust NLP, whose margins change their
        active set as the start moves, it stayed on a KKT point where IPOPT, in 53 iterations, went
        on to one from which the next re-solve is feasible; ``bench/bench_nlp.py`` measures both.)

    Examples
    --------
    >>> from taptraj.config import load_tap_problem
    >>> from taptraj.nlp import TapSequenceProblem, TapSequenceNLP, split_guess
    >>> slider, device = load_tap_problem("problems/disk_tap.yaml")
    >>> problem = TapSequenceProblem.of(slider, device, [0, 0, 0], [0.01, 0.0, 0.04], (1e-3, 0.01))
    >>> nlp = TapSequenceNLP(slider, device, 1)
    >>> sol = nlp.solve(problem.values(), split_guess(problem, 1, nlp.mesh))
    >>> sol.status.value, len(sol.taps)
    ('solved', 1)
    """

    def __init__(self, slider: Slider, device: TappingDevice, n_taps: int, mesh: LogSpeedMesh | None = None,
                 edges: tuple[int, ...] | None = None, objective: NlpObjective | str = NlpObjective.FEWEST_TAPS,
                 robust: bool = False, hessian: str = "exact", jit: bool = False, max_iter: int = 200,
                 newton: bool | None = None):
        t0 = time.perf_counter()
        if n_taps < 1:
            raise ValueError("n_taps must be >= 1")
        if not slider.friction.homogeneous:
            raise ValueError("the NLP collocates slides per unit s0^2: it needs a homogeneous friction law")
        self.slider, self.device, self.n_taps = slider, device, int(n_taps)
        self.mesh = mesh or LogSpeedMesh()
        self.objective = NlpObjective(objective)
        self.robust = bool(robust)
        self.statement = TapSequenceStatement(self.objective, self.robust)
        fp = slider.body.footprint
        self.disk = isinstance(fp, Disk)
        if not self.disk:
            if edges is None or len(edges) != n_taps:
                raise ValueError("a polygon needs the struck edge of every tap (edges, from the warm start)")
            self.edges = tuple(int(e) for e in edges)
        else:
            self.edges = None
        self.axisymmetric = slider.friction.axisymmetric and not np.any(slider.body.com)
        if self.robust and not self.axisymmetric:
            raise ValueError("robust margins use the reachable cone of an axisymmetric object (this one is not)")
        self._jit = bool(jit)
        self.newton = (not self.robust) if newton is None else bool(newton)
        self._newton: KktNewton | None = None
        deadline.check("building the NLP")  # (building a long one costs seconds; the command's clock counts)
        self._functions()
        #: the NLP is expanded to SX (small rates; see the module docstring)
        self.expand = not self._jit and self.rate.n_nodes() <= EXPAND_OPS
        self._build(hessian, jit, max_iter)
        #: seconds spent building: the transcription, and each IPOPT solver as it is first needed
        #: (creating one derives the NLP's Hessian: most of a build; a closed loop's shorter NLPs
        #: need only the solver for shifted starts)
        self.build_time_s = time.perf_counter() - t0
        self._unreported_build = self.build_time_s  # (reported by the next solve)

    # ----------------------------------------------------------------- the physics, as Functions
    def _functions(self):
        """The forward model's rates and tail on SX symbols, wrapped once as CasADi Functions."""
        body = self.slider.body
        mu, ts = ca.SX.sym("mu"), ca.SX.sym("torque_scale")
        if self.slider.law is None:
            sym = Slider(body, mu, ts, self.slider.g)
        else:
            sym = Slider(body, mu, self.slider.torque_scale, self.slider.g, self.slider.law)
        z, u, th0, s2 = ca.SX.sym("z", 6), ca.SX.sym("u"), ca.SX.sym("theta0"), ca.SX.sym("s0sq")
        y = ca.vertcat(0, 0, th0 + s2 * z[2], z[3], z[4], z[5])  # (rate_in_u reads y[2:6] only)
        full = rate_in_u(u, y, sym, 1.0)
        rate = full[:6]  # per unit s0^2: the law is homogeneous
        self.rate = ca.Function("rate_in_u", [u, z, th0, s2, mu, ts], [rate])
        (dx, dy, dth), dt = frozen_tail(sym, y, math.exp(-self.mesh.horizon))
        self.tail = ca.Function("frozen_tail", [z, th0, s2, mu, ts], [ca.vertcat(dx, dy, dth)])
        # the clock per unit s0 (dt/du at s0 = 1, and the tail's duration): a slide's stop time by quadrature
        self._clock = ca.Function("clock", [u, z, th0, s2, mu, ts], [full[6]]).map(self.mesh.n_nodes - 1)
        self._tail_time = ca.Function("tail_time", [z, th0, s2, mu, ts], [dt])
        if self._jit:  # compile the rates (and, on demand, their derivatives): seconds, once
            self.rate = ca.Function("rate_in_u_jit", self.rate.sx_in(), [self.rate(*self.rate.sx_in())],
                                    {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O2"], "verbose": False}})
        self._rate_map = self.rate.map(self.mesh.n_nodes - 1)
        D, h = self._collocation_operator()
        self._D, self._H = ca.sparsify(ca.DM(D)), ca.diag(ca.DM(h))  # (structurally sparse: a sparse KKT)

    def _slide(self, k, z0, Z, theta0, s2):
        """Collocation equations of one slide; returns the per-s0^2 displacement at rest.

        In matrix form: with ``Zall = [z0, Z]`` (6, nodes), the polynomial slopes at every Radau
        point are ``Zall @ D`` and the rates ``F(u_j, z_j) h_j``, evaluated by one mapped call.
        """
        m = self.mesh
        mu, ts = self.p["mu"], self.p["torque_scale"]
        if self.axisymmetric:  # the law does not see the heading: keep it out of the graph (a sparser Hessian)
            theta0, s2 = 0.0, 0.0
        Zall = ca.horzcat(z0, Z)
        rates = self._rate_map(ca.DM(m.nodes[1:]).T, Z, theta0, s2, mu, ts)
        self.constrain((k, "collocation"), rates @ self._H == Zall @ self._D)
        end = Zall[:, -1]
        return end[:3] + self.tail(end, theta0, s2, mu, ts)

    def _collocation_operator(self):
        """``D`` (nodes, nodes - 1) with ``Zall @ D`` the slopes at the Radau points, and the width
        ``h`` (nodes - 1,) of each point's interval."""
        m = self.mesh
        C = m.derivative_matrix
        D = np.zeros((m.n_nodes, m.n_nodes - 1))
        h = np.zeros(m.n_nodes - 1)
        for i, width in enumerate(m.widths):
            idx = list(m.interval_nodes(i))
            for j in range(1, m.degree + 1):
                col = idx[j] - 1
                h[col] = width
                for r in range(m.degree + 1):
                    D[idx[r], col] = C[r, j]
        return D, h

    # ----------------------------------------------------------------- the problem
    def _var(self, *shape):
        v = self.opti.variable(*shape)
        self._xvars.append(v)
        return v

    def constrain(self, key: tuple, expr) -> None:
        """``opti.subject_to(expr)``, its rows recorded under ``key`` = (tap index or None, name)."""
        n0 = self.opti.ng
        self.opti.subject_to(expr)
        self._groups.setdefault(key, []).extend(range(n0, self.opti.ng))

    def _build(self, hessian: str, jit: bool, max_iter: int):
        sl, dev = self.slider, self.device
        body = sl.body
        M, I, rho = body.mass, body.inertia, sl.rho
        com_b = np.asarray(body.com, float)
        opti = ca.Opti()
        self.opti = opti
        self._xvars: list[ca.MX] = []
        self._groups: dict[tuple, list[int]] = {}
        p = self.p = {
            "start": opti.parameter(3), "goal": opti.parameter(3), "tolerance": opti.parameter(2),
            "mu": opti.parameter(), "torque_scale": opti.parameter(), "striker_mu": opti.parameter(),
            "speed": opti.parameter(2), "errors": opti.parameter(4),
            "objective_weight": opti.parameter(),  # (1; 0 for the feasibility phase: the same solver)
        }
        size = body.footprint.size
        self.length_scale = size  # length scale of the scaled pose equalities (set before impulse_scale)
        pscale = self.impulse_scale()
        vscale = dev.speed_min if dev.speed_min > 0 else min(dev.speed_max, 1.0)  # (of the speed constraints)
        self.speed_scale = vscale
        n_nodes = self.mesh.n_nodes
        self.vars: list[_TapVars] = []
        self.expr: list[dict] = []
        q = p["start"]
        mus = p["striker_mu"] * (1 - INSET)
        for k in range(self.n_taps):
            v = _TapVars(self._var(), self._var(2), self._var(), self._var(6, n_nodes - 1), self._var(3))
            self.vars.append(v)
            R = _rot(q[2])
            if self.disk:
                a = ca.vertcat(ca.cos(v.c), ca.sin(v.c))
                point = q[:2] + body.footprint.radius * a
                normal = -a
            else:
                verts = np.asarray(body.footprint.vertices, float)
                j = self.edges[k]
                va, vb = verts[j], verts[(j + 1) % len(verts)]
                e = vb - va
                n_in = np.array([-e[1], e[0]]) / np.hypot(*e)
                point = q[:2] + R @ ca.DM(va) + (R @ ca.DM(e)) * v.c
                normal = R @ ca.DM(n_in)
                self.constrain((k, "edge"), opti.bounded(EDGE_INSET, v.c, 1 - EDGE_INSET))
            com = q[:2] + R @ ca.DM(com_b)
            r = point - com
            # impact: impulse in the friction cone, twist from the impulse
            if k == 0 or not self.robust:  # (a robust NLP's margin of tap k-1 holds tap k in its cone)
                for j, slack in enumerate(friction_cone_slacks(v.P, normal, mus)):
                    self.constrain((k, f"cone{j}"), slack / pscale >= 0)
            pn, pt = impulse_contact_components(v.P, normal)
            vx, vy, w = impulse_twist(M, I, r, v.P)
            self.constrain((k, "s0"), v.s0 >= 1e-4)
            self.constrain((k, "s0sq"), (vx**2 + vy**2 + (rho * w) ** 2) / v.s0**2 == 1)  # (relative: any size)
            z0 = ca.vertcat(0, 0, 0, vx / v.s0, vy / v.s0, rho * w / v.s0)
            # the device's speed range
            K = contact_inverse_mass_nt(M, I, r, normal, dev.striker.mass)
            un, ut = striker_velocity_for_impulse(K, (pn, pt), dev.striker.restitution)
            V2 = un**2 + ut**2
            lo, hi = p["speed"][0], p["speed"][1]
            V = ca.sqrt(V2)
            self.constrain((k, "speed_max"), V / hi <= 1 - INSET)
            self.constrain((k, "speed_min"), (V - lo * (1 + INSET)) / vscale >= 0)
            # the slide, chained
            s2 = v.s0**2
            disp = s2 * self._slide(k, z0, v.Z, q[2], s2)
            theta_end = q[2] + disp[2]
            com_end = com + disp[:2]
            pose_end = ca.vertcat(com_end - _rot(theta_end) @ ca.DM(com_b), theta_end)
            self.constrain((k, "chain"), (v.q_next - pose_end) / size == 0)
            self.expr.append(dict(pose0=q, point=point, normal=normal, twist=ca.vertcat(vx, vy, w), V2=V2,
                                  P=v.P, rest=v.q_next, approach=ca.vertcat(un, ut)))
            q = v.q_next
        self.final = q
        stated = self.statement.state(self)
        self.miss, self.steps, self.margin_expr, self.cone_slope = (stated.miss, stated.steps, stated.margins,
                                                                    stated.cone_slope)
        opti.minimize(p["objective_weight"] * stated.objective)
        # solved through nlpsol on our own stacking of the variables and parameters (every one of
        # them, used or not: opti.x and opti.p hold only those the problem mentions)
        self._x = ca.vertcat(*[ca.vec(v) for v in self._xvars])
        self._p = ca.vertcat(*[ca.vec(v) for v in self.p.values()])
        self._bounds = ca.Function("bounds", [self._p], [opti.lbg, opti.ubg])
        self._nlp = {"x": self._x, "p": self._p, "f": opti.f, "g": opti.g}
        opts = {"expand": self.expand, "print_time": False, "error_on_fail": False,
                "ipopt": {"print_level": 0, "sb": "yes", "max_iter": int(max_iter), "tol": 1e-10,
                          "bound_relax_factor": 1e-10,
                          "acceptable_tol": 1e-8, "acceptable_constr_viol_tol": 1e-9,
                          "hessian_approximation": hessian,
                          # IPOPT does not look at the command's clock (taptraj.deadline): each solve
                          # is capped instead, and solve() checks the clock before it starts one
                          "max_cpu_time": IPOPT_CPU_SECONDS, "max_wall_time": IPOPT_WALL_SECONDS}}
        self._opts = opts
        self._solvers: dict[tuple, ca.Function] = {}
        self._ipopt_of: dict = {}  # (each solver's IPOPT options)
        self._warm_ipopt = dict(WARM_IPOPT)
        self._shifted_ipopt = shifted_ipopt_options(self.robust, self.n_taps)
        outs = {"final": self.final}
        if self.cone_slope is not None:
            outs["cone_slope"] = self.cone_slope
        for k, ex in enumerate(self.expr):
            outs.update({f"{name}{k}": val for name, val in ex.items()})
        for k, mk in enumerate(self.margin_expr):
            outs.update({f"margin_{name}{k}": val for name, val in mk.items()})
        # (one output vector, sliced per name: one conversion instead of one per output)
        cuts = np.cumsum([0] + [int(v.numel()) for v in outs.values()])
        self._slices_out = {name: slice(int(a), int(b)) for name, a, b in zip(outs, cuts[:-1], cuts[1:])}
        self._extract = ca.Function("extract", [self._x, self._p], [ca.vertcat(*[ca.vec(v) for v in outs.values()])])

    def impulse_scale(self) -> float:
        """An impulse (N s) of the size of a tap that slides the object one footprint size."""
        sl = self.slider
        return sl.body.mass * math.sqrt(2 * sl.mu * sl.g * self.length_scale)

    # ----------------------------------------------------------------- solving
    @property
    def size(self) -> tuple[int, int]:
        """(variables, constraints) of the NLP."""
        return self._x.numel(), self.opti.ng

    def set_ipopt_options(self, cold: dict | None = None, warm: dict | None = None) -> None:
        """Change IPOPT's options: ``cold`` for every solve, ``warm`` (replacing
        :data:`~taptraj.nlp.ipopt.WARM_IPOPT`) for starts from a solution of this NLP. The solvers are re-created
        on their next use (for benchmarks of IPOPT's settings)."""
        self._opts["ipopt"].update(cold or {})
        if warm is not None:
            self._warm_ipopt = dict(warm)
        self._solvers.clear()
        self._ipopt_of.clear()

    def solver_stats(self, warm: bool = False) -> dict:
        """CasADi's statistics of the last solve by the cold (or warm) solver: IPOPT's return
        status and iterations, and the wall and CPU time of each NLP function
        (``t_wall_nlp_hess_l``, ``t_proc_nlp_jac_g``, ...; s)."""
        solver = self._solvers.get(warm)
        return dict(solver.stats()) if solver is not None else {}

    def _solver(self, warm, max_iter: int | None = None) -> ca.Function:
        """IPOPT on the declared problem; a warm start (``True``: from this NLP's own solution;
        ``"shifted"``: from a longer one's, :meth:`shifted`) keeps the barrier small and the iterate
        put; ``max_iter`` a lower iteration cap (a probe's)."""
        key = warm if max_iter is None else (warm, int(max_iter))
        if key not in self._solvers:
            opts = {**self._opts, "ipopt": dict(self._opts["ipopt"])}
            if warm == "shifted":
                opts["ipopt"].update(self._shifted_ipopt)
            elif warm:
                opts["ipopt"].update(self._warm_ipopt)
            if max_iter is not None:
                opts["ipopt"]["max_iter"] = min(int(max_iter), int(opts["ipopt"]["max_iter"]))
            # (one solver per set of IPOPT's options: the plain NLP's shifted and own starts share
            # one; creating a solver derives the NLP's Hessian again, most of a build)
            same = repr(sorted(opts["ipopt"].items()))
            for other, solver in list(self._solvers.items()):
                if repr(sorted(self._ipopt_of[other].items())) == same:
                    self._solvers[key] = solver
                    break
            else:
                t0 = time.perf_counter()
                self._solvers[key] = ca.nlpsol("taps", "ipopt", self._nlp, opts)
                dt = time.perf_counter() - t0
                self.build_time_s += dt
                self._unreported_build += dt
            self._ipopt_of[key] = opts["ipopt"]
        return self._solvers[key]

    def prepare_shifted(self) -> None:
        """Build now what a re-solve from a shifted start needs (IPOPT's solver for it; for Newton's
        re-solve, the KKT functions), instead of in that re-solve; the build is then not reported
        again by a solve."""
        self._solver("shifted")
        if self.newton:
            self._kkt()
        self._unreported_build = 0.0

    def parameter_vector(self, values: ParameterValues, objective_weight: float = 1.0) -> np.ndarray:
        """The NLP's parameters for ``values`` (the objective weighted by ``objective_weight``: 0
        leaves the constraints alone, the feasibility phase)."""
        vec = values.vector()
        vec["objective_weight"] = float(objective_weight)
        if "cone_slope" in self.p:
            vec["cone_slope"] = cone_half_width(*numeric_models(self.slider, self.device, values))
        return np.concatenate([np.ravel(np.asarray(vec[name], float)) for name in self.p])

    def shifted(self, warm: WarmStart, k: int = 1) -> WarmStart:
        """A solution's warm start (``warm``, of this transcription with ``k`` more taps) with its
        first ``k`` taps dropped, for this NLP: the primal values of the taps that remain and the
        multipliers of every constraint group they share (zero for the rest). For closed loop:
        after k taps were executed, the rest re-solved from where the object really is.
        """
        old = warm.owner
        if (not isinstance(old, TapSequenceNLP) or warm.x is None or warm.lam_g is None
                or old.n_taps != self.n_taps + k or old.mesh != self.mesh or old.disk != self.disk):
            raise ValueError(f"cannot shift this warm start by {k} tap(s) onto a {self.n_taps}-tap NLP (it needs a "
                             f"solution of the same kind of NLP with {self.n_taps + k} taps)")
        if self.edges is not None and tuple(warm.edges[k:]) != self.edges:
            raise ValueError(f"warm start strikes edges {warm.edges[k:]}, this NLP {self.edges}")
        per, _ = self._slices()
        x = np.asarray(warm.x, float)[k * per:].copy()
        lam_g = np.zeros(self.opti.ng)
        for (j, name), rows in self._groups.items():
            src = old._groups.get((None if j is None else j + k, name))
            if src is not None and len(src) == len(rows):
                lam_g[rows] = warm.lam_g[src]
        return WarmStart([dict(t) for t in warm.taps[k:]], None if warm.edges is None else tuple(warm.edges[k:]),
                         x=x, lam_g=lam_g, lam_x=np.zeros(len(x)), owner=self, shifted=True)

    def moved(self, warm: WarmStart, pose_from, pose_to) -> WarmStart:
        """``warm`` (this NLP's own or shifted start) carried by the rigid motion of the plane that
        takes the pose ``pose_from`` (where its first tap starts) to ``pose_to`` (3,; world frame):
        every rest pose moved, the impulses, slide displacements and twist directions turned with
        it (a disk's contact angle too; a polygon's edge fraction is in the body). On a uniform
        table the physics does not change under a rigid motion, so the moved plan's collocation,
        cones, speeds and margins hold exactly from the measured start and only the goal is
        missed, by the motion; the multipliers are kept. A closed loop's re-solve starts from it
        instead of a plan whose first slide starts off the measured pose."""
        if warm.x is None or warm.owner is not self:
            raise ValueError("moved() takes this NLP's own or shifted warm start")
        a, b = np.asarray(pose_from, float), np.asarray(pose_to, float)
        dth = float(b[2] - a[2])
        R = rotation(dth)
        per, n_z = self._slices()
        x = np.asarray(warm.x, float).copy()
        for k in range(self.n_taps):
            t = x[k * per:(k + 1) * per]  # (a view: edited in place)
            if self.disk:
                t[0] += dth
            t[1:3] = R @ t[1:3]
            Z = t[4:4 + n_z].reshape((6, -1), order="F")
            Z[0:2], Z[3:5] = R @ Z[0:2], R @ Z[3:5]
            t[4:4 + n_z] = Z.ravel(order="F")
            q = t[4 + n_z:]
            q[:2] = b[:2] + R @ (q[:2] - a[:2])
            q[2] += dth
        taps = [self._raw(x, k) for k in range(self.n_taps)]
        return WarmStart(taps, warm.edges, x=x, lam_g=warm.lam_g, lam_x=warm.lam_x, owner=self, shifted=warm.shifted)

    def initial_vector(self, warm: WarmStart) -> np.ndarray:
        """The primal start ``x0`` for opti.x from a warm start's per-tap values."""
        if warm.x is not None and warm.owner is self:
            return warm.x
        if len(warm.taps) < self.n_taps:
            raise ValueError(f"warm start has {len(warm.taps)} taps, the NLP {self.n_taps}")
        if self.edges is not None and warm.edges is not None and tuple(warm.edges[: self.n_taps]) != self.edges:
            raise ValueError(f"warm start strikes edges {warm.edges}, this NLP {self.edges}")
        parts = []
        for t in warm.taps[: self.n_taps]:
            parts += [[t["c"]], np.ravel(t["P"]), [t["s0"]], np.asarray(t["Z"], float).ravel(order="F"),
                      np.ravel(t["q_next"])]
        return np.concatenate([np.asarray(q, float) for q in parts])

    def solve(self, values: ParameterValues, warm: WarmStart, callback=None, max_iter: int | None = None) -> NlpSolution:
        """Solve for ``values`` from ``warm``; never raises for a failed solve (see the status).

        A warm start produced by this same NLP (``solution.warm``, or :meth:`shifted`) also
        restores the multipliers: the re-solve is first Newton's method on the KKT system with
        that solution's active set (:mod:`taptraj.nlp.newton`; ``newton=False`` skips it), and
        IPOPT, started with a small barrier, only if that does not reach a KKT point.
        ``callback(iteration, objective, inf_pr)`` is called at every IPOPT iteration (for live
        progress; it always runs IPOPT); ``max_iter`` caps this solve's IPOPT iterations below the
        NLP's own cap (a probe: a tap count tried only to find out cheaply whether it solves);
        IPOPT's own per-iteration record (objective, primal and
        dual infeasibility) is in ``solution.progress``. Only the first tap's command is
        recovered here; the others on first use (:attr:`~taptraj.nlp.result.NlpTap.command`).
        """
        deadline.check("the NLP")
        t0 = time.perf_counter()
        pvec = self.parameter_vector(values)
        lbg, ubg = (np.array(b).ravel() for b in self._bounds(pvec))
        x0 = self.initial_vector(warm)
        same = warm.owner is self and warm.lam_g is not None
        base = dict(n_taps=self.n_taps, build_time_s=self._unreported_build, robust=self.robust, values=values)
        if same and self.newton and callback is None:
            kkt = self._kkt()
            t1, c1 = time.perf_counter(), time.process_time()
            res = kkt.solve(x0, warm.lam_g, pvec, lbg, ubg, factors=warm.factors)
            if res is not None:
                built, self._unreported_build = self._unreported_build, 0.0
                return self._solution(res.x, res.lam_g, np.zeros(len(res.x)), res.f, pvec, values, t0,
                                      dict(base, build_time_s=built, iterations=res.steps, ipopt_time_s=time.perf_counter() - t1,
                                           ipopt_cpu_time_s=time.process_time() - c1, progress=(), solver="newton"),
                                      "not_run", f"re-solved with {self.n_taps} tap(s) in {res.steps} Newton steps")
        args = dict(x0=x0, p=pvec, lbg=lbg, ubg=ubg)
        if same:
            args.update(lam_g0=warm.lam_g, lam_x0=warm.lam_x)
        key = ("shifted" if warm.shifted else True) if same else False
        solver = self._solver(key, max_iter) if callback is None else self._live_solver(callback, lbg, ubg)
        base["build_time_s"], self._unreported_build = self._unreported_build, 0.0
        t1, c1 = time.perf_counter(), time.process_time()
        res = solver(**args)
        ipopt_time_s, ipopt_cpu = time.perf_counter() - t1, time.process_time() - c1
        stats = solver.stats()
        ipopt_status = str(stats.get("return_status", "unknown"))
        status = IPOPT_STATUS.get(ipopt_status, NlpStatus.FAILED)
        iters = int(stats.get("iter_count", -1))
        hist = stats.get("iterations", {})
        progress = tuple(zip(*(hist.get(k, []) for k in ("obj", "inf_pr", "inf_du")))) if hist else ()
        base.update(iterations=iters, ipopt_time_s=ipopt_time_s, ipopt_cpu_time_s=ipopt_cpu, progress=progress)
        if status is not NlpStatus.SOLVED:
            return NlpSolution(status, ipopt_status, self._failure(status, ipopt_status, iters), taps=(),
                               final_pose=None, goal_error=None, objective=math.nan,
                               solve_time_s=time.perf_counter() - t0, **base)
        return self._solution(np.array(res["x"]).ravel(), np.array(res["lam_g"]).ravel(),
                              np.array(res["lam_x"]).ravel(), float(res["f"]), pvec, values, t0, base, ipopt_status,
                              f"solved with {self.n_taps} tap(s) in {iters} IPOPT iterations")

    def feasibility(self, values: ParameterValues, warm: WarmStart) -> tuple[NlpStatus, WarmStart | None, int, float]:
        """The feasibility phase: IPOPT on this NLP's constraints alone (objective 0), from
        ``warm``'s primal values. Returns its status (INFEASIBLE: the constraints are locally
        infeasible, IPOPT's certificate; SOLVED: a feasible point, returned as a primal warm start
        for this NLP; else it stopped at its cap), its iterations and CPU time (s). For a solve
        that stopped at its cap: the cap alone proves nothing about the tap count."""
        deadline.check("the NLP's feasibility phase")
        solver = self._solver(False)  # (the objective's weight 0: IPOPT's cold solver, not a second one)
        pvec = self.parameter_vector(values, objective_weight=0.0)
        lbg, ubg = (np.array(b).ravel() for b in self._bounds(pvec))
        c0 = time.process_time()
        res = solver(x0=self.initial_vector(warm), p=pvec, lbg=lbg, ubg=ubg)
        cpu = time.process_time() - c0
        stats = solver.stats()
        status = IPOPT_STATUS.get(str(stats.get("return_status", "unknown")), NlpStatus.FAILED)
        iters = int(stats.get("iter_count", -1))
        if status is not NlpStatus.SOLVED:
            return status, None, iters, cpu
        x = np.array(res["x"]).ravel()
        return status, WarmStart([self._raw(x, k) for k in range(self.n_taps)], self.edges, x=x, owner=self), iters, cpu

    def _solution(self, x, lam_g, lam_x, f, pvec, values, t0, base: dict, ipopt_status: str,
                  message: str) -> NlpSolution:
        """The solved NLP at ``x`` (its first tap's command recovered: failing that, FAILED)."""
        flat = np.asarray(self._extract(x, pvec), float).ravel()
        val = {name: flat[cut] for name, cut in self._slices_out.items()}
        taps = self._taps(val, values, x, pvec)
        try:
            taps[0].command
        except TaptrajError as e:
            return NlpSolution(NlpStatus.FAILED, ipopt_status, f"the NLP's {self.n_taps}-tap solution cannot be "
                               f"commanded: {e}", taps=(), final_pose=None, goal_error=None, objective=math.nan,
                               solve_time_s=time.perf_counter() - t0, **base)
        warm_out = WarmStart([self._raw(x, k) for k in range(self.n_taps)], self.edges, x=x, lam_g=lam_g,
                             lam_x=lam_x, owner=self)
        final = val["final"]
        return NlpSolution(NlpStatus.SOLVED, ipopt_status, message, taps=taps, final_pose=final,
                           goal_error=GoalError.between(final, values.goal), objective=f, warm=warm_out,
                           solve_time_s=time.perf_counter() - t0, **base)

    def _kkt(self) -> KktNewton:
        """Newton's method on this NLP's KKT system (built on first use)."""
        if self._newton is None:
            t0 = time.perf_counter()
            self._newton = KktNewton(self._nlp, expand=self.expand)
            dt = time.perf_counter() - t0  # (a build, as a solver's: reported by the next solve)
            self.build_time_s += dt
            self._unreported_build += dt
        return self._newton

    def _live_solver(self, callback, lbg, ubg):
        """A solver whose IPOPT iterations call ``callback(iteration, objective, inf_pr)``."""
        cb = IpoptProgress(self._x.numel(), self.opti.ng, callback, lbg, ubg)
        opts = {**self._opts, "iteration_callback": cb}
        solver = ca.nlpsol("taps_live", "ipopt", self._nlp, opts)
        solver._keep = cb  # (the callback must outlive the call)
        return solver

    def _failure(self, status: NlpStatus, ipopt_status: str, iters: int) -> str:
        what = {NlpStatus.INFEASIBLE: "found no feasible", NlpStatus.ITERATION_LIMIT: "stopped before finding a",
                NlpStatus.FAILED: "failed to find a"}[status]
        return f"NLP {what} {self.n_taps}-tap plan (IPOPT: {ipopt_status} after {iters} iterations)"

    def _slices(self):
        """(variables per tap, variables of one slide's states) in our stacking of the variables."""
        n_z = 6 * (self.mesh.n_nodes - 1)
        per = 1 + 2 + 1 + n_z + 3
        return per, n_z

    def _raw(self, x: np.ndarray, k: int) -> dict:
        per, n_z = self._slices()
        t = x[k * per:(k + 1) * per]
        return {"c": float(t[0]), "P": t[1:3].copy(), "s0": float(t[3]),
                "Z": t[4:4 + n_z].reshape((6, -1), order="F"), "q_next": t[4 + n_z:].copy()}

    def _path(self, pose0: np.ndarray, raw: dict, rest: np.ndarray) -> np.ndarray:
        """Collocated footprint poses of one slide: the start, every node, the rest pose."""
        c = np.asarray(self.slider.body.com, float)
        s2 = raw["s0"] ** 2
        th = pose0[2] + s2 * raw["Z"][2]
        com = pose0[:2] + rotation(pose0[2]) @ c
        ox, oy = rotate(np.cos(th), np.sin(th), c[0], c[1])  # the COM offset turned to each node's heading
        x, y = com[0] + s2 * raw["Z"][0] - ox, com[1] + s2 * raw["Z"][1] - oy
        return np.vstack([pose0, np.column_stack([x, y, th]), rest])

    def _taps(self, val: dict, values: ParameterValues, x: np.ndarray, pvec: np.ndarray) -> tuple[NlpTap, ...]:
        slider, device = numeric_models(self.slider, self.device, values)
        mu, ts = float(values.mu), float(values.torque_scale)
        out = []
        for k in range(self.n_taps):
            pose0, twist = val[f"pose0{k}"], val[f"twist{k}"]
            raw = self._raw(x, k)
            th0, s2 = (0.0, 0.0) if self.axisymmetric else (float(pose0[2]), raw["s0"] ** 2)
            clock = np.asarray(self._clock(self.mesh.nodes[1:][None, :], raw["Z"], th0, s2, mu, ts)).ravel()
            tail = float(self._tail_time(raw["Z"][:, -1], th0, s2, mu, ts))
            stop = raw["s0"] * (float(self.mesh.quadrature_weights @ clock) + tail)
            un, ut = val[f"approach{k}"]
            recover = _Recovery(slider, device, twist, pose0, math.atan2(ut, un))
            out.append(NlpTap(pose0, recover, twist, val[f"point{k}"], val[f"normal{k}"],
                              val[f"P{k}"], None if self.edges is None else self.edges[k],
                              float(np.sqrt(val[f"V2{k}"][0])), val[f"rest{k}"], self._margin(val, k, values),
                              self._path(pose0, raw, val[f"rest{k}"]), stop))
        return tuple(out)

    def _margin(self, val: dict, k: int, values: ParameterValues) -> TapMargin:
        """Tap k's margin: each entry in its own units, scaled (``value``) and as a length (``clearance``)."""
        tol_p, tol_h = values.tolerance
        lo = values.speed_range[0]
        rho = self.slider.rho
        entries, scaled, lengths = {}, [], []
        if f"margin_cone{k}" in val:
            cone = entries["cone"] = float(val[f"margin_cone{k}"][0])
            scaled.append(cone / max(float(val[f"margin_cone_ref{k}"][0]), 1e-300))
            S = float(val["cone_slope"][0])
            lengths.append(rho * cone / math.sqrt(1 + (rho * S) ** 2))  # to the cone's edge in (x, rho theta)
        if f"margin_speed_up{k}" in val:
            frac = float(val[f"margin_speed_up{k}"][0])
            if lo > 0:
                frac = min(frac, float(val[f"margin_speed_down{k}"][0]) / lo**2)
            entries["speed"] = frac
            scaled.append(frac)
            lengths.append(frac * float(val[f"margin_d_next{k}"][0]))  # (a tap's length goes with its speed squared)
        if f"margin_position{k}" in val:
            entries["position"] = float(val[f"margin_position{k}"][0])
            entries["heading"] = float(val[f"margin_heading{k}"][0])
            scaled += [entries["position"] / tol_p, entries["heading"] / tol_h]
            lengths += [entries["position"], rho * entries["heading"]]
        if k + 1 < self.n_taps and "cone" not in entries:  # (the next tap's cone was not checked: no margin)
            return TapMargin(None, clearance=None, **entries)
        return TapMargin(float(min(scaled)), clearance=float(min(lengths)), **entries)


class _Recovery:
    """The command of one solved tap, by the inverse impact (:func:`command_for_twist`), its root
    search started at the NLP's approach angle ``incidence`` (rad from the normal; exact for disks)."""

    def __init__(self, slider: Slider, device: TappingDevice, twist: np.ndarray, pose0: np.ndarray, incidence: float):
        self.slider, self.device, self.twist, self.pose0, self.incidence = slider, device, twist, pose0, incidence

    def __call__(self):
        return command_for_twist(self.slider, self.device, self.twist[:2], float(self.twist[2]), self.pose0,
                                 incidence_guess=self.incidence)[0]


def cone_half_width(slider: Slider, device: TappingDevice) -> float:
    """The reachable cone's half-width (rad/m) of an axisymmetric slider (cached per model values)."""
    from taptraj.inverse.cone import reachable_cone
    from taptraj.inverse.sliding import inverse_solver

    return _CONES.get((slider.key, float(device.striker.mu)),
                      lambda: reachable_cone(slider, device, table=inverse_solver(slider).table).half_width)


_CONES = ValueCache(64)


def _rot(theta):
    """:func:`~taptraj.geometry.rotation` as a CasADi matrix (its columns :func:`~taptraj.geometry.rotate`'s
    images of the unit vectors)."""
    c, s = ca.cos(theta), ca.sin(theta)
    return ca.horzcat(ca.vertcat(*rotate(c, s, 1, 0)), ca.vertcat(*rotate(c, s, 0, 1)))
