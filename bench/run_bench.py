"""make bench: step-latency benchmarks of the aofc_rt core, written to bench/results.json,
bench/results.md and the results section of bench/README.md.

Steps: (1) designs (aofc_rt.r50) and input files: the realistic replay is recorded from a
closed-loop R-50 run, the worst cases are built so that each hazard is present; (2) bench_step
check: one untimed pass per case, the hazard verified from telemetry, state and FP flags (a case
whose hazard is absent, or whose samples are rejected, stops the run); (3) bench_step time, pinned
to one CPU, repetitions interleaved over the cases; (4) instruction counts under callgrind,
differenced between two step counts; (5) bench_python.py; (6) flops from the dimensions, machine,
compiler and flags, goals.

    .venv/bin/python bench/run_bench.py --build build/bench [--steps 1000000] [--reps 3] [--quick]
"""
from __future__ import annotations

import argparse
import concurrent.futures
import datetime
import json
import math
import os
import platform
import re
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from bench_python import GOAL_STEP_MANY_OVER_CPP
from bench_python import GOAL_STEP_NS as GOAL_PYTHON_STEP_NS

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
R50_DIMS = (3, 0, 1, 5, 5)
SCALING_N1 = (5, 10)
SCALING_N2 = (5, 10, 20, 50)
PROJECTION_BOUND = 0.02  # W_max = V_max of the projection case
BUDGETS_HZ = (400, 1000, 2000)

# Goals (targets, not results).
GOAL_P50_NS = 200.0
GOAL_P999_NS = 1000.0
GOAL_INSTRUCTIONS = 3000.0
GOAL_PYTHON_NS = 1500.0
# The Python step's, written once in bench_python.py (imported above): GOAL_PYTHON_STEP_NS, Controller.step
# on the Intel Sapphire Rapids machine; GOAL_STEP_MANY_OVER_CPP, step_many per sample / C++ step.
GOAL_REFERENCE_RATIO = 200.0
GOAL_WORST_OVER_REALISTIC = 1.5
# Three R-50 channels in one aofc::MultiController, each replaying the realistic stream from its own
# third: instructions per three-channel step / the one-channel step's.
GOAL_THREE_CHANNELS = 3.1
# The tighter goals for the C++ step: instructions (baseline x86-64, GCC 12), p50 on the Intel Sapphire
# Rapids machine (on another machine the flag says how far off it is), and every worst case's p50
# and p99.9 within GOAL_WORST_OVER_REALISTIC of the realistic ones.
GOAL_INSTRUCTIONS_GCC12 = 1300.0
GOAL_P50_NS_INTEL = 110.0


# ---- flops from the dimensions ------------------------------------------------------------------
def flops_per_step(r: int, n_c: int, n_ybar: int, n1: int, n2: int) -> dict:
    """Floating-point + - * / of one step of the control law, block by block as the headers compute
    it (a sum of n products from 0 is 2n operations). exp is counted apart; the guards (finite
    checks, flushes, bounds) are not arithmetic of the law and are not counted."""
    n_m, n_e = 1 + n_ybar, r + n_c
    n_z, n_mu = n_m + n_c, 2 * n1 - r + 1

    def dot(n):
        return 2 * n

    def mv(rows, cols):
        return rows * dot(cols)

    blocks = {
        "reference_model": (dot(r) + 2) + (dot(r) + 2) + (mv(r, r) + 4 * r),   # y_rm^(r), v_rm, update
        "error_signals": mv(n_m, r) + n_m,
        "compensator": dot(n_c) + dot(n_m) + 1 + mv(n_c, n_c) + mv(n_c, n_m) + n_c,
        "observer": mv(n_e, n_e) + mv(n_e, n_z) + n_e,
        "nn_input": n_mu,
        "nn_forward": mv(n2, n_mu) + n2 + 2 * n2 + dot(n2),                       # z, a z, 1/(1+e), v_ad
        "pseudo_control_inversion": 2 + 4 + dot(n_ybar),
        "hedge_actuator_model": 2 + 3,
        "nn_update": dot(n_e) + 8 * n2 + 5 * (n2 + 1) + 6 * n_mu * n2,
    }
    return {"total": sum(blocks.values()), "exp": n2, "by_block": blocks, "n_mu": n_mu}


# ---- inputs --------------------------------------------------------------------------------------
def write_inputs(path: Path, y_com, theta, q, flag, u_expected=None) -> None:
    u_expected = [math.nan] * len(y_com) if u_expected is None else u_expected
    with open(path, "w", encoding="ascii") as f:
        f.write("# y_com theta q flag u_expected\n")
        for row in zip(y_com, theta, q, flag, u_expected):
            f.write(" ".join(repr(float(x)) for x in row) + "\n")


