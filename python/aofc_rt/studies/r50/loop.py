"""R-50 runs through the compiled closed loop (the controller and the R-50 plant in C++).

:func:`fly` flies a batch of runs in one call of the compiled loop, with the GIL released;
:func:`simulate` flies one of them through :func:`aofc_rt.sim.run` on a new Python
:class:`aofc_rt.r50.Plant` (the reference path: the same bits in every column). A run is any object
with the attributes :func:`fly` and :func:`simulate` read: a :class:`Flight`, or a campaign's
built case. :func:`fly_cases` flies :class:`~aofc_rt.studies.r50.cases.Case` objects, as the
robustness maps do.

This is the one module that calls the compiled loop.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from ... import r50, sim
from .. import _r50_loop
from .cases import Case, build_design

__all__ = ["Flight", "flight", "noise", "fly", "simulate", "fly_cases", "plant_inputs", "PLANT_KEYS"]

#: The compiled plant's inputs, in the order of :func:`plant_inputs`.
PLANT_KEYS = ("A", "B", "Phi", "G0", "G1", "x0", "h", "tau", "pos_limit", "rate_limit", "substeps", "n_delay")


@dataclasses.dataclass
class Flight:
    """One run made ready to fly.

    ``plant_kwargs`` build its :class:`aofc_rt.r50.Plant` (``plant``, never stepped here);
    ``y_com`` are the command's ``n`` samples (``command(k * dt)``, as ``sim.run`` reads it).
    ``sensors``, when the controller measures through noisy sensors: (standard deviations,
    biases, seed), what :class:`aofc_rt.sim.Sensors` takes; ``noise`` and ``bias`` are the same
    as the compiled loop's arrays, the (n, 2) noise samples and the (2,) bias.
    """

    design: Any
    plant_kwargs: dict
    command: Any
    n: int
    sensors: tuple | None = None
    plant: Any = None
    y_com: Any = None
    noise: Any = None
    bias: Any = None

    def __post_init__(self) -> None:
        if self.plant is None:
            self.plant = r50.Plant(**self.plant_kwargs)
        if self.y_com is None:
            self.y_com = self.command.samples(np.arange(self.n) * self.design.dt)
        if self.sensors is not None and self.noise is None:
            std, bias, seed = self.sensors
            self.noise, self.bias = noise(std, seed, self.n), np.asarray(bias, dtype=float)


def noise(std, seed, n: int) -> np.ndarray:
    """The (n, 2) noise samples :class:`aofc_rt.sim.Sensors` draws with ``seed``, scaled by ``std``.

    Row k is the k-th draw of two standard normals of ``numpy.random.default_rng(seed)`` times
    ``std``: the measurement of sample k.
    """
    return np.random.default_rng(seed).standard_normal((n, 2)) * np.asarray(std, dtype=float)


def flight(case: Case) -> Flight:
    """``case`` made ready to fly (ValueError when its design is infeasible), as ``cases.simulate`` flies it.

    With ``case.sensors`` the output's ``y``, ``theta`` and ``q`` are what the controller measured
    (``cases.simulate`` reports the plant's true values there).
    """
    design = build_design(case)
    n = int(round(case.duration / design.dt))
    sensors = None
    if case.sensors is not None:
        th, q, seed = case.sensors
        sensors = ((th * r50.DEG, q * r50.DEG), (0.0, 0.0), int(seed))
    return Flight(design, {"dt": design.dt, **case.plant}, r50.paper_command(case.amplitude_deg * r50.DEG), n,
                  sensors)


def plant_inputs(plant) -> dict:
    """The compiled plant's inputs of an :class:`aofc_rt.r50.Plant` (its matrices, delay queue, limits)."""
    p = plant
    return {"A": p.A, "B": p.B, "Phi": p._Phi, "G0": p._G0, "G1": p._G1, "x0": p.x, "h": p.h, "tau": p.tau,
            "pos_limit": p.pos_limit, "rate_limit": p.rate_limit, "substeps": p.substeps, "n_delay": p.n_delay}


def _with_time(out: dict, f) -> dict:
    out["t"] = np.arange(f.n) * f.design.dt          # sim.run's k * dt, the same bits
    out["y_com"] = f.y_com
    out["theta"], out["q"] = out["y"], np.ascontiguousarray(out["ybar"][:, 0])
    return out


def fly(flights: Sequence[Any]) -> list[dict]:
    """The compiled runs of ``flights`` (all of one ``n`` and design dimensions).

    Each needs ``design``, ``plant``, ``y_com``, ``n``, ``noise`` and ``bias`` (None without
    sensors). Returns one ``sim.run``-style output per run (plus ``u_cmd``, ``nn_gain``).

    Examples
    --------
    >>> from aofc_rt.studies.r50.cases import Case
    >>> out = fly([flight(Case("nominal", duration=2.0))])[0]
    >>> out["y"].shape, out["W"].shape
    ((400,), (400, 6))
    """
    if not flights:
        return []
    n = flights[0].n
    ins = [plant_inputs(f.plant) for f in flights]
    plant = {k: np.array([i[k] for i in ins], dtype=float) for k in PLANT_KEYS}
    inv = np.array([[f.design.info[k] for k in ("p", "Mq_hat", "Md_hat", "tau_hat")] for f in flights])
    y_com = np.stack([f.y_com for f in flights])
    noisy = flights[0].noise is not None
    noise_ = np.stack([f.noise for f in flights]) if noisy else None
    bias = np.stack([f.bias for f in flights]) if noisy else None
    res = _r50_loop.fly_r50([f.design for f in flights], plant, y_com, inv, noise_, bias)
    outs = []
    for i, f in enumerate(flights):
        assert f.n == n
        outs.append(_with_time({k: v[i] for k, v in res.items()}, f))
    return outs


def simulate(f) -> dict:
    """The same run through ``aofc_rt.sim.run`` on a new ``r50.Plant`` (and :class:`aofc_rt.sim.Sensors`).

    Needs ``design``, ``plant_kwargs``, ``command``, ``n`` and ``sensors`` (None without).

    Examples
    --------
    >>> from aofc_rt.studies.r50.cases import Case
    >>> f = flight(Case("noisy", duration=2.0, sensors=(0.05, 0.2, 7)))
    >>> bool((simulate(f)["y"] == fly([f])[0]["y"]).all())
    True
    """
    fresh = r50.Plant(**f.plant_kwargs)
    plant = fresh if f.sensors is None else sim.Sensors(fresh, *f.sensors)
    return sim.run(f.design, duration=f.n * f.design.dt, command=f.command, plant=plant)


def fly_cases(cases: Sequence[Case], batch: int = 16) -> list[tuple[Any, dict] | None]:
    """(design, output) of each of ``cases`` through the compiled loop, ``batch`` at a time (grouped
    by length and design dimensions); None for a case whose design is infeasible."""
    built: list[Flight | None] = []
    for c in cases:
        try:
            built.append(flight(c))
        except ValueError:                   # e.g. M̂δ below the contraction bound (eq. 22)
            built.append(None)
    outs: list[tuple[Any, dict] | None] = [None] * len(cases)
    groups: dict[tuple, list[Flight]] = {}
    index: dict[int, int] = {}
    for i, f in enumerate(built):
        if f is not None:
            groups.setdefault((f.n, f.design.dims, f.noise is None), []).append(f)
            index[id(f)] = i
    for group in groups.values():
        for k in range(0, len(group), batch):
            part = group[k:k + batch]
            for f, o in zip(part, fly(part)):
                outs[index[id(f)]] = (f.design, o)
    return outs
