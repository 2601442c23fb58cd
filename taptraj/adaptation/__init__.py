"""The closed loop that calibrates itself: tap, film, diagnose the taps so far, re-plan on what was found.

:mod:`~taptraj.adaptation.loop` runs it (``taptraj experiment adapt``); :mod:`~taptraj.adaptation.report`
writes its table, figure, ``results.json`` and recording. It sits above both the experiments
(plant, camera, closed loop) and the diagnosis, which it joins.
"""
