"""The generated C API under coverage: exported, compiled with clang and the coverage flags, and
driven by cross/traces.py's traces through cross/replay.c (docs/coverage.md).

The R-50 paper design is exported as ``r50`` (``--scalar double``) and replays every
``*_double.trc`` that ``traces.py write`` gives (the golden traces and the stress inputs); the
outputs of the traces that have a NumPy reference output are compared with it bit for bit. As
``r50f`` (``--scalar float``) it replays every ``*_float.trc``; with the composite and the
observer weight laws (``r50c``, ``r50o``) it replays ``r50``'s traces. The
stress streams that run on a variant of the design (``traces.STREAMS``: ``r50p``, the projection
bounds; ``r50a``, subnormal anchors) are exported under those names and replay their inputs. Each
generated ``NAME.cpp`` is built a second time with ``__SSE2__`` undefined: the code a core without
vector registers runs (no lanes; forward and update_W fused), which no other build here compiles;
it replays the same traces, against the same references. tests/coverage/no_vector_laws.cpp
runs on ``r50c``'s header without vector registers: the paper's and the composite law under one
instantiation, and V's scalar law. examples/flight/flight.c runs on the instrumented ``r50.o``
too: it writes the telemetry frames, which no trace does.
cross/ is only read. The profile goes where ``LLVM_PROFILE_FILE`` says (set by make coverage).

Usage::

    python tests/coverage/replay_capi.py OUT_DIR [--cc clang-19] [--cxx clang++-19]
"""
from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CROSS = ROOT / "cross"
COVERAGE_FLAGS = ["-fprofile-instr-generate", "-fcoverage-mapping", "-fcoverage-mcdc", "-fprofile-update=atomic"]
# cross/cross.mk's flags for the generated code: the project's, without contraction or fast-math.
FLAGS = ["-O2", "-ffp-contract=off", "-fno-fast-math", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow",
         "-Wconversion", "-Werror"]
# The code for cores without vector registers (a Cortex-M: no lanes, forward and update_W fused),
# built on this host: the same generated r50.cpp with __SSE2__ undefined.
NO_VECTOR_FLAGS = ("-U__SSE2__",)
# The paper design with the composite and the observer weight laws, by C API name.
LAWS = {"r50c": "composite", "r50o": "observer"}
# The variants' designs as traces.py writes them (OUT_DIR/stress/STEM.design), by C API name.
VARIANT_DESIGN = {"r50p": "projection", "r50a": "anchors_double"}


def _run(cmd: list, **kw) -> None:
    subprocess.run([str(c) for c in cmd], check=True, **kw)


def _traces_module():
    spec = importlib.util.spec_from_file_location("cross_traces", CROSS / "traces.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def build(design: Path, name: str, out: Path, cc: str, cxx: str, variant: str = "", extra: tuple = (),
          scalar: str = "double") -> Path:
    """Export a design as C API NAME (double) and link it with cross/replay.c into a replay program.

    Parameters
    ----------
    design : Path
        The design's text file.
    name : str
        The C API's name.
    out : Path
        The folder for the generated code (``gen/NAME``) and the program (``bin/NAME/replay``).
    cc, cxx : str
        The C and C++ compilers.
    variant : str
        Appended to the program's folder (``bin/NAME_VARIANT``): the same generated code built again.
    extra : tuple of str
        More flags for the generated code.
    scalar : str
        The C API's scalar, ``double`` or ``float``.

    Returns
    -------
    Path
        The replay program: ``replay TRACE OUT``.
    """
    gen, bindir = out / "gen" / name, out / "bin" / (f"{name}_{variant}" if variant else name)
    bindir.mkdir(parents=True, exist_ok=True)
    if not variant:
        _run([sys.executable, "-m", "aofc_rt.export", design, "--name", name, "--out", gen, "--scalar", scalar],
             stdout=subprocess.DEVNULL)
    api = [f"-I{gen}", f"-I{CROSS}", f"-DCROSS_HEADER=\"{name}.h\"", f"-DCROSS_NAME={name}"]
    _run([cxx, "-std=c++17", *FLAGS, *COVERAGE_FLAGS, *extra, f"-I{gen}", f"-I{ROOT / 'cpp/include'}", "-isystem",
          "/usr/include/eigen3", "-c", gen / f"{name}.cpp", "-o", bindir / f"{name}.o"])
    for src in ("replay", "linux_main"):  # the harness: not measured, so not instrumented
        _run([cc, "-std=c11", *FLAGS, *api, "-c", CROSS / f"{src}.c", "-o", bindir / f"{src}.o"])
    exe = bindir / "replay"
    _run([cxx, *COVERAGE_FLAGS, bindir / "linux_main.o", bindir / "replay.o", bindir / f"{name}.o", "-lm", "-o", exe])
    return exe


