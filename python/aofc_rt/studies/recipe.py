"""Does the recipe's default law do harm? It against the linear design, on the project's aircraft set.

Each aircraft's design comes from :func:`aofc_rt.design.for_plant` (for JSBSim aircraft through
:func:`aofc_rt.jsbsim.actuator` and the identified model) with 5° steps as the amplitude; the linear
design is the same call with ``adaptive=False``. Both fly the same plant with the same sensor noise
(θ 0.05°, q 0.2°/s, times each of :data:`NOISE_SCALES`, seeds :data:`SEEDS`; and noise-free), nominal
and with the surface's effectiveness times 0.6. Judged on the true state:

- ``e``: RMS(y_rm − θ_true) away from the command's onsets;
- ``hold_rate``: RMS surface rate over the same samples (the holds), and its noise-driven part
  √(rate² − rate_noise-free²).

``python -m aofc_rt.studies.recipe OUT [AIRCRAFT ...]`` writes OUT/metrics.json and OUT/metrics.md.
"""
from __future__ import annotations

import json
import math
import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import scipy.signal

from .. import design as _design
from .. import metrics, r50, sim

DEG = math.pi / 180.0
AMPLITUDE = 5 * DEG
NOISE = (0.05 * DEG, 0.2 * DEG)
NOISE_SCALES = (0.5, 1.0, 2.0, 4.0)
SEEDS = (1, 2)
EFFECTIVENESS = (1.0, 0.6)
DURATION = 30.0
#: The criteria, fixed before any run: adaptive/linear tracking on the nominal plant at most 1,
#: linear/adaptive on the degraded one at least 1.5, the noise-driven hold rate at most 1.5 times.
CRITERIA = {"nominal": 1.0, "degraded": 1.5, "hold_rate": 1.5}

#: A short-period model with an elevator (illustrative light-aircraft numbers; examples/02_your_own_plant.py).
TEXTBOOK = scipy.signal.StateSpace([[-1.2, 1.0, 0.0], [-6.0, -1.8, 0.0], [0.0, 1.0, 0.0]], [[0.0], [-9.0], [0.0]],
                                   [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]], [[0.0], [0.0]])
TEXTBOOK_SERVO = _design.Actuator(tau=0.05, delay=0.01, rate=60 * DEG, pos_min=-25 * DEG, pos_max=20 * DEG)
#: JSBSim aircraft and their trim conditions (airspeed [kt], altitude [ft]).
JSBSIM = {"c172p": (100.0, 5000.0), "c182": (100.0, 5000.0), "f16": (300.0, 10000.0), "global5000": (250.0, 20000.0)}
AIRCRAFT = ("textbook", "r50", *JSBSIM)


def command(t: float) -> float:
    """Attitude steps of :data:`AMPLITUDE`: up at 2 s, back at 8 s, down at 14 s, back at 20 s, a doublet at 26 s."""
    a = AMPLITUDE
    return a * ((t >= 2) - (t >= 8) - (t >= 14) + (t >= 20) + (t >= 26) - 2 * (t >= 27) + (t >= 28))


def aircraft(name: str) -> tuple[Callable[[float], Any], Any, _design.Actuator, float]:
    """(plant factory of the effectiveness, airframe model, actuator, rate_hz) of one aircraft of the set."""
    if name == "textbook":
        return (lambda eff: sim.LinearPlant(TEXTBOOK, TEXTBOOK_SERVO, 0.01, effectiveness=eff)), TEXTBOOK, \
            TEXTBOOK_SERVO, 100.0
    if name == "r50":
        model = scipy.signal.StateSpace(r50.A, r50.B[:, None], np.eye(5)[[2, 1]], np.zeros((2, 1)))
        act = _design.Actuator(tau=r50.TAU, delay=r50.T_D, rate=r50.RATE_LIMIT, pos_min=-r50.POS_LIMIT,
                               pos_max=r50.POS_LIMIT)
        return (lambda eff: sim.LinearPlant(model, act, 0.005, effectiveness=eff)), model, act, 200.0
    from .. import jsbsim
    kt, ft = JSBSIM[name]

    def make(eff: float) -> Any:
        return jsbsim.Plant(name, rate_hz=100.0, airspeed_kt=kt, altitude_ft=ft, effectiveness=eff)
    p0 = make(1.0)
    return make, jsbsim.identify(p0).airframe, jsbsim.actuator(p0), 100.0


def _score(out: dict, truth: Sequence[float], dt: float) -> tuple[float, float]:
    away = metrics.away_from_onsets(out)
    theta = np.asarray(truth[:len(out["t"])])
    e = float(np.sqrt(np.mean((out["y_rm"] - theta)[away] ** 2)))
    rate = np.diff(out["delta"]) / dt
    hold = away[1:] & away[:-1]
    return e, float(np.sqrt(np.mean(rate[hold] ** 2)))


