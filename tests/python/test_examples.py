"""The numbered examples in examples/ run as a user runs them, and say what they claim."""
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _run(name: str) -> str:
    res = subprocess.run([sys.executable, str(ROOT / "examples" / name)], capture_output=True, text=True,
                         timeout=300, cwd="/tmp")
    assert res.returncode == 0, res.stderr
    return res.stdout


def test_your_own_plant_example():
    out = _run("02_your_own_plant.py")
    line = r"(\w+) +elevator x([\d.]+): RMS\(y_rm - theta\) ([\d.]+) deg"
    rms = {(m[1], m[2]): float(m[3]) for m in re.finditer(line, out)}
    assert set(rms) == {("linear", "1.0"), ("linear", "0.6"), ("adaptive", "1.0"), ("adaptive", "0.6")}, out
    # The adaptive design tracks its reference model better than the linear one, more so on the
    # degraded elevator (docs/design-recipe.md).
    assert rms["adaptive", "1.0"] < rms["linear", "1.0"] and rms["adaptive", "0.6"] < rms["linear", "0.6"] / 1.5
