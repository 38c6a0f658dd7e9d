"""design.for_plant and design.Actuator: the recipe for any axis of any aircraft (docs/design-recipe.md),
and sim.LinearPlant, the linear airframe behind an actuator that flies it.

The expected numbers come from the rules as written, computed here independently of the recipe's code:
the poles from their definitions, the exact-inverse surface of a double integrator from the
reference model's state, the plant's response from the augmented system's matrix exponential.
"""
import math
import re
import warnings

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from aofc_rt import Controller, design, metrics, sim
from aofc_rt.design import Actuator, DesignWarning

# A short-period pitch model with an elevator (illustrative light-aircraft numbers), x = [α, q, θ],
# u = elevator [rad], outputs [θ, q].
ZA, ZQ, MA, MQ, MD = -1.2, 1.0, -6.0, -1.8, -9.0
MODEL = scipy.signal.StateSpace([[ZA, ZQ, 0.0], [MA, MQ, 0.0], [0.0, 1.0, 0.0]], [[0.0], [MD], [0.0]],
                                [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]], [[0.0], [0.0]])
SERVO = Actuator(tau=0.05, delay=0.01, rate=1.0, pos_min=-0.4, pos_max=0.3)


def _quiet(**kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DesignWarning)
        return design.for_plant(MODEL, SERVO, 100, **kw)


def test_for_plant_places_the_documented_poles():
    d = design.for_plant(MODEL, SERVO, 100)
    w = 1.0 / (3 * SERVO.tau)
    assert d.info["omega"] == w and d.dims == (3, 2, 1, 5, 6) and d.r == 3
    # The default law: the observer with F of order 3 at 4ω; the paper's law has no filter.
    assert d.adaptation == "observer" and tuple(d.info["filter_bandwidths"]) == (4 * w,) * 3
    assert design.for_plant(MODEL, SERVO, 100, adaptation="paper").filter_order == 0
    # The tracking error's poles: ω(−0.8 ± 0.6j), −2ω and the integrator's −ω/2; the compensator's
    # unused second state adds its own pole at −2ω.
    want = np.sort_complex(np.array([w * (-0.8 + 0.6j), w * (-0.8 - 0.6j), -2 * w, -0.5 * w, -2 * w]))
    got = np.sort_complex(np.asarray(d.info["eig_Abar"], dtype=complex))
    np.testing.assert_allclose(got, want, rtol=1e-6)
    # The reference model: a pair of bandwidth ω and damping 0.8, a pole at −2ω, unit gain.
    rm = np.sort_complex(np.linalg.eigvals(d.info["A_rm"]))
    np.testing.assert_allclose(rm, np.sort_complex(np.array([-2 * w, w * (-0.8 + 0.6j), w * (-0.8 - 0.6j)])),
                               rtol=1e-9)
    assert float(d.params["rm_b"]) == pytest.approx(float(d.params["rm_a"][0]), rel=1e-12)
    # The hedge's actuator model: the lag exact at dt, the delay in whole samples, the symmetric travel.
    assert float(d.params["act_alpha"]) == -math.expm1(-0.01 / SERVO.tau)
    assert int(d.params["act_delay"]) == 1 and float(d.params["act_pos"]) == 0.3
    assert float(d.params["act_rate_step"]) == SERVO.rate * 0.01
    # The inversion: d_r = Mδ / τ of the airframe with the servo in front.
    assert d.info["inversion"]["d_r"] == pytest.approx(MD / SERVO.tau, rel=1e-9)
    # Without the integrator: three poles, the paper's dimensions.
    d0 = design.for_plant(MODEL, SERVO, 100, integral=False)
    assert d0.dims == (3, 0, 1, 5, 5)
    np.testing.assert_allclose(np.sort_complex(np.asarray(d0.info["eig_Abar"], dtype=complex)),
                               np.sort_complex(np.array([w * (-0.8 + 0.6j), w * (-0.8 - 0.6j), -2 * w])), rtol=1e-6)


