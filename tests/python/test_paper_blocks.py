"""Each block against the paper and first principles, not only C++ against NumPy.

Every expected value here is written out from the paper (equation numbers are the paper's) or from
docs/notes.md's "Design choices", independently of the function being checked: μ (eq. 38) from the
samples fed in, the weight laws (eq. 66) and their exact-leakage discretisation, σ' against a finite
difference, the actuator model's step response in closed form, the R-50 plant from the printed
numbers of eq. 68-69. Each test names the bug it catches. Both implementations (the C++
``Controller`` and ``aofc_rt.reference.Controller``) are checked through ``state()`` and
``telemetry()``. Equality of bits uses raw uint64 (``conftest.bits``); where the test computes a
formula in another order than the code, it compares with a relative tolerance of 1e-12 of the sum
of the magnitudes of the terms, and says so.
"""
import math

import numpy as np
import pytest
from conftest import bits
from hypothesis import example, given, settings
from hypothesis import strategies as st

import aofc_rt
from aofc_rt import Controller, r50
from aofc_rt import reference as ref
from aofc_rt.design import random_design
from aofc_rt.reference import Controller as ReferenceController
from aofc_rt.reference import Status

BACKENDS = [Controller, ReferenceController]
DEG = math.pi / 180.0
REL = 1e-12  # for a formula evaluated in another order than the code: a few ulps of the terms' sum


# ---- designs ------------------------------------------------------------------------------------
def _design_with_spacing(dims, d):
    """The first random_design (seeds 0, 1, ...) of these dimensions with NN spacing d."""
    for seed in range(200):
        try:
            g = random_design(np.random.default_rng(seed), *dims)
        except RuntimeError:
            continue
        if g.nn_spacing == d and g.params["adaptive"] == 1.0 and g.act_delay >= 2:
            return g
    raise AssertionError(f"no random design {dims} with nn_spacing {d}")


@pytest.fixture(scope="module")
def paper():
    return r50.paper_design()


@pytest.fixture(scope="module")
def spaced3():
    """A compensator (n_c = 2), NN spacing d = 3, non-unit mu_scale, non-zero W0 and V0."""
    g = _design_with_spacing((3, 2, 1, 5, 6), 3)
    assert g.dims in aofc_rt.instantiations()
    return g


@pytest.fixture(scope="module", params=["paper", "spaced3"])
def design(request, paper, spaced3):
    return {"paper": paper, "spaced3": spaced3}[request.param]


def _set(c, **entries):
    s = c.state()
    for k, v in entries.items():
        s[k] = np.array(v, dtype=np.float64).reshape(s[k].shape)
    c.set_state(s)
    return c.state()


def _random_weights(design, rng, frac=0.4):
    """W, V with norms frac * W_max, frac * V_max (within the bounds, far from the projection)."""
    p = design.params
    W = rng.normal(0, 1, design.sizes["n_w"])
    V = rng.normal(0, 1, (design.n_mu, design.n2))
    return W * (frac * float(p["W_max"]) / np.linalg.norm(W)), V * (frac * float(p["V_max"]) / np.linalg.norm(V))


def _sigmoid(x):
    return 1.0 / (1.0 + np.exp(-x))


# ---- eq. 38: which past samples enter μ, in which slots ----------------------------------------
def _mu_eq38(design, v_seq, y_seq, k):
    """μ(k) = scale ⊙ [1, v(k-1), v(k-1-d), …, v(k-1-(n1-r-1)d), y(k), y(k-d), …, y(k-(n1-1)d)].

    Eq. 38 with the project's choice of the previous sample's v (v holds v_ad, assumption 3);
    samples before k = 0 are 0 (reset). Indexed by absolute sample number, not by history slot."""
    d, n1, r = design.nn_spacing, design.n1, design.r

    def at(seq, i):
        return seq[i] if i >= 0 else 0.0

    raw = [1.0] + [at(v_seq, k - 1 - j * d) for j in range(n1 - r)] + [at(y_seq, k - j * d) for j in range(n1)]
    assert len(raw) == 2 * n1 - r + 1 == design.n_mu  # remark 4: μ ∈ R^(2 n1 - r + 1)
    return np.asarray(design.params["mu_scale"]) * np.array(raw)


def _mu_buggy(design, v_seq, y_seq, k):
    """The catalogue's bug: y[k-1-(j-1)d] instead of y[k-jd] for j >= 1."""
    d = design.nn_spacing
    mu = _mu_eq38(design, v_seq, y_seq, k).copy()
    n_v = design.n1 - design.r
    for j in range(1, design.n1):
        i = k - 1 - (j - 1) * d
        mu[1 + n_v + j] = design.params["mu_scale"][1 + n_v + j] * (y_seq[i] if i >= 0 else 0.0)
    return mu


