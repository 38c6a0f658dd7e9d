"""Runs on :class:`aofc_rt.sim.LinearPlant` through the compiled closed loop (the controller and the
plant in C++).

:func:`fly` flies a batch of runs in calls of the compiled loop, with the GIL released;
:func:`simulate` flies one of them through :func:`aofc_rt.sim.run` on a copy of its plant (the
reference path: the same bits in every column). A run is any object with ``design``, ``plant`` (a
fresh ``sim.LinearPlant``, never stepped: its initial measurement and its noise generator are where
the run starts), ``y_com`` (the ``n`` command samples, ``command(k * dt)``) and ``n``: a :class:`Run`,
made by :func:`prepare`.

This is the one module that calls the compiled loop (cpp/studies/linear).
"""
from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .. import sim
from . import _linear_loop

__all__ = ["Run", "prepare", "fly", "simulate", "plant_inputs", "draws", "PLANT_KEYS"]

#: The compiled plant's inputs, in the order of :func:`plant_inputs`.
PLANT_KEYS = ("Phi", "G0", "G1", "C", "x0", "alpha", "rate_h", "pos_min", "pos_max", "substeps", "n_delay",
              "bias", "noise", "m0", "truth0")


@dataclasses.dataclass
class Run:
    """One run made ready to fly: ``design`` on ``plant`` (fresh) for ``n`` samples of ``y_com``."""

    design: Any
    plant: sim.LinearPlant
    y_com: np.ndarray
    n: int


def prepare(design, plant: sim.LinearPlant, command: Callable[[float], float], duration: float) -> Run:
    """A :class:`Run` of ``duration`` seconds: ``command`` sampled as ``sim.run`` samples it (``k * dt``)."""
    n = int(round(duration / design.dt))
    return Run(design, plant, np.array([float(command(k * design.dt)) for k in range(n)]), n)


def _check(run) -> None:
    d, p = run.design, run.plant
    if not isinstance(p, sim.LinearPlant):
        raise TypeError(f"plant: must be an aofc_rt.sim.LinearPlant, got {type(p).__name__}")
    if len(p.truth) != 1 or p.delta != 0.0 or any(p._queue):
        raise ValueError("plant: must be fresh (never stepped): the run starts from its initial measurement")
    dt = float(run.plant.dt)
    if not math.isclose(dt, d.dt, rel_tol=1e-9, abs_tol=0.0):          # as sim.run checks it
        raise ValueError(f"plant.dt: is {dt}, the design's dt is {d.dt}")
    if isinstance(run.n, bool) or not isinstance(run.n, int) or run.n < 1:
        raise ValueError(f"n: must be a whole number >= 1, got {run.n!r}")
    if np.shape(run.y_com) != (run.n,):
        raise ValueError(f"y_com: has shape {np.shape(run.y_com)}, expected (n,) = ({run.n},)")


def plant_inputs(plant: sim.LinearPlant) -> dict:
    """The compiled plant's inputs of a fresh ``sim.LinearPlant``: its own precomputed numbers (Φ, G0,
    G1, C over the sub-step, α, rate h) and its initial measurement, so that no libm call can differ."""
    y, ybar = plant._m                                  # what plant.y reads
    return {"Phi": plant._rows, "G0": plant._g0, "G1": plant._g1, "C": plant._c_rows, "x0": plant.x,
            "alpha": plant._alpha, "rate_h": plant._rate_h, "pos_min": float(plant.actuator.pos_min),
            "pos_max": float(plant.actuator.pos_max), "substeps": plant.substeps, "n_delay": plant.n_delay,
            "bias": plant.bias, "noise": plant.noise, "m0": [y, *ybar], "truth0": plant.truth[0]}


def draws(plant: sim.LinearPlant, n: int) -> np.ndarray:
    """The (n - 1, outputs) standard normals a fresh ``plant`` draws for measurements 1 … n - 1 (its
    generator, copied, left as it is); zeros when it has no noise (it draws none then)."""
    shape = (n - 1, len(plant.noise))
    return copy.deepcopy(plant._rng).standard_normal(shape) if any(plant.noise) else np.zeros(shape)


def _paper(design) -> bool:
    fo = np.asarray(design.params.get("filter_order", -1), dtype=float)
    return fo.size == 1 and float(fo.reshape(-1)[0]) == 0.0


def _outputs(res: dict, i: int, run) -> dict:
    out = {k: v[i] for k, v in res.items()}
    out["t"] = np.arange(run.n) * run.design.dt          # sim.run's k * dt, the same bits
    out["y_com"] = np.array(run.y_com, dtype=float)
    names = sim._output_names(run.plant, run.design.n_ybar)
    if names:                                           # as sim.run adds them
        out[names[0]] = out["y"]
        for j, name in enumerate(names[1:]):
            out[name] = np.ascontiguousarray(out["ybar"][:, j])
    return out


