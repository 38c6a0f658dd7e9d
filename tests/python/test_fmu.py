"""The controller as an FMI 2.0 and an FMI 3.0 co-simulation FMU (aofc_rt.fmu), driven by
fmpy's FMU2Slave and FMU3Slave: a recorded input stream (bad samples, NN switched) gives the Python
Controller's outputs bit for bit; the R-50 closed loop with the FMU as the controller reproduces
sim.run's columns bit for bit; two instances in one process stay independent; a restored FMU state
(get/set, serialize/deserialize) continues identically; a wrong step size is refused and logged;
fmpy's validator accepts the FMU; FMI 3's functions that do not apply refuse with a logged "not
supported"; a state whose held outputs no step leaves is refused, randomly corrupted states are
refused or restore consistently, and every documented refusal is fed; the output file follows the
umask and a path that cannot be written is refused before building. The fast subset builds the
R-50 FMU once per FMI version (about 6 s each, in parallel); the slow tests add a random design's,
once per version, and a UBSan build of the FMI 3 wrapper.
"""
from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import re
import struct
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
from fmpy.fmi3 import (
    FMU3Slave,
    fmi3ClockUpdateCallback,
    fmi3IntermediateUpdateCallback,
    fmi3LockPreemptionCallback,
    fmi3LogMessageCallback,
    fmi3UnlockPreemptionCallback,
)
from fmpy.validation import validate_fmu

from aofc_rt import Controller, export, fmu, r50, sim, spec
from aofc_rt.design import Design, random_design

OUT_REAL = ("u_cmd", *(t for t in spec.TELEMETRY if t != "u_cmd"))
_LIBC = ctypes.CDLL("libc.so.6")
_LIBC.calloc.restype = ctypes.c_void_p
_LIBC.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
_LIBC.free.argtypes = [ctypes.c_void_p]


@dataclass
class Built:
    design: Design
    name: str
    path: Path
    unzipdir: str
    md: object
    fmi: int

    @property
    def so(self) -> Path:
        return Path(self.unzipdir) / "binaries" / ("linux64" if self.fmi == 2 else "x86_64-linux") / f"{self.name}.so"


#: The umask the command line runs under when the fixture builds the R-50 FMU of each FMI version.
UMASKS = {2: 0o027, 3: 0o002}


@pytest.fixture(scope="session")
def fmus(request, tmp_path_factory):
    """The FMUs the selected tests need, each built once, two at a time. Keys: the R-50 paper design's
    (through the command line) as FMI 2 ("r50") and FMI 3 ("r50_3"), and, for the slow tests, one of a
    random design with two ȳ and a compensator (through the API; no plant recorded: generic names) as
    FMI 2 ("g4") and FMI 3 ("g4_3"); the model identifier is "r50" or "g4". ``fmus(key) -> Built``."""
    root = tmp_path_factory.mktemp("fmu")
    paper = r50.paper_design()
    paper.save_text(root / "r50.design")
    generic = random_design(np.random.default_rng(0xF16), 4, 1, 2, 6, 3)

    def cli(key, fmi):
        out = root / f"{key}.fmu"
        # Under a umask of its own per version, which the file's mode must follow (UMASKS).
        p = subprocess.run([sys.executable, "-m", "aofc_rt.export", str(root / "r50.design"), "--name", "r50",
                            "--fmu", str(out), *(["--fmi", "3"] if fmi == 3 else [])], capture_output=True, text=True,
                           umask=UMASKS[fmi])
        assert p.returncode == 0 and p.stdout.strip() == str(out), p.stderr
        return out

    def one(key):
        name, fmi = key.split("_")[0], 3 if key.endswith("_3") else 2
        design = paper if name == "r50" else generic
        p = cli(key, fmi) if name == "r50" else Path(fmu.fmu(generic, name, root / f"{key}.fmu", fmi=fmi))
        return Built(design, name, p, extract(str(p), str(root / f"{key}_x")), read_model_description(str(p)), fmi)

    ids = " ".join(item.nodeid for item in request.session.items)
    wanted = [k for k in ("r50", "r50_3", "g4", "g4_3") if k.startswith("r50") or f"[{k}]" in ids]
    with ThreadPoolExecutor(max_workers=2) as pool:
        futures = {k: pool.submit(one, k) for k in wanted}
        yield lambda key: futures[key].result()


@pytest.fixture(params=["r50", "r50_3"])
def built(request, fmus):
    """The R-50 FMU, once per FMI version."""
    return fmus(request.param)


KEYS = ["r50", "r50_3", pytest.param("g4", marks=pytest.mark.slow), pytest.param("g4_3", marks=pytest.mark.slow)]


class Slave:
    """One FMU instance (FMI 2 or 3 as built) with a recording logger and, in FMI 2, allocation-counting
    callbacks: ``step`` sets the inputs, runs one doStep of dt and returns (Real outputs in OUT_REAL
    order, status); ``get_state`` … ``deserialize`` and ``restart`` hide the versions' spellings."""

    def __init__(self, b: Built, instance="c", logging=False):
        self.b, self.design, self.t, self.fmi = b, b.design, 0.0, b.fmi
        self.log: list[tuple[int, str, str]] = []
        self.live: set[int] = set()
        self.allocs = 0
        self.vr = {v.name: v.valueReference for v in b.md.modelVariables}
        self.ins = [self.vr["y_com"], self.vr["y"], *(self.vr[f"ybar_{i + 1}"] for i in range(b.design.n_ybar))]
        self.outs = [self.vr[n] for n in OUT_REAL]
        if b.fmi == 3:
            self.s = FMU3Slave(guid=b.md.guid, unzipDirectory=b.unzipdir, modelIdentifier=b.name,
                               instanceName=instance)
            self.s.instantiate(loggingOn=logging, logMessage=self._log_message)
        else:
            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(self._logger)
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(self._alloc)
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(self._free)
            self._cb = cb  # ctypes callbacks must outlive the instance
            self.s = FMU2Slave(guid=b.md.guid, unzipDirectory=b.unzipdir, modelIdentifier=b.name,
                               instanceName=instance)
            self.s.instantiate(callbacks=cb, loggingOn=logging)
        self._initialize()

    def _initialize(self):
        if self.fmi == 3:
            self.s.enterInitializationMode(startTime=0.0)
        else:
            self.s.setupExperiment(startTime=0.0)
            self.s.enterInitializationMode()
        self.s.exitInitializationMode()
        self.t = 0.0

    def restart(self):
        """fmiReset and initialise again: a fresh instance."""
        self.s.reset()
        self._initialize()

    def _log_message(self, env, status, category, message):
        self.log.append((status, category.decode(), message.decode()))

    def _logger(self, env, name, status, category, message):
        self.log.append((status, category.decode(), message.decode()))

    def _alloc(self, n, size):
        self.allocs += 1
        p = _LIBC.calloc(n, size)
        self.live.add(p)
        return p

    def _free(self, p):
        if p:
            self.live.discard(p)
            _LIBC.free(p)

    def outputs(self):
        if self.fmi == 3:
            return np.array(self.s.getFloat64(self.outs)), self.s.getUInt32([self.vr["status"]])[0]
        return np.array(self.s.getReal(self.outs)), self.s.getInteger([self.vr["status"]])[0]

    def step(self, y_com, y, ybar, nn=None, h=None):
        (self.s.setFloat64 if self.fmi == 3 else self.s.setReal)(self.ins, [y_com, y, *ybar])
        if nn is not None:
            self.s.setBoolean([self.vr["nn_engaged"]], [nn])
        self.s.doStep(self.t, self.design.dt if h is None else h)
        self.t += self.design.dt
        return self.outputs()

    def get_state(self):
        return self.s.getFMUState() if self.fmi == 3 else self.s.getFMUstate()

    def set_state(self, state):
        (self.s.setFMUState if self.fmi == 3 else self.s.setFMUstate)(state)

    def free_state(self, state):
        (self.s.freeFMUState if self.fmi == 3 else self.s.freeFMUstate)(state)

    def serialize(self, state) -> bytes:
        return (self.s.serializeFMUState if self.fmi == 3 else self.s.serializeFMUstate)(state)

    def deserialize(self, blob: bytes):
        return (self.s.deserializeFMUState if self.fmi == 3 else self.s.deSerializeFMUstate)(blob)

    def free(self):
        self.s.terminate()
        self.s.freeInstance()


