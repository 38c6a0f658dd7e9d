"""A whole JSBSim aircraft in three axes: pitch, roll and sideslip flown at once (docs/jsbsim.md, "Three axes").

For each aircraft, command, law and case, :func:`evaluate` flies the recipe's three designs
(:func:`aofc_rt.jsbsim.design` on ``Plant(aircraft, axes=AXES)``, every channel's model the nominal
aircraft's). The commands (:data:`COMMANDS`): :func:`aofc_rt.jsbsim.coordinated_turn` (bank to 30°
and back, β held at 0, pitch steps of ±3° during the turn) and :func:`bank_steps` (±30°). The cases
(:data:`CASES`) are the nominal aircraft, 40 % less aileron effectiveness, the c.g. moved 3 in aft,
and noisy sensors (:data:`NOISE`; judged on the true state). The measures (:func:`measure`): RMS
tracking error of each channel against its hedged reference model away from the onsets of any
channel's command, the peak sideslip, the share of the time any surface sits on a position limit,
and the RMS surface rates. A case the aircraft cannot trim in gives a row that says so.
:func:`noise_sweep` flies the turn under several noise levels and seeds, :func:`noise_table` sums it up.

``python -m aofc_rt.studies.jsbsim_axes [--only c172p] [--out DIR]`` prints the markdown table, and with
``--out`` writes it and one figure per aircraft (the recipe's default law, nominal) into DIR;
``--noise`` prints the noise sweep's table instead.
"""
from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .. import jsbsim as _jsb
from .. import sim

__all__ = ["AXES", "AIRCRAFT", "METHOD", "LAWS", "CASES", "NOISE", "NOISE_SEED", "NOISE_LEVELS", "NOISE_SEEDS",
           "COMMANDS", "DURATION_S", "SETTLE_S", "bank_steps", "evaluate", "noise_sweep", "noise_table", "measure",
           "table", "figure", "main"]

AXES = ("pitch", "roll", "yaw")
#: (aircraft, trim airspeed [kt], altitude [ft]): the c172p, the one the tests judge; the f16, its
#: FBW loops cancelled (:data:`aofc_rt.jsbsim.AXIS_AIRFRAMES`); the c182, which no threshold was
#: fitted to in three axes; and the c310, a twin.
AIRCRAFT: tuple[tuple[str, float, float], ...] = (("c172p", 100.0, 5000.0), ("f16", 300.0, 10000.0),
                                                  ("c182", 100.0, 5000.0), ("c310", 100.0, 5000.0))
#: :func:`aofc_rt.jsbsim.identify_axes`'s method where it is not each airframe's: the c310, whose
#: JSBSim linearisation does not return, is fitted in every axis.
METHOD: Mapping[str, str] = {"c310": "fit"}
#: The laws: the linear design of the same structure, then each adaptive law (the recipe's default,
#: "observer", last).
LAWS = ("linear", "paper", "composite", "observer")
#: Plant keyword arguments per case.
CASES: Mapping[str, Mapping[str, Any]] = {
    "nominal": {},
    "aileron x 0.6": {"effectiveness": {"roll": 0.6}},
    "c.g. 3 in aft": {"cg_shift_in": 3.0},
    "noisy sensors": {"sensors": True},
}
#: The noisy sensors' standard deviations per channel, (y, ȳ) [rad, rad/s]: θ, φ and β 0.05°, q, p
#: and β' 0.2°/s (the recipe's pitch figures on every axis), drawn from this seed.
NOISE = ((0.05 * _jsb.DEG, 0.2 * _jsb.DEG),) * 3
NOISE_SEED = 1
#: :func:`noise_sweep`'s levels (multiples of :data:`NOISE`) and seeds.
NOISE_LEVELS = (0.5, 1.0, 2.0)
NOISE_SEEDS = (1, 2, 3, 4, 5)
DURATION_S = 20.0
#: The time after each onset of any channel's command left out of the RMS [s].
SETTLE_S = 2.0


def bank_steps(plant, bank: float = 30 * _jsb.DEG):
    """Bank steps of +``bank`` at 1 s, −``bank`` at 6 s, level at 11 s; β and pitch held at 0."""
    return _jsb.axes_command(plant, roll=_jsb.steps([(1.0, bank), (6.0, -bank), (11.0, 0.0)]))


#: The commands flown: the coordinated turn (with its pitch steps) and bank steps of ±30°.
COMMANDS = {"turn": _jsb.coordinated_turn, "bank steps": bank_steps}


def _designs(plant, law: str, models):
    if law == "linear":
        return _jsb.design(plant, adaptive=False, model=models)
    return _jsb.design(plant, model=models, adaptation=law)


