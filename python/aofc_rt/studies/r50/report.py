"""The outputs of the R-50 study: ``metrics.json`` (:func:`write_json`) and ``metrics.md`` (:func:`write_report`).

``res`` is the dict ``python -m aofc_rt.studies.r50.paper`` collects: elapsed time, processes, the claim
thresholds and judgements, the figure runs, the ablations, the Fig. 7c study and the robustness maps.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ... import metrics
from . import robustness
from .cases import AMPLITUDE_DEG

__all__ = ["jsonable", "write_json", "write_report", "robustness_lines", "CLAIM_TEXT", "RUN_HEADER", "run_row"]


def jsonable(x):
    """``x`` with NumPy scalars as Python numbers and NaN/Inf as None (strict JSON)."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer, int)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    return x


def write_json(res, path) -> None:
    """``res`` as strict JSON (:func:`jsonable`), indented by one space."""
    Path(path).write_text(json.dumps(jsonable(res), indent=1, allow_nan=False) + "\n")


def _f(x, fmt="{:.2f}"):
    return "–" if x is None or x != x else fmt.format(x)      # None or NaN (v_ad ≡ 0: no correlation)


def _pct(x):
    return "–" if x is None else f"{100 * x:.0f} %"


def run_row(r):
    """One line of the run tables."""
    if r["state"] in ("diverged", "infeasible"):
        return f"| {r['label']} | {r['state']} |" + " |" * 9
    a, ah = r["v_ad_vs_Delta"], r["v_ad_vs_Delta_h"]
    p2p = ", ".join(f"{x:.2f}" for x in r["residual_p2p_deg"])
    return (f"| {r['label']} | {r['state']} | {r['rms_e_hedged_deg']:.2f} | {r['rms_e_unhedged_deg']:.2f} | "
            f"{r['rms_e_hedged_away_deg']:.2f} | {p2p} | {_pct(r['limits']['either'])} "
            f"({_pct(r['limits']['position'])} / {_pct(r['limits']['rate'])}) | {_pct(r['max_overshoot'])} | "
            f"{_f(a['corr_away'])} / {_f(a['nrms_away'])} | {_f(ah['corr_away'])} / {_f(ah['nrms_away'])} |")


RUN_HEADER = ("| run | state | RMS e hedged [°] | RMS e unhedged [°] | RMS e hedged, away from onsets [°] | "
              "residual p2p per hold [°] | on limits (pos / rate) | max overshoot | "
              "v_ad vs Δ: corr / nRMS | v_ad vs Δ_h: corr / nRMS |\n|---|---|---|---|---|---|---|---|---|---|")


