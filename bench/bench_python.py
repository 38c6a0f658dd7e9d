"""Python-side step cost on the realistic R-50 replay: ``aofc_rt.Controller.step`` (the C++ core
through the binding) with each common form of ybar, ``Controller.step_many`` (the replay as arrays,
looped in C++) per sample against the C++ step, and ``aofc_rt.reference.Controller.step`` (the
NumPy reference), per call.

Calls are timed in batches with ``time.perf_counter_ns`` (one clock pair per batch, so the clock
costs nothing per call); the figure is the median over batches of the batch time / batch size. The
same loop calling a no-op Python function is timed too and reported, not subtracted. step_many is
timed over the whole replay per call, each from ``reset()`` (outside the timing), as bench_step
replays it; the C++ step per sample it is compared with is bench_step's realistic batch figure
(``--cpp-step-ns``, as run_bench.py passes it, or ``--bench-step EXE``: run bench_step here, on the
same inputs, with the CPU affinity of this process).

    python bench/bench_python.py --inputs realistic.txt [--calls 200000] [--ref-calls 5200]
        [--cpp-step-ns NS | --bench-step build/bench/bench/bench_step]

prints one JSON object on stdout and a summary on stderr. ``run_bench.py`` runs it pinned to one
CPU (make bench); the inputs are its realistic case (``y_com theta q flag u_expected`` per line).
"""
from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

# The Python step's goals. The 170 ns is for the Intel Sapphire Rapids machine (where a pybind11 method of
# step's signature that does nothing costs 75-78 ns); elsewhere the flag only says how far off it is.
GOAL_STEP_NS = 170.0
GOAL_STEP_MANY_OVER_CPP = 1.2


def load_inputs(path: str) -> list[tuple[float, float, list[float]]]:
    """(y_com, theta, [q]) per sample: the lists are made once, outside any timing."""
    rows = []
    with open(path, encoding="ascii") as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            y_com, theta, q = (float(x) for x in line.split()[:3])
            rows.append((y_com, theta, [q]))
    return rows


def per_call_ns(step, args, calls: int, batch: int, new_list: bool = False) -> list[float]:
    """Per-call ns of each batch of ``batch`` consecutive calls, ``calls`` calls in all.

    ``new_list``: build the ybar list in the call, as ``aofc_rt.sim`` does. ``args``: (y_com, y,
    ybar) per sample, ybar in the form to time.
    """
    n = len(args)
    out = []
    clock = time.perf_counter_ns
    done, i = 0, 0
    while done < calls:
        chunk = args[i:i + batch]
        if len(chunk) < batch:          # wrap: batches never straddle the end of the replay
            i = 0
            continue
        if new_list:
            t0 = clock()
            for a, b, c in chunk:
                step(a, b, [c[0]])
            t1 = clock()
        else:
            t0 = clock()
            for a, b, c in chunk:
                step(a, b, c)
            t1 = clock()
        out.append((t1 - t0) / batch)
        done += batch
        i = (i + batch) % n
    return out


def step_many_ns(ctrl, args, replays: int) -> list[float]:
    """Per-sample ns of ``step_many`` over the whole replay, each call from ``reset()``."""
    y_com = np.array([a for a, _, _ in args], dtype=np.float64)
    y = np.array([b for _, b, _ in args], dtype=np.float64)
    ybar = np.array([c for _, _, c in args], dtype=np.float64)
    clock = time.perf_counter_ns
    out = []
    for _ in range(replays):
        ctrl.reset()
        t0 = clock()
        ctrl.step_many(y_com, y, ybar)
        t1 = clock()
        out.append((t1 - t0) / len(y_com))
    return out


def bench_step_ns(exe: str, inputs: str, steps: int) -> float:
    """bench_step's realistic batch figure (mean per step over batches of 1000, median over batches)
    on these inputs and the R-50 design, with this process's CPU affinity (inherited)."""
    from aofc_rt import r50

    with tempfile.TemporaryDirectory() as d:
        design = os.path.join(d, "r50.design")
        r50.paper_design().save_text(design)
        cmd = [exe, "time", "--n1", "5", "--n2", "5", "--design", design, "--inputs", inputs, "--steps", str(steps)]
        p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"failed: {' '.join(cmd)}\n{p.stderr}")
    return float(json.loads(p.stdout)["batch"]["p50_ns"])


def _child(mode: str, passes: int, inputs: str) -> None:
    """Under callgrind (instructions): ``passes`` passes of the replay through ``Controller.step``
    (mode "step", ybar a list made beforehand) or ``Controller.step_many`` (mode "step_many")."""
    from aofc_rt import Controller, r50

    args = load_inputs(inputs)
    ctrl = Controller(r50.paper_design())
    if mode == "step":
        step = ctrl.step
        for _ in range(passes):
            ctrl.reset()
            for a, b, c in args:
                step(a, b, c)
    else:
        y_com = np.array([a for a, _, _ in args], dtype=np.float64)
        y = np.array([b for _, b, _ in args], dtype=np.float64)
        ybar = np.array([c for _, _, c in args], dtype=np.float64)
        for _ in range(passes):
            ctrl.reset()
            ctrl.step_many(y_com, y, ybar)


