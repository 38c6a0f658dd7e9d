"""What a campaign flies: the scenario protocol, and the scenarios built in.

A spec names its scenario in a top-level key, ``scenario = "linear"``: a built-in name
(:data:`BUILT_IN`) or ``"module:object"`` (imported on the client and on every worker), so a
user's scenario runs without editing the package. A scenario is any object with the members of
:class:`Scenario` (nothing to inherit). The campaign gives it the spec's own tables once
(:meth:`Scenario.configure`); then, for each case, it builds the flight, flies it (the scenario's
compiled :meth:`fly` where it has one, else :func:`aofc_rt.sim.run`) and scores the output. The
case's seeds, Parquet parts, resume, a worker's death, the report and ``rerun`` are the campaign's
and hold for every scenario.

Built in:

- ``r50``: the R-50 pitch study (:mod:`aofc_rt.studies.r50`), compiled loop; the default.
- ``linear``: your airframe as a state-space model (``[model]``) behind your actuator
  (``[actuator]``), designed by :func:`aofc_rt.design.for_plant`, flown on
  :class:`aofc_rt.sim.LinearPlant` in the compiled linear loop (the same bits as ``sim.run``).
- ``jsbsim``: any aircraft :class:`aofc_rt.jsbsim.Plant` accepts (``[jsbsim]``), designed by
  :func:`aofc_rt.jsbsim.design`, flown through ``sim.run`` on the workers.
- ``jsbsim_axes``: such an aircraft in pitch, roll and sideslip at once (``Plant(aircraft,
  axes=...)``), one design per axis, flying :func:`aofc_rt.jsbsim.coordinated_turn`.
"""
from __future__ import annotations

import dataclasses
import importlib
import math
from collections.abc import Callable, Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["Scenario", "Parameter", "Flight", "BUILT_IN", "resolve", "STATES", "noise_seed"]

#: What :meth:`Scenario.score` may call a case (the report's failure modes build on them).
STATES = ("stable", "oscillating", "diverged", "infeasible")

#: The scenarios a spec names by name alone.
BUILT_IN: dict[str, str] = {
    "r50": "aofc_rt.campaign.scenarios.r50:R50",
    "linear": "aofc_rt.campaign.scenarios.linear:Linear",
    "jsbsim": "aofc_rt.campaign.scenarios.jsbsim:JSBSim",
    "jsbsim_axes": "aofc_rt.campaign.scenarios.jsbsim_axes:JSBSimAxes",
}


@dataclasses.dataclass(frozen=True)
class Parameter:
    """A dispersable parameter: its nominal value, unit, and the bound the plant needs.

    ``low``: the least value the scenario can fly (``-inf``: none); ``strict``: it must stay above
    ``low``, not at it; ``why``: a reason the spec's error gives (else the bound alone).
    """

    nominal: float
    unit: str = ""
    low: float = -math.inf
    strict: bool = False
    why: str = ""

    def refuses(self, short: str, lo: float) -> str:
        """Why a distribution reaching ``lo`` cannot be flown ("" if it can)."""
        if self.low == -math.inf or (lo > self.low if self.strict else lo >= self.low):
            return ""
        op = ">" if self.strict else ">="
        if self.why:
            return f"{short} must stay {op} {self.low:g}{self.why}: the distribution reaches {lo}"
        return f"{short} must stay {op} {self.low:g}: the distribution reaches {lo} (give low {op} {self.low:g})"


@dataclasses.dataclass
class Flight:
    """One case made ready to fly: ``(design, plant, command, duration)`` and what scoring needs.

    ``plant`` is fresh (never stepped): flying it consumes it. ``design`` may be a sequence of
    designs, one per channel of the plant (``sim.run`` flies them as a ``MultiController``).
    ``info``: anything the scenario's :meth:`Scenario.score` reads back (``out["flight"].info``).
    Unpacks as the four.
    """

    design: Any
    plant: Any
    command: Callable[[float], Any]
    duration: float
    info: dict = dataclasses.field(default_factory=dict)
    error: str | None = None

    def __iter__(self):
        return iter((self.design, self.plant, self.command, self.duration))

    @property
    def n(self) -> int:
        """Samples flown: ``round(duration / dt)``, as ``sim.run`` counts them."""
        return int(round(self.duration / self.dt))

    @property
    def dt(self) -> float:
        """The design's sample period (the first channel's, for a sequence of designs)."""
        return self.design.dt if hasattr(self.design, "dt") else self.design[0].dt

    @property
    def y_com(self) -> np.ndarray:
        """The command's samples ``command(k dt)``, as ``sim.run`` reads them ((n, N) for N channels)."""
        t = np.arange(self.n) * self.dt
        samples = getattr(self.command, "samples", None)
        if samples is not None:
            return np.asarray(samples(t), dtype=float)
        if not hasattr(self.design, "dt"):          # one value per channel: (n, N)
            return np.array([[float(v) for v in self.command(float(x))] for x in t])
        return np.array([float(self.command(float(x))) for x in t])