def test_for_plant_takes_other_relative_degrees():
    # Sideslip-like: the surface reaches y directly (relative degree 1 of the airframe, 2 with the lag),
    # y alone measured.
    m = scipy.signal.StateSpace([[-2.0]], [[2.0]], [[1.0]], [[0.0]])
    d = design.for_plant(m, Actuator(tau=0.05, rate=2.0, pos_min=-0.5, pos_max=0.5), 100, integral=False)
    w = 1.0 / (3 * 0.05)
    assert d.r == 2 and d.n_ybar == 0
    np.testing.assert_allclose(np.sort_complex(np.asarray(d.info["eig_Abar"], dtype=complex)),
                               np.sort_complex(np.array([w * (-0.8 + 0.6j), w * (-0.8 - 0.6j)])), rtol=1e-6)
    assert d.dims[:3] == (2, 0, 0)


def _double_integrator_effort(w, zeta, amplitude, M, horizon, n=4001):
    """The surface of θ'' = M δ following the recipe's reference model exactly: δ = θ_rm''/M, from the
    reference model's own state (companion form), on a grid."""
    rm = np.real(np.poly([-2 * w, *np.roots([1, 2 * zeta * w, w ** 2])]))
    A = np.zeros((3, 3))
    A[0, 1] = A[1, 2] = 1.0
    A[2] = -rm[:0:-1]
    b = np.array([0.0, 0.0, 2 * w ** 3 * amplitude])
    t = np.linspace(0, horizon, n)
    # x(t) = A⁻¹(e^{At} − I) b for a step from rest, stepped by e^{Ah} on the grid.
    Phi = scipy.linalg.expm(A * (t[1] - t[0]))
    G = np.linalg.solve(A, (Phi - np.eye(3)) @ b)
    X = np.zeros((n, 3))
    for k in range(1, n):
        X[k] = Phi @ X[k - 1] + G
    delta = X[:, 2] / M
    rate = (X @ A.T + b)[:, 2] / M
    return np.max(np.abs(delta)), np.max(np.abs(rate)), t[1] - t[0], np.abs(rate)


def test_inverse_effort_of_a_double_integrator():
    air = scipy.signal.StateSpace([[0.0, 1.0], [0.0, 0.0]], [[0.0], [4.0]], [[1.0, 0.0]], [[0.0]])
    for w in (1.0, 3.0, 8.0):
        rm = np.real(np.poly([-2 * w, *np.roots([1, 1.6 * w, w ** 2])]))
        pos, rate, t_over = design._inverse_effort(air, rm[:0:-1], 2 * w ** 3, 0.1, 0.5, 10.0 / w)
        want_pos, want_rate, h, rates = _double_integrator_effort(w, 0.8, 0.1, 4.0, 10.0 / w)
        assert pos == pytest.approx(want_pos, rel=1e-3) and rate == pytest.approx(want_rate, rel=1e-3)
        assert abs(t_over - np.count_nonzero(rates > 0.5) * h) <= 3 * h


def test_the_default_bandwidth_follows_the_actuator():
    # A weak elevator: at 1/(3τ) a 10° step needs more travel and rate than the servo has.
    w0 = 1.0 / (3 * SERVO.tau)
    small = design.for_plant(MODEL, SERVO, 100, amplitude=math.radians(0.5))
    assert small.info["omega"] == w0 and small.info["recipe_notes"] == ()
    d = design.for_plant(MODEL, SERVO, 100, amplitude=math.radians(10))
    w = d.info["omega"]
    assert w < w0 and "bandwidth lowered from 6.667" in d.info["recipe_notes"][0]
    # At the chosen ω the rule holds; 5 % faster it does not (the bisection found the edge).
    air = d.info["model"]

    def broken(w):
        rm = np.real(np.poly([-2 * w, *np.roots([1, 1.6 * w, w ** 2])]))
        pos, _, t_over = design._inverse_effort(air, rm[:0:-1], 2 * w ** 3, math.radians(10), SERVO.rate,
                                                max(2.0, 10.0 / w))
        return pos > SERVO.pos or t_over > 1.0 / w
    assert not broken(w) and broken(1.05 * w)
    # Given explicitly, the same too-fast bandwidth is kept and warned about, with the numbers.
    with pytest.warns(DesignWarning) as record:
        fast = design.for_plant(MODEL, SERVO, 100, amplitude=math.radians(10), bandwidth=w0)
    said = [str(r.message) for r in record]
    assert any(re.fullmatch(r"bandwidth 6\.667 rad/s asks the surface for 0\.37 for a 0\.1745 step, beyond its "
                            r"travel 0\.3", s) for s in said), said
    assert any(re.fullmatch(r"bandwidth 6\.667 rad/s asks the surface for up to 11\.49/s for a 0\.1745 step, beyond "
                            r"the actuator's rate limit 1/s for 0\.258 s \(more than 1/bandwidth\)", s)
               for s in said), said
    assert fast.info["omega"] == w0