def _v_ad(W, V, a, mu, gain):
    """Eq. 39 with the bias as W[0]: gain (W_0 + Σ_j W_{j+1} σ(a_j (Vᵀμ)_j)), and the scale of its
    rounding: the magnitudes of the terms plus the rounding of z = Vᵀμ carried through σ' <= a/4."""
    z = V.T @ mu
    assert np.all(np.abs(a * z) < 40)  # inside the clip: σ is the plain sigmoid
    terms = W[1:] * _sigmoid(a * z)
    z_mag = np.abs(V).T @ np.abs(mu)
    scale = abs(W[0]) + np.abs(terms).sum() + (np.abs(W[1:]) * a / 4 * z_mag).sum()
    return gain * (W[0] + terms.sum()), abs(gain) * scale


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("EQ-36", "EQ-38", "EQ-39")
def test_mu_holds_the_samples_of_eq_38(cls, design):
    """μ = scale ⊙ [1, v(k-1), v(k-1-d), …, y(k), y(k-d), …] exactly, from a known sequence of y.

    Catches: μ taking y[k-1-(j-1)d] instead of y[k-jd], v(k) instead of v(k-1), spacing 1 instead
    of d, a history shifted before it is read, mu_scale on the wrong slot. Checked twice: the
    histories in state() read through reference.nn_input (bits), and the controller's own μ through
    its v_ad (telemetry) against eq. 39 evaluated on the expected μ."""
    p, d = design.params, design.nn_spacing
    rng = np.random.default_rng(3)
    c = cls(design)
    W, V = _random_weights(design, rng, frac=0.15)
    _set(c, W=W, V=V)
    y_max = min(float(p["y_max"]), 1.0)
    n = design.len_y_hist + 2 * d + 4
    y_seq = list(0.5 * y_max * np.sin(0.9 * np.arange(n) + 0.3) + 0.01 * np.arange(n))  # all distinct
    v_seq, bug_seen = [], False
    for k in range(n):
        s = c.state()
        expected = _mu_eq38(design, v_seq, y_seq, k)
        got = ref.nn_input(p, design, s["v_hist"], s["y_hist"], y_seq[k])
        assert np.array_equal(bits(got), bits(expected)), k
        c.step(0.02, y_seq[k], [0.01] * design.n_ybar)
        t = c.telemetry()
        assert t["status"] == 0, k
        want, scale = _v_ad(s["W"], s["V"], p["a_sigma"], expected, float(s["nn_gain"][0]))
        # np's matmul and sum run in another order than the core's loops: tolerance, not bits.
        assert abs(t["v_ad"] - want) <= REL * scale, k
        bug, _ = _v_ad(s["W"], s["V"], p["a_sigma"], _mu_buggy(design, v_seq, y_seq, k), float(s["nn_gain"][0]))
        bug_seen |= abs(t["v_ad"] - bug) > 1e3 * REL * scale
        v_seq.append(t["v"])
    assert bug_seen  # the check can fail: the catalogue's bug gives another v_ad


@pytest.mark.req("EQ-38")
def test_nn_input_count_is_remark_4(paper):
    # The paper's R-50 choice: n1 = 5, r = 3, so 2 n1 - r + 1 = 8 inputs; d = 10 ms = 2 samples at 200 Hz.
    assert (paper.n1, paper.r, paper.n_mu, paper.nn_spacing) == (5, 3, 8, 2)
    assert r50.paper_design(rate_hz=100.0).nn_spacing == 1 and r50.paper_design(rate_hz=500.0).nn_spacing == 5


# ---- eq. 66: one step of the weight laws ---------------------------------------------------------
@pytest.mark.req("EQ-66")
def test_leakage_factors_are_their_closed_forms(design):
    """λ_W = exp(-Γ_W k T), λ_V = exp(-Γ_V k T), g = (1 - λ)/k from design.info and dt.

    Catches λ_V computed with Γ_W (or the other way), g = T (forward Euler), a missing k."""
    info, p, T = design.info, design.params, design.dt
    lam_W, lam_V = math.exp(-info["gamma_W"] * info["k_sigma"] * T), math.exp(-info["gamma_V"] * info["k_sigma"] * T)
    assert abs(lam_W - lam_V) > 1e-3  # Γ_W ≠ Γ_V in both designs: a mix-up shows
    k = info["k_sigma"]
    np.testing.assert_allclose(p["lambda_W"], np.full(design.sizes["n_w"], lam_W), rtol=1e-15)
    np.testing.assert_allclose(p["lambda_V"], np.full(design.n_mu, lam_V), rtol=1e-15)
    np.testing.assert_allclose(p["g_W"], np.full(design.sizes["n_w"], (1 - lam_W) / k), rtol=1e-14)
    np.testing.assert_allclose(p["g_V"], np.full(design.n_mu, (1 - lam_V) / k), rtol=1e-14)


def test_paper_adaptation_gains(paper):
    # Γ_V = 10 I, Γ_W = 50 I, k = 5, a = [2, 1.6, 1.2, 0.8, 0.2], five hidden neurons, W0 = V0 = 0.
    assert (paper.info["gamma_W"], paper.info["gamma_V"], paper.info["k_sigma"]) == (50.0, 10.0, 5.0)
    assert paper.params["a_sigma"].tolist() == [2.0, 1.6, 1.2, 0.8, 0.2] and paper.n2 == 5
    assert not np.any(paper.params["W0"]) and not np.any(paper.params["V0"])


