"""The C++ core and the NumPy reference agree bit for bit: closed loop and random inputs."""
import os

import numpy as np
import pytest
from conftest import bits

from aofc_rt import Controller, instantiations, r50, sim
from aofc_rt.design import random_design
from aofc_rt.reference import Controller as ReferenceController
from aofc_rt.reference import Status

pytestmark = pytest.mark.req("BITEXACT-REF")


def _both_backends(design):
    """The 13 s closed loop through the C++ core and the reference: every column equal in raw bits;
    returns the C++ run."""
    a = sim.run(design, backend="cpp", duration=13.0)
    b = sim.run(design, backend="reference", duration=13.0)
    assert set(a) == set(b)
    for key in a:
        assert a[key].shape == b[key].shape, key
        assert np.array_equal(bits(a[key]), bits(b[key])), f"{key} differs"
    return a


@pytest.mark.parametrize("hedge", [True, False], ids=["hedge", "nohedge"])
@pytest.mark.parametrize("adaptive", [True, False], ids=["nn", "nonn"])
@pytest.mark.parametrize("rate_hz", [200.0, 100.0])
def test_closed_loop_every_signal(rate_hz, adaptive, hedge):
    design = r50.paper_design(rate_hz=rate_hz, adaptive=adaptive, hedge=hedge)
    a = _both_backends(design)
    # The runs exercise what they claim to: the NN learns, the hedge acts.
    assert (np.max(np.abs(a["v_ad"])) > 0.1) == adaptive
    assert (np.max(np.abs(a["v_h"])) > 0.1) == hedge
    assert np.all(a["status"] == Status.OK)


STEPS_PER_DESIGN = int(os.environ.get("AOFC_RANDOM_STEPS", "4000"))
DESIGNS_PER_DIMS = 3  # 9 dimension sets x 3 designs x 4000 steps = 108,000 steps


def _inputs(rng, n, n_ybar):
    """Commands as random steps, outputs as noise, and now and then NaN or ±Inf."""
    y_com = np.repeat(rng.normal(0, 0.3, n // 50 + 1), 50)[:n]
    y = rng.normal(0, 0.3, n)
    ybar = rng.normal(0, 1.0, (n, n_ybar))
    specials = np.array([np.nan, np.inf, -np.inf])
    for arr in (y_com, y, ybar.reshape(-1)):
        hit = rng.random(arr.shape[0]) < 0.003
        arr[hit] = rng.choice(specials, hit.sum())
    return y_com, y, ybar


@pytest.mark.slow
@pytest.mark.parametrize("dims", instantiations(), ids=lambda d: "r{}_nc{}_nyb{}_n1{}_n2{}".format(*d))
def test_random_inputs_every_output_and_state(dims):
    rng = np.random.default_rng(list(dims))
    rejected = 0
    for _ in range(DESIGNS_PER_DIMS):
        design = random_design(rng, *dims)
        a, b = Controller(design), ReferenceController(design)
        y_com, y, ybar = _inputs(rng, STEPS_PER_DESIGN, design.n_ybar)
        toggles = rng.random(STEPS_PER_DESIGN) < 0.002  # engage/disengage the NN now and then
        for k in range(STEPS_PER_DESIGN):
            if toggles[k]:
                on = bool(a.state()["nn_on"][0] == 0.0)
                a.engage(on)
                b.engage(on)
            ua = a.step(y_com[k], y[k], ybar[k])
            ub = b.step(y_com[k], y[k], ybar[k])
            assert bits(ua) == bits(ub), f"u differs at step {k}"
            ta, tb = a.telemetry(), b.telemetry()
            assert ta.keys() == tb.keys()
            for key in ta:
                assert bits(ta[key]) == bits(tb[key]), f"telemetry {key} differs at step {k}"
            sa, sb = a.state(), b.state()
            assert sa.keys() == sb.keys()
            for key in sa:
                assert sa[key].shape == sb[key].shape and np.array_equal(bits(sa[key]), bits(sb[key])), \
                    f"state {key} differs at step {k}"
            rejected += (ta["status"] & Status.REJECTED) != 0
    # Both paths ran: accepted samples and rejected ones.
    assert 0 < rejected < DESIGNS_PER_DIMS * STEPS_PER_DESIGN // 10


# ---- beyond the paper: the composite law and the observer (docs/paper.md) ----------------------
@pytest.mark.parametrize("adaptive", [True, False], ids=["nn", "nonn"])
@pytest.mark.parametrize("law", ["composite", "observer"])
def test_closed_loop_every_signal_other_laws(law, adaptive):
    design = r50.paper_design(adaptation=law, adaptive=adaptive)
    a = _both_backends(design)
    # What each law claims to run: the estimate always; v_ad = Δ̂_h for the observer (the NN's
    # weights untouched); the composite fit error only while the NN learns.
    assert np.max(np.abs(a["Delta_h_hat"])) > 0.1
    if law == "observer":
        assert np.array_equal(a["v_ad"], a["Delta_h_hat"]) == adaptive
        assert np.all(a["W"] == design.params["W0"]) and np.all(a["eps"] == 0.0)
    else:
        assert (np.max(np.abs(a["eps"])) > 0.01) == adaptive
    assert (np.max(np.abs(a["v_ad"])) > 0.1) == adaptive
    assert np.all(a["status"] == Status.OK)


LAW_STEPS = int(os.environ.get("AOFC_RANDOM_LAW_STEPS", "600"))


@pytest.mark.parametrize("law", ["composite", "observer"])
@pytest.mark.parametrize("dims", instantiations(), ids=lambda d: "r{}_nc{}_nyb{}_n1{}_n2{}".format(*d))
def test_random_inputs_other_laws(dims, law):
    """Random designs with the Δ_h estimate (every filter order the measurements allow up to FCAP),
    random inputs with NaN and ±Inf, engage/disengage: every output, telemetry value and state."""
    rng = np.random.default_rng([*dims, len(law)])
    design = random_design(rng, *dims, adaptation=law)
    a, b = Controller(design), ReferenceController(design)
    y_com, y, ybar = _inputs(rng, LAW_STEPS, design.n_ybar)
    toggles = rng.random(LAW_STEPS) < 0.01
    rejected = 0
    for k in range(LAW_STEPS):
        if toggles[k]:
            on = bool(a.state()["nn_on"][0] == 0.0)
            a.engage(on)
            b.engage(on)
        assert bits(a.step(y_com[k], y[k], ybar[k])) == bits(b.step(y_com[k], y[k], ybar[k])), f"u at step {k}"
        ta, tb = a.telemetry(), b.telemetry()
        for key in ta:
            assert bits(ta[key]) == bits(tb[key]), f"telemetry {key} differs at step {k}"
        sa, sb = a.state(), b.state()
        for key in sa:
            assert sa[key].shape == sb[key].shape and np.array_equal(bits(sa[key]), bits(sb[key])), \
                f"state {key} differs at step {k}"
        rejected += (ta["status"] & Status.REJECTED) != 0
    assert 0 < rejected < LAW_STEPS // 10
    assert a.state()["x_h"].shape == (design.filter_order,) and np.any(a.state()["x_h"] != 0.0)
