"""One C API of several channels (aofc_rt.export of N designs, c_api.generate_channels): compiled
with gcc/g++ as a flight project would, it replays a recorded stream (a bad sample in one channel,
engagements of one and of every channel, a save restored into fresh storage, refused and accepted
restores, a reset, NULL arrays) and every command, status and telemetry value equals
aofc_rt.MultiController (C++ backend) bit for bit; in float each channel equals its own
single-channel C API byte for byte. The guards, the refusals and the command line.
"""
from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import types
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.signal
from conftest import bits

from aofc_rt import MultiController, c_api, design, export, r50, spec, telemetry
from aofc_rt.design import Design

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "tests" / "export"
INCLUDE = ROOT / "cpp" / "include"
EIGEN = Path("/usr/include/eigen3")
CFLAGS = ["-Wall", "-Wextra", "-Wpedantic", "-Werror"]
# As tests/python/test_export.py builds the single-channel C++: bit-exactness and a flight computer's flags.
CXXFLAGS = ["-std=c++17", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion", "-Werror",
            "-ffp-contract=off", "-fno-fast-math", "-fno-exceptions", "-fno-rtti", "-O2"]

STEP, ENGAGE, SAVE, RESTORE_FRESH, RESTORE_DATA, RESET, STEP_NULL = 1, 2, 3, 4, 5, 6, 7
NAME = "fcs"


def _designs(rate_hz: float = 200.0) -> list[Design]:
    """Three dimensions at one rate: the R-50 paper design (3, 0, 1, 5, 5), the short-period model of
    design.for_plant's docstring (3, 2, 1, 5, 6; the observer law), a first-order plant without ȳ."""
    pitch = scipy.signal.StateSpace([[-1.2, 1.0, 0.0], [-6.0, -1.8, 0.0], [0.0, 1.0, 0.0]],
                                    [[0.0], [-9.0], [0.0]], [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]], [[0.0], [0.0]])
    d1 = design.for_plant(pitch, design.Actuator(tau=0.05, delay=0.01, rate=1.0, pos_min=-0.4, pos_max=0.3), rate_hz)
    d2 = design.for_plant(scipy.signal.StateSpace([[-2.0]], [[8.0]], [[1.0]], [[0.0]]),
                          design.Actuator(tau=0.05, rate=2.0, pos_min=-0.5, pos_max=0.5), rate_hz, integral=False,
                          n1=4, n2=2, a_sigma=(1.0, 0.5))
    return [r50.paper_design(), d1, d2]


def test_designs_differ_in_dims_at_one_rate():
    ds = _designs()
    assert len({d.dims for d in ds}) == 3 and len({d.dt for d in ds}) == 1
    assert [d.n_ybar for d in ds] == [1, 1, 0] and ds[1].filter_order > 0


# ---- building -------------------------------------------------------------------------------
def _run(cmd, cwd):
    p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    assert p.returncode == 0, f"{' '.join(map(str, cmd))}\n{p.stdout}\n{p.stderr}"


def _build(work: Path, designs: list[Design], scalar: str) -> Path:
    """The generated files (export.write_channels), each channel's .cpp with g++ (two at a time: the
    machine is shared), NAME.c with gcc in C99 and C11, the driver replay_channels.c; -> the program."""
    gen = work / "gen"
    paths = export.write_channels(designs, NAME, gen, scalar=scalar)
    assert [os.path.basename(p) for p in paths] == [
        f"{NAME}_ch{i}.{ext}" for i in range(len(designs)) for ext in ("hpp", "h", "cpp")] + [f"{NAME}.h", f"{NAME}.c"]
    inc = ["-I", str(gen), "-I", str(INCLUDE), "-isystem", str(EIGEN)]
    with ThreadPoolExecutor(max_workers=2) as pool:
        list(pool.map(lambda i: _run(["g++", *CXXFLAGS, *inc, "-c", str(gen / f"{NAME}_ch{i}.cpp"), "-o",
                                      f"ch{i}.o"], work), range(len(designs))))
    _run(["gcc", "-std=c11", *CFLAGS, "-I", str(gen), "-c", str(gen / f"{NAME}.c"), "-o", "multi11.o"], work)
    _run(["gcc", "-std=c99", *CFLAGS, "-I", str(gen), "-c", str(gen / f"{NAME}.c"), "-o", "multi.o"], work)
    _run(["gcc", "-std=c99", *CFLAGS, f"-DAOFC_NAME={NAME}", f'-DAOFC_HEADER="{NAME}.h"', "-I", str(gen), "-c",
          str(SRC / "replay_channels.c"), "-o", "replay_channels.o"], work)
    _run(["g++", "replay_channels.o", "multi.o", *[f"ch{i}.o" for i in range(len(designs))], "-o", "replay"], work)
    return work / "replay"


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """``built(scalar) -> (program, work dir)``, each scalar's build done once."""
    root = tmp_path_factory.mktemp("channels")
    done: dict[str, tuple[Path, Path]] = {}

    def get(scalar: str):
        if scalar not in done:
            work = root / scalar
            work.mkdir()
            done[scalar] = (_build(work, _designs(), scalar), work)
        return done[scalar]

    return get


