"""The ``linear`` scenario: your airframe as a state-space model behind your actuator.

The spec gives the model and the actuator, and the command's nominal steps::

    scenario = "linear"

    [model]                  # continuous time, from the surface (relative to trim) to [y, ybar...]
    A = [[-1.2, 1.0, 0.0], [-6.0, -1.8, 0.0], [0.0, 1.0, 0.0]]
    B = [0.0, -9.0, 0.0]     # a column, as one list or as rows of one
    C = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]
    outputs = ["theta", "q"] # names of y and each ybar (default y, ybar1, ...): the sensor parameters'
    [actuator]               # aofc_rt.design.Actuator: lag [s], delay [s], rate [unit/s], travel about trim
    tau = 0.05
    delay = 0.01
    rate = 1.0
    pos_min = -0.4
    pos_max = 0.3
    [step]                   # the command: +amplitude, 0, -amplitude, 0 from t_on, each held hold s
    amplitude = 0.0873
    t_on = 1.0
    hold = 4.0

Each design (``[[designs]]``: ``adaptive``, ``hedge``, ``adaptation``, ``bandwidth`` and
``amplitude``, 0 for the recipe's choice and the step's amplitude) is
:func:`aofc_rt.design.for_plant` of the nominal model and actuator, made once per process; each
case flies :class:`aofc_rt.sim.LinearPlant` with its dispersed numbers in the compiled linear loop
(:mod:`aofc_rt.studies.linear_loop`, the same bits as ``sim.run``). Parameters, in the order of the
seeds: ``plant.effectiveness``, ``plant.tau``, ``plant.delay``, ``plant.rate``, ``plant.pos_min``,
``plant.pos_max``, every matrix entry ``plant.A_i_j``, ``plant.B_i``, ``plant.C_i_j``, then for each
output ``sensors.NAME_noise`` and ``sensors.NAME_bias``, then ``command.amplitude``,
``command.t_on`` and ``command.hold``.
"""
from __future__ import annotations

import functools
import math
import warnings
from typing import Any

import numpy as np
import scipy.signal

from ... import design as _design
from ... import metrics as _metrics
from ... import r50 as _r50
from ... import sim as _sim
from ...spec import Status
from .. import spec as _spec
from ..scenario import Flight, Parameter, noise_seed, numbers, step_check

__all__ = ["Linear", "RecipeScenario", "score_tracking", "METRICS", "DESIGN_KEYS"]

#: The metric columns (y's units: rad for an attitude; the surface's per second for rates).
METRICS = ("rms_e", "rms_e_away", "rms_e_unhedged_away", "max_residual_p2p", "hold_rate_rms",
           "limits_position", "limits_rate", "limits_either", "projected_fraction", "max_W", "max_V")
#: A [[designs]] table's keys and defaults: for_plant's; 0 for bandwidth and amplitude: the recipe's
#: choice and the step's amplitude.
DESIGN_KEYS: dict[str, Any] = {"adaptive": True, "hedge": True, "adaptation": "observer", "bandwidth": 0.0,
                               "amplitude": 0.0}
_ACTUATOR = ("tau", "delay", "rate", "pos_min", "pos_max")
_STEP = {"amplitude": 5 * _r50.DEG, "t_on": 1.0, "hold": 4.0}
_NONNEG = Parameter(0.0, low=0.0)


def _matrix(field: str, v, fail) -> tuple[tuple[float, ...], ...]:
    try:
        a = np.atleast_2d(np.asarray(v, dtype=float))
    except (TypeError, ValueError):
        fail(field, "must be an array of rows of numbers")
    if a.ndim != 2 or a.size == 0 or not np.all(np.isfinite(a)):
        fail(field, f"must be an array of rows of finite numbers, got {v!r}")
    return tuple(tuple(float(x) for x in row) for row in a)


def score_tracking(out: dict, amplitude: float, pos_limits: tuple[float, float], rate: float) -> dict:
    """Metrics of a step-command run, judged on the true output ``y_true`` where the run has it.

    Tracking errors against the hedged reference model (``_away``: off the onsets'
    ``metrics.ONSET_WINDOW``), the largest residual peak-to-peak of the holds after the first step
    (``oscillating`` above 20 % of ``amplitude``), the RMS surface rate over the same samples (what
    sensor noise drives), the fractions of the run on the actuator's ``pos_limits`` and ``rate``
    (99 % of them), projection and the weights' largest entries.
    """
    o = dict(out)
    if "y_true" in out:
        o["y"] = out["y_true"]
    if _metrics.diverged(o):
        return {"state": "diverged"}
    osc = _metrics.residual_oscillation(o)[1:]
    if not osc:
        return {"state": "infeasible", "error": "command: no hold after the first step lasts the 1 s its residual "
                                                "oscillation is measured over"}
    away = _metrics.away_from_onsets(o)
    t, d = o["t"], o["delta"]
    rate_s = np.gradient(d, t)
    at_pos = (d <= 0.99 * pos_limits[0]) | (d >= 0.99 * pos_limits[1])
    at_rate = np.abs(rate_s) >= 0.99 * rate
    proj = (o["status"].astype(np.int64) & int(Status.W_PROJECTED | Status.V_PROJECTED)) != 0
    p2p = max(osc)
    return {"state": "oscillating" if p2p > 0.2 * abs(amplitude) else "stable",
            "rms_e": _metrics.rms_tracking_error(o), "rms_e_away": _metrics.rms_tracking_error(o, mask=away),
            "rms_e_unhedged_away": _metrics.rms_tracking_error(o, "y_rm_unhedged", mask=away),
            "max_residual_p2p": p2p,
            "hold_rate_rms": float(np.sqrt(np.mean(rate_s[away] ** 2))) if away.any() else math.nan,
            "limits_position": float(np.mean(at_pos)), "limits_rate": float(np.mean(at_rate)),
            "limits_either": float(np.mean(at_pos | at_rate)), "projected_fraction": float(np.mean(proj)),
            "max_W": float(np.max(np.abs(o["W"]))), "max_V": float(np.max(np.abs(o["V"])))}


