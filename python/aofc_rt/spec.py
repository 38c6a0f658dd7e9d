"""The core's lists and constants, read from the compiled module, and the units of what it reports.

Each list is written once, in the C++ core (``AOFC_PARAMS`` in params.hpp, ``AOFC_CHECKPOINT`` and
``AOFC_TELEMETRY`` in state.hpp, ``AOFC_STATUS`` in status.hpp); the design, the reference, the
binding, the text formats and the tests derive from what this module reads of them.
"""
from __future__ import annotations

import enum
import types
from collections.abc import Mapping
from typing import TYPE_CHECKING, NamedTuple

from ._core import dims as _core_dims
from ._core import spec as _core_spec

__all__ = ["PARAMS", "PARAM_NAMES", "STATE", "STATE_KEYS", "TELEMETRY", "Status", "sizes", "shape",
           "TINY", "SIGMOID_CLIP", "PROJECT_MARGIN", "STATE_LIMIT", "RECOVER_AFTER", "HCAP", "DCAP", "FCAP",
           "ADAPTATIONS", "UNITS", "unit"]

_SPEC = _core_spec()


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
    return _core_dims(r, n_c, n_ybar, n1, n2, nn_spacing, act_delay, filter_order)


def shape(names: tuple[str, ...], sz: Mapping[str, int]) -> tuple[int, ...]:
    """A spec shape as numbers, given ``sizes(...)``."""
    return tuple(sz[n] if n in sz else int(n) for n in names)


# What each column of sim.run and each telemetry field measures: y ("y"), one of its time
# derivatives ("y/s"), the pseudo-controls' unit ("v"), the surface's ("u") or a fixed unit. The
# pseudo-controls v_*, Δ, Δ̂_h and ε add up in b0 (v + Δ) = y⁽ʳ⁾ + Σ aᵢ y⁽ⁱ⁾ (eq. 10), and every design
# the library makes has b0 = a_(r-1) = p [1/s] (eq. 71): v is the commanded y⁽ʳ⁻¹⁾, the pitch
# acceleration for pitch attitude, which is what a flight-control engineer reads a pseudo-control as.
# W's outputs are v_ad's (σ is dimensionless); V's inputs μ are scaled to numbers (mu_scale).
_KINDS: dict[str, str] = {
    "t": "s",
    # the controlled output and its references (sim.run), the tracking error (telemetry)
    "y": "y", "y_com": "y", "y_rm": "y", "y_rm_unhedged": "y", "e": "y",
    # the measured derivative ȳ (one derivative of y for the pitch axis: ȳ = q)
    "ybar": "y/s",
    # the R-50 plant's output_names (sim.run repeats y and ȳ under them)
    "theta": "y", "q": "y/s",
    # the surface: its command (u_cmd, delta_cmd), position (delta) and the hedge's model of it (u_hat)
    "delta_cmd": "u", "delta": "u", "u_cmd": "u", "u_hat": "u",
    # pseudo-controls and the inversion error: y's (r-1)-th derivative (b0 = p [1/s])
    "v_ad": "v", "v_h": "v", "v_rm": "v", "v_dc": "v", "v": "v",
    "Delta": "v", "Delta_h_hat": "v", "eps": "v",
    # the NN's weights and their norms (telemetry frames carry the norms)
    "W": "v", "W_norm": "v", "V": "1", "V_norm": "1",
    "nn_gain": "1", "status": "1", "seq": "1",
}


def unit(name: str, r: int = 3, y: str = "rad", u: str = "rad") -> str:
    """The SI unit of a :func:`aofc_rt.sim.run` column or a telemetry field, for a design of relative
    degree ``r`` whose output y is in ``y`` and whose surface command in ``u``.

    The pseudo-controls (``v``, ``v_ad``, ``v_h``, ``v_rm``, ``v_dc``), the inversion error
    (``Delta``, ``Delta_h_hat``, ``eps``) and ``W`` are in units of y's (r − 1)-th derivative: the
    library's designs have b0 = p [1/s] in b0 (v + Δ) = y⁽ʳ⁾ + p y⁽ʳ⁻¹⁾, so v is the commanded
    y⁽ʳ⁻¹⁾ (for pitch attitude, r = 3: the pitch acceleration in rad/s^2). ``ybar`` (and ``q``) are
    in units of y's first derivative (the pitch axis's ȳ = q; a ȳ that is y's j-th derivative is in
    y/s^j). Dimensionless quantities are ``"1"``. :data:`UNITS` is this table for pitch attitude.

    Examples
    --------
    >>> unit("v_ad"), unit("delta"), unit("t"), unit("status")
    ('rad/s^2', 'rad', 's', '1')
    >>> unit("v_ad", r=4, y="m"), unit("e", y="m")      # a design of r = 4 whose y is in metres
    ('m/s^3', 'm')
    """
    try:
        kind = _KINDS[name]
    except KeyError:
        raise KeyError(f"{name!r}: not a sim.run column or telemetry field (aofc_rt.spec.UNITS)") from None
    if isinstance(r, bool) or not isinstance(r, int) or r < 1:
        raise ValueError(f"r: must be a whole number >= 1, got {r!r}")
    if kind == "y":
        return y
    if kind == "u":
        return u
    if kind == "y/s":
        return f"{y}/s"
    if kind == "v":
        return y if r == 1 else f"{y}/s" if r == 2 else f"{y}/s^{r - 1}"
    return kind


# Pitch attitude, the R-50's and every shipped design's (y = θ and the surface in rad, r = 3: the
# airframe's 2 plus the actuator lag's 1); unit(name, r=design.r, y=...) gives another design's.
#: Every column of :func:`aofc_rt.sim.run` and every telemetry field (``Controller.telemetry()``, the
#: C API's telemetry struct, :data:`aofc_rt.telemetry.FIELDS`) to its SI unit, for pitch attitude.
UNITS: Mapping[str, str] = types.MappingProxyType({name: unit(name) for name in _KINDS})