def make_cases(data: Path, design) -> dict:
    """Input files of every case; see each description. All at the design's 200 Hz."""
    from aofc_rt import r50, sim

    dt = design.dt
    rec = sim.run(design, backend="cpp", duration=13.0)
    n = len(rec["t"])
    real = [rec["y_com"], rec["theta"], rec["q"]]
    t = np.arange(n) * dt
    zero = np.zeros(n)
    ones = np.ones(n)
    cases = {}

    def add(name, desc, y_com, theta, q, flag, u_expected=None, anchor=None, diagnostic=False, design_file=None):
        p = data / f"{name}.txt"
        write_inputs(p, y_com, theta, q, flag, u_expected)
        cases[name] = {"inputs": str(p), "description": desc, "anchor": anchor, "diagnostic": diagnostic,
                       "design": str(design_file or data / "r50.design")}

    add("realistic", "replay of the closed-loop R-50 run (sim.run, paper command, 13 s): (y_com, theta, q) as the "
        "controller saw them; the replay reproduces every closed-loop command bit for bit",
        *real, ones, rec["delta_cmd"])
    # The other laws (beyond the paper): their own closed-loop runs replayed, to report their step cost.
    for law in ("composite", "observer"):
        law_design = data / f"r50_{law}.design"
        d_law = r50.paper_design(adaptation=law)
        d_law.save_text(law_design)
        rec_law = sim.run(d_law, backend="cpp", duration=13.0)
        add(law, f"the realistic replay with adaptation = \"{law}\" (its own closed loop, bit for bit; filter "
            f"order {d_law.filter_order}): the cost of that law, not an input case",
            rec_law["y_com"], rec_law["theta"], rec_law["q"], ones, rec_law["delta_cmd"], diagnostic=True,
            design_file=law_design)
    add("saturated", "actuator saturated: y_com held at 0.5 rad, the aircraft not answering (theta = q = 0)",
        np.full(n, 0.5), zero, zero, ones)
    # +-0.5 rad every 0.25 s: the model travels between the position limits at the rate limit.
    square = np.where((np.arange(n) // 50) % 2 == 0, 0.5, -0.5)
    add("hedges", "all hedges active: y_com +-0.5 rad square wave (0.5 s period), theta = q = 0: the actuator "
        "model's delay, lag, rate and position limits all engaged, v_h never zero", square, zero, zero, ones)
    phase = 2 * np.pi * 1.1 * t + 1.0
    # On a 2^-24 grid, so that every machine replays the same bits: NumPy picks its sin and cos by the
    # CPU's SIMD set (AVX-512 on the Intel Xeon, not on the EPYC), and the last bit they may differ in
    # is enough for the adaptive loop (unrounded, this stream read 1,327 instructions a step on the
    # Intel and 1,329 on the EPYC, where every other case agreed).
    grid = lambda x: np.ldexp(np.rint(np.ldexp(x, 24)), -24)  # noqa: E731
    y_com_le = np.where((np.arange(n) // 200) % 2 == 0, 1.0, -1.0)
    theta_le, q_le = grid(np.sin(phase)), grid(2 * np.pi * 1.1 * np.cos(phase))
    add("large_errors", "large errors: y_com +-1 rad square wave (2 s period) against theta = sin(2 pi 1.1 t + 1) rad "
        "(on a 2^-24 grid), q its derivative (up to 6.9 rad/s): |e| up to 2 rad, within the input guards",
        y_com_le, theta_le, q_le, ones)
    # The same errors against weight bounds so tight that W and V are scaled back every step.
    proj_design = data / "r50_projection.design"
    r50.paper_design(W_max=PROJECTION_BOUND, V_max=PROJECTION_BOUND).save_text(proj_design)
    add("projection", f"projection on every step: the large-errors stream with W_max = V_max = {PROJECTION_BOUND} "
        "(the design's only change): the weight-norm guards scale W and V back onto their balls at each step",
        y_com_le, theta_le, q_le, ones,
        design_file=proj_design)
    # 40 s: the slowest mode (the reference model's, -8 1/s) takes ~29 s to fall from 0.1 to 1e-100.
    n_zero = 8000
    cat = lambda a, b: np.concatenate((a, b))  # noqa: E731
    add("tiny_weights", "weights decayed to tiny values: the realistic run (untimed) teaches the NN, then 40 s of "
        "zero input (timed): every state, the weights with it, decays geometrically through 1e-100, where the "
        "core's flush stores it as 0 (without that guard it would pass through the subnormal range)",
        cat(real[0], np.zeros(n_zero)), cat(real[1], np.zeros(n_zero)), cat(real[2], np.zeros(n_zero)),
        cat(np.zeros(n), np.ones(n_zero)))
    add("subnormal_anchors", "the tiny-weights stream with W0 = V0 = +-1e-310 (subnormal) in the design: the weights "
        "decay towards subnormal centres; each weight law reads W0 and V0 on every step, flushed as the state is "
        "(read as given, every step would read subnormal operands: 6.4x the realistic p50 on an Intel)",
        cat(real[0], np.zeros(n_zero)), cat(real[1], np.zeros(n_zero)), cat(real[2], np.zeros(n_zero)),
        cat(np.zeros(n), np.ones(n_zero)), anchor=1e-310)
    assert n_zero != n, "tiny_weights is told from its lead-in by length"
    return cases


# Each case's hazard, from the check pass: (predicate, evidence text).
def hazard(name: str, c: dict) -> tuple[bool, str]:
    if name in ("realistic", "composite", "observer"):
        ok = c["replay_compared"] > 0 and c["replay_bit_equal"] == c["replay_compared"]
        return ok, (f"replay = closed loop bit for bit in {c['replay_bit_equal']}/{c['replay_compared']} steps; "
                    f"median \\|e\\| {c['median_abs_e']:.3g} rad")
    if name == "saturated":
        ok = c["frac_u_hat_at_position_limit"] >= 0.9
        return ok, f"û at the position limit in {100 * c['frac_u_hat_at_position_limit']:.1f} % of steps"
    if name == "hedges":
        ok = (c["frac_v_h_nonzero"] >= 0.99 and c["frac_rate_limited"] >= 0.5
              and c["frac_u_hat_at_position_limit"] >= 0.1)
        return ok, (f"v_h ≠ 0 in {100 * c['frac_v_h_nonzero']:.1f} %, rate-limited {100 * c['frac_rate_limited']:.1f} %, "
                    f"at the position limit {100 * c['frac_u_hat_at_position_limit']:.1f} % of steps; "
                    f"median \\|v_h\\| {c['median_abs_v_h']:.3g}")
    if name == "large_errors":
        ok = c["median_abs_e"] >= 0.5
        return ok, (f"median \\|e\\| {c['median_abs_e']:.3g} rad, max {c['max_abs_e']:.3g} rad; "
                    f"a weight guard acted in {c['guard_acted_steps']} steps")
    if name == "projection":
        ok = c["guard_acted_steps"] >= 0.99 * c["flagged_steps"]
        return ok, f"a weight-norm guard acted in {c['guard_acted_steps']}/{c['flagged_steps']} steps"
    if name == "tiny_weights":
        ok = (c["first_step_max_abs_weight"] > 1e-3 and c["steps_with_weight_below_1e-90"] > 0
              and c["steps_with_all_weights_zero"] > 0 and c["state_subnormal_values"] == 0
              and (c["min_nonzero_abs_weight"] == 0 or c["min_nonzero_abs_weight"] >= 1e-100))
        return ok, (f"max \\|w\\| {c['first_step_max_abs_weight']:.3g} at the start; a weight in (0, 1e-90) in "
                    f"{c['steps_with_weight_below_1e-90']} steps, smallest non-zero {c['min_nonzero_abs_weight']:.3g}; "
                    f"all weights 0 from step {c['first_step_all_weights_zero']}; subnormals in the state: "
                    f"{c['state_subnormal_values']}; steps raising underflow {c['steps_raising_underflow']}, reading a "
                    f"denormal {c['steps_reading_denormal']}")
    if name == "subnormal_anchors":
        ok = c["first_step_max_abs_weight"] > 1e-3 and c["steps_with_all_weights_zero"] > 0
        return ok, (f"W0 = V0 = ±1e-310; the weights from max \\|w\\| {c['first_step_max_abs_weight']:.3g} to all 0 from "
                    f"step {c['first_step_all_weights_zero']}; steps raising underflow {c['steps_raising_underflow']}/"
                    f"{c['flagged_steps']}, reading a denormal {c['steps_reading_denormal']}; subnormals in the state: "
                    f"{c['state_subnormal_values']}")
    raise KeyError(name)


# ---- callgrind profiles --------------------------------------------------------------------------
def callgrind_self_costs(path: Path) -> dict:
    """Self Ir per (file, function, line) from a callgrind output file (the documented format:
    name compression, relative positions, inlined files via fi=/fe=, call costs skipped)."""
    names: dict[tuple[str, str], str] = {}

    def name(kind, v):
        m = re.match(r"\((\d+)\)(?: (.*))?$", v)
        if not m:
            return v
        if m.group(2) is not None:
            names[(kind, m.group(1))] = m.group(2)
        return names.get((kind, m.group(1)), v)

    costs: dict[tuple[str, str, int], int] = {}
    positions, last = ["line"], []
    fl = fi = fn = "?"
    skip_next = False
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            line = line.rstrip("\n")
            if not line or line.startswith("#"):
                continue
            if line.startswith("positions:"):
                positions = line.split(":", 1)[1].split()
                last = [0] * len(positions)
                continue
            key, eq, val = line.partition("=")
            if eq and re.match(r"^[a-z]+$", key):
                if key == "fl":
                    fl = fi = name("fl", val)
                elif key in ("fi", "fe"):
                    fi = name("fl", val)
                elif key == "fn":
                    fn = name("fn", val)
                    fi = fl
                elif key in ("cfi", "cfl"):
                    name("fl", val)
                elif key == "cfn":
                    name("fn", val)
                elif key == "ob" or key == "cob":
                    name("ob", val)
                elif key == "calls":
                    skip_next = True
                continue
            if not (line[0].isdigit() or line[0] in "+-*"):
                continue
            parts = line.split()
            if not last:
                last = [0] * len(positions)
            pos = []
            for i, t in enumerate(parts[:len(positions)]):
                if t == "*":
                    v = last[i]
                elif t[0] in "+-":
                    v = last[i] + int(t, 0)
                else:
                    v = int(t, 0)
                pos.append(v)
            last = pos
            if skip_next:       # the inclusive cost of a call: not this line's own
                skip_next = False
                continue
            ir = int(parts[len(positions)]) if len(parts) > len(positions) else 0
            k = (fi, fn, pos[positions.index("line")] if "line" in positions else 0)
            costs[k] = costs.get(k, 0) + ir
    return costs


def profile(bench, design, inputs, cycle: int) -> dict:
    """Instructions per step by source line of the core and by library function, differenced between
    1 and 3 passes like the totals (bench_step is built with -g, which leaves the code unchanged)."""
    runs = []
    for cycles in (1, 3):
        with tempfile.TemporaryDirectory() as d:
            out = Path(d) / "callgrind.out"
            cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}"] + \
                bench.cmd("count", 5, 5, design, inputs, cycles * cycle)
            subprocess.run(cmd, capture_output=True, text=True, check=True)
            runs.append(callgrind_self_costs(out))
    steps = 2 * cycle
    lines: dict[tuple[str, int], float] = {}
    libs: dict[str, float] = {}
    total = 0.0
    for k in set(runs[0]) | set(runs[1]):
        d = (runs[1].get(k, 0) - runs[0].get(k, 0)) / steps
        if abs(d) < 0.05:
            continue
        total += d
        fi, fn, ln = k
        if "/cpp/include/aofc/" in fi:
            lines[(fi, ln)] = lines.get((fi, ln), 0.0) + d
        else:
            grp = f"{Path(fi).name}: {shorten(fn)}" if fi != "???" else shorten(fn)
            libs[grp] = libs.get(grp, 0.0) + d
    src_cache: dict[str, list[str]] = {}

    def source(fi) -> list[str]:
        if fi not in src_cache:
            try:
                src_cache[fi] = Path(fi).read_text().splitlines()
            except OSError:
                src_cache[fi] = []
        return src_cache[fi]

    def text(fi, ln):
        src = source(fi)
        return src[ln - 1].strip() if 0 < ln <= len(src) else ""

    by_file: dict[str, float] = {}
    roles: dict[str, float] = {}
    for (fi, ln), v in lines.items():
        by_file[Path(fi).name] = by_file.get(Path(fi).name, 0.0) + v
        r = role_of_line(fi, ln, source(fi))
        roles[r] = roles.get(r, 0.0) + v
    for grp, v in libs.items():
        r = role_of_outside(grp)
        roles[r] = roles.get(r, 0.0) + v
    top = sorted(lines.items(), key=lambda kv: -kv[1])
    return {"instructions_per_step": total,
            "by_role": {k: round(v, 1) for k, v in sorted(roles.items(), key=lambda kv: -kv[1])},
            "core_lines": [{"where": f"{Path(fi).name}:{ln}", "instructions": round(v, 1), "code": text(fi, ln)}
                           for (fi, ln), v in top if v >= 1.0],
            "core_by_file": {k: round(v, 1) for k, v in sorted(by_file.items(), key=lambda kv: -kv[1])},
            "outside_core": {k: round(v, 1) for k, v in sorted(libs.items(), key=lambda kv: -kv[1]) if v >= 1.0}}


def enclosing_function(src: list[str], ln: int) -> str:
    """Name of the function a header line is in: the nearest definition above it."""
    for k in range(min(ln, len(src)) - 1, -1, -1):
        m = re.match(r"^\s*(?:AOFC_INLINE|inline|constexpr)\b.*?\b(\w+)\s*\(", src[k]) or \
            re.match(r"^\s{4}\w[\w:<>, ]*\s+(\w+)\s*\(.*\)\s*(?:const\s*)?noexcept", src[k])
        if m:
            return m.group(1)
    return "?"


GUARD_FUNCTIONS = {"flush": "guard: flush of tiny values to 0", "flush_all": "guard: flush of tiny values to 0",
                   "all_finite": "guard: finite checks", "finite": "guard: finite checks",
                   "frobenius": "guard: weight-norm projection", "project": "guard: weight-norm projection"}


def role_of_line(fi: str, ln: int, src: list[str]) -> str:
    """What a line of the core is for: a guard, the NN, or the rest of the law."""
    code = src[ln - 1] if src and 0 < ln <= len(src) else ""
    fn = enclosing_function(src or [], ln)
    name = Path(fi).name
    if fn in GUARD_FUNCTIONS:
        return GUARD_FUNCTIONS[fn]
    if "finite(" in code:
        return "guard: finite checks"
    if "flush" in code:
        return "guard: flush of tiny values to 0"
    if "project(" in code:
        return "guard: weight-norm projection"
    if "_max" in code:
        return "guard: input bounds"
    if name == "nn.hpp":
        return f"NN {fn}"
    if name == "controller.hpp":
        return "controller: step bookkeeping, histories, telemetry"
    return "law: " + name.replace(".hpp", "")


def role_of_outside(grp: str) -> str:
    if "exp" in grp and ("e_exp" in grp or "w_exp" in grp or "math_config" in grp or grp.startswith("exp")):
        return "libm exp (sigmoid)"
    if "sqrt" in grp:
        return "guard: weight-norm projection"
    if "std_abs" in grp:
        return "std::abs (flush, bounds)"
    if "bench_step" in grp:
        return "benchmark loop"
    if "mmintrin.h" in grp:  # emmintrin.h, xmmintrin.h: the SSE2 min/max/andnot of lanes.hpp
        return "law: lanes"
    return "Eigen copies and storage"


def shorten(fn: str) -> str:
    """A demangled name without template arguments and parameters."""
    prev = None
    while prev != fn:
        prev, fn = fn, re.sub(r"<[^<>]*>", "", fn)
    return re.sub(r"\(.*", "", fn)


# ---- running bench_step --------------------------------------------------------------------------
class Bench:
    def __init__(self, exe: Path, cpu: int | None):
        self.exe, self.cpu = exe, cpu
        self.taskset = shutil.which("taskset") if cpu is not None else None

    def cmd(self, mode, n1, n2, design, inputs, steps=None, anchor=None, pin=False):
        exe = self.exe.with_name("bench_multi") if mode == "count3" else self.exe
        c = [str(exe), mode, "--n1", str(n1), "--n2", str(n2), "--design", str(design), "--inputs", str(inputs)]
        if steps is not None:
            c += ["--steps", str(steps)]
        if anchor is not None:
            c += ["--anchor", repr(anchor)]
        if pin and self.taskset:
            c = [self.taskset, "-c", str(self.cpu)] + c
        return c

    def json(self, cmd) -> dict:
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            raise SystemExit(f"failed: {shlex.join(cmd)}\n{p.stderr}")
        return json.loads(p.stdout)

    def instructions(self, n1, n2, design, inputs, steps, anchor=None, mode="count") -> int:
        """Instructions of the whole program under callgrind (deterministic); ``mode`` "count3": the
        three-channel MultiController."""
        with tempfile.TemporaryDirectory() as d:
            out = Path(d) / "callgrind.out"
            cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}"] + \
                self.cmd(mode, n1, n2, design, inputs, steps, anchor)
            p = subprocess.run(cmd, capture_output=True, text=True)
            if p.returncode != 0:
                raise SystemExit(f"failed: {shlex.join(cmd)}\n{p.stderr[-2000:]}")
            text = out.read_text()
        m = re.search(r"^totals:\s+(\d+)", text, re.M) or re.search(r"^summary:\s+(\d+)", text, re.M)
        return int(m.group(1))

    def per_cycle(self, n1, n2, design, inputs, cycle, anchor=None, cycles=(1, 3), mode="count") -> float:
        """Instructions per pass through the inputs: two runs of whole passes, differenced, so that
        start-up, design and input reading cancel."""
        a = self.instructions(n1, n2, design, inputs, cycles[0] * cycle, anchor, mode)
        b = self.instructions(n1, n2, design, inputs, cycles[1] * cycle, anchor, mode)
        return (b - a) / (cycles[1] - cycles[0])


def n_lines(path) -> int:
    with open(path, encoding="ascii") as f:
        return sum(1 for line in f if line.strip() and not line.startswith("#"))


def n_flagged(path) -> int:
    with open(path, encoding="ascii") as f:
        return sum(1 for line in f if line.strip() and not line.startswith("#") and float(line.split()[3]) != 0)


def combine(runs: list[dict]) -> dict:
    """Repetitions of one case: the median over repetitions of each percentile; max over all."""
    keys = ("min", "p50", "p90", "p99", "p999", "p9999", "mean")
    s = {k: statistics.median(r["step_ns"][k] for r in runs) for k in keys}
    s["max"] = max(r["step_ns"]["max"] for r in runs)
    s["steps_per_rep"] = runs[0]["steps"]
    s["reps"] = [{k: r["step_ns"][k] for k in keys + ("max", "over_1us", "over_10us", "top5")} for r in runs]
    s["clock_pair_ns_p50"] = statistics.median(r["clock_pair_ns"]["p50"] for r in runs)
    s["clock_resolution_ns"] = min(r["clock_resolution_ns"] for r in runs)
    s["over_10us_per_million"] = statistics.median(1e6 * r["step_ns"]["over_10us"] / r["steps"] for r in runs)
    s["batch_mean_ns_p50"] = statistics.median(r["batch"]["p50_ns"] for r in runs)
    s["heap_allocations_in_timed_loop"] = sum(r["allocations_in_timed_loops"] for r in runs)
    s["rejected_steps"] = sum(r["rejected_steps"] for r in runs)
    return s


# ---- machine, build, git -------------------------------------------------------------------------
def machine_info(cpu) -> dict:
    info = {"platform": platform.platform(), "kernel": platform.release(), "machine": platform.machine(),
            "cpus_online": os.cpu_count(), "pinned_cpu": cpu}
    try:
        text = Path("/proc/cpuinfo").read_text()
        m = re.search(r"^model name\s*:\s*(.*)$", text, re.M)
        info["cpu_model"] = m.group(1).strip() if m else platform.processor()
        m = re.search(r"^cpu MHz\s*:\s*(.*)$", text, re.M)
        info["cpu_mhz_reported"] = float(m.group(1)) if m else None
        m = re.search(r"^flags\s*:\s*(.*)$", text, re.M)
        flags = set(m.group(1).split()) if m else set()
        info["hypervisor"] = "hypervisor" in flags
        info["isa_available"] = sorted(flags & {"sse2", "sse4_2", "avx", "avx2", "fma", "avx512f"})
    except OSError:
        info["cpu_model"] = platform.processor()
    try:
        info["clocksource"] = Path("/sys/devices/system/clocksource/clocksource0/current_clocksource").read_text().strip()
    except OSError:
        info["clocksource"] = None
    return info


def build_info(build: Path) -> dict:
    out = {"build_dir": os.path.relpath(build, ROOT)}
    try:
        cache = (build / "CMakeCache.txt").read_text()
        m = re.search(r"^CMAKE_BUILD_TYPE:\w+=(.*)$", cache, re.M)
        out["build_type"] = m.group(1) if m else None
        m = re.search(r"^CMAKE_CXX_COMPILER:\w+=(.*)$", cache, re.M)
        out["compiler_path"] = m.group(1) if m else None
    except OSError:
        pass
    try:
        for e in json.loads((build / "compile_commands.json").read_text()):
            # bench_step's own object: bench_multi compiles the same file with the three-channel mode
            if e["file"].endswith("bench_step.cpp") and "bench_step.dir" in e.get("output", e["command"]):
                toks = shlex.split(e["command"])
                skip = {"-o", "-MF", "-MT", "-c", "-I", "-isystem"}
                flags, prev = [], None
                for t in toks[1:]:
                    if prev in skip or t in skip or t.startswith("-I") or t == "-MD" or t.endswith(".cpp"):
                        prev = t
                        continue
                    flags.append(t)
                    prev = t
                out["flags"] = " ".join(flags)
    except (OSError, ValueError, KeyError):
        out["flags"] = None
    out["isa"] = "baseline x86-64 (no -march)" if out.get("flags") and "-march" not in out["flags"] else out.get("flags")
    return out


def git_info() -> dict:
    def git(*a):
        p = subprocess.run(["git", "-C", str(ROOT), *a], capture_output=True, text=True)
        return p.stdout if p.returncode == 0 else ""
    dirty = [line[3:] for line in git("status", "--porcelain", "--", "cpp/include", "cpp/tools", "cpp/src").splitlines()
             if len(line) > 3]
    return {"commit": git("rev-parse", "HEAD").strip() or None, "core_dirty": bool(dirty), "core_dirty_paths": dirty}


# ---- report --------------------------------------------------------------------------------------
def fmt(x, nd=0):
    if x is None:
        return "–"
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return f"{x:,.{nd}f}"


def markdown(R: dict) -> str:
    m, b, c = R["machine"], R["build"], R["cpp_step_ns"]
    L = []
    # The date and the commit stay in results.json; the page gives the conditions a figure depends on.
    L.append(f"Measured on {m.get('cpu_model')} ({m['cpus_online']} CPUs"
             f"{', virtual machine' if m.get('hypervisor') else ''}), Linux {m['kernel']}, "
             f"{b['compiler']} {b['compiler_version']}, `{b.get('flags')}`, {b.get('build_type')}, {b['isa']}; "
             f"load average {R['method']['loadavg_before'][0]:.2f} before, {R['method']['loadavg_after'][0]:.2f} after; "
             f"pinned to CPU {m['pinned_cpu']}.")
    L.append("")
    L.append(f"**C++ step, R-50 design** (`Traits<3, 0, 1, 5, 5>`), {c['steps_per_rep']:,} timed steps per case × "
             f"{R['method']['reps']} repetitions; each percentile is the median over repetitions, max the largest "
             f"seen. Per-step times include one steady_clock read (a back-to-back pair costs "
             f"{fmt(c['clock_pair_ns_p50'])} ns, and two consecutive reads differ by at least {fmt(c['clock_resolution_ns'])} ns); "
             f"\"batch\" is the mean per step over {R['method']['batch']} steps between two reads; \"> 10 µs\" counts "
             f"steps per million that took longer (interrupts and preemption). The two ratio columns are not "
             f"taken from this table: each is the median over {R['method']['pair_reps']} quadruples of runs "
             f"(realistic, case, case, realistic; {R['method']['pair_steps']:,} steps each) back to back, the "
             f"case's two figures over the realistic two, because this machine's speed drifts over seconds.")
    L.append("")
    L.append("| case | p50 ns | p99 ns | p99.9 ns | max ns | > 10 µs | batch ns | instructions/step | p50 / realistic | p99.9 / realistic | hazard present |")
    L.append("|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|---|")
    for name, k in R["cases"].items():
        s = k["step_ns"]
        label = name.replace("_", " ") + (" (diagnostic)" if k["diagnostic"] else "")
        L.append(f"| {label} | {fmt(s['p50'])} | {fmt(s['p99'])} | {fmt(s['p999'])} | {fmt(s['max'])} | "
                 f"{fmt(s['over_10us_per_million'])} | {fmt(s['batch_mean_ns_p50'], 1)} | {fmt(k['instructions_per_step'])} | "
                 f"{k['p50_over_realistic']:.2f} | {k['p999_over_realistic']:.2f} | {k['evidence']} |")
    L.append("")
    L.append(f"Heap allocations inside the timed loops, all cases and repetitions: "
             f"**{R['heap_allocations_in_timed_loop']}** (the counting hook's positive control "
             f"{'fired' if R['allocation_hook_works'] else 'DID NOT fire'}). Samples rejected in timed loops: "
             f"{R['rejected_steps_in_timed_loops']}.")
    L.append("")
    L.append(f"**Scaling** (realistic replay; n_mu = 2 n1 − r + 1; {R['method']['scaling_steps']:,} steps × "
             f"{R['method']['reps']} repetitions each; flops as counted in `run_bench.flops_per_step`, exp apart):")
    L.append("")
    L.append("| n1 | n2 | n_mu | flops/step | exp/step | instructions/step | instructions/flop | p50 ns | p99.9 ns | max ns | batch ns |")
    L.append("|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|")
    for s in R["scaling"]:
        L.append(f"| {s['n1']} | {s['n2']} | {s['n_mu']} | {fmt(s['flops'])} | {s['exp']} | "
                 f"{fmt(s['instructions_per_step'])} | {s['instructions_per_step'] / s['flops']:.2f} | "
                 f"{fmt(s['p50_ns'])} | {fmt(s['p999_ns'])} | {fmt(s['max_ns'])} | {fmt(s['batch_mean_ns'], 1)} |")
    L.append("")
    pr = R["cpp_instructions_profile"]
    L.append(f"**Where the instructions of an R-50 step go** (callgrind, by source line of the core, grouped; "
             f"{pr['instructions_per_step']:.0f} per step including the benchmark loop's own):")
    L.append("")
    L.append("| part | instructions/step | share |")
    L.append("|---|--:|--:|")
    for role, v in pr["by_role"].items():
        L.append(f"| {role} | {v:.0f} | {100 * v / pr['instructions_per_step']:.1f} % |")
    guards = sum(v for r, v in pr["by_role"].items() if r.startswith("guard") or r.startswith("std::abs"))
    L.append(f"| *all guards* | *{guards:.0f}* | *{100 * guards / pr['instructions_per_step']:.1f} %* |")
    L.append("")
    L.append("Heaviest lines: " + "; ".join(f"`{x['where']}` {x['instructions']:.0f}" for x in pr["core_lines"][:6]) + ".")
    L.append("")
    p = R["python"]
    L.append(f"**Python** (Python {p['python']}, NumPy {p['numpy']}; median over batches of the per-call time):")
    L.append("")
    L.append("| call | median ns/call | p10 | p90 |")
    L.append("|---|--:|--:|--:|")
    for label, key in (("`Controller.step` (C++ core via the binding), ybar list prepared", "python_step_ns"),
                       ("`Controller.step`, ybar tuple prepared", "python_step_tuple_ns"),
                       ("`Controller.step`, ybar list built in the call (as `sim.run`)", "python_step_with_list_ns"),
                       ("`Controller.step`, ybar a float64 ndarray", "python_step_ndarray_ns"),
                       ("`Controller.step`, y_com and y `numpy.float64`", "python_step_float64_ns"),
                       ("no-op Python function, same loop (baseline)", "python_empty_call_ns"),
                       ("`Controller.step_many`, per sample of the replay", "step_many_per_sample_ns"),
                       ("`reference.Controller.step` (NumPy reference)", "reference_step_ns")):
        if key not in p:  # an older results.json
            continue
        s = p[key]
        L.append(f"| {label} | {fmt(s['median'])} | {fmt(s['p10'])} | {fmt(s['p90'])} |")
    L.append("")
    if "cpp_step_ns" in p:
        L.append(f"`step_many` per sample / C++ step per sample (realistic batch figure, {p['cpp_step_ns']:.1f} ns): "
                 f"**{p['goal_step_many_over_cpp']['measured']:.2f}×**. The {GOAL_PYTHON_STEP_NS:.0f} ns goal of "
                 "`Controller.step` is for the Intel Sapphire Rapids machine.")
        L.append("")
    if "instructions_per_call" in p:
        i = p["instructions_per_call"]
        L.append(f"Instructions in `aofc_rt._core` (callgrind; 1 and 3 passes of the replay, differenced): a "
                 f"`Controller.step` call runs {fmt(i['step'])} there, `step_many` "
                 f"{fmt(i['step_many'])} per sample; so the binding's own work on a call "
                 f"(type checks, reading the arguments, the float returned) is **{fmt(i['binding_per_call'])}** "
                 f"instructions. The module's core step is the paper-law (FCAP = 0) instantiation, as `bench_step`'s.")
        L.append("")
    L.append(f"Reference / C++ step (p50): **{R['reference_over_cpp']:,.0f}×**. "
             f"Flops per R-50 step: {R['flops_per_step']['total']} (+ {R['flops_per_step']['exp']} exp), i.e. "
             f"{R['cpp_instructions_per_step'] / R['flops_per_step']['total']:.1f} instructions per flop.")
    L.append("")
    L.append("**Goals** (R-50 design, default build):")
    L.append("")
    L.append("| goal | target | measured | met |")
    L.append("|---|--:|--:|:-:|")
    for g in R["goals"]:
        L.append(f"| {g['goal']} | {g['target']} | {g['measured']} | {'yes' if g['met'] else '**no**'} |")
    missed = [g for g in R["goals"] if not g["met"]]
    L.append("")
    L.append("Missed: " + "; ".join(f"{g['goal']} ({g['measured']}, goal {g['target']})" for g in missed) + "."
             if missed else "Every goal met.")
    L.append("")
    L.append("**Against the flight-control loop budget** (share of one sample period taken by one step):")
    L.append("")
    L.append("| loop rate | period | p50 | p99.9 | worst case p99.9 | max seen |")
    L.append("|--:|--:|--:|--:|--:|--:|")
    for row in R["budget"]:
        L.append(f"| {row['rate_hz']} Hz | {fmt(row['period_us'])} µs | {row['p50_pct']:.3f} % | "
                 f"{row['p999_pct']:.3f} % | {row['worst_p999_pct']:.3f} % | {row['max_pct']:.1f} % |")
    return "\n".join(L) + "\n"


def update_readme(table: str) -> None:
    readme = HERE / "README.md"
    if not readme.exists():
        return
    text = readme.read_text()
    begin, end = "<!-- results:begin -->", "<!-- results:end -->"
    if begin in text and end in text:
        a, b = text.index(begin) + len(begin), text.index(end)
        readme.write_text(text[:a] + "\n" + table + text[b:])


# ---- main ----------------------------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=str(ROOT / "build" / "bench"), help="CMake build dir with bench/bench_step")
    ap.add_argument("--steps", type=int, default=1_000_000, help="timed steps per case and repetition")
    ap.add_argument("--scaling-steps", type=int, default=200_000)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--pair-reps", type=int, default=5, help="ABBA quadruples per case for the worst-case ratios")
    ap.add_argument("--pair-steps", type=int, default=200_000, help="timed steps per run of a quadruple")
    ap.add_argument("--cpu", type=int, default=None, help="CPU to pin to (default: the last one allowed)")
    ap.add_argument("--quick", action="store_true", help="a smoke run: few steps, results not written")
    a = ap.parse_args(argv)
    if a.quick:
        a.steps, a.scaling_steps, a.reps, a.pair_reps, a.pair_steps = 20_000, 5_000, 1, 1, 20_000

    from aofc_rt import r50

    build = Path(a.build).resolve()
    exe = build / "bench" / "bench_step"
    if not exe.exists():
        raise SystemExit(f"{exe}: not built (make bench builds it)")
    cpu = a.cpu if a.cpu is not None else (max(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None)
    bench = Bench(exe, cpu)
    data = build / "data"
    data.mkdir(parents=True, exist_ok=True)
    loadavg_before = list(os.getloadavg())

    # (1) designs and inputs.
    design = r50.paper_design()
    assert design.dims == R50_DIMS, design.dims
    r50_file = data / "r50.design"
    design.save_text(r50_file)
    cases = make_cases(data, design)
    scaling_designs = {}
    for n1 in SCALING_N1:
        for n2 in SCALING_N2:
            p = data / f"r50_n1_{n1}_n2_{n2}.design"
            r50.paper_design(n1=n1, n2=n2, a_sigma=np.linspace(2, 0.2, n2)).save_text(p)
            scaling_designs[(n1, n2)] = p
    real_inputs = cases["realistic"]["inputs"]

    # (2) hazards present?
    print("checking the cases ...", flush=True)
    for name, k in cases.items():
        k["check"] = bench.json(bench.cmd("check", 5, 5, k["design"], k["inputs"], anchor=k["anchor"]))
        ok, k["evidence"] = hazard(name, k["check"])
        if k["check"]["rejected_steps"]:
            raise SystemExit(f"{name}: {k['check']['rejected_steps']} samples rejected: the case would time the "
                             "rejection path; rebuild its inputs")
        if not ok:
            raise SystemExit(f"{name}: hazard not present: {k['evidence']}")
        print(f"  {name}: {k['evidence']}", flush=True)

    # (3) timing, pinned, repetitions interleaved.
    print(f"timing {len(cases)} cases x {a.reps} reps x {a.steps} steps, scaling {len(scaling_designs)} x "
          f"{a.reps} x {a.scaling_steps}, pinned to CPU {cpu} ...", flush=True)
    runs = {name: [] for name in cases}
    pair_alloc: list[int] = []
    srun = {key: [] for key in scaling_designs}
    for _ in range(a.reps):
        for name, k in cases.items():
            runs[name].append(bench.json(bench.cmd("time", 5, 5, k["design"], k["inputs"], a.steps, k["anchor"], pin=True)))
        for (n1, n2), p in scaling_designs.items():
            srun[(n1, n2)].append(bench.json(bench.cmd("time", n1, n2, p, real_inputs, a.scaling_steps, pin=True)))

    # (3b) each case against the realistic replay in ABBA quadruples (realistic, case, case,
    # realistic) run back to back: a VM's speed drifts over seconds (seen here: the same replay at
    # 190 ns, then 290 ns, within a minute), so a ratio is taken from neighbouring runs, never from
    # the medians above; the median over quadruples.
    print(f"pairing each case with the realistic replay: {a.pair_reps} x ABBA x {a.pair_steps} steps ...", flush=True)
    rk = cases["realistic"]
    quads = {name: [] for name in cases if name != "realistic"}
    for _ in range(a.pair_reps):
        for name in quads:
            k = cases[name]
            q = [bench.json(bench.cmd("time", 5, 5, d["design"], d["inputs"], a.pair_steps, d["anchor"], pin=True))
                 for d in (rk, k, k, rk)]
            quads[name].append({m: (q[1]["step_ns"][m] + q[2]["step_ns"][m]) / (q[0]["step_ns"][m] + q[3]["step_ns"][m])
                                for m in ("p50", "p999")})
            pair_alloc.extend(r["allocations_in_timed_loops"] for r in q)
    for name, k in cases.items():
        qs = quads.get(name, [{"p50": 1.0, "p999": 1.0}])
        k["paired"] = {"p50_over_realistic": statistics.median(x["p50"] for x in qs),
                       "p999_over_realistic": statistics.median(x["p999"] for x in qs),
                       "quadruples": len(quads.get(name, [])), "steps_per_run": a.pair_steps}

    # (4) instruction counts (deterministic, so in parallel).
    print("counting instructions under callgrind ...", flush=True)
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        fut = {name: pool.submit(bench.per_cycle, 5, 5, k["design"], k["inputs"], n_lines(k["inputs"]), k["anchor"])
               for name, k in cases.items()}
        sfut = {key: pool.submit(bench.per_cycle, key[0], key[1], p, real_inputs, n_lines(real_inputs))
                for key, p in scaling_designs.items()}
        three = pool.submit(bench.per_cycle, 5, 5, r50_file, real_inputs, n_lines(real_inputs), mode="count3")
        per_cycle = {name: f.result() for name, f in fut.items()}
        s_per_cycle = {key: f.result() for key, f in sfut.items()}
        three_per_cycle = three.result()
    real_cycle = n_lines(real_inputs)
    prof = profile(bench, r50_file, real_inputs, real_cycle)
    for name, k in cases.items():
        lines, flagged = n_lines(k["inputs"]), n_flagged(k["inputs"])
        if flagged == lines:
            k["instructions_per_step"] = per_cycle[name] / lines
        else:  # an untimed realistic lead-in, identical to the realistic pass: subtract it
            assert lines - flagged == real_cycle, name
            k["instructions_per_step"] = (per_cycle[name] - per_cycle["realistic"]) / flagged

    # (5) Python.
    print("timing the Python calls ...", flush=True)
    # step_many per sample is compared with the C++ step's realistic batch figure (the median over
    # repetitions of the mean per step in batches of 1000, as in the table).
    real_batch = statistics.median(r["batch"]["p50_ns"] for r in runs["realistic"])
    py_cmd = [sys.executable, str(HERE / "bench_python.py"), "--inputs", real_inputs, "--cpp-step-ns", repr(real_batch)]
    if a.quick:
        py_cmd += ["--calls", "20000", "--ref-calls", "300", "--no-instructions"]
    if bench.taskset:
        py_cmd = [bench.taskset, "-c", str(cpu)] + py_cmd
    p = subprocess.run(py_cmd, capture_output=True, text=True, cwd=tempfile.gettempdir())
    if p.returncode != 0:
        raise SystemExit(f"failed: {shlex.join(py_cmd)}\n{p.stderr}")
    py = json.loads(p.stdout)

    # (6) assemble.
    first = runs["realistic"][0]
    R = {"schema": 1, "generated": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}
    R["git"] = git_info()
    R["machine"] = machine_info(cpu if bench.taskset else None)
    R["build"] = build_info(build)
    R["build"].update({"compiler": first["build"]["compiler"], "compiler_version": first["build"]["version"],
                       "eigen": first["build"]["eigen"], "fma_enabled": bool(first["build"]["fma"]),
                       "avx_enabled": bool(first["build"]["avx"]), "python_module": "aofc_rt._core: same CMakeLists, "
                       "scikit-build-core Release (pyproject.toml), same core flags"})
    R["method"] = {"timer": "std::chrono::steady_clock around each step (clock pair cost reported)",
                   "steps": a.steps, "reps": a.reps, "pair_reps": a.pair_reps, "pair_steps": a.pair_steps, "batch": first["batch"]["size"], "scaling_steps": a.scaling_steps,
                   "pinning": f"taskset -c {cpu}" if bench.taskset else "none",
                   "instructions": "valgrind --tool=callgrind, whole-program totals at 1 and 3 passes through the "
                                   "inputs, differenced; per step = difference / steps",
                   "loadavg_before": loadavg_before, "quick": a.quick}
    for name, k in cases.items():
        k["step_ns"] = combine(runs[name])
    real_p50 = cases["realistic"]["step_ns"]["p50"]
    for k in cases.values():
        k["p50_over_realistic"] = k["paired"]["p50_over_realistic"]
        k["p999_over_realistic"] = k["paired"]["p999_over_realistic"]
    R["cpp_step_ns"] = cases["realistic"]["step_ns"]
    R["cpp_instructions_per_step"] = cases["realistic"]["instructions_per_step"]
    R["three_channel_instructions_per_step"] = three_per_cycle / real_cycle
    R["three_channel_over_one"] = R["three_channel_instructions_per_step"] / R["cpp_instructions_per_step"]
    R["cpp_instructions_profile"] = prof
    R["python_step_ns"] = py["python_step_ns"]
    R["reference_step_ns"] = py["reference_step_ns"]
    R["reference_over_cpp"] = py["reference_step_ns"]["median"] / real_p50
    R["python"] = py
    R["flops_per_step"] = flops_per_step(*R50_DIMS)
    R["heap_allocations_in_timed_loop"] = sum(k["step_ns"]["heap_allocations_in_timed_loop"] for k in cases.values()) + \
        sum(r["allocations_in_timed_loops"] for rs in srun.values() for r in rs) + sum(pair_alloc)
    R["allocation_hook_works"] = all(r["allocation_hook_works"] for rs in runs.values() for r in rs)
    R["rejected_steps_in_timed_loops"] = sum(k["step_ns"]["rejected_steps"] for k in cases.values())
    R["cases"] = {name: {kk: k[kk] for kk in ("description", "diagnostic", "anchor", "step_ns", "instructions_per_step",
                                              "p50_over_realistic", "p999_over_realistic", "paired", "evidence", "check")}
                  for name, k in cases.items()}
    R["scaling"] = []
    for (n1, n2), rs in srun.items():
        fl = flops_per_step(3, 0, 1, n1, n2)
        s = combine(rs)
        R["scaling"].append({"n1": n1, "n2": n2, "n_mu": fl["n_mu"], "flops": fl["total"], "exp": fl["exp"],
                             "instructions_per_step": s_per_cycle[(n1, n2)] / real_cycle,
                             "p50_ns": s["p50"], "p99_ns": s["p99"], "p999_ns": s["p999"], "max_ns": s["max"],
                             "batch_mean_ns": s["batch_mean_ns_p50"]})
    worst_names = [n for n, k in cases.items() if not k["diagnostic"] and n != "realistic"]
    worst = [cases[n] for n in worst_names]
    worst_name = max(worst_names, key=lambda n: cases[n]["p50_over_realistic"])
    worst_ratio = cases[worst_name]["p50_over_realistic"]
    c = R["cpp_step_ns"]
    worst_p999_name = max(worst_names, key=lambda n: cases[n]["p999_over_realistic"])
    worst_p999_ratio = cases[worst_p999_name]["p999_over_realistic"]
    R["goals"] = [
        {"goal": "C++ step p50", "target": f"≤ {GOAL_P50_NS:.0f} ns", "measured": f"{c['p50']:.0f} ns", "met": c["p50"] <= GOAL_P50_NS},
        {"goal": "C++ step p99.9", "target": f"≤ {GOAL_P999_NS:.0f} ns", "measured": f"{c['p999']:.0f} ns", "met": c["p999"] <= GOAL_P999_NS},
        {"goal": "instructions per step", "target": f"≤ {GOAL_INSTRUCTIONS:.0f}", "measured": f"{R['cpp_instructions_per_step']:.0f}",
         "met": R["cpp_instructions_per_step"] <= GOAL_INSTRUCTIONS},
        {"goal": "`Controller.step` from Python", "target": f"≤ {GOAL_PYTHON_NS:.0f} ns", "measured": f"{py['python_step_ns']['median']:.0f} ns",
         "met": py["python_step_ns"]["median"] <= GOAL_PYTHON_NS},
        {"goal": "`Controller.step` from Python (goal for the Intel Sapphire Rapids machine)",
         "target": f"≤ {GOAL_PYTHON_STEP_NS:.0f} ns", "measured": f"{py['python_step_ns']['median']:.0f} ns",
         "met": py["python_step_ns"]["median"] <= GOAL_PYTHON_STEP_NS},
        {"goal": "`step_many` per sample / C++ step", "target": f"≤ {GOAL_STEP_MANY_OVER_CPP}×",
         "measured": f"{py['goal_step_many_over_cpp']['measured']:.2f}×",
         "met": py["goal_step_many_over_cpp"]["measured"] <= GOAL_STEP_MANY_OVER_CPP},
        {"goal": "NumPy reference / C++ step", "target": f"≥ {GOAL_REFERENCE_RATIO:.0f}×", "measured": f"{R['reference_over_cpp']:.0f}×",
         "met": R["reference_over_cpp"] >= GOAL_REFERENCE_RATIO},
        {"goal": "worst-case p50 / realistic p50", "target": f"≤ {GOAL_WORST_OVER_REALISTIC}", "measured": f"{worst_ratio:.2f} ({worst_name.replace('_', ' ')})",
         "met": worst_ratio <= GOAL_WORST_OVER_REALISTIC},
        {"goal": "worst-case p99.9 / realistic p99.9", "target": f"≤ {GOAL_WORST_OVER_REALISTIC}",
         "measured": f"{worst_p999_ratio:.2f} ({worst_p999_name.replace('_', ' ')})",
         "met": worst_p999_ratio <= GOAL_WORST_OVER_REALISTIC},
        {"goal": "three R-50 channels (`MultiController`) / one channel, instructions", "target": f"≤ {GOAL_THREE_CHANNELS}×",
         "measured": f"{R['three_channel_over_one']:.2f}× ({R['three_channel_instructions_per_step']:,.0f})",
         "met": R["three_channel_over_one"] <= GOAL_THREE_CHANNELS},
        {"goal": "instructions per step (baseline x86-64, GCC 12)", "target": f"≤ {GOAL_INSTRUCTIONS_GCC12:,.0f}",
         "measured": f"{R['cpp_instructions_per_step']:,.0f}", "met": R["cpp_instructions_per_step"] <= GOAL_INSTRUCTIONS_GCC12},
        {"goal": "C++ step p50 (goal for the Intel Sapphire Rapids machine)", "target": f"≤ {GOAL_P50_NS_INTEL:.0f} ns",
         "measured": f"{c['p50']:.0f} ns", "met": c["p50"] <= GOAL_P50_NS_INTEL},
        {"goal": "heap allocations in the timed loop", "target": "0", "measured": str(R["heap_allocations_in_timed_loop"]),
         "met": R["heap_allocations_in_timed_loop"] == 0 and R["allocation_hook_works"]},
    ]
    worst_p999 = max(k["step_ns"]["p999"] for k in worst)
    R["budget"] = [{"rate_hz": hz, "period_us": 1e6 / hz, "p50_pct": 100 * c["p50"] * hz / 1e9,
                    "p999_pct": 100 * c["p999"] * hz / 1e9, "worst_p999_pct": 100 * worst_p999 * hz / 1e9,
                    "max_pct": 100 * max(k["step_ns"]["max"] for k in cases.values()) * hz / 1e9} for hz in BUDGETS_HZ]
    R["method"]["loadavg_after"] = list(os.getloadavg())

    table = markdown(R)
    print(table)
    if a.quick:
        print("--quick: results not written")
        return 0
    tmp = HERE / "results.json.tmp"
    tmp.write_text(json.dumps(R, indent=1, ensure_ascii=False) + "\n")
    tmp.replace(HERE / "results.json")
    (HERE / "results.md").write_text(table)
    update_readme(table)
    print(f"wrote {os.path.relpath(HERE / 'results.json')}, results.md, README.md table")
    return 0


if __name__ == "__main__":
    sys.exit(main())
