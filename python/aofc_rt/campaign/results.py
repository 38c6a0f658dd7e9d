"""A campaign's results directory: the spec, a lock, and one Parquet file per finished task.

``RESULTS/spec.toml`` is the spec's text (results of another spec are refused);
``RESULTS/parts/cases-START-STOP.parquet`` holds cases START to STOP - 1, one row each. A part
is written under a temporary name (``parts/.tmp-START-STOP-PID.parquet``, locked while it is
written) and renamed, so it is whole or absent: after a crash the cases of the parts present are
done and the rest run again, none lost or written twice. A part that is not whole all the same
(its footer unreadable, or not one row per case of its range: a disk that lost a write) is
:func:`scan`'s ``bad``: a run sets it aside as ``parts/.damaged-cases-START-STOP.parquet`` and runs its
cases again. ``RESULTS/.lock`` is held (``fcntl.flock``) by the one run writing there, and names
it: its pid and host. ``pyarrow.dataset.dataset(RESULTS / "parts")`` reads them all.
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import pathlib
import re
import socket
import time
from collections.abc import Iterator

import pyarrow as pa
import pyarrow.parquet as pq

from .spec import Spec, SpecError, loads

__all__ = ["ResultsError", "Busy", "prepare", "lock", "clean", "scan", "set_aside", "done", "write_part", "read",
           "missing_ranges", "load_spec", "LOCK"]

_PART = re.compile(r"^cases-(\d{9,})-(\d{9,})\.parquet$")
# Only this module's temporary parts (what write_part names them) are ever deleted.
_TMP = re.compile(r"^\.tmp-\d{9,}-\d{9,}-\d+\.parquet$")
#: The lock file inside a results directory.
LOCK = ".lock"


class ResultsError(ValueError):
    """Results that cannot be used as asked: the message names the folder or file and why."""


class Busy(ResultsError):
    """Another run holds the results directory's lock."""


def _parts(out: pathlib.Path) -> pathlib.Path:
    return out / "parts"


def _name(start: int, stop: int) -> str:
    return f"cases-{start:09d}-{stop:09d}.parquet"


@contextlib.contextmanager
def lock(out) -> Iterator[pathlib.Path]:
    """Hold ``out``'s lock (creating ``out``) while the block runs; :class:`Busy` if a run holds it.

    The lock is an ``fcntl.flock`` on ``out/.lock``: the kernel drops it when its holder ends,
    however it ends, so a crashed run never leaves ``out`` locked. The file says who holds it.
    """
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / LOCK
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            who = os.pread(fd, 512, 0).decode("utf-8", "replace").strip() or "a run that has not yet written its pid"
            raise Busy(f"{out}: in use by another run ({who}; lock {path}): wait for it to end, "
                       "or give another --out") from None
        stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()} on host {socket.gethostname()}, since {stamp}\n".encode(), 0)
        try:
            yield out
        finally:
            os.ftruncate(fd, 0)          # unlocked: it names no one
    finally:
        os.close(fd)                     # drops the flock


def prepare(out, spec: Spec) -> pathlib.Path:
    """Create ``out`` for ``spec``, or check that the results there are this spec's."""
    out = pathlib.Path(out)
    _parts(out).mkdir(parents=True, exist_ok=True)
    path = out / "spec.toml"
    if path.exists():
        if path.read_text(encoding="utf-8") != spec.text:
            raise SpecError(f"{out}: holds the results of another spec ({path}); give another --out")
    else:
        tmp = out / ".spec.toml.tmp"
        tmp.write_text(spec.text, encoding="utf-8")
        os.replace(tmp, path)
    return out


def clean(out) -> list[str]:
    """Delete the temporary parts a crashed run left in ``out`` (call it holding :func:`lock`).

    Only files named as :func:`write_part` names them, and only those no process is writing
    (its writer holds a flock on each); any other file is the user's and stays. Returns the
    names deleted.
    """
    gone = []
    for p in sorted(_parts(pathlib.Path(out)).glob(".tmp-*")):
        if not _TMP.match(p.name) or not p.is_file():
            continue
        try:
            fd = os.open(p, os.O_RDONLY)
        except FileNotFoundError:
            continue
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:      # a live writer's
                continue
            p.unlink()
            gone.append(p.name)
        finally:
            os.close(fd)
    return gone


def load_spec(out) -> Spec:
    """The spec the results in ``out`` were run with."""
    path = pathlib.Path(out) / "spec.toml"
    if not path.exists():
        raise ResultsError(f"{out}: no spec.toml: not a campaign's results")
    return loads(path.read_text(encoding="utf-8"), "spec.toml")


def _check(path: pathlib.Path, start: int, stop: int) -> str:
    """Why the part at ``path`` is not cases ``start`` .. ``stop - 1``, one row each ("" if it is)."""
    if not start < stop:
        return "an empty range of cases"
    try:
        meta = pq.ParquetFile(path).metadata
        if meta.num_rows != stop - start:
            return f"{meta.num_rows} rows for {stop - start} cases"
        names = meta.schema.names
        if "case" not in names:
            return "no column case"
        k = names.index("case")
        lo = hi = None
        for g in range(meta.num_row_groups):
            st = meta.row_group(g).column(k).statistics
            if st is None or not st.has_min_max:
                return "no statistics of its column case"
            lo = st.min if lo is None else min(lo, st.min)
            hi = st.max if hi is None else max(hi, st.max)
        if (lo, hi) != (start, stop - 1):
            return f"cases {lo} to {hi} where its name says {start} to {stop - 1}"
    except (OSError, pa.ArrowException) as exc:
        return f"unreadable: {exc}"
    return ""


