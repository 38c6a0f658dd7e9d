"""aofc_rt.campaign: the compiled closed loop against sim.run, specs, Dask runs, resume, report."""
import json
import math
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

from conftest import bits  # noqa: E402

from aofc_rt import _core, campaign, r50, sim  # noqa: E402
from aofc_rt.campaign import cluster, engine, report, results  # noqa: E402
from aofc_rt.studies import _r50_loop  # noqa: E402
from aofc_rt.studies.r50 import cases as r50_cases  # noqa: E402
from aofc_rt.studies.r50 import loop, robustness, runner  # noqa: E402

# Short runs keep the file fast; every parameter group is dispersed.
SPEC = """
[campaign]
name = "test"
seed = 7
duration = 2.5
cases_per_task = 3

[[designs]]
name = "paper"
base = "paper"

[[designs]]
name = "tuned-no-hedge"
base = "tuned"
hedge = false

[plant.Md]
dist = "normal"
rel_std = 0.2

[plant.T_D]
dist = "uniform"
low = 0.0
high = 0.05

[plant.rate_limit]
dist = "normal"
rel_std = 0.1
low = 0.5

[sensors.theta_bias]
dist = "normal"
std = 0.002

[sensors.q_noise]
dist = "fixed"
value = 0.003

[command.amplitude_deg]
dist = "choice"
values = [4.0, 8.0, 12.0]

[command.t_on]
dist = "uniform"
low = 1.0
high = 1.2

[command.hold]
dist = "fixed"
value = 1.0
"""
N = 12


@pytest.fixture(scope="module")
def spec():
    return campaign.loads(SPEC, "test.toml")


@pytest.fixture(scope="module")
def serial(spec):
    """The reference rows: every case in this process, no Dask."""
    return engine.run_cases(spec, [spec.case(i) for i in range(N)])


def _same_rows(rows, table):
    """Every column of the Parquet rows equals the serial rows bit for bit (floats by their bits)."""
    assert table.num_rows == len(rows)
    assert table.column("case").to_pylist() == [r["case"] for r in rows]
    for name in table.column_names:
        got = table.column(name).to_pylist()
        want = [r[name] for r in rows]
        if isinstance(want[0], float):
            assert np.array_equal(bits(np.array(got)), bits(np.array(want))), name
        else:
            assert got == want, name


# ---- the compiled closed loop ----------------------------------------------------------------

def test_compiled_loop_is_sim_run_bit_for_bit(spec):
    """fly (C++ plant and loop) and sim.run (Python r50.Plant, Sensors) give the same bits in every
    column, for dispersed airframes, delays, noise, commands and both designs."""
    built = [engine.build(spec, spec.case(i)) for i in range(4)]
    assert all(b.error is None for b in built)
    assert len({b.plant.n_delay for b in built}) > 1 and built[0].noise is not None
    refs = [loop.simulate(b) for b in built]          # first: neither path changes a built case
    for b, out, ref in zip(built, loop.fly(built), refs):
        assert set(sim.KEYS + sim.OPTIONAL_KEYS) <= set(ref)
        for key in ref:
            assert np.array_equal(bits(out[key]), bits(ref[key])), key
        assert _nan_equal(engine.row(spec, b, out), engine.row(spec, b, ref))


def test_compiled_loop_with_a_filter_is_sim_run_bit_for_bit(spec):
    """A composite-law design (filter_order > 0) flies on the controllers with the filter: alone,
    and in a batch with a paper-law case (which then flies on them too), each case gives sim.run's
    bits, as the paper-only batches, on the controllers without it, do."""
    built = [engine.build(spec, spec.case(i)) for i in range(2)]
    comp = r50.paper_design(adaptation="composite")
    assert comp.dt == built[1].design.dt and float(comp.params["filter_order"]) > 0
    built[1].design = comp
    refs = [loop.simulate(b) for b in built]
    for batch in ([built[1]], built):
        for b, out in zip(batch, loop.fly(batch)):
            ref = refs[built.index(b)]
            for key in ref:
                assert np.array_equal(bits(out[key]), bits(ref[key])), key


