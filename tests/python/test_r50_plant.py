"""The R-50 plant's contract at its boundaries, its command, its airframe file and the scenario's cases
(gaps found by mutmut over r50.py and studies/r50/cases.py, tests/mutants/mutmut/triage.md)."""
import math

import numpy as np
import pytest
import scipy.linalg

from aofc_rt import design as design_mod
from aofc_rt import r50, sim
from aofc_rt.studies.r50 import cases

DEG = math.pi / 180


# ---- Plant: defaults and refusals, each exactly at its bound

def test_plant_defaults_are_the_documented_ones():
    p = r50.Plant()
    assert (p.dt, p.substeps, p.h) == (0.005, 10, 0.0005)
    assert (p.tau, p.pos_limit, p.rate_limit) == (r50.TAU, r50.POS_LIMIT, r50.RATE_LIMIT)
    assert p.n_delay == 60 and p.T_D == 60 * 0.0005          # T_D = 30 ms in whole 0.5 ms sub-steps
    assert p.t == 0.0 and p.delta == 0.0 and np.array_equal(p.x, np.zeros(5))
    for k in range(1, 4):
        p.step(0.0)
        assert p.t == sum([0.005] * k)                          # t advances by dt from 0


def test_plant_initial_state():
    x0 = np.arange(1.0, 6.0)
    assert np.array_equal(r50.Plant(x0=x0).x, x0)
    assert r50.Plant(x0=x0[:, None]).x.shape == (5,)             # any shape of 5 numbers
    assert np.array_equal(r50.Plant(x0=[1, 2, 3, 4, 5]).y, (3.0, 2.0))   # y = (theta, q) = (x[2], x[1])
    with pytest.raises(ValueError):
        r50.Plant(x0=np.arange(6.0))


@pytest.mark.parametrize("kwargs, field", [
    ({"dt": 0.0}, "dt"), ({"dt": -0.005}, "dt"), ({"dt": math.inf}, "dt"), ({"dt": math.nan}, "dt"),
    ({"substeps": 0}, "substeps"),
    ({"tau": 0.0}, "tau"), ({"pos_limit": 0.0}, "pos_limit"), ({"rate_limit": 0.0}, "rate_limit"),
    ({"tau": math.nan}, "tau"), ({"T_D": -1e-300}, "T_D"), ({"T_D": math.nan}, "T_D"),
])
def test_plant_refuses_at_its_bounds_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=f"^{field}: must be"):
        r50.Plant(**kwargs)


@pytest.mark.parametrize("kwargs", [
    {"substeps": 1}, {"T_D": 0.0}, {"tau": 1e-300}, {"pos_limit": 1e-300}, {"rate_limit": 1e-300},
])
def test_plant_accepts_just_inside_its_bounds(kwargs):
    p = r50.Plant(**kwargs)
    p.step(0.0)
    assert p.t == 0.005


# ---- The actuator of eq. 70: the rate is zero at a position limit only when it points outward

def test_actuator_rate_at_the_position_limit():
    p = r50.Plant()
    lim, rate = p.pos_limit, p.rate_limit
    assert p._delta_dot(lim, 1.0) == 0.0 and p._delta_dot(-lim, -1.0) == 0.0      # outward: held
    assert p._delta_dot(lim, -1.0) == -rate and p._delta_dot(-lim, 1.0) == rate   # inward: free
    below = math.nextafter(lim, 0.0)                                            # one ulp inside
    assert p._delta_dot(below, 1.0) == rate and p._delta_dot(-below, -1.0) == -rate
    assert p._delta_dot(0.0, 0.001) == 0.001 / r50.TAU                         # the lag, inside the rate
    small = 0.01                          # a rate of 0.25 rad/s, under 1: held outward, free inward
    assert p._delta_dot(lim, lim + small) == 0.0 and p._delta_dot(-lim, -lim - small) == 0.0
    assert p._delta_dot(-lim, -lim + small) == (-lim + small + lim) / r50.TAU
    assert p._delta_dot(lim, lim - small) == (lim - small - lim) / r50.TAU


