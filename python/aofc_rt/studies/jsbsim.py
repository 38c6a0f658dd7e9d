"""The JSBSim study: the library's recipe on JSBSim aircraft (:mod:`aofc_rt.jsbsim`), case by design.

Each aircraft of :data:`CONDITIONS` is trimmed, identified and designed for; every design of
:data:`DESIGNS` flies every case of :data:`CASES` (plant changes the design does not know) on the
scenario :func:`scenario_command`. ``python -m aofc_rt.studies.jsbsim [OUT]`` writes the figures
and the metrics table (and, with ``--tuning``, the sweep :data:`TUNING`); docs/jsbsim.md reads them.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .. import _plot, metrics, sim, spec
from .. import design as _design
from ..jsbsim import DEG, METHODS, Model, Plant, design, identify, steps

__all__ = ["CASES", "DESIGNS", "CONDITIONS", "scenario_command", "SLOW_NN", "DESIGN_KW", "evaluate", "study",
           "TUNING", "tuning", "FIGURE_CASES", "FIGURES", "figure_pitch", "figure_nn", "main"]


#: The cases: plant keyword arguments the design does not know.
CASES: dict[str, dict[str, float]] = {"nominal": {}, "effectiveness -50 %": {"effectiveness": 0.5},
                                      "c.g. 3 in aft": {"cg_shift_in": 3.0}, "delay x2": {"delay_factor": 2.0}}
#: The designs: (adaptive, hedge); "NN" learns at the paper's rates, "slow NN" at :data:`SLOW_NN`'s.
DESIGNS: dict[str, tuple[bool, bool]] = {"linear": (False, False), "linear + hedge": (False, True),
                                         "NN": (True, False), "NN + hedge": (True, True),
                                         "slow NN": (True, False), "slow NN + hedge": (True, True)}
#: Learning slower than the loop: the weights forget in 1/(Γ_W k_σ) = 0.4 s, about 2.7/ω, where the
#: paper's Γ_W = 50 forgets in 4 ms and makes v_ad a static gain on the learning signal (docs/jsbsim.md).
SLOW_NN: dict[str, float] = {"gamma_W": 0.5, "gamma_V": 0.1}
#: :func:`design` keywords of each design beyond (adaptive, hedge).
DESIGN_KW: dict[str, dict[str, float]] = {"slow NN": SLOW_NN, "slow NN + hedge": SLOW_NN}


def scenario_command(amplitude: float = 5 * DEG) -> Callable[[float], float]:
    """Pitch-attitude steps +amplitude, 0, -amplitude from 2 s, 6 s each, then a doublet (26-28 s)."""
    a = amplitude
    return steps([(2, a), (8, 0.0), (14, -a), (20, 0.0), (26, a), (27, -a), (28, 0.0)])


def evaluate(out: dict, dsg: _design.Design, amplitude: float) -> dict:
    """The study's numbers for one run (angles in degrees; fractions of the step where stated)."""
    res: dict[str, Any] = {"diverged": bool(metrics.diverged(out, y_max=math.pi / 2))}
    if res["diverged"]:
        return res
    away = metrics.away_from_onsets(out)
    osc = metrics.residual_oscillation(out)[1:4]   # the holds after the three steps (not the doublet's)
    res.update({
        "rms_e_hedged_away_deg": metrics.rms_tracking_error(out, "y_rm", away) / DEG,
        "rms_e_command_deg": float(np.sqrt(np.mean((out["y_com"] - out["y"]) ** 2))) / DEG,
        "max_residual_p2p_frac": max(osc) / amplitude,
        "limit_fraction": metrics.limit_fraction(out, dsg),
        "max_overshoot": max(s["theta"]["overshoot"] for s in metrics.step_responses(out)[:3]),
    })
    return res


