"""The controller as an FMI 2.0 or FMI 3.0 co-simulation FMU.

:func:`fmu` (also ``aofc_rt.export.fmu`` and ``python -m aofc_rt.export DESIGN_FILE --name NAME
--fmu OUT.fmu [--fmi 2|3]``) generates the C API of a design (:func:`aofc_rt.c_api.generate`),
compiles it with the FMI wrapper (``fmu_template/fmi2_cs.c`` into ``binaries/linux64/NAME.so``, or
``fmu_template/fmi3_cs.c`` into ``binaries/x86_64-linux/NAME.so``) with the system ``gcc``/``g++``
and the project's flags, and zips it with ``modelDescription.xml`` and the design text
(``resources/NAME.design``). Both versions have the same variables, value references, timing and
FMU state; FMI 3 adds the independent variable ``time`` (value reference 0), ``status`` is a UInt32
there (an Integer in FMI 2), and, FMI 3 having no memory callbacks, the instance and each FMU state
come from ``calloc`` (at instantiation and in fmi3GetFMUState/fmi3DeserializeFMUState, never in
fmi3DoStep) and go back through ``free``.

Timing: ``fmi2DoStep(t, h)`` (``fmi3DoStep``) takes the inputs set before it (the samples at t), runs one controller
step and holds the results as the outputs over [t, t + h]; ``h`` must be the design's sample time
(within 1e-9 relative, as :func:`aofc_rt.sim.run` accepts ``plant.dt``), anything else is refused
with fmi2Error and a logged message. A master that steps the controller before the plant in each
interval and gives the plant the ``u_cmd`` read after the controller's step reproduces
:func:`aofc_rt.sim.run` bit for bit; a master that exchanges all outputs at the communication points
(Jacobi) adds one sample of delay, as a flight computer applying the command at the next sample.

Several channels: :func:`fmu` of a sequence of designs (all of one ``dt``; ``python -m aofc_rt.export
D1 D2 D3 --name NAME --fmu OUT.fmu``) builds one FMU over the N-channel C API
(:func:`aofc_rt.c_api.generate_channels`, the wrapper's ``fmu_template/fmu_channels.h``): channel i
has the single FMU's variables suffixed ``_i`` (``y_com_i``, ``y_i``, ``ybar_k_i``, ``nn_engaged_i``,
``u_cmd_i``, the telemetry, ``status_i``) with the value references 1000 (i + 1) + the single FMU's,
and each doStep steps every channel as :class:`aofc_rt.MultiController` does (bit for bit); a
channel's rejected sample, engagement and status are its own. The designs' texts are
``resources/NAME_chI.design``.

Building needs ``gcc``, ``g++`` (``CC``, ``CXX`` to choose others), the core's headers (shipped in the
package as ``aofc_rt/include``; ``AOFC_INCLUDE_DIR`` overrides) and Eigen 3.4 (``libeigen3-dev``;
``EIGEN3_INCLUDE_DIR`` overrides).
"""
from __future__ import annotations

import contextlib
import hashlib
import os
import secrets
import subprocess
import tempfile
import uuid
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from . import __version__, _core, c_api, spec
from .design import Design
from .reference import Controller as Reference
from .validation import state_bounds, validate

__all__ = ["fmu", "model_description", "design_sha256", "guid", "value_references", "CFLAGS", "CXXFLAGS"]

_TEMPLATE = Path(__file__).resolve().parent / "fmu_template"

#: Flags of the wrapper (C11) and of the generated C API (C++17): the project's warnings as errors,
#: bit-exactness (-ffp-contract=off, no fast-math, the baseline ISA), a shared object exporting only
#: what is marked (the fmi2* functions), no exceptions or RTTI in the core.
_WARN = ["-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion", "-Werror"]
_COMMON = ["-O2", "-ffp-contract=off", "-fno-fast-math", "-fPIC", "-fvisibility=hidden", *_WARN]
CFLAGS = ["-std=c11", *_COMMON]
CXXFLAGS = ["-std=c++17", *_COMMON, "-fno-exceptions", "-fno-rtti"]
# libstdc++ and libgcc linked in (and hidden): the FMU needs only libc and libm of the importer.
_LDFLAGS = ["-shared", "-Wl,--no-undefined", "-Wl,-z,defs", "-static-libstdc++", "-static-libgcc",
            "-Wl,--exclude-libs,ALL", "-lm"]

_TELEMETRY_DOC = dict(_core.spec()["telemetry"])


def _vr(n_ybar: int) -> dict[str, int]:
    refs = {"time": 0, "y_com": 1, "y": 2}
    refs.update({f"ybar_{i + 1}": 3 + i for i in range(n_ybar)})
    refs["nn_engaged"] = 90
    refs.update({name: 100 + i for i, name in enumerate(spec.TELEMETRY)})
    refs["status"] = 100 + len(spec.TELEMETRY)
    return refs


