"""Type stub of the compiled module ``aofc_rt._core`` (cpp/src/module.cpp, controller.cpp, fast_path.cpp).

Kept in step with the module by tests/python/test_typing.py: every public name of ``_core`` (and of
``Controller`` and ``Status``) is here, and nothing else.
"""
from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any, ClassVar, SupportsIndex, SupportsInt, TypeAlias

import numpy as np
from numpy.typing import NDArray

from .design import Design

# A number step accepts: an instance of numbers.Real (float, int, bool, NumPy integer and float
# scalars, Fraction); numpy.bool_, 0-d arrays, Decimal, str and complex raise TypeError.
_Real: TypeAlias = float | numbers.Real | np.integer[Any] | np.floating[Any]
# ȳ: a list or tuple of real numbers, or a 1-d integer or float array of n_ybar numbers.
_Ybar: TypeAlias = Sequence[_Real] | NDArray[np.integer[Any]] | NDArray[np.floating[Any]]
# step_many's samples: integer or float NumPy arrays (y_com, y 1-d; ybar (n, n_ybar)).
_Samples: TypeAlias = NDArray[np.integer[Any]] | NDArray[np.floating[Any]]
_Int: TypeAlias = SupportsInt | SupportsIndex

class Status:
    """Bit flags of ``telemetry()['status']`` (aofc::Status); ``aofc_rt.Status`` is the IntFlag."""

    OK: ClassVar[Status]
    BAD_Y_COM: ClassVar[Status]
    BAD_Y: ClassVar[Status]
    BAD_YBAR: ClassVar[Status]
    NONFINITE_INTERNAL: ClassVar[Status]
    NOT_INITIALISED: ClassVar[Status]
    RANGE_Y_COM: ClassVar[Status]
    RANGE_Y: ClassVar[Status]
    RANGE_YBAR: ClassVar[Status]
    W_PROJECTED: ClassVar[Status]
    V_PROJECTED: ClassVar[Status]
    RECOVERED: ClassVar[Status]
    REJECTED: ClassVar[Status]
    __members__: ClassVar[dict[str, Status]]

    def __init__(self, value: _Int) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def value(self) -> int: ...
    def __int__(self) -> int: ...
    def __index__(self) -> int: ...
    def __hash__(self) -> int: ...
    def __eq__(self, other: object) -> bool: ...
    def __ne__(self, other: object) -> bool: ...
    def __lt__(self, other: Status | _Int) -> bool: ...
    def __le__(self, other: Status | _Int) -> bool: ...
    def __gt__(self, other: Status | _Int) -> bool: ...
    def __ge__(self, other: Status | _Int) -> bool: ...
    def __and__(self, other: Status | _Int) -> int: ...
    def __rand__(self, other: Status | _Int) -> int: ...
    def __or__(self, other: Status | _Int) -> int: ...
    def __ror__(self, other: Status | _Int) -> int: ...
    def __xor__(self, other: Status | _Int) -> int: ...
    def __rxor__(self, other: Status | _Int) -> int: ...
    def __invert__(self) -> int: ...
    def __getstate__(self) -> int: ...
    def __setstate__(self, state: _Int, /) -> None: ...

class Controller:
    """The C++ controller; ``Controller(design)`` with an ``aofc_rt.design.Design``."""

    def __init__(self, design: Design) -> None: ...
    def step(self, y_com: _Real, y: _Real, ybar: _Ybar) -> float:
        """One sample: command, output, extra measurements -> actuator command [rad]."""
    def step_many(self, y_com: _Samples, y: _Samples, ybar: _Samples) -> tuple[NDArray[np.float64], NDArray[np.uint32]]:
        """step over arrays of samples (ybar of shape (n, n_ybar)) with the GIL released -> (u, status)."""
    def reset(self) -> None:
        """Back to the initial state."""
    def engage(self, on: bool | np.bool_) -> None:
        """Engage (True) or disengage the NN at run time; its share of v ramps, no jump."""
    def state(self) -> dict[str, NDArray[np.float64]]:
        """Every internal state, as a dict of float64 arrays."""
    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a checkpoint from state(); malformed ones raise ValueError and change nothing."""
    def telemetry(self) -> dict[str, float]:
        """This step's signals and status (``status`` an int)."""
    @property
    def design(self) -> Design: ...
    def __getstate__(self) -> tuple[Design, dict[str, NDArray[np.float64]]]: ...
    def __setstate__(self, state: tuple[Design, dict[str, Any]], /) -> None: ...

def spec() -> dict[str, Any]:
    """The core's parameter, state, telemetry and status lists and its constants."""

def dims(r: _Int, n_c: _Int, n_ybar: _Int, n1: _Int, n2: _Int, nn_spacing: _Int = 1,
         act_delay: _Int = 0, filter_order: _Int = 0) -> dict[str, int]:
    """Every dimension that follows from (r, n_c, n_ybar, n1, n2), the history lengths and the filter order."""

def instantiations() -> list[tuple[int, int, int, int, int]]:
    """Dimension sets (r, n_c, n_ybar, n1, n2) compiled into this module."""
