"""IPOPT's side of the tap-sequence NLP (:mod:`taptraj.nlp.transcription`): its caps, its options
for warm and shifted starts, and the iteration callback that reports its progress."""

from __future__ import annotations

import casadi as ca
import numpy as np

from taptraj import deadline

#: CPU-time cap (s) of one IPOPT solve (with the iteration cap, what bounds it: CPU time barely
#: depends on the machine's load; warm solves take well under a second)
IPOPT_CPU_SECONDS = 10.0
#: wall-time backstop (s) of one IPOPT solve, for a machine so loaded that the CPU cap comes late;
#: with the clock checked before each solve, a command ends within its time limit plus one solve
IPOPT_WALL_SECONDS = deadline.COMMAND_SECONDS

#: IPOPT's options for a start from a solution's primal and dual values: keep the barrier small
#: and the iterate where it is
WARM_IPOPT = {"warm_start_init_point": "yes", "mu_init": 1e-6, "mu_strategy": "adaptive", "mu_oracle": "probing",
              "warm_start_bound_push": 1e-9, "warm_start_mult_bound_push": 1e-9,
              "warm_start_slack_bound_push": 1e-9}
#: the robust NLP's starts from a longer solution shifted by the taps taken (closed loop), by the
#: taps that remain (:func:`shifted_ipopt_options`): from :data:`MONOTONE_FROM` taps on a monotone
#: barrier from 1e-3, for two and three an adaptive one from 1e-3 (the monotone one before), for
#: the last tap the adaptive 1e-6 of :data:`WARM_IPOPT` (3-4 iterations). Measured
#: (``python bench/bench_nlp_shifted.py --task paper|long [--chain --left 2|3]``: IPOPT's
#: iterations and solved draws, the monotone 1e-3 in brackets) on re-solves of the rest of a plan
#: from its predicted pose missed by 0.2 mm and 0.17 deg (1-sigma): the long task's 3 taps left
#: of 7, 41-73 and 8/8 (7 of 8 at the 200 cap); 2 left, a median of 46 and 7/8 (104, 8/8); the
#: paper task's 3 left of 4, 28-64 and 15/16 (30-69, 14/16); 2 left, 19-36 and 16/16 (32-62,
#: 15/16); from a chain of such re-solves (as a closed loop goes on): the long task's 3 left,
#: 7-56 and 6/6 (12-54, 6/6), the paper task's 2 left, 27-133 and 11/11 (22-70, 11/11). For
#: four taps and more no choice was better everywhere: a monotone barrier from 1e-2 took the long
#: task's 5 left in a median of 32 iterations (90) and its 6 left in 10/10 (9/10), but in its
#: closed loop (24 steps) stopped at the cap on 2 of 6 re-solves of 6 and 4 taps (the 1e-3: 0 of 6).
#: From its own solution the adaptive 1e-6 stays better (start moved: 5 iterations against 10;
#: goal moved: 8 of 8 solved against 6 of 8)
SHIFTED_ROBUST_IPOPT = {**WARM_IPOPT, "mu_strategy": "monotone", "mu_init": 1e-3}
SHIFTED_ROBUST_FEW_IPOPT = {**WARM_IPOPT, "mu_init": 1e-3}
#: the robust NLP's shifted starts take the monotone barrier from this many taps on
MONOTONE_FROM = 4
class IpoptProgress(ca.Callback):
    """IPOPT's iteration callback: objective and the largest bound violation of g at each iterate."""

    def __init__(self, nx: int, ng: int, fn, lbg, ubg):
        ca.Callback.__init__(self)
        self.nx, self.ng, self.fn, self.lbg, self.ubg = nx, ng, fn, lbg, ubg
        self.k = 0
        self.construct("taptraj_progress", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = ca.nlpsol_out(i)
        if n in ("f",):
            return ca.Sparsity.scalar()
        if n in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if n in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        names = ca.nlpsol_out()
        g = np.array(arg[names.index("g")]).ravel()
        viol = float(max(np.max(self.lbg - g, initial=0.0), np.max(g - self.ubg, initial=0.0)))
        self.fn(self.k, float(arg[names.index("f")]), viol)
        self.k += 1
        return [0]


def shifted_ipopt_options(robust: bool, n_taps: int) -> dict:
    """IPOPT's options for an ``n_taps`` NLP started from a longer solution shifted by the taps
    taken (see :data:`SHIFTED_ROBUST_IPOPT`; a robust one-tap NLP has no next tap's margin to move
    off, and the plain NLP none at all: the adaptive barrier of a warm start)."""
    if not robust or n_taps < 2:
        return dict(WARM_IPOPT)
    return dict(SHIFTED_ROBUST_IPOPT if n_taps >= MONOTONE_FROM else SHIFTED_ROBUST_FEW_IPOPT)
