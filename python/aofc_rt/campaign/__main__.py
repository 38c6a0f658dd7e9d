"""``python -m aofc_rt.campaign run SPEC --cases N --out RESULTS | report RESULTS | rerun RESULTS --case I``.

An error is one line on stderr (``error: ...``, no traceback) and exit status 2; an interrupted
run exits 130 and resumes with the same command.
"""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys


def _run(args) -> int:
    from . import cluster
    from .spec import load
    spec = load(args.spec)                      # every check before anything runs
    res = cluster.run(spec, args.cases, args.out, scheduler=args.scheduler, workers=args.workers,
                      cases_per_task=args.cases_per_task, progress=not args.no_progress, in_process=args.serial)
    rate = res["ran"] / res["seconds"] if res["ran"] else math.nan
    print(f"campaign: {res['ran']} cases in {res['tasks']} tasks, {res['seconds']:.1f} s ({rate:.1f} cases/s); "
          f"results in {args.out}; python -m aofc_rt.campaign report {args.out}")
    return 0


def _report(args) -> int:
    from . import report
    folder = report.write(args.results, figures=not args.no_figures)
    print((folder / "report.md").read_text(encoding="utf-8"))
    print(f"wrote {folder}/")
    return 0


def _rerun(args) -> int:
    from .. import plot
    from . import engine, results
    spec = results.load_spec(args.results)
    if not any(a <= args.case < b for a, b in results.done(args.results)):
        raise results.ResultsError(f"--case: case {args.case} is not in the results in {args.results} "
                                   "(never run, or its part is damaged)")
    case = spec.case(args.case)
    b = engine.build(spec, case)
    if b.error:
        print(f"case {args.case}: infeasible: {b.error}")
        return 0
    out = engine.simulate(spec, b)              # the Python path: sim.run on the scenario's plant
    row = engine.row(spec, b, out)
    folder = pathlib.Path(args.out or pathlib.Path(args.results) / f"case-{args.case}")
    folder.mkdir(parents=True, exist_ok=True)
    keep = {k: v for k, v in row.items() if not (isinstance(v, float) and not math.isfinite(v))}
    (folder / "case.json").write_text(json.dumps(keep, indent=1) + "\n", encoding="utf-8")
    title = f"case {args.case} ({case['design']}, sample {case['sample']}, seed {case['seed']}): {row['state']}"
    if isinstance(b.design, (list, tuple)):          # several channels: a figure per channel
        from .. import sim
        names = []
        for i, d in enumerate(b.design):
            names.append(f"case-ch{i}.png")
            plot.run(sim.channel(out, i), d, title=f"{title}, channel {i}").savefig(folder / names[-1], dpi=90)
    else:
        names = ["case.png"]
        plot.run(out, b.design, title=title).savefig(folder / "case.png", dpi=90)
    print(json.dumps(keep, indent=1))
    print(f"wrote {folder}/case.json, {', '.join(names)}")
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (its usage on --help only)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _count(text: str) -> int:
    """A whole number of cases: ``1000``, ``1_000`` or ``1e9``."""
    try:
        return int(text)
    except ValueError:
        pass
    try:
        x = float(text)
    except ValueError:
        x = math.nan
    if not (math.isfinite(x) and x == int(x)):
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}")
    return int(x)


def main(argv=None) -> int:
    ap = _Parser(prog="python -m aofc_rt.campaign", description=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run (or resume) a campaign")
    r.add_argument("spec", help="the dispersion spec (TOML)")
    r.add_argument("--cases", type=_count, required=True, help="number of cases")
    r.add_argument("--out", required=True, help="results directory (Parquet parts)")
    r.add_argument("--scheduler", default=None, help="address of a running Dask scheduler (default: a LocalCluster)")
    r.add_argument("--workers", type=int, default=None, help="LocalCluster worker processes (default: one per core)")
    r.add_argument("--cases-per-task", type=_count, default=None, help="override the spec's cases_per_task")
    r.add_argument("--serial", action="store_true", help="no Dask: run the tasks one after the other in this process")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.set_defaults(func=_run)
    p = sub.add_parser("report", help="figures and tables of a campaign's results")
    p.add_argument("results")
    p.add_argument("--no-figures", action="store_true")
    p.set_defaults(func=_report)
    q = sub.add_parser("rerun", help="re-run one case alone (sim.run) with figures")
    q.add_argument("results")
    q.add_argument("--case", type=int, required=True, help="a case in the results")
    q.add_argument("--out", default=None, help="folder (default RESULTS/case-I)")
    q.set_defaults(func=_rerun)
    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError, RuntimeError) as exc:    # SpecError and ResultsError are ValueErrors
        msg = " ".join(str(exc).split()) or type(exc).__name__
        print(f"error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted; the same command resumes the run", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
