"""Type stub of the compiled module ``aofc_rt.studies._linear_loop`` (cpp/studies/linear/linear_loop.cpp):
the closed loop on :class:`aofc_rt.sim.LinearPlant`, compiled.

Kept in step with the module by tests/python/test_linear_loop.py: every public name of
``_linear_loop`` is here, and nothing else.
"""
from __future__ import annotations

from typing import Any, TypeAlias

import numpy as np
from numpy.typing import NDArray

from ..design import Design

# Integer or float NumPy arrays.
_Samples: TypeAlias = NDArray[np.integer[Any]] | NDArray[np.floating[Any]]

def fly_linear(designs: list[Design], plant: dict[str, _Samples], y_com: _Samples,
               draws: _Samples | None = None) -> dict[str, NDArray[np.float64]]:
    """A batch of closed loops on sim.LinearPlant twins (cpp/studies/linear/closed_loop.hpp) with the GIL released.

    One case per design, all of one state dimension n_x and 1 + n_ybar outputs: ``plant`` holds
    (N, ...) arrays ``Phi`` (n_x, n_x), ``G0``, ``G1``, ``x0`` (n_x), ``C`` (outputs, n_x), ``bias``,
    ``noise``, ``m0`` (outputs: the initial measurement), ``truth0``, ``alpha``, ``rate_h``,
    ``pos_min``, ``pos_max``, ``substeps``, ``n_delay``; ``y_com`` is (N, n); ``draws`` (N, n - 1,
    outputs) the standard normals of measurements 1 … n - 1, needed when a plant has noise. Returns
    sim.run's columns but ``t`` and ``y_com`` (and ``u_cmd``, ``nn_gain``, ``y_true``) as (N, n[, ...])
    arrays. At most 32 states, 4 outputs, 1000 sub-steps, a delay of 4096 sub-steps.
    """
