"""sim.run on a plant written here: the harness is generic over sim.Plant, and the library apart from r50."""
import ast
import dataclasses
import math
import pathlib

import numpy as np
import pytest
import scipy.linalg
from conftest import bits

import aofc_rt
from aofc_rt import instantiations, metrics, sim
from aofc_rt.design import make, random_design
from aofc_rt.reference import Status


class DoubleIntegrator:
    """y'' = b δ - c ẏ with δ = u clipped to ±pos_limit and held over dt (exact); measures y and ẏ.

    b and c are unknown to the controller (it models y'' = d_r u): the inversion error is
    Δ = (y'' - d_r u) / b0 (eq. 10 with a = 0, eq. 15).
    """

    def __init__(self, dt, b=2.0, c=0.5, pos_limit=5.0):
        self.dt, self.b, self.c, self.pos_limit = dt, b, c, pos_limit
        M = np.zeros((3, 3))
        M[:2, :2], M[:2, 2] = [[0.0, 1.0], [0.0, -c]], [0.0, b]
        F = scipy.linalg.expm(M * dt)
        self._Phi, self._Gam = F[:2, :2], F[:2, 2]
        self.x = np.zeros(2)
        self.delta = 0.0                      # optional: actuator position, column "delta"

    def _clip(self, u):
        return min(max(float(u), -self.pos_limit), self.pos_limit)

    @property
    def y(self):
        return float(self.x[0]), [float(self.x[1])]

    def step(self, u):
        self.delta = self._clip(u)
        self.x = self._Phi @ self.x + self._Gam * self.delta
        return self.y

    def inversion_error(self, u, design):     # optional: column "Delta"
        ydd = self.b * self._clip(u) - self.c * self.x[1]
        return (ydd - design.info["d_r"] * u) / float(design.params["b0"])


class Named(DoubleIntegrator):
    output_names = ("position", "velocity")


DIMS = (2, 1, 1, 3, 4)        # r = 2, a first-order compensator, ȳ = ẏ


def di_design(b=2.0, **kw):
    """PD on [e, ė] plus a leaky integral of e, the reference model y_RM'' = 16 (y_com - y_RM) - 7.2 y_RM'."""
    args = dict(rate_hz=100.0, r=2, b0=1.0, a=[0.0, 0.0], inv_c=[1.0, 0.0, 0.0], inv_cbar=[[0.0], [1.0], [0.0]],
                d_r=0.7 * b, d_r_true=b, rm_den=[16.0, 7.2], rm_num=16.0, C_e=[[1.0, 0.0], [0.0, 1.0]],
                A_c=[[-1.0]], B_c=[[1.0, 0.0]], c_c=[-2.0], d_c=[25.0, 8.0],
                n1=3, n2=4, a_sigma=[2.0, 1.5, 1.0, 0.5], gamma_W=20.0, gamma_V=5.0, k_sigma=1.0,
                act_tau=0.01, act_delay=0, act_rate=1e3, act_pos=5.0)
    args.update(kw)
    return make(**args)


def command(t):
    return 0.0 if t < 0.5 else (1.0 if t < 5.0 else -0.5)


def test_the_dimensions_are_an_instantiation():
    assert DIMS in instantiations() and di_design().dims == DIMS


@pytest.fixture(scope="module")
def runs():
    d = di_design()
    return d, {b: sim.run(d, backend=b, duration=10.0, command=command, plant=DoubleIntegrator(d.dt))
               for b in ("cpp", "reference")}


def test_both_backends_bit_identical(runs):
    _, out = runs
    a, b = out["cpp"], out["reference"]
    assert set(a) == set(b) == set(sim.KEYS) | set(sim.OPTIONAL_KEYS)
    for key in a:
        assert a[key].shape == b[key].shape and np.array_equal(bits(a[key]), bits(b[key])), key
    n = len(a["t"])
    assert n == 1000 and a["ybar"].shape == (n, 1) and a["W"].shape == (n, 5) and a["V"].shape == (n, 5, 4)


