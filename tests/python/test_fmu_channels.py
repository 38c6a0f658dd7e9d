"""An FMU of several channels (aofc_rt.fmu.fmu of a list of designs, ``python -m aofc_rt.export D1 D2
D3 --name NAME --fmu OUT.fmu``): three R-50 channels of different weight laws (paper, composite,
observer) at one rate, as FMI 2 (through the command line) and FMI 3 (through the API). fmpy's
validator accepts both; a recorded input stream (each channel its own, with bad samples and its own
NN switching) driven through fmpy's FMU2Slave / FMU3Slave gives every output of every channel bit
for bit as aofc_rt.MultiController on the same inputs; a restored FMU state continues identically;
a wrong step size and a state whose held outputs no step leaves are refused, naming the channel.
The variables and refusals of the Python side (no build) are fast; building the two FMUs (about
15-30 s each) makes the rest slow.
"""
from __future__ import annotations

import ctypes
import os
import re
import shutil
import subprocess
import sys
import zipfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import fmpy
import numpy as np
import pytest
from conftest import bits
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from aofc_rt import MultiController, c_api, fmu, r50, spec
from aofc_rt.design import Design

OUT_REAL = ("u_cmd", *(t for t in spec.TELEMETRY if t != "u_cmd"))
LAWS = ("paper", "composite", "observer")
NAME = "trio"
_LIBC = ctypes.CDLL("libc.so.6")
_LIBC.calloc.restype = ctypes.c_void_p
_LIBC.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
_LIBC.free.argtypes = [ctypes.c_void_p]


def _designs() -> list[Design]:
    return [r50.paper_design(adaptation=law) for law in LAWS]


# ---- the Python side: variables and refusals, nothing built ----------------------------------------
def test_variables_are_the_single_fmus_suffixed_per_channel():
    designs = _designs()
    single = fmu.value_references(designs[0], fmi=3)
    for fmi in (2, 3):
        refs = fmu.value_references(designs, fmi=fmi)
        want = {} if fmi == 2 else {"time": 0}
        for i in range(len(designs)):
            want.update({f"{k}_{i}": 1000 * (i + 1) + v for k, v in single.items() if k != "time"})
        assert refs == want
        assert len(set(refs.values())) == len(refs)
    assert {"y_com_2", "y_2", "ybar_1_2", "nn_engaged_2", "u_cmd_2", "eps_2", "status_2"} <= set(refs)
    # The description: one entry per variable, the descriptions naming the channel.
    xml = fmu.model_description(designs, NAME, fmi=2)
    assert xml.count("<ScalarVariable ") == len(fmu.value_references(designs, fmi=2))
    assert 'description="channel 1: command: ' in xml


def test_a_single_design_keeps_its_fmu():
    d = r50.paper_design()
    for fmi in (2, 3):
        assert fmu.value_references(d, fmi=fmi)["y_com"] == 1
        one = fmu.model_description([d], NAME, fmi=fmi)  # a list of one: an FMU of one channel
        assert 'name="y_com_0"' in one and 'name="y_com"' not in one
        assert fmu.model_description(d, NAME, fmi=fmi) != one


@pytest.mark.parametrize("designs, exc, message", [
    ([], ValueError, "designs: must hold at least one design"),
    ([r50.paper_design(), r50.paper_design(rate_hz=100.0)], ValueError, r"designs\[1\]\.dt: is 0\.01, "),
    ([r50.paper_design(), "r50"], TypeError, r"designs\[1\]: must be an aofc_rt\.design\.Design"),
    ("r50", TypeError, "designs: must be a Design or a sequence of them"),
])
def test_refusals_name_the_field(tmp_path, designs, exc, message):
    for call in (lambda: fmu.fmu(designs, NAME, tmp_path / "x.fmu"),
                 lambda: fmu.model_description(designs, NAME),
                 lambda: fmu.value_references(designs)):
        with pytest.raises(exc, match=message):
            call()
    assert list(tmp_path.iterdir()) == []  # refused before anything is built or written


