"""aofc_rt.jsbsim in three axes: Plant(aircraft, axes=...), the per-axis models and designs, and the turn."""
import math
import warnings

import numpy as np
import pytest
from conftest import bits

from aofc_rt import sim

pytest.importorskip("jsbsim")
from aofc_rt import jsbsim  # noqa: E402  (after the skip: it needs the extra)
from aofc_rt.studies import jsbsim_axes  # noqa: E402

DEG = math.pi / 180
AXES = ("pitch", "roll", "yaw")


@pytest.fixture(scope="module")
def c172():
    return jsbsim.Plant("c172p", axes=AXES), None


@pytest.fixture(scope="module")
def c172_models(c172):
    plant = c172[0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        models = jsbsim.identify_axes(plant)
    return plant, models


def test_a_plant_of_one_pitch_axis_gives_the_bits_of_the_pitch_plant():
    u = 2 * DEG * np.sin(np.arange(200) * 0.05)
    one, axes = jsbsim.Plant("c172p"), jsbsim.Plant("c172p", axes=("pitch",))
    assert isinstance(axes, jsbsim.AxesPlant) and type(one) is jsbsim.Plant
    a = np.array([[*one.step(x)[:1], one.y[1][0], one.delta] for x in u])
    b = np.array([[axes.step([x])[0][0], axes.y[1][0][0], axes.delta[0]] for x in u])
    assert np.array_equal(bits(a), bits(b))


def test_the_trim_holds_every_axis_and_each_surface_moves_its_own_axis_first(c172):
    plant, _ = c172
    p = plant.nominal()
    assert p.output_names == (("theta", "q"), ("phi", "p"), ("beta", "betadot"))
    for _ in range(100):
        y, ybar = p.step([0.0, 0.0, 0.0])
    assert max(abs(v) for v in y) < 1e-4, y
    # The left aileron trailing edge down rolls right (p > 0); JSBSim's positive rudder yaws the nose
    # left, which puts the wind on the right (β' > 0).
    for axis, i in (("roll", 1), ("yaw", 2)):
        q = plant.nominal()
        u = [0.0, 0.0, 0.0]
        u[i] = 2 * DEG
        for _ in range(10):
            y, ybar = q.step(u)
        moved = [abs(v) for v in (ybar[0][0], ybar[1][0], ybar[2][0])]
        assert moved[i] == max(moved), (axis, moved)
        assert q.delta[i] > 0 and all(q.delta[j] == 0.0 for j in range(3) if j != i)
        assert ybar[i][0] > 0, (axis, ybar)


def test_the_lateral_channels_are_read_from_the_xml():
    roll, yaw = jsbsim.airframe("c172p", axis="roll"), jsbsim.airframe("c172p", axis="yaw")
    assert (roll.cmd_prop, roll.trim_prop, roll.pos_prop) == (
        "fcs/aileron-cmd-norm", "fcs/roll-trim-cmd-norm", "fcs/left-aileron-pos-rad")
    assert roll.k_pos == pytest.approx(15 * 0.01745) and roll.k_neg == pytest.approx(20 * 0.01745)
    assert yaw.pos_prop == "fcs/rudder-pos-rad" and yaw.k_pos == pytest.approx(16 * 0.01745)


def test_register_and_unregister_an_axis():
    jsbsim.register("c172p", jsbsim.Airframe(k_pos=0.2, k_neg=0.3), axis="roll")
    try:
        af = jsbsim.airframe("c172p", axis="roll")
        assert (af.k_pos, af.cmd_prop, af.pos_prop) == (0.2, "fcs/aileron-cmd-norm", "fcs/left-aileron-pos-rad")
        assert jsbsim.airframe("c172p").k_pos != 0.2          # the pitch axis is untouched
    finally:
        jsbsim.unregister("c172p", axis="roll")
    assert jsbsim.airframe("c172p", axis="roll").k_pos == pytest.approx(15 * 0.01745)
    with pytest.raises(ValueError, match="axis: must be one of"):
        jsbsim.register("c172p", jsbsim.Airframe(k_pos=0.2, k_neg=0.3), axis="heave")


@pytest.mark.parametrize("kwargs, match", [
    ({"axes": ("pitch", "heave")}, r"axes\[1\]: must be one of"),
    ({"axes": ("roll", "roll")}, r"axes\[1\]: 'roll' appears twice"),
    ({"axes": ()}, r"axes: must be a sequence"),
    ({"axes": "roll"}, r"axes: must be a sequence"),
    ({"axes": AXES, "effectiveness": {"heave": 0.5}}, r"effectiveness\['heave'\]: not one of the plant's axes"),
    ({"axes": AXES, "tau": {"roll": -1.0}}, r"tau \(roll\): must be positive"),
    ({"axes": AXES, "delay": {"yaw": math.nan}}, r"delay \(yaw\): must be finite"),
])
def test_bad_axes_arguments_are_refused_naming_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        jsbsim.Plant("c172p", **kwargs)


def test_an_aircraft_without_a_readable_surface_is_refused_naming_the_channel():
    # The c172x's surfaces sit behind JSBSim actuators (no static map to invert): its pitch registered,
    # the roll channel is the first refused.
    jsbsim.register("c172x", jsbsim.Airframe(k_pos=0.4, k_neg=0.5))
    try:
        with pytest.raises(jsbsim.AirframeError, match=r"axes\[1\] \(roll\): c172x: .*register it: .*axis='roll'"):
            jsbsim.Plant("c172x", axes=AXES)
    finally:
        jsbsim.unregister("c172x")


def test_the_f16s_own_roll_and_yaw_loops_are_cancelled_so_its_surfaces_fly_the_actuators():
    # Its roll-rate and yaw PIDs act whatever fcs/fbw-override says; the built-in airframes' drive
    # cancels them but for their derivative terms, which at the actuator's 60°/s stay below 1e-3 rad.
    p = jsbsim.Plant("f16", axes=AXES, airspeed_kt=300.0, altitude_ft=10000.0)
    assert [s.source for s in p.surfaces] == ["AIRFRAMES", "AXIS_AIRFRAMES", "AXIS_AIRFRAMES"]
    worst, bank = np.zeros(3), 0.0
    for k in range(400):
        u = [1 * DEG if k >= 300 else 0.0, 3 * DEG if 50 <= k < 150 else 0.0,
             (2 * DEG if 150 <= k < 250 else -4 * DEG if k >= 250 else 0.0)]
        y, _ = p.step(u)
        worst = np.maximum(worst, np.abs(np.array(p.surface()) - np.array(p.delta)))
        bank = max(bank, abs(y[1]))
    assert np.all(worst < 1e-3), worst
    assert bank > 5 * DEG and p.fdm["fcs/yaw-load-pid"] != 0.0   # the loops had something to cancel


@pytest.mark.slow                  # a 3-2-1-1 on each lateral surface
def test_the_f16s_lateral_model_is_fitted_and_explains_the_fdm():
    p = jsbsim.Plant("f16", axes=("roll", "yaw"), airspeed_kt=300.0, altitude_ft=10000.0)
    roll, yaw = jsbsim.identify_axes(p)
    for m in (roll, yaw):
        assert m.fit["method"] == "fit" and min(m.fit["r2_beta"], m.fit["r2_p"], m.fit["r2_r"]) > 0.99, m.fit
    assert np.array_equal(roll.airframe.A, yaw.airframe.A)           # one fit of the lateral block
    assert roll.airframe.B[2, 0] > 0 and yaw.airframe.B[3, 0] < 0    # aileron rolls right, rudder yaws left


def test_bad_commands_are_refused_naming_the_channel(c172):
    p = c172[0].nominal()
    with pytest.raises(ValueError, match=r"u: must have one command per axis"):
        p.step([0.0, 0.0])
    with pytest.raises(ValueError, match=r"u\[2\] \(yaw\): must be finite"):
        p.step([0.0, 0.0, math.inf])
    with pytest.raises(ValueError, match=r"heave: must be one of"):
        jsbsim.axes_command(p, heave=jsbsim.steps([(1.0, 0.1)]))
    with pytest.raises(ValueError, match=r"a turn needs the roll axis"):
        jsbsim.coordinated_turn(jsbsim.Plant("c172p", axes=("pitch",)))


@pytest.mark.slow                  # JSBSim's linearisation and nine designs
def test_each_axis_gets_a_design_of_relative_degree_3_in_the_plants_order(c172_models):
    plant, models = c172_models
    designs = jsbsim.design(plant, model=models)
    assert [d.info["axis"] for d in designs] == list(AXES)
    assert all(d.r == 3 and d.dt == plant.dt and d.adaptation == "observer" for d in designs)
    # Another order: the same designs, reordered.
    swapped = jsbsim.Plant("c172p", axes=("yaw", "pitch"))
    again = jsbsim.design(swapped)
    assert [d.info["axis"] for d in again] == ["yaw", "pitch"]
    assert np.array_equal(bits(again[1].params["Phi_rm"]), bits(designs[0].params["Phi_rm"]))
    with pytest.raises(ValueError, match=r"model: must give one model per axis"):
        jsbsim.design(plant, model=models[:2])


@pytest.mark.slow                  # six designs and four 20 s flights on JSBSim
def test_the_coordinated_turn_of_the_recipes_law_is_no_worse_than_the_linear_design_and_better_degraded():
    # Claims, fixed before the first run: nominal, the recipe's default law tracks every channel's
    # hedged reference no worse than the linear design and lets no more sideslip through; with 40 %
    # less aileron, it tracks bank better.
    rows = jsbsim_axes.evaluate("c172p", 100.0, laws=("linear", "observer"),
                                cases={k: jsbsim_axes.CASES[k] for k in ("nominal", "aileron x 0.6")})
    got = {(r["case"], r["law"]): r for r in rows}
    assert all(r["finite"] for r in rows)
    lin, ada = got[("nominal", "linear")], got[("nominal", "observer")]
    for a in AXES:
        assert ada["rms_deg"][a] <= lin["rms_deg"][a], (a, ada["rms_deg"], lin["rms_deg"])
    assert ada["peak_beta_deg"] <= lin["peak_beta_deg"]
    deg_lin, deg_ada = got[("aileron x 0.6", "linear")], got[("aileron x 0.6", "observer")]
    assert deg_ada["rms_deg"]["roll"] < deg_lin["rms_deg"]["roll"]


@pytest.mark.slow                  # JSBSim's linearisation and three designs
def test_sim_run_flies_the_three_channels_with_a_channel_axis(c172_models):
    plant, models = c172_models
    designs = jsbsim.design(plant, model=models)
    out = sim.run(designs, plant=plant.nominal(), command=jsbsim.coordinated_turn(plant), duration=2.0)
    assert out["y"].shape == (200, 3) and out["delta"].shape == (200, 3) and len(out["ybar"]) == 3
    assert out["y_com"][-1, 1] == 30 * DEG and out["y_com"][-1, 0] == 0.0
    assert out["y"][-1, 1] > 5 * DEG               # banking right after the 1 s step


def test_identify_axes_refuses_an_unknown_method(c172):
    with pytest.raises(ValueError, match=r"^method: must be one of \('linearisation', 'fit'\)"):
        jsbsim.identify_axes(c172[0], "guess")


@pytest.mark.slow                  # the c310's fitted models, three designs, and a trim that fails
def test_a_case_the_aircraft_cannot_trim_in_is_a_row_that_says_so():
    # The c310's JSBSim linearisation does not return: the study fits it in every axis
    # (studies.jsbsim_axes.METHOD); with its c.g. 3 in aft it does not trim at 100 kt.
    rows = jsbsim_axes.evaluate("c310", 100.0, laws=("linear",), cases={"aft": {"cg_shift_in": 3.0}})
    assert [r["error"] for r in rows] == ["does not trim: udot doesn't appear to be trimmable"]
    assert "| c310 | turn | aft | linear | does not trim: udot" in jsbsim_axes.table(rows)


@pytest.mark.slow                  # four 20 s flights on JSBSim
def test_the_noise_sweep_tables_each_level_over_its_seeds():
    rows = jsbsim_axes.noise_sweep("c172p", levels=(1.0,), seeds=(1, 2))
    assert sorted((r["law"], r["seed"]) for r in rows) == [("linear", 1), ("linear", 2), ("observer", 1),
                                                           ("observer", 2)]
    a, b = (next(r for r in rows if (r["law"], r["seed"]) == ("linear", s)) for s in (1, 2))
    assert a["rms_deg"] != b["rms_deg"]                              # the seeds draw different noise
    line = jsbsim_axes.noise_table(rows).splitlines()[2]
    assert line.startswith("| c172p | ×1 | ") and line.count(" of 2") == 3
