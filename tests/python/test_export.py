"""Code from a design (aofc_rt.export) and telemetry frames (aofc_rt.telemetry): the generated C API,
compiled with gcc/g++ as a flight project would, replays a recorded input stream and every
command, status, telemetry value, frame and checkpoint equals the NumPy reference (and the C++
Python module where it compiles the dimensions) bit for bit; in float, equals a direct C++ build
fed by cpp/tools/design_file.hpp byte for byte. Bad design files and names are refused.
"""
from __future__ import annotations

import contextlib
import hashlib
import io
import os
import re
import shutil
import subprocess
import sys
import types
import zlib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from conftest import bits

import aofc_rt
from aofc_rt import c_api, export, r50, reference, spec, telemetry
from aofc_rt.design import Design, random_design

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "tests" / "export"
INCLUDE = ROOT / "cpp" / "include"
EIGEN = Path("/usr/include/eigen3")
CFLAGS = ["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic"]
# The project's warning flags, bit-exactness (-ffp-contract=off, baseline ISA) and a flight
# computer's -fno-exceptions -fno-rtti.
CXXFLAGS = ["-std=c++17", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion", "-Werror",
            "-ffp-contract=off", "-fno-fast-math", "-fno-exceptions", "-fno-rtti", "-O2"]

STEP, ENGAGE, SAVE, RESTORE_SLOT, RESTORE_DATA, RESET = 1, 2, 3, 4, 5, 6

# (name, dims or None for the R-50 design). Dims the module compiles and ones it does not,
# n_c = 0 and n_ybar = 0 (placeholders in the checkpoint struct) among them.
COMPILED = set(aofc_rt.instantiations())
# r50_composite, r50_observer: the other laws (FCAP = the filter's order, its states in the struct).
CASES = [("r50", None), ("r50_composite", None), ("r50_observer", None),
         ("c2_1_1_3_4", (2, 1, 1, 3, 4)), ("c1_0_0_2_3", (1, 0, 0, 2, 3)),
         ("u1_0_0_3_2", (1, 0, 0, 3, 2)), ("u2_2_0_4_3", (2, 2, 0, 4, 3)), ("u5_1_3_7_2", (5, 1, 3, 7, 2))]


def test_cases_cover_dims_the_module_lacks():
    dims = [d for _, d in CASES if d is not None]
    assert any(d in COMPILED for d in dims) and sum(d not in COMPILED for d in dims) >= 3


def _design(name: str, dims) -> Design:
    if dims is None:
        return r50.paper_design(adaptation=name.partition("_")[2] or "paper")
    seed = int(hashlib.sha256(name.encode()).hexdigest()[:8], 16)
    return random_design(np.random.default_rng(seed), *dims)


# ---- building -------------------------------------------------------------------------------
def _run(cmd, cwd):
    p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    assert p.returncode == 0, f"{' '.join(map(str, cmd))}\n{p.stdout}\n{p.stderr}"


def _build(work: Path, name: str, design: Design, scalar: str) -> Path:
    """The generated files and the replay program (one C++ compile: NAME.cpp inside probe.cpp)."""
    gen = work / "gen"
    export.write(design, name, gen, scalar=scalar)
    design.save_text(work / f"{name}.design")
    inc = ["-I", str(gen), "-I", str(INCLUDE), "-isystem", str(EIGEN)]
    names = [f"-DAOFC_NAME={name}", f'-DAOFC_HEADER="{name}.h"']
    _run(["gcc", *CFLAGS, "-DAOFC_PROBE", *names, "-I", str(gen), "-c", str(SRC / "replay.c"), "-o", "replay.o"], work)
    _run(["g++", *CXXFLAGS, *inc, f"-DAOFC_NAME={name}", f'-DAOFC_CPP="{name}.cpp"', "-c", str(SRC / "probe.cpp"),
          "-o", "api.o"], work)
    _run(["g++", "replay.o", "api.o", "-o", "replay"], work)
    return work / "replay"


