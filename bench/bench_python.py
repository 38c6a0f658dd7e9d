"""Python-side step cost on the realistic R-50 replay: ``aofc_rt.Controller.step`` (the C++ core
through pybind11) and ``aofc_rt.reference.Controller.step`` (the NumPy reference), per call.

Calls are timed in batches with ``time.perf_counter_ns`` (one clock pair per batch, so the clock
costs nothing per call); the figure is the median over batches of the batch time / batch size. The
same loop calling a no-op Python function is timed too and reported, not subtracted.

    python bench/bench_python.py --inputs realistic.txt [--calls 200000] [--ref-calls 5200]

prints one JSON object. ``run_bench.py`` runs it pinned to one CPU (make bench).
"""
from __future__ import annotations

import argparse
import gc
import json
import platform
import statistics
import sys
import time

import numpy as np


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

    ``new_list``: build the ybar list in the call, as ``aofc_rt.sim`` does.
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
    a = ap.parse_args(argv)

    from aofc_rt import Controller, r50
    from aofc_rt.reference import Controller as ReferenceController

    design = r50.paper_design()
    args = load_inputs(a.inputs)
    gc.disable()  # a collection inside a batch is the harness, not the step
    try:
        ctrl = Controller(design)
        per_call_ns(ctrl.step, args, len(args) - len(args) % a.batch, a.batch)   # warm-up
        cpp = per_call_ns(ctrl.step, args, a.calls, a.batch)
        # The same call with the list made per call, as aofc_rt.sim does.
        cpp_list = per_call_ns(ctrl.step, args, a.calls // 4, a.batch, new_list=True)
        # Baseline: the same loop calling a no-op Python function (loop, unpacking, one call).
        empty = per_call_ns(lambda *_: None, args, a.calls // 4, a.batch)
        ref = ReferenceController(design)
        per_call_ns(ref.step, args, a.ref_batch * 5, a.ref_batch)               # warm-up
        refs = per_call_ns(ref.step, args, a.ref_calls, a.ref_batch)
    finally:
        gc.enable()
    out = {
        "python_step_ns": summary(cpp),
        "python_step_with_list_ns": summary(cpp_list),
        "python_empty_call_ns": summary(empty),
        "reference_step_ns": summary(refs),
        "calls": a.calls, "batch": a.batch, "ref_calls": a.ref_calls, "ref_batch": a.ref_batch,
        "python": sys.version.split()[0], "implementation": platform.python_implementation(),
        "numpy": np.__version__,
    }
    json.dump(out, sys.stdout)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
