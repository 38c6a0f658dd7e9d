"""One campaign case end to end: its design, plant and inputs, the compiled run, the metrics row.

A case is built (:class:`Built`, what :mod:`aofc_rt.studies.r50.loop` flies) and flown in batches
through the compiled closed loop (:func:`aofc_rt.studies.r50.loop.fly`); ``loop.simulate`` flies
one through ``aofc_rt.sim.run`` on the Python ``r50.Plant`` (the reference path, the same bits).
Both give a ``sim.run``-style output, so :func:`row` measures either with
``studies.r50.evaluation.evaluate``. Nothing here imports Dask or pyarrow.
"""
from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from .. import metrics as _metrics
from .. import r50 as _r50
from ..studies.r50 import cases as _cases
from ..studies.r50 import evaluation as _evaluation
from ..studies.r50 import loop as _loop
from . import spec as _spec
from .spec import Spec

__all__ = ["Built", "build", "row", "run_cases", "run_task", "METRICS", "BATCH", "FLY_BYTES", "batch_size"]

#: Cases per call of the compiled loop at most, and the memory a batch may hold (each case at most
#: ``spec.BYTES_PER_SAMPLE`` a sample): they bound the memory of one call's arrays.
BATCH = 16
FLY_BYTES = 256 * 2 ** 20

#: The metric columns of a row (floats; NaN where a run has none) and ``state``, ``error``.
METRICS = ("rms_e_hedged_deg", "rms_e_unhedged_deg", "rms_e_hedged_away_deg", "max_residual_p2p_deg",
           "max_overshoot", "max_settling_s", "limits_position", "limits_rate", "limits_either",
           "projected_fraction", "max_W", "max_V", "corr_v_ad_Delta_away", "nrms_v_ad_Delta_away")


@functools.lru_cache(maxsize=64)
def _design(base: str, md: float, mq: float, adaptive: bool, hedge: bool, rate_hz: float):
    return _cases.DESIGNS[base](md_hat_ratio=md, mq_hat_ratio=mq, adaptive=adaptive, hedge=hedge, rate_hz=rate_hz)


class Built:
    """A case made ready to fly: design, plant, command samples and sensor noise (or None).

    It has what :func:`aofc_rt.studies.r50.loop.fly` and ``loop.simulate`` read.
    """

    def __init__(self, spec: Spec, case: dict):
        self.case = case
        self.error: str | None = None
        self.design: Any = None
        self.plant: Any = None
        try:
            self.design = _design(case["base"], case["design.md_hat_ratio"], case["design.mq_hat_ratio"],
                                  case["adaptive"], case["hedge"], spec.rate_hz)
            coef = {k.split(".", 1)[1]: case[k] for k in case if k.startswith("plant.") and
                    k.split(".", 1)[1] in _r50.COEFFICIENTS}
            self.plant_kwargs = {"dt": self.design.dt, "substeps": spec.substeps, "tau": case["plant.tau"],
                                 "T_D": case["plant.T_D"], "pos_limit": case["plant.pos_limit"],
                                 "rate_limit": case["plant.rate_limit"], "coefficients": coef}
            self.plant = _r50.Plant(**self.plant_kwargs)     # its numbers: never stepped here
        except ValueError as exc:            # e.g. M̂δ below the contraction bound (eq. 22)
            self.error = str(exc)
            return
        self.n = int(round(spec.duration / self.design.dt))
        if case["command.amplitude_deg"] * _r50.DEG == 0.0:     # no step: nothing to measure
            self.error = f"command.amplitude_deg: gives no step, got {case['command.amplitude_deg']!r}"
            return
        self.command = _r50.paper_command(case["command.amplitude_deg"] * _r50.DEG, case["command.t_on"],
                                          case["command.hold"])
        dt = self.design.dt
        self.y_com = self.command.samples(np.arange(self.n) * dt)    # sim.run's command(k * dt)
        self.sensors: tuple | None = None
        self.noise: Any = None
        self.bias: Any = None
        if spec.noisy:
            std = (case["sensors.theta_noise"], case["sensors.q_noise"])
            bias = (case["sensors.theta_bias"], case["sensors.q_bias"])
            self.sensors = (std, bias, spec.noise_seed(case["sample"]))
            self.noise = _loop.noise(std, self.sensors[2], self.n)
            self.bias = np.array(bias)

    def r50_case(self) -> _cases.Case:
        """The case as a ``studies.r50.cases.Case`` (what ``evaluate`` reads: labels and the amplitude)."""
        c = self.case
        return _cases.Case(f"case {c['case']}", c["base"],
                           {"md_hat_ratio": c["design.md_hat_ratio"], "mq_hat_ratio": c["design.mq_hat_ratio"],
                            "adaptive": c["adaptive"], "hedge": c["hedge"]},
                           {}, c["command.amplitude_deg"], self.n * self.design.dt if self.design else math.nan)


