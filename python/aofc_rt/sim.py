"""Closed-loop harness: the controller (C++ or NumPy reference) flying any plant.

A plant is any object with the members of :class:`Plant` (structural typing: nothing to inherit).
:func:`run` flies a design on one, one output row per controller sample.
"""
from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from .design import Design

if TYPE_CHECKING:
    from . import _core, reference

__all__ = ["run", "make_controller", "Plant", "Measurement", "KEYS", "OPTIONAL_KEYS"]

#: What a plant measures: ``(y, ybar)``, ``ybar`` a sequence of ``design.n_ybar`` numbers, or one
#: number when ``n_ybar`` is 1.
Measurement = tuple[float, float | Sequence[float]]

#: The columns of every :func:`run` output (``ybar`` is (n, n_ybar), ``W`` (n, n2 + 1), ``V``
#: (n, n_mu, n2), the others (n,)).
KEYS = ("t", "y", "ybar", "y_com", "y_rm", "y_rm_unhedged", "delta_cmd", "v_ad", "v_h", "W", "V",
        "e", "v_rm", "v_dc", "v", "u_hat", "Delta_h_hat", "eps", "status")
#: The columns a plant adds with its optional members: ``delta`` (actuator position) and ``Delta``
#: (``inversion_error``).
OPTIONAL_KEYS = ("delta", "Delta")

_TELEMETRY = ("y_rm", "v_ad", "v_h", "e", "v_rm", "v_dc", "v", "u_hat", "Delta_h_hat", "eps", "status")


@runtime_checkable
class Plant(Protocol):
    """What :func:`run` needs of a plant.

    Required:

    - ``dt``: the sample period [s]; it must be the design's ``dt``.
    - ``y``: the measurements now, a :data:`Measurement` ``(y, ybar)``; read once, before the first step.
    - ``step(u)``: hold the command ``u`` over ``dt``, advance, and return the measurements at the
      end of the interval (what ``y`` would give then).

    Optional, each adding output columns when the plant has it:

    - ``delta``: the actuator position now; column ``"delta"``, read after the controller's step
      and before the plant's.
    - ``inversion_error(u, design) -> float``: the true inversion error Δ now (eq. 15), with ``u``
      the command being issued now, so that b0 (v + Δ) = y⁽ʳ⁾ + Σ aᵢ y⁽ⁱ⁾ (eq. 10); column ``"Delta"``.
    - ``output_names``: ``1 + n_ybar`` distinct names for y and each ȳ; the output then also holds
      y and each ȳ column under those names (the R-50 plant: ``("theta", "q")``).
    """

    dt: float

    @property
    def y(self) -> Measurement: ...

    def step(self, u: float) -> Measurement: ...


def make_controller(design: Design, backend: str) -> _core.Controller | reference.Controller:
    """``backend="cpp"``: the C++ core; ``backend="reference"``: the NumPy reference."""
    if backend == "cpp":
        from . import Controller as CppController
        return CppController(design)
    if backend == "reference":
        from .reference import Controller as ReferenceController
        return ReferenceController(design)
    raise ValueError(f"backend: must be 'cpp' or 'reference', got {backend!r}")


def _measurement(m, n_ybar: int):
    """(y, ȳ as a list of n_ybar numbers) from what a plant returned."""
    try:
        y, ybar = m
    except (TypeError, ValueError):
        raise TypeError(f"plant: y and step(u) must give (y, ybar), got {m!r}") from None
    ybar = [ybar] if isinstance(ybar, numbers.Real) else list(ybar)
    if len(ybar) != n_ybar:
        raise ValueError(f"plant: ybar has {len(ybar)} values, the design measures n_ybar = {n_ybar}")
    return y, ybar


def _row_dot(row, x) -> float:
    acc = 0.0
    for a, b in zip(row, x):
        acc = acc + a * b
    return acc


def _output_names(plant, n_ybar: int):
    names = getattr(plant, "output_names", None)
    if names is None:
        return ()
    names = tuple(names)
    if (len(names) != 1 + n_ybar or not all(isinstance(x, str) for x in names)
            or len(set(names)) != len(names) or set(names) & set(KEYS + OPTIONAL_KEYS)):
        raise ValueError(f"plant.output_names: must be {1 + n_ybar} distinct names other than the "
                         f"harness's own keys, got {names!r}")
    return names


