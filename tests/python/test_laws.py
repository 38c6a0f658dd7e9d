"""The adaptation laws beyond the paper on the R-50 scenario (aofc_rt.studies.r50.laws; docs/paper.md, "Beyond the
paper").

Thresholds are the paper study's (``aofc_rt.studies.r50.study.CLAIMS``, fixed before these runs were judged):
the Fig. 5-7 claims the paper's law fails (acceptable tracking, Fig. 7c) are asserted for the
composite law with the same numbers, and the comparisons with the observer use the study's
"oscillating" criterion (some hold's residual p2p > ``CLAIMS["sustained_p2p"]`` of the step).
"""
import os

import numpy as np
import pytest
from conftest import bits

from aofc_rt import r50, sim
from aofc_rt.campaign import engine, spec
from aofc_rt.studies.r50 import laws, loop, robustness, study
from aofc_rt.studies.r50.cases import LAWS, noise_samples
from aofc_rt.studies.r50.report import CLAIM_TEXT
from aofc_rt.studies.r50.study import CLAIMS, Case


@pytest.fixture(scope="module")
def runs():
    """The paper scenario (±10°, 200 Hz) without the NN and with each law: evaluate's numbers and extras."""
    out = {}
    for case in laws.comparison_cases():
        design, o = study.simulate(case)
        out[case.label] = {**study.evaluate(case, design, o), **laws.extras(o)}
    return out


def _claims(runs, law):
    return study.claims(runs["paper, no NN"], runs[law])


# ---- the two backends, bit for bit -------------------------------------------------------------

@pytest.mark.parametrize("law", LAWS)
def test_reference_and_cpp_give_the_same_bits(law):
    """Each law through the NumPy reference and the C++ core: every output column, raw bits (1 s level, a step)."""
    d = r50.paper_design(adaptation=law)
    outs = [sim.run(d, backend=b, duration=2.5, command=r50.paper_command()) for b in ("reference", "cpp")]
    assert set(outs[0]) == set(outs[1]) >= {"Delta_h_hat", "eps", "v_ad", "W", "V"}
    for key in outs[0]:
        a, b = np.ascontiguousarray(outs[0][key], dtype=float), np.ascontiguousarray(outs[1][key], dtype=float)
        assert np.array_equal(a.view(np.uint64), b.view(np.uint64)), key
    assert np.max(np.abs(outs[0]["v_ad"])) > 0                  # the law is in the loop
    assert (np.max(np.abs(outs[0]["Delta_h_hat"])) > 0) == (law != "paper")   # the estimate only where used


@pytest.mark.parametrize("law", ["composite", "observer"])
def test_compiled_campaign_loop_gives_sim_run_bits(law):
    """The robustness maps fly the laws through the compiled R-50 loop: sim.run's bits on r50.Plant, noisy too."""
    s = spec.loads(f'[campaign]\nduration = 4.0\n[[designs]]\nname = "{law}"\nbase = "{law}"\n'
                   '[sensors.theta_noise]\ndist = "fixed"\nvalue = 0.001\n', "laws")
    b = engine.build(s, s.case(0))
    assert b.design.adaptation == law
    a, c = loop.fly([b])[0], loop.simulate(b)
    for key in ("y", "delta_cmd", "v_ad", "Delta_h_hat", "eps", "W", "y_rm", "Delta"):
        assert np.array_equal(bits(a[key]), bits(c[key])), key


# ---- the comparison on the paper scenario -------------------------------------------------------

def test_composite_meets_the_fig7c_criteria_the_paper_law_fails(runs):
    """Fig. 7c, the paper study's thresholds: stable; away from onsets corr >= 0.8, nRMS <= 0.5; worse near onsets."""
    for which in ("v_ad_vs_Delta", "v_ad_vs_Delta_h"):
        a = runs["composite"][which]
        assert runs["composite"]["state"] == "stable"
        assert a["corr_away"] >= CLAIMS["approx_corr"], a
        assert a["nrms_away"] <= CLAIMS["approx_nrms"], a
        assert a["nrms_near"] > a["nrms_away"], a
    cl = _claims(runs, "composite")
    assert cl["v_ad_approximates_Delta"]["holds"] and cl["v_ad_approximates_Delta_h"]["holds"]
    paper = _claims(runs, "paper")        # the paper's law fails it (test_paper_claims: strict xfail)
    assert not paper["v_ad_approximates_Delta"]["holds"] and not paper["v_ad_approximates_Delta_h"]["holds"]


@pytest.mark.parametrize("law", ["composite", "observer", "observer_f40"])
def test_every_paper_claim_holds_with_the_law(runs, law):
    """Figs. 5-7's claims, judged by study.claims: all hold for the composite law and the observer (no weights)."""
    cl = _claims(runs, law)
    expected = set(CLAIM_TEXT) - ({"weights_return"} if law.startswith("observer") else set())
    assert set(cl) == expected
    assert all(c["holds"] for c in cl.values()), {k: c["measured"] for k, c in cl.items() if not c["holds"]}


