"""The generated C API's storage promise (NAME.h): storage aligned below NAME_STORAGE_ALIGN is
refused with NAME_E_MISALIGNED, not faulted on; storage without the magic word (zeroed, 0xFF,
damaged) is refused and left as it was; a byte copy of a live controller is taken for it, as NAME.h
says; NULL pointers handed to a live controller change nothing. tests/export/c_api_edges.c checks
each, built as a flight project builds it (the project's flags, with and without -DNDEBUG) and
under UBSan (a misaligned access or a load through a bad pointer aborts)."""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from aofc_rt import export, r50

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "tests" / "export"
INCLUDE = ROOT / "cpp" / "include"
EIGEN = Path("/usr/include/eigen3")
WARN = ["-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion", "-Werror"]
CXXFLAGS = ["-std=c++17", *WARN, "-ffp-contract=off", "-fno-fast-math", "-fno-exceptions", "-fno-rtti", "-O2"]


def _run(cmd, cwd) -> subprocess.CompletedProcess:
    p = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True)
    assert p.returncode == 0, f"{' '.join(map(str, cmd))}\n{p.stdout}\n{p.stderr}"
    return p


@pytest.fixture(scope="module", params=["plain", pytest.param("ubsan", marks=pytest.mark.slow)])
def edges(request, tmp_path_factory) -> Path:
    """The edge program on the R-50 design's generated API (ubsan: both sides under
    -fsanitize=undefined, stopping at the first report)."""
    work = tmp_path_factory.mktemp(f"c_api_edges_{request.param}")
    export.write(r50.paper_design(), "r50", work / "gen")
    san = ["-fsanitize=undefined", "-fno-sanitize-recover=all"] if request.param == "ubsan" else []
    inc = ["-I", work / "gen", "-I", INCLUDE, "-isystem", EIGEN]
    _run(["g++", *CXXFLAGS, *san, *inc, "-c", work / "gen" / "r50.cpp", "-o", "api.o"], work)
    _run(["gcc", "-std=c11", *WARN, "-O2", *san, "-DAOFC_NAME=r50", '-DAOFC_HEADER="r50.h"', "-I", work / "gen",
          "-c", SRC / "c_api_edges.c", "-o", "edges.o"], work)
    _run(["g++", *san, "edges.o", "api.o", "-o", "edges", "-lm"], work)
    return work / "edges"


@pytest.mark.req("CAPI-REFUSE-MISALIGNED", "CAPI-REFUSE-NO-MAGIC", "CAPI-REFUSE-NULL", "GUARD-NOT-INITIALISED",
                 "NOEXCEPT")
def test_storage_edges_are_refused_and_left_alone(edges):
    p = subprocess.run([str(edges)], capture_output=True, text=True)
    assert p.returncode == 0, f"exit {p.returncode}\n{p.stdout}\n{p.stderr}"
    assert p.stdout == "c_api_edges: ok\n" and p.stderr == ""


@pytest.mark.req("CAPI-REFUSE-MISALIGNED", "CAPI-REFUSE-NO-MAGIC")
def test_header_documents_the_alignment_and_what_is_detected():
    h = export.generate(r50.paper_design(), "r50")["r50.h"]
    assert "#define r50_STORAGE_ALIGN 16" in h
    assert re.search(r"#define r50_E_MISALIGNED \(-2\) +/\* storage not aligned to r50_STORAGE_ALIGN bytes \*/", h)
    assert "r50_t must be aligned to r50_STORAGE_ALIGN (16) bytes" in h
    # What is told apart, and what is not, in so many words.
    assert "storage whose first 4 bytes are not\n   the magic word r50_init writes there" in h
    assert "Not detected: storage that still holds an\n   earlier r50_init's bytes" in h
    codes = [int(v) for v in re.findall(r"#define r50_E_\w+ \(?(-?\d+)\)?", h)]
    assert len(codes) == len(set(codes)) == 7, "each return code its own value"


@pytest.mark.parametrize("ndebug", [False, True], ids=["assertions", "NDEBUG"])
def test_generated_code_pulls_in_no_assert_either_way(tmp_path, ndebug):
    """NAME.cpp switches Eigen's assertions off itself: with or without -DNDEBUG its object file
    references no assert, printf, abort or allocation function."""
    export.write(r50.paper_design(), "r50", tmp_path / "gen")
    _run(["g++", *CXXFLAGS, *(["-DNDEBUG"] if ndebug else []), "-I", tmp_path / "gen", "-I", INCLUDE,
          "-isystem", EIGEN, "-c", tmp_path / "gen" / "r50.cpp", "-o", "api.o"], tmp_path)
    undefined = _run(["nm", "-u", "--format=just-symbols", "api.o"], tmp_path).stdout.split()
    bad = [s for s in undefined if re.search(r"assert|printf|puts|abort|malloc|calloc|realloc|free\b|_Znw|_Zna|fwrite",
                                              s)]
    assert bad == [], bad
