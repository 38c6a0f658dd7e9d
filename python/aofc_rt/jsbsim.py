"""Fly JSBSim aircraft: a :class:`aofc_rt.sim.Plant` around ``jsbsim.FGFDMExec`` and a design for it.

JSBSim (PyPI ``jsbsim``, the optional extra ``aofc_rt[jsbsim]``) is a flight dynamics model nobody
here wrote. :class:`Plant` trims an aircraft of the wheel at an airspeed and altitude and flies its
pitch axis: the controller's command u is the elevator deflection from trim [rad], which passes an
actuator (delay, first-order lag, rate and position limits) written here and reaches the surface
through the aircraft's own control-system input; the controller measures y = θ − θ_trim and
ȳ = [q]. :func:`identify` takes JSBSim's own linearisation of the trimmed aircraft
(``jsbsim.FGLinearization``) and checks it against the nonlinear FDM on a small doublet;
:func:`design` turns it, with the actuator, into a :class:`~aofc_rt.design.Design` through
:func:`aofc_rt.design.from_state_space` and :func:`aofc_rt.design.make`.
``Plant(aircraft, axes=("pitch", "roll", "yaw"))`` (an :class:`AxesPlant`) flies pitch, roll and
sideslip at once, one channel per surface; :func:`design` then gives one design per axis.

The adapter only: the comparison study on these aircraft (scenarios, tables, figures, ``python -m
aofc_rt.studies.jsbsim``) is :mod:`aofc_rt.studies.jsbsim`.
"""
from __future__ import annotations

import collections
import dataclasses
import inspect
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import scipy.signal

from . import design as _design
from . import sim

__all__ = ["Plant", "AxesPlant", "AXES", "Airframe", "AIRFRAMES", "AXIS_AIRFRAMES", "register", "unregister",
           "airframe", "from_xml", "AirframeError", "TrimError", "Model", "METHODS", "identify", "identify_axes",
           "input_3211", "design", "actuator", "AXIS_DEFAULTS", "axes_command", "coordinated_turn",
           "OMEGA_PER_ACTUATOR", "DEG", "doublet", "steps"]

DEG = math.pi / 180.0

#: The axes a :class:`Plant` can fly, each by one surface: pitch (elevator; y = θ, ȳ = [q]), roll
#: (aileron; y = φ, ȳ = [p]) and yaw (rudder; y = β, ȳ = [β']).
AXES = ("pitch", "roll", "yaw")
# Each axis's channel in the common JSBSim layout: the command, the trim input it is summed with, the
# surface position the aero tables read (the roll axis: the left aileron, which the c172p's rolling
# moment reads; the right one moves opposite through its own scale).
_AXIS_PROPS = {
    "pitch": ("fcs/elevator-cmd-norm", "fcs/pitch-trim-cmd-norm", "fcs/elevator-pos-rad"),
    "roll": ("fcs/aileron-cmd-norm", "fcs/roll-trim-cmd-norm", "fcs/left-aileron-pos-rad"),
    "yaw": ("fcs/rudder-cmd-norm", "fcs/yaw-trim-cmd-norm", "fcs/rudder-pos-rad"),
}
# What a positive command must not do to the surface (the axis's sign convention).
_NEGATIVE = {"pitch": "trailing edge up", "roll": "(the left aileron) trailing edge up",
             "yaw": "trailing edge right"}
# The measurements per axis: the (y, ȳ_1) properties, and their names.
_AXIS_OUTPUTS = {"pitch": ("attitude/theta-rad", "velocities/q-rad_sec"),
                 "roll": ("attitude/phi-rad", "velocities/p-rad_sec"),
                 "yaw": ("aero/beta-rad", "aero/betadot-rad_sec")}
_AXIS_NAMES = {"pitch": ("theta", "q"), "roll": ("phi", "p"), "yaw": ("beta", "betadot")}


@dataclasses.dataclass(frozen=True)
class Airframe:
    """How the pitch axis of one JSBSim aircraft is driven at its surface, and its actuator defaults.

    The plant writes ``cmd_prop`` so that the aircraft's pitch channel, a static map from
    ``cmd_prop + trim_prop`` (clipped to ``norm_range``) to ``pos_prop``, puts the surface where
    the actuator is: ``pos = k_pos * n`` for n >= 0, ``k_neg * n`` below [rad per unit].
    ``setup`` are properties set before the trim (the F-16: its FBW pitch law bypassed).
    ``drive`` is for a channel with a loop of the aircraft's own in it that ``setup`` cannot take out
    (the F-16's roll and yaw): ``drive(fdm, n)`` writes the inputs that make the channel's summed
    normalised input n in the next FDM step, so the surface flies the actuator as on an aircraft
    without the loop. None: ``cmd_prop = n`` with the trim input at 0.
    The actuator defaults (``tau`` [s], ``delay`` [s], ``rate`` [rad/s]) are choices stated in
    ``docs/jsbsim.md``; the position limits are the surface's travel.
    """

    k_pos: float
    k_neg: float
    norm_range: tuple[float, float] = (-1.0, 1.0)
    tau: float = 0.05
    delay: float = 0.02
    rate: float = 40 * DEG
    cmd_prop: str = "fcs/elevator-cmd-norm"
    trim_prop: str = "fcs/pitch-trim-cmd-norm"
    pos_prop: str = "fcs/elevator-pos-rad"
    setup: Mapping[str, float] = dataclasses.field(default_factory=dict)
    #: :func:`identify`'s default method and input (amplitude [deg], doublet width [s]).
    model: str = "linearisation"
    ident_deg: float = 1.0
    ident_width: float = 1.0
    drive: Callable[[Any, float], None] | None = None

    def position(self, n: float) -> float:
        """Surface position [rad] for the channel's summed normalised input n."""
        return n * (self.k_pos if n >= 0 else self.k_neg)

    def normalised(self, pos: float) -> float:
        """The summed normalised input that puts the surface at ``pos`` [rad] (inverse of :meth:`position`)."""
        return pos / (self.k_pos if pos >= 0 else self.k_neg)

    def slope(self, n: float) -> float:
        """d position / d n at n (the side of zero n is on)."""
        return self.k_pos if n >= 0 else self.k_neg

    def summed(self, fdm) -> float:
        """The channel's summed normalised input n that ``fdm`` holds now (with a ``drive``: from the surface)."""
        if self.drive is not None:
            return self.normalised(fdm[self.pos_prop])
        return fdm[self.cmd_prop] + fdm[self.trim_prop]

    def write(self, fdm, pos: float) -> None:
        """Write the inputs that put the surface at ``pos`` [rad] in ``fdm``'s next step."""
        if self.drive is not None:
            self.drive(fdm, self.normalised(pos))
        else:
            fdm[self.cmd_prop] = self.normalised(pos)


_GA = (23 * 0.01745, 28 * 0.01745)  # k_pos, k_neg: aerosurface_scale, gain 0.01745, range -28 … 23 deg
#: The aircraft whose pitch channel the plant knows how to drive at the surface.
AIRFRAMES: dict[str, Airframe] = {
    # An electromechanical autopilot servo on a cable-driven elevator.
    "c172p": Airframe(*_GA),
    "c182": Airframe(*_GA),
    # fcs/fbw-override = 1 takes the FBW pitch law out: the stick sum goes to the surface
    # (through a 0.3 s full-travel kinematic that our slower actuator never reaches).
    # Actuator of the F-16 model in Stevens & Lewis: 20.2 rad/s lag, 60 deg/s. Identified on ±0.5°, 0.5 s,
    # which keeps α within about 1° of trim: its aero tables break every 5° of α (docs/jsbsim.md).
    "f16": Airframe(k_pos=0.436, k_neg=0.436, norm_range=(-1.0, 0.44), tau=1 / 20.2, delay=0.01, rate=60 * DEG,
                    setup={"fcs/fbw-override": 1.0}, model="fit", ident_deg=0.5, ident_width=0.5),
    # A slow business jet: its "Elevator Control" aerosurface_scale maps ±1 to ±0.35 rad; the default
    # servo (the study's slow jet, docs/design-recipe.md).
    "global5000": Airframe(k_pos=0.35, k_neg=0.35),
}

def _f16_roll(fdm, n: float) -> None:
    # f16.xml: fcs/aileron-pos-rad = 0.375 clip(c + 3 (c - 0.31821 p)), its roll-rate PID, whatever
    # fcs/fbw-override says (its integrator is held at zero above 20 kt; kd = -0.00125 is left in).
    # p is what the flight-control system reads in the next step (the last step's auxiliary value).
    fdm["fcs/aileron-cmd-norm"] = (n + 3 * 0.31821 * fdm["velocities/p-aero-rad_sec"]) / 4


def _f16_yaw(fdm, n: float) -> None:
    # f16.xml: the yaw PID's P = 0.1055 (c + k(V_g) r + 0.25 n_y) is written to fcs/rudder-pos-norm,
    # where the 0.4 s rudder kinematic starts its next move from, towards clip(c + t + P). With
    # c = n / 0.1055 - k r - 0.25 n_y and t = -c both are n, so the rudder sits at n whatever the
    # kinematic's rate (kd = 5e-5 left in).
    k = float(np.interp(fdm["velocities/vg-fps"], (80.0, 100.0, 150.0), (0.0, 15.0, 100.0)))
    c = n / 0.1055 - k * fdm["velocities/r-aero-rad_sec"] - 0.25 * fdm["accelerations/n-pilot-y-norm"]
    fdm["fcs/rudder-cmd-norm"] = c
    fdm["fcs/yaw-trim-cmd-norm"] = -c


_F16_LAT: dict[str, Any] = dict(tau=1 / 20.2, delay=0.01, rate=60 * DEG, setup={"fcs/fbw-override": 1.0},
                                model="fit", ident_deg=0.5, ident_width=0.5)
