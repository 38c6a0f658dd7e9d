"""Campaign scenarios: the protocol, the built-in linear, jsbsim and jsbsim_axes scenarios, a user's own by
module:object."""
import json
import math
import pathlib

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

from conftest import bits  # noqa: E402

from aofc_rt import campaign, sim  # noqa: E402
from aofc_rt.campaign import cluster, engine, report, results  # noqa: E402
from aofc_rt.campaign import spec as cspec  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]

# The short-period model of examples/02 behind its servo; short runs, every kind of parameter dispersed.
LINEAR = """
scenario = "linear"

[campaign]
seed = 11
duration = 6.0
cases_per_task = 4

[model]
A = [[-1.2, 1.0, 0.0], [-6.0, -1.8, 0.0], [0.0, 1.0, 0.0]]
B = [0.0, -9.0, 0.0]
C = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]
outputs = ["theta", "q"]

[actuator]
tau = 0.05
delay = 0.01
rate = 1.0472
pos_min = -0.4363
pos_max = 0.3491

[step]
amplitude = 0.0873
t_on = 1.0
hold = 2.0

[[designs]]
name = "adaptive"

[[designs]]
name = "paper"
adaptation = "paper"

[[designs]]
name = "linear"
adaptive = false

[plant.effectiveness]
dist = "uniform"
low = 0.5
high = 1.1

[plant.A_1_0]
dist = "normal"
rel_std = 0.2

[plant.B_1]
dist = "uniform"
rel = 0.3

[plant.tau]
dist = "uniform"
rel = 0.3

[plant.delay]
dist = "choice"
values = [0.0, 0.01, 0.03]

[plant.rate]
dist = "uniform"
low = 0.3
high = 1.2

[sensors.theta_noise]
dist = "uniform"
low = 0.0
high = 0.0035

[sensors.q_bias]
dist = "normal"
std = 0.002

[command.amplitude]
dist = "choice"
values = [0.05, 0.2, -0.1]
"""
N = 12


@pytest.fixture(scope="module")
def spec():
    return campaign.loads(LINEAR, "linear.toml")


@pytest.fixture(scope="module")
def serial(spec):
    return engine.run_cases(spec, [spec.case(i) for i in range(N)])


def _same_rows(rows, table):
    assert table.column("case").to_pylist() == [r["case"] for r in rows]
    for name in table.column_names:
        got, want = table.column(name).to_pylist(), [r[name] for r in rows]
        if isinstance(want[0], float):
            assert np.array_equal(bits(np.array(got)), bits(np.array(want))), name
        else:
            assert got == want, name


# ---- the scenario key ---------------------------------------------------------------------------

@pytest.mark.parametrize("name, message", [
    ("nope", "unknown scenario 'nope'; built in: r50, linear, jsbsim, jsbsim_axes, or give 'module:object'"),
    ("no_such_module_here:X", "module 'no_such_module_here' does not import"),
    ("aofc_rt.campaign.scenario:Nothing", "module 'aofc_rt.campaign.scenario' has no 'Nothing'"),
    ("aofc_rt.campaign.scenario:STATES", "lacks parameters, design_keys, tables, metrics, worst, defaults, configure"),
    ("aofc_rt.campaign.scenario:Parameter", "a class must be made without arguments"),
])
def test_a_scenario_is_a_built_in_name_or_module_object(name, message):
    with pytest.raises(campaign.SpecError) as exc:
        campaign.loads(f'scenario = "{name}"\n', "s.toml")
    assert str(exc.value).startswith("s.toml: scenario: ") and message in str(exc.value)


def test_the_default_scenario_is_r50_with_its_parameters():
    s = campaign.loads("", "d.toml")
    assert s.scenario_name == "r50" and s.parameters == cspec.PARAMETERS and s.nominal == cspec.NOMINAL


# ---- linear: the spec ---------------------------------------------------------------------------

def test_linear_parameters_are_listed_in_the_documented_order(spec):
    mat = [f"plant.A_{i}_{j}" for i in range(3) for j in range(3)] + [f"plant.B_{i}" for i in range(3)] + \
        [f"plant.C_{i}_{j}" for i in range(2) for j in range(3)]
    assert spec.parameters == ("plant.effectiveness", "plant.tau", "plant.delay", "plant.rate", "plant.pos_min",
                               "plant.pos_max", *mat, "sensors.theta_noise", "sensors.theta_bias",
                               "sensors.q_noise", "sensors.q_bias", "command.amplitude", "command.t_on",
                               "command.hold")
    nom = spec.nominal
    assert (nom["plant.A_1_0"], nom["plant.B_1"], nom["plant.C_0_2"], nom["plant.tau"], nom["command.hold"]) == \
        (-6.0, -9.0, 1.0, 0.05, 2.0)


