"""The stress streams that bound the step on the targets (cross/traces.py STREAMS, timed by
cross/fw/timing.c under make cross) and the goals cross/footprint.py fails make cross on.

Each stream must drive the path it is named for: checked here on the x86 core, whose outputs every
target reproduces bit for bit on the paper and random traces (docs/deploy.md)."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from aofc_rt import Controller, spec

CROSS = Path(__file__).resolve().parents[2] / "cross"


def _load(name):
    spec_ = importlib.util.spec_from_file_location(f"cross_{name}", CROSS / f"{name}.py")
    mod = importlib.util.module_from_spec(spec_)
    sys.modules[spec_.name] = mod
    spec_.loader.exec_module(mod)
    return mod


traces = _load("traces")
footprint = _load("footprint")


@pytest.fixture(scope="module")
def streams():
    d = traces.design()
    paper, _ = traces.paper_records(d)
    inputs = {"paper": paper, "random": traces.random_records(d), **traces.stress_records(d, paper)}
    variants = traces.variant_designs(d)
    designs = {"r50": d, "r50p": variants["projection"], "r50a": variants["anchors_double"]}
    return d, inputs, designs


def _run(design, recs):
    """The trace on the C++ core as cross/fw/timing.c runs it: per timed step the status, and the
    final state."""
    c = Controller(design)
    slots, status = {}, []
    for op, arg, y_com, y, ybar in recs:
        if op == traces.STEP:
            c.step(float(y_com), float(y), np.array(ybar, dtype=np.float64))
            if arg == 0:
                status.append(c.telemetry()["status"])
        elif op == traces.ENGAGE:
            c.engage(bool(arg))
        elif op == traces.SAVE:
            slots[arg] = c.state()
        elif op == traces.RESET:
            c.reset()
        elif op in (traces.RESTORE, traces.RESTORE_MOD):
            st = {k: v.copy() for k, v in slots[arg & 0xFF].items()}
            if op == traces.RESTORE_MOD:
                st[("W", "x_rm", "nn_on")[arg >> 8]][0] = float(y_com)
            try:
                c.set_state(st)
            except ValueError:
                pass
    return np.array(status, dtype=np.int64), c.state()


def _share(status, bit):
    return float(np.mean(status & int(bit) != 0))


@pytest.mark.req("TIMING-BOUND")
def test_each_stream_drives_its_path(streams):
    d, inputs, designs = streams
    names = [s for s, _, _ in traces.STREAMS]
    assert len(names) == len(set(names)) and {a for _, _, a in traces.STREAMS} == {"r50", *footprint.VARIANTS}
    out = {s: _run(designs[api], inputs[inp]) for s, inp, api in traces.STREAMS}
    S = spec.Status
    # W and V scaled back onto their balls on (nearly) every step of the projection stream only.
    assert _share(out["projection"][0], S.W_PROJECTED) > 0.99 and _share(out["projection"][0], S.V_PROJECTED) > 0.95
    assert _share(out["large_errors"][0], S.W_PROJECTED) == 0.0
    # bad_samples: each odd step refused or clamped for its bad input, unless that input is the
    # subnormal or -0 (accepted: kinds 4 and 5 of the stream); no even step flagged.
    bad = int(S.BAD_Y_COM | S.BAD_Y | S.BAD_YBAR | S.RANGE_Y_COM | S.RANGE_Y | S.RANGE_YBAR)
    j = np.arange(out["bad_samples"][0].size)
    flagged = out["bad_samples"][0] & bad != 0
    assert np.array_equal(flagged, (j % 2 == 1) & ~np.isin((j // 6) % 9, (4, 5)))
    # The edge restores: rejections, then the safe state, twenty times.
    assert np.count_nonzero(out["recovery"][0] & int(S.RECOVERED)) == 20
    assert np.count_nonzero(out["recovery"][0] & int(S.NONFINITE_INTERNAL)) >= 20
    # The tiny-weights streams end with every weight flushed to 0 (to exactly the anchors' flush).
    for s in ("tiny_weights", "subnormal_anchors"):
        st = out[s][1]
        assert not np.any(st["W"]) and not np.any(st["V"]), s
        assert out[s][0].size == 8000 and not np.any(out[s][0])
    # The anchors are subnormal in each scalar.
    for tag, dtype in (("double", np.float64), ("float", np.float32)):
        w0 = traces.variant_designs(d)[f"anchors_{tag}"].params["W0"].astype(dtype)
        assert np.all((np.abs(w0) > 0) & (np.abs(w0) < np.finfo(dtype).tiny)), tag
    # Lead-ins are untimed; every stream has timed steps.
    assert all(np.size(out[s][0]) > 0 for s in names)


def _row(**over):
    r = {"cpu": "m7", "scalar": "double", "flash_step": 12000, "flash_api": 16000, "sizeof_t": 2000,
         "stack_static": 504, "stack_streams": 504, "stack_painted": 504, "insn_bound": 3000, "insn": 2400,
         "stack_static_unknown": []}
    r.update(over)
    return r


@pytest.mark.req("TIMING-BOUND")
def test_footprint_fails_on_each_goal():
    assert footprint.unmet([_row()]) == []
    for key, value, words in (
            ("insn_bound", 4040, "worst-case instructions per step (bound) 4,040 > 4,000"),
            ("stack_static", 520, "static step stack 520 > 512"),
            ("stack_streams", 508, "painted step stack (every stream) over the static bound 508 > 504"),
            ("flash_api", 16 * 1024 + 4, "flash of the whole C API 16,388 > 16,384"),
            ("insn", 2501, "mean instructions per step 2,501 > 2,500"),
            ("stack_static_unknown", ["sqrt"], "callees the static stack bound cannot size 1 > 0")):
        assert footprint.unmet([_row(**{key: value})]) == [f"Cortex-M7 double: {words}"], key
    # The M4F has no mean goal; its bound has.
    assert footprint.unmet([_row(cpu="m4", scalar="float", sizeof_t=1000, insn=9999)]) == []
    assert footprint.unmet([_row(cpu="m4", scalar="float", sizeof_t=1000, insn_bound=4001)]) != []


def test_footprint_reads_the_streams_the_firmware_prints():
    v = {"stream projection steps": 2600, "stream projection ticks": 180000, "stream projection max ticks": 73,
         "stream projection max at record": 5, "stream projection max stack": 504, "timed steps": 2600}
    assert footprint.streams(v) == {"projection": {"steps": 2600, "ticks": 180000, "max ticks": 73,
                                                   "max at record": 5, "max stack": 504}}
