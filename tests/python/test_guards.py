"""The guards exactly at their bounds, in both implementations.

Every guard at, one ulp inside and one ulp beyond its bound (np.nextafter): the input bounds,
the weight projection, the NN fade ramp, the actuator position; the commit's finite/bounds check
with one new state alone out of range; and each refusal of ``design.make`` at its boundary
(eq. 21-23, Hurwitz margins). The expected outcome always comes from the rule as docs/contract.md or the
paper states it, never from running the code under test. Where a test edits a design's parameters
(a valid ``aofc::Params`` that ``make`` would not produce), it says why: to reach one guard alone.
"""
import dataclasses
import math

import numpy as np
import pytest
from conftest import bits

from aofc_rt import Controller, r50, validation
from aofc_rt import reference as ref
from aofc_rt.design import make, random_design
from aofc_rt.reference import Controller as ReferenceController
from aofc_rt.reference import Status

BACKENDS = [Controller, ReferenceController]
UP, DOWN = math.inf, -math.inf


@pytest.fixture(scope="module")
def paper():
    return r50.paper_design()


@pytest.fixture(scope="module")
def compensated():
    """n_c = 2, NN spacing 3: a design with a compensator state η."""
    for seed in range(200):
        g = random_design(np.random.default_rng(seed), 3, 2, 1, 5, 6)
        if g.nn_spacing == 3 and g.params["adaptive"] == 1.0 and g.act_delay >= 2:
            return g
    raise AssertionError("no such random design")


def _crafted(design, **params):
    """The design with some parameters replaced (a valid Params; see the module docstring)."""
    new = dict(design.params)
    for k, v in params.items():
        new[k] = np.array(v, dtype=np.float64).reshape(np.shape(design.params[k]))
    return dataclasses.replace(design, params=new)


def _state(design, **entries):
    """A checkpoint from a fresh reference controller with entries replaced, validated by set_state."""
    c = ReferenceController(design)
    s = c.state()
    for k, v in entries.items():
        s[k] = np.array(v, dtype=np.float64).reshape(s[k].shape)
    c.set_state(s)
    return c.state()


def _same(a, b):
    return a.keys() == b.keys() and all(np.array_equal(bits(a[k]), bits(b[k])) for k in a)


def _rejected_unchanged(c, args, flag):
    """The sample is rejected with exactly ``flag``: the last command returned, every state kept."""
    before = c.state()
    u = c.step(*args)
    assert c.telemetry()["status"] == flag
    assert bits(u) == bits(before["u_last"][0])
    assert _same(before, c.state())


# ---- input bounds: |x| > bound rejects, a sample exactly at the bound is accepted ----------------
@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.parametrize("which", ["paper", "compensated"])
@pytest.mark.req("GUARD-RANGE-Y-COM", "GUARD-RANGE-Y", "GUARD-RANGE-YBAR")
def test_input_bounds_at_one_ulp(cls, which, paper, compensated):
    """y_com_max, y_max, each ybar_max: ±bound and one ulp inside accepted, one ulp beyond rejected
    with exactly RANGE_* (and nothing changed). Catches >= for >, a bound on the wrong input,
    a check of x instead of |x|, the ȳ bounds applied to the wrong item; and >= for > in the flags
    that name the inputs when another input is out of range."""
    g = paper if which == "paper" else compensated
    p = g.params
    slots = [(0, float(p["y_com_max"]), Status.RANGE_Y_COM), (1, float(p["y_max"]), Status.RANGE_Y)]
    slots += [(2 + i, float(b), Status.RANGE_YBAR) for i, b in enumerate(p["ybar_max"])]
    base = [0.01, 0.02] + [0.03] * g.n_ybar
    for slot, bound, flag in slots:
        assert math.isfinite(bound)
        for sign in (1.0, -1.0):
            for value, ok in ((bound, True), (np.nextafter(bound, 0.0), True), (np.nextafter(bound, UP), False)):
                c = cls(g)
                c.step(*base[:2], base[2:])  # a non-zero u_last to return
                vals = list(base)
                vals[slot] = sign * float(value)
                args = (vals[0], vals[1], vals[2:])
                if ok:
                    c.step(*args)
                    assert not c.telemetry()["status"] & Status.REJECTED, (slot, sign, value)
                    # Beside another input one ulp beyond its own bound: the flags, which name each
                    # input (the slow path behind the common case's single test), name only that one.
                    o_slot, o_bound, o_flag = slots[(slots.index((slot, bound, flag)) + 1) % len(slots)]
                    both = list(vals)
                    both[o_slot] = float(np.nextafter(o_bound, UP))
                    c = cls(g)
                    c.step(*base[:2], base[2:])
                    _rejected_unchanged(c, (both[0], both[1], both[2:]), o_flag)
                else:
                    _rejected_unchanged(c, args, flag)


