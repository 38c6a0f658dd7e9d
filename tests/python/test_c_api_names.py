"""Export names (aofc_rt.export's NAME): every name that would collide in the generated code is
refused with a message saying why; the names next to them are accepted, and their generated C API
compiles in a C and a C++ program that include the whole C library (C11 and GNU modes, POSIX); the
generated files honour the umask."""
from __future__ import annotations

import contextlib
import io
import os
import re
import shutil
import stat
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from aofc_rt import c_api, export, r50

ROOT = Path(__file__).resolve().parents[2]
INCLUDE = ROOT / "cpp" / "include"
EIGEN = Path("/usr/include/eigen3")
WARN = ["-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion", "-Werror"]

# The C11 headers, then the POSIX ones a flight program on Linux may include with them.
C_HEADERS = ("assert complex ctype errno fenv float inttypes iso646 limits locale math setjmp signal stdalign stdarg "
             "stdatomic stdbool stddef stdint stdio stdlib stdnoreturn string tgmath threads time uchar wchar "
             "wctype").split()
POSIX_HEADERS = ("unistd fcntl pthread sched poll dirent strings sysexits sys/types sys/stat sys/wait "
                 "sys/select").split()

# (name, what the message must say): names a bare identifier check lets through that break the build, one per rule.
REFUSED = [
    ("errno", "C library"), ("printf", "C library"), ("size", "size_t"), ("int32", "stdint"), ("api", "generated"),
    ("AOFC", "core's or Eigen's macros"), ("linux", "predefine"), ("unix", "predefine"), ("assert", "C library"),
    ("EOF", "C library"), ("stdin", "C library"), ("timespec", "C library"), ("mode", "mode_t"), ("stack", "stack_t"),
    ("id", "id_t"), ("thrd", "thrd_t"), ("T", "generated"), ("Ctl", "generated"), ("get", "generated"),
    ("aofc", "generated"), ("std", "generated"), ("Eigen", "generated"), ("main", "generated"), ("NULL", "generated"),
    ("int", "keyword"), ("class", "keyword"), ("_Bool", "keyword"), ("typeof", "keyword"), ("char8_t", "keyword"),
    ("_x", "reserved"), ("_Upper", "reserved"), ("__x", "reserved"), ("a__b", "reserved"), ("x__", "reserved"),
    ("E2BIG", "errno.h"), ("EKF", "errno.h"), ("SIGINT", "signal.h"), ("SIGMA", "signal.h"), ("SIG", "macro prefix"),
    ("INT8", "stdint"), ("uint64", "stdint"), ("integrator", "stdint"), ("PRId64", "inttypes"),
    ("PRIx32x", "inttypes"), ("SIZE_MAX", "C library"), ("R50_MAX", "limits.h"), ("FLT_MAX", "C library"),
    ("LC_ALL", "C library"), ("LC_X", "C library macro"), ("atomic_init", "C library"), ("atomic_x", "C library"),
    ("Math", "shadow"), ("stdint", "shadow"), ("pthread", "pthread_t"), ("CLOCK_X", "POSIX"), ("FD_X", "POSIX"),
    ("sa_x", "POSIX"), ("EIGEN", "core's or Eigen's macros"), ("AOFC_X", "core's or Eigen's macros"),
    ("EIGEN_X", "core's or Eigen's macros"), ("R", "R_OK, a name of the C library"), ("F", "F_OK"),
    ("ssize", "ssize_t"), ("i386", "predefine"), ("sync", "C library"), ("O_X", "POSIX"), ("DIR", "C library"),
]

# Accepted, next to the refused ones: each is generated and compiled below.
EDGE = ["r50", "x", "t", "Int", "Printf", "size2", "linux2", "aofc2", "aofc_r50", "Aofc", "Api", "Z9", "data",
        "params", "Traits", "dt", "p", "k", "out", "Controller", "E", "main2", "Eigen2", "Get", "tool", "isr", "SIGx",
        "R50_MAXx"]


