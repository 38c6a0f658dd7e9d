"""Golden traces for the cross targets (docs/deploy.md, "Cross targets").

A trace is a list of operations on one controller of the R-50 paper design: steps with
(y_com, y, ybar), engage/disengage, checkpoint save/restore (also of checkpoints altered to be
refused or to sit at the edge of what step can compute on) and reset. Every target replays it with
cross/replay.c and writes one output record per operation: the command, NAME_status, the
telemetry, the return code and the checkpoint, as raw bits. Formats (little-endian, S = the
scalar, 8 or 4 bytes):

  trace:  "AOFCTRC1" u32 scalar_bytes u32 n_ybar u32 n_records u32 0,
          then per record: u32 op u32 arg S y_com S y S ybar[n_ybar]
  output: "AOFCOUT1" u32 scalar_bytes u32 n_records u32 record_bytes u32 0,
          then per record: u32 op i32 rc u32 status u32 telemetry.status S u S telemetry[12]
          then the bytes of NAME_checkpoint_t after NAME_save: S entries in AOFC_CHECKPOINT
          order (histories at the lengths in use, an empty entry a placeholder 0), i32 nn_spacing
          i32 act_delay

Stress streams (docs/deploy.md, "Worst case per step"): the firmware times every step of each,
its worst case bounding the step's instructions. A STEP record with arg 1 is a lead-in, run but
not timed. Two streams run on a variant of the design, exported under its own name (STREAMS):

  realistic          the paper trace
  saturated          y_com held at 0.5 rad, theta = q = 0: the actuator model saturated
  hedges             y_com +-0.5 rad every 0.25 s, theta = q = 0: delay, lag, rate and position
                     limits all engaged, v_h never zero
  large_errors       y_com +-1 rad every 1 s against theta = sin(2 pi 1.1 t + 1): |e| up to 2 rad
  projection         large_errors with W_max = V_max = 0.02 (variant r50p): W and V projected
  tiny_weights       the paper run as lead-in, then 40 s of zeros: the weights decay through the
                     flush of tiny values to 0
  subnormal_anchors  tiny_weights with W0, V0 = +-(a subnormal of the scalar) (variant r50a)
  bad_samples        the paper inputs with one input bad (NaN, inf, beyond its bound, ...) on
                     every other step
  recovery           a checkpoint at the edge of the state bounds restored every 20 steps: the
                     steps reject it until the safe state is taken, then recover
  random             the random trace

Several channels (docs/deploy.md, "Several channels"): one C API of three R-50-sized channels
(channel_designs), replayed through cross/replay_multi.c. Its trace and output files:

  trace:  "AOFCTRCM" u32 scalar_bytes u32 n_channels u32 n_ybar u32 n_records,
          then per record: u32 op u32 arg S y_com[N] S y[N] S ybar[n_ybar]
  output: "AOFCOUTM" u32 scalar_bytes u32 n_records u32 record_bytes u32 n_channels,
          then per record: u32 op i32 rc, per channel u32 NAME_status u32 telemetry.status S u
          S telemetry[12], then the bytes of NAME_checkpoint_t after NAME_save (each channel's
          checkpoint as above, one after the other)

Usage:
  traces.py write OUT_DIR          the traces (paper, random; double and float) and, for double,
                                   the NumPy reference's outputs (OUT_DIR/python/*.out); the stress
                                   inputs OUT_DIR/stress/INPUT_SCALAR.trc and the variants' designs
                                   OUT_DIR/stress/VARIANT[_SCALAR].design
  traces.py write-channels OUT_DIR the channels' designs OUT_DIR/chI.design, the trace
                                   OUT_DIR/channels_SCALAR.trc and, for double, what
                                   aofc_rt.MultiController (reference backend) gives for it
                                   (OUT_DIR/python/channels_double.out)
  traces.py compare A B            bit for bit; prints the first differing record and field
  traces.py header OUT NAME=TRACE[:GOLDEN] ...
                                   a C header with each trace and each golden record's FNV-1a 64
                                   digest (a trace alone without GOLDEN), for the firmware
  traces.py stress-header OUT STRESS_DIR SCALAR
                                   the stress inputs as C arrays and CROSS_STREAMS, the X-macro
                                   of STREAMS, for the firmware
"""
from __future__ import annotations

