"""Per-block test data from the NumPy reference (tests/cpp/test_blocks.cpp checks the C++ blocks
against it bit for bit, each block on its own): random inputs, each block's outputs.
    python block_data.py TEST_BLOCKS WORKDIR     (writes the data, then runs the C++ test on it)
"""
import pathlib
import subprocess
import sys

import numpy as np

from aofc_rt import r50, validation
from aofc_rt import reference as ref
from aofc_rt.design import random_design


def _line(name, x):
    a = np.atleast_1d(np.asarray(x, dtype=np.float64)).ravel()
    return f"{name} {a.size} " + " ".join(repr(float(v)) for v in a)


def records(design, rng, n):
    p = validation.validate(design)
    g = design
    out = []
    for _ in range(n):
        x_rm, y_com, v_h = rng.normal(0, 0.5, g.r), float(rng.normal(0, 0.5)), float(rng.normal(0, 0.5))
        d = ref.reference_model_derivative(p, x_rm, y_com)
        out.append(["block reference_model", _line("x_rm", x_rm), _line("y_com", y_com), _line("v_h", v_h),
                    _line("derivative", d), _line("v_rm", ref.v_rm(p, x_rm, d)),
                    _line("update", ref.reference_model_update(p, x_rm, y_com, v_h))])
        eta, e_m = rng.normal(0, 0.5, g.n_c), rng.normal(0, 0.5, g.n_m)
        out.append(["block compensator", _line("eta", eta), _line("e_m", e_m),
                    _line("output", ref.compensator_output(p, eta, e_m)), _line("update", ref.compensator_update(p, eta, e_m))])
        E_hat = rng.normal(0, 0.5, g.n_e)
        z = ref.observer_z(e_m, eta)
        out.append(["block observer", _line("e_m", e_m), _line("eta", eta), _line("E_hat", E_hat), _line("z", z),
                    _line("update", ref.observer_update(p, E_hat, z))])
        v_hist, y_hist, y = rng.normal(0, 0.5, g.len_v_hist), rng.normal(0, 0.5, g.len_y_hist), float(rng.normal(0, 0.5))
        W, V = rng.normal(0, 0.5, g.n2 + 1), rng.normal(0, 0.5, (g.n_mu, g.n2))
        mu = ref.nn_input(p, g, v_hist, y_hist, y)
        zz, sig, v_ad = ref.nn_forward(p, W, V, mu)
        W_new, V_new = ref.nn_update(p, W, V, mu, zz, sig, E_hat)
        out.append(["block nn", _line("v_hist", v_hist), _line("y_hist", y_hist), _line("y", y), _line("W", W),
                    _line("V", V), _line("E_hat", E_hat), _line("mu", mu), _line("z", zz), _line("sig", sig),
                    _line("v_ad", v_ad), _line("W_new", W_new), _line("V_new", V_new)])
        v, ybar = float(rng.normal(0, 0.5)), rng.normal(0, 0.5, g.n_ybar)
        out.append(["block inversion", _line("v", v), _line("y", y), _line("ybar", ybar),
                    _line("command", ref.inversion_command(p, v, y, ybar))])
        u_hist, u_cmd = rng.normal(0, 0.2, g.act_delay), float(rng.normal(0, 0.2))
        u_hat = float(rng.uniform(-1, 1) * float(p["act_pos"]))
        u_del = ref.actuator_model_delayed_command(p, u_hist, u_cmd)
        out.append(["block actuator_model", _line("u_hist", u_hist), _line("u_cmd", u_cmd), _line("u_hat", u_hat),
                    _line("delayed", u_del), _line("update", ref.actuator_model_update(p, u_hat, u_del)),
                    _line("hedge", ref.actuator_model_hedge(p, u_cmd, u_hat))])
    return out


def main(tool: str, work: str) -> int:
    out = pathlib.Path(work)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(15)
    designs = {"r50": r50.paper_design(), "wide": random_design(np.random.default_rng(11), 4, 1, 2, 6, 3)}
    args = [tool]
    for name, design in designs.items():
        design.save_text(out / f"{name}.design")
        with open(out / f"{name}.blocks", "w", encoding="ascii") as f:
            for rec in records(design, rng, 40):
                f.write("\n".join(rec) + "\n\n")
        args += [str(out / f"{name}.design"), str(out / f"{name}.blocks")]
    return subprocess.run(args, check=False).returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