def value_references(design, fmi: int = 2) -> dict[str, int]:
    """The value reference of every variable of the design's FMU (a sequence of designs: the FMU of
    several channels), by name (``time``, 0, in FMI 3 only)."""
    refs = _vr(design.n_ybar) if isinstance(design, Design) else _channels_vr(_check_designs(design))
    if _check_fmi(fmi) == 2:
        del refs["time"]
    return refs


def _design_text(design: Design) -> str:
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "d.design")
        design.save_text(path)
        with open(path, encoding="ascii") as f:
            return f.read()


def design_sha256(design: Design) -> str:
    """The SHA-256 (hex) of the design text (:meth:`Design.save_text`), which the FMU carries as
    ``resources/NAME.design``."""
    return hashlib.sha256(_design_text(design).encode("ascii")).hexdigest()


def guid(design: Design) -> str:
    """The FMU's GUID: a UUID from the first 128 bits of :func:`design_sha256`, so the same design
    gives the same GUID and another design another."""
    return "{" + str(uuid.UUID(bytes=bytes.fromhex(design_sha256(design))[:16])) + "}"


def _units(design: Design) -> tuple[str, str]:
    units = design.info.get("units")
    if isinstance(units, Mapping):
        return str(units.get("y", "rad")), str(units.get("u", "rad"))
    return "rad", "rad"


def _ybar_order(design: Design, i: int) -> tuple[int, float]:
    """(j, c): ȳ_i = c · y^(j), from the design's C_e row 1 + i (its first nonzero entry)."""
    row = np.asarray(design.params["C_e"])[1 + i]
    j = int(np.flatnonzero(row)[0])
    return j, float(row[j])


def _signal_names(design: Design) -> tuple[str, ...]:
    factory = design.info.get("plant")
    names = getattr(factory, "output_names", None)
    if names is not None and len(tuple(names)) == 1 + design.n_ybar:
        return tuple(str(n) for n in names)
    return ()


def _unit_of_derivative(y_unit: str, j: int) -> str:
    # spec.unit's spelling: y, y/s, y/s^j
    return y_unit if j == 0 else f"{y_unit}/s" if j == 1 else f"{y_unit}/s^{j}"


def _unit_xml(name: str) -> str:
    # Base units for the ones known (rad is a base unit of FMI 2's list); others only by name.
    if name == "1":
        return '    <Unit name="1"/>'
    for base, exps in (("rad", {"rad": 1}), ("s", {"s": 1})):
        for j in range(0, 5):
            if name == _unit_of_derivative(base, j):
                e = dict(exps)
                if j:
                    e["s"] = e.get("s", 0) - j
                attrs = " ".join(f'{k}="{v}"' for k, v in e.items())
                return f'    <Unit name={quoteattr(name)}>\n      <BaseUnit {attrs}/>\n    </Unit>'
    return f"    <Unit name={quoteattr(name)}/>"


def _check_fmi(fmi: object) -> int:
    if isinstance(fmi, bool) or fmi not in (2, 3):
        raise ValueError(f"fmi: must be 2 (FMI 2.0) or 3 (FMI 3.0), got {fmi!r}")
    return 2 if fmi == 2 else 3


def _platform(fmi: int) -> str:
    return "linux64" if fmi == 2 else "x86_64-linux"  # FMI 3 names platforms by tuple


def _rows(design: Design) -> list[tuple[str, str, str, str, str | None, str, str]]:
    """The FMU's variables of one design (without FMI 3's ``time``): (name, type, causality,
    variability, unit, description, start)."""
    y_unit, u_unit = _units(design)
    names = _signal_names(design)
    start = Reference(design).telemetry()  # the outputs of a freshly initialised controller
    nn_default = bool(design.params["adaptive"])
    r = design.dims[0]
    n_ybar = design.n_ybar

    def of(i: int) -> str:
        return f" ({names[i]} of the design's plant)" if names else ""

    # (name, type, causality, variability, unit, description, start)
    rows: list[tuple[str, str, str, str, str | None, str, str]] = [
        ("y_com", "Real", "input", "continuous", y_unit,
         "command: the value y is to follow, sampled at the start of each step", "0.0"),
        ("y", "Real", "input", "continuous", y_unit, f"measured output y{of(0)}, sampled at the start of each step",
         "0.0"),
    ]
    for i in range(n_ybar):
        j, c = _ybar_order(design, i)
        scale = "" if c == 1.0 else f"{c!r} * "
        deriv = "y" if j == 0 else "dy/dt" if j == 1 else f"d^{j}y/dt^{j}"
        rows.append((f"ybar_{i + 1}", "Real", "input", "continuous", _unit_of_derivative(y_unit, j),
                     f"extra measurement {scale}{deriv}{of(1 + i)}, sampled at the start of each step", "0.0"))
    rows.append(("nn_engaged", "Boolean", "input", "discrete", None,
                 "NN adaptation engaged: a change engages/disengages the NN at the next step (its share ramps, "
                 "no jump); held values re-engage nothing, so the core's safe state (which disengages the NN) "
                 "stands until the input goes false and true again", "true" if nn_default else "false"))
    # Every output's unit from the one table (spec.unit): the pseudo-controls in y/s^(r-1).
    units_of = {t: spec.unit(t, r=r, y=y_unit, u=u_unit) for t in spec.TELEMETRY}
    rows.append(("u_cmd", "Real", "output", "discrete", units_of["u_cmd"],
                 "actuator command of the last step (eq. 13), held over the step; on a rejected sample the "
                 "last valid command", repr(float(start["u_cmd"]))))
    for t in spec.TELEMETRY:
        if t == "u_cmd":
            continue
        rows.append((t, "Real", "output", "discrete", units_of[t],
                     _TELEMETRY_DOC[t] + "; of the last step, held over it", repr(float(start[t]))))
    bits = ", ".join(f"{k}={int(v)}" for k, v in spec.Status.__members__.items())
    rows.append(("status", "Integer", "output", "discrete", None,
                 f"status bits of the last step (aofc_rt.Status: {bits})", str(int(start["status"]))))
    return rows