def study(aircraft: str = "c172p", *, duration: float = 30.0, amplitude: float = 5 * DEG,
          backend: str = "cpp", method: str | None = None, design_kw: Mapping[str, Any] | None = None,
          designs: Sequence[str] = tuple(DESIGNS), cases: Sequence[str] = tuple(CASES),
          **plant_kw) -> tuple[Model, dict]:
    """Every case × design on ``aircraft``: {(case, design): (design, run, numbers)}.

    ``method`` goes to :func:`identify`, ``design_kw`` to :func:`design`.
    """
    nominal = Plant(aircraft, **plant_kw)
    model = identify(nominal, method)
    cmd = scenario_command(amplitude)
    kw_d = dict(design_kw or {})
    runs = {}
    for dname in designs:
        ad, hd = DESIGNS[dname]
        dsg = design(nominal, adaptive=ad, hedge=hd, model=model, **{**DESIGN_KW.get(dname, {}), **kw_d})
        for cname in cases:
            kw = CASES[cname]
            out = sim.run(dsg, backend=backend, duration=duration, command=cmd,
                          plant=Plant(aircraft, **plant_kw, **kw))
            runs[(cname, dname)] = (dsg, out, evaluate(out, dsg, amplitude))
    return model, runs


#: The study's flight conditions (the F-16 where its trim α sits inside a segment of its tables).
CONDITIONS: dict[str, dict[str, Any]] = {"c172p": dict(airspeed_kt=100, altitude_ft=5000),
                                           "f16": dict(airspeed_kt=300, altitude_ft=10000)}


def _model_line(model: Model) -> str:
    f = model.fit
    return (f"{f['source']}: NRMSE θ {f['nrmse_theta']:.4f}, q {f['nrmse_q']:.4f} on a ±{f['doublet_deg']:g}° "
            f"surface doublet ({f['width_s']:g} s each way), θ {f['fit_nrmse_theta']:.4f}, q {f['fit_nrmse_q']:.4f} on "
            f"the 3-2-1-1; poles {', '.join(f'{z:.3g}' for z in f['eig'])}; Mδ {f['M_delta']:.4g} /s²")


def _table(aircraft: str, models: Sequence[Model], runs: dict) -> str:
    """The metrics table of one aircraft; ``models[0]`` is the one its designs use."""
    lines = [f"### {aircraft}", "", f"Design model: {_model_line(models[0])}.", ""]
    lines += [f"Also: {_model_line(m)}." for m in models[1:]] + [""]
    lines += ["| case | design | RMS(y_rm − θ) away [°] | RMS(y_com − θ) [°] | max residual p2p / step | on a limit "
              "| max overshoot |", "|---|---|---|---|---|---|---|"]
    for (cname, dname), (_, _, r) in runs.items():
        if r["diverged"]:
            lines.append(f"| {cname} | {dname} | diverged | | | | |")
            continue
        lines.append(f"| {cname} | {dname} | {r['rms_e_hedged_away_deg']:.3f} | {r['rms_e_command_deg']:.3f} | "
                     f"{r['max_residual_p2p_frac']:.3f} | {r['limit_fraction']:.3f} | {r['max_overshoot']:.2f} |")
    return "\n".join(lines) + "\n"


#: The two cases each figure shows side by side.
FIGURE_CASES = ("nominal", "effectiveness -50 %")