@pytest.mark.parametrize("kw, match", [
    (dict(bandwidth=12.0), r"0\.6 times the actuator's 1/tau \(20 rad/s\)"),
    (dict(bandwidth=0.25), r"bandwidth 0\.25 rad/s is 0\.0875 times the airframe's fastest mode \(2\.857 rad/s\)"),
])
def test_for_plant_warns_naming_the_number(kw, match):
    with pytest.warns(DesignWarning, match=match):
        design.for_plant(MODEL, SERVO, 100, **kw)


def test_for_plant_warns_on_a_long_delay():
    slow = Actuator(tau=0.05, delay=0.1, rate=1.0, pos_min=-0.4, pos_max=0.4)
    with pytest.warns(DesignWarning, match=r"delay 0\.1 s costs 38\.2 deg of phase"):
        design.for_plant(MODEL, slow, 100)


def test_a_slower_bandwidth_warns_about_nothing():
    with warnings.catch_warnings():
        warnings.simplefilter("error", DesignWarning)
        d = design.for_plant(MODEL, SERVO, 100, bandwidth=3.0, amplitude=math.radians(2))
    assert d.info["omega"] == 3.0 and d.info["recipe_notes"] == ()


@pytest.mark.parametrize("model, actuator, rate_hz, match", [
    (MODEL, "servo", 100, r"actuator: must be an aofc_rt.design.Actuator"),
    (MODEL, SERVO, 0, r"rate_hz: "),
    (MODEL, Actuator(tau=0.05), 100, r"actuator.rate: must be finite: the hedge models the actuator's limits"),
    (scipy.signal.StateSpace(MODEL.A, MODEL.B, MODEL.C[:1], [[0.0]]), SERVO, 100,
     r"model: relative degree 3 \(with the actuator's lag\) needs y and its derivatives up to y\^\(1\) measured; "
     r"missing y\^\(1\)"),
    (scipy.signal.StateSpace(MODEL.A, MODEL.B, MODEL.C, [[0.1], [0.0]]), SERVO, 100, r"model.D: must be zero"),
    (scipy.signal.StateSpace(MODEL.A, MODEL.B, MODEL.C, MODEL.D, dt=0.01), SERVO, 100,
     r"model: must be continuous-time"),
    (scipy.signal.StateSpace(MODEL.A, [[0.0], [0.0], [0.0]], MODEL.C, MODEL.D), SERVO, 100,
     r"model: u does not reach y"),
    (object(), SERVO, 100, r"model: must have real matrices"),
])
def test_for_plant_refuses_naming_the_field(model, actuator, rate_hz, match):
    with pytest.raises(ValueError, match=match):
        design.for_plant(model, actuator, rate_hz)