def test_linear_case_draws_each_parameter_from_its_own_seed(spec):
    k = spec.parameters.index("plant.A_1_0")
    for j in range(3):
        c = spec.case(3 * j + 1)
        rng = np.random.default_rng(np.random.SeedSequence(11, spawn_key=(j, k)))
        assert c["plant.A_1_0"] == -6.0 + 0.2 * 6.0 * float(rng.standard_normal())
        assert c["sample"] == j and c["design"] == "paper" and c["adaptation"] == "paper"
        assert c["plant.A_0_0"] == -1.2                   # not dispersed: nominal


def test_a_linear_case_flies_its_dispersed_numbers(spec):
    c = spec.case(4)
    b = engine.build(spec, c)
    p = b.plant
    assert b.error is None and isinstance(p, sim.LinearPlant)
    assert p.A[1, 0] == c["plant.A_1_0"] and p.B[1] == c["plant.B_1"] * c["plant.effectiveness"]
    assert (p.actuator.tau, p.actuator.delay, p.actuator.rate) == (c["plant.tau"], c["plant.delay"], c["plant.rate"])
    assert p.noise == (c["sensors.theta_noise"], 0.0) and p.bias == (0.0, c["sensors.q_bias"])
    assert b.design.info["model"].A[1, 0] == -6.0            # the design: the nominal model's
    assert b.command(1.5) == c["command.amplitude"] and b.duration == 6.0


@pytest.mark.parametrize("edit, message", [
    (("[model]\n", "[modl]\n"), "[modl] unknown table; known for scenario 'linear': actuator, campaign, command, "
                                "designs, model, plant, sensors, step"),
    (("B = [0.0, -9.0, 0.0]", "B = [0.0, -9.0]"), "[model] A, B, C: must be (n, n), (n, 1), (m, n)"),
    (("outputs = [", "D = [[0.0], [1.0]]\noutputs = ["), "[model] D: must be zero"),
    (('outputs = ["theta", "q"]', 'outputs = ["theta"]'), "[model] outputs: must be 2 distinct names"),
    (("A = [[-1.2, 1.0, 0.0]", "A = [[-1.2, nan, 0.0]"), "[model] A: must be an array of rows of finite numbers"),
    (("tau = 0.05", "tau = 0.0"), "[actuator] tau: must be positive and finite, got 0.0"),
    (("pos_min = -0.4363", "pos_min = 0.1"), "[actuator] pos_min: travel must contain trim"),
    (("tau = 0.05", "lag = 0.05"), "[actuator] lag: unknown key; known: tau, delay, rate, pos_min, pos_max"),
    (("hold = 2.0", "width = 2.0"), "[step] width: unknown key; known: amplitude, t_on, hold"),
    (("[plant.A_1_0]", "[plant.A_3_0]"), "[plant.A_3_0] unknown parameter; known in [plant]: effectiveness, tau,"),
    (("[sensors.q_bias]", "[sensors.alpha_bias]"), "known in [sensors]: theta_noise, theta_bias, q_noise, q_bias"),
    (('adaptation = "paper"', 'adaptation = "magic"'), "[designs.1] adaptation: "),
    (('adaptation = "paper"', 'base = "paper"'), "[designs.1] base: unknown key; known: name, adaptive, hedge, "
                                                 "adaptation, bandwidth, amplitude"),
    (("[plant.tau]\ndist = \"uniform\"\nrel = 0.3", "[plant.tau]\ndist = \"normal\"\nrel_std = 0.3"),
     "[plant.tau] tau must stay > 0: the distribution reaches -inf (give low > 0)"),
    (("duration = 6.0", "duration = 2.5"), "[campaign] duration: must cover t_on + hold"),
])
def test_a_malformed_linear_spec_is_refused_naming_the_table_and_key(edit, message):
    old, new = edit
    assert old in LINEAR
    with pytest.raises(campaign.SpecError) as exc:
        campaign.loads(LINEAR.replace(old, new, 1), "l.toml")
    assert message in str(exc.value), str(exc.value)


def test_linear_needs_its_model_and_actuator():
    with pytest.raises(campaign.SpecError, match=r"\[model\] missing: the linear scenario needs"):
        campaign.loads('scenario = "linear"\n', "l.toml")


