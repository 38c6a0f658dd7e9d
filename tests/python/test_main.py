"""``python -m aofc_rt``: the include flags and the CMake package of an installed aofc_rt, used by a
C++ build and by a CMake project of its own (find_package(aofc) and aofc_generate)."""
import os
import shutil
import subprocess
import sys

import pytest

from aofc_rt import r50
from aofc_rt.__main__ import cmake_dir, include_dirs, main


def _run(*args):
    return subprocess.run([sys.executable, "-m", "aofc_rt", *args], capture_output=True, text=True, cwd="/tmp")


def test_include_flags_name_the_core_and_eigen():
    res = _run("--include")
    assert res.returncode == 0, res.stderr
    core, eigen = include_dirs()
    assert res.stdout.split() == [f"-I{core}", "-isystem", str(eigen)]
    assert (core / "aofc" / "aofc.hpp").is_file() and (eigen / "Eigen" / "Core").is_file()


def test_missing_eigen_is_a_one_line_error(monkeypatch, capsys):
    monkeypatch.setenv("EIGEN3_INCLUDE_DIR", "/nonexistent")
    assert main(["--include"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("python -m aofc_rt: Eigen 3 not found") and err.count("\n") == 1


@pytest.mark.slow
def test_cmake_project_builds_against_the_installed_package(tmp_path):
    d = cmake_dir()
    if d is None:
        pytest.skip("aofc_rt runs from a source tree here: its CMake package is installed with the wheel")
    cmake = shutil.which("cmake", path=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""))
    if cmake is None:
        pytest.skip("no cmake")
    r50.paper_design().save_text(str(tmp_path / "r50.design"))
    (tmp_path / "flight.c").write_text(
        '#include "r50.h"\nint main(void) { static r50_t c; if (r50_init(&c) != r50_OK) return 1;\n'
        '  r50_real ybar[r50_N_YBAR] = {0.0}; r50_real u = r50_step(&c, 0.1, 0.0, ybar);\n'
        '  return u == u ? 0 : 2; }\n')
    (tmp_path / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.18)\nproject(flight C CXX)\nfind_package(aofc REQUIRED)\n"
        "aofc_generate(r50 ${CMAKE_CURRENT_SOURCE_DIR}/r50.design)\n"
        "add_executable(flight flight.c)\ntarget_link_libraries(flight PRIVATE r50)\n")
    env = {**os.environ, "AOFC_PYTHON": sys.executable}
    env.pop("LD_PRELOAD", None)
    build = tmp_path / "build"
    for cmd in ([cmake, "-S", str(tmp_path), "-B", str(build), f"-Daofc_DIR={d}"], [cmake, "--build", str(build)]):
        res = subprocess.run(cmd, capture_output=True, text=True, env=env)
        assert res.returncode == 0, res.stdout + res.stderr
    assert subprocess.run([str(build / "flight")]).returncode == 0
