"""Every number the report shows for one run of the R-50 scenario (:func:`evaluate`)."""
from __future__ import annotations

import numpy as np

from ... import metrics
from ...r50 import DEG, THETA_MAX
from ...spec import Status
from .cases import Case
from .claims import CLAIMS

__all__ = ["evaluate"]


def _deg(x):
    return None if x is None else x / DEG


def evaluate(case: Case, design, out) -> dict:
    """Every number the report shows for one run; angles in degrees, fractions in [0, 1].

    ``state``: "diverged" (:func:`aofc_rt.metrics.diverged` with |θ| beyond ``r50.THETA_MAX``),
    "oscillating" (some hold's residual p2p above ``CLAIMS["sustained_p2p"]`` of the step) or "stable".
    """
    A = case.amplitude_deg
    status = out["status"].astype(np.int64)
    res = {"label": case.label, "design": case.design, "overrides": case.overrides,
           "plant": case.plant, "amplitude_deg": A, "rate_hz": 1.0 / design.dt,
           "diverged": metrics.diverged(out, y_max=THETA_MAX),
           "projected_fraction": float(np.mean(status & (Status.W_PROJECTED | Status.V_PROJECTED) != 0))}
    if res["diverged"]:
        res["state"] = "diverged"
        return res
    away = metrics.away_from_onsets(out)
    osc = [x / DEG for x in metrics.residual_oscillation(out)[1:]]   # the holds after a step
    res.update({
        "rms_e_hedged_deg": metrics.rms_tracking_error(out, "y_rm") / DEG,
        "rms_e_unhedged_deg": metrics.rms_tracking_error(out, "y_rm_unhedged") / DEG,
        "rms_e_hedged_away_deg": metrics.rms_tracking_error(out, "y_rm", away) / DEG,
        "residual_p2p_deg": osc,
        "max_residual_p2p_deg": max(osc),
        "limits": metrics.limit_fractions(out, design),
        "steps": [{**s, "from": _deg(s["from"]), "to": _deg(s["to"])} for s in metrics.step_responses(out)],
        "weights": metrics.weight_norms(out),
        "v_ad_vs_Delta": metrics.approximation(out, "Delta"),
        "v_ad_vs_Delta_h": metrics.approximation(out, "Delta_h"),
        "quasi_static": metrics.quasi_static_fit(out, design) if design.params["adaptive"] else None,
    })
    res["max_overshoot"] = max(s["theta"]["overshoot"] for s in res["steps"])
    res["state"] = "oscillating" if res["max_residual_p2p_deg"] > CLAIMS["sustained_p2p"] * A else "stable"
    return res