#: Built-in roll and yaw channels, by (aircraft, axis): those :func:`from_xml` cannot read.
AXIS_AIRFRAMES: dict[tuple[str, str], Airframe] = {
    ("f16", "roll"): Airframe(k_pos=0.375, k_neg=0.375, cmd_prop="fcs/aileron-cmd-norm",
                              trim_prop="fcs/roll-trim-cmd-norm", pos_prop="fcs/aileron-pos-rad",
                              drive=_f16_roll, **_F16_LAT),
    ("f16", "yaw"): Airframe(k_pos=0.524, k_neg=0.524, cmd_prop="fcs/rudder-cmd-norm",
                             trim_prop="fcs/yaw-trim-cmd-norm", pos_prop="fcs/rudder-pos-rad",
                             drive=_f16_yaw, **_F16_LAT),
}


#: Airframes given by :func:`register`: looked up before :data:`AIRFRAMES` and the aircraft's XML.
_REGISTERED: dict[str, Airframe] = {}
#: The same for the roll and yaw axes, by (aircraft, axis).
_REGISTERED_AXES: dict[tuple[str, str], Airframe] = {}


class AirframeError(ValueError):
    """No pitch channel the plant can drive: what is missing, and how to add it (:func:`register`)."""


class TrimError(ValueError):
    """``do_simple_trim`` failed: the aircraft, the condition and JSBSim's reason (``reason``)."""

    def __init__(self, message: str, reason: str = ""):
        super().__init__(message)
        self.reason = reason


def _check_airframe(name: str, af: Airframe) -> None:
    """Refuse an airframe the plant cannot drive, naming the field."""
    if not isinstance(af, Airframe):
        raise TypeError(f"airframe: must be an aofc_rt.jsbsim.Airframe, got {type(af).__name__}")
    def num(v) -> float:
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan

    for field in ("k_pos", "k_neg"):
        val = getattr(af, field)
        if not (math.isfinite(num(val)) and val > 0):
            raise ValueError(f"{name}: Airframe.{field}: must be positive and finite [rad per unit of the channel "
                             f"input], got {val!r}")
    nr = tuple(af.norm_range) if isinstance(af.norm_range, (tuple, list)) else ()
    if not (len(nr) == 2 and all(math.isfinite(num(v)) for v in nr) and nr[0] < 0 < nr[1]):
        raise ValueError(f"{name}: Airframe.norm_range: must be (min, max), finite, min < 0 < max, "
                         f"got {af.norm_range!r}")
    for field in ("tau", "rate", "ident_deg", "ident_width"):
        val = getattr(af, field)
        if not (math.isfinite(num(val)) and val > 0):
            raise ValueError(f"{name}: Airframe.{field}: must be positive and finite, got {val!r}")
    if not (math.isfinite(num(af.delay)) and af.delay >= 0):
        raise ValueError(f"{name}: Airframe.delay: must be finite and >= 0, got {af.delay!r}")
    for field in ("cmd_prop", "trim_prop", "pos_prop"):
        val = getattr(af, field)
        if not (isinstance(val, str) and val.strip()):
            raise ValueError(f"{name}: Airframe.{field}: must be a JSBSim property name, got {val!r}")
    for prop, val in af.setup.items():
        if not (isinstance(prop, str) and prop.strip() and math.isfinite(num(val))):
            raise ValueError(f"{name}: Airframe.setup: must map property names to finite values, got {prop!r}: {val!r}")
    if af.drive is not None and not callable(af.drive):
        raise ValueError(f"{name}: Airframe.drive: must be None or a function (fdm, n), got {af.drive!r}")
    if af.model not in METHODS:
        raise ValueError(f"{name}: Airframe.model: must be one of {METHODS}, got {af.model!r}")


def register(name: str, airframe: Airframe, *, axis: str = "pitch") -> None:
    """Drive the pitch channel (or ``axis``'s, one of :data:`AXES`) of JSBSim aircraft ``name`` as
    ``airframe`` says.

    A registered airframe is looked up before :data:`AIRFRAMES` and the aircraft's own XML
    (:func:`from_xml`), so it adds an aircraft whose channel cannot be read, or overrides one;
    :func:`unregister` takes it back. ``airframe`` is checked (positive travel, a norm range about 0,
    a positive actuator); a bad field raises ``ValueError`` naming it.

    >>> register("myjet", Airframe(k_pos=0.30, k_neg=0.35))
    >>> airframe("myjet").k_neg
    0.35
    >>> unregister("myjet")

    For the roll or yaw axis, an airframe left with the pitch channel's properties gets the axis's
    (``fcs/aileron-cmd-norm``, ``fcs/roll-trim-cmd-norm``, ``fcs/left-aileron-pos-rad``; the rudder's).
    """
    if not (isinstance(name, str) and name.strip() and name == name.strip()):
        raise ValueError(f"name: must be a JSBSim aircraft name (its folder under aircraft/), got {name!r}")
    _check_axis(axis, "axis")
    _check_airframe(name, airframe)
    if axis == "pitch":
        _REGISTERED[name] = airframe
        return
    pitch = _AXIS_PROPS["pitch"]
    if (airframe.cmd_prop, airframe.trim_prop, airframe.pos_prop) == pitch:
        cmd, trim, pos = _AXIS_PROPS[axis]
        airframe = dataclasses.replace(airframe, cmd_prop=cmd, trim_prop=trim, pos_prop=pos)
    _REGISTERED_AXES[(name, axis)] = airframe


def _check_axis(axis, field: str) -> None:
    if not (isinstance(axis, str) and axis in AXES):
        raise ValueError(f"{field}: must be one of {AXES}, got {axis!r}")


def unregister(name: str, *, axis: str = "pitch") -> None:
    """Forget what :func:`register` gave for ``name`` and ``axis`` (nothing if nothing was)."""
    if axis == "pitch":
        _REGISTERED.pop(name, None)
    else:
        _REGISTERED_AXES.pop((name, axis), None)


def airframe(name: str, *, root: str | None = None, axis: str = "pitch") -> Airframe:
    """The airframe :class:`Plant` drives for ``name`` (and ``axis``): registered, else
    :data:`AIRFRAMES` (pitch) or :data:`AXIS_AIRFRAMES` (roll, yaw), else the XML."""
    _check_axis(axis, "axis")
    return _lookup(name, root, axis)[0]


def _lookup(name: str, root: str | None = None, axis: str = "pitch") -> tuple[Airframe, str]:
    """(airframe, where it came from: ``"registered"``, ``"AIRFRAMES"``, ``"AXIS_AIRFRAMES"`` or the XML
    file read)."""
    if axis != "pitch":
        if (name, axis) in _REGISTERED_AXES:
            return _REGISTERED_AXES[(name, axis)], "registered"
        if (name, axis) in AXIS_AIRFRAMES:
            return AXIS_AIRFRAMES[(name, axis)], "AXIS_AIRFRAMES"
        return _from_xml(name, root, axis)
    if name in _REGISTERED:
        return _REGISTERED[name], "registered"
    if name in AIRFRAMES:
        return AIRFRAMES[name], "AIRFRAMES"
    return _from_xml(name, root)


def from_xml(name: str, *, root: str | None = None) -> Airframe:
    """The pitch channel of aircraft ``name``, read from its flight-control XML.

    ``root`` is JSBSim's data folder (the wheel's when None): the aircraft is
    ``root/aircraft/NAME/NAME.xml``, with the ``<system>``, ``<autopilot>`` and ``<flight_control>``
    files it names (searched in ``aircraft/NAME/Systems``, ``aircraft/NAME`` and ``root/systems``,
    as JSBSim does). The channel it can read is the common one: one ``aerosurface_scale`` writing
    ``fcs/elevator-pos-rad`` from a ``summer`` of ``fcs/elevator-cmd-norm`` and
    ``fcs/pitch-trim-cmd-norm`` (and an autopilot's ``ap/...`` input, zero while it is off), clipped to
    ``norm_range``. The travel is the scale's: ``k_pos = gain · range.max / domain.max`` for a
    positive input, ``k_neg = gain · range.min / domain.min`` below; the sign is that of the gain
    and of the input (``-prop`` negates), and must put a positive command at a positive
    (trailing-edge-down) surface. Anything else raises :class:`AirframeError` naming what is missing
    and how to :func:`register` the aircraft by hand. The actuator defaults are :class:`Airframe`'s.

    >>> af = from_xml("c310")
    >>> round(af.k_pos / DEG, 2), round(af.k_neg / DEG, 2)    # the c310's elevator: +4° … −14°
    (4.0, 14.0)
    """
    return _from_xml(name, root)[0]


def _how_to_register(name: str, axis: str = "pitch") -> str:
    if axis == "pitch":
        return (f"register it: aofc_rt.jsbsim.register({name!r}, Airframe(k_pos=..., k_neg=...)) with the surface's "
                "travel [rad per unit of fcs/elevator-cmd-norm] (docs/jsbsim.md, 'Your aircraft')")
    return (f"register it: aofc_rt.jsbsim.register({name!r}, Airframe(k_pos=..., k_neg=...), axis={axis!r}) with "
            f"the surface's travel [rad per unit of {_AXIS_PROPS[axis][0]}] (docs/jsbsim.md, 'Three axes')")


def _prop(text: str | None) -> str:
    return (text or "").strip()


def _comp_props(el) -> set[str]:
    """The properties a flight-control component writes: ``fcs/NAME`` (or NAME with a '/') and its outputs."""
    import re
    props = {_prop(o.text) for o in el.findall("output")}
    nm = el.get("name", "").strip()
    if nm:
        props.add(nm if "/" in nm else "fcs/" + re.sub(r"[^a-z0-9_./-]", "", nm.lower().replace(" ", "-")))
    return props


