"""The ``jsbsim`` scenario: any aircraft :class:`aofc_rt.jsbsim.Plant` accepts, flown in pitch.

The spec names the aircraft, its trim condition and the command's nominal steps::

    scenario = "jsbsim"

    [jsbsim]
    aircraft = "c172p"       # any the adapter reads (aofc_rt.jsbsim.from_xml) or one registered
    airspeed_kt = 100.0
    altitude_ft = 5000.0
    fdm_rate_hz = 500.0
    [step]                   # +amplitude, 0, -amplitude, 0 [rad] from t_on, each held hold s
    amplitude = 0.0349

Each design (``[[designs]]``: ``adaptive``, ``hedge``, ``adaptation``, ``bandwidth``,
``amplitude``, 0 for the recipe's choices) is :func:`aofc_rt.design.for_plant` of the aircraft's
identified model (:func:`aofc_rt.jsbsim.identify`) and actuator, made once per process. Each case
trims a new ``jsbsim.Plant`` with its dispersed numbers and flies it through ``sim.run`` (behind
:class:`aofc_rt.sim.Sensors` when the spec disperses a sensor parameter). Parameters, in the order
of the seeds: ``plant.effectiveness``, ``plant.tau`` [s], ``plant.rate`` [rad/s],
``plant.delay_factor``, ``plant.cg_shift_in`` [in], ``sensors.theta_noise``, ``sensors.q_noise``,
``sensors.theta_bias``, ``sensors.q_bias``, ``command.amplitude`` [rad], ``command.t_on``,
``command.hold``. A case whose trim fails is infeasible, with JSBSim's reason.
"""
from __future__ import annotations

import functools
import math
import warnings
from typing import Any

from ... import design as _design
from ... import jsbsim as _jsbsim
from ... import r50 as _r50
from ... import sim as _sim
from .. import spec as _spec
from ..scenario import Flight, Parameter, noise_seed, numbers
from .linear import RecipeScenario

__all__ = ["JSBSim"]

_TRIM: dict[str, Any] = {"aircraft": "c172p", "airspeed_kt": 100.0, "altitude_ft": 5000.0, "fdm_rate_hz": 500.0}
_STEP = {"amplitude": 2 * _r50.DEG, "t_on": 1.0, "hold": 4.0}
_NONNEG = Parameter(0.0, low=0.0)


@functools.lru_cache(maxsize=16)
def _recipe(trim: tuple, rate_hz: float, options: tuple) -> _design.Design:
    """for_plant of the aircraft's identified model and actuator, once per process."""
    p0 = _jsbsim.Plant(rate_hz=rate_hz, **dict(trim))
    opts = dict(options)
    return _design.for_plant(_jsbsim.identify(p0).airframe, _jsbsim.actuator(p0), rate_hz,
                             adaptive=opts["adaptive"], hedge=opts["hedge"], adaptation=opts["adaptation"],
                             bandwidth=opts["bandwidth"] or None, amplitude=opts["amplitude"])


def trim_table(tables, fail) -> dict[str, Any]:
    """The ``[jsbsim]`` table (aircraft and trim condition) with its defaults, each key checked."""
    trim: dict[str, Any] = dict(_TRIM)
    for key, val in dict(tables.get("jsbsim", {})).items():
        if key not in _TRIM:
            fail("jsbsim", f"{key}: unknown key; known: {', '.join(_TRIM)}")
        if key == "aircraft":
            if not isinstance(val, str):
                fail("jsbsim", f"aircraft: must be a name, got {val!r}")
        elif isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
            fail("jsbsim", f"{key}: must be a finite number, got {val!r}")
        trim[key] = val
    return trim


class JSBSim(RecipeScenario):
    """The ``jsbsim`` scenario (see the module)."""

    tables = ("jsbsim", "step")

    def __init__(self, trim: dict | None = None, step: dict | None = None, settings: dict | None = None,
                 airframe: Any = None):
        self.trim: dict[str, Any] = dict(trim or _TRIM)
        self.step = dict(step or _STEP)
        self.settings = dict(settings or {})
        tau, rate = (airframe.tau, airframe.rate) if airframe is not None else (0.05, 1.0)
        p: dict[str, Parameter] = {
            "plant.effectiveness": Parameter(1.0, low=0.0, strict=True),
            "plant.tau": Parameter(float(tau), "s", low=0.0, strict=True),
            "plant.rate": Parameter(float(rate), "rad/s", low=0.0, strict=True),
            "plant.delay_factor": Parameter(1.0, low=0.0, strict=True),
            "plant.cg_shift_in": Parameter(0.0, "in"),
            "sensors.theta_noise": _NONNEG, "sensors.q_noise": _NONNEG,
            "sensors.theta_bias": Parameter(0.0, "rad"), "sensors.q_bias": Parameter(0.0, "rad/s"),
            "command.amplitude": Parameter(self.step["amplitude"], "rad")}
        for k in ("t_on", "hold"):
            p[f"command.{k}"] = Parameter(self.step[k], "s", low=1.0, why=_spec.HOLD_WHY)
        self.parameters = p

    def configure(self, tables, settings) -> JSBSim:
        def fail(table, msg):
            raise ValueError(f"[{table}] {msg}")

        trim = trim_table(tables, fail)
        try:
            af = _jsbsim.airframe(trim["aircraft"])
        except ValueError as exc:                  # AirframeError: what is missing and how to add it
            fail("jsbsim", f"aircraft: {exc}")
        step = numbers("step", tables.get("step", {}), _STEP)
        return JSBSim(trim, step, dict(settings), af)._designs_checked(fail)

    def _made(self, options: tuple) -> _design.Design:
        return _recipe(tuple(sorted(self.trim.items())), float(self.settings["rate_hz"]), options)

    def build(self, case: dict) -> Flight:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", _design.DesignWarning)    # the design's, not each case's
            dsg = self.design(case)
        plant: Any = _jsbsim.Plant(rate_hz=float(self.settings["rate_hz"]), tau=case["plant.tau"],
                                   rate=case["plant.rate"], effectiveness=case["plant.effectiveness"],
                                   delay_factor=case["plant.delay_factor"], cg_shift_in=case["plant.cg_shift_in"],
                                   **self.trim)
        limits = plant.pos_limits
        if any(n.startswith("sensors.") for n in self.settings.get("dispersed", ())):
            seed = noise_seed(self.settings["seed"], case["sample"], self.parameters)
            plant = _sim.Sensors(plant, (case["sensors.theta_noise"], case["sensors.q_noise"]),
                                 (case["sensors.theta_bias"], case["sensors.q_bias"]), seed)
        amp = case["command.amplitude"]
        if amp == 0.0:
            raise ValueError(f"command.amplitude: gives no step, got {amp!r}")
        command = _r50.paper_command(amp, case["command.t_on"], case["command.hold"])
        return Flight(dsg, plant, command, float(self.settings["duration"]),
                      info={"amplitude": amp, "pos_limits": limits, "rate": case["plant.rate"]})

