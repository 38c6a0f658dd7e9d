"""aofc_rt.campaign results on disk: the lock on --out, leftovers, damaged parts, refusals before
anything runs, rerun of a case never run, one-line CLI errors, the report's order of worst cases.
Runs go through cluster.run's in-process path (no Dask)."""
import itertools
import os
import socket
import subprocess
import sys
import textwrap

import numpy as np
import pytest

pytest.importorskip("pyarrow")

from conftest import bits  # noqa: E402

from aofc_rt import campaign  # noqa: E402
from aofc_rt.campaign import cluster, engine, report, results  # noqa: E402

SPEC = """
[campaign]
name = "results"
seed = 3
duration = 4.0
cases_per_task = 3

[[designs]]
name = "paper"

[plant.Md]
dist = "normal"
rel_std = 0.2

[sensors.q_noise]
dist = "fixed"
value = 0.002
"""
N = 8


@pytest.fixture(scope="module")
def spec():
    return campaign.loads(SPEC, "r.toml")


@pytest.fixture(scope="module")
def serial(spec):
    return engine.run_cases(spec, [spec.case(i) for i in range(N)])


def _run(spec, out, n=N, **kw):
    return cluster.run(spec, n, out, in_process=True, progress=False, **kw)


def _same(rows, table):
    assert table.column("case").to_pylist() == [r["case"] for r in rows]
    for name in table.column_names:
        got, want = table.column(name).to_pylist(), [r[name] for r in rows]
        if isinstance(want[0], float):
            assert np.array_equal(bits(np.array(got)), bits(np.array(want))), name
        else:
            assert got == want, name


