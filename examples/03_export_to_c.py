"""Export to C: a design as C source for flight software, checked bit for bit against aofc_rt.Controller.

aofc_rt.export.write turns a design into three files: NAME.hpp (the parameters as constant data),
NAME.h (a C API: caller-owned storage NAME_t, NAME_init, NAME_step, no heap) and NAME.cpp (its
implementation over the C++ core). Here a small C program reads recorded inputs (one sample a line:
y_com, y, ybar), steps the generated controller and prints each command; the same inputs through
aofc_rt.Controller in Python give the same commands to the last bit.

Needs gcc and g++ (or CC and CXX) and Eigen's headers (Debian: libeigen3-dev); without them the
example says so and stops.

Run: python examples/03_export_to_c.py
"""
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile

from aofc_rt import Controller, export, r50, sim

# A C program a flight computer might run: here the timer and the sensors are a file on stdin.
# Numbers go in and out as C99 hexadecimal floats (%a, Python's float.hex): exact, no rounding.
MAIN_C = r"""
#include <stdio.h>
#include <stdlib.h>
#include "r50.h"

static r50_t ctl;  /* the controller's storage: static, no heap */

int main(void) {
    char line[256];
    if (r50_init(&ctl) != r50_OK) return 1;
    while (fgets(line, sizeof line, stdin)) {
        char *p = line;
        r50_real y_com = strtod(p, &p), y = strtod(p, &p), ybar[r50_N_YBAR];
        for (int i = 0; i < r50_N_YBAR; ++i) ybar[i] = strtod(p, &p);
        printf("%a\n", r50_step(&ctl, y_com, y, ybar));
    }
    return 0;
}
"""


def skip(why):
    print(f"skipped: {why}")
    sys.exit(0)


cc, cxx = os.environ.get("CC", "gcc"), os.environ.get("CXX", "g++")
if not (shutil.which(cc) and shutil.which(cxx)):
    skip(f"no C/C++ compiler ({cc}, {cxx}); install gcc and g++ or set CC and CXX")
# The include flags the generated code needs: the core's headers (shipped in the package) and Eigen.
flags = subprocess.run([sys.executable, "-m", "aofc_rt", "--include"], capture_output=True, text=True)
if flags.returncode != 0:
    skip(flags.stderr.strip())
include = flags.stdout.split()

design = r50.paper_design()
# Inputs worth checking: 3 s of the closed loop on the R-50 (the paper's first step), recorded.
rec = sim.run(design, duration=3.0)
inputs = list(zip(rec["y_com"], rec["y"], rec["ybar"][:, 0]))

with tempfile.TemporaryDirectory(prefix="aofc_example_") as tmp:
    work = pathlib.Path(tmp)
    paths = export.write(design, "r50", work)
    print("generated:", ", ".join(f"{pathlib.Path(p).name} ({pathlib.Path(p).stat().st_size} bytes)"
                                  for p in paths))
    (work / "main.c").write_text(MAIN_C)
    # The C API's implementation is C++17 (the core is header-only C++); the program is plain C.
    # -ffp-contract=off: no fused multiply-adds, so the bits match the Python module's on any CPU.
    cxxflags = ["-std=c++17", "-O2", "-ffp-contract=off", "-fno-exceptions", "-fno-rtti"]
    for cmd in ([cxx, *cxxflags, *include, "-c", "r50.cpp", "-o", "r50.o"],
                [cc, "-std=c11", "-O2", "-Wall", "-Wextra", "-c", "main.c", "-o", "main.o"],
                [cxx, "main.o", "r50.o", "-lm", "-o", "flight"]):
        subprocess.run(cmd, cwd=work, check=True)
    stdin = "".join(" ".join(float(x).hex() for x in row) + "\n" for row in inputs)
    run = subprocess.run([str(work / "flight")], input=stdin, capture_output=True, text=True, check=True)
    u_c = [float.fromhex(s) for s in run.stdout.split()]

# The same inputs through the Python module's C++ controller.
ctl = Controller(design)
u_py = [ctl.step(y_com, y, [q]) for y_com, y, q in inputs]

same = sum(a.hex() == b.hex() for a, b in zip(u_c, u_py))
print(f"C program: {len(u_c)} steps, last u_cmd {u_c[-1]!r} rad, max |u_cmd| {max(map(abs, u_c)):.6f} rad")
print(f"aofc_rt.Controller: {len(u_py)} steps, last u_cmd {u_py[-1]!r} rad")
print(f"bit for bit: {same} of {len(u_py)} commands identical")
if same != len(u_py) or len(u_c) != len(u_py):
    sys.exit("the C program and aofc_rt.Controller differ")