def test_the_command_line_refuses_designs_of_different_rates(tmp_path):
    r50.paper_design().save_text(tmp_path / "a.design")
    r50.paper_design(rate_hz=100.0).save_text(tmp_path / "b.design")
    p = subprocess.run([sys.executable, "-m", "aofc_rt.export", str(tmp_path / "a.design"), str(tmp_path / "b.design"),
                        "--name", NAME, "--fmu", str(tmp_path / "x.fmu")], capture_output=True, text=True)
    assert p.returncode == 1 and "designs[1].dt: is 0.01" in p.stderr, p.stderr
    assert not (tmp_path / "x.fmu").exists()


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_channels_wrapper_builds_the_same_against_the_standards_headers(tmp_path, fmi):
    """As tests/python/test_fmi_headers.py for the single FMU: fmiX_cs.c over fmu_channels.h compiles,
    with the FMU's flags, to the same object against the standard's fmiXFunctions.h (as fmpy ships
    them) as against the project's fmiX_decl.h, and defines the functions the latter declares."""
    template = Path(fmu.__file__).resolve().parent / "fmu_template"
    standard = Path(fmpy.__file__).resolve().parent / "c-code"
    designs = _designs()
    gen = tmp_path / "gen"
    gen.mkdir()
    for fname, text in c_api.generate_channels(designs, NAME).items():
        (gen / fname).write_text(text)
    (gen / "aofc_fmu_config.h").write_text(fmu._channels_config_h(designs, NAME, fmi))
    objs = []
    for which in ("ours", "standard"):
        d = tmp_path / which
        d.mkdir()
        for f in (f"fmi{fmi}_cs.c", "fmu_channels.h", "fmu_state.h", "fmu_log.h"):
            shutil.copy(template / f, d / f)
        if which == "ours":
            shutil.copy(template / f"fmi{fmi}_decl.h", d)
        else:
            (d / f"fmi{fmi}_decl.h").write_text(f"#include <fmi{fmi}Functions.h>\n")
        cmd = [os.environ.get("CC", "gcc"), *fmu.CFLAGS, "-I", str(gen), f"-I{standard}", "-c", f"fmi{fmi}_cs.c",
               "-o", "w.o"]
        p = subprocess.run(cmd, cwd=d, capture_output=True, text=True)
        assert p.returncode == 0, f"{' '.join(cmd)}\n{p.stdout}{p.stderr}"
        objs.append(d / "w.o")
    assert objs[0].read_bytes() == objs[1].read_bytes()
    nm = subprocess.run(["nm", "--defined-only", str(objs[0])], capture_output=True, text=True, check=True)
    defined = {line.split()[2] for line in nm.stdout.splitlines() if line.split()[1] == "T"}
    decl = (template / f"fmi{fmi}_decl.h").read_text()
    declared = set(re.findall(rf"AOFC_FMI{fmi}_API\s[^;(]*?\b(fmi{fmi}\w+)\(", decl))
    for t in re.findall(rf"^AOFC_FMI{fmi}_ACCESS\((\w+)\)", decl, re.M):
        declared |= {f"fmi{fmi}Get{t}", f"fmi{fmi}Set{t}"}
    assert defined == declared, defined ^ declared


# ---- the built FMUs -------------------------------------------------------------------------------
@dataclass
class Built:
    designs: list[Design]
    path: Path
    unzipdir: str
    md: object
    fmi: int


@pytest.fixture(scope="module")
def trio(tmp_path_factory):
    """The three-channel FMU as FMI 2 (through the command line) and FMI 3 (through fmu.fmu), built
    two at a time: ``trio(fmi) -> Built``."""
    root = tmp_path_factory.mktemp("fmu_channels")
    designs = _designs()
    files = []
    for law, d in zip(LAWS, designs):
        d.save_text(root / f"{law}.design")
        files.append(str(root / f"{law}.design"))

    def one(fmi):
        out = root / f"{NAME}_{fmi}.fmu"
        if fmi == 2:
            p = subprocess.run([sys.executable, "-m", "aofc_rt.export", *files, "--name", NAME, "--fmu", str(out)],
                               capture_output=True, text=True)
            assert p.returncode == 0 and p.stdout.strip() == str(out), p.stderr
        else:
            assert fmu.fmu(designs, NAME, out, fmi=3) == str(out)
        return Built(designs, out, extract(str(out), str(root / f"x{fmi}")), read_model_description(str(out)), fmi)

    with ThreadPoolExecutor(max_workers=2) as pool:
        futures = {fmi: pool.submit(one, fmi) for fmi in (2, 3)}
        yield lambda fmi: futures[fmi].result()


