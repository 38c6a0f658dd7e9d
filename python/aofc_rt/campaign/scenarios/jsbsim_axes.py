"""The ``jsbsim_axes`` scenario: a JSBSim aircraft in three axes, flying the coordinated turn.

The spec names the aircraft, its trim condition and the turn::

    scenario = "jsbsim_axes"

    [jsbsim]
    aircraft = "c172p"       # one whose elevator, aileron and rudder the adapter reads
    airspeed_kt = 100.0
    altitude_ft = 5000.0
    fdm_rate_hz = 500.0
    [turn]                   # jsbsim.coordinated_turn: bank [rad] and the pitch steps in it [rad]
    bank = 0.5236
    pitch = 0.0524

Each design (``[[designs]]``: ``adaptive``, ``hedge``, ``adaptation``, ``model``) is the three designs
:func:`aofc_rt.jsbsim.design` gives on ``Plant(aircraft, axes=("pitch", "roll", "yaw"))``,
nominal, made once per process. Each case trims a new plant with its dispersed numbers and flies the
turn through ``sim.run`` (a ``MultiController``). Parameters, in the order of the seeds: for each
surface (``_pitch``, ``_roll``, ``_yaw``) ``plant.effectiveness_AXIS``, ``plant.tau_AXIS`` [s] and
``plant.rate_AXIS`` [rad/s]; then ``plant.delay_factor``, ``plant.cg_shift_in`` [in],
``command.bank`` and ``command.pitch`` [rad]. No sensor noise (the study's noisy case is
:mod:`aofc_rt.studies.jsbsim_axes`').

Metrics: each channel's RMS error against its hedged reference model away from the onsets of any
channel's command (``rms_e_away_pitch``, ``_roll``, ``_yaw`` [rad]), the peak sideslip
``peak_beta`` [rad], the share of the run with any surface at 99 % of a position limit
(``limits_position``), of its rate limit (``limits_rate``) or either (``limits_either``), each
surface's RMS rate (``rate_rms_AXIS`` [rad/s]) and the largest weights. A case is ``diverged`` when
any channel is (:func:`aofc_rt.metrics.diverged`), else ``stable``.
"""
from __future__ import annotations

import functools
import warnings
from typing import Any

import numpy as np

from ... import design as _design
from ... import jsbsim as _jsbsim
from ... import metrics as _metrics
from ... import sim as _sim
from ..scenario import Flight, Parameter, numbers
from .jsbsim import _TRIM, trim_table

__all__ = ["JSBSimAxes", "AXES", "METRICS", "DESIGN_KEYS"]

AXES = ("pitch", "roll", "yaw")
_TURN = {"bank": 30 * _jsbsim.DEG, "pitch": 3 * _jsbsim.DEG}
#: The turn's length [s]: coordinated_turn levels the wings at 16 s; 4 s to settle.
TURN_S = 20.0
METRICS = ("rms_e_away_pitch", "rms_e_away_roll", "rms_e_away_yaw", "peak_beta", "limits_position", "limits_rate",
           "limits_either", "rate_rms_pitch", "rate_rms_roll", "rate_rms_yaw", "max_W", "max_V")
#: A [[designs]] table's keys and defaults: jsbsim.design's on a three-axis plant.
#: ``model``: :func:`aofc_rt.jsbsim.identify_axes`' method for every axis ("linearisation" or "fit"; "":
#: each airframe's), "fit" for an aircraft whose JSBSim linearisation does not return (the c310).
DESIGN_KEYS: dict[str, Any] = {"adaptive": True, "hedge": True, "adaptation": "observer", "model": ""}


@functools.lru_cache(maxsize=16)
def _recipe(trim: tuple, rate_hz: float, options: tuple) -> tuple[_design.Design, ...]:
    """The three designs of the nominal aircraft, once per process."""
    opts = dict(options)
    plant = _jsbsim.AxesPlant(axes=AXES, rate_hz=rate_hz, **dict(trim))
    designs: Any = _jsbsim.design(plant, adaptive=opts["adaptive"], hedge=opts["hedge"], adaptation=opts["adaptation"],
                                  model=opts["model"] or None)
    return tuple(designs)                   # a three-axis plant's: one design per axis