def _build_oracle(work: Path, name: str) -> Path:
    gen = work / "gen"
    _run(["g++", *CXXFLAGS, "-I", str(gen), "-I", str(INCLUDE), "-isystem", str(EIGEN), f"-DAOFC_NAME={name}",
          f'-DAOFC_HEADER="{name}.h"', f'-DAOFC_HPP="{name}.hpp"', str(SRC / "oracle.cpp"), "-o", "oracle"], work)
    return work / "oracle"


JOBS = {(name, "double"): (name, dims, "double") for name, dims in CASES}
JOBS[("r50f", "float")] = ("r50f", None, "float")


@pytest.fixture(scope="module")
def built(request, tmp_path_factory):
    """The programs the selected tests need, each compiled once, two at a time (the machine is
    shared): ``built(key) -> (replay, oracle or None, design, work dir)``."""
    root = tmp_path_factory.mktemp("export")
    ids = " ".join(item.nodeid for item in request.session.items)
    wanted = [k for k in JOBS if (k[1] == "float" and "test_float_" in ids) or f"[{k[0]}]" in ids]

    def one(key):
        name, dims, scalar = JOBS[key]
        work = root / name
        work.mkdir()
        design = _design(name, dims)
        exe = _build(work, name, design, scalar)
        return exe, _build_oracle(work, name) if scalar == "float" else None, design, work

    with ThreadPoolExecutor(max_workers=2) as pool:
        futures = {k: pool.submit(one, k) for k in wanted}
        yield lambda key: futures[key].result()


# ---- the recorded stream and its expected results --------------------------------------------
def _ck_dtype(design: Design, real: str) -> np.dtype:
    sz = design.sizes
    fields = []
    for e in spec.STATE:
        shape = spec.shape(e.shape, sz)
        n = int(np.prod(shape))
        fields.append((e.name, real, () if e.shape == ("1",) else shape if len(shape) == 2 and n else (max(n, 1),)))
    return np.dtype(fields + [("nn_spacing", "<i4"), ("act_delay", "<i4")])


def _tel_dtype(real: str, itemsize: int) -> np.dtype:
    size = np.dtype(real).itemsize
    names = [*spec.TELEMETRY, "status"]
    return np.dtype({"names": names, "formats": [real] * len(spec.TELEMETRY) + ["<u4"],
                     "offsets": [i * size for i in range(len(names))], "itemsize": itemsize})


def _pack(design: Design, state: dict, real: str = "<f8", nn_spacing=None) -> bytes:
    rec = np.zeros((), dtype=_ck_dtype(design, real))
    for e in spec.STATE:
        a = np.asarray(state[e.name], dtype=np.float64)
        if rec[e.name].shape == ():
            rec[e.name] = a.reshape(-1)[0]
        elif a.size:
            rec[e.name].reshape(-1)[: a.size] = a.reshape(-1)
    rec["nn_spacing"] = design.nn_spacing if nn_spacing is None else nn_spacing
    rec["act_delay"] = design.act_delay
    return rec.tobytes()


