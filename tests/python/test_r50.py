"""The R-50 harness: plant physics, the true inversion error, and the paper's Fig. 5 / Fig. 6."""
import numpy as np
import pytest
import scipy.linalg

from aofc_rt import metrics, r50, sim


def test_plant_linear_response_is_exact():
    # No limits, no delay: the plant must match the 6-state linear model x' = A x + B δ, τ δ' = -δ + δc.
    dt, u = 0.005, 0.01
    plant = r50.Plant(dt, T_D=0.0, pos_limit=1e9, rate_limit=1e9)
    M = np.zeros((6, 6))
    M[:5, :5], M[:5, 5], M[5, 5] = r50.A, r50.B, -1 / r50.TAU
    b = np.zeros(6)
    b[5] = 1 / r50.TAU
    F = scipy.linalg.expm(np.block([[M, b[:, None]], [np.zeros((1, 7))]]) * dt)
    z = np.zeros(6)
    for _ in range(200):
        plant.step(u)
        z = F[:6, :6] @ z + F[:6, 6] * u
    # Integration accuracy (RK4 actuator, first-order hold airframe at 0.5 ms): measured 6e-6.
    np.testing.assert_allclose(np.append(plant.x, plant.delta), z, rtol=2e-5, atol=1e-12)


def test_plant_delay_and_limits():
    plant = r50.Plant(0.005)
    deltas = []
    for k in range(100):
        plant.step(1.0)  # far beyond the limits
        deltas.append(plant.delta)
    deltas = np.array(deltas)
    assert np.all(deltas[:5] == 0.0) and deltas[6] > 0  # T_D = 0.03 s = 6 samples
    assert np.max(np.diff(deltas)) <= r50.RATE_LIMIT * 0.005 * (1 + 1e-9)
    assert np.max(deltas) == pytest.approx(r50.POS_LIMIT)


def test_contract_shapes():
    plant = r50.Plant(dt=0.005)
    assert len(plant.step(0.0)) == 2 and plant.x.shape == (5,) and isinstance(plant.delta, float)


@pytest.mark.req("EQ-78", "EQ-10")
def test_inversion_error_satisfies_eq_73():
    # p (v + Δ) = θ''' + p θ'': the harness's Δ and the controller's v and inversion are consistent.
    design = r50.paper_design()
    out = sim.run(design, duration=2.0)
    plant = r50.Plant(design.dt)
    from aofc_rt import Controller
    c, p = Controller(design), design.info["p"]
    for k in range(len(out["t"])):
        theta, q = plant.y
        u = c.step(out["y_com"][k], theta, [q])
        xdot, ddot = plant.derivatives(u)
        th2, th3 = xdot[1], r50.A[1] @ xdot + r50.B[1] * ddot
        v = c.telemetry()["v"]
        assert p * (v + out["Delta"][k]) == pytest.approx(th3 + p * th2, rel=1e-9, abs=1e-9)
        plant.step(u)


@pytest.fixture(scope="module")
def fig5_fig6():
    return {nn: sim.run(r50.paper_design(adaptive=nn), backend="cpp", duration=13.0) for nn in (False, True)}


@pytest.fixture(scope="module")
def design():
    return r50.paper_design()


def test_fig5_limit_cycle_without_nn(fig5_fig6, design):
    out = fig5_fig6[False]
    osc = np.array(metrics.residual_oscillation(out)) / r50.DEG
    assert len(osc) == 5 and np.all(osc[1:] > 2.0)     # every hold after the first step oscillates
    assert metrics.limit_fraction(out, design) > 0.5    # actuator on a limit most of the time


def test_fig6_nn_shrinks_the_oscillation(fig5_fig6, design):
    without = np.array(metrics.residual_oscillation(fig5_fig6[False]))[1:]
    with_nn = np.array(metrics.residual_oscillation(fig5_fig6[True]))[1:]
    assert np.all(with_nn * 3.0 < without)               # several times smaller in every hold
    assert metrics.limit_fraction(fig5_fig6[True], design) < 0.5 * metrics.limit_fraction(fig5_fig6[False], design)


def test_output_keys_and_names():
    # The R-50 keeps its names (theta, q, delta, Delta) beside the generic y and ybar.
    out = sim.run(r50.paper_design(), duration=0.5)
    assert set(sim.KEYS) | set(sim.OPTIONAL_KEYS) | {"theta", "q"} == set(out)
    assert out["theta"] is out["y"] and np.array_equal(out["q"], out["ybar"][:, 0])
    assert isinstance(r50.Plant(0.005), sim.Plant)


def test_limits_come_from_the_design(fig5_fig6, design):
    out = fig5_fig6[False]
    assert metrics.actuator_limits(design) == (r50.POS_LIMIT, r50.RATE_LIMIT)
    assert metrics.limit_fractions(out, design) == metrics.limit_fractions(
        out, pos_limit=r50.POS_LIMIT, rate_limit=r50.RATE_LIMIT)
    wider = r50.paper_design(act_pos=2 * r50.POS_LIMIT, act_rate=2 * r50.RATE_LIMIT)
    assert metrics.limit_fraction(out, wider) < metrics.limit_fraction(out, design)
    with pytest.raises(TypeError, match="design="):
        metrics.limit_fraction(out)
