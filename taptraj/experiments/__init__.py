"""The paper's experiments (§2.3, §3.3-3.4) in closed-loop simulation, and beyond them.

* :mod:`~taptraj.experiments.plant` — the simulated world: its own model and parameters, per-tap
  scatter, placement error; the planner never reads it.
* :mod:`~taptraj.experiments.camera` — the overhead camera: noise and resolution.
* :mod:`~taptraj.experiments.setup` — an experiment file: a planning problem plus optional
  ``plant:`` and ``camera:`` blocks.
* :mod:`~taptraj.experiments.closed_loop` — plan, execute, observe, re-plan: one typed trial.
* :mod:`~taptraj.experiments.runner` — many trials, serial, in processes or on a Dask cluster,
  with the same numbers for the same seed.
* :mod:`~taptraj.experiments.calibration`, :mod:`~taptraj.experiments.positioning`,
  :mod:`~taptraj.experiments.precision`, :mod:`~taptraj.experiments.sensitivity`,
  :mod:`~taptraj.experiments.tradeoff` — one module per experiment.
* :mod:`~taptraj.experiments.report` — Markdown, PNG figures and ``results.json``;
  :mod:`~taptraj.experiments.record` — what goes into a Rerun recording.
"""