def model_description(design, name: str, fmi: int = 2) -> str:
    """The text of the FMU's ``modelDescription.xml`` (FMI 2.0 or, ``fmi=3``, FMI 3.0; co-simulation);
    ``design`` a Design, or a sequence of them for an FMU of several channels."""
    fmi = _check_fmi(fmi)
    if not isinstance(design, Design):
        return _channels_description(_check_designs(design, name), name, fmi)
    c_api.generate(design, name)  # the same checks (name, design) as the code it describes
    vr = _vr(design.n_ybar)
    sha = design_sha256(design)
    did = c_api.design_id(design)
    rows = _rows(design)
    r, n_c, n_ybar, n1, n2 = design.dims
    rate = 1.0 / design.dt
    units = sorted({row[4] for row in rows if row[4]} | {"1"})
    desc = (f"aofc_rt adaptive output-feedback controller, design {name} (id {did}, (r, n_c, n_ybar, n1, n2) = "
            f"({r}, {n_c}, {n_ybar}, {n1}, {n2}), dt = {design.dt!r} s = {rate:.6g} Hz, design text SHA-256 {sha}); "
            "doStep samples the inputs at the start of the step and holds the outputs over it; the step size must "
            "be dt")
    if fmi == 3:
        return _model_description3(name, guid(design), did, design.dt, vr, rows, units, desc)
    return _model_description2(name, guid(design), did, design.dt, vr, rows, units, desc)


def _model_description2(name: str, guid_: str, did: str, dt: float, vr: Mapping[str, int],
                        rows: list[tuple[str, str, str, str, str | None, str, str]], units: list[str],
                        desc: str) -> str:
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<fmiModelDescription fmiVersion="2.0"',
        f"  modelName={quoteattr(name)}",
        f"  guid={quoteattr(guid_)}",
        f"  description={quoteattr(desc)}",
        f"  generationTool={quoteattr('aofc_rt.export ' + __version__)}",
        f"  version={quoteattr(did)}",
        '  variableNamingConvention="flat"',
        '  numberOfEventIndicators="0">',
        f"  <CoSimulation modelIdentifier={quoteattr(name)} needsExecutionTool=\"false\"",
        '    canHandleVariableCommunicationStepSize="false" canInterpolateInputs="false"',
        '    maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false"',
        '    canNotUseMemoryManagementFunctions="false" canGetAndSetFMUstate="true" canSerializeFMUstate="true"',
        '    providesDirectionalDerivative="false"/>',
        "  <UnitDefinitions>",
        *[_unit_xml(u) for u in units],
        "  </UnitDefinitions>",
        "  <LogCategories>",
        '    <Category name="logStatusError" description="errors: refused calls, a wrong step size, a refused state"/>',
        '    <Category name="logStatusWarning" description="rejected samples (with debug logging on)"/>',
        '    <Category name="logAll" description="instantiation (with debug logging on)"/>',
        "  </LogCategories>",
        f'  <DefaultExperiment startTime="0.0" stepSize={quoteattr(repr(dt))}/>',
        "  <ModelVariables>",
    ]
    for k, (vname, typ, causality, variability, unit, doc, st) in enumerate(rows, start=1):
        initial = ' initial="exact"' if causality == "output" else ""
        unit_attr = f" unit={quoteattr(unit)}" if unit else ""
        out += [
            f"    <!-- {k} -->",
            f"    <ScalarVariable name={quoteattr(vname)} valueReference=\"{vr[vname]}\" causality=\"{causality}\" "
            f"variability=\"{variability}\"{initial}",
            f"      description={quoteattr(doc)}>",
            f"      <{typ}{unit_attr} start={quoteattr(st)}/>",
            "    </ScalarVariable>",
        ]
    outputs = [k for k, row in enumerate(rows, start=1) if row[2] == "output"]
    out += [
        "  </ModelVariables>",
        "  <ModelStructure>",
        "    <Outputs>",
        # No direct feedthrough: an input set now reaches the outputs only through the next doStep.
        *[f'      <Unknown index="{k}" dependencies=""/>' for k in outputs],
        "    </Outputs>",
        "  </ModelStructure>",
        "</fmiModelDescription>",
        "",
    ]
    return "\n".join(out)