@pytest.mark.req("EQ-79")
def test_sigmoid_derivative_is_a_sigma_one_minus_sigma():
    """σ'(z) = d/dz σ(a z) = a σ (1 - σ), against a central difference (the form nn_update uses)."""
    z = np.linspace(-6, 6, 49)
    for a in (2.0, 1.6, 0.2):
        s = _sigmoid(a * z)
        h = 1e-5
        fd = (_sigmoid(a * (z + h)) - _sigmoid(a * (z - h))) / (2 * h)
        # Truncation h² σ'''/6 and cancellation 1e-16/h: about 1e-10 either way.
        np.testing.assert_allclose(a * s * (1 - s), fd, rtol=1e-7, atol=1e-10)


def _rk4_leaky(X, X0, grad, gamma, k, T, n=200):
    """X(T) of X' = -Γ [grad + k (X - X0)] with grad held (eq. 66 over one sample), RK4 on n steps."""
    f = lambda x: -gamma * (grad + k * (x - X0))  # noqa: E731
    h = T / n
    for _ in range(n):
        k1 = f(X)
        k2 = f(X + 0.5 * h * k1)
        k3 = f(X + 0.5 * h * k2)
        k4 = f(X + h * k3)
        X = X + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
    return X


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("EQ-66")
def test_one_step_of_the_weight_laws_is_eq_66(cls, design):
    """Ŵ̇ = -Γ_W[(σ̄ - σ̄'V̄ᵀμ) ÊᵀPB̄ + k(Ŵ - Ŵ0)], V̇ = -Γ_V[μ ÊᵀPB̄ Ŵᵀσ̄' + k(V̂ - V̂0)] over one sample.

    Written out here: B̄ = b̄ b0, σ̄ = [1, σ], σ̄' = diag(0, σ') (the output bias), the biases of
    the hidden layer in row 0 of V (μ0 = 1), and X+ = X0 + λ (X - X0) - (1 - λ)/k · grad (docs/notes.md,
    Design choices), that formula itself checked against an RK4 integration of the law.
    Catches: the -σ'Vᵀμ term dropped or with the wrong sign, σ' = σ(1 - σ) without a, the output
    bias's row taking σ or W[0] entering Wᵀσ', Ê+ used instead of Ê, Γ_W and Γ_V swapped, V
    updated with the new W, leakage toward 0 instead of W0/V0."""
    p, info, T = design.params, design.info, design.dt
    rng = np.random.default_rng(7)
    c = cls(design)
    W, V = _random_weights(design, rng)
    E_hat = rng.normal(0, 0.05, design.n_e)
    v_hist = rng.normal(0, 0.3, design.len_v_hist)
    y_hist = rng.uniform(-0.5, 0.5, design.len_y_hist)
    s = _set(c, W=W, V=V, E_hat=E_hat, v_hist=v_hist, y_hist=y_hist, nn_gain=1.0, nn_on=1.0)
    y = 0.3
    c.step(0.01, y, [0.02] * design.n_ybar)
    assert c.telemetry()["status"] == 0  # accepted, not projected
    new = c.state()

    # μ by eq. 38 from the histories (newest first: v_hist[i] = v(k-1-i), y_hist[i] = y(k-1-i)).
    d, n_v = design.nn_spacing, design.n1 - design.r
    raw = [1.0] + [s["v_hist"][j * d] for j in range(n_v)] + [y] + [s["y_hist"][j * d - 1] for j in range(1, design.n1)]
    mu = np.asarray(p["mu_scale"]) * np.array(raw)
    a = np.asarray(p["a_sigma"])
    W, V, W0, V0 = s["W"], s["V"], np.asarray(p["W0"]), np.asarray(p["V0"])
    z = V.T @ mu                                            # V̄ᵀμ, row 0 of V the hidden biases
    assert np.all(np.abs(a * z) < 40)
    sig = _sigmoid(a * z)
    dsig = a * sig * (1 - sig)                              # σ' (checked against a difference above)
    h = 1e-6
    np.testing.assert_allclose(dsig, (_sigmoid(a * (z + h)) - _sigmoid(a * (z - h))) / (2 * h), rtol=1e-7)
    bbar = np.zeros(design.n_e)
    bbar[design.r - 1] = 1.0
    Bbar = bbar * float(p["b0"])                            # B̄ = b̄ b0 (docs/notes.md, Design choices)
    rerr = float(s["E_hat"] @ (info["P"] @ Bbar))           # Êᵀ P B̄, with the Ê before the step
    sig_bar = np.concatenate(([1.0], sig))                  # σ̄ = [1, σ]
    dsig_z = np.concatenate(([0.0], dsig * z))              # σ̄' V̄ᵀμ with σ̄'_0 = 0
    grad_W = (sig_bar - dsig_z) * rerr
    WT_dsig = W[1:] * dsig                                  # Ŵᵀ σ̄' (W[0] meets σ̄'_0 = 0)
    grad_V = np.outer(mu, rerr * WT_dsig)
    assert np.abs(dsig_z * rerr).max() > 1e-4 * np.abs(grad_W).max()  # the -σ'Vᵀμ term matters here

    kk = info["k_sigma"]
    lam_W, lam_V = math.exp(-info["gamma_W"] * kk * T), math.exp(-info["gamma_V"] * kk * T)
    W_exp = W0 + lam_W * (W - W0) - (1 - lam_W) / kk * grad_W
    V_exp = V0 + lam_V * (V - V0) - (1 - lam_V) / kk * grad_V
    # Other order (np matmul, P B̄ recomputed): tolerance relative to the magnitudes of the terms.
    W_scale = np.abs(W0) + np.abs(lam_W * (W - W0)) + np.abs((1 - lam_W) / kk * grad_W) + 1e-300
    V_scale = np.abs(V0) + np.abs(lam_V * (V - V0)) + np.abs((1 - lam_V) / kk * grad_V) + 1e-300
    assert np.all(np.abs(new["W"] - W_exp) <= REL * W_scale)
    assert np.all(np.abs(new["V"] - V_exp) <= REL * V_scale)
    # The discretisation is the exact solution of eq. 66 over T with the learning term held.
    np.testing.assert_allclose(new["W"], _rk4_leaky(W, W0, grad_W, info["gamma_W"], kk, T), rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(new["V"], _rk4_leaky(V, V0, grad_V, info["gamma_V"], kk, T), rtol=1e-9, atol=1e-14)
    # Each named bug would be seen: dropping -σ'Vᵀμ, or swapping Γ_W/Γ_V, moves W or V past the tolerance.
    W_noterm = W0 + lam_W * (W - W0) - (1 - lam_W) / kk * sig_bar * rerr
    assert np.abs(W_noterm - new["W"]).max() > 1e3 * REL * W_scale.max()
    V_swapped = V0 + lam_W * (V - V0) - (1 - lam_W) / kk * grad_V
    assert np.abs(V_swapped - new["V"]).max() > 1e3 * REL * V_scale.max()


@pytest.mark.req("EQ-66", "GUARD-NN-FADE")
def test_weights_freeze_while_the_nn_is_out(paper):
    # With the NN out (gain 0) eq. 66 is not integrated: W, V keep their bits (docs/contract.md: "the weights freeze").
    for cls in BACKENDS:
        c = cls(paper)
        W, V = _random_weights(paper, np.random.default_rng(1))
        s = _set(c, W=W, V=V, E_hat=[0.1, -0.2, 0.3], nn_gain=0.0, nn_on=0.0)
        for _ in range(3):
            c.step(0.1, 0.05, [0.2])
            assert c.telemetry()["v_ad"] == 0.0
        assert np.array_equal(bits(c.state()["W"]), bits(s["W"])) and np.array_equal(bits(c.state()["V"]), bits(s["V"]))


# ---- Fig. 2 / eq. 70: the actuator model ---------------------------------------------------------
def _model_run(p, u_cmds):
    """û before each sample, through the reference's actuator model blocks (delay line newest first)."""
    D = int(p["act_delay"])
    hist = [0.0] * D
    u_hat, out = 0.0, []
    for u in u_cmds:
        out.append(u_hat)
        u_del = ref.actuator_model_delayed_command(p, np.array(hist), u)
        u_hat = ref.actuator_model_update(p, u_hat, u_del)
        hist = ([u] + hist)[:D]
    return np.array(out)


def test_actuator_model_constants_are_the_papers(paper):
    # τ = 0.04 s, T_D = 30 ms (6 samples at 200 Hz), ±7.8°, ±78°/s, the lag discretised exactly.
    p, T = paper.params, paper.dt
    assert paper.info["act_tau"] == 0.04 and paper.act_delay == 6 and int(p["act_delay"]) == 6
    assert r50.paper_design(rate_hz=100.0).act_delay == 3
    assert float(p["act_pos"]) == pytest.approx(7.8 * DEG, rel=1e-15)
    assert paper.info["act_rate"] == pytest.approx(78 * DEG, rel=1e-15)
    assert float(p["act_rate_step"]) == pytest.approx(78 * DEG * T, rel=1e-15)
    assert float(p["act_alpha"]) == pytest.approx(1 - math.exp(-T / 0.04), rel=1e-14)


@pytest.mark.req("EQ-49")
def test_actuator_model_step_response(design):
    """Dead time of exactly act_delay samples, then 1 - exp(-nT/τ) below the rate limit; rate·T per
    sample when a big step saturates the rate; exactly ±act_pos at the position limit.

    Catches: the model reading the newest command (dead time 1), delay off by one, the lag as
    forward Euler (T/τ instead of 1 - exp(-T/τ)), no rate limit, rate limit per second instead of
    per sample, no position limit, limits applied before the lag."""
    p, T = design.params, design.dt
    D, tau = design.act_delay, design.info["act_tau"]
    rate, pos = design.info["act_rate"], float(p["act_pos"])
    n = np.arange(60)
    # Small step: below the rate limit from the start.
    c = min(0.5 * rate * T / (1 - math.exp(-T / tau)), 0.5 * pos)
    u = _model_run(p, [c] * len(n))
    assert not np.any(u[:D + 1])  # exactly zero up to and including sample D
    assert u[D + 1] != 0.0
    want = c * (1 - np.exp(-(n[D:] - D) * T / tau))
    np.testing.assert_allclose(u[D:], want, rtol=1e-12, atol=1e-18)  # recursion vs closed form
    # A step that saturates the rate: Δû = rate T exactly while the lag asks for more.
    c = min(0.99 * pos, 20 * rate * T / (1 - math.exp(-T / tau)))
    assert (1 - math.exp(-T / tau)) * c > rate * T  # the lag asks for more than the rate allows
    for sign in (1.0, -1.0):
        u = _model_run(p, [sign * c] * len(n))
        du = np.diff(u)
        assert np.all(np.abs(du) <= float(p["act_rate_step"]) * (1 + 1e-15))  # the difference rounds
        assert du[D] == sign * float(p["act_rate_step"])  # the clamp returns the limit itself
        assert float(p["act_rate_step"]) == pytest.approx(rate * T, rel=1e-15)
        assert abs(du[D]) < (1 - math.exp(-T / tau)) * c  # the rate limit, not the lag, moved it
    # A step beyond the position limit: ramps at the rate limit, stops at exactly ±act_pos.
    for sign in (1.0, -1.0):
        u = _model_run(p, [sign * 10 * pos] * 400)
        assert np.all(np.abs(u) <= pos)
        assert u[-1] == sign * pos
        ramp = u[D + 1:D + 4]
        np.testing.assert_allclose(ramp, sign * rate * T * np.arange(1, 4), rtol=1e-13)


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("EQ-49")
def test_controller_u_hat_is_the_actuator_model(cls, paper):
    """The controller's telemetry u_hat under a constant u_cmd: the same closed forms.

    With the NN and the hedge off, y_com = 0 and a constant y, the reference model stays at 0
    and u_cmd = -(inv_v K_P + inv_y) y is a step at sample 0. Catches the controller feeding the
    model something else than u_cmd delayed by act_delay (e.g. this sample's u_cmd, or v)."""
    g = r50.paper_design(adaptive=False, hedge=False)
    T, D, tau, pos = g.dt, g.act_delay, g.info["act_tau"], float(g.params["act_pos"])
    rate_T = g.info["act_rate"] * T
    for y0, kind in ((0.002, "lag"), (0.3, "limits")):
        c = cls(g)
        u_hat, u_cmd = [], []
        for _ in range(120):
            c.step(0.0, y0, [0.0])
            t = c.telemetry()
            assert t["status"] == 0
            u_hat.append(t["u_hat"])
            u_cmd.append(t["u_cmd"])
        cmd = u_cmd[0]
        assert np.array_equal(bits(u_cmd), bits([cmd] * len(u_cmd)))  # a step of u_cmd
        u_hat = np.array(u_hat)
        assert not np.any(u_hat[:D + 1]) and u_hat[D + 1] != 0.0
        if kind == "lag":
            assert abs(cmd) * (1 - math.exp(-T / tau)) < rate_T
            k = np.arange(D, len(u_hat))
            np.testing.assert_allclose(u_hat[D:], cmd * (1 - np.exp(-(k - D) * T / tau)), rtol=1e-12, atol=1e-18)
        else:
            assert abs(cmd) > 2 * pos
            assert np.all(np.abs(u_hat) <= pos) and u_hat[-1] == math.copysign(pos, cmd)
            assert np.all(np.abs(np.diff(u_hat)) <= rate_T * (1 + 1e-15))
            np.testing.assert_allclose(u_hat[D + 1:D + 5], math.copysign(rate_T, cmd) * np.arange(1, 5), rtol=1e-13)


# ---- eq. 68-70: the R-50 plant from the printed numbers ------------------------------------------
# Eq. 69 as printed, x = [u, q, θ, β, w].
PAPER_EQ69 = dict(Xu=-0.0553, Xq=1.413, Xth=-32.1731, Xb=-19.9033, Xw=0.0039, Mu=0.2373, Mq=-6.9424,
                  Mb=68.2896, Mw=0.002, Bu=0.0101, Bb=-2.1633, Zu=-0.0027, Zq=-0.0236, Zth=-0.2358,
                  Zb=-0.1233, Zw=-0.5727, Xd=11.2579, Md=-38.6267, Bd=-4.2184, Zd=0.0698)


def _paper_A_B():
    c = PAPER_EQ69
    A = [[c["Xu"], c["Xq"], c["Xth"], c["Xb"], c["Xw"]],
         [c["Mu"], c["Mq"], 0.0, c["Mb"], c["Mw"]],
         [0.0, 1.0, 0.0, 0.0, 0.0],                  # θ̇ = q
         [c["Bu"], -1.0, 0.0, c["Bb"], 0.0],         # β̇ = B_u u - q + B_β β + B_δ δ
         [c["Zu"], c["Zq"], c["Zth"], c["Zb"], c["Zw"]]]
    return np.array(A), np.array([c["Xd"], c["Md"], 0.0, c["Bd"], c["Zd"]])


def test_r50_matrices_are_the_printed_numbers():
    """r50.A, r50.B bit for bit the literals of eq. 68-69 (catches two swapped digits of M_q)."""
    A, B = _paper_A_B()
    assert np.array_equal(bits(r50.A), bits(A)) and np.array_equal(bits(r50.B), bits(B))
    # The plant integrates those matrices: x' = A x + B δ.
    plant = r50.Plant(dt=0.005)
    plant.x = np.array([0.3, -0.2, 0.1, 0.05, -0.4])
    plant.delta = 0.01
    xdot, _ = plant.derivatives(0.0)
    np.testing.assert_allclose(xdot, A @ plant.x + B * plant.delta, rtol=1e-15, atol=1e-17)


def test_r50_actuator_constants_and_step():
    """τ = 0.04 s, T_D = 30 ms, ±7.8°, ±78°/s (eq. 70 and the text after Fig. 5), in the constants and
    in the plant's δ step response: zero until T_D, then the lag; at the limits a ramp of 78°/s up
    to 7.8°. Catches a wrong τ or delay, limits in degrees, a rate limit per sample."""
    assert r50.TAU == 0.04 and r50.T_D == 0.03
    assert r50.POS_LIMIT == pytest.approx(7.8 * math.pi / 180, rel=1e-15)
    assert r50.RATE_LIMIT == pytest.approx(78 * math.pi / 180, rel=1e-15)
    dt = 0.005
    small = r50.Plant(dt=dt)
    assert small.tau == 0.04 and small.T_D == pytest.approx(0.03, rel=1e-12)
    big = r50.Plant(dt=dt)
    c_small, c_big = 0.01, 1.0  # 0.01/τ = 0.25 rad/s < 78°/s; 1 rad is beyond 7.8°
    for k in range(1, 61):
        small.step(c_small)
        big.step(c_big)
        t = k * dt
        if t <= 0.03 + 1e-12:
            assert small.delta == 0.0 and big.delta == 0.0, k
        else:
            # RK4 on 0.5 ms sub-steps: error (h/τ)^5/120 ≈ 3e-12 relative per sub-step.
            assert small.delta == pytest.approx(c_small * (1 - math.exp(-(t - 0.03) / 0.04)), rel=1e-9), k
            ramp = 78 * DEG * (t - 0.03)
            if ramp < 7.8 * DEG - 78 * DEG * small.h:
                assert big.delta == pytest.approx(ramp, rel=1e-12), k       # exactly 78°/s
            elif ramp < 7.8 * DEG + 78 * DEG * dt:
                # RK4 across the corner of the position limit: behind the ramp by under one sub-step.
                assert 0 <= min(ramp, 7.8 * DEG) - big.delta <= 78 * DEG * small.h, k
            else:
                assert big.delta == r50.POS_LIMIT, k                          # held exactly at 7.8°


@pytest.mark.req("EQ-13")
def test_paper_inversion_from_the_printed_numbers(paper):
    # Eq. 77 with eq. 69's M_δ, M_q typed in, M̂δ = 0.7 Mδ, M̂q = 2 Mq, p = 36 (eq. 72), τ = 0.04:
    # δ_cmd = (τ/M̂δ)[p v - M̂q (M̂q + p) q]; eq. 81: v_h = (M̂δ/τp)(δ_cmd - δ̂).
    md, mq, tau, p = 0.7 * PAPER_EQ69["Md"], 2.0 * PAPER_EQ69["Mq"], 0.04, 36.0
    assert float(paper.params["inv_v"]) == pytest.approx(tau / md * p, rel=1e-13)
    assert float(paper.params["inv_ybar"][0]) == pytest.approx(tau / md * mq * (mq + p), rel=1e-13)
    assert float(paper.params["hedge_gain"]) == pytest.approx(md / (tau * p), rel=1e-13)
    assert float(paper.params["hedge_gain"]) == pytest.approx(paper.info["d_r"] / float(paper.params["b0"]), rel=1e-15)


# ---- properties (hypothesis) --------------------------------------------------------------------
SETTINGS = settings(max_examples=30, deadline=None, derandomize=True, database=None)
finite = st.floats(-1e150, 1e150, allow_nan=False, allow_infinity=False)


@SETTINGS
@given(u_hat_frac=st.floats(-1, 1), u_del=finite, which=st.sampled_from(["paper", "spaced3"]))
@example(u_hat_frac=1.0, u_del=1e150, which="paper")
@example(u_hat_frac=-1.0, u_del=-1.0, which="spaced3")
@example(u_hat_frac=0.0, u_del=1.0, which="paper")
@pytest.mark.req("EQ-49")
def test_actuator_model_never_leaves_its_limits(u_hat_frac, u_del, which, paper, spaced3):
    """From any û within ±act_pos and any delayed command: û+ within ±act_pos, |û+ - û| <= act_rate_step."""
    p = (paper if which == "paper" else spaced3).params
    pos, rs = float(p["act_pos"]), float(p["act_rate_step"])
    u_hat = u_hat_frac * pos
    nxt = ref.actuator_model_update(p, u_hat, u_del)
    assert -pos <= nxt <= pos
    assert abs(nxt - u_hat) <= rs * (1 + 1e-15)
    if u_del == u_hat:
        assert nxt == u_hat


@settings(max_examples=12, deadline=None, derandomize=True, database=None)
@given(seed=st.integers(0, 2**32 - 1), amp=st.floats(0.01, 3.0))
def test_controllers_actuator_model_within_limits(seed, amp, paper):
    """Through both controllers in closed loop with random measurements: telemetry u_hat within
    ±act_pos and moving at most act_rate_step per sample, whatever u_cmd does."""
    p = paper.params
    pos, rs = float(p["act_pos"]), float(p["act_rate_step"])
    rng = np.random.default_rng(seed)
    y = np.clip(rng.normal(0, amp, 40), -3, 3)
    q = np.clip(rng.normal(0, 3 * amp, 40), -9, 9)
    for cls in BACKENDS:
        c = cls(paper)
        u_hat = []
        for k in range(40):
            c.step(0.1, float(y[k]), [float(q[k])])
            u_hat.append(c.telemetry()["u_hat"])
        u_hat.append(c.state()["u_hat"][0])
        u_hat = np.array(u_hat)
        assert np.all(np.abs(u_hat) <= pos) and np.all(np.abs(np.diff(u_hat)) <= rs * (1 + 1e-15))


@SETTINGS
@given(z=st.lists(st.floats(-1e300, 1e300, allow_nan=False), min_size=5, max_size=5))
@pytest.mark.req("EQ-79")
def test_sigma_is_in_the_unit_interval(z, paper):
    """σ(a z) = 1/(1 + exp(-a z)) (eq. 79) for any finite potential: 0 < σ <= 1, σ < 1 while
    a z < 36 (beyond 53 ln 2 = 36.7, 1 + exp(-a z) rounds to 1 and σ is exactly 1), σ' = a σ(1 - σ)
    >= 0 and > 0 below that, and v_ad finite. The clip at ±40 keeps σ(-40) = 4e-18 off 0.
    Catches a clip on z instead of a z, σ(Vμ) with the sign of z flipped, exp overflow to Inf/NaN."""
    p = paper.params
    a = np.asarray(p["a_sigma"])
    n_mu = paper.n_mu
    V = np.zeros((n_mu, paper.n2))
    V[0, :] = z           # μ0 = 1: z = Vᵀμ = the bias row of V
    mu = np.zeros(n_mu)
    mu[0] = 1.0
    zz, sig, v_ad = ref.nn_forward(p, np.ones(paper.n2 + 1), V, mu)
    z = np.array(z)
    assert np.array_equal(zz, z)
    assert np.all(sig > 0) and np.all(sig <= 1) and math.isfinite(v_ad)
    inside = a * z < 36
    assert np.all(sig[inside] < 1)
    want = _sigmoid(np.clip(a * z, -40, 40))  # np.exp, not math.exp: one ulp apart at most
    np.testing.assert_allclose(sig, want, rtol=1e-15, atol=0)
    dsig = a * sig * (1 - sig)
    assert np.all(dsig >= 0) and np.all(dsig[inside] > 0)


@SETTINGS
@given(x=st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=6, max_size=6),
       bound=st.floats(1e-3, 1e3))
