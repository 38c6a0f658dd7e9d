"""One figure of any :func:`aofc_rt.sim.run` output: tracking, surface, adaptation, weights.

matplotlib is the optional extra ``aofc_rt[plot]``; this module imports it only when it draws.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from . import _plot, metrics
from .design import Actuator
from .spec import unit

__all__ = ["run", "surface_limits", "PANELS"]

#: The four panels' titles, top to bottom (``fig.axes`` in this order).
PANELS = ("a) output y, its reference model y_rm and command y_com",
          "b) surface and its command, against the actuator's limits",
          "c) NN output v_ad against the inversion error",
          "d) NN weight norms ‖W‖, ‖V‖ (Frobenius)")


def surface_limits(design) -> tuple[float, float, float]:
    """(lower, upper position limit, rate limit per second) of the design's actuator.

    The actuator's own travel when the design records it (``design.info["actuator"]``, an
    :class:`aofc_rt.design.Actuator`: :func:`aofc_rt.design.for_plant` and
    :func:`aofc_rt.jsbsim.design` do), else the symmetric travel its hedge models (``act_pos``);
    the rate limit as :func:`aofc_rt.metrics.actuator_limits` gives it.
    """
    pos, rate = metrics.actuator_limits(design)
    act = (getattr(design, "info", None) or {}).get("actuator")
    if isinstance(act, Actuator):
        return float(act.pos_min), float(act.pos_max), rate
    return -pos, pos, rate


def _units(design) -> dict[str, str]:
    """unit()'s y and u for the design: its ``info["units"]`` (``{"y": ..., "u": ...}``, as the FMU
    reads it), else pitch attitude's rad."""
    units = (getattr(design, "info", None) or {}).get("units")
    units = units if isinstance(units, Mapping) else {}
    return {"y": str(units.get("y", "rad")), "u": str(units.get("u", "rad"))}


def _note(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=9, color="0.3")


