"""Line, branch and MC/DC coverage of the core from an ``llvm-cov export -format=text`` file.

The figures are given per source file (every header of ``cpp/include/aofc/`` and the generated C
API) and for two sets of functions, the step's path and init/validate/set_state, read from the
JSON that ``callgraph.py`` writes. docs/coverage.md explains the rules; in short:

* lines: llvm-cov's line rule, on the file's segments (instantiations of a template merged);
* branches: each branch location counts twice (taken, not taken); a side is covered when any
  instantiation took it; a condition the compiler folded to a constant is not counted;
* MC/DC: each condition of each decision counts once; it is covered when some instantiation
  showed its independence pair; a folded condition is not counted.

A function's lines are those of its body; a set's branches and conditions are those of its
functions. ``--update FILE`` writes the table between the markers of FILE; ``--check FILE`` fails
(exit status 1) when a measured figure is below the figure the table of FILE states, or when a row
of that table is not measured.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from callgraph import demangle, key  # noqa: E402

BEGIN = "<!-- coverage-table:begin -->"
END = "<!-- coverage-table:end -->"
# A page's summary block (docs/safety.md): the aggregates' rows only, updated and checked alike.
SUMMARY_BEGIN = "<!-- coverage-summary:begin -->"
SUMMARY_END = "<!-- coverage-summary:end -->"


def _markers(doc: str) -> tuple[str, str, bool]:
    """(begin, end, summary) of the page's block: the full table's, else the summary's."""
    if BEGIN in doc and END in doc:
        return BEGIN, END, False
    if SUMMARY_BEGIN in doc and SUMMARY_END in doc:
        return SUMMARY_BEGIN, SUMMARY_END, True
    raise ValueError(f"no coverage table between {BEGIN} and {END} (or {SUMMARY_BEGIN} and {SUMMARY_END})")
CORE_DIR = "cpp/include/aofc/"
AGGREGATES = {"step": "step's path", "setup": "init, validate, set_state"}
CODE, BRANCH, MCDC_BRANCH = 0, 4, 6


@dataclass
class Figures:
    """Covered and total counts of lines, branches and MC/DC conditions."""

    lines: list[int] = field(default_factory=lambda: [0, 0])
    branches: list[int] = field(default_factory=lambda: [0, 0])
    mcdc: list[int] = field(default_factory=lambda: [0, 0])

    def items(self):
        """Yield ``(kind, covered, total)`` for lines, branches and mcdc."""
        yield "lines", *self.lines
        yield "branches", *self.branches
        yield "mcdc", *self.mcdc


@dataclass
class Measured:
    """What one export gives: figures per row name, and the items not covered per row."""

    figures: dict[str, Figures]
    uncovered: dict[str, list[str]]


def display_name(filename: str, root: Path) -> str:
    """The row name of a source file: the header's name, or ``C API`` and the generated file's name.

    Parameters
    ----------
    filename : str
        Absolute path from the export.
    root : Path
        The repository's root.

    Returns
    -------
    str
        E.g. ``controller.hpp`` or ``C API r50.cpp``.
    """
    p = Path(filename)
    try:
        rel = p.resolve().relative_to(root.resolve()).as_posix()
    except ValueError:
        rel = p.as_posix()
    if rel.startswith(CORE_DIR):
        return rel[len(CORE_DIR):]
    return "C API " + p.name


def line_counts(segments: list[list]) -> dict[int, int]:
    """Execution count of every mapped line, by llvm-cov's rule (``LineCoverageStats``).

    Parameters
    ----------
    segments : list
        The file's segments: ``[line, col, count, has_count, is_region_entry, is_gap_region]``.

    Returns
    -------
    dict
        Line number to its count, for the lines llvm-cov counts.
    """
    by_line: dict[int, list[list]] = {}
    for s in segments:
        by_line.setdefault(s[0], []).append(s)
    if not by_line:
        return {}
    out: dict[int, int] = {}
    wrapped = None
    last = max(by_line)
    for line in range(min(by_line), last + 1):
        segs = by_line.get(line, [])
        starts = [s for s in segs if s[3] and s[4] and not s[5]]
        skipped = bool(segs) and not segs[0][3] and segs[0][4]
        mapped = not skipped and ((wrapped is not None and wrapped[3]) or bool(starts))
        mapped = mapped or any(s[4] and s[3] for s in segs)
        if mapped:
            count = wrapped[2] if wrapped is not None else 0
            for s in starts:
                count = max(count, s[2])
            out[line] = count
        if segs:
            wrapped = segs[-1]
    return out


