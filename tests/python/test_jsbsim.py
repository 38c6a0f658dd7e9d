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


# ---- your aircraft: the pitch channel from the XML, register, refusals, trim failures


@pytest.mark.parametrize("name", ["c172p", "c182", "global5000"])
def test_the_xml_gives_the_hand_entries(name):
    # The hand entries stay authoritative (looked up first); the XML reading must agree with them exactly.
    assert jsbsim.from_xml(name) == jsbsim.AIRFRAMES[name]
    assert jsbsim.airframe(name) is jsbsim.AIRFRAMES[name]


def test_the_f16s_channel_is_not_read_and_its_hand_entry_stays():
    # Its surface comes through a 0.3 s kinematic after the FBW law: not a static map; the hand entry bypasses it.
    with pytest.raises(jsbsim.AirframeError, match=r"f16: .*kinematic 'fcs/elevator-position-normalized'.*"
                                                   r"register it: aofc_rt\.jsbsim\.register\('f16'"):
        jsbsim.from_xml("f16")
    assert jsbsim.airframe("f16") is jsbsim.AIRFRAMES["f16"]


@pytest.mark.parametrize("name, k_pos, k_neg, source", [
    ("c310", 4.0 * 0.01745, 14.0 * 0.01745, "aircraft/c310/c310.xml"),          # range -14 … 4, gain 0.01745
    ("pc7", 0.35, 0.35, "aircraft/pc7/Systems/Conventional Controls.xml"),     # in a <system> file
    ("737", 0.3, 0.3, "aircraft/737/737.xml")])
def test_an_aircraft_not_in_airframes_is_read_from_its_xml(name, k_pos, k_neg, source):
    assert name not in jsbsim.AIRFRAMES
    af = jsbsim.airframe(name)
    assert (af.k_pos, af.k_neg, af.norm_range) == (k_pos, k_neg, (-1.0, 1.0))
    assert jsbsim._lookup(name)[1] == source


def test_a_plant_of_an_aircraft_read_from_xml_trims_and_its_surface_follows():
    # The c310's travel is asymmetric (+4°, −14°) and it trims at about −0.9°: a +2° command crosses zero, so both
    # slopes read from the XML must be right for the surface to be where the actuator is.
    p = jsbsim.Plant("c310", rate_hz=100, airspeed_kt=100, altitude_ft=5000)
    assert p.airframe_source == "aircraft/c310/c310.xml"
    assert abs(p.fdm["velocities/vc-kts"] - 100) < 0.5 and p.y == (0.0, [0.0])
    assert p.delta_trim < 0
    crossed = False
    for _ in range(40):
        p.step(2 * DEG)
        assert abs(p.surface() - p.delta) < 1e-12
        crossed |= p.delta + p.delta_trim > 0
    assert crossed and p.delta > 1.5 * DEG


@pytest.fixture
def registry():
    yield jsbsim.register
    for name in ("c172p", "T38", "myjet"):
        jsbsim.unregister(name)


def test_register_overrides_and_validates(registry):
    mine = jsbsim.Airframe(k_pos=0.3, k_neg=0.3, tau=0.08)
    registry("c172p", mine)
    assert jsbsim.airframe("c172p") is mine
    p = jsbsim.Plant("c172p")
    assert p.airframe_source == "registered" and p.tau == 0.08 and p.pos_limits[1] == pytest.approx(0.3 - p.delta_trim)
    jsbsim.unregister("c172p")
    assert jsbsim.airframe("c172p") is jsbsim.AIRFRAMES["c172p"]
    registry("T38", mine)                                      # an aircraft whose channel cannot be read
    assert jsbsim.airframe("T38") is mine
    for bad, field in ((dict(k_pos=-0.3, k_neg=0.3), "Airframe.k_pos"),
                       (dict(k_pos=0.3, k_neg=math.nan), "Airframe.k_neg"),
                       (dict(k_pos="0.3", k_neg=0.3), "Airframe.k_pos"),
                       (dict(k_pos=0.3, k_neg=0.3, norm_range=(0.0, 1.0)), "Airframe.norm_range"),
                       (dict(k_pos=0.3, k_neg=0.3, norm_range=(-1.0,)), "Airframe.norm_range"),
                       (dict(k_pos=0.3, k_neg=0.3, tau=0.0), "Airframe.tau"),
                       (dict(k_pos=0.3, k_neg=0.3, delay=-0.01), "Airframe.delay"),
                       (dict(k_pos=0.3, k_neg=0.3, cmd_prop=""), "Airframe.cmd_prop"),
                       (dict(k_pos=0.3, k_neg=0.3, model="guess"), "Airframe.model")):
        with pytest.raises(ValueError, match=f"myjet: {field}"):
            registry("myjet", jsbsim.Airframe(**bad))
    with pytest.raises(ValueError, match="name: must be"):
        registry(" ", mine)
    with pytest.raises(TypeError, match="airframe: must be an aofc_rt.jsbsim.Airframe"):
        registry("myjet", {"k_pos": 0.3})
    with pytest.raises(jsbsim.AirframeError):
        jsbsim.airframe("myjet")                               # nothing registered by the refusals