@runtime_checkable
class Scenario(Protocol):
    """What a campaign needs of a scenario.

    - ``parameters``: every parameter it disperses, ``"section.name"`` to :class:`Parameter`, in
      the fixed order of the seeds' spawn keys (sections ``plant``, ``sensors``, ``command``,
      ``design``); a spec disperses any of them in ``[section.name]`` tables.
    - ``design_keys``: the keys of a ``[[designs]]`` table other than ``name``, with their defaults
      (their types are the defaults' types).
    - ``tables``: the names of the spec's top-level tables it reads (``[model]``, ...).
    - ``metrics``: the float columns :meth:`score` gives, and ``worst``, the one the report ranks
      worst cases by (largest first).
    - ``defaults``: campaign settings it prefers (``duration``, ``rate_hz``); the spec's win.
    - ``configure(tables, settings)``: a scenario for these tables and campaign settings (``seed``,
      ``duration``, ``rate_hz``, ``substeps``); ValueError ``"[table] key: reason"`` otherwise.
    - ``build(case)``: the :class:`Flight` of ``case`` (the spec's case dict: ``case``, ``sample``,
      ``seed``, ``design`` and the design's keys, and every parameter's value); ValueError, or a
      Flight with ``error``, when the case cannot be flown (it is then "infeasible").
    - ``score(out)``: metrics and the failure mode of a flown case: a dict with ``state`` (one of
      :data:`STATES`) and the ``metrics``. ``out`` is ``sim.run``'s output plus ``out["flight"]``
      (the case's Flight) and, when the plant keeps its true output, ``out["y_true"]``: judge
      tracking on it, not on the noisy measurement.

    Optional: ``fly(flights) -> list[out]``, a batch in compiled code giving ``sim.run``'s bits.
    """

    parameters: Mapping[str, Parameter]
    design_keys: Mapping[str, Any]
    tables: tuple[str, ...]
    metrics: tuple[str, ...]
    worst: str
    defaults: Mapping[str, float]

    def configure(self, tables: Mapping[str, Any], settings: Mapping[str, Any]) -> Scenario: ...

    def build(self, case: dict) -> Flight: ...

    def score(self, out: dict) -> dict: ...


def resolve(name: str) -> Scenario:
    """The (unconfigured) scenario ``name``: a key of :data:`BUILT_IN` or ``"module:object"``.

    ``object`` may be a class (instantiated without arguments) or an instance. ValueError names
    what is wrong: an unknown name, a module that does not import, an object it lacks, or an object
    without the members of :class:`Scenario`.
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"scenario: must be a name, got {name!r}")
    target = BUILT_IN.get(name, name)
    if ":" not in target:
        raise ValueError(f"scenario: unknown scenario {name!r}; built in: {', '.join(BUILT_IN)}, or give "
                         "'module:object'")
    mod_name, _, attr = target.partition(":")
    try:
        mod = importlib.import_module(mod_name)
    except ImportError as exc:
        raise ValueError(f"scenario: {name!r}: module {mod_name!r} does not import ({exc})") from None
    obj: Any = mod
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise ValueError(f"scenario: {name!r}: module {mod_name!r} has no {attr!r}")
        obj = getattr(obj, part)
    if isinstance(obj, type):
        try:
            obj = obj()
        except TypeError as exc:
            raise ValueError(f"scenario: {name!r}: a class must be made without arguments ({exc})") from None
    missing = [m for m in ("parameters", "design_keys", "tables", "metrics", "worst", "defaults", "configure",
                           "build", "score") if not hasattr(obj, m)]
    if missing:
        raise ValueError(f"scenario: {name!r} lacks {', '.join(missing)} (aofc_rt.campaign.scenario.Scenario)")
    return obj


def noise_seed(seed: int, sample: int, parameters) -> np.random.SeedSequence:
    """Sample ``sample``'s sensor-noise seed: spawn key ``(sample, len(parameters))``, after every
    parameter's own (each generator made from it draws the same numbers)."""
    return np.random.SeedSequence(seed, spawn_key=(sample, len(parameters)))


def step_duration_check(settings: Mapping[str, Any], span: Mapping[str, float]) -> str:
    """Why ``duration`` cannot hold the first step's hold (``t_on + hold``), "" if it can."""
    t_on, hold = span["command.t_on"], span["command.hold"]
    if settings["duration"] < t_on + hold:
        return (f"duration: must cover t_on + hold (the first step's hold), {t_on} + {hold} s, "
                f"got {settings['duration']}")
    return ""


def step_check(parameters: Mapping[str, Parameter], settings: Mapping[str, Any],
               supports: Mapping[str, tuple[float, float]]) -> str:
    """:func:`step_duration_check` at the largest ``command.t_on`` and ``command.hold`` the spec can draw."""
    span = {n: parameters[n].nominal for n in ("command.t_on", "command.hold")}
    span.update({n: hi for n, (lo, hi) in supports.items() if n in span})
    return step_duration_check(settings, span)


def numbers(table: str, raw: Mapping[str, Any], defaults: Mapping[str, float]) -> dict[str, float]:
    """``defaults`` updated from a spec table of finite numbers; ValueError ``"[table] key: reason"``."""
    out = dict(defaults)
    for key, val in dict(raw).items():
        if key not in defaults:
            raise ValueError(f"[{table}] {key}: unknown key; known: {', '.join(defaults)}")
        if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
            raise ValueError(f"[{table}] {key}: must be a finite number, got {val!r}")
        out[key] = float(val)
    return out
