"""``python -m aofc_rt.studies.r50.laws [OUT]``: the three adaptation laws side by side on the paper's scenario.

The laws (:data:`aofc_rt.studies.r50.cases.LAWS`, each a design of :data:`aofc_rt.studies.r50.cases.DESIGNS`, the
paper's numbers otherwise): ``paper`` (eq. 66), ``composite`` (eq. 66 plus a fit of the NN to the
filtered hedged-error estimate Δ̂_h) and ``observer`` (no NN: v_ad = Δ̂_h), and a control,
``observer_f40`` (the observer with the composite law's filter): :data:`COMPARED`. Writes into OUT (default
``out/laws/``) ``metrics.json``, ``metrics.md`` and Figs. 6-7 for the composite law, Fig. 6 for the
observer (:func:`figures`, with matplotlib): the comparison (:func:`comparison_cases`), the
ablations (:func:`ablation_cases`: sample rate, amplitude, sensor noise, hedge), the plant's actuator
away from the controller's model (:func:`mismatch_cases`), the robustness maps
of :mod:`aofc_rt.studies.r50.robustness` for each law and, with ``--jsbsim``, the laws on the JSBSim aircraft
(:func:`jsbsim_runs`). docs/paper.md, "Beyond the paper", quotes these tables.
"""
from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from ... import metrics
from ...r50 import DEG
from . import robustness
from .cases import AMPLITUDE_DEG, LAWS, Case
from .report import RUN_HEADER, _f, _pct, robustness_lines, run_row, write_json
from .runner import run_cases

__all__ = ["LAWS", "COMPARED", "JSBSIM_KW", "RATES", "AMPLITUDES", "NOISE", "NOISE_SEED", "MISMATCH_TD",
           "MISMATCH_TAU", "comparison_cases", "ablation_cases", "mismatch_cases", "extras",
           "run_all", "jsbsim_runs", "write_report", "figures", "main", "LAW_HEADER", "law_row", "compact_lines"]

#: The designs compared: the three laws and the control ``observer_f40`` (the observer with the composite
#: law's filter F = 40²/(s + 40)², :func:`aofc_rt.studies.r50.cases.observer_f40_design`).
COMPARED = (*LAWS, "observer_f40")
#: :func:`aofc_rt.jsbsim.design` keywords of each compared design.
JSBSIM_KW: dict[str, dict[str, Any]] = {
    "paper": {"adaptation": "paper"}, "composite": {"adaptation": "composite"}, "observer": {"adaptation": "observer"},
    "observer_f40": {"adaptation": "observer", "filter_bandwidths": (40.0, 40.0)}}
#: Controller sample rates [Hz] of the ablations (the paper: 200 Hz).
RATES = (50.0, 100.0, 200.0, 500.0, 1000.0)
#: Step amplitudes [°] of the ablations (the study's 10° and 5°, and a larger one).
AMPLITUDES = (5.0, 10.0, 15.0)
#: Sensor noise of the ablations: (σ_θ [°], σ_q [°/s]), white Gaussian per controller sample.
NOISE = ((0.05, 0.2), (0.1, 0.5), (0.2, 1.0), (0.5, 2.0))
#: The seed of every noisy run (the same noise sequence for each law: a paired comparison).
NOISE_SEED = 14
#: The actuator the plant has where the controller's model (and so Δ̂_h's û) keeps T_D = 30 ms, τ = 40 ms:
#: plant delays [s] past the maps' 45 ms edge, and plant lags [s].
MISMATCH_TD = (0.045, 0.05, 0.055, 0.06, 0.07)
MISMATCH_TAU = (0.02, 0.06, 0.08, 0.1, 0.12)


def comparison_cases() -> list[Case]:
    """The paper's scenario (±10°, 200 Hz) without the NN and with each law."""
    return [Case("paper, no NN", "paper", {"adaptive": False}), *(Case(law, law) for law in COMPARED)]


