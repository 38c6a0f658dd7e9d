"""One campaign case end to end: its design, plant and inputs, the compiled run, the metrics row.

:func:`fly` runs cases through the compiled closed loop (``_core.fly_r50``: the controller and
the R-50 plant in C++, a batch with the GIL released); :func:`simulate` runs one case through
``aofc_rt.sim.run`` on the Python ``r50.Plant`` (the reference path, the same bits). Both give a
``sim.run``-style output, so :func:`row` measures either with ``r50.evaluation.evaluate``.
Nothing here imports Dask or pyarrow.
"""
from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from .. import _core, sim
from .. import metrics as _metrics
from .. import r50 as _r50
from ..r50 import cases as _cases
from ..r50 import evaluation as _evaluation
from . import spec as _spec
from .spec import Spec

__all__ = ["Built", "build", "fly", "simulate", "row", "run_cases", "run_task", "METRICS", "Sensors", "BATCH",
           "FLY_BYTES", "batch_size"]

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
    """A case made ready to fly: design, plant, command samples and sensor noise (or None)."""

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
        self.noise: Any = None
        self.bias: Any = None
        if spec.noisy:
            z = spec.noise_rng(case["sample"]).standard_normal((self.n, 2))
            self.noise = z * np.array([case["sensors.theta_noise"], case["sensors.q_noise"]])
            self.bias = np.array([case["sensors.theta_bias"], case["sensors.q_bias"]])

    def r50_case(self) -> _cases.Case:
        """The case as an ``r50.cases.Case`` (what ``evaluate`` reads: labels and the amplitude)."""
        c = self.case
        return _cases.Case(f"case {c['case']}", c["base"],
                           {"md_hat_ratio": c["design.md_hat_ratio"], "mq_hat_ratio": c["design.mq_hat_ratio"],
                            "adaptive": c["adaptive"], "hedge": c["hedge"]},
                           {}, c["command.amplitude_deg"], self.n * self.design.dt if self.design else math.nan)


def build(spec: Spec, case: dict) -> Built:
    return Built(spec, case)


class Sensors:
    """A plant's measurements with a bias and a noise sample per controller sample (sim.Plant).

    Measurement k is ``(theta + bias[0]) + noise[k, 0]`` and ``(q + bias[1]) + noise[k, 1]``, as
    ``aofc/sim/closed_loop.hpp``; ``delta`` and ``inversion_error`` are the plant's own.
    """

    def __init__(self, plant, noise: np.ndarray, bias: np.ndarray):
        self.plant, self.dt = plant, plant.dt
        self._noise = [tuple(float(v) for v in r) for r in noise]
        self._bias = (float(bias[0]), float(bias[1]))
        self._k = 0

    def _measure(self):
        th, q = self.plant.y
        nz = self._noise[min(self._k, len(self._noise) - 1)]   # the last step's is never read
        return th + self._bias[0] + nz[0], q + self._bias[1] + nz[1]

    @property
    def y(self):
        return self._measure()

    @property
    def delta(self):
        return self.plant.delta

    def step(self, u):
        self.plant.step(u)
        self._k += 1
        return self._measure()

    def inversion_error(self, u, design):
        return self.plant.inversion_error(u, design)


def _inputs(b: Built) -> dict:
    p = b.plant
    return {"A": p.A, "B": p.B, "Phi": p._Phi, "G0": p._G0, "G1": p._G1, "x0": p.x, "h": p.h, "tau": p.tau,
            "pos_limit": p.pos_limit, "rate_limit": p.rate_limit, "substeps": p.substeps, "n_delay": p.n_delay}


def _with_time(out: dict, b: Built) -> dict:
    out["t"] = np.arange(b.n) * b.design.dt          # sim.run's k * dt, the same bits
    out["y_com"] = b.y_com
    out["theta"], out["q"] = out["y"], np.ascontiguousarray(out["ybar"][:, 0])
    return out


def fly(built: Sequence[Built]) -> list[dict]:
    """The compiled runs of ``built`` (feasible, all of one duration and design dimensions).

    Returns one ``sim.run``-style output per case (plus ``u_cmd``, ``nn_gain``).

    Examples
    --------
    >>> from aofc_rt import campaign
    >>> s = campaign.loads('[[designs]]\\nname = "paper"\\n')
    >>> out = fly([build(s, s.case(0))])[0]
    >>> out["y"].shape, out["W"].shape
    ((2600,), (2600, 6))
    """
    if not built:
        return []
    n = built[0].n
    keys = ("A", "B", "Phi", "G0", "G1", "x0", "h", "tau", "pos_limit", "rate_limit", "substeps", "n_delay")
    ins = [_inputs(b) for b in built]
    plant = {k: np.array([i[k] for i in ins], dtype=float) for k in keys}
    inv = np.array([[b.design.info[k] for k in ("p", "Mq_hat", "Md_hat", "tau_hat")] for b in built])
    y_com = np.stack([b.y_com for b in built])
    noisy = built[0].noise is not None
    noise = np.stack([b.noise for b in built]) if noisy else None
    bias = np.stack([b.bias for b in built]) if noisy else None
    res = _core.fly_r50([b.design for b in built], plant, y_com, inv, noise, bias)
    outs = []
    for i, b in enumerate(built):
        assert b.n == n
        outs.append(_with_time({k: v[i] for k, v in res.items()}, b))
    return outs


def simulate(b: Built) -> dict:
    """The same run through ``aofc_rt.sim.run`` on a new ``r50.Plant`` (and :class:`Sensors`).

    Examples
    --------
    >>> from aofc_rt import campaign
    >>> s = campaign.loads('[[designs]]\\nname = "paper"\\n')
    >>> b = build(s, s.case(0))
    >>> bool((simulate(b)["y"] == fly([b])[0]["y"]).all())
    True
    """
    fresh = _r50.Plant(**b.plant_kwargs)
    plant = fresh if b.noise is None else Sensors(fresh, b.noise, b.bias)
    return sim.run(b.design, duration=b.n * b.design.dt, command=b.command, plant=plant)


def _f(x) -> float:
    return math.nan if x is None else float(x)


def row(spec: Spec, b: Built, out: dict | None) -> dict:
    """The case's inputs and metrics (``r50.evaluation.evaluate`` of ``out``), flat."""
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
        for i, o in zip(idx, fly([built[i] for i in idx])):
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
