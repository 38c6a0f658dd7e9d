"""Fault tolerance, identically in the C++ core and the NumPy reference: bad samples, guards,
engage/disengage, checkpoints."""
import itertools

import numpy as np
import pytest
from conftest import bits

from aofc_rt import Controller, r50, sim
from aofc_rt.design import random_design
from aofc_rt.reference import Controller as ReferenceController
from aofc_rt.reference import Status

BACKENDS = [Controller, ReferenceController]


def _warm(c, n=400, seed=0):
    rng = np.random.default_rng(seed)
    for k in range(n):
        c.step(0.1 * np.sign(np.sin(0.01 * k)), rng.normal(0, 0.02), rng.normal(0, 0.1, c.design.n_ybar))


def _same_state(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(bits(a[k]), bits(b[k])) for k in a)


def _classes(bound):
    """Value classes of one input: finite, NaN, +Inf, -Inf and finite beyond its bound."""
    return {"ok": 0.05, "nan": np.nan, "+inf": np.inf, "-inf": -np.inf, "absurd": -2.0 * bound}


def _expected(kinds):
    flags = [(Status.BAD_Y_COM, Status.RANGE_Y_COM), (Status.BAD_Y, Status.RANGE_Y)]
    flags += [(Status.BAD_YBAR, Status.RANGE_YBAR)] * (len(kinds) - 2)
    status = 0
    for kind, (bad, rng_) in zip(kinds, flags):
        status |= bad if kind in ("nan", "+inf", "-inf") else rng_ if kind == "absurd" else 0
    return status


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.parametrize("which", ["r50", "r4_nyb3"])
@pytest.mark.req("GUARD-BAD-Y-COM", "GUARD-BAD-Y", "GUARD-BAD-YBAR", "GUARD-RANGE-Y-COM", "GUARD-RANGE-Y",
                 "GUARD-RANGE-YBAR", "GUARD-FINITE-COMMAND")
def test_every_combination_of_bad_inputs(cls, which):
    """Each input finite, NaN, +Inf, -Inf or absurd, in every combination (5^(2+n_ybar) samples)."""
    design = r50.paper_design() if which == "r50" else random_design(np.random.default_rng(5), 4, 0, 3, 5, 4)
    p = design.params
    bounds = [float(p["y_com_max"]), float(p["y_max"])] + [float(b) for b in p["ybar_max"]]
    c, twin = cls(design), cls(design)
    _warm(c)
    _warm(twin)
    last = c.telemetry()["u_cmd"]
    before = c.state()
    n_combos = 0
    for kinds in itertools.product(*[_classes(b).keys() for b in bounds]):
        vals = [_classes(b)[k] for k, b in zip(kinds, bounds)]
        u = c.step(vals[0], vals[1], vals[2:])
        status = c.telemetry()["status"]
        assert status == _expected(kinds), kinds
        if status:
            assert bits(u) == bits(last) and np.isfinite(u), kinds
            assert _same_state(before, c.state()), kinds
        else:  # the one all-valid combination: keep the twin in step
            assert bits(u) == bits(twin.step(*vals[:2], vals[2:]))
            last, before = u, c.state()
        n_combos += 1
    assert n_combos == 5 ** len(bounds)
    # Valid samples again: the controller goes on exactly as the twin that never saw the bad ones.
    for k in range(50):
        args = (0.1, 0.01 * k, [0.0] * design.n_ybar)
        assert bits(c.step(*args)) == bits(twin.step(*args))
    assert _same_state(c.state(), twin.state())


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("GUARD-NONFINITE-INTERNAL", "GUARD-FINITE-COMMAND")
def test_internal_overflow_is_rejected(cls):
    design = r50.paper_design(y_max=np.inf)
    c = cls(design)
    _warm(c)
    before, last = c.state(), c.telemetry()["u_cmd"]
    assert bits(c.step(0.1, 1e308, [0.0])) == bits(last)
    assert c.telemetry()["status"] == Status.NONFINITE_INTERNAL
    assert _same_state(before, c.state())


def test_V_law_near_overflow_decided_as_the_reference():
    """V's law alone overflowing, across the threshold: the core decides from a bound and, within a
    factor 16 of overflow, from the exact values without writing them (nn.hpp update_V_finite); the
    reference computes every value. Both must agree on every sample: output, status and state."""
    design = r50.paper_design(W_max=1e250, hedge=False)
    c, ref = Controller(design), ReferenceController(design)
    _warm(c)
    _warm(ref)
    base = c.state()
    assert _same_state(base, ref.state())
    # μ_1 = scale · v[k-1] huge, V's row 1 zero so that z does not see it, W huge and the NN's
    # share tiny so that v stays within its bound: only V's update μ_1 s_j can overflow.
    base["W"] = np.full_like(base["W"], 1e150)  # its norm's squares stay finite
    base["V"] = base["V"].copy()
    base["V"][1] = 0.0
    base["E_hat"] = np.full_like(base["E_hat"], 1e30)
    base["nn_gain"] = np.array([1e-99])
    outcomes = []
    for m in np.logspace(100, 147, 471):
        st = {k: np.array(v, copy=True) for k, v in base.items()}
        st["v_hist"][0] = m
        c.set_state(st)
        ref.set_state(st)
        u, u_ref = c.step(0.1, 0.01, [0.0]), ref.step(0.1, 0.01, [0.0])
        assert bits(u) == bits(u_ref), m
        assert c.telemetry()["status"] == ref.telemetry()["status"], m
        assert _same_state(c.state(), ref.state()), m
        outcomes.append((m, c.telemetry()["status"]))
    rejected = [m for m, s in outcomes if s == Status.NONFINITE_INTERNAL]
    accepted = [m for m, s in outcomes if s == Status.V_PROJECTED]
    assert len(rejected) + len(accepted) + sum(s == 0 for _, s in outcomes) == len(outcomes)
    assert rejected and accepted and max(accepted) < min(rejected)
    # Accepted within a factor 2 of the first overflow: the exact path decided those.
    assert max(accepted) > min(rejected) / 2, (max(accepted), min(rejected))