# ---- weight projection: ‖W‖ exactly at W_max is not projected, one ulp above is ----------------
def _W_probe(paper, W_max):
    """One step whose new W is exactly [1/4, 1/8, 1/8, 1/8, 1/8, 1/8] (norm 3/8, exact in binary).

    Parameters edited so that eq. 66 gives dyadic numbers: P B̄ = e_1 (Êᵀ P B̄ = Ê_1 = -1/4),
    λ_W = 1, g_W = 1, a = 1; with V = 0, z = 0, σ = 1/2, σ' z = 0, so W+ = -grad = [1/4, 1/8 …]."""
    g = _crafted(paper, PB=[1.0, 0.0, 0.0], lambda_W=np.ones(6), g_W=np.ones(6), a_sigma=np.ones(5), W_max=W_max)
    return g, _state(g, E_hat=[-0.25, 0.0, 0.0], nn_on=1.0, nn_gain=1.0)


def _V_probe(paper, V_max):
    """One step whose new V is 1/4 in [0, 0] and 0 elsewhere (norm 1/4): λ_V = g_V = 1, a = 1,
    P B̄ = e_1, Ê_1 = -1, W = e_2 (so Êᵀ P B̄ Wᵀσ' = [-1/4, 0 …]), μ = [1, 0, …] (y = 0, histories 0)."""
    g = _crafted(paper, PB=[1.0, 0.0, 0.0], lambda_V=np.ones(8), g_V=np.ones(8), a_sigma=np.ones(5), V_max=V_max)
    return g, _state(g, E_hat=[-1.0, 0.0, 0.0], W=[0, 1.0, 0, 0, 0, 0], nn_on=1.0, nn_gain=1.0)


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.parametrize("which", ["W", "V"])
@pytest.mark.req("GUARD-W-PROJECTED", "GUARD-V-PROJECTED")
def test_weight_projection_at_one_ulp(cls, which, paper):
    """Projection onto ‖X‖_F <= X_max: not at the bound or below, at one ulp above. Catches >= for
    >, projecting the old weights, the flag on the wrong weights, the margin applied inside."""
    want = np.zeros(6) if which == "W" else np.zeros((8, 5))
    if which == "W":
        want[:] = [0.25] + [0.125] * 5
    else:
        want[0, 0] = 0.25
    norm = 0.375 if which == "W" else 0.25
    assert math.sqrt(math.fsum(x * x for x in want.ravel())) == norm  # exact: dyadic squares
    flag = Status.W_PROJECTED if which == "W" else Status.V_PROJECTED
    probe = _W_probe if which == "W" else _V_probe
    for bound, projected in ((norm, False), (np.nextafter(norm, UP), False), (np.nextafter(norm, 0.0), True)):
        g, s = probe(paper, float(bound))
        c = cls(g)
        c.set_state(s)
        c.step(0.0, 0.0, [0.0])
        status = c.telemetry()["status"]
        got = c.state()[which]
        if not projected:
            assert status == 0
            assert np.array_equal(got, want)  # values: the zeros may carry either sign
        else:
            assert status == flag
            assert np.linalg.norm(got) <= bound
            np.testing.assert_allclose(got, want * (bound / norm), rtol=2e-12, atol=0)  # 1e-12 margin
    # set_state keeps the same bound: ‖X‖ = X_max accepted, one ulp above refused.
    for bound, ok in ((norm, True), (np.nextafter(norm, 0.0), False)):
        g, s = probe(paper, float(bound))
        for c in (cls(g),):
            s2 = dict(s, **{which: want})
            if ok:
                c.set_state(s2)
            else:
                with pytest.raises(ValueError, match=f"{which}: norm exceeds {which}_max"):
                    c.set_state(s2)


