"""The warm re-solve by Newton's method on the KKT system, with the active set of a nearby solution.

A closed loop re-solves the same NLP, ``min f(x, p)`` subject to ``lbg(p) <= g(x, p) <= ubg(p)``,
for parameters ``p`` (the measured start, the goal, ...) a little away from those of a solution
``(x, lam)`` it already has. Near a strict local minimum (second-order sufficiency, linear
independence of the active constraints' gradients, strict complementarity) the solution moves
smoothly with ``p`` and keeps its active set ``A``, so it is the root of the square system

    grad f(x) + J(x)^T lam = 0,    g_A(x) = b_A,    lam_i = 0 (i not in A),

``b_A`` the active bounds. :class:`KktNewton` solves it by Newton's method from ``(x, lam)``:
each step is one sparse linear solve of the KKT matrix ``[[H, J_A^T], [J_A, 0]]`` (``H`` the
exact Hessian of the Lagrangian), whose matrix and right-hand side come from one CasADi function
of fixed sparsity (rows outside ``A`` are the identity in ``lam``), factored by SuperLU
(``scipy.sparse.linalg.splu``). A row is active when its multiplier outweighs its slack (an
interior-point solution has ``|lam_i| >> slack_i`` on active rows and the reverse elsewhere).

A Newton result is accepted only when it is a KKT point of the full problem: residuals below
:data:`TOLERANCE`, every inactive row within its bounds and every active inequality's multiplier
of the right sign (CasADi's convention: ``lam <= 0`` on a lower bound, ``>= 0`` on an upper one).
A row that breaks this joins (or leaves) ``A`` and Newton runs again, at most
:data:`ACTIVE_SET_CHANGES` times; otherwise :meth:`KktNewton.solve` returns ``None`` and the
caller runs IPOPT (:meth:`~taptraj.nlp.transcription.TapSequenceNLP.solve` does). The step count
is capped (:data:`MAX_STEPS`), so a re-solve costs at most a known number of function
evaluations and factorisations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.sparse import csc_matrix
from scipy.sparse.linalg import splu

#: stationarity and feasibility (the NLP's scaled units) at which Newton stops
TOLERANCE = 1e-9
#: Newton steps per active set
MAX_STEPS = 6
#: the KKT matrix's factors are kept for the next step (a chord step) when the last step shrank
#: the residual below this fraction of what it was, else refreshed (the paper task's 2-tap
#: re-solves: 4 steps on 2 factorisations instead of 3 on 3, a fifth less CPU)
CONTRACTION = 0.01
#: times the active set may change before the re-solve is left to IPOPT
ACTIVE_SET_CHANGES = 3


@dataclass(frozen=True)
class NewtonResult:
    """A KKT point: primal ``x``, multipliers ``lam_g``, objective ``f``, ``g`` (constraint values),
    ``steps`` (Newton steps over all active sets), ``active`` (the rows at a bound) and
    ``factorisations`` (KKT matrices evaluated and factored on the way)."""

    x: np.ndarray
    lam_g: np.ndarray
    f: float
    g: np.ndarray
    steps: int
    active: np.ndarray
    factorisations: int = 0


class KktNewton:
    """Newton's method on the KKT system of ``{"x", "p", "f", "g"}`` (CasADi MX or SX; expanded to SX unless told not to).

    Parameters
    ----------
    nlp : dict
        The NLP as for ``casadi.nlpsol`` (``x``, ``p``, ``f``, ``g``).
    expand : bool
        Expand an MX graph to SX first (faster to evaluate; for large graphs, such as a polygon's
        collocated limit surface, far slower to build: then its derivatives are taken in MX).
    """

    def __init__(self, nlp: dict, expand: bool = True):
        fg = ca.Function("fg", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
        if expand and not fg.is_a("SXFunction"):
            fg = fg.expand()
        x, p = fg.sx_in() if fg.is_a("SXFunction") else fg.mx_in()
        f, g = fg(x, p)
        nx, ng = x.numel(), g.numel()
        sym = ca.SX if fg.is_a("SXFunction") else ca.MX
        lam, active = sym.sym("lam", ng), sym.sym("active", ng)
        J = ca.jacobian(g, x)
        grad_f = ca.gradient(f, x)
        H = ca.hessian(f + ca.dot(lam, g), x)[0]
        K = ca.blockcat([[H, J.T], [ca.diag(active) @ J, ca.diag(1 - active)]])
        self.nx, self.ng = nx, ng
        sp = K.sparsity()
        self._pattern = (np.asarray(sp.row(), np.int32), np.asarray(sp.colind(), np.int32), sp.shape)
        # (the matrix's nonzeros as a vector: one call returns what SuperLU needs, in CSC order)
        self._matrix = ca.Function("kkt_matrix", [x, p, lam, active], [K.nz[:]])
        self.last_failure = ""
        self._residual = ca.Function("kkt_residual", [x, p, lam], [f, g, grad_f + J.T @ lam])

    # ------------------------------------------------------------------ solving
    def solve(self, x0, lam0, p, lbg, ubg, factors: dict | None = None) -> NewtonResult | None:
        """The KKT point near ``(x0, lam0)`` for parameters ``p`` and bounds ``lbg``, ``ubg``, or
        None if Newton does not reach one that passes the checks (see the module docstring).

        ``factors``: a memo of the KKT matrix's factors at ``(x0, lam0)`` per active set, for a
        caller that re-solves from the same point again (a solution's own warm start, for other
        parameters): the first re-solve fills it, the later ones take their first step on those
        factors (a chord step: the matrix at the same point for the first re-solve's parameters,
        within the parameters' change of this one's) instead of evaluating and factoring the matrix
        again; the next steps refresh it by the usual rule (:data:`CONTRACTION`)."""
        x, lam = np.array(x0, float), np.array(lam0, float)
        p = np.asarray(p, float)
        lbg, ubg = np.asarray(lbg, float), np.asarray(ubg, float)
        equality = lbg == ubg
        f, g, stat = self._eval(x, p, lam)
        if not np.all(np.isfinite(g)):
            return self._fail("non-finite constraints at the start")
        lower = (g - lbg) <= (ubg - g)  # the nearer bound of each row
        slack = np.where(lower, g - lbg, ubg - g)
        active = equality | (np.abs(lam) > np.maximum(slack, 0.0))
        steps = factorisations = 0
        for _ in range(ACTIVE_SET_CHANGES + 1):
            target = np.where(equality | lower, lbg, ubg)
            target = np.where(active, target, 0.0)
            lam = np.where(active, lam, 0.0)
            key = active.tobytes() if factors is not None and steps == 0 else None  # (still at (x0, lam0))
            lu, last = (None, math.inf) if key is None else (factors.get(key), math.inf)
            for _ in range(MAX_STEPS):
                F = np.concatenate([stat, np.where(active, g - target, 0.0)])
                size = np.max(np.abs(F), initial=0.0)
                if size <= TOLERANCE:
                    break
                if lu is None or size > CONTRACTION * last:  # (a fresh matrix when the old one stalls)
                    lu = self._factor(x, p, lam, active)
                    factorisations += 1
                    if lu is None:
                        return self._fail("singular KKT matrix")
                    if key is not None and steps == 0:
                        factors[key] = lu
                last = size
                d = lu.solve(-F)
                x, lam = x + d[:self.nx], np.where(active, lam + d[self.nx:], 0.0)
                steps += 1
                f, g, stat = self._eval(x, p, lam)
                if not (np.isfinite(f) and np.all(np.isfinite(g)) and np.all(np.isfinite(stat))):
                    return self._fail("non-finite values")
            else:
                return self._fail(f"no convergence in {MAX_STEPS} steps (residual {size:.1e})")
            # the whole problem's KKT conditions: inactive rows within bounds, multipliers' signs
            over = ~active & ((g < lbg - TOLERANCE) | (g > ubg + TOLERANCE))
            wrong = active & ~equality & np.where(lower, lam > TOLERANCE, lam < -TOLERANCE)
            if not (over.any() or wrong.any()):
                return NewtonResult(x, lam, float(f), g, steps, active, factorisations)
            lower = np.where(over, g < lbg, lower)
            active = (active & ~wrong) | over
        return self._fail("the active set kept changing")

    def _fail(self, why: str):
        self.last_failure = why
        return None

    def _eval(self, x, p, lam):
        f, g, stat = self._residual(x, p, lam)
        return float(f), np.asarray(g, float).ravel(), np.asarray(stat, float).ravel()

    def _factor(self, x, p, lam, active):
        """SuperLU factors of the KKT matrix at ``(x, lam)`` for the rows ``active``."""
        row, colind, shape = self._pattern
        data = np.asarray(self._matrix(x, p, lam, active.astype(float)), float).ravel()
        try:
            return splu(csc_matrix((data, row, colind), shape=shape))
        except RuntimeError:  # (singular: the active set is degenerate here)
            return None