@pytest.mark.req("GUARD-W-PROJECTED", "GUARD-V-PROJECTED")
def test_weight_projection_bounds_weights_bit_exact():
    design = r50.paper_design(W_max=0.3, V_max=0.05)
    a = sim.run(design, backend="cpp", duration=6.0)
    b = sim.run(design, backend="reference", duration=6.0)
    for key in a:
        assert np.array_equal(bits(a[key]), bits(b[key])), key
    W_norm = np.linalg.norm(a["W"], axis=1)
    V_norm = np.linalg.norm(a["V"].reshape(len(a["V"]), -1), axis=1)
    assert W_norm.max() <= 0.3 and V_norm.max() <= 0.05
    status = a["status"].astype(int)
    assert np.any(status & Status.W_PROJECTED) and np.any(status & Status.V_PROJECTED)
    assert not np.any(status & Status.REJECTED)
    # The paper's own run never needs the default bounds.
    free = sim.run(r50.paper_design(), backend="cpp", duration=13.0)
    assert np.linalg.norm(free["W"], axis=1).max() < 20 and not np.any(free["status"])


def _fly(cls, design, switches, duration=8.0):
    """Closed loop with the NN engaged/disengaged at the given times; returns (t, u, nn_gain)."""
    c, plant = cls(design), r50.Plant(design.dt)
    cmd = r50.paper_command()
    n = int(round(duration / design.dt))
    u, g = np.empty(n), np.empty(n)
    for k in range(n):
        t = k * design.dt
        for ts, on in switches:
            if abs(t - ts) < design.dt / 2:
                c.engage(on)
        theta, q = plant.y
        u[k] = c.step(cmd(t), theta, [q])
        g[k] = c.telemetry()["nn_gain"]
        plant.step(u[k])
    return np.arange(n) * design.dt, u, g


@pytest.mark.req("GUARD-NN-FADE")
def test_engage_disengage_without_a_jump():
    switches = [(2.0, False), (5.0, True)]
    ramped = r50.paper_design()
    instant = r50.paper_design(nn_fade_s=ramped.dt)  # a switch within one sample: the jump it avoids
    t, u_r, g_r = _fly(Controller, ramped, switches)
    _, u_i, _ = _fly(Controller, instant, switches)
    _, u_ref, g_ref = _fly(ReferenceController, ramped, switches)
    assert np.array_equal(bits(u_r), bits(u_ref)) and np.array_equal(bits(g_r), bits(g_ref))
    # The NN's share ramps 1 -> 0 -> 1 by dt/0.5 s per sample.
    assert g_r[t < 2.0].min() == 1.0 and g_r[(t > 2.6) & (t < 5.0)].max() == 0.0 and g_r[-1] == 1.0
    assert np.max(np.abs(np.diff(g_r))) <= ramped.params["nn_fade_step"] * (1 + 1e-12)
    # A jump is a change of the command's slope at the switch: its second difference there.
    d2_r, d2_i = np.abs(np.diff(u_r, 2)), np.abs(np.diff(u_i, 2))
    for ts, _ in switches:
        k = int(round(ts / ramped.dt))
        jump_r, jump_i = d2_r[k - 2:k + 2].max(), d2_i[k - 2:k + 2].max()
        assert jump_i > 5 * jump_r and jump_r <= np.percentile(d2_r, 99), (ts, jump_i, jump_r)


@pytest.mark.parametrize("src, dst", [(a, b) for a in BACKENDS for b in BACKENDS])
@pytest.mark.req("CKPT-ROUNDTRIP")
def test_checkpoint_restores_bit_for_bit(src, dst):
    design = r50.paper_design()
    original = src(design)
    _warm(original, 500)
    checkpoint = original.state()
    restored = dst(design)
    restored.set_state(checkpoint)
    assert _same_state(restored.state(), checkpoint)
    rng = np.random.default_rng(3)
    for k in range(500):
        args = (rng.normal(0, 0.1), rng.normal(0, 0.05), [rng.normal(0, 0.3)])
        assert bits(original.step(*args)) == bits(restored.step(*args)), k
    assert _same_state(original.state(), restored.state())


def _malformed(st):
    yield "missing key", {k: v for k, v in st.items() if k != "E_hat"}
    yield "unknown key", dict(st, extra=np.zeros(1))
    yield "wrong shape", dict(st, V=np.zeros((3, 3)))
    yield "wrong shape 1-d", dict(st, x_rm=np.zeros(4))
    yield "NaN", dict(st, x_rm=np.array([0.0, np.nan, 0.0]))
    yield "Inf", dict(st, v_hist=np.full_like(st["v_hist"], np.inf))
    yield "u_hat beyond limit", dict(st, u_hat=np.array([1.0]))
    yield "nn_gain > 1", dict(st, nn_gain=np.array([1.5]))
    yield "nn_on not 0/1", dict(st, nn_on=np.array([0.5]))
    yield "W beyond W_max", dict(st, W=np.full_like(st["W"], 100.0))
    yield "not numbers", dict(st, W=["a"] * len(st["W"]))


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("CKPT-REFUSE")
def test_malformed_checkpoints_are_refused_and_change_nothing(cls):
    design = r50.paper_design()
    c = cls(design)
    _warm(c)
    good = c.state()
    for what, bad in _malformed(good):
        with pytest.raises(ValueError):
            c.set_state(bad)
        assert _same_state(c.state(), good), what
    with pytest.raises(TypeError):
        c.set_state([1, 2, 3])
