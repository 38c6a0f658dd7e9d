"""The compiled closed loop on sim.LinearPlant (aofc_rt.studies.linear_loop, cpp/studies/linear) gives
sim.run's bits in every column, for each law, with noise, bias, a degraded surface, a delay and the
actuator's limits, in batches; and refuses bad input naming the field."""
from __future__ import annotations

import ast
import copy
import doctest
import pathlib
import re

import numpy as np
import pytest
from conftest import bits

from aofc_rt import sim
from aofc_rt.design import Actuator, for_plant
from aofc_rt.studies import _linear_loop, linear_loop

STUB = pathlib.Path(__file__).resolve().parents[2] / "python" / "aofc_rt" / "studies" / "_linear_loop.pyi"
DT = 0.01
ACT = Actuator(tau=0.05, delay=0.01, rate=1.0, pos_min=-0.4, pos_max=0.3)


def short_period():
    """for_plant's example: x = [α, q, θ], outputs [θ, q]."""
    import scipy.signal
    return scipy.signal.StateSpace([[-1.2, 1.0, 0.0], [-6.0, -1.8, 0.0], [0.0, 1.0, 0.0]], [[0.0], [-9.0], [0.0]],
                                   [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]], [[0.0], [0.0]])


def pitch_rate():
    """x = [α, q], the output q alone: r = 2 with the actuator, n_ybar = 0."""
    import scipy.signal
    return scipy.signal.StateSpace([[-1.2, 1.0], [-6.0, -1.8]], [[0.0], [-9.0]], [[0.0, 1.0]], [[0.0]])


LAWS = {"observer": {}, "paper": {"adaptation": "paper"}, "fixed": {"adaptive": False}}


@pytest.fixture(scope="module")
def designs():
    return {name: for_plant(short_period(), ACT, 1 / DT, **kw) for name, kw in LAWS.items()}


def step_at(t0, amplitude):
    return lambda t: amplitude if t >= t0 else 0.0


def cases(design, duration=3.0):
    """Runs of one design: noise and bias at two seeds, a surface at 0.6, no delay, a step to the limits."""
    m = short_period()
    noisy = {"noise": (2e-3, 1e-2), "bias": (1e-3, -2e-3)}
    plants = [
        (sim.LinearPlant(m, ACT, DT, seed=1, **noisy), 0.05),
        (sim.LinearPlant(m, ACT, DT, seed=2, **noisy), 0.05),
        (sim.LinearPlant(m, ACT, DT, effectiveness=0.6, noise=(1e-3, 0.0), seed=3), 0.05),
        (sim.LinearPlant(m, Actuator(tau=0.05, rate=1.0, pos_min=-0.4, pos_max=0.3), DT), 0.05),
        (sim.LinearPlant(m, ACT, DT, substeps=7, bias=(0.0, 1e-3)), 1.0),       # the limits reached
    ]
    return [linear_loop.prepare(design, p, step_at(0.5, a), duration) for p, a in plants]


def assert_same_bits(a: dict, b: dict) -> None:
    assert set(b) >= set(sim.KEYS) | {"delta", "y_true"}
    assert "Delta" not in b and set(a) >= set(b), set(b) - set(a)
    for key in b:
        x, y = np.asarray(a[key], dtype=float), np.asarray(b[key], dtype=float)
        assert x.shape == y.shape, key
        assert not np.isnan(x).any(), key
        assert np.array_equal(bits(x), bits(y)), key


@pytest.mark.parametrize("law", list(LAWS))
def test_a_batch_gives_sim_run_bits_in_every_column(designs, law):
    runs = cases(designs[law])
    outs = linear_loop.fly(runs)
    assert len(outs) == len(runs)
    for r, out in zip(runs, outs):
        assert len(r.plant.truth) == 1                     # the caller's plants stay fresh
        ref = linear_loop.simulate(r)
        assert len(r.plant.truth) == 1
        assert_same_bits(out, ref)
        assert out["t"].shape == (r.n,) and out["ybar"].shape == (r.n, 1)
    adaptive = law != "fixed"
    assert (np.max(np.abs(outs[0]["v_ad"])) > 0) == adaptive            # the NN is in the loop where it adapts
    assert (np.max(np.abs(outs[0]["Delta_h_hat"])) > 0) == (law != "paper")   # the estimate where filtered
    # What the cases are for: noise and bias seen, the seeds differ, the surface at the limits.
    assert not np.array_equal(outs[0]["y"], outs[0]["y_true"])
    assert not np.array_equal(outs[0]["y"], outs[1]["y"])
    big = outs[4]["delta"]
    assert big.max() == ACT.pos_max or big.min() == ACT.pos_min
    assert np.max(np.abs(np.diff(big))) == pytest.approx(ACT.rate * DT, rel=1e-9)


