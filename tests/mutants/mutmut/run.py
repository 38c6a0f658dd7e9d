#!/usr/bin/env python3
"""mutmut 3 over the Python-only numerical code, in a scratch copy of the repository.

    tests/mutants/mutmut/run.py                     # everything in scope (see setup.cfg, SCOPE)
    tests/mutants/mutmut/run.py --only 'aofc_rt.sim.*'   # mutmut name globs
    tests/mutants/mutmut/run.py --resume NAME ...   # rerun some mutants (whole fast suite), keep the rest
    tests/mutants/mutmut/run.py --resume --only GLOB ...   # run what GLOB has not run yet, keep the rest
    tests/mutants/mutmut/run.py --results           # print the last run's figures again

Two passes: the first with AOFC_MUTMUT_QUICK=1 (aofc_mutmut_plugin.py leaves out the C++-versus-
reference files), the second reruns the first's survivors with the whole fast suite.

The scratch copy (default /tmp/aofc_mutmut/src) holds the tracked files at HEAD or --rev (--worktree: as in
the working tree) and this folder's files and the gap tests (GAP_TESTS) from the working tree,
with python/aofc_rt copied to src/aofc_rt plus a _core built from that copy (/tmp/aofc_mutmut/build),
and setup.cfg from this folder; mutmut writes only there (mutants/). The figures and every mutant's
status go to build/mutmut/results.json in the repository.
"""
from __future__ import annotations

import argparse
import collections
import fnmatch
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
# The tests written for the survivors (triage.md), copied with this folder into the scratch tree.
GAP_TESTS = ("test_design_defaults.py", "test_r50_plant.py", "test_sim_refusals.py")
VENV_PY = ROOT / ".venv" / "bin" / "python"

# The functions mutated, as mutmut name globs. design.random_design is left out: it draws random
# valid designs for the tests and the fuzzer (a test-input generator, not the design); its
# mutants change which designs are drawn, which no assertion on a design can tell.
SCOPE = (
    "aofc_rt.design.xǁDesignǁ*", "aofc_rt.design.x_param_shapes__*", "aofc_rt.design.x__*",
    "aofc_rt.design.x_zoh__*", "aofc_rt.design.x_companion__*", "aofc_rt.design.x_make__*",
    "aofc_rt.sim.*", "aofc_rt.r50.*", "aofc_rt.studies.r50.cases.*",
)
STATUS = {1: "killed", 3: "killed", 0: "survived", 5: "no tests", 33: "no tests", 34: "skipped",
          35: "suspicious", 36: "timeout", 24: "timeout", -24: "timeout", 152: "timeout",
          255: "timeout", 37: "type check", None: "not checked", -11: "segfault", -9: "segfault"}


def sync(scratch: Path, keep_mutants: bool, worktree: bool, rev: str | None) -> str:
    """The sources into scratch (mutants/ kept with keep_mutants): the tracked files at HEAD (with
    worktree: as they are in the working tree), plus this folder and the gap tests (GAP_TESTS)
    from the working tree; python/aofc_rt also as src/aofc_rt, with a _core built from them."""
    if scratch.exists():
        for p in scratch.iterdir():
            if not (keep_mutants and p.name == "mutants"):
                shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
    scratch.mkdir(parents=True, exist_ok=True)
    stamp = scratch / "mutants" / "aofc_rev"
    if rev is None and keep_mutants and stamp.exists() and not worktree:
        rev = stamp.read_text().strip()  # a resumed run stays on its commit
    rev = subprocess.run(["git", "rev-parse", rev or "HEAD"], cwd=ROOT, check=True, capture_output=True,
                         text=True).stdout.strip()
    archive_rev = rev
    rev += "+worktree" if worktree else ""
    if keep_mutants:
        # mutmut copies a file into mutants/src only if it is not there: drop the unmutated copies
        # (a new commit's reference.py, _core); it regenerates a mutated file whose source is newer.
        mutated = set(config_list("only_mutate"))
        for p in list((scratch / "mutants" / "src").rglob("*")):
            rel = str(p.relative_to(scratch / "mutants"))
            if p.is_file() and p.suffix not in (".meta", ".spans") and rel not in mutated:
                p.unlink()
        for d in ("tests", "python"):  # also_copy: recopied whole, so that no removed file lingers
            shutil.rmtree(scratch / "mutants" / d, ignore_errors=True)
    if worktree:
        listed = subprocess.run(["git", "ls-files", "-z", "--cached"], cwd=ROOT, check=True,
                                capture_output=True).stdout.decode().split("\0")
    else:
        archive = subprocess.run(["git", "archive", "--format=tar", archive_rev], cwd=ROOT, check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-xf", "-", "-C", str(scratch)], input=archive, check=True)
        listed = []
    own = [p.relative_to(ROOT) for p in (*HERE.rglob("*"), *(ROOT / "tests" / "python" / f for f in GAP_TESTS))
           if p.is_file() and "__pycache__" not in p.parts]
    for rel in [*filter(None, listed), *map(str, own)]:
        src = ROOT / rel
        if src.is_file():
            dst = scratch / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)
    # mutmut names modules by path less src/: the package goes to src/aofc_rt, with _core.
    shutil.copytree(scratch / "python" / "aofc_rt", scratch / "src" / "aofc_rt")
    shutil.copy2(build_core(scratch, rev), scratch / "src" / "aofc_rt")
    shutil.copy2(HERE / "setup.cfg", scratch / "setup.cfg")
    # mutants/src exists before any import (so that none caches it as missing); the plugin in mutants/.
    (scratch / "mutants" / "src").mkdir(parents=True, exist_ok=True)
    shutil.copy2(HERE / "aofc_mutmut_plugin.py", scratch / "mutants")
    stamp.write_text(rev)
    return rev