def build(spec: Spec, case: dict) -> Built:
    return Built(spec, case)


def _f(x) -> float:
    return math.nan if x is None else float(x)


def row(spec: Spec, b: Built, out: dict | None) -> dict:
    """The case's inputs and metrics (``studies.r50.evaluation.evaluate`` of ``out``), flat."""
    r = dict(b.case)
    r.update({k: math.nan for k in METRICS})
    r["error"] = b.error or ""
    if out is None:
        r["state"] = "infeasible"
        return r
    if not _metrics.residual_oscillation(out)[1:]:
        # A hold of 1 s that rounds to fewer samples, or a run that ends a second after t_on, leaves
        # no hold after the first step to measure: the case cannot be evaluated (not a crash of the run).
        r["state"] = "infeasible"
        r["error"] = "command: no hold after the first step lasts the 1 s its residual oscillation is measured over"
        return r
    ev = _evaluation.evaluate(b.r50_case(), b.design, out)
    r["state"] = ev["state"]
    r["projected_fraction"] = ev["projected_fraction"]
    if ev["state"] == "diverged":
        return r
    for k in ("rms_e_hedged_deg", "rms_e_unhedged_deg", "rms_e_hedged_away_deg", "max_residual_p2p_deg",
              "max_overshoot"):
        r[k] = _f(ev[k])
    settle = [s["theta"]["settling_s"] for s in ev["steps"]]
    r["max_settling_s"] = math.inf if any(s is None for s in settle) else max(settle, default=math.nan)
    for k in ("position", "rate", "either"):
        r[f"limits_{k}"] = ev["limits"][k]
    r["max_W"] = max((w["W_max"] for w in ev["weights"]), default=math.nan)
    r["max_V"] = max((w["V_max"] for w in ev["weights"]), default=math.nan)
    r["corr_v_ad_Delta_away"] = _f(ev["v_ad_vs_Delta"]["corr_away"])
    r["nrms_v_ad_Delta_away"] = _f(ev["v_ad_vs_Delta"]["nrms_away"])
    return r


def batch_size(spec: Spec) -> int:
    """Cases flown (and held) at once: :data:`BATCH`, fewer where a case's samples make that more
    than :data:`FLY_BYTES`, at least one (a case is at most ``MAX_SAMPLES`` samples)."""
    per_case = _spec.BYTES_PER_SAMPLE * _spec.samples(spec.duration, spec.rate_hz)
    return max(1, min(BATCH, FLY_BYTES // per_case))


def run_cases(spec: Spec, cases: Iterable[dict], *, keep: bool = False):
    """Rows (and, with ``keep``, outputs) of ``cases`` through the compiled loop, in order.

    The cases are built and flown :func:`batch_size` at a time (each batch grouped by design
    dimensions), so without ``keep`` a task's memory is one batch's and its rows.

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
    groups: dict[tuple, list[int]] = {}
    for i, b in enumerate(built):
        if b.error is None:
            groups.setdefault((b.n, b.design.dims), []).append(i)
    for idx in groups.values():
        for i, o in zip(idx, _loop.fly([built[i] for i in idx])):
            outs[i] = o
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