# ---- linear: the compiled loop and the rows -----------------------------------------------------

def test_linear_compiled_cases_give_sim_runs_rows_and_bits(spec, serial):
    """The batch (compiled linear loop) and each case alone through sim.run: the same outputs, the same rows."""
    cases = [spec.case(i) for i in range(N)]
    rows, outs = engine.run_cases(spec, cases, keep=True)
    for c, r, o, want in zip(cases, rows, outs, serial):
        b = engine.build(spec, c)
        ref = engine.simulate(spec, b)
        for key in (*sim.KEYS, "delta", "y_true"):
            assert np.array_equal(bits(o[key]), bits(ref[key])), key
        assert r.keys() == want.keys()
        assert all(x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y))
                   for x, y in zip(r.values(), want.values()))
        assert r == engine.row(spec, b, ref) or r["state"] == "diverged"
    assert {r["state"] for r in serial} <= {"stable", "oscillating", "diverged"}
    assert len({r["rms_e_away"] for r in serial}) == N, "each case its own numbers"


def test_linear_tracking_is_judged_on_the_true_output(spec, serial):
    """rms_e is RMS(y_rm − y_true): the sensor's noise and bias are not tracking error."""
    c = next(spec.case(i) for i in range(N) if spec.case(i)["sensors.q_bias"] != 0.0)
    b = engine.build(spec, c)
    out = engine.simulate(spec, b)
    assert not np.array_equal(out["y"], out["y_true"])
    row = engine.row(spec, b, out)
    want = float(np.sqrt(np.mean((out["y_rm"] - out["y_true"]) ** 2)))
    assert row["rms_e"] == want


def test_a_case_the_scenario_cannot_build_is_infeasible(spec):
    s = campaign.loads(LINEAR.replace('values = [0.05, 0.2, -0.1]', 'values = [0.0]'), "z.toml")
    r = engine.run_cases(s, [s.case(0)])[0]
    assert r["state"] == "infeasible" and r["error"] == "command.amplitude: gives no step, got 0.0"
    assert math.isnan(r["rms_e"])


# ---- linear: Dask, resume, a worker's death, report and rerun ------------------------------------

@pytest.mark.slow                  # starts a Dask cluster
def test_linear_campaign_on_dask_resumes_and_survives_a_killed_worker(spec, serial, tmp_path):
    import os
    import signal

    from distributed import LocalCluster
    out = tmp_path / "lin"

    class Crash(Exception):
        pass

    def crash(a, b):
        if len(results.done(out)) == 1:
            raise Crash
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as lc:
        with pytest.raises(Crash):
            cluster.run(spec, N, out, scheduler=lc.scheduler_address, progress=False, on_part=crash)
        killed = []

        def kill(a, b):
            if not killed:
                killed.append(min(w.pid for w in lc.workers.values() if w.pid))
                os.kill(killed[0], signal.SIGKILL)
        res = cluster.run(spec, N, out, scheduler=lc.scheduler_address, cases_per_task=1, progress=False,
                          on_part=kill)
    assert killed and res["ran"] == N - 4
    table = results.read(out)
    assert sorted(table.column("case").to_pylist()) == list(range(N))
    _same_rows(serial, table)


def test_linear_report_and_rerun(spec, serial, tmp_path, capsys):
    out = tmp_path / "rep"
    results.prepare(out, spec)
    for a in range(0, N, 4):
        results.write_part(out, a, a + 4, serial[a:a + 4])
    s = report.summarise(out)
    assert s["scenario"] == "linear" and s["worst_by"] == "max_residual_p2p"
    for name, e in s["designs"].items():
        rows = [r for r in serial if r["design"] == name]
        worst = max(rows, key=lambda r: (r["state"] == "diverged", r["max_residual_p2p"]))
        assert e["worst"][0]["case"] == worst["case"]
        assert e["metrics"]["hold_rate_rms"]["n"] == sum(math.isfinite(r["hold_rate_rms"]) for r in rows)
    text = (report.write(out) / "report.md").read_text()
    assert "scenario linear" in text and "| plant.A_1_0 | -6 |" in text
    case = s["designs"]["adaptive"]["worst"][0]["case"]
    assert campaign.main(["rerun", str(out), "--case", str(case)]) == 0
    again = json.loads((out / f"case-{case}" / "case.json").read_text())
    assert again["max_residual_p2p"] == serial[case]["max_residual_p2p"] and again["state"] == serial[case]["state"]
    assert (out / f"case-{case}" / "case.png").stat().st_size > 0