class JSBSimAxes:
    """The ``jsbsim_axes`` scenario (see the module)."""

    tables = ("jsbsim", "turn")
    design_keys = DESIGN_KEYS
    metrics = METRICS
    worst = "rms_e_away_roll"
    defaults = {"duration": TURN_S, "rate_hz": 100.0}

    def __init__(self, trim: dict | None = None, turn: dict | None = None, settings: dict | None = None,
                 airframes: dict | None = None):
        self.trim: dict[str, Any] = dict(trim or _TRIM)
        self.turn = dict(turn or _TURN)
        self.settings = dict(settings or {})
        p: dict[str, Parameter] = {}
        for a in AXES:
            af = (airframes or {}).get(a)
            tau, rate = (af.tau, af.rate) if af is not None else (0.05, 1.0)
            p[f"plant.effectiveness_{a}"] = Parameter(1.0, low=0.0, strict=True)
            p[f"plant.tau_{a}"] = Parameter(float(tau), "s", low=0.0, strict=True)
            p[f"plant.rate_{a}"] = Parameter(float(rate), "rad/s", low=0.0, strict=True)
        p["plant.delay_factor"] = Parameter(1.0, low=0.0, strict=True)
        p["plant.cg_shift_in"] = Parameter(0.0, "in")
        p["command.bank"] = Parameter(self.turn["bank"], "rad")
        p["command.pitch"] = Parameter(self.turn["pitch"], "rad")
        self.parameters = p

    def check(self, settings, supports) -> str:
        if settings["duration"] < TURN_S:
            return f"duration: must cover the turn, {TURN_S:g} s, got {settings['duration']}"
        return ""

    def configure(self, tables, settings) -> JSBSimAxes:
        def fail(table, msg):
            raise ValueError(f"[{table}] {msg}")

        too_short = self.check(settings, {})       # before the designs are made: they take seconds
        if too_short:
            fail("campaign", too_short)
        trim = trim_table(tables, fail)
        airframes = {}
        for a in AXES:
            try:
                airframes[a] = _jsbsim.airframe(trim["aircraft"], axis=a)
            except ValueError as exc:              # AirframeError: the surface missing and how to add it
                fail("jsbsim", f"aircraft: {a}: {exc}")
        turn = numbers("turn", tables.get("turn", {}), _TURN)
        made = JSBSimAxes(trim, turn, dict(settings), airframes)
        for i, d in enumerate(made.settings.get("designs", ())):
            try:
                made.design(dict(d))
            except ValueError as exc:              # a refused design or a failed trim, with its reason
                fail(f"designs.{i}", str(exc))
        return made

    def design(self, options: dict) -> tuple[_design.Design, ...]:
        """The three designs of a [[designs]] entry, made once per process."""
        opts = {k: options.get(k, v) for k, v in DESIGN_KEYS.items()}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", _design.DesignWarning)   # recorded in each design's info
            return _recipe(tuple(sorted(self.trim.items())), float(self.settings["rate_hz"]),
                           tuple(sorted(opts.items())))

    def build(self, case: dict) -> Flight:
        designs = list(self.design(case))
        per = {k: {a: case[f"plant.{k}_{a}"] for a in AXES} for k in ("effectiveness", "tau", "rate")}
        plant = _jsbsim.AxesPlant(axes=AXES, rate_hz=float(self.settings["rate_hz"]), tau=per["tau"],
                                  rate=per["rate"], effectiveness=per["effectiveness"],
                                  delay_factor=case["plant.delay_factor"], cg_shift_in=case["plant.cg_shift_in"],
                                  **self.trim)
        command = _jsbsim.coordinated_turn(plant, bank=case["command.bank"], pitch=case["command.pitch"])
        return Flight(designs, plant, command, float(self.settings["duration"]),
                      info={"pos_limits": [s.pos_limits for s in plant.surfaces],
                            "rate": [s.rate for s in plant.surfaces]})

    def score(self, out: dict) -> dict:
        info = out["flight"].info
        chans = [_sim.channel(out, i) for i in range(len(AXES))]
        if any(_metrics.diverged(c) for c in chans):
            return {"state": "diverged"}
        t = out["t"]
        # Away from the onsets of any channel's command: a bank step disturbs every axis.
        changes = np.concatenate([[0], np.cumsum(np.any(np.diff(out["y_com"], axis=0) != 0, axis=1))])
        away = _metrics.away_from_onsets({"t": t, "y_com": changes})
        d = out["delta"]
        rate_s = np.gradient(d, t, axis=0)
        lo = np.array([p[0] for p in info["pos_limits"]])
        hi = np.array([p[1] for p in info["pos_limits"]])
        at_pos = np.any((d <= 0.99 * lo) | (d >= 0.99 * hi), axis=1)
        at_rate = np.any(np.abs(rate_s) >= 0.99 * np.array(info["rate"]), axis=1)
        r: dict[str, Any] = {"state": "stable"}
        for i, a in enumerate(AXES):
            r[f"rms_e_away_{a}"] = _metrics.rms_tracking_error(chans[i], mask=away)
            r[f"rate_rms_{a}"] = float(np.sqrt(np.mean(rate_s[:, i] ** 2)))
        r["peak_beta"] = float(np.max(np.abs(out["y"][:, AXES.index("yaw")])))
        r.update(limits_position=float(np.mean(at_pos)), limits_rate=float(np.mean(at_rate)),
                 limits_either=float(np.mean(at_pos | at_rate)),
                 max_W=max(float(np.max(np.abs(w))) for w in out["W"]),
                 max_V=max(float(np.max(np.abs(v))) for v in out["V"]))
        return r