_RENAME3 = {"Real": "Float64", "Integer": "UInt32", "Boolean": "Boolean"}


def _model_description3(name: str, guid_: str, did: str, dt: float, vr: Mapping[str, int],
                        rows: list[tuple[str, str, str, str, str | None, str, str]], units: list[str],
                        desc: str) -> str:
    """FMI 3.0: the rows of the FMI 2 description as Float64/UInt32/Boolean variables, the independent
    ``time`` first, no InitialUnknowns (every output has initial="exact" and a start value)."""
    units = sorted(set(units) | {"s"})
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<fmiModelDescription fmiVersion="3.0"',
        f"  modelName={quoteattr(name)}",
        f"  instantiationToken={quoteattr(guid_)}",
        f"  description={quoteattr(desc)}",
        f"  generationTool={quoteattr('aofc_rt.export ' + __version__)}",
        f"  version={quoteattr(did)}",
        '  variableNamingConvention="flat">',
        f"  <CoSimulation modelIdentifier={quoteattr(name)} needsExecutionTool=\"false\"",
        '    canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true"',
        '    providesDirectionalDerivatives="false" providesAdjointDerivatives="false"',
        '    providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="false"',
        f"    fixedInternalStepSize={quoteattr(repr(dt))} maxOutputDerivativeOrder=\"0\"",
        '    providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false"',
        '    canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false"',
        '    providesEvaluateDiscreteStates="false"/>',
        "  <UnitDefinitions>",
        *[_unit_xml(u) for u in units],
        "  </UnitDefinitions>",
        "  <LogCategories>",
        '    <Category name="logStatusError" description="errors: refused or unsupported calls, a wrong step size, '
        'a refused state"/>',
        '    <Category name="logStatusWarning" description="rejected samples (with debug logging on)"/>',
        '    <Category name="logAll" description="instantiation (with debug logging on)"/>',
        "  </LogCategories>",
        f'  <DefaultExperiment startTime="0.0" stepSize={quoteattr(repr(dt))}/>',
        "  <ModelVariables>",
        '    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" unit="s"',
        '      description="simulation time: the end of the last step (the start time before the first)"/>',
    ]
    for vname, typ, causality, variability, unit, doc, st in rows:
        initial = ' initial="exact"' if causality == "output" else ""
        unit_attr = f" unit={quoteattr(unit)}" if unit else ""
        out += [
            f"    <{_RENAME3[typ]} name={quoteattr(vname)} valueReference=\"{vr[vname]}\" causality=\"{causality}\" "
            f"variability=\"{variability}\"{initial}{unit_attr} start={quoteattr(st)}",
            f"      description={quoteattr(doc)}/>",
        ]
    out += [
        "  </ModelVariables>",
        "  <ModelStructure>",
        # No direct feedthrough: an input set now reaches the outputs only through the next doStep.
        *[f'    <Output valueReference="{vr[row[0]]}" dependencies=""/>' for row in rows if row[2] == "output"],
        "  </ModelStructure>",
        "</fmiModelDescription>",
        "",
    ]
    return "\n".join(out)


def _c_double(x: float) -> str:
    """A C expression of the double x (exact: hex), HUGE_VAL for +Inf."""
    return "HUGE_VAL" if x == np.inf else float(x).hex()