def test_observer_residual_oscillation_below_the_paper_law(runs):
    """In every hold the observer's residual p2p is below the paper law's, and below a tenth of it on average."""
    obs, pap = runs["observer"]["residual_p2p_deg"], runs["paper"]["residual_p2p_deg"]
    assert all(o < p for o, p in zip(obs, pap)), (obs, pap)
    assert np.mean(obs) < 0.1 * np.mean(pap)


def test_estimate_tracks_delta_h(runs):
    """Δ̂_h, the estimate both new laws use, approximates Δ_h away from onsets (the Fig. 7c thresholds)."""
    for law in ("composite", "observer"):
        e = runs[law]["Delta_h_hat_vs_Delta_h"]
        assert e["corr_away"] >= CLAIMS["approx_corr"] and e["nrms_away"] <= CLAIMS["approx_nrms"], e


# ---- where the composite law (an NN) beats the observer ------------------------------------------

def _state(r):
    return r["state"]


def _run(case):
    design, o = study.simulate(case)
    return {**study.evaluate(case, design, o), **laws.extras(o)}


def test_composite_tolerates_more_plant_delay_than_the_observer():
    """T_D = 50 ms (the controller's model: 30 ms): the observer oscillates, the composite law does not."""
    comp = _run(Case("c", "composite", plant={"T_D": 0.05}))
    obs = _run(Case("o", "observer", plant={"T_D": 0.05}))
    assert _state(comp) == "stable" and _state(obs) == "oscillating"
    assert comp["max_residual_p2p_deg"] < CLAIMS["sustained_p2p"] * 10.0 < obs["max_residual_p2p_deg"]


def test_composite_oscillates_less_than_the_observer_with_a_slow_actuator():
    """Plant lag τ = 100 and 120 ms (model: 40 ms): the composite law's residual p2p below the observer's, each hold."""
    for tau in (0.1, 0.12):
        comp = _run(Case("c", "composite", plant={"tau": tau}))
        obs = _run(Case("o", "observer", plant={"tau": tau}))
        assert all(c < o for c, o in zip(comp["residual_p2p_deg"], obs["residual_p2p_deg"])), tau


def test_at_50_hz_the_composite_law_tracks_better_than_the_observer():
    """At 50 Hz (F's 100 rad/s poles near Nyquist): RMS(y_rm − θ) away from onsets, residual p2p of the composite law
    below the observer's."""
    comp = _run(Case("c", "composite", {"rate_hz": 50.0}))
    obs = _run(Case("o", "observer", {"rate_hz": 50.0}))
    assert comp["rms_e_hedged_away_deg"] < obs["rms_e_hedged_away_deg"]
    assert comp["max_residual_p2p_deg"] < obs["max_residual_p2p_deg"]


# ---- ... and whether that is the NN: the observer with the composite law's filter ----------------

def test_with_the_composite_filter_the_observer_matches_the_composite_law(runs):
    """observer_f40 (F = 40²/(s + 40)², no NN): nominal, τ = 120 ms and 50 Hz residual p2p below the composite
    law's, and stable at T_D = 50 ms where the default observer oscillates: the wins above are the filter's."""
    assert runs["observer_f40"]["max_residual_p2p_deg"] < runs["composite"]["max_residual_p2p_deg"]
    assert runs["observer_f40"]["rms_e_hedged_away_deg"] < runs["composite"]["rms_e_hedged_away_deg"]
    for case in ({"plant": {"tau": 0.12}}, {"overrides": {"rate_hz": 50.0}}):
        comp, obs = _run(Case("c", "composite", **case)), _run(Case("o", "observer_f40", **case))
        assert obs["max_residual_p2p_deg"] < comp["max_residual_p2p_deg"], case
    assert _state(_run(Case("o", "observer_f40", plant={"T_D": 0.05}))) == "stable"


def test_where_the_nn_beats_the_same_filter_observer():
    """T_D = 55 ms: the composite law's residual p2p and time on limits below observer_f40's (both stable)."""
    comp = _run(Case("c", "composite", plant={"T_D": 0.055}))
    obs = _run(Case("o", "observer_f40", plant={"T_D": 0.055}))
    assert _state(comp) == _state(obs) == "stable"
    assert comp["max_residual_p2p_deg"] < obs["max_residual_p2p_deg"]
    assert comp["limits"]["either"] < obs["limits"]["either"]


def test_with_a_faster_actuator_than_modelled_the_observers_ride_the_rate_limit():
    """Plant lag τ = 20 ms (model: 40 ms): both observers on a limit over a quarter of the time, the composite law
    under a tenth (the study's limits_brief is a quarter), with a smaller RMS dδ_cmd/dt."""
    comp = _run(Case("c", "composite", plant={"tau": 0.02}))
    assert comp["limits"]["either"] < 0.1
    for law in ("observer", "observer_f40"):
        obs = _run(Case("o", law, plant={"tau": 0.02}))
        assert obs["limits"]["either"] > CLAIMS["limits_brief"], law
        assert comp["rms_delta_cmd_rate_deg_s"] < obs["rms_delta_cmd_rate_deg_s"], law


