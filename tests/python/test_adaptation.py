"""The adaptation modes beyond the paper (composite law, disturbance observer): the design's
estimate, refusals, checkpoints and files. Bit-for-bit runs are in test_bit_exact.py; the study's
claims in the paper-study tests."""
import math

import numpy as np
import pytest
import scipy.signal
from conftest import bits

from aofc_rt import Controller, checkpoint, r50, reference, spec
from aofc_rt.design import Design, estimate_filter, random_design

LAWS = ["paper", "composite", "observer"]


def test_r50_estimate_is_the_issue_formula():
    """Δ̂_h = (s²F[q] + p sF[q])/p - F[(M̂δ/(τp)) û + (M̂q(M̂q+p)/p) q], F = 40²/(s+40)², as the
    design's continuous transfer functions and as the discrete realisation's frequency response."""
    d = r50.paper_design(adaptation="composite")
    i = d.info
    p, mq, md, tau = i["p"], i["Mq_hat"], i["Md_hat"], i["tau_hat"]
    F_den = np.polymul([1, 40.0], [1, 40.0])
    want = {  # numerator of N_k(s) F(s) over F's denominator, per input y, q, û
        0: np.zeros(3),
        1: 1600.0 * np.array([1 / p, 1.0, -mq * (mq + p) / p]),
        2: 1600.0 * np.array([0.0, 0.0, -md / (tau * p)]),
    }
    tf = d.info["estimate_tf"]
    assert np.allclose(tf["den"], F_den, rtol=1e-12)
    for k, num in want.items():
        assert np.allclose(tf["num"][k], num, rtol=1e-12, atol=1e-9), k
    # The ZOH realisation is exact at the samples for a held input: its step response per input is
    # the continuous one's at t = k T.
    P = d.params
    t = np.arange(60) * d.dt
    for k, num in want.items():
        if not np.any(num):
            assert not np.any(P["Gamma_h"][:, k]) and P["d_h"][k] == 0.0
            continue
        _, y_c = scipy.signal.step((np.trim_zeros(num, "f"), F_den), T=t)
        x, y_d = np.zeros(2), np.empty(t.size)
        for i in range(t.size):
            y_d[i] = P["c_h"] @ x + P["d_h"][k]
            x = P["Phi_h"] @ x + P["Gamma_h"][:, k]
        assert np.allclose(y_d, y_c, rtol=1e-7, atol=1e-9 * np.max(np.abs(y_c))), k


def test_regressor_filter_is_F():
    d = r50.paper_design(adaptation="composite")
    P = d.params
    # DC gain 1 (F(0) = 1) and the poles at exp(-40 T), twice.
    dc = P["c_F"] @ np.linalg.solve(np.eye(2) - P["Phi_F"], P["Gamma_F"])
    assert math.isclose(dc, 1.0, rel_tol=1e-9)
    assert np.allclose(np.sort(np.linalg.eigvals(P["Phi_F"]).real), [math.exp(-40 * d.dt)] * 2, rtol=1e-6)
    assert math.isclose(float(P["gamma_c_dt"]), 100.0 * d.dt)


@pytest.mark.parametrize("law", LAWS)
def test_defaults_and_names(law):
    d = r50.paper_design(adaptation=law)
    assert d.adaptation == law and d.info["adaptation"] == law
    assert d.filter_order == {"paper": 0, "composite": 2, "observer": 3}[law]
    bandwidths = {"paper": (), "composite": (40.0, 40.0), "observer": (100.0, 100.0, 30.0)}
    assert d.info["filter_bandwidths"] == bandwidths[law]
    c = Controller(d)
    assert c.state()["x_h"].shape == (d.filter_order,)
    assert c.state()["X_phi"].shape == (d.filter_order, d.n2 + 1)
    assert {"Delta_h_hat", "eps"} <= set(c.telemetry())


def test_paper_law_can_report_the_estimate_without_using_it():
    """A filter on the paper's law: Δ̂_h in the telemetry, and every other bit as without it."""
    plain = r50.paper_design()
    seen = r50.paper_design(filter_bandwidths=(40.0, 40.0))
    a, b = Controller(plain), Controller(seen)
    rng = np.random.default_rng(3)
    for k in range(400):
        yc, y, q = 0.17 * (k > 20), 0.01 * rng.standard_normal(), 0.05 * rng.standard_normal()
        assert bits(a.step(yc, y, [q])) == bits(b.step(yc, y, [q]))
    assert abs(b.telemetry()["Delta_h_hat"]) > 0 and a.telemetry()["Delta_h_hat"] == 0.0
    sa, sb = a.state(), b.state()
    for key in ("x_rm", "E_hat", "W", "V", "v_hist"):
        assert np.array_equal(bits(sa[key]), bits(sb[key])), key


