"""python run_poisoned.py SCRIPT [ARGS...]: installs the poisoning NumPy allocator (aofc_poison, from
AOFC_POISON_PATH or sys.path), then runs SCRIPT as __main__ with sys.argv = [SCRIPT, ARGS...].
make test-python-sanitize runs the atheris target tests/fuzz/fuzz_python.py through it.

As in tests/python/test_poison.py: AOFC_EXPECT_CORE=PREFIX requires the aofc_rt._core that SCRIPT
will import to be under PREFIX (checked without importing aofc_rt, which atheris instruments), and
AOFC_EXPECT_ASAN=1 requires an ASan runtime in the process."""
import ctypes
import glob
import importlib.util
import os
import runpy
import sys
import threading

if len(sys.argv) < 2:
    sys.exit(__doc__)

path = os.environ.get("AOFC_POISON_PATH", "")
if path:
    sys.path.insert(0, path if os.path.isdir(path) else os.path.dirname(path))
import aofc_poison  # noqa: E402  (fails loudly if it is not there)

aofc_poison.install()
threading.setprofile(lambda *_: (sys.setprofile(None), aofc_poison.install()))  # threads too (see conftest.py)
if path:
    del sys.path[0]

script = sys.argv[1]
sys.argv = sys.argv[1:]
sys.path[0] = os.path.dirname(os.path.abspath(script))  # as `python SCRIPT` would have it

expect = os.environ.get("AOFC_EXPECT_CORE", "")
if expect:
    spec = importlib.util.find_spec("aofc_rt")
    cores = [] if spec is None else glob.glob(os.path.join(spec.submodule_search_locations[0], "_core.*.so"))
    prefix = os.path.join(os.path.realpath(expect), "") if os.path.isdir(expect) else os.path.realpath(expect)
    if len(cores) != 1 or not os.path.realpath(cores[0]).startswith(prefix):
        sys.exit(f"run_poisoned: aofc_rt._core would be {cores}, not under AOFC_EXPECT_CORE={expect}")
    print(f"run_poisoned: aofc_rt._core = {cores[0]} -> {os.path.realpath(cores[0])}", file=sys.stderr)
if os.environ.get("AOFC_EXPECT_ASAN") == "1" and not hasattr(ctypes.CDLL(None), "__asan_init"):
    sys.exit("run_poisoned: AOFC_EXPECT_ASAN=1 but no ASan runtime is loaded")
print(f"run_poisoned: numpy allocator {aofc_poison.NAME} (quarantine: {aofc_poison.quarantined()})", file=sys.stderr)

runpy.run_path(script, run_name="__main__")