def test_example_linear_spec_loads_and_flies():
    s = campaign.load(ROOT / "examples" / "campaigns" / "linear.toml")
    assert s.scenario_name == "linear" and [d.name for d in s.designs] == ["adaptive", "linear"]
    rows = engine.run_cases(s, [s.case(i) for i in range(2)])
    assert [r["state"] for r in rows] == ["stable", "stable"] and rows[0]["error"] == ""


# ---- a user's scenario, by module:object ---------------------------------------------------------

def test_a_users_scenario_runs_from_its_own_module(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "examples" / "campaigns"))
    s = campaign.load(ROOT / "examples" / "campaigns" / "pendulum.toml")
    assert s.scenario_name == "pendulum:Pendulum" and "plant.length" in s.parameters
    res = cluster.run(s, 4, tmp_path / "p", progress=False, in_process=True)
    assert res["ran"] == 4
    table = results.read(tmp_path / "p")
    assert table.column("state").to_pylist() == ["stable"] * 4
    lengths = table.column("plant.length").to_pylist()
    assert lengths[0] == lengths[1] != lengths[2] == lengths[3]        # a sample flown by both designs
    assert "scenario pendulum:Pendulum" in (report.write(tmp_path / "p", figures=False) / "report.md").read_text()


def test_a_scores_state_and_metrics_are_checked(monkeypatch):
    """A user's score that names a state or a metric the scenario does not declare is refused, named."""
    import sys
    import types

    from aofc_rt.campaign.scenarios.linear import Linear

    class Bad(Linear):
        def score(self, out):
            return {"state": self.settings["bad_state"], "rms_e": 0.0, **self.settings["extra"]}

        def configure(self, tables, settings):
            good = Linear.configure(self, tables, settings)
            bad = Bad(good.A, good.B, good.C, good.outputs, good.actuator, good.step, good.settings)
            bad.settings.update(self.settings)
            return bad
    mod = types.ModuleType("user_scenarios_for_test")
    monkeypatch.setitem(sys.modules, mod.__name__, mod)
    text = LINEAR.replace('scenario = "linear"', f'scenario = "{mod.__name__}:BAD"')
    for state, extra, message in (("great", {}, "score gave state 'great', not one of stable, oscillating"),
                                  ("stable", {"speed": 1.0}, "score gave 'speed', not one of its metrics")):
        mod.BAD = Bad(settings={"bad_state": state, "extra": extra})
        s = campaign.loads(text, "u.toml")
        with pytest.raises(ValueError, match=message):
            engine.run_cases(s, [s.case(0)])


# ---- jsbsim --------------------------------------------------------------------------------------

JSB = """
scenario = "jsbsim"
[campaign]
duration = 7.0
[jsbsim]
aircraft = "c172p"
[step]
t_on = 1.0
hold = 3.0
[[designs]]
name = "adaptive"
[plant.effectiveness]
dist = "fixed"
value = 0.6
[sensors.q_noise]
dist = "fixed"
value = 0.0035
"""


def test_jsbsim_scenario_flies_a_dispersed_aircraft_through_sim_run():
    pytest.importorskip("jsbsim")
    from aofc_rt import jsbsim
    s = campaign.loads(JSB, "j.toml")
    b = engine.build(s, s.case(0))
    assert isinstance(b.plant, sim.Sensors) and b.plant.plant.effectiveness == 0.6
    row = engine.run_cases(s, [s.case(0)])[0]
    assert row["state"] == "stable" and row["rms_e_away"] < 0.2 * 2 * math.pi / 180
    ref = engine.simulate(s, engine.build(s, s.case(0)))          # sim.run on a new plant: the same row
    assert engine.row(s, engine.build(s, s.case(0)), ref)["rms_e_away"] == row["rms_e_away"]
    assert b.design.info["actuator"] == jsbsim.actuator(jsbsim.Plant("c172p"))    # designed for the nominal


def test_jsbsim_scenario_refuses_what_the_adapter_cannot_fly():
    pytest.importorskip("jsbsim")
    with pytest.raises(campaign.SpecError, match=r"\[jsbsim\] aircraft: .*no_such_plane"):
        campaign.loads(JSB.replace('"c172p"', '"no_such_plane"'), "j.toml")
    with pytest.raises(campaign.SpecError, match=r"\[designs.0\] .*trim"):
        campaign.loads(JSB.replace('aircraft = "c172p"', 'aircraft = "pc7"\nairspeed_kt = 150.0'), "j.toml")


