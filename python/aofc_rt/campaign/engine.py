"""One campaign case end to end: the scenario's flight, the run, the metrics row.

A case is built by the spec's scenario (:mod:`.scenario`), flown in batches through the scenario's
compiled loop where it has one (``r50``, ``linear``), else one by one through
:func:`aofc_rt.sim.run` (:func:`simulate`, also the path ``rerun`` takes), and scored by the
scenario into a flat row. Nothing here imports Dask or pyarrow.
"""
from __future__ import annotations

import itertools
import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from .. import sim as _sim
from . import spec as _spec
from .scenario import STATES
from .scenarios.r50 import METRICS, Built
from .spec import Spec

__all__ = ["Built", "Infeasible", "build", "row", "simulate", "run_cases", "run_task", "METRICS", "BATCH",
           "FLY_BYTES", "batch_size"]

#: Cases per call of the compiled loop at most, and the memory a batch may hold (each case at most
#: ``spec.BYTES_PER_SAMPLE`` a sample): they bound the memory of one call's arrays.
BATCH = 16
FLY_BYTES = 256 * 2 ** 20


class Infeasible:
    """A case its scenario cannot build: ``error`` says why."""

    def __init__(self, case: dict, error: str):
        self.case, self.error = case, error


def build(spec: Spec, case: dict) -> Any:
    """The scenario's flight of ``case`` (with ``case`` and ``error`` set), or :class:`Infeasible`."""
    try:
        b = spec.scenario.build(case)
    except ValueError as exc:
        return Infeasible(case, str(exc) or type(exc).__name__)
    if getattr(b, "error", None):
        return b
    if not hasattr(b, "case"):
        b.case = case
    if not hasattr(b, "error"):
        b.error = None
    return b


def simulate(spec: Spec, b) -> dict:
    """Fly a built case through ``sim.run`` (the scenario's ``simulate`` where it has one): the plant
    is consumed. Adds ``y_true`` when the plant keeps its true output (``truth``)."""
    own = getattr(spec.scenario, "simulate", None)
    if own is not None:
        return own(b)
    design, plant, command, duration = b
    out = _sim.run(design, plant=plant, command=command, duration=duration)
    truth = getattr(plant, "truth", None)
    if truth is not None:
        out["y_true"] = np.asarray(truth[:len(out["t"])], dtype=float)
    return out


def row(spec: Spec, b, out: dict | None) -> dict:
    """The case's inputs and the scenario's score of ``out``, flat (``state``, ``error`` and every metric)."""
    r = dict(b.case)
    r.update({k: math.nan for k in spec.scenario.metrics})
    r["error"] = b.error or ""
    if out is None:
        r["state"] = "infeasible"
        return r
    scored = dict(spec.scenario.score({**out, "flight": b}))
    state = scored.pop("state", None)
    if state not in STATES:
        raise ValueError(f"scenario {spec.scenario_name!r}: score gave state {state!r}, not one of {', '.join(STATES)}")
    r["state"] = state
    r["error"] = str(scored.pop("error", r["error"]))
    for k, v in scored.items():
        if k not in spec.scenario.metrics:
            raise ValueError(f"scenario {spec.scenario_name!r}: score gave {k!r}, not one of its metrics")
        r[k] = math.nan if v is None else float(v)
    return r


def batch_size(spec: Spec) -> int:
    """Cases flown (and held) at once: :data:`BATCH`, fewer where a case's samples make that more
    than :data:`FLY_BYTES`, at least one (a case is at most ``MAX_SAMPLES`` samples)."""
    per_case = _spec.BYTES_PER_SAMPLE * _spec.samples(spec.duration, spec.rate_hz)
    return max(1, min(BATCH, FLY_BYTES // per_case))


def run_cases(spec: Spec, cases: Iterable[dict], *, keep: bool = False):
    """Rows (and, with ``keep``, outputs) of ``cases``, in order.

    The cases are built and flown :func:`batch_size` at a time, so without ``keep`` a task's memory
    is one batch's and its rows.

    Examples
    --------
    >>> from aofc_rt import campaign
    >>> s = campaign.load("examples/campaigns/r50.toml")                 # doctest: +SKIP
    >>> [r["state"] for r in run_cases(s, [s.case(i) for i in range(2)])]  # doctest: +SKIP
    ['stable', 'stable']
    """
    rows: list[dict] = []
    kept: list[dict | None] = []
    size = batch_size(spec)
    it = iter(cases)
    while chunk := list(itertools.islice(it, size)):
        r, o = _run_batch(spec, chunk)
        rows += r
        if keep:
            kept += o
        del o                                   # this batch's outputs, unless kept, before the next
    return (rows, kept) if keep else rows


def _run_batch(spec: Spec, cases: list[dict]) -> tuple[list[dict], list[dict | None]]:
    built = [build(spec, c) for c in cases]
    outs: list[dict | None] = [None] * len(built)
    ok = [i for i, b in enumerate(built) if not b.error]
    fly = getattr(spec.scenario, "fly", None)
    if fly is not None and ok:
        for i, o in zip(ok, fly([built[i] for i in ok])):
            outs[i] = o
    else:
        for i in ok:
            outs[i] = simulate(spec, built[i])
    return [row(spec, b, o) for b, o in zip(built, outs)], outs


def run_task(spec_text: str, source: str, start: int, stop: int, version: str | None = None) -> list[dict]:
    """Cases ``start`` to ``stop - 1`` of the spec with this text: what a Dask task runs.

    ``version``: the client's ``aofc_rt.__version__``; a worker with another refuses (RuntimeError),
    since another version may not give the same bits.
    """
    from .. import __version__
    from .spec import loads
    if version is not None and version != __version__:
        raise RuntimeError(f"campaign: this worker has aofc_rt {__version__}, the client {version}")
    spec = loads(spec_text, source)
    return run_cases(spec, (spec.case(i) for i in range(start, stop)))