@pytest.mark.parametrize("kw, match", [
    (dict(tau=0.0), r"actuator.tau: must be positive and finite"),
    (dict(tau=math.inf), r"actuator.tau: must be positive and finite"),
    (dict(tau=0.05, delay=-0.01), r"actuator.delay: must be >= 0"),
    (dict(tau=0.05, rate=0.0), r"actuator.rate: must be positive"),
    (dict(tau=0.05, pos_min=0.1, pos_max=0.3), r"actuator.pos_min: travel must contain trim"),
    (dict(tau=0.05, pos_min=-0.1, pos_max=0.0), r"actuator.pos_min: travel must contain trim"),
    (dict(tau=math.nan), r"actuator.tau: must be a real number"),
    (dict(tau=True), r"actuator.tau: must be a real number"),
    (dict(tau="0.05"), r"actuator.tau: must be a real number"),
])
def test_actuator_refuses_what_is_not_physical(kw, match):
    with pytest.raises(ValueError, match=match):
        Actuator(**kw)


# ---- sim.LinearPlant


def _exact(model, actuator, dt, u, n):
    """The airframe with the lag in front, no limits or delay, the command held: e^{M dt} exactly."""
    aug = actuator.with_lag(model)
    A, B = np.asarray(aug.A), np.asarray(aug.B)[:, 0]
    Phi, G = design.zoh(A, B[:, None], dt)
    x, ys = np.zeros(A.shape[0]), []
    for _ in range(n):
        x = Phi @ x + G[:, 0] * u
        ys.append(np.asarray(aug.C) @ x)
    return np.array(ys)


def test_linear_plant_is_the_model_behind_its_lag():
    act = Actuator(tau=0.05)
    p = sim.LinearPlant(MODEL, act, 0.01, substeps=100)
    got = np.array([[m[0], *m[1]] for m in (p.step(0.02) for _ in range(100))])
    want = _exact(MODEL, act, 0.01, 0.02, 100)
    assert np.max(np.abs(got - want)) <= 1e-5 * np.max(np.abs(want))


def test_linear_plant_delay_rate_and_travel():
    base = sim.LinearPlant(MODEL, Actuator(tau=0.05), 0.01)
    late = sim.LinearPlant(MODEL, Actuator(tau=0.05, delay=0.03), 0.01)
    a = [base.step(0.02)[0] for _ in range(40)]
    b = [late.step(0.02)[0] for _ in range(43)]
    assert b[:3] == [0.0, 0.0, 0.0] and np.array_equal(np.array(a), np.array(b[3:]))   # the same bits, 3 samples later
    rl = sim.LinearPlant(MODEL, Actuator(tau=0.05, rate=0.5), 0.01)
    rl.step(1.0)
    assert rl.delta == pytest.approx(0.5 * 0.01, rel=1e-12)                          # 10 sub-steps of rate h
    pl = sim.LinearPlant(MODEL, Actuator(tau=0.05, pos_min=-0.2, pos_max=0.1), 0.01)
    seen = []
    for u in [1.0] * 50 + [-1.0] * 100:
        pl.step(u)
        seen.append(pl.delta)
    assert max(seen) == 0.1 and min(seen) == -0.2


def test_linear_plant_effectiveness_noise_and_bias():
    nominal = sim.LinearPlant(MODEL, Actuator(tau=0.05), 0.01)
    weak = sim.LinearPlant(MODEL, Actuator(tau=0.05), 0.01, effectiveness=0.6)
    a = np.array([nominal.step(0.01)[0] for _ in range(50)])
    b = np.array([weak.step(0.01)[0] for _ in range(50)])
    np.testing.assert_allclose(b, 0.6 * a, rtol=1e-10, atol=0.0)
    noisy = sim.LinearPlant(MODEL, Actuator(tau=0.05), 0.01, noise=[1e-3, 4e-3], bias=[0.01, -0.02], seed=7)
    twin = sim.LinearPlant(MODEL, Actuator(tau=0.05), 0.01, noise=[1e-3, 4e-3], bias=[0.01, -0.02], seed=7)
    assert noisy.y == noisy.y                          # read twice: the same sample
    assert noisy.truth == [0.0]                        # the true y of that one measurement
    ys = np.array([[m[0], *m[1]] for m in (noisy.step(0.0) for _ in range(5000))])
    assert np.array_equal(ys[:100], np.array([[m[0], *m[1]] for m in (twin.step(0.0) for _ in range(100))]))
    # At rest, the measurement is bias + noise: the sample mean within 4 standard errors, the spread within 10 %.
    np.testing.assert_allclose(ys.mean(axis=0), [0.01, -0.02], atol=4 * 4e-3 / math.sqrt(5000))
    np.testing.assert_allclose(ys.std(axis=0), [1e-3, 4e-3], rtol=0.1)