def test_it_tracks(runs):
    d, out = runs
    o = out["cpp"]
    assert np.all(o["status"] == Status.OK) and not metrics.diverged(o)
    assert np.max(np.abs(o["v_ad"])) > 1e-3                          # the NN is in the loop
    # Settled at the end of each hold, and close to the reference model throughout.
    for t_end, level in ((5.0, 1.0), (10.0, -0.5)):
        k = int(round(t_end / d.dt)) - 1
        assert abs(o["y"][k] - level) < 0.01, (t_end, o["y"][k])
    assert metrics.rms_tracking_error(o, "y_rm") < 0.02               # of steps of 1 and 1.5
    assert max(metrics.residual_oscillation(o)) < 1e-3
    assert metrics.limit_fraction(o, d) < 0.1                         # limits from the design (act_pos)


@pytest.mark.req("EQ-10")
def test_columns_are_aligned(runs):
    # b0 (v + Δ) = y'' (eq. 10) with v, Δ, δ_cmd and ẏ of the same row: the harness records
    # each sample's signals together.
    d, out = runs
    o = out["cpp"]
    ydd = 2.0 * np.clip(o["delta_cmd"], -5.0, 5.0) - 0.5 * o["ybar"][:, 0]
    np.testing.assert_allclose(float(d.params["b0"]) * (o["v"] + o["Delta"]), ydd, rtol=1e-9, atol=1e-9)
    # δ is read before the plant's step: the position the previous command set.
    assert o["delta"][0] == 0.0 and np.array_equal(o["delta"][1:], np.clip(o["delta_cmd"][:-1], -5.0, 5.0))


def test_output_names_alias_the_columns():
    d = di_design()
    out = sim.run(d, duration=1.0, command=command, plant=Named(d.dt))
    assert out["position"] is out["y"] and np.array_equal(out["velocity"], out["ybar"][:, 0])
    ref = sim.run(d, duration=1.0, command=command, plant=DoubleIntegrator(d.dt))
    assert np.array_equal(bits(ref["y"]), bits(out["y"]))


class FirstOrder:
    """y' = -y + u with nothing but the required members, and no ȳ (n_ybar = 0)."""

    def __init__(self, dt):
        self.dt, self._a = dt, math.exp(-dt)
        self.x = 0.0

    @property
    def y(self):
        return self.x, ()

    def step(self, u):
        self.x = self._a * self.x + (1.0 - self._a) * u
        return self.y


def test_a_minimal_plant_gives_the_generic_columns_only():
    dims = (1, 0, 0, 2, 3)
    assert dims in instantiations()
    d = random_design(np.random.default_rng(3), *dims)
    a = sim.run(d, backend="cpp", duration=2.0, command=lambda t: 0.2 * (t > 0.3), plant=FirstOrder(d.dt))
    b = sim.run(d, backend="reference", duration=2.0, command=lambda t: 0.2 * (t > 0.3), plant=FirstOrder(d.dt))
    assert set(a) == set(b) == set(sim.KEYS)
    assert a["ybar"].shape == (len(a["t"]), 0)
    for key in a:
        assert np.array_equal(bits(a[key]), bits(b[key])), key
    assert isinstance(FirstOrder(0.01), sim.Plant) and not isinstance(object(), sim.Plant)
    with pytest.raises(KeyError):
        metrics.limit_fraction(a, d)                                   # no actuator position recorded
    assert metrics.summary(a, d)["limit_fraction"] is None


def test_refusals():
    d = di_design()
    with pytest.raises(ValueError, match="^plant: required"):
        sim.run(d, duration=1.0, command=command)                     # a design from make names no plant
    with pytest.raises(ValueError, match="^command: required"):
        sim.run(d, duration=1.0, plant=DoubleIntegrator(d.dt))
    with pytest.raises(ValueError, match="^plant.dt"):
        sim.run(d, duration=1.0, command=command, plant=DoubleIntegrator(2 * d.dt))
    with pytest.raises(TypeError, match="T_D"):
        sim.run(d, duration=1.0, command=command, plant=DoubleIntegrator(d.dt), T_D=0.0)
    with pytest.raises(TypeError, match="^plant: must have"):
        sim.run(d, duration=1.0, command=command, plant=object())
    with pytest.raises(ValueError, match="^plant: ybar has 0 values"):
        sim.run(d, duration=1.0, command=command, plant=FirstOrder(d.dt))
    bad = DoubleIntegrator(d.dt)
    bad.output_names = ("y", "v")
    with pytest.raises(ValueError, match="^plant.output_names"):
        sim.run(d, duration=1.0, command=command, plant=bad)


