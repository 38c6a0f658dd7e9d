"""aofc_rt.jsbsim and aofc_rt.studies.jsbsim: the controller on JSBSim aircraft, and design.from_state_space
(short runs)."""
import math

import numpy as np
import pytest
import scipy.signal
from conftest import bits

from aofc_rt import design as _design
from aofc_rt import metrics, sim
from aofc_rt.reference import Status

jsb = pytest.importorskip("jsbsim")
from aofc_rt import jsbsim  # noqa: E402  (after the skip: it needs the extra)
from aofc_rt.studies import jsbsim as jstudy  # noqa: E402

DEG = math.pi / 180


@pytest.fixture(scope="module")
def c172():
    plant = jsbsim.Plant("c172p", rate_hz=100, airspeed_kt=100, altitude_ft=5000)
    return plant, jsbsim.identify(plant)


def _inputs(n, rng):
    return 2 * DEG * np.sin(np.arange(n) * 0.05) + rng.normal(0, 0.2 * DEG, n)


def test_jsbsim_is_deterministic_for_a_fixed_input_sequence():
    u = _inputs(300, np.random.default_rng(1))
    ys = []
    for _ in range(2):
        p = jsbsim.Plant("c172p", rate_hz=100)
        ys.append(np.array([[p.step(x)[0], p.step(x)[1][0], p.delta] for x in u]))
    assert np.array_equal(bits(ys[0]), bits(ys[1]))


def test_trim_and_the_actuator_reach_the_surface():
    p = jsbsim.Plant("c172p", rate_hz=100, effectiveness=0.5)
    assert p.y == (0.0, [0.0]) and abs(p.fdm["velocities/vc-kts"] - 100) < 0.5
    assert p.substeps == 5 and p.n_delay == 10            # 500 Hz FDM, 0.02 s
    lo, hi = p.pos_limits
    p.step(1.0)                                            # far beyond the limit
    n_moving = 0
    for k in range(60):
        p.step(1.0)
        assert abs(p.surface() - 0.5 * p.delta) < 1e-12    # the channel puts the surface where we ask
        assert p.delta <= hi + 1e-15
        n_moving += p.delta < hi
    # Rate limited at 40°/s until it reaches +23° - trim.
    assert n_moving == math.ceil((hi / (p.rate * p.dt)) - 1e-9) - 1 or abs(p.delta - hi) < 1e-15
    q = jsbsim.Plant("c172p", rate_hz=100)
    q.step(0.01)
    q.step(0.01)
    assert q.delta == 0.0                                 # inside the 0.02 s delay
    q.step(0.01)
    assert q.delta > 0.0


def test_untrimmable_condition_raises():
    with pytest.raises(ValueError, match="cannot be trimmed"):
        jsbsim.Plant("c172p", airspeed_kt=30)
    with pytest.raises(ValueError, match="aircraft"):
        jsbsim.Plant("no-such-aircraft")


def test_jsbsims_linearisation_predicts_the_doublet(c172):
    # Threshold fixed before the run: 5 % of the FDM's RMS on a ±1° surface doublet.
    _, model = c172
    assert model.fit["nrmse_theta"] < 0.05 and model.fit["nrmse_q"] < 0.05
    assert model.fit["M_delta"] < 0                      # trailing edge down pitches nose down


def test_cg_shift_moves_the_cg():
    a, b = jsbsim.Plant("c172p"), jsbsim.Plant("c172p", cg_shift_in=3.0)
    assert abs(b.fdm["inertia/cg-x-in"] - a.fdm["inertia/cg-x-in"] - 3.0) < 1e-9


@pytest.mark.parametrize("aircraft", ["c172", "f16"])
def test_both_backends_drive_the_same_jsbsim_run_bit_for_bit(aircraft, request):
    plant, model = request.getfixturevalue(aircraft)
    d = jsbsim.design(plant, adaptive=True, hedge=True, model=model)
    cmd = jsbsim.steps([(0.5, 2 * DEG), (3.0, -2 * DEG)])
    outs = [sim.run(d, backend=b, duration=5.0, command=cmd, plant=plant.nominal()) for b in ("cpp", "reference")]
    assert set(outs[0]) == set(outs[1]) >= set(sim.KEYS) | {"delta", "theta", "q"}
    for key in outs[0]:
        assert np.array_equal(bits(outs[0][key]), bits(outs[1][key])), key
    assert np.max(np.abs(outs[0]["v_ad"])) > 0             # the NN is in the loop