def conditions(record: list, regions: list[list], branch_starts: set[tuple]) -> list[tuple]:
    """The conditions of one MC/DC record of one instantiation: where each is, whether it is folded.

    The record's flags are in source order and include conditions the compiler folded to a
    constant, which have a code region but no branch region. A decision's conditions are the
    innermost code regions inside it; a condition is folded when no branch region starts at it.

    Parameters
    ----------
    record : list
        ``[line_start, col_start, line_end, col_end, file_id, kind, [flags]]`` of the export.
    regions : list
        The function's regions ``[ls, cs, le, ce, count, file_id, expanded_file_id, kind]``.
    branch_starts : set
        ``(file_id, line, col)`` of the function's MC/DC branch regions.

    Returns
    -------
    list of tuple
        ``(position, folded, covered)`` per condition; position is ``(line, col)``, or the
        condition's index when the regions do not identify the conditions.
    """
    ls, cs, le, ce, file_id, flags = record[0], record[1], record[2], record[3], record[4], record[-1]
    inside = sorted({(r[0], r[1], r[2], r[3]) for r in regions
                     if r[7] == CODE and r[5] == file_id and (ls, cs) <= (r[0], r[1]) and (r[2], r[3]) <= (le, ce)
                     and (r[0], r[1], r[2], r[3]) != (ls, cs, le, ce)})
    leaves = [r for r in inside
              if not any(o != r and (r[0], r[1]) <= (o[0], o[1]) and (o[2], o[3]) <= (r[2], r[3]) for o in inside)]
    if len(leaves) == len(flags):
        return [((r[0], r[1]), (file_id, r[0], r[1]) not in branch_starts, bool(ok)) for r, ok in zip(leaves, flags)]
    starts = sorted(b[1:] for b in branch_starts if b[0] == file_id and (ls, cs) <= b[1:] <= (le, ce))
    if len(starts) == len(flags):
        return [(pos, False, bool(ok)) for pos, ok in zip(starts, flags)]
    return [(i, False, bool(ok)) for i, ok in enumerate(flags)]


