"""The inverse layer: from a wanted outcome back to the tap that makes it.

Below both the planners (:mod:`taptraj.planners`) and the NLP (:mod:`taptraj.nlp`), above the
forward model (:mod:`taptraj.model`):

* :mod:`~taptraj.inverse.sliding` — the inverse sliding problem: which initial twist slides the
  object a wanted displacement (the solver per slider, the nonaxisymmetric root finds), from
  :mod:`~taptraj.inverse.slide_table` (the scaling-law table) and
  :mod:`~taptraj.inverse.subdivision` (Property 1's closed forms, the paper's subdivision);
* :mod:`~taptraj.inverse.ratios` — the velocity ratios one tap can produce along a direction;
* :mod:`~taptraj.inverse.impact` — the inverse impact: which strike starts the object with a
  wanted twist;
* :mod:`~taptraj.inverse.command` — :func:`~taptraj.inverse.command.command_for_twist`: that strike
  placed on the tapping device;
* :mod:`~taptraj.inverse.cone` — the reachable displacement cone of one tap (paper §3.1).
"""
