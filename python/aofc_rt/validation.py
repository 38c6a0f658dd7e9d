"""The checks ``Controller(design)`` makes of a design's parameters, and the state bounds they imply.

``validate`` refuses a design as ``aofc::Params::validate`` and the binding's conversions refuse it
(same order, same ``field: condition`` message); ``state_bounds`` is ``aofc::state_bounds``, the
bounds ``set_state`` enforces. The NumPy reference (:mod:`aofc_rt.reference`), the design reader
(:meth:`aofc_rt.design.Design.load_text`) and the exporters use them. This module needs only the
core's lists (:mod:`aofc_rt.spec`): it takes any object with a design's ``params``, ``len_v_hist``
and ``len_y_hist``, so that :mod:`aofc_rt.design` can import it.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Protocol

import numpy as np

from .spec import DCAP, FCAP, HCAP, PARAMS, STATE_LIMIT

__all__ = ["validate", "state_bounds", "frobenius"]


class _DesignLike(Protocol):
    """What :func:`validate` reads of an :class:`aofc_rt.design.Design`."""

    @property
    def params(self) -> Mapping[str, Any]: ...

    @property
    def len_v_hist(self) -> int: ...

    @property
    def len_y_hist(self) -> int: ...


def frobenius(x: np.ndarray) -> float:
    """Norm with the squares summed row by row in index order (``linalg.hpp``)."""
    s = 0.0
    for v in np.asarray(x).reshape(-1):
        s = s + float(v) * float(v)
    return math.sqrt(s)


# ---- params.hpp: Params::validate and the binding's conversions ---------------------------------
def validate(design: _DesignLike) -> dict:
    """The design's parameters as float64 arrays, refused exactly as ``Controller(design)`` (C++)
    refuses them, in the same order and with the same ``field: condition`` message."""
    p = {}
    for spec_p in PARAMS:  # the binding's conversions, in the core's order
        name = spec_p.name
        try:
            p[name] = np.array(design.params[name], dtype=np.float64)
        except KeyError:
            raise ValueError(f"{name}: missing from design.params") from None
        except (TypeError, ValueError, OverflowError) as exc:
            raise ValueError(f"{name}: must be real numbers") from exc
        x = float(p[name]) if spec_p.kind in ("count", "flag") else 0.0
        if spec_p.kind == "count" and (not (-1e9 <= x <= 1e9) or x != int(x)):
            raise ValueError(f"{name}: must be a whole number")
        if spec_p.kind == "flag" and x not in (0.0, 1.0):
            raise ValueError(f"{name}: must be 0 or 1")
        if name == "filter_order" and x < 0:  # it sizes the filter's fields: checked at once
            raise ValueError("filter_order: must be >= 0")
        if name == "filter_order" and x > FCAP:
            raise ValueError("filter_order: exceeds the compiled capacity FCAP")

    def fail(field, condition):
        raise ValueError(f"{field}: {condition}")
    for spec_p in PARAMS:  # by kind, as the generated part of Params::validate
        a = p[spec_p.name]
        if spec_p.kind == "real" and not np.all(np.isfinite(a)):
            fail(spec_p.name, "must be finite")
        if spec_p.kind == "bound" and not np.all(a > 0):
            fail(spec_p.name, "must be positive")
    f = {k: float(p[k]) for k in ("W_max", "V_max", "nn_fade_step", "b0", "act_alpha", "act_rate_step", "act_pos",
                                  "act_delay", "nn_spacing")}
    if not f["W_max"] > 0:
        fail("W_max", "must be positive")
    if not f["V_max"] > 0:
        fail("V_max", "must be positive")
    if not 0 < f["nn_fade_step"] <= 1:
        fail("nn_fade_step", "must be in (0, 1]")
    if not frobenius(p["W0"]) <= f["W_max"]:
        fail("W0", "norm exceeds W_max")
    if not frobenius(p["V0"]) <= f["V_max"]:
        fail("V0", "norm exceeds V_max")
    if f["b0"] == 0:
        fail("b0", "must be non-zero")
    if not 0 < f["act_alpha"] <= 1:
        fail("act_alpha", "must be in (0, 1]")
    if not f["act_rate_step"] > 0:
        fail("act_rate_step", "must be positive")
    if not f["act_pos"] > 0:
        fail("act_pos", "must be positive")
    if not all(0 <= x <= 1 for x in p["lambda_W"]):
        fail("lambda_W", "must be in [0, 1]")
    if not all(0 <= x <= 1 for x in p["lambda_V"]):
        fail("lambda_V", "must be in [0, 1]")
    if f["act_delay"] < 0:
        fail("act_delay", "must be >= 0")
    if f["act_delay"] > DCAP:
        fail("act_delay", "exceeds the compiled capacity DCAP")
    if f["nn_spacing"] < 1:
        fail("nn_spacing", "must be >= 1")
    if f["nn_spacing"] > HCAP or design.len_y_hist > HCAP or design.len_v_hist > HCAP:
        fail("nn_spacing", "NN history exceeds the compiled capacity HCAP")
    if float(p["adaptation"]) not in (0.0, 1.0, 2.0):
        fail("adaptation", "must be 0 (paper), 1 (composite) or 2 (observer)")
    if float(p["adaptation"]) != 0.0 and float(p["filter_order"]) < 1:
        fail("filter_order", "must be >= 1 for the composite law and the observer")
    if not float(p["gamma_c_dt"]) >= 0:
        fail("gamma_c_dt", "must be >= 0")
    return p


def _abs_sum(a) -> float:
    s = 0.0
    for v in np.asarray(a).reshape(-1):
        s = s + abs(float(v))
    return s


def _max_abs_row_sum(A) -> float:
    m = 0.0
    for row in np.asarray(A):
        m = max(m, _abs_sum(row))
    return m


def state_bounds(p: dict, n_c: int) -> dict:
    """Bounds on |each entry| that set_state enforces (aofc::state_bounds): STATE_LIMIT over the
    largest absolute row sum of the parameters that multiply the entry in step, at least 1.
    ``p`` is what :func:`validate` returns."""
    n_m = p["C_e"].shape[0]
    x_rm = max(1.0, _abs_sum(p["rm_a"]), _abs_sum(p["a"]), _max_abs_row_sum(p["C_e"]),
               _max_abs_row_sum(p["Phi_rm"]))
    eta = max(1.0, _abs_sum(p["c_c"]), _max_abs_row_sum(p["Phi_c"]), _max_abs_row_sum(p["Gamma_o"][:, n_m:n_m + n_c]))
    E_hat = max(1.0, _abs_sum(p["PB"]), _max_abs_row_sum(p["Phi_o"]))
    hist = max(1.0, _abs_sum(p["mu_scale"]) * max(1.0, float(p["V_max"])))
    filt = max(1.0, _abs_sum(p["c_h"]), _max_abs_row_sum(p["Phi_h"]), _abs_sum(p["c_F"]), _max_abs_row_sum(p["Phi_F"]))
    return {"x_rm": STATE_LIMIT / x_rm, "eta": STATE_LIMIT / eta, "E_hat": STATE_LIMIT / E_hat,
            "v_hist": STATE_LIMIT / hist, "y_hist": STATE_LIMIT / hist, "u_hist": STATE_LIMIT, "u_last": STATE_LIMIT,
            "x_h": STATE_LIMIT / filt, "X_phi": STATE_LIMIT / filt}
