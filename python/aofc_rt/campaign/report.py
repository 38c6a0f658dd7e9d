"""A campaign's report: metric distributions, failure probabilities, worst cases and their drivers.

:func:`summarise` computes the numbers from the results on disk; :func:`write` adds the figures
(one histogram per metric and design) and ``report.md`` under ``RESULTS/report/``.
"""
from __future__ import annotations

import math
import pathlib

import numpy as np
import scipy.stats

from . import results

__all__ = ["summarise", "write", "FAILURES", "rerun_command"]

#: Failure modes: (name, test on a row's columns). ``limits``: the actuator on a limit more than
#: the spec's ``limits_max`` of the run (a scenario's ``limits_either`` metric).
FAILURES = ("oscillating", "diverged", "limits", "infeasible")


def _columns(out) -> dict[str, np.ndarray]:
    tab = results.read(out)
    return {name: tab.column(name).to_numpy(zero_copy_only=False) for name in tab.column_names}


def rerun_command(out, case: int) -> str:
    return f"python -m aofc_rt.campaign rerun {out} --case {case}"


def _failures(cols, limits_max: float) -> dict[str, np.ndarray]:
    st = cols["state"]
    # A scenario without the metric has no such failure.
    lim = np.nan_to_num(cols.get("limits_either", np.zeros(len(st))).astype(float), nan=0.0)
    return {"oscillating": st == "oscillating", "diverged": st == "diverged",
            "limits": lim > limits_max, "infeasible": st == "infeasible"}


def summarise(out, *, worst: int = 5, confidence: float = 0.95) -> dict:
    """The report's numbers, per design: counts, failure probabilities with Clopper-Pearson
    intervals (``scipy.stats.binomtest(k, n).proportion_ci``), metric quantiles, the ``worst``
    cases (diverged first, then by largest residual oscillation) with their seeds and a re-run
    command, and each dispersed parameter's Spearman correlation with any failure.

    Examples
    --------
    >>> s = summarise("out/r50")                             # doctest: +SKIP
    >>> s["designs"]["paper"]["failures"]["diverged"]        # doctest: +SKIP
    {'count': 0, 'p': 0.0, 'low': 0.0, 'high': 0.0036...}
    """
    spec = results.load_spec(out)
    cols = _columns(out)
    fails = _failures(cols, spec.limits_max)
    anyf = np.zeros(len(cols["case"]), dtype=bool)
    for f in fails.values():
        anyf |= f
    res: dict = {"spec": spec.name, "scenario": spec.scenario_name, "cases": int(len(cols["case"])),
                 "dispersed": list(spec.dispersed), "nominal": spec.nominal, "worst_by": spec.scenario.worst,
                 "metrics": list(spec.scenario.metrics), "limits_max": spec.limits_max, "designs": {}}
    metrics, worst_key = spec.scenario.metrics, spec.scenario.worst
    for d in spec.designs:
        m = cols["design"] == d.name
        n = int(m.sum())
        if n == 0:
            continue
        entry: dict = {"cases": n, "states": {}, "failures": {}, "metrics": {}, "worst": [], "drivers": []}
        for s in ("stable", "oscillating", "diverged", "infeasible"):
            entry["states"][s] = int((cols["state"][m] == s).sum())
        for name, f in (*fails.items(), ("any", anyf)):
            k = int(f[m].sum())
            ci = scipy.stats.binomtest(k, n).proportion_ci(confidence_level=confidence)
            entry["failures"][name] = {"count": k, "p": k / n, "low": float(ci.low), "high": float(ci.high)}
        for key in metrics:
            v = cols[key][m].astype(float)
            v = v[np.isfinite(v)]
            entry["metrics"][key] = ({"n": int(v.size), "mean": float(v.mean()),
                                      **{f"p{q}": float(np.percentile(v, q)) for q in (5, 50, 95)},
                                      "max": float(v.max())} if v.size else {"n": 0})
        idx = np.flatnonzero(m)
        p2p = np.nan_to_num(cols[worst_key][idx].astype(float), nan=-1.0)
        badness = np.where(cols["state"][idx] == "diverged", np.inf, p2p)
        order = idx[np.lexsort((cols["case"][idx], -badness))][:worst]
        for i in order:
            entry["worst"].append({"case": int(cols["case"][i]), "sample": int(cols["sample"][i]),
                                   "seed": int(cols["seed"][i]), "state": str(cols["state"][i]),
                                   worst_key: float(cols[worst_key][i]),
                                   "params": {p: float(cols[p][i]) for p in spec.dispersed},
                                   "rerun": rerun_command(out, int(cols["case"][i]))})
        y = anyf[m].astype(float)
        for p in spec.dispersed:
            x = cols[p][m].astype(float)
            if np.ptp(x) == 0 or np.ptp(y) == 0:
                rho, pval = math.nan, math.nan
            else:
                r = scipy.stats.spearmanr(x, y)
                rho, pval = float(r.statistic), float(r.pvalue)
            entry["drivers"].append({"parameter": p, "rho": rho, "p": pval})
        entry["drivers"].sort(key=lambda e: -abs(e["rho"]) if math.isfinite(e["rho"]) else 0.0)
        res["designs"][d.name] = entry
    return res


