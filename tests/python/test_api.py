"""The public contract: names, argument checking that changes nothing, state/telemetry/reset."""
import numpy as np
import pytest
from conftest import bits

import aofc_rt
from aofc_rt import Controller, r50, spec
from aofc_rt.design import PARAM_NAMES, param_shapes, random_design
from aofc_rt.reference import Controller as ReferenceController
from aofc_rt.reference import Status

BACKENDS = [Controller, ReferenceController]
TELEMETRY = set(spec.TELEMETRY) | {"status"}


@pytest.fixture(scope="module")
def design():
    return r50.paper_design()


def _run(c, n=300):
    for k in range(n):
        c.step(0.1 if k > 20 else 0.0, 0.02 * np.sin(0.1 * k), [0.01 * np.cos(0.1 * k)])


def _snapshot(c):
    return {k: bits(v).copy() for k, v in c.state().items()}, c.telemetry()


@pytest.mark.parametrize("cls", BACKENDS)
def test_state_and_telemetry_keys(cls, design):
    c = cls(design)
    _run(c, 10)
    st = c.state()
    assert tuple(st) == spec.STATE_KEYS and "x_rm" in st and "nn_on" in st
    assert st["x_rm"].shape == (3,) and st["E_hat"].shape == (3,) and st["eta"].shape == (0,)
    assert st["W"].shape == (design.n2 + 1,) and st["V"].shape == (design.n_mu, design.n2)
    assert st["v_hist"].shape == (design.len_v_hist,) and st["y_hist"].shape == (design.len_y_hist,)
    assert st["u_hist"].shape == (design.act_delay,)
    assert set(c.telemetry()) == TELEMETRY
    assert all(v.dtype == np.float64 for v in st.values())


@pytest.mark.parametrize(
    "args, exc",
    [
        (("0.1", 0.0, [0.0]), TypeError),
        ((0.1, None, [0.0]), TypeError),
        ((0.1, 0.0, [0.0, 0.0]), ValueError),
        ((0.1, 0.0, []), ValueError),
        ((0.1, 0.0, ["q"]), TypeError),
        ((0.1, 0.0, np.zeros((1, 1))), ValueError),
        ((0.1, 0.0, object()), TypeError),
    ],
)
@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("GUARD-INPUT-TYPES")
def test_bad_arguments_raise_and_change_nothing(cls, design, args, exc):
    c = cls(design)
    _run(c)
    before, tel = _snapshot(c)
    with pytest.raises(exc):
        c.step(*args)
    after, tel2 = _snapshot(c)
    assert before.keys() == after.keys() and all(np.array_equal(before[k], after[k]) for k in before)
    assert tel == tel2


@pytest.mark.parametrize("cls", BACKENDS)
def test_accepts_lists_tuples_arrays_and_numpy_scalars(cls, design):
    outs = []
    for ybar in ([0.01], (0.01,), np.array([0.01]), np.array([0.01], dtype=np.float32)):
        c = cls(design)
        outs.append(c.step(np.float64(0.1), 0, ybar))
    assert len({bits(u).item() for u in outs[:3]}) == 1 and isinstance(outs[0], float)


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("GUARD-OBJECTS")
def test_reset_restores_initial_state(cls, design):
    fresh = _snapshot(cls(design))
    c = cls(design)
    _run(c)
    assert not np.array_equal(c.state()["W"], fresh[0]["W"])
    c.reset()
    again = _snapshot(c)
    assert all(np.array_equal(fresh[0][k], again[0][k]) for k in fresh[0]) and fresh[1] == again[1]


@pytest.mark.parametrize("cls", BACKENDS)
def test_not_a_design(cls):
    with pytest.raises(TypeError):
        cls({"Phi_rm": np.eye(3)})


def test_uncompiled_dimensions_are_refused():
    design = random_design(np.random.default_rng(0), 2, 0, 1, 3, 7)
    with pytest.raises(ValueError, match="no compiled instantiation"):
        Controller(design)
    ReferenceController(design).step(0.1, 0.0, [0.0])  # the reference takes any dimensions


def test_missing_parameter(design):
    import dataclasses
    params = {k: v for k, v in design.params.items() if k != "g_V"}
    with pytest.raises(ValueError, match="g_V: missing"):
        Controller(dataclasses.replace(design, params=params))
    assert tuple(design.params) == PARAM_NAMES == tuple(param_shapes(design)) and "PB" in PARAM_NAMES


def test_status_values_match_reference():
    for name in Status.__members__:
        assert int(getattr(aofc_rt._core.Status, name)) == Status[name]
    assert Status.BAD_Y_COM == 1 and Status.REJECTED == 255 and Status.V_PROJECTED == 512


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("GUARD-FINITE-COMMAND")
def test_nonfinite_and_overflowing_samples_are_rejected(cls, design):
    c = cls(design)
    _run(c)
    u_last = c.telemetry()["u_cmd"]
    before, _ = _snapshot(c)
    for args, status in [((np.nan, 0.0, [0.0]), Status.BAD_Y_COM), ((0.1, np.inf, [0.0]), Status.BAD_Y),
                         ((0.1, 0.0, [-np.inf]), Status.BAD_YBAR), ((0.1, 1e308, [0.0]), Status.RANGE_Y)]:
        assert bits(c.step(*args)) == bits(u_last)
        assert c.telemetry()["status"] == status
    after, _ = _snapshot(c)
    assert all(np.array_equal(before[k], after[k]) for k in before)


def test_controller_keeps_its_design(design):
    assert Controller(design).design is design