def _from_xml(name: str, root: str | None, axis: str = "pitch") -> tuple[Airframe, str]:
    import os
    import xml.etree.ElementTree as ET
    if root is None:
        root = _root_dir(_jsbsim())
    if not (isinstance(name, str) and name and "/" not in name and name not in (".", "..")):
        raise AirframeError(f"aircraft: must be the name of a folder under {os.path.join(root, 'aircraft')}, "
                            f"got {name!r}")
    ac_dir = os.path.join(root, "aircraft", name)
    main = os.path.join(ac_dir, name + ".xml")
    if not os.path.isfile(main):
        raise AirframeError(f"aircraft: no JSBSim aircraft {name!r} (no {main}); the aircraft shipped are the "
                            f"folders of {os.path.join(root, 'aircraft')}")
    reg = _how_to_register(name, axis)
    cmd, trim, pos = _AXIS_PROPS[axis]

    def parse(path):
        try:
            return ET.parse(path).getroot()
        except (ET.ParseError, OSError) as exc:
            raise AirframeError(f"{name}: cannot read {path} ({exc}); {reg}") from None

    def find(file):
        file = file if file.endswith(".xml") else file + ".xml"
        for d in (os.path.join(ac_dir, "Systems"), ac_dir, os.path.join(root, "systems")):
            if os.path.isfile(os.path.join(d, file)):
                return os.path.join(d, file)
        raise AirframeError(f"{name}: {main} names the system file {file!r}, found in neither "
                            f"aircraft/{name}/Systems, aircraft/{name} nor systems/; {reg}")

    top = parse(main)
    read = [main]
    writers: list[tuple[Any, str]] = []      # (component, file) writing pos
    comps: dict[str, tuple[Any, str]] = {}   # property -> (component, file)
    for sec in top:
        if sec.tag not in ("flight_control", "autopilot", "system"):
            continue
        if sec.get("file"):
            path = find(sec.get("file"))
            read.append(path)
            body = parse(path)
        else:
            path, body = main, sec
        for ch in body.iter("channel"):
            for comp in ch:
                if not isinstance(comp.tag, str) or comp.tag in ("sensor",):
                    continue
                props = _comp_props(comp)
                for p in props:
                    comps[p] = (comp, path)
                if pos in props:
                    writers.append((comp, path))
    rel = ", ".join(os.path.relpath(p, root) for p in read)
    if not writers:
        raise AirframeError(f"{name}: no flight-control component writes {pos} in {rel}; {reg}")
    if len(writers) > 1:
        raise AirframeError(f"{name}: {len(writers)} components write {pos} ("
                            + ", ".join(f"{c.tag} {c.get('name')!r}" for c, _ in writers) + f"); {reg}")
    comp, path = writers[0]
    where = f"{comp.tag} {comp.get('name')!r} in {os.path.relpath(path, root)}"
    if comp.tag != "aerosurface_scale":
        raise AirframeError(f"{name}: {pos} is written by the {where}, not by an aerosurface_scale of the "
                            f"{axis} command (a static map the plant can invert); {reg}")

    def num(el, tag, sub, default):
        node = el.find(f"{tag}/{sub}") if sub else el.find(tag)
        if node is None:
            return default
        try:
            return float(_prop(node.text))
        except ValueError:
            raise AirframeError(f"{name}: <{tag}>{'/' + sub if sub else ''} of the {where} is not a number "
                                f"({node.text!r}); {reg}") from None

    inputs = [_prop(i.text) for i in comp.findall("input")]
    if len(inputs) != 1:
        raise AirframeError(f"{name}: the {where} has {len(inputs)} inputs, expected one; {reg}")
    src, sgn = (inputs[0][1:], -1.0) if inputs[0].startswith("-") else (inputs[0], 1.0)
    gain = num(comp, "gain", None, 1.0)
    in_lo, in_hi = num(comp, "domain", "min", -1.0), num(comp, "domain", "max", 1.0)
    out_lo, out_hi = num(comp, "range", "min", -1.0), num(comp, "range", "max", 1.0)
    zc = comp.find("zero_centered")
    if zc is not None and _prop(zc.text).lower() in ("0", "false"):
        raise AirframeError(f"{name}: the {where} is not zero-centered; {reg}")
    if not (in_lo < 0 < in_hi and out_lo < 0 < out_hi):
        raise AirframeError(f"{name}: the {where} maps domain [{in_lo:g}, {in_hi:g}] to range [{out_lo:g}, "
                            f"{out_hi:g}]: both must straddle 0; {reg}")
    # aerosurface_scale, zero-centered: out = gain · x · range.max / domain.max for x > 0, range.min / domain.min below.
    up, down = gain * (out_hi / in_hi), gain * (out_lo / in_lo)
    k_pos, k_neg = (up, down) if sgn > 0 else (-down, -up)
    if not (k_pos > 0 and k_neg > 0):
        raise AirframeError(f"{name}: the {where} is reversed (gain {gain:g}, input {inputs[0]}): a positive "
                            f"{cmd} would move the surface {_NEGATIVE[axis]}; {reg}")
    if src == cmd:
        norm_range = (in_lo, in_hi)
    else:
        if src not in comps:
            raise AirframeError(f"{name}: the input {src} of the {where} is written by no component in {rel}; {reg}")
        summer, spath = comps[src]
        swhere = f"{summer.tag} {summer.get('name')!r} in {os.path.relpath(spath, root)}"
        if summer.tag != "summer":
            raise AirframeError(f"{name}: the input {src} of the {where} comes from the {swhere}, not a summer of "
                                f"{cmd} and {trim}; {reg}")
        s_in = [_prop(i.text) for i in summer.findall("input")]
        if cmd not in s_in:
            raise AirframeError(f"{name}: the {swhere} (the input of the {where}) does not sum {cmd}; {reg}")
        others = [i for i in s_in if i not in (cmd, trim) and not i.startswith("ap/")]
        if others or summer.find("bias") is not None or summer.find("gain") is not None:
            raise AirframeError(f"{name}: the {swhere} also sums {', '.join(others) or 'a bias or gain'}: not a "
                                f"static map of {cmd}; {reg}")
        if trim not in s_in:
            raise AirframeError(f"{name}: the {swhere} does not sum {trim}; {reg}")
        lo, hi = num(summer, "clipto", "min", in_lo), num(summer, "clipto", "max", in_hi)
        norm_range = (max(lo, in_lo), min(hi, in_hi))
        if not norm_range[0] < 0 < norm_range[1]:
            raise AirframeError(f"{name}: the {swhere} clips to [{lo:g}, {hi:g}], which does not straddle 0; {reg}")
    if axis == "pitch" and norm_range == (-1.0, 1.0):
        return Airframe(k_pos=k_pos, k_neg=k_neg), os.path.relpath(path, root)
    if axis == "pitch":
        return Airframe(k_pos=k_pos, k_neg=k_neg, norm_range=norm_range), os.path.relpath(path, root)
    return Airframe(k_pos=k_pos, k_neg=k_neg, norm_range=norm_range, cmd_prop=cmd, trim_prop=trim,
                    pos_prop=pos), os.path.relpath(path, root)


def _jsbsim():
    try:
        import jsbsim
    except ImportError as exc:  # the optional extra
        raise ImportError("aofc_rt.jsbsim needs JSBSim: pip install 'aofc_rt[jsbsim]'") from exc
    return jsbsim


def _root_dir(jsb) -> str:
    """The wheel's data folder (aircraft/, engine/, systems/).

    ``get_default_root_dir`` searches only the interpreter's own site folders, so it fails when the
    package is reached through a ``.pth`` or ``PYTHONPATH``; the wheel keeps the data beside its module.
    """
    try:
        return jsb.get_default_root_dir()
    except OSError:
        import os
        return os.path.dirname(jsb.__file__)


def _trim_reason(exc: Exception) -> str:
    """JSBSim's reason for a failed trim: its last "... trimmable" message, else the exception's text."""
    text = "".join(getattr(_silence, "messages", ()))
    lines = [ln.strip() for ln in text.splitlines() if "trimmable" in ln or "Trim Failed" in ln]
    reason = next((ln for ln in reversed(lines) if "trimmable" in ln), None) or str(exc) or "Trim Failed"
    return reason.removeprefix("Sorry, ").strip()


def _silence(jsb) -> None:
    """JSBSim writes its banner and trim diagnostics to stdout; the trim's outcome is ours to report.

    The messages are kept (the last few hundred, in ``_silence.messages``): a failed trim's reason is among them.
    """
    if getattr(_silence, "done", False):
        return

    class _Quiet(jsb.FGLogger):
        def set_level(self, level):
            pass

        def file_location(self, filename, line):
            pass

        def message(self, message):
            _silence.messages.append(message)  # type: ignore[attr-defined]  # the trim's reasons

        def format(self, format):
            pass

        def flush(self):
            pass

    try:
        jsb.set_logger(_Quiet())
    except (AttributeError, TypeError):
        pass
    _silence.done = True  # type: ignore[attr-defined]  # once per process


_silence.messages = collections.deque(maxlen=400)  # type: ignore[attr-defined]


