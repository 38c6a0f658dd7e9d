#!/usr/bin/env python3
"""The mutation catalogue's runner: does the test suite kill each mutant?

Each file ``tests/mutants/catalogue/NAME.toml`` is one mutant (format: tests/mutants/README.md):
its ``kind`` ("law": the same change in the C++ core and in the NumPy reference; "cpp-only";
"python-only"), one line ``models`` saying which plausible bug it models, and its edits, each a
``file``, an ``old`` snippet that must occur exactly once and its ``new`` replacement.

For each mutant, in a scratch copy of the working tree (SCRATCH/w0/src: the files git lists, with
uncommitted changes, none of the ignored ones; re-synced at start, reused between mutants so that
builds are incremental): apply it, build the C++ tests and the Python modules in one CMake build
directory (SCRATCH/w0/build, AOFC_BUILD_TESTS=ON, AOFC_PYTHON_MODULE=ON), write the R-50 design and
airframe files with the mutated package, run ``ctest -LE slow`` (stop at the first failure), then
``pytest -m "not slow" -x -q`` against SCRATCH/w0/pkg/aofc_rt (the python sources as symlinks plus
the built _core, as the Makefile's san_pkg), revert. The first failure kills the mutant and says by
what; a mutant that does not compile is a build error, counted neither way. The mutants that touch
no C++ run first, on the pristine build; before any of them, the unmutated tree must pass
(the baseline, skipped with --no-baseline).

    tests/mutants/run.py --check              every entry applies (its old occurs once); no build
    tests/mutants/run.py --list               the catalogue
    tests/mutants/run.py [--only NAME ...]    run (all by default); report: build/mutants/report.json

Nothing in the repository is modified: the edits happen in the scratch copy.
"""
from __future__ import annotations

import argparse
import ast
import datetime
import json
import os
import queue
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
CATALOGUE = HERE / "catalogue"
KINDS = ("law", "cpp-only", "python-only")
FIELDS = {"name", "kind", "models", "origin", "edit"}
EDIT_FIELDS = {"file", "old", "new"}
CPP_DIRS = ("cpp/",)
PY_DIRS = ("python/",)
DEFAULT_SCRATCH = Path("/tmp/aofc_mutate")
DEFAULT_REPORT = REPO / "build" / "mutants" / "report.json"
PYTEST_ARGS = ["-x", "-q", "-p", "no:cacheprovider"]


class CatalogueError(Exception):
    pass


# ---- the catalogue ------------------------------------------------------------------------------
def load_catalogue(directory: Path = CATALOGUE) -> list[dict]:
    """Every mutant, in file-name order; CatalogueError listing every malformed entry."""
    mutants, errors = [], []
    for path in sorted(directory.glob("*.toml")):
        try:
            with open(path, "rb") as f:
                m = tomllib.load(f)
            check_entry(m, path)
        except (CatalogueError, tomllib.TOMLDecodeError) as exc:
            errors.append(f"{rel(path)}: {exc}")
            continue
        m["path"] = rel(path)
        mutants.append(m)
    names = [m["name"] for m in mutants]
    errors += [f"name {n!r} used twice" for n in sorted({n for n in names if names.count(n) > 1})]
    if not mutants and not errors:
        errors.append(f"{directory}: no *.toml mutants")
    if errors:
        raise CatalogueError("\n".join(errors))
    return mutants


def rel(path: Path) -> str:
    return str(path.relative_to(REPO)) if path.is_relative_to(REPO) else str(path)


