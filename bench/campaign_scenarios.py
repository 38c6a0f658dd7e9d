"""Rates of the campaign scenarios beyond the R-50: ``linear`` (compiled loop), ``jsbsim`` and
``jsbsim_axes`` (sim.run).

    .venv/bin/python bench/campaign_scenarios.py [--cases 4000] [--jsbsim-cases 40] [--axes-cases 200]
        [--only NAME] [--json FILE]

The specs are examples/campaigns/linear.toml (20 s at 100 Hz, 10 plant sub-steps, noisy sensors),
examples/campaigns/jsbsim.toml and examples/campaigns/jsbsim_axes.toml. ``--only``: measure one
scenario and keep the others' numbers in FILE. "Excluding start-up": a throughput is the steady rate between
the first finished part and the last (the first task's designs, the workers' imports and JSBSim's
first trims are outside it); an in-process figure is timed after a first call. Prints a Markdown
table (docs/campaigns.md) and writes the numbers as JSON. Wall-clock on whatever else the machine
is doing; compare only within one run.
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


def _time(f) -> float:
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def _throughput(spec, cases: int, workers: int, cases_per_task: int | None = None) -> dict:
    from aofc_rt.campaign import cluster
    stamps: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        r = cluster.run(spec, cases, tmp, workers=workers, progress=False, cases_per_task=cases_per_task,
                        on_part=lambda a, b, s=stamps: s.append(time.perf_counter()))
    per_task = cases_per_task or spec.cases_per_task
    return {"cases": cases, "wall_s": r["seconds"], "cases_per_s": (cases - per_task) / (stamps[-1] - stamps[0])}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=4000, help="linear cases per throughput run")
    ap.add_argument("--jsbsim-cases", type=int, default=40, help="jsbsim cases per throughput run")
    ap.add_argument("--json", default=str(ROOT / "bench" / "campaign_scenarios.json"))
    ap.add_argument("--axes-cases", type=int, default=200, help="jsbsim_axes cases per throughput run (each "
                    "worker's first task makes six designs: enough cases to see past it)")
    ap.add_argument("--only", choices=("linear", "jsbsim", "jsbsim_axes"), help="one scenario")
    args = ap.parse_args()
    path = pathlib.Path(args.json)
    res: dict = json.loads(path.read_text()) if args.only and path.exists() else {}
    res["cpus"] = os.cpu_count()
    if args.only in (None, "linear"):
        _linear(res, args.cases)
    for name, n in (("jsbsim", args.jsbsim_cases), ("jsbsim_axes", args.axes_cases)):
        if args.only in (None, name):
            _jsbsim(res, name, n)
    path.write_text(json.dumps(res, indent=1) + "\n")
    print(table(res))


def _linear(res: dict, n_cases: int) -> None:
    from aofc_rt import campaign
    from aofc_rt.campaign import engine
    from aofc_rt.studies import linear_loop

    lin = campaign.load(ROOT / "examples" / "campaigns" / "linear.toml")
    b = engine.build(lin, lin.case(0))
    res["linear_samples"] = b.n
    one = [engine.build(lin, lin.case(0))]
    linear_loop.fly(one)
    res["linear_run_cpp_ms"] = 1e3 * statistics.median(
        _time(lambda: linear_loop.fly([engine.build(lin, lin.case(0))])) for _ in range(30))
    b16 = [engine.build(lin, lin.case(i)) for i in range(16)]
    res["linear_run_cpp_batch16_ms"] = 1e3 * _time(lambda: linear_loop.fly(b16)) / 16
    res["linear_run_sim_ms"] = 1e3 * statistics.median(
        _time(lambda: engine.simulate(lin, engine.build(lin, lin.case(0)))) for _ in range(3))
    cases = [lin.case(i) for i in range(16, 816)]
    engine.run_cases(lin, cases[:16])
    res["linear_case_in_process_ms"] = 1e3 * _time(lambda: engine.run_cases(lin, cases)) / len(cases)
    for workers in (1, 2):
        res[f"linear_workers{workers}"] = _throughput(lin, n_cases, workers)


def _jsbsim(res: dict, name: str, n_cases: int) -> None:
    from aofc_rt import campaign
    from aofc_rt.campaign import engine
    jsb = campaign.load(ROOT / "examples" / "campaigns" / f"{name}.toml")
    jcases = [jsb.case(i) for i in range(8)]
    engine.run_cases(jsb, jcases[:2])
    res[f"{name}_case_in_process_s"] = _time(lambda: engine.run_cases(jsb, jcases[2:])) / 6
    res[f"{name}_workers2"] = _throughput(jsb, n_cases, 2)


def table(r: dict) -> str:
    lines = [
        "| measured | |",
        "|---|--:|",
        f"| `linear`: one 20 s run, {r['linear_samples']} samples × 10 sub-steps, compiled (1 case) | "
        f"{r['linear_run_cpp_ms']:.2f} ms |",
        f"| the same, per case in a batch of 16 | {r['linear_run_cpp_batch16_ms']:.2f} ms |",
        f"| the same run through `sim.run` on `sim.LinearPlant` | {r['linear_run_sim_ms']:.0f} ms |",
        f"| `linear`: one case in one process (plant, run, score, row) | {r['linear_case_in_process_ms']:.2f} ms |",
    ]
    for w in (1, 2):
        x = r[f"linear_workers{w}"]
        lines.append(f"| `linear`, {w} worker{'s' if w > 1 else ''}: {x['cases']} cases | {x['cases_per_s']:.0f} "
                     f"cases/s ({x['wall_s']:.1f} s wall) |")
    for name, what in (("jsbsim", "c172p, 18 s at 100 Hz"), ("jsbsim_axes", "c172p in three axes, 20 s at 100 Hz")):
        if f"{name}_workers2" not in r:
            continue
        j = r[f"{name}_workers2"]
        lines += [f"| `{name}` ({what}, sim.run): one case in one process | "
                  f"{r[f'{name}_case_in_process_s']:.2f} s |",
                  f"| `{name}`, 2 workers: {j['cases']} cases | {j['cases_per_s']:.2f} cases/s "
                  f"({j['wall_s']:.1f} s wall) |"]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
