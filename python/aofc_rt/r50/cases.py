"""The paper's R-50 scenario as named cases: the designs and one closed-loop run per :class:`Case`.

A :class:`Case` is one run: a design (the paper's or :func:`tuned_design`, with overrides), plant
overrides and a step amplitude. :func:`simulate` flies it with :func:`aofc_rt.sim.run`.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .. import sim
from . import DEG, paper_command, paper_design

__all__ = ["Case", "DESIGNS", "tuned_design", "build_design", "simulate", "DURATION", "AMPLITUDE_DEG"]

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


DESIGNS = {"paper": paper_design, "tuned": tuned_design}


@dataclasses.dataclass(frozen=True)
class Case:
    """One closed-loop run of the scenario."""

    label: str
    design: str = "paper"                                   # a key of DESIGNS
    overrides: dict = dataclasses.field(default_factory=dict)   # to the design function
    plant: dict = dataclasses.field(default_factory=dict)       # to r50.Plant
    amplitude_deg: float = AMPLITUDE_DEG
    duration: float = DURATION


def build_design(case: Case):
    return DESIGNS[case.design](**case.overrides)


def simulate(case: Case):
    """(design, sim.run output) for ``case``; ValueError if the design is infeasible."""
    design = build_design(case)
    out = sim.run(design, duration=case.duration,
                  command=paper_command(case.amplitude_deg * DEG), **case.plant)
    return design, out