def measure(export: dict, paths: dict[str, list[str]], names: dict[str, str], root: Path) -> Measured:
    """The figures of one export.

    Parameters
    ----------
    export : dict
        The JSON of ``llvm-cov export -format=text``.
    paths : dict
        ``{"step": [keys], "setup": [keys]}`` (``callgraph.py``).
    names : dict
        Mangled to demangled function names (every function of the export).
    root : Path
        The repository's root (row names).

    Returns
    -------
    Measured
        Figures per file and per aggregate, and the items not covered.
    """
    data = export["data"][0]
    # The files the export reports (llvm-cov's -ignore-filename-regex applied): a function's branch
    # or decision in another file (a test's, a binding's) is not counted.
    measured = {f["filename"] for f in data["files"]}
    lines_of: dict[str, dict[int, int]] = {}
    for f in data["files"]:
        lines_of[f["filename"]] = line_counts(f["segments"])
    # Branch and condition locations, each with the union of its instantiations.
    branches: dict[tuple, list] = {}  # (file, ls, cs, le, ce) -> [taken, not taken, folded, rows]
    conds: dict[tuple, list] = {}  # (file, ls, cs, le, ce) -> [per condition: covered or None]
    body_lines: dict[str, dict[str, set[int]]] = {a: {} for a in AGGREGATES}
    member: dict[tuple, set[str]] = {}
    step, setup = set(paths["step"]), set(paths["setup"])
    for fn in data["functions"]:
        k = key(names.get(fn["name"], fn["name"]))
        aggs = {"step"} if k in step else {"setup"} if k in setup else set()
        files = fn["filenames"]
        regions = fn["regions"]
        if regions and aggs:
            r = regions[0]
            for a in aggs:
                body_lines[a].setdefault(files[r[5]], set()).update(range(r[0], r[2] + 1))
        code = {(r[5], r[0], r[1], r[2], r[3]): r[4] for r in regions if r[7] == CODE}
        folded_here = {}
        for b in fn["branches"]:
            loc = (files[b[6]], b[0], b[1], b[2], b[3])
            if loc[0] not in measured:
                continue
            e = branches.setdefault(loc, [False, False, False])
            e[0] |= b[4] > 0
            e[1] |= b[5] > 0
            folded = b[4] == 0 and b[5] == 0 and code.get((b[6], b[0], b[1], b[2], b[3]), 0) > 0
            e[2] |= folded
            folded_here[(b[6], b[0], b[1])] = folded
            member.setdefault(loc, set()).update(aggs)
        branch_starts = {(b[6], b[0], b[1]) for b in fn["branches"] if b[8] == MCDC_BRANCH}
        for m in fn.get("mcdc_records", []):
            file_id = m[4]
            loc = (files[file_id], m[0], m[1], m[2], m[3])
            if loc[0] not in measured:
                continue
            e = conds.setdefault(loc, {})
            for pos, folded, ok in conditions(m, regions, branch_starts):
                if folded:
                    e.setdefault(pos, None)  # no evidence from this instantiation
                else:
                    e[pos] = bool(e.get(pos)) or ok
            member.setdefault(loc, set()).update(aggs)
    figures: dict[str, Figures] = {}
    uncovered: dict[str, list[str]] = {a: [] for a in AGGREGATES}
    for f in data["files"]:
        name = display_name(f["filename"], root)
        fig = figures.setdefault(name, Figures())
        counts = lines_of[f["filename"]]
        fig.lines = [sum(1 for c in counts.values() if c > 0), len(counts)]
    for a in AGGREGATES:
        fig = figures[AGGREGATES[a]] = Figures()
        for fname, lines in body_lines[a].items():
            counts = lines_of.get(fname, {})
            for ln in sorted(lines):
                if ln in counts:
                    fig.lines[1] += 1
                    if counts[ln] > 0:
                        fig.lines[0] += 1
                    else:
                        uncovered[a].append(f"{display_name(fname, root)}:{ln}: line not executed")
    for loc, (t, f_, folded) in sorted(branches.items()):
        if folded and not (t or f_):
            continue
        rows = [display_name(loc[0], root)] + [AGGREGATES[a] for a in sorted(member.get(loc, ()))]
        for row in rows:
            fig = figures.setdefault(row, Figures())
            fig.branches[0] += int(t) + int(f_)
            fig.branches[1] += 2
        for a in member.get(loc, ()):
            for side, ok in (("true", t), ("false", f_)):
                if not ok:
                    uncovered[a].append(f"{display_name(loc[0], root)}:{loc[1]}:{loc[2]}: branch never {side}")
    for loc, per_cond in sorted(conds.items()):
        rows = [display_name(loc[0], root)] + [AGGREGATES[a] for a in sorted(member.get(loc, ()))]
        counted = [c for c in per_cond.values() if c is not None]
        for row in rows:
            fig = figures.setdefault(row, Figures())
            fig.mcdc[0] += sum(counted)
            fig.mcdc[1] += len(counted)
        for a in member.get(loc, ()):
            for pos, c in sorted(per_cond.items(), key=lambda kv: str(kv[0])):
                if c is False:
                    where = f"{pos[0]}:{pos[1]}" if isinstance(pos, tuple) else f"condition {pos + 1}"
                    uncovered[a].append(f"{display_name(loc[0], root)}:{loc[1]}:{loc[2]}: MC/DC condition at "
                                        f"{where} without an independence pair")
    return Measured(figures, uncovered)


def _cell(covered: int, total: int) -> str:
    pct = f"{100.0 * covered / total:.1f} %" if total else "-"
    return f"{covered}/{total} ({pct})"


def table(m: Measured, summary: bool = False) -> str:
    """The Markdown table: the aggregates first, then every file.

    Parameters
    ----------
    m : Measured
        As :func:`measure`.
    summary : bool
        The aggregates' rows only.

    Returns
    -------
    str
        The table's lines.
    """
    rows = ["| | lines | branches | MC/DC conditions |", "|---|---|---|---|"]
    names = [AGGREGATES[a] for a in AGGREGATES]
    if not summary:
        names += sorted(n for n in m.figures if n not in AGGREGATES.values())
    for n in names:
        fig = m.figures[n]
        label = f"**{n}**" if n in AGGREGATES.values() else f"`{n}`"
        rows.append(f"| {label} | " + " | ".join(_cell(c, t) for _, c, t in fig.items()) + " |")
    return "\n".join(rows) + "\n"


_ROW = re.compile(r"^\|\s*(?:\*\*|`)(?P<name>[^*`]+)(?:\*\*|`)\s*\|(?P<cells>.*)\|\s*$")
_CELL = re.compile(r"(\d+)/(\d+)")


