"""The noise index (design.noise_index, for_plant(noise=...)): declared sensor noise's surface rate
through the estimate over the linear law's, computed at design time, and what flights measure.

Thresholds fixed before the first run: the linear design's index is exactly 1; on the textbook model
(studies/recipe.py) the index rises with F's bandwidth at order 3 (1, 2, 4, 8 ω) and at order 2
(2, 4 ω), the default filter's stays within the recipe's 1.5 and 8 ω's exceeds 2; scaled noise leaves
it within 1e-9; two filters whose indices differ by more than 2× fly noise-driven hold rates in the
same order, each ratio to the linear design within 15 % of its index.
"""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from aofc_rt import design, sim
from aofc_rt.studies import recipe

pytestmark = pytest.mark.req("DESIGN-NOISE-INDEX")

MODEL, SERVO, RATE = recipe.TEXTBOOK, recipe.TEXTBOOK_SERVO, 100.0
NOISE = list(recipe.NOISE)                     # θ 0.05°, q 0.2°/s


def _design(**kw) -> design.Design:
    return design.for_plant(MODEL, SERVO, RATE, amplitude=recipe.AMPLITUDE, **kw)


@pytest.fixture(scope="module")
def omega() -> float:
    return _design().info["omega"]


def _bits(d: design.Design) -> dict:
    return {k: np.asarray(v, dtype=np.float64).view(np.uint64).tolist() for k, v in d.params.items()}


def test_the_linear_design_and_the_paper_law_give_one():
    assert design.noise_index(_design(adaptive=False), NOISE) == 1.0
    assert design.noise_index(_design(adaptation="paper"), NOISE) == 1.0
    assert design.noise_index(_design(adaptation="paper", filter_bandwidths=(30.0,) * 3), NOISE) == 1.0


def test_it_grows_with_the_filter_bandwidth(omega):
    for order, multiples in ((3, (1, 2, 4, 8)), (2, (2, 4))):
        idx = [design.noise_index(_design(filter_bandwidths=(k * omega,) * order), NOISE) for k in multiples]
        assert all(a < b for a, b in zip(idx, idx[1:])), (order, idx)
    default = design.noise_index(_design(), NOISE)
    assert 1.0 < default <= recipe.CRITERIA["hold_rate"]
    assert design.noise_index(_design(filter_bandwidths=(8 * omega,) * 3), NOISE) > 2.0
    # The composite law's figure is the observer's: the bound its NN reaches when it fits the estimate.
    assert design.noise_index(_design(adaptation="composite"), NOISE) == default


def test_it_is_a_ratio():
    d = _design()
    base = design.noise_index(d, NOISE)
    for k in (1e-3, 0.5, 4.0, 1e3):
        assert design.noise_index(d, [k * s for s in NOISE]) == pytest.approx(base, rel=1e-9)
    assert design.noise_index(d, 1e-3) == pytest.approx(design.noise_index(d, [2e-3, 2e-3]), rel=1e-9)


def test_without_a_model_it_is_the_open_loop_figure():
    d = _design()
    info = {k: v for k, v in d.info.items() if k != "model"}
    bare = design.Design(dt=d.dt, r=d.r, n_c=d.n_c, n_ybar=d.n_ybar, n1=d.n1, n2=d.n2, nn_spacing=d.nn_spacing,
                         act_delay=d.act_delay, params=dict(d.params), info=info)
    x = design.noise_index(bare, NOISE)
    assert math.isfinite(x) and x > 0 and x != design.noise_index(d, NOISE)


@pytest.mark.parametrize("bad", [-1e-3, [1e-3, -1e-3], [1e-3], [1e-3, 1e-3, 1e-3], [math.nan, 1e-3],
                                 [math.inf, 1e-3], [0.0, 0.0], "θ", None])
def test_bad_noise_is_refused(bad):
    with pytest.raises(ValueError, match="^noise: "):
        design.noise_index(_design(), bad)
    if bad is not None:
        with pytest.raises(ValueError, match="^noise: "):
            _design(noise=bad)


def test_for_plant_records_it_and_changes_nothing_else():
    plain = _design()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        noisy = _design(noise=NOISE)                       # the default filter: never a warning
    assert _bits(noisy) == _bits(plain)
    assert "noise_index" not in plain.info
    assert noisy.info["noise_index"] == design.noise_index(plain, NOISE)
    assert set(noisy.info) - set(plain.info) == {"noise_index"}


def test_a_requested_filter_over_the_limit_warns_naming_the_number(omega):
    bw = (8 * omega,) * 3
    want = design.noise_index(_design(filter_bandwidths=bw), NOISE)
    with pytest.warns(design.DesignWarning, match=rf"{want:.3g} times .* noise_index_max 1\.5") as rec:
        d = _design(noise=NOISE, filter_bandwidths=bw)
    assert len(rec) == 1 and d.info["noise_index"] == want
    assert str(rec[0].message) in d.info["recipe_notes"]
    # Within the limit, or a higher limit: no warning; the same filter without noise: nothing computed.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _design(noise=NOISE, filter_bandwidths=(4 * omega,) * 3)
        _design(noise=NOISE, filter_bandwidths=bw, noise_index_max=3.0)
        assert "noise_index" not in _design(filter_bandwidths=bw).info
    with pytest.raises(ValueError, match="^noise_index_max: "):
        _design(noise=NOISE, noise_index_max=0.0)


def _noise_driven_hold_rate(d: design.Design, duration: float) -> float:
    """√(rate² − rate_noise-free²) of the surface over the holds, as studies/recipe.py judges."""
    rates = []
    for noise in (None, NOISE):
        plant = sim.LinearPlant(MODEL, SERVO, d.dt, noise=noise, seed=1)
        out = sim.run(d, plant=plant, duration=duration, command=recipe.command)
        rates.append(recipe._score(out, plant.truth, d.dt)[1])
    return math.sqrt(max(rates[1] ** 2 - rates[0] ** 2, 0.0))


def test_the_index_orders_filters_as_flights_do(omega):
    linear = _design(adaptive=False)
    filters = [_design(filter_bandwidths=(4 * omega,) * 3), _design(filter_bandwidths=(8 * omega,) * 3)]
    idx = [design.noise_index(d, NOISE) for d in filters]
    assert idx[1] > 2 * idx[0]
    base = _noise_driven_hold_rate(linear, 20.0)
    measured = [_noise_driven_hold_rate(d, 20.0) / base for d in filters]
    assert measured[0] < measured[1]
    for i, m in zip(idx, measured):
        assert m == pytest.approx(i, rel=0.15), (idx, measured)