@pytest.mark.req("GUARD-W-PROJECTED", "GUARD-V-PROJECTED")
def test_projection_never_leaves_the_ball(x, bound):
    """reference.project: the result's norm (np.linalg.norm, another summation) <= bound; inside
    the ball x comes back with its bits; outside, the direction is kept."""
    x = np.array(x)
    out, hit = ref.project(x, bound)
    n = float(np.linalg.norm(x))
    if hit:
        assert np.linalg.norm(out) <= bound
        assert n > bound * (1 - 1e-15)
        np.testing.assert_allclose(out, x * (bound / n), rtol=1e-11)
    else:
        assert n <= bound * (1 + 1e-15)
        assert np.array_equal(bits(out), bits(x))


@pytest.fixture(scope="module")
def small_ball():
    return r50.paper_design(W_max=0.5, V_max=0.5)


@settings(max_examples=10, deadline=None, derandomize=True, database=None)
@given(seed=st.integers(0, 2**32 - 1), big=st.floats(100.0, 1e6))
@pytest.mark.req("GUARD-W-PROJECTED", "GUARD-V-PROJECTED")
def test_controllers_project_the_weights_into_the_ball(seed, big, small_ball):
    """Both controllers: a large learning signal (Ê) pushes W, V out; after the step ‖W‖ <= W_max and
    ‖V‖ <= V_max (np.linalg.norm, another summation than the core's), and a flagged projection
    lands on the sphere (less the 1e-12 margin). Catches a projection that scales by the wrong
    norm, projects the old W, or skips V."""
    g = small_ball
    rng = np.random.default_rng(seed)
    W, V = _random_weights(g, rng, frac=0.9)
    E_hat = rng.normal(0, 1, 3) * big
    for cls in BACKENDS:
        c = cls(g)
        _set(c, W=W, V=V, E_hat=E_hat, v_hist=rng.normal(0, 0.5, 3), y_hist=rng.normal(0, 0.5, 8))
        c.step(0.05, 0.1, [0.2])
        s, status = c.state(), c.telemetry()["status"]
        assert not status & Status.REJECTED
        assert status & Status.W_PROJECTED  # Êᵀ P B̄ ~ 100 or more with g_W = 0.14: W is pushed out
        assert np.linalg.norm(s["W"]) <= 0.5 and np.linalg.norm(s["V"]) <= 0.5
        if status & Status.W_PROJECTED:
            assert np.linalg.norm(s["W"]) > 0.5 * (1 - 1e-11)
        if status & Status.V_PROJECTED:
            assert np.linalg.norm(s["V"]) > 0.5 * (1 - 1e-11)