class Plant:
    """A JSBSim aircraft trimmed in level flight, flown in pitch: an :class:`aofc_rt.sim.Plant`.

    Parameters
    ----------
    aircraft : str
        An aircraft of the JSBSim wheel: its pitch channel is the one :func:`register` gave, else
        :data:`AIRFRAMES`'s, else read from its XML (:func:`from_xml`; ``airframe_source`` says which).
        One the plant cannot drive raises :class:`AirframeError`, naming what is missing.
    rate_hz : float
        The controller's rate; ``dt = 1 / rate_hz``.
    airspeed_kt, altitude_ft : float
        The trim condition (calibrated airspeed, altitude above sea level), level flight. A failed
        trim raises :class:`TrimError` with the condition and JSBSim's reason.
    fdm_rate_hz : float
        The FDM's rate, rounded to a whole number ``substeps`` of FDM steps per controller sample.
    tau, delay, rate : float, optional
        Actuator lag [s], transport delay [s] (whole FDM steps) and rate limit [rad/s]; the
        airframe's defaults when None.
    pos_min, pos_max : float, optional
        Absolute surface limits [rad]; the surface's travel when None.
    effectiveness : float
        The airframe sees trim + effectiveness × (actuator − trim): a surface that lost authority.
    cg_shift_in : float
        The c.g. moved aft [in] (forward if negative) before the trim, by moving the heaviest point
        mass (JSBSim's structural x points aft).
    delay_factor : float
        Multiplies the actuator delay.
    axes : sequence of str, optional
        Some of :data:`AXES`, ``("pitch", "roll", "yaw")`` say: the plant flies those axes at once
        and is an :class:`AxesPlant` (N channels). None: the pitch channel alone, as described here.

    Notes
    -----
    u is the surface deflection from trim [rad]; y = θ − θ_trim [rad], ȳ = [q] [rad/s], taken at
    the end of each sample from the FDM, which steps ``substeps`` times per sample. A non-finite
    state of the FDM reaches the controller as it is (the controller rejects it as a bad sample).
    ``delta`` is the actuator position (deflection from trim, before ``effectiveness``). There is
    no ``inversion_error``: JSBSim gives q̇ but not q̈, and Δ needs θ''' (r = 3).

    Examples
    --------
    >>> p = Plant("c172p", rate_hz=100.0)                    # trimmed at 100 kt, 5000 ft
    >>> p.dt, p.y, p.output_names
    (0.01, (0.0, [0.0]), ('theta', 'q'))
    >>> y, ybar = p.step(0.0)                                # the trim elevator holds the trim
    >>> abs(y) < 1e-6, abs(ybar[0]) < 1e-6
    (True, True)
    >>> y, ybar = p.step(-2 * DEG)                           # trailing edge up: nose up
    >>> p.step(-2 * DEG)[1][0] > 0.0
    True
    """

    output_names = ("theta", "q")

    def __new__(cls, *args, axes: Sequence[str] | None = None, **kwargs):
        # Plant(aircraft, axes=(...)) is the N-channel plant; without axes, the pitch channel as ever.
        return super().__new__(AxesPlant if cls is Plant and axes is not None else cls)

    def __init__(self, aircraft: str = "c172p", *, rate_hz: float = 100.0, airspeed_kt: float = 100.0,
                 altitude_ft: float = 5000.0, fdm_rate_hz: float = 500.0, tau: float | None = None,
                 delay: float | None = None, rate: float | None = None, pos_min: float | None = None,
                 pos_max: float | None = None, effectiveness: float = 1.0, cg_shift_in: float = 0.0,
                 delay_factor: float = 1.0, axes: Any = None):
        af, self.airframe_source = _lookup(aircraft)
        tau = af.tau if tau is None else tau
        delay = af.delay if delay is None else delay
        rate = af.rate if rate is None else rate
        for name, val in (("rate_hz", rate_hz), ("fdm_rate_hz", fdm_rate_hz), ("airspeed_kt", airspeed_kt),
                          ("tau", tau), ("rate", rate), ("effectiveness", effectiveness),
                          ("delay_factor", delay_factor)):
            if not (math.isfinite(val) and val > 0):
                raise ValueError(f"{name}: must be positive and finite, got {val}")
        for name, val in (("altitude_ft", altitude_ft), ("delay", delay), ("cg_shift_in", cg_shift_in)):
            if not math.isfinite(val) or (name == "delay" and val < 0):
                raise ValueError(f"{name}: must be finite{' and >= 0' if name == 'delay' else ''}, got {val}")
        self.aircraft, self.airframe = aircraft, af
        self._args = dict(aircraft=aircraft, rate_hz=rate_hz, airspeed_kt=airspeed_kt, altitude_ft=altitude_ft,
                          fdm_rate_hz=fdm_rate_hz, tau=tau, delay=delay, rate=rate, pos_min=pos_min,
                          pos_max=pos_max)
        self.dt = 1.0 / rate_hz
        self.substeps = max(1, int(round(fdm_rate_hz / rate_hz)))
        self.h = self.dt / self.substeps
        self.airspeed_kt, self.altitude_ft = float(airspeed_kt), float(altitude_ft)
        self.tau, self.rate = float(tau), float(rate)
        self.effectiveness, self.cg_shift_in, self.delay_factor = float(effectiveness), float(cg_shift_in), \
            float(delay_factor)
        self.n_delay = int(round(delay * delay_factor / self.h))
        self.delay = self.n_delay * self.h
        #: The delay without ``delay_factor`` [s], whole FDM steps: what a design is told.
        self.nominal_delay = int(round(delay / self.h)) * self.h
        self._alpha = -math.expm1(-self.h / self.tau)
        self.fdm = self._trimmed_fdm(af.setup)
        f = self.fdm
        self.theta_trim = f["attitude/theta-rad"]
        self.trim_norm = af.summed(f)
        self.delta_trim = af.position(self.trim_norm)
        lo = af.position(af.norm_range[0]) if pos_min is None else float(pos_min)
        hi = af.position(af.norm_range[1]) if pos_max is None else float(pos_max)
        if not (af.position(af.norm_range[0]) <= lo < self.delta_trim < hi <= af.position(af.norm_range[1])):
            raise ValueError(f"pos_min, pos_max: must bracket the trim deflection {self.delta_trim:.4g} rad within "
                             f"the surface's travel, got {lo:.4g}, {hi:.4g}")
        #: Position limits of the deflection from trim [rad] (u's units).
        self.pos_limits = (lo - self.delta_trim, hi - self.delta_trim)
        #: The surface's symmetric margin about trim: the design's actuator position limit.
        self.pos_limit = min(-self.pos_limits[0], self.pos_limits[1])
        f[af.trim_prop] = 0.0  # the plant writes the whole channel input from here on
        self.delta = 0.0
        self._queue = collections.deque([0.0] * self.n_delay)
        self.t = 0.0
        self._write(0.0)

    def _trimmed_fdm(self, setup: Mapping[str, float]):
        jsb = _jsbsim()
        _silence(jsb)
        f = jsb.FGFDMExec(_root_dir(jsb))
        f.set_debug_level(0)
        f.disable_output()
        try:
            loaded = f.load_model(self.aircraft)
        except jsb.BaseError as exc:   # e.g. a property its systems read that nothing defines
            raise ValueError(f"aircraft: JSBSim could not load {self.aircraft!r}: {str(exc).strip()}") from None
        if not loaded:
            raise ValueError(f"aircraft: JSBSim could not load {self.aircraft!r}")
        f.set_dt(self.h)
        for prop, val in setup.items():
            f[prop] = val
        if self.cg_shift_in:
            # Move the heaviest point mass: the c.g. moves by its weight share of the shift.
            pm, n = f.get_property_manager(), 0
            while n < 256 and pm.hasNode(f"inertia/pointmass-weight-lbs[{n}]"):
                n += 1
            weights = [f[f"inertia/pointmass-weight-lbs[{i}]"] for i in range(n)]
            if not weights or max(weights) <= 0:
                raise ValueError(f"cg_shift_in: {self.aircraft} has no point mass to move")
            i = int(np.argmax(weights))
            f.run_ic()
            total = f["inertia/weight-lbs"]
            key = f"inertia/pointmass-location-X-inches[{i}]"
            f[key] = f[key] + self.cg_shift_in * total / weights[i]
        f["ic/h-sl-ft"] = self.altitude_ft
        f["ic/vc-kts"] = self.airspeed_kt
        f["ic/gamma-deg"] = 0.0
        f["ic/psi-true-deg"] = 0.0
        try:
            f.run_ic()
        except jsb.BaseError as exc:   # e.g. a property its systems read that nothing defines
            raise ValueError(f"aircraft: JSBSim could not initialise {self.aircraft!r}: {str(exc).strip()}") from None
        f["propulsion/set-running"] = -1
        _silence.messages.clear()  # type: ignore[attr-defined]
        try:
            f["simulation/do_simple_trim"] = 1
        except jsb.TrimFailureError as exc:
            reason = _trim_reason(exc)
            raise TrimError(f"airspeed_kt, altitude_ft: {self.aircraft} cannot be trimmed in level flight at "
                            f"{self.airspeed_kt:g} kt, {self.altitude_ft:g} ft: JSBSim says {reason!r}. "
                            "Try another airspeed or altitude (docs/jsbsim.md, 'The shipped aircraft', gives "
                            "the conditions measured to trim)", reason) from None
        if not all(math.isfinite(f[p]) for p in ("attitude/theta-rad", "velocities/q-rad_sec")):
            raise ValueError(f"airspeed_kt, altitude_ft: the trim of {self.aircraft} is not finite")
        return f

    def nominal(self) -> Plant:
        """A fresh plant of the same aircraft, condition and actuator, without the degradations."""
        return Plant(**self._args)  # type: ignore[arg-type]  # the arguments this plant was made with

    @property
    def y(self) -> tuple[float, list[float]]:
        """(θ − θ_trim, [q]) now."""
        f = self.fdm
        return f["attitude/theta-rad"] - self.theta_trim, [f["velocities/q-rad_sec"]]

    def _write(self, delta: float) -> None:
        af = self.airframe
        af.write(self.fdm, self.delta_trim + self.effectiveness * delta)

    def step(self, u: float) -> tuple[float, list[float]]:
        """Hold the command u (deflection from trim [rad]) over dt; (θ − θ_trim, [q]) at the end."""
        u = float(u)
        if not math.isfinite(u):
            raise ValueError(f"u: must be finite, got {u}")
        lo, hi = self.pos_limits
        rate_h, alpha, d = self.rate * self.h, self._alpha, self.delta
        for _ in range(self.substeps):
            if self.n_delay:
                self._queue.append(u)
                dc = self._queue.popleft()
            else:
                dc = u
            d = sim.actuator_substep(d, dc, alpha, rate_h, lo, hi)
            self._write(d)
            self.fdm.run()
        self.delta = d
        self.t += self.dt
        return self.y

    def surface(self) -> float:
        """The surface position the FDM flies now, from trim [rad] (``pos_prop`` − trim)."""
        return self.fdm[self.airframe.pos_prop] - self.delta_trim


