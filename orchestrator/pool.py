"""Independent jobs on local processes, one per core: the parts a cold cache lacks, a study's rims.

:func:`run_jobs` runs ``fn(*job)`` for each job in spawned worker processes (each with one BLAS/MKL thread,
ended with the parent however it ends), shows their completion as progress, and returns the results in job
order; Ctrl-C or a failed job stops the others at once. One job, or one core: in this process.
"""
from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor, as_completed


def workers_for(n_jobs: int) -> int:
    """Worker processes for ``n_jobs`` independent jobs: one per core, at most 2 (the reference machine)."""
    return min(n_jobs, os.cpu_count() or 1, 2)


def run_jobs(fn, jobs: list[tuple], desc: str, progress: bool = True, errors: str = "raise") -> list:
    """[fn(*job) for job in jobs], on :func:`workers_for` processes. ``errors``: "raise" (the first failure
    stops the rest and is raised here) or "keep" (a failed job's result is its exception)."""
    from tqdm import tqdm

    n = workers_for(len(jobs))
    if n < 2:
        out = []
        for job in tqdm(jobs, desc=desc, disable=not progress):
            try:
                out.append(fn(*job))
            except Exception as exc:
                if errors == "raise":
                    raise
                out.append(exc)
        return out
    ex = ProcessPoolExecutor(n, mp_context=mp.get_context("spawn"), initializer=_worker, initargs=(os.getpid(),))
    try:
        futs = {ex.submit(fn, *job): k for k, job in enumerate(jobs)}
        out = [None] * len(jobs)
        for fut in tqdm(as_completed(futs), total=len(futs), desc=desc, disable=not progress):
            exc = fut.exception()
            if exc is not None and errors == "raise":
                raise exc
            out[futs[fut]] = exc if exc is not None else fut.result()
    except BaseException:
        procs = list(getattr(ex, "_processes", {}).values())  # no public handle on the workers
        ex.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            p.kill()
        raise
    ex.shutdown()
    return out


def _worker(parent_pid: int) -> None:
    from fmus.workers import die_with_parent, one_blas_thread

    die_with_parent(parent_pid)
    one_blas_thread()  # one per core: a cold suspension build 36.8 s; with MKL's two threads each 49.2 s