@functools.lru_cache(maxsize=32)
def _recipe(A, B, C, actuator: _design.Actuator, rate_hz: float, options: tuple) -> _design.Design:
    """for_plant of the nominal model, once per process (its warnings once, as any design's)."""
    model = scipy.signal.StateSpace(np.array(A), np.array(B), np.array(C), np.zeros((len(C), 1)))
    opts = dict(options)
    return _design.for_plant(model, actuator, rate_hz, adaptive=opts["adaptive"], hedge=opts["hedge"],
                             adaptation=opts["adaptation"], bandwidth=opts["bandwidth"] or None,
                             amplitude=opts["amplitude"])


class RecipeScenario:
    """What ``linear`` and ``jsbsim`` share: the recipe's design keys, the ``[step]`` command and
    :func:`score_tracking`. A subclass has ``step``, ``settings``, ``parameters`` and ``_made(opts)``."""

    design_keys = DESIGN_KEYS
    metrics = METRICS
    worst = "max_residual_p2p"
    defaults = {"duration": 20.0, "rate_hz": 100.0}
    step: dict
    settings: dict
    parameters: dict

    def check(self, settings, supports) -> str:
        return step_check(self.parameters, settings, supports)

    def design(self, options: dict) -> _design.Design:
        """The design of a [[designs]] entry (0 for amplitude: the step's), made once per process."""
        opts = {k: options.get(k, v) for k, v in DESIGN_KEYS.items()}
        if not opts["amplitude"]:
            opts["amplitude"] = abs(self.step["amplitude"]) or None
        return self._made(tuple(sorted(opts.items())))

    def _made(self, options: tuple) -> _design.Design:
        raise NotImplementedError

    def _designs_checked(self, fail):
        """Every design of the spec made now: refused (or warned about) before any case runs."""
        for i, d in enumerate(self.settings.get("designs", ())):
            try:
                self.design(dict(d))
            except ValueError as exc:       # for_plant's refusal, a failed trim: named with its reason
                fail(f"designs.{i}", str(exc))
        return self

    def score(self, out: dict) -> dict:
        info = out["flight"].info
        return score_tracking(out, info["amplitude"], info["pos_limits"], info["rate"])


