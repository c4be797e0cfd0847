"""Where a study's runs execute: a local process pool or Ray tasks, RL-Zoo style.

Both take the runs still to do and a ``runner`` (default :func:`execute_run`), report each
run's start and end to ``on_event`` and stop starting runs after an interrupted one (the
process pool; Ray tasks are all submitted at once).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait

from tubeclimb.config.base import ConfigError
from tubeclimb.experiments.study_plan import RunSpec
from tubeclimb.experiments.study_run import RunOutcome, execute_run

Runner = Callable[[RunSpec], RunOutcome]


def _worker_init() -> None:
    """One BLAS/torch thread per worker: with more, runs on a shared machine slow 5-9x."""
    os.environ["OMP_NUM_THREADS"] = "1"
    os.environ["MKL_NUM_THREADS"] = "1"
    import torch as th

    th.set_num_threads(1)


def run_local(
    specs: list[RunSpec], workers: int, on_event: Callable[..., None], runner: Runner = execute_run
) -> list[RunOutcome]:
    """The runs in a process pool of ``workers`` (spawned: no forked torch state)."""
    import multiprocessing

    outcomes: list[RunOutcome] = []
    if workers <= 1:  # in this process: what the tests count and what a debugger steps into
        for spec in specs:
            on_event("start", spec)
            outcome = runner(spec)
            outcomes.append(outcome)
            on_event("end", spec, outcome)
            if outcome.status == "interrupted":
                break
        return outcomes
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_worker_init) as pool:
        pending: dict[Future[RunOutcome], RunSpec] = {}
        queue = list(specs)
        while queue or pending:
            while queue and len(pending) < workers:
                spec = queue.pop(0)
                pending[pool.submit(runner, spec)] = spec
                on_event("start", spec)
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                spec = pending.pop(future)
                outcome = future.result()
                outcomes.append(outcome)
                on_event("end", spec, outcome)
                if outcome.status == "interrupted":
                    queue.clear()  # let the running ones save and stop; start no new run
    return outcomes


def run_ray(
    specs: list[RunSpec],
    workers: int,
    address: str | None,
    on_event: Callable[..., None],
    runner: Runner = execute_run,
) -> list[RunOutcome]:
    """The same runs as Ray tasks (one CPU each) on a local Ray or the cluster at ``address``.

    A Ray already initialised by the caller (a test, a notebook) is used as it is.
    """
    if not specs:
        return []  # nothing to run: no Ray to start
    try:
        import ray
    except ImportError:
        raise ConfigError("--backend ray: ray is not installed (pip install -e .)") from None
    started_here = not ray.is_initialized()
    if started_here:
        if address:
            ray.init(address=address, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(num_cpus=max(workers, 1), include_dashboard=False, log_to_driver=False)
    remote = ray.remote(num_cpus=1, max_retries=0)(runner)
    outcomes: list[RunOutcome] = []
    try:
        pending = {}
        for spec in specs:
            pending[
                remote.options(
                    runtime_env={"env_vars": {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}}
                ).remote(spec)
            ] = spec
            on_event("start", spec)
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                spec = pending.pop(ref)
                try:
                    outcome = ray.get(ref)
                except Exception as exc:  # the worker died (OOM, node lost)
                    outcome = RunOutcome(spec.label, "failed", error=_first_line(exc))
                outcomes.append(outcome)
                on_event("end", spec, outcome)
    finally:
        if started_here:
            ray.shutdown()
    return outcomes


def _first_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {lines[-1] if lines else ''}"
