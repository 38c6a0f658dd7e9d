"""Running a campaign on Dask ``distributed``: a ``LocalCluster`` here, or any scheduler's address.

:func:`run` splits the cases not yet on disk into tasks of ``cases_per_task`` consecutive cases,
submits them as workers free up, and writes each task's rows as one Parquet part as it finishes
(the client writes, holding the results' lock: a task re-run after a killed worker is written
once). A tqdm bar counts the cases; the dashboard's address is printed.
"""
from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable

from .. import __version__
from . import results
from .engine import run_task
from .spec import MAX_CASES_PER_TASK, Spec, check_cases_per_task

__all__ = ["run", "check", "MAX_CASES", "MAX_TASKS"]


#: Cases of one campaign at most (a case's number is exact as a float).
MAX_CASES = 2 ** 53
#: Parts of one campaign at most: the client lists (and checks) every part on disk at each start.
MAX_TASKS = 1_000_000


def check(spec: Spec, n, cases_per_task=None) -> int:
    """The cases per task of a run of ``n`` cases, or ValueError naming the argument and its bound."""
    flag = "--cases-per-task" if cases_per_task is not None else "cases_per_task"
    size = spec.cases_per_task if cases_per_task is None else cases_per_task
    bad = check_cases_per_task(size)
    if bad:
        raise ValueError(f"{flag}: {bad}")
    if isinstance(n, bool) or not isinstance(n, int):
        raise ValueError(f"--cases: must be a whole number, got {n!r}")
    if not 1 <= n <= MAX_CASES:
        raise ValueError(f"--cases: must be in [1, 2**53], got {n}")
    tasks = -(-n // size)
    if tasks > MAX_TASKS:
        need = -(-n // MAX_TASKS)
        fix = (f"give --cases-per-task {need} or more" if need <= MAX_CASES_PER_TASK else
               f"at most {MAX_TASKS * MAX_CASES_PER_TASK} cases in one campaign")
        raise ValueError(f"--cases: {n} cases in tasks of {size} are {tasks} parts, more than {MAX_TASKS} (memory for "
                         f"the list of parts); {fix}")
    return size


def run(spec: Spec, n: int, out, *, scheduler: str | None = None, workers: int | None = None,
        cases_per_task: int | None = None, progress: bool = True, on_part: Callable | None = None,
        stream=None, in_process: bool = False) -> dict:
    """Run cases 0 .. ``n - 1`` of ``spec`` into ``out``; those already there are not run again.

    ``scheduler``: the address of a running Dask scheduler (``tcp://host:8786``); else a
    ``LocalCluster`` of ``workers`` processes (default: one per core) with one thread each;
    ``in_process``: no Dask, the tasks run one after the other here (the same rows and parts).
    ``on_part(start, stop)`` is called after each part is written. Returns counts and timings.

    Everything that cannot run is refused first (:func:`check`, ValueError). Then ``out`` is
    locked (:func:`results.lock`; :class:`results.Busy` while another run holds it), a crashed
    run's temporary parts are deleted, damaged parts set aside (their cases run again, said on
    ``stream``), and the tasks are submitted as workers free up: a few per worker at a time,
    whatever ``n``.

    Examples
    --------
    >>> from aofc_rt.campaign import spec, cluster                                # doctest: +SKIP
    >>> cluster.run(spec.load("examples/campaigns/r50.toml"), 1000, "out/r50")    # doctest: +SKIP
    """
    size = check(spec, n, cases_per_task)
    stream = sys.stderr if stream is None else stream
    with results.lock(out):
        results.prepare(out, spec)
        for name in results.clean(out):
            print(f"campaign: deleted parts/{name}, a part a stopped run left half written", file=stream)
        have, bad = results.scan(out)
        for a, b, why in bad:
            aside = results.set_aside(out, a, b)
            print(f"campaign: parts/{aside.name[len('.damaged-'):]} is damaged, {why}: set aside as {aside.name}; "
                  f"its cases {a} to {b - 1} run again", file=stream)
        tasks = sum(1 for _ in results.missing_ranges(out, n, size, have))
        todo = sum(b - a for a, b in results.missing_ranges(out, n, size, have))
        pending = results.missing_ranges(out, n, size, have)
        t0 = time.perf_counter()
        if in_process:
            print(f"campaign: {n - todo} of {n} cases already in {out}; {todo} to run in {tasks} tasks in this "
                  "process", file=stream, flush=True)
            bar = _bar(todo, stream) if progress else None
            for a, b in pending:
                _written(out, a, b, run_task(spec.text, spec.source, a, b, __version__), bar, on_part)
            if bar is not None:
                bar.close()
        else:
            _run_dask(spec, n, out, pending, tasks, todo, scheduler, workers, progress, on_part, stream)
    return {"cases": n, "ran": todo, "tasks": tasks, "seconds": time.perf_counter() - t0}


def _written(out, a: int, b: int, rows: list, bar, on_part) -> None:
    results.write_part(out, a, b, rows)
    if bar is not None:
        bar.update(b - a)
    if on_part is not None:
        on_part(a, b)


def _run_dask(spec, n, out, pending, tasks, todo, scheduler, workers, progress, on_part, stream) -> None:
    from distributed import Client, LocalCluster, as_completed

    local = None
    if scheduler is None:
        local = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                             dashboard_address=":0")
        client = Client(local)
        where = local.scheduler_address
    else:
        client = Client(scheduler)
        where = scheduler
    try:
        link = client.dashboard_link if _has_dashboard() else None
        print(f"campaign: {n - todo} of {n} cases already in {out}; {todo} to run in {tasks} tasks on "
              f"{len(client.scheduler_info(n_workers=-1)['workers'])} workers ({where})",
              file=stream)
        print(f"campaign: Dask dashboard {link or 'not available (pip install bokeh)'}", file=stream, flush=True)
        futures: dict = {}
        queue = as_completed()

        def submit() -> bool:
            task = next(pending, None)
            if task is None:
                return False
            a, b = task
            fut = client.submit(run_task, spec.text, spec.source, a, b, __version__,
                                key=f"cases-{a}-{b}-{spec.digest[:12]}", pure=False)
            futures[fut] = task
            queue.add(fut)
            return True

        def window() -> int:             # tasks in flight: a few per worker thread, as workers join
            return max(_WINDOW_MIN, _WINDOW_PER_THREAD * sum(client.nthreads().values()))

        limit = window()
        while len(futures) < limit and submit():
            pass
        bar = _bar(todo, stream) if progress else None
        for k, fut in enumerate(queue, 1):
            a, b = futures.pop(fut)
            rows = fut.result()
            fut.release()
            _written(out, a, b, rows, bar, on_part)
            if k % _WINDOW_MIN == 0:
                limit = window()
            while len(futures) < limit and submit():
                pass
        if bar is not None:
            bar.close()
    finally:
        client.close()
        if local is not None:
            local.close()


_WINDOW_MIN, _WINDOW_PER_THREAD = 8, 3


def _has_dashboard() -> bool:
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return False
    return True


def _bar(total: int, stream):
    from tqdm import tqdm
    return tqdm(total=total, unit="case", desc="campaign", file=stream, smoothing=0.1, mininterval=0.5)