# ---- the NN fade ramp ---------------------------------------------------------------------------
@pytest.mark.req("GUARD-NN-FADE")
def test_fade_step_is_dt_over_fade_time():
    # nn_fade_step = T / nn_fade_s, at most 1 (a fade shorter than a sample is a switch).
    assert float(r50.paper_design().params["nn_fade_step"]) == pytest.approx(0.005 / 0.5, rel=1e-15)
    assert float(r50.paper_design(nn_fade_s=0.001).params["nn_fade_step"]) == 1.0


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("GUARD-NN-FADE")
def test_fade_ramp_at_its_ends(cls, paper):
    """The NN's share ramps by nn_fade_step per sample, clamped to [0, 1]; at 0 with the NN off it is
    out (v_ad = 0, weights frozen), one ulp above 0 it still acts. Catches a ramp that skips its
    last step, stops at -step, freezes while the share is still positive, or leaves -0.0."""
    step = float(paper.params["nn_fade_step"])
    rng = np.random.default_rng(2)
    W = rng.normal(0, 0.3, 6)
    V = rng.normal(0, 0.1, (8, 5))
    args = (0.05, 0.01, [0.02])

    def run(gain, on, n):
        c = cls(paper)
        c.set_state(_state(paper, W=W, V=V, E_hat=[0.01, -0.02, 0.03], nn_gain=gain, nn_on=on))
        out = []
        for _ in range(n):
            before = c.state()
            c.step(*args)
            out.append((before, c.telemetry(), c.state()))
        return out

    # Down from exactly one step: 0 after it (bits of +0.0), then out: v_ad = 0, W and V frozen.
    (b0_, t0, s0), (b1, t1, s1) = run(step, 0.0, 2)
    assert t0["nn_gain"] == step and bits(s0["nn_gain"][0]) == bits(0.0)
    assert t0["v_ad"] != 0.0
    assert t1["nn_gain"] == 0.0 and t1["v_ad"] == 0.0 and _same({k: s1[k] for k in "WV"}, {k: b1[k] for k in "WV"})
    # One ulp above one step: nextafter(step, 1) - step > 0 (exact, Sterbenz) remains; the NN still acts.
    above = float(np.nextafter(step, 1.0))
    (_, t0, s0), (b1, t1, s1), (b2, t2, s2) = run(above, 0.0, 3)
    assert bits(s0["nn_gain"][0]) == bits(above - step) and above - step > 0
    assert t1["v_ad"] != 0.0 and not np.array_equal(s1["W"], b1["W"])
    assert bits(s1["nn_gain"][0]) == bits(0.0) and t2["v_ad"] == 0.0 and np.array_equal(bits(s2["W"]), bits(b2["W"]))
    # One ulp below one step: clamped to +0.0, not a negative share.
    (_, _, s0), = run(float(np.nextafter(step, 0.0)), 0.0, 1)
    assert bits(s0["nn_gain"][0]) == bits(0.0)
    # Up: clamped to exactly 1 from above 1 - step; 1 stays 1.
    for gain in (1.0 - step / 2, float(np.nextafter(1.0, 0.0)), 1.0):
        (_, _, s0), = run(gain, 1.0, 1)
        assert s0["nn_gain"][0] == 1.0
    # A whole fade: nn_fade_s / T samples (one more if the sum of the steps rounds short), each one step.
    c = cls(paper)
    c.engage(False)
    gains = []
    for _ in range(110):
        c.step(*args)
        gains.append(c.telemetry()["nn_gain"])
    gains = np.array(gains)
    n_out = int(np.argmax(gains == 0.0))
    assert n_out in (100, 101) and np.all(gains[n_out:] == 0.0)
    np.testing.assert_allclose(np.diff(gains[:n_out]), -step, rtol=0, atol=1e-15)
    assert gains[n_out - 1] <= step * (1 + 1e-12)