@dataclasses.dataclass
class _Surface:
    """One axis of an :class:`AxesPlant`: its channel, actuator and trim (the plant fills these)."""

    axis: str
    airframe: Airframe
    source: str
    tau: float
    rate: float
    n_delay: int
    delay: float
    nominal_delay: float
    alpha: float
    effectiveness: float
    trim_norm: float = 0.0
    delta_trim: float = 0.0
    y_trim: float = 0.0
    pos_limits: tuple[float, float] = (0.0, 0.0)
    pos_limit: float = 0.0
    delta: float = 0.0
    queue: collections.deque = dataclasses.field(default_factory=collections.deque)


def _per_axis(value, axes: Sequence[str], field: str, default: Callable[[str], float | None]) -> list:
    """``value`` for each axis: one value for all, or a mapping axis -> value (the others: ``default``)."""
    if isinstance(value, Mapping):
        for k in value:
            if k not in axes:
                raise ValueError(f"{field}[{k!r}]: not one of the plant's axes {tuple(axes)}")
        return [value[a] if a in value and value[a] is not None else default(a) for a in axes]
    return [default(a) if value is None else value for a in axes]


class AxesPlant(Plant):
    """A JSBSim aircraft trimmed in level flight, flown in several axes at once: what
    ``Plant(aircraft, axes=(...))`` gives, a plant of N channels for :func:`aofc_rt.sim.run` with a
    sequence of designs (:func:`aofc_rt.sim.run_channels`).

    ``axes``: some of :data:`AXES` in the order of the channels, each once. Channel i drives its
    axis's surface (pitch: the elevator; roll: the left aileron's deflection, the right one following
    through the aircraft's own scale; yaw: the rudder) through its own actuator, as :class:`Plant`
    drives the elevator, and measures, relative to trim, pitch θ with ȳ = [q], bank φ with ȳ = [p],
    sideslip β with ȳ = [β'] (JSBSim's ``aero/betadot-rad_sec``; a flight computer forms it from the IMU as
    a_y / V + p sin α − r cos α + g cos θ sin φ / V). β' rather than the yaw rate r: the recipe's ȳ are
    derivatives of y, and r is far from β' in a turn (β' = 0 while r = g tan φ / V).
    u[i] is channel i's deflection from trim [rad]. The trim is JSBSim's ``do_simple_trim``, which also
    trims the aileron and rudder (against the propeller's torque on a single-engine aircraft).

    ``tau``, ``delay``, ``rate``, ``pos_min``, ``pos_max``, ``effectiveness``: one value for every
    surface, or a mapping axis -> value (the others keep their default), so ``effectiveness={"roll": 0.6}``
    is 40 % less aileron. The other parameters are :class:`Plant`'s. ``y`` is ``([y_i], [[ȳ_i]])``,
    :meth:`step` takes N commands, ``delta`` and :meth:`surface` give N positions, and ``surfaces``
    holds each axis's channel, actuator and trim.

    Examples
    --------
    >>> p = Plant("c172p", axes=("pitch", "roll", "yaw"))
    >>> p.output_names
    (('theta', 'q'), ('phi', 'p'), ('beta', 'betadot'))
    >>> y, ybar = p.step([0.0, 0.0, 0.0])                # the trim holds the trim
    >>> max(abs(v) for v in y) < 1e-5
    True
    """

    def __init__(self, aircraft: str = "c172p", *, axes: Sequence[str] = AXES, rate_hz: float = 100.0,
                 airspeed_kt: float = 100.0, altitude_ft: float = 5000.0, fdm_rate_hz: float = 500.0,
                 tau=None, delay=None, rate=None, pos_min=None, pos_max=None, effectiveness=1.0,
                 cg_shift_in: float = 0.0, delay_factor: float = 1.0):
        if isinstance(axes, str) or not isinstance(axes, Sequence) or not axes:
            raise ValueError(f"axes: must be a sequence of some of {AXES}, got {axes!r}")
        axes = tuple(axes)
        for i, a in enumerate(axes):
            _check_axis(a, f"axes[{i}]")
            if a in axes[:i]:
                raise ValueError(f"axes[{i}]: {a!r} appears twice")
        found = []
        for i, a in enumerate(axes):
            try:
                found.append(_lookup(aircraft, None, a))
            except AirframeError as exc:
                raise AirframeError(f"axes[{i}] ({a}): {exc}") from None
        afs = [af for af, _ in found]
        taus = _per_axis(tau, axes, "tau", lambda a: afs[axes.index(a)].tau)
        delays = _per_axis(delay, axes, "delay", lambda a: afs[axes.index(a)].delay)
        rates = _per_axis(rate, axes, "rate", lambda a: afs[axes.index(a)].rate)
        mins = _per_axis(pos_min, axes, "pos_min", lambda a: None)
        maxs = _per_axis(pos_max, axes, "pos_max", lambda a: None)
        effs = _per_axis(effectiveness, axes, "effectiveness", lambda a: 1.0)
        for name, val in (("rate_hz", rate_hz), ("fdm_rate_hz", fdm_rate_hz), ("airspeed_kt", airspeed_kt),
                          ("delay_factor", delay_factor)):
            if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
                raise ValueError(f"{name}: must be positive and finite, got {val!r}")
        for name, val in (("altitude_ft", altitude_ft), ("cg_shift_in", cg_shift_in)):
            if not (isinstance(val, (int, float)) and math.isfinite(val)):
                raise ValueError(f"{name}: must be finite, got {val!r}")
        for i, a in enumerate(axes):
            for name, vals in (("tau", taus), ("rate", rates), ("effectiveness", effs)):
                v = vals[i]
                if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                    raise ValueError(f"{name} ({a}): must be positive and finite, got {v!r}")
            if not (isinstance(delays[i], (int, float)) and math.isfinite(delays[i]) and delays[i] >= 0):
                raise ValueError(f"delay ({a}): must be finite and >= 0, got {delays[i]!r}")
        self.aircraft, self.axes = aircraft, axes
        self._args = dict(aircraft=aircraft, axes=axes, rate_hz=rate_hz, airspeed_kt=airspeed_kt,
                          altitude_ft=altitude_ft, fdm_rate_hz=fdm_rate_hz, tau=dict(zip(axes, taus)),
                          delay=dict(zip(axes, delays)), rate=dict(zip(axes, rates)),
                          pos_min=dict(zip(axes, mins)), pos_max=dict(zip(axes, maxs)))
        self.dt = 1.0 / rate_hz
        self.substeps = max(1, int(round(fdm_rate_hz / rate_hz)))
        self.h = self.dt / self.substeps
        self.airspeed_kt, self.altitude_ft = float(airspeed_kt), float(altitude_ft)
        self.cg_shift_in, self.delay_factor = float(cg_shift_in), float(delay_factor)
        self.output_names = tuple(_AXIS_NAMES[a] for a in axes)  # type: ignore[assignment]  # one pair per axis
        self.surfaces = [
            _Surface(axis=a, airframe=af, source=src, tau=float(taus[i]), rate=float(rates[i]),
                     n_delay=int(round(delays[i] * delay_factor / self.h)),
                     delay=int(round(delays[i] * delay_factor / self.h)) * self.h,
                     nominal_delay=int(round(delays[i] / self.h)) * self.h,
                     alpha=-math.expm1(-self.h / float(taus[i])), effectiveness=float(effs[i]))
            for i, (a, (af, src)) in enumerate(zip(axes, found))]
        setup: dict[str, float] = {}
        for af in afs:
            setup.update(af.setup)
        self.fdm = f = self._trimmed_fdm(setup)
        for i, s in enumerate(self.surfaces):
            af = s.airframe
            s.y_trim = f[_AXIS_OUTPUTS[s.axis][0]]
            s.trim_norm = af.summed(f)
            s.delta_trim = af.position(s.trim_norm)
            travel = (af.position(af.norm_range[0]), af.position(af.norm_range[1]))
            lo = travel[0] if mins[i] is None else float(mins[i])
            hi = travel[1] if maxs[i] is None else float(maxs[i])
            if not (travel[0] <= lo < s.delta_trim < hi <= travel[1]):
                raise ValueError(f"pos_min, pos_max ({s.axis}): must bracket the trim deflection {s.delta_trim:.4g} "
                                 f"rad within the surface's travel, got {lo:.4g}, {hi:.4g}")
            s.pos_limits = (lo - s.delta_trim, hi - s.delta_trim)
            s.pos_limit = min(-s.pos_limits[0], s.pos_limits[1])
            f[af.trim_prop] = 0.0  # the plant writes the whole channel input from here on
            s.queue = collections.deque([0.0] * s.n_delay)
        #: The pitch attitude at trim (every axis's y is relative to its trim value).
        self.theta_trim = f["attitude/theta-rad"]
        self.t = 0.0
        for s in self.surfaces:
            self._write_axis(s, 0.0)

    def nominal(self) -> AxesPlant:
        """A fresh plant of the same aircraft, axes, condition and actuators, without the degradations."""
        return AxesPlant(**self._args)  # type: ignore[arg-type]  # the arguments this plant was made with

    @property
    def n(self) -> int:
        """The number of channels (axes)."""
        return len(self.axes)

    @property
    def y(self) -> tuple[list[float], list[list[float]]]:  # type: ignore[override]  # N channels
        """([y_i − y_i,trim], [[ȳ_i]]) now, in the order of ``axes``."""
        f = self.fdm
        ys, ybars = [], []
        for s in self.surfaces:
            y_prop, ybar_prop = _AXIS_OUTPUTS[s.axis]
            ys.append(f[y_prop] - s.y_trim)
            ybars.append([f[ybar_prop]])
        return ys, ybars

    def _write_axis(self, s: _Surface, delta: float) -> None:
        af = s.airframe
        af.write(self.fdm, s.delta_trim + s.effectiveness * delta)

    def step(self, u) -> tuple[list[float], list[list[float]]]:  # type: ignore[override]  # N channels
        """Hold the commands u[i] (channel i's deflection from trim [rad]) over dt; ``y`` at the end."""
        try:
            u = [float(v) for v in u]
        except TypeError:
            raise ValueError(f"u: must be {self.n} numbers, one per axis {self.axes}, got {u!r}") from None
        if len(u) != self.n:
            raise ValueError(f"u: must have one command per axis {self.axes}, got {len(u)}")
        for i, v in enumerate(u):
            if not math.isfinite(v):
                raise ValueError(f"u[{i}] ({self.axes[i]}): must be finite, got {v}")
        for _ in range(self.substeps):
            for s, ui in zip(self.surfaces, u):
                if s.n_delay:
                    s.queue.append(ui)
                    dc = s.queue.popleft()
                else:
                    dc = ui
                lo, hi = s.pos_limits
                s.delta = sim.actuator_substep(s.delta, dc, s.alpha, s.rate * self.h, lo, hi)
                self._write_axis(s, s.delta)
            self.fdm.run()
        self.t += self.dt
        return self.y

    @property
    def delta(self) -> list[float]:  # type: ignore[override]  # N channels
        """Each channel's actuator position (deflection from trim, before ``effectiveness``) [rad]."""
        return [s.delta for s in self.surfaces]

    def surface(self) -> list[float]:  # type: ignore[override]  # N channels
        """Each surface position the FDM flies now, from trim [rad]."""
        return [self.fdm[s.airframe.pos_prop] - s.delta_trim for s in self.surfaces]



