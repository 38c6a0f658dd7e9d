"""A campaign's dispersion spec (a TOML file) and the cases it defines.

A spec names its scenario (:mod:`.scenario`: what a case flies and how it is scored), the designs
flown and a distribution for each dispersed parameter::

    scenario = "r50"         # the default; "linear", "jsbsim", or "module:object" (your own)

    [campaign]
    seed = 20261213          # the root of every case's random numbers
    duration = 13.0          # s
    rate_hz = 200.0
    substeps = 10            # plant sub-steps per sample
    cases_per_task = 50      # cases per Dask task
    limits_max = 0.5         # failure mode "limits": actuator on a limit over more of the run

    [[designs]]              # every sample is flown by every design (paired comparison)
    name = "paper"
    base = "paper"           # "paper" (r50.paper_design), "tuned", "composite" or "observer" (studies.r50.cases)
    adaptive = true          # the NN on
    hedge = true

    [plant.Md]               # eq. 69's M_delta, normal about the nominal, 10 % standard deviation
    dist = "normal"
    rel_std = 0.1

The ``r50`` scenario's parameters (:data:`PARAMETERS`, nominal value, units): ``plant.<c>`` for each of eq. 69's
coefficients (``r50.COEFFICIENTS``), ``plant.tau``, ``plant.T_D`` [s], ``plant.pos_limit`` [rad],
``plant.rate_limit`` [rad/s]; ``sensors.theta_bias`` [rad], ``sensors.q_bias`` [rad/s],
``sensors.theta_noise`` [rad], ``sensors.q_noise`` [rad/s] (standard deviations of white noise per
sample); ``command.amplitude_deg``, ``command.t_on`` [s], ``command.hold`` [s]; ``design.md_hat_ratio``,
``design.mq_hat_ratio``. Distributions (:data:`DISTRIBUTIONS`): ``normal`` (``mean``, default the
nominal; ``std`` or ``rel_std`` of the nominal's magnitude; optional ``low``, ``high`` clip),
``uniform`` (``low``, ``high``, or ``rel``: nominal ± rel |nominal|), ``fixed`` (``value``) and
``choice`` (``values``).

Other scenarios list theirs in ``scenario.parameters`` (``Spec.nominal``) and the keys of their
``[[designs]]`` tables in ``scenario.design_keys``; docs/campaigns.md gives each.

Case ``i`` is sample ``i // D`` flown by design ``i % D`` (D designs). Sample ``j``'s draw of the
parameter at position ``k`` of the scenario's parameters (:data:`PARAMETERS` for ``r50``) comes from
``np.random.default_rng(SeedSequence(seed, spawn_key=(j, k)))`` and its sensor noise from spawn
key ``(j, len(parameters))``: the same numbers on any machine, whatever else the spec disperses.

What cannot run is refused here, before anything runs: ``rate_hz`` outside [:data:`RATE_HZ_MIN`,
:data:`RATE_HZ_MAX`], a ``duration`` of more than :data:`MAX_SAMPLES` samples per case (memory per
case) and ``cases_per_task`` above :data:`MAX_CASES_PER_TASK` (memory per task).
"""
from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import sys
from collections.abc import Mapping
from typing import Any

import numpy as np

from .. import r50
from .scenario import Parameter, noise_seed

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["Spec", "SpecError", "load", "loads", "PARAMETERS", "DISTRIBUTIONS", "BASES", "NOMINAL", "RATE_HZ_MIN",
           "RATE_HZ_MAX", "MAX_SAMPLES", "BYTES_PER_SAMPLE", "MAX_CASES_PER_TASK", "samples", "check_cases_per_task",
           "DESIGN_KEYS", "R50_PARAMETERS", "HOLD_WHY"]