def _cli(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = export.main([str(a) for a in args])
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def design_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("names") / "r50.design"
    r50.paper_design().save_text(path)
    return path


@pytest.mark.parametrize("name,why", REFUSED, ids=[n for n, _ in REFUSED])
@pytest.mark.req("CAPI-REFUSE-NAME")
def test_colliding_name_is_refused_saying_why(design_file, tmp_path, name, why):
    with pytest.raises(ValueError, match=rf"^name: {re.escape(repr(name))} .*{re.escape(why)}"):
        export.generate(r50.paper_design(), name)
    rc, out, err = _cli(design_file, "--name", name, "--out", tmp_path / "out")
    assert rc == 1 and out == "" and err.count("\n") == 1, err
    assert err.startswith(f"aofc_rt.export: error: name: {name!r} ") and why in err, err
    assert not (tmp_path / "out").exists()


def test_suffix_list_is_what_the_generated_files_use():
    files = export.generate(r50.paper_design(), "zq")
    used = set().union(*(re.findall(r"\bzq_(\w+)", text) for text in files.values()))
    assert used == {g[len("zq_"):] for g in c_api._generated("zq")}


def test_edge_names_are_accepted():
    d = r50.paper_design()
    for name in EDGE:
        assert sorted(export.generate(d, name)) == sorted(f"{name}.{x}" for x in ("cpp", "h", "hpp")), name


# ---- the C library's names, as this machine's compilers and headers declare them -------------------
def _have(tool: str) -> bool:
    return shutil.which(tool) is not None


def _all_headers(tmp_path: Path, posix: bool) -> Path:
    src = tmp_path / f"all{'_posix' if posix else ''}.c"
    src.write_text("".join(f"#include <{h}.h>\n" for h in C_HEADERS + (POSIX_HEADERS if posix else [])))
    return src


def _library_names(tmp_path: Path, std: str, posix: bool) -> dict[str, set[str]]:
    """The names (not starting with _) the headers define as macros, declare as functions, or
    declare as struct, union or enum tags, enumerators and typedefs, by gcc's own account."""
    src = _all_headers(tmp_path, posix)
    run = dict(capture_output=True, text=True, check=True, cwd=tmp_path)
    macros = subprocess.run(["gcc", f"-std={std}", "-dM", "-E", str(src)], **run).stdout
    names = {"macro": {m.group(1) for m in re.finditer(r"^#define (\w+)", macros, re.M)}}
    aux = tmp_path / f"aux_{std}_{posix}.txt"
    subprocess.run(["gcc", f"-std={std}", "-fsyntax-only", f"-aux-info={aux}", str(src)], **run)
    names["function"] = set()
    for line in aux.read_text().splitlines():
        head, _, decl = line.partition("*/")
        if decl and str(src) not in head:
            m = re.search(r"(\w+) \((?!\*)", decl)
            if m:
                names["function"].add(m.group(1))
    pre = subprocess.run(["gcc", f"-std={std}", "-E", "-P", str(src)], **run).stdout
    names["tag"] = set(re.findall(r"\b(?:struct|union|enum)\s+(\w+)", pre))
    names["typedef"] = set(re.findall(r"\btypedef\b[^;{]*?\b(\w+)\s*(?:\[[^\]]*\])?\s*;", pre))
    names["typedef"] |= set(re.findall(r"\}\s*(\w+)\s*;", pre))
    names["enumerator"] = set()
    for body in re.findall(r"\benum\b[^{;]*\{([^}]*)\}", pre):
        names["enumerator"] |= set(re.findall(r"\b(\w+)\s*(?:=[^,]*)?(?:,|$)", body))
    return {k: {n for n in v if not n.startswith("_") and not n[0].isdigit()} for k, v in names.items()}


@pytest.mark.skipif(not _have("gcc"), reason="needs gcc")
@pytest.mark.parametrize("std,posix", [("c11", False), ("gnu11", True)], ids=["C11", "GNU+POSIX"])
@pytest.mark.req("CAPI-REFUSE-NAME")
def test_every_c_library_name_is_refused(tmp_path, std, posix):
    """Every macro, function, tag, enumerator and typedef of the headers is refused as NAME, and so
    is X where the headers have X_t (NAME_t would be it)."""
    names = _library_names(tmp_path, std, posix)
    assert len(names["macro"]) > 600 and len(names["function"]) > 450, {k: len(v) for k, v in names.items()}
    accepted = {}
    for kind, found in names.items():
        for n in sorted(found):
            name = n[:-2] if kind == "typedef" and n.endswith("_t") and len(n) > 2 else n
            if c_api._refusal(name) is None:
                accepted.setdefault(kind, []).append(n)
    assert accepted == {}, accepted


@pytest.mark.parametrize("cc", ["gcc", "g++", "clang-14", "arm-none-eabi-gcc", "aarch64-linux-gnu-gcc",
                                "arm-linux-gnueabihf-gcc"])
@pytest.mark.req("CAPI-REFUSE-NAME")
def test_predefined_macros_are_refused(tmp_path, cc):
    if not _have(cc):
        pytest.skip(f"{cc} not installed")
    lang = "c++" if cc == "g++" else "c"
    out = subprocess.run([cc, "-std=gnu++17" if lang == "c++" else "-std=gnu11", "-dM", "-E", "-x", lang, "-"],
                         input="", capture_output=True, text=True, check=True).stdout
    names = {m.group(1) for m in re.finditer(r"^#define ([A-Za-z]\w*)", out, re.M)}
    assert [n for n in sorted(names) if c_api._refusal(n) is None] == []


# ---- the accepted names compile ----------------------------------------------------------------
_C_MAIN = """
static {n}_t {n}_ctl;
static int run_{n}(void) {{
    {n}_real yb[{n}_N_YBAR > 0 ? {n}_N_YBAR : 1] = {{0}};
    {n}_checkpoint_t k;
    unsigned char fr[{n}_FRAME_BYTES];
    if ({n}_init(&{n}_ctl) != {n}_OK) return 1;
    for (int i = 0; i < 20; ++i) (void){n}_step(&{n}_ctl, 0.1, 0.0, yb);
    if ({n}_status(&{n}_ctl) != {n}_STATUS_OK || {n}_save(&{n}_ctl, &k) != {n}_OK) return 2;
    return {n}_frame(&{n}_ctl, 0u, fr, sizeof fr) == {n}_FRAME_BYTES ? 0 : 3;
}}
"""


@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("AOFC_POISON") == "1",
                    reason="compiles C and C++ only: the plain pytest run covers it, the allocator runs add nothing")