def test_a_nonfinite_fdm_sample_reaches_the_controller_as_bad(c172):
    plant, model = c172
    d = jsbsim.design(plant, model=model)

    class Broken(jsbsim.Plant):
        def step(self, u):
            if abs(self.t - 1.0) < 1e-9:
                self.fdm[self.airframe.cmd_prop] = math.nan   # the FDM's state goes NaN from here
                self.fdm.run()
            return super().step(u)

    out = sim.run(d, duration=2.0, command=lambda t: 2 * DEG, plant=Broken("c172p"))
    bad = ~np.isfinite(out["y"])
    assert bad.any() and np.all(out["status"][bad].astype(int) & Status.BAD_Y)
    assert np.all(np.isfinite(out["delta_cmd"]))


@pytest.fixture(scope="module")
def f16():
    plant = jsbsim.Plant("f16", rate_hz=100, **jstudy.CONDITIONS["f16"])
    return plant, jsbsim.identify(plant, "fit")


def test_the_3211_input():
    u = jsbsim.input_3211(2.0, 0.5, 0.25)
    assert [u(t) for t in (0.4, 0.6, 1.3, 1.8, 2.1, 2.3)] == [0.0, 2.0, -2.0, 2.0, -2.0, 0.0]


def test_the_least_squares_fit_predicts_the_f16_on_another_input(f16):
    # Fitted on a 3-2-1-1, judged on a doublet; the same 5 % as the linearisation's test, fixed before either ran.
    _, model = f16
    f = model.fit
    assert model.source == "fit" and f["method"] == "fit"
    assert f["nrmse_theta"] < 0.05 and f["nrmse_q"] < 0.05
    assert f["M_delta"] < 0 and np.all(np.real(f["eig"][np.abs(f["eig"]) > 1e-9]) < 0)   # short period stable
    with pytest.raises(ValueError, match="method: must be one of"):
        jsbsim.identify(f16[0], "guess")


# The study's claims on 12 s runs of a 5° step. Thresholds fixed from the design before these runs:
# the reference model (ω = 1/(3τ) ≈ 6.7 rad/s, ζ = 0.8) settles to 2 % in about 4 / (ζ ω) ≈ 0.75 s, so
# 5 s after the step every design in the loop holds θ within 10 % of the step (RMS over the last 6 s).
@pytest.fixture(scope="module")
def steps_runs(c172, f16):
    cmd = jsbsim.steps([(1.0, 5 * DEG)])
    res = {}
    for (plant, model) in (c172, f16):
        for dname, (ad, hd) in (("linear + hedge", (False, True)), ("NN + hedge", (True, True))):
            d = jsbsim.design(plant, adaptive=ad, hedge=hd, model=model)
            for cname, kw in jstudy.CASES.items():
                res[(plant.aircraft, cname, dname)] = sim.run(
                    d, duration=12.0, command=cmd,
                    plant=jsbsim.Plant(plant.aircraft, **jstudy.CONDITIONS[plant.aircraft], **kw))
    return res


def test_every_case_stays_in_the_loop(steps_runs):
    for key, out in steps_runs.items():
        assert not metrics.diverged(out, y_max=math.pi / 2), key
        assert np.all(out["status"] == Status.OK), key
        late = out["t"] >= 6.0
        assert np.sqrt(np.mean((out["y_com"][late] - out["y"][late]) ** 2)) < 0.1 * 5 * DEG, key


# At ω = 1/(3τ) the F-16's surface runs into its 60°/s rate limit. Claims (fixed before the run): without the
# hedge, the NN holds θ within 10 % of a 5° step 2-6 s after it; the linear design is in a limit cycle over
# the same window (peak-to-peak of θ at least half the step) or diverges.
@pytest.fixture(scope="module")
def f16_unhedged(f16):
    plant, model = f16
    cmd = jsbsim.steps([(1.0, 5 * DEG)])
    res = {}
    for ad in (False, True):
        d = jsbsim.design(plant, adaptive=ad, hedge=False, model=model)
        out = sim.run(d, duration=7.0, command=cmd, plant=plant.nominal())
        res[ad] = (out, out["y"][out["t"] >= 3.0])
    return res


def test_without_the_hedge_the_nn_holds_the_f16(f16_unhedged):
    out, y = f16_unhedged[True]
    assert np.all(out["status"] == Status.OK)
    assert np.max(np.abs(y - 5 * DEG)) < 0.1 * 5 * DEG


@pytest.mark.xfail(strict=True, reason="measured: after one step from trim the linear design's rate-limited "
                                       "oscillation decays (p2p 1.36, 0.47, 0.002 of the step over 1-3, 3-5, "
                                       "5-7 s); it diverges only at the 30 s scenario's later steps")