def _own_signature(cls) -> inspect.Signature:
    params = list(inspect.signature(cls.__init__).parameters.values())[1:]
    return inspect.Signature(params)


# Plant.__new__ takes (*args, axes, **kwargs) to pick the class: show each class's own parameters.
Plant.__signature__ = _own_signature(Plant)          # type: ignore[attr-defined]
AxesPlant.__signature__ = _own_signature(AxesPlant)  # type: ignore[attr-defined]

# ---- identification


@dataclasses.dataclass(frozen=True)
class Model:
    """The identified pitch model of a trimmed aircraft.

    ``airframe``: u = surface deflection from trim [rad], outputs [θ, q]; its states are
    [V_t ft/s, α, θ, q] (``source`` ``"linearisation"``, JSBSim's longitudinal block) or [α, θ, q]
    (``"fit"``, the short-period model fitted to a 3-2-1-1). ``with_actuator``: the same with the
    actuator lag appended (x = [..., δ], u = δ_cmd), which :func:`design` inverts. ``fit``: how
    well it predicts the FDM, from :func:`identify`.
    """

    airframe: scipy.signal.StateSpace
    with_actuator: scipy.signal.StateSpace
    fit: Mapping[str, Any]
    trim: Mapping[str, float]
    source: str = "linearisation"


_LONG = ("Vt", "Alpha", "Theta", "Q")
#: The identification methods of :func:`identify`.
METHODS = ("linearisation", "fit")


def _linearise(plant: Plant) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the longitudinal block [V_t, α, θ, q] from JSBSim's linearisation, B per rad of surface."""
    jsb = _jsbsim()
    lin = jsb.FGLinearization(plant.fdm)
    names, unames = list(lin.x_names), list(lin.u_names)
    ix = [names.index(n) for n in _LONG]
    A = np.asarray(lin.system_matrix)[np.ix_(ix, ix)].copy()
    # θ' = q cos φ − r sin φ is kinematics, exactly q at φ = 0 (the trim); the finite differences give 1 − 2e-7.
    A[2] = [0.0, 0.0, 0.0, 1.0]
    # JSBSim perturbs the normalised stick input; the channel turns it into the surface at this slope.
    b = np.asarray(lin.input_matrix)[ix, unames.index("DeCmd")] / plant.airframe.slope(plant.trim_norm)
    return A.copy(), b.copy()


def doublet(amplitude: float, t_on: float, width: float) -> Callable[[float], float]:
    """+amplitude over [t_on, t_on + width), -amplitude over the next width, 0 otherwise."""
    return _Pulses(((t_on, amplitude), (t_on + width, -amplitude), (t_on + 2 * width, 0.0)))


def input_3211(amplitude: float, t_on: float, unit: float) -> Callable[[float], float]:
    """The 3-2-1-1 of flight-test identification: +a for 3 units, -a for 2, +a for 1, -a for 1, then 0."""
    edges = np.cumsum([0.0, 3, 2, 1, 1]) * unit + t_on
    return _Pulses(tuple(zip(edges.tolist(), (amplitude, -amplitude, amplitude, -amplitude, 0.0))))


def steps(levels: Sequence[tuple[float, float]]) -> Callable[[float], float]:
    """Piecewise constant: 0 before the first time, then each (time, level) from its time on."""
    return _Pulses(tuple((float(t), float(v)) for t, v in levels))


@dataclasses.dataclass(frozen=True)
class _Pulses:
    """A piecewise-constant signal (a class, so that designs holding one pickle)."""

    points: tuple[tuple[float, float], ...]

    def __call__(self, t: float) -> float:
        v = 0.0
        for t0, level in self.points:
            if t >= t0:
                v = level
        return v


def _fly_surface(plant: Plant, cmd: Callable[[float], float], duration: float) -> dict[str, np.ndarray]:
    """Move the surface of a fresh nominal twin of ``plant`` by ``cmd`` (no actuator), one value per FDM step.

    Returns t, u and the FDM's θ − θ_trim, q, α − α_trim, α' and q' at each t (u[k] held over [t_k, t_k+1)).
    """
    p = plant.nominal()
    f = p.fdm
    n = int(round(duration / p.h))
    t = np.arange(n + 1) * p.h
    u = np.array([cmd(tk) for tk in t])
    alpha0 = f["aero/alpha-rad"]
    rec = np.empty((n + 1, 5))
    for k in range(n + 1):
        rec[k] = (f["attitude/theta-rad"] - p.theta_trim, f["velocities/q-rad_sec"], f["aero/alpha-rad"] - alpha0,
                  f["aero/alphadot-rad_sec"], f["accelerations/qdot-rad_sec2"])
        if k < n:
            p._write(u[k])
            f.run()
    return {"t": t, "u": u, "h": np.float64(p.h), "theta": rec[:, 0], "q": rec[:, 1], "alpha": rec[:, 2],
            "alphadot": rec[:, 3], "qdot": rec[:, 4]}


def _response(A: np.ndarray, b: np.ndarray, C: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """Outputs C x of x' = A x + b u from x = 0, u held over each step h (exact ZOH)."""
    Phi, Gam = _design.zoh(A, b[:, None], h)
    _, y, _ = scipy.signal.dlsim((Phi, Gam, C, np.zeros((C.shape[0], 1)), h), u)
    return y


def _nrmse(meas: np.ndarray, pred: np.ndarray) -> np.ndarray:
    """RMS(meas − pred) / RMS(meas), per column."""
    return np.sqrt(np.mean((meas - pred) ** 2, axis=0) / np.mean(meas ** 2, axis=0))


def _short_period(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x = [α, θ, q]: α' = Z_α α + q + Z_δ δ, θ' = q, q' = M_α α + M_q q + M_δ δ; p = (Z_α, Z_δ, M_α, M_q, M_δ)."""
    Za, Zd, Ma, Mq, Md = p
    A = np.array([[Za, 0.0, 1.0], [0.0, 0.0, 1.0], [Ma, 0.0, Mq]])
    return A, np.array([Zd, 0.0, Md])


def _fit_short_period(rec: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, dict]:
    """The short-period model fitted to a record of :func:`_fly_surface`.

    The start is the equation-error least-squares estimate (α' − q and q' regressed on α, q, δ, with
    the FDM's own α' and q'); ``scipy.optimize.least_squares`` then fits the simulated θ, q and α
    (output error, each scaled by its RMS), which does not need the derivatives to be consistent.
    """
    import scipy.optimize
    u, h = rec["u"], float(rec["h"])
    al, q = rec["alpha"], rec["q"]
    Z = np.linalg.lstsq(np.column_stack([al, u]), rec["alphadot"] - q, rcond=None)[0]
    M = np.linalg.lstsq(np.column_stack([al, q, u]), rec["qdot"], rcond=None)[0]
    p0 = np.array([Z[0], Z[1], M[0], M[1], M[2]])
    meas = np.column_stack([rec["theta"], q, al])
    scale = np.sqrt(np.mean(meas ** 2, axis=0))
    C = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])   # θ, q, α

    def residual(p):
        A, b = _short_period(p)
        return ((_response(A, b, C, u, h) - meas) / scale).ravel()

    sol = scipy.optimize.least_squares(residual, p0, x_scale=np.maximum(np.abs(p0), 1e-3))
    A, b = _short_period(sol.x)
    return A, b, {"p0": p0, "p": sol.x, "cost": float(sol.cost), "status": int(sol.status)}


