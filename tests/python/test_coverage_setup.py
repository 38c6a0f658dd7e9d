"""The set-up path where the rest of the suite leaves it (docs/coverage.md): set_state's test that
eta is finite, and anchors W0, V0 of -0, which init flushes to +0 (linalg::zero_subnormal) before
it picks the zero-anchor weight law: the commands are those of +0 anchors."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aofc_rt import Controller, r50
from aofc_rt.design import random_design


def _run(c: Controller, n: int = 400) -> np.ndarray:
    t = np.arange(n) * 0.005
    return np.array([c.step(0.1 * np.sign(np.sin(2.0 * tk)), 0.05 * np.sin(3.0 * tk), [0.15 * np.cos(3.0 * tk)])
                     for tk in t])


def test_set_state_refuses_a_non_finite_eta_and_keeps_the_state():
    c = Controller(random_design(np.random.default_rng(7), 2, 1, 1, 3, 4))  # n_c = 1: eta has an entry
    for k in range(50):
        c.step(0.1, 0.02 * k, [0.0])
    before = c.state()
    bad = dict(before)
    bad["eta"] = np.array(before["eta"], dtype=float)
    bad["eta"][0] = np.nan
    with pytest.raises(ValueError, match=r"^eta: must be finite"):
        c.set_state(bad)
    after = c.state()
    assert all(np.array_equal(np.asarray(after[k]), np.asarray(before[k])) for k in before)


@pytest.mark.parametrize("anchor", ["W0", "V0"])
def test_a_negative_zero_anchor_gives_the_same_commands_as_positive_zero(anchor):
    d = r50.paper_design()
    zero = np.zeros_like(np.asarray(d.params[anchor], dtype=float))
    negative = zero.copy()
    negative.flat[0] = -0.0
    assert np.signbit(negative.flat[0])
    plus = Controller(dataclasses.replace(d, params={**d.params, anchor: zero}))
    minus = Controller(dataclasses.replace(d, params={**d.params, anchor: negative}))
    u_plus, u_minus = _run(plus), _run(minus)
    assert np.all(np.isfinite(u_plus)) and np.any(u_plus != 0.0)
    assert np.array_equal(u_plus, u_minus)
