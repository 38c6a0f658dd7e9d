"""Which shipped JSBSim aircraft the adapter reads, trims and flies (docs/jsbsim.md, "The shipped aircraft").

For every aircraft folder of the ``jsbsim`` wheel, :func:`measure` tries, in a subprocess of its own
(JSBSim may crash or hang on a model; :data:`TIMEOUT_S` each):

1. **reads**: the pitch channel, registered, in :data:`aofc_rt.jsbsim.AIRFRAMES` or read from the
   aircraft's XML (:func:`aofc_rt.jsbsim.airframe`);
2. **trims**: ``Plant(name)`` in level flight at the first of :data:`CONDITIONS` that trims;
3. **flies**: the recipe design (``jsbsim.design(plant, amplitude=STEP)``, the paper's law with the hedge) on
   :func:`command` (small pitch steps) for :data:`DURATION_S`, judged by :data:`CRITERIA`, bounds
   fixed before the first run.

``python -m aofc_rt.studies.jsbsim_fleet [--only c172p,pc7] [--out FILE]`` prints the markdown
table (and writes it to FILE).
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import jsbsim as _jsb
from .. import metrics, sim

__all__ = ["CONDITIONS", "DURATION_S", "STEP", "CRITERIA", "TIMEOUT_S", "command", "aircraft_names", "one",
           "measure", "table", "main"]

#: Trim conditions tried in order (calibrated airspeed [kt], altitude [ft]), level flight: a light
#: aircraft's (the c172p's), the business jet's (the global5000's), one between.
CONDITIONS: tuple[tuple[float, float], ...] = ((100.0, 5000.0), (250.0, 20000.0), (150.0, 10000.0))
#: The closed-loop flight [s] and its pitch-attitude step [rad].
DURATION_S = 8.0
STEP = 2 * _jsb.DEG
#: Flies: not diverged (|θ − θ_trim| < 90°, all finite, nothing rejected), RMS(y_rm − θ) away from
#: onsets below a quarter of the step, and the surface at its position limit less than half the time.
CRITERIA = {"y_max_rad": math.pi / 2, "rms_away_max_rad": 0.25 * STEP, "at_position_limit_max": 0.5}
#: Wall-clock limit per aircraft [s].
TIMEOUT_S = 200.0
_MARK = "FLEET-RESULT "


def command(t: float) -> float:
    """+STEP from 1 s, −STEP from 4 s, 0 from 6.5 s."""
    return _jsb.steps([(1.0, STEP), (4.0, -STEP), (6.5, 0.0)])(t)


def aircraft_names(root: str | None = None) -> list[str]:
    """The aircraft folders the wheel ships (``aircraft/NAME/NAME.xml``), sorted case-blind."""
    root = _jsb._root_dir(_jsb._jsbsim()) if root is None else root
    base = os.path.join(root, "aircraft")
    return sorted((n for n in os.listdir(base) if os.path.isdir(os.path.join(base, n))), key=str.lower)


def _short(exc: BaseException) -> str:
    text = str(exc).split("; register it")[0]
    return f"{type(exc).__name__}: {text}" if not isinstance(exc, ValueError) else text


def one(name: str) -> dict[str, Any]:
    """Read, trim and fly ``name`` in this process: a JSON-able record."""
    rec: dict[str, Any] = {"aircraft": name, "reads": False, "source": "", "condition": "", "trims": False,
                           "flies": False, "reason": ""}
    try:
        _, rec["source"] = _jsb._lookup(name)
        rec["reads"] = True
    except ValueError as exc:
        rec["reason"] = _short(exc)
        return rec
    plant, failures = None, []
    for kt, ft in CONDITIONS:
        try:
            plant = _jsb.Plant(name, airspeed_kt=kt, altitude_ft=ft)
        except _jsb.TrimError as exc:
            failures.append(f"{kt:g} kt/{ft:g} ft: {exc.reason}")
            continue
        except ValueError as exc:          # a trim outside the surface's travel, a load failure
            if str(exc).startswith("aircraft:"):   # JSBSim cannot load or initialise it: at no condition
                failures = [_short(exc)]
                break
            failures.append(f"{kt:g} kt/{ft:g} ft: {_short(exc)}")
            continue
        rec["condition"] = f"{kt:g} kt, {ft:g} ft"
        rec["trims"] = True
        break
    if plant is None:
        rec["reason"] = "; ".join(failures)
        return rec
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            dsg = _jsb.design(plant, amplitude=STEP)      # the recipe, for the steps flown
            out = sim.run(dsg, duration=DURATION_S, command=command, plant=plant.nominal())
        rec["warnings"] = sorted({str(w.message).split(":")[0][:80] for w in caught})
    except Exception as exc:  # noqa: BLE001  # any failure of one aircraft is its row, not the table's end
        rec["reason"] = f"design or run: {_short(exc)}"
        return rec
    div = bool(metrics.diverged(out, y_max=CRITERIA["y_max_rad"]))
    rec["diverged"] = div
    if not div:
        rec["rms_away_deg"] = metrics.rms_tracking_error(out, "y_rm", metrics.away_from_onsets(out)) / _jsb.DEG
        rec["at_position_limit"] = metrics.limit_fractions(out, dsg)["position"]
        rec["trim_deflection_deg"] = plant.delta_trim / _jsb.DEG
    why = []
    if div:
        why.append("diverged")
    else:
        if not rec["rms_away_deg"] * _jsb.DEG < CRITERIA["rms_away_max_rad"]:
            why.append(f"RMS(y_rm − θ) away {rec['rms_away_deg']:.3g}° ≥ {CRITERIA['rms_away_max_rad'] / _jsb.DEG:g}°")
        if not rec["at_position_limit"] < CRITERIA["at_position_limit_max"]:
            why.append(f"surface at its limit {100 * rec['at_position_limit']:.0f} % of the time")
    if why:
        lo, hi = plant.pos_limits
        why.append(f"trim surface {plant.delta_trim / _jsb.DEG:.2f}°, travel about it {lo / _jsb.DEG:+.1f}° … "
                   f"{hi / _jsb.DEG:+.1f}°")
    rec["flies"] = not why
    rec["reason"] = "; ".join(why) if why else ("" if not failures else "trimmed after " + "; ".join(failures))
    return rec


def _lost(name: str, reason: str) -> dict[str, Any]:
    """The record of an aircraft whose process did not report: what reading its channel says, and why."""
    rec: dict[str, Any] = {"aircraft": name, "reads": False, "source": "", "trims": None, "reason": reason}
    try:
        _, rec["source"] = _jsb._lookup(name)
        rec["reads"] = True
    except ValueError as exc:
        rec["reason"] = f"{_short(exc)}; {reason}"
    return rec


def _subprocess(name: str, timeout: float) -> dict[str, Any]:
    try:
        res = subprocess.run([sys.executable, "-m", "aofc_rt.studies.jsbsim_fleet", "--one", name],
                             capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return _lost(name, f"timed out after {timeout:g} s")
    for line in reversed(res.stdout.splitlines()):
        if line.startswith(_MARK):
            return json.loads(line[len(_MARK):])
    tail = (res.stderr.strip().splitlines() or [""])[-1][:160]
    return _lost(name, f"the process ended with code {res.returncode} ({tail})")


def measure(names: Sequence[str] | None = None, *, timeout: float = TIMEOUT_S,
            progress: bool = False) -> list[dict[str, Any]]:
    """:func:`one` for each of ``names`` (all the wheel ships when None), each in its own process."""
    recs = []
    for name in aircraft_names() if names is None else names:
        recs.append(_subprocess(name, timeout))
        if progress:
            print(f"{name}: {recs[-1].get('reason') or 'flies'}", file=sys.stderr, flush=True)
    return recs


def _yes(v) -> str:
    return "—" if v is None else ("yes" if v else "no")


def table(recs: Sequence[dict[str, Any]]) -> str:
    """The markdown table of :func:`measure`'s records, with the counts."""
    lines = ["| aircraft | pitch channel from | trim condition | trims | flies | RMS(y_rm − θ) away [°] | reason |",
             "|---|---|---|---|---|---|---|"]
    for r in recs:
        trims = _yes(r.get("trims")) if r.get("reads") else "—"   # None: not known (the process was lost)
        flies = _yes(r.get("flies")) if r.get("trims") else "—"
        rms = f"{r['rms_away_deg']:.3f}" if r.get("rms_away_deg") is not None and np.isfinite(r["rms_away_deg"]) \
            else ""
        reason = " ".join(str(r.get("reason", "")).split()).replace("|", "\\|")
        lines.append(f"| {r['aircraft']} | {r.get('source', '')} | {r.get('condition', '')} | {trims} | {flies} | "
                     f"{rms} | {reason} |")
    n = len(recs)
    counts = (f"{n} aircraft: {sum(bool(r.get('reads')) for r in recs)} read, "
              f"{sum(bool(r.get('trims')) for r in recs)} trim, {sum(bool(r.get('flies')) for r in recs)} fly.")
    return "\n".join(lines) + "\n\n" + counts + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m aofc_rt.studies.jsbsim_fleet [--only A,B] [--out FILE]``: the fleet table."""
    import argparse
    ap = argparse.ArgumentParser(prog="python -m aofc_rt.studies.jsbsim_fleet", description=main.__doc__)
    ap.add_argument("--only", default="", help="comma-separated aircraft (default: every folder the wheel ships)")
    ap.add_argument("--out", default="", help="also write the table to this file")
    ap.add_argument("--timeout", type=float, default=TIMEOUT_S, help="seconds per aircraft")
    ap.add_argument("--one", default="", help=argparse.SUPPRESS)   # the per-aircraft subprocess
    args = ap.parse_args(argv)
    if args.one:
        print(_MARK + json.dumps(one(args.one)), flush=True)
        return 0
    names = [n.strip() for n in args.only.split(",") if n.strip()] or None
    text = table(measure(names, timeout=args.timeout, progress=True))
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            fh.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
