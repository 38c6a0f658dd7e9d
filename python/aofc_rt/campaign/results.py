"""A campaign's results directory: the spec, and one Parquet file per finished task.

``RESULTS/spec.toml`` is the spec's text (results of another spec are refused);
``RESULTS/parts/cases-START-STOP.parquet`` holds cases START to STOP - 1, one row each. A part
is written under a temporary name and renamed, so it is whole or absent: after a crash the
cases of the parts present are done and the rest run again, none lost or written twice.
``pyarrow.dataset.dataset(RESULTS / "parts")`` reads them all.
"""
from __future__ import annotations

import os
import pathlib
import re

import pyarrow as pa
import pyarrow.parquet as pq

from .spec import Spec, SpecError, loads

__all__ = ["prepare", "done", "write_part", "read", "missing_ranges", "load_spec"]

_PART = re.compile(r"^cases-(\d{9,})-(\d{9,})\.parquet$")


def _parts(out: pathlib.Path) -> pathlib.Path:
    return out / "parts"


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
    for p in _parts(out).glob(".tmp-*"):    # a part a crash left half written
        p.unlink()
    return out


def load_spec(out) -> Spec:
    """The spec the results in ``out`` were run with."""
    path = pathlib.Path(out) / "spec.toml"
    if not path.exists():
        raise FileNotFoundError(f"{out}: no spec.toml: not a campaign's results")
    return loads(path.read_text(encoding="utf-8"), "spec.toml")


def done(out) -> list[tuple[int, int]]:
    """The (start, stop) of every part on disk, sorted."""
    res = []
    for p in _parts(pathlib.Path(out)).iterdir():
        m = _PART.match(p.name)
        if m:
            res.append((int(m.group(1)), int(m.group(2))))
    return sorted(res)


def missing_ranges(out, n: int, size: int) -> list[tuple[int, int]]:
    """Cases 0 .. n-1 not on disk, as (start, stop) tasks of at most ``size`` cases.

    Examples
    --------
    >>> missing_ranges("out/r50", 10, 4)      # doctest: +SKIP
    [(0, 4), (4, 8), (8, 10)]
    """
    have = [False] * n
    for a, b in done(out):
        for i in range(a, min(b, n)):
            have[i] = True
    tasks, i = [], 0
    while i < n:
        if have[i]:
            i += 1
            continue
        j = i
        while j < n and not have[j] and j - i < size:
            j += 1
        tasks.append((i, j))
        i = j
    return tasks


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
    final = parts / f"cases-{start:09d}-{stop:09d}.parquet"
    tmp = parts / f".tmp-{start:09d}-{stop:09d}-{os.getpid()}.parquet"
    pq.write_table(_table(rows), tmp)
    os.replace(tmp, final)
    return final


def read(out) -> pa.Table:
    """Every row on disk, sorted by case; ValueError if two parts hold the same case.

    Examples
    --------
    >>> t = read("out/r50")                                  # doctest: +SKIP
    >>> t.column("state").to_pylist()[:3]                    # doctest: +SKIP
    ['stable', 'oscillating', 'stable']
    """
    ranges = done(out)
    for (_, b0), (a1, _) in zip(ranges, ranges[1:]):
        if a1 < b0:
            raise ValueError(f"{out}: parts overlap at case {a1}")
    parts = _parts(pathlib.Path(out))
    tables = [pq.read_table(parts / f"cases-{a:09d}-{b:09d}.parquet") for a, b in ranges]
    if not tables:
        raise ValueError(f"{out}: no results yet")
    return pa.concat_tables(tables, promote_options="permissive")

