"""Checkpoints and the safe state, the same contract for the C++ module and the NumPy reference:
set_state reads converted values while they live, no checkpoint locks the controller, flushing
after a restore, recovery, reset and the state bounds; pickling and copies bit for bit."""
import copy
import dataclasses
import math
import pickle

import numpy as np
import pytest
from both_backends import BACKENDS, STATE_FIELDS, outcome, pair, same, warm
from conftest import bits

import aofc_rt
from aofc_rt import Controller, _core, r50
from aofc_rt.design import random_design
from aofc_rt.reference import RECOVER_AFTER, TINY, Status
from aofc_rt.reference import Controller as ReferenceController


# ---- 1. set_state converts every value and reads it while it is alive -----------------------------
@pytest.mark.parametrize("cls", BACKENDS)
def test_set_state_reads_converted_values(cls, design):
    c = cls(design)
    warm(c)
    st = c.state()
    st["x_rm"] = [0.125, 0.25, 0.5]                                  # a list
    st["E_hat"] = np.array([0.5, -0.25, 2.0], dtype=np.float32)      # float32
    st["W"] = [1, 0, -1, 2, 0, 1]                                    # ints
    V = np.asfortranarray(np.arange(st["V"].size, dtype=float).reshape(st["V"].shape) / 100.0)
    st["V"] = V                                                       # Fortran order
    st["v_hist"] = tuple(float(x) for x in st["v_hist"])             # a tuple
    c.set_state(st)
    got = c.state()
    assert got["x_rm"].tolist() == [0.125, 0.25, 0.5]
    assert got["E_hat"].tolist() == [0.5, -0.25, 2.0]
    assert got["W"].tolist() == [1.0, 0.0, -1.0, 2.0, 0.0, 1.0]
    assert np.array_equal(bits(got["V"]), bits(np.ascontiguousarray(V)))
    assert np.array_equal(bits(got["v_hist"]), bits(np.array(st["v_hist"])))


# ---- 5. no finite checkpoint locks the controller -----------------------------------------------------
def _valid_samples(design, n, seed):
    rng = np.random.default_rng(seed)
    p = design.params
    lim = [min(1.0, 0.9 * float(p["y_com_max"])), min(1.0, 0.9 * float(p["y_max"]))]
    lim += [min(1.0, 0.9 * float(b)) for b in p["ybar_max"]]
    return [(float(rng.uniform(-lim[0], lim[0])), float(rng.uniform(-lim[1], lim[1])),
             [float(rng.uniform(-b, b)) for b in lim[2:]]) for _ in range(n)]


def _fly_both(cs, samples):
    """Both controllers on the same samples, bit for bit; the longest run of rejected samples."""
    worst = run = 0
    for args in samples:
        u = [c.step(*args) for c in cs]
        tel = [c.telemetry() for c in cs]
        assert bits(u[0]) == bits(u[1]) and tel[0]["status"] == tel[1]["status"]
        assert math.isfinite(u[0])
        run = run + 1 if tel[0]["status"] & Status.REJECTED else 0
        worst = max(worst, run)
    assert same(cs[0].state(), cs[1].state())
    return worst


@pytest.mark.parametrize("which", ["r50", "wide"])
@pytest.mark.req("CKPT-REFUSE", "CKPT-BOUNDS")
def test_huge_finite_checkpoints_are_refused_or_recovered(which, design, wide):
    g = design if which == "r50" else wide
    samples = _valid_samples(g, 60, 4)
    refused = 0
    for field in STATE_FIELDS + ("nn_on",):
        for big in (1e304, 1e306, 1e308):
            for index in range(len(Controller(g).state()[field])):
                cs = pair(g, 50)
                st = cs[0].state()
                st[field] = st[field].copy()
                st[field][index] = big
                results = [outcome(lambda c=c: c.set_state(st)) for c in cs]
                assert results[0][1] == results[1][1], (field, big)
                if results[0][1] is not None:
                    assert results[0][1][0] is ValueError and results[0][1][1].startswith(field + ":")
                    refused += 1
                    continue
                assert _fly_both(cs, samples) < RECOVER_AFTER
    assert refused > 0