@pytest.mark.parametrize("kw, exc, match", [
    (dict(actuator="servo"), TypeError, r"actuator: must be an aofc_rt.design.Actuator"),
    (dict(dt=0.0), ValueError, r"dt: must be positive"),
    (dict(substeps=0), ValueError, r"substeps: must be an integer in \[1, 1000\]"),
    (dict(effectiveness=0.0), ValueError, r"effectiveness: must be finite and non-zero"),
    (dict(noise=[-1.0, 0.0]), ValueError, r"noise: must be >= 0 and finite"),
    (dict(bias=[0.0, 0.0, 0.0]), ValueError, r"bias: must be finite, one per output"),
    (dict(model=scipy.signal.StateSpace(MODEL.A, MODEL.B, MODEL.C, [[0.1], [0.0]])), ValueError, r"model.D"),
])
def test_linear_plant_refuses(kw, exc, match):
    args = {**dict(model=MODEL, actuator=SERVO, dt=0.01), **kw}
    with pytest.raises(exc, match=match):
        sim.LinearPlant(args.pop("model"), args.pop("actuator"), args.pop("dt"), **args)


def test_for_plant_flies_your_own_plant_on_both_backends():
    d = _quiet(amplitude=math.radians(5))
    def cmd(t):
        return math.radians(5) * ((t > 1) - (t > 5))

    runs = [sim.run(d, backend=b, duration=8.0, command=cmd,
                    plant=sim.LinearPlant(MODEL, SERVO, d.dt, noise=[1e-3, 3e-3], seed=3))
            for b in ("cpp", "reference")]
    for k in sim.KEYS:
        assert np.array_equal(np.asarray(runs[0][k]).view(np.uint64), np.asarray(runs[1][k]).view(np.uint64)), k
    away = metrics.away_from_onsets(runs[0])
    assert metrics.rms_tracking_error(runs[0], "y_rm", away) < math.radians(0.5)
    assert Controller(d).step(0.0, 0.0, [0.0]) == 0.0        # the compiled (3, 2, 1, 5, 6) controller flies it


def test_the_docstring_examples_run():
    import doctest

    from aofc_rt import sim as module
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_sensors_on_any_plant():
    from aofc_rt import r50
    bare = r50.Plant(0.005)
    s = sim.Sensors(r50.Plant(0.005), noise=[1e-3, 2e-3], bias=[0.01, 0.0], seed=5)
    twin = sim.Sensors(r50.Plant(0.005), noise=[1e-3, 2e-3], bias=[0.01, 0.0], seed=5)
    assert s.y == s.y and s.output_names == ("theta", "q")
    resid = []
    for _ in range(2000):
        th, q = bare.step(0.01)
        m = s.step(0.01)
        assert m == twin.step(0.01)                                    # the same seed, the same sequence
        assert s.truth[-1] == th and s.delta == bare.delta
        resid.append((m[0] - th - 0.01, m[1][0] - q))
    np.testing.assert_allclose(np.std(resid, axis=0), [1e-3, 2e-3], rtol=0.1)
    d = r50.paper_design()
    out = sim.run(d, plant=sim.Sensors(r50.Plant(d.dt), noise=1e-3, seed=2), duration=0.5, command=lambda t: 0.05)
    assert "delta" in out and out["y"].size == 100
    with pytest.raises(ValueError, match="noise: must be >= 0 and finite"):
        sim.Sensors(r50.Plant(0.005), noise=[-1.0, 0.0])
    with pytest.raises(TypeError, match="plant: must have dt, y and step"):
        sim.Sensors(object(), noise=0.0)