def test_the_design_names_its_default_plant_and_command():
    # The harness's defaults come from design.info (r50.paper_design records them), not from sim.
    g = di_design()
    d = dataclasses.replace(g, info={**g.info, "plant": DoubleIntegrator, "command": command})
    a = sim.run(d, duration=1.0)
    b = sim.run(d, duration=1.0, command=command, plant=DoubleIntegrator(d.dt))
    assert all(np.array_equal(bits(a[k]), bits(b[k])) for k in a)
    c = sim.run(d, duration=1.0, c=3.0)                               # plant keyword arguments
    assert not np.array_equal(a["y"], c["y"])


def test_nothing_outside_r50_imports_r50():
    root = pathlib.Path(aofc_rt.__file__).parent
    # The demo (`python -m aofc_rt.demo`) flies the paper's design on the R-50 plant.
    forwarders = {root / "demo.py"}
    # The studies on top: r50 itself, campaign (Monte Carlo campaigns of the R-50 loop) and studies.
    studies = {root / "r50", root / "campaign", root / "studies"}
    checked = 0
    for path in root.rglob("*.py"):
        if studies & set(path.parents) or path in forwarders:
            continue
        checked += 1
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""] + [f"{node.module or ''}.{a.name}" for a in node.names]
            else:
                continue
            assert not any("r50" in n.split(".") for n in names), f"{path.name} imports {names}"
    assert checked >= 5                                             # __init__, design, reference, sim, metrics


@pytest.mark.req("EQ-51")
def test_unhedged_reference_model_is_the_transfer_function_sampled_before_the_step():
    """y_rm_unhedged[k] is the unhedged model y_RM^(r) = -Σ α_i y_RM^(i) + rm_num y_com (ZOH, from
    zero) at sample k, before that sample's command acts: written here from rm_den/rm_num, not Phi_rm."""
    import scipy.signal

    from aofc_rt import r50
    g = r50.paper_design()
    out = sim.run(g, backend="cpp", duration=3.0)
    r, a = g.r, g.params["rm_a"]
    A = np.diag(np.ones(r - 1), 1)
    A[-1] = -a                                          # y_RM^(r) = -Σ α_i y_RM^(i) + ...
    B = np.zeros((r, 1))
    B[-1, 0] = float(g.params["rm_b"])
    C = np.eye(1, r)
    Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete((A, B, C, np.zeros((1, 1))), g.dt, method="zoh")
    _, y_ref, _ = scipy.signal.dlsim((Ad, Bd, Cd, Dd, g.dt), out["y_com"])
    assert np.max(np.abs(out["y_com"])) > 0.1          # the command moves within the run
    np.testing.assert_allclose(out["y_rm_unhedged"], y_ref[:, 0], rtol=0, atol=1e-9)


def test_run_reads_y_exactly_once_and_delta_once_a_sample():
    # A plant that counts its reads: y once before the first step (sim.Plant's contract), delta once
    # per sample, after the controller's step.
    import math as _m

    from aofc_rt import r50

    class Counting:
        output_names = ("theta", "q")

        def __init__(self, dt):
            self.inner, self.dt = r50.Plant(dt), dt
            self.y_reads = self.delta_reads = 0

        @property
        def y(self):
            self.y_reads += 1
            return self.inner.y

        @property
        def delta(self):
            self.delta_reads += 1
            return self.inner.delta

        def step(self, u):
            return self.inner.step(u)

    d = r50.paper_design()
    p = Counting(d.dt)
    out = sim.run(d, plant=p, duration=0.1, command=lambda t: 0.01)
    assert p.y_reads == 1 and p.delta_reads == len(out["t"]) == round(0.1 / d.dt)
    assert _m.isfinite(float(out["delta"][-1]))