# ---- the actuator position: û within ±act_pos ----------------------------------------------------
@pytest.mark.parametrize("cls", BACKENDS)
def test_u_hat_at_the_position_limit(cls, paper):
    """set_state takes û = ±act_pos and one ulp inside, refuses one ulp beyond; a step from there
    with a large delayed command holds û at exactly ±act_pos. Catches the limit checked with < for
    <=, a clamp on the lag step only, a position limit applied before the rate limit."""
    pos = float(paper.params["act_pos"])
    D = paper.act_delay
    for sign in (1.0, -1.0):
        for u_hat, ok in ((pos, True), (np.nextafter(pos, 0.0), True), (np.nextafter(pos, UP), False)):
            c = cls(paper)
            s = c.state()
            s["u_hat"] = np.array([sign * float(u_hat)])
            s["u_hist"] = np.full(D, sign * 1e150)  # the delayed command: at the u_hist bound
            if not ok:
                with pytest.raises(ValueError, match="u_hat: beyond the actuator position limit"):
                    c.set_state(s)
                continue
            c.set_state(s)
            c.step(0.0, 0.0, [0.0])
            assert c.telemetry()["status"] == 0 and c.telemetry()["u_hat"] == sign * float(u_hat)
            assert c.state()["u_hat"][0] == sign * pos
            # At the limit with the delayed command at the limit: no move.
            s = c.state()
            s["u_hist"] = np.full(D, sign * pos)
            c.set_state(s)
            c.step(0.0, 0.0, [0.0])
            assert c.state()["u_hat"][0] == sign * pos


# ---- the commit's check: one new state alone non-finite or beyond its bound -----------------------
QUANTITIES = ("v_rm", "v_dc", "v_ad", "v", "v_h", "u_cmd", "x_rm", "eta", "E_hat", "W", "V", "u_hat", "y")


def _would_be(design, s, y_com, y, ybar):
    """Every output and new state of one step, from the reference's blocks (the commit's inputs)."""
    p = validation.validate(design)
    ybar = np.array(ybar, dtype=float)
    with np.errstate(all="ignore"):
        y_rm_r = ref.reference_model_derivative(p, s["x_rm"], y_com)
        v_rm = ref.v_rm(p, s["x_rm"], y_rm_r)
        e_m = ref.matvec(p["C_e"], s["x_rm"]) - np.concatenate(([y], ybar))
        v_dc = ref.compensator_output(p, s["eta"], e_m)
        mu = ref.nn_input(p, design, s["v_hist"], s["y_hist"], y)
        gain = float(s["nn_gain"][0])
        active = s["nn_on"][0] != 0.0 or gain > 0.0
        v_ad, W, V = 0.0, s["W"], s["V"]
        if active:
            z, sig, raw = ref.nn_forward(p, s["W"], s["V"], mu)
            v_ad = gain * raw
            W, V = ref.nn_update(p, s["W"], s["V"], mu, z, sig, s["E_hat"])
        v = v_rm + v_dc - v_ad
        u_cmd = ref.inversion_command(p, v, y, ybar)
        v_h = ref.actuator_model_hedge(p, u_cmd, float(s["u_hat"][0]))
        u_del = ref.actuator_model_delayed_command(p, s["u_hist"], u_cmd)
        return {"v_rm": v_rm, "v_dc": v_dc, "v_ad": v_ad, "v": v, "v_h": v_h, "u_cmd": u_cmd,
                "x_rm": ref.reference_model_update(p, s["x_rm"], y_com, v_h),
                "eta": ref.compensator_update(p, s["eta"], e_m),
                "E_hat": ref.observer_update(p, s["E_hat"], ref.observer_z(e_m, s["eta"])),
                "W": W, "V": V, "u_hat": ref.actuator_model_update(p, float(s["u_hat"][0]), u_del), "y": y}


def _out_of_range(design, w):
    """The quantities docs/contract.md's rule rejects: any non-finite, and beyond the checkpoint bounds
    x_rm, η, Ê (each entry), v (v_hist), y (y_hist), u_cmd (u_hist, u_last)."""
    b = ReferenceController(design).bounds
    bad = {k for k in QUANTITIES if not np.all(np.isfinite(w[k]))}
    for k in ("x_rm", "eta", "E_hat"):
        if np.any(np.abs(w[k]) > b[k]):
            bad.add(k)
    for k, bound in (("v", b["v_hist"]), ("y", b["y_hist"]), ("u_cmd", min(b["u_hist"], b["u_last"]))):
        if abs(w[k]) > bound:
            bad.add(k)
    return bad