def test_edge_names_compile_in_c_and_cpp_programs(tmp_path):
    """Each accepted edge name: NAME.cpp compiled with the project's warnings; one C program (C11, and
    GNU C with the POSIX headers) and one C++ program (GNU C++17 with every C and C++ header) include
    every NAME.h (and NAME.hpp), are linked with every NAME.o and run each controller."""
    d = r50.paper_design()
    for n in EDGE:
        export.write(d, n, tmp_path / "gen")
    inc = ["-I", str(tmp_path / "gen"), "-I", str(INCLUDE), "-isystem", str(EIGEN)]

    def compile_api(n):
        return subprocess.run(["g++", "-std=c++17", *WARN, "-O0", "-fno-exceptions", "-fno-rtti", *inc, "-c",
                               str(tmp_path / "gen" / f"{n}.cpp"), "-o", str(tmp_path / f"{n}.o")],
                              capture_output=True, text=True)

    with ThreadPoolExecutor(max_workers=2) as pool:
        results = dict(zip(EDGE, pool.map(compile_api, EDGE)))
    assert {n: r.stderr for n, r in results.items() if r.returncode} == {}
    objs = [str(tmp_path / f"{n}.o") for n in EDGE]
    calls = " || ".join(f"run_{n}()" for n in EDGE)
    body = "".join(_C_MAIN.format(n=n) for n in EDGE) + f"int main(void) {{ return ({calls}) ? 1 : 0; }}\n"
    for std, posix in (("c11", False), ("gnu11", True)):
        src = tmp_path / f"consumer_{std}.c"
        src.write_text("".join(f"#include <{h}.h>\n" for h in C_HEADERS + (POSIX_HEADERS if posix else []))
                       + "".join(f'#include "{n}.h"\n' for n in EDGE) + body)
        exe = tmp_path / f"consumer_{std}"
        p = subprocess.run(["gcc", f"-std={std}", *WARN, "-I", str(tmp_path / "gen"), "-c", str(src), "-o",
                            f"{exe}.o"], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        p = subprocess.run(["g++", f"{exe}.o", *objs, "-o", str(exe), "-lm"], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        assert subprocess.run([str(exe)]).returncode == 0, std
    src = tmp_path / "consumer.cpp"
    src.write_text("#include <bits/stdc++.h>\n" + "".join(f"#include <{h}.h>\n" for h in POSIX_HEADERS)
                   + "#include <aofc/aofc.hpp>\n" + "".join(f'#include "{n}.h"\n#include "{n}.hpp"\n' for n in EDGE)
                   + "int main() {\n" + "".join(
                       f"    {{ static aofc::Controller<{n}::Traits> c; static {n}_t api_;\n"
                       "      const double yb[1] = {0.0};\n"
                       f"      {n}::Traits::VecNYB v; v.setZero();\n"
                       f"      if (c.init({n}::params()).result != aofc::Result::kOk || {n}_init(&api_) != {n}_OK) "
                       "return 1;\n"
                       f"      if (c.step(0.1, 0.0, v) != {n}_step(&api_, 0.1, 0.0, yb)) return 2; }}\n" for n in EDGE)
                   + "    return 0;\n}\n")
    p = subprocess.run(["g++", "-std=gnu++17", *WARN, "-O0", *inc, str(src), *objs, "-o", str(tmp_path / "cxx")],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert subprocess.run([str(tmp_path / "cxx")]).returncode == 0


def test_generated_files_honour_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        paths = export.write(r50.paper_design(), "r50", tmp_path / "a")
        assert {stat.S_IMODE(os.stat(p).st_mode) for p in paths} == {0o644}
        os.umask(0o077)
        paths = export.write(r50.paper_design(), "r50", tmp_path / "b")
        assert {stat.S_IMODE(os.stat(p).st_mode) for p in paths} == {0o600}
    finally:
        os.umask(old)
    assert sorted(os.listdir(tmp_path / "a")) == ["r50.cpp", "r50.h", "r50.hpp"], "no temporary file left"
