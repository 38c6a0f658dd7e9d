"""The ``>>>`` examples in the library's docstrings run and print what they show.

One test per module of the installed (or PYTHONPATH's) ``aofc_rt``: every public module and
subpackage, found on disk, less ``aofc_rt.studies`` (studies built on the library, not its API)
and private modules (a name component with one leading underscore). A module that does not import
because an optional dependency is missing (jsbsim, pyarrow, dask, ...) is skipped, naming it; one
that fails to import for any other reason fails. Each failing example is reported with its file,
line and object, the expected and the actual output.

The examples run with ELLIPSIS and NORMALIZE_WHITESPACE (``...`` in an expected output matches
anything; line breaks in printed arrays do not matter), in a fresh temporary working directory,
under pytest's warning filters (a warning raised by an example fails it).
"""
from __future__ import annotations

import doctest
import importlib
import importlib.util
import io
import os
import pkgutil

import pytest

PACKAGE = "aofc_rt"
EXCLUDED = ("aofc_rt.studies",)
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _private(name: str) -> bool:
    return any(part.startswith("_") and not part.startswith("__") for part in name.split("."))


def _excluded(name: str) -> bool:
    return _private(name) or any(name == e or name.startswith(e + ".") for e in EXCLUDED)


def _modules() -> list[str]:
    """The package's modules from its folders (nothing imported: find_spec of a top-level package
    reads the path only), so that collection needs no optional dependency."""
    spec = importlib.util.find_spec(PACKAGE)
    assert spec is not None and spec.submodule_search_locations, f"{PACKAGE} is not importable"
    found = [PACKAGE]

    def walk(paths, prefix):
        for info in pkgutil.iter_modules(paths, prefix):
            if _excluded(info.name):
                continue
            found.append(info.name)
            if info.ispkg:
                walk([os.path.join(p, info.name.rsplit(".", 1)[1]) for p in paths], info.name + ".")

    walk(list(spec.submodule_search_locations), PACKAGE + ".")
    return sorted(set(found))


MODULES = _modules()


def _import(name: str):
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        missing = exc.name or ""
        if missing and missing.split(".")[0] != PACKAGE:
            pytest.skip(f"{name}: optional dependency {missing} not installed ({exc})")
        raise


def test_the_modules_are_found():
    # The library's public modules, whatever else moves: a finder that lost them would pass vacuously.
    for name in ("aofc_rt.design", "aofc_rt.sim", "aofc_rt.metrics", "aofc_rt.export", "aofc_rt.fmu",
                 "aofc_rt.r50", "aofc_rt.campaign"):
        assert name in MODULES, MODULES
    assert not [m for m in MODULES if _excluded(m)], MODULES


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name, tmp_path, monkeypatch):
    module = _import(name)
    monkeypatch.chdir(tmp_path)                 # files an example writes land in a scratch folder
    monkeypatch.setenv("MPLBACKEND", "Agg")     # figures without a display
    tests = [t for t in doctest.DocTestFinder(exclude_empty=True).find(module, name) if t.examples]
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    report = io.StringIO()
    for test in sorted(tests, key=lambda t: (t.lineno or 0, t.name)):
        runner.run(test, out=report.write)
    assert runner.failures == 0, (f"{name}: {runner.failures} of {runner.tries} docstring examples failed\n"
                                  + report.getvalue())
