"""Requirements traced to code and tests: docs/requirements.toml against the tests that name them.

The requirements (docs/requirements.toml) name their code; the tests name the requirements they
check, a pytest test with ``@pytest.mark.req("ID", ...)`` (a module with ``pytestmark``) and a ctest
test with the label ``REQ:ID`` (tests/cpp/CMakeLists.txt). ``check`` reports every problem:

- a requirement that no test names, a test or label naming an unknown requirement, a label on a
  ctest that CMakeLists.txt does not add;
- a code entry whose file is missing or that no longer defines the named function. Python files are
  read with ``ast`` (``module.py::function`` or ``module.py::Class.method``); C, C++ and template
  files by a regular expression, good enough and no more: the name followed by ``(`` outside
  comments, and each qualifier before it (``ns::Class::name``) as a ``namespace``/``class``/
  ``struct`` of that name in the file;
- a status bit of AOFC_STATUS (cpp/include/aofc/status.hpp) without its GUARD-NAME requirement;
- a source page or heading that does not exist, a malformed entry.

``render`` writes the table of docs/traceability.md; ``python tests/python/traceability.py --write``
regenerates it, ``--check`` prints the problems and exits 1 if there are any. The markers are found
by reading the test files (``ast``), not by collecting them: no test module is imported.
"""
from __future__ import annotations

import argparse
import ast
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:                              # Python 3.10: the backport the campaign extra brings
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[2]
REQUIREMENTS = ROOT / "docs" / "requirements.toml"
TABLE = ROOT / "docs" / "traceability.md"
PYTESTS = ROOT / "tests" / "python"
CTESTS = ROOT / "tests" / "cpp" / "CMakeLists.txt"
STATUS = ROOT / "cpp" / "include" / "aofc" / "status.hpp"
LABEL = "REQ:"
FIELDS = {"title": str, "source": str, "code": list}
ID = re.compile(r"[A-Z][A-Z0-9]*(?:-[A-Z0-9]+)*")


@dataclass
class Trace:
    requirements: dict[str, dict]
    tests: dict[str, list[str]] = field(default_factory=dict)    # id -> pytest ids and ctest names
    problems: list[str] = field(default_factory=list)


# ---- the tests' side ----------------------------------------------------------------------------

def _is_req(node: ast.AST) -> bool:
    """``pytest.mark.req`` (the callee of a marker call)."""
    if not (isinstance(node, ast.Attribute) and node.attr == "req" and isinstance(node.value, ast.Attribute)):
        return False
    mark = node.value
    return mark.attr == "mark" and isinstance(mark.value, ast.Name) and mark.value.id == "pytest"


def _ids_of(call: ast.Call, where: str, problems: list[str]) -> list[str]:
    ids = []
    for a in call.args:
        if isinstance(a, ast.Constant) and isinstance(a.value, str):
            ids.append(a.value)
        else:
            problems.append(f"{where}: pytest.mark.req takes requirement ids as string literals")
    if not call.args:
        problems.append(f"{where}: pytest.mark.req() names no requirement")
    return ids