#: Every dispersable parameter with its nominal value, in the fixed order of the seeds' spawn keys.
NOMINAL: dict[str, float] = {
    **{f"plant.{k}": float(v) for k, v in r50.COEFFICIENTS.items()},
    "plant.tau": r50.TAU, "plant.T_D": r50.T_D, "plant.pos_limit": r50.POS_LIMIT, "plant.rate_limit": r50.RATE_LIMIT,
    "sensors.theta_bias": 0.0, "sensors.q_bias": 0.0, "sensors.theta_noise": 0.0, "sensors.q_noise": 0.0,
    "command.amplitude_deg": 10.0, "command.t_on": 1.0, "command.hold": 3.0,
    "design.md_hat_ratio": 0.7, "design.mq_hat_ratio": 2.0,
}
PARAMETERS: tuple[str, ...] = tuple(NOMINAL)
#: The keys each distribution takes (required first, then optional).
DISTRIBUTIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "normal": ((), ("mean", "std", "rel_std", "low", "high")),
    "uniform": ((), ("low", "high", "rel")),
    "fixed": (("value",), ()),
    "choice": (("values",), ()),
}
#: The controller's rates a campaign flies [Hz]: at least 10 samples in the last second of a hold
#: (where the residual oscillation is measured); at most what the compiled histories (64 samples) hold
#: of every base design's NN window and actuator-model delay.
RATE_HZ_MIN, RATE_HZ_MAX = 10.0, 1000.0
#: Samples per case at most (``round(duration * rate_hz)``): one flown case holds its outputs and the
#: metrics' temporaries, at most :data:`BYTES_PER_SAMPLE` a sample (tested), so about 1 GiB at most.
MAX_SAMPLES = 2 ** 19
BYTES_PER_SAMPLE = 2048
#: Cases per task at most: a task holds its rows (a few KiB each) until it returns them.
MAX_CASES_PER_TASK = 100_000
BASES = ("paper", "tuned", "composite", "observer", "observer_f40")   # keys of studies.r50.cases.DESIGNS
_CAMPAIGN_KEYS = {"name": str, "seed": int, "duration": float, "rate_hz": float, "substeps": int,
                  "cases_per_task": int, "limits_max": float}
#: The keys of an ``r50`` [[designs]] table other than ``name``, with their defaults.
DESIGN_KEYS: dict[str, Any] = {"base": "paper", "adaptive": True, "hedge": True}
# Parameters that must stay positive (the plant refuses others), or non-negative.
_POSITIVE = {"plant.tau", "plant.pos_limit", "plant.rate_limit"}
_NONNEGATIVE = {"plant.T_D", "sensors.theta_noise", "sensors.q_noise"}
# The study's residual oscillation is the last second of each hold, the first (before t_on) included.
_AT_LEAST_1S = {"command.t_on", "command.hold"}
HOLD_WHY = " s (the residual oscillation is a hold's last second)"


def _r50_parameter(name: str) -> Parameter:
    if name in _POSITIVE:
        return Parameter(NOMINAL[name], low=0.0, strict=True)
    if name in _NONNEGATIVE:
        return Parameter(NOMINAL[name], low=0.0)
    if name in _AT_LEAST_1S:
        return Parameter(NOMINAL[name], "s", low=1.0, why=HOLD_WHY)
    return Parameter(NOMINAL[name])


#: The ``r50`` scenario's parameters with their bounds.
R50_PARAMETERS: dict[str, Parameter] = {name: _r50_parameter(name) for name in PARAMETERS}


class SpecError(ValueError):
    """A malformed spec: the message names the file, the key and the reason."""


@dataclasses.dataclass(frozen=True)
class Dispersion:
    """One parameter's distribution (as checked by :func:`loads`)."""

    name: str
    dist: str
    args: Mapping[str, Any]
    support: tuple[float, float]
    nominal: float

    def draw(self, rng: np.random.Generator):
        a, nom = self.args, self.nominal
        if self.dist == "fixed":
            return float(a["value"])
        if self.dist == "choice":
            return float(a["values"][int(rng.integers(len(a["values"])))])
        if self.dist == "uniform":
            lo, hi = _uniform_bounds(a, nom)
            return float(rng.uniform(lo, hi))
        mean = float(a.get("mean", nom))
        std = float(a["std"]) if "std" in a else float(a["rel_std"]) * abs(nom)
        x = mean + std * float(rng.standard_normal())
        return float(min(max(x, a.get("low", -math.inf)), a.get("high", math.inf)))


def _uniform_bounds(a, nom):
    if "rel" in a:
        return nom - a["rel"] * abs(nom), nom + a["rel"] * abs(nom)
    return float(a["low"]), float(a["high"])


@dataclasses.dataclass(frozen=True)
class Design:
    """One design of the campaign: its name and the values of the scenario's design keys.

    For ``r50``: ``base`` with the NN (``adaptive``) and the hedge on or off. The keys read as
    attributes (``d.base``).
    """

    name: str
    options: tuple[tuple[str, Any], ...] = (("base", "paper"), ("adaptive", True), ("hedge", True))

    def __getattr__(self, key: str):
        for k, v in self.__dict__.get("options", ()):
            if k == key:
                return v
        raise AttributeError(key)


