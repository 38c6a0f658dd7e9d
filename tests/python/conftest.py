import importlib
import importlib.util
import os
import sys
import threading

import numpy as np
import pytest


def bits(x) -> np.ndarray:
    """Raw IEEE-754 bits of a float64 array or scalar: equality here is bit-for-bit."""
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64)).view(np.uint64)


# AOFC_POISON=1 (make test-python-debug, make test-python-sanitize): before any test module is
# imported, NumPy's data allocator becomes tests/python/poison (freed buffers filled with 0x41, no
# small-buffer cache), so a read through a dangling pointer into a freed array shows up as
# 2261634.5098039214 or, under ASan, as heap-use-after-free. AOFC_POISON_PATH: the directory holding
# aofc_poison*.so (or the .so itself); without it, aofc_poison must be importable from sys.path.
POISON = os.environ.get("AOFC_POISON", "")


def _load_poison():
    path = os.environ.get("AOFC_POISON_PATH", "")
    if path and os.path.isfile(path):
        spec = importlib.util.spec_from_file_location("aofc_poison", path)
        if spec is None or spec.loader is None:
            raise ImportError(f"AOFC_POISON_PATH={path}: not an extension module")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        sys.modules["aofc_poison"] = module
        return module
    if path:
        if not os.path.isdir(path):
            raise ImportError(f"AOFC_POISON_PATH={path}: no such file or directory")
        sys.path.insert(0, path)
    return importlib.import_module("aofc_poison")


if POISON not in ("", "0", "1"):
    raise RuntimeError(f"AOFC_POISON={POISON!r}: must be 1 (install the poisoning allocator) or 0/unset")
if POISON == "1":
    try:
        aofc_poison = _load_poison()
        aofc_poison.install()
    except Exception as exc:
        raise RuntimeError(
            f"AOFC_POISON=1 but the poisoning NumPy allocator could not be installed "
            f"(AOFC_POISON_PATH={os.environ.get('AOFC_POISON_PATH', '')!r}; build it with "
            f"cmake -DAOFC_PYTHON_MODULE=ON, target aofc_poison): {exc!r}"
        ) from exc

    # NumPy's handler is a context variable and a new thread starts in an empty context (Python < 3.14):
    # a one-shot profile hook installs the handler in every thread the threading module starts.
    def _install_in_thread(frame, event, arg):
        sys.setprofile(None)
        aofc_poison.install()

    threading.setprofile(_install_in_thread)


def pytest_report_header(config):
    lines = []
    if POISON == "1":
        mod = sys.modules["aofc_poison"]
        lines.append(f"numpy allocator: {mod.NAME} from {mod.__file__} (quarantine: {mod.quarantined()})")
    try:
        from aofc_rt import _core

        lines.append(f"aofc_rt._core: {_core.__file__}")
    except ImportError as exc:
        lines.append(f"aofc_rt._core: not importable ({exc})")
    lines.append(f"PYTHONMALLOC={os.environ.get('PYTHONMALLOC', '')}")
    return lines


# Designs that several test files share (imported in the fixtures: conftest itself runs before the
# module under test is chosen).
@pytest.fixture(scope="module")
def design():
    """The paper's R-50 design."""
    from aofc_rt import r50
    return r50.paper_design()


@pytest.fixture(scope="module")
def wide():
    """Dimensions with every state non-empty: r = 4, n_c = 1, two ȳ."""
    from aofc_rt.design import random_design
    return random_design(np.random.default_rng(11), 4, 1, 2, 6, 3)


# Under the poisoning allocator (make test-python-debug, make test-python-sanitize) the point is the
# compiled module's memory: these files run only the generator and compilers and programs of their
# own in subprocesses (the examples too), so the plain pytest run covers them and the allocator runs
# skip them.
NO_CORE_IN_PROCESS = {"test_c_api_names.py", "test_c_api_storage.py", "test_examples.py", "test_fmi_headers.py"}


def pytest_collection_modifyitems(config, items):
    if POISON != "1":
        return
    skip = pytest.mark.skip(reason="no compiled code in this process: the plain pytest run covers it")
    for item in items:
        if item.path.name in NO_CORE_IN_PROCESS:
            item.add_marker(skip)