def _held_bounds(design: Design) -> list[str]:
    """What a held output of an accepted step can be (fmu_common.h checks a restored state's against
    them): bounds from the core's state bounds (the reference's state_bounds, the same bits), the
    hedge as eq. 49 computes it, which signals are zero for this design, the known status bits."""
    p = validate(design)
    b = state_bounds(p, design.n_c)
    y_max = min(float(p["y_max"]), b["y_hist"])  # what an accepted step's |y| is within
    c_e0 = float(np.sum(np.abs(np.asarray(p["C_e"])[0])))
    # e = (C_e x_rm)_0 - y, x_rm within its bound before the step; the factor covers the sum's rounding.
    e_bound = (c_e0 * b["x_rm"] + y_max) * (1.0 + 2.0 ** -20)
    status_bits = 0
    for st in spec.Status.__members__.values():
        status_bits |= int(st)
    return [
        "/* A held output of an accepted step: |y_rm| (x_rm[0] before the step), |e|, |v|, |u_hat| within these. */",
        f"#define AOFC_FMU_Y_RM_MAX {_c_double(b['x_rm'])}",
        f"#define AOFC_FMU_E_MAX {_c_double(e_bound)}",
        f"#define AOFC_FMU_V_MAX {_c_double(b['v_hist'])}",
        f"#define AOFC_FMU_U_HAT_MAX {_c_double(float(p['act_pos']))}",
        "/* The hedge (eq. 49): v_h = HEDGE ? HEDGE_GAIN (u_cmd - u_hat) : 0. */",
        f"#define AOFC_FMU_HEDGE {1 if bool(p['hedge']) else 0}",
        f"#define AOFC_FMU_HEDGE_GAIN {_c_double(float(p['hedge_gain']))}",
        "/* Delta_h_hat is 0 without a filter (filter_order 0), eps outside the composite law. */",
        f"#define AOFC_FMU_FILTERED {1 if design.filter_order > 0 else 0}",
        f"#define AOFC_FMU_COMPOSITE {1 if int(p['adaptation']) == 1 else 0}",
        f"#define AOFC_FMU_STATUS_BITS 0x{status_bits:X}u",
        f"#define AOFC_FMU_STATUS_NOT_INITIALISED 0x{int(spec.Status.NOT_INITIALISED):X}u",
    ]


def _config_h(design: Design, name: str, fmi: int = 2) -> str:
    vr = _vr(design.n_ybar)
    tel = " ".join(f"X({vr[t]}, {t})" for t in spec.TELEMETRY if t != "u_cmd")
    true, false = f"fmi{fmi}True", f"fmi{fmi}False"
    return "\n".join([
        f"/* {name}: what fmi{fmi}_cs.c needs to know of the design; written by aofc_rt.fmu. */",
        "#pragma once",
        f'#include "{name}.h"',
        f"#define AOFC_FMU_NAME {name}",
        f'#define AOFC_FMU_{"GUID" if fmi == 2 else "TOKEN"} "{guid(design)}"',
        f"#define AOFC_FMU_DT {design.dt.hex()} /* {design.dt!r} s */",
        f"#define AOFC_FMU_NN_DEFAULT {true if design.params['adaptive'] else false}",
        f"#define AOFC_FMU_VR_TIME {vr['time']}u",
        "#define AOFC_FMU_Y_COM_START 0.0",
        "#define AOFC_FMU_Y_START 0.0",
        f"#define AOFC_FMU_VR_Y_COM {vr['y_com']}u",
        f"#define AOFC_FMU_VR_Y {vr['y']}u",
        "#define AOFC_FMU_VR_YBAR 3u",
        f"#define AOFC_FMU_VR_NN_ENGAGED {vr['nn_engaged']}u",
        f"#define AOFC_FMU_VR_U_CMD {vr['u_cmd']}u",
        f"#define AOFC_FMU_VR_STATUS {vr['status']}u",
        "/* The Real outputs besides u_cmd: X(value reference, NAME_telemetry_t field). */",
        f"#define AOFC_FMU_TELEMETRY(X) {tel}",
        *_held_bounds(design),
        "",
    ])


# ---- an FMU of several channels (fmu_template/fmu_channels.h over aofc_rt.c_api.generate_channels)

#: Channel i's value references: _CH_STRIDE * (i + 1) + the single-channel FMU's (fmu_channels.h).
_CH_STRIDE = 1000


def _check_designs(designs, name: str | None = None) -> tuple[Design, ...]:
    """The designs of an FMU of several channels, refused as generate_channels refuses them (no
    design, designs of different dt, a design Controller refuses: ValueError naming the field)."""
    if isinstance(designs, (Design, str, bytes)) or not isinstance(designs, Sequence):
        raise TypeError(f"designs: must be a Design or a sequence of them, got {type(designs).__name__}")
    c_api.generate_channels(designs, "aofc_fmu" if name is None else name)
    return tuple(designs)


def _channels_vr(designs: Sequence[Design]) -> dict[str, int]:
    refs = {"time": 0}
    for i, d in enumerate(designs):
        refs.update({f"{k}_{i}": _CH_STRIDE * (i + 1) + v for k, v in _vr(d.n_ybar).items() if k != "time"})
    return refs


def _channels_texts(designs: Sequence[Design]) -> list[str]:
    return [_design_text(d) for d in designs]


def _channels_sha256(designs: Sequence[Design]) -> str:
    h = hashlib.sha256()
    for i, text in enumerate(_channels_texts(designs)):
        h.update(f"channel {i}\n".encode("ascii") + text.encode("ascii"))
    return h.hexdigest()


