"""Code from a design: a C++ header of constant parameters and a C API for flight software.

``python -m aofc_rt.export DESIGN_FILE --name NAME --out DIR [--scalar double|float]`` (DESIGN_FILE
as :meth:`aofc_rt.design.Design.save_text` writes it), or :func:`write`, writes

- ``DIR/NAME.hpp``: ``namespace NAME { using Traits = aofc::Traits<...>; aofc::Params<Traits> params(); }``,
  every number constant data with its exact bits (hexadecimal float literals; for ``float`` the
  double rounded to nearest, as ``static_cast<float>`` rounds it), ring capacities sized to the
  design. For C++: ``aofc::Controller<NAME::Traits> c; c.init(NAME::params());``.
- ``DIR/NAME.h``: the C API (C99, usable from C++), caller-owned storage ``NAME_t``, no heap.
- ``DIR/NAME.cpp``: its implementation (C++17, ``extern "C"``, nothing thrown across it).

The parameter, checkpoint and telemetry entries come from the core's lists (``aofc_rt.spec``); the
generated code also names them through the core's macros, so a core with a new entry does not
compile against stale generated files.

``--fmu OUT.fmu [--fmi 2|3]`` instead of ``--out``, or :func:`fmu`: an FMI co-simulation FMU (:mod:`aofc_rt.fmu`).
"""
from __future__ import annotations

import argparse
import hashlib
import math
import os
import re
import sys
import tempfile
from collections.abc import Sequence

import numpy as np

from . import spec, telemetry
from .design import Design

__all__ = ["write", "generate", "fmu", "design_id", "storage_bytes", "capacities", "C_KEYWORDS", "main"]

# Names a generated NAME may not take: C and C++ keywords, and namespaces the generated code uses.
C_KEYWORDS = frozenset("""
alignas alignof and and_eq asm auto bitand bitor bool break case catch char char8_t char16_t char32_t class
compl concept const consteval constexpr constinit const_cast continue co_await co_return co_yield decltype
default delete do double dynamic_cast else enum explicit export extern false float for friend goto if inline
int long mutable namespace new noexcept not not_eq nullptr operator or or_eq private protected public
register reinterpret_cast requires restrict return short signed sizeof static static_assert static_cast
struct switch template this thread_local throw true try typedef typeid typename union unsigned using
virtual void volatile wchar_t while xor xor_eq _Alignas _Alignof _Atomic _Bool _Complex _Generic
_Imaginary _Noreturn _Static_assert _Thread_local aofc std Eigen NULL main
""".split())

_SCALARS = {"double": 8, "float": 4}
# aofc::Controller's storage: the magic word's slot and the alignment (c_api.hpp kOffset).
_OFFSET = 16
_ALIGN = 16


def _check_name(name) -> str:
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise ValueError(f"name: {name!r} is not a C identifier (letters, digits, _; not starting with a digit)")
    if name in C_KEYWORDS:
        raise ValueError(f"name: {name!r} is a C/C++ keyword or a name the generated code uses")
    if name.startswith("__") or re.match(r"_[A-Z]", name) or "__" in name:
        raise ValueError(f"name: {name!r} is reserved for the implementation (leading _X or __, or __ inside)")
    return name


def capacities(design: Design) -> tuple[int, int]:
    """The smallest ring capacities (HCAP, DCAP) ``aofc::Traits`` and ``Params::validate`` accept
    for this design: the NN history (n1, nn_spacing and both history lengths) and the delay line."""
    sz = design.sizes
    hcap = max(design.n1, design.nn_spacing, sz["len_y_hist"], sz["len_v_hist"])
    dcap = max(1, design.act_delay)
    return hcap, dcap


# AOFC_PARAMS_FILTER: the fields of aofc::FilterParams (none where FCAP = 0).
_FILTER_PARAMS = ("Phi_h", "Gamma_h", "c_h", "d_h", "Phi_F", "Gamma_F", "c_F", "gamma_c_dt")