def config_list(key: str) -> list[str]:
    import configparser
    cp = configparser.ConfigParser()
    cp.read(HERE / "setup.cfg")
    return [x for x in cp.get("mutmut", key).split("\n") if x]


def build_core(scratch: Path, rev: str) -> Path:
    """_core from the scratch copy's C++ (a build directory next to it, reused for one commit: the
    archive's files carry the commit's time, which ninja would not see as newer)."""
    build = scratch.parent / "build"
    stamp = build / "aofc_rev"
    if build.exists() and (rev.endswith("+worktree") or not stamp.exists() or stamp.read_text() != rev):
        shutil.rmtree(build)
    if not (build / "build.ninja").exists():
        pybind11_dir = subprocess.run([str(VENV_PY), "-m", "pybind11", "--cmakedir"], check=True,
                                      capture_output=True, text=True).stdout.strip()
        subprocess.run(["cmake", "-S", str(scratch), "-B", str(build), "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
                        "-DAOFC_PYTHON_MODULE=ON", f"-DPython_EXECUTABLE={VENV_PY}", f"-Dpybind11_DIR={pybind11_dir}"],
                       check=True, stdout=subprocess.DEVNULL, env=tool_env())
    subprocess.run(["nice", "-n", "10", "cmake", "--build", str(build), "--target", "_core"], check=True,
                   stdout=subprocess.DEVNULL, env=tool_env())
    stamp.write_text(rev)
    (core,) = build.glob("_core.*.so")
    return core


def tool_env() -> dict:
    env = dict(os.environ)
    env["PATH"] = f"{VENV_PY.parent}:{env.get('PATH', '')}"
    return env


def env_for(scratch: Path, quick: bool = False) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = f"{scratch / 'mutants' / 'src'}:{scratch / 'mutants'}"
    env["AOFC_MUTMUT_QUICK"] = "1" if quick else "0"
    env.pop("MUTANT_UNDER_TEST", None)
    return env


def check_import(scratch: Path) -> str:
    """aofc_rt as the tests import it: from mutants/src, with trampolines in design."""
    code = ("import aofc_rt, aofc_rt.design as d, inspect; "
            "print(aofc_rt.__file__, aofc_rt._core.__file__, 'mutmut' in inspect.getsource(d))")
    out = subprocess.run([str(VENV_PY), "-c", code], cwd=scratch / "mutants", env=env_for(scratch),
                         check=True, capture_output=True, text=True).stdout.strip()
    pkg, core, tramp = out.split()
    want = str(scratch / "mutants" / "src" / "aofc_rt")
    if not (pkg.startswith(want) and core.startswith(want) and tramp == "True"):
        sys.exit(f"mutmut: the tests would not import the mutated package: {out}")
    return pkg


def results(scratch: Path) -> dict:
    by_file, mutants = {}, {}
    for meta in sorted((scratch / "mutants" / "src").rglob("*.py.meta")):
        codes = json.loads(meta.read_text())["exit_code_by_key"]
        rel = str(meta.relative_to(scratch / "mutants"))[: -len(".meta")]
        counts = collections.Counter(STATUS.get(c, "suspicious") for c in codes.values())
        by_file[rel] = dict(counts)
        for name, c in codes.items():
            mutants[name] = STATUS.get(c, "suspicious")
    total = collections.Counter(mutants.values())
    run = {k: v for k, v in total.items() if k != "not checked"}
    killed = run.get("killed", 0) + run.get("timeout", 0)
    tried = sum(run.values()) - run.get("no tests", 0) - run.get("skipped", 0)
    return {"generated": len(mutants), "counts": dict(total), "by_file": by_file,
            "score": f"{killed}/{tried}" + (f" = {100 * killed / tried:.1f} %" if tried else ""),
            "survivors": sorted(n for n, s in mutants.items() if s in ("survived", "suspicious", "no tests")),
            "mutants": mutants}