import math
import struct
import sys
from pathlib import Path

import numpy as np

from aofc_rt import reference, spec, validation

TELEMETRY, CHECKPOINT = spec.TELEMETRY, spec.STATE_KEYS  # the core's lists, as NAME.h has them

# Operations (cross/replay.h has the same numbers).
STEP, ENGAGE, SAVE, RESTORE, RESET, RESTORE_MOD = range(6)
# RESTORE_MOD: arg = slot | field << 8; the checkpoint in slot with that entry's first value set
# to the record's y_com, restored (the slot itself is unchanged).
MOD_W0, MOD_X_RM0, MOD_NN_ON = range(3)
# aofc::Result: what NAME_restore returns for a refused checkpoint.
RESULT = {"must be finite": 1, "beyond": 2, "norm exceeds": 2, "must be 0 or 1": 2, "must be in": 2}
SEED = 0x5EED_10  # held out: no other test draws from it


def design():
    from aofc_rt import r50
    return r50.paper_design()


def _record(op, arg=0, y_com=0.0, y=0.0, ybar=(0.0,)):
    return (op, arg, float(y_com), float(y), tuple(float(v) for v in ybar))


def paper_records(d):
    """The inputs of the paper's closed-loop run (sim.run, C++ backend), replayed open loop; the NN
    engaged from reset as in that run (the design's adaptive flag, no engage call)."""
    from aofc_rt import sim
    out = sim.run(d, backend="cpp", duration=13.0)
    recs = [_record(STEP, 0, c, y, yb) for c, y, yb in zip(out["y_com"], out["y"], out["ybar"])]
    return recs, out["delta_cmd"]


def random_records(d, n=2000):
    """A random stream with bad samples (NaN, ±inf, beyond each bound, subnormal, -0), the NN
    disengaged and engaged again, checkpoints saved and restored (one refused for a NaN, one for
    nn_on = 0.5, one at the edge of the state bounds that the steps after it reject until the safe
    state), and a reset."""
    rng = np.random.default_rng(SEED)
    p = d.params
    ycm, ym, ybm = float(p["y_com_max"]), float(p["y_max"]), float(p["ybar_max"][0])
    bound_x = validation.state_bounds(validation.validate(d), d.n_c)["x_rm"]
    bad = [math.nan, -math.nan, math.inf, -math.inf, 5e-324, -0.0, 1e300]
    recs = []
    y_com = y = q = 0.0
    events = {300: _record(ENGAGE, 0), 420: _record(SAVE, 0), 600: _record(ENGAGE, 1), 800: _record(RESTORE, 0),
              900: _record(RESTORE_MOD, 0 | MOD_W0 << 8, math.nan), 901: _record(RESTORE_MOD, 0 | MOD_NN_ON << 8, 0.5),
              1100: _record(SAVE, 1), 1300: _record(RESET), 1500: _record(RESTORE, 1),
              1700: _record(RESTORE_MOD, 1 | MOD_X_RM0 << 8, 0.9 * bound_x)}
    for k in range(n):
        if k in events:
            recs.append(events[k])
        if rng.random() < 0.02:
            y_com = float(rng.uniform(-0.8, 0.8) * ycm)
        y = float(np.clip(0.97 * y + 0.03 * y_com + rng.normal(0, 0.01), -ym, ym))
        q = float(np.clip(0.9 * q + rng.normal(0, 0.2), -ybm, ybm))
        row = [y_com, y, q]
        if rng.random() < 0.04:  # a bad sample in one of the three inputs
            i = int(rng.integers(3))
            kind = int(rng.integers(len(bad) + 3))
            if kind < len(bad):
                row[i] = bad[kind]
            else:  # just beyond its bound, either sign
                row[i] = float(rng.choice([-1.0, 1.0])) * (ycm, ym, ybm)[i] * float(np.nextafter(1.0, 2.0))
        recs.append(_record(STEP, 0, row[0], row[1], (row[2],)))
    return recs