@pytest.mark.parametrize("which", ["r50", "wide"])
@pytest.mark.req("CKPT-BOUNDS")
def test_random_checkpoints_near_the_bounds(which, design, wide):
    """Every field near its acceptance bound, in random combinations: both implementations accept
    or refuse alike (naming the same field), and an accepted one never rejects more than
    RECOVER_AFTER - 1 valid samples in a row."""
    g = design if which == "r50" else wide
    rng = np.random.default_rng(8)
    bounds = ReferenceController(g).bounds
    samples = _valid_samples(g, 40, 5)
    accepted = refused = 0
    for trial in range(40):
        cs = pair(g, 20)
        st = cs[0].state()
        for field in ("x_rm", "eta", "E_hat", "v_hist", "y_hist", "u_hist", "u_last"):
            if st[field].size and rng.random() < 0.5:
                factor = rng.choice([1.0, 1.0 - 1e-16, 1.0 + 2.3e-16, 0.5, 1e-3], st[field].shape)
                st[field] = rng.choice([-1.0, 1.0], st[field].shape) * bounds[field] * factor
        results = [outcome(lambda c=c: c.set_state(st)) for c in cs]
        assert results[0][1] == results[1][1], trial
        if results[0][1] is not None:
            refused += 1
            continue
        accepted += 1
        assert _fly_both(cs, samples) < RECOVER_AFTER
    assert accepted > 0 and refused > 0


@pytest.mark.parametrize("field", ["x_rm", "E_hat", "v_hist", "u_hist"])
@pytest.mark.req("CKPT-BOUNDS")
def test_bound_is_exact(field, design):
    """Exactly at a bound accepted, the next double beyond refused, in both."""
    bound = ReferenceController(design).bounds[field]
    for value, ok in ((bound, True), (np.nextafter(bound, np.inf), False), (-bound, True),
                      (np.nextafter(-bound, -np.inf), False)):
        for cls in BACKENDS:
            c = cls(design)
            st = c.state()
            st[field] = st[field].copy()
            st[field][0] = value
            if ok:
                c.set_state(st)
                assert bits(c.state()[field][0]) == bits(value)
            else:
                with pytest.raises(ValueError, match=f"^{field}: beyond the bound"):
                    c.set_state(st)


@pytest.mark.req("GUARD-RECOVERED")
def test_recovery_to_the_safe_state_bit_for_bit():
    """A checkpoint at the bound of x_rm: its next state would leave the bounds, so the sample is
    rejected; after RECOVER_AFTER - 1 of them, the sample is computed from the safe state (NN out,
    W0/V0, model at the measurements)."""
    g = r50.paper_design()
    cs = [cls(g) for cls in BACKENDS]
    bounds = ReferenceController(g).bounds
    st = cs[0].state()
    st["x_rm"] = np.full(3, -bounds["x_rm"])
    statuses = []
    for c in cs:
        c.set_state(st)
    for _ in range(RECOVER_AFTER):
        u = [c.step(0.1, 0.01, [0.02]) for c in cs]
        assert bits(u[0]) == bits(u[1])
        statuses.append(cs[0].telemetry()["status"])
        assert cs[1].telemetry()["status"] == statuses[-1]
    assert statuses == [Status.NONFINITE_INTERNAL] * (RECOVER_AFTER - 1) + [Status.RECOVERED]
    for c in cs:
        s = c.state()
        assert s["nn_on"][0] == 0.0 and s["nn_gain"][0] == 0.0
        assert np.array_equal(s["W"], g.params["W0"]) and np.array_equal(s["V"], g.params["V0"])
        assert s["y_hist"][0] == 0.01 and np.all(s["y_hist"][1:] == 0.01)
    assert same(cs[0].state(), cs[1].state())
    # Ordinary samples are used from there, the NN out until engaged again.
    assert _fly_both(cs, _valid_samples(g, 50, 1)) == 0
    for c in cs:
        c.engage(True)
    assert _fly_both(cs, _valid_samples(g, 200, 2)) == 0
    assert cs[0].state()["nn_gain"][0] == 1.0


def test_status_flags_are_the_cores():
    names = [n for n in Status.__members__]
    assert "RECOVERED" in names and Status.RECOVERED == 1 << 10 and aofc_rt.Status is Status
    for name in names:
        assert int(getattr(_core.Status, name)) == int(Status[name]), name