def _replay(exe: Path, data: bytes, work: Path, tag: str = "") -> bytes:
    (work / f"input{tag}.bin").write_bytes(data)
    out = work / f"output{tag}.bin"
    p = subprocess.run([str(exe), str(work / f"input{tag}.bin"), str(out)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return out.read_bytes()


# ---- the C structs as NumPy dtypes ----------------------------------------------------------------
def _ck_dtype(d: Design, real: str) -> np.dtype:
    """One channel's NAME_chI_checkpoint_t (as tests/python/test_export.py reads it)."""
    sz = d.sizes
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


def _pack(designs, states, real="<f8", nn_spacing=None) -> bytes:
    """NAME_checkpoint_t: the channels' checkpoints one after the other; nn_spacing {channel: value}."""
    out = []
    for i, (d, state) in enumerate(zip(designs, states)):
        rec = np.zeros((), dtype=_ck_dtype(d, real))
        for e in spec.STATE:
            a = np.asarray(state[e.name], dtype=np.float64)
            if rec[e.name].shape == ():
                rec[e.name] = a.reshape(-1)[0]
            elif a.size:
                rec[e.name].reshape(-1)[: a.size] = a.reshape(-1)
        rec["nn_spacing"] = (nn_spacing or {}).get(i, d.nn_spacing)
        rec["act_delay"] = d.act_delay
        out.append(rec.tobytes())
    return b"".join(out)


def _unpack(d: Design, rec) -> dict:
    sz = d.sizes
    return {e.name: np.asarray(rec[e.name], dtype=np.float64).reshape(-1)[: int(np.prod(spec.shape(e.shape, sz)))]
            .reshape(spec.shape(e.shape, sz)) for e in spec.STATE}


# ---- the recorded stream and what MultiController says of it ---------------------------------------
def _inputs(designs, rng, k: int):
    y_com, y, ybar = [], [], []
    for i, d in enumerate(designs):
        p = d.params
        amp = min(0.05, 0.4 * min(float(p["y_com_max"]), float(p["y_max"])))
        y_com.append(amp * (1.0 if ((k + 17 * i) // 60) % 2 == 0 else -0.5))
        y.append(amp * np.sin(0.04 * k + i) + 0.003 * rng.normal())
        ybar.append(0.3 * np.minimum(np.asarray(p["ybar_max"], dtype=np.float64), 1.0) * rng.normal(size=d.n_ybar))
    if k == 137:
        y[1] = np.nan                      # a bad sample in channel 1 only
    if k == 138:
        ybar[0] = np.array([np.inf])       # channel 0's ȳ
    if k == 139:
        y_com[2] = -np.inf
    return y_com, y, ybar


def _step_record(y_com, y, ybar, mask=None) -> bytes:
    head = np.array([STEP] if mask is None else [STEP_NULL, mask], "<u4").tobytes()
    return head + np.array([*y_com, *y, *np.concatenate(ybar)], "<f8").tobytes()


def _record(designs, rng, n: int = 1000):
    """(input bytes, ops with what MultiController(designs) gives for each). The Python side runs while
    the stream is recorded; a restore into fresh storage continues on a fresh MultiController."""
    N = len(designs)
    mc = MultiController(designs)
    chunks: list[bytes] = []
    ops: list[tuple[Any, ...]] = []
    saved: list[dict] = []

    def expect_step(u):
        ops.append((STEP, np.asarray(u, dtype=np.float64), mc.status(), mc.telemetry()))

    def engage(channel, on):
        chunks.append(np.array([ENGAGE], "<u4").tobytes() + np.array([channel, on], "<i4").tobytes())
        if channel == -1:
            mc.engage(bool(on))
        elif 0 <= channel < N:
            mc.engage(bool(on), channel)
        ops.append((ENGAGE,))

    def restore_data(states, code, nn_spacing=None):
        chunks.append(np.array([RESTORE_DATA], "<u4").tobytes() + _pack(designs, states, nn_spacing=nn_spacing))
        if code == 0:
            mc.set_state(states)
        elif nn_spacing is None:  # a mismatch of nn_spacing is the C struct's alone (the dicts have none)
            with pytest.raises(ValueError):
                mc.set_state(states)
        ops.append((RESTORE_DATA, code))

    def save():  # into the program's one slot: RESTORE_FRESH restores the last save
        nonlocal saved
        chunks.append(np.array([SAVE], "<u4").tobytes())
        saved = mc.state()
        ops.append((SAVE, saved))

    for k in range(n):
        y_com, y, ybar = _inputs(designs, rng, k)
        if k == 250:
            engage(N, 0)                   # out of range: nothing
            engage(-2, 0)
        if k == 300:
            save()
        if k == 400:
            s = mc.state()
            moved = [dict(s[0], x_rm=0.5 * s[0]["x_rm"]), dict(s[1], E_hat=-s[1]["E_hat"]), s[2]]
            restore_data(moved, 5, nn_spacing={2: designs[2].nn_spacing + 1})   # MISMATCH in channel 2
            restore_data([moved[0], dict(moved[1], x_rm=np.where(np.arange(designs[1].r) == 0, np.nan,
                                                                  s[1]["x_rm"])), s[2]], 1)  # NONFINITE in 1
            restore_data([dict(s[0], u_hat=np.array([2.0 * float(designs[0].params["act_pos"])])), *moved[1:]],
                         2)                                                     # OUT_OF_RANGE in 0
            save()                         # every channel as it was
            restore_data(moved, 0)
            save()                         # the slot RESTORE_FRESH takes at sample 600
        if k == 500:
            engage(2, 0)                   # one channel out
        if k == 600:
            chunks.append(np.array([RESTORE_FRESH], "<u4").tobytes())
            mc = MultiController(designs)
            mc.set_state(saved)
            ops.append((RESTORE_FRESH,))
        if k == 650:
            engage(-1, 0)                  # every channel out
        if k == 700:
            engage(1, 1)
        if k == 800:
            chunks.append(np.array([RESET], "<u4").tobytes())
            mc.reset()
            ops.append((RESET,))
        mask = {900: 1, 901: 2, 902: 4, 903: 8, 904: 7}.get(k)
        chunks.append(_step_record(y_com, y, ybar, mask))
        if mask == 8:                      # NULL u: nothing stepped
            ops.append((STEP, np.zeros(N), mc.status(), mc.telemetry()))
            continue
        nan = np.nan
        if mask:
            y_com = [nan] * N if mask & 1 else y_com
            y = [nan] * N if mask & 2 else y
            ybar = [np.full(d.n_ybar, nan) for d in designs] if mask & 4 else ybar
        expect_step(mc.step(y_com, y, ybar))
    save()
    return b"".join(chunks), ops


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


def _parse(designs, out: bytes, ops, real="<f8"):
    r = _Reader(out)
    head = {k: r.u32() for k in ("storage", "checkpoint", "telemetry", "real", "n", "n_ybar")}
    N = len(designs)
    cks = [_ck_dtype(d, real) for d in designs]
    tel = _tel_dtype(real, head["telemetry"])
    recs: list[tuple[Any, ...]] = []
    for op in ops:
        if op[0] == STEP:
            u = np.frombuffer(r.take(8 * N), "<f8")
            chans = []
            for _ in range(N):
                status = r.u32()
                t = np.frombuffer(r.take(tel.itemsize), tel)[0]
                chans.append((status, t, r.take(r.u32())))
            recs.append((u, chans))
        elif op[0] == SAVE:
            code = r.i32()
            recs.append((code, [np.frombuffer(r.take(ck.itemsize), ck)[0] for ck in cks]))
        elif op[0] == RESTORE_FRESH:
            recs.append((r.i32(), r.i32(), r.i32()))
        elif op[0] == RESTORE_DATA:
            recs.append((r.i32(),))
        else:
            recs.append(())
    assert r.at == len(out), "output longer than the stream"
    return head, recs


def _assert_checkpoint(designs, recs, states, where):
    for i, (d, rec, state) in enumerate(zip(designs, recs, states)):
        for e in spec.STATE:
            want = np.asarray(state[e.name], dtype=np.float64).reshape(-1)
            got = np.asarray(rec[e.name], dtype=np.float64).reshape(-1)
            assert np.array_equal(bits(got[: want.size]), bits(want)), f"{where}: channel {i} checkpoint {e.name}"
            assert np.all(bits(got[want.size:]) == 0), f"{where}: channel {i} placeholder {e.name}"
        assert (int(rec["nn_spacing"]), int(rec["act_delay"])) == (d.nn_spacing, d.act_delay)


def test_channels_replay_bit_for_bit_with_multicontroller(built):
    designs = _designs()
    exe, work = built("double")
    data, ops = _record(designs, np.random.default_rng(5))
    head, recs = _parse(designs, _replay(exe, data, work), ops)
    N = len(designs)
    assert (head["n"], head["n_ybar"], head["real"]) == (N, sum(d.n_ybar for d in designs), 8)
    assert head["checkpoint"] == sum(_ck_dtype(d, "<f8").itemsize for d in designs), "checkpoint struct layout"
    assert head["storage"] == sum(export.storage_bytes(d) for d in designs), "NAME_t: the channels' storage"
    frames: list[list[bytes]] = [[] for _ in range(N)]
    seen = np.zeros(N, dtype=np.uint32)
    n_steps = 0
    for k, (op, rec) in enumerate(zip(ops, recs)):
        where = f"op {k}"
        if op[0] == STEP:
            _, u, status, tel = op
            got_u, chans = rec
            assert np.array_equal(bits(got_u), bits(u)), f"{where}: u"
            for i, (st, t, frame) in enumerate(chans):
                assert st == status[i] == int(t["status"]) == int(tel[i]["status"]), f"{where}: channel {i} status"
                for name in spec.TELEMETRY:
                    assert bits(t[name]) == bits(tel[i][name]), f"{where}: channel {i} telemetry {name}"
                frames[i].append(frame)
                seen[i] |= st
            n_steps += 1
        elif op[0] == SAVE:
            assert rec[0] == 0, where
            _assert_checkpoint(designs, rec[1], op[1], where)
        elif op[0] == RESTORE_FRESH:
            assert rec == (0, -1, 0), f"{where}: init, failed channel, restore"
        elif op[0] == RESTORE_DATA:
            assert rec[0] == op[1], f"{where}: restore code"
    S = spec.Status
    assert seen[1] & S.BAD_Y and seen[0] & S.BAD_YBAR and seen[2] & S.BAD_Y_COM, "the bad samples are rejected"
    for i in range(N):
        decoded = telemetry.decode(b"".join(frames[i]))
        assert np.array_equal(decoded["seq"], np.arange(n_steps)), f"channel {i}: frames"
        statuses = [rec[1][i][0] for op, rec in zip(ops, recs) if op[0] == STEP]
        assert np.array_equal(decoded["status"], statuses), f"channel {i}: frame status"


def test_a_bad_sample_stays_in_its_channel():
    """Channel 1's NaN at sample 137: channel 1 rejects it, the others step as ever (their status is
    free of BAD_Y and their commands are those of a run without the NaN)."""
    designs = _designs()
    mc, clean = MultiController(designs), MultiController(designs)
    rng = np.random.default_rng(3)
    for k in range(140):
        y_com, y, ybar = _inputs(designs, rng, k)
        u = mc.step(y_com, y, ybar)
        if k == 137:
            st = mc.status()
            assert st[1] & spec.Status.BAD_Y and not (st[0] | st[2]) & spec.Status.BAD_Y
            y = [y[0], 0.0, y[2]]
        v = clean.step(y_com, y, ybar)
        if k <= 137:
            assert bits(u[0]) == bits(v[0]) and bits(u[2]) == bits(v[2])


@pytest.mark.slow
def test_float_channels_equal_their_single_channel_apis(built):
    """float: each channel of the float build equals its own single-channel C API (NAME_chI, the
    float path test_export.py checks against a direct C++ build) fed that channel's stream by
    tests/export/replay.c, byte for byte: command, status, telemetry, frame and checkpoint."""
    designs = _designs()
    exe, work = built("float")
    N = len(designs)
    rng = np.random.default_rng(9)
    multi: list[bytes] = []
    single: list[list[bytes]] = [[] for _ in range(N)]
    for k in range(600):
        y_com, y, ybar = _inputs(designs, rng, k)
        if k == 300:
            multi.append(np.array([ENGAGE], "<u4").tobytes() + np.array([2, 0], "<i4").tobytes())
            single[2].append(np.array([ENGAGE, 0], "<u4").tobytes())
        if k == 450:
            multi.append(np.array([RESET], "<u4").tobytes())
            for s in single:
                s.append(np.array([RESET], "<u4").tobytes())
        multi.append(_step_record(y_com, y, ybar))
        for i in range(N):
            single[i].append(np.array([STEP], "<u4").tobytes() + np.array([y_com[i], y[i], *ybar[i]], "<f8").tobytes())
    multi.append(np.array([SAVE], "<u4").tobytes())
    for s in single:
        s.append(np.array([SAVE], "<u4").tobytes())
    out = _Reader(_replay(exe, b"".join(multi), work))
    head = {k: out.u32() for k in ("storage", "checkpoint", "telemetry", "real", "n", "n_ybar")}
    assert head["real"] == 4
    gen = work / "gen"
    readers = []
    for i in range(N):
        _run(["gcc", "-std=c11", *CFLAGS, f"-DAOFC_NAME={NAME}_ch{i}", f'-DAOFC_HEADER="{NAME}_ch{i}.h"', "-I",
              str(gen), "-c", str(SRC / "replay.c"), "-o", f"replay{i}.o"], work)
        _run(["g++", f"replay{i}.o", f"ch{i}.o", "-o", f"replay{i}"], work)
        r = _Reader(_replay(work / f"replay{i}", b"".join(single[i]), work, tag=str(i)))
        assert r.u32() == _ck_dtype(designs[i], "<f4").itemsize
        assert r.u32() == head["telemetry"] and r.u32() == 4
        r.take(8)  # storage bytes, controller (no probe)
        readers.append(r)
    us = []
    for op in multi:
        kind = int.from_bytes(op[:4], "little")
        if kind == STEP:
            u = np.frombuffer(out.take(8 * N), "<f8")
            us.append(u)
            for i, r in enumerate(readers):
                assert bits(u[i]) == bits(np.frombuffer(r.take(8), "<f8")[0]), f"channel {i}: u"
                assert out.take(4 + head["telemetry"]) == r.take(4 + head["telemetry"]), f"channel {i}: telemetry"
                n = out.u32()
                assert n == r.u32() and out.take(n) == r.take(n), f"channel {i}: frame"
        elif kind == SAVE:
            assert out.i32() == 0
            for i, r in enumerate(readers):
                assert r.i32() == 0
                size = _ck_dtype(designs[i], "<f4").itemsize
                assert out.take(size) == r.take(size), f"channel {i}: checkpoint"
    assert out.at == len(out.data) and all(r.at == len(r.data) for r in readers)
    # float rounds differently from double: the comparison above is not of two double runs.
    u_double = MultiController(designs).step_many(*_stream_arrays(designs, 9, 300))[0]
    assert not np.array_equal(bits(np.array(us[:300])), bits(u_double))


def _stream_arrays(designs, seed, n):
    rng = np.random.default_rng(seed)
    rows = [_inputs(designs, rng, k) for k in range(n)]
    return (np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
            [np.array([r[2][i] for r in rows]).reshape(n, designs[i].n_ybar) for i in range(len(designs))])


# ---- refusals ----------------------------------------------------------------------------------
def test_generate_channels_refuses_naming_the_channel():
    ds = _designs()
    with pytest.raises(ValueError, match=r"^designs\[2\]\.dt: is 0\.01"):
        c_api.generate_channels([ds[0], ds[1], _designs(100.0)[2]], "x")
    with pytest.raises(ValueError, match="^designs: must hold at least one design"):
        c_api.generate_channels([], "x")
    with pytest.raises(TypeError, match="^designs: "):
        c_api.generate_channels(ds[0], "x")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"^designs\[1\]: "):
        c_api.generate_channels([ds[0], "d"], "x")  # type: ignore[list-item]
    d = ds[1]
    bad = Design(dt=d.dt, r=d.r, n_c=d.n_c, n_ybar=d.n_ybar, n1=d.n1, n2=d.n2, nn_spacing=d.nn_spacing,
                 act_delay=d.act_delay, params=dict(d.params, act_alpha=np.array(2.0)))
    with pytest.raises(ValueError, match=r"^designs\[1\]\.act_alpha: must be in \(0, 1\]"):
        c_api.generate_channels([ds[0], bad], "x")
    for name, why in (("int", "keyword"), ("9x", "C identifier"), ("x_", "room for the channel suffix _ch0"),
                      ("R", "R_OK")):
        with pytest.raises(ValueError, match=f"^name: .*{why}"):
            c_api.generate_channels(ds, name)
    with pytest.raises(ValueError, match="^scalar: "):
        c_api.generate_channels(ds, "x", "half")


def test_generated_text_is_complete_and_one_per_channel():
    ds = _designs()
    files = c_api.generate_channels(ds, "fcs")
    assert not any("${" in t for t in files.values())
    h = files["fcs.h"]
    for line in ("#define fcs_N_CHANNELS 3", "#define fcs_N_YBAR 2", "#define fcs_YBAR_OFFSET_2 2",
                 "#define fcs_N_YBAR_EACH {1, 1, 0}", f"#define fcs_DT {ds[0].dt.hex()}",
                 "typedef fcs_ch0_real fcs_real;", "    fcs_ch2_t ch2;", "    fcs_ch1_checkpoint_t ch1;"):
        assert line in h, line
    assert all(f"    fcs_real {t};" in h for t in spec.TELEMETRY)
    assert files["fcs_ch1.h"] == c_api.generate(ds[1], "fcs_ch1")["fcs_ch1.h"], "channel files: generate's own"
    with pytest.raises(KeyError, match="extra"):
        c_api._fill("MULTI.c.in", **dict.fromkeys(["name", "P", "version", "extra"], "x"))


def test_channels_of_one_layout_share_one_checkpoint_type():
    # Channels whose checkpoints have the same entries take the first one's type, so the C++ save
    # and restore link once for them; a channel of other sizes keeps its own.
    ds = _designs()
    files = c_api.generate_channels([ds[0], ds[1], ds[0]], "fcs")
    own = c_api.generate(ds[0], "fcs_ch2")["fcs_ch2.h"]
    alias = '#include "fcs_ch0.h"\ntypedef fcs_ch0_checkpoint_t fcs_ch2_checkpoint_t;'
    assert alias in files["fcs_ch2.h"] and "} fcs_ch2_checkpoint_t;" in own
    end = own.index("} fcs_ch2_checkpoint_t;") + len("} fcs_ch2_checkpoint_t;")
    start = own.rindex("typedef struct {", 0, end)
    assert files["fcs_ch2.h"] == own[:start] + alias + own[end:]
    assert files["fcs_ch1.h"] == c_api.generate(ds[1], "fcs_ch1")["fcs_ch1.h"]


# ---- the command line ------------------------------------------------------------------------------
def _cli(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = export.main([str(a) for a in args])
    return types.SimpleNamespace(returncode=rc, stdout=out.getvalue(), stderr=err.getvalue())


def _design_files(tmp_path, designs):
    paths = []
    for i, d in enumerate(designs):
        paths.append(tmp_path / f"d{i}.design")
        d.save_text(paths[-1])
    return paths


def test_cli_writes_one_api_of_three_channels(tmp_path):
    files = _design_files(tmp_path, _designs())
    p = subprocess.run([sys.executable, "-m", "aofc_rt.export", *map(str, files), "--name", "fcs", "--out",
                        str(tmp_path / "out")], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    want = ["fcs.c", "fcs.h"] + [f"fcs_ch{i}.{e}" for i in range(3) for e in ("cpp", "h", "hpp")]
    assert sorted(os.listdir(tmp_path / "out")) == want
    assert p.stdout.split() == [str(tmp_path / "out" / f) for f in c_api.generate_channels(_designs(), "fcs")]
    text = {f: (tmp_path / "out" / f).read_text() for f in want}
    assert text == c_api.generate_channels([Design.load_text(f) for f in files], "fcs")


def test_cli_refuses_designs_of_different_rates_and_a_float_fmu_of_several(tmp_path):
    files = _design_files(tmp_path, [_designs()[0], _designs(100.0)[1]])
    p = _cli(*files, "--name", "fcs", "--out", tmp_path / "out")
    assert p.returncode == 1 and p.stdout == "" and len(p.stderr.strip().split("\n")) == 1
    assert "designs[1].dt: " in p.stderr, p.stderr
    assert not (tmp_path / "out").exists()
    same = _design_files(tmp_path, _designs()[:2])
    p = _cli(*same, "--name", "fcs", "--fmu", tmp_path / "x.fmu", "--scalar", "float")
    assert p.returncode == 1 and len(p.stderr.strip().split("\n")) == 1, p.stderr
    assert "--scalar: an FMU is built in double" in p.stderr
    assert not (tmp_path / "x.fmu").exists()