def pytest_marks(test_dir: Path, problems: list[str]) -> dict[str, list[str]]:
    """Requirement id -> the pytest tests (``file.py::name``, ``file.py`` for pytestmark) naming it."""
    found: dict[str, list[str]] = {}
    for path in sorted(test_dir.glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        seen: set[int] = set()

        def add(call: ast.Call, where: str) -> None:
            seen.add(id(call))
            for rid in _ids_of(call, where, problems):
                found.setdefault(rid, []).append(where)

        def visit(body: list[ast.stmt], prefix: str) -> None:
            for node in body:
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    for d in node.decorator_list:
                        if isinstance(d, ast.Call) and _is_req(d.func):
                            add(d, f"{path.name}::{prefix}{node.name}")
                elif isinstance(node, ast.ClassDef):
                    visit(node.body, f"{prefix}{node.name}::")
                elif (isinstance(node, ast.Assign) and not prefix
                      and any(isinstance(t, ast.Name) and t.id == "pytestmark" for t in node.targets)):
                    for sub in ast.walk(node.value):
                        if isinstance(sub, ast.Call) and _is_req(sub.func):
                            add(sub, path.name)

        visit(tree.body, "")
        for sub in ast.walk(tree):          # elsewhere (pytest.param(..., marks=...)): the file's
            if isinstance(sub, ast.Call) and _is_req(sub.func) and id(sub) not in seen:
                add(sub, f"{path.name} (parameter, line {sub.lineno})")
    return found


def _cmake_text(cmake: Path) -> str:
    return re.sub(r"#[^\n]*", "", cmake.read_text(encoding="utf-8"))


def _words(s: str) -> list[str]:
    return [w for part in re.findall(r'"[^"]*"|\S+', s) for w in part.strip('"').split(";") if w]


def ctest_labels(cmake: Path, problems: list[str]) -> dict[str, list[str]]:
    """Requirement id -> the ctest tests labelled ``REQ:id`` (set_property APPEND or set_tests_properties)."""
    text = _cmake_text(cmake)
    tests = set(re.findall(r"add_test\s*\(\s*NAME\s+(\S+)", text))
    found: dict[str, list[str]] = {}
    pairs: list[tuple[list[str], list[str]]] = []
    for m in re.finditer(r"set_property\s*\(\s*TEST\s+(.*?)\s+(?:APPEND\s+)?PROPERTY\s+LABELS\s+(.*?)\)", text, re.S):
        pairs.append((_words(m.group(1)), _words(m.group(2))))
    for m in re.finditer(r"set_tests_properties\s*\((.*?)\s+PROPERTIES\s+(.*?)\)", text, re.S):
        props = _words(m.group(2))
        labels = props[props.index("LABELS") + 1:props.index("LABELS") + 2] if "LABELS" in props else []
        pairs.append((_words(m.group(1)), labels))
    for names, labels in pairs:
        for name in names:
            reqs = [lab[len(LABEL):] for lab in labels if lab.startswith(LABEL)]
            if reqs and name not in tests:
                problems.append(f"{cmake.name}: labels {reqs} on ctest {name!r}, which no add_test adds")
            for rid in reqs:
                found.setdefault(rid, []).append(f"ctest {name}")
    return found


# ---- the code's side ----------------------------------------------------------------------------

def _python_has(path: Path, qual: str) -> bool:
    body: list[ast.stmt] = ast.parse(path.read_text(encoding="utf-8"), str(path)).body
    parts = qual.split(".")
    for i, name in enumerate(parts):
        last = i == len(parts) - 1
        kinds = (ast.FunctionDef, ast.AsyncFunctionDef) if last else (ast.ClassDef,)
        node = next((n for n in body if isinstance(n, kinds) and n.name == name), None)
        if node is None:
            return False
        body = node.body
    return True


def _c_has(path: Path, qual: str) -> bool:
    """The regex check: ``name(`` outside comments, each qualifier a namespace, class or struct."""
    text = re.sub(r"/\*.*?\*/", " ", path.read_text(encoding="utf-8"), flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    *quals, name = qual.split("::")
    if not re.search(r"(?<![\w$])" + re.escape(name) + r"\s*\(", text):
        return False
    return all(re.search(r"\b(?:namespace|class|struct)\s+" + re.escape(q) + r"\b", text) for q in quals)


def code_problems(rid: str, entries: list, root: Path) -> list[str]:
    out = []
    for entry in entries:
        if not isinstance(entry, str) or "::" not in entry:
            out.append(f"{rid}: code entry {entry!r} is not 'file::function'")
            continue
        rel, _, qual = entry.partition("::")
        path = root / rel
        if not path.is_file():
            out.append(f"{rid}: {rel}: no such file")
        elif not (_python_has(path, qual) if path.suffix == ".py" else _c_has(path, qual)):
            out.append(f"{rid}: {rel} defines no {qual!r}")
    return out


def _slug(heading: str) -> str:
    s = re.sub(r"[`*_]", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", s).replace(" ", "-")


def source_problems(rid: str, source: str, root: Path) -> list[str]:
    out = []
    for part in (p.strip() for p in source.split(";")):
        if part.startswith("paper "):
            continue
        rel, _, anchor = part.partition("#")
        path = root / rel
        if not path.is_file():
            out.append(f"{rid}: source {part!r}: no such page (a page of the repository or 'paper eq. N')")
            continue
        text = re.sub(r"^```.*?^```", "", path.read_text(encoding="utf-8"), flags=re.S | re.M)
        if anchor and anchor not in {_slug(h) for h in re.findall(r"^#{1,6}\s+(.*)$", text, re.M)}:
            out.append(f"{rid}: source {part!r}: no such heading")
    return out


def status_bits(status: Path) -> list[str]:
    """The Python names of AOFC_STATUS's bits, in order."""
    return re.findall(r"\bX\(\s*k\w+\s*,\s*(\w+)\s*,", status.read_text(encoding="utf-8"))


# ---- all of it ----------------------------------------------------------------------------------

def check(requirements: Path = REQUIREMENTS, test_dir: Path = PYTESTS, cmake: Path = CTESTS,
          status: Path | None = STATUS, root: Path = ROOT) -> Trace:
    """Every problem of the requirements against the tests and the code (an empty list: all traced)."""
    reqs = tomllib.loads(requirements.read_text(encoding="utf-8"))
    trace = Trace(reqs)
    bad = trace.problems
    for rid, req in reqs.items():
        if not ID.fullmatch(rid):
            bad.append(f"{rid}: an id is upper-case words joined by '-' (EQ-27, GUARD-W-PROJECTED)")
        if not isinstance(req, dict):
            bad.append(f"{rid}: not a table")
            continue
        for k, typ in FIELDS.items():
            if not isinstance(req.get(k), typ) or not req.get(k):
                bad.append(f"{rid}: {k} missing or not a {typ.__name__}")
        if set(req) - set(FIELDS):
            bad.append(f"{rid}: unknown fields {sorted(set(req) - set(FIELDS))}")
        if isinstance(req.get("title"), str) and "\n" in req["title"]:
            bad.append(f"{rid}: title on more than one line")
        if isinstance(req.get("source"), str):
            bad += source_problems(rid, req["source"], root)
        if isinstance(req.get("code"), list):
            bad += code_problems(rid, req["code"], root)
    named: dict[str, list[str]] = {}
    for part in (pytest_marks(test_dir, bad), ctest_labels(cmake, bad)):
        for rid, where in part.items():
            named.setdefault(rid, []).extend(where)
    for rid, where in named.items():
        if rid not in reqs:
            bad.append(f"unknown requirement {rid!r} named by {', '.join(where)}")
    for rid in reqs:
        if rid not in named:
            bad.append(f"{rid}: no test names it (pytest.mark.req or ctest label {LABEL}{rid})")
    if status is not None:
        for bit in status_bits(status):
            rid = "GUARD-" + bit.replace("_", "-")
            if rid not in reqs:
                bad.append(f"status bit {bit}: no requirement {rid}")
    trace.tests = {rid: sorted(set(where)) for rid, where in named.items() if rid in reqs}
    return trace


def _cell(s: str) -> str:
    return s.replace("|", "\\|")


def _source_cell(source: str) -> str:
    parts = []
    for part in (p.strip() for p in source.split(";")):
        if part.startswith("docs/"):
            parts.append(f"[{part[len('docs/'):]}]({part[len('docs/'):]})")
        else:
            parts.append(_cell(part))
    return "; ".join(parts)


def render(trace: Trace) -> str:
    """docs/traceability.md, from the requirements and the tests that name them."""
    kinds: dict[str, int] = {}
    for rid in trace.requirements:
        kinds[rid.split("-")[0]] = kinds.get(rid.split("-")[0], 0) + 1
    lines = [
        "# Requirements traced to code and tests",
        "",
        "What the project promises, one row per requirement of `docs/requirements.toml`: each equation of",
        "the paper the code implements and each guarantee its pages state, with the functions that",
        "implement it and the tests that check it. The tests name their requirements themselves, a pytest",
        "test with the marker `@pytest.mark.req(\"ID\")` and a ctest test with the label `REQ:ID`",
        "(`tests/cpp/CMakeLists.txt`). `tests/python/test_requirements.py` (in `make check`) fails when a",
        "requirement has no test, a test names an unknown requirement, a named function no longer exists,",
        "a status bit has no requirement, or this page is not the one the files give. The page is",
        "generated: after changing the requirements or the tests' markers, run",
        "`python tests/python/traceability.py --write` from the repository's root.",
        "",
        "Requirements: " + ", ".join(f"{n} {k}" for k, n in kinds.items()) + f"; {len(trace.requirements)} in all.",
        "",
        "| id | requirement | source | code | tests |",
        "|---|---|---|---|---|",
    ]
    for rid, req in trace.requirements.items():
        code = "<br>".join(f"`{c}`" for c in req.get("code", []))
        tests = "<br>".join(f"`{t}`" for t in trace.tests.get(rid, [])) or "**none**"
        lines.append(f"| {rid} | {_cell(req.get('title', ''))} | {_source_cell(req.get('source', ''))} "
                     f"| {code} | {tests} |")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--write", action="store_true", help=f"write {TABLE.relative_to(ROOT)}")
    ap.add_argument("--check", action="store_true", help="print the problems, exit 1 if any")
    args = ap.parse_args(argv)
    trace = check()
    for p in trace.problems:
        print(p, file=sys.stderr)
    if args.write:
        TABLE.write_text(render(trace), encoding="utf-8")
        print(f"wrote {TABLE.relative_to(ROOT)}: {len(trace.requirements)} requirements")
    elif not args.check:
        sys.stdout.write(render(trace))
    return 1 if trace.problems else 0


if __name__ == "__main__":
    sys.exit(main())
