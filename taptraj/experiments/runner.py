"""Running many closed-loop trials: serially, in worker processes, or on a Dask cluster.

A :class:`TrialJob` is everything one trial needs, as plain data (the problem's YAML mapping, the
variant's overrides, the plant and camera blocks, the seed and the trial's index), so it pickles
to any process or machine; effect objects and models are rebuilt where the trial runs (they do not
pickle). Each worker builds a setup's problem, policy, plant and camera once and reuses them for
every trial of the same kind (:func:`context`), calling the policy's ``reset()`` before each
trial (:mod:`taptraj.experiments.closed_loop`). Building a policy includes its nominal plan from
the problem's start (``plan()``), so that one-time set-up (a tap fan, the NLP's transcriptions
for the plan's tap counts) stays out of the trials' planning times, and a policy that acts on its
nominal solution after ``reset()`` (the NLP) acts on the same one in every process.

Reproducibility. Trial i of a run with seed S draws from ``numpy.random.default_rng(s_i)`` with
``s_i = SeedSequence(S).spawn(n)[i]`` (built directly as ``SeedSequence(S, spawn_key=(i,))``,
which is the same), and nothing else in a trial is random, so every number of a run except the
measured wall times is the same, bit for bit, for the same seed whatever ``workers`` is. On a Dask
cluster the outcomes are the same too, but the poses may differ in their last digits (about
1e-13 relative): Dask starts its workers with ``OPENBLAS_NUM_THREADS=1``, under which OpenBLAS
rounds the slide table's spline solve differently (so might a worker on another CPU); the NLP
policies amplify those last digits (IPOPT's path from a start 1e-13 away may take another tap), so
for a Dask run that equals a local one, NLP included, run the driver with
``OPENBLAS_NUM_THREADS=1`` as well. Trial i of
every planner variant uses the same stream: the planners meet the same worlds.

:func:`run_jobs` returns the trials in the order of the jobs. ``workers=1`` runs in this
process; ``workers > 1`` in a :class:`~concurrent.futures.ProcessPoolExecutor`; ``dask`` (an
address such as ``tcp://host:8786``, or a ``distributed.Client``) on an existing
``dask.distributed`` cluster (the optional extra ``dask``), whose workers need taptraj installed.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field, replace

import numpy as np

from taptraj.errors import TaptrajError
from taptraj.experiments.camera import Camera
from taptraj.experiments.closed_loop import Trial, run_trial, unplanned_trial
from taptraj.experiments.setup import Setup, setup_from_dict

#: seconds to wait for a Dask scheduler to answer
DASK_TIMEOUT = 5


@dataclass(frozen=True)
class Variant:
    """One row of an experiment's table: a planner ``kind`` (a registry name) with ``overrides``
    of the problem document (plain YAML values, e.g. ``{"error_model": {"confidence": 3}}``),
    shown as ``label``."""

    label: str
    kind: str
    overrides: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"label": self.label, "kind": self.kind, "overrides": self.overrides}


@dataclass(frozen=True)
class TrialJob:
    """One trial as plain data (see the module docstring)."""

    document: dict
    source: str
    variant: Variant
    plant: dict
    camera: dict
    seed: int
    index: int
    budget: int


def jobs_for(setup: Setup, variants: Sequence[Variant], trials: int, seed: int,
             budget: int | None = None) -> list[TrialJob]:
    """``trials`` jobs per variant, variant by variant; ``budget`` taps per trial (default the
    problem's ``max_taps``)."""
    budget = setup.problem.max_taps if budget is None else budget
    plant = setup.plant.model_dump(mode="json")
    camera = setup.camera.model_dump(mode="json")
    return [TrialJob(setup.document, setup.source, v, plant, camera, int(seed), i, int(budget))
            for v in variants for i in range(trials)]


def trial_rng(seed: int, index: int) -> np.random.Generator:
    """The generator of trial ``index`` of a run seeded ``seed``: ``SeedSequence(seed).spawn(n)[index]``."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))


# --------------------------------------------------------------------------- worker side
_CONTEXTS: dict[str, tuple] = {}


def context(job: TrialJob) -> tuple:
    """``(problem, policy, plant, camera, stop tolerance)`` for ``job``'s setup and variant, built once
    per process; the policy plans to the stop tolerance (:meth:`Camera.reading_tolerance`)."""
    key = json.dumps([job.document, job.source, job.variant.kind, job.variant.overrides, job.plant, job.camera],
                     sort_keys=True, default=str)
    if key not in _CONTEXTS:
        from taptraj.solving import policy

        setup = setup_from_dict({**job.document, "plant": job.plant, "camera": job.camera}, job.source,
                                job.variant.overrides)
        problem = setup.problem.with_planner(job.variant.kind)
        plant = setup.make_plant()
        camera = Camera(setup.camera)
        seen = camera.reading_tolerance(problem.tolerance)  # what a reading must show (the camera rounds)
        try:
            pol = policy(replace(problem, tolerance=seen), job.variant.kind)
        except TaptrajError as e:  # e.g. a multitap chain that cannot hold this error model
            pol = f"the {job.variant.label} planner cannot be set up: {e}"
        else:
            try:
                pol.plan()  # the one-time set-up, outside the trials (see the module docstring)
            except TaptrajError:
                pass  # no nominal plan: the trials say what happens from their poses
        _CONTEXTS[key] = (problem, pol, plant, camera, seen)
    return _CONTEXTS[key]


def run_job(job: TrialJob) -> Trial:
    """Run one job (in whichever process or machine it lands)."""
    problem, pol, plant, camera, seen = context(job)
    if isinstance(pol, str):
        return unplanned_trial(problem, job.variant.label, job.index, pol)
    return run_trial(problem, pol, plant, camera, trial_rng(job.seed, job.index), job.budget, job.variant.label,
                     job.index, seen)


# --------------------------------------------------------------------------- driver side
def run_jobs(jobs: Sequence[TrialJob], workers: int = 1, dask=None,
             progress: Callable[[int, int], None] | None = None) -> list[Trial]:
    """Run ``jobs`` and return their trials in job order.

    Parameters
    ----------
    jobs : sequence of TrialJob
    workers : int
        Processes on this machine (1: this process). Ignored with ``dask``.
    dask : str or distributed.Client, optional
        The scheduler address of an existing Dask cluster, or a client.
    progress : callable, optional
        ``progress(done, total)`` after every finished trial.
    """
    if workers < 1:
        raise TaptrajError(f"--workers: must be >= 1 (got {workers})")
    jobs = list(jobs)
    total = len(jobs)
    out: list[Trial | None] = [None] * total

    def tick(i: int, trial: Trial, done: int) -> None:
        out[i] = trial
        if progress is not None:
            progress(done, total)

    if dask is not None:
        _run_dask(jobs, dask, tick)
    elif workers == 1 or total <= 1:
        for i, job in enumerate(jobs):
            tick(i, run_job(job), i + 1)
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(run_job, job): i for i, job in enumerate(jobs)}
            for done, f in enumerate(as_completed(futures), 1):
                tick(futures[f], f.result(), done)
    return out  # type: ignore[return-value]


def _run_dask(jobs, dask, tick) -> None:
    try:
        from distributed import Client, as_completed as dask_completed
    except ImportError:
        raise TaptrajError("--dask needs dask.distributed: pip install 'taptraj[dask]'") from None
    own = not isinstance(dask, Client)
    try:
        client = Client(dask, timeout=DASK_TIMEOUT) if own else dask
    except (OSError, TimeoutError, ValueError) as e:
        raise TaptrajError(f"--dask {dask}: cannot reach the scheduler ({e.__class__.__name__}: {e})") from None
    try:
        futures = client.map(run_job, jobs, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for done, f in enumerate(dask_completed(futures), 1):
            tick(index[f.key], f.result(), done)
    finally:
        if own:
            client.close()
