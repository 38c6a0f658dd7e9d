"""The numbered examples in examples/ run as a user runs them, and say what they claim.

Each runs in its own interpreter from /tmp (so nothing of the source tree is imported by accident
but what PYTHONPATH names, as the sanitizer runs set it) and its output is read for measured
numbers, not only a zero exit status. The examples that compile C++ (03, 04) or run a campaign
(05) are slow.
"""
import os
import pathlib
import re
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
NUMBERED = sorted(p.name for p in (ROOT / "examples").glob("[0-9][0-9]_*.py"))


def _run(name: str) -> str:
    # The environment passes through: PYTHONPATH, and in the sanitizer runs the preloaded runtime the
    # sanitized _core needs (the examples then run under it too).
    res = subprocess.run([sys.executable, str(ROOT / "examples" / name)], capture_output=True, text=True,
                         timeout=300, cwd="/tmp")
    assert res.returncode == 0, f"{name} exited {res.returncode}\n{res.stdout}\n{res.stderr}"
    if res.stdout.startswith("skipped:"):
        # Only for want of a compiler or Eigen: with them, a skip hides a broken example.
        assert not (shutil.which("gcc") and shutil.which("g++") and os.path.isdir("/usr/include/eigen3")), res.stdout
        pytest.skip(f"{name}: {res.stdout.strip()}")
    return res.stdout


def _numbers(pattern: str, out: str) -> dict:
    return {m[1]: [float(x) for x in m.groups()[1:]] for m in re.finditer(pattern, out)}


def test_every_numbered_example_has_a_test():
    tested = {n for n in re.findall(r'_run\("(\d\d_\w+\.py)"\)', pathlib.Path(__file__).read_text())}
    assert NUMBERED and set(NUMBERED) == tested, (NUMBERED, tested)


def test_design_and_fly_example():
    out = _run("01_design_and_fly.py")
    assert "(r, n_c, n_ybar, n1, n2) = (3, 0, 1, 5, 5)" in out, out
    assert re.search(r"u_cmd -?\d+\.\d{4} deg", out), out
    line = (r"(\w+) *: RMS\(y_rm - theta\) ([\d.]+) deg \(([\d.]+) away from steps\), residual oscillation ([\d.]+) "
            r"deg p2p, actuator on a limit ([\d.]+) %.*rise ([\d.]+) s, max \|W\| ([\d.]+)")
    m = _numbers(line, out)
    assert set(m) == {"linear", "adaptive"}, out
    lin, ada = m["linear"], m["adaptive"]
    # The NN takes out most of the residual oscillation the linear design leaves on the mismodelled
    # plant, and keeps the actuator off its limits more; the linear design has no weights.
    assert ada[2] < lin[2] / 3 and ada[3] < lin[3] / 2, out
    assert lin[5] == 0 and 0 < ada[5] < 20, out
    assert all(0 < x < 10 for x in (*lin[:3], *ada[:3])) and 0 < ada[4] < 1, out


def test_your_own_plant_example():
    out = _run("02_your_own_plant.py")
    line = r"(\w+) +elevator x([\d.]+): RMS\(y_rm - theta\) ([\d.]+) deg"
    rms = {(m[1], m[2]): float(m[3]) for m in re.finditer(line, out)}
    assert set(rms) == {("linear", "1.0"), ("linear", "0.6"), ("adaptive", "1.0"), ("adaptive", "0.6")}, out
    # The adaptive design tracks its reference model better than the linear one, more so on the
    # degraded elevator (docs/design-recipe.md).
    assert rms["adaptive", "1.0"] < rms["linear", "1.0"] and rms["adaptive", "0.6"] < rms["linear", "0.6"] / 1.5


def _bit_for_bit(out: str, n: int) -> None:
    m = re.search(r"bit for bit: (\d+) of (\d+) commands identical", out)
    assert m and int(m[1]) == int(m[2]) == n, out
    last = re.findall(r"last u_cmd (-?[\d.e+-]+) rad", out)
    assert len(last) == 2 and last[0] == last[1] and float(last[0]) != 0, out


@pytest.mark.slow
def test_export_to_c_example():
    out = _run("03_export_to_c.py")
    assert re.search(r"generated: r50\.hpp \(\d+ bytes\), r50\.h \(\d+ bytes\), r50\.cpp \(\d+ bytes\)", out), out
    _bit_for_bit(out, 600)                      # 3 s at 200 Hz
    peak = float(re.search(r"max \|u_cmd\| ([\d.]+) rad", out)[1])
    assert 0.01 < peak < 1, out


@pytest.mark.slow
def test_fmu_example():
    out = _run("04_fmu.py")
    built = r"built r50\.fmu \(\d+ bytes\): FMI 2\.0, step 0\.005 s, inputs \['y_com', 'y', 'ybar_1'"
    assert re.search(built, out), out
    _bit_for_bit(out, 1200)                     # 6 s at 200 Hz
    m = re.search(r"peak theta ([\d.]+) deg, theta at 6 s (-?[\d.]+) deg", out)
    # The paper's 10° step, then back to 0 at 4 s: the loop follows it (with some overshoot).
    assert m and 8 < float(m[1]) < 15 and abs(float(m[2])) < 3, out


@pytest.mark.slow
def test_campaign_example():
    pytest.importorskip("pyarrow")
    out = _run("05_campaign.py")
    assert re.search(r"ran 40 cases in 4 tasks", out) and "resumed: 0 cases left to run" in out, out
    line = (r"(\w+) *: 20 cases, states \{'stable': (\d+), 'oscillating': (\d+), 'diverged': (\d+), "
            r"'infeasible': (\d+)\}")
    states = _numbers(line, out)
    assert set(states) == {"paper", "tuned"} and all(sum(v) == 20 for v in states.values()), out
    rms = _numbers(r"(\w+) *: 20 cases.*RMS tracking error median ([\d.]+) deg, max ([\d.]+) deg", out)
    # The tuned design tracks better than the paper's on the same helicopters (examples/campaigns/r50.toml).
    assert 0 < rms["tuned"][0] < rms["paper"][0] < 5 and rms["tuned"][0] <= rms["tuned"][1], out
    assert re.search(r"^\| paper \| 20 \| [\d.]+ % \[", out, re.M) and re.search(r"^\| tuned \| 20 \|", out, re.M), out