# ---- 8. flushing after set_state -------------------------------------------------------------------
@pytest.mark.parametrize("which", ["r50", "wide"])
@pytest.mark.req("CKPT-FLUSH")
def test_tiny_values_in_a_checkpoint_are_flushed_alike(which, design, wide):
    g = design if which == "r50" else wide
    cs = pair(g, 100)
    st = cs[0].state()
    for k, tiny in zip(("x_rm", "eta", "E_hat", "W", "V", "v_hist", "y_hist", "u_hist"),
                       (5e-324, -1e-101, 2e-308, 1e-200, -5e-324, 9e-101, -1e-300, 1e-150)):
        if st[k].size:
            st[k] = st[k].copy()
            st[k].reshape(-1)[-1] = tiny
    st["u_hat"] = np.array([1e-310])
    for c in cs:
        c.set_state(st)
    restored = cs[0].state()
    assert same(restored, cs[1].state())
    for k in ("x_rm", "eta", "E_hat", "W", "V", "v_hist", "y_hist", "u_hist"):
        if st[k].size:
            assert bits(restored[k].reshape(-1)[-1]) == 0, k
    assert bits(restored["u_hat"][0]) == 0
    assert _fly_both(cs, _valid_samples(g, 100, 3)) == 0


@pytest.mark.parametrize("which", ["r50", "wide"])
@pytest.mark.parametrize("tiny", [5e-324, -1e-310, 1e-200])
@pytest.mark.req("CKPT-FLUSH")
def test_tiny_measurements_are_flushed_alike(which, tiny, design, wide):
    """A measurement below TINY enters the step and the histories as +0.0 in both implementations."""
    g = design if which == "r50" else wide
    cs = pair(g, 50)
    for c in cs:
        c.step(0.1, tiny, [tiny] * g.n_ybar)
    st = cs[0].state()
    assert same(st, cs[1].state())
    if st["y_hist"].size:                          # newest first
        assert bits(st["y_hist"].reshape(-1)[0]) == 0
    assert _fly_both(cs, _valid_samples(g, 50, 4)) == 0


@pytest.mark.req("CKPT-FLUSH")
def test_states_decaying_through_tiny_are_flushed_alike(design):
    """After a run, zero input: every state decays geometrically through TINY to 0 (by about 8,000
    samples here, the commands themselves pass below TINY around 7,850). At every step no stored
    value is below TINY but non-zero (u_last aside: returned as is, it never enters arithmetic),
    and the two implementations hold the same bits."""
    cs = pair(design, 400)
    n_tiny_u = 0
    for k in range(8100):
        u = [c.step(0.0, 0.0, [0.0]) for c in cs]
        assert bits(u[0]) == bits(u[1]), k
        n_tiny_u += 0 < abs(u[0]) < TINY
        if k < 700:                                   # nothing near TINY yet (measured: from ~830)
            continue
        st = [c.state() for c in cs]
        assert same(st[0], st[1]), k
        for key, a in st[0].items():
            if key == "u_last":
                continue
            a = np.abs(np.asarray(a, dtype=np.float64))
            assert not np.any((a > 0) & (a < TINY)), (k, key)
    assert n_tiny_u > 0                               # the commands did pass through the tiny range


@pytest.mark.req("CKPT-FLUSH")
@pytest.mark.parametrize("which", ["r50", "odd_n_mu"])
def test_decay_through_tiny_under_mixed_anchors_is_flushed_alike(which):
    """The same decay with V0 = 0.01 in one entry and 0 in the others: V's general law (not the
    zero-anchor one, which every zero-anchor design runs), on the R-50 design and on one whose
    n_mu and n2 are odd (V's last row and column outside the lanes' pairs). Nothing below TINY but non-zero is
    stored, and the two implementations hold the same bits; on the R-50 design every entry
    anchored at 0 ends flushed to +0 while the anchored one settles on its anchor."""
    d = r50.paper_design() if which == "r50" else random_design(np.random.default_rng(7), 4, 1, 2, 6, 3)
    assert d.n_mu % 2 == (0 if which == "r50" else 1) and d.n2 % 2 == 1
    V0 = np.zeros(d.params["V0"].shape)
    V0[0, 0] = 0.01
    cs = pair(dataclasses.replace(d, params={**d.params, "V0": V0}), 400)
    for k in range(8100):
        u = [c.step(0.0, 0.0, np.zeros(d.n_ybar)) for c in cs]
        assert bits(u[0]) == bits(u[1]), k
        if k % 100 == 0:
            st = [c.state() for c in cs]
            assert same(st[0], st[1]), k
            V = np.abs(np.asarray(st[0]["V"]))
            assert not np.any((V > 0) & (V < TINY)), k
    V = np.asarray(cs[0].state()["V"])
    if which == "r50":
        assert V[0, 0] != 0.0 and abs(V[0, 0] - 0.01) < 1e-6
        rest = np.delete(V.reshape(-1), 0)
        assert not np.any(rest) and not np.any(np.signbit(rest)), "every entry anchored at 0 flushed to +0"