def _expected(ctrl, y_com, y, ybar, nn=None):
    if nn is not None:
        ctrl.engage(nn)
    u = ctrl.step(y_com, y, ybar)
    tel = ctrl.telemetry()
    return np.array([u, *(tel[n] for n in OUT_REAL[1:])]), tel["status"]


# ---- a recorded input stream ------------------------------------------------------------------
def _stream(design: Design, seed: int, n: int = 700):
    """(y_com, y, ybar, nn) rows: smooth values within the design's bounds, 5 % bad samples (NaN of
    either sign, ±inf, the smallest subnormal, -0, 1e300, one ulp beyond a bound), the NN switched
    off at n/4 and on again at n/2."""
    rng = np.random.default_rng(seed)
    ycm, ym = float(design.params["y_com_max"]), float(design.params["y_max"])
    ybm = np.asarray(design.params["ybar_max"], dtype=float)
    ph = rng.uniform(0, 2 * np.pi, 3)
    k = np.arange(n)
    y_com = 0.3 * min(ycm, 1.0) * np.sign(np.sin(2 * np.pi * k / 240 + ph[0]))
    y = 0.25 * min(ym, 1.0) * np.sin(2 * np.pi * k / 170 + ph[1]) + 0.01 * rng.standard_normal(n)
    ybar = 0.2 * np.minimum(ybm, 1.0) * np.cos(2 * np.pi * k[:, None] / 130 + ph[2]) + 0.01 * rng.standard_normal(
        (n, design.n_ybar))
    bad = [np.nan, -np.nan, np.inf, -np.inf, 5e-324, -0.0, 1e300]
    for i in rng.choice(np.arange(5, n), size=n // 20, replace=False):
        what = rng.integers(0, 4)
        if what == 3:  # one ulp beyond a bound
            j = rng.integers(0, 2 + design.n_ybar)
            bound = [ycm, ym, *ybm][j]
            v = np.nextafter(bound, np.inf) * (1 if rng.random() < 0.5 else -1)
        else:
            j, v = what if what < 2 else 2 + rng.integers(0, max(design.n_ybar, 1)), bad[rng.integers(0, len(bad))]
        if j == 0:
            y_com[i] = v
        elif j == 1:
            y[i] = v
        elif design.n_ybar:
            ybar[i, j - 2] = v
    nn = [None] * n
    nn[n // 4], nn[n // 2] = False, True
    return [(float(y_com[i]), float(y[i]), [float(x) for x in ybar[i]], nn[i]) for i in range(n)]


def _assert_same(got, want, where):
    (g, gs), (w, ws) = got, want
    assert gs == ws, f"{where}: status {gs:#x} != {ws:#x}"
    diff = np.flatnonzero(bits(g) != bits(w))
    assert diff.size == 0, f"{where}: {[OUT_REAL[i] for i in diff]} = {g[diff]} != {w[diff]}"


@pytest.mark.parametrize("key", KEYS)
@pytest.mark.req("BITEXACT-FMU")
def test_recorded_stream_equals_controller_bit_for_bit(fmus, key):
    b = fmus(key)
    rows = _stream(b.design, seed=0xF00 + len(b.name))  # the same stream for either FMI version
    s, ctrl = Slave(b), Controller(b.design)
    statuses = set()
    for i, (y_com, y, ybar, nn) in enumerate(rows):
        want = _expected(ctrl, y_com, y, ybar, nn)
        _assert_same(s.step(y_com, y, ybar, nn), want, f"{key} step {i}")
        statuses.add(want[1])
    # The stream reached rejections of each kind of input and plain steps.
    assert 0 in statuses
    for bit in (spec.Status.BAD_Y_COM, spec.Status.BAD_Y, spec.Status.RANGE_Y_COM, spec.Status.RANGE_Y):
        assert any(st & bit for st in statuses), bit
    s.free()


# ---- the R-50 closed loop ---------------------------------------------------------------------
@pytest.mark.req("BITEXACT-FMU")
def test_closed_loop_reproduces_sim_run(built):
    """sim.run's loop with the FMU as the controller: at t_k the plant's measurements go in, one doStep,
    u_cmd to the plant (plant.step holds it over [t_k, t_k+1]). Every column of sim.run's output that
    the FMU has (all but W and V, the weights, not outputs of the FMU) is equal bit for bit."""
    b = built
    d = b.design
    ref = sim.run(d, backend="cpp", duration=13.0)
    plant, command = d.info["plant"](dt=d.dt), d.info["command"]
    n = len(ref["t"])
    got = {k: np.empty(n) for k in ("t", "y", "y_com", "delta_cmd", "delta", *OUT_REAL[1:], "status")}
    got["ybar"] = np.empty((n, d.n_ybar))
    s = Slave(b)
    y, ybar = plant.y
    for k in range(n):
        t = k * d.dt
        y_com = float(command(t))
        out, status = s.step(y_com, y, [ybar])
        got["t"][k], got["y"][k], got["ybar"][k], got["y_com"][k] = t, y, ybar, y_com
        got["delta_cmd"][k] = out[0]
        for i, name in enumerate(OUT_REAL[1:], start=1):
            got[name][k] = out[i]
        got["status"][k] = status
        got["delta"][k] = plant.delta
        y, ybar = plant.step(float(out[0]))
    s.free()
    compared = [key for key in got if key in ref]
    assert set(ref) - set(compared) == {"W", "V", "y_rm_unhedged", "Delta", "theta", "q"}
    for key in compared:
        assert np.array_equal(bits(got[key]), bits(ref[key])), key
    assert np.array_equal(bits(ref["theta"]), bits(got["y"])) and abs(ref["theta"]).max() > 0.1


# ---- instances, states, step sizes -------------------------------------------------------------
def test_two_instances_in_one_process_stay_independent(built):
    b = built
    rows_a, rows_b = _stream(b.design, 1, 300), _stream(b.design, 2, 300)
    sa, sb = Slave(b, "a"), Slave(b, "b")
    ca, cb = Controller(b.design), Controller(b.design)
    for i in range(300):
        _assert_same(sa.step(*rows_a[i]), _expected(ca, *rows_a[i]), f"a step {i}")
        _assert_same(sb.step(*rows_b[i]), _expected(cb, *rows_b[i]), f"b step {i}")
    sa.free()  # the other instance (same shared object, loaded once) carries on
    for i in range(150):
        row = rows_a[i]
        _assert_same(sb.step(*row), _expected(cb, *row), f"b after a freed, step {i}")
    sb.free()


def test_restored_state_continues_identically(built):
    b = built
    rows = _stream(b.design, 3, 500)
    s = Slave(b)
    for row in rows[:250]:
        s.step(*row)
    at_save = s.outputs()
    state = s.get_state()
    blob = s.serialize(state)
    first = [s.step(*row) for row in rows[250:]]

    s.set_state(state)
    s.t = 250 * b.design.dt
    _assert_same(s.outputs(), at_save, "outputs right after fmiSetFMUState")
    for i, row in enumerate(rows[250:]):
        _assert_same(s.step(*row), first[i], f"after set, step {250 + i}")
    s.free_state(state)

    other = Slave(b, "other")  # a fresh instance, the state from bytes
    st2 = other.deserialize(blob)
    other.set_state(st2)
    other.t = 250 * b.design.dt
    for i, row in enumerate(rows[250:]):
        _assert_same(other.step(*row), first[i], f"deserialized, step {250 + i}")
    other.free_state(st2)

    other.restart()  # back to a fresh instance
    ctrl = Controller(b.design)
    for i, row in enumerate(rows[:100]):
        _assert_same(other.step(*row), _expected(ctrl, *row), f"after reset, step {i}")
    s.free()
    other.free()


@pytest.mark.req("FMU-REFUSE-STATE")
def test_state_is_checked_by_the_core(built):
    """A serialized state with x_rm[0] = NaN (the checkpoint's first entry, after the 24-byte header)
    deserializes but fmiSetFMUState refuses it with the core's code (1, not finite) and changes nothing;
    one of another design is refused at fmiDeserializeFMUState."""
    b = built
    rows = _stream(b.design, 4, 200)
    s, ctrl = Slave(b), Controller(b.design)
    for row in rows[:100]:
        s.step(*row)
        _expected(ctrl, *row)
    blob = bytearray(s.serialize(st := s.get_state()))
    s.free_state(st)
    assert struct.unpack_from("<d", blob, 24)[0] == ctrl.state()["x_rm"][0]
    struct.pack_into("<d", blob, 24, float("nan"))
    bad = s.deserialize(bytes(blob))
    with pytest.raises(FMICallException):
        s.set_state(bad)
    assert s.log[-1][0] == 3 and "refused the checkpoint (code 1)" in s.log[-1][2]
    s.free_state(bad)
    blob[8] ^= 1  # the design id
    with pytest.raises(FMICallException):
        s.deserialize(bytes(blob))
    assert "design id" in s.log[-1][2]
    for i, row in enumerate(rows[100:]):
        _assert_same(s.step(*row), _expected(ctrl, *row), f"after the refusals, step {100 + i}")
    s.free()


@pytest.mark.parametrize("factor", [2.0, 0.5, 1 + 1e-6])
@pytest.mark.req("FMU-REFUSE-STEP-SIZE")
def test_wrong_step_size_is_refused_and_logged(built, factor):
    b = built
    s, ctrl = Slave(b), Controller(b.design)
    with pytest.raises(FMICallException):
        s.step(0.1, 0.0, [0.0], h=b.design.dt * factor)
    status, category, message = s.log[-1]
    assert status == 3 and category == "logStatusError"
    assert "communicationStepSize" in message and repr(b.design.dt * factor) in message
    s.t = 0.0  # nothing changed: the first valid step is the controller's first
    _assert_same(s.step(0.1, 0.0, [0.0]), _expected(ctrl, 0.1, 0.0, [0.0]), "after the refusal")
    s.free()


@pytest.mark.req("FMU-HEAP")
def test_memory_only_through_the_callbacks_and_none_in_do_step(fmus, capfd):
    """FMI 2: one allocateMemory at instantiation, none in 500 doSteps (debug logging on, rejected
    samples logged), one per FMU state; all freed; the library itself writes nothing to stdout or stderr."""
    b = fmus("r50")
    s = Slave(b, logging=True)
    assert s.allocs == 1 and len(s.live) == 1
    for row in _stream(b.design, 5, 500):
        s.step(*row)
    assert s.allocs == 1
    assert any(cat == "logStatusWarning" and "sample rejected" in msg for _, cat, msg in s.log)
    st = s.s.getFMUstate()
    assert s.allocs == 2
    s.s.fmi2GetFMUstate(s.s.component, ctypes.byref(st))  # *FMUstate non-NULL: reused, nothing allocated
    assert s.allocs == 2
    s.s.freeFMUstate(st)
    s.free()
    assert not s.live
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def _callers(so: Path, targets: set[str]) -> dict[str, set[str]]:
    """For each of ``targets`` (imported functions), the functions of ``so`` (its symbol table, static
    ones included) that call or tail-call it through the PLT."""
    dis = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(so)], capture_output=True, text=True,
                         check=True).stdout
    found: dict[str, set[str]] = {t: set() for t in targets}
    fn = "?"
    for line in dis.splitlines():
        if m := re.match(r"^[0-9a-f]+ <([^>]+)>:$", line):
            fn = m.group(1)
        elif m := re.search(r"\b(?:call|jmp)\w*\s+[0-9a-f]+ <(\w+)@plt>", line):
            if m.group(1) in found:
                found[m.group(1)].add(fn)
    return found