def _nan_equal(a, b):
    return a.keys() == b.keys() and all(x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y))
                                        for x, y in zip(a.values(), b.values()))


def test_compiled_loop_without_sensors_is_the_paper_run():
    """A nominal case without sensors flies exactly the r50 study's run of the same case."""
    s = campaign.loads('[campaign]\nduration = 13.0\n[[designs]]\nname = "paper"\n', "nominal.toml")
    b = engine.build(s, s.case(0))
    assert b.noise is None
    out = loop.fly([b])[0]
    _, ref = r50_cases.simulate(r50_cases.Case("nominal"))
    for key in ref:
        assert np.array_equal(bits(out[key]), bits(ref[key])), key


def _inputs(n=10):
    d = r50.paper_design()
    p = r50.Plant(d.dt)
    plant = {k: np.array([v], dtype=float) for k, v in loop.plant_inputs(p).items()}
    inv = np.array([[d.info[k] for k in ("p", "Mq_hat", "Md_hat", "tau_hat")]])
    return d, plant, np.zeros((1, n)), inv


def test_fly_r50_refuses_bad_inputs():
    d, plant, y_com, inv = _inputs()
    assert _r50_loop.fly_r50([d], plant, y_com, inv)["y"].shape == (1, 10)
    with pytest.raises(ValueError, match="y_com"):
        _r50_loop.fly_r50([d], plant, np.zeros((2, 10)), inv)
    with pytest.raises(ValueError, match=r"plant\[Phi\]: wrong shape"):
        _r50_loop.fly_r50([d], {**plant, "Phi": np.zeros((1, 4, 5))}, y_com, inv)
    with pytest.raises(ValueError, match="missing key G1"):
        _r50_loop.fly_r50([d], {k: v for k, v in plant.items() if k != "G1"}, y_com, inv)
    with pytest.raises(TypeError, match=r"plant\[h\]"):
        _r50_loop.fly_r50([d], {**plant, "h": [0.0005]}, y_com, inv)
    with pytest.raises(ValueError, match="n_delay"):
        _r50_loop.fly_r50([d], {**plant, "n_delay": np.array([r50.MAX_DELAY_SUBSTEPS + 1.0])}, y_com, inv)
    with pytest.raises(ValueError, match="substeps"):
        _r50_loop.fly_r50([d], {**plant, "substeps": np.array([0.5])}, y_com, inv)
    with pytest.raises(ValueError, match="noise and bias"):
        _r50_loop.fly_r50([d], plant, y_com, inv, np.zeros((1, 10, 2)))
    with pytest.raises(ValueError, match="noise"):
        _r50_loop.fly_r50([d], plant, y_com, inv, np.zeros((1, 9, 2)), np.zeros((1, 2)))
    with pytest.raises(TypeError, match="Design"):
        _r50_loop.fly_r50([object()], plant, y_com, inv)
    with pytest.raises(ValueError, match="at least one"):
        _r50_loop.fly_r50([], plant, y_com, inv)
    with pytest.raises(ValueError, match="inversion"):
        _r50_loop.fly_r50([d], plant, y_com, inv[:, :3])


# ---- specs -------------------------------------------------------------------------------------