def stated(doc: str) -> dict[str, Figures]:
    """The figures the table between the markers of a page states.

    Parameters
    ----------
    doc : str
        The page's text.

    Returns
    -------
    dict
        Row name to its figures.

    Raises
    ------
    ValueError
        If the page has no table between the markers.
    """
    begin, end, _ = _markers(doc)
    body = doc.split(begin, 1)[1].split(end, 1)[0]
    out: dict[str, Figures] = {}
    for line in body.splitlines():
        m = _ROW.match(line.strip())
        if not m:
            continue
        cells = [_CELL.search(c) for c in m.group("cells").split("|")]
        if len(cells) != 3 or not all(cells):
            raise ValueError(f"coverage table row {line.strip()!r}: three cells COVERED/TOTAL expected")
        out[m.group("name")] = Figures(*[[int(c.group(1)), int(c.group(2))] for c in cells])
    if not out:
        raise ValueError("the coverage table has no rows")
    return out


def check(m: Measured, want: dict[str, Figures], source: str = "docs") -> list[str]:
    """Every measured figure that is below the one stated, and every stated row not measured.

    A figure passes when its measured share is at least the stated share (covered/total, compared
    exactly), so code added with full coverage passes and an uncovered line or branch fails.

    Parameters
    ----------
    m : Measured
        As :func:`measure`.
    want : dict
        As :func:`stated`.
    source : str
        The page's name, for the messages.

    Returns
    -------
    list of str
        One message per problem; empty when the coverage holds.
    """
    problems = []
    for name, fig in want.items():
        have = m.figures.get(name)
        if have is None:
            problems.append(f"{source}: {name}: stated but not measured (no such file or aggregate in the export)")
            continue
        for (kind, c_want, t_want), (_, c_have, t_have) in zip(fig.items(), have.items()):
            if t_want == 0:
                continue
            if t_have == 0 or c_have * t_want < c_want * t_have:
                problems.append(f"{source}: {name}: {kind} {_cell(c_have, t_have)} below the stated "
                                f"{_cell(c_want, t_want)}")
    return problems


def update(doc: str, m: Measured) -> str:
    """The page with the table between its markers replaced by the measured one.

    Parameters
    ----------
    doc : str
        The page's text (with the markers).
    m : Measured
        As :func:`measure`.

    Returns
    -------
    str
        The new text.
    """
    begin, end, summary = _markers(doc)
    head, rest = doc.split(begin, 1)
    tail = rest.split(end, 1)[1]
    return f"{head}{begin}\n{table(m, summary)}{end}{tail}"


def main(argv: list[str] | None = None) -> int:
    """Read the export, print the table, then update or check a page.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments.

    Returns
    -------
    int
        0, or 1 when ``--check`` finds a figure below the stated one.
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("export", type=Path, help="llvm-cov export -format=text output")
    ap.add_argument("--paths", required=True, type=Path, help="callgraph.py's JSON")
    ap.add_argument("--root", type=Path, default=Path(__file__).resolve().parents[2])
    ap.add_argument("--cxxfilt", default="llvm-cxxfilt-19")
    ap.add_argument("--update", type=Path, metavar="PAGE", action="append", default=[],
                    help="rewrite the page's table (repeatable)")
    ap.add_argument("--check", type=Path, metavar="PAGE", action="append", default=[],
                    help="fail below the page's figures (repeatable)")
    ap.add_argument("--uncovered", type=Path, metavar="FILE", help="write the items not covered, per aggregate")
    a = ap.parse_args(argv)
    export = json.loads(a.export.read_text(encoding="utf-8"))
    paths = json.loads(a.paths.read_text(encoding="utf-8"))
    mangled = [f["name"] for f in export["data"][0]["functions"]]
    names = demangle(mangled, a.cxxfilt)
    m = measure(export, paths, names, a.root)
    print(table(m), end="")
    if a.uncovered:
        a.uncovered.write_text("".join(f"[{AGGREGATES[k]}]\n" + "".join(f"{u}\n" for u in v)
                                       for k, v in m.uncovered.items()), encoding="utf-8")
    for page in a.update:
        page.write_text(update(page.read_text(encoding="utf-8"), m), encoding="utf-8")
        print(f"coverage: table written to {page}")
    rc = 0
    for page in a.check:
        try:
            want = stated(page.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            print(f"coverage: {page}: {e}", file=sys.stderr)
            rc = 1
            continue
        problems = check(m, want, str(page))
        for p in problems:
            print(f"coverage: {p}", file=sys.stderr)
        if problems:
            rc = 1
        else:
            print(f"coverage: every figure at or above {page}'s")
    return rc


if __name__ == "__main__":
    sys.exit(main())