def fly(runs: Sequence[Any], *, batch: int = 16) -> list[dict]:
    """The compiled runs of ``runs``, in order: one ``sim.run``-style output each.

    Runs are grouped by length, design dimensions, state dimension and law (the paper's or not), and
    flown ``batch`` at a time. Each output holds every column of :data:`aofc_rt.sim.KEYS`, ``delta``
    (the actuator position), ``y_true`` (the plant's true y, ``plant.truth[k]``), the controller's
    ``u_cmd`` and ``nn_gain``, and y and each ȳ under the plant's ``output_names`` when it has them.
    The plants are left fresh. TypeError or ValueError naming the field for a bad run.

    Examples
    --------
    >>> import scipy.signal
    >>> from aofc_rt import sim
    >>> from aofc_rt.design import Actuator, for_plant
    >>> model = scipy.signal.StateSpace([[-1.2, 1.0, 0.0], [-6.0, -1.8, 0.0], [0.0, 1.0, 0.0]],
    ...                                 [[0.0], [-9.0], [0.0]], [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
    ...                                 [[0.0], [0.0]])
    >>> act = Actuator(tau=0.05, delay=0.01, rate=1.0, pos_min=-0.4, pos_max=0.3)
    >>> d = for_plant(model, act, 100)
    >>> plant = sim.LinearPlant(model, act, d.dt, noise=(1e-3, 1e-2), seed=1)
    >>> r = prepare(d, plant, lambda t: 0.05 if t >= 0.5 else 0.0, 3.0)
    >>> out = fly([r])[0]
    >>> out["y"].shape, out["W"].shape, out["ybar"].shape
    ((300,), (300, 7), (300, 1))
    >>> bool((out["delta_cmd"] == simulate(r)["delta_cmd"]).all())        # sim.run's bits
    True
    """
    if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
        raise ValueError(f"batch: must be a whole number >= 1, got {batch!r}")
    groups: dict[tuple, list[int]] = {}
    for i, r in enumerate(runs):
        _check(r)
        groups.setdefault((r.n, r.design.dims, len(r.plant.x), _paper(r.design)), []).append(i)
    outs: list[dict] = [{}] * len(runs)
    for index in groups.values():
        for k in range(0, len(index), batch):
            part = [runs[i] for i in index[k:k + batch]]
            ins = [plant_inputs(r.plant) for r in part]
            plant = {key: np.array([x[key] for x in ins], dtype=float) for key in PLANT_KEYS}
            noisy = any(any(r.plant.noise) for r in part)
            e = np.stack([draws(r.plant, r.n) for r in part]) if noisy else None
            y_com = np.stack([np.asarray(r.y_com, dtype=float) for r in part])
            res = _linear_loop.fly_linear([r.design for r in part], plant, y_com, e)
            for j, i in enumerate(index[k:k + batch]):
                outs[i] = _outputs(res, j, runs[i])
    return outs


class _Samples:
    """The run's command samples as ``sim.run`` reads a command: once per row, at t = k dt."""

    def __init__(self, y_com, dt: float) -> None:
        self.y_com, self.dt, self.k = np.asarray(y_com, dtype=float), dt, 0

    def __call__(self, t: float) -> float:
        k, self.k = self.k, self.k + 1
        if t != k * self.dt:
            raise RuntimeError(f"command: read at t = {t}, expected row {k} at {k * self.dt}")
        return float(self.y_com[k])


def simulate(run) -> dict:
    """The same run through ``aofc_rt.sim.run`` on a deep copy of its plant (``run.plant`` stays fresh),
    with ``y_true`` the copy's ``truth``: the reference :func:`fly` gives the same bits as.

    Examples
    --------
    A rate loop, q' = −2 q + 8 δ, measuring q alone (relative degree 2 behind the servo):

    >>> import scipy.signal
    >>> from aofc_rt import design, sim
    >>> rate_loop = scipy.signal.StateSpace([[-2.0]], [[8.0]], [[1.0]], [[0.0]])
    >>> servo = design.Actuator(tau=0.05, rate=2.0, pos_min=-0.5, pos_max=0.5)
    >>> d = design.for_plant(rate_loop, servo, 100, integral=False, n1=4, n2=2, a_sigma=(1.0, 0.5))
    >>> r = prepare(d, sim.LinearPlant(rate_loop, servo, d.dt), lambda t: 0.05, 1.0)
    >>> out = simulate(r)
    >>> out["y_true"].shape, len(r.plant.truth)                  # the run's plant untouched
    ((100,), 1)
    """
    _check(run)
    plant = copy.deepcopy(run.plant)
    out = sim.run(run.design, duration=run.n * run.design.dt, command=_Samples(run.y_com, run.design.dt),
                  plant=plant)
    if len(out["t"]) != run.n:
        raise RuntimeError(f"n: sim.run flew {len(out['t'])} samples, the run has {run.n}")
    out["y_true"] = np.array(plant.truth[:run.n])
    return out
