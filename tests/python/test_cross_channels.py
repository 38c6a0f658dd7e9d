"""The several-channel part of make cross (cross/cross.mk, channels): the three designs, the trace's
checkpoint edits and the goals cross/footprint.py fails make cross on. The replay itself runs under
make cross (every target's records against x86-64, x86-64 double against aofc_rt.MultiController)."""
from __future__ import annotations

import importlib.util
import struct
import sys
from pathlib import Path

import numpy as np

from aofc_rt import c_api

CROSS = Path(__file__).resolve().parents[2] / "cross"


def _load(name):
    spec_ = importlib.util.spec_from_file_location(f"cross_{name}", CROSS / f"{name}.py")
    mod = importlib.util.module_from_spec(spec_)
    sys.modules[spec_.name] = mod
    spec_.loader.exec_module(mod)
    return mod


traces = _load("traces")
footprint = _load("footprint")


def test_channels_are_r50_sized_at_one_rate_and_share_traits():
    ds = traces.channel_designs()
    assert len(ds) == 3 and len({d.dt for d in ds}) == 1 and len({d.dims for d in ds}) == 1
    files = c_api.generate_channels(ds, "r50m")
    traits = {next(line for line in files[f"r50m_ch{i}.hpp"].splitlines() if "using Traits" in line) for i in range(3)}
    assert len(traits) == 1, "one set of Traits: the channels share the core's code"
    assert len({files[f"r50m_ch{i}.cpp"] for i in range(3)}) == 3, "three tunings, not one design thrice"


def test_restore_edits_land_on_the_named_value():
    """RESTORE_MOD's byte offsets (per scalar) point at the entry's first value in NAME_checkpoint_t:
    the reference output's checkpoint bytes hold the saved value there."""
    ds = traces.channel_designs()
    recs = traces.channel_records(ds, 8, n=320)  # up to the first save (sample 300)
    out, _ = traces.channel_reference_outputs(ds, recs)
    sb, n, rsize, n_ch = struct.unpack_from("<4I", out, 8)
    assert (sb, n_ch) == (8, 3)
    ck0 = 24 + (n - 1) * rsize + 8 + n_ch * (8 + 13 * sb)
    from aofc_rt import MultiController
    mc = MultiController(ds, backend="reference")
    for op, arg, y_com, y, ybar in recs:
        if op == traces.STEP:
            mc.step(list(y_com), list(y), [[v] for v in ybar])
        elif op == traces.ENGAGE:
            ch, on = (arg & 0xFFFF) - traces.ENGAGE_BIAS, bool(arg >> 16)
            if ch == -1:
                mc.engage(on)
            elif 0 <= ch < 3:
                mc.engage(on, ch)
    states = mc.state()
    for (ch, key), o in traces._checkpoint_offsets(ds, 8).items():
        want = np.asarray(states[ch][key], dtype=np.float64).reshape(-1)
        got = struct.unpack_from("<d", out, ck0 + o)[0]
        assert np.float64(got).view(np.uint64) == (want[0].view(np.uint64) if want.size else 0), (ch, key)
    assert traces._checkpoint_offsets(ds, 4)[(2, "nn_on")] < traces._checkpoint_offsets(ds, 8)[(2, "nn_on")]


def _channels(**kw):
    c = {"cpu": "m7", "scalar": "double", "channels": 3, "flash_step": 15000, "flash_api": 20000, "ram_step": 6048,
         "ram_api": 7900, "sizeof_t": 6048, "sizeof_checkpoint": 1848, "stack_step": 500, "stack_restore": 3000,
         "stack_static": 512, "stack_static_unknown": []}
    c.update(kw)
    return c


def test_footprint_fails_on_each_channel_goal():
    assert footprint.channel_unmet(_channels()) == []
    assert footprint.channel_unmet(_channels(sizeof_t=6 * 1024, flash_api=24 * 1024)) == []
    assert footprint.channel_unmet(_channels(sizeof_t=6 * 1024 + 1)) == [
        "Cortex-M7 double, three channels: RAM of the controllers 6,145 > 6,144"]
    flash = ["Cortex-M7 double, three channels: flash of the whole C API 24,577 > 24,576"]
    over = _channels(flash_api=24 * 1024 + 1)
    reported = "flash" in footprint.CHANNEL_GOALS_REPORTED_ONLY  # a goal tabled as unmet, not failing the run
    assert footprint.channel_unmet(over) == ([] if reported else flash)
    assert footprint.channel_unmet(over, enforced=False) == (flash if reported else [])
    assert footprint.channel_unmet(_channels(stack_step=513)) == [
        "Cortex-M7 double, three channels: painted step stack 513 > the static bound 512"]
    assert footprint.channel_unmet(_channels(stack_static_unknown=["memcpy"])) == [
        "Cortex-M7 double, three channels: callees the static stack bound cannot size: memcpy"]
    text = footprint.channel_tables(_channels(sizeof_t=7000))
    assert "| RAM of the three controllers (sizeof(NAME_t)) ≤ 6 KiB, Cortex-M7 double | 7,000 B | no |" in text