# ---- jsbsim_axes ---------------------------------------------------------------------------------

AXES_SPEC = """
scenario = "jsbsim_axes"
[campaign]
duration = 20.0
[jsbsim]
aircraft = "c172p"
[turn]
bank = 0.35
[[designs]]
name = "adaptive"
[[designs]]
name = "linear"
adaptive = false
[plant.effectiveness_roll]
dist = "uniform"
low = 0.5
high = 1.0
[plant.cg_shift_in]
dist = "uniform"
low = -2.0
high = 2.0
"""


def test_jsbsim_axes_parameters_per_surface_in_the_documented_order():
    from aofc_rt.campaign import scenario
    s = scenario.resolve("jsbsim_axes")            # unconfigured: the parameters and their nominal values
    names = list(s.parameters)
    assert names[:9] == [f"plant.{k}_{a}" for a in ("pitch", "roll", "yaw") for k in ("effectiveness", "tau", "rate")]
    assert names[9:] == ["plant.delay_factor", "plant.cg_shift_in", "command.bank", "command.pitch"]
    assert s.parameters["command.bank"].nominal == 30 * math.pi / 180
    assert s.parameters["plant.tau_roll"].low == 0.0 and s.parameters["plant.tau_roll"].strict


@pytest.mark.slow                  # 20 s three-axis JSBSim flights
def test_jsbsim_axes_cases_fly_three_channels_and_give_the_same_row_again():
    pytest.importorskip("jsbsim")
    s = campaign.loads(AXES_SPEC, "a.toml")
    b = engine.build(s, s.case(0))
    assert [d.info["axis"] for d in b.design] == ["pitch", "roll", "yaw"]
    assert b.plant.surfaces[1].effectiveness == s.case(0)["plant.effectiveness_roll"]
    assert b.y_com.shape == (b.n, 3) and b.y_com[-1500, 1] == 0.35
    rows = engine.run_cases(s, [s.case(0), s.case(1)])
    assert [r["state"] for r in rows] == ["stable", "stable"]
    assert all(math.isfinite(rows[0][m]) for m in s.scenario.metrics)
    # The same case again (a new plant, sim.run): the same bits in every metric.
    again = engine.row(s, engine.build(s, s.case(0)), engine.simulate(s, engine.build(s, s.case(0))))
    assert all(bits(np.float64(again[m])) == bits(np.float64(rows[0][m])) for m in s.scenario.metrics)
    assert rows[0]["peak_beta"] < 0.5 * math.pi / 180


@pytest.mark.parametrize("edit, message", [
    (('"c172p"', '"T38"'), r"\[jsbsim\] aircraft: pitch: .*T38"),
    (("adaptive = false", 'adaptive = false\nmodel = "guess"'), r"\[designs\.1\] method: must be one of"),
    (("bank = 0.35", "bank = 0.35\nyaw = 1.0"), r"\[turn\] yaw: unknown key; known: bank, pitch"),
    (("duration = 20.0", "duration = 12.0"), r"duration: must cover the turn, 20 s"),
])
def test_a_malformed_jsbsim_axes_spec_is_refused_naming_the_table_and_key(edit, message):
    pytest.importorskip("jsbsim")
    with pytest.raises(campaign.SpecError, match=message):
        campaign.loads(AXES_SPEC.replace(*edit), "a.toml")


@pytest.mark.slow                  # 20 s three-axis JSBSim flights
def test_jsbsim_axes_rerun_draws_a_figure_per_channel(tmp_path):
    pytest.importorskip("jsbsim")
    s = campaign.loads(AXES_SPEC, "a.toml")
    out = tmp_path / "axes"
    results.prepare(out, s)
    rows = engine.run_cases(s, [s.case(i) for i in range(2)])
    results.write_part(out, 0, 2, rows)
    assert campaign.main(["rerun", str(out), "--case", "1"]) == 0
    again = json.loads((out / "case-1" / "case.json").read_text())
    assert again["rms_e_away_roll"] == rows[1]["rms_e_away_roll"]
    assert all((out / "case-1" / f"case-ch{i}.png").stat().st_size > 0 for i in range(3))
    assert "scenario jsbsim_axes" in (report.write(out) / "report.md").read_text()


def test_example_jsbsim_axes_spec_loads():
    pytest.importorskip("jsbsim")
    s = campaign.load(ROOT / "examples" / "campaigns" / "jsbsim_axes.toml")
    assert s.scenario_name == "jsbsim_axes" and [d.name for d in s.designs] == ["adaptive", "linear"]
