"""design.make's defaults and its pole nudge, each from its definition (mutmut survivors, tests/mutants/mutmut)."""
import math
import re

import numpy as np
import pytest
from test_design import _generic
from test_sim_plant import di_design

from aofc_rt.design import make


def test_defaults_are_the_documented_choices():
    # _generic() gives none of the optional arguments: every default of make() is in play.
    kw = _generic()
    d = make(**kw)
    p = d.params
    Abar, P = d.info["Abar"], d.info["P"]
    np.testing.assert_allclose(Abar.T @ P + P @ Abar, -np.eye(3), atol=1e-10)        # Q = q_lyap I, q_lyap = 1
    np.testing.assert_allclose(d.info["Bbar"], [0.0, 0.0, kw["b0"]])                  # B̄ = b̄ b0
    np.testing.assert_allclose(np.sort_complex(d.info["eig_Atil"]),                   # observer_speed = 4
                               np.sort_complex(4.0 * d.info["eig_Abar"]), rtol=1e-8)
    assert d.nn_spacing == 1 and float(p["nn_spacing"]) == 1.0
    assert float(p["adaptive"]) == 1.0 and float(p["hedge"]) == 1.0
    assert float(p["W_max"]) == 100.0 and float(p["V_max"]) == 100.0
    assert float(p["nn_fade_step"]) == d.dt / 0.5
    assert math.isinf(float(p["y_com_max"])) and math.isinf(float(p["y_max"]))        # no guard by default
    assert np.all(np.isinf(p["ybar_max"])) and p["ybar_max"].shape == (1,)
    np.testing.assert_array_equal(p["W0"], np.zeros(6))
    np.testing.assert_array_equal(p["V0"], np.zeros((d.n_mu, 5)))
    np.testing.assert_array_equal(p["mu_scale"], np.ones(d.n_mu))


def _double_pole(**kw):
    # r = 2, e alone measured (rank C̄ = 1), Ā with s² + 8 s + 16 = (s + 4)²: the observer's poles
    # 4 × (-4) are a double pole place_poles cannot place with one output.
    args = dict(rate_hz=100.0, r=2, b0=1.0, a=[0.0, 8.0], inv_c=[1.0, 0.0, 0.0], inv_cbar=[], d_r=1.0,
                rm_den=[16.0, 7.2], rm_num=16.0, C_e=[[1.0, 0.0]], d_c=[16.0],
                n1=3, n2=2, a_sigma=[1.0, 0.5], gamma_W=1.0, gamma_V=1.0, k_sigma=1.0,
                act_tau=0.01, act_delay=0, act_rate=1.0, act_pos=1.0)
    args.update(kw)
    return make(**args)


@pytest.mark.parametrize("speed", [4.0, 2.5])
def test_repeated_observer_poles_are_nudged_one_percent(speed):
    d = _double_pole(observer_speed=speed)
    np.testing.assert_allclose(d.info["eig_Abar"], [-4.0, -4.0], rtol=1e-7)
    # The second of two equal poles moves by 1 % (design._distinct), the first stays.
    np.testing.assert_allclose(np.sort(d.info["eig_Atil"].real), [-4.0 * speed * 1.01, -4.0 * speed], rtol=1e-7)
    np.testing.assert_allclose(d.info["eig_Atil"].imag, 0.0, atol=1e-9)


@pytest.mark.parametrize("override, message", [
    ({"rate_hz": 0.0}, "rate_hz: must be positive"),                  # r50.paper_design checks it before make
    ({"rate_hz": -200.0}, "rate_hz: must be positive"),
    ({"r": 0}, "r: must be an integer >= 1"),
    ({"n2": 5.0}, "n2: must be an integer >= 1"),                     # _generic's 5, as a float
    ({"act_delay": True}, "act_delay: must be an integer >= 0"),      # a bool is not an integer
    ({"act_delay": -1}, "act_delay: must be an integer >= 0"),
    ({"nn_spacing": 0}, "nn_spacing: must be an integer >= 1"),
])
def test_make_refuses_at_the_bound_naming_the_field(override, message):
    with pytest.raises(ValueError, match="^" + message):
        make(**{**_generic(), **override})


