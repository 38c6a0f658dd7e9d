"""The functions of the core that the step, and init, validate and set_state, can reach.

The generated C API's translation unit (``r50.cpp``) is compiled to LLVM IR without any LLVM pass
(``-O0 -Xclang -disable-llvm-passes``: nothing inlined, ``AOFC_INLINE`` included), once with the
vector lanes and once with ``-DAOFC_LANES=0`` (the scalar code a Cortex-M runs). Every function
that a function's body names (a call, an invoke, a function pointer) is an edge. The step's path is
every function reachable from ``aofc::Controller<...>::step``; the set-up path is every function
reachable from ``aofc::Controller<...>::init``, ``aofc::Params<...>::validate`` and
``aofc::Controller<...>::set_state`` that is not on the step's path.

Functions are named by :func:`key`: the demangled name without template arguments, return type
and (last) parameter list, so that every instantiation of a template, and every overload of one
name, is the same function. The result is written as JSON (``{"step": [...], "setup": [...]}``)
for ``report.py``.

Usage::

    python tests/coverage/callgraph.py --cxx clang++-19 --gen DIR --out FILE [-- EXTRA_FLAGS]
"""
from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: Roots of the two aggregates, as keys (see :func:`key`).
STEP_ROOTS = ("aofc::Controller::step",)
SETUP_ROOTS = ("aofc::Controller::init", "aofc::Params::validate", "aofc::Controller::set_state")

_DEFINE = re.compile(r'^define [^@]*@("[^"]+"|[\w.$]+)\(')
_REF = re.compile(r'@("[^"]+"|[\w.$]+)')
_OPERATORS = ("operator<<=", "operator>>=", "operator<<", "operator>>", "operator<=>", "operator<=",
              "operator>=", "operator->*", "operator->", "operator<", "operator>")


def _strip_templates(name: str) -> str:
    """Remove every balanced ``<...>`` group of a demangled name (operators kept).

    Parameters
    ----------
    name : str
        A demangled C++ name.

    Returns
    -------
    str
        The name without template arguments.
    """
    for i, op in enumerate(_OPERATORS):
        name = name.replace(op, f"\x00{i}\x00")
    out, depth = [], 0
    for ch in name:
        if ch == "<":
            depth += 1
        elif ch == ">" and depth:
            depth -= 1
        elif not depth:
            out.append(ch)
    name = "".join(out)
    for i, op in enumerate(_OPERATORS):
        name = name.replace(f"\x00{i}\x00", op)
    return name


def key(demangled: str) -> str:
    """The name that identifies a function across instantiations and overloads.

    Parameters
    ----------
    demangled : str
        A demangled name, e.g. ``double aofc::nn::f<T>(Eigen::Matrix<double, 3, 1> const&) const``.

    Returns
    -------
    str
        The name without template arguments, return type and last parameter list, e.g.
        ``aofc::nn::f``; a lambda keeps its enclosing function's parameters
        (``aofc::f(int)::{lambda(int)#1}::operator()``).
    """
    s = _strip_templates(demangled).strip()
    for suffix in (" const", " volatile", " &&", " &", " noexcept"):
        while s.endswith(suffix):
            s = s[: -len(suffix)].rstrip()
    if s.endswith(")"):  # the last parameter list: from its matching "("
        depth = 0
        for i in range(len(s) - 1, -1, -1):
            depth += {")": 1, "(": -1}.get(s[i], 0)
            if depth == 0:
                s = s[:i]
                break
    depth, cut = 0, -1  # a return type: text before the last space outside (), {}
    for i, ch in enumerate(s):
        if ch in "({":
            depth += 1
        elif ch in ")}":
            depth -= 1
        elif ch == " " and depth == 0:
            cut = i
    return s[cut + 1:]


def demangle(names: list[str], cxxfilt: str = "llvm-cxxfilt-19") -> dict[str, str]:
    """Demangle names with llvm-cxxfilt.

    Parameters
    ----------
    names : list of str
        Mangled names (a name that is not mangled is returned as it is).
    cxxfilt : str
        The demangler.

    Returns
    -------
    dict
        Mangled name to demangled name.
    """
    if not names:
        return {}
    out = subprocess.run([cxxfilt], input="\n".join(names) + "\n", capture_output=True, text=True,
                         check=True).stdout.splitlines()
    return dict(zip(names, out))