def _record(design: Design, rng: np.random.Generator, n: int = 420, real: str = "<f8"):
    """(input bytes, the ops with what the reference says of each). The reference runs while the
    stream is recorded, so checkpoints fed back in (RESTORE_DATA) are its own states, altered."""
    p = design.params
    ref = reference.Controller(design)
    y_com_max, y_max = float(p["y_com_max"]), float(p["y_max"])
    amp = 0.4 * min(y_com_max, y_max)
    ybar_amp = 0.3 * np.minimum(np.asarray(p["ybar_max"]), 1.0)
    chunks, ops = [], []

    def step(y_com, y, ybar):
        chunks.append(np.array([STEP], "<u4").tobytes() + np.array([y_com, y, *ybar], "<f8").tobytes())
        u = ref.step(y_com, y, ybar)
        ops.append((STEP, u, ref.telemetry(), ref.state()))

    def restore_data(state, expect_code, nn_spacing=None):
        chunks.append(np.array([RESTORE_DATA], "<u4").tobytes() + _pack(design, state, real, nn_spacing=nn_spacing))
        if expect_code == 0:
            ref.set_state(state)
        elif nn_spacing is None:  # the C-only mismatch (the dict has no nn_spacing) is not tried here
            with pytest.raises(ValueError):
                ref.set_state(state)
        ops.append((RESTORE_DATA, expect_code))

    saved = None
    for k in range(n):
        y_com = amp * (1.0 if (k // 50) % 2 == 0 else -0.5)
        y = amp * np.sin(0.05 * k) + 0.01 * rng.normal()
        ybar = ybar_amp * rng.normal(size=design.n_ybar)
        bad = {37: ("y_com", np.nan), 38: ("y", np.inf), 39: ("ybar", -np.inf), 41: ("y", 1.5 * y_max),
               42: ("y_com", -1.5 * y_com_max), 43: ("ybar", 1e300), 44: ("y", np.nan)}.get(k)
        if bad and not (bad[0] == "ybar" and design.n_ybar == 0):
            if bad[0] == "y_com":
                y_com = bad[1]
            elif bad[0] == "y":
                y = bad[1]
            else:
                ybar = ybar.copy()
                ybar[0] = bad[1]
        if k == 90:
            chunks.append(np.array([ENGAGE, 0], "<u4").tobytes())
            ref.engage(False)
            ops.append((ENGAGE,))
        if k == 160:
            chunks.append(np.array([ENGAGE, 1], "<u4").tobytes())
            ref.engage(True)
            ops.append((ENGAGE,))
        if k == 120:
            chunks.append(np.array([SAVE], "<u4").tobytes())
            saved = ref.state()
            ops.append((SAVE, saved))
        if k == 250:
            chunks.append(np.array([RESTORE_SLOT], "<u4").tobytes())
            ref.set_state(saved)
            ops.append((RESTORE_SLOT, 0))
        if k == 200:
            s = ref.state()
            bad_on = dict(s, nn_on=np.array([0.5]))
            restore_data(bad_on, 2)                                   # OUT_OF_RANGE: nn_on
            nan_x = dict(s, x_rm=np.where(np.arange(design.r) == 0, np.nan, s["x_rm"]))
            restore_data(nan_x, 1)                                    # NONFINITE: x_rm
            restore_data(dict(s, u_hat=np.array([2.0 * float(p["act_pos"])])), 2)   # OUT_OF_RANGE: u_hat
            restore_data(s, 5, nn_spacing=design.nn_spacing + 1)      # MISMATCH
            restore_data(dict(s, x_rm=0.5 * s["x_rm"], E_hat=-s["E_hat"]), 0)       # accepted
        if k == 330:
            chunks.append(np.array([RESET], "<u4").tobytes())
            ref.reset()
            ops.append((RESET,))
        step(float(y_com), float(y), ybar)
    chunks.append(np.array([SAVE], "<u4").tobytes())
    ops.append((SAVE, ref.state()))
    return b"".join(chunks), ops


def _replay(exe: Path, data: bytes, work: Path, oracle_design: Path | None = None) -> bytes:
    (work / "input.bin").write_bytes(data)
    out = work / ("oracle.bin" if oracle_design else "output.bin")
    cmd = [str(exe), *([str(oracle_design)] if oracle_design else []), str(work / "input.bin"), str(out)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return out.read_bytes()


class _Reader:
    def __init__(self, data: bytes):
        self.data, self.at = data, 0

    def take(self, n: int) -> bytes:
        b = self.data[self.at:self.at + n]
        assert len(b) == n, "output ends early"
        self.at += n
        return b

    def u32(self) -> int:
        return int.from_bytes(self.take(4), "little")

    def i32(self) -> int:
        return int.from_bytes(self.take(4), "little", signed=True)


def _parse(design: Design, out: bytes, ops, real="<f8"):
    """The C program's output as (header, per op records), each STEP as (u, status, telemetry, frame)."""
    r = _Reader(out)
    head = {k: r.u32() for k in ("checkpoint", "telemetry", "real", "storage", "controller")}
    ck = _ck_dtype(design, real)
    tel = _tel_dtype(real, head["telemetry"])
    recs = []
    for op in ops:
        if op[0] == STEP:
            u = np.frombuffer(r.take(8), "<f8")[0]
            status = r.u32()
            t = np.frombuffer(r.take(tel.itemsize), tel)[0]
            frame = r.take(r.u32())
            recs.append((u, status, t, frame))
        elif op[0] == SAVE:
            recs.append((r.i32(), np.frombuffer(r.take(ck.itemsize), ck)[0]))
        elif op[0] in (RESTORE_SLOT, RESTORE_DATA):
            recs.append((r.i32(),))
        else:
            recs.append(())
    assert r.at == len(out), "output longer than the stream"
    return head, recs


def _assert_checkpoint(design: Design, rec, state: dict, where: str):
    for e in spec.STATE:
        want = np.asarray(state[e.name], dtype=np.float64).reshape(-1)
        got = np.asarray(rec[e.name], dtype=np.float64).reshape(-1)
        assert np.array_equal(bits(got[: want.size]), bits(want)), f"{where}: checkpoint {e.name}"
        assert np.all(bits(got[want.size:]) == 0), f"{where}: placeholder {e.name} not +0"
    assert (int(rec["nn_spacing"]), int(rec["act_delay"])) == (design.nn_spacing, design.act_delay)


def _assert_matches(design: Design, head, recs, ops, label: str):
    assert head["checkpoint"] == _ck_dtype(design, "<f8").itemsize, "checkpoint struct layout"
    assert head["storage"] == export.storage_bytes(design)
    assert head["storage"] == -(-(16 + head["controller"]) // 16) * 16, "storage model not exact on this machine"
    frames = []
    for k, (op, rec) in enumerate(zip(ops, recs)):
        where = f"{label} op {k}"
        if op[0] == STEP:
            _, u, t, state = op
            got_u, status, tel, frame = rec
            assert bits(got_u) == bits(u), f"{where}: u_cmd"
            assert status == t["status"] == int(tel["status"]), f"{where}: status"
            for name in spec.TELEMETRY:
                assert bits(tel[name]) == bits(t[name]), f"{where}: telemetry {name}"
            frames.append(frame)
        elif op[0] == SAVE:
            assert rec[0] == 0
            _assert_checkpoint(design, rec[1], op[1], where)
        elif op[0] in (RESTORE_SLOT, RESTORE_DATA):
            assert rec[0] == op[1], f"{where}: restore code"
    decoded = telemetry.decode(b"".join(frames))
    steps = [op for op in ops if op[0] == STEP]
    assert len(decoded) == len(steps)
    assert np.array_equal(decoded["seq"], np.arange(len(steps)))
    for name, kind in telemetry.FIELDS[1:]:
        if name in ("W_norm", "V_norm"):  # after the step, squares summed in order
            want = np.array([reference.frobenius(op[3][name[0]]) for op in steps])
        else:
            want = np.array([op[2][name] for op in steps], dtype=kind)
        got = decoded[name] if kind == "u4" else bits(decoded[name])
        assert np.array_equal(got, want if kind == "u4" else bits(want)), f"{label}: frame field {name}"


FAST_CASES = ("r50", "r50_composite")


@pytest.mark.parametrize("name,dims", [c if c[0] in FAST_CASES else pytest.param(*c, marks=pytest.mark.slow)
                                       for c in CASES],
                         ids=[c[0] for c in CASES])
@pytest.mark.req("BITEXACT-CAPI", "CAPI-REFUSE-CHECKPOINT", "CAPI-REFUSE-NULL", "GUARD-NOT-INITIALISED")
def test_c_api_replays_bit_for_bit(built, name, dims):
    exe, _, design, work = built((name, "double"))
    data, ops = _record(design, np.random.default_rng(7))
    head, recs = _parse(design, _replay(exe, data, work), ops)
    _assert_matches(design, head, recs, ops, f"{name} vs reference")
    seen = np.bitwise_or.reduce([int(op[2]["status"]) for op in ops if op[0] == STEP])
    S = spec.Status
    inputs = S.BAD_Y_COM | S.BAD_Y | S.RANGE_Y | S.RANGE_Y_COM
    assert seen & inputs == inputs
    assert design.n_ybar == 0 or seen & S.BAD_YBAR and seen & S.RANGE_YBAR, "the stream's bad samples are rejected"
    if design.dims in COMPILED:  # the C++ module on the same stream: the same bits again
        _replay_module(aofc_rt.Controller(design), data, design, recs)


def _replay_module(c, data: bytes, design: Design, recs):
    """The Python module fed the same stream; its outputs compared with the C program's records."""
    r = _Reader(data)
    i = 0
    while r.at < len(data):
        op = r.u32()
        if op == STEP:
            v = np.frombuffer(r.take(8 * (2 + design.n_ybar)), "<f8")
            u = c.step(float(v[0]), float(v[1]), v[2:].copy())
            t = c.telemetry()
            assert bits(u) == bits(recs[i][0]) and t["status"] == recs[i][1], f"module op {i}"
            for name in spec.TELEMETRY:
                assert bits(t[name]) == bits(recs[i][2][name]), f"module op {i}: {name}"
        elif op == ENGAGE:
            c.engage(bool(r.u32()))
        elif op == SAVE:
            _assert_checkpoint(design, recs[i][1], c.state(), f"module op {i}")
        elif op == RESTORE_SLOT:
            c.set_state(_unpack(design, recs[_last_save(recs, i)][1]))
        elif op == RESTORE_DATA:
            rec = np.frombuffer(r.take(_ck_dtype(design, "<f8").itemsize), _ck_dtype(design, "<f8"))[0]
            if recs[i][0] == 0:
                c.set_state(_unpack(design, rec))
            elif int(rec["nn_spacing"]) == design.nn_spacing:
                with pytest.raises(ValueError):
                    c.set_state(_unpack(design, rec))
        elif op == RESET:
            c.reset()
        i += 1


def _last_save(recs, i):
    return max(j for j in range(i) if len(recs[j]) == 2)


def _unpack(design: Design, rec) -> dict:
    sz = design.sizes
    return {e.name: np.asarray(rec[e.name], dtype=np.float64).reshape(-1)[: int(np.prod(spec.shape(e.shape, sz)))]
            .reshape(spec.shape(e.shape, sz)) for e in spec.STATE}


@pytest.mark.slow
@pytest.mark.req("BITEXACT-CAPI")
def test_float_equals_a_direct_cpp_build(built):
    """float: the generated literals (doubles rounded to nearest float) against the design file
    read by design_file.hpp (strtod, static_cast<float>) into aofc::Controller<Traits<..., float>>."""
    exe, oracle, design, work = built(("r50f", "float"))
    data, ops = _record(design, np.random.default_rng(11), real="<f4")
    out = _replay(exe, data, work)
    want = _replay(oracle, data, work, oracle_design=work / "r50f.design")
    assert out == want, "float C API output differs from the direct C++ build"
    head, recs = _parse(design, out, ops, real="<f4")
    assert head["real"] == 4 and head["storage"] == export.storage_bytes(design, "float")
    assert head["storage"] == -(-(16 + head["controller"]) // 16) * 16
    u = np.array([rec[0] for op, rec in zip(ops, recs) if op[0] == STEP])
    u_ref = np.array([op[1] for op in ops if op[0] == STEP])
    assert not np.array_equal(bits(u), bits(u_ref)), "float run should round differently from double"
    # A sanity bound only (measured 1.1e-3 on this open-loop stream of commands near 1): the float
    # oracle is the direct build above; docs/cpp.md's 1e-6 claim is for the closed-loop paper run.
    assert np.max(np.abs(u - u_ref)) < 1e-2
    telemetry.decode(b"".join(rec[3] for op, rec in zip(ops, recs) if op[0] == STEP))


# ---- the generated text -------------------------------------------------------------------------
def test_literals_carry_exact_bits(tmp_path):
    d = r50.paper_design()
    for scalar in ("double", "float"):
        hpp = export.generate(d, "g", scalar)["g.hpp"]
        for p in spec.PARAMS:
            if p.kind in ("count", "flag") or not np.asarray(d.params[p.name]).size:
                continue
            m = re.search(rf"constexpr Scalar {p.name}(?:\[\d+\])? = \{{?([^;}}]*)\}}?;", hpp)
            assert m, p.name
            toks = [t.strip() for t in m.group(1).split(",")]
            want = np.asarray(d.params[p.name], dtype=np.float64).reshape(-1)
            if scalar == "float":
                want = want.astype(np.float32).astype(np.float64)
            got = [np.inf if "infinity" in t else float.fromhex(t.rstrip("f")) for t in toks]
            assert np.array_equal(bits(got), bits(want)), (scalar, p.name)
            assert scalar == "double" or all(t.endswith("f") or "infinity" in t for t in toks)


def test_capacities_are_the_smallest_the_core_accepts():
    d = r50.paper_design()
    assert export.capacities(d) == (max(d.n1, d.nn_spacing, d.len_y_hist, d.len_v_hist), max(1, d.act_delay))
    assert "aofc::Traits<3, 0, 1, 5, 5, 8, 6, double, 0>" in export.generate(d, "g")["g.hpp"]
    # FCAP is the filter's order: none for the paper's law, F's order for the others.
    for law, n_f in (("composite", 2), ("observer", 3)):
        assert f"aofc::Traits<3, 0, 1, 5, 5, 8, 6, double, {n_f}>" in export.generate(
            r50.paper_design(adaptation=law), "g")["g.hpp"]


def test_templates_take_exactly_the_fields_the_generator_gives():
    """NAME.h, NAME.hpp and NAME.cpp (and MULTI.h, MULTI.c of several channels) come from
    c_api_template/ (shipped in the package); a field the template lacks, or one it uses that is not
    given, is refused rather than left in the output."""
    folder = Path(c_api.__file__).parent / "c_api_template"
    assert sorted(p.name for p in folder.iterdir()) == ["MULTI.c.in", "MULTI.h.in", "NAME.cpp.in", "NAME.h.in",
                                                         "NAME.hpp.in"]
    text = export.generate(r50.paper_design(), "g")
    assert not any("${" in t for t in text.values())
    fields = {"name": "g", "P": "g", "source": "s", "version": "v"}
    assert c_api._fill("NAME.cpp.in", **fields).startswith("// g: the C API of g.h")
    with pytest.raises(KeyError, match="extra"):
        c_api._fill("NAME.cpp.in", **fields, extra=1)
    with pytest.raises(KeyError, match="version"):
        c_api._fill("NAME.cpp.in", name="g", P="g", source="s")


def test_frame_list_is_the_cores():
    text = (INCLUDE / "aofc" / "frame.hpp").read_text()
    body = text[text.index("#define AOFC_FRAME(X)"):]
    body = body[: body.index("\n\n")]
    core = re.findall(r"X\((\w+), (u32|f64),", body)
    assert [(n, {"u32": "u4", "f64": "f8"}[t]) for n, t in core] == list(telemetry.FIELDS)


# ---- telemetry.decode on bad input ----------------------------------------------------------------
def _frames(n: int) -> bytes:
    out = []
    for i in range(n):
        body = np.zeros((), telemetry.DTYPE)
        body["seq"], body["e"] = i, 0.5 * i
        head = telemetry.MAGIC + np.array([telemetry.VERSION, telemetry.FRAME_BYTES], "<u2").tobytes()
        raw = head + body.tobytes()
        out.append(raw + zlib.crc32(raw).to_bytes(4, "little"))
    return b"".join(out)


def test_decode_keeps_good_frames_before_a_truncated_one():
    data = _frames(3)
    assert list(telemetry.decode(data)["seq"]) == [0, 1, 2]
    with pytest.raises(telemetry.FrameError, match=r"frame 2 at byte 200: truncated: 60 of 100 bytes") as e:
        telemetry.decode(data[:260])
    assert list(e.value.frames["seq"]) == [0, 1] and e.value.offset == 200 and isinstance(e.value, ValueError)
    with pytest.raises(telemetry.FrameError, match="frame 1 at byte 100: truncated: 3 of 100"):
        telemetry.decode(data[:103])
    assert len(telemetry.decode(b"")) == 0


@pytest.mark.parametrize("at,what", [(150, "CRC mismatch"), (100, "bad magic"), (104, "version 2"),
                                     (106, "length")])
def test_decode_detects_corruption(at, what):
    data = bytearray(_frames(3))
    data[at] ^= 0x03 if at == 104 else 0x10 if at == 106 else 0x01
    with pytest.raises(telemetry.FrameError, match=f"frame 1 at byte 100: .*{what}") as e:
        telemetry.decode(bytes(data))
    assert list(e.value.frames["seq"]) == [0]


# ---- bad input ---------------------------------------------------------------------------------
@pytest.fixture
def design_file(tmp_path):
    path = tmp_path / "r50.design"
    r50.paper_design().save_text(path)
    return path


def _cli(*args, subprocess_run=False):
    """The command line: in a subprocess (``python -m aofc_rt.export``), or export.main in process
    (the same code, without an interpreter's start-up per case)."""
    if subprocess_run:
        return subprocess.run([sys.executable, "-m", "aofc_rt.export", *map(str, args)], capture_output=True, text=True)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = export.main([str(a) for a in args])
    return types.SimpleNamespace(returncode=rc, stdout=out.getvalue(), stderr=err.getvalue())


def test_cli_writes_the_files_and_load_text_round_trips(design_file, tmp_path):
    p = _cli(design_file, "--name", "r50", "--out", tmp_path / "out", "--scalar", "float", subprocess_run=True)
    assert p.returncode == 0, p.stderr
    assert sorted(os.listdir(tmp_path / "out")) == ["r50.cpp", "r50.h", "r50.hpp"]
    d, back = r50.paper_design(), Design.load_text(design_file)
    assert (back.dims, back.dt, back.nn_spacing, back.act_delay) == (d.dims, d.dt, d.nn_spacing, d.act_delay)
    for k in d.params:
        assert np.array_equal(bits(back.params[k]), bits(d.params[k])), k
    # Unchanged text: the files are not rewritten (a build sees no change).
    before = {f: os.stat(tmp_path / "out" / f).st_mtime_ns for f in os.listdir(tmp_path / "out")}
    export.write(back, "r50", tmp_path / "out", scalar="float")
    assert before == {f: os.stat(tmp_path / "out" / f).st_mtime_ns for f in os.listdir(tmp_path / "out")}


def _edit(path: Path, line: int, new: str | None):
    lines = path.read_text().split("\n")
    if new is None:
        del lines[line - 1:]
    else:
        lines[line - 1] = new
    path.write_text("\n".join(lines))


def _line_of(name: str) -> int:
    return spec.PARAM_NAMES.index(name) + 2


@pytest.mark.parametrize("case", ["missing", "truncated", "cut_line", "wrong_name", "not_a_number", "non_finite",
                                  "bad_shape", "bad_count", "bad_range", "header", "dims"])
def test_bad_design_file_names_file_line_field_and_writes_nothing(design_file, tmp_path, case):
    path, out = design_file, tmp_path / "out"
    line = _line_of("Gamma_rm")
    original = path.read_text().split("\n")
    expect = {"missing": (r"no such design file", None),
              "truncated": (rf":{_line_of('g_W')}: g_W: missing", None),
              "cut_line": (rf":{line}: Gamma_rm: expected 6 values, got 3", None),
              "wrong_name": (rf":{line}: Gamma_rm: expected this field, got 'Gamma_x'", None),
              "not_a_number": (rf":{line}: Gamma_rm: not a number", None),
              "non_finite": (rf":{line}: Gamma_rm: must be finite", None),
              "bad_shape": (rf":{line}: Gamma_rm: expected size 3 2", None),
              "bad_count": (rf":{_line_of('act_delay')}: act_delay: must be a whole number", None),
              "bad_range": (rf":{_line_of('act_alpha')}: act_alpha: must be in \(0, 1\]", None),
              "header": (r":1: header: not an aofc-design file", None),
              "dims": (r":1: n1: must be >= r \+ 1", None)}[case][0]
    toks = original[line - 1].split()
    if case == "missing":
        path = tmp_path / "nope.design"
    elif case == "truncated":
        _edit(path, _line_of("g_W"), None)
    elif case == "cut_line":
        _edit(path, line, " ".join(toks[:6]))
    elif case == "wrong_name":
        _edit(path, line, " ".join(["Gamma_x", *toks[1:]]))
    elif case == "not_a_number":
        _edit(path, line, " ".join([*toks[:4], "1.2.3", *toks[5:]]))
    elif case == "non_finite":
        _edit(path, line, " ".join([*toks[:4], "nan", *toks[5:]]))
    elif case == "bad_shape":
        _edit(path, line, " ".join([toks[0], "2", "3", *toks[3:]]))
    elif case == "bad_count":
        _edit(path, _line_of("act_delay"), "act_delay 1 1 2.5")
    elif case == "bad_range":
        _edit(path, _line_of("act_alpha"), "act_alpha 1 1 1.5")
    elif case == "header":
        _edit(path, 1, "aofc-checkpoint 1 3 0 1 5 5 0.005")
    elif case == "dims":
        _edit(path, 1, "aofc-design 1 3 0 1 3 5 0.005")
    p = _cli(path, "--name", "r50", "--out", out, subprocess_run=case == "truncated")
    assert p.returncode == 1 and p.stdout == ""
    assert len(p.stderr.strip().split("\n")) == 1 and str(path) in p.stderr, p.stderr
    assert re.search(expect, p.stderr), p.stderr
    assert not out.exists(), "nothing is written for a bad design file"
    with pytest.raises(ValueError if case != "missing" else FileNotFoundError, match=expect):
        Design.load_text(path)


@pytest.mark.parametrize("name", ["9lives", "has-dash", "", "int", "class", "namespace", "_Bool", "std", "aofc",
                                  "__x", "_Upper", "a b", "ü"])
@pytest.mark.req("CAPI-REFUSE-NAME")
def test_name_must_be_a_c_identifier(design_file, tmp_path, name):
    with pytest.raises(ValueError, match="^name: "):
        export.write(r50.paper_design(), name, tmp_path / "out")
    p = _cli(design_file, "--name", name, "--out", tmp_path / "out")
    assert p.returncode == 1 and "name: " in p.stderr and len(p.stderr.strip().split("\n")) == 1
    assert not (tmp_path / "out").exists()


def test_write_refuses_what_controller_refuses(tmp_path):
    d = r50.paper_design()
    bad = Design(dt=d.dt, r=d.r, n_c=d.n_c, n_ybar=d.n_ybar, n1=d.n1, n2=d.n2, nn_spacing=d.nn_spacing,
                 act_delay=d.act_delay, params=dict(d.params, act_alpha=np.array(2.0)))
    with pytest.raises(ValueError, match=r"^act_alpha: must be in \(0, 1\]"):
        export.write(bad, "x", tmp_path / "out")
    with pytest.raises(ValueError, match="^scalar: "):
        export.write(d, "x", tmp_path / "out", scalar="half")
    assert not (tmp_path / "out").exists()


def test_toolchain_present():
    """The replay tests need gcc, g++ and Eigen; say so plainly instead of erroring in a fixture."""
    assert shutil.which("gcc") and shutil.which("g++") and (EIGEN / "Eigen" / "Core").exists()
