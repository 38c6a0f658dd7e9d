"""Running a campaign on Dask ``distributed``: a ``LocalCluster`` here, or any scheduler's address.

:func:`run` splits the cases not yet on disk into tasks of ``cases_per_task`` consecutive cases,
submits them, and writes each task's rows as one Parquet part as it finishes (the client writes:
a task re-run after a killed worker is written once). A tqdm bar counts the cases; the
dashboard's address is printed.
"""
from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable

from .. import __version__
from . import results
from .engine import run_task
from .spec import Spec

__all__ = ["run"]


def run(spec: Spec, n: int, out, *, scheduler: str | None = None, workers: int | None = None,
        cases_per_task: int | None = None, progress: bool = True, on_part: Callable | None = None,
        stream=None) -> dict:
    """Run cases 0 .. ``n - 1`` of ``spec`` into ``out``; those already there are not run again.

    ``scheduler``: the address of a running Dask scheduler (``tcp://host:8786``); else a
    ``LocalCluster`` of ``workers`` processes (default: one per core) with one thread each.
    ``on_part(start, stop)`` is called after each part is written. Returns counts and timings.

    Examples
    --------
    >>> from aofc_rt.campaign import spec, cluster                                # doctest: +SKIP
    >>> cluster.run(spec.load("examples/campaigns/r50.toml"), 1000, "out/r50")    # doctest: +SKIP
    """
    from distributed import Client, LocalCluster, as_completed

    if not n >= 1:
        raise ValueError(f"cases: must be >= 1, got {n}")
    stream = sys.stderr if stream is None else stream
    results.prepare(out, spec)
    size = cases_per_task or spec.cases_per_task
    tasks = results.missing_ranges(out, n, size)
    todo = sum(b - a for a, b in tasks)
    t0 = time.perf_counter()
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
        print(f"campaign: {n - todo} of {n} cases already in {out}; {todo} to run in {len(tasks)} tasks on "
              f"{len(client.scheduler_info(n_workers=-1)['workers'])} workers ({where})",
              file=stream)
        print(f"campaign: Dask dashboard {link or 'not available (pip install bokeh)'}", file=stream, flush=True)
        futures = {client.submit(run_task, spec.text, spec.source, a, b, __version__,
                                 key=f"cases-{a}-{b}-{spec.digest[:12]}", pure=False): (a, b) for a, b in tasks}
        bar = _bar(todo, stream) if progress else None
        for fut in as_completed(futures):
            a, b = futures[fut]
            rows = fut.result()
            results.write_part(out, a, b, rows)
            fut.release()
            if bar is not None:
                bar.update(b - a)
            if on_part is not None:
                on_part(a, b)
        if bar is not None:
            bar.close()
    finally:
        client.close()
        if local is not None:
            local.close()
    return {"cases": n, "ran": todo, "tasks": len(tasks), "seconds": time.perf_counter() - t0}


def _has_dashboard() -> bool:
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return False
    return True


def _bar(total: int, stream):
    from tqdm import tqdm
    return tqdm(total=total, unit="case", desc="campaign", file=stream, smoothing=0.1, mininterval=0.5)