# ---- stress streams: the worst case per step on the targets ----------------------------------------
# (stream, its input trace, the C API it runs on): r50 the paper design, r50p and r50a its variants.
STREAMS = (("realistic", "paper", "r50"), ("saturated", "saturated", "r50"), ("hedges", "hedges", "r50"),
           ("large_errors", "large_errors", "r50"), ("projection", "large_errors", "r50p"),
           ("tiny_weights", "tiny_weights", "r50"), ("subnormal_anchors", "tiny_weights", "r50a"),
           ("bad_samples", "bad_samples", "r50"), ("recovery", "recovery", "r50"), ("random", "random", "r50"))
PROJECTION_BOUND = 0.02  # W_max = V_max: W and V leave their balls on every step of large errors


def variant_designs(d):
    """The variants' designs: {file stem: Design}. The anchors are a subnormal of each scalar
    (double's would be 0 in float), alternating in sign as in the bench."""
    import dataclasses

    from aofc_rt import r50
    out = {"projection": r50.paper_design(W_max=PROJECTION_BOUND, V_max=PROJECTION_BOUND)}
    n_w, (rows, cols) = d.params["W0"].size, d.params["V0"].shape
    for tag, a in (("double", 1e-310), ("float", 2.0 ** -140)):
        W0 = np.array([(-a if i % 2 else a) for i in range(n_w)])
        V0 = np.array([[(-a if (i + j) % 2 else a) for j in range(cols)] for i in range(rows)])
        out[f"anchors_{tag}"] = dataclasses.replace(d, params={**d.params, "W0": W0, "V0": V0})
    return out