def check_entry(m: dict, path: Path) -> None:
    """The entry's form: fields, kind, and which side of the code its files are on."""
    unknown = set(m) - FIELDS
    if unknown:
        raise CatalogueError(f"unknown fields {sorted(unknown)}")
    for key in ("name", "kind", "models"):
        if not isinstance(m.get(key), str) or not m[key].strip():
            raise CatalogueError(f"{key}: required, a non-empty string")
    if m["name"] != path.stem:
        raise CatalogueError(f"name {m['name']!r} must be the file's name {path.stem!r}")
    if not re.fullmatch(r"[A-Za-z0-9_]+", m["name"]):
        raise CatalogueError("name: letters, digits and _ only")
    if "\n" in m["models"].strip():
        raise CatalogueError("models: one line")
    if m["kind"] not in KINDS:
        raise CatalogueError(f"kind {m['kind']!r}: must be one of {', '.join(KINDS)}")
    edits = m.get("edit")
    if not isinstance(edits, list) or not edits:
        raise CatalogueError("needs at least one [[edit]]")
    for i, e in enumerate(edits):
        if not isinstance(e, dict) or set(e) != EDIT_FIELDS or not all(isinstance(e[k], str) for k in EDIT_FIELDS):
            raise CatalogueError(f"edit {i}: needs exactly file, old, new (strings)")
        if not e["old"]:
            raise CatalogueError(f"edit {i}: old is empty")
        if e["old"] == e["new"]:
            raise CatalogueError(f"edit {i}: new is old")
        if Path(e["file"]).is_absolute() or ".." in Path(e["file"]).parts:
            raise CatalogueError(f"edit {i}: file must be a path inside the repository")
    files = [e["file"] for e in edits]
    cpp = [f for f in files if f.startswith(CPP_DIRS)]
    py = [f for f in files if f.startswith(PY_DIRS)]
    other = [f for f in files if f not in cpp and f not in py]
    if other:
        raise CatalogueError(f"files outside {CPP_DIRS + PY_DIRS}: {other} (mutants change sources, not tests)")
    if m["kind"] == "law" and not (cpp and py):
        raise CatalogueError("kind law: needs edits in both the C++ core (cpp/) and the reference side (python/)")
    if m["kind"] == "cpp-only" and py:
        raise CatalogueError(f"kind cpp-only: edits python files {py}")
    if m["kind"] == "python-only" and cpp:
        raise CatalogueError(f"kind python-only: edits C++ files {cpp}")


def mutated(m: dict, read) -> dict[str, str]:
    """{file: mutated text} for mutant m, read(file) giving a file's current text. The edits of a
    file apply in order, each ``old`` occurring exactly once in the text the previous left."""
    out: dict[str, str] = {}
    for i, e in enumerate(m["edit"]):
        f = e["file"]
        if f not in out:
            out[f] = read(f)
        n = out[f].count(e["old"])
        if n != 1:
            raise CatalogueError(f"{m['name']}: edit {i}: old occurs {n} times in {f}, must occur once:\n"
                                 + indent(e["old"]))
        out[f] = out[f].replace(e["old"], e["new"], 1)
    return out


def indent(s: str) -> str:
    return "".join("    | " + line + "\n" for line in s.splitlines())


def check(mutants: list[dict]) -> list[str]:
    """Problems applying each mutant to the repository's working tree (mutated python must parse)."""
    problems = []
    for m in mutants:
        try:
            texts = mutated(m, lambda f: (REPO / f).read_text(encoding="utf-8"))
        except FileNotFoundError as exc:
            problems.append(f"{m['name']}: {exc.filename}: no such file")
            continue
        except CatalogueError as exc:
            problems.append(str(exc))
            continue
        for f, text in texts.items():
            if f.endswith(".py"):
                try:
                    ast.parse(text, filename=f)
                except SyntaxError as exc:
                    problems.append(f"{m['name']}: {f} no longer parses: {exc}")
    return problems


def run_order(mutants: list[dict]) -> list[dict]:
    """Mutants touching no C++ first: they need no rebuild. Then catalogue order."""
    return sorted(mutants, key=lambda m: 0 if m["kind"] == "python-only" else 1)