def _ir_in_core(out: str) -> int:
    """Ir inside aofc_rt's _core module from a callgrind output file (self costs per function, as
    callgrind_annotate gives them). Only these are compared: the interpreter's own count varies from
    run to run with the imports (hashes of addresses), and does not cancel in the difference."""
    p = subprocess.run(["callgrind_annotate", "--threshold=100", "--inclusive=no", out],
                       capture_output=True, text=True, check=True)
    core = 0
    for line in p.stdout.splitlines():
        parts = line.split(None, 2)
        if len(parts) < 3 or not parts[0].replace(",", "").isdigit() or "PROGRAM TOTALS" in line:
            continue
        if "/aofc_rt/_core." in parts[2]:
            core += int(parts[0].replace(",", ""))
    return core


def instructions(inputs: str) -> dict:
    """Instructions per call (callgrind, deterministic): each mode at 1 and 3 passes through the
    replay, differenced, so start-up cancels; counted inside aofc_rt._core (the core's step and the
    binding). The binding's own work on a call is step's count less step_many's per sample (the
    same core step, looped in C++)."""
    n = len(load_inputs(inputs))
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")   # no BLAS threads spinning
    res = {}
    with tempfile.TemporaryDirectory() as d:
        jobs = {}
        for mode in ("step", "step_many"):
            for passes in (1, 3):
                out = os.path.join(d, f"{mode}{passes}.out")
                cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable,
                       os.path.abspath(__file__), "--inputs", inputs, "--callgrind-child", mode, str(passes)]
                jobs[(mode, passes)] = (out, subprocess.Popen(cmd, stdout=subprocess.DEVNULL,
                                                              stderr=subprocess.PIPE, text=True, env=env))
        for (mode, passes), (_, proc) in jobs.items():
            _, err = proc.communicate()
            if proc.returncode != 0:
                raise SystemExit(f"callgrind run {mode} x{passes} failed:\n{err[-2000:]}")
        for mode in ("step", "step_many"):
            res[mode] = (_ir_in_core(jobs[(mode, 3)][0]) - _ir_in_core(jobs[(mode, 1)][0])) / (2 * n)
    res["binding_per_call"] = res["step"] - res["step_many"]
    return res


