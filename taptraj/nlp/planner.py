"""The NLP as a planner: fewest taps by N = 1, 2, ..., and closed-loop re-planning.

:class:`NlpPlanner` keeps one :class:`~taptraj.nlp.transcription.TapSequenceNLP` per tap count
(and, for polygons, per sequence of struck edges), built on first use and re-solved with new
parameter values afterwards. ``plan()`` with the fewest-taps objective tries N = 1, 2, ... up to
the problem's ``max_taps``, each warm-started from :func:`~taptraj.nlp.warmstart.split_guess`
(or the caller's guess), and returns the first solved N; the others return the N asked for.
``replan(pose, previous)`` is the closed-loop step: after the first tap of ``previous`` was
executed and the object was measured at ``pose``, the remaining taps are re-solved from
``pose``, warm-started from ``previous`` shifted by one tap; if that fails, a fresh fewest-taps
plan is made from ``pose``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from taptraj.nlp.mesh import LogSpeedMesh
from taptraj.nlp.problem import Objective, ParameterValues, TapSequenceProblem
from taptraj.nlp.result import NlpSolution
from taptraj.nlp.transcription import TapSequenceNLP, WarmStart
from taptraj.nlp.warmstart import shifted, split_guess


class NlpPlanner:
    """Plans a :class:`TapSequenceProblem` with the NLP.

    Parameters
    ----------
    problem : TapSequenceProblem
    mesh : LogSpeedMesh, optional
    robust : bool
        Margins as constraints.
    hessian : str
        ``exact`` or ``limited-memory``.

    Examples
    --------
    >>> from taptraj.config import load_tap_problem
    >>> slider, device = load_tap_problem("problems/disk_tap.yaml")
    >>> problem = TapSequenceProblem.of(slider, device, [0, 0, 0], [0.01, 0.0, 0.04], (1e-3, 0.01))
    >>> plan = NlpPlanner(problem).plan()
    >>> plan.status.value, plan.n_taps
    ('solved', 1)
    """

    def __init__(self, problem: TapSequenceProblem, mesh: LogSpeedMesh | None = None, robust: bool = False,
                 hessian: str = "exact", max_iter: int = 200):
        self.problem = problem
        self.mesh = mesh or LogSpeedMesh()
        self.robust = robust
        self.hessian = hessian
        self.max_iter = max_iter
        self._nlps: dict[tuple, TapSequenceNLP] = {}

    def nlp(self, n_taps: int, edges: tuple[int, ...] | None = None) -> TapSequenceNLP:
        """The (cached) transcription for ``n_taps`` taps (and polygon ``edges``)."""
        key = (n_taps, edges)
        if key not in self._nlps:
            self._nlps[key] = TapSequenceNLP(self.problem.slider, self.problem.device, n_taps, self.mesh, edges,
                                             self.problem.objective, self.robust, self.hessian, max_iter=self.max_iter)
        return self._nlps[key]

    def solve(self, n_taps: int, values: ParameterValues | None = None, warm: WarmStart | None = None) -> NlpSolution:
        """One solve with ``n_taps`` taps (own initialiser unless ``warm`` is given)."""
        values = values or self.problem.values()
        if warm is None:
            warm = split_guess(replace(self.problem, start=values.start, goal=values.goal), n_taps, self.mesh)
        return self.nlp(n_taps, warm.edges[:n_taps] if warm.edges else None).solve(values, warm)

    def plan(self, values: ParameterValues | None = None, n_taps: int | None = None) -> NlpSolution:
        """Fewest taps (N = 1 .. max_taps) unless ``n_taps`` or another objective fixes N.

        Returns the solution; a failure (status not solved) says, in ``message``, for which N.
        """
        values = values or self.problem.values()
        if n_taps is not None or self.problem.objective is not Objective.FEWEST_TAPS:
            return self.solve(n_taps or self.problem.max_taps, values)
        last = None
        for n in range(1, self.problem.max_taps + 1):
            sol = self.solve(n, values)
            if sol.solved:
                return sol
            last = sol
        msg = (f"no plan of up to {self.problem.max_taps} taps reaches the goal (last try, "
               f"{last.message})")
        return replace(last, message=msg)

    def replan(self, pose, previous: NlpSolution, values: ParameterValues | None = None) -> NlpSolution:
        """Closed loop: the taps after ``previous``'s first, re-solved from the measured ``pose``."""
        values = (values or previous.values).replace(start=np.asarray(pose, float))
        if previous.solved and previous.n_taps > 1:
            warm = shifted(previous, 1)
            sol = self.nlp(previous.n_taps - 1, warm.edges).solve(values, warm)
            if sol.solved:
                return sol
        return self.plan(values)