# ---- the scratch copy ---------------------------------------------------------------------------
def tracked_files() -> list[str]:
    """The working tree's files as git sees them: tracked and untracked, less the ignored ones."""
    out = subprocess.run(["git", "-C", str(REPO), "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                         check=True, capture_output=True).stdout.decode()
    return sorted({f for f in out.split("\0") if f and (REPO / f).is_file()})


def sync_tree(dst: Path) -> int:
    """Make dst a copy of the working tree. Only files whose content differs are written (with a
    new mtime, so ninja sees them); files no longer present are deleted. Returns how many were
    written."""
    files = tracked_files()
    wanted = set(files)
    written = 0
    for f in files:
        s, d = REPO / f, dst / f
        data = s.read_bytes()
        if d.is_symlink() or not d.is_file() or d.read_bytes() != data:
            d.parent.mkdir(parents=True, exist_ok=True)
            if d.is_symlink():
                d.unlink()
            d.write_bytes(data)
            written += 1
        shutil.copymode(s, d)
    if dst.exists():
        for d in sorted(dst.rglob("*"), reverse=True):
            rel = d.relative_to(dst).as_posix()
            if (d.is_file() or d.is_symlink()) and rel not in wanted:
                d.unlink()
            elif d.is_dir() and not d.is_symlink() and not any(d.iterdir()):
                d.rmdir()
    return written


def venv_python() -> Path:
    v = REPO / ".venv" / "bin" / "python"
    return v if v.exists() else Path(sys.executable)


class Timeout(Exception):
    pass


class Interrupted(Exception):
    pass


STOP = threading.Event()  # set on Ctrl-C: the running stages are ended and their results dropped


class Slot:
    """One scratch copy: SCRATCH/wN/{src, build, pkg, logs}."""

    def __init__(self, root: Path, index: int, python: Path, build_jobs: int, timeout: float,
                 pytest_m: str = "not slow"):
        self.dir = root / f"w{index}"
        self.src, self.build, self.pkg, self.logs = (self.dir / x for x in ("src", "build", "pkg", "logs"))
        self.python = python
        self.build_jobs = build_jobs
        self.timeout = timeout
        self.pytest_m = pytest_m
        self.ready = False
        self.proc: subprocess.Popen | None = None  # the stage running now, ended on Ctrl-C

    def env(self) -> dict:
        env = dict(os.environ)
        env["PATH"] = f"{self.python.parent}{os.pathsep}{env.get('PATH', '')}"
        env["PYTHONPATH"] = str(self.pkg)
        env["PYTHONDONTWRITEBYTECODE"] = "1"  # a stale .pyc (same size, same second) would hide a mutant
        env["AOFC_EXPECT_CORE"] = f"{self.build}/"  # test_poison checks that _core is this build's
        env["AOFC_MUTANT"] = "1"  # test_mutation_catalogue: the sources here are mutated, nothing to check
        for k in ("AOFC_POISON", "AOFC_POISON_PATH", "AOFC_EXPECT_ASAN", "PYTHONMALLOC", "LD_PRELOAD"):
            env.pop(k, None)
        return env

    def prepare(self, log) -> None:
        """Sync the source copy and configure the build directory once."""
        for d in (self.src, self.build, self.logs):
            d.mkdir(parents=True, exist_ok=True)
        n = sync_tree(self.src)
        log(f"synced {self.src}: {n} files written")
        if not (self.build / "build.ninja").exists():
            self.sh(["cmake", "-S", str(self.src), "-B", str(self.build), "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
                     "-DAOFC_BUILD_TESTS=ON", "-DAOFC_PYTHON_MODULE=ON", f"-DPython_EXECUTABLE={self.python}"],
                    self.dir, log, "configure")
        self.ready = True

    def sh(self, cmd, cwd, log, stage, timeout=None) -> subprocess.CompletedProcess:
        """Run cmd in its own process group, output to the log; Timeout after timeout seconds."""
        if STOP.is_set():
            raise Interrupted()
        log(f"$ {' '.join(str(c) for c in cmd)}  (in {cwd})")
        proc = subprocess.Popen([str(c) for c in cmd], cwd=cwd, env=self.env(), stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, start_new_session=True)
        self.proc = proc
        try:
            out, _ = proc.communicate(timeout=timeout or self.timeout)
        except subprocess.TimeoutExpired:
            kill_group(proc)
            out, _ = proc.communicate()
            log(out.decode(errors="replace"))
            raise Timeout(stage) from None
        except BaseException:
            kill_group(proc)
            raise
        finally:
            self.proc = None
        if STOP.is_set():
            raise Interrupted()
        text = out.decode(errors="replace")
        log(text)
        return subprocess.CompletedProcess(cmd, proc.returncode, text, "")

    def make_pkg(self) -> None:
        """pkg/aofc_rt: python/aofc_rt/* as symlinks plus the built _core, and studies/ likewise with the
        built _r50_loop and _linear_loop (the Makefile's san_pkg)."""
        shutil.rmtree(self.pkg, ignore_errors=True)
        for sub, modules in (("", ("_core",)), ("studies", ("_r50_loop", "_linear_loop"))):
            dst = self.pkg / "aofc_rt" / sub
            dst.mkdir(parents=True, exist_ok=True)
            for f in (self.src / "python" / "aofc_rt" / sub).iterdir():
                if f.name != "__pycache__" and not f.name.startswith(tuple(f"{m}." for m in modules)) and not (
                        sub == "" and f.name == "studies"):
                    (dst / f.name).symlink_to(f)
            for module in modules:
                built = list(self.build.glob(f"{module}.*.so"))
                if len(built) != 1:
                    raise RuntimeError(f"{self.build}: expected one {module}.*.so, found {built}")
                (dst / built[0].name).symlink_to(built[0])

    def suite(self, log, all_stages: bool = False) -> dict:
        """Build, design files, ctest -LE slow, pytest -x: {status, killed_by, detail, seconds}."""
        seconds: dict[str, float] = {}
        kills: list[tuple[str, str]] = []
        stage = "build"

        def timed(name, fn):
            t0 = time.monotonic()
            try:
                return fn()
            finally:
                seconds[name] = round(time.monotonic() - t0, 1)

        for cache in list(self.src.rglob("__pycache__")):
            shutil.rmtree(cache, ignore_errors=True)
        try:
            r = timed("build", lambda: self.sh(["cmake", "--build", str(self.build), "-j", str(self.build_jobs)],
                                               self.dir, log, "build"))
            if r.returncode != 0:
                return {"status": "build-error", "killed_by": None, "detail": first_error(r.stdout), "seconds": seconds}
            self.make_pkg()
            stage = "design-file"
            design, airframe = self.build / "r50_200hz.design", self.build / "r50_200hz.airframe"
            for f in (design, airframe):
                f.unlink(missing_ok=True)
            code = (f"from aofc_rt import r50; r50.paper_design().save_text({str(design)!r}); "
                    f"r50.save_airframe_text({str(airframe)!r})")
            r = timed("design", lambda: self.sh([self.python, "-c", code], "/", log, "design-file"))
            if r.returncode != 0:
                kills.append(("design-file", last_line(r.stdout)))
                if not all_stages:
                    return verdict(kills, seconds)
            stage = "ctest"
            failed_log = self.build / "Testing" / "Temporary" / "LastTestsFailed.log"
            failed_log.unlink(missing_ok=True)
            ctest = ["ctest", "-LE", "slow", "--output-on-failure", "--timeout", str(int(self.timeout))]
            if not all_stages:
                ctest.append("--stop-on-failure")
            r = timed("ctest", lambda: self.sh(ctest, self.build, log, "ctest"))
            if r.returncode != 0:
                names = []
                if failed_log.exists():
                    names = [ln.split(":", 1)[-1] for ln in failed_log.read_text().split() if ln]
                why = first_line(r.stdout, r"CHECK failed|Traceback|Error|error|FAIL|failed")
                for n in names or ["(ctest)"]:
                    kills.append((f"ctest:{n}", why))
                if not all_stages:
                    return verdict(kills, seconds)
            stage = "pytest"
            marks = ["-m", self.pytest_m] if self.pytest_m else []
            r = timed("pytest", lambda: self.sh([self.python, "-m", "pytest", *marks, *PYTEST_ARGS], self.src, log,
                                                "pytest"))
            if r.returncode != 0:
                m = re.search(r"^(?:FAILED|ERROR) (\S+)(?: - (.*))?$", r.stdout, re.M)
                why = (m.group(2) if m else None) or first_line(r.stdout, r"^E ") or last_line(r.stdout)
                by = f"pytest:{m.group(1)}" if m else f"pytest (exit {r.returncode})"
                kills.append((by, re.sub(r"^E\s+", "", why)))
        except Timeout as exc:
            kills.append((f"timeout:{exc.args[0]}", f"over {self.timeout:.0f} s"))
        except RuntimeError as exc:
            kills.append((stage, str(exc)))
        return verdict(kills, seconds)


def verdict(kills, seconds) -> dict:
    if not kills:
        return {"status": "survived", "killed_by": None, "detail": "", "seconds": seconds}
    return {"status": "killed", "killed_by": kills[0][0], "detail": kills[0][1][:300],
            "all_kills": [k for k, _ in kills], "seconds": seconds}


def first_error(text: str) -> str:
    for line in text.splitlines():
        if "error" in line.lower():
            return line.strip()[:300]
    return last_line(text)


def first_line(text: str, pattern: str) -> str:
    for line in text.splitlines():
        if re.search(pattern, line):
            return line.strip()[:300]
    return ""


def last_line(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return lines[-1][:300] if lines else ""


def kill_group(proc: subprocess.Popen) -> None:
    """End the process group this runner started for proc (its id only)."""
    for sig, wait in ((signal.SIGTERM, 10), (signal.SIGKILL, 10)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


# ---- running ------------------------------------------------------------------------------------
def run_mutant(slot: Slot, m: dict, all_stages: bool) -> dict:
    """Apply m in the slot's source copy, run the suite, revert (also on error or interrupt)."""
    logfile = slot.logs / f"{m['name']}.log"
    t0 = time.monotonic()
    with open(logfile, "w", encoding="utf-8") as lf:
        def log(s):
            lf.write(s.rstrip("\n") + "\n")
            lf.flush()
        log(f"mutant {m['name']} ({m['kind']}): {m['models']}")
        originals: dict[str, str] = {}
        try:
            texts = mutated(m, lambda f: (slot.src / f).read_text(encoding="utf-8"))
            for f, text in texts.items():
                originals[f] = (slot.src / f).read_text(encoding="utf-8")
                (slot.src / f).write_text(text, encoding="utf-8")
                log(f"applied to {f}")
            result = slot.suite(log, all_stages)
        finally:
            for f, text in originals.items():
                (slot.src / f).write_text(text, encoding="utf-8")
            if originals:
                log(f"reverted {', '.join(originals)}")
    result["seconds"]["total"] = round(time.monotonic() - t0, 1)
    result["log"] = str(logfile)
    return result


def git_head() -> tuple[str, bool]:
    head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    dirty = bool(subprocess.run(["git", "-C", str(REPO), "status", "--porcelain"], capture_output=True,
                                text=True).stdout.strip())
    return head, dirty


def summarise(results: list[dict]) -> dict:
    killed = sum(r["status"] == "killed" for r in results)
    survived = sum(r["status"] == "survived" for r in results)
    errors = sum(r["status"] == "build-error" for r in results)
    return {"killed": killed, "survived": survived, "build_error": errors, "run": len(results),
            "score": round(killed / (killed + survived), 4) if killed + survived else None}


def write_report(path: Path, report: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(report, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    tmp.replace(path)


def run(mutants: list[dict], args) -> int:
    python = Path(args.python) if args.python else venv_python()
    jobs = max(1, args.jobs)
    build_jobs = args.build_jobs or max(1, (os.cpu_count() or 1) // jobs)
    slots = [Slot(args.scratch, i, python, build_jobs, args.timeout, args.pytest_m) for i in range(jobs)]
    head, dirty = git_head()
    report: dict = {"started": now(), "finished": None, "repo": str(REPO), "head": head, "dirty": dirty,
                    "scratch": str(args.scratch), "python": str(python), "jobs": jobs, "build_jobs": build_jobs,
                    "pytest_m": args.pytest_m,
                    "baseline": None, "summary": None, "survivors": [], "build_errors": [], "mutants": []}
    lock = threading.Lock()

    def say(s):
        with lock:
            print(s, flush=True)

    print(f"{len(mutants)} mutants, {jobs} slot(s) under {args.scratch}, build -j{build_jobs}; "
          f"report {args.report}", flush=True)
    t_all = time.monotonic()
    slot0 = slots[0]
    args.scratch.mkdir(parents=True, exist_ok=True)
    with open(args.scratch / f"prepare_{slot0.dir.name}.log", "a", encoding="utf-8") as plog:
        slot0.prepare(lambda s: plog.write(s + "\n"))
    if not args.no_baseline:
        say("baseline (unmutated) ...")
        base = run_mutant(slot0, {"name": "_baseline", "kind": "-", "models": "no mutation", "edit": []},
                          args.all_stages)
        report["baseline"] = base
        write_report(args.report, report)
        say(f"baseline: {base['status']} in {base['seconds']['total']} s {stage_times(base)}")
        if base["status"] != "survived":
            say(f"baseline fails ({base['status']}: {base['killed_by'] or ''} {base['detail']}); see {base['log']}. "
                "Fix the tree first (or --no-baseline).")
            report["finished"] = now()
            write_report(args.report, report)
            return 2

    todo: queue.Queue = queue.Queue()
    order = run_order(mutants)
    for i, m in enumerate(order):
        todo.put((i, m))
    results: dict[int, dict] = {}
    failures: list[BaseException] = []

    def worker(slot: Slot):
        try:
            if not slot.ready:
                with open(slot.dir.parent / f"prepare_{slot.dir.name}.log", "a", encoding="utf-8") as plog:
                    slot.prepare(lambda s: plog.write(s + "\n"))
            while not failures:
                try:
                    i, m = todo.get_nowait()
                except queue.Empty:
                    return
                try:
                    r = run_mutant(slot, m, args.all_stages)
                except Interrupted:
                    return
                entry = {"name": m["name"], "kind": m["kind"], "origin": m.get("origin", ""), "models": m["models"],
                         "files": sorted({e["file"] for e in m["edit"]}), **r}
                with lock:
                    results[i] = entry
                    done = len(results)
                    report["mutants"] = [results[k] for k in sorted(results)]
                    report["summary"] = summarise(report["mutants"])
                    write_report(args.report, report)
                by = f" by {r['killed_by']}" if r["killed_by"] else ""
                say(f"[{done}/{len(order)}] {m['name']} ({m['kind']}): {r['status']}{by} "
                    f"in {r['seconds']['total']} s {stage_times(r)}")
        except BaseException as exc:  # noqa: BLE001 - reported below, the other workers stop
            failures.append(exc)

    threads = [threading.Thread(target=worker, args=(s,), daemon=True) for s in slots]
    for t in threads:
        t.start()
    try:
        for t in threads:
            while t.is_alive():
                t.join(0.5)
    except KeyboardInterrupt:
        failures.append(KeyboardInterrupt())
        STOP.set()
        say("interrupted: ending the running stages; the scratch copies are reverted ...")
        for s in slots:
            if s.proc is not None:
                kill_group(s.proc)
        for t in threads:
            t.join()
    out = [results[k] for k in sorted(results)]
    report["mutants"] = out
    report["summary"] = summarise(out)
    report["survivors"] = [r["name"] for r in out if r["status"] == "survived"]
    report["build_errors"] = [r["name"] for r in out if r["status"] == "build-error"]
    report["finished"] = now()
    report["seconds"] = round(time.monotonic() - t_all, 1)
    write_report(args.report, report)

    s = report["summary"]
    print()
    score = f"{100 * s['score']:.1f} %" if s["score"] is not None else "n/a"
    print(f"mutation score: {s['killed']} killed / {s['killed'] + s['survived']} = {score}"
          f" ({s['build_error']} build errors, not counted; {len(mutants) - len(out)} not run)"
          f" in {report['seconds']:.0f} s")
    for r in out:
        if r["status"] == "survived":
            print(f"  survived: {r['name']} ({r['kind']}): {r['models']}")
    for r in out:
        if r["status"] == "build-error":
            print(f"  build error: {r['name']}: {r['detail']}")
    print(f"report: {args.report}")
    for exc in failures:
        if not isinstance(exc, KeyboardInterrupt):
            raise exc
    return 130 if failures else 0


def stage_times(r: dict) -> str:
    return "(" + ", ".join(f"{k} {v}" for k, v in r["seconds"].items() if k != "total") + ")"


def now() -> str:
    return datetime.datetime.now().astimezone().isoformat(timespec="seconds")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="check that every entry applies (no build) and exit")
    ap.add_argument("--list", action="store_true", help="list the catalogue and exit")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="run only these mutants")
    ap.add_argument("--jobs", type=int, default=1, help="mutants run at once, each in its own scratch copy (default 1)")
    ap.add_argument("--build-jobs", type=int, default=0, help="ninja -j per copy (default: cores / jobs)")
    ap.add_argument("--scratch", type=Path, default=DEFAULT_SCRATCH,
                    help=f"scratch directory (default {DEFAULT_SCRATCH})")
    ap.add_argument("--report", type=Path, default=DEFAULT_REPORT,
                    help="JSON report (default build/mutants/report.json)")
    ap.add_argument("--python", help="the interpreter with the test dependencies (default .venv/bin/python)")
    ap.add_argument("--timeout", type=float, default=1200, help="seconds per stage (build, ctest, pytest) before a "
                    "mutant counts as killed by timeout (default 1200)")
    ap.add_argument("--pytest-m", default="not slow", metavar="EXPR",
                    help='pytest -m EXPR (default "not slow"; "" runs every test, e.g. to retry the survivors)')
    ap.add_argument("--no-baseline", action="store_true", help="skip the unmutated run")
    ap.add_argument("--all-stages", action="store_true",
                    help="after a kill, run the remaining stages too (records every stage that kills)")
    args = ap.parse_args(argv)
    try:
        mutants = load_catalogue()
    except CatalogueError as exc:
        print(f"catalogue: {exc}", file=sys.stderr)
        return 1
    if args.only:
        by_name = {m["name"]: m for m in mutants}
        unknown = [n for n in args.only if n not in by_name]
        if unknown:
            print(f"--only: no such mutant: {', '.join(unknown)} (see --list)", file=sys.stderr)
            return 1
        mutants = [by_name[n] for n in dict.fromkeys(args.only)]
    if args.list:
        for m in mutants:
            files = ", ".join(sorted({e["file"] for e in m["edit"]}))
            origin = " [study]" if m.get("origin") == "study" else ""
            print(f"{m['name']:40} {m['kind']:12} {files}\n{'':53}{m['models']}{origin}")
        kinds = {k: sum(m["kind"] == k for m in mutants) for k in KINDS}
        print(f"{len(mutants)} mutants: " + ", ".join(f"{v} {k}" for k, v in kinds.items()))
        return 0
    problems = check(mutants)
    if problems:
        print("catalogue: entries that do not apply:\n" + "\n".join(problems), file=sys.stderr)
        return 1
    if args.check:
        kinds = {k: sum(m["kind"] == k for m in mutants) for k in KINDS}
        print(f"ok: {len(mutants)} mutants apply ({', '.join(f'{v} {k}' for k, v in kinds.items())}); "
              "each old occurs exactly once")
        return 0
    try:
        return run(mutants, args)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
