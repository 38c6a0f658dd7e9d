"""``python -m aofc_rt.studies.r50.paper [OUT]``: the paper's Figures 5-7 again, every claim measured, ablations, maps.

Writes into OUT (default ``out/paper/``): ``fig5.png`` and ``fig6.png``
(pitch tracking without and with the NN), ``fig7.png`` (W, V, Δ against v_ad), the same for the tuned design
(``fig6_tuned.png``, ``fig7_tuned.png``), ``robustness.png`` (maps), ``metrics.json`` and
``metrics.md``. All runs go to every core; a progress bar shows on stderr.
"""
from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from ... import metrics
from ...r50 import DEG, POS_LIMIT, RATE_LIMIT
from . import _plot, robustness
from .cases import AMPLITUDE_DEG, Case
from .claims import CLAIMS, claims
from .report import write_json, write_report
from .runner import run_cases

__all__ = ["main", "FIGURE_CASES", "ablation_cases", "FIG7C_STUDY", "figure_pitch", "figure_nn"]

FIGURE_CASES = (
    Case("paper, no NN", "paper", {"adaptive": False}),
    Case("paper, NN", "paper"),
    Case("tuned, NN", "tuned"),
)


def ablation_cases():
    """The ablations of the report, for the paper's design and the tuned one."""
    cases = []
    for d in ("paper", "tuned"):
        variants: list[tuple[str, dict[str, Any], float]] = [
            ("NN", {}, 10.0), ("NN off", {"adaptive": False}, 10.0), ("hedge off", {"hedge": False}, 10.0),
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
    return _plot.pyplot()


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
    lim = POS_LIMIT / DEG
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
    rl = RATE_LIMIT / DEG
    ax[2].plot(t, rate, color="k", lw=1)
    for s in (-1, 1):
        ax[2].axhline(s * rl, color="gray", ls=":", lw=1)
    ax[2].text(t[-1], rl, f" ±{rl:g}°/s", va="bottom", ha="right", fontsize=8, color="gray")
    ax[2].set_ylim(-1.3 * rl, 1.3 * rl)
    ax[2].set_ylabel("dδ/dt [deg/s]")
    ax[2].set_xlabel("time [s]")
    ax[2].set_title("c) actuator rate", fontsize=10, loc="left")
    on = metrics.limit_fractions(out, pos_limit=POS_LIMIT, rate_limit=RATE_LIMIT)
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default="out/paper", help="folder to write into (default out/paper)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count(), help="processes (default: all cores)")
    ap.add_argument("--coarse", action="store_true", help="coarse robustness maps (quick look)")
    ap.add_argument("--dpi", type=int, default=100)
    args = ap.parse_args(argv)
    _plot.pyplot()  # without matplotlib, fail now rather than after minutes of runs
    folder = Path(args.out)
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()

    fig_runs = run_cases(FIGURE_CASES, keep=True, jobs=args.jobs, label="figure runs")
    outs = {c.label: o for c, (_, o) in zip(FIGURE_CASES, fig_runs)}
    figure_pitch(outs["paper, no NN"], folder / "fig5.png", "Fig. 5 — pitch tracking without NN (paper design)",
                 args.dpi)
    figure_pitch(outs["paper, NN"], folder / "fig6.png", "Fig. 6 — pitch tracking with NN (paper design)", args.dpi)
    figure_nn(outs["paper, NN"], folder / "fig7.png", "Fig. 7 — NN weights and inversion error vs v_ad (paper design)",
              args.dpi)
    figure_pitch(outs["tuned, NN"], folder / "fig6_tuned.png", "Fig. 6 — with NN, tuned design (Q = 2 diag(10⁴, 1, 1))",
                 args.dpi)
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
    write_json(res, folder / "metrics.json")
    write_report(res, folder)
    print(f"wrote {folder}/: fig5.png fig6.png fig7.png fig6_tuned.png fig7_tuned.png robustness.png "
          f"metrics.json metrics.md ({res['elapsed_s']:.0f} s)")
    for key, cl in claim_sets.items():
        print(f"  {key:<12} " + "  ".join(f"{n}: {'holds' if c['holds'] else 'FAILS'}" for n, c in cl.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