def scan(out) -> tuple[list[tuple[int, int]], list[tuple[int, int, str]]]:
    """The parts on disk: ``good``, the (start, stop) of each whole part, sorted, and ``bad``, the
    (start, stop, reason) of each part whose footer, row count or case range is wrong."""
    good, bad = [], []
    for p in _parts(pathlib.Path(out)).iterdir():
        m = _PART.match(p.name)
        if m:
            a, b = int(m.group(1)), int(m.group(2))
            why = _check(p, a, b)
            if why:
                bad.append((a, b, why))
            else:
                good.append((a, b))
    return sorted(good), sorted(bad)


def set_aside(out, start: int, stop: int) -> pathlib.Path:
    """Rename a bad part out of the way (``.damaged-cases-...``), so its cases count as not run."""
    p = _parts(pathlib.Path(out)) / _name(start, stop)
    aside = p.with_name(f".damaged-{p.name}")     # hidden: pyarrow.dataset skips it
    os.replace(p, aside)
    return aside


def done(out) -> list[tuple[int, int]]:
    """The (start, stop) of every whole part on disk, sorted (:func:`scan`'s ``good``)."""
    return scan(out)[0]


def missing_ranges(out, n: int, size: int, have: list[tuple[int, int]] | None = None) -> Iterator[tuple[int, int]]:
    """Cases 0 .. n-1 not in a whole part on disk (or in ``have``), as (start, stop) tasks of at most
    ``size`` cases, yielded one at a time: memory follows the parts on disk, not ``n``.

    Examples
    --------
    >>> list(missing_ranges("out/r50", 10, 4))      # doctest: +SKIP
    [(0, 4), (4, 8), (8, 10)]
    """
    if not size >= 1:
        raise ValueError(f"size: must be >= 1, got {size}")
    i = 0
    for a, b in (done(out) if have is None else sorted(have)) + [(n, n)]:
        a, b = min(a, n), min(b, n)
        while i < a:
            j = min(i + size, a)
            yield i, j
            i = j
        i = max(i, b)


def _table(rows: list[dict]) -> pa.Table:
    cols = {k: [r[k] for r in rows] for k in rows[0]}
    arrays = {}
    for k, v in cols.items():
        if isinstance(v[0], bool):
            arrays[k] = pa.array(v, pa.bool_())
        elif isinstance(v[0], int):
            arrays[k] = pa.array(v, pa.int64())
        elif isinstance(v[0], float):
            arrays[k] = pa.array(v, pa.float64())
        else:
            arrays[k] = pa.array(v, pa.string())
    return pa.table(arrays)


def write_part(out, start: int, stop: int, rows: list[dict]) -> pathlib.Path:
    """Write cases ``start`` .. ``stop - 1`` (``rows``, in order) atomically."""
    if len(rows) != stop - start or [r["case"] for r in rows] != list(range(start, stop)):
        raise ValueError(f"write_part: rows are not cases {start} to {stop - 1}")
    parts = _parts(pathlib.Path(out))
    final = parts / _name(start, stop)
    tmp = parts / f".tmp-{start:09d}-{stop:09d}-{os.getpid()}.parquet"
    table = _table(rows)
    try:
        with _locked_new(tmp) as f:
            pq.write_table(table, f)
            f.flush()
            os.fsync(f.fileno())                # on disk before it is named done
            os.replace(tmp, final)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    return final


@contextlib.contextmanager
def _locked_new(path: pathlib.Path):
    """``path`` opened empty for writing, flocked (so clean() leaves it alone), and still named
    ``path`` once locked (not a leftover that clean() deleted while this waited for its lock)."""
    while True:
        f = open(os.open(path, os.O_WRONLY | os.O_CREAT, 0o666), "wb")
        try:
            fcntl.flock(f, fcntl.LOCK_EX)
            try:
                same = os.path.samestat(os.fstat(f.fileno()), os.stat(path))
            except FileNotFoundError:
                same = False
            if same:
                f.truncate(0)
                yield f
                return
        finally:
            f.close()


def read(out) -> pa.Table:
    """Every row on disk, sorted by case; :class:`ResultsError` if two parts hold the same case or
    a part is damaged (a run sets it aside and runs its cases again).

    Examples
    --------
    >>> t = read("out/r50")                                  # doctest: +SKIP
    >>> t.column("state").to_pylist()[:3]                    # doctest: +SKIP
    ['stable', 'oscillating', 'stable']
    """
    ranges, bad = scan(out)
    for a, b, why in bad:
        raise ResultsError(f"{out}: parts/{_name(a, b)}: damaged ({why}); run the campaign again to re-run "
                           "its cases")
    for (a0, b0), (a1, b1) in zip(ranges, ranges[1:]):
        if a1 < b0:
            raise ResultsError(f"{out}: parts overlap at case {a1} ({_name(a0, b0)}, {_name(a1, b1)})")
    parts = _parts(pathlib.Path(out))
    tables = []
    for a, b in ranges:
        try:
            tables.append(pq.read_table(parts / _name(a, b)))
        except (OSError, pa.ArrowException) as exc:
            raise ResultsError(f"{out}: parts/{_name(a, b)}: unreadable ({exc}); delete it and run the campaign "
                               "again to re-run its cases") from None
    if not tables:
        raise ResultsError(f"{out}: no results yet")
    return pa.concat_tables(tables, promote_options="permissive")