def measure(out: Mapping[str, np.ndarray], plant) -> dict[str, Any]:
    """The measures of one three-axis flight (see the module's docstring); angles in degrees."""
    t = out["t"]
    away = np.ones(len(t), bool)
    onsets = t[1:][np.any(np.diff(out["y_com"], axis=0) != 0, axis=1)]
    for t0 in onsets:
        away &= ~((t >= t0) & (t < t0 + SETTLE_S))
    e = out["y_rm"] - out["y"]
    rms = np.sqrt(np.mean(e[away] ** 2, axis=0)) / _jsb.DEG
    yaw = plant.axes.index("yaw")
    delta = out["delta"]
    lo = np.array([s.pos_limits[0] for s in plant.surfaces])
    hi = np.array([s.pos_limits[1] for s in plant.surfaces])
    on_limit = np.any((delta <= lo + 1e-9) | (delta >= hi - 1e-9), axis=1)
    rate = np.sqrt(np.mean(np.diff(delta, axis=0) ** 2, axis=0)) / plant.dt / _jsb.DEG
    return {"rms_deg": {a: float(v) for a, v in zip(plant.axes, rms)},
            "peak_beta_deg": float(np.max(np.abs(out["y"][:, yaw])) / _jsb.DEG),
            "on_limit": float(np.mean(on_limit)),
            "rate_deg_s": {a: float(v) for a, v in zip(plant.axes, rate)},
            "finite": bool(np.all(np.isfinite(out["y"])))}


def evaluate(aircraft: str = "c172p", airspeed_kt: float = 100.0, laws: Sequence[str] = LAWS,
             cases: Mapping[str, Mapping[str, Any]] = CASES, keep: bool = False,
             commands: Sequence[str] = ("turn",), altitude_ft: float = 5000.0,
             method: str | None = None) -> list[dict[str, Any]]:
    """One row per (command, case, law) of :data:`COMMANDS`' ``commands``: the measures; with ``keep``,
    the run's output too. ``method``: :func:`aofc_rt.jsbsim.identify_axes`'s (None: :data:`METHOD`'s
    for the aircraft, else each airframe's)."""
    nominal = _jsb.AxesPlant(aircraft, axes=AXES, airspeed_kt=airspeed_kt, altitude_ft=altitude_ft)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # a lowered bandwidth is recorded in each design's info
        models = _jsb.identify_axes(nominal, method or METHOD.get(aircraft))
        designs = {law: _designs(nominal, law, models) for law in laws}
    rows = []
    for command in commands:
        for case, kw in cases.items():
            for law in laws:
                plant_kw = dict(kw)
                noisy = float(plant_kw.pop("sensors", 0.0))     # True: NOISE; a number: that multiple of it
                seed = plant_kw.pop("seed", NOISE_SEED)
                try:
                    plant = _jsb.AxesPlant(aircraft, axes=AXES, airspeed_kt=airspeed_kt, altitude_ft=altitude_ft,
                                           **plant_kw)
                except _jsb.TrimError as exc:   # a case the aircraft cannot fly level: a row that says so
                    rows.append({"aircraft": aircraft, "command": command, "case": case, "law": law,
                                 "error": f"does not trim: {exc.reason}"})
                    continue
                noise = tuple((noisy * a, noisy * b) for a, b in NOISE)
                flown: Any = sim.Sensors(plant, noise, seed=seed) if noisy else plant
                out = sim.run(designs[law], plant=flown, command=COMMANDS[command](plant), duration=DURATION_S)
                if noisy:                        # judged on the true state, not the measurement
                    out = {**out, "y_measured": out["y"], "y": np.array(flown.truth[:len(out["t"])])}
                row = {"aircraft": aircraft, "command": command, "case": case, "law": law, **measure(out, plant)}
                if keep:
                    row["out"], row["designs"] = out, designs[law]
                rows.append(row)
    return rows


def noise_sweep(aircraft: str = "c172p", airspeed_kt: float = 100.0, altitude_ft: float = 5000.0,
                levels: Sequence[float] = NOISE_LEVELS, seeds: Sequence[int] = NOISE_SEEDS,
                laws: Sequence[str] = ("linear", "observer"), command: str = "turn") -> list[dict[str, Any]]:
    """:func:`evaluate`'s rows for the noisy sensors at each of ``levels`` × :data:`NOISE`, each drawn
    from each of ``seeds``; the case names the level and the seed."""
    cases = {f"noise x{lv:g}, seed {sd}": {"sensors": lv, "seed": sd} for lv in levels for sd in seeds}
    rows = evaluate(aircraft, airspeed_kt, laws=laws, cases=cases, commands=(command,), altitude_ft=altitude_ft)
    for r in rows:
        r["level"], r["seed"] = cases[r["case"]]["sensors"], cases[r["case"]]["seed"]
    return rows