@pytest.mark.parametrize("text, message", [
    ('[plant.Mdd]\ndist = "normal"\nstd = 1\n', r"bad\.toml: \[plant\.Mdd\] unknown parameter; known in \[plant\]: Xu"),
    ('[plant.Md]\ndist = "normal"\nstd = -1\n', r"bad\.toml: \[plant\.Md\] std: must be >= 0, got -1$"),
    ('[plant.Md]\ndist = "gauss"\nstd = 1\n', r"bad\.toml: \[plant\.Md\] dist: unknown distribution 'gauss'"),
    ('[plant.Md]\ndist = "uniform"\nlow = 1\nhigh = 0\n', r"\[plant\.Md\] low: must be <= high"),
    ('[plant.tau]\ndist = "normal"\nrel_std = 0.1\n', r"\[plant\.tau\] tau must stay > 0"),
    ('[plant.Md]\ndist = "normal"\nsdt = 1\n', r"\[plant\.Md\] sdt: not an argument of normal"),
    ('[campaign]\nseeds = 1\n', r"\[campaign\] seeds: unknown key"),
    ('[[designs]]\nname = "a"\nbase = "fancy"\n', r"\[designs\.0\] base: must be one of paper, tuned"),
    ('[wind.gust]\ndist = "fixed"\nvalue = 1\n', r"bad\.toml: \[wind\] unknown table"),
    ('[plant.Md]\ndist = "fixed"\n', r"\[plant\.Md\] value: missing"),
    ("[plant.Md\n", r"bad\.toml: not valid TOML"),
    ('[command.hold]\ndist = "fixed"\nvalue = 0.5\n', r"\[command\.hold\] hold must stay >= 1 s"),
    ('[campaign]\nduration = 3.0\n', r"\[campaign\] duration: must cover t_on \+ hold"),
])
def test_malformed_spec_refused_with_file_key_reason(text, message):
    with pytest.raises(campaign.SpecError, match=message):
        campaign.loads(text, "bad.toml")


def test_malformed_spec_refused_before_anything_runs(tmp_path):
    """The CLI refuses the spec with file, key and reason, exit 2, and writes nothing."""
    path = tmp_path / "r50.toml"
    path.write_text('[plant.Md]\ndist = "normal"\nstd = -1\n')
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "aofc_rt.campaign", "run", str(path), "--cases", "10", "--out", str(out)],
                       capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 2
    assert "r50.toml: [plant.Md] std: must be >= 0, got -1" in p.stderr
    assert not out.exists()


def test_case_seeds_are_per_case_and_per_parameter(spec):
    """Case i is the same whatever else is asked; a parameter's draw does not depend on the others."""
    assert spec.case(5) == spec.case(5)
    assert spec.case(4)["plant.Md"] == spec.case(5)["plant.Md"]      # one sample, two designs
    assert spec.case(4)["plant.Md"] != spec.case(6)["plant.Md"]
    alone = campaign.loads('[campaign]\nseed = 7\n[[designs]]\nname = "a"\n[[designs]]\nname = "b"\n'
                           '[plant.Md]\ndist = "normal"\nrel_std = 0.2\n', "x.toml")
    assert all(alone.case(i)["plant.Md"] == spec.case(i)["plant.Md"] for i in range(6))
    assert spec.case(3)["command.amplitude_deg"] in (4.0, 8.0, 12.0)
    assert spec.case(3)["plant.rate_limit"] >= 0.5


# ---- Dask -------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def local2():
    from distributed import LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as c:
        yield c


@pytest.mark.slow                  # starts Dask clusters
def test_serial_and_cluster_with_1_and_2_workers_bit_identical(spec, serial, tmp_path, local2, capsys):
    out1, out2 = tmp_path / "w1", tmp_path / "w2"
    cluster.run(spec, N, out1, workers=1, progress=False)
    cluster.run(spec, N, out2, scheduler=local2.scheduler_address, progress=False)
    assert "dashboard" in capsys.readouterr().err
    assert len(results.done(out2)) == math.ceil(N / spec.cases_per_task)
    for out in (out1, out2):
        _same_rows(serial, results.read(out))
    assert {r["state"] for r in serial} - {"stable"}, "the cases should not all be alike"


