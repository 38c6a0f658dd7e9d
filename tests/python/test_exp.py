"""The deterministic exp (exp.hpp, reference.det_exp): its invariants, and that the step uses no libm exp.
Its accuracy and its bits against the C++ are the ctest exp (tests/cpp/exp_data.py, test_exp.cpp)."""
import math

import numpy as np
import pytest
from conftest import bits
from hypothesis import given
from hypothesis import strategies as st

from aofc_rt import Controller, r50, reference
from aofc_rt.reference import det_exp

clipped = st.floats(-40.0, 40.0, allow_nan=False)


@given(clipped, clipped)
@pytest.mark.req("EQ-79")
def test_monotone(a, b):
    lo, hi = min(a, b), max(a, b)
    assert det_exp(lo) <= det_exp(hi)


@given(clipped)
@pytest.mark.req("EQ-79")
def test_within_two_ulps_of_libm(x):
    """libm is within 0.5 ulp and det_exp within 1 (ctest exp), so they are never 2 ulps apart."""
    y, m = det_exp(x), math.exp(x)
    assert abs(y - m) <= 2 * math.ulp(m)


@pytest.mark.req("EQ-79", "BITEXACT-EXP")
def test_exact_points_and_special_values():
    assert det_exp(0.0) == 1.0 and det_exp(-0.0) == 1.0
    assert det_exp(math.log(2.0) * 0) == 1.0
    for k in range(-50, 51):                 # exp(k ln 2) = 2^k to within the ulp of ln 2's rounding
        assert abs(det_exp(k * math.log(2.0)) / 2.0**k - 1.0) < 1e-15 * max(1, abs(k))
    assert math.isnan(det_exp(float("nan")))
    assert det_exp(-1e6) == det_exp(-708.0) > 0 and det_exp(1e6) == det_exp(709.0) < math.inf


@pytest.mark.req("BITEXACT-EXP")
def test_the_step_calls_no_libm_exp(monkeypatch):
    """With math.exp gone, the reference runs, and equals the C++ core bit for bit."""
    def refused(x):
        raise AssertionError("math.exp called")
    g = r50.paper_design()
    monkeypatch.setattr(math, "exp", refused)
    a, b = reference.Controller(g), Controller(g)
    a.engage(True), b.engage(True)
    rng = np.random.default_rng(3)
    for k in range(400):
        y, ybar = float(rng.normal(0, 0.05)), [float(rng.normal(0, 0.3))]
        assert bits(a.step(0.17, y, ybar)) == bits(b.step(0.17, y, ybar))