@pytest.mark.parametrize("kwargs,field", [
    ({"adaptation": "ndi"}, "adaptation"),
    ({"adaptation": "composite", "filter_bandwidths": ()}, "filter_bandwidths"),
    ({"adaptation": "observer", "filter_bandwidths": (50.0,)}, "filter_bandwidths"),  # r - 1 = 2 needed
    ({"adaptation": "composite", "filter_bandwidths": (40.0, -1.0)}, "filter_bandwidths"),
    ({"adaptation": "composite", "filter_bandwidths": (40.0, math.nan)}, "filter_bandwidths"),
    ({"adaptation": "composite", "gamma_c": -1.0}, "gamma_c"),
])
def test_design_refuses_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=f"^{field}: "):
        r50.paper_design(**kwargs)


def _with(d: Design, **changes) -> Design:
    params = dict(d.params)
    params.update({k: np.asarray(v, dtype=float) for k, v in changes.items()})
    return Design(dt=d.dt, r=d.r, n_c=d.n_c, n_ybar=d.n_ybar, n1=d.n1, n2=d.n2, nn_spacing=d.nn_spacing,
                  act_delay=d.act_delay, params=params, info=d.info)


@pytest.mark.parametrize("case", ["adaptation", "no_filter", "gamma", "gamma_paper", "nan", "capacity"])
def test_controller_refuses_as_the_reference(case):
    """gamma_paper: a paper-law design (filter_order 0), which the binding runs on the instantiation
    without the filter, is still checked with the filter's fields."""
    d = r50.paper_design(adaptation="composite")
    n = spec.FCAP + 1
    bad = {
        "adaptation": lambda: _with(d, adaptation=3.0),
        "no_filter": lambda: _with(r50.paper_design(), adaptation=1.0),
        "gamma": lambda: _with(d, gamma_c_dt=-0.5),
        "gamma_paper": lambda: _with(r50.paper_design(), gamma_c_dt=-0.5),
        "nan": lambda: _with(d, Phi_h=np.where(np.eye(2) == 1, np.nan, d.params["Phi_h"])),
        "capacity": lambda: _with(d, filter_order=float(n), Phi_h=np.eye(n) * 0.5, Gamma_h=np.zeros((n, 3)),
                                  c_h=np.zeros(n), Phi_F=np.eye(n) * 0.5, Gamma_F=np.zeros(n), c_F=np.zeros(n)),
    }[case]()
    with pytest.raises(ValueError) as core:
        Controller(bad)
    with pytest.raises(ValueError) as ref:
        reference.Controller(bad)
    assert str(core.value) == str(ref.value)
    assert str(core.value).split(":")[0] == {"adaptation": "adaptation", "no_filter": "filter_order",
                                            "gamma": "gamma_c_dt", "gamma_paper": "gamma_c_dt", "nan": "Phi_h",
                                            "capacity": "filter_order"}[case]


def _run(c, n=300, seed=5):
    rng = np.random.default_rng(seed)
    for k in range(n):
        c.step(0.17 * (k > 30), 0.02 * rng.standard_normal(), [0.1 * rng.standard_normal()])


@pytest.mark.parametrize("law", ["composite", "observer"])
@pytest.mark.req("CKPT-FILES", "CKPT-ROUNDTRIP")
def test_checkpoint_round_trip_files_and_resume(law, tmp_path):
    """state() -> checkpoint file -> set_state on a fresh controller: it resumes with the same bits."""
    d = r50.paper_design(adaptation=law)
    a = Controller(d)
    _run(a)
    st = a.state()
    assert np.any(st["x_h"] != 0) and (law == "observer" or np.any(st["X_phi"] != 0))
    checkpoint.save_text(st, d, tmp_path / "c.txt")
    header, back = checkpoint.load_text(tmp_path / "c.txt")
    assert header["filter_order"] == d.filter_order
    b, r = Controller(d), reference.Controller(d)
    b.set_state(back)
    r.set_state(back)
    rng = np.random.default_rng(9)
    for _ in range(200):
        y, q = 0.02 * rng.standard_normal(), 0.1 * rng.standard_normal()
        ua, ub, ur = a.step(0.1, y, [q]), b.step(0.1, y, [q]), r.step(0.1, y, np.array([q]))
        assert bits(ua) == bits(ub) == bits(ur)


