"""Robustness maps: the closed loop with the NN over M̂δ/Mδ × M̂q/Mq and over the plant delay T_D.

Each point is one run of the paper's scenario (:mod:`aofc_rt.studies.r50.study`), classified as
- ``infeasible``: the design violates the contraction condition (eq. 22-23: |M̂δ| > |Mδ|/2);
- ``diverged``: :func:`aofc_rt.metrics.diverged` (with |θ| beyond ``r50.THETA_MAX``);
- ``oscillating``: bounded, but some hold's residual p2p exceeds ``CLAIMS["sustained_p2p"]`` of the step;
- ``stable``: otherwise.
The T_D sweep changes the plant only: the controller keeps its actuator model of T_D = 0.03 s.

Each point flies in the compiled closed loop (:func:`aofc_rt.studies.r50.loop.fly_cases`), which
gives the same bits as ``sim.run`` on ``r50.Plant``, so every cell is the one the per-case runs of
:func:`map_cases` through :func:`aofc_rt.studies.r50.runner.run_cases` give (tested). What remains
per point is building its design and metrics.
"""
from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from ...r50 import T_D
from . import _plot, loop
from .cases import Case
from .evaluation import evaluate
from .runner import Progress

__all__ = ["MD_RATIOS", "MQ_RATIOS", "TD_VALUES", "grid_cases", "td_cases", "map_cases", "run_maps", "figure",
           "STATES"]

MD_RATIOS = tuple(np.round(np.linspace(0.5, 2.0, 16), 3))   # from the contraction bound 0.5
MQ_RATIOS = tuple(np.round(np.linspace(0.0, 3.0, 13), 3))
TD_VALUES = tuple(np.round(np.linspace(0.0, 0.06, 13), 4))
STATES = ("stable", "oscillating", "diverged", "infeasible")


def grid_cases(design: str, md=MD_RATIOS, mq=MQ_RATIOS):
    return [Case(f"{design} Md{a:g} Mq{b:g}", design, {"md_hat_ratio": float(a), "mq_hat_ratio": float(b)})
            for a in md for b in mq]


def td_cases(design: str, adaptive: bool = True, td=TD_VALUES):
    over = {} if adaptive else {"adaptive": False}
    return [Case(f"{design}{'' if adaptive else ' no NN'} T_D{t:g}", design, over, {"T_D": float(t)})
            for t in td]


def _cell(res):
    keep = ("state", "max_residual_p2p_deg", "rms_e_hedged_away_deg", "rms_e_hedged_deg",
            "max_overshoot", "projected_fraction")
    return {k: res.get(k) for k in keep}


def map_cases(designs=("paper", "tuned"), *, md=MD_RATIOS, mq=MQ_RATIOS, td=TD_VALUES):
    """The maps' cases (:class:`~aofc_rt.studies.r50.cases.Case`) and their keys (kind, design, a, b)."""
    cases, keys = [], []
    for d in designs:
        for c in grid_cases(d, md, mq):
            cases.append(c)
            keys.append(("grid", d, c.overrides["md_hat_ratio"], c.overrides["mq_hat_ratio"]))
        for adaptive in (True, False):
            if not adaptive and d != designs[0]:
                continue            # without the NN the designs are the same loop (Q only enters the NN)
            for c in td_cases(d, adaptive, td):
                cases.append(c)
                keys.append(("td", d if adaptive else f"{d} no NN", c.plant["T_D"], None))
    return cases, keys


def _cells(cases: list) -> list[dict]:
    """The cells of ``cases`` through the compiled loop (one process)."""
    return [_cell({"state": "infeasible"}) if run is None else _cell(evaluate(c, *run))
            for c, run in zip(cases, loop.fly_cases(cases))]


def run_maps(designs=("paper", "tuned"), *, md=MD_RATIOS, mq=MQ_RATIOS, td=TD_VALUES, jobs=None) -> dict:
    """All maps for ``designs``; the T_D sweep also without the NN. Runs on ``jobs`` processes.

    Examples
    --------
    >>> maps = run_maps(("paper",), md=(0.7,), mq=(2.0,), td=(0.03,), jobs=1)   # doctest: +SKIP
    >>> maps["grid"]["paper"]["0.7,2"]["state"]                                  # doctest: +SKIP
    'oscillating'
    """
    cases, keys = map_cases(designs, md=md, mq=mq, td=td)
    jobs = jobs or os.cpu_count() or 1
    chunks = [cases[i:i + 8] for i in range(0, len(cases), 8)]
    bar = Progress(len(cases), "robustness maps")
    cells: list[dict] = []
    if jobs == 1:
        for ch in chunks:
            cells += _cells(ch)
            bar.update(len(ch))
    else:
        with ProcessPoolExecutor(max_workers=jobs) as ex:
            for ch, res in zip(chunks, ex.map(_cells, chunks)):
                cells += res
                bar.update(len(ch))
    maps: dict[str, Any] = {"md_ratios": [float(x) for x in md], "mq_ratios": [float(x) for x in mq],
            "td_values": [float(x) for x in td], "grid": {}, "td": {}}
    for (kind, d, a, b), cell in zip(keys, cells):
        if kind == "grid":
            maps["grid"].setdefault(d, {})[f"{a:g},{b:g}"] = cell
        else:
            maps["td"].setdefault(d, {})[f"{a:g}"] = cell
    return maps