def _holder(code: str) -> subprocess.Popen:
    """A process that runs ``code`` then waits for its stdin to close; returns once it says ready."""
    p = subprocess.Popen([sys.executable, "-c", textwrap.dedent(code) + "\nprint('ready', flush=True)\n"
                          "import sys\nsys.stdin.read()\n"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    return p


def _release(p: subprocess.Popen, kill: bool = False) -> None:
    if kill:
        p.kill()
    p.stdin.close()
    p.wait(timeout=60)
    p.stdout.close()


# ---- the lock --------------------------------------------------------------------------------

def test_a_second_run_on_one_out_is_refused_naming_the_holder(spec, serial, tmp_path):
    """While a run holds --out, another is refused with the holder's pid and host, and changes
    nothing there; once it ends, the next run runs every case once."""
    out = tmp_path / "o"
    holder = _holder(f"from aofc_rt.campaign import results\nlock = results.lock({str(out)!r})\nlock.__enter__()")
    try:
        with pytest.raises(results.Busy, match=rf"in use by another run \(pid {holder.pid} on host "
                                               rf"{socket.gethostname()}, since .*lock {out}/\.lock\)"):
            _run(spec, out)
        assert not (out / "spec.toml").exists() and not (out / "parts").exists()
        (tmp_path / "r.toml").write_text(SPEC)
        p = subprocess.run([sys.executable, "-m", "aofc_rt.campaign", "run", str(tmp_path / "r.toml"), "--cases",
                            str(N), "--out", str(out), "--serial", "--no-progress"], capture_output=True, text=True)
        assert p.returncode == 2
        assert p.stderr.count("\n") == 1 and "Traceback" not in p.stderr
        assert f"in use by another run (pid {holder.pid} on host" in p.stderr
    finally:
        _release(holder)
    assert _run(spec, out)["ran"] == N
    _same(serial, results.read(out))
    assert _run(spec, out)["ran"] == 0


def test_a_lock_dies_with_its_holder(spec, tmp_path):
    """A killed run leaves no lock behind (the kernel drops a flock with its holder)."""
    out = tmp_path / "o"
    holder = _holder(f"from aofc_rt.campaign import results\nheld = results.lock({str(out)!r})\nheld.__enter__()")
    _release(holder, kill=True)
    assert _run(spec, out, n=3)["ran"] == 3


def test_start_deletes_only_its_own_leftovers(spec, serial, tmp_path):
    """A start deletes the temporary parts a stopped run left, once it holds the lock; a part
    another process is writing, and files of the user's under a similar name, stay."""
    out = tmp_path / "o"
    parts = out / "parts"
    parts.mkdir(parents=True)
    mine = [parts / n for n in (".tmp-notes.txt", ".tmp-000000000-000000003.parquet", ".tmp-data", "tmp-000000000-"
                                "000000003-1.parquet")]
    for p in mine:
        p.write_text("the user's")
    left = parts / ".tmp-000000003-000000006-1.parquet"
    left.write_bytes(b"half a part")
    live = parts / ".tmp-000000000-000000003-2.parquet"
    writer = _holder(f"import fcntl\nf = open({str(live)!r}, 'wb')\nfcntl.flock(f, fcntl.LOCK_EX)\nf.write(b'PAR1')\n"
                     "f.flush()")
    try:
        locker = _holder(f"from aofc_rt.campaign import results\nheld = results.lock({str(out)!r})\nheld.__enter__()")
        try:
            with pytest.raises(results.Busy):
                _run(spec, out)
            assert left.exists()                       # nothing deleted without the lock
        finally:
            _release(locker)
        _run(spec, out)
        assert not left.exists()
        assert live.read_bytes() == b"PAR1"
        assert all(p.read_text() == "the user's" for p in mine)
    finally:
        _release(writer)
    _same(serial, results.read(out))


def test_write_part_holds_a_lock_on_its_temporary_file(spec, serial, tmp_path, monkeypatch):
    """While write_part writes, clean() (another run's start) sees the temporary file as live."""
    out = tmp_path / "o"
    results.prepare(out, spec)
    seen = {}
    real = results.pq.write_table

    def spy(table, where, **kw):
        seen["clean"] = results.clean(out)
        seen["tmp"] = sorted(p.name for p in (out / "parts").glob(".tmp-*"))
        return real(table, where, **kw)
    monkeypatch.setattr(results.pq, "write_table", spy)
    results.write_part(out, 0, 3, serial[:3])
    assert seen["clean"] == [] and seen["tmp"] == [f".tmp-000000000-000000003-{os.getpid()}.parquet"]
    assert results.done(out) == [(0, 3)] and not list((out / "parts").glob(".tmp-*"))


# ---- damaged parts ------------------------------------------------------------------------------

def _damage(path, how, serial, spare):
    data = path.read_bytes()
    if how == "truncated":
        path.write_bytes(data[:len(data) // 2])
    elif how == "empty":
        path.write_bytes(b"")
    elif how == "footer":
        path.write_bytes(data[:-3])
    elif how == "gap":                       # cases 3 and 5 of 3 to 5: the right first and last case
        results.pq.write_table(results._table([serial[3], serial[5]]), path)
    else:                                    # a whole Parquet file: one row short, or of other cases
        (spare / "parts").mkdir(parents=True)
        a, b = (3, 5) if how == "short" else (0, 3)
        path.write_bytes(results.write_part(spare, a, b, serial[a:b]).read_bytes())


@pytest.mark.parametrize("how", ["truncated", "empty", "footer", "short", "gap", "other cases"])
def test_a_damaged_part_is_set_aside_and_its_cases_run_again(spec, serial, tmp_path, how):
    out = tmp_path / "o"
    _run(spec, out)
    part = out / "parts" / "cases-000000003-000000006.parquet"
    _damage(part, how, serial, tmp_path / "spare")
    assert results.done(out) == [(0, 3), (6, 8)]
    assert [b[:2] for b in results.scan(out)[1]] == [(3, 6)]
    with pytest.raises(results.ResultsError, match=r"parts/cases-000000003-000000006\.parquet: damaged \(.*\); run "
                                                   r"the campaign again"):
        results.read(out)
    assert campaign.main(["report", str(out), "--no-figures"]) == 2
    log = _Stream()
    res = _run(spec, out, stream=log)
    assert res["ran"] == 3
    assert "parts/cases-000000003-000000006.parquet is damaged" in log.text
    assert "set aside as .damaged-cases-000000003-000000006.parquet; its cases 3 to 5 run again" in log.text
    assert (out / "parts" / ".damaged-cases-000000003-000000006.parquet").exists()
    _same(serial, results.read(out))
    import pyarrow.dataset
    assert pyarrow.dataset.dataset(out / "parts").to_table().num_rows == N


class _Stream:
    def __init__(self):
        self.text = ""

    def write(self, s):
        self.text += s

    def flush(self):
        pass


def test_no_truncation_of_a_part_counts_as_done(spec, serial, tmp_path):
    """Every length short of the whole file (a crash mid-write, a disk that lost the end) is refused."""
    out = tmp_path / "o"
    results.prepare(out, spec)
    whole = results.write_part(out, 0, 3, serial[:3]).read_bytes()
    path = out / "parts" / "cases-000000000-000000003.parquet"
    accepted = 0
    for k in sorted(set(range(0, len(whole), 97)) | set(range(len(whole) - 64, len(whole)))):
        path.write_bytes(whole[:k])
        accepted += results.done(out) != []
    assert accepted == 0
    path.write_bytes(whole)
    assert results.done(out) == [(0, 3)]


# ---- refused before anything runs ------------------------------------------------------------

@pytest.mark.parametrize("n, size, message", [
    (10, -1, r"^--cases-per-task: must be in \[1, 100000\] \(memory per task\), got -1$"),
    (10, 0, r"^--cases-per-task: must be in \[1, 100000\] \(memory per task\), got 0$"),
    (10, 100_001, r"^--cases-per-task: must be in \[1, 100000\]"),
    (10, 2.5, r"^--cases-per-task: must be a whole number, got 2\.5$"),
    (0, None, r"^--cases: must be in \[1, 2\*\*53\], got 0$"),
    (2 ** 53 + 1, None, r"^--cases: must be in \[1, 2\*\*53\]"),
    (10.0, None, r"^--cases: must be a whole number, got 10\.0$"),
    (10 ** 9, None, r"^--cases: 1000000000 cases in tasks of 3 are 333333334 parts, more than 1000000 \(memory for "
                    r"the list of parts\); give --cases-per-task 1000 or more$"),
    (10 ** 9, 999, r"^--cases: 1000000000 cases in tasks of 999 are 1001002 parts"),
])
def test_what_cannot_run_is_refused_before_anything_runs(spec, tmp_path, monkeypatch, n, size, message):
    """No Dask, no folder, no lock: the refusal names the argument and its bound."""
    import distributed

    def no_dask(*a, **k):
        raise AssertionError("Dask started before the arguments were checked")
    monkeypatch.setattr(distributed, "Client", no_dask)
    monkeypatch.setattr(distributed, "LocalCluster", no_dask)
    out = tmp_path / "o"
    with pytest.raises(ValueError, match=message):
        cluster.run(spec, n, out, cases_per_task=size, progress=False)
    assert not out.exists()


def test_the_bounds_themselves_run(spec, tmp_path):
    assert cluster.check(spec, 10 ** 9, 1000) == 1000
    assert cluster.check(spec, cluster.MAX_TASKS * 3) == 3
    most = cluster.MAX_TASKS * campaign.spec.MAX_CASES_PER_TASK
    assert cluster.check(spec, most, campaign.spec.MAX_CASES_PER_TASK) == campaign.spec.MAX_CASES_PER_TASK
    with pytest.raises(ValueError, match=rf"parts, more than 1000000 \(memory for the list of parts\); at most {most} "
                                         "cases in one campaign$"):
        cluster.check(spec, most + 1, campaign.spec.MAX_CASES_PER_TASK)
    assert _run(spec, tmp_path / "one", n=1, cases_per_task=1)["tasks"] == 1


def test_the_task_list_is_streamed(tmp_path):
    """The tasks of 2**53 cases come one at a time, around the parts already on disk."""
    (tmp_path / "parts").mkdir()
    tasks = results.missing_ranges(tmp_path, 2 ** 53, 10 ** 5, have=[(5, 7), (10 ** 5, 3 * 10 ** 5), (2 ** 53 - 1,
                                                                                                        2 ** 53)])
    assert list(itertools.islice(tasks, 4)) == [(0, 5), (7, 10 ** 5), (3 * 10 ** 5, 4 * 10 ** 5),
                                                 (4 * 10 ** 5, 5 * 10 ** 5)]
    assert list(results.missing_ranges(tmp_path, 10, 4)) == [(0, 4), (4, 8), (8, 10)]
    assert list(results.missing_ranges(tmp_path, 10, 4, have=[(0, 3), (2, 6), (9, 12)])) == [(6, 9)]
    with pytest.raises(ValueError, match="size: must be >= 1"):
        next(results.missing_ranges(tmp_path, 10, 0))


def test_tasks_are_submitted_as_workers_free_up(spec, tmp_path, monkeypatch):
    """The Dask client never holds more than its window of tasks, whatever the number of cases."""
    import distributed

    class Fut:
        def __init__(self, fn, args):
            self.value = fn(*args)

        def result(self):
            return self.value

        def release(self):
            pass

    class Client:
        def __init__(self, *a, **k):
            self.live = 0
            self.most = 0
            clients.append(self)

        def submit(self, fn, *args, key=None, pure=None):
            self.live += 1
            self.most = max(self.most, self.live)
            return Fut(fn, args)

        def nthreads(self):
            return {"w": 1}

        def scheduler_info(self, n_workers=None):
            return {"workers": {"w": {}}}

        dashboard_link = None

        def close(self):
            pass

    class AsCompleted:
        def __init__(self):
            self.q = []

        def add(self, f):
            self.q.append(f)

        def __iter__(self):
            while self.q:
                clients[0].live -= 1
                yield self.q.pop(0)
    clients: list = []
    monkeypatch.setattr(distributed, "Client", Client)
    monkeypatch.setattr(distributed, "as_completed", AsCompleted)
    res = cluster.run(spec, 40, tmp_path / "o", scheduler="tcp://nowhere:1", cases_per_task=1, progress=False)
    assert res["ran"] == 40 and results.done(tmp_path / "o") == [(i, i + 1) for i in range(40)]
    assert clients[0].most == cluster._WINDOW_MIN


# ---- rerun and the CLI ------------------------------------------------------------------------

def test_rerun_of_a_case_never_run_is_refused(spec, tmp_path, capsys):
    out = tmp_path / "o"
    _run(spec, out, n=6)
    capsys.readouterr()
    for case in (6, 7, 10 ** 6, -1):
        assert campaign.main(["rerun", str(out), "--case", str(case)]) == 2
        err = capsys.readouterr().err
        assert err == f"error: --case: case {case} is not in the results in {out} (never run, or its part is " \
                      "damaged)\n"
        assert not (out / f"case-{case}").exists()
    (out / "parts" / "cases-000000003-000000006.parquet").write_bytes(b"")
    assert campaign.main(["rerun", str(out), "--case", "4"]) == 2
    assert "case 4 is not in the results" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["run", "{tmp}/none.toml", "--cases", "3", "--out", "{tmp}/o"], r"none\.toml: cannot read"),
    (["run", "{spec}", "--cases", "x", "--out", "{tmp}/o"], r"argument --cases: must be a whole number, got 'x'"),
    (["run", "{spec}", "--cases", "1.5", "--out", "{tmp}/o"], r"argument --cases: must be a whole number"),
    (["run", "{spec}", "--cases", "0", "--out", "{tmp}/o"], r"--cases: must be in \[1, 2\*\*53\]"),
    (["run", "{spec}", "--cases", "1e9", "--out", "{tmp}/o"], r"--cases: 1000000000 cases in tasks of 3"),
    (["run", "{spec}", "--cases", "3", "--cases-per-task", "-1", "--out", "{tmp}/o"], r"--cases-per-task: must be"),
    (["run", "{spec}", "--out", "{tmp}/o"], r"the following arguments are required: --cases"),
    (["report", "{tmp}"], r"no spec\.toml: not a campaign's results"),
    (["report", "{tmp}/nothere"], r"no spec\.toml"),
    (["rerun", "{tmp}", "--case", "1"], r"no spec\.toml"),
    (["fly"], r"invalid choice: 'fly'"),
])
def test_cli_errors_are_one_line_and_exit_non_zero(tmp_path, capsys, argv, message):
    path = tmp_path / "s.toml"
    path.write_text(SPEC)
    argv = [a.format(tmp=tmp_path, spec=path) for a in argv]
    try:
        code = campaign.main(argv)
    except SystemExit as exc:                        # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert __import__("re").search(message, err), err
    assert not (tmp_path / "o").exists()


def test_cli_report_of_empty_results_is_one_line(spec, tmp_path):
    out = tmp_path / "o"
    results.prepare(out, spec)
    p = subprocess.run([sys.executable, "-m", "aofc_rt.campaign", "report", str(out)], capture_output=True, text=True)
    assert p.returncode == 2 and p.stderr == f"error: {out}: no results yet\n"


# ---- the report's order of worst cases ---------------------------------------------------------

def test_worst_cases_diverged_first_then_by_residual_oscillation(spec, serial, tmp_path):
    """Diverged first (by case), then by largest max_residual_p2p_deg (ties by case), cases without
    a value (infeasible) last; the Markdown lists them in that order."""
    out = tmp_path / "o"
    results.prepare(out, spec)
    p2p = [1.0, np.nan, 5.0, np.nan, np.nan, 5.0, 3.0, 0.5]
    state = ["stable", "diverged", "oscillating", "infeasible", "diverged", "oscillating", "oscillating", "stable"]
    rows = [dict(r, max_residual_p2p_deg=float(v), state=s) for r, v, s in zip(serial, p2p, state)]
    results.write_part(out, 0, 4, rows[:4])
    results.write_part(out, 4, 8, rows[4:])
    want = [1, 4, 2, 5, 6, 0, 7, 3]
    got = report.summarise(out, worst=8)["designs"]["paper"]["worst"]
    assert [w["case"] for w in got] == want
    assert [w["state"] for w in got] == [state[i] for i in want]
    assert [w["rerun"] for w in got] == [f"python -m aofc_rt.campaign rerun {out} --case {i}" for i in want]
    assert [w["case"] for w in report.summarise(out, worst=3)["designs"]["paper"]["worst"]] == want[:3]
    text = (report.write(out, figures=False) / "report.md").read_text()
    listed = [int(line.split("|")[1]) for line in text.split("## paper: worst cases")[1].split("## ")[0].splitlines()
              if line.startswith("| ") and line.split("|")[1].strip().isdigit()]
    assert listed == want[:5]