@dataclasses.dataclass(frozen=True)
class Spec:
    """A checked spec: its text (sent to the workers), the campaign settings, designs and dispersions."""

    text: str
    source: str
    name: str
    seed: int
    duration: float
    rate_hz: float
    substeps: int
    cases_per_task: int
    limits_max: float
    designs: tuple[Design, ...]
    dispersions: tuple[Dispersion, ...]
    scenario_name: str = "r50"
    scenario: Any = None

    @property
    def parameters(self) -> tuple[str, ...]:
        """The scenario's dispersable parameters, in the order of the seeds' spawn keys."""
        return tuple(self.scenario.parameters)

    @property
    def nominal(self) -> dict[str, float]:
        """Each of the scenario's parameters at its nominal value."""
        return {k: float(p.nominal) for k, p in self.scenario.parameters.items()}

    @property
    def digest(self) -> str:
        """SHA-256 of the text: results on disk belong to this spec or are refused."""
        return hashlib.sha256(self.text.encode()).hexdigest()

    @property
    def dispersed(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.dispersions)

    @property
    def noisy(self) -> bool:
        """Whether any sensor parameter is in the spec (then every case's measurements carry noise)."""
        return any(n.startswith("sensors.") for n in self.dispersed)

    def case(self, i: int) -> dict:
        """Case ``i``'s inputs: ``case``, ``sample``, the design's fields and every parameter's value.

        Examples
        --------
        >>> s = loads('[campaign]\\nseed = 1\\n[[designs]]\\nname = "a"\\n'
        ...           '[plant.Md]\\ndist = "normal"\\nrel_std = 0.1\\n')
        >>> c = s.case(3)
        >>> c["design"], c["sample"], c["plant.Md"] == s.case(3)["plant.Md"]
        ('a', 3, True)
        """
        if not 0 <= i < 2 ** 53:
            raise ValueError(f"case: must be in [0, 2**53), got {i}")
        D = len(self.designs)
        j, d = divmod(int(i), D)
        des = self.designs[d]
        row: dict[str, Any] = {"case": int(i), "sample": j, "seed": self.seed, "design": des.name, **dict(des.options)}
        values = self.nominal
        order = self.parameters
        for disp in self.dispersions:
            k = order.index(disp.name)
            values[disp.name] = disp.draw(np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(j, k))))
        row.update(values)
        return row

    def noise_seed(self, sample: int) -> np.random.SeedSequence:
        """The seed of sample ``sample``'s sensor noise (each generator made from it draws the same numbers)."""
        return noise_seed(self.seed, sample, self.parameters)

    def noise_rng(self, sample: int) -> np.random.Generator:
        """The sensor-noise generator of sample ``sample``."""
        return np.random.default_rng(self.noise_seed(sample))


def load(path) -> Spec:
    """Read and check the spec at ``path`` (:func:`loads`); :class:`SpecError` names the file."""
    path = os.fspath(path)
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as exc:
        raise SpecError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise SpecError(f"{os.path.basename(path)}: not UTF-8 text") from None
    return loads(text, source=os.path.basename(path))