# ---- 11. pickle, copy, deepcopy ---------------------------------------------------------------------------
@pytest.mark.parametrize("how", ["pickle", "copy", "deepcopy"])
@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("CKPT-PICKLE")
def test_controllers_pickle_and_copy_bit_identical(cls, how, design):
    c = cls(design)
    warm(c, 400, seed=6)
    c.engage(False)
    c.step(0.1, 0.0, [0.0])
    twin = {"pickle": lambda x: pickle.loads(pickle.dumps(x)), "copy": copy.copy, "deepcopy": copy.deepcopy}[how](c)
    assert type(twin) is cls and twin is not c
    assert same(c.state(), twin.state())
    samples = _valid_samples(design, 300, 9)
    for args in samples:
        assert bits(c.step(*args)) == bits(twin.step(*args))
    assert same(c.state(), twin.state())


def test_design_pickles(design):
    back = pickle.loads(pickle.dumps(design))
    assert back.dims == design.dims and back.nn_spacing == design.nn_spacing and back.act_delay == design.act_delay
    assert all(np.array_equal(bits(back.params[k]), bits(design.params[k])) for k in design.params)
    assert bits(Controller(back).step(0.1, 0.0, [0.0])) == bits(Controller(design).step(0.1, 0.0, [0.0]))


# ---- the catalogue's last survivors: safe state, reset, bounds -------------------------------------------
@pytest.mark.req("CKPT-COUNT-RESET")
def test_set_state_clears_the_count_of_internal_rejections():
    """docs/contract.md, checkpoints: the count of internal rejections is not part of a checkpoint and
    set_state sets it to zero. RECOVER_AFTER - 1 rejections, a restore, RECOVER_AFTER - 1 more: still
    rejections, not the safe state (a count carried over would take it at the first of them)."""
    g = r50.paper_design()
    for cls in BACKENDS:
        c = cls(g)
        st = c.state()
        st["x_rm"] = np.full(3, -ReferenceController(g).bounds["x_rm"])
        for _ in range(2):
            c.set_state(st)
            for _ in range(RECOVER_AFTER - 1):
                c.step(0.1, 0.01, [0.02])
                assert c.telemetry()["status"] == Status.NONFINITE_INTERNAL, cls
        c.step(0.1, 0.01, [0.02])                     # the count runs on without a restore
        assert c.telemetry()["status"] == Status.RECOVERED, cls


@pytest.mark.req("GUARD-RECOVERED")
def test_recover_after_is_the_documented_three():
    """docs/contract.md, status RECOVERED: the safe state after RECOVER_AFTER = 3 internal rejections in a row
    (the reference reads the constant from the core, so only the documented value can tell)."""
    assert RECOVER_AFTER == 3


@pytest.mark.req("GUARD-RECOVERED", "GUARD-NONFINITE-INTERNAL")
def test_no_safe_state_for_an_output_beyond_the_model_bound():
    """With y_max = +Inf an output may be valid yet beyond the bound of x_rm (here 1e147 > 4e146,
    and within the history bound 6e147): the safe state, which puts x_rm at y, is then impossible,
    so every sample stays rejected, in both implementations alike."""
    g = r50.paper_design()
    new = dict(g.params)
    new["y_max"] = np.array(np.inf)
    g = dataclasses.replace(g, params=new)
    b = ReferenceController(g).bounds
    y = 1e147
    assert b["x_rm"] < y <= b["y_hist"]
    cs = [cls(g) for cls in BACKENDS]
    for _ in range(2 * RECOVER_AFTER):
        u = [c.step(0.1, y, [0.0]) for c in cs]
        assert bits(u[0]) == bits(u[1])
        tel = [c.telemetry()["status"] for c in cs]
        assert tel[0] == tel[1] and tel[0] & Status.NONFINITE_INTERNAL and not tel[0] & Status.RECOVERED
    assert same(cs[0].state(), cs[1].state())


