"""The type stubs python/aofc_rt/_core.pyi and python/aofc_rt/studies/_r50_loop.pyi say what the
compiled modules have, no more and no less, and the package installs them with its py.typed marker."""
import ast
import importlib.metadata
import pathlib
import re

import pytest

from aofc_rt import _core
from aofc_rt.studies import _r50_loop

PACKAGE = pathlib.Path(__file__).resolve().parents[2] / "python" / "aofc_rt"
STUB = PACKAGE / "_core.pyi"
R50_LOOP_STUB = PACKAGE / "studies" / "_r50_loop.pyi"


def _public(names):
    return {n for n in names if not n.startswith("_")}


def _stub_names(body) -> dict:
    """name -> AST node of what a stub's module or class body defines (imports left out)."""
    out = {}
    for node in body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            out[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = node
        elif isinstance(node, ast.Assign):
            out.update({t.id: node for t in node.targets if isinstance(t, ast.Name)})
    return out


@pytest.fixture(scope="module")
def stub() -> dict:
    return _stub_names(ast.parse(STUB.read_text(encoding="utf-8")).body)


@pytest.fixture(scope="module")
def r50_loop_stub() -> dict:
    return _stub_names(ast.parse(R50_LOOP_STUB.read_text(encoding="utf-8")).body)


def _runtime_params(fn) -> list[tuple[str, bool]]:
    """(name, has a default) of each parameter but self, from pybind11's signature line."""
    first = (fn.__doc__ or "").lstrip().splitlines()[0]
    m = re.match(r"\w+\((.*)\) ->", first)
    assert m, f"{fn!r}: no signature in {first!r}"
    params = []
    for part in re.split(r",\s*(?![^\[]*\])", m.group(1)):
        name = part.split(":")[0].strip()
        if name and name not in ("self", "/"):
            params.append((name, "=" in part))
    return params


def _stub_params(node: ast.FunctionDef) -> list[tuple[str, bool]]:
    args = node.args.posonlyargs + node.args.args
    first_default = len(args) - len(node.args.defaults)
    return [(a.arg, i >= first_default) for i, a in enumerate(args) if a.arg != "self"]


def test_module_names_match_the_stub(stub):
    assert _public(dir(_core)) == _public(stub)


@pytest.mark.parametrize("cls", ["Controller", "Status"])
def test_class_names_match_the_stub(stub, cls):
    node = stub[cls]
    assert isinstance(node, ast.ClassDef)
    members = _stub_names(node.body)
    assert _public(dir(getattr(_core, cls))) == _public(members)


def test_controller_pickles_and_initialises_as_the_stub_says(stub):
    members = _stub_names(stub["Controller"].body)
    for name in ("__init__", "__getstate__", "__setstate__"):
        assert hasattr(_core.Controller, name) and name in members, name


def test_r50_loop_names_match_its_stub(r50_loop_stub):
    assert _public(dir(_r50_loop)) == _public(r50_loop_stub)


@pytest.mark.parametrize("name", ["spec", "dims", "instantiations"])
def test_function_signatures_match_the_stub(stub, name):
    assert _stub_params(stub[name]) == _runtime_params(getattr(_core, name))


@pytest.mark.parametrize("name", ["fly_r50"])
def test_r50_loop_signatures_match_its_stub(r50_loop_stub, name):
    assert _stub_params(r50_loop_stub[name]) == _runtime_params(getattr(_r50_loop, name))


@pytest.mark.parametrize("name", ["__init__", "step", "step_many", "reset", "engage", "state", "set_state",
                                  "telemetry"])
def test_method_signatures_match_the_stub(stub, name):
    node = _stub_names(stub["Controller"].body)[name]
    assert _stub_params(node) == _runtime_params(getattr(_core.Controller, name))


def test_status_members_match_the_stub(stub):
    members = _stub_names(stub["Status"].body)
    assert set(_core.Status.__members__) == {n for n in _public(members) if n not in ("name", "value")}


def test_stub_and_marker_are_installed():
    files = {str(f) for f in importlib.metadata.files("aofc_rt") or ()}
    assert "aofc_rt/_core.pyi" in files
    assert "aofc_rt/studies/_r50_loop.pyi" in files
    assert "aofc_rt/py.typed" in files
