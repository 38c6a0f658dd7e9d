"""``python -m aofc_rt.paper [OUT]``: the paper's Figures 5-7 again, every claim measured, ablations, maps.

Writes into OUT (default ``out/paper/``): ``fig5.png`` and ``fig6.png`` (pitch tracking without
and with the NN), ``fig7.png`` (W, V, Δ against v_ad), the same for the tuned design
(``fig6_tuned.png``, ``fig7_tuned.png``), ``robustness.png`` (maps), ``metrics.json`` and
``metrics.md``. All runs go to every core; a progress bar shows on stderr.
"""
from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from . import metrics, r50, robustness
from .study import AMPLITUDE_DEG, CLAIMS, Case, claims, jsonable, run_cases, tuned_design  # noqa: F401

__all__ = ["main", "FIGURE_CASES", "ablation_cases", "FIG7C_STUDY", "figure_pitch", "figure_nn"]

DEG = r50.DEG

FIGURE_CASES = (
    Case("paper, no NN", "paper", {"adaptive": False}),
    Case("paper, NN", "paper"),
    Case("tuned, NN", "tuned"),
)


def ablation_cases():
    """The ablations of the report, for the paper's design and the tuned one."""
    cases = []
    for d in ("paper", "tuned"):
        variants = [("NN", {}, 10.0), ("NN off", {"adaptive": False}, 10.0), ("hedge off", {"hedge": False}, 10.0),
                    ("NN and hedge off", {"adaptive": False, "hedge": False}, 10.0)]
        if d == "tuned":
            variants = [v for v in variants if v[1].get("adaptive", True)]   # Q only enters the NN
        variants += [(f"{r} Hz", {"rate_hz": float(r)}, 10.0) for r in (100, 500, 1000)]
        variants += [("5° steps", {}, 5.0)]
        if d == "paper":
            variants += [("5° steps, NN off", {"adaptive": False}, 5.0)]
        cases += [Case(f"{d}: {name}", d, over, amplitude_deg=amp) for name, over, amp in variants]
    return cases


# Why Fig. 7c does not reproduce: the choices that set how much of Δ the NN can cancel.
FIG7C_STUDY = (
    ("paper (Q = I, k = 5, Γ_W = 50)", Case("paper", "paper")),
    *((f"Q = {q:g} I (open)", Case(f"q{q:g}", "paper", {"q_lyap": q})) for q in (0.5, 1.5, 2.0, 2.5, 3.0)),
    *((f"k = {k:g} (paper: 5)", Case(f"k{k:g}", "paper", {"k_sigma": k})) for k in (2.5, 10.0)),
    *((f"Γ_W = {g:g} (paper: 50)", Case(f"gW{g:g}", "paper", {"gamma_W": g})) for g in (5.0, 500.0)),
    ("slow leakage: k = 0.5, Γ_W = 5", Case("slow", "paper", {"k_sigma": 0.5, "gamma_W": 5.0})),
    ("μ: θ inputs × 10 (open)", Case("mu", "paper", {"mu_scale": [1, 1, 1] + [10] * 5})),
    ("μ spacing d = 40 ms (open)", Case("d40", "paper", {"nn_spacing_s": 0.04})),
    ("n1 = 8 (open)", Case("n1", "paper", {"n1": 8})),
    ("PCH model without delay (open)", Case("nodelay", "paper", {"act_delay_s": 0.0})),
    *((f"Q = 2 diag({qe:g}, 1, 1) (open)", Case(f"qe{qe:g}", "tuned", {"q_e": qe}))
      for qe in (1e3, 3e3, 1e4, 1.5e4, 2.5e4)),
)


# ---- figures -----------------------------------------------------------------------------------
def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _onset_shading(ax, out, color="0.9"):
    t = out["t"]
    for i in metrics.onsets(out):
        ax.axvspan(t[i], t[i] + metrics.ONSET_WINDOW, color=color, lw=0, zorder=0)