def _markdown(s: dict, out) -> str:
    lines = [f"# Campaign {s['spec']} (scenario {s['scenario']}): {s['cases']} cases", "",
             f"Dispersed: {', '.join(s['dispersed']) or 'nothing'}. Failure modes: oscillating (some hold's "
             f"residual p2p above 20 % of the step), diverged, limits (actuator on a limit over "
             f"{100 * s['limits_max']:g} % of the run), infeasible (the design refuses the case's numbers). "
             "Intervals: 95 % Clopper-Pearson.", ""]
    lines += ["| design | cases | " + " | ".join(FAILURES) + " | any |", "|---|--:|" + "--:|" * (len(FAILURES) + 1)]
    for name, e in s["designs"].items():
        cells = [f"{100 * f['p']:.2f} % [{100 * f['low']:.2f}, {100 * f['high']:.2f}]"
                 for f in (e["failures"][k] for k in (*FAILURES, "any"))]
        lines.append(f"| {name} | {e['cases']} | " + " | ".join(cells) + " |")
    lines += ["", "| design | metric | n | mean | p5 | p50 | p95 | max |", "|---|---|--:|--:|--:|--:|--:|--:|"]
    for name, e in s["designs"].items():
        for k, v in e["metrics"].items():
            if v["n"]:
                lines.append(f"| {name} | {k} | {v['n']} | {v['mean']:.4g} | {v['p5']:.4g} | {v['p50']:.4g} | "
                             f"{v['p95']:.4g} | {v['max']:.4g} |")
    for name, e in s["designs"].items():
        lines += ["", f"## {name}: worst cases", "", f"| case | sample | seed | state | {s['worst_by']} | re-run |",
                  "|--:|--:|--:|---|--:|---|"]
        for w in e["worst"]:
            lines.append(f"| {w['case']} | {w['sample']} | {w['seed']} | {w['state']} | "
                         f"{w[s['worst_by']]:.3g} | `{w['rerun']}` |")
        lines += ["", f"## {name}: what drives the failures (Spearman ρ with any failure)", "",
                  "| parameter | nominal | ρ | p |", "|---|--:|--:|--:|"]
        for dr in e["drivers"]:
            nominal = s["nominal"][dr["parameter"]]
            lines.append(f"| {dr['parameter']} | {nominal:.4g} | {dr['rho']:.3f} | {dr['p']:.2g} |")
    return "\n".join(lines) + "\n"


def write(out, *, figures: bool = True) -> pathlib.Path:
    """``RESULTS/report/report.md`` and, with ``figures``, ``metrics.png`` (a histogram per metric and
    design); returns the folder.

    Examples
    --------
    >>> write("out/r50")                                     # doctest: +SKIP
    PosixPath('out/r50/report')
    """
    s = summarise(out)                   # first: results to report, or refused
    folder = pathlib.Path(out) / "report"
    folder.mkdir(exist_ok=True)
    text = _markdown(s, out)
    if figures:
        from .. import _plot
        plt = _plot.pyplot()
        cols = _columns(out)
        per_metric = {}
        for key in s["metrics"]:
            per = {name: cols[key][cols["design"] == name].astype(float) for name in s["designs"]}
            per = {name: v[np.isfinite(v)] for name, v in per.items()}
            if any(v.size for v in per.values()):     # none, e.g., when no run settles within the band
                per_metric[key] = per
        ncol = 4
        nrow = -(-len(per_metric) // ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(4 * ncol, 2.8 * nrow), squeeze=False)
        for ax, (key, per) in zip(axes.flat, per_metric.items()):
            for name, v in per.items():
                if v.size:
                    ax.hist(v, bins=40, alpha=0.55, label=f"{name} ({v.size})")
            ax.set_title(key, fontsize=9)
            ax.tick_params(labelsize=7)
        for ax in list(axes.flat)[len(per_metric):]:
            ax.set_visible(False)
        axes.flat[0].legend(fontsize=7)
        fig.suptitle(f"{s['spec']}: {s['cases']} cases, finite values per design")
        fig.subplots_adjust(left=0.05, right=0.98, bottom=0.06, top=0.9, hspace=0.5, wspace=0.25)
        fig.savefig(folder / "metrics.png", dpi=80)
        plt.close(fig)
        text += f"\n![metric distributions: {', '.join(per_metric)}](metrics.png)\n"
    (folder / "report.md").write_text(text, encoding="utf-8")
    return folder