def _grid_array(maps, design, key):
    md, mq = maps["md_ratios"], maps["mq_ratios"]
    arr = np.full((len(mq), len(md)), np.nan)
    st = np.empty((len(mq), len(md)), dtype=object)
    for i, b in enumerate(mq):
        for j, a in enumerate(md):
            cell = maps["grid"][design][f"{a:g},{b:g}"]
            st[i, j] = cell["state"]
            v = cell.get(key)
            arr[i, j] = np.nan if v is None else v
    return arr, st


def figure(maps, path, amplitude_deg: float, dpi: int = 100) -> None:
    """Heat maps (residual p2p and tracking error, % of the step) per design, and the T_D sweep."""
    plt = _plot.pyplot()

    designs = list(maps["grid"])
    md, mq = np.array(maps["md_ratios"]), np.array(maps["mq_ratios"])
    fig, axes = plt.subplots(len(designs), 3, figsize=(15, 4.6 * len(designs)), squeeze=False,
                             gridspec_kw={"width_ratios": [1, 1, 0.9]})
    ext = [md[0] - (md[1] - md[0]) / 2, md[-1] + (md[1] - md[0]) / 2,
           mq[0] - (mq[1] - mq[0]) / 2, mq[-1] + (mq[1] - mq[0]) / 2]
    for row, d in enumerate(designs):
        for col, (key, title, vmax) in enumerate((("max_residual_p2p_deg", "largest residual p2p θ", 50),
                                                  ("rms_e_hedged_away_deg", "RMS(y_rm − θ) away from onsets", 25))):
            ax = axes[row, col]
            arr, st = _grid_array(maps, d, key)
            arr = 100 * arr / amplitude_deg
            arr[(st == "diverged") | (st == "infeasible")] = np.nan
            cmap = plt.get_cmap("viridis").copy()
            cmap.set_bad("white")
            im = ax.imshow(arr, origin="lower", extent=ext, aspect="auto", cmap=cmap, vmin=0, vmax=vmax)
            fig.colorbar(im, ax=ax, label="% of the step", extend="max")
            for i, b in enumerate(mq):
                for j, a in enumerate(md):
                    s = st[i, j]
                    if s == "diverged":
                        ax.text(a, b, "×", ha="center", va="center", color="red", fontsize=11)
                    elif s == "infeasible":
                        ax.text(a, b, "–", ha="center", va="center", color="gray", fontsize=9)
                    elif s == "oscillating":
                        ax.text(a, b, "o", ha="center", va="center", color="white", fontsize=8)
            ax.plot(0.7, 2.0, marker="*", ms=14, mfc="none", mec="red", mew=1.5)
            ax.set_xlabel("M̂δ / Mδ")
            ax.set_ylabel("M̂q / Mq")
            ax.set_title(f"{d} design, NN on: {title}", fontsize=10)
        ax = axes[row, 2]
        for name, series in maps["td"].items():
            if not (name == d or (name.endswith("no NN") and row == 0)):
                continue
            td = np.array([float(k) for k in series])
            p2p = np.array([np.nan if v["max_residual_p2p_deg"] is None else v["max_residual_p2p_deg"]
                            for v in series.values()]) / amplitude_deg * 100
            trk = np.array([np.nan if v["rms_e_hedged_away_deg"] is None else v["rms_e_hedged_away_deg"]
                            for v in series.values()]) / amplitude_deg * 100
            ls = "--" if name.endswith("no NN") else "-"
            ax.plot(1000 * td, p2p, ls, marker="o", ms=3, label=f"{name}: residual p2p")
            ax.plot(1000 * td, trk, ls, marker="s", ms=3, label=f"{name}: RMS e away")
            div = [1000 * float(k) for k, v in series.items() if v["state"] == "diverged"]
            ax.plot(div, [0] * len(div), "rx", ms=8)
        ax.axvline(1000 * T_D, color="gray", lw=0.8, ls=":")
        ax.axhline(100 * 0.2, color="k", lw=0.6, ls=":")
        ax.set_xlabel("plant delay T_D [ms] (controller model: 30 ms)")
        ax.set_ylabel("% of the step")
        ax.set_ylim(0, 100)
        ax.legend(fontsize=7, loc="upper left")
        ax.set_title(f"{d} design: plant delay sweep", fontsize=10)
    fig.suptitle(f"Robustness, ±{amplitude_deg:g}° steps: ★ the paper's M̂δ = 0.7 Mδ, M̂q = 2 Mq; "
                 "o oscillating (p2p > 20 %), × diverged, – violates eq. 22", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