class Slave:
    """One instance of the FMU through fmpy, initialised at t = 0; ``step`` sets every channel's
    inputs (and, where not None, its nn_engaged), runs one doStep of dt and returns (Real outputs
    (N, len(OUT_REAL)), status (N,))."""

    def __init__(self, b: Built):
        self.b, self.fmi, self.t, self.dt = b, b.fmi, 0.0, b.designs[0].dt
        self.log: list[str] = []
        self.vr = {v.name: v.valueReference for v in b.md.modelVariables}
        n = len(b.designs)
        self.ins = [[self.vr[f"y_com_{i}"], self.vr[f"y_{i}"],
                     *(self.vr[f"ybar_{k + 1}_{i}"] for k in range(d.n_ybar))] for i, d in enumerate(b.designs)]
        self.outs = [self.vr[f"{o}_{i}"] for i in range(n) for o in OUT_REAL]
        self.status = [self.vr[f"status_{i}"] for i in range(n)]
        cls = FMU3Slave if self.fmi == 3 else FMU2Slave
        self.s = cls(guid=b.md.guid, unzipDirectory=b.unzipdir, modelIdentifier=NAME, instanceName="c")
        if self.fmi == 3:
            self.s.instantiate(loggingOn=True, logMessage=lambda env, st, cat, msg: self.log.append(msg.decode()))
            self.s.enterInitializationMode(startTime=0.0)
        else:
            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(lambda env, name, st, cat, msg: self.log.append(msg.decode()))
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(lambda n, size: _LIBC.calloc(n, size))
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(lambda p: _LIBC.free(p) if p else None)
            self._cb = cb  # ctypes callbacks must outlive the instance
            self.s.instantiate(callbacks=cb, loggingOn=True)
            self.s.setupExperiment(startTime=0.0)
            self.s.enterInitializationMode()
        self.s.exitInitializationMode()

    def outputs(self):
        if self.fmi == 3:
            real, st = self.s.getFloat64(self.outs), self.s.getUInt32(self.status)
        else:
            real, st = self.s.getReal(self.outs), self.s.getInteger(self.status)
        return np.array(real).reshape(len(self.status), len(OUT_REAL)), np.array(st, dtype=np.int64)

    def step(self, row, h=None):
        vrs, vals = [], []
        for ins, (y_com, y, ybar, _) in zip(self.ins, row):
            vrs += ins
            vals += [y_com, y, *ybar]
        (self.s.setFloat64 if self.fmi == 3 else self.s.setReal)(vrs, vals)
        nn = [(self.vr[f"nn_engaged_{i}"], on) for i, (*_, on) in enumerate(row) if on is not None]
        if nn:
            self.s.setBoolean([v for v, _ in nn], [on for _, on in nn])
        self.s.doStep(self.t, self.dt if h is None else h)
        self.t += self.dt
        return self.outputs()

    def get_state(self):
        return self.s.getFMUState() if self.fmi == 3 else self.s.getFMUstate()

    def set_state(self, state):
        (self.s.setFMUState if self.fmi == 3 else self.s.setFMUstate)(state)

    def serialize(self, state) -> bytes:
        return (self.s.serializeFMUState if self.fmi == 3 else self.s.serializeFMUstate)(state)

    def deserialize(self, blob: bytes):
        return (self.s.deserializeFMUState if self.fmi == 3 else self.s.deSerializeFMUstate)(blob)

    def free_state(self, state):
        (self.s.freeFMUState if self.fmi == 3 else self.s.freeFMUstate)(state)

    def free(self):
        self.s.terminate()
        self.s.freeInstance()


