"""The paper's R-50 scenario as named cases: designs, runs in parallel, the measured numbers, the claims.

Used by ``python -m aofc_rt.paper`` (figures and report), :mod:`aofc_rt.robustness` (maps) and the
claim tests. A :class:`Case` is one closed-loop run: a design (the paper's or :func:`tuned_design`,
with overrides), plant overrides and a step amplitude. :func:`evaluate` turns a run into the
numbers of the report; :data:`CLAIMS` holds the thresholds each claim of the paper is tested against.
"""
from __future__ import annotations

import dataclasses
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

import numpy as np

from . import metrics, r50, sim
from .reference import Status

__all__ = ["Case", "tuned_design", "build_design", "simulate", "evaluate", "run_cases", "CLAIMS",
           "DURATION", "AMPLITUDE_DEG", "Progress", "jsonable"]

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
    so this is 2.5 times inside that edge; the scan is in ``docs/paper.md``. Every other number is the paper's (``overrides``
    go to :func:`r50.paper_design`).
    """
    g = r50.paper_design(Q=q_lyap * np.diag([q_e, 1.0, 1.0]), **overrides)
    return dataclasses.replace(g, info={**g.info, "q_e": q_e})


DESIGNS = {"paper": r50.paper_design, "tuned": tuned_design}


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
                  command=r50.paper_command(case.amplitude_deg * r50.DEG), **case.plant)
    return design, out


def _deg(x):
    return None if x is None else x / r50.DEG


def evaluate(case: Case, design, out) -> dict:
    """Every number the report shows for one run; angles in degrees, fractions in [0, 1]."""
    A = case.amplitude_deg
    status = out["status"].astype(np.int64)
    res = {"label": case.label, "design": case.design, "overrides": case.overrides,
           "plant": case.plant, "amplitude_deg": A, "rate_hz": 1.0 / design.dt,
           "diverged": metrics.diverged(out),
           "projected_fraction": float(np.mean(status & (Status.W_PROJECTED | Status.V_PROJECTED) != 0))}
    if res["diverged"]:
        res["state"] = "diverged"
        return res
    away = metrics.away_from_onsets(out)
    osc = [x / r50.DEG for x in metrics.residual_oscillation(out)[1:]]   # the holds after a step
    res.update({
        "rms_e_hedged_deg": metrics.rms_tracking_error(out, "y_rm") / r50.DEG,
        "rms_e_unhedged_deg": metrics.rms_tracking_error(out, "y_rm_unhedged") / r50.DEG,
        "rms_e_hedged_away_deg": metrics.rms_tracking_error(out, "y_rm", away) / r50.DEG,
        "residual_p2p_deg": osc,
        "max_residual_p2p_deg": max(osc),
        "limits": metrics.limit_fractions(out),
        "steps": [{**s, "from": _deg(s["from"]), "to": _deg(s["to"])} for s in metrics.step_responses(out)],
        "weights": metrics.weight_norms(out),
        "v_ad_vs_Delta": metrics.approximation(out, "Delta"),
        "v_ad_vs_Delta_h": metrics.approximation(out, "Delta_h"),
        "quasi_static": metrics.quasi_static_fit(out, design) if design.params["adaptive"] else None,
    })
    res["max_overshoot"] = max(s["theta"]["overshoot"] for s in res["steps"])
    res["state"] = "oscillating" if res["max_residual_p2p_deg"] > CLAIMS["sustained_p2p"] * A else "stable"
    return res


def _run(case: Case, keep: bool):
    try:
        design, out = simulate(case)
    except ValueError as exc:            # e.g. M̂δ below the contraction bound (eq. 22)
        return {"label": case.label, "design": case.design, "overrides": case.overrides,
                "plant": case.plant, "amplitude_deg": case.amplitude_deg,
                "state": "infeasible", "error": str(exc)}, None
    res = evaluate(case, design, out)
    return res, (out if keep else None)


class Progress:
    """A one-line progress bar on stderr (a line per quarter when stderr is not a terminal)."""

    def __init__(self, total: int, label: str, stream=None):
        self.total, self.label, self.n = total, label, 0
        self.stream = sys.stderr if stream is None else stream
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.perf_counter()
        self._shown = -1
        self._draw()

    def update(self, k: int = 1) -> None:
        self.n += k
        self._draw()

    def _draw(self) -> None:
        el = time.perf_counter() - self.t0
        frac = self.n / self.total if self.total else 1.0
        if self.tty:
            bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
            eta = f", {el / frac - el:4.0f} s left" if 0 < frac < 1 else ""
            self.stream.write(f"\r{self.label:<22} [{bar}] {self.n}/{self.total} {el:5.1f} s{eta}   ")
            if self.n >= self.total:
                self.stream.write("\n")
        elif int(4 * frac) != self._shown:
            self._shown = int(4 * frac)
            self.stream.write(f"{self.label}: {self.n}/{self.total} runs, {el:.1f} s\n")
        self.stream.flush()


def run_cases(cases, *, keep: bool = False, jobs: int | None = None, label: str = "runs"):
    """Run ``cases`` on ``jobs`` processes (default: all cores); results in the order given.

    Returns a list of (metrics, output or None); outputs are kept only with ``keep``.
    """
    cases = list(cases)
    jobs = jobs or os.cpu_count() or 1
    results = [None] * len(cases)
    bar = Progress(len(cases), label)
    if jobs == 1:
        for i, c in enumerate(cases):
            results[i] = _run(c, keep)
            bar.update()
        return results
    with ProcessPoolExecutor(max_workers=jobs) as ex:
        futs = {ex.submit(_run, c, keep): i for i, c in enumerate(cases)}
        for f in as_completed(futs):
            results[futs[f]] = f.result()
            bar.update()
    return results


# Thresholds of the paper's claims ("Design and Performance Results"), each a fraction. Fixed before
# the runs were judged against them; tests/python/test_paper_claims.py asserts them.
CLAIMS = {
    # Fig. 5: "a limit-cycle behavior", "the actuator response is either position or rate limited
    # throughout": without the NN, each hold's residual p2p >= 20 % of the step, and the actuator
    # on a limit at least half of the time.
    "sustained_p2p": 0.20,
    "limits_much": 0.50,
    # Fig. 6 vs 5: residual oscillation "several" (>= 3) times smaller with the NN (mean over holds).
    "oscillation_ratio": 3.0,
    # Fig. 6: "acceptable tracking of the filtered and hedged command ... even during brief periods
    # where the position and rate limits are encountered": RMS(y_rm - θ) away from onsets <= 10 % of
    # the step, and the actuator on a limit at most a quarter of the time.
    "tracking_rms": 0.10,
    "limits_brief": 0.25,
    # Fig. 7a-b: "the weights have a tendency to return to zero after each step": at the end of each
    # step ‖W‖ and ‖V‖ are at most a quarter of their largest value during it.
    "weight_return": 0.25,
    # Fig. 6: "the airframe response appears to lag the unhedged command ... but lead the hedged
    # command": θ reaches 50 % of each step after the unhedged and before the hedged model (no threshold).
    # Fig. 7c: "v_ad approximates Δ, except when the command is initiated": in a loop that settles
    # (state "stable"), away from onsets corr(v_ad, Δ) >= 0.8 and RMS(v_ad - Δ) <= 0.5 RMS(Δ)
    # (v_ad removes >= 3/4 of Δ's power), and the approximation is worse just after onsets.
    "approx_corr": 0.8,
    "approx_nrms": 0.5,
}


def claims(no_nn: dict, nn: dict) -> dict:
    """Each claim judged on a run without and a run with the NN (results of :func:`evaluate`).

    Returns name -> {"holds": bool, "measured": {...}}. A diverged run fails every claim it enters.
    """
    C, A = CLAIMS, nn["amplitude_deg"]
    out = {}
    ok0 = no_nn.get("state") not in ("diverged", "infeasible")
    ok1 = nn.get("state") not in ("diverged", "infeasible")
    if ok0:
        p = no_nn["residual_p2p_deg"]
        out["no_nn_limit_cycle"] = {
            "holds": min(p) >= C["sustained_p2p"] * A and no_nn["limits"]["either"] >= C["limits_much"],
            "measured": {"min_p2p_over_step": min(p) / A, "on_limits": no_nn["limits"]["either"]}}
    if ok0 and ok1:
        ratio = float(np.mean(no_nn["residual_p2p_deg"]) / np.mean(nn["residual_p2p_deg"]))
        out["nn_oscillation_smaller"] = {"holds": ratio >= C["oscillation_ratio"],
                                         "measured": {"ratio": ratio}}
    if ok1:
        trk = nn["rms_e_hedged_away_deg"] / A
        out["nn_acceptable_tracking"] = {
            "holds": trk <= C["tracking_rms"] and nn["limits"]["either"] <= C["limits_brief"],
            "measured": {"rms_e_hedged_away_over_step": trk, "on_limits": nn["limits"]["either"]}}
        wr = max(max(w["W_end"] / w["W_max"], w["V_end"] / w["V_max"]) for w in nn["weights"])
        out["weights_return"] = {"holds": wr <= C["weight_return"], "measured": {"max_end_over_peak": wr}}
        steps = nn["steps"]
        order = all(s["t50_unhedged_s"] is not None and s["t50_theta_s"] is not None
                    and s["t50_hedged_s"] is not None
                    and s["t50_unhedged_s"] < s["t50_theta_s"] < s["t50_hedged_s"] for s in steps)
        out["lags_unhedged_leads_hedged"] = {
            "holds": order,
            "measured": {"min_lag_behind_unhedged_s": min(s["t50_theta_s"] - s["t50_unhedged_s"] for s in steps),
                         "min_lead_on_hedged_s": min(s["t50_hedged_s"] - s["t50_theta_s"] for s in steps)}}
        for key, name in (("v_ad_vs_Delta", "Delta"), ("v_ad_vs_Delta_h", "Delta_h")):
            a = nn[key]
            # Only in a loop that settles: when v_ad dominates v, Δ = (θ''' + pθ'')/p - v follows
            # v_ad by construction (a broken loop "approximates" Δ).
            out[f"v_ad_approximates_{name}"] = {
                "holds": bool(nn["state"] == "stable"
                              and a["corr_away"] >= C["approx_corr"] and a["nrms_away"] <= C["approx_nrms"]
                              and a["nrms_near"] > a["nrms_away"]),
                "measured": {k: a[k] for k in ("corr_away", "nrms_away", "corr_near", "nrms_near")}}
    for v in out.values():
        v["holds"] = bool(v["holds"])
    return out


def jsonable(x):
    """``x`` with NumPy scalars as Python numbers and NaN/Inf as None (strict JSON)."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer, int)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    return x