@pytest.mark.req("FMU-HEAP")
def test_fmi3_heap_only_at_instantiation_and_states_and_nothing_on_stdout(fmus, capfd):
    """FMI 3 has no memory callbacks: calloc is called only by fmi3InstantiateCoSimulation,
    fmi3GetFMUState and fmi3DeserializeFMUState, free only on their failure paths, by fmi3FreeInstance
    and fmi3FreeFMUState: nothing on the step path (read from the shared object's code). 500 doSteps
    with debug logging on log rejected samples through logMessage and write nothing to stdout/stderr."""
    b = fmus("r50_3")
    calls = _callers(b.so, {"calloc", "malloc", "realloc", "free", "aligned_alloc", "posix_memalign"})
    assert calls["calloc"] == {"fmi3InstantiateCoSimulation", "fmi3GetFMUState", "fmi3DeserializeFMUState"}, calls
    assert calls["free"] <= {"fmi3InstantiateCoSimulation", "fmi3FreeInstance", "fmi3GetFMUState",
                             "fmi3FreeFMUState"}, calls
    assert {"fmi3FreeInstance", "fmi3FreeFMUState"} <= calls["free"]
    assert not (calls["malloc"] | calls["realloc"] | calls["aligned_alloc"] | calls["posix_memalign"]), calls
    s = Slave(b, logging=True)
    assert s.log and s.log[0][1] == "logAll" and "instance c" in s.log[0][2]
    for row in _stream(b.design, 5, 500):
        s.step(*row)
    assert any(cat == "logStatusWarning" and "sample rejected" in msg for _, cat, msg in s.log)
    st = s.get_state()
    s.s.fmi3GetFMUState(s.s.component, ctypes.byref(st))  # *FMUState non-NULL: reused
    s.free_state(st)
    assert not st
    s.free()
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def _standard_functions(fmi: int) -> set[str]:
    """Every function the standard's header declares (fmi3Functions.h, or FMI 2's, as fmpy ships it)."""
    header = Path(fmpy.__file__).parent / "c-code" / f"fmi{fmi}Functions.h"
    return set(re.findall(rf"^\s*FMI{fmi}_Export\s+\w+TYPE\s+(fmi{fmi}\w+);", header.read_text(), re.M))


@pytest.mark.req("FMU-HEAP", "NOEXCEPT")
def test_shared_object_exports_the_standards_functions_and_imports_no_heap_or_stdio(built):
    defined = subprocess.run(["nm", "-D", "--defined-only", str(built.so)], capture_output=True, text=True,
                             check=True)
    names = {line.split()[-1] for line in defined.stdout.splitlines()}
    prefix = f"fmi{built.fmi}"
    assert names and all(n.startswith(prefix) for n in names), sorted(names)
    if built.fmi == 2:
        assert len(names) == 34  # every FMI 2 co-simulation function and the common ones
    else:  # fmpy loads every fmi3* function of the standard, model exchange and scheduled execution too
        assert names == _standard_functions(3) and len(names) == 75
    undefined = subprocess.run(["nm", "-D", "--undefined-only", str(built.so)], capture_output=True, text=True,
                               check=True)
    imported = {line.split()[-1].split("@")[0] for line in undefined.stdout.splitlines()}
    forbidden = {"malloc", "calloc", "realloc", "free", "_Znwm", "_Znam", "printf", "puts", "putchar", "fwrite",
                 "fputs", "fprintf", "write", "stdout", "stderr", "__cxa_throw", "__cxa_allocate_exception"}
    if built.fmi == 3:
        forbidden -= {"calloc", "free"}  # no callbacks in FMI 3: see the test above for where they are called
    assert not imported & forbidden, imported & forbidden


