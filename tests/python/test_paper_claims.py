"""The paper's claims ("Design and Performance Results", Figs. 5-7) as tests on measured numbers.

Thresholds are ``aofc_rt.studies.r50.study.CLAIMS`` (one place, with the paper's words). A claim that does not hold
with the paper's numbers is a strict xfail on the paper's design, and a passing test on the tuned
design where a choice the paper leaves open makes it hold; Fig. 7c holds on neither, and
``test_fig7c_why`` shows why. See docs/paper.md.
"""
import numpy as np
import pytest

from aofc_rt import metrics, r50
from aofc_rt.studies.r50 import study
from aofc_rt.studies.r50.study import CLAIMS, Case

AMPS = (10.0, 5.0)


@pytest.fixture(scope="module")
def runs():
    """Each run once: (metrics of study.evaluate, sim output), keyed by (design, NN, amplitude)."""
    cases = {}
    for amp in AMPS:
        cases[("paper", False, amp)] = Case("no NN", "paper", {"adaptive": False}, amplitude_deg=amp)
        cases[("paper", True, amp)] = Case("NN", "paper", amplitude_deg=amp)
        cases[("tuned", True, amp)] = Case("tuned", "tuned", amplitude_deg=amp)
    cases[("paper q2.5", True, 10.0)] = Case("Q = 2.5 I", "paper", {"q_lyap": 2.5})
    out = {}
    for key, case in cases.items():
        design, o = study.simulate(case)
        out[key] = (study.evaluate(case, design, o), o, design)
    return out


def _claims(runs, design, amp):
    return study.claims(runs[("paper", False, amp)][0], runs[(design, True, amp)][0])


@pytest.mark.parametrize("amp", AMPS)
def test_without_nn_sustained_limit_cycle_on_the_limits(runs, amp):
    """Fig. 5: a limit cycle in every hold, the actuator on its position or rate limit much of the time."""
    r = runs[("paper", False, amp)][0]
    assert not r["diverged"]
    assert min(r["residual_p2p_deg"]) >= CLAIMS["sustained_p2p"] * amp, r["residual_p2p_deg"]
    assert r["limits"]["either"] >= CLAIMS["limits_much"], r["limits"]
    # Sustained, not a slow transient: the last hold swings as much as the first.
    assert r["residual_p2p_deg"][-1] >= 0.8 * r["residual_p2p_deg"][0]
    assert _claims(runs, "paper", amp)["no_nn_limit_cycle"]["holds"]


@pytest.mark.parametrize("design", ["paper", "tuned"])
@pytest.mark.parametrize("amp", AMPS)
def test_with_nn_residual_oscillation_several_times_smaller(runs, design, amp):
    """Fig. 6 vs 5: mean residual p2p over the holds at least 3 times smaller with the NN."""
    off, on = runs[("paper", False, amp)][0], runs[(design, True, amp)][0]
    ratio = np.mean(off["residual_p2p_deg"]) / np.mean(on["residual_p2p_deg"])
    assert ratio >= CLAIMS["oscillation_ratio"], (off["residual_p2p_deg"], on["residual_p2p_deg"])
    assert on["limits"]["either"] <= CLAIMS["limits_brief"] < off["limits"]["either"]


def _acceptable_tracking(r, amp):
    trk = r["rms_e_hedged_away_deg"] / amp
    assert trk <= CLAIMS["tracking_rms"], f"RMS(y_rm - θ) away from onsets is {100 * trk:.1f} % of the step"
    assert r["limits"]["either"] <= CLAIMS["limits_brief"]


@pytest.mark.parametrize("amp", AMPS)
def test_with_nn_acceptable_tracking_of_the_hedged_command_tuned(runs, amp):
    """Fig. 6 with Q = 2 diag(1e4, 1, 1): RMS error to the hedged model <= 10 % of the step."""
    _acceptable_tracking(runs[("tuned", True, amp)][0], amp)


@pytest.mark.xfail(strict=True, reason="paper design: the NN leaves the trim part of Δ to the PD, "
                   "≈1° steady error and ringing: 14-15 % of the step (docs/paper.md)")
@pytest.mark.parametrize("amp", AMPS)
def test_with_nn_acceptable_tracking_of_the_hedged_command_paper(runs, amp):
    _acceptable_tracking(runs[("paper", True, amp)][0], amp)


@pytest.mark.parametrize("design", ["paper", "tuned"])
@pytest.mark.parametrize("amp", AMPS)
def test_weights_return_toward_zero_after_each_step(runs, design, amp):
    """Fig. 7a-b: at each step's end ‖W‖ and ‖V‖ are at most a quarter of their peak in that step."""
    w = runs[(design, True, amp)][0]["weights"]
    assert len(w) == 4
    for s in w:
        assert s["W_max"] > 0.1 and s["V_max"] > 0.01        # the NN did learn in the step
        assert s["W_end"] <= CLAIMS["weight_return"] * s["W_max"], s
        assert s["V_end"] <= CLAIMS["weight_return"] * s["V_max"], s


@pytest.mark.parametrize("design", ["paper", "tuned"])
@pytest.mark.req("EQ-50")
def test_airframe_lags_unhedged_and_leads_hedged_command(runs, design):
    """Fig. 6 text: θ reaches 50 % of each ±10° step after the unhedged and before the hedged model."""
    for s in runs[(design, True, 10.0)][0]["steps"]:
        assert s["t50_unhedged_s"] < s["t50_theta_s"] < s["t50_hedged_s"], s


