"""The optimisation planner: N taps and their slides as one CasADi/IPOPT NLP (collocated slides,
impulses in the friction cone, error-ellipse margins), checked by shooting.

Modules: :mod:`~taptraj.nlp.problem` (what is asked: models, poses, parameter values),
:mod:`~taptraj.nlp.statement` (the goal, margins and objective, stated on a transcription's
expressions), :mod:`~taptraj.nlp.mesh` (the collocation mesh in log-speed time),
:mod:`~taptraj.nlp.transcription` (the method: the collocated Opti problem),
:mod:`~taptraj.nlp.warmstart` (initial guesses), :mod:`~taptraj.nlp.newton` (the warm re-solve:
Newton's method on the KKT system), :mod:`~taptraj.nlp.bounds` (a cheap proof that no robust plan of
N taps exists), :mod:`~taptraj.nlp.shooting` (the commands fired through the forward model), :mod:`~taptraj.nlp.planner` (fewest taps, closed loop),
:mod:`~taptraj.nlp.result` (typed results), :mod:`~taptraj.nlp.record` (into an optional logger).
"""

from taptraj.nlp.mesh import LogSpeedMesh
from taptraj.nlp.planner import NlpPlanner
from taptraj.nlp.problem import ParameterValues, TapSequenceProblem
from taptraj.nlp.result import NlpFailed, NlpInfeasible, NlpSolution, NlpStatus, NlpTap, TapMargin
from taptraj.nlp.record import log_solution
from taptraj.nlp.shooting import ShotPlan, ShotTap, shoot
from taptraj.nlp.statement import TapSequenceStatement
from taptraj.nlp.transcription import TapSequenceNLP, WarmStart
from taptraj.nlp.warmstart import from_guesses, shifted, split_guess

__all__ = [
    "LogSpeedMesh", "NlpFailed", "NlpPlanner", "ShotPlan", "ShotTap", "log_solution", "shoot", "NlpInfeasible", "NlpSolution", "NlpStatus", "NlpTap",
    "ParameterValues", "TapMargin", "TapSequenceNLP", "TapSequenceStatement", "TapSequenceProblem", "WarmStart", "from_guesses", "shifted",
    "split_guess",
]