def _signs_of_row(M, i):
    return np.where(np.asarray(M)[i] >= 0, 1.0, -1.0)


def _case(name, paper, compensated):
    """(design, checkpoint, sample) with exactly ``name`` out of range after the step."""
    sample = (0.0, 0.0, [0.0])
    if name == "x_rm":
        # Phi_rm's last row sums to 11.9 in magnitude: x_rm at its bound with that row's signs
        # leaves it; v_RM and v_DC (equal denominators, docs/notes.md) cancel, so v stays small.
        b = ReferenceController(paper).bounds["x_rm"]
        return paper, _state(paper, x_rm=b * _signs_of_row(paper.params["Phi_rm"], 2)), sample
    if name == "E_hat":
        # Phi_o's last row sums to 3.4: Ê at its bound with those signs leaves it (NN out, so Ê
        # reaches nothing else).
        b = ReferenceController(paper).bounds["E_hat"]
        return paper, _state(paper, E_hat=b * _signs_of_row(paper.params["Phi_o"], 2), nn_on=0.0, nn_gain=0.0), sample
    if name == "eta":
        # No design from make() lets η grow while nothing else sees it (A_c Hurwitz here, and η
        # enters v_DC and the observer): Phi_c = 2 I, c_c = 0 and η's columns of Gamma_o zeroed.
        n_m = compensated.n_m
        G = np.array(compensated.params["Gamma_o"])
        G[:, n_m:] = 0.0
        g = _crafted(compensated, Phi_c=2 * np.eye(2), c_c=np.zeros(2), Gamma_o=G)
        b = ReferenceController(g).bounds["eta"]
        return g, _state(g, eta=[b, -b]), (0.01, 0.01, [0.01])
    if name == "W":
        # The bounds keep eq. 66 finite for any valid design from make(); g_W = 1e300 makes W overflow.
        g = _crafted(paper, g_W=np.full(6, 1e300))
        return g, _state(g, E_hat=[0.0, 1e10, 0.0]), sample
    if name == "V":
        g = _crafted(paper, g_V=np.full(8, 1e300))
        return g, _state(g, E_hat=[0.0, 1e10, 0.0], W=[0, 0.5, 0.5, 0.5, 0.5, 0.5]), sample
    if name == "v":
        # v = -K_D ȳ beyond the v history's bound, u_cmd = inv_v v - inv_ybar ȳ well inside its own;
        # the hedge off so x_RM does not see it.
        g = r50.paper_design(hedge=False, q_max=math.inf)
        q = 1.5 * ReferenceController(g).bounds["v_hist"] / g.info["K_D"]
        return g, _state(g), (0.0, 0.0, [q])
    if name == "u_cmd":
        # inv_v = 1e300 (M̂δ/τ of 1e-300): u_cmd overflows while v is an ordinary number.
        g = _crafted(r50.paper_design(hedge=False, q_max=math.inf), inv_v=1e300)
        return g, _state(g), (0.0, 0.0, [1e10])
    if name == "u_cmd beyond":
        g = _crafted(r50.paper_design(hedge=False, q_max=math.inf), inv_v=1e6)
        return g, _state(g), (0.0, 0.0, [1e146])
    if name == "y":
        # y beyond the y history's bound (y_max = inf) reaching nothing else: K_P = 0 in v_DC and
        # e's column of Gamma_o zeroed (Ā would not be Hurwitz with K_P = 0, so make() refuses it).
        g0 = r50.paper_design(y_max=math.inf)
        G = np.array(g0.params["Gamma_o"])
        G[:, 0] = 0.0
        g = _crafted(g0, d_c=[0.0, g0.info["K_D"]], Gamma_o=G)
        return g, _state(g), (0.0, 1.5 * ReferenceController(g).bounds["y_hist"], [0.0])
    raise KeyError(name)