@pytest.mark.req("FMU-REFUSE-UNSUPPORTED")
def test_fmi3_functions_that_do_not_apply_refuse_and_log(fmus):
    """Event mode, clocks, derivatives, configuration, model exchange and scheduled execution:
    fmi3Error and a logged "not supported"; the instance carries on. Step mode is entered by
    fmi3ExitInitializationMode (fmi3EnterStepMode there is a no-op); doStep reports no event, no
    termination, no early return and the end of the step as the last successful time."""
    b = fmus("r50_3")
    s, ctrl = Slave(b), Controller(b.design)
    calls = [
        lambda: s.s.enterEventMode(),
        lambda: s.s.updateDiscreteStates(),
        lambda: s.s.fmi3EvaluateDiscreteStates(s.s.component),
        lambda: s.s.enterConfigurationMode(),
        lambda: s.s.getClock([1]),
        lambda: s.s.fmi3GetIntervalDecimal(s.s.component, (ctypes.c_uint32 * 1)(1), 1, (ctypes.c_double * 1)(),
                                           (ctypes.c_int * 1)()),
        lambda: s.s.getDirectionalDerivative([s.vr["u_cmd"]], [s.vr["y"]], [1.0]),
        lambda: s.s.getAdjointDerivative([s.vr["u_cmd"]], [s.vr["y"]], [1.0]),
        lambda: s.s.fmi3GetNumberOfVariableDependencies(s.s.component, s.vr["u_cmd"], ctypes.byref(ctypes.c_size_t())),
        lambda: s.s.fmi3EnterContinuousTimeMode(s.s.component),
        lambda: s.s.fmi3SetTime(s.s.component, 0.0),
        lambda: s.s.fmi3ActivateModelPartition(s.s.component, 1, 0.0),
    ]
    for i, call in enumerate(calls):
        n = len(s.log)
        with pytest.raises(FMICallException):
            call()
        assert len(s.log) == n + 1 and s.log[-1][0] == 3 and "not supported" in s.log[-1][2], (i, s.log[n:])
    with pytest.raises(FMICallException):
        s.s.getInt32([s.vr["status"]])  # status is a UInt32
    s.s.enterStepMode()
    (s.s.setFloat64)(s.ins, [0.1, 0.0, 0.0])
    event, terminate, early, last = s.s.doStep(0.0, b.design.dt)
    assert (event, terminate, early, last) == (False, False, False, b.design.dt)
    assert s.s.getFloat64([0]) == [b.design.dt]  # the independent variable time
    s.t = b.design.dt
    _assert_same(s.outputs(), _expected(ctrl, 0.1, 0.0, [0.0]), "after the refusals")
    # Co-simulation only, no event mode: the other instantiations are refused with a logged reason
    # (while s holds the library: fmpy unloads it in freeInstance).
    log: list[bytes] = []
    keep = fmi3LogMessageCallback(lambda env, status, category, message: log.append(message))
    for instantiate in (lambda f: f.fmi3InstantiateModelExchange(b"m", b.md.guid.encode(), b"", False, False, None,
                                                                 keep),
                        lambda f: f.fmi3InstantiateScheduledExecution(b"m", b.md.guid.encode(), b"", False, False,
                                                                      None, keep, fmi3ClockUpdateCallback(),
                                                                      fmi3LockPreemptionCallback(),
                                                                      fmi3UnlockPreemptionCallback()),
                        lambda f: f.fmi3InstantiateCoSimulation(b"m", b.md.guid.encode(), b"", False, False, True,
                                                                False, None, 0, None, keep,
                                                                fmi3IntermediateUpdateCallback()),
                        lambda f: f.fmi3InstantiateCoSimulation(b"m", b"{not-this-one}", b"", False, False, False,
                                                                False, None, 0, None, keep,
                                                                fmi3IntermediateUpdateCallback())):
        assert not instantiate(s.s)
    assert [b"not supported" in m for m in log] == [True, True, True, False] and b"instantiationToken" in log[3]
    s.free()
# ---- the model description -----------------------------------------------------------------------
@pytest.mark.parametrize("key", KEYS)
def test_validates_and_describes_the_design(fmus, key):
    b = fmus(key)
    assert validate_fmu(str(b.path)) == []
    md, d = b.md, b.design
    fmi3 = b.fmi == 3
    assert md.fmiVersion == ("3.0" if fmi3 else "2.0") and md.guid == fmu.guid(d) and md.modelName == b.name
    assert export.design_id(d) in md.description and fmu.design_sha256(d) in md.description
    assert md.generationTool.startswith("aofc_rt.export ")
    assert float(md.defaultExperiment.stepSize) == d.dt
    cs = md.coSimulation
    assert cs.modelIdentifier == b.name and cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert not cs.canHandleVariableCommunicationStepSize
    if fmi3:
        assert md.instantiationToken == fmu.guid(d) and float(cs.fixedInternalStepSize) == d.dt
        assert not cs.hasEventMode and not cs.providesIntermediateUpdate and not cs.mightReturnEarlyFromDoStep
        assert not md.initialUnknowns  # every output has initial="exact" and a start value
    assert {x.name: x.valueReference for x in md.modelVariables} == fmu.value_references(d, b.fmi)
    v = {x.name: x for x in md.modelVariables}
    ins = ["y_com", "y", *(f"ybar_{i + 1}" for i in range(d.n_ybar)), "nn_engaged"]
    assert [x.name for x in md.modelVariables] == [*(["time"] if fmi3 else []), *ins, *OUT_REAL, "status"]
    assert {n for n in v if v[n].causality == "input"} == set(ins)
    real, integer = ("Float64", "UInt32") if fmi3 else ("Real", "Integer")
    assert all(v[n].type == real and v[n].start == "0.0" and v[n].variability == "continuous" for n in ins[:-1])
    assert v["nn_engaged"].type == "Boolean" and v["nn_engaged"].start == ("true" if d.params["adaptive"] else "false")
    assert v["status"].type == integer and v["status"].start == "0"
    assert all(v[n].type == real for n in OUT_REAL)
    if fmi3:
        t = v["time"]
        assert (t.causality, t.variability, t.type, t.unit, t.start, t.valueReference) == (
            "independent", "continuous", "Float64", "s", None, 0)
    assert all(v[n].causality == "output" and v[n].variability == "discrete" and v[n].initial == "exact"
               for n in [*OUT_REAL, "status"])
    assert [u.variable.name for u in md.outputs] == [*OUT_REAL, "status"]
    assert all(not u.dependencies for u in md.outputs)  # no direct feedthrough
    assert all(x.description for x in md.modelVariables)
    assert v["y"].unit == v["y_com"].unit == v["u_cmd"].unit == v["e"].unit == "rad"
    for i in range(d.n_ybar):  # ȳ_i = c y^(j): rad/s^j
        j = int(np.flatnonzero(d.params["C_e"][1 + i])[0])
        assert v[f"ybar_{i + 1}"].unit == ("rad" if j == 0 else "rad/s" if j == 1 else f"rad/s^{j}")
    # Every output's unit is spec's: the pseudo-controls in rad/s^(r-1), dimensionless ones "1".
    assert {n: v[n].unit for n in OUT_REAL} == {n: spec.unit(n, r=d.r) for n in OUT_REAL}
    assert v["v_ad"].unit == f"rad/s^{d.r - 1}" and v["nn_gain"].unit == "1"
    units = {u.name: u for u in md.unitDefinitions}
    assert set(units) >= {spec.unit(n, r=d.r) for n in OUT_REAL}
    if d.r == 3:  # rad/s^2 declared in base units
        base = units["rad/s^2"].baseUnit
        assert (base.rad, base.s) == (1, -2)
    with zipfile.ZipFile(b.path) as z:
        text = z.read(f"resources/{b.name}.design")
        assert sorted(z.namelist()) == sorted(["modelDescription.xml", f"resources/{b.name}.design",
                                               f"binaries/{'linux64' if b.fmi == 2 else 'x86_64-linux'}/{b.name}.so"])
    assert hashlib.sha256(text).hexdigest() == fmu.design_sha256(d)
    # A design file records no plant: generic descriptions. A design that records one (paper_design:
    # r50.Plant, output_names ("theta", "q")) names its signals.
    assert "theta" not in v["y"].description
    if b.name == "r50":
        xml = fmu.model_description(r50.paper_design(), "r50", b.fmi)
        assert "measured output y (theta of the design's plant)" in xml and "dy/dt (q of the design's plant)" in xml


@pytest.mark.req("FMU-REFUSE-PATH")
def test_bad_arguments_are_refused(tmp_path, capsys):
    d = r50.paper_design()
    for fmi in (1, 4, True, "3"):
        with pytest.raises(ValueError, match="fmi: must be 2 .* or 3"):
            export.fmu(d, "r50", tmp_path / "x.fmu", fmi=fmi)
    with pytest.raises(ValueError, match="name: "):
        fmu.fmu(d, "int", tmp_path / "x.fmu", fmi=3)
    d.save_text(tmp_path / "r50.design")
    for extra, msg in ((["--fmi", "4"], "invalid choice"), (["--scalar", "float"], "--scalar"),
                       (["--out", str(tmp_path)], "not allowed with argument")):
        with contextlib.suppress(SystemExit):  # argparse's own refusals exit with status 2
            assert export.main([str(tmp_path / "r50.design"), "--name", "r50", "--fmu", str(tmp_path / "x.fmu"),
                                *extra]) == 1
        assert msg in capsys.readouterr().err
    assert not list(tmp_path.glob("*.fmu")) and not list(tmp_path.glob(".fmu.*"))


