"""Controls for the memory-checking runs (make test-python-debug, make test-python-sanitize): they
fail if the poisoning NumPy allocator or the sanitized _core the run asked for is not in use, so
those runs cannot silently test something else."""
import os
import sys

import numpy as np
import pytest

try:
    from numpy._core.multiarray import get_handler_name
except ImportError:  # NumPy < 2
    from numpy.core.multiarray import get_handler_name

POISON = os.environ.get("AOFC_POISON") == "1"
EXPECT_CORE = os.environ.get("AOFC_EXPECT_CORE", "")


@pytest.mark.skipif(not POISON, reason="AOFC_POISON=1 not set")
def test_poison_allocator_is_numpys_handler():
    poison = sys.modules["aofc_poison"]
    assert get_handler_name() == poison.NAME == "aofc_poison"
    before = poison.stats()
    a = np.arange(7.0) + 1.0  # allocated, then its operand freed, through the handler
    assert get_handler_name(a) == "aofc_poison"
    del a
    after = poison.stats()
    assert after[0] > before[0] and after[1] > before[1], (before, after)
    assert poison.BYTE == 0x41
    assert np.frombuffer(bytes([poison.BYTE]) * 8, dtype=np.float64)[0] == 2261634.5098039214


@pytest.mark.skipif(not POISON, reason="AOFC_POISON=1 not set")
def test_threads_use_the_poison_allocator_too():
    import threading

    names = []
    t = threading.Thread(target=lambda: names.append((get_handler_name(), get_handler_name(np.ones(3)))))
    t.start()
    t.join()
    assert names == [("aofc_poison", "aofc_poison")]


@pytest.mark.skipif(not POISON, reason="AOFC_POISON=1 not set")
def test_arrays_from_the_binding_use_the_poison_allocator():
    from aofc_rt import Controller, r50

    st = Controller(r50.paper_design()).state()
    assert {get_handler_name(v) for v in st.values()} == {"aofc_poison"}


@pytest.mark.skipif(not EXPECT_CORE, reason="AOFC_EXPECT_CORE not set")
def test_core_is_the_expected_build():
    from aofc_rt import _core

    prefix = os.path.realpath(EXPECT_CORE)
    if os.path.isdir(prefix):
        prefix = os.path.join(prefix, "")
    assert os.path.realpath(_core.__file__).startswith(prefix), (_core.__file__, EXPECT_CORE)


@pytest.mark.skipif(os.environ.get("AOFC_EXPECT_ASAN") != "1", reason="AOFC_EXPECT_ASAN=1 not set")
def test_core_is_instrumented_and_asan_is_loaded():
    import ctypes

    from aofc_rt import _core

    with open(os.path.realpath(_core.__file__), "rb") as f:
        image = f.read()
    assert b"__asan_report_load8" in image and b"__ubsan_handle_" in image, _core.__file__
    assert hasattr(ctypes.CDLL(None), "__asan_init"), "no ASan runtime in the process"