@pytest.mark.parametrize("name", ["x_rm", "eta", "E_hat", "W", "V", "v", "u_cmd", "u_cmd beyond", "y"])
@pytest.mark.req("GUARD-NONFINITE-INTERNAL", "CKPT-BOUNDS")
def test_commit_rejects_one_state_alone_out_of_range(name, paper, compensated):
    """Exactly one new state (or output) would be non-finite or beyond its bound: both controllers
    reject the sample with NONFINITE_INTERNAL, return the last command, change nothing; the
    RECOVER_AFTER-th rejection in a row takes the safe state (docs/contract.md, fault tolerance) and computes
    the sample from it, or rejects it as docs/contract.md's rules say.

    Catches the commit's check forgetting that one quantity (the C++ zero_sum or all_within, the
    reference's list). Not reachable alone, so not here: û (always within ±act_pos, finite: the
    clamps; test_u_hat_at_the_position_limit and the property test), and v_RM, v_DC, v_ad, v_h
    non-finite (each feeds v or x_RM, which the test of v and x_rm cover)."""
    g, s, sample = _case(name, paper, compensated)
    s = dict(s, u_last=np.array([0.0123]))
    bad = _out_of_range(g, _would_be(g, s, *sample))
    assert bad == {name.split()[0]}, bad  # the precondition: that one alone
    args = (sample[0], sample[1], list(sample[2]))
    safe = _safe_state(g, s, sample[1], sample[2])
    for cls in BACKENDS:
        c = cls(g)
        c.set_state(s)
        for _ in range(ref.RECOVER_AFTER - 1):
            _rejected_unchanged(c, args, Status.NONFINITE_INTERNAL)
        # The RECOVER_AFTER-th internal rejection in a row: the safe state, when the measurements fit it.
        if safe is None:
            _rejected_unchanged(c, args, Status.NONFINITE_INTERNAL)
            continue
        w = _would_be(g, safe, *sample)
        u = c.step(*args)
        if _out_of_range(g, w):
            assert c.telemetry()["status"] == Status.NONFINITE_INTERNAL | Status.RECOVERED
            assert bits(u) == bits(0.0123)
        else:
            assert c.telemetry()["status"] == Status.RECOVERED
            assert bits(u) == bits(w["u_cmd"])  # computed from the safe state, by the same blocks
            after = c.state()
            assert after["nn_on"][0] == 0.0 and np.array_equal(after["W"], ref.flush(np.asarray(g.params["W0"])))


def _safe_state(design, s, y, ybar):
    """docs/contract.md, "The safe state": NN out, W and V at W0 and V0, x_RM at the measurements (y_RM = y and
    the derivative each ȳ measures), compensator and observer at 0, the NN's history at y (v at 0);
    the actuator model and its delay line stay. None when the measurements exceed the state bounds."""
    b = ReferenceController(design).bounds
    C_e = np.asarray(design.params["C_e"])
    x_rm = np.zeros(design.r)
    x_rm[0] = y
    if not (abs(y) <= b["x_rm"] and abs(y) <= b["y_hist"]):
        return None
    for i, q in enumerate(ybar):
        j = int(np.flatnonzero(C_e[1 + i])[0])
        x_rm[j] = q / C_e[1 + i, j]
        if not abs(x_rm[j]) <= b["x_rm"]:
            return None
    return dict(s, x_rm=ref.flush(x_rm), eta=np.zeros(design.n_c), E_hat=np.zeros(design.n_e),
                W=ref.flush(np.asarray(design.params["W0"])), V=ref.flush(np.asarray(design.params["V0"])),
                v_hist=np.zeros(design.len_v_hist), y_hist=np.full(design.len_y_hist, float(y)),
                nn_on=np.zeros(1), nn_gain=np.zeros(1))


# ---- design.make: each refusal at its boundary ---------------------------------------------------
def _generic(**kw):
    """The paper's numbers as plain make() arguments (r = 3, θ and q measured)."""
    d = dict(rate_hz=200.0, r=3, b0=36.0, a=[0, 0, 36.0], inv_c=[1, 0, 0, 0], inv_cbar=[[0], [1], [1], [1]],
             d_r=-600.0, rm_den=[2000, 420, 36], rm_num=2000.0, C_e=[[1, 0, 0], [0, 1, 0]],
             d_c=[55.56, 11.67], n1=5, n2=5, a_sigma=[2, 1.6, 1.2, 0.8, 0.2], gamma_W=50, gamma_V=10,
             k_sigma=5, act_tau=0.04, act_delay=6, act_rate=1.36, act_pos=0.136)
    d.update(kw)
    return d