def ablation_cases(laws=COMPARED) -> list[Case]:
    """Per law: the sample rates, the amplitudes, the sensor noise levels and the hedge off."""
    cases = []
    for law in laws:
        cases += [Case(f"{law}: {r:g} Hz", law, {"rate_hz": r}) for r in RATES if r != 200.0]
        cases += [Case(f"{law}: ±{a:g}°", law, amplitude_deg=a) for a in AMPLITUDES if a != AMPLITUDE_DEG]
        cases += [Case(f"{law}: noise θ {th:g}°, q {q:g}°/s", law, sensors=(th, q, NOISE_SEED)) for th, q in NOISE]
        cases += [Case(f"{law}: hedge off", law, {"hedge": False})]
    return cases


def mismatch_cases(laws=COMPARED) -> list[Case]:
    """Per law: the plant's actuator delay T_D and lag τ away from the controller's model (30 ms, 40 ms)."""
    cases = []
    for law in laws:
        cases += [Case(f"{law}: T_D {1000 * t:g} ms", law, plant={"T_D": t}) for t in MISMATCH_TD]
        cases += [Case(f"{law}: τ {1000 * t:g} ms", law, plant={"tau": t}) for t in MISMATCH_TAU]
    return cases


def extras(out: dict) -> dict:
    """Numbers beyond :func:`aofc_rt.studies.r50.evaluation.evaluate`: control activity and the estimate Δ̂_h.

    ``rms_delta_cmd_rate_deg_s``: RMS of the commanded surface rate (first difference of δ_cmd / dt)
    away from onsets (:func:`aofc_rt.metrics.away_from_onsets`: the steps themselves make jumps of δ_cmd
    whose rate grows with the sample rate), a measure of how much sensor noise reaches the actuator;
    ``Delta_h_hat_vs_Delta_h``: :func:`aofc_rt.metrics.approximation` of Δ_h by the estimate Δ̂_h;
    ``rms_eps``: RMS of the composite fit error ε (0 for the other laws).
    """
    t, u = out["t"], out["delta_cmd"]
    rate = np.diff(u) / (t[1] - t[0])
    away = metrics.away_from_onsets(out)
    away = away[1:] & away[:-1]
    rms_rate = float(np.sqrt(np.mean(rate[away] ** 2))) / DEG if away.any() else np.nan
    res: dict[str, Any] = {"rms_delta_cmd_rate_deg_s": rms_rate, "rms_eps": float(np.sqrt(np.mean(out["eps"] ** 2)))}
    if "Delta" in out:
        res["Delta_h_hat_vs_Delta_h"] = metrics.approximation({**out, "v_ad": out["Delta_h_hat"]}, "Delta_h")
    return res


def _runs(cases, jobs, label):
    """run_cases with the outputs kept, each result with :func:`extras` (the outputs then dropped)."""
    res = []
    for r, out in run_cases(cases, keep=True, jobs=jobs, label=label):
        if out is not None and r.get("state") not in ("diverged", "infeasible"):
            r.update(extras(out))
        res.append(r)
    return res


LAW_HEADER = (RUN_HEADER.split("\n")[0] + " Δ̂_h vs Δ_h: corr / nRMS | RMS dδ_cmd/dt [°/s] |\n"
              + RUN_HEADER.split("\n")[1] + "---|---|")


def law_row(r: dict) -> str:
    """One line of :data:`LAW_HEADER`'s table: :func:`aofc_rt.studies.r50.report.run_row` and the :func:`extras`."""
    if r["state"] in ("diverged", "infeasible"):
        return run_row(r) + " |"
    e = r.get("Delta_h_hat_vs_Delta_h")
    est = "–" if e is None else f"{_f(e['corr_away'])} / {_f(e['nrms_away'])}"
    return run_row(r) + f" {est} | {r['rms_delta_cmd_rate_deg_s']:.0f} |"


def run_all(*, jobs: int | None = None, coarse: bool = False, maps: bool = True) -> dict:
    """The comparison, the ablations, the actuator mismatch and (``maps``) the robustness maps of each law."""
    t0 = time.perf_counter()
    res: dict[str, Any] = {"jobs": jobs, "comparison": _runs(comparison_cases(), jobs, "laws: comparison"),
                           "ablations": _runs(ablation_cases(), jobs, "laws: ablations"),
                           "mismatch": _runs(mismatch_cases(), jobs, "laws: actuator mismatch")}
    if maps:
        grid = dict(md=robustness.MD_RATIOS[::3], mq=robustness.MQ_RATIOS[::3],
                    td=robustness.TD_VALUES[::2]) if coarse else {}
        res["robustness"] = robustness.run_maps(COMPARED, jobs=jobs, **grid)
    res["elapsed_s"] = time.perf_counter() - t0
    return res


