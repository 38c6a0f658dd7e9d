"""A design has one source of truth, and the NumPy reference refuses exactly the designs the C++
module refuses."""
import dataclasses

import numpy as np
import pytest
from both_backends import BACKENDS, outcome


# ---- 6. one source of truth for a design ---------------------------------------------------------------
@pytest.mark.parametrize("change, message", [
    ({"nn_spacing": 3}, "nn_spacing: params give 2, Design.nn_spacing is 3"),
    ({"act_delay": 2}, "act_delay: params give 6, Design.act_delay is 2"),
    ({"r": 2}, "has shape"),
    ({"n2": 4}, "has shape"),
    ({"dt": 0.0}, "dt: must be positive"),
    ({"n1": 3}, r"n1: must be >= r \+ 1"),
])
@pytest.mark.req("GUARD-DESIGN-REFUSE")
def test_design_fields_and_params_cannot_disagree(design, change, message):
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(design, **change)


def test_design_params_are_read_only(design):
    with pytest.raises(TypeError):
        design.params["nn_spacing"] = np.array(3.0)
    with pytest.raises(ValueError, match="read-only"):
        design.params["W0"][0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        design.nn_spacing = 3


@pytest.mark.parametrize("value", [3.0, True, "3", None])
def test_design_dimensions_must_be_integers(design, value):
    with pytest.raises(TypeError, match="^r: must be an integer"):
        dataclasses.replace(design, r=value)


# ---- 7. the reference refuses exactly what C++ refuses --------------------------------------------------
def _bad_designs(g):
    """(what, design or the error its construction raised) for one bad value each."""
    p = g.params
    edits = [
        ("Phi_rm NaN", {"Phi_rm": np.where(np.eye(g.r) > 0, np.nan, p["Phi_rm"])}, {}),
        ("PB inf", {"PB": np.full(g.n_e, np.inf)}, {}),
        ("y_max NaN", {"y_max": np.nan}, {}),
        ("y_max 0", {"y_max": 0.0}, {}),
        ("y_com_max -1", {"y_com_max": -1.0}, {}),
        ("ybar_max NaN", {"ybar_max": np.full(g.n_ybar, np.nan)}, {}),
        ("W_max 0", {"W_max": 0.0}, {}),
        ("W_max inf", {"W_max": np.inf}, {}),
        ("V_max NaN", {"V_max": np.nan}, {}),
        ("act_delay -1", {"act_delay": -1.0}, {"act_delay": -1}),
        ("act_delay 65", {"act_delay": 65.0}, {"act_delay": 65}),
        ("act_delay 2.5", {"act_delay": 2.5}, {}),
        ("nn_spacing 0", {"nn_spacing": 0.0}, {"nn_spacing": 0}),
        ("nn_spacing 70", {"nn_spacing": 70.0}, {"nn_spacing": 70}),
        ("act_alpha 1.5", {"act_alpha": 1.5}, {}),
        ("act_alpha 0", {"act_alpha": 0.0}, {}),
        ("act_rate_step 0", {"act_rate_step": 0.0}, {}),
        ("act_pos -1", {"act_pos": -1.0}, {}),
        ("W0 beyond W_max", {"W0": np.full(g.n2 + 1, 100.0)}, {}),
        ("V0 beyond V_max", {"V0": np.full((g.n_mu, g.n2), 100.0)}, {}),
        ("b0 0", {"b0": 0.0}, {}),
        ("lambda_W 1.5", {"lambda_W": np.full(g.n2 + 1, 1.5)}, {}),
        ("lambda_V -0.1", {"lambda_V": np.full(g.n_mu, -0.1)}, {}),
        ("nn_fade_step 0", {"nn_fade_step": 0.0}, {}),
        ("nn_fade_step 1.5", {"nn_fade_step": 1.5}, {}),
        ("adaptive 2", {"adaptive": 2.0}, {}),
        ("hedge 0.5", {"hedge": 0.5}, {}),
        ("mu_scale text", {"mu_scale": ["x"] * g.n_mu}, {}),
        ("Gamma_o wrong shape", {"Gamma_o": np.zeros((2, 2))}, {}),
    ]
    for what, params, fields in edits:
        try:
            yield what, dataclasses.replace(g, params=dict(g.params, **params), **fields)
        except (TypeError, ValueError) as exc:
            yield what, exc


@pytest.mark.parametrize("which", ["r50", "wide"])
@pytest.mark.req("GUARD-DESIGN-REFUSE")
def test_same_bad_designs_refused_by_both(which, design, wide):
    g = design if which == "r50" else wide
    by_design = by_controllers = 0
    for what, bad in _bad_designs(g):
        if isinstance(bad, Exception):
            assert isinstance(bad, ValueError), what
            by_design += 1
            continue
        results = [outcome(lambda cls=cls: cls(bad)) for cls in BACKENDS]
        assert results[0][1] is not None and results[0][1] == results[1][1], (what, results)
        assert results[0][1][0] is ValueError
        by_controllers += 1
    assert by_design >= 3 and by_controllers >= 20
