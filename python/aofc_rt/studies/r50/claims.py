"""The paper's claims ("Design and Performance Results", Figs. 5-7): thresholds and their judgement.

:data:`CLAIMS` holds the threshold each claim is tested against (``tests/python/test_paper_claims.py``);
:func:`claims` judges a run without and a run with the NN (results of
:func:`aofc_rt.studies.r50.evaluation.evaluate`).
"""
from __future__ import annotations

import numpy as np

__all__ = ["CLAIMS", "claims"]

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
        if all(w["W_max"] > 0 and w["V_max"] > 0 for w in nn["weights"]):   # none without an NN (observer)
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