@pytest.mark.slow                  # starts Dask clusters
def test_resume_writes_no_duplicate(spec, serial, tmp_path, local2):
    out = tmp_path / "res"

    class Crash(Exception):
        pass

    def crash(a, b):
        if len(results.done(out)) == 2:
            raise Crash
    with pytest.raises(Crash):
        cluster.run(spec, N, out, scheduler=local2.scheduler_address, progress=False, on_part=crash)
    before = {p.name: p.stat().st_mtime_ns for p in (out / "parts").iterdir()}
    assert len(before) == 2
    (out / "parts" / ".tmp-000000009-000000012-1.parquet").write_bytes(b"half a part")   # a crash mid-write
    res = cluster.run(spec, N, out, scheduler=local2.scheduler_address, progress=False)
    assert res["ran"] == N - 6
    after = {p.name: p.stat().st_mtime_ns for p in (out / "parts").iterdir()}
    assert all(after[k] == v for k, v in before.items())                          # not written again
    table = results.read(out)
    assert sorted(table.column("case").to_pylist()) == list(range(N))               # none lost or twice
    _same_rows(serial, table)
    assert cluster.run(spec, N, out, scheduler=local2.scheduler_address, progress=False)["ran"] == 0
    with pytest.raises(campaign.SpecError, match="another spec"):
        cluster.run(campaign.loads(SPEC.replace("seed = 7", "seed = 8"), "t.toml"), N, out,
                    scheduler=local2.scheduler_address)


@pytest.mark.slow                  # starts Dask clusters
def test_killed_worker_loses_no_case(spec, serial, tmp_path):
    """A worker of a cluster started here killed by its pid mid-run: every case once, same bits."""
    from distributed import LocalCluster
    out = tmp_path / "kill"
    killed = []
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as lc:
        def pids():
            return {w.pid for w in lc.workers.values()} - {None}
        first = pids()
        assert len(first) == 2

        def kill(a, b):
            if not killed:           # after the first task: the other tasks are queued or running
                killed.append(min(first))
                os.kill(killed[0], signal.SIGKILL)
        res = cluster.run(spec, N, out, scheduler=lc.scheduler_address, cases_per_task=1, progress=False,
                          on_part=kill)
        deadline = time.monotonic() + 30
        while len(pids()) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        assert killed and killed[0] not in pids() and len(pids()) == 2     # the nanny started a new one
    assert res["ran"] == N
    table = results.read(out)
    assert sorted(table.column("case").to_pylist()) == list(range(N))
    _same_rows(serial, table)


# ---- report and re-run ------------------------------------------------------------------------

def test_report_and_rerun(spec, serial, tmp_path):
    import scipy.stats
    out = tmp_path / "rep"
    results.prepare(out, spec)
    for a in range(0, N, 4):
        results.write_part(out, a, a + 4, serial[a:a + 4])
    s = report.summarise(out)
    for name, e in s["designs"].items():
        rows = [r for r in serial if r["design"] == name]
        k = sum(r["state"] == "oscillating" for r in rows)
        ci = scipy.stats.binomtest(k, len(rows)).proportion_ci()
        assert e["failures"]["oscillating"] == {"count": k, "p": k / len(rows), "low": ci.low, "high": ci.high}
        assert {d["parameter"] for d in e["drivers"]} == set(spec.dispersed)
        w = e["worst"][0]
        assert w["rerun"] == f"python -m aofc_rt.campaign rerun {out} --case {w['case']}"
    folder = report.write(out)
    text = (folder / "report.md").read_text()
    assert "Clopper-Pearson" in text
    drawn = re.search(r"!\[metric distributions: (.*)\]\(metrics\.png\)", text).group(1).split(", ")
    assert {"rms_e_hedged_away_deg", "max_residual_p2p_deg", "limits_either"} <= set(drawn)
    assert (folder / "metrics.png").stat().st_size > 0
    case = s["designs"]["paper"]["worst"][0]["case"]
    assert campaign.main(["rerun", str(out), "--case", str(case)]) == 0
    again = json.loads((out / f"case-{case}" / "case.json").read_text())
    want = serial[case]
    assert again["state"] == want["state"] and again["max_residual_p2p_deg"] == want["max_residual_p2p_deg"]
    assert (out / f"case-{case}" / "case.png").stat().st_size > 0