@pytest.mark.parametrize("which", ["W0", "V0"])
def test_reset_flushes_tiny_initial_weights(which):
    """A design's W0 or V0 with a subnormal entry: reset stores it as +0 in both implementations."""
    g = r50.paper_design()
    new = dict(g.params)
    w = np.array(new[which], dtype=np.float64).copy()
    w.reshape(-1)[-1] = 5e-310
    new[which] = w
    g = dataclasses.replace(g, params=new)
    cs = [cls(g) for cls in BACKENDS]
    key = "W" if which == "W0" else "V"
    for c in cs:
        assert bits(c.state()[key].reshape(-1)[-1]) == 0
    assert same(cs[0].state(), cs[1].state())


def test_subnormal_anchors_change_no_committed_value():
    """W0 and V0 subnormal (±k·1e-310, 5e-324, exact zeros): both implementations take them as 0
    at init, which keeps subnormal operands out of every weight law. The claim that this changes no
    committed value, checked: the C++ core against a reference whose laws use the anchors as given,
    bit for bit in every u, telemetry value and state, through learning (weights far from 0) and a
    decay of every weight through 1e-100 to 0. (Anchors of ±1e-101, normal numbers below TINY, do
    change this run's bits, from step 1346: only subnormal anchors are zeroed.)"""
    g = r50.paper_design()
    new = dict(g.params)
    rng = np.random.default_rng(7)
    raw = {}
    for k in ("W0", "V0"):
        a = np.asarray(new[k], dtype=np.float64)
        x = rng.choice([-1.0, 1.0], a.size) * rng.integers(0, 220, a.size) * 1e-310  # below 2.2e-308
        x[0] = 5e-324
        raw[k] = x.reshape(a.shape)
        new[k] = raw[k]
    g = dataclasses.replace(g, params=new)
    core, ref = Controller(g), ReferenceController(g)
    assert np.all(ref.p["W0"] == 0) and np.all(ref.p["V0"] == 0)
    ref.p["W0"], ref.p["V0"] = raw["W0"].copy(), raw["V0"].copy()  # the laws on the raw anchors
    assert same(core.state(), ref.state())
    taught, zero_from = 0.0, None
    for k in range(600 + 8000):
        y_com = 0.1 * np.sign(np.sin(0.02 * k)) if k < 600 else 0.0
        y = 0.05 * np.sin(0.013 * k) if k < 600 else 0.0
        u = [c.step(y_com, y, [0.0]) for c in (core, ref)]
        assert bits(u[0]) == bits(u[1]), k
        if k % 50 == 0 or k == 599:
            assert same(core.state(), ref.state()) and same(core.telemetry(), ref.telemetry()), k
        if k == 599:
            st = core.state()
            taught = max(np.max(np.abs(st["W"])), np.max(np.abs(st["V"])))
        if k >= 600 and zero_from is None:
            st = core.state()
            if not np.any(st["W"]) and not np.any(st["V"]):
                zero_from = k
    assert same(core.state(), ref.state())
    assert taught > 1e-3 and zero_from is not None  # both regimes were there


def test_history_bound_is_its_closed_form_with_a_small_V_max():
    """v and y enter μ = mu_scale ⊙ [...] and then z = Vᵀμ, so the history bound is
    STATE_LIMIT / max(1, Σ|mu_scale| · max(1, V_max)): with V_max = 0.25 the floor of 1 is what holds."""
    from aofc_rt.spec import STATE_LIMIT
    g = r50.paper_design()
    new = dict(g.params)
    new["V_max"] = np.array(0.25)
    new["V0"] = np.zeros_like(np.asarray(new["V0"]))
    g = dataclasses.replace(g, params=new)
    s = float(np.sum(np.abs(np.asarray(g.params["mu_scale"]))))
    expected = STATE_LIMIT / max(1.0, s * max(1.0, 0.25))
    b = ReferenceController(g).bounds
    assert b["v_hist"] == pytest.approx(expected, rel=1e-15) and b["y_hist"] == b["v_hist"]


@pytest.mark.req("GUARD-RANGE-YBAR")
def test_each_ybar_has_its_own_bound(wide):
    """ybar_max[i] bounds ȳ_i: with ybar_max = [0.5, 2], ȳ = [0.1, 1.5] is valid and [0.6, 0.1] is not."""
    new = dict(wide.params)
    new["ybar_max"] = np.array([0.5, 2.0])
    g = dataclasses.replace(wide, params=new)
    for cls in BACKENDS:
        c = cls(g)
        c.step(0.01, 0.0, [0.1, 1.5])
        assert not c.telemetry()["status"] & Status.REJECTED, cls
        c.step(0.01, 0.0, [0.6, 0.1])
        assert c.telemetry()["status"] == Status.RANGE_YBAR, cls
