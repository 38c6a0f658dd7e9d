"""Closed-loop harness: the controller (C++ or NumPy reference) flying the R-50 plant."""
from __future__ import annotations

from typing import Callable

import numpy as np

from . import r50
from .design import Design

__all__ = ["run", "make_controller", "KEYS"]

KEYS = ("t", "theta", "q", "y_com", "y_rm", "y_rm_unhedged", "delta_cmd", "delta", "v_ad", "Delta",
        "v_h", "W", "V", "e", "v_rm", "v_dc", "v", "u_hat", "status")


def make_controller(design: Design, backend: str):
    """``backend="cpp"``: the C++ core; ``backend="reference"``: the NumPy reference."""
    if backend == "cpp":
        from . import Controller
    elif backend == "reference":
        from .reference import Controller
    else:
        raise ValueError(f"backend: must be 'cpp' or 'reference', got {backend!r}")
    return Controller(design)


def run(design: Design, backend: str = "cpp", duration: float = 13.0,
        command: Callable[[float], float] | None = None, plant: r50.Plant | None = None,
        **plant_kwargs) -> dict:
    """Fly ``duration`` seconds; one row per controller sample, taken before the sample's step.

    ``command(t)`` gives y_com [rad] (default: :func:`r50.paper_command`). The plant is
    ``r50.Plant(dt=design.dt, **plant_kwargs)`` unless one is given. ``Delta`` is the true inversion
    error of eq. 78 at each sample; ``y_rm_unhedged`` the reference model run without the hedge.
    """
    if not duration > 0:
        raise ValueError(f"duration: must be positive, got {duration}")
    ctrl = make_controller(design, backend)
    command = r50.paper_command() if command is None else command
    plant = r50.Plant(dt=design.dt, **plant_kwargs) if plant is None else plant
    n = int(round(duration / design.dt))
    Phi, Gam = design.params["Phi_rm"], design.params["Gamma_rm"][:, 0]
    x_u = np.zeros(design.r)
    scalars = {k: np.empty(n) for k in KEYS if k not in ("W", "V")}
    W = np.empty((n, design.n2 + 1))
    V = np.empty((n, design.n_mu, design.n2))
    for k in range(n):
        t = k * design.dt
        theta, q = plant.y
        y_com = float(command(t))
        st = ctrl.state()
        W[k], V[k] = st["W"], st["V"]
        u = ctrl.step(y_com, theta, [q])
        tel = ctrl.telemetry()
        row = scalars
        row["t"][k], row["theta"][k], row["q"][k], row["y_com"][k] = t, theta, q, y_com
        row["y_rm_unhedged"][k] = x_u[0]
        row["delta_cmd"][k], row["delta"][k] = u, plant.delta
        row["Delta"][k] = r50.inversion_error(plant, u, design)
        for key in ("y_rm", "v_ad", "v_h", "e", "v_rm", "v_dc", "v", "u_hat", "status"):
            row[key][k] = tel[key]
        x_u = Phi @ x_u + Gam * y_com
        plant.step(u)
    out = dict(scalars)
    out["W"], out["V"] = W, V
    return out