def _channels_guid(designs: Sequence[Design]) -> str:
    return "{" + str(uuid.UUID(bytes=bytes.fromhex(_channels_sha256(designs))[:16])) + "}"


def _channels_id(designs: Sequence[Design]) -> str:
    """16 hex digits naming the designs in channel order (the FMU's version and its state's id)."""
    return hashlib.sha256(" ".join(c_api.design_id(d) for d in designs).encode("ascii")).hexdigest()[:16]


def _channels_description(designs: Sequence[Design], name: str, fmi: int) -> str:
    vr = _channels_vr(designs)
    rows = []
    for i, d in enumerate(designs):
        rows += [(f"{vname}_{i}", typ, causality, variability, unit, f"channel {i}: {doc}", st)
                 for vname, typ, causality, variability, unit, doc, st in _rows(d)]
    units = sorted({row[4] for row in rows if row[4]} | {"1"})
    did, dt = _channels_id(designs), designs[0].dt
    listing = "; ".join(f"channel {i}: id {c_api.design_id(d)}, (r, n_c, n_ybar, n1, n2) = {d.dims}"
                        for i, d in enumerate(designs))
    desc = (f"aofc_rt adaptive output-feedback controller of {len(designs)} channels at one rate, {name} (id {did}; "
            f"{listing}; dt = {dt!r} s = {1.0 / dt:.6g} Hz, design texts SHA-256 {_channels_sha256(designs)}); "
            "each channel is its design's controller (aofc_rt.MultiController); doStep samples the inputs at the "
            "start of the step and holds the outputs over it; the step size must be dt")
    guid_ = _channels_guid(designs)
    if fmi == 3:
        return _model_description3(name, guid_, did, dt, vr, rows, units, desc)
    return _model_description2(name, guid_, did, dt, vr, rows, units, desc)


def _channels_config_h(designs: Sequence[Design], name: str, fmi: int) -> str:
    vr = _vr(0)  # the single-channel references of everything but ybar_k (3 + k - 1)
    tel = " ".join(f"X({vr[t]}, {t})" for t in spec.TELEMETRY if t != "u_cmd")
    true, false = f"fmi{fmi}True", f"fmi{fmi}False"
    bounds = [dict(line.split(None, 2)[1:] for line in _held_bounds(d) if line.startswith("#define"))
              for d in designs]

    def each(key: str) -> str:
        return f"#define AOFC_FMU_{key}_EACH {{{', '.join(b['AOFC_FMU_' + key].split(' /*')[0] for b in bounds)}}}"

    return "\n".join([
        f"/* {name}: what fmi{fmi}_cs.c needs to know of the {len(designs)} channels' designs; written by "
        "aofc_rt.fmu. */",
        "#pragma once",
        f'#include "{name}.h"',
        f"#define AOFC_FMU_CHANNELS {len(designs)}",
        f"#define AOFC_FMU_NAME {name}",
        f'#define AOFC_FMU_{"GUID" if fmi == 2 else "TOKEN"} "{_channels_guid(designs)}"',
        f'#define {name}_DESIGN_ID "{_channels_id(designs)}" /* the designs, in channel order */',
        f"#define AOFC_FMU_DT {designs[0].dt.hex()} /* {designs[0].dt!r} s */",
        "#define AOFC_FMU_NN_DEFAULT_EACH {" + ", ".join(true if d.params["adaptive"] else false for d in designs)
        + "}",
        f"#define AOFC_FMU_VR_STRIDE {_CH_STRIDE}u",
        f"#define AOFC_FMU_VR_TIME {vr['time']}u",
        "#define AOFC_FMU_Y_COM_START 0.0",
        "#define AOFC_FMU_Y_START 0.0",
        "/* Channel i's value reference: AOFC_FMU_VR_STRIDE * (i + 1) + these. */",
        f"#define AOFC_FMU_VR_Y_COM {vr['y_com']}u",
        f"#define AOFC_FMU_VR_Y {vr['y']}u",
        "#define AOFC_FMU_VR_YBAR 3u",
        f"#define AOFC_FMU_VR_NN_ENGAGED {vr['nn_engaged']}u",
        f"#define AOFC_FMU_VR_U_CMD {vr['u_cmd']}u",
        f"#define AOFC_FMU_VR_STATUS {vr['status']}u",
        "/* The Real outputs besides u_cmd: X(value reference, NAME_telemetry_t field). */",
        f"#define AOFC_FMU_TELEMETRY(X) {tel}",
        "/* Each channel's held-output bounds (fmu_common.h's, one entry per channel). */",
        *[each(k) for k in ("Y_RM_MAX", "E_MAX", "V_MAX", "U_HAT_MAX", "HEDGE", "HEDGE_GAIN", "FILTERED",
                            "COMPOSITE")],
        f"#define AOFC_FMU_STATUS_BITS {bounds[0]['AOFC_FMU_STATUS_BITS']}",
        f"#define AOFC_FMU_STATUS_NOT_INITIALISED {bounds[0]['AOFC_FMU_STATUS_NOT_INITIALISED']}",
        "#define AOFC_FMU_U_LAST_EACH(k) {" + ", ".join(f"(k)->ch{i}.u_last" for i in range(len(designs))) + "}",
        "",
    ])