def jsbsim_runs(aircraft=("c172p", "c182"), cases=("nominal", "effectiveness -50 %", "c.g. 3 in aft", "delay x2"),
                *, laws=COMPARED, duration: float = 30.0) -> dict:
    """Each of ``laws`` (:data:`JSBSIM_KW`), hedge on, on the JSBSim scenario (:func:`aofc_rt.studies.jsbsim.study`).

    The c182 flies at the c172p's condition. Returns {aircraft: {(case, law): numbers of
    :func:`aofc_rt.studies.jsbsim.evaluate`, :func:`extras` less the Δ_h comparison (JSBSim gives no Δ) and
    ``rms_e_unhedged_deg``, RMS(y_rm,unhedged − θ) over the run}};
    the paper's law is the study's "NN + hedge" design.
    """
    from .. import jsbsim
    res: dict[str, Any] = {}
    for ac in aircraft:
        cond = jsbsim.CONDITIONS.get(ac, jsbsim.CONDITIONS["c172p"])
        res[ac] = {}
        for law in laws:
            _, runs = jsbsim.study(ac, duration=duration, designs=("NN + hedge",), cases=tuple(cases),
                                   design_kw=JSBSIM_KW[law], **cond)
            for (cname, _d), (_dsg, out, num) in runs.items():
                if not num["diverged"]:
                    num = {**num, **extras(out),
                           "rms_e_unhedged_deg": metrics.rms_tracking_error(out, "y_rm_unhedged") / DEG}
                res[ac][(cname, law)] = num
    return res


def compact_lines(results: list[dict], laws=COMPARED) -> list[str]:
    """``results`` labelled "law: variant" as one row per variant, a column per law (a list of lines).

    Each cell: largest residual p2p [°] / RMS(y_rm − θ) away from onsets [°] / on a limit / RMS dδ_cmd/dt
    away from onsets [°/s], "o" when oscillating, or the state when diverged or infeasible.
    """
    by: dict[str, dict[str, dict]] = {}
    for r in results:
        law, variant = r["label"].split(": ", 1)
        by.setdefault(variant, {})[law] = r
    lines = ["| variant | " + " | ".join(laws) + " |", "|---|" + "---|" * len(laws)]
    for variant, row in by.items():
        cells = []
        for law in laws:
            c = row.get(law)
            if c is None:
                cells.append("")
            elif c["state"] in ("diverged", "infeasible"):
                cells.append(c["state"])
            else:
                cells.append(f"{c['max_residual_p2p_deg']:.2f} / {c['rms_e_hedged_away_deg']:.2f} / "
                             f"{_pct(c['limits']['either'])} / {c['rms_delta_cmd_rate_deg_s']:.0f}"
                             f"{' o' if c['state'] == 'oscillating' else ''}")
        lines.append(f"| {variant} | " + " | ".join(cells) + " |")
    return lines