def test_actuator_reaches_the_limit_and_stays_exactly_there():
    p = r50.Plant(T_D=0.0)
    for _ in range(40):                 # 0.2 s at 78 deg/s: beyond 7.8 deg after 0.1 s
        p.step(1.0)
    assert p.delta == p.pos_limit
    p.step(1.0)
    assert p.delta == p.pos_limit


# ---- The delay: a queue of whole sub-steps

def test_delayed_command_is_the_command_T_D_ago():
    p = r50.Plant()                     # 60 sub-steps of delay, 10 per sample: 6 samples
    commands = [0.001 * (k + 1) for k in range(10)]
    for c in commands:
        p.step(c)
    assert p.delayed_command(99.0) == commands[4]   # the newest 60 sub-steps are samples 4..9
    assert r50.Plant(T_D=0.0).delayed_command(0.123) == 0.123
    one = r50.Plant(substeps=1)         # one sub-step a sample: the queue holds one command each
    for c in commands:
        one.step(c)
    assert one.n_delay == 6 and one.delayed_command(99.0) == commands[4]
    one.step(0.5)
    assert one.delayed_command(99.0) == commands[5]


@pytest.mark.req("EQ-78")
def test_inversion_error_without_delay_is_eq_78():
    d = r50.paper_design()
    p = r50.Plant(d.dt, T_D=0.0)
    for u in (0.01, -0.02, 0.005):
        p.step(u)
    u = 0.003
    x, delta = p.x, p.delta
    xdot = r50.A @ x + r50.B * delta                          # eq. 68-69 with the actuator position
    ddot = (u - delta) / r50.TAU                               # eq. 70, no delay, inside the limits
    th3 = r50.A[1] @ xdot + r50.B[1] * ddot
    mq, md, tau, pp = d.info["Mq_hat"], d.info["Md_hat"], d.info["tau_hat"], d.info["p"]
    want = (th3 - (mq * mq * x[1] + md / tau * u) + pp * (xdot[1] - mq * x[1])) / pp
    assert p.inversion_error(u, d) == pytest.approx(want, rel=1e-12, abs=1e-15)


# ---- The paper's command

def test_paper_command_at_each_edge():
    c = r50.paper_command(2.0, t_on=1.0, hold=3.0)
    ulp = math.ulp(1.0)
    for t, want in [(-5.0, 0.0), (-2.0, 0.0), (1.0 - ulp, 0.0), (1.0, 2.0), (4.0 - 4 * ulp, 2.0), (4.0, 0.0),
                    (7.0, -2.0), (10.0 - 8 * ulp, -2.0), (10.0, 0.0), (13.0, 0.0), (16.0, 0.0), (1e9, 0.0)]:
        assert c(t) == want, t
    d = r50.paper_command()                  # 10 deg from 1 s, 3 s holds
    assert [d(t) for t in (0.999, 1.0, 4.0, 7.0, 10.0)] == [0.0, 10 * DEG, 0.0, -10 * DEG, 0.0]


# ---- The airframe file the C++ soak reads

def _read_airframe(path):
    head, body = path.read_text(encoding="ascii").splitlines()
    vals = body.split()
    return head, [float(v) for v in vals[:-1]], int(vals[-1])