def figure_pitch(out, path, title, dpi=100):
    """Fig. 5/6: (a) unhedged and hedged reference model and θ; (b) δ_cmd and δ; (c) δ rate."""
    plt = _plt()
    t = out["t"]
    fig, ax = plt.subplots(3, 1, figsize=(8, 8.5), sharex=True,
                           gridspec_kw={"height_ratios": [1.3, 1, 0.8]})
    ax[0].plot(t, out["y_rm_unhedged"] / DEG, "-.", color="tab:blue", label="unhedged reference model")
    ax[0].plot(t, out["y_rm"] / DEG, "--", color="tab:orange", label="hedged reference model")
    ax[0].plot(t, out["theta"] / DEG, "-", color="k", lw=1.2, label="pitch attitude θ")
    ax[0].set_ylabel("pitch [deg]")
    ax[0].legend(fontsize=8, loc="lower left")
    ax[0].set_title("a) pitch tracking", fontsize=10, loc="left")
    lim = r50.POS_LIMIT / DEG
    ax[1].plot(t, out["delta_cmd"] / DEG, color="tab:red", lw=0.9, label="δ_cmd")
    ax[1].plot(t, out["delta"] / DEG, color="k", lw=1.2, label="actuator position δ")
    for s in (-1, 1):
        ax[1].axhline(s * lim, color="gray", ls=":", lw=1)
    ax[1].text(t[-1], lim, f" ±{lim:g}°", va="bottom", ha="right", fontsize=8, color="gray")
    ax[1].set_ylim(-4 * lim, 4 * lim)
    ax[1].set_ylabel("δ [deg]")
    ax[1].legend(fontsize=8, loc="lower left", ncol=2)
    ax[1].set_title("b) command and actuator position (δ_cmd clipped to the axes)", fontsize=10, loc="left")
    rate = np.gradient(out["delta"], t) / DEG
    rl = r50.RATE_LIMIT / DEG
    ax[2].plot(t, rate, color="k", lw=1)
    for s in (-1, 1):
        ax[2].axhline(s * rl, color="gray", ls=":", lw=1)
    ax[2].text(t[-1], rl, f" ±{rl:g}°/s", va="bottom", ha="right", fontsize=8, color="gray")
    ax[2].set_ylim(-1.3 * rl, 1.3 * rl)
    ax[2].set_ylabel("dδ/dt [deg/s]")
    ax[2].set_xlabel("time [s]")
    ax[2].set_title("c) actuator rate", fontsize=10, loc="left")
    on = metrics.limit_fractions(out)
    fig.suptitle(f"{title}\nactuator on a limit {100 * on['either']:.0f} % of the time "
                 f"(position {100 * on['position']:.0f} %, rate {100 * on['rate']:.0f} %)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def figure_nn(out, path, title, dpi=100):
    """Fig. 7: (a) W history, (b) V history, (c) Δ, Δ_h and v_ad (onset windows shaded)."""
    plt = _plt()
    t = out["t"]
    n = len(t)
    fig, ax = plt.subplots(3, 1, figsize=(8, 8.5), sharex=True)
    ax[0].plot(t, out["W"], lw=0.9)
    ax[0].set_ylabel("W")
    ax[0].set_title("a) output-layer weights W (bias first)", fontsize=10, loc="left")
    ax[1].plot(t, out["V"].reshape(n, -1), lw=0.6)
    ax[1].set_ylabel("V")
    ax[1].set_title("b) input-layer weights V", fontsize=10, loc="left")
    _onset_shading(ax[2], out)
    ax[2].plot(t, out["Delta"], color="tab:blue", lw=0.8, label="Δ (eq. 78, with δ_cmd)")
    ax[2].plot(t, metrics.delta_h(out), color="tab:green", lw=0.8, label="Δ_h = Δ + v_h (with û)")
    ax[2].plot(t, out["v_ad"], color="k", lw=1.3, label="v_ad")
    a, ah = metrics.approximation(out, "Delta"), metrics.approximation(out, "Delta_h")
    ax[2].set_title(f"c) inversion error and NN output; away from onsets (unshaded): "
                    f"corr {a['corr_away']:.2f} / {ah['corr_away']:.2f}, "
                    f"nRMS {a['nrms_away']:.2f} / {ah['nrms_away']:.2f} (Δ / Δ_h)", fontsize=9, loc="left")
    lo, hi = np.percentile(np.r_[out["Delta"], out["v_ad"]], [0.5, 99.5])
    pad = 0.15 * (hi - lo)
    ax[2].set_ylim(lo - pad, hi + pad)
    ax[2].set_ylabel("[rad/s²]")
    ax[2].set_xlabel("time [s]")
    ax[2].legend(fontsize=8, loc="upper right", ncol=3, framealpha=0.9)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


# ---- report ------------------------------------------------------------------------------------
def _f(x, fmt="{:.2f}"):
    return "–" if x is None or x != x else fmt.format(x)      # None or NaN (v_ad ≡ 0: no correlation)


def _pct(x):
    return "–" if x is None else f"{100 * x:.0f} %"


def _row(r):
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
        lag = None if s["t50_theta_s"] is None or s["t50_unhedged_s"] is None else s["t50_theta_s"] - s["t50_unhedged_s"]
        th, rm = s["theta"], s["reference"]
        lines.append(
            f"| {s['t_onset']:.0f} s | {s['from']:+.0f} → {s['to']:+.0f} | {_f(th['rise_s'])} | {_pct(th['overshoot'])} | "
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
             f"Generated by `python -m aofc_rt.paper` in {res['elapsed_s']:.0f} s on {res['jobs']} processes. "
             f"Scenario: steps of ±A (A = {AMPLITUDE_DEG:g}° unless stated) at 1, 4, 7, 10 s, held 3 s, "
             "13 s in all; controller at 200 Hz unless stated. Angles in degrees; 'away from onsets' "
             f"leaves out the {metrics.ONSET_WINDOW:g} s after each step; nRMS = RMS(v_ad − Δ)/RMS(Δ).", "",
             "Designs: **paper** = `r50.paper_design()` (Q = I); **tuned** = `study.tuned_design()`, the same "
             "but Q = 2 diag(10⁴, 1, 1) in the Lyapunov equation (eq. 64), a choice the paper leaves open.", "",
             "## Claims", "", "| claim (paper) | test | " + " | ".join(res["claims"]) + " |",
             "|---|---|" + "---|" * len(res["claims"])]
    names = list(CLAIM_TEXT)
    for name in names:
        cells = []
        for key, cl in res["claims"].items():
            c = cl.get(name)
            cells.append("–" if c is None else f"{'**holds**' if c['holds'] else 'fails'}: {_measured(c['measured'])}")
        lines.append(f"| {CLAIM_TEXT[name][0]} | {CLAIM_TEXT[name][1]} | " + " | ".join(cells) + " |")
    lines += ["", "## Figure runs", "", RUN_HEADER] + [_row(r) for r in res["figures"]]
    lines += ["", "## Steps", ""]
    for r in res["figures"]:
        lines += [_steps_table(r), ""]
    lines += ["## Ablations", "", RUN_HEADER] + [_row(r) for r in res["ablations"]]
    lines += ["", "## Why Fig. 7c does not reproduce", "",
              "v_ad against a static gain on the learning signal Êᵀ P B̄ (R² of v_ad ≈ a·Êᵀ P B̄) and how much "
              "of Δ it cancels, as the NN's choices change (paper design otherwise, ±10°).", "",
              "| choice | state | τ_W = 1/(Γ_W k) [ms] | a | R² | v_ad vs Δ: corr / nRMS | v_ad vs Δ_h: corr / nRMS | "
              "max residual p2p [°] | RMS e away [°] | weights on their bound |", "|---|---|---|---|---|---|---|---|---|---|"]
    for name, r in res["fig7c_study"]:
        if r["state"] in ("diverged", "infeasible"):
            lines.append(f"| {name} | {r['state']} |" + " |" * 8)
            continue
        qs, a, ah = r["quasi_static"], r["v_ad_vs_Delta"], r["v_ad_vs_Delta_h"]
        lines.append(f"| {name} | {r['state']} | {1000 * qs['tau_W_s']:.1f} | {qs['gain']:.2f} | {qs['r2']:.3f} | "
                     f"{_f(a['corr_away'])} / {_f(a['nrms_away'])} | {_f(ah['corr_away'])} / {_f(ah['nrms_away'])} | "
                     f"{r['max_residual_p2p_deg']:.2f} | {r['rms_e_hedged_away_deg']:.2f} | "
                     f"{_pct(r['projected_fraction'])} |")
    maps = res["robustness"]
    lines += ["", "## Robustness", "",
              f"Largest residual p2p θ in % of the step (±{AMPLITUDE_DEG:g}°), NN on; rows M̂q/Mq, columns "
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
                    v = 100 * c["max_residual_p2p_deg"] / AMPLITUDE_DEG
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
                cells.append(f"{100 * c['max_residual_p2p_deg'] / AMPLITUDE_DEG:.0f} / "
                             f"{100 * c['rms_e_hedged_away_deg'] / AMPLITUDE_DEG:.0f}"
                             f"{' o' if c['state'] == 'oscillating' else ''}")
        lines.append(f"| {d} | " + " | ".join(cells) + " |")
    (folder / "metrics.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default="out/paper", help="folder to write into (default out/paper)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count(), help="processes (default: all cores)")
    ap.add_argument("--coarse", action="store_true", help="coarse robustness maps (quick look)")
    ap.add_argument("--dpi", type=int, default=100)
    args = ap.parse_args(argv)
    folder = Path(args.out)
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()

    fig_runs = run_cases(FIGURE_CASES, keep=True, jobs=args.jobs, label="figure runs")
    outs = {c.label: o for c, (_, o) in zip(FIGURE_CASES, fig_runs)}
    figure_pitch(outs["paper, no NN"], folder / "fig5.png", "Fig. 5 — pitch tracking without NN (paper design)", args.dpi)
    figure_pitch(outs["paper, NN"], folder / "fig6.png", "Fig. 6 — pitch tracking with NN (paper design)", args.dpi)
    figure_nn(outs["paper, NN"], folder / "fig7.png", "Fig. 7 — NN weights and inversion error vs v_ad (paper design)", args.dpi)
    figure_pitch(outs["tuned, NN"], folder / "fig6_tuned.png", "Fig. 6 — with NN, tuned design (Q = 2 diag(10⁴, 1, 1))", args.dpi)
    figure_nn(outs["tuned, NN"], folder / "fig7_tuned.png", "Fig. 7 — tuned design (Q = 2 diag(10⁴, 1, 1))", args.dpi)

    abl = [r for r, _ in run_cases(ablation_cases(), jobs=args.jobs, label="ablations")]
    study = [r for r, _ in run_cases([c for _, c in FIG7C_STUDY], jobs=args.jobs, label="Fig. 7c study")]
    by = {r["label"]: r for r in abl}
    figs = [r for r, _ in fig_runs]
    claim_sets = {
        "paper, ±10°": claims(by["paper: NN off"], by["paper: NN"]),
        "paper, ±5°": claims(by["paper: 5° steps, NN off"], by["paper: 5° steps"]),
        "tuned, ±10°": claims(by["paper: NN off"], by["tuned: NN"]),
        "tuned, ±5°": claims(by["paper: 5° steps, NN off"], by["tuned: 5° steps"]),
    }
    grid = dict(md=robustness.MD_RATIOS[::3], mq=robustness.MQ_RATIOS[::3], td=robustness.TD_VALUES[::2]) \
        if args.coarse else {}
    maps = robustness.run_maps(("paper", "tuned"), jobs=args.jobs, **grid)
    robustness.figure(maps, folder / "robustness.png", AMPLITUDE_DEG, args.dpi)

    res = {"elapsed_s": time.perf_counter() - t0, "jobs": args.jobs, "claim_thresholds": CLAIMS,
           "claims": claim_sets, "figures": figs, "ablations": abl,
           "fig7c_study": [(name, r) for (name, _), r in zip(FIG7C_STUDY, study)], "robustness": maps}
    (folder / "metrics.json").write_text(json.dumps(jsonable(res), indent=1, allow_nan=False) + "\n")
    write_report(res, folder)
    print(f"wrote {folder}/: fig5.png fig6.png fig7.png fig6_tuned.png fig7_tuned.png robustness.png "
          f"metrics.json metrics.md ({res['elapsed_s']:.0f} s)")
    for key, cl in claim_sets.items():
        print(f"  {key:<12} " + "  ".join(f"{n}: {'holds' if c['holds'] else 'FAILS'}" for n, c in cl.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
