"""A Monte Carlo campaign: two designs on the same dispersed helicopters, with a report.

examples/campaigns/r50.toml disperses the R-50's airframe, actuator, sensors and command, and flies
each sampled helicopter with the paper's design and the tuned one. Case i has its own seed, so it
gives the same bits anywhere; the cases run in the compiled closed loop and land as Parquet parts
in a results folder, which the report summarises. Here: 40 cases in this process (serial, no Dask),
a few seconds; the shell does the same at scale:

    python -m aofc_rt.campaign run examples/campaigns/r50.toml --cases 10000 --out out/r50
    python -m aofc_rt.campaign report out/r50

Needs the extra aofc_rt[campaign] (pyarrow, dask[distributed], tqdm).

Run: python examples/05_campaign.py
"""
import pathlib
import sys
import tempfile

try:
    from aofc_rt import campaign
    from aofc_rt.campaign import cluster, report
except ImportError as exc:
    sys.exit(f"05_campaign.py needs aofc_rt[campaign] ({exc})")

SPEC = pathlib.Path(__file__).resolve().parent / "campaigns" / "r50.toml"
CASES = 40                  # 20 helicopters, each flown by both designs

spec = campaign.load(SPEC)  # every check of the spec before anything runs
print(f"spec {spec.name!r}: designs {[d.name for d in spec.designs]}, dispersed {', '.join(spec.dispersed)}")

with tempfile.TemporaryDirectory(prefix="aofc_example_") as tmp:
    out = pathlib.Path(tmp) / "r50"
    # in_process: the tasks one after the other here (a Dask LocalCluster without it);
    # stream: where the campaign's notes go (its progress bar is off).
    res = cluster.run(spec, CASES, out, cases_per_task=10, in_process=True, progress=False, stream=sys.stdout)
    print(f"ran {res['ran']} cases in {res['tasks']} tasks, {res['seconds']:.1f} s")
    # Run again: the cases are on disk, none runs twice (an interrupted campaign resumes this way).
    again = cluster.run(spec, CASES, out, cases_per_task=10, in_process=True, progress=False, stream=sys.stdout)
    print(f"resumed: {again['ran']} cases left to run")

    s = report.summarise(out)
    for name, e in s["designs"].items():
        fail = e["failures"]["any"]
        rms = e["metrics"]["rms_e_hedged_deg"]
        print(f"{name:6s}: {e['cases']} cases, states {e['states']}, any failure {fail['count']} "
              f"(95 % interval {100 * fail['low']:.1f} to {100 * fail['high']:.1f} %), "
              f"RMS tracking error median {rms['p50']:.3f} deg, max {rms['max']:.3f} deg")
        worst = e["worst"][0]
        # python -m aofc_rt.campaign rerun RESULTS --case I flies one case again, with figures.
        print(f"        worst: case {worst['case']} ({worst['state']}, residual "
              f"{worst['max_residual_p2p_deg']:.3f} deg p2p)")
    folder = report.write(out, figures=False)      # report.md (figures need matplotlib)
    table = (folder / "report.md").read_text(encoding="utf-8").split("\n\n")[2]
    print(table)