def loads(text: str, source: str = "<spec>") -> Spec:
    """Check a spec's text; :class:`SpecError` (a ValueError) ``"FILE: [KEY] FIELD: reason"`` otherwise.

    Everything is checked before any case runs: unknown tables, keys, parameters and distributions,
    missing or non-numeric arguments, negative standard deviations, empty ranges, a distribution
    that can give a value the plant refuses (a normal over a positive quantity needs ``low`` > 0).

    Examples
    --------
    >>> loads('[plant.Md]\\ndist = "normal"\\nstd = -1\\n', "r50.toml")
    Traceback (most recent call last):
    ...
    aofc_rt.campaign.spec.SpecError: r50.toml: [plant.Md] std: must be >= 0, got -1
    """
    def fail(key: str, msg: str):
        raise SpecError(f"{source}: [{key}] {msg}" if key else f"{source}: {msg}")

    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{source}: not valid TOML: {exc}") from None
    from . import scenario as _scenario
    name = doc.pop("scenario", "r50")
    try:
        scen = _scenario.resolve(name)
    except ValueError as exc:
        raise SpecError(f"{source}: {exc}") from None
    params = scen.parameters
    dispersion_sections = tuple(dict.fromkeys(p.split(".", 1)[0] for p in params))
    sections = {"campaign", "designs", *dispersion_sections, *scen.tables}
    for key in doc:
        if key not in sections:
            fail(key, f"unknown table; known{' for scenario ' + repr(name) if name != 'r50' else ''}: "
                      f"{', '.join(sorted(sections))}")
    camp = doc.get("campaign", {})
    if not isinstance(camp, dict):
        fail("campaign", "must be a table")
    settings: dict[str, Any] = {"name": source, "seed": 0, "duration": 13.0, "rate_hz": 200.0, "substeps": 10,
                                "cases_per_task": 50, "limits_max": 0.5}
    settings.update(scen.defaults)
    for key, val in camp.items():
        typ = _CAMPAIGN_KEYS.get(key)
        if typ is None:
            fail("campaign", f"{key}: unknown key; known: {', '.join(_CAMPAIGN_KEYS)}")
        settings[key] = _typed(val, typ, lambda m, k=key: fail("campaign", f"{k}: {m}"))
    if not 0 <= settings["seed"] < 2 ** 63:
        fail("campaign", f"seed: must be in [0, 2**63), got {settings['seed']}")
    for key in ("duration", "rate_hz"):
        if not (settings[key] > 0 and math.isfinite(settings[key])):
            fail("campaign", f"{key}: must be positive and finite, got {settings[key]}")
    if not 1 <= settings["substeps"] <= r50.MAX_SUBSTEPS:
        fail("campaign", f"substeps: must be in [1, {r50.MAX_SUBSTEPS}], got {settings['substeps']}")
    if not RATE_HZ_MIN <= settings["rate_hz"] <= RATE_HZ_MAX:
        fail("campaign", f"rate_hz: must be in [{RATE_HZ_MIN:g}, {RATE_HZ_MAX:g}] Hz, got {settings['rate_hz']:g}")
    n = samples(settings["duration"], settings["rate_hz"])
    if n > MAX_SAMPLES:
        fail("campaign", f"duration: {settings['duration']} s at {settings['rate_hz']} Hz is {n} samples per case, "
                         f"more than {MAX_SAMPLES} (memory per case, {BYTES_PER_SAMPLE} bytes a sample)")
    bad = check_cases_per_task(settings["cases_per_task"])
    if bad:
        fail("campaign", f"cases_per_task: {bad}")
    if not 0 <= settings["limits_max"] <= 1:
        fail("campaign", f"limits_max: must be in [0, 1], got {settings['limits_max']}")

    keys = dict(scen.design_keys)
    raw_designs = doc.get("designs", [{"name": "paper" if name == "r50" else "default"}])
    if not isinstance(raw_designs, list) or not raw_designs:
        fail("designs", "must be one or more [[designs]] tables")
    designs = []
    for n, raw in enumerate(raw_designs):
        where = f"designs.{n}"
        if not isinstance(raw, dict):
            fail(where, "must be a table")
        fields: dict[str, Any] = dict(keys)
        for key, val in raw.items():
            if key == "name":
                fields["name"] = _typed(val, str, lambda m, w=where: fail(w, f"name: {m}"))
                continue
            if key not in keys:
                fail(where, f"{key}: unknown key; known: {', '.join(['name', *keys])}")
            fields[key] = _typed(val, type(keys[key]), lambda m, k=key, w=where: fail(w, f"{k}: {m}"))
        if "name" not in fields:
            fail(where, "name: missing")
        if name == "r50" and fields["base"] not in BASES:
            fail(where, f"base: must be one of {', '.join(BASES)}, got {fields['base']!r}")
        dname = fields.pop("name")
        designs.append(Design(dname, tuple(fields.items())))
    names = [d.name for d in designs]
    if len(set(names)) != len(names):
        fail("designs", f"name: each design needs its own name, got {names}")

    dispersed = tuple(f"{section}.{k}" for section in dispersion_sections
                      if isinstance(doc.get(section, {}), dict) for k in doc.get(section, {}))
    try:
        configured = scen.configure({t: doc[t] for t in scen.tables if t in doc},
                                    {**settings, "dispersed": dispersed,
                                     "designs": tuple(dict(d.options) for d in designs)})
    except ValueError as exc:
        raise SpecError(f"{source}: {exc}") from None
    params = configured.parameters
    dispersions = []
    for section in dispersion_sections:
        table = doc.get(section, {})
        if not isinstance(table, dict):
            fail(section, "must be a table of parameters")
        for pname, raw in table.items():
            key = f"{section}.{pname}"
            if key not in params:
                known = ", ".join(p.split(".", 1)[1] for p in params if p.startswith(section + "."))
                fail(key, f"unknown parameter; known in [{section}]: {known}")
            if not isinstance(raw, dict):
                fail(key, "must be a table with dist = ...")
            dispersions.append(_dispersion(key, params[key], raw, lambda m, k=key: fail(k, m)))
    supports = {d.name: d.support for d in dispersions}
    check = getattr(configured, "check", None)
    if check is not None:
        why = check(settings, supports)
        if why:
            fail("campaign", why)
    return Spec(text=text, source=source, designs=tuple(designs), dispersions=tuple(dispersions),
                scenario_name=name, scenario=configured, **settings)


