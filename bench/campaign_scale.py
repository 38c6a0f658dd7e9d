"""Scale of aofc_rt.campaign, measured: one run, one case, Dask's per-task cost, 1 and 2 workers.

    .venv/bin/python bench/campaign_scale.py [--cases 4000] [--json bench/campaign_scale.json]

Prints a Markdown table (the figures of docs/campaigns.md) and writes the numbers as JSON. The
spec is examples/campaigns/r50.toml. Timings are wall-clock medians on whatever else the
machine is doing; compare them only within one run.
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")    # as in a Dask worker (distributed sets it)

import argparse  # noqa: E402
import json  # noqa: E402
import pathlib  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _noop(i):
    return [i]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=4000, help="cases per throughput run")
    ap.add_argument("--json", default=str(ROOT / "bench" / "campaign_scale.json"))
    args = ap.parse_args()

    from distributed import Client, LocalCluster

    from aofc_rt import campaign
    from aofc_rt.campaign import cluster, engine, results
    from aofc_rt.studies.r50 import loop

    spec = campaign.load(ROOT / "examples" / "campaigns" / "r50.toml")
    res: dict = {"cpus": os.cpu_count(), "spec": "examples/campaigns/r50.toml", "samples": 0}

    # One run: 13 s at 200 Hz, 10 plant sub-steps per sample.
    b = engine.build(spec, spec.case(0))
    res["samples"] = b.n
    loop.fly([b])
    res["run_cpp_ms"] = 1e3 * statistics.median(_time(lambda: loop.fly([b])) for _ in range(30))
    b16 = [engine.build(spec, spec.case(i)) for i in range(16)]
    res["run_cpp_batch16_ms"] = 1e3 * statistics.median(_time(lambda: loop.fly(b16)) for _ in range(5)) / 16
    res["run_sim_ms"] = 1e3 * statistics.median(_time(lambda: loop.simulate(b)) for _ in range(3))
    plain = campaign.loads("[campaign]\n[[designs]]\nname = 'paper'\n", "nominal")
    bp = engine.build(plain, plain.case(0))
    res["run_sim_no_sensors_ms"] = 1e3 * statistics.median(_time(lambda: loop.simulate(bp)) for _ in range(3))

    # One case in one process: build (design cached), fly, evaluate, the row.
    cases = [spec.case(i) for i in range(16, 416)]
    engine.run_cases(spec, cases[:16])
    res["case_in_process_ms"] = 1e3 * _time(lambda: engine.run_cases(spec, cases)) / len(cases)

    # Dask: the per-task cost of a no-op task, and the part each task writes.
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as lc, \
            Client(lc) as client:
        client.gather(client.map(_noop, range(50)))
        n = 1000
        t = _time(lambda: client.gather(client.map(_noop, range(n, 2 * n))))
        res["task_overhead_ms"] = 1e3 * t / n
        res["task_roundtrip_ms"] = 1e3 * statistics.median(
            _time(lambda: client.submit(_noop, 0, pure=False).result()) for _ in range(50))
    rows = engine.run_cases(spec, cases[:50])
    with tempfile.TemporaryDirectory() as tmp:
        results.prepare(tmp, spec)
        res["part_write_ms"] = 1e3 * statistics.median(
            _time(lambda: results.write_part(tmp, 16, 66, rows)) for _ in range(10))

    # Throughput with 1 and 2 workers: steady rate between the first and the last part.
    for workers in (1, 2):
        stamps: list[float] = []
        with tempfile.TemporaryDirectory() as tmp:
            r = cluster.run(spec, args.cases, tmp, workers=workers, progress=False,
                            on_part=lambda a, b, s=stamps: s.append(time.perf_counter()))
        first = spec.cases_per_task
        res[f"workers{workers}"] = {"cases": args.cases, "wall_s": r["seconds"],
                                    "cases_per_s": (args.cases - first) / (stamps[-1] - stamps[0])}
    r1, r2 = res["workers1"]["cases_per_s"], res["workers2"]["cases_per_s"]
    per_task_cases = spec.cases_per_task
    task_s = per_task_cases / r1
    res["overhead_fraction"] = res["task_overhead_ms"] / 1e3 / task_s
    res["projected_1e5_2cores_min"] = 1e5 / r2 / 60
    # 100 workers each as fast as one here, unless the scheduler (one task's cost at a time) or
    # the client (one part written at a time) cannot keep up: each is a cap of cases per second.
    for size in (50, 500):
        caps = {"workers": 100 * r1, "scheduler": size / (res["task_overhead_ms"] / 1e3),
                "client": size / (res["part_write_ms"] * size / 50 / 1e3)}
        res[f"projected_100_workers_{size}"] = {"cases_per_hour": 3600 * min(caps.values()),
                                                "limit": min(caps, key=lambda k: caps[k]),
                                                "caps_cases_per_s": caps}
    pathlib.Path(args.json).write_text(json.dumps(res, indent=1) + "\n")
    print(table(res))


def _time(f) -> float:
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def table(r: dict) -> str:
    w1, w2 = r["workers1"], r["workers2"]
    lines = [
        "| measured | |",
        "|---|--:|",
        f"| one 13 s run, {r['samples']} samples × 10 sub-steps, compiled (`_r50_loop.fly_r50`, 1 case) | "
        f"{r['run_cpp_ms']:.2f} ms |",
        f"| the same, per case in a batch of 16 | {r['run_cpp_batch16_ms']:.2f} ms |",
        f"| the same run through `sim.run` (C++ controller, Python plant and sensors) | {r['run_sim_ms']:.0f} ms |",
        f"| `sim.run` on `r50.Plant` without sensors | {r['run_sim_no_sensors_ms']:.0f} ms |",
        f"| one case in one process: plant, command, noise, run, metrics, row | {r['case_in_process_ms']:.2f} ms |",
        f"| Dask per-task cost (no-op tasks, 2 workers) | {r['task_overhead_ms']:.2f} ms |",
        f"| Dask round trip of one task | {r['task_roundtrip_ms']:.1f} ms |",
        f"| writing one part (50 rows, Parquet) on the client | {r['part_write_ms']:.1f} ms |",
        f"| 1 worker: {w1['cases']} cases | {w1['cases_per_s']:.0f} cases/s ({w1['wall_s']:.1f} s wall) |",
        f"| 2 workers: {w2['cases']} cases | {w2['cases_per_s']:.0f} cases/s ({w2['wall_s']:.1f} s wall) |",
        f"| scheduling cost per task of 50 cases | {100 * r['overhead_fraction']:.2f} % of the task |",
        f"| projected: 10^5 cases on these 2 cores | {r['projected_1e5_2cores_min']:.1f} min |",
    ]
    for size in (50, 500):
        p = r[f"projected_100_workers_{size}"]
        lines.append(f"| projected: 100 workers like one here, {size} cases a task | "
                     f"{p['cases_per_hour'] / 1e6:.0f} M cases/h (limit: {p['limit']}) |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