def noise_table(rows: Sequence[Mapping[str, Any]], law: str = "observer", against: str = "linear") -> str:
    """Per aircraft and noise level of :func:`noise_sweep`'s rows: ``law``'s RMS error per channel over
    ``against``'s (mean and range over the seeds), the seeds on which ``law`` is the better in each
    channel, and the RMS surface rates' ratio."""
    lines = [f"| aircraft | noise | RMS e {law} / {against}, θ / φ / β: mean (min–max) | seeds better θ / φ / β "
             f"| RMS rate {law} / {against}, δe / δa / δr (mean) |", "|---|--:|---|--:|---|"]
    keys = sorted({(r["aircraft"], r["level"]) for r in rows})
    for ac, lv in keys:
        mine = {r["seed"]: r for r in rows if (r["aircraft"], r["level"], r["law"]) == (ac, lv, law)}
        base = {r["seed"]: r for r in rows if (r["aircraft"], r["level"], r["law"]) == (ac, lv, against)}
        seeds = sorted(mine)
        e = np.array([[mine[s]["rms_deg"][a] / base[s]["rms_deg"][a] for a in AXES] for s in seeds])
        rt = np.array([[mine[s]["rate_deg_s"][a] / base[s]["rate_deg_s"][a] for a in AXES] for s in seeds])
        lines.append(f"| {ac} | ×{lv:g} | " + " / ".join(f"{m:.2f} ({lo:.2f}–{hi:.2f})" for m, lo, hi in
                                                      zip(e.mean(0), e.min(0), e.max(0)))
                     + " | " + " / ".join(f"{int((e[:, i] < 1).sum())} of {len(seeds)}" for i in range(3))
                     + " | " + " / ".join(f"{v:.2f}" for v in rt.mean(0)) + " |")
    return "\n".join(lines)


def table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The markdown table of :func:`evaluate`'s rows."""
    lines = ["| aircraft | command | case | law | RMS e θ / φ / β [°] | peak β [°] | on a limit | "
             "RMS rate δe / δa / δr [°/s] |", "|---|---|---|---|--:|--:|--:|--:|"]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['aircraft']} | {r['command']} | {r['case']} | {r['law']} | {r['error']} | | | |")
            continue
        e, rt = r["rms_deg"], r["rate_deg_s"]
        lines.append(f"| {r['aircraft']} | {r['command']} | {r['case']} | {r['law']} | "
                     + " / ".join(f"{e[a]:.3f}" for a in AXES) + f" | {r['peak_beta_deg']:.2f} | "
                     + f"{100 * r['on_limit']:.1f} % | " + " / ".join(f"{rt[a]:.2f}" for a in AXES) + " |")
    return "\n".join(lines)


def figure(row: Mapping[str, Any], path: str) -> None:
    """φ, θ and β with their commands and hedged references, and the three surfaces, of a kept row."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out, t, d = row["out"], row["out"]["t"], _jsb.DEG
    fig, axs = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    for ax, i, name in zip(axs[:3], (1, 0, 2), ("φ", "θ − θ_trim", "β")):
        ax.plot(t, out["y_com"][:, i] / d, "k:", label="command")
        ax.plot(t, out["y_rm"][:, i] / d, "C1--", label="reference (hedged)")
        ax.plot(t, out["y"][:, i] / d, "C0", label="aircraft")
        ax.set_ylabel(f"{name} [°]")
    axs[0].legend(loc="upper right", fontsize=8)
    for i, name in enumerate(("elevator", "aileron", "rudder")):
        axs[3].plot(t, out["delta"][:, i] / d, label=name)
    axs[3].set_ylabel("surface from trim [°]")
    axs[3].set_xlabel("t [s]")
    axs[3].legend(loc="upper right", fontsize=8)
    axs[0].set_title(f"{row['aircraft']}, three axes, {row['law']} law, {row['case']}: {row['command']}")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m aofc_rt.studies.jsbsim_axes", description=__doc__.split("\n")[0])
    ap.add_argument("--only", help="comma-separated aircraft of AIRCRAFT")
    ap.add_argument("--out", help="folder for table.md and the figures")
    ap.add_argument("--noise", action="store_true", help="the noise sweep (noise_sweep, noise_table) instead")
    args = ap.parse_args(argv)
    chosen = [a for a in AIRCRAFT if args.only is None or a[0] in args.only.split(",")]
    rows: list[dict[str, Any]] = []
    if args.noise:
        for name, kt, ft in chosen:
            rows += noise_sweep(name, kt, ft)
        print(noise_table(rows))
        return 0
    for name, kt, ft in chosen:
        got = evaluate(name, kt, keep=args.out is not None, commands=tuple(COMMANDS), altitude_ft=ft)
        if args.out:
            os.makedirs(args.out, exist_ok=True)
            figure(next(r for r in got if r["command"] == "turn" and r["case"] == "nominal" and r["law"] == "observer"),
                   os.path.join(args.out, f"jsbsim_{name}_axes.png"))
        rows += got
    text = table(rows)
    print(text)
    if args.out:
        with open(os.path.join(args.out, "table.md"), "w") as f:
            f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