@SETTINGS
@given(u=finite, hedge_gain=st.floats(-100, 100))
@pytest.mark.req("EQ-49")
def test_hedge_is_zero_when_the_command_is_achieved(u, hedge_gain, paper):
    """Eq. 49: v_h = (ĥ_r(u_cmd) - ĥ_r(û))/b0 is 0 when u_cmd = û, for any gain d_r/b0 and any finite u."""
    p = dict(paper.params)
    p["hedge_gain"] = np.array(hedge_gain)
    assert ref.actuator_model_hedge(p, u, u) == 0.0


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("EQ-49")
def test_controller_hedge_is_zero_when_u_hat_equals_u_cmd(cls, paper):
    """Through the controller: û does not enter u_cmd, so a checkpoint whose û is the coming u_cmd
    gives v_h = 0 exactly; one ulp away gives hedge_gain · ulp (eq. 49). Catches v_h from the
    delayed command or from û+ instead of û."""
    rng = np.random.default_rng(5)
    for _ in range(5):
        c = cls(paper)
        _set(c, x_rm=rng.normal(0, 0.002, 3), E_hat=rng.normal(0, 0.01, 3), u_hist=rng.normal(0, 0.05, 6))
        s = c.state()
        args = (0.001, float(rng.normal(0, 0.002)), [float(rng.normal(0, 0.01))])
        c.step(*args)
        u_cmd = c.telemetry()["u_cmd"]
        assert abs(u_cmd) <= float(paper.params["act_pos"])
        for u_hat, v_h in ((u_cmd, 0.0), (np.nextafter(u_cmd, np.inf), None)):
            s2 = dict(s, u_hat=np.array([u_hat]))
            c.set_state(s2)
            c.step(*args)
            t = c.telemetry()
            assert t["u_cmd"] == u_cmd
            if v_h is not None:
                assert t["v_h"] == 0.0
            else:
                assert t["v_h"] == float(paper.params["hedge_gain"]) * (u_cmd - u_hat) != 0.0