def widen_stats(scratch: Path) -> None:
    """mutmut ties a function to the tests during which it ran; a module fixture runs during its
    first test only, so the module's other tests (test_design's, on one paper design) would never
    run against that function's mutants. Each function gets every test of each file it reaches."""
    path = scratch / "mutants" / "mutmut-stats.json"
    stats = json.loads(path.read_text())
    by_file = collections.defaultdict(set)
    for test in stats["duration_by_test"]:
        by_file[test.split("::")[0]].add(test)
    for fn, tests in stats["tests_by_mangled_function_name"].items():
        files = {t.split("::")[0] for t in tests}
        stats["tests_by_mangled_function_name"][fn] = sorted(set(tests).union(*(by_file[f] for f in files)))
    path.write_text(json.dumps(stats, indent=4))


def mutmut_run(scratch: Path, names: list[str], jobs: int, quick: bool) -> int:
    cmd = ["nice", "-n", "10", str(VENV_PY), "-m", "mutmut", "run", "--max-children", str(jobs), *names]
    print(f"mutmut: {'quick pass' if quick else 'full fast suite'}, {len(names)} names or globs "
          f"(in {scratch})", flush=True)
    return subprocess.run(cmd, cwd=scratch, env=env_for(scratch, quick)).returncode


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*", help="with --resume: mutmut names or globs to rerun")
    ap.add_argument("--scratch", type=Path, default=Path("/tmp/aofc_mutmut/src"))
    ap.add_argument("--only", nargs="+", help="mutmut name globs instead of SCOPE")
    ap.add_argument("--resume", action="store_true", help="keep mutants/ and its results; rerun NAMES")
    ap.add_argument("--worktree", action="store_true", help="the working tree's tracked files, not HEAD's")
    ap.add_argument("--rev", help="the commit to archive (default HEAD; with --resume, the run's own)")
    ap.add_argument("--no-quick", action="store_true", help="one pass with the whole fast suite")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--results", action="store_true", help="only print the last run's figures")
    args = ap.parse_args()
    scratch = args.scratch.resolve()
    out_dir = ROOT / "build" / "mutmut"
    rc, elapsed = 0, None
    if not args.results:
        if args.resume and not (args.names or args.only):
            ap.error("--resume needs the NAMES to rerun or --only GLOBS")
        t0 = time.monotonic()
        rev = sync(scratch, keep_mutants=args.resume, worktree=args.worktree, rev=args.rev)
        print(f"mutmut: sources at {rev}", flush=True)
        scope = args.only or list(SCOPE)
        names = args.names or scope
        if args.resume and not args.names:  # --resume --only: the mutants of scope not yet run
            names = [n for n, s in results(scratch)["mutants"].items()
                     if s == "not checked" and any(fnmatch.fnmatch(n, g) for g in scope)]
        quick = not (args.no_quick or args.names)  # NAMES: a rerun with the whole fast suite
        if not (scratch / "mutants" / "mutmut-stats.json").exists():  # stats, with one cheap mutant
            rc = mutmut_run(scratch, ["aofc_rt.design.x_param_shapes__mutmut_1"], args.jobs, quick)
        widen_stats(scratch)
        rc = mutmut_run(scratch, names, args.jobs, quick) if names else 0
        if quick and rc == 0:
            # Second pass: every survivor of the quick pass against the whole fast suite.
            again = [n for n, s in results(scratch)["mutants"].items()
                     if s in ("survived", "no tests", "suspicious") and any(fnmatch.fnmatch(n, g) for g in scope)]
            if again:
                rc = mutmut_run(scratch, again, args.jobs, quick=False)
        elapsed = round(time.monotonic() - t0)
        print("mutmut: the tests import", check_import(scratch))
        if rc != 0:
            print(f"mutmut: exit status {rc}", file=sys.stderr)
    res = results(scratch)
    if elapsed is not None:
        res["run_seconds"], res["rev"] = elapsed, rev
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "results.json").write_text(json.dumps(res, indent=1, ensure_ascii=False) + "\n")
    print(f"mutmut: {res['generated']} mutants generated; {json.dumps(res['counts'])}; score (killed + "
          f"timeout) / tried: {res['score']}" + (f"; {elapsed} s" if elapsed is not None else ""))
    for f, c in res["by_file"].items():
        print(f"  {f}: {json.dumps(c)}")
    print(f"mutmut: {len(res['survivors'])} survivors (mutmut show NAME in {scratch}); "
          f"all results in {out_dir / 'results.json'}")
    return rc


if __name__ == "__main__":
    sys.exit(main())