def call_graph(ir: str) -> dict[str, set[str]]:
    """The edges of one LLVM IR module: each defined function to the symbols its body names.

    Parameters
    ----------
    ir : str
        Textual LLVM IR.

    Returns
    -------
    dict
        Mangled name of each defined function to the set of mangled names its body references.
    """
    graph: dict[str, set[str]] = {}
    current = None
    for line in ir.splitlines():
        m = _DEFINE.match(line)
        if m:
            current = m.group(1).strip('"')
            graph.setdefault(current, set())
            continue
        if current is None:
            continue
        if line.startswith("}"):
            current = None
            continue
        graph[current].update(r.strip('"') for r in _REF.findall(line))
    return graph


def reachable(graph: dict[str, set[str]], roots: set[str]) -> set[str]:
    """Every function reachable from roots (the roots included).

    Parameters
    ----------
    graph : dict
        As :func:`call_graph`.
    roots : set of str
        Mangled names.

    Returns
    -------
    set of str
        The mangled names reached.
    """
    seen, todo = set(), list(roots)
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        todo.extend(graph.get(f, ()))
    return seen


def paths(graph: dict[str, set[str]], names: dict[str, str]) -> dict[str, list[str]]:
    """The keys of the step's path and of the set-up path (init, validate, set_state).

    Parameters
    ----------
    graph : dict
        As :func:`call_graph`.
    names : dict
        Mangled to demangled names, for every function of the graph.

    Returns
    -------
    dict
        ``{"step": [...], "setup": [...]}``: sorted keys of ``aofc::`` functions.
    """
    keys = {m: key(d) for m, d in names.items()}
    step = reachable(graph, {m for m, k in keys.items() if k in STEP_ROOTS})
    setup = reachable(graph, {m for m, k in keys.items() if k in SETUP_ROOTS})
    step_keys = {keys[m] for m in step if m in keys and keys[m].startswith("aofc::")}
    setup_keys = {keys[m] for m in setup if m in keys and keys[m].startswith("aofc::")} - step_keys
    return {"step": sorted(step_keys), "setup": sorted(setup_keys)}


def main(argv: list[str] | None = None) -> int:
    """Compile the generated C API to IR (lanes and scalar), write the two paths' keys.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments.

    Returns
    -------
    int
        Exit status.
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cxx", default="clang++-19")
    ap.add_argument("--cxxfilt", default="llvm-cxxfilt-19")
    ap.add_argument("--gen", required=True, type=Path, help="folder of the generated r50.cpp, r50.h")
    ap.add_argument("--name", default="r50")
    ap.add_argument("--out", required=True, type=Path)
    a = ap.parse_args(argv)
    graph: dict[str, set[str]] = {}
    for lanes in ([], ["-DAOFC_LANES=0"]):
        cmd = [a.cxx, "-std=c++17", "-O0", "-Xclang", "-disable-llvm-passes", "-emit-llvm", "-S", "-o", "-",
               "-ffp-contract=off", f"-I{a.gen}", f"-I{ROOT / 'cpp/include'}", "-isystem", "/usr/include/eigen3",
               *lanes, str(a.gen / f"{a.name}.cpp")]
        ir = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
        for f, refs in call_graph(ir).items():
            graph.setdefault(f, set()).update(refs)
    symbols = sorted(set(graph) | {r for refs in graph.values() for r in refs})
    result = paths(graph, demangle(symbols, a.cxxfilt))
    if not result["step"] or not result["setup"]:
        print(f"callgraph: no functions reached from {STEP_ROOTS} or {SETUP_ROOTS}", file=sys.stderr)
        return 1
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    print(f"callgraph: {len(result['step'])} functions on the step's path, "
          f"{len(result['setup'])} more on init/validate/set_state -> {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