def test_paper_checkpoint_file_keeps_its_nine_word_header(tmp_path):
    d = r50.paper_design()
    checkpoint.save_text(Controller(d).state(), d, tmp_path / "c.txt")
    assert len((tmp_path / "c.txt").read_text().splitlines()[0].split()) == 9


@pytest.mark.parametrize("key,value,message", [
    ("x_h", np.array([np.nan, 0.0]), "x_h: must be finite"),
    ("X_phi", np.full((2, 6), np.inf), "X_phi: must be finite"),
    ("x_h", np.array([1e300, 0.0]), "x_h: beyond the bound that step can compute on"),
    ("x_h", np.zeros(3), "x_h: has shape (3,), expected (2,)"),
])
def test_set_state_refuses_bad_filter_states_as_the_reference(key, value, message):
    d = r50.paper_design(adaptation="composite")
    a, r = Controller(d), reference.Controller(d)
    _run(a)
    st = a.state()
    before = a.state()
    st[key] = value
    for c in (a, r):
        with pytest.raises(ValueError, match="^" + message.replace("(", r"\(").replace(")", r"\)") + "$"):
            c.set_state(st)
    for k, v in a.state().items():  # nothing changed
        assert np.array_equal(bits(v), bits(before[k])), k


def test_design_text_round_trip(tmp_path):
    d = r50.paper_design(adaptation="observer")
    d.save_text(tmp_path / "o.design")
    back = Design.load_text(tmp_path / "o.design")
    assert back.adaptation == "observer" and back.filter_order == 3
    for k in d.params:
        assert np.array_equal(bits(back.params[k]), bits(d.params[k])), k


@pytest.mark.parametrize("dims", [(2, 0, 0, 4, 2), (4, 1, 2, 6, 3), (4, 0, 3, 5, 4), (3, 2, 1, 5, 6)])
def test_estimate_order_covers_the_unmeasured_derivatives(dims):
    """Any relative degree: F's order must cover r minus the highest measured derivative (C_e picks
    y, ..., y^(n_ybar)); one order less is refused, naming the field, and the random designs of
    that order or more run (their bits against the reference: test_bit_exact)."""
    r, n_ybar = dims[0], dims[2]
    need = r - n_ybar
    if need > 1:  # order 0 is no filter at all (the paper's law), not a refusal
        with pytest.raises(ValueError, match="^filter_bandwidths: order "):
            estimate_filter(r=r, a=np.ones(r), b0=1.0, C_e=np.eye(r)[:1 + n_ybar], inv_v=1.0, inv_y=0.0,
                            inv_ybar=np.zeros(n_ybar), bandwidths=np.full(need - 1, 10.0), dt=0.01)
    d = random_design(np.random.default_rng(list(dims)), *dims, adaptation="observer")
    assert need <= d.filter_order <= spec.FCAP
    Controller(d).step(0.1, 0.0, np.zeros(n_ybar))


def test_paper_default_has_no_filter():
    """adaptation defaults to "paper": no filter, zero-sized filter fields, nothing in the step."""
    d = r50.paper_design()
    assert d.adaptation == "paper" and d.filter_order == 0
    assert float(d.params["adaptation"]) == 0.0 and d.params["Phi_h"].shape == (0, 0)
    assert d.params["d_h"].shape == (0,) and d.params["c_F"].shape == (0,)


def test_estimate_keeps_a_small_leading_coefficient():
    """r = 2, only y measured, b0 = 1e12: the y'' term's feedthrough F's gain / b0 is 1e-16, and it
    stays in d_h (a realisation through scipy.signal.tf2ss's normalisation would drop it)."""
    est = estimate_filter(r=2, a=np.array([1.0, 2.0]), b0=1e12, C_e=np.eye(2)[:1], inv_v=1.0, inv_y=0.0,
                          inv_ybar=np.zeros(0), bandwidths=(0.01, 0.01), dt=0.01)
    want = est["tf"]["num"][:, 0]
    assert want[0] == 1e-4 / 1e12 and np.array_equal(bits(est["d_h"]), bits(want))