def identify(plant: Plant, method: str | None = None, *, doublet_deg: float | None = None,
             width: float | None = None, duration: float = 4.0) -> Model:
    """The pitch model of ``plant``'s nominal aircraft, and how well it predicts the FDM.

    ``method`` (default: the airframe's ``model``): ``"linearisation"``, JSBSim's own
    (``jsbsim.FGLinearization``, longitudinal block); or ``"fit"``, the short-period model
    (:func:`_short_period`) fitted by least squares to the FDM's θ, q, α on a surface 3-2-1-1 of
    ±``doublet_deg`` (unit ``width`` / 2 s, from 0.5 s, ``duration`` s). Either is then validated on
    a different input: a surface doublet of ±``doublet_deg``, ``width`` s each way, from 0.5 s.
    Everything runs on nominal twins (:meth:`Plant.nominal`) at the surface (no actuator), so
    ``plant`` is left as it was and its degradations stay unknown to the model.
    ``fit["nrmse_theta"]``, ``fit["nrmse_q"]``: RMS(FDM − model) / RMS(FDM) on the doublet;
    ``fit["fit_nrmse_theta"]``, ``fit["fit_nrmse_q"]``: the same on the 3-2-1-1.
    """
    af = plant.airframe
    method = af.model if method is None else method
    if method not in METHODS:
        raise ValueError(f"method: must be one of {METHODS}, got {method!r}")
    amp = (af.ident_deg if doublet_deg is None else doublet_deg) * DEG
    width = af.ident_width if width is None else width
    twin = plant.nominal()
    train = _fly_surface(twin, input_3211(amp, 0.5, width / 2), duration)
    info: dict[str, Any] = {}
    if method == "linearisation":
        A, b = _linearise(twin)
        C = np.zeros((2, 4))
        C[0, 2] = C[1, 3] = 1.0
        source = "jsbsim.FGLinearization (Vt, Alpha, Theta, Q; per rad of surface)"
    else:
        A, b, info = _fit_short_period(train)
        C = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
        source = f"least-squares short-period fit (α, θ, q) to a ±{amp / DEG:g}° surface 3-2-1-1"
    airframe = scipy.signal.StateSpace(A, b[:, None], C, np.zeros((2, 1)))
    with_act = _with_lag(A, b, C, twin.tau)

    check = _fly_surface(twin, doublet(amp, 0.5, width), duration)
    meas = np.column_stack([check["theta"], check["q"]])
    pred = _response(A, b, C, check["u"], float(check["h"]))
    nrmse = _nrmse(meas, pred)
    fit_nrmse = _nrmse(np.column_stack([train["theta"], train["q"]]), _response(A, b, C, train["u"], float(train["h"])))
    fit = {"source": source, "method": method, "doublet_deg": amp / DEG, "width_s": width, "duration_s": duration,
           "nrmse_theta": float(nrmse[0]), "nrmse_q": float(nrmse[1]),
           "fit_nrmse_theta": float(fit_nrmse[0]), "fit_nrmse_q": float(fit_nrmse[1]),
           "eig": np.linalg.eigvals(A), "M_delta": float(b[-1]), "t": check["t"], "u": check["u"], "fdm": meas,
           "model": pred, **info}
    trim = {"theta_rad": twin.theta_trim, "delta_rad": twin.delta_trim,
            "alpha_rad": twin.fdm["aero/alpha-rad"], "vt_fps": twin.fdm["velocities/vt-fps"]}
    return Model(airframe=airframe, with_actuator=with_act, fit=fit, trim=trim, source=method)


# ---- design

#: The reference model's bandwidth as a fraction of the actuator's, 1/τ: the recipe's
#: (:data:`aofc_rt.design.BANDWIDTH_PER_ACTUATOR`; c172p and f16: about 6.7 rad/s, the c172p's short period 7 rad/s).
OMEGA_PER_ACTUATOR = _design.BANDWIDTH_PER_ACTUATOR


def actuator(plant: Plant) -> _design.Actuator:
    """The plant's actuator as :func:`aofc_rt.design.for_plant` models it: lag, delay (in whole FDM
    steps), rate limit and the surface's travel about trim."""
    return _design.Actuator(tau=plant.tau, delay=plant.nominal_delay, rate=plant.rate,
                            pos_min=plant.pos_limits[0], pos_max=plant.pos_limits[1])


def design(plant: Plant, adaptive: bool = True, hedge: bool = True, *, model: Model | str | None = None,
           omega: float | None = None, amplitude: float = 5 * DEG, zeta: float = 0.8, pole_ratio: float = 2.0,
           n1: int = 5, nn_spacing_s: float = 0.02, n2: int = 5,
           a_sigma: Sequence[float] = (2.0, 1.6, 1.2, 0.8, 0.2), gamma_W: float = 50.0, gamma_V: float = 10.0,
           k_sigma: float = 5.0, q_lyap: float = 1.0, observer_speed: float = 4.0, horizon_s: float = 2.0,
           integral: bool = True, mu_ref: float | None = None,
           y_com_max: float = 30 * DEG, y_max: float = math.pi / 2, q_max: float = 5.0,
           W_max: float = 20.0, V_max: float = 20.0, **overrides) -> _design.Design:
    """A design for ``plant`` from its identified model (:func:`identify`): :func:`aofc_rt.design.for_plant`
    on the airframe model and :func:`actuator`.

    The recipe's rules (docs/design-recipe.md) with the paper's structure (eq. 71-81): desired
    dynamics a = [0, 0, p], b0 = p, the error poles (−``pole_ratio`` ω, ω (−0.8 ± 0.6j)) placed by p,
    K_P, K_D (and K_I with ``integral``), a third-order reference model of bandwidth ``omega`` and
    damping ``zeta``; ``omega`` defaults to :data:`OMEGA_PER_ACTUATOR` / τ, lowered where the
    actuator cannot follow an attitude step of ``amplitude`` [rad]. ``mu_ref`` [rad], when given,
    scales the NN's inputs μ = [1, v…, θ…] to order 1 for attitude changes of that size (θ by
    1/mu_ref, v by 1/(ω³ mu_ref)); unscaled, as in the paper, when None. ``overrides`` go to
    ``make`` last, among them the laws beyond the paper (the default here is ``adaptation="paper"``,
    where the recipe's is ``"observer"``): ``"composite"`` or ``"observer"`` with ``filter_bandwidths``
    (:func:`aofc_rt.design.make`'s when not given) and ``gamma_c`` (docs/paper.md, "Beyond the paper";
    ``aofc_rt.studies.r50.laws.jsbsim_runs`` flies them). ``info`` records the model, ``"plant"`` (a factory
    for a nominal twin) and the identified numbers.
    """
    if isinstance(plant, AxesPlant):
        overrides.update(zeta=zeta, pole_ratio=pole_ratio, n1=n1, nn_spacing_s=nn_spacing_s, n2=n2,
                         a_sigma=a_sigma, gamma_W=gamma_W, gamma_V=gamma_V, k_sigma=k_sigma, q_lyap=q_lyap,
                         observer_speed=observer_speed, horizon_s=horizon_s, integral=integral, mu_ref=mu_ref,
                         W_max=W_max, V_max=V_max)
        # An AxesPlant's designs: one per axis, a list (documented above).
        return _axes_design(plant, adaptive, hedge, model, omega,  # type: ignore[return-value]
                            None if amplitude == 5 * DEG else amplitude, **overrides)
    model = identify(plant, model) if model is None or isinstance(model, str) else model
    info = dict(overrides.pop("info", None) or {})
    # The paper's law unless asked, and make's filters for the others (the recipe's defaults are the
    # observer at 4ω): every JSBSim result keeps its bits.
    law = overrides.setdefault("adaptation", "paper")
    if law != "paper" and law in _design._DEFAULT_BANDWIDTHS:
        overrides.setdefault("filter_bandwidths", _design._DEFAULT_BANDWIDTHS[law])
    dsg = _design.for_plant(
        model.airframe, actuator(plant), 1.0 / plant.dt, adaptive=adaptive, hedge=hedge, bandwidth=omega,
        amplitude=amplitude, zeta=zeta, pole_ratio=pole_ratio, integral=integral, n1=n1,
        nn_spacing_s=nn_spacing_s, n2=n2, a_sigma=a_sigma, gamma_W=gamma_W, gamma_V=gamma_V, k_sigma=k_sigma,
        q_lyap=q_lyap, observer_speed=observer_speed, horizon_s=horizon_s, mu_ref=mu_ref, y_com_max=y_com_max,
        y_max=y_max, ybar_max=[q_max], W_max=W_max, V_max=V_max,
        info={"model": model, "aircraft": plant.aircraft, "plant": _Twin(plant._args), **info}, **overrides)
    if dsg.r != 3:
        raise ValueError(f"model: relative degree {dsg.r}, the design expects 3 (elevator, lag, θ)")
    return dsg


@dataclasses.dataclass(frozen=True)
class _Twin:
    """``sim.run``'s default plant for a design: a nominal twin, ``factory(dt=..., **overrides)``."""

    args: Mapping[str, Any]

    def __call__(self, dt: float, **kw) -> Plant:
        args = {**self.args, **kw}
        args["rate_hz"] = 1.0 / dt
        return Plant(**args)


# ---- three axes

_LAT = ("Beta", "Phi", "P", "R")
_LAT_INPUT = {"roll": "DaCmd", "yaw": "DrCmd"}
#: Per axis of an :class:`AxesPlant`, :func:`design`'s defaults: the command amplitude the bandwidth
#: rule sizes the loop for [rad], the command's clamp [rad] and the guards on y [rad] and ȳ [rad/s].
AXIS_DEFAULTS = {
    "pitch": {"amplitude": 5 * DEG, "y_com_max": 30 * DEG, "y_max": math.pi / 2, "ybar_max": 5.0},
    "roll": {"amplitude": 30 * DEG, "y_com_max": 60 * DEG, "y_max": math.pi / 2, "ybar_max": 5.0},
    "yaw": {"amplitude": 1 * DEG, "y_com_max": 30 * DEG, "y_max": math.pi / 4, "ybar_max": 5.0},
}