# ---- the output file ------------------------------------------------------------------------------
def test_fmu_file_follows_the_umask_and_leaves_nothing_else(built):
    """The fixture wrote each R-50 FMU through the command line under its own umask (UMASKS): the
    file's mode is 0666 less that umask, and nothing else (no hidden temporary file) is left beside it."""
    assert built.path.stat().st_mode & 0o777 == 0o666 & ~UMASKS[built.fmi]
    assert not [p.name for p in built.path.parent.iterdir() if p.name.startswith(".")]


@pytest.mark.req("FMU-REFUSE-PATH")
def test_fmu_path_that_cannot_be_written_is_refused_before_building(tmp_path, capsys, monkeypatch):
    """An existing folder as the FMU's path, or a path in a folder that does not exist, is refused
    (ValueError "path: ..."; the command line exits 1) before anything is built or written; a failed
    build leaves nothing behind."""
    d = r50.paper_design()
    d.save_text(tmp_path / "r50.design")
    folder = tmp_path / "out"
    folder.mkdir()
    monkeypatch.setenv("CXX", "false")  # were anything built, the build would fail: the refusals come first
    assert export.main([str(tmp_path / "r50.design"), "--name", "r50", "--fmu", str(folder)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"path: {folder} is a directory" in err, err
    assert not list(folder.iterdir())
    with pytest.raises(ValueError, match="path: .* is not an existing folder"):
        fmu.fmu(d, "r50", tmp_path / "missing" / "x.fmu", fmi=3)
    with pytest.raises(RuntimeError, match="fmu: build failed"):
        fmu.fmu(d, "r50", folder / "x.fmu")
    assert not list(folder.iterdir())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "r50.design"]


# ---- FMU states: everything a state carries is checked ---------------------------------------
class _Tel(ctypes.Structure):
    """NAME_telemetry_t."""
    _fields_ = [*((n, ctypes.c_double) for n in spec.TELEMETRY), ("status", ctypes.c_uint32)]


@dataclass
class StateLayout:
    """Where things are in a serialized state (fmu_common.h's fmu_state_t): the checkpoint's entries
    (offset, shape) from byte 24 and the wrapper's io_t at io_offset."""
    entries: dict
    io_offset: int
    Io: type

    def io(self, blob):
        return self.Io.from_buffer_copy(bytes(blob), self.io_offset)

    def checkpoint(self, blob) -> dict:
        return {k: (np.frombuffer(bytes(blob), "<f8", int(np.prod(shape)), off).reshape(shape).copy()
                    if np.prod(shape) else np.zeros(shape)) for k, (off, shape) in self.entries.items()}

    def field(self, name: str) -> int:
        """The offset of an io_t field ("u_cmd", "tel.e", ...)."""
        if name.startswith("tel."):
            return self.io_offset + self.Io.tel.offset + getattr(_Tel, name[4:]).offset
        return self.io_offset + getattr(self.Io, name).offset


def _layout(b: Built, size: int) -> StateLayout:
    boolean = ctypes.c_int if b.fmi == 2 else ctypes.c_uint8  # fmi2Boolean is an int, fmi3Boolean a C bool

    class Io(ctypes.Structure):
        _fields_ = [("y_com", ctypes.c_double), ("y", ctypes.c_double),
                    ("ybar", ctypes.c_double * max(b.design.n_ybar, 1)), ("u_cmd", ctypes.c_double), ("tel", _Tel),
                    ("time", ctypes.c_double), ("nn_engaged", boolean), ("nn_applied", boolean)]

    off, entries = 24, {}  # after the layout tag, the byte count and the design id
    for e in spec.STATE:
        shape = spec.shape(e.shape, b.design.sizes)
        entries[e.name] = (off, shape)
        off += 8 * max(int(np.prod(shape)), 1)  # an empty entry is a length-1 placeholder
    lay = StateLayout(entries, size - ctypes.sizeof(Io), Io)
    assert lay.io_offset == off + 8, "the test's picture of fmu_state_t is not the FMU's"  # nn_spacing, act_delay
    return lay


def _held(s: Slave) -> tuple[np.ndarray, int, float, bool]:
    """Every output the FMU holds: (u_cmd and the telemetry, status, time, nn_engaged)."""
    out, status = s.outputs()
    if s.fmi == 3:
        return out, status, s.s.getFloat64([0])[0], s.s.getBoolean([s.vr["nn_engaged"]])[0]
    t = ctypes.c_double()
    s.s.fmi2GetRealStatus(s.s.component, 2, ctypes.byref(t))  # fmi2LastSuccessfulTime
    return out, status, t.value, bool(s.s.getBoolean([s.vr["nn_engaged"]])[0])


def _assert_held_same(a, b, where):
    (oa, sa, ta, na), (ob, sb, tb, nb) = a, b
    assert sa == sb and na == nb and bits(ta) == bits(tb), where
    assert np.array_equal(bits(oa), bits(ob)), where


def _refuse(s: Slave, call, field: str):
    """call() is refused with fmiError, and the logged message names field."""
    n = len(s.log)
    with pytest.raises(FMICallException):
        call()
    assert s.log[n:] and s.log[-1][0] == 3 and "state refused, " in s.log[-1][2] and field in s.log[-1][2], (
        field, s.log[n:])


_OUT_EDITS = [("u_cmd", v) for v in (np.nan, np.inf, -np.inf, 1e300)] + [
    (f"tel.{t}", v) for t in spec.TELEMETRY for v in (np.nan, 1e300)] + [
    ("tel.status", 1 << 11), ("tel.status", 0xFFFFFFFF), ("tel.status", int(spec.Status.NOT_INITIALISED)),
    ("time", np.nan), ("time", np.inf), ("nn_engaged", 2), ("nn_applied", 2), ("nn_engaged", 255)]


@pytest.mark.req("FMU-REFUSE-STATE")
def test_state_with_an_edited_held_output_is_refused(built):
    """u_cmd, each telemetry output, status, time and the NN switch edited to what no step holds
    (NaN, ±Inf, 1e300, unknown status bits, a Boolean byte of 2 or 255): fmiDeserializeFMUState
    refuses the bytes, and fmiSetFMUState the same edit made in a state's memory, each naming the
    field; nothing changes, and the instance continues as the controller does."""
    b = built
    rows = _stream(b.design, 7, 200)
    s, ctrl = Slave(b), Controller(b.design)
    for row in rows[:100]:
        _assert_same(s.step(*row), _expected(ctrl, *row), "before")
    st = s.get_state()
    blob = s.serialize(st)
    lay = _layout(b, len(blob))
    held = _held(s)
    for name, value in _OUT_EDITS:
        field = name.split(".")[-1]
        off = lay.field(name)
        if name == "tel.status":
            raw = struct.pack("<I", value)
        elif name.startswith("nn_"):
            raw = value.to_bytes(4 if b.fmi == 2 else 1, "little")
        else:
            raw = struct.pack("<d", value)
        edited = bytearray(blob)
        edited[off:off + len(raw)] = raw
        _refuse(s, lambda: s.deserialize(bytes(edited)), field)
        mem = s.get_state()  # the same edit in a state's memory
        ctypes.memmove(mem.value + off, raw, len(raw))
        _refuse(s, lambda: s.set_state(mem), field)
        s.free_state(mem)
        _assert_held_same(_held(s), held, f"{name} = {value}: refused, nothing changed")
    s.set_state(st)  # the unedited state restores
    _assert_held_same(_held(s), held, "the unedited state")
    s.free_state(st)
    for i, row in enumerate(rows[100:]):
        _assert_same(s.step(*row), _expected(ctrl, *row), f"after the refusals, step {100 + i}")
    s.free()


def test_rejected_sample_right_after_a_restore_holds_the_restored_outputs(built):
    """A rejected sample changes only status (u_cmd is the last valid command): right after a restore,
    into the instance that ran on or into a fresh one, the held telemetry is the restored state's, not
    what the instance computed before the restore."""
    b = built
    rows = _stream(b.design, 6, 300)
    s, ctrl = Slave(b), Controller(b.design)
    for row in rows[:150]:
        _assert_same(s.step(*row), _expected(ctrl, *row), "before")
    st = s.get_state()
    blob = s.serialize(st)
    for row in rows[150:]:
        s.step(*row)
    bad = (0.1, float("nan"), [0.0] * b.design.n_ybar, None)
    want = _expected(ctrl, *bad)
    assert want[1] & spec.Status.BAD_Y
    s.set_state(st)
    _assert_same(s.step(*bad), want, "a rejected sample after fmiSetFMUState")
    other = Slave(b, "other")
    st2 = other.deserialize(blob)
    other.set_state(st2)
    _assert_same(other.step(*bad), want, "a rejected sample after deserializing into a fresh instance")
    for i, row in enumerate(rows[150:250]):
        want = _expected(ctrl, *row)
        _assert_same(s.step(*row), want, f"restored, step {150 + i}")
        _assert_same(other.step(*row), want, f"deserialized, step {150 + i}")
    s.free_state(st)
    other.free_state(st2)
    s.free()
    other.free()


def _held_unless_used(held: np.ndarray, want):
    """The FMU's outputs after a step of which the Controller gave want: the Controller's where the
    sample was used; where it was rejected, its u_cmd and status with the telemetry held as it was (the
    Controller's own telemetry, right after its set_state, is still that of its last step)."""
    out, status = want
    if status & spec.Status.REJECTED:
        return np.array([out[0], *held[1:]]), status
    return want


_BAD_FLOATS = [np.nan, -np.nan, np.inf, -np.inf, 1e300, -1e300, 1e150, 5e-324, -0.0, 0.0, 1.0, -1.0, 2.0]
N_CORRUPTED = 2000  # per FMI version


@pytest.mark.parametrize("key", KEYS)
@pytest.mark.req("FMU-REFUSE-STATE")
def test_randomly_corrupted_states_either_refused_or_consistent(fmus, key):
    """N_CORRUPTED random edits of a serialized state (a double of the held outputs set to a bad or
    plausible value, a double anywhere after the header, or 1-3 random bytes anywhere): each is refused
    (deserialize or set; nothing changes) or accepted, and then every held output reads back as the
    state carries it, finite, with u_cmd the checkpoint's last valid command, status bits known and the
    NN switch true or false; and the FMU then steps as aofc_rt.Controller restored from the same
    checkpoint, bit for bit. Refusals and acceptances both occur."""
    b = fmus(key)
    rng = np.random.default_rng(0x5747 + b.fmi)
    rows = _stream(b.design, 8, 160)
    s = Slave(b)
    for row in rows[:120]:
        s.step(*row)
    st = s.get_state()
    blob = s.serialize(st)
    s.free_state(st)
    lay = _layout(b, len(blob))
    known = 0
    for bit in spec.Status.__members__.values():
        known |= int(bit)
    valid = (0.1 * min(float(b.design.params["y_com_max"]), 1.0), 0.01, [0.0] * b.design.n_ybar)
    rejected = (float("nan"), 0.0, [0.0] * b.design.n_ybar, None)
    counts = {"accepted": 0, "refused": 0}
    for trial in range(N_CORRUPTED):
        edited = bytearray(blob)
        kind = rng.integers(0, 3)
        if kind < 2:  # a double: of the held outputs, or anywhere after the header
            lo = lay.io_offset if kind == 0 else 24
            off = lo + 8 * int(rng.integers(0, (len(blob) - lo) // 8))
            old = struct.unpack_from("<d", edited, off)[0]
            pick = rng.integers(0, len(_BAD_FLOATS) + 2)
            v = (_BAD_FLOATS[pick] if pick < len(_BAD_FLOATS) else
                 np.nextafter(old, np.inf) if pick == len(_BAD_FLOATS) else old * (1 + rng.standard_normal()))
            struct.pack_into("<d", edited, off, v)
        else:
            for _ in range(rng.integers(1, 4)):
                edited[rng.integers(0, len(blob))] = rng.integers(0, 256)
        before = _held(s)
        try:
            state = s.deserialize(bytes(edited))
        except FMICallException:
            counts["refused"] += 1
            _assert_held_same(_held(s), before, f"trial {trial}: refused at deserialization, nothing changed")
            continue
        try:
            s.set_state(state)
        except FMICallException:
            counts["refused"] += 1
            _assert_held_same(_held(s), before, f"trial {trial}: refused, nothing changed")
            continue
        finally:
            s.free_state(state)
        counts["accepted"] += 1
        io, ckpt = lay.io(edited), lay.checkpoint(edited)
        out, status, t, nn = held = _held(s)
        carried = np.array([io.u_cmd, *(getattr(io.tel, n) for n in OUT_REAL[1:])])
        _assert_held_same(held, (carried, io.tel.status, io.time, bool(io.nn_engaged)), f"trial {trial}: held")
        assert np.isfinite(out).all() and np.isfinite(t), f"trial {trial}: {out}, {t}"
        assert bits(out[0]) == bits(ckpt["u_last"][0]), f"trial {trial}: u_cmd is not the last valid command"
        assert status & ~known == 0 and io.nn_engaged in (0, 1) and io.nn_applied in (0, 1), f"trial {trial}"
        ctrl = Controller(b.design)
        ctrl.set_state(ckpt)  # the same core: what the FMU accepted, the Controller accepts
        nn_change = bool(io.nn_engaged) if io.nn_engaged != io.nn_applied else None
        s.t = t
        _assert_same(s.step(*valid), _held_unless_used(out, _expected(ctrl, *valid, nn_change)),
                     f"trial {trial}: a valid sample")
        out = s.outputs()[0]
        _assert_same(s.step(*rejected), _held_unless_used(out, _expected(ctrl, *rejected)), f"trial {trial}: a NaN")
    print(f"FMI {b.fmi}: {N_CORRUPTED} corrupted states, {counts['accepted']} accepted, {counts['refused']} refused")
    assert counts["accepted"] > N_CORRUPTED // 20 and counts["refused"] > N_CORRUPTED // 4, counts
    s.free()


# ---- every documented refusal ---------------------------------------------------------------------
def _u32(*v):
    return (ctypes.c_uint32 * max(len(v), 1))(*v)


def _f64(n=1):
    return (ctypes.c_double * n)()


def _refusals2(s: Slave, b: Built):
    """(call, what the logged message says) for each refusal of the FMI 2 wrapper on a live instance."""
    f, c, vr = s.s, s.s.component, s.vr
    none_vr = [0, 3 + b.design.n_ybar, 89, 91, 99, vr["status"] + 1, vr["status"]]  # time is FMI 3's only
    st = f.getFMUstate()
    size = ctypes.c_size_t()
    f.fmi2SerializedFMUstateSize(c, st, ctypes.byref(size))
    blob = f.serializeFMUstate(st)
    calls = [(lambda v=v: f.fmi2GetReal(c, _u32(v), 1, _f64()), f"no Real variable has value reference {v}")
             for v in none_vr]
    calls += [(lambda v=v: f.fmi2SetReal(c, _u32(v), 1, _f64()), f"value reference {v} is not a Real input")
              for v in (vr["u_cmd"], vr["e"], vr["status"], vr["nn_engaged"], 3 + b.design.n_ybar)]
    calls += [
        (lambda: f.fmi2GetReal(c, None, 1, _f64()), "NULL array"),
        (lambda: f.fmi2SetReal(c, _u32(1), 1, None), "NULL array"),
        (lambda: f.fmi2GetInteger(c, _u32(vr["u_cmd"]), 1, (ctypes.c_int * 1)()),
         f"no Integer variable has value reference {vr['u_cmd']}"),
        (lambda: f.fmi2GetInteger(c, None, 1, None), "NULL array"),
        (lambda: f.fmi2SetInteger(c, _u32(vr["status"]), 1, (ctypes.c_int * 1)()), "the FMU has no Integer input"),
        (lambda: f.fmi2GetBoolean(c, _u32(vr["y"]), 1, (ctypes.c_int * 1)()),
         f"no Boolean variable has value reference {vr['y']}"),
        (lambda: f.fmi2SetBoolean(c, _u32(vr["u_cmd"]), 1, (ctypes.c_int * 1)(1)),
         f"value reference {vr['u_cmd']} is not a Boolean input"),
        (lambda: f.fmi2GetBoolean(c, _u32(vr["nn_engaged"]), 1, None), "NULL array"),
        (lambda: f.fmi2SetBoolean(c, None, 1, None), "NULL array"),
        (lambda: f.fmi2GetString(c, _u32(1), 1, (ctypes.c_char_p * 1)()), "the FMU has no String variable"),
        (lambda: f.fmi2SetString(c, _u32(1), 1, (ctypes.c_char_p * 1)()), "the FMU has no String variable"),
        (lambda: f.fmi2SetupExperiment(c, False, 0.0, 0.0, False, 0.0), "only after fmi2Instantiate"),
        (lambda: f.fmi2DoStep(c, float("nan"), b.design.dt, False), "currentCommunicationPoint: must be finite"),
        (lambda: f.fmi2DoStep(c, float("inf"), b.design.dt, False), "currentCommunicationPoint: must be finite"),
        (lambda: f.fmi2EnterInitializationMode(c), "only after fmi2Instantiate"),
        (lambda: f.fmi2ExitInitializationMode(c), "only in initialization mode"),
        (lambda: f.fmi2GetFMUstate(c, None), "FMUstate is NULL"),
        (lambda: f.fmi2SetFMUstate(c, None), "not an FMU state of this FMU and design"),
        (lambda: f.fmi2SerializedFMUstateSize(c, st, None), "size is NULL"),
        (lambda: f.fmi2SerializeFMUstate(c, None, ctypes.create_string_buffer(size.value), size),
         "not an FMU state of this FMU"),
        (lambda: f.fmi2SerializeFMUstate(c, st, ctypes.create_string_buffer(size.value), size.value - 1),
         "smaller than fmi2SerializedFMUstateSize"),
        (lambda: f.fmi2SerializeFMUstate(c, st, None, size), "the buffer is NULL"),
        (lambda: f.fmi2DeSerializeFMUstate(c, ctypes.create_string_buffer(blob, len(blob)), len(blob), None),
         "NULL pointer"),
        (lambda: f.fmi2DeSerializeFMUstate(c, None, len(blob), ctypes.byref(ctypes.c_void_p())), "NULL pointer"),
        (lambda: f.deSerializeFMUstate(blob[:-8]), "the size is not this FMU's state size"),
        (lambda: f.deSerializeFMUstate(blob + bytes(8)), "the size is not this FMU's state size"),
        (lambda: f.deSerializeFMUstate(b"x" + blob[1:]), "not a state of this FMU (layout or design id differs)"),
        (lambda: f.deSerializeFMUstate(blob[:4] + b"\0\0\0\0" + blob[8:]), "not a state of this FMU"),
        (lambda: f.fmi2GetDirectionalDerivative(c, _u32(vr["u_cmd"]), 1, _u32(vr["y"]), 1, _f64(), _f64()),
         "not provided (providesDirectionalDerivative=false)"),
        (lambda: f.fmi2SetRealInputDerivatives(c, _u32(vr["y"]), 1, (ctypes.c_int * 1)(1), _f64()),
         "canInterpolateInputs=false"),
        (lambda: f.fmi2GetRealOutputDerivatives(c, _u32(vr["u_cmd"]), 1, (ctypes.c_int * 1)(1), _f64()),
         "maxOutputDerivativeOrder=0"),
        (lambda: f.fmi2CancelStep(c), "fmi2DoStep never returns fmi2Pending"),
        (lambda: f.fmi2GetStatus(c, 0, ctypes.byref(ctypes.c_int())), "no asynchronous step: nothing to report"),
        (lambda: f.fmi2GetRealStatus(c, 0, ctypes.byref(ctypes.c_double())), "only fmi2LastSuccessfulTime"),
        (lambda: f.fmi2GetRealStatus(c, 2, None), "only fmi2LastSuccessfulTime"),
        (lambda: f.fmi2GetIntegerStatus(c, 0, ctypes.byref(ctypes.c_int())), "no Integer status"),
        (lambda: f.fmi2GetBooleanStatus(c, 0, ctypes.byref(ctypes.c_int())), "only fmi2Terminated"),
        (lambda: f.fmi2GetStringStatus(c, 0, ctypes.byref(ctypes.c_char_p())), "no String status"),
    ]
    return calls, lambda: f.freeFMUstate(st)


def _refusals3(s: Slave, b: Built):
    """The same for the FMI 3 wrapper (its "not supported" functions: test_fmi3_functions_that_do_not_apply...)."""
    f, c, vr = s.s, s.s.component, s.vr
    none_vr = [3 + b.design.n_ybar, 89, 91, 99, vr["status"] + 1, vr["status"]]
    st = f.getFMUState()
    size = ctypes.c_size_t()
    f.fmi3SerializedFMUStateSize(c, st, ctypes.byref(size))
    blob = f.serializeFMUState(st)
    b1 = (ctypes.c_bool * 1)
    calls = [(lambda v=v: f.fmi3GetFloat64(c, _u32(v), 1, _f64(), 1), f"no Float64 variable has value reference {v}")
             for v in none_vr]
    calls += [(lambda v=v: f.fmi3SetFloat64(c, _u32(v), 1, _f64(), 1), f"value reference {v} is not a Float64 input")
              for v in (0, vr["u_cmd"], vr["e"], vr["status"], vr["nn_engaged"], 3 + b.design.n_ybar)]
    calls += [
        (lambda: f.fmi3GetFloat64(c, _u32(1), 1, _f64(2), 2), "nValues must equal nValueReferences"),
        (lambda: f.fmi3SetFloat64(c, _u32(1, 2), 2, _f64(2), 1), "nValues must equal nValueReferences"),
        (lambda: f.fmi3GetFloat64(c, None, 1, _f64(), 1), "NULL array"),
        (lambda: f.fmi3SetFloat64(c, _u32(1), 1, None, 1), "NULL array"),
        (lambda: f.fmi3GetUInt32(c, _u32(vr["u_cmd"]), 1, (ctypes.c_uint32 * 1)(), 1),
         f"no UInt32 variable has value reference {vr['u_cmd']}"),
        (lambda: f.fmi3GetUInt32(c, _u32(vr["status"]), 1, (ctypes.c_uint32 * 2)(), 2), "nValues must equal"),
        (lambda: f.fmi3SetUInt32(c, _u32(vr["status"]), 1, (ctypes.c_uint32 * 1)(), 1), "the FMU has no UInt32 input"),
        (lambda: f.fmi3GetBoolean(c, _u32(vr["y"]), 1, b1(), 1), f"no Boolean variable has value reference {vr['y']}"),
        (lambda: f.fmi3SetBoolean(c, _u32(vr["u_cmd"]), 1, b1(True), 1),
         f"value reference {vr['u_cmd']} is not a Boolean input"),
        (lambda: f.fmi3SetBoolean(c, _u32(vr["nn_engaged"]), 1, b1(True), 0), "nValues must equal"),
        (lambda: f.fmi3GetBoolean(c, None, 1, None, 1), "NULL array"),
        (lambda: f.fmi3GetFloat32(c, _u32(1), 1, (ctypes.c_float * 1)(), 1), "the FMU has no Float32 variable"),
        (lambda: f.fmi3SetInt64(c, _u32(1), 1, (ctypes.c_int64 * 1)(), 1), "the FMU has no Int64 variable"),
        (lambda: f.fmi3GetString(c, _u32(1), 1, (ctypes.c_char_p * 1)(), 1), "the FMU has no String variable"),
        (lambda: f.fmi3GetBinary(c, _u32(1), 1, (ctypes.c_size_t * 1)(), (ctypes.POINTER(ctypes.c_uint8) * 1)(), 1),
         "the FMU has no Binary variable"),
        (lambda: f.fmi3SetBinary(c, _u32(1), 1, (ctypes.c_size_t * 1)(), (ctypes.POINTER(ctypes.c_uint8) * 1)(), 1),
         "the FMU has no Binary variable"),
        (lambda: f.fmi3GetOutputDerivatives(c, _u32(vr["u_cmd"]), 1, (ctypes.c_int32 * 1)(1), _f64(), 1),
         "not supported: maxOutputDerivativeOrder=0"),
        (lambda: f.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0),
         "only after fmi3InstantiateCoSimulation or fmi3Reset"),
        (lambda: f.fmi3ExitInitializationMode(c), "only in initialization mode"),
        (lambda: f.doStep(float("nan"), b.design.dt), "currentCommunicationPoint: must be finite"),
        (lambda: f.fmi3GetFMUState(c, None), "FMUState is NULL"),
        (lambda: f.fmi3SetFMUState(c, None), "not an FMU state of this FMU and design"),
        (lambda: f.fmi3SerializedFMUStateSize(c, st, None), "size is NULL"),
        (lambda: f.fmi3SerializeFMUState(c, None, (ctypes.c_uint8 * size.value)(), size),
         "not an FMU state of this FMU"),
        (lambda: f.fmi3SerializeFMUState(c, st, (ctypes.c_uint8 * size.value)(), size.value - 1),
         "smaller than fmi3SerializedFMUStateSize"),
        (lambda: f.fmi3DeserializeFMUState(c, (ctypes.c_uint8 * len(blob)).from_buffer_copy(blob), len(blob), None),
         "NULL pointer"),
        (lambda: f.deserializeFMUState(blob[:-8]), "the size is not this FMU's state size"),
        (lambda: f.deserializeFMUState(b"x" + blob[1:]), "not a state of this FMU (layout or design id differs)"),
    ]
    return calls, lambda: f.freeFMUState(st)


@pytest.mark.req("FMU-REFUSE-ARGS", "FMU-REFUSE-STATE")
def test_every_documented_refusal_is_logged_and_changes_nothing(built):
    """Each refusal of the wrapper (a value reference the model lacks or of the wrong type or
    causality, NULL arrays, nValues, calls in the wrong phase, the state functions' NULL, size and
    foreign-state checks, the functions that do not apply): fmiError and one logged error naming
    it; the held outputs stay and the instance then steps as the controller does. Before
    initialisation, doStep (and FMI 3's fmi3EnterStepMode) is refused; fmi2GetRealStatus and
    fmi2GetBooleanStatus answer what they provide."""
    b = built
    rows = _stream(b.design, 9, 120)
    s, ctrl = Slave(b), Controller(b.design)
    for row in rows[:60]:
        _assert_same(s.step(*row), _expected(ctrl, *row), "before")
    held = _held(s)
    calls, done = (_refusals2 if b.fmi == 2 else _refusals3)(s, b)
    for i, (call, message) in enumerate(calls):
        n = len(s.log)
        with pytest.raises(FMICallException):
            call()
        assert len(s.log) == n + 1 and s.log[-1][0] == 3 and message in s.log[-1][2], (i, message, s.log[n:])
        assert s.log[-1][1] == "logStatusError"
        _assert_held_same(_held(s), held, f"after refusal {i} ({message})")
    done()
    if b.fmi == 2:
        t, term = ctypes.c_double(), ctypes.c_int(1)
        s.s.fmi2GetRealStatus(s.s.component, 2, ctypes.byref(t))
        s.s.fmi2GetBooleanStatus(s.s.component, 3, ctypes.byref(term))
        assert t.value == s.t and term.value == 0  # the end of the last step
    for i, row in enumerate(rows[60:]):
        _assert_same(s.step(*row), _expected(ctrl, *row), f"after the refusals, step {60 + i}")
    s.s.reset()  # instantiated, not initialised: no step yet
    _refuse_message(s, lambda: s.s.doStep(0.0, b.design.dt), "only ")
    if b.fmi == 3:
        _refuse_message(s, lambda: s.s.enterStepMode(), "only after fmi3ExitInitializationMode")
        _refuse_message(s, lambda: s.s.enterInitializationMode(startTime=float("nan")), "startTime: must be finite")
    else:
        _refuse_message(s, lambda: s.s.exitInitializationMode(), "only in initialization mode")
        _refuse_message(s, lambda: s.s.setupExperiment(startTime=float("inf")), "startTime: must be finite")
    s._initialize()
    ctrl = Controller(b.design)
    _assert_same(s.step(*rows[0]), _expected(ctrl, *rows[0]), "after fmiReset")
    s.free()


def _refuse_message(s: Slave, call, message: str):
    n = len(s.log)
    with pytest.raises(FMICallException):
        call()
    assert s.log[n:] and s.log[-1][0] == 3 and message in s.log[-1][2], (message, s.log[n:])


@pytest.mark.req("FMU-REFUSE-INSTANTIATE")
def test_fmi2_instantiation_refusals_are_logged(fmus):
    """fmi2Instantiate refuses (NULL, and a logged reason) an empty instance name, model exchange,
    another GUID and an allocateMemory that returns NULL; without callbacks it returns NULL."""
    b = fmus("r50")
    s = Slave(b)
    f, guid = s.s, b.md.guid.encode()
    log: list[bytes] = []
    keep = []

    def callbacks(alloc):
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, cat, msg: log.append(msg))
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(alloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(lambda p: None)
        keep.append(cb)
        return ctypes.byref(cb)

    null = callbacks(lambda n, size: None)  # the first three are refused before anything is allocated
    for args, message in (((b"", 1, guid, b"", null), b"instanceName must be a non-empty string"),
                          ((b"m", 0, guid, b"", null), b"co-simulation only (fmi2CoSimulation)"),
                          ((b"m", 1, b"{another}", b"", null), b"fmuGUID is not this FMU's"),
                          ((b"m", 1, guid, b"", null), b"allocateMemory returned NULL")):
        n = len(log)
        assert not f.fmi2Instantiate(*args, False, False)
        assert len(log) == n + 1 and message in log[-1], (message, log[n:])
    assert not f.fmi2Instantiate(b"m", 1, guid, b"", None, False, False)
    s.free()


_UBSAN_SESSION = r"""
import ctypes, sys
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
unzipdir, offset = sys.argv[1], int(sys.argv[2])
md = read_model_description(unzipdir)
s = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="r50", instanceName="u")
s.instantiate()
s.enterInitializationMode(startTime=0.0)
s.exitInitializationMode()
dt = float(md.defaultExperiment.stepSize)
s.doStep(0.0, dt)
st = s.getFMUState()
blob = bytearray(s.serializeFMUState(st))
blob[offset] = 2
verdicts = []
try:
    st2 = s.deserializeFMUState(bytes(blob))
    s.setFMUState(st2)
    verdicts.append("deserialized and set")
except FMICallException:
    verdicts.append("refused")
ctypes.memmove(st.value + offset, b"\x02", 1)  # the same byte in a state's memory
try:
    s.setFMUState(st)
    verdicts.append("set")
except FMICallException:
    verdicts.append("refused")
s.doStep(dt, dt)
print(" ".join(verdicts), s.getBoolean([90])[0])
"""


@pytest.mark.slow
def test_fmi3_boolean_byte_of_2_is_refused_under_ubsan(tmp_path, monkeypatch):
    """The FMI 3 wrapper built with UBSan's bool check: a state whose nn_engaged byte is 2, as bytes or
    in a state's memory, is refused before any load of it as a C bool (UBSan reports nothing)."""
    san = ["-fsanitize=bool,undefined", "-fno-omit-frame-pointer"]
    monkeypatch.setattr(fmu, "CFLAGS", [*fmu.CFLAGS, *san])
    monkeypatch.setattr(fmu, "_LDFLAGS", [*fmu._LDFLAGS, *san])
    d = r50.paper_design()
    path = fmu.fmu(d, "r50", tmp_path / "u.fmu", fmi=3)
    unzipdir = extract(str(path), str(tmp_path / "x"))
    b = Built(d, "r50", Path(path), unzipdir, read_model_description(str(path)), 3)
    deps = subprocess.run(["ldd", str(b.so)], capture_output=True, text=True, check=True).stdout
    assert "libubsan" in deps  # the sanitizer is in
    offset = _layout(b, len(_serialized_state(b))).field("nn_engaged")
    p = subprocess.run([sys.executable, "-c", _UBSAN_SESSION, unzipdir, str(offset)], capture_output=True,
                       text=True, env={**os.environ, "UBSAN_OPTIONS": "print_stacktrace=1"})
    assert "runtime error" not in p.stderr, p.stderr
    # fmpy's default logger prints the two refusals; the session's verdicts are the last line.
    assert p.returncode == 0 and p.stdout.splitlines()[-1].split() == ["refused", "refused", "True"], (p.stdout,
                                                                                                      p.stderr)
    assert p.stdout.count("nn_engaged: must be 0 or 1") == 2


def _serialized_state(b: Built) -> bytes:
    s = Slave(b)
    st = s.get_state()
    blob = s.serialize(st)
    s.free_state(st)
    s.free()
    return blob