def test_make_accepts_the_bounds_themselves():
    d = make(**{**_generic(), "act_delay": 0, "nn_spacing": 1, "n2": np.int64(5)})
    assert d.act_delay == 0 and d.nn_spacing == 1 and d.n2 == 5


NAN = float("nan")
COMP = {"A_c": [[-1.0]], "B_c": [[1.0, 0.0]], "c_c": [0.1]}  # a valid first-order compensator


@pytest.mark.parametrize("field, override", [
    ("rate_hz", {"rate_hz": NAN}), ("r", {"r": 3.0}), ("b0", {"b0": NAN}), ("a", {"a": [0.0, 36.0]}),
    ("inv_c", {"inv_c": [1.0, 0.0, 0.0]}), ("C_e", {"C_e": [[1.0, 0.0, 0.0], [0.0, NAN, 0.0]]}),
    ("inv_cbar", {"inv_cbar": [[0.0], [1.0], [1.0]]}), ("d_r", {"d_r": NAN}), ("d_r_true", {"d_r_true": NAN}),
    ("rm_den", {"rm_den": [2000.0, 420.0]}), ("rm_num", {"rm_num": NAN}),
    ("A_c", {**COMP, "A_c": [[NAN]]}), ("B_c", {**COMP, "B_c": [[1.0]]}), ("c_c", {**COMP, "c_c": [0.1, 0.2]}),
    ("d_c", {"d_c": [55.56]}), ("observer_speed", {"observer_speed": NAN}), ("K", {"K": np.full((3, 2), NAN)}),
    ("q_lyap", {"q_lyap": NAN}), ("Q", {"Q": np.full((3, 3), NAN)}),
    ("n1", {"n1": 5.0}), ("n2", {"n2": 5.0}), ("nn_spacing", {"nn_spacing": 1.0}),
    ("a_sigma", {"a_sigma": [2.0, 1.6, 1.2, 0.8, NAN]}), ("gamma_W", {"gamma_W": NAN}),
    ("gamma_V", {"gamma_V": NAN}), ("k_sigma", {"k_sigma": NAN}), ("W0", {"W0": np.zeros(5)}),
    ("V0", {"V0": np.zeros((8, 4))}), ("mu_scale", {"mu_scale": np.ones(7)}), ("act_tau", {"act_tau": NAN}),
    ("act_delay", {"act_delay": 6.0}), ("act_rate", {"act_rate": NAN}), ("act_pos", {"act_pos": NAN}),
    ("y_com_max", {"y_com_max": NAN}), ("y_max", {"y_max": NAN}), ("ybar_max", {"ybar_max": [NAN]}),
    ("W_max", {"W_max": NAN}), ("V_max", {"V_max": NAN}), ("nn_fade_s", {"nn_fade_s": NAN}),
])
def test_every_refusal_names_its_field(field, override):
    # make's documented contract: a bad argument raises ValueError whose message starts with its name.
    with pytest.raises(ValueError, match="^" + re.escape(field) + ": "):
        make(**{**_generic(), **override})
    make(**{**_generic(), **(COMP if set(override) & set(COMP) else {})})  # the rest was valid


def test_inv_cbar_as_a_flat_sequence():
    # make's contract: inv_cbar is (r + 1) × n_ybar, or a flat sequence of that size ([] for no ȳ).
    flat = make(**{**_generic(), "inv_cbar": [0, 1, 1, 1]})
    np.testing.assert_array_equal(flat.params["inv_ybar"], make(**_generic()).params["inv_ybar"])
    assert _double_pole(inv_cbar=[]).n_ybar == 0 and _double_pole(inv_cbar=np.zeros((3, 0))).n_ybar == 0