def samples(duration: float, rate_hz: float) -> int:
    """A case's samples: ``round(duration / dt)``, as the engine counts them."""
    return int(round(duration / (1.0 / rate_hz)))


def check_cases_per_task(size) -> str:
    """Why ``size`` cannot be a task's number of cases ("" if it can)."""
    if isinstance(size, bool) or not isinstance(size, int):
        return f"must be a whole number, got {size!r}"
    if not 1 <= size <= MAX_CASES_PER_TASK:
        return f"must be in [1, {MAX_CASES_PER_TASK}] (memory per task), got {size}"
    return ""


def _typed(val, typ, fail):
    if typ is bool:
        if not isinstance(val, bool):
            fail(f"must be true or false, got {val!r}")
        return val
    if typ is int:
        if isinstance(val, bool) or not isinstance(val, int):
            fail(f"must be a whole number, got {val!r}")
        return val
    if typ is float:
        if isinstance(val, bool) or not isinstance(val, (int, float)):
            fail(f"must be a number, got {val!r}")
        return float(val)
    if not isinstance(val, str):
        fail(f"must be a string, got {val!r}")
    return val


def _number(a, key, fail):
    v = a[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        fail(f"{key}: must be a finite number, got {v!r}")
    return float(v)


def _dispersion(name, param, raw, fail) -> Dispersion:
    if "dist" not in raw:
        fail("dist: missing; one of " + ", ".join(DISTRIBUTIONS))
    dist = raw["dist"]
    if dist not in DISTRIBUTIONS:
        fail(f"dist: unknown distribution {dist!r}; known: {', '.join(DISTRIBUTIONS)}")
    required, optional = DISTRIBUTIONS[dist]
    for key in raw:
        if key != "dist" and key not in required + optional:
            fail(f"{key}: not an argument of {dist}; it takes {', '.join(required + optional)}")
    for key in required:
        if key not in raw:
            fail(f"{key}: missing, {dist} needs it")
    a: dict[str, Any] = {}
    if dist == "choice":
        vals = raw["values"]
        if not isinstance(vals, list) or not vals:
            fail(f"values: must be a non-empty list of numbers, got {vals!r}")
        a["values"] = [_number({"values": v}, "values", fail) for v in vals]
        support = (min(a["values"]), max(a["values"]))
    else:
        for key in raw:
            if key != "dist":
                a[key] = _number(raw, key, fail)
        nom = float(param.nominal)
        if dist == "fixed":
            support = (a["value"], a["value"])
        elif dist == "uniform":
            if ("rel" in a) == ("low" in a or "high" in a):
                fail("uniform: give low and high, or rel")
            if "rel" in a and a["rel"] < 0:
                fail(f"rel: must be >= 0, got {raw['rel']}")
            if "rel" not in a and not ("low" in a and "high" in a):
                fail("uniform: give both low and high")
            lo, hi = _uniform_bounds(a, nom)
            if not lo <= hi:
                fail(f"low: must be <= high, got {lo} > {hi}")
            support = (lo, hi)
        else:
            if ("std" in a) == ("rel_std" in a):
                fail("std: give std or rel_std (not both)")
            for key in ("std", "rel_std"):
                if key in a and a[key] < 0:
                    fail(f"{key}: must be >= 0, got {raw[key]}")
            if "low" in a and "high" in a and not a["low"] <= a["high"]:
                fail(f"low: must be <= high, got {a['low']} > {a['high']}")
            std = a.get("std", a.get("rel_std", 0.0) * abs(nom))
            mean = a.get("mean", nom)
            support = (a.get("low", -math.inf if std > 0 else mean), a.get("high", math.inf if std > 0 else mean))
    why = param.refuses(name.split(".", 1)[1], support[0])
    if why:
        fail(why)
    return Dispersion(name, dist, a, support, float(param.nominal))
