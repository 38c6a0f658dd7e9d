"""pytest plugin for mutmut's per-mutant runs (run.py loads it with -p; idle in any other run).

- The test files run in ORDER (the cheapest, with their module fixtures, and the most direct tests
  of the design first; files not listed, e.g. the gap tests (run.py's GAP_TESTS), before them), each
  file's tests in their own order, so that a killed mutant stops (-x) early and each module fixture
  is built once.
- AOFC_MUTMUT_QUICK=1 (run.py's first pass): the files in QUICK_SKIP are left out. They compare
  the C++ core with the reference on one design (or harden the core; test_campaign.py: the compiled
  closed loop with sim.run), so a mutant of the design or of the harness reaches both sides alike
  (test_jsbsim.py: JSBSim's aircraft, slow to load, on the harness that test_sim_plant.py covers);
  run.py's second pass reruns every survivor of the first with the whole selection, so the final
  verdicts are those of the full fast suite.
- Every run of mutmut's (the clean run, the stats, each mutant): the files in NEVER are left out.
  They compile the generated C API and FMUs against the core headers of an installed package,
  which the scratch copy's src/aofc_rt does not hold; they test the generated code, not the
  design or the harness. So are the campaign tests that start Dask clusters (CLUSTER): they test
  the scheduling (bits across workers, a killed worker, resuming), which no mutant here changes,
  and a mutant that breaks a case makes them wait on retried tasks until mutmut's time limit
  (test_campaign.py's other tests, the compiled loop against sim.run bit for bit, stay).
"""
from __future__ import annotations

import os

QUICK_SKIP = ("test_bit_exact.py", "test_checkpoints.py", "test_conversion.py", "test_threads.py",
              "test_design_validation.py", "test_fault_tolerance.py", "test_plot_optional.py",
              "test_poison.py", "test_campaign.py", "test_jsbsim.py")

NEVER = ("test_export.py", "test_fmu.py")
CLUSTER = ("test_campaign.py::test_serial_and_cluster_with_1_and_2_workers_bit_identical",
           "test_campaign.py::test_resume_writes_no_duplicate", "test_campaign.py::test_killed_worker_loses_no_case")

ORDER = ("test_design.py", "test_guards.py", "test_paper_blocks.py", "test_api.py", "test_typing.py",
         "test_r50.py", "test_paper_claims.py", "test_sim_plant.py", "test_fault_tolerance.py", "test_checkpoints.py",
         "test_conversion.py", "test_threads.py", "test_design_validation.py",
         "test_bit_exact.py", "test_plot_optional.py", "test_poison.py", "test_campaign.py", "test_jsbsim.py")


def _mutant_run() -> bool:
    return "__mutmut_" in os.environ.get("MUTANT_UNDER_TEST", "")


def pytest_collection_modifyitems(config, items):
    def left_out(i) -> bool:
        return i.path.name in NEVER or f"{i.path.name}::{i.name}" in CLUSTER
    never = [i for i in items if left_out(i)]
    if never:
        config.hook.pytest_deselected(items=never)
        items[:] = [i for i in items if not left_out(i)]
    if not _mutant_run():
        return
    if os.environ.get("AOFC_MUTMUT_QUICK") == "1":
        keep = [i for i in items if i.path.name not in QUICK_SKIP]
        if len(keep) != len(items):
            config.hook.pytest_deselected(items=[i for i in items if i.path.name in QUICK_SKIP])
            items[:] = keep
    rank = {name: k for k, name in enumerate(ORDER)}
    pos = {id(item): k for k, item in enumerate(items)}
    items.sort(key=lambda i: (rank.get(i.path.name, -1), pos[id(i)]))