def test_one_output_and_mixed_batches(designs):
    """A 2-state model measuring y alone (n_ybar = 0) beside the short period, an actuator without
    limits, batches with and without noise: grouped, in order."""
    d2 = for_plant(pitch_rate(), ACT, 1 / DT, integral=False, n1=4, n2=2, a_sigma=(1.0, 0.3))
    assert d2.dims == (2, 0, 0, 4, 2)
    one = [linear_loop.prepare(d2, sim.LinearPlant(pitch_rate(), ACT, DT, noise=1e-3, bias=2e-3, seed=s),
                               step_at(0.2, 0.1), 2.0) for s in (4, 5)]
    free = sim.LinearPlant(short_period(), Actuator(tau=0.08), DT)       # no limits: rate h and travel infinite
    runs = [one[0], *cases(designs["observer"], duration=1.5)[1:4], one[1],
            linear_loop.prepare(designs["observer"], free, step_at(0.2, 0.1), 1.5)]
    outs = linear_loop.fly(runs, batch=2)                 # noiseless batches too: no draws
    for r, out in zip(runs, outs):
        assert_same_bits(out, linear_loop.simulate(r))
    assert outs[0]["ybar"].shape == (200, 0) and outs[1]["ybar"].shape == (150, 1)
    assert np.max(np.abs(outs[0]["v_ad"])) > 0


def test_output_names_and_a_fresh_start_from_x0(designs):
    m = short_period()
    p = sim.LinearPlant(m, ACT, DT, x0=[0.01, -0.02, 0.03], noise=1e-3, seed=9, output_names=("theta", "q"))
    r = linear_loop.prepare(designs["observer"], p, step_at(0.3, 0.02), 1.0)
    out, ref = linear_loop.fly([r])[0], linear_loop.simulate(r)
    assert_same_bits(out, ref)
    assert {"theta", "q"} <= set(out) and out["y_true"][0] == 0.03


def test_the_comparison_sees_one_ulp(designs):
    """The bit comparison can fail: the plant's α one ulp off changes the compiled run."""
    r = cases(designs["observer"], duration=1.0)[0]
    ins = linear_loop.plant_inputs(r.plant)
    plant = {k: np.array([ins[k]], dtype=float) for k in linear_loop.PLANT_KEYS}
    plant["alpha"] = np.nextafter(plant["alpha"], 1.0)
    e = linear_loop.draws(r.plant, r.n)[None]
    res = _linear_loop.fly_linear([r.design], plant, np.asarray(r.y_com)[None], e)
    ref = linear_loop.simulate(r)
    assert not np.array_equal(bits(res["delta"][0]), bits(ref["delta"]))


def test_the_block_draw_is_the_successive_draws():
    """One (n, m) draw of the generator is n draws of m: what draws() relies on."""
    g, h = np.random.default_rng(11), np.random.default_rng(11)
    block = g.standard_normal((50, 3))
    rows = np.array([h.standard_normal(3) for _ in range(50)])
    assert np.array_equal(bits(block), bits(rows))
    p = sim.LinearPlant(short_period(), ACT, DT, noise=1e-3, seed=11)      # __init__ drew the first row
    assert np.array_equal(bits(linear_loop.draws(p, 4)), bits(np.random.default_rng(11).standard_normal((4, 2))[1:]))
    assert not linear_loop.draws(sim.LinearPlant(short_period(), ACT, DT), 3).any()


# ---- refusals ----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def compiled_inputs(designs):
    r = cases(designs["observer"], duration=0.5)[0]
    ins = linear_loop.plant_inputs(r.plant)
    plant = {k: np.array([ins[k]], dtype=float) for k in linear_loop.PLANT_KEYS}
    return r, plant, np.asarray(r.y_com, dtype=float)[None], linear_loop.draws(r.plant, r.n)[None]


def test_fly_refuses_runs_it_cannot_fly(designs):
    d = designs["observer"]
    good = cases(d, duration=0.5)[0]
    stepped = sim.LinearPlant(short_period(), ACT, DT)
    stepped.step(0.0)
    bad = [
        (TypeError, "plant: must be an aofc_rt.sim.LinearPlant", {"plant": object()}),
        (ValueError, "plant: must be fresh", {"plant": stepped}),
        (ValueError, "plant.dt", {"plant": sim.LinearPlant(short_period(), ACT, 0.02)}),
        (ValueError, r"y_com: has shape \(49,\)", {"y_com": good.y_com[:-1]}),
        (ValueError, "n: must be", {"n": 0, "y_com": good.y_com[:0]}),
    ]
    for exc, msg, change in bad:
        r = copy.copy(good)
        for k, v in change.items():
            setattr(r, k, v)
        with pytest.raises(exc, match=msg):
            linear_loop.fly([good, r])
        with pytest.raises(exc, match=msg):
            linear_loop.simulate(r)
    with pytest.raises(ValueError, match="batch"):
        linear_loop.fly([good], batch=0)
    assert linear_loop.fly([]) == []


def _with(plant, **change):
    out = dict(plant)
    out.update(change)
    return out