def figure_pitch(runs: dict, dname: str, path, title: str, dpi: int = 90) -> None:
    """Fig. 5/6 (as ``aofc_rt.studies.r50.paper``): tracking, δ_cmd and δ with the limits, δ rate; a column per case."""
    plt = _plot.pyplot()
    fig, ax = plt.subplots(3, len(FIGURE_CASES), figsize=(12, 8.5), sharex=True, squeeze=False,
                           gridspec_kw={"height_ratios": [1.3, 1, 0.8]})
    for j, cname in enumerate(FIGURE_CASES):
        dsg, out, res = runs[(cname, dname)]
        t = out["t"]
        a = ax[:, j]
        a[0].plot(t, out["y_com"] / DEG, ":", color="0.4", label="command y_com")
        a[0].plot(t, out["y_rm_unhedged"] / DEG, "-.", color="tab:blue", label="unhedged reference model")
        a[0].plot(t, out["y_rm"] / DEG, "--", color="tab:orange", label="hedged reference model y_rm")
        a[0].plot(t, out["y"] / DEG, "-", color="k", lw=1.2, label="θ − θ_trim")
        a[0].set_title(f"a) {cname}: RMS(y_rm − θ) away "
                       + ("diverged" if res["diverged"] else f"{res['rms_e_hedged_away_deg']:.2f}°"),
                       fontsize=9, loc="left")
        lim, rl = metrics.actuator_limits(dsg)
        a[1].plot(t, out["delta_cmd"] / DEG, color="tab:red", lw=0.9, label="δ_cmd")
        a[1].plot(t, out["delta"] / DEG, color="k", lw=1.2, label="actuator δ (from trim)")
        for sgn in (-1, 1):
            a[1].axhline(sgn * lim / DEG, color="gray", ls=":", lw=1)
        a[1].set_ylim(-1.5 * lim / DEG, 1.5 * lim / DEG)
        a[1].set_title(f"b) command and actuator, limits ±{lim / DEG:.3g}° (δ_cmd clipped to the axes)",
                       fontsize=9, loc="left")
        a[2].plot(t, np.gradient(out["delta"], t) / DEG, color="k", lw=1)
        for sgn in (-1, 1):
            a[2].axhline(sgn * rl / DEG, color="gray", ls=":", lw=1)
        a[2].set_ylim(-1.3 * rl / DEG, 1.3 * rl / DEG)
        a[2].set_title(f"c) actuator rate, limits ±{rl / DEG:.3g}°/s", fontsize=9, loc="left")
        a[2].set_xlabel("time [s]")
    ax[0, 0].legend(fontsize=7, loc="lower left")
    ax[1, 0].legend(fontsize=7, loc="lower left", ncol=2)
    ax[0, 0].set_ylabel("pitch [deg]")
    ax[1, 0].set_ylabel("δ [deg]")
    ax[2, 0].set_ylabel("dδ/dt [deg/s]")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def figure_nn(runs: dict, dname: str, path, title: str, dpi: int = 90) -> None:
    """Fig. 7 (as ``aofc_rt.studies.r50.paper``): W, V and v_ad with v_h; a column per case (JSBSim gives no Δ)."""
    plt = _plot.pyplot()
    fig, ax = plt.subplots(3, len(FIGURE_CASES), figsize=(12, 8.5), sharex=True, squeeze=False)
    for j, cname in enumerate(FIGURE_CASES):
        _, out, _ = runs[(cname, dname)]
        t, n = out["t"], len(out["t"])
        a = ax[:, j]
        a[0].plot(t, out["W"], lw=0.9)
        a[0].set_title(f"a) {cname}: output-layer weights W (bias first)", fontsize=9, loc="left")
        a[1].plot(t, out["V"].reshape(n, -1), lw=0.6)
        a[1].set_title("b) input-layer weights V", fontsize=9, loc="left")
        a[2].plot(t, out["v_h"], color="tab:green", lw=0.8, label="v_h (hedge)")
        a[2].plot(t, out["v_ad"], color="k", lw=1.2, label="v_ad")
        a[2].set_title("c) NN output v_ad and hedge signal v_h (JSBSim gives no Δ)", fontsize=9, loc="left")
        a[2].set_xlabel("time [s]")
    ax[0, 0].set_ylabel("W")
    ax[1, 0].set_ylabel("V")
    ax[2, 0].set_ylabel(f"[{spec.UNITS['v_ad']}]")
    ax[2, 0].legend(fontsize=7, loc="upper right")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


#: The figures of :func:`main`: file stem, figure function, design, title.
FIGURES = (("fig5", figure_pitch, "linear + hedge", "Fig. 5 — pitch tracking without NN (hedge on)"),
           ("fig6", figure_pitch, "NN + hedge", "Fig. 6 — pitch tracking with NN (hedge on)"),
           ("fig7", figure_nn, "NN + hedge", "Fig. 7 — NN weights and output (hedge on)"),
           ("fig6_slow", figure_pitch, "slow NN + hedge", "Fig. 6 — with the slow NN (hedge on)"),
           ("fig7_slow", figure_nn, "slow NN + hedge", "Fig. 7 — slow NN weights and output (hedge on)"),
           ("fig5_nohedge", figure_pitch, "linear", "Fig. 5 without the hedge — linear design"),
           ("fig6_nohedge", figure_pitch, "NN", "Fig. 6 without the hedge — NN"))