def summary(xs: list[float]) -> dict:
    xs = sorted(xs)
    q = lambda p: xs[min(len(xs) - 1, int(p * (len(xs) - 1)))]  # noqa: E731
    return {"median": statistics.median(xs), "p10": q(0.1), "p90": q(0.9), "min": xs[0], "max": xs[-1],
            "batches": len(xs)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--inputs", required=True)
    ap.add_argument("--calls", type=int, default=200_000, help="Controller.step calls")
    ap.add_argument("--batch", type=int, default=1000)
    ap.add_argument("--ref-calls", type=int, default=5200, help="reference Controller.step calls")
    ap.add_argument("--ref-batch", type=int, default=100)
    ap.add_argument("--replays", type=int, default=100, help="step_many calls, each over the whole replay")
    cpp = ap.add_mutually_exclusive_group()
    cpp.add_argument("--cpp-step-ns", type=float, help="the C++ step per sample (bench_step's realistic batch figure)")
    cpp.add_argument("--bench-step", help="bench_step to run here for that figure")
    ap.add_argument("--bench-step-steps", type=int, default=200_000)
    ap.add_argument("--no-instructions", action="store_true", help="skip the callgrind counts")
    ap.add_argument("--callgrind-child", nargs=2, metavar=("MODE", "PASSES"), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.callgrind_child:
        _child(a.callgrind_child[0], int(a.callgrind_child[1]), a.inputs)
        return 0

    from aofc_rt import Controller, r50
    from aofc_rt.reference import Controller as ReferenceController

    design = r50.paper_design()
    args = load_inputs(a.inputs)
    # The same samples with ybar as a tuple and as a float64 array, and y_com, y as numpy.float64.
    args_tuple = [(y_com, y, tuple(ybar)) for y_com, y, ybar in args]
    args_array = [(y_com, y, np.array(ybar, dtype=np.float64)) for y_com, y, ybar in args]
    args_f64 = [(np.float64(y_com), np.float64(y), ybar) for y_com, y, ybar in args]
    gc.disable()  # a collection inside a batch is the harness, not the step
    try:
        ctrl = Controller(design)
        per_call_ns(ctrl.step, args, len(args) - len(args) % a.batch, a.batch)   # warm-up
        cpp = per_call_ns(ctrl.step, args, a.calls, a.batch)
        cpp_tuple = per_call_ns(ctrl.step, args_tuple, a.calls // 4, a.batch)
        # The same call with the list made per call, as aofc_rt.sim does.
        cpp_list = per_call_ns(ctrl.step, args, a.calls // 4, a.batch, new_list=True)
        cpp_array = per_call_ns(ctrl.step, args_array, a.calls // 4, a.batch)
        cpp_f64 = per_call_ns(ctrl.step, args_f64, a.calls // 4, a.batch)
        # Baseline: the same loop calling a no-op Python function (loop, unpacking, one call).
        empty = per_call_ns(lambda *_: None, args, a.calls // 4, a.batch)
        step_many_ns(ctrl, args, 5)                                              # warm-up
        many = step_many_ns(ctrl, args, a.replays)
        ref = ReferenceController(design)
        per_call_ns(ref.step, args, a.ref_batch * 5, a.ref_batch)               # warm-up
        refs = per_call_ns(ref.step, args, a.ref_calls, a.ref_batch)
    finally:
        gc.enable()
    cpp_step = a.cpp_step_ns
    if a.bench_step:
        cpp_step = bench_step_ns(a.bench_step, a.inputs, a.bench_step_steps)
    out = {
        "python_step_ns": summary(cpp),
        "python_step_tuple_ns": summary(cpp_tuple),
        "python_step_with_list_ns": summary(cpp_list),
        "python_step_ndarray_ns": summary(cpp_array),
        "python_step_float64_ns": summary(cpp_f64),
        "python_empty_call_ns": summary(empty),
        "step_many_per_sample_ns": summary(many),
        "reference_step_ns": summary(refs),
        "calls": a.calls, "batch": a.batch, "ref_calls": a.ref_calls, "ref_batch": a.ref_batch,
        "replays": a.replays, "replay_samples": len(args),
        "python": sys.version.split()[0], "implementation": platform.python_implementation(),
        "numpy": np.__version__,
    }
    if not a.no_instructions:
        out["instructions_per_call"] = instructions(a.inputs)
    step_ns = out["python_step_ns"]["median"]
    out["goal_step_ns"] = {"target": GOAL_STEP_NS, "measured": step_ns, "over": step_ns > GOAL_STEP_NS,
                           "note": "the 170 ns goal is for the Intel Sapphire Rapids machine"}
    if cpp_step is not None:
        ratio = out["step_many_per_sample_ns"]["median"] / cpp_step
        out["cpp_step_ns"] = cpp_step
        out["cpp_step_source"] = "bench_step run here" if a.bench_step else "given (--cpp-step-ns)"
        out["goal_step_many_over_cpp"] = {"target": GOAL_STEP_MANY_OVER_CPP, "measured": ratio,
                                          "over": ratio > GOAL_STEP_MANY_OVER_CPP}
    json.dump(out, sys.stdout)
    sys.stdout.write("\n")
    print_summary(out, sys.stderr)
    return 0


LABELS = (
    ("python_step_ns", "Controller.step, ybar a list prepared"),
    ("python_step_tuple_ns", "Controller.step, ybar a tuple prepared"),
    ("python_step_with_list_ns", "Controller.step, ybar list built in the call"),
    ("python_step_ndarray_ns", "Controller.step, ybar a float64 ndarray"),
    ("python_step_float64_ns", "Controller.step, y_com, y numpy.float64"),
    ("python_empty_call_ns", "no-op Python function, same loop"),
    ("step_many_per_sample_ns", "Controller.step_many, per sample"),
    ("reference_step_ns", "reference.Controller.step (NumPy)"),
)


def print_summary(out: dict, f) -> None:
    """The figures and the goals' flags, for a reader (run_bench.py renders its own table)."""
    for key, label in LABELS:
        s = out[key]
        f.write(f"{label:46s} {s['median']:10,.1f} ns  (p10 {s['p10']:,.1f}, p90 {s['p90']:,.1f})\n")
    g = out["goal_step_ns"]
    f.write(f"Controller.step {g['measured']:.0f} ns vs goal <= {g['target']:.0f} ns: "
            f"{'OVER' if g['over'] else 'met'} ({g['note']})\n")
    if "cpp_step_ns" in out:
        r = out["goal_step_many_over_cpp"]
        f.write(f"step_many {out['step_many_per_sample_ns']['median']:.1f} ns/sample vs C++ step "
                f"{out['cpp_step_ns']:.1f} ns ({out['cpp_step_source']}): {r['measured']:.2f}x, goal <= "
                f"{r['target']}x: {'OVER' if r['over'] else 'met'}\n")
    else:
        f.write("step_many vs C++ step: no C++ figure (--cpp-step-ns or --bench-step)\n")
    if "instructions_per_call" in out:
        i = out["instructions_per_call"]
        f.write(f"instructions in _core: Controller.step {i['step']:,.0f} per call, step_many {i['step_many']:,.0f} "
                f"per sample; the binding's work on a call {i['binding_per_call']:,.0f}\n")


if __name__ == "__main__":
    sys.exit(main())