@pytest.mark.parametrize("name, what", [
    ("T38", r"no flight-control component writes fcs/elevator-pos-rad in aircraft/T38/T38\.xml"),
    ("c172x", r"fcs/elevator-pos-rad is written by the actuator 'fcs/elevator-actuator' in aircraft/c172x/c172x\.xml"),
    ("L410", r"the summer 'Pitch Trim Sum' in aircraft/L410/L410\.xml also sums fcs/pitch-trim-uprava-nase"),
    ("no-such-aircraft", r"aircraft: no JSBSim aircraft 'no-such-aircraft'")])
def test_a_plant_the_adapter_cannot_drive_is_refused_naming_what_is_missing(name, what):
    with pytest.raises(jsbsim.AirframeError, match=what) as info:
        jsbsim.Plant(name)
    if name != "no-such-aircraft":
        assert f"register it: aofc_rt.jsbsim.register({name!r}, Airframe(k_pos=..., k_neg=...))" in str(info.value)


def test_an_aircraft_jsbsim_cannot_initialise_is_refused_with_jsbsims_reason():
    # The f104's channel is read, but its systems read a property nothing defines: JSBSim's run_ic raises.
    assert jsbsim.airframe("f104").k_pos == 0.3
    with pytest.raises(ValueError, match=r"aircraft: JSBSim could not initialise 'f104': .*systems/radar/range"):
        jsbsim.Plant("f104")


_FAKE = """<?xml version="1.0"?>
<fdm_config name="{name}">
 <system file="Pitch"/>
 <flight_control name="fcs">
  <channel name="Roll"><summer name="Roll Sum"><input>fcs/aileron-cmd-norm</input></summer></channel>
 </flight_control>
</fdm_config>
"""
_PITCH = """<?xml version="1.0"?>
<system name="Pitch">
 <channel name="Pitch">
  <summer name="Pitch Trim Sum">
   <input>fcs/elevator-cmd-norm</input>{trim}
   <input>ap/elevator_cmd</input>
   <clipto><min>-0.8</min><max>1</max></clipto>
  </summer>
  <aerosurface_scale name="Elevator Control">
   <input>{sign}fcs/pitch-trim-sum</input>
   <domain><min>-2</min><max>2</max></domain>
   <range><min>-30</min><max>20</max></range>
   <gain>{gain}</gain>
   <output>fcs/elevator-pos-rad</output>
  </aerosurface_scale>
 </channel>
</system>
"""


def _fake(tmp_path, name="fake", trim="\n   <input>fcs/pitch-trim-cmd-norm</input>", sign="", gain="0.01745"):
    d = tmp_path / "aircraft" / name
    (d / "Systems").mkdir(parents=True)
    (d / f"{name}.xml").write_text(_FAKE.format(name=name))
    (d / "Systems" / "Pitch.xml").write_text(_PITCH.format(trim=trim, sign=sign, gain=gain))
    return str(tmp_path)


def test_the_xml_reader_on_a_fake_aircraft(tmp_path):
    # domain ±2, range −30 … 20, gain 0.01745, input clipped to [−0.8, 1]: out = gain · x · 20/2 above 0, 30/2 below.
    root = _fake(tmp_path)
    af = jsbsim.from_xml("fake", root=root)
    assert (af.k_pos, af.k_neg, af.norm_range) == (0.01745 * 10.0, 0.01745 * 15.0, (-0.8, 1.0))
    assert jsbsim._from_xml("fake", root)[1] == "aircraft/fake/Systems/Pitch.xml"
    # A negated input swaps the sides: still trailing edge down for a positive command when the gain is negative.
    af = jsbsim.from_xml("fake", root=_fake(tmp_path / "neg", sign="-", gain="-0.01745"))
    assert (af.k_pos, af.k_neg) == (0.01745 * 15.0, 0.01745 * 10.0)


@pytest.mark.parametrize("kw, what", [
    (dict(trim=""), r"fake: the summer 'Pitch Trim Sum' in aircraft/fake/Systems/Pitch\.xml does not sum "
                    r"fcs/pitch-trim-cmd-norm"),
    (dict(sign="-"), r"fake: the aerosurface_scale 'Elevator Control' in aircraft/fake/Systems/Pitch\.xml is reversed"),
    (dict(gain="x"), r"fake: <gain> of the aerosurface_scale 'Elevator Control' .* is not a number")])
def test_the_xml_reader_refuses_naming_what_is_missing(tmp_path, kw, what):
    with pytest.raises(jsbsim.AirframeError, match=what) as info:
        jsbsim.from_xml("fake", root=_fake(tmp_path, **kw))
    assert "register it: aofc_rt.jsbsim.register('fake'" in str(info.value)
    (tmp_path / "aircraft" / "fake" / "Systems" / "Pitch.xml").unlink()
    with pytest.raises(jsbsim.AirframeError, match=r"fake: .* names the system file 'Pitch\.xml', found in neither"):
        jsbsim.from_xml("fake", root=str(tmp_path))


@pytest.mark.parametrize("name, kt", [("pc7", 150), ("c310", 150)])
def test_a_trim_failure_names_the_condition_and_jsbsims_reason(name, kt):
    with pytest.raises(jsbsim.TrimError) as info:
        jsbsim.Plant(name, airspeed_kt=kt, altitude_ft=5000)
    msg = str(info.value)
    assert info.value.reason == "udot doesn't appear to be trimmable"
    assert msg.startswith(f"airspeed_kt, altitude_ft: {name} cannot be trimmed in level flight at {kt} kt, 5000 ft: "
                          "JSBSim says \"udot doesn't appear to be trimmable\". Try another airspeed or altitude")