def run(out: dict, design, *, fig=None, title: str | None = None) -> Any:
    """Draw one :func:`aofc_rt.sim.run` output as one figure of four panels sharing the time axis.

    Parameters
    ----------
    out : dict
        A :func:`aofc_rt.sim.run` output (any plant); ``t`` and ``y`` are required, every other
        column is drawn when present.
    design : aofc_rt.design.Design
        The design that flew it: its relative degree r and ``info["units"]`` (``{"y": ..., "u":
        ...}``, rad when absent, as for the FMU) give the units (:func:`aofc_rt.spec.unit`), its
        actuator the limits (:func:`surface_limits`).
    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into; when None, a new ``matplotlib.figure.Figure`` that pyplot does
        not track (nothing to close; ``fig.savefig`` writes it).
    title : str, optional
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        Axes in ``fig.axes``, top to bottom (:data:`PANELS`): (a) ``y``, ``y_rm``, ``y_com``;
        (b) ``delta`` and ``delta_cmd`` with the position limits as horizontal lines, the rate limit
        in the legend; (c) ``v_ad`` against the true ``Delta`` when the plant gives it and
        ``Delta_h_hat`` when the design estimates it; (d) ‖W‖ and ‖V‖. Each line holds its column's
        values unscaled, in the units of :data:`aofc_rt.spec.UNITS`; a panel whose columns are
        missing (a design without NN, a plant without ``delta``) says so in its middle.

    Raises
    ------
    ImportError
        Without matplotlib, naming the extra (``pip install aofc_rt[plot]``).
    KeyError
        ``out`` lacks ``t`` or ``y``.
    ValueError
        ``fig`` already has axes.

    Examples
    --------
    >>> from aofc_rt import plot, r50, sim
    >>> design = r50.paper_design()
    >>> out = sim.run(design, duration=2.0)
    >>> fig = plot.run(out, design, title="R-50, the paper's command")
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['y [rad]', 'surface [rad]', 'v_ad, Δ [rad/s^2]', '‖W‖ [rad/s^2], ‖V‖ [1]']
    >>> fig.savefig("r50.png")
    """
    if "t" not in out or "y" not in out:
        raise KeyError("out: needs the columns 't' and 'y' (an aofc_rt.sim.run output)")
    _plot.pyplot()                              # matplotlib on Agg, or the ImportError naming the extra
    from matplotlib.figure import Figure
    if fig is None:
        fig = Figure(figsize=(9, 9.5))
    elif fig.axes:
        raise ValueError("fig: must be empty (plot.run draws its four panels into it)")
    fig.set_layout_engine("constrained")
    axes = fig.subplots(4, 1, sharex=True)
    r = int(design.r)
    t = np.asarray(out["t"])
    yu = _units(design)

    def label(name: str, what: str) -> str:
        return f"{what} [{unit(name, r=r, **yu)}]"

    for ax, text in zip(axes, PANELS):
        ax.set_title(text, fontsize=9, loc="left")

    a = axes[0]
    if "y_com" in out:
        a.plot(t, out["y_com"], "k:", lw=1.0, label="y_com")
    if "y_rm" in out:
        a.plot(t, out["y_rm"], color="tab:orange", lw=1.0, label="y_rm (hedged reference model)")
    a.plot(t, out["y"], color="tab:blue", lw=1.2, label="y")
    a.set_ylabel(label("y", "y"))

    b = axes[1]
    lo, hi, rate = surface_limits(design)
    drawn = False
    if "delta_cmd" in out:
        b.plot(t, out["delta_cmd"], color="tab:gray", lw=0.8, label="delta_cmd (command)")
        drawn = True
    if "delta" in out:
        b.plot(t, out["delta"], color="tab:blue", lw=1.2, label="delta (position)")
        drawn = True
    if not drawn:
        _note(b, "no delta or delta_cmd in this output")
    rate_text = f", rate limit ±{rate:.4g} {unit('delta', r=r, **yu)}/s" if np.isfinite(rate) else ""
    for i, level in enumerate((lo, hi)):
        if np.isfinite(level):
            b.axhline(level, color="tab:red", ls="--", lw=0.8,
                      label=f"position limits {lo:.4g}, {hi:.4g}{rate_text}" if i == 0 else None)
    b.set_ylabel(label("delta", "surface"))

    c = axes[2]
    names = ["v_ad"]
    if "v_ad" in out:
        c.plot(t, out["v_ad"], color="k", lw=1.2, label="v_ad (NN)")
    if "Delta" in out:
        c.plot(t, out["Delta"], color="tab:blue", lw=0.8, label="Δ (true inversion error)")
        names.append("Δ")
    if "Delta_h_hat" in out and int(design.params["filter_order"]) > 0:
        c.plot(t, out["Delta_h_hat"], color="tab:green", lw=0.8, label="Δ̂_h (estimate)")
        names.append("Δ̂_h")
    if len(names) == 1:
        _note(c, "no Δ: the plant gives no inversion_error and the design estimates no Δ̂_h")
    c.set_ylabel(label("v_ad", ", ".join(names)))

    d = axes[3]
    adaptive = bool(int(design.params["adaptive"]))
    if not adaptive:
        _note(d, "no NN: the design is not adaptive")
    elif "W" not in out and "V" not in out:
        _note(d, "no W, V in this output")
    else:
        n = len(t)
        for key, color in (("W", "tab:purple"), ("V", "tab:brown")):
            if key in out:
                d.plot(t, np.linalg.norm(np.asarray(out[key]).reshape(n, -1), axis=1), color=color, lw=1.0,
                       label=f"‖{key}‖")
    d.set_ylabel(f"‖W‖ [{unit('W', r=r, **yu)}], ‖V‖ [{unit('V', r=r, **yu)}]")
    d.set_xlabel(label("t", "t"))

    for ax in axes:
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="best")
        ax.tick_params(labelsize=8)
    if title is not None:
        fig.suptitle(title, fontsize=11)
    return fig
