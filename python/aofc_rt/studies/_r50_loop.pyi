"""Type stub of the compiled module ``aofc_rt.studies._r50_loop`` (cpp/studies/r50/r50_loop.cpp):
the R-50 closed loop of the studies, compiled.

Kept in step with the module by tests/python/test_typing.py: every public name of ``_r50_loop`` is
here, and nothing else.
"""
from __future__ import annotations

from typing import Any, TypeAlias

import numpy as np
from numpy.typing import NDArray

from ..design import Design

# Integer or float NumPy arrays.
_Samples: TypeAlias = NDArray[np.integer[Any]] | NDArray[np.floating[Any]]

def fly_r50(designs: list[Design], plant: dict[str, _Samples], y_com: _Samples, inversion: _Samples,
            noise: _Samples | None = None, bias: _Samples | None = None) -> dict[str, NDArray[np.float64]]:
    """A batch of R-50 closed loops (cpp/studies/r50/closed_loop.hpp) with the GIL released.

    One case per design: ``plant`` holds (N, ...) arrays ``A`` (5, 5), ``B``, ``Phi`` (5, 5), ``G0``,
    ``G1``, ``x0`` (5), ``h``, ``tau``, ``pos_limit``, ``rate_limit``, ``substeps``, ``n_delay``;
    ``y_com`` is (N, n); ``inversion`` (N, 4) is each design's p, Mq_hat, Md_hat, tau_hat; ``noise``
    (N, n, 2) and ``bias`` (N, 2) both or neither. Returns sim.run's columns (and ``u_cmd``,
    ``nn_gain``) as (N, n[, ...]) arrays.
    """