@pytest.mark.parametrize("dt", [None, 0.01])
def test_airframe_text_is_the_zoh_and_the_actuator_per_sample(tmp_path, dt):
    path = tmp_path / "r50.airframe"
    if dt is None:
        r50.save_airframe_text(path)
        dt = 0.005
    else:
        r50.save_airframe_text(path, dt)
    head, vals, delay = _read_airframe(path)
    assert head == "r50-airframe" and len(vals) == 25 + 5 + 3
    Phi, Gam = np.array(vals[:25]).reshape(5, 5), np.array(vals[25:30])
    Phi_z, Gam_z = design_mod.zoh(r50.A, r50.B[:, None], dt)
    assert np.array_equal(Phi, Phi_z) and np.array_equal(Gam, Gam_z.ravel())     # repr round-trips
    M = np.zeros((6, 6))
    M[:5, :5], M[:5, 5] = r50.A, r50.B
    F = scipy.linalg.expm(M * dt)                               # ZOH from first principles
    np.testing.assert_allclose(Phi, F[:5, :5], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(Gam, F[:5, 5], rtol=1e-13, atol=1e-15)
    lag, rate_dt, pos = vals[30:]
    assert lag == pytest.approx(1 - math.exp(-dt / 0.04), rel=1e-15)      # eq. 70: tau = 0.04 s
    assert rate_dt == pytest.approx(78 * DEG * dt, rel=1e-15) and pos == pytest.approx(7.8 * DEG, rel=1e-15)
    assert delay == round(0.03 / dt)


# ---- The scenario's cases

def test_tuned_design_is_the_documented_Q():
    g = cases.tuned_design()
    assert np.array_equal(g.info["Q"], 2.0 * np.diag([1.0e4, 1.0, 1.0])) and g.info["q_e"] == 1.0e4
    h = cases.tuned_design(q_lyap=3.0, q_e=10.0)
    assert np.array_equal(h.info["Q"], 3.0 * np.diag([10.0, 1.0, 1.0])) and h.info["q_e"] == 10.0


def test_simulate_flies_the_case_on_its_command_and_plant():
    case = cases.Case("short", "paper", {"adaptive": False}, {"T_D": 0.01}, amplitude_deg=4.0, duration=1.5)
    d, out = cases.simulate(case)
    want = sim.run(r50.paper_design(adaptive=False), duration=1.5, command=r50.paper_command(4.0 * DEG), T_D=0.01)
    assert set(out) == set(want)
    for k in want:
        assert np.array_equal(np.asarray(out[k]), np.asarray(want[k])), k
    assert out["y_com"][-1] == 4.0 * DEG                # the step of 4 deg from 1 s


# ---- The paper design's own choices

def test_paper_design_guards_and_records_are_the_documented_ones():
    d = r50.paper_design()
    assert d.params["y_com_max"] == 60 * DEG and d.params["y_max"] == math.pi
    assert np.array_equal(d.params["ybar_max"], [10.0])
    assert d.params["W_max"] == 20.0 and d.params["V_max"] == 20.0
    info = d.info
    assert (info["omega"], info["zeta"], info["rate_hz"]) == (10.0, 0.8, 200.0)
    # s^3 + p s^2 + p K_D s + p K_P with roots -20, -8 ± 6j (eq. 72): p = 36, p K_D = 420, p K_P = 2000
    assert info["p"] == pytest.approx(36.0) and info["p"] * info["K_D"] == pytest.approx(420.0)
    assert info["p"] * info["K_P"] == pytest.approx(2000.0)
    assert info["Mq_hat"] == 2.0 * r50.Mq and info["Md_hat"] == 0.7 * r50.Md and info["tau_hat"] == r50.TAU


def test_paper_design_inversion_is_eq_75():
    # u = (b0 v - (p θ''^ + θ'''^)) / d_r with θ''^ = M̂q q, θ'''^ = M̂q² q (eq. 75): only ȳ = q enters
    d = r50.paper_design()
    mq, p, d_r = d.info["Mq_hat"], d.info["p"], d.info["Md_hat"] / r50.TAU
    assert d.info["d_r"] == d_r and d.params["b0"] == p
    assert d.params["inv_v"] == pytest.approx(p / d_r, rel=1e-15) and d.params["inv_y"] == 0.0
    assert d.params["inv_ybar"] == pytest.approx([(p * mq + mq * mq) / d_r], rel=1e-14)


@pytest.mark.parametrize("spacing_s, want", [(0.01, 2), (0.005, 1), (0.001, 1), (0.0126, 3)])
def test_nn_spacing_rounds_to_whole_samples_at_least_one(spacing_s, want):
    assert r50.paper_design(nn_spacing_s=spacing_s).nn_spacing == want


@pytest.mark.parametrize("spacing_s", [0.0, -0.01, math.inf, math.nan])
def test_nn_spacing_that_is_not_a_positive_number_is_refused(spacing_s):
    with pytest.raises(ValueError, match="^nn_spacing: must be"):
        r50.paper_design(nn_spacing_s=spacing_s)


@pytest.mark.parametrize("delay_s, want", [(0.0, 0), (0.03, 6), (0.0024, 0), (0.0026, 1)])
def test_actuator_model_delay_rounds_to_whole_samples(delay_s, want):
    assert r50.paper_design(act_delay_s=delay_s).act_delay == want


@pytest.mark.parametrize("delay_s", [-1e-300, -0.005, math.inf, math.nan])
def test_actuator_model_delay_that_is_not_a_number_at_least_zero_is_refused(delay_s):
    with pytest.raises(ValueError, match="^act_delay: must be"):
        r50.paper_design(act_delay_s=delay_s)


# ---- Dispersed airframes (eq. 69's coefficients by name) and the compiled plant's capacities

# Where each coefficient of eq. 69 sits, x = [u, q, theta, beta, w]: A[i, j] or B[i].
LAYOUT = {"Xu": (0, 0), "Xq": (0, 1), "Xth": (0, 2), "Xb": (0, 3), "Xw": (0, 4),
          "Mu": (1, 0), "Mq": (1, 1), "Mb": (1, 3), "Mw": (1, 4), "Bu": (3, 0), "Bb": (3, 3),
          "Zu": (4, 0), "Zq": (4, 1), "Zth": (4, 2), "Zb": (4, 3), "Zw": (4, 4),
          "Xd": 0, "Md": 1, "Bd": 3, "Zd": 4}


def test_airframe_puts_each_coefficient_in_its_place():
    A0, B0 = r50.airframe()
    assert np.array_equal(A0, r50.A) and np.array_equal(B0, r50.B)
    assert set(r50.COEFFICIENTS) == set(LAYOUT)
    for name, where in LAYOUT.items():
        A1, B1 = r50.airframe(**{name: 1234})          # an int: stored as the float
        want_A, want_B = r50.A.copy(), r50.B.copy()
        if isinstance(where, tuple):
            want_A[where] = 1234.0
        else:
            want_B[where] = 1234.0
        assert np.array_equal(A1, want_A) and np.array_equal(B1, want_B), name
        assert A1.dtype == B1.dtype == np.float64


@pytest.mark.parametrize("kwargs, message", [
    ({"Foo": 1.0}, "^coefficients: unknown Foo"), ({"Md": math.nan}, "^coefficients: Md must be finite"),
    ({"Mq": math.inf}, "^coefficients: Mq must be finite"),
])
def test_airframe_refuses_unknown_or_non_finite_coefficients(kwargs, message):
    with pytest.raises(ValueError, match=message):
        r50.airframe(**kwargs)
    with pytest.raises(ValueError, match=message):
        r50.Plant(coefficients=kwargs)


def test_dispersed_plant_flies_its_own_airframe():
    # No limits, no delay: the exact response of the dispersed 6-state model (as test_r50's nominal one).
    co = {"Md": -30, "Mq": -5.5, "Bd": -3.0}
    dt, u = 0.005, 0.01
    plant = r50.Plant(dt, T_D=0.0, pos_limit=1e9, rate_limit=1e9, coefficients=co)
    A1, B1 = r50.airframe(**co)
    assert plant.coefficients == {"Md": -30.0, "Mq": -5.5, "Bd": -3.0}
    assert np.array_equal(plant.A, A1) and np.array_equal(plant.B, B1)
    M = np.zeros((7, 7))
    M[:5, :5], M[:5, 5], M[5, 5], M[5, 6] = A1, B1, -1 / r50.TAU, 1 / r50.TAU
    F = scipy.linalg.expm(M * dt)
    z = np.zeros(6)
    for _ in range(200):
        plant.step(u)
        z = F[:6, :6] @ z + F[:6, 6] * u
    np.testing.assert_allclose(np.append(plant.x, plant.delta), z, rtol=2e-5, atol=1e-12)


@pytest.mark.req("EQ-78")
def test_inversion_error_uses_the_plants_own_airframe():
    d = r50.paper_design()
    for plant in (r50.Plant(d.dt, T_D=0.0, coefficients={"Mq": -5.0, "Md": -30.0}), r50.Plant(d.dt, T_D=0.0)):
        for u in (0.01, -0.02):
            plant.step(u)
        u = 0.003
        xdot = plant.A @ plant.x + plant.B * plant.delta
        th3 = plant.A[1] @ xdot + plant.B[1] * ((u - plant.delta) / r50.TAU)
        mq, md, tau, p = d.info["Mq_hat"], d.info["Md_hat"], d.info["tau_hat"], d.info["p"]
        want = (th3 - (mq * mq * plant.x[1] + md / tau * u) + p * (xdot[1] - mq * plant.x[1])) / p
        assert plant.inversion_error(u, d) == pytest.approx(want, rel=1e-12, abs=1e-15)

    class Bare:                          # a plant-like object without A and B: the nominal eq. 69
        def __init__(self, inner):
            self.x, self.derivatives = inner.x, inner.derivatives
    nominal = r50.Plant(d.dt, T_D=0.0)
    nominal.step(0.01)
    assert r50.inversion_error(Bare(nominal), 0.002, d) == nominal.inversion_error(0.002, d)
    dispersed = r50.Plant(d.dt, T_D=0.0, coefficients={"Mq": -5.0})
    dispersed.step(0.01)
    assert r50.inversion_error(Bare(dispersed), 0.002, d) != dispersed.inversion_error(0.002, d)


def test_plant_capacities_of_the_compiled_twin_exactly_at_their_bounds():
    assert r50.Plant(substeps=r50.MAX_SUBSTEPS, T_D=0.0).substeps == 1000
    with pytest.raises(ValueError, match="^substeps: must be in"):
        r50.Plant(substeps=r50.MAX_SUBSTEPS + 1, T_D=0.0)
    h = 0.005 / 10
    assert r50.Plant(T_D=r50.MAX_DELAY_SUBSTEPS * h).n_delay == 4096
    with pytest.raises(ValueError, match="^T_D: at most 4096"):
        r50.Plant(T_D=(r50.MAX_DELAY_SUBSTEPS + 1) * h)


def test_plant_state_is_float_whatever_x0_is():
    assert r50.Plant(x0=[1, 2, 3, 4, 5]).x.dtype == np.float64


def test_command_level_changes_when_t_reaches_the_boundary_exactly():
    # Floor division on the stored binary values: 0.03 is below 3 x 0.01 in binary, so t = 0.03 is
    # still in the third hold (a rounded quotient, 0.03 / 0.01 = 3.0, would put it in the fourth).
    c = r50.paper_command(1.0, t_on=0.0, hold=0.01)
    assert c(0.03) == -1.0 and c(0.0301) == 0.0


def test_tuned_design_passes_its_overrides_on():
    g = cases.tuned_design(adaptive=False, md_hat_ratio=0.8)
    assert not g.params["adaptive"] and g.info["Md_hat"] == 0.8 * r50.Md


def test_paper_design_passes_the_observer_choices_on():
    # observer_speed: Ā − K C̄'s eigenvalues that many times Ā's (|eig Ā| = 10, 10, 20 for the paper's poles)
    for speed in (4.0, 6.0):
        eig = np.sort(np.abs(r50.paper_design(observer_speed=speed).info["eig_Atil"]))
        np.testing.assert_allclose(eig, speed * np.array([10.0, 10.0, 20.0]), rtol=1e-12)
    p = r50.paper_design().info["p"]
    assert np.array_equal(r50.paper_design().info["Bbar"].ravel(), [0.0, 0.0, p])          # B̄ = b̄ b0
    assert np.array_equal(r50.paper_design(bbar_b0=False).info["Bbar"].ravel(), [0.0, 0.0, 1.0])
