"""The core's lists and constants, read from the compiled module.

Each list is written once, in the C++ core (``AOFC_PARAMS`` in params.hpp, ``AOFC_CHECKPOINT`` and
``AOFC_TELEMETRY`` in state.hpp, ``AOFC_STATUS`` in status.hpp); the design, the reference, the
binding, the text formats and the tests derive from what this module reads of them.
"""
from __future__ import annotations

import enum
from collections.abc import Mapping
from typing import TYPE_CHECKING, NamedTuple

from . import _core

__all__ = ["PARAMS", "PARAM_NAMES", "STATE", "STATE_KEYS", "TELEMETRY", "Status", "sizes", "shape",
           "TINY", "SIGMOID_CLIP", "PROJECT_MARGIN", "STATE_LIMIT", "RECOVER_AFTER", "HCAP", "DCAP", "FCAP",
           "ADAPTATIONS"]

_SPEC = _core.spec()


class Param(NamedTuple):
    """A field of ``aofc::Params``: ``kind`` is real (finite), bound (> 0, may be +inf), count
    (a whole number) or flag (0 or 1); ``shape`` names its dimensions (``sizes`` keys or numbers)."""

    name: str
    kind: str
    shape: tuple[str, ...]
    doc: str


class Entry(NamedTuple):
    """An entry of a checkpoint (``state()``), its shape as dimension names."""

    name: str
    shape: tuple[str, ...]
    doc: str


def _split(s: str) -> tuple[str, ...]:
    return tuple(s.split(",")) if s else ()


PARAMS: tuple[Param, ...] = tuple(Param(n, k, _split(s), d) for n, k, s, d in _SPEC["params"])
PARAM_NAMES: tuple[str, ...] = tuple(p.name for p in PARAMS)
STATE: tuple[Entry, ...] = tuple(Entry(n, _split(s), d) for n, s, d in _SPEC["state"])
STATE_KEYS: tuple[str, ...] = tuple(e.name for e in STATE)
TELEMETRY: tuple[str, ...] = tuple(n for n, _ in _SPEC["telemetry"])  # then "status"

if TYPE_CHECKING:
    # For type checkers: the members are the core's (AOFC_STATUS), known only at run time; each is a Status.
    class _StatusMeta(enum.EnumMeta):
        def __getattr__(cls, name: str) -> Status: ...

    class Status(enum.IntFlag, metaclass=_StatusMeta):
        pass
else:
    Status = enum.IntFlag("Status", [("OK", 0)] + [(n, bit) for n, bit, _ in _SPEC["status"]]
                          + [("REJECTED", _SPEC["REJECTED"])], module=__name__)
Status.__doc__ = ("Bit flags of ``telemetry()['status']`` (aofc::Status): "
                  + "; ".join(f"{n}: {doc}" for n, _, doc in _SPEC["status"]))

TINY: float = _SPEC["TINY"]                      # |x| below it is stored as +0.0
SIGMOID_CLIP: float = _SPEC["SIGMOID_CLIP"]      # the sigmoid's a z is clipped to ±SIGMOID_CLIP
PROJECT_MARGIN: float = _SPEC["PROJECT_MARGIN"]  # a projected norm lands this fraction inside
STATE_LIMIT: float = _SPEC["STATE_LIMIT"]        # set_state's bound is STATE_LIMIT / g
RECOVER_AFTER: int = _SPEC["RECOVER_AFTER"]      # internal rejections in a row before the safe state
HCAP: int = _SPEC["HCAP"]                        # compiled history capacity [samples]
DCAP: int = _SPEC["DCAP"]                        # compiled delay-line capacity [samples]
FCAP: int = _SPEC["FCAP"]                        # compiled capacity of the Δ_h estimate's filter order
ADAPTATIONS: tuple[str, ...] = ("paper", "composite", "observer")  # the adaptation field's 0, 1, 2


def sizes(r: int, n_c: int, n_ybar: int, n1: int, n2: int, nn_spacing: int = 1, act_delay: int = 0,
          filter_order: int = 0) -> dict[str, int]:
    """Every dimension that follows from (r, n_c, n_ybar, n1, n2) (aofc::dims), the history
    lengths for ``nn_spacing`` and ``act_delay``, and the filter's ``n_f`` (``filter_order``)."""
    return _core.dims(r, n_c, n_ybar, n1, n2, nn_spacing, act_delay, filter_order)


def shape(names: tuple[str, ...], sz: Mapping[str, int]) -> tuple[int, ...]:
    """A spec shape as numbers, given ``sizes(...)``."""
    return tuple(sz[n] if n in sz else int(n) for n in names)