def _jsbsim_lines(js: dict) -> list[str]:
    lines = []
    for ac, runs in js.items():
        lines += [f"**{ac}** (`aofc_rt.studies.r50.laws.jsbsim_runs`; hedge on; the paper's law is the JSBSim study's "
                  "\"NN + hedge\")", "",
                  "| case | law | RMS(y_rm − θ) away [°] | RMS(y_rm,unhedged − θ) [°] | RMS(y_com − θ) [°] | "
                  "max residual p2p / step | on a limit | max overshoot | RMS dδ_cmd/dt [°/s] |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for (cname, law), r in runs.items():
            if r["diverged"]:
                lines.append(f"| {cname} | {law} | diverged | | | | | | |")
                continue
            lines.append(f"| {cname} | {law} | {r['rms_e_hedged_away_deg']:.3f} | {r['rms_e_unhedged_deg']:.3f} | "
                         f"{r['rms_e_command_deg']:.3f} | "
                         f"{r['max_residual_p2p_frac']:.3f} | {_pct(r['limit_fraction'])} | "
                         f"{_pct(r['max_overshoot'])} | {r['rms_delta_cmd_rate_deg_s']:.1f} |")
        lines.append("")
    return lines


def write_report(res: dict, folder: Path) -> None:
    """``metrics.md``: the tables of docs/paper.md's "Beyond the paper" section."""
    lines = ["# The adaptation laws on the paper's R-50 scenario", "",
             f"Generated by `python -m aofc_rt.studies.r50.laws` in {res['elapsed_s']:.0f} s. Scenario as "
             "`python -m aofc_rt.studies.r50.paper` (±10°, 200 Hz unless stated); noise: white Gaussian per sample, "
             f"seed {NOISE_SEED}, the metrics on the true θ.", "",
             "## Comparison", "", LAW_HEADER] + [law_row(r) for r in res["comparison"]]
    lines += ["", "## Ablations", "", "Each cell: largest residual p2p [°] / RMS(y_rm − θ) away from onsets [°] / "
              "on a limit / RMS dδ_cmd/dt away from onsets [°/s]; o: oscillating.", ""]
    lines += compact_lines(res["ablations"]) + ["", "In full:", "", LAW_HEADER] + [law_row(r) for r in res["ablations"]]
    lines += ["", "## Actuator mismatch", "", "The plant's actuator delay T_D or lag τ differs from the controller's "
              "model (T_D = 30 ms, τ = 40 ms), which the hedge and Δ̂_h's û use. Cells as above.", ""]
    lines += compact_lines(res["mismatch"]) + ["", "In full:", "", LAW_HEADER]
    lines += [law_row(r) for r in res["mismatch"]]
    if "robustness" in res:
        lines += ["", "## Robustness", ""] + robustness_lines(res["robustness"])
    if "jsbsim" in res:
        lines += ["", "## JSBSim aircraft", ""] + _jsbsim_lines(res["jsbsim"])
    (folder / "metrics.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def figures(folder: Path, dpi: int = 100) -> list[str]:
    """Fig. 6 of ``python -m aofc_rt.studies.r50.paper`` for the composite law and the observer, Fig. 7 for the
    composite law (the observer has no weights): the PNG names."""
    from .cases import simulate
    from .paper import figure_nn, figure_pitch
    names = []
    for law, title in (("composite", "composite law (F = 40²/(s + 40)², Γ_c = 100)"),
                       ("observer", "disturbance observer (F = 100²·30/((s + 100)²(s + 30)))")):
        _, out = simulate(Case(law, law))
        figure_pitch(out, folder / f"fig6_{law}.png", f"Fig. 6 — {title}", dpi)
        names.append(f"fig6_{law}.png")
        if law == "composite":
            figure_nn(out, folder / f"fig7_{law}.png", f"Fig. 7 — {title}", dpi)
            names.append(f"fig7_{law}.png")
    return names


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default="out/laws", help="folder to write into (default out/laws)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count(), help="processes (default: all cores)")
    ap.add_argument("--coarse", action="store_true", help="coarse robustness maps (quick look)")
    ap.add_argument("--no-maps", action="store_true", help="without the robustness maps")
    ap.add_argument("--jsbsim", action="store_true", help="also the laws on the JSBSim aircraft (c172p, c182)")
    ap.add_argument("--dpi", type=int, default=100)
    args = ap.parse_args(argv)
    folder = Path(args.out)
    folder.mkdir(parents=True, exist_ok=True)
    res = run_all(jobs=args.jobs, coarse=args.coarse, maps=not args.no_maps)
    if args.jsbsim:
        res["jsbsim"] = jsbsim_runs()
    js = res.get("jsbsim")
    write_json({**res, "jsbsim": {ac: [{"case": c, "law": law, **r} for (c, law), r in runs.items()]
                                  for ac, runs in js.items()}} if js else res, folder / "metrics.json")
    write_report(res, folder)
    try:
        pngs = " ".join(figures(folder, args.dpi))
    except ImportError as exc:            # matplotlib is the extra aofc_rt[plot]
        pngs = f"(no figures: {exc})"
    print(f"wrote {folder}/metrics.json, metrics.md {pngs} ({res['elapsed_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