def test_the_compiled_loop_refuses_bad_input_naming_the_field(designs, compiled_inputs):
    r, plant, y_com, e = compiled_inputs
    d = r.design
    fly = _linear_loop.fly_linear
    n = y_com.shape[1]
    big = np.zeros((1, 33, 33))
    three = np.zeros((1, 3, 3))
    missing = {k: v for k, v in plant.items() if k != "G1"}
    two = {k: np.concatenate([v, v]) for k, v in plant.items()}
    nan = e.copy()
    nan[0, 3, 1] = np.nan
    refusals = [
        (ValueError, "designs: must hold at least one design", ([], plant, y_com[:0], None)),
        (TypeError, "designs must be aofc_rt.design.Design", ([object()], plant, y_com, e)),
        (ValueError, "designs: all must have the dimensions",
         ([d, for_plant(pitch_rate(), ACT, 1 / DT)], two, np.vstack([y_com, y_com]), np.vstack([e, e]))),
        (TypeError, "plant must be a dict", ([d], [plant], y_com, e)),
        (ValueError, "plant: missing key G1", ([d], missing, y_com, e)),
        (TypeError, r"plant\[Phi\] must be an integer or float", ([d], _with(plant, Phi=np.array(["x"])), y_com, e)),
        (ValueError, r"plant\[Phi\]: 33 states, the compiled plant holds at most 32",
         ([d], _with(plant, Phi=big), y_com, e)),
        (ValueError, r"plant\[Phi\]: has shape \(1, 3\)", ([d], _with(plant, Phi=np.zeros((1, 3))), y_com, e)),
        (ValueError, r"plant\[C\]: 3 outputs, the designs measure y and n_ybar = 1",
         ([d], _with(plant, C=three), y_com, e)),
        (ValueError, r"plant\[G0\]: wrong shape, expected \(1, 3\)",
         ([d], _with(plant, G0=np.zeros((1, 2))), y_com, e)),
        (ValueError, r"plant\[0\]: Phi: must be finite",
         ([d], _with(plant, Phi=np.where(np.eye(3) > 0, np.inf, plant["Phi"])), y_com, e)),
        (ValueError, r"plant\[0\]: noise: must be >= 0", ([d], _with(plant, noise=np.array([[-1.0, 0.0]])), y_com, e)),
        (ValueError, r"plant\[0\]: pos_min, pos_max", ([d], _with(plant, pos_min=np.array([0.1])), y_com, e)),
        (ValueError, r"plant\[0\]: alpha", ([d], _with(plant, alpha=np.array([np.nan])), y_com, e)),
        (ValueError, r"plant\[substeps\]: must be a whole number in \[1, 1000\]",
         ([d], _with(plant, substeps=np.array([0.0])), y_com, e)),
        (ValueError, r"plant\[n_delay\]: must be a whole number in \[0, 4096\]",
         ([d], _with(plant, n_delay=np.array([4097.0])), y_com, e)),
        (ValueError, r"plant\[n_delay\]", ([d], _with(plant, n_delay=np.array([1.5])), y_com, e)),
        (TypeError, "y_com must be an integer or float NumPy array", ([d], plant, [[0.0] * n], e)),
        (ValueError, r"y_com: has shape \(2, 50\)", ([d], plant, np.vstack([y_com, y_com]), e)),
        (ValueError, r"draws: has shape \(1, 48, 2\), expected \(1, 49, 2\)", ([d], plant, y_com, e[:, 1:])),
        (ValueError, "draws: must be finite", ([d], plant, y_com, nan)),
        (ValueError, r"draws: required, plant\[0\] has noise", ([d], plant, y_com, None)),
    ]
    for exc, msg, args in refusals:
        with pytest.raises(exc, match=msg):
            fly(*args)
    # The unchanged inputs fly: the refusals above are the changes'.
    out = fly([d], plant, y_com, e)
    assert_same_bits({**{k: v[0] for k, v in out.items()}, "t": np.arange(n) * DT, "y_com": y_com[0]},
                     linear_loop.simulate(r))


# ---- the stub and the examples -----------------------------------------------------------------

def _stub_functions() -> dict:
    return {n.name: n for n in ast.parse(STUB.read_text(encoding="utf-8")).body if isinstance(n, ast.FunctionDef)}


def test_the_stub_says_what_the_module_has():
    stub = _stub_functions()
    assert {n for n in dir(_linear_loop) if not n.startswith("_")} == set(stub)
    for name, node in stub.items():
        first = (getattr(_linear_loop, name).__doc__ or "").lstrip().splitlines()[0]
        m = re.match(r"\w+\((.*)\) ->", first)
        assert m, first
        runtime = [(p.split(":")[0].strip(), "=" in p) for p in re.split(r",\s*(?![^\[]*\])", m.group(1))]
        args = node.args.args
        first_default = len(args) - len(node.args.defaults)
        assert runtime == [(a.arg, i >= first_default) for i, a in enumerate(args)], name


def test_the_docstring_examples_run():
    result = doctest.testmod(linear_loop, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 10 and result.failed == 0