@pytest.mark.parametrize("noise", [(0.05, 0.2), (0.1, 0.5)])
def test_the_nn_passes_less_sensor_noise_to_the_actuator_than_the_same_filter_observer(noise):
    """RMS dδ_cmd/dt away from onsets: composite below observer_f40 (same F, same noise sequence)."""
    comp = _run(Case("c", "composite", sensors=(*noise, laws.NOISE_SEED)))
    obs = _run(Case("o", "observer_f40", sensors=(*noise, laws.NOISE_SEED)))
    assert comp["rms_delta_cmd_rate_deg_s"] < obs["rms_delta_cmd_rate_deg_s"]


# ---- sensor noise -----------------------------------------------------------------------------

def test_noisy_case_reuses_the_campaign_sensors_and_judges_the_true_theta():
    """Case.sensors: the controller measures θ + noise (the campaign's Sensors); y, theta are the true θ; repeatable."""
    case = Case("n", "observer", sensors=(0.1, 0.5, laws.NOISE_SEED), duration=3.0)
    d, a = study.simulate(case)
    _, b = study.simulate(case)
    for key in a:
        assert np.array_equal(bits(a[key]), bits(b[key])), key
    n = len(a["t"])
    noise = noise_samples(case, n)
    assert np.array_equal(bits(a["y_measured"]), bits(a["y"] + noise[:, 0]))
    assert np.array_equal(bits(a["ybar"][:, 0]), bits(a["q"] + noise[:, 1]))
    assert np.std(noise[:, 0]) == pytest.approx(0.1 * r50.DEG, rel=0.1)
    _, clean = study.simulate(Case("c", "observer", duration=3.0))
    assert not np.array_equal(a["y"], clean["y"])


@pytest.mark.parametrize("noise", [(0.05, 0.2), (0.1, 0.5)])
def test_every_law_stays_stable_with_sensor_noise(noise):
    """θ 0.05°, q 0.2°/s and θ 0.1°, q 0.5°/s: every law stable; the observer's residual p2p below the paper law's."""
    res = {law: _run(Case(law, law, sensors=(*noise, laws.NOISE_SEED))) for law in LAWS}
    assert all(_state(r) == "stable" for r in res.values()), {k: r["state"] for k, r in res.items()}
    assert res["observer"]["max_residual_p2p_deg"] < res["paper"]["max_residual_p2p_deg"]
    assert res["composite"]["max_residual_p2p_deg"] < res["paper"]["max_residual_p2p_deg"]


def test_laws_are_designs_of_the_study():
    assert set(LAWS) <= set(study.DESIGNS) and set(LAWS) <= set(spec.BASES)
    for law in LAWS:
        assert study.build_design(Case(law, law)).adaptation == law
    assert [c.design for c in laws.comparison_cases()] == ["paper", *laws.COMPARED]
    assert study.build_design(Case("f", "observer_f40")).info["filter_bandwidths"] == (40.0, 40.0)
    labels = [c.label for c in laws.ablation_cases()]
    assert len(labels) == len(set(labels))


# ---- the maps (slow) ----------------------------------------------------------------------------

# Minutes of closed loop through the same step as the fast tests above: the plain pytest run of
# make test judges them; the allocator, sanitizer and coverage reruns (AOFC_POISON=1) would only
# take several times as long to call the same code again.
STUDY_RUN_ONLY = pytest.mark.skipif(os.environ.get("AOFC_POISON") == "1",
                                    reason="a closed-loop study: the plain pytest run covers it")


@pytest.mark.slow
@STUDY_RUN_ONLY
def test_robustness_maps_of_the_laws():
    """Over the M̂δ × M̂q grid no cell of a new law oscillates or diverges; the paper law's has some that do;
    along T_D the composite law and observer_f40 stay stable furthest, then the observer, then the paper law."""
    maps = robustness.run_maps(laws.COMPARED, jobs=1)
    for law in ("composite", "observer", "observer_f40"):
        states = {c["state"] for c in maps["grid"][law].values()}
        assert states <= {"stable", "infeasible"}, (law, states)
    assert "oscillating" in {c["state"] for c in maps["grid"]["paper"].values()}

    def last_stable(d):
        ok = [float(t) for t, c in maps["td"][d].items() if c["state"] == "stable"]
        return max(ok)

    assert last_stable("composite") == last_stable("observer_f40") > last_stable("observer") > last_stable("paper")


@pytest.mark.slow
@STUDY_RUN_ONLY
def test_laws_on_the_jsbsim_aircraft():
    """c172p and c182: no law diverges; the new laws' RMS(y_rm − θ) away from onsets below the paper law's."""
    pytest.importorskip("jsbsim")
    js = laws.jsbsim_runs(cases=("nominal", "effectiveness -50 %"), duration=30.0)
    for ac, res in js.items():
        for (case, law), r in res.items():
            assert not r["diverged"], (ac, case, law)
        for case in ("nominal", "effectiveness -50 %"):
            p = res[(case, "paper")]["rms_e_hedged_away_deg"]
            for law in ("composite", "observer"):
                assert res[(case, law)]["rms_e_hedged_away_deg"] < p, (ac, case, law)
