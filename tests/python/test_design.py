"""Design computations: the paper's numbers, SciPy-computed discretisations, and refusals."""
import math

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from aofc_rt import r50
from aofc_rt.design import make


@pytest.fixture(scope="module")
def design():
    return r50.paper_design()


def test_paper_gains(design):
    # Eq. 72 with poles -20, -8 ± 6i: p = 36, K_P = 55.56, K_D = 11.67 (docs/notes.md).
    assert design.info["p"] == pytest.approx(36.0)
    assert round(design.info["K_P"], 2) == 55.56 and round(design.info["K_D"], 2) == 11.67
    np.testing.assert_allclose(np.sort_complex(design.info["eig_Abar"]), np.sort_complex([-20, -8 - 6j, -8 + 6j]))


@pytest.mark.req("EQ-51")
def test_reference_model_is_eq_80(design):
    # 2ω³ / ((s + 2ω)(s² + 2ζωs + ω²)) with ω = 10, ζ = 0.8, discretised by ZOH.
    num, den = [2000.0], np.polymul([1, 20], [1, 16, 100])
    sysd = scipy.signal.cont2discrete((num, den), design.dt, method="zoh")
    A_rm = design.info["A_rm"]
    np.testing.assert_allclose(np.poly(A_rm), den)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(design.params["Phi_rm"])),
                               np.sort_complex(np.roots(sysd[1])), rtol=1e-12)


@pytest.mark.req("EQ-33")
def test_observer_four_times_faster(design):
    eig = np.sort_complex(design.info["eig_Atil"])
    np.testing.assert_allclose(eig, np.sort_complex(4 * design.info["eig_Abar"]), rtol=1e-8)


def test_lyapunov_and_PB(design):
    Abar, P, Bbar = design.info["Abar"], design.info["P"], design.info["Bbar"]
    np.testing.assert_allclose(Abar.T @ P + P @ Abar, -np.eye(3), atol=1e-10)
    assert np.all(np.linalg.eigvalsh(P) > 0)
    np.testing.assert_allclose(design.params["PB"], P @ Bbar)
    np.testing.assert_allclose(Bbar, [0, 0, design.info["p"]])  # B̄ = b̄ b0


@pytest.mark.req("EQ-33")
def test_observer_is_exact_zoh(design):
    Atil = design.info["Abar"] - design.info["K"] @ design.info["Cbar"]
    np.testing.assert_allclose(design.params["Phi_o"], scipy.linalg.expm(Atil * design.dt), rtol=1e-12)


@pytest.mark.parametrize("rate_hz", [100.0, 200.0])
@pytest.mark.req("EQ-66")
def test_weight_law_discretisation_is_stable(rate_hz):
    # Forward Euler multiplies the leakage by 1 - T Γ_W k = -1.5 at 100 Hz (docs/notes.md); the exact
    # leakage factor is exp(-T Γ k), in (0, 1) at any rate.
    d = r50.paper_design(rate_hz=rate_hz)
    lam = d.params["lambda_W"][0]
    assert lam == pytest.approx(math.exp(-50 * 5 / rate_hz)) and 0 < lam < 1
    assert d.params["g_W"][0] == pytest.approx((1 - lam) / 5)


@pytest.mark.req("EQ-13")
def test_inversion_is_eq_77(design):
    # u = (τ/M̂δ)[p v - M̂q (M̂q + p) q]: the generic eq. 13 reduces to it.
    tau, md, mq, p = r50.TAU, 0.7 * r50.Md, 2.0 * r50.Mq, 36.0
    assert float(design.params["inv_v"]) == pytest.approx(tau / md * p)
    assert float(design.params["inv_y"]) == 0.0
    assert float(design.params["inv_ybar"][0]) == pytest.approx(tau / md * mq * (mq + p))
    assert float(design.params["hedge_gain"]) == pytest.approx(md / (tau * p))  # eq. 81


def test_delay_and_spacing_in_samples():
    assert r50.paper_design(rate_hz=200).act_delay == 6 and r50.paper_design(rate_hz=100).act_delay == 3
    assert r50.paper_design(rate_hz=200).nn_spacing == 2 and r50.paper_design(rate_hz=100).nn_spacing == 1


@pytest.mark.parametrize(
    "overrides, field",
    [
        ({"md_hat_ratio": -0.7}, "d_r: sign differs"),
        ({"md_hat_ratio": 0.45}, "d_r: .* must exceed half"),
        ({"poles": (-20.0, 8 + 6j, 8 - 6j)}, "Abar"),
        ({"rate_hz": 0.0}, "rate_hz: must be positive"),
        ({"rate_hz": float("nan")}, "rate_hz: must be finite"),
        ({"act_pos": -0.1}, "act_pos: must be positive"),
        ({"act_rate": 0.0}, "act_rate: must be positive"),
        ({"act_tau": float("inf")}, "act_tau: must be finite"),
        ({"gamma_W": -1.0}, "gamma_W: must be positive"),
        ({"k_sigma": 0.0}, "k_sigma: must be positive"),
        ({"q_lyap": float("nan")}, "q_lyap: must be finite"),
        ({"a_sigma": (2.0, 1.0)}, "a_sigma: has shape"),
        ({"a_sigma": (2.0, 1.6, -1.2, 0.8, 0.2)}, "a_sigma: activation potentials must be positive"),
        ({"mu_scale": np.ones(3)}, "mu_scale: has shape"),
        ({"n1": 3}, "n1: must be an integer >= 4"),
        ({"omega": -10.0}, "rm_den: must be Hurwitz"),
        ({"Q": np.diag([1.0, -1.0, 1.0])}, "Q: must be symmetric positive definite"),
        ({"Q": np.eye(2)}, "Q: has shape"),
    ],
)
def test_refusals_name_field_and_condition(overrides, field):
    with pytest.raises(ValueError, match=field):
        r50.paper_design(**overrides)


def test_observer_gain_must_stabilise():
    kw = _generic()
    kw["K"] = np.zeros((3, 2)) - 100.0
    with pytest.raises(ValueError, match=r"K \(Abar - K Cbar\): must be Hurwitz"):
        make(**kw)
    kw["K"] = np.zeros((2, 2))
    with pytest.raises(ValueError, match="K: has shape"):
        make(**kw)


def _generic():
    return dict(rate_hz=200.0, r=3, b0=36.0, a=[0, 0, 36.0], inv_c=[1, 0, 0, 0], inv_cbar=[[0], [1], [1], [1]],
                d_r=-600.0, rm_den=[2000, 420, 36], rm_num=2000.0, C_e=[[1, 0, 0], [0, 1, 0]],
                d_c=[55.56, 11.67], n1=5, n2=5, a_sigma=[2, 1.6, 1.2, 0.8, 0.2], gamma_W=50, gamma_V=10,
                k_sigma=5, act_tau=0.04, act_delay=6, act_rate=1.36, act_pos=0.136)


def test_generic_make_matches_paper_design():
    d = make(**_generic())
    assert d.dims == (3, 0, 1, 5, 5) and d.n_mu == 8 and d.n_z == 2