def main(argv: list[str] | None = None) -> int:
    """Export, build and replay; exit status 1 if a replay fails or differs from its reference.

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
    ap.add_argument("out", type=Path)
    ap.add_argument("--cc", default="clang-19")
    ap.add_argument("--cxx", default="clang++-19")
    a = ap.parse_args(argv)
    out = a.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    from aofc_rt import r50

    design = out / "r50.design"
    r50.paper_design().save_text(str(design))
    traces = out / "traces"
    _run([sys.executable, CROSS / "traces.py", "write", traces], cwd="/tmp", stdout=subprocess.DEVNULL)
    tr = _traces_module()
    runs: dict[str, list[Path]] = {
        "r50": sorted(traces.glob("*_double.trc")) + sorted(traces.glob("stress/*_double.trc"))}
    # The float C API (its own name: the row of its generated file in the table) on the float traces.
    runs["r50f"] = sorted(traces.glob("*_float.trc")) + sorted(traces.glob("stress/*_float.trc"))
    designs = {"r50": design, "r50f": design}
    # The paper design with the other two weight laws (the Δ_h filter and estimate), on r50's traces.
    for api, law in LAWS.items():
        designs[api] = out / f"{api}.design"
        r50.paper_design(adaptation=law).save_text(str(designs[api]))
        runs[api] = runs["r50"]
    for _stream, trace, api in tr.STREAMS:
        if api == "r50":
            continue
        if api not in VARIANT_DESIGN:
            print(f"replay_capi: traces.STREAMS names C API {api!r}, not in VARIANT_DESIGN", file=sys.stderr)
            return 1
        designs[api] = traces / "stress" / f"{VARIANT_DESIGN[api]}.design"
        runs.setdefault(api, []).append(traces / "stress" / f"{trace}_double.trc")
    rc = 0
    builds = [(api, "", ()) for api in runs] + [(api, "novec", NO_VECTOR_FLAGS) for api in runs]
    for api, variant, extra in builds:
        files = runs[api]
        exe = build(designs[api], api, out, a.cc, a.cxx, variant, extra, "float" if api == "r50f" else "double")
        label = f"{api}_{variant}" if variant else api
        for trc in files:
            result = out / "out" / label / (trc.stem + ".out")
            result.parent.mkdir(parents=True, exist_ok=True)
            _run([exe, trc, result])
            golden = traces / "python" / (trc.stem + ".out")
            if api == "r50" and trc.parent == traces and golden.exists():
                if subprocess.run([sys.executable, CROSS / "traces.py", "compare", golden, result]).returncode:
                    rc = 1
        print(f"replay_capi: {label}: {len(files)} traces replayed")
    # tests/coverage/no_vector_laws.cpp on r50c's header, without vector registers: the paper's and
    # the composite law in one instantiation, V's scalar law with mixed anchors.
    laws_exe = out / "bin" / "r50c_novec" / "no_vector_laws"
    _run([a.cxx, "-std=c++17", *FLAGS, *COVERAGE_FLAGS, *NO_VECTOR_FLAGS, f"-I{out / 'gen' / 'r50c'}",
          f"-I{ROOT / 'cpp/include'}", "-isystem", "/usr/include/eigen3", '-DCOV_HPP="r50c.hpp"', "-DCOV_NAME=r50c",
          ROOT / "tests/coverage/no_vector_laws.cpp", "-o", laws_exe])
    if subprocess.run([laws_exe]).returncode:
        rc = 1
    # examples/flight/flight.c on the instrumented r50.o: the telemetry frames (frame.hpp), which
    # no trace writes; its log decoded by aofc_rt.telemetry.
    bindir = out / "bin" / "r50"
    _run([a.cc, "-std=c11", *FLAGS, f"-I{out / 'gen' / 'r50'}", "-c", ROOT / "examples/flight/flight.c",
          "-o", bindir / "flight.o"])
    _run([a.cxx, *COVERAGE_FLAGS, bindir / "flight.o", bindir / "r50.o", "-lm", "-o", bindir / "flight"])
    _run([bindir / "flight", out / "out" / "telemetry.bin"], stdout=subprocess.DEVNULL)
    from aofc_rt import telemetry

    frames = telemetry.decode((out / "out" / "telemetry.bin").read_bytes())
    print(f"replay_capi: flight: {len(frames)} telemetry frames")
    print(f"replay_capi: {time.monotonic() - t0:.1f} s")
    return rc


if __name__ == "__main__":
    sys.exit(main())
