"""aofc_rt.spec.UNITS covers every column sim.run returns and every telemetry field, read from the
real outputs (the R-50 paper design on its plant, a design.for_plant design on a LinearPlant, the
controller's telemetry, the C API's telemetry struct, the telemetry frame), not from a list."""
import re

import numpy as np
import pytest
import scipy.signal

from aofc_rt import Controller, c_api, r50, sim, spec, telemetry
from aofc_rt.design import Actuator, for_plant

MODEL = scipy.signal.StateSpace([[-1.2, 1.0, 0.0], [-6.0, -1.8, 0.0], [0.0, 1.0, 0.0]],
                                [[0.0], [-9.0], [0.0]], [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]], [[0.0], [0.0]])
SERVO = Actuator(tau=0.05, delay=0.01, rate=1.0, pos_min=-0.4, pos_max=0.3)


@pytest.fixture(scope="module")
def runs():
    paper = r50.paper_design()
    mine = for_plant(MODEL, SERVO, 100)
    plant = sim.Sensors(sim.LinearPlant(MODEL, SERVO, dt=mine.dt, output_names=("theta", "q")), noise=1e-4, seed=1)
    return {"paper": (paper, sim.run(paper, command=lambda t: 0.05 * (t >= 0.1), duration=0.5)),
            "for_plant": (mine, sim.run(mine, plant=plant, command=lambda t: 0.05 * (t >= 0.1), duration=0.5)),
            "for_plant, no names": (mine, sim.run(mine, plant=sim.LinearPlant(MODEL, SERVO, dt=mine.dt),
                                                  command=lambda t: 0.05, duration=0.2))}


def _c_api_telemetry_fields() -> list[str]:
    header = c_api.generate(r50.paper_design(), "units_probe")["units_probe.h"]
    body = re.search(r"typedef struct \{([^}]*)\} units_probe_telemetry_t;", header).group(1)
    return re.findall(r"(\w+)\s*[,;]", body)


def test_every_sim_run_column_has_a_unit(runs):
    for label, (_, out) in runs.items():
        missing = sorted(set(out) - set(spec.UNITS))
        assert not missing, f"{label}: sim.run columns without a unit: {missing}"
    # the runs exercise the optional columns: delta, Delta and the R-50's output names
    assert {"delta", "Delta", "theta", "q"} <= set(runs["paper"][1])
    assert "Delta" not in runs["for_plant"][1] and {"delta", "theta"} <= set(runs["for_plant"][1])


def test_every_telemetry_field_has_a_unit():
    ctrl = Controller(r50.paper_design())
    ctrl.step(0.0, 0.0, [0.0])
    python_fields = set(ctrl.telemetry())
    frame_fields = set(telemetry.DTYPE.names)
    c_fields = set(_c_api_telemetry_fields())
    assert {"W_norm", "V_norm", "nn_gain", "seq"} <= frame_fields        # the reads found the lists
    assert {"e", "v_ad", "u_cmd", "status"} <= c_fields and "status" in python_fields
    assert c_fields == set(spec.TELEMETRY) | {"status"}
    for where, names in (("Controller.telemetry()", python_fields), ("C API struct", c_fields),
                         ("telemetry frame", frame_fields)):
        missing = sorted(names - set(spec.UNITS))
        assert not missing, f"{where}: fields without a unit: {missing}"


def test_units_is_one_read_only_table():
    with pytest.raises(TypeError):
        spec.UNITS["y"] = "deg"  # type: ignore[index]
    assert all(isinstance(v, str) and v for v in spec.UNITS.values())
    assert dict(spec.UNITS) == {name: spec.unit(name) for name in spec.UNITS}


def test_the_units_of_pitch_attitude(runs):
    u = spec.UNITS
    assert (u["t"], u["y"], u["theta"], u["q"], u["ybar"]) == ("s", "rad", "rad", "rad/s", "rad/s")
    assert {u[k] for k in ("delta", "delta_cmd", "u_cmd", "u_hat")} == {"rad"}
    assert {u[k] for k in ("v", "v_ad", "v_h", "v_rm", "v_dc", "Delta", "Delta_h_hat", "eps", "W", "W_norm")} \
        == {"rad/s^2"}
    assert {u[k] for k in ("V", "V_norm", "nn_gain", "status", "seq")} == {"1"}
    for label, (d, _) in runs.items():          # both designs are pitch attitude: UNITS is theirs
        assert d.r == 3, label
        assert {k: spec.unit(k, r=d.r) for k in u} == dict(u), label


@pytest.mark.req("EQ-10", "EQ-24")
def test_pseudo_controls_are_in_y_to_the_r_minus_1(runs):
    # The units rest on b0 = a[r-1] = p (so b0 (v + Δ) = y⁽ʳ⁾ + p y⁽ʳ⁻¹⁾): measured on both designs.
    for label, (d, _) in runs.items():
        a, b0 = np.asarray(d.params["a"], dtype=float), float(d.params["b0"])
        assert a.shape == (d.r,) and b0 > 0 and a[-1] == b0 and not a[:-1].any(), (label, a, b0)
    # On the R-50 run, v + Δ = θ'' + θ'''/p (eq. 10 with b0 = p) against the sampled q: v is a pitch
    # acceleration [rad/s²]; in rad/s³ it would be p = 36 times larger (the residual: 3.6 % here).
    d, out = runs["paper"]
    p = float(d.params["b0"])
    q = out["q"]
    qdot = np.gradient(q, out["t"])
    qddot = np.gradient(qdot, out["t"])
    lhs = out["v"] + out["Delta"]
    k = slice(20, -20)
    err = np.sqrt(np.mean((lhs[k] - (qdot[k] + qddot[k] / p)) ** 2))
    assert err < 0.2 * np.sqrt(np.mean(lhs[k] ** 2)) + 1e-9, err


def test_unit_for_another_design():
    assert spec.unit("v_ad", r=2) == "rad/s" and spec.unit("v_ad", r=1) == "rad"
    assert spec.unit("v_ad", r=4, y="m") == "m/s^3" and spec.unit("ybar", y="m") == "m/s"
    assert spec.unit("delta", u="deg") == "deg" and spec.unit("t", r=7, y="m") == "s"
    with pytest.raises(KeyError, match="not a sim.run column"):
        spec.unit("alpha")
    for bad in (0, 2.0, True):
        with pytest.raises(ValueError, match="r: must be"):
            spec.unit("y", r=bad)