def test_without_the_hedge_the_linear_design_limit_cycles_on_the_f16(f16_unhedged):
    _, y = f16_unhedged[False]
    p2p = math.inf if not np.all(np.isfinite(y)) else float(np.ptp(y))
    assert p2p >= 0.5 * 5 * DEG


def test_with_the_hedge_the_slow_nn_tracks_the_weakened_f16_better_than_the_linear_design(f16):
    # Claim (fixed before the run): with the elevator's effectiveness halved, the slow NN lowers RMS(y_rm − θ)
    # away from onsets below the linear design's, both hedged, on steps of +5°, 0, −5°.
    plant, model = f16
    cmd = jsbsim.steps([(1.0, 5 * DEG), (5.0, 0.0), (9.0, -5 * DEG)])
    rms = {}
    for dname in ("linear + hedge", "slow NN + hedge"):
        ad, hd = jstudy.DESIGNS[dname]
        d = jsbsim.design(plant, adaptive=ad, hedge=hd, model=model, **jstudy.DESIGN_KW.get(dname, {}))
        out = sim.run(d, duration=13.0, command=cmd,
                      plant=jsbsim.Plant("f16", **jstudy.CONDITIONS["f16"], effectiveness=0.5))
        assert np.all(out["status"] == Status.OK)
        rms[dname] = metrics.rms_tracking_error(out, "y_rm", metrics.away_from_onsets(out))
    assert rms["slow NN + hedge"] < rms["linear + hedge"], rms


# ---- design.from_state_space


def _r50_with_actuator(tau=0.04):
    from aofc_rt import r50
    A = np.zeros((6, 6))
    A[:5, :5], A[:5, 5], A[5, 5] = r50.A, r50.B, -1 / tau
    B = np.zeros((6, 1))
    B[5, 0] = 1 / tau
    C = np.zeros((2, 6))
    C[0, 2] = C[1, 1] = 1.0
    return A, B, C


def test_from_state_space_gives_the_relative_degree_and_effectiveness():
    from aofc_rt import r50
    A, B, C = _r50_with_actuator()
    inv = _design.from_state_space(scipy.signal.StateSpace(A, B, C, np.zeros((2, 1))))
    assert inv["r"] == 3 and math.isclose(inv["d_r"], r50.Md / 0.04, rel_tol=1e-12)
    assert np.array_equal(inv["C_e"], [[1, 0, 0], [0, 1, 0]])
    # θ' = q is measured: kept exactly.
    assert inv["inv_c"][0] == 1.0 and abs(inv["inv_c"][1]) < 1e-12 and abs(inv["inv_cbar"][1, 0] - 1) < 1e-12
    d = r50.paper_design()
    made = _design.make(rate_hz=200, b0=d.info["p"], a=[0, 0, d.info["p"]], rm_den=[400.0, 180.0, 36.0],
                        rm_num=2000.0, d_c=[d.info["K_P"], d.info["K_D"]], n1=5, n2=5,
                        a_sigma=[2, 1.6, 1.2, 0.8, 0.2], gamma_W=50, gamma_V=10, k_sigma=5, act_tau=0.04,
                        act_delay=6, act_rate=1.36, act_pos=0.136, **inv)
    assert made.dims == (3, 0, 1, 5, 5)


def test_from_state_space_takes_any_state_space_object_and_refuses_bad_ones():
    A, B, C = _r50_with_actuator()

    class Duck:                                           # python-control's StateSpace has these members
        def __init__(self, dt=0):
            self.A, self.B, self.C, self.D, self.dt = A, B, C, np.zeros((2, 1)), dt

    ref = _design.from_state_space(scipy.signal.StateSpace(A, B, C, np.zeros((2, 1))))
    duck = _design.from_state_space(Duck())
    for k in ref:
        assert np.array_equal(np.asarray(ref[k]), np.asarray(duck[k])), k
    with pytest.raises(ValueError, match="sys: must be continuous-time"):
        _design.from_state_space(Duck(dt=0.01))
    C2 = C.copy()
    C2[1] = 0.0
    C2[1, 0] = 1.0                                        # u, not a derivative of θ
    with pytest.raises(ValueError, match="sys.C: output 1 is not a derivative"):
        _design.from_state_space(scipy.signal.StateSpace(A, B, C2, np.zeros((2, 1))))
    with pytest.raises(ValueError, match="sys.D"):
        _design.from_state_space(scipy.signal.StateSpace(A, B, C, np.ones((2, 1))))