def _linearise_lateral(plant: AxesPlant, axis: str) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the lateral-directional block [β, φ, p, r] from JSBSim's linearisation, B per rad of
    ``axis``'s surface. φ' = p as θ' = q for pitch: the kinematics' tan θ (q sin φ + r cos φ) goes to Δ,
    with the surface's direct side force on β' (so β has relative degree 2 from the rudder)."""
    jsb = _jsbsim()
    lin = jsb.FGLinearization(plant.fdm)
    names, unames = list(lin.x_names), list(lin.u_names)
    ix = [names.index(n) for n in _LAT]
    A = np.asarray(lin.system_matrix)[np.ix_(ix, ix)].copy()
    A[1] = [0.0, 0.0, 1.0, 0.0]
    s = plant.surfaces[plant.axes.index(axis)]
    b = np.asarray(lin.input_matrix)[ix, unames.index(_LAT_INPUT[axis])] / s.airframe.slope(s.trim_norm)
    b[0] = b[1] = 0.0
    return A.copy(), b.copy()


def _fit_lateral(plant: AxesPlant) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], dict[str, Any]]:
    """(A, b) per lateral axis of ``plant``'s nominal aircraft by equation error, for an aircraft whose
    own loops JSBSim's linearisation would fold into the model (the F-16's): [β', p', r'] regressed by
    least squares on [β, φ, p, r], the surface positions and a bias, every FDM step of a ±``ident_deg``
    3-2-1-1 (unit ``ident_width`` / 2) on each lateral surface in turn, flown at the surface. φ' = p and
    b[0] = b[1] = 0 as in :func:`_linearise_lateral`. Also the fit's R² per row."""
    twin = plant.nominal()
    f, h = twin.fdm, twin.h
    lat = [s for s in twin.surfaces if s.axis in ("roll", "yaw")]
    phi0 = f["attitude/phi-rad"]
    rows, pos, t = [], [], 0.0
    for s in lat:
        sig = input_3211(s.airframe.ident_deg * DEG, 0.5, s.airframe.ident_width / 2)
        for _ in range(int(round((1.0 + 3.5 * s.airframe.ident_width) / h))):
            for o in twin.surfaces:
                o.airframe.write(f, o.delta_trim + (sig(t) if o is s else 0.0))
            f.run()
            t += h
            rows.append([f["aero/beta-rad"], f["attitude/phi-rad"] - phi0, f["velocities/p-rad_sec"],
                         f["velocities/r-rad_sec"]])
            pos.append([f[o.airframe.pos_prop] - o.delta_trim for o in lat])
        t = 0.0
    x, d = np.asarray(rows), np.asarray(pos)
    xdot = (x[2:] - x[:-2]) / (2 * h)
    reg = np.column_stack([x[1:-1], d[1:-1], np.ones(len(xdot))])
    coef, *_ = np.linalg.lstsq(reg, xdot, rcond=None)
    resid = xdot - reg @ coef
    r2 = 1 - (resid ** 2).sum(axis=0) / ((xdot - xdot.mean(axis=0)) ** 2).sum(axis=0)
    A = coef[:4].T.copy()
    A[1] = [0.0, 0.0, 1.0, 0.0]
    out = {}
    for j, s in enumerate(lat):
        b = coef[4 + j].copy()
        b[0] = b[1] = 0.0
        out[s.axis] = (A.copy(), b)
    return out, {"r2_beta": float(r2[0]), "r2_p": float(r2[2]), "r2_r": float(r2[3])}


def _with_lag(A: np.ndarray, b: np.ndarray, C: np.ndarray, tau: float) -> scipy.signal.StateSpace:
    n = A.shape[0]
    Aa = np.zeros((n + 1, n + 1))
    Aa[:n, :n], Aa[:n, n], Aa[n, n] = A, b, -1.0 / tau
    Ba = np.zeros((n + 1, 1))
    Ba[n, 0] = 1.0 / tau
    Ca = np.zeros((C.shape[0], n + 1))
    Ca[:, :n] = C
    return scipy.signal.StateSpace(Aa, Ba, Ca, np.zeros((C.shape[0], 1)))


def _pitch_twin(plant: AxesPlant) -> Plant:
    """The pitch-only plant of ``plant``'s aircraft, condition and elevator actuator (nominal)."""
    s = plant.surfaces[plant.axes.index("pitch")]
    a: dict[str, Any] = dict(plant._args)
    return Plant(plant.aircraft, rate_hz=a["rate_hz"], airspeed_kt=a["airspeed_kt"], altitude_ft=a["altitude_ft"],
                 fdm_rate_hz=a["fdm_rate_hz"], tau=s.tau, delay=a["delay"]["pitch"], rate=s.rate,
                 pos_min=a["pos_min"]["pitch"], pos_max=a["pos_max"]["pitch"])


def identify_axes(plant: AxesPlant, method: str | None = None) -> list[Model]:
    """Each axis's model of ``plant``'s nominal aircraft, in the plant's axis order.

    Pitch: :func:`identify` on the pitch-only plant of the same aircraft, condition and elevator
    actuator, so the pitch model is the one the axis alone has. Roll and yaw: JSBSim's linearisation
    of the trimmed aircraft, lateral-directional block [β, φ, p, r] (:func:`_linearise_lateral`), or
    with ``"fit"`` the same block fitted to the FDM (:func:`_fit_lateral`); outputs [φ, p] for roll
    and [β, β'] for yaw. ``method`` (one of :data:`METHODS`) is every axis's; None: each airframe's
    ``model``. Every other axis is held at trim in each model: the coupling the channels leave to
    their adaptive elements.
    """
    if method is not None and method not in METHODS:
        raise ValueError(f"method: must be one of {METHODS}, got {method!r}")
    twin = plant.nominal()
    out = []
    fitted: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    fit_r2: dict[str, float] = {}
    for s in twin.surfaces:
        if s.axis == "pitch":
            out.append(identify(_pitch_twin(twin), method))
            continue
        how = s.airframe.model if method is None else method
        if how == "fit":
            if not fitted:
                fitted, fit_r2 = _fit_lateral(twin)
            A, b, r2 = *fitted[s.axis], fit_r2
            source = (f"least-squares fit (Beta, Phi, P, R; per rad of {s.airframe.pos_prop}) to "
                      f"±{s.airframe.ident_deg:g}° 3-2-1-1s on each lateral surface")
        else:
            A, b = _linearise_lateral(twin, s.axis)
            source = f"jsbsim.FGLinearization (Beta, Phi, P, R; per rad of {s.airframe.pos_prop})"
            r2 = {}
        C = np.zeros((2, 4))
        if s.axis == "roll":
            C[0, 1] = C[1, 2] = 1.0
        else:                        # [β, β'], β' = A[0] x exactly: the rudder's b[0] is left out
            C[0, 0] = 1.0
            C[1] = A[0]
        airframe = scipy.signal.StateSpace(A, b[:, None], C, np.zeros((2, 1)))
        fit = {"source": source, "method": how, "eig": np.linalg.eigvals(A), "axis": s.axis, **r2}
        trim = {"y_rad": s.y_trim, "delta_rad": s.delta_trim, "theta_rad": twin.theta_trim}
        out.append(Model(airframe=airframe, with_actuator=_with_lag(A, b, C, s.tau), fit=fit, trim=trim))
    return out


def _axes_design(plant: AxesPlant, adaptive: bool, hedge: bool, model, omega, amplitude, **overrides) -> list:
    models = identify_axes(plant, model) if model is None or isinstance(model, str) else list(model)
    if len(models) != plant.n:
        raise ValueError(f"model: must give one model per axis {plant.axes}, got {len(models)}")
    per = {"omega": _per_axis(omega, plant.axes, "omega", lambda a: None),
           "amplitude": _per_axis(amplitude, plant.axes, "amplitude", lambda a: AXIS_DEFAULTS[a]["amplitude"])}
    designs = []
    for i, (s, m) in enumerate(zip(plant.surfaces, models)):
        d = AXIS_DEFAULTS[s.axis]
        act = _design.Actuator(tau=s.tau, delay=s.nominal_delay, rate=s.rate, pos_min=s.pos_limits[0],
                               pos_max=s.pos_limits[1])
        kw = {"y_com_max": d["y_com_max"], "y_max": d["y_max"], "ybar_max": [d["ybar_max"]], **overrides}
        kw["info"] = {"model": m, "aircraft": plant.aircraft, "axis": s.axis, **dict(kw.get("info") or {})}
        try:
            dsg = _design.for_plant(m.airframe, act, 1.0 / plant.dt, adaptive=adaptive, hedge=hedge,
                                    bandwidth=per["omega"][i], amplitude=per["amplitude"][i], **kw)
        except ValueError as exc:
            raise ValueError(f"channel {i} ({s.axis}): {exc}") from None
        if dsg.r != 3:
            raise ValueError(f"channel {i} ({s.axis}): relative degree {dsg.r}, the design expects 3 "
                             "(surface, lag and two integrations)")
        designs.append(dsg)
    return designs


def axes_command(plant: AxesPlant, **per_axis: Callable[[float], float]) -> Callable[[float], list[float]]:
    """A command for ``plant``'s channels from one signal per axis (``pitch=``, ``roll=``, ``yaw=``;
    an axis not given is held at 0): ``command(t)`` gives y_com in the plant's axis order."""
    for k in per_axis:
        _check_axis(k, k)
        if k not in plant.axes:
            raise ValueError(f"{k}: not one of the plant's axes {plant.axes}")
    return _AxesCommand(tuple(per_axis.get(a) for a in plant.axes))


@dataclasses.dataclass(frozen=True)
class _AxesCommand:
    signals: tuple

    def __call__(self, t: float) -> list[float]:
        return [0.0 if s is None else float(s(t)) for s in self.signals]


def coordinated_turn(plant: AxesPlant, bank: float = 30 * DEG,
                     pitch: float = 3 * DEG) -> Callable[[float], list[float]]:
    """The turn of docs/jsbsim.md for a plant with roll (and yaw, pitch): bank to ``bank`` at 1 s and
    back level at 16 s, β held at 0 throughout, pitch steps of +``pitch`` at 5 s and −``pitch`` at 9 s
    (relative to trim), back to 0 at 13 s, during the turn; 20 s in all."""
    sig: dict[str, Callable[[float], float]] = {"roll": steps([(1.0, bank), (16.0, 0.0)])}
    if "pitch" in plant.axes:
        sig["pitch"] = steps([(5.0, pitch), (9.0, -pitch), (13.0, 0.0)])
    if "roll" not in plant.axes:
        raise ValueError(f"plant: a turn needs the roll axis, the plant has {plant.axes}")
    return axes_command(plant, **sig)
