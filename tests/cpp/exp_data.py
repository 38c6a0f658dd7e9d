"""Test data for tests/cpp/test_exp.cpp: points of the sigmoid's range [-40, 40] (and the clamp and
NaN), the exact exp there to 40 digits (decimal, as double-double hi + lo), and the reference's
det_exp. The C++ test checks det_exp<double> equals the reference bit for bit, and measures the ulps
of det_exp<double> and det_exp<float> against the exact values.
    python exp_data.py TEST_EXP WORKDIR     (writes the data, then runs the C++ test on it)
"""
import decimal
import pathlib
import subprocess
import sys

import numpy as np

from aofc_rt.reference import det_exp

decimal.getcontext().prec = 40


def exact(x: float) -> tuple[float, float]:
    e = decimal.Decimal(x).exp()
    hi = float(e)
    return hi, float(e - decimal.Decimal(hi))


def points(n: int) -> np.ndarray:
    rng = np.random.default_rng(79)
    edges = [0.0, -0.0, 40.0, -40.0, 5e-324, -5e-324, 1e-300, 0.5 * np.log(2), -0.5 * np.log(2)]
    near = [k * np.log(2) + d for k in range(-58, 58) for d in (-1e-12, 0.0, 1e-12)]   # where k changes
    return np.concatenate([edges, near, np.linspace(-40, 40, 4001), rng.uniform(-40, 40, n)])


def main(tool: str, work: str) -> int:
    out = pathlib.Path(work)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "exp.data"
    with open(path, "w", encoding="ascii") as f:
        for x in points(20000):
            x = float(x)
            hi, lo = exact(x)
            # float: the exact exp of x rounded to float first (the float step's argument)
            xf = float(np.float32(x))
            hf, lf = exact(xf)
            f.write(f"{x.hex()} {hi.hex()} {lo.hex()} {det_exp(x).hex()} {xf.hex()} {hf.hex()} {lf.hex()}\n")
        for x in (-1000.0, 1000.0, float("nan")):   # the clamp, and NaN passing through
            f.write(f"{x.hex()} nan nan {det_exp(x).hex()} nan nan nan\n")
    return subprocess.run([tool, str(path)], check=False).returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