def _contraction(d_r_true, d_r):
    """Eq. 20: |(∂h_r/∂u)/(∂ĥ_r/∂u) - 1| < 1, the condition eq. 21-23 are sufficient for."""
    return abs(d_r_true / d_r - 1.0) < 1.0


@pytest.mark.parametrize("d_r_true", [-1200.0, 1200.0, -965.6675])
@pytest.mark.req("EQ-20", "EQ-21", "EQ-22", "EQ-23")
def test_effectiveness_estimate_at_half_the_true_value(d_r_true):
    """Eq. 22-23: |d_r| > |d_r_true| / 2 with the same sign (eq. 21). Exactly half refused, one ulp
    more accepted; the opposite sign refused; any overestimate accepted; each as eq. 20 says.
    Catches >= for >, the bound on d_r_true instead of its half, a missing sign check."""
    half = d_r_true / 2
    cases = [(half, False), (np.nextafter(half, math.copysign(UP, half)), True),
             (np.nextafter(half, 0.0), False), (-d_r_true, False), (d_r_true, True), (10 * d_r_true, True),
             (-np.nextafter(half, math.copysign(UP, half)), False)]
    for d_r, ok in cases:
        d_r = float(d_r)
        assert _contraction(d_r_true, d_r) == ok, d_r
        if ok:
            make(**_generic(d_r=d_r, d_r_true=d_r_true))
        else:
            with pytest.raises(ValueError, match="d_r: (sign differs|.* must exceed half)"):
                make(**_generic(d_r=d_r, d_r_true=d_r_true))
    for bad in (math.inf, -math.inf, 0.0, -0.0):
        with pytest.raises(ValueError, match="d_r: "):
            make(**_generic(d_r=bad, d_r_true=d_r_true))


@pytest.mark.req("EQ-22", "EQ-23")
def test_paper_estimate_at_half():
    # M̂δ = Mδ/2 exactly is the boundary of eq. 22 (refused); one ulp more of the ratio is accepted.
    with pytest.raises(ValueError, match="must exceed half"):
        r50.paper_design(md_hat_ratio=0.5)
    r50.paper_design(md_hat_ratio=float(np.nextafter(0.5, 1.0)))
    with pytest.raises(ValueError, match="sign differs"):
        r50.paper_design(md_hat_ratio=-1.0)


EPS = 1e-9  # a margin the Lyapunov solve and place_poles still handle; exact 0 where the matrix allows


def _poly_coeffs(pole):
    """α_0, α_1, α_2 of (s - pole)(s² + 16 s + 100): eigenvalues pole and -8 ± 6i."""
    return [-100.0 * pole, 100.0 - 16.0 * pole, 16.0 - pole]


@pytest.mark.parametrize("pole, ok", [(0.0, False), (EPS, False), (-EPS, True)])
@pytest.mark.req("EQ-51")
def test_reference_model_hurwitz_margin(pole, ok):
    """rm_den: a pole at 0 or +ε refused, -ε accepted (eq. 51: A_RM Hurwitz). Catches <= 0 allowed."""
    kw = _generic(rm_den=_poly_coeffs(pole), rm_num=100.0)
    if ok:
        g = make(**kw)
        assert np.max(np.linalg.eigvals(g.info["A_rm"]).real) == pytest.approx(-EPS, rel=1e-4)
    else:
        with pytest.raises(ValueError, match="rm_den: must be Hurwitz"):
            make(**kw)


@pytest.mark.parametrize("pole, ok", [(0.0, False), (EPS, False), (-EPS, True)])
def test_error_dynamics_hurwitz_margin(pole, ok):
    """Ā of eq. 30 through the PD gains: s³ + a_2 s² + b0 d_c1 s + b0 d_c0 with a pole at 0, +ε, -ε."""
    c0, c1, c2 = _poly_coeffs(pole)
    kw = _generic(b0=1.0, a=[0.0, 0.0, c2], d_c=[c0, c1])
    if ok:
        g = make(**kw)
        assert np.max(g.info["eig_Abar"].real) == pytest.approx(-EPS, rel=1e-4)
    else:
        with pytest.raises(ValueError, match=r"Abar \(compensator: d_c, A_c, B_c, c_c\): must be Hurwitz"):
            make(**kw)