# ---- observer.hpp: eq. 32-33 ----------------------------------------------------------------------------
@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("EQ-33", "EQ-27")
def test_one_step_of_the_observer_is_eq_33_on_z_of_eq_32(cls, spaced3):
    """Ê+ = Φ_o Ê + Γ_o z with z = [e_m, η(k)] (eq. 32): the compensator state of this sample, before
    its own update (eq. 27), all of it. Written out here from the design's matrices; with n_c = 2
    (the R-50 has no compensator state). Catches η left out of z, or η(k+1) taken for η(k)."""
    g, p = spaced3, spaced3.params
    rng = np.random.default_rng(32)
    c = cls(g)
    x_rm, eta, E_hat = rng.normal(0, 0.05, g.r), rng.normal(0, 0.2, g.n_c), rng.normal(0, 0.05, g.n_e)
    _set(c, x_rm=x_rm, eta=eta, E_hat=E_hat)
    y, ybar = 0.03, [0.02] * g.n_ybar
    c.step(0.01, y, ybar)
    assert c.telemetry()["status"] == 0
    e_m = np.asarray(p["C_e"]) @ x_rm - np.concatenate([[y], ybar])
    z = np.concatenate([e_m, eta])
    expected = np.asarray(p["Phi_o"]) @ E_hat + np.asarray(p["Gamma_o"]) @ z
    np.testing.assert_allclose(c.state()["E_hat"], expected, rtol=REL, atol=1e-15)
    # and the terms of η do matter here: without them the result is measurably different
    assert np.max(np.abs(np.asarray(p["Gamma_o"])[:, g.n_m:] @ eta)) > 1e-6