def stress_records(d, paper):
    """{input trace: records} of the streams (module docstring) other than paper and random, given
    those traces' records."""
    p = d.params
    n = len(paper)
    k = np.arange(n)
    steps = lambda y_com, y, q, arg=0: [_record(STEP, arg, c, a, (b,)) for c, a, b in zip(y_com, y, q)]  # noqa: E731
    zero = np.zeros(n)
    phase = 2 * np.pi * 1.1 * k * d.dt + 1.0
    grid = lambda x: np.ldexp(np.rint(np.ldexp(x, 24)), -24)  # noqa: E731  (the bench's grid)
    large = steps(np.where((k // 200) % 2 == 0, 1.0, -1.0), grid(np.sin(phase)), grid(2 * np.pi * 1.1 * np.cos(phase)))
    lead_in = [(STEP, 1, *r[2:]) for r in paper]
    tiny = lead_in + steps(np.zeros(8000), np.zeros(8000), np.zeros(8000))
    bounds = (float(p["y_com_max"]), float(p["y_max"]), float(p["ybar_max"][0]))
    bad_values = [math.nan, -math.nan, math.inf, -math.inf, 5e-324, -0.0, 1e300, None, None]
    bad = []
    for j, (op, arg, y_com, y, ybar) in enumerate(paper):
        row = [y_com, y, ybar[0]]
        if j % 2:
            i, v = (j // 2) % 3, bad_values[(j // 6) % len(bad_values)]
            # None: just beyond the input's bound, the sign alternating
            row[i] = v if v is not None else (-1.0) ** (j // 6) * bounds[i] * float(np.nextafter(1.0, 2.0))
        bad.append(_record(op, arg, row[0], row[1], (row[2],)))
    edge = 0.9 * validation.state_bounds(validation.validate(d), d.n_c)["x_rm"]
    recovery = lead_in[:400] + [_record(SAVE, 0)]
    for j in range(20):
        recovery.append(_record(RESTORE_MOD, 0 | MOD_X_RM0 << 8, edge))
        recovery += paper[400 + 20 * j: 420 + 20 * j]
    return {"saturated": steps(np.full(n, 0.5), zero, zero),
            "hedges": steps(np.where((k // 50) % 2 == 0, 0.5, -0.5), zero, zero), "large_errors": large,
            "tiny_weights": tiny, "bad_samples": bad, "recovery": recovery}


def _as(dtype, x):
    with np.errstate(all="ignore"):
        return np.array(x, dtype=np.float64).astype(dtype)


def write_trace(path: Path, recs, dtype, n_ybar):
    sb = np.dtype(dtype).itemsize
    parts = [b"AOFCTRC1", struct.pack("<4I", sb, n_ybar, len(recs), 0)]
    for op, arg, y_com, y, ybar in recs:
        parts.append(struct.pack("<2I", op, arg))
        parts.append(_as(dtype, [y_com, y, *ybar]).astype("<" + np.dtype(dtype).str[1:]).tobytes())
    path.write_bytes(b"".join(parts))


def read_trace(path: Path):
    b = Path(path).read_bytes()
    if b[:8] != b"AOFCTRC1":
        raise ValueError(f"{path}: not a trace")
    sb, n_ybar, n, _ = struct.unpack_from("<4I", b, 8)
    dt = np.dtype("<f8" if sb == 8 else "<f4")
    rsize = 8 + sb * (2 + n_ybar)
    recs = []
    for k in range(n):
        o = 24 + k * rsize
        op, arg = struct.unpack_from("<2I", b, o)
        vals = np.frombuffer(b, dt, 2 + n_ybar, o + 8)
        recs.append((op, arg, vals[0], vals[1], vals[2:]))
    return sb, n_ybar, recs, b


def _checkpoint_values(st):
    """NAME_checkpoint_t's reals: each entry in order, an empty one as its placeholder 0."""
    return np.concatenate([np.asarray(st[k], dtype=np.float64).reshape(-1) if np.size(st[k]) else np.zeros(1)
                           for k in CHECKPOINT])


def reference_outputs(d, recs) -> bytes:
    """The NumPy reference's output file for a double trace (cross/replay.c's layout)."""
    c = reference.Controller(d)
    slots: dict[int, dict] = {}
    body = []
    for op, arg, y_com, y, ybar in recs:
        rc, u = 0, 0.0
        if op == STEP:
            u = c.step(float(y_com), float(y), np.array(ybar, dtype=np.float64))
        elif op == ENGAGE:
            c.engage(bool(arg))
        elif op == SAVE:
            slots[arg] = c.state()
        elif op == RESET:
            c.reset()
        elif op in (RESTORE, RESTORE_MOD):
            st = {k: v.copy() for k, v in slots[arg & 0xFF].items()}
            if op == RESTORE_MOD:
                st[("W", "x_rm", "nn_on")[arg >> 8]][0] = float(y_com)
            try:
                c.set_state(st)
            except ValueError as exc:
                msg = str(exc)
                rc = next(v for k, v in RESULT.items() if k in msg)
        t = c.telemetry()
        body.append(struct.pack("<iiII", op, rc, t["status"], t["status"]))
        body.append(np.array([u] + [t[k] for k in TELEMETRY], dtype="<f8").tobytes())
        st = c.state()
        body.append(_checkpoint_values(st).astype("<f8").tobytes())
        body.append(struct.pack("<ii", d.nn_spacing, d.act_delay))
    rsize = len(b"".join(body[:4]))
    return b"AOFCOUT1" + struct.pack("<4I", 8, len(recs), rsize, 0) + b"".join(body)


def write(out_dir: Path) -> None:
    d = design()
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "python").mkdir(exist_ok=True)
    paper, closed_loop_u = paper_records(d)
    sets = {"paper": paper, "random": random_records(d)}
    for name, recs in sets.items():
        for dtype, tag in ((np.float64, "double"), (np.float32, "float")):
            write_trace(out_dir / f"{name}_{tag}.trc", recs, dtype, d.n_ybar)
        out = reference_outputs(d, recs)
        (out_dir / "python" / f"{name}_double.out").write_bytes(out)
        if name == "paper":  # open-loop replay = the closed-loop run's commands, bit for bit
            u = np.array([struct.unpack_from("<d", out, 24 + k * _record_bytes(out) + 16)[0]
                          for k in range(len(recs))])
            if u.view(np.uint64).tolist() != np.asarray(closed_loop_u, np.float64).view(np.uint64).tolist():
                raise SystemExit("traces: the replayed paper scenario differs from the closed-loop run")
    stress = out_dir / "stress"
    stress.mkdir(exist_ok=True)
    for name, recs in stress_records(d, sets["paper"]).items():
        for dtype, tag in ((np.float64, "double"), (np.float32, "float")):
            write_trace(stress / f"{name}_{tag}.trc", recs, dtype, d.n_ybar)
    for stem, dv in variant_designs(d).items():
        dv.save_text(stress / f"{stem}.design")
    print(f"traces: {', '.join(f'{k} ({len(v)} records)' for k, v in sets.items())} -> {out_dir}")


# ---- several channels: one C API of N channels (cross/replay_multi.c) ------------------------------
CHANNEL_SEED = 0x5EED_11  # held out, as SEED
ENGAGE_BIAS = 0x8000      # ENGAGE's arg: (channel + ENGAGE_BIAS) | on << 16 (cross/replay_multi.h)


def channel_designs():
    """Three R-50-sized channels at one rate, each the paper law (so one set of Traits: the channels
    share the core's code), tuned apart: the paper design, faster error poles with a slower W law,
    and a closer M̂δ with a slower reference model and no hedge."""
    from aofc_rt import r50
    return [r50.paper_design(), r50.paper_design(poles=(-16.0, -6 + 5j, -6 - 5j), gamma_W=30.0),
            r50.paper_design(md_hat_ratio=0.9, omega=8.0, zeta=0.9, hedge=False)]


def _checkpoint_offsets(designs, sb: int) -> dict[tuple[int, str], int]:
    """{(channel, entry): byte offset of its first value in NAME_checkpoint_t} for scalar bytes sb."""
    out, o = {}, 0
    for ch, d in enumerate(designs):
        st = reference.Controller(d).state()
        for key in CHECKPOINT:
            out[(ch, key)] = o
            o += sb * max(int(np.size(st[key])), 1)
        o += 8  # nn_spacing, act_delay
    return out


def channel_records(designs, sb: int, n: int = 1500):
    """A random stream on every channel with bad samples in one input of one channel at a time,
    engagements of one channel, of every channel (-1) and of channels outside [0, N) (nothing),
    checkpoints of every channel saved and restored, two refused in one channel (W[0] NaN in
    channel 1: code 1; nn_on = 0.5 in channel 2, after channels 0 and 1 passed: code 2; nothing
    restored), a reset, and one accepted with channel 0's x_rm[0] at 0.9 of its state bound (channel
    0 alone rejects its steps until the safe state). RESTORE_MOD's offsets are for scalar bytes sb."""
    rng = np.random.default_rng(CHANNEL_SEED)
    N = len(designs)
    off = _checkpoint_offsets(designs, sb)
    bounds = [(float(d.params["y_com_max"]), float(d.params["y_max"]), float(d.params["ybar_max"][0]))
              for d in designs]
    edge = 0.9 * validation.state_bounds(validation.validate(designs[0]), designs[0].n_c)["x_rm"]

    def rec(op, arg=0, v=0.0):
        return (op, arg, (float(v),) + (0.0,) * (N - 1), (0.0,) * N, (0.0,) * N)

    def engage(ch, on):
        return rec(ENGAGE, (ch + ENGAGE_BIAS) | on << 16)

    def mod(slot, ch, key, v):
        return rec(RESTORE_MOD, slot | off[(ch, key)] << 8, v)

    events = {150: [engage(1, 0)], 220: [engage(N, 0), engage(-2, 0)], 300: [rec(SAVE, 0)],
              380: [engage(-1, 0)], 450: [engage(-1, 1)], 520: [engage(2, 0)], 560: [engage(2, 1)],
              600: [rec(RESTORE, 0)], 700: [mod(0, 1, "W", math.nan), mod(0, 2, "nn_on", 0.5)],
              900: [rec(SAVE, 1)], 1000: [rec(RESET)], 1100: [rec(RESTORE, 1)],
              1200: [mod(1, 0, "x_rm", edge)]}
    bad = [math.nan, -math.nan, math.inf, -math.inf, 5e-324, -0.0, 1e300]
    y_com, y, q = np.zeros(N), np.zeros(N), np.zeros(N)
    recs = []
    for k in range(n):
        recs += events.get(k, [])
        rows = []
        for i, (ycm, ym, ybm) in enumerate(bounds):
            if rng.random() < 0.02:
                y_com[i] = float(rng.uniform(-0.8, 0.8) * ycm)
            y[i] = float(np.clip(0.97 * y[i] + 0.03 * y_com[i] + rng.normal(0, 0.01), -ym, ym))
            q[i] = float(np.clip(0.9 * q[i] + rng.normal(0, 0.2), -ybm, ybm))
            rows.append([float(y_com[i]), float(y[i]), float(q[i])])
        if rng.random() < 0.04:  # a bad sample in one input of one channel
            i, j = int(rng.integers(N)), int(rng.integers(3))
            kind = int(rng.integers(len(bad) + 3))
            rows[i][j] = bad[kind] if kind < len(bad) else (
                float(rng.choice([-1.0, 1.0])) * bounds[i][j] * float(np.nextafter(1.0, 2.0)))
        recs.append((STEP, 0, tuple(r[0] for r in rows), tuple(r[1] for r in rows), tuple(r[2] for r in rows)))
    return recs


def write_channel_trace(path: Path, recs, dtype, n_channels: int, n_ybar: int):
    sb = np.dtype(dtype).itemsize
    le = "<" + np.dtype(dtype).str[1:]
    parts = [b"AOFCTRCM", struct.pack("<4I", sb, n_channels, n_ybar, len(recs))]
    for op, arg, y_com, y, ybar in recs:
        parts.append(struct.pack("<2I", op, arg))
        parts.append(_as(dtype, [*y_com, *y, *ybar]).astype(le).tobytes())
    path.write_bytes(b"".join(parts))


def channel_reference_outputs(designs, recs) -> tuple[bytes, list]:
    """What aofc_rt.MultiController (reference backend) gives for a double trace, in cross/replay_multi.c's
    layout; and (op, rc, statuses) per record, for the checks of write_channels."""
    from aofc_rt import MultiController
    mc = MultiController(designs, backend="reference")
    N = len(designs)
    where = {o: key for key, o in _checkpoint_offsets(designs, 8).items()}
    slots: dict[int, list] = {}
    body, seen = [], []
    for op, arg, y_com, y, ybar in recs:
        rc, u = 0, np.zeros(N)
        if op == STEP:
            at = np.cumsum([0] + [d.n_ybar for d in designs])
            u = mc.step(list(y_com), list(y), [list(ybar[at[i]:at[i + 1]]) for i in range(N)])
        elif op == ENGAGE:
            ch, on = (arg & 0xFFFF) - ENGAGE_BIAS, bool(arg >> 16)
            if ch == -1:
                mc.engage(on)
            elif 0 <= ch < N:  # any other channel: nothing, as NAME_engage
                mc.engage(on, ch)
        elif op == SAVE:
            slots[arg] = mc.state()
        elif op == RESET:
            mc.reset()
        elif op in (RESTORE, RESTORE_MOD):
            st = [{k: np.array(v, dtype=np.float64) for k, v in s.items()} for s in slots[arg & 0xFF]]
            if op == RESTORE_MOD:
                ch, key = where[arg >> 8]
                st[ch][key].reshape(-1)[0] = float(y_com[0])
            try:
                mc.set_state(st)
            except ValueError as exc:
                rc = next(v for k, v in RESULT.items() if k in str(exc))
        status = mc.status()
        body.append(struct.pack("<Ii", op, rc))
        for i, t in enumerate(mc.telemetry()):
            body.append(struct.pack("<II", status[i], t["status"]))
            body.append(np.array([u[i]] + [t[k] for k in TELEMETRY], dtype="<f8").tobytes())
        for d, st_i in zip(designs, mc.state()):
            body.append(_checkpoint_values(st_i).astype("<f8").tobytes())
            body.append(struct.pack("<ii", d.nn_spacing, d.act_delay))
        seen.append((op, rc, status))
    rsize = len(b"".join(body[:1 + 4 * N]))
    return b"AOFCOUTM" + struct.pack("<4I", 8, len(recs), rsize, N) + b"".join(body), seen


def write_channels(out_dir: Path) -> None:
    ds = channel_designs()
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "python").mkdir(exist_ok=True)
    for i, d in enumerate(ds):
        d.save_text(out_dir / f"ch{i}.design")
    N, n_ybar = len(ds), sum(d.n_ybar for d in ds)
    for dtype, tag in ((np.float64, "double"), (np.float32, "float")):
        recs = channel_records(ds, np.dtype(dtype).itemsize)
        write_channel_trace(out_dir / f"channels_{tag}.trc", recs, dtype, N, n_ybar)
        if tag == "double":
            out, seen = channel_reference_outputs(ds, recs)
            (out_dir / "python" / "channels_double.out").write_bytes(out)
    # The trace drives what channel_records says: the refusals, each channel's rejections, and the
    # edge checkpoint's safe state in channel 0 alone.
    S = spec.Status
    if [rc for op, rc, _ in seen if op == RESTORE_MOD] != [1, 2, 0]:
        raise SystemExit("traces: the channels' modified restores are not refused, refused, accepted")
    ever = [0] * N
    for _, _, st in seen:
        ever = [a | b for a, b in zip(ever, st)]
    if not all(e & S.REJECTED for e in ever) or not ever[0] & S.RECOVERED or any(e & S.RECOVERED for e in ever[1:]):
        raise SystemExit(f"traces: the channels' status bits are not as planned: {[hex(e) for e in ever]}")
    print(f"traces: channels ({len(recs)} records, {N} channels) -> {out_dir}")


def _record_bytes(out: bytes) -> int:
    return struct.unpack_from("<4I", out, 8)[2]


def _fields(sb: int, rsize: int):
    """(name, offset, size) of each field of an output record."""
    f = [("op", 0, 4), ("rc", 4, 4), ("status", 8, 4), ("telemetry.status", 12, 4), ("u", 16, sb)]
    f += [(f"telemetry.{n}", 16 + sb * (1 + i), sb) for i, n in enumerate(TELEMETRY)]
    o = 16 + sb * 11
    n_ck = (rsize - o - 8) // sb
    f += [(f"checkpoint[{i}]", o + sb * i, sb) for i in range(n_ck)]
    f += [("nn_spacing", rsize - 8, 4), ("act_delay", rsize - 4, 4)]
    return f


def _channel_fields(sb: int, rsize: int, n_channels: int):
    """(name, offset, size) of each field of a channels output record (the checkpoint in scalars)."""
    f = [("op", 0, 4), ("rc", 4, 4)]
    ch = 8 + 13 * sb
    for i in range(n_channels):
        o = 8 + i * ch
        f += [(f"channel {i} status", o, 4), (f"channel {i} telemetry.status", o + 4, 4), (f"channel {i} u", o + 8, sb)]
        f += [(f"channel {i} telemetry.{n}", o + 8 + sb * (1 + j), sb) for j, n in enumerate(TELEMETRY)]
    o = 8 + n_channels * ch
    f += [(f"checkpoint bytes {j}..{j + sb - 1}", o + j, sb) for j in range(0, rsize - o, sb)]
    return f


def compare(a: Path, b: Path) -> int:
    """0 when the two output files are equal byte for byte; else prints the first difference."""
    x, y = Path(a).read_bytes(), Path(b).read_bytes()
    if x == y:
        n = struct.unpack_from("<4I", x, 8)[1]
        print(f"  identical: {b} == {a} ({n} records, {len(x)} bytes)")
        return 0
    if x[:24] != y[:24]:
        print(f"  DIFFER: headers of {a} and {b}: {x[:24].hex()} vs {y[:24].hex()}")
        return 1
    sb, n, rsize, n_channels = struct.unpack_from("<4I", x, 8)
    fields = _channel_fields(sb, rsize, n_channels) if x[:8] == b"AOFCOUTM" else _fields(sb, rsize)
    for k in range(n):
        ra, rb = x[24 + k * rsize: 24 + (k + 1) * rsize], y[24 + k * rsize: 24 + (k + 1) * rsize]
        if ra != rb:
            for name, o, size in fields:
                if ra[o:o + size] != rb[o:o + size]:
                    print(f"  DIFFER: {a} vs {b}: record {k}, {name}: {ra[o:o + size][::-1].hex()} vs "
                          f"{rb[o:o + size][::-1].hex()}")
                    return 1
    print(f"  DIFFER: {a} vs {b}: lengths {len(x)} and {len(y)}")
    return 1


def fnv1a64(records: np.ndarray) -> np.ndarray:
    """FNV-1a 64 of each row of a (n, record_bytes) uint8 array (cross/replay.c's digest)."""
    h = np.full(records.shape[0], 0xCBF29CE484222325, dtype=np.uint64)
    for j in range(records.shape[1]):
        h = (h ^ records[:, j].astype(np.uint64)) * np.uint64(0x100000001B3)
    return h


def header(out: Path, parts) -> None:
    """C arrays, for each (name, trace, golden): the trace bytes and, unless golden is None, one
    FNV-1a 64 digest per golden output record."""
    lines = ["/* Generated by cross/traces.py header. */", "#include <stdint.h>"]
    for name, trace, golden in parts:
        tb = Path(trace).read_bytes()
        words = np.frombuffer(tb + b"\0" * (-len(tb) % 4), "<u4")
        lines += [f"/* {Path(trace).name}{', ' + Path(golden).name if golden else ''} */",
                  f"static const uint32_t {name}_trace[{len(words)}] = {{"]
        lines += ["  " + ", ".join(f"0x{w:08x}u" for w in words[i:i + 8]) + "," for i in range(0, len(words), 8)]
        lines.append("};")
        if golden:
            gb = Path(golden).read_bytes()
            _, n, rsize, _ = struct.unpack_from("<4I", gb, 8)
            digests = fnv1a64(np.frombuffer(gb, np.uint8, n * rsize, 24).reshape(n, rsize)).tolist()
            lines.append(f"static const uint64_t {name}_golden[{n}] = {{")
            lines += ["  " + ", ".join(f"0x{v:016x}ull" for v in digests[i:i + 4]) + "," for i in range(0, n, 4)]
            lines.append("};")
    Path(out).write_text("\n".join(lines) + "\n")


def stress_header(out: Path, stress_dir: Path, scalar: str) -> None:
    """The stress inputs other than paper and random (golden.h has those) as C arrays, and the
    streams as an X-macro, CROSS_STREAMS(X): X(stream, input, C API name) for each of STREAMS."""
    inputs = sorted({i for _, i, _ in STREAMS} - {"paper", "random"})
    header(out, [(i, stress_dir / f"{i}_{scalar}.trc", None) for i in inputs])
    rows = " \\\n".join(f"    X({name}, {inp}, {api})" for name, inp, api in STREAMS)
    with open(out, "a") as f:
        f.write(f"#define CROSS_STREAMS(X) \\\n{rows}\n")


def main(argv):
    if len(argv) == 2 and argv[0] == "write":
        write(Path(argv[1]))
        return 0
    if len(argv) == 2 and argv[0] == "write-channels":
        write_channels(Path(argv[1]))
        return 0
    if len(argv) == 3 and argv[0] == "compare":
        return compare(Path(argv[1]), Path(argv[2]))
    if len(argv) >= 3 and argv[0] == "header":  # header OUT NAME=TRACE[:GOLDEN] ...
        parts = [(a.split("=", 1)[0], *a.split("=", 1)[1].split(":")) for a in argv[2:]]
        header(Path(argv[1]), [(n, t, g[0] if g else None) for n, t, *g in parts])
        return 0
    if len(argv) == 4 and argv[0] == "stress-header":  # stress-header OUT STRESS_DIR SCALAR
        stress_header(Path(argv[1]), Path(argv[2]), argv[3])
        return 0
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