@pytest.mark.parametrize("pole, ok", [(0.0, False), (EPS, False), (-EPS, True)])
@pytest.mark.req("EQ-27")
def test_compensator_pole_hurwitz_margin(pole, ok):
    """Ā with a compensator state (n_c = 1, B_c = 0 so its pole is A_c itself): 0 and +ε refused."""
    kw = _generic(A_c=[[pole]], B_c=[[0.0, 0.0]], c_c=[1.0])
    if ok:
        g = make(**kw)
        assert g.n_c == 1 and np.max(g.info["eig_Abar"].real) == -EPS
    else:
        with pytest.raises(ValueError, match=r"Abar \(compensator"):
            make(**kw)


@pytest.mark.parametrize("pole, ok", [(0.0, False), (5e-324, False), (-5e-324, True), (EPS, False), (-EPS, True)])
@pytest.mark.req("EQ-33")
def test_observer_hurwitz_margin(pole, ok):
    """Ā - K C̄ (eq. 33-34) with K chosen so that it is triangular, diag(pole, -40, -36): its
    eigenvalues are exact, so the margin is tested to the smallest double. Catches <= 0 allowed."""
    Abar = make(**_generic()).info["Abar"]
    K = np.zeros((3, 2))
    K[:, 0] = Abar[:, 0] - np.array([pole, 0.0, 0.0])
    K[:, 1] = Abar[:, 1] - np.array([0.0, -40.0, 0.0])
    Atil = Abar - K @ np.array([[1.0, 0, 0], [0, 1.0, 0]])
    assert np.array_equal(Atil, np.array([[pole, 0, 0], [0, -40.0, 1.0], [0, 0, -36.0]]))
    if ok:
        g = make(**_generic(K=K))
        assert np.max(g.info["eig_Atil"].real) == pole
    else:
        with pytest.raises(ValueError, match=r"K \(Abar - K Cbar\): must be Hurwitz"):
            make(**_generic(K=K))


# ---- the compiled capacities, exactly at their bounds ------------------------------------------------
@pytest.mark.parametrize("cls", [Controller, ReferenceController])
def test_capacities_are_exact(cls):
    """act_delay = DCAP fills the delay line and nn_spacing = 16 the history (n1 = 5: 4 d = HCAP
    samples of y): both accepted and run; one more of either is refused naming its field, by both."""
    from aofc_rt.spec import DCAP, HCAP
    assert HCAP == 64                                 # the spacing below is chosen for it
    for kw in ({"act_delay": DCAP}, {"nn_spacing": 16}):
        g = make(**_generic(**kw))
        assert g.act_delay <= DCAP and g.len_y_hist <= HCAP and max(g.act_delay, g.len_y_hist) in (DCAP, HCAP)
        c = cls(g)
        c.step(0.01, 0.0, [0.0])
        assert c.telemetry()["status"] == Status.OK
    for kw, field in (({"act_delay": DCAP + 1}, "act_delay"), ({"nn_spacing": 17}, "nn_spacing")):
        with pytest.raises(ValueError, match=f"^{field}: "):
            cls(make(**_generic(**kw)))


@pytest.mark.parametrize("cls", [Controller, ReferenceController])
def test_actuator_model_factor_interval_is_half_open(cls, paper):
    """act_alpha = 1 - exp(-T/τ) is in (0, 1]: 1 (no lag, τ -> 0) is accepted and runs; one ulp
    above 1 and 0 are refused, by both."""
    c = cls(_crafted(paper, act_alpha=1.0))
    for _ in range(paper.act_delay + 1):
        c.step(0.01, 0.0, [0.0])
    assert c.telemetry()["status"] == Status.OK
    for bad in (float(np.nextafter(1.0, 2.0)), 0.0):
        with pytest.raises(ValueError, match=r"^act_alpha: must be in \(0, 1\]"):
            cls(_crafted(paper, act_alpha=bad))