@pytest.mark.req("EQ-13")
def test_inversion_model_conventions_of_eq_13_are_enforced():
    with pytest.raises(ValueError, match=r"^inv_cbar: c̄_0 must be 0"):
        make(**{**_generic(), "inv_cbar": [[1e-300], [1], [1], [1]]})
    with pytest.raises(ValueError, match=r"^inv_c: c_0 must be 1"):
        make(**{**_generic(), "inv_c": [1 + 2.0 ** -52, 0, 0, 0]})


def test_bbar_without_b0():
    # bbar_b0=False: B̄ = b̄ (the appendix's b̄ b0 otherwise), so P B̄ is 1/b0 of the default's.
    d1, d0 = make(**_generic()), make(**{**_generic(), "bbar_b0": False})
    np.testing.assert_array_equal(d0.info["Bbar"], [0.0, 0.0, 1.0])
    np.testing.assert_allclose(d0.params["PB"] * 36.0, d1.params["PB"], rtol=1e-15)


@pytest.mark.req("EQ-27")
def test_error_dynamics_with_a_compensator_are_eq_28_30():
    # r = 2, e_m = [e, ė], v_dc = c_c η + d_c e_m, e'' = -a e - b0 v_dc, η' = A_c η + B_c e_m,
    # written out for b0 = 1, a = 0, d_c = [25, 8], c_c = [-2], A_c = [[-1]], B_c = [[1, 0]].
    d = di_design()
    np.testing.assert_array_equal(d.info["Abar"], [[0.0, 1.0, 0.0], [-25.0, -8.0, 2.0], [1.0, 0.0, -1.0]])


def test_positivity_bounds_exactly_at_zero():
    g = _generic()
    for override, field in (({"Q": np.diag([1.0, 1.0, 0.0])}, "Q"), ({"a_sigma": [2, 1.6, 1.2, 0.8, 0.0]}, "a_sigma"),
                            ({"y_max": 0.0}, "y_max"), ({"y_com_max": 0.0}, "y_com_max"),
                            ({"ybar_max": [0.0]}, "ybar_max")):
        with pytest.raises(ValueError, match="^" + field + ": "):
            make(**{**g, **override})
    tiny = 5e-324  # the smallest positive bound is a bound, not a refusal
    d = make(**{**g, "y_max": tiny, "y_com_max": 0.5, "ybar_max": [tiny], "a_sigma": [2, 1.6, 1.2, 0.8, tiny]})
    assert float(d.params["y_max"]) == tiny and float(d.params["y_com_max"]) == 0.5


def test_initial_weights_exactly_on_the_projection_bound_are_accepted():
    W0, V0 = np.full(6, 0.5), np.full((8, 5), 0.25)
    W_max, V_max = float(np.linalg.norm(W0)), float(np.linalg.norm(V0))
    d = make(**{**_generic(), "W0": W0, "V0": V0, "W_max": W_max, "V_max": V_max})
    assert float(d.params["W_max"]) == W_max and float(d.params["V_max"]) == V_max
    with pytest.raises(ValueError, match="^W0: "):
        make(**{**_generic(), "W0": W0, "W_max": np.nextafter(W_max, 0.0)})
    with pytest.raises(ValueError, match="^V0: "):
        make(**{**_generic(), "V0": V0, "V_max": np.nextafter(V_max, 0.0)})


def test_reference_model_inputs_and_inversion_of_eq_13():
    # y_RM^(r) = -Σ α_i y_RM^(i) + rm_num y_com - b0 v_h: both inputs enter the last derivative, so their
    # ZOH columns are proportional, rm_num : -b0. Eq. 13: inv_y = Σ a_i c_i / d_r (a_r = 1).
    kw = {**_generic(), "a": [2.0, 3.0, 36.0], "inv_c": [1.0, 0.5, 0.25, 0.125]}
    d = make(**kw)
    G = d.params["Gamma_rm"]
    np.testing.assert_allclose(G[:, 1], -kw["b0"] / kw["rm_num"] * G[:, 0], rtol=1e-12)
    assert float(d.params["inv_y"]) == pytest.approx((2.0 + 3.0 * 0.5 + 36.0 * 0.25 + 0.125) / kw["d_r"], rel=1e-15)