@pytest.mark.req("EQ-50", "EQ-24")
def test_unhedged_reference_identical_without_and_with_nn(runs):
    """Fig. 5 and 6 text: the unhedged reference model outputs are identical."""
    a, b = runs[("paper", False, 10.0)][1], runs[("paper", True, 10.0)][1]
    assert np.array_equal(a["y_rm_unhedged"], b["y_rm_unhedged"])
    assert not np.array_equal(a["y_rm"], b["y_rm"])          # the hedged ones are not


def _approximates(r, which):
    a = r[which]
    assert r["state"] == "stable"
    assert a["corr_away"] >= CLAIMS["approx_corr"], a
    assert a["nrms_away"] <= CLAIMS["approx_nrms"], a
    assert a["nrms_near"] > a["nrms_away"], a


@pytest.mark.xfail(strict=True, reason="v_ad is a static gain on Êᵀ P B̄ (τ_W = 4 ms) and removes "
                   "under a third of Δ's RMS: corr ≤ 0.8, nRMS ≥ 0.7 (test_fig7c_why, docs/paper.md)")
@pytest.mark.parametrize("which", ["v_ad_vs_Delta", "v_ad_vs_Delta_h"])
@pytest.mark.parametrize("design", ["paper", "tuned"])
@pytest.mark.req("EQ-37")
def test_v_ad_approximates_Delta_away_from_onsets(runs, design, which):
    """Fig. 7c: v_ad approximates Δ except when the command is initiated."""
    _approximates(runs[(design, True, 10.0)][0], which)


def test_fig7c_why(runs):
    """Why Fig. 7c does not reproduce, measured.

    1. With Γ_W k = 250 /s the weights follow the learning signal within 4 ms: v_ad is, to R² > 0.9,
       a fixed multiple of Êᵀ P B̄, whatever μ holds. v_ad then cancels Δ only as far as the loop
       gain from Êᵀ P B̄ allows: the paper's run removes little of Δ (nRMS > 0.8).
    2. That gain cannot be raised: Q = 2.5 I breaks the loop (with the weight projection of
       ``paper_design`` it oscillates at over 10 times the paper's residual, weights on the bound).
    """
    r, _, design = runs[("paper", True, 10.0)]
    qs = r["quasi_static"]
    assert qs["tau_W_s"] == pytest.approx(1 / (50 * 5))
    assert qs["r2"] > 0.9 and qs["gain"] < 0
    assert r["v_ad_vs_Delta"]["nrms_away"] > 0.8 and r["v_ad_vs_Delta_h"]["nrms_away"] > 0.8
    hi = runs[("paper q2.5", True, 10.0)][0]
    assert hi["state"] in ("oscillating", "diverged")   # which one depends on the weight bound W_max
    if hi["state"] == "oscillating":
        assert hi["max_residual_p2p_deg"] > 10 * r["max_residual_p2p_deg"]


# ---- the metrics themselves, on signals whose answers are known ---------------------------------
def _synthetic(theta_fn, n=1300, dt=0.01):
    t = np.arange(n) * dt
    y_com = np.where(t >= 1.0, 1.0, 0.0)
    th = np.where(t >= 1.0, theta_fn(np.maximum(t - 1.0, 0.0)), 0.0)
    z = np.zeros(n)
    return {"t": t, "y_com": y_com, "y": th, "y_rm": th, "y_rm_unhedged": np.where(t >= 1.0, 1 - np.exp(-(t - 1) / 0.05), 0.0),
            "delta": z, "v_ad": z.copy(), "Delta": z.copy(), "v_h": z.copy(),
            "W": np.zeros((n, 6)), "V": np.zeros((n, 8, 5)), "status": z.copy()}


def test_step_metrics_of_a_first_order_response():
    tau = 0.1
    out = _synthetic(lambda s: 1 - np.exp(-s / tau))
    (s,) = metrics.step_responses(out)
    assert s["theta"]["rise_s"] == pytest.approx(tau * np.log(9), abs=0.011)   # 10-90 % of a lag
    assert s["theta"]["overshoot"] == 0.0
    assert s["theta"]["settling_s"] == pytest.approx(tau * np.log(20), abs=0.011)
    assert s["t50_theta_s"] > s["t50_unhedged_s"]


def test_step_metrics_overshoot_and_unsettled():
    out = _synthetic(lambda s: 1 - np.exp(-s / 0.5) * np.cos(8 * s) + 0.1 * np.sin(30 * s) * (s > 5))
    (s,) = metrics.step_responses(out)
    assert s["theta"]["overshoot"] == pytest.approx(out["y"].max() - 1.0)
    assert 0.4 < s["theta"]["overshoot"] < 0.6               # first peak: exp(-π/4) ≈ 0.46
    assert s["theta"]["settling_s"] is None                  # the late ripple never settles


def test_approximation_perfect_and_absent():
    out = _synthetic(lambda s: 1 - np.exp(-s / 0.1))
    out["Delta"] = np.sin(out["t"] * 7.0)
    out["v_ad"] = out["Delta"].copy()
    a = metrics.approximation(out)
    assert a["corr_away"] == pytest.approx(1.0) and a["nrms_away"] == pytest.approx(0.0)
    out["v_ad"] = np.zeros_like(out["t"])
    a = metrics.approximation(out)
    assert np.isnan(a["corr_away"]) and a["nrms_away"] == pytest.approx(1.0)


def test_away_from_onsets_mask():
    out = {"t": np.arange(1300) * 0.01, "y_com": r50.paper_command()(0) + np.array(
        [r50.paper_command()(k * 0.01) for k in range(1300)])}
    m = metrics.away_from_onsets(out, 0.5)
    assert not m[:100].any() and not m[100:150].any() and m[150:400].all() and not m[400:450].any()
    assert m.sum() == 1300 - 100 - 4 * 50
