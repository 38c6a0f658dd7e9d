"""The project's FMI declarations (fmu_template/fmi2_decl.h, fmi3_decl.h) agree with the standard's
headers, as fmpy ships them: each wrapper, compiled with the FMU's own flags (-Wall -Wextra ...
-Werror), compiles against the standard's fmi2Functions.h / fmi3Functions.h in place of the
project's header (a definition whose signature disagrees with the standard's prototype is an error)
and gives the same object file byte for byte (a type of another size or signedness, a constant of
another value or a function left unexported would change the code or the symbol table); and the
functions the project's header declares are the wrapper's, all of them the standard's (FMI 3: all of
the standard's).
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import fmpy
import pytest

from aofc_rt import c_api, fmu, r50

TEMPLATE = Path(fmu.__file__).resolve().parent / "fmu_template"
STANDARD = Path(fmpy.__file__).resolve().parent / "c-code"  # the standard's headers, as fmpy ships them


def _standard_functions(fmi: int) -> set[str]:
    text = (STANDARD / f"fmi{fmi}Functions.h").read_text()
    return set(re.findall(rf"^\s*FMI{fmi}_Export\s+\w+TYPE\s+(fmi{fmi}\w+);", text, re.M))


def _declared_functions(fmi: int) -> set[str]:
    """The functions fmiX_decl.h declares (the FMI 3 accessors through its macro, by type)."""
    text = (TEMPLATE / f"fmi{fmi}_decl.h").read_text()
    names = set(re.findall(rf"AOFC_FMI{fmi}_API\s[^;(]*?\b(fmi{fmi}\w+)\(", text))
    for t in re.findall(rf"^AOFC_FMI{fmi}_ACCESS\((\w+)\)", text, re.M):
        names |= {f"fmi{fmi}Get{t}", f"fmi{fmi}Set{t}"}
    return names


def _compile(src_dir: Path, gen: Path, fmi: int, obj: Path, includes: list[Path]) -> None:
    # The source named relatively from its own folder: the object records the name it was given.
    cmd = [os.environ.get("CC", "gcc"), *fmu.CFLAGS, "-I", str(gen), *(f"-I{d}" for d in includes), "-c",
           f"fmi{fmi}_cs.c", "-o", str(obj)]
    p = subprocess.run(cmd, cwd=src_dir, capture_output=True, text=True)
    assert p.returncode == 0, f"{' '.join(cmd)}\n{p.stdout}{p.stderr}"


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """The R-50 design's C API and, per FMI version, the wrapper's configuration header."""
    root = tmp_path_factory.mktemp("fmi_headers")
    design = r50.paper_design()
    for fname, text in c_api.generate(design, "r50").items():
        (root / fname).write_text(text)
    for fmi in (2, 3):
        (root / f"cfg{fmi}").mkdir()
        (root / f"cfg{fmi}" / "aofc_fmu_config.h").write_text(fmu._config_h(design, "r50", fmi))
    return root


@pytest.mark.parametrize("fmi", [2, 3])
def test_wrapper_builds_the_same_against_the_standards_headers(generated, tmp_path, fmi):
    assert (STANDARD / f"fmi{fmi}Functions.h").is_file(), STANDARD
    ours, theirs = tmp_path / "ours", tmp_path / "standard"
    for d in (ours, theirs):
        d.mkdir()
        for f in (f"fmi{fmi}_cs.c", "fmu_common.h", "fmu_state.h", "fmu_log.h"):
            shutil.copy(TEMPLATE / f, d / f)
    shutil.copy(TEMPLATE / f"fmi{fmi}_decl.h", ours)
    # The wrapper includes "fmiX_decl.h" from its own folder: there, the standard's header instead.
    (theirs / f"fmi{fmi}_decl.h").write_text(f"#include <fmi{fmi}Functions.h>\n")
    cfg = generated / f"cfg{fmi}"
    _compile(ours, generated, fmi, ours / "w.o", [cfg])
    _compile(theirs, generated, fmi, theirs / "w.o", [cfg, STANDARD])
    assert (ours / "w.o").read_bytes() == (theirs / "w.o").read_bytes(), \
        f"fmi{fmi}_cs.c compiles to other code against fmi{fmi}_decl.h than against the standard's headers"

    nm = subprocess.run(["nm", "--defined-only", str(ours / "w.o")], capture_output=True, text=True, check=True)
    defined = {line.split()[2] for line in nm.stdout.splitlines() if line.split()[1] == "T"}
    declared = _declared_functions(fmi)
    assert declared == defined, (declared ^ defined)
    standard = _standard_functions(fmi)
    assert declared <= standard, declared - standard
    if fmi == 3:  # fmpy looks up every function of FMI 3, model exchange and scheduled execution too
        assert declared == standard and len(declared) == 75
    else:
        assert len(declared) == 34  # co-simulation and the common functions