def _build_channels_so(designs: Sequence[Design], name: str, work: Path, fmi: int) -> Path:
    core, eigen = _include_dirs()
    files = c_api.generate_channels(designs, name)
    for fname, text in files.items():
        (work / fname).write_text(text, encoding="utf-8")
    (work / "aofc_fmu_config.h").write_text(_channels_config_h(designs, name, fmi), encoding="ascii")
    cc, cxx = os.environ.get("CC", "gcc"), os.environ.get("CXX", "g++")
    wrapper = f"fmi{fmi}_cs"
    objs = []
    for fname in files:
        if fname.endswith(".cpp"):
            obj = f"{fname[:-4]}_api.o"
            _run([cxx, *CXXFLAGS, "-I", str(work), "-I", str(core), "-isystem", str(eigen), "-c", fname, "-o", obj],
                 work)
            objs.append(obj)
    _run([cc, *CFLAGS, "-I", str(work), "-c", f"{name}.c", "-o", f"{name}_multi.o"], work)
    _run([cc, *CFLAGS, "-I", str(work), "-c", str(_TEMPLATE / f"{wrapper}.c"), "-o", f"{wrapper}.o"], work)
    so = work / f"{name}.so"
    _run([cxx, "-fPIC", f"{wrapper}.o", f"{name}_multi.o", *objs, "-o", so.name, *_LDFLAGS], work)
    return so


def _find(what: str, env: str, candidates: list[Path], probe: str) -> Path:
    if os.environ.get(env):
        candidates = [Path(os.environ[env])]
    for d in candidates:
        if (d / probe).is_file():
            return d
    raise RuntimeError(f"fmu: {what} not found (looked for {probe} in {', '.join(map(str, candidates))}; "
                       f"set {env})")


def _include_dirs() -> list[Path]:
    here = Path(__file__).resolve().parent
    core = _find("the aofc core headers", "AOFC_INCLUDE_DIR", [here / "include", here.parents[1] / "cpp" / "include"],
                 "aofc/aofc.hpp")
    eigen = _find("Eigen 3 (Debian: libeigen3-dev)", "EIGEN3_INCLUDE_DIR",
                  [Path("/usr/include/eigen3"), Path("/usr/local/include/eigen3")], "Eigen/Core")
    return [core, eigen]


def _run(cmd: list[str], cwd: Path) -> None:
    # Without the caller's LD_PRELOAD: a sanitizer runtime preloaded into Python would run inside gcc.
    env = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
    p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=env)
    if p.returncode != 0:
        raise RuntimeError(f"fmu: build failed: {' '.join(cmd)}\n{p.stdout}{p.stderr}")


def _build_so(design: Design, name: str, work: Path, fmi: int = 2) -> Path:
    core, eigen = _include_dirs()
    for fname, text in c_api.generate(design, name).items():
        (work / fname).write_text(text, encoding="utf-8")
    (work / "aofc_fmu_config.h").write_text(_config_h(design, name, fmi), encoding="ascii")
    cc, cxx = os.environ.get("CC", "gcc"), os.environ.get("CXX", "g++")
    wrapper = f"fmi{fmi}_cs"  # includes fmi{fmi}_decl.h beside it
    _run([cxx, *CXXFLAGS, "-I", str(work), "-I", str(core), "-isystem", str(eigen), "-c", f"{name}.cpp",
          "-o", f"{name}_api.o"], work)
    _run([cc, *CFLAGS, "-I", str(work), "-c", str(_TEMPLATE / f"{wrapper}.c"), "-o", f"{wrapper}.o"], work)
    so = work / f"{name}.so"
    _run([cxx, "-fPIC", f"{wrapper}.o", f"{name}_api.o", "-o", so.name, *_LDFLAGS], work)
    return so


def _zip_write(z: zipfile.ZipFile, arcname: str, data: bytes, mode: int = 0o644) -> None:
    info = zipfile.ZipInfo(arcname, date_time=(1980, 1, 1, 0, 0, 0))  # reproducible archives
    info.external_attr = mode << 16
    info.compress_type = zipfile.ZIP_DEFLATED
    z.writestr(info, data)