def _stream(designs: list[Design], seed: int, n: int = 600):
    """n rows of one (y_com, y, ybar, nn) per channel: smooth values of each channel's own phase, about
    4 % bad samples (NaN, ±inf, beyond a bound) in a random channel's random input, each channel's NN
    switched off and on again at its own samples."""
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    chans = []
    for i, d in enumerate(designs):
        ph = rng.uniform(0, 2 * np.pi, 3)
        y_com = 0.3 * np.sign(np.sin(2 * np.pi * k / (240 + 20 * i) + ph[0]))
        y = 0.25 * np.sin(2 * np.pi * k / 170 + ph[1]) + 0.01 * rng.standard_normal(n)
        ybar = 0.2 * np.cos(2 * np.pi * k[:, None] / 130 + ph[2]) + 0.01 * rng.standard_normal((n, d.n_ybar))
        nn = [None] * n
        nn[n // 4 + 37 * i], nn[n // 2 + 23 * i] = False, True
        chans.append([y_com, y, ybar, nn])
    bad = [np.nan, -np.nan, np.inf, -np.inf, 1e300]
    for j in rng.choice(np.arange(5, n), size=n // 25, replace=False):
        c, what = rng.integers(0, len(designs)), rng.integers(0, 3)
        arr = chans[c][what]
        if what == 2:
            arr[j, 0] = bad[rng.integers(0, len(bad))]
        else:
            arr[j] = bad[rng.integers(0, len(bad))]
    return [[(float(y_com[j]), float(y[j]), [float(x) for x in ybar[j]], nn[j]) for y_com, y, ybar, nn in chans]
            for j in range(n)]


def _expected(mc: MultiController, row):
    for i, (*_, on) in enumerate(row):
        if on is not None:
            mc.engage(on, channel=i)
    u = mc.step([r[0] for r in row], [r[1] for r in row], [r[2] for r in row])
    tel = mc.telemetry()
    real = np.array([[u[i], *(t[o] for o in OUT_REAL[1:])] for i, t in enumerate(tel)])
    return real, np.array([int(t["status"]) for t in tel], dtype=np.int64)


def _assert_same(got, want, where):
    (g, gs), (w, ws) = got, want
    assert np.array_equal(gs, ws), f"{where}: status {gs} != {ws}"
    diff = np.argwhere(bits(g) != bits(w))
    assert diff.size == 0, f"{where}: {[(int(c), OUT_REAL[o]) for c, o in diff]} differ"


@pytest.mark.slow
@pytest.mark.parametrize("fmi", [2, 3])
def test_fmpy_validates_the_fmu(trio, fmi, tmp_path):
    b = trio(fmi)
    assert validate_fmu(str(b.path)) == []
    vr = {v.name: v.valueReference for v in b.md.modelVariables}
    assert vr == fmu.value_references(b.designs, fmi=fmi)
    with zipfile.ZipFile(b.path) as z:  # each channel's design text, as Design.save_text writes it
        for i, d in enumerate(b.designs):
            d.save_text(tmp_path / "d.design")
            assert z.read(f"resources/{NAME}_ch{i}.design") == (tmp_path / "d.design").read_bytes()


@pytest.mark.slow
@pytest.mark.parametrize("fmi", [2, 3])
def test_recorded_stream_equals_multicontroller_bit_for_bit(trio, fmi):
    b = trio(fmi)
    s, mc = Slave(b), MultiController(b.designs)
    _assert_same(s.outputs(), (np.array([[0.0, *(t[o] for o in OUT_REAL[1:])] for t in mc.telemetry()]),
                               np.array(mc.status(), dtype=np.int64)), "before the first step")
    statuses = set()
    for j, row in enumerate(_stream(b.designs, seed=0xC4)):
        want = _expected(mc, row)
        _assert_same(s.step(row), want, f"FMI {fmi} step {j}")
        statuses.update((i, int(st)) for i, st in enumerate(want[1]))
    # Every channel ran plain steps and rejected samples of its own; the laws differ (eps of the composite).
    for i in range(len(b.designs)):
        assert (i, 0) in statuses
        assert any(c == i and st & int(spec.Status.REJECTED) for c, st in statuses), i
    assert np.any(s.outputs()[0][1, OUT_REAL.index("eps")] != 0.0)
    s.free()


@pytest.mark.slow
@pytest.mark.parametrize("fmi", [2, 3])
def test_a_restored_state_continues_identically(trio, fmi):
    b = trio(fmi)
    rows = _stream(b.designs, seed=0xC5, n=400)
    s = Slave(b)
    for row in rows[:150]:
        s.step(row)
    state = s.get_state()
    blob = s.serialize(state)
    first = [s.step(row) for row in rows[150:]]
    for restore in ("set", "deserialize"):
        if restore == "set":
            s.set_state(state)
        else:
            other = s.deserialize(blob)
            s.set_state(other)
            s.free_state(other)
        s.t = 150 * s.dt
        for j, (row, want) in enumerate(zip(rows[150:], first)):
            _assert_same(s.step(row), want, f"FMI {fmi} {restore} step {150 + j}")
    s.free_state(state)
    s.free()


@pytest.mark.slow
@pytest.mark.parametrize("fmi", [2, 3])
def test_refusals_of_the_built_fmu(trio, fmi):
    b = trio(fmi)
    s = Slave(b)
    row = _stream(b.designs, seed=0xC6, n=200)[0]
    with pytest.raises(FMICallException):
        s.step(row, h=2 * s.dt)
    assert any("is not the designs' sample time" in m for m in s.log)
    s.step(row)
    # A state whose channel 2 holds a u_cmd no step left: refused, naming the channel, nothing changed.
    blob = bytearray(s.serialize(state := s.get_state()))
    before = s.outputs()
    u2 = np.array(before[0][2, 0]).tobytes()
    at = bytes(blob).rfind(u2)  # channel 2's held telemetry u_cmd: the last of the state
    assert at > len(blob) // 2
    blob[at:at + 8] = np.array(np.nextafter(before[0][2, 0], np.inf)).tobytes()
    with pytest.raises(FMICallException):
        s.deserialize(bytes(blob))
    assert any("state refused, channel 2: telemetry u_cmd: must be the checkpoint's u_last" in m for m in s.log), \
        s.log[-3:]
    _assert_same(s.outputs(), before, "after the refusal")
    # A value reference of no channel.
    with pytest.raises(FMICallException):
        (s.s.getFloat64 if fmi == 3 else s.s.getReal)([1000 * (len(b.designs) + 1) + 1])
    s.free_state(state)
    s.free()