#: The tuning sweep of ``--tuning`` (docs/jsbsim.md): label, design, :func:`design` keywords.
TUNING: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("ω = 3 rad/s (a fixed c172p choice)", "linear + hedge", {"omega": 3.0}),
    ("ω = 3 rad/s (a fixed c172p choice)", "NN + hedge", {"omega": 3.0}),
    ("ω = 1/(3τ) (the study's)", "linear + hedge", {}),
    ("ω = 1/(3τ), paper NN: Γ_W 50, Γ_V 10, k_σ 5 (the study's)", "NN + hedge", {}),
    ("k_σ = 2.5", "NN + hedge", {"k_sigma": 2.5}),
    ("k_σ = 10", "NN + hedge", {"k_sigma": 10.0}),
    ("Γ_W = 0.5, Γ_V = 0.1 (slow NN)", "NN + hedge", dict(SLOW_NN)),
    ("Γ_W = 200", "NN + hedge", {"gamma_W": 200.0}),
    ("μ scaled to order 1 for 5° (mu_ref)", "NN + hedge", {"mu_ref": 5 * DEG}),
    ("Q = 2 diag(100, 1, 1, 1, 1) (the R-50's tuned Q, smaller)", "NN + hedge",
     {"Q": 2.0 * np.diag([100.0, 1.0, 1.0, 1.0, 1.0])}),
)


def tuning(aircraft: str, cases: Sequence[str] = ("nominal", "effectiveness -50 %")) -> str:
    """The sweep :data:`TUNING` on ``aircraft`` over ``cases``: a markdown table."""
    cond = CONDITIONS.get(aircraft, {})
    nominal = Plant(aircraft, **cond)
    model = identify(nominal)
    cmd = scenario_command()
    lines = [f"### Tuning, {aircraft} (scenario as above; RMS(y_rm − θ) away / RMS(y_com − θ) [°])", "",
             "| choice | design | " + " | ".join(cases) + " |", "|---|---|" + "---|" * len(cases)]
    for label, dname, kw in TUNING:
        ad, hd = DESIGNS[dname]
        dsg = design(nominal, adaptive=ad, hedge=hd, model=model, **kw)
        cells = []
        for cname in cases:
            out = sim.run(dsg, duration=30.0, command=cmd, plant=Plant(aircraft, **cond, **CASES[cname]))
            r = evaluate(out, dsg, 5 * DEG)
            cells.append("diverged" if r["diverged"] else
                         f"{r['rms_e_hedged_away_deg']:.3f} / {r['rms_e_command_deg']:.3f}")
        lines.append(f"| {label} | {dname} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m aofc_rt.studies.jsbsim [OUT]``: the scenarios on each airframe, figures and ``metrics.md`` in OUT."""
    import argparse
    import pathlib
    ap = argparse.ArgumentParser(prog="python -m aofc_rt.studies.jsbsim", description=main.__doc__)
    ap.add_argument("out", nargs="?", default="jsbsim_out")
    ap.add_argument("--aircraft", nargs="*", default=list(CONDITIONS))
    ap.add_argument("--dpi", type=int, default=90)
    ap.add_argument("--tuning", action="store_true", help="also the tuning sweep (TUNING) into tuning.md")
    args = ap.parse_args(argv)
    out_dir = pathlib.Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    text = ["# JSBSim scenarios (python -m aofc_rt.studies.jsbsim)", ""]
    for ac in args.aircraft:
        cond = CONDITIONS.get(ac, {})
        model, runs = study(ac, **cond)
        other = [identify(Plant(ac, **cond), m) for m in METHODS if m != model.source]
        text.append(_table(ac, [model, *other], runs))
        try:
            for stem, fn, dname, title in FIGURES:
                name = f"jsbsim_{ac}_{stem}.png"
                fn(runs, dname, out_dir / name, f"{ac}: {title}", args.dpi)
                text.append(f"![{ac} {stem}]({name})")
        except ImportError as exc:
            text.append(f"(no figures: {exc})")
        text.append("")
    (out_dir / "metrics.md").write_text("\n".join(text), encoding="utf-8")
    print("\n".join(text))
    if args.tuning:
        tun = "\n".join(tuning(ac) for ac in args.aircraft)
        (out_dir / "tuning.md").write_text(tun, encoding="utf-8")
        print(tun)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