def compare(name: str, *, law: Mapping[str, Any] | None = None, scales: Sequence[float] = NOISE_SCALES,
            seeds: Sequence[int] = SEEDS, effectiveness: Sequence[float] = EFFECTIVENESS,
            duration: float = DURATION) -> list[dict]:
    """Rows of (aircraft, effectiveness, noise scale, seed) with each design's ``e`` and ``hold_rate``.

    ``law``: keywords of the adaptive design beyond the recipe's defaults (none: the default law)."""
    factory, model, act, rate_hz = aircraft(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", _design.DesignWarning)
        linear = _design.for_plant(model, act, rate_hz, amplitude=AMPLITUDE, adaptive=False)
        adaptive = _design.for_plant(model, act, rate_hz, amplitude=AMPLITUDE, **(law or {}))
    rows = []
    for eff in effectiveness:
        for k, seed in [(0.0, 0), *((k, s) for k in scales for s in seeds)]:
            row: dict[str, Any] = {"aircraft": name, "omega": linear.info["omega"], "law": adaptive.adaptation,
                                   "effectiveness": eff, "noise": k, "seed": seed}
            for label, dsg in (("linear", linear), ("adaptive", adaptive)):
                plant = sim.Sensors(factory(eff), noise=[k * NOISE[0], k * NOISE[1]], seed=seed)
                out = sim.run(dsg, plant=plant, duration=duration, command=command)
                row[f"{label}_e"], row[f"{label}_hold_rate"] = _score(out, plant.truth, dsg.dt)
            rows.append(row)
    return rows


def summary(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, float]]:
    """Per aircraft: the worst ratio of each criterion over the noisy runs, and the noise-free errors."""
    out: dict[str, dict[str, float]] = {}
    for name in dict.fromkeys(r["aircraft"] for r in rows):
        rs = [r for r in rows if r["aircraft"] == name]
        quiet = {r["effectiveness"]: r for r in rs if r["noise"] == 0}
        noisy = [r for r in rs if r["noise"] > 0]

        def noise_part(r, label, quiet=quiet):
            calm = quiet[r["effectiveness"]][f"{label}_hold_rate"]
            return math.sqrt(max(r[f"{label}_hold_rate"] ** 2 - calm ** 2, 0.0))
        s = {"omega": rs[0]["omega"],
             "nominal": max(r["adaptive_e"] / r["linear_e"] for r in noisy if r["effectiveness"] == 1.0),
             "degraded": min(r["linear_e"] / r["adaptive_e"] for r in noisy if r["effectiveness"] != 1.0),
             "hold_rate": max(noise_part(r, "adaptive") / noise_part(r, "linear") for r in noisy),
             "hold_rate_total": max(r["adaptive_hold_rate"] / r["linear_hold_rate"] for r in noisy)}
        for eff, r in quiet.items():
            s[f"quiet_linear_e_{eff:g}"], s[f"quiet_adaptive_e_{eff:g}"] = r["linear_e"], r["adaptive_e"]
        s["met"] = float(s["nominal"] <= CRITERIA["nominal"] and s["degraded"] >= CRITERIA["degraded"]
                         and s["hold_rate"] <= CRITERIA["hold_rate"])
        out[name] = s
    return out


def table(summ: Mapping[str, Mapping[str, float]]) -> str:
    """The Markdown table of docs/design-recipe.md."""
    lines = ["| aircraft | ω [rad/s] | nominal: adaptive / linear e (≤ 1) | degraded: linear / adaptive e (≥ 1.5) "
             "| hold rate, noise-driven (total): adaptive / linear (≤ 1.5) | noise-free e, linear → adaptive: "
             "nominal / degraded [°] | met |", "|---|--:|--:|--:|--:|--:|:-:|"]
    for name, s in summ.items():
        lines.append(f"| {name} | {s['omega']:.2f} | {s['nominal']:.2f} | {s['degraded']:.2f} | "
                     f"{s['hold_rate']:.2f} ({s['hold_rate_total']:.2f}) | "
                     f"{s['quiet_linear_e_1'] / DEG:.3f} → {s['quiet_adaptive_e_1'] / DEG:.3f} / "
                     f"{s['quiet_linear_e_0.6'] / DEG:.3f} → {s['quiet_adaptive_e_0.6'] / DEG:.3f} | "
                     f"{'yes' if s['met'] else 'no'} |")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    out = Path(args[0] if args else "out/recipe")
    names = args[1:] or list(AIRCRAFT)
    out.mkdir(parents=True, exist_ok=True)
    rows = [r for name in names for r in compare(name)]
    summ = summary(rows)
    (out / "metrics.json").write_text(json.dumps({"rows": rows, "summary": summ}, indent=1) + "\n")
    (out / "metrics.md").write_text(table(summ))
    print(table(summ), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