def fmu(design, name, path, fmi=2):
    """Write a co-simulation FMU of ``design`` to ``path``.

    Parameters
    ----------
    design : aofc_rt.design.Design or sequence of them
        Refused (ValueError ``field: condition``) as ``Controller(design)`` refuses it. A sequence:
        an FMU of that many channels (channel i ``design[i]``), refused as
        :func:`aofc_rt.c_api.generate_channels` refuses it (``designs: must hold at least one
        design``, ``designs[i].dt: ...`` for designs of different rates).
    name : str
        A C identifier (as :func:`aofc_rt.export.write` takes it): the model name, the
        ``modelIdentifier`` and ``binaries/linux64/NAME.so`` (FMI 3: ``binaries/x86_64-linux/NAME.so``).
    path : str or os.PathLike
        The ``.fmu`` file, in an existing folder, not itself a folder; written to a temporary name
        beside it and renamed (nothing left on an error), with the mode 0666 less the umask.
    fmi : {2, 3}
        The FMI version: 2 (FMI 2.0 co-simulation) or 3 (FMI 3.0 co-simulation).

    Returns
    -------
    str
        ``path``.

    Raises
    ------
    ValueError
        A bad design, name, ``fmi`` or ``path`` (a folder, or in no existing folder), before anything
        is built.
    RuntimeError
        No compiler, core headers or Eigen, or a failed build (with the compiler's messages).

    Notes
    -----
    Inputs ``y_com``, ``y``, ``ybar_1..n_ybar`` and the Boolean ``nn_engaged``; outputs ``u_cmd``,
    the telemetry (``e``, ``v_rm``, ``v_dc``, ``v_ad``, ``v``, ``v_h``, ``u_hat``, ``y_rm``,
    ``nn_gain``) and the Integer (FMI 3: UInt32) ``status``; FMI 3 adds the independent ``time``.
    Units from ``design.info["units"]`` (``{"y": ..., "u": ...}``) if the design records them, else
    rad. See the module docstring for the timing. Several channels: these names suffixed ``_i``
    for channel i (``y_com_0``, ``ybar_1_0``, ``u_cmd_0``, ``status_0``, ...; :func:`value_references`
    of the designs), as the module docstring says.

    Examples
    --------
    What the FMU will hold, without building it (building takes a few seconds and the compilers):

    >>> from aofc_rt import fmu, r50
    >>> d = r50.paper_design()
    >>> refs = fmu.value_references(d, fmi=3)
    >>> refs["time"], refs["y_com"], refs["y"], refs["ybar_1"]
    (0, 1, 2, 3)
    >>> fmu.model_description(d, "r50", fmi=3).splitlines()[1]
    '<fmiModelDescription fmiVersion="3.0"'
    >>> fmu.guid(d) == fmu.guid(r50.paper_design())  # the same design, the same GUID
    True

    The FMU itself (``python -m aofc_rt.export r50.design --name r50 --fmu r50.fmu`` alike):

    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as out:  # doctest: +SKIP
    ...     fmu.fmu(d, "r50", os.path.join(out, "r50.fmu"), fmi=3)
    """
    fmi = _check_fmi(fmi)
    xml = model_description(design, name, fmi)  # checks design(s) and name first
    if isinstance(design, Design):
        resources = {f"{name}.design": _design_text(design)}
    else:
        design = tuple(design)
        resources = {f"{name}_ch{i}.design": text for i, text in enumerate(_channels_texts(design))}
    path = os.fspath(path)
    out_dir = _check_path(path)
    with tempfile.TemporaryDirectory(prefix="aofc_fmu_") as tmp:
        if isinstance(design, Design):
            so = _build_so(design, name, Path(tmp), fmi)
        else:
            so = _build_channels_so(design, name, Path(tmp), fmi)
        fd, part = _create_part(out_dir)
        try:
            with os.fdopen(fd, "wb") as f, zipfile.ZipFile(f, "w") as z:
                _zip_write(z, "modelDescription.xml", xml.encode("utf-8"))
                _zip_write(z, f"binaries/{_platform(fmi)}/{name}.so", so.read_bytes(), 0o755)
                for fname, text in resources.items():
                    _zip_write(z, f"resources/{fname}", text.encode("ascii"))
            os.replace(part, path)  # refuses a folder that appeared at path meanwhile
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(part)
            raise
    return path


def _check_path(path: str) -> str:
    """The folder the FMU goes to; refused: a path that is a folder or in no existing folder."""
    if os.path.isdir(path):
        raise ValueError(f"path: {path} is a directory, not an .fmu file to write")
    out_dir = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(out_dir):
        raise ValueError(f"path: {path} is not in an existing folder ({out_dir} is not an existing folder)")
    return out_dir


def _create_part(out_dir: str) -> tuple[int, str]:
    """A new temporary file in out_dir, opened for writing, created with mode 0666 so that the
    umask (and a default ACL) decides its mode, as for any file the user creates."""
    for _ in range(100):
        part = os.path.join(out_dir, f".fmu.{secrets.token_hex(8)}.part")
        try:
            return os.open(part, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666), part
        except FileExistsError:
            continue
    raise FileExistsError(f"path: no free temporary name in {out_dir}")
