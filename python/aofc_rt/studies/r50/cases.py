"""The paper's R-50 scenario as named cases: the designs and one closed-loop run per :class:`Case`.

A :class:`Case` is one run: a design (the paper's, :func:`tuned_design`, or one of the adaptation
laws beyond the paper, :func:`composite_design`, :func:`observer_design` and
:func:`observer_f40_design`, with overrides), plant
overrides, a step amplitude and optionally sensor noise. :func:`simulate` flies it with
:func:`aofc_rt.sim.run`.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ... import sim
from ...r50 import DEG, paper_command, paper_design

__all__ = ["Case", "DESIGNS", "LAWS", "tuned_design", "composite_design", "observer_design", "observer_f40_design",
           "build_design",
           "simulate", "noise_samples", "DURATION", "AMPLITUDE_DEG"]

DURATION = 13.0          # s: 1 s level, then +A, 0, -A, 0 held 3 s each (r50.paper_command)
AMPLITUDE_DEG = 10.0     # the paper gives no amplitude; 10° drives the actuator to its limits


def tuned_design(*, q_lyap: float = 2.0, q_e: float = 1.0e4, **overrides):
    """The paper's design with Q = q_lyap · diag(q_e, 1, 1) in Āᵀ P + P Ā = -Q.

    Q is one of the choices the paper leaves open (eq. 64-65 only ask Q > 0). The paper design uses
    Q = I. With W following -(σ - σ'Vᵀμ) Êᵀ P B̄ / k within 1/(Γ_W k) = 4 ms, v_ad is a static
    gain on Êᵀ P B̄; Q = I puts almost no weight on e itself (P B̄ ≈ [0.009, 2.8, 0.58]), so the NN
    leaves the trim part of Δ to the PD, which holds a steady error of about 1° on 10° steps and
    rings. Weighting e by q_e = 10⁴ (and q_lyap = 2) gives P B̄ ≈ [180, 23, 1.6]: the NN then adds
    proportional action on e. q_e = 2.5·10⁴ already drives the weights onto their projection bound,
    so this is 2.5 times inside that edge; the scan is in ``docs/paper.md``. Every other number is the paper's
    (``overrides`` go to :func:`aofc_rt.r50.paper_design`).
    """
    g = paper_design(Q=q_lyap * np.diag([q_e, 1.0, 1.0]), **overrides)
    return dataclasses.replace(g, info={**g.info, "q_e": q_e})


def composite_design(**overrides):
    """The paper's design with ``adaptation="composite"`` (docs/paper.md, "Beyond the paper").

    The paper's weight law plus a term fitting the NN to the filtered hedged-error estimate Δ̂_h
    through the filtered regressor φ = F[σ̄] (F = 40²/(s + 40)², Γ_c = 100 unless overridden).
    """
    return paper_design(adaptation="composite", **overrides)


def observer_design(**overrides):
    """The paper's design with ``adaptation="observer"``: no NN, v_ad = Δ̂_h (a disturbance observer).

    F = 100²·30/((s + 100)²(s + 30)) unless ``filter_bandwidths`` overrides it.
    """
    return paper_design(adaptation="observer", **overrides)


def observer_f40_design(**overrides):
    """The observer with the composite law's filter F = 40²/(s + 40)²: the same Δ̂_h, no NN.

    The control of the comparison in docs/paper.md ("Beyond the paper"): what the composite law gains
    over :func:`observer_design` that is its slower filter, not its NN.
    """
    return paper_design(adaptation="observer", **{"filter_bandwidths": (40.0, 40.0), **overrides})


DESIGNS = {"paper": paper_design, "tuned": tuned_design, "composite": composite_design,
           "observer": observer_design, "observer_f40": observer_f40_design}
#: The three adaptation laws, each a key of :data:`DESIGNS` (the paper's design otherwise).
LAWS = ("paper", "composite", "observer")


@dataclasses.dataclass(frozen=True)
class Case:
    """One closed-loop run of the scenario."""

    label: str
    design: str = "paper"                                   # a key of DESIGNS
    overrides: dict = dataclasses.field(default_factory=dict)   # to the design function
    plant: dict = dataclasses.field(default_factory=dict)       # to r50.Plant
    amplitude_deg: float = AMPLITUDE_DEG
    duration: float = DURATION
    # White Gaussian sensor noise, one sample per controller step: (σ_θ [°], σ_q [°/s], seed), or None.
    sensors: tuple | None = None


def build_design(case: Case):
    return DESIGNS[case.design](**case.overrides)


def noise_samples(case: Case, n: int) -> np.ndarray:
    """The (n, 2) sensor noise [rad, rad/s] of ``case``: ``default_rng(seed)``, σ_θ and σ_q per sample."""
    assert case.sensors is not None
    th, q, seed = case.sensors
    return np.random.default_rng(int(seed)).standard_normal((n, 2)) * np.array([th * DEG, q * DEG])


class _TrueOutput:
    """A plant that records its true (θ, q) at every sample (what the noisy sensors measure)."""

    def __init__(self, plant):
        self.plant, self.dt = plant, plant.dt
        self.true = [tuple(plant.y)]

    @property
    def y(self):
        return self.plant.y

    @property
    def delta(self):
        return self.plant.delta

    def step(self, u):
        r = self.plant.step(u)
        self.true.append(tuple(self.plant.y))
        return r

    def inversion_error(self, u, design):
        return self.plant.inversion_error(u, design)


def simulate(case: Case):
    """(design, sim.run output) for ``case``; ValueError if the design is infeasible.

    With ``case.sensors`` the controller measures θ and q through :class:`aofc_rt.sim.Sensors` (no
    bias, the noise of :func:`noise_samples`); the output's
    ``y``, ``theta``, ``q`` are then the plant's true values, what the metrics judge, and
    ``y_measured`` what the controller saw.
    """
    design = build_design(case)
    command = paper_command(case.amplitude_deg * DEG)
    if case.sensors is None:
        return design, sim.run(design, duration=case.duration, command=command, **case.plant)
    th, q, seed = case.sensors
    n = int(round(case.duration / design.dt))
    true = _TrueOutput(design.info["plant"](dt=design.dt, **case.plant))
    out = sim.run(design, duration=case.duration, command=command,
                  plant=sim.Sensors(true, (th * DEG, q * DEG), 0.0, int(seed)))
    y = np.array(true.true[:n])
    out["y_measured"] = out["y"]
    out["y"] = out["theta"] = np.ascontiguousarray(y[:, 0])
    out["q"] = np.ascontiguousarray(y[:, 1])
    return design, out
