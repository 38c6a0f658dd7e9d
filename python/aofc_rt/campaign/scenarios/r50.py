"""The ``r50`` scenario: the R-50 pitch study's cases in its compiled closed loop.

A case is built (:class:`Built`, what :mod:`aofc_rt.studies.r50.loop` flies) and flown in batches
through the compiled closed loop (:func:`aofc_rt.studies.r50.loop.fly`); ``loop.simulate`` flies
one through ``aofc_rt.sim.run`` on the Python ``r50.Plant`` (the reference path, the same bits).
Both give a ``sim.run``-style output, which :meth:`R50.score` measures with
``studies.r50.evaluation.evaluate``.
"""
from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from ... import metrics as _metrics
from ... import r50 as _r50
from ...studies.r50 import cases as _cases
from ...studies.r50 import evaluation as _evaluation
from ...studies.r50 import loop as _loop
from .. import spec as _spec
from ..scenario import noise_seed, step_check

__all__ = ["R50", "Built", "METRICS"]

#: The metric columns of a row (floats; NaN where a run has none).
METRICS = ("rms_e_hedged_deg", "rms_e_unhedged_deg", "rms_e_hedged_away_deg", "max_residual_p2p_deg",
           "max_overshoot", "max_settling_s", "limits_position", "limits_rate", "limits_either",
           "projected_fraction", "max_W", "max_V", "corr_v_ad_Delta_away", "nrms_v_ad_Delta_away")


@functools.lru_cache(maxsize=64)
def _design(base: str, md: float, mq: float, adaptive: bool, hedge: bool, rate_hz: float):
    return _cases.DESIGNS[base](md_hat_ratio=md, mq_hat_ratio=mq, adaptive=adaptive, hedge=hedge, rate_hz=rate_hz)


class Built:
    """A case made ready to fly: design, plant, command samples and sensor noise (or None).

    It has what :func:`aofc_rt.studies.r50.loop.fly` and ``loop.simulate`` read, and the
    scenario protocol's ``(design, plant, command, duration)``; ``error`` says why a case cannot fly.
    """

    def __init__(self, scenario: R50, case: dict):
        self.case = case
        self.error: str | None = None
        self.design: Any = None
        self.plant: Any = None
        self.duration = scenario.settings["duration"]
        try:
            self.design = _design(case["base"], case["design.md_hat_ratio"], case["design.mq_hat_ratio"],
                                  case["adaptive"], case["hedge"], scenario.settings["rate_hz"])
            coef = {k.split(".", 1)[1]: case[k] for k in case if k.startswith("plant.") and
                    k.split(".", 1)[1] in _r50.COEFFICIENTS}
            self.plant_kwargs = {"dt": self.design.dt, "substeps": scenario.settings["substeps"],
                                 "tau": case["plant.tau"], "T_D": case["plant.T_D"],
                                 "pos_limit": case["plant.pos_limit"], "rate_limit": case["plant.rate_limit"],
                                 "coefficients": coef}
            self.plant = _r50.Plant(**self.plant_kwargs)     # its numbers: never stepped here
        except ValueError as exc:            # e.g. M̂δ below the contraction bound (eq. 22)
            self.error = str(exc)
            return
        self.n = int(round(self.duration / self.design.dt))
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
        if scenario.noisy:
            std = (case["sensors.theta_noise"], case["sensors.q_noise"])
            bias = (case["sensors.theta_bias"], case["sensors.q_bias"])
            self.sensors = (std, bias, scenario.noise_seed(case["sample"]))
            self.noise = _loop.noise(std, self.sensors[2], self.n)
            self.bias = np.array(bias)

    def __iter__(self):
        return iter((self.design, self.plant, getattr(self, "command", None), self.duration))

    def r50_case(self) -> _cases.Case:
        """The case as a ``studies.r50.cases.Case`` (what ``evaluate`` reads: labels and the amplitude)."""
        c = self.case
        return _cases.Case(f"case {c['case']}", c["base"],
                           {"md_hat_ratio": c["design.md_hat_ratio"], "mq_hat_ratio": c["design.mq_hat_ratio"],
                            "adaptive": c["adaptive"], "hedge": c["hedge"]},
                           {}, c["command.amplitude_deg"], self.n * self.design.dt if self.design else math.nan)


def _f(x) -> float:
    return math.nan if x is None else float(x)


class R50:
    """The R-50 study's cases (:mod:`aofc_rt.campaign.spec` lists its parameters and design keys)."""

    parameters = _spec.R50_PARAMETERS
    design_keys = _spec.DESIGN_KEYS
    tables: tuple[str, ...] = ()
    metrics = METRICS
    worst = "max_residual_p2p_deg"
    defaults = {"duration": 13.0, "rate_hz": 200.0}

    def __init__(self, settings: dict | None = None):
        self.settings = settings or {}

    def configure(self, tables, settings) -> R50:
        return R50(dict(settings))

    @property
    def noisy(self) -> bool:
        """Whether any sensor parameter is dispersed (then every case's measurements carry noise)."""
        return any(n.startswith("sensors.") for n in self.settings.get("dispersed", ()))

    def noise_seed(self, sample: int) -> np.random.SeedSequence:
        return noise_seed(self.settings["seed"], sample, self.parameters)

    def check(self, settings, supports) -> str:
        return step_check(self.parameters, settings, supports)

    def build(self, case: dict) -> Built:
        return Built(self, case)

    def fly(self, flights: list[Built]) -> list[dict]:
        """The compiled runs, grouped by length and design dimensions, in order."""
        outs: list[Any] = [None] * len(flights)
        groups: dict[tuple, list[int]] = {}
        for i, b in enumerate(flights):
            groups.setdefault((b.n, b.design.dims), []).append(i)
        for idx in groups.values():
            for i, o in zip(idx, _loop.fly([flights[i] for i in idx])):
                outs[i] = o
        return outs

    def simulate(self, b: Built) -> dict:
        """The case through ``sim.run`` on a new ``r50.Plant`` (the same bits as :meth:`fly`)."""
        return _loop.simulate(b)

    def score(self, out: dict) -> dict:
        """``studies.r50.evaluation.evaluate`` of the case, flat."""
        b = out["flight"]
        r: dict[str, Any] = {}
        if not _metrics.residual_oscillation(out)[1:]:
            # A hold of 1 s that rounds to fewer samples, or a run that ends a second after t_on, leaves
            # no hold after the first step to measure: the case cannot be evaluated (not a crash of the run).
            return {"state": "infeasible",
                    "error": "command: no hold after the first step lasts the 1 s its residual oscillation "
                             "is measured over"}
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