def run(design: Design, backend: str = "cpp", duration: float = 13.0,
        command: Callable[[float], float] | None = None, plant: Plant | None = None,
        **plant_kwargs) -> dict:
    """Fly ``duration`` seconds; one row per controller sample, taken before the sample's step.

    ``command(t)`` gives y_com; ``plant`` is any :class:`Plant` at the design's ``dt``. Without
    them, the design's own: ``design.info["command"]`` and ``design.info["plant"](dt=design.dt,
    **plant_kwargs)`` (``aofc_rt.r50.paper_design`` records the R-50 plant and the paper's command);
    a design that records none needs them given (ValueError otherwise).

    Returns a dict of arrays: the columns of :data:`KEYS` (``y``, ``ybar``: the measurements the
    controller saw; ``delta_cmd``: the command u it returned; ``y_rm_unhedged``: the reference model
    run without the hedge; the rest its telemetry and weights W, V before the sample's step), plus
    ``delta`` and ``Delta`` when the plant has ``delta`` and ``inversion_error``, plus y and each ȳ
    again under the plant's ``output_names``. For the R-50: ``theta``, ``q``, ``delta``, ``Delta``.
    """
    if not duration > 0:
        raise ValueError(f"duration: must be positive, got {duration}")
    ctrl = make_controller(design, backend)
    # The defaults come from the design, not from this module: the harness imports no plant, so it
    # serves any aircraft, and the library does not depend on its R-50 example (importing aofc_rt.r50
    # here as the default would). A design made for a plant carries it, as a factory in
    # info["plant"] and a command in info["command"] (r50.paper_design does), which keeps
    # sim.run(r50_design, backend=..., duration=..., command=...) working unchanged.
    if command is None:
        command = design.info.get("command")
        if command is None:
            raise ValueError("command: required, the design records no default (design.info['command'])")
    if plant is None:
        factory = design.info.get("plant")
        if factory is None:
            raise ValueError("plant: required, the design records no default (design.info['plant'])")
        plant = factory(dt=design.dt, **plant_kwargs)
    elif plant_kwargs:
        raise TypeError(f"{', '.join(plant_kwargs)}: plant keyword arguments build the design's default "
                        "plant; they cannot go with plant=")
    if not isinstance(plant, Plant):
        raise TypeError(f"plant: must have dt, y and step(u) (aofc_rt.sim.Plant), got {type(plant).__name__}")
    if not math.isclose(float(plant.dt), design.dt, rel_tol=1e-9, abs_tol=0.0):
        raise ValueError(f"plant.dt: is {plant.dt}, the design's dt is {design.dt}")
    n_ybar = design.n_ybar
    names = _output_names(plant, n_ybar)
    has_delta = hasattr(plant, "delta")
    inversion_error: Any = getattr(plant, "inversion_error", None)  # optional members: not in Plant

    n = int(round(duration / design.dt))
    # The unhedged model on Python floats, each row summed in column order from 0.0 (not BLAS's @):
    # the compiled closed loop of aofc/sim/closed_loop.hpp gives the same bits.
    Phi = tuple(tuple(float(v) for v in row) for row in design.params["Phi_rm"])
    Gam = tuple(float(v) for v in design.params["Gamma_rm"][:, 0])
    x_u = [0.0] * design.r
    col = {k: np.empty(n) for k in ("t", "y", "y_com", "y_rm_unhedged", "delta_cmd", *_TELEMETRY)}
    if has_delta:
        col["delta"] = np.empty(n)
    if inversion_error is not None:
        col["Delta"] = np.empty(n)
    delta, Delta = col.get("delta"), col.get("Delta")
    Ybar = np.empty((n, n_ybar))
    W = np.empty((n, design.n2 + 1))
    V = np.empty((n, design.n_mu, design.n2))
    y, ybar = _measurement(plant.y, n_ybar)
    for k in range(n):
        t = k * design.dt
        y_com = float(command(t))
        st = ctrl.state()
        W[k], V[k] = st["W"], st["V"]
        u = ctrl.step(y_com, y, ybar)
        tel = ctrl.telemetry()
        col["t"][k], col["y"][k], col["y_com"][k] = t, y, y_com
        Ybar[k] = ybar
        col["y_rm_unhedged"][k] = x_u[0]
        col["delta_cmd"][k] = u
        if delta is not None:
            delta[k] = plant.delta  # type: ignore[attr-defined]  # has_delta: the plant has it
        if Delta is not None:
            Delta[k] = inversion_error(u, design)
        for key in _TELEMETRY:
            col[key][k] = tel[key]
        x_u = [_row_dot(row, x_u) + g * y_com for row, g in zip(Phi, Gam)]
        y, ybar = _measurement(plant.step(u), n_ybar)
    out: dict[str, np.ndarray] = dict(col)
    out["ybar"], out["W"], out["V"] = Ybar, W, V
    if names:
        out[names[0]] = out["y"]
        for i, name in enumerate(names[1:]):
            out[name] = np.ascontiguousarray(Ybar[:, i])
    return out