def _steps_table(r):
    lines = [f"**{r['label']}** (±{r['amplitude_deg']:g}°)", "",
             "| step at | from → to [°] | θ rise [s] | θ overshoot | θ settling (5 %) [s] | ref. rise [s] | "
             "ref. overshoot | ref. settling [s] | θ 50 % lag behind unhedged [s] | ‖W‖ start → end (max) | "
             "‖V‖ start → end (max) |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for s, w in zip(r["steps"], r["weights"]):
        lag = (None if s["t50_theta_s"] is None or s["t50_unhedged_s"] is None
               else s["t50_theta_s"] - s["t50_unhedged_s"])
        th, rm = s["theta"], s["reference"]
        lines.append(
            f"| {s['t_onset']:.0f} s | {s['from']:+.0f} → {s['to']:+.0f} | {_f(th['rise_s'])} | "
            f"{_pct(th['overshoot'])} | "
            f"{_f(th['settling_s'], '{:.2f}') if th['settling_s'] is not None else 'not settled'} | "
            f"{_f(rm['rise_s'])} | {_pct(rm['overshoot'])} | {_f(rm['settling_s'])} | {_f(lag, '{:+.3f}')} | "
            f"{w['W_start']:.3f} → {w['W_end']:.3f} ({w['W_max']:.3f}) | "
            f"{w['V_start']:.3f} → {w['V_end']:.3f} ({w['V_max']:.3f}) |")
    return "\n".join(lines)


CLAIM_TEXT = {
    "no_nn_limit_cycle": ("Fig. 5: without the NN a limit cycle, actuator on its limits throughout",
                          "every hold's p2p ≥ 20 % of the step; on limits ≥ 50 %"),
    "nn_oscillation_smaller": ("Fig. 6 vs 5: with the NN the residual oscillation is several times smaller",
                               "mean p2p ratio no NN / NN ≥ 3"),
    "nn_acceptable_tracking": ("Fig. 6: acceptable tracking of the hedged command, brief periods on limits",
                               "RMS e (hedged) away from onsets ≤ 10 % of the step; on limits ≤ 25 %"),
    "weights_return": ("Fig. 7a-b: weights return toward zero after each step (σ-modification)",
                       "‖W‖, ‖V‖ at a step's end ≤ 25 % of their peak in it"),
    "lags_unhedged_leads_hedged": ("Fig. 6: θ lags the unhedged command but leads the hedged one",
                                   "θ reaches 50 % of each step after the unhedged, before the hedged model"),
    "v_ad_approximates_Delta": ("Fig. 7c: v_ad approximates Δ except at command onsets (Δ as eq. 78)",
                                "loop stable; away from onsets corr ≥ 0.8, nRMS ≤ 0.5; nRMS near onsets larger"),
    "v_ad_approximates_Delta_h": ("Fig. 7c with Δ_h = Δ + v_h (what the hedged error dynamics see)",
                                  "same"),
}


def _measured(m):
    return ", ".join(f"{k} {v:.2f}" for k, v in m.items())


def write_report(res, folder: Path) -> None:
    lines = ["# The paper's R-50 results, measured", "",
             "Generated by `python -m aofc_rt.studies.r50.paper` "
             f"in {res['elapsed_s']:.0f} s on {res['jobs']} processes. "
             f"Scenario: steps of ±A (A = {AMPLITUDE_DEG:g}° unless stated) at 1, 4, 7, 10 s, held 3 s, "
             "13 s in all; controller at 200 Hz unless stated. Angles in degrees; 'away from onsets' "
             f"leaves out the {metrics.ONSET_WINDOW:g} s after each step; nRMS = RMS(v_ad − Δ)/RMS(Δ).", "",
             "Designs: **paper** = `r50.paper_design()` (Q = I); **tuned** = "
             "`studies.r50.study.tuned_design()`, the same but Q = 2 diag(10⁴, 1, 1) in the Lyapunov equation "
             "(eq. 64), a choice the paper leaves open.", "",
             "## Claims", "", "| claim (paper) | test | " + " | ".join(res["claims"]) + " |",
             "|---|---|" + "---|" * len(res["claims"])]
    names = list(CLAIM_TEXT)
    for name in names:
        cells = []
        for cl in res["claims"].values():
            c = cl.get(name)
            cells.append("–" if c is None else f"{'**holds**' if c['holds'] else 'fails'}: {_measured(c['measured'])}")
        lines.append(f"| {CLAIM_TEXT[name][0]} | {CLAIM_TEXT[name][1]} | " + " | ".join(cells) + " |")
    lines += ["", "## Figure runs", "", RUN_HEADER] + [run_row(r) for r in res["figures"]]
    lines += ["", "## Steps", ""]
    for r in res["figures"]:
        lines += [_steps_table(r), ""]
    lines += ["## Ablations", "", RUN_HEADER] + [run_row(r) for r in res["ablations"]]
    lines += ["", "## Why Fig. 7c does not reproduce", "",
              "v_ad against a static gain on the learning signal Êᵀ P B̄ (R² of v_ad ≈ a·Êᵀ P B̄) and how much "
              "of Δ it cancels, as the NN's choices change (paper design otherwise, ±10°).", "",
              "| choice | state | τ_W = 1/(Γ_W k) [ms] | a | R² | v_ad vs Δ: corr / nRMS | v_ad vs Δ_h: corr / nRMS | "
              "max residual p2p [°] | RMS e away [°] | weights on their bound |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for name, r in res["fig7c_study"]:
        if r["state"] in ("diverged", "infeasible"):
            lines.append(f"| {name} | {r['state']} |" + " |" * 8)
            continue
        qs, a, ah = r["quasi_static"], r["v_ad_vs_Delta"], r["v_ad_vs_Delta_h"]
        lines.append(f"| {name} | {r['state']} | {1000 * qs['tau_W_s']:.1f} | {qs['gain']:.2f} | {qs['r2']:.3f} | "
                     f"{_f(a['corr_away'])} / {_f(a['nrms_away'])} | {_f(ah['corr_away'])} / {_f(ah['nrms_away'])} | "
                     f"{r['max_residual_p2p_deg']:.2f} | {r['rms_e_hedged_away_deg']:.2f} | "
                     f"{_pct(r['projected_fraction'])} |")
    lines += ["", "## Robustness", ""] + robustness_lines(res["robustness"])
    (folder / "metrics.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def robustness_lines(maps, amplitude_deg: float = AMPLITUDE_DEG) -> list[str]:
    """The robustness maps of :func:`aofc_rt.studies.r50.robustness.run_maps` as Markdown tables (a list of lines)."""
    lines = [f"Largest residual p2p θ in % of the step (±{amplitude_deg:g}°), NN on; rows M̂q/Mq, columns "
              "M̂δ/Mδ. o: oscillating (> 20 %), ×: diverged, –: violates eq. 22 (|M̂δ| > |Mδ|/2).", ""]
    for d, grid in maps["grid"].items():
        counts = {s: sum(c["state"] == s for c in grid.values()) for s in robustness.STATES}
        lines += [f"**{d} design**: " + ", ".join(f"{v} {k}" for k, v in counts.items()), "",
                  "| M̂q/Mq \\ M̂δ/Mδ | " + " | ".join(f"{a:g}" for a in maps["md_ratios"]) + " |",
                  "|---|" + "---|" * len(maps["md_ratios"])]
        for b in maps["mq_ratios"]:
            cells = []
            for a in maps["md_ratios"]:
                c = grid[f"{a:g},{b:g}"]
                if c["state"] == "infeasible":
                    cells.append("–")
                elif c["state"] == "diverged":
                    cells.append("×")
                else:
                    v = 100 * c["max_residual_p2p_deg"] / amplitude_deg
                    cells.append(f"{v:.0f}{' o' if c['state'] == 'oscillating' else ''}")
            lines.append(f"| {b:g} | " + " | ".join(cells) + " |")
        lines.append("")
    lines += ["Plant delay T_D (controller's actuator model keeps 30 ms): largest residual p2p / RMS e away "
              "from onsets, % of the step.", "",
              "| design | " + " | ".join(f"{1000 * t:g} ms" for t in maps["td_values"]) + " |",
              "|---|" + "---|" * len(maps["td_values"])]
    for d, series in maps["td"].items():
        cells = []
        for c in series.values():
            if c["state"] == "diverged":
                cells.append("×")
            else:
                cells.append(f"{100 * c['max_residual_p2p_deg'] / amplitude_deg:.0f} / "
                             f"{100 * c['rms_e_hedged_away_deg'] / amplitude_deg:.0f}"
                             f"{' o' if c['state'] == 'oscillating' else ''}")
        lines.append(f"| {d} | " + " | ".join(cells) + " |")
    return lines