class Linear(RecipeScenario):
    """The ``linear`` scenario (see the module)."""

    tables = ("model", "actuator", "step")

    def __init__(self, A=((0.0, 1.0), (0.0, -1.0)), B=((0.0,), (1.0,)), C=((1.0, 0.0), (0.0, 1.0)),
                 outputs=("y", "ybar1"), actuator: dict | None = None, step: dict | None = None,
                 settings: dict | None = None):
        self.A, self.B, self.C, self.outputs = A, B, C, tuple(outputs)
        self.actuator = dict(actuator or {"tau": 0.05, "delay": 0.0, "rate": 1.0, "pos_min": -0.3, "pos_max": 0.3})
        self.step = dict(step or _STEP)
        self.settings = dict(settings or {})
        p: dict[str, Parameter] = {"plant.effectiveness": Parameter(1.0, low=0.0, strict=True)}
        act = self.actuator
        p["plant.tau"] = Parameter(act["tau"], "s", low=0.0, strict=True)
        p["plant.delay"] = Parameter(act["delay"], "s", low=0.0)
        p["plant.rate"] = Parameter(act["rate"], "1/s", low=0.0, strict=True)
        p["plant.pos_min"] = Parameter(act["pos_min"])
        p["plant.pos_max"] = Parameter(act["pos_max"], low=0.0, strict=True)
        for name, M in (("A", A), ("B", B), ("C", C)):
            for i, row in enumerate(M):
                for j, v in enumerate(row):
                    p[f"plant.{name}_{i}" if name == "B" else f"plant.{name}_{i}_{j}"] = Parameter(v)
        for name in self.outputs:
            p[f"sensors.{name}_noise"] = _NONNEG
            p[f"sensors.{name}_bias"] = Parameter(0.0)
        p["command.amplitude"] = Parameter(self.step["amplitude"])
        for k in ("t_on", "hold"):
            p[f"command.{k}"] = Parameter(self.step[k], "s", low=1.0, why=_spec.HOLD_WHY)
        self.parameters = p

    def configure(self, tables, settings) -> Linear:
        def fail(table, msg):
            raise ValueError(f"[{table}] {msg}")

        if "model" not in tables:
            fail("model", "missing: the linear scenario needs the airframe's A, B, C (and the actuator)")
        if "actuator" not in tables:
            fail("actuator", f"missing: the linear scenario needs {', '.join(_ACTUATOR)}")
        m = dict(tables["model"])
        for key in m:
            if key not in ("A", "B", "C", "D", "outputs"):
                fail("model", f"{key}: unknown key; known: A, B, C, D, outputs")
        for key in "ABC":
            if key not in m:
                fail("model", f"{key}: missing")
        A = _matrix("A", m["A"], lambda f, msg: fail("model", f"{f}: {msg}"))
        B = _matrix("B", m["B"], lambda f, msg: fail("model", f"{f}: {msg}"))
        if len(B) == 1 and len(B[0]) == len(A):          # one list: the column
            B = tuple((v,) for v in B[0])
        C = _matrix("C", m["C"], lambda f, msg: fail("model", f"{f}: {msg}"))
        n = len(A)
        if any(len(r) != n for r in A) or len(B) != n or any(len(r) != 1 for r in B) or any(len(r) != n for r in C):
            fail("model", f"A, B, C: must be (n, n), (n, 1), (m, n), got A {len(A)}x{len(A[0])}, B {len(B)}x"
                          f"{len(B[0])}, C {len(C)}x{len(C[0])}")
        if "D" in m:
            D = _matrix("D", m["D"], lambda f, msg: fail("model", f"{f}: {msg}"))
            if any(v != 0.0 for r in D for v in r):
                fail("model", "D: must be zero (the surface does not reach the outputs directly)")
        outputs = m.get("outputs", ["y"] + [f"ybar{i}" for i in range(1, len(C))])
        if (not isinstance(outputs, list) or len(outputs) != len(C) or len(set(outputs)) != len(outputs)
                or not all(isinstance(o, str) and o.isidentifier() for o in outputs)):
            fail("model", f"outputs: must be {len(C)} distinct names (one per row of C), got {outputs!r}")
        act = {}
        for key, val in dict(tables["actuator"]).items():
            if key not in _ACTUATOR:
                fail("actuator", f"{key}: unknown key; known: {', '.join(_ACTUATOR)}")
            if isinstance(val, bool) or not isinstance(val, (int, float)):
                fail("actuator", f"{key}: must be a number, got {val!r}")
            act[key] = float(val)
        for key in _ACTUATOR:
            if key not in act and key != "delay":
                fail("actuator", f"{key}: missing")
        act.setdefault("delay", 0.0)
        try:
            actuator = _design.Actuator(**act)
        except ValueError as exc:
            fail("actuator", str(exc).removeprefix("actuator."))
        step = numbers("step", tables.get("step", {}), _STEP)
        del actuator                      # checked; each design makes its own
        return Linear(A, B, C, outputs, act, step, dict(settings))._designs_checked(fail)

    def _made(self, options: tuple) -> _design.Design:
        act = _design.Actuator(**self.actuator)
        return _recipe(self.A, self.B, self.C, act, float(self.settings["rate_hz"]), options)

    def build(self, case: dict) -> Flight:
        with warnings.catch_warnings():
            # The recipe's warnings belong to the design, not to each case: shown once, when first made.
            warnings.simplefilter("ignore", _design.DesignWarning)
            dsg = self.design(case)
        A = [[case[f"plant.A_{i}_{j}"] for j in range(len(self.A))] for i in range(len(self.A))]
        B = [[case[f"plant.B_{i}"]] for i in range(len(self.A))]
        C = [[case[f"plant.C_{i}_{j}"] for j in range(len(self.A))] for i in range(len(self.C))]
        model = scipy.signal.StateSpace(np.array(A), np.array(B), np.array(C), np.zeros((len(C), 1)))
        act = _design.Actuator(**{k: case[f"plant.{k}"] for k in _ACTUATOR})
        noisy = any(n.startswith("sensors.") for n in self.settings.get("dispersed", ()))
        noise = [case[f"sensors.{o}_noise"] for o in self.outputs]
        bias = [case[f"sensors.{o}_bias"] for o in self.outputs]
        seed = noise_seed(self.settings["seed"], case["sample"], self.parameters)
        plant = _sim.LinearPlant(model, act, dsg.dt, substeps=int(self.settings["substeps"]),
                                 effectiveness=case["plant.effectiveness"], noise=noise if noisy else None,
                                 bias=bias, seed=seed)
        amp = case["command.amplitude"]
        if amp == 0.0:
            raise ValueError(f"command.amplitude: gives no step, got {amp!r}")
        command = _r50.paper_command(amp, case["command.t_on"], case["command.hold"])
        return Flight(dsg, plant, command, float(self.settings["duration"]),
                      info={"amplitude": amp, "pos_limits": (act.pos_min, act.pos_max), "rate": act.rate})

    def fly(self, flights: list[Flight]) -> list[dict]:
        from ...studies import linear_loop
        return linear_loop.fly(flights)