# ---- the robustness maps as a campaign --------------------------------------------------------

def test_robustness_maps_campaign_same_numbers_as_per_case_runs():
    """run_maps (the compiled campaign path) gives every cell as the per-case sim.run path does."""
    grid = {"md": (0.45, 0.7), "mq": (2.0,), "td": (0.0, 0.05)}
    maps = robustness.run_maps(("paper",), jobs=1, **grid)
    cases, keys = robustness.map_cases(("paper",), **grid)
    per_case = [res for res, _ in runner.run_cases(cases, jobs=1)]
    assert {maps["grid"]["paper"][f"{a:g},{b:g}"]["state"] for a in grid["md"] for b in grid["mq"]} >= {"infeasible"}
    for (kind, d, a, b), res in zip(keys, per_case):
        cell = maps["grid"][d][f"{a:g},{b:g}"] if kind == "grid" else maps["td"][d][f"{a:g}"]
        assert cell == robustness._cell(res)


def test_command_samples_are_the_command_at_each_sample():
    """The campaign's vectorised command is sim.run's command(k dt), bit for bit."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        cmd = r50.paper_command(rng.uniform(0.0, 0.3), rng.uniform(0.5, 2.0), rng.uniform(0.2, 3.0))
        dt = 1.0 / rng.choice([100.0, 200.0, 333.0])
        t = np.arange(3000) * dt
        assert np.array_equal(bits(cmd.samples(t)), bits([cmd(k * dt) for k in range(3000)]))


def test_binding_names_the_shape_of_arrays_of_any_dimension():
    """Arrays of 3 or 4 dimensions where fewer are expected: ValueError with their whole shape (a
    shape of the binding holds two dimensions; reading a third was out of bounds, seen under ASan)."""
    d, plant, y_com, inv = _inputs()
    with pytest.raises(ValueError, match=r"noise: has shape \(1, 10, 2, 1\), expected \(1, 10, 2\)"):
        _r50_loop.fly_r50([d], plant, y_com, inv, np.zeros((1, 10, 2, 1)), np.zeros((1, 2)))
    with pytest.raises(ValueError, match=r"y_com: has shape \(1, 10, 1\)"):
        _r50_loop.fly_r50([d], plant, np.zeros((1, 10, 1)), inv)
    c = _core.Controller(d)
    with pytest.raises(ValueError, match=r"ybar: has shape \(4, 1, 1\), expected \(4, 1\)"):
        c.step_many(np.zeros(4), np.zeros(4), np.zeros((4, 1, 1)))
    with pytest.raises(ValueError, match=r"got shape \(1, 1, 1\)"):
        c.step(0.0, 0.0, np.zeros((1, 1, 1)))
    st = c.state()
    with pytest.raises(ValueError, match=r"W: has shape \(6, 1, 1\)"):
        c.set_state({**st, "W": np.zeros((6, 1, 1))})


def test_fly_r50_in_many_threads_bit_identical_to_serial(spec):
    """Batches in four threads at once (the loop runs without the GIL) give the serial bits."""
    import threading
    built = [engine.build(spec, spec.case(i)) for i in range(8)]
    serial = [loop.fly(built[i:i + 2]) for i in range(0, 8, 2)]
    results = [None] * 4

    def work(k):
        results[k] = loop.fly(built[2 * k:2 * k + 2])
    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for want, got in zip(serial, results):
        for a, b in zip(want, got):
            assert all(np.array_equal(bits(a[key]), bits(b[key])) for key in a)


def test_a_worker_of_another_version_refuses(spec):
    with pytest.raises(RuntimeError, match="the client 0.0.0"):
        engine.run_task(spec.text, spec.source, 0, 1, "0.0.0")
    import aofc_rt
    rows = engine.run_task(spec.text, spec.source, 0, 2, aofc_rt.__version__)
    assert all(_nan_equal(a, b) for a, b in zip(rows, engine.run_cases(spec, [spec.case(0), spec.case(1)])))