def _eigen(n: int, s: int) -> tuple[int, int]:
    """(size, alignment) of a fixed-size Eigen matrix of n scalars of s bytes as aofc::Traits
    declares them (Eigen::DontAlign: the scalar's alignment; an empty one is 1 byte)."""
    if n == 0:
        return 1, 1
    return n * s, s


def _struct(members: Sequence[tuple[int, int]]) -> tuple[int, int]:
    off, align = 0, 1
    for size, a in members:
        off = -(-off // a) * a + size
        align = max(align, a)
    return -(-off // align) * align, align


def storage_bytes(design: Design, scalar: str = "double", lanes: bool = True) -> int:
    """Bytes of ``NAME_t``: the magic word's 16-byte slot and ``aofc::Controller<Traits>`` as laid
    out with Eigen's 16-byte alignment (exact on x86-64 and aarch64; an upper bound wherever
    alignments are smaller). ``lanes``: for a target with vector registers (the core's AOFC_LANES,
    GCC or Clang with SSE2 or NEON), which holds λ_V and g_V as pairs too; NAME.h picks by the same
    test. NAME.cpp static_asserts that the controller fits."""
    s = _SCALARS[scalar]
    sz = dict(design.sizes)
    hcap, dcap = capacities(design)

    def n(shape) -> int:
        return int(np.prod(spec.shape(shape, sz), dtype=np.int64))

    # FCAP = n_f: the filter's fields and states are the base classes FilterParams and StateFilter
    # (first in memory), empty for a paper design; so are TelemetryFilter and filter_bound_.
    n_f = design.filter_order
    filt = n_f > 0
    kinds = {"count": (4, 4), "flag": (1, 1)}
    bytes_ = {"adaptation", "filter_order"}  # std::int8_t counts
    core = [p for p in spec.PARAMS if p.name not in _FILTER_PARAMS]
    fields = [(_eigen(n(p.shape), s) if p.shape else (s, s)) for p in spec.PARAMS if p.name in _FILTER_PARAMS]
    params = _struct(([_struct(fields)] if filt else [])
                     + [(1, 1) if p.name in bytes_ else kinds[p.kind] if p.kind in kinds else (s, s) if not p.shape
                        else _eigen(n(p.shape), s) for p in core])
    bounds = _struct([(s, s)] * 4)  # aofc::StateBounds
    state = _struct(([_struct([_eigen(n_f, s), _eigen(n_f * sz["n_w"], s)])] if filt else [])
                    + [_eigen(design.r, s), _eigen(design.n_c, s), _eigen(sz["n_e"], s), _eigen(sz["n_w"], s),
                       _eigen(sz["n_mu"] * design.n2, s), _eigen(hcap, s), _eigen(hcap, s), _eigen(dcap, s),
                       (4, 4), (4, 4), (s, s), (s, s), (s, s), (1, 1)])  # aofc::State
    n_tel = len(spec.TELEMETRY) - (0 if filt else 2)  # Delta_h_hat, eps stored only with a filter
    tel = _struct([(s, s)] * n_tel + [(4, 4)])
    # + v_s_bound_, rejections_, ready_ (and v_near_ in its padding), filter_bound_; with vector
    # registers (x86-64, aarch64) also taps_ (n_v + n1 - 1 ints) after rejections_, zero_anchors_
    # (in padding), and last v_rows_ (λ_V and g_V as pairs), rows_ (linear_rows.hpp: the rows
    # over x_RM, Ê and z, two to a pair, by column), aligned to a pair, and in_max_ (2 + n_ybar)
    taps = [(4 * (sz["n_v"] + design.n1 - 1), 4)] if lanes else []
    r, n_m, n_e, n_z = design.r, sz["n_m"], sz["n_e"], sz["n_z"]
    pairs = ((2 + n_m + 1) // 2) * r + ((r + 1) // 2) * r + ((n_e + 2) // 2) * n_e + ((n_e + 1) // 2) * n_z
    packed = [(2 * sz["n_mu"] * 2 * s, 2 * s), (pairs * 2 * s, 2 * s), ((2 + design.n_ybar) * s, s)] if lanes else []
    ctl, _ = _struct([params, bounds, state, tel, (s, s), (4, 4)] + taps + [(1, 1)] + ([(s, s)] if filt else [])
                     + packed)
    return -(-(_OFFSET + ctl) // _ALIGN) * _ALIGN


def _hex(x: float, scalar: str) -> str:
    """An exact C/C++ literal of x (already representable in ``scalar``)."""
    if math.isinf(x):
        return ("-" if x < 0 else "") + ("std::numeric_limits<Scalar>::infinity()")
    h = float(x).hex()
    if scalar == "float":
        m = re.fullmatch(r"(-?0x[01])\.?([0-9a-f]*)p([+-]\d+)", h)
        assert m, h
        frac = m.group(2).rstrip("0")
        return f"{m.group(1)}{'.' + frac if frac else ''}p{m.group(3)}f"
    return h


def _values(design: Design, scalar: str) -> dict[str, np.ndarray]:
    out = {}
    for p in spec.PARAMS:
        a = np.asarray(design.params[p.name], dtype=np.float64).reshape(-1)
        if scalar == "float" and p.kind in ("real", "bound"):
            with np.errstate(over="ignore"):
                f = a.astype(np.float32).astype(np.float64)  # round to nearest, as static_cast<float>
            if p.kind == "real" and not np.all(np.isfinite(f)):
                raise ValueError(f"{p.name}: a value beyond the float range (|x| > 3.4e38)")
            a = f
        out[p.name] = a
    return out


def _version() -> str:
    from . import __version__
    return __version__


def _hpp(design: Design, name: str, scalar: str, source: str) -> str:
    r, n_c, n_ybar, n1, n2 = design.dims
    sz = design.sizes
    hcap, dcap = capacities(design)
    vals = _values(design, scalar)
    lines = [
        f"// {name}: the controller of design {source}, generated by aofc_rt.export {_version()}. Do not edit;",
        "// regenerate from the design. Every number is constant data with the design's exact bits",
        f"// ({'hexadecimal literals' if scalar == 'double' else 'the doubles rounded to nearest float'});"
        " nothing is read at run time.",
        f"// C++: aofc::Controller<{name}::Traits> c; c.init({name}::params());  C: {name}.h.",
        "#pragma once",
        "",
        "#include <limits>",
        "",
        "#include <aofc/c_api.hpp>",
        "#include <aofc/params.hpp>",
        "",
        f"namespace {name} {{",
        "",
        f"// r, n_c, n_ybar, n1, n2 = {r}, {n_c}, {n_ybar}, {n1}, {n2}. HCAP = {hcap}: n1, nn_spacing = "
        f"{design.nn_spacing} and the NN histories ({sz['len_v_hist']} v, {sz['len_y_hist']} y);",
        f"// DCAP = {dcap}: the actuator model delay line (act_delay = {design.act_delay}); FCAP = "
        f"{design.filter_order}: the Delta_h estimate's filter order (adaptation {design.adaptation!r}).",
        f"using Traits = aofc::Traits<{r}, {n_c}, {n_ybar}, {n1}, {n2}, {hcap}, {dcap}, {scalar}, "
        f"{design.filter_order}>;",
        "using Scalar = Traits::Scalar;",
        "",
        f"constexpr double dt = {float(design.dt).hex()};  // sample period [s] ({1.0 / design.dt:.6g} Hz)",
        "",
        "// The parameters in AOFC_PARAMS order, matrices row-major; an empty one is a length-1 placeholder.",
        "namespace data {",
    ]
    for p in spec.PARAMS:
        a = vals[p.name]
        if p.kind == "count":
            lines.append(f"inline constexpr int {p.name} = {int(a[0])};")
        elif p.kind == "flag":
            lines.append(f"inline constexpr bool {p.name} = {'true' if a[0] else 'false'};")
        elif not p.shape:
            lines.append(f"inline constexpr Scalar {p.name} = {_hex(float(a[0]), scalar)};")
        else:
            shape = spec.shape(p.shape, sz)
            body = ", ".join(_hex(float(x), scalar) for x in a) if a.size else "0"
            lines.append(f"inline constexpr Scalar {p.name}[{max(a.size, 1)}] = {{{body}}};  // {shape}")
    lines += [
        "}  // namespace data",
        "",
        "// The parameters for aofc::Controller<Traits>::init (every field through AOFC_PARAMS).",
        "AOFC_COLD inline aofc::Params<Traits> params() noexcept {",
        "    aofc::Params<Traits> p;",
        f"#define {name.upper()}_LOAD(field, kind, type, shape, doc) aofc::c_api::load(data::field, p.field);",
        f"    AOFC_PARAMS({name.upper()}_LOAD)",
        f"#undef {name.upper()}_LOAD",
        "    return p;",
        "}",
        "",
        f"}}  // namespace {name}",
        "",
    ]
    return "\n".join(lines)


def _c_decl(entry_shape: tuple[str, ...], sz) -> str:
    """A checkpoint entry's C declarator: a "1" entry is a scalar, a vector an array (length 1 if empty)."""
    shape = spec.shape(entry_shape, sz)
    if entry_shape == ("1",):
        return ""
    if len(shape) == 2 and shape[0] * shape[1] > 0:
        return f"[{shape[0]}][{shape[1]}]"
    if len(shape) == 2:
        return "[1]"
    return f"[{max(shape[0], 1)}]"


def _h(design: Design, name: str, scalar: str, source: str) -> str:
    r, n_c, n_ybar, n1, n2 = design.dims
    sz = design.sizes
    hcap, dcap = capacities(design)
    guard = f"AOFC_GENERATED_{name}_H"
    P = name  # prefix of every C name
    consts = [("R", r), ("N_C", n_c), ("N_YBAR", n_ybar), ("N1", n1), ("N2", n2)]
    consts += [(k.upper(), sz[k]) for k in ("n_m", "n_e", "n_z", "n_v", "n_mu", "n_w", "len_v_hist", "len_y_hist")]
    consts += [("NN_SPACING", design.nn_spacing), ("ACT_DELAY", design.act_delay), ("HCAP", hcap), ("DCAP", dcap),
               ("N_F", design.filter_order)]
    out = [
        f"/* {name}: C API of the controller of design {source}, generated by aofc_rt.export {_version()}.",
        "   Do not edit; regenerate from the design. C99 (C11 or C++ for the storage's alignment), no heap:",
        f"   the caller owns every object. Implemented in {name}.cpp (C++17, nothing thrown across it).",
        "",
        f"     static {P}_t ctl;                       (static storage: no stack, no heap)",
        f"     if ({P}_init(&ctl) != {P}_OK) ...        (0 when the parameters are valid)",
        f"     u = {P}_step(&ctl, y_com, y, ybar);      (ybar: {P}_N_YBAR values, NULL if none)",
        "",
        "   Every function accepts NULL pointers and a NAME_t that init never saw: it then changes nothing",
        f"   and returns {P}_E_NULL_POINTER or {P}_E_NOT_INITIALISED (a command of 0, status NOT_INITIALISED). */",
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        "#include <stddef.h>",
        "#include <stdint.h>",
        "",
        "#ifdef __cplusplus",
        'extern "C" {',
        f"#define {P}_NOEXCEPT_ noexcept",
        "#else",
        f"#define {P}_NOEXCEPT_",
        "#endif",
        "",
        "/* Dimensions (aofc::dims), history lengths and ring capacities of this design. */",
    ]
    out += [f"#define {P}_{k} {v}" for k, v in consts]
    out += [
        f"#define {P}_DT {float(design.dt).hex()} /* sample period [s] ({1.0 / design.dt:.6g} Hz) */",
        f'#define {P}_DESIGN_ID "{design_id(design)}" /* aofc_rt.export.design_id: SHA-256 of the design */',
        "",
        f"typedef {scalar} {P}_real;",
        "",
        f"/* Opaque storage of one controller (aofc::Controller<{name}::Traits>), aligned to {P}_STORAGE_ALIGN. */",
        "#if (defined(__SSE2__) || defined(__ARM_NEON)) && defined(__GNUC__) /* the core's AOFC_LANES */",
        f"#define {P}_STORAGE_BYTES {storage_bytes(design, scalar)}",
        "#else",
        f"#define {P}_STORAGE_BYTES {storage_bytes(design, scalar, lanes=False)}",
        "#endif",
        f"#define {P}_STORAGE_ALIGN {_ALIGN}",
        "#if defined(__cplusplus)",
        f"#define {P}_ALIGNED_ alignas({_ALIGN})",
        "#elif defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L",
        f"#define {P}_ALIGNED_ _Alignas({_ALIGN})",
        "#elif defined(__GNUC__)",
        f"#define {P}_ALIGNED_ __attribute__((aligned({_ALIGN})))",
        "#else",
        f'#error "{name}.h: no way known to align {P}_t; compile as C11 or C++"',
        "#endif",
        f"typedef struct {{ {P}_ALIGNED_ unsigned char opaque[{P}_STORAGE_BYTES]; }} {P}_t;",
        "",
        "/* Return codes: aofc::Result's values, and one for a null pointer. */",
        f"#define {P}_OK 0",
        f"#define {P}_E_NONFINITE 1       /* a value is NaN or +-Inf */",
        f"#define {P}_E_OUT_OF_RANGE 2    /* a value is outside its valid range */",
        f"#define {P}_E_CAPACITY 3        /* delay or NN history longer than the compiled capacity */",
        f"#define {P}_E_NOT_INITIALISED 4 /* init never ran on this storage, or refused the parameters */",
        f"#define {P}_E_MISMATCH 5        /* a checkpoint taken under another nn_spacing or act_delay */",
        f"#define {P}_E_NULL_POINTER (-1)",
        "",
        "/* Status bits of a step (aofc::Status); any of REJECTED: the last valid command was returned. */",
    ]
    for st_name, st in spec.Status.__members__.items():  # every bit, then REJECTED (their union)
        out.append(f"#define {P}_STATUS_{st_name} 0x{int(st):X}u")
    out += [
        "",
        "/* The signals of the last step (AOFC_TELEMETRY, then the status bits). */",
        "typedef struct {",
        f"    {P}_real {', '.join(spec.TELEMETRY)};",
        "    uint32_t status;",
        f"}} {P}_telemetry_t;",
        "",
        "/* A checkpoint, aofc::Checkpoint's entries in AOFC_CHECKPOINT order (histories newest first,",
        "   matrices row-major), then the nn_spacing and act_delay it was taken under. An entry of size",
        "   0 for this design is a length-1 placeholder (C has no empty arrays): saved as 0, ignored on",
        "   restore. The same entries, names and order as the Python Controller.state() dict. */",
        "typedef struct {",
    ]
    for e in spec.STATE:
        empty = int(np.prod(spec.shape(e.shape, sz))) == 0
        note = "  /* size 0 here: placeholder */" if empty else ""
        out.append(f"    {P}_real {e.name}{_c_decl(e.shape, sz)};{note}")
    out += [
        "    int32_t nn_spacing, act_delay;",
        f"}} {P}_checkpoint_t;",
        "",
        f"/* Telemetry frames ({name}_frame): fixed, versioned, little-endian; aofc_rt.telemetry.decode reads them. */",
        f"#define {P}_FRAME_BYTES {telemetry.FRAME_BYTES}",
        f"#define {P}_FRAME_VERSION {telemetry.VERSION}",
        "",
        "/* 0 when the parameters are valid, else the code (the storage then refuses every call). */",
        f"int {P}_init({P}_t *c) {P}_NOEXCEPT_;",
        f"/* One sample -> the actuator command; ybar: {P}_N_YBAR values (NULL if none; NULL with",
        f"   {P}_N_YBAR > 0 reads as NaN and the sample is rejected). */",
        f"{P}_real {P}_step({P}_t *c, {P}_real y_com, {P}_real y, const {P}_real *ybar) {P}_NOEXCEPT_;",
        f"uint32_t {P}_status(const {P}_t *c) {P}_NOEXCEPT_; /* the status bits of the last step */",
        f"void {P}_telemetry(const {P}_t *c, {P}_telemetry_t *out) {P}_NOEXCEPT_;",
        f"void {P}_engage({P}_t *c, int on) {P}_NOEXCEPT_; /* NN in (on != 0) or out: its share ramps, no jump */",
        f"void {P}_reset({P}_t *c) {P}_NOEXCEPT_; /* back to the initial state */",
        f"int {P}_save(const {P}_t *c, {P}_checkpoint_t *out) {P}_NOEXCEPT_; /* 0, or a code */",
        f"int {P}_restore({P}_t *c, const {P}_checkpoint_t *in) {P}_NOEXCEPT_; /* 0, or the refusal's code */",
        f"/* The last step's telemetry frame with sequence counter seq into buf: returns {P}_FRAME_BYTES,",
        f"   or 0 (nothing written) if c or buf is NULL, init never ran, or cap < {P}_FRAME_BYTES. */",
        f"size_t {P}_frame(const {P}_t *c, uint32_t seq, unsigned char *buf, size_t cap) {P}_NOEXCEPT_;",
        "",
        "#ifdef __cplusplus",
        "}",
        "#endif",
        f"#endif /* {guard} */",
        "",
    ]
    return "\n".join(out)


def _cpp(design: Design, name: str, scalar: str, source: str) -> str:
    P = name
    return f"""// {name}: the C API of {name}.h over aofc::Controller<{name}::Traits>, generated by aofc_rt.export
// {_version()} from design {source}. Do not edit. No heap (placement new into the caller's storage),
// nothing thrown (every function noexcept), NULL pointers refused.
#include "{name}.h"

#include <cstdint>
#include <type_traits>

#include <aofc/aofc.hpp>
#include <aofc/c_api.hpp>
#include <aofc/frame.hpp>

#include "{name}.hpp"

namespace {{
using T = {name}::Traits;
using Ctl = aofc::Controller<T>;
namespace api = aofc::c_api;
static_assert(api::storage_bytes<T>() <= {P}_STORAGE_BYTES, "{P}_STORAGE_BYTES too small for the controller");
static_assert(alignof(Ctl) <= {P}_STORAGE_ALIGN && api::kOffset % alignof(Ctl) == 0, "{P}_t alignment");
static_assert(alignof({P}_t) == {P}_STORAGE_ALIGN, "{P}_t alignment");
static_assert(std::is_same<{P}_real, T::Scalar>::value, "{P}_real");
static_assert(aofc::frame::kBytes == {P}_FRAME_BYTES && aofc::frame::kVersion == {P}_FRAME_VERSION, "frame layout");
static_assert({P}_N_YBAR == T::n_ybar && {P}_HCAP == T::hcap && {P}_DCAP == T::dcap && {P}_N_F == T::fcap,
              "dimensions");
static_assert(int(aofc::Result::kNonFinite) == {P}_E_NONFINITE &&
              int(aofc::Result::kOutOfRange) == {P}_E_OUT_OF_RANGE && int(aofc::Result::kCapacity) == {P}_E_CAPACITY &&
              int(aofc::Result::kNotInitialised) == {P}_E_NOT_INITIALISED &&
              int(aofc::Result::kMismatch) == {P}_E_MISMATCH && api::kNullPointer == {P}_E_NULL_POINTER,
              "return codes");
static_assert({P}_STATUS_NOT_INITIALISED == aofc::kNotInitialised && {P}_STATUS_REJECTED == aofc::kRejected,
              "status bits");

Ctl* get({P}_t* c) noexcept {{ return c != nullptr ? api::get<T>(c->opaque) : nullptr; }}
const Ctl* get(const {P}_t* c) noexcept {{ return c != nullptr ? api::get<T>(c->opaque) : nullptr; }}
}}  // namespace

extern "C" {{

AOFC_COLD int {P}_init({P}_t* c) noexcept {{
    if (c == nullptr) return {P}_E_NULL_POINTER;
    return static_cast<int>(api::construct<T>(c->opaque)->init({name}::params()).result);
}}

{P}_real {P}_step({P}_t* c, {P}_real y_com, {P}_real y, const {P}_real* ybar) noexcept {{
    Ctl* k = get(c);
    return k != nullptr ? k->step(y_com, y, api::ybar_of<T>(ybar)) : {P}_real(0);
}}

uint32_t {P}_status(const {P}_t* c) noexcept {{
    const Ctl* k = get(c);
    return k != nullptr ? static_cast<uint32_t>(k->telemetry().status) : uint32_t({P}_STATUS_NOT_INITIALISED);
}}

void {P}_telemetry(const {P}_t* c, {P}_telemetry_t* out) noexcept {{
    if (out == nullptr) return;
    const Ctl* k = get(c);
    Ctl::Tel none;
    none.status = aofc::kNotInitialised;
    api::telemetry(k != nullptr ? k->telemetry() : none, *out);
}}

void {P}_engage({P}_t* c, int on) noexcept {{
    if (Ctl* k = get(c)) k->engage(on != 0);
}}

void {P}_reset({P}_t* c) noexcept {{
    if (Ctl* k = get(c)) k->reset();
}}

int {P}_save(const {P}_t* c, {P}_checkpoint_t* out) noexcept {{
    if (c == nullptr || out == nullptr) return {P}_E_NULL_POINTER;
    const Ctl* k = get(c);
    if (k == nullptr || !k->ready()) return {P}_E_NOT_INITIALISED;
    api::save(*k, *out);
    return {P}_OK;
}}

int {P}_restore({P}_t* c, const {P}_checkpoint_t* in) noexcept {{
    if (c == nullptr || in == nullptr) return {P}_E_NULL_POINTER;
    Ctl* k = get(c);
    if (k == nullptr) return {P}_E_NOT_INITIALISED;
    return api::restore(*k, *in);
}}

size_t {P}_frame(const {P}_t* c, uint32_t seq, unsigned char* buf, size_t cap) noexcept {{
    const Ctl* k = get(c);
    return k != nullptr ? aofc::frame::write(*k, seq, buf, cap) : 0;
}}

}}  // extern "C"
"""


def design_id(design: Design) -> str:
    """The first 16 hex digits of the SHA-256 of the dimensions and every parameter's bits: the
    same design gives the same generated text, and a flight log can name the design it flew."""
    h = hashlib.sha256(repr((design.dims, design.nn_spacing, design.act_delay, design.dt)).encode())
    for p in spec.PARAMS:
        h.update(np.ascontiguousarray(design.params[p.name], dtype="<f8").tobytes())
    return h.hexdigest()[:16]


def generate(design: Design, name: str, scalar: str = "double") -> dict[str, str]:
    """The generated files' text, ``{"NAME.hpp": ..., "NAME.h": ..., "NAME.cpp": ...}``, without
    writing anything; the same checks as :func:`write`."""
    if not isinstance(design, Design):
        raise TypeError(f"design: must be an aofc_rt.design.Design, got {type(design).__name__}")
    _check_name(name)
    if scalar not in _SCALARS:
        raise ValueError(f"scalar: must be 'double' or 'float', got {scalar!r}")
    from .reference import validate
    validate(design)  # refused here as Controller(design) refuses it: "field: condition"
    source = f"{design_id(design)} ((r, n_c, n_ybar, n1, n2) = {design.dims})"
    return {f"{name}.hpp": _hpp(design, name, scalar, source), f"{name}.h": _h(design, name, scalar, source),
            f"{name}.cpp": _cpp(design, name, scalar, source)}


def write(design, name, out_dir, scalar="double"):
    """Write ``NAME.hpp``, ``NAME.h`` and ``NAME.cpp`` for ``design`` into ``out_dir``.

    Parameters
    ----------
    design : aofc_rt.design.Design
        Any dimensions; refused (ValueError ``field: condition``) as ``Controller(design)`` refuses it.
    name : str
        A C identifier, not a C/C++ keyword: the namespace, the file names and the C prefix.
    out_dir : str or os.PathLike
        Created if missing. Files whose text is unchanged are left untouched (build tools see no
        change); each file is written to a temporary name and renamed, and nothing is written
        unless every check passed.
    scalar : {"double", "float"}
        ``NAME_real`` and ``Traits::Scalar``. float: each number rounded to nearest float.

    Returns
    -------
    list of str
        The paths of the three files.

    Examples
    --------
    >>> import tempfile
    >>> from aofc_rt import r50, export
    >>> paths = export.write(r50.paper_design(), "r50", tempfile.mkdtemp())
    >>> [p.rsplit("/", 1)[-1] for p in paths]
    ['r50.hpp', 'r50.h', 'r50.cpp']
    """
    files = generate(design, name, scalar)
    return _write_files(files, out_dir)


def _write_files(files: dict[str, str], out_dir) -> list[str]:
    out_dir = os.fspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    paths = []
    for fname, text in files.items():
        path = os.path.join(out_dir, fname)
        paths.append(path)
        try:
            with open(path, encoding="ascii") as f:
                if f.read() == text:
                    continue
        except (OSError, UnicodeDecodeError):
            pass
        fd, tmp = tempfile.mkstemp(prefix=f".{fname}.", dir=out_dir)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
            os.replace(tmp, path)
        except BaseException:
            os.unlink(tmp)
            raise
    return paths


def fmu(design, name, path, fmi=2):
    """Write an FMI co-simulation FMU of ``design`` to ``path``; see :func:`aofc_rt.fmu.fmu`."""
    from .fmu import fmu as _fmu
    return _fmu(design, name, path, fmi=fmi)


def main(argv: Sequence[str] | None = None) -> int:
    """The command line; returns the exit status (0, or 1 with a one-line message on stderr)."""
    ap = argparse.ArgumentParser(prog="python -m aofc_rt.export", description=__doc__.split("\n")[0])
    ap.add_argument("design_file", help="a design file, as Design.save_text writes it")
    ap.add_argument("--name", required=True, help="C identifier: namespace, file names and C prefix")
    dest = ap.add_mutually_exclusive_group(required=True)
    dest.add_argument("--out", help="output directory (created if missing)")
    dest.add_argument("--fmu", help="write an FMI co-simulation FMU to this file instead (aofc_rt.fmu)")
    ap.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version of --fmu (2: FMI 2.0, 3: FMI 3.0)")
    ap.add_argument("--scalar", choices=sorted(_SCALARS), default="double")
    args = ap.parse_args(argv)
    try:
        _check_name(args.name)
        design = Design.load_text(args.design_file)
        if args.fmu is not None:
            if args.scalar != "double":
                raise ValueError("--scalar: an FMU is built in double (FMI Reals are double)")
            paths = [fmu(design, args.name, args.fmu, fmi=args.fmi)]
        else:
            files = generate(design, args.name, args.scalar)
            paths = _write_files(files, args.out)
    except (ValueError, OSError, RuntimeError) as exc:
        print(f"aofc_rt.export: error: {exc}", file=sys.stderr)
        return 1
    print(" ".join(paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
